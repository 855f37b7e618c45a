"""Escapes for robots that cannot move sideways: the escape test of :mod:`.escape` over the robot's own moves.

A forward-only robot that turns at a bounded rate needs time to face away
from an obstacle coming at it, so a one-step safety test lets it drive into
poses from which no motion it can make keeps clear: cornered. As for the
disc (:mod:`.escape`), the loop commits to a step only if from its end pose
the robot can keep clear of every obstacle for ``horizon`` steps with no
further check, judged by the same arrival bounds (per sub-cell, the earliest
time any obstacle could touch the robot there: Euclidean and around walls,
never-seen obstacles by the unseen region's raster).

Here an escape is a *primitive* of the robot's model, ``T^a S^(L - a)``
stopped after any number of its steps and then held: ``a`` steps of a turn
move ``T``, then straight steps ``S``, each step of full length.

* ``diff-drive``: ``T`` turns in place by the turn-rate bound either way, or
  drives a full step on the tightest arc that bound allows; ``S`` drives
  straight ahead.
* ``car``: ``T`` drives a full step on an arc of the turning radius either
  way; ``S`` straight ahead. ``reeds-shepp``: the same forward and backward.

The family is closed under taking the rest: the rest of a primitive after
its first step is a primitive from that step's end, one step shorter. Its
first step is one of the fallback's candidates (stand, turn in place,
tightest arcs, straight; :func:`~ompl_checkreset.policies.curved.curved_fallback_step`),
so the argument of docs/concepts.md, "Escapes", holds unchanged: the bounds
only grow with new observations, so an escape found now stays one after a
check, and the robot can be cornered only after ``horizon`` steps in a row
on which no step held a full escape, each of them logged.

A primitive is tested exactly as the robot drives it: the chord of each
step (the simulation moves the robot in straight lines between steps) is
tested against the map (``shape.motions_hit_static``: exact for a disc,
conservative for a rectangle), and every sub-cell it meets must be left
before the bound reaches it; where it stops, the sub-cells holding the robot
must stay unreached until the horizon. Waiting before a primitive never
helps (every bound is a first arrival), so none is tried.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.kinematics import arc_ends
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.escape import Escapes
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.shape import motions_hit_static

_EPS = 1e-9


def model_moves(scenario: Scenario) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """``(turns, runs)``: the model's turn moves ``T`` and straight moves ``S`` (module docstring), each
    ``(length, curvature)`` over one step; a turn in place is ``(0, +-rate)`` (curvature read as turn)."""
    sc = scenario
    step = sc.robot_speed * sc.dt
    if sc.robot_model == "diff-drive":
        rate = sc.max_turn_rate * sc.dt
        return [(0.0, rate), (0.0, -rate), (step, rate / step), (step, -rate / step)], [(step, 0.0)]
    k = 1.0 / sc.turning_radius
    turns = [(step, k), (step, -k)]
    runs = [(step, 0.0)]
    if sc.robot_model == "reeds-shepp":
        turns += [(-step, k), (-step, -k)]
        runs += [(-step, 0.0)]
    return turns, runs


def _move(poses: NDArray, move: tuple[float, float]) -> NDArray[np.float64]:
    length, c = move
    if length == 0.0:  # a turn in place
        out = poses.copy()
        out[:, 2] += c
        return out
    return arc_ends(poses, length, c)


def primitives(scenario: Scenario, pose: NDArray, length: int) -> NDArray[np.float64]:
    """(P, length + 1, 3) every primitive ``T^a S^(length - a)`` of ``scenario``'s model from ``pose``
    (``a`` in ``0 .. length``; the pose after each step, the first row ``pose``; headings unwrapped)."""
    turns, runs = model_moves(scenario)
    start = np.asarray(pose, dtype=float).reshape(1, 3)
    seqs = []
    for run in runs:
        seqs.append([run] * length)
        for turn in turns:
            seqs += [[turn] * a + [run] * (length - a) for a in range(1, length + 1)]
    # Many primitives share their first steps; one row per primitive keeps the test vectorised.
    uniq = list(dict.fromkeys(tuple(s) for s in seqs))
    out = np.empty((len(uniq), length + 1, 3))
    out[:, 0] = start
    cur = np.repeat(start, len(uniq), axis=0)
    for j in range(length):
        nxt = np.empty_like(cur)
        for move in {s[j] for s in uniq}:
            rows = np.array([i for i, s in enumerate(uniq) if s[j] == move])
            nxt[rows] = _move(cur[rows], move)
        out[:, j + 1] = cur = nxt
    return out


def chord_cells(p0: NDArray, p1: NDArray, span: int) -> tuple[NDArray[np.int64], NDArray[np.int64],
                                                                 NDArray[np.float64], NDArray[np.bool_]]:
    """The sub-cells (closed unit squares, sub-cell coordinates) each segment ``p0[i] -> p1[i]`` meets, for
    many segments at once (every square it meets must be left in time: stricter than :func:`.escape.pieces`,
    where one square per stretch suffices): ``(ix, iy, leave, hit)``, each (M, span**2), the candidate
    squares of a ``span x span`` box from the segment's lower corner, ``leave`` the last fraction of the
    segment still in the square, ``hit`` whether it meets it at all. ``span`` must exceed the
    segments' extent in sub-cells by 2."""
    p0 = np.asarray(p0, dtype=float)
    p1 = np.asarray(p1, dtype=float)
    lo = np.floor(np.minimum(p0, p1) - 1e-9).astype(np.int64)
    hi = np.floor(np.maximum(p0, p1) + 1e-9).astype(np.int64)
    oy, ox = np.divmod(np.arange(span * span), span)
    ix = lo[:, 0:1] + ox[None, :]
    iy = lo[:, 1:2] + oy[None, :]
    hit = (ix <= hi[:, 0:1]) & (iy <= hi[:, 1:2])
    s0 = np.zeros(ix.shape)
    s1 = np.ones(ix.shape)
    d = p1 - p0
    for axis, cell in ((0, ix), (1, iy)):
        a = cell.astype(float)
        b = a + 1.0
        da = d[:, axis:axis + 1]
        q = p0[:, axis:axis + 1]
        still = np.abs(da) < 1e-15
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            u = (a - q) / da
            w = (b - q) / da
        s0 = np.where(still, s0, np.maximum(s0, np.minimum(u, w)))
        s1 = np.where(still, s1, np.minimum(s1, np.maximum(u, w)))
        hit &= ~still | ((a - 1e-9 <= q) & (q <= b + 1e-9))
    hit &= s0 <= s1 + 1e-9
    return ix, iy, np.minimum(1.0, s1 + 1e-9), hit


