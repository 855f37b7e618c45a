"""Several robots, each running check and reset, sharing their checks (docs/concepts.md, "Fleets").

Every robot runs its own :class:`~ompl_checkreset.policies.CheckAndReset`
against the same ground truth. Two things tie them together:

* **Shared checks.** When a robot checks, every robot within
  ``comm_range`` of it receives the observation (``CheckAndReset.receive``):
  the obstacles it saw are reset in their beliefs too, and what it missed
  shrinks their never-seen regions. Nothing else is shared.
* **Announced plans.** After deciding its step, a robot announces its
  timed path: that step, then the rest of its plan, held at the end. The
  others treat it as an obstacle whose motion is known exactly
  (``validity.trajectories``). Robots decide in index order within a step;
  a robot's step is kept clear of every other robot's announcement over
  that step (the robots that decided before it have announced the step
  they are taking, and the ones after it will keep clear of its own), so
  no two executed steps meet. For liveness, a robot gives way over the
  whole future to robots of lower index and to robots that have stopped
  (parked at their goal, or without a plan): it delays its plan or
  replans around them.

A robot that reaches its goal parks there for the rest of the episode.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.audit import count_robot_contacts
from ompl_checkreset.episode import (
    EpisodeResult,
    Outcome,
    _build_trace,
    _Log,
    check_reachable,
    episode_result,
    planner_config,
    seen_steps,
)
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.planning import PlannerConfig
from ompl_checkreset.policies import CheckAndReset, CheckResetConfig
from ompl_checkreset.policies.check_and_reset import PeerPath
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Observation, Sensor
from ompl_checkreset.world import World
from validity.trajectories import hold

log = logging.getLogger(__name__)

Pair = tuple[tuple[float, float], tuple[float, float]]


def crossing_layout(scenario: Scenario, count: int) -> tuple[Pair, ...]:
    """``count`` (start, goal) pairs whose straight lines all cross near the map's centre.

    Robot 0 keeps the scenario's start and goal. Robot ``i`` starts on the
    map's border (inset by the robot's radius) at ``i * 180 / count`` degrees
    from robot 0's start about the centre, and is bound for the point
    opposite it through the centre.
    """
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ConfigError("robots", f"must be a whole number of robots >= 1, got {count!r}")
    c = np.array([scenario.width, scenario.height], dtype=float) / 2.0
    half = c - scenario.robot_radius - 1e-9
    start = np.asarray(scenario.start, dtype=float)
    a0 = math.atan2(start[1] - c[1], start[0] - c[0])
    out: list[Pair] = [(scenario.start, scenario.goal)]
    for i in range(1, int(count)):
        a = a0 + i * math.pi / count
        u = np.array([math.cos(a), math.sin(a)])
        with np.errstate(divide="ignore"):
            reach = np.min(np.where(np.abs(u) > 1e-12, half / np.abs(u), np.inf))
        p = c + u * reach
        q = 2 * c - p
        out.append(((float(p[0]), float(p[1])), (float(q[0]), float(q[1]))))
    return tuple(out)


def fleet_of(scenario: Scenario, robots: int | None = None) -> tuple[Pair, ...]:
    """The fleet to run: the scenario's own ``robots`` list, or ``robots`` robots laid out crossing.

    Raises :class:`ConfigError` (field ``robots``) when both are given and disagree,
    or when a generated start or goal lies in a wall.
    """
    if scenario.robots is not None:
        if robots is not None and robots != len(scenario.robots):
            raise ConfigError("robots", f"the scenario lists {len(scenario.robots)} robots; "
                              f"--robots {robots} disagrees (leave it out, or change the list)")
        return scenario.robots
    pairs = crossing_layout(scenario, 1 if robots is None else robots)
    try:
        scenario.replace(robots=pairs)
    except ConfigError as e:
        raise ConfigError("robots", f"the crossing layout for {len(pairs)} robots does not fit this map "
                          f"({e.field}: {e.message}); list starts and goals as [[robots]] in the scenario") from None
    return pairs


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


class _FleetSensor(Sensor):
    """A robot's sensor that also hands every check to the fleet (for sharing)."""

    def __init__(self, world: World, scenario: Scenario, on_check: Callable[[Observation, NDArray], None]):
        super().__init__(world, scenario.sensor_range, line_of_sight=scenario.line_of_sight,
                         blocked=scenario.blocked)
        self._on_check = on_check

    def check(self, robot_xy) -> Observation:
        obs = super().check(robot_xy)
        self._on_check(obs, np.asarray(robot_xy, dtype=float))
        return obs


