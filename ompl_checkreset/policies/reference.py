"""Reference policies around check-and-reset, behind the same interface.

- ``plan-once``: plan with OMPL at the start and follow the plan, never
  checking: what happens without checking.
- ``replan-every-step``: check and replan every step: the most information,
  at the most cost.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.path import position_at
from ompl_checkreset.policies.check_and_reset import CheckAndReset
from ompl_checkreset.sensor import Sensor


class PlanOnce(CheckAndReset):
    """Plan at t = 0 from the initial survey, then follow blindly (no checks)."""

    name = "plan-once"

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        if self._knots is None:
            return np.asarray(robot_xy, dtype=float).copy()  # no first plan: stays put
        return position_at(self._knots, self._times, t + self.scenario.dt)


class ReplanEveryStep(CheckAndReset):
    """Check and replan before every step; the safe fallback when no plan is safe."""

    name = "replan-every-step"

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        # Treat every step as a possible conflict: check, reset, replan.
        self._conflict_time = -np.inf
        self._observed_at = -np.inf
        return super().act(t, robot_xy, sensor)
