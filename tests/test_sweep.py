"""Sweeps on Dask: the sweep file, the runner (a worker killed mid-run, a resumed sweep, a
failed run) and the Table I sweep.  The runs are tiny bulk boxes on a LocalCluster (a
SLURM or PBS cluster is reached through dask-jobqueue, which is not tested here)."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import psutil
import pytest

from dpdbridge import INPUTS, derived, scene as scenes
from dpdbridge.commands import cli, sweep, sweepfile
from dpdbridge.commands.errors import CommandError
from dpdbridge.errors import SceneError

BULK = """
[box]
size = [5.0, 5.0, 5.0]
[run]
steps = 100
[output]
every = 10
checkpoint = 50
observables = ["temperature", "pressure_tensor"]
"""
STEPS = 1000
SWEEP = f"""
base = "bulk.toml"
[set]
"run.steps" = {STEPS}
[vary]
"run.seed" = [1, 2, 3]
"""
# what `dpdbridge run bulk.toml` is given for each run of SWEEP
SETS = {f"seed-{s}": ["--set", f"run.steps={STEPS}", "--set", f"run.seed={s}"] for s in (1, 2, 3)}


def _sweep(folder, out, *extra):
    return subprocess.Popen([sys.executable, "-m", "dpdbridge", "sweep", str(folder / "sweep.toml"), "--out",
                             str(out), "--jobs", "2", "--quiet", *extra], stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, NUMBA_NUM_THREADS="1"))


def _writer(path, resume=False):
    """The `dpdbridge run` process writing `path` (a fresh run or a resume), or None."""
    for p in psutil.process_iter(["cmdline"]):
        cmd = p.info["cmdline"] or []
        if str(path) in cmd and "dpdbridge" in cmd and ("--resume" in cmd) == resume:
            return p
    return None


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as h5:
        for group in ("particles", "series"):
            h5[group].visititems(lambda name, obj: out.__setitem__(f"{group}/{name}", obj[()])
                                 if isinstance(obj, h5py.Dataset) else None)
    return out


@pytest.fixture(scope="module")
def killed_sweep(tmp_path_factory):
    """SWEEP on two workers, the worker of the first run past step 200 killed with SIGKILL."""
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "bulk.toml").write_text(BULK)
    (folder / "sweep.toml").write_text(SWEEP)
    out = folder / "out"
    proc = _sweep(folder, out)
    paths = [out / f"{name}.h5" for name in SETS]
    killed, deadline = None, time.time() + 120
    while killed is None and proc.poll() is None and time.time() < deadline:
        for path in paths:
            child = _writer(path)
            if child is not None and 200 <= sweep.steps_done(path) < STEPS:
                worker = child.parent()
                killed = (path, sweep.steps_done(path), child, worker.pid)
                worker.send_signal(signal.SIGKILL)
                break
        time.sleep(0.05)
    resumed = None
    while killed is not None and resumed is None and proc.poll() is None and time.time() < deadline:
        resumed = _writer(killed[0], resume=True)
        time.sleep(0.05)
    _, err = proc.communicate(timeout=max(deadline - time.time(), 1))
    return folder, out, proc.returncode, err, killed, resumed


def test_a_sweep_survives_a_killed_worker_bit_for_bit(killed_sweep, tmp_path):
    folder, out, rc, err, killed, resumed = killed_sweep
    assert rc == 0, err
    assert killed is not None, "no run was caught mid-run"
    path, step, child, _ = killed
    assert 200 <= step < STEPS
    assert not child.is_running() or child.status() == psutil.STATUS_ZOMBIE   # its run died with it
    assert resumed is not None, "the retried task did not resume the killed run"
    rows = json.loads((out / "sweep.json").read_text())["runs"]
    assert [r["name"] for r in rows] == list(SETS)
    assert all(r["status"] == "done" and r["cpu_s"] > 0 and r["wall_s"] > 0 for r in rows)
    assert rows[0]["set"] == {"run.steps": STEPS, "run.seed": 1} and rows[0]["path"] == str(out / "seed-1.h5")
    for name, sets in SETS.items():
        straight = tmp_path / f"{name}.h5"
        assert cli.main(["run", str(folder / "bulk.toml"), *sets, "-o", str(straight), "--quiet"]) == 0
        a, b = _datasets(out / f"{name}.h5"), _datasets(straight)
        assert a.keys() == b.keys() and "particles/all/position/value" in a
        assert all(np.array_equal(a[k], b[k]) for k in a), name


def test_a_resumed_sweep_skips_finished_runs(killed_sweep):
    folder, out, rc, _, _, _ = killed_sweep
    assert rc == 0
    before = {p.name: (p.stat().st_mtime_ns, sweep.cost(p)) for p in out.glob("*.h5")}
    proc = _sweep(folder, out)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert {p.name: (p.stat().st_mtime_ns, sweep.cost(p)) for p in out.glob("*.h5")} == before
    assert all(r["status"] == "done" for r in json.loads((out / "sweep.json").read_text())["runs"])


def test_a_failed_run_is_reported_in_sweep_json(tmp_path, capsys):
    (tmp_path / "bulk.toml").write_text(BULK)
    (tmp_path / "sweep.toml").write_text('base = "bulk.toml"\n[vary]\n"run.dt" = [0.08]\n')
    assert cli.main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out"), "--quiet"]) == 3
    (row,) = json.loads((tmp_path / "out" / "sweep.json").read_text())["runs"]
    assert row["name"] == "dt-0.08" and row["status"] == "failed" and "reduce run.dt" in row["message"]
    assert "1 of 1 runs failed (dt-0.08)" in capsys.readouterr().err
    # without tolerate (dpdbridge calibrate) a failed run raises, naming it
    job = sweep.Job("again", tmp_path / "again.h5", [str(tmp_path / "bulk.toml"), "--set", "run.dt=0.08"], 100)
    with pytest.raises(RuntimeError, match="again: .*reduce run.dt"):
        sweep.run_jobs([job], 1, lambda m: None, quiet=True)


@pytest.mark.parametrize("text, key", [
    ('[vary]\n"run.seed" = [1]\n', "base"),
    ('base = "bulk.toml"\nvary = 3\n', "[vary]"),
    ('base = "bulk.toml"\n[vary]\n"run.seed" = 1\n', "run.seed"),
    ('base = "bulk.toml"\n[vary]\n"seed" = [1, 2]\n', "'seed'"),
    ('base = "bulk.toml"\n[set]\n"run.dtt" = 0.01\n', "run.dtt"),
    ('base = "bulk.toml"\n[set]\n"run.dt" = -0.01\n', "run.dt"),
    ('base = "bulk.toml"\n[set]\n"run.seed" = 1\n[vary]\n"run.seed" = [1, 2]\n', "run.seed"),
    ('base = "bulk.toml"\n[varry]\n"run.seed" = [1, 2]\n', "varry"),
    ('base = "nowhere.toml"\n', "base"),
])
def test_a_bad_sweep_file_is_one_line_naming_the_key(tmp_path, capsys, text, key):
    (tmp_path / "bulk.toml").write_text(BULK)
    (tmp_path / "sweep.toml").write_text(text)
    assert cli.main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and err.startswith("dpdbridge: error:"), err


def test_runs_are_the_runs_tables_times_the_product_of_vary(tmp_path):
    (tmp_path / "bulk.toml").write_text(BULK)
    (tmp_path / "sweep.toml").write_text(
        'base = "bulk.toml"\n[set]\n"run.steps" = 200\n[vary]\n"run.seed" = [1, 2]\n"run.dt" = [0.01, 0.005]\n'
        '[[runs]]\nname = "small"\n"box.size" = [5.0, 5.0, 5.0]\n[[runs]]\n"box.size" = [6.0, 5.0, 5.0]\n')
    runs = sweepfile.load(tmp_path / "sweep.toml").runs
    assert list(runs) == [f"{box}_seed-{s}_dt-{dt}" for box in ("small", "size-6.0x5.0x5.0")
                          for s in (1, 2) for dt in (0.01, 0.005)]
    assert runs["small_seed-2_dt-0.005"] == {"run.steps": 200, "box.size": [5.0, 5.0, 5.0], "run.seed": 2,
                                             "run.dt": 0.005}
    assert sweepfile.overrides(runs["small_seed-2_dt-0.005"]) == [
        "run.steps=200", "box.size=[5.0, 5.0, 5.0]", "run.seed=2", "run.dt=0.005"]


def test_the_table_i_sweep_is_the_shipped_scenes():
    """table1.toml gives the 18 strip scenes of inputs/paper exactly; on the default smooth
    walls every one resolves its angles; on particle walls those outside that table's
    calibrated range (0, 10 and 35 degrees) name its range.  table1_square.toml gives the
    six square ones."""
    sw = sweepfile.load(INPUTS / "paper" / "table1.toml")
    assert len(sw.runs) == 18
    base = scenes.load_text(sw.base)
    checked = []
    for name, values in sw.runs.items():
        sc = scenes.parse(base, overrides=sweepfile.overrides(values))
        assert sc == scenes.parse(scenes.load_text(INPUTS / "paper" / f"{name}.toml")), name
        derived.resolve(sc)
        try:
            derived.resolve(scenes.parse(base, overrides=sweepfile.overrides(values) + ["walls.model='particles'"]))
            checked.append(name.split("_")[1])
        except SceneError as e:
            assert "outside the calibrated range" in str(e)
    assert sorted(set(checked)) == ["50-50", "65-50", "65-80"] and len(checked) == 9
    # and the square pads' sweep, its six scenes at AR 1/10
    sq = sweepfile.load(INPUTS / "paper" / "table1_square.toml")
    assert len(sq.runs) == 6
    base = scenes.load_text(sq.base)
    for name, values in sq.runs.items():
        sc = scenes.parse(base, overrides=sweepfile.overrides(values))
        assert sc == scenes.parse(scenes.load_text(INPUTS / "paper" / f"{name}.toml")), name
        assert sc.geometry.pad == "square" and sc.geometry.L == 40.0 and sc.shear.gap == "free"
        derived.resolve(sc)


def test_compare_reads_the_runs_a_sweep_marks_done(tmp_path, capsys):
    (tmp_path / "bulk.toml").write_text(BULK)
    (tmp_path / "sweep.toml").write_text('base = "bulk.toml"\n[vary]\n"run.seed" = [1, 2]\n')
    with pytest.raises(CommandError, match="no such file"):
        sweepfile.done_paths(tmp_path / "sweep.toml", tmp_path)
    sweepfile.write_results(tmp_path, [
        {"name": "seed-1", "set": {"run.seed": 1}, "path": "a.h5", "status": "done", "cpu_s": 1.0, "wall_s": 1.0},
        {"name": "seed-2", "set": {"run.seed": 2}, "path": "b.h5", "status": "failed", "cpu_s": 1.0,
         "wall_s": 1.0, "message": "stopped"}])
    assert sweepfile.done_paths(tmp_path / "sweep.toml", tmp_path) == (["a.h5"], ["seed-2 (failed)"])
    (tmp_path / "sweep.toml").write_text('base = "bulk.toml"\n[vary]\n"run.seed" = [3]\n')
    assert cli.main(["compare", "--sweep", str(tmp_path / "sweep.toml"), str(tmp_path)]) == 2
    assert "has no run 'seed-3'" in capsys.readouterr().err


def test_a_batch_cluster_without_dask_jobqueue_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask_jobqueue", None)
    with pytest.raises(CommandError, match=r'--cluster slurm needs dask-jobqueue: pip install "dpdbridge\[cluster\]"'):
        sweep._batch_cluster("slurm", {})


def test_a_batch_cluster_is_built_from_the_cluster_table():
    """The [cluster] table as dask-jobqueue's keywords, one single-threaded worker per batch
    job by default (the job is written, never submitted: there is no queue here)."""
    pytest.importorskip("dask_jobqueue")
    cluster = sweep._batch_cluster("slurm", {"memory": "2GB", "walltime": "02:00:00", "queue": "short"})
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert "#SBATCH -p short" in script and "#SBATCH -t 02:00:00" in script and "--nthreads 1" in script
    with pytest.raises(CommandError, match="memroy"):
        sweep._batch_cluster("pbs", {"memroy": "2GB"})