@dataclass
class _Run:
    """What one simulation of (part of) a fleet leaves behind, one list entry per robot that ran."""

    scenarios: list[Scenario]
    policies: list[CheckAndReset]
    sensors: list[Sensor]
    world: World
    logs: list[_Log]
    outcomes: list[Outcome]
    wall_s: list[float]
    steps: int
    paths: NDArray[np.float64]  # (K, T+1, 2): every robot at every instant (parked robots hold)

    def results(self, pconf: PlannerConfig) -> tuple[EpisodeResult, ...]:
        """Each robot's own result, audited against the obstacles."""
        out = []
        for sc, pol, sensor, log_, outcome, wall in zip(self.scenarios, self.policies, self.sensors, self.logs,
                                                        self.outcomes, self.wall_s, strict=True):
            trace = _build_trace(sc, self.world, sensor, pol, log_)
            out.append(episode_result(sc, pconf, pol, self.world.radii, trace, outcome, wall))
        return tuple(out)


def _simulate(
    scenario: Scenario,
    pconf: PlannerConfig,
    config: CheckResetConfig,
    pairs: Sequence[Pair],
    members: Sequence[int],
    share: bool,
    comm_range: float,
) -> _Run:
    """Run robots ``members`` of the fleet ``pairs`` together (the others absent). Robot ``i`` draws
    from seed stream ``i + 1`` whoever runs with it, so a robot alone and in the fleet plan alike."""
    seqs = np.random.SeedSequence(scenario.seed).spawn(1 + len(pairs))
    # Obstacles start clear of every robot's start and goal, whoever runs (the same world alone).
    world = World(scenario.replace(robots=tuple(pairs)), np.random.default_rng(seqs[0]))
    m = len(members)
    scens = [scenario.replace(start=pairs[i][0], goal=pairs[i][1], robots=None) for i in members]
    pos = [np.asarray(sc.start, dtype=float) for sc in scens]
    pos_t = [p.copy() for p in pos]  # positions at the start of the current step
    done = [math.dist(sc.start, sc.goal) <= sc.goal_tolerance for sc in scens]
    pols: list[CheckAndReset] = []

    def deliver(sender: int) -> Callable[[Observation, NDArray], None]:
        def on_check(obs: Observation, origin: NDArray) -> None:
            if not share:
                return
            for j in range(m):
                if j != sender and not done[j] and math.dist(pos_t[j], origin) <= comm_range:
                    pols[j].receive(obs, origin, sensors[j])
        return on_check

    sensors = [_FleetSensor(world, scenario, deliver(a)) for a in range(m)]
    for a, i in enumerate(members):
        pols.append(CheckAndReset(scens[a], pconf, config, np.random.default_rng(seqs[1 + i])))
    r = scenario.robot_radius
    dt = scenario.dt
    announced = [hold(p, 0.0) for p in pos]

    def peers_of(a: int, t: float) -> list[PeerPath]:
        out = []
        for b in range(m):
            if b == a:
                continue
            knots, times = announced[b]
            still = done[b] or times[-1] <= t + dt + 1e-9
            out.append(PeerPath(knots, times, r, yield_to=b < a or still))
        return out

    logs = [_Log([p.copy()], [world.positions.copy()], []) for p in pos]
    walls = [0.0] * m
    for a in range(m):
        if done[a]:
            continue
        w0 = time.perf_counter()
        pols[a].peers = peers_of(a, 0.0) if m > 1 else None
        pols[a].begin(0.0, pos[a], sensors[a])
        announced[a] = pols[a].intent(0.0, pos[a])
        walls[a] += time.perf_counter() - w0
    max_step = scenario.robot_speed * dt * (1 + 1e-9) + 1e-12
    paths = [[p.copy()] for p in pos]  # every robot at every instant (parked robots hold)
    for k in range(scenario.max_steps):
        if all(done):
            break
        t = k * dt
        pos_t[:] = [p.copy() for p in pos]
        nxt = [p.copy() for p in pos]
        for a in range(m):
            if done[a]:
                continue
            w0 = time.perf_counter()
            pol = pols[a]
            pol.peers = peers_of(a, t) if m > 1 else None
            step = np.asarray(pol.act(t, pos[a], sensors[a]), dtype=float)
            if math.dist(step, pos[a]) > max_step:
                raise RuntimeError(f"robot {members[a]} moved {math.dist(step, pos[a]):.6g} cells in one step "
                                   f"(limit {scenario.robot_speed * dt:g})")
            nxt[a] = step
            announced[a] = pol.announced(t, pos[a], step)
            logs[a].seen.append(seen_steps(pol.last_seen, dt))
            walls[a] += time.perf_counter() - w0
        world.step()
        for a in range(m):
            if done[a]:
                paths[a].append(pos[a].copy())
                continue
            pos[a] = nxt[a]
            paths[a].append(pos[a].copy())
            logs[a].robots.append(pos[a].copy())
            logs[a].obstacles.append(world.positions.copy())
            if math.dist(pos[a], scens[a].goal) <= scens[a].goal_tolerance:
                done[a] = True
                announced[a] = hold(pos[a], t + dt)
    outcomes = [Outcome.REACHED if d else Outcome.STEP_LIMIT for d in done]
    return _Run(scens, pols, list(sensors), world, logs, outcomes, walls, len(paths[0]) - 1, np.asarray(paths))


