"""Verlet neighbour lists with a skin, built from a cell list.

The list is *full* (each pair appears in the rows of both particles): the neighbours of
particle i are ``index[i, :count[i]]``, in cell order.  Full rows let every
force kernel run in parallel over particles with no two threads writing the same
particle, and each row is summed by one thread in a fixed order, so a run does not
depend on the thread count.  The vectorised sums do depend on a row's contents (skin
pairs included), so a resumed run rebuilds its list from the positions of the last build
(stored with each checkpoint) rather than from the current ones.

Cost is linear in N: one counting sort into cells, then a scan of the 27 neighbouring
cells of each particle.  The list is rebuilt when some particle has moved by more than
half the skin since the last build (the usual Verlet criterion), so every pair within
the cutoff is always in it.
"""

import numpy as np
from numba import njit, prange

from . import kernels
from .kernels import FASTMATH


@njit(cache=True)
def _cell_coords(pos, box, ncell):
    n = pos.shape[0]
    cc = np.empty((n, 3), dtype=np.int32)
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


@njit(cache=True)
def _stencils(ncell, periodic):
    """For each cell, its 27 neighbour cells in increasing index order (-1: none)."""
    nc = ncell[0] * ncell[1] * ncell[2]
    st = np.full((nc, 27), -1, dtype=np.int64)
    for cx0 in range(ncell[0]):
        for cy0 in range(ncell[1]):
            for cz0 in range(ncell[2]):
                c0 = (cx0 * ncell[1] + cy0) * ncell[2] + cz0
                k = 0
                for dx in range(-1, 2):
                    cx = _neighbour_cell(cx0, dx, ncell[0], periodic[0])
                    for dy in range(-1, 2):
                        cy = _neighbour_cell(cy0, dy, ncell[1], periodic[1])
                        for dz in range(-1, 2):
                            cz = _neighbour_cell(cz0, dz, ncell[2], periodic[2])
                            if cx >= 0 and cy >= 0 and cz >= 0:
                                st[c0, k] = (cx * ncell[1] + cy) * ncell[2] + cz
                                k += 1
                st[c0, :k].sort()
    return st


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def _scan(pos, box, half, cell_of, stencil, cell_start, members, rlist2, solid_from, count, index):
    """Write each particle's neighbours within rlist into its row of index [n, cap], in
    the order of the cell stencil; count[i] is the row length (> cap: overflow).
    solid_from: None, or the first wall particle: two wall particles are never paired."""
    n = pos.shape[0]
    cap = index.shape[1]
    # positions in cell order, so that the scan of a cell reads memory in sequence
    spos = np.empty((n, 3))
    for m in prange(n):
        j = members[m]
        spos[m, 0] = pos[j, 0]
        spos[m, 1] = pos[j, 1]
        spos[m, 2] = pos[j, 2]
    for i in prange(n):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        k = 0
        for s in range(27):
            c = stencil[cell_of[i], s]
            if c < 0:
                continue
            for m in range(cell_start[c], cell_start[c + 1]):
                dx = xi - spos[m, 0]
                dy = yi - spos[m, 1]
                dz = zi - spos[m, 2]
                if dx > half[0]:
                    dx -= box[0]
                elif dx < -half[0]:
                    dx += box[0]
                if dy > half[1]:
                    dy -= box[1]
                elif dy < -half[1]:
                    dy += box[1]
                if dz > half[2]:
                    dz -= box[2]
                elif dz < -half[2]:
                    dz += box[2]
                # branch-free append: the slot is written whatever the test says
                # and kept only if the pair is in range
                j = members[m]
                if k < cap:
                    index[i, k] = j
                keep = (dx * dx + dy * dy + dz * dz < rlist2) & (j != i)
                if solid_from is not None:
                    keep &= (i < solid_from) | (j < solid_from)
                k += keep
        count[i] = k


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
    # the small tolerance makes a box of exactly 3 (r_c + skin) pass, as the scene check does
    ncell = np.floor(np.asarray(box, dtype=float) / rlist * (1 + 1e-12)).astype(np.int64)
    for d, axis in enumerate("xyz"):
        if periodic[d] and ncell[d] < 3:
            raise ValueError(
                f"box length along {axis} ({box[d]:g}) must be at least 3 x (r_c + skin) = {3 * rlist:g}")
        ncell[d] = max(ncell[d], 1)
    return ncell


