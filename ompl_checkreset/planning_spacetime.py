"""The space-time OMPL bridge: plan in (x, y, t) around footprints at the times the robot gets there.

The state space is OMPL's ``SpaceTimeStateSpace`` over the 2D map. Its
extent is infinite, so OMPL's default motion check would test endpoints
only: a Python ``MotionValidator`` (``validity.spacetime.TimedValidity``)
rejects motions backward in time or faster than the robot, and tests the
rest exactly against the footprints. The goal is the goal disc at any time
(a ``GoalSampleableRegion`` sampling arrival times the robot could make).

Worst-case footprints grow until they cover the map, so a plan to the goal
often does not exist from far away; the planner's *approximate* solution
(the explored state closest to the goal) is then the plan: the farthest the
robot can get toward the goal with no check at all. The loop follows it,
checks at its end and plans again.

Python planners (``PlannerSpec.space_time_factory``, e.g. ``SafeInterval``)
are built with the problem and the prepared validator at hand; one with
only an (x, y) factory (GridSearch, VoronoiRoadmap) makes no space-time plan
(a warning once), so the loop's (x, y) fallback plans instead.

Same determinism as ``planning.py``: ``seed_ompl`` (``ou.RNG.setSeed``) before any OMPL
object, iteration-count termination, the wall clock only as a safety net.

``PlannerConfig.objective`` is not applied here (space-time plans minimise
nothing; a warning is logged once): only the loop's xy fallback plans use it.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og

from ompl_checkreset.planning import Budget, PlannerConfig, PlanStatus, planner_spec, seed_ompl, set_box
from validity.spacetime import TimedValidity

log = logging.getLogger(__name__)

# Planners whose space-time use was tried from Python (others may work; they are allowed).
SPACE_TIME_TESTED = ("RRT", "RRTConnect")
_warned_objective: set[str] = set()
_warned_xy_only: set[str] = set()


@dataclass(frozen=True)
class SpaceTimeProblem:
    """One space-time query.

    Attributes:
        validity: static raster, footprints and speed bound.
        lower, upper: bounds of the robot centre, cells.
        start: (2,) robot centre at ``t0``.
        t0: start time.
        goal: (2,) goal centre; reached within ``goal_tolerance``.
        goal_tolerance: cells.
        horizon: plans end by ``t0 + horizon`` (time units).
    """

    validity: TimedValidity
    lower: tuple[float, float]
    upper: tuple[float, float]
    start: NDArray[np.float64]
    t0: float
    goal: NDArray[np.float64]
    goal_tolerance: float
    horizon: float


@dataclass(frozen=True)
class TimedPlan:
    """A space-time plan: vertices and the times the planner gave them.

    Attributes:
        status: EXACT (ends in the goal disc), APPROXIMATE (ends short of it,
            as close as the planner got), or FAILED.
        path: (M, 2) vertices, cells (empty when FAILED).
        times: (M,) strictly increasing times.
        planning_time_s: wall time of the call.
        iterations: termination-condition evaluations used.
    """

    status: PlanStatus
    path: NDArray[np.float64]
    times: NDArray[np.float64]
    planning_time_s: float
    iterations: int = 0


def _xyt(state) -> tuple[float, float, float]:
    return state[0][0], state[0][1], state[1].position


def solve_space_time(problem: SpaceTimeProblem, config: PlannerConfig, seed: int) -> TimedPlan:
    """Plan from ``(start, t0)`` toward the goal; pure given ``seed`` (1 <= seed < 2**31)."""
    t_begin = time.perf_counter()
    empty = TimedPlan(PlanStatus.FAILED, np.empty((0, 2)), np.empty(0), 0.0)
    spec = planner_spec(config.planner)
    if config.objective != "length" and config.objective not in _warned_objective:
        _warned_objective.add(config.objective)
        log.warning("objective %r is not applied to space-time plans (only to the xy fallback's)", config.objective)
    if spec.factory is not None and spec.space_time_factory is None:
        # A Python planner that plans in (x, y) only: no space-time plan (the loop's xy fallback plans).
        if spec.name not in _warned_xy_only:
            _warned_xy_only.add(spec.name)
            log.warning("%s plans in (x, y) only: space-time planning falls back to (x, y) plans", spec.name)
        return TimedPlan(PlanStatus.FAILED, empty.path, empty.times, time.perf_counter() - t_begin)
    v = problem.validity
    start = np.asarray(problem.start, dtype=float)
    goal = np.asarray(problem.goal, dtype=float)
    t0, t_end = float(problem.t0), float(problem.t0 + problem.horizon)
    if not v.state_valid(start[0], start[1], t0):
        return TimedPlan(PlanStatus.INVALID_START, empty.path, empty.times, time.perf_counter() - t_begin)

    seed_ompl(seed)
    xy = ob.RealVectorStateSpace(2)
    # Sample only where the robot can be within the horizon: far denser than the whole map.
    reach = v.max_speed * problem.horizon
    lo = tuple(float(max(problem.lower[i], start[i] - reach)) for i in range(2))
    hi = tuple(float(min(problem.upper[i], start[i] + reach)) for i in range(2))
    set_box(xy, lo, hi)
    space = ob.SpaceTimeStateSpace(xy, float(v.max_speed))
    space.setTimeBounds(t0, t_end)
    si = ob.SpaceInformation(space)
    # Arrival-time rasters of the sampled box: most checks become lookups (validity.spacetime).
    fast = v.prepare(lo, hi, t_end, t0)
    si.setStateValidityChecker(lambda s: fast.state_valid(*_xyt(s)))

    class Motion(ob.MotionValidator):
        def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
            return fast.motion_valid(*_xyt(s1), *_xyt(s2))

    motion = Motion(si)
    si.setMotionValidator(motion)
    si.setup()

    earliest = t0 + max(0.0, math.dist(start, goal) - problem.goal_tolerance) / v.max_speed
    rng = np.random.default_rng(seed)

    class Goal(ob.GoalSampleableRegion):
        def distanceGoal(self, s) -> float:  # noqa: N802
            x, y, _ = _xyt(s)
            return math.hypot(x - goal[0], y - goal[1])

        def sampleGoal(self, s) -> None:  # noqa: N802
            s[0][0], s[0][1] = float(goal[0]), float(goal[1])
            s[1].position = float(rng.uniform(min(earliest, t_end), t_end))

        def maxSampleCount(self) -> int:  # noqa: N802
            return 1 << 30

    pdef = ob.ProblemDefinition(si)
    s = space.allocState()
    s[0][0], s[0][1] = float(start[0]), float(start[1])
    s[1].position = t0
    pdef.addStartState(s)
    goal_region = Goal(si)
    goal_region.setThreshold(max(1e-6, min(problem.goal_tolerance, 0.5)))
    pdef.setGoal(goal_region)
    if spec.space_time_factory is not None:
        # A Python space-time planner (SafeInterval): it gets the problem and the prepared validator.
        planner = spec.space_time_factory(si, problem, fast)
    else:
        planner = getattr(og, spec.name)(si)
    if hasattr(planner, "setRange"):
        # The space's extent is infinite, so OMPL's default range (a fraction of it) is useless.
        planner.setRange(float(max(5.0, 0.25 * v.max_speed * problem.horizon)))
    planner.setProblemDefinition(pdef)
    planner.setup()

    budget = Budget(spec, config)
    count = budget.count
    planner.solve(budget.ptc)
    exact = pdef.hasExactSolution()
    if not (exact or pdef.hasApproximateSolution()):
        return TimedPlan(PlanStatus.FAILED, empty.path, empty.times, time.perf_counter() - t_begin, count[0])
    path = og.PathGeometric(pdef.getSolutionPath())
    if config.simplify != "none" and spec.space_time_factory is None:
        # (A Python space-time planner's path is already shortened: SafeInterval pulls it taut.)
        og.PathSimplifier(si).reduceVertices(path)
    xyt = np.array([_xyt(path.getState(i)) for i in range(path.getStateCount())])
    status = PlanStatus.EXACT if exact else PlanStatus.APPROXIMATE
    return TimedPlan(status, xyt[:, :2].copy(), xyt[:, 2].copy(), time.perf_counter() - t_begin, count[0])
