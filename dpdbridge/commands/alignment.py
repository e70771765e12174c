"""``dpdbridge alignment``: capillary self-alignment predicted from measured parts.

From one released scene (shear.mode = 'released') it plans and runs, on Dask as `sweep`
does (resumable: a run stopped is continued; a finished one is skipped):

* ``sweep``: the same bridge driven quasi-statically with its gap (shear.mode = 'steps',
  u = 0 to u0 and back in steps of du, h/8 unless --du) -- the pull F_qs(u) out and back
  (the released pad comes back from u0: the branch back is the one with its history);
* ``drag_1..3``: the same bridge driven at the constant velocities v (shear.mode = 'ramp',
  from u = 0 to u0) -- the drag, F - F_qs(u) = -c v; by default v = (1/4, 1/2, 1) x the
  speed the released pad would reach at u = 0 if F3 pulled it without drag,
  sqrt(2 |F3| u0 / M) / sqrt(2), the range of speeds it has;
* ``poiseuille``: the shipped Poiseuille slit with the scene's liquid (its [fluid]
  section, density and wall friction) -- the viscosity, for the lubrication estimate of c;
* ``released``: the scene itself.

Then (`dpdbridge.analysis.alignment.predict`) the ODE M u'' = F_qs(u) - c u' from the
release, with nothing fitted, against the released run; DIR/alignment.json,
DIR/alignment.png and a summary on stdout.  The derived scenes are written to
DIR/scenes/ (each one a file `dpdbridge run` takes), the runs to DIR/NAME.h5.
"""

import math
from pathlib import Path

from .. import INPUTS, api, derived, estimate, scene as scenes
from ..errors import OutputError, SceneError
from ..jsonsafe import dumps as json_dumps
from ..shear import protocol_of, total_steps
from .errors import CommandError
from .sweep import Job, cost, logger, run_jobs

# steps the driven runs equilibrate at u = 0 before they move (as the quickstart)
EQUILIBRATION = 2000
# the driven sweep's u-step: equilibration and sampling steps, and the move's velocity
STEP_EQUILIBRATION = 500
STEP_SAMPLING = 2500
MOVE_VELOCITY = 0.1
# default drag velocities, in units of the released pad's speed scale (module docstring)
SPEED_FRACTIONS = (0.25, 0.5, 1.0)


def _as_dict(scene):
    return {name: dict(section.items()) for name, section in scene.items()}


def _driven(scene, **shear):
    """The released scene as a driven one: the same bridge, liquid and pad (its mass: the
    free gap's z), from u = 0 after EQUILIBRATION steps; the released pad's load becomes
    the driven pad's normal load."""
    d = _as_dict(scene)
    d["shear"].update({"u0": None, "approach_velocity": None, "load": d["pad"]["load"], **shear})
    d["pad"]["load"] = 0.0
    if d["shear"]["gap"] == "fixed":       # a driven pad at a fixed gap is no body
        d["pad"].update({"mass": None, "density": None, "damping": 0.0})
    d["run"].update({"steps": None, "equilibration": EQUILIBRATION})
    return d


def default_velocities(scene):
    """(1/4, 1/2, 1) x the speed scale sqrt(|F3| u0 / M) of the released pad (module
    docstring), rounded to two digits."""
    from dpdbridge.analysis import model           # numpy only
    geo = scene.geometry
    d = derived.resolve(scene)
    if d.calibration is None or d.calibration["surface_tension"] is None:
        raise CommandError("alignment: the scene's calibration table gives no surface tension for the default drag "
                           "velocities: give --velocities")
    gamma = float(d.calibration["surface_tension"])
    tb, tt = d.walls["bottom"].theta, d.walls["top"].theta
    W = scene.box.size[1] if geo.pad == "strip" else geo.L
    F3 = abs(gamma * W * float(model.F3(0.0, math.radians(tb), math.radians(tt))))
    mass = scene.pad.mass if scene.pad.mass is not None else scene.pad.density * geo.L * W * geo.wall_thickness
    scale = math.sqrt(F3 * abs(scene.shear.u0) / mass)
    return [float(f"{f * scale:.2g}") for f in SPEED_FRACTIONS]


