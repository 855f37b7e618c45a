"""Line of sight makes progress: runs with a range-limited, occluded sensor arrive in generated mazes.

* Liveness: on a fixed set of generated small mazes (map seeds 0 to 5, every one of them, not picked),
  a robot that sees only what is in range and in sight arrives within 3 times the static shortest path
  in steps, with 0 collisions (audited independently) and no cornered step.
* A failed replan keeps the plan the robot had (line of sight only): the robot follows it under the same
  footprint rule instead of a fallback step toward the straight-line goal, so a planner that fails
  often (RRTConnect in a maze) still arrives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.baselines.distance_propagation import distance_field
from ompl_checkreset.path import time_parameterize
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig
from ompl_checkreset.policies.plans import Plan
from ompl_checkreset.scenario import generated, preset
from ompl_checkreset.simulation import Simulation

MAP_SEEDS = range(6)
LIMIT = 3.0  # step limit over the static shortest path


def _scenario(map_seed: int, **kw) -> ocr.Scenario:
    """A 41 x 41 generated maze (corridors 7 cells wide), 3 obstacles at 0.5, range 12, line of sight."""
    sc = generated("maze", width=41, height=41, map_seed=map_seed, seed=map_seed, obstacle_count=3,
                   sensor_range=12.0, line_of_sight=True, **kw)
    field, _ = distance_field(~sc.blocked, [[int(sc.goal[0]), int(sc.goal[1])]])
    best = float(field[int(sc.start[1]), int(sc.start[0])])
    return sc.replace(max_steps=int(math.ceil(LIMIT * best / (sc.robot_speed * sc.dt))))


# Map seed 0 stalled (233 steps, 162 checks, no arrival) while GridSearch gave up its clearance from the
# walls with line of sight too (XYReplanner keeps it there since).
@pytest.mark.parametrize("map_seed", MAP_SEEDS)
def test_line_of_sight_runs_arrive_in_small_mazes(map_seed):
    sc = _scenario(map_seed)
    r = ocr.run_episode(sc)
    report = audit_trace(r.trace)
    assert report.clean, report.describe()
    assert r.collisions == 0
    assert r.summary()["unsafe_steps"] == 0
    assert r.reached_goal, f"map seed {map_seed}: not arrived within {sc.max_steps} steps ({r.checks} checks)"


def test_a_failed_replan_keeps_the_plan_with_line_of_sight():
    """The switch is on exactly with line of sight in a walled world (elsewhere behaviour is unchanged)."""
    from ompl_checkreset.episode import planner_config

    planner = planner_config("GridSearch")
    assert CheckAndReset(_scenario(0), planner)._keep_on_failure
    assert not CheckAndReset(_scenario(0).replace(line_of_sight=False), planner)._keep_on_failure
    assert not CheckAndReset(preset("default"), planner)._keep_on_failure


class FirstPlanOnly:
    """A replanner whose first plan is the straight line to the goal (the loop stops before any conflict
    on it) and every later solve fails: a planner that fails on every replan."""

    def __init__(self, scenario: ocr.Scenario):
        self.scenario = scenario
        self.calls = 0

    def plan(self, t, robot, belief, *, effort=0, marker=None):
        self.calls += 1
        if self.calls > 1:
            return None
        sc = self.scenario
        knots, times = time_parameterize(np.vstack([robot, sc.goal]), sc.robot_speed, sc.dt, t)
        return Plan(knots, times)


def _walled(seed: int) -> ocr.Scenario:
    """An open 30 x 30 map with a wall block off the diagonal (so line of sight occludes), range 8."""
    grid = np.zeros((30, 30), dtype=bool)
    grid[20:24, 3:8] = True
    return ocr.Scenario(width=30, height=30, static_map=grid, start=(1.5, 1.5), goal=(28.5, 28.5),
                        obstacle_count=3, obstacle_speed=0.3, footprint="disc", spawn_clearance=3.0,
                        sensor_range=8.0, line_of_sight=True, max_steps=200, seed=seed)


def _run_failing(sc: ocr.Scenario, keep: bool) -> Simulation:
    def factory(_i, scenario, rng):
        policy = CheckAndReset(scenario, None, CheckResetConfig(), rng, replanner=FirstPlanOnly(scenario))
        assert policy._keep_on_failure
        policy._keep_on_failure = keep
        return policy

    return Simulation(sc, factory, policy_name="check-and-reset", planner_name="first-plan-only").run()


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_a_failed_replan_keeps_following_the_plan(seed):
    """Every replan after the first fails: the robot keeps its plan (taking its steps under the footprint
    rule: audited clean) and takes fewer fallback steps than a loop that drops it."""
    sc = _walled(seed)
    kept, dropped = _run_failing(sc, True), _run_failing(sc, False)
    for sim in (kept, dropped):
        r = sim.result()
        assert r.collisions == 0 and audit_trace(r.trace).clean
    k, d = kept.result(), dropped.result()
    assert k.failed_plans > 0
    assert k.fallback_steps <= d.fallback_steps
    assert k.reached_goal


def test_keeping_the_plan_saves_fallback_steps():
    k, d = _run_failing(_walled(0), True).result(), _run_failing(_walled(0), False).result()
    assert k.fallback_steps < d.fallback_steps and k.checks < d.checks  # measured: 13 < 35 and 19 < 35


@pytest.mark.slow
@pytest.mark.parametrize("map_seed", MAP_SEEDS[:3])
def test_a_planner_that_fails_often_still_arrives(map_seed):
    sc = _scenario(map_seed)
    r = ocr.run_episode(sc, planner="RRTConnect")
    assert r.collisions == 0 and audit_trace(r.trace).clean
    assert r.reached_goal, f"map seed {map_seed}: {r.checks} checks, {r.failed_plans} failed plans"
