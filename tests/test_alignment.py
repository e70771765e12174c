"""The released top pad (shear.mode = 'released'): a rigid body integrated with the fluid,
and the analysis of its self-alignment (dpdbridge.analysis.alignment) on synthetic data."""

import math

import numpy as np
import pytest

from dpdbridge.analysis import alignment
from dpdbridge import output, scene as scenes, simulation
from dpdbridge.simulation import Simulation

from test_walls import BRIDGE, MODELS

RELEASED = BRIDGE.replace("du = 1.0\nu_end = 2.0", 'mode = "released"\nu0 = 1.5').replace(
    "size = [24.0, 4.0, 11.0]", "size = [26.0, 4.0, 11.0]") + "\n[pad]\nmass = 500.0\n"


def test_a_released_pad_needs_its_offset_and_its_mass():
    with pytest.raises(scenes.SceneError, match="pad.mass and pad.density"):
        scenes.parse(RELEASED.replace("mass = 500.0", ""), overrides=["run.steps=400"])
    with pytest.raises(scenes.SceneError, match="run.steps"):
        scenes.parse(RELEASED)
    with pytest.raises(scenes.SceneError, match="2 shear.u0"):
        scenes.parse(RELEASED, overrides=["run.steps=400", "shear.u0=4.0"])
    with pytest.raises(scenes.SceneError, match=r"pad.mass: only for a top pad that is a body \(shear.mode = 'released' or shear.gap = 'free'\)"):
        scenes.parse(BRIDGE + "\n[pad]\nmass = 5.0\n")


@pytest.mark.parametrize("model", MODELS)
def test_fluid_and_pad_conserve_momentum_along_the_free_axis(model):
    """gamma = 0, no wall friction, no drag: the momentum along x of the fluid and the
    released pad together changes only by the impulse of the fixed bottom pad (sampled
    every step), to round-off, up to velocity Verlet's half-kick at either end (the pad
    takes each step's reflections as a contact force, half before and half after the
    next drift: the half it has not yet taken is momentum in flight, counted here)."""
    sim = Simulation(scenes.parse(RELEASED, overrides=MODELS[model] + [
        "run.steps=900", "fluid.gamma=0.0", "walls.friction=0.0", "output.every=1", "output.checkpoint=100",
        "output.observables=[]"]))
    names = [o.name for o in sim.observables]
    st, pad, walls = sim.state, sim.walls.drive, sim.walls
    sim.advance(200)                         # the pad is released at step 200

    def bottom_field():
        walls.momentum[:] = 0.0
        return walls.forces(st, sim.neighbours, sim.forcefield, sim.integrator)["bottom"][1][0]

    def pad_momentum():
        return pad.mass * pad.v[0] + 0.5 * sim.integrator.dt * pad.f_contact[0]

    p0 = st.vel[:sim.n_fluid, 0].sum() + pad_momentum()
    f0 = bottom_field()
    impulse = 0.0
    for _ in range(600):
        impulse += sim.step()[names.index("force_bottom")][0] * sim.integrator.dt
    assert abs(pad.x[0] - 1.5) > 1e-3          # it moved
    dp = st.vel[:sim.n_fluid, 0].sum() + pad_momentum() - p0
    expect = -(impulse - 0.5 * sim.integrator.dt * (bottom_field() - f0))
    assert dp == pytest.approx(expect, abs=1e-9 * (1 + abs(impulse)))


def test_a_released_run_resumes_bit_for_bit(tmp_path):
    scene = scenes.parse(RELEASED, overrides=["run.steps=800"])
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    simulation.run(scene, a)
    simulation.run(scenes.parse(RELEASED, overrides=["run.steps=500"]), b)   # stopped after the release
    simulation.run(scene, b, resume=True)
    with output.open_run(a) as ha, output.open_run(b) as hb:
        for name in ("pad_position", "pad_velocity", "force_top", "wet_length"):
            assert np.array_equal(output.read_observable(ha, name)[1], output.read_observable(hb, name)[1]), name
        assert np.array_equal(output.read_last_frame(ha)[1], output.read_last_frame(hb)[1])


