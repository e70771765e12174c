"""Figures of a bridge run: the paper's Fig. 4 analogue, the contact lines and
snapshots of the bridge.

    from dpdbridge.analysis import bridge_figures
    bridge_figures.plot("run.h5", "figures")      # -> [force.png, contact_lines.png, snapshot.png]
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dpdbridge import output

from . import bridge, model


def _arr(x):
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _title(r):
    t = (f"{Path(r['file']).name}: {r['pad']}, {r['confinement']}, $L$ = {r['L']:g}, "
         f"$h$ = {r['h']:g}, $\\theta_b$ = {r['theta_bottom']:g}°, $\\theta_t$ = {r['theta_top']:g}°")
    if r["theta_of"] is not None:
        t += f", $\\theta_{{of}}$ = {r['theta_of']:g}°"
    return t


# what the error bars are, said on every figure that has them
FORCE_ERRORS = ("error bars: 1 s.e. of each u-step's mean: forces block-averaged over its samples "
                "(Flyvbjerg-Petersen); wet lengths from the scatter of the lines of "
                f"{bridge.LINE_BLOCKS} blocks of its samples; a free gap's, the larger of its block error and the "
                "u-steps' scatter about a smooth curve")
LINE_ERRORS = (f"error bars: 1 s.e. of each u-step's contact line, from the scatter of the lines of "
               f"{bridge.LINE_BLOCKS} blocks of its samples (each block's mean density profile)")
# the x of the contact lines and of the snapshot: measured from the bottom pad's centre
X_LABEL = "$x$ from the bottom pad's centre [$r_c$]"


def _bounds(ax, r, label=True):
    """Vertical lines at the model's (solid) and measured (dashed) u1, u2 and at u_max; one
    legend entry per u (the caption says which line is which)."""
    h = r["h"]
    for key, name, col in (("u1", "$u_1$", "tab:red"), ("u2", "$u_2$", "tab:purple")):
        named = False
        for kind, ls in (("model", "-"), ("measured", "--")):
            v = r[f"{key}_{kind}"]
            if v is not None and math.isfinite(v):
                ax.axvline(v / h, color=col, lw=1, ls=ls, label=name if label and not named else None)
                named = True
    if r["u_max_model"] is not None:
        ax.axvline(r["u_max_model"] / h, color="0.3", lw=1, ls=(0, (1, 3)),
                   label="$u_{max}$ (eq. 12)" if label else None)


BOUNDS = "vertical lines: u1, u2 of the model (solid) and measured (dashed, where a wet length starts to fall)"


def _outside_model(ax, r, xmax, label=True):
    """Grey over u > u_max (eq. 12), where the model no longer holds."""
    um = r["u_max_model"]
    if um is not None and um < xmax:
        ax.axvspan(um / r["h"], xmax / r["h"], color="0.85", alpha=0.6, lw=0, zorder=0,
                   label="$u > u_{max}$: outside the model" if label else None)


def _caption(fig, text):
    """Text under the axes, wrapped to the figure's width (the layout keeps room for it)."""
    lines = textwrap.wrap(text, int(18 * fig.get_figwidth()))
    room = (0.2 + 0.13 * len(lines)) / fig.get_figheight()
    fig.get_layout_engine().set(rect=(0, room, 1, 1 - room))
    fig.text(0.01, 0.01, "\n".join(lines), fontsize=7, ha="left", va="bottom", color="0.25")


def _span(values, margin=0.08):
    """(low, high) of the finite values, widened by `margin` of their range on each side."""
    v = np.concatenate([np.ravel(x) for x in values])
    v = v[np.isfinite(v)]
    lo, hi = float(v.min()), float(v.max())
    pad = margin * (hi - lo) if hi > lo else 0.1
    return lo - pad, hi + pad


def _errorbars(ax, x, y, err, **kw):
    """ax.errorbar of y +- err against x; returns [y - err, y + err] for the axis limits."""
    y, err = _arr(y), _arr(err)
    ax.errorbar(x, y, np.where(np.isfinite(err), err, 0.0), **kw)
    return [y - np.nan_to_num(err), y + np.nan_to_num(err)]


