"""Analysis of a liquid-bridge run against the analytic model (`dpdbridge.analysis.model`).

A bridge run displaces the top pad in quasi-static u-steps and samples, during each
step's sampling window, the force on both pads and the fluid density in the layer next
to each pad's wetted face (binned along x).  Per u-step (stage) this module computes

* the lateral force, block-averaged (Flyvbjerg-Petersen, :mod:`dpdbridge.analysis.blocking`), with
  four estimators: the antisymmetric ``(F_top - F_bottom)/2`` along x of the full forces
  (``F_full``: the fluctuations common to both pads cancel), the full force on each pad,
  and the antisymmetric conservative-only estimator (``F_conservative``).  ``F`` is the
  conservative one on smooth walls (field forces and reflections: the friction, whose
  mean is zero on a pad at rest, only adds noise, 20x the variance in a test bridge) and
  the full one on particle walls (``F_estimator`` says which);
* ``F/(gamma L)``: divided by the measured liquid-vapour tension and by the length of
  contact line normal to the motion (the strip width ``W`` for strip pads, i.e. the force
  per unit width; the side ``L`` for square pads), the model's dimensionless force;
* the four contact lines (``dpdbridge.contact.pad_lines`` on the stage's mean contact
  density profiles, as the engine's protocol computes them; the bottom pad spans
  ``[-L/2, L/2]``, the top pad ``[-L/2+u, L/2+u]``) and each pad's wet fraction (wet
  length / L), with standard errors from the scatter of the lines of `LINE_BLOCKS`
  consecutive blocks of the stage's samples (the lines of one sample's profile are too
  noisy to block-average: a bin of a 1 r_c layer holds a dozen particles);
* the measured regime bounds: the displacement where each pad's wet length starts to fall
  (the paper's Fig. 4 criterion, :func:`wet_length_breakpoint`); ``u1_measured`` is the
  first of the two, ``u2_measured`` the second;
* the relative error of F at the model's ``u_max`` (the quantity of the paper's Table I).

Input layout (written by the engine): ``/parameters`` attribute ``bridge`` (JSON: ``L``,
``h``, ``width``, ``pad``, ``confinement``, ``theta_bottom``, ``theta_top``, ``theta_of``,
``surface_tension`` (+ ``_err``), ``liquid_density``, ``contact_level``, ``x_edges``,
``x_centre``, optionally ``u_max_model``) and the time series
``/series/<name>/{step,value}`` of
``u``, ``stage``, ``gap``, ``force_top``, ``force_bottom`` (+ ``_conservative``) [n, 3]
and ``contact_density_bottom``/``_top`` [n, nb], sampled in each u-step's window; the
per-u ``qs_*`` summaries are not used except to drop an unfinished last u-step.

Lengths in r_c, forces in kT/r_c, the surface tension in kT/r_c^2, angles in degrees in
the result (the model takes radians).  The result of :func:`analyze` is JSON-ready:
missing values are ``None``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from dpdbridge import estimate, output, scene as scenes
from dpdbridge.contact import CONTACT_LINES, PADS, pad_lines
from dpdbridge.jsonsafe import json_float as _json_float, json_list as _json_list

from . import capillary2d, model
from .blocking import block_average

REQUIRED_KEYS = ("L", "h", "pad", "theta_bottom", "theta_top", "surface_tension", "x_edges", "x_centre")
REQUIRED_SERIES = ("u", "stage", "force_top", "force_bottom",
                   "contact_density_bottom", "contact_density_top")

# A fall of the wet length is believed when it exceeds this many residual standard
# deviations of the breakpoint fit (and the floor given by the caller).
FALL_SIGMAS = 3.0
# Floor of the detectable fall, as a fraction of the profile's bin width: the contact
# lines are interpolated to well below one bin, not to arbitrarily small lengths.
FALL_FLOOR_BINS = 0.5
# u_max counts as reached when the largest u is within this fraction of it.
UMAX_TOLERANCE = 1e-3
# A stage's contact lines get their error from this many blocks of its samples, each
# block's mean profile giving one set of lines; the blocks are taken as independent
# (each spans several tau of a 5,000-step window), as dpdbridge.analysis.droplet does for angles.
LINE_BLOCKS = 8


# ------------------------------------------------------------------ breakpoint fit
@dataclass(frozen=True)
class Breakpoint:
    """Fit of ``w(u) = c`` for ``u <= u_b``, ``c - s (u - u_b)`` beyond (``s >= 0``).

    ``u_b`` is nan (and ``found`` False) when no fall is seen.  ``drop`` is the fitted
    fall at the largest u, ``sigma`` the residual standard deviation, ``threshold`` the
    fall that had to be exceeded.  Lengths in the unit of ``w``, ``u`` in its own.
    """
    u_b: float
    plateau: float
    slope: float
    drop: float
    sigma: float
    threshold: float
    found: bool


def _fit_hinges(u, w, cand):
    """Least squares of w = c - s max(u - ub, 0) for each candidate ub; s clipped at 0.
    Returns (sse, c, s), each [len(cand)]."""
    X = np.maximum(u[None, :] - cand[:, None], 0.0)          # [m, n]
    n = u.size
    sx, sxx = X.sum(1), (X * X).sum(1)
    sw, sxw = w.sum(), (X * w[None, :]).sum(1)
    det = n * sxx - sx * sx
    with np.errstate(divide="ignore", invalid="ignore"):
        c = (sxx * sw - sx * sxw) / det
        b = (n * sxw - sx * sw) / det                          # w = c + b X, b = -s
    flat = ~(det > 1e-12 * np.maximum(n * sxx, 1e-300)) | (b > 0)
    c = np.where(flat, w.mean(), c)
    s = np.where(flat, 0.0, -b)
    r = w[None, :] - (c[:, None] - s[:, None] * X)
    return (r * r).sum(1), c, s


# a depinned contact line slides: the wet length falls by about as much as the pad
# moves (slope 1 for one sliding line); a slower shrink is the interface creeping at a
# pinned line, not depinning
MIN_SLIDE_SLOPE = 0.3


def wet_length_breakpoint(u, w, min_drop=0.0, min_after=2, n_sub=64, min_slope=MIN_SLIDE_SLOPE):
    r"""Where a wet-length series ``w(u)`` starts to fall (paper's Fig. 4 criterion).

    Fits the constant-then-linear-decrease function ``c`` (``u <= u_b``),
    ``c - s (u - u_b)`` (``u > u_b``, ``s >= 0``) by least squares, ``u_b`` continuous
    (a grid of ``n_sub`` points per interval of ``u``, then refined), with at least
    ``min_after`` samples beyond ``u_b``.  A fall is *seen* when

    * the fitted fall at the largest u, ``s (u_last - u_b)``, is at least the threshold
      ``max(min_drop, 3 sigma)`` (``sigma``: residual standard deviation of the fit), and
    * at least ``min_after`` samples beyond ``u_b`` lie below ``c`` by more than half the
      threshold (one stray sample is not a fall), and
    * the fitted slope ``s`` is at least ``min_slope`` (in units of w per unit of u: a
      sliding line, not a creeping one);

    otherwise ``u_b`` is nan.  ``u`` [n], ``w`` [n] (any units; ``min_drop`` in the unit
    of ``w``).  Samples are sorted by ``u``; non-finite ones are dropped.
    """
    u = np.asarray(u, dtype=float)
    w = np.asarray(w, dtype=float)
    ok = np.isfinite(u) & np.isfinite(w)
    u, w = u[ok], w[ok]
    order = np.argsort(u, kind="stable")
    u, w = u[order], w[order]
    n = u.size
    nan = float("nan")
    if n < min_after + 2 or u[-1] <= u[0]:
        plateau = float(w.mean()) if n else nan
        return Breakpoint(nan, plateau, 0.0, 0.0, 0.0, float(min_drop), False)
    # u_b in [u_0, u_k] with at least min_after samples strictly beyond it
    k_last = n - 1 - min_after
    ints = [np.linspace(u[k], u[k + 1], n_sub, endpoint=False) for k in range(k_last + 1)
            if u[k + 1] > u[k]]
    cand = np.unique(np.concatenate(ints)) if ints else u[:1]
    sse, c, s = _fit_hinges(u, w, cand)
    j = int(np.argmin(sse))
    # refine on a finer grid around the best candidate
    step = (u[-1] - u[0]) / max(cand.size, 1)
    fine = np.linspace(max(cand[j] - 2 * step, u[0]), min(cand[j] + 2 * step, u[k_last + 1]),
                       4 * n_sub)
    fine = fine[(u > fine[:, None]).sum(1) >= min_after]
    if fine.size:
        sse2, c2, s2 = _fit_hinges(u, w, fine)
        j2 = int(np.argmin(sse2))
        if sse2[j2] < sse[j]:
            cand, sse, c, s, j = fine, sse2, c2, s2, j2
    ub, cj, sj = float(cand[j]), float(c[j]), float(s[j])
    sigma = float(math.sqrt(sse[j] / (n - 3))) if n > 3 else 0.0
    thr = max(float(min_drop), FALL_SIGMAS * sigma)
    drop = sj * (u[-1] - ub)
    below = int(np.sum((u > ub) & (w < cj - 0.5 * thr)))
    found = drop > 0 and drop >= thr and below >= min_after and sj >= min_slope
    return Breakpoint(ub if found else nan, cj, sj, float(drop), sigma, thr, bool(found))


# ------------------------------------------------------------------------ reading
def _open(path):
    try:
        return output.open_run(path)
    except output.OutputError as e:
        raise ValueError(str(e)) from None


def read_bridge_parameters(h5, path):
    """The ``/parameters`` ``bridge`` JSON of an open run, checked; ValueError if absent."""
    attrs = h5["parameters"].attrs
    if "bridge" not in attrs:
        raise ValueError(f"{path}: not a bridge run (no 'bridge' attribute in /parameters)")
    try:
        bridge = json.loads(attrs["bridge"])
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: /parameters bridge is not valid JSON ({e})") from None
    missing = [k for k in REQUIRED_KEYS if bridge.get(k) is None]
    if missing:
        raise ValueError(f"{path}: /parameters bridge lacks {', '.join(missing)}")
    if bridge["pad"] not in ("strip", "square"):
        raise ValueError(f"{path}: /parameters bridge pad must be 'strip' or 'square' "
                         f"(got {bridge['pad']!r})")
    if bridge["pad"] == "strip" and bridge.get("width") is None:
        raise ValueError(f"{path}: /parameters bridge lacks width (needed for strip pads)")
    if "wall_thickness" not in bridge and "scene" in attrs:
        # runs written before the pads' thickness was recorded: it is in the scene
        import tomllib
        try:
            bridge["wall_thickness"] = float(tomllib.loads(str(attrs["scene"]))["geometry"]["wall_thickness"])
        except (KeyError, TypeError, ValueError, tomllib.TOMLDecodeError):
            pass
    return bridge


def _series(h5, path, name, required=True):
    if not output.has_observable(h5, name):
        if required:
            raise ValueError(f"{path}: not a complete bridge run (no /{output.SERIES}/{name})")
        return None, None
    steps, values = output.read_observable(h5, name)
    m = min(len(steps), len(values))
    return np.asarray(steps[:m], dtype=np.int64), np.asarray(values[:m], dtype=float)


def _on_steps(ref_steps, steps, values, name, path):
    """values of a series at ref_steps (the samples of `u`); every step must be present."""
    if steps.size == ref_steps.size and np.array_equal(steps, ref_steps):
        return values
    idx = np.searchsorted(steps, ref_steps)
    idx = np.clip(idx, 0, max(steps.size - 1, 0))
    if steps.size == 0 or not np.array_equal(steps[idx], ref_steps):
        raise ValueError(f"{path}: /{output.SERIES}/{name} is not sampled on the steps of u")
    return values[idx]


# ----------------------------------------------------------------------- analysis
def _est(x):
    b = block_average(x)
    return float(b.mean), float(b.err), bool(b.converged)


def _vec3(a, name, path):
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{path}: /{output.SERIES}/{name} must hold [n, 3] values (got {a.shape})")
    return a


def _ratio_at(u, F, F_err, F_model, u0):
    """measured/model force ratio at u0 and its error: interpolated linearly between the
    two samples around u0 (the ratio, not F, so that the model's curvature and kinks,
    e.g. at u1, do not bias it); the nearest sample when u0 lies beyond the last one."""
    ok = F_model != 0
    us, q, qe = u[ok], F[ok] / F_model[ok], F_err[ok] / np.abs(F_model[ok])
    o = np.argsort(us, kind="stable")
    us, q, qe = us[o], q[o], qe[o]
    j = int(np.searchsorted(us, u0))
    if j >= us.size:
        return float(q[-1]), float(qe[-1])
    if us[j] == u0 or j == 0:
        return float(q[j]), float(qe[j])
    t = (u0 - us[j - 1]) / (us[j] - us[j - 1])
    return (float((1 - t) * q[j - 1] + t * q[j]),
            float(math.hypot((1 - t) * qe[j - 1], t * qe[j])))


def _mean_of(x, err, sel):
    """The mean of the selected x and its error (independent errors); nan, nan if none."""
    if not sel.any():
        return float("nan"), float("nan")
    return float(x[sel].mean()), float(np.sqrt(np.sum(err[sel] ** 2)) / sel.sum())


def r3_plateau(Fg, Fg_err, regime_model):
    """The mean F/(gamma W) over the u-steps the model puts in R3 (where the model's force is
    the constant -(cos theta_t + cos theta_b)) and its error; nan, nan without such steps."""
    Fg, Fg_err = np.asarray(Fg, dtype=float), np.asarray(Fg_err, dtype=float)
    return _mean_of(Fg, Fg_err, np.array([m == "R3" for m in regime_model], dtype=bool) & np.isfinite(Fg))


@dataclass(frozen=True)
class Setup:
    """What a bridge run says about itself (/parameters/bridge), checked: lengths, the
    calibrated angles (degrees and radians), the surface tension, the contact level."""
    L: float
    h: float
    pad: str
    W: float                  # the length of contact line normal to the motion (W, or L)
    gamma: float
    gamma_err: float
    theta_bottom: float
    theta_top: float
    theta_of: float | None
    confinement: str
    edges: np.ndarray
    x_centre: float           # the bottom pad's centre in box x: the origin of edges
    level: float
    liquid_density: float | None
    u_max: float
    estimator: str            # F's estimator: 'conservative' (smooth walls) or 'full'
    thickness: float = 1.0    # the pads' thickness (their side faces' height)
    gap: str = "fixed"        # the top pad's z: 'fixed' at h, or 'free' (a body under the load)
    load: float = 0.0         # free gap: the normal force the pad is held at (kT/r_c)

    @property
    def radians(self):
        """(theta_b, theta_t, theta_of or None) in radians, as the model takes them; under
        chemical confinement both pads sit in the same surroundings at theta_of."""
        tof = (math.radians(self.theta_of) if self.confinement == "chemical" and self.theta_of is not None
               else None)
        return math.radians(self.theta_bottom), math.radians(self.theta_top), tof

    @classmethod
    def from_parameters(cls, bridge, path, notes):
        L, h = float(bridge["L"]), float(bridge["h"])
        pad = bridge["pad"]
        gamma = float(bridge["surface_tension"])
        gamma_err = bridge.get("surface_tension_err")
        if gamma_err is None:
            gamma_err = 0.0
            notes.append("surface_tension_err missing: taken as 0")
        if not gamma > 0:
            raise ValueError(f"{path}: /parameters bridge surface_tension must be > 0 (got {gamma})")
        rho_l = bridge.get("liquid_density")
        level = bridge.get("contact_level")
        if level is None:
            if rho_l is None:
                raise ValueError(f"{path}: /parameters bridge lacks contact_level (and liquid_density)")
            level = 0.5 * float(rho_l)
        tb, tt = float(bridge["theta_bottom"]), float(bridge["theta_top"])
        umax = bridge.get("u_max_model")
        umax = float(model.u_max(L, h, math.radians(tb), math.radians(tt))) if umax is None else float(umax)
        return cls(L, h, pad, float(bridge["width"]) if pad == "strip" else L, gamma, float(gamma_err), tb, tt,
                   bridge.get("theta_of"), bridge.get("confinement", "topographic"),
                   np.asarray(bridge["x_edges"], dtype=float), float(bridge["x_centre"]), float(level),
                   None if rho_l is None else float(rho_l), umax,
                   "conservative" if bridge.get("walls_model") == "smooth" else "full",
                   float(bridge.get("wall_thickness", 1.0)), bridge.get("gap", "fixed"),
                   float(bridge.get("load") or 0.0))

    @property
    def edge(self):
        """The pads' edges for dpdbridge.analysis.capillary2d: 'gibbs' (topographic pads), or the
        largest angle the chemical step to the surroundings holds (theta_of, radians)."""
        if self.confinement == "topographic":
            return "gibbs"
        return "held" if self.theta_of is None else math.radians(self.theta_of)


# at u = 0 a bridge whose lines sit further than this fraction of L inside its pads does
# not fill them (the model has its lines at the edges)
FILLED_FRACTION = 0.98


def _note_unfilled_pads(rows, L, notes):
    """A note when, at u = 0, the liquid does not reach the pads' edges: it then slides on
    ideal pads until a line meets an edge, and R1 (lines pinned at the edges) is not the
    model's.  True if it noted so."""
    if not rows or abs(rows[0]["u"]) > 1e-9:
        return False
    wet = {p: rows[0].get(f"wet_{p}") for p in PADS}
    if any(w is None or not np.isfinite(w) for w in wet.values()):
        return False
    least = min(wet.values()) / L
    if least < FILLED_FRACTION:
        notes.append(f"at u = 0 the liquid wets {wet['bottom'] / L:.3f} of the bottom pad and {wet['top'] / L:.3f} "
                     f"of the top one: it does not reach the pads' edges, where the model (and the capillary "
                     f"reference, area L h) puts its lines; geometry.fill about {1 / least:.3f} times this "
                     f"run's fills them")
        return True
    return False


def _pad_lines(setup, bottom, top, u):
    """The four contact lines [4] and two wet lengths [2] of the mean of the profiles
    bottom, top [n, bins] (dpdbridge.contact.pad_lines)."""
    return pad_lines(bottom.mean(0), top.mean(0), setup.edges, setup.level, setup.L, u, setup.confinement)


def _line_errors(setup, bottom, top, u):
    """Standard errors of the lines [4] and wet lengths [2] of a stage: the scatter of
    those of LINE_BLOCKS consecutive blocks' mean profiles over sqrt(blocks); nan where
    fewer than two blocks give a line (a dry pad)."""
    k = min(LINE_BLOCKS, bottom.shape[0])
    per = [_pad_lines(setup, b, t, u) for b, t in zip(np.array_split(bottom, k), np.array_split(top, k))]
    out = []
    for x in (np.array([p[0] for p in per]), np.array([p[1] for p in per])):
        n = np.isfinite(x).sum(0)
        with np.errstate(invalid="ignore", divide="ignore"):
            sd = np.nanstd(np.where(n >= 2, x, 0.0), axis=0, ddof=1)
        out.append(np.where(n >= 2, sd / np.sqrt(np.maximum(n, 1)), np.nan))
    return out


def lines_force(lines, gap):
    """F/(gamma W) on the top pad of two straight menisci of tension gamma spanning the
    gap between the measured contact lines (bottom rear to top rear, bottom front to top
    front): what the lines' positions alone give for the lateral force, whatever held
    them there (nan where a line is missing)."""
    left = lines["top_rear"] - lines["bottom_rear"]
    right = lines["top_front"] - lines["bottom_front"]
    return float(-(left / math.hypot(left, gap) + right / math.hypot(right, gap)))


def scatter_error(x):
    """The noise of a smooth sequence's values, from their second differences:
    rms(x[i-1] - 2 x[i] + x[i+1]) / sqrt(6), nan for fewer than 4 values.  It holds
    whatever the values' correlation within each (a u-step's mean gap wanders on times
    longer than its sampling, which a block error cannot see)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 4:
        return float("nan")
    d2 = x[:-2] - 2 * x[1:-1] + x[2:]
    return float(np.sqrt(np.mean(d2 ** 2) / 6.0))


def stage_table(setup, steps, u_all, data, n_completed, discard, path, notes):
    """One row per u-step (stage): its samples, mean u and gap, the block-averaged forces
    of every estimator, and the contact lines and wet lengths of its mean density
    profiles (dpdbridge.contact.pad_lines).  Unfinished stages are left out."""
    vec = {k: _vec3(data[k], k, path) for k in ("force_top", "force_bottom")}
    cons = data["force_top_conservative"] is not None and data["force_bottom_conservative"] is not None
    if cons:
        for k in ("force_top_conservative", "force_bottom_conservative"):
            vec[k] = _vec3(data[k], k, path)
    fx = {k: v[:, 0] for k, v in vec.items()}
    # the normal force on the top pad, by the estimator that F uses (a free gap holds it at the load)
    fz_top = vec["force_top_conservative" if cons and setup.estimator == "conservative" else "force_top"][:, 2]
    nb = setup.edges.size - 1
    prof = {}
    for p in PADS:
        a = np.asarray(data[f"contact_density_{p}"], dtype=float)
        if a.ndim != 2 or a.shape[1] != nb:
            raise ValueError(f"{path}: /{output.SERIES}/contact_density_{p} must hold [n, {nb}] "
                             f"values for the {nb} bins of x_edges (got {a.shape})")
        prof[p] = a
    stage_all = np.rint(np.asarray(data["stage"], dtype=float).reshape(-1)).astype(np.int64)
    if steps.size == 0:
        raise ValueError(f"{path}: not a complete bridge run (no samples in /{output.SERIES}/u)")
    stages = list(dict.fromkeys(stage_all.tolist()))       # in order of appearance
    if n_completed is not None and n_completed < len(stages):
        notes.append(f"{len(stages) - n_completed} unfinished u-step(s) left out")
        stages = stages[:n_completed]
    rows = []
    for sid in stages:
        sel = stage_all == sid
        sel &= steps >= steps[sel][0] + int(discard)
        if sel.sum() < 2:
            notes.append(f"stage {sid}: fewer than 2 samples after discard, left out")
            continue
        r = {"stage": int(sid), "n": int(sel.sum()), "u": float(np.mean(u_all[sel]))}
        r["gap"], r["gap_err"] = ((setup.h, 0.0) if data["gap"] is None
                                  else _est(np.asarray(data["gap"], float).reshape(-1)[sel])[:2])
        anti = 0.5 * (fx["force_top"][sel] - fx["force_bottom"][sel])
        for key, x in (("F_full", anti), ("F_top", fx["force_top"][sel]), ("F_bottom", fx["force_bottom"][sel])):
            r[key], r[key + "_err"], r[key + "_converged"] = _est(x)
        if cons:
            ct, cb = fx["force_top_conservative"][sel], fx["force_bottom_conservative"][sel]
            for key, x in (("F_conservative", 0.5 * (ct - cb)), ("F_top_conservative", ct),
                           ("F_bottom_conservative", cb)):
                r[key], r[key + "_err"], r[key + "_converged"] = _est(x)
        best = "F_conservative" if setup.estimator == "conservative" else "F_full"
        r["F"], r["F_err"], r["converged"] = r[best], r[best + "_err"], r[best + "_converged"]
        r["Fz_top"], r["Fz_top_err"] = _est(fz_top[sel])[:2]
        bottom, top = prof["bottom"][sel], prof["top"][sel]
        lines, wet = _pad_lines(setup, bottom, top, r["u"])
        lines_err, wet_err = _line_errors(setup, bottom, top, r["u"])
        r["lines"] = dict(zip(CONTACT_LINES, (float(x) for x in lines)))
        r["lines_err"] = dict(zip(CONTACT_LINES, (float(x) for x in lines_err)))
        for p, w, e in zip(PADS, wet, wet_err):
            r[f"wet_{p}"], r[f"wet_{p}_err"] = float(w), float(e)
        r["F_lines"] = lines_force(r["lines"], r["gap"])
        rows.append(r)
    if not rows:
        raise ValueError(_no_u_step(path, discard, n_completed))
    return rows, cons


def _no_u_step(path, discard, n_completed):
    """Why a run has no u-step to analyse, with the step it ended at and the keys to change."""
    head = f"{path}: no u-step with samples to analyse"
    if discard and n_completed:
        return f"{head}: --discard {discard} drops every sample of its u-steps; give a smaller --discard"
    try:
        with output.open_run(path) as h5:
            scene = scenes.of_run(h5, path)
            last = int(h5["parameters/rng_counter"][0])
    except (KeyError, OSError, ValueError, scenes.SceneError):
        return f"{head} (after discard = {discard})"
    end = estimate.first_u_step_end(scene)
    if end is None or last >= end:
        return f"{head} (after discard = {discard})"
    return (f"{head}: the run ended at step {last:,}, before its first u-step was complete at step {end:,} "
            f"(run.equilibration = {scene['run']['equilibration']:,} + shear.sampling = "
            f"{scene['shear']['sampling']:,}); continue it with `dpdbridge run --resume {path} --steps {end}` (or "
            "more), or run it again with a smaller run.equilibration or shear.sampling")


class ModelComparison:
    """The outbound branch (u-steps up to the largest u) against the model: F/(gamma W)
    with the model's force and regime at each u, the measured u1, u2 (where each pad's
    wet length starts to fall), the relative error at u_max, chi2 by regime, and the R3
    plateau."""

    def __init__(self, setup, rows, notes):
        self.setup, self.rows = setup, rows
        s = setup
        tb, tt, tof = s.radians
        u = self.u = np.array([r["u"] for r in rows])
        bin_w = float(np.median(np.diff(s.edges)))
        self.breakpoints = {p: wet_length_breakpoint(u, [r[f"wet_{p}"] for r in rows],
                                                     min_drop=FALL_FLOOR_BINS * bin_w) for p in PADS}
        ub = {p: self.breakpoints[p].u_b for p in PADS}
        seen = sorted(v for v in ub.values() if math.isfinite(v))
        self.u1 = seen[0] if seen else float("nan")
        self.u2 = seen[1] if len(seen) > 1 else float("nan")
        self.first_depinned = (min(PADS, key=lambda p: ub[p] if math.isfinite(ub[p]) else math.inf)
                               if seen else None)
        fallen = np.zeros(u.size, dtype=int)
        for v in seen:
            fallen += u > v
        self.regime_measured = [("R1", "R2", "R3")[k] for k in fallen]
        self.norm = s.gamma * s.W
        self.Fg = np.array([r["F"] for r in rows]) / self.norm
        self.Fg_err = np.array([r["F_err"] for r in rows]) / self.norm
        self.F_model = np.atleast_1d(model.force(u, s.h, tb, tt, tof, tof))
        self.regime_model = [str(x) for x in np.atleast_1d(model.regime(u, s.h, tb, tt, tof, tof))]
        # relative error at the model's u_max (the paper's Table I), if the run got there
        self.F_model_at_umax = float(model.force(s.u_max, s.h, tb, tt, tof, tof))
        self.umax_reached = bool(s.u_max > 0 and u.max() >= s.u_max * (1 - UMAX_TOLERANCE))
        self.rel = self.rel_err = self.F_at = self.F_at_err = None
        if self.umax_reached and self.F_model_at_umax != 0:
            q, q_err = _ratio_at(u, self.Fg, self.Fg_err, self.F_model, s.u_max)
            self.F_at, self.F_at_err = self.F_model_at_umax * q, abs(self.F_model_at_umax) * q_err
            self.rel = q - 1.0
            self.rel_err = math.hypot(q_err, q * s.gamma_err / s.gamma)
        elif not self.umax_reached:
            notes.append(f"the run did not reach u_max = {s.u_max:.4g} (largest u = {u.max():.4g}): "
                         "no relative error at u_max")
        # the model holds up to eq. 12's u_max: a u-step beyond it is outside the model,
        # whatever regime its formulas give there
        self.beyond_u_max = u > s.u_max * (1 + UMAX_TOLERANCE)
        self.plateau, self.plateau_err = r3_plateau(self.Fg, self.Fg_err, self.regime_model)
        r3 = np.array([m == "R3" for m in self.regime_model], dtype=bool) & np.isfinite(self.Fg)
        self.plateau_n, self.plateau_n_beyond = int(r3.sum()), int((r3 & self.beyond_u_max).sum())
        self.plateau_model = float(model.F3(0.0, tb, tt))
        # agreement regime by regime: chi2 of (F - model)/error and the count
        self.chi2 = {}
        for reg in ("R1", "R2", "R3"):
            k = np.array([m == reg for m in self.regime_model], dtype=bool) & np.isfinite(self.Fg) & (self.Fg_err > 0)
            if k.any():
                self.chi2[reg] = [_json_float(np.sum(((self.Fg - self.F_model)[k] / self.Fg_err[k]) ** 2)),
                                  int(k.sum())]


class CapillaryReference:
    """The strip bridge's exact capillary statics (`dpdbridge.analysis.capillary2d`) at the run's u,
    in the run's own protocol: circular menisci of one curvature, the liquid's
    cross-section area held, Gibbs' criterion at a topographic pad's edges (overflow down
    their side faces) or a chemical step's window up to theta_of, and the gap either
    fixed at h or free, at the height where the normal force on the top pad is the run's
    load.  The area: L h with a fixed gap (the block the bridge is built as: straight
    menisci at rest, the analytic model's start); with a free gap, the area whose
    weightless state at u = 0 has the run's measured gap there (the liquid's volume, as
    the run holds it), else L h.  The analytic model lets the receding lines slide
    whatever the area; this reference holds it, which is what a particle simulation
    does.  Only for strip pads (``applicable``); otherwise every result is None."""

    GRID = 8   # reference states per h of u, between the run's own u (the sweep follows its branch)

    def __init__(self, setup, comparison, filled=True, rows=(), edge_radius=0.0):
        s, m = setup, comparison
        self.r = float(edge_radius)      # the pads' edges rounded to this radius (capillary2d); 0: sharp
        self.filled = bool(filled)   # False: at u = 0 the lines lie inside the pads (area < L h)
        self.applicable = s.pad == "strip"
        self.gap, self.edge = s.gap, s.edge
        self.F = self.wet = self.lines = self.h = None
        self.u1 = self.u2 = self.rel = self.rel_err = self.F_at_umax = None
        self.plateau = self.plateau_err = self.plateau_ref = None
        self.leave = self.chi2 = self.chi2_gap = self.slide = None
        self.area, self.L = s.L * s.h, s.L
        self.area_from = "L h"
        self.load = s.load / (s.gamma * s.W)          # the statics' units: gamma per unit width
        if not self.applicable or m.u.size == 0:
            return
        tb, tt, _ = s.radians
        u = m.u
        free = s.gap == "free"
        if free and rows and abs(rows[0]["u"]) < 1e-9 and np.isfinite(rows[0].get("gap", np.nan)):
            area = self._area_at_rest(s, tb, tt, rows[0]["gap"])
            if area is not None:
                self.area, self.area_from = area, "the measured gap at u = 0"
        grid = np.union1d(np.arange(0.0, max(u.max(), s.u_max) + 1e-9, s.h / self.GRID), np.r_[u, s.u_max])
        states = self._sweep(grid, s, tb, tt)
        ok = np.array([st is not None for st in states])
        self.grid = grid[ok]
        st = [x for x in states if x is not None]
        if not st:
            return
        Fg = np.array([x.Fx for x in st])
        wet = np.array([x.wet for x in st])
        lines = np.array([x.lines for x in st])
        hs = np.array([x.h for x in st])
        at = lambda v: np.interp(u, self.grid, v, left=np.nan, right=np.nan)
        self.F = at(Fg)
        self.h = at(hs)
        self.wet = {p: at(wet[:, i]) for i, p in enumerate(PADS)}
        self.lines = {k: at(lines[:, i]) for i, k in enumerate(CONTACT_LINES)}
        self.F_grid, self.wet_grid, self.h_grid = Fg, wet, hs
        # where each receding line leaves its edge (bottom pad's rear, top pad's front):
        # the first grid state with it receded, bisected against the one before.  With
        # rounded edges a line held at its edge sits on the corner's arc, up to r inside
        # the face's end: it has left the edge once it lies on the flat face beyond the arc
        tol = 1e-6 * s.L + self.r
        leave = {}
        for p, key in (("bottom", "receded_bottom"), ("top", "receded_top")):
            j = next((i for i, x in enumerate(st) if getattr(x, key) > tol), None)
            if j is None or j == 0:
                leave[p] = None if j is None else float(st[0].u)
                continue
            a, b = st[j - 1], st[j]
            for _ in range(8):
                mid = self._solve(0.5 * (a.u + b.u), s, tb, tt, a)
                if mid is None:
                    break
                a, b = (a, mid) if getattr(mid, key) > tol else (mid, b)
            leave[p] = float(b.u)
        seen = sorted(v for v in leave.values() if v is not None)
        self.leave = leave
        self.u1 = seen[0] if seen else None
        self.u2 = seen[1] if len(seen) > 1 else None
        self.F_at_umax = float(np.interp(s.u_max, self.grid, Fg)) if self.grid[-1] >= s.u_max else None
        if m.umax_reached and self.F_at_umax is not None and self.F_at_umax != 0:
            q, q_err = _ratio_at(u, m.Fg, m.Fg_err, self.F, s.u_max)
            self.rel = q - 1.0
            self.rel_err = math.hypot(q_err, q * s.gamma_err / s.gamma)
        # the same R3 u-steps as the model's plateau, against this reference's mean there
        r3 = np.array([g == "R3" for g in m.regime_model], dtype=bool) & np.isfinite(m.Fg) & np.isfinite(self.F)
        if r3.any():
            self.plateau, self.plateau_err = _mean_of(m.Fg, m.Fg_err, r3)
            self.plateau_ref = float(self.F[r3].mean())
        k = np.isfinite(m.Fg) & np.isfinite(self.F) & (m.Fg_err > 0) & ~m.beyond_u_max
        self.chi2 = [_json_float(np.sum(((m.Fg - self.F)[k] / m.Fg_err[k]) ** 2)), int(k.sum())] if k.any() else None
        self.slide = self._slide_rates(s, st, rows, m)
        if free and rows:
            g = np.array([r["gap"] for r in rows])
            ge = np.maximum(np.array([r["gap_err"] for r in rows]), np.nan_to_num(scatter_error(g)))
            k = np.isfinite(g) & np.isfinite(self.h) & (ge > 0) & ~m.beyond_u_max
            self.chi2_gap = ([_json_float(np.sum(((g - self.h)[k] / ge[k]) ** 2)), int(k.sum())] if k.any()
                             else None)

    def _slide_rates(self, s, states, rows, m):
        """{pad: {u_from, statics, run, run_err, n}}: how fast each receding line slides once
        the statics has it off its edge (the fall of the pad's wet length per unit of u,
        1 for a line that slides with the pad), over the u from there to u_max (or the
        run's end): the statics' mean rate, and the run's from a weighted straight-line
        fit of its wet lengths at its u-steps in that range (None with fewer than 3)."""
        out = {}
        ug = np.array([x.u for x in states])
        for i, p in enumerate(PADS):
            u0 = (self.leave or {}).get(p)
            hi = min(s.u_max, m.u.max())
            if u0 is None or u0 >= hi:
                out[p] = None
                continue
            k = (ug >= u0) & (ug <= hi)
            wet = np.array([x.wet[i] for x in states])
            rate = float(-(np.interp(hi, ug, wet) - np.interp(u0, ug, wet)) / (hi - u0)) if k.any() else None
            sel = [(r["u"], r[f"wet_{p}"], r[f"wet_{p}_err"]) for r in rows
                   if u0 + 1e-9 < r["u"] <= hi + 1e-9 and np.isfinite(r[f"wet_{p}"])]
            run = run_err = None
            if len(sel) >= 3:
                x, y, e = (np.array(c, dtype=float) for c in zip(*sel))
                e = np.where(np.isfinite(e) & (e > 0), e, np.nanmedian(e[e > 0]) if np.any(e > 0) else 1.0)
                A = np.vstack([np.ones_like(x), x]).T / e[:, None]
                cov = np.linalg.inv(A.T @ A)
                coef = cov @ (A.T @ (y / e))
                run, run_err = float(-coef[1]), float(math.sqrt(cov[1, 1]))
            out[p] = {"u_from": _json_float(u0), "to": _json_float(hi), "statics": _json_float(rate),
                      "run": None if run is None else _json_float(run),
                      "run_err": None if run_err is None else _json_float(run_err), "n": len(sel)}
        return out

    def _solve(self, u, s, tb, tt, prev):
        if self.gap == "free":
            return capillary2d.solve_free(u, s.L, tb, tt, self.area, s.thickness, self.load, prev, edge=self.edge,
                                          r=self.r)
        return capillary2d.solve(u, s.L, s.h, tb, tt, self.area, s.thickness, prev=prev, edge=self.edge, r=self.r)

    def _sweep(self, grid, s, tb, tt):
        return capillary2d.sweep(grid, s.L, s.h, tb, tt, self.area, s.thickness, gap=self.gap, load=self.load,
                                 edge=self.edge, r=self.r)

    def _area_at_rest(self, s, tb, tt, gap0):
        """The area whose free-gap state at u = 0 has the gap gap0 (secant steps from L gap0)."""
        def h_of(area):
            st = capillary2d.solve_free(0.0, s.L, tb, tt, area, s.thickness, self.load, h0=area / s.L,
                                        edge=self.edge, r=self.r)
            return None if st is None else st.h
        a0 = s.L * gap0
        h0 = h_of(a0)
        if h0 is None:
            return None
        a1 = a0 + s.L * (gap0 - h0)
        for _ in range(20):
            h1 = h_of(a1)
            if h1 is None:
                return None
            if abs(h1 - gap0) < 1e-10 * s.h or h1 == h0:
                return float(a1)
            a0, h0, a1 = a1, h1, a1 + (gap0 - h1) * (a1 - a0) / (h1 - h0)
        return float(a1)

    def summary(self):
        if not self.applicable:
            return None
        grid = self.F is not None
        edge = self.edge if isinstance(self.edge, str) else f"held to {math.degrees(self.edge):.4g} deg"
        return {"area": self.area, "area_from": self.area_from, "gap": self.gap, "edge": edge, "edge_radius": self.r,
                "load_over_gammaL": self.load, "pads_filled_at_rest": self.filled,
                "F_over_gammaL": None if self.F is None else _json_list(self.F),
                "h": None if self.h is None else _json_list(self.h),
                "u_grid": _json_list(self.grid) if grid else None,
                "F_grid": _json_list(self.F_grid) if grid else None,
                "h_grid": _json_list(self.h_grid) if grid else None,
                "wet_fraction_grid": ({p: _json_list(self.wet_grid[:, i] / self.L) for i, p in enumerate(PADS)}
                                      if grid else None),
                "wet_fraction": None if self.wet is None else {p: _json_list(v / self.L) for p, v in self.wet.items()},
                "contact_lines": None if self.lines is None else {k: _json_list(v) for k, v in self.lines.items()},
                "u_leaves_edge": self.leave,
                "u1": _json_float(self.u1) if self.u1 is not None else None,
                "u2": _json_float(self.u2) if self.u2 is not None else None,
                "F_at_umax": _json_float(self.F_at_umax) if self.F_at_umax is not None else None,
                "rel_err_at_umax": None if self.rel is None else _json_float(self.rel),
                "rel_err_at_umax_err": None if self.rel_err is None else _json_float(self.rel_err),
                "R3_mean": None if self.plateau is None else _json_float(self.plateau),
                "R3_mean_err": None if self.plateau_err is None else _json_float(self.plateau_err),
                "R3_mean_reference": None if self.plateau_ref is None else _json_float(self.plateau_ref),
                "chi2": self.chi2, "chi2_gap": self.chi2_gap, "slide_rate": self.slide}


class Hysteresis:
    """The return branch (shear.sweep = 'return') against the outbound one: the return
    force minus the outbound force at the same u (matched to a tenth of the smallest
    u-step), with the errors of both branches added."""

    def __init__(self, back, outbound):
        cmp = outbound
        self.rows = back
        self.L = outbound.setup.L
        self.u = np.array([r["u"] for r in back])
        self.Fg = np.array([r["F"] for r in back]) / cmp.norm
        self.Fg_err = np.array([r["F_err"] for r in back]) / cmp.norm
        u = cmp.u
        tol = 0.1 * (float(np.min(np.diff(u))) if u.size > 1 else 1.0)
        dF, dF_err = [], []
        for x, f, e in zip(self.u, self.Fg, self.Fg_err):
            j = int(np.argmin(np.abs(u - x)))
            ok = abs(u[j] - x) <= tol
            dF.append(f - cmp.Fg[j] if ok else np.nan)
            dF_err.append(math.hypot(e, cmp.Fg_err[j]) if ok else np.nan)
        self.dF, self.dF_err = np.array(dF), np.array(dF_err)
        fin = self.matched = np.isfinite(self.dF)
        self.mean, self.mean_err = _mean_of(self.dF, self.dF_err, fin)
        self.chi2 = float(np.sum((self.dF[fin] / self.dF_err[fin]) ** 2)) if fin.any() else None

    def summary(self):
        fin = self.matched
        return {"u": _json_list(self.u), "F_over_gammaL": _json_list(self.Fg),
                "F_over_gammaL_err": _json_list(self.Fg_err),
                "hysteresis": _json_list(self.dF), "hysteresis_err": _json_list(self.dF_err),
                "hysteresis_max": _json_float(np.nanmax(np.abs(self.dF))) if fin.any() else None,
                "hysteresis_mean": _json_float(self.mean), "hysteresis_mean_err": _json_float(self.mean_err),
                "hysteresis_chi2": self.chi2, "hysteresis_n": int(fin.sum()),
                **_lines_summary(self.rows, self.L)}


def _lines_summary(rows, L):
    """The contact lines, wet lengths and wet fractions of the rows, and their errors
    (``_err``), as the JSON summary has them."""
    out = {}
    for e in ("", "_err"):
        out["contact_lines" + e] = {k: _json_list([r["lines" + e][k] for r in rows]) for k in CONTACT_LINES}
        out["wet_length" + e] = {p: _json_list([r[f"wet_{p}{e}"] for r in rows]) for p in PADS}
        out["wet_fraction" + e] = {p: _json_list([r[f"wet_{p}{e}"] / L for r in rows]) for p in PADS}
    return out


def _read(path):
    """(/parameters/bridge, the steps and u of the samples, the other series on those
    steps, the number of finished u-steps or None) of a bridge run."""
    with _open(path) as h5:
        bridge = read_bridge_parameters(h5, path)
        s_u, u_all = _series(h5, path, "u")
        data = {}
        for name in REQUIRED_SERIES[1:]:
            st, v = _series(h5, path, name)
            data[name] = _on_steps(s_u, st, v, name, path)
        for name in ("gap", "force_top_conservative", "force_bottom_conservative"):
            st, v = _series(h5, path, name, required=False)
            data[name] = None if st is None else _on_steps(s_u, st, v, name, path)
        st, v = _series(h5, path, "qs_u", required=False)
        n_completed = None if st is None else int(len(v))
    return bridge, s_u, u_all.reshape(-1), data, n_completed


class BridgeAnalysis:
    """The analysis of one bridge run, in the manner of freud: built with its parameters,
    ``compute(path)`` returns itself; ``stages`` (the per-u table), ``model`` (a
    ModelComparison of the outbound branch), ``hysteresis`` (the return branch, or None)
    and ``summary()`` (the JSON-ready dict `analyze` returns) are its results, which
    `dpdbridge.analysis.bridge_figures.plot` draws.

    ``discard``: number of steps dropped at the start of each u-step's sampling window (a
    further equilibration, on top of the one the protocol already did); ``edge_radius``:
    the capillary statics' edges rounded to this radius (0: sharp).
    """

    def __init__(self, discard=0, edge_radius=0.0):
        self.discard = int(discard)
        self.edge_radius = float(edge_radius)

    def compute(self, path):
        self.path = str(path)
        self.notes = []
        bridge, steps, u_all, data, n_completed = _read(self.path)
        self.setup = Setup.from_parameters(bridge, self.path, self.notes)
        rows, self.has_conservative = stage_table(self.setup, steps, u_all, data, n_completed, self.discard,
                                                  self.path, self.notes)
        # the outbound sweep, up to the largest u, is compared with the model; the u-steps
        # after it (shear.sweep = 'return') form the return branch, reported on its own
        k_out = int(np.argmax([r["u"] for r in rows])) + 1
        self.stages, back = rows[:k_out], rows[k_out:]
        unfilled = _note_unfilled_pads(self.stages, self.setup.L, self.notes)
        self.model = ModelComparison(self.setup, self.stages, self.notes)
        self.capillary = CapillaryReference(self.setup, self.model, filled=not unfilled, rows=self.stages,
                                            edge_radius=self.edge_radius)
        self.hysteresis = Hysteresis(back, self.model) if back else None
        self.square = None
        if self.setup.pad == "square":
            from . import square
            try:
                self.square = square.summary(square.maps(self.path))
            except ValueError as e:
                self.notes.append(f"no wetted areas or contact-line curves of the square pads: {e}")
        return self

    def summary(self):
        s, m, rows = self.setup, self.model, self.stages
        cons = self.has_conservative

        def col(key):
            return _json_list([r.get(key, np.nan) for r in rows])

        def maybe(key):
            return col(key) if cons else None

        bps = m.breakpoints
        return {
            "file": self.path, "pad": s.pad, "confinement": s.confinement,
            "L": s.L, "h": s.h, "width": None if s.pad != "strip" else s.W, "length_normal": s.W,
            "theta_bottom": s.theta_bottom, "theta_top": s.theta_top, "theta_of": s.theta_of,
            "surface_tension": s.gamma, "surface_tension_err": s.gamma_err,
            "liquid_density": s.liquid_density, "contact_level": s.level, "x_centre": s.x_centre,
            "discard": self.discard,
            "stage": [r["stage"] for r in rows], "n_samples": [r["n"] for r in rows],
            "u": _json_list(m.u), "u_over_h": _json_list(m.u / s.h),
            "gap_mode": s.gap, "load": s.load, "gap": col("gap"), "gap_err": col("gap_err"),
            "gap_err_scatter": _json_float(scatter_error([r["gap"] for r in rows])) if s.gap == "free" else None,
            "F_lines_over_gammaL": col("F_lines"),
            "Fz_top": col("Fz_top"), "Fz_top_err": col("Fz_top_err"),
            "F_estimator": s.estimator,
            "F": col("F"), "F_err": col("F_err"), "F_full": col("F_full"), "F_full_err": col("F_full_err"),
            "F_over_gammaL": _json_list(m.Fg), "F_over_gammaL_err": _json_list(m.Fg_err),
            "F_top": col("F_top"), "F_top_err": col("F_top_err"),
            "F_bottom": col("F_bottom"), "F_bottom_err": col("F_bottom_err"),
            "F_conservative": maybe("F_conservative"), "F_conservative_err": maybe("F_conservative_err"),
            "F_top_conservative": maybe("F_top_conservative"),
            "F_top_conservative_err": maybe("F_top_conservative_err"),
            "F_bottom_conservative": maybe("F_bottom_conservative"),
            "F_bottom_conservative_err": maybe("F_bottom_conservative_err"),
            "F_block_converged": [bool(r["converged"]) for r in rows],
            "F_model": _json_list(m.F_model),
            "regime_model": m.regime_model, "regime_measured": m.regime_measured,
            "beyond_u_max": [bool(b) for b in m.beyond_u_max],
            **_lines_summary(rows, s.L),
            "depinning": {p: {"u": _json_float(bps[p].u_b), "plateau": _json_float(bps[p].plateau),
                              "slope": _json_float(bps[p].slope), "drop": _json_float(bps[p].drop),
                              "threshold": _json_float(bps[p].threshold)} for p in PADS},
            "u1_measured": _json_float(m.u1), "u2_measured": _json_float(m.u2),
            "first_depinned": m.first_depinned,
            "u1_model": _json_float(model.u1(s.h, *s.radians[:2])),
            "u2_model": _json_float(model.u2(s.h, *s.radians[:2])),
            "u_max_model": _json_float(s.u_max), "umax_reached": m.umax_reached,
            "F_over_gammaL_at_umax": None if m.F_at is None else _json_float(m.F_at),
            "F_over_gammaL_at_umax_err": None if m.F_at_err is None else _json_float(m.F_at_err),
            "F_model_at_umax": _json_float(m.F_model_at_umax),
            "rel_err_at_umax": None if m.rel is None else _json_float(m.rel),
            "rel_err_at_umax_err": None if m.rel_err is None else _json_float(m.rel_err),
            "R3_plateau": _json_float(m.plateau), "R3_plateau_err": _json_float(m.plateau_err),
            "R3_plateau_model": _json_float(m.plateau_model),
            "R3_plateau_n": m.plateau_n, "R3_plateau_n_beyond_u_max": m.plateau_n_beyond,
            "chi2_by_regime": m.chi2,
            "capillary": self.capillary.summary(),
            "return": None if self.hysteresis is None else self.hysteresis.summary(),
            "square": self.square,
            "notes": self.notes,
        }


def analyze(path, discard=0, edge_radius=0.0):
    """Analyse a bridge run written by ``dpdbridge run`` (layout: module docstring).

    Example: ``print(format_summary(analyze("run.h5")))``.

    ``discard``: number of steps dropped at the start of each u-step's sampling window;
    ``edge_radius``: the capillary statics' pads with their right-angled edges rounded to
    this radius (`dpdbridge.analysis.capillary2d`; 0, the default: sharp edges).
    Returns a JSON-ready dict (`BridgeAnalysis.summary`): per-u lists (``u``, ``u_over_h``,
    ``F``, ``F_err``, ``F_over_gammaL``(``_err``), ``F_top``, ``F_bottom``,
    ``F_conservative`` and the conservative pad forces with ``_err``, ``gap``,
    ``contact_lines``, ``wet_length``, ``wet_fraction``, each with ``_err``, ``F_model``,
    ``regime_model``, ``regime_measured``, ``beyond_u_max``: the u-steps past the model's
    u_max, outside the model) and scalars (``u1/u2_measured``, ``u1/u2_model``,
    ``u_max_model``, ``rel_err_at_umax`` ± err, ``R3_plateau`` ± err with the u-steps it
    averages, ``R3_plateau_n``, and how many of them lie beyond u_max,
    ``R3_plateau_n_beyond_u_max``, the scene's parameters).
    ``F_over_gammaL_err`` is statistical only; the error of gamma, common to every point,
    enters ``rel_err_at_umax_err``.  Raises ValueError with one line naming what is
    missing for a file that is not a bridge run.
    """
    return BridgeAnalysis(discard, edge_radius).compute(path).summary()


# ------------------------------------------------------------------------ summary
def _arr_or_nan(x):
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def _f(x, fmt="{:.4g}", none="-"):
    return none if x is None else fmt.format(x)


def chi2_reading(chi2, n, what):
    """chi2 of n u-steps against a reference, in words: chi2/n, and whether the run lies
    within its error bars of `what` (a chi-square of n points has mean n and spread
    sqrt(2 n): chi2/n beyond 1 + 3 sqrt(2/n) is further than the error bars allow)."""
    q = chi2 / n
    if q <= 1 + 3 * math.sqrt(2.0 / n):
        verdict = f"the run is within its error bars of {what}"
    else:
        verdict = (f"the run lies further from {what} than its error bars allow (by about {math.sqrt(q):.1f} "
                   "error bars at a typical u-step)")
    return f"chi2 = {chi2:.1f} over {n} u-steps, chi2/n = {q:.2f}: {verdict}"


def _block_note(r, scene):
    """The note on the u-steps whose block error of F had not levelled off: how many,
    the sampling that gave them, and what to change."""
    bad = [r["stage"][i] for i, c in enumerate(r["F_block_converged"]) if not c]
    text = (f"note: the block error of F had not levelled off in {len(bad)} of {len(r['stage'])} u-steps "
            f"(stages {', '.join(map(str, bad))}): their error bars are lower bounds.")
    errs = [e for e in r["F_err"] if e is not None]
    target = f"{float(np.median(errs)):.2g}" if errs else "E"
    if scene is not None and scene["shear"]["mode"] == "steps":
        sampling, every = scene["shear"]["sampling"], scene["output"]["every"]
        return (text + f" Each u-step sampled shear.sampling = {sampling:,} steps ({sampling // every} samples at "
                f"output.every = {every}): too few blocks longer than F's correlation time, and how much longer is "
                "enough the run cannot tell (each doubling adds one level of blocks): try --set "
                f"shear.sampling={2 * sampling}, or --set shear.target_error={target} (kT/r_c, about these error "
                "bars), which extends each u-step, shear.sampling steps at a time, until its error has levelled off "
                "at or below that")
    return text + (" Sample each u-step longer (shear.sampling), or set shear.target_error, which extends each "
                   "u-step until its error has levelled off")


def format_summary(result, scene=None):
    """A readable table of an :func:`analyze` result: per u the force ± error against
    the model, the regimes, the four contact lines and the wet fractions, and a flag on
    the u-steps beyond the model's u_max; then u1, u2 measured against the model and the
    relative error at u_max.  scene: the run's resolved scene, whose sampling the notes
    name (without it they name the keys only)."""
    r = result
    norm = "W" if r["pad"] == "strip" else "L"
    head = (f"{r['file']}: {r['pad']} pads, {r['confinement']}, L = {r['L']:g}, h = {r['h']:g}"
            + (f", W = {r['width']:g}" if r["pad"] == "strip" else "")
            + f", theta_b = {r['theta_bottom']:g} deg, theta_t = {r['theta_top']:g} deg"
            + (f", theta_of = {r['theta_of']:g} deg" if r["theta_of"] is not None else "")
            + f", gamma = {r['surface_tension']:.4g} +- {r['surface_tension_err']:.2g}")
    cols = (f"{'u':>8} {'u/h':>7} {'F/(gamma ' + norm + ')':>19} {'model':>8} {'regime':>7} "
            f"{'b_rear':>8} {'b_front':>8} {'t_rear':>8} {'t_front':>8} {'wet_b':>6} {'wet_t':>6} {'flag':>7}")
    lines = [head, f"F = (F_top - F_bottom)/2 along x ({r['F_estimator']} forces), +- 1 s.e. (block-averaged); "
             "regime measured/model; "
             "contact lines x from the bottom pad's centre",
             f"flag u>u_max: beyond the model's u_max = {_f(r['u_max_model'])} (eq. 12), outside the model: its "
             "model force and regime there are the formulas continued, not predictions", cols, "-" * len(cols)]
    cl, wf = r["contact_lines"], r["wet_fraction"]
    for i, u in enumerate(r["u"]):
        fg, fe = r["F_over_gammaL"][i], r["F_over_gammaL_err"][i]
        force = f"{_f(fg, '{:.4f}')} +- {_f(fe, '{:.4f}')}"
        reg = f"{r['regime_measured'][i]}/{r['regime_model'][i]}"
        lines.append(
            f"{u:8.4g} {r['u_over_h'][i]:7.3f} {force:>19} {_f(r['F_model'][i], '{:.4f}'):>8} "
            f"{reg:>7} " + " ".join(f"{_f(cl[k][i], '{:.3f}'):>8}" for k in CONTACT_LINES)
            + f" {_f(wf['bottom'][i], '{:.3f}'):>6} {_f(wf['top'][i], '{:.3f}'):>6}"
            + f" {'u>u_max' if r['beyond_u_max'][i] else '':>7}")
    h = r["h"]

    def both(meas, mod):
        m = "not seen" if meas is None else f"{meas:.4g} (u/h = {meas / h:.3f})"
        return f"measured {m}, model {_f(mod)} (u/h = {_f(None if mod is None else mod / h, '{:.3f}')})"
    lines.append(f"u1: {both(r['u1_measured'], r['u1_model'])}")
    lines.append(f"u2: {both(r['u2_measured'], r['u2_model'])}")
    dep = ", ".join(f"{p} pad {_f(r['depinning'][p]['u'], none='not seen')}" for p in PADS)
    lines.append(f"wet length starts to fall at: {dep}")
    if r["rel_err_at_umax"] is None:
        lines.append(f"u_max = {_f(r['u_max_model'])}: not reached, no relative error")
    else:
        lines.append(f"at u_max = {r['u_max_model']:.4g}: F/(gamma {norm}) = "
                     f"{r['F_over_gammaL_at_umax']:.4f} +- {r['F_over_gammaL_at_umax_err']:.4f}, "
                     f"model {r['F_model_at_umax']:.4f}, relative error "
                     f"{100 * r['rel_err_at_umax']:+.1f} +- {100 * r['rel_err_at_umax_err']:.1f} %")
    if r.get("R3_plateau") is not None:
        beyond = r["R3_plateau_n_beyond_u_max"]
        lines.append(f"R3 plateau (mean over the model's {r['R3_plateau_n']} R3 u-steps"
                     + (f", {beyond} of them beyond u_max: outside the model" if beyond else "")
                     + f"): F/(gamma {norm}) = {r['R3_plateau']:.4f} +- {r['R3_plateau_err']:.4f}, model "
                     f"-(cos theta_t + cos theta_b) = {r['R3_plateau_model']:.4f}")
    if r.get("gap_mode") == "free":
        fz, fze = _arr_or_nan(r["Fz_top"]), _arr_or_nan(r["Fz_top_err"])
        held = np.abs(fz - r["load"]) <= 2 * fze
        lines.append(f"free gap: the top pad's mean normal force ({r['F_estimator']}) is within 2 s.e. of the load "
                     f"{r['load']:g} in {int(held.sum())} of {held.size} u-steps; gap {r['gap'][0]:.4f} +- "
                     f"{r['gap_err'][0]:.4f} at u = {r['u'][0]:.3g}, {r['gap'][-1]:.4f} +- {r['gap_err'][-1]:.4f} "
                     f"at u = {r['u'][-1]:.3g} (block errors; the u-steps' gaps scatter by "
                     f"{_f(r.get('gap_err_scatter'), '{:.4f}')} about a smooth curve)")
    cap = r.get("capillary")
    if cap and cap.get("F_over_gammaL") is not None:
        lv = cap["u_leaves_edge"]
        edges = {"gibbs": "Gibbs' criterion at the edges"}.get(cap["edge"], f"edges {cap['edge']}")
        lines.append(f"capillary statics with the area held (strip: circular menisci, {edges}, gap {cap['gap']}, "
                     f"area {cap['area']:.5g} from {cap['area_from']}): the bottom pad's line leaves its edge at u = "
                     f"{_f(lv['bottom'], none='never (in range)')}, the top pad's at u = "
                     f"{_f(lv['top'], none='never (in range)')}"
                     + ("" if cap["pads_filled_at_rest"] else
                        "; this run's pads are not filled at u = 0, so it does not describe this run"))
        has = [i for i, v in enumerate(cap.get("h") or ()) if v is not None]   # u-steps with a state
        if has and cap["gap"] == "free":
            hh, i, j = cap["h"], has[0], has[-1]
            lines.append(f"  gap: capillary {hh[i]:.4f} at u = {r['u'][i]:.3g}, {hh[j]:.4f} at u = {r['u'][j]:.3g}"
                         + ("" if j == len(hh) - 1 else f" (no state beyond u = {r['u'][j]:.3g})")
                         + ("" if cap.get("chi2_gap") is None else
                            "; the measured gap against it over u <= u_max: "
                            + chi2_reading(cap["chi2_gap"][0], cap["chi2_gap"][1], "the statics' gap")))
        for p, sr in (cap.get("slide_rate") or {}).items():
            if sr is not None:
                run = "-" if sr["run"] is None else f"{sr['run']:.2f} +- {sr['run_err']:.2f}"
                lines.append(f"  the {p} pad's receding line, u = {sr['u_from']:.3g} to {sr['to']:.3g} (where the "
                             f"statics has it off its edge): its wet length falls {run} r_c per r_c of u "
                             f"(statics {sr['statics']:.2f}; {sr['n']} u-steps)")
        if cap["rel_err_at_umax"] is not None:
            lines.append(f"  at u_max: F/(gamma {norm}) capillary {cap['F_at_umax']:.4f}, measured against it "
                         f"{100 * cap['rel_err_at_umax']:+.1f} +- {100 * cap['rel_err_at_umax_err']:.1f} %")
        if cap["R3_mean"] is not None:
            lines.append(f"  over the model's R3 u-steps: measured {cap['R3_mean']:.4f} +- {cap['R3_mean_err']:.4f}, "
                         f"capillary {cap['R3_mean_reference']:.4f}")
        if cap["chi2"] is not None:
            lines.append("  the measured F against it over u <= u_max: "
                         + chi2_reading(cap["chi2"][0], cap["chi2"][1], "the statics"))
    ret = r.get("return")
    if ret:
        lines.append(f"return branch: {len(ret['u'])} u-steps back to u = {ret['u'][-1]:.3g}; hysteresis "
                     f"(return - outbound F/(gamma {norm}) at the same u): largest |dF| "
                     f"{_f(ret['hysteresis_max'], '{:.4f}')}, chi2 = {_f(ret['hysteresis_chi2'], '{:.1f}')} "
                     f"for {ret['hysteresis_n']} u (chi2 ~ n: no hysteresis resolved)")
    if not all(r["F_block_converged"]):
        lines.append(_block_note(r, scene))
    lines += [f"note: {n}" for n in r["notes"]]
    return "\n".join(lines)
