"""Timed paths: polylines whose vertices are reached at whole steps.

A timed path is ``(knots (M, 2), times (M,))``: the robot moves at constant
velocity from ``knots[i]`` at ``times[i]`` to ``knots[i+1]`` at ``times[i+1]``.
Each planned segment takes a whole number of steps (at a speed at most the
robot's), so every vertex falls on a step boundary and the robot's motion
within any step is one straight segment: exactly what the trace records and
the audit checks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def time_parameterize(
    path: ArrayLike, speed: float, dt: float, t0: float, min_durations: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arrival times for the vertices of ``path`` starting at ``t0``.

    Segment ``i`` takes ``ceil(length_i / (speed * dt))`` steps (at least one
    for a non-empty segment; zero-length segments are dropped unless
    ``min_durations`` keeps them as waits). With ``min_durations`` (one per
    segment, time units), a segment takes at least that long, rounded up to
    whole steps: the planner's own, slower timing.
    """
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    seg = np.hypot(*np.diff(p, axis=0).T)
    floor = np.zeros(len(seg)) if min_durations is None else np.asarray(min_durations, dtype=float)
    keep_seg = (seg > 1e-12) | (floor > 0.5 * dt)
    keep = np.concatenate([[True], keep_seg])
    p = p[keep]
    seg, floor = seg[keep_seg], floor[keep_seg]
    steps = np.maximum(1.0, np.ceil(np.maximum(seg / (speed * dt), floor / dt) - 1e-9))
    times = t0 + dt * np.concatenate([[0.0], np.cumsum(steps)])
    return p, times


def position_at(knots: NDArray, times: NDArray, t: float) -> NDArray[np.float64]:
    """(2,) position on the timed path at time ``t`` (clamped to its ends)."""
    if t <= times[0]:
        return knots[0].copy()
    if t >= times[-1]:
        return knots[-1].copy()
    i = int(np.asarray(times).searchsorted(t, side="right")) - 1
    f = (t - times[i]) / (times[i + 1] - times[i])
    return knots[i] + f * (knots[i + 1] - knots[i])


def polyline_length(path: ArrayLike) -> float:
    """Total length of the polyline ``path`` (M, 2), cells."""
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