# the capillary statics' colour (apart from the u1/u2 lines' red and purple)
CAPILLARY = "tab:pink"


def capillary_curve(ax, r, xmax, key="F_grid"):
    """Draw a strip run's capillary reference with the area held (`r["capillary"]`): its
    F/(gamma W) (key 'F_grid') or its gap ('h_grid') against u/h up to u = xmax; returns
    the values drawn, or None for a run without it."""
    cap = r.get("capillary")
    if not cap or cap.get(key) is None:
        return None
    cu, cf = _arr(cap["u_grid"]), _arr(cap[key])
    ok = np.isfinite(cf) & (cu <= xmax)
    ax.plot(cu[ok] / r["h"], cf[ok], color=CAPILLARY, lw=1.8, ls=(0, (5, 2)),
            label=f"capillary statics, gap {cap.get('gap', 'fixed')}")
    return cf[ok]


def _pads(r, geo, u):
    """(x, z, length, thickness) of the bottom pad and of the top pad displaced by u, x
    from the bottom pad's centre, z the lower corner."""
    t = float(geo.get("wall_thickness", 1.0))
    half = 0.5 * r["L"]
    return ((-half, geo["z_bottom"] - t, r["L"], t), (u - half, geo["z_top"], r["L"], t))


def _x_from_pad(xyz, r, box):
    """x of positions from the bottom pad's centre, the periodic box wrapped around it."""
    return np.mod(xyz[:, 0] - r["x_centre"] + 0.5 * box[0], box[0]) - 0.5 * box[0]


def _geometry(r):
    """The run's /parameters bridge record (dpdbridge.analysis.bridge.read_bridge_parameters)."""
    with output.open_run(r["file"]) as h5:
        return bridge.read_bridge_parameters(h5, r["file"])


