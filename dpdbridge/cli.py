"""The `dpdbridge` command line."""

import argparse
import json
import math
import os
import sys
from pathlib import Path

from . import __version__
from . import scene as scenes
from .output import OutputError
from .simulation import RunError


class CLIError(Exception):
    """A one-line error for the user; exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CLIError(message)


def _load_scene(path, overrides):
    return scenes.parse(scenes.load_text(path), origin=str(path), overrides=overrides)


def _run_overrides(args):
    o = list(args.set or [])
    if args.steps is not None:
        o.append(("run", "steps", args.steps))
    if args.seed is not None:
        o.append(("run", "seed", args.seed))
    if args.threads is not None:
        o.append(("run", "threads", args.threads))
    return o


def _changed_keys(a, b):
    """The keys in which two resolved scenes differ, other than a run's length and threads."""
    return [f"{sec}.{k}" for sec in a for k in a[sec]
            if (sec, k) not in (("run", "steps"), ("run", "threads")) and a[sec][k] != b[sec].get(k)]


def cmd_run(args):
    from . import output, simulation

    overrides = _run_overrides(args)
    if args.resume:
        path = Path(args.resume)
        if args.output and Path(args.output) != path:
            raise CLIError(f"-o {args.output}: a resumed run goes on in its own file ({path}); leave out -o")
        with output.open_run(path) as h5:
            stored_text = h5["parameters"].attrs["scene"]
        stored = scenes.parse(stored_text, origin=f"{path}:/parameters/scene")
        if args.scene:
            scene = _load_scene(args.scene, overrides)
        else:
            scene = scenes.parse(stored_text, origin=f"{path}:/parameters/scene", overrides=overrides)
        changed = _changed_keys(scene, stored)
        if changed:
            raise CLIError(f"--resume {path}: {', '.join(changed)} differ(s) from the scene stored in the run "
                           "(only run.steps and run.threads may change)")
    else:
        if not args.scene:
            raise CLIError("run: give a SCENE.toml (or --resume RUN.h5)")
        scene = _load_scene(args.scene, overrides)
        path = Path(args.output) if args.output else Path(Path(args.scene).stem + ".h5")
        if path.exists() and not args.force:
            raise CLIError(f"{path}: exists; choose another -o/--output, --resume it, or pass --force to overwrite")
        if not path.parent.exists():
            raise CLIError(f"{path}: the folder {path.parent} does not exist")
        if not os.access(path.parent, os.W_OK):
            raise CLIError(f"{path}: the folder {path.parent} is not writable")
    log = (lambda *a, **k: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    sim = simulation.run(scene, path, resume=bool(args.resume), quiet=args.quiet, log=log)
    if not args.quiet:
        print(f"wrote {path} (step {sim.state.step})", file=sys.stderr)
    return 130 if sim.interrupted else 0


def cmd_check(args):
    scene = _load_scene(args.scene, list(args.set or []))
    if not args.quiet:
        steps = scene["run"]["steps"]
        if scene["geometry"]["kind"] == "bridge":
            from .shear import Protocol
            total = Protocol(scene).total
            steps = f"{total} steps (the shear protocol)" if steps is None else f"{min(steps, total)} steps"
        else:
            steps = f"{steps} steps"
        print(f"{args.scene}: ok ({scene['geometry']['kind']}, box {scene['box']['size']}, {steps})")
    return 0


def _json_default(x):
    return float(x)


def _finite_or_none(d):
    if isinstance(d, dict):
        return {k: _finite_or_none(v) for k, v in d.items()}
    if isinstance(d, float) and not math.isfinite(d):
        return None
    return d


def _run_kind(path):
    from . import output

    with output.open_run(path) as h5:
        text = h5["parameters"].attrs["scene"]
    return scenes.parse(text, origin=f"{path}:/parameters/scene")["geometry"]["kind"]


def cmd_analyze(args):
    kind = _run_kind(args.run)
    if kind == "droplet":
        from analysis import droplet as mod
    elif kind == "bridge":
        from analysis import bridge as mod
    else:
        from analysis import liquid as mod
    try:
        result = mod.analyze(args.run, discard=args.discard)
    except ValueError as e:
        raise CLIError(str(e)) from None
    if args.json:
        print(json.dumps(_finite_or_none(result), indent=2, default=_json_default))
    else:
        print(mod.format_summary(result))
    if getattr(args, "plot", None):
        if kind != "bridge":
            raise CLIError(f"--plot: figures are made for bridge runs, {args.run} is a {kind} run")
        from analysis import bridge_figures
        for f in bridge_figures.plot(result, args.plot):
            print(f"wrote {f}", file=sys.stderr)
    return 0


def cmd_bench(args):
    from . import bench

    result = bench.run(args.particles, args.threads, args.kernel, args.steps, args.integrator, profile=args.profile)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(bench.format_result(result))
    return 0


def build_parser():
    p = _Parser(prog="dpdbridge", description="Many-body DPD of capillary liquid bridges.")
    p.add_argument("--version", action="version", version=f"dpdbridge {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("run", help="run a scene")
    r.add_argument("scene", nargs="?", help="scene file (TOML)")
    r.add_argument("-o", "--output", help="output file (default: SCENE.h5 in the current folder)")
    r.add_argument("--steps", type=int, help="total number of steps (run.steps)")
    r.add_argument("--threads", type=int, help="numba threads (run.threads; 0: all cores)")
    r.add_argument("--seed", type=int, help="random seed (run.seed)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scene key, e.g. run.dt=0.005")
    r.add_argument("--resume", metavar="RUN.h5", help="continue this run up to --steps")
    r.add_argument("--force", action="store_true", help="overwrite an existing output")
    r.add_argument("--quiet", action="store_true", help="no progress bar or messages")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("check", help="validate a scene without running it")
    c.add_argument("scene")
    c.add_argument("--set", action="append", metavar="KEY=VALUE")
    c.add_argument("--quiet", action="store_true")
    c.set_defaults(func=cmd_check)

    a = sub.add_parser("analyze", help="summarise a run (bulk, slab, droplet or bridge)")
    a.add_argument("run", help="run output (HDF5)")
    a.add_argument("--json", action="store_true", help="machine-readable summary")
    a.add_argument("--discard", type=int, default=0, help="ignore samples before this step")
    a.add_argument("--plot", metavar="DIR", help="bridge runs: write the figures (PNG) into DIR")
    a.set_defaults(func=cmd_analyze)

    b = sub.add_parser("bench", help="throughput of the bulk liquid")
    b.add_argument("--particles", type=int, default=32000)
    b.add_argument("--threads", type=int, default=1)
    b.add_argument("--kernel", choices=("warren", "lucy"), default="warren")
    b.add_argument("--integrator", choices=("shardlow", "mvv"), default="shardlow")
    b.add_argument("--steps", type=int, default=0, help="timed steps (default: about 10 s of work)")
    b.add_argument("--profile", action="store_true", help="also time each kernel of the step (ns/particle)")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_bench)

    from . import calibrate, export, study
    calibrate.add_parser(sub)
    export.add_parser(sub)
    study.add_parser(sub)

    from analysis import compare_cli, model_cli
    model_cli.add_parser(sub)
    compare_cli.add_parser(sub)
    return p


def main(argv=None):
    parser = build_parser()
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        return args.func(args)
    except (CLIError, scenes.SceneError, OutputError) as e:
        if debug:
            raise
        print(f"dpdbridge: error: {e}", file=sys.stderr)
        return 2
    except RunError as e:  # the run started and had to stop; its output keeps what it finished
        if debug:
            raise
        print(f"dpdbridge: run stopped: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("dpdbridge: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug or an unforeseen input: one line, the traceback with --debug
        if debug:
            raise
        print(f"dpdbridge: internal error: {type(e).__name__}: {e} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
