"""Arrival-time rasters: per cell, bounds on the earliest time a footprint can cover a point of it.

For the fast space-time validator (:class:`validity.spacetime.PreparedTimedValidity`).
A footprint only grows (its radius is non-decreasing in time, worst case and
risk alike), so each point ``q`` has an *arrival time* ``A(q)``: covered at
every ``t >= A(q)`` (boundary included), clear before. Per raster cell these
are bounded from both sides:

- ``low[cell] <= A(q)`` for every point ``q`` of the cell: the cell's point
  nearest to each footprint's centre, in the footprint's metric;
- ``up[cell] >= A(q)`` for every point ``q`` of the cell, for one footprint
  at least: the cell's farthest point from it.

So a robot in the cell at a time ``t < low`` is clear of every footprint, and
one at ``t >= up`` is covered, whichever point of the cell it is at. Both
bounds carry a margin (``SPACE_TOL`` cells, ``TIME_TOL`` time units) against
rounding, here and in the exact tests they stand in for.

A worst-case footprint of radius ``b + v max(0, t - s)`` arrives at distance
``d > b`` at ``s + (d - b) / v``. A risk footprint (:mod:`validity.footprints`)
has the radius ``b + min(v tau, L (T[ceil(tau / dt - tol)] + tol))``: it
arrives once both terms reach ``d - b``, i.e. at ``s + max((d - b) / v,
(n - 1 + tol) dt)`` with ``n`` the first step count whose tabulated radius
reaches ``d - b`` (the table is non-decreasing, so one ``searchsorted`` per
cell inverts it).

Layout as the static raster: ``k`` sub-cells per cell unit, cell ``[row,
col]`` covers ``x in [col / k, (col + 1) / k]``, ``y in [row / k, (row + 1) /
k]``. A raster covers a *window* of rows ``r0 .. r0 + rows`` and columns
``c0 .. c0 + cols``. Footprints farther than their radius at ``t_cap`` from a
cell are not burned into it: ``low`` is capped at ``t_cap`` (no footprint
arrives there earlier), so nothing is claimed about later times.

Pure numpy; no OMPL.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from validity.footprints import Footprints
from validity.risk import unit_radius_table

# Margins of the bounds: distances are taken SPACE_TOL cells nearer (low) or
# farther (up), times TIME_TOL earlier or later. They cover rounding in the
# exact tests (which use 1e-9 time units of slack) with room to spare.
SPACE_TOL = 1e-6
TIME_TOL = 1e-6
# Step-count slack of risk footprints (validity.footprints._STEP_TOL).
_STEP_TOL = 1e-9
# Largest step count tabulated for risk footprints (validity.risk).
_TABLE_CAP = 1 << 16
# Cells within this many grid units of a segment count as crossed by it.
CROSS_TOL = 1e-7


@dataclass(frozen=True)
class Window:
    """A rectangle of raster cells: rows ``r0 .. r0 + rows - 1``, columns ``c0 .. c0 + cols - 1``."""

    r0: int
    c0: int
    rows: int
    cols: int

    @staticmethod
    def around(lower: tuple[float, float], upper: tuple[float, float], k: int, shape_rc: tuple[int, int],
               pad: int = 1) -> Window:
        """The cells of the box ``lower .. upper`` (cells), ``pad`` more each side, clipped to ``shape_rc``."""
        c0 = max(0, math.floor(lower[0] * k) - pad)
        r0 = max(0, math.floor(lower[1] * k) - pad)
        c1 = min(shape_rc[1], math.floor(upper[0] * k) + 1 + pad)
        r1 = min(shape_rc[0], math.floor(upper[1] * k) + 1 + pad)
        return Window(r0, c0, max(0, r1 - r0), max(0, c1 - c0))

    def grown(self, pad: int) -> Window:
        """The same window with ``pad`` cells more on every side (not clipped: cells off the map are fine)."""
        return Window(self.r0 - pad, self.c0 - pad, self.rows + 2 * pad, self.cols + 2 * pad)


@dataclass(frozen=True)
class ArrivalBounds:
    """Bounds on the arrival time of a set of footprints per cell of a window.

    Attributes:
        low: ``(rows, cols)``; every point of the cell is clear at ``t < low``
            (capped at ``t_cap``; ``-inf`` where a footprint covers some point
            of the cell at every time).
        up: ``(rows, cols)``; every point of the cell is covered at ``t >= up``
            (``inf`` where that is not established).
        window: where the rasters lie.
        t_cap: the cap on ``low``.
    """

    low: NDArray[np.float64]
    up: NDArray[np.float64]
    window: Window
    t_cap: float


def _worst_arrival(x: NDArray, seen: float, v: float) -> NDArray:
    """Arrival time at ``x = d - b`` past the base radius, worst case (``-inf`` for ``x <= 0``)."""
    if v <= 0:
        return np.where(x <= 0, -np.inf, np.inf)
    return np.where(x <= 0, -np.inf, seen + x / v)


# Risk tables are inverted on a grid of this many steps of radius (per unit step length).
_INV_STEP = 0.01
_inverses: dict[tuple[float, int], NDArray[np.float64]] = {}


def _first_steps(table: NDArray, key: float, need: NDArray, upper: bool) -> NDArray:
    """A bound from below (or above) on the first ``n`` with ``table[n] >= need``, as floats.

    From the table's inverse on a grid of ``_INV_STEP`` (``need`` rounded
    down, or up, to it: the table is non-decreasing); ``len(table)`` stands
    for "beyond the table" (a bound from below; from above it means none).
    """
    inv = _inverses.get((key, len(table)))
    if inv is None:
        grid = np.arange(int(table[-1] / _INV_STEP) + 2) * _INV_STEP
        inv = _inverses[(key, len(table))] = np.searchsorted(table, grid, side="left").astype(float)
    g = need * (1.0 / _INV_STEP)
    if upper:
        g = np.ceil(g + 1e-9)
        n = np.where(g < len(inv), inv[np.clip(g, 0, len(inv) - 1).astype(np.int64)], float(len(table)))
    else:
        n = inv[np.clip(np.floor(g - 1e-9), 0, len(inv) - 1).astype(np.int64)]
    return n


def _risk_arrival(x: NDArray, seen: float, v: float, dt: float, table: NDArray, upper: bool,
                  key: float = 0.0) -> NDArray:
    """Arrival time of a risk footprint at ``x = d - b`` (see the module docstring), a bound from below or above."""
    if v <= 0:
        return np.where(x <= 0, -np.inf, np.inf)
    step_len = v * dt
    # The first n with T[n] >= x / L - tol, rounded toward fewer (low) or more (up) steps.
    n = _first_steps(table, key, x * (1.0 / step_len) - _STEP_TOL, upper)
    steps = np.where(n >= len(table), np.inf, (n - 1.0 + _STEP_TOL) * dt) if upper else n * dt - dt
    return np.where(x <= 0, -np.inf, seen + np.maximum(x * (1.0 / v), steps))


def _box(window: Window, k: int, cx: float, cy: float, reach: float) -> tuple[int, int, int, int] | None:
    """Rows ``r_lo .. r_hi - 1`` and columns ``c_lo .. c_hi - 1`` of ``window`` within ``reach`` of ``(cx, cy)``."""
    c_lo = max(window.c0, math.floor((cx - reach) * k))
    c_hi = min(window.c0 + window.cols, math.floor((cx + reach) * k) + 1)
    r_lo = max(window.r0, math.floor((cy - reach) * k))
    r_hi = min(window.r0 + window.rows, math.floor((cy + reach) * k) + 1)
    if c_lo >= c_hi or r_lo >= r_hi:
        return None
    return r_lo, r_hi, c_lo, c_hi


def _gaps(lo: int, hi: int, k: int, centre: float) -> tuple[NDArray, NDArray]:
    """Per cell ``lo .. hi - 1`` of one axis: the smallest and largest distance to ``centre`` along it."""
    h = 1.0 / k
    edge = np.arange(lo, hi) * h
    near = np.maximum(np.maximum(edge - centre, centre - (edge + h)), 0.0)
    far = np.maximum(np.abs(edge - centre), np.abs(edge + h - centre))
    return near, far


def _distances(disc: bool, gy: NDArray, gx: NDArray) -> NDArray:
    if disc:
        return np.sqrt((gy * gy)[:, None] + (gx * gx)[None, :])
    return np.maximum(gy[:, None], gx[None, :])


def _worst_bounds(fp: Footprints, k: int, window: Window, t_cap: float, t_start: float
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(low, up)`` of the worst-case footprints of ``fp`` (also for risk footprints' obstacles).

    ``up`` follows from ``low``: an arrival grows by at most the cell's
    diameter over the speed across a cell. If one footprint already covers
    the whole window at ``t_start``, ``low`` is ``-inf`` everywhere (nothing
    is clear at or after ``t_start``; before it, ``-inf`` is merely
    conservative).
    """
    shape = (window.rows, window.cols)
    h = 1.0 / k
    disc = fp.shape == "disc"
    diam = h * math.sqrt(2.0) if disc else h
    xs = np.array([window.c0, window.c0 + window.cols]) * h
    ys = np.array([window.r0, window.r0 + window.rows]) * h
    for i in range(len(fp)):
        v = float(fp.speeds[i])
        if v <= 0 or not t_start > -math.inf:
            continue
        dx = np.max(np.abs(xs - fp.centers[i, 0]))
        dy = np.max(np.abs(ys - fp.centers[i, 1]))
        far = math.hypot(dx, dy) if disc else max(dx, dy)
        covered_at = float(fp.seen_at[i]) + (far + SPACE_TOL - float(fp.base_radius[i])) / v
        if covered_at <= t_start:
            return np.full(shape, -np.inf), np.full(shape, covered_at + TIME_TOL)
    low = np.full(shape, float(t_cap))
    raw = np.full(shape, np.inf)  # min over obstacles of the arrival at each cell's nearest point, unmasked
    v_min = math.inf
    for i in range(len(fp)):
        cx, cy = fp.centers[i]
        b, v, seen = float(fp.base_radius[i]), float(fp.speeds[i]), float(fp.seen_at[i])
        if v > 0:
            v_min = min(v_min, v)
            box = _box(window, k, cx, cy, b + v * max(0.0, t_cap - seen) + 2 * h)
            if box is not None:
                r_lo, r_hi, c_lo, c_hi = box
                gx, _ = _gaps(c_lo, c_hi, k, cx)
                gy, _ = _gaps(r_lo, r_hi, k, cy)
                a = _distances(disc, gy, gx)
                a -= b + SPACE_TOL
                a *= 1.0 / v
                a += seen
                sl = (slice(r_lo - window.r0, r_hi - window.r0), slice(c_lo - window.c0, c_hi - window.c0))
                np.minimum(raw[sl], a, out=raw[sl])
        # Cells within the base radius are covered at every time, before the sighting too.
        box = _box(window, k, cx, cy, b + 2 * h)
        if box is not None:
            r_lo, r_hi, c_lo, c_hi = box
            gx, _ = _gaps(c_lo, c_hi, k, cx)
            gy, _ = _gaps(r_lo, r_hi, k, cy)
            sl = (slice(r_lo - window.r0, r_hi - window.r0), slice(c_lo - window.c0, c_hi - window.c0))
            low[sl][_distances(disc, gy, gx) - SPACE_TOL <= b] = -np.inf
    np.minimum(low, raw - TIME_TOL, out=low)
    with np.errstate(invalid="ignore"):
        up = raw + ((diam + 2 * SPACE_TOL) / v_min + TIME_TOL) if v_min < math.inf else np.full(shape, np.inf)
    up[np.isnan(up)] = np.inf
    return low, up


