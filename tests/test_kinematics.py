"""Robot models with a turning radius (ompl_checkreset/kinematics.py, planning_se2.py; issue 19's groundwork).

- Sampled Dubins and Reeds-Shepp curves: samples at most ds apart along the curve, the curve densely
  interpolated lies within ds / 2 of a sample (so disc tests inflated by ds / 2 cover the swept disc),
  and the samples respect their model (heading change per step at most distance / R, motion along the
  heading, forward only for the car), cusps included.
- The constraint test itself catches what breaks each model (it is what the later loop tests rely on).
- The SE2 bridge plans curves around walls, deterministically by seed, and refuses the planners that
  check curves in the other direction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.kinematics import RobotModel, arc_lengths, sample_curve, swept_margin, violations, wrap
from ompl_checkreset.planning import PlannerConfig, PlanStatus
from ompl_checkreset.planning_se2 import SE2_PLANNERS, SE2Problem, check_se2_planner, solve_se2

coord = st.floats(-20, 20, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)
pose = st.tuples(coord, coord, angle)


def _space(kind: str, radius: float):
    return RobotModel(kind, turning_radius=radius).state_space()


def _dense(space, a, b, n: int = 2000) -> np.ndarray:
    sa, sb, m = space.allocState(), space.allocState(), space.allocState()
    for s, p in ((sa, a), (sb, b)):
        s.setXY(*p[:2])
        s.setYaw(p[2])
    out = []
    for i in range(n + 1):
        space.interpolate(sa, sb, i / n, m)
        out.append((m.getX(), m.getY(), m.getYaw()))
    return np.array(out)


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["car", "reeds-shepp"]), a=pose, b=pose, radius=st.floats(1.0, 8.0),
       ds=st.floats(0.1, 1.0))
def test_sampled_curves_cover_the_curve_and_respect_the_model(kind, a, b, radius, ds):
    space = _space(kind, radius)
    samples = sample_curve(space, a, b, ds)
    assert np.allclose(samples[0], a) and np.allclose(samples[-1], b)
    # Chords are never longer than the arc between samples (at most ds).
    chords = np.hypot(*np.diff(samples[:, :2], axis=0).T)
    assert chords.max(initial=0.0) <= ds + 1e-9
    # Every point of the curve (densely interpolated) is within ds / 2 of a sample.
    dense = _dense(space, a, b)
    gaps = np.min(np.hypot(dense[:, None, 0] - samples[None, :, 0], dense[:, None, 1] - samples[None, :, 1]), axis=1)
    assert gaps.max() <= swept_margin(ds) + 1e-6
    # The samples are a motion the model allows, step by step.
    assert violations(RobotModel(kind, turning_radius=radius), samples, 1.0) == []


def test_a_curve_that_reverses_breaks_the_car_but_not_reeds_shepp():
    # Straight back: Reeds-Shepp reverses, a car cannot.
    a, b = (10.0, 10.0, 0.0), (6.0, 10.0, 0.0)
    rs = sample_curve(_space("reeds-shepp", 3.0), a, b, 0.25)
    assert rs[:, 0].max() <= 10.0 + 1e-9  # it only went backwards
    assert violations(RobotModel("reeds-shepp", turning_radius=3.0), rs, 1.0) == []
    assert violations(RobotModel("car", turning_radius=3.0), rs, 1.0) != []


def test_cusps_are_samples_of_their_own():
    # A three-point turn: forward, reverse, forward. Without the cusp samples the polyline would cut
    # the turn short (checked: the farthest point of the dense curve is a sample).
    a, b = (10.0, 10.0, 0.0), (10.0, 10.0, math.pi)
    space = _space("reeds-shepp", 2.0)
    samples = sample_curve(space, a, b, 0.5)
    dense = _dense(space, a, b)
    far = dense[np.argmax(np.hypot(dense[:, 0] - 10, dense[:, 1] - 10))]
    assert np.min(np.hypot(samples[:, 0] - far[0], samples[:, 1] - far[1])) <= 0.25 + 1e-6
    assert violations(RobotModel("reeds-shepp", turning_radius=2.0), samples, 1.0) == []


@pytest.mark.parametrize(("kind", "poses", "what"), [
    ("car", [(0, 0, 0), (0, 1, 0)], "off its heading"),                      # sideways
    ("car", [(0, 0, 0), (-1, 0, 0)], "off its heading"),                     # backwards
    ("car", [(0, 0, 0), (1, 0, 1.0)], "turned"),                              # 1 rad over 1 cell, R = 5
    ("car", [(0, 0, 0), (0, 0, 0.5)], "turned"),                              # in place
    ("reeds-shepp", [(0, 0, 0), (0, 1, 0)], "off its heading"),
    ("diff-drive", [(0, 0, 0), (0, 0, 2.0)], "turned"),                       # faster than 1 rad / step
    ("diff-drive", [(0, 0, 0), (-1, 0, 0)], "off its heading"),               # no reverse
])
def test_the_constraint_test_catches_what_breaks_each_model(kind, poses, what):
    bad = violations(RobotModel(kind, turning_radius=5.0, max_turn_rate=1.0), np.array(poses, float), 1.0)
    assert len(bad) == 1 and what in bad[0][1], bad


@pytest.mark.parametrize(("kind", "poses"), [
    ("car", [(0, 0, 0), (1, 0, 0), (2, 0, 0)]),
    ("car", [(0, 0, 0)] + [(5 * math.sin(i / 5), 5 - 5 * math.cos(i / 5), i / 5) for i in range(1, 20)]),
    ("reeds-shepp", [(0, 0, 0), (-1, 0, 0)]),
    ("diff-drive", [(0, 0, 0), (0, 0, 0.9), (0.62, 0.78, 0.9)]),              # turn in place, then drive
    ("disc", [(0, 0, 0), (0, 1, 3.0)]),
])
def test_the_constraint_test_accepts_what_each_model_may_do(kind, poses):
    assert violations(RobotModel(kind, turning_radius=5.0, max_turn_rate=1.0), np.array(poses, float), 1.0) == []


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"kind": "tank"}, "robot"), ({"turning_radius": 0.0}, "turning_radius"),
    ({"turning_radius": math.inf}, "turning_radius"), ({"max_turn_rate": -1.0}, "max_turn_rate"),
    ({"turning_radius": True}, "turning_radius"),
])
def test_bad_robot_models_name_their_field(kwargs, field):
    with pytest.raises(ConfigError) as e:
        RobotModel(**kwargs)
    assert e.value.field == field


def _walls_problem(start=(5.0, 5.0, 0.0)) -> SE2Problem:
    k = 2
    blocked = np.zeros((120, 120), dtype=bool)
    blocked[40:44, 0:90] = True    # a wall at y 20 to 22, open to the right of x 45
    blocked[80:84, 30:120] = True  # a wall at y 40 to 42, open to the left of x 15
    return SE2Problem(blocked, k, (0.5, 0.5), (59.5, 59.5), start, (55.0, 55.0), 0.5)


@pytest.mark.parametrize("kind", ["car", "reeds-shepp"])
def test_the_se2_bridge_plans_curves_around_walls_deterministically(kind):
    pr = _walls_problem()
    model = RobotModel(kind, turning_radius=4.0)
    a = solve_se2(pr, model, PlannerConfig("RRT"), seed=7)
    b = solve_se2(pr, model, PlannerConfig("RRT"), seed=7)
    assert a.status is PlanStatus.EXACT
    assert np.array_equal(a.poses, b.poses)
    poses = a.poses
    assert np.allclose(poses[0], pr.start)
    assert math.dist(poses[-1][:2], pr.goal) <= pr.goal_tolerance + 1e-9
    # Every sample in a free sub-cell, inside the bounds, the samples close together along the path.
    k = pr.cells_per_unit
    assert not pr.blocked[(poses[:, 1] * k).astype(int), (poses[:, 0] * k).astype(int)].any()
    assert poses[:, :2].min() >= 0.5 - 1e-9 and poses[:, :2].max() <= 59.5 + 1e-9
    assert np.diff(arc_lengths(poses)).max() <= 0.25 + 1e-9
    assert violations(model, poses, 1.0) == []
    # The walls force it round: it is far longer than the straight line.
    assert arc_lengths(poses)[-1] > 1.5 * math.dist(pr.start[:2], pr.goal)


def test_a_goal_heading_is_met_within_its_tolerance():
    pr = _walls_problem()
    pr = SE2Problem(pr.blocked, pr.cells_per_unit, pr.lower, pr.upper, pr.start, pr.goal, 0.5,
                    goal_heading=math.pi / 2, heading_tolerance=0.2)
    res = solve_se2(pr, RobotModel("car", turning_radius=4.0), PlannerConfig("RRT"), seed=3)
    assert res.status is PlanStatus.EXACT
    assert abs(wrap(res.poses[-1, 2] - math.pi / 2)) <= 0.2 + 1e-9


def test_a_blocked_start_is_reported():
    res = solve_se2(_walls_problem(start=(30.0, 21.0, 0.0)), RobotModel("car"), PlannerConfig("RRT"), seed=1)
    assert res.status is PlanStatus.INVALID_START and len(res.poses) == 0


@pytest.mark.parametrize("name", ["RRTConnect", "BKPIECE1", "PRM", "GridSearch"])
def test_planners_that_check_curves_the_other_way_are_refused(name):
    with pytest.raises(ConfigError) as e:
        check_se2_planner(name)
    assert e.value.field == "planner" and "RRT" in str(e.value)
    assert name not in SE2_PLANNERS


def test_a_start_the_raster_margin_closes_can_still_be_left_with_an_exact_test():
    # The sub-cell the robot stands in is blocked in the raster (its margin), not in truth: with the exact
    # test near the start the plan leaves it; without, the start is refused.
    pr = _walls_problem(start=(5.0, 5.0, 0.0))
    blocked = pr.blocked.copy()
    blocked[9:11, 9:11] = True  # the start's sub-cells (k = 2)
    closed = SE2Problem(blocked, pr.cells_per_unit, pr.lower, pr.upper, pr.start, pr.goal, pr.goal_tolerance)
    assert solve_se2(closed, RobotModel("car", turning_radius=4.0), PlannerConfig("RRT"), seed=2).status \
        is PlanStatus.INVALID_START
    opened = SE2Problem(blocked, pr.cells_per_unit, pr.lower, pr.upper, pr.start, pr.goal, pr.goal_tolerance,
                        exact_free=lambda x, y: True)
    res = solve_se2(opened, RobotModel("car", turning_radius=4.0), PlannerConfig("RRT"), seed=2)
    assert res.status is PlanStatus.EXACT
    # Only the start's own surroundings are decided by the exact test: every sample farther out is free
    # in the raster.
    k = pr.cells_per_unit
    far = np.hypot(res.poses[:, 0] - 5.0, res.poses[:, 1] - 5.0) > 1.0
    assert not blocked[(res.poses[far, 1] * k).astype(int), (res.poses[far, 0] * k).astype(int)].any()
