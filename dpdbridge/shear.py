"""The bridge's shear protocol: where the top pad is at each step, when to sample, and the
summary of each displacement u.

``released``: the top pad is held at shear.u0 for run.equilibration steps (stage 0), then
released (stage 1) as a rigid body (`PadBody`) for the rest of run.steps; every
output.every-th step is sampled, with the pad's position and velocity and the contact
lines of each sample, and there are no per-u summaries.

``steps`` (quasi-static): stage 0 equilibrates at u = 0 for run.equilibration steps and
samples for shear.sampling steps; each later stage k moves the top pad by du at
shear.move_velocity (rounded to whole sampling intervals, the velocity adjusted so the
move is exactly du), equilibrates for shear.equilibration steps and samples for
shear.sampling steps.  ``ramp``: after run.equilibration the pad moves at shear.velocity
without stopping; the samples of stage k are those with u in [(k - 1/2) du, (k + 1/2) du).

u(step) is a closed form of the step count, so that a resumed run puts the pad exactly
where the straight run had it.  At the end of each stage the stage's mean forces and
contact lines are recorded (qs_* observables; error bars come from `dpdbridge analyze`,
which block-averages the time series), and the protocol stops when a pad's wet length
falls below shear.break_fraction L (the bridge broke or left the pad).
"""

import math

import numpy as np
from scipy import ndimage

from .blocking import block_average
from .contact import CONTACT_LINES, PADS, pad_lines
from .observables import XYZ, Observable
from .scene import approach_steps, shear_u_end


