"""Numba kernels of the MDPD model (docs/numerics.md).

Pair force on i from j, r = |r_ij| < r_c, e = r_ij / r, r_ij = r_i - r_j:

.. math::

    F_{ij} = [A_{ij} w_c + B(\\bar\\rho_i + \\bar\\rho_j) w_d
              - \\gamma w_c^2 (e \\cdot v_{ij}) + \\sigma w_c \\xi_{ij} / \\sqrt{dt}] e

with w_c = 1 - r/r_c, w_d = 1 - r/r_d (0 beyond r_d) and sigma^2 = 2 gamma kT.

Local density, no self term, one of two normalised kernels (each integrates to 1 over
the sphere of radius r_d, so rho_bar of a uniform liquid of number density rho is rho):

* ``warren``: W(r) = 15 / (2 pi r_d^3) (1 - r/r_d)^2 (Warren, PRE 68, 066702, 2003).
  With it the conservative force derives from
  U = sum_pairs A r_c w_c^2 / 2 + sum_i (pi B r_d^4 / 30) rho_bar_i^2.
* ``lucy``: W(r) = 105 / (16 pi r_d^3) (1 + 3r/r_d)(1 - r/r_d)^3, as LAMMPS'
  ``mdpd/rhosum``.  LAMMPS still uses the linear w_d in the force, so with this kernel
  the force has no potential; it is offered for comparisons with LAMMPS on one model.

Optional terms are passed as ``None`` to leave them out: numba prunes a branch on an
argument that is ``None`` at compile time, so a scene without the many-body term, the
thermostat or a virial request gets a kernel in which that code does not exist.

Every kernel reads the half neighbour list nl (a neighbours.NeighbourList: each pair
once) and adds a pair's contribution to both its particles: colour by colour, the blocks
of one colour in parallel (they touch disjoint particles), each block's rows in order,
each row in order.  No two threads write one particle, and each sum runs in the order the
list fixes, so the results do not depend on the thread count.

Arrays: pos, vel, force [n, 3] float64; species [n] int64; tag [n] int64 (permanent
particle ids that key the random numbers); box [3] lengths; half [3] L/2 along periodic
axes and inf along the others.
"""

import math

import numba
import numpy as np
from numba import njit, prange

from .rng import pair_xi

# Floating-point reassociation lets LLVM vectorise the neighbour loops (2-3x faster);
# no-NaN/no-inf assumptions are left out so that a blow-up still shows as NaN.  So is
# "contract": numba's in-memory JIT and its on-disk cache fuse multiply-adds
# differently, and a run compiled afresh would not match its resume from the cache.
FASTMATH = {"nsz", "arcp", "reassoc"}

WARREN = 0
LUCY = 1
KERNELS = {"warren": WARREN, "lucy": LUCY}


@njit(cache=True, inline="always")
def _image(d, L, h):
    """Minimum image of a separation |d| < 1.5 L; h = L/2, or inf along open axes."""
    if d > h:
        return d - L
    if d < -h:
        return d + L
    return d


@njit(cache=True, inline="always")
def _separation(pos, i, j, box, half):
    return (_image(pos[i, 0] - pos[j, 0], box[0], half[0]),
            _image(pos[i, 1] - pos[j, 1], box[1], half[1]),
            _image(pos[i, 2] - pos[j, 2], box[2], half[2]))


@njit(cache=True, inline="always")
def _distance2(pos, i, j, box, half):
    """|r_ij|^2, minimum image."""
    dx, dy, dz = _separation(pos, i, j, box, half)
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, inline="always")
def _closeness(pos, i, j, box, half, inv_cut):
    """max(1 - r/r_cut, 0) of the pair (i, j), the weights w_c and w_d: no branch on
    r < r_cut (which the pairs of a list's row take either way often), the pairs beyond
    it give an exact 0."""
    return max(1.0 - math.sqrt(_distance2(pos, i, j, box, half)) * inv_cut, 0.0)


@njit(cache=True, inline="always")
def _add_vector(a, i, g, x, y, z):
    """a[i] += g (x, y, z)."""
    a[i, 0] += g * x
    a[i, 1] += g * y
    a[i, 2] += g * z


@njit(cache=True, inline="always")
def _add_outer(virial, i, c, g, ex, ey, ez):
    """virial[i, c:c+6] += g e (x) e, as xx, yy, zz, xy, xz, yz."""
    virial[i, c] += g * ex * ex
    virial[i, c + 1] += g * ey * ey
    virial[i, c + 2] += g * ez * ez
    virial[i, c + 3] += g * ex * ey
    virial[i, c + 4] += g * ex * ez
    virial[i, c + 5] += g * ey * ez


