"""Capillary self-alignment: a released top pad's trajectory (shear.mode = 'released')
against what the quasi-static model predicts.

The run holds the top pad at u0 during its equilibration (placed there, or moved there
from u = 0 first: shear.approach_velocity), then lets it go; from the
release on (t = 0) it stores the pad's x offset u(t), its velocity v(t), the fluid's force
on it F(t) and the contact lines of each sample.  This module gives

* the regime at each time, measured from the contact lines (a pad's line is depinned
  when its wet length, a running median over SMOOTH samples, is shorter than the pad's
  length L (both its lines at the pad's edges) by more than DEPINNED
  r_c: R1 neither pad, R2 one, R3 both), and the model's from |u| against u1 = h cot theta_max, u2 = h cot
  theta_min; ``regime_order``: the measured regimes in the order they first appear (the
  model's reverse of a quasi-static shear: R3, R2, R1);
* the constant-force part: while both pads' lines slide (measured R3) after the release,
  u(t) = u0 + v0 t + a t^2 / 2 is fitted: ``acceleration`` a and its error, against
  ``acceleration_model`` = F3 / M, F3 = -gamma W (cos theta_b + cos theta_t) sign(u0)
  (strip pads; L for square ones) with the run's calibrated angles and the liquid's
  measured gamma;
  and the conservative force over M there (``force_constant_over_mass``: the capillary
  pull alone, which the statics and F3 predict; the acceleration is that less the drag,
  and falls as the pad speeds up);
* the oscillation after the pad first crosses u = 0: u = A exp(-t/tau) cos(2 pi t / T +
  phi) + c fitted, ``period`` T against ``period_model`` = 2 pi sqrt(M / k1), k1 = 2
  gamma W / h (the elastic stiffness at u = 0);
* each half-swing between successive crossings of u = 0 (``swings``: its start, length
  and largest |u|), and ``period_small``: twice the mean half-swing among those that stay
  below u1 (the elastic regime, where 2 pi sqrt(M / k1) applies);
* ``release``: the held bridge over the second half of its hold at u0, the force on the
  pad (full, and conservative: without the wall friction's noise) against the model's
  and the statics' F(u0) and the wet lengths' drift: a bridge
  still spreading when it is let go starts away from the quasi-static state;
* the damped ODE M u'' = F(u) - c u' from the release, with F(u) from the analytic model
  (``ode_model``), for strip pads under topographic confinement from the strip's exact
  capillary statics with the liquid's area held (``ode_capillary``, `dpdbridge.analysis.capillary2d`),
  and, given a quasi-static sweep of the same bridge, from its measured F(u)
  (``ode_measured``): the drag c fitted to the trajectory, with its error, and the ODE's
  own half-swings.  F(-u) = -F(u) (the bridge's mirror image) and the quasi-static F(u) is
  taken as reversible: on hysteresis-free faces a line that slid back is where it was.

Times in tau (the DPD unit), lengths in r_c, forces in kT/r_c.
"""

import math

import numpy as np
from scipy.optimize import curve_fit, least_squares

from dpdbridge import output, scene as scenes

from . import bridge as bridge_analysis, capillary2d, model
from .bridge import _arr_or_nan
from .blocking import block_average
from .plotting import pyplot

# r_c: a pad's line is depinned when its wet length is shorter than L by more than this
DEPINNED = 1.0
# samples in the running median of the wet lengths (one sample's layer is noisy)
SMOOTH = 21


def _running_median(x, n):
    """The median of the n samples centred on each (a median: one sample whose contact
    layer misses the liquid does not make a depinning)."""
    if x.shape[0] < n:
        return x
    pad = n // 2
    xp = np.pad(x, ((pad, pad),) + ((0, 0),) * (x.ndim - 1), mode="edge")
    return np.median(np.lib.stride_tricks.sliding_window_view(xp, n, axis=0), axis=-1)


def read(path):
    """The released run's series from the release on (t = 0 at the release, in tau), its
    bridge parameters and the pad's mass."""
    with output.open_run(path) as h5:
        bridge = bridge_analysis.read_bridge_parameters(h5, path)
        if bridge.get("pad_mass") is None:
            raise ValueError(f"{path}: not a released-pad run (shear.mode = 'released')")
        scene = scenes.of_run(h5, path)
        series = {k: output.read_observable(h5, k) for k in
                  ("u", "stage", "pad_velocity", "force_top", "force_top_conservative", "wet_length",
                   "contact_lines")}
    steps, stage = series["stage"]
    after = stage.reshape(-1) == 1
    if not after.any():
        raise ValueError(f"{path}: the pad was not released yet (no sample after run.equilibration)")
    data = {k: v[1][after] for k, v in series.items()}
    eq0, dt = scene["run"]["equilibration"], scene["run"]["dt"]
    data["t"] = (steps[after] - eq0) * dt
    # the held pad's last part at u0 (after an approach, if any): was the start at rest?
    u_all = series["u"][1].reshape(-1)
    at_u0 = (~after) & (u_all == scene["shear"]["u0"])
    data["hold"] = {"t": (steps[at_u0] - eq0) * dt, "F": series["force_top"][1][at_u0, 0],
                    "F_conservative": series["force_top_conservative"][1][at_u0, 0],
                    "wet_length": series["wet_length"][1][at_u0]}
    return data, bridge, float(bridge["pad_mass"])


def release_state(hold, u0, model_force, cap):
    """The held bridge at u0 over the second half of its hold (at least 8 samples): the
    mean force on the pad with its block error, against the model's and the capillary
    statics' F(u0), and each pad's wet length (mean, and its drift in r_c per 100 tau from
    a straight-line fit: a bridge still spreading or receding when it is let go starts
    away from the quasi-static state).  None with too short a hold."""
    t = hold["t"]
    sel = t >= 0.5 * t[0] if t.size else t.astype(bool)
    if sel.sum() < 8:
        return None
    b = block_average(hold["F"][sel])
    c = block_average(hold["F_conservative"][sel])
    wet = hold["wet_length"][sel]
    drift = [float(np.polyfit(t[sel], wet[:, k], 1)[0] * 100.0) for k in range(2)]
    return {"duration": float(-t[sel][0]), "force": b.mean, "force_err": b.err,
            "force_conservative": c.mean, "force_conservative_err": c.err, "force_model": model_force(u0),
            "force_capillary": None if cap is None else cap(u0),
            "wet_length": [float(x) for x in wet.mean(axis=0)], "wet_drift_per_100tau": drift}


def regimes_measured(wet, full=None):
    """R1/R2/R3 per sample from the wet lengths [n, 2] (bottom, top): a pad's line is
    depinned where its wet length is below `full` (the pad's length; by default the
    longest each pad reaches in the series) by more than DEPINNED."""
    w = _running_median(wet, SMOOTH)
    ref = w.max(axis=0) if full is None else full
    depinned = (w < ref - DEPINNED).sum(axis=1)
    return np.array(["R1", "R2", "R3"])[depinned]


