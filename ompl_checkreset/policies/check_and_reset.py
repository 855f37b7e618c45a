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

:class:`CheckAndReset` keeps only that decision. Its parts, each replaceable:
the belief (:mod:`.belief`), a replanner (:mod:`.replanning`, or anything
with its ``plan`` method), the check triggers (:mod:`.triggers`), the
alternatives to a check (:mod:`.alternatives`), the fallback step
(:mod:`.fallback`) and, in a fleet, the peer coordinator (:mod:`.peers`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.limits import MAX_ESCAPE_HORIZON
from ompl_checkreset.path import polyline_length, position_at
from ompl_checkreset.policies.alternatives import CheckAlternatives
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.escape import Escapes
from ompl_checkreset.policies.fallback import fallback_step
from ompl_checkreset.policies.peers import PeerCoordinator, PeerPath
from ompl_checkreset.policies.plans import Plan, Replanner, delayed
from ompl_checkreset.policies.triggers import KalmanWarning, plan_allows_step
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Observation, Sensor
from validity.trajectories import hold

log = logging.getLogger(__name__)

_EPS = 1e-9

PLANNING_MODES = ("xy", "space-time")
ESCAPE_MODES = ("auto", "on", "off")
# "auto" tests escapes only with at least this many free cells per obstacle (the maze and rooms presets
# have about 1 000 each; a 64 x 48 arena with 50 obstacles, 58).
ESCAPE_AREA_PER_OBSTACLE = 200.0

# A plan made around other robots is revisited this many steps later (they have moved by then).
PEER_REVISIT_STEPS = 10
# After a shared check, a plan longer than this times the straight line to its end is revisited.
DETOUR_RATIO = 1.05

# The motion resolution of the default planner config (for a loop built without a PlannerConfig).
_DEFAULT_RESOLUTION = 0.25

__all__ = ["DETOUR_RATIO", "ESCAPE_MODES", "PLANNING_MODES", "CheckAndReset", "CheckResetConfig", "PeerPath"]


@dataclass(frozen=True)
class CheckResetConfig:
    """Knobs of the check-and-reset loop, flat (one per CLI flag and TOML key), each read by one part:

    * the replanner (``replanning``): ``planning``, ``horizon``,
      ``cells_per_unit``, ``space_time_horizon``, ``variable_speed`` (its timing);
    * the loop's back-off: ``max_retry_steps``;
    * the alternatives to a check (``alternatives``): ``variable_speed``, ``check_cost``;
    * the Kalman warning (``triggers``): ``kalman``, ``warning_horizon``,
      ``warning_distance``, ``min_check_interval``;
    * the fallback step: ``fallback_directions``;
    * the fleet's give-way: ``max_yield_wait``;
    * escapes (:mod:`.escape`): ``escape``, ``escape_horizon``.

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
        escape: ``"auto"`` (the default: on in worlds with walls,
            worst-case footprints, an unlimited sensor and at least
            ``ESCAPE_AREA_PER_OBSTACLE`` free cells per obstacle), ``"on"``
            or ``"off"``. On, the robot
            takes a plan's step only if from its end it could keep clear of
            every obstacle for ``escape_horizon`` steps with no further
            check, judged around walls (docs/concepts.md, "Escapes"); when
            the stale belief denies one it checks, and its fallback prefers
            steps that keep the deepest escape.
        escape_horizon: the depth of a full escape, steps; ``None`` (the
            default): the robot's own, :func:`default_escape_horizon`.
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
    escape: str = "auto"
    escape_horizon: int | None = None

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
        if self.escape not in ESCAPE_MODES:
            raise ConfigError("escape", f"must be one of {', '.join(ESCAPE_MODES)}, got {self.escape!r}")
        h = self.escape_horizon
        if h is not None and (isinstance(h, bool) or not isinstance(h, int) or not 1 <= h <= MAX_ESCAPE_HORIZON):
            raise ConfigError("escape_horizon",
                              f"must be an integer in [1, {MAX_ESCAPE_HORIZON}] steps or None (the robot's own), "
                              f"got {h!r}")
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


DISC_ESCAPE_HORIZON = 12  # steps: a disc robot's full escape (docs/concepts.md, "Escapes")


def default_escape_horizon(scenario: Scenario) -> int:
    """The depth of a full escape for ``scenario``'s robot, steps: 12 for a disc; for a robot that cannot
    move sideways, the steps it needs to turn a quarter turn (in place at its turn-rate bound, or on an
    arc of its turning radius at full speed), at least 2. Turning aside from an obstacle that comes at it
    head on is what such a robot needs time for. Measured on ``dense`` (docs/concepts.md, "Escapes for
    robots that cannot move sideways"): shallower left it cornered more often; deeper too, as a full
    escape is rarely held in a crowd and the robot keeps to where the deepest short one is."""
    sc = scenario
    if sc.robot_model == "disc":
        return DISC_ESCAPE_HORIZON
    if sc.robot_model == "diff-drive":
        quarter = (math.pi / 2) / (sc.max_turn_rate * sc.dt)
    else:
        quarter = (math.pi / 2) * sc.turning_radius / (sc.robot_speed * sc.dt)
    return int(min(MAX_ESCAPE_HORIZON, max(2, math.ceil(quarter - 1e-9))))


def escape_horizon(config: CheckResetConfig, scenario: Scenario) -> int:
    """``config.escape_horizon``, or the robot's own when it is ``None``."""
    return default_escape_horizon(scenario) if config.escape_horizon is None else config.escape_horizon


def escapes_on(config: CheckResetConfig, scenario: Scenario) -> bool:
    """Whether the loop tests escapes. ``"auto"``, for a disc robot: in worlds with walls, worst-case
    footprints, an unlimited sensor and at least ``ESCAPE_AREA_PER_OBSTACLE`` free cells per obstacle.
    In open space a faster robot can always get away; risk footprints are not worst-case bounds; in a
    crowd, or with never-seen obstacles possibly behind every hidden cell, a full escape is rarely there
    to hold and the test would turn most steps into flight (docs/concepts.md, "Escapes"). For a
    differential drive (:mod:`.pose_escape`): in every world, with worst-case footprints and an
    unlimited sensor; it can be cornered in open space too. For ``car`` and ``reeds-shepp``: only
    with ``"on"``."""
    sc = scenario
    if config.escape != "auto":
        return config.escape == "on"
    if sc.robot_model == "diff-drive":
        # In open space too: a robot that must turn to face away can be cornered anywhere.
        return sc.footprint != "risk" and not math.isfinite(sc.sensor_range)
    if sc.robot_model != "disc":
        # A car near a goal in the map's corner rarely holds a full escape and stalls there
        # (docs/concepts.md, "Escapes for robots that cannot move sideways"): only on request.
        return False
    if not sc.blocked.any() or sc.footprint == "risk" or math.isfinite(sc.sensor_range):
        return False
    return float((~sc.blocked).sum()) >= ESCAPE_AREA_PER_OBSTACLE * max(1, sc.obstacle_count)


def default_replanner(scenario: Scenario, planner, config: CheckResetConfig, rng: np.random.Generator,
                      stats: PolicyStats) -> Replanner:
    """The OMPL replanner ``config.planning`` names (imported here: the loop itself needs no OMPL)."""
    from ompl_checkreset.policies.replanning import SpaceTimeReplanner, XYReplanner

    k = config.cells_per_unit
    xy = XYReplanner(scenario, planner, rng, stats, cells_per_unit=k, horizon=config.horizon)
    if config.planning != "space-time":
        return xy
    return SpaceTimeReplanner(scenario, planner, rng, stats, cells_per_unit=k, horizon=config.space_time_horizon,
                              variable_speed=config.variable_speed, fallback=xy)


class CheckAndReset:
    """The check-and-reset policy (module docstring).

    Args:
        scenario: the world (start, goal, speeds, map).
        planner: the OMPL planner's :class:`~ompl_checkreset.planning.PlannerConfig`
            (for the default replanner and the planning raster's margin).
        config: the loop's knobs.
        rng: the policy's stream (one OMPL seed per solve is drawn from it).
        replanner: replaces the OMPL replanner ``config.planning`` names
            (anything with :class:`~ompl_checkreset.policies.plans.Replanner`'s
            ``plan``; a ``space_time`` method too for detours).
        check_every_step: check and replan before every step (the
            ``replan-every-step`` reference policy) instead of only when the
            footprint rule asks.
    """

    name = "check-and-reset"

    def __init__(self, scenario: Scenario, planner=None, config: CheckResetConfig | None = None,
                 rng: np.random.Generator | None = None, *, replanner: Replanner | None = None,
                 check_every_step: bool = False):
        config = config if config is not None else CheckResetConfig()
        sc = scenario
        self.scenario = scenario
        self.config = config
        self.stats = PolicyStats()
        self.belief = Belief(scenario, config.cells_per_unit)
        if replanner is None:
            if planner is None:
                raise ValueError("CheckAndReset needs a PlannerConfig or a replanner")
            replanner = default_replanner(scenario, planner, config, rng or np.random.default_rng(), self.stats)
        self.replanner = replanner
        margin = planner.margin if planner is not None else 0.5 * _DEFAULT_RESOLUTION
        self.peers = PeerCoordinator(sc.robot_radius, sc.dt, config.cells_per_unit, margin)
        if config.check_cost is not None:
            check_cost = config.check_cost
        else:  # a check in time units, from the scenario's cost model
            check_cost = sc.cost_per_check / sc.cost_per_time if sc.cost_per_time > 0 else np.inf
        detour = replanner if config.planning == "space-time" and hasattr(replanner, "space_time") else None
        self.alternatives = CheckAlternatives(sc.dt, sc.robot_speed, sc.goal, check_cost,
                                              variable_speed=config.variable_speed, detour=detour)
        self.warning: KalmanWarning | None = None  # built at the survey (it needs the obstacle count)
        self.escapes = Escapes(sc, config.cells_per_unit, escape_horizon(config, sc)) \
            if escapes_on(config, sc) else None
        self.check_every_step = check_every_step
        self._goal = np.asarray(sc.goal, dtype=float)
        self._plan: Plan | None = None
        self._conflict_time = -np.inf
        self._failures = 0  # failed plans since the last one adopted
        self._retry_at = -np.inf
        self._revisit_at = np.inf  # when to look for a shorter plan than one made around other robots
        self._marked_peers = 0  # other robots marked where they are in the latest planning raster
        self._last_unsafe = -np.inf
        self._last_short = -np.inf
        # Keep the current plan when a replan fails (``_replan``): only with line of sight in walled worlds,
        # where the loop replans every few steps (elsewhere the recorded traces keep their behaviour).
        self._keep_on_failure = bool(sc.line_of_sight and sc.blocked.any())

    # -- what the runner and the fleet see ------------------------------------

    @property
    def plan(self) -> Plan | None:
        """The plan being followed (``None``: none, the robot is on its fallback)."""
        return self._plan

    @property
    def last_seen(self) -> NDArray[np.float64] | None:
        """(N,) time of each obstacle's last sighting, ``nan`` if never seen (``None`` before the survey)."""
        return self.belief.last_seen

    def begin(self, t: float, robot_xy: NDArray, sensor: Sensor) -> None:
        """Initial survey (not counted as a check) and the first plan."""
        robot = np.asarray(robot_xy, dtype=float)
        obs = self.belief.survey(sensor, robot)
        c = self.config
        if c.kalman:
            self.warning = KalmanWarning(len(sensor), self.scenario.dt, self.scenario.bounding_radius,
                                         horizon=c.warning_horizon, distance=c.warning_distance,
                                         min_interval=c.min_check_interval)
            self.warning.update(obs)
        self._replan(t, robot)

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        """The robot's position at ``t + dt`` (module docstring)."""
        robot = np.asarray(robot_xy, dtype=float)
        dt = self.scenario.dt
        if self.check_every_step:
            self._conflict_time = -np.inf  # every step is a possible conflict
        # A check now tells something new unless one was just taken (or shared) at this instant.
        stale = self.check_every_step or self.belief.observed_at != t
        if self.warning is not None and self._safe_for_step(t) and self._warning(t):
            # Early warning: check now (an extra check, never one the footprint rule skipped) and replan.
            self._check(robot, sensor)
            self.stats.early_checks += 1
            self._replan(t, robot)
            stale = False
        if self._go(t, robot):
            return position_at(self._plan.knots, self._plan.times, t + dt)
        if self.alternatives.active and stale and self._avoid_check(t, robot) and self._go(t, robot):
            return position_at(self._plan.knots, self._plan.times, t + dt)
        # A footprint could reach the next step of the plan (or there is no
        # plan): stop here, check, reset the footprints, replan from here.
        if stale:
            self._check(robot, sensor)
        if t >= self._retry_at - _EPS:
            self._replan(t, robot)
        elif stale and self._keep_on_failure and self._plan is not None:
            self._update_conflict()  # a plan kept through a failed replan, against what this check saw
        if self._go(t, robot):
            return position_at(self._plan.knots, self._plan.times, t + dt)
        self.stats.fallback_steps += 1
        self._drop_plan()  # the robot leaves the plan
        return self._fallback(t, robot)

    def receive(self, obs: Observation, origin: NDArray, sensor: Sensor) -> None:
        """A check another robot of the fleet took at ``origin`` (sharing, ``ompl_checkreset.fleet``).

        The belief folds it in (:meth:`Belief.receive`); it is not counted as a check.
        """
        if not self.belief.receive(obs, origin, sensor):
            return
        if self.warning is not None:
            self.warning.update(obs)
        self._update_conflict()
        if self._plan is not None:
            # A shared check means this robot replans less often, so a plan with a detour would be kept
            # longer than alone: look for a shorter one at the next step (kept only if shorter).
            p = self._plan
            rest = p.knots[max(0, int(np.searchsorted(p.times, obs.time, side="right")) - 1):]
            if polyline_length(rest) > DETOUR_RATIO * float(np.hypot(*(rest[-1] - rest[0]))) + 1.0:
                self._revisit_at = min(self._revisit_at, obs.time)

    def coordinate(self, peers: list[PeerPath]) -> None:
        """In a fleet: the other robots' announced paths, before this robot's next decision."""
        self.peers.update(peers)

    def intent(self, t: float, robot: NDArray) -> tuple[NDArray, NDArray]:
        """The timed path this robot means to follow from ``robot`` at ``t``: the rest of its plan, or a
        hold where it stands if it has none."""
        if self._plan is None:
            return hold(robot, t)
        return self._plan.remaining(t, np.asarray(robot, dtype=float))

    def announced(self, t: float, robot: NDArray, nxt: NDArray) -> tuple[NDArray, NDArray]:
        """The timed path this robot announces to the fleet after deciding its step ``robot -> nxt``
        over ``[t, t + dt]``: that step, then the rest of its plan (held at the end)."""
        t1 = t + self.scenario.dt
        knots, times = np.vstack([robot, nxt]), np.array([t, t1])
        if self._plan is None:
            return knots, times
        i = int(np.searchsorted(self._plan.times, t1 + _EPS, side="right"))
        return np.vstack([knots, self._plan.knots[i:]]), np.concatenate([times, self._plan.times[i:]])

    # -- the decision's pieces ------------------------------------------------

    def _check(self, robot: NDArray, sensor: Sensor) -> None:
        obs = self.belief.check(sensor, robot)
        self.stats.checks += 1
        if self.warning is not None:
            self.warning.update(obs)

    def _warning(self, t: float) -> bool:
        """Whether a predicted obstacle course comes close to the plan soon (the Kalman early warning)."""
        return self.warning is not None and self.warning.warns(t, self._plan, self.belief.observed_at,
                                                               self.belief.radii)

    def _mark(self, t: float, robot: NDArray, grid: NDArray[np.bool_]) -> int:
        self._marked_peers = self.peers.mark(t, robot, grid)
        return self._marked_peers

    def _replan(self, t: float, robot: NDArray) -> None:
        self.stats.replans += 1
        plan = self.replanner.plan(t, robot, self.belief, effort=self._failures, marker=self._mark)
        if plan is not None:
            self._adopt(t, plan)
            if plan.marked is not None:
                self._revisit_at = t + PEER_REVISIT_STEPS * self.scenario.dt if self._marked_peers else np.inf
            return
        self.stats.failed_plans += 1
        if self._keep_on_failure and self._plan is not None:
            # With line of sight a replan follows almost every check, so a sampling planner's
            # failures (a maze, a tight budget) would send the robot on fallback steps toward the
            # straight-line goal, away along the maze. The plan it had still leads to the goal: keep
            # it, rescanned against the new belief (its steps are taken only under the same footprint
            # rule as any plan's), and retry after the back-off.
            self._update_conflict()
        else:
            self._drop_plan()
        # Back off: while the way stays blocked, a failing solve every step
        # would cost a full planning budget per step. Retry after 1, 2, 4 ...
        # up to max_retry_steps steps; the fallback keeps the robot safe meanwhile.
        self._failures += 1
        wait = min(2 ** (self._failures - 1), self.config.max_retry_steps)
        self._retry_at = t + wait * self.scenario.dt

    def _adopt(self, t: float, plan: Plan) -> None:
        self._plan = plan
        self.stats.plans.append((t, plan.knots, plan.times))
        self._update_conflict()
        self._failures = 0
        self._retry_at = -np.inf

    def _drop_plan(self) -> None:
        self._plan = None
        self._conflict_time = -np.inf

    def _update_conflict(self) -> None:
        # The robot holds at the plan's last vertex after its end (short of
        # the goal only within tolerance): scan that wait too, open-ended.
        p = self._plan
        self._conflict_time = -np.inf if p is None else self.belief.conflict_of(p.knots, p.times, partial=False)

    def _safe_for_step(self, t: float) -> bool:
        return plan_allows_step(self._plan, self._conflict_time, t, self.scenario.dt, self.belief,
                                stand=self.escapes is None)

    def _go(self, t: float, robot: NDArray) -> bool:
        """Whether the plan's next step can be taken: safe from every footprint and, in a fleet, clear of
        the other robots (giving way to them if only they are in the way)."""
        if not self._safe_for_step(t):
            return False
        if t >= self._revisit_at - _EPS:
            self._revisit(t, robot)
        if self.peers and not (self.peers.clear(t, *self._plan.remaining(t, robot)) or self._give_way(t, robot)):
            return False
        return self._escape_held(t)

    def _escape_held(self, t: float) -> bool:
        """Whether the end of the plan's next step holds a full escape (always, without escapes)."""
        if self.escapes is None:
            return True
        end = position_at(self._plan.knots, self._plan.times, t + self.scenario.dt)
        if self.escapes.depths(self.belief, end[None, :], t + self.scenario.dt)[0]:
            return True
        self.stats.count("no-escape")
        return False

    def _avoid_check(self, t: float, robot: NDArray) -> bool:
        """Before a check: take an alternative that needs none if it costs less (:mod:`.alternatives`)."""
        chosen = self.alternatives.propose(t, robot, self._plan, self.belief, self.stats)
        if chosen is None:
            return False
        self._adopt(t, chosen[1])
        log.debug("t=%g: %s instead of a check", t, chosen[0])
        return True

    def _revisit(self, t: float, robot: NDArray) -> None:
        """Replan a plan that went around other robots (they have moved since); keep the shorter one."""
        old = (self._plan, self._conflict_time)
        counters = (self.stats.failed_plans, self._failures, self._retry_at)
        left = polyline_length(self._plan.remaining(t, robot)[0])
        self._replan(t, robot)
        fresh = self._plan is not None and self._plan is not old[0]  # a failed replan may keep the old plan
        if not fresh or polyline_length(self._plan.knots) >= left - 1e-6 or not self._safe_for_step(t):
            if fresh:
                self.stats.plans.pop()  # never followed
            self._plan, self._conflict_time = old
            self.stats.failed_plans, self._failures, self._retry_at = counters
        # Again later only while other robots were still in the way of this plan.
        self._revisit_at = t + PEER_REVISIT_STEPS * self.scenario.dt if self._marked_peers else np.inf

    def _give_way(self, t: float, robot: NDArray) -> bool:
        """The plan is safe from obstacles for the next step but meets another robot: make way.

        In order: delay the plan by the fewest steps (up to
        ``max_yield_wait``) that clear it of every robot; replan with the
        robots marked (no check: the footprints are not the problem); delay
        it by one step if standing still is safe; else give up (the caller
        takes the fallback step). Returns whether a plan to follow is set.
        """
        dt = self.scenario.dt
        knots, times = self._plan.remaining(t, robot)
        for w in range(1, self.config.max_yield_wait + 1):
            k2, t2 = delayed(t, robot, knots, times, w * dt)
            if self.belief.conflict_of(k2, t2, self._plan.partial) > t + dt + _EPS and \
                    self.peers.clear(t, k2, t2):
                self._adopt(t, Plan(k2, t2, self._plan.partial))
                self.stats.count("give-way")
                return True
        saved = (self._plan, self._conflict_time)
        if t >= self._retry_at - _EPS:
            self._replan(t, robot)
            if self._safe_for_step(t) and self.peers.clear(t, *self._plan.remaining(t, robot)):
                return True
            if self._plan is None:  # no plan found: keep the old one (it is still safe from obstacles)
                self._plan, self._conflict_time = saved
            knots, times = self._plan.remaining(t, robot)
        k2, t2 = delayed(t, robot, knots, times, dt)
        partial = self._plan.partial
        if self.belief.conflict_of(k2, t2, partial) > t + dt + _EPS and \
                self.peers.conflict(k2, t2, t) > t + dt + _EPS and self.belief.standable(robot[None, :])[0]:
            self._adopt(t, Plan(k2, t2, partial))
            self.stats.count("give-way")
            return True
        return False

    def _fallback(self, t: float, robot: NDArray) -> NDArray:
        peer_clear = (lambda end: self.peers.step_clear(t, robot, end)) if self.peers else None
        end, safe, escape = fallback_step(t, robot, self.belief, self.scenario, self.config.fallback_directions,
                                          self._goal, peer_clear, self.escapes)
        if escape is not None and escape.depth < escape.horizon:
            # Said before the fact: the robot can still keep clear for ``depth`` steps, no longer
            # guaranteed unless a check shows more room.
            report = log.debug if self._last_short == t - self.scenario.dt else log.warning
            report("t=%g: no step keeps a full escape; the deepest kept is %d of %d steps", t, escape.depth,
                   escape.horizon)
            self._last_short = t
            self.stats.count("short-escape")
        if not safe:
            # Warn once per streak of such steps, not every step.
            report = log.debug if self._last_unsafe == t - self.scenario.dt else log.warning
            report("t=%g: no step is free of every footprint; moving to the largest clearance", t)
            self._last_unsafe = t
            self.stats.unsafe_steps += 1
        return end