def force_figure(r, path):
    """F/(gamma L) against u/h with error bars, the model's F1, F2, F3 over the whole
    range, the piecewise model and the capillary statics; below, the wet fractions of both
    pads and, with a free gap, the gap against the statics' h(u).  The y range holds
    every point with its error bar and every model curve; u > u_max is greyed.  Returns
    the (closed) figure."""
    plt = _pyplot()
    h, u = r["h"], _arr(r["u"])
    norm = "W" if r["pad"] == "strip" else "L"
    tb, tt = math.radians(r["theta_bottom"]), math.radians(r["theta_top"])
    tof = math.radians(r["theta_of"]) if (r["theta_of"] is not None
                                          and r["confinement"] == "chemical") else None
    xmax = 1.05 * max(np.nanmax(u), r["u_max_model"] or 0.0)
    x = np.linspace(0.0, xmax, 600)
    free = r.get("gap_mode") == "free"
    ratios = [3, 1.4] + ([1.4] if free else [])
    fig, axes = plt.subplots(len(ratios), 1, figsize=(8.5, 6.4 + (1.9 if free else 0)), sharex=True,
                             gridspec_kw={"height_ratios": ratios}, constrained_layout=True)
    ax, axw = axes[0], axes[1]
    curves = [model.F1(x, h), model.force(x, h, tb, tt, tof, tof)]
    ax.plot(x / h, curves[0], ls="--", lw=1, color="0.55", label="$F_1$ (elastic)")
    if r["u1_model"] is not None:
        curves.append(model.F2(x, h, tb, tt))
        ax.plot(x / h, curves[-1], ls=":", lw=1, color="tab:orange", label="$F_2$ (mixed)")
    if r["u2_model"] is not None:
        curves.append(model.F3(x, tb, tt))
        ax.plot(x / h, curves[-1], ls="-.", lw=1, color="tab:green", label="$F_3$ (sliding)")
    ax.plot(x / h, curves[1], color="k", lw=2, label="model")
    cap = r.get("capillary")
    cf = capillary_curve(ax, r, xmax)
    if cf is not None:
        curves.append(cf)
    data = _errorbars(ax, u / h, r["F_over_gammaL"], r["F_over_gammaL_err"], fmt="o", ms=4, color="tab:blue",
                      capsize=2, lw=1, label=f"DPD ({r['F_estimator']} forces)")
    if r.get("F_lines_over_gammaL") is not None:
        fl = _arr(r["F_lines_over_gammaL"])
        ax.plot(u / h, fl, ls="none", marker="^", ms=4, mfc="none", color="0.35",
                label="straight menisci through\nthe measured lines")
        data.append(fl)
    ret = r.get("return")
    if ret:
        data += _errorbars(ax, _arr(ret["u"]) / h - 0.004 * xmax / h, ret["F_over_gammaL"],
                           ret["F_over_gammaL_err"], fmt="D", ms=3.5, mfc="none", color="tab:red", capsize=2,
                           lw=0.8, label="DPD, return sweep")
    _bounds(ax, r)
    _outside_model(ax, r, xmax)
    ax.set_ylabel(rf"$F/(\gamma {norm})$")
    ax.set_ylim(*_span(curves + data))
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    ax.set_title(_title(r), fontsize=9)
    for p, col, m in (("bottom", "tab:brown", "v"), ("top", "tab:olive", "^")):
        _errorbars(axw, u / h, r["wet_fraction"][p], r["wet_fraction_err"][p], marker=m, ms=4, lw=1, color=col,
                   capsize=2, label=f"{p} pad")
    if ret:
        for p, col in (("bottom", "tab:brown"), ("top", "tab:olive")):
            _errorbars(axw, _arr(ret["u"]) / h, _arr(ret["wet_length"][p]) / r["L"],
                       _arr(ret["wet_length_err"][p]) / r["L"], ls=":", marker="D", ms=3, mfc="none", lw=0.8,
                       color=col, capsize=2, label=f"{p} pad, return")
    if cf is not None:
        cu = _arr(cap["u_grid"])
        for p, col in (("bottom", "tab:brown"), ("top", "tab:olive")):
            wf = _arr(cap["wet_fraction_grid"][p])
            ok = np.isfinite(wf) & (cu <= xmax)
            axw.plot(cu[ok] / h, wf[ok], color=col, lw=1.2, ls=(0, (5, 2)), label=f"{p}, capillary")
    axw.set_ylabel("wet length / $L$")
    if free:
        axg = axes[2]
        gap_err = np.maximum(_arr(r["gap_err"]), np.nan_to_num(r.get("gap_err_scatter") or 0.0))
        drawn = _errorbars(axg, u / h, r["gap"], gap_err, fmt="o", ms=3.5, color="tab:blue", capsize=2, lw=1,
                           label="DPD gap")
        hg = capillary_curve(axg, r, xmax, key="h_grid")
        axg.set_ylim(*_span(drawn + ([hg] if hg is not None else [])))
        axg.set_ylabel("gap")
        axg.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    for a in axes[1:]:
        _bounds(a, r, label=False)
        _outside_model(a, r, xmax, label=False)
        a.grid(alpha=0.3)
    axw.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    axes[-1].set_xlabel("$u/h$")
    axes[-1].set_xlim(0, xmax / h)
    statics = ""
    if cf is not None:
        statics = (f". Capillary statics: the strip's exact statics with its cross-section area held (circular menisci, "
                   f"edges: {cap.get('edge', 'gibbs')}, gap {cap.get('gap', 'fixed')}"
                   + (", the pad weightless" if free and not r.get("load") else "") + "; dpdbridge.analysis.capillary2d)")
    _caption(fig, FORCE_ERRORS + ". " + BOUNDS + statics)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return fig


def line_from_edge(key, x, u, L):
    """How far contact line `key` at x lies inside its pad from the pad's own edge (> 0:
    receded onto the pad's face; < 0: beyond the edge, run over it), at offset u."""
    edge = {"bottom_rear": -0.5 * L, "bottom_front": 0.5 * L, "top_rear": u - 0.5 * L, "top_front": u + 0.5 * L}[key]
    return (x - edge) if key.endswith("rear") else (edge - x)


