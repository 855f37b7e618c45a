"""GridSearch: the source paper's Dijkstra, as A* over the planning raster, then any-angle shortening.

The graph: every free sub-cell of the raster, 8-connected, a diagonal move
only where both orthogonal neighbours are free (no corner cutting), moves of
length 1 and sqrt 2 (in sub-cells). A* with the octile heuristic finds a
shortest path on it; line-of-sight string pulling (:func:`common.string_pull`
with the exact segment test :class:`common.RasterLine`) then drops every
vertex it can, so the path may be shorter than the octile optimum (it is
never longer).

The search is python-tcod's ``tcod.path.Pathfinder`` (libtcod's A*, C) over a
``CustomGraph``: the cost array is the free mask, the diagonal edges carry
the corner-cutting condition. It was measured against
``scipy.sparse.csgraph.dijkstra`` (a cached static graph, edges masked per
replan) and ``skimage.graph.MCP_Geometric`` (Dijkstra, no heuristic) on the
replans of two ``paper`` episodes (1000 x 1000 rasters): per search p50
2.6 s and 3.3 s against 21 ms for tcod, on a loaded machine
(``benchmarks/planners_python.py --candidates``, docs/planners.md).

Exact lengths with integer weights: tcod's costs are int32, so moves weigh
``Q`` (straight) and ``P`` (diagonal) with ``P / Q`` a continued-fraction
convergent of sqrt 2 (19601 / 13860 unless the raster is huge). Two move
counts ``a + b sqrt 2`` and ``a' + b' sqrt 2`` then compare as their weights
do for paths of fewer than about ``1 / sqrt(6 |sqrt 2 - P / Q|)`` moves (9 500
for 19601 / 13860).

Speed (a few ms per solve on a 1000 x 1000 raster, docs/planners.md): the
tcod graph and pathfinder are kept between solves on rasters of one shape
(allocating them costs 10 to 20 ms at that size), and A* breaks ties toward
the goal (the heuristic weighs one unit more per move): among the many equally
short 8-connected paths of open space plain A* expands them all, 5 to 10
times the nodes. That heuristic overestimates by at most one unit per move,
so the grid path is within a relative ``1 / Q`` (7.2e-5) of the shortest;
``grid_path(..., exact=True)`` searches with the exact heuristic.

Clearance: with ``margin = m`` the search and the shortening first run on
the raster grown by ``m`` sub-cells (a square; left as it is within ``m + 1``
of the start and the goal), and on the raster itself if that finds no path or
one more than :data:`MAX_CLEARANCE_DETOUR` times as long as the raster's own
(a corridor the growth closes). The bridge's factory asks for one cell
(:data:`MARGIN_CELLS`).

Deterministic: no randomness at all (the seed OMPL is given is not used).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.planners.common import (
    RasterLine,
    RasterPlanner,
    drop_repeats,
    string_pull,
)

# Continued-fraction convergents P / Q of sqrt 2, best first (diagonal, straight weights).
_CONVERGENTS = ((19601, 13860), (8119, 5741), (3363, 2378), (1393, 985), (577, 408), (239, 169), (99, 70))
_INT32_MAX = 2**31 - 1
# Clearance the bridge's GridSearch keeps from blocked sub-cells where it can, cells. A shortest path
# touches the footprints it passes, so the first growth of any of them conflicts with it and costs a
# check; one cell of room cut the checks on `dense` from 33.5 to 18.5 (median of 8 seeds; RRTConnect
# 27.5) for 1.019 instead of 1.025 path over straight line (docs/planners.md).
MARGIN_CELLS = 1.0
# The clearance is given up when the path keeping it is more than this much longer than the raster's own
# shortest path (a corridor 2 to 4 cells wide that the grown raster closes: the detour through another one
# was 1.2 times the Moving AI optimum at p90). On the open presets their ratio stays below it.
MAX_CLEARANCE_DETOUR = 1.10


def _weights(moves: int) -> tuple[int, int]:
    """The best (P, Q) whose costs and A* priorities stay below int32's maximum for paths of up to
    ``moves`` moves."""
    for p, q in _CONVERGENTS:
        if 2 * (moves + 2) * (p + 1) < _INT32_MAX:
            return p, q
    return _CONVERGENTS[-1]


def octile(dr: NDArray | int, dc: NDArray | int, p: int, q: int) -> NDArray | int:
    """Integer octile distance with diagonal weight ``p`` and straight weight ``q``."""
    dr, dc = np.abs(dr), np.abs(dc)
    lo = np.minimum(dr, dc)
    return p * lo + q * (np.maximum(dr, dc) - lo)


class _Search:
    """One tcod graph and pathfinder for rasters of one shape, reused across solves.

    tcod's ``CustomGraph`` holds the cost and condition arrays it is given by
    reference, so a new raster is copied into them in place; the pathfinder's
    distance array is reset through its public ``distance`` and
    ``rebuild_frontier``, and only the root's traversal entry needs resetting
    (every other entry the path reads back is written by the search). That
    saves the 10 to 20 ms of allocating them at 1000 x 1000.
    """

    def __init__(self, shape: tuple[int, int], p: int, q: int, tie_break: bool):
        import tcod.path

        rows, cols = shape
        self.shape, self.p, self.q, self.tie_break = shape, p, q, tie_break
        self.cost = np.zeros(shape, dtype=np.int8)
        self.cond = {}
        graph = tcod.path.CustomGraph(shape)
        for d in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            graph.add_edge(d, q, cost=self.cost)
        for dy in (-1, 1):
            for dx in (-1, 1):
                cond = self.cond[dy, dx] = np.zeros(shape, dtype=np.int8)
                graph.add_edge((dy, dx), p, cost=self.cost, condition=cond)
        # Tie-breaking: one unit more per move than the true octile cost, so that among the many
        # equally short 8-connected paths A* goes straight on instead of expanding them all. The
        # heuristic then overestimates by at most one unit per remaining move: the path found is
        # within a relative 1 / q of the shortest (7.2e-5 for q = 13860).
        graph.set_heuristic(cardinal=q + tie_break, diagonal=p + tie_break)
        self.graph = graph
        self.pf = _pathfinder(graph)
        self._max = np.iinfo(self.pf.distance.dtype).max

    def _reset(self, free: NDArray[np.bool_], s: tuple[int, int]) -> None:
        rows, cols = self.shape
        np.copyto(self.cost, free, casting="unsafe")
        for (dy, dx), cond in self.cond.items():
            # Source (r, c) -> (r + dy, c + dx) needs (r + dy, c) and (r, c + dx) free.
            sy = slice(max(0, -dy), rows - max(0, dy))
            sx = slice(max(0, -dx), cols - max(0, dx))
            ny = slice(max(0, dy), rows + min(0, dy))
            nx = slice(max(0, dx), cols + min(0, dx))
            out = cond.view(bool)
            np.logical_and(free[ny, sx], free[sy, nx], out=out[sy, sx])
        pf = self.pf
        pf.distance[...] = self._max
        pf.distance[s] = 0
        pf.traversal[s] = s
        pf.rebuild_frontier()

    def run(self, free: NDArray[np.bool_], s: tuple[int, int], g: tuple[int, int]
            ) -> tuple[NDArray[np.int64] | None, int]:
        """A* from ``s`` to ``g`` over the free cells: ((M, 2) cells from s to g, cost) or (None, -1)."""
        self._reset(free, s)
        pf = self.pf
        path = pf.path_to(g)
        reached = int(pf.distance[g])
        if reached == self._max or len(path) == 0 or tuple(path[-1]) != tuple(g) or tuple(path[0]) != tuple(s):
            return None, -1
        return np.asarray(path, dtype=np.int64), reached

    def distances(self, free: NDArray[np.bool_] | None, s: tuple[int, int]) -> NDArray[np.int64]:
        """Dijkstra from ``s`` over every free cell: costs (``-1`` where unreachable). With ``free`` None:
        the distances of the last search, which must have exhausted its frontier (an A* that found
        no path, or a Dijkstra): then every reachable cell carries its exact cost."""
        if free is not None:
            self._reset(free, s)
            self.pf.resolve(None)
        d = self.pf.distance.astype(np.int64)
        d[d == self._max] = -1
        return d

    def path_from(self, target: tuple[int, int]) -> NDArray[np.int64]:
        """After :meth:`distances`: the cells from the root to ``target``."""
        return np.asarray(self.pf.path_to(target), dtype=np.int64)


def _lean_world_array(shape: tuple[int, ...], dtype=np.int32) -> NDArray:
    """tcod's ``_world_array`` (an array where ``ij == arr[ij]``) filled in place: tcod's stacks a meshgrid
    and copies its transpose, twice the final size at once (1 GB more at the peak for an 8192 x 8192 raster)."""
    out = np.empty((*shape, len(shape)), dtype=dtype)
    for axis, n in enumerate(shape):
        view = [1] * len(shape)
        view[axis] = n
        out[..., axis] = np.arange(n, dtype=dtype).reshape(view)
    return out


def _pathfinder(graph):
    """``tcod.path.Pathfinder(graph)``, its traversal array built by :func:`_lean_world_array` (the same
    values) when this tcod builds it with ``tcod.path._world_array``."""
    import tcod.path

    original = getattr(tcod.path, "_world_array", None)
    if original is None:
        return tcod.path.Pathfinder(graph)
    tcod.path._world_array = _lean_world_array
    try:
        return tcod.path.Pathfinder(graph)
    finally:
        tcod.path._world_array = original


_searches: dict[tuple, _Search] = {}


def _search(shape: tuple[int, int], p: int, q: int, tie_break: bool) -> _Search:
    key = (shape, p, q, tie_break)
    found = _searches.get(key)
    if found is None:
        _searches.clear()  # one raster shape at a time: 17 MB at 1000 x 1000
        found = _searches[key] = _Search(shape, p, q, tie_break)
    return found


def grid_path(blocked: NDArray[np.bool_], s: tuple[int, int], g: tuple[int, int], *,
              exact: bool = False) -> tuple[NDArray[np.int64] | None, float]:
    """A shortest 8-connected, corner-cutting-free path of free cells from ``s`` to ``g`` (row, col).

    Returns ``((M, 2) cells, length in sub-cells)`` or ``(None, inf)`` when
    there is none (or an end is blocked). By default A* breaks ties toward
    the goal, which keeps the length within a relative 1e-4 of the shortest
    (:class:`_Search`); ``exact`` turns that off (plain A*, slower on open maps).
    """
    free = ~np.asarray(blocked, dtype=bool)
    rows, cols = free.shape
    for r, c in (s, g):
        if not (0 <= r < rows and 0 <= c < cols) or not free[r, c]:
            return None, math.inf
    if s == g:
        return np.array([s], dtype=np.int64), 0.0
    free = np.ascontiguousarray(free)
    # Weights sized for paths of up to 4 (rows + cols) moves; a longer path (or a negative distance,
    # an overflow) is searched again with weights safe for one move per free cell.
    guess = 4 * (rows + cols)
    for bound in (guess, int(free.sum())):
        p, q = _weights(bound)
        cells, cost = _search(free.shape, p, q, not exact).run(free, s, g)
        if cells is None:
            return None, math.inf
        if len(cells) <= bound and cost >= 0:
            break
    steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    return cells, float((steps == 1).sum() + math.sqrt(2.0) * (steps == 2).sum())


def dilate(blocked: NDArray[np.bool_], m: int, keep_free: list[tuple[int, int]]) -> NDArray[np.bool_]:
    """``blocked`` grown by ``m`` sub-cells (a square), except within ``m + 1`` of each cell of
    ``keep_free`` where the original stands (so a start or goal beside an obstacle stays open)."""
    # One sub-cell per pass and axis, by shifted ORs (3x faster than scipy.ndimage's 1D maximum filter).
    out = np.array(blocked, dtype=bool)
    for axis in (0, 1):
        for _ in range(m):
            prev = out.copy()
            lo = [slice(None)] * 2
            hi = [slice(None)] * 2
            lo[axis], hi[axis] = slice(None, -1), slice(1, None)
            out[tuple(hi)] |= prev[tuple(lo)]
            out[tuple(lo)] |= prev[tuple(hi)]
    for r, c in keep_free:
        sl = (slice(max(r - m - 1, 0), r + m + 2), slice(max(c - m - 1, 0), c + m + 2))
        out[sl] = blocked[sl]
    return out


# Rasters of more sub-cells than this (a 2048 x 2048 map at 2 per cell has 2**24) are searched in a window
# around the start and the goal first, grown until a certificate proves the window's path shortest on the
# whole raster (_plan_windowed); smaller ones (every default world) are searched whole, as always.
WINDOW_MIN_SUBCELLS = 2**24
_WINDOW_PAD = 128  # sub-cells around the start and goal's box, at first
_WINDOW_ROUND = 1024  # window sides rounded up to this (a new shape re-allocates tcod's arrays)
_FULL = object()  # _plan_windowed's answer when only the whole raster will do


def _octile_f(dr: NDArray, dc: NDArray) -> NDArray:
    dr, dc = np.abs(dr), np.abs(dc)
    lo = np.minimum(dr, dc)
    return math.sqrt(2.0) * lo + (np.maximum(dr, dc) - lo)


def _outside_bound(shape: tuple[int, int], win: tuple[int, int, int, int], s: tuple[int, int],
                   g: tuple[int, int]) -> float:
    """A lower bound, in sub-cells, on any 8-connected path from ``s`` to ``g`` through a sub-cell outside
    the window ``(r0, r1, c0, c1)``: the least octile distance via one (octile: the free-space shortest)."""
    rows, cols = shape
    r0, r1, c0, c1 = win
    best = math.inf
    all_r, all_c = np.arange(rows), np.arange(cols)
    for r in (r0 - 1, r1):  # the nearest rows outside: any column
        if 0 <= r < rows:
            best = min(best, float(np.min(_octile_f(r - s[0], all_c - s[1]) + _octile_f(r - g[0], all_c - g[1]))))
    for c in (c0 - 1, c1):
        if 0 <= c < cols:
            best = min(best, float(np.min(_octile_f(all_r - s[0], c - s[1]) + _octile_f(all_r - g[0], c - g[1]))))
    return best


def _window(shape: tuple[int, int], s: tuple[int, int], g: tuple[int, int], pad: int,
            rounding: int) -> tuple[int, int, int, int]:
    rows, cols = shape
    out = []
    for lo, hi, side in ((min(s[0], g[0]) - pad, max(s[0], g[0]) + pad + 1, rows),
                         (min(s[1], g[1]) - pad, max(s[1], g[1]) + pad + 1, cols)):
        lo, hi = max(0, lo), min(side, hi)
        size = min(side, -(-(hi - lo) // rounding) * rounding)
        hi = min(side, lo + size)
        out += [hi - size, hi]
    return out[0], out[1], out[2], out[3]


def _plan_windowed(blocked, k, su, sw, gu, gw, s, g, o, shorten, margin, box, stats, pad0, rounding, walls):
    """The search of :func:`plan_on_raster` in a window of the raster, grown (the pad doubled) until the path
    it finds is provably as short as any leaving it: its grid length at most :func:`_outside_bound`, and
    more than ``margin`` sub-cells from every window edge inside the raster (the grown raster is right
    there). :data:`_FULL` when the window would be the whole raster."""
    rows, cols = blocked.shape
    pad = pad0 + margin
    while True:
        win = _window((rows, cols), s, g, pad, rounding)
        r0, r1, c0, c1 = win
        if (r0, r1, c0, c1) == (0, rows, 0, cols):
            return _FULL
        sub_box = None if box is None else (box[0] - c0, box[1] - r0, box[2] - c0, box[3] - r0)
        part: dict = {}
        path = _plan_whole(blocked[r0:r1, c0:c1], k, su - c0, sw - r0, gu - c0, gw - r0, o + np.array([c0, r0]) / k,
                           shorten, margin, sub_box, part, None if walls is None else walls[r0:r1, c0:c1])
        # A path kept off the grown raster only because the window holds none on it is not the answer: the
        # whole raster may (plan_on_raster prefers the grown raster wherever it has a path).
        if path is not None and part["wide"] and \
                part["grid_length"] * k <= _outside_bound((rows, cols), win, s, g) + 1e-9:
            cells = part["cells"] + [r0, c0]
            near_edge = ((r0 > 0) & (cells[:, 0] - r0 <= margin)) | ((r1 < rows) & (r1 - 1 - cells[:, 0] <= margin)) \
                | ((c0 > 0) & (cells[:, 1] - c0 <= margin)) | ((c1 < cols) & (c1 - 1 - cells[:, 1] <= margin))
            if not near_edge.any():
                if stats is not None:
                    stats.update({key: v for key, v in part.items() if key not in ("cells", "wide")}, window=win)
                return path
        pad *= 2


def plan_on_raster(blocked: NDArray[np.bool_], k: float, start: NDArray, goal: NDArray, *,
                   origin: NDArray | None = None, shorten: bool = True, margin: int = 0,
                   box: tuple[float, float, float, float] | None = None,
                   stats: dict | None = None, window_min_subcells: int = WINDOW_MIN_SUBCELLS,
                   window_pad: int = _WINDOW_PAD, window_round: int = _WINDOW_ROUND,
                   walls: NDArray[np.bool_] | None = None, partial_ok: bool = False,
                   field_min_subcells: int | None = None, field_window: int | None = None,
                   field_horizon: int | None = None) -> NDArray[np.float64] | None:
    """A path (M, 2), cells, from ``start`` to ``goal`` over the raster (``k`` sub-cells per cell,
    sub-cell ``[r, c]`` covering ``origin + ([c, c + 1], [r, r + 1]) / k``): the exact ends, the centres
    of the grid path between, shortened unless ``shorten`` is off; with ``box`` (grid units, the
    state space's bounds) the path stays in it. ``None`` if start or goal is in a blocked sub-cell
    or no path exists. A raster of more than ``window_min_subcells`` is searched in windows first, from
    ``window_pad`` sub-cells around the ends, sides rounded up to ``window_round``. ``walls`` (the raster's
    static part) lets the clearance from the walls be given up where it costs a detour
    (:data:`MAX_CLEARANCE_DETOUR`). A raster with walls of ``field_min_subcells`` (default
    :data:`route_field.FIELD_MIN_SUBCELLS`) to :data:`route_field.FIELD_MAX_SUBCELLS` sub-cells is planned
    on its static cost-to-go (:mod:`.route_field`): with ``partial_ok`` the path may end short of the goal
    (``stats["partial"]``), before what the raster marks; ``field_window`` and ``field_horizon`` replace its
    :data:`route_field.WINDOW` and :data:`route_field.HORIZON`."""
    from ompl_checkreset.planners import route_field

    o = np.zeros(2) if origin is None else np.asarray(origin, dtype=float)
    su, sw = (np.asarray(start, dtype=float) - o) * k
    gu, gw = (np.asarray(goal, dtype=float) - o) * k
    lo = route_field.FIELD_MIN_SUBCELLS if field_min_subcells is None else field_min_subcells
    if walls is not None and margin > 0 and lo <= blocked.size <= route_field.FIELD_MAX_SUBCELLS and walls.any():
        a, b = _end_cell(blocked, box, su, sw), _end_cell(blocked, box, gu, gw)
        part: dict = {}
        path = route_field.plan_on_field(
            blocked, walls, k, su, sw, gu, gw, a, b, o, shorten, margin, box, part, partial_ok=partial_ok,
            window=route_field.WINDOW if field_window is None else field_window,
            horizon=route_field.HORIZON if field_horizon is None else field_horizon)
        if path is not route_field.FULL:
            if stats is not None:
                stats.update(part, route=True)
            return path
    if blocked.size > window_min_subcells:
        rows, cols = blocked.shape
        s = (min(max(math.floor(sw), 0), rows - 1), min(max(math.floor(su), 0), cols - 1))
        g = (min(max(math.floor(gw), 0), rows - 1), min(max(math.floor(gu), 0), cols - 1))
        path = _plan_windowed(blocked, k, su, sw, gu, gw, s, g, o, shorten, margin, box, stats, window_pad,
                              window_round, walls)
        if path is not _FULL:
            return path
    part: dict = {}
    path = _plan_whole(blocked, k, su, sw, gu, gw, o, shorten, margin, box, part, walls)
    if stats is not None:
        stats.update({key: v for key, v in part.items() if key not in ("cells", "wide")}, clearance=part["wide"])
    return path


def _end_cell(blocked: NDArray[np.bool_], box, u: float, w: float) -> tuple[int, int]:
    """The sub-cell a path end ``(u, w)`` (grid units) is searched from. A point on a sub-cell's edge lies
    in both neighbours: take one the search may use (a goal on the state space's bound has the cells
    centred beyond it left out)."""
    rows, cols = blocked.shape

    def outside(rc: tuple[int, int]) -> bool:
        if box is None:
            return False
        r, c = rc[0] + 0.5, rc[1] + 0.5
        return r < box[1] or r > box[3] or c < box[0] or c > box[2]

    rs = [math.floor(w)] + ([math.floor(w) - 1] if w == math.floor(w) else [])
    cs = [math.floor(u)] + ([math.floor(u) - 1] if u == math.floor(u) else [])
    found = [(min(max(r, 0), rows - 1), min(max(c, 0), cols - 1)) for r in rs for c in cs]
    return next((rc for rc in found if not (blocked[rc] or outside(rc))), found[0])


def _plan_whole(blocked, k, su, sw, gu, gw, o, shorten, margin, box, stats, walls=None):
    """:func:`plan_on_raster` on the raster as given (``su, sw``, ``gu, gw``: the ends in its grid units;
    ``walls``: the raster's static part, for the clearance's detour rule)."""
    rows, cols = blocked.shape

    def with_outside(a: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``a`` or, with ``box``, ``a`` with the sub-cells centred outside it blocked (a copy; as
        ``a | centres_outside``, with one raster-sized temporary instead of two on a big raster)."""
        if box is None:
            return a
        ul, wl, uh, wh = box
        out = a.copy()
        r, c = np.arange(rows) + 0.5, np.arange(cols) + 0.5
        out[(r < wl) | (r > wh)] = True
        out[:, (c < ul) | (c > uh)] = True
        return out

    def cell(u: float, w: float) -> tuple[int, int]:
        return _end_cell(blocked, box, u, w)

    t0 = time.perf_counter()
    cells = None
    used_wide = False  # the path keeps the clearance (else it is the raster's own)
    detour = False  # the clearance from the walls was given up (MAX_CLEARANCE_DETOUR)
    if margin > 0:
        # Clearance from what is blocked, not from the state space's edge (nothing moves beyond it).
        wide = dilate(blocked, margin, [cell(su, sw), cell(gu, gw)])
        # (wide | outside: the same as wide | (searched & ~blocked), wide holding blocked.)
        a, b = cell(su, sw), cell(gu, gw)
        cells, length = grid_path(with_outside(wide), a, b)
        if cells is not None and walls is not None and walls.any() and \
                length > MAX_CLEARANCE_DETOUR * float(_octile_f(a[0] - b[0], a[1] - b[1])):
            # The clearance from the walls may cost a detour (a corridor the growth closes): then the path
            # keeping it from what moves only, if shorter by more than the allowance (no second search
            # when the octile bound rules that out).
            near = walls | dilate(blocked & ~walls, margin, [a, b])
            plain, plain_length = grid_path(with_outside(near), a, b)
            if plain is not None and length > MAX_CLEARANCE_DETOUR * plain_length:
                cells, length, wide = plain, plain_length, near
                detour = True
        if cells is not None:
            blocked, used_wide = wide, True
    if cells is None:
        cells, length = grid_path(with_outside(blocked), cell(su, sw), cell(gu, gw))
    if stats is not None:
        stats.update(search_s=time.perf_counter() - t0, grid_length=length / k, cells=cells,
                     wide=(used_wide or margin <= 0) and not detour)
    if cells is None:
        return None
    uw = np.vstack([[su, sw], cells[:, ::-1] + 0.5, [gu, gw]])
    if shorten:
        line = RasterLine(blocked, box)
        uw = string_pull(uw, lambda a, b: line.clear(a[0], a[1], b[0], b[1]))
    return drop_repeats(uw) / k + o  # the start or goal at its cell's centre


class GridSearch(RasterPlanner):
    """A* over a raster, then string pulling, as an OMPL planner (module docstring).

    Args:
        si, blocked, cells_per_unit: as :class:`~ompl_checkreset.planners.common.RasterPlanner`
            (the raster given, or sampled from the validity checker).
        shorten: string pulling after the search (on by default).
        margin: sub-cells of clearance kept where possible (module docstring); 0 by default.
        walls: the raster's static part (``None``: unknown), for :data:`MAX_CLEARANCE_DETOUR` and the
            fast path of big walled maps (:mod:`.route_field`).
        partial_ok: that fast path may end a plan short of the goal (an approximate solution to OMPL,
            ``last_stats["partial"]``; the bridge's ``PlanStatus.PARTIAL``).

    ``last_stats`` holds the search time and grid path length of the last solve.
    """

    def __init__(self, si, blocked: NDArray[np.bool_] | None = None, cells_per_unit: float = 2, *,
                 shorten: bool = True, margin: int = 0, name: str = "GridSearch",
                 walls: NDArray[np.bool_] | None = None, partial_ok: bool = False):
        super().__init__(si, blocked, cells_per_unit, name)
        self.shorten = shorten
        self.margin = margin
        self.walls = walls
        self.partial_ok = partial_ok

    def plan(self, blocked, k, start, goal, origin, box, stats):
        return plan_on_raster(blocked, k, start, goal, origin=origin, shorten=self.shorten,
                              margin=self.margin, box=box, stats=stats, walls=self.walls,
                              partial_ok=self.partial_ok)
