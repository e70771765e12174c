"""``dpdbridge study accuracy``: what accuracy costs in time (CLI layer).

Runs the reference bridge scene once with long sampling (the converged reference) and
once per knob setting, in parallel processes (resumable: see sweep.py), then measures
each run's error against the reference and against the model, and its cost:

* errors: F/(gamma W) at the model's u_max, the mean F/(gamma W) over the stages the model
  puts in R3 (the plateau), and the measured u1, u2; each with its statistical error;
* cost: CPU seconds and wall seconds of the run, and per u step.

Writes DIR/study.json, DIR/study.md (the table) and DIR/pareto.png (error against CPU
seconds).  The estimator knob (full top force, conservative only, (F_top - F_bottom)/2)
costs nothing: it is read from the same runs.
"""

import json
import math
from pathlib import Path

import numpy as np

from . import scene as scenes
from .shear import Protocol
from .sweep import Job, cost, logger, run_jobs

# name: (knob, value shown, overrides)
VARIANTS = {
    # the converged reference: the knobs of the publication preset
    "reference": ("reference (= publication)", "sampling 15000", ["shear.sampling=15000",
                                                                  "shear.equilibration=1000"]),
    "sampling_1000": ("sampling per u", 1000, ["shear.sampling=1000"]),
    "sampling_2500": ("sampling per u", 2500, ["shear.sampling=2500"]),
    "standard": ("preset", "standard", ["run.fidelity='standard'"]),
    "draft": ("preset", "draft", ["run.fidelity='draft'"]),
    "dt_0.02": ("time step", 0.02, ["run.dt=0.02", "shear.sampling=2500", "shear.equilibration=250",
                                     "run.equilibration=1000"]),
    "dt_0.03": ("time step", 0.03, ["run.dt=0.03", "shear.sampling=1670", "shear.equilibration=170",
                                     "run.equilibration=670"]),
    "equilibration_0": ("equilibration per u", 0, ["shear.equilibration=0"]),
    "fast_move": ("pad velocity (not quasi-static)", 1.0, ["shear.move_velocity=1.0", "shear.equilibration=0"]),
}

DEFAULT_SCENE = Path(__file__).resolve().parents[1] / "inputs" / "study" / "reference.toml"


def _scene_for(scene_path, overrides):
    """The scene text of one run.  A preset only sets keys a scene leaves out, so for a
    preset run the reference scene's shear.sampling, shear.equilibration and run.dt lines
    are dropped and the preset decides them."""
    text = scenes.load_text(scene_path)
    if not any(o.startswith("run.fidelity=") for o in overrides):
        return text
    drop = {"shear": ("sampling", "equilibration"), "run": ("dt",)}
    keep, section = [], None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("[") and s.endswith("]"):
            section = s[1:-1].strip()
        elif "=" in s and s.split("=")[0].strip() in drop.get(section, ()):
            continue
        keep.append(line)
    return "\n".join(keep) + "\n"


def _plateau(r):
    F = np.array([np.nan if x is None else x for x in r["F_over_gammaL"]], dtype=float)
    E = np.array([np.nan if x is None else x for x in r["F_over_gammaL_err"]], dtype=float)
    sel = np.array([m == "R3" for m in r["regime_model"]]) & np.isfinite(F)
    if not sel.any():
        return float("nan"), float("nan")
    return float(F[sel].mean()), float(np.sqrt(np.sum(E[sel] ** 2)) / sel.sum())


def _val(x):
    return float("nan") if x is None else float(x)


