"""Time integrators.

``shardlow`` (the default): velocity Verlet for the conservative forces, preceded each
step by a Shardlow sweep (Shardlow, SIAM J. Sci. Comput. 24, 1267, 2003) in which every
pair's dissipative and random force is integrated exactly over dt, pair after pair.  The
thermostat part then has no time-step error of its own, which keeps the kinetic
temperature at kT far better than the Groot-Warren scheme at the same dt.

``mvv``: Groot & Warren's modified velocity Verlet (J. Chem. Phys. 107, 4423, 1997) with
their lambda, in the form of LAMMPS' ``fix mvv/dpd``: the dissipative force is evaluated
with a predicted velocity v + lambda dt F/m.  Kept for parity with LAMMPS.

With gamma = 0 both reduce to plain velocity Verlet (NVE) and draw no random numbers.
All masses are 1.
"""

import math

import numpy as np
from numba import njit, prange

from . import kernels


@njit(cache=True, inline="always")
def _wrap(x, L, periodic):
    """x folded into [0, L) along a periodic axis."""
    if periodic:
        x -= L * math.floor(x / L)
        if x >= L:  # round-off of a tiny negative x
            x -= L
    return x


@njit(cache=True, parallel=True)
def _kick_drift(pos, vel, force, dt, box, periodic, n):
    """v += dt/2 F; x += dt v; wrap x into the box along periodic axes; particles 0..n-1
    (the fluid: wall particles, stored after it, are never integrated)."""
    h = 0.5 * dt
    for i in prange(n):
        for d in range(3):
            vel[i, d] += h * force[i, d]
            pos[i, d] = _wrap(pos[i, d] + dt * vel[i, d], box[d], periodic[d])


@njit(cache=True, parallel=True)
def _kick(vel, force, h, n):
    for i in prange(n):
        for d in range(3):
            vel[i, d] += h * force[i, d]


@njit(cache=True, parallel=True)
def _mvv_drift(pos, vel, force, vpred, dt, lam, box, periodic, n):
    """LAMMPS fix mvv/dpd initial_integrate: v <- v + dt/2 F, x <- x + dt v,
    predicted v~ = v_old + lambda dt F (written into vpred), for particles 0..n-1; wall
    particles beyond keep their velocity (vpred = vel)."""
    h = 0.5 * dt
    for i in prange(pos.shape[0]):
        if i >= n:
            for d in range(3):
                vpred[i, d] = vel[i, d]
            continue
        for d in range(3):
            vpred[i, d] = vel[i, d] + lam * dt * force[i, d]
            vel[i, d] += h * force[i, d]
            pos[i, d] = _wrap(pos[i, d] + dt * vel[i, d], box[d], periodic[d])


class Shardlow:
    name = "shardlow"

    def __init__(self, ff, dt):
        self.ff = ff
        self.dt = float(dt)

    def describe(self):
        if self.ff.fluid.thermostat:
            return [f"thermostat: Shardlow sweep, exact pair Ornstein-Uhlenbeck update (gamma={self.ff.fluid.gamma:g})",
                    "integrator: velocity Verlet (conservative forces)"]
        return ["integrator: velocity Verlet, NVE (gamma = 0: no thermostat)"]

    def step(self, st, nl, virial=None):
        """One step; returns the number of fluid particles left inside a solid (0)."""
        ff, f, dt, walls = self.ff, self.ff.fluid, self.dt, self.ff.walls
        n = st.n if walls is None else walls.n_fluid
        if f.thermostat:
            # pairs are taken from the list valid at the current positions
            if walls is None or walls.solid_from is None:
                kernels.ou_sweep(nl, st.pos, st.vel, st.tag, f.r_c, f.gamma, f.kT, dt, ff.key, st.step, virial)
            else:
                kernels.ou_sweep(nl, st.pos, st.vel, st.tag, f.r_c, f.gamma, f.kT, dt, ff.key, st.step, virial,
                                 walls.solid_from, walls.impulse)
        if walls is not None:
            walls.before_drift(st, dt, ff.key)
        _kick_drift(st.pos, st.vel, st.force, dt, ff.box, ff.periodic, n)
        stuck = 0 if walls is None else walls.after_drift(st, dt)
        st.step += 1
        nl.update(st.pos)
        ff.compute(st, nl, virial=virial)
        if walls is not None:
            walls.after_forces(st, nl, ff, self)
        _kick(st.vel, st.force, 0.5 * dt, n)
        return stuck

    def initial_forces(self, st, nl):
        self.ff.compute(st, nl)

    def pair_thermostat(self, st):
        """(thermo, velocity) of the thermostat's pair forces as kernels.pair_pass takes
        them: none here (the sweep integrates them), and the velocities."""
        return None, st.vel


class ModifiedVelocityVerlet:
    name = "mvv"

    def __init__(self, ff, dt, lam=0.5):
        self.ff = ff
        self.dt = float(dt)
        self.lam = float(lam)
        self._vpred = None
        f = ff.fluid
        self.thermo = np.array([f.gamma, f.sigma, 1.0 / math.sqrt(dt)]) if f.thermostat else None

    def describe(self):
        if self.thermo is not None:
            return [f"thermostat: DPD dissipative + random pair forces (gamma={self.ff.fluid.gamma:g})",
                    f"integrator: Groot-Warren modified velocity Verlet, lambda={self.lam:g}"]
        return ["integrator: velocity Verlet, NVE (gamma = 0: no thermostat)"]

    def step(self, st, nl, virial=None):
        ff, dt = self.ff, self.dt
        if self._vpred is None or self._vpred.shape != st.vel.shape:
            self._vpred = np.empty_like(st.vel)
        walls = ff.walls
        n = st.n if walls is None else walls.n_fluid
        if walls is not None:
            walls.before_drift(st, dt, ff.key)
        _mvv_drift(st.pos, st.vel, st.force, self._vpred, dt, self.lam, ff.box, ff.periodic, n)
        stuck = 0 if walls is None else walls.after_drift(st, dt)
        st.step += 1
        nl.update(st.pos)
        ff.compute(st, nl, vel_dissipative=self._vpred, thermo=self.thermo, virial=virial)
        if walls is not None:
            walls.after_forces(st, nl, ff, self)
        _kick(st.vel, st.force, 0.5 * dt, n)
        return stuck

    def initial_forces(self, st, nl):
        ff = self.ff
        ff.compute(st, nl, thermo=self.thermo)

    def pair_thermostat(self, st):
        """(thermo, velocity) of the thermostat's pair forces as kernels.pair_pass takes
        them: [gamma, sigma, 1/sqrt(dt)] and the predicted velocities of the last step."""
        if self.thermo is None or self._vpred is None:
            return self.thermo, st.vel
        return self.thermo, self._vpred


def make_integrator(name, ff, dt, lam=0.5):
    if name == "shardlow":
        return Shardlow(ff, dt)
    if name == "mvv":
        return ModifiedVelocityVerlet(ff, dt, lam)
    raise ValueError(f"unknown integrator {name!r}")
