r"""Analytic quasi-static model of the lateral capillary force of a liquid bridge.

Implements every equation of M. Mastrangeli, G. Arutinov, E. C. P. Smits and
P. Lambert, "Modeling capillary forces for large displacements", Microfluid.
Nanofluid. 18, 695–708 (2015) ("the paper" below), with its typesetting slips read
as in docs/model.md, "Reading the paper's equations".

Geometry (paper's Fig. 1, 1-D model): two identical pads of side ``L``, gap ``h``;
the top pad is displaced by ``u`` along x. Bottom pad spans ``[0, L]``, top pad
``[u, L + u]``. The meniscus has four sides; the two perpendicular ones carry the
lateral force:

* the **rear** side runs from the bottom pad's rear edge to the top pad's rear edge.
  Its bottom end subtends the *acute* edge angle ``pi/2 - alpha`` and unpins (recedes
  on the bottom pad) when that reaches ``theta_b``, i.e. at ``u = h cot theta_b``.
  Its top end subtends the *obtuse* edge angle ``pi/2 + alpha`` (overflow risk);
* the **front** side runs from the bottom pad's front edge (obtuse, overflow risk)
  to the top pad's front edge (acute, unpins at ``u = h cot theta_t``);

``alpha = atan(u/h)`` is the side's inclination from the vertical while both its
ends are pinned (elastic response). Once an end slides, the side keeps the
inclination it had at that moment (sliding response).

Conventions
-----------
* Lengths in any one unit (the caller's); every length returned is in that unit.
* Angles in **radians**.
* Surface tension ``gamma`` is a prefactor and is divided out: forces are returned
  as ``F/(gamma L)`` (dimensionless), stiffnesses as ``k/(gamma L)`` (1/length),
  energies as ``E/(gamma L)`` (length), all per unit length of contact line of the
  1-D model. Multiply by ``gamma * L`` (square pads, as in the paper) or by
  ``gamma * W`` (per width ``W`` of a strip) to get physical values.
* ``F`` is the lateral force on the top pad; it is restoring, i.e. negative for
  ``u > 0``. The model is written for ``u >= 0``; for ``u < 0`` the mirror symmetry
  of the pads gives ``F(-u) = -F(u)``, ``E(-u) = E(u)``, ``k(-u) = k(u)`` and that
  is what the piecewise functions return.
* At a regime bound the left-hand regime is taken (``u <= u1`` is R1, ...). ``E`` and
  ``F`` are continuous there; ``k`` jumps (eqs. 13–15).
* Energies are "up to a constant" (paper): here ``E(0) = 0``, i.e. ``E - E0``.

Paper slips resolved (docs/model.md)
------------------------------------
* eqs. 13, 14, 16: ``sqrt(h+2+u^2)`` read as ``sqrt(h^2 + u^2)``;
* eq. 15: ``F3 = -dE3/du`` (the text writes E2); same for eq. 17 (E3of);
* eq. 5: both lines are the one inequality ``theta_min + theta_max >= pi/2``;
* eq. 12 diverges when an angle is 0 (cot 0 = inf); the paper's Table I has a 0°–0°
  row nonetheless. Here ``u_max = L/10`` whenever eq. 12 is infinite (any angle 0),
  i.e. the geometric "u << L" bound that remains when no contact line unpins.
  Eq. 12 is used unchanged otherwise (it grows without bound as an angle -> 0);
* overflow onset ``u_of`` (not written out in the paper): the obtuse edge angle
  ``pi/2 + atan(u/h)`` reaches the advancing angle of the surface beyond the edge:
  ``u_of = -h cot theta_of`` for chemical confinement (flat surroundings with
  ``theta_of > pi/2``), ``u_of = h tan theta`` for a vertical topographic step
  (Gibbs, eq. 4 with ``phi = pi/2``). Our derivation, to be tested against
  simulation.

Overflow handling
-----------------
* Topographic confinement (the paper's main text): overflow is only *flagged*
  (eq. 5, ``overflow_free``); F is still eq. 2, as the paper itself does for the
  0°–0° and 65°–10° rows of Table I that violate eq. 5.
* Chemical confinement of the bottom pad (``theta_of_b``, the paper's
  ``theta_b^of``, eqs. 16–17): the bottom pad's front contact line advances onto the
  surroundings at ``u_of`` when ``u_of < h cot theta_t`` (otherwise the front side
  unpins from the top pad first and no overflow ever happens). This gives
  ``R2of`` (rear side still elastic, eq. 16) and ``R3of`` (rear side sliding on the
  bottom pad, eq. 17). ``theta_of_t`` does the same for the top pad's surroundings
  (rear side; "energetically equivalent", paper). If both sides overflow the regime
  is labelled ``R3of2`` (``F = 2 gamma L cos theta_of``); that case is not in the
  paper.

Outside the paper's assumptions
-------------------------------
The paper assumes ``0 <= theta < pi/2`` (partial wetting, straight sides). Angles in
``[pi/2, pi)`` are accepted and give the formal continuation of the same formulas
(a side with ``theta >= pi/2`` slides from ``u = 0``), which is not physical: the
real meniscus bulges. :func:`within_paper_assumptions` says which case applies.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

__all__ = [
    "cot", "young_dupre_cos", "theta_of_gibbs",
    "theta_max", "theta_min", "u1", "u2", "regime_bounds", "du_dtheta",
    "overflow_conditions", "overflow_free_topographic",
    "u_of_chemical", "u_of_topographic",
    "h_prime", "h_double_prime", "u_max",
    "F_el", "F_sl",
    "E0", "E1", "E2", "E3", "F1", "F2", "F3", "k1", "k2", "k3",
    "F2of", "F3of", "k2of", "k3of",
    "side_limits", "force", "stiffness", "energy", "regime",
    "within_paper_assumptions", "ModelCurve", "curve",
]

# u_max = L/10 when eq. 12 diverges (an angle is exactly 0): see "Paper slips resolved".
UMAX_FALLBACK_FRACTION = 0.1


# --------------------------------------------------------------------------- helpers
def cot(theta):
    """cot(theta) with cot(0) = +inf exactly (no warning); theta in radians."""
    theta = np.asarray(theta, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.cos(theta) / np.sin(theta)
    out = np.where(theta == 0.0, np.inf, out)
    return out[()] if out.ndim == 0 else out


def _scalar(x):
    x = np.asarray(x, dtype=float)
    return x[()] if x.ndim == 0 else x


def _rho(u, h):
    """sqrt(h^2 + u^2): length of the unit-width side over the gap (eqs. 7, 13)."""
    return np.hypot(h, u)


# ----------------------------------------------------------------- eqs. 1, 3, 4, 5
def young_dupre_cos(gamma_sv, gamma_sl, gamma):
    r"""Eq. 1 (Young–Dupré): ``cos theta = (gamma_sv - gamma_sl)/gamma``. Any one unit."""
    return _scalar((np.asarray(gamma_sv, float) - np.asarray(gamma_sl, float))
                   / np.asarray(gamma, float))


def theta_of_gibbs(theta, phi=np.pi / 2):
    r"""Eq. 4 (Gibbs' criterion): overflow edge angle ``theta_of = theta + pi - phi`` [rad].

    ``phi`` is the slope angle of the pad's edge (``pi/2``: vertical step, the paper's
    topographic case, giving ``theta + pi/2``).
    """
    return _scalar(np.asarray(theta, float) + np.pi - np.asarray(phi, float))


def theta_max(theta_b, theta_t):
    """``max(theta_t, theta_b)`` [rad] (paper, after eq. 1)."""
    return _scalar(np.maximum(theta_b, theta_t))


def theta_min(theta_b, theta_t):
    """``min(theta_t, theta_b)`` [rad] (paper, after eq. 1)."""
    return _scalar(np.minimum(theta_b, theta_t))


def u1(h, theta_b, theta_t):
    """Eq. 3: ``u1 = h cot theta_max``, end of R1 (first unpinning). Unit of ``h``.

    ``+inf`` when ``theta_max = 0`` (perfect wetting: no unpinning).
    """
    return _scalar(np.asarray(h, float) * cot(theta_max(theta_b, theta_t)))


def u2(h, theta_b, theta_t):
    """Eq. 3: ``u2 = h cot theta_min``, end of R2 (second unpinning). Unit of ``h``.

    ``+inf`` when ``theta_min = 0``. ``u2 = u1`` when ``theta_b = theta_t`` (R2 vanishes).
    """
    return _scalar(np.asarray(h, float) * cot(theta_min(theta_b, theta_t)))


def regime_bounds(h, theta_b, theta_t):
    """Eq. 3: ``(u1, u2)``."""
    return u1(h, theta_b, theta_t), u2(h, theta_b, theta_t)


def du_dtheta(h, theta):
    r"""Sensitivity of a bound ``u_i = h cot theta`` to its angle (Sect. III):
    ``d u_i / d theta = -h / sin^2 theta`` [unit of h per radian]."""
    theta = np.asarray(theta, float)
    with np.errstate(divide="ignore"):
        return _scalar(-np.asarray(h, float) / np.sin(theta) ** 2)


def overflow_conditions(theta_b, theta_t):
    r"""Eq. 5, both lines as printed, for topographic confinement with vertical sides.

    Returns ``(r1_to_r2, r2_to_r3)``:
    ``theta_min >= pi/2 - theta_max`` and ``theta_max >= pi/2 - theta_min``.
    They are one and the same inequality, ``theta_b + theta_t >= pi/2`` (docs/model.md).
    A tolerance of 1e-12 rad absorbs rounding at equality (e.g. 45°–45°).
    """
    tmax, tmin = theta_max(theta_b, theta_t), theta_min(theta_b, theta_t)
    tol = 1e-12
    return (_scalar(tmin >= np.pi / 2 - tmax - tol),
            _scalar(tmax >= np.pi / 2 - tmin - tol))


def overflow_free_topographic(theta_b, theta_t):
    """Eq. 5 combined: True when no overflow happens over vertical pad sides."""
    a, b = overflow_conditions(theta_b, theta_t)
    return _scalar(np.logical_and(a, b))


def u_of_chemical(h, theta_of):
    r"""Overflow onset over a chemical (wetting-contrast) edge (docs/model.md):
    ``u_of = h tan(theta_of - pi/2) = -h cot theta_of`` (unit of ``h``).

    The obtuse edge angle ``pi/2 + atan(u/h)`` reaches the surroundings' advancing
    angle ``theta_of`` (> pi/2). Not written out in the paper (eqs. 16–17 use it).
    """
    return _scalar(-np.asarray(h, float) * cot(theta_of))


def u_of_topographic(h, theta):
    r"""Overflow onset over a vertical step (Gibbs, eq. 4 with phi = pi/2; docs/model.md):
    ``u_of = h tan theta`` where ``theta`` is the angle of the pad whose obtuse edge
    is considered (bottom pad: front edge; top pad: rear edge). Unit of ``h``."""
    return _scalar(np.asarray(h, float) * np.tan(np.asarray(theta, float)))


# ----------------------------------------------------------------- eqs. 9, 11, 12
def h_prime(u, L, h, theta_b, theta_t):
    r"""Eq. 9: gap in R2 from volume conservation, ``h' = h L / (L - (u - u1)/2)``.

    The model then uses ``h' ~= h`` (valid for ``u << 2L + u1``).
    """
    u = np.asarray(u, float)
    return _scalar(h * L / (L - (u - u1(h, theta_b, theta_t)) / 2.0))


def h_double_prime(u, L, h, theta_b, theta_t):
    r"""Eq. 11: gap in R3, ``h'' = h L / (L - (u - (u1 + u2)/2))``.

    ``h'' ~= h`` for ``u << L + (u1 + u2)/2``; this sets ``u_max`` (eq. 12).
    """
    u = np.asarray(u, float)
    a, b = regime_bounds(h, theta_b, theta_t)
    return _scalar(h * L / (L - (u - (a + b) / 2.0)))


def u_max(L, h, theta_b, theta_t, fallback_fraction=UMAX_FALLBACK_FRACTION):
    r"""Eq. 12: ``u_max = [L + (h/2)(cot theta_b + cot theta_t)] / 10``. Unit of ``L``.

    Eq. 12 diverges when an angle is 0; then ``u_max = fallback_fraction * L``
    (``L/10`` by default: the purely geometric bound ``u << L``; docs/model.md).
    """
    cb, ct = cot(theta_b), cot(theta_t)
    L = np.asarray(L, float)
    val = (L + 0.5 * np.asarray(h, float) * (cb + ct)) / 10.0
    return _scalar(np.where(np.isfinite(val), val, fallback_fraction * L))


# ------------------------------------------------------------------ side forces
def F_el(u, h):
    """Elastic force of one perpendicular side (text before eq. 2), divided by gamma L:
    ``u / sqrt(h^2 + u^2)`` (magnitude; dimensionless)."""
    u = np.asarray(u, float)
    return _scalar(u / _rho(u, h))


def F_sl(theta):
    """Sliding force of one perpendicular side (text before eq. 2), divided by gamma L:
    ``cos theta`` (magnitude; dimensionless)."""
    return _scalar(np.cos(np.asarray(theta, float)))


# ----------------------------------------------------- eqs. 6–8, 10: energies
# All E here are E/(gamma L) with E0 = 0 as the arbitrary constant (unit: length).
def E0(h):
    r"""Eq. 6: energy of the equilibrium state, ``E0 = L^2(g_sl^t + g_sl^b) + 4 V gamma/L``.

    Used as the reference constant: returns 0 (same shape as ``h``)."""
    return _scalar(np.zeros_like(np.asarray(h, float)))


def E1(u, h):
    r"""Eq. 7: ``E1 - E0 = -2 V gamma/L + 2 gamma L sqrt(h^2+u^2)``, with ``V = L^2 h``:
    ``(E1 - E0)/(gamma L) = 2 (sqrt(h^2+u^2) - h)`` [length]. Valid 0 <= u <= u1;
    defined for all u (purely elastic model)."""
    u = np.asarray(u, float)
    return _scalar(2.0 * (_rho(u, h) - h))


def E2(u, h, theta_b, theta_t):
    r"""Eq. 8 with ``h' ~= h``:
    ``E2 = E1(u1) + gamma L (sqrt(h^2+u^2) - sqrt(h^2+u1^2)) + gamma L (u - u1) cos theta_max``.

    The paper's appendix writes ``cos theta_b`` (its case theta_b > theta_t); the pad
    that unpins first is the one with ``theta_max`` (paper: "mutual replacement of t
    with b"). Divided by gamma L [length]. Valid u1 <= u <= u2. Returns nan where
    ``u1`` is infinite (no R2)."""
    u = np.asarray(u, float)
    a = u1(h, theta_b, theta_t)
    tmax = theta_max(theta_b, theta_t)
    with np.errstate(invalid="ignore"):
        out = E1(a, h) + (_rho(u, h) - _rho(a, h)) + (u - a) * np.cos(tmax)
    return _scalar(np.where(np.isfinite(a), out, np.nan))


def E3(u, h, theta_b, theta_t):
    r"""Eq. 10 with ``h'' ~= h``:
    ``E3 = E2(u2) + gamma L (u - u2)(cos theta_b + cos theta_t)``, divided by gamma L
    [length]. Valid u2 <= u < u_max. nan where ``u2`` is infinite (no R3)."""
    u = np.asarray(u, float)
    b = u2(h, theta_b, theta_t)
    with np.errstate(invalid="ignore"):
        out = E2(b, h, theta_b, theta_t) + (u - b) * (np.cos(theta_b) + np.cos(theta_t))
    return _scalar(np.where(np.isfinite(b), out, np.nan))


# ------------------------------------------------ eqs. 2, 13–15: forces, stiffness
def F1(u, h):
    r"""Eqs. 2, 13: ``F1/(gamma L) = -2 u / sqrt(h^2 + u^2)`` (R1; the purely elastic
    model when used over the whole range). Dimensionless."""
    return _scalar(-2.0 * np.asarray(F_el(u, h)))


def F2(u, h, theta_b, theta_t):
    r"""Eqs. 2, 14: ``F2/(gamma L) = -(cos theta_max + u / sqrt(h^2 + u^2))`` (R2).

    Eq. 14 writes ``cos theta_b`` for the appendix's case theta_b > theta_t."""
    return _scalar(-(np.cos(theta_max(theta_b, theta_t)) + np.asarray(F_el(u, h))))


def F3(u, theta_b, theta_t):
    r"""Eqs. 2, 15: ``F3/(gamma L) = -(cos theta_b + cos theta_t)`` (R3), constant.
    ``F3 = -dE3/du`` (eq. 15 prints E2, a slip). Same shape as ``u``."""
    u = np.asarray(u, float)
    return _scalar(-(np.cos(theta_b) + np.cos(theta_t)) * np.ones_like(u))


def k1(u, h):
    r"""Eq. 13: ``k1/(gamma L) = 2 (1/sqrt(h^2+u^2) - u^2/(h^2+u^2)^{3/2})
    = 2 h^2 / (h^2+u^2)^{3/2}`` [1/length]. ``k1(0) = 2/h``."""
    u = np.asarray(u, float)
    return _scalar(2.0 * h * h / _rho(u, h) ** 3)


def k2(u, h):
    r"""Eq. 14: ``k2/(gamma L) = h^2/(h^2+u^2)^{3/2} = k1(u)/2`` at the same ``u``
    [1/length]. (The stiffness therefore halves when crossing ``u1``.)"""
    return _scalar(0.5 * np.asarray(k1(u, h)))


def k3(u):
    """Eq. 15: ``k3 = 0`` (no elastic work in R3). Same shape as ``u``."""
    return _scalar(np.zeros_like(np.asarray(u, float)))


def F2of(u, h, theta_of):
    r"""Eq. 16: ``F2of/(gamma L) = -(u/sqrt(h^2+u^2) - cos theta_of)`` (R2of, for
    ``u_of < u < u1``: one side elastic, the other overflowing onto the surroundings
    at ``theta_of``; paper: ``theta_b^of``). Dimensionless."""
    return _scalar(-(np.asarray(F_el(u, h)) - np.cos(theta_of)))


def F3of(u, theta_b, theta_of):
    r"""Eq. 17: ``F3of/(gamma L) = -(cos theta_b - cos theta_of)`` (R3of: the rear side
    slides on the bottom pad, the front side overflows beyond the bottom pad's front
    edge). ``F3of = -dE3of/du`` (eq. 17 prints E2of, a slip). Same shape as ``u``."""
    u = np.asarray(u, float)
    return _scalar(-(np.cos(theta_b) - np.cos(theta_of)) * np.ones_like(u))


def k2of(u, h):
    """Eq. 16: ``k2of/(gamma L) = k1(u)/2`` [1/length]."""
    return k2(u, h)


def k3of(u):
    """Eq. 17: ``k3of = 0``."""
    return k3(u)


# ------------------------------------------------------- piecewise model, all cases
@dataclass(frozen=True)
class _Side:
    u_c: float          # displacement at which this side stops being elastic
    sin_c: float        # sin of its frozen inclination = force/(gamma L) once frozen
    overflow: bool      # True when it freezes by overflow (chemical edge)


def side_limits(h, theta_b, theta_t, theta_of_b=None, theta_of_t=None):
    r"""Where each perpendicular side stops being elastic, and how.

    The model of eqs. 2, 16, 17 in one form: each side pulls with ``gamma L sin alpha``
    where ``alpha`` is its inclination, ``atan(u/h)`` while elastic, frozen after.

    * rear side: unpins on the bottom pad at ``h cot theta_b`` (frozen at
      ``sin alpha = cos theta_b``) unless its top end overflows first onto a chemical
      surrounding of the top pad, at ``-h cot theta_of_t`` (``sin alpha = -cos theta_of_t``);
    * front side: unpins on the top pad at ``h cot theta_t`` unless its bottom end
      overflows first onto a chemical surrounding of the bottom pad, at
      ``-h cot theta_of_b`` (eqs. 16–17).

    ``theta_of_* = None``: topographic step at that pad (overflow only flagged).
    Returns ``(rear, front)`` as small records with ``u_c``, ``sin_c``, ``overflow``.
    """
    def one(theta_unpin, theta_of):
        uc = float(h * cot(theta_unpin))
        sc = float(np.cos(theta_unpin))
        if theta_of is not None:
            uo = float(u_of_chemical(h, theta_of))
            if uo < uc:
                return _Side(uo, float(-np.cos(theta_of)), True)
        return _Side(uc, sc, False)

    return one(theta_b, theta_of_t), one(theta_t, theta_of_b)


def _sides_F_k_E(u, h, sides):
    a = np.abs(np.asarray(u, float))
    F = np.zeros_like(a)
    k = np.zeros_like(a)
    E = np.zeros_like(a)
    for s in sides:
        el = a <= s.u_c
        F -= np.where(el, a / _rho(a, h), s.sin_c)
        k += np.where(el, h * h / _rho(a, h) ** 3, 0.0)
        # energy of one side, E(0) = 0: elastic part + frozen part (wet/dewet work)
        if np.isfinite(s.u_c):
            ac = np.minimum(a, s.u_c)
            e = _rho(ac, h) + s.sin_c * np.maximum(a - s.u_c, 0.0)
            e0 = _rho(min(0.0, s.u_c), h) + s.sin_c * max(-s.u_c, 0.0)
        else:
            e, e0 = _rho(a, h), h
        E += e - e0
    F = np.sign(np.asarray(u, float)) * F
    return F, k, E


def force(u, h, theta_b, theta_t, theta_of_b=None, theta_of_t=None):
    r"""Piecewise restoring force ``F(u)/(gamma L)`` (eq. 2; eqs. 16–17 with overflow).

    Dimensionless; negative for ``u > 0``; odd in ``u``. ``u`` and ``h`` in one unit,
    angles in radians. With no ``theta_of_*`` this is exactly eq. 2:
    R1 ``-2u/sqrt(h^2+u^2)``, R2 ``-(cos theta_max + u/sqrt(h^2+u^2))``,
    R3 ``-(cos theta_b + cos theta_t)``.
    """
    return _scalar(_sides_F_k_E(u, h, side_limits(h, theta_b, theta_t,
                                                  theta_of_b, theta_of_t))[0])


def stiffness(u, h, theta_b, theta_t, theta_of_b=None, theta_of_t=None):
    r"""Piecewise stiffness ``k(u)/(gamma L) = -dF/du / (gamma L)`` [1/length]
    (eqs. 13–17): ``k1 = 2h^2/(h^2+u^2)^{3/2}``, ``k2 = k2of = k1/2``, ``k3 = k3of = 0``.
    Left-hand value at a bound (k jumps there)."""
    return _scalar(_sides_F_k_E(u, h, side_limits(h, theta_b, theta_t,
                                                  theta_of_b, theta_of_t))[1])


def energy(u, h, theta_b, theta_t, theta_of_b=None, theta_of_t=None):
    r"""Piecewise energy ``(E(u) - E0)/(gamma L)`` [length] (eqs. 6–8, 10 with
    ``h' ~= h''  ~= h``; for overflow the same construction: a side frozen by overflow
    wets the surroundings at a cost ``-gamma cos theta_of`` per area). ``F = -dE/du``."""
    return _scalar(_sides_F_k_E(u, h, side_limits(h, theta_b, theta_t,
                                                  theta_of_b, theta_of_t))[2])


def regime(u, h, theta_b, theta_t, theta_of_b=None, theta_of_t=None):
    r"""Regime label per ``u`` (array of str): ``"R1"`` (both sides elastic), ``"R2"``
    (one sliding), ``"R3"`` (both sliding); with chemical confinement ``"R2of"``
    (eq. 16: one side overflowing, the other elastic), ``"R3of"`` (eq. 17: one
    overflowing, the other sliding on its pad), ``"R3of2"`` (both overflowing; not in
    the paper). Uses ``|u|``; ``u <= u_i`` belongs to the left regime."""
    rear, front = side_limits(h, theta_b, theta_t, theta_of_b, theta_of_t)
    a = np.abs(np.asarray(u, float))
    past_r, past_f = a > rear.u_c, a > front.u_c
    n = past_r.astype(int) + past_f.astype(int)
    nof = (past_r & rear.overflow).astype(int) + (past_f & front.overflow).astype(int)
    out = np.select(
        [nof == 2, (nof == 1) & (n == 2), nof == 1, n == 2, n == 1],
        ["R3of2", "R3of", "R2of", "R3", "R2"], default="R1")
    return out[()] if out.ndim == 0 else out


def within_paper_assumptions(theta_b, theta_t):
    """True when ``0 <= theta_b, theta_t < pi/2`` (partial wetting; paper Sect. II A)."""
    tb, tt = np.asarray(theta_b, float), np.asarray(theta_t, float)
    return _scalar((tb >= 0) & (tb < np.pi / 2) & (tt >= 0) & (tt < np.pi / 2))


# ------------------------------------------------------------------- whole curve
@dataclass
class ModelCurve:
    """The model evaluated on a set of displacements. Lengths in the input's unit,
    angles in radians, ``F``/``k``/``E`` divided by ``gamma L``."""
    L: float
    h: float
    theta_b: float
    theta_t: float
    theta_of_b: float | None
    theta_of_t: float | None
    u1: float
    u2: float
    u_max: float
    u_of: float                 # onset of (chemical) overflow along the curve; inf if none
    u_of_edges: dict            # raw onsets per obtuse edge (chemical or topographic)
    overflow_free: bool         # no overflow at any u (eq. 5 and/or chemical edges)
    eq5: tuple                  # eq. 5, both lines
    within_assumptions: bool
    u: np.ndarray = field(repr=False)
    F_over_gammaL: np.ndarray = field(repr=False)
    k_over_gammaL: np.ndarray = field(repr=False)
    E_over_gammaL: np.ndarray = field(repr=False)
    regime: np.ndarray = field(repr=False)
    overflow: np.ndarray = field(repr=False)       # per u: past an overflow onset
    beyond_u_max: np.ndarray = field(repr=False)

    def to_dict(self, degrees=True):
        """Plain-python dict (json-serialisable; inf stays float('inf'))."""
        ang = (lambda x: None if x is None else float(np.degrees(x))) if degrees \
            else (lambda x: None if x is None else float(x))
        unit = "deg" if degrees else "rad"
        return {
            "L": float(self.L), "h": float(self.h),
            f"theta_b_{unit}": ang(self.theta_b), f"theta_t_{unit}": ang(self.theta_t),
            f"theta_of_bottom_{unit}": ang(self.theta_of_b),
            f"theta_of_top_{unit}": ang(self.theta_of_t),
            "u1": float(self.u1), "u2": float(self.u2), "u_max": float(self.u_max),
            "u_of": float(self.u_of),
            "u_of_edges": {k: float(v) for k, v in self.u_of_edges.items()},
            "overflow_free": bool(self.overflow_free),
            "eq5": [bool(x) for x in self.eq5],
            "within_paper_assumptions": bool(self.within_assumptions),
            "u": self.u.tolist(),
            "u_over_h": (self.u / self.h).tolist(),
            "F_over_gammaL": self.F_over_gammaL.tolist(),
            "k_over_gammaL": self.k_over_gammaL.tolist(),
            "E_over_gammaL": self.E_over_gammaL.tolist(),
            "regime": [str(r) for r in self.regime],
            "overflow": [bool(x) for x in self.overflow],
            "beyond_u_max": [bool(x) for x in self.beyond_u_max],
        }


def curve(L, h, theta_b, theta_t, u=None, theta_of_b=None, theta_of_t=None, n=201):
    """Evaluate the whole model. ``u=None`` samples ``n`` points on ``[0, u_max]``.

    Lengths in one unit, angles in radians. Raises ``ValueError`` on impossible input
    (``L <= 0``, ``h <= 0``, angles outside ``[0, pi)``, ``theta_of`` outside
    ``(pi/2, pi)``, ``|u| >= L``, non-finite ``u``, or ``u_max <= 0``).
    """
    L, h = float(L), float(h)
    tb, tt = float(theta_b), float(theta_t)
    if not (np.isfinite(L) and L > 0):
        raise ValueError(f"L must be > 0 (got {L})")
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be > 0 (got {h})")
    for name, t in (("theta_b", tb), ("theta_t", tt)):
        if not (np.isfinite(t) and 0.0 <= t < np.pi):
            raise ValueError(f"{name} must be in [0, pi) rad (got {t})")
    for name, t in (("theta_of_b", theta_of_b), ("theta_of_t", theta_of_t)):
        if t is not None and not (np.isfinite(t) and np.pi / 2 < t < np.pi):
            raise ValueError(f"{name} must be in (pi/2, pi) rad (got {t})")
    um = float(u_max(L, h, tb, tt))
    if not um > 0:
        raise ValueError(f"eq. 12 gives u_max = {um:g} <= 0 for these angles")
    if u is None:
        u = np.linspace(0.0, um, int(n))
    u = np.atleast_1d(np.asarray(u, dtype=float))
    if not np.all(np.isfinite(u)):
        raise ValueError("u must be finite")
    if np.any(np.abs(u) >= L):
        raise ValueError(f"|u| must be < L = {L:g} (the pads must overlap)")

    rear, front = side_limits(h, tb, tt, theta_of_b, theta_of_t)
    F, k, E = _sides_F_k_E(u, h, (rear, front))
    reg = regime(u, h, tb, tt, theta_of_b, theta_of_t)

    # overflow onsets per obtuse edge: bottom pad's front edge (front side) and
    # top pad's rear edge (rear side); reached only if before the side unpins.
    uc_front_unpin, uc_rear_unpin = float(h * cot(tt)), float(h * cot(tb))
    edges = {}
    onsets = []
    for key, theta_of, theta_pad, uc_unpin in (
            ("bottom_front", theta_of_b, tb, uc_front_unpin),
            ("top_rear", theta_of_t, tt, uc_rear_unpin)):
        if theta_of is not None:
            uo = float(u_of_chemical(h, theta_of))
        else:
            # Gibbs threshold theta + pi/2 >= pi cannot be reached for theta >= pi/2
            uo = float(u_of_topographic(h, theta_pad)) if theta_pad < np.pi / 2 \
                else np.inf
        edges[key] = uo
        # reached only if before the side unpins (tolerance: ties such as 45-45)
        onsets.append(uo if uo < uc_unpin - 1e-12 * h else np.inf)
    u_of_curve = float(min(onsets))
    eq5 = overflow_conditions(tb, tt)
    return ModelCurve(
        L=L, h=h, theta_b=tb, theta_t=tt, theta_of_b=theta_of_b, theta_of_t=theta_of_t,
        u1=float(u1(h, tb, tt)), u2=float(u2(h, tb, tt)), u_max=um,
        u_of=u_of_curve, u_of_edges=edges, overflow_free=bool(np.isinf(u_of_curve)),
        eq5=(bool(eq5[0]), bool(eq5[1])),
        within_assumptions=bool(within_paper_assumptions(tb, tt)),
        u=u, F_over_gammaL=F, k_over_gammaL=k, E_over_gammaL=E, regime=reg,
        overflow=np.abs(u) > u_of_curve, beyond_u_max=np.abs(u) > um)