def measure(results, costs):
    ref = results["reference"]
    ref_p, ref_pe = _plateau(ref)
    rows = []
    for name, r in results.items():
        knob, value, _ = VARIANTS[name]
        p, pe = _plateau(r)
        fu, fue = _val(r.get("F_over_gammaL_at_umax")), _val(r.get("F_over_gammaL_at_umax_err"))
        rfu, rfue = _val(ref.get("F_over_gammaL_at_umax")), _val(ref.get("F_over_gammaL_at_umax_err"))
        nu = max(1, len(r["u"]))
        rows.append({
            "name": name, "knob": knob, "value": value,
            "cpu_s": costs[name]["cpu_s"], "wall_s": costs[name]["wall_s"],
            "cpu_s_per_u": costs[name]["cpu_s"] / nu, "wall_s_per_u": costs[name]["wall_s"] / nu,
            "plateau": p, "plateau_err": pe,
            "plateau_error_vs_reference": p - ref_p if name != "reference" else 0.0,
            "plateau_error_vs_reference_err": math.hypot(pe, ref_pe) if name != "reference" else pe,
            "plateau_model": float(r["F_model_at_umax"]) if r.get("F_model_at_umax") is not None else float("nan"),
            "F_at_umax": fu, "F_at_umax_err": fue,
            "F_at_umax_error_vs_reference": fu - rfu if name != "reference" else 0.0,
            "F_at_umax_error_vs_reference_err": math.hypot(fue, rfue),
            "rel_err_at_umax_vs_model": _val(r.get("rel_err_at_umax")),
            "rel_err_at_umax_vs_model_err": _val(r.get("rel_err_at_umax_err")),
            "u1": _val(r.get("u1_measured")), "u2": _val(r.get("u2_measured")),
            "u1_model": _val(r.get("u1_model")), "u2_model": _val(r.get("u2_model")),
            "estimators": _estimators(r),
        })
    return rows


def _estimators(r):
    """Mean statistical error of F/(gamma W) per u for each force estimator of one run."""
    out = {}
    norm = r["surface_tension"] * r["length_normal"]
    for key, label in (("F_err", "antisymmetric"), ("F_conservative_err", "antisymmetric, conservative"),
                       ("F_top_err", "top, full"), ("F_top_conservative_err", "top, conservative")):
        if r.get(key) is not None:
            e = np.array([np.nan if x is None else x for x in r[key]], dtype=float)
            out[label] = float(np.nanmean(e) / norm)
    return out


def _fmt(x, e=None, p=3):
    if x is None or not np.isfinite(x):
        return "-"
    return f"{x:.{p}f}" + (f" +- {e:.{p}f}" if e is not None and np.isfinite(e) else "")


def table(rows):
    lines = ["| run | knob | value | CPU-s | wall-s | CPU-s per u | R3 plateau F/(gamma W) | error vs reference | "
             "F at u_max, error vs reference | rel. error vs model at u_max | u1 | u2 |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['knob']} | {r['value']} | {r['cpu_s']:.0f} | {r['wall_s']:.0f} | "
                     f"{r['cpu_s_per_u']:.1f} | {_fmt(r['plateau'], r['plateau_err'])} | "
                     f"{_fmt(r['plateau_error_vs_reference'], r['plateau_error_vs_reference_err'])} | "
                     f"{_fmt(r['F_at_umax_error_vs_reference'], r['F_at_umax_error_vs_reference_err'])} | "
                     f"{_fmt(100 * r['rel_err_at_umax_vs_model'], 100 * r['rel_err_at_umax_vs_model_err'], 1)} % | "
                     f"{_fmt(r['u1'], p=2)} | {_fmt(r['u2'], p=2)} |")
    m = rows[0]
    lines.append("")
    lines.append(f"model: u1 = {m['u1_model']:.2f}, u2 = {m['u2_model']:.2f}, R3 plateau "
                 f"-(cos theta_t + cos theta_b) = {m['plateau_model']:.3f}")
    lines.append("")
    lines.append("Force estimators (mean standard error of F/(gamma W) per u, same runs):")
    lines.append("")
    lines.append("| run | (F_top - F_bottom)/2 | the same, conservative | F_top, full | F_top, conservative |")
    lines.append("|---|---|---|---|---|")
    for r in rows:
        e = r["estimators"]
        lines.append(f"| {r['name']} | {_fmt(e.get('antisymmetric'))} | {_fmt(e.get('antisymmetric, conservative'))} | "
                     f"{_fmt(e.get('top, full'))} | {_fmt(e.get('top, conservative'))} |")
    return "\n".join(lines) + "\n"


