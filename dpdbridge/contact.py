"""Contact lines of a liquid on a pad, from the fluid density in the layer next to the pad.

DESIGN §3: per pad, the fluid number density in the layer next to its surface, binned
along x; the contact lines are where it crosses a stated level (half the liquid density
by default), interpolated linearly between bin centres; the wet length is the distance
between them.  Used by the engine (to stop a protocol whose bridge broke or ran off a pad)
and by the analysis.
"""

import numpy as np


def _crossing(xc, rho, i_in, i_out, level):
    """x where rho crosses level between bin centres i_in (rho >= level) and i_out (< level)."""
    r0, r1 = rho[i_in], rho[i_out]
    t = (r0 - level) / (r0 - r1) if r0 != r1 else 0.5
    return xc[i_in] + t * (xc[i_out] - xc[i_in])


def contact_lines(profile, edges, level, lo, hi):
    """(rear, front) contact-line positions on a pad spanning [lo, hi] along x.

    profile : [nb] density in the layer next to the pad, bins `edges` [nb + 1] (open along
    x, no periodic wrap: pads never cross the box edge).  The wetted interval is the run
    of bins at or above `level` that holds the most liquid over the pad; its ends are
    interpolated and clipped to the pad.  Returns (nan, nan) when no bin over the pad is
    wet (a dry pad: the bridge has broken or left it).
    """
    profile = np.asarray(profile, dtype=float)
    edges = np.asarray(edges, dtype=float)
    xc = 0.5 * (edges[:-1] + edges[1:])
    over = (xc >= lo) & (xc <= hi)
    wet = (profile >= level) & over
    if not wet.any():
        return float("nan"), float("nan")
    # runs of consecutive wet bins; keep the one with the most liquid
    idx = np.flatnonzero(wet)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    mass = [profile[s:e + 1].sum() for s, e in zip(starts, ends)]
    k = int(np.argmax(mass))
    s, e = int(starts[k]), int(ends[k])
    # an end where the density falls below the level is interpolated; an end where the
    # run was cut by the pad's edge (the liquid goes on beyond it) is the edge itself
    if s > 0 and profile[s - 1] < level:
        rear = _crossing(xc, profile, s, s - 1, level)
    else:
        rear = lo
    if e + 1 < xc.size and profile[e + 1] < level:
        front = _crossing(xc, profile, e, e + 1, level)
    else:
        front = hi
    return float(max(rear, lo)), float(min(front, hi))


def wet_length(rear, front):
    """front - rear, 0 for a dry pad."""
    d = front - rear
    return float(d) if np.isfinite(d) else 0.0
