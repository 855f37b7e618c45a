"""Episodes end to end: safety (two auditors), goal, trace layout, determinism, trace files."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import fields

import numpy as np
import pytest
from conftest import REPO_DIR, walls_map
from independent_audit import (
    audit_trace,
    clearance_to_blocked,
    discs_overlap_blocked,
    plan_static_overlaps,
)

from ompl_checkreset import ConfigError, Outcome, Trace, preset, run_episode

SEEDS = range(50)
TRACE_FIELDS = [f.name for f in fields(Trace)]
# A disc robot's trace in cells has no heading, rectangle, resolution or origin.
DISC_TRACE_FIELDS = [f for f in TRACE_FIELDS
                     if f not in ("robot_heading", "robot_length", "robot_width", "resolution", "origin")]


# -- helpers ------------------------------------------------------------------


def make_trace(robot, obstacles, *, robot_speed=1.0, obstacle_speed=None, static_map=None, size=(20, 20),
               robot_radius=0.5, obstacle_radius=0.5, dt=1.0) -> Trace:
    """A hand-made trace for testing the auditor."""
    robot = np.asarray(robot, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(len(robot), -1, 2)
    n = obstacles.shape[1]
    if static_map is None:
        static_map = np.zeros(size, dtype=bool)
    speeds = np.full(n, 0.5 if obstacle_speed is None else obstacle_speed, dtype=float)
    return Trace(
        time=np.arange(len(robot)) * dt,
        robot=robot,
        obstacles=obstacles,
        robot_radius=robot_radius,
        obstacle_radius=np.full(n, obstacle_radius),
        robot_speed=robot_speed,
        obstacle_speed=speeds,
        dt=dt,
        start=robot[0].copy(),
        goal=robot[-1].copy(),
        goal_tolerance=0.5,
        checks=np.empty(0, dtype=np.int64),
        static_map=np.asarray(static_map, dtype=bool),
        plan_steps=np.empty(0, dtype=np.int64),
        plan_offsets=np.zeros(1, dtype=np.int64),
        plan_points=np.empty((0, 2)),
        plan_times=np.empty(0),
        seed=0,
        seen_step=np.tile(np.arange(len(robot))[:, None], (1, n)).astype(np.int64),
        footprint="disc",
    )


def check_trace_layout(result, scenario) -> None:
    """The trace has the documented shapes and agrees with the result's metrics."""
    tr = result.trace
    assert tr is not None
    T = result.steps
    N = scenario.obstacle_count
    assert tr.steps == T
    assert tr.time.shape == (T + 1,)
    np.testing.assert_allclose(tr.time, np.arange(T + 1) * scenario.dt)
    assert tr.robot.shape == (T + 1, 2)
    assert tr.obstacles.shape == (T + 1, N, 2)
    assert tr.obstacle_radius.shape == (N,)
    assert tr.obstacle_speed.shape == (N,)
    np.testing.assert_array_equal(tr.obstacle_radius, np.full(N, scenario.obstacle_radius))
    np.testing.assert_array_equal(tr.obstacle_speed, np.full(N, scenario.obstacle_speed))
    assert tr.robot_radius == scenario.robot_radius
    assert tr.robot_speed == scenario.robot_speed
    assert tr.dt == scenario.dt
    assert tr.goal_tolerance == scenario.goal_tolerance
    assert tr.seed == scenario.seed == result.seed
    np.testing.assert_array_equal(tr.start, scenario.start)
    np.testing.assert_array_equal(tr.goal, scenario.goal)
    np.testing.assert_array_equal(tr.robot[0], scenario.start)
    assert tr.static_map.shape == (scenario.height, scenario.width)
    assert tr.static_map.dtype == bool
    np.testing.assert_array_equal(tr.static_map, scenario.blocked)
    # Checks: step indices before that step's motion.
    assert tr.checks.ndim == 1 and np.issubdtype(tr.checks.dtype, np.integer)
    assert result.checks == len(tr.checks)
    assert np.all(np.diff(tr.checks) >= 0)
    assert np.all((tr.checks >= 0) & (tr.checks < max(T, 1)))
    # Plans.
    P = len(tr.plan_steps)
    assert tr.plan_steps.shape == (P,)
    assert tr.plan_offsets.shape == (P + 1,)
    assert tr.plan_offsets[0] == 0
    assert np.all(np.diff(tr.plan_offsets) >= 1)
    M = int(tr.plan_offsets[-1])
    assert tr.plan_points.shape == (M, 2)
    assert tr.plan_times.shape == (M,)
    assert result.replans - result.failed_plans == P
    assert np.all(np.diff(tr.plan_steps) >= 0)
    # Metrics recomputed from the trace.
    assert result.sim_time == pytest.approx(T * scenario.dt)
    step_len = np.hypot(*np.diff(tr.robot, axis=0).T)
    assert result.path_length == pytest.approx(float(step_len.sum()), rel=1e-9, abs=1e-9)
    assert result.straight_line == pytest.approx(math.dist(scenario.start, scenario.goal))
    # Obstacles spawn clear of the start and the goal.
    keep_out = scenario.robot_radius + scenario.obstacle_radius + scenario.spawn_clearance
    if N:
        for anchor in (scenario.start, scenario.goal):
            assert np.hypot(*(tr.obstacles[0] - np.asarray(anchor)).T).min() >= keep_out - 1e-9


