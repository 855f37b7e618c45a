"""Arrival-time bounds of seen obstacles around walls, per sub-cell, that only ever grow.

An obstacle seen at ``c`` at time ``t_i`` with speed bound ``v`` moves along
a path of free space (it never overlaps a blocked cell). A robot whose disc
is clear of the walls, at ``q``, can touch it at time ``t`` only if
``t >= t_i + (d(c, q) - r_b) / v``, ``r_b`` the sum of the radii, for ``d``
the Euclidean distance *and* for ``d`` the geodesic one: in contact, the
segment between the two centres lies in the union of the two discs, hence in
free space, so ``d_geo(c, q) <= (path length) + |o - q| < v (t - t_i) + r_b``.

The geodesic distance is bounded below on sub-cells (side ``h = 1/k``): cut
a free path of length ``L`` into ``floor(L / h) + 1`` pieces shorter than
``h``; the ends of a piece lie in sub-cells (closed squares of free cells)
at most one apart per axis, so the 8-connected graph over free sub-cells,
one unit per edge, joins the end sub-cells in at most ``L / h + 1`` edges:
``L >= (hops - 1) h``. A sub-cell the search did not reach within its box of
``B`` sub-cells around ``c`` is at least ``B + 1`` hops away (a path leaving
the box takes that many). Blocked sub-cells keep the Euclidean bound (the
robot is never there, but boxes of sub-cells around a motion may hold them).

Each sighting folds its bound into the obstacle's raster by a maximum: both
the old and the new bound hold (the obstacle really was at both places), so
the raster stays a lower bound and never decreases. That monotonicity is
what the escape argument needs (docs/concepts.md, "Escapes"). The geodesic
part is computed lazily, per obstacle, only as far out as a query needs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

_MIN_SPEED = 1e-6
_FAR = np.iinfo(np.int32).max


class ObstacleArrival:
    """Per-obstacle arrival lower bounds on the sub-cell raster of a static map (module docstring).

    Args:
        blocked: bool ``[rows, cols]`` of map cells, ``True`` blocked.
        cells_per_unit: ``k``, sub-cells per cell.
        speeds: (N,) speed bounds, cells per time unit.
        base_radius: (N,) obstacle radius plus robot radius, cells.
    """

    def __init__(self, blocked: NDArray[np.bool_], cells_per_unit: int, speeds: NDArray, base_radius: NDArray):
        k = int(cells_per_unit)
        self.k = k
        self.h = 1.0 / k
        self.passable = np.repeat(np.repeat(~np.asarray(blocked, dtype=bool), k, 0), k, 1)
        self._cost = self.passable.astype(np.int8)
        rows, cols = self.passable.shape
        self.speeds = np.maximum(np.asarray(speeds, dtype=float), _MIN_SPEED)
        self.base_radius = np.asarray(base_radius, dtype=float)
        n = len(self.speeds)
        self.arrival = np.full((n, rows, cols), -np.inf)  # never seen: could be anywhere from the start
        self.centers = np.full((n, 2), np.nan)
        self.seen_at = np.full(n, np.nan)
        self._cover = np.zeros(n)  # geodesic distance (cells) up to which the latest sighting is folded in
        self._lo_x = np.arange(cols) * self.h
        self._lo_y = np.arange(rows) * self.h

    def sight(self, ids: NDArray, centers: NDArray, times: NDArray | float) -> None:
        """Obstacles ``ids`` seen at ``centers`` at ``times``: fold in their Euclidean bounds (a sighting
        already folded in is skipped)."""
        ids = np.asarray(ids, dtype=int)
        centers = np.asarray(centers, dtype=float).reshape(-1, 2)
        times = np.broadcast_to(np.asarray(times, dtype=float), ids.shape)
        h = self.h
        for i, c, t in zip(ids, centers, times, strict=True):
            if self.seen_at[i] == t and np.array_equal(self.centers[i], c):
                continue
            dx = np.maximum(0.0, np.maximum(self._lo_x - c[0], c[0] - (self._lo_x + h)))
            dy = np.maximum(0.0, np.maximum(self._lo_y - c[1], c[1] - (self._lo_y + h)))
            d = np.hypot(dy[:, None], dx[None, :])
            np.maximum(self.arrival[i], t + (d - self.base_radius[i]) / self.speeds[i], out=self.arrival[i])
            self.centers[i] = c
            self.seen_at[i] = t
            self._cover[i] = 0.0

    def _fold_geodesic(self, i: int, reach: float) -> None:
        """Fold in obstacle ``i``'s geodesic bound out to ``reach`` cells from its latest sighting."""
        k, h = self.k, self.h
        rows, cols = self.passable.shape
        c = self.centers[i]
        box = int(math.ceil(reach * k)) + 2  # sub-cells around the source
        # Sources: every free sub-cell whose closed square holds the centre.
        xs = {int(math.floor(c[0] * k - 1e-9)), int(math.floor(c[0] * k + 1e-9))}
        ys = {int(math.floor(c[1] * k - 1e-9)), int(math.floor(c[1] * k + 1e-9))}
        cx, cy = int(math.floor(c[0] * k)), int(math.floor(c[1] * k))
        r0, r1 = max(0, cy - box), min(rows, cy + box + 1)
        c0, c1 = max(0, cx - box), min(cols, cx + box + 1)
        dist = np.full((r1 - r0, c1 - c0), _FAR, dtype=np.int32)
        any_source = False
        for y in ys:
            for x in xs:
                if r0 <= y < r1 and c0 <= x < c1 and self.passable[y, x]:
                    dist[y - r0, x - c0] = 0
                    any_source = True
        if not any_source:
            self._cover[i] = np.inf  # a centre on no free sub-cell: keep the Euclidean bound alone
            return
        import tcod.path

        tcod.path.dijkstra2d(dist, self._cost[r0:r1, c0:c1], 1, 1, out=dist)
        # Not reached within the box: at least box + 1 hops away.
        hops = np.minimum(dist, box + 1).astype(float)
        geo = (hops - 1.0) * h
        bound = self.seen_at[i] + (geo - self.base_radius[i]) / self.speeds[i]
        win = self.arrival[i, r0:r1, c0:c1]
        free = self.passable[r0:r1, c0:c1]
        win[free] = np.maximum(win[free], bound[free])
        # Beyond the box every free sub-cell is at least box + 1 hops away as well.
        self._cover[i] = box * h

    def window(self, r0: int, r1: int, c0: int, c1: int, t_end: float) -> NDArray[np.float64]:
        """Min over the seen obstacles of their bounds on sub-cells ``[r0:r1, c0:c1]``, tight enough for
        queries up to time ``t_end`` (``inf`` where no obstacle was ever seen)."""
        out = np.full((r1 - r0, c1 - c0), np.inf)
        seen = np.flatnonzero(np.isfinite(self.seen_at))
        for i in seen:
            part = self.arrival[i, r0:r1, c0:c1]
            if not (part < t_end).any():
                out = np.minimum(out, part)
                continue
            need = self.speeds[i] * (t_end - self.seen_at[i]) + self.base_radius[i] + 2.0 * self.h
            if need > self._cover[i]:
                self._fold_geodesic(i, max(need * 1.5, 4.0))
                part = self.arrival[i, r0:r1, c0:c1]
            out = np.minimum(out, part)
        return out
