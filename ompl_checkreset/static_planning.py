"""The static map as every planning part sees it: one object per (map, robot radius, margin, raster), built once.

Two representations of where the robot's centre may go, both exact about the
walls (conventions of :mod:`ompl_checkreset.geometry`; ``reach = radius + margin``):

* the **sub-cell raster** (``raster``, :func:`geometry.static_raster`): a
  sub-cell (side ``1 / k``) is free when *every* point of it keeps ``reach``
  from the blocked cells. Conservative: it closes any passage narrower than
  about ``2 reach + 2 / k`` (3 cells for the default robot), although the
  robot fits through narrower ones.
* the **node lattice** (``nodes``): the points ``(j / k, i / k)`` (for the
  default ``k = 2``: cell centres, cell edges and cell corners), each free when
  *it* keeps ``reach`` from the blocked cells and lies inside the robot's
  bounds ``[radius, side - radius]``. Cell edges are lattice lines, so the
  distance to any blocked cell is monotone along an edge of the lattice, and
  within a lattice square its minimum is at a corner: a straight move between
  two 4-adjacent free nodes, or a diagonal one whose two orthogonal neighbours
  are free (no corner cutting), keeps ``reach`` from the walls all the way.
  The centre line of every straight corridor of whole cells is a lattice line,
  so a corridor ``w`` cells wide is open exactly when ``w >= 2 reach``
  (:func:`passage_rule`).

Which one plans (:meth:`StaticPlanning.mode`): the sub-cell raster when it
connects the start and the goal (the representation the planners always
used: the same plans, the same traces), else the lattice. The connectivity
check and the default endpoints (:mod:`ompl_checkreset.maps`) and the
planner's validity (:meth:`StaticPlanning.validity_fn`) read the same object.
"""

from __future__ import annotations

import functools
import math
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static, static_raster

MODES = ("subcell", "lattice")
# The planners' own: how far from a start or goal ``planning.attach_point`` looks for room, cells.
ATTACH_REACH = 3.0
_CACHE_SIZE = 4


def passage_rule(robot_radius: float, margin: float) -> float:
    """The narrowest straight passage the robot may plan through, cells: ``2 * (robot_radius + margin)``."""
    return 2.0 * (robot_radius + margin)


def node_clearance_ok(blocked: NDArray[np.bool_], reach: float, k: int) -> NDArray[np.bool_]:
    """(kH + 1, kW + 1) whether each lattice point ``(j / k, i / k)`` keeps at least ``reach`` from every
    blocked cell (distance to the unit square; exact, as :func:`geometry.discs_hit_static` with ``reach``)."""
    h, w = blocked.shape
    ok = np.ones((h * k + 1, w * k + 1), dtype=bool)
    if not blocked.any():
        return ok
    xs = np.arange(w * k + 1) / k
    ys = np.arange(h * k + 1) / k
    # A node on a cell edge belongs to both cells: offsets from the cell below/left of it.
    base_c = np.floor(xs).astype(np.int64)
    base_r = np.floor(ys).astype(np.int64)
    n = int(math.ceil(reach)) + 1
    r2 = reach * reach
    for dy in range(-n, n + 1):
        cy = base_r + dy
        vy = (cy >= 0) & (cy < h)
        gy = np.maximum(np.maximum(cy - ys, ys - (cy + 1.0)), 0.0)
        near_y = vy & (gy * gy < r2)
        if not near_y.any():
            continue
        rows = np.flatnonzero(near_y)
        for dx in range(-n, n + 1):
            cx = base_c + dx
            vx = (cx >= 0) & (cx < w)
            gx = np.maximum(np.maximum(cx - xs, xs - (cx + 1.0)), 0.0)
            near_x = vx & (gx * gx < r2)
            if not near_x.any():
                continue
            cols = np.flatnonzero(near_x)
            near = gy[rows, None] ** 2 + gx[None, cols] ** 2 < r2
            blk = blocked[cy[rows][:, None], cx[cols][None, :]]
            hit = near & blk
            if hit.any():
                sub = ok[np.ix_(rows, cols)]
                sub &= ~hit
                ok[np.ix_(rows, cols)] = sub
    return ok