def check_plans(trace) -> None:
    """Every plan starts where the robot stood when it was made and respects the speed bound."""
    for i in range(len(trace.plan_steps)):
        verts, times = trace.plan(i)
        k = int(trace.plan_steps[i])
        assert len(verts) == len(times) >= 1
        np.testing.assert_allclose(verts[0], trace.robot[k], atol=1e-9)
        assert times[0] == pytest.approx(k * trace.dt)
        dtimes = np.diff(times)
        assert np.all(dtimes > 0), f"plan {i}: non-increasing arrival times"
        seg = np.hypot(*np.diff(verts, axis=0).T)
        speed = seg / dtimes
        assert np.all(speed <= trace.robot_speed * (1 + 1e-9) + 1e-12), (
            f"plan {i} (step {k}) exceeds robot_speed {trace.robot_speed}: max {speed.max()}"
        )


def check_safe_episode(result, scenario):
    """Zero collisions by both auditors, goal reached and the layout as documented."""
    rep = audit_trace(result.trace)
    assert result.collisions == 0
    assert rep.clean, rep.describe()
    assert result.outcome is Outcome.REACHED
    assert result.reached_goal
    final = result.trace.robot[-1]
    assert math.dist(final, scenario.goal) <= scenario.goal_tolerance
    # The episode stops as soon as the goal is reached.
    if result.steps > 0:
        assert math.dist(result.trace.robot[-2], scenario.goal) > scenario.goal_tolerance
    check_trace_layout(result, scenario)
    check_plans(result.trace)
    return rep


def walls_scenario(motion: str, seed: int):
    return preset("dense").replace(
        name="walls", width=60, height=60, goal=(59.5, 59.5), static_map=walls_map(),
        obstacle_count=25, obstacle_motion=motion, seed=seed,
    )


# -- the independent auditor on hand-made traces ----------------------------------


def test_auditor_accepts_a_clean_trace():
    robot = [[1, 1], [2, 1], [3, 1], [3.5, 1.5]]
    obs = [[[10, 10]], [[10.5, 10]], [[10.5, 10.5]], [[10.5, 10.5]]]
    rep = audit_trace(make_trace(robot, obs))
    assert rep.clean, rep.describe()


def test_auditor_touching_is_not_contact():
    # Centres exactly one sum of radii apart for the whole step.
    robot = [[5, 5], [5, 6]]
    obs = [[[6, 5]], [[6, 6]]]
    assert audit_trace(make_trace(robot, obs, obstacle_speed=1.0)).clean


def test_auditor_finds_a_mid_step_crossing():
    # Robot and obstacle swap places: touching at both ends, overlapping in between.
    robot = [[4.5, 5.0], [5.5, 5.0]]
    obs = [[[5.5, 5.0]], [[4.5, 5.0]]]
    rep = audit_trace(make_trace(robot, obs, obstacle_speed=1.0))
    assert [c[:2] for c in rep.obstacle_contacts] == [(0, 0)]
    assert rep.obstacle_contacts[0][2] < 0.05
    assert not rep.static_overlaps and not rep.robot_speed_violations and not rep.obstacle_speed_violations


