"""Policies: who decides the robot's motion each step, behind one interface."""

from __future__ import annotations

from ompl_checkreset.policies.base import Policy, PolicyStats
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig

POLICIES: dict[str, str] = {
    "check-and-reset": "follow an OMPL plan; stop, check and replan before a footprint could reach it",
}

__all__ = ["POLICIES", "CheckAndReset", "CheckResetConfig", "Policy", "PolicyStats"]