def _on_list(kernel, nl, *args):
    """kernel(blocks, runs, nl.rows, *args): the colours of the list nl in turn, thread t
    of colour c taking blocks[runs[c, t]:runs[c, t + 1]] (NeighbourList.schedule); the
    order every kernel that adds a pair to both its particles runs in (module docstring)."""
    blocks, runs = nl.schedule(numba.get_num_threads())
    kernel(blocks, runs, nl.rows, *args)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def _density_rows(blocks, runs, rows, pos, box, half, r_d, kernel, rho):
    block_start, members, row_start, row_mid, row_end, index = rows
    inv_rd = 1.0 / r_d
    for c in range(runs.shape[0]):  # the colours in turn, the threads within one
        for t in prange(runs.shape[1] - 1):
            for u in range(runs[c, t], runs[c, t + 1]):
                s = blocks[u]
                for m in range(block_start[s], block_start[s + 1]):
                    i = members[m]
                    rho_i = 0.0
                    for k in range(row_start[m], row_mid[m]):  # the pairs within r_d + skin
                        j = index[k]
                        q = _closeness(pos, i, j, box, half, inv_rd)   # about a third of them within r_d
                        if kernel == WARREN:
                            w = q * q
                        else:
                            w = (4.0 - 3.0 * q) * q * q * q
                        rho_i += w
                        rho[j] += w
                    rho[i] += rho_i


def local_density(pos, nl, box, half, r_d, kernel, rho):
    """rho[i] = sum_j W(|r_ij|), the many-body density pass.  Writes into rho [n]."""
    if r_d > nl.r_inner:
        raise ValueError(f"the neighbour list's inner range {nl.r_inner:g} is shorter than r_d = {r_d:g}")
    rho[:] = 0.0
    _on_list(_density_rows, nl, pos, box, half, r_d, kernel, rho)
    rho *= 15.0 / (2.0 * math.pi * r_d ** 3) if kernel == WARREN else 105.0 / (16.0 * math.pi * r_d ** 3)


@njit(cache=True, inline="always")
def _pair_scalar(pos, vel, species, tag, i, j, box, half, A, rc2, inv_rc, rho, B, inv_rd, thermo, key, step):
    """(inside, r, dx, dy, dz, f_conservative, f_thermostat) of the pair (i, j): the force
    on i is (f_c + f_t) (dx, dy, dz) / r.  The one formula of the model's pair force."""
    dx, dy, dz = _separation(pos, i, j, box, half)
    r2 = dx * dx + dy * dy + dz * dz
    if r2 >= rc2 or r2 == 0.0:  # coincident particles: no direction, no force
        return False, 0.0, dx, dy, dz, 0.0, 0.0
    r = math.sqrt(r2)
    wc = 1.0 - r * inv_rc
    fc = A[species[i], species[j]] * wc
    if rho is not None:
        # no branch: about half the pairs within r_c are beyond r_d, and add an exact 0
        fc += B * (rho[i] + rho[j]) * max(1.0 - r * inv_rd, 0.0)
    ft = 0.0
    if thermo is not None:
        ev = ((vel[i, 0] - vel[j, 0]) * dx + (vel[i, 1] - vel[j, 1]) * dy + (vel[i, 2] - vel[j, 2]) * dz) / r
        xi = pair_xi(key, step, tag[i], tag[j])
        ft = wc * (thermo[1] * thermo[2] * xi - thermo[0] * wc * ev)
    return True, r, dx, dy, dz, fc, ft


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def _pair_rows(blocks, runs, rows, pos, vel, species, tag, box, half, A, r_c, rho, B, r_d, thermo, key, step,
               force, virial, wall_from, wall_cons, wall_therm):
    block_start, members, row_start, row_mid, row_end, index = rows
    rc2 = r_c * r_c
    inv_rc = 1.0 / r_c
    inv_rd = 1.0 / r_d
    for c in range(runs.shape[0]):  # the colours in turn, the threads within one
        for t in prange(runs.shape[1] - 1):
            for u in range(runs[c, t], runs[c, t + 1]):
                s = blocks[u]
                for m in range(block_start[s], block_start[s + 1]):
                    i = members[m]
                    fx = 0.0
                    fy = 0.0
                    fz = 0.0
                    for k in range(row_start[m], row_end[m]):
                        j = index[k]
                        if wall_cons is not None:
                            if force is None and virial is None and i < wall_from and j < wall_from:
                                continue  # the walls' forces alone: the fluid's own pairs are not needed
                        inside, r, dx, dy, dz, fc, ft = _pair_scalar(pos, vel, species, tag, i, j, box, half, A, rc2,
                                                                     inv_rc, rho, B, inv_rd, thermo, key, step)
                        if not inside:
                            continue
                        if force is not None:
                            f = (fc + ft) / r
                            fx += f * dx
                            fy += f * dy
                            fz += f * dz
                            _add_vector(force, j, -f, dx, dy, dz)
                        if virial is not None:
                            ex = dx / r
                            ey = dy / r
                            ez = dz / r
                            _add_outer(virial, i, 0, 0.5 * fc * r, ex, ey, ez)
                            _add_outer(virial, j, 0, 0.5 * fc * r, ex, ey, ez)
                            if thermo is not None:
                                _add_outer(virial, i, 6, 0.5 * ft * r, ex, ey, ez)
                                _add_outer(virial, j, 6, 0.5 * ft * r, ex, ey, ez)
                        if wall_cons is not None:
                            # the force on the pair's wall particle: +F_ij if it is i, -F_ij if j
                            if i >= wall_from:
                                w = i - wall_from
                                sign = 1.0
                            elif j >= wall_from:
                                w = j - wall_from
                                sign = -1.0
                            else:
                                continue
                            _add_vector(wall_cons, w, sign * fc / r, dx, dy, dz)
                            _add_vector(wall_therm, w, sign * ft / r, dx, dy, dz)
                    if force is not None:
                        force[i, 0] += fx
                        force[i, 1] += fy
                        force[i, 2] += fz