def test_an_approach_moves_the_held_pad_from_0_to_u0_and_resumes_bit_for_bit(tmp_path):
    """shear.approach_velocity: the held pad starts at u = 0 (the bridge built aligned),
    moves to u0 at the given velocity (the wall moves with that velocity, for the
    thermostat and friction in its frame), rests there and is released from rest; a run
    stopped during the approach resumes bit for bit."""
    over = ["run.steps=500", "shear.approach_velocity=0.1"]          # 1.5 / (0.1 x 0.01): 1,500 steps
    with pytest.raises(scenes.SceneError, match="shear.approach_velocity: .* 1500 steps, more than run.equilibration"):
        scenes.parse(RELEASED, overrides=over)
    with pytest.raises(scenes.SceneError, match="shear.approach_velocity: only for shear.mode = 'released'"):
        scenes.parse(BRIDGE, overrides=["shear.approach_velocity=0.1"])
    over = ["run.steps=500", "shear.approach_velocity=1.0"]          # 150 steps, held to 200, released
    sim = Simulation(scenes.parse(RELEASED, overrides=over))
    pad = sim.walls.drive
    assert pad.x[0] == 0.0 and pad.v[0] == pytest.approx(1.0, abs=1e-9) and "moved from u = 0 to u0 = 1.5" in " ".join(sim.effects())
    sim.advance(100)
    assert pad.x[0] == pytest.approx(1.0, abs=1e-12) and pad.v[0] == pytest.approx(1.0, abs=1e-9)
    sim.advance(60)
    assert pad.x[0] == 1.5 and pad.v[0] == 0.0
    sim.advance(39)
    assert pad.x[0] == 1.5 and pad.v[0] == 0.0
    sim.advance(1)                                                   # step 200: released from rest at u0
    assert pad.x[0] == 1.5 and 0 < abs(pad.v[0]) < 1e-2              # its first half-kick
    sim.advance(100)
    assert pad.x[0] != 1.5
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    simulation.run(scenes.parse(RELEASED, overrides=over), a)
    simulation.run(scenes.parse(RELEASED, overrides=over), b, total_steps=100)     # stopped mid-approach
    simulation.run(scenes.parse(RELEASED, overrides=over), b, resume=True)
    with output.open_run(a) as ha, output.open_run(b) as hb:
        u = output.read_observable(ha, "pad_position")[1][:, 0]
        assert u[0] == pytest.approx(0.1, abs=1e-12) and u[14] == 1.5          # sampled every 10 steps
        for name in ("pad_position", "pad_velocity", "force_top"):
            assert np.array_equal(output.read_observable(ha, name)[1], output.read_observable(hb, name)[1]), name
        assert np.array_equal(output.read_last_frame(ha)[1], output.read_last_frame(hb)[1])


def test_the_pad_is_held_until_the_release_and_drag_and_load_act_only_when_given():
    """With a free gap the released pad moves along z too (the bridge's adhesion, its
    load), from the start: during the hold its gap settles while x stays at u0; without
    one it stays at the gap h."""
    sim = Simulation(scenes.parse(RELEASED, overrides=["run.steps=600", "shear.gap='free'", "pad.load=50.0",
                                                       "pad.damping=5.0", "pad.mass=5000.0"]))
    assert "load 50" in " ".join(sim.effects()) and "damping 5" in " ".join(sim.effects())
    sim.advance(150)                          # held (released at step 200)
    assert sim.walls.drive.x[0] == 1.5 and sim.walls.drive.v[0] == 0.0
    assert sim.walls.drive.x[2] != 0.0 and sim.walls.drive.v[2] != 0.0
    sim.advance(350)
    assert sim.walls.drive.x[0] != 1.5
    free = Simulation(scenes.parse(RELEASED, overrides=["run.steps=600"]))
    assert "load" not in " ".join(free.effects()) and "damping" not in " ".join(free.effects())


