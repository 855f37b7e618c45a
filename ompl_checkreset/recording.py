"""Rerun recordings of episodes (docs/recordings.md). The only module that imports rerun.

A recording is made from a :class:`~ompl_checkreset.trace.Trace`: the live
path (``run_episode(..., recording=rec)``, also on an exception mid-episode)
and the replay path (``ompl-checkreset replay``) are the same code. Per-step
data goes out in a few ``send_columns`` batches, so recording costs little
beside the episode itself.

Entity layout under ``prefix`` (empty for a single episode):
``world/map`` (static), ``world/obstacles``, ``world/footprints``,
``world/robot``, ``world/travelled``, ``world/checks``, ``plan/current``,
``events/checks``, ``metrics/*``. A fleet (:func:`record_fleet`) has the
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
                rrb.TimeSeriesView(origin="/", contents=[f"{u}/metrics/**" for u in under], name="metrics"),
                rrb.TextLogView(origin="/", contents=[f"{u}/events/**" for u in under], name="events"),
                row_shares=[2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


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


_ROBOT_COLOR = (30, 90, 220)
_FOOTPRINT_COLOR = (220, 120, 30, 255)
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
                       f"{root}plan/current", f"{root}events/checks", f"{root}metrics")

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
    if n:
        rec.send_columns(
            f"{root}world/obstacles",
            indexes=[times, sim],
            columns=rr.Points2D.columns(
                positions=trace.obstacles.reshape(-1, 2),
                radii=np.tile(np.maximum(trace.obstacle_radius, 0.5), trace.steps + 1),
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
    goal_color: tuple[int, int, int] = (40, 170, 60),
    plan_color: tuple[int, int, int] = (120, 40, 200),
) -> None:
    """One robot: its goal, positions, travelled segments, plans, checks and metrics."""
    times, sim, seq = _columns(trace)
    steps = trace.steps
    n = trace.obstacles.shape[1]
    rec.log(at.goal, rr.Points2D([trace.goal], radii=[max(trace.goal_tolerance, 1.0)], colors=[goal_color],
                                 labels=["goal"]), static=True)
    rec.send_columns(
        at.robot,
        indexes=[times, sim],
        columns=rr.Points2D.columns(
            positions=trace.robot,
            radii=np.full(steps + 1, max(trace.robot_radius, 1.0)),
            colors=np.tile([color], (steps + 1, 1)),
        ),
    )
    if steps:
        # One two-point strip per step; the view shows their history.
        segs = np.stack([trace.robot[:-1], trace.robot[1:]], axis=1).reshape(-1, 2)
        rec.send_columns(
            at.travelled,
            indexes=[rr.TimeColumn("step", sequence=seq[1:]), rr.TimeColumn("sim_time", duration=trace.time[1:])],
            columns=rr.LineStrips2D.columns(strips=segs.reshape(steps, 2, 2),
                                            colors=np.tile([color], (steps, 1))).partition([1] * steps),
        )

    # Plans: one log call per adopted plan (a few dozen at most).
    for i, k in enumerate(trace.plan_steps):
        pts, _ = trace.plan(i)
        rec.set_time("step", sequence=int(k))
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(at.plan, rr.LineStrips2D([pts], colors=[plan_color]))

    # Checks: a marker where the robot stood and an event line.
    for j, k in enumerate(trace.checks):
        k = int(k)
        rec.set_time("step", sequence=k)
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(at.checks, rr.Points2D([trace.robot[k]], radii=[2.0], colors=[(220, 30, 30)]))
        rec.log(
            at.events,
            rr.TextLog(f"{label + ': ' if label else ''}check {j + 1} at step {k}", level=rr.TextLogLevel.WARN),
        )

    # Metrics.
    if n:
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
                      plan_color=color)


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
