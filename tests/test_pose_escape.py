"""Escapes for robots that cannot move sideways (ompl_checkreset.policies.pose_escape).

* Every escape the test finds is a motion the robot's model may make, and it
  keeps clear of every obstacle's footprint (checked by brute force, densely
  in time, from the belief's sightings, not from the arrival bounds).
* The rest of an escape after its first step is an escape one step shorter
  (the closure the loop's guarantee rests on).
* The primitives respect the model and start at the pose.
* A plan that reaches the goal free of conflicts is a full escape.
* A differential drive in a crowd: with escapes (the default for it) no step
  is cornered and there is no contact, on generated worlds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset import simulation
from ompl_checkreset.episode import planner_config
from ompl_checkreset.kinematics import RobotModel, violations
from ompl_checkreset.policies import curved
from ompl_checkreset.policies.check_and_reset import CheckResetConfig, default_escape_horizon, escapes_on
from ompl_checkreset.policies.curved import CurvedCheckAndReset
from ompl_checkreset.policies.escape import touched
from ompl_checkreset.policies.plans import Plan
from ompl_checkreset.policies.pose_escape import PoseEscapes, chord_cells, primitives
from ompl_checkreset.sensor import Observation

MODELS = ["diff-drive", "car", "reeds-shepp"]


def _world(model: str, seed: int, count: int = 12, size: int = 30) -> ocr.Scenario:
    return ocr.Scenario(width=size, height=size, start=(3.5, 3.5), goal=(size - 3.5, size - 3.5),
                        obstacle_count=count, obstacle_speed=0.5, spawn_clearance=2.0, max_steps=200,
                        robot_model=model, turning_radius=3.0, max_turn_rate=0.5, seed=seed)


def _surveyed(sc: ocr.Scenario) -> CurvedCheckAndReset:
    """The policy after its survey at t = 0: a belief holding every obstacle's true place."""
    planner = planner_config(None, robot_model=sc.robot_model)
    pol = CurvedCheckAndReset(sc, planner, CheckResetConfig(escape="on"), np.random.default_rng(0))
    sim = simulation.Simulation(sc, lambda i, s, rng: pol)
    sim.reset()
    return pol


