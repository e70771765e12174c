"""The scripts in benchmarks/ are run by hand, not by the suite: check that each still
imports and parses its command line against today's package (one broke when the commands
moved to dpdbridge.commands)."""

import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("*.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_benchmark_script_starts(script):
    r = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "usage:" in r.stdout


def test_peer_script_calls_an_existing_command():
    text = (Path(__file__).resolve().parents[1] / "benchmarks" / "peer_lammps.py").read_text()
    from dpdbridge.commands import cli  # noqa: F401  (the module the script runs with -m)
    assert '"-m", "dpdbridge.commands.cli", "bench"' in text
