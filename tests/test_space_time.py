"""Space-time planning (issue 7): time-aware validity, the OMPL space-time bridge, the loop's modes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.geometry import static_raster
from ompl_checkreset.path import time_parameterize
from ompl_checkreset.planning import PlannerConfig, PlanStatus
from ompl_checkreset.planning_spacetime import SpaceTimeProblem, solve_space_time
from validity.footprints import Footprints
from validity.spacetime import TimedValidity


def covered_brute(fp: Footprints, p: np.ndarray, t: float) -> bool:
    """Independent footprint test: disc or square of radius base + speed * (t - seen)."""
    r = fp.base_radius + fp.speeds * np.maximum(0.0, t - fp.seen_at)
    d = p[None, :] - fp.centers
    if fp.shape == "disc":
        return bool(np.any(np.hypot(d[:, 0], d[:, 1]) <= r))
    return bool(np.any(np.max(np.abs(d), axis=1) <= r))


def sample_clear(fp: Footprints, p0, t0, p1, t1, step: float = 0.02) -> bool:
    n = max(2, int(math.ceil(math.dist(p0, p1) / step)) + 1, int(math.ceil((t1 - t0) / step)) + 1)
    for f in np.linspace(0.0, 1.0, n):
        if covered_brute(fp, np.asarray(p0) + f * (np.asarray(p1) - np.asarray(p0)), t0 + f * (t1 - t0)):
            return False
    return True


coord = st.floats(0.0, 40.0)


@settings(max_examples=150, deadline=None)
@given(
    centers=st.lists(st.tuples(coord, coord), min_size=1, max_size=5),
    shape=st.sampled_from(["disc", "square"]),
    p0=st.tuples(coord, coord), p1=st.tuples(coord, coord),
    t0=st.floats(0.0, 10.0), dur=st.floats(0.05, 40.0),
)
def test_a_valid_motion_is_clear_of_every_footprint_at_every_instant(centers, shape, p0, p1, t0, dur):
    fp = Footprints(centers=np.array(centers), seen_at=np.zeros(len(centers)), speeds=0.5, base_radius=1.0,
                    shape=shape)
    v = TimedValidity(fp, np.zeros((80, 80), dtype=bool), 2, max_speed=1.0)
    ok = v.motion_valid(*p0, t0, *p1, t0 + dur)
    if math.dist(p0, p1) > dur * (1 + 1e-9):
        assert not ok  # faster than the robot
    elif ok:
        assert sample_clear(fp, p0, t0, p1, t0 + dur)


def test_motions_backward_in_time_or_too_fast_are_invalid():
    fp = Footprints(centers=np.zeros((0, 2)), seen_at=np.zeros(0), speeds=0.5, base_radius=1.0, shape="disc")
    v = TimedValidity(fp, np.zeros((20, 20), dtype=bool), 2, max_speed=1.0)
    assert v.motion_valid(1, 1, 0, 4, 5, 5)  # 5 cells in 5 time units
    assert not v.motion_valid(1, 1, 0, 4, 5, 4.9)
    assert not v.motion_valid(1, 1, 5, 1, 1, 5)  # no time passes
    assert not v.motion_valid(1, 1, 5, 2, 1, 4)  # backward


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_space_time_plans_are_timed_within_the_speed_bound_and_clear(seed):
    rng = np.random.default_rng(seed)
    fp = Footprints(centers=rng.uniform(5, 55, (12, 2)), seen_at=np.zeros(12), speeds=0.5, base_radius=1.0,
                    shape="disc")
    blocked = np.zeros((60, 60), dtype=bool)
    blocked[20:40, 28:31] = True
    v = TimedValidity(fp, static_raster(blocked, 0.5, 2, 0.125), 2, max_speed=1.0)
    problem = SpaceTimeProblem(v, (0.5, 0.5), (59.5, 59.5), np.array([1.0, 1.0]), 3.0, np.array([58.0, 58.0]),
                               0.5, horizon=60.0)
    plan = solve_space_time(problem, PlannerConfig("RRT", max_iterations=3000), seed)
    assert plan.status in (PlanStatus.EXACT, PlanStatus.APPROXIMATE)
    assert np.array_equal(plan.path[0], [1.0, 1.0]) and plan.times[0] == 3.0
    assert np.all(np.diff(plan.times) > 0)
    speed = np.hypot(*np.diff(plan.path, axis=0).T) / np.diff(plan.times)
    assert np.all(speed <= 1.0 + 1e-9)
    assert plan.times[-1] <= 3.0 + 60.0 + 1e-9
    for i in range(len(plan.path) - 1):
        assert sample_clear(fp, plan.path[i], plan.times[i], plan.path[i + 1], plan.times[i + 1])


def test_time_parameterize_keeps_slow_segments_and_waits():
    path = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    knots, times = time_parameterize(path, 1.0, 1.0, 0.0)
    assert times.tolist() == [0.0, 3.0, 7.0]  # the zero-length segment dropped
    knots, times = time_parameterize(path, 1.0, 1.0, 0.0, min_durations=[5.2, 2.0, 1.0])
    assert times.tolist() == [0.0, 6.0, 8.0, 12.0]  # slower, a 2-step wait, then full speed
    assert len(knots) == 4


@pytest.mark.parametrize("seed", range(3))
def test_space_time_mode_episode_is_collision_free(seed):
    sc = ocr.preset("dense", seed=seed)
    r = ocr.run_episode(sc, PlannerConfig("RRT", max_iterations=1000),
                        policy_config=ocr.CheckResetConfig(planning="space-time"))
    assert r.reached_goal and r.collisions == 0
    assert audit_trace(r.trace).clean
    steps = np.hypot(*np.diff(r.trace.robot, axis=0).T)
    assert np.all(steps <= sc.robot_speed * sc.dt + 1e-9)


# The safety test: zero collisions on 50 seeds of `paper` and `dense` in both modes. The (x, y)
# mode runs the default planner (RRTConnect, 5000 iterations); the space-time mode runs RRT with 1000
# iterations instead of 5000 to keep the suite short (about 2 minutes for all 200 episodes on 2 cores;
# fewer iterations make shorter plans and more checks, not fewer safety checks: every executed step is
# still scanned exactly against the footprints).
MODES = {"xy": PlannerConfig(), "space-time": PlannerConfig("RRT", max_iterations=1000)}


@pytest.mark.parametrize("seed", range(50))
@pytest.mark.parametrize("mode", list(MODES))
@pytest.mark.parametrize("preset", ["paper", "dense"])
def test_fifty_seeds_of_paper_and_dense_are_collision_free_in_both_modes(preset, mode, seed):
    sc = ocr.preset(preset, seed=seed)
    r = ocr.run_episode(sc, MODES[mode], policy_config=ocr.CheckResetConfig(planning=mode))
    assert r.reached_goal and r.collisions == 0
    report = audit_trace(r.trace)
    assert report.clean, report


@pytest.mark.parametrize("seed", range(4))
def test_waiting_or_slowing_down_never_avoids_a_check_with_worst_case_footprints(seed):
    # Footprints only grow, so a later arrival is never clear where an earlier one was not
    # (docs/concepts.md): the variable-speed options are evaluated and never chosen.
    r = ocr.run_episode(ocr.preset("dense", seed=seed), "RRTConnect",
                        policy_config=ocr.CheckResetConfig(variable_speed=True, check_cost=1e6))
    assert r.waits == 0 and r.slowdowns == 0
    assert r.reached_goal and r.collisions == 0
    plain = ocr.run_episode(ocr.preset("dense", seed=seed), "RRTConnect")
    assert r.checks == plain.checks and r.path_length == plain.path_length


def test_planning_mode_is_validated():
    with pytest.raises(ocr.ConfigError, match="planning"):
        ocr.CheckResetConfig(planning="xyt")
    with pytest.raises(ocr.ConfigError, match="check_cost"):
        ocr.CheckResetConfig(check_cost=-1)
