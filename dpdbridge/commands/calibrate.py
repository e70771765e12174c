"""``dpdbridge calibrate``: measure theta(A_sw) of a wall model and write its table.

Droplet route: each A_sw (``--A-sw``) is run twice with the droplet scene (the shipped
``droplet.toml`` by default), spreading from a steep cap (``--spread-from``, the advancing
angle) and retracting from a flat one (``--retract-from``, the receding angle); an ideal
wall gives both the same angle.  Young route (``--young``, for angles too low for a
droplet to reach in a run): each A_sw is a pair of slit runs (the shipped ``slit.toml``),
a film on one wall and films on both, whose surface excesses give cos theta through
Young's equation (`dpdbridge.analysis.slit`; needs the liquid's ``--surface-tension``).  All runs go
through one sweep (dpdbridge.commands.sweep: parallel, resumable, with progress); the
table (calibration.dumps) and a PNG of theta against A_sw are written.
"""

import shlex
import sys
import time
from pathlib import Path

import numpy as np

from dpdbridge.analysis import slit
from dpdbridge.analysis.calibration import COLUMNS, droplet_point, fit_table, plot, young_point

from .. import INPUTS, api, calibration, output, scene as scenes
from ..errors import SceneError
from .errors import CommandError
from .sweep import Job, cost, logger, run_jobs, steps_done

# from beading to complete wetting on the default smooth wall (walls.density = 2)
DEFAULT_A_SW = (-80.0, -70.0, -65.0, -60.0, -55.0, -50.0, -45.0, -40.0, -35.0, -30.0, -25.0, -20.0)
DEFAULT_SLIT = INPUTS / "slit.toml"


def _args(scene_path, overrides, *more):
    return [str(scene_path)] + [x for o in list(overrides) + list(more) for x in ("--set", o)]


def droplet_jobs(scene_path, overrides, a_values, workdir, steps, spread_from, retract_from):
    """{A_sw: (advancing job, receding job)}: the droplet runs of each A_sw."""
    out = {}
    for a in a_values:
        pair = []
        for side, start in (("spreading", spread_from), ("retracting", retract_from)):
            args = _args(scene_path, overrides, f"wetting.A_sw={a!r}", f"geometry.initial_angle={start!r}")
            pair.append(Job(f"A_sw = {a:g}, {side} from {start:g} deg", workdir / f"A_sw_{a:+.2f}_{side}.h5",
                            args, steps))
        out[a] = tuple(pair)
    return out


def young_jobs(slit_path, overrides, a_values, workdir, steps):
    """{A_sw: (bottom-film job, both-films job)}: the slit runs of the Young route."""
    out = {}
    for a in a_values:
        pair = []
        for film in ("bottom", "both"):
            args = _args(slit_path, overrides, f"wetting.A_sw={a!r}", f"geometry.film={film!r}")
            pair.append(Job(f"A_sw = {a:g}, film on {film}", workdir / f"young_A_sw_{a:+.2f}_{film}.h5", args,
                            steps))
        out[a] = tuple(pair)
    return out


def _check_scene(path, overrides, kind):
    scene = scenes.parse(scenes.load_text(path), origin=str(path),
                         overrides=list(overrides) + [("wetting", "A_sw", DEFAULT_A_SW[0])])
    if scene.geometry.kind != kind:
        raise SceneError(f"{path}: calibrate needs a {kind} scene here, not {scene.geometry.kind!r}")
    return scene


def _included(paths, scene):
    """{A_sw: {"advancing": [results], "receding": [results]}} of finished droplet runs of
    the same liquid and wall model (their friction may differ: it changes the dynamics,
    not the angle), each taken as the side its start says (a start steeper than its
    angle spreads)."""
    out = {}
    for p in paths:
        with output.open_run(p) as h5:
            other = scenes.of_run(h5, p)
        for k in calibration.LIQUID_KEYS:
            if other.fluid[k] != scene.fluid[k]:
                raise SceneError(f"--include {p}: made with fluid.{k} = {other.fluid[k]!r}, the sweep has "
                                 f"{scene.fluid[k]!r}")
        for k in ("model", "density"):   # what sets the angle (friction changes the dynamics only)
            if other.walls[k] != scene.walls[k]:
                raise SceneError(f"--include {p}: made on walls.{k} = {other.walls[k]!r}, the sweep's is "
                                 f"{scene.walls[k]!r}")
        r = _analysis(p, other.run.equilibration)
        r["included"] = str(p)
        theta = 0.0 if r["film"] else r["contact_angle"]
        side = "advancing" if other.geometry.initial_angle > theta else "receding"
        out.setdefault(r["A_sw"], {"advancing": [], "receding": []})[side].append(r)
    return out


