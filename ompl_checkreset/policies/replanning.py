"""Replanners: a timed plan from where the robot stands, against its belief.

A replanner is one of the loop's parts (``CheckAndReset``): the loop decides
*when* to plan; a replanner decides *how*. Two ship here, both over OMPL:

* :class:`XYReplanner`: a path in (x, y) against the footprints as they are
  now (optionally inflated to arrival time), timed at full speed.
* :class:`SpaceTimeReplanner`: a plan in (x, y, t) around the footprints as
  they will be when the robot gets there; it may stop short of the goal.

Anything with the same ``plan`` method can stand in (the loop's tests use a
straight-line replanner and no OMPL at all).
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.path import polyline_length, time_parameterize
from ompl_checkreset.planning import PlannerConfig, PlanningProblem, PlanStatus, solve
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.plans import Marker, Plan, Replanner
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.static_planning import static_planning
from validity.raster import footprint_raster

log = logging.getLogger(__name__)

def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(1, 2**31 - 1))


class _RasterPlanning:
    """What both OMPL replanners share: the scenario, the planner, the seed stream, the counters, the robot
    centre's bounds and the static part of the planning raster."""

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 cells_per_unit: int, static: NDArray[np.bool_] | None = None, radius: float | None = None):
        self.scenario = scenario
        self.planner = planner
        self.cells_per_unit = cells_per_unit
        self._rng = rng
        self._stats = stats
        # The disc the raster keeps off the walls: the robot's, or a rectangle's inscribed one (the
        # rectangle's own test decides the rest, policies/curved.py) unless ``radius`` says otherwise.
        r = scenario.inner_radius if radius is None else radius
        self.radius = r
        self.lower, self.upper = (r, r), (scenario.width - r, scenario.height - r)
        # Margin of half a motion-checking step: sampled motions cannot cut
        # a corner of a blocked cell between samples (docs/concepts.md). One per map (static_planning).
        self.static_map = static_planning(scenario.blocked, r, planner.margin, cells_per_unit)
        self.static = static if static is not None else self.static_map.raster
        # Lattice mode when the sub-cell raster cuts the goal off (static_planning).
        self.lattice = self.static_map.mode(scenario.start, scenario.goal) == "lattice"
        self._goal = np.asarray(scenario.goal, dtype=float)


class XYReplanner(_RasterPlanning):
    """OMPL in (x, y) against a raster of the map and the fresh footprints, timed at full speed.

    With ``horizon > 0`` it first tries the footprints inflated to the
    earliest time the robot could reach each sub-cell, then as they are.
    On a big walled map GridSearch may return a plan that ends short of the
    goal (``Plan.partial``, ``planners/route_field.py``).
    After failures it spends more (x4 samples per failure, up to x64):
    mazes and narrow passages need many more samples than open space.
    """

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 *, cells_per_unit: int = 2, horizon: float = 0.0, radius: float | None = None):
        super().__init__(scenario, planner, rng, stats, cells_per_unit, radius=radius)
        self.horizon = horizon

    def _segment_ok(self, a: NDArray, b: NDArray) -> bool:
        return not segments_hit_static(a, b, self.radius, self.scenario.blocked)[0]

    def raster(self, t: float, robot: NDArray, belief: Belief, inflate: bool,
               marker: Marker | None = None) -> tuple[NDArray[np.bool_], int]:
        """The planning raster (blocked sub-cells) and how many moving robots ``marker`` marked in it;
        in lattice mode its moving part only (footprints and robots, no static map)."""
        grid = np.zeros_like(self.static) if self.lattice else self.static.copy()
        marked = marker(t, robot, grid) if marker is not None else 0
        # Lost and never-seen obstacles are left out: where they could be is
        # outside what the latest check cleared, unexplored space that plans
        # cross optimistically (their growing discs would close every corridor
        # of a maze); the conflict scan stops the robot before it meets them.
        grid = footprint_raster(
            belief.fresh, grid.shape, self.cells_per_unit, t,
            origin_xy=robot if inflate else None,
            robot_speed=self.scenario.robot_speed,
            horizon=self.horizon if inflate else 0.0,
            margin=self.planner.margin,
            out=grid,
        )
        return grid, marked

    def plan(self, t: float, robot: NDArray, belief: Belief, *, effort: int = 0,
             marker: Marker | None = None) -> Plan | None:
        sc = self.scenario
        for inflate in ([True, False] if self.horizon > 0 else [False]):
            blocked, marked = self.raster(t, robot, belief, inflate, marker)
            moving = None
            if self.lattice:
                moving, blocked = blocked, blocked | self.static
            problem = PlanningProblem(
                blocked=blocked, cells_per_unit=self.cells_per_unit, lower=self.lower, upper=self.upper,
                start=robot, goal=self._goal, goal_tolerance=sc.goal_tolerance, segment_ok=self._segment_ok,
                static=self.static_map if self.lattice else None, moving=moving,
                # With line of sight the clearance from the walls is kept: a plan hugging a corner ends its
                # steps where a check would leave a hidden cell within reach, where the robot may not stand.
                walls=None if self.lattice or belief.stand_reach is not None else self.static,
                # A horizon plan (GridSearch on a big walled map) is followed like a space-time one; a car-like
                # robot's replanners turn a path into curves that end at the goal.
                horizon_ok=sc.robot_model == "disc",
            )
            seed = _seed(self._rng)
            budget = self.planner.max_iterations * 4 ** min(effort, 3)
            result = solve(problem, dataclasses.replace(self.planner, max_iterations=budget), seed)
            self._stats.planning_times_s.append(result.planning_time_s)
            self._stats.planning_steps.append(round(t / sc.dt))
            partial = result.status is PlanStatus.PARTIAL
            if partial and polyline_length(result.path) < sc.robot_speed * sc.dt:
                partial = False  # less than a step toward the goal: not a plan
                log.debug("horizon plan at t=%g makes no progress", t)
            elif result.ok or partial:
                knots, times = time_parameterize(result.path, sc.robot_speed, sc.dt, t)
                return Plan(knots, times, partial=partial, marked=marked)
            log.debug("plan failed at t=%g (%s, inflate=%s)", t, result.status.value, inflate)
        return None


