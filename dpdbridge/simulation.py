"""A run: the scene's terms assembled into a step, the loop, sampling and checkpoints.

`Simulation` holds one run's state and the operators its scene calls for; `run` drives
one from its start (or its last checkpoint) to its end, writing the output.  Progress
bars and signal handling belong to the command that calls it (dpdbridge.commands.run).
"""

import json
import math

import numba
import numpy as np
from numba import njit

from . import build, derived as derivation, geometry, output, scene as scenes, shear
from .errors import RunError
from .cores import CoreShare
from .forcefield import ForceField, State
from .integrators import make_integrator
from .neighbours import NeighbourList
from .observables import SolidForce, make_observables
from .smooth_walls import SmoothWalls
from .solids import ParticleWalls
from .wall_particles import static_density


# Steps between re-sorts of the particles into cell order.  Diffusion scrambles memory
# locality steadily: a bulk liquid (dt = 0.01) stored in the order of 500 steps before
# ran 6 % slower than the same liquid freshly sorted, 2 % at 200 steps; a re-sort costs
# about one list build (two-thirds of a step).
REORDER_EVERY = 100


# Health checks (Simulation.check_health): the temperature is checked only after this
# many steps (and after run.equilibration), since a fresh lattice heats as it melts; a
# local density above this multiple of the initial one is taken as a collapse (a liquid
# at rho = 6.05 reaches about 5 at most).  A particle moving farther than MAX_STEP r_c in
# one step (a speed of 30 thermal units at dt = 0.01) is taken as an unstable
# integration: the time-step study (docs/accuracy.md) stops at dt = 0.04 on it.  This is a
# stability bound only: the neighbour list stays complete whatever the step's
# displacement, since it is checked after every drift.
HEALTH_GRACE_STEPS = 100
TEMPERATURE_WINDOW = 50
MAX_DENSITY_FACTOR = 2.5
MAX_STEP = 0.3
# A free gap outside (MIN_GAP r_c, MAX_GAP_FACTOR h) stops the run: the pads about to meet,
# or a pad that has left its bridge.
MIN_GAP = 1.0
MAX_GAP_FACTOR = 3.0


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


