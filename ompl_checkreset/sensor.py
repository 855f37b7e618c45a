"""What the robot can learn: a check observes true obstacle positions in range.

The sensor model (docs/concepts.md, "Limited sensor range"): a check at the
robot's position ``p`` sees obstacle ``i`` when its centre is within
``sensor_range`` of ``p`` and, with ``line_of_sight``, the straight segment
from ``p`` to the centre of the map cell holding the obstacle's centre
crosses no blocked cell (exactly, touching a corner does not block).
Occlusion is resolved per map cell so that the robot can compute exactly
which cells a check could see into (:func:`cleared_subcells`): that is the
negative information about the obstacles it did not see. Obstacles do not
occlude each other. Identities are observed: the robot knows which obstacle
it sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.world import World


def cell_of(points: ArrayLike, shape_rc: tuple[int, int]) -> NDArray[np.int64]:
    """(M, 2) ``(col, row)`` of the map cell holding each point (the border clipped inside)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    h, w = shape_rc
    return np.column_stack([np.clip(np.floor(p[:, 0]), 0, w - 1), np.clip(np.floor(p[:, 1]), 0, h - 1)]).astype(
        np.int64)


def cells_in_sight(origin: ArrayLike, cells: ArrayLike, blocked: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """(M,) whether the segment from ``origin`` to each cell's centre crosses no blocked cell."""
    c = np.asarray(cells, dtype=float).reshape(-1, 2) + 0.5
    if len(c) == 0 or not blocked.any():
        return np.ones(len(c), dtype=bool)
    o = np.broadcast_to(np.asarray(origin, dtype=float).reshape(1, 2), c.shape)
    return ~segments_hit_static(o, c, 0.0, blocked)


def walls_in_window(blocked: NDArray[np.bool_], origin_rc: tuple[int, int], shape_rc: tuple[int, int],
                    cells_per_unit: int) -> NDArray[np.bool_]:
    """The static map over a window of the sub-cell raster: ``True`` on sub-cells of blocked cells."""
    k = int(cells_per_unit)
    rows = np.arange(origin_rc[0], origin_rc[0] + shape_rc[0]) // k
    cols = np.arange(origin_rc[1], origin_rc[1] + shape_rc[1]) // k
    return blocked[np.ix_(rows, cols)]


def cleared_subcells(
    robot_xy: ArrayLike,
    sensor_range: float,
    blocked: NDArray[np.bool_],
    cells_per_unit: int,
    *,
    line_of_sight: bool,
    walls_clear: bool,
) -> tuple[tuple[int, int], NDArray[np.bool_]]:
    """The sub-cells in which a check at ``robot_xy`` would have seen any obstacle centre.

    Conservative: a sub-cell counts only when all its points are within range
    and its map cell is in sight. With ``walls_clear`` (obstacles of positive
    radius never overlap a blocked cell), blocked cells count too.

    Returns:
        ``((row0, col0), mask)``: the window's origin in the sub-cell raster
        (``k`` sub-cells per cell, ``[row = y * k, col = x * k]``) and a bool
        mask over it. Sub-cells outside the window are not cleared.
    """
    k = int(cells_per_unit)
    h, w = blocked.shape
    p = np.asarray(robot_xy, dtype=float).reshape(2)
    if math.isinf(sensor_range):
        r0, r1, c0, c1 = 0, h * k, 0, w * k
    else:
        r0 = max(0, int(math.floor((p[1] - sensor_range) * k)))
        r1 = min(h * k, int(math.ceil((p[1] + sensor_range) * k)) + 1)
        c0 = max(0, int(math.floor((p[0] - sensor_range) * k)))
        c1 = min(w * k, int(math.ceil((p[0] + sensor_range) * k)) + 1)
    if r0 >= r1 or c0 >= c1:
        return (0, 0), np.zeros((0, 0), dtype=bool)
    sub = 1.0 / k
    ys = (np.arange(r0, r1) + 0.5) * sub
    xs = (np.arange(c0, c1) + 0.5) * sub
    far = np.hypot(ys[:, None] - p[1], xs[None, :] - p[0]) + sub * math.sqrt(0.5)
    mask = far <= sensor_range
    rows, cols = np.arange(r0, r1) // k, np.arange(c0, c1) // k
    wall = walls_in_window(blocked, (r0, c0), mask.shape, k)
    if line_of_sight and blocked.any():
        # Map cells with an in-range free sub-cell, tested once each.
        cand = mask & ~wall
        cell_rc = np.unique(np.column_stack([np.broadcast_to(rows[:, None], cand.shape)[cand],
                                             np.broadcast_to(cols[None, :], cand.shape)[cand]]), axis=0)
        seen = np.zeros((h, w), dtype=bool)
        if len(cell_rc):
            seen[cell_rc[:, 0], cell_rc[:, 1]] = cells_in_sight(p, cell_rc[:, ::-1], blocked)
        mask &= seen[np.ix_(rows, cols)]
    if walls_clear:
        mask |= wall
    return (r0, c0), mask


@dataclass(frozen=True)
class Observation:
    """The result of one check.

    Attributes:
        time: when it was taken.
        ids: (K,) indices of the obstacles seen.
        positions: (K, 2) their true centres, cells.
    """

    time: float
    ids: NDArray[np.int64]
    positions: NDArray[np.float64]


class Sensor:
    """The only door from a policy to the ground truth; every use is logged.

    A check at ``robot_xy`` sees the obstacles whose centre lies within
    ``sensor_range`` (Euclidean, cells) of the robot and, with
    ``line_of_sight``, in sight through the static map (module docstring).
    """

    def __init__(self, world: World, sensor_range: float, *, line_of_sight: bool = False,
                 blocked: NDArray[np.bool_] | None = None):
        self._world = world
        self.sensor_range = float(sensor_range)
        self.line_of_sight = bool(line_of_sight)
        self._blocked = blocked if blocked is not None else np.zeros((0, 0), dtype=bool)
        self.check_times: list[float] = []

    @property
    def limited(self) -> bool:
        """Whether a check may miss obstacles (finite range, or occlusion by a static map)."""
        return math.isfinite(self.sensor_range) or (self.line_of_sight and self._blocked.any())

    def _observe(self, robot_xy: ArrayLike) -> Observation:
        p = self._world.positions
        robot = np.asarray(robot_xy, dtype=float).reshape(2)
        d = np.hypot(*(p - robot).T) if len(p) else np.empty(0)
        ids = np.flatnonzero(d <= self.sensor_range)
        if self.line_of_sight and len(ids):
            ids = ids[cells_in_sight(robot, cell_of(p[ids], self._blocked.shape), self._blocked)]
        return Observation(self._world.time, ids, p[ids].copy())

    def check(self, robot_xy: ArrayLike) -> Observation:
        """A check now: the obstacles the sensor sees from ``robot_xy``. Logged in ``check_times``."""
        self.check_times.append(self._world.time)
        return self._observe(robot_xy)

    def survey(self, robot_xy: ArrayLike | None = None) -> Observation:
        """The initial view at the start of an episode, not counted as a check.

        With an unlimited sensor, every obstacle (the paper's premise: the
        robot starts knowing where the obstacles are); otherwise what a check
        from ``robot_xy`` would see.
        """
        if not self.limited:
            p = self._world.positions
            return Observation(self._world.time, np.arange(len(p)), p.copy())
        if robot_xy is None:
            raise ValueError("survey: a limited sensor needs the robot's position")
        return self._observe(robot_xy)

    @property
    def speeds(self) -> NDArray[np.float64]:
        """Obstacles' speed bounds (known to the robot by assumption)."""
        return self._world.speeds.copy()

    @property
    def radii(self) -> NDArray[np.float64]:
        """Obstacles' radii (known to the robot by assumption)."""
        return self._world.radii.copy()

    def __len__(self) -> int:
        return len(self._world.positions)
