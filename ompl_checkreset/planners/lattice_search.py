"""LatticeSearch: GridSearch's A* and string pulling over the static map's node lattice (narrow passages).

The bridge uses it in place of :class:`~ompl_checkreset.planners.grid_search.GridSearch`
when the static map's sub-cell raster does not connect the robot's start and
goal but the node lattice does (:mod:`ompl_checkreset.static_planning`). The
graph: every lattice node ``(j / k, i / k)`` that keeps ``radius + margin``
from the walls and whose sub-cell ``[i, j]`` (clipped to the raster) is free
of the moving part of the planning raster (footprints, other robots); 8-connected,
no corner cutting: every edge then keeps ``radius + margin`` from the walls
(the lattice's lemma, in ``static_planning``). The start and goal join their
nearest nodes by straight motions that keep ``radius`` from the walls;
string pulling accepts a shortcut when it keeps ``radius + margin`` from the
walls (exact, :func:`ompl_checkreset.geometry.segments_hit_static`) and
touches no blocked sub-cell of the moving part (:class:`common.RasterLine`).
Clearance from the moving part as GridSearch's (``margin`` sub-cells grown, first), not from the
walls: paths through a static map are then as short as the lattice allows.
Deterministic: no randomness.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.planners.common import (
    RasterLine,
    drop_repeats,
    guarded,
    query_endpoints,
    set_solution,
    status,
    string_pull,
)
from ompl_checkreset.planners.grid_search import dilate, grid_path

# How far from its start or goal the search looks for a node to join, cells.
ATTACH_REACH = 3.0
# Nodes tried at each end (nearest first) before giving up.
ATTACH_TRIES = 4


def node_free(nodes: NDArray[np.bool_], moving: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Free nodes: static ``nodes`` (kH + 1, kW + 1) whose sub-cell in ``moving`` (kH, kW) is free (a node on
    the raster's far edge looks up the last sub-cell, as the validity function does)."""
    rows, cols = moving.shape
    ri = np.minimum(np.arange(nodes.shape[0]), rows - 1)
    ci = np.minimum(np.arange(nodes.shape[1]), cols - 1)
    return nodes & ~moving[np.ix_(ri, ci)]


def plan_on_lattice(sp, moving: NDArray[np.bool_], start: NDArray, goal: NDArray, *, margin: int = 0
                    ) -> NDArray[np.float64] | None:
    """A path (M, 2), cells, from ``start`` to ``goal`` over the lattice of ``sp`` (a
    :class:`~ompl_checkreset.static_planning.StaticPlanning`) minus ``moving``; ``None`` if none."""
    k = sp.k
    free = node_free(sp.nodes, moving)
    s_nodes = sp.attach_nodes(tuple(start), ATTACH_REACH, free)[:ATTACH_TRIES]
    g_nodes = sp.attach_nodes(tuple(goal), ATTACH_REACH, free)[:ATTACH_TRIES]
    line = RasterLine(moving)
    mk = float(k)

    def moving_clear(a: NDArray, b: NDArray) -> bool:
        return line.clear(a[0] * mk, a[1] * mk, b[0] * mk, b[1] * mk)

    s_nodes = [tuple(n) for n in s_nodes if moving_clear(start, n[::-1] / mk)]
    g_nodes = [tuple(n) for n in g_nodes if moving_clear(goal, n[::-1] / mk)]
    if not s_nodes or not g_nodes:
        return None
    cells = None
    blocked = ~free
    walls = ~sp.nodes
    for s in s_nodes:
        for g in g_nodes:
            if margin > 0:
                # Clearance from what moves, not from the walls (the lattice keeps the margin from them).
                wide = walls | dilate(blocked & ~walls, margin, [s, g])
                cells, _ = grid_path(wide, s, g)
            if cells is None:
                cells, _ = grid_path(blocked, s, g)
            if cells is not None:
                break
        if cells is not None:
            break
    if cells is None:
        return None
    pts = np.vstack([np.asarray(start, dtype=float)[None, :], cells[:, ::-1] / mk,
                     np.asarray(goal, dtype=float)[None, :]])
    reach = sp.reach

    def clear(a: NDArray, b: NDArray) -> bool:
        return moving_clear(a, b) and not segments_hit_static(a, b, reach, sp.blocked)[0]

    # The ends keep their attach segments (they need only the robot's radius); the rest is shortened.
    inner = string_pull(pts[1:-1], clear)
    return drop_repeats(np.vstack([pts[:1], inner, pts[-1:]]))


class LatticeSearch(ob.Planner):
    """A* over the node lattice, then string pulling, as an OMPL planner (module docstring).

    Args:
        si: the space information (a 2D ``RealVectorStateSpace``).
        static: the :class:`~ompl_checkreset.static_planning.StaticPlanning` of the map.
        moving: the moving part of the planning raster (``[row = y k, col = x k]``).
        margin: sub-cells of clearance from ``moving`` kept where possible.
    """

    def __init__(self, si, static, moving: NDArray[np.bool_], *, margin: int = 0, name: str = "GridSearch"):
        super().__init__(si, name)
        self._static = static
        self._moving = np.asarray(moving, dtype=bool)
        self.margin = margin

    @guarded
    def solve(self, ptc):
        ends = query_endpoints(self, ptc)
        if ends is None:
            return status("INVALID_START")
        start, goal = ends
        path = plan_on_lattice(self._static, self._moving, start, goal, margin=self.margin)
        if path is None:
            return status("TIMEOUT") if ptc() else status("ABORT")
        return set_solution(self, path)

    def clear(self) -> None:
        super().clear()

