"""Metres in the map frame and cells, converted at the edge (docs/maps.md, "Metric maps").

A ROS ``map_server`` map places its grid in the map frame: cell ``(0, 0)``'s lower-left corner at
``origin = (x, y, yaw)`` metres, each cell ``resolution`` metres wide, the grid's x axis along ``yaw``.
A point at ``(cx, cy)`` cells (x along columns, y along rows, array row 0 at the bottom: ``maps.read_ros_map``
flips the image) is at ``origin_xy + R(yaw) @ (resolution * (cx, cy))`` metres, which is where RViz draws it.
Lengths and speeds scale by ``resolution``; headings turn by ``yaw``; time is the same in both.

The simulator works in cells; a scenario in metres is converted to cells once on the way in
(``Scenario.in_cells``) and its results and traces back to metres on the way out.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

UNITS = ("cells", "m")

# Conversions to cells are rounded to this many decimals, so that decimal metres on a decimal resolution give
# the cell values they denote (0.525 m at 0.05 m per cell is 10.5 cells, not 10.499999999999998).
_CELL_DECIMALS = 9
# And points in metres to this many (0.1 nm): 0.975 m rather than 0.9750000000000001.
_METRE_DECIMALS = 10


@dataclass(frozen=True)
class MapFrame:
    """Where the grid sits in the map frame: ``resolution`` metres per cell, ``origin`` ``(x, y, yaw)`` of
    cell ``(0, 0)``'s lower-left corner (metres, radians)."""

    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a finite number > 0, got {self.resolution!r}")
        o = tuple(float(v) for v in self.origin)
        if len(o) != 3 or not all(math.isfinite(v) for v in o):
            raise ValueError(f"origin must be three finite numbers (x, y, yaw), got {self.origin!r}")
        object.__setattr__(self, "origin", o)

    def _rotation(self) -> NDArray[np.float64]:
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        return np.array([[c, -s], [s, c]])

    def to_metres(self, xy_cells: ArrayLike) -> NDArray[np.float64]:
        """Points ``(..., 2)`` in cells to the map frame, metres."""
        p = np.asarray(xy_cells, dtype=float)
        if self.origin[2] == 0.0:  # the usual case: no rotation to round through
            out = p * self.resolution + np.asarray(self.origin[:2])
        else:
            out = (p * self.resolution) @ self._rotation().T + np.asarray(self.origin[:2])
        return np.round(out, _METRE_DECIMALS) + 0.0

    def to_cells(self, xy_metres: ArrayLike) -> NDArray[np.float64]:
        """Points ``(..., 2)`` in the map frame, metres, to cells (the inverse of :meth:`to_metres`)."""
        p = np.asarray(xy_metres, dtype=float) - np.asarray(self.origin[:2])
        if self.origin[2] != 0.0:
            p = p @ self._rotation()  # R^T p, row-wise
        return np.round(p / self.resolution, _CELL_DECIMALS) + 0.0

    def length_to_metres(self, cells: float) -> float:
        """A length or a speed, cells (per time unit) to metres (per time unit)."""
        return float(cells) * self.resolution

    def length_to_cells(self, metres: float) -> float:
        """A length or a speed, metres (per time unit) to cells (per time unit); ``inf`` stays ``inf``."""
        v = float(metres) / self.resolution
        return v if not math.isfinite(v) else round(v, _CELL_DECIMALS)

    def heading_to_metres(self, heading_cells: float) -> float:
        """A heading (radians from the grid's +x) to radians from the map frame's +x."""
        return float(heading_cells) + self.origin[2]

    def heading_to_cells(self, heading_metres: float) -> float:
        return float(heading_metres) - self.origin[2]


# The Scenario fields each conversion touches (every other field is a count, a time, an angle rate, a cost per
# check or time, a probability, a flag or a name, the same in both units).
LENGTHS = ("goal_tolerance", "robot_radius", "obstacle_radius", "robot_speed", "obstacle_speed", "sensor_range",
           "spawn_clearance", "turning_radius", "optimal_length",
           "robot_length", "robot_width")  # speeds are lengths per time unit; a rectangle's sides too
LENGTH_PAIRS = ("obstacle_radius_range", "obstacle_speed_range")
LENGTH_LISTS = ("obstacle_radii", "obstacle_speeds")
POINTS = ("start", "goal")
PER_LENGTH = ("cost_per_length",)
HEADINGS = ("start_heading", "goal_heading")


def _convert(values: dict, frame: MapFrame, to_cells: bool) -> dict:
    """``values`` (Scenario fields, plain) with every length, speed, point and heading converted; a value of the
    wrong type is left as it is, for the Scenario's own validation to name."""
    length = frame.length_to_cells if to_cells else frame.length_to_metres
    point = frame.to_cells if to_cells else frame.to_metres
    heading = frame.heading_to_cells if to_cells else frame.heading_to_metres

    def per_length(v):  # a cost per metre is resolution times a cost per cell
        return float(v) * frame.resolution if to_cells else float(v) / frame.resolution

    def pt(p):
        return tuple(float(v) for v in point(np.asarray(p, dtype=float).reshape(2)))

    out = dict(values)
    for names, one in ((LENGTHS, length), (LENGTH_PAIRS, lambda v: tuple(length(x) for x in v)),
                       (LENGTH_LISTS, lambda v: tuple(length(x) for x in v)), (POINTS, pt), (HEADINGS, heading),
                       (PER_LENGTH, per_length)):
        for name in names:
            if out.get(name) is not None:
                with contextlib.suppress(TypeError, ValueError, OverflowError):
                    out[name] = one(out[name])
    if out.get("robots") is not None:
        with contextlib.suppress(TypeError, ValueError, KeyError, IndexError, OverflowError):
            out["robots"] = tuple((pt(r["start"]), pt(r["goal"])) if isinstance(r, dict) else (pt(r[0]), pt(r[1]))
                                  for r in out["robots"])
    return out


def scenario_to_cells(values: dict, frame: MapFrame) -> dict:
    """A scenario's field values in metres (map frame) as cells: lengths and speeds over the resolution, points
    through the origin's inverse transform, headings less its yaw."""
    return _convert(values, frame, to_cells=True)


def scenario_to_metres(values: dict, frame: MapFrame) -> dict:
    """The inverse of :func:`scenario_to_cells`."""
    return _convert(values, frame, to_cells=False)
