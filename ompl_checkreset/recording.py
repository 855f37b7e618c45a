"""Rerun recordings of episodes (docs/recordings.md). The only module that imports rerun.

A recording is made from a :class:`~ompl_checkreset.trace.Trace`: the live
path (``run_episode(..., recording=rec)``, also on an exception mid-episode)
and the replay path (``ompl-checkreset replay``) are the same code. Per-step
data goes out in a few ``send_columns`` batches, so recording costs little
beside the episode itself.

Entity layout under ``prefix`` (empty for a single episode):
``world/map`` (static), ``world/obstacles``, ``world/footprints``,
``world/robot``, ``world/goal``, ``world/travelled``, ``world/checks``,
``world/plan``, ``events/checks``, ``metrics/*``: everything drawn in the
world view under its origin ``world``. A fleet (:func:`record_fleet`) has the
world once and each robot under ``world/robots/<i>/``, ``events/robot<i>/``
and ``metrics/robot<i>/``. Timelines: ``step`` (sequence) and
``sim_time`` (duration, seconds = simulation time units).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import ArrayLike

from ompl_checkreset.shape import Rectangle, point_rect_distance
from ompl_checkreset.trace import Trace
from validity.footprints import Footprints, segment_hit_times

APP_ID = "ompl-checkreset"
_MAP_CLASSES = [(0, "free", (245, 245, 245)), (1, "blocked", (60, 60, 60))]


def open_recording(path: str | Path, recording_id: str, blueprint: rrb.Blueprint | None = None) -> rr.RecordingStream:
    """A recording stream writing to ``path`` with no wall-clock stamps (same run, same file)."""
    rec = rr.RecordingStream(APP_ID, recording_id=recording_id)
    rec.set_log_time_enabled(False)
    rec.save(str(path), default_blueprint=blueprint)
    return rec


def write_rrd(result_or_trace, path: str | Path) -> Path:
    """Write one episode (an ``EpisodeResult`` or a ``Trace``) to a ``.rrd`` file, complete on return."""
    trace = getattr(result_or_trace, "trace", result_or_trace)
    if not isinstance(trace, Trace):
        raise TypeError(f"write_rrd takes an EpisodeResult or a Trace, got {type(result_or_trace).__name__}")
    # (Planning times per solve are recorded when run_episode(recording=...) does the recording.)
    with open_recording(path, f"episode-{trace.seed}", episode_blueprint()) as rec:
        record_trace(trace, rec, label=f"seed {trace.seed}")
    return Path(path)


def episode_blueprint(prefixes: Sequence[str] = ("",), robots: int = 0) -> rrb.Blueprint:
    """The world view beside the metrics and the event log, one world view per prefix
    (``robots``: the size of a fleet recorded with :func:`record_fleet`)."""
    history = rrb.VisibleTimeRanges(
        [
            rrb.VisibleTimeRange(
                "step", start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.cursor_relative()
            )
        ]
    )
    worlds = []
    for p in prefixes:
        root = f"{p}/world" if p else "world"
        trails = [f"{root}/travelled", f"{root}/checks"]
        trails += [f"{root}/robots/{i}/{e}" for i in range(robots) for e in ("travelled", "checks")]
        worlds.append(
            rrb.Spatial2DView(origin=root, name=p or "world", overrides=dict.fromkeys(trails, history))
        )
    under = [f"/{p}" if p else "" for p in prefixes]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Grid(*worlds) if len(worlds) > 1 else worlds[0],
            rrb.Vertical(
                _metrics_views(prefixes, under, robots),
                rrb.TextLogView(origin="/", contents=[f"{u}/events/**" for u in under], name="events"),
                row_shares=[2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _metrics_views(prefixes: Sequence[str], under: Sequence[str], robots: int) -> rrb.View | rrb.Container:
    """One plot of a lone robot's metrics; for a ``compare`` or a fleet, one plot per metric with one line
    per planner or robot in its colour, and a single legend (the same in every plot) on the first."""
    if len(prefixes) == 1 and not robots:
        return rrb.TimeSeriesView(origin="/", contents=[f"{under[0]}/metrics/**"], name="metrics",
                                  plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop))
    if robots:  # the fleet's series carry their name and colour (record_fleet)
        lines = [(f"/metrics/robot{i}", None) for i in range(robots)]
    else:  # compare: one colour per planner, its name in the legend
        lines = [(f"{u}/metrics", rr.SeriesLines(colors=[FLEET_COLORS[j % len(FLEET_COLORS)]], names=[p]))
                 for j, (u, p) in enumerate(zip(under, prefixes, strict=True))]
    views = []
    for m, (key, title, _) in enumerate(_METRICS):
        paths = [f"{base}/{key}" for base, _ in lines]
        overrides = {path: style for path, (_, style) in zip(paths, lines, strict=True) if style is not None}
        views.append(rrb.TimeSeriesView(origin="/", contents=paths, name=title, overrides=overrides or None,
                                        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop, visible=m == 0)))
    return rrb.Grid(*views, grid_columns=2)


def _footprints_at(trace: Trace, k: int) -> Footprints:
    """The footprints the robot had when it decided step ``k`` (of the obstacles it had seen)."""
    ids = np.flatnonzero(trace.seen_step[k] >= 0)
    seen = trace.seen_step[k, ids]
    return Footprints(
        centers=trace.obstacles[seen, ids],
        seen_at=seen * trace.dt,
        speeds=trace.obstacle_speed[ids],
        base_radius=trace.obstacle_radius[ids] + trace.robot_radius,
        shape="disc" if trace.footprint == "risk" else trace.footprint,
        risk_eps=trace.risk_eps if trace.footprint == "risk" else None,
        dt=trace.dt,
    )


def record_trace(
    trace: Trace,
    rec: rr.RecordingStream,
    *,
    prefix: str = "",
    planning_times_s: Sequence[float] | None = None,
    planning_steps: Sequence[int] | None = None,
    label: str = "",
) -> None:
    """Log ``trace`` into ``rec`` under ``prefix`` (see the module docstring for the layout).

    ``planning_times_s`` at ``planning_steps`` (wall-clock, so not in the
    trace) adds the ``metrics/planning_time_ms`` series, one point per solve.
    """
    root = f"{prefix}/" if prefix else ""
    _record_world(trace, rec, root)
    _record_footprints(trace, rec, f"{root}world/footprints", trace.seen_step, _FOOTPRINT_COLOR)
    _record_robot(trace, rec, _Layout.single(root), _ROBOT_COLOR, label, planning_times_s, planning_steps)


# The colours docs/recordings.md lists: robot blue, goal green, plan purple, footprints orange, true
# obstacles black, check markers red.
_ROBOT_COLOR = (30, 90, 220)
_GOAL_COLOR = (40, 170, 60)
_PLAN_COLOR = (120, 40, 200)
_FOOTPRINT_COLOR = (220, 120, 30, 255)
_OBSTACLE_COLOR = (20, 20, 20)
_CHECK_COLOR = (220, 30, 30)
# Metric entity -> legend name and colour of a lone robot's series (those of a fleet or a compare are
# coloured by robot or planner).
_METRICS = (("checks", "checks", _CHECK_COLOR), ("clearance", "clearance (cells)", (40, 150, 170)),
            ("footprints_on_plan", "footprints on plan", _FOOTPRINT_COLOR[:3]),
            ("planning_time_ms", "planning time (ms)", _PLAN_COLOR))
# Minimum sizes on screen, UI points: a 500 x 500 world fills some 650 points of the world view at 1280 x 800,
# so a robot of radius 1 cell would be a speck of one point at true size.
_VIEW_POINTS = 650.0
_MIN_PT = {"robot": 6.0, "goal": 6.0, "obstacle": 3.0, "check": 3.5, "plan": 1.5, "travelled": 1.2}
# Drawing order in the world view (higher on top) of what is logged once or per event; per step, Rerun's
# defaults already put points (robot, obstacles) over lines (travelled) over footprints.
_DRAW_ORDER = {"plan": 25.0, "checks": 35.0, "goal": 38.0}


def _legible(radius: ArrayLike, trace: Trace, kind: str) -> np.ndarray:
    """Radii at true size (cells) where that is at least ``_MIN_PT[kind]`` UI points on a world view of the
    whole map at 1280 x 800, else that minimum in UI points (Rerun reads a negative radius as UI points)."""
    r = np.asarray(radius, dtype=np.float32)
    points_per_cell = _VIEW_POINTS / (max(trace.static_map.shape) * (trace.resolution or 1.0))  # per unit
    return np.where(r * points_per_cell >= _MIN_PT[kind], r, np.float32(rr.Radius.ui_points(_MIN_PT[kind])))


# One colour per robot of a fleet (robot 0 keeps the single robot's blue), cycled beyond 8.
FLEET_COLORS = ((30, 90, 220), (200, 40, 40), (40, 160, 60), (150, 60, 200), (230, 150, 20), (20, 170, 180),
                (200, 60, 150), (110, 110, 110))


@dataclass(frozen=True)
class _Layout:
    """Where one robot's entities go."""

    robot: str
    goal: str
    travelled: str
    checks: str
    plan: str
    events: str
    metrics: str

    @staticmethod
    def single(root: str) -> _Layout:
        return _Layout(f"{root}world/robot", f"{root}world/goal", f"{root}world/travelled", f"{root}world/checks",
                       f"{root}world/plan", f"{root}events/checks", f"{root}metrics")

    @staticmethod
    def fleet(i: int) -> _Layout:
        w = f"world/robots/{i}"
        return _Layout(f"{w}/robot", f"{w}/goal", f"{w}/travelled", f"{w}/checks", f"{w}/plan",
                       f"events/robot{i}/checks", f"metrics/robot{i}")


