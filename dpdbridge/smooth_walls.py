"""Smooth walls: each solid a uniform continuum of number density rho_w acting on every
fluid particle through the MDPD law integrated over the solid's volume (an ideal solid:
flat, homogeneous, without contact-angle hysteresis).

With the kernel integrals over a solid box (`dpdbridge.wallfield.box_integral`, shape s2)

    I_c(r) = int_box (1 - |R - r| / r_c)^2 dR,      I_d(r) = int_box (1 - |R - r| / r_d)^2 dR,

a fluid particle i at r_i has, from each solid (Warren kernel, potential of the A term
phi_c = (r_c / 2) w_c^2, many-body energy psi(rho) = (pi B r_d^4 / 30) rho^2):

* the wall's density rho_w(r_i) = rho_w 15 / (2 pi r_d^3) I_d(r_i), added to its local
  density rho_i inside psi (so the fluid's own many-body force sees the wall too);
* the attraction energy sum_regions A_r rho_w (r_c / 2) I_c^r(r_i) (a chemically confined
  pad is the plate at A_of plus the pad region at A_pad - A_of);
* the linear term of the wall points' own many-body energy, psi'(rho_s) rho_w(r_i) =
  (B r_d / 2) rho_s rho_w I_d(r_i), their density held at the continuum's rho_s = rho_w.

The total energy U = sum_pairs A phi_c + sum_i psi(rho_i) + sum_i E_wall(r_i) then gives
the wall force on i

    F_i = - sum_r A_r rho_w (r_c / 2) grad I_c^r - (B r_d / 2)(rho_i + rho_s) rho_w grad I_d,

the MDPD pair force A w_c + B (rho_i + rho_s) w_d integrated over the solid.  With the
Lucy density kernel rho_w(r) uses the Lucy shape and the force keeps w_d, as the pair
force does (then there is no energy, as in LAMMPS).  The solid takes -F_i (Newton's third
law between fluid and solid).

Wall friction (walls.friction = gamma_w > 0): a Langevin force in the solid's frame,
weighted by rho_w I_c(r_i), integrated exactly over each step as an Ornstein-Uhlenbeck
update of v_i - V (like the Shardlow sweep's pairs) with counter-based random numbers
keyed by the particle and the solid; the momentum it takes goes to the solid, reported
apart from the conservative force.  Reflection at the faces is specular (a flat face
exerts no tangential force).
"""

import math

import numpy as np
from numba import njit, prange

from . import wallfield
from .rng import pair_xi
from .solids import SolidForces, Walls

# the pair keys of the friction's random numbers: (particle tag, WALL_TAG + 3 s + axis)
WALL_TAG = 1 << 31


@njit(cache=True, inline="always")
def _near_image(p, lo, hi, L, periodic, spans):
    """p in the periodic image nearest the middle of [lo, hi) along a bounded axis."""
    if spans or not periodic:
        return p
    c = 0.5 * (lo + hi)
    d = p - c
    d -= L * math.floor(d / L + 0.5)
    return c + d


@njit(cache=True, inline="always")
def _within(p0, p1, p2, lo, hi, spans, k, s):
    """Whether (p0, p1, p2) lies within s of box k (lo, hi, spans [nb, 3]): else its box
    integrals are zero, and the caller skips them."""
    return ((spans[k, 0] or (lo[k, 0] - s < p0 < hi[k, 0] + s))
            and (spans[k, 1] or (lo[k, 1] - s < p1 < hi[k, 1] + s))
            and (spans[k, 2] or (lo[k, 2] - s < p2 < hi[k, 2] + s)))