def first_order(regimes):
    """The regimes in the order they first appear."""
    return list(dict.fromkeys(str(r) for r in regimes))


def fit_constant_force(t, u, sel):
    """(a, a_err, v0, u0) of u = u0 + v0 t + a t^2 / 2 over the samples sel; the error from
    the residuals' scatter inflated by their correlation (the blocks of Flyvbjerg-Petersen
    on the residuals: the ratio of the blocked to the naive error)."""
    tt, uu = t[sel], u[sel]
    if tt.size < 8:
        return (float("nan"),) * 4
    X = np.stack([np.ones_like(tt), tt, 0.5 * tt ** 2], axis=1)
    coef, *_ = np.linalg.lstsq(X, uu, rcond=None)
    res = uu - X @ coef
    b = block_average(res)
    naive = res.std(ddof=1) / math.sqrt(res.size) if res.size > 1 else float("nan")
    inflate = max(1.0, b.err / naive) if naive > 0 else 1.0
    cov = np.linalg.inv(X.T @ X) * res.var(ddof=3) * inflate ** 2
    return float(coef[2]), float(math.sqrt(cov[2, 2])), float(coef[1]), float(coef[0])


def _crossings(u):
    """Indices k where u changes sign between samples k and k + 1."""
    s = np.sign(u)
    return np.flatnonzero((s[:-1] != s[1:]) & (s[:-1] != 0))


def swings(t, u):
    """The half-swings between successive crossings of u = 0 (linearly interpolated):
    [(t_start, half_period, amplitude)], amplitude the largest |u| between the crossings."""
    k = _crossings(u)
    tc = t[k] - u[k] * (t[k + 1] - t[k]) / (u[k + 1] - u[k])
    out = []
    for a, b, ka, kb in zip(tc[:-1], tc[1:], k[:-1], k[1:]):
        out.append((float(a), float(b - a), float(np.max(np.abs(u[ka:kb + 2])))))
    return out


def small_period(sw, u_limit):
    """(T, T_err, n): twice the mean half-swing among those whose amplitude stays below
    u_limit, its error from their scatter (or nans when fewer than two)."""
    half = np.array([d for _, d, amp in sw if amp < u_limit])
    if half.size < 2:
        return float("nan"), float("nan"), int(half.size)
    return float(2 * half.mean()), float(2 * half.std(ddof=1) / math.sqrt(half.size)), int(half.size)


def capillary_force(bridge, gamma, W, u_extent):
    """F(u) of the strip's exact capillary statics (area L h held, the gap held or free
    as the run's, `dpdbridge.analysis.capillary2d`) for |u| <= u_extent, as a function
    odd in u; None for square pads or chemical confinement, which it does not model."""
    if bridge["pad"] != "strip" or bridge.get("confinement", "topographic") != "topographic":
        return None
    L, h = float(bridge["L"]), float(bridge["h"])
    tb, tt = math.radians(bridge["theta_bottom"]), math.radians(bridge["theta_top"])
    grid = np.arange(0.0, u_extent + h / 8 + 1e-9, h / 8)
    states = capillary2d.sweep(grid, L, h, tb, tt, L * h, float(bridge.get("wall_thickness", 1.0)),
                               gap=bridge.get("gap", "fixed"))
    ok = [i for i, st in enumerate(states) if st is not None]
    if len(ok) < 2:
        return None
    g = grid[ok]
    return odd_force(g, gamma * W * np.array([states[i].Fx for i in ok]))


def odd_force(u, F):
    """F(u) for either sign of u from its values at u >= 0 (linear between them, held at
    the ends): F(-u) = -F(u), the bridge's mirror image."""
    def force(x):
        return float(np.interp(abs(x), u, F)) * math.copysign(1.0, x)
    return force


def drag_from_force(F, u, v, force):
    """(c, c_err): the drag read off the fluid's force itself, F - force(u) = -c v, by least
    squares (c = -<(F - force(u)) v> / <v^2>), its error from the blocked mean of the
    products (correlated samples)."""
    dF = F - np.array([force(x) for x in u])
    v2 = float(np.mean(v * v))
    if v2 <= 0:
        return float("nan"), float("nan")
    b = block_average(dF * v)
    return float(-b.mean / v2), float(b.err / v2)


def _ode_result(t, u, v0, mass, force, u1, F=None, v=None):
    c, c_err, u_ode = fit_drag(t, u, v0, mass, force)
    sw = swings(t, u_ode)
    c_f, c_f_err = drag_from_force(F, u, v, force) if F is not None else (float("nan"),) * 2
    T, T_err, n = small_period(sw, u1)
    return {"drag": c, "drag_err": c_err, "u": [float(x) for x in u_ode],
            "rms": float(np.sqrt(np.mean((u_ode - u) ** 2))),
            "swings": [list(x) for x in sw], "period_small": T,
            "drag_from_force": c_f, "drag_from_force_err": c_f_err}


def _damped(t, A, tau, T, phi, c):
    return A * np.exp(-t / tau) * np.cos(2 * np.pi * t / T + phi) + c


def fit_oscillation(t, u, t0, period_guess):
    """(T, T_err, tau, tau_err) of a damped cosine fitted to u(t) for t >= t0, or nans."""
    sel = t >= t0
    if sel.sum() < 20 or t[sel][-1] - t0 < 0.75 * period_guess:
        return (float("nan"),) * 4
    tt, uu = t[sel] - t0, u[sel]
    p0 = [np.max(np.abs(uu)), 2 * period_guess, period_guess, 0.0, 0.0]
    try:
        p, cov = curve_fit(_damped, tt, uu, p0=p0, maxfev=20000)
    except RuntimeError:
        return (float("nan"),) * 4
    err = np.sqrt(np.diag(cov))
    return float(abs(p[2])), float(err[2]), float(abs(p[1])), float(err[1])


def _integrate(grid0, dgrid, table, t, u0, v0, mass, c, substeps):
    """Velocity Verlet for M u'' = F(u) - c u' (F linear between table points on a uniform
    grid, held at its ends beyond; the drag's half kick implicit in the new velocity, so
    the scheme stays second order), substeps per sample interval; u at the times t.
    Plain Python floats: analysis does not load numba (its commands start fast)."""
    tab = [float(x) for x in table]
    last = len(tab) - 1
    inv = 1.0 / dgrid

    def force(x):
        s = (x - grid0) * inv
        if s <= 0.0:
            return tab[0]
        if s >= last:
            return tab[last]
        k = int(s)
        w = s - k
        return tab[k] * (1.0 - w) + tab[k + 1] * w

    tt = [float(x) for x in t]
    out = [0.0] * len(tt)
    u, v = u0, v0
    out[0] = u
    a = (force(u) - c * v) / mass
    for i in range(1, len(tt)):
        dt = (tt[i] - tt[i - 1]) / substeps
        damp = 1.0 / (1.0 + 0.5 * dt * c / mass)
        for _ in range(substeps):
            vh = v + 0.5 * dt * a
            u += dt * vh
            f = force(u)
            v = (vh + 0.5 * dt * f / mass) * damp  # the drag at the new v
            a = (f - c * v) / mass
        out[i] = u
    return np.array(out)