def test_the_alignment_of_a_synthetic_trajectory():
    """A trajectory made of a constant-acceleration part (both lines sliding) and a damped
    oscillation about 0: the fitted acceleration, period and the regime order come back."""
    a_true, T_true, tau_true = -0.02, 30.0, 60.0
    t = np.arange(0.0, 200.0, 0.1)
    t1 = math.sqrt(2 * 5.0 / -a_true)                    # from u0 = 5 to 0
    u = np.where(t < t1, 5.0 + 0.5 * a_true * t ** 2,
                 -(-a_true * t1) * T_true / (2 * np.pi) * np.exp(-(t - t1) / tau_true)
                 * np.sin(2 * np.pi * (t - t1) / T_true))
    rng = np.random.default_rng(1)
    a, a_err, _, _ = alignment.fit_constant_force(t, u + rng.normal(0, 1e-3, t.size), t < 0.8 * t1)
    assert a == pytest.approx(a_true, rel=1e-2) and a_err < 1e-3
    T, T_err, tau, _ = alignment.fit_oscillation(t, u, t1, 25.0)
    assert T == pytest.approx(T_true, rel=1e-3) and tau == pytest.approx(tau_true, rel=1e-2)
    wet = np.stack([np.where(t < t1, 9.0, 12.0), np.where(t < 0.5 * t1, 8.0, 12.0)], axis=1)
    assert alignment.first_order(alignment.regimes_measured(wet)) == ["R3", "R2", "R1"]
    # a pad never wetted to its edges is depinned, though its wet length never changes
    never = np.stack([np.full(t.size, 12.0), np.full(t.size, 8.0)], axis=1)
    assert alignment.first_order(alignment.regimes_measured(never)) == ["R1"]
    assert alignment.first_order(alignment.regimes_measured(never, 12.0)) == ["R2"]


def test_the_ode_integrator_meets_the_damped_oscillator_and_the_drag_fit_finds_its_drag():
    """M u'' = -k u - c u': the closed form, to 1e-4 of the amplitude; and fit_drag, started
    from its usual guess, recovers c (an earlier fit stayed at its starting value)."""
    M, k, c = 100.0, 4.0, 3.0
    t = np.arange(0.0, 120.0, 0.1)
    u = alignment.ode_trajectory(t, 2.0, 0.0, M, lambda x: -k * x, c)
    g = c / (2 * M)
    w = math.sqrt(k / M - g ** 2)
    exact = 2.0 * np.exp(-g * t) * (np.cos(w * t) + g / w * np.sin(w * t))
    assert np.max(np.abs(u - exact)) < 2e-4
    c_fit, c_err, _ = alignment.fit_drag(t, exact, 0.0, M, lambda x: -k * x)
    assert c_fit == pytest.approx(c, rel=1e-3) and c_err < 1e-2


def test_half_swings_and_the_small_amplitude_period():
    t = np.arange(0.0, 100.0, 0.01)
    u = 3.0 * np.exp(-t / 40.0) * np.cos(2 * np.pi * t / 10.0)
    sw = alignment.swings(t, u)
    assert len(sw) == 19
    assert all(d == pytest.approx(5.0, abs=0.05) for _, d, _ in sw)
    assert [a for _, _, a in sw] == sorted((a for _, _, a in sw), reverse=True)
    T, T_err, n = alignment.small_period(sw, 1.0)
    assert T == pytest.approx(10.0, abs=0.1) and n == sum(a < 1.0 for _, _, a in sw) >= 2


def test_the_capillary_force_of_a_strip_restores_and_is_odd():
    bridge = {"pad": "strip", "confinement": "topographic", "L": 24.0, "h": 4.0, "theta_bottom": 65.0,
              "theta_top": 50.0, "wall_thickness": 1.0}
    F = alignment.capillary_force(bridge, 7.5, 4.0, 3.0)
    assert F(1.0) < 0 < F(-1.0) and F(1.0) == pytest.approx(-F(-1.0))
    # small u: the elastic slope 2 gamma W / h of the model's first regime
    assert F(0.5) / 0.5 == pytest.approx(-2 * 7.5 * 4.0 / 4.0, rel=0.02)
    assert alignment.capillary_force(dict(bridge, confinement="chemical"), 7.5, 4.0, 3.0) is None


