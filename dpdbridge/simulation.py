"""A run: the scene's terms assembled into a step, the loop, sampling and checkpoints."""

import math
import signal
import sys

import numba
import numpy as np
from numba import njit

from . import build, output, scene as scenes
from .forcefield import Fluid, ForceField, State
from .integrators import make_integrator
from .neighbours import NeighbourList
from .observables import make_observables


# Steps between re-sorts of the particles into cell order: diffusion (D ~ 0.1 r_c^2/tau)
# takes thousands of steps to scramble memory locality.
REORDER_EVERY = 500


# Health checks (Simulation.check_health): the temperature is checked only after this
# many steps (and after run.equilibration), since a fresh lattice heats as it melts; a
# local density above this multiple of the initial one is taken as a collapse (a liquid
# at rho = 6.05 reaches about 5 at most).
HEALTH_GRACE_STEPS = 100
MAX_DENSITY_FACTOR = 2.5


@njit(cache=True)
def _health(vel, force):
    """(all finite, max |v|^2, sum |v - v_cm|^2) in one pass."""
    n = vel.shape[0]
    finite = True
    vmax2 = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    sq = 0.0
    for i in range(n):
        v2 = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1] + vel[i, 2] * vel[i, 2]
        f2 = force[i, 0] * force[i, 0] + force[i, 1] * force[i, 1] + force[i, 2] * force[i, 2]
        if not (math.isfinite(v2) and math.isfinite(f2)):
            finite = False
        vmax2 = max(vmax2, v2)
        s0 += vel[i, 0]
        s1 += vel[i, 1]
        s2 += vel[i, 2]
        sq += v2
    return finite, vmax2, sq - (s0 * s0 + s1 * s1 + s2 * s2) / n


class RunError(RuntimeError):
    """A run that had to stop; what was finished is in the output."""


def fluid_from_scene(scene):
    fl = scene["fluid"]
    return Fluid(A=scenes.pair_matrix(fl), B=fl["B"], r_c=fl["r_c"], r_d=fl["r_d"], gamma=fl["gamma"],
                 kT=fl["kT"], kernel=fl["density_kernel"],
                 gravity=None if fl["gravity"] is None else np.asarray(fl["gravity"], dtype=float),
                 species=tuple(fl["species"]))


