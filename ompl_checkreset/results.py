"""What an episode returns: its outcome, its metrics and its trace, for one robot or a fleet.

The audit lives here too: a result's collision counts come from the
continuous-time audit of its trace (``ompl_checkreset.audit``), never from
what the policy believed.
"""

from __future__ import annotations

import enum
import logging
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ompl_checkreset.audit import count_collisions, count_rect_collisions
from ompl_checkreset.path import polyline_length
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.trace import Trace

log = logging.getLogger(__name__)


class Outcome(enum.Enum):
    """How an episode ended."""

    REACHED = "reached"
    STEP_LIMIT = "step_limit"


@dataclass(frozen=True)
class EpisodeResult:
    """Metrics of one episode (and its trace).

    Attributes:
        outcome: reached the goal or hit the step limit.
        collisions: contact onsets found by the continuous-time audit.
        checks: checks taken (the initial survey is not one).
        replans: planner calls that could adopt a plan (after checks, or after a fallback).
        failed_plans: replans that found no plan.
        fallback_steps: steps taken by the fallback motion.
        early_checks: checks the Kalman early warning added (counted in ``checks`` too).
        detours, waits, slowdowns: times a check was due and the loop took
            that alternative instead (``CheckResetConfig.check_cost``).
        unsafe_steps: fallback steps on which no candidate step was provably
            safe (the robot was cornered; the guarantee lapsed for that step).
        steps, sim_time: steps run and simulated time.
        path_length: distance the robot travelled, cells.
        straight_line: start-goal distance, cells.
        planning_time_s: total solve wall time; ``planning_times_s`` per call.
        wall_time_s: wall time of the whole episode.
        cost: the scenario's cost model applied to checks, time, path and collisions.
        optimal_length, bucket: the Moving AI ``.scen`` line's optimal length and bucket
            (``Scenario.optimal_length``, ``Scenario.bucket``; ``None`` otherwise).
        path_over_optimal: ``path_length / optimal_length`` when the goal was reached and the
            optimum is known and positive, else ``None`` (below 1 is possible: docs/maps.md).
        units: the unit of ``path_length``, ``straight_line``, ``optimal_length`` and of the
            trace: the scenario's, ``"cells"`` or ``"m"`` (``Scenario.units``).
    """

    outcome: Outcome
    collisions: int
    checks: int
    replans: int
    failed_plans: int
    fallback_steps: int
    unsafe_steps: int
    early_checks: int
    detours: int
    waits: int
    slowdowns: int
    steps: int
    sim_time: float
    path_length: float
    straight_line: float
    planning_time_s: float = field(compare=False)
    wall_time_s: float = field(compare=False)
    cost: float
    planner: str
    policy: str
    seed: int
    scenario: str
    optimal_length: float | None = None
    bucket: int | None = None
    path_over_optimal: float | None = None
    units: str = "cells"
    planning_times_s: tuple[float, ...] = field(repr=False, default=(), compare=False)
    trace: Trace | None = field(repr=False, default=None, compare=False)

    @property
    def reached_goal(self) -> bool:
        return self.outcome is Outcome.REACHED

    def to_metres(self, frame) -> EpisodeResult:
        """This result (in cells) in metres of ``frame`` (a :class:`~ompl_checkreset.units.MapFrame`); ratios,
        counts and times are the same in both."""
        from dataclasses import replace

        m = frame.length_to_metres
        return replace(self, path_length=m(self.path_length), straight_line=m(self.straight_line),
                       optimal_length=None if self.optimal_length is None else m(self.optimal_length), units="m",
                       trace=None if self.trace is None else self.trace.to_metres(frame))

    def summary(self) -> dict:
        """The JSON summary: plain values, no trace."""
        d = {k: v for k, v in asdict(self).items() if k not in ("trace", "planning_times_s", "outcome")}
        d = {"reached_goal": self.reached_goal, "outcome": self.outcome.value, **d}
        return d