def test_the_state_at_release_reports_the_held_force_and_the_wet_lengths_drift():
    t = np.arange(-200.0, 0.0, 0.1)
    rng = np.random.default_rng(2)
    hold = {"t": t, "F": -40.0 + rng.normal(0.0, 5.0, t.size), "F_conservative": np.full(t.size, -41.0),
            "wet_length": np.stack([np.full(t.size, 38.0), 32.0 + 0.005 * (t - t[0])], axis=1)}
    r = alignment.release_state(hold, 12.0, lambda x: -32.0, None)
    assert r["duration"] == pytest.approx(100.0, abs=0.2)           # the second half of the hold
    assert r["force"] == pytest.approx(-40.0, abs=4 * r["force_err"]) and 0 < r["force_err"] < 1.0
    assert r["force_model"] == -32.0 and r["force_capillary"] is None and r["force_conservative"] == -41.0
    assert r["wet_drift_per_100tau"] == pytest.approx([0.0, 0.5], abs=1e-9)
    assert alignment.release_state({k: v[:10] for k, v in hold.items()}, 12.0, lambda x: -32.0, None) is None


def test_the_drag_fit_through_the_origin_and_its_common_error():
    """dF = -c v at three velocities with their own errors: c and its error come back, the
    free intercept is 0 within its error; the sweep's error, the same under every run,
    adds to c's error as a shift of all three, not averaged down."""
    c_true = 120.0
    runs = [{"velocity": v, "dF": -c_true * v + e, "dF_err_run": 0.5, "dF_err_sweep": 0.0}
            for v, e in ((0.035, 0.3), (0.07, -0.4), (0.14, 0.1))]
    c, c_err, chi2, a, a_err = alignment.drag_fit(runs)
    w = np.array([r["velocity"] for r in runs])
    assert c_err == pytest.approx(0.5 / math.sqrt(np.sum(w * w)), rel=1e-12)
    assert abs(c - c_true) < 2 * c_err and chi2 < 3.0 and abs(a) < 2 * a_err
    common = [dict(r, dF_err_sweep=0.4) for r in runs]
    _, c_err2, *_ = alignment.drag_fit(common)
    shift = 0.4 * np.sum(w) / np.sum(w * w)
    assert c_err2 == pytest.approx(math.hypot(c_err, shift), rel=1e-12)


def test_the_interpolants_weights_and_the_two_swings_window():
    grid = np.array([0.0, 0.5, 1.0, 1.5])
    u = np.array([0.25, 1.0, 2.0, -0.75])                 # |u| beyond the grid is held at its end
    w = alignment._interp_weights(u, grid)
    F = np.array([0.0, -1.0, -3.0, -4.0])
    assert w.sum() == pytest.approx(1.0) and w @ F == pytest.approx(np.mean(np.interp(np.abs(u), grid, F)))
    t = np.arange(0.0, 100.0, 0.01)
    u = 3.0 * np.exp(-t / 40.0) * np.cos(2 * np.pi * t / 10.0)
    tp = alignment.turning_points(t, u)
    assert tp[0] == 0 and t[tp[1]] == pytest.approx(5.0, abs=0.1) and t[tp[2]] == pytest.approx(10.0, abs=0.1)
    assert t[alignment.two_swings_end(t, u)] == pytest.approx(10.0, abs=0.1)
    assert alignment.two_swings_end(t[:600], u[:600]) == 599          # fewer than two swings: the run's end


ALIGNMENT_OPTIONS = ["--velocities", "0.05", "0.1", "--du", "0.5", "--sampling", "200", "--poiseuille-steps",
                     "600", "--jobs", "2", "--quiet"]
# the contract's keys of alignment.json
CONTRACT = ("regime_order", "pull_ratio", "pull_ratio_err", "drag_c", "drag_c_err", "prediction_rms", "period",
            "period_err", "period_from_k", "k", "k1_model")


