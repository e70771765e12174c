"""``dpdbridge calibrate``: measure theta(A_sw) with a sweep of droplet runs (CLI layer).

Each A_sw is one run of the droplet scene (``inputs/droplet.toml`` by default) in its own
process, one thread each, several at a time; a run that exists is resumed (or skipped when
finished), so an interrupted sweep continues where it stopped.  Each run is analysed with
`analysis.droplet`, and the table (calibration.dumps) and a PNG of theta against A_sw with
the monotone PCHIP interpolant are written.
"""

import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from . import calibration, output, scene as scenes
from .sweep import cost, logger, steps_done

DEFAULT_A_SW = (-80.0, -70.0, -60.0, -52.0, -46.0, -40.0, -34.0, -28.0, -24.0, -20.0)


def run_sweep(scene_path, overrides, a_values, workdir, jobs, steps, log, quiet=False):
    """Run (or resume) one droplet run per A_sw; returns their output paths."""
    from .sweep import Job, run_jobs

    todo = []
    for a in a_values:
        args = [str(scene_path)] + [x for o in overrides for x in ("--set", o)] + ["--set", f"wetting.A_sw={a!r}"]
        todo.append(Job(f"A_sw = {a:g}", workdir / f"A_sw_{a:+.2f}.h5", args, steps))
    run_jobs(todo, jobs, log, desc="droplet runs", quiet=quiet)
    return [j.path for j in todo]


def _pool_adjacent_violators(A, th, err):
    """Weighted isotonic regression of theta on A_sw (Ayer et al., Ann. Math. Stat. 26,
    641, 1955): neighbours whose angles decrease are pooled into their weighted mean
    (weights 1/err^2), at their weighted mean A_sw, until the angles rise strictly.
    Returns the pooled points and, for each, how many runs it holds."""
    w = 1.0 / np.maximum(err, 1e-3) ** 2
    blocks = [[a, t, wt, 1] for a, t, wt in zip(A, th, w)]
    k = 0
    while k < len(blocks) - 1:
        if blocks[k + 1][1] <= blocks[k][1]:
            a0, t0, w0, n0 = blocks[k]
            a1, t1, w1, n1 = blocks.pop(k + 1)
            wt = w0 + w1
            blocks[k] = [(a0 * w0 + a1 * w1) / wt, (t0 * w0 + t1 * w1) / wt, wt, n0 + n1]
            k = max(k - 1, 0)
        else:
            k += 1
    b = np.array(blocks)
    return b[:, 0], b[:, 1], 1.0 / np.sqrt(b[:, 2]), b[:, 3].astype(int)


def fit_table(results):
    """Points for the table from droplet results sorted by A_sw: film runs (theta = 0) are
    kept only for the least attractive one (a film at A_sw says theta = 0 there and below);
    runs without a fitted angle, or whose angle still drifts (not converged), are dropped.
    Neighbours whose angles fall as A_sw weakens (equal within their scatter, or
    hysteresis) are pooled by weighted isotonic regression, so the table is monotone.
    Returns (A_sw, theta, theta_err, runs per point)."""
    rs = sorted(results, key=lambda r: r["A_sw"])
    films = [r for r in rs if r["film"]]
    keep = [films[-1]] if films else []
    keep += [r for r in rs if not r["film"] and np.isfinite(r["contact_angle"]) and r.get("converged") is not False]
    keep.sort(key=lambda r: r["A_sw"])
    if len(keep) < 2:
        raise ValueError(f"only {len(keep)} converged droplet run(s): a table needs 2; run longer (--steps)")
    A = np.array([r["A_sw"] for r in keep])
    th = np.array([r["contact_angle"] for r in keep])
    err = np.array([r["contact_angle_err"] if np.isfinite(r["contact_angle_err"]) else 1.0 for r in keep])
    return _pool_adjacent_violators(A, th, err)


