"""SafeInterval: earliest arrival in space-time, as safe-interval path planning over arrival-time rasters.

Safe-interval path planning (SIPP, Phillips and Likhachev 2011) searches
states (cell, safe interval): a cell is safe over intervals of time, and a
move may wait in a cell for the next one to open. Here every footprint only
grows (worst case and risk alike), so each point has an arrival time after
which it stays covered (``validity/arrival.py``) and every cell of the
planning raster has exactly **one** safe interval, from now until the
earliest time a footprint (or the static map, or an ``extra_arrival`` raster
such as never-seen obstacles) can reach any point of it. A (cell, interval)
state is then a cell, and waiting never helps: arriving earlier is never
worse when every interval is open from now on (docs/concepts.md, "Why waiting
and slowing down never save a check here"). SIPP becomes Dijkstra on arrival
time with a deadline per cell. The test suite checks it against a
brute-force time-expanded search that may wait (tests/test_planners_python.py).

The deadline: moving at full speed from cell centre to cell centre, the robot
stays within the 3 x 3 block around the cell it arrives at until it arrives
at the next one, at most ``sqrt 2 / (k v)`` later. So a cell may be reached
at time ``tau`` only if ``tau + sqrt 2 / (k v)`` is before the earliest
arrival bound (``low``, or for risk footprints the motion bound of
``validity.arrival.risk_motion_bound`` too) of every cell of its block.

The search, exact and compiled: Dijkstra over the cells that pass the
deadline at their Euclidean (lower-bound) arrival, with tcod (the
GridSearch's reused pathfinder); every reached cell whose shortest arrival
misses its deadline is unreachable in time by any path (its arrival on the
restricted graph is a lower bound), so it is removed and Dijkstra runs again,
until none is. What remains is the earliest arrival at every cell.

The plan: the cells' centres from the start to the goal's cell (or, when the
goal cannot be reached within the horizon, to the reached cell nearest the
goal: an approximate plan, as the sampling planners give), then timed string
pulling: from each kept vertex, the farthest later one that a straight motion
at full speed reaches validly (the exact validator's ``motion_valid``); times
only move earlier, which footprints that only grow never punish. The plan
handed back is checked motion by motion with the exact validator and cut
before the first motion it refuses.

In (x, y) (the xy bridge or a plain ``SimpleSetup`` over a 2D space) there is
no time: every free cell is safe for ever, and it plans as GridSearch.

Deterministic: no randomness.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import NDArray
from ompl import geometric as og

from ompl_checkreset.planners import grid_search
from ompl_checkreset.planners.common import guarded, status
from validity.arrival import Window, arrival_bounds, risk_motion_bound

# A* rounds (each removing the cells its path reaches too late) before Dijkstra over everything.
_ASTAR_ROUNDS = 8


def deadlines(validity, k: int, window: Window, t0: float, t_end: float) -> NDArray[np.float64]:
    """Per cell of ``window``: a time before which every point of it is clear, for states and for
    motions of a grid move's duration (``-inf`` where the static map blocks it).

    The arrival bounds are the prepared validator's own when it was prepared
    for this window and horizon (``solve_space_time`` prepares it for the
    same box; computing them costs as much as the rest of a replan), else
    computed here.
    """
    exact = validity.exact
    fp = exact.footprints
    t_cap = float(t_end) + 1.0
    v = float(exact.max_speed)
    held = getattr(validity, "arrival_low", None)  # a PreparedTimedValidity's, if prepared for this window
    if len(fp) == 0:
        d = np.full((window.rows, window.cols), t_cap)
    elif held is not None and (low := held(window, t_cap)) is not None:
        d = low
    else:
        d = arrival_bounds(fp, k, window, t_cap, t0).low
    if len(fp) and fp.risk_eps is not None:
        # Grid moves last 1 / (k v) or sqrt 2 / (k v): half-durations from 0.5 / (k v) to 0.71 / (k v).
        half_lo, half_hi = 0.5 / (k * v), math.sqrt(0.5) / (k * v)
        levels = None
        if hasattr(validity, "risk_motion_raster"):
            levels = [validity.risk_motion_raster(window, t0, h) for h in (half_lo, half_hi)]
        if levels is not None and all(lv is not None for lv in levels):
            for arr in levels:
                d = np.minimum(d, arr)
        else:
            d = np.minimum(d, risk_motion_bound(fp, k, window, t_cap, t0, half_lo * (1 - 1e-9),
                                                half_hi * (1 + 1e-9)))
    sl = (slice(window.r0, window.r0 + window.rows), slice(window.c0, window.c0 + window.cols))
    d = np.where(np.asarray(exact.static_blocked)[sl], -np.inf, d)
    if exact.extra_arrival is not None:
        d = np.minimum(d, exact.extra_arrival[sl])
    return d


_cost_to_go: dict = {}  # the last (static raster, k, goal) and its distances: one goal per episode


def static_cost_to_go(static: NDArray[np.bool_], k: int, goal: NDArray) -> NDArray[np.float64]:
    """Per sub-cell of ``static``: the length, cells, of a shortest 8-connected path of free sub-cells
    to the goal's sub-cell (``inf`` where there is none); computed once per raster and goal (libtcod's
    compiled Dijkstra, integer weights 5 and 7 for 1 and sqrt 2: within 1 % of the octile length)."""
    import tcod.path

    key = (id(static), static.shape, int(k), float(goal[0]), float(goal[1]))
    found = _cost_to_go.get("key")
    if found is not None and found[0] == key and found[1] is static:
        return found[2]
    rows, cols = static.shape
    r = min(max(math.floor(goal[1] * k), 0), rows - 1)
    c = min(max(math.floor(goal[0] * k), 0), cols - 1)
    dist = tcod.path.maxarray(static.shape, dtype=np.int32)
    dist[r, c] = 0
    tcod.path.dijkstra2d(dist, (~static).astype(np.int32), 5, 7, out=dist)
    out = np.where(dist == np.iinfo(np.int32).max, np.inf, dist / (5.0 * k))
    _cost_to_go["key"] = (key, static, out)
    return out


def _block_min(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """The minimum over each cell's 3 x 3 block (cells beyond the edge: ``-inf``, never entered)."""
    p = np.pad(a, 1, constant_values=-np.inf)
    m = np.minimum(np.minimum(p[:-2], p[1:-1]), p[2:])
    return np.minimum(np.minimum(m[:, :-2], m[:, 1:-1]), m[:, 2:])


