"""The menisci of a strip bridge run and their contact angles, from the run's frames.

For each u-step, the frames inside its sampling window are binned into the fluid's
number density over x (from the bottom pad's centre) and the height z above the bottom
pad's face, averaged over y (the strip's width) and the frames.  In each row of z, each
meniscus's interface is its Gibbs dividing surface about where the density, read from
the vapour side inwards, first reaches the contact level (half the liquid's density,
the level of the contact lines).  A quadratic x(z) through those crossings, over the rows at
least `skip` from either face (the liquid is layered next to a wall), is the meniscus;
its slopes at the two faces give the four contact angles, measured through the liquid
from each pad's face (the paper's convention: theta < 90 degrees leans over the liquid).

The angle of a line that slides on its pad's face is the face's contact angle; the
angle of a line held at an edge lies anywhere in the edge's window.  Set beside the
statics (which says which lines slide) and the scene's angles, the sliding lines' angles
test the calibration in the bridge itself.

    from dpdbridge.analysis import menisci
    for row in menisci.angles("run.h5"):
        print(row["u"], row["angles"])
"""

import json
import math

import numpy as np

from dpdbridge import output

LINES = ("bottom_rear", "bottom_front", "top_rear", "top_front")


def _bridge(h5):
    return json.loads(h5["parameters"].attrs["bridge"])


def _interface(rho, xc, level, from_left, reach=1.0):
    """The Gibbs dividing surface of the row `rho` (density at bin centres xc) where it
    first reaches `level` read from the left (the rear meniscus: vapour at small x) or
    from the right: the x at which a step from 0 to the liquid's density holds the same
    particles over `reach` on either side of that crossing, the liquid's density the
    mean of the row over the 2 `reach` beyond; nan where there is no such crossing."""
    idx = np.arange(rho.size) if from_left else np.arange(rho.size)[::-1]
    r = rho[idx]
    above = np.flatnonzero(r >= level)
    if above.size == 0 or above[0] == 0:
        return np.nan
    dx = abs(xc[1] - xc[0])
    k, m = above[0], max(1, int(round(reach / dx)))
    lo, hi, deep = k - m, k + m, k + 3 * m
    if lo < 0 or deep > r.size:
        return np.nan
    liquid = float(np.mean(r[hi:deep]))
    if not liquid > level:
        return np.nan
    # the window [lo, hi) starts in the vapour: the step lies inside it at the point that
    # leaves as many particles beyond as the window holds
    depth = float(np.sum(r[lo:hi])) / liquid * dx         # the liquid's share of the window
    x_inner = xc[idx[hi - 1]] + (0.5 * dx if from_left else -0.5 * dx)
    return float(x_inner - depth if from_left else x_inner + depth)


def stage_frames(h5):
    """The frames of an open bridge run taken on a sampled step (inside a u-step's sampling
    window), by u-step: ({stage: [(frame index, gap at that step)]}, {stage: mean u})."""
    pos = h5["particles/all/position"]
    nf = min(pos["step"].shape[0], pos["value"].shape[0])
    fsteps = pos["step"][:nf]
    s_stage, stage = output.read_observable(h5, "stage")
    _, gap = output.read_observable(h5, "gap")
    _, u = output.read_observable(h5, "u")
    k = np.minimum(np.searchsorted(s_stage, fsteps), s_stage.size - 1)
    frames = {}
    for f in np.flatnonzero(s_stage[k] == fsteps):
        frames.setdefault(int(stage[k[f]]), []).append((int(f), float(gap[k[f]])))
    return frames, {int(st): float(np.mean(u[stage == st])) for st in np.unique(stage)}


def angles(path, bin_x=0.25, bin_z=0.5, skip=0.75, min_frames=1):
    """Per u-step with at least `min_frames` frames in its sampling window: {stage, u,
    gap, n_frames, angles: {line: degrees}, rms: {'rear', 'front': rms distance of the
    interface's points from their quadratic, r_c}, profile: {'z', 'rear', 'front': the
    interface's x at each row}}.  Lines as in the contact-line observables (x from the
    bottom pad's centre); angles through the liquid from each pad's face."""
    with output.open_run(path) as h5:
        b = _bridge(h5)
        n_fluid = int(h5["parameters"].attrs.get("n_fluid", 0)) or None
        pos = h5["particles/all/position"]
        box = h5["particles/all/box/edges/value"][0]
        frames, u_of = stage_frames(h5)
        level = float(b["contact_level"])
        L, xc0, z0 = float(b["L"]), float(b["x_centre"]), float(b["z_bottom"])
        width = float(b["width"]) if b["pad"] == "strip" else L
        out = []
        for st in sorted(frames):
            fs = frames[st]
            if len(fs) < min_frames:
                continue
            g = float(np.mean([x[1] for x in fs]))
            uu = u_of.get(st, float("nan"))
            xe = np.arange(-0.5 * L - 3 * g - 4.0, 0.5 * L + uu + 3 * g + 4.0 + 1e-9, bin_x)
            ze = np.arange(0.0, g + 1e-9, g / max(1, round(g / bin_z)))
            counts = np.zeros((xe.size - 1, ze.size - 1))
            for f, gf in fs:
                p = pos["value"][f][:n_fluid]
                x = np.mod(p[:, 0] - xc0 + 0.5 * box[0], box[0]) - 0.5 * box[0]
                z = (p[:, 2] - z0) * (g / gf)          # each frame's gap scaled to the mean
                counts += np.histogram2d(x, z, bins=[xe, ze])[0]
            rho = counts / (len(fs) * bin_x * np.diff(ze)[0] * width)
            xc, zc = 0.5 * (xe[:-1] + xe[1:]), 0.5 * (ze[:-1] + ze[1:])
            keep = (zc >= skip) & (zc <= g - skip)
            row = {"stage": st, "u": uu, "gap": g, "n_frames": len(fs), "angles": {}, "rms": {},
                   "profile": {"z": zc[keep].tolist()}}
            for side, left in (("rear", True), ("front", False)):
                xs = np.array([_interface(rho[:, j], xc, level, left) for j in np.flatnonzero(keep)])
                row["profile"][side] = xs.tolist()
                ok = np.isfinite(xs)
                if ok.sum() < 4:
                    for pad in ("bottom", "top"):
                        row["angles"][f"{pad}_{side}"] = float("nan")
                    row["rms"][side] = float("nan")
                    continue
                c2, c1, c0 = np.polyfit(zc[keep][ok], xs[ok], 2)
                row["rms"][side] = float(np.sqrt(np.mean((np.polyval([c2, c1, c0], zc[keep][ok]) - xs[ok]) ** 2)))
                s_bot, s_top = c1, c1 + 2 * c2 * g        # dx/dz at the two faces
                sign = 1.0 if left else -1.0              # the liquid lies at +x of the rear meniscus
                row["angles"][f"bottom_{side}"] = math.degrees(math.atan2(1.0, sign * s_bot))
                row["angles"][f"top_{side}"] = math.degrees(math.atan2(1.0, -sign * s_top))
            out.append(row)
    return out
