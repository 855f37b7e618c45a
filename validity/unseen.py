"""Where obstacles never seen yet could be: negative information from range-limited checks.

A robot whose checks see only part of the world does not know where some
obstacles are. Before a check nothing is known: such an obstacle could be
anywhere. A check at time ``t_c`` that does not see it proves it is outside
the region the check *cleared* (the sub-cells it would have seen it in),
``U_c`` being the rest. Moving at most ``v`` per time unit, the obstacle is
then within ``v (t - t_c)`` of ``U_c`` at any later ``t``, for every check
``c`` at once. A robot at ``x`` can meet it (centres within ``r_b``, the sum
of the radii) only if, for every check,

    dist(x, U_c) <= r_b + v (t - t_c),

that is only from the *arrival time*

    A(x) = max_c  t_c + (dist(x, U_c) - r_b) / v.

Each check is used on its own, not their joint consistency (an obstacle
unseen at two checks must also have travelled between them), so ``A`` is a
lower bound of the true earliest arrival: conservative, never too late.
``A`` is 1/v-Lipschitz in ``x``.

Walls. Obstacles cannot cross the static map, so the distance an unseen
obstacle must cover is a *geodesic* one, around walls: a robot may then pass
close to a wall with unseen space behind it. Given where obstacle centres can
be (``passable``), each check also takes the 8-connected grid distance
through passable sub-cells at ``h`` per step (``h = 1/k``, the sub-cell
side). A free path of length ``L`` visits a chain of at most ``ceil(L / h)``
such steps (each piece of length ``h`` stays within the 8-neighbourhood of
its first sub-cell), so this distance less ``h`` never exceeds the true
geodesic one; diagonal steps cost ``h``, not ``h sqrt 2``, so in open space
the Euclidean bound is the tighter and the larger of the two is kept.

The region is kept as a raster of ``A``, lower-bounded per sub-cell (``k``
sub-cells per cell, ``[row = y * k, col = x * k]``): sub-cell distances are
measured between centres and reduced by two half-diagonals, so
``arrival[X] <= A(x)`` for every point ``x`` of sub-cell ``X``. Queries on
motions sample them and add the Lipschitz margin between samples, so they are
sound too. One region stands for all obstacles not yet seen, with the
largest speed bound and radius among them (both only shrink as obstacles are
seen, so earlier checks stay conservative).

Pure numpy and ``scipy.ndimage``; what a check clears is the sensor model's
business (``ompl_checkreset.sensor.cleared_subcells``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from validity.footprints import Footprints

# A speed bound of 0 is treated as this (cells per time unit): the arrival
# formula then reduces to the static test "farther than r_b", up to 1e-6 cells per time unit.
_MIN_SPEED = 1e-6


def _grid_geodesic(sources: NDArray[np.bool_], passable: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Steps of the shortest 8-connected path from any source through passable cells (``inf``: none)."""
    from scipy.ndimage import binary_dilation

    out = np.full(sources.shape, np.inf)
    frontier = sources & passable
    reached = frontier.copy()
    step = 0
    kernel = np.ones((3, 3), dtype=bool)
    while frontier.any():
        out[frontier] = step
        frontier = binary_dilation(frontier, kernel) & passable & ~reached
        reached |= frontier
        step += 1
    return out


def _disc_minimum(values: NDArray[np.float64], radius: float) -> NDArray[np.float64]:
    """Minimum over the cells whose centres are within ``radius`` (in cells) of each cell's centre."""
    from scipy.ndimage import minimum_filter

    r = int(math.floor(radius))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return minimum_filter(values, footprint=(yy * yy + xx * xx) <= radius * radius, mode="constant",
                          cval=np.inf)