def _tabulate(force, extent, points=4001):
    grid = np.linspace(-extent, extent, points)
    return grid, np.array([force(x) for x in grid])


def ode_trajectory(t, u0, v0, mass, force, c, table=None):
    """u(t) of M u'' = force(u) - c u' from (u0, v0) at t[0]: velocity Verlet, the force
    tabulated at 4,001 points over |u| <= 1.5 |u0| + 1 (table: that tabulation, made once
    by the caller), with enough steps per sample interval that omega dt <= 0.005 at the
    table's steepest slope (phase error below 1e-5 per period)."""
    grid, values = table if table is not None else _tabulate(force, 1.5 * abs(u0) + 1.0)
    dgrid = float(grid[1] - grid[0])
    slope = float(np.max(np.abs(np.diff(values)))) / dgrid
    dt = float(np.max(np.diff(t))) if len(t) > 1 else 0.0
    substeps = max(1, int(math.ceil(dt * math.sqrt(slope / mass) / 0.005))) if slope > 0 else 1
    return _integrate(float(grid[0]), dgrid, values, t, float(u0), float(v0), float(mass), float(c), substeps)


def fit_drag(t, u, v0, mass, force):
    """(c, c_err, u_ode) of the drag c that makes the ODE's u(t) closest to the run's."""
    table = _tabulate(force, 1.5 * abs(u[0]) + 1.0)

    def resid(p):
        return ode_trajectory(t, u[0], v0, mass, force, p[0], table) - u
    r = least_squares(resid, x0=[mass / max(t[-1], 1.0)], bounds=([0.0], [np.inf]))
    dof = max(t.size - 1, 1)
    s2 = float(np.sum(r.fun ** 2) / dof)
    J = r.jac
    try:
        err = float(math.sqrt(np.linalg.inv(J.T @ J)[0, 0] * s2))
    except np.linalg.LinAlgError:
        err = float("nan")
    return float(r.x[0]), err, ode_trajectory(t, u[0], v0, mass, force, r.x[0], table)


def analyze(path, discard=0, quasi_static=None):
    """The alignment of a released run (see the module docstring); `quasi_static`: a
    quasi-static sweep run of the same bridge whose measured F(u) drives the second ODE.
    JSON-ready dict."""
    data, bridge, mass = read(str(path))
    L, h = float(bridge["L"]), float(bridge["h"])
    W = float(bridge["width"]) if bridge["pad"] == "strip" else L
    gamma = float(bridge["surface_tension"])
    tb, tt = math.radians(bridge["theta_bottom"]), math.radians(bridge["theta_top"])
    t, u = data["t"], data["u"].reshape(-1)
    v = data["pad_velocity"][:, 0]
    F = data["force_top"][:, 0]
    u0 = float(u[0])
    # against L, not the longest reached: a pad that is never fully wetted (hysteresis on
    # particle walls) is not pinned
    measured = regimes_measured(data["wet_length"], L)
    modelled = np.atleast_1d(model.regime(u, h, tb, tt))
    F3 = gamma * W * float(model.F3(0.0, tb, tt)) * math.copysign(1.0, u0)
    # the constant-force part: the samples before the first not-R3 one (both lines sliding)
    first_not3 = np.flatnonzero(measured != "R3")
    end3 = first_not3[0] if first_not3.size else t.size
    a, a_err, v0_fit, _ = fit_constant_force(t, u, np.arange(t.size) < end3)
    k1 = gamma * W * float(model.k1(0.0, h))     # the elastic stiffness at u = 0, 2 gamma W / h
    period_model = 2 * math.pi * math.sqrt(mass / k1)
    cross = np.flatnonzero(np.sign(u) != np.sign(u0))
    t_cross = float(t[cross[0]]) if cross.size else float("nan")
    T, T_err, tau, tau_err = fit_oscillation(t, u, t_cross if cross.size else np.inf, period_model)

    def model_force(x):
        return gamma * W * float(model.force(abs(x), h, tb, tt)) * math.copysign(1.0, x)

    u1_model = float(model.u1(h, tb, tt))
    sw = swings(t, u)
    T_small, T_small_err, n_small = small_period(sw, u1_model)
    ode_model = _ode_result(t, u, float(v[0]), mass, model_force, u1_model, F, v)
    cap = capillary_force(bridge, gamma, W, float(np.max(np.abs(u))))
    res = {"file": str(path), "mass": mass, "L": L, "h": h, "width": W, "theta_bottom": bridge["theta_bottom"],
           "theta_top": bridge["theta_top"], "surface_tension": gamma, "u0": u0,
           "t": [float(x) for x in t], "u": [float(x) for x in u], "v": [float(x) for x in v],
           "F": [float(x) for x in F],
           "wet_length": {"bottom": [float(x) for x in data["wet_length"][:, 0]],
                          "top": [float(x) for x in data["wet_length"][:, 1]]},
           "regime_measured": [str(r) for r in measured], "regime_model": [str(r) for r in modelled],
           "regime_order": first_order(measured), "regime_order_model": first_order(modelled),
           "constant_force_duration": float(t[end3 - 1]) if end3 > 0 else 0.0,
           "acceleration": a, "acceleration_err": a_err, "acceleration_model": F3 / mass,
           "F3": F3, "k1": k1, "period": T, "period_err": T_err, "period_model": period_model,
           "swings": [list(x) for x in sw], "period_small": T_small, "period_small_err": T_small_err,
           "period_small_swings": n_small,
           "decay_time": tau, "decay_time_err": tau_err, "first_crossing": t_cross,
           "u1_model": u1_model, "u2_model": float(model.u2(h, tb, tt)),
           "ode_model": ode_model, "acceleration_capillary": None}
    # the part before the lines first re-pin (measured R2 or R3 from the release): on strips
    # the capillary statics keeps one line pinned, and its force is nearly constant there
    first_r1 = np.flatnonzero(measured == "R1")
    end_dep = first_r1[0] if first_r1.size else t.size
    a_d, a_d_err, _, _ = fit_constant_force(t, u, np.arange(t.size) < end_dep)
    res.update({"depinned_duration": float(t[end_dep - 1]) if end_dep > 0 else 0.0,
                "acceleration_depinned": a_d, "acceleration_depinned_err": a_d_err,
                "acceleration_depinned_model": (float(np.mean([model_force(x) for x in u[:end_dep]]) / mass)
                                                if end_dep >= 8 else None),
                "acceleration_depinned_capillary": None,
                # the fluid's force on the pad there, over M: what the fitted acceleration
                # should equal (Newton), and what shows drag and dynamics against the statics
                "force_depinned_over_mass": None, "force_depinned_over_mass_err": None,
                "force_constant_over_mass": None, "force_constant_over_mass_err": None})
    # the capillary pull alone over the constant-force part: the conservative force on the
    # pad (field forces and reflections), without the friction and the pair drag whose
    # noise buries the full force's mean; the statics and F3 predict this one
    for key, force, n in (("force_depinned_over_mass", F, end_dep),
                          ("force_constant_over_mass", data["force_top_conservative"][:, 0], end3)):
        if n >= 8:
            b = block_average(force[:n])
            res[key], res[key + "_err"] = b.mean / mass, b.err / mass
    if cap is not None:
        if end_dep >= 8:
            res["acceleration_depinned_capillary"] = float(np.mean([cap(x) for x in u[:end_dep]]) / mass)
        res["ode_capillary"] = _ode_result(t, u, float(v[0]), mass, cap, u1_model, F, v)
        # the capillary statics' force over the constant-force part's u, over M
        if end3 >= 8:
            res["acceleration_capillary"] = float(np.mean([cap(x) for x in u[:end3]]) / mass)
    res["release"] = release_state(data["hold"], u0, model_force, cap)
    if quasi_static is not None:
        qs = bridge_analysis.analyze(quasi_static)
        qu, qf = np.array(qs["u"]), np.array(qs["F"], dtype=float)
        measured_force = odd_force(qu, qf)
        res["ode_measured"] = _ode_result(t, u, float(v[0]), mass, measured_force, u1_model, F, v)
        res["ode_measured"]["sweep"] = str(quasi_static)
        # the measured stiffness below u1: a line through the origin, weighted by the errors
        k, k_err, n = _stiffness(qu, qf, np.array(qs["F_err"], dtype=float), u1_model)
        if n:
            res["k_quasi_static"], res["k_quasi_static_err"] = k, k_err
            res["period_quasi_static"] = 2 * math.pi * math.sqrt(mass / k) if k > 0 else None
            res["period_quasi_static_err"] = (0.5 * res["period_quasi_static"] * k_err / k) if k > 0 else None
    return res


