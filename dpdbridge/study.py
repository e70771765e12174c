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
from .sweep import Job, cost, logger, run_jobs, steps_done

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
    # out and back through the same u: the return branch's difference from the outbound
    # one is the hysteresis, i.e. how far the standard protocol is from quasi-static
    "return": ("sweep", "out and back", ["shear.sweep='return'"]),
    # the same physical time per u as the reference scene (dt 0.01), in more, smaller steps
    "dt_0.005": ("time step", 0.005, ["run.dt=0.005", "shear.sampling=10000", "shear.equilibration=1000",
                                       "run.equilibration=4000"]),
    "dt_0.04": ("time step", 0.04, ["run.dt=0.04", "shear.sampling=1250", "shear.equilibration=130",
                                     "run.equilibration=500"]),
    # resolution: the same AR = 1/8 and u/h steps, the gap h resolved by more r_c (the
    # interface width stays about 1 r_c, so it is a smaller part of the meniscus)
    "h_6": ("resolution h/r_c", 6, ["geometry.h=6.0", "geometry.L=48.0", "box.size=[66.0, 4.0, 14.0]",
                                    "shear.du=0.75", "shear.u_end=6.0"]),
    "h_8": ("resolution h/r_c", 8, ["geometry.h=8.0", "geometry.L=64.0", "box.size=[86.0, 4.0, 16.0]",
                                    "shear.du=1.0", "shear.u_end=8.0"]),
    # the density kernel: LAMMPS' Lucy weight makes another liquid (denser, rho_l = 6.71,
    # gamma = 9.1), so its walls come from its own calibration (inputs/calibration/lucy.toml)
    "lucy": ("density kernel", "lucy", ["fluid.density_kernel='lucy'", "geometry.density=6.71",
                                        "wetting.calibration='lucy'"]),
}

# the time steps of the stability scan (where the integration breaks), and the physical
# time each one runs at u = 0
SCAN_DT = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08)
SCAN_TIME = 40.0
# CPU seconds per particle-step on the 2-core machine (one thread), from the study's
# first runs; only used to plan a --budget before any run of this study has finished
DEFAULT_RATE = 1.5e-6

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
    return _val(r.get("R3_plateau")), _val(r.get("R3_plateau_err"))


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
        ret = r.get("return") or {}
        nu = max(1, len(r["u"]) + len(ret.get("u", [])))   # u-steps run, both ways
        rows.append({
            "name": name, "knob": knob, "value": value,
            "cpu_s": costs[name]["cpu_s"], "wall_s": costs[name]["wall_s"],
            "cpu_s_per_u": costs[name]["cpu_s"] / nu, "wall_s_per_u": costs[name]["wall_s"] / nu,
            "plateau": p, "plateau_err": pe,
            "plateau_error_vs_reference": p - ref_p if name != "reference" else 0.0,
            "plateau_error_vs_reference_err": math.hypot(pe, ref_pe) if name != "reference" else pe,
            "plateau_model": _val(r.get("R3_plateau_model")),
            "plateau_error_vs_model": p - _val(r.get("R3_plateau_model")),
            "F_at_umax": fu, "F_at_umax_err": fue,
            "F_at_umax_error_vs_reference": fu - rfu if name != "reference" else 0.0,
            "F_at_umax_error_vs_reference_err": math.hypot(fue, rfue),
            "rel_err_at_umax_vs_model": _val(r.get("rel_err_at_umax")),
            "rel_err_at_umax_vs_model_err": _val(r.get("rel_err_at_umax_err")),
            "u1": _val(r.get("u1_measured")), "u2": _val(r.get("u2_measured")),
            "u1_model": _val(r.get("u1_model")), "u2_model": _val(r.get("u2_model")),
            "estimators": _estimators(r),
            "lines_vs_reference": _lines_vs(r, ref),
            "hysteresis_max": _val(ret.get("hysteresis_max")),
            "hysteresis_chi2": _val(ret.get("hysteresis_chi2")),
            "hysteresis_n": ret.get("hysteresis_n", 0),
            "hysteresis_mean": (None if ret.get("hysteresis_mean") is None
                                else [ret["hysteresis_mean"], ret["hysteresis_mean_err"]]),
        })
    return rows