def _risk_reach(fp: Footprints, i: int, t_cap: float, table: NDArray) -> float:
    """Radius beyond the base of risk footprint ``i`` at ``t_cap`` (the worst case's if not tabulated)."""
    v = float(fp.speeds[i])
    tau = max(0.0, t_cap - float(fp.seen_at[i]))
    if v <= 0:
        return 0.0
    steps = math.ceil(tau / fp.dt - _STEP_TOL)
    if steps >= len(table):
        return v * tau
    return min(v * tau, v * fp.dt * (float(table[max(0, steps)]) + _STEP_TOL))


def _risk_table(fp: Footprints, t_cap: float) -> NDArray[np.float64]:
    n_max = int(min(_TABLE_CAP, math.ceil(max(0.0, t_cap - float(fp.seen_at.min())) / fp.dt) + 2))
    return unit_radius_table(fp.risk_eps, n_max)


def arrival_bounds(footprints: Footprints, k: int, window: Window, t_cap: float,
                   t_start: float = -math.inf) -> ArrivalBounds:
    """Burn every footprint into ``low`` and ``up`` rasters of ``window`` (module docstring).

    ``t_start``: queries before it are not expected; only used to skip work
    (worst-case footprints that cover the window by then), never unsound.
    """
    fp = footprints
    if fp.risk_eps is None or len(fp) == 0:
        low, up = _worst_bounds(fp, k, window, t_cap, t_start)
        return ArrivalBounds(low, up, window, float(t_cap))
    low = np.full((window.rows, window.cols), float(t_cap))
    up = np.full((window.rows, window.cols), np.inf)
    table = _risk_table(fp, t_cap)
    eps = float(fp.risk_eps)
    h = 1.0 / k
    disc = fp.shape == "disc"
    for i in range(len(fp)):
        cx, cy = fp.centers[i]
        b, v, seen = float(fp.base_radius[i]), float(fp.speeds[i]), float(fp.seen_at[i])
        box = _box(window, k, cx, cy, b + _risk_reach(fp, i, t_cap, table) + 2 * h)
        if box is None:
            continue
        r_lo, r_hi, c_lo, c_hi = box
        gx_min, gx_max = _gaps(c_lo, c_hi, k, cx)
        gy_min, gy_max = _gaps(r_lo, r_hi, k, cy)
        sl = (slice(r_lo - window.r0, r_hi - window.r0), slice(c_lo - window.c0, c_hi - window.c0))
        a_low = _risk_arrival(_distances(disc, gy_min, gx_min) - SPACE_TOL - b, seen, v, fp.dt, table, False, eps)
        a_up = _risk_arrival(_distances(disc, gy_max, gx_max) + SPACE_TOL - b, seen, v, fp.dt, table, True, eps)
        np.minimum(low[sl], a_low - TIME_TOL, out=low[sl])
        np.minimum(up[sl], a_up + TIME_TOL, out=up[sl])
    return ArrivalBounds(low, up, window, float(t_cap))


