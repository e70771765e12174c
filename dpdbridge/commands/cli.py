"""The `dpdbridge` command line: every subcommand's arguments, and the dispatch.

Each subcommand's work is in a module of its own (`dpdbridge.commands.<module>.main`),
imported only when that subcommand runs: the engine's numba kernels take about a second
to load and most commands do not need them (`dpdbridge model`, `check`, `compare`,
`analyze` never load numba; tests/test_layers.py checks it).  Errors a user can fix are
one line on stderr with exit status 2; a run stopped by the engine's guards exits with 3.
"""

import argparse
import importlib
import os
import sys

from .. import INPUTS, __version__
from ..errors import CalibrationError, OutputError, RunError, SceneError
from .errors import CommandError

# subcommand -> module of dpdbridge.commands whose main(args) runs it
MODULES = {"alignment": "alignment", "run": "run", "check": "check", "analyze": "analyze", "bench": "bench", "calibrate": "calibrate",
           "compare": "compare", "export-xyz": "export", "model": "model", "scenes": "scenes", "study": "study",
           "sweep": "sweep"}

MODEL_DESCRIPTION = """\
Lateral capillary restoring force F(u) of a liquid bridge between two identical
pads (side L, gap h) whose top pad is displaced by u: the piecewise quasi-static
model of Mastrangeli et al., Microfluid. Nanofluid. 18, 695 (2015) (its eqs. 2-17).
Regimes: R1 full elastic (u <= u1 = h cot theta_max), R2 mixed
(u1 < u <= u2 = h cot theta_min), R3 full sliding; with --theta-of (chemical
confinement of the bottom pad) the overflow regimes R2of and R3of of eqs. 16-17.
F and k are printed as F/(gamma L) and k/(gamma L)."""

MODEL_EPILOG = """\
example:  dpdbridge model --L 1000 --h 25 --theta-b 65 --theta-t 50 --u 5 15 50
(L, h, u in um; u1 = 11.66, u2 = 20.98, u_max = 101.6 um as in the paper)"""

