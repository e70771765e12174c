"""Verlet neighbour lists with a skin, built from a cell list.

The list is *full* (each pair appears in the rows of both particles) and stored in CSR
form: the neighbours of particle i are ``index[start[i]:start[i+1]]``, sorted by
particle index.  Full rows let every force kernel run in parallel over particles with no
two threads writing the same particle; sorted rows make every per-particle sum run in an
order that depends neither on the thread count nor on the step at which the list was
built, so runs are bit-for-bit reproducible and resumable.

Cost is linear in N: one counting sort into cells, then a scan of the 27 neighbouring
cells of each particle.  The list is rebuilt when some particle has moved by more than
half the skin since the last build (the usual Verlet criterion), so every pair within
the cutoff is always in it.
"""

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _cell_coords(pos, box, ncell):
    n = pos.shape[0]
    cc = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for d in range(3):
            c = int(pos[i, d] / box[d] * ncell[d])
            if c < 0:
                c = 0
            elif c >= ncell[d]:
                c = ncell[d] - 1
            cc[i, d] = c
    return cc


@njit(cache=True)
def _bin_cells(cc, ncell):
    """Counting sort of particles into cells; within a cell in increasing index."""
    n = cc.shape[0]
    ncells = ncell[0] * ncell[1] * ncell[2]
    cell_of = np.empty(n, dtype=np.int64)
    counts = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(n):
        c = (cc[i, 0] * ncell[1] + cc[i, 1]) * ncell[2] + cc[i, 2]
        cell_of[i] = c
        counts[c + 1] += 1
    for c in range(ncells):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell_of[i]
        members[fill[c]] = i
        fill[c] += 1
    return counts, members


@njit(cache=True, inline="always")
def _neighbour_cell(c0, d, ncell, periodic):
    """Index of cell c0+d along one axis, or -1 if it lies outside a non-periodic box."""
    c = c0 + d
    if c < 0 or c >= ncell:
        if not periodic:
            return -1
        c = c % ncell
    return c


@njit(cache=True, parallel=True)
def _scan(pos, box, inv_box, periodic, cc, ncell, cell_start, members, rlist2, start, index, fill):
    """Count (fill=False) or write (fill=True) each particle's neighbours within rlist."""
    n = pos.shape[0]
    for i in prange(n):
        k = 0
        if fill:
            k = start[i]
        for dx in range(-1, 2):
            cx = _neighbour_cell(cc[i, 0], dx, ncell[0], periodic[0])
            if cx < 0:
                continue
            for dy in range(-1, 2):
                cy = _neighbour_cell(cc[i, 1], dy, ncell[1], periodic[1])
                if cy < 0:
                    continue
                for dz in range(-1, 2):
                    cz = _neighbour_cell(cc[i, 2], dz, ncell[2], periodic[2])
                    if cz < 0:
                        continue
                    c = (cx * ncell[1] + cy) * ncell[2] + cz
                    for m in range(cell_start[c], cell_start[c + 1]):
                        j = members[m]
                        if j == i:
                            continue
                        r2 = 0.0
                        for d in range(3):
                            x = pos[i, d] - pos[j, d]
                            x -= box[d] * np.rint(x * inv_box[d])
                            r2 += x * x
                        if r2 < rlist2:
                            if fill:
                                index[k] = j
                            k += 1
        if fill:
            index[start[i]:k].sort()
        else:
            start[i + 1] = k


@njit(cache=True)
def _max_displacement2(pos, ref, box, inv_box):
    m = 0.0
    for i in range(pos.shape[0]):
        r2 = 0.0
        for d in range(3):
            x = pos[i, d] - ref[i, d]
            x -= box[d] * np.rint(x * inv_box[d])
            r2 += x * x
        if r2 > m:
            m = r2
    return m


def cell_grid(box, rlist, periodic):
    """Number of cells per axis (each at least rlist wide); at least 3 along periodic axes.

    Raises ValueError naming the axis when the box is too small for the interaction range.
    """
    ncell = np.floor(np.asarray(box, dtype=float) / rlist).astype(np.int64)
    for d, axis in enumerate("xyz"):
        if periodic[d] and ncell[d] < 3:
            raise ValueError(
                f"box length along {axis} ({box[d]:g}) must be at least 3 x (r_c + skin) = {3 * rlist:g}")
        ncell[d] = max(ncell[d], 1)
    return ncell


class NeighbourList:
    """Full, index-sorted CSR Verlet list of the pairs closer than r_c + skin.

    Parameters
    ----------
    box : (3,) float, box lengths
    periodic : (3,) bool
    r_cut : float, interaction cutoff (r_c)
    skin : float, extra range; the list stays valid until a particle moves skin/2
    """

    def __init__(self, box, periodic, r_cut, skin):
        self.box = np.asarray(box, dtype=np.float64)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        self.inv_box = np.where(self.periodic, 1.0 / self.box, 0.0)
        self.r_list = float(r_cut + skin)
        self.half_skin2 = (0.5 * skin) ** 2
        self.ncell = cell_grid(self.box, self.r_list, self.periodic)
        self.start = None
        self.index = None
        self.ref = None
        self.builds = 0

    def build(self, pos):
        cc = _cell_coords(pos, self.box, self.ncell)
        cell_start, members = _bin_cells(cc, self.ncell)
        n = pos.shape[0]
        start = np.zeros(n + 1, dtype=np.int64)
        dummy = np.empty(0, dtype=np.int32)
        rl2 = self.r_list ** 2
        _scan(pos, self.box, self.inv_box, self.periodic, cc, self.ncell, cell_start, members,
              rl2, start, dummy, False)
        start = np.cumsum(start)
        index = np.empty(start[-1], dtype=np.int32)
        _scan(pos, self.box, self.inv_box, self.periodic, cc, self.ncell, cell_start, members,
              rl2, start, index, True)
        self.start, self.index = start, index
        self.ref = pos.copy()
        self.builds += 1

    def update(self, pos):
        """Rebuild if any particle has moved more than skin/2 since the last build."""
        if self.ref is None or self.ref.shape != pos.shape or \
                _max_displacement2(pos, self.ref, self.box, self.inv_box) > self.half_skin2:
            self.build(pos)
