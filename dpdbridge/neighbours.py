"""Verlet neighbour lists with a skin, built from a cell list: each pair once, stored in
an order that lets every kernel add a pair to both its particles without a race.

The list's *blocks* are pieces of the x-columns of the cell grid (each column at least
r_c + skin wide), cut along y into runs of at least two cells (`y_blocks`).  Particle i
lists the particles j within r_c + skin that are in its own cell with j > i, in the 4
cells of its own x-column that lie ahead of its cell (+z, and the three at +y), or in
the 9 cells of the next x-column (wrapping around a periodic x): every pair once, in the
row of one of its two particles.  Rows are stored block by block, in increasing particle
index within a block (`Rows`).  Each row holds first the pairs within r_inner + skin
(r_inner: the many-body density's range r_d), then the others, so that the density pass
reads only the front of each row.

A kernel goes through the rows and adds each pair's contribution to both i and j.  The
rows of block (a, b) (x-column a, y-block b) touch the particles of the blocks (a, b),
(a, b + 1) and (a + 1, b - 1 .. b + 1) only; since a y-block is at least two cells wide,
two blocks two apart in x or in y touch disjoint particles.  The blocks are coloured by
the parities of a and b (`block_colours`), and a kernel runs the colours in turn, the
blocks of one colour in parallel, each block's rows in order on one thread.  No two
threads write the same particle, and the order of every sum is fixed by the list, not by
the threads, so a run is bit-for-bit the same on any number of threads.  Which thread
runs which blocks is decided per build for the thread count at hand (`NeighbourList.
schedule`): the blocks of a colour are cut into one run per thread of about equal work
(pairs and particles), so that a liquid that fills the box unevenly still keeps every thread busy.  Cutting the
columns along y as well makes these runs fine: x-columns alone gave 7 per colour at
N = 32,000, which two threads split 4 to 3.  A particle keeps the block of the last build
until the next one, wherever it moves, so the colouring holds between builds.  The sums
do round according to the list's exact contents (skin pairs and blocks included), so a
resumed run rebuilds its list from the positions of the last build (stored with each
checkpoint) rather than from the current ones.

Cost is linear in N: one counting sort into cells, then a scan of 14 cells per particle
(half the 27 around it, and its own).  The list is rebuilt before two
particles it does not pair can have come within r_c (`NeighbourList.update`): not as soon
as any particle has moved half the skin (the usual Verlet test), but once such a particle
and one in the cells around it have moved, in all, more than the skin (more than the gap
between their cells, less r_c, for cells two apart).  The fastest particle of a liquid
moves further the more particles there are, its neighbours do not: with the usual test a
liquid of 1,000,000 particles rebuilt every 2.0 steps and one of 8,000 every 2.9; with
this one, every 2.9 and 3.0 (at dt = 0.01, skin 0.2).
"""

import math
from collections import namedtuple

import numba
import numpy as np
from numba import njit, prange

from .kernels import FASTMATH

Rows = namedtuple("Rows", "block_start members row_start row_mid row_end index")
Rows.__doc__ = """The half list's arrays as the kernels take them (numba reads a named tuple).

block_start [nblock + 1], members [n]: the particles of block s are
    members[block_start[s]:block_start[s + 1]], in increasing index
row_start, row_end [n]: the row of members[m] is index[row_start[m]:row_end[m]] (int32
    particle indices, in the order of the cells scanned); rows of one block are
    consecutive, with room left between blocks
row_mid [n]: index[row_start[m]:row_mid[m]] are the row's pairs within r_inner + skin at
    the build, the rest lie beyond it
"""


@njit(cache=True, parallel=True)
def _cell_of(pos, box, ncell):
    """Flat cell index [n] of each particle, cells numbered x-major ((cx ny + cy) nz + cz)."""
    n = pos.shape[0]
    out = np.empty(n, dtype=np.int64)
    for i in prange(n):
        c = 0
        for d in range(3):
            k = int(pos[i, d] / box[d] * ncell[d])
            if k < 0:
                k = 0
            elif k >= ncell[d]:
                k = ncell[d] - 1
            c = c * ncell[d] + k
        out[i] = c
    return out


