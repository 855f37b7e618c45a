"""The scenario: one frozen, validated description of an episode.

Presets, TOML files and CLI flags all produce a :class:`Scenario`; validation
happens here, once, with errors that name the field (:class:`ConfigError`).
:func:`build_scenario` holds the rules that combine a preset or TOML file, map
files and overrides, for the CLI and the benchmark alike.
Units: lengths in cells, time in steps of the simulation clock (``dt`` is the
length of one step in those units), speeds in cells per time unit.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError, as_point, quote, shorten
from ompl_checkreset.geometry import discs_hit_static
from ompl_checkreset.limits import (
    MAX_OBSTACLE_STEPS,
    MAX_OBSTACLES,
    MAX_ROBOTS,
    MAX_SCENARIO_BYTES,
    MAX_SIDE,
    MAX_SIM_TIME,
    MAX_SPEED,
    MAX_STEPS,
    QUOTE_PATH_CHARS,
    read_bounded,
)
from validity.footprints import SHAPES

MOTIONS = ("random-walk", "bounce")
# "risk": discs holding the obstacle with probability >= 1 - risk_eps under the
# random-walk model (validity/risk.py), instead of surely.
FOOTPRINTS = (*SHAPES, "risk")


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything that defines an episode; with the seed, a run is a pure function of it.

    Attributes:
        name: label used in outputs.
        width, height: world size in cells (x in ``[0, width]``, y in ``[0, height]``).
        static_map: optional bool array ``[height, width]``, ``True`` = blocked,
            indexed ``[row = y, col = x]``.
        start, goal: robot start and goal centre ``(x, y)``, cells.
        goal_tolerance: the goal is reached within this distance, cells.
        robot_speed: maximum robot speed, cells per time unit.
        robot_radius: robot disc radius, cells (> 0). The planner keeps the robot's centre
            ``robot_radius + margin`` from the walls (``PlannerConfig.margin``, 0.125 by default),
            so a passage is open when it is at least ``2 * (robot_radius + margin)`` wide (docs/maps.md).
        obstacle_count: number of moving obstacles.
        obstacle_radius: obstacle disc radius, cells (0.5: a "point" obstacle filling its cell).
        obstacle_speed: obstacles' speed bound (Euclidean), cells per time unit.
        obstacle_motion: ``"random-walk"`` (the paper's) or ``"bounce"``.
        footprint: footprint model, ``"square"`` (the paper's ``grow_obst``), ``"disc"``,
            or ``"risk"`` (discs that hold a random-walk obstacle with
            probability at least ``1 - risk_eps``; docs/concepts.md).
        risk_eps: exceedance probability of ``"risk"`` footprints, in (0, 1).
        sensor_range: a check observes obstacles within this distance, cells
            (``inf``: all). A finite range also limits the initial survey; the
            obstacles never seen are tracked as a region (docs/concepts.md).
        line_of_sight: a check sees only obstacles in sight through the static map.
        cost_per_check, cost_per_time, cost_per_length, collision_penalty:
            the cost model (docs/concepts.md, "Costs"): an episode costs
            ``cost_per_check * checks + cost_per_time * time + cost_per_length
            * path + collision_penalty * collisions``. A check is worth
            ``cost_per_check / cost_per_time`` time units to the loop when it
            weighs an alternative (``CheckResetConfig.check_cost``).
        dt: length of one simulation step, time units.
        max_steps: step limit of an episode.
        seed: the episode's seed (non-negative integer).
        spawn_clearance: obstacles start at least this far (cells, beyond the
            radii) from the start and the goal.
        obstacle_radius_range, obstacle_speed_range: optional ``(low, high)``:
            each obstacle's radius / speed bound drawn uniformly from it (from
            the world's stream) instead of ``obstacle_radius`` / ``obstacle_speed``.
        obstacle_radii, obstacle_speeds: optional lists, one value per
            obstacle (take precedence over the ranges).
        robot_model: how the robot may move: ``"disc"`` (any direction), ``"car"``
            (forward only, Dubins curves of ``turning_radius``), ``"reeds-shepp"``
            (forward and reverse) or ``"diff-drive"`` (forward, turning at most
            ``max_turn_rate``, in place too) (:mod:`ompl_checkreset.kinematics`,
            docs/robots.md).
        turning_radius: the car models' minimum turning radius, cells.
        max_turn_rate: the diff-drive's angular speed bound, radians per time unit.
        start_heading: the robot's heading at the start, radians from +x.
        robot_length, robot_width: a rectangular robot (both or neither), cells: ``robot_length``
            along its heading, ``robot_width`` across, centred on its reference point (the pose the
            planner and the trace use) for every model (:mod:`ompl_checkreset.shape`, docs/robots.md);
            only for a model with a heading. ``None``: the disc of ``robot_radius``, which a rectangle
            does not use.
        goal_heading: the heading the robot must reach the goal at, radians from +x (``car``,
            ``reeds-shepp``, ``diff-drive``); ``None`` (the default): any heading. A disc robot has no
            heading: refused for it.
        goal_heading_tolerance: how far from ``goal_heading`` the robot's heading may be at the goal,
            radians, in ``(0, pi]`` (default 0.3).
        robots: optional fleet, a list of ``(start, goal)`` pairs, one per
            robot (TOML: ``[[robots]]`` tables with ``start`` and ``goal``);
            ``None``: one robot from ``start`` to ``goal``. Every robot has
            ``robot_radius`` and ``robot_speed`` (``ompl_checkreset.fleet``).
        optimal_length, bucket: a Moving AI problem's optimal length (cells, the
            octile grid agent's) and bucket, from its ``.scen`` line
            (:func:`build_scenario` sets them); ``None`` otherwise. Reported
            only (``EpisodeResult.path_over_optimal``), they change nothing.
        units: ``"cells"`` (default) or ``"m"``: the unit of every length, speed and
            point above (``width``, ``height`` and ``static_map`` are always the map's
            cells). ``"m"`` needs ``resolution``: metres in the map frame, as RViz shows
            them (:mod:`ompl_checkreset.units`, docs/maps.md "Metric maps").
        resolution, origin: the map's metres per cell and the pose ``(x, y, yaw)`` of its
            lower-left corner in the map frame (a ROS map's; ``None`` for maps in cells).
            With ``units = "cells"`` they are kept for reference only.
    """

    name: str = "custom"
    width: int = 500
    height: int = 500
    static_map: NDArray[np.bool_] | None = field(default=None, repr=False)
    start: tuple[float, float] = (0.5, 0.5)
    goal: tuple[float, float] = (499.5, 499.5)
    goal_tolerance: float = 0.5
    robot_speed: float = 1.0
    robot_radius: float = 0.5
    obstacle_count: int = 50
    obstacle_radius: float = 0.5
    obstacle_speed: float = 0.5
    obstacle_motion: str = "random-walk"
    footprint: str = "disc"
    risk_eps: float = 1e-3
    sensor_range: float = math.inf
    line_of_sight: bool = False
    cost_per_check: float = 10.0
    cost_per_time: float = 1.0
    cost_per_length: float = 0.0
    collision_penalty: float = 1000.0
    dt: float = 1.0
    max_steps: int = 5000
    seed: int = 0
    spawn_clearance: float = 5.0
    obstacle_radius_range: tuple[float, float] | None = None
    obstacle_speed_range: tuple[float, float] | None = None
    obstacle_radii: tuple[float, ...] | None = None
    obstacle_speeds: tuple[float, ...] | None = None
    robots: tuple[tuple[tuple[float, float], tuple[float, float]], ...] | None = None
    robot_model: str = "disc"
    turning_radius: float = 5.0
    max_turn_rate: float = 1.0
    start_heading: float = 0.0
    robot_length: float | None = None
    robot_width: float | None = None
    goal_heading: float | None = None
    goal_heading_tolerance: float = 0.3
    optimal_length: float | None = None
    bucket: int | None = None
    units: str = "cells"
    resolution: float | None = None
    origin: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        def fix(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        if self._check_units():
            return  # in metres: validated as its conversion to cells

        for name in ("width", "height", "obstacle_count", "max_steps", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                if isinstance(v, float) and v.is_integer():
                    v = int(v)
                else:
                    raise ConfigError(name, f"must be an integer, got {quote(v)}")
            fix(name, int(v))
        for name in ("width", "height", "max_steps"):
            if getattr(self, name) < 1:
                raise ConfigError(name, f"must be a positive integer, got {quote(getattr(self, name))}")
        # The limits (ompl_checkreset.limits: why each).
        for name, most, unit in (("width", MAX_SIDE, " cells"), ("height", MAX_SIDE, " cells"),
                                 ("max_steps", MAX_STEPS, ""), ("obstacle_count", MAX_OBSTACLES, "")):
            if getattr(self, name) > most:
                raise ConfigError(name, f"must be at most {most}{unit}, got {quote(getattr(self, name))}")
        for name in ("obstacle_count", "seed"):
            if getattr(self, name) < 0:
                raise ConfigError(name, f"must be >= 0, got {quote(getattr(self, name))}")
        if self.seed >= 2**63:
            raise ConfigError("seed", f"must be below 2**63, got {quote(self.seed)}")
        if self.obstacle_count * self.max_steps > MAX_OBSTACLE_STEPS:
            raise ConfigError(
                "obstacle_count", f"times max_steps must be at most {MAX_OBSTACLE_STEPS:.0e} (a trace keeps every "
                f"obstacle at every step), got {self.obstacle_count} x {self.max_steps}; lower either")
        floats = ("goal_tolerance", "robot_speed", "robot_radius", "obstacle_radius",
                  "obstacle_speed", "sensor_range", "dt", "spawn_clearance", "risk_eps",
                  "cost_per_check", "cost_per_time", "cost_per_length", "collision_penalty")
        for name in floats:
            v = getattr(self, name)
            try:
                v = float(v)
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(name, f"must be a number, got {quote(v)}") from None
            if math.isnan(v) or (math.isinf(v) and name != "sensor_range"):
                raise ConfigError(name, f"must be a finite number, got {quote(v)}")
            fix(name, v)
        for name in ("robot_speed", "dt", "sensor_range", "robot_radius"):
            if getattr(self, name) <= 0:
                raise ConfigError(name, f"must be > 0, got {getattr(self, name)}")
        if self.dt * self.max_steps > MAX_SIM_TIME:
            raise ConfigError("dt", f"times max_steps must be at most {MAX_SIM_TIME:g} time units (a recording's "
                              f"time line), got {self.dt:g} x {self.max_steps}")
        for name in ("goal_tolerance", "robot_radius", "obstacle_radius", "obstacle_speed", "spawn_clearance",
                     "cost_per_check", "cost_per_time", "cost_per_length", "collision_penalty"):
            if getattr(self, name) < 0:
                raise ConfigError(name, f"must be >= 0, got {getattr(self, name)}")
        if not isinstance(self.line_of_sight, (bool, np.bool_)):
            raise ConfigError("line_of_sight", f"must be true or false, got {quote(self.line_of_sight)}")
        fix("line_of_sight", bool(self.line_of_sight))
        if self.obstacle_motion not in MOTIONS:
            raise ConfigError("obstacle_motion",
                              f"must be one of {', '.join(MOTIONS)}, got {quote(self.obstacle_motion)}")
        if self.footprint not in FOOTPRINTS:
            raise ConfigError("footprint", f"must be one of {', '.join(FOOTPRINTS)}, got {quote(self.footprint)}")
        if not (0 < self.risk_eps < 1):
            raise ConfigError("risk_eps", f"must be in (0, 1), got {quote(self.risk_eps)}")
        if self.footprint == "risk" and self.obstacle_motion != "random-walk":
            raise ConfigError("footprint", "risk footprints are derived for obstacle_motion random-walk; "
                              f"use disc or square with {quote(self.obstacle_motion)}")
        if self.static_map is not None:
            m = np.asarray(self.static_map)
            if m.shape != (self.height, self.width):
                raise ConfigError(
                    "static_map", f"must have shape (height, width) = ({self.height}, {self.width}), got {m.shape}"
                )
            if m.dtype != bool:
                raise ConfigError("static_map", f"must be a bool array (True = blocked), got dtype {m.dtype}")
            if m.flags.writeable or m.base is not None:
                # A read-only array that owns its data (a Scenario's, a GridMap's) is shared, not copied:
                # the planning rasters built for it once (static_planning) then serve every copy.
                m = m.copy()
                m.setflags(write=False)
            fix("static_map", m)
        self._check_robot_shape()
        for name in ("start", "goal"):
            fix(name, self._robot_position(name, getattr(self, name)))
        for name in ("obstacle_radius_range", "obstacle_speed_range"):
            v = getattr(self, name)
            if v is not None:
                lo, hi = as_point(name, v)
                if not 0 <= lo <= hi:
                    raise ConfigError(name, f"must be (low, high) with 0 <= low <= high, got {quote(v)}")
                fix(name, (lo, hi))
        for name in ("obstacle_radii", "obstacle_speeds"):
            v = getattr(self, name)
            if v is not None:
                try:
                    vals = tuple(float(x) for x in v)
                except (TypeError, ValueError, OverflowError):
                    raise ConfigError(name, f"must be a list of numbers, one per obstacle, got {quote(v)}") from None
                if len(vals) != self.obstacle_count:
                    raise ConfigError(name, f"must have obstacle_count = {self.obstacle_count} values, "
                                      f"got {len(vals)}")
                if not all(math.isfinite(x) and x >= 0 for x in vals):
                    raise ConfigError(name, f"values must be finite and >= 0, got {quote(v)}")
                fix(name, vals)
        self._check_scen_fields()
        self._check_obstacles_fit()
        self._check_speeds()
        if self.robots is not None:
            fix("robots", self._check_robots(self.robots))
        if self.obstacle_count > self.width * self.height:
            raise ConfigError(
                "obstacle_count",
                f"must be at most width * height = {self.width * self.height}, got {self.obstacle_count}",
            )
        self._check_robot_model()

    def _check_units(self) -> bool:
        """``units``, ``resolution`` and ``origin``; for a scenario in metres, the whole validation through its
        conversion to cells (true then: nothing more to check)."""
        from ompl_checkreset.units import UNITS, MapFrame, scenario_to_cells

        if not isinstance(self.units, str) or self.units not in UNITS:
            raise ConfigError("units", f"must be one of {', '.join(UNITS)}, got {quote(self.units)}")
        res, origin = self.resolution, self.origin
        if res is not None:
            if isinstance(res, bool) or not isinstance(res, (int, float)) or not (math.isfinite(res) and res > 0):
                raise ConfigError("resolution", f"must be a finite number > 0 (metres per cell), got {quote(res)}")
            object.__setattr__(self, "resolution", float(res))
        if origin is not None:
            try:
                o = tuple(float(v) for v in origin)
            except (TypeError, ValueError):
                o = ()
            if len(o) != 3 or not all(math.isfinite(v) for v in o):
                raise ConfigError("origin", f"must be (x, y, yaw), metres and radians, got {quote(origin)}")
            object.__setattr__(self, "origin", o)
        if self.units == "cells":
            return False
        if self.resolution is None:
            raise ConfigError("units", "m needs a map with a resolution (a ROS map_server .yaml); a Moving AI map, "
                              "a generated map or static_map rows are in cells: leave out units")
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        values.update(units="cells")
        try:
            cells = Scenario(**scenario_to_cells(values, self.frame))
        except ConfigError as e:
            raise ConfigError(e.field, f"{e.message} (in cells of {self.resolution:g} m)") from None
        object.__setattr__(self, "_cells", cells)
        # Its own values, as given but of the types the cells version checked.
        for name in ("goal_tolerance", "robot_radius", "obstacle_radius", "robot_speed", "obstacle_speed",
                     "sensor_range", "spawn_clearance", "turning_radius", "start_heading", "risk_eps", "dt",
                     "cost_per_check", "cost_per_time", "cost_per_length", "collision_penalty", "max_turn_rate",
                     "goal_heading_tolerance"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.goal_heading is not None:
            object.__setattr__(self, "goal_heading", float(self.goal_heading))
        for name in ("width", "height", "obstacle_count", "max_steps", "seed", "line_of_sight", "static_map",
                     "optimal_length", "bucket"):
            object.__setattr__(self, name, getattr(cells, name))
        for name in ("start", "goal"):
            object.__setattr__(self, name, as_point(name, getattr(self, name)))
        for name in ("obstacle_radius_range", "obstacle_speed_range", "obstacle_radii", "obstacle_speeds"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if self.robots is not None:
            from ompl_checkreset.units import _convert

            object.__setattr__(self, "robots", _convert({"robots": self.robots}, MapFrame(1.0), True)["robots"])
        return True

    @property
    def frame(self):
        """The map frame (:class:`~ompl_checkreset.units.MapFrame`) when the map has a resolution, else ``None``."""
        from ompl_checkreset.units import MapFrame

        if self.resolution is None:
            return None
        return MapFrame(self.resolution, self.origin or (0.0, 0.0, 0.0))

    def in_cells(self) -> Scenario:
        """This scenario in cells, as the simulator runs it (itself when ``units`` is ``"cells"``)."""
        return self if self.units == "cells" else self._cells  # type: ignore[attr-defined]

    def _check_robot_model(self) -> None:
        """The robot's motion model (ompl_checkreset.kinematics): what is built so far."""
        from ompl_checkreset.kinematics import RobotModel

        RobotModel(self.robot_model, self.turning_radius, self.max_turn_rate)  # its own field errors
        v = self.start_heading
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError("start_heading", f"must be a finite number (radians), got {quote(v)}")
        object.__setattr__(self, "start_heading", float(v))
        self._check_goal_heading()
        if self.robot_model != "disc" and self.robots is not None:
            raise ConfigError("robot_model", f"a fleet of {self.robot_model} robots is not built yet; "
                              "fleets are of disc robots")
        self._check_rectangle_start()

    # -- a rectangular robot (ompl_checkreset.shape) ----------------------------------------------------

    def _check_robot_shape(self) -> None:
        """``robot_length`` and ``robot_width``: both or neither, finite numbers > 0 (the start's fit at its
        heading is tested with the robot model, :meth:`_check_rectangle_start`)."""
        length, width = self.robot_length, self.robot_width
        if (length is None) != (width is None):
            given, missing = ("robot_length", "robot_width") if width is None else ("robot_width", "robot_length")
            raise ConfigError(missing, f"must be given with {given} (a rectangle needs both; neither: a disc)")
        for name in ("robot_length", "robot_width"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or \
                    not math.isfinite(v) or not 0 < v <= MAX_SIDE:
                raise ConfigError(name, f"must be a finite number in (0, {MAX_SIDE}] cells, got {quote(v)}")
            object.__setattr__(self, name, float(v))

    def _check_rectangle_start(self) -> None:
        if self.robot_shape is None:
            return
        if self.robot_model == "disc":
            raise ConfigError("robot_length", "a rectangular robot needs a heading: robot_model car, reeds-shepp "
                              "or diff-drive (a disc robot has none)")
        from ompl_checkreset.shape import rects_hit_static

        x, y = self.start
        if rects_hit_static(self.robot_shape, np.array([[x, y, self.start_heading]]), self.blocked)[0]:
            raise ConfigError("start", f"the {self.robot_length:g} x {self.robot_width:g} robot at ({x:g}, {y:g}) "
                              f"heading {self.start_heading:g} rad overlaps a static cell or leaves the map; move "
                              "it or turn it (start_heading)")

    @property
    def robot_shape(self):
        """The robot's :class:`~ompl_checkreset.shape.Rectangle`, ``None`` for a disc robot."""
        if self.robot_length is None:
            return None
        from ompl_checkreset.shape import Rectangle

        return Rectangle(self.robot_length, self.robot_width)

    @property
    def bounding_radius(self) -> float:
        """A disc about the reference point that holds the robot at any heading: ``robot_radius``, or a
        rectangle's circumscribed radius (the footprints and every disc test of the belief use it)."""
        return self.robot_radius if self.robot_length is None else 0.5 * math.hypot(self.robot_length,
                                                                                       self.robot_width)

    @property
    def inner_radius(self) -> float:
        """A disc about the reference point the robot holds at any heading: ``robot_radius``, or half a
        rectangle's shorter side (the planning raster's margin: a necessary test, the shape decides)."""
        return self.robot_radius if self.robot_length is None else 0.5 * min(self.robot_length, self.robot_width)

    def _check_goal_heading(self) -> None:
        """``goal_heading`` (optional) and its tolerance: for the robots that have a heading."""
        v, tol = self.goal_heading, self.goal_heading_tolerance
        if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol <= math.pi):
            raise ConfigError("goal_heading_tolerance", f"must be a number in (0, pi] (radians), got {quote(tol)}")
        object.__setattr__(self, "goal_heading_tolerance", float(tol))
        if v is None:
            return
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError("goal_heading", f"must be a finite number (radians), got {quote(v)}")
        if self.robot_model == "disc":
            raise ConfigError("goal_heading", "a disc robot has no heading; a goal heading needs robot car, "
                              "reeds-shepp or diff-drive")
        object.__setattr__(self, "goal_heading", float(v))

    def heading_reached(self, heading: float | None) -> bool:
        """Whether ``heading`` (radians) is within ``goal_heading_tolerance`` of ``goal_heading``; always
        true without a goal heading."""
        from ompl_checkreset.kinematics import wrap

        if self.goal_heading is None or heading is None:
            return True
        return abs(float(wrap(heading - self.goal_heading))) <= self.goal_heading_tolerance + 1e-9

    def at_goal(self, position, heading: float | None = None) -> bool:
        """The goal test: ``position`` within ``goal_tolerance`` of the goal and ``heading`` (``None``: a disc
        robot's) within the goal heading's tolerance (:meth:`heading_reached`)."""
        return math.dist(position, self.goal) <= self.goal_tolerance and self.heading_reached(heading)

    @property
    def motion_model(self):
        """The robot's :class:`~ompl_checkreset.kinematics.RobotModel`."""
        from ompl_checkreset.kinematics import RobotModel

        return RobotModel(self.robot_model, self.turning_radius, self.max_turn_rate)

    def _check_scen_fields(self) -> None:
        v = self.optimal_length
        if v is not None:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
                raise ConfigError("optimal_length", f"must be a finite number >= 0 (or left out), got {quote(v)}")
            object.__setattr__(self, "optimal_length", float(v))
        b = self.bucket
        if b is not None:
            if isinstance(b, bool) or not isinstance(b, (int, np.integer)) or b < 0:
                raise ConfigError("bucket", f"must be an integer >= 0 (or left out), got {quote(b)}")
            object.__setattr__(self, "bucket", int(b))

    def _check_obstacles_fit(self) -> None:
        """An obstacle must fit in the world with room to move: twice its radius below the shorter side."""
        if not self.obstacle_count:
            return
        which = ("obstacle_radii" if self.obstacle_radii is not None else
                 "obstacle_radius_range" if self.obstacle_radius_range is not None else "obstacle_radius")
        r = self.max_obstacle_radius
        side = min(self.width, self.height)
        if not 2 * r < side:
            raise ConfigError(which, f"an obstacle of radius {r:g} does not fit in the {self.width} x {self.height} "
                              f"world: twice the radius must be below {side}")

    def _check_speeds(self) -> None:
        """Speeds at most ``MAX_SPEED`` (a footprint grows by speed x time: it must stay a finite number)."""
        which = ("obstacle_speeds" if self.obstacle_speeds is not None else
                 "obstacle_speed_range" if self.obstacle_speed_range is not None else "obstacle_speed")
        for name, v in (("robot_speed", self.robot_speed), (which, self.max_obstacle_speed)):
            if v > MAX_SPEED:
                raise ConfigError(name, f"must be at most {MAX_SPEED:g} cells per time unit, got {v:g}")

    def _robot_position(self, name: str, value: Any) -> tuple[float, float]:
        """``value`` as a robot centre that keeps the robot inside the map and off static cells."""
        p = as_point(name, value)
        r = self.inner_radius  # a rectangle's start is tested at its heading too (_check_rectangle_start)
        if not (r <= p[0] <= self.width - r and r <= p[1] <= self.height - r):
            what = f"radius {r:g}" if self.robot_length is None else f"its inscribed disc, radius {r:g}"
            raise ConfigError(
                name,
                f"must keep the robot ({what}) inside x in [{r:g}, {self.width - r:g}], "
                f"y in [{r:g}, {self.height - r:g}], got ({p[0]:g}, {p[1]:g})",
            )
        if discs_hit_static([p], r, self.blocked)[0]:
            what = "robot_radius" if self.robot_length is None else "the robot"
            raise ConfigError(name, f"the robot (radius {r:g}) does not fit at ({p[0]:g}, {p[1]:g}): its disc "
                              f"overlaps a static (blocked) cell; move it or make {what} smaller")
        return p

    def _check_robots(self, robots: Any) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
        """Validate the fleet: starts and goals inside the map and free, apart enough from each other."""
        try:
            items = list(robots)
        except TypeError:
            raise ConfigError("robots", f"must be a list of {{start, goal}} pairs, got {quote(robots)}") from None
        if not items:
            raise ConfigError("robots", "must list at least one robot (or be left out)")
        if len(items) > MAX_ROBOTS:
            raise ConfigError("robots", f"must list at most {MAX_ROBOTS} robots, got {len(items)}")
        out = []
        r = self.robot_radius
        for i, item in enumerate(items):
            if isinstance(item, dict):
                extra = set(item) - {"start", "goal"}
                if extra or "start" not in item or "goal" not in item:
                    raise ConfigError("robots",
                                      f"robot {i} must have exactly the keys start and goal, got {quote(item)}")
                pair = (item["start"], item["goal"])
            else:
                try:
                    pair = tuple(item)
                except TypeError:
                    pair = ()
                if len(pair) != 2:
                    raise ConfigError("robots", f"robot {i} must be a (start, goal) pair, got {quote(item)}")
            out.append(tuple(self._robot_position(f"robots[{i}].{w}", p)
                             for w, p in zip(("start", "goal"), pair, strict=True)))
        # Robots must not start in contact, and a robot parked at its goal must leave
        # every other goal reachable: goals at least two radii plus two tolerances apart.
        need = {"start": 2 * r, "goal": 2 * r + 2 * self.goal_tolerance}
        for w, j in (("start", 0), ("goal", 1)):
            for a in range(len(out)):
                for b in range(a):
                    d = math.dist(out[a][j], out[b][j])
                    if d <= need[w]:
                        raise ConfigError("robots", f"robots {b} and {a} have {w}s {d:g} cells apart; "
                                          f"they must be more than {need[w]:g} apart")
        return tuple(out)

    @functools.cached_property
    def blocked(self) -> NDArray[np.bool_]:
        """The static map as ``[height, width]`` bool, read-only (all free when there is none)."""
        if self.static_map is not None:
            return self.static_map
        free = np.zeros((self.height, self.width), dtype=bool)
        free.setflags(write=False)
        return free

    @property
    def max_obstacle_radius(self) -> float:
        """The largest radius any obstacle can have."""
        if self.obstacle_radii is not None:
            return max(self.obstacle_radii, default=0.0)
        if self.obstacle_radius_range is not None:
            return self.obstacle_radius_range[1]
        return self.obstacle_radius

    @property
    def max_obstacle_speed(self) -> float:
        """The largest speed bound any obstacle can have."""
        if self.obstacle_speeds is not None:
            return max(self.obstacle_speeds, default=0.0)
        if self.obstacle_speed_range is not None:
            return self.obstacle_speed_range[1]
        return self.obstacle_speed

    def obstacle_parameters(self, rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Per-obstacle (radii, speed bounds): the lists, else draws from the ranges, else the scalars.

        Draws from ``rng`` only for a range that is set, so scenarios without
        ranges keep their random streams.
        """
        n = self.obstacle_count
        out = []
        for values, span, scalar in ((self.obstacle_radii, self.obstacle_radius_range, self.obstacle_radius),
                                     (self.obstacle_speeds, self.obstacle_speed_range, self.obstacle_speed)):
            if values is not None:
                out.append(np.asarray(values, dtype=float))
            elif span is not None:
                out.append(rng.uniform(span[0], span[1], n))
            else:
                out.append(np.full(n, scalar))
        return out[0], out[1]

    @property
    def footprint_shape(self) -> str:
        """The geometric shape of the footprints (``"risk"`` footprints are discs)."""
        return "disc" if self.footprint == "risk" else self.footprint

    @property
    def straight_line(self) -> float:
        """Distance from start to goal, cells."""
        return math.dist(self.start, self.goal)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with ``changes`` applied (validated again)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise _unknown_field(sorted(unknown)[0], field_names())
        return dataclasses.replace(self, **changes)

    def episode_cost(self, checks: int, time: float, path_length: float, collisions: int) -> float:
        """The cost model applied to one episode's counts."""
        return (self.cost_per_check * checks + self.cost_per_time * time + self.cost_per_length * path_length
                + self.collision_penalty * collisions)

    def steps_needed(self, length: float) -> int:
        """Steps the robot needs at full speed for ``length`` cells."""
        return math.ceil(length / (self.robot_speed * self.dt) - 1e-9)

    def warnings(self) -> list[str]:
        """Advisories that are not errors (the run is allowed, the guarantee weakened)."""
        if self.units != "cells":
            return [f"{w} (in cells of {self.resolution:g} m)" for w in self.in_cells().warnings()]
        out = []
        if self.max_obstacle_speed >= self.robot_speed:
            which = ("obstacle_speeds" if self.obstacle_speeds is not None else
                     "obstacle_speed_range" if self.obstacle_speed_range is not None else "obstacle_speed")
            out.append(
                f"{which} ({self.max_obstacle_speed:g}) >= robot_speed ({self.robot_speed:g}): "
                "the robot cannot always escape, so zero collisions is not guaranteed"
            )
        fastest = self.steps_needed(self.straight_line)
        if fastest > self.max_steps:
            out.append(step_limit_warning(self.max_steps, fastest, "the straight line to the goal"))
        need = self.robot_radius + self.max_obstacle_radius + self.max_obstacle_speed * self.dt + 1.5
        if self.sensor_range < need:
            out.append(
                f"sensor_range ({self.sensor_range:g}) < {need:g} (radii + one obstacle step + raster margin): "
                "after a check the robot may have no safe move, so zero collisions is not guaranteed"
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain values (the static map as a list of row strings, '#' blocked)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["start"], d["goal"] = list(self.start), list(self.goal)
        for name in ("obstacle_radius_range", "obstacle_speed_range", "obstacle_radii", "obstacle_speeds"):
            if d[name] is not None:
                d[name] = list(d[name])
        if self.robots is not None:
            d["robots"] = [{"start": list(a), "goal": list(b)} for a, b in self.robots]
        if self.static_map is not None:
            d["static_map"] = ["".join("#" if b else "." for b in row) for row in self.static_map]
        if self.origin is not None:
            d["origin"] = list(self.origin)
        return d


def step_limit_warning(max_steps: int, needed: int, what: str) -> str:
    """The warning for a step limit the robot cannot meet."""
    return (f"max_steps ({max_steps}) is below the {needed} steps {what} takes at full speed: the robot "
            f"cannot arrive; raise max_steps (e.g. --max-steps {2 * needed})")


def field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(Scenario)]


def _unknown_field(key: Any, allowed: list[str]) -> ConfigError:
    """The error for a field that is not one: named by the key (quoted if it is not a short name),
    with the allowed names closest to it (the whole list would not fit on a line)."""
    import difflib

    text = str(key)
    name = text if text.isidentifier() and len(text) <= 40 else quote(key)
    close = difflib.get_close_matches(text[:100], allowed, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    return ConfigError(name, f"unknown field{hint} (the fields: {', '.join(allowed[:4])}, ...; docs/scenarios.md)")


def _paper(**kw: Any) -> Scenario:
    base = dict(
        name="paper", width=500, height=500, start=(0.5, 0.5), goal=(499.5, 499.5),
        obstacle_count=50, obstacle_radius=0.5, robot_radius=0.5, robot_speed=1.0,
        obstacle_speed=0.5, obstacle_motion="random-walk", footprint="square", dt=1.0,
    )
    base.update(kw)
    return Scenario(**base)


def generated(kind: str, /, width: int | None = None, height: int | None = None, map_seed: int = 0,
              **overrides: Any) -> Scenario:
    """A ``maze`` or ``rooms`` world (``ompl_checkreset.maps``) with moving obstacles on its free cells.

    The map is a pure function of ``(kind, width, height, map_seed)``; the
    episode seed (``seed=``) moves the obstacles. Start and goal default to
    free cells near opposite corners (``maps.default_endpoints``).
    """
    from ompl_checkreset import maps

    if kind not in GENERATORS:
        raise ConfigError("preset", f"generated worlds are {', '.join(GENERATORS)}, got {quote(kind)}")
    make, defaults = GENERATORS[kind]
    w = defaults["width"] if width is None else width
    h = defaults["height"] if height is None else height
    for name, v in (("width", w), ("height", h)):
        if isinstance(v, bool) or not isinstance(v, int) or not 8 <= v <= MAX_SIDE:
            raise ConfigError(name, f"must be an integer in [8, {MAX_SIDE}] for a generated world, got {quote(v)}")
    if isinstance(map_seed, bool) or not isinstance(map_seed, int) or not 0 <= map_seed < 2**63:
        raise ConfigError("map_seed", f"must be an integer in [0, 2**63), got {quote(map_seed)}")
    grid = make(w, h, map_seed)
    grid.setflags(write=False)
    base = dict(name=kind, width=w, height=h, static_map=grid, obstacle_count=defaults["obstacle_count"],
                footprint="disc", spawn_clearance=3.0, max_steps=defaults["max_steps"])
    if "start" not in overrides or "goal" not in overrides:
        start, goal = maps.default_endpoints(grid)
        base.update(start=start, goal=goal)
    base.update(overrides)
    return Scenario(**base)


def _maze(w: int, h: int, seed: int) -> NDArray[np.bool_]:
    from ompl_checkreset import maps

    return maps.maze(w, h, seed, corridor=7, wall=2)


def _rooms(w: int, h: int, seed: int) -> NDArray[np.bool_]:
    from ompl_checkreset import maps

    return maps.rooms(w, h, seed, room=40)


# kind -> (map generator (width, height, seed), defaults). Corridors and doors are
# wide enough for the robot to pass an obstacle (a 1-cell passage is impassable).
GENERATORS: dict[str, tuple[Any, dict[str, int]]] = {
    "maze": (_maze, dict(width=121, height=121, obstacle_count=12, max_steps=6000)),
    "rooms": (_rooms, dict(width=160, height=160, obstacle_count=24, max_steps=6000)),
}


# name -> (builder, one-line description). docs/scenarios.md maps each value to the paper.
PRESETS: dict[str, tuple[Any, str]] = {
    "default": (
        lambda: _paper(name="default", footprint="disc"),
        "the paper's world with disc footprints (tight for a Euclidean speed bound)",
    ),
    "paper": (_paper, "the source paper: 500 x 500, 50 random-walk obstacles, square grow_obst footprints"),
    "dense": (
        lambda: _paper(name="dense", width=100, height=100, goal=(99.5, 99.5), obstacle_count=80,
                       footprint="disc", spawn_clearance=3.0, max_steps=2000),
        "100 x 100 with 80 obstacles at half the robot's speed",
    ),
    "maze": (
        lambda: generated("maze"),
        "a generated 121 x 121 maze (corridors 7 cells wide) with 12 moving obstacles",
    ),
    "rooms": (
        lambda: generated("rooms"),
        "a generated 160 x 160 grid of 40-cell rooms joined by doors, 24 moving obstacles",
    ),
}


def preset(name: str, /, **overrides: Any) -> Scenario:
    """The named preset scenario, with ``overrides`` applied (``name=`` renames it)."""
    if name not in PRESETS:
        raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}, got {quote(name)}")
    if name in GENERATORS and ({"width", "height", "map_seed"} & set(overrides)) and "static_map" not in overrides:
        # A generated world is regenerated at the size asked for.
        return generated(name, **overrides)
    sc = PRESETS[name][0]()
    return sc.replace(**overrides) if overrides else sc


def parse_static_map(rows: Any) -> NDArray[np.bool_]:
    """Rows of characters (``#`` or ``@`` blocked, ``.`` free); row ``i`` is ``y in [i, i+1)``."""
    if not isinstance(rows, list) or not rows or not all(isinstance(r, str) for r in rows):
        raise ConfigError("static_map", "must be a non-empty list of strings of '.' (free) and '#' (blocked)")
    if len({len(r) for r in rows}) != 1:
        raise ConfigError("static_map", "rows must all have the same length")
    bad = set("".join(rows)) - set(".#@")
    if bad:
        raise ConfigError("static_map", f"allowed characters are '.', '#', '@', got {quote(''.join(sorted(bad)))}")
    return np.array([[c != "." for c in r] for r in rows], dtype=bool)


def with_map(changes: dict[str, Any], path: str | Path, units: str = "cells") -> dict[str, Any]:
    """``changes`` plus the static map read from ``path`` (its size, a ROS map's resolution and origin too;
    start and goal near opposite corners unless ``changes`` gives them, in ``changes["units"]``, else ``units``)."""
    from ompl_checkreset import maps
    from ompl_checkreset.units import MapFrame

    grid = maps.load_map(path)
    out = dict(changes, static_map=grid.blocked, width=grid.width, height=grid.height)
    # A map in cells (Moving AI) clears the resolution a scenario may have had from a ROS map.
    out.update(resolution=grid.resolution if grid.metric else None, origin=grid.origin if grid.metric else None)
    out.setdefault("name", grid.name or Path(path).stem)
    if "start" not in out or "goal" not in out:
        start, goal = maps.default_endpoints(grid.blocked)
        if out.get("units", units) == "m" and grid.metric:
            frame = MapFrame(grid.resolution, grid.origin)
            start, goal = (tuple(float(v) for v in frame.to_metres(p)) for p in (start, goal))
        out.setdefault("start", start)
        out.setdefault("goal", goal)
    return out


def scenario_from_dict(data: dict[str, Any], base_dir: str | Path | None = None) -> Scenario:
    """Build a scenario from plain values (a TOML table): optional ``preset`` plus field overrides.

    ``map = "FILE"`` (a Moving AI ``.map`` or ROS ``.yaml``, relative to
    ``base_dir``) sets the static map, the size and, unless given, start and goal.
    """
    data = dict(data)
    base = data.pop("preset", "default")
    if not isinstance(base, str):
        raise ConfigError("preset", f"must be a string, got {quote(base)}")
    allowed = set(field_names())
    map_file = data.pop("map", None)
    for key in data:
        if key not in allowed:
            raise _unknown_field(key, ["preset", "map", *field_names()])
    if map_file is not None:
        if "static_map" in data:
            raise ConfigError("map", "give either map (a file) or static_map (rows), not both")
        if not isinstance(map_file, str):
            raise ConfigError("map", f"must be a file name (.map, .yaml), got {quote(map_file)}")
        path = Path(map_file)
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        data = with_map(data, path)
    if "static_map" in data and not isinstance(data["static_map"], np.ndarray):
        grid = parse_static_map(data["static_map"])
        data["static_map"] = grid
        data.setdefault("height", grid.shape[0])
        data.setdefault("width", grid.shape[1])
    if "sensor_range" in data and data["sensor_range"] in ("inf", "infinite", "unlimited"):
        data["sensor_range"] = math.inf
    return preset(base, **data)


def load_scenario(path: str | Path) -> Scenario:
    """Read a TOML scenario file (same field names as :class:`Scenario`, optional ``preset``)."""
    p = Path(path)
    where = quote(str(p), QUOTE_PATH_CHARS)
    raw = read_bounded(p, "scenario", MAX_SCENARIO_BYTES, "scenario file")
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ConfigError("scenario", f"{where} is not UTF-8 text (TOML files must be)") from None
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as e:  # ValueError: an int of 5000 digits
        what = "nested too deeply" if isinstance(e, RecursionError) else shorten(e, QUOTE_PATH_CHARS)
        raise ConfigError("scenario", f"malformed TOML in {where}: {what}") from None
    if "scenario" in data and isinstance(data["scenario"], dict) and len(data) == 1:
        data = data["scenario"]
    return scenario_from_dict(data, base_dir=p.parent)


# Fields that set the world's size (a map file sets them, a static map cannot change them).
_SIZE_FIELDS = ("width", "height")


def build_scenario(
    name: str = "default",
    /,
    *,
    scenario_file: str | Path | None = None,
    map_file: str | Path | None = None,
    scen_file: str | Path | None = None,
    scen_index: int | None = None,
    map_seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """The scenario a command asks for: a base (a TOML file, else a preset), a map, then field overrides.

    The rules ``ompl-checkreset run``, ``compare`` and ``bench`` share:

    - ``scenario_file`` (TOML, :func:`load_scenario`) takes the place of the preset ``name``.
    - A generated preset (``maze``, ``rooms``) is generated at the ``width`` and
      ``height`` of ``overrides`` (if given) from ``map_seed`` (default 0); ``map_seed``
      is refused for any other base.
    - ``map_file`` (Moving AI ``.map``, ROS ``.yaml``) replaces the static map and sets
      the size (``width`` and ``height`` overrides are refused), the name and, unless
      ``overrides`` give them, start and goal (:func:`with_map`).
    - ``scen_file`` (Moving AI ``.scen``): start and goal from its line ``scen_index``
      (default 0) unless ``overrides`` give them, on ``map_file`` or else the map the
      line names (tried relative to the ``.scen`` file's folder, then by file name
      there). ``scen_index`` needs ``scen_file``.
    - Otherwise a ``width`` or ``height`` override resizes the world, moving the goal to
      the corner opposite the start unless ``goal`` is overridden; a scenario with a
      static map cannot be resized.

    Args:
        name: a preset, one of :data:`PRESETS`.
        scenario_file: a TOML scenario file.
        map_file: a static map file.
        scen_file: a Moving AI scenario file.
        scen_index: the line of ``scen_file`` to use (0-based).
        map_seed: the seed of a generated preset's map.
        overrides: :class:`Scenario` field values applied last (validated by it).

    Raises:
        ConfigError: naming the field (or the option it comes from) at fault.
    """
    changes = dict(overrides or {})
    if scen_index is not None and not scen_file:
        raise ConfigError("scen_index", "needs --scen FILE.scen")
    if map_seed is not None and (scenario_file or name not in GENERATORS):
        raise ConfigError("map_seed", f"only for the generated presets {', '.join(GENERATORS)}")
    if scenario_file:
        sc = load_scenario(scenario_file)
    elif name in GENERATORS and not (map_file or scen_file):
        # The generator uses up the size.
        width, height = changes.pop("width", None), changes.pop("height", None)
        sc = generated(name, width=width, height=height, map_seed=map_seed or 0)
    else:
        sc = preset(name)
    resized = any(name in changes for name in _SIZE_FIELDS)
    if map_file or scen_file:
        if resized:
            raise ConfigError("width", "a map file sets the world's size; leave out --width and --height")
        return sc.replace(**_map_changes(changes, map_file, scen_file, scen_index, sc.units))
    if resized and "goal" not in changes:
        # A resized world keeps the goal in the corner opposite the start.
        w, h = changes.get("width", sc.width), changes.get("height", sc.height)
        changes["goal"] = (w - 0.5, h - 0.5)
    if resized and sc.static_map is not None:
        raise ConfigError("width", "cannot resize a scenario with a static map")
    return sc.replace(**changes) if changes else sc


def _exists(p: Path) -> bool:
    """``p.exists()``, false for a name the system refuses (too long) rather than an error."""
    try:
        return p.exists()
    except OSError:
        return False


def _map_changes(changes: dict[str, Any], map_file: str | Path | None, scen_file: str | Path | None,
                 scen_index: int | None, units: str = "cells") -> dict[str, Any]:
    """``changes`` plus those of the map file and the ``.scen`` line (start and goal from the line unless given)."""
    from ompl_checkreset import maps

    if not scen_file:
        assert map_file is not None
        return with_map(changes, map_file, units)
    entries = maps.read_movingai_scen(scen_file)
    index = 0 if scen_index is None else scen_index
    map_path = map_file
    if map_path is None:
        # .scen files name their map relative to the benchmark's root (often "maps/x.map"):
        # try that beside the .scen file, then the bare file name.
        named = Path(maps.select_scen(entries, index).map)
        here = Path(scen_file).parent
        map_path = str(next((p for p in (here / named, here / named.name) if _exists(p)), here / named))
    grid = maps.load_map(map_path)
    entry = maps.select_scen(entries, index, grid.blocked)
    start, goal = entry.endpoints()
    own = "start" not in changes and "goal" not in changes
    changes.setdefault("start", start)
    changes.setdefault("goal", goal)
    if own:
        # The line's own problem: its optimum and bucket are reported beside the episode.
        changes.setdefault("optimal_length", entry.optimal_length)
        changes.setdefault("bucket", entry.bucket)
    return with_map(changes, map_path, units)
