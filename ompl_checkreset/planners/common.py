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

No project imports beyond OMPL and numpy: the planners run with OMPL alone.
"""

from __future__ import annotations

import functools
import logging
import math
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

    def __init__(self, blocked: NDArray[np.bool_]):
        self.blocked = np.asarray(blocked, dtype=bool)
        self.rows, self.cols = self.blocked.shape

    def clear(self, u0: float, w0: float, u1: float, w1: float) -> bool:
        """Whether every raster cell whose closed square the segment touches is free."""
        t = _TOUCH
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


def polyline_length(points: Sequence[Sequence[float]] | NDArray) -> float:
    p = np.asarray(points, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