def _columns(trace: Trace) -> tuple[rr.TimeColumn, rr.TimeColumn, np.ndarray]:
    seq = np.arange(trace.steps + 1)
    return rr.TimeColumn("step", sequence=seq), rr.TimeColumn("sim_time", duration=trace.time), seq


def _record_world(trace: Trace, rec: rr.RecordingStream, root: str) -> None:
    """The map (static) and the true obstacles per step."""
    times, sim, _ = _columns(trace)
    n = trace.obstacles.shape[1]
    rec.log(f"{root}world", rr.AnnotationContext(_MAP_CLASSES), static=True)
    rec.log(f"{root}world/map", rr.SegmentationImage(trace.static_map.astype(np.uint8)), static=True)
    if trace.resolution is not None:
        # A trace in metres: the map's pixels (one per cell) placed where the map frame puts them.
        ox, oy, yaw = (float(v) for v in trace.origin)
        rec.log(f"{root}world/map", rr.Transform3D(translation=[ox, oy, 0.0], scale=trace.resolution,
                                                   rotation=rr.RotationAxisAngle(axis=[0, 0, 1], radians=yaw)),
                static=True)
    if n:
        rec.send_columns(
            f"{root}world/obstacles",
            indexes=[times, sim],
            columns=rr.Points2D.columns(
                positions=trace.obstacles.reshape(-1, 2),
                radii=np.tile(_legible(trace.obstacle_radius, trace, "obstacle"), trace.steps + 1),
                colors=np.tile([_OBSTACLE_COLOR], (n * (trace.steps + 1), 1)),
            ).partition([n] * (trace.steps + 1)),
        )


