"""Solid walls: what every wall model shares (the solids' boxes, their motion, the
reflection at their faces, the momentum they take), and the particle-wall model.

A solid is an axis-aligned box (a half-space is a box that spans the periodic box along
two axes).  A fluid particle that ends a drift inside a solid is reflected back across
the nearest face of that solid: with bounce-back (particle walls: v -> 2 V - v, a rough
face) or specular (smooth walls: only the normal component, v_n -> 2 V_n - v_n, so a flat
face exerts no tangential force), V the solid's velocity; the momentum it gives the solid
counts in the solid's force.  `Walls.place` moves a solid (the driven top pad).

Particle walls (`ParticleWalls`): each solid is filled with wall particles cut from an
equilibrated, periodic liquid sample at the liquid's density, then frozen
(`dpdbridge.wall_particles`).  Wall particles are stored after the fluid particles
(indices solid_from..n-1), are never integrated, are never paired with each other (the
neighbour list leaves such pairs out) and count in the fluid's local density with the
same kernel; the part of their own density that comes from other wall particles does not
change (solids are rigid and never come within r_d of each other) and is computed once.
A moving solid carries its velocity V in its wall particles, so the dissipative force
and the thermostat see it.  Smooth walls: `dpdbridge.smooth_walls`.

A scene without solids builds no Walls object and runs none of this code.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from . import kernels


@njit(cache=True, inline="always")
def _inside(pos, i, lo, hi, faces, s):
    """Whether point i lies in solid s (axes without faces, which it spans, always count)."""
    for d in range(3):
        if (faces[s, 2 * d] or faces[s, 2 * d + 1]) and not (lo[s, d] <= pos[i, d] < hi[s, d]):
            return False
    return True


@njit(cache=True)
def _reflect(pos, vel, n_fluid, lo, hi, faces, svel, box, periodic, momentum, specular, force, dt):
    """Reflect every fluid particle inside a solid across its nearest face (bounce-back,
    or specular: the normal velocity only); returns how many are still inside one
    afterwards (0 unless a particle jumped deep into a solid or into a corner).

    lo, hi [ns, 3]; faces [ns, 6] (True where the face lo_d / hi_d is a real surface);
    svel [ns, 3] solid velocities; momentum [ns, 3] accumulates what the solids receive.

    A specular reflection also corrects the normal velocity for the force during the
    step, force [n, 3] (unit masses, the force of the step's first half-kick): velocity
    Verlet's half-kicks, flipped with the velocity, would otherwise cancel, where over the
    step the force acts for t* before the hit and dt - t* after it; the difference,
    F (dt - 2 t*), is a zero-mean error of O(F dt) at every hit whose sum makes the energy
    wander as dt, not dt^2.  t* is when the step's straight drift crossed the face.
    """
    ns = lo.shape[0]
    stuck = 0
    for i in range(n_fluid):
        for s in range(ns):
            if not _inside(pos, i, lo, hi, faces, s):
                continue
            best = np.inf
            bd = -1
            side = 0
            for d in range(3):
                if faces[s, 2 * d] and pos[i, d] - lo[s, d] < best:
                    best = pos[i, d] - lo[s, d]
                    bd = d
                    side = 0
                if faces[s, 2 * d + 1] and hi[s, d] - pos[i, d] < best:
                    best = hi[s, d] - pos[i, d]
                    bd = d
                    side = 1
            face = lo[s, bd] if side == 0 else hi[s, bd]
            x = 2.0 * face - pos[i, bd]
            if side == 1:
                x = max(x, face)  # exactly on the face counts as outside [lo, hi)
            if periodic[bd]:
                x -= box[bd] * np.floor(x / box[bd])
                if x >= box[bd]:
                    x -= box[bd]
            if specular:
                # the drift went from pos - vel dt, outside, to the face at t*, then inside
                depth = best if side == 0 else -best
                rel = vel[i, bd] - svel[s, bd]
                t_hit = dt - depth / rel if rel != 0.0 else 0.5 * dt
                v_new = 2.0 * svel[s, bd] - vel[i, bd] + force[i, bd] * (dt - 2.0 * min(max(t_hit, 0.0), dt))
                momentum[s, bd] += vel[i, bd] - v_new
                vel[i, bd] = v_new
            else:
                for d in range(3):
                    v_new = 2.0 * svel[s, d] - vel[i, d]
                    momentum[s, d] += vel[i, d] - v_new
                    vel[i, d] = v_new
            pos[i, bd] = x
    for i in range(n_fluid):
        for s in range(ns):
            if _inside(pos, i, lo, hi, faces, s):
                stuck += 1
    return stuck


class SolidForces(NamedTuple):
    """The force of the fluid on one solid on a sampling step: full, conservative, and the
    full force without the wall friction's random part (smooth walls that keep it, else
    None)."""

    full: np.ndarray
    conservative: np.ndarray
    nonrandom: np.ndarray | None = None


class Walls:
    """The solids of a run and what every wall model does with them each step.

    solids : list of geometry.Solid; their wall particles (if the model has any) are
    stored after the n_fluid fluid particles
    """

    specular = False
    solid_from = None       # the index of the first wall particle, for models that have them

    def __init__(self, solids, n_fluid, box, periodic):
        self.solids = solids
        self.n_fluid = int(n_fluid)
        self.box = np.asarray(box, dtype=np.float64)
        self.periodic = np.asarray(periodic, dtype=np.bool_)
        ns = len(solids)
        self.faces = np.zeros((ns, 6), dtype=np.bool_)
        for s, sol in enumerate(solids):
            for d in range(3):
                self.faces[s, 2 * d] = self.faces[s, 2 * d + 1] = not sol.spans[d]
        self.momentum = np.zeros((ns, 3))   # reflection momentum since the last sample
        self.momentum_steps = 0
        self.drive = None                   # a driven solid's motion (shear.PadDrive), or None
        self.base_lo = np.array([s.lo for s in solids], dtype=np.float64).reshape(-1, 3)
        self.base_hi = np.array([s.hi for s in solids], dtype=np.float64).reshape(-1, 3)
        self.lo, self.hi = self.base_lo.copy(), self.base_hi.copy()
        self.svel = np.array([s.velocity for s in solids], dtype=np.float64).reshape(-1, 3)

    @property
    def pad_body(self):
        """The released pad (shear.PadBody) the fluid pushes, or None."""
        return self.drive if self.drive is not None and self.drive.body else None

    def after_drift(self, st, dt):
        """Move driven solids over the step just drifted, then reflect the fluid; a
        released pad takes the momentum of its reflections."""
        body = self.pad_body
        if self.drive is not None:
            self.drive.move(self, st, dt)
        before = self.momentum[body.s].copy() if body else None
        stuck = _reflect(st.pos, st.vel, self.n_fluid, self.lo, self.hi, self.faces, self.svel, self.box,
                         self.periodic, self.momentum, self.specular, st.force, dt)
        self.momentum_steps += 1
        if body:
            body.take(self.momentum[body.s] - before, st.step)
        return stuck

    def new_window(self):
        """Drop the means a sample averages (the reflection momentum) kept since the last
        one: the next sample's window starts here (so a run resumed from any checkpoint
        does the same)."""
        self.momentum[:] = 0.0
        self.momentum_steps = 0

    def _reflection_forces(self, dt):
        """[ns, 3]: the mean reflection momentum per unit time each solid took since the
        last sample; starts the next sample's count."""
        refl = self.momentum / max(self.momentum_steps, 1) / dt
        self.momentum[:] = 0.0
        self.momentum_steps = 0
        return refl

    def before_drift(self, st, dt, key):
        """What the walls do to the fluid before the drift (a friction), then a released
        pad's first half-kick."""
        self.exchange(st, dt, key)
        if self.pad_body:
            self.pad_body.kick(st, dt)

    def after_forces(self, st, nl, ff, integrator):
        """After a force evaluation: a released pad's force and its second half-kick."""
        body = self.pad_body
        if body:
            self.measure_pad(st, nl, ff, integrator)
            body.kick(st, integrator.dt)
            self.set_velocity(body.s, st, body.v)   # what the next step's friction sees

    def measure_pad(self, st, nl, ff, integrator):
        """A released pad's force at the current positions (the start or resume of a run)."""
        self.drive.f, self.drive.f_thermal = self.pad_force(st, nl, ff, integrator, self.drive.s)

    def index(self, name):
        return [s.name for s in self.solids].index(name)

    def place(self, s, offset):
        """Put solid s at its position at u = 0 plus offset [3]."""
        self.lo[s] = self.base_lo[s] + offset
        self.hi[s] = self.base_hi[s] + offset
        self.solids[s].lo, self.solids[s].hi = self.lo[s].copy(), self.hi[s].copy()

    def set_velocity(self, s, st, v):
        sol = self.solids[s]
        sol.velocity = np.asarray(v, dtype=float)
        st.vel[sol.start:sol.stop] = sol.velocity
        self.svel[s] = sol.velocity

    def add_density(self, st, rho):
        """Add the walls' part of the fluid's local density to rho (the density pass)."""

    def add_forces(self, st):
        """Add the walls' forces that the pair forces do not hold to st.force."""

    def exchange(self, st, dt, key):
        """The momentum the walls exchange with the fluid before the drift, beyond the
        force: a smooth wall's friction; the thermostat sweep's impulses on a released
        pad's wall particles."""

    def record_impulses(self, on, st):
        """Keep (on) or not the impulses the solids take from the fluid's thermostat or
        friction over the coming step (a sampling step of their force)."""


