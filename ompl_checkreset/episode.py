"""The episode runner: steps world and policy, audits every step, returns result and trace."""

from __future__ import annotations

import enum
import logging
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ompl_checkreset.audit import count_collisions
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.path import polyline_length
from ompl_checkreset.planning import PlannerConfig, planner_spec
from ompl_checkreset.policies import POLICIES, CheckAndReset, CheckResetConfig
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Sensor
from ompl_checkreset.trace import Trace
from ompl_checkreset.world import World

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
    planning_times_s: tuple[float, ...] = field(repr=False, default=(), compare=False)
    trace: Trace | None = field(repr=False, default=None, compare=False)

    @property
    def reached_goal(self) -> bool:
        return self.outcome is Outcome.REACHED

    def summary(self) -> dict:
        """The JSON summary: plain values, no trace."""
        d = {k: v for k, v in asdict(self).items() if k not in ("trace", "planning_times_s", "outcome")}
        d = {"reached_goal": self.reached_goal, "outcome": self.outcome.value, **d}
        return d


@dataclass
class _Log:
    """What the runner accumulates per step (robot and obstacles per instant, sightings per step)."""

    robots: list
    obstacles: list
    seen: list


def seen_steps(last_seen: np.ndarray, dt: float) -> np.ndarray:
    """(N,) step of each obstacle's last sighting from the policy's times (``nan``: never seen, -1)."""
    return np.where(np.isnan(last_seen), -1, np.rint(np.nan_to_num(last_seen) / dt)).astype(np.int64)


def _build_trace(scenario: Scenario, world: World, sensor: Sensor, pol, log_: _Log) -> Trace:
    """The (possibly partial) trace from what the runner logged so far."""
    dt = scenario.dt
    plans = pol.stats.plans
    robots = np.asarray(log_.robots)
    n = len(world.positions)
    offsets = np.concatenate([[0], np.cumsum([len(p[1]) for p in plans])]).astype(np.int64)
    seen = np.asarray(log_.seen, dtype=np.int64).reshape(len(log_.seen), n)
    seen = np.vstack([seen, seen[-1:] if len(seen) else np.zeros((1, n), dtype=np.int64)])
    return Trace(
        time=np.arange(len(robots)) * dt,
        robot=robots,
        obstacles=np.asarray(log_.obstacles).reshape(len(robots), -1, 2),
        robot_radius=scenario.robot_radius,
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
        seen_step=seen,
        footprint=scenario.footprint,
        risk_eps=scenario.risk_eps if scenario.footprint == "risk" else float("nan"),
    )


def planner_config(planner: str | PlannerConfig, refuse_known_crashes: bool = True) -> PlannerConfig:
    """The bridge's config for a registry name or a config; :class:`ConfigError` for a planner known to crash
    (unless ``refuse_known_crashes`` is off: the benchmark's isolated workers record the crash)."""
    pconf = planner if isinstance(planner, PlannerConfig) else PlannerConfig(planner=planner)
    if planner_spec(pconf.planner).crashes and refuse_known_crashes:
        raise ConfigError("planner", f"{pconf.planner} is known to crash the process in ompl 2.0.1; "
                          "choose another (see `ompl-checkreset planners`)")
    return pconf


def check_reachable(scenario: Scenario, start, goal, pconf: PlannerConfig) -> None:
    """Before any simulation: a goal the static map cuts off is bad input (:class:`ConfigError`), not a
    step-limit run."""
    if scenario.static_map is not None:
        from ompl_checkreset.maps import check_connected

        check_connected(scenario.blocked, start, goal, scenario.robot_radius, 0.5 * pconf.resolution)


def make_policy(
    name: str,
    scenario: Scenario,
    planner: PlannerConfig,
    rng: np.random.Generator,
    config=None,
):
    """The policy called ``name``."""
    from ompl_checkreset.policies.distance_propagation import DistancePropagation, DistancePropagationConfig
    from ompl_checkreset.policies.reference import PlanOnce, ReplanEveryStep

    if name not in POLICIES:
        raise ConfigError("policy", f"must be one of {', '.join(POLICIES)}, got {name!r}")
    want = DistancePropagationConfig if name == "distance-propagation" else CheckResetConfig
    if config is not None and not isinstance(config, want):
        raise ConfigError("policy_config", f"policy {name} takes a {want.__name__}, got {type(config).__name__}")
    if name == "distance-propagation":
        return DistancePropagation(scenario, config or DistancePropagationConfig())
    cls = {"check-and-reset": CheckAndReset, "plan-once": PlanOnce, "replan-every-step": ReplanEveryStep}[name]
    return cls(scenario, planner, config or CheckResetConfig(), rng)


