"""ompl-checkreset: check-and-reset motion planning among moving obstacles, on OMPL.

The Python API mirrors the CLI::

    import ompl_checkreset as ocr
    result = ocr.run_episode(ocr.preset("paper", seed=3), planner="RRTConnect")
    print(result.summary())
    result.trace.save("run.npz")
"""

import logging

from ompl_checkreset import scenario as presets
from ompl_checkreset.episode import EpisodeResult, Outcome, run_episode
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.fleet import FleetResult, run_alone, run_fleet
from ompl_checkreset.planning import PLANNERS, PlannerConfig
from ompl_checkreset.policies import POLICIES, CheckResetConfig
from ompl_checkreset.scenario import PRESETS, Scenario, load_scenario, preset
from ompl_checkreset.trace import Trace

# A library does not print: warnings reach the application's logging setup (the CLI sets one up).
logging.getLogger(__name__).addHandler(logging.NullHandler())


def write_rrd(result_or_trace, path):
    """Write an episode (``EpisodeResult`` or ``Trace``) as a Rerun recording (imports rerun only here)."""
    from ompl_checkreset.recording import write_rrd as _write

    return _write(result_or_trace, path)


__all__ = [
    "PLANNERS",
    "POLICIES",
    "PRESETS",
    "CheckResetConfig",
    "ConfigError",
    "EpisodeResult",
    "FleetResult",
    "Outcome",
    "PlannerConfig",
    "Scenario",
    "Trace",
    "load_scenario",
    "preset",
    "presets",
    "run_alone",
    "run_episode",
    "run_fleet",
    "write_rrd",
]