def _g(x):
    return "n/a" if x is None else f"{x:.4g}"


def _release_line(rel):
    if rel is None:
        return []
    drift = ", ".join(f"{x:+.2g}" for x in rel["wet_drift_per_100tau"])
    wet = ", ".join(f"{x:.3g}" for x in rel["wet_length"])
    return [f"held at u0 (last {rel['duration']:.4g} tau before the release): force {rel['force']:.4g} +- "
            f"{rel['force_err']:.2g} (conservative {rel['force_conservative']:.4g} +- "
            f"{rel['force_conservative_err']:.2g}), model F(u0) {rel['force_model']:.4g}, capillary statics "
            f"{_g(rel['force_capillary'])}; wet lengths (bottom, top) {wet}, drifting {drift} r_c per 100 tau"]


def format_summary(r):
    lines = [f"{r['file']}: released pad, mass {r['mass']:g}, from u0 = {r['u0']:.3g} (L = {r['L']:g}, h = {r['h']:g}, "
             f"theta_b = {r['theta_bottom']:g}, theta_t = {r['theta_top']:g} deg, gamma = {r['surface_tension']:.4g})",
             *_release_line(r.get("release")),
             f"regimes in the order they appear: measured (contact lines) {' -> '.join(r['regime_order'])}; "
             f"model (u1 = {r['u1_model']:.3g}, u2 = {r['u2_model']:.3g}) {' -> '.join(r['regime_order_model'])}",
             f"constant-force part (both lines sliding): {r['constant_force_duration']:.4g} tau, acceleration "
             f"{r['acceleration']:.4g} +- {r['acceleration_err']:.2g}, model F3/M = {r['acceleration_model']:.4g}; "
             "the conservative force there / M " + (
                 "n/a" if r["force_constant_over_mass"] is None else
                 f"{r['force_constant_over_mass']:.4g} +- {r['force_constant_over_mass_err']:.2g}")
             + f", the capillary statics' {_g(r['acceleration_capillary'])}",
             f"oscillation: period {r['period']:.4g} +- {r['period_err']:.2g} tau (first crossing of u = 0 at "
             f"t = {r['first_crossing']:.4g}), model 2 pi sqrt(M/k1) = {r['period_model']:.4g}; decay time "
             f"{r['decay_time']:.4g} +- {r['decay_time_err']:.2g}",
             f"period of the half-swings below u1: {r['period_small']:.4g} +- {r['period_small_err']:.2g} tau "
             f"({r['period_small_swings']} half-swings)",
             f"before the lines first re-pin: {r['depinned_duration']:.4g} tau, acceleration "
             f"{r['acceleration_depinned']:.4g} +- {r['acceleration_depinned_err']:.2g} (the fluid's force / M "
             f"{_g(r['force_depinned_over_mass'])}); the model's mean F(u)/M "
             f"{_g(r['acceleration_depinned_model'])}, the capillary statics' {_g(r['acceleration_depinned_capillary'])}"]
    for key, name in (("ode_model", "the model's F(u)"), ("ode_capillary", "the capillary statics' F(u)"),
                      ("ode_measured", "the measured quasi-static F(u)")):
        if key in r:
            o = r[key]
            amps = ", ".join(f"{a:.3g}" for _, _, a in o["swings"][:4])
            lines.append(f"ODE M u'' = F(u) - c u' with {name}: c = {o['drag']:.4g} +- {o['drag_err']:.2g}, "
                         f"rms distance to the run {o['rms']:.3g} "
                         f"(from the force itself, F - F(u) = -c v: {o['drag_from_force']:.4g} +- "
                         f"{o['drag_from_force_err']:.2g}); "
                         f"half-swing amplitudes {amps or 'none'}; period below u1 {o['period_small']:.4g}")
    amps = ", ".join(f"{a:.3g}" for _, _, a in r["swings"][:4])
    lines.append(f"the run's half-swing amplitudes: {amps or 'none'}")
    if r.get("period_quasi_static") is not None:
        lines.append(f"the sweep's stiffness below u1: k = {r['k_quasi_static']:.4g} +- {r['k_quasi_static_err']:.2g} "
                     f"(model k1 = {r['k1']:.4g}): 2 pi sqrt(M/k) = {r['period_quasi_static']:.4g} +- "
                     f"{r['period_quasi_static_err']:.2g} tau")
    return "\n".join(lines)


