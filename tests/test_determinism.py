"""Bit-for-bit reproducibility: thread count, resume, kill."""

import numba
import numpy as np
import pytest

from dpdbridge import output, scene as scenes, simulation
from dpdbridge.commands import cli
from dpdbridge.simulation import Simulation

from conftest import make_scene
from test_alignment import RELEASED
from test_walls import MODELS


def final_state(path):
    with output.open_run(path) as h5:
        return output.read_last_frame(h5)[:6]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
@pytest.mark.parametrize("integrator", ["shardlow", "mvv"])
def test_one_and_two_threads_give_the_same_trajectory(integrator, monkeypatch):
    monkeypatch.setattr(simulation, "REORDER_EVERY", 25)
    states = []
    for t in (1, 2):
        numba.set_num_threads(t)
        sim = Simulation(make_scene([f"run.integrator='{integrator}'", "box.size=[8.0, 5.0, 5.0]"]))
        sim.advance(60)
        states.append((sim.state.pos.copy(), sim.state.vel.copy()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(states[0][0], states[1][0])
    assert np.array_equal(states[0][1], states[1][1])


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
@pytest.mark.parametrize("integrator", ["shardlow", "mvv"])
def test_particle_walls_and_a_released_pad_run_the_same_on_one_and_two_threads(integrator, monkeypatch):
    """The walls' share of the pair kernels (the pair forces on a released pad, taken every
    step, and the sweep's impulses on the walls) is as independent of the threads as the
    fluid's."""
    monkeypatch.setattr(simulation, "REORDER_EVERY", 25)
    runs = []
    for t in (1, 2):
        numba.set_num_threads(t)
        sim = Simulation(scenes.parse(RELEASED, overrides=MODELS["particles"] + [
            f"run.integrator='{integrator}'", "run.steps=60", "run.equilibration=20", "output.every=5"]))
        sim.advance(60)
        runs.append((sim.state.pos.copy(), sim.state.vel.copy(), sim.walls.drive.x.copy()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert runs[0][2][0] != 1.5, "the pad was not released: the test would miss its bugs"
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def _write_scene(tmp_path, integrator):
    p = tmp_path / "s.toml"
    p.write_text(f"""
[box]
size = [5.0, 5.0, 5.0]
[run]
steps = 300
integrator = "{integrator}"
equilibration = 20
[output]
every = 5
checkpoint = 70
observables = ["temperature", "pressure_tensor"]
""")
    return p


@pytest.mark.parametrize("integrator", ["shardlow", "mvv"])
def test_resume_gives_the_straight_run_bit_for_bit(tmp_path, integrator, monkeypatch):
    """Across checkpoints, list rebuilds and memory reorders (every 40 steps here)."""
    monkeypatch.setattr(simulation, "REORDER_EVERY", 40)
    scene = _write_scene(tmp_path, integrator)
    straight, part = tmp_path / "straight.h5", tmp_path / "part.h5"
    assert cli.main(["run", str(scene), "-o", str(straight), "--quiet"]) == 0
    assert cli.main(["run", str(scene), "-o", str(part), "--steps", "150", "--quiet"]) == 0
    assert final_state(part)[0] == 150
    assert cli.main(["run", "--resume", str(part), "--steps", "300", "--quiet"]) == 0
    a, b = final_state(straight), final_state(part)
    assert a[0] == b[0] == 300
    for x, y in zip(a[1:], b[1:]):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[5], np.sort(a[5])), "no reorder happened: the test would miss its bugs"
    with output.open_run(straight) as h5s, output.open_run(part) as h5p:
        for name in ("temperature", "pressure_tensor"):
            s1, v1 = output.read_observable(h5s, name)
            s2, v2 = output.read_observable(h5p, name)
            assert np.array_equal(s1, s2) and np.array_equal(v1, v2)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 threads")
def test_a_run_whose_share_of_the_cores_changes_every_step_is_the_straight_run(tmp_path, monkeypatch):
    """A run gives cores up and takes them back as other runs start and end (dpdbridge.cores);
    that must change nothing it computes."""
    monkeypatch.setattr(simulation, "REORDER_EVERY", 40)
    scene = _write_scene(tmp_path, "shardlow")
    straight, shared = tmp_path / "straight.h5", tmp_path / "shared.h5"
    assert cli.main(["run", str(scene), "-o", str(straight), "--threads", "1", "--quiet"]) == 0
    changes = []

    class Flipping(simulation.CoreShare):
        def poll(self):
            n = 3 - self.threads
            numba.set_num_threads(n)
            self.threads = n
            changes.append(n)
            return n

    monkeypatch.setattr(simulation, "CoreShare", Flipping)
    assert cli.main(["run", str(scene), "-o", str(shared), "--quiet"]) == 0
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert changes.count(1) > 100 and changes.count(2) > 100
    a, b = final_state(straight), final_state(shared)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_resume_with_a_different_scene_is_refused(tmp_path, capsys):
    scene = _write_scene(tmp_path, "shardlow")
    part = tmp_path / "part.h5"
    assert cli.main(["run", str(scene), "-o", str(part), "--steps", "40", "--quiet"]) == 0
    rc = cli.main(["run", str(scene), "--resume", str(part), "--set", "run.dt=0.005", "--steps", "60", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "run.dt differ" in err[0]