def set_threads(threads):
    n = numba.config.NUMBA_NUM_THREADS if threads == 0 else min(threads, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    return n


class Simulation:
    """Holds a run's state and the operators its scene calls for.

    >>> sim = Simulation(scenes.parse(open("inputs/bulk.toml").read()))
    >>> sim.advance(100)
    """

    def __init__(self, scene, derived=None, state=None, list_reference=None, layout=None, wall_density=None):
        """derived: the scene's derived values (dpdbridge.derived; resolved here when not
        given).  state, list_reference, layout (the solids' particle ranges,
        /parameters/solids) and wall_density (/parameters/wall_density: the wall-wall part
        of the wall particles' density, computed at the start; recomputing it from moved
        pads would round differently) continue a run; without state the initial state is
        built."""
        self.scene = scene
        self.derived = derivation.resolve(scene) if derived is None else derived
        self.fluid = build.forcefield_fluid(scene.fluid, self.derived)
        run = scene.run
        self.box = np.asarray(scene.box.size, dtype=np.float64)
        self.periodic = np.array([True, True, True])
        self.volume = float(np.prod(self.box))
        self.room = scenes.room(scene.fluid, run)
        bodies = geometry.solid_bodies(scene.geometry, scene.box, scene.shear, self.room)
        if state is None:
            state = build.initial_state(scene, bodies, self.fluid.species, np.random.default_rng(run.seed))
        else:
            for body, _ in bodies:
                body.start, body.stop = layout[body.name]
        self.walls = None
        self.n_fluid = state.n
        if bodies:
            self.n_fluid = bodies[0][0].start
            self.walls = self._make_walls(bodies, state, wall_density)
        self.forcefield = ForceField(self.fluid, self.box, self.periodic, run.seed, walls=self.walls)
        self.neighbours = NeighbourList(self.box, self.periodic, self.fluid.r_c, run.skin,
                                        solid_from=None if self.walls is None else self.walls.solid_from,
                                        r_inner=self.fluid.r_d if self.fluid.many_body else None)
        self.integrator = make_integrator(run.integrator, self.forcefield, run.dt, run.lambda_)
        self.observables = make_observables(scene.output, scene.box, [body.name for body, _ in bodies])
        self.protocol = shear.protocol_of(scene)
        self.stages = None
        if self.protocol is not None:
            self._setup_bridge(state)
        self.needs_virial = any(o.needs_virial for o in self.observables)
        self.needs_impulse = any(getattr(o, "needs_impulse", False) for o in self.observables)
        self.state = state
        if list_reference is None:
            self.neighbours.update(state.pos)
            self.integrator.initial_forces(state, self.neighbours)
        else:
            self.neighbours.build(list_reference)
            self.neighbours.update(state.pos)
            self.forcefield.density(state, self.neighbours)
        if self.walls is not None and self.walls.pad_body:
            self.walls.measure_pad(state, self.neighbours, self.forcefield, self.integrator)

    def _make_walls(self, bodies, state, wall_density):
        """The scene's wall model over its solids: smooth walls, or frozen wall particles
        (whose wall-wall density is computed here, or given by a resumed run)."""
        w = self.scene.walls
        solids = [body for body, _ in bodies]
        if w.model == "smooth":
            return SmoothWalls(bodies, self.n_fluid, self.box, self.periodic, self.fluid, self.derived.solid_A,
                               w.density, w.friction)
        if wall_density is None:
            wall_density = static_density(state.pos[self.n_fluid:], self.fluid, self.box, self.periodic,
                                          self.scene.run.skin)
        return ParticleWalls(solids, self.n_fluid, self.box, self.periodic, wall_density)

    def _setup_bridge(self, state):
        sc = self.scene
        sh = sc.shear
        self.bridge = g = geometry.bridge_geometry(sc.geometry, sc.box, sh, self.room)
        probe = shear.BridgeProbe(g, sc.box, sh, sc.output)
        self.stages = shear.Stages(self.protocol, probe, g, 0.5 * sc.geometry.density, sh.break_fraction,
                                   conservative=sc.walls.model == "smooth")
        if sh.mode == "released" or sh.gap == "free":
            pad = sc.pad
            width = sc.box.size[1] if g["pad"] == "strip" else g["L"]
            density = pad.density or (None if pad.mass else sc.geometry.density)
            mass = pad.mass or density * g["L"] * width * g["t"]
            load = pad.load if sh.mode == "released" else sh.load
            self.walls.drive = shear.PadBody(self.protocol, mass, load, pad.damping, sh.gap == "free",
                                             mass_z=pad.mass_z)
        elif sh.mode != "none":
            self.walls.drive = shear.PadDrive(self.protocol)
        if self.walls.drive is not None:
            self.walls.drive.attach(self.walls, state)
        series, summary = self.stages.observables()
        have = {o.name for o in self.observables}
        forces = [SolidForce(b, c) for b in ("top", "bottom") for c in (False, True)
                  if f"force_{b}" + ("_conservative" if c else "") not in have]
        # a pad that moves through the liquid (at constant velocity, or released): its drag
        # is in the wall friction's mean, which its random kicks bury in force_top
        if sh.mode in ("ramp", "released") and sc.walls.model == "smooth" and sc.walls.friction > 0:
            self.walls.track_friction_mean()
            forces.append(SolidForce("top", False, "nonrandom"))
        if self.walls.pad_body:
            summary = summary + [shear.PAD_STATE]
        self.observables = self.observables + series + forces + summary

    def pad_z(self):
        """The top pad's z offset now (0 unless the gap is free)."""
        d = self.walls.drive if self.walls is not None else None
        return 0.0 if d is None else d.z(self.state.step)

    def pad_u(self):
        """The top pad's x offset now."""
        d = self.walls.drive if self.walls is not None else None
        return 0.0 if d is None else d.u(self.state.step)

    def total_steps(self):
        return shear.total_steps(self.scene.run, self.protocol)

    def checkpoint_state(self):
        """{series: value} that a resume needs beyond the particles: a pad body's state."""
        body = None if self.walls is None else self.walls.pad_body
        return {} if body is None else {shear.PAD_STATE.name: body.state()}

    def bridge_parameters(self):
        """What the analysis needs to know about a bridge (stored as /parameters/bridge),
        the walls' angles and the liquid's surface tension from the derived record."""
        sc = self.scene
        g = self.bridge
        walls, cal = self.derived.walls, self.derived.calibration or {}
        chemical = g["confinement"] == "chemical"
        return {"L": g["L"], "h": g["h"], "width": sc.box.size[1] if g["pad"] == "strip" else None,
                "pad": g["pad"], "confinement": g["confinement"], "walls_model": sc.walls.model,
                "theta_bottom": walls["bottom"].theta, "theta_top": walls["top"].theta,
                "theta_of": walls["bottom_of"].theta if chemical else None,
                "A_sw_bottom": walls["bottom"].A_sw, "A_sw_top": walls["top"].A_sw,
                "A_sw_of": walls["bottom_of"].A_sw if chemical else None,
                "surface_tension": cal.get("surface_tension"),
                "surface_tension_err": cal.get("surface_tension_err"),
                "liquid_density": sc.geometry.density, "contact_level": self.stages.level,
                "x_edges": self.stages.probe.edges.tolist(), "x_centre": g["x_centre"],
                "z_bottom": g["z_bottom"], "z_top": g["z_top"], "wall_thickness": g["t"],
                "u_end": self.protocol.u_end, "gap": sc.shear.gap,
                "load": self.walls.pad_body.load if self.walls.pad_body else 0.0,
                "pad_mass": self.walls.pad_body.mass if self.walls.pad_body else None,
                "pad_mass_z": self.walls.pad_body.mass_z if self.walls.pad_body else None}

    def layout(self):
        """{solid name: (start, stop)}: where each solid's particles are (stored in the output)."""
        return {} if self.walls is None else {s.name: (s.start, s.stop) for s in self.walls.solids}

    def effects(self):
        """What this run computes, in words (printed at start, stored in the output)."""
        eff = self.forcefield.effects() + ([] if self.walls is None else self.walls.describe())
        eff += self.integrator.describe()
        eff.append("observables: " + (", ".join(o.name for o in self.observables) or "none"))
        return eff

    def is_sampling_step(self, step):
        if self.protocol is not None:
            return self.protocol.is_sampling(step)
        return step > self.scene.run.equilibration and step % self.scene.output.every == 0

    def reorder(self):
        """Store the particles in cell order again (they diffuse away from it), and rebuild
        the neighbour list for the new indices.  Done at fixed steps, so that a resumed
        run does it where the straight run did."""
        st = self.state
        perm = self.neighbours.cell_order(st.pos)
        if self.walls is not None:  # walls never move relative to each other: only the fluid
            perm = np.concatenate([perm[perm < self.n_fluid], np.arange(self.n_fluid, st.n)])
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
        if self.walls is not None:
            self.walls.record_impulses(bool(sampling and self.needs_impulse), self.state)
        stuck = self.integrator.step(self.state, self.neighbours, virial)
        self.check_health(stuck)
        if self.walls is not None and not sampling and nxt % self.scene.output.every == 0:
            # the reflection force of a sample is the mean over the output.every steps before
            # it: drop what came before (so a run resumed from any checkpoint does the same)
            self.walls.new_window()
        if sampling:
            values = [o.sample(self, virial) if o.due(nxt) else None for o in self.observables]
            if self.stages is not None:
                values = self._stage_values(nxt, values)
            return values
        return None

    def _stage_values(self, step, values):
        """Add this sample to its stage; at a stage's end fill in the qs_* summary."""
        named = {o.name: v for o, v in zip(self.observables, values)}
        self.stages.add(named)
        p = self.protocol
        if p.is_stage_end(step):
            k = p.stage_of(step)
            if p.can_extend(k) and not self.stages.reached(p.target_error):
                p.extend(k)              # sample on: the error bar is not reached yet
                self.walls.drive.attach(self.walls, self.state)   # the pad's velocity: at rest, not moving on
                return values
            summ = self.stages.summary(self)
            values = [summ[o.name] if o.name in summ else v for o, v in zip(self.observables, values)]
        return values

    def restore_stage(self, h5):
        """After a resume: re-add the samples of the unfinished stage from the output, rebuild
        an adaptive protocol's extensions from the stages' sample counts, and put the pad
        where the protocol has it (a released pad: its position and velocity at the
        checkpoint).  Reads only what the output holds up to the checkpoint: a run that
        failed flushed samples past it, which the resumed run writes again."""
        if self.stages is None:
            return
        drive, step = self.walls.drive, self.state.step
        body = self.walls.pad_body
        if body:
            st_p, p = output.read_observable(h5, shear.PAD_STATE.name)
            k = int(np.searchsorted(st_p, step))
            if k >= st_p.size or st_p[k] != step:
                raise RunError(f"{h5.filename}: no state of the top pad at its checkpoint (step {step}); it was "
                               f"written by an older dpdbridge: run it again")
            body.restore(*p[k])
        moved = body is not None
        if self.protocol.mode != "released":

            def upto(name):
                steps, values = output.read_observable(h5, name)
                keep = steps <= step
                return steps[keep], values[keep]

            names = shear.STAGE_SERIES
            steps = upto("u")[0]
            done = upto("qs_u")[0]
            after = done[-1] if done.size else 0
            rows = np.flatnonzero(steps > after)
            data = {k: upto(k)[1][rows] for k in names}
            for r in range(rows.size):
                self.stages.add({k: data[k][r] for k in names})
            if self.protocol.target_error is not None:
                self.protocol.restore_extensions(upto("qs_samples")[1], rows.size)
                moved = True
        if moved:
            drive.attach(self.walls, self.state)
            self.forcefield.density(self.state, self.neighbours)   # the walls' fields with the pad where it is
            if body:
                self.walls.measure_pad(self.state, self.neighbours, self.forcefield, self.integrator)

    def check_health(self, stuck=0):
        """Stop with a RunError, saying what happened and what to change, when the step
        just taken left non-finite numbers, moved a particle farther than MAX_STEP r_c,
        heated the liquid beyond the tolerance, or packed particles beyond physical bounds.
        A few passes over the arrays; the step itself costs hundreds of times more."""
        st, run = self.state, self.scene.run
        dt = run.dt
        nf = self.n_fluid
        finite, vmax2, v2sum = _health(st.vel[:nf], st.force)
        where = f"step {st.step}"
        if stuck:
            raise RunError(f"{where}: {stuck} fluid particle(s) inside a solid after the reflection: they moved too "
                           f"far in one step; reduce run.dt (now {dt:g}) to {dt / 2:g} or less")
        if not finite:
            raise RunError(f"{where}: non-finite velocities or forces; the integration blew up: reduce run.dt "
                           f"(now {dt:g}) to {dt / 2:g} or less")
        disp = np.sqrt(vmax2) * dt
        if disp > MAX_STEP * self.fluid.r_c:
            raise RunError(f"{where}: a particle moved {disp:.3g} in one step, more than {MAX_STEP:g} r_c: the "
                           f"integration is unstable; reduce run.dt (now {dt:g}) to {dt / 2:g} or less")
        f = self.fluid
        if f.thermostat and st.step > max(run.equilibration, HEALTH_GRACE_STEPS):
            T = v2sum / (3 * nf - 3)
            # a running mean over about TEMPERATURE_WINDOW steps: the instantaneous value of
            # a small or driven system fluctuates by several percent, a blow-up persists
            ema = getattr(self, "_T_mean", None)
            self._T_mean = T if ema is None else ema + (T - ema) / TEMPERATURE_WINDOW
            if abs(self._T_mean / f.kT - 1.0) > run.temperature_tolerance:
                # a dense film forming on strongly attracting solids heats the liquid for
                # a few hundred steps (the hard cases' A_sw = -80 on particle walls: 1.2 kT
                # at step 100): there the time step is not the cause
                film = (f"; or, if strongly attracting solids are still gathering a film (it heats the liquid "
                        f"early on), a longer run.equilibration (now {run.equilibration})"
                        if self.walls is not None and self._T_mean > f.kT and st.step < 10 * HEALTH_GRACE_STEPS
                        else "")
                raise RunError(f"{where}: kinetic temperature {self._T_mean:.4g} (mean of the last ~"
                               f"{TEMPERATURE_WINDOW} steps) is more than {100 * run.temperature_tolerance:g} % "
                               f"from kT = {f.kT:g} (run.temperature_tolerance): reduce run.dt (now {dt:g}){film}")
        body = None if self.walls is None else self.walls.pad_body
        if body is not None and body.free_z:
            h = self.bridge["h"]
            gap = h + body.x[2]
            if not MIN_GAP * f.r_c < gap < MAX_GAP_FACTOR * h:
                raise RunError(f"{where}: the free gap is {gap:.4g}, outside ({MIN_GAP:g} r_c, {MAX_GAP_FACTOR:g} "
                               f"geometry.h): the load (shear.load or pad.load, now {body.load:g}) or the pads' "
                               f"adhesion is more than the bridge can hold, or the bridge broke")
        if st.rho is not None:
            bound = MAX_DENSITY_FACTOR * self.scene.geometry.density
            rmax = float(st.rho.max())
            if rmax > bound:
                raise RunError(f"{where}: local density {rmax:.3g}, beyond {MAX_DENSITY_FACTOR:g} x "
                               f"geometry.density = {bound:.3g}: particles are piling up; reduce run.dt "
                               f"(now {dt:g}) or check the scene's A and B")

    def advance(self, nsteps):
        for _ in range(nsteps):
            self.step()


def _never():
    return False


def _how_to_go_on(sim, step):
    """What lengthens a run that has reached its end: run.steps, unless a bridge's shear
    protocol set the end (its length follows from the scene, which a resume keeps)."""
    p = sim.protocol
    if p is not None and step >= p.total:
        return f"the shear protocol is complete at step {p.total}; to shear further, change shear.u_end in a new run"
    return "raise --steps to go on"


def run(scene, path, total_steps=None, resume=False, log=None, on_step=None, stop=None):
    """Run `scene` up to `total_steps` (default: run.steps, or a bridge's protocol), writing
    `path`; with resume=True continue `path` from its last checkpoint (with the derived
    values it stored).

    log(message) receives what the run has to say (nothing when None); on_step(step,
    total) is called once before the first step and after every step (a progress bar);
    stop() is asked after every step and ends
    the run, with a checkpoint, when it returns True (a signal handler's flag).  Returns
    the Simulation; sim.interrupted says whether stop() ended it.  A RunError from the
    engine's guards propagates after the output has kept every finished sample.
    """
    log = log or (lambda m: None)
    stop = stop or _never
    share = CoreShare(scene.run.threads)
    try:
        return _run(scene, path, total_steps, resume, log, on_step, stop, share)
    finally:
        share.close()


def _frame_every(scene):
    """The steps between frames: output.frames_every, or the checkpoints'."""
    return scene.output.frames_every or scene.output.checkpoint


def _sharing(share):
    if share.requested > 0 or share.others == 0:
        return ""
    return f" (a share of {share.cores} cores with {share.others} other dpdbridge run(s))"


def _run(scene, path, total_steps, resume, log, on_step, stop, share):
    asked = total_steps is not None
    if resume:
        with output.open_run(path) as h5:
            step, pos, vel, force, species, tag, ref = output.read_last_frame(h5)
            par = h5["parameters"]
            layout = json.loads(par.attrs.get("solids", "{}"))
            wall_density = par["wall_density"][:] if "wall_density" in par else None
            derived = derivation.Derived.from_json(par.attrs["derived"])
        state = State(pos=np.ascontiguousarray(pos), vel=np.ascontiguousarray(vel), species=species, tag=tag,
                      force=np.ascontiguousarray(force), step=step)
        sim = Simulation(scene, derived, state, list_reference=ref, layout=layout, wall_density=wall_density)
        sim.interrupted = False
        with output.open_run(path) as h5:
            sim.restore_stage(h5)    # before the length: an adaptive protocol's comes from the output
        total_steps = total_steps or sim.total_steps()
        if step >= total_steps:
            log(f"{path} is already at step {step}: nothing to run; {_how_to_go_on(sim, step)}")
            return sim
        out = output.RunFile.reopen(path, [o.name for o in sim.observables], scene.run.dt, step,
                                    frame_every=_frame_every(scene))
        log(f"resuming {path} at step {step} of {total_steps}")
    else:
        sim = Simulation(scene)
        total_steps = total_steps or sim.total_steps()
        series = [(o.name, o.shape(sim), o.dtype, o.labels(sim)) for o in sim.observables]
        extra = {"n_fluid": sim.n_fluid, "solids": sim.layout(), "derived": sim.derived.to_json()}
        if isinstance(sim.walls, ParticleWalls):
            extra["wall_density"] = sim.walls.rho_static
        if sim.protocol is not None:
            extra["bridge"] = sim.bridge_parameters()
        run = scene.run
        out = output.RunFile.create(path, scenes.dumps(scene), sim.effects(), run.seed, run.integrator, sim.state.n,
                                    sim.box, series, run.dt, sim.fluid.species, extra=extra,
                                    frame_every=_frame_every(scene))
        out.checkpoint(sim.state, sim.neighbours.ref, sim.checkpoint_state())
    # an adaptive protocol grows while it runs, at its stages' ends (sampled steps)
    grows = not asked and sim.protocol is not None and sim.protocol.target_error is not None
    st = sim.state
    log(f"{st.n} particles, box {' x '.join(f'{x:g}' for x in sim.box)}, dt {scene.run.dt:g}, "
        f"{share.threads} thread(s){_sharing(share)}; effects:")
    for e in sim.effects():
        log(f"  - {e}")
    every_ckpt = scene.output.checkpoint
    every_frame = _frame_every(scene)
    interrupted = False
    if on_step is not None:
        on_step(st.step, total_steps)
    try:
        while st.step < total_steps:
            try:
                values = sim.step()
            except RunError:
                out.flush_observables()  # the samples of every finished step
                raise
            if values is not None:
                out.record(st.step, values)
            if grows and values is not None:
                total_steps = sim.total_steps()
            stopped = sim.stages is not None and sim.stages.stop_reason is not None
            if st.step % every_ckpt == 0 or st.step == total_steps or stopped:
                out.checkpoint(st, sim.neighbours.ref, sim.checkpoint_state())
            elif st.step % every_frame == 0:
                out.frame(st)
            if on_step is not None:
                on_step(st.step, total_steps)
            if share.poll() is not None:
                log(f"step {st.step}: now {share.threads} thread(s){_sharing(share)}")
            if stopped:
                log(f"protocol stopped at step {st.step}, {sim.stages.stop_reason}")
                break
            if stop():
                interrupted = True
                out.checkpoint(st, sim.neighbours.ref, sim.checkpoint_state())
                break
    finally:
        out.close()
    sim.interrupted = interrupted
    return sim
