"""Validity in space-time: is a robot at ``(x, y)`` at time ``t`` outside every footprint then?

For planners whose state includes time (OMPL's ``SpaceTimeStateSpace``).
A footprint inflated to time ``t`` contains every position its obstacle can
have at ``t`` (while it keeps its speed bound), so a timed motion that no
footprint covers at its own times cannot meet an obstacle. Worst-case
footprints only grow (a point covered at ``t`` stays covered later), which
is why arriving earlier is never worse (docs/concepts.md, space-time mode).

Pure numpy; no OMPL. ``ompl_checkreset.planning_spacetime`` wraps these in
OMPL's validity checker and motion validator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from validity.footprints import Footprints, segment_hit_times


@dataclass(frozen=True)
class TimedValidity:
    """Space-time validity against a static raster and time-inflated footprints.

    Attributes:
        footprints: the belief (last sightings and speed bounds).
        static_blocked: bool raster ``[row = y * k, col = x * k]`` of robot
            centres that would touch the static map (already inflated by the
            robot radius and half the sampling step).
        cells_per_unit: ``k``.
        max_speed: the robot's speed bound, cells per time unit.
        resolution: sampling step along a motion for the static raster, cells.
    """

    footprints: Footprints
    static_blocked: NDArray[np.bool_]
    cells_per_unit: int
    max_speed: float
    resolution: float = 0.25

    def _static_free(self, pts: NDArray) -> NDArray[np.bool_]:
        k = self.cells_per_unit
        rows, cols = self.static_blocked.shape
        c = np.floor(pts[:, 0] * k).astype(np.int64)
        r = np.floor(pts[:, 1] * k).astype(np.int64)
        inside = (c >= 0) & (r >= 0) & (c <= cols) & (r <= rows)
        c = np.clip(c, 0, cols - 1)
        r = np.clip(r, 0, rows - 1)
        return inside & ~self.static_blocked[r, c]

    def state_valid(self, x: float, y: float, t: float) -> bool:
        """Whether a robot centred at ``(x, y)`` at time ``t`` is clear of the map and every footprint."""
        p = np.array([[x, y]])
        if not self._static_free(p)[0]:
            return False
        return not self.footprints.covers(p, t)[0]

    def motion_valid(self, x0: float, y0: float, t0: float, x1: float, y1: float, t1: float) -> bool:
        """Whether the straight timed motion is forward in time, within the speed bound and clear.

        Footprints are tested exactly in continuous time; the static raster
        is sampled every ``resolution`` cells (the raster's margin covers
        the gaps between samples).
        """
        dt = t1 - t0
        if not dt > 0:
            return False
        d = math.hypot(x1 - x0, y1 - y0)
        if d > self.max_speed * dt * (1 + 1e-9) + 1e-12:
            return False
        n = max(2, int(math.ceil(d / self.resolution)) + 1)
        f = np.linspace(0.0, 1.0, n)[:, None]
        pts = np.array([x0, y0]) + f * np.array([x1 - x0, y1 - y0])
        if not self._static_free(pts).all():
            return False
        if len(self.footprints) == 0:
            return True
        hit, _ = segment_hit_times([x0, y0], [x1, y1], t0, t1, self.footprints)
        return not np.isfinite(hit).any()

    def path_valid(self, points: NDArray, times: NDArray) -> bool:
        """Every motion of a timed polyline is valid (its states too)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        t = np.asarray(times, dtype=float).reshape(-1)
        if not self.state_valid(p[0, 0], p[0, 1], t[0]):
            return False
        return all(self.motion_valid(*p[i], t[i], *p[i + 1], t[i + 1]) for i in range(len(p) - 1))