def _shade_regimes(ax, t, regimes):
    """Shade each stretch of one measured regime on ax over t, with a legend entry each."""
    colours = {"R1": "tab:blue", "R2": "tab:orange", "R3": "tab:green"}
    reg = np.array(regimes)
    k0 = 0
    for k in range(1, reg.size + 1):
        if k == reg.size or reg[k] != reg[k0]:
            ax.axvspan(t[k0], t[min(k, reg.size - 1)], color=colours[reg[k0]], alpha=0.12, lw=0)
            k0 = k
    for name, c in colours.items():
        ax.axvspan(np.nan, np.nan, color=c, alpha=0.12, label=f"{name} (contact lines)")


def _wet_lengths(axw, t, r):
    """Each pad's wet length against t (raw and its running median), and the threshold
    below which its line counts as depinned."""
    for pad, c in (("bottom", "tab:blue"), ("top", "tab:orange")):
        w = np.array(r["wet_length"][pad])
        axw.plot(t, w, color=c, lw=0.6, alpha=0.4)
        axw.plot(t, _running_median(w, SMOOTH), color=c, lw=1.5,
                 label=f"{pad} pad (running median of {SMOOTH} samples)")
    axw.axhline(r["L"] - DEPINNED, color="0.5", ls=":", lw=1, label=f"L - {DEPINNED:g}: depinned below")
    axw.set_xlabel("t since release (tau)")
    axw.set_ylabel("wet length (r_c)")
    axw.legend(fontsize=7)


