"""Validity in space-time: is a robot at ``(x, y)`` at time ``t`` outside every footprint then?

For planners whose state includes time (OMPL's ``SpaceTimeStateSpace``).
A footprint inflated to time ``t`` contains every position its obstacle can
have at ``t`` (while it keeps its speed bound), so a timed motion that no
footprint covers at its own times cannot meet an obstacle. Worst-case
footprints only grow (a point covered at ``t`` stays covered later), which
is why arriving earlier is never worse (docs/concepts.md, space-time mode).

:class:`TimedValidity` is the exact test (numpy over all obstacles per
call). :meth:`TimedValidity.prepare` gives a :class:`PreparedTimedValidity`
for one planning query: arrival-time rasters of the window the robot can
reach (:mod:`validity.arrival`, built once with numpy) make most answers a
few pure-Python lookups; it falls back to the exact test where they are not
conclusive, and never accepts what the exact test rejects.

Pure numpy; no OMPL. ``ompl_checkreset.planning_spacetime`` wraps these in
OMPL's validity checker and motion validator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from validity.arrival import Window, arrival_bounds, risk_motion_bound, segment_cells
from validity.footprints import Footprints, segment_hit_times

# Risk footprints: motion rasters for half-durations up to this, in powers of two (longer: the exact test).
_RISK_MAX_HALF = 256.0
# Motions are first tested on blocks of this many cells a side (the minimum of the cells' bounds).
_BLOCK = 8


def _block_min(arr: NDArray[np.float64]) -> tuple[memoryview, int, int]:
    """The minimum of ``arr`` over blocks of ``_BLOCK`` x ``_BLOCK`` cells (``-inf`` past its edge), flat."""
    rows, cols = arr.shape
    br, bc = -(-rows // _BLOCK), -(-cols // _BLOCK)
    pad = np.full((br * _BLOCK, bc * _BLOCK), -np.inf)
    pad[:rows, :cols] = arr
    return memoryview(np.ascontiguousarray(pad.reshape(br, _BLOCK, bc, _BLOCK).min(axis=(1, 3))).reshape(-1)), br, bc


@dataclass(frozen=True)
class TimedValidity:
    """Space-time validity against a static raster, time-inflated footprints and an optional arrival raster.

    Attributes:
        footprints: the belief (last sightings and speed bounds).
        static_blocked: bool raster ``[row = y * k, col = x * k]`` of robot
            centres that would touch the static map (already inflated by the
            robot radius and half the sampling step).
        cells_per_unit: ``k``.
        max_speed: the robot's speed bound, cells per time unit.
        resolution: sampling step along a motion for the static raster, cells.
        extra_arrival: ``None`` or a float raster of the layout and shape of
            ``static_blocked``: a state ``(x, y, t)`` is invalid when ``t >=
            extra_arrival[cell]`` (e.g. when unknown obstacles could first
            be there; the caller makes each value hold for every point of
            its cell). A motion is tested on every cell it crosses, at the
            latest time it is in the cell.
        extra_slope: the Lipschitz constant (time units per cell) of the
            arrival function ``extra_arrival`` bounds from below. Accepted
            for callers that sample motions; the cell-by-cell motion test
            above is sound against the raster itself and does not need it.
    """

    footprints: Footprints
    static_blocked: NDArray[np.bool_]
    cells_per_unit: int
    max_speed: float
    resolution: float = 0.25
    extra_arrival: NDArray[np.float64] | None = None
    extra_slope: float = 0.0

    def __post_init__(self) -> None:
        if self.extra_arrival is not None:
            extra = np.asarray(self.extra_arrival, dtype=float)
            if extra.shape != np.shape(self.static_blocked):
                raise ValueError(f"extra_arrival: shape {extra.shape} differs from static_blocked's "
                                 f"{np.shape(self.static_blocked)}")
            object.__setattr__(self, "extra_arrival", extra)
        if not (0.0 <= self.extra_slope < math.inf):
            raise ValueError(f"extra_slope: must be a finite number >= 0, got {self.extra_slope!r}")

    def _static_free(self, pts: NDArray) -> NDArray[np.bool_]:
        k = self.cells_per_unit
        rows, cols = self.static_blocked.shape
        c = np.floor(pts[:, 0] * k).astype(np.int64)
        r = np.floor(pts[:, 1] * k).astype(np.int64)
        inside = (c >= 0) & (r >= 0) & (c <= cols) & (r <= rows)
        c = np.clip(c, 0, cols - 1)
        r = np.clip(r, 0, rows - 1)
        return inside & ~self.static_blocked[r, c]

    def _extra_cell(self, x: float, y: float) -> float:
        """``extra_arrival`` at the cell of ``(x, y)`` (clipped as the static raster is)."""
        rows, cols = self.extra_arrival.shape
        k = self.cells_per_unit
        r = min(max(math.floor(y * k), 0), rows - 1)
        c = min(max(math.floor(x * k), 0), cols - 1)
        return float(self.extra_arrival[r, c])

    def _extra_motion_clear(self, x0: float, y0: float, t0: float, x1: float, y1: float, t1: float) -> bool:
        """No cell the motion crosses is entered at or after its ``extra_arrival`` (cells off the raster: no limit)."""
        extra = self.extra_arrival
        rows, cols = extra.shape
        k = self.cells_per_unit
        dur = t1 - t0
        for r, c, f in segment_cells(x0 * k, y0 * k, x1 * k, y1 * k):
            if 0 <= r < rows and 0 <= c < cols and t0 + f * dur >= extra[r, c]:
                return False
        return True

    def state_valid(self, x: float, y: float, t: float) -> bool:
        """Whether a robot centred at ``(x, y)`` at time ``t`` is clear of the map and every footprint."""
        p = np.array([[x, y]])
        if not self._static_free(p)[0]:
            return False
        if self.extra_arrival is not None and t >= self._extra_cell(x, y):
            return False
        return not self.footprints.covers(p, t)[0]

    def motion_valid(self, x0: float, y0: float, t0: float, x1: float, y1: float, t1: float) -> bool:
        """Whether the straight timed motion is forward in time, within the speed bound and clear.

        Footprints are tested exactly in continuous time; the static raster
        is sampled every ``resolution`` cells (the raster's margin covers
        the gaps between samples); ``extra_arrival`` on every cell crossed.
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
        if self.extra_arrival is not None and not self._extra_motion_clear(x0, y0, t0, x1, y1, t1):
            return False
        if len(self.footprints) == 0:
            return True
        hit, _ = segment_hit_times([x0, y0], [x1, y1], t0, t1, self.footprints)
        return not np.isfinite(hit).any()

    def path_valid(self, points: NDArray, times: NDArray) -> bool:
        """Every motion of a timed polyline is valid (its states too)."""
        return _path_valid(self, points, times)

    def prepare(self, lower: tuple[float, float], upper: tuple[float, float], t_end: float,
                t_start: float = -math.inf) -> PreparedTimedValidity:
        """A fast validator for queries in the box ``lower .. upper`` (cells) from ``t_start`` to ``t_end``.

        The same answers as this one's: where its rasters are not
        conclusive it asks this one. Any query is allowed; outside the box
        or the times its rasters are not conclusive.
        """
        return PreparedTimedValidity(self, lower, upper, t_end, t_start)