class SpaceTimeReplanner(_RasterPlanning):
    """OMPL in (x, y, t) around the footprints as they will be (``planning_spacetime``).

    A plan may end short of the goal (``partial``); one that makes less
    than a step of progress is refused. With ``variable_speed`` the plan
    keeps the planner's own timing (it may dawdle or wait); otherwise the
    fastest timing of the same path (with growing footprints, earlier is
    never worse). ``fallback``, when set, is asked when this one fails.
    """

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 *, cells_per_unit: int = 2, horizon: float = 100.0, variable_speed: bool = False,
                 fallback: Replanner | None = None):
        # The same static raster as an (x, y) fallback's: computed once for both.
        shared = getattr(fallback, "static", None) if getattr(fallback, "cells_per_unit", None) == cells_per_unit \
            and getattr(fallback, "planner", None) == planner else None
        super().__init__(scenario, planner, rng, stats, cells_per_unit, static=shared)
        self.horizon = horizon
        self.variable_speed = variable_speed
        self.fallback = fallback

    def plan(self, t: float, robot: NDArray, belief: Belief, *, effort: int = 0,
             marker: Marker | None = None) -> Plan | None:
        out = self.space_time(t, robot, belief)
        if out is None and self.fallback is not None:
            return self.fallback.plan(t, robot, belief, effort=effort, marker=marker)
        return out

    def space_time(self, t: float, robot: NDArray, belief: Belief) -> Plan | None:
        """A space-time plan that gets the robot closer to the goal (no fallback)."""
        from ompl_checkreset.planning_spacetime import SpaceTimeProblem, solve_space_time
        from validity.spacetime import TimedValidity

        sc = self.scenario
        # Never-seen obstacles as an arrival raster (validity.unseen); lost ones by their discs (sound).
        unseen = belief.unseen if belief.unseen is not None and belief.unseen.active else None
        validity = TimedValidity(belief.known, self.static, self.cells_per_unit, sc.robot_speed,
                                 self.planner.resolution,
                                 extra_arrival=None if unseen is None else unseen.arrival,
                                 extra_slope=0.0 if unseen is None else unseen.slope)
        problem = SpaceTimeProblem(validity, self.lower, self.upper, robot, t, self._goal, sc.goal_tolerance,
                                   self.horizon)
        result = solve_space_time(problem, self.planner, _seed(self._rng))
        self._stats.planning_times_s.append(result.planning_time_s)
        self._stats.planning_steps.append(round(t / sc.dt))
        if len(result.path) < 2:
            return None
        gain = np.hypot(*(robot - self._goal)) - np.hypot(*(result.path[-1] - self._goal))
        if result.status is not PlanStatus.EXACT and gain < sc.robot_speed * sc.dt:
            return None  # no progress worth a plan: the (x, y) planner and the checks handle it
        durations = np.diff(result.times) if self.variable_speed else None
        knots, times = time_parameterize(result.path, sc.robot_speed, sc.dt, t, min_durations=durations)
        return Plan(knots, times, partial=result.status is not PlanStatus.EXACT)
