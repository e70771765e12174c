"""A square-pad bridge's wetted areas and its contact lines as curves, from the run's frames.

A strip's contact line is a straight line across its width, one x per line; a square
pad's is a curve.  For each u-step, the frames inside its sampling window give the fluid
density in the layer next to each pad's face (the run's ``shear.contact_layer``) binned
over x (from the bottom pad's centre, ``output.profile_bin`` wide) and y (across the
pads, `bin_y` wide), averaged over the frames.  Each row of y is read as a strip's
profile is (`dpdbridge.contact.pad_lines`, the contact level of the run): the four
lines' x at that y and the pad's wet length there.  From the rows:

- the wetted area of each pad (the sum of its rows' wet lengths times `bin_y`), against
  the pad's L^2;
- the contact lines x(y) (bottom rear, bottom front, top rear, top front);
- the lateral sides' shape: where the pads overlap along x, the liquid's dividing
  surface y(z) on either side, and how far it bulges beyond the pads' edges at mid-gap;
- how the receding lines "unzip": the receded depth (how far a receding line lies
  inside its pad's edge) in the rows next to the lateral sides (within `corner` of
  them) against the central rows (within L/4 of the centre).  A line that leaves its
  edge from the corners first has a larger depth at the sides.

At u > 0 the receding lines are the bottom pad's rear (x = -L/2) and the top pad's front
(x = u + L/2).  A frame's gap is the run's gap at the frame's step.

    from dpdbridge.analysis import square
    rows = square.maps("run.h5")                 # per u-step: maps, lines, areas
    square.top_view(rows, "top_view.png")        # both pads' wetted areas at chosen u
"""

import json

import numpy as np

from dpdbridge import output, scene as scenes
from dpdbridge.contact import pad_lines
from .menisci import _interface, stage_frames

LINES = ("bottom_rear", "bottom_front", "top_rear", "top_front")