def test_the_alignment_command_runs_its_parts_and_writes_the_prediction(tmp_path, capsys):
    """`dpdbridge alignment` on a small released bridge (free gap): the driven sweep out
    and back, two drag runs, the viscosity's slit and the released run, each from the
    scene's own bridge; alignment.json with the contract's keys, the pull and k from the
    sweep's branch back, the figure; run again, it skips every finished run and writes the
    same prediction; asked for other runs into the same folder, it refuses in one line
    before it runs anything."""
    import json
    from dpdbridge.commands import cli
    scene = tmp_path / "released.toml"
    scene.write_text(RELEASED.replace("[shear]", '[shear]\ngap = "free"'))
    out = tmp_path / "al"
    args = ["alignment", str(scene), "--out", str(out), "--set", "run.steps=1200"] + ALIGNMENT_OPTIONS
    assert cli.main(args) == 0
    r = json.loads((out / "alignment.json").read_text())
    assert all(k in r for k in CONTRACT), [k for k in CONTRACT if k not in r]
    assert isinstance(r["regime_order"], list) and r["k1_model"] > 0 and math.isfinite(r["drag_c_err"])
    assert [d["velocity"] for d in r["drag_runs"]] == [0.05, 0.1]
    assert r["prediction_rms"] >= 0 and len(r["u_prediction"]) == len(r["u"]) and r["viscosity"] > 0
    assert (out / "alignment.png").stat().st_size > 10_000
    assert r["pull_branch"] == r["k_branch"] == "back" and r["quasi_static"]["back"]["u"][0] == 0.0
    assert r["quasi_static"]["back"]["u"][-1] == r["quasi_static"]["u"][-1]      # the turning point, shared
    assert scenes.parse((out / "scenes" / "sweep.toml").read_text()).shear.sweep == "return"
    for name, mode in (("sweep", "steps"), ("drag_1", "ramp"), ("released", "released")):
        s = scenes.parse((out / "scenes" / f"{name}.toml").read_text())
        assert s.shear.mode == mode and s.shear.gap == "free" and s.geometry.L == 12.0 and s.pad.mass == 500.0
    text = capsys.readouterr().out
    assert "prediction M u'' = F_qs(u) - c u' (nothing fitted; F_qs its branch back from u0)" in text
    stamp = (out / "released.h5").stat().st_mtime_ns
    assert cli.main(args) == 0
    assert (out / "released.h5").stat().st_mtime_ns == stamp
    assert json.loads((out / "alignment.json").read_text())["drag_c"] == r["drag_c"]
    capsys.readouterr()
    other = [a if a != "0.1" else "0.2" for a in args]
    assert cli.main(other) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "drag_2.h5: run from another scene" in err[0] and "shear.velocity" in err[0]


def test_the_alignment_command_refuses_a_scene_that_is_not_released(tmp_path, capsys):
    from dpdbridge.commands import cli
    assert cli.main(["alignment", "quickstart", "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "alignment needs a released bridge" in err[0] and "'steps'" in err[0]



def test_a_heavy_pad_can_keep_a_light_pads_z_inertia():
    """pad.mass_z: the pad's inertia along z alone.  During the hold only z is free, so a
    pad of mass 10^6 with mass_z = 5,000 follows a 5,000 pad's gap bit for bit, where
    one of 10^6 on both axes barely moves; a held gap refuses the key."""
    over = ["run.steps=600", "shear.gap='free'"]

    def gap(*extra):
        sim = Simulation(scenes.parse(RELEASED, overrides=over + list(extra)))
        sim.advance(150)                      # held along x (released at step 200)
        return sim.walls.drive.x[2], " ".join(sim.effects())

    light, _ = gap("pad.mass=5000.0")
    heavy_light_z, said = gap("pad.mass=1000000.0", "pad.mass_z=5000.0")
    heavy, _ = gap("pad.mass=1000000.0")
    assert heavy_light_z == light and "mass 5000 along z" in said
    assert abs(heavy) < 0.05 * abs(light)
    with pytest.raises(scenes.SceneError, match="pad.mass_z: only with shear.gap = 'free'"):
        scenes.parse(RELEASED, overrides=["run.steps=600", "pad.mass_z=5000.0"])
