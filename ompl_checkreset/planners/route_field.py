"""GridSearch's fast path on big walled maps: a static cost-to-go, a window search, the static route beyond.

On a 1024 x 1024 maze (a 2048 x 2048 raster) one replan of the whole-raster
search took 4.3 s (two A* of 1.8 s, the detour rule's, and 2.5 s of string
pulling along a 14 600-cell path); an episode needs about 250 of them. Yet
what a replan marks (footprints, other robots) only changes the raster near
a few points, and the robot follows a plan only until its first conflict,
tens of steps. So:

* :class:`RouteField`, once per map, goal and raster (:func:`route_field`
  keeps the last): a Dijkstra from the goal (tcod, the same integer weights,
  8-connected, no corner cutting) over the raster's static part ``S``, the
  walls grown by the clearance margin as the whole-raster search grows them,
  and over the walls alone (built when first needed): every free sub-cell's
  distance to the goal and its route there (tcod's traversal). A query plans
  on the first unless keeping the clearance costs more than
  ``MAX_CLEARANCE_DETOUR``, judged by the static distances from its start.
* :func:`plan_on_field`, per replan: the exact planning raster ``R`` (the
  whole-raster search's, marks grown by the margin) in a window of
  ``window`` sub-cells around the start; a Dijkstra from the start in it;
  the exit: the window border sub-cell (or the goal) minimising the window
  distance plus the static distance. Every path from the start to the goal
  leaves the window through a border sub-cell (or reaches the goal inside
  it), and beyond it ``R`` blocks at least what ``S`` blocks (the marks only
  add), so that minimum is a lower bound on the shortest path in ``R``
  (outside the start's keep-free square, :func:`grid_search.dilate`). From
  the exit the plan follows the static route, at most ``horizon`` sub-cells
  of it, and stops before the first sub-cell that ``R`` blocks: a plan is
  valid against everything the replan marks, exactly as a whole-raster plan.
  When the route reaches the goal unmarked the grid path *is* the lower
  bound: as short as the whole-raster search's. Otherwise it is a horizon
  plan (``partial``: the robot checks and replans at its end, as after a
  space-time plan); a conflict stops the robot long before that in practice.
* String pulling runs on ``R`` over the plan's box only (its sub-cells), on the
  plan's first ``pull`` sub-cells (the robot replans long before it gets
  further); beyond, the grid path's straight runs are merged (the same
  polyline).

The guarantee does not rest on any of this: the loop scans every timed plan
against the footprints (docs/concepts.md). A marked corridor the window
cannot get round is searched on the undilated raster in the window as the
whole-raster search falls back to it; where even that finds no exit the
whole-raster search decides (:data:`FULL`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

# Rasters with at least this many sub-cells (a 512 x 512 map at 2 per cell) and at most FIELD_MAX_SUBCELLS (a
# field's tcod arrays are about 18 bytes per sub-cell, and there may be two) take the fast path when they
# have walls; smaller ones (every preset and test world) are searched whole as before.
FIELD_MIN_SUBCELLS = 2**20
FIELD_MAX_SUBCELLS = 2**24
WINDOW = 256  # sub-cells per side of the search window around the start
HORIZON = 1024  # sub-cells of static route followed beyond the window at most (512 cells at k = 2)
PULL = 1024  # string pulling on the plan's first this many sub-cells (its grid path beyond)
FULL = object()  # the answer when only the whole-raster search will do


class StaticField:
    """A Dijkstra from the goal over one static raster ``static`` (blocked sub-cells): ``dist`` (int32, the
    search's integer weights, ``far`` where unreachable) and the route from any reached sub-cell."""

    def __init__(self, static: NDArray[np.bool_], goal: tuple[int, int], p: int, q: int, kept: bool):
        from ompl_checkreset.planners.grid_search import _Search

        self.static, self.kept, self.p, self.q = static, kept, p, q
        self._search = search = _Search(static.shape, p, q, False)
        free = ~static
        if free[goal]:
            search.distances(free, goal)  # fills search.pf in place
        else:
            search.pf.distance[...] = search._max
        self.dist = search.pf.distance
        self.far = search._max

    def cost(self, cell: tuple[int, int]) -> int | None:
        d = int(self.dist[cell])
        return None if d == self.far else d

    def route(self, cell: tuple[int, int]) -> NDArray[np.int64]:
        """The static route from ``cell`` (reached) to the goal: (M, 2) sub-cells."""
        return np.asarray(self._search.pf.path_from(cell), dtype=np.int64)


class RouteField:
    """The static cost-to-go of one raster and goal (module docstring): on the walls grown by the clearance
    (built at once) and on the walls alone (built when a query first needs it), one of them per query by
    the whole-raster search's detour rule (``grid_search.MAX_CLEARANCE_DETOUR``) applied to the static
    distances from the query's start. A pure function of its arguments, whatever the queries' order.

    Args:
        walls: the raster's static part (sub-cells blocked by the map).
        goal: the goal sub-cell (row, col).
        box: the state space's bounds in grid units (sub-cells centred outside are blocked), or ``None``.
        margin: the clearance, sub-cells.
    """

    builds = 0  # fields built in this process (tests: one per scenario, not one per replan)

    def __init__(self, walls: NDArray[np.bool_], goal: tuple[int, int], box: tuple[float, float, float, float] | None,
                 margin: int):
        from ompl_checkreset.planners.grid_search import _weights, dilate

        RouteField.builds += 1
        self.walls, self.goal, self.box, self.margin = walls, goal, box, margin
        self._outside = _outside_mask(walls.shape, box)
        self.p, self.q = _weights(int(walls.size))  # safe for a path through every sub-cell
        self.wide = StaticField(dilate(walls, margin, [goal]) | self._outside, goal, self.p, self.q, True)
        self._near: StaticField | None = None

    @property
    def near(self) -> StaticField:
        if self._near is None:
            self._near = StaticField(self.walls | self._outside, self.goal, self.p, self.q, False)
        return self._near

    def pick(self, start: tuple[int, int]) -> StaticField | None:
        """The field a query from ``start`` plans on (``None``: neither reaches it)."""
        from ompl_checkreset.planners.grid_search import MAX_CLEARANCE_DETOUR, _octile_f

        d0 = self.wide.cost(start)
        b = self.goal
        if d0 is not None and d0 <= MAX_CLEARANCE_DETOUR * self.q * float(_octile_f(start[0] - b[0], start[1] - b[1])):
            return self.wide
        d1 = self.near.cost(start)
        if d1 is None:
            return None if d0 is None else self.wide
        return self.near if d0 is None or d0 > MAX_CLEARANCE_DETOUR * d1 else self.wide

    def matches(self, walls: NDArray[np.bool_], goal: tuple[int, int], box, margin: int) -> bool:
        return self.walls is walls and self.goal == goal and self.box == box and self.margin == margin


_fields: list[RouteField] = []


def route_field(walls: NDArray[np.bool_], goal: tuple[int, int], box: tuple[float, float, float, float] | None,
                margin: int) -> RouteField:
    """The field of ``walls`` (by identity), ``goal``, ``box`` and ``margin``: the last one built if it
    matches, else a new one (one at a time: about 75 MB per raster kind on a 2048 x 2048 raster)."""
    if _fields and _fields[0].matches(walls, goal, box, margin):
        return _fields[0]
    _fields.clear()
    _fields.append(RouteField(walls, goal, box, margin))
    return _fields[0]


def _outside_mask(shape: tuple[int, int], box, r0: int = 0, c0: int = 0) -> NDArray[np.bool_]:
    """Sub-cells ``[r0:r0 + rows, c0:c0 + cols]`` centred outside ``box`` (none when ``box`` is None)."""
    rows, cols = shape
    if box is None:
        return np.zeros(shape, dtype=bool)
    ul, wl, uh, wh = box
    r, c = np.arange(r0, r0 + rows) + 0.5, np.arange(c0, c0 + cols) + 0.5
    return ((r < wl) | (r > wh))[:, None] | ((c < ul) | (c > uh))[None, :]


def local_raster(blocked: NDArray[np.bool_], walls: NDArray[np.bool_], region: tuple[int, int, int, int],
                 margin: int, keep: list[tuple[int, int]], kept: bool, grow: bool = True) -> NDArray[np.bool_]:
    """The whole-raster search's planning raster on ``region`` = (r0, r1, c0, c1), computed there only:
    ``blocked`` grown by ``margin`` (``kept``) or the walls and the marks grown (not ``kept``), left as it
    is within ``margin + 1`` of each ``keep`` sub-cell; ``grow`` False: ``blocked`` itself."""
    from ompl_checkreset.planners.grid_search import dilate

    r0, r1, c0, c1 = region
    if not grow:
        return blocked[r0:r1, c0:c1].copy()
    rows, cols = blocked.shape
    p = margin  # growth reaches this far: compute on the region padded by it, then crop
    a0, a1, b0, b1 = max(0, r0 - p), min(rows, r1 + p), max(0, c0 - p), min(cols, c1 + p)
    local_keep = [(r - a0, c - b0) for r, c in keep if a0 - p - 1 <= r < a1 + p + 1 and b0 - p - 1 <= c < b1 + p + 1]
    sub = blocked[a0:a1, b0:b1]
    if kept:
        out = dilate(sub, margin, local_keep)
    else:
        w = walls[a0:a1, b0:b1]
        out = w | dilate(sub & ~w, margin, local_keep)
    return out[r0 - a0:r1 - a0, c0 - b0:c1 - b0]


def _window(shape: tuple[int, int], s: tuple[int, int], side: int) -> tuple[int, int, int, int]:
    """A ``side`` x ``side`` window (smaller only if the raster is) centred on ``s``, inside the raster."""
    out = []
    for x, n in zip(s, shape, strict=True):
        size = min(side, n)
        lo = min(max(0, x - size // 2), n - size)
        out += [lo, lo + size]
    return out[0], out[1], out[2], out[3]


def plan_on_field(blocked: NDArray[np.bool_], walls: NDArray[np.bool_], k: float, su: float, sw: float,
                  gu: float, gw: float, a: tuple[int, int], b: tuple[int, int], o: NDArray, shorten: bool,
                  margin: int, box, stats: dict, *, partial_ok: bool, window: int = WINDOW,
                  horizon: int = HORIZON, pull: int = PULL):
    """A path (M, 2), cells, from the start to the goal or, with ``partial_ok``, toward it (module
    docstring); ``None`` when the raster has none; :data:`FULL` when the whole-raster search must decide.
    ``su, sw``, ``gu, gw``: the ends in grid units; ``a``, ``b``: their sub-cells. ``stats`` gets
    ``partial``, ``grid_length`` (cells), ``bound`` (a lower bound on the shortest grid path, cells, for a
    plan from the raster the clearance rule picks), ``route_s`` and ``field_s``."""
    import time

    from ompl_checkreset.planners.common import RasterLine, drop_repeats, string_pull
    from ompl_checkreset.planners.grid_search import _search

    t0 = time.perf_counter()
    field = route_field(walls, b, box, margin).pick(a)
    t1 = time.perf_counter()
    if field is None:
        return FULL
    rows, cols = blocked.shape
    win = _window(blocked.shape, a, window)
    r0, r1, c0, c1 = win
    found = None
    for grow in (True, False):  # the clearance rule's raster, then the undilated one (as the whole search)
        local = local_raster(blocked, walls, win, margin, [a, b], field.kept, grow)
        searched = local | _outside_mask(local.shape, box, r0, c0)
        la = (a[0] - r0, a[1] - c0)
        if searched[la]:
            return FULL
        search = _search(searched.shape, field.p, field.q, True)
        d = search.distances(~searched, la)
        found = _exit(d, field, win, blocked.shape, b)
        if found is not None:
            break
    if found is None:
        return FULL
    cost, exit_cell = found
    lc = (exit_cell[0] - r0, exit_cell[1] - c0)
    head = search.path_from(lc) + [r0, c0]
    complete = exit_cell == b
    cells = head
    if not complete:
        tail = field.route(exit_cell)
        if not partial_ok or (len(tail) > horizon + 1 and np.array_equal(blocked, walls)):
            # The whole route: nothing marked anywhere (no obstacle in sight: a horizon plan would only
            # add a check at its end), or no horizon plans wanted.
            horizon = len(tail)
        tail = tail[1:horizon + 1]
        cells = np.vstack([head, tail])
        complete = bool(len(tail)) and tuple(tail[-1]) == b
    # The plan's box: the raster is computed there only; the tail stops before what it marks.
    region = (int(cells[:, 0].min()), int(cells[:, 0].max()) + 1, int(cells[:, 1].min()), int(cells[:, 1].max()) + 1)
    raster = local_raster(blocked, walls, region, margin, [a, b], field.kept, grow)
    local_cells = cells - [region[0], region[2]]
    # A sub-cell marked, or a diagonal move past a marked corner (the static route cuts no corner of S,
    # but one of R may be marked): the plan stops before it.
    bad = raster[local_cells[:, 0], local_cells[:, 1]]
    r, c = local_cells[:, 0], local_cells[:, 1]
    bad[1:] |= raster[r[:-1], c[1:]] | raster[r[1:], c[:-1]]
    hit = np.flatnonzero(bad)
    if len(hit):
        if not partial_ok:
            return FULL
        first = int(hit[0])
        if first <= len(head) - 1:  # the window part is never marked (it was searched on this raster)
            return FULL
        cells, local_cells, complete = cells[:first], local_cells[:first], False
    steps = np.abs(np.diff(cells, axis=0)).sum(axis=1)
    grid = float((steps == 1).sum() + math.sqrt(2.0) * (steps == 2).sum())
    stats.update(partial=not complete, grid_length=grid / k, bound=cost / field.q / k, grown=grow, kept=field.kept,
                 route_s=time.perf_counter() - t0, field_s=t1 - t0, search_s=time.perf_counter() - t0)
    ro = np.array([region[2], region[0]], dtype=float)  # (u, w) of the region's corner
    centres = local_cells[:, ::-1] + 0.5
    # String pulling on the part the robot will follow before its next replan (about 90 steps a plan on
    # the 1024 x 1024 maze); beyond it the grid path, straight runs merged (the same polyline).
    n = len(centres) if not shorten else min(len(centres), pull)
    ahead = np.vstack([[[su - ro[0], sw - ro[1]]], centres[:n]]
                      + ([[[gu - ro[0], gw - ro[1]]]] if complete and n == len(centres) else []))
    if shorten:
        sub_box = None if box is None else (box[0] - ro[0], box[1] - ro[1], box[2] - ro[0], box[3] - ro[1])
        line = RasterLine(raster, sub_box)
        ahead = string_pull(ahead, lambda p, q: line.clear(p[0], p[1], q[0], q[1]))
    pieces = [ahead]
    if n < len(centres):
        rest = centres[n - 1:]
        turn = np.any(np.diff(rest, 2, axis=0) != 0, axis=1)  # the direction changes after vertex i + 1
        pieces.append(rest[1:][np.append(turn, True)])
        if complete:
            pieces.append([[gu - ro[0], gw - ro[1]]])
    return (drop_repeats(np.vstack(pieces)) + ro) / k + o


def _exit(d: NDArray[np.int64], field: StaticField, win: tuple[int, int, int, int], shape: tuple[int, int],
          goal: tuple[int, int]) -> tuple[int, tuple[int, int]] | None:
    """``(cost, sub-cell)``: the reached window border sub-cell with a static route (or the goal, in the
    window) of least window distance plus static distance; ``None`` if none is reached."""
    r0, r1, c0, c1 = win
    rows, cols = shape
    best: tuple[int, tuple[int, int]] | None = None
    if r0 <= goal[0] < r1 and c0 <= goal[1] < c1 and d[goal[0] - r0, goal[1] - c0] >= 0:
        best = (int(d[goal[0] - r0, goal[1] - c0]), goal)
    sides = []
    h, w = r1 - r0, c1 - c0
    if r0 > 0:
        sides.append((np.zeros(w, dtype=np.int64), np.arange(w)))
    if r1 < rows:
        sides.append((np.full(w, h - 1, dtype=np.int64), np.arange(w)))
    if c0 > 0:
        sides.append((np.arange(h), np.zeros(h, dtype=np.int64)))
    if c1 < cols:
        sides.append((np.arange(h), np.full(h, w - 1, dtype=np.int64)))
    for rr, cc in sides:
        local = d[rr, cc]
        static = field.dist[rr + r0, cc + c0].astype(np.int64)
        ok = (local >= 0) & (static != field.far) & ~field.static[rr + r0, cc + c0]
        if not ok.any():
            continue
        total = np.where(ok, local + static, np.iinfo(np.int64).max)
        j = int(np.argmin(total))
        if best is None or int(total[j]) < best[0]:
            best = (int(total[j]), (int(rr[j] + r0), int(cc[j] + c0)))
    return best