def _in_bounds_1d(n_nodes: int, k: int, side: int, r: float) -> NDArray[np.bool_]:
    c = np.arange(n_nodes) / k
    return (c >= r) & (c <= side - r)


@dataclass(frozen=True, eq=False)
class StaticPlanning:
    """The static map for a robot of ``radius`` with planning ``margin`` on a raster of ``k`` sub-cells per cell.

    Build with :func:`static_planning` (cached: one per map and parameters).
    """

    blocked: NDArray[np.bool_] = field(repr=False)
    radius: float
    margin: float
    k: int

    @property
    def reach(self) -> float:
        return self.radius + self.margin

    @functools.cached_property
    def raster(self) -> NDArray[np.bool_]:
        """The conservative sub-cell raster (:func:`geometry.static_raster`), read-only."""
        out = static_raster(self.blocked, self.radius, self.k, self.margin)
        out.setflags(write=False)
        return out

    @functools.cached_property
    def subcell_free(self) -> NDArray[np.bool_]:
        """Sub-cells where the sub-cell planner may put the robot's centre: off ``raster``, inside the bounds."""
        h, w = self.blocked.shape
        r, k = self.radius, self.k
        free = ~self.raster
        (r0, r1), (c0, c1) = kept_range(h, r, k), kept_range(w, r, k)
        free[:r0] = False
        free[max(r1 + 1, 0) :] = False
        free[:, :c0] = False
        free[:, max(c1 + 1, 0) :] = False
        free.setflags(write=False)
        return free

    @functools.cached_property
    def subcell_labels(self) -> tuple[NDArray[np.int32], int]:
        """8-connected components of ``subcell_free`` (OMPL's motion check cuts the corner where two free
        sub-cells touch diagonally: safe, the margin is half its step)."""
        from scipy import ndimage

        labels, n = ndimage.label(self.subcell_free, structure=np.ones((3, 3), dtype=bool))
        return labels, int(n)

    @functools.cached_property
    def nodes(self) -> NDArray[np.bool_]:
        """(kH + 1, kW + 1) free lattice nodes: ``reach`` from the walls, inside the bounds; read-only."""
        h, w = self.blocked.shape
        ok = node_clearance_ok(self.blocked, self.reach, self.k)
        ok &= _in_bounds_1d(ok.shape[0], self.k, h, self.radius)[:, None]
        ok &= _in_bounds_1d(ok.shape[1], self.k, w, self.radius)[None, :]
        ok.setflags(write=False)
        return ok

    @functools.cached_property
    def node_labels(self) -> tuple[NDArray[np.int32], int]:
        """4-connected components of ``nodes``: a diagonal move without corner cutting joins nodes that
        are 4-connected anyway, so these are the components of the 8-connected lattice graph."""
        from scipy import ndimage

        labels, n = ndimage.label(self.nodes)
        return labels, int(n)

    # -- attaching a point ---------------------------------------------------------

    @functools.cached_property
    def roomy(self) -> NDArray[np.bool_]:
        """Sub-cells off ``raster`` whose 8 neighbours are too (beyond the raster: ignored): where
        ``planning.attach_point`` attaches a start or goal in the sub-cell planner."""
        from scipy import ndimage

        out = ~ndimage.maximum_filter(self.raster, size=3, mode="constant", cval=False)
        out.setflags(write=False)
        return out

    def subcell_components_at(self, p: tuple[float, float], reach: float = ATTACH_REACH) -> set[int]:
        """Sub-cell components the sub-cell planner can start from at ``p``: its sub-cell's if it is
        ``roomy``, or those of roomy sub-cells within ``reach`` joined to ``p`` by an exactly valid straight
        motion (as ``planning.attach_point`` does)."""
        labels, _ = self.subcell_labels
        roomy = self.roomy
        h, w = self.blocked.shape
        r, k = self.radius, self.k
        row, col = int(sub_index(p[1], h, r, k)), int(sub_index(p[0], w, r, k))
        if labels[row, col] and roomy[row, col]:
            return {int(labels[row, col])}
        r0, r1 = max(0, math.floor((p[1] - reach) * k)), min(h * k, math.ceil((p[1] + reach) * k) + 1)
        c0, c1 = max(0, math.floor((p[0] - reach) * k)), min(w * k, math.ceil((p[0] + reach) * k) + 1)
        window = np.where(roomy[r0:r1, c0:c1], labels[r0:r1, c0:c1], 0)
        cy = (np.arange(r0, r1) + 0.5) / k
        cx = (np.arange(c0, c1) + 0.5) / k
        near = (window > 0) & ((cy[:, None] - p[1]) ** 2 + (cx[None, :] - p[0]) ** 2 <= reach**2)
        ii, jj = np.nonzero(near)
        if ii.size == 0:
            return set()
        # Each free sub-cell's point nearest to p (inside it and the robot's bounds): the planner
        # attaches along any ray, not only to sub-cell centres.
        lo = np.stack([(c0 + jj) / k, (r0 + ii) / k], axis=1)
        hi = lo + 1.0 / k - 1e-6
        q = np.clip(np.clip(np.asarray(p, dtype=float), lo, hi), r, np.array([w - r, h - r]))
        ok = ~segments_hit_static(np.broadcast_to(np.asarray(p), q.shape), q, r, self.blocked)
        return {int(v) for v in window[ii[ok], jj[ok]]}

    def attach_nodes(self, p: tuple[float, float], reach: float = ATTACH_REACH,
                     free: NDArray[np.bool_] | None = None) -> NDArray[np.int64]:
        """(M, 2) lattice nodes ``(row, col)`` within ``reach`` of ``p`` that a straight motion keeping
        ``radius`` from the walls joins to it, nearest first (``free``: the nodes allowed, default ``nodes``)."""
        free = self.nodes if free is None else free
        k = self.k
        rows, cols = free.shape
        r0, r1 = max(0, math.floor((p[1] - reach) * k)), min(rows, math.ceil((p[1] + reach) * k) + 1)
        c0, c1 = max(0, math.floor((p[0] - reach) * k)), min(cols, math.ceil((p[0] + reach) * k) + 1)
        ii, jj = np.nonzero(free[r0:r1, c0:c1])
        ii, jj = ii + r0, jj + c0
        d2 = (jj / k - p[0]) ** 2 + (ii / k - p[1]) ** 2
        near = d2 <= reach * reach
        ii, jj, d2 = ii[near], jj[near], d2[near]
        order = np.argsort(d2, kind="stable")
        ii, jj = ii[order], jj[order]
        q = np.stack([jj / k, ii / k], axis=1)
        ok = ~segments_hit_static(np.broadcast_to(np.asarray(p, dtype=float), q.shape), q, self.radius,
                                  self.blocked) if len(q) else np.zeros(0, dtype=bool)
        return np.stack([ii[ok], jj[ok]], axis=1).astype(np.int64)

    def node_components_at(self, p: tuple[float, float], reach: float = ATTACH_REACH) -> set[int]:
        labels, _ = self.node_labels
        return {int(labels[i, j]) for i, j in self.attach_nodes(p, reach)}

    def connects(self, start: tuple[float, float], goal: tuple[float, float], mode: str) -> bool:
        if mode == "subcell":
            return bool(self.subcell_components_at(start) & self.subcell_components_at(goal))
        return bool(self.node_components_at(start) & self.node_components_at(goal))

    def mode(self, start: tuple[float, float], goal: tuple[float, float]) -> str:
        """``"subcell"`` when the sub-cell raster connects ``start`` and ``goal`` (or the map has no blocked
        cell), else ``"lattice"`` (module docstring)."""
        if not self.blocked.any() or self.connects(start, goal, "subcell"):
            return "subcell"
        return "lattice"

    # -- the exact test of a state ---------------------------------------------------

    @functools.cached_property
    def _classes(self) -> bytes:
        """Per sub-cell: 0 every point keeps ``reach`` (off ``raster``), 1 the sub-cell lies in a blocked
        cell, 2 neither (a state there is tested exactly)."""
        k = self.k
        cls = np.where(self.raster, 2, 0).astype(np.uint8)
        inside = np.repeat(np.repeat(self.blocked, k, axis=0), k, axis=1)
        cls[inside] = 1
        return cls.tobytes()

    def point_ok(self) -> Callable[[float, float], bool]:
        """A scalar exact test: whether the point keeps ``reach`` from every blocked cell."""
        h, w = self.blocked.shape
        table = np.ascontiguousarray(self.blocked).tobytes()
        rr = self.reach
        r2 = rr * rr

        def ok(x: float, y: float) -> bool:
            for cy in range(max(0, math.floor(y - rr)), min(h - 1, math.floor(y + rr)) + 1):
                gy = max(cy - y, y - cy - 1.0, 0.0)
                gy2 = gy * gy
                if gy2 >= r2:
                    continue
                base = cy * w
                for cx in range(max(0, math.floor(x - rr)), min(w - 1, math.floor(x + rr)) + 1):
                    if table[base + cx]:
                        gx = max(cx - x, x - cx - 1.0, 0.0)
                        if gx * gx + gy2 < r2:
                            return False
            return True

        return ok

    def validity_fn(self, moving: NDArray[np.bool_]) -> Callable[[object], bool]:
        """A validity callable for OMPL (lattice mode): the state's sub-cell free in ``moving`` (the
        footprints and other robots, ``[row = y k, col = x k]``) and the state itself ``reach`` from the walls."""
        k = float(self.k)
        rows, cols = moving.shape
        table = np.ascontiguousarray(moving, dtype=bool).tobytes()
        cls = self._classes
        exact = self.point_ok()

        def is_valid(state) -> bool:
            x, y = state[0], state[1]
            u, v = x * k, y * k
            if not (0.0 <= u <= cols and 0.0 <= v <= rows):
                return False
            i = min(int(v), rows - 1) * cols + min(int(u), cols - 1)
            if table[i]:
                return False
            c = cls[i]
            return c == 0 or (c == 2 and exact(x, y))

        return is_valid


