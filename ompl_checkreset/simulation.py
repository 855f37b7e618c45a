"""The simulation core: one world, one or more robots, each driven by a policy, stepped in lockstep.

:class:`Simulation` owns everything that is ground truth or bookkeeping:
the world and its obstacles, one sensor per robot (with shared checks in a
fleet), the speed guard (no step longer than ``robot_speed * dt``), the goal
test, the per-step log that becomes each robot's :class:`~ompl_checkreset.trace.Trace`,
and the audit (in :mod:`ompl_checkreset.results`). Policies only decide.

It follows Gymnasium's contract: :meth:`Simulation.reset` with a seed, then
:meth:`Simulation.step` until ``done``; every run is a pure function of the
scenario and the seed. ``run_episode`` is its one-robot case and
``run_fleet`` its K-robot case (docs/api.md has a runnable example with a
policy of your own).

Seeding: ``SeedSequence(seed).spawn(1 + K)``: the world draws from stream 0,
robot ``i`` from stream ``i + 1``, whoever runs with it, so a robot alone and
in a fleet draws alike.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.policies.base import Policy
from ompl_checkreset.policies.peers import PeerPath
from ompl_checkreset.results import EpisodeResult, FleetResult, Outcome, build_trace, episode_result
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Observation, Sensor
from ompl_checkreset.trace import Trace
from ompl_checkreset.world import World
from validity.trajectories import hold

Pair = tuple[tuple[float, float], tuple[float, float]]
# Builds robot ``index``'s policy for its own scenario (its start and goal) from its seed stream.
PolicyFactory = Callable[[int, Scenario, np.random.Generator], Policy]


class FleetPolicy(Policy, Protocol):
    """What a policy needs beyond :class:`Policy` to run in a fleet (``CheckAndReset`` has it)."""

    def coordinate(self, peers: list[PeerPath]) -> None: ...

    def intent(self, t: float, robot: NDArray[np.float64]) -> tuple[NDArray, NDArray]: ...

    def announced(self, t: float, robot: NDArray[np.float64], nxt: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        ...

    def receive(self, obs: Observation, origin: NDArray[np.float64], sensor: Sensor) -> None: ...


class Observer(Protocol):
    """Told when a run ends, normally or by an exception (``error``); e.g. a recorder. An observer may also
    have ``on_step(sim)``, called by :meth:`Simulation.run` after every step (e.g. a progress bar)."""

    def on_end(self, sim: Simulation, error: BaseException | None) -> None: ...


def seen_steps(last_seen: NDArray[np.float64], dt: float) -> NDArray[np.int64]:
    """(N,) step of each obstacle's last sighting from the policy's times (``nan``: never seen, -1)."""
    return np.where(np.isnan(last_seen), -1, np.rint(np.nan_to_num(last_seen) / dt)).astype(np.int64)


class _SharingSensor(Sensor):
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
class _Robot:
    """One robot's state and log in a run."""

    index: int  # in the fleet (its seed stream is index + 1)
    scenario: Scenario  # its own start and goal
    policy: Policy
    sensor: Sensor
    position: NDArray[np.float64]
    done: bool
    robots: list[NDArray] = field(default_factory=list)  # its position at each instant under way
    obstacles: list[NDArray] = field(default_factory=list)
    seen: list[NDArray] = field(default_factory=list)  # last sighting per obstacle, per step taken
    wall_s: float = 0.0
    announced: tuple[NDArray, NDArray] | None = None
    headings: list[float] | None = None  # its heading at each instant, for a robot model that has one
    _last: object = None  # the last ``last_seen`` object and its steps (unchanged between observations)
    _last_steps: NDArray | None = None

    def log_seen(self, k: int, n: int, dt: float) -> None:
        last = self.policy.last_seen
        if last is None:  # a policy that sees every obstacle every step
            self.seen.append(np.full(n, k, dtype=np.int64))
            return
        if last is not self._last or last.flags.writeable:
            self._last, self._last_steps = last, seen_steps(last, dt)
        self.seen.append(self._last_steps)


@dataclass(frozen=True)
class StepReport:
    """What :meth:`Simulation.step` did: the time reached, every robot's position then, and whether the
    run is over (``terminated``: every robot arrived; ``truncated``: the step limit)."""

    time: float
    positions: NDArray[np.float64]
    arrived: tuple[bool, ...]
    terminated: bool
    truncated: bool