@dataclass(frozen=True)
class UnseenRegion:
    """The arrival-time raster of obstacles not yet seen.

    Attributes:
        arrival: float raster ``[row = y * k, col = x * k]``: no unseen
            obstacle can be within ``base_radius`` of any point of a sub-cell
            before this time (``-inf``: from the start, ``inf``: never).
        cells_per_unit: ``k``.
        speed: largest speed bound among the unseen obstacles, cells per time unit.
        base_radius: largest obstacle radius among them plus the robot's, cells.
        count: how many obstacles have never been seen (0: the region is empty).
    """

    arrival: NDArray[np.float64]
    cells_per_unit: int
    speed: float
    base_radius: float
    count: int

    @classmethod
    def everywhere(cls, shape_rc: tuple[int, int], cells_per_unit: int, speed: float, base_radius: float,
                   count: int) -> UnseenRegion:
        """Before any check: ``count`` obstacles could be anywhere."""
        fill = -np.inf if count else np.inf
        return cls(np.full(shape_rc, fill), int(cells_per_unit), float(speed), float(base_radius), int(count))

    @property
    def active(self) -> bool:
        """Whether some obstacle has never been seen."""
        return self.count > 0

    @property
    def slope(self) -> float:
        """Lipschitz constant of the arrival function, time units per cell (``1 / speed``)."""
        return 1.0 / max(self.speed, _MIN_SPEED)

    def observe(
        self,
        t: float,
        cleared: NDArray[np.bool_],
        origin_rc: tuple[int, int],
        *,
        count: int,
        speed: float,
        base_radius: float,
        passable: NDArray[np.bool_] | None = None,
    ) -> UnseenRegion:
        """Fold in a check at time ``t``.

        Args:
            t: when the check was made.
            cleared: bool window of sub-cells, ``True`` where no unseen
                obstacle's centre can be at ``t`` (the check would have seen
                it there, or it cannot be there at all). Sub-cells of the map
                outside the window count as not cleared; outside the map is
                cleared (obstacles stay inside).
            origin_rc: raster index of the window's first row and column.
            count, speed, base_radius: the unseen obstacles after this check.
            passable: bool window, ``False`` on sub-cells no obstacle centre
                can enter (walls); ``None``: no walls (Euclidean bound only).
        """
        if count == 0:
            return UnseenRegion(np.full(self.arrival.shape, np.inf), self.cells_per_unit, speed, base_radius, 0)
        rows, cols = self.arrival.shape
        r0, c0 = origin_rc
        r1, c1 = r0 + cleared.shape[0], c0 + cleared.shape[1]
        if not (0 <= r0 <= r1 <= rows and 0 <= c0 <= c1 <= cols):
            raise ValueError(f"window {cleared.shape} at {origin_rc} is not inside the raster {self.arrival.shape}")
        # Pad by one not-cleared sub-cell on every side that is inside the map.
        pad = ((int(r0 > 0), int(r1 < rows)), (int(c0 > 0), int(c1 < cols)))
        grid = np.pad(np.asarray(cleared, dtype=bool), pad, constant_values=False)
        out = self.arrival.copy()
        if grid.all():
            out[r0:r1, c0:c1] = np.inf
        else:
            from scipy.ndimage import distance_transform_edt

            h = 1.0 / self.cells_per_unit
            d = distance_transform_edt(grid)[pad[0][0]:pad[0][0] + cleared.shape[0],
                                             pad[1][0]:pad[1][0] + cleared.shape[1]] * h
            # Sub-cell centre to centre, less both half-diagonals: a lower bound for every point.
            d = np.maximum(0.0, d - h * math.sqrt(2.0))
            v = max(speed, _MIN_SPEED)
            dist = d - base_radius
            if passable is not None and not np.all(passable):
                free = np.pad(np.asarray(passable, dtype=bool), pad, constant_values=True)
                g = _grid_geodesic(~grid & free, free) * h
                # Any robot point of the sub-cell against any centre within the radii's reach of it.
                reach = (base_radius + h * math.sqrt(2.0)) / h
                g = _disc_minimum(g, reach)[pad[0][0]:pad[0][0] + cleared.shape[0],
                                            pad[1][0]:pad[1][0] + cleared.shape[1]] - h
                dist = np.maximum(dist, g)
            np.maximum(out[r0:r1, c0:c1], t + dist / v, out=out[r0:r1, c0:c1])
        return UnseenRegion(out, self.cells_per_unit, float(speed), float(base_radius), int(count))

    def arrival_at(self, points: ArrayLike) -> NDArray[np.float64]:
        """(M,) the raster's arrival time at each point (the value of its sub-cell; the border clipped)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        k = self.cells_per_unit
        rows, cols = self.arrival.shape
        c = np.clip(np.floor(points[:, 0] * k).astype(np.int64), 0, cols - 1)
        r = np.clip(np.floor(points[:, 1] * k).astype(np.int64), 0, rows - 1)
        return self.arrival[r, c]

    def covers(self, points: ArrayLike, times: ArrayLike) -> NDArray[np.bool_]:
        """(M,) whether an unseen obstacle could be within reach of a robot at each point at its time."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        t = np.broadcast_to(np.asarray(times, dtype=float), (len(p),))
        if not self.active:
            return np.zeros(len(p), dtype=bool)
        return t >= self.arrival_at(p)

    def _pieces(self, p0: NDArray, p1: NDArray, t0: NDArray, t1: NDArray, spacing: float, time_step: float):
        """Split timed segments into pieces; returns (owner, start, unsafe, mid, half, end) per piece.

        A piece is safe when its midpoint's arrival exceeds the piece's last
        instant by the Lipschitz margin of its half-length.
        """
        length = np.hypot(*(p1 - p0).T)
        dur = t1 - t0
        moving = length > 0
        # Moving segments: pieces no longer than ``spacing`` nor ``time_step``; waits and holds: one piece.
        n = np.ones(len(p0), dtype=np.int64)
        steps = np.maximum(length / spacing, np.where(np.isfinite(dur), dur / time_step, 0.0))
        n[moving] = np.maximum(1, np.ceil(steps[moving])).astype(np.int64)
        owner = np.repeat(np.arange(len(p0)), n)
        first = np.concatenate([[0], np.cumsum(n)[:-1]])
        j = np.arange(owner.size) - np.repeat(first, n)
        nn = n[owner].astype(float)
        mid = p0[owner] + ((j + 0.5) / nn)[:, None] * (p1 - p0)[owner]
        arr = self.arrival_at(mid)
        d = np.where(np.isfinite(dur), dur, 0.0)[owner]
        start = t0[owner] + j / nn * d
        end = start + d / nn
        unsafe = end + self.slope * (0.5 * length[owner] / nn) >= arr
        # A robot that stays put is safe exactly until the arrival of its sub-cell.
        still = ~moving[owner]
        start = np.where(still, np.maximum(t0[owner], arr), start)
        unsafe = np.where(still, (arr <= t1[owner]) & (arr < np.inf), unsafe)
        return owner, start, unsafe, mid, 0.5 * length[owner] / nn, np.where(still, t1[owner], end)

    def first_conflict_time(self, knots: ArrayLike, times: ArrayLike, *, spacing: float = 0.25,
                            time_step: float = 0.25) -> float:
        """The earliest time the timed polyline could meet an unseen obstacle (``inf``: never).

        Conservative: never later than the true first contact time. The last
        time may be ``inf`` (an open-ended hold at the last vertex).
        """
        if not self.active:
            return math.inf
        k = np.asarray(knots, dtype=float).reshape(-1, 2)
        tt = np.asarray(times, dtype=float).reshape(-1)
        if len(k) == 1:
            return float(max(tt[0], self.arrival_at(k)[0]))
        _, start, unsafe, *_ = self._pieces(k[:-1], k[1:], tt[:-1], tt[1:], spacing, time_step)
        if not unsafe.any():
            return math.inf
        return float(start[np.argmax(unsafe)])

    def segments_clear(self, p0: ArrayLike, p1: ArrayLike, t0: float, t1: float, *, spacing: float = 0.25,
                       time_step: float = 0.25) -> NDArray[np.bool_]:
        """(M,) whether straight motions ``p0[i] -> p1[i]`` over ``[t0, t1]`` stay clear of unseen obstacles."""
        a = np.asarray(p0, dtype=float).reshape(-1, 2)
        b = np.broadcast_to(np.asarray(p1, dtype=float).reshape(-1, 2), a.shape)
        if not self.active or len(a) == 0:
            return np.ones(len(a), dtype=bool)
        m = len(a)
        owner, _, unsafe, *_ = self._pieces(a, b, np.full(m, float(t0)), np.full(m, float(t1)), spacing, time_step)
        bad = np.zeros(m, dtype=bool)
        np.logical_or.at(bad, owner, unsafe)
        return ~bad

    def covered_at(self, t: float) -> NDArray[np.bool_]:
        """Bool raster of the sub-cells an unseen obstacle could reach by time ``t`` (for drawing)."""
        return self.arrival <= t if self.active else np.zeros(self.arrival.shape, dtype=bool)


