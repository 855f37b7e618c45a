"""ompl-checkreset: check-and-reset motion planning among moving obstacles, on OMPL.

The Python API mirrors the CLI::

    import ompl_checkreset as ocr
    result = ocr.run_episode(ocr.preset("paper", seed=3), planner="RRTConnect")
    print(result.summary())
    result.trace.save("run.npz")

The names below are imported on first use (PEP 562): ``import ompl_checkreset``
itself loads neither OMPL nor Rerun nor SciPy, and ``ocr.preset`` does not load
the planner. ``from ompl_checkreset import run_episode`` works as usual.
"""

from __future__ import annotations

import importlib
import logging
import os
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names of _LAZY, for type checkers and editors ("X as X": re-exported)
    from pathlib import Path

    from ompl_checkreset.episode import run_episode as run_episode
    from ompl_checkreset.errors import ConfigError as ConfigError
    from ompl_checkreset.fleet import run_alone as run_alone
    from ompl_checkreset.fleet import run_fleet as run_fleet
    from ompl_checkreset.planning import PLANNERS as PLANNERS
    from ompl_checkreset.planning import PlannerConfig as PlannerConfig
    from ompl_checkreset.policies import POLICIES as POLICIES
    from ompl_checkreset.policies import CheckResetConfig as CheckResetConfig
    from ompl_checkreset.policies import Policy as Policy
    from ompl_checkreset.results import EpisodeResult as EpisodeResult
    from ompl_checkreset.results import FleetResult as FleetResult
    from ompl_checkreset.results import Outcome as Outcome
    from ompl_checkreset.scenario import PRESETS as PRESETS
    from ompl_checkreset.scenario import Scenario as Scenario
    from ompl_checkreset.scenario import load_scenario as load_scenario
    from ompl_checkreset.scenario import preset as preset
    from ompl_checkreset.simulation import Simulation as Simulation
    from ompl_checkreset.trace import Trace as Trace

# The package's version, read by setuptools at build time (pyproject.toml: [tool.setuptools.dynamic]).
__version__ = "0.1.0"

# Public name -> the module it is imported from. To add a name: one line here, one
# import in the TYPE_CHECKING block above (tests/test_imports.py checks that they agree).
_LAZY: dict[str, str] = {
    "PLANNERS": "ompl_checkreset.planning",
    "POLICIES": "ompl_checkreset.policies",
    "PRESETS": "ompl_checkreset.scenario",
    "CheckResetConfig": "ompl_checkreset.policies",
    "ConfigError": "ompl_checkreset.errors",
    "EpisodeResult": "ompl_checkreset.results",
    "FleetResult": "ompl_checkreset.results",
    "Outcome": "ompl_checkreset.results",
    "PlannerConfig": "ompl_checkreset.planning",
    "Policy": "ompl_checkreset.policies",
    "Scenario": "ompl_checkreset.scenario",
    "Simulation": "ompl_checkreset.simulation",
    "Trace": "ompl_checkreset.trace",
    "load_scenario": "ompl_checkreset.scenario",
    "preset": "ompl_checkreset.scenario",
    "run_alone": "ompl_checkreset.fleet",
    "run_episode": "ompl_checkreset.episode",
    "run_fleet": "ompl_checkreset.fleet",
}

# A library does not print: warnings reach the application's logging setup (the CLI sets one up).
logging.getLogger(__name__).addHandler(logging.NullHandler())


def __getattr__(name: str) -> Any:
    """Import ``name`` from its module (``_LAZY``) on first use and keep it here."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def write_rrd(result_or_trace: EpisodeResult | Trace, path: str | os.PathLike[str]) -> Path:
    """Write an episode (``EpisodeResult`` or ``Trace``) as a Rerun recording; returns the file's path.

    Imports rerun only here.
    """
    from ompl_checkreset.recording import write_rrd as _write

    return _write(result_or_trace, os.fspath(path))


__all__ = [*_LAZY, "write_rrd"]