def risk_line_excess(risk_eps: float, n_max: int, max_gap: int) -> NDArray[np.float64]:
    """``G`` with ``G[j]`` bounding, in steps, how far ``segment_hit_times``' risk line exceeds the radius at
    a motion's end, for midpoint steps ``jm >= j``, ends ``c <= n_max`` steps after the sighting and
    ``c - jm <= max_gap``.

    ``Footprints._risk_envelope`` bounds the risk radius (in steps, table
    ``T``) on a segment by the constant ``T[c]`` (``c`` the steps at its
    end) or by the line through ``(jm - 1, T[jm])`` and ``(jm, T[jm + 1])``,
    which peaks at the end ``nb <= c``: ``T[jm + 1] + (T[jm + 1] - T[jm])
    (c - jm)``. Its excess over ``T[c]`` is the tangent gap ``g(jm, d) =
    T[jm + 1] + (T[jm + 1] - T[jm]) d - T[jm + d]`` with ``d = c - jm >= 0``
    (the midpoint precedes the end by more than the step slack for any
    motion longer than ``1e-6`` time units). ``G[j]`` is the maximum of
    ``g`` over ``jm >= j`` and ``0 <= d <= max_gap``, from the table itself
    (no concavity assumed), for ``j = 0 .. n_max``.
    """
    n_max = int(min(max(1, n_max), _TABLE_CAP - max_gap - 2))
    table = unit_radius_table(risk_eps, n_max + max_gap + 1)
    j = np.arange(n_max + 1)
    inc = table[j + 1] - table[j]
    gap = np.full(n_max + 1, -np.inf)
    for d in range(max_gap + 1):
        gap = np.maximum(gap, table[j + 1] + inc * d - table[j + d])
    return np.maximum.accumulate(gap[::-1])[::-1]