def test_auditor_finds_a_contact_at_a_sample_instant_only():
    # Contact only at the instant between steps 1 and 2 (the end of one, the start of the other).
    robot = [[2, 2], [2, 2], [2, 2], [2, 2]]
    obs = [[[4, 2]], [[3.5, 2]], [[2.9, 2]], [[3.4, 2]]]
    rep = audit_trace(make_trace(robot, obs, obstacle_speed=0.6))
    assert sorted({c[0] for c in rep.obstacle_contacts}) == [1, 2]


def test_auditor_finds_a_cut_corner():
    m = np.zeros((20, 20), dtype=bool)
    m[5, 5] = True  # square [5, 6) x [5, 6)
    a, b = (4.35, 6.0), (5.0, 6.65)
    # Both ends clear of the cell: only the segment's middle passes the corner (5, 6).
    assert not discs_overlap_blocked([a, b], 0.5, m).any()
    rep = audit_trace(make_trace([a, b], np.empty((2, 0, 2)), static_map=m))
    assert [s[0] for s in rep.static_overlaps] == [0]
    assert rep.static_overlaps[0][1] < 0.5


def test_auditor_counts_the_outside_as_blocked():
    robot = [[1.0, 5.0], [0.3, 5.0]]
    rep = audit_trace(make_trace(robot, np.empty((2, 0, 2))))
    assert [s[0] for s in rep.static_overlaps] == [0]
    # Exactly on the border (touching from inside) is fine.
    assert audit_trace(make_trace([[1.0, 5.0], [0.5, 5.0]], np.empty((2, 0, 2)))).clean
    assert audit_trace(make_trace([[19.5, 19.0], [19.5, 19.5]], np.empty((2, 0, 2)))).clean
    assert not audit_trace(make_trace([[19.5, 19.0], [19.6, 19.5]], np.empty((2, 0, 2)))).clean


def test_auditor_finds_speed_violations():
    robot = [[1, 1], [2, 1], [3.5, 1]]  # second step is 1.5 > 1
    obs = [[[10, 10]], [[10.5, 10]], [[11.1, 10]]]  # second step is 0.6 > 0.5
    rep = audit_trace(make_trace(robot, obs))
    assert [v[0] for v in rep.robot_speed_violations] == [1]
    assert [v[:2] for v in rep.obstacle_speed_violations] == [(1, 0)]
    assert not rep.obstacle_contacts and not rep.static_overlaps


def test_auditor_finds_obstacles_in_static_cells():
    m = np.zeros((20, 20), dtype=bool)
    m[10, 10] = True
    # Cell [10, 10] is [10, 11) x [10, 11): clearance 1.4, then 0.9, then 0.4 < radius (step 1 only).
    obs = [[[8.6, 10.5]], [[9.1, 10.5]], [[9.6, 10.5]]]
    rep = audit_trace(make_trace([[1, 1]] * 3, obs, static_map=m))
    assert [(v[0], v[1]) for v in rep.obstacle_static_overlaps] == [(1, 0)]
    assert not rep.static_overlaps


def test_clearance_to_blocked_is_exact_near_cells():
    m = np.zeros((10, 10), dtype=bool)
    m[4, 4] = True
    pts = [[3.0, 3.0], [4.5, 6.0], [4.5, 4.5], [1.0, 5.0]]
    d = clearance_to_blocked(pts, m, 2.0)
    np.testing.assert_allclose(d, [math.sqrt(2.0), 1.0, 0.0, 1.0])