def pareto(rows, path):
    """Two panels against CPU seconds: the statistical error of F/(gamma W) per u (what
    sampling buys), and the R3 plateau's difference from the reference (what the other
    knobs cost in bias, with its error bar)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.0, 4.4), constrained_layout=True)
    for r in rows:
        se = r["estimators"].get("antisymmetric")
        a1.plot(r["cpu_s"], se, "o")
        a1.annotate(r["name"], (r["cpu_s"], se), textcoords="offset points", xytext=(4, 3), fontsize=7)
        if r["name"] != "reference":
            d = r["plateau_error_vs_reference"]
            a2.errorbar(r["cpu_s"], d, yerr=r["plateau_error_vs_reference_err"], fmt="o", capsize=3)
            a2.annotate(r["name"], (r["cpu_s"], d), textcoords="offset points", xytext=(4, 3), fontsize=7)
    c = np.array([r["cpu_s"] for r in rows])
    ref = next(r for r in rows if r["name"] == "reference")
    x = np.geomspace(c.min() * 0.8, c.max() * 1.2, 50)
    a1.plot(x, ref["estimators"]["antisymmetric"] * np.sqrt(ref["cpu_s"] / x), ls="--", color="0.5", lw=1,
            label="error ~ CPU$^{-1/2}$ through the reference")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("CPU seconds of the run")
    a1.set_ylabel("standard error of F/(gamma W) per u")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3, which="both")
    a2.axhline(0, color="0.5", lw=1)
    a2.set_xscale("log")
    a2.set_xlabel("CPU seconds of the run")
    a2.set_ylabel("R3 plateau minus reference, F/(gamma W)")
    a2.grid(alpha=0.3)
    fig.suptitle("What accuracy costs (2-core machine, one thread per run)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(args):
    from analysis import bridge

    log = logger(args.quiet)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(VARIANTS)
    if "reference" not in names:
        names = ["reference"] + names
    # every run gets the wettability of the reference scene as A_sw, resolved here once: a
    # calibration table changed while the study runs must not give its runs different walls
    ref = scenes.parse(scenes.load_text(args.scene), origin=str(args.scene))
    walls = [f"wetting.A_sw_{k}={a!r}" for k, a in (("bottom", ref["fluid"]["solid_A"]["bottom"]),
                                                     ("top", ref["fluid"]["solid_A"]["top"]))]
    if "bottom_of" in ref["fluid"]["solid_A"]:
        walls.append(f"wetting.A_sw_of={ref['fluid']['solid_A']['bottom_of']!r}")
    jobs = []
    for name in names:
        if name not in VARIANTS:
            raise scenes.SceneError(f"--only {name}: not a study run; known: {', '.join(VARIANTS)}")
        overrides = VARIANTS[name][2] + walls
        text = _scene_for(args.scene, overrides)
        variant = out / f"{name}.toml"
        variant.write_text(text)
        scene = scenes.parse(text, origin=str(variant), overrides=overrides)
        args_run = [str(variant)] + [x for o in overrides for x in ("--set", o)]
        jobs.append(Job(name, out / f"{name}.h5", args_run, Protocol(scene).total))
    run_jobs(jobs, args.jobs, log, desc="study runs")
    results = {j.name: bridge.analyze(j.path) for j in jobs}
    rows = measure(results, {j.name: cost(j.path) for j in jobs})
    (out / "study.json").write_text(json.dumps(rows, indent=2, default=float))
    (out / "study.md").write_text(table(rows))
    pareto(rows, out / "pareto.png")
    print(table(rows))
    log(f"wrote {out / 'study.md'}, {out / 'study.json'} and {out / 'pareto.png'}")
    return 0


def add_parser(sub):
    s = sub.add_parser("study", help="accuracy against cost: the knobs of a bridge run, measured")
    s.add_argument("what", choices=("accuracy",))
    s.add_argument("--out", default="study", help="folder for the runs, the table and the plot")
    s.add_argument("--scene", default=str(DEFAULT_SCENE), help="reference scene (default: inputs/study/reference.toml)")
    s.add_argument("--only", nargs="+", metavar="RUN", help=f"only these runs (and the reference): {', '.join(VARIANTS)}")
    s.add_argument("--jobs", type=int, default=2, help="runs at a time (one thread each)")
    s.add_argument("--quiet", action="store_true")
    s.set_defaults(func=main)
    return s