COMPARE_DESCRIPTION = """\
Compare bridge runs with the analytic model, as the paper's Table I does for its
Surface Evolver runs: per run theta_b-theta_t, AR = h/L, the relative error of
F/(gamma L) at the model's u_max (measured/model - 1, with its uncertainty from the
block-averaged force and the surface tension's error; '-' when the run did not reach
u_max), and the measured against the model's u1 = h cot theta_max and
u2 = h cot theta_min (measured: where each pad's wet length starts to fall), the mean
F/(gamma L) over the u-steps the model puts in R3 against -(cos theta_t + cos theta_b),
the paper's own Table I error (analytic model against Surface Evolver, in absolute
value) for the same pair and AR, chi2/n of the measured force against the model over
the u-steps of each regime (about 1 where the model holds), and how many u-steps lie
beyond the model's u_max (eq. 12), where the model no longer holds (an R3 plateau over
such u-steps says so)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise CommandError(message)


def _run_parsers(sub):
    r = sub.add_parser("run", help="run a scene")
    r.add_argument("scene", nargs="?", help="scene file (TOML), or the name of a shipped scene (dpdbridge scenes)")
    r.add_argument("-o", "--output", help="output file (default: SCENE.h5 in the current folder)")
    r.add_argument("--steps", type=int, help="total number of steps (run.steps)")
    r.add_argument("--threads", type=int, help="numba threads (run.threads; 0, the default: a share of the cores, counting the other dpdbridge runs on the machine)")
    r.add_argument("--seed", type=int, help="random seed (run.seed)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scene key, e.g. run.dt=0.005")
    r.add_argument("--resume", metavar="RUN.h5", help="continue this run up to --steps")
    r.add_argument("--force", action="store_true", help="overwrite an existing output")
    r.add_argument("--quiet", action="store_true", help="no progress bar or messages")

    c = sub.add_parser("check", help="validate a scene without running it")
    c.add_argument("scene", help="scene file (TOML), or the name of a shipped scene (dpdbridge scenes)")
    c.add_argument("--steps", type=int, help="total number of steps (run.steps), as `dpdbridge run --steps`")
    c.add_argument("--set", action="append", metavar="KEY=VALUE")
    c.add_argument("--quiet", action="store_true")

    a = sub.add_parser("analyze", help="summarise a run (bulk, slab, droplet or bridge)")
    a.add_argument("run", help="run output (HDF5)")
    a.add_argument("--json", action="store_true", help="machine-readable summary")
    a.add_argument("--discard", type=int, default=0, help="ignore samples before this step")
    a.add_argument("--plot", metavar="DIR", help="bridge runs: write the figures (PNG) into DIR")
    a.add_argument("--edge-radius", type=float, default=0.0, metavar="R",
                   help="strip bridges: set the run beside the capillary statics with the pads' edges rounded to "
                        "radius R (r_c) instead of sharp (default 0)")
    a.add_argument("--quasi-static", metavar="SWEEP.h5",
                   help="released-pad runs: a quasi-static sweep of the same bridge, whose measured F(u) drives "
                        "a second ODE of the alignment")

    e = sub.add_parser("export-xyz", help="write a run's frames as extended XYZ (OVITO)")
    e.add_argument("run", help="run output (HDF5)")
    e.add_argument("-o", "--output", help="XYZ file (default: RUN.xyz in the current folder)")
    e.add_argument("--every", type=int, default=1, help="write every N-th frame")
    e.add_argument("--force", action="store_true", help="overwrite an existing file")

    s = sub.add_parser("scenes", help="list the shipped scenes; `scenes copy NAME [DEST]` writes one out")
    ssub = s.add_subparsers(dest="scenes_command", metavar="copy", parser_class=_Parser)
    c = ssub.add_parser("copy", help="write a shipped scene into DEST (a folder or a file name)")
    c.add_argument("name", help="a name that `dpdbridge scenes` lists, e.g. quickstart")
    c.add_argument("dest", nargs="?", default=".", help="folder or file to write (default: the current folder)")
    c.add_argument("--force", action="store_true", help="overwrite an existing file")


def _workflow_parsers(sub):
    c = sub.add_parser("calibrate", help="contact angle against A_sw: droplets from both sides, and films")
    c.add_argument("--out", required=True, metavar="TABLE.toml", help="table to write (and TABLE.png)")
    c.add_argument("--scene", default=str(INPUTS / "droplet.toml"),
                   help="droplet scene (default: the shipped droplet.toml)")
    c.add_argument("--A-sw", dest="A_sw", type=float, nargs="*",
                   help="values to run as droplets (default: from beading to complete wetting on the default "
                        "smooth wall; give none for the Young route alone)")
    c.add_argument("--spread-from", type=float, default=120.0, metavar="DEG",
                   help="the spreading droplet's starting cap (the advancing angle; default 120)")
    c.add_argument("--retract-from", type=float, default=20.0, metavar="DEG",
                   help="the retracting droplet's starting cap, flatter than the angle to measure (the receding "
                        "angle; default 20)")
    c.add_argument("--young", type=float, nargs="+", metavar="A_SW",
                   help="values to run by the Young route (films in a slit; for angles too low for a droplet)")
    c.add_argument("--slit-scene", default=str(INPUTS / "slit.toml"),
                   help="slit scene of the Young route (default: the shipped slit.toml)")
    c.add_argument("--steps", type=int, help="steps per droplet run (default: the scene's run.steps)")
    c.add_argument("--young-steps", type=int, help="steps per slit run (default: the slit scene's run.steps)")
    c.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1), help="runs at a time (one thread each)")
    c.add_argument("--workdir", help="where the runs go (default: TABLE_runs/ next to the table)")
    c.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scene key in every run")
    c.add_argument("--include", nargs="+", metavar="RUN.h5",
                   help="finished droplet runs of the same liquid and walls to add to the table")
    c.add_argument("--base", metavar="TABLE.toml",
                   help="a table of the same liquid and walls whose points are kept, except at the A_sw values "
                        "this invocation measures (its runs and --include): a table corrected where new runs "
                        "were made")
    c.add_argument("--surface-tension", type=float, nargs=2, metavar=("VALUE", "ERR"),
                   help="the liquid's measured surface tension, stored with the table (the Young route needs it)")
    c.add_argument("--surface-tension-source", default="given on the command line")
    c.add_argument("--quiet", action="store_true")

    s = sub.add_parser("study", help="accuracy against cost: the knobs of a bridge run, measured")
    s.add_argument("what", choices=("accuracy",))
    s.add_argument("--out", default="study", help="folder for the runs, the table and the plot")
    s.add_argument("--scene", default=str(INPUTS / "study" / "reference.toml"),
                   help="reference scene (default: the shipped study/reference.toml)")
    s.add_argument("--only", nargs="+", metavar="RUN",
                   help="only these runs (and the reference); an unknown name lists the study's runs")
    s.add_argument("--jobs", type=int, default=2, help="runs at a time (one thread each)")
    s.add_argument("--budget", type=float, default=None, metavar="CPU_S",
                   help="run only the runs that fit in this many CPU seconds (the reference always; "
                        "costs predicted from the runs finished so far)")
    s.add_argument("--no-scan", action="store_true", help="skip the scan of where the time step breaks")
    s.add_argument("--quiet", action="store_true")

    w = sub.add_parser("sweep", help="many runs of one scene on Dask (this machine or a cluster), resumable",
                       epilog="the sweep file's format: inputs/README.md, 'Sweep files'")
    w.add_argument("sweep", metavar="SWEEP.toml", help="the sweep: a base scene and the --set values of each run")
    w.add_argument("--out", required=True, metavar="DIR", help="folder for DIR/NAME.h5 and DIR/sweep.json")
    w.add_argument("--jobs", type=int, metavar="N",
                   help="runs at a time, one thread each (default: the cores this process may use; with "
                        "--cluster, one batch job per run)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="run on this running Dask scheduler (tcp://host:8786)")
    w.add_argument("--cluster", choices=("slurm", "pbs"),
                   help="run on a dask-jobqueue cluster set up by the sweep file's [cluster] table")
    w.add_argument("--quiet", action="store_true", help="no progress bar or messages")

    al = sub.add_parser("alignment", help="self-alignment predicted from measured parts: the pull, the drag and "
                                          "the released run, on Dask, resumable",
                        epilog="the runs, the JSON keys and the figure: docs/alignment.md")
    al.add_argument("scene", metavar="SCENE.toml", help="a released bridge (shear.mode = 'released'), or the name of "
                    "a shipped one (self_alignment)")
    al.add_argument("--out", required=True, metavar="DIR",
                    help="folder for the runs (DIR/NAME.h5), their scenes, DIR/alignment.json and DIR/alignment.png")
    al.add_argument("--jobs", type=int, metavar="N", help="runs at a time, one thread each (default 2)")
    al.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="override a key of the released scene (and so of the runs derived from it)")
    al.add_argument("--velocities", type=float, nargs="+", metavar="V",
                    help="the drag runs' pad velocities (r_c/tau; default: 1/4, 1/2 and 1 x the released pad's "
                         "speed scale sqrt(|F3| u0 / M))")
    al.add_argument("--du", type=float, help="the driven sweep's u-step (default h/8)")
    al.add_argument("--sampling", type=int, default=2500, help="the driven sweep's sampling steps per u-step "
                    "(default 2500)")
    al.add_argument("--poiseuille-steps", type=int, metavar="N",
                    help="the viscosity run's steps (default: the shipped poiseuille scene's, 30,000)")
    al.add_argument("--quiet", action="store_true", help="no progress bar or messages")

    b = sub.add_parser("bench", help="throughput of the bulk liquid")
    b.add_argument("--particles", type=int, default=32000)
    b.add_argument("--threads", type=int, default=1)
    b.add_argument("--kernel", choices=("warren", "lucy"), default="warren")
    b.add_argument("--integrator", choices=("shardlow", "mvv"), default="shardlow")
    b.add_argument("--steps", type=int, default=0, help="timed steps (default: about 10 s of work)")
    b.add_argument("--profile", action="store_true", help="also time each kernel of the step (ns/particle)")
    b.add_argument("--scene", default=None, metavar="SCENE.toml",
                   help="time this scene's run instead, beside the bulk liquid of as many particles, with its "
                        "time by part (--particles, --kernel, --integrator and --profile are then the scene's)")
    b.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a key of the scene timed, e.g. run.skin=0.2 (the bulk liquid's, or --scene's)")
    b.add_argument("--against", type=int, default=0, metavar="N2",
                   help="time a bulk liquid of N2 particles beside that of --particles instead, in alternating "
                        "chunks of about 2 s (10 steps at least) in one process, and report the ratio of their rates round by round "
                        "(the cost's flatness in N on a machine whose speed swings)")
    b.add_argument("--against-threads", type=int, default=0, metavar="T2",
                   help="time the bulk liquid of --particles on T2 threads against --threads instead, in "
                        "alternating chunks of about 1.5 s in one process, beside a loop of pure arithmetic "
                        "timed in the same rounds (what the machine itself gives)")
    b.add_argument("--rounds", type=int, default=12,
                   help="with --against or --against-threads: rounds of one chunk each (default 12)")
    b.add_argument("--json", action="store_true")


def _model_parsers(sub):
    m = sub.add_parser("model", help="the analytic capillary-force model", description=MODEL_DESCRIPTION,
                       epilog=MODEL_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    m.add_argument("--L", type=float, required=True, metavar="L",
                   help="pad side length (any length unit; output uses the same)")
    m.add_argument("--h", type=float, required=True, metavar="H", help="gap between the pads (same unit as L)")
    m.add_argument("--theta-b", type=float, required=True, metavar="TB",
                   help="contact angle on the bottom pad [deg], 0 <= TB < 180 (the model assumes < 90)")
    m.add_argument("--theta-t", type=float, required=True, metavar="TT",
                   help="contact angle on the top pad [deg], 0 <= TT < 180 (the model assumes < 90)")
    m.add_argument("--theta-of", type=float, default=None, metavar="T",
                   help="chemical confinement of the bottom pad: contact angle [deg] of its surroundings, "
                        "90 < T < 180 (the paper's theta_b^of, eqs. 16-17). Default: topographic step "
                        "(overflow only flagged)")
    m.add_argument("--theta-of-top", type=float, default=None, metavar="T",
                   help="the same for the top pad's surroundings (not in the paper; give both for two "
                        "chemically confined pads)")
    m.add_argument("--u", type=float, nargs="+", default=None, metavar="U",
                   help="displacement(s) to evaluate (same unit as L), |U| < L. Default: N points on 0..u_max")
    m.add_argument("--n", type=int, default=201, metavar="N",
                   help="number of sample points when --u is not given (default 201)")
    m.add_argument("--json", action="store_true", help="print a JSON object instead of a table")
    m.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG of F/(gamma L) against u/h with u1, u2 marked")

    c = sub.add_parser("compare", help="Table I analogue: bridge runs against the model",
                       description=COMPARE_DESCRIPTION,
                       epilog="examples:  dpdbridge compare runs/65-50.h5 runs/60-60.h5 --out table1.md\n"
                              "           dpdbridge compare --sweep inputs/paper/table1.toml table1 --out table1.md",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("runs", nargs="*", metavar="RUN.h5", help="bridge runs to compare")
    c.add_argument("--sweep", nargs=2, metavar=("SWEEP.toml", "DIR"),
                   help="also the runs of this sweep that DIR/sweep.json marks done (dpdbridge sweep SWEEP.toml "
                        "--out DIR)")
    c.add_argument("--json", action="store_true", help="print a JSON object instead of a table")
    c.add_argument("--out", default=None, metavar="TABLE.md", help="also save the table as Markdown")
    c.add_argument("--discard", type=int, default=0, metavar="STEPS",
                   help="steps dropped at the start of each u-step's sampling window (default 0)")


def build_parser():
    p = _Parser(prog="dpdbridge", description="Many-body DPD of capillary liquid bridges.")
    p.add_argument("--version", action="version", version=f"dpdbridge {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _run_parsers(sub)
    _workflow_parsers(sub)
    _model_parsers(sub)
    return p


def main(argv=None):
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        # the command line as given, for what records it (calibrate writes it into its table)
        args.argv = list(sys.argv[1:] if argv is None else argv)
        if args.command is None:
            parser.print_help()
            return 2
        module = importlib.import_module(f"{__package__}.{MODULES[args.command]}")
        return module.main(args)
    except (CommandError, SceneError, CalibrationError, OutputError) as e:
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
        print("\ndpdbridge: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly, as other tools do
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 0
    except Exception as e:  # a bug or an unforeseen input: one line, the traceback with --debug
        if debug:
            raise
        print(f"dpdbridge: internal error: {type(e).__name__}: {e} (rerun with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
