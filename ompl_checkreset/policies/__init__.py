"""Policies: who decides the robot's motion each step, behind one interface."""

from __future__ import annotations

from ompl_checkreset.policies.base import Policy, PolicyStats
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig

POLICIES: dict[str, str] = {
    "check-and-reset": "follow an OMPL plan; stop, check and replan before a footprint could reach it",
    "distance-propagation": "Willms and Yang's dynamic system: sees all obstacles every step, backs up on collision",
    "plan-once": "plan with OMPL at the start and never check (what happens without checking)",
    "replan-every-step": "check and replan with OMPL every step (most information, most cost)",
}

# Policies that never call an OMPL planner (a sweep runs them once per scenario and seed).
PLANNERLESS: frozenset[str] = frozenset({"distance-propagation"})

__all__ = ["PLANNERLESS", "POLICIES", "CheckAndReset", "CheckResetConfig", "Policy", "PolicyStats"]
