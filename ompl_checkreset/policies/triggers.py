"""Check triggers: when the loop must stop and check.

* The **footprint rule** (:func:`plan_allows_step`): the plan's next step may
  be taken only if no footprint, inflated to the robot's time along it, can
  reach it. It is what makes check and reset safe; every policy built on
  the loop applies it unchanged.
* The **Kalman warning** (:class:`KalmanWarning`): a constant-velocity
  filter per obstacle, fed by the observations, predicts each obstacle's
  course; a predicted course coming close to the plan soon asks for a
  check now. It only adds checks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.path import position_at
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.plans import Plan
from ompl_checkreset.sensor import Observation

_EPS = 1e-9


def plan_allows_step(plan: Plan | None, conflict_time: float, t: float, dt: float, belief: Belief,
                     stand: bool = True) -> bool:
    """The footprint rule: whether the plan's step over ``[t, t + dt]`` may be taken.

    ``conflict_time`` is the plan's first conflict with the belief
    (:meth:`Belief.conflict_of`, computed once per plan and observation).
    A plan that ends short of the goal ends here (check and plan on). With
    line of sight the robot only steps where it could stand after a check,
    unless ``stand`` is false (the escape test, which also bounds what is
    hidden, takes that rule's place: docs/concepts.md, "Escapes").
    """
    if plan is None:
        return False
    if plan.partial and t >= plan.times[-1] - _EPS:
        return False
    if not conflict_time > t + dt + _EPS:
        return False
    if belief.stand_reach is None or not stand:
        return True
    return bool(belief.standable(position_at(plan.knots, plan.times, t + dt)[None, :])[0])


class KalmanWarning:
    """The Kalman early warning (``CheckResetConfig.kalman``; module docstring)."""

    def __init__(self, n: int, dt: float, robot_radius: float, *, horizon: float, distance: float,
                 min_interval: float):
        from ompl_checkreset.kalman import ConstantVelocityKF

        self.filter = ConstantVelocityKF(n)
        self.dt = dt
        self.robot_radius = robot_radius
        self.horizon = horizon
        self.distance = distance
        self.min_interval = min_interval

    def update(self, obs: Observation) -> None:
        self.filter.update(obs.ids, obs.positions, obs.time)

    def warns(self, t: float, plan: Plan | None, observed_at: float, radii: NDArray[np.float64]) -> bool:
        """Whether a predicted course comes within ``distance`` (beyond the radii) of the plan within
        ``horizon``, at most once per ``min_interval`` after the latest observation."""
        if plan is None or t - observed_at < self.min_interval - _EPS:
            return False
        times = t + self.dt * np.arange(1, int(self.horizon / self.dt) + 1)
        times = times[times <= plan.times[-1] + _EPS]
        if times.size == 0:
            return False
        path = np.array([position_at(plan.knots, plan.times, tt) for tt in times])  # (T, 2)
        pred = self.filter.predict(times)  # (T, N, 2)
        d = np.hypot(*(pred - path[:, None, :]).transpose(2, 0, 1))
        near = d < radii[None, :] + self.robot_radius + self.distance
        return bool(near[:, self.filter.seen].any())
