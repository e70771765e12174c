"""``dpdbridge model``: evaluate the seed paper's analytic capillary-force model.

Interface for the ``dpdbridge`` CLI::

    from analysis import model_cli
    model_cli.add_parser(sub)      # sub = parser.add_subparsers(...)
    ...
    return model_cli.run(args)     # -> exit status

Standalone: ``python -m analysis.model_cli --L 1000 --h 25 --theta-b 65 --theta-t 50``.

Lengths in any one unit (the output uses the same); angles in degrees here (the
library :mod:`analysis.model` takes radians). Forces and stiffnesses are printed
divided by ``gamma L`` (per unit length of contact line).
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from . import model

PROG = "dpdbridge model"

DESCRIPTION = """\
Lateral capillary restoring force F(u) of a liquid bridge between two identical
pads (side L, gap h) whose top pad is displaced by u: the piecewise quasi-static
model of the seed paper (eqs. 2-17). Regimes: R1 full elastic (u <= u1 = h cot
theta_max), R2 mixed (u1 < u <= u2 = h cot theta_min), R3 full sliding; with
--theta-of (chemical confinement of the bottom pad) the overflow regimes R2of and
R3of of eqs. 16-17. F and k are printed as F/(gamma L) and k/(gamma L)."""

EPILOG = """\
example:  dpdbridge model --L 1000 --h 25 --theta-b 65 --theta-t 50 --u 5 15 50
(L, h, u in um; u1 = 11.66, u2 = 20.98, u_max = 101.6 um as in the paper)"""


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--L", type=float, required=True, metavar="L",
                   help="pad side length (any length unit; output uses the same)")
    p.add_argument("--h", type=float, required=True, metavar="H",
                   help="gap between the pads (same unit as L)")
    p.add_argument("--theta-b", type=float, required=True, metavar="TB",
                   help="contact angle on the bottom pad [deg], 0 <= TB < 180 "
                        "(the model assumes < 90)")
    p.add_argument("--theta-t", type=float, required=True, metavar="TT",
                   help="contact angle on the top pad [deg], 0 <= TT < 180 "
                        "(the model assumes < 90)")
    p.add_argument("--theta-of", type=float, default=None, metavar="T",
                   help="chemical confinement of the bottom pad: contact angle [deg] "
                        "of its surroundings, 90 < T < 180 (paper's theta_b^of, "
                        "eqs. 16-17). Default: topographic step (overflow only flagged)")
    p.add_argument("--theta-of-top", type=float, default=None, metavar="T",
                   help="the same for the top pad's surroundings (not in the paper; "
                        "give both for two chemically confined pads)")
    p.add_argument("--u", type=float, nargs="+", default=None, metavar="U",
                   help="displacement(s) to evaluate (same unit as L), |U| < L. "
                        "Default: N points on 0..u_max")
    p.add_argument("--n", type=int, default=201, metavar="N",
                   help="number of sample points when --u is not given (default 201)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON object instead of a table")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write a PNG of F/(gamma L) against u/h with u1, u2 marked")


def _one_line_error(parser: argparse.ArgumentParser):
    """Make argparse's own errors (bad float, missing option) a single stderr line."""
    def error(message):
        sys.stderr.write(f"{PROG}: error: {message}\n")
        sys.exit(2)
    parser.error = error  # instance attribute shadows the method
    return parser


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``model`` subcommand on an argparse subparsers object."""
    p = subparsers.add_parser(
        "model", help="analytic capillary-force model of the seed paper",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    p.set_defaults(func=run)
    return _one_line_error(p)


def _fail(msg: str) -> int:
    sys.stderr.write(f"{PROG}: error: {msg}\n")
    return 2


def _validate(args) -> str | None:
    def bad(x):
        return x is None or not math.isfinite(x)
    if bad(args.L) or args.L <= 0:
        return f"--L must be a positive length (got {args.L})"
    if bad(args.h) or args.h <= 0:
        return f"--h must be a positive length (got {args.h})"
    for opt, val in (("--theta-b", args.theta_b), ("--theta-t", args.theta_t)):
        if bad(val) or not (0.0 <= val < 180.0):
            return f"{opt} must be in [0, 180) degrees (got {val})"
    for opt, val in (("--theta-of", args.theta_of), ("--theta-of-top", args.theta_of_top)):
        if val is not None and (bad(val) or not (90.0 < val < 180.0)):
            return f"{opt} must be in (90, 180) degrees (got {val})"
    if args.u is not None:
        for val in args.u:
            if bad(val):
                return f"--u values must be finite (got {val})"
            if abs(val) >= args.L:
                return f"--u values must satisfy |u| < L = {args.L:g} (got {val:g})"
    if args.u is None and (args.n is None or args.n < 2):
        return f"--n must be >= 2 (got {args.n})"
    return None


def _fmt(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:.6g}"


def _table(c: model.ModelCurve, args) -> str:
    lines = []
    of = ""
    if args.theta_of is not None:
        of += f"  theta_of(bottom) = {args.theta_of:g} deg"
    if args.theta_of_top is not None:
        of += f"  theta_of(top) = {args.theta_of_top:g} deg"
    lines.append(f"L = {c.L:g}  h = {c.h:g}  theta_b = {args.theta_b:g} deg  "
                 f"theta_t = {args.theta_t:g} deg{of}")
    lines.append(f"u1 = {_fmt(c.u1)}  u2 = {_fmt(c.u2)}  u_max = {_fmt(c.u_max)}  "
                 f"(u1/h = {_fmt(c.u1 / c.h)}, u2/h = {_fmt(c.u2 / c.h)}, "
                 f"u_max/h = {_fmt(c.u_max / c.h)})")
    ofl = "yes" if c.overflow_free else f"no (overflow from u = {_fmt(c.u_of)})"
    lines.append(f"eq. 5 (theta_b + theta_t >= 90 deg): {'holds' if c.eq5[0] else 'violated'};"
                 f"  overflow-free: {ofl}")
    if not c.within_assumptions:
        lines.append("note: an angle >= 90 deg is outside the model's assumptions; "
                     "values are the formal continuation")
    hdr = (f"{'u':>12} {'u/h':>10} {'F/(gamma L)':>13} {'k/(gamma L)':>13} "
           f"{'E/(gamma L)':>13}  regime")
    lines.append(hdr)
    lines.append("-" * len(hdr))
    for i in range(c.u.size):
        flags = []
        if c.overflow[i]:
            flags.append("overflow")
        if c.beyond_u_max[i]:
            flags.append("u>u_max")
        lines.append(f"{c.u[i]:12.6g} {c.u[i] / c.h:10.4f} {c.F_over_gammaL[i]:13.6f} "
                     f"{c.k_over_gammaL[i]:13.6g} {c.E_over_gammaL[i]:13.6g}  "
                     f"{c.regime[i]:<6}{(' (' + ', '.join(flags) + ')') if flags else ''}"
                     .rstrip())
    lines.append("k/(gamma L) in 1/(unit of L); E/(gamma L) in unit of L, E(0) = 0")
    return "\n".join(lines)


def plot_curve(c: model.ModelCurve, path: str, title: str | None = None) -> None:
    """PNG of F/(gamma L) against u/h: the piecewise model, the regime formulas F1, F2,
    F3 continued over the whole range (as the paper's Fig. 4), and u1, u2, u_max."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = c.h
    umax_plot = 1.05 * (max(float(np.max(np.abs(c.u))), c.u_max) if c.u.size else c.u_max)
    x = np.linspace(0.0, umax_plot, 600)
    fig, ax = plt.subplots(figsize=(8.0, 4.2), constrained_layout=True)
    tb, tt = c.theta_b, c.theta_t
    ax.plot(x / h, model.F1(x, h), ls="--", lw=1, color="0.55", label=r"$F_1$ (purely elastic)")
    if math.isfinite(c.u1):
        ax.plot(x / h, model.F2(x, h, tb, tt), ls=":", lw=1, color="tab:orange",
                label=r"$F_2$ (mixed)")
    if math.isfinite(c.u2):
        ax.plot(x / h, model.F3(x, tb, tt), ls="-.", lw=1, color="tab:green",
                label=r"$F_3$ (full sliding)")
    if c.theta_of_b is not None and math.isfinite(c.u_of):
        ax.plot(x / h, model.F2of(x, h, c.theta_of_b), ls=":", lw=1, color="tab:brown",
                label=r"$F_2^{of}$ (eq. 16)")
        ax.plot(x / h, model.F3of(x, tb, c.theta_of_b), ls="-.", lw=1, color="tab:brown",
                label=r"$F_3^{of}$ (eq. 17)")
    xf = model.force(x, h, tb, tt, c.theta_of_b, c.theta_of_t)
    ax.plot(x / h, xf, color="k", lw=2, label="model, piecewise")
    if c.u.size <= 50:
        ax.plot(c.u / h, c.F_over_gammaL, "o", color="tab:blue", ms=4, label="requested u")
    for val, name, col in ((c.u1, "$u_1$", "tab:red"), (c.u2, "$u_2$", "tab:purple"),
                           (c.u_of, "$u_{of}$", "tab:brown")):
        if math.isfinite(val) and 0 <= val <= umax_plot:
            ax.axvline(val / h, color=col, lw=1)
            ax.text(val / h, 0.02, " " + name, color=col, transform=ax.get_xaxis_transform(),
                    ha="left", va="bottom")
    ax.axvline(c.u_max / h, color="0.3", lw=1, ls=(0, (1, 3)))
    ax.text(c.u_max / h, 0.02, "$u_{max}$ ", color="0.3", transform=ax.get_xaxis_transform(),
            ha="right", va="bottom")
    ax.set_xlabel("$u/h$")
    ax.set_ylabel(r"$F/(\gamma L)$")
    ax.set_xlim(0, umax_plot / h)
    ax.set_ylim(min(-2.1, float(np.min(xf)) - 0.05), max(0.05, float(np.max(xf)) + 0.05))
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    if title is None:
        title = (f"$L$ = {c.L:g}, $h$ = {c.h:g}, "
                 rf"$\theta_b$ = {np.degrees(tb):.4g}°, $\theta_t$ = {np.degrees(tt):.4g}°")
        for name, t in (("bottom", c.theta_of_b), ("top", c.theta_of_t)):
            if t is not None:
                title += rf", $\theta_{{of}}$({name}) = {np.degrees(t):.4g}°"
    ax.set_title(title, fontsize=10)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def run(args) -> int:
    """Run the ``model`` subcommand on parsed ``args``; returns the exit status."""
    msg = _validate(args)
    if msg:
        return _fail(msg)
    rad = (lambda d: None if d is None else math.radians(d))
    try:
        c = model.curve(args.L, args.h, rad(args.theta_b), rad(args.theta_t),
                        u=args.u, theta_of_b=rad(args.theta_of),
                        theta_of_t=rad(args.theta_of_top), n=args.n)
    except ValueError as exc:   # e.g. eq. 12 giving u_max <= 0 for angles near 180
        return _fail(f"--theta-b/--theta-t: {exc}" if "u_max" in str(exc) else str(exc))
    if not c.within_assumptions:
        sys.stderr.write(f"{PROG}: warning: an angle >= 90 deg is outside the model's "
                         "assumptions (0 <= theta < 90); values are the formal "
                         "continuation of the formulas\n")
    if args.plot:
        try:
            plot_curve(c, args.plot)
        except OSError as exc:
            return _fail(f"--plot: cannot write {args.plot}: {exc.strerror or exc}")
    if args.json:
        d = c.to_dict(degrees=True)
        # echo the angles as given (avoid deg -> rad -> deg rounding)
        d.update(theta_b_deg=args.theta_b, theta_t_deg=args.theta_t,
                 theta_of_bottom_deg=args.theta_of, theta_of_top_deg=args.theta_of_top)
        d["units"] = {"lengths": "unit of --L", "angles": "deg",
                      "F_over_gammaL": "dimensionless", "k_over_gammaL": "1/(unit of --L)",
                      "E_over_gammaL": "unit of --L, E(0) = 0"}
        print(json.dumps(d))
    else:
        print(_table(c, args))
    return 0


def main(argv=None) -> int:
    """Standalone entry: ``python -m analysis.model_cli ARGS`` (same options)."""
    p = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION, epilog=EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    _one_line_error(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