def test_auditor_flags_a_tampered_episode_trace():
    from ompl_checkreset.audit import count_collisions  # the package's audit, for cross-checking only

    sc = preset("dense", seed=8).replace(width=30, height=30, goal=(29.5, 29.5), obstacle_count=6)
    tr = run_episode(sc).trace
    assert audit_trace(tr).clean
    k = tr.steps // 2
    robot = tr.robot.copy()
    # Put the robot 0.3 cells from obstacle 0 at instant k: a contact in steps k-1 and k, and
    # (almost surely) a speed violation.
    robot[k] = tr.obstacles[k, 0] + [0.3, 0.0]
    bad = Trace(**{f: getattr(tr, f) for f in TRACE_FIELDS} | {"robot": robot})
    rep = audit_trace(bad)
    assert {(c[0], c[1]) for c in rep.obstacle_contacts} >= {(k - 1, 0), (k, 0)}
    events, steps = count_collisions(bad.robot, bad.obstacles, bad.robot_radius, bad.obstacle_radius,
                                     bad.static_map)
    assert events >= 1 and {k - 1, k} <= set(steps.tolist())
    # The two auditors agree on which steps have an obstacle contact (50 samples per step suffice here).
    assert {c[0] for c in rep.obstacle_contacts} | {s[0] for s in rep.static_overlaps} == set(steps.tolist())


def test_plan_static_overlaps_samples_finely():
    m = np.zeros((20, 20), dtype=bool)
    m[5, 5] = True
    assert plan_static_overlaps([[2, 6.2], [4.35, 6.0], [5.0, 6.65], [8, 8]], 0.5, m) == [1]
    assert plan_static_overlaps([[2, 7], [9, 7]], 0.5, m) == []


# -- presets: paper and dense, 50 seeds each --------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_paper_episode_is_safe_and_reaches_goal(seed):
    sc = preset("paper", seed=seed)
    check_safe_episode(run_episode(sc), sc)


@pytest.mark.parametrize("seed", SEEDS)
def test_dense_episode_is_safe_and_reaches_goal(seed):
    sc = preset("dense", seed=seed)
    assert (sc.width, sc.height, sc.obstacle_count) == (100, 100, 80)
    assert sc.obstacle_speed == 0.5 * sc.robot_speed
    check_safe_episode(run_episode(sc), sc)


# -- a world with walls ---------------------------------------------------------------


@pytest.mark.parametrize("motion", ["bounce", "random-walk"])
@pytest.mark.parametrize("seed", range(10))
def test_walls_episode_is_safe_and_plans_avoid_walls(motion, seed):
    sc = walls_scenario(motion, seed)
    assert sc.static_map is not None and sc.static_map.sum() > 100
    result = run_episode(sc)
    rep = check_safe_episode(result, sc)
    tr = result.trace
    assert not rep.obstacle_static_overlaps, rep.describe()
    # The obstacles really moved, and under the chosen motion model.
    moved = np.hypot(*(tr.obstacles[1:] - tr.obstacles[:-1]).reshape(-1, 2).T)
    assert moved.max() > 0
    if motion == "bounce":
        # Constant speed at the bound unless reflected into a standstill.
        assert np.mean(np.isclose(moved, sc.obstacle_speed * sc.dt)) > 0.9
    assert len(tr.plan_steps) >= 1
    for i in range(len(tr.plan_steps)):
        verts, _ = tr.plan(i)
        bad = plan_static_overlaps(verts, tr.robot_radius, tr.static_map, spacing=0.05)
        assert bad == [], f"plan {i} (step {tr.plan_steps[i]}) segments {bad} overlap a wall"


def test_walls_obstacles_start_outside_walls():
    sc = walls_scenario("random-walk", 0)
    tr = run_episode(sc).trace
    assert not discs_overlap_blocked(tr.obstacles[0], sc.obstacle_radius, sc.blocked).any()


# -- determinism ----------------------------------------------------------------------


def _assert_traces_identical(a: Trace, b: Trace) -> None:
    for name in TRACE_FIELDS:
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert x.shape == y.shape, name
        # risk_eps is NaN in worst-case traces: NaN equals NaN here.
        assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name


@pytest.mark.parametrize("make", [lambda: preset("dense", seed=11), lambda: walls_scenario("bounce", 3)],
                         ids=["dense", "walls-bounce"])
def test_same_seed_same_trace_in_process(make):
    a = run_episode(make())
    b = run_episode(make())
    assert a.trace.equals(b.trace)
    _assert_traces_identical(a.trace, b.trace)
    assert a.summary() | {"wall_time_s": 0, "planning_time_s": 0} == b.summary() | {
        "wall_time_s": 0, "planning_time_s": 0}