def _both(footprints: Footprints, region: UnseenRegion, p0: NDArray, p1: NDArray, t0: NDArray, t1: NDArray,
          spacing: float, time_step: float):
    owner, start, unsafe, mid, half, end = region._pieces(p0, p1, t0, t1, spacing, time_step)
    # A footprint could cover some point of the piece by its end (radii only grow).
    fin = np.isfinite(end)
    near = np.ones(len(mid), dtype=bool)  # an open-ended hold: any footprint gets there some day
    near[fin] = footprints.clearance(mid[fin], end[fin]) <= half[fin]
    return owner, start, unsafe & near


def first_conflict_unless_cleared(footprints: Footprints, region: UnseenRegion, knots: ArrayLike, times: ArrayLike,
                                  *, spacing: float = 0.25, time_step: float = 0.25) -> float:
    """The earliest time a footprint could cover the timed polyline where ``region`` does not rule it out.

    For obstacles seen once and missed by the latest check: each is in its
    footprint *and* outside what that check cleared, so a point is at risk
    only if both allow it (``region`` holds the latest check alone).
    Conservative (pieces as in :meth:`UnseenRegion.first_conflict_time`; a
    wait or hold is at risk from the region's arrival on).
    """
    if len(footprints) == 0 or not region.active:
        return math.inf
    k = np.asarray(knots, dtype=float).reshape(-1, 2)
    tt = np.asarray(times, dtype=float).reshape(-1)
    if len(k) == 1:
        k, tt = np.vstack([k, k]), np.array([tt[0], np.inf])
    _, start, bad = _both(footprints, region, k[:-1], k[1:], tt[:-1], tt[1:], spacing, time_step)
    return float(start[np.argmax(bad)]) if bad.any() else math.inf


def segments_clear_unless_cleared(footprints: Footprints, region: UnseenRegion, p0: ArrayLike, p1: ArrayLike,
                                  t0: float, t1: float, *, spacing: float = 0.25,
                                  time_step: float = 0.25) -> NDArray[np.bool_]:
    """(M,) the segment version of :func:`first_conflict_unless_cleared`."""
    a = np.asarray(p0, dtype=float).reshape(-1, 2)
    b = np.broadcast_to(np.asarray(p1, dtype=float).reshape(-1, 2), a.shape)
    if len(footprints) == 0 or not region.active or len(a) == 0:
        return np.ones(len(a), dtype=bool)
    m = len(a)
    owner, _, bad = _both(footprints, region, a, b, np.full(m, float(t0)), np.full(m, float(t1)), spacing, time_step)
    out = np.zeros(m, dtype=bool)
    np.logical_or.at(out, owner, bad)
    return ~out
