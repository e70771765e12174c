"""A scene computes only the effects it calls for."""

import numpy as np
import pytest
from numba import njit

from dpdbridge import forcefield, integrators, kernels
from dpdbridge.rng import _M1

from conftest import make_scene
from dpdbridge.simulation import Simulation


def _boom(*a, **k):
    raise AssertionError("this term must not run")


def test_plain_dpd_never_runs_the_density_pass(monkeypatch):
    monkeypatch.setattr(kernels, "local_density", _boom)
    sim = Simulation(make_scene(["fluid.B=0", "fluid.A=25"]))
    sim.advance(5)
    assert not any("many-body" in e for e in sim.effects())
    assert sim.state.rho is None


def test_the_spy_sees_the_density_pass(monkeypatch):
    """The same spy fires when B != 0, so the test above can fail."""
    monkeypatch.setattr(kernels, "local_density", _boom)
    with pytest.raises(AssertionError, match="must not run"):
        Simulation(make_scene()).advance(1)


@pytest.mark.parametrize("integrator", ["shardlow", "mvv"])
def test_nve_scene_never_calls_the_thermostat(monkeypatch, integrator):
    monkeypatch.setattr(kernels, "ou_sweep", _boom)
    calls = []
    real = kernels.pair_pass

    def spy(*args):
        calls.append(args[12])  # thermo
        return real(*args)

    monkeypatch.setattr(kernels, "pair_pass", spy)
    sim = Simulation(make_scene(["fluid.gamma=0", f"run.integrator='{integrator}'"]))
    sim.advance(5)
    assert calls and all(t is None for t in calls)
    assert any("NVE" in e for e in sim.effects())


def _llvm_of_fresh_compile(py_func, *args):
    """Compile a private, uncached copy and return its LLVM IR for these argument types."""
    f = njit(parallel=True)(py_func)
    f(*args)
    return f.inspect_llvm(f.signatures[0])


def test_kernel_without_thermostat_contains_no_random_number_generator():
    sim = Simulation(make_scene())
    st, nl, ff = sim.state, sim.neighbours, sim.forcefield
    rho = np.ones(st.n)
    out = np.empty_like(st.pos)
    blocks, runs = nl.schedule(1)
    common = (blocks, runs, nl.rows, st.pos, st.vel, st.species, st.tag, ff.box, ff.half, ff.A, 1.0, rho, 25.0,
              0.75)
    mixer = str(int(_M1) - 2 ** 64)  # the SplitMix64 multiplier as LLVM prints it (signed)
    outputs = (out, None, None, None, None)
    without = _llvm_of_fresh_compile(kernels._pair_rows.py_func, *common, None, ff.key, 0, *outputs)
    with_thermo = _llvm_of_fresh_compile(kernels._pair_rows.py_func, *common, np.array([4.5, 3.0, 10.0]), ff.key,
                                         0, *outputs)
    assert mixer in with_thermo
    assert mixer not in without


def test_effects_are_listed_and_stored(tmp_path):
    from dpdbridge import simulation, output
    import json
    scene = make_scene(["run.steps=20", "output.checkpoint=10", "fluid.gravity=[0.0, 0.0, -0.1]"])
    simulation.run(scene, tmp_path / "r.h5", 20)
    with output.open_run(tmp_path / "r.h5") as h5:
        eff = json.loads(h5["parameters"].attrs["effects"])
    assert "gravity" in eff
    assert any("Shardlow" in e for e in eff)
    assert any("warren kernel" in e for e in eff)
