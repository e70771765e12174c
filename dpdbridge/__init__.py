"""dpdbridge: many-body DPD of capillary liquid bridges.

The Python API (`dpdbridge.api`, docs/api.md): ``dpdbridge.run(scene, path, ...)`` runs a
scene, ``dpdbridge.load(path)`` returns the analysis of a run file as a result object
(``BridgeResult``, ``DropletResult``, ``ReleasedPadResult``, ...), ``dpdbridge.read_scene``
resolves a scene.  They are looked up on first use, so that ``import dpdbridge`` loads
neither numba nor the analysis.
"""

from pathlib import Path
from typing import TYPE_CHECKING

__version__ = "0.2.1"

# the shipped scene files and calibration tables: inside the package in a wheel install
# (pyproject.toml maps the top-level inputs/ folder there), beside it in a source tree
_HERE = Path(__file__).resolve().parent
INPUTS = _HERE / "inputs" if (_HERE / "inputs" / "calibration").is_dir() else _HERE.parent / "inputs"

# the names of dpdbridge.api offered here
_API = ("run", "load", "read_scene", "run_kind", "shipped_scenes", "RunResult", "OutputExists",
        "BridgeResult", "CapillaryStatics", "ReturnBranch", "Forces", "ContactLines", "Pads", "Chi2",
        "Depinning", "SlideRate", "DropletResult", "ReleasedPadResult", "OdeFit", "ReleaseState",
        "LiquidResult", "SlitResult")

if TYPE_CHECKING:   # for editors and type checkers; at run time __getattr__ finds them
    from .api import OutputExists, RunResult, load, read_scene, run, run_kind, shipped_scenes  # noqa: F401
    from .analysis.results import (BridgeResult, CapillaryStatics, Chi2, ContactLines, Depinning,  # noqa: F401
                                   DropletResult, Forces, LiquidResult, OdeFit, Pads, ReleasedPadResult,
                                   ReleaseState, ReturnBranch, SlideRate, SlitResult)


def __getattr__(name):
    if name in _API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_API))
