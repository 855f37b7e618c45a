"""Check and reset for robots that cannot move sideways: a car, a Reeds-Shepp car, a differential drive.

The loop is :class:`~ompl_checkreset.policies.check_and_reset.CheckAndReset`
unchanged in what matters for safety: the same belief, the same footprint
rule (the robot stops before the first possible conflict), the same exact
conflict scan of the timed plan. What differs is what a plan and a step may
be:

* :class:`CurvedReplanner` plans Dubins or Reeds-Shepp curves from the robot's
  pose (:mod:`ompl_checkreset.planning_se2`) over the same planning raster as
  the (x, y) replanner, and hands the loop the curve sampled at one step of
  arc length (cusps as samples of their own): a plan whose knots are the
  robot's positions at successive steps. The robot drives the chords between
  them (the simulation moves it in straight lines between steps), so the
  loop's exact scan of the knots' polyline is a scan of what it drives, and
  every chord is tested exactly against the static map. Within a step a chord
  leaves the arc by at most ``step**2 / (8 R)`` (0.025 cells for a step of 1
  and R = 5), which is the only departure from the curve, and a chord of an
  arc is a motion the car may make in the limit (``kinematics.violations``
  accepts it).
* :class:`DiffDriveReplanner` plans (x, y) paths as the disc does and turns
  in place at their vertices at the turn-rate bound (holds of the timed
  plan): a unicycle's exact motion.
* The fallback step stands still or drives one step along an arc of the
  tightest turn or straight, forward (and, for Reeds-Shepp, backward; the
  differential drive also turns in place): never sideways. Standing still
  is always allowed (the model stops instantly, as the disc robot does).
* The alternatives to a check (wait, slow down, detour) are off: a retimed
  plan would put step positions between the curve's samples.
* Escapes (:mod:`.pose_escape`; on by default, with worst-case footprints
  and an unlimited sensor): the plan's step is taken only if its end pose
  holds a full escape of the model's own moves, or the plan then those, or
  the plan reaches the goal free of conflicts; the fallback keeps the
  candidates with the deepest escape, the followed plan's next step among
  them, and among equally good ones turns toward the goal.

A rectangular robot (``Scenario.robot_shape``, centred on the pose) is
tested as its true rectangle against the map (its planner states exactly,
every step it drives by the conservative swept test, :func:`motions_hit_static`)
and as its circumscribed disc against the footprints (the belief's radius).

Each step returns ``(x, y, heading)``; the simulation logs the heading
(``Trace.robot_heading``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.geometry import discs_hit_static, segments_hit_static
from ompl_checkreset.kinematics import arc_end, wrap
from ompl_checkreset.path import position_at
from ompl_checkreset.planning import PlannerConfig, PlanStatus, planner_spec
from ompl_checkreset.planning_se2 import SE2Problem, check_se2_planner, solve_se2
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig, escape_horizon, escapes_on
from ompl_checkreset.policies.fallback import EscapeReport
from ompl_checkreset.policies.plans import Marker, Plan
from ompl_checkreset.policies.pose_escape import PoseEscapes
from ompl_checkreset.policies.replanning import XYReplanner, _seed
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.shape import StaticShapeTest, motions_hit_static

LOCAL_REACH = 4.0  # turning radii along the grid path: where a local plan's waypoint lies
LOCAL_TOLERANCE = 1.0  # cells: how near the waypoint a local plan ends
WINDING = 1.2  # a grid path this many times the straight line: local plans first
CONTROL_REACH = 15.0  # cells along the grid path: a control plan's waypoint


class CurvedReplanner(XYReplanner):
    """Dubins or Reeds-Shepp plans from the robot's pose against the planning raster (module docstring).

    ``heading`` is the robot's heading at the next ``plan`` call (the policy
    keeps it current); ``last_profile`` the heading along the last plan made:
    ``(times, headings)``, unwrapped, linear in between.
    """

    local_first = False  # the local plan before the goal's only where the way winds

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 *, cells_per_unit: int = 2):
        check_se2_planner(planner.planner)
        super().__init__(scenario, planner, rng, stats, cells_per_unit=cells_per_unit)
        self.model = scenario.motion_model
        self.heading = float(scenario.start_heading)
        self.last_profile: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        rect = scenario.robot_shape
        self._shape = None if rect is None else StaticShapeTest(rect, scenario.blocked)

    def plan(self, t: float, robot: NDArray, belief: Belief, *, effort: int = 0,
             marker: Marker | None = None) -> Plan | None:
        """A plan to the goal; when the curve planner finds none, one to a waypoint along the disc's
        grid path (GridSearch's, on the same raster) at most :data:`LOCAL_REACH` turning radii ahead, a
        partial plan: in a maze a curve through the next corridor is easy where one through all of
        them is not."""
        sc = self.scenario
        blocked, marked = self.raster(t, robot, belief, False, marker)
        local, winding = self._waypoint(robot, blocked)
        # Where the way winds (the grid path much longer than the straight line) the local plan first.
        tries = [(self._goal, sc.goal_tolerance, False)]
        if local is not None:
            tries.insert(1 if not (winding or self.local_first) else 0, (local, LOCAL_TOLERANCE, True))
        found = next(((out, partial) for goal, tolerance, partial in tries
                      if (out := self._solve(t, robot, blocked, goal, tolerance, effort,
                                             None if partial else sc.goal_heading)) is not None), None)
        if found is None:
            return None
        (poses, times), partial = found
        self.last_profile = (times, np.unwrap(poses[:, 2]))
        return Plan(poses[:, :2].copy(), times, partial=partial, marked=marked)

    def _waypoint(self, robot: NDArray, blocked: NDArray[np.bool_]) -> tuple[NDArray[np.float64] | None, bool]:
        """The local plan's waypoint on the grid path (``None``: no grid path, or the goal is that near)
        and whether the path winds (longer than :data:`WINDING` times the straight line)."""
        from ompl_checkreset.planners.grid_search import plan_on_raster

        path = plan_on_raster(blocked, self.cells_per_unit, robot, self._goal)
        if path is None:
            # The robot may stand in a sub-cell the raster's margin closes (beside a wall): the grid path
            # from the nearest open point around it will do for a waypoint.
            ring = [robot + d * np.array([math.cos(a), math.sin(a)]) for d in (0.5, 1.0)
                    for a in np.arange(8) * (math.pi / 4)]
            path = next((q for p in ring if (q := plan_on_raster(blocked, self.cells_per_unit, p, self._goal))
                         is not None), None)
        if path is None:
            return None, False
        reach = self._reach()
        seg = np.hypot(*np.diff(path, axis=0).T)
        along = np.concatenate([[0.0], np.cumsum(seg)])
        winding = bool(along[-1] > WINDING * math.dist(robot, self._goal))
        if along[-1] <= reach:
            return None, winding  # the goal itself is that close: the full solve is the local one
        i = int(np.searchsorted(along, reach)) - 1
        f = (reach - along[i]) / seg[i]
        return path[i] + f * (path[i + 1] - path[i]), winding

    def _reach(self) -> float:
        """How far along the grid path a local plan's waypoint lies, cells."""
        return LOCAL_REACH * self.scenario.turning_radius

    def _solve(self, t: float, robot: NDArray, blocked: NDArray[np.bool_], goal: NDArray, tolerance: float,
               effort: int, heading: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        sc = self.scenario
        problem = SE2Problem(blocked, self.cells_per_unit, self.lower, self.upper,
                             (float(robot[0]), float(robot[1]), self.heading), (float(goal[0]), float(goal[1])),
                             tolerance, goal_heading=heading, heading_tolerance=sc.goal_heading_tolerance,
                             exact_free=self._exact_free(),
                             pose_free=None if self._shape is None else self._shape.free)
        budget = self.planner.max_iterations * 4 ** min(effort, 3)
        step = sc.robot_speed * sc.dt
        res = solve_se2(problem, self.model, dataclasses.replace(self.planner, max_iterations=budget),
                        _seed(self._rng), ds=step)
        if not self._exact(t, res):
            return None
        poses = res.poses
        # Repeated positions (a cusp sampled twice) would be steps of no motion: keep the later pose.
        keep = np.ones(len(poses), dtype=bool)
        keep[:-1] = np.hypot(*np.diff(poses[:, :2], axis=0).T) > 1e-12
        keep[0] = True
        poses = poses[keep]
        if len(poses) < 2:
            return None
        return self._driven(t, poses)

    def _exact_free(self):
        """The exact disc-against-map test the bridges use near the start (``SE2Problem.exact_free``)."""
        r, static = self.radius, self.scenario.blocked
        return lambda x, y: not discs_hit_static(np.array([[x, y]]), r, static)[0]

    def _exact(self, t: float, res) -> bool:
        """Log the solve's time and step; whether it found an exact solution."""
        self._stats.planning_times_s.append(res.planning_time_s)
        self._stats.planning_steps.append(round(t / self.scenario.dt))
        return res.status is PlanStatus.EXACT

    def _driven(self, t: float, poses: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """``(poses, times)``, one pose per step from ``t``, unless a chord the robot drives meets the map."""
        if motions_hit_static(self.scenario, poses[:-1], poses[1:]).any():
            return None
        return poses, t + self.scenario.dt * np.arange(len(poses), dtype=float)


class ControlReplanner(CurvedReplanner):
    """A differential drive's plans from an ``ompl.control`` planner (SST, control_RRT, control_KPIECE1,
    EST: :mod:`ompl_checkreset.planning_control`): controls ``(v, w)`` held for whole steps, integrated
    exactly, so the plan's knots are the robot's poses at successive steps and each step is the chord of
    one arc of the unicycle. Local plans as :class:`CurvedReplanner`'s, always first: a random-control
    tree reaches a waypoint :data:`CONTROL_REACH` cells along the grid path far sooner, and by a shorter
    path, than a goal across the world."""

    local_first = True

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 *, cells_per_unit: int = 2):
        XYReplanner.__init__(self, scenario, planner, rng, stats, cells_per_unit=cells_per_unit)
        self.model = scenario.motion_model
        self.heading = float(scenario.start_heading)
        self.last_profile = None

    def _reach(self) -> float:
        return CONTROL_REACH

    def _solve(self, t: float, robot: NDArray, blocked: NDArray[np.bool_], goal: NDArray, tolerance: float,
               effort: int, heading: float | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        from ompl_checkreset.planning_control import ControlProblem, solve_control

        sc = self.scenario
        problem = ControlProblem(blocked, self.cells_per_unit, self.lower, self.upper,
                                 (float(robot[0]), float(robot[1]), self.heading), (float(goal[0]), float(goal[1])),
                                 v_max=sc.robot_speed, max_turn_rate=sc.max_turn_rate, dt=sc.dt,
                                 goal_tolerance=tolerance, goal_heading=heading,
                                 heading_tolerance=sc.goal_heading_tolerance, exact_free=self._exact_free())
        budget = self.planner.max_iterations * 2 ** min(effort, 2)
        res = solve_control(problem, dataclasses.replace(self.planner, max_iterations=budget), _seed(self._rng))
        # One constant control per step: the knots are the poses at successive steps.
        return self._driven(t, res.poses) if self._exact(t, res) else None


class DiffDriveReplanner(XYReplanner):
    """A differential drive's plans: the (x, y) replanner's path (any registry planner: GridSearch by
    default), driven straight along each segment after turning in place at its start to the segment's
    direction at the turn-rate bound (a hold of ``ceil(turn / (max_turn_rate dt))`` steps). That is a
    unicycle's exact motion, and the holds are waits of the timed plan, scanned like any other.
    ``heading`` and ``last_profile`` as :class:`CurvedReplanner`'s."""

    def __init__(self, scenario: Scenario, planner: PlannerConfig, rng: np.random.Generator, stats: PolicyStats,
                 *, cells_per_unit: int = 2):
        super().__init__(scenario, planner, rng, stats, cells_per_unit=cells_per_unit)
        self.heading = float(scenario.start_heading)
        self.last_profile: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        # A rectangle plans on its inscribed disc's raster, then tests its turns and segments; where they
        # meet a wall, on its circumscribed disc's (every turn in place is free there): ``_wide``.
        self._wide = None if scenario.robot_shape is None else XYReplanner(
            scenario, planner, rng, stats, cells_per_unit=cells_per_unit, radius=scenario.bounding_radius)

    def plan(self, t: float, robot: NDArray, belief: Belief, *, effort: int = 0,
             marker: Marker | None = None) -> Plan | None:
        out = self._turned(t, super().plan(t, robot, belief, effort=effort, marker=marker))
        if self._wide is not None and out is not None and self._hits_map(out):
            out = self._turned(t, self._wide.plan(t, robot, belief, effort=effort, marker=marker))
            if out is not None and self._hits_map(out):
                out = None
        if out is None:
            return None
        plan, profile = out
        self.last_profile = profile
        return plan

    def _hits_map(self, out: tuple[Plan, tuple[NDArray, NDArray]]) -> bool:
        """Whether the rectangle meets the map on a step of the plan (turns in place and segments)."""
        plan, (ht, hh) = out
        poses = np.column_stack([plan.knots, np.interp(plan.times, ht, hh)])
        return bool(motions_hit_static(self.scenario, poses[:-1], poses[1:]).any())

    def _turned(self, t: float, xy: Plan | None) -> tuple[Plan, tuple[NDArray, NDArray]] | None:
        """``xy`` with a turn in place at the start of each segment, and the heading profile."""
        sc = self.scenario
        if xy is None:
            return None
        rate = sc.max_turn_rate * sc.dt
        knots, times, ht, hh = [xy.knots[0]], [t], [t], [self.heading]
        clock, heading = t, self.heading
        for i in range(len(xy.knots) - 1):
            a, b = xy.knots[i], xy.knots[i + 1]
            d = b - a
            if np.hypot(*d) <= 1e-12:
                continue
            want = heading + float(wrap(math.atan2(d[1], d[0]) - heading))
            turn_steps = math.ceil(abs(want - heading) / rate - 1e-9)
            if turn_steps:
                clock += turn_steps * sc.dt
                knots.append(a)  # a hold: turning in place
                times.append(clock)
                ht.append(clock)
                hh.append(want)
            heading = want
            clock += xy.times[i + 1] - xy.times[i]
            knots.append(b)
            times.append(clock)
            ht.append(clock)
            hh.append(heading)
        if sc.goal_heading is not None:
            # At the goal, turn in place to the goal heading (the goal test asks for it).
            want = heading + float(wrap(sc.goal_heading - heading))
            turn_steps = math.ceil(abs(want - heading) / rate - 1e-9)
            if turn_steps:
                clock += turn_steps * sc.dt
                knots.append(knots[-1])
                times.append(clock)
                ht.append(clock)
                hh.append(want)
        plan = Plan(np.asarray(knots, dtype=float), np.asarray(times, dtype=float), partial=False, marked=xy.marked)
        return plan, (np.asarray(ht), np.asarray(hh))


class CurvedCheckAndReset(CheckAndReset):
    """Check and reset for a ``car``, ``reeds-shepp`` or ``diff-drive`` robot (module docstring)."""

    def __init__(self, scenario: Scenario, planner: PlannerConfig, config: CheckResetConfig | None = None,
                 rng: np.random.Generator | None = None):
        config = config if config is not None else CheckResetConfig()
        if config.planning != "xy":
            raise ConfigError("planning", f"a {scenario.robot_model} robot plans in (x, y, heading) only; "
                              "use planning 'xy'")
        rng = rng or np.random.default_rng()
        stats = PolicyStats()
        kind = CurvedReplanner
        if scenario.robot_model == "diff-drive":
            kind = ControlReplanner if planner_spec(planner.planner).kind == "control" else DiffDriveReplanner
        if kind is ControlReplanner and scenario.robot_shape is not None:
            # The control bridge tests a disc against the map; a rectangle's turns need its own test.
            raise ConfigError("planner", f"{planner.planner} (a control planner) does not plan for a rectangular "
                              "robot yet; use a geometric planner (GridSearch, the default)")
        replanner = kind(scenario, planner, rng, stats, cells_per_unit=config.cells_per_unit)
        super().__init__(scenario, planner, config, rng, replanner=replanner)
        self.stats = stats  # the replanner's counters are the policy's
        self.escapes = PoseEscapes(scenario, config.cells_per_unit, escape_horizon(config, scenario)) \
            if escapes_on(config, scenario) else None
        self.model = scenario.motion_model
        self.heading = float(scenario.start_heading)
        self._profile: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._fallback_heading = self.heading
        self._followed: tuple[Plan, tuple[NDArray, NDArray] | None] | None = None  # see _escape_held

    def act(self, t: float, robot_xy: NDArray, sensor) -> NDArray:
        """``(x, y, heading)`` at ``t + dt``."""
        self.replanner.heading = self.heading
        p = self._plan
        if p is not None and p.partial and t >= p.times[-1] - 1e-9:
            # A local plan (to a waypoint) ran out: plan on from here before the loop would check (the
            # new plan is scanned against the footprints as they are; a conflict still means a check).
            self._replan(t, np.asarray(robot_xy, dtype=float))
        nxt = np.asarray(super().act(t, robot_xy, sensor), dtype=float)
        if self._plan is None:  # the fallback moved it
            self.heading = self._fallback_heading
        elif self._profile is not None:
            ht, hh = self._profile
            self.heading = float(wrap(float(np.interp(t + self.scenario.dt, ht, hh))))
        return np.array([nxt[0], nxt[1], self.heading])

    def _replan(self, t: float, robot: NDArray) -> None:
        # A curve planner's plans are random curves: replanned after every check, a car that checked
        # for its escape near the goal took a new approach loop each time and circled the goal. With
        # escapes, a plan still clear of every footprint and holding its escape after a check is kept.
        p = self._plan
        if self.escapes is not None and isinstance(self.replanner, CurvedReplanner) and p is not None and \
                not (p.partial and t >= p.times[-1] - 1e-9):
            self._update_conflict()
            if self._safe_for_step(t) and self._escape_held(t):
                self.stats.count("plan-kept")
                return
        super()._replan(t, robot)

    def _adopt(self, t: float, plan: Plan) -> None:
        super()._adopt(t, plan)
        self._profile = self.replanner.last_profile

    def _avoid_check(self, t: float, robot: NDArray) -> bool:
        return False  # no retimed plans (module docstring)

    def _escape_held(self, t: float) -> bool:
        """Whether the pose at the end of the plan's next step holds a full escape (:meth:`_plan_depth`): the
        plan for a while, then one of the model's primitives (:mod:`.pose_escape`), or the plan to the goal."""
        if self.escapes is None:
            return True
        horizon = self.escapes.horizon
        if self._plan_depth(t, self._plan, self._profile, self._conflict_time, horizon) >= horizon:
            # The next fallback may need the rest of this plan as its escape.
            self._followed = (self._plan, self._profile)
            return True
        self.stats.count("no-escape")
        return False

    def _plan_depth(self, t: float, plan: Plan, profile, conflict: float, cap: int) -> int:
        """The deepest escape, up to ``cap``, from the end of ``plan``'s step over ``[t, t + dt]`` that follows
        the plan for a while, then a primitive (``PoseEscapes.along_plan``), or follows it to the goal
        (``cap``); ``conflict``: the plan's first conflict with the belief (-1: the step itself is not free
        of conflicts)."""
        dt = self.scenario.dt
        t1 = t + dt
        if not conflict > t1 + 1e-9:
            return -1
        if conflict >= t1 + (cap + 1) * dt:  # infinite too: free of conflicts for good
            return cap
        free = int(min(cap, math.ceil((conflict - t1) / dt - 1e-9) - 1))
        sc = self.scenario
        poses = np.array([self._plan_pose(plan, profile, t1 + j * dt) for j in range(free + 1)])
        # Arriving, free of conflicts, ends the episode: as good as a full escape (docs/concepts.md).
        if any(sc.at_goal(p[:2], float(p[2])) for p in poses):
            return cap
        return self.escapes.along_plan(self.belief, poses[: min(free, cap - 1) + 1], t1, free, cap)

    def _plan_pose(self, plan: Plan, profile, t: float) -> NDArray[np.float64]:
        """The pose ``(x, y, heading)`` on ``plan`` at ``t`` (held at its end)."""
        end = position_at(plan.knots, plan.times, t)
        heading = self.heading if profile is None else float(np.interp(t, *profile))
        return np.array([end[0], end[1], heading])

    def _fallback(self, t: float, robot: NDArray) -> NDArray:
        # The plan whose step the robot took last, if it held the escape then: its next step is a candidate,
        # as deep as the plan is free of conflicts now (docs/concepts.md, "Escapes").
        extra = None
        followed, self._followed = self._followed, None
        if self.escapes is not None and followed is not None:
            plan, profile = followed
            t1 = t + self.scenario.dt
            conflict = self.belief.conflict_of(*plan.remaining(t, robot), partial=False)
            depth = self._plan_depth(t, plan, profile, conflict, 2 * self.escapes.horizon)
            if depth >= 0:
                extra = (self._plan_pose(plan, profile, t1), depth)
        end, heading, safe, escape, took_extra = curved_fallback_step(
            t, robot, self.heading, self.belief, self.scenario, self._goal, self.escapes, extra)
        if took_extra:
            self._followed = followed  # still on that plan: it stays the escape
        self._fallback_heading = heading
        if escape is not None and escape.depth < escape.horizon:
            self.stats.count("short-escape")
        if not safe:
            self.stats.unsafe_steps += 1
        return end


def curved_fallback_step(t: float, robot: NDArray, heading: float, belief: Belief, scenario: Scenario,
                         goal: NDArray, escapes: PoseEscapes | None = None,
                         extra: tuple[NDArray, int] | None = None
                         ) -> tuple[NDArray[np.float64], float, bool, EscapeReport | None, bool]:
    """``(end, heading, safe, escape, took_extra)``: stand still, or one step (or half a step) along the
    tightest turn either way or straight, forward (and backward for Reeds-Shepp); as
    ``fallback.fallback_step`` the safe candidate nearest the goal (with escapes, among those holding the
    deepest escape, or any full one when some hold twice the horizon), else the valid one farthest from
    every footprint. ``extra``: one more candidate, ``(pose at t + dt, the escape depth it holds at least)``,
    a step of a plan (valid against the map, and safe when its depth is at least 0); ``took_extra``
    says whether it was chosen."""
    sc = scenario
    step = sc.robot_speed * sc.dt
    x, y = float(robot[0]), float(robot[1])
    poses = [(x, y, heading)]
    if sc.robot_model == "diff-drive":
        # Turning in place either way at the bound, or driving forward while turning at most that much.
        rate = sc.max_turn_rate * sc.dt
        poses += [(x, y, heading - rate), (x, y, heading + rate)]
        arcs = [(L, c) for L in (step, 0.5 * step) for c in (-rate / L, 0.0, rate / L)]
    else:
        k = 1.0 / sc.turning_radius
        lengths = [step, 0.5 * step] + ([-step, -0.5 * step] if sc.robot_model == "reeds-shepp" else [])
        arcs = [(L, c) for L in lengths for c in (-k, 0.0, k)]
    poses += [arc_end(x, y, heading, L, c) for L, c in arcs]
    cand = np.array([p[:2] for p in poses])
    here = np.broadcast_to(robot, cand.shape)
    if sc.robot_shape is None:
        ok = ~segments_hit_static(np.ascontiguousarray(here), cand, sc.robot_radius, sc.blocked)
        lo, hi = sc.robot_radius, np.array([sc.width, sc.height]) - sc.robot_radius
        ok &= np.all((cand >= lo - 1e-9) & (cand <= hi + 1e-9), axis=1)
        ok[np.all(cand == robot, axis=1)] = True  # standing still (turning or not) is always a motion it may make
    else:
        # The rectangle over each candidate motion (its map edge too); a turn in place can meet a wall.
        ok = ~motions_hit_static(sc, np.array([poses[0]] * len(poses)), np.array(poses))
        ok[0] = True  # standing still is always a motion it may make
    safe = ok & belief.segments_clear(here, cand, t, t + sc.dt)
    if escapes is not None and (ok & ~safe).any():
        # The arrival bounds around walls prove some motions the Euclidean footprints do not.
        more = np.flatnonzero(ok & ~safe)
        safe[more] = escapes.segments_clear(belief, here[more], cand[more], t, t + sc.dt)
    if belief.unseen is not None:
        safe[safe] = belief.standable(cand[safe])
    if extra is not None:
        poses.append(tuple(float(v) for v in extra[0]))
        cand = np.vstack([cand, extra[0][None, :2]])
        ok, safe = np.append(ok, True), np.append(safe, extra[1] >= 0)
    if safe.any():
        idx = np.flatnonzero(safe)
        report = None
        if escapes is not None:
            # As fallback.fallback_step: any full escape if some candidate has room to spare, else the deepest.
            horizon = escapes.horizon
            depth = escapes.depth_of(belief, np.array(poses)[idx], t + sc.dt, 2 * horizon)
            if extra is not None and idx[-1] == len(cand) - 1:
                depth[-1] = max(depth[-1], extra[1])
            best_depth = int(depth.max())
            idx = idx[depth >= (horizon if best_depth == 2 * horizon else best_depth)]
            report = EscapeReport(best_depth, horizon)
        best = _nearest_goal(idx, cand, poses, goal, sc.robot_model == "reeds-shepp")
        # Wrapped: OMPL's curve spaces hold a heading in [-pi, pi] and refuse a start outside it.
        return cand[best].copy(), float(wrap(poses[best][2])), True, report, extra is not None and \
            best == len(cand) - 1
    idx = np.flatnonzero(ok)
    clear = belief.clearance(cand[idx], t + sc.dt)
    best = int(idx[np.argmax(clear)])
    return cand[best].copy(), float(wrap(poses[best][2])), False, None, extra is not None and best == len(cand) - 1


def _nearest_goal(idx: NDArray, cand: NDArray, poses: list, goal: NDArray, reverses: bool) -> int:
    """The candidate of ``idx`` nearest the goal; among equally near ones (standing and turning in place),
    the one facing the goal best (either way for a robot that reverses): a robot that stands facing a
    wall must turn to get anywhere."""
    dist = np.round(np.hypot(*(cand[idx] - goal).T), 9)
    to_goal = np.arctan2(goal[1] - cand[idx, 1], goal[0] - cand[idx, 0])
    off = np.abs(wrap(to_goal - np.array([poses[i][2] for i in idx])))
    if reverses:
        off = np.minimum(off, math.pi - off)
    return int(idx[np.lexsort((off, dist))[0]])
