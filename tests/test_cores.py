"""Sharing the cores among the dpdbridge runs on one machine (dpdbridge.cores)."""

import os
import signal
import subprocess
import sys
import time

import pytest

from dpdbridge import cores


@pytest.fixture
def two_cores(monkeypatch, tmp_path):
    """A 2-core machine whatever this one is; numba's thread count is recorded, not set."""
    monkeypatch.setattr(cores, "cores_available", lambda: 2)
    monkeypatch.setattr(cores, "machine_cores", lambda: 2)
    set_to = []
    monkeypatch.setattr(cores, "_set_threads", set_to.append)
    monkeypatch.setattr(cores, "_pool", lambda: 2)
    return tmp_path, set_to


def test_a_run_alone_takes_every_core_and_two_take_one_each(two_cores):
    folder, set_to = two_cores
    a = cores.CoreShare(0, interval=0.0, directory=str(folder))
    assert a.threads == 2 and set_to == [2]
    b = cores.CoreShare(0, interval=0.0, directory=str(folder))
    assert b.threads == 1 and b.others == 1
    assert a.poll() == 1 and set_to[-1] == 1  # the first run gives a core up
    b.close()
    assert a.poll() == 2 and set_to[-1] == 2  # and takes it back when alone
    a.close()
    assert os.listdir(folder) == []


def test_a_fixed_thread_count_is_kept_and_counted(two_cores):
    folder, _ = two_cores
    fixed = cores.CoreShare(1, interval=0.0, directory=str(folder))
    share = cores.CoreShare(0, interval=0.0, directory=str(folder))
    assert fixed.threads == 1 and share.threads == 1
    other = cores.CoreShare(0, interval=0.0, directory=str(folder))
    assert fixed.poll() is None and fixed.threads == 1
    assert share.poll() is None and other.threads == 1  # never below one thread
    for s in (fixed, share, other):
        s.close()


def test_a_file_nobody_holds_is_cleared_and_not_counted(two_cores):
    folder, _ = two_cores
    (folder / "123-dead.job").write_text("0\n")
    share = cores.CoreShare(0, interval=0.0, directory=str(folder))
    assert share.threads == 2 and share.others == 0
    assert not (folder / "123-dead.job").exists()
    share.close()


def test_a_killed_run_gives_its_cores_back(two_cores):
    folder, _ = two_cores
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from dpdbridge import cores; "
         f"s = cores.CoreShare(0, directory={str(folder)!r}); print('ready', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        share = cores.CoreShare(0, interval=0.0, directory=str(folder))
        assert share.threads == 1
        child.send_signal(signal.SIGKILL)  # no clean-up runs: the lock goes with the process
        child.wait(10)
        time.sleep(0.05)
        assert share.poll() == 2
        assert [p.name for p in folder.iterdir()] == [os.path.basename(share._path)]
        share.close()
    finally:
        child.kill()
        child.wait()


def test_a_folder_that_cannot_be_written_means_every_core(two_cores, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    share = cores.CoreShare(0, directory=str(blocker / "jobs"))  # a file where a folder should be
    assert share.threads == 2 and share.poll() is None
    share.close()


def test_a_sweep_worker_capped_by_numba_counts_as_one_fixed_thread(monkeypatch, tmp_path):
    monkeypatch.setattr(cores, "cores_available", lambda: 1)
    monkeypatch.setattr(cores, "machine_cores", lambda: 2)
    monkeypatch.setattr(cores, "_set_threads", lambda n: None)
    worker = cores.CoreShare(0, directory=str(tmp_path))
    assert open(worker._path).read().strip() == "1"
    worker.close()
