"""Fleets: several check-and-reset robots sharing their checks and keeping clear of each other."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace
from rerun.chunk import RrdReader

from ompl_checkreset import preset, run_episode
from ompl_checkreset.audit import count_robot_contacts
from ompl_checkreset.cli import main
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.fleet import crossing_layout, fleet_of, run_alone, run_fleet
from ompl_checkreset.recording import episode_blueprint, open_recording
from ompl_checkreset.scenario import scenario_from_dict

# The margin: with sharing, a fleet's checks on one seed exceed those of the same robots
# run alone by at most this fraction plus two checks (giving way can cost a robot a replan and a
# check); summed over the seeds, sharing must save at least a tenth.
SHARING_MARGIN = (0.10, 2)


def ring(k: int, centre: float = 50.0, radius: float = 45.0, a0: float = 0.3):
    """``k`` robots on a circle, each bound for the point opposite: every path crosses every
    other at the centre, all at the same time (the hardest case for giving way)."""
    out = []
    for i in range(k):
        a = a0 + 2 * math.pi * i / k
        u = np.array([math.cos(a), math.sin(a)])
        out.append((tuple(centre + radius * u), tuple(centre - radius * u)))
    return tuple(out)


def crossing(seed: int, k: int = 4, **kw):
    return preset("dense", seed=seed, obstacle_count=40, robots=ring(k), **kw)


def sampled_min_gap(paths: np.ndarray, substeps: int = 40) -> float:
    """The smallest distance between two robot centres, sampled within every step (independent of
    ``count_robot_contacts``)."""
    best = np.inf
    f = np.linspace(0.0, 1.0, substeps + 1)[:, None, None]
    for k in range(paths.shape[1] - 1):
        p = paths[:, k][None] + f * (paths[:, k + 1] - paths[:, k])[None]  # (S, K, 2)
        d = np.hypot(*(p[:, :, None, :] - p[:, None, :, :]).transpose(3, 0, 1, 2))
        iu = np.triu_indices(paths.shape[0], 1)
        best = min(best, float(d[:, iu[0], iu[1]].min()))
    return best


def fleet_paths(result) -> np.ndarray:
    """(K, T+1, 2) every robot at every instant, parked robots holding."""
    n = max(r.trace.steps for r in result.robots) + 1
    return np.stack([np.vstack([r.trace.robot, np.repeat(r.trace.robot[-1:], n - len(r.trace.robot), 0)])
                     for r in result.robots])


@pytest.fixture(scope="module")
def crossing_runs():
    """30 seeds of 4 robots crossing at the centre: the fleet with sharing, and each robot alone."""
    return [(run_fleet(crossing(s)), run_alone(crossing(s))) for s in range(30)]


def test_thirty_seeds_of_four_crossing_robots_never_collide(crossing_runs):
    for seed, (fleet, _) in enumerate(crossing_runs):
        assert fleet.reached_goal, f"seed {seed}: {[r.outcome for r in fleet.robots]}"
        assert fleet.collisions == 0 and fleet.robot_collisions == 0, f"seed {seed}"
        assert all(r.unsafe_steps == 0 for r in fleet.robots), f"seed {seed}"
        # Independently of the project's audits: obstacles per robot, and robots pairwise.
        for i, r in enumerate(fleet.robots):
            report = audit_trace(r.trace, substeps=10)
            assert report.clean, f"seed {seed} robot {i}: {report.describe()}"
        assert sampled_min_gap(fleet_paths(fleet)) >= 2 * 0.5 - 1e-6, f"seed {seed}"


def test_paths_really_cross_at_the_same_time(crossing_runs):
    # The test above is only as strong as the encounters: robots must come close to each other.
    gaps = [sampled_min_gap(fleet_paths(f), substeps=2) for f, _ in crossing_runs]
    assert np.median(gaps) < 3.0, gaps


def test_sharing_checks_stay_within_the_margin_of_the_robots_alone(crossing_runs):
    frac, extra = SHARING_MARGIN
    shared = np.array([f.checks for f, _ in crossing_runs])
    alone = np.array([sum(r.checks for r in a) for _, a in crossing_runs])
    assert np.all(shared <= (1 + frac) * alone + extra), list(zip(shared, alone, strict=True))
    assert shared.sum() <= 0.9 * alone.sum(), (shared.sum(), alone.sum())


def test_four_robots_on_the_paper_world_cross_without_collision():
    for seed in range(2):
        fleet = run_fleet(preset("paper", seed=seed), robots=4)
        assert fleet.reached_goal and fleet.collisions == 0 and fleet.robot_collisions == 0
        assert sampled_min_gap(fleet_paths(fleet), substeps=5) >= 1.0 - 1e-6


def test_a_fleet_of_one_is_the_single_robot_episode():
    sc = preset("dense", seed=3)
    one, single = run_fleet(sc, robots=1), run_episode(sc)
    r = one.robots[0]
    assert np.array_equal(r.trace.robot, single.trace.robot)
    assert (r.checks, r.steps, r.replans) == (single.checks, single.steps, single.replans)
    assert one.makespan == single.sim_time and one.robot_collisions == 0


def test_same_seed_same_fleet():
    a, b = run_fleet(crossing(5)), run_fleet(crossing(5))
    for x, y in zip(a.robots, b.robots, strict=True):
        assert np.array_equal(x.trace.robot, y.trace.robot)
        assert np.array_equal(x.trace.checks, y.trace.checks)
    assert a.summary()["checks_per_robot"] == b.summary()["checks_per_robot"]


def test_a_shared_check_resets_every_other_robots_footprints():
    fleet = run_fleet(crossing(2), robots=None)
    traces = [r.trace for r in fleet.robots]
    seen_any = False
    for i, tr in enumerate(traces):
        for k in tr.checks:
            for j, other in enumerate(traces):
                if j == i or k >= other.steps:
                    continue
                # Robots decide in index order: a later one knows the check at the same step, an
                # earlier one from its next step on.
                row = other.seen_step[k if j > i else k + 1]
                assert np.all(row >= k), (i, j, k)
                seen_any = True
    assert seen_any


def test_no_sharing_or_a_short_radio_changes_what_robots_know():
    shared, alone = run_fleet(crossing(1)), run_fleet(crossing(1), share=False)
    # Robots are never closer than two radii (1 cell), so a radio of 0.9 cells reaches nobody.
    deaf = run_fleet(crossing(1), comm_range=0.9)
    assert [r.checks for r in deaf.robots] == [r.checks for r in alone.robots]
    assert np.array_equal(deaf.robots[2].trace.robot, alone.robots[2].trace.robot)
    assert shared.checks < alone.checks


def test_limited_sensors_share_too_without_collisions():
    for seed in range(3):
        fleet = run_fleet(crossing(seed, sensor_range=25.0))
        assert fleet.collisions == 0 and fleet.robot_collisions == 0, seed
        assert fleet.reached_goal, seed


def test_eight_robots_cross_without_collision():
    fleet = run_fleet(preset("dense", seed=0, obstacle_count=30, robots=ring(8)))
    assert fleet.reached_goal and fleet.collisions == 0 and fleet.robot_collisions == 0
    assert sampled_min_gap(fleet_paths(fleet), substeps=10) >= 1.0 - 1e-6


def test_summary_has_fleet_and_per_robot_metrics():
    fleet = run_fleet(crossing(0))
    s = fleet.summary()
    for key in ("robots", "share", "reached_goal", "collisions", "robot_collisions", "checks", "checks_per_robot",
                "makespan", "sum_of_arrival_times", "cost", "wall_time_per_step_s", "per_robot"):
        assert key in s
    assert s["checks"] == sum(s["checks_per_robot"]) == sum(p["checks"] for p in s["per_robot"])
    assert s["makespan"] == max(p["sim_time"] for p in s["per_robot"])
    assert s["sum_of_arrival_times"] == sum(p["sim_time"] for p in s["per_robot"])
    assert s["cost"] == pytest.approx(sum(p["cost"] for p in s["per_robot"]))
    json.dumps(s)


# -- the robot-robot audit ---------------------------------------------------------------------


def test_robot_audit_counts_crossings_and_not_touching():
    t = np.arange(11.0)
    a = np.column_stack([t, np.zeros(11)])  # along x
    b = np.column_stack([np.full(11, 5.0), 5.0 - t])  # down through (5, 0) at t = 5
    events, per = count_robot_contacts(np.stack([a, b]), np.array([0.5, 0.5]))
    assert events == 1 and per.tolist() == [1, 1]
    c = np.column_stack([t, np.ones(11)])  # parallel, exactly touching: not a contact
    events, per = count_robot_contacts(np.stack([a, c]), np.array([0.5, 0.5]))
    assert events == 0 and per.tolist() == [0, 0]


# -- layout and input --------------------------------------------------------------------------


def test_crossing_layout_keeps_robot_zero_and_mirrors_the_others():
    sc = preset("paper")
    pairs = crossing_layout(sc, 4)
    assert pairs[0] == (sc.start, sc.goal)
    for s, g in pairs:
        assert s[0] + g[0] == pytest.approx(sc.width) and s[1] + g[1] == pytest.approx(sc.height)
    assert len({p[0] for p in pairs}) == 4
    assert fleet_of(sc, 4) == pairs


def test_toml_robot_tables(tmp_path):
    f = tmp_path / "fleet.toml"
    f.write_text('preset = "dense"\n[[robots]]\nstart = [5, 5]\ngoal = [95, 95]\n'
                 '[[robots]]\nstart = [95, 5]\ngoal = [5, 95]\n')
    from ompl_checkreset.scenario import load_scenario

    sc = load_scenario(f)
    assert sc.robots == (((5.0, 5.0), (95.0, 95.0)), ((95.0, 5.0), (5.0, 95.0)))
    plain = {k: v for k, v in sc.to_dict().items() if v is not None}
    assert scenario_from_dict(plain).robots == sc.robots


@pytest.mark.parametrize(("robots", "match"), [
    ([], "at least one"),
    ([{"start": [5, 5]}], "keys start and goal"),
    ([((5, 5), (95, 95)), ((5.5, 5), (50, 50))], "starts 0.5 cells apart"),
    ([((5, 5), (95, 95)), ((50, 5), (95, 95.5))], "goals 0.5 cells apart"),
    ([((5, 5), (200, 95))], r"robots\[0\].goal"),
    ([(5, 5)], r"robots\[0\].start|pair"),
])
def test_bad_robot_lists_name_the_field(robots, match):
    with pytest.raises(ConfigError, match=match):
        preset("dense", robots=robots)


def test_robots_flag_disagreeing_with_the_list_is_an_error():
    with pytest.raises(ConfigError, match="robots"):
        fleet_of(crossing(0), 3)


def test_comm_range_must_be_positive():
    with pytest.raises(ConfigError, match="comm_range"):
        run_fleet(crossing(0), comm_range=0.0)


def test_cli_fleet_json_reports_the_saving(capsys):
    code = main(["run", "--preset", "dense", "--robots", "3", "--seed", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    s = json.loads(out)
    assert s["robots"] == 3 and len(s["per_robot"]) == 3
    assert s["checks_saved_by_sharing"] == s["checks_without_sharing"] - s["checks"]
    assert {"robot_collisions", "makespan", "sum_of_arrival_times"} <= set(s)


@pytest.mark.parametrize("argv", [["--no-share"], ["--comm-range", "5"], ["--robots", "0"],
                                  ["--robots", "2", "--policy", "plan-once"]])
def test_cli_fleet_misuse_is_a_one_line_error(argv, capsys):
    code = main(["run", "--preset", "dense", *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_recording_shows_every_robot_with_its_own_colour_and_plan(tmp_path):
    path = tmp_path / "fleet.rrd"
    with open_recording(path, "fleet-test", episode_blueprint(robots=3)) as rec:
        fleet = run_fleet(crossing(0, k=3), recording=rec)
    rows: dict = {}
    colours: dict = {}
    for chunk in RrdReader(str(path)).stream():
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        batch = chunk.to_record_batch()
        if chunk.entity_path.endswith("/robot") and "Points2D:colors" in batch.schema.names:
            for c in batch.column("Points2D:colors").to_pylist():
                colours.setdefault(chunk.entity_path, set()).update(c or [])
    for i, r in enumerate(fleet.robots):
        assert rows[f"/world/robots/{i}/robot"] == r.trace.steps + 1
        assert rows[f"/world/robots/{i}/plan"] == len(r.trace.plan_steps) >= 1
        assert rows.get(f"/events/robot{i}/checks", 0) == r.checks
    # Obstacles and (shared) footprints once, for the whole episode.
    assert rows["/world/obstacles"] == max(r.trace.steps for r in fleet.robots) + 1
    assert rows["/world/footprints"] == rows["/world/obstacles"]
    # One colour per robot, all different.
    per_robot = [colours[f"/world/robots/{i}/robot"] for i in range(3)]
    assert all(len(c) == 1 for c in per_robot)
    assert len(set.union(*per_robot)) == 3


def test_obstacles_start_clear_of_every_robot():
    from ompl_checkreset.world import spawn_obstacles

    sc = crossing(0, k=8)
    pts = spawn_obstacles(sc, np.random.default_rng(0))
    keep = sc.robot_radius + sc.obstacle_radius + sc.spawn_clearance
    for pair in sc.robots:
        for p in pair:
            assert np.hypot(*(pts - np.asarray(p)).T).min() >= keep


def test_the_example_fleet_runs_from_the_cli(capsys):
    from conftest import REPO_DIR

    code = main(["run", "--scenario", str(REPO_DIR / "examples" / "crossing_fleet.toml"), "--json", "--no-baseline"])
    out, err = capsys.readouterr()
    assert code == 0, err
    s = json.loads(out)
    assert s["robots"] == 4 and s["collisions"] == 0 and s["robot_collisions"] == 0
    assert "checks_saved_by_sharing" not in s


@st.composite
def crowded_fleets(draw):
    """Up to 6 robots with random starts and goals on a small map, with a few obstacles."""
    k = draw(st.integers(2, 6))
    side = draw(st.integers(12, 30))
    # Starts and goals on a lattice 2.5 cells apart (more than two radii plus two tolerances).
    m = int((side - 2) // 2.5)
    spots = draw(st.lists(st.integers(0, m * m - 1), min_size=2 * k, max_size=2 * k, unique=True))
    pts = [(1.25 + 2.5 * (i % m), 1.25 + 2.5 * (i // m)) for i in spots]
    return dict(width=side, height=side, goal=(side - 0.5, side - 0.5), spawn_clearance=2.0, max_steps=600,
                obstacle_count=draw(st.integers(0, 8)), seed=draw(st.integers(0, 1000)),
                robots=tuple((pts[2 * i], pts[2 * i + 1]) for i in range(k)))


@settings(max_examples=25, deadline=None)
@given(spec=crowded_fleets())
def test_crowded_random_fleets_never_collide(spec):
    try:
        sc = preset("dense", **spec)
        fleet = run_fleet(sc)
    except ConfigError as e:
        assume("obstacle_count" not in str(e))  # no room for the obstacles: a legitimate refusal
        raise
    assert fleet.collisions == 0 and fleet.robot_collisions == 0
    assert all(r.unsafe_steps == 0 for r in fleet.robots)
    assert sampled_min_gap(fleet_paths(fleet), substeps=8) >= 1.0 - 1e-6
    assert fleet.reached_goal, [r.steps for r in fleet.robots]


def test_cli_fleet_writes_one_trace_per_robot(tmp_path, capsys):
    from ompl_checkreset import Trace

    code = main(["run", "--preset", "dense", "--robots", "2", "--seed", "3", "--no-baseline", "--json",
                 "--trace", str(tmp_path / "run.npz")])
    out, err = capsys.readouterr()
    assert code == 0, err
    s = json.loads(out)
    for i in range(2):
        tr = Trace.load(tmp_path / f"run.robot{i}.npz")
        assert tr.steps == s["per_robot"][i]["steps"] and len(tr.checks) == s["per_robot"][i]["checks"]


def test_the_fleets_reachability_check_uses_the_robots_raster(monkeypatch):
    """run_fleet checks every robot's goal on the raster the robots plan on (``cells_per_unit``), as
    run_episode does, not the default one."""
    import ompl_checkreset.fleet as fleet_module
    from ompl_checkreset import CheckResetConfig, run_fleet

    seen = []

    class StopError(Exception):
        pass

    def spy(scenario, start, goal, pconf, cells_per_unit=None):
        seen.append(cells_per_unit)
        raise StopError

    monkeypatch.setattr(fleet_module, "check_reachable", spy)
    with pytest.raises(StopError):
        run_fleet(preset("maze"), robots=2, policy_config=CheckResetConfig(cells_per_unit=4))
    assert seen == [4]