def _base_points(name, scene, measured):
    """The points of table `name` (same liquid and walls as `scene`) at A_sw values other
    than `measured` (within 1e-6), as droplet_point/young_point dicts; and the table."""
    path = calibration.find(name)
    table = calibration.load(name)
    for k in calibration.LIQUID_KEYS:
        if table.liquid.get(k) != scene.fluid[k]:
            raise CommandError(f"--base {path}: made with fluid.{k} = {table.liquid.get(k)!r}, the runs have "
                               f"{scene.fluid[k]!r}")
    if table.walls.get("model") != scene.walls.model or (
            scene.walls.model == "smooth" and table.walls.get("density") != scene.walls.density):
        raise CommandError(f"--base {path}: made on walls {table.walls}, the runs' are model "
                           f"{scene.walls.model!r}, density {scene.walls.density!r}")
    whole = scenes.read_toml(path, CommandError, f"--base: no table {path}")
    raw = whole["points"]
    n = len(raw["A_sw"])
    nan = float("nan")
    out = []
    for i in range(n):
        a = float(raw["A_sw"][i])
        if any(abs(a - m) < 1e-6 for m in measured):
            continue
        p = {c: (raw[c][i] if c in raw else (nan if c != "method" else "droplet")) for c in COLUMNS}
        p = {c: (v if c == "method" else float(v)) for c, v in p.items()}
        out.append(p)
    return out, table, path, whole.get("surface_tension", {}).get("source", "not given")


def _analysis(path, discard):
    """The JSON dict of a droplet or slit run's analysis (dpdbridge.load)."""
    return api.load(path, discard=discard).to_dict()


