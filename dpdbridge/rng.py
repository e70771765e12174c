"""Counter-based random numbers for pair forces.

Each pair draw is a pure function of (seed, step, tag_i, tag_j) with the tags
ordered (min, max): the same number is produced whichever particle of the pair asks for
it, on whichever thread, at whatever point of a run it is asked.  There is no generator
state to save or to race on; resuming a run needs only the seed and the step.

The mixer is SplitMix64's finaliser (Steele, Lea & Flood, OOPSLA 2014, doi:10.1145/2660193.2660195)
applied in a chain, one 64-bit word of the key at a time.  Its output passes BigCrush as a
counter-based generator; a thermostat needs far less than that.
"""

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S32 = np.uint64(32)
_S11 = np.uint64(11)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53
_SQRT3 = np.sqrt(3.0)


@njit(cache=True, inline="always")
def _mix(x):
    x = (x + _GOLDEN)
    x = (x ^ (x >> _S30)) * _M1
    x = (x ^ (x >> _S27)) * _M2
    return x ^ (x >> _S31)


def seed_key(seed):
    """64-bit key of a run's seed (done once per run, in Python)."""
    x = (int(seed) + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return np.uint64(x ^ (x >> 31))


@njit(cache=True, inline="always")
def pair_xi(key, step, tag_i, tag_j):
    """Unit-variance, zero-mean uniform variate of the pair (tag_i, tag_j) at `step`.

    Symmetric in the two tags.  Uniform on [-sqrt(3), sqrt(3)): the DPD thermostat needs
    only the first two moments (Groot & Warren, J. Chem. Phys. 107, 4423, 1997).
    """
    lo = min(tag_i, tag_j)
    hi = max(tag_i, tag_j)
    pair = (np.uint64(lo) << _S32) | np.uint64(hi)
    h = _mix(key ^ _mix(np.uint64(step) ^ _mix(pair)))
    u = float(h >> _S11) * _TO_UNIT
    return _SQRT3 * (2.0 * u - 1.0)