class Protocol:
    """Where the top pad is at each step, and which steps are sampled (module doc), from
    the scene's sections shear, run and output, and geometry for the last displacement
    (shear.u_end_h is in units of geometry.h)."""

    def __init__(self, shear, run, output, geometry):
        self.mode = shear.mode
        self.every = output.every
        self.du = shear.du
        self.u_end = shear_u_end(shear, geometry)
        self.dt = run.dt
        self.target_error = None
        eq0 = run.equilibration
        if self.mode == "released":
            self.eq0 = eq0
            self.total = run.steps
            self.nstages = 2
            self.v_approach = shear.approach_velocity
            self.n_approach = 0 if self.v_approach is None else approach_steps(self.u_end, self.v_approach, self.dt)
            return
        if self.mode == "ramp":
            self.v = shear.velocity
            self.eq0 = eq0
            n_move = int(math.ceil(self.u_end / (self.v * self.dt) / self.every)) * self.every
            self.total = eq0 + n_move
            self.nstages = int(round(self.u_end / self.du)) + 1
            return
        k_last = int(math.ceil(self.u_end / self.du - 1e-9)) if self.mode == "steps" else 0
        out = [min(k * self.du, self.u_end) for k in range(k_last + 1)]
        self.sweep = shear.sweep if self.mode == "steps" else "forward"
        if self.sweep == "return":               # back through the same u, down to 0
            out += out[-2::-1]
        self.u_stage = np.array(out)
        k_last = len(out) - 1
        start, move_end, sample_start, end, vel = [], [], [], [], []
        s = 0
        for k in range(k_last + 1):
            start.append(s)
            if k == 0:
                n_move, v = 0, 0.0
                n_eq = eq0
            else:
                step_u = self.u_stage[k] - self.u_stage[k - 1]
                n_move = int(math.ceil(abs(step_u) / (shear.move_velocity * self.dt) / self.every)) * self.every
                v = step_u / (n_move * self.dt)
                n_eq = shear.equilibration
            move_end.append(s + n_move)
            sample_start.append(s + n_move + n_eq)
            s += n_move + n_eq + shear.sampling
            end.append(s)
            vel.append(v)
        self.start = np.array(start)
        self.move_end = np.array(move_end)
        self.sample_start = np.array(sample_start)
        self.end = np.array(end)
        self.vel = np.array(vel)
        self.total = int(s)
        self.nstages = k_last + 1
        # adaptive sampling (shear.target_error): a stage's sampling grows by `chunk` steps
        # at a time, up to `most`
        self.target_error = shear.target_error if self.mode == "steps" else None
        self.chunk = shear.sampling
        self.most = (shear.sampling_max or 8 * self.chunk) if self.target_error else self.chunk

    def sampling_steps(self, k):
        """The steps stage k samples for (so far, with adaptive sampling)."""
        return int(self.end[k] - self.sample_start[k])

    @property
    def extended(self):
        """The chunks each stage has been given beyond its first (adaptive sampling)."""
        return (self.end - self.sample_start - self.chunk) // self.chunk

    def longest(self):
        """The protocol's length if every stage from now on samples the most."""
        return self.total + sum(self.most - self.sampling_steps(k) for k in range(self.nstages))

    def can_extend(self, k):
        return self.target_error is not None and self.sampling_steps(k) + self.chunk <= self.most

    def extend(self, k):
        """Stage k samples `chunk` steps more: it and every later stage end that much later
        (u(step) stays a closed form of the step and the stages' lengths, which a resume
        rebuilds from the output: `restore_extensions`)."""
        n = self.chunk
        self.end[k:] += n
        for a in (self.start, self.move_end, self.sample_start):
            a[k + 1:] += n
        self.total += n

    def restore_extensions(self, finished_samples, current_samples):
        """A resumed run's extensions: `finished_samples` the sample count of each finished
        stage (qs_samples), `current_samples` those of the unfinished stage so far.  A stage
        that reached the end of its planned sampling unfinished was extended there (the
        decision comes before the checkpoint)."""
        per = self.chunk // self.every
        for k, n in enumerate(finished_samples):
            for _ in range((int(n) - per) // per):
                self.extend(k)
        k = len(finished_samples)
        if self.target_error is not None and k < self.nstages and current_samples >= per:
            for _ in range((current_samples - per) // per + 1):
                if self.can_extend(k):
                    self.extend(k)

    def describe(self):
        if self.mode == "released":
            held = (f"moved from u = 0 to u0 = {self.u_end:g} at {self.v_approach:g} in {self.n_approach} steps and "
                    f"held there to step {self.eq0}" if self.n_approach else
                    f"held at u0 = {self.u_end:g} for {self.eq0} steps")
            return f"released: the top pad {held}, then a free rigid body; {self.total} steps"
        if self.mode == "ramp":
            return (f"shear: ramp of the top pad at v = {self.v:g} to u = {self.u_end:g} after {self.eq0} steps, "
                    f"samples binned by du = {self.du:g}; {self.total} steps")
        back = " and back to 0" if self.sweep == "return" else ""
        adaptive = (f", each u sampled until the error of its mean lateral force is at most {self.target_error:g} "
                    f"({self.chunk} to {self.most} steps)" if self.target_error else "")
        steps = f"at least {self.total}" if self.target_error else f"{self.total}"
        return (f"shear: {self.nstages} quasi-static steps of du = {self.du:g} to u = {self.u_end:g}{back}{adaptive}; "
                f"{steps} steps")

    def stage_of(self, step):
        """The stage that the step ending at `step` belongs to (step >= 1)."""
        if self.mode == "released":
            return int(step > self.eq0)
        if self.mode == "ramp":
            return int(math.floor(self.u(step) / self.du + 0.5))
        return int(np.searchsorted(self.end, step, side="left"))

    def u(self, step):
        """Displacement of the top pad after `step` steps (a released pad's while it is held)."""
        if self.mode == "released":
            if step >= self.n_approach:
                return self.u_end
            return min(step * self.v_approach * self.dt, self.u_end)
        if self.mode == "ramp":
            return min(max(step - self.eq0, 0) * self.v * self.dt, self.u_end)
        k = int(np.searchsorted(self.end, step, side="right"))
        if k >= self.nstages:
            return float(self.u_stage[-1])
        if k == 0:
            return 0.0
        moved = min(step - self.start[k], self.move_end[k] - self.start[k])
        if step >= self.move_end[k]:
            return float(self.u_stage[k])
        return float(self.u_stage[k - 1] + self.vel[k] * self.dt * moved)

    def is_sampling(self, step):
        if step % self.every:
            return False
        if self.mode == "released":
            return True
        if self.mode == "ramp":
            return step > self.eq0
        k = self.stage_of(step)
        return k < self.nstages and self.sample_start[k] < step <= self.end[k]

    def is_stage_end(self, step):
        if self.mode == "released":
            return False
        if self.mode == "ramp":
            return step > self.eq0 and (self.stage_of(step + self.every) != self.stage_of(step)
                                        or step + self.every > self.total)
        k = self.stage_of(step)
        return k < self.nstages and step == self.end[k]


def protocol_of(scene):
    """The shear Protocol of a bridge scene (None for a scene that is no bridge)."""
    if scene.geometry.kind != "bridge":
        return None
    return Protocol(scene.shear, scene.run, scene.output, scene.geometry)


def total_steps(run, protocol):
    """The steps a scene runs (its run section and its Protocol, None for a scene that is
    no bridge): run.steps, or for a bridge the shear protocol's length (run.steps may stop
    it earlier)."""
    steps = run.steps
    if protocol is None:
        return steps
    total = protocol.total
    return total if steps is None else min(steps, total)


class PadDrive:
    """Moves the top pad along x as the protocol says (an effect only when it shears); the
    gap stays h (shear.gap = 'fixed')."""

    body = False     # a prescribed motion, not a body the fluid pushes

    def __init__(self, protocol, solid="top"):
        self.protocol = protocol
        self.solid = solid
        self.s = None                   # the solid's index in Walls, set by attach

    def u(self, step):
        """The pad's x offset after `step` steps."""
        return self.protocol.u(step)

    def z(self, step):
        """The pad's z offset (0: the gap is fixed)."""
        return 0.0

    def describe(self):
        return self.protocol.describe()

    def attach(self, walls, st):
        """Put the pad where the protocol has it at st.step (also on a resume) and set its
        velocity for the coming step."""
        self.s = walls.index(self.solid)
        self._set(walls, st, st.step)

    def _set(self, walls, st, step):
        u = self.protocol.u(step)
        walls.place(self.s, np.array([u, 0.0, 0.0]))
        walls.set_velocity(self.s, st, [(self.protocol.u(step + 1) - u) / self.protocol.dt, 0.0, 0.0])

    def move(self, walls, st, dt):
        """The step st.step -> st.step + 1 has just drifted the fluid: move the pad with it."""
        step = st.step
        shift = self.protocol.u(step + 1) - self.protocol.u(step)
        sol = walls.solids[self.s]
        if shift != 0.0:
            p = st.pos[sol.start:sol.stop]
            p[:, 0] += shift
            p[:, 0] %= walls.box[0]
        self._set(walls, st, step + 1)


class PadBody:
    """The top pad as a rigid body of mass M along the axes the fluid moves it on: z with a
    free gap (shear.gap = 'free', from the first step: the weightless pad of the
    reference's protocol, or one under a load), and x once a released pad is let go
    (shear.mode = 'released', after run.equilibration).  Along an axis it is not free on,
    the pad goes where the protocol puts it: the quasi-static steps or the approach to
    u0 along x, the gap h along z.

    Its free axes feel the fluid's conservative force on it (the walls' fields or pair
    forces, and the momentum of the reflections when it is given), minus `load` along z
    (the normal force to balance: > 0 pushes the pads apart) and a drag -damping V.  A
    released x also takes the thermostat's and the wall friction's impulses (the drag of
    a no-slip wall, part of the self-alignment's dynamics), so that fluid and pad
    together conserve momentum along it.  Along z they are left out: they act on the
    fluid in the pad's frame; the conservative normal force is what the capillary
    statics holds against the load, and what `dpdbridge analyze` reports on smooth
    walls.  It is
    integrated with the fluid's step by velocity Verlet (its half-kicks beside the
    fluid's, with the fluid's force at the same positions).  x: its offset from its
    place at u = 0; v: its velocity; f, f_thermal: the fluid's conservative and
    thermostat force on it at the last evaluation.

    A free body needs no gain: its mean acceleration over a stage is zero when the gap
    is stationary, so the mean conservative normal force is the load, and the liquid's
    own squeeze flow damps it (a stiff bridge with its lines pinned and a soft one whose
    lines slide alike)."""

    body = True

    def __init__(self, protocol, mass, load, damping, free_z, solid="top", mass_z=None):
        self.protocol = protocol
        self.mass = float(mass)
        self.mass_z = float(mass if mass_z is None else mass_z)
        self._inertia = np.array([self.mass, self.mass, self.mass_z])   # per axis, for the kicks
        self.load = float(load)
        self.damping = float(damping)
        self.releases = protocol.mode == "released"
        self.free_z = bool(free_z)
        self.solid = solid
        self.s = None
        self.x = np.array([protocol.u(0), 0.0, 0.0])
        self.v = self._held_velocity(0)
        self.f = np.zeros(3)
        self.f_thermal = np.zeros(3)
        self.f_contact = np.zeros(3)

    def describe(self):
        axes = ("x and z" if self.free_z else "x") if self.releases else "z (a free gap)"
        extra = "".join(f", {k} {v:g}" for k, v in (("load", self.load), ("damping", self.damping)) if v)
        if self.free_z and self.mass_z != self.mass:
            extra += f", mass {self.mass_z:g} along z"
        return f"{self.protocol.describe()}; the pad: mass {self.mass:g}, free along {axes}{extra}"

    def released(self, step):
        """Whether x is free at `step` (a released pad after its hold)."""
        return self.releases and step >= self.protocol.eq0

    def _free(self, step):
        """[3] bool: the axes the body moves on by its own dynamics at `step`."""
        return np.array([self.released(step), False, self.free_z])

    def _thermal(self, step):
        """[3] bool: the free axes that take the thermostat's and the friction's force (a
        released x)."""
        return np.array([self.released(step), False, False])

    def _held_velocity(self, step, v=None):
        """The velocity over the step from `step`: the protocol's along a held x, v's (the
        body's) along a free axis."""
        p = self.protocol
        out = np.zeros(3) if v is None else np.where(self._free(step), v, 0.0)
        if not self.released(step):
            out[0] = (p.u(step + 1) - p.u(step)) / p.dt
        return out

    def u(self, step):
        return float(self.x[0])

    def z(self, step):
        return float(self.x[2])

    def restore(self, x, v, f_contact):
        """A resumed run's pad position, velocity and contact force at its checkpoint."""
        self.x = np.array(x, dtype=float)
        self.v = np.array(v, dtype=float)
        self.f_contact = np.array(f_contact, dtype=float)

    def state(self):
        """[3, 3]: position, velocity and the last step's contact force: what a resume
        needs (written at every checkpoint)."""
        return np.stack([self.x, self.v, self.f_contact])

    def attach(self, walls, st):
        """Put the pad at x (also on a resume) with its velocity for the coming step (a held
        axis's from the protocol as it stands: an adaptive stage's extension stops it)."""
        self.s = walls.index(self.solid)
        self.v = self._held_velocity(st.step, self.v)
        walls.place(self.s, self.x)
        walls.set_velocity(self.s, st, self.v)

    def kick(self, st, dt):
        """Half a step of the pad's acceleration along its free axes: the fluid's force, the
        load and the drag."""
        free = self._free(st.step)
        if not free.any():
            return
        f = self.f + self.f_contact + np.where(self._thermal(st.step), self.f_thermal, 0.0)
        a = (f - self.damping * self.v - np.array([0.0, 0.0, self.load])) / self._inertia
        self.v = np.where(free, self.v + 0.5 * dt * a, self.v)

    def take(self, impulse, step, thermal=False):
        """Momentum the fluid has just given the pad: the thermostat's or the wall
        friction's impulses (thermal; only a released x takes them, at once), or the
        momentum of the step's reflections, which the pad takes as a contact force over
        the step, half in each of the two half-kicks around the next drift.  Taken at
        once, the reflections (about 50 kT tau/r_c a step on the quickstart's pad, the
        normal force's repulsive part) would leave the pad's velocity between steps, which
        the fluid's friction sees, half an impulse above its velocity over the drift: a
        pad of the box's mass at the liquid's density then drags the liquid with a mean
        friction of about -40 kT/r_c along z.  A held axis takes nothing."""
        if thermal:
            axes = self._thermal(step)
            if axes.any():
                self.v = np.where(axes, self.v + np.asarray(impulse) / self._inertia, self.v)
            return
        self.f_contact = np.where(self._free(step), np.asarray(impulse, dtype=float) / self.protocol.dt, 0.0)

    def move(self, walls, st, dt):
        """The step st.step -> st.step + 1 has just drifted the fluid: drift the pad too
        (along a held x, to where the protocol has it)."""
        sol = walls.solids[self.s]
        step = st.step
        shift = np.where(self._free(step), self.v * dt, 0.0)
        if not self.released(step):
            shift[0] = self.protocol.u(step + 1) - self.x[0]
        self.x = self.x + shift
        if not self.released(step):
            self.x[0] = self.protocol.u(step + 1)      # exactly the protocol's, not a sum of shifts
        self.v = self._held_velocity(step + 1, self.v)
        if shift.any():
            p = st.pos[sol.start:sol.stop]
            if p.size:                       # the pad's wall particles move with it
                p += shift
                p[:, 0] %= walls.box[0]
        walls.place(self.s, self.x)
        walls.set_velocity(self.s, st, self.v)


class BridgeProbe:
    """The bridge's per-sample quantities: u, gap, stage, and the fluid density in the layer
    next to each pad, binned along x (coordinates centred on the bottom pad at u = 0)."""

    def __init__(self, geometry, box, shear, output):
        """geometry: where the pads are (dpdbridge.geometry.bridge_geometry); the scene's
        sections box, shear (the contact layer) and output (the bins' width)."""
        self.g = geometry
        b = output.profile_bin
        Lx = box.size[0]
        nb = int(round(Lx / b))
        self.edges = (np.arange(nb + 1) * Lx / nb) - 0.5 * Lx
        self.layer = shear.contact_layer
        ly = geometry["y_extent"]
        self.bin_volume = (Lx / nb) * self.layer * (ly[1] - ly[0])

    def profile(self, sim, which, u):
        g = self.g
        p = sim.state.pos[:sim.n_fluid]
        if which == "bottom":
            z0, z1 = g["z_bottom"], g["z_bottom"] + self.layer
        else:
            zt = g["z_top"] + sim.pad_z()
            z0, z1 = zt - self.layer, zt
        y0, y1 = g["y_extent"]
        sel = (p[:, 2] >= z0) & (p[:, 2] < z1) & (p[:, 1] >= y0) & (p[:, 1] < y1)
        Lx = sim.box[0]
        x = np.mod(p[sel, 0] - g["x_centre"] + 0.5 * Lx, Lx) - 0.5 * Lx
        counts, _ = np.histogram(x, bins=self.edges)
        return counts / self.bin_volume


class _Named(Observable):
    """A bridge observable by name, with the shape, column labels and type of its values."""

    def __init__(self, name, shape, labels=None, dtype=np.float64):
        self.name = name
        self._shape = shape
        self._labels = labels or {}
        self.dtype = dtype

    def shape(self, sim):
        return self._shape

    def labels(self, sim):
        return self._labels


class _Series(_Named):
    """One per-sample bridge quantity (see BridgeProbe)."""

    def __init__(self, name, shape, fn, labels=None, dtype=np.float64):
        super().__init__(name, shape, labels, dtype)
        self.fn = fn

    def sample(self, sim, virial):
        return self.fn(sim)


class _Summary(_Named):
    """qs_*: filled in by Stages at the end of each stage (never sampled directly)."""

    def due(self, step):
        return False


# a pad that is a body: its position and velocity [2, 3], written at every checkpoint (a
# resume continues from them)
PAD_STATE = _Summary("pad_state", (3, 3), {"rows": ["position", "velocity", "contact force"], "columns": list(XYZ)})


# the per-sample observables a stage's summary is made from (also re-read on a resume)
STAGE_SERIES = ("u", "gap", "force_top", "force_bottom", "force_top_conservative", "force_bottom_conservative",
                "contact_density_bottom", "contact_density_top")

# the per-u summaries: name, shape, labels of the columns, type
_XYZ = {"columns": list(XYZ)}
SUMMARY = (("qs_u", (), None, np.float64), ("qs_gap", (), None, np.float64), ("qs_samples", (), None, np.int64),
           ("qs_force_top", (3,), _XYZ, np.float64), ("qs_force_bottom", (3,), _XYZ, np.float64),
           ("qs_force_top_conservative", (3,), _XYZ, np.float64),
           ("qs_force_bottom_conservative", (3,), _XYZ, np.float64),
           ("qs_contact_lines", (4,), {"columns": list(CONTACT_LINES)}, np.float64),
           ("qs_wet_length", (2,), {"columns": list(PADS)}, np.float64))


class Stages:
    """Accumulates each stage's samples and produces its summary."""

    def __init__(self, protocol, probe, geometry, level, break_fraction, conservative=True):
        self.protocol = protocol
        self.probe = probe
        self.g = geometry
        self.level = level
        self.break_fraction = break_fraction
        # the lateral force's estimator for adaptive sampling: analyze's F
        self.force_keys = (("force_top_conservative", "force_bottom_conservative") if conservative
                           else ("force_top", "force_bottom"))
        self.reset()
        self.stop_reason = None

    def reset(self):
        self.n = 0
        self.sums = {}
        self.lateral = []

    def reached(self, target):
        """Whether the stage's mean lateral force so far has its error bar: a block-averaged
        standard error at most `target`, from blocks longer than the force's correlation
        time (a converged estimate: a short series underestimates its error)."""
        b = block_average(np.array(self.lateral))
        return bool(b.converged and b.err <= target)

    def observables(self):
        nb = self.probe.edges.size - 1
        bins = {"bin_edges": self.probe.edges,
                "bins": "x from the bottom pad's centre: it spans [-L/2, L/2], the top pad [u - L/2, u + L/2]"}
        ts = [_Series("u", (), lambda sim: sim.pad_u()),
              _Series("gap", (), lambda sim: self.g["z_top"] + sim.pad_z() - self.g["z_bottom"]),
              _Series("stage", (), lambda sim: sim.protocol.stage_of(sim.state.step), dtype=np.int64),
              _Series("contact_density_bottom", (nb,), lambda sim: self.probe.profile(sim, "bottom", 0.0), bins),
              _Series("contact_density_top", (nb,), lambda sim: self.probe.profile(sim, "top", 0.0), bins)]
        if self.protocol.mode == "released":
            return ts + self._trajectory(), []
        return ts, [_Summary(*row) for row in SUMMARY]

    def _trajectory(self):
        """A released pad's per-sample state: its position and velocity (exact: a resume
        continues from them), and the contact lines and wet lengths of each sample's
        density profiles (noisy: one sample's layer; the analysis averages in time)."""
        xyz = {"columns": list(XYZ)}

        def lines(sim):
            u = sim.pad_u()
            return pad_lines(self.probe.profile(sim, "bottom", 0.0), self.probe.profile(sim, "top", 0.0),
                             self.probe.edges, self.level, self.g["L"], u, self.g["confinement"])

        return [_Series("pad_position", (3,), lambda sim: sim.walls.drive.x.copy(), xyz),
                _Series("pad_velocity", (3,), lambda sim: sim.walls.drive.v.copy(), xyz),
                _Series("contact_lines", (4,), lambda sim: lines(sim)[0], {"columns": list(CONTACT_LINES)}),
                _Series("wet_length", (2,), lambda sim: lines(sim)[1], {"columns": list(PADS)})]

    def add(self, named):
        for k in STAGE_SERIES:
            self.sums[k] = self.sums.get(k, 0.0) + np.asarray(named[k], dtype=float)
        self.n += 1
        if self.protocol.target_error is not None:
            top, bottom = self.force_keys
            self.lateral.append(0.5 * (float(named[top][0]) - float(named[bottom][0])))

    def connected(self, sim):
        """Whether liquid joins the two pads now: the y-averaged fluid density on a 1 r_c
        grid across the gap, cells at or above the contact level, has a connected cluster
        (8-neighbour) that touches both the bottom and the top row."""
        g = self.g
        p = sim.state.pos[:sim.n_fluid]
        z0, z1 = g["z_bottom"], g["z_top"] + sim.pad_z()
        nz = max(2, int(round(z1 - z0)))
        nx = max(1, int(round(sim.box[0])))
        y0, y1 = g["y_extent"]
        sel = (p[:, 2] >= z0) & (p[:, 2] < z1) & (p[:, 1] >= y0) & (p[:, 1] < y1)
        counts, _, _ = np.histogram2d(p[sel, 0], p[sel, 2], bins=[nx, nz], range=[[0, sim.box[0]], [z0, z1]])
        rho = counts / ((sim.box[0] / nx) * ((z1 - z0) / nz) * (y1 - y0))
        labels, _ = ndimage.label(rho >= self.level, structure=np.ones((3, 3)))
        both = set(labels[:, 0][labels[:, 0] > 0]) & set(labels[:, -1][labels[:, -1] > 0])
        return bool(both)

    def summary(self, sim=None):
        n = max(self.n, 1)
        m = {k: v / n for k, v in self.sums.items()}
        cl, wl = pad_lines(m["contact_density_bottom"], m["contact_density_top"], self.probe.edges, self.level,
                           self.g["L"], float(m["u"]), self.g["confinement"])
        out = {"qs_u": float(m["u"]), "qs_gap": float(m["gap"]), "qs_samples": self.n,
               "qs_force_top": m["force_top"], "qs_force_bottom": m["force_bottom"],
               "qs_force_top_conservative": m["force_top_conservative"],
               "qs_force_bottom_conservative": m["force_bottom_conservative"],
               "qs_contact_lines": cl, "qs_wet_length": wl}
        short = [p for p, w in zip(("bottom", "top"), wl) if w < self.break_fraction * self.g["L"]]
        if short:
            self.stop_reason = (f"u = {m['u']:.4g}: the {' and '.join(short)} pad's wet length "
                                f"({', '.join(f'{w:.3g}' for w in wl)}) fell below {self.break_fraction:g} L: the bridge "
                                f"broke or left the pad; the protocol stops here (all stages so far are kept)")
        elif sim is not None and not self.connected(sim):
            self.stop_reason = (f"u = {m['u']:.4g}: no liquid connects the pads any more (the bridge broke into "
                                f"a droplet on each pad); the protocol stops here (all stages so far are kept)")
        self.reset()
        return out
