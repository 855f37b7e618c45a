"""What the Python planners share: the query from OMPL, the solution back to it, exact raster tests.

* :func:`query_endpoints`: the start and goal of a planner's problem
  definition, read through ``ob.PlannerInputStates`` (``pdef.getStartState``
  double-frees its state when the setup dies, in ompl 2.0.1).
* :func:`set_solution`: a polyline as the problem definition's solution path.
* :func:`guarded`: an exception escaping a Python planner's ``solve``
  segfaults the process (docs/ompl-notes.md), so every ``solve`` here runs
  inside it: the exception is logged and OMPL gets ``PlannerStatus.CRASH``.
* :class:`RasterLine`: an exact test of a straight segment against a boolean
  raster (every sub-cell whose closed square the segment touches must be
  free), vectorised over the columns it crosses (one gather of their cells).
  A motion it accepts is accepted by OMPL's sampled check at any resolution
  against the same raster (:func:`validity.ompl_adapter.raster_validity_fn`
  looks up the sub-cell each sample falls in, one the segment touches).
* :func:`sample_validity_raster`: for a plain ``SimpleSetup`` (no raster
  given), the raster of the validity checker at cell centres.
* :class:`RasterPlanner`: the base of the planners that search a raster:
  the query, the raster (given, or sampled on the first solve), the state
  space's bounds as a box in grid units (:func:`grid_box`; the grid
  searches leave out the sub-cells centred outside it,
  :func:`centres_outside`, and :class:`RasterLine` refuses segments that
  leave it), and the final check of a path planned on a sampled raster.

No project imports beyond OMPL and numpy: the planners run with OMPL alone.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og

log = logging.getLogger(__name__)

_TOUCH = 1e-9  # a segment within this of a cell's closed square touches it (grid units)


def guarded(solve: Callable) -> Callable:
    """Wrap a planner's ``solve(self, ptc)``: an exception becomes ``PlannerStatus.CRASH`` (logged)."""

    @functools.wraps(solve)
    def wrapper(self, ptc):
        try:
            return solve(self, ptc)
        except Exception:  # noqa: BLE001 (anything escaping would segfault the process)
            log.exception("%s.solve raised; reported to OMPL as CRASH", type(self).__name__)
            return ob.PlannerStatus(ob.PlannerStatus.CRASH)

    return wrapper


def status(name: str) -> ob.PlannerStatus:
    """``ob.PlannerStatus`` by its enum name (``"EXACT_SOLUTION"``, ``"TIMEOUT"``, ...)."""
    return ob.PlannerStatus(getattr(ob.PlannerStatus, name))