def risk_motion_bound(footprints: Footprints, k: int, window: Window, t_cap: float, t_start: float,
                      half_lo: float, half_hi: float) -> NDArray[np.float64]:
    """For risk footprints: ``B`` such that ``segment_hit_times`` finds no hit on a motion with
    ``t1 < B[cell]`` in every cell it crosses, for motions from ``t0 >= t_start`` to ``t1 <= t_cap`` of
    half-duration ``(t1 - t0) / 2`` in ``[half_lo, half_hi]`` (and over ``1e-6``).

    ``segment_hit_times`` reports a hit of obstacle ``i`` at a time ``t``
    where the robot is within both its worst-case radius at ``t`` and a
    risk bound ``E_i`` on the motion that stays below the risk radius at
    ``t1`` plus ``lam_i = L_i G[j_i]`` (:func:`risk_line_excess`; ``L_i`` the
    step length; the midpoint step is at least ``j_i``, from the steps
    between the sighting and ``t_start``, plus ``half_lo``). Per cell and
    obstacle ``B`` is the later of the worst-case arrival and the arrival
    of the footprint grown by ``lam_i``: past the first the robot is outside
    the worst case at every ``t <= t1``, past the second outside ``E_i`` (both
    radii only grow). The minimum over obstacles, capped at ``t_cap``.
    """
    fp = footprints
    shape = (window.rows, window.cols)
    out = np.full(shape, float(t_cap))
    if len(fp) == 0:
        return out
    table = _risk_table(fp, t_cap)
    eps = float(fp.risk_eps)
    n_hi = int(math.ceil(max(0.0, t_cap - float(fp.seen_at.min())) / fp.dt)) + 1
    excess = risk_line_excess(fp.risk_eps, n_hi, int(math.ceil(half_hi / fp.dt)))
    h = 1.0 / k
    disc = fp.shape == "disc"
    for i in range(len(fp)):
        cx, cy = fp.centers[i]
        b, v, seen = float(fp.base_radius[i]), float(fp.speeds[i]), float(fp.seen_at[i])
        # A motion that may begin before the sighting: only na >= 0 is known.
        j = math.floor((t_start - seen) / fp.dt + half_lo / fp.dt) + 1 if seen <= t_start else 1
        gap = float(excess[j]) if j < len(excess) else 1.0 + 2.0 * half_hi / fp.dt
        lam = v * fp.dt * (gap + 1e-9) + SPACE_TOL
        box = _box(window, k, cx, cy, b + min(v * max(0.0, t_cap - seen), _risk_reach(fp, i, t_cap, table) + lam)
                   + 2 * h)
        if box is None:
            continue
        r_lo, r_hi, c_lo, c_hi = box
        gx, _ = _gaps(c_lo, c_hi, k, cx)
        gy, _ = _gaps(r_lo, r_hi, k, cy)
        x = _distances(disc, gy, gx) - SPACE_TOL - b
        if v > 0:
            # The later of the worst-case arrival, seen + x / v, and the risk arrival at x - lam (whose own
            # worst-case term, (x - lam) / v, is the smaller).
            n = _first_steps(table, eps, (x - lam) * (1.0 / (v * fp.dt)) - _STEP_TOL, upper=False)
            a = np.maximum(x * (1.0 / v), n * fp.dt - fp.dt)
            a += seen
            a[x <= 0] = -np.inf
        else:
            a = np.where(x <= 0, -np.inf, np.inf)
        sl = (slice(r_lo - window.r0, r_hi - window.r0), slice(c_lo - window.c0, c_hi - window.c0))
        np.minimum(out[sl], a - TIME_TOL, out=out[sl])
    return out


