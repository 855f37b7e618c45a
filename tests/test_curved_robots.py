"""Check and reset for a car (Dubins) and a Reeds-Shepp car (policies/curved.py; issue 19, first part).

Episodes are audited independently (tests/independent_audit.py) and every step of them is checked
against the robot's model (kinematics.violations on the trace's positions and headings); the same seed
gives the same trace; the heading survives a trace file; what is not built is refused in one line.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from assertions import config_error
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.kinematics import RobotModel, arc_end, violations
from ompl_checkreset.policies import CheckResetConfig
from ompl_checkreset.trace import Trace


def _world(kind: str, seed: int, **kw):
    return ocr.preset("dense", name=f"{kind}-world", width=60, height=60, goal=(55.0, 50.0), start=(5.0, 5.0),
                      obstacle_count=12, obstacle_speed=0.3, robot_model=kind, turning_radius=4.0,
                      max_turn_rate=0.4, start_heading=math.pi / 2, seed=seed, max_steps=600, **kw)


def _poses(trace: Trace) -> np.ndarray:
    return np.column_stack([trace.robot, trace.robot_heading])


@pytest.mark.parametrize("kind", ["car", "reeds-shepp", "diff-drive"])
@pytest.mark.parametrize("seed", [0, 1])
def test_curved_robots_arrive_safely_within_their_model(kind, seed):
    sc = _world(kind, seed)
    res = ocr.run_episode(sc)
    tr = res.trace
    assert res.outcome.name == "REACHED"
    assert audit_trace(tr).clean, audit_trace(tr).describe()
    assert tr.robot_heading is not None and tr.robot_heading.shape == (len(tr.time),)
    assert tr.robot_heading[0] == pytest.approx(math.pi / 2)
    assert violations(sc.motion_model, _poses(tr), sc.dt) == []
    # It planned with the robot's own default planner (single-tree RRT for curves; GridSearch's (x, y)
    # paths for the differential drive, which turns in place).
    assert res.planner == ("GridSearch" if kind == "diff-drive" else "RRT")


def test_a_car_is_deterministic_by_seed_and_its_heading_survives_a_trace_file(tmp_path):
    sc = _world("car", 2)
    a, b = ocr.run_episode(sc), ocr.run_episode(sc)
    assert a.trace.equals(b.trace)
    path = tmp_path / "car.npz"
    a.trace.save(path)
    back = Trace.load(path)
    assert back.equals(a.trace) and np.array_equal(back.robot_heading, a.trace.robot_heading)


def test_a_disc_trace_has_no_heading_and_loads_as_before(tmp_path):
    res = ocr.run_episode(ocr.preset("dense", seed=0, max_steps=30))
    assert res.trace.robot_heading is None
    path = tmp_path / "disc.npz"
    res.trace.save(path)
    assert Trace.load(path).robot_heading is None


@pytest.mark.slow  # crowded episodes (a few seconds each)
def test_a_car_never_moves_sideways_even_without_a_plan():
    # A car that is stopped in a crowded world takes fallback steps: each is still a car's motion. The
    # first seed whose episode takes any is the case; every episode run must respect the model.
    fell_back = 0
    for seed in range(8):
        sc = ocr.preset("dense", seed=seed, robot_model="car", turning_radius=5.0, max_steps=300)
        res = ocr.run_episode(sc)
        assert violations(sc.motion_model, _poses(res.trace), sc.dt) == [], seed
        assert np.all(np.abs(res.trace.robot_heading) <= math.pi), seed  # wrapped, after fallback arcs too
        fell_back += res.fallback_steps
        if fell_back:
            break
    assert fell_back > 0


@settings(max_examples=60, deadline=None)
@given(h=st.floats(-math.pi, math.pi), length=st.floats(-1.0, 1.0), turn=st.sampled_from([-1, 0, 1]),
       radius=st.floats(1.0, 10.0))
def test_the_fallback_arcs_are_motions_of_the_model(h, length, turn, radius):
    x1, y1, h1 = arc_end(3.0, 4.0, h, length, turn / radius)
    poses = np.array([(3.0, 4.0, h), (x1, y1, h1)])
    assert math.dist((3.0, 4.0), (x1, y1)) <= abs(length) + 1e-9
    assert violations(RobotModel("reeds-shepp", turning_radius=radius), poses, 1.0) == []
    if length >= 0:
        assert violations(RobotModel("car", turning_radius=radius), poses, 1.0) == []


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"robot_model": "tank"}, "robot"),
    ({"robot_model": "diff-drive", "max_turn_rate": 0.0}, "max_turn_rate"),
    ({"robot_model": "car", "turning_radius": -1.0}, "turning_radius"),
    ({"robot_model": "car", "start_heading": math.nan}, "start_heading"),
    ({"robot_model": "car", "robots": [((1.0, 1.0), (90.0, 90.0)), ((1.0, 90.0), (90.0, 1.0))]}, "robot_model"),
])
def test_bad_robot_models_are_refused_naming_the_field(kwargs, field):
    config_error(field, ocr.preset, "dense", **kwargs)


def test_what_a_car_cannot_run_is_refused():
    sc = _world("car", 0)
    config_error("planner", ocr.run_episode, sc, "RRTConnect")  # bidirectional: checks curves backwards
    config_error("planning", ocr.run_episode, sc, policy_config=CheckResetConfig(planning="space-time"))
    config_error("policy", ocr.run_episode, sc, policy="plan-once")


def test_a_recording_draws_the_heading(tmp_path):
    from rerun.chunk import RrdReader

    res = ocr.run_episode(_world("car", 0).replace(max_steps=30))
    path = tmp_path / "car.rrd"
    ocr.write_rrd(res, str(path))
    rows = {c.entity_path: c.num_rows for c in RrdReader(str(path)).stream() if not c.is_static}
    assert rows.get("/world/robot/heading", 0) == res.trace.steps + 1, sorted(rows)



@pytest.mark.parametrize("heading", [3.82, -3.5, 7.0])
def test_a_start_heading_beyond_pi_is_planned_from(heading):
    # OMPL's curve spaces bound a heading to [-pi, pi] and fail at once from a start outside it: a robot
    # whose fallback steps had turned it past pi stalled so in the maze (no plan ever again).
    from ompl_checkreset.planning import PlannerConfig, PlanStatus
    from ompl_checkreset.planning_se2 import SE2Problem, solve_se2

    problem = SE2Problem(np.zeros((80, 80), dtype=bool), 2, (0.5, 0.5), (39.5, 39.5), (10.0, 10.0, heading),
                         (30.0, 30.0), 1.0)
    res = solve_se2(problem, RobotModel("reeds-shepp", turning_radius=3.0), PlannerConfig("RRT"), 7, ds=1.0)
    assert res.status is PlanStatus.EXACT
    assert res.poses[0, 2] == pytest.approx(float(np.angle(np.exp(1j * heading))))