def kept_range(side: int, r: float, k: int) -> tuple[int, int]:
    """First and last sub-cell along an axis that holds a robot centre in ``[r, side - r]``.

    As the planner maps a state to its sub-cell (``floor(coordinate * k)``, the far
    edge into the last one); empty (first > last) when the robot does not fit.
    """
    return math.floor(r * k), min(math.floor((side - r) * k), side * k - 1)


def sub_index(coord: NDArray | float, side: int, r: float, k: int) -> NDArray[np.int64]:
    """Sub-cell index of coordinates in ``[r, side - r]``, as the planner maps them."""
    lo, hi = kept_range(side, r, k)
    hi = max(hi, 0)
    return np.clip(np.floor(np.asarray(coord, dtype=float) * k).astype(np.int64), min(lo, hi), hi)


_cache: OrderedDict[tuple, StaticPlanning] = OrderedDict()


def static_planning(blocked: NDArray[np.bool_], radius: float, margin: float, k: int) -> StaticPlanning:
    """The :class:`StaticPlanning` of a map, built once per map array and parameters (the last few are
    kept: the connectivity check, the default endpoints and each robot's planner share them)."""
    key = (id(blocked), blocked.shape, float(radius), float(margin), int(k))
    found = _cache.get(key)
    if found is not None and found.blocked is blocked:
        _cache.move_to_end(key)
        return found
    if blocked.flags.writeable:
        # A map that may change under the cache is not cached.
        return StaticPlanning(blocked.copy(), float(radius), float(margin), int(k))
    sp = StaticPlanning(blocked, float(radius), float(margin), int(k))
    _cache[key] = sp
    while len(_cache) > _CACHE_SIZE:
        _cache.popitem(last=False)
    return sp
