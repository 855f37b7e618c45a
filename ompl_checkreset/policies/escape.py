"""Escapes: commit to a step only if from its end the robot can keep clear of every obstacle for a while.

A one-step safety test lets the robot wait in a corner until its exits are
gone. An *escape of depth m* from a point ``q`` at time ``t0`` is a sequence
of ``m`` steps, each within the robot's speed, clear of the map, and clear of
every obstacle as the belief bounds it now, with no check assumed on the
way: the robot may stay at ``q`` for a while, then moves to a node of the
lattice of ``static_planning`` (points ``(j / k, i / k)``: cell centres,
edges and corners at ``k = 2``) that keeps the robot's radius from the
walls, then from node to node along lattice lines and sub-cell diagonals.
Obstacles are bounded per closed sub-cell by arrival times, Euclidean and
around walls (:mod:`validity.geodesic`; never-seen ones by the unseen
region's raster); a point on a lattice line lies in two sub-cells and a node
in four, and the latest of their bounds holds there. That is what lets an
escape run along a wall past an obstacle hugging the other wall of a
corridor barely wider than both (a 2-cell corridor, radii 0.35 and 0.5): the
sub-cell centres used before sat 0.75 from the walls, where there is no
room, and judged each sub-cell by its point nearest the obstacle.

Why it keeps the robot safe (docs/concepts.md, "Escapes"): the bounds only
grow with new observations, so an escape found now stays one after any
check; its first move is one of the fallback's candidates, and from its end
the rest of it is an escape one step shorter. The loop commits to a plan's
step only if its end holds a full-depth escape, checks when the stale
belief denies one, and otherwise steps to the candidate with the deepest
escape. The robot can be cornered only after ``horizon`` steps in a row on
which no escape of full depth existed, each of them logged.

One backward pass per query (:meth:`Escapes._runs`) gives every node's
longest run of safe moves, so the depth of every query point up to the cap
is read from it (no bisection over depths).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static, static_raster
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.static_planning import StaticPlanning
from validity.geodesic import ObstacleArrival

_EPS = 1e-9
# Points whose first moves are kept (they are static); past it the cache starts afresh.
_FIRST_CACHE = 4096


def robot_free(blocked: NDArray[np.bool_], robot_radius: float, k: int) -> NDArray[np.bool_]:
    """Sub-cells every point of which is a valid robot centre (its disc clear of blocked cells and
    inside the map's box): a straight motion inside a union of them never hits the map."""
    h, w = blocked.shape
    free = ~static_raster(blocked, robot_radius, k, 0.0)
    side = 1.0 / k
    lo_y = np.arange(h * k) * side
    lo_x = np.arange(w * k) * side
    free &= ((lo_y >= robot_radius - _EPS) & (lo_y + side <= h - robot_radius + _EPS))[:, None]
    free &= ((lo_x >= robot_radius - _EPS) & (lo_x + side <= w - robot_radius + _EPS))[None, :]
    return free


def _view(a: NDArray, dy: int, dx: int, shape: tuple[int, int], fill: bool | float) -> NDArray:
    """``out[r, c] = a[r + dy, c + dx]`` for ``out`` of ``shape`` (``fill`` where that is outside ``a``)."""
    out = np.full(shape, fill, dtype=a.dtype)
    r0, r1 = max(0, -dy), min(shape[0], a.shape[0] - dy)
    c0, c1 = max(0, -dx), min(shape[1], a.shape[1] - dx)
    if r0 < r1 and c0 < c1:
        out[r0:r1, c0:c1] = a[r0 + dy:r1 + dy, c0 + dx:c1 + dx]
    return out


def _holding(u: float) -> tuple[int, ...]:
    """Indices of the closed unit intervals holding coordinate ``u``: two when it is exactly on a lattice
    line (only exact: a point a rounding error off the line is in one, which is the conservative side)."""
    g = math.floor(u)
    return (g - 1, g) if u == g else (g,)


def pieces(p0: NDArray, p1: NDArray) -> list[tuple[tuple[tuple[int, int], ...], float]]:
    """A segment ``p0 -> p1`` (sub-cell coordinates) cut where it crosses lattice lines: per piece the
    closed unit squares ``(ix, iy)`` that hold all of it, and the fraction ``s`` of the segment at which it
    ends. A robot moving along it over ``[t, t + dt]`` is on the piece until ``t + s dt``, at every instant
    in each of its squares: safe while *one* of them is (a piece along a lattice line lies in two squares,
    a point on a node in four; ``p0 == p1`` is one piece, the point).
    """
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    d = p1 - p0
    cuts = {0.0, 1.0}
    for axis in (0, 1):
        if d[axis] != 0.0:
            lo, hi = sorted((p0[axis], p1[axis]))
            for g in range(math.ceil(lo), math.floor(hi) + 1):
                s = (g - p0[axis]) / d[axis]
                if 0.0 < s < 1.0:
                    cuts.add(s)
    ss = sorted(cuts)
    out = []
    for sa, sb in zip(ss[:-1], ss[1:], strict=True):
        m = p0 + 0.5 * (sa + sb) * d
        # The end a rounding error later: the robot may still be on the piece then.
        out.append((tuple((ix, iy) for iy in _holding(m[1]) for ix in _holding(m[0])), min(1.0, sb + 1e-9)))
    if not out:  # a point
        out.append((tuple((ix, iy) for iy in _holding(p0[1]) for ix in _holding(p0[0])), 1.0))
    return out


def touched(p0: NDArray, p1: NDArray) -> list[tuple[int, int, float]]:
    """Sub-cells (closed unit squares, in sub-cell coordinates) a segment ``p0 -> p1`` meets, each with
    the last fraction ``s`` of the segment at which it is still in it: ``(ix, iy, s)`` (every square, where
    :func:`pieces` keeps one per stretch; the reference of ``pose_escape.chord_cells``).

    A robot moving along it over ``[t, t + dt]`` is in square ``(ix, iy)`` only until ``t + s dt``.
    """
    lo = np.floor(np.minimum(p0, p1) - 1e-9).astype(int)
    hi = np.floor(np.maximum(p0, p1) + 1e-9).astype(int)
    d = p1 - p0
    out = []
    for iy in range(lo[1], hi[1] + 1):
        for ix in range(lo[0], hi[0] + 1):
            s0, s1 = 0.0, 1.0
            for axis, (a, b) in enumerate(((ix, ix + 1), (iy, iy + 1))):
                if abs(d[axis]) < 1e-15:
                    if not (a - 1e-9 <= p0[axis] <= b + 1e-9):
                        s0, s1 = 1.0, 0.0
                    continue
                u, w = (a - p0[axis]) / d[axis], (b - p0[axis]) / d[axis]
                s0, s1 = max(s0, min(u, w)), min(s1, max(u, w))
            if s0 <= s1 + 1e-9:
                out.append((ix, iy, min(1.0, s1 + 1e-9)))
    return out


class Escapes:
    """The escape test of one robot (module docstring).

    Args:
        scenario: the world (static map, speeds, radii, ``dt``).
        cells_per_unit: sub-cells per cell of the raster (and lattice nodes per cell along an axis).
        horizon: the full depth, in steps.
    """

    def __init__(self, scenario: Scenario, cells_per_unit: int, horizon: int):
        sc = scenario
        self.scenario = sc
        self.k = int(cells_per_unit)
        self.horizon = int(horizon)
        self.dt = sc.dt
        self.h = 1.0 / self.k
        self.reach = sc.robot_speed * sc.dt
        self.free = robot_free(sc.blocked, sc.robot_radius, self.k)
        r = int(math.floor(self.reach / self.h + _EPS))
        # Moves within one step along lattice lines and sub-cell diagonals: the lattice lemma
        # (static_planning) proves them clear of the walls from the nodes they pass.
        self.offsets = [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1)
                        if (dy == 0 or dx == 0 or abs(dy) == abs(dx))
                        and math.hypot(dy * self.h, dx * self.h) <= self.reach + _EPS]
        self.moves = {o: (_needed_nodes(o), pieces(np.zeros(2), np.array([o[1], o[0]], dtype=float)))
                      for o in self.offsets}
        self._span = r + 1  # nodes a first move may reach from a point, per axis and side
        self._pad = r + 1  # node offsets a move and its squares reach, per axis and side
        self._first: dict[tuple[float, float], list] = {}  # first moves per point (static, cached)
        self.arrivals: ObstacleArrival | None = None
        self._synced: object = None
        self._unseen: NDArray[np.float64] | None = None  # the never-seen region's raster at the last sync
        self.passes = 0  # backward passes computed (cost, for benchmarks)

    @functools.cached_property
    def nodes(self) -> NDArray[np.bool_]:
        """Lattice nodes keeping the robot's radius from the walls, inside the map's box (margin 0); built
        on first use (a subclass with moves of its own never needs them)."""
        sc = self.scenario
        return StaticPlanning(sc.blocked, sc.robot_radius, 0.0, self.k).nodes

    # -- the belief as arrival bounds -----------------------------------------

    def sync(self, belief: Belief) -> None:
        """Fold in the belief's sightings since the last call (the bounds only grow)."""
        if belief.last_seen is self._synced or belief.known is None:
            return
        sc = self.scenario
        if self.arrivals is None:
            self.arrivals = ObstacleArrival(sc.blocked, self.k, belief.speeds, belief.radii + sc.bounding_radius)
        ids = belief.seen_ids
        first = ids[~np.isfinite(self.arrivals.seen_at[ids])]
        if len(first) and self._unseen is not None:
            # Seen for the first time: until now the never-seen region bounded it, and that bound holds
            # too; start from it so that the bound never drops.
            self.arrivals.raise_to(first, self._unseen)
        self.arrivals.sight(ids, belief.known.centers, belief.known.seen_at)
        u = belief.unseen
        self._unseen = u.arrival if u is not None and u.active else None
        self._synced = belief.last_seen

    def _raster(self, belief: Belief, r0: int, r1: int, c0: int, c1: int, t_end: float) -> NDArray[np.float64]:
        a = self.arrivals.window(r0, r1, c0, c1, t_end)
        u = belief.unseen
        if u is not None and u.active:
            a = np.minimum(a, u.arrival[r0:r1, c0:c1])
        return a

    def _window(self, points: NDArray, depth: int) -> tuple[int, int, int, int]:
        rows, cols = self.free.shape
        # A first move and depth moves of at most ceil(reach / h) sub-cells each, and the squares beside.
        pad = (depth + 1) * int(math.ceil(self.reach / self.h - _EPS)) + 4
        ix = np.floor(points * self.k).astype(int)
        return (max(0, ix[:, 1].min() - pad), min(rows, ix[:, 1].max() + pad + 1),
                max(0, ix[:, 0].min() - pad), min(cols, ix[:, 0].max() + pad + 1))

    @staticmethod
    def _piece_clear(a: NDArray, c0: int, r0: int, squares, sl: float, t0: float, dt: float) -> bool:
        """Whether some square of a piece (global sub-cell indices) is reached only after ``t0 + sl dt``
        by the window ``a`` (squares outside it count as reached)."""
        rows, cols = a.shape
        t = t0 + sl * dt + _EPS
        for ix, iy in squares:
            x, y = ix - c0, iy - r0
            if 0 <= x < cols and 0 <= y < rows and a[y, x] > t:
                return True
        return False

    # -- queries ----------------------------------------------------------------

    def _first_moves(self, q: NDArray) -> list[tuple[int, int, list, bool]]:
        """The escapes' first moves from ``q``: per free node ``(col, row)`` within one step, its pieces
        (global squares) and whether it keeps clear of the walls (exactly). Static: cached per point."""
        key = (float(q[0]), float(q[1]))
        found = self._first.get(key)
        if found is not None:
            return found
        sc = self.scenario
        k = self.k
        rows, cols = self.nodes.shape
        fr_rows, fr_cols = self.free.shape
        qs = q * k
        x, y = int(math.floor(qs[0])), int(math.floor(qs[1]))
        cand = []
        for ty in range(y - self._span + 1, y + self._span + 1):
            for tx in range(x - self._span + 1, x + self._span + 1):
                if not (0 <= tx < cols and 0 <= ty < rows) or not self.nodes[ty, tx]:
                    continue
                if math.hypot(tx - qs[0], ty - qs[1]) * self.h > self.reach + _EPS:
                    continue
                ps = pieces(qs, np.array([tx, ty], dtype=float))
                # Clear of the walls if each piece lies in a robot-free sub-cell; else tested exactly below.
                easy = all(any(0 <= ix < fr_cols and 0 <= iy < fr_rows and self.free[iy, ix] for ix, iy in sq)
                           for sq, _ in ps)
                cand.append([tx, ty, ps, easy])
        need = [c for c in cand if not c[3]]
        if need:
            ends = np.array([[c[0] * self.h, c[1] * self.h] for c in need])
            ok = ~segments_hit_static(np.repeat(q[None, :], len(need), 0), ends, sc.robot_radius, sc.blocked)
            for c, v in zip(need, ok, strict=True):
                c[3] = bool(v)
        out = [(tx, ty, ps, ok) for tx, ty, ps, ok in cand if ok]
        if len(self._first) > _FIRST_CACHE:
            self._first.clear()
        self._first[key] = out
        return out

    def first_moves(self, robot: NDArray) -> NDArray[np.float64]:
        """(M, 2) the free lattice nodes within one step of ``robot`` that a straight motion clear of the
        walls joins to it: every escape's possible first moves (the fallback's extra candidates)."""
        robot = np.asarray(robot, dtype=float)
        return np.array([[tx * self.h, ty * self.h] for tx, ty, _, _ in self._first_moves(robot)]).reshape(-1, 2)

    def segments_clear(self, belief: Belief, starts: NDArray, ends: NDArray, t0: float, t1: float) -> NDArray[np.bool_]:
        """(M,) whether each straight motion over ``[t0, t1]`` keeps clear of every obstacle by the arrival
        bounds: at every instant the robot is in some closed sub-cell not reached before then.
        A second, independent proof of safety beside the exact footprint test (for motions the map
        allows: the bounds assume the robot's disc clear of the walls)."""
        self.sync(belief)
        starts = np.asarray(starts, dtype=float).reshape(-1, 2)
        ends = np.asarray(ends, dtype=float).reshape(-1, 2)
        if self.arrivals is None or not len(starts):
            return np.zeros(len(starts), dtype=bool)
        both = np.vstack([starts, ends])
        r0, r1, c0, c1 = self._window(both, 0)
        a = self._raster(belief, r0, r1, c0, c1, t1)
        out = np.zeros(len(starts), dtype=bool)
        k = self.k
        for j in range(len(starts)):
            out[j] = all(self._piece_clear(a, c0, r0, sq, sl, t0, t1 - t0)
                         for sq, sl in pieces(starts[j] * k, ends[j] * k))
        return out

    def _runs(self, a: NDArray, nodes: NDArray, t0: float, cap: int, near: tuple[int, int, int, int]
              ) -> list[NDArray[np.int16]]:
        """``F[j]`` for ``j = 1 .. cap`` over the window's nodes, padded by ``self._pad`` on each side (node
        ``(i, j)`` is the corner shared by sub-cells ``(i - 1 .. i, j - 1 .. j)`` of ``a``): from that node
        at ``t0 + j dt``, how many more steps the robot can keep clear of the walls and of every obstacle,
        up to ``cap - j`` (one backward pass: the longest run of safe moves, so every depth up to ``cap``
        is read from one pass). ``F[j]`` is computed only within ``j`` steps (and a first move) of the
        nodes ``near`` (``y0, y1, x0, x1``, window node indices), the only ones an escape from there can be
        at by then; 0 elsewhere. ``F[0]`` is unused (first moves start off the lattice)."""
        self.passes += 1
        p = self._pad
        rows, cols = nodes.shape
        shape = (rows + 2 * p, cols + 2 * p)

        def padded(arr: NDArray, fill) -> NDArray:
            out = np.full(shape, fill, dtype=arr.dtype)
            out[p:p + arr.shape[0], p:p + arr.shape[1]] = arr
            return out

        nodes_p = padded(nodes, False)
        a_p = padded(a, -np.inf)
        # Clear of the walls, per move: the nodes it passes (and the corners of the sub-cells it crosses) free.
        static = {}
        for o, (needed, _) in self.moves.items():
            ok = nodes_p.copy()
            for dy, dx in needed:
                ok[p:p + rows, p:p + cols] &= nodes_p[p + dy:p + dy + rows, p + dx:p + dx + cols]
            static[o] = ok
        f: list = [None] * (cap + 1)
        f[cap] = np.zeros(shape, dtype=np.int16)
        step = self._span - 1  # node offsets per step
        for j in range(cap - 1, 0, -1):
            tj = t0 + j * self.dt
            grow = j * step + 2
            y0, y1 = max(0, near[0] - grow), min(rows, near[1] + grow)
            x0, x1 = max(0, near[2] - grow), min(cols, near[3] + grow)
            hh, ww = y1 - y0, x1 - x0

            def at(arr: NDArray, dy: int, dx: int, y0=y0, x0=x0, hh=hh, ww=ww) -> NDArray:
                return arr[p + y0 + dy:p + y0 + dy + hh, p + x0 + dx:p + x0 + dx + ww]

            nxt = f[j + 1]
            safe: dict[float, NDArray] = {}
            held: dict[tuple, NDArray] = {}
            acc = np.zeros((hh, ww), dtype=np.int16)
            for (dy, dx), (_, ps) in self.moves.items():
                ok = at(static[(dy, dx)], 0, 0).copy()
                for squares, sl in ps:
                    key = (squares, sl)
                    if key not in held:
                        if sl not in safe:
                            # The sub-cells of this layer's region and its border, padded as a_p.
                            safe[sl] = np.zeros(shape, dtype=bool)
                            region = (slice(y0, y1 + 2 * p), slice(x0, x1 + 2 * p))
                            safe[sl][region] = a_p[region] > tj + sl * self.dt + _EPS
                        # Square (ix, iy) of a piece from node (i, j) is sub-cell (i + iy, j + ix).
                        h = at(safe[sl], squares[0][1], squares[0][0]).copy()
                        for ix, iy in squares[1:]:
                            h |= at(safe[sl], iy, ix)
                        held[key] = h
                    ok &= held[key]
                np.maximum(acc, np.where(ok, at(nxt, dy, dx) + np.int16(1), np.int16(0)), out=acc)
            f[j] = np.zeros(shape, dtype=np.int16)
            f[j][p + y0:p + y1, p + x0:p + x1] = acc
        return f

    def depth_of(self, belief: Belief, points: NDArray, t0: float, cap: int) -> NDArray[np.int64]:
        """(M,) the deepest escape each point holds at ``t0``, in steps, up to ``cap``."""
        self.sync(belief)
        cap = int(cap)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(len(points), dtype=np.int64)
        if not len(points) or cap <= 0:
            return out
        r0, r1, c0, c1 = self._window(points, cap)
        t_end = t0 + cap * self.dt
        a = self._raster(belief, r0, r1, c0, c1, t_end)
        # Nothing reaches the window within the horizon: staying put is an escape.
        if (a > t_end + _EPS).all():
            return np.full(len(points), cap, dtype=np.int64)
        rows, cols = a.shape
        k = self.k

        def bound(squares) -> float:
            """When the first of a piece's squares that is held longest is reached (outside: now)."""
            return max((a[iy - r0, ix - c0] for ix, iy in squares
                        if 0 <= iy - r0 < rows and 0 <= ix - c0 < cols), default=-np.inf)

        # Staying at the point: safe while one of the closed sub-cells holding it is not reached.
        home = np.array([bound(pieces(q * k, q * k)[0][0]) for q in points])
        stay = np.clip(np.ceil((home - t0 - _EPS) / self.dt) - 1, 0, cap)  # whole steps before home
        stay = np.where(np.isfinite(stay), stay, 0).astype(np.int64)
        out[:] = stay
        todo = np.flatnonzero(out < cap)
        if not len(todo):
            return out
        nodes = self.nodes[r0:r1 + 1, c0:c1 + 1]
        ixy = np.floor(points[todo] * k).astype(int)
        near = (ixy[:, 1].min() - r0 - self._span, ixy[:, 1].max() - r0 + self._span + 2,
                ixy[:, 0].min() - c0 - self._span, ixy[:, 0].max() - c0 + self._span + 2)
        runs = self._runs(a, nodes, t0, cap, near)
        p = self._pad
        for i in todo:
            moves = []
            for tx, ty, ps, _ in self._first_moves(points[i]):
                ny, nx = ty - r0, tx - c0
                if not (0 <= ny <= rows and 0 <= nx <= cols):
                    continue
                # Latest start of the move (after staying at the point): every piece is left while one of
                # its squares is not yet reached.
                slack = min(bound(sq) - sl * self.dt for sq, sl in ps)
                moves.append((nx, ny, slack))
            best = out[i]
            for m in range(cap):  # stay m steps at the point, then move
                tm = t0 + m * self.dt
                if m and not home[i] > tm + _EPS:
                    break
                for nx, ny, slack in moves:
                    if slack > tm + _EPS:
                        run = int(runs[m + 1][p + ny, p + nx])
                        best = max(best, m + 1 + run)
                if best >= cap:
                    break
            out[i] = min(best, cap)
        return out

    def depths(self, belief: Belief, points: NDArray, t0: float, depth: int | None = None) -> NDArray[np.bool_]:
        """(M,) whether each point, at ``t0``, holds an escape of ``depth`` steps (default: the horizon)."""
        depth = self.horizon if depth is None else int(depth)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if depth <= 0:
            return np.ones(len(points), dtype=bool)
        return self.depth_of(belief, points, t0, depth) >= depth

    def deepest(self, belief: Belief, points: NDArray, t0: float, cap: int) -> tuple[int, NDArray[np.bool_]]:
        """``(d, held)``: the deepest escape any of the points holds at ``t0``, up to ``cap`` steps, and
        which points hold one that deep."""
        d = self.depth_of(belief, points, t0, cap)
        best = int(d.max()) if len(d) else 0
        return best, d >= best


def _needed_nodes(o: tuple[int, int]) -> list[tuple[int, int]]:
    """Node offsets ``(dy, dx)`` that must be free for the straight move from node ``(0, 0)`` to ``o`` (along
    a lattice line or sub-cell diagonals) to keep the robot's radius from the walls: every node it passes
    and, on a diagonal, the other two corners of each sub-cell it crosses (the lattice lemma)."""
    dy, dx = o
    n = max(abs(dy), abs(dx))
    if n == 0:
        return [(0, 0)]
    sy, sx = (dy > 0) - (dy < 0), (dx > 0) - (dx < 0)
    out = [(u * sy, u * sx) for u in range(n + 1)]
    if sy and sx:
        out += [(u * sy, (u + 1) * sx) for u in range(n)] + [((u + 1) * sy, u * sx) for u in range(n)]
    return out
