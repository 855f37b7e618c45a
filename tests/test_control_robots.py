"""The differential drive's ompl.control planning (planning_control.py, planners/sst.py) and the goal heading.

Each control plan is re-integrated and checked against the unicycle model (kinematics.violations), the raster
and its goal; the unicycle's closed form is checked against a fine numerical integration; a solve and an
episode are pure functions of their seed; episodes are audited independently (tests/independent_audit.py);
what is not built is refused in one line naming the field.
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
from ompl_checkreset.cli import main
from ompl_checkreset.kinematics import RobotModel, violations, wrap
from ompl_checkreset.planning import PLANNERS, PlannerConfig, PlanStatus, control_planners
from ompl_checkreset.planning_control import MAX_CONTROL_STEPS, ControlProblem, integrate, solve_control, unicycle

K = 2  # sub-cells per cell of the test rasters
W = 0.5  # rad per time unit: the test robot's turn-rate bound


def _problem(seed_goal: tuple[float, float] = (26.0, 15.0), heading: float | None = None) -> ControlProblem:
    """A 30 x 30 world with a wall in the middle (x in [12, 16), y in [5, 25)) to go around."""
    blocked = np.zeros((30 * K, 30 * K), dtype=bool)
    blocked[5 * K:25 * K, 12 * K:16 * K] = True
    return ControlProblem(blocked, K, (0.5, 0.5), (29.5, 29.5), (4.0, 15.0, 0.0), seed_goal, v_max=1.0,
                          max_turn_rate=W, dt=1.0, goal_tolerance=1.0, goal_heading=heading,
                          heading_tolerance=0.3)


def _free(problem: ControlProblem, xy: np.ndarray) -> bool:
    c = np.floor(xy * K).astype(int)
    return not problem.blocked[c[1], c[0]]


@settings(max_examples=80, deadline=None)
@given(h=st.floats(-math.pi, math.pi), v=st.floats(0.0, 1.0),
       w=st.floats(-W, W) | st.floats(-1e-9, 1e-9), dt=st.floats(0.1, 2.0))  # tiny turn rates: cancellation
def test_the_propagator_is_the_unicycle_exactly(h, v, w, dt):
    # Against a fine midpoint integration of x' = v cos h, y' = v sin h, h' = w.
    x, y, hh = 1.0, 2.0, h
    n = 2000
    for _ in range(n):
        hm = hh + 0.5 * w * dt / n
        x += v * math.cos(hm) * dt / n
        y += v * math.sin(hm) * dt / n
        hh += w * dt / n
    ex, ey, eh = unicycle(1.0, 2.0, h, v, w, dt)
    assert math.dist((x, y), (ex, ey)) <= 1e-6 * max(1.0, v * dt)
    assert eh == pytest.approx(h + w * dt)
    # One step of it is a motion of the diff-drive model (its chord leaves at half the turn).
    assert violations(RobotModel("diff-drive", max_turn_rate=W), np.array([(1.0, 2.0, h), (ex, ey, eh)]), dt) == []


@pytest.mark.parametrize("name", ["SST", "control_RRT", "control_KPIECE1", "EST"])
def test_each_control_plan_is_a_valid_unicycle_motion_to_the_goal(name):
    problem = _problem()
    solved = 0
    for seed in (1, 2, 3):
        res = solve_control(problem, PlannerConfig(name), seed)
        if res.status is not PlanStatus.EXACT:
            assert len(res.poses) == 0
            continue
        solved += 1
        p, u = res.poses, res.controls
        assert tuple(p[0]) == problem.start
        assert len(u) == len(p) - 1
        assert np.all((u[:, 0] >= 0) & (u[:, 0] <= problem.v_max + 1e-12))
        assert np.all(np.abs(u[:, 1]) <= problem.max_turn_rate + 1e-12)
        np.testing.assert_allclose(p, integrate(problem.start, u, problem.dt))
        assert violations(RobotModel("diff-drive", max_turn_rate=W), p, problem.dt) == []
        assert all(_free(problem, q[:2]) for q in p)
        assert math.dist(p[-1, :2], problem.goal) <= problem.goal_tolerance + 1e-9
    # EST is the weakest of them on this problem; the others solve it on every seed.
    assert solved >= (1 if name == "EST" else 3), name


def test_a_control_plan_keeps_the_goal_heading():
    problem = _problem(heading=-math.pi / 2)
    res = solve_control(problem, PlannerConfig("SST"), 4)
    assert res.status is PlanStatus.EXACT
    assert abs(float(wrap(res.poses[-1, 2] + math.pi / 2))) <= 0.3 + 1e-9


def test_a_control_solve_is_a_pure_function_of_its_seed():
    problem = _problem()
    for name in ("SST", "control_RRT"):
        a, b = (solve_control(problem, PlannerConfig(name), 7) for _ in range(2))
        assert a.status is b.status is PlanStatus.EXACT
        assert np.array_equal(a.poses, b.poses) and np.array_equal(a.controls, b.controls)
        c = solve_control(problem, PlannerConfig(name), 8)
        assert not (len(c.poses) == len(a.poses) and np.array_equal(c.poses, a.poses))


def test_the_registry_tells_control_from_geometric_planners():
    assert set(control_planners()) == {"SST", "control_RRT", "control_KPIECE1", "EST"}
    assert all(PLANNERS[n].kind == "geometric" for n in ("RRTConnect", "RRT", "KPIECE1", "GridSearch"))
    assert MAX_CONTROL_STEPS >= 1


def test_the_planners_listing_shows_each_kind(capsys):
    assert main(["planners"]) == 0
    lines = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines() if line.strip()}
    assert lines["SST"][1] == "control" and lines["control_RRT"][1] == "control"
    assert lines["RRT"][1] == "geometric" and lines["GridSearch"][1] == "geometric"


def _world(kind: str, seed: int, **kw):
    return ocr.preset("dense", name=f"{kind}-world", width=40, height=40, goal=(30.0, 30.0), start=(5.0, 5.0),
                      obstacle_count=6, obstacle_speed=0.3, robot_model=kind, turning_radius=4.0,
                      max_turn_rate=0.4, start_heading=math.pi / 2, seed=seed, max_steps=400, **kw)


def _poses(trace) -> np.ndarray:
    return np.column_stack([trace.robot, trace.robot_heading])


@pytest.mark.slow  # a control-planned episode: tens of seconds on a loaded machine
def test_an_sst_episode_is_safe_within_the_model_and_deterministic():
    sc = _world("diff-drive", 0)
    a, b = ocr.run_episode(sc, "SST"), ocr.run_episode(sc, "SST")
    assert a.planner == "SST" and a.outcome.name == "REACHED"
    assert audit_trace(a.trace).clean, audit_trace(a.trace).describe()
    assert violations(sc.motion_model, _poses(a.trace), sc.dt) == []
    assert a.trace.equals(b.trace)


def test_control_planners_are_refused_for_other_robots():
    config_error("planner", ocr.run_episode, _world("car", 0), "SST")
    config_error("planner", ocr.run_episode, ocr.preset("dense", seed=0, max_steps=5), "control_RRT")


# -- the goal heading ------------------------------------------------------------------------


@pytest.mark.parametrize(("kind", "planner"), [("car", None), ("reeds-shepp", None), ("diff-drive", None)])
def test_curved_robots_reach_the_goal_at_its_heading(kind, planner):
    sc = _world(kind, 1, goal_heading=-2.5)
    res = ocr.run_episode(sc, planner)
    tr = res.trace
    assert res.outcome.name == "REACHED"
    assert abs(float(wrap(tr.robot_heading[-1] + 2.5))) <= sc.goal_heading_tolerance + 1e-9
    # It arrived only once at the heading: every earlier step inside the goal disc had the wrong one.
    inside = np.hypot(*(tr.robot[:-1] - np.asarray(sc.goal)).T) <= sc.goal_tolerance
    assert not any(sc.heading_reached(h) for h in tr.robot_heading[:-1][inside])
    assert audit_trace(tr).clean, audit_trace(tr).describe()
    assert violations(sc.motion_model, _poses(tr), sc.dt) == []


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"goal_heading": 1.0}, "goal_heading"),  # a disc has no heading
    ({"robot_model": "car", "goal_heading": math.inf}, "goal_heading"),
    ({"robot_model": "car", "goal_heading": "north"}, "goal_heading"),
    ({"robot_model": "car", "goal_heading": 1.0, "goal_heading_tolerance": 0.0}, "goal_heading_tolerance"),
    ({"robot_model": "car", "goal_heading_tolerance": 4.0}, "goal_heading_tolerance"),
])
def test_bad_goal_headings_are_refused_naming_the_field(kwargs, field):
    config_error(field, ocr.preset, "dense", **kwargs)


def test_without_a_goal_heading_any_heading_reaches_the_goal():
    sc = ocr.preset("dense", robot_model="car")
    assert sc.goal_heading is None and sc.heading_reached(3.0)
    sc = sc.replace(goal_heading=math.pi)
    assert sc.heading_reached(-math.pi + 0.1) and not sc.heading_reached(0.0)


def test_the_cli_takes_headings_after_start_and_goal(capsys):
    from ompl_checkreset import cli

    args = cli._build_parser().parse_args(["run", "--robot", "car", "--start", "5", "5", "1.5",
                                          "--goal", "90", "90", "-1"])
    sc = cli._scenario(args)
    assert sc.start == (5.0, 5.0) and sc.start_heading == 1.5
    assert sc.goal == (90.0, 90.0) and sc.goal_heading == -1.0
    args = cli._build_parser().parse_args(["run", "--start", "5", "5", "--goal", "90", "90", "--start-heading", "2"])
    sc = cli._scenario(args)
    assert sc.start_heading == 2.0 and sc.goal_heading is None
    for argv, word in ((["--goal", "1", "2", "3", "4"], "goal: "), (["--goal", "1", "2", "3"], "goal_heading: "),
                       (["--robot", "car", "--start", "1", "2", "3", "--start-heading", "1"], "start_heading: ")):
        try:
            code = main(["run", *argv, "--max-steps", "5"])
        except SystemExit as e:
            code = e.code
        err = capsys.readouterr().err
        assert code != 0 and word in err and "Traceback" not in err and err.count("\n") == 1, err


def test_a_toml_scenario_takes_the_goal_heading(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text('preset = "dense"\nrobot_model = "car"\ngoal_heading = 1.25\ngoal_heading_tolerance = 0.2\n')
    sc = ocr.load_scenario(str(path))
    assert (sc.goal_heading, sc.goal_heading_tolerance) == (1.25, 0.2)
    path.write_text('preset = "dense"\ngoal_heading = 1.25\n')
    config_error("goal_heading", ocr.load_scenario, str(path))


def test_a_control_solve_is_the_same_in_a_fresh_process():
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys; sys.path.insert(0, 'tests'); from test_control_robots import _problem; "
            "from ompl_checkreset.planning import PlannerConfig; "
            "from ompl_checkreset.planning_control import solve_control; "
            "print(solve_control(_problem(), PlannerConfig('SST'), 11).poses.tobytes().hex())")
    root = Path(__file__).resolve().parents[1]
    outs = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, check=True,
                           env={**os.environ, "PYTHONPATH": str(root)}).stdout for _ in range(2)}
    here = solve_control(_problem(), PlannerConfig("SST"), 11).poses.tobytes().hex()
    assert outs == {here + "\n"}
