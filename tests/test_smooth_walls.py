"""Smooth walls (walls.model = 'smooth', the default): a uniform continuum acting through
the MDPD law integrated over each solid (dpdbridge.smooth_walls)."""

import math

import numpy as np
import pytest

from dpdbridge import scene as scenes, simulation, smooth_walls, solids, wallfield
from dpdbridge.forcefield import Fluid, ForceField, State
from dpdbridge.geometry import Solid
from dpdbridge.neighbours import NeighbourList
from dpdbridge.simulation import Simulation

from test_walls import BRIDGE, DROPLET, fluid_inside

BOX = np.array([8.0, 8.0, 8.0])
PERIODIC = np.array([True, True, True])


def _system(pos, solid="pad", B=25.0):
    """A few fluid particles near a smooth solid: a pad (a box), a plate (spanning x and
    y), or a chemically patterned plate (its pad region more attractive)."""
    A = np.array([[-40.0, -30.0, -20.0], [-30.0, 0.0, 0.0], [-20.0, 0.0, 0.0]])
    fluid = Fluid(A=A, B=B, species=("liquid", "pad", "around"))
    if solid == "pad":
        sol = Solid("pad", np.array([2.0, 2.5, 1.0]), np.array([4.0, 5.0, 3.0]), np.array([False, False, False]))
    else:
        sol = Solid("pad", np.array([0.0, 0.0, 1.0]), np.array([8.0, 8.0, 3.0]), np.array([True, True, False]))
    spec = ("pad", "around", (2.0, 4.0, (2.5, 5.0))) if solid == "chemical" else "pad"
    n = pos.shape[0]
    walls = smooth_walls.SmoothWalls([(sol, spec)], n, BOX, PERIODIC, fluid, {"pad": -30.0, "around": -20.0}, 2.0,
                                     0.0)
    st = State(pos=pos.copy(), vel=np.zeros((n, 3)), species=np.zeros(n, dtype=np.int64), tag=np.arange(n))
    ff = ForceField(fluid, BOX, PERIODIC, 1, walls=walls)
    nl = NeighbourList(BOX, PERIODIC, 1.0, 0.3)
    nl.build(st.pos)
    return st, ff, nl


def _near_edges_and_corners(seed):
    rng = np.random.default_rng(seed)
    corner = np.array([4.3, 5.2, 3.4]) + rng.random((5, 3)) * 0.9 - 0.45    # round the corner (4, 5, 3)
    return np.vstack([corner, [3.0, 5.5, 2.0], [1.6, 3.0, 2.0], [3.0, 3.0, 3.6], [4.1, 3.7, 2.9]])


@pytest.mark.parametrize("chemical", [False, True])
def test_the_force_is_minus_the_gradient_of_the_energy(chemical):
    """Finite differences of the total potential energy (pairs, many-body with the wall's
    density, the wall's attraction and linear term) against the forces, for particles
    near a pad's faces, edges and corners, or above a pad region's edges on a plate."""
    pos = _near_edges_and_corners(3) if not chemical else np.array(
        [[2.1, 3.0, 3.3], [3.9, 4.9, 3.5], [2.0, 2.5, 3.2], [5.0, 5.0, 3.9], [1.7, 4.2, 3.1], [3.0, 3.4, 3.6]])
    st, ff, nl = _system(pos, "chemical" if chemical else "pad")
    ff.compute(st, nl)
    force = st.force.copy()
    h = 1e-6
    for i in range(pos.shape[0]):
        for d in range(3):
            e = []
            for sign in (1, -1):
                st.pos[i, d] = pos[i, d] + sign * h
                e.append(ff.potential_energy(st, nl))
            st.pos[i, d] = pos[i, d]
            assert -(e[0] - e[1]) / (2 * h) == pytest.approx(force[i, d], abs=1e-6 * (1 + abs(force[i, d])))


