"""The OMPL bridge for robots with a turning radius: Dubins (``car``) and Reeds-Shepp curves.

Used by the loop of :mod:`ompl_checkreset.policies.curved`. A disc
robot at any heading covers the same cells, so the validity of a pose is the
planning raster's at its position (``validity.ompl_adapter.raster_validity_fn``,
the (x, y) bridge's rule), and only the curves between poses differ. A
rectangular robot's raster is its inscribed disc's and ``SE2Problem.pose_free``
tests the rectangle at each state's heading (:mod:`ompl_checkreset.shape`).

:func:`solve_se2` plans from a pose to a goal position (any heading, or a
heading within a tolerance) and returns the solution sampled along its
curves at arc-length spacing ``ds`` (:func:`ompl_checkreset.kinematics.sample_curve`),
every sample re-checked against the raster: an (M, 3) array of poses a loop
can follow at its speed.

Planners: only single-tree ones (:data:`SE2_PLANNERS`: RRT, KPIECE1,
RRTstar). A bidirectional planner (RRTConnect, BKPIECE1, LBKPIECE1, BFMT)
grows its goal tree by curves *into* its states but the solution is read
forward, and a Dubins curve from ``a`` to ``b`` is not the reverse of the one
from ``b`` to ``a`` (``hasSymmetricInterpolate`` is False): the curve it
checked is not the curve of the path. PRM and PRMstar connect roadmap states
in one direction and search the graph in the other. BITstar, given a goal
region it may sample, asks for goal samples without end (it hung here).
Reeds-Shepp curves are symmetric, but the same list keeps the two models
alike.

Determinism as in ``planning.py``: ``seed_ompl`` before any OMPL object,
iteration-count termination, the wall clock as a safety net.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.kinematics import RobotModel, sample_curve, wrap
from ompl_checkreset.planning import (
    SIMPLIFIERS,
    Budget,
    PlannerConfig,
    PlanStatus,
    planner_spec,
    seed_ompl,
    set_box,
)
from validity.ompl_adapter import raster_validity_fn

SE2_PLANNERS = ("RRT", "KPIECE1", "RRTstar")  # single-tree (module docstring)
START_ROOM = 3.0  # cells around the start where SE2Problem.exact_free decides (planning.attach_point's reach)


@dataclass(frozen=True)
class SE2Problem:
    """One planning query for a robot with a turning radius.

    Attributes:
        blocked: the planning raster (``True`` = the robot's centre may not be there), ``k`` per cell.
        cells_per_unit: ``k``.
        lower, upper: bounds of the robot's centre, cells.
        start: ``(x, y, heading)``.
        goal: ``(x, y)``; reached within ``goal_tolerance`` cells.
        goal_heading: required heading at the goal (``None``: any), within ``heading_tolerance`` rad.
        exact_free: an exact test of the robot's disc against the map at ``(x, y)``: within
            :data:`START_ROOM` cells of the start it decides instead of the raster, whose margin can
            close the sub-cell a robot stands in beside a wall (a fallback step may end there), so
            that a plan can still leave it. The loop's scan of the plan still checks the footprints.
    """

    blocked: NDArray[np.bool_]
    cells_per_unit: int
    lower: tuple[float, float]
    upper: tuple[float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float = 0.5
    goal_heading: float | None = None
    heading_tolerance: float = 0.3
    exact_free: Callable[[float, float], bool] | None = None
    # A rectangular robot (ompl_checkreset.shape): its rectangle at the pose is clear of the map. Every
    # state must pass it too; the raster above is then that of its inscribed disc (a necessary test).
    pose_free: Callable[[float, float, float], bool] | None = None


@dataclass(frozen=True)
class SE2Plan:
    status: PlanStatus
    poses: NDArray[np.float64]  # (M, 3), sampled at ds along the curves; empty unless EXACT
    planning_time_s: float
    iterations: int = 0


def check_se2_planner(name: str) -> None:
    """``ConfigError`` for a planner the curved models do not take (module docstring)."""
    if name not in SE2_PLANNERS:
        raise ConfigError("planner", f"{name} cannot plan Dubins or Reeds-Shepp curves here (a bidirectional "
                          f"or roadmap planner checks curves in the other direction); use one of "
                          f"{', '.join(SE2_PLANNERS)}")



class SE2Goal(ob.GoalSampleableRegion):
    """Within ``tolerance`` of ``goal`` and, when ``heading`` is given, within ``heading_tolerance`` of it;
    samples the goal position at that heading (or at one drawn from ``rng``): a goal bias for the planner.
    Shared by the geometric (:func:`solve_se2`) and the control bridge."""

    def __init__(self, si, goal, tolerance: float, heading: float | None, heading_tolerance: float,
                 rng: np.random.Generator) -> None:
        super().__init__(si)
        self._gx, self._gy = (float(v) for v in goal)
        self._tol = max(1e-6, float(tolerance))
        self._want, self._htol = heading, float(heading_tolerance)
        self._rng = rng
        self.setThreshold(1e-9)

    def distanceGoal(self, s) -> float:  # noqa: N802 (OMPL's name)
        d = max(0.0, math.hypot(s.getX() - self._gx, s.getY() - self._gy) - self._tol)
        if self._want is not None:
            d += max(0.0, abs(float(wrap(s.getYaw() - self._want))) - self._htol)
        return d

    def sampleGoal(self, s) -> None:  # noqa: N802 (OMPL's name)
        s.setXY(self._gx, self._gy)
        s.setYaw(float(self._want if self._want is not None else self._rng.uniform(-math.pi, math.pi)))

    def maxSampleCount(self) -> int:  # noqa: N802 (OMPL's name)
        return 1 << 30


def solve_se2(problem: SE2Problem, model: RobotModel, config: PlannerConfig, seed: int,
              ds: float = 0.25) -> SE2Plan:
    """Plan a curve from ``problem.start`` to the goal for ``model`` (``car`` or ``reeds-shepp``); pure given
    ``seed``. The returned poses start at the start pose exactly and every one of them is valid in the
    raster; consecutive poses are at most ``ds`` apart along the curve."""
    t_begin = time.perf_counter()
    empty = np.empty((0, 3))
    check_se2_planner(config.planner)
    spec = planner_spec(config.planner)
    valid_xy = raster_validity_fn(problem.blocked, problem.cells_per_unit)
    sx, sy, sh = (float(v) for v in problem.start)
    # OMPL's SO(2) bounds are [-pi, pi]: a start heading outside them makes the planner find no valid
    # start and fail at once (a robot that had turned past pi on fallback steps stalled so).
    sh = float(wrap(sh))
    seed_ompl(seed)
    space = model.state_space()
    set_box(space, problem.lower, problem.upper)
    ss = og.SimpleSetup(space)
    near = problem.exact_free

    (lx, ly), (hx, hy) = problem.lower, problem.upper

    shape_free = problem.pose_free

    def valid(x: float, y: float, h: float) -> bool:
        if not (lx <= x <= hx and ly <= y <= hy):
            return False
        close = near is not None and math.hypot(x - sx, y - sy) <= START_ROOM
        ok = bool(near(x, y)) if close else valid_xy((x, y))
        return ok and (shape_free is None or bool(shape_free(x, y, h)))

    ss.setStateValidityChecker(lambda s: valid(s.getX(), s.getY(), s.getYaw()))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(config.resolution / space.getMaximumExtent())
    start = space.allocState()
    start.setXY(sx, sy)
    start.setYaw(sh)
    if not si.isValid(start):
        return SE2Plan(PlanStatus.INVALID_START, empty, time.perf_counter() - t_begin)
    # The goal's headings are drawn from the seed too: a pure function of it.
    goal = SE2Goal(si, problem.goal, problem.goal_tolerance, problem.goal_heading,
                   problem.heading_tolerance, np.random.default_rng(seed))
    ss.setStartState(start)
    ss.setGoal(goal)
    ss.setPlanner(getattr(og, spec.name)(si))
    budget = Budget(spec, config)
    ss.solve(budget.ptc)
    if not ss.haveExactSolutionPath():
        status = PlanStatus.APPROXIMATE if ss.haveSolutionPath() else PlanStatus.FAILED
        return SE2Plan(status, empty, time.perf_counter() - t_begin, budget.count[0])
    path = og.PathGeometric(ss.getSolutionPath())
    # OMPL's simplifier interpolates with the state space: its shortcuts are curves of the model too.
    if SIMPLIFIERS[config.simplify]:
        ps = og.PathSimplifier(si)
        for call in SIMPLIFIERS[config.simplify]:
            getattr(ps, call)(path)
    # Copy the poses out now (OMPL's states die with the setup), then sample each curve.
    states = [(path.getState(i).getX(), path.getState(i).getY(), path.getState(i).getYaw())
              for i in range(path.getStateCount())]
    states[0] = (sx, sy, sh)
    pieces = [sample_curve(space, a, b, ds)[:-1] for a, b in zip(states[:-1], states[1:], strict=True)]
    poses = np.vstack([*pieces, np.asarray(states[-1:], dtype=float)]) if pieces else np.asarray(states)
    # OMPL checked the curves at its resolution; the samples handed on are re-checked here.
    if not all(valid(x, y, h) for x, y, h in poses):
        return SE2Plan(PlanStatus.FAILED, empty, time.perf_counter() - t_begin, budget.count[0])
    return SE2Plan(PlanStatus.EXACT, poses, time.perf_counter() - t_begin, budget.count[0])