def plot(A, th, err, fluid, path, title, unconverged=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.interpolate import PchipInterpolator

    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    a = np.linspace(A.min(), A.max(), 300)
    ax.plot(a, PchipInterpolator(A, th)(a), color="k", lw=1.5, label="PCHIP interpolant (the table)")
    ax.errorbar(A, th, yerr=err, fmt="o", color="tab:blue", capsize=3, label="droplet runs (1 s.e.)")
    if len(unconverged):
        ua, ut = np.array(unconverged).T
        ax.plot(ua, ut, "v", mfc="none", color="tab:red", label="not converged (last block; still spreading)")
    A_ll = fluid["A"] if not isinstance(fluid["A"], dict) else None
    if A_ll:
        c = np.clip(2 * a / A_ll - 1, -1, 1)
        ax.plot(a, np.degrees(np.arccos(c)), ls="--", color="0.5", lw=1,
                label=r"first guess $\cos\theta = 2A_{sw}/A_{ll} - 1$")
    ax.set_xlabel(r"$A_{sw}$ (wall-liquid amplitude)")
    ax.set_ylabel(r"contact angle $\theta$ (deg)")
    ax.set_ylim(0, 180)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(args):
    from analysis import droplet

    log = logger(args.quiet)
    scene_path = Path(args.scene)
    overrides = list(args.set or [])
    scene = scenes.parse(scenes.load_text(scene_path), origin=str(scene_path),
                         overrides=overrides + [("wetting", "A_sw", DEFAULT_A_SW[0])])
    if scene["geometry"]["kind"] != "droplet":
        raise scenes.SceneError(f"{scene_path}: calibrate needs a droplet scene, not {scene['geometry']['kind']!r}")
    steps = args.steps or scene["run"]["steps"]
    a_values = sorted(args.A_sw or DEFAULT_A_SW)
    out = Path(args.out)
    if out.suffix != ".toml":
        raise scenes.SceneError(f"--out {out}: must end in .toml")
    if not out.parent.exists():
        raise scenes.SceneError(f"--out {out}: the folder {out.parent} does not exist")
    workdir = Path(args.workdir) if args.workdir else out.with_suffix("").with_name(out.stem + "_runs")
    t0 = time.time()
    paths = run_sweep(scene_path, overrides, a_values, workdir, args.jobs, steps, log, quiet=args.quiet)
    wall = time.time() - t0
    results = [droplet.analyze(p, discard=scene["run"]["equilibration"]) for p in paths]
    for extra_run in args.include or []:
        with output.open_run(extra_run) as h5:
            other = scenes.parse(h5["parameters"].attrs["scene"], origin=f"{extra_run}:/parameters/scene")
        try:
            calibration.Table("", np.zeros(2), np.zeros(2), np.zeros(2),
                              {k: other["fluid"][k] for k in calibration.LIQUID_KEYS}, 0, 0, "").check_liquid(
                scene["fluid"], key=f"--include {extra_run}")
        except calibration.CalibrationError as e:
            raise scenes.SceneError(str(e)) from None
        r = droplet.analyze(extra_run, discard=other["run"]["equilibration"])
        r["included"] = str(extra_run)
        results.append(r)
    for r in results:
        log(f"A_sw = {r['A_sw']:7.2f}: " + ("film (complete wetting)" if r["film"] else
                                          f"theta = {r['contact_angle']:6.2f} +- {r['contact_angle_err']:.2f} deg")
            + ("  (not converged: dropped)" if r.get("converged") is False else ""))
    A, th, err, pooled = fit_table(results)
    if (pooled > 1).any():
        log(f"pooled {int(pooled.sum() - pooled.size)} run(s) into their neighbours to keep theta monotone: "
            + ", ".join(f"A_sw = {a:.2f}: {t:.2f} deg from {n} runs" for a, t, n in zip(A, th, pooled) if n > 1))
    fl = scene["fluid"]
    liquid = {k: fl[k] for k in calibration.LIQUID_KEYS}
    liquid["density"] = scene["geometry"]["density"]
    st = (args.surface_tension[0], args.surface_tension[1], args.surface_tension_source) \
        if args.surface_tension else (float("nan"), float("nan"), "not given")
    command = "dpdbridge calibrate " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 else \
        "dpdbridge calibrate"
    every_run = list(paths) + [Path(p) for p in args.include or []]
    spent = [cost(p) for p in every_run]
    extra = {"runs": len(every_run), "steps_per_run": sorted({steps_done(p) for p in every_run}),
             "runs_per_point": [int(n) for n in pooled]}
    if all(c["cpu_s"] > 0 for c in spent):  # known for runs made by a sweep (sweep.py records it)
        extra["cpu_seconds_all_runs"] = round(sum(c["cpu_s"] for c in spent), 1)
    drop = [r for r in results if r.get("converged") is False]
    if drop:
        # kept for the record: a spreading droplet's angle is an upper bound of the equilibrium one
        extra["unconverged_A_sw"] = [r["A_sw"] for r in drop]
        extra["unconverged_theta_last_block"] = [r["block_angles"][-1] for r in drop]
    out.write_text(calibration.dumps(A, th, err, liquid, st, command.replace('"', "'"), extra))
    png = out.with_suffix(".png")
    plot(A, th, err, fl, png, f"{out.name}: {len(every_run)} droplet runs of "
         f"{' or '.join(str(x) for x in extra['steps_per_run'])} steps",
         [(r["A_sw"], r["block_angles"][-1]) for r in drop])
    log(f"wrote {out} and {png} ({len(A)} points, theta {th.min():.1f}..{th.max():.1f} deg; this invocation "
        f"took {wall:.0f} s wall)")
    return 0


def add_parser(sub):
    c = sub.add_parser("calibrate", help="contact angle against A_sw: a sweep of droplet runs")
    c.add_argument("--out", required=True, metavar="TABLE.toml", help="table to write (and TABLE.png)")
    c.add_argument("--scene", default=str(calibration.TABLE_DIR.parent / "droplet.toml"),
                   help="droplet scene (default: inputs/droplet.toml)")
    c.add_argument("--A-sw", dest="A_sw", type=float, nargs="+", help=f"values to run (default {DEFAULT_A_SW})")
    c.add_argument("--steps", type=int, help="steps per run (default: the scene's run.steps)")
    c.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1), help="runs at a time (one thread each)")
    c.add_argument("--workdir", help="where the runs go (default: TABLE_runs/ next to the table)")
    c.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scene key in every run")
    c.add_argument("--include", nargs="+", metavar="RUN.h5",
                   help="finished droplet runs of the same liquid to add to the table (e.g. another sweep's, "
                        "started from another angle)")
    c.add_argument("--surface-tension", type=float, nargs=2, metavar=("VALUE", "ERR"),
                   help="the liquid's measured surface tension, stored with the table")
    c.add_argument("--surface-tension-source", default="given on the command line")
    c.add_argument("--quiet", action="store_true")
    c.set_defaults(func=main)
    return c