def contact_line_figure(r, path):
    """The four contact lines against u/h with their error bars, each as its distance
    inside its pad from its own edge (the lines move by a few r_c on pads tens of r_c
    long), with the capillary statics' lines where the run has them; u > u_max is greyed.
    Returns the (closed) figure."""
    plt = _pyplot()
    h, L, u = r["h"], r["L"], _arr(r["u"])
    xmax = 1.05 * max(np.nanmax(u), r["u_max_model"] or 0.0)
    fig, ax = plt.subplots(figsize=(8.5, 4.7), constrained_layout=True)
    ax.axhline(0.0, color="0.4", lw=0.8)
    styles = {"bottom_rear": ("tab:brown", "v", "-"), "bottom_front": ("tab:brown", "^", "--"),
              "top_rear": ("tab:olive", "v", "-"), "top_front": ("tab:olive", "^", "--")}
    cap = r.get("capillary") or {}
    drawn = []
    for key in bridge.CONTACT_LINES:
        col, m, ls = styles[key]
        d = line_from_edge(key, _arr(r["contact_lines"][key]), u, L)
        drawn += _errorbars(ax, u / h, d, r["contact_lines_err"][key], marker=m, ms=4, color=col,
                            ls=ls, lw=1.2, capsize=2, label=key.replace("_", " "))
        if cap.get("contact_lines") is not None:
            c = line_from_edge(key, _arr(cap["contact_lines"][key]), u, L)
            ax.plot(u / h, c, color=col, lw=2.2, alpha=0.35, ls=ls)
            drawn.append(c)
    if cap.get("contact_lines") is not None:
        ax.plot([], [], color="0.5", lw=2.2, alpha=0.35, label="capillary statics")
    _bounds(ax, r)
    _outside_model(ax, r, xmax)
    ax.set_xlim(0, xmax / h)
    ax.set_ylim(*_span(drawn))
    ax.set_xlabel("$u/h$")
    ax.set_ylabel("line inside its pad, from its edge [$r_c$]")
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    ax.set_title(_title(r), fontsize=9)
    _caption(fig, "0: at the pad's edge (pinned); > 0: receded onto the pad's face; < 0: run over the edge. The model's "
             "receding lines leave their edges at u1 and u2 and then slide with the pad (1 r_c per r_c of u). "
             + LINE_ERRORS + ". " + BOUNDS)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return fig


@dataclass(frozen=True)
class FrameSet:
    """The frames that show one u: ``u`` (the frames' u), ``steps`` and ``positions``
    [frames, n, 3] in time order, ``species`` [n] (or None), the species ``names`` and
    the ``box`` [3]; ``sampled``: the frames lie in the u-step's sampling window (else it
    is the one frame nearest the u asked for)."""
    u: float
    steps: tuple
    positions: np.ndarray
    species: np.ndarray | None
    names: list
    box: np.ndarray
    sampled: bool


def _frame_sets(path, targets):
    """A FrameSet per target u: every frame taken inside the sampling window of the u-step
    whose u is nearest the target (frames at checkpoints and output.frames_every: steps
    of the u series), or, where no u-step's window holds a frame, the one frame nearest
    the target u, other than the liquid as built at step 0 (through the steps of the u
    series).  [] for a run without frames."""
    with output.open_run(path) as h5:
        if "particles/all/position/value" not in h5 or "particles/all/position/step" not in h5:
            return []
        pos = h5["particles/all/position"]
        nf = min(pos["step"].shape[0], pos["value"].shape[0])
        if nf == 0:
            return []
        fsteps = pos["step"][:nf]
        s_u, u = output.read_observable(h5, "u")
        u = np.asarray(u, float).reshape(-1)
        j = np.clip(np.searchsorted(s_u, fsteps), 1, s_u.size - 1) if s_u.size > 1 \
            else np.zeros(nf, int)
        if s_u.size > 1:
            j = np.where(np.abs(s_u[j - 1] - fsteps) <= np.abs(s_u[j] - fsteps), j - 1, j)
        u_frame = u[j].astype(float)
        # a frame inside a sampling window falls on a step of the u series
        in_window = np.isin(fsteps, s_u)
        stage = None
        if output.has_observable(h5, "stage"):
            s_st, st = output.read_observable(h5, "stage")
            st = np.rint(np.asarray(st, float).reshape(-1)).astype(int)
            stage = np.where(in_window, st[np.clip(np.searchsorted(s_st, fsteps), 0, max(s_st.size - 1, 0))], -1)
        nearest = u_frame.copy()
        if nf > 1:
            nearest[fsteps == 0] = np.inf      # the lattice as built, not yet a liquid
        spec_ds = h5.get("particles/all/species/value")
        raw = h5["parameters"].attrs.get("species_names", "[]")
        # dpdbridge stores the names as a JSON list
        names = json.loads(raw) if isinstance(raw, str) else [str(n) for n in raw]
        out = []
        for t in targets:
            sampled = stage is not None and in_window.any()
            if sampled:
                d = np.where(in_window, np.abs(u_frame - t), np.inf)
                k = int(np.argmin(d))
                ks = np.flatnonzero(stage == stage[k])
                sampled = bool(np.isfinite(d[k]))
            if not sampled:
                d = np.abs(nearest - t)
                ks = np.array([int(np.flatnonzero(d == d.min())[-1])])       # the latest of equals
            k = int(ks[-1])
            sp = None
            if spec_ds is not None:
                sp = spec_ds[k] if spec_ds.ndim == 2 else spec_ds[:]
            out.append(FrameSet(float(u_frame[k]), tuple(int(x) for x in fsteps[ks]),
                                np.asarray(pos["value"][np.sort(ks)]), sp, names,
                                np.asarray(h5["particles/all/box/edges/value"][k]), sampled))
    return out