@njit(cache=True, parallel=True)
def fields(pos, n, box, periodic, s_lo, s_hi, s_spans, r_lo, r_hi, r_spans, r_amp, r_solid, rho_w, r_c, r_d,
           tab_c, tab_d, tab_rho, rho_norm, rho, gc, gd, weight, energy, B, rho_s):
    """The smooth walls' fields at the fluid particles 0..n-1.

    Adds each solid's density rho_w(r_i) to rho [n] (rho_norm: the kernel's normalisation,
    the density shape's tables tab_rho); writes gc [n, ns, 3] = sum_r A_r rho_w (r_c/2)
    grad I_c^r and gd [n, ns, 3] = rho_w grad I_d per solid; weight [n, ns] = rho_w I_c
    (the friction's weight) or None; energy [n] the wall energy E_wall(r_i) or None.
    Solids: s_lo, s_hi [ns, 3], s_spans [ns, 3]; attraction regions: r_lo, r_hi, r_spans,
    amplitudes r_amp [nr], the solid each belongs to r_solid [nr].
    """
    ns = s_lo.shape[0]
    nr = r_lo.shape[0]
    half_c = 0.5 * r_c
    # the tables as arrays, not tuples, inside the loop (see wallfield.box_integral_xyz)
    c_par, c_bi, c_tri = tab_c
    d_par, d_bi, d_tri = tab_d
    if tab_rho is None:
        q_par, q_bi, q_tri = tab_d
    else:
        q_par, q_bi, q_tri = tab_rho
    for i in prange(n):
        e = 0.0
        for s in range(ns):
            p0 = _near_image(pos[i, 0], s_lo[s, 0], s_hi[s, 0], box[0], periodic[0], s_spans[s, 0])
            p1 = _near_image(pos[i, 1], s_lo[s, 1], s_hi[s, 1], box[1], periodic[1], s_spans[s, 1])
            p2 = _near_image(pos[i, 2], s_lo[s, 2], s_hi[s, 2], box[2], periodic[2], s_spans[s, 2])
            gc[i, s, 0] = 0.0
            gc[i, s, 1] = 0.0
            gc[i, s, 2] = 0.0
            if weight is not None:
                weight[i, s] = 0.0
            if not _within(p0, p1, p2, s_lo, s_hi, s_spans, s, r_d):
                gd[i, s, 0] = 0.0
                gd[i, s, 1] = 0.0
                gd[i, s, 2] = 0.0
                continue
            idd, gx, gy, gz = wallfield.box_integral_xyz(
                d_par, d_bi, d_tri, p0, p1, p2, s_lo[s, 0], s_lo[s, 1], s_lo[s, 2], s_hi[s, 0], s_hi[s, 1], s_hi[s, 2],
                s_spans[s, 0], s_spans[s, 1], s_spans[s, 2], r_d)
            gd[i, s, 0] = rho_w * gx
            gd[i, s, 1] = rho_w * gy
            gd[i, s, 2] = rho_w * gz
            if idd == 0.0:
                continue
            if tab_rho is None:
                rho[i] += rho_norm * rho_w * idd
            else:
                irho, _, _, _ = wallfield.box_integral_xyz(
                    q_par, q_bi, q_tri, p0, p1, p2, s_lo[s, 0], s_lo[s, 1], s_lo[s, 2], s_hi[s, 0], s_hi[s, 1], s_hi[s, 2],
                    s_spans[s, 0], s_spans[s, 1], s_spans[s, 2], r_d)
                rho[i] += rho_norm * rho_w * irho
            e += 0.5 * B * r_d * rho_s * rho_w * idd
        for k in range(nr):
            s = r_solid[k]
            p0 = _near_image(pos[i, 0], r_lo[k, 0], r_hi[k, 0], box[0], periodic[0], r_spans[k, 0])
            p1 = _near_image(pos[i, 1], r_lo[k, 1], r_hi[k, 1], box[1], periodic[1], r_spans[k, 1])
            p2 = _near_image(pos[i, 2], r_lo[k, 2], r_hi[k, 2], box[2], periodic[2], r_spans[k, 2])
            if not _within(p0, p1, p2, r_lo, r_hi, r_spans, k, r_c):
                continue
            ic, gx, gy, gz = wallfield.box_integral_xyz(
                c_par, c_bi, c_tri, p0, p1, p2, r_lo[k, 0], r_lo[k, 1], r_lo[k, 2], r_hi[k, 0], r_hi[k, 1], r_hi[k, 2],
                r_spans[k, 0], r_spans[k, 1], r_spans[k, 2], r_c)
            if ic == 0.0:
                continue
            a = r_amp[k] * rho_w * half_c
            gc[i, s, 0] += a * gx
            gc[i, s, 1] += a * gy
            gc[i, s, 2] += a * gz
            if weight is not None:
                weight[i, s] += rho_w * ic
            e += a * ic
        if energy is not None:
            energy[i] = e