class NeighbourList:
    """Full Verlet list of the pairs closer than r_c + skin.

    Row i holds the neighbours of particle i: ``index[i, :count[i]]``, in the order of
    the cells of its stencil.  Rows have a fixed capacity, grown when a build overflows it.

    Parameters
    ----------
    box : (3,) float, box lengths
    periodic : (3,) bool
    r_cut : float, interaction cutoff (r_c)
    skin : float, extra range; the list stays valid until a particle moves skin/2
    sweep : also keep the half rows of the Shardlow sweep (kernels.sweep_rows), by x-slab
    solid_from : index of the first wall particle (walls stored after the fluid), or None:
        pairs of two wall particles are left out
    """

    def __init__(self, box, periodic, r_cut, skin, sweep=False, solid_from=None):
        self.solid_from = solid_from
        self.box = np.asarray(box, dtype=np.float64)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        self.half = np.where(self.periodic, 0.5 * self.box, np.inf)
        self.inv_box = np.where(self.periodic, 1.0 / self.box, 0.0)
        self.r_list = float(r_cut + skin)
        self.half_skin2 = (0.5 * skin) ** 2
        self.ncell = cell_grid(self.box, self.r_list, self.periodic)
        self.stencil = _stencils(self.ncell, self.periodic)
        self.count = None
        self.index = None
        self.ref = None
        self.builds = 0
        self.sweep = sweep
        if sweep:
            self.sweep_colours = kernels.slab_colours(int(self.ncell[0]), bool(self.periodic[0]))

    def build(self, pos):
        n = pos.shape[0]
        cc = _cell_coords(pos, self.box, self.ncell)
        cell_start, members = _bin_cells(cc, self.ncell)
        cell_of = (cc[:, 0] * self.ncell[1] + cc[:, 1]) * self.ncell[2] + cc[:, 2]
        if self.index is None or self.index.shape[0] != n:
            # rows 30 % longer than those of a uniform liquid; grown on overflow
            self.index = np.empty((n, int(1.3 * self._mean_row(n)) + 8), dtype=np.int32)
            self.count = np.empty(n, dtype=np.int64)
        while True:
            _scan(pos, self.box, self.half, cell_of, self.stencil, cell_start, members, self.r_list ** 2,
                  self.solid_from, self.count, self.index)
            worst = int(self.count.max()) if n else 0
            if worst <= self.index.shape[1]:
                break
            self.index = np.empty((n, worst + worst // 8 + 4), dtype=np.int32)
        if self.sweep:
            self._build_sweep(cc, n)
        self.ref = np.array(pos, copy=True)
        self.builds += 1

    def cell_order(self, pos):
        """Permutation that stores particles cell by cell."""
        return _bin_cells(_cell_coords(pos, self.box, self.ncell), self.ncell)[1]

    def _mean_row(self, n):
        return n / np.prod(self.box) * 4.0 / 3.0 * np.pi * self.r_list ** 3

    def _build_sweep(self, cc, n):
        xslab = np.ascontiguousarray(cc[:, 0])
        nslab = int(self.ncell[0])
        zero = np.zeros_like(xslab)
        self.slab_start, self.slab_members = _bin_cells(np.stack([xslab, zero, zero], axis=1),
                                                        np.array([nslab, 1, 1]))
        if getattr(self, "sweep_index", None) is None or self.sweep_index.shape[0] != n:
            self.sweep_index = np.empty((n, int(0.65 * self._mean_row(n)) + 8), dtype=np.int32)
            self.sweep_count = np.empty(n, dtype=np.int64)
        while True:
            kernels.sweep_rows(xslab, self.count, self.index, nslab, bool(self.periodic[0]), self.sweep_count,
                               self.sweep_index)
            worst = int(self.sweep_count.max()) if n else 0
            if worst <= self.sweep_index.shape[1]:
                break
            self.sweep_index = np.empty((n, worst + worst // 8 + 4), dtype=np.int32)

    def pairs(self):
        """Number of stored (directed) neighbour entries."""
        return int(self.count.sum())

    def update(self, pos):
        """Rebuild if any particle has moved more than skin/2 since the last build."""
        if self.ref is None or self.ref.shape != pos.shape or \
                _max_displacement2(pos, self.ref, self.box, self.inv_box) > self.half_skin2:
            self.build(pos)
