"""Policies: who decides the robot's motion each step, behind one interface (:class:`Policy`).

:data:`REGISTRY` names every policy the CLI, ``run_episode`` and ``bench``
can build; :func:`make_policy` builds one. A policy of your own needs no
registration: hand it to :class:`ompl_checkreset.simulation.Simulation`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.policies.base import Policy, PolicyStats
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig
from ompl_checkreset.scenario import Scenario


@dataclass(frozen=True)
class PolicyEntry:
    """A registered policy.

    Attributes:
        description: one line for ``ompl-checkreset policies``.
        build: ``build(scenario, planner_config, rng, config) -> Policy``.
        config_type: returns the class of its knobs (``config=None``: its defaults); a function, so
            that a policy's module is imported only when it is used.
        uses_planner: whether it calls an OMPL planner (a sweep runs one
            that does not once per scenario and seed, with planner ``none``).
    """

    description: str
    build: Callable[..., Policy]
    config_type: Callable[[], type]
    uses_planner: bool = True


def _check_and_reset(scenario, planner, rng, config):
    if scenario.robot_model != "disc":
        from ompl_checkreset.policies.curved import CurvedCheckAndReset

        return CurvedCheckAndReset(scenario, planner, config, rng)
    return CheckAndReset(scenario, planner, config, rng)


def _disc_only(build):
    """Policies built for the disc robot only: a one-line error for the others."""
    def checked(scenario, planner, rng, config):
        if scenario.robot_model != "disc":
            raise ConfigError("policy", f"a {scenario.robot_model} robot runs check-and-reset only")
        return build(scenario, planner, rng, config)

    return checked


def _plan_once(scenario, planner, rng, config):
    from ompl_checkreset.policies.reference import PlanOnce

    return PlanOnce(scenario, planner, config, rng)


def _replan_every_step(scenario, planner, rng, config):
    from ompl_checkreset.policies.reference import replan_every_step

    return replan_every_step(scenario, planner, config, rng)


def _distance_propagation(scenario, planner, rng, config):
    from ompl_checkreset.policies.distance_propagation import DistancePropagation

    return DistancePropagation(scenario, config)


def _dp_config() -> type:
    from ompl_checkreset.policies.distance_propagation import DistancePropagationConfig

    return DistancePropagationConfig


REGISTRY: dict[str, PolicyEntry] = {
    "check-and-reset": PolicyEntry(
        "follow an OMPL plan; stop, check and replan before a footprint could reach it",
        _check_and_reset, lambda: CheckResetConfig),
    "distance-propagation": PolicyEntry(
        "Willms and Yang's dynamic system: sees all obstacles every step, backs up on collision",
        _disc_only(_distance_propagation), _dp_config, uses_planner=False),
    "plan-once": PolicyEntry(
        "plan with OMPL at the start and never check (what happens without checking)",
        _disc_only(_plan_once), lambda: CheckResetConfig),
    "replan-every-step": PolicyEntry(
        "check and replan with OMPL every step (most information, most cost)",
        _disc_only(_replan_every_step), lambda: CheckResetConfig),
}

# name -> description (the CLI's `policies` listing).
POLICIES: dict[str, str] = {name: e.description for name, e in REGISTRY.items()}

# Policies that never call an OMPL planner (a sweep runs them once per scenario and seed).
PLANNERLESS: frozenset[str] = frozenset(name for name, e in REGISTRY.items() if not e.uses_planner)


def policy_config_for(name: str, config: Any = None) -> Any:
    """The config policy ``name`` runs with (``config``, or its defaults); :class:`ConfigError` for an
    unknown name or a config of the wrong type (field ``policy_config``)."""
    if name not in REGISTRY:
        raise ConfigError("policy", f"must be one of {', '.join(REGISTRY)}, got {name!r}")
    want = REGISTRY[name].config_type()
    if config is not None and not isinstance(config, want):
        raise ConfigError("policy_config", f"policy {name} takes a {want.__name__}, got {type(config).__name__}")
    return config if config is not None else want()


def make_policy(name: str, scenario: Scenario, planner, rng: np.random.Generator, config: Any = None) -> Policy:
    """The registered policy called ``name`` (errors as :func:`policy_config_for`)."""
    return REGISTRY[name].build(scenario, planner, rng, policy_config_for(name, config))


__all__ = ["PLANNERLESS", "POLICIES", "REGISTRY", "CheckAndReset", "CheckResetConfig", "Policy", "PolicyEntry",
           "PolicyStats", "make_policy",
           "policy_config_for"]
