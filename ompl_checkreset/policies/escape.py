"""Escapes: commit to a step only if from its end the robot can keep clear of every obstacle for a while.

A one-step safety test lets the robot wait in a corner until its exits are
gone. An *escape of depth m* from a point ``q`` at time ``t0`` is a sequence
of ``m`` steps, each within the robot's speed, clear of the map, and clear of
every obstacle as the belief bounds it now, with no check assumed on the
way: the robot may stay at ``q`` for a while, then moves to the centre of a
sub-cell, then from sub-cell centre to sub-cell centre. Obstacles are
bounded per sub-cell by arrival times, Euclidean and around walls
(:mod:`validity.geodesic`; never-seen ones by the unseen region's raster).

Why it keeps the robot safe (docs/concepts.md, "Escapes"): the bounds only
grow with new observations, so an escape found now stays one after any
check; its first move is one of the fallback's candidates, and from its end
the rest of it is an escape one step shorter. The loop commits to a plan's
step only if its end holds a full-depth escape, checks when the stale
belief denies one, and otherwise steps to the candidate with the deepest
escape. The robot can be cornered only after ``horizon`` steps in a row on
which no escape of full depth existed, each of them logged.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static, static_raster
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.scenario import Scenario
from validity.geodesic import ObstacleArrival

_EPS = 1e-9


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


def _shift(a: NDArray, dy: int, dx: int, fill: bool | float) -> NDArray:
    """``out[r, c] = a[r + dy, c + dx]`` (``fill`` outside)."""
    out = np.full_like(a, fill)
    rows, cols = a.shape
    ys, yd = (slice(dy, rows), slice(0, rows - dy)) if dy >= 0 else (slice(0, rows + dy), slice(-dy, rows))
    xs, xd = (slice(dx, cols), slice(0, cols - dx)) if dx >= 0 else (slice(0, cols + dx), slice(-dx, cols))
    out[yd, xd] = a[ys, xs]
    return out


def touched(p0: NDArray, p1: NDArray) -> list[tuple[int, int, float]]:
    """Sub-cells (closed unit squares, in sub-cell coordinates) a segment ``p0 -> p1`` meets, each with
    the last fraction ``s`` of the segment at which it is still in it: ``(ix, iy, s)``.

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
        cells_per_unit: sub-cells per cell of the raster.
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
        self.offsets = [(dy, dx) for dy in range(-r, r + 1) for dx in range(-r, r + 1)
                        if math.hypot(dy * self.h, dx * self.h) <= self.reach]
        # Per lattice move: the squares it meets (offsets from its first) and when it leaves each.
        self.stencils = {o: [(ix, iy, sl) for ix, iy, sl in touched(np.array([0.5, 0.5]),
                                                                     np.array([0.5 + o[1], 0.5 + o[0]]))]
                         for o in self.offsets}
        # First moves from an arbitrary point to a sub-cell centre: one sub-cell more each way.
        self.first_offsets = [(dy, dx) for dy in range(-r - 1, r + 2) for dx in range(-r - 1, r + 2)]
        self.arrivals: ObstacleArrival | None = None
        self._synced: object = None
        self._unseen: NDArray[np.float64] | None = None  # the never-seen region's raster at the last sync
        self.passes = 0  # backward passes computed (cost, for benchmarks)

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
        pad = (depth + 1) * (int(math.ceil(self.reach / self.h)) + 1) + 2
        ix = np.floor(points * self.k).astype(int)
        return (max(0, ix[:, 1].min() - pad), min(rows, ix[:, 1].max() + pad + 1),
                max(0, ix[:, 0].min() - pad), min(cols, ix[:, 0].max() + pad + 1))

    # -- queries ----------------------------------------------------------------

    def first_moves(self, robot: NDArray) -> NDArray[np.float64]:
        """(M, 2) the centres of robot-free sub-cells within one step of ``robot``: every escape's
        possible first moves (the fallback's extra candidates)."""
        x, y = np.floor(np.asarray(robot, dtype=float) * self.k).astype(int)
        rows, cols = self.free.shape
        out = []
        for dy, dx in self.first_offsets:
            tx, ty = x + dx, y + dy
            if 0 <= tx < cols and 0 <= ty < rows and self.free[ty, tx]:
                c = np.array([(tx + 0.5) * self.h, (ty + 0.5) * self.h])
                if np.hypot(*(c - robot)) <= self.reach:
                    out.append(c)
        return np.array(out).reshape(-1, 2)

    def segments_clear(self, belief: Belief, starts: NDArray, ends: NDArray, t0: float, t1: float) -> NDArray[np.bool_]:
        """(M,) whether each straight motion over ``[t0, t1]`` keeps clear of every obstacle by the arrival
        bounds: every sub-cell it meets is reached only after the robot has left it.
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
        rows, cols = a.shape
        out = np.zeros(len(starts), dtype=bool)
        for j in range(len(starts)):
            cells = touched(starts[j] * self.k - [c0, r0], ends[j] * self.k - [c0, r0])
            if any(not (0 <= ix < cols and 0 <= iy < rows) for ix, iy, _ in cells):
                continue
            out[j] = all(a[iy, ix] > t0 + sl * (t1 - t0) + _EPS for ix, iy, sl in cells)
        return out

    def _layers(self, a: NDArray, free: NDArray, t0: float, depth: int) -> list[NDArray[np.bool_]]:
        """``V[j]`` for ``j = 0 .. depth``: at a sub-cell centre at ``t0 + j dt``, the robot can keep clear
        until ``t0 + depth dt`` (``V[depth]``: any free sub-cell). ``V[0]`` is unused (first moves start
        off-centre)."""
        self.passes += 1
        v = [None] * (depth + 1)
        v[depth] = free
        fractions = sorted({sl for st in self.stencils.values() for _, _, sl in st})
        for j in range(depth - 1, 0, -1):
            tj = t0 + j * self.dt
            safe = {sl: free & (a > tj + sl * self.dt + _EPS) for sl in fractions}
            nxt = v[j + 1]
            acc = np.zeros_like(free)
            for (dy, dx), stencil in self.stencils.items():
                ok = _shift(nxt, dy, dx, False)
                for ix, iy, sl in stencil:
                    ok &= _shift(safe[sl], iy, ix, False)
                acc |= ok
            v[j] = acc
        return v

    def depths(self, belief: Belief, points: NDArray, t0: float, depth: int | None = None) -> NDArray[np.bool_]:
        """(M,) whether each point, at ``t0``, holds an escape of ``depth`` steps (default: the horizon)."""
        self.sync(belief)
        depth = self.horizon if depth is None else int(depth)
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(len(points), dtype=bool)
        if not len(points) or depth <= 0:
            out[:] = depth <= 0
            return out
        sc = self.scenario
        r0, r1, c0, c1 = self._window(points, depth)
        t_end = t0 + depth * self.dt
        a = self._raster(belief, r0, r1, c0, c1, t_end)
        free = self.free[r0:r1, c0:c1]
        rows, cols = a.shape
        idx = np.floor(points * self.k).astype(int) - [c0, r0]  # (x, y) in the window
        home = a[np.clip(idx[:, 1], 0, rows - 1), np.clip(idx[:, 0], 0, cols - 1)]
        # Nothing reaches the window within the horizon: staying put is an escape.
        if (a > t_end + _EPS).all():
            return np.ones(len(points), dtype=bool)
        out |= home > t_end + _EPS
        if out.all():
            return out
        layers = self._layers(a, free, t0, depth)
        h = self.h
        for i in np.flatnonzero(~out):
            x, y = idx[i]
            q = points[i]
            moves = []
            for dy, dx in self.first_offsets:
                tx, ty = x + dx, y + dy
                if not (0 <= tx < cols and 0 <= ty < rows) or not free[ty, tx]:
                    continue
                target = np.array([(c0 + tx + 0.5) * h, (r0 + ty + 0.5) * h])
                if np.hypot(*(target - q)) > self.reach:
                    continue
                cells = touched(q * self.k - [c0, r0], target * self.k - [c0, r0])
                if any(not (0 <= ix < cols and 0 <= iy < rows) for ix, iy, _ in cells):
                    continue
                # Latest start of the move (after staying at q): every square left before it is reached.
                slack = min(a[iy, ix] - sl * self.dt for ix, iy, sl in cells)
                moves.append((tx, ty, target, slack, all(free[iy, ix] for ix, iy, _ in cells)))
            if not moves:
                continue
            # Exact static test only for first moves whose box is not all robot-free.
            need = [j for j, mv in enumerate(moves) if not mv[4]]
            valid = np.ones(len(moves), dtype=bool)
            if need:
                ends = np.array([moves[j][2] for j in need])
                valid[need] = ~segments_hit_static(np.repeat(q[None, :], len(need), 0), ends, sc.robot_radius,
                                                   sc.blocked)
            for m in range(depth):  # stay m steps at q, then move
                if not home[i] > t0 + m * self.dt + _EPS:
                    break
                tm = t0 + m * self.dt
                nxt = layers[m + 1]
                if any(valid[j] and mv[3] > tm + _EPS and nxt[mv[1], mv[0]] for j, mv in enumerate(moves)):
                    out[i] = True
                    break
        return out

    def deepest(self, belief: Belief, points: NDArray, t0: float, cap: int) -> tuple[int, NDArray[np.bool_]]:
        """``(d, held)``: the deepest escape any of the points holds at ``t0``, up to ``cap`` steps, and
        which points hold one that deep (a bisection over the depth: holding ``d`` implies ``d - 1``)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        held = self.depths(belief, points, t0, cap)
        if held.any():
            return cap, held
        lo, lo_held = 0, np.ones(len(points), dtype=bool)
        hi = cap  # not held by any
        while hi - lo > 1:
            mid = (lo + hi) // 2
            ok = self.depths(belief, points, t0, mid)
            if ok.any():
                lo, lo_held = mid, ok
            else:
                hi = mid
        return lo, lo_held
