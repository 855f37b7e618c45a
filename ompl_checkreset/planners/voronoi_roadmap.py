"""VoronoiRoadmap: the source paper's configuration-space planner, on the planning raster.

The paper plans with Dijkstra over a graph built from a Voronoi diagram (and
its dual, the Delaunay triangulation) of the obstacles, and when the path
found is already in conflict, ``find_clear_path`` "recursively calls for a
new path with additional waypoints determined by finding nearby obstacles
and splitting the difference in distance". Here:

1. **Sites**: the centres of the blocked sub-cells on the boundary of the
   blocked region (a free 4-neighbour), thinned to one per ``spacing``
   sub-cells, and points every ``spacing`` sub-cells along the raster's edge
   (the walls).
2. **Roadmap**: the vertices of ``scipy.spatial.Voronoi`` of the sites that
   lie in free sub-cells, and its finite ridges between them whose motion the
   raster accepts, sampled every quarter sub-cell (finer than the bridge's
   motion checks, which sample every half sub-cell). Voronoi edges run
   midway between the nearest sites, and the paper's configuration space
   looks for the path farthest from the obstacles: an edge weighs its
   length times ``1 + c / clearance`` (the smaller clearance of its ends,
   at least half a sub-cell; ``c`` two cells by default). With plain
   lengths, paths on `dense` ran along the map's edge between the wall and
   the footprints, whose growth closed them at once: 185 checks a run
   (median of 6 seeds); with the clearance term 17 (docs/planners.md).
3. **Query**: start and goal are joined to up to 16 nearest roadmap
   vertices they see (the exact segment test, ``common.RasterLine``), and
   ``scipy.sparse.csgraph.dijkstra`` finds the shortest roadmap path.
4. **find_clear_path**: every segment of the path is tested exactly; one
   that conflicts is split at a waypoint midway between the nearest blocked
   site to its midpoint and the nearest one on the other side, and both
   halves are tested again, recursively (depth 6). A segment still in
   conflict takes its roadmap edge out, and Dijkstra runs again (up to 8
   times).
5. **Shortening** (``shorten``, off by default): line-of-sight string
   pulling with the exact test, which gives up the Voronoi path's clearance
   for length (on `dense`: 1.041 instead of 1.073 path over straight line,
   23.5 instead of 17 checks).

Deterministic: Qhull is deterministic for a given input order, and the sites
are taken in raster order.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.planners.common import (
    RasterLine,
    RasterPlanner,
    string_pull,
)

_LINK = 16  # roadmap vertices tried per endpoint
_SPLIT_DEPTH = 6
_REPLANS = 8


def sites(blocked: NDArray[np.bool_], spacing: int) -> NDArray[np.float64]:
    """(N, 2) Voronoi sites, grid units (u, w): blocked boundary sub-cells, one per ``spacing`` x
    ``spacing`` block, and the raster's edge every ``spacing`` sub-cells."""
    b = np.asarray(blocked, dtype=bool)
    rows, cols = b.shape
    free = ~b
    edge = np.zeros_like(b)
    edge[1:] |= free[:-1]
    edge[:-1] |= free[1:]
    edge[:, 1:] |= free[:, :-1]
    edge[:, :-1] |= free[:, 1:]
    edge &= b
    r, c = np.nonzero(edge)
    # One site per block (the first in raster order).
    key = (r // spacing) * (cols // spacing + 1) + c // spacing
    _, first = np.unique(key, return_index=True)
    pts = np.column_stack([c[first] + 0.5, r[first] + 0.5])
    t = np.arange(0, max(rows, cols) + spacing, spacing, dtype=float)
    tu, tw = t[t <= cols], t[t <= rows]
    border = np.vstack([np.column_stack([tu, np.zeros_like(tu)]), np.column_stack([tu, np.full_like(tu, rows)]),
                        np.column_stack([np.zeros_like(tw), tw]), np.column_stack([np.full_like(tw, cols), tw])])
    return np.vstack([pts, border])


def _sampled_clear(blocked: NDArray[np.bool_], a: NDArray, b: NDArray, step: float = 0.25) -> NDArray[np.bool_]:
    """Per segment ``a[i] -> b[i]`` (grid units): every sample ``step`` apart lies in a free sub-cell."""
    rows, cols = blocked.shape
    length = np.hypot(*(b - a).T)
    n = np.maximum(2, np.ceil(length / step).astype(np.int64) + 1)
    seg = np.repeat(np.arange(len(a)), n)
    start = np.cumsum(n) - n
    f = (np.arange(int(n.sum())) - np.repeat(start, n)) / np.repeat(n - 1, n)
    p = a[seg] + f[:, None] * (b - a)[seg]
    c = np.floor(p[:, 0]).astype(np.int64)
    r = np.floor(p[:, 1]).astype(np.int64)
    inside = (c >= 0) & (r >= 0) & (c <= cols) & (r <= rows)
    hit = ~inside | blocked[np.clip(r, 0, rows - 1), np.clip(c, 0, cols - 1)]
    bad = np.zeros(len(a), dtype=bool)
    np.logical_or.at(bad, seg, hit)
    return ~bad


class Roadmap:
    """The Voronoi roadmap of a raster (module docstring, steps 1 and 2), grid units."""

    def __init__(self, blocked: NDArray[np.bool_], spacing: int = 2, clearance_weight: float = 0.0,
                 box: tuple[float, float, float, float] | None = None):
        from scipy.spatial import Voronoi

        self.clearance_weight = float(clearance_weight)
        self.blocked = np.asarray(blocked, dtype=bool)
        rows, cols = self.blocked.shape
        self.sites = sites(self.blocked, spacing)
        site_blocked = self.sites[: len(self.sites)]
        self._site_tree = None
        self._site_pts = site_blocked
        vor = Voronoi(self.sites)
        v = vor.vertices
        c = np.floor(v[:, 0]).astype(np.int64)
        r = np.floor(v[:, 1]).astype(np.int64)
        ok = (c >= 0) & (r >= 0) & (c < cols) & (r < rows)
        ok[ok] = ~self.blocked[r[ok], c[ok]]
        ridges = np.asarray(vor.ridge_vertices, dtype=np.int64)
        ridges = ridges[(ridges >= 0).all(axis=1)]
        ridges = ridges[ok[ridges[:, 0]] & ok[ridges[:, 1]]]
        ridges = ridges[ridges[:, 0] != ridges[:, 1]]
        if len(ridges):
            ridges = ridges[_sampled_clear(self.blocked, v[ridges[:, 0]], v[ridges[:, 1]])]
        # Renumber the vertices in use; each vertex's clearance is its distance to the sites it is
        # equidistant from (grid units).
        used = np.unique(ridges)
        index = np.full(len(v), -1, dtype=np.int64)
        index[used] = np.arange(len(used))
        self.vertices = v[used]
        self.edges = index[ridges]
        from scipy.spatial import cKDTree

        self.clearance = cKDTree(self.sites).query(self.vertices)[0] if len(used) else np.empty(0)
        self.line = RasterLine(self.blocked, box)

    def site_tree(self):
        from scipy.spatial import cKDTree

        if self._site_tree is None:
            self._site_tree = cKDTree(self._site_pts)
        return self._site_tree

    def clear(self, p: NDArray, q: NDArray) -> bool:
        return self.line.clear(p[0], p[1], q[0], q[1])

    def query(self, s: NDArray, g: NDArray, banned: set[tuple[int, int]]) -> NDArray[np.float64] | None:
        """Dijkstra over the roadmap from ``s`` to ``g`` (grid units), without the ``banned`` edges
        (vertex pairs; ``-1`` is the start, ``-2`` the goal): the vertices of the path, or ``None``."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra
        from scipy.spatial import cKDTree

        n = len(self.vertices)
        if self.clear(s, g) and (-1, -2) not in banned:
            return np.vstack([s, g])
        if n == 0:
            return None
        tree = cKDTree(self.vertices)
        rows, cols, w = [], [], []
        e = self.edges
        keep = np.array([(int(a), int(b)) not in banned and (int(b), int(a)) not in banned for a, b in e],
                        dtype=bool) if banned else np.ones(len(e), dtype=bool)
        e = e[keep]
        rows.append(e[:, 0])
        cols.append(e[:, 1])
        # Length, made dearer where the edge's ends are near obstacles: the paper's configuration space
        # prefers the paths farthest from them.
        length = np.hypot(*(self.vertices[e[:, 0]] - self.vertices[e[:, 1]]).T)
        near = np.minimum(self.clearance[e[:, 0]], self.clearance[e[:, 1]])
        w.append(length * (1.0 + self.clearance_weight / np.maximum(near, 0.5)))
        for node, p in ((n, s), (n + 1, g)):
            tag = -1 if node == n else -2
            _, near = tree.query(p, k=min(_LINK, n))
            for j in np.atleast_1d(near):
                j = int(j)
                if (tag, j) in banned or not self.clear(p, self.vertices[j]):
                    continue
                rows.append(np.array([node]))
                cols.append(np.array([j]))
                w.append(np.array([math.dist(p, self.vertices[j])]))
        r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
        graph = coo_matrix((np.maximum(ww, 1e-12), (r, c)), shape=(n + 2, n + 2)).tocsr()
        dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
        if not np.isfinite(dist[n + 1]):
            return None
        order = [n + 1]
        while order[-1] != n:
            order.append(int(pred[order[-1]]))
        order.reverse()
        pts = np.vstack([s] + [self.vertices[i] for i in order[1:-1]] + [g])
        self.last_ids = [-1] + order[1:-1] + [-2]
        return pts

    def split(self, p: NDArray, q: NDArray, depth: int = 0) -> list[NDArray] | None:
        """``find_clear_path`` on one segment: ``[p, ..., q]`` clear under the exact test, splitting the
        difference between the nearest sites on both sides of its midpoint; ``None`` if it cannot."""
        if self.clear(p, q):
            return [p, q]
        if depth >= _SPLIT_DEPTH:
            return None
        m = 0.5 * (p + q)
        tree = self.site_tree()
        _, idx = tree.query(m, k=min(16, len(self._site_pts)))
        near = self._site_pts[np.atleast_1d(idx)]
        d1 = near[0] - m
        other = near[(near - m) @ d1 < 0]
        w = 0.5 * (near[0] + other[0]) if len(other) else m - d1
        if not self.line.clear(w[0], w[1], w[0], w[1]) or np.allclose(w, p) or np.allclose(w, q):
            return None
        left = self.split(p, w, depth + 1)
        right = self.split(w, q, depth + 1) if left is not None else None
        if left is None or right is None:
            return None
        return left[:-1] + right


def plan_on_raster(blocked: NDArray[np.bool_], k: float, start: NDArray, goal: NDArray, *,
                   origin: NDArray | None = None, shorten: bool = False, spacing: int = 2,
                   clearance_weight: float = 0.0, box: tuple[float, float, float, float] | None = None,
                   stats: dict | None = None) -> NDArray[np.float64] | None:
    """A path (M, 2), cells, from ``start`` to ``goal`` over the raster's Voronoi roadmap (module
    docstring), or ``None``. ``clearance_weight``: ``c`` in sub-cells; ``box``: the state space's
    bounds in grid units (every segment stays in it)."""
    o = np.zeros(2) if origin is None else np.asarray(origin, dtype=float)
    s = (np.asarray(start, dtype=float) - o) * k
    g = (np.asarray(goal, dtype=float) - o) * k
    t0 = time.perf_counter()
    rm = Roadmap(blocked, spacing, clearance_weight, box)
    t1 = time.perf_counter()
    banned: set[tuple[int, int]] = set()
    path = None
    splits = 0
    for _ in range(_REPLANS):
        pts = rm.query(s, g, banned)
        if pts is None:
            break
        ids = getattr(rm, "last_ids", [-1, -2]) if len(pts) > 2 else [-1, -2]
        out = [pts[0]]
        bad = None
        for i in range(len(pts) - 1):
            piece = rm.split(pts[i], pts[i + 1])
            if piece is None:
                bad = (ids[i], ids[i + 1])
                break
            splits += len(piece) - 2
            out += piece[1:]
        if bad is None:
            path = np.vstack(out)
            break
        banned.add(bad)
    if stats is not None:
        stats.update(roadmap_s=t1 - t0, query_s=time.perf_counter() - t1, vertices=len(rm.vertices),
                     edges=len(rm.edges), splits=splits, banned=len(banned))
    if path is None:
        return None
    if shorten:
        path = string_pull(path, rm.clear)
    return path / k + o


class VoronoiRoadmap(RasterPlanner):
    """The paper's Voronoi / Dijkstra planner as an OMPL planner (module docstring).

    Args:
        si, blocked, cells_per_unit: as :class:`~ompl_checkreset.planners.common.RasterPlanner`.
        shorten: string pulling after the search (off by default).
        spacing: sub-cells between sites.
        clearance_cells: ``c`` of the edge weights, cells (module docstring).
    """

    def __init__(self, si, blocked: NDArray[np.bool_] | None = None, cells_per_unit: float = 2, *,
                 shorten: bool = False, spacing: int = 2, clearance_cells: float = 2.0,
                 name: str = "VoronoiRoadmap"):
        super().__init__(si, blocked, cells_per_unit, name)
        self.shorten = shorten
        self.spacing = spacing
        self.clearance_cells = clearance_cells

    def plan(self, blocked, k, start, goal, origin, box, stats):
        return plan_on_raster(blocked, k, start, goal, origin=origin, shorten=self.shorten, spacing=self.spacing,
                              clearance_weight=self.clearance_cells * k, box=box, stats=stats)
