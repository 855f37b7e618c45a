"""Moving AI at its own rules (issue 15): every .scen problem accepted and solved at radius 0.35, the .scen
suite runner's rows, and the step-limit logic of big maps (without running them)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from assertions import config_error

from ompl_checkreset import maps
from ompl_checkreset.bench import scen_scenarios
from ompl_checkreset.bench.report import bucket_markdown
from ompl_checkreset.episode import run_episode, shortest_path_bound, step_limit_warnings
from ompl_checkreset.scenario import Scenario, build_scenario

DATA = Path(__file__).parent / "data" / "movingai"
SCENS = sorted(DATA.glob("*.scen"))


def test_the_test_maps_are_there():
    assert {p.name.split("_")[0] for p in SCENS} >= {"rooms", "maze", "random20", "street"}


@pytest.mark.parametrize("scen", SCENS, ids=lambda p: p.name)
def test_every_scen_problem_is_accepted_and_solved_at_radius_035(scen):
    for sc in scen_scenarios(scen, overrides={"robot_radius": 0.35}):
        assert sc.obstacle_count == 0 and sc.optimal_length > 0
        maps.check_connected(sc.blocked, sc.start, sc.goal, 0.35)
        r = run_episode(sc, "GridSearch")
        assert r.reached_goal, sc.name
        assert r.collisions == 0
        # An any-angle path is shorter than the octile one by the octile factor at most, and the robot
        # stops within the goal tolerance. Longer: GridSearch keeps a cell of clearance where it can
        # (MARGIN_CELLS), a detour at the corners of the 4-cell corridors on short problems.
        opt = sc.optimal_length
        assert opt / 1.0824 - sc.goal_tolerance - 1e-9 <= r.path_length <= 1.6 * opt + 2, (sc.name, r.path_length)


def test_scen_scenarios_take_the_lines_and_their_map():
    scen = DATA / "maze_c1_24.map.scen"
    entries = maps.read_movingai_scen(scen)
    scs = scen_scenarios(scen, "1:3", overrides={"robot_radius": 0.35, "obstacle_count": 2})
    assert [sc.name for sc in scs] == [f"maze_c1_24.map.scen:{i}:b{entries[i].bucket}" for i in (1, 2)]
    for sc, e in zip(scs, entries[1:3], strict=True):
        assert (sc.start, sc.goal) == e.endpoints()
        assert sc.optimal_length == e.optimal_length and sc.bucket == e.bucket
        assert sc.robot_radius == 0.35 and sc.obstacle_count == 2
        assert (sc.static_map == maps.load_map(DATA / "maze_c1_24.map").blocked).all()
    by_bucket = scen_scenarios(scen, buckets=str(entries[0].bucket))
    assert {sc.bucket for sc in by_bucket} == {entries[0].bucket}
    assert len(scen_scenarios(scen)) == len(entries)


def test_scen_scenarios_bad_input():
    scen = DATA / "maze_c1_24.map.scen"
    assert "[0, 5]" in str(config_error("scen_lines", scen_scenarios, scen, "4:9"))
    config_error("scen_lines", scen_scenarios, scen, "0:2", "0:3")
    assert "buckets" in str(config_error("scen_buckets", scen_scenarios, scen, None, "900"))


def test_run_json_has_the_optimum(tmp_path):
    from ompl_checkreset.cli import main

    scen = DATA / "rooms_door1_24.map.scen"
    entry = maps.read_movingai_scen(scen)[3]
    sc = build_scenario(scen_file=scen, scen_index=3, overrides={"robot_radius": 0.35, "obstacle_count": 0})
    assert sc.optimal_length == entry.optimal_length and sc.bucket == entry.bucket
    r = run_episode(sc, "GridSearch").summary()
    assert r["optimal_length"] == entry.optimal_length
    assert math.isclose(r["path_over_optimal"], r["path_length"] / entry.optimal_length)
    json.dumps(r)
    # Overridden endpoints are another problem: no optimum.
    other = build_scenario(scen_file=scen, scen_index=3, overrides={"start": (1.5, 1.5), "goal": (2.5, 2.5)})
    assert other.optimal_length is None
    assert main(["run", "--scen", str(scen), "--scen-index", "3", "--robot-radius", "0.35", "--obstacles", "0",
                 "--planner", "GridSearch", "--json"]) == 0


def test_scen_suite_rows_and_buckets(tmp_path):
    from ompl_checkreset.bench import sweep

    scen = DATA / "rooms_door1_24.map.scen"
    scs = scen_scenarios(scen, "0:3", overrides={"robot_radius": 0.35})
    rows = sweep("GridSearch", "check-and-reset", scs, "0", out=tmp_path)
    assert [r["scenario"] for r in rows] == [sc.name for sc in scs]
    for r, sc in zip(rows, scs, strict=True):
        assert r["status"] == "ok" and r["reached_goal"] and r["collisions"] == 0
        assert r["bucket"] == sc.bucket and r["optimal_length"] == sc.optimal_length
        assert math.isclose(r["path_over_optimal"], r["path_length"] / sc.optimal_length)
    table = bucket_markdown(rows)
    assert table.count("| check-and-reset | GridSearch |") == len({sc.bucket for sc in scs})
    assert "## Per bucket" in (tmp_path / "summary.md").read_text()
    # A refused problem (the default robot does not pass the 1-cell doors) counts as not accepted.
    wide = scen_scenarios(scen, "3", overrides={"robot_radius": 0.5})
    bad = sweep("GridSearch", "check-and-reset", wide, "0")
    if bad[0]["status"] == "error":
        assert "| 0 | 0 | 0 |" in bucket_markdown(bad)


def test_cli_scen_flags_need_scen(capsys):
    from ompl_checkreset.cli import main

    assert main(["bench", "--scen-lines", "0:3"]) == 2
    assert "scen_lines: needs --scen" in capsys.readouterr().err
    assert main(["bench", "--robot-radius", "0.3"]) == 2


# -- the step limit ------------------------------------------------------------------------


def test_a_big_open_world_warns_that_it_cannot_arrive():
    sc = build_scenario("default", overrides={"width": 4096, "height": 4096, "obstacle_count": 0})
    (w,) = [w for w in sc.warnings() if "max_steps" in w]
    assert "5000" in w and "5792 steps" in w and "--max-steps 11584" in w  # 4095 sqrt 2 = 5791.3
    assert not [w for w in sc.replace(max_steps=5792).warnings() if "max_steps" in w]


def test_the_shortest_path_bound_on_a_maze():
    m = maps.maze(41, 41, 3, corridor=1, wall=1)
    start, goal = maps.default_endpoints(m, 0.35)
    sc = Scenario(width=41, height=41, static_map=m, start=start, goal=goal, robot_radius=0.35, obstacle_count=0,
                  max_steps=5000)
    bound = shortest_path_bound(sc, start, goal, 0.125)
    assert bound > 2 * math.dist(start, goal)  # a maze winds
    r = run_episode(sc, "GridSearch")
    assert r.reached_goal and bound <= r.path_length + 1e-9  # a lower bound
    need = sc.steps_needed(bound)
    low = sc.replace(max_steps=need - 1)
    (w,) = step_limit_warnings(low, 0.125)
    assert f"{need} steps the shortest path through the map" in w
    assert step_limit_warnings(sc.replace(max_steps=need), 0.125) == []
    # No map: the straight line, among Scenario.warnings.
    assert step_limit_warnings(Scenario(obstacle_count=0), 0.125) == []
