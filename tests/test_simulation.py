"""The simulation core's Gymnasium-style contract (``ompl_checkreset.simulation``).

``reset(seed)`` then ``step()`` until ``done`` is a pure function of the
scenario and the seed: the same as another ``Simulation``, as a second
``reset`` of the same object, as ``run_episode``; another seed differs.
``step`` before ``reset`` raises. A policy of one's own (not registered) runs;
the speed guard refuses a step that is too long; observers are told when a
run ends, by an exception too, and the partial trace holds the steps taken.
A fleet through ``run_fleet`` is the same as ``Simulation`` stepped by hand.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

import ompl_checkreset as ocr
from ompl_checkreset.fleet import fleet_of
from ompl_checkreset.planning import PlannerConfig
from ompl_checkreset.policies import CheckAndReset, CheckResetConfig, make_policy
from ompl_checkreset.policies.base import PolicyStats
from ompl_checkreset.results import Outcome
from ompl_checkreset.simulation import Simulation, StepReport
from ompl_checkreset.trace import Trace

PLANNER = "RRTConnect"


def small(seed: int = 0, **kw) -> ocr.Scenario:
    base = dict(seed=seed, width=30, height=30, goal=(29.5, 29.5), obstacle_count=15, max_steps=200)
    base.update(kw)
    return ocr.preset("dense", **base)


def check_and_reset(_i, sc, rng):
    """What ``run_episode(sc)`` builds for robot 0 (the planner and policy by name, default knobs)."""
    return make_policy("check-and-reset", sc, PlannerConfig(planner=PLANNER), rng, CheckResetConfig())


def simulation(sc, factory=check_and_reset, **kw) -> Simulation:
    return Simulation(sc, factory, planner_name=PLANNER, policy_name="check-and-reset", **kw)


def drive(sim: Simulation, seed: int | None = None) -> list[StepReport]:
    """Gymnasium style, by hand: reset, then step until done; the reports."""
    reports = [sim.reset(seed=seed)]
    while not sim.done:
        reports.append(sim.step())
    return reports


def assert_same_trace(a: Trace, b: Trace) -> None:
    for f in fields(Trace):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype, f.name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name
        elif isinstance(x, float) and math.isnan(x):
            assert math.isnan(y), f.name
        else:
            assert x == y, f.name


def traces_differ(a: Trace, b: Trace) -> bool:
    try:
        assert_same_trace(a, b)
    except AssertionError:
        return True
    return False


# -- determinism -------------------------------------------------------------------


@pytest.mark.parametrize("seed", [3, 11])
def test_reset_and_step_is_a_pure_function_of_the_seed(seed):
    sc = small(0)  # the seed comes from reset
    sim = simulation(sc)
    reports = drive(sim, seed)
    first = sim.trace(0)
    assert first.seed == seed
    # Another Simulation, the same seed.
    other = simulation(sc)
    drive(other, seed)
    assert_same_trace(first, other.trace(0))
    # run() with the scenario's own seed, and run_episode.
    assert_same_trace(first, simulation(sc.replace(seed=seed)).run().trace(0))
    res = ocr.run_episode(sc.replace(seed=seed), PLANNER)
    assert_same_trace(first, res.trace)
    assert res == sim.result(0)  # every compared metric (wall and planning times are not)
    # The same object again: an identical replay.
    drive(sim, seed)
    assert_same_trace(first, sim.trace(0))
    # The reports: time by dt, the robot where the trace has it, terminated exactly at the end.
    assert len(reports) == first.steps + 1
    for k, rep in enumerate(reports):
        assert rep.time == pytest.approx(k * sc.dt)
        np.testing.assert_array_equal(rep.positions, first.robot[k][None, :])
        assert rep.terminated == (rep.arrived == (True,))
        assert not rep.truncated or k == sc.max_steps
    assert reports[-1].terminated == res.reached_goal
    assert not any(r.terminated or r.truncated for r in reports[:-1])


def test_a_different_seed_gives_a_different_run():
    sc = small(0)
    a, b = simulation(sc), simulation(sc)
    drive(a, 1)
    drive(b, 2)
    assert not np.array_equal(a.trace(0).obstacles[0], b.trace(0).obstacles[0])
    assert traces_differ(a.trace(0), b.trace(0))
    # And reset without a seed is the scenario's seed.
    c = simulation(sc.replace(seed=2))
    drive(c)
    assert_same_trace(b.trace(0), c.trace(0))


def test_step_before_reset_raises_and_step_after_done_changes_nothing():
    sim = simulation(small(0))
    with pytest.raises(RuntimeError, match="before reset"):
        sim.step()
    drive(sim, 4)
    steps = sim.steps
    rep = sim.step()
    assert sim.steps == steps and rep.time == pytest.approx(steps * sim.scenario.dt)


# -- a policy of one's own ------------------------------------------------------------------


class GoStraight:
    """Straight to the goal at full speed; never checks, never plans (so it knows nothing of the obstacles)."""

    name = "go-straight"

    def __init__(self, sc, fail_at: int | None = None, stride: float = 1.0):
        self.sc = sc
        self.stats = PolicyStats()
        self.fail_at = fail_at
        self.stride = stride
        self.calls = 0
        self._last = None

    @property
    def last_seen(self):
        return self._last

    def begin(self, t, robot_xy, sensor):
        self._last = np.full(len(sensor), np.nan)  # never seen
        self._last.setflags(write=False)

    def act(self, t, robot_xy, sensor):
        if self.fail_at is not None and self.calls == self.fail_at:
            raise ValueError(f"policy failed at t={t:g}")
        self.calls += 1
        goal = np.asarray(self.sc.goal, dtype=float)
        d = goal - robot_xy
        dist = float(np.hypot(*d))
        step = self.stride * self.sc.robot_speed * self.sc.dt
        return goal.copy() if dist <= step else robot_xy + d / dist * step


def go_straight(**kw):
    return lambda _i, sc, _rng: GoStraight(sc, **kw)


def test_a_policy_of_ones_own_runs_and_takes_the_fewest_steps():
    # Along y = 1.5: 20 cells at 1 cell per step, within 0.5 of the goal after 20 steps (19 leave 1.0).
    sc = small(0, start=(1.5, 1.5), goal=(21.5, 1.5), obstacle_count=3)
    sim = Simulation(sc, go_straight(), policy_name="go-straight").run()
    res = sim.result(0)
    assert res.outcome is Outcome.REACHED and res.policy == "go-straight"
    assert res.steps == 20 == sim.robots[0].policy.calls
    assert res.checks == res.replans == 0
    assert res.path_length == pytest.approx(20.0)
    tr = sim.trace(0)
    assert tr.steps == 20 and len(tr.checks) == 0 and len(tr.plan_steps) == 0
    np.testing.assert_array_equal(tr.seen_step, np.full((21, 3), -1))  # never seen
    np.testing.assert_allclose(tr.robot[:, 0], np.arange(21) + 1.5)


def test_a_policy_that_moves_too_far_is_refused():
    sc = small(0)
    sim = Simulation(sc, go_straight(stride=1.5))
    sim.reset()
    with pytest.raises(RuntimeError, match=r"moved 1\.5 cells in one step \(limit 1\)"):
        sim.step()
    # Just within the limit is allowed.
    sim = Simulation(sc, go_straight(stride=1.0))
    sim.reset()
    sim.step()
    assert sim.steps == 1


class Watcher:
    def __init__(self):
        self.calls = []

    def on_end(self, sim, error):
        self.calls.append((sim, error, None if not sim.robots else sim.trace(0)))


def test_an_observer_is_told_of_the_error_and_the_partial_trace_has_the_steps_taken():
    sc = small(0)
    watcher = Watcher()
    sim = Simulation(sc, go_straight(fail_at=5), observers=[watcher])
    with pytest.raises(ValueError, match="failed at t=5") as info:
        sim.run()
    assert len(watcher.calls) == 1
    who, error, trace = watcher.calls[0]
    assert who is sim and error is info.value
    for tr in (trace, sim.trace(0)):
        assert tr.steps == 5
        assert tr.robot.shape == (6, 2) and tr.obstacles.shape == (6, sc.obstacle_count, 2)
        assert tr.seen_step.shape == (6, sc.obstacle_count)
        np.testing.assert_allclose(np.hypot(*np.diff(tr.robot, axis=0).T), 1.0)
    # A run that ends normally tells the observer too, without an error.
    ok = Watcher()
    Simulation(sc, go_straight(), observers=[ok]).run()
    assert len(ok.calls) == 1 and ok.calls[0][1] is None


def test_an_observer_is_told_when_building_a_policy_fails():
    watcher = Watcher()

    def broken(_i, _sc, _rng):
        raise KeyError("no policy")

    sim = Simulation(small(0), broken, observers=[watcher])
    with pytest.raises(KeyError):
        sim.run()
    assert len(watcher.calls) == 1 and isinstance(watcher.calls[0][1], KeyError)


# -- fleets --------------------------------------------------------------------------


@pytest.mark.parametrize("share", [True, False])
def test_run_fleet_is_simulation_stepped_by_hand(share):
    sc = small(5, obstacle_count=12)
    fleet = ocr.run_fleet(sc, PLANNER, robots=3, share=share)
    pairs = fleet_of(sc, 3)

    def factory(_i, rsc, rng):
        return CheckAndReset(rsc, PlannerConfig(planner=PLANNER), CheckResetConfig(), rng)

    sim = Simulation(sc, factory, robots=pairs, share=share, planner_name=PLANNER,
                     policy_name=CheckAndReset.name)
    drive(sim)
    assert len(sim.robots) == len(fleet.robots) == 3
    for a in range(3):
        assert_same_trace(fleet.robots[a].trace, sim.trace(a))
        assert fleet.robots[a] == sim.result(a)
    by_hand = sim.fleet_result()
    assert (by_hand.steps, by_hand.robot_collisions, by_hand.robot_collisions_per_robot) == \
        (fleet.steps, fleet.robot_collisions, fleet.robot_collisions_per_robot)
    # The robots are different robots: different starts, so different traces.
    assert traces_differ(sim.trace(0), sim.trace(1))
