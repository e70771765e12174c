"""``dpdbridge compare``: the Table I analogue (`dpdbridge.analysis.compare`) of bridge runs (given,
or the runs of a sweep that its DIR/sweep.json marks done), as a Markdown table or JSON."""

import sys
from pathlib import Path

from dpdbridge.analysis.compare import combine_seeds, markdown_table, table_row

from .. import api, jsonsafe
from . import sweepfile
from .errors import CommandError


def main(args) -> int:
    if args.discard < 0:
        raise CommandError(f"--discard must be >= 0 (got {args.discard})")
    paths = list(args.runs)
    if args.sweep:
        done, left = sweepfile.done_paths(*args.sweep)
        if left:
            print(f"compare: left out the runs of {args.sweep[0]} not done: {', '.join(left)}", file=sys.stderr)
        paths += done
    if not paths:
        raise CommandError("give the bridge runs (RUN.h5 ...) or --sweep SWEEP.toml DIR with runs done")
    rows = []
    for path in paths:
        try:
            result = api.load(path, discard=args.discard)
            if not isinstance(result, api.BridgeResult):
                raise ValueError(f"{path}: not a quasi-static bridge run ({api.run_kind(path)[0]})")
            rows.append(table_row(result.to_dict()))
        except ValueError as exc:
            raise CommandError(str(exc)) from None
    rows = combine_seeds(rows)
    table = markdown_table(rows)
    if args.out:
        try:
            Path(args.out).write_text(table)
        except OSError as exc:
            raise CommandError(f"--out: cannot write {args.out}: {exc.strerror or exc}") from None
    if args.json:
        print(jsonsafe.dumps({"runs": rows, "units": {"lengths": "r_c", "rel_err": "fraction"}}))
    else:
        sys.stdout.write(table)
        sys.stdout.write("at the model's u_max (eq. 12): F/(gamma W) (W: a strip's width, a square pad's side L) "
                         "measured, in the exact statics of the run's own geometry and gap (strips; a square pad "
                         "has none), and in the model; X against Y = X/Y - 1 of F there. u1, u2 in r_c "
                         "(measured: where a pad's wet length starts to fall; statics: where its line leaves its "
                         "edge). Receding slide: how fast each pad's wet length falls where the statics has its "
                         "line off its edge (1: with the pad). Errors 1 s.e.: block-averaged, and for a cell run "
                         "with several seeds the larger of that and the seeds' scatter. u-steps beyond u_max are "
                         "outside the model.\n")
    return 0
