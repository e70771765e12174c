"""The strip bridge's exact capillary statics (analysis.capillary2d): force from the
energy, the area held, the analytic model's elastic branch while the lines are pinned,
Gibbs' windows, and the sweep's branch."""

import math

import numpy as np
import pytest

from analysis import capillary2d as cap
from analysis import model

L, H = 80.0, 4.0
TB, TT = math.radians(65.0), math.radians(50.0)


@pytest.fixture(scope="module")
def sweep_6550():
    us = np.arange(0.0, 9.51, 0.5)
    return us, cap.sweep(us, L, H, TB, TT, L * H)


def test_at_rest_the_menisci_are_straight():
    s = cap.solve(0.0, L, H, TB, TT, L * H)
    assert abs(s.kappa) < 1e-6
    assert s.Fx == pytest.approx(0.0, abs=1e-6)
    assert s.Fz == pytest.approx(-2.0, abs=1e-5)   # two vertical menisci pull the pad down
    assert s.receded_bottom == s.receded_top == 0.0


def test_area_is_held_and_states_exist(sweep_6550):
    us, states = sweep_6550
    assert all(s is not None for s in states)
    for s in states:
        assert s.area == pytest.approx(L * H, rel=1e-9)


def test_elastic_branch_is_the_models_F1_while_pinned(sweep_6550):
    us, states = sweep_6550
    pinned = [s for s in states if s.receded_bottom == 0 and s.receded_top == 0 and s.u > 0]
    assert len(pinned) >= 3
    for s in pinned:
        assert s.Fx == pytest.approx(float(model.F1(s.u, H)), abs=1e-6)
    # and the first receding line leaves its edge near the model's u1 = h cot(theta_max)
    first = next(s.u for s in states if s.receded_bottom > 0)
    assert abs(first - float(model.u1(H, TB, TT))) <= 0.5


@pytest.mark.parametrize("u", [0.7, 2.5, 4.0, 4.6, 5.5, 7.0, 9.0])
def test_force_is_minus_the_energy_gradient(u):
    """Virtual work: the tension and pressure force on the top pad equals -dE/du at held
    area, in every configuration the sweep passes (pinned, receded, overflowed)."""
    us = np.r_[np.arange(0.0, u - 0.01, 0.25), [u - 1e-4, u, u + 1e-4]]
    a, b, c = cap.sweep(us, L, H, TB, TT, L * H)[-3:]
    assert a.configs == b.configs == c.configs
    assert b.Fx == pytest.approx(-(c.energy - a.energy) / 2e-4, abs=2e-4)


def test_angles_stay_in_gibbs_windows(sweep_6550):
    _, states = sweep_6550
    for s in states:
        # receding lines: at their angle if receded, above it if pinned
        assert s.angles["bottom_rear"] >= 65.0 - 1e-6
        assert s.angles["top_front"] >= 50.0 - 1e-6
        if s.receded_bottom > 0:
            assert s.angles["bottom_rear"] == pytest.approx(65.0, abs=1e-6)
        assert 0.0 <= s.overflow_bottom <= 1.0 + 1e-12 and 0.0 <= s.overflow_top <= 1.0 + 1e-12


def test_held_area_keeps_the_wetter_line_pinned(sweep_6550):
    """What the analytic model misses on a strip: sliding the bottom line shrinks the
    area between straight menisci, so with the area held the pressure rises, the
    menisci bulge and the 50-degree line stays at its edge well past u2 = h cot 50."""
    us, states = sweep_6550
    u2 = float(model.u2(H, TB, TT))
    late = [s for s in states if s.u > u2 + 2.0]
    assert late and all(s.receded_top == 0.0 for s in late)
    assert all(s.kappa > 0 for s in late)
    # the force passes the model's sliding plateau -(cos 65 + cos 50)
    assert min(s.Fx for s in late) < -(math.cos(TB) + math.cos(TT)) - 0.15


def test_equal_angles_are_symmetric():
    """theta_b = theta_t: the two receding lines recede alike (the problem is symmetric
    under a half turn)."""
    t = math.radians(60.0)
    us = np.arange(0.0, 5.01, 0.5)
    for s in cap.sweep(us, 40.0, H, t, t, 40.0 * H):
        assert s.receded_bottom == pytest.approx(s.receded_top, abs=1e-6)
