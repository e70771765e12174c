"""``dpdbridge compare``: the seed paper's Table I for a set of bridge runs.

Interface for the ``dpdbridge`` CLI::

    from analysis import compare_cli
    compare_cli.add_parser(sub)      # sub = parser.add_subparsers(...)
    ...
    return compare_cli.run(args)     # -> exit status

Standalone: ``python -m analysis.compare_cli RUN.h5 [RUN.h5 ...] [--json] [--out T.md]``.

Per run: the contact angles theta_b-theta_t, the aspect ratio AR = h/L, the relative
error of the measured force against the model at the model's u_max (eq. 12) with its
uncertainty (block-averaged force error and the error of gamma), and the measured
against the model regime bounds u1, u2 (see :mod:`analysis.bridge`).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import bridge

PROG = "dpdbridge compare"

DESCRIPTION = """\
Compare bridge runs with the analytic model, as the seed paper's Table I does for its
Surface Evolver runs: per run theta_b-theta_t, AR = h/L, the relative error of
F/(gamma L) at the model's u_max (measured/model - 1, with its uncertainty from the
block-averaged force and the surface tension's error; '-' when the run did not reach
u_max), and the measured against the model's u1 = h cot theta_max and
u2 = h cot theta_min (measured: where each pad's wet length starts to fall), the mean
F/(gamma L) over the u-steps the model puts in R3 against -(cos theta_t + cos theta_b),
the paper's own Table I error (analytic model against Surface Evolver, in absolute
value) for the same pair and AR, and chi2/n of the measured force against the model over
the u-steps of each regime (about 1 where the model holds)."""

EPILOG = "example:  dpdbridge compare runs/65-50.h5 runs/60-60.h5 --out table1.md"

COLUMNS = ("run", "pad", "θb-θt [deg]", "AR = h/L", "rel. error at u_max [%]", "paper's SE error [%]",
           "u1 measured", "u1 model", "u2 measured", "u2 model", "R3 plateau F/(γW)", "-(cos θt + cos θb)",
           "χ²/n by model regime R1 · R2 · R3")

# The seed paper's Table I: |relative error| of the analytic F(u_max) against its Surface
# Evolver runs, in %, by theta_b-theta_t and AR = h/L (h0 = 25, 50, 100 um for L = 1 mm).
PAPER_TABLE_I = {
    "0-0": {1 / 40: 2.7, 1 / 20: 4.2, 1 / 10: 7.4},
    "65-10": {1 / 40: 2.8, 1 / 20: 5.5, 1 / 10: 16.0},
    "65-35": {1 / 40: 3.1, 1 / 20: 4.3, 1 / 10: 7.0},
    "50-50": {1 / 40: 3.2, 1 / 20: 5.4, 1 / 10: 3.7},
    "65-50": {1 / 40: 4.3, 1 / 20: 7.3, 1 / 10: 7.4},
    "65-80": {1 / 40: 8.6, 1 / 20: 14.7, 1 / 10: 17.1},
}


def paper_error(theta, ar):
    """The paper's Table I entry (%) for this pair at this AR (to 1 %), or None."""
    row = PAPER_TABLE_I.get(theta)
    if row is None:
        return None
    for a, e in row.items():
        if abs(ar / a - 1) < 0.01:
            return e
    return None


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("runs", nargs="+", metavar="RUN.h5", help="bridge runs to compare")
    p.add_argument("--json", action="store_true", help="print a JSON object instead of a table")
    p.add_argument("--out", default=None, metavar="TABLE.md",
                   help="also save the table as Markdown")
    p.add_argument("--discard", type=int, default=0, metavar="STEPS",
                   help="steps dropped at the start of each u-step's sampling window "
                        "(default 0)")


