"""One robot's episode: ``run_episode``, the one-robot case of the simulation core.

The core (:mod:`ompl_checkreset.simulation`) steps world and policy, guards
the speed, tests the goal, logs the trace and audits it; this module
resolves the planner and the policy by name, checks the goal is reachable,
and records the episode when asked.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.planning import PlannerConfig, check_planner_kind, default_planner, planner_spec
from ompl_checkreset.policies import make_policy, policy_config_for
from ompl_checkreset.results import EpisodeResult, Outcome, episode_result
from ompl_checkreset.scenario import Scenario, step_limit_warning
from ompl_checkreset.simulation import Observer, Recorder, Simulation, seen_steps

if TYPE_CHECKING:
    import rerun as rr

    from ompl_checkreset.policies import CheckResetConfig
    from ompl_checkreset.policies.distance_propagation import DistancePropagationConfig

log = logging.getLogger(__name__)

__all__ = ["EpisodeResult", "Outcome", "check_reachable", "episode_result", "make_policy", "planner_config",
           "run_episode", "seen_steps"]


# A car's curves are checked by OMPL state by state through the Python validity callback (most of a
# solve's time): checked every half cell, with the planning margin widened to a quarter cell to match (so
# still sound), a solve costs about half; paths and checks were the same on unseen seeds (docs/robots.md).
CURVE_MODELS = ("car", "reeds-shepp")
CURVE_RESOLUTION = 0.5


def resolution_for(robot_model: str) -> float:
    """The motion-checking step, cells, a robot model plans with unless its ``PlannerConfig`` says."""
    return CURVE_RESOLUTION if robot_model in CURVE_MODELS else PlannerConfig.resolution


def planner_config(planner: str | PlannerConfig | None, refuse_known_crashes: bool = True,
                   planning: str = "xy", robot_model: str = "disc") -> PlannerConfig:
    """The bridge's config for a registry name, a config, or ``None`` (the default planner of ``planning``);
    :class:`ConfigError` for a planner known to crash (unless ``refuse_known_crashes`` is off: the
    benchmark's isolated workers record the crash)."""
    if planner is None:
        planner = default_planner(planning, robot_model)
    pconf = planner if isinstance(planner, PlannerConfig) else PlannerConfig(
        planner=planner, resolution=resolution_for(robot_model))
    check_planner_kind(pconf.planner, robot_model)
    if planner_spec(pconf.planner).crashes and refuse_known_crashes:
        raise ConfigError("planner", f"{pconf.planner} is known to crash the process in ompl 2.0.1; "
                          "choose another (see `ompl-checkreset planners`)")
    return pconf


def check_reachable(scenario: Scenario, start, goal, pconf: PlannerConfig, cells_per_unit: int | None = None) -> None:
    """Before any simulation: a goal the static map cuts off is bad input (:class:`ConfigError`), not a
    step-limit run. The planner's view: its margin (``pconf.margin``) and raster (``cells_per_unit``,
    ``None``: the loop's default)."""
    if scenario.static_map is not None:
        from ompl_checkreset.maps import check_connected

        check_connected(scenario.blocked, start, goal, scenario.inner_radius, pconf.margin,
                        cells_per_unit=cells_per_unit)


# Octile over Euclidean length, at most (a path at 22.5 degrees): an 8-connected grid path is at most this
# much longer than the straight line it follows, so its length over this bounds the shortest path below.
_OCTILE_OVER_EUCLID = math.sqrt(4 - 2 * math.sqrt(2))


def shortest_path_bound(scenario: Scenario, start, goal, margin: float, cells_per_unit: int = 2) -> float:
    """A lower bound on the robot's shortest path from ``start`` to ``goal`` through the static map, cells:
    the straight line, or the 8-connected path on the static map's node lattice (``static_planning``)
    over :data:`_OCTILE_OVER_EUCLID`, less the joins at its ends; the straight line when the lattice does
    not join them."""
    straight = math.dist(start, goal)
    if scenario.static_map is None or not scenario.blocked.any():
        return straight
    # The last answer, per map array (by identity) and query: a caller's step limit and run_episode's
    # warning ask the same (an A* over the whole lattice, seconds on a 1024 x 1024 maze).
    key = (tuple(map(float, start)), tuple(map(float, goal)), float(scenario.inner_radius), float(margin),
           int(cells_per_unit))
    if _bound_memo and _bound_memo[0][0] is scenario.blocked and _bound_memo[0][1] == key:
        return _bound_memo[0][2]
    out = _shortest_path_bound(scenario, start, goal, margin, cells_per_unit, straight)
    _bound_memo[:] = [(scenario.blocked, key, out)]
    return out


_bound_memo: list = []


def _shortest_path_bound(scenario: Scenario, start, goal, margin: float, cells_per_unit: int,
                         straight: float) -> float:
    from ompl_checkreset.planners.grid_search import grid_path
    from ompl_checkreset.static_planning import ATTACH_REACH, static_planning

    sp = static_planning(scenario.blocked, scenario.inner_radius, margin, cells_per_unit)
    a, b = sp.attach_nodes(tuple(start)), sp.attach_nodes(tuple(goal))
    if not len(a) or not len(b):
        return straight
    _, length = grid_path(~sp.nodes, tuple(a[0]), tuple(b[0]))
    if not math.isfinite(length):
        return straight
    grid = length / sp.k - 2 * ATTACH_REACH
    return max(straight, grid / _OCTILE_OVER_EUCLID)


def step_limit_warnings(scenario: Scenario, margin: float, cells_per_unit: int = 2) -> list[str]:
    """A warning when ``max_steps`` is below the steps the shortest path through the map takes at full speed
    (the straight line's is among ``Scenario.warnings``)."""
    if scenario.static_map is None or scenario.steps_needed(scenario.straight_line) > scenario.max_steps:
        return []
    need = scenario.steps_needed(shortest_path_bound(scenario, scenario.start, scenario.goal, margin,
                                                     cells_per_unit))
    if need <= scenario.max_steps:
        return []
    return [step_limit_warning(scenario.max_steps, need, "the shortest path through the map")]


def run_episode(
    scenario: Scenario,
    planner: str | PlannerConfig | None = None,
    policy: str = "check-and-reset",
    *,
    policy_config: CheckResetConfig | DistancePropagationConfig | None = None,
    recording: rr.RecordingStream | None = None,
    recording_prefix: str = "",
    refuse_known_crashes: bool = True,
    observers: Sequence[Observer] = (),
) -> EpisodeResult:
    """Run one episode; a pure function of ``scenario`` (its seed included) and the configs.

    Args:
        scenario: the world and its seed.
        planner: registry name, a full :class:`PlannerConfig`, or ``None``: the
            default planner of the policy's planning mode (GridSearch in
            ``"xy"``, SafeInterval in ``"space-time"``; :func:`~ompl_checkreset.planning.default_planner`).
        policy: policy name (see :data:`ompl_checkreset.policies.POLICIES`).
        policy_config: the policy's knobs: a ``CheckResetConfig`` (check-and-reset,
            plan-once, replan-every-step) or a ``DistancePropagationConfig``.
        recording: a ``rerun.RecordingStream`` to record the episode into
            (docs/recordings.md); also written when the episode raises.
        recording_prefix: entity-path root for this episode in the recording.
        refuse_known_crashes: raise :class:`ConfigError` for a planner the
            registry marks as crashing (the benchmark's isolated workers turn
            this off and record the crash).
        observers: more :class:`~ompl_checkreset.simulation.Observer` s (e.g. ``simulation.Progress``).

    Returns:
        the metrics, with ``.trace`` holding the arrays per step.
    """
    config = policy_config_for(policy, policy_config)  # a bad name or config fails before anything runs
    pconf = planner_config(planner, refuse_known_crashes, getattr(config, "planning", "xy"), scenario.robot_model)
    cells = scenario.in_cells()  # a scenario in metres runs in cells (Simulation converts it too)
    check_reachable(cells, cells.start, cells.goal, pconf, getattr(config, "cells_per_unit", None))
    for w in scenario.warnings() + step_limit_warnings(cells, pconf.margin,
                                                       getattr(config, "cells_per_unit", 2)):
        log.warning(w)

    def factory(_i: int, sc: Scenario, rng: np.random.Generator) -> Any:
        return make_policy(policy, sc, pconf, rng, config)

    observers = [*observers]
    if recording is not None:
        observers.append(Recorder(recording, prefix=recording_prefix, label=f"{pconf.planner} seed {scenario.seed}"))
    from ompl_checkreset.policies import REGISTRY

    # A policy that never calls OMPL reports planner "none" (as a sweep's rows do).
    planner_name = pconf.planner if REGISTRY[policy].uses_planner else "none"
    sim = Simulation(scenario, factory, observers=observers, planner_name=planner_name, policy_name=policy)
    return sim.run().result(0)
