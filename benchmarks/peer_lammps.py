"""Throughput of dpdbridge beside LAMMPS (pair_style mdpd, fix mvv/dpd) on the same bulk
liquid, measured in one session, interleaved so that both see the same machine load.

LAMMPS comes from PyPI in a venv of its own (not a dependency of dpdbridge):

    python3 -m venv lmp-venv && lmp-venv/bin/pip install "lammps[mpi]"
    python benchmarks/peer_lammps.py --lammps-venv lmp-venv [--particles 8000 32000 128000] [--repeats 3] [--kernel lucy]

For each N: LAMMPS on 1 and 2 MPI ranks (in.mdpd_bulk after in.mdpd_bulk_prep), dpdbridge
on 1 and 2 threads with both integrators; the median of --repeats runs of each, and the
ratios to LAMMPS at the same core count.  Writes a JSON file with every timing.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path


HERE = Path(__file__).resolve().parent / "lammps"


def lammps_env(venv):
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = str(Path(venv) / "lib") + ":" + env.get("LD_LIBRARY_PATH", "")
    env["PATH"] = str(Path(venv) / "bin") + ":" + env["PATH"]
    env["OMP_NUM_THREADS"] = "1"
    return env


def lammps_rate(venv, work, n, ranks, nsteps, prep_steps=500, skin=0.3):
    """Particle-steps/s from the 'Performance:' line (k- or Matom-step/s) of a timed in.mdpd_bulk run
    (its liquid equilibrated for prep_steps steps first, once per N, on 2 ranks)."""
    env = lammps_env(venv)
    if not (work / f"bulk_{n}.data").exists():
        subprocess.run(["mpirun", "-np", "2", "lmp", "-in", str(HERE / "in.mdpd_bulk_prep"), "-var", "N", str(n),
                        "-var", "neq", str(prep_steps), "-log", "none", "-screen", "none"], cwd=work, env=env,
                       check=True)
    cmd = ["lmp", "-in", str(HERE / "in.mdpd_bulk"), "-var", "N", str(n), "-var", "nsteps", str(nsteps),
           "-var", "skin", str(skin), "-log", "none"]
    if ranks > 1:
        cmd = ["mpirun", "-np", str(ranks)] + cmd
    out = subprocess.run(cmd, cwd=work, env=env, check=True, capture_output=True, text=True).stdout
    m = re.search(r"Performance:.*?([\d.]+) ([kM])atom-step/s", out)
    if not m:
        raise RuntimeError("no Performance line in LAMMPS output:\n" + out[-2000:])
    return float(m.group(1)) * (1e3 if m.group(2) == "k" else 1e6)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--lammps-venv", required=True)
    p.add_argument("--work", default="peer_work", help="folder for LAMMPS data files")
    p.add_argument("--particles", type=int, nargs="+", default=[8000, 32000, 128000])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--kernel", choices=["warren", "lucy"], default="warren",
                   help="dpdbridge's density kernel (LAMMPS mdpd/rhosum is always Lucy's)")
    p.add_argument("--out", default="peer_lammps.json")
    p.add_argument("--prep-steps", type=int, default=500,
                   help="LAMMPS steps that equilibrate each N's liquid before it is timed (default 500; the 1 M "
                        "liquid takes about 2 s a step on 2 cores)")
    p.add_argument("--steps", type=int, default=None,
                   help="timed LAMMPS steps per run (default: 4e6 / N, at least 50)")
    p.add_argument("--skin", type=float, default=None,
                   help="dpdbridge's neighbour-list skin (run.skin; default: its own default)")
    p.add_argument("--lammps-skin", type=float, default=0.3,
                   help="LAMMPS' neighbor skin (default 0.3, LAMMPS' own for lj units)")
    args = p.parse_args(argv)
    work = Path(args.work)
    work.mkdir(exist_ok=True)
    rows = []
    skin = [] if args.skin is None else ["--set", f"run.skin={args.skin}"]
    for n in args.particles:
        nsteps = args.steps or max(50, int(4e6 / n))  # a few seconds of LAMMPS time per run
        runs = {}
        for _ in range(args.repeats):
            for ranks in (1, 2):
                runs.setdefault(f"lammps_np{ranks}", []).append(
                    lammps_rate(args.lammps_venv, work, n, ranks, nsteps, args.prep_steps, args.lammps_skin))
                for integ in ("mvv", "shardlow"):
                    # dpdbridge's 5 timed chunks of at least 8 steps each, so that every
                    # chunk holds list rebuilds as LAMMPS' timing does
                    r = subprocess.run([sys.executable, "-m", "dpdbridge.commands.cli", "bench", "--particles", str(n),
                                        "--threads", str(ranks), "--integrator", integ, "--kernel", args.kernel,
                                        "--steps", str(max(nsteps, 40)), "--json"] + skin,
                                       check=True, capture_output=True, text=True).stdout
                    r = json.loads(r)
                    runs.setdefault(f"dpdbridge_{integ}_t{ranks}", []).append(r["particle_steps_per_s"])
                    skin_used = r["skin"]
        med = {k: statistics.median(v) for k, v in runs.items()}
        row = {"particles": n, "kernel": args.kernel, "skin": skin_used, "lammps_skin": args.lammps_skin,
               "median": med, "runs": runs}
        for integ in ("mvv", "shardlow"):
            for t in (1, 2):
                row[f"ratio_{integ}_t{t}"] = med[f"dpdbridge_{integ}_t{t}"] / med[f"lammps_np{t}"]
        rows.append(row)
        print(f"N={n} ({args.kernel}): " + ", ".join(f"{k} {v / 1e6:.3f} M/s" for k, v in med.items()), flush=True)
        print("   ratios to LAMMPS at the same core count: " +
              ", ".join(f"{k[6:]} {v:.2f}" for k, v in row.items() if k.startswith("ratio")), flush=True)
    Path(args.out).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
