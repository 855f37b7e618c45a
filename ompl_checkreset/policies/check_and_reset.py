"""Check and reset: follow a plan until a footprint could reach it, then check, reset, replan.

The invariant that makes it safe (docs/concepts.md): the robot only ever
executes a step whose straight segment ``[t, t + dt]`` no footprint, inflated
to the robot's time along it, covers. Footprints contain the true obstacles
while obstacles keep to their speed bound, so no executed step collides.

Per step at time ``t``:
1. If the plan's first conflict (computed once per plan and belief, since
   neither changes between checks) is later than ``t + dt``: take the step.
2. Otherwise stop here, *check* (observe the true obstacles in range),
   *reset* their footprints, and *replan* from where the robot stands.
3. If the new plan is still unsafe for the next step (an obstacle is really
   close) or no plan exists: take the safe fallback motion (the candidate
   step that no fresh footprint covers and that ends nearest the goal), or,
   if none is safe, the one ending farthest from every footprint. The next
   step checks again.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import point_square_dist, segments_hit_static, static_raster
from ompl_checkreset.path import polyline_length, position_at, time_parameterize
from ompl_checkreset.planning import PlannerConfig, PlanningProblem, PlanStatus, solve
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Observation, Sensor, cells_in_sight, cleared_subcells, walls_in_window
from validity.footprints import Footprints, first_conflict, segment_hit_times
from validity.raster import footprint_raster
from validity.trajectories import first_contact, hold
from validity.unseen import UnseenRegion, first_conflict_unless_cleared, segments_clear_unless_cleared

log = logging.getLogger(__name__)

_EPS = 1e-9

PLANNING_MODES = ("xy", "space-time")

# Robots keep this much more than the sum of their radii apart (rounding, not physics).
PEER_MARGIN = 1e-6
# Plans avoid other robots' current positions only within this many cells (farther ones move on).
PEER_MARK_DISTANCE = 10.0
# A plan made around other robots is revisited this many steps later (they have moved by then).
PEER_REVISIT_STEPS = 10
# After a shared check, a plan longer than this times the straight line to its end is revisited.
DETOUR_RATIO = 1.05


@dataclass(frozen=True)
class PeerPath:
    """Another robot of a fleet, as the policy sees it: its announced timed path.

    Attributes:
        knots, times: the timed path it announced (it holds at the last knot after the last time).
        radius: its radius, cells.
        yield_to: whether this robot gives way to it over the whole future
            (a robot of higher priority, or one that has stopped moving). Any
            other robot is only kept clear of over the next step; it gives way
            itself.
    """

    knots: NDArray[np.float64]
    times: NDArray[np.float64]
    radius: float
    yield_to: bool


@dataclass(frozen=True)
class CheckResetConfig:
    """Knobs of the check-and-reset loop.

    Attributes:
        horizon: plans avoid footprints inflated to the earliest time the robot
            could reach each point, capped at this many time units ahead
            (0, the default: plan against footprints as they are now; on 100
            seeds a horizon of 30 saved 3 to 10 % of checks for 34 to 47 %
            more path, docs/results.md).
        cells_per_unit: planning raster resolution, sub-cells per cell.
        fallback_directions: headings tried by the fallback motion.
        max_retry_steps: after failed plans, replanning backs off 1, 2, 4 ...
            steps up to this many.
        planning: ``"xy"`` (plan a path against the footprints as they are
            at the replan) or ``"space-time"`` (plan in (x, y, t) around the
            footprints as they will be when the robot gets there; a plan may
            end short of the goal, where the robot checks again).
        space_time_horizon: space-time plans end within this many time units.
        variable_speed: follow the planner's own timing (slower than the
            robot's maximum, or waiting) instead of the fastest timing of the
            same path, and before a check consider waiting or slowing down.
            With worst-case footprints neither ever avoids a check
            (docs/concepts.md); the option is there to measure that.
        check_cost: what a check costs, in time units: an alternative that
            avoids the check (wait, slow down, detour) is taken when it loses
            less time than this. ``None`` (the default): the scenario's cost
            model, ``cost_per_check / cost_per_time`` (10 by default).
        kalman: the early warning: a constant-velocity Kalman filter per
            obstacle (``ompl_checkreset.kalman``), fed by the checks, predicts
            each obstacle's course; when a predicted course comes within
            ``warning_distance`` cells (beyond the radii) of the plan in the
            next ``warning_horizon`` time units, the robot checks now, at
            most once per ``min_check_interval`` time units. It only adds
            checks: the footprint rule is applied unchanged.
        max_yield_wait: in a fleet, how many steps a robot may delay its
            plan to let a robot it gives way to pass, before it replans
            around it (``ompl_checkreset.fleet``).
    """

    horizon: float = 0.0
    cells_per_unit: int = 2
    fallback_directions: int = 16
    max_retry_steps: int = 16
    planning: str = "xy"
    space_time_horizon: float = 100.0
    variable_speed: bool = False
    check_cost: float | None = None
    kalman: bool = False
    warning_horizon: float = 20.0
    warning_distance: float = 2.0
    min_check_interval: float = 5.0
    max_yield_wait: int = 8

    def __post_init__(self) -> None:
        from ompl_checkreset.errors import ConfigError

        if not (0 <= self.horizon < float("inf")):
            raise ConfigError("horizon", f"must be a finite number >= 0 time units, got {self.horizon}")
        if self.cells_per_unit < 1:
            raise ConfigError("cells_per_unit", f"must be >= 1, got {self.cells_per_unit}")
        if self.fallback_directions < 4:
            raise ConfigError("fallback_directions", f"must be >= 4, got {self.fallback_directions}")
        if self.max_yield_wait < 0:
            raise ConfigError("max_yield_wait", f"must be >= 0 steps, got {self.max_yield_wait}")
        if self.max_retry_steps < 1:
            raise ConfigError("max_retry_steps", f"must be >= 1, got {self.max_retry_steps}")
        if self.planning not in PLANNING_MODES:
            raise ConfigError("planning", f"must be one of {', '.join(PLANNING_MODES)}, got {self.planning!r}")
        if self.check_cost is not None and not (0 <= self.check_cost < float("inf")):
            raise ConfigError("check_cost", f"must be a finite number >= 0 time units, got {self.check_cost}")
        for name in ("warning_horizon", "warning_distance", "min_check_interval"):
            if not (0 <= getattr(self, name) < float("inf")):
                raise ConfigError(name, f"must be a finite number >= 0, got {getattr(self, name)}")
        if not (0 < self.space_time_horizon < float("inf")):
            raise ConfigError("space_time_horizon", f"must be a finite number > 0, got {self.space_time_horizon}")


class CheckAndReset:
    """The check-and-reset policy (see the module docstring)."""

    name = "check-and-reset"

    def __init__(
        self,
        scenario: Scenario,
        planner: PlannerConfig,
        config: CheckResetConfig,
        rng: np.random.Generator,
    ):
        self.scenario = scenario
        self.planner = planner
        self.config = config
        self.stats = PolicyStats()
        self._rng = rng
        k = config.cells_per_unit
        sc = scenario
        # Margin of half a motion-checking step: sampled motions cannot cut
        # a corner of a blocked cell between samples (docs/concepts.md).
        self._static = static_raster(sc.blocked, sc.robot_radius, k, 0.5 * planner.resolution)
        r = sc.robot_radius
        self._lower = (r, r)
        self._upper = (sc.width - r, sc.height - r)
        self._goal = np.asarray(sc.goal, dtype=float)
        self._belief: Footprints | None = None  # every obstacle; rows of the never-seen ones are placeholders
        self._seen = np.zeros(0, dtype=bool)
        self._known: Footprints | None = None  # the footprints of the obstacles seen so far
        # Limited sensors split them: seen by the latest observation (exact discs), or seen before and
        # missed by it ("lost": a disc, but outside what that observation cleared, ``_cleared_last``).
        self._fresh: Footprints | None = None
        self._lost: Footprints | None = None
        self._cleared_last: UnseenRegion | None = None
        self._unseen: UnseenRegion | None = None  # where the never-seen ones could be (limited sensors)
        self._stand_reach: float | None = None  # with line of sight: how near a hidden cell may be
        self._fresh_mask = np.zeros(0, dtype=bool)  # the obstacles in ``_fresh``
        # In a fleet: the other robots' announced paths, set by the fleet before each step.
        self.peers: list[PeerPath] | None = None
        self._marked_peers = 0  # other robots marked where they are in the latest planning raster
        self._revisit_at = np.inf  # when to look for a shorter plan than one made around other robots
        self._knots: NDArray | None = None
        self._times: NDArray | None = None
        self._conflict_time = -np.inf
        self._partial = False
        self._kf = None
        self._last_unsafe = -np.inf
        self._observed_at = -np.inf
        self._failures = 0
        self._retry_at = -np.inf
        if config.check_cost is not None:
            self._check_cost = config.check_cost
        else:  # a check in time units, from the scenario's cost model
            self._check_cost = (scenario.cost_per_check / scenario.cost_per_time if scenario.cost_per_time > 0
                                else np.inf)

    # -- belief -------------------------------------------------------------

    def _survey(self, sensor: Sensor, robot: NDArray) -> None:
        obs = sensor.survey(robot)
        empty = Footprints(
            centers=np.zeros((len(sensor), 2)),
            seen_at=np.zeros(len(sensor)),
            speeds=sensor.speeds,
            base_radius=sensor.radii + self.scenario.robot_radius,
            shape=self.scenario.footprint_shape,
            risk_eps=self.scenario.risk_eps if self.scenario.footprint == "risk" else None,
            dt=self.scenario.dt,
        )
        self._belief = empty.reset(obs.ids, obs.positions, obs.time)
        self._seen = np.zeros(len(sensor), dtype=bool)
        self._observed_at = obs.time
        self._sensor_speeds, self._sensor_radii = sensor.speeds, sensor.radii
        if sensor.limited:
            k = self.config.cells_per_unit
            self._unseen = UnseenRegion.everywhere((self.scenario.height * k, self.scenario.width * k), k,
                                                   0.0, 0.0, len(sensor))
            if sensor.line_of_sight and self.scenario.blocked.any():
                # One step of the fastest obstacle, both radii and the raster's discretization
                # (validity.unseen: two half-diagonals, and one more for the robot's own sub-cell).
                sc = self.scenario
                self._stand_reach = (sc.max_obstacle_radius + sc.robot_radius + sc.max_obstacle_speed * sc.dt
                                     + 1.5 * np.sqrt(2.0) / k + 0.05)
        self._fold_in(obs.ids, robot, obs.time, sensor)
        if self.config.kalman:
            from ompl_checkreset.kalman import ConstantVelocityKF

            self._kf = ConstantVelocityKF(len(sensor))
            self._kf.update(obs.ids, obs.positions, obs.time)

    def _check(self, robot: NDArray, sensor: Sensor) -> None:
        obs = sensor.check(robot)
        self.stats.checks += 1
        # Reset: the footprints of the obstacles seen shrink to their true size.
        self._belief = self._belief.reset(obs.ids, obs.positions, obs.time)
        self._observed_at = obs.time
        self._fold_in(obs.ids, robot, obs.time, sensor)
        if self._kf is not None:
            self._kf.update(obs.ids, obs.positions, obs.time)

    def _fold_in(self, ids: NDArray, robot: NDArray, t: float, sensor: Sensor, own: bool = True) -> None:
        """After an observation from ``robot`` (this robot's own check, or with ``own=False`` one another
        robot shared): which obstacles are known, and what it says about the others."""
        self._seen[ids] = True
        self._known = self._belief if self._seen.all() else self._belief.take(np.flatnonzero(self._seen))
        if own or len(self._fresh_mask) != len(self._seen):
            self._fresh_mask = np.zeros(len(self._seen), dtype=bool)
        self._fresh_mask[ids] = True
        if own:
            self._lost, self._cleared_last = None, None
        if self._unseen is None:
            self._fresh = self._known
            return
        sc = self.scenario
        k = self.config.cells_per_unit
        # What the observation proves about the obstacles it missed: only needed for the never-seen
        # ones and, after an own check, for the lost ones (a shared check does not demote any).
        lost = self._seen & ~self._fresh_mask
        if self._unseen.active or (own and lost.any()):
            origin, cleared = cleared_subcells(
                robot, sensor.sensor_range, sc.blocked, k, line_of_sight=sensor.line_of_sight,
                # The world moves every obstacle as a disc of the largest radius clear of the map.
                walls_clear=sc.max_obstacle_radius > 0,
            )
            passable = None
            if sc.blocked.any() and sc.max_obstacle_radius > 0:
                passable = ~walls_in_window(sc.blocked, origin, cleared.shape, k)

            def region(prior: UnseenRegion, who: NDArray[np.bool_]) -> UnseenRegion:
                n = int(who.sum())
                speed = float(self._sensor_speeds[who].max()) if n else 0.0
                radius = float(self._sensor_radii[who].max()) + sc.robot_radius if n else 0.0
                return prior.observe(t, cleared, origin, count=n, speed=speed, base_radius=radius,
                                     passable=passable)

            if self._unseen.active:
                self._unseen = region(self._unseen, ~self._seen)
            if own and lost.any():
                blank = UnseenRegion.everywhere(self._unseen.arrival.shape, k, 0.0, 0.0, int(lost.sum()))
                self._cleared_last = region(blank, lost)
        if lost.any():
            # Lost: seen before, missed by the own latest check and by every shared check since (each of
            # them outside ``_cleared_last``; a subset of the obstacles that region was made for).
            self._fresh = self._belief.take(np.flatnonzero(self._fresh_mask))
            self._lost = self._belief.take(np.flatnonzero(lost))
        else:
            self._fresh, self._lost = self._known, None

    def receive(self, obs: Observation, origin: NDArray, sensor: Sensor) -> None:
        """A check another robot of the fleet took at ``origin`` (sharing, ``ompl_checkreset.fleet``).

        It resets the footprints of the obstacles it saw, exactly like an
        own check, and what it missed shrinks the never-seen region. It is
        not counted as a check. With an unlimited sensor it tells everything
        an own check at this instant would, so none is taken now.
        """
        if self._belief is None or not len(obs.ids):
            return
        self._belief = self._belief.reset(obs.ids, obs.positions, obs.time)
        self._fold_in(obs.ids, np.asarray(origin, dtype=float), obs.time, sensor, own=False)
        if not sensor.limited:
            self._observed_at = max(self._observed_at, obs.time)
        if self._kf is not None:
            self._kf.update(obs.ids, obs.positions, obs.time)
        self._update_conflict()
        if self._knots is not None:
            # A shared check means this robot replans less often, so a plan with a detour would be kept
            # longer than alone: look for a shorter one at the next step (kept only if shorter).
            rest = self._knots[max(0, int(np.searchsorted(self._times, obs.time, side="right")) - 1):]
            if polyline_length(rest) > DETOUR_RATIO * float(np.hypot(*(rest[-1] - rest[0]))) + 1.0:
                self._revisit_at = min(self._revisit_at, obs.time)

    def _path_conflict(self, knots: NDArray, times: NDArray) -> float:
        """First time any footprint or unseen obstacle could meet a timed path (``inf``: never)."""
        c = first_conflict(knots, times, self._fresh)
        out = np.inf if c is None else c.time
        if self._unseen is not None:
            out = min(out, self._unseen.first_conflict_time(knots, times))
        if self._lost is not None:
            out = min(out, first_conflict_unless_cleared(self._lost, self._cleared_last, knots, times))
        return out

    # -- planning -----------------------------------------------------------

    def _segment_ok(self, a: NDArray, b: NDArray) -> bool:
        return not segments_hit_static(a, b, self.scenario.robot_radius, self.scenario.blocked)[0]

    def _raster(self, t: float, robot: NDArray, inflate: bool) -> NDArray[np.bool_]:
        grid = self._static.copy()
        self._marked_peers = self._peer_raster(t, robot, grid) if self.peers else 0
        # Lost and never-seen obstacles are left out: where they could be is
        # outside what the latest check cleared, unexplored space that plans
        # cross optimistically (their growing discs would close every corridor
        # of a maze); the conflict scan stops the robot before it meets them.
        return footprint_raster(
            self._fresh,
            grid.shape,
            self.config.cells_per_unit,
            t,
            origin_xy=robot if inflate else None,
            robot_speed=self.scenario.robot_speed,
            horizon=self.config.horizon if inflate else 0.0,
            margin=0.5 * self.planner.resolution,
            out=grid,
        )

    def _peer_raster(self, t: float, robot: NDArray, grid: NDArray[np.bool_]) -> int:
        """Mark the other robots near this one where they are now, and where those this robot gives way
        to will stop; returns how many robots were marked where they are now (they will move on).

        A heuristic for the planner only (robots move): the exact timed test
        is :meth:`_peer_conflict`. A robot this one stands next to is marked
        too (the planner attaches a start in a marked sub-cell to the nearest
        free point); leaving it out had a robot plan straight through a robot
        parked beside it, wait for it for ever, and never arrive.
        """
        r = self.scenario.robot_radius
        centers, radii = [], []
        moving = 0
        for peer in self.peers:
            here = position_at(peer.knots, peer.times, t)
            # A robot far away will have moved on by the time this one gets there.
            spots = [here] if np.hypot(*(here - robot)) <= PEER_MARK_DISTANCE else []
            moving += len(spots)
            if peer.yield_to:
                spots.append(peer.knots[-1])  # where it stops: a lasting obstacle
            for c in spots:
                if np.hypot(*(c - robot)) >= r + peer.radius:
                    centers.append(c)
                    radii.append(r + peer.radius)
        if centers:
            discs = Footprints(np.asarray(centers), t, 0.0, np.asarray(radii))
            footprint_raster(discs, grid.shape, self.config.cells_per_unit, t,
                             margin=0.5 * self.planner.resolution, out=grid)
        return moving

    def _peer_conflict(self, knots: NDArray, times: NDArray, t: float, until: float | None = None) -> float:
        """First time a timed path (held at its end) meets another robot of the fleet (``inf``: never).

        Robots this robot gives way to are tested over the whole future,
        the others over the next step only (they give way themselves);
        with ``until``, every robot up to that time.
        """
        out = np.inf
        if not self.peers:
            return out
        r = self.scenario.robot_radius
        step_end = t + self.scenario.dt
        for peer in self.peers:
            end = until if until is not None else np.inf if peer.yield_to else step_end
            out = min(out, first_contact(knots, times, peer.knots, peer.times, r + peer.radius + PEER_MARGIN,
                                         t, end))
        return out

    def _peers_clear(self, t: float, robot: NDArray, knots: NDArray | None = None,
                     times: NDArray | None = None) -> bool:
        """Whether the current plan (or the given one) keeps clear of the other robots for long enough:
        a robot given way to must not be met at all, any other not within the next step."""
        if not self.peers:
            return True
        if knots is None:
            knots, times = self._remaining(t, robot)
        return self._peer_conflict(knots, times, t) == np.inf

    def _give_way(self, t: float, robot: NDArray, sensor: Sensor) -> bool:
        """The plan is safe from obstacles for the next step but meets another robot: make way.

        In order: delay the plan by the fewest steps (up to
        ``max_yield_wait``) that clear it of every robot; replan with the
        robots marked (no check: the footprints are not the problem); delay
        it by one step if standing still is safe; else give up (the caller
        takes the fallback step). Returns whether a plan to follow is set.
        """
        sc = self.scenario
        knots, times = self._remaining(t, robot)
        for w in range(1, self.config.max_yield_wait + 1):
            k2, t2 = self._delayed(t, robot, knots, times, w)
            if self._conflict_of(k2, t2, self._partial) > t + sc.dt + _EPS and self._peers_clear(t, robot, k2, t2):
                self._adopt(t, k2, t2, self._partial)
                self._count_choice("give-way")
                return True
        saved = (self._knots, self._times, self._partial, self._conflict_time)
        if t >= self._retry_at - _EPS:
            self._replan(t, robot)
            if self._safe_for_step(t) and self._peers_clear(t, robot):
                return True
            if self._knots is None:  # no plan found: keep the old one (it is still safe from obstacles)
                self._knots, self._times, self._partial, self._conflict_time = saved
            knots, times = self._remaining(t, robot)
        k2, t2 = self._delayed(t, robot, knots, times, 1)
        if self._conflict_of(k2, t2, self._partial) > t + sc.dt + _EPS and \
                self._peer_conflict(k2, t2, t) > t + sc.dt + _EPS and self._standable(robot[None, :])[0]:
            self._adopt(t, k2, t2, self._partial)
            self._count_choice("give-way")
            return True
        return False

    def _delayed(self, t: float, robot: NDArray, knots: NDArray, times: NDArray, steps: int) -> tuple[NDArray, NDArray]:
        """The rest of a plan (``knots, times`` from ``_remaining``) after waiting ``steps`` steps where the
        robot stands."""
        return np.vstack([robot, knots]), np.concatenate([[t], times + steps * self.scenario.dt])

    def _count_choice(self, name: str) -> None:
        self.stats.choices[name] = self.stats.choices.get(name, 0) + 1

    def intent(self, t: float, robot: NDArray) -> tuple[NDArray, NDArray]:
        """The timed path this robot means to follow from ``robot`` at ``t``: the rest of its plan, or a
        hold where it stands if it has none."""
        if self._knots is None:
            return hold(robot, t)
        return self._remaining(t, np.asarray(robot, dtype=float))

    def announced(self, t: float, robot: NDArray, nxt: NDArray) -> tuple[NDArray, NDArray]:
        """The timed path this robot announces to the fleet after deciding its step ``robot -> nxt``
        over ``[t, t + dt]``: that step, then the rest of its plan (held at the end)."""
        t1 = t + self.scenario.dt
        knots, times = np.vstack([robot, nxt]), np.array([t, t1])
        if self._knots is None:
            return knots, times
        i = int(np.searchsorted(self._times, t1 + _EPS, side="right"))
        return np.vstack([knots, self._knots[i:]]), np.concatenate([times, self._times[i:]])

    def _adopt(self, t: float, knots: NDArray, times: NDArray, partial: bool) -> None:
        self._knots, self._times = knots, times
        self._partial = partial
        self.stats.plans.append((t, knots, times))
        self._update_conflict()
        self._failures = 0
        self._retry_at = -np.inf

    def _space_time_candidate(self, t: float, robot: NDArray) -> tuple[NDArray, NDArray, bool] | None:
        """A space-time plan from the current belief that gets the robot closer to the goal, timed for
        execution: ``(knots, times, partial)``; ``None`` if the planner finds none."""
        from ompl_checkreset.planning_spacetime import SpaceTimeProblem, solve_space_time
        from validity.spacetime import TimedValidity

        sc = self.scenario
        # Never-seen obstacles as an arrival raster (validity.unseen); lost ones by their discs (sound).
        unseen = self._unseen if self._unseen is not None and self._unseen.active else None
        validity = TimedValidity(self._known, self._static, self.config.cells_per_unit, sc.robot_speed,
                                 self.planner.resolution,
                                 extra_arrival=None if unseen is None else unseen.arrival,
                                 extra_slope=0.0 if unseen is None else unseen.slope)
        problem = SpaceTimeProblem(validity, self._lower, self._upper, robot, t, self._goal, sc.goal_tolerance,
                                   self.config.space_time_horizon)
        result = solve_space_time(problem, self.planner, int(self._rng.integers(1, 2**31 - 1)))
        self.stats.planning_times_s.append(result.planning_time_s)
        self.stats.planning_steps.append(round(t / sc.dt))
        if len(result.path) < 2:
            return None
        gain = np.hypot(*(robot - self._goal)) - np.hypot(*(result.path[-1] - self._goal))
        if result.status is not PlanStatus.EXACT and gain < sc.robot_speed * sc.dt:
            return None  # no progress worth a plan: the (x, y) planner and the checks handle it
        if self.config.variable_speed:
            # The planner's own timing (it may dawdle or wait), rounded up to whole steps.
            knots, times = time_parameterize(result.path, sc.robot_speed, sc.dt, t,
                                             min_durations=np.diff(result.times))
        else:
            # The fastest timing of the same path: with growing footprints, earlier is never worse.
            knots, times = time_parameterize(result.path, sc.robot_speed, sc.dt, t)
        return knots, times, result.status is not PlanStatus.EXACT

    def _replan_space_time(self, t: float, robot: NDArray) -> bool:
        cand = self._space_time_candidate(t, robot)
        if cand is None:
            return False
        self._adopt(t, *cand)
        return True

    def _conflict_of(self, knots: NDArray, times: NDArray, partial: bool) -> float:
        """First conflict time of a timed plan (with the open-ended hold at its end unless it is partial)."""
        if not partial:
            knots = np.vstack([knots, knots[-1:]])
            times = np.append(times, np.inf)
        return self._path_conflict(knots, times)

    def _remaining(self, t: float, robot: NDArray) -> tuple[NDArray, NDArray]:
        """The rest of the current plan from ``robot`` at ``t``."""
        i = int(np.searchsorted(self._times, t, side="right"))
        return np.vstack([robot, self._knots[i:]]), np.concatenate([[t], self._times[i:]])

    def _avoid_check(self, t: float, robot: NDArray) -> bool:
        """Before a check: take an alternative that needs none if it costs less than a check.

        Options (``CheckResetConfig.check_cost`` against the time each loses):
        *wait* a few steps then go on, *slow* the rest of the plan down (both
        only with ``variable_speed``), *detour*: a space-time plan from the
        current belief (``planning="space-time"``). An option is feasible when
        no footprint reaches it before its end. The choice is counted in
        ``stats.choices``.
        """
        sc = self.scenario
        options: dict[str, tuple[float, NDArray, NDArray, bool]] = {}
        if self.config.variable_speed and self._knots is not None:
            knots, times = self._remaining(t, robot)
            arrival = times[-1]
            for w in (1, 2, 4, 8):
                k2, t2 = self._delayed(t, robot, knots, times, w)
                if self._conflict_of(k2, t2, self._partial) > t2[-1] + _EPS:
                    options["wait"] = (w * sc.dt, k2, t2, self._partial)
                    break
            t3 = t + 2.0 * (times - t)  # half speed
            if self._conflict_of(knots, t3, self._partial) > t3[-1] + _EPS:
                options["slow"] = (t3[-1] - arrival, knots, t3, self._partial)
        if self.config.planning == "space-time":
            self.stats.replans += 1
            cand = self._space_time_candidate(t, robot)
            if cand is not None:
                knots, times, partial = cand
                if self._conflict_of(knots, times, partial) > (times[-1] if partial else np.inf) - _EPS:
                    progress = np.hypot(*(robot - self._goal)) - np.hypot(*(knots[-1] - self._goal))
                    lost = (times[-1] - t) - progress / sc.robot_speed
                    options["detour"] = (max(0.0, lost), knots, times, partial)
        if options:
            name, (cost, knots, times, partial) = min(options.items(), key=lambda kv: kv[1][0])
            if cost < self._check_cost:
                self._adopt(t, knots, times, partial)
                self._count_choice(name)
                log.debug("t=%g: %s instead of a check (costs %.3g < %.3g)", t, name, cost, self._check_cost)
                return True
        self._count_choice("check")
        return False

    def _replan(self, t: float, robot: NDArray) -> None:
        self.stats.replans += 1
        sc = self.scenario
        if self.config.planning == "space-time" and self._replan_space_time(t, robot):
            return
        attempts = [True, False] if self.config.horizon > 0 else [False]
        for inflate in attempts:
            problem = PlanningProblem(
                blocked=self._raster(t, robot, inflate),
                cells_per_unit=self.config.cells_per_unit,
                lower=self._lower,
                upper=self._upper,
                start=robot,
                goal=self._goal,
                goal_tolerance=sc.goal_tolerance,
                segment_ok=self._segment_ok,
            )
            seed = int(self._rng.integers(1, 2**31 - 1))
            # After failures, a bigger budget: mazes and narrow passages need
            # many more samples than open space (x4 per failure, up to x64).
            budget = self.planner.max_iterations * 4 ** min(self._failures, 3)
            result = solve(problem, dataclasses.replace(self.planner, max_iterations=budget), seed)
            self.stats.planning_times_s.append(result.planning_time_s)
            self.stats.planning_steps.append(round(t / sc.dt))
            if result.ok:
                knots, times = time_parameterize(result.path, sc.robot_speed, sc.dt, t)
                self._adopt(t, knots, times, partial=False)
                self._revisit_at = t + PEER_REVISIT_STEPS * sc.dt if self._marked_peers else np.inf
                return
            log.debug("plan failed at t=%g (%s, inflate=%s)", t, result.status.value, inflate)
        self.stats.failed_plans += 1
        self._knots = self._times = None
        self._conflict_time = -np.inf
        # Back off: while the way stays blocked, a failing solve every step
        # would cost a full planning budget per step. Retry after 1, 2, 4 ...
        # up to max_retry_steps steps; the fallback keeps the robot safe meanwhile.
        self._failures += 1
        wait = min(2 ** (self._failures - 1), self.config.max_retry_steps)
        self._retry_at = t + wait * sc.dt

    def _update_conflict(self) -> None:
        if self._knots is None:
            self._conflict_time = -np.inf
            return
        # The robot holds at the plan's last vertex after its end (short of
        # the goal only within tolerance): scan that wait too, open-ended.
        knots = np.vstack([self._knots, self._knots[-1:]])
        times = np.append(self._times, np.inf)
        self._conflict_time = self._path_conflict(knots, times)

    def _safe_for_step(self, t: float) -> bool:
        if self._knots is None:
            return False
        if self._partial and t >= self._times[-1] - _EPS:
            return False  # the end of a plan that stops short of the goal: check and plan on from here
        if not self._conflict_time > t + self.scenario.dt + _EPS:
            return False
        if self._stand_reach is None:
            return True
        return self._standable(position_at(self._knots, self._times, t + self.scenario.dt)[None, :])[0]

    def _standable(self, points: NDArray) -> NDArray[np.bool_]:
        """(M,) whether a check at each point would see every cell an unseen obstacle could reach it from
        within one step (docs/concepts.md, "Limited sensor range").

        Only line of sight makes this a question: a range-only check clears
        a disc about the robot. With occlusion, a corner can hide a cell
        within reach; a robot that stopped there could find no safe move, so
        it never steps there. The robot therefore always stands where
        staying put is safe after a check.
        """
        out = np.ones(len(points), dtype=bool)
        if self._stand_reach is None or not self._unseen.active:
            return out
        sc = self.scenario
        h, w = sc.blocked.shape
        reach = self._stand_reach
        span = int(np.ceil(reach)) + 1
        for i, p in enumerate(points):
            x0, x1 = max(0, int(p[0]) - span), min(w, int(p[0]) + span + 1)
            y0, y1 = max(0, int(p[1]) - span), min(h, int(p[1]) + span + 1)
            cy, cx = np.mgrid[y0:y1, x0:x1]
            cy, cx = cy.ravel(), cx.ravel()
            near = (point_square_dist(p[0], p[1], cx, cy) <= reach) & ~sc.blocked[cy, cx]
            if near.any():
                out[i] = bool(cells_in_sight(p, np.column_stack([cx[near], cy[near]]), sc.blocked).all())
        return out

    # -- fallback -----------------------------------------------------------

    def _fallback(self, t: float, robot: NDArray) -> NDArray:
        sc = self.scenario
        n = self.config.fallback_directions
        ang = np.arange(n) * (2.0 * np.pi / n)
        unit = np.column_stack([np.cos(ang), np.sin(ang)])
        reach = sc.robot_speed * sc.dt
        cand = np.vstack([robot[None, :], robot + reach * unit, robot + 0.5 * reach * unit])
        ok = ~segments_hit_static(np.repeat(robot[None, :], len(cand), 0), cand, sc.robot_radius, sc.blocked)
        here = np.broadcast_to(robot, cand.shape)
        hit, _ = segment_hit_times(here, cand, t, t + sc.dt, self._fresh)
        safe = ok & ~np.isfinite(hit).any(axis=1)
        if self._unseen is not None:
            safe &= self._unseen.segments_clear(here, cand, t, t + sc.dt)
        if self._lost is not None:
            safe &= segments_clear_unless_cleared(self._lost, self._cleared_last, here, cand, t, t + sc.dt)
        if self._unseen is not None:
            safe[safe] = self._standable(cand[safe])
        if self.peers:
            # Clear of every other robot over the step (each candidate then holds).
            clear_of_peers = np.array([self._peer_step_clear(t, robot, c) for c in cand])
            safe &= clear_of_peers
            ok_peers = ok & clear_of_peers
            if ok_peers.any():
                ok = ok_peers
        if safe.any():
            idx = np.flatnonzero(safe)
            best = idx[np.argmin(np.hypot(*(cand[idx] - self._goal).T), axis=0)]
            return cand[best].copy()
        # Nothing is provably safe: take the valid move ending farthest from all footprints.
        idx = np.flatnonzero(ok)
        clear = self._known.clearance(cand[idx], t + sc.dt)
        if self._unseen is not None and self._unseen.active:
            # How far the unseen region is from reaching each end, in cells.
            slack = (self._unseen.arrival_at(cand[idx]) - (t + sc.dt)) / self._unseen.slope
            clear = np.minimum(clear, slack)
        # Warn once per streak of such steps, not every step.
        report = log.debug if self._last_unsafe == t - sc.dt else log.warning
        report("t=%g: no step is free of every footprint; moving to the largest clearance", t)
        self._last_unsafe = t
        self.stats.unsafe_steps += 1
        return cand[idx[np.argmax(clear)]].copy()

    def _peer_step_clear(self, t: float, robot: NDArray, end: NDArray) -> bool:
        """Whether the straight step ``robot -> end`` over ``[t, t + dt]`` keeps clear of every other robot."""
        t1 = t + self.scenario.dt
        return self._peer_conflict(np.vstack([robot, end]), np.array([t, t1]), t, until=t1) == np.inf

    # -- the Policy interface ----------------------------------------------

    @property
    def belief(self) -> Footprints | None:
        """The footprints of the obstacles seen so far, rows in the order of ``seen_ids`` (``None`` before
        the survey)."""
        return self._known

    @property
    def seen_ids(self) -> NDArray[np.int64]:
        """Indices of the obstacles seen so far."""
        return np.flatnonzero(self._seen)

    @property
    def last_seen(self) -> NDArray[np.float64] | None:
        """(N,) time of each obstacle's last sighting, ``nan`` if never seen (``None`` before the survey)."""
        if self._belief is None:
            return None
        return np.where(self._seen, self._belief.seen_at, np.nan)

    @property
    def unseen(self) -> UnseenRegion | None:
        """Where never-seen obstacles could be (``None`` with an unlimited sensor)."""
        return self._unseen

    def begin(self, t: float, robot_xy: NDArray, sensor: Sensor) -> None:
        """Initial survey (not counted as a check) and the first plan."""
        robot = np.asarray(robot_xy, dtype=float)
        self._survey(sensor, robot)
        self._replan(t, robot)

    def _warning(self, t: float) -> bool:
        """Whether a predicted obstacle course comes close to the plan soon (the Kalman early warning)."""
        if self._kf is None or self._knots is None or t - self._observed_at < self.config.min_check_interval - _EPS:
            return False
        sc = self.scenario
        times = t + sc.dt * np.arange(1, int(self.config.warning_horizon / sc.dt) + 1)
        times = times[times <= self._times[-1] + _EPS]
        if times.size == 0:
            return False
        plan = np.array([position_at(self._knots, self._times, tt) for tt in times])  # (T, 2)
        pred = self._kf.predict(times)  # (T, N, 2)
        d = np.hypot(*(pred - plan[:, None, :]).transpose(2, 0, 1))
        near = d < self._sensor_radii[None, :] + sc.robot_radius + self.config.warning_distance
        return bool(near[:, self._kf.seen].any())

    def _go(self, t: float, robot: NDArray, sensor: Sensor) -> bool:
        """Whether the plan's next step can be taken: safe from every footprint and, in a fleet, clear of
        the other robots (giving way to them if only they are in the way)."""
        if not self._safe_for_step(t):
            return False
        if t >= self._revisit_at - _EPS:
            self._revisit(t, robot)
        return self._peers_clear(t, robot) or self._give_way(t, robot, sensor)

    def _revisit(self, t: float, robot: NDArray) -> None:
        """Replan a plan that went around other robots (they have moved since); keep the shorter one."""
        old = (self._knots, self._times, self._partial, self._conflict_time)
        stats = (self.stats.failed_plans, self._failures, self._retry_at)
        left = polyline_length(self._remaining(t, robot)[0])
        self._replan(t, robot)
        if self._knots is None or polyline_length(self._knots) >= left - 1e-6 or not self._safe_for_step(t):
            if self._knots is not None:
                self.stats.plans.pop()  # never followed
            self._knots, self._times, self._partial, self._conflict_time = old
            self.stats.failed_plans, self._failures, self._retry_at = stats
        # Again later only while other robots were still in the way of this plan.
        self._revisit_at = t + PEER_REVISIT_STEPS * self.scenario.dt if self._marked_peers else np.inf

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        robot = np.asarray(robot_xy, dtype=float)
        if self._safe_for_step(t) and self._warning(t):
            # Early warning: check now (an extra check, never one the footprint rule skipped) and replan.
            self._check(robot, sensor)
            self.stats.early_checks += 1
            self._replan(t, robot)
        if self._go(t, robot, sensor):
            return position_at(self._knots, self._times, t + self.scenario.dt)
        alternatives = self.config.variable_speed or self.config.planning == "space-time"
        if alternatives and self._observed_at != t and self._avoid_check(t, robot) and self._go(t, robot, sensor):
            return position_at(self._knots, self._times, t + self.scenario.dt)
        # A footprint could reach the next step of the plan (or there is no
        # plan): stop here, check, reset the footprints, replan from here.
        if self._observed_at != t:  # a check now would tell nothing new
            self._check(robot, sensor)
        if t >= self._retry_at - _EPS:
            self._replan(t, robot)
        if self._go(t, robot, sensor):
            return position_at(self._knots, self._times, t + self.scenario.dt)
        self.stats.fallback_steps += 1
        self._knots = self._times = None  # the robot leaves the plan
        self._conflict_time = -np.inf
        return self._fallback(t, robot)