_CHILD = """
import sys
from ompl_checkreset import preset, run_episode
sys.path.insert(0, {tests!r})
from conftest import walls_map
kind, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
if kind == "walls":
    sc = preset("dense").replace(name="walls", width=60, height=60, goal=(59.5, 59.5), static_map=walls_map(),
                                 obstacle_count=25, obstacle_motion="bounce", seed=seed)
else:
    sc = preset(kind, seed=seed)
run_episode(sc).trace.save(out)
"""


@pytest.mark.parametrize("kind, seed", [("dense", 5), ("walls", 3)])
def test_same_seed_same_trace_across_processes(tmp_path, kind, seed):
    script = _CHILD.format(tests=str(REPO_DIR / "tests"))
    paths = []
    for i, hashseed in enumerate(("1", "2")):
        out = tmp_path / f"run{i}.npz"
        env = dict(os.environ, PYTHONHASHSEED=hashseed)
        proc = subprocess.run([sys.executable, "-c", script, kind, str(seed), str(out)],
                              capture_output=True, text=True, timeout=300, env=env, cwd=str(tmp_path))
        assert proc.returncode == 0, proc.stderr
        paths.append(out)
    loaded = [np.load(p, allow_pickle=False) for p in paths]
    try:
        assert sorted(loaded[0].files) == sorted(loaded[1].files) == sorted(DISC_TRACE_FIELDS)
        for name in DISC_TRACE_FIELDS:
            x, y = loaded[0][name], loaded[1][name]
            assert x.dtype == y.dtype and x.shape == y.shape, name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), name
    finally:
        for z in loaded:
            z.close()
    # The same as this process computes.
    here = run_episode(walls_scenario("bounce", seed) if kind == "walls" else preset(kind, seed=seed)).trace
    assert Trace.load(paths[0]).equals(here)


def test_different_seeds_different_traces():
    a = run_episode(preset("dense", seed=1)).trace
    b = run_episode(preset("dense", seed=2)).trace
    assert not a.equals(b)
    assert not np.array_equal(a.obstacles[0], b.obstacles[0])
    assert a.seed == 1 and b.seed == 2


def test_different_seeds_same_map_different_obstacles():
    a = run_episode(walls_scenario("random-walk", 1)).trace
    b = run_episode(walls_scenario("random-walk", 2)).trace
    assert np.array_equal(a.static_map, b.static_map)
    assert not a.equals(b)


# -- trace files ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_trace() -> Trace:
    m = np.zeros((30, 30), dtype=bool)
    m[10, 0:20] = True
    m[20, 10:30] = True
    sc = preset("dense", seed=4).replace(width=30, height=30, goal=(29.5, 29.5), obstacle_count=10, static_map=m)
    return run_episode(sc).trace


def test_trace_round_trip(tmp_path, small_trace):
    p = tmp_path / "run.npz"
    small_trace.save(p)
    back = Trace.load(p)
    assert back.equals(small_trace)
    _assert_traces_identical(back, small_trace)
    assert isinstance(back.robot_radius, float) and isinstance(back.seed, int)
    assert back.static_map.dtype == bool
    assert back.static_map.any()
    for i in range(len(small_trace.plan_steps)):
        for x, y in zip(back.plan(i), small_trace.plan(i), strict=True):
            np.testing.assert_array_equal(x, y)


def test_trace_round_trip_with_str_path(tmp_path, small_trace):
    p = str(tmp_path / "run.npz")
    small_trace.save(p)
    assert Trace.load(p).equals(small_trace)


def test_trace_round_trip_any_file_name(tmp_path, small_trace):
    # save(path) then load(path) must work whatever the suffix.
    p = tmp_path / "run.trace"
    small_trace.save(p)
    assert p.exists(), f"save({p.name!r}) wrote {sorted(x.name for x in tmp_path.iterdir())}"
    assert Trace.load(p).equals(small_trace)


def test_trace_equals_detects_a_difference(small_trace):
    robot = small_trace.robot.copy()
    robot[-1, 0] += 1e-12
    other = Trace(**{f: getattr(small_trace, f) for f in TRACE_FIELDS} | {"robot": robot})
    assert not small_trace.equals(other)
    assert small_trace.equals(Trace(**{f: getattr(small_trace, f) for f in TRACE_FIELDS}))


