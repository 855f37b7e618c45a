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
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ompl_checkreset.episode import check_reachable, planner_config
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.planning import PlannerConfig
from ompl_checkreset.policies import CheckAndReset, CheckResetConfig
from ompl_checkreset.results import EpisodeResult, FleetResult
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.simulation import Pair, Recorder, Simulation

if TYPE_CHECKING:
    import rerun as rr

log = logging.getLogger(__name__)

__all__ = ["FleetResult", "Pair", "crossing_layout", "fleet_of", "run_alone", "run_fleet", "with_sharing_baseline"]


def crossing_layout(scenario: Scenario, count: int) -> tuple[Pair, ...]:
    """``count`` (start, goal) pairs whose straight lines all cross near the map's centre.

    Robot 0 keeps the scenario's start and goal. Robot ``i`` starts on the
    map's border (inset by the robot's radius) at ``i * 180 / count`` degrees
    from robot 0's start about the centre, and is bound for the point
    opposite it through the centre.
    """
    from ompl_checkreset.errors import quote
    from ompl_checkreset.limits import MAX_ROBOTS

    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= MAX_ROBOTS:
        raise ConfigError("robots", f"must be a whole number of robots in [1, {MAX_ROBOTS}], got {quote(count)}")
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
    or when a generated start or goal lies in a wall. In the scenario's units.
    """
    if scenario.units != "cells" and scenario.robots is None:
        f = scenario.frame
        return tuple((tuple(f.to_metres(a).tolist()), tuple(f.to_metres(b).tolist()))
                     for a, b in fleet_of(scenario.in_cells(), robots))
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


def _configs(planner, policy_config, refuse_known_crashes: bool) -> tuple[PlannerConfig, CheckResetConfig]:
    config = policy_config if policy_config is not None else CheckResetConfig()
    if not isinstance(config, CheckResetConfig):
        raise ConfigError("policy_config", f"a fleet runs check-and-reset, which takes a CheckResetConfig, "
                          f"got {type(config).__name__}")
    return planner_config(planner, refuse_known_crashes, config.planning), config


def _check_inputs(scenario: Scenario, pairs: Sequence[Pair], pconf: PlannerConfig, cells_per_unit: int) -> None:
    """As ``run_episode`` does before simulating: every robot's goal reachable (on the robots' own planning
    raster, ``cells_per_unit``), advisories logged."""
    cells, f = scenario.in_cells(), scenario.frame
    for i, (s, g) in enumerate(pairs):
        if scenario.units != "cells":
            s, g = f.to_cells(s), f.to_cells(g)
        try:
            check_reachable(cells, s, g, pconf, cells_per_unit)
        except ConfigError as e:
            raise ConfigError("robots", f"robot {i}: {e.message}") from None
    for w in scenario.warnings():
        log.warning(w)


def _simulation(scenario: Scenario, pconf: PlannerConfig, config: CheckResetConfig, pairs: Sequence[Pair],
                members: Sequence[int] | None, share: bool, comm_range: float, observers=()) -> Simulation:
    def factory(_i: int, sc: Scenario, rng: np.random.Generator) -> CheckAndReset:
        return CheckAndReset(sc, pconf, config, rng)

    return Simulation(scenario, factory, robots=pairs, members=members, share=share, comm_range=comm_range,
                      observers=observers, planner_name=pconf.planner, policy_name=CheckAndReset.name)


def run_fleet(
    scenario: Scenario,
    planner: str | PlannerConfig | None = None,
    *,
    robots: int | None = None,
    share: bool = True,
    comm_range: float = math.inf,
    policy_config: CheckResetConfig | None = None,
    recording: rr.RecordingStream | None = None,
    refuse_known_crashes: bool = True,
) -> FleetResult:
    """Run a fleet of check-and-reset robots; a pure function of the scenario (seed included) and the configs.

    Args:
        scenario: the world; its ``robots`` list, if any, is the fleet.
        planner: registry name or a full :class:`PlannerConfig` (every robot's);
            ``None``: the default planner of the planning mode, as in ``run_episode``.
        robots: without a ``robots`` list in the scenario: how many robots,
            laid out by :func:`crossing_layout` (robot 0 keeps the
            scenario's start and goal).
        share: whether a check by one robot is shared with the others.
        comm_range: a shared check reaches only robots within this distance
            of the robot that took it (the scenario's units; ``inf``: all).
        policy_config: every robot's :class:`CheckResetConfig`.
        recording: a ``rerun.RecordingStream``: every robot with its own colour and plan;
            also written when the episode raises.
    """
    if not (comm_range > 0):
        raise ConfigError("comm_range", f"must be > 0 cells (inf: unlimited), got {comm_range!r}")
    pconf, config = _configs(planner, policy_config, refuse_known_crashes)
    pairs = fleet_of(scenario, robots)
    _check_inputs(scenario, pairs, pconf, config.cells_per_unit)
    observers = [Recorder(recording)] if recording is not None else []
    # A fleet of one is still a fleet here (robot 0's result is what run_episode gives).
    sim = _simulation(scenario, pconf, config, pairs, None, share, comm_range, observers)
    return sim.run().fleet_result()


def with_sharing_baseline(result: FleetResult, scenario: Scenario, planner: str | PlannerConfig | None = None,
                          *, policy_config: CheckResetConfig | None = None) -> FleetResult:
    """``result`` with ``checks_without_sharing`` measured: the same fleet and seed, sharing off."""
    unshared = run_fleet(scenario, planner, robots=len(result.robots), share=False, policy_config=policy_config)
    return dataclasses.replace(result, checks_without_sharing=unshared.checks)


def run_alone(
    scenario: Scenario,
    planner: str | PlannerConfig | None = None,
    *,
    robots: int | None = None,
    policy_config: CheckResetConfig | None = None,
) -> tuple[EpisodeResult, ...]:
    """Each robot of the fleet in the same world with no other robot (same seed streams as in the fleet)."""
    pconf, config = _configs(planner, policy_config, True)
    pairs = fleet_of(scenario, robots)
    _check_inputs(scenario, pairs, pconf, config.cells_per_unit)
    out = []
    for i in range(len(pairs)):
        out.extend(_simulation(scenario, pconf, config, pairs, [i], False, math.inf).run().results())
    return tuple(out)