def _clear_of_footprints(sc: ocr.Scenario, pol: CurvedCheckAndReset, route: np.ndarray, t0: float) -> bool:
    """Brute force: at 60 instants per step, the robot's centre (on the chord it drives) is farther from
    every sighting than the obstacle could have come since, plus both radii."""
    known = pol.belief.known
    centres, seen = known.centers, known.seen_at
    radii = pol.belief.radii[pol.belief.seen_ids] + sc.bounding_radius
    speeds = pol.belief.speeds[pol.belief.seen_ids]
    u = np.linspace(0.0, 1.0, 61)
    for j in range(len(route) - 1):
        pts = route[j, :2] + u[:, None] * (route[j + 1, :2] - route[j, :2])
        times = t0 + (j + u) * sc.dt
        d = np.hypot(*(pts[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
        reach = radii[None, :] + speeds[None, :] * (times[:, None] - seen[None, :])
        if (d <= reach + 1e-9).any():
            return False
    return True


@pytest.mark.parametrize("model", MODELS)
def test_primitives_start_at_the_pose_and_respect_the_model(model):
    sc = _world(model, 0)
    pose = np.array([10.0, 12.0, 0.7])
    prims = primitives(sc, pose, 6)
    assert np.allclose(prims[:, 0], pose)
    for p in prims:
        assert violations(sc.motion_model, p, sc.dt) == []
    # Rigid motion: the escapes' cache moves the origin's primitives to the pose, the same curves.
    esc = PoseEscapes(sc, 2, 6)
    assert np.allclose(esc._primitives(pose, 6), prims)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(p0=st.tuples(st.floats(0, 6), st.floats(0, 6)), d=st.tuples(st.floats(-2, 2), st.floats(-2, 2)))
def test_chord_cells_match_touched(p0, d):
    a = np.array(p0)
    b = a + np.array(d)
    want = {(ix, iy): s for ix, iy, s in touched(a, b)}
    ix, iy, leave, hit = chord_cells(a[None, :], b[None, :], 7)
    got = {(int(x), int(y)): float(s) for x, y, s, h in zip(ix[0], iy[0], leave[0], hit[0], strict=True) if h}
    assert set(got) == set(want)
    for key, s in want.items():
        assert got[key] == pytest.approx(s, abs=1e-7)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(model=st.sampled_from(MODELS), seed=st.integers(0, 10_000), x=st.floats(2.0, 28.0), y=st.floats(2.0, 28.0),
       heading=st.floats(-math.pi, math.pi), stale=st.floats(0.0, 6.0), depth=st.integers(1, 8))
def test_an_escape_found_is_a_motion_of_the_model_clear_of_every_footprint(model, seed, x, y, heading, stale,
                                                                           depth):
    sc = _world(model, seed)
    pol = _surveyed(sc)
    esc = PoseEscapes(sc, 2, depth)
    pose = np.array([x, y, heading])
    route = esc.witness(pol.belief, pose, stale, depth)
    held = bool(esc.depths(pol.belief, pose[None, :], stale, depth)[0])
    assert held == (route is not None)
    if route is None:
        return
    assert len(route) == depth + 1 and np.allclose(route[0], pose)
    assert violations(sc.motion_model, route, sc.dt) == []
    lo, hi = sc.robot_radius, np.array([sc.width, sc.height]) - sc.robot_radius
    assert ((route[:, :2] >= lo - 1e-9) & (route[:, :2] <= hi + 1e-9)).all()
    assert _clear_of_footprints(sc, pol, route, stale)
    # Closure: from the end of its first step, the rest is an escape one step shorter.
    if depth > 1:
        assert esc.depths(pol.belief, route[1][None, :], stale + sc.dt, depth - 1)[0]


def test_deeper_escapes_are_rarer_and_a_fresh_belief_holds_more():
    sc = _world("diff-drive", 3, count=25)
    pol = _surveyed(sc)
    esc = PoseEscapes(sc, 2, 6)
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(2, 28, 300), rng.uniform(2, 28, 300), rng.uniform(-3, 3, 300)])
    d_fresh = esc.depth_of(pol.belief, poses, 0.0, 12)
    d_stale = esc.depth_of(pol.belief, poses, 4.0, 12)
    assert (d_stale <= d_fresh).all()  # the same sightings, four steps older: bounds only nearer
    assert (d_stale < d_fresh).any()
    for d in (2, 6):
        held = esc.depths(pol.belief, poses, 0.0, d)
        assert (held == (d_fresh >= d)).all()


def test_horizon_defaults_follow_the_turn():
    assert default_escape_horizon(ocr.preset("dense")) == 12
    dd = ocr.preset("dense", robot_model="diff-drive", max_turn_rate=0.5)
    assert default_escape_horizon(dd) == math.ceil((math.pi / 2) / 0.5)
    slow = ocr.preset("dense", robot_model="diff-drive", max_turn_rate=0.2)
    assert default_escape_horizon(slow) > default_escape_horizon(dd)
    assert escapes_on(CheckResetConfig(), dd)
    assert not escapes_on(CheckResetConfig(), ocr.preset("dense", robot_model="diff-drive", footprint="risk"))
    assert not escapes_on(CheckResetConfig(escape="off"), dd)
    assert not escapes_on(CheckResetConfig(), ocr.preset("paper", robot_model="car"))
    assert escapes_on(CheckResetConfig(escape="on"), ocr.preset("paper", robot_model="car"))
    assert default_escape_horizon(ocr.preset("paper", robot_model="car", turning_radius=5.0)) == 8


def _crowd_run(seed: int, escape: str) -> ocr.EpisodeResult:
    sc = _world("diff-drive", seed, count=14, size=40)
    return ocr.run_episode(sc, policy_config=CheckResetConfig(escape=escape))


@pytest.mark.parametrize("seed", range(4))
def test_a_differential_drive_in_a_crowd_is_never_cornered(seed):
    r = _crowd_run(4000 + seed, "auto")
    assert r.unsafe_steps == 0
    assert r.collisions == 0
    assert audit_trace(r.trace, substeps=10).clean
    poses = np.column_stack([r.trace.robot, r.trace.robot_heading])
    assert violations(RobotModel("diff-drive", max_turn_rate=0.5), poses, 1.0) == []


@pytest.mark.parametrize("escape", ["off", "on"])
def test_a_robot_facing_the_map_edge_beside_its_goal_turns_instead_of_standing(escape):
    # The right edge is 0.05 cells away and the goal 3 cells up: every forward move leaves the map, so
    # standing and the turns in place are the candidates, all as near the goal. It must turn (toward it).
    sc = ocr.Scenario(width=10, height=10, start=(9.45, 6.5), start_heading=0.0, goal=(9.5, 9.5),
                      obstacle_count=1, obstacle_speed=0.1, spawn_clearance=0.0, robot_model="diff-drive",
                      max_turn_rate=0.5, seed=0)
    pol = _surveyed(sc)
    esc = PoseEscapes(sc, 2, 4) if escape == "on" else None
    end, heading, safe, _, _ = curved.curved_fallback_step(0.0, np.array([9.45, 6.5]), 0.0, pol.belief, sc,
                                                           np.array(sc.goal), esc)
    assert safe
    assert np.allclose(end, [9.45, 6.5]) and heading == pytest.approx(0.5)


class _FixedSensor:
    """A sensor fixture: one obstacle, always where the test puts it."""

    limited = False

    def __init__(self, position):
        self.position = np.array([position], dtype=float)
        self.speeds, self.radii = np.array([0.5]), np.array([0.5])

    def __len__(self) -> int:
        return 1

    def survey(self, robot):
        return Observation(0.0, np.array([0]), self.position)


@pytest.mark.parametrize("goal", [(29.5, 29.5), (3.5, 29.5)])
def test_a_plan_that_arrives_free_of_conflicts_is_a_full_escape(goal):
    # A car 3.5 cells from the goal in the map's corner, facing it; an obstacle 3.5 cells below the goal
    # reaches it after the plan does. No primitive keeps clear long (the edges, the obstacle), nor does
    # following the plan and standing at its end, but arriving ends the episode: a full escape. With the
    # goal elsewhere the same plan is just a plan.
    sc = ocr.Scenario(width=30, height=30, start=(3.5, 3.5), goal=goal, obstacle_count=1, obstacle_speed=0.5,
                      robot_model="car", turning_radius=3.0, seed=0)
    planner = planner_config(None, robot_model="car")
    pol = CurvedCheckAndReset(sc, planner, CheckResetConfig(escape="on"), np.random.default_rng(0))
    pol.belief.survey(_FixedSensor((29.5, 26.0)), np.array([27.0, 27.0]))
    pol.heading = math.pi / 4
    knots = np.array([[27.0, 27.0], [29.5, 29.5]])
    plan = Plan(knots, np.array([0.0, math.dist(knots[0], knots[1])]), partial=False)
    conflict = pol.belief.conflict_of(plan.knots, plan.times, partial=False)
    assert 3.6 < conflict < 9.0  # after the arrival, before the 8 steps are up
    depth = pol._plan_depth(0.0, plan, None, conflict, 8)
    if goal == (29.5, 29.5):
        assert depth == 8
    else:
        assert 0 <= depth < 8
