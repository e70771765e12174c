"""A run killed with SIGKILL keeps every finished block and resumes bit for bit.

The killed run and its resume run in different processes, one of which may have compiled
the kernels while the other loads them from numba's cache: the test also guards against
the two code paths rounding differently (as they did with fused multiply-adds)."""

import os
import signal
import subprocess
import sys
import time

import numpy as np

from dpdbridge import cli, output

SCENE = """
[box]
size = [5.0, 5.0, 5.0]
[run]
steps = 1000000
threads = 1
[output]
every = 5
checkpoint = 30
observables = ["temperature", "pressure_tensor"]
"""


def frames(path):
    try:
        with output.open_run(path) as h5:
            return output.valid_frames(h5)
    except (OutputError, OSError, KeyError):
        return 0


OutputError = output.OutputError


def test_sigkill_keeps_finished_blocks_and_resumes_bit_for_bit(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    killed = tmp_path / "killed.h5"
    proc = subprocess.Popen([sys.executable, "-m", "dpdbridge.cli", "run", str(scene), "-o", str(killed), "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while frames(killed) < 4 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    with output.open_run(killed) as h5:
        step = output.read_last_frame(h5)[0]
        s, _ = output.read_observable(h5, "temperature")
    assert step >= 90 and step % 30 == 0
    assert s.size and s[-1] >= step - 5  # samples up to the last checkpoint are all there
    target = step + 45
    assert cli.main(["run", "--resume", str(killed), "--steps", str(target), "--quiet"]) == 0
    straight = tmp_path / "straight.h5"
    assert cli.main(["run", str(scene), "-o", str(straight), "--steps", str(target), "--quiet"]) == 0
    with output.open_run(killed) as a, output.open_run(straight) as b:
        fa, fb = output.read_last_frame(a), output.read_last_frame(b)
        assert fa[0] == fb[0] == target
        diffs = {name: float(np.abs(x - y).max()) for name, x, y in
                 zip(("position", "velocity", "force", "species", "id", "list_reference"), fa[1:], fb[1:])}
        common = sorted(set(a["particles/all/position/step"][:]) & set(b["particles/all/position/step"][:]))
        per_frame = {}
        for s_ in common:
            ia = list(a["particles/all/position/step"][:]).index(s_)
            ib = list(b["particles/all/position/step"][:]).index(s_)
            per_frame[int(s_)] = float(np.abs(a["particles/all/velocity/value"][ia]
                                              - b["particles/all/velocity/value"][ib]).max())
        assert all(v == 0 for v in diffs.values()), f"killed at {step}: {diffs}; velocity diff per frame {per_frame}"
        sa, va = output.read_observable(a, "temperature")
        sb, vb = output.read_observable(b, "temperature")
        assert np.array_equal(sa, sb) and np.array_equal(va, vb)
