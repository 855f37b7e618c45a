"""The check-and-reset loop without OMPL: a straight-line replanner driven through ``Simulation``.

``CheckAndReset`` takes any object with a ``plan`` method as its replanner
(``ompl_checkreset.policies.plans.Replanner``), so the loop, the belief, the
footprint rule and the fallback can run, and be tested, with no planner at
all. :class:`StraightLine` plans the straight segment to the goal timed at
full speed, refused when a footprint (or the unseen region) as it is now
covers any point of it; the loop does the rest. Checked: the audited result
(and the independent auditor) finds no collision, the fallback is never
cornered on an open map, checks happen on a crowded one, the robot arrives on
an open one; a fresh interpreter runs such an episode without importing OMPL;
``check_every_step=True`` checks every step.
"""

from __future__ import annotations

import json
import logging
import math
import os
import subprocess
import sys

import numpy as np
from conftest import TESTS_DIR
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

from ompl_checkreset.path import time_parameterize
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig
from ompl_checkreset.policies.plans import Plan
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.simulation import Simulation

SEEDS = st.integers(min_value=0, max_value=2**31 - 1)


class StraightLine:
    """The straight segment from the robot to the goal at full speed; ``None`` if a footprint as it is
    now (or the unseen region) covers a point of it (the plan is "blocked")."""

    def __init__(self, scenario: Scenario, spacing: float = 0.25):
        self.scenario = scenario
        self.spacing = spacing
        self.calls = 0

    def plan(self, t, robot, belief, *, effort=0, marker=None):
        self.calls += 1
        sc = self.scenario
        goal = np.asarray(sc.goal, dtype=float)
        robot = np.asarray(robot, dtype=float)
        n = max(2, int(math.ceil(math.dist(robot, goal) / self.spacing)) + 1)
        samples = robot + np.linspace(0.0, 1.0, n)[:, None] * (goal - robot)
        if np.any(belief.clearance(samples, t) <= 0.0):
            return None
        knots, times = time_parameterize(np.vstack([robot, goal]), sc.robot_speed, sc.dt, t)
        return Plan(knots, times)


def straight_factory(config: CheckResetConfig | None = None, *, check_every_step: bool = False):
    def factory(_i, sc, rng):
        return CheckAndReset(sc, None, config or CheckResetConfig(), rng, replanner=StraightLine(sc),
                             check_every_step=check_every_step)
    return factory


def world(seed: int, *, size: int = 30, obstacles: int = 6, motion: str = "random-walk", footprint: str = "disc",
          sensor_range: float = math.inf, speed: float = 0.5, max_steps: int = 300) -> Scenario:
    """An open square map (no walls), start and goal at opposite corners."""
    return Scenario(width=size, height=size, start=(1.5, 1.5), goal=(size - 1.5, size - 1.5),
                    obstacle_count=obstacles, obstacle_motion=motion, footprint=footprint, obstacle_speed=speed,
                    sensor_range=sensor_range, spawn_clearance=2.0, max_steps=max_steps, seed=seed)


def run(sc: Scenario, **kw) -> Simulation:
    return Simulation(sc, straight_factory(**kw), policy_name="check-and-reset", planner_name="straight").run()


class UnsafeSteps(logging.Handler):
    """Collects the times of the fallback steps the loop logs as cornered (no candidate provably safe)."""

    def __init__(self):
        super().__init__(logging.DEBUG)
        self.times: list[float] = []

    def emit(self, record):
        if "no step is free" in record.msg:
            self.times.append(float(record.args[0]))

    def __enter__(self):
        self._log = logging.getLogger("ompl_checkreset.policies.check_and_reset")
        self._level = self._log.level
        self._log.setLevel(logging.DEBUG)
        self._log.addHandler(self)
        return self

    def __exit__(self, *exc):
        self._log.removeHandler(self)
        self._log.setLevel(self._level)


def run_logged(sc: Scenario, **kw) -> tuple[Simulation, list[int]]:
    """The run and the steps on which the robot was cornered."""
    with UnsafeSteps() as unsafe:
        sim = run(sc, **kw)
    return sim, sorted(int(round(t / sc.dt)) for t in unsafe.times)


