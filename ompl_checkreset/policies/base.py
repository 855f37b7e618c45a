"""The policy interface and its counters."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.sensor import Sensor


@dataclass
class PolicyStats:
    """Counters a policy keeps over an episode (mutable: owned by the policy)."""

    checks: int = 0
    replans: int = 0
    failed_plans: int = 0
    fallback_steps: int = 0
    # Fallback steps on which no candidate was provably safe (the guarantee lapsed).
    unsafe_steps: int = 0
    # What the loop chose when a check was due: "check", "wait", "slow", "detour" -> count.
    choices: dict[str, int] = field(default_factory=dict)
    # Checks the Kalman early warning added (included in `checks`).
    early_checks: int = 0
    planning_times_s: list[float] = field(default_factory=list)
    # Step index of each solve, parallel to planning_times_s.
    planning_steps: list[int] = field(default_factory=list)
    # (time, (M, 2) knots, (M,) times) for every plan that was adopted.
    plans: list[tuple[float, NDArray[np.float64], NDArray[np.float64]]] = field(default_factory=list)

    def count(self, choice: str) -> None:
        """Count one ``choice`` ("check", "wait", "slow", "detour", "give-way")."""
        self.choices[choice] = self.choices.get(choice, 0) + 1


class Policy(Protocol):
    """Decides the robot's motion one step at a time.

    ``begin`` is called once at t = 0; ``act`` once per step, returning the
    robot's position at ``t + dt``. The robot moves on the straight segment
    between the two; the runner refuses a step longer than ``robot_speed * dt``.
    Ground truth is reachable only through ``sensor``.

    ``stats`` holds the counters the episode's result reports (a policy
    that never checks or plans leaves them at zero). ``last_seen`` is what
    the robot knew when it took each step, for the trace: per obstacle the
    time of its last sighting, ``nan`` if never seen; ``None`` for a
    policy that sees every obstacle every step.
    """

    name: str
    stats: PolicyStats

    @property
    def last_seen(self) -> NDArray[np.float64] | None: ...

    def begin(self, t: float, robot_xy: NDArray[np.float64], sensor: Sensor) -> None: ...

    def act(self, t: float, robot_xy: NDArray[np.float64], sensor: Sensor) -> NDArray[np.float64]: ...