@dataclass(frozen=True)
class FleetResult:
    """The metrics of one fleet episode.

    Attributes:
        robots: each robot's own result (its trace ends when it arrives);
            ``collisions`` there counts contacts with obstacles only.
        robot_collisions: contact onsets between two robots (continuous-time audit).
        robot_collisions_per_robot: those contacts each robot took part in.
        share: whether checks were shared.
        comm_range: how far a shared check carries, cells.
        steps: steps simulated (until every robot arrived, or the step limit).
        wall_time_s: wall time of the whole episode.
        collision_penalty: the scenario's, charged per robot-robot contact too.
        checks_without_sharing: total checks of the same fleet, same seed,
            without sharing (``None`` unless measured: :func:`with_sharing_baseline`).
    """

    robots: tuple[EpisodeResult, ...]
    robot_collisions: int
    robot_collisions_per_robot: tuple[int, ...]
    share: bool
    comm_range: float
    steps: int
    collision_penalty: float
    wall_time_s: float = field(compare=False)
    checks_without_sharing: int | None = None

    @property
    def reached_goal(self) -> bool:
        return all(r.reached_goal for r in self.robots)

    @property
    def collisions(self) -> int:
        """Robot-obstacle collisions, all robots."""
        return sum(r.collisions for r in self.robots)

    @property
    def checks(self) -> int:
        return sum(r.checks for r in self.robots)

    @property
    def arrival_times(self) -> tuple[float | None, ...]:
        return tuple(r.sim_time if r.reached_goal else None for r in self.robots)

    @property
    def makespan(self) -> float | None:
        """When the last robot arrived (``None`` unless all did)."""
        return max(r.sim_time for r in self.robots) if self.reached_goal else None

    @property
    def sum_of_arrival_times(self) -> float | None:
        return sum(r.sim_time for r in self.robots) if self.reached_goal else None

    @property
    def cost(self) -> float:
        """Every robot's cost, plus the collision penalty once per robot-robot contact."""
        return sum(r.cost for r in self.robots) + self.collision_penalty * self.robot_collisions

    def summary(self) -> dict:
        """The JSON summary: fleet metrics, then one entry per robot."""
        per = []
        for r, rc in zip(self.robots, self.robot_collisions_per_robot, strict=True):
            d = r.summary()
            d["robot_collisions"] = rc
            per.append(d)
        out = {
            "robots": len(self.robots),
            "share": self.share,
            "comm_range": self.comm_range if math.isfinite(self.comm_range) else "inf",
            "reached_goal": self.reached_goal,
            "collisions": self.collisions,
            "robot_collisions": self.robot_collisions,
            "checks": self.checks,
            "checks_per_robot": [r.checks for r in self.robots],
            "makespan": self.makespan,
            "sum_of_arrival_times": self.sum_of_arrival_times,
            "steps": self.steps,
            "cost": self.cost,
            "wall_time_s": self.wall_time_s,
            "wall_time_per_step_s": self.wall_time_s / max(1, self.steps),
        }
        if self.checks_without_sharing is not None:
            out["checks_without_sharing"] = self.checks_without_sharing
            out["checks_saved_by_sharing"] = self.checks_without_sharing - self.checks
        out["per_robot"] = per
        return out