@njit(cache=True, parallel=True)
def add_field_forces(force, n, rho, gc, gd, b_half, rho_s):
    """force[i] += -sum_s [gc[i, s] + b_half (rho_i + rho_s) gd[i, s]], b_half = B r_d / 2
    (no many-body part with rho None: plain DPD)."""
    ns = gc.shape[1]
    for i in prange(n):
        m = 0.0 if rho is None else b_half * (rho[i] + rho_s)
        for s in range(ns):
            force[i, 0] -= gc[i, s, 0] + m * gd[i, s, 0]
            force[i, 1] -= gc[i, s, 1] + m * gd[i, s, 1]
            force[i, 2] -= gc[i, s, 2] + m * gd[i, s, 2]


@njit(cache=True, parallel=True)
def friction(vel, tag, n, weight, svel, gamma_w, kT, dt, key, step, impulse):
    """The wall friction over dt, exactly: for each solid s with weight w = weight[i, s] > 0,
    v_i - V_s relaxes at rate gamma_w w to a stationary variance kT per axis (unit mass):
    dv = (v - V)(a - 1) + sqrt(kT (1 - a^2)) xi, a = exp(-gamma_w w dt).  impulse
    [n, ns, 3] (or None) receives the momentum each solid takes, -dv."""
    ns = weight.shape[1]
    for i in prange(n):
        for s in range(ns):
            w = weight[i, s]
            if w <= 0.0:
                continue
            a = math.exp(-gamma_w * w * dt)
            amp = math.sqrt(kT * (1.0 - a * a))
            for d in range(3):
                xi = pair_xi(key, step, tag[i], WALL_TAG + 3 * s + d)
                dv = (vel[i, d] - svel[s, d]) * (a - 1.0) + amp * xi
                vel[i, d] += dv
                if impulse is not None:
                    impulse[i, s, d] = -dv


@njit(cache=True)
def expected_friction(vel, n, weight, svel, gamma_w, dt, out):
    """Adds to out [ns, 3] the momentum each solid takes from the friction over dt on
    average, given the velocities before it (`friction`'s update without its random part,
    whose mean is 0): sum_i (v_i - V_s)(1 - exp(-gamma_w w dt))."""
    ns = weight.shape[1]
    for i in range(n):
        for s in range(ns):
            w = weight[i, s]
            if w <= 0.0:
                continue
            b = 1.0 - math.exp(-gamma_w * w * dt)
            for d in range(3):
                out[s, d] += (vel[i, d] - svel[s, d]) * b


def attraction_regions(body, spec, solid_A):
    """[(lo, hi, spans, A)] of a solid's attraction field: the whole solid at its species'
    A_sw, or for a chemically confined plate the plate at A_of plus the pad region at
    A_pad - A_of (spec as geometry.solid_bodies gives it)."""
    if isinstance(spec, str):
        return [(body.lo, body.hi, body.spans, solid_A[spec])]
    pad, around, (x0, x1, (y0, y1)) = spec
    lo = np.array([x0, y0, body.lo[2]])
    hi = np.array([x1, y1, body.hi[2]])
    spans = np.array([False, bool(body.spans[1] and (y0, y1) == (0.0, body.hi[1])), False])
    return [(body.lo, body.hi, body.spans, solid_A[around]), (lo, hi, spans, solid_A[pad] - solid_A[around])]


