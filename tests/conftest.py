"""Factories for small systems shared by the tests."""

import numpy as np
import pytest

from dpdbridge import scene as scenes
from dpdbridge.simulation import Simulation

BASE = """
[box]
size = [5.0, 5.0, 5.0]
[run]
steps = 100
"""


def make_scene(overrides=(), text=BASE):
    """A resolved scene: 5^3 box of the default liquid (756 particles) unless overridden."""
    return scenes.parse(text, overrides=list(overrides))


@pytest.fixture
def small_sim():
    def factory(*overrides, text=BASE):
        return Simulation(make_scene(overrides, text))
    return factory


def random_pairs_state(n, box, seed):
    rng = np.random.default_rng(seed)
    return rng.random((n, 3)) * box, rng.normal(size=(n, 3))


@pytest.fixture(autouse=True)
def _own_jobs_folder(tmp_path_factory, monkeypatch):
    """Each test's runs share cores only among themselves: the machine's other dpdbridge
    runs (a user's, a parallel test session's) must not change a test's thread count."""
    monkeypatch.setenv("DPDBRIDGE_JOBS_DIR", str(tmp_path_factory.mktemp("jobs")))