def _outside_gap(xyz, sp, geo):
    """How many fluid particles lie outside the gap between the pads' wetted faces."""
    fluid = np.ones(xyz.shape[0], bool) if sp is None else np.asarray(sp, int) == 0
    z = xyz[fluid, 2]
    return int(np.sum((z < geo["z_bottom"] - 0.05) | (z > geo["z_top"] + 0.05)))


# what the loose particles of a snapshot are (in the quickstart's last frame, each lies on a
# pad's outer face, about a tenth of r_c from it)
VAPOUR = ("The few fluid particles away from the bridge evaporated from its menisci: the MDPD liquid's vapour is "
          "nearly empty (a density of about 2e-5, docs/liquid.md), and a particle that leaves the liquid is held by "
          "the pads' attraction, on their outer faces")


def snapshot_figure(r, path, snapshot_u):
    """x-z projections of the particles, coloured by species, at the chosen u (each the
    last frame of the u-step nearest it; not the lattice the liquid is built as), with x
    from the bottom pad's centre as in the contact-line figure (the periodic box wrapped
    around it), and a caption on the particles away from the bridge.  Returns False
    (nothing written) when the run holds no frames."""
    frames = _frame_sets(r["file"], snapshot_u)
    if not frames:
        return False
    plt = _pyplot()
    fig, axes = plt.subplots(len(frames), 1, figsize=(8.5, 2.4 * len(frames) + 1.0),
                             sharex=True, squeeze=False, constrained_layout=True)
    colours = plt.get_cmap("tab10")
    geo = _geometry(r)
    # smooth walls have no particles to show: draw the pads' boxes, the top one displaced
    # by the frame's u (at its gap at u = 0)
    smooth = geo.get("walls_model") == "smooth"
    for ax, fs in zip(axes[:, 0], frames):
        xyz, sp, uf, step = fs.positions[-1], fs.species, fs.u, fs.steps[-1]
        if smooth:
            for (x0, z0, w, th), label in zip(_pads(r, geo, uf), ("pads (smooth walls)", None)):
                ax.add_patch(plt.Rectangle((x0, z0), w, th, color="0.6", lw=0, label=label))
        sp = np.zeros(xyz.shape[0], int) if sp is None else np.asarray(sp, int)
        x = _x_from_pad(xyz, r, fs.box)
        for s in np.unique(sp):
            sel = sp == s
            name = fs.names[s] if 0 <= s < len(fs.names) else f"species {s}"
            ax.scatter(x[sel], xyz[sel, 2], s=1.5, lw=0, color=colours(s % 10),
                       label=name, rasterized=True)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_ylabel("$z$ [$r_c$]")
        loose = _outside_gap(xyz, fs.species, geo)
        ax.set_title(f"u = {uf:.3g} (u/h = {uf / r['h']:.3f}), step {step}"
                     + (f"; {loose} fluid particle{'s' if loose != 1 else ''} outside the gap" if loose else ""),
                     fontsize=9)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, markerscale=5)
    axes[-1, 0].set_xlabel(X_LABEL)
    fig.suptitle(_title(r), fontsize=9)
    _caption(fig, "Each panel: the last frame of the u-step (the liquid at step 0 is the lattice it is built as, "
             "not shown). " + VAPOUR + ".")
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return True