def maps(path, bin_y=2.0, corner=4.0, margin=3.0, min_frames=1, bin_z=0.5, bin_side=0.25, side_reach=4.0,
         skip=0.75, us=None):
    """Per u-step with at least `min_frames` frames in its sampling window: {stage, u,
    gap, n_frames, x_edges, y_edges (y from the pads' centre; the maps reach `margin`
    beyond the pads' lateral sides), bottom, top (density maps [nx, ny + 2 margin rows]),
    y_rows (the y of the pads' ny rows), lines {name: [ny] x}, wet [2, ny], wet_area [2] (bottom, top),
    wet_fraction [2] (of L^2), receded_sides, receded_centre [2] (bottom rear, top
    front: r_c inside the pad's edge), lateral (`_lateral`: the lateral sides' y(z) where
    the pads overlap along x, and their bulge beyond the pads' edges at mid-gap)}.  A
    ValueError for a run whose pads are not square or that has no frames.  us: read only
    the u-steps nearest these offsets (those `pick` would choose; default: every one)."""
    with output.open_run(path) as h5:
        b = json.loads(h5["parameters"].attrs["bridge"])
        if b["pad"] != "square":
            raise ValueError(f"{path}: the pads are {b['pad']!r}, not square (a strip's lines are its "
                             "contact_lines observable)")
        sc = scenes.of_run(h5, path)
        if "particles" not in h5 or "all" not in h5["particles"]:
            raise ValueError(f"{path}: no frames (output.frames_every) to read the pads' wetted areas from")
        n_fluid = int(h5["parameters"].attrs.get("n_fluid", 0)) or None
        pos = h5["particles/all/position"]
        box = h5["particles/all/box/edges/value"][0]
        frames, u_of = stage_frames(h5)
        frames = {st: fs for st, fs in frames.items() if len(fs) >= min_frames}
        if us is not None and frames:
            have = sorted(frames)
            chosen = {have[k] for k in _nearest([u_of.get(st, np.nan) for st in have], us)}
            frames = {st: frames[st] for st in chosen}
        level, L = float(b["contact_level"]), float(b["L"])
        xc0, z0 = float(b["x_centre"]), float(b["z_bottom"])
        layer = float(sc.shear.contact_layer)
        bx = float(sc.output.profile_bin)
        nx = int(round(box[0] / bx))
        xe = np.arange(nx + 1) * box[0] / nx - 0.5 * box[0]
        yc0 = 0.5 * box[1]
        ny = max(1, int(round(L / bin_y)))
        dy = L / ny
        # the pads' rows, and `margin` beyond either lateral side (where the liquid bulges)
        m = int(np.ceil(margin / dy))
        ye = -0.5 * L + dy * np.arange(-m, ny + m + 1)
        pads = slice(m, m + ny)
        area_bin = (xe[1] - xe[0]) * (ye[1] - ye[0]) * layer
        out = []
        for st in sorted(frames):
            fs = frames[st]
            uu = u_of.get(st, float("nan"))
            counts = {"bottom": np.zeros((nx, ny + 2 * m)), "top": np.zeros((nx, ny + 2 * m))}
            g = float(np.mean([x[1] for x in fs]))
            # the lateral sides: the liquid over y and z where the pads overlap along x
            x_lo, x_hi = uu - 0.5 * L, 0.5 * L
            ze = np.linspace(0.0, g, max(2, int(round(g / bin_z))) + 1)
            yse = np.arange(-0.5 * L - side_reach, 0.5 * L + side_reach + 1e-9, bin_side)
            side = np.zeros((yse.size - 1, ze.size - 1))
            for f, gf in fs:
                p = pos["value"][f][:n_fluid]
                x = np.mod(p[:, 0] - xc0 + 0.5 * box[0], box[0]) - 0.5 * box[0]
                y = p[:, 1] - yc0
                z = p[:, 2] - z0
                for pad, (lo, hi) in (("bottom", (0.0, layer)), ("top", (gf - layer, gf))):
                    sel = (z >= lo) & (z < hi)
                    counts[pad] += np.histogram2d(x[sel], y[sel], bins=[xe, ye])[0]
                if x_hi > x_lo:
                    sel = (x >= x_lo) & (x < x_hi)
                    side += np.histogram2d(y[sel], z[sel] * (g / gf), bins=[yse, ze])[0]
            rho = {pad: c / (len(fs) * area_bin) for pad, c in counts.items()}
            lateral = _lateral(side, yse, ze, len(fs) * max(x_hi - x_lo, 0.0), level, L, skip)
            lines = np.empty((4, ny))
            wet = np.empty((2, ny))
            for j in range(ny):
                lines[:, j], wet[:, j] = pad_lines(rho["bottom"][:, m + j], rho["top"][:, m + j], xe, level, L, uu,
                                                   b["confinement"])
            area = wet.sum(axis=1) * dy
            yc = 0.5 * (ye[:-1] + ye[1:])[pads]
            sides = np.abs(yc) >= 0.5 * L - corner
            centre = np.abs(yc) <= 0.25 * L
            # receded depth of the lines that recede at u > 0: the bottom rear, the top front
            depth = np.stack([lines[0] - (-0.5 * L), (uu + 0.5 * L) - lines[3]])
            depth = np.clip(depth, 0.0, None)
            out.append({"stage": st, "u": uu, "gap": float(np.mean([g for _, g in fs])), "n_frames": len(fs),
                        "x_edges": xe, "y_edges": ye, "y_rows": yc, "bottom": rho["bottom"], "top": rho["top"],
                        "level": level, "L": L,
                        "lines": {name: lines[i] for i, name in enumerate(LINES)}, "wet": wet,
                        "wet_area": area, "wet_fraction": area / L ** 2,
                        "receded_sides": np.nanmean(depth[:, sides], axis=1) if sides.any() else np.full(2, np.nan),
                        "receded_centre": np.nanmean(depth[:, centre], axis=1), "lateral": lateral})
    return out


def _lateral(counts, ye, ze, volume_x, level, L, skip):
    """The lateral sides' shape: for each row of z at least `skip` from either face, the
    y of the liquid's dividing surface on either side (`menisci._interface`, read from
    the vapour inwards), and the sides' bulge beyond the pads' edges (y = -+L/2) at the
    mid-gap row.  counts: [ny, nz] over `volume_x` (the frames times the overlap's length
    along x).  None where the pads do not overlap."""
    if volume_x <= 0:
        return None
    rho = counts / (volume_x * np.diff(ye)[0] * np.diff(ze)[0])
    yc, zc = 0.5 * (ye[:-1] + ye[1:]), 0.5 * (ze[:-1] + ze[1:])
    keep = np.flatnonzero((zc >= skip) & (zc <= ze[-1] - skip))
    left = np.array([_interface(rho[:, j], yc, level, True) for j in keep])
    right = np.array([_interface(rho[:, j], yc, level, False) for j in keep])
    mid = int(np.argmin(np.abs(zc[keep] - 0.5 * ze[-1]))) if keep.size else None
    bulge = (float("nan") if mid is None else
             float(np.nanmean([-0.5 * L - left[mid], right[mid] - 0.5 * L])))
    return {"z": zc[keep], "left": left, "right": right, "bulge_mid": bulge}