def set_threads(threads):
    n = numba.config.NUMBA_NUM_THREADS if threads == 0 else min(threads, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    return n


class Simulation:
    """Holds a run's state and the operators its scene calls for.

    >>> sim = Simulation(scenes.parse(open("inputs/bulk.toml").read()))
    >>> sim.advance(100)
    """

    def __init__(self, scene, state=None, list_reference=None):
        self.scene = scene
        self.fluid = fluid_from_scene(scene)
        run = scene["run"]
        self.box = np.asarray(scene["box"]["size"], dtype=np.float64)
        self.periodic = np.array([True, True, True])
        self.volume = float(np.prod(self.box))
        self.forcefield = ForceField(self.fluid, self.box, self.periodic, run["seed"])
        self.neighbours = NeighbourList(self.box, self.periodic, self.fluid.r_c, run["skin"],
                                        sweep=run["integrator"] == "shardlow" and self.fluid.thermostat)
        self.integrator = make_integrator(run["integrator"], self.forcefield, run["dt"], run["lambda"])
        self.observables = make_observables(scene)
        self.needs_virial = any(o.needs_virial for o in self.observables)
        if state is None:
            state = build.initial_state(scene, np.random.default_rng(run["seed"]))
            self.neighbours.update(state.pos)
            self.state = state
            self.integrator.initial_forces(state, self.neighbours)
        else:
            self.state = state
            if list_reference is not None:
                self.neighbours.build(list_reference)
            self.neighbours.update(state.pos)

    def effects(self):
        """What this run computes, in words (printed at start, stored in the output)."""
        eff = self.forcefield.effects() + self.integrator.describe()
        eff.append("observables: " + (", ".join(o.name for o in self.observables) or "none"))
        return eff

    def is_sampling_step(self, step):
        out = self.scene["output"]
        return step > self.scene["run"]["equilibration"] and step % out["every"] == 0

    def reorder(self):
        """Store the particles in cell order again (they diffuse away from it), and rebuild
        the neighbour list for the new indices.  Done at fixed steps, so that a resumed
        run does it where the straight run did."""
        st = self.state
        perm = self.neighbours.cell_order(st.pos)
        for name in ("pos", "vel", "force", "species", "tag"):
            setattr(st, name, np.ascontiguousarray(getattr(st, name)[perm]))
        self.neighbours.build(st.pos)

    def step(self):
        """Advance one step; return the observable values if this step is sampled, else None."""
        if self.state.step % REORDER_EVERY == 0 and self.state.step > 0:
            self.reorder()
        nxt = self.state.step + 1
        sampling = self.is_sampling_step(nxt) and self.observables
        virial = np.zeros((self.state.n, 12)) if sampling and self.needs_virial else None
        self.integrator.step(self.state, self.neighbours, virial)
        self.check_health()
        if sampling:
            return [o.sample(self, virial) for o in self.observables]
        return None

    def check_health(self):
        """Stop with a RunError, saying what happened and what to change, when the step
        just taken left non-finite numbers, moved a particle farther than the list skin,
        heated the liquid beyond the tolerance, or packed particles beyond physical bounds.
        A few passes over the arrays; the step itself costs hundreds of times more."""
        st, run = self.state, self.scene["run"]
        dt = run["dt"]
        finite, vmax2, v2sum = _health(st.vel, st.force)
        where = f"step {st.step}"
        if not finite:
            raise RunError(f"{where}: non-finite velocities or forces; the integration blew up: reduce run.dt "
                           f"(now {dt:g}) to {dt / 2:g} or less")
        disp = np.sqrt(vmax2) * dt
        if disp > run["skin"]:
            raise RunError(f"{where}: a particle moved {disp:.3g} in one step, more than the neighbour-list skin "
                           f"({run['skin']:g}): the integration is unstable; reduce run.dt (now {dt:g}) to "
                           f"{dt / 2:g} or less")
        f = self.fluid
        if f.thermostat and st.step > max(run["equilibration"], HEALTH_GRACE_STEPS):
            T = v2sum / (3 * st.n - 3)
            if abs(T / f.kT - 1.0) > run["temperature_tolerance"]:
                raise RunError(f"{where}: kinetic temperature {T:.4g} is more than {100 * run['temperature_tolerance']:g} % "
                               f"from kT = {f.kT:g} (run.temperature_tolerance): reduce run.dt (now {dt:g})")
        if st.rho is not None:
            bound = MAX_DENSITY_FACTOR * self.scene["geometry"]["density"]
            rmax = float(st.rho.max())
            if rmax > bound:
                raise RunError(f"{where}: local density {rmax:.3g}, beyond {MAX_DENSITY_FACTOR:g} x "
                               f"geometry.density = {bound:.3g}: particles are piling up; reduce run.dt "
                               f"(now {dt:g}) or check the scene's A and B")

    def advance(self, nsteps):
        for _ in range(nsteps):
            self.step()


def _interrupt_flag():  # a handler that only raises a flag, so a step is never cut in half
    flag = {"stop": False}

    def handler(signum, frame):
        flag["stop"] = True

    return flag, handler


def run(scene, path, total_steps, resume=False, quiet=False, log=print):
    """Run `scene` up to `total_steps`, writing `path`; with resume=True continue `path`.

    Returns the Simulation.  SIGINT and SIGTERM end the run after the current step, with a
    checkpoint.
    """
    from tqdm import tqdm

    threads = set_threads(scene["run"]["threads"])
    if resume:
        with output.open_run(path) as h5:
            step, pos, vel, force, species, tag, ref = output.read_last_frame(h5)
        state = State(pos=np.ascontiguousarray(pos), vel=np.ascontiguousarray(vel), species=species, tag=tag,
                      force=np.ascontiguousarray(force), step=step)
        sim = Simulation(scene, state, list_reference=ref)
        sim.interrupted = False
        if step >= total_steps:
            log(f"{path} is already at step {step} (>= {total_steps}): nothing to run; raise --steps to go on")
            return sim
        out = output.RunFile.reopen(path, sim.observables, scene["run"]["dt"], step)
        log(f"resuming {path} at step {step} of {total_steps}")
    else:
        sim = Simulation(scene)
        shapes = [o.shape(sim) for o in sim.observables]
        out = output.RunFile.create(path, scenes.dumps(scene), sim.effects(), scene["run"]["seed"],
                                    scene["run"]["integrator"], sim.state.n, sim.box, sim.observables, shapes,
                                    scene["run"]["dt"], sim.fluid.species)
        out.checkpoint(sim.state, sim.neighbours.ref)
    st = sim.state
    log(f"{st.n} particles, box {' x '.join(f'{x:g}' for x in sim.box)}, dt {scene['run']['dt']:g}, "
        f"{threads} thread(s); effects:")
    for e in sim.effects():
        log(f"  - {e}")
    every_ckpt = scene["output"]["checkpoint"]
    flag, handler = _interrupt_flag()
    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    bar = tqdm(total=total_steps, initial=st.step, unit="step", disable=quiet, file=sys.stderr,
               smoothing=0.1, mininterval=0.5, dynamic_ncols=True)
    try:
        while st.step < total_steps and not flag["stop"]:
            try:
                values = sim.step()
            except RunError:
                out.flush_observables()  # the samples of every finished step
                raise
            if values is not None:
                out.record(st.step, values)
            if st.step % every_ckpt == 0 or st.step == total_steps:
                out.checkpoint(st, sim.neighbours.ref)
            bar.update(1)
        if flag["stop"]:
            out.checkpoint(st, sim.neighbours.ref)
            log(f"interrupted at step {st.step}: checkpoint written; continue with --resume {path}")
    finally:
        bar.close()
        for sig, h in old.items():
            signal.signal(sig, h)
        out.close()
    sim.interrupted = flag["stop"]
    return sim