def pair_pass(pos, vel, species, tag, nl, box, half, A, r_c, rho, B, r_d, thermo, key, step,
              force, virial, wall_from, wall_cons, wall_therm):
    """The pair forces of the MDPD model over the list nl, into the outputs given (each
    None or an array; numba compiles a kernel for each set given, without the code of the
    others):

    force [n, 3] : the pair force on each particle (overwritten)
    virial [n, 12] : each particle's half of the pair virial sum_j r_ij (x) F_ij / 2, added:
        columns 0-5 from the conservative forces, 6-11 from the dissipative and random
        ones, each as xx, yy, zz, xy, xz, yz
    wall_cons, wall_therm [n - wall_from, 3] : the conservative and the thermostat pair
        forces on the wall particles wall_from.. (never paired with each other), overwritten;
        asked for alone, the pass skips the fluid's own pairs

    rho : [n] local densities, or None for plain DPD (no many-body term).
    thermo : [gamma, sigma, 1/sqrt(dt)] or None for no dissipative and random force;
        vel is the velocity the dissipative force sees (the predicted one in MVV).
    key, step : keys of the pair random numbers (see rng.pair_xi), one number per pair.

    The virial is asked for in a pass of its own, on sampling steps only: a kernel that
    also summed the forces would be another compiled kernel, whose force sums might
    round differently, and the trajectory would depend on what is sampled.
    """
    for out in (force, wall_cons, wall_therm):
        if out is not None:
            out[:] = 0.0
    _on_list(_pair_rows, nl, pos, vel, species, tag, box, half, A, r_c, rho, B, r_d, thermo, key, step,
             force, virial, wall_from, wall_cons, wall_therm)


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def potential_energy(pos, species, rows, box, half, A, r_c, rho, B, r_d):
    """U = sum_pairs A r_c w_c^2 / 2 + sum_i (pi B r_d^4 / 30) rho_i^2 (Warren kernel).

    rho is None for plain DPD; rows: a neighbours.Rows.  A sum with no scatter, so no
    colours: each row adds up into its own slot, in parallel, and the slots are summed in order.
    """
    block_start, members, row_start, row_mid, row_end, index = rows
    n = pos.shape[0]
    inv_rc = 1.0 / r_c
    e = np.empty(n)
    for m in prange(n):
        i = members[m]
        si = species[i]
        s = 0.0
        for k in range(row_start[m], row_end[m]):
            j = index[k]
            wc = _closeness(pos, i, j, box, half, inv_rc)
            s += A[si, species[j]] * wc * wc
        e[m] = 0.5 * r_c * s
        if rho is not None:
            e[m] += math.pi * B * r_d ** 4 / 30.0 * rho[i] * rho[i]
    # a plain loop, not e.sum(): numba would split that sum by thread
    u = 0.0
    for m in range(n):
        u += e[m]
    return u


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def _sweep_rows(blocks, runs, rows, pos, vel, tag, box, half, r_c, gamma, kT, dt, key, step, virial, solid_from,
                wall_impulse):
    block_start, members, row_start, row_mid, row_end, index = rows
    rc2 = r_c * r_c
    inv_rc = 1.0 / r_c
    for c in range(runs.shape[0]):  # the colours in turn, the threads within one
        for t in prange(runs.shape[1] - 1):
            for u in range(runs[c, t], runs[c, t + 1]):
                s = blocks[u]
                for m in range(block_start[s], block_start[s + 1]):
                    i = members[m]
                    # only this row changes v_i while it runs: keep it in registers
                    vix = vel[i, 0]
                    viy = vel[i, 1]
                    viz = vel[i, 2]
                    for k in range(row_start[m], row_end[m]):
                        j = index[k]
                        dx, dy, dz = _separation(pos, i, j, box, half)
                        r2 = dx * dx + dy * dy + dz * dz
                        if r2 >= rc2 or r2 == 0.0:
                            continue
                        r = math.sqrt(r2)
                        inv_r = 1.0 / r
                        ex = dx * inv_r
                        ey = dy * inv_r
                        ez = dz * inv_r
                        wc = 1.0 - r * inv_rc
                        # relative velocity along e is an Ornstein-Uhlenbeck process of rate
                        # 2 gamma wc^2 (unit masses) and stationary variance 2 kT: solve it exactly
                        q = (vix - vel[j, 0]) * ex + (viy - vel[j, 1]) * ey + (viz - vel[j, 2]) * ez
                        xi = pair_xi(key, step, tag[i], tag[j])
                        if solid_from is not None:
                            if i >= solid_from or j >= solid_from:
                                # a wall particle has infinite mass and moves with its solid:
                                # q relaxes at rate gamma wc^2 to a stationary variance kT, and
                                # only the fluid particle changes; the wall takes the opposite impulse
                                a1 = math.exp(-gamma * wc * wc * dt)
                                dq = q * (a1 - 1.0) + math.sqrt(kT * (1.0 - a1 * a1)) * xi
                                if i >= solid_from:
                                    _add_vector(vel, j, -dq, ex, ey, ez)
                                    if wall_impulse is not None:
                                        _add_vector(wall_impulse, i, dq, ex, ey, ez)
                                else:
                                    vix += dq * ex
                                    viy += dq * ey
                                    viz += dq * ez
                                    if wall_impulse is not None:
                                        _add_vector(wall_impulse, j, -dq, ex, ey, ez)
                                continue
                        a = math.exp(-2.0 * gamma * wc * wc * dt)
                        h = 0.5 * (q * (a - 1.0) + math.sqrt(2.0 * kT * (1.0 - a * a)) * xi)
                        vix += h * ex
                        viy += h * ey
                        viz += h * ez
                        _add_vector(vel, j, -h, ex, ey, ez)
                        if virial is not None:
                            # the impulse h e over dt is a pair force; r_ij (x) F_ij, half to each
                            g = 0.5 * h / dt * r
                            _add_outer(virial, i, 6, g, ex, ey, ez)
                            _add_outer(virial, j, 6, g, ex, ey, ez)
                    vel[i, 0] = vix
                    vel[i, 1] = viy
                    vel[i, 2] = viz


def ou_sweep(nl, pos, vel, tag, r_c, gamma, kT, dt, key, step, virial=None, solid_from=None, wall_impulse=None):
    """One Shardlow sweep: every pair's dissipative+random update over dt, in turn.

    The pair updates are applied one after another (each sees the velocities the previous
    ones left), in the order of the neighbour list nl: colour by colour, the blocks of a
    colour in parallel (touching disjoint particles), each block's rows in order.  The
    result does not depend on the thread count.  Conserves momentum pair by pair.

    solid_from : index of the first wall particle (walls are stored after the fluid), or
        None without solids; wall_impulse [n, 3] (or None) accumulates the impulse each
        wall particle takes from the fluid in this sweep.
    """
    _on_list(_sweep_rows, nl, pos, vel, tag, nl.box, nl.half, r_c, gamma, kT, dt, key, step, virial, solid_from,
             wall_impulse)
