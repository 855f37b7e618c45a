"""ompl-checkreset: check-and-reset motion planning among moving obstacles, on OMPL.

The Python API mirrors the CLI::

    import ompl_checkreset as ocr
    result = ocr.run_episode(ocr.preset("paper", seed=3), planner="RRTConnect")
    print(result.summary())
    result.trace.save("run.npz")
"""

from ompl_checkreset import scenario as presets
from ompl_checkreset.episode import EpisodeResult, Outcome, run_episode
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.planning import PLANNERS, PlannerConfig
from ompl_checkreset.policies import POLICIES, CheckResetConfig
from ompl_checkreset.scenario import PRESETS, Scenario, load_scenario, preset
from ompl_checkreset.trace import Trace

__all__ = [
    "PLANNERS",
    "POLICIES",
    "PRESETS",
    "CheckResetConfig",
    "ConfigError",
    "EpisodeResult",
    "Outcome",
    "PlannerConfig",
    "Scenario",
    "Trace",
    "load_scenario",
    "preset",
    "presets",
    "run_episode",
]
