"""Collision audit against ground truth, in continuous time.

Between steps the robot and every obstacle move on straight segments at
constant velocity, so their separation is linear in time and its minimum over
the step is exact. A contact is an overlap with positive depth (distance
strictly below the sum of radii); touching is not a collision.

A rectangular robot (:func:`count_rect_collisions`) also turns between two
instants (its heading linear along the shorter turn): the steps where its
circumscribed disc (exactly, as above) or its conservative swept area
(``shape.rect_motions_hit_static``) could touch something are sampled at
instants between which no point of the robot or the obstacle moves more than
:data:`RECT_AUDIT_RESOLUTION`, and the true rectangle is tested at each of
them exactly (``shape.point_rect_distance``, ``shape.rects_hit_static``). A
contact shallower than half that resolution could pass between two samples.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.kinematics import wrap
from ompl_checkreset.shape import (
    Rectangle,
    interpolate_poses,
    point_rect_distance,
    rect_motions_hit_static,
    rects_hit_static,
)

RECT_AUDIT_RESOLUTION = 0.01  # cells: the most any point moves between two sampled instants of a rectangle's step


def _closest_distance(d0: NDArray, dd: NDArray) -> NDArray[np.float64]:
    """(...,) minimum over s in [0, 1] of ``|d0 + s dd|``; ``d0``, ``dd``: (..., 2)."""
    ll = np.sum(dd * dd, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ll > 0, -np.sum(d0 * dd, axis=-1) / ll, 0.0)
    s = np.clip(s, 0.0, 1.0)
    q = d0 + s[..., None] * dd
    return np.hypot(q[..., 0], q[..., 1])


def min_separation(robot0: NDArray, robot1: NDArray, obs0: NDArray, obs1: NDArray) -> NDArray[np.float64]:
    """(N,) minimum centre distance between the robot and each obstacle over one step.

    ``robot0``/``robot1``: (2,) robot centre at the step's start and end;
    ``obs0``/``obs1``: (N, 2) obstacle centres at the same instants.
    """
    d0 = np.asarray(robot0, float)[None, :] - np.asarray(obs0, float)
    dd = (np.asarray(robot1, float) - np.asarray(robot0, float))[None, :] - (
        np.asarray(obs1, float) - np.asarray(obs0, float)
    )
    return _closest_distance(d0, dd)


def trace_min_separations(robot: NDArray, obstacles: NDArray) -> NDArray[np.float64]:
    """(T, N) :func:`min_separation` of every step of a trace at once (the same values, bit for bit).

    ``robot``: (T+1, 2); ``obstacles``: (T+1, N, 2).
    """
    robot = np.asarray(robot, float)
    obstacles = np.asarray(obstacles, float)
    steps, n = len(robot) - 1, obstacles.shape[1]
    out = np.empty((max(steps, 0), n))
    # In chunks of steps, so that a long trace with many obstacles needs little memory.
    chunk = max(1, (1 << 18) // max(n, 1))
    for k0 in range(0, steps, chunk):
        k1 = min(steps, k0 + chunk)
        r0, r1 = robot[k0:k1], robot[k0 + 1 : k1 + 1]
        o0, o1 = obstacles[k0:k1], obstacles[k0 + 1 : k1 + 1]
        d0 = r0[:, None, :] - o0
        dd = (r1 - r0)[:, None, :] - (o1 - o0)
        out[k0:k1] = _closest_distance(d0, dd)
    return out


def step_contacts(
    robot0: NDArray,
    robot1: NDArray,
    obs0: NDArray,
    obs1: NDArray,
    robot_radius: float,
    obstacle_radii: NDArray,
    blocked: NDArray[np.bool_],
) -> tuple[NDArray[np.bool_], bool]:
    """Contacts during one step: (per-obstacle bool (N,), static map hit)."""
    sep = min_separation(robot0, robot1, obs0, obs1) if len(obs0) else np.empty(0)
    touching = sep < robot_radius + np.asarray(obstacle_radii, float)
    static = bool(segments_hit_static(robot0, robot1, robot_radius, blocked)[0])
    return touching, static


def trace_contacts(
    robot: NDArray, obstacles: NDArray, robot_radius: float, obstacle_radii: NDArray, blocked: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """(T, N+1) :func:`step_contacts` of every step at once: column ``i < N`` contact with obstacle
    ``i``, the last column with the static map."""
    robot = np.asarray(robot, float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, float)
    steps = len(robot) - 1
    n = obstacles.shape[1] if obstacles.ndim == 3 else 0
    now = np.zeros((max(steps, 0), n + 1), dtype=bool)
    if steps <= 0:
        return now
    if n:
        now[:, :n] = trace_min_separations(robot, obstacles) < robot_radius + np.asarray(obstacle_radii, float)
    now[:, n] = segments_hit_static(robot[:-1], robot[1:], robot_radius, blocked)
    return now


def count_collisions(
    robot: NDArray, obstacles: NDArray, robot_radius: float, obstacle_radii: NDArray, blocked: NDArray[np.bool_]
) -> tuple[int, NDArray[np.int64]]:
    """Audit a whole trace: (collision events, (T,) steps with any contact).

    ``robot``: (T+1, 2); ``obstacles``: (T+1, N, 2). An *event* is the onset
    of a contact with one obstacle (or with the static map): a contact during
    step k that was not there during step k-1.
    """
    now = trace_contacts(robot, obstacles, robot_radius, obstacle_radii, blocked)
    if len(now) == 0:
        return 0, np.empty(0, dtype=np.int64)
    events = int(now[0].sum()) + int(np.sum(now[1:] & ~now[:-1]))
    return events, np.flatnonzero(now.any(axis=1)).astype(np.int64)


def count_robot_contacts(paths: NDArray, radii: NDArray) -> tuple[int, NDArray[np.int64]]:
    """Audit a fleet: (contact onsets between two robots, (K,) onsets each robot took part in).

    ``paths``: (K, T+1, 2) every robot's centre at every instant (a robot
    that has arrived holds); ``radii``: (K,). Contact as for obstacles:
    distance strictly below the sum of radii at some instant of a step; an
    onset is a pair's contact during step k that was not there during step k-1.
    """
    paths = np.asarray(paths, dtype=float)
    radii = np.asarray(radii, dtype=float)
    k_robots = paths.shape[0]
    per = np.zeros(k_robots, dtype=np.int64)
    if k_robots < 2:
        return 0, per
    iu = np.triu_indices(k_robots, 1)
    reach = (radii[:, None] + radii[None, :])[iu]
    prev = np.zeros(len(iu[0]), dtype=bool)
    events = 0
    for k in range(paths.shape[1] - 1):
        p0, p1 = paths[:, k], paths[:, k + 1]
        d0 = (p0[:, None, :] - p0[None, :, :])[iu]
        dd = ((p1 - p0)[:, None, :] - (p1 - p0)[None, :, :])[iu]
        ll = np.sum(dd * dd, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.clip(np.where(ll > 0, -np.sum(d0 * dd, axis=1) / ll, 0.0), 0.0, 1.0)
        now = np.hypot(*(d0 + s[:, None] * dd).T) < reach
        onset = now & ~prev
        events += int(onset.sum())
        np.add.at(per, iu[0][onset], 1)
        np.add.at(per, iu[1][onset], 1)
        prev = now
    return events, per


def rect_trace_contacts(poses: NDArray, obstacles: NDArray, rect: Rectangle, obstacle_radii: NDArray,
                        blocked: NDArray[np.bool_], resolution: float = RECT_AUDIT_RESOLUTION) -> NDArray[np.bool_]:
    """(T, N+1) contacts of a rectangular robot (``poses`` (T+1, 3): centre and heading) during each step, as
    :func:`trace_contacts` (column ``N``: the static map); sampled as the module docstring says."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    obstacles = np.asarray(obstacles, dtype=float)
    radii = np.asarray(obstacle_radii, dtype=float)
    steps = len(poses) - 1
    n = obstacles.shape[1] if obstacles.ndim == 3 else 0
    now = np.zeros((max(steps, 0), n + 1), dtype=bool)
    if steps <= 0:
        return now
    p0, p1 = poses[:-1], poses[1:]
    rho = rect.bounding_radius
    robot_travel = np.hypot(*(p1[:, :2] - p0[:, :2]).T) + rho * np.abs(wrap(p1[:, 2] - p0[:, 2]))
    if n:
        near = trace_min_separations(poses[:, :2], obstacles) < rho + radii  # the circumscribed disc: exact
        for k, i in zip(*np.nonzero(near), strict=True):
            o0, o1 = obstacles[k, i], obstacles[k + 1, i]
            cuts = max(1, math.ceil((robot_travel[k] + math.dist(o0, o1)) / resolution))
            s = np.linspace(0.0, 1.0, cuts + 1)
            rp, _ = interpolate_poses(p0[k:k + 1], p1[k:k + 1], np.array([cuts]))
            op = o0 + s[:, None] * (o1 - o0)
            now[k, i] = bool(np.any(point_rect_distance(rect, op, rp) < radii[i]))
    maybe = np.flatnonzero(rect_motions_hit_static(rect, p0, p1, blocked))  # conservative: a superset
    if len(maybe):
        cuts = np.maximum(1, np.ceil(robot_travel[maybe] / resolution)).astype(np.int64)
        rp, owner = interpolate_poses(p0[maybe], p1[maybe], cuts)
        hit = rects_hit_static(rect, rp, blocked)
        now[maybe[np.unique(owner[hit])], n] = True
    return now


def count_rect_collisions(poses: NDArray, obstacles: NDArray, rect: Rectangle, obstacle_radii: NDArray,
                          blocked: NDArray[np.bool_]) -> tuple[int, NDArray[np.int64]]:
    """:func:`count_collisions` for a rectangular robot (``poses`` (T+1, 3)): events and steps with a contact."""
    now = rect_trace_contacts(poses, obstacles, rect, obstacle_radii, blocked)
    if len(now) == 0:
        return 0, np.empty(0, dtype=np.int64)
    events = int(now[0].sum()) + int(np.sum(now[1:] & ~now[:-1]))
    return events, np.flatnonzero(now.any(axis=1)).astype(np.int64)
