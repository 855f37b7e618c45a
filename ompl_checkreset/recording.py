"""Rerun recordings of episodes (docs/recordings.md). The only module that imports rerun.

A recording is made from a :class:`~ompl_checkreset.trace.Trace`: the live
path (``run_episode(..., recording=rec)``, also on an exception mid-episode)
and the replay path (``ompl-checkreset replay``) are the same code. Per-step
data goes out in a few ``send_columns`` batches, so recording costs little
beside the episode itself.

Entity layout under ``prefix`` (empty for a single episode):
``world/map`` (static), ``world/obstacles``, ``world/footprints``,
``world/robot``, ``world/travelled``, ``world/checks``, ``plan/current``,
``events/checks``, ``metrics/*``. Timelines: ``step`` (sequence) and
``sim_time`` (duration, seconds = simulation time units).
"""

from __future__ import annotations

from collections.abc import Sequence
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


def episode_blueprint(prefixes: Sequence[str] = ("",)) -> rrb.Blueprint:
    """The world view beside the metrics and the event log, one world view per prefix."""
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
        worlds.append(
            rrb.Spatial2DView(
                origin=root,
                name=p or "world",
                overrides={f"{root}/travelled": history, f"{root}/checks": history},
            )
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
    steps = trace.steps
    n = trace.obstacles.shape[1]
    seq = np.arange(steps + 1)
    times = rr.TimeColumn("step", sequence=seq)
    sim = rr.TimeColumn("sim_time", duration=trace.time)

    # Static: the map, its classes, and the goal.
    rec.log(f"{root}world", rr.AnnotationContext(_MAP_CLASSES), static=True)
    rec.log(f"{root}world/map", rr.SegmentationImage(trace.static_map.astype(np.uint8)), static=True)
    rec.log(
        f"{root}world/goal",
        rr.Points2D([trace.goal], radii=[max(trace.goal_tolerance, 1.0)], colors=[(40, 170, 60)], labels=["goal"]),
        static=True,
    )

    # Per step, batched: robot, obstacles, footprints, travelled segments.
    rec.send_columns(
        f"{root}world/robot",
        indexes=[times, sim],
        columns=rr.Points2D.columns(
            positions=trace.robot,
            radii=np.full(steps + 1, max(trace.robot_radius, 1.0)),
            colors=np.tile([[30, 90, 220]], (steps + 1, 1)),
        ),
    )
    if n:
        rec.send_columns(
            f"{root}world/obstacles",
            indexes=[times, sim],
            columns=rr.Points2D.columns(
                positions=trace.obstacles.reshape(-1, 2),
                radii=np.tile(np.maximum(trace.obstacle_radius, 0.5), steps + 1),
            ).partition([n] * (steps + 1)),
        )
        known = trace.seen_step >= 0  # -1: never seen yet (a limited sensor), no footprint to draw
        seen = np.where(known, trace.seen_step, 0)
        centers = trace.obstacles[seen, np.arange(n)[None, :]]  # (T+1, N, 2)
        elapsed = (seq[:, None] - seen) * trace.dt
        radius = trace.obstacle_radius + trace.robot_radius + trace.obstacle_speed * np.maximum(0.0, elapsed)
        radius = np.where(known, radius, 0.0)
        half = np.repeat(radius.reshape(-1, 1), 2, axis=1)
        shape_cls = rr.Ellipses2D if trace.footprint in ("disc", "risk") else rr.Boxes2D
        rec.send_columns(
            f"{root}world/footprints",
            indexes=[times, sim],
            columns=shape_cls.columns(
                centers=centers.reshape(-1, 2),
                half_sizes=half,
                colors=np.tile([[220, 120, 30, 255]], (n * (steps + 1), 1)),
            ).partition([n] * (steps + 1)),
        )
    if steps:
        # One two-point strip per step; the view shows their history.
        segs = np.stack([trace.robot[:-1], trace.robot[1:]], axis=1).reshape(-1, 2)
        rec.send_columns(
            f"{root}world/travelled",
            indexes=[rr.TimeColumn("step", sequence=seq[1:]), rr.TimeColumn("sim_time", duration=trace.time[1:])],
            columns=rr.LineStrips2D.columns(strips=segs.reshape(steps, 2, 2)).partition([1] * steps),
        )

    # Plans: one log call per adopted plan (a few dozen at most).
    for i, k in enumerate(trace.plan_steps):
        pts, _ = trace.plan(i)
        rec.set_time("step", sequence=int(k))
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(f"{root}plan/current", rr.LineStrips2D([pts], colors=[(120, 40, 200)]))

    # Checks: a marker where the robot stood and an event line.
    for j, k in enumerate(trace.checks):
        k = int(k)
        rec.set_time("step", sequence=k)
        rec.set_time("sim_time", duration=float(k * trace.dt))
        rec.log(f"{root}world/checks", rr.Points2D([trace.robot[k]], radii=[2.0], colors=[(220, 30, 30)]))
        rec.log(
            f"{root}events/checks",
            rr.TextLog(f"{label + ': ' if label else ''}check {j + 1} at step {k}", level=rr.TextLogLevel.WARN),
        )

    # Metrics.
    if n:
        d = np.hypot(*(trace.robot[:, None, :] - trace.obstacles).transpose(2, 0, 1))
        clearance = np.min(d - trace.obstacle_radius - trace.robot_radius, axis=1)
        rec.send_columns(
            f"{root}metrics/clearance", indexes=[times, sim], columns=rr.Scalars.columns(scalars=clearance)
        )
    cum = np.searchsorted(np.sort(trace.checks), seq, side="right")
    rec.send_columns(
        f"{root}metrics/checks", indexes=[times, sim], columns=rr.Scalars.columns(scalars=cum.astype(float))
    )
    touching = _footprints_touching_plan(trace)
    rec.send_columns(
        f"{root}metrics/footprints_on_plan",
        indexes=[times, sim],
        columns=rr.Scalars.columns(scalars=touching.astype(float)),
    )
    if planning_times_s:
        ks = np.asarray(planning_steps, dtype=np.int64)
        rec.send_columns(
            f"{root}metrics/planning_time_ms",
            indexes=[rr.TimeColumn("step", sequence=ks), rr.TimeColumn("sim_time", duration=ks * trace.dt)],
            columns=rr.Scalars.columns(scalars=1000.0 * np.asarray(planning_times_s)),
        )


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