@njit(cache=True, parallel=True)
def _counting_sort(key, nbins, threads):
    """(start [nbins + 1], members [n]): the items of bin b are members[start[b]:start[b + 1]],
    in increasing index.

    Each thread counts, then places, the items of its own stretch of indices; a bin's
    slots are handed to the stretches in index order, so the result is the one order
    whatever the number of threads."""
    n = key.shape[0]
    parts = max(1, min(threads, n // 1024))
    seen = np.zeros((parts, nbins), dtype=np.int64)   # then: where part p's next item of bin b goes
    for p in prange(parts):
        for i in range(n * p // parts, n * (p + 1) // parts):
            seen[p, key[i]] += 1
    start = np.empty(nbins + 1, dtype=np.int64)
    total = 0
    for b in range(nbins):
        start[b] = total
        for p in range(parts):
            c = seen[p, b]
            seen[p, b] = total
            total += c
    start[nbins] = total
    members = np.empty(n, dtype=np.int64)
    for p in prange(parts):
        for i in range(n * p // parts, n * (p + 1) // parts):
            b = key[i]
            members[seen[p, b]] = i
            seen[p, b] += 1
    return start, members


@njit(cache=True, inline="always")
def _cell_coords(c, ncell, out):
    """out[:] = the (x, y, z) cell coordinates of flat cell index c (numbered as _cell_of does)."""
    for d in range(2, -1, -1):
        out[d] = c % ncell[d]
        c //= ncell[d]


@njit(cache=True, inline="always")
def _neighbour_cell(c0, d, ncell, periodic):
    """(index, image) of cell c0+d along one axis: index -1 if it lies outside a
    non-periodic box; image -1, 0 or +1, the periodic image the cell lies in."""
    c = c0 + d
    if c < 0 or c >= ncell:
        if not periodic:
            return -1, 0
        return c % ncell, (1 if c >= ncell else -1)
    return c, 0


# the cells a particle's row scans, as (dx, dy, dz) offsets of its own cell: the cell
# itself (for j > i), the 4 of its own x-column ahead of it and the 9 of the next column
STENCIL = ((0, 0, 0), (0, 0, 1), (0, 1, -1), (0, 1, 0), (0, 1, 1)) + tuple(
    (1, dy, dz) for dy in (-1, 0, 1) for dz in (-1, 0, 1))


@njit(cache=True)
def _stencils(ncell, periodic, offsets):
    """(cells [nc, k], image [nc, k, 3], side [nc, k, 3]): for each cell, the cells its
    particles' rows scan (offsets, e.g. STENCIL), in increasing index order, -1 where a
    cell lies outside a non-periodic box; the periodic image each lies in (-1, 0, +1 along
    each axis: a neighbour's coordinates plus image x box are its position next to the
    cell); and its offset plus one along each axis (0: the cell below, 1: the same
    layer, 2: the cell above)."""
    nc = ncell[0] * ncell[1] * ncell[2]
    st = np.full((nc, offsets.shape[0]), -1, dtype=np.int64)
    image = np.zeros((nc, offsets.shape[0], 3), dtype=np.int8)
    side = np.ones((nc, offsets.shape[0], 3), dtype=np.int8)
    c0s = np.empty(3, dtype=np.int64)
    cs = np.empty(3, dtype=np.int64)
    im = np.empty((offsets.shape[0], 3), dtype=np.int8)
    off = np.empty((offsets.shape[0], 3), dtype=np.int8)
    for cx0 in range(ncell[0]):
        for cy0 in range(ncell[1]):
            for cz0 in range(ncell[2]):
                c0 = (cx0 * ncell[1] + cy0) * ncell[2] + cz0
                c0s[0], c0s[1], c0s[2] = cx0, cy0, cz0
                k = 0
                for o in range(offsets.shape[0]):
                    inside = True
                    for d in range(3):
                        cs[d], im[k, d] = _neighbour_cell(c0s[d], offsets[o, d], ncell[d], periodic[d])
                        inside &= cs[d] >= 0
                    if inside:
                        st[c0, k] = (cs[0] * ncell[1] + cs[1]) * ncell[2] + cs[2]
                        for d in range(3):
                            off[k, d] = offsets[o, d] + 1
                        k += 1
                order = np.argsort(st[c0, :k])
                for t in range(k):
                    image[c0, t] = im[order[t]]
                    side[c0, t] = off[order[t]]
                st[c0, :k] = st[c0, :k][order]
    return st, image, side


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def _scan(pos, box, ncell, cell_of, stencil, image, side, cell_start, cell_members, block_start, members, segment,
          rlist2, rinner2, solid_from, row_start, row_mid, row_end, index):
    """Write the rows of block s into its segment index[segment[s]:segment[s + 1]] (see Rows);
    returns the entries each block needs [nblock]: more than its segment is an overflow, the
    entries past the segment's end unwritten.  stencil, image: from _stencils (positions
    along periodic axes in [0, L)).  rinner2: (r_inner + skin)^2, the pairs within it
    first in each row.  solid_from: None, or the first wall particle: two wall
    particles are never paired.  A cell whose nearest point lies beyond r_c + skin of
    particle i is not scanned (about 4 of the 14, in a cubic grid just wider than
    r_c + skin): none of its particles could be kept, so the rows are the same."""
    n = pos.shape[0]
    nblock = block_start.shape[0] - 1
    # positions in cell order, so that the scan of a cell reads memory in sequence
    spos = np.empty((n, 3))
    for q in prange(n):
        j = cell_members[q]
        spos[q, 0] = pos[j, 0]
        spos[q, 1] = pos[j, 1]
        spos[q, 2] = pos[j, 2]
    # a row's outer pairs wait in a buffer while its inner ones are written: it holds at
    # most every particle of the cells scanned
    most = 0
    for c in range(cell_start.shape[0] - 1):
        most = max(most, cell_start[c + 1] - cell_start[c])
    need = np.empty(nblock, dtype=np.int64)
    width = box / ncell
    # a cell is skipped where its squared distance exceeds this (the margin, far above
    # rounding, keeps every cell that might hold a pair)
    skip2 = rlist2 * (1.0 + 1e-9)
    for s in prange(nblock):
        k = segment[s]
        end = segment[s + 1]
        outer = np.empty(most * stencil.shape[1] + 1, dtype=np.int32)
        gap2 = np.zeros((3, 3))  # [axis, side]: squared distance from i to the layer of cells there
        cell = np.empty(3, dtype=np.int64)
        for m in range(block_start[s], block_start[s + 1]):
            i = members[m]
            ci = cell_of[i]
            row_start[m] = k
            nout = 0
            _cell_coords(ci, ncell, cell)
            for d in range(3):
                lo = cell[d] * width[d]
                below = max(pos[i, d] - lo, 0.0)
                above = max(lo + width[d] - pos[i, d], 0.0)
                gap2[d, 0] = below * below
                gap2[d, 2] = above * above
            for t in range(stencil.shape[1]):
                c = stencil[ci, t]
                if c < 0:
                    continue
                if gap2[0, side[ci, t, 0]] + gap2[1, side[ci, t, 1]] + gap2[2, side[ci, t, 2]] > skip2:
                    continue
                # i's position seen from the image of cell c next to its own
                xi = pos[i, 0] - image[ci, t, 0] * box[0]
                yi = pos[i, 1] - image[ci, t, 1] * box[1]
                zi = pos[i, 2] - image[ci, t, 2] * box[2]
                # in its own cell a pair belongs to the row of its lower index
                low = i if c == ci else -1
                for q in range(cell_start[c], cell_start[c + 1]):
                    dx = xi - spos[q, 0]
                    dy = yi - spos[q, 1]
                    dz = zi - spos[q, 2]
                    # branch-free append: the slots are written whatever the tests say
                    # and kept only if the pair is in range
                    j = cell_members[q]
                    if k < end:
                        index[k] = j
                    outer[nout] = j
                    r2 = dx * dx + dy * dy + dz * dz
                    keep = (r2 < rlist2) & (j > low)
                    if solid_from is not None:
                        keep &= (i < solid_from) | (j < solid_from)
                    inner = r2 < rinner2
                    k += keep & inner
                    nout += keep & (not inner)
            row_mid[m] = k
            for t in range(nout):
                if k < end:
                    index[k] = outer[t]
                k += 1
            row_end[m] = k
        need[s] = k - segment[s]
    return need


@njit(cache=True, parallel=True)
def _displacements(pos, ref, box, inv_box, moved):
    """moved[i] = |pos_i - ref_i| (nearest image along periodic axes); returns the largest
    (a maximum: the same in any order the threads take)."""
    m = 0.0
    for i in prange(pos.shape[0]):
        r2 = 0.0
        for d in range(3):
            x = pos[i, d] - ref[i, d]
            x -= box[d] * np.rint(x * inv_box[d])
            r2 += x * x
        moved[i] = math.sqrt(r2)
        m = max(m, moved[i])
    return m


# the cells within two of a cell along each axis, as (dx, dy, dz) offsets: the reach of
# the rebuild test (`_pairs_may_meet`)
NEAR = tuple((dx, dy, dz) for dx in range(-2, 3) for dy in range(-2, 3) for dz in range(-2, 3))


@njit(cache=True)
def _pairs_may_meet(moved, skin, cell_of, cell_start, cell_members, ncell, periodic, offsets, limit, solid_from):
    """Whether two particles may have come within r_c that the list does not pair: some
    i that moved more than skin/2, and a j in a cell at offsets[o] of i's cell (the cells
    of the last build), with moved[i] + moved[j] > limit[o].  The caller has checked that
    no two particles farther apart than the offsets reach can have met."""
    c0 = np.empty(3, dtype=np.int64)
    c = np.empty(3, dtype=np.int64)
    for i in range(moved.shape[0]):
        if moved[i] <= 0.5 * skin:
            continue  # a pair of two such particles has come at most skin closer
        _cell_coords(cell_of[i], ncell, c0)
        for o in range(offsets.shape[0]):
            inside = True
            for d in range(3):
                c[d], image = _neighbour_cell(c0[d], offsets[o, d], ncell[d], periodic[d])
                inside &= c[d] >= 0
            if not inside:
                continue
            cj = (c[0] * ncell[1] + c[1]) * ncell[2] + c[2]
            for q in range(cell_start[cj], cell_start[cj + 1]):
                j = cell_members[q]
                if j == i or (solid_from is not None and i >= solid_from and j >= solid_from):
                    continue  # two wall particles are never paired
                if moved[i] + moved[j] > limit[o]:
                    return True
    return False


def near_limits(cell, r_cut, skin, offsets):
    """(limit [k], far): how far two particles in cells at these offsets may move in all
    (moved_i + moved_j) before they may meet unlisted, and that limit for all cells
    beyond the offsets' reach (two cells or more along some axis).

    A pair the build did not list was at least r_c + skin apart, so it stays beyond r_c
    while its two displacements add up to less than skin.  Two cells with a cell between
    them along some axis are a gap G apart (the root of the sum over the axes of the
    squared widths of the cells between them), and their particles stay beyond r_c
    while they move less than G - r_c in all, which is at least the skin (each cell is
    at least r_c + skin wide)."""
    cell = np.asarray(cell, dtype=np.float64)
    gap = np.sqrt(((np.maximum(np.abs(np.asarray(offsets)) - 1, 0) * cell) ** 2).sum(axis=1))
    limit = np.where(gap > 0, np.maximum(gap - r_cut, skin), skin)
    return limit, 2.0 * cell.min() - r_cut


def cell_grid(box, rlist, periodic):
    """Number of cells per axis (each at least rlist wide); at least 3 along periodic axes,
    and an even number of x-columns along a periodic x where there are more than 3: an
    odd count needs a third colour of one column (block_colours), which runs while the
    other colours wait.

    Raises ValueError naming the axis when the box is too small for the interaction range.
    """
    # the small tolerance makes a box of exactly 3 (r_c + skin) pass, as the scene check does
    ncell = np.floor(np.asarray(box, dtype=float) / rlist * (1 + 1e-12)).astype(np.int64)
    for d, axis in enumerate("xyz"):
        if periodic[d] and ncell[d] < 3:
            raise ValueError(
                f"box length along {axis} ({box[d]:g}) must be at least 3 x (r_c + skin) = {3 * rlist:g}")
        ncell[d] = max(ncell[d], 1)
    if periodic[0] and ncell[0] > 3 and ncell[0] % 2 == 1:
        ncell[0] -= 1
    return ncell


def y_blocks(ny, periodic_y):
    """Edges [nb + 1] of the y-blocks in cells: as many runs as the rule allows of at
    least two cells each, as even in length as can be, and an even count along a periodic
    y (so that the blocks' parities alternate across the boundary); one block where the
    axis has fewer than 4 cells."""
    nb = max(ny // 2, 1)
    if periodic_y and nb % 2 == 1 and nb > 1:
        nb -= 1
    return (np.arange(nb + 1, dtype=np.int64) * ny) // nb


def block_colours(nx, nby, periodic_x):
    """The blocks of each colour (block s = a nby + b: x-column a, y-block b): blocks of
    one colour touch disjoint particles.

    The rows of block (a, b) hold pairs inside it and with (a, b + 1) and (a + 1, b - 1 ..
    b + 1); a y-block being at least two cells wide, the cells that (a, b) and (a, b + 2)
    reach in block b + 1 are different ones, so blocks of one parity of a and of b are
    independent.  With periodic x and an odd count of columns (3), the last column gets
    colours of its own; y-blocks come in an even count along a periodic y (y_blocks), or
    as one block, which has no neighbour but itself.
    """
    a = np.arange(nx, dtype=np.int64)
    xs = [a[:-1][0::2], a[1::2], a[-1:]] if periodic_x and nx % 2 == 1 else [a[0::2], a[1::2]]
    b = np.arange(nby, dtype=np.int64)
    ys = [b[0::2], b[1::2]] if nby > 1 else [b]
    return [(x[:, None] * nby + y[None, :]).ravel() for x in xs for y in ys]


def balanced_runs(weight, parts):
    """Edges [parts + 1] that cut a sequence of items of these weights into `parts`
    consecutive runs of about equal total weight, each cut at the item boundary nearest
    its share (runs may be empty where there are fewer items than parts)."""
    c = np.concatenate([[0.0], np.cumsum(weight, dtype=np.float64)])
    if c[-1] <= 0:
        c = np.arange(len(weight) + 1, dtype=np.float64)
    target = c[-1] * np.arange(parts + 1) / parts
    above = np.minimum(np.searchsorted(c, target, side="left"), len(weight))
    below = np.maximum(above - 1, 0)
    edges = np.where(target - c[below] <= c[above] - target, below, above)
    edges[0], edges[-1] = 0, len(weight)
    return np.maximum.accumulate(edges).astype(np.int64)


class NeighbourList:
    """Half Verlet list of the pairs closer than r_c + skin, by block (module docstring).

    ``rows`` (a Rows) holds the list, ``colours`` the blocks of each colour (block_colours),
    ``schedule(threads)`` who runs which of them.  The rows of each block fill a segment of
    one flat array, of a fixed capacity per particle of the block, grown when a build
    overflows it.

    Parameters
    ----------
    box : (3,) float, box lengths
    periodic : (3,) bool
    r_cut : float, interaction cutoff (r_c)
    skin : float, extra range; the list stays valid while no two particles have moved skin
        in all (update)
    solid_from : index of the first wall particle (walls stored after the fluid), or None:
        pairs of two wall particles are left out
    r_inner : the many-body density's range r_d, or None (r_cut): the pairs within
        r_inner + skin come first in each row (Rows.row_mid), the density pass reads those
    """

    def __init__(self, box, periodic, r_cut, skin, solid_from=None, r_inner=None):
        self.solid_from = solid_from
        self.r_inner = float(r_cut if r_inner is None else min(r_inner, r_cut))
        self.r_inner2 = (self.r_inner + skin) ** 2
        self.box = np.asarray(box, dtype=np.float64)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        self.half = np.where(self.periodic, 0.5 * self.box, np.inf)
        self.inv_box = np.where(self.periodic, 1.0 / self.box, 0.0)
        self.r_list = float(r_cut + skin)
        self.skin = float(skin)
        self.ncell = cell_grid(self.box, self.r_list, self.periodic)
        # the rebuild test's reach: the offsets whose limit is below that of all cells beyond
        limit, self.far = near_limits(self.box / self.ncell, r_cut, skin, NEAR)
        keep = limit < self.far
        self.near, self.near_limit = np.array(NEAR, dtype=np.int64)[keep], limit[keep]
        self.moved = None
        self.stencil, self.image, self.side = _stencils(self.ncell, self.periodic, np.array(STENCIL, dtype=np.int64))
        edges = y_blocks(int(self.ncell[1]), bool(self.periodic[1]))
        nby = len(edges) - 1
        self.nblock = int(self.ncell[0]) * nby
        # block of each cell (cells x-major, as _cell_of numbers them: the nz cells of one
        # (x, y) column in a row)
        yb = np.searchsorted(edges, np.arange(self.ncell[1]), side="right") - 1
        self.block_of_cell = np.repeat((np.arange(self.ncell[0])[:, None] * nby + yb[None, :]).ravel(),
                                       self.ncell[2])
        self.colours = block_colours(int(self.ncell[0]), nby, bool(self.periodic[0]))
        # the blocks colour after colour; colour c is block_order[colour_edges[c]:colour_edges[c + 1]]
        self.block_order = np.concatenate(self.colours)
        self.colour_edges = np.cumsum([0] + [len(b) for b in self.colours])
        self._schedule = None
        self.rows = None
        self.index = None
        self.per_particle = None
        self.ref = None
        self.builds = 0

    def build(self, pos):
        n = pos.shape[0]
        cell_of = _cell_of(pos, self.box, self.ncell)
        cell_start, cell_members = _counting_sort(cell_of, int(np.prod(self.ncell)), numba.get_num_threads())
        block_start, members = _counting_sort(self.block_of_cell[cell_of], self.nblock, numba.get_num_threads())
        if self.rows is None or self.rows.row_start.shape[0] != n:
            # 30 % more entries than the pairs of a uniform liquid; grown on overflow
            self.per_particle = 1.3 * self._mean_row(n) / 2
            row_start, row_mid, row_end = (np.empty(n, dtype=np.int64) for _ in range(3))
        else:
            row_start, row_mid, row_end = self.rows.row_start, self.rows.row_mid, self.rows.row_end
        per_block = np.diff(block_start)
        while True:
            capacity = (self.per_particle * per_block).astype(np.int64) + 8
            segment = np.concatenate([[0], np.cumsum(capacity)])
            if self.index is None or self.index.shape[0] < segment[-1]:
                self.index = np.empty(segment[-1], dtype=np.int32)
            need = _scan(pos, self.box, self.ncell, cell_of, self.stencil, self.image, self.side, cell_start,
                         cell_members, block_start, members, segment, self.r_list ** 2, self.r_inner2,
                         self.solid_from, row_start, row_mid, row_end, self.index)
            if np.all(need <= capacity):
                break
            self.per_particle = 1.125 * float(np.max(need / np.maximum(per_block, 1)))
        self.rows = Rows(block_start, members, row_start, row_mid, row_end, self.index)
        self.cells = (cell_of, cell_start, cell_members)
        # a block's work: its pairs and its particles (the rows' own cost)
        self.block_work = need + per_block
        self._schedule = None
        self.ref = np.array(pos, copy=True)
        self.builds += 1

    def schedule(self, threads):
        """(blocks [nblock], runs [ncolour, threads + 1]): the blocks colour after colour,
        and thread t of colour c runs blocks[runs[c, t]:runs[c, t + 1]], that colour's
        blocks cut into `threads` runs of about equal work (balanced_runs).  Only who runs
        what depends on the thread count, never the order of a sum."""
        if self._schedule is None or self._schedule[0] != threads:
            e = self.colour_edges
            runs = np.array([e[c] + balanced_runs(self.block_work[self.block_order[e[c]:e[c + 1]]], threads)
                             for c in range(len(self.colours))], dtype=np.int64)
            self._schedule = (threads, runs)
        return self.block_order, self._schedule[1]

    def cell_order(self, pos):
        """Permutation that stores particles cell by cell."""
        return _counting_sort(_cell_of(pos, self.box, self.ncell), int(np.prod(self.ncell)),
                              numba.get_num_threads())[1]

    def _mean_row(self, n):
        return n / np.prod(self.box) * 4.0 / 3.0 * np.pi * self.r_list ** 3

    def pairs(self):
        """Number of stored pairs, each once (those within r_c + skin at the last build)."""
        return int((self.rows.row_end - self.rows.row_start).sum())

    def pair_indices(self):
        """(i, j) [pairs]: every stored pair in list order, i the particle whose row holds it."""
        r = self.rows
        length = r.row_end - r.row_start
        before = np.cumsum(length) - length
        k = np.repeat(r.row_start - before, length) + np.arange(length.sum())
        return np.repeat(r.members, length), r.index[k].astype(np.int64)

    def update(self, pos):
        """Rebuild if two particles may have come within r_c that the list does not pair.

        The usual Verlet test rebuilds as soon as any particle has moved more than skin/2
        since the build, as if each had a neighbour that moved as far towards it.  In a
        liquid of N particles that largest displacement grows with N, and so would the
        rebuilds.  Here, once some particle has moved more than skin/2, the list is kept
        while each such particle and every particle in the cells around it (those of the
        build) have moved less, in all, than the least distance by which a pair they do
        not share could have come closer than r_c (`near_limits`).  That is as safe as the
        usual test and depends only on the positions, so a resumed run rebuilds where the
        straight one did."""
        if self.ref is None or self.ref.shape != pos.shape:
            self.build(pos)
            return
        if self.moved is None or self.moved.shape[0] != pos.shape[0]:
            self.moved = np.empty(pos.shape[0])
        largest = _displacements(pos, self.ref, self.box, self.inv_box, self.moved)
        if largest <= 0.5 * self.skin:
            return
        if 2.0 * largest > self.far or _pairs_may_meet(self.moved, self.skin, *self.cells, self.ncell, self.periodic,
                                                       self.near, self.near_limit, self.solid_from):
            self.build(pos)