def _configs(planner, policy_config, refuse_known_crashes: bool) -> tuple[PlannerConfig, CheckResetConfig]:
    pconf = planner_config(planner, refuse_known_crashes)
    config = policy_config if policy_config is not None else CheckResetConfig()
    if not isinstance(config, CheckResetConfig):
        raise ConfigError("policy_config", f"a fleet runs check-and-reset, which takes a CheckResetConfig, "
                          f"got {type(config).__name__}")
    return pconf, config


def _check_inputs(scenario: Scenario, pairs: Sequence[Pair], pconf: PlannerConfig) -> None:
    """As ``run_episode`` does before simulating: every robot's goal reachable, advisories logged."""
    for i, (s, g) in enumerate(pairs):
        try:
            check_reachable(scenario, s, g, pconf)
        except ConfigError as e:
            raise ConfigError("robots", f"robot {i}: {e.message}") from None
    for w in scenario.warnings():
        log.warning(w)


def run_fleet(
    scenario: Scenario,
    planner: str | PlannerConfig = "RRTConnect",
    *,
    robots: int | None = None,
    share: bool = True,
    comm_range: float = math.inf,
    policy_config: CheckResetConfig | None = None,
    recording=None,
    refuse_known_crashes: bool = True,
) -> FleetResult:
    """Run a fleet of check-and-reset robots; a pure function of the scenario (seed included) and the configs.

    Args:
        scenario: the world; its ``robots`` list, if any, is the fleet.
        planner: registry name or a full :class:`PlannerConfig` (every robot's).
        robots: without a ``robots`` list in the scenario: how many robots,
            laid out by :func:`crossing_layout` (robot 0 keeps the
            scenario's start and goal).
        share: whether a check by one robot is shared with the others.
        comm_range: a shared check reaches only robots within this many cells
            of the robot that took it (``inf``: all).
        policy_config: every robot's :class:`CheckResetConfig`.
        recording: a ``rerun.RecordingStream``: every robot with its own colour and plan.
    """
    wall0 = time.perf_counter()
    if not (comm_range > 0):
        raise ConfigError("comm_range", f"must be > 0 cells (inf: unlimited), got {comm_range!r}")
    pconf, config = _configs(planner, policy_config, refuse_known_crashes)
    pairs = fleet_of(scenario, robots)
    _check_inputs(scenario, pairs, pconf)
    run = _simulate(scenario, pconf, config, pairs, range(len(pairs)), share, comm_range)
    events, per_robot = count_robot_contacts(run.paths, np.full(len(pairs), scenario.robot_radius))
    result = FleetResult(run.results(pconf), events, tuple(int(x) for x in per_robot), bool(share),
                         float(comm_range), run.steps, scenario.collision_penalty,
                         time.perf_counter() - wall0)
    if recording is not None:
        from ompl_checkreset.recording import record_fleet

        record_fleet(result, recording,
                     planning=[(p.stats.planning_times_s, p.stats.planning_steps) for p in run.policies])
    return result


def with_sharing_baseline(result: FleetResult, scenario: Scenario, planner: str | PlannerConfig = "RRTConnect",
                          *, policy_config: CheckResetConfig | None = None) -> FleetResult:
    """``result`` with ``checks_without_sharing`` measured: the same fleet and seed, sharing off."""
    unshared = run_fleet(scenario, planner, robots=len(result.robots), share=False, policy_config=policy_config)
    return dataclasses.replace(result, checks_without_sharing=unshared.checks)


def run_alone(
    scenario: Scenario,
    planner: str | PlannerConfig = "RRTConnect",
    *,
    robots: int | None = None,
    policy_config: CheckResetConfig | None = None,
) -> tuple[EpisodeResult, ...]:
    """Each robot of the fleet in the same world with no other robot (same seed streams as in the fleet)."""
    pconf, config = _configs(planner, policy_config, True)
    pairs = fleet_of(scenario, robots)
    _check_inputs(scenario, pairs, pconf)
    out = []
    for i in range(len(pairs)):
        out.extend(_simulate(scenario, pconf, config, pairs, [i], False, math.inf).results(pconf))
    return tuple(out)