@pytest.mark.parametrize("solid", ["pad", "plate", "chemical"])
def test_the_fields_kernel_is_the_box_integrals_particle_by_particle(solid):
    """`smooth_walls.fields` (which skips the boxes a particle lies beyond the support of,
    and passes the tables as arrays) against `wallfield.box_integral` called point by
    point: the same density, field gradients, friction weights and energy, to the bit,
    at points inside the support, on its edge, beyond it and across the periodic box."""
    rng = np.random.default_rng(7)
    pos = np.vstack([rng.random((300, 3)) * BOX,
                     [[3.0, 3.0, 3.0 + 0.75], [3.0, 3.0, 3.0 + 1.0], [4.0 + 1.0, 3.0, 2.0], [7.9, 0.1, 3.2]]])
    st, ff, nl = _system(pos, solid)
    w = ff.walls
    w.gamma_w = 1.0     # so that the friction's weights are written too
    w.weight = np.empty((pos.shape[0], 1))
    w.gc, w.gd = np.empty((pos.shape[0], 1, 3)), np.empty((pos.shape[0], 1, 3))
    rho, energy = np.zeros(pos.shape[0]), np.empty(pos.shape[0])
    w._fields(st, rho, energy)
    f = w.fluid
    for i, p in enumerate(pos):
        def image(lo, hi, spans):
            return np.array([smooth_walls._near_image(p[d], lo[d], hi[d], BOX[d], PERIODIC[d], spans[d])
                             for d in range(3)])
        q = image(w.lo[0], w.hi[0], w.s_spans[0])
        idd, *gd = wallfield.box_integral(w.tab_c, *q, w.lo[0], w.hi[0], w.s_spans[0], f.r_d)
        gc, weight = np.zeros(3), 0.0
        e = 0.5 * f.B * f.r_d * w.rho_s * w.rho_w * idd
        for k in range(len(w.r_amp)):
            q = image(w.r_lo[k], w.r_hi[k], w.r_spans[k])
            ic, *g = wallfield.box_integral(w.tab_c, *q, w.r_lo[k], w.r_hi[k], w.r_spans[k], f.r_c)
            a = w.r_amp[k] * w.rho_w * 0.5 * f.r_c
            gc += a * np.array(g)
            weight += w.rho_w * ic
            e += a * ic
        assert rho[i] == w.rho_norm * w.rho_w * idd
        assert np.array_equal(w.gd[i, 0], w.rho_w * np.array(gd)) and np.array_equal(w.gc[i, 0], gc)
        assert w.weight[i, 0] == weight and energy[i] == pytest.approx(e, rel=1e-15, abs=1e-300)


def test_a_flat_wall_gives_the_half_space_closed_forms():
    """Above a plate spanning x and y, a particle's wall density and attraction energy
    are the closed forms rho_w (1 - v)^4 (2 + 3v)/4 and A_sw rho_w pi (1 - z)^4 (2 + 3z)/60
    (z the height above the face, v = z / r_d), and its field force is normal to it."""
    for z in (0.05, 0.3, 0.6, 0.74):
        st, ff, nl = _system(np.array([[4.2, 3.3, 3.0 + z]]), solid="plate", B=0.0)
        rho = np.zeros(1)
        ff.walls.add_density(st, rho)
        v = z / 0.75
        assert rho[0] == pytest.approx(2.0 * (1 - v) ** 4 * (2 + 3 * v) / 4, rel=1e-7)
        assert ff.walls.energy(st) == pytest.approx(-30.0 * 2.0 * np.pi * (1 - z) ** 4 * (2 + 3 * z) / 60, rel=1e-7)
        ff.compute(st, nl)
        assert st.force[0, 0] == 0.0 and st.force[0, 1] == 0.0 and st.force[0, 2] < 0   # drawn to the wall


def test_specular_reflection_keeps_the_tangential_velocity():
    sol = Solid("s", np.array([0.0, 0.0, 0.0]), np.array([2.0, 2.0, 1.0]), np.array([False, False, False]))
    w = solids.Walls([sol], 1, [10.0, 10.0, 10.0], [True, True, True])
    w.svel[0] = [0.5, 0.0, 0.2]
    pos = np.array([[1.0, 1.0, 0.9], [5.0, 5.0, 5.0]])
    vel = np.array([[0.2, 0.1, -1.0], [0.0, 0.0, 0.0]])
    assert solids._reflect(pos, vel, 1, w.lo, w.hi, w.faces, w.svel, w.box, w.periodic, w.momentum, True, np.zeros((2, 3)), 0.01) == 0
    assert pos[0] == pytest.approx([1.0, 1.0, 1.1])
    assert vel[0] == pytest.approx([0.2, 0.1, 1.4])          # v_z -> 2 V_z - v_z, v_x and v_y kept
    assert w.momentum[0] == pytest.approx([0.0, 0.0, -2.4])