# a density map's bins (x, z) [r_c], coarsest first: the finest whose mean count per bin,
# over the frames averaged, is at least MIN_COUNT (one frame of a 1 r_c layer holds a
# dozen particles per r_c^2 of x-z: finer bins make a checkerboard of counting noise)
MAP_BINS = ((1.0, 0.5), (0.5, 0.5), (0.5, 0.25))
MIN_COUNT = 12


def map_bins(density, depth, frames):
    """(bin_x, bin_z) of a density map averaged over `frames` frames of a liquid of this
    density, `depth` deep along y (MAP_BINS, MIN_COUNT)."""
    for bx, bz in reversed(MAP_BINS):
        if density * depth * bx * bz * frames >= MIN_COUNT:
            return bx, bz
    return MAP_BINS[0]


def density_map_figure(r, path, snapshot_u, bins=None):
    """The liquid's number density in x-z (averaged over y) near both menisci at the
    chosen u, averaged over the frames of the u-step nearest each (those taken inside
    its sampling window; else the one frame nearest it), in bins coarse enough for their
    counts (`map_bins`, or bins = (bin_x, bin_z)), with the pads' outlines and the contour
    at half the liquid density (the level the contact lines use), drawn on the map
    smoothed over a bin: where the menisci bulge, and whether the liquid runs over a pad's
    edge onto its side face.  Returns False (nothing written) when the run holds no
    frames."""
    from scipy.ndimage import gaussian_filter

    frames = _frame_sets(r["file"], snapshot_u)
    if not frames:
        return False
    plt = _pyplot()
    geo = _geometry(r)
    L, h = r["L"], r["h"]
    t = float(geo.get("wall_thickness", 1.0))
    zb, zt = geo["z_bottom"], geo["z_top"]
    level = r["contact_level"]
    rho_l = r["liquid_density"] or 2.0 * level
    rho_max = 2.0 * rho_l
    fig, axes = plt.subplots(len(frames), 2, figsize=(10.5, 2.3 * len(frames) + 1.2), squeeze=False,
                             constrained_layout=True)
    mesh = None
    used = []
    for row, fs in enumerate(frames):
        nfr = fs.positions.shape[0]
        bin_x, bin_z = bins or map_bins(rho_l, fs.box[1], nfr)
        used.append((nfr, bin_x, bin_z))
        ez = np.arange(zb - t - 0.5, zt + t + 0.5 + bin_z, bin_z)
        fluid = np.ones(fs.positions.shape[1], bool) if fs.species is None else np.asarray(fs.species, int) == 0
        x = np.concatenate([_x_from_pad(p[fluid], r, fs.box) for p in fs.positions])
        z = np.concatenate([p[fluid, 2] for p in fs.positions])
        uf = fs.u
        span = f"{len(fs.steps)} frames, steps {fs.steps[0]}-{fs.steps[-1]}" if len(fs.steps) > 1 else \
            f"step {fs.steps[0]}"
        for col, (x0, x1, side) in enumerate(((-0.5 * L - 5.0, -0.5 * L + uf + 7.0, "rear (left) meniscus"),
                                              (0.5 * L - 5.0, 0.5 * L + uf + 7.0, "front (right) meniscus"))):
            ax = axes[row, col]
            ex = np.arange(x0, x1 + bin_x, bin_x)
            H, _, _ = np.histogram2d(x, z, bins=(ex, ez))
            rho = H / (bin_x * bin_z * fs.box[1] * nfr)
            mesh = ax.pcolormesh(ex, ez, rho.T, vmin=0.0, vmax=rho_max, cmap="viridis", rasterized=True)
            ax.contour(0.5 * (ex[1:] + ex[:-1]), 0.5 * (ez[1:] + ez[:-1]), gaussian_filter(rho, 1.0).T,
                       levels=[level], colors="w", linewidths=0.9)
            for px, pz, w, th in _pads(r, geo, uf):
                ax.add_patch(plt.Rectangle((px, pz), w, th, fill=False, ec="tab:red", lw=1.2))
            ax.set_xlim(x0, x1)
            ax.set_ylim(ez[0], ez[-1])
            ax.set_aspect("equal")
            ax.set_title(f"u = {uf:.3g} (u/h = {uf / h:.3f}), {span}: {side}", fontsize=8)
            ax.set_ylabel("$z$ [$r_c$]")
    for ax in axes[-1]:
        ax.set_xlabel(X_LABEL)
    fig.colorbar(mesh, ax=axes, shrink=0.6, label=r"liquid number density [$r_c^{-3}$]")
    fig.suptitle(_title(r) + f"; white: density {level:g} (the contact level); red: the pads", fontsize=9)
    sizes = "; ".join(f"{n} frame{'s' if n != 1 else ''}: bins {bx:g} x {bz:g}" for n, bx, bz in
                      dict.fromkeys(used))
    _caption(fig, "Each row: the mean over the frames taken in the sampling window of the u-step nearest that u (or "
             "the one frame nearest it when none was; output.frames_every gives more frames), in bins of x by z "
             f"[r_c] coarse enough for a dozen particles each on average ({sizes}); the white contour is drawn on the "
             "map smoothed over one bin. The bright rows next to the pads are the liquid's layering against a "
             "wall, not noise.")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return True


