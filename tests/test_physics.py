"""Statistical and conservation checks on small systems (each a few seconds)."""

import copy
import math

import numpy as np
import pytest
from scipy import stats

from dpdbridge.simulation import Simulation

from conftest import make_scene


def test_total_momentum_is_conserved_to_round_off():
    sim = Simulation(make_scene())
    p0 = sim.state.vel.sum(axis=0)
    sim.advance(200)
    assert np.abs(sim.state.vel.sum(axis=0) - p0).max() < 1e-10


def _equilibrated_state():
    """The random start has overlaps far from equilibrium: thermalise it first."""
    sim = Simulation(make_scene(["run.seed=3"]))
    sim.advance(300)
    return sim.state


def _energy_series(state, dt, t_total=2.0):
    st = copy.deepcopy(state)
    st.force = None
    sim = Simulation(make_scene(["fluid.gamma=0", f"run.dt={dt}"]), state=st)
    sim.integrator.initial_forces(sim.state, sim.neighbours)
    nl, ff = sim.neighbours, sim.forcefield
    e = []
    for _ in range(int(t_total / dt)):
        sim.step()
        v = sim.state.vel
        e.append(0.5 * np.einsum("ij,ij->", v, v) + ff.potential_energy(sim.state, nl))
    return np.array(e) / sim.state.n


def test_nve_energy_is_conserved_and_the_error_scales_as_dt_squared():
    """gamma = 0, Warren kernel: U = sum A r_c w_c^2/2 + sum (pi B r_d^4/30) rho^2 is the potential.

    Velocity Verlet's energy error is O(dt^2): dt / 4 divides the rms deviation by ~16.
    """
    errs = {}
    state = _equilibrated_state()
    for dt in (0.01, 0.0025):
        e = _energy_series(state, dt)
        errs[dt] = np.sqrt(np.mean((e - e.mean()) ** 2))
        drift = abs(e[-1] - e[0])
        assert drift < 2e-3, f"energy per particle drifted by {drift:g} at dt={dt}"
    ratio = errs[0.01] / errs[0.0025]
    assert 9 < ratio < 28, f"energy error ratio {ratio:.2f} for dt 0.01/0.0025 (expected ~16)"


def test_maxwell_velocity_distribution():
    """One snapshot's 3N velocity components against N(0, kT/m) by Kolmogorov-Smirnov.

    The test fails when p < 1e-3: a false-alarm rate of 0.1 % for a correct engine
    (components of one snapshot are independent up to the momentum constraint, which
    removes 3 of 3N degrees of freedom).
    """
    sim = Simulation(make_scene(["box.size=[7.0, 7.0, 7.0]", "run.seed=11"]))
    sim.advance(400)
    v = sim.state.vel.ravel()
    ks = stats.kstest(v, "norm")
    assert ks.pvalue > 1e-3, f"KS p = {ks.pvalue:.2g}"
    T = np.mean(sim.state.vel ** 2) * 3 * sim.state.n / (3 * sim.state.n - 3)
    assert abs(T - 1.0) < 4 * math.sqrt(2 / (3 * sim.state.n))


def test_maxwell_test_can_fail():
    """With as many samples the KS test rejects a Gaussian at 1.3 kT and a uniform
    distribution of unit variance; the temperature check rejects 1.1 kT."""
    rng = np.random.default_rng(0)
    n = 3 * 2075
    assert stats.kstest(rng.normal(scale=math.sqrt(1.3), size=n), "norm").pvalue < 1e-3
    assert stats.kstest(rng.uniform(-math.sqrt(3), math.sqrt(3), size=n), "norm").pvalue < 1e-3
    assert abs(np.mean(rng.normal(scale=math.sqrt(1.1), size=n) ** 2) - 1.0) > 4 * math.sqrt(2 / n)
