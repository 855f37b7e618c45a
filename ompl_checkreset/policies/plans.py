"""Timed plans and the replanner interface (no OMPL here: the loop is testable without it)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.policies.belief import Belief

# Marks other robots in a planning raster (``PeerCoordinator.mark``); returns how many of them will move on.
Marker = Callable[[float, NDArray[np.float64], NDArray[np.bool_]], int]


@dataclass(frozen=True)
class Plan:
    """A timed plan: the robot is at ``knots[i]`` at ``times[i]`` (straight, constant speed between).

    ``partial``: it ends short of the goal (the robot checks and plans on
    there); otherwise the robot holds at its end. ``marked``: how many
    other robots the planner went around where they stood (they move on,
    so such a plan is revisited); ``None`` when the planner did not ask.
    """

    knots: NDArray[np.float64]
    times: NDArray[np.float64]
    partial: bool = False
    marked: int | None = None

    def remaining(self, t: float, robot: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The rest of the plan from ``robot`` at ``t``."""
        i = int(np.searchsorted(self.times, t, side="right"))
        return np.vstack([robot, self.knots[i:]]), np.concatenate([[t], self.times[i:]])


def delayed(t: float, robot: NDArray, knots: NDArray, times: NDArray, wait: float) -> tuple[NDArray, NDArray]:
    """The rest of a plan (``knots, times`` from :meth:`Plan.remaining`) after waiting ``wait`` time units
    where the robot stands."""
    return np.vstack([robot, knots]), np.concatenate([[t], times + wait])


class Replanner(Protocol):
    """Plans from ``robot`` at ``t`` against ``belief``; ``None`` when it finds no plan.

    ``effort`` counts the failed plans since the last one adopted (a
    planner may spend more on a hard problem); ``marker`` burns other
    robots into a planning raster (fleets).
    """

    def plan(self, t: float, robot: NDArray[np.float64], belief: Belief, *, effort: int = 0,
             marker: Marker | None = None) -> Plan | None: ...