def main(args):
    log = logger(args.quiet)
    overrides = list(args.set or [])
    out = Path(args.out)
    if out.suffix != ".toml":
        raise CommandError(f"--out {out}: must end in .toml")
    if not out.parent.exists():
        raise CommandError(f"--out {out}: the folder {out.parent} does not exist")
    if args.young and not args.surface_tension:
        raise CommandError("--young: the Young route needs the liquid's --surface-tension VALUE ERR")
    scene = _check_scene(Path(args.scene), overrides, "droplet")
    steps = args.steps or scene.run.steps
    a_values = sorted(args.A_sw if args.A_sw is not None else DEFAULT_A_SW)
    workdir = Path(args.workdir) if args.workdir else out.with_suffix("").with_name(out.stem + "_runs")
    drops = droplet_jobs(args.scene, overrides, a_values, workdir, steps, args.spread_from, args.retract_from)
    youngs = {}
    if args.young:
        slit_scene = _check_scene(Path(args.slit_scene), overrides, "slit")
        youngs = young_jobs(args.slit_scene, overrides, sorted(args.young), workdir,
                            args.young_steps or slit_scene.run.steps)
    jobs = [j for pair in list(drops.values()) + list(youngs.values()) for j in pair]
    t0 = time.time()
    failed = run_jobs(jobs, args.jobs, log, desc="calibration runs", quiet=args.quiet, tolerate=True)
    wall = time.time() - t0
    for name, msg in failed.items():
        log(f"{name}: the run stopped ({msg}); left out")

    def result(job, discard):
        return None if job.name in failed else _analysis(job.path, discard)

    unconverged = []
    eq = scene.run.equilibration
    sides = _included(args.include or [], scene)
    for a, (spread, retract) in drops.items():
        ra, rr = result(spread, eq), result(retract, eq)
        got = sides.setdefault(a, {"advancing": [], "receding": []})
        got["advancing"] += [ra] if ra is not None else []
        got["receding"] += [rr] if rr is not None else []
    for a in sorted(sides):
        for side in ("advancing", "receding"):
            for r in sides[a][side]:
                log(f"A_sw = {a:7.2f} {side:10s}: " + ("film (complete wetting)" if r["film"] else
                    f"theta = {r['contact_angle']:6.2f} +- {r['contact_angle_err']:.2f} deg"
                    + ("  (still drifting: left out)" if r.get("converged") is False else "")
                    + (f"  ({r['included']})" if "included" in r else "")))
                if r.get("converged") is False:
                    unconverged.append((a, r["block_angles"][-1]))
    points = [droplet_point(s["advancing"], s["receding"]) for s in sides.values()]
    gamma, gamma_err = (args.surface_tension if args.surface_tension else (float("nan"), float("nan")))
    droplet_a = {p["A_sw"] for p in points if p is not None}
    overlap = {"A_sw": [], "theta_young": [], "theta_young_err": [], "theta_droplet": [], "theta_droplet_err": []}
    for a, (bottom, both) in youngs.items():
        rb, r2 = result(bottom, 0), result(both, 0)
        if rb is None or r2 is None:
            continue
        th, err, c, c_err = slit.young_angle(rb, r2, gamma, gamma_err)
        log(f"A_sw = {a:7.2f} Young route: cos theta = {c:.4f} +- {c_err:.4f}, theta = {th:.2f} +- {err:.2f} deg")
        if a in droplet_a:   # both routes: a check of one against the other, not a second point
            d = next(p for p in points if p is not None and p["A_sw"] == a)
            for k, v in (("A_sw", a), ("theta_young", th), ("theta_young_err", err), ("theta_droplet", d["theta"]),
                         ("theta_droplet_err", d["theta_err"])):
                overlap[k].append(v)
        else:
            points.append(young_point(a, th, err))
    base = None
    if args.base:
        measured = [p["A_sw"] for p in points if p is not None]
        for a in sorted(set(sides) - set(measured)):
            log(f"--base: the runs at A_sw = {a:g} give no point (see above); the base table's point there, if "
                "it has one, is kept")
        kept, base_table, base_path, st_source = _base_points(args.base, scene, measured)
        base = {"path": base_path, "kept": len(kept), "table": base_table, "source": st_source}
        log(f"--base {base_path}: kept {len(kept)} of its {base_table.A_sw.size} points, replaced "
            f"{base_table.A_sw.size - len(kept)} by this invocation's")
        points += kept
    try:
        cols, pooled = fit_table(points)
    except ValueError as e:     # too few usable points: the user's to fix, not an internal error
        raise CommandError(f"--out {out}: {e}") from None
    if (pooled > 1).any():
        log(f"pooled {int(pooled.sum() - pooled.size)} point(s) into their neighbours to keep theta monotone")
    if len(cols["A_sw"]) < 2:   # a table calibration.load would refuse (and plot could not draw)
        raise CommandError(f"the angles of A_sw = {', '.join(f'{a:g}' for a in sorted(sides))} do not rise as A_sw "
                           "weakens: pooled into one point to keep theta monotone, and a table needs 2; space the "
                           "A_sw values wider or run longer (--steps)")
    fl = scene.fluid
    liquid = {k: fl[k] for k in calibration.LIQUID_KEYS}
    liquid["density"] = scene.geometry.density
    walls = {"model": scene.walls.model}
    if walls["model"] == "smooth":
        walls["density"] = scene.walls.density
    if args.surface_tension:
        st = (gamma, gamma_err, args.surface_tension_source)
    elif base is not None:          # the base table's, unless given anew
        st = (base["table"].surface_tension, base["table"].surface_tension_err, base["source"])
    else:
        st = (np.nan, np.nan, "not given")
    # the command line cli.main parsed (not sys.argv: a caller of cli.main([...]) has its own, and
    # options before the subcommand would shift it)
    command = "dpdbridge " + " ".join(shlex.quote(a) for a in getattr(args, "argv", sys.argv[1:]))
    every_run = [j.path for j in jobs] + [Path(p) for p in args.include or []]
    spent = [cost(p) for p in every_run]
    extra = {"runs": len(every_run), "steps_per_run": sorted({steps_done(p) for p in every_run}),
             "runs_per_point": [int(n) for n in pooled]}
    if all(c["cpu_s"] > 0 for c in spent):
        extra["cpu_seconds_all_runs"] = round(sum(c["cpu_s"] for c in spent), 1)
    if base is not None:
        extra["base_table"] = base["path"].name
        extra["base_points_kept"] = base["kept"]
        extra["base_command"] = base["table"].command.replace('"', "'")
    if overlap["A_sw"]:
        extra.update({f"young_check_{k}": v for k, v in overlap.items()})
    if unconverged:
        extra["unconverged_A_sw"] = [a for a, _ in unconverged]
        extra["unconverged_theta_last_block"] = [t for _, t in unconverged]
    out.write_text(calibration.dumps(cols, liquid, walls, st, command.replace('"', "'"), extra))
    png = out.with_suffix(".png")
    title = f"{out.name}: {walls['model']} walls, {extra['runs']} runs"
    if base is not None:
        title += f" and {base['kept']} points of {base['path'].name}"
    plot(cols, png, title, unconverged,
         list(zip(overlap["A_sw"], overlap["theta_young"], overlap["theta_young_err"])))
    th = np.array(cols["theta"])
    log(f"wrote {out} and {png} ({th.size} points, theta {th.min():.1f}..{th.max():.1f} deg; this invocation "
        f"took {wall:.0f} s wall)")
    return 0