def run_episode(
    scenario: Scenario,
    planner: str | PlannerConfig = "RRTConnect",
    policy: str = "check-and-reset",
    *,
    policy_config=None,
    recording=None,
    recording_prefix: str = "",
    refuse_known_crashes: bool = True,
) -> EpisodeResult:
    """Run one episode; a pure function of ``scenario`` (its seed included) and the configs.

    Args:
        scenario: the world and its seed.
        planner: registry name or a full :class:`PlannerConfig`.
        policy: policy name (see :data:`ompl_checkreset.policies.POLICIES`).
        policy_config: the policy's knobs: a ``CheckResetConfig`` (check-and-reset,
            plan-once, replan-every-step) or a ``DistancePropagationConfig``.
        recording: a ``rerun.RecordingStream`` to record the episode into
            (docs/recordings.md); also written when the episode raises.
        recording_prefix: entity-path root for this episode in the recording.
        refuse_known_crashes: raise :class:`ConfigError` for a planner the
            registry marks as crashing (the benchmark's isolated workers turn
            this off and record the crash).

    Returns:
        the metrics, with ``.trace`` holding the arrays per step.
    """
    wall0 = time.perf_counter()
    pconf = planner_config(planner, refuse_known_crashes)
    check_reachable(scenario, scenario.start, scenario.goal, pconf)
    for w in scenario.warnings():
        log.warning(w)
    # One seed, separate streams: obstacle motion never depends on planning.
    world_seq, policy_seq = np.random.SeedSequence(scenario.seed).spawn(2)
    world = World(scenario, np.random.default_rng(world_seq))
    sensor = Sensor(world, scenario.sensor_range, line_of_sight=scenario.line_of_sight, blocked=scenario.blocked)
    pol = make_policy(policy, scenario, pconf, np.random.default_rng(policy_seq), policy_config)

    dt = scenario.dt
    max_step = scenario.robot_speed * dt * (1 + 1e-9) + 1e-12
    goal = np.asarray(scenario.goal, dtype=float)
    robot = np.asarray(scenario.start, dtype=float)
    log_ = _Log([robot.copy()], [world.positions.copy()], [])
    outcome = Outcome.STEP_LIMIT
    try:
        if math.dist(robot, goal) <= scenario.goal_tolerance:
            outcome = Outcome.REACHED
        else:
            pol.begin(0.0, robot, sensor)
        for k in range(scenario.max_steps if outcome is not Outcome.REACHED else 0):
            t = k * dt
            nxt = np.asarray(pol.act(t, robot, sensor), dtype=float)
            if math.dist(nxt, robot) > max_step:
                raise RuntimeError(f"policy {pol.name} moved {math.dist(nxt, robot):.6g} cells in one step "
                                   f"(limit {scenario.robot_speed * dt:g})")
            last = getattr(pol, "last_seen", None)
            # What the robot knew when it took step k: last sighting per obstacle (-1: never seen).
            log_.seen.append(seen_steps(last, dt) if last is not None
                             else np.full(len(world.positions), k, dtype=np.int64))
            world.step()
            robot = nxt
            log_.robots.append(robot.copy())
            log_.obstacles.append(world.positions.copy())
            if math.dist(robot, goal) <= scenario.goal_tolerance:
                outcome = Outcome.REACHED
                break
    finally:
        trace = _build_trace(scenario, world, sensor, pol, log_)
        if recording is not None:
            # Imported here: the simulation core does not depend on rerun.
            from ompl_checkreset.recording import record_trace

            record_trace(trace, recording, prefix=recording_prefix, planning_times_s=pol.stats.planning_times_s,
                         planning_steps=pol.stats.planning_steps, label=f"{pconf.planner} seed {scenario.seed}")

    return episode_result(scenario, pconf, pol, world.radii, trace, outcome, time.perf_counter() - wall0)


def episode_result(scenario: Scenario, pconf: PlannerConfig, pol, radii: np.ndarray, trace: Trace,
                   outcome: Outcome, wall_time_s: float) -> EpisodeResult:
    """The metrics of one robot's episode from its policy's counters and its trace (audited here)."""
    stats = pol.stats
    robot_arr, obstacle_arr = trace.robot, trace.obstacles
    path_length = polyline_length(robot_arr)
    dt = scenario.dt
    # The audit: continuous time, on the straight segments between steps.
    collisions, bad_steps = count_collisions(robot_arr, obstacle_arr, scenario.robot_radius, radii,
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
        planner=pconf.planner,
        policy=pol.name,
        seed=scenario.seed,
        scenario=scenario.name,
        planning_times_s=tuple(stats.planning_times_s),
        trace=trace,
    )