def _lines_vs(r, ref):
    """RMS difference (r_c) of the four contact lines from the reference's, over the u both
    runs have (None when their u-steps differ, e.g. another resolution): how much the
    lines' positions depend on the knob, e.g. on the time given to each u."""
    if len(r["u"]) != len(ref["u"]) or not np.allclose(r["u"], ref["u"], atol=1e-6):
        return None
    d = []
    for k in r["contact_lines"]:
        a = np.array([np.nan if x is None else x for x in r["contact_lines"][k]], dtype=float)
        b = np.array([np.nan if x is None else x for x in ref["contact_lines"][k]], dtype=float)
        d.append(a - b)
    d = np.concatenate(d)
    d = d[np.isfinite(d)]
    return float(np.sqrt(np.mean(d * d))) if d.size else None


def particles(scene):
    """Particles of a bridge scene, about: the liquid L h W and two pads L W thick."""
    g = scene["geometry"]
    W = scene["box"]["size"][1] if g["pad"] == "strip" else g["L"]
    return int(g["density"] * (g["L"] * g["h"] * W + 2 * g["L"] * W * g["wall_thickness"]))


def stability_scan(scene_text, walls, dts=SCAN_DT, time_units=SCAN_TIME, log=print):
    """The reference bridge at rest (u = 0) at each time step for `time_units` of time:
    the fluid's kinetic temperature (mean over the second half, and its block error) or
    the step and message with which the engine's guards stopped it.  In-process, one
    thread; a few CPU seconds per dt."""
    import time as _time

    from analysis.blocking import block_average
    from .observables import Temperature
    from .simulation import RunError, Simulation

    temperature = Temperature()
    rows = []
    for dt in dts:
        sc = scenes.parse(scene_text, overrides=[f"run.dt={dt}", "shear.mode='none'", "run.steps=1000000"] + walls)
        t0 = _time.process_time()
        sim = Simulation(sc)
        n = int(round(time_units / dt))
        T, outcome = [], "stable"
        try:
            while sim.state.step < n:
                sim.advance(10)
                if sim.state.step > n // 2:
                    T.append(temperature.sample(sim, None))
        except RunError as e:
            outcome = str(e).split(";")[0]
        b = block_average(np.array(T)) if len(T) > 16 else None
        rows.append({"dt": dt, "steps": int(sim.state.step), "outcome": outcome,
                     "T": None if b is None else float(b.mean), "T_err": None if b is None else float(b.err),
                     "cpu_s": _time.process_time() - t0})
        log(f"stability dt = {dt:g}: {outcome}" + ("" if b is None else f", kT = {b.mean:.4f} +- {b.err:.4f}"))
    return rows