def build_trace(scenario: Scenario, world, sensor, plans: list, robots: list, obstacles: list,
                seen: list, headings: list | None = None) -> Trace:
    """A robot's (possibly partial) trace from what the simulation logged: its position and the obstacles at
    each instant, its last sightings per step, its sensor's checks and its adopted plans."""
    dt = scenario.dt
    # A run cut short between the two appends of one instant has one more robot row than obstacle rows.
    rows = min(len(robots), len(obstacles))
    robots, obstacles = robots[:rows], obstacles[:rows]
    robots_arr = np.asarray(robots)
    n = len(world.positions)
    offsets = np.concatenate([[0], np.cumsum([len(p[1]) for p in plans])]).astype(np.int64)
    # One row per instant: a run cut short mid-step (an exception, Ctrl-C) has logged the sighting of a
    # step it never took; a finished one has no row for its last instant (it repeats the one before).
    seen_arr = np.asarray(seen, dtype=np.int64).reshape(len(seen), n)[: len(robots_arr)]
    pad = len(robots_arr) - len(seen_arr)
    last = seen_arr[-1:] if len(seen_arr) else np.zeros((1, n), dtype=np.int64)
    seen_arr = np.vstack([seen_arr, np.repeat(last, pad, axis=0)])
    return Trace(
        time=np.arange(len(robots_arr)) * dt,
        robot=robots_arr,
        obstacles=np.asarray(obstacles).reshape(len(robots_arr), -1, 2),
        robot_radius=scenario.bounding_radius,  # a rectangle's circumscribed disc (its footprints')
        obstacle_radius=world.radii.copy(),
        robot_speed=scenario.robot_speed,
        obstacle_speed=world.speeds.copy(),
        dt=dt,
        start=np.asarray(scenario.start, dtype=float),
        goal=np.asarray(scenario.goal, dtype=float),
        goal_tolerance=scenario.goal_tolerance,
        checks=np.asarray([round(tc / dt) for tc in sensor.check_times], dtype=np.int64),
        static_map=scenario.blocked.copy(),
        plan_steps=np.asarray([round(p[0] / dt) for p in plans], dtype=np.int64),
        plan_offsets=offsets,
        plan_points=np.concatenate([p[1] for p in plans]) if plans else np.empty((0, 2)),
        plan_times=np.concatenate([p[2] for p in plans]) if plans else np.empty(0),
        seed=scenario.seed,
        seen_step=seen_arr,
        footprint=scenario.footprint,
        risk_eps=scenario.risk_eps if scenario.footprint == "risk" else float("nan"),
        robot_heading=None if headings is None else np.asarray(headings[: len(robots_arr)], dtype=float),
        robot_length=scenario.robot_length,
        robot_width=scenario.robot_width,
    )


def over_optimal(path_length: float, optimal_length: float | None, reached: bool) -> float | None:
    """``path_length / optimal_length`` for an arrival with a known positive optimum, else ``None``."""
    if not reached or optimal_length is None or not optimal_length > 0:
        return None
    return float(path_length / optimal_length)


def episode_result(scenario: Scenario, planner: str, policy: str, stats: PolicyStats, radii: np.ndarray,
                   trace: Trace, outcome: Outcome, wall_time_s: float) -> EpisodeResult:
    """The metrics of one robot's episode from its policy's counters and its trace (audited here)."""
    robot_arr, obstacle_arr = trace.robot, trace.obstacles
    path_length = polyline_length(robot_arr)
    dt = scenario.dt
    # The audit: continuous time, on the straight segments between steps.
    if scenario.robot_shape is None:
        collisions, bad_steps = count_collisions(robot_arr, obstacle_arr, scenario.robot_radius, radii,
                                                 scenario.blocked)
    else:  # the rectangle at its heading (audit.count_rect_collisions)
        poses = np.column_stack([robot_arr, trace.robot_heading])
        collisions, bad_steps = count_rect_collisions(poses, obstacle_arr, scenario.robot_shape, radii,
                                                      scenario.blocked)
    if collisions:
        log.warning("%d collision(s); contact during steps %s", collisions, bad_steps.tolist()[:20])
    steps = trace.steps
    return EpisodeResult(
        outcome=outcome,
        collisions=collisions,
        checks=stats.checks,
        replans=stats.replans,
        failed_plans=stats.failed_plans,
        fallback_steps=stats.fallback_steps,
        unsafe_steps=stats.unsafe_steps,
        early_checks=stats.early_checks,
        detours=stats.choices.get("detour", 0),
        waits=stats.choices.get("wait", 0),
        slowdowns=stats.choices.get("slow", 0),
        steps=steps,
        sim_time=steps * dt,
        path_length=path_length,
        straight_line=scenario.straight_line,
        planning_time_s=float(sum(stats.planning_times_s)),
        wall_time_s=wall_time_s,
        cost=scenario.episode_cost(stats.checks, steps * dt, path_length, collisions),
        planner=planner,
        policy=policy,
        seed=scenario.seed,
        scenario=scenario.name,
        planning_times_s=tuple(stats.planning_times_s),
        trace=trace,
        optimal_length=scenario.optimal_length,
        bucket=scenario.bucket,
        path_over_optimal=over_optimal(path_length, scenario.optimal_length, outcome is Outcome.REACHED),
    )
