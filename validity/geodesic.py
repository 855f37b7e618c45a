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
# Window values up to this much past the queried time are exact (ObstacleArrival.window).
WINDOW_SLACK = 1e-6
# Geodesic search domains are aligned to multiples of this many sub-cells (_fold_geodesic).
_ANCHOR = 8
# Times up to this size enter the rounding margin of a dropped term (a simulation's time line is shorter).
MAX_TIME_SCALE = 1e7


def _anchor(edge: int, size: int, up: bool) -> int:
    """``edge`` rounded away from the box to a multiple of ``_ANCHOR``, within ``[0, size]``."""
    edge = -(-edge // _ANCHOR) * _ANCHOR if up else (edge // _ANCHOR) * _ANCHOR
    return min(size, max(0, edge))


class ObstacleArrival:
    """Per-obstacle arrival lower bounds on the sub-cell raster of a static map (module docstring).

    The bounds are kept as their terms, not as rasters (one raster per obstacle over a big map would not
    fit in memory): per obstacle, the sightings whose Euclidean bound is not yet dominated by a later
    one's, the geodesic folds (boxes of values), and whole-raster floors (the never-seen region's bound
    at its first sighting). :meth:`window` evaluates their maximum on the sub-cells asked for, exactly
    the values one raster folded by maxima would hold; a term is dropped only when a newer one exceeds
    it everywhere by a margin far above rounding, or folded into a newer fold whose box holds its own (by
    a maximum), so dropping it never changes a maximum.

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
        self.centers = np.full((n, 2), np.nan)
        self.seen_at = np.full(n, np.nan)
        self._cover = np.zeros(n)  # geodesic distance (cells) up to which the latest sighting is folded in
        self._lo_x = np.arange(cols) * self.h
        self._lo_y = np.arange(rows) * self.h
        # The terms (class docstring); an obstacle with none could be anywhere from the start (-inf).
        self._sightings: list[list[tuple[float, float, float]]] = [[] for _ in range(n)]  # (x, y, t)
        self._folds: list[list[tuple[int, int, int, int, NDArray[np.float64], float]]] = [[] for _ in range(n)]
        self._floors: list[list[NDArray[np.float64]]] = [[] for _ in range(n)]
        # Rounding in a bound ``t + (d - r) / v`` is far below this (times and distances of a map's size).
        diag = math.hypot(rows, cols) * self.h
        self._margin = 1e-6 + 1e-9 * (diag / self.speeds + MAX_TIME_SCALE) if n else np.zeros(0)

    @property
    def arrival(self) -> NDArray[np.float64]:
        """(N, rows, cols) every obstacle's bounds on the whole raster (memory: for small maps and tests)."""
        rows, cols = self.passable.shape
        return np.stack([self._part(i, 0, rows, 0, cols) for i in range(len(self.speeds))]) \
            if len(self.speeds) else np.zeros((0, rows, cols))

    def raise_to(self, ids: NDArray, floor: NDArray[np.float64]) -> None:
        """Obstacles ``ids`` are also bounded by ``floor`` (rows, cols), a raster of arrival times (the
        never-seen region's, which held them until they were first seen)."""
        ids = np.asarray(ids, dtype=int)
        if not len(ids):
            return
        snap = np.array(floor, dtype=float, copy=True)  # as it is now: the region's raster may change
        for i in ids:
            self._floors[i].append(snap)

    def _euclid(self, i: int, x: float, y: float, t: float, r0: int, r1: int, c0: int, c1: int) -> NDArray:
        h = self.h
        lo_x, lo_y = self._lo_x[c0:c1], self._lo_y[r0:r1]
        dx = np.maximum(0.0, np.maximum(lo_x - x, x - (lo_x + h)))
        dy = np.maximum(0.0, np.maximum(lo_y - y, y - (lo_y + h)))
        d = np.hypot(dy[:, None], dx[None, :])
        return t + (d - self.base_radius[i]) / self.speeds[i]

    def _part(self, i: int, r0: int, r1: int, c0: int, c1: int) -> NDArray[np.float64]:
        """Obstacle ``i``'s bound on sub-cells ``[r0:r1, c0:c1]``: the maximum of its terms."""
        part = np.full((r1 - r0, c1 - c0), -np.inf)
        for x, y, t in self._sightings[i]:
            np.maximum(part, self._euclid(i, x, y, t, r0, r1, c0, c1), out=part)
        self._raise_by_walls(part, i, r0, r1, c0, c1)
        return part

    def _raise_by_walls(self, part: NDArray[np.float64], i: int, r0: int, r1: int, c0: int, c1: int) -> None:
        """Raise ``part`` (sub-cells ``[r0:r1, c0:c1]``) in place to obstacle ``i``'s terms around walls."""
        for floor in self._floors[i]:
            np.maximum(part, floor[r0:r1, c0:c1], out=part)
        for f0, f1, g0, g1, vals, _ in self._folds[i]:
            a0, a1, b0, b1 = max(r0, f0), min(r1, f1), max(c0, g0), min(c1, g1)
            if a0 < a1 and b0 < b1:
                sub = part[a0 - r0:a1 - r0, b0 - c0:b1 - c0]
                np.maximum(sub, vals[a0 - f0:a1 - f0, b0 - g0:b1 - g0], out=sub)

    def sight(self, ids: NDArray, centers: NDArray, times: NDArray | float) -> None:
        """Obstacles ``ids`` seen at ``centers`` at ``times``: fold in their Euclidean bounds (a sighting
        already folded in is skipped)."""
        ids = np.asarray(ids, dtype=int)
        centers = np.asarray(centers, dtype=float).reshape(-1, 2)
        times = np.broadcast_to(np.asarray(times, dtype=float), ids.shape)
        for i, c, t in zip(ids, centers, times, strict=True):
            if self.seen_at[i] == t and np.array_equal(self.centers[i], c):
                continue
            self._add_sighting(int(i), float(c[0]), float(c[1]), float(t))
            self.centers[i] = c
            self.seen_at[i] = t
            self._cover[i] = 0.0

    def _add_sighting(self, i: int, x: float, y: float, t: float) -> None:
        """The new sighting's term, and the older terms it now exceeds everywhere by the margin dropped."""
        v, m = self.speeds[i], self._margin[i]
        # The distance from a point to a square is 1-Lipschitz in the point, so the new Euclidean bound
        # exceeds an old one everywhere by at least (t - t0) - |c - c0| / v.
        self._sightings[i] = [(x0, y0, t0) for x0, y0, t0 in self._sightings[i]
                              if not (t - t0) - math.hypot(x - x0, y - y0) / v > m]
        self._sightings[i].append((x, y, t))
        kept = []
        for fold in self._folds[i]:
            f0, f1, g0, g1, vals, _ = fold
            fresh = self._euclid(i, x, y, t, f0, f1, g0, g1)
            if not (fresh > vals + m).all():  # -inf off the free sub-cells: exceeded there
                kept.append(fold)
        self._folds[i] = kept
        if self._floors[i]:
            rows, cols = self.passable.shape
            fresh = self._euclid(i, x, y, t, 0, rows, 0, cols)
            self._floors[i] = [f for f in self._floors[i] if not (fresh > f + m).all()]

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
        # The search's domain: the box, widened to multiples of _ANCHOR sub-cells so that the folds of
        # nearby sightings share one domain and merge below. A path leaving the domain still leaves the
        # box first, so what is not reached is still at least box + 1 hops away; beyond the box the
        # Euclidean bound is at least as large anyway, so the values are those of the box alone.
        r0, r1 = _anchor(cy - box, rows, False), _anchor(cy + box + 1, rows, True)
        c0, c1 = _anchor(cx - box, cols, False), _anchor(cx + box + 1, cols, True)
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
        vals = np.where(self.passable[r0:r1, c0:c1], bound, -np.inf)
        # Older folds inside the domain are folded into this one by a maximum and dropped (the maximum of
        # the terms is unchanged: a fold over a larger box is not always larger, a source on a sub-cell
        # edge is nearer one side); the others stay until a later sighting's Euclidean bound exceeds them
        # (_add_sighting). Without this, a check every step piles up a fold per step and obstacle.
        kept = []
        for fold in self._folds[i]:
            f0, f1, g0, g1, old, _ = fold
            if r0 <= f0 and f1 <= r1 and c0 <= g0 and g1 <= c1:
                sub = vals[f0 - r0:f1 - r0, g0 - c0:g1 - c0]
                np.maximum(sub, old, out=sub)
            else:
                kept.append(fold)
        kept.append((r0, r1, c0, c1, vals, float(self.seen_at[i])))
        self._folds[i] = kept
        # Beyond the box every free sub-cell is at least box + 1 hops away as well.
        self._cover[i] = box * h

    def window(self, r0: int, r1: int, c0: int, c1: int, t_end: float) -> NDArray[np.float64]:
        """Min over the seen obstacles of their bounds on sub-cells ``[r0:r1, c0:c1]``, tight enough for
        queries up to time ``t_end`` (``inf`` where no obstacle was ever seen): every value up to
        ``t_end + WINDOW_SLACK`` is exact; a larger one may be reported as ``inf``. Each obstacle is
        evaluated only on the sub-cells its latest sighting's Euclidean bound reaches by then (elsewhere
        its bound, the maximum of its terms, is later), so far obstacles cost nothing."""
        out = np.full((r1 - r0, c1 - c0), np.inf)
        seen = np.flatnonzero(np.isfinite(self.seen_at))
        if not len(seen) or r1 <= r0 or c1 <= c0:
            return out
        k = self.k
        for i in seen:
            x, y = self.centers[i]
            reach = self.speeds[i] * (t_end + WINDOW_SLACK - self.seen_at[i]) + self.base_radius[i] + 1e-9
            if reach < 0:
                continue
            a0, a1 = max(r0, math.floor((y - reach) * k)), min(r1, math.floor((y + reach) * k) + 1)
            b0, b1 = max(c0, math.floor((x - reach) * k)), min(c1, math.floor((x + reach) * k) + 1)
            if a0 >= a1 or b0 >= b1:
                continue
            part = self._part(i, a0, a1, b0, b1)
            if part.min() < t_end:
                need = self.speeds[i] * (t_end - self.seen_at[i]) + self.base_radius[i] + 2.0 * self.h
                if need > self._cover[i]:
                    self._fold_geodesic(i, max(need * 1.5, 4.0))
                    part = self._part(i, a0, a1, b0, b1)
            sub = out[a0 - r0:a1 - r0, b0 - c0:b1 - c0]
            np.minimum(sub, part, out=sub)
        return out