def _record_footprints(trace: Trace, rec: rr.RecordingStream, path: str, seen_step: np.ndarray,
                       color: tuple[int, ...]) -> None:
    """Footprints per step from ``seen_step`` (T+1, N): each obstacle's last sighting, -1 never seen."""
    times, sim, seq = _columns(trace)
    n = trace.obstacles.shape[1]
    if not n:
        return
    known = seen_step >= 0  # -1: never seen yet (a limited sensor), no footprint to draw
    seen = np.where(known, seen_step, 0)
    centers = trace.obstacles[seen, np.arange(n)[None, :]]  # (T+1, N, 2)
    elapsed = (seq[:, None] - seen) * trace.dt
    radius = trace.obstacle_radius + trace.robot_radius + trace.obstacle_speed * np.maximum(0.0, elapsed)
    radius = np.where(known, radius, 0.0)
    half = np.repeat(radius.reshape(-1, 1), 2, axis=1)
    shape_cls = rr.Ellipses2D if trace.footprint in ("disc", "risk") else rr.Boxes2D
    rgba = tuple(color) + (255,) * (4 - len(color))
    rec.send_columns(
        path,
        indexes=[times, sim],
        columns=shape_cls.columns(
            centers=centers.reshape(-1, 2),
            half_sizes=half,
            colors=np.tile([rgba], (n * (trace.steps + 1), 1)),
        ).partition([n] * (trace.steps + 1)),
    )