def _path_valid(v, points: NDArray, times: NDArray) -> bool:
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    t = np.asarray(times, dtype=float).reshape(-1)
    if not v.state_valid(p[0, 0], p[0, 1], t[0]):
        return False
    return all(v.motion_valid(*p[i], t[i], *p[i + 1], t[i + 1]) for i in range(len(p) - 1))


class PreparedTimedValidity:
    """:class:`TimedValidity` with arrival-time rasters of one planning window (:meth:`TimedValidity.prepare`).

    Per cell of the window (``validity.arrival``): ``low`` (every point of
    the cell is clear of every footprint before it) and ``up`` (covered from
    it on). A state is decided by one lookup unless its time falls between
    the two. A motion is rejected at once when its end is covered (the end
    of a motion is its latest and, as footprints grow, its likeliest
    covered point); it is accepted when every cell it crosses
    (``validity.arrival.segment_cells``) is left before the cell's bound,
    which holds for every point of the cell and so between samples too.
    Otherwise the exact test decides. Static map and ``extra_arrival`` are
    folded into the motion raster (a blocked cell is ``-inf``): crossing a
    blocked cell is not conclusive, as the exact test samples the motion.

    Risk footprints: ``segment_hit_times`` bounds a risk radius on a motion
    by a line that can exceed the true radius, so ``low`` does not bound
    what it reports. The motion test uses ``validity.arrival.risk_motion_bound``
    instead (compared with the motion's end time), one raster per power of
    two of the motion's half-duration, built when first needed.

    Attributes:
        exact: the :class:`TimedValidity` it stands for.
        counts: how queries were decided: ``state_fast``, ``state_exact``,
            ``motion_fast`` (decided by the rasters, including the speed and
            time checks), ``motion_exact``.
    """

    def __init__(self, exact: TimedValidity, lower: tuple[float, float], upper: tuple[float, float],
                 t_end: float, t_start: float = -math.inf):
        self.exact = exact
        self.max_speed = exact.max_speed
        fp = exact.footprints
        k = self._k = int(exact.cells_per_unit)
        static = np.ascontiguousarray(exact.static_blocked, dtype=bool)
        self._rows, self._cols = static.shape
        self._static = memoryview(static.reshape(-1))
        extra = exact.extra_arrival
        self._extra = None if extra is None else memoryview(np.ascontiguousarray(extra).reshape(-1))
        win = self._win = Window.around(lower, upper, k, static.shape)
        self._t_cap = float(t_end) + 1.0
        self._t_start = float(t_start)
        self._risk = fp.risk_eps is not None and len(fp) > 0
        bounds = arrival_bounds(fp, k, win, self._t_cap, t_start)
        # Static map and extra arrival on the window: -inf where blocked.
        sl = (slice(win.r0, win.r0 + win.rows), slice(win.c0, win.c0 + win.cols))
        se = np.where(static[sl], -np.inf, np.inf)
        if extra is not None:
            se = np.minimum(se, exact.extra_arrival[sl])
        # Worst case: the motion raster is the cell's arrival bound (static and extra folded in);
        # risk: only static and extra, the footprints are tested against a risk level.
        motion = se if self._risk else np.minimum(bounds.low, se)
        self._arrays = (bounds.low, bounds.up, motion)  # kept alive under the memoryviews
        self._low = memoryview(np.ascontiguousarray(bounds.low).reshape(-1))
        self._up = memoryview(np.ascontiguousarray(bounds.up).reshape(-1))
        self._motion = memoryview(np.ascontiguousarray(motion).reshape(-1))
        self._motion_blocks, self._br, self._bc = _block_min(motion)
        self._risk_levels: dict[float, tuple[memoryview, memoryview]] = {}
        self.counts = {"state_fast": 0, "state_exact": 0, "motion_fast": 0, "motion_exact": 0}

    def arrival_low(self, window: Window, t_cap: float) -> NDArray[np.float64] | None:
        """The worst-case arrival bound (earliest cover per cell) it holds, when it was prepared for
        exactly ``window`` with the cap ``t_cap``; ``None`` otherwise (compute it then)."""
        return self._arrays[0] if window == self._win and t_cap == self._t_cap else None

    def risk_motion_raster(self, window: Window, t0: float, half_duration: float) -> NDArray[np.float64] | None:
        """Its risk motion raster for motions from ``t0`` of half-duration ``half_duration`` on
        ``window`` (built on first use, shared with its own motion checks); ``None`` when it was
        prepared for another window, or the exact test decides such motions (:meth:`_risk_level`)."""
        if window != self._win or not self._risk:
            return None
        level = self._risk_level(t0, half_duration)
        if level is None:
            return None
        return np.frombuffer(level[0], dtype=np.float64).reshape(window.rows, window.cols)

    def _risk_level(self, t0: float, half_duration: float) -> tuple[memoryview, memoryview] | None:
        """The risk motion raster for a motion from ``t0`` of half-duration ``half_duration``.

        One per power of two ``m`` of the half-duration (for ``(m / 2, m]``),
        built when first needed; ``None`` (the exact test decides) if the
        motion is too long, too short or starts before ``t_start``.
        """
        if not (t0 >= self._t_start and half_duration > 1e-6):
            return None
        m = 1.0
        while m < half_duration:
            m *= 2.0
        if m > _RISK_MAX_HALF:
            return None
        level = self._risk_levels.get(m)
        if level is None:
            arr = risk_motion_bound(self.exact.footprints, self._k, self._win, self._t_cap, self._t_start,
                                    m / 2 if m > 1 else 0.0, m)
            self._arrays += (arr,)
            level = self._risk_levels[m] = (memoryview(arr.reshape(-1)), _block_min(arr)[0])
        return level

    def state_valid(self, x: float, y: float, t: float) -> bool:
        """As :meth:`TimedValidity.state_valid`."""
        k = self._k
        c, r = math.floor(x * k), math.floor(y * k)
        rows, cols = self._rows, self._cols
        if not (0 <= c <= cols and 0 <= r <= rows):
            self.counts["state_fast"] += 1
            return False
        c, r = min(c, cols - 1), min(r, rows - 1)
        g = r * cols + c
        if self._static[g] or (self._extra is not None and t >= self._extra[g]):
            self.counts["state_fast"] += 1
            return False
        win = self._win
        lr, lc = r - win.r0, c - win.c0
        if 0 <= lr < win.rows and 0 <= lc < win.cols:
            i = lr * win.cols + lc
            if t < self._low[i]:
                self.counts["state_fast"] += 1
                return True
            if t >= self._up[i]:
                self.counts["state_fast"] += 1
                return False
        self.counts["state_exact"] += 1
        return not self.exact.footprints.covers(np.array([[x, y]]), t)[0]

    def motion_valid(self, x0: float, y0: float, t0: float, x1: float, y1: float, t1: float) -> bool:
        """As :meth:`TimedValidity.motion_valid`: never true where it is false."""
        counts = self.counts
        dt = t1 - t0
        if not dt > 0 or math.hypot(x1 - x0, y1 - y0) > self.max_speed * dt * (1 + 1e-9) + 1e-12:
            counts["motion_fast"] += 1
            return False
        k = self._k
        rows, cols = self._rows, self._cols
        # The end as the exact test samples it: its static check rejects this point too.
        xe, ye = x0 + (x1 - x0), y0 + (y1 - y0)
        c, r = math.floor(xe * k), math.floor(ye * k)
        if not (0 <= c <= cols and 0 <= r <= rows):
            counts["motion_fast"] += 1
            return False
        c, r = min(c, cols - 1), min(r, rows - 1)
        g = r * cols + c
        if self._static[g] or (self._extra is not None and t1 >= self._extra[g]):
            counts["motion_fast"] += 1
            return False
        win = self._win
        r0, c0, wr, wc = win.r0, win.c0, win.rows, win.cols
        lr, lc = r - r0, c - c0
        if 0 <= lr < wr and 0 <= lc < wc and t1 >= self._up[lr * wc + lc]:
            counts["motion_fast"] += 1
            return False  # the end is covered: the exact test finds it
        level = level_blocks = None
        if self._risk:
            levels = self._risk_level(t0, dt / 2)
            if levels is None:
                counts["motion_exact"] += 1
                return self.exact.motion_valid(x0, y0, t0, x1, y1, t1)
            level, level_blocks = levels
        # Blocks first (window coordinates): one lookup per block crossed, the cells' minimum.
        blocks, br, bc = self._motion_blocks, self._br, self._bc
        for r, c, f in segment_cells((x0 * k - c0) / _BLOCK, (y0 * k - r0) / _BLOCK,
                                     (x1 * k - c0) / _BLOCK, (y1 * k - r0) / _BLOCK):
            if not (0 <= r < br and 0 <= c < bc):
                break
            i = r * bc + c
            if t0 + f * dt >= blocks[i] or (level_blocks is not None and t1 >= level_blocks[i]):
                break
        else:
            counts["motion_fast"] += 1
            return True
        motion = self._motion
        for r, c, f in segment_cells(x0 * k, y0 * k, x1 * k, y1 * k):
            lr, lc = r - r0, c - c0
            if not (0 <= lr < wr and 0 <= lc < wc):
                break
            i = lr * wc + lc
            t = t0 + f * dt
            if t >= motion[i] or (level is not None and t1 >= level[i]):
                # Not conclusive here; but if the motion's point at this time is covered, the exact test
                # finds that cover too.
                f = min(1.0, f)
                pr, pc = math.floor((y0 + f * (y1 - y0)) * k) - r0, math.floor((x0 + f * (x1 - x0)) * k) - c0
                if 0 <= pr < wr and 0 <= pc < wc and t >= self._up[pr * wc + pc]:
                    counts["motion_fast"] += 1
                    return False
                break
        else:
            counts["motion_fast"] += 1
            return True
        counts["motion_exact"] += 1
        return self.exact.motion_valid(x0, y0, t0, x1, y1, t1)

    def path_valid(self, points: NDArray, times: NDArray) -> bool:
        """Every motion of a timed polyline is valid (its states too)."""
        return _path_valid(self, points, times)