def plan(scene_arg, sets, out, velocities=None, du=None, sampling=STEP_SAMPLING, poiseuille_steps=None):
    """[(name, scene dict)] of the runs (module docstring), every scene checked."""
    try:
        scene = api.read_scene(scene_arg, set=sets)
    except SceneError as e:
        raise CommandError(str(e)) from None
    if scene.geometry.kind != "bridge" or scene.shear.mode != "released":
        raise CommandError(f"{scene_arg}: alignment needs a released bridge (geometry.kind = 'bridge', shear.mode = "
                           f"'released'), got {scene.geometry.kind!r} with shear.mode = {scene.shear.mode!r}")
    h = scene.geometry.h
    du = h / 8 if du is None else du
    if not du > 0:
        raise CommandError(f"--du {du:g}: must be > 0")
    u0 = abs(scene.shear.u0)
    u_end = math.ceil(u0 / du - 1e-9) * du
    velocities = velocities or default_velocities(scene)
    if len(velocities) < 2 or any(not v > 0 for v in velocities):
        raise CommandError(f"--velocities {' '.join(map(str, velocities))}: give at least two, each > 0")
    runs = [("sweep", _driven(scene, mode="steps", sweep="return", du=du, u_end=u_end,
                              equilibration=STEP_EQUILIBRATION, sampling=sampling, move_velocity=MOVE_VELOCITY))]
    for k, v in enumerate(velocities, 1):
        runs.append((f"drag_{k}", _driven(scene, mode="ramp", du=du, u_end=u_end, velocity=float(v))))
    pois = _as_dict(api.read_scene(INPUTS / "poiseuille.toml"))
    pois["fluid"].update({k: v for k, v in scene.fluid.items() if k != "gravity"})
    pois["geometry"]["density"] = scene.geometry.density
    pois["walls"]["friction"] = scene.walls.friction
    if poiseuille_steps is not None:
        pois["run"].update({"steps": poiseuille_steps, "equilibration": poiseuille_steps // 3 // 10 * 10})
    runs.append(("poiseuille", pois))
    runs.append(("released", _as_dict(scene)))
    checked = []
    for name, d in runs:
        try:
            checked.append((name, d, api.read_scene(d)))
        except SceneError as e:
            raise CommandError(f"alignment: the {name} run derived from {scene_arg}: {e}") from None
    return checked


def _changed_key(path, scene):
    """The first key ("section.key") in which the scene stored in the run file `path`
    differs from `scene` (the threads a run took, and the steps of a run whose scene
    leaves them to its protocol, aside), or None."""
    from .. import output
    try:
        with output.open_run(path) as h5:
            stored = api.read_scene(scenes.of_run(h5, str(path)))
    except (OSError, OutputError, SceneError):
        return None           # a file killed before its first write: the run starts it again
    for name, section in scene.items():
        a, b = dict(stored[name].items()), dict(section.items())
        for key in sorted(set(a) | set(b)):
            if (name, key) == ("run", "threads") or ((name, key) == ("run", "steps") and b.get(key) is None):
                continue      # the threads it took, and the protocol's length the job gave it
            if a.get(key) != b.get(key):
                return f"{name}.{key}"
    return None


def main(args):
    log = logger(args.quiet)
    out = Path(args.out).resolve()
    try:
        (out / "scenes").mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CommandError(f"--out {args.out}: cannot make the folder: {e.strerror}") from None
    runs = plan(args.scene, list(args.set or []), out, args.velocities, args.du, args.sampling,
                args.poiseuille_steps)
    jobs = []
    for name, d, scene in runs:
        path = out / "scenes" / f"{name}.toml"
        text = scenes.dumps(d)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        run = out / f"{name}.h5"
        if run.exists():
            key = _changed_key(run, scene)
            if key is not None:
                raise CommandError(f"{run}: run from another scene than alignment plans now ({key} differs): "
                                   f"remove it, or give another --out")
        jobs.append(Job(name, run, [str(path)], total_steps(scene.run, protocol_of(scene)),
                        estimate.particles(scene)))
    # the longest first: the last to start should not be the one that ends last
    jobs.sort(key=lambda j: -j.steps * j.particles)
    log(f"alignment: {len(jobs)} runs into {out} (scenes in {out / 'scenes'}): "
        + ", ".join(f"{j.name} {j.steps:,} steps" for j in jobs))
    failed = run_jobs(jobs, args.jobs or 2, log, "alignment runs", args.quiet, tolerate=True)
    if failed:
        raise CommandError("alignment: " + "; ".join(f"{k}: {v}" for k, v in failed.items())
                           + " (finished steps are kept: run the command again to continue)")
    from dpdbridge.analysis import alignment
    paths = {j.name: j.path for j in jobs}
    try:
        r = alignment.predict(paths["released"], paths["sweep"], [paths[j.name] for j in jobs
                                                                  if j.name.startswith("drag_")],
                              paths["poiseuille"])
    except ValueError as e:
        raise CommandError(str(e)) from None
    r["cost"] = {j.name: cost(j.path) for j in jobs}
    (out / "alignment.json").write_text(json_dumps(r))
    alignment.prediction_figure(r, out / "alignment.png")
    print(alignment.format_prediction(r))
    total = sum(c["cpu_s"] for c in r["cost"].values())
    log(f"wrote {out / 'alignment.json'} and {out / 'alignment.png'} ({total:,.0f} CPU-s in the runs)")
    return 0
