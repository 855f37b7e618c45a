"""Reference policies around check-and-reset, built from its parts.

- ``plan-once``: plan with OMPL at the start and follow the plan, never
  checking: what happens without checking.
- ``replan-every-step``: check and replan every step: the most information,
  at the most cost (the loop with ``check_every_step``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.path import position_at
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Sensor


class PlanOnce:
    """Plan at t = 0 from the initial survey (the loop's own first plan), then follow blindly (no checks)."""

    name = "plan-once"

    def __init__(self, scenario: Scenario, planner, config: CheckResetConfig | None = None,
                 rng: np.random.Generator | None = None):
        self._loop = CheckAndReset(scenario, planner, config, rng)
        self._dt = scenario.dt

    @property
    def stats(self) -> PolicyStats:
        return self._loop.stats

    @property
    def last_seen(self) -> NDArray[np.float64] | None:
        return self._loop.last_seen

    def begin(self, t: float, robot_xy: NDArray, sensor: Sensor) -> None:
        self._loop.begin(t, robot_xy, sensor)

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        plan = self._loop.plan
        if plan is None:
            return np.asarray(robot_xy, dtype=float).copy()  # no first plan: stays put
        return position_at(plan.knots, plan.times, t + self._dt)


def replan_every_step(scenario: Scenario, planner, config: CheckResetConfig | None = None,
                      rng: np.random.Generator | None = None) -> CheckAndReset:
    """Check and replan before every step; the safe fallback when no plan is safe."""
    loop = CheckAndReset(scenario, planner, config, rng, check_every_step=True)
    loop.name = "replan-every-step"
    return loop
