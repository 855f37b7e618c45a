"""Clearance from footprints as an OMPL optimization objective (issue 8).

A plan that keeps farther from the obstacles' footprints is reached by them
later (they grow by ``obstacle_speed`` per unit of time after a check), so
the robot needs fewer checks, at the price of a longer path. The objective

    cost(path) = length(path) + weight * integral over the path of penalty(clearance) ds

with ``clearance`` the distance (cells) from a point to the nearest blocked
sub-cell of the planning raster (the static map plus the footprints at the
replan time) and

    penalty(c) = max(0, 1 - c / scale)

Why this penalty: it is zero beyond ``scale`` cells, so in open space the
objective *is* path length and plans are not pushed around for nothing; it is
bounded (1 at contact), so ``weight`` reads directly as "one cell of path at
zero clearance costs ``weight`` extra cells of length" (a detour is taken
when it saves ``1 / weight`` penalty-cells per cell it adds); and it is
linear, so the push away from a footprint is the same at every distance
inside ``scale`` (``1 / c`` would be unbounded at contact and flat farther
out, a barrier rather than a trade-off). ``scale`` is best set near how far
footprints grow between checks (``obstacle_speed * typical time between
checks``; about 20 cells on ``paper``).

What works in the ompl 2.0.1 wheel (measured, ``docs/ompl-notes.md``): a
Python subclass of ``ob.PathLengthOptimizationObjective`` overriding
``motionCost``. C++ calls the override, and keeps its own
``motionCostHeuristic`` (the straight-line distance) and cost-to-go
heuristic: both stay admissible, since this cost is never below the length,
and BIT* asks for the heuristic about 100 times as often as for a motion
cost (a Python heuristic made it twice as slow). Its informed sampler (the
ellipse of paths shorter than the best cost) stays sound for the same reason.
Subclassing ``StateCostIntegralObjective`` compiles but its ``stateCost`` is
never called from C++ (every path then costs its length);
``MultiOptimizationObjective`` sums its parts' motion costs but has no
heuristic (0), so informed planners search blind; ``setCostToGoHeuristic``
refuses Python callables. Each motion cost is one Python call, kept small:
one byte lookup per sample, a few samples per motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ompl import base as ob
from scipy.ndimage import distance_transform_edt


def clearance_field(blocked: NDArray[np.bool_], cells_per_unit: int) -> NDArray[np.float64]:
    """Distance (cells) from each sub-cell centre to the nearest blocked sub-cell centre.

    ``blocked`` is indexed ``[row = y * k, col = x * k]``; blocked sub-cells
    get 0, free ones at least ``1 / k``. The raster's edges are not obstacles
    (the world's border is not a footprint). With nothing blocked every value
    is ``inf``.
    """
    blocked = np.asarray(blocked, dtype=bool)
    if not blocked.any():
        return np.full(blocked.shape, np.inf)
    return distance_transform_edt(~blocked) / float(cells_per_unit)


def clearance_penalty(clearance: NDArray[np.float64], scale: float) -> NDArray[np.float64]:
    """``max(0, 1 - clearance / scale)``: 1 at contact, 0 from ``scale`` cells on."""
    return np.clip(1.0 - np.asarray(clearance, dtype=float) / float(scale), 0.0, 1.0)


class ClearanceCost:
    """The objective's arithmetic on coordinates, without OMPL.

    ``segment_cost(a, b)`` is ``|b - a| * (1 + weight * mean penalty)``, the
    mean taken at the midpoints of ``ceil(|b - a| / step)`` equal pieces,
    ``step = scale / 2``: the penalty changes by at most ``1 / scale`` per
    cell, so the mean is within ``1 / 8`` of the exact integral's, and a long
    edge cannot skim a footprint unseen between its ends. The penalty is
    stored in 1/255ths.
    """

    def __init__(self, blocked: NDArray[np.bool_], cells_per_unit: int, weight: float, scale: float):
        pen = clearance_penalty(clearance_field(blocked, cells_per_unit), scale)
        self.rows, self.cols = pen.shape
        self.k = float(cells_per_unit)
        self.weight = float(weight)
        self.scale = float(scale)
        self.step = 0.5 * float(scale)
        # As bytes: indexing bytes from a callback is several times faster
        # than a numpy scalar lookup, and building them is a memcpy (a list
        # of a million floats took 23 ms per replan).
        self._pen = np.rint(pen * 255.0).astype(np.uint8).tobytes()
        self._unit = self.weight / 255.0

    def _at(self, x: float, y: float) -> int:
        """Penalty (1/255ths) at a point (cells); points beyond the raster read its edge."""
        c = min(max(int(x * self.k), 0), self.cols - 1)
        r = min(max(int(y * self.k), 0), self.rows - 1)
        return self._pen[r * self.cols + c]

    def penalty(self, pts: ArrayLike) -> NDArray[np.float64]:
        """Weighted penalty, as the objective reads it, at points (N, 2), cells."""
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        return np.array([self._at(x, y) for x, y in pts], dtype=float) * self._unit

    def segment_cost(self, a, b) -> float:
        """The cost of the straight motion from ``a`` to ``b`` (coordinate pairs, cells)."""
        ax, ay = float(a[0]), float(a[1])
        dx, dy = float(b[0]) - ax, float(b[1]) - ay
        length = math.sqrt(dx * dx + dy * dy)
        n = int(length / self.step) + 1
        pen, cols, rows, k = self._pen, self.cols, self.rows, self.k
        total = 0
        for i in range(n):
            t = (i + 0.5) / n
            x, y = ax + t * dx, ay + t * dy
            c, r = int(x * k), int(y * k)
            total += pen[r * cols + c] if 0 <= c < cols and 0 <= r < rows else self._at(x, y)
        return length * (1.0 + total * self._unit / n)

    def path_cost(self, pts: ArrayLike) -> float:
        """The cost of a polyline (M, 2): the sum of its segments' costs."""
        pts = np.asarray(pts, dtype=float)
        return float(sum(self.segment_cost(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True)))


class ClearanceObjective(ob.PathLengthOptimizationObjective):
    """OMPL's path-length objective with :class:`ClearanceCost` as the motion cost.

    ``motionCostHeuristic`` and the cost-to-go stay OMPL's (C++) straight-line
    distances, admissible as the penalty is never negative. ``self.cost`` is
    the :class:`ClearanceCost`. Keep a reference to the objective for as long
    as OMPL may call it.
    """

    def __init__(self, si, blocked: NDArray[np.bool_], cells_per_unit: int, weight: float, scale: float):
        super().__init__(si)
        self.cost = ClearanceCost(blocked, cells_per_unit, weight, scale)
        self._segment = self.cost.segment_cost

    def stateCost(self, s) -> ob.Cost:  # noqa: N802 (OMPL's name)
        """The integrand at ``s``, cost per cell of path there (no planner bridged here calls it)."""
        return ob.Cost(1.0 + self.cost._at(s[0], s[1]) * self.cost._unit)

    def motionCost(self, s1, s2) -> ob.Cost:  # noqa: N802
        return ob.Cost(self._segment((s1[0], s1[1]), (s2[0], s2[1])))

    def motionCostHeuristic(self, s1, s2) -> ob.Cost:  # noqa: N802
        # Not inherited: OMPL's PathLengthOptimizationObjective::motionCostHeuristic
        # returns motionCost(), i.e. this penalised cost, which overestimates;
        # BIT* then takes its first solution as optimal and stops.
        dx, dy = s2[0] - s1[0], s2[1] - s1[1]
        return ob.Cost(math.sqrt(dx * dx + dy * dy))


def reduce_vertices(pts: NDArray[np.float64], cost: Callable[[NDArray, NDArray], float],
                    motion_ok: Callable[[NDArray, NDArray], bool]) -> NDArray[np.float64]:
    """A cost-aware vertex reduction of the polyline ``pts`` (M, 2); deterministic.

    From each kept vertex, go to the farthest later vertex whose straight
    segment costs no more than the path between them (``cost`` per segment)
    and is a valid motion (``motion_ok``, tried only when the cost allows),
    else to the next vertex. The endpoints are kept; the cost never rises.
    OMPL's ``reduceVertices`` and ``partialShortcutPath`` take any valid
    shortcut (and ``PathSimplifier.shortcutPath``, which checks the cost, is
    not bound in the ompl 2.0.1 wheel).
    """
    pts = np.asarray(pts, dtype=float)
    n = len(pts)
    if n < 3:
        return pts
    cum = np.concatenate([[0.0], np.cumsum([cost(pts[i], pts[i + 1]) for i in range(n - 1)])])
    keep = [0]
    i = 0
    while i < n - 1:
        nxt = i + 1
        for j in range(n - 1, i + 1, -1):
            along = cum[j] - cum[i]
            if cost(pts[i], pts[j]) <= along + 1e-9 * max(1.0, along) and motion_ok(pts[i], pts[j]):
                nxt = j
                break
        keep.append(nxt)
        i = nxt
    return pts[keep]