def summary(rows):
    """JSON-ready per-u columns of `maps`' rows: u, gap, wet_area / wet_fraction of each
    pad, the receding lines' depth at the sides and the centre, and the lines x(y) with
    their y."""
    if not rows:
        return None
    yc = rows[0]["y_rows"]

    def col(key, i):
        return [float(r[key][i]) for r in rows]

    return {"u": [r["u"] for r in rows], "gap": [r["gap"] for r in rows], "n_frames": [r["n_frames"] for r in rows],
            "wet_area_bottom": col("wet_area", 0), "wet_area_top": col("wet_area", 1),
            "wet_fraction_bottom": col("wet_fraction", 0), "wet_fraction_top": col("wet_fraction", 1),
            "receded_sides_bottom_rear": col("receded_sides", 0), "receded_sides_top_front": col("receded_sides", 1),
            "receded_centre_bottom_rear": col("receded_centre", 0),
            "receded_centre_top_front": col("receded_centre", 1),
            "lateral_bulge_mid": [None if r["lateral"] is None else r["lateral"]["bulge_mid"] for r in rows],
            "y": yc.tolist(),
            "lines": {name: [[float(v) for v in r["lines"][name]] for r in rows] for name in LINES}}


def _nearest(have, us):
    """For each offset of `us`, the index of the nearest value of `have` (NaN ones
    never chosen): the one rule by which `maps(us=...)` reads and `pick` chooses."""
    have = np.asarray(have, dtype=float)
    return [int(np.nanargmin(np.abs(have - x))) for x in us]


def pick(rows, us):
    """The rows nearest each of the offsets `us` (default: the first, the middle and the
    last u-step)."""
    if not rows:
        return []
    if us is None:
        return [rows[0], rows[len(rows) // 2], rows[-1]] if len(rows) >= 3 else list(rows)
    return [rows[k] for k in _nearest([r["u"] for r in rows], us)]


def top_view(rows, path, us=None, title=None):
    """Both pads' wetted areas seen from above at chosen u (`pick`): the contact layer's
    density over x and y of each pad (bottom: upper row; top: lower row), the pads'
    outlines and the contact lines read from each row of y.  Writes `path` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = pick(rows, us)
    n = len(chosen)
    fig, axes = plt.subplots(2, n, figsize=(3.6 * n + 1.2, 6.6), squeeze=False, sharex=True, sharey=True)
    # one x range for every panel (the largest u's), so that the panels share one scale
    u_far = max(float(r["u"]) for r in chosen)
    vmax = max(float(np.nanmax(r[p])) for r in chosen for p in ("bottom", "top"))
    im = None
    for j, r in enumerate(chosen):
        L, uu = r["L"], r["u"]
        xe, ye = r["x_edges"], r["y_edges"]
        yc = r["y_rows"]
        for i, (pad, c, lines) in enumerate((("bottom", 0.0, ("bottom_rear", "bottom_front")),
                                              ("top", uu, ("top_rear", "top_front")))):
            ax = axes[i, j]
            im = ax.pcolormesh(xe, ye, r[pad].T, cmap="Blues", vmin=0.0, vmax=vmax, shading="flat")
            ax.plot([c - L / 2, c + L / 2, c + L / 2, c - L / 2, c - L / 2], [-L / 2, -L / 2, L / 2, L / 2, -L / 2],
                    color="0.3", lw=1.0, ls="--", label="pad's edges")
            for name, colour in zip(lines, ("C3", "C1")):
                ax.plot(r["lines"][name], yc, "o-", ms=2.5, lw=1.2, color=colour,
                        label=("rear" if "rear" in name else "front") + " contact line")
            ax.set_xlim(-0.5 * L - 3.0, 0.5 * L + u_far + 3.0)
            ax.set_aspect("equal")
            wf = r["wet_fraction"][i]
            ax.set_title(f"{pad} pad, u = {uu:.2f}: wet {100 * wf:.1f} % of L²", fontsize=9)
            if j == 0:
                ax.set_ylabel("y (r_c, from the pads' centre)")
            if i == 1:
                ax.set_xlabel("x (r_c, from the bottom pad's centre)")
    axes[0, 0].legend(loc="lower left", fontsize=7, framealpha=0.85)
    cb = fig.colorbar(im, ax=axes, shrink=0.8, pad=0.02)
    cb.set_label(f"density in the contact layer (level {chosen[0]['level']:.2f})")
    fig.suptitle(title or "The pads' wetted areas from above", fontsize=10)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