def figure(r, path):
    """u(t) with the measured regimes shaded and the ODE trajectories, and the wet lengths
    below: the analogue of the paper's Fig. 6."""
    plt = pyplot()
    t, u = np.array(r["t"]), np.array(r["u"])
    fig, (ax, axw) = plt.subplots(2, 1, figsize=(8.5, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]},
                                  constrained_layout=True)
    _shade_regimes(ax, t, r["regime_measured"])
    ax.plot(t, u, color="k", lw=1.5, label="simulation")
    ax.plot(t, r["ode_model"]["u"], ls="--", color="tab:red",
            label=f"ODE, model F(u), c = {r['ode_model']['drag']:.3g}")
    if "ode_capillary" in r:
        ax.plot(t, r["ode_capillary"]["u"], ls="-.", color="tab:green",
                label=f"ODE, capillary statics F(u) (area held), c = {r['ode_capillary']['drag']:.3g}")
    if "ode_measured" in r:
        ax.plot(t, r["ode_measured"]["u"], ls=":", color="tab:purple",
                label=f"ODE, measured quasi-static F(u), c = {r['ode_measured']['drag']:.3g}")
    for v, name in ((r["u2_model"], "$u_2$"), (r["u1_model"], "$u_1$")):
        ax.axhline(v, color="0.6", lw=0.8, ls="-.")
        ax.axhline(-v, color="0.6", lw=0.8, ls="-.")
        ax.text(t[-1], v, " " + name, va="center", fontsize=8, color="0.4")
    ax.axhline(0, color="0.3", lw=0.8)
    ax.set_ylabel("u (r_c)")
    ax.set_title(f"{r['file'].split('/')[-1]}: released pad, M = {r['mass']:g}; theta_b = {r['theta_bottom']:g}, "
                 f"theta_t = {r['theta_top']:g} deg", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    _wet_lengths(axw, t, r)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ------------------------------------------------------------ the prediction from measured parts
# tau: the start of a drag run's ramp that is left out (the flow between the pads and the
# lines' dynamic angles settle within a few tau at these speeds)
RAMP_SETTLE = 10.0


def _stiffness(u, F, Fe, upto):
    """k of F = -k u through the origin, weighted by the errors, over 0 < u <= upto: (k,
    its error, the u-steps used)."""
    sel = (u > 0) & (u <= upto + 1e-9) & np.isfinite(F) & (Fe > 0)
    if not sel.any():
        return float("nan"), float("nan"), 0
    w = 1.0 / Fe[sel] ** 2
    k = -float(np.sum(w * u[sel] * F[sel]) / np.sum(w * u[sel] ** 2))
    return k, float(1.0 / math.sqrt(np.sum(w * u[sel] ** 2))), int(sel.sum())


def quasi_static(path):
    """The driven quasi-static sweep of the bridge (shear.mode = 'steps'): its per-u-step
    mean force (bridge analysis, block errors) on the way out, as arrays u, F, F_err over
    the u-steps that have a force, and F(u) odd in u (`force`); where the sweep came back
    (shear.sweep = 'return'), the same of the way back (`back`: u, F, F_err, force, from
    u = 0 to the turning point, which both branches share), else None.  Its measured u1
    (the model's where none was measured); the stiffness k at u = 0 of the branch back
    where there is one (the branch a released pad's history follows), else of the branch
    out: a line through the origin weighted by the errors over the u-steps up to u1/2 (the
    small oscillations' range: past it the lines start to give and the slope falls); and
    the outbound line up to u1/2 and up to u1 (k_out, k_to_u1)."""
    qs = bridge_analysis.analyze(path)
    u = np.array(qs["u"], dtype=float)
    F = _arr_or_nan(qs["F"])
    Fe = _arr_or_nan(qs["F_err"])
    ok = np.isfinite(F) & np.isfinite(Fe)
    u, F, Fe = u[ok], F[ok], Fe[ok]
    u1 = qs.get("u1_measured")
    u1_used = float(u1) if u1 is not None else float(qs["u1_model"])
    back = None
    ret = qs.get("return")
    if ret and ret.get("u"):
        scale = float(qs["surface_tension"]) * float(qs["length_normal"])
        ub = np.array(ret["u"], dtype=float)[::-1]
        Fb = _arr_or_nan(ret["F_over_gammaL"])[::-1] * scale
        eb = _arr_or_nan(ret["F_over_gammaL_err"])[::-1] * scale
        keep = np.isfinite(Fb) & np.isfinite(eb)
        ub, Fb, eb = np.append(ub[keep], u[-1]), np.append(Fb[keep], F[-1]), np.append(eb[keep], Fe[-1])
        back = {"u": ub, "F": Fb, "F_err": eb, "force": odd_force(ub, Fb)}
    k_out, k_out_err, n_out = _stiffness(u, F, Fe, 0.5 * u1_used)
    k, k_err, n = (_stiffness(back["u"], back["F"], back["F_err"], 0.5 * u1_used) if back is not None
                   else (k_out, k_out_err, n_out))
    k_u1, k_u1_err, _ = _stiffness(u, F, Fe, u1_used)
    return {"file": str(path), "u": u, "F": F, "F_err": Fe, "back": back, "k": k, "k_err": k_err, "k_points": n,
            "k_branch": "back" if back is not None else "out", "k_out": k_out, "k_out_err": k_out_err,
            "k_upto": 0.5 * u1_used, "k_to_u1": k_u1, "k_to_u1_err": k_u1_err,
            "u1": None if u1 is None else float(u1), "u1_for_k": u1_used, "u2": qs.get("u2_measured"),
            "gap": _arr_or_nan(qs["gap"])[ok] if "gap" in qs else None, "force": odd_force(u, F)}


def _interp_weights(u, grid):
    """For each u, the linear interpolation's weights on the nodes of `grid` (held at its
    ends), summed: the weight of each node in the mean of the interpolant over the u."""
    w = np.zeros(grid.size)
    x = np.clip(np.abs(u), grid[0], grid[-1])
    k = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    f = (x - grid[k]) / (grid[k + 1] - grid[k])
    np.add.at(w, k, 1.0 - f)
    np.add.at(w, k + 1, f)
    return w / max(u.size, 1)


def read_ramp(path):
    """A driven run at constant velocity (shear.mode = 'ramp'): (v, t, u, F) over its
    ramp, t from the ramp's start (tau), F the fluid's force on the top pad along x without
    the wall friction's random kicks (force_top_nonrandom, where the run has it; else the
    full force_top, same mean, far noisier)."""
    with output.open_run(path) as h5:
        scene = scenes.of_run(h5, path)
        if scene["shear"]["mode"] != "ramp":
            raise ValueError(f"{path}: not a drag run (shear.mode = 'ramp', got {scene['shear']['mode']!r})")
        steps, u = output.read_observable(h5, "u")
        name = "force_top_nonrandom" if output.has_observable(h5, "force_top_nonrandom") else "force_top"
        _, F = output.read_observable(h5, name)
    eq0, dt = scene["run"]["equilibration"], scene["run"]["dt"]
    on = steps > eq0
    return float(scene["shear"]["velocity"]), (steps[on] - eq0) * dt, u.reshape(-1)[on], F[on, 0]


def drag_of_ramp(path, qs, settle=RAMP_SETTLE):
    """One drag run against the quasi-static F_qs(u): the mean of F - F_qs(u) over its
    ramp after `settle` tau and within the sweep's u (block error of the run's series and,
    in quadrature, the sweep's errors as they enter the mean of F_qs), and c = -dF / v."""
    v, t, u, F = read_ramp(str(path))
    sel = (t >= settle) & (np.abs(u) <= qs["u"][-1] + 1e-9)
    if sel.sum() < 16:
        raise ValueError(f"{path}: fewer than 16 samples of the ramp after {settle:g} tau within the sweep's u "
                         f"(<= {qs['u'][-1]:g})")
    dF = F[sel] - np.array([qs["force"](x) for x in u[sel]])
    b = block_average(dF)
    qs_err = float(math.sqrt(np.sum((_interp_weights(u[sel], qs["u"]) * qs["F_err"]) ** 2)))
    return {"file": str(path), "velocity": v, "u_range": [float(u[sel][0]), float(u[sel][-1])],
            "samples": int(sel.sum()), "dF": b.mean, "dF_err_run": b.err, "dF_err_sweep": qs_err,
            "converged": bool(b.converged), "c": -b.mean / v, "c_err": math.hypot(b.err, qs_err) / v}


def drag_fit(ramps):
    """c of dF = -c v through the origin over the drag runs, weighted by their own errors;
    the sweep's error, common to every run (the same F_qs under each), added in full:
    (c, c_err, chi2 of the runs about the line, and the intercept a of dF = a - c v fitted
    with it free, with its error: a check that dF vanishes as v does)."""
    v = np.array([r["velocity"] for r in ramps])
    dF = np.array([r["dF"] for r in ramps])
    s = np.array([r["dF_err_run"] for r in ramps])
    common = float(np.mean([r["dF_err_sweep"] for r in ramps]))
    w = 1.0 / s ** 2
    c = -float(np.sum(w * v * dF) / np.sum(w * v * v))
    stat = 1.0 / math.sqrt(float(np.sum(w * v * v)))
    shift = common * float(np.sum(w * v) / np.sum(w * v * v))
    chi2 = float(np.sum(w * (dF + c * v) ** 2))
    a = a_err = float("nan")
    if v.size >= 3:
        X = np.stack([np.ones_like(v), -v], axis=1)
        cov = np.linalg.inv(X.T @ (w[:, None] * X))
        a = float((cov @ X.T @ (w * dF))[0])
        a_err = float(math.sqrt(cov[0, 0]))
    return c, math.hypot(stat, shift), chi2, a, a_err


def turning_points(t, u):
    """Indices of the run's turning points: the largest |u| between successive crossings of
    u = 0 (the first from the release to the first crossing)."""
    bounds = [0, *(_crossings(u) + 1).tolist(), u.size]
    return [a + int(np.argmax(np.abs(u[a:b]))) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def two_swings_end(t, u):
    """The index where the first two swings end: the release (at u0) to the far turning
    point is the first, back to the next turning point the second; the run's end when it
    has fewer."""
    tp = turning_points(t, u)
    return tp[2] if len(tp) > 2 else u.size - 1


def pull_while_sliding(data, measured, qs_force):
    """The released pad's conservative pull while both lines slide (the measured R3 from
    the release, before the first sample that is not) over the quasi-static F_qs at the
    same u: (ratio, its error from the pull's block error, samples, the mean pull, the mean
    F_qs there); nans with fewer than 16 samples."""
    not3 = np.flatnonzero(measured != "R3")
    n = int(not3[0]) if not3.size else measured.size
    if n < 16:
        return float("nan"), float("nan"), n, float("nan"), float("nan")
    u = data["u"].reshape(-1)[:n]
    b = block_average(data["force_top_conservative"][:n, 0])
    ref = float(np.mean([qs_force(x) for x in u]))
    return b.mean / ref, abs(b.err / ref), n, b.mean, ref


def predict(released, sweep, ramps, poiseuille=None):
    """Self-alignment predicted from measured parts (docs/alignment.md): the released run
    (shear.mode = 'released'), the driven quasi-static sweep of the same bridge (`sweep`),
    the drag runs at constant velocities (`ramps`) and, optionally, a Poiseuille run of the
    same liquid for its viscosity.  The ODE M u'' = F_qs(u) - c u', F_qs and c measured and
    nothing fitted, from the release; JSON-ready dict (the keys in docs/alignment.md)."""
    data, bridge, mass = read(str(released))
    L, h = float(bridge["L"]), float(bridge["h"])
    W = float(bridge["width"]) if bridge["pad"] == "strip" else L
    gamma = float(bridge["surface_tension"])
    tb, tt = math.radians(bridge["theta_bottom"]), math.radians(bridge["theta_top"])
    t, u = data["t"], data["u"].reshape(-1)
    v = data["pad_velocity"][:, 0]
    u0, v0 = float(u[0]), float(v[0])
    qs = quasi_static(str(sweep))
    runs = [drag_of_ramp(p, qs) for p in ramps]
    c, c_err, chi2, a, a_err = drag_fit(runs)
    measured = regimes_measured(data["wet_length"], L)

    def model_force(x):
        return gamma * W * float(model.force(abs(x), h, tb, tt)) * math.copysign(1.0, x)

    # the pad comes back from u0: the sweep's branch back is the one with its history (the
    # drag runs go out, and are set against the branch out)
    pull_force = qs["back"]["force"] if qs["back"] is not None else qs["force"]
    end = two_swings_end(t, u)
    win = slice(0, end + 1)

    def rms_of(force):
        x = ode_trajectory(t, u0, v0, mass, force, c)
        return x, float(np.sqrt(np.mean((x[win] - u[win]) ** 2)))

    u_pred, rms = rms_of(pull_force)
    u_model, rms_model = rms_of(model_force)
    rms_out = rms_of(qs["force"])[1] if qs["back"] is not None else rms
    dev = np.abs(u_pred - u)
    parts = np.flatnonzero(dev > 0.3)
    ratio, ratio_err, n3, pull, pull_ref = pull_while_sliding(data, measured, pull_force)
    ratio_out, ratio_out_err, _, _, pull_out = pull_while_sliding(data, measured, qs["force"])
    cap = capillary_force(bridge, gamma, W, abs(u0))
    pull_statics = (float(np.mean([cap(x) for x in u[:n3]])) if cap is not None and n3 else None)
    u1_model = float(model.u1(h, tb, tt))
    u1 = qs["u1"] if qs["u1"] is not None else u1_model
    sw = swings(t, u)
    T, T_err, n_small = small_period(sw, 0.5 * u1)
    k, k_err = qs["k"], qs["k_err"]
    T_k = 2 * math.pi * math.sqrt(mass / k) if k > 0 else float("nan")
    T_k_err = 0.5 * T_k * k_err / k if k > 0 else float("nan")
    k1 = gamma * W * float(model.k1(0.0, h))
    res = {"released": str(released), "sweep": str(sweep), "drag_runs": runs, "mass": mass, "L": L, "h": h,
           "width": W, "theta_bottom": bridge["theta_bottom"], "theta_top": bridge["theta_top"],
           "surface_tension": gamma, "u0": u0,
           "regime_order": first_order(measured), "regime_order_model": first_order(model.regime(u, h, tb, tt)),
           "pull_ratio": ratio, "pull_ratio_err": ratio_err, "pull_samples": n3,
           "pull": pull, "pull_quasi_static": pull_ref, "pull_statics": pull_statics,
           "pull_branch": "back" if qs["back"] is not None else "out", "pull_ratio_out": ratio_out,
           "pull_ratio_out_err": ratio_out_err, "pull_quasi_static_out": pull_out,
           "pull_F3": gamma * W * float(model.F3(0.0, tb, tt)) * math.copysign(1.0, u0),
           "drag_c": c, "drag_c_err": c_err, "drag_chi2": chi2, "drag_intercept": a, "drag_intercept_err": a_err,
           "speed_max": float(np.max(np.abs(v))),
           "prediction_rms": rms, "prediction_rms_model": rms_model, "prediction_rms_out": rms_out, "prediction_window": float(t[end]),
           "prediction_parts": float(t[parts[0]]) if parts.size else None,
           "period": T, "period_err": T_err, "period_swings": n_small, "period_amplitude_below": 0.5 * u1,
           "period_from_k": T_k, "period_from_k_err": T_k_err, "k": k, "k_err": k_err, "k_points": qs["k_points"],
           "k_upto": qs["k_upto"], "k_to_u1": qs["k_to_u1"], "k_to_u1_err": qs["k_to_u1_err"],
           "k_branch": qs["k_branch"], "k_out": qs["k_out"], "k_out_err": qs["k_out_err"],
           "k1_model": k1, "period_model": 2 * math.pi * math.sqrt(mass / k1),
           "u1_sweep": qs["u1"], "u2_sweep": qs["u2"], "u1_model": u1_model, "u2_model": float(model.u2(h, tb, tt)),
           "swings": [list(x) for x in sw], "swings_prediction": [list(x) for x in swings(t, u_pred)],
           "t": [float(x) for x in t], "u": [float(x) for x in u], "u_prediction": [float(x) for x in u_pred],
           "u_model": [float(x) for x in u_model],
           "wet_length": {"bottom": [float(x) for x in data["wet_length"][:, 0]],
                          "top": [float(x) for x in data["wet_length"][:, 1]]},
           "regime_measured": [str(r) for r in measured],
           "quasi_static": {"u": [float(x) for x in qs["u"]], "F": [float(x) for x in qs["F"]],
                            "F_err": [float(x) for x in qs["F_err"]],
                            "F_model": [model_force(x) for x in qs["u"]],
                            "back": None if qs["back"] is None else
                            {k: [float(x) for x in qs["back"][k]] for k in ("u", "F", "F_err")}}}
    if poiseuille is not None:
        from . import slit
        p = slit.analyze(str(poiseuille))
        eta, b = p["viscosity"], p["slip_length"]
        res.update({"poiseuille": str(poiseuille), "viscosity": eta, "viscosity_err": p["viscosity_err"],
                    "slip_length": b, "slip_length_err": p["slip_length_err"],
                    # the liquid sheared between the pads (Couette, the slip at either face
                    # adding b to the gap), the menisci's flow and the lines' friction left out
                    "drag_lubrication": eta * L * W / (h + 2 * b),
                    "drag_lubrication_err": p["viscosity_err"] * L * W / (h + 2 * b)})
    return res


def _pm(x, e, fmt="{:.4g}"):
    if x is None or not np.isfinite(x):
        return "n/a"
    return fmt.format(x) + ("" if e is None or not np.isfinite(e) else " +- " + f"{e:.2g}")


def _branch(name):
    return "its branch back from u0" if name == "back" else "its branch out"


def format_prediction(r):
    """The prediction's summary, a few lines."""
    drags = "; ".join(f"v = {d['velocity']:.3g}: F - F_qs = {d['dF']:.3g} +- {math.hypot(d['dF_err_run'], d['dF_err_sweep']):.2g}"
                      for d in r["drag_runs"])
    lines = [f"{r['released']}: released pad, M = {r['mass']:g}, from u0 = {r['u0']:.3g} (L = {r['L']:g}, "
             f"h = {r['h']:g}, theta_b = {r['theta_bottom']:.3g}, theta_t = {r['theta_top']:.3g} deg, "
             f"gamma = {r['surface_tension']:.4g})",
             f"regimes in the order they appear: {' -> '.join(r['regime_order'])} (the model's from |u|: "
             f"{' -> '.join(r['regime_order_model'])})",
             f"pull while both lines slide ({r['pull_samples']} samples): conservative force "
             f"{_pm(r['pull'], None)} against the driven sweep's F_qs {_pm(r['pull_quasi_static'], None)} there "
             f"({_branch(r['pull_branch'])}): ratio {_pm(r['pull_ratio'], r['pull_ratio_err'])}"
             + (f" (the branch out: {_pm(r['pull_ratio_out'], r['pull_ratio_out_err'])})"
                if r["pull_branch"] == "back" else "")
             + f"; F3 = {r['pull_F3']:.4g}, the strip's capillary statics there {_pm(r['pull_statics'], None)}",
             f"drag, driven at constant velocity ({drags}): c = {_pm(r['drag_c'], r['drag_c_err'])} "
             f"(chi2 {r['drag_chi2']:.2g} over {len(r['drag_runs'])} runs; intercept with it free "
             f"{_pm(r['drag_intercept'], r['drag_intercept_err'])}); the released pad's top speed "
             f"{r['speed_max']:.3g}"]
    if "viscosity" in r:
        lines.append(f"viscosity (Poiseuille) {_pm(r['viscosity'], r['viscosity_err'])}, slip length "
                     f"{_pm(r['slip_length'], r['slip_length_err'], '{:.3f}')}: lubrication eta L W / (h + 2 b) = "
                     f"{_pm(r['drag_lubrication'], r['drag_lubrication_err'])}")
    amps = ", ".join(f"{x[2]:.3g}" for x in r["swings"][:4]) or "none"
    pamps = ", ".join(f"{x[2]:.3g}" for x in r["swings_prediction"][:4]) or "none"
    parts = ("never" if r["prediction_parts"] is None else f"first at t = {r['prediction_parts']:.4g} tau")
    out = (f", the branch out: {r['prediction_rms_out']:.3g}" if r["pull_branch"] == "back" else "")
    lines += [f"prediction M u'' = F_qs(u) - c u' (nothing fitted; F_qs {_branch(r['pull_branch'])}): rms "
              f"{r['prediction_rms']:.3g} r_c over the first two swings (t <= {r['prediction_window']:.4g} tau; "
              f"the model's F(u) with the same c: {r['prediction_rms_model']:.3g}{out}); it parts from the run by "
              f"more than 0.3 r_c {parts}",
              f"half-swing amplitudes: run {amps}; prediction {pamps}",
              f"period of the swings below u1/2 = {r['period_amplitude_below']:.3g}: "
              f"{_pm(r['period'], r['period_err'])} tau ({r['period_swings']} half-swings) against "
              f"2 pi sqrt(M/k) = {_pm(r['period_from_k'], r['period_from_k_err'])}, k = {_pm(r['k'], r['k_err'])} "
              f"from the sweep's {r['k_points']} u-steps up to u1/2 = {r['k_upto']:.3g}, {_branch(r['k_branch'])} "
              f"(the branch out: {_pm(r['k_out'], r['k_out_err'])}, up to u1: "
              f"{_pm(r['k_to_u1'], r['k_to_u1_err'])}; model k1 = 2 gamma W / h = {r['k1_model']:.4g}, "
              f"2 pi sqrt(M/k1) = {r['period_model']:.4g})"]
    return "\n".join(lines)


def prediction_figure(r, path):
    """The released run against the prediction and the model's ODE (with the measured
    drag), the regimes shaded, the wet lengths below; on the right the driven sweep's
    F_qs(u) against the model's and the drag runs' F - F_qs against v."""
    plt = pyplot()
    t, u = np.array(r["t"]), np.array(r["u"])
    fig = plt.figure(figsize=(11.5, 6.4), constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[2.3, 1], height_ratios=[3, 1.5])
    ax, axw = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0])
    axf, axd = fig.add_subplot(gs[0, 1]), fig.add_subplot(gs[1, 1])
    _shade_regimes(ax, t, r["regime_measured"])
    ax.plot(t, u, color="k", lw=1.5, label="released run")
    ax.plot(t, r["u_prediction"], color="tab:purple", lw=1.3,
            label=f"prediction: measured F_qs(u), c = {r['drag_c']:.3g} (rms {r['prediction_rms']:.2f})")
    ax.plot(t, r["u_model"], color="tab:red", ls="--", lw=1.1,
            label=f"the model's F(u), same c (rms {r['prediction_rms_model']:.2f})")
    span = max(float(np.max(u) - np.min(u)), 1e-6)
    ax.set_ylim(float(np.min(u)) - 0.25 * span, float(np.max(u)) + 0.25 * span)   # the run's range
    ax.axvline(r["prediction_window"], color="0.5", ls=":", lw=1)
    ax.text(r["prediction_window"], float(np.min(u)) - 0.2 * span, " end of the first two swings", fontsize=7,
            color="0.4")
    ax.axhline(0, color="0.3", lw=0.8)
    ax.set_ylabel("u (r_c)")
    ax.set_title(f"released pad, M = {r['mass']:g}, u0 = {r['u0']:.3g}: L = {r['L']:g}, h = {r['h']:g}, "
                 f"theta_b = {r['theta_bottom']:.3g}, theta_t = {r['theta_top']:.3g} deg", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    _wet_lengths(axw, t, r)
    axw.set_xlim(ax.get_xlim())
    q = r["quasi_static"]
    axf.errorbar(q["u"], q["F"], yerr=q["F_err"], fmt="o", ms=3, color="k", label="driven sweep F_qs, out")
    if q.get("back"):
        axf.errorbar(q["back"]["u"], q["back"]["F"], yerr=q["back"]["F_err"], fmt="s", ms=3, mfc="none",
                     color="tab:purple", label="... and back (the prediction's)")
    axf.plot(q["u"], q["F_model"], color="tab:red", ls="--", label="model")
    axf.set_xlabel("u (r_c)")
    axf.set_ylabel("F (kT/r_c)")
    axf.legend(fontsize=7)
    axf.set_title("the pull, driven quasi-statically", fontsize=9)
    vs = np.array([d["velocity"] for d in r["drag_runs"]])
    dF = np.array([d["dF"] for d in r["drag_runs"]])
    de = np.array([math.hypot(d["dF_err_run"], d["dF_err_sweep"]) for d in r["drag_runs"]])
    axd.errorbar(vs, dF, yerr=de, fmt="s", ms=4, color="k", label="drag runs")
    vv = np.linspace(0, vs.max() * 1.1, 20)
    axd.plot(vv, -r["drag_c"] * vv, color="tab:purple", label=f"-c v, c = {r['drag_c']:.3g} +- {r['drag_c_err']:.2g}")
    if "drag_lubrication" in r:
        axd.plot(vv, -r["drag_lubrication"] * vv, color="0.5", ls=":", label=f"eta L W/(h+2b) = {r['drag_lubrication']:.3g}")
    axd.axvline(r["speed_max"], color="0.6", lw=0.8, ls="-.", label="the released pad's top speed")
    axd.axhline(0, color="0.3", lw=0.8)
    axd.set_xlabel("v (r_c/tau)")
    axd.set_ylabel("F - F_qs (kT/r_c)")
    axd.legend(fontsize=7)
    axd.set_title("the drag, driven at constant velocity", fontsize=9)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