def segment_cells(u0: float, w0: float, u1: float, w1: float) -> Iterator[tuple[int, int, float]]:
    """Every grid cell within ``CROSS_TOL`` of the segment ``(u0, w0) -> (u1, w1)``, with when it is left.

    Coordinates in grid units (``u = x k`` columns, ``w = y k`` rows).
    Yields ``(row, col, f)``: ``f`` in ``[0, 1]`` bounds from above the
    fraction of the segment at which it leaves the cell (grown by the
    tolerance). A cell a point ``p0 + f (p1 - p0)`` of the segment falls
    in (``floor`` of its coordinates, computed in floating point) is always
    among them. Cells may repeat.
    """
    tol = CROSS_TOL
    du, dw = u1 - u0, w1 - w0
    if abs(du) >= abs(dw):
        a0, da, b0, db, swap = u0, du, w0, dw, False
    else:
        a0, da, b0, db, swap = w0, dw, u0, du, True
    if da == 0.0:  # a point: the cells around it
        for b in range(math.floor(b0 - tol), math.floor(b0 + tol) + 1):
            for a in range(math.floor(a0 - tol), math.floor(a0 + tol) + 1):
                yield (a, b, 1.0) if swap else (b, a, 1.0)
        return
    a_end = a0 + da
    for a in range(math.floor(min(a0, a_end) - tol), math.floor(max(a0, a_end) + tol) + 1):
        # The part of the segment in this strip of the major axis, grown by the tolerance.
        fa, fb = (a - tol - a0) / da, (a + 1 + tol - a0) / da
        if fa > fb:
            fa, fb = fb, fa
        fa, fb = max(0.0, fa), min(1.0, fb)
        ba, bb = b0 + db * fa, b0 + db * fb
        if ba > bb:
            ba, bb = bb, ba
        for b in range(math.floor(ba - tol), math.floor(bb + tol) + 1):
            if db != 0.0:
                ga, gb = (b - tol - b0) / db, (b + 1 + tol - b0) / db
                f = min(fb, max(ga, gb))
            else:
                f = fb
            yield (a, b, f) if swap else (b, a, f)