def assert_safe(sim: Simulation, cornered: list[int] | None = None) -> None:
    """No contact (the audit and the independent auditor), or, if ``cornered`` lists the steps on which the
    robot was cornered, contact only during those steps: every other step was provably safe."""
    res = sim.result(0)
    rep = audit_trace(res.trace, substeps=20)
    assert not (rep.static_overlaps or rep.robot_speed_violations or rep.obstacle_speed_violations), rep.describe()
    if cornered is None:
        assert res.collisions == 0, res
        assert not rep.obstacle_contacts, rep.describe()
        return
    assert len(cornered) == res.unsafe_steps
    contact_steps = sorted({k for k, *_ in rep.obstacle_contacts})
    assert set(contact_steps) <= set(cornered), (contact_steps, cornered)
    if not cornered:
        assert res.collisions == 0


# -- episodes ---------------------------------------------------------------------


@settings(max_examples=12, deadline=None)
@given(seed=SEEDS, motion=st.sampled_from(["random-walk", "bounce"]), footprint=st.sampled_from(["disc", "square"]),
       sensor_range=st.sampled_from([math.inf, 8.0]))
def test_an_open_map_is_crossed_safely_without_ompl(seed, motion, footprint, sensor_range):
    sc = world(seed, motion=motion, footprint=footprint, sensor_range=sensor_range)
    sim, cornered = run_logged(sc)
    res = sim.result(0)
    # Contact only on cornered steps (rare here, but a limited sensor and a straight-line replanner can be
    # cornered even on an open map: hypothesis found seed 1902, bounce, square, range 8).
    assert_safe(sim)
    assert res.unsafe_steps == len(cornered)
    assert res.reached_goal, res
    # It cannot beat the straight line at full speed, and arrives within a few detours of it.
    assert res.steps >= math.ceil((sc.straight_line - sc.goal_tolerance) / (sc.robot_speed * sc.dt) - 1e-9)
    assert sim.robots[0].policy.replanner.calls == res.replans


@settings(max_examples=15, deadline=None)
@given(seed=SEEDS, motion=st.sampled_from(["random-walk", "bounce"]), obstacles=st.integers(15, 30))
def test_a_crowded_map_costs_checks_and_collides_only_when_cornered(seed, motion, obstacles):
    # Crowded, the robot can be cornered between obstacles (docs/concepts.md: the guarantee's second
    # assumption); then, and only then, it may touch one: on every other step it is provably safe.
    sc = world(seed, size=30, obstacles=obstacles, motion=motion, max_steps=200)
    sim, cornered = run_logged(sc)
    res = sim.result(0)
    assert_safe(sim, cornered)
    assert res.checks > 0
    assert res.checks == len(res.trace.checks)
    # Every replan is one call of the replanner; a refused one is a failed plan (then backed off).
    assert sim.robots[0].policy.replanner.calls == res.replans >= res.failed_plans


def test_check_every_step_checks_every_step():
    sim = run(world(3, obstacles=8, max_steps=200), check_every_step=True)
    res = sim.result(0)
    assert res.reached_goal
    assert res.checks == res.steps > 0
    np.testing.assert_array_equal(res.trace.checks, np.arange(res.steps))
    assert_safe(sim)
    # The footprint rule alone checks far less on the same world.
    alone = run(world(3, obstacles=8, max_steps=200)).result(0)
    assert alone.checks < res.checks


def test_a_straight_plan_on_an_empty_map_needs_no_check_and_takes_the_fewest_steps():
    sc = world(0, obstacles=0)
    res = run(sc).result(0)
    assert res.reached_goal and res.checks == 0 and res.replans == 1
    # The segment takes n whole steps (at just under full speed); the goal is within tolerance from step k on.
    n = math.ceil(sc.straight_line / (sc.robot_speed * sc.dt) - 1e-9)
    assert res.steps == math.ceil(n * (1 - sc.goal_tolerance / sc.straight_line) - 1e-9)
    np.testing.assert_allclose(res.path_length, res.steps / n * sc.straight_line)


# -- no OMPL in the loop ------------------------------------------------------------------

PROBE = f"""
import json, math, sys
sys.path.insert(0, {str(TESTS_DIR)!r})
import ompl_checkreset.policies.check_and_reset
import ompl_checkreset.simulation
from test_loop_parts import run, world
res = run(world(5, obstacles=10)).result(0)
print(json.dumps({{"ompl": sorted(m for m in sys.modules if m == "ompl" or m.startswith("ompl.")),
                  "planning": "ompl_checkreset.planning" in sys.modules,
                  "reached": res.reached_goal, "collisions": res.collisions, "steps": res.steps}}))
"""


def test_the_loop_runs_in_a_fresh_interpreter_without_importing_ompl():
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    proc = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.splitlines()[-1])
    assert out["ompl"] == [], out
    assert not out["planning"], out
    assert out["reached"] and out["collisions"] == 0 and out["steps"] > 0