def stability_table(rows):
    lines = ["| dt | steps run | outcome | fluid kT (second half) | CPU-s |", "|---|---|---|---|---|"]
    for r in rows:
        T = "-" if r["T"] is None else f"{r['T']:.4f} +- {r['T_err']:.4f}"
        lines.append(f"| {r['dt']:g} | {r['steps']} | {r['outcome']} | {T} | {r['cpu_s']:.0f} |")
    return "\n".join(lines) + "\n"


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
             "minus model | F at u_max, error vs reference | rel. error vs model at u_max | u1 | u2 | "
             "contact lines vs reference (RMS, r_c) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['knob']} | {r['value']} | {r['cpu_s']:.0f} | {r['wall_s']:.0f} | "
                     f"{r['cpu_s_per_u']:.1f} | {_fmt(r['plateau'], r['plateau_err'])} | "
                     f"{_fmt(r['plateau_error_vs_reference'], r['plateau_error_vs_reference_err'])} | "
                     f"{_fmt(r['plateau_error_vs_model'])} | "
                     f"{_fmt(r['F_at_umax_error_vs_reference'], r['F_at_umax_error_vs_reference_err'])} | "
                     f"{_fmt(100 * r['rel_err_at_umax_vs_model'], 100 * r['rel_err_at_umax_vs_model_err'], 1)} % | "
                     f"{_fmt(r['u1'], p=2)} | {_fmt(r['u2'], p=2)} | "
                     f"{_fmt(_val(r['lines_vs_reference']), p=2)} |")
    m = rows[0]
    lines.append("")
    lines.append(f"model (reference's angles): u1 = {m['u1_model']:.2f}, u2 = {m['u2_model']:.2f}, R3 plateau "
                 f"-(cos theta_t + cos theta_b) = {m['plateau_model']:.3f}")
    for r in rows:
        if abs(r["plateau_model"] - m["plateau_model"]) > 5e-3 or abs(r["u1_model"] - m["u1_model"]) > 1e-2:
            lines.append(f"model for {r['name']} (its own h and calibrated angles): u1 = {r['u1_model']:.2f}, "
                         f"u2 = {r['u2_model']:.2f}, R3 plateau {r['plateau_model']:.3f}")
    for r in rows:
        if r["hysteresis_mean"] is not None:
            m, e = r["hysteresis_mean"]
            lines.append("")
            lines.append(f"{r['name']}: return minus outbound F/(gamma W) at the same u, mean over "
                         f"{r['hysteresis_n']} u: {m:+.3f} +- {e:.3f}; chi2 = {r['hysteresis_chi2']:.1f} for "
                         f"{r['hysteresis_n']} u; largest |difference| {r['hysteresis_max']:.3f}")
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
    sampling buys), and the R3 plateau's difference from the model with each run's own
    calibrated angles (with its error bar; the grey band is the reference's): a knob that
    biases the force moves its point off the band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11.0, 4.4), constrained_layout=True)
    ref = next(r for r in rows if r["name"] == "reference")
    d0, e0 = ref["plateau_error_vs_model"], ref["plateau_err"]
    if np.isfinite(d0):
        a2.axhspan(d0 - e0, d0 + e0, color="0.85", lw=0, label="reference +- 1 s.e.")
    for r in rows:
        se = r["estimators"].get("antisymmetric")
        a1.plot(r["cpu_s"], se, "o")
        a1.annotate(r["name"], (r["cpu_s"], se), textcoords="offset points", xytext=(4, 3), fontsize=7)
        d = r["plateau_error_vs_model"]
        if np.isfinite(d):
            a2.errorbar(r["cpu_s"], d, yerr=r["plateau_err"], fmt="o", capsize=3)
            a2.annotate(r["name"], (r["cpu_s"], d), textcoords="offset points", xytext=(4, 3), fontsize=7)
    c = np.array([r["cpu_s"] for r in rows])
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
    a2.set_ylabel("R3 plateau minus model -(cos θt + cos θb), F/(γW)")
    if np.isfinite(d0):
        a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.suptitle("What accuracy costs (2-core machine, one thread per run)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _walls(scene):
    """--set options giving a parsed bridge scene's walls as A_sw values."""
    A = scene["fluid"]["solid_A"]
    walls = [f"wetting.A_sw_{k}={A[k]!r}" for k in ("bottom", "top")]
    if "bottom_of" in A:
        walls.append(f"wetting.A_sw_of={A['bottom_of']!r}")
    return walls


def plan(jobs, budget, log):
    """The jobs that fit in `budget` CPU seconds, in the order given (the reference first):
    each job's cost is predicted from its particle-steps at the CPU seconds per
    particle-step of this study's finished runs (DEFAULT_RATE before any); the cost
    already spent on a job counts as spent.  Returns (kept, skipped names)."""
    done = [j for j in jobs if cost(j.path)["cpu_s"] > 0 and steps_done(j.path) >= j.steps]
    work = sum(j.steps * j.particles for j in done)
    rate = sum(cost(j.path)["cpu_s"] for j in done) / work if work else DEFAULT_RATE
    kept, skipped, used = [], [], 0.0
    for j in jobs:
        spent = cost(j.path)["cpu_s"]
        left = max(j.steps - steps_done(j.path), 0) * j.particles * rate
        if budget is not None and used + spent + left > budget and j.name != "reference":
            skipped.append(f"{j.name} (~{spent + left:.0f} CPU-s)")
            continue
        kept.append(j)
        used += spent + left
    log(f"study plan: {len(kept)} runs, about {used:.0f} CPU-s in all at {rate * 1e6:.2f} CPU-us per particle-step"
        + (f"; over the budget of {budget:g} CPU-s, left out: {', '.join(skipped)}" if skipped else ""))
    return kept, skipped


def main(args):
    from analysis import bridge

    log = logger(args.quiet)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(VARIANTS)
    if "reference" not in names:
        names = ["reference"] + names
    if args.budget is not None and args.budget <= 0:
        raise scenes.SceneError(f"--budget: must be > 0 CPU seconds (got {args.budget:g})")
    # every run gets the wettability of the reference scene as A_sw, resolved here once: a
    # calibration table changed while the study runs must not give its runs different walls
    # (a run of another liquid names its own calibration, and its walls are resolved from it)
    ref_text = scenes.load_text(args.scene)
    walls = _walls(scenes.parse(ref_text, origin=str(args.scene)))
    jobs = []
    for name in names:
        if name not in VARIANTS:
            raise scenes.SceneError(f"--only {name}: not a study run; known: {', '.join(VARIANTS)}")
        own = VARIANTS[name][2]
        if any(o.startswith("wetting.calibration=") for o in own):
            overrides = own + _walls(scenes.parse(ref_text, origin=str(args.scene), overrides=own))
        else:
            overrides = own + walls
        text = _scene_for(args.scene, overrides)
        variant = out / f"{name}.toml"
        variant.write_text(text)
        scene = scenes.parse(text, origin=str(variant), overrides=overrides)
        args_run = [str(variant)] + [x for o in overrides for x in ("--set", o)]
        jobs.append(Job(name, out / f"{name}.h5", args_run, Protocol(scene).total, particles(scene)))
    jobs, skipped = plan(jobs, args.budget, log)
    # a run the engine stops (a time step too large, say) is a result of the study, not a
    # failure of it: it is reported with the step and the message it stopped with
    failed = run_jobs(jobs, args.jobs, log, desc="study runs", quiet=args.quiet, tolerate=True)
    if "reference" in failed:
        raise RuntimeError(f"the reference run stopped: {failed['reference']}")
    done = [j for j in jobs if j.name not in failed]
    results = {j.name: bridge.analyze(j.path) for j in done}
    rows = measure(results, {j.name: cost(j.path) for j in done})
    report = table(rows)
    if failed:
        report += "\nRuns the engine stopped (kept up to their last checkpoint):\n\n" + "".join(
            f"- {k} ({VARIANTS[k][0]} = {VARIANTS[k][1]}, {cost(out / f'{k}.h5')['cpu_s']:.0f} CPU-s): "
            f"{v.removeprefix('dpdbridge: ')}\n" for k, v in failed.items())
    if skipped:
        report += f"\nLeft out by --budget {args.budget:g}: {', '.join(skipped)}\n"
    scan = None
    if not args.no_scan:
        scan_path = out / "stability.json"
        if scan_path.exists():
            scan = json.loads(scan_path.read_text())
        else:
            scan = stability_scan(ref_text, walls, log=log)
            scan_path.write_text(json.dumps(scan, indent=2))
        report += ("\nWhere the time step breaks: the reference bridge at rest for "
                   f"{SCAN_TIME:g} time units per dt\n\n" + stability_table(scan))
    (out / "study.json").write_text(json.dumps({"runs": rows, "stability": scan, "skipped": skipped,
                                                "stopped": failed},
                                               indent=2, default=float))
    (out / "study.md").write_text(report)
    pareto(rows, out / "pareto.png")
    print(report)
    log(f"wrote {out / 'study.md'}, {out / 'study.json'} and {out / 'pareto.png'}")
    return 0


def add_parser(sub):
    s = sub.add_parser("study", help="accuracy against cost: the knobs of a bridge run, measured")
    s.add_argument("what", choices=("accuracy",))
    s.add_argument("--out", default="study", help="folder for the runs, the table and the plot")
    s.add_argument("--scene", default=str(DEFAULT_SCENE), help="reference scene (default: inputs/study/reference.toml)")
    s.add_argument("--only", nargs="+", metavar="RUN", help=f"only these runs (and the reference): {', '.join(VARIANTS)}")
    s.add_argument("--jobs", type=int, default=2, help="runs at a time (one thread each)")
    s.add_argument("--budget", type=float, default=None, metavar="CPU_S",
                   help="run only the runs that fit in this many CPU seconds (the reference always; "
                        "costs predicted from the runs finished so far)")
    s.add_argument("--no-scan", action="store_true", help="skip the scan of where the time step breaks")
    s.add_argument("--quiet", action="store_true")
    s.set_defaults(func=main)
    return s