def _one_line_error(parser: argparse.ArgumentParser):
    def error(message):
        sys.stderr.write(f"{PROG}: error: {message}\n")
        sys.exit(2)
    parser.error = error
    return parser


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``compare`` subcommand on an argparse subparsers object."""
    p = subparsers.add_parser("compare", help="Table I analogue: bridge runs against the model",
                              description=DESCRIPTION, epilog=EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    p.set_defaults(func=run)
    return _one_line_error(p)


def build_parser() -> argparse.ArgumentParser:
    """The standalone parser (same options as the subcommand)."""
    p = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION, epilog=EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    return _one_line_error(p)


def _fail(msg: str) -> int:
    sys.stderr.write(f"{PROG}: error: {msg}\n")
    return 2


def table_row(result: dict) -> dict:
    """The Table I entries of one :func:`analysis.bridge.analyze` result."""
    r = result
    return {
        "file": r["file"], "pad": r["pad"], "confinement": r["confinement"],
        "theta": f"{r['theta_bottom']:g}-{r['theta_top']:g}",
        "theta_bottom": r["theta_bottom"], "theta_top": r["theta_top"],
        "L": r["L"], "h": r["h"], "AR": r["h"] / r["L"],
        "u_max_model": r["u_max_model"], "umax_reached": r["umax_reached"],
        "rel_err_at_umax": r["rel_err_at_umax"], "rel_err_at_umax_err": r["rel_err_at_umax_err"],
        "u1_measured": r["u1_measured"], "u1_model": r["u1_model"],
        "u2_measured": r["u2_measured"], "u2_model": r["u2_model"],
        "R3_plateau": r.get("R3_plateau"), "R3_plateau_err": r.get("R3_plateau_err"),
        "R3_plateau_model": r.get("R3_plateau_model"), "chi2_by_regime": r.get("chi2_by_regime") or {},
        "paper_SE_error_percent": paper_error(f"{r['theta_bottom']:g}-{r['theta_top']:g}", r["h"] / r["L"]),
    }


def _cell(x, fmt="{:.3g}"):
    return "-" if x is None else fmt.format(x)


def _chi2_cell(chi2: dict) -> str:
    """'8.4/8 · 5.8/6 · 11.3/8': chi2 against the model over the u-steps of each regime."""
    return " · ".join(f"{chi2[k][0]:.1f}/{chi2[k][1]}" if k in chi2 else "-" for k in ("R1", "R2", "R3"))


def markdown_table(rows: list[dict]) -> str:
    """The rows as an aligned Markdown table (lengths in r_c)."""
    body = []
    for row in rows:
        rel = "-" if row["rel_err_at_umax"] is None else \
            f"{100 * row['rel_err_at_umax']:+.1f} ± {100 * row['rel_err_at_umax_err']:.1f}"
        plat = "-" if row.get("R3_plateau") is None else f"{row['R3_plateau']:.3f} ± {row['R3_plateau_err']:.3f}"
        body.append((Path(row["file"]).name, row["pad"], row["theta"], f"{row['AR']:.3g}", rel,
                     _cell(row.get("paper_SE_error_percent"), "{:.1f}"),
                     _cell(row["u1_measured"]), _cell(row["u1_model"]),
                     _cell(row["u2_measured"]), _cell(row["u2_model"]), plat,
                     _cell(row.get("R3_plateau_model"), "{:.3f}"), _chi2_cell(row.get("chi2_by_regime") or {})))
    widths = [max(len(c), *(len(b[i]) for b in body)) for i, c in enumerate(COLUMNS)]
    line = (lambda cells: "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths)) + " |")
    out = [line(COLUMNS), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    out += [line(b) for b in body]
    return "\n".join(out) + "\n"


def run(args) -> int:
    """Run the ``compare`` subcommand on parsed ``args``; returns the exit status."""
    if args.discard < 0:
        return _fail(f"--discard must be >= 0 (got {args.discard})")
    rows = []
    for path in args.runs:
        try:
            rows.append(table_row(bridge.analyze(path, discard=args.discard)))
        except ValueError as exc:
            return _fail(str(exc))
    table = markdown_table(rows)
    if args.out:
        try:
            Path(args.out).write_text(table)
        except OSError as exc:
            return _fail(f"--out: cannot write {args.out}: {exc.strerror or exc}")
    if args.json:
        print(json.dumps({"runs": rows, "units": {"lengths": "r_c", "rel_err": "fraction"}}))
    else:
        sys.stdout.write(table)
        sys.stdout.write("relative error = measured/model - 1 of F/(gamma L) at the model's "
                         "u_max; u1, u2 in r_c (measured: where a pad's wet length starts "
                         "to fall)\n")
    return 0


def main(argv=None) -> int:
    """Standalone entry: ``python -m analysis.compare_cli RUN.h5 ...``."""
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