def _non_trace_files(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("this is not a trace\n")
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    npy = tmp_path / "array.npy"
    np.save(npy, np.arange(5))
    other = tmp_path / "other.npz"
    np.savez(other, a=np.arange(3), b=np.ones(2))
    toml = tmp_path / "scenario.toml"
    toml.write_text('preset = "dense"\n')
    jsonf = tmp_path / "summary.json"
    jsonf.write_text(json.dumps({"robot": [1, 2]}))
    full = tmp_path / "full.npz"
    np.savez(full, **{name: np.arange(200.0) for name in TRACE_FIELDS})
    truncated = tmp_path / "truncated.npz"  # e.g. an interrupted write
    truncated.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    return {"text": text, "empty": empty, "npy": npy, "other-npz": other, "toml": toml, "json": jsonf,
            "missing": tmp_path / "missing.npz", "directory": tmp_path, "truncated": truncated}


@pytest.mark.parametrize("kind", ["text", "empty", "npy", "other-npz", "toml", "json", "missing", "directory",
                                  "truncated"])
def test_loading_a_non_trace_file_raises_config_error(tmp_path, kind):
    path = _non_trace_files(tmp_path)[kind]
    with pytest.raises(ConfigError) as err:
        Trace.load(path)
    assert err.value.field == "trace"
    assert "\n" not in str(err.value)


def test_loading_a_trace_missing_a_field_names_it(tmp_path, small_trace):
    p = tmp_path / "partial.npz"
    np.savez(p, **{f: np.asarray(getattr(small_trace, f)) for f in DISC_TRACE_FIELDS if f != "plan_times"})
    with pytest.raises(ConfigError) as err:
        Trace.load(p)
    assert err.value.field == "trace"
    assert "plan_times" in str(err.value)


# -- start and goal touching static cells -----------------------------------------------


@pytest.mark.parametrize(
    "blocked_cell, start, goal",
    [
        ((7, 10), (0.5, 0.5), (11.5, 7.5)),  # goal in the corner, touching the cell to its left
        ((6, 11), (0.5, 0.5), (11.5, 7.5)),  # goal in the corner, touching the cell below it
        ((5, 5), (0.5, 0.5), (5.5, 4.5)),  # goal touching the cell above it
        ((0, 1), (0.5, 0.5), (11.5, 7.5)),  # start touching the cell to its right
    ],
)
def test_start_or_goal_touching_a_static_cell_is_planned_and_reached(blocked_cell, start, goal):
    # Validation accepts a start or goal whose disc touches (does not overlap) a blocked cell;
    # with no moving obstacles the first plan must exist and the goal must be reached.
    m = np.zeros((8, 12), dtype=bool)
    m[blocked_cell] = True
    sc = preset("dense").replace(width=12, height=8, static_map=m, start=start, goal=goal,
                                 obstacle_count=0, max_steps=100)
    result = run_episode(sc)
    assert result.reached_goal, result.summary()
    assert result.collisions == 0
    assert result.failed_plans == 0, result.summary()
    rep = audit_trace(result.trace)
    assert rep.clean, rep.describe()


def test_the_cost_model_prices_checks_time_path_and_collisions():
    sc = preset("dense", seed=2, cost_per_check=3.0, cost_per_time=0.5, cost_per_length=0.25,
                    collision_penalty=100.0)
    r = run_episode(sc)
    expect = 3.0 * r.checks + 0.5 * r.sim_time + 0.25 * r.path_length + 100.0 * r.collisions
    assert r.cost == pytest.approx(expect) and r.summary()["cost"] == pytest.approx(expect)
    # Plan-once never checks and can collide: the penalty shows in its cost.
    blind = run_episode(sc, policy="plan-once")
    assert blind.checks == 0
    assert blind.cost == pytest.approx(0.5 * blind.sim_time + 0.25 * blind.path_length + 100.0 * blind.collisions)


@pytest.mark.parametrize("field", ["cost_per_check", "cost_per_time", "cost_per_length", "collision_penalty"])
def test_costs_must_be_finite_and_non_negative(field):
    with pytest.raises(ConfigError, match=field):
        preset("dense", **{field: -1.0})
    with pytest.raises(ConfigError, match=field):
        preset("dense", **{field: float("inf")})
