"""Mean and standard error of a correlated time series by block averaging.

Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989): average neighbouring samples in
pairs, again and again; the naive standard error of the blocked series grows with the
block length until blocks are longer than the correlation time, then stays flat.  We take
the first level whose estimate is not exceeded (beyond its own uncertainty) by any later
level that still has at least `min_blocks` blocks.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BlockEstimate:
    mean: float
    err: float
    block_length: int   # samples per block at the chosen level
    converged: bool     # False if the standard error had not levelled off
    levels: tuple       # (block_length, err, err_of_err) per level


def block_average(x, min_blocks=16):
    """Block-averaged mean and standard error of the samples x [n] (or [n, k] column-wise:
    then mean/err are arrays and the level is chosen per column)."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 2:
        cols = [block_average(x[:, k], min_blocks) for k in range(x.shape[1])]
        return BlockEstimate(np.array([c.mean for c in cols]), np.array([c.err for c in cols]),
                             min(c.block_length for c in cols), all(c.converged for c in cols), ())
    n = x.size
    if n < 2:
        return BlockEstimate(float(x.mean()) if n else float("nan"), float("nan"), 1, False, ())
    levels = []
    y = x.copy()
    length = 1
    while y.size >= 2:
        m = y.size
        se = np.sqrt(y.var(ddof=1) / m)
        levels.append((length, se, se / np.sqrt(2.0 * (m - 1)), m))
        if y.size % 2:
            y = y[:-1]
        y = 0.5 * (y[0::2] + y[1::2])
        length *= 2
    usable = [lv for lv in levels if lv[3] >= min_blocks] or levels[:1]
    chosen, converged = usable[-1], False
    for k, (length, se, dse, _) in enumerate(usable[:-1]):
        if all(se + dse >= later[1] for later in usable[k + 1:]):
            chosen, converged = usable[k], True
            break
    return BlockEstimate(float(x.mean()), float(chosen[1]), int(chosen[0]), converged,
                         tuple((lv[0], float(lv[1]), float(lv[2])) for lv in levels))
