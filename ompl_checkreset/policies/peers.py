"""The other robots of a fleet, as one robot sees them: their announced timed paths.

The loop (``CheckAndReset``) asks its coordinator three things: does a timed
path meet another robot (exactly, ``validity.trajectories.first_contact``),
is a single step clear of every robot, and, for the planner, where to mark
other robots in a raster (a heuristic: robots move). The fleet runner hands
the coordinator the current announcements before each step
(:meth:`PeerCoordinator.update`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.path import position_at
from validity.footprints import Footprints
from validity.raster import footprint_raster
from validity.trajectories import first_contact

# Robots keep this much more than the sum of their radii apart (rounding, not physics).
PEER_MARGIN = 1e-6
# Plans avoid other robots' current positions only within this many cells (farther ones move on).
PEER_MARK_DISTANCE = 10.0


@dataclass(frozen=True)
class PeerPath:
    """Another robot of a fleet, as the policy sees it: its announced timed path.

    Attributes:
        knots, times: the timed path it announced (it holds at the last knot after the last time).
        radius: its radius, cells.
        yield_to: whether this robot gives way to it over the whole future
            (a robot of higher priority, or one that has stopped moving). Any
            other robot is only kept clear of over the next step; it gives way
            itself.
    """

    knots: NDArray[np.float64]
    times: NDArray[np.float64]
    radius: float
    yield_to: bool


class PeerCoordinator:
    """One robot's view of the others (module docstring); empty (no peers) outside a fleet."""

    def __init__(self, robot_radius: float, dt: float, cells_per_unit: int, margin: float):
        self.robot_radius = robot_radius
        self.dt = dt
        self.cells_per_unit = cells_per_unit
        self.margin = margin  # the planner's raster margin
        self.peers: tuple[PeerPath, ...] = ()

    def update(self, peers: Sequence[PeerPath]) -> None:
        """The other robots' announcements as they stand before this robot's next decision."""
        self.peers = tuple(peers)

    def __bool__(self) -> bool:
        return bool(self.peers)

    def mark(self, t: float, robot: NDArray, grid: NDArray[np.bool_]) -> int:
        """Mark the other robots near this one where they are now, and where those this robot gives way
        to will stop; returns how many robots were marked where they are now (they will move on).

        A heuristic for the planner only (robots move): the exact timed test
        is :meth:`conflict`. A robot this one stands next to is marked too
        (the planner attaches a start in a marked sub-cell to the nearest
        free point); leaving it out had a robot plan straight through a robot
        parked beside it, wait for it for ever, and never arrive.
        """
        r = self.robot_radius
        centers, radii = [], []
        moving = 0
        for peer in self.peers:
            here = position_at(peer.knots, peer.times, t)
            # A robot far away will have moved on by the time this one gets there.
            spots = [here] if np.hypot(*(here - robot)) <= PEER_MARK_DISTANCE else []
            moving += len(spots)
            if peer.yield_to:
                spots.append(peer.knots[-1])  # where it stops: a lasting obstacle
            for c in spots:
                if np.hypot(*(c - robot)) >= r + peer.radius:
                    centers.append(c)
                    radii.append(r + peer.radius)
        if centers:
            discs = Footprints(np.asarray(centers), t, 0.0, np.asarray(radii))
            footprint_raster(discs, grid.shape, self.cells_per_unit, t, margin=self.margin, out=grid)
        return moving

    def conflict(self, knots: NDArray, times: NDArray, t: float, until: float | None = None) -> float:
        """First time a timed path (held at its end) meets another robot (``inf``: never).

        Robots this robot gives way to are tested over the whole future,
        the others over the next step only (they give way themselves);
        with ``until``, every robot up to that time.
        """
        out = np.inf
        step_end = t + self.dt
        for peer in self.peers:
            end = until if until is not None else np.inf if peer.yield_to else step_end
            out = min(out, first_contact(knots, times, peer.knots, peer.times,
                                         self.robot_radius + peer.radius + PEER_MARGIN, t, end))
        return out

    def clear(self, t: float, knots: NDArray, times: NDArray) -> bool:
        """Whether a plan keeps clear of the other robots for long enough: a robot given way to must not be
        met at all, any other not within the next step."""
        return not self.peers or self.conflict(knots, times, t) == np.inf

    def step_clear(self, t: float, robot: NDArray, end: NDArray) -> bool:
        """Whether the straight step ``robot -> end`` over ``[t, t + dt]`` keeps clear of every other robot."""
        t1 = t + self.dt
        return self.conflict(np.vstack([robot, end]), np.array([t, t1]), t, until=t1) == np.inf