class Simulation:
    """One world and its robots, stepped in lockstep (module docstring).

    Args:
        scenario: the world; its ``seed`` unless :meth:`reset` gets one.
        policy: builds each robot's policy: ``factory(index, robot_scenario, rng)``.
        robots: the fleet's ``(start, goal)`` pairs (``None``: one robot, the
            scenario's start and goal).
        members: which robots of ``robots`` run (the others are absent; default all).
        share: a check by one robot reaches the others (fleets).
        comm_range: only those within this distance of the checker.
        observers: told when a run ends (also by an exception).
        planner_name, policy_name: labels for the results.

    ``robots`` and ``comm_range`` are in the scenario's units. A scenario in metres
    (``Scenario.units``) is run in cells: ``self.scenario`` is its cells version
    (``Scenario.in_cells``), which the policies and the step reports see;
    :meth:`trace` and :meth:`result` come back in metres.
    """

    def __init__(self, scenario: Scenario, policy: PolicyFactory, *, robots: Sequence[Pair] | None = None,
                 members: Sequence[int] | None = None, share: bool = True, comm_range: float = math.inf,
                 observers: Sequence[Observer] = (), planner_name: str = "", policy_name: str = ""):
        if not (comm_range > 0):
            raise ConfigError("comm_range", f"must be > 0 cells (inf: unlimited), got {comm_range!r}")
        # Metres are converted here, at the edge, and back in trace() and result().
        self.frame = scenario.frame if scenario.units == "m" else None
        self.scenario = scenario.in_cells()
        self.factory = policy
        self.pairs: tuple[Pair, ...] | None = tuple(robots) if robots is not None else None
        if self.frame is not None:
            f = self.frame
            comm_range = f.length_to_cells(comm_range)
            if self.pairs is not None:
                self.pairs = tuple((tuple(f.to_cells(a).tolist()), tuple(f.to_cells(b).tolist()))
                                   for a, b in self.pairs)
        count = 1 if self.pairs is None else len(self.pairs)
        self.members = tuple(range(count)) if members is None else tuple(members)
        self.share = bool(share)
        self.comm_range = float(comm_range)
        self.observers = tuple(observers)
        self.planner_name = planner_name
        self.policy_name = policy_name
        self.world: World | None = None
        self.robots: list[_Robot] = []
        self.steps = 0
        self._paths: list[list[NDArray]] = []
        self._wall0 = 0.0

    # -- Gymnasium's contract ---------------------------------------------------

    @property
    def fleet(self) -> bool:
        """Whether robots share the world (announced paths, shared checks)."""
        return len(self.members) > 1

    @property
    def time(self) -> float:
        return self.steps * self.scenario.dt

    @property
    def done(self) -> bool:
        return all(r.done for r in self.robots) or self.steps >= self.scenario.max_steps

    def reset(self, seed: int | None = None) -> StepReport:
        """A new run from t = 0 (``seed``: the scenario's unless given); every policy surveys and plans."""
        self._wall0 = time.perf_counter()
        sc = self.scenario if seed is None else self.scenario.replace(seed=seed)
        pairs = self.pairs if self.pairs is not None else ((sc.start, sc.goal),)
        seqs = np.random.SeedSequence(sc.seed).spawn(1 + len(pairs))
        # Obstacles start clear of every robot's start and goal, whoever runs (the same world alone).
        world_sc = sc if self.pairs is None else sc.replace(robots=self.pairs)
        self.world = World(world_sc, np.random.default_rng(seqs[0]))
        self.steps = 0
        self.robots = []
        for i in self.members:
            rsc = sc if self.pairs is None else sc.replace(start=pairs[i][0], goal=pairs[i][1], robots=None)
            if self.fleet and self.share:
                sensor: Sensor = _SharingSensor(self.world, sc, self._deliver(len(self.robots)))
            else:
                sensor = Sensor(self.world, sc.sensor_range, line_of_sight=sc.line_of_sight, blocked=sc.blocked)
            pol = self.factory(i, rsc, np.random.default_rng(seqs[1 + i]))
            if self.fleet:
                missing = [m for m in ("coordinate", "intent", "announced", "receive") if not hasattr(pol, m)]
                if missing:
                    raise ConfigError("policy", f"policy {pol.name} cannot run in a fleet (it has no "
                                      f"{', '.join(missing)}); use check-and-reset")
            start = np.asarray(rsc.start, dtype=float)
            done = rsc.at_goal(rsc.start, rsc.start_heading)
            r = _Robot(i, rsc, pol, sensor, start, done, [start.copy()], [self.world.positions.copy()])
            if rsc.robot_model != "disc":
                r.headings = [float(rsc.start_heading)]
            r.announced = hold(start, 0.0)
            self.robots.append(r)
        self._paths = [[r.position.copy()] for r in self.robots]
        for a, r in enumerate(self.robots):
            if r.done:
                continue
            w0 = time.perf_counter()
            if self.fleet:
                r.policy.coordinate(self._peers_of(a, 0.0))
            r.policy.begin(0.0, r.position, r.sensor)
            if self.fleet:
                r.announced = r.policy.intent(0.0, r.position)
            r.wall_s += time.perf_counter() - w0
        return self._report()

    def step(self) -> StepReport:
        """One step of every robot under way, then of the world. Raises ``RuntimeError`` if a policy moves
        a robot farther than ``robot_speed * dt``."""
        if self.world is None:
            raise RuntimeError("Simulation.step before reset")
        if not self.done:
            self._advance()
        return self._report()

    def _advance(self) -> None:
        sc = self.scenario
        dt = sc.dt
        t = self.steps * dt
        max_step = sc.robot_speed * dt * (1 + 1e-9) + 1e-12
        n = len(self.world.positions)
        nxt = [r.position for r in self.robots]
        nxt_heading: list[float | None] = [None] * len(self.robots)
        for a, r in enumerate(self.robots):
            if r.done:
                continue
            w0 = time.perf_counter()
            if self.fleet:
                r.policy.coordinate(self._peers_of(a, t))
            step = np.asarray(r.policy.act(t, r.position, r.sensor), dtype=float)
            heading = None
            if step.shape == (3,):  # (x, y, heading): a robot model with a heading
                step, heading = step[:2], float(step[2])
            if math.dist(step, r.position) > max_step:
                who = f"robot {r.index} ({r.policy.name})" if self.fleet else f"policy {r.policy.name}"
                raise RuntimeError(f"{who} moved {math.dist(step, r.position):.6g} cells in one step "
                                   f"(limit {sc.robot_speed * dt:g})")
            nxt[a] = step
            if r.headings is not None:
                if heading is None:
                    raise RuntimeError(f"policy {r.policy.name} gave no heading for a {r.scenario.robot_model} robot")
                nxt_heading[a] = heading
            if self.fleet:
                r.announced = r.policy.announced(t, r.position, step)
            # What the robot knew when it took step k: last sighting per obstacle (-1: never seen).
            r.log_seen(self.steps, n, dt)
            r.wall_s += time.perf_counter() - w0
        self.world.step()
        self.steps += 1
        obstacles = self.world.positions.copy()  # one copy shared by every robot's log (never written)
        for a, r in enumerate(self.robots):
            if not r.done:
                r.position = nxt[a]
                r.robots.append(r.position.copy())
                if r.headings is not None:
                    r.headings.append(nxt_heading[a])
                r.obstacles.append(obstacles)
                if r.scenario.at_goal(r.position, r.headings[-1] if r.headings is not None else None):
                    r.done = True
                    r.announced = hold(r.position, t + dt)
            if self.fleet:  # every robot at every instant, parked ones holding (a lone robot's log is that)
                self._paths[a].append(r.position.copy())

    def run(self, seed: int | None = None) -> Simulation:
        """``reset`` then ``step`` until done; observers are told at the end, also when it raises."""
        error: BaseException | None = None
        stepped = [o.on_step for o in self.observers if hasattr(o, "on_step")]
        try:
            self.reset(seed)
            while not self.done:
                self._advance()
                for on_step in stepped:
                    on_step(self)
        except BaseException as e:
            error = e
            raise
        finally:
            for obs in self.observers:
                obs.on_end(self, error)
        return self

    # -- results ------------------------------------------------------------------

    def trace(self, a: int = 0) -> Trace:
        """The (possibly partial) trace of robot ``a`` (index among the robots that run), in the scenario's
        units."""
        tr = self._cell_trace(a)
        return tr if self.frame is None else tr.to_metres(self.frame)

    def _cell_trace(self, a: int) -> Trace:
        r = self.robots[a]
        return build_trace(r.scenario, self.world, r.sensor, r.policy.stats.plans, r.robots, r.obstacles, r.seen,
                           r.headings)

    def outcome(self, a: int = 0) -> Outcome:
        return Outcome.REACHED if self.robots[a].done else Outcome.STEP_LIMIT

    def result(self, a: int = 0) -> EpisodeResult:
        """Robot ``a``'s metrics, audited against the obstacles (a lone robot: the run's whole wall time)."""
        r = self.robots[a]
        wall = time.perf_counter() - self._wall0 if not self.fleet else r.wall_s
        res = episode_result(r.scenario, self.planner_name, r.policy.name, r.policy.stats, self.world.radii,
                             self._cell_trace(a), self.outcome(a), wall)  # audited in cells
        return res if self.frame is None else res.to_metres(self.frame)

    def results(self) -> tuple[EpisodeResult, ...]:
        return tuple(self.result(a) for a in range(len(self.robots)))

    def fleet_result(self) -> FleetResult:
        """The fleet's metrics: every robot's, and the contacts between robots (continuous-time audit)."""
        from ompl_checkreset.audit import count_robot_contacts

        paths = np.asarray(self._paths) if self.fleet else np.asarray([self.robots[0].robots])
        events, per_robot = count_robot_contacts(paths, np.full(len(self.robots), self.scenario.robot_radius))
        comm = self.comm_range if self.frame is None else self.frame.length_to_metres(self.comm_range)
        return FleetResult(self.results(), events, tuple(int(x) for x in per_robot), self.share,
                           comm, self.steps, self.scenario.collision_penalty,
                           time.perf_counter() - self._wall0)

    # -- the fleet's wiring ---------------------------------------------------------

    def _report(self) -> StepReport:
        positions = np.array([r.position for r in self.robots]).reshape(-1, 2)
        arrived = tuple(r.done for r in self.robots)
        return StepReport(self.time, positions, arrived, all(arrived),
                          not all(arrived) and self.steps >= self.scenario.max_steps)

    def _deliver(self, sender: int) -> Callable[[Observation, NDArray], None]:
        def on_check(obs: Observation, origin: NDArray) -> None:
            # Positions at the start of the current step: robots move after every robot decided.
            for j, r in enumerate(self.robots):
                if j != sender and not r.done and math.dist(self._paths[j][-1], origin) <= self.comm_range:
                    r.policy.receive(obs, origin, r.sensor)
        return on_check

    def _peers_of(self, a: int, t: float) -> list[PeerPath]:
        out = []
        dt = self.scenario.dt
        for b, r in enumerate(self.robots):
            if b == a:
                continue
            knots, times = r.announced
            still = r.done or times[-1] <= t + dt + 1e-9
            out.append(PeerPath(knots, times, self.scenario.robot_radius, yield_to=b < a or still))
        return out