def _bound_at(a: NDArray, ix: NDArray, iy: NDArray) -> NDArray[np.float64]:
    """``a[iy, ix]``, and ``-inf`` (reached at once) for squares outside the window."""
    rows, cols = a.shape
    inside = (ix >= 0) & (ix < cols) & (iy >= 0) & (iy < rows)
    return np.where(inside, a[np.clip(iy, 0, rows - 1), np.clip(ix, 0, cols - 1)], -np.inf)


class PoseEscapes(Escapes):
    """The escape test over the model's primitives (module docstring). Points are poses ``(x, y, heading)``.

    Args:
        scenario: the world and the robot's model (``car``, ``reeds-shepp`` or ``diff-drive``).
        cells_per_unit: sub-cells per cell of the arrival bounds' raster.
        horizon: the full depth, in steps.
    """

    def __init__(self, scenario: Scenario, cells_per_unit: int, horizon: int):
        super().__init__(scenario, cells_per_unit, horizon)
        self._span = int(math.ceil(self.reach * self.k)) + 3
        self._canonical: dict[int, NDArray[np.float64]] = {}  # primitives from (0, 0, 0), by length

    def _primitives(self, pose: NDArray, length: int) -> NDArray[np.float64]:
        """:func:`primitives` from ``pose``: the ones from the origin (computed once per length), moved
        rigidly (a model's moves do not depend on where it stands or which way it faces)."""
        base = self._canonical.get(length)
        if base is None:
            base = self._canonical[length] = primitives(self.scenario, np.zeros(3), length)
        x, y, h = (float(v) for v in pose)
        c, s = math.cos(h), math.sin(h)
        out = np.empty_like(base)
        out[..., 0] = x + c * base[..., 0] - s * base[..., 1]
        out[..., 1] = y + s * base[..., 0] + c * base[..., 1]
        out[..., 2] = h + base[..., 2]
        return out

    def depth_of(self, belief: Belief, poses: NDArray, t0: float, cap: int) -> NDArray[np.int64]:
        """(M,) for each pose at ``t0``, the deepest escape it holds, up to ``cap`` steps (0: none)."""
        self.sync(belief)
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        out = np.zeros(len(poses), dtype=np.int64)
        if self.arrivals is None or not len(poses) or cap <= 0:
            return out
        r0, r1, c0, c1 = self._window(poses[:, :2], cap)
        a = self._raster(belief, r0, r1, c0, c1, t0 + cap * self.dt)
        for i, pose in enumerate(poses):
            out[i] = self._depth(a, (r0, c0), pose, t0, cap)
        return out

    def along_plan(self, belief: Belief, poses: NDArray, t1: float, free_steps: int, cap: int) -> int:
        """The deepest escape, up to ``cap`` steps, that follows a plan from ``t1`` for ``j`` steps and then
        one of the model's primitives, over every ``j`` up to ``free_steps``, the whole steps after ``t1``
        through which the plan (held at its end) is free of conflicts. ``poses[j]``: the plan's pose at
        ``t1 + j dt``. The rest of such an escape after its first step is one too (one step shorter), and
        its first step is the plan's: the fallback's extra candidate (module docstring)."""
        if free_steps < 0:
            return 0
        if free_steps >= cap:
            return cap
        self.sync(belief)
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)[: free_steps + 1]
        if self.arrivals is None:
            return free_steps
        r0, r1, c0, c1 = self._window(poses[:, :2], cap)
        a = self._raster(belief, r0, r1, c0, c1, t1 + cap * self.dt)
        best = free_steps  # follow the plan, then stand: free of conflicts through t1 + free_steps dt
        for j, pose in enumerate(poses):
            best = max(best, j + self._depth(a, (r0, c0), pose, t1 + j * self.dt, cap - j))
            if best >= cap:
                break
        return min(best, cap)

    def witness(self, belief: Belief, pose: NDArray, t0: float, depth: int) -> NDArray[np.float64] | None:
        """The poses, one per step, of an escape of ``depth`` steps from ``pose`` at ``t0`` (held at the
        last after it stops), or ``None`` if it holds none (for the tests and the docs)."""
        self.sync(belief)
        pose = np.asarray(pose, dtype=float)
        if self.arrivals is None:
            return None
        r0, r1, c0, c1 = self._window(pose[None, :2], depth)
        a = self._raster(belief, r0, r1, c0, c1, t0 + depth * self.dt)
        return self._depth(a, (r0, c0), pose, t0, depth, witness=True)

    def _depth(self, a: NDArray, origin: tuple[int, int], pose: NDArray, t0: float, cap: int,
               witness: bool = False):
        sc = self.scenario
        r0, c0 = origin
        prims = self._primitives(pose, cap)  # (P, cap + 1, 3)
        n_p = len(prims)
        p0 = prims[:, :-1].reshape(-1, 3)
        p1 = prims[:, 1:].reshape(-1, 3)
        static_ok = ~motions_hit_static(sc, p0, p1).reshape(n_p, cap)
        k = self.k
        origin_xy = np.array([c0, r0], dtype=float)
        ix, iy, leave, hit = chord_cells(p0[:, :2] * k - origin_xy, p1[:, :2] * k - origin_xy, self._span)
        arr = _bound_at(a, ix, iy)
        step_no = np.tile(np.arange(cap), n_p)[:, None]  # step j (0-based) runs over [t0 + j dt, t0 + (j+1) dt]
        t_leave = t0 + (step_no + leave) * self.dt
        chord_ok = (~hit | (arr > t_leave + _EPS)).all(axis=1).reshape(n_p, cap) & static_ok
        # Where it stops after step n: the squares holding the end point (for n = 0, the start).
        ends = np.where(hit & (leave >= 1.0 - 1e-8), arr, np.inf).min(axis=1).reshape(n_p, cap)
        q = pose[:2] * k - origin_xy
        sx, sy, _, shit = chord_cells(q[None, :], q[None, :], self._span)
        home = float(np.where(shit, _bound_at(a, sx, sy), np.inf).min())
        end_arr = np.concatenate([np.full((n_p, 1), home), ends], axis=1)  # (P, cap + 1)
        # The deepest m with the end unreached until t0 + m dt.
        with np.errstate(invalid="ignore"):
            m_max = np.ceil((end_arr - _EPS - t0) / self.dt) - 1
        m_max = np.clip(np.nan_to_num(m_max, nan=-1.0, posinf=cap, neginf=-1.0), -1, cap).astype(np.int64)
        prefix = np.concatenate([np.ones((n_p, 1), dtype=bool), np.cumprod(chord_ok, axis=1).astype(bool)], axis=1)
        n_steps = np.arange(cap + 1)[None, :]
        valid = prefix & (m_max >= n_steps)
        depth = np.where(valid, m_max, 0)
        if not witness:
            return int(depth.max(initial=0))
        if depth.max(initial=0) < cap:
            return None
        p, n = np.unravel_index(int(np.argmax(depth)), depth.shape)
        route = prims[p, : n + 1]
        return np.vstack([route, np.repeat(route[-1:], cap - n, axis=0)])

    def depths(self, belief: Belief, points: NDArray, t0: float, depth: int | None = None) -> NDArray[np.bool_]:
        """(M,) whether each pose, at ``t0``, holds an escape of ``depth`` steps (default: the horizon)."""
        depth = self.horizon if depth is None else int(depth)
        if depth <= 0:
            return np.ones(len(np.asarray(points).reshape(-1, 3)), dtype=bool)
        return self.depth_of(belief, points, t0, depth) >= depth

    def deepest(self, belief: Belief, points: NDArray, t0: float, cap: int) -> tuple[int, NDArray[np.bool_]]:
        """``(d, held)``: the deepest escape any of the poses holds at ``t0``, up to ``cap`` steps, and which
        poses hold one that deep."""
        d = self.depth_of(belief, points, t0, cap)
        best = int(d.max(initial=0))
        return best, d >= best

    def first_moves(self, robot: NDArray) -> NDArray[np.float64]:
        raise NotImplementedError("a pose escape's first moves are the curved fallback's candidates")