def query_endpoints(planner: ob.Planner, ptc, dims: int = 2) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The first start and the first goal state of ``planner``'s problem, as float arrays of ``dims``
    coordinates (a sampleable goal is sampled once); ``None`` if either is missing. Floats are copied
    out at once: OMPL owns the states."""
    pis = ob.PlannerInputStates(planner)
    s = pis.nextStart()
    if s is None:
        return None
    start = np.array([s[i] for i in range(dims)], dtype=float)
    goal_obj = planner.getProblemDefinition().getGoal()
    g = goal_obj.getState() if hasattr(goal_obj, "getState") else pis.nextGoal(ptc)
    if g is None:
        return None
    goal = np.array([g[i] for i in range(dims)], dtype=float)
    return start, goal


def set_solution(planner: ob.Planner, points: NDArray, approximate: bool = False,
                 difference: float = 0.0) -> ob.PlannerStatus:
    """Hand the polyline ``points`` ((M, d) rows of the state's first d coordinates) to OMPL as the
    solution path; the status to return from ``solve``."""
    si = planner.getSpaceInformation()
    path = og.PathGeometric(si)
    for p in np.asarray(points, dtype=float):
        s = si.allocState()
        for i, v in enumerate(p):
            s[i] = float(v)
        path.append(s)
    pdef = planner.getProblemDefinition()
    if approximate:
        pdef.addSolutionPath(path, True, float(difference), planner.getName())
        return status("APPROXIMATE_SOLUTION")
    pdef.addSolutionPath(path)
    return status("EXACT_SOLUTION")


def space_bounds(si) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(low, high) of a 2D ``RealVectorStateSpace``'s bounds."""
    b = si.getStateSpace().getBounds()
    return np.array([b.low[0], b.low[1]], dtype=float), np.array([b.high[0], b.high[1]], dtype=float)


def grid_box(k: float, origin: NDArray, low: NDArray, high: NDArray) -> tuple[float, float, float, float]:
    """The box ``low .. high`` (cells) in a raster's grid units (``k`` sub-cells per cell from ``origin``)."""
    o = np.asarray(origin, dtype=float)
    return ((low[0] - o[0]) * k, (low[1] - o[1]) * k, (high[0] - o[0]) * k, (high[1] - o[1]) * k)


def centres_outside(shape: tuple[int, int], box: tuple[float, float, float, float]) -> NDArray[np.bool_]:
    """The sub-cells whose centre lies outside ``box`` (grid units). A raster that covers the whole
    world lets a grid path through such cells take the robot's disc past the world's edge; a path
    of centres inside the box, with ends inside, stays inside (the box is convex)."""
    rows, cols = shape
    ul, wl, uh, wh = box
    c = np.arange(cols) + 0.5
    r = np.arange(rows) + 0.5
    return ((r < wl) | (r > wh))[:, None] | ((c < ul) | (c > uh))[None, :]


def sample_validity_raster(si, resolution: float) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """The validity checker at the centres of a grid of ``resolution`` over the space's bounds.

    Returns ``(blocked, origin)``: ``blocked[r, c]`` is whether the state at
    ``origin + ((c + 0.5), (r + 0.5)) * resolution`` is invalid. One Python
    call per cell (about 1 us each): a 500 x 500 grid takes a fraction of a second.
    """
    low, high = space_bounds(si)
    cols = max(1, math.ceil((high[0] - low[0]) / resolution - 1e-9))
    rows = max(1, math.ceil((high[1] - low[1]) / resolution - 1e-9))
    s = si.allocState()
    blocked = np.empty((rows, cols), dtype=bool)
    xs = low[0] + (np.arange(cols) + 0.5) * resolution
    for r in range(rows):
        s[1] = float(low[1] + (r + 0.5) * resolution)
        row = blocked[r]
        for c in range(cols):
            s[0] = float(xs[c])
            row[c] = not si.isValid(s)
    return blocked, low


class RasterLine:
    """Exact straight-segment tests against a boolean raster (module docstring).

    Coordinates are grid units: ``u`` columns, ``w`` rows (a point ``(x, y)``
    in cells is ``(x k, y k)`` for ``k`` sub-cells per cell). Cells off the
    raster count as blocked.
    """

    def __init__(self, blocked: NDArray[np.bool_], box: tuple[float, float, float, float] | None = None):
        self.blocked = np.asarray(blocked, dtype=bool)
        self.rows, self.cols = self.blocked.shape
        self.box = box  # (u_lo, w_lo, u_hi, w_hi): both ends must lie in it (then all of a segment does)

    def clear(self, u0: float, w0: float, u1: float, w1: float) -> bool:
        """Whether the segment's ends are in the box and every raster cell whose closed square it
        touches is free."""
        t = _TOUCH
        if self.box is not None:
            ul, wl, uh, wh = self.box
            if not (ul - t <= min(u0, u1) and max(u0, u1) <= uh + t and wl - t <= min(w0, w1)
                    and max(w0, w1) <= wh + t):
                return False
        ua, ub = (u0, u1) if u0 <= u1 else (u1, u0)
        c_lo, c_hi = math.ceil(ua - t) - 1, math.floor(ub + t)
        if ua - t < 0 or ub + t > self.cols:
            # Touching beyond the raster's edge: only points exactly on the edge are allowed (the
            # validity function assigns the far edge to the last sub-cells).
            if ua < 0 or ub > self.cols:
                return False
            c_lo, c_hi = max(c_lo, 0), min(c_hi, self.cols - 1)
        cols = np.arange(c_lo, c_hi + 1)
        du = u1 - u0
        if du == 0.0:
            wa = np.full(len(cols), min(w0, w1))
            wb = np.full(len(cols), max(w0, w1))
        else:
            xa = np.maximum(cols - t, ua)
            xb = np.minimum(cols + 1 + t, ub)
            dw = (w1 - w0) / du
            ya, yb = w0 + (xa - u0) * dw, w0 + (xb - u0) * dw
            wa, wb = np.minimum(ya, yb), np.maximum(ya, yb)
        if wa.min() < 0 or wb.max() > self.rows:
            return False
        r_lo = np.maximum(np.ceil(wa - t).astype(np.int64) - 1, 0)
        r_hi = np.minimum(np.floor(wb + t).astype(np.int64), self.rows - 1)
        # Every (row, column) of those ranges, gathered at once.
        n = r_hi - r_lo + 1
        total = int(n.sum())
        starts = np.cumsum(n) - n
        rr = np.arange(total) - np.repeat(starts - r_lo, n)
        return not self.blocked[rr, np.repeat(cols, n)].any()


def string_pull(points: NDArray, clear: Callable[[NDArray, NDArray], bool]) -> NDArray[np.float64]:
    """Greedy line-of-sight shortening: from each kept vertex, jump to the farthest later vertex it sees.

    ``clear(p, q)`` tests a straight motion; consecutive input vertices must
    pass it. The farthest visible vertex is found by galloping (1, 2, 4, ...
    ahead) then bisection, so a few dozen tests per kept vertex. The result
    is a subsequence of ``points`` with the same ends, never longer (each
    dropped run is replaced by a straight segment: the triangle inequality).
    """
    pts = np.asarray(points, dtype=float)
    n = len(pts)
    if n <= 2:
        return pts.copy()
    keep = [0]
    i = 0
    while i < n - 1:
        lo, step = i + 1, 1
        while lo + step < n and clear(pts[i], pts[lo + step]):
            lo += step
            step *= 2
        hi = min(lo + step, n)  # not visible (or past the end)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if clear(pts[i], pts[mid]):
                lo = mid
            else:
                hi = mid
        keep.append(lo)
        i = lo
    return pts[keep]


def drop_repeats(points: NDArray) -> NDArray[np.float64]:
    """``points`` without a vertex equal to the one before it (the last kept), and at least two
    vertices (a single point twice): a path's ends attached at their cells' centres repeat them."""
    pts = np.asarray(points, dtype=float)
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(np.diff(pts, axis=0) != 0, axis=1)
    keep[-1] = True
    pts = pts[keep]
    return np.vstack([pts, pts]) if len(pts) == 1 else pts


def polyline_length(points: Sequence[Sequence[float]] | NDArray) -> float:
    p = np.asarray(points, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


def motions_ok(si, path: NDArray) -> bool:
    """Whether OMPL's own motion check accepts every segment of ``path`` ((M, 2), cells)."""
    # States from allocState belong to their Python objects (freeState too would free them twice).
    a, b = si.allocState(), si.allocState()
    for p, q in zip(path[:-1], path[1:], strict=True):
        a[0], a[1] = float(p[0]), float(p[1])
        b[0], b[1] = float(q[0]), float(q[1])
        if not si.checkMotion(a, b):
            return False
    return True


class RasterPlanner(ob.Planner):
    """An OMPL planner that searches a boolean raster of forbidden states (``[row = y k, col = x k]``).

    Args:
        si: the space information (a 2D ``RealVectorStateSpace``).
        blocked: the raster, cells from the origin 0 (e.g. the bridge's
            planning raster); ``None``: sampled from the validity checker at
            sub-cell centres (``1 / k`` apart from the bounds' low corner) on
            the first solve.
        cells_per_unit: ``k``.

    Subclasses implement ``plan(blocked, k, start, goal, origin, box, stats)`` ->
    an (M, 2) path in cells or ``None``; ``solve`` does the rest. With a
    sampled raster sub-cells are only known at their centres, so every
    motion of the path is also checked with ``si.checkMotion`` and the solve
    fails if one is refused (use a finer ``k`` then). With a given raster the
    exact segment test is the validity checker's own rule. ``last_stats``
    holds the last solve's figures (``time_s`` and the subclass's own); with
    ``partial`` set there the path ends short of the goal and is handed to
    OMPL as an approximate solution.
    """

    def __init__(self, si, blocked: NDArray[np.bool_] | None, cells_per_unit: float, name: str):
        super().__init__(si, name)
        self._si = si
        self._blocked = None if blocked is None else np.asarray(blocked, dtype=bool)
        self._origin = None if blocked is not None else space_bounds(si)[0]
        self._k = float(cells_per_unit)
        self._sampled = blocked is None
        self.last_stats: dict = {}

    def raster(self) -> tuple[NDArray[np.bool_], NDArray[np.float64], tuple[float, float, float, float]]:
        """The raster, its origin and the space's bounds in its grid units, built on first use."""
        if self._blocked is None:
            self._blocked, self._origin = sample_validity_raster(self._si, 1.0 / self._k)
        origin = np.zeros(2) if self._origin is None else np.asarray(self._origin, dtype=float)
        return self._blocked, origin, grid_box(self._k, origin, *space_bounds(self._si))

    def plan(self, blocked: NDArray[np.bool_], k: float, start: NDArray, goal: NDArray, origin: NDArray,
             box: tuple[float, float, float, float], stats: dict) -> NDArray[np.float64] | None:
        raise NotImplementedError

    @guarded
    def solve(self, ptc):
        t0 = time.perf_counter()
        ends = query_endpoints(self, ptc)
        if ends is None:
            return status("INVALID_START")
        start, goal = ends
        blocked, origin, box = self.raster()
        stats: dict = {}
        path = self.plan(blocked, self._k, start, goal, origin, box, stats)
        stats["time_s"] = time.perf_counter() - t0
        self.last_stats = stats
        if path is None:
            return status("TIMEOUT") if ptc() else status("ABORT")
        if self._sampled and not motions_ok(self._si, path):
            return status("ABORT")
        if stats.get("partial"):  # a horizon plan, toward the goal (grid_search's fast path)
            return set_solution(self, path, approximate=True, difference=float(np.hypot(*(path[-1] - goal))))
        return set_solution(self, path)

    def clear(self) -> None:
        super().clear()
