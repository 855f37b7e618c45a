"""Collision audit against ground truth, in continuous time.

Between steps the robot and every obstacle move on straight segments at
constant velocity, so their separation is linear in time and its minimum over
the step is exact. A contact is an overlap with positive depth (distance
strictly below the sum of radii); touching is not a collision.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static


def min_separation(robot0: NDArray, robot1: NDArray, obs0: NDArray, obs1: NDArray) -> NDArray[np.float64]:
    """(N,) minimum centre distance between the robot and each obstacle over one step.

    ``robot0``/``robot1``: (2,) robot centre at the step's start and end;
    ``obs0``/``obs1``: (N, 2) obstacle centres at the same instants.
    """
    d0 = np.asarray(robot0, float)[None, :] - np.asarray(obs0, float)
    dd = (np.asarray(robot1, float) - np.asarray(robot0, float))[None, :] - (
        np.asarray(obs1, float) - np.asarray(obs0, float)
    )
    ll = np.sum(dd * dd, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ll > 0, -np.sum(d0 * dd, axis=1) / ll, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.hypot(*(d0 + s[:, None] * dd).T)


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


def count_collisions(
    robot: NDArray, obstacles: NDArray, robot_radius: float, obstacle_radii: NDArray, blocked: NDArray[np.bool_]
) -> tuple[int, NDArray[np.int64]]:
    """Audit a whole trace: (collision events, (T,) steps with any contact).

    ``robot``: (T+1, 2); ``obstacles``: (T+1, N, 2). An *event* is the onset
    of a contact with one obstacle (or with the static map): a contact during
    step k that was not there during step k-1.
    """
    n = obstacles.shape[1]
    prev = np.zeros(n + 1, dtype=bool)
    events = 0
    bad_steps = []
    for k in range(len(robot) - 1):
        touch, static = step_contacts(
            robot[k], robot[k + 1], obstacles[k], obstacles[k + 1], robot_radius, obstacle_radii, blocked
        )
        now = np.append(touch, static)
        events += int(np.sum(now & ~prev))
        if now.any():
            bad_steps.append(k)
        prev = now
    return events, np.asarray(bad_steps, dtype=np.int64)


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