class ParticleWalls(Walls):
    """Frozen wall particles (see the module docstring); rho_static [n_walls] is the
    wall-wall part of their local density, fixed."""

    def __init__(self, solids, n_fluid, box, periodic, rho_static):
        super().__init__(solids, n_fluid, box, periodic)
        self.solid_from = self.n_fluid
        self.rho_static = np.ascontiguousarray(rho_static)
        self.impulse = None                 # [n, 3] thermostat impulses on a sampling step

    def describe(self):
        names = ", ".join(f"{s.name} ({s.stop - s.start} wall particles)" for s in self.solids)
        out = [f"solids: {names}; frozen wall particles, bounce-back reflection at their surfaces"]
        if self.drive is not None:
            out.append(self.drive.describe())
        return out

    def add_density(self, st, rho):
        if rho is not None:  # the list has no wall-wall pairs: add their part
            rho[self.n_fluid:] += self.rho_static

    def record_impulses(self, on, st):
        # a released pad takes its thermostat impulses every step
        on = on or self.pad_body is not None
        self.impulse = np.zeros((st.n, 3)) if on else None

    def exchange(self, st, dt, key):
        body = self.pad_body
        if body and self.impulse is not None:
            sol = self.solids[body.s]
            body.take(self.impulse[sol.start:sol.stop].sum(axis=0), st.step, thermal=True)

    def pad_force(self, st, nl, ff, integrator, s):
        """(conservative [3], thermostat [3]): the pair forces of the fluid on solid s now
        (a pad body's: the conservative and, with MVV, the thermostat's pair forces on its
        wall particles)."""
        fc, ft = self._wall_pair_forces(st, nl, ff, integrator)
        sol = self.solids[s]
        a, b = sol.start - self.n_fluid, sol.stop - self.n_fluid
        return fc[a:b].sum(axis=0), ft[a:b].sum(axis=0)

    def _wall_pair_forces(self, st, nl, ff, integrator):
        f = ff.fluid
        nw = st.n - self.n_fluid
        fc = np.empty((nw, 3))
        ft = np.empty((nw, 3))
        thermo, vel = integrator.pair_thermostat(st)
        kernels.pair_pass(st.pos, vel, st.species, st.tag, nl, ff.box, ff.half, ff.A, f.r_c, st.rho, f.B, f.r_d,
                          thermo, ff.key, st.step, None, None, self.n_fluid, fc, ft)
        return fc, ft

    def forces(self, st, nl, ff, integrator):
        """{name: (full [3], conservative [3])}: the force of the fluid on each solid on
        this (sampling) step: pair forces (with the thermostat's pair forces as the
        integrator evaluates them), the thermostat's impulses over dt, and the mean
        reflection momentum per unit time since the last sample."""
        fc, ft = self._wall_pair_forces(st, nl, ff, integrator)
        dt = integrator.dt
        refl = self._reflection_forces(dt)
        out = {}
        for s, sol in enumerate(self.solids):
            a, b = sol.start - self.n_fluid, sol.stop - self.n_fluid
            cons = fc[a:b].sum(axis=0)
            full = cons + ft[a:b].sum(axis=0) + refl[s]
            if self.impulse is not None:
                full = full + self.impulse[sol.start:sol.stop].sum(axis=0) / dt
            out[sol.name] = SolidForces(full, cons)
        return out
