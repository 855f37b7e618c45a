"""The distance-propagation baseline as a policy (Willms and Yang 2006, as the source paper uses it).

The robot sees every obstacle's true position every step (each observation is
counted as a check: far more knowledge than check-and-reset gets), marks the
cells an obstacle covers as barriers, updates the distance field by
``sweeps_per_step`` whole-grid sweeps of the dynamic system (the paper's
"update frequency"; warm-started from the previous field), and steps toward
the neighbour its cell points to. When it finds itself in contact with an
obstacle it backs up toward its last collision-free point, as the source
paper describes. Collisions are counted by the runner's audit like any other
policy's.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.baselines.distance_propagation import Propagator, descend, distance_field
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.geometry import discs_hit_static
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Sensor


@dataclass(frozen=True)
class DistancePropagationConfig:
    """Knobs of the baseline.

    Attributes:
        sweeps_per_step: whole-grid sweeps of the dynamic system per robot step.
        clearance_penalty: extra cost of stepping into a free cell next to a
            barrier (the 2008 follow-up's clearance variant; 0 turns it off).
    """

    sweeps_per_step: int = 1
    clearance_penalty: float = 0.0

    def __post_init__(self) -> None:
        if self.sweeps_per_step < 1:
            raise ConfigError("sweeps_per_step", f"must be >= 1, got {self.sweeps_per_step}")
        if not (0 <= self.clearance_penalty < math.inf):
            raise ConfigError("clearance_penalty", f"must be finite and >= 0, got {self.clearance_penalty}")


class DistancePropagation:
    """The baseline policy (see the module docstring)."""

    name = "distance-propagation"
    # It sees every obstacle every step (the paper's model): nothing to trace of what it missed.
    last_seen = None

    def __init__(self, scenario: Scenario, config: DistancePropagationConfig):
        self.scenario = scenario
        self.config = config
        self.stats = PolicyStats()
        h, w = scenario.height, scenario.width
        cols, rows = np.meshgrid(np.arange(w), np.arange(h))
        self._centres = np.column_stack([cols.ravel() + 0.5, rows.ravel() + 0.5])
        # Cells whose centre the robot can occupy without touching the static map.
        self._static_free = ~discs_hit_static(self._centres, scenario.robot_radius, scenario.blocked).reshape(h, w)
        gx, gy = (min(int(c), n - 1) for c, n in zip(scenario.goal, (w, h), strict=True))
        self._goal_cell = (gx, gy)
        self._target = np.zeros((h, w), dtype=bool)
        self._target[gy, gx] = True
        # The dynamic system's state: the field, its barriers, preallocated sweep buffers.
        self._field = Propagator(self._target)
        self._values: NDArray | None = None
        self._last_free: NDArray | None = None

    def _free_now(self, positions: NDArray) -> NDArray[np.bool_]:
        """Free cells given the obstacles' true positions (centre discs touching none).

        Per obstacle, the cells of its window ``[int(x - reach - 1), int(x + reach + 1)]``
        (clipped to the map) whose centre is within ``reach``; all obstacles at
        once, with the same floating-point operations per cell as one at a time."""
        sc = self.scenario
        free = self._static_free.copy()
        p = np.asarray(positions, dtype=float).reshape(-1, 2)
        if len(p):
            reach = sc.max_obstacle_radius + sc.robot_radius
            x, y = p[:, :1], p[:, 1:]
            # int() truncates toward zero, as np.trunc does.
            c0 = np.maximum(0, np.trunc(x - reach - 1).astype(int))
            c1 = np.minimum(sc.width, np.trunc(x + reach + 1).astype(int) + 1)
            r0 = np.maximum(0, np.trunc(y - reach - 1).astype(int))
            r1 = np.minimum(sc.height, np.trunc(y + reach + 1).astype(int) + 1)
            cols = c0 + np.arange(max(0, int((c1 - c0).max())))  # (K, L)
            rows = r0 + np.arange(max(0, int((r1 - r0).max())))  # (K, M)
            near = ((cols + 0.5 - x) ** 2)[:, None, :] + ((rows + 0.5 - y) ** 2)[:, :, None] < reach * reach
            near &= (cols < c1)[:, None, :] & (rows < r1)[:, :, None]
            k, i, j = np.nonzero(near)
            free[rows[k, i], cols[k, j]] = False
        free[self._goal_cell[1], self._goal_cell[0]] |= self._static_free[self._goal_cell[1], self._goal_cell[0]]
        return free

    def _penalty(self, free: NDArray[np.bool_]) -> NDArray | None:
        """The clearance variant's extra cost of stepping into each cell: ``clearance_penalty``
        on free cells with a barrier (or the map's edge) among their 8 neighbours; ``None`` when off."""
        if self.config.clearance_penalty <= 0:
            return None
        blocked = np.pad(~free, 1, constant_values=True)
        rows = blocked[:, :-2] | blocked[:, 1:-1] | blocked[:, 2:]
        near = rows[:-2] | rows[1:-1] | rows[2:]
        return np.where(near & free, self.config.clearance_penalty, 0.0)

    def begin(self, t: float, robot_xy: NDArray, sensor: Sensor) -> None:
        """The initial survey and a converged field."""
        obs = sensor.survey(robot_xy)
        free = self._free_now(obs.positions)
        t0 = time.perf_counter()
        if self.config.clearance_penalty > 0:
            values, _ = distance_field(free, [self._goal_cell], sweeps=2 * (free.shape[0] + free.shape[1]))
        else:
            values, _ = distance_field(free, [self._goal_cell])
        self._field.set_free(free)
        self._field.load(values)  # barrier cells held at inf
        self._values = self._field.field
        self.stats.planning_times_s.append(time.perf_counter() - t0)
        self.stats.planning_steps.append(0)
        self._last_free = np.asarray(robot_xy, dtype=float).copy()

    def act(self, t: float, robot_xy: NDArray, sensor: Sensor) -> NDArray:
        sc = self.scenario
        robot = np.asarray(robot_xy, dtype=float)
        obs = sensor.check(robot)
        self.stats.checks += 1
        t0 = time.perf_counter()
        free = self._free_now(obs.positions)
        self._field.set_free(free, self._penalty(free))
        self._field.sweep(self.config.sweeps_per_step)
        self._values = self._field.field
        self.stats.planning_times_s.append(time.perf_counter() - t0)
        self.stats.planning_steps.append(round(t / sc.dt))
        reach = sc.robot_speed * sc.dt
        d = np.hypot(*(obs.positions - robot).T) if len(obs.positions) else np.empty(0)
        if np.any(d < sc.max_obstacle_radius + sc.robot_radius):
            # In contact: back up toward the previous collision-free point.
            self.stats.fallback_steps += 1
            return _toward(robot, self._last_free, reach)
        self._last_free = robot.copy()
        cell = (min(int(robot[0]), sc.width - 1), min(int(robot[1]), sc.height - 1))
        if cell == self._goal_cell:
            return _toward(robot, np.asarray(sc.goal, dtype=float), reach)
        nxt = descend(self._values, cell, free)
        if nxt is None:
            self.stats.failed_plans += 1
            return robot.copy()  # no finite neighbour: wait for the field to recover
        return _toward(robot, np.array([nxt[0] + 0.5, nxt[1] + 0.5]), reach)


def _toward(p: NDArray, q: NDArray, reach: float) -> NDArray:
    d = math.dist(p, q)
    return q.copy() if d <= reach else p + (q - p) * (reach / d)