class Progress:
    """An observer drawing a progress bar of steps on stderr (tqdm), for a terminal."""

    def __init__(self, label: str = ""):
        self.label = label
        self._bar = None

    def on_step(self, sim: Simulation) -> None:
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=sim.scenario.max_steps, desc=self.label or None, unit="step", file=sys.stderr,
                             leave=False)
        self._bar.update(sim.steps - self._bar.n)

    def on_end(self, sim: Simulation, error: BaseException | None) -> None:
        if self._bar is not None:
            self._bar.close()


class Recorder:
    """An observer writing the run into a ``rerun.RecordingStream`` (docs/recordings.md), also when it raised.

    A lone robot is recorded under ``prefix`` with ``label``; a fleet with
    every robot in its own colour.
    """

    def __init__(self, recording, *, prefix: str = "", label: str = ""):
        self.recording = recording
        self.prefix = prefix
        self.label = label

    def on_end(self, sim: Simulation, error: BaseException | None) -> None:
        if sim.world is None or not sim.robots:
            return  # it failed before anything happened
        # Imported here: the simulation core does not depend on rerun.
        from ompl_checkreset import recording as rec

        if sim.fleet:
            rec.record_fleet(sim.fleet_result(), self.recording,
                             planning=[(r.policy.stats.planning_times_s, r.policy.stats.planning_steps)
                                       for r in sim.robots])
            return
        stats = sim.robots[0].policy.stats
        rec.record_trace(sim.trace(0), self.recording, prefix=self.prefix, planning_times_s=stats.planning_times_s,
                         planning_steps=stats.planning_steps, label=self.label)