def earliest_arrival(validity, k: int, start: NDArray, t0: float, goal: NDArray, goal_tolerance: float,
                     lower: tuple[float, float], upper: tuple[float, float], t_end: float,
                     stats: dict | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64], bool] | None:
    """The earliest-arrival timed path from ``(start, t0)`` toward ``goal`` (module docstring).

    Args:
        validity: a :class:`validity.spacetime.PreparedTimedValidity` (its
            ``exact`` validator holds the footprints, static raster, ``k`` and speed).
        k: sub-cells per cell of its rasters.
        lower, upper: the box the robot may use, cells.
        t_end: plans end by then.

    Returns ``(points (M, 2), times (M,), exact)``, or ``None`` when the
    start's cell cannot be left. ``exact``: the path ends at the goal.
    """
    v = float(validity.exact.max_speed)
    static = np.asarray(validity.exact.static_blocked)
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    win = Window.around(lower, upper, k, static.shape, pad=1)
    if win.rows == 0 or win.cols == 0:
        return None
    move = math.sqrt(2.0) / (k * v)  # the longest grid move, time
    dl = _block_min(deadlines(validity, k, win, t0, t_end))
    dl = np.minimum(dl, t_end + move)  # every arrival by t_end
    rows, cols = win.rows, win.cols
    # Cell centres (window coordinates), and the start's and goal's cells.
    cu = (np.arange(cols) + win.c0 + 0.5) / k
    cw = (np.arange(rows) + win.r0 + 0.5) / k
    s_rc = (math.floor(start[1] * k) - win.r0, math.floor(start[0] * k) - win.c0)
    if not (0 <= s_rc[0] < rows and 0 <= s_rc[1] < cols):
        return None
    lead = math.hypot(cu[s_rc[1]] - start[0], cw[s_rc[0]] - start[1]) / v  # start -> its cell's centre
    # Lower bound on the arrival at every cell: the octile distance from the start's cell (no grid
    # path is shorter), at full speed. Cells it already makes late are never entered.
    dr = np.abs(np.arange(rows) - s_rc[0])[:, None]
    dc = np.abs(np.arange(cols) - s_rc[1])[None, :]
    octile = (np.maximum(dr, dc) + (math.sqrt(2.0) - 1.0) * np.minimum(dr, dc)) / k
    allowed = t0 + lead + octile / v + move < dl
    allowed[s_rc] = True
    t_start = time.perf_counter()
    p, q = grid_search._weights(4 * (rows + cols))
    g_rc = (math.floor(goal[1] * k) - win.r0, math.floor(goal[0] * k) - win.c0)
    gap = np.hypot(cu[None, :] - goal[0], cw[:, None] - goal[1])
    if static.any():
        # Among a map's walls the cell nearest the goal in a straight line can be a dead end behind
        # a wall: an approximate plan heads for the cell nearest it around the walls instead.
        around = static_cost_to_go(static, k, goal)[win.r0:win.r0 + rows, win.c0:win.c0 + cols]
        gap = np.where(np.isfinite(around), around, gap + around.shape[0] + around.shape[1] + static.size)
    if 0 <= g_rc[0] < rows and 0 <= g_rc[1] < cols:
        gap[g_rc] = -1.0  # the goal's own cell first
    # Cells joined to no allowed 4-neighbour are dead ends for a target (no corner cutting isolates them).
    nb = np.zeros_like(allowed)
    nb[1:] |= allowed[:-1]
    nb[:-1] |= allowed[1:]
    nb[:, 1:] |= allowed[:, :-1]
    nb[:, :-1] |= allowed[:, 1:]
    allowed &= nb | (gap < 0)
    allowed[s_rc] = True
    # Lazy A* (GridSearch's, within a relative 1e-4 of the shortest path) toward the goal's cell, or
    # when it is not allowed toward the allowed cell nearest the goal:
    # - a path whose every cell is on time is the plan (toward the goal: the earliest arrival; every
    #   arrival on the restricted graph is a lower bound, so a feasible shortest path is the earliest);
    # - toward the goal, the path's late cells are unreachable in time: removed, and A* runs again;
    # - toward another cell (the goal is beyond reach: an approximate plan), the path up to its first
    #   late cell is the plan;
    # - an A* that finds no path has run Dijkstra over all it reached: the plan goes to the reached
    #   cell nearest the goal whose whole path is on time.
    search = grid_search._search((rows, cols), p, q, True)
    rounds = 0
    cells = None
    while cells is None:
        rounds += 1
        at_goal = bool(allowed[g_rc]) if 0 <= g_rc[0] < rows and 0 <= g_rc[1] < cols else False
        if at_goal:
            target = g_rc
        else:
            i = int(np.argmin(np.where(allowed, gap, np.inf)))
            target = (i // cols, i % cols)
        found, _ = search.run(allowed, s_rc, target)
        if found is not None:
            steps = np.abs(np.diff(found, axis=0)).sum(axis=1)
            length = np.concatenate([[0.0], np.cumsum(np.where(steps == 2, math.sqrt(2.0), 1.0))]) / k
            late = t0 + lead + length / v + move >= dl[found[:, 0], found[:, 1]]
            late[0] = False
            if not late.any():
                cells = found
            elif at_goal and rounds < _ASTAR_ROUNDS:
                allowed[found[late, 0], found[late, 1]] = False
            else:
                cells = found[: int(np.argmax(late))]
                target = tuple(cells[-1])
            continue
        dist = search.distances(None, s_rc)  # A* ran out of cells: the exact cost of all it reached
        reached = dist >= 0
        tau = t0 + lead + dist / (q * k * v)
        ok = reached & (tau + move < dl)
        ok[s_rc] = True
        ok = _path_ok(ok, search.pf.traversal, s_rc)
        far = np.where(ok, gap, np.inf)
        best = np.flatnonzero(far.ravel() == far.min())
        i = int(best[np.argmin(tau.ravel()[best])])
        target = (i // cols, i % cols)
        cells = search.path_from(target)
    if stats is not None:
        stats.update(rounds=rounds, search_s=time.perf_counter() - t_start)
    g_rc = target if gap[target] < 0 else None
    exact = g_rc is not None
    if stats is not None:
        stats.update(rounds=rounds, search_s=time.perf_counter() - t_start)
    pts = np.column_stack([cu[cells[:, 1]], cw[cells[:, 0]]])
    pts = np.vstack([start, pts] + ([goal] if exact else []))
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.any(np.diff(pts, axis=0) != 0, axis=1)
    pts = pts[keep]
    if len(pts) < 2:
        return None
    # The exact validator for the shortcuts: the prepared one would build a risk raster per power of
    # two of their durations (tens of ms each); it falls back to the exact test for them anyway.
    pts, times, checked = _timed_pull(pts, t0, v, validity.exact.motion_valid)
    n = _valid_prefix(pts, times, checked, validity.exact.motion_valid)
    if n < len(pts):
        exact = False
        pts, times = pts[:n], times[:n]
    if len(pts) < 2:
        return None
    return pts, times, exact and bool(math.dist(pts[-1], goal) <= goal_tolerance + 1e-9)


def _path_ok(ok: NDArray[np.bool_], traversal: NDArray, root: tuple[int, int]) -> NDArray[np.bool_]:
    """Cells whose whole path back to ``root`` along ``traversal`` (each cell's predecessor, as tcod
    leaves it) is ``ok``: by pointer doubling, about log2(path length) vectorised passes."""
    rows, cols = ok.shape
    flat = ok.ravel().copy()
    parent = (traversal[..., 0].astype(np.int64) * cols + traversal[..., 1]).ravel()
    parent[~flat] = np.flatnonzero(~flat)  # stale entries of cells not ok: never followed
    parent[root[0] * cols + root[1]] = root[0] * cols + root[1]
    for _ in range(64):
        nxt = parent[parent]
        flat &= flat[parent]
        if np.array_equal(nxt, parent):
            break
        parent = nxt
    return flat.reshape(rows, cols)


def _timed_pull(pts: NDArray, t0: float, v: float, motion_valid) -> tuple[NDArray, NDArray, list[bool]]:
    """String pulling at full speed: from each kept vertex (at its time) to the farthest later vertex a
    straight motion reaches validly (galloping, then bisection); the next vertex when none is (that
    motion untested: the exact check afterwards cuts the plan there if it is refused). Also returns,
    per kept motion, whether ``motion_valid`` accepted it."""
    n = len(pts)
    keep, times, checked = [0], [float(t0)], []
    i = 0
    tested: set[int] = set()

    def ok(a: int, j: int) -> bool:
        t1 = times[-1] + math.dist(pts[a], pts[j]) / v
        good = motion_valid(pts[a][0], pts[a][1], times[-1], pts[j][0], pts[j][1], t1)
        if good:
            tested.add(j)
        return good

    while i < n - 1:
        lo, step = i + 1, 1
        while lo + step < n and ok(i, lo + step):
            lo += step
            step *= 2
        hi = min(lo + step, n)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if ok(i, mid):
                lo = mid
            else:
                hi = mid
        checked.append(lo in tested)
        times.append(times[-1] + math.dist(pts[i], pts[lo]) / v)
        keep.append(lo)
        tested.clear()
        i = lo
    return pts[keep], np.asarray(times), checked


def _valid_prefix(pts: NDArray, times: NDArray, checked: list[bool], motion_valid) -> int:
    """How many leading vertices form valid motions (at least 1); motions already ``checked`` are not
    tested again."""
    for i in range(len(pts) - 1):
        if checked[i]:
            continue
        if not motion_valid(pts[i][0], pts[i][1], times[i], pts[i + 1][0], pts[i + 1][1], times[i + 1]):
            return i + 1
    return len(pts)


class SafeInterval(grid_search.GridSearch):
    """Safe-interval planning as an OMPL planner (module docstring).

    Built with :meth:`space_time` by the space-time bridge (a
    ``SpaceTimeStateSpace``; the problem and prepared validator at hand), it
    plans earliest arrivals. Built with a raster (the xy bridge) or with
    nothing (a plain ``SimpleSetup`` over a 2D ``RealVectorStateSpace``) it
    is :class:`~ompl_checkreset.planners.grid_search.GridSearch` by another name.
    """

    def __init__(self, si, blocked: NDArray[np.bool_] | None = None, cells_per_unit: float = 2, *,
                 margin: int = 0, name: str = "SafeInterval"):
        super().__init__(si, blocked, cells_per_unit, margin=margin, name=name)
        self._problem = None
        self._validity = None

    @classmethod
    def space_time(cls, si, problem, validity) -> SafeInterval:
        """For the space-time bridge: ``problem`` a ``SpaceTimeProblem``, ``validity`` its prepared validator."""
        planner = cls(si, np.zeros((1, 1), dtype=bool))
        planner._problem = problem
        planner._validity = validity
        return planner

    @guarded
    def solve(self, ptc):
        if self._problem is None:
            return super().solve(ptc)
        pr = self._problem
        stats: dict = {}
        t = time.perf_counter()
        k = int(pr.validity.cells_per_unit)
        reach = float(pr.validity.max_speed) * pr.horizon
        lo = tuple(float(max(pr.lower[i], pr.start[i] - reach)) for i in range(2))
        hi = tuple(float(min(pr.upper[i], pr.start[i] + reach)) for i in range(2))
        out = earliest_arrival(self._validity, k, pr.start, float(pr.t0), pr.goal, pr.goal_tolerance, lo, hi,
                               float(pr.t0 + pr.horizon), stats)
        stats["time_s"] = time.perf_counter() - t
        self.last_stats = stats
        if out is None:
            return status("TIMEOUT")
        pts, times, exact = out
        si = self.getSpaceInformation()
        path = og.PathGeometric(si)
        for (x, y), tt in zip(pts, times, strict=True):
            s = si.allocState()
            s[0][0], s[0][1] = float(x), float(y)
            s[1].position = float(tt)
            path.append(s)
        pdef = self.getProblemDefinition()
        if exact:
            pdef.addSolutionPath(path)
            return status("EXACT_SOLUTION")
        pdef.addSolutionPath(path, True, float(math.dist(pts[-1], pr.goal)), self.getName())
        return status("APPROXIMATE_SOLUTION")