class SmoothWalls(Walls):
    """The solids of a run as smooth walls (see the module docstring): no wall particles;
    specular reflection; fields and forces computed for the fluid particles each step.

    bodies : [(geometry.Solid, species spec)] as geometry.solid_bodies gives them
    solid_A : {wall species: A_sw}; density, friction: walls.density, walls.friction
    """

    specular = True

    def __init__(self, bodies, n_fluid, box, periodic, fluid, solid_A, density, friction):
        super().__init__([b for b, _ in bodies], n_fluid, box, periodic)
        self.rho_w = float(density)
        self.rho_s = self.rho_w    # a continuum's own local density
        self.gamma_w = float(friction)
        self.fluid = fluid
        regions = [(s,) + r for s, (b, spec) in enumerate(bodies) for r in attraction_regions(b, spec, solid_A)]
        self.r_solid = np.array([r[0] for r in regions], dtype=np.int64)
        self.r_base_lo = np.array([r[1] for r in regions], dtype=np.float64).reshape(-1, 3)
        self.r_base_hi = np.array([r[2] for r in regions], dtype=np.float64).reshape(-1, 3)
        self.r_spans = np.array([r[3] for r in regions], dtype=np.bool_).reshape(-1, 3)
        self.r_amp = np.array([r[4] for r in regions], dtype=np.float64)
        self.r_lo, self.r_hi = self.r_base_lo.copy(), self.r_base_hi.copy()
        self.s_spans = np.array([b.spans for b, _ in bodies], dtype=np.bool_).reshape(-1, 3)
        self.tab_c = wallfield.tables("s2")
        if fluid.kernel == "warren":
            self.tab_rho, self.rho_norm = None, 15.0 / (2.0 * math.pi * fluid.r_d ** 3)
        else:
            self.tab_rho, self.rho_norm = wallfield.tables("lucy"), 105.0 / (16.0 * math.pi * fluid.r_d ** 3)
        self.b_half = 0.5 * fluid.B * fluid.r_d
        self.gc = self.gd = self.weight = None
        self.friction_impulse = None    # [n, ns, 3] on a sampling step, else None
        # the friction's mean momentum to each solid since the last sample [ns, 3] and its
        # steps (None: not kept; track_friction_mean)
        self.friction_mean = None
        self.friction_mean_steps = 0

    def track_friction_mean(self):
        """Keep the friction's expected momentum to each solid at every step, for the
        forces without the friction's random part (`forces`: nonrandom)."""
        if self.gamma_w > 0:
            self.friction_mean = np.zeros((len(self.solids), 3))

    def new_window(self):
        super().new_window()
        if self.friction_mean is not None:
            self.friction_mean[:] = 0.0
            self.friction_mean_steps = 0

    def describe(self):
        names = ", ".join(s.name for s in self.solids)
        out = [f"solids: {names}; smooth walls (a continuum of density {self.rho_w:g}: field forces, the wall's "
               "density in the many-body term; specular reflection at their faces)"]
        if self.gamma_w > 0:
            out.append(f"wall friction gamma_w = {self.gamma_w:g} (Langevin in the solid's frame, exact update)")
        if self.drive is not None:
            out.append(self.drive.describe())
        return out

    def place(self, s, offset):
        super().place(s, offset)
        mine = self.r_solid == s
        self.r_lo[mine] = self.r_base_lo[mine] + offset
        self.r_hi[mine] = self.r_base_hi[mine] + offset

    def _fields(self, st, rho, energy=None):
        n, ns = self.n_fluid, len(self.solids)
        if self.gc is None or self.gc.shape[0] != n:
            self.gc = np.empty((n, ns, 3))
            self.gd = np.empty((n, ns, 3))
            self.weight = np.empty((n, ns)) if self.gamma_w > 0 else None
        f = self.fluid
        fields(st.pos, n, self.box, self.periodic, self.lo, self.hi, self.s_spans, self.r_lo, self.r_hi, self.r_spans,
               self.r_amp, self.r_solid, self.rho_w, f.r_c, f.r_d, self.tab_c, self.tab_c, self.tab_rho,
               self.rho_norm, rho, self.gc, self.gd, self.weight, energy, f.B, self.rho_s)

    def add_density(self, st, rho):
        """The walls' density at each fluid particle, added to rho (None for plain DPD);
        the fields of the step are kept for add_forces."""
        self._fields(st, rho if rho is not None else np.zeros(st.n))

    def add_forces(self, st):
        add_field_forces(st.force, self.n_fluid, self._rho(st), self.gc, self.gd, self.b_half, self.rho_s)

    def _rho(self, st):
        return st.rho if self.fluid.many_body else None

    def energy(self, st):
        """sum_i E_wall(r_i): the attraction and the wall points' linear many-body term
        (the fluid's many-body term with the wall's density is in the fluid's energy)."""
        e = np.empty(self.n_fluid)
        self._fields(st, np.zeros(st.n), e)
        return float(e.sum())

    def record_impulses(self, on, st):
        # a released pad takes its friction's impulses every step
        on = on or self.pad_body is not None
        self.friction_impulse = np.zeros((self.n_fluid, len(self.solids), 3)) if on and self.gamma_w > 0 else None

    def exchange(self, st, dt, key):
        """The wall friction over the step (nothing without friction); a released pad
        takes its impulses."""
        if self.gamma_w > 0 and self.weight is not None:
            if self.friction_mean is not None:
                expected_friction(st.vel, self.n_fluid, self.weight, self.svel, self.gamma_w, dt, self.friction_mean)
                self.friction_mean_steps += 1
            friction(st.vel, st.tag, self.n_fluid, self.weight, self.svel, self.gamma_w, self.fluid.kT, dt, key,
                     st.step, self.friction_impulse)
            body = self.pad_body
            if body:
                body.take(self.friction_impulse[:, body.s].sum(axis=0), st.step, thermal=True)

    def _on_solids(self, st):
        """[ns, 3]: the field force of the fluid on each solid, minus the walls' field
        forces on the fluid (Newton's third law)."""
        rho = self._rho(st)
        m = 0.0 if rho is None else self.b_half * (rho[:self.n_fluid] + self.rho_s)[:, None, None]
        return (self.gc + m * self.gd).sum(axis=0)

    def pad_force(self, st, nl, ff, integrator, s):
        """(conservative [3], thermostat [3]) force of the fluid on solid s now: the field
        forces (the friction is an impulse of its own, `exchange`)."""
        return self._on_solids(st)[s], np.zeros(3)

    def forces(self, st, nl, ff, integrator):
        """{name: SolidForces(full, conservative, nonrandom)}: the force of the fluid on
        each solid on this (sampling) step: minus the field forces on the fluid at this
        step's positions, plus the mean reflection momentum per unit time since the last
        sample (the conservative force), plus the friction's impulse over dt (full); and,
        where `track_friction_mean` was called, the conservative force plus the friction's
        expected momentum per unit time since the last sample (nonrandom: the full force's
        mean, without the friction's random kicks, which dominate its noise)."""
        on_solids = self._on_solids(st)
        dt = integrator.dt
        refl = self._reflection_forces(dt)
        mean = None
        if self.friction_mean is not None:
            mean = self.friction_mean / (max(self.friction_mean_steps, 1) * dt)
            self.friction_mean = np.zeros_like(self.friction_mean)
            self.friction_mean_steps = 0
        out = {}
        for s, sol in enumerate(self.solids):
            cons = on_solids[s] + refl[s]
            full = cons
            if self.friction_impulse is not None:
                full = cons + self.friction_impulse[:, s].sum(axis=0) / dt
            out[sol.name] = SolidForces(full, cons, None if mean is None else cons + mean[s])
        return out