def plot(path_or_result, outdir, snapshot_u=None):
    """Write the figures of a bridge run into ``outdir`` (created if needed).

    ``path_or_result``: a run file, an :func:`dpdbridge.analysis.bridge.analyze` result or
    a BridgeResult (``dpdbridge.load``).  ``snapshot_u``: the displacements (r_c) to show
    in the snapshot figure (default: 0 and the last u); each shows the frames of the
    u-step nearest it (`_frame_sets`).  Returns the written
    PNG paths: ``<run>_force.png``, ``<run>_contact_lines.png`` and, when the run holds
    frames, ``<run>_snapshot.png`` and ``<run>_density.png`` (x-z density maps), and for
    square pads ``<run>_top_view.png`` (both pads' wetted areas and contact lines from
    above, `dpdbridge.analysis.square`).
    """
    if hasattr(path_or_result, "to_dict"):
        r = path_or_result.to_dict()
    else:
        r = path_or_result if isinstance(path_or_result, dict) else bridge.analyze(path_or_result)
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = Path(r["file"]).stem
    written = []
    p = outdir / f"{stem}_force.png"
    force_figure(r, p)
    written.append(p)
    p = outdir / f"{stem}_contact_lines.png"
    contact_line_figure(r, p)
    written.append(p)
    if snapshot_u is None:
        snapshot_u = sorted({0.0, float(r["u"][-1])})
    p = outdir / f"{stem}_snapshot.png"
    try:
        if snapshot_figure(r, p, list(snapshot_u)):
            written.append(p)
        # density maps: at rest, the model's u2 (or half way) and the last u
        u_last = float(r["u"][-1])
        mid = r.get("u2_model") if r.get("u2_model") is not None and r["u2_model"] < u_last else 0.5 * u_last
        p = outdir / f"{stem}_density.png"
        if density_map_figure(r, p, sorted({float(u) for u in snapshot_u} | {float(mid)})):
            written.append(p)
        if r.get("square"):
            from . import square
            us = sorted({0.0, float(r["u"][-1])} | ({float(r["u1_model"])} if r.get("u1_model") is not None
                                                     and r["u1_model"] < r["u"][-1] else set()))
            rows = square.maps(r["file"], us=us)      # only the u-steps the figure shows
            p = outdir / f"{stem}_top_view.png"
            square.top_view(rows, p, us, title=f"{stem}: the pads' wetted areas from above (contact layer)")
            written.append(p)
    except output.OutputError as e:
        raise ValueError(str(e)) from None
    return written