def _record_robot(
    trace: Trace,
    rec: rr.RecordingStream,
    at: _Layout,
    color: tuple[int, int, int],
    label: str,
    planning_times_s: Sequence[float] | None,
    planning_steps: Sequence[int] | None,
    goal_color: tuple[int, int, int] = _GOAL_COLOR,
    plan_color: tuple[int, int, int] = _PLAN_COLOR,
    series: str | None = None,
) -> None:
    """One robot: its goal, positions, travelled segments, plans, checks and metrics (``series``: the
    legend name of its metrics, drawn in ``color``; ``None``: each metric its own name and colour)."""
    times, sim, seq = _columns(trace)
    steps = trace.steps
    n = trace.obstacles.shape[1]
    rec.log(at.goal, rr.Points2D([trace.goal], radii=_legible([trace.goal_tolerance], trace, "goal"),
                                 colors=[goal_color], labels=["goal"], draw_order=_DRAW_ORDER["goal"]), static=True)
    rect = trace.robot_length is not None
    # A rectangle's robot_radius is its circumscribed disc's: its centre is drawn as its inscribed disc.
    body = 0.5 * min(trace.robot_length, trace.robot_width) if rect else trace.robot_radius
    rec.send_columns(
        at.robot,
        indexes=[times, sim],
        columns=rr.Points2D.columns(
            positions=trace.robot,
            radii=np.repeat(_legible([body], trace, "robot"), steps + 1),
            colors=np.tile([color], (steps + 1, 1)),
        ),
    )
    if rect:
        # The rectangle at its heading: a closed outline per instant (Boxes2D has no rotation in 2D).
        corners = Rectangle(trace.robot_length, trace.robot_width).corners(
            np.column_stack([trace.robot, trace.robot_heading]))
        outline = np.concatenate([corners, corners[:, :1]], axis=1)  # (T+1, 5, 2)
        rec.send_columns(
            f"{at.robot}/shape",
            indexes=[times, sim],
            columns=rr.LineStrips2D.columns(strips=outline, colors=np.tile([color], (steps + 1, 1)),
                                            radii=np.full(steps + 1, rr.Radius.ui_points(_MIN_PT["travelled"]),
                                                          dtype=np.float32)).partition([1] * (steps + 1)),
        )
    if trace.robot_heading is not None:
        # A car, Reeds-Shepp car or differential drive: its heading as an arrow from its centre.
        length = max(3.0 * body, 0.75 * trace.robot_length if rect else 0.0, 1.5)
        vec = length * np.column_stack([np.cos(trace.robot_heading), np.sin(trace.robot_heading)])
        rec.send_columns(
            f"{at.robot}/heading",
            indexes=[times, sim],
            columns=rr.Arrows2D.columns(origins=trace.robot, vectors=vec, colors=np.tile([color], (steps + 1, 1))),
        )
    if steps:
        # One two-point strip per step; the view shows their history.
        segs = np.stack([trace.robot[:-1], trace.robot[1:]], axis=1).reshape(-1, 2)
        rec.send_columns(
            at.travelled,
            indexes=[rr.TimeColumn("step", sequence=seq[1:]), rr.TimeColumn("sim_time", duration=trace.time[1:])],
            columns=rr.LineStrips2D.columns(strips=segs.reshape(steps, 2, 2), colors=np.tile([color], (steps, 1)),
                                            radii=np.full(steps, rr.Radius.ui_points(_MIN_PT["travelled"]),
                                                          dtype=np.float32)).partition([1] * steps),
        )

    # Plans: one log call per adopted plan (a few dozen at most).
    for i, k in enumerate(trace.plan_steps):
        pts, _ = trace.plan(i)
        rec.set_time("step", sequence=int(k))
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(at.plan, rr.LineStrips2D([pts], colors=[plan_color], radii=[rr.Radius.ui_points(_MIN_PT["plan"])],
                                         draw_order=_DRAW_ORDER["plan"]))

    # Checks: a marker where the robot stood and an event line.
    for j, k in enumerate(trace.checks):
        k = int(k)
        rec.set_time("step", sequence=k)
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(at.checks, rr.Points2D([trace.robot[k]], radii=_legible([2.0], trace, "check"), colors=[_CHECK_COLOR],
                                       draw_order=_DRAW_ORDER["checks"]))
        # A check is routine (INFO); WARN is for what went wrong.
        rec.log(
            at.events,
            rr.TextLog(f"{label + ': ' if label else ''}check {j + 1} at step {k}", level=rr.TextLogLevel.INFO),
        )

    # Metrics, each series named and coloured once (static).
    for key, name, default_color in _METRICS:
        rec.log(f"{at.metrics}/{key}", rr.SeriesLines(colors=[default_color if series is None else color],
                                                      names=[name if series is None else series]), static=True)
    if n:
        if rect:  # the true rectangle's distance to each obstacle
            poses = np.repeat(np.column_stack([trace.robot, trace.robot_heading]), n, axis=0)
            d = point_rect_distance(Rectangle(trace.robot_length, trace.robot_width), trace.obstacles.reshape(-1, 2),
                                    poses).reshape(-1, n)
            clearance = np.min(d - trace.obstacle_radius, axis=1)
        else:
            d = np.hypot(*(trace.robot[:, None, :] - trace.obstacles).transpose(2, 0, 1))
            clearance = np.min(d - trace.obstacle_radius - trace.robot_radius, axis=1)
        rec.send_columns(f"{at.metrics}/clearance", indexes=[times, sim],
                         columns=rr.Scalars.columns(scalars=clearance))
    cum = np.searchsorted(np.sort(trace.checks), seq, side="right")
    rec.send_columns(f"{at.metrics}/checks", indexes=[times, sim],
                     columns=rr.Scalars.columns(scalars=cum.astype(float)))
    touching = _footprints_touching_plan(trace)
    rec.send_columns(f"{at.metrics}/footprints_on_plan", indexes=[times, sim],
                     columns=rr.Scalars.columns(scalars=touching.astype(float)))
    if planning_times_s:
        ks = np.asarray(planning_steps, dtype=np.int64)
        rec.send_columns(
            f"{at.metrics}/planning_time_ms",
            indexes=[rr.TimeColumn("step", sequence=ks), rr.TimeColumn("sim_time", duration=ks * trace.dt)],
            columns=rr.Scalars.columns(scalars=1000.0 * np.asarray(planning_times_s)),
        )


