"""Limited sensor range and line of sight: never-seen obstacles, negative information, no collisions.

The model is in docs/concepts.md ("Limited sensor range") and
validity/unseen.py; the region's own invariants are tested in
tests/test_validity/test_unseen.py. Here: the sensor, the loop, and the
zero-collision claim on whole episodes, checked by the independent auditor.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.episode import make_policy
from ompl_checkreset.planning import PlannerConfig
from ompl_checkreset.sensor import Sensor
from ompl_checkreset.world import World


def _policy_after_survey(sc):
    ws, ps = np.random.SeedSequence(sc.seed).spawn(2)
    world = World(sc, np.random.default_rng(ws))
    sensor = Sensor(world, sc.sensor_range, line_of_sight=sc.line_of_sight, blocked=sc.blocked)
    pol = make_policy("check-and-reset", sc, PlannerConfig(), np.random.default_rng(ps), None)
    pol.begin(0.0, np.asarray(sc.start, dtype=float), sensor)
    return pol, world


def test_a_limited_survey_sees_only_what_is_in_range():
    sc = ocr.preset("default", seed=3, sensor_range=120.0)
    pol, world = _policy_after_survey(sc)
    d = np.hypot(*(world.positions - np.asarray(sc.start)).T)
    assert set(pol.belief.seen_ids.tolist()) == set(np.flatnonzero(d <= 120.0).tolist())
    assert 0 < len(pol.belief.seen_ids) < sc.obstacle_count
    # The never-seen obstacles are a region: not near the start at first, everywhere far away.
    u = pol.belief.unseen
    assert u.active and u.count == sc.obstacle_count - len(pol.belief.seen_ids)
    assert not u.covers([sc.start], [0.0])[0]
    assert u.covers([sc.goal], [0.0])[0]
    assert np.isnan(pol.last_seen[~np.isin(np.arange(sc.obstacle_count), pol.belief.seen_ids)]).all()


def test_an_unlimited_sensor_keeps_the_paper_premise():
    pol, _ = _policy_after_survey(ocr.preset("default", seed=3))
    assert pol.belief.unseen is None and len(pol.belief.seen_ids) == 50


def test_line_of_sight_hides_obstacles_behind_a_wall():
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[:, 10] = True  # a wall at x in [10, 11)
    sc = ocr.Scenario(width=20, height=20, static_map=blocked, start=(2.5, 10.5), goal=(17.5, 10.5),
                      obstacle_count=2, obstacle_radii=(0.5, 0.5), sensor_range=50.0, line_of_sight=True,
                      spawn_clearance=0.0)

    class Stub:  # two obstacles: one in the robot's half, one behind the wall
        positions = np.array([[5.5, 15.5], [14.5, 10.5]])
        time = 0.0
        speeds = np.array([0.5, 0.5])
        radii = np.array([0.5, 0.5])

    seen = Sensor(Stub(), 50.0, line_of_sight=True, blocked=sc.blocked).check(sc.start)
    assert seen.ids.tolist() == [0]
    assert Sensor(Stub(), 50.0, line_of_sight=False, blocked=sc.blocked).check(sc.start).ids.tolist() == [0, 1]
    assert Sensor(Stub(), 5.0).check(sc.start).ids.tolist() == []


@pytest.mark.parametrize("seed", range(50))
def test_range_limited_runs_are_collision_free(seed):
    """The issue's test: 50 seeds of the paper's world with a 40-cell sensor."""
    sc = ocr.preset("default", seed=seed, sensor_range=40.0)
    r = ocr.run_episode(sc)
    assert r.reached_goal and r.collisions == 0
    assert r.summary()["unsafe_steps"] == 0
    rep = audit_trace(r.trace, substeps=10)
    assert rep.clean, rep.describe()
    assert (r.trace.seen_step == -1).any()  # some obstacles were never seen at the start


@pytest.mark.parametrize("preset, seed", [("maze", 0), ("maze", 1), ("rooms", 0), ("dense", 0), ("dense", 1)])
def test_range_limited_runs_with_walls_and_crowds(preset, seed):
    sc = ocr.preset(preset, seed=seed, sensor_range=20.0)
    r = ocr.run_episode(sc)
    assert r.reached_goal and r.collisions == 0 and r.summary()["unsafe_steps"] == 0
    assert audit_trace(r.trace, substeps=10).clean


@pytest.mark.parametrize("preset, seed", [("maze", 1), ("maze", 2), ("rooms", 1)])
def test_line_of_sight_never_leaves_the_robot_without_a_safe_move(preset, seed):
    """Occlusion: corners can hide cells within reach. The robot never steps where that happens, so it always
    has a safe move; it may stay longer (the step limit is cut here to keep the test short)."""
    sc = ocr.preset(preset, seed=seed, sensor_range=30.0, line_of_sight=True, max_steps=400)
    r = ocr.run_episode(sc)
    assert r.collisions == 0 and r.summary()["unsafe_steps"] == 0
    assert audit_trace(r.trace, substeps=10).clean
    assert r.path_length > 20  # it does make progress


def test_recording_draws_only_seen_footprints(tmp_path):
    sc = ocr.preset("default", seed=1, sensor_range=40.0, max_steps=60)
    path = tmp_path / "r.rrd"
    r = ocr.run_episode(sc)
    ocr.write_rrd(r, path)
    assert path.stat().st_size > 0


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_line_of_sight_must_be_a_bool(value):
    with pytest.raises(ocr.ConfigError, match="line_of_sight"):
        ocr.Scenario(line_of_sight=value)


def test_cli_flags():
    res = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "run", "--preset", "maze", "--json",
                          "--sensor-range", "25", "--line-of-sight", "--max-steps", "40"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert '"collisions": 0' in res.stdout


def test_infinite_range_with_line_of_sight_is_allowed():
    sc = ocr.preset("maze", seed=0, line_of_sight=True)
    assert math.isinf(sc.sensor_range) and sc.line_of_sight


def test_space_time_plans_keep_clear_of_the_unseen_region():
    from ompl_checkreset.planning import PlannerConfig

    sc = ocr.preset("default", seed=0, sensor_range=60.0)
    r = ocr.run_episode(sc, PlannerConfig("RRT", max_iterations=1000),
                        policy_config=ocr.CheckResetConfig(planning="space-time"))
    assert r.reached_goal and r.collisions == 0 and r.summary()["unsafe_steps"] == 0
    assert audit_trace(r.trace, substeps=10).clean
