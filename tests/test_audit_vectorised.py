"""The vectorised audit (:mod:`ompl_checkreset.audit`) against a straightforward loop over steps.

The reference below is the audit as it was before issue 20 (one step at a
time); the vectorised one must give the same separations bit for bit and the
same events and contact steps.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.audit import count_collisions, min_separation, trace_contacts, trace_min_separations
from ompl_checkreset.geometry import segments_hit_static

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


def reference_min_separation(robot0, robot1, obs0, obs1):
    d0 = np.asarray(robot0, float)[None, :] - np.asarray(obs0, float)
    dd = (np.asarray(robot1, float) - np.asarray(robot0, float))[None, :] - (
        np.asarray(obs1, float) - np.asarray(obs0, float)
    )
    ll = np.sum(dd * dd, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ll > 0, -np.sum(d0 * dd, axis=1) / ll, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.hypot(*(d0 + s[:, None] * dd).T)


def reference_count_collisions(robot, obstacles, robot_radius, obstacle_radii, blocked):
    n = obstacles.shape[1]
    prev = np.zeros(n + 1, dtype=bool)
    events = 0
    bad_steps = []
    for k in range(len(robot) - 1):
        sep = reference_min_separation(robot[k], robot[k + 1], obstacles[k], obstacles[k + 1]) if n else np.empty(0)
        touch = sep < robot_radius + np.asarray(obstacle_radii, float)
        static = bool(segments_hit_static(robot[k], robot[k + 1], robot_radius, blocked)[0])
        now = np.append(touch, static)
        events += int(np.sum(now & ~prev))
        if now.any():
            bad_steps.append(k)
        prev = now
    return events, np.asarray(bad_steps, dtype=np.int64)


def random_trace(rng: np.random.Generator):
    """A trace on a small map: random walks of the robot and of obstacles near it, with
    holds (zero relative motion), shared moves and exact repeats, and a few blocked cells."""
    t = int(rng.integers(0, 40))
    n = int(rng.integers(0, 7))
    w, h = int(rng.integers(4, 15)), int(rng.integers(4, 15))
    blocked = rng.random((h, w)) < rng.choice([0.0, 0.05, 0.2])
    step = rng.choice([0.25, 0.5, 1.0])
    robot = np.cumsum(rng.uniform(-step, step, (t + 1, 2)), axis=0) + [w / 2, h / 2]
    hold = rng.random(t + 1) < 0.2
    for k in np.flatnonzero(hold[1:]) + 1:
        robot[k] = robot[k - 1]
    obstacles = robot[:, None, :] + rng.uniform(-2.0, 2.0, (1, n, 2)) + np.cumsum(
        rng.uniform(-step, step, (t + 1, n, 2)), axis=0)
    same = rng.random((t + 1, n)) < 0.2  # moves with the robot: no relative motion
    for k in range(1, t + 1):
        for i in np.flatnonzero(same[k]):
            obstacles[k, i] = obstacles[k - 1, i] + (robot[k] - robot[k - 1])
    if rng.random() < 0.3:
        obstacles = np.round(obstacles * 2) / 2  # exact touches and coincident centres
        robot = np.round(robot * 2) / 2
    robot_radius = float(rng.choice([0.0, 0.25, 0.5]))
    radii = rng.choice([0.0, 0.3, 0.5, 1.0], n)
    return robot, obstacles.reshape(t + 1, n, 2), robot_radius, radii, blocked


@settings(max_examples=300, deadline=None)
@given(SEEDS)
def test_vectorised_audit_matches_the_step_loop(seed):
    robot, obstacles, rr, radii, blocked = random_trace(np.random.default_rng(seed))
    want_events, want_steps = reference_count_collisions(robot, obstacles, rr, radii, blocked)
    events, steps = count_collisions(robot, obstacles, rr, radii, blocked)
    assert events == want_events
    assert steps.dtype == np.int64 and np.array_equal(steps, want_steps)
    sep = trace_min_separations(robot, obstacles)
    assert sep.shape == (len(robot) - 1, obstacles.shape[1])
    for k in range(len(robot) - 1):
        ref = reference_min_separation(robot[k], robot[k + 1], obstacles[k], obstacles[k + 1])
        assert np.array_equal(sep[k], ref)  # bit for bit
        assert np.array_equal(min_separation(robot[k], robot[k + 1], obstacles[k], obstacles[k + 1]), ref)


def test_trace_contacts_columns_and_empty_traces():
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[5, 5] = True
    robot = np.array([[1.0, 1.0], [2.0, 1.0], [5.5, 4.7], [5.5, 4.7]])
    obstacles = np.array([[[3.0, 1.0]], [[2.5, 1.0]], [[9.0, 9.0]], [[9.0, 9.0]]])
    now = trace_contacts(robot, obstacles, 0.5, np.array([0.5]), blocked)
    # Steps 0 and 1: the obstacle is 0.5 apart at instant 1; steps 1 and 2: the robot ends 0.3 below
    # the blocked cell (one onset each).
    assert now.tolist() == [[True, False], [True, True], [False, True]]
    events, steps = count_collisions(robot, obstacles, 0.5, np.array([0.5]), blocked)
    assert events == 2 and steps.tolist() == [0, 1, 2]
    # One instant: no step; no obstacles: the static column only.
    e, s = count_collisions(robot[:1], obstacles[:1], 0.5, np.array([0.5]), blocked)
    assert e == 0 and s.dtype == np.int64 and len(s) == 0
    e, s = count_collisions(robot, np.empty((4, 0, 2)), 0.5, np.empty(0), blocked)
    assert e == 1 and s.tolist() == [1, 2]