def record_fleet(result, rec: rr.RecordingStream, *, planning: Sequence[tuple[Sequence[float], Sequence[int]]]
                 | None = None) -> None:
    """Log a fleet episode (:class:`~ompl_checkreset.fleet.FleetResult`): the world once, then every
    robot in its own colour under ``world/robots/<i>`` (robot, goal, travelled, checks, plan), with its
    checks under ``events/robot<i>`` and its metrics under ``metrics/robot<i>``.

    Footprints: with sharing, one set at ``world/footprints`` (each obstacle
    from its latest sighting by any robot still under way); without, each
    robot's own at ``world/robots/<i>/footprints`` in its colour.
    """
    traces = [r.trace for r in result.robots]
    longest = max(traces, key=lambda tr: tr.steps)
    _record_world(longest, rec, "")

    def padded(tr: Trace) -> np.ndarray:
        # After arriving a robot stops updating its belief; hold its last row.
        rows_ = longest.steps + 1 - len(tr.seen_step)
        return np.vstack([tr.seen_step, np.repeat(tr.seen_step[-1:], rows_, axis=0)]) if rows_ else tr.seen_step

    if result.share:
        seen = np.max(np.stack([padded(tr) for tr in traces]), axis=0)
        _record_footprints(longest, rec, "world/footprints", seen, _FOOTPRINT_COLOR)
    for i, tr in enumerate(traces):
        color = FLEET_COLORS[i % len(FLEET_COLORS)]
        if not result.share:
            _record_footprints(longest, rec, f"world/robots/{i}/footprints", padded(tr), color + (110,))
        times, steps = planning[i] if planning is not None else (None, None)
        _record_robot(tr, rec, _Layout.fleet(i), color, f"robot {i}", times, steps, goal_color=color,
                      plan_color=color, series=f"robot {i}")


def _footprints_touching_plan(trace: Trace) -> np.ndarray:
    """(T+1,) how many footprints could cover the rest of the current plan, per step.

    Evaluated where the plan or the belief changed (plans and checks) and held
    in between, where footprints only grow.
    """
    out = np.zeros(trace.steps + 1, dtype=int)
    events = sorted(set(trace.plan_steps.tolist()) | set(trace.checks.tolist()))
    for j, k in enumerate(events):
        i = int(np.searchsorted(trace.plan_steps, k, side="right")) - 1
        if i < 0 or k > trace.steps:
            continue
        pts, ts = trace.plan(i)
        t_now = k * trace.dt
        later = ts > t_now
        p = np.vstack([trace.robot[k], pts[later]])
        t = np.concatenate([[t_now], ts[later]])
        if len(p) < 2:
            continue
        hit, _ = segment_hit_times(p[:-1], p[1:], t[:-1], t[1:], _footprints_at(trace, k))
        end = events[j + 1] if j + 1 < len(events) else trace.steps + 1
        out[k:end] = int(np.isfinite(hit).any(axis=0).sum())
    return out