def test_a_smooth_solid_has_no_wall_particles_and_no_wall_pairs():
    sim = Simulation(scenes.parse(BRIDGE))
    assert isinstance(sim.walls, smooth_walls.SmoothWalls)
    assert sim.n_fluid == sim.state.n and sim.neighbours.solid_from is None
    assert "smooth walls" in " ".join(sim.effects())


def test_a_frictionless_wall_draws_no_random_numbers(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("the wall friction ran")

    monkeypatch.setattr(smooth_walls, "friction", boom)
    sim = Simulation(scenes.parse(DROPLET, overrides=["walls.friction=0.0"]))
    sim.advance(20)
    assert not any("friction" in e for e in sim.effects())


def test_energy_is_conserved_with_walls_and_its_error_scales_as_dt_squared():
    """gamma = 0, no wall friction, from one thermalised droplet: the total energy
    (kinetic, pairs, many-body with the walls' density, the walls' fields) drifts and
    wanders by amounts that fall as dt^2 (16x for dt / 4; dt would give 4x), the
    reflections at the face included (their velocity correction for the step's force:
    solids._reflect).  Measured: drift 3.2e-3 and 1.2e-4 per particle over 2 time units,
    rms 1.2e-3 and 4.6e-5, at dt = 0.01 and 0.0025."""
    base = ["walls.friction=0.0", "wetting.A_sw=-45.0", "output.observables=[]", "run.steps=100000"]
    thermal = Simulation(scenes.parse(DROPLET, overrides=base))
    thermal.advance(1500)
    st0 = thermal.state
    rms, drift = {}, {}
    for dt in (0.01, 0.0025):
        st = State(pos=st0.pos.copy(), vel=st0.vel.copy(), species=st0.species.copy(), tag=st0.tag.copy())
        sim = Simulation(scenes.parse(DROPLET, overrides=base + ["fluid.gamma=0.0", f"run.dt={dt}"]), state=st,
                         layout={"wall": (st.n, st.n)})
        e = []
        every = int(round(0.05 / dt))
        for k in range(int(round(2.0 / dt))):
            sim.step()
            if (k + 1) % every == 0:
                e.append(0.5 * float((st.vel ** 2).sum()) + sim.forcefield.potential_energy(st, sim.neighbours))
        e = np.array(e) / st.n
        rms[dt] = e.std()
        drift[dt] = abs(e[-5:].mean() - e[:5].mean())
    assert drift[0.01] < 1e-2 and rms[0.01] < 5e-3
    assert drift[0.0025] < drift[0.01] / 9 and rms[0.0025] < rms[0.01] / 9


@pytest.mark.parametrize("integrator", ["shardlow", "mvv"])
def test_newtons_third_law_between_fluid_and_solid(integrator):
    """Sampling the wall's full force every step (field forces, reflections, friction),
    the fluid's momentum change is minus the impulse the wall took, to round-off, up to
    velocity Verlet's half-kick at either end."""
    sim = Simulation(scenes.parse(DROPLET, overrides=["output.every=1", "output.checkpoint=100",
                                                      f"run.integrator={integrator!r}"]))
    walls, st = sim.walls, sim.state

    def field_force():
        walls.momentum[:] = 0.0
        walls.friction_impulse = None
        return walls.forces(st, sim.neighbours, sim.forcefield, sim.integrator)["wall"][1]

    f_start = field_force()
    p0 = st.vel.sum(axis=0)
    total = np.zeros(3)
    names = [o.name for o in sim.observables]
    for _ in range(200):
        values = sim.step()
        total += values[names.index("force_wall")]
    dt = sim.integrator.dt
    f_end = field_force()
    dp = st.vel.sum(axis=0) - p0
    expect = -dt * total + 0.5 * dt * (f_end - f_start)
    assert dp == pytest.approx(expect, abs=1e-9 * (1 + np.abs(dt * total).max()))


def test_a_flat_smooth_wall_exerts_no_tangential_force_on_a_resting_liquid(tmp_path):
    """The conservative force of a flat wall is normal to it exactly; the friction's
    tangential part averages to zero within its error bar."""
    from dpdbridge.analysis.blocking import block_average
    from dpdbridge import output

    path = tmp_path / "d.h5"
    simulation.run(scenes.parse(DROPLET, overrides=["run.steps=1500", "run.equilibration=500"]), path)
    with output.open_run(path) as h5:
        cons = output.read_observable(h5, "force_wall_conservative")[1]
        full = output.read_observable(h5, "force_wall")[1]
    assert np.abs(cons[:, :2]).max() == 0.0
    for d in (0, 1):
        b = block_average(full[:, d])
        assert abs(b.mean) < 4 * b.err and b.err > 0


@pytest.mark.parametrize("model", ["smooth", "particles"])
def test_no_fluid_inside_a_pad_moving_fast_and_hot(model):
    sim = Simulation(scenes.parse(BRIDGE, overrides=[f"walls.model={model!r}", "fluid.kT=2.0",
                                                     "run.temperature_tolerance=0.5", "shear.move_velocity=2.0"]))
    worst = 0
    for _ in range(60):
        sim.advance(10)
        worst = max(worst, fluid_inside(sim))
    assert worst == 0


@pytest.mark.slow
def test_a_smooth_wall_droplet_advances_and_recedes_to_the_same_angle(tmp_path):
    """The test that the smooth wall is ideal: at A_sw = -45 a droplet spreading from a
    120-degree cap and one retracting from a flat 10-degree cap reach the same angle within
    2 degrees (the calibration's settings, walls.friction = 1 to move the line faster:
    the friction changes the dynamics, not the angle; about 6 CPU-minutes)."""
    from dpdbridge.analysis import droplet

    from dpdbridge import INPUTS

    angles = []
    for start in (120.0, 10.0):
        path = tmp_path / f"from_{start:g}.h5"
        scene = scenes.parse((INPUTS / "droplet.toml").read_text(), overrides=[
            "wetting.A_sw=-45.0", "walls.friction=1.0", f"geometry.initial_angle={start}", "run.steps=40000",
            "run.equilibration=15000", "output.checkpoint=5000"])
        simulation.run(scene, path)
        r = droplet.analyze(path, discard=15000)
        assert r["converged"] is not False, f"from {start} deg: still moving"
        angles.append(r["contact_angle"])
    assert abs(angles[0] - angles[1]) < 2.0, angles


def test_the_nonrandom_pad_force_has_the_full_forces_mean_and_far_less_noise():
    """force_top_nonrandom (a pad driven through the liquid on smooth walls with friction):
    the conservative force plus the friction's expected momentum, so its mean over a run is
    force_top's within the latter's error, and its scatter is much smaller (the friction's
    random kicks are gone); a u-step sweep, or walls without friction, do not record it."""
    sim = Simulation(scenes.parse(BRIDGE, overrides=[
        "shear.mode='ramp'", "shear.velocity=0.05", "run.equilibration=200", "output.every=10"]))
    assert "force_top_nonrandom" in [o.name for o in sim.observables]
    names = [o.name for o in sim.observables]
    full, nonrandom = [], []
    sim.advance(200)
    for _ in range(2000):
        row = sim.step()
        if row is not None:
            full.append(row[names.index("force_top")][0])
            nonrandom.append(row[names.index("force_top_nonrandom")][0])
    full, nonrandom = np.array(full), np.array(nonrandom)
    assert len(full) >= 150
    err = full.std() / math.sqrt(len(full))
    assert abs(full.mean() - nonrandom.mean()) < 3 * err
    assert nonrandom.std() < 0.5 * full.std()
    for over in ([], ["shear.mode='ramp'", "shear.velocity=0.05", "walls.friction=0.0"]):
        sim = Simulation(scenes.parse(BRIDGE, overrides=over))
        assert "force_top_nonrandom" not in [o.name for o in sim.observables]
