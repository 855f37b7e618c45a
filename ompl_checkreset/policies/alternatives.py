"""Alternatives to a check: when a check is due, wait, slow down or detour instead if that costs less.

Options, each feasible when no footprint reaches it before its end:
*wait* a few steps where the robot stands, then go on; *slow* the rest of
the plan to half speed (both only with ``variable_speed``); *detour*: a
space-time plan from the current belief. The cheapest is taken when it loses
less time than a check is worth (``check_cost``). With worst-case footprints
waiting and slowing never avoid a check (docs/concepts.md); they are there
to measure that.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.plans import Plan, delayed

_EPS = 1e-9
WAIT_STEPS = (1, 2, 4, 8)


class CheckAlternatives:
    """Proposes a plan that needs no check now, or nothing (module docstring).

    ``detour``: a space-time replanner with a ``space_time(t, robot,
    belief)`` method, or ``None`` for no detours.
    """

    def __init__(self, dt: float, robot_speed: float, goal: NDArray, check_cost: float, *,
                 variable_speed: bool, detour=None):
        self.dt = dt
        self.robot_speed = robot_speed
        self.goal = np.asarray(goal, dtype=float)
        self.check_cost = check_cost
        self.variable_speed = variable_speed
        self.detour = detour

    @property
    def active(self) -> bool:
        return self.variable_speed or self.detour is not None

    def propose(self, t: float, robot: NDArray, plan: Plan | None, belief: Belief,
                stats: PolicyStats) -> tuple[str, Plan] | None:
        """The cheapest alternative if it costs less than a check (counted in ``stats.choices``)."""
        options: dict[str, tuple[float, Plan]] = {}
        if self.variable_speed and plan is not None:
            knots, times = plan.remaining(t, robot)
            arrival = times[-1]
            for w in WAIT_STEPS:
                k2, t2 = delayed(t, robot, knots, times, w * self.dt)
                if belief.conflict_of(k2, t2, plan.partial) > t2[-1] + _EPS:
                    options["wait"] = (w * self.dt, Plan(k2, t2, plan.partial))
                    break
            t3 = t + 2.0 * (times - t)  # half speed
            if belief.conflict_of(knots, t3, plan.partial) > t3[-1] + _EPS:
                options["slow"] = (t3[-1] - arrival, Plan(knots, t3, plan.partial))
        if self.detour is not None:
            stats.replans += 1
            cand = self.detour.space_time(t, robot, belief)
            if cand is not None:
                end = cand.times[-1] if cand.partial else np.inf
                if belief.conflict_of(cand.knots, cand.times, cand.partial) > end - _EPS:
                    progress = np.hypot(*(robot - self.goal)) - np.hypot(*(cand.knots[-1] - self.goal))
                    lost = (cand.times[-1] - t) - progress / self.robot_speed
                    options["detour"] = (max(0.0, lost), cand)
        if options:
            name, (cost, chosen) = min(options.items(), key=lambda kv: kv[1][0])
            if cost < self.check_cost:
                stats.count(name)
                return name, chosen
        stats.count("check")
        return None
