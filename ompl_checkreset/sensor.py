"""What the robot can learn: a check observes true obstacle positions in range."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.world import World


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
    ``sensor_range`` (Euclidean, cells) of the robot.
    """

    def __init__(self, world: World, sensor_range: float):
        self._world = world
        self.sensor_range = float(sensor_range)
        self.check_times: list[float] = []

    def check(self, robot_xy: NDArray) -> Observation:
        """A check now: the obstacles within range of ``robot_xy``. Logged in ``check_times``."""
        p = self._world.positions
        d = np.hypot(*(p - np.asarray(robot_xy, dtype=float)).T) if len(p) else np.empty(0)
        ids = np.flatnonzero(d <= self.sensor_range)
        self.check_times.append(self._world.time)
        return Observation(self._world.time, ids, p[ids].copy())

    def survey(self) -> Observation:
        """The initial survey at the start of an episode: every obstacle, not a check.

        The paper's premise: the robot starts knowing where the obstacles are.
        """
        p = self._world.positions
        return Observation(self._world.time, np.arange(len(p)), p.copy())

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
