"""Maps in scenarios: --map, --scen, TOML `map =`, the generated presets, connectivity errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset import maps
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.scenario import generated, with_map
from ompl_checkreset.world import World

DATA = Path(__file__).parent / "data" / "maps"


def cli(*argv: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", *argv], capture_output=True, text=True,
                          timeout=timeout)


def test_run_on_a_moving_ai_map(tmp_path):
    trace_file = tmp_path / "t.npz"
    res = cli("run", "--map", str(DATA / "arena.map"), "--obstacles", "6", "--seed", "2", "--json",
              "--trace", str(trace_file))
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["scenario"] == "arena" and s["reached_goal"] and s["collisions"] == 0
    trace = ocr.Trace.load(trace_file)
    grid = maps.read_movingai_map(DATA / "arena.map")
    start, goal = maps.default_endpoints(grid)
    assert np.allclose(trace.robot[0], start)
    assert np.hypot(*(trace.robot[-1] - np.asarray(goal))) <= 0.5 + 1e-9
    # The independent auditor also sees no contact with the map or an obstacle.
    rep = audit_trace(trace)
    assert rep.clean, rep


def test_scen_line_gives_start_and_goal(tmp_path):
    trace_file = tmp_path / "t.npz"
    # Line 1 names its map "maps/arena.map", relative to a benchmark root: found beside the .scen.
    res = cli("run", "--scen", str(DATA / "arena.scen"), "--scen-index", "1", "--obstacles", "4", "--json",
              "--trace", str(trace_file))
    assert res.returncode == 0, res.stderr
    entry = maps.read_movingai_scen(DATA / "arena.scen")[1]
    trace = ocr.Trace.load(trace_file)
    assert np.allclose(trace.robot[0], (entry.start[0] + 0.5, entry.start[1] + 0.5))
    assert json.loads(res.stdout)["reached_goal"]
    assert np.hypot(*(trace.robot[-1] - (entry.goal[0] + 0.5, entry.goal[1] + 0.5))) <= 0.5 + 1e-9


def test_toml_map_is_relative_to_the_toml_file():
    sc = ocr.load_scenario(DATA / "arena.toml")
    assert (sc.width, sc.height) == (64, 48)
    assert np.array_equal(sc.blocked, maps.read_movingai_map(DATA / "arena.map"))
    assert sc.obstacle_count == 6 and sc.seed == 4


@pytest.mark.parametrize("argv, field", [
    (["--map", str(DATA / "split.map"), "--start", "2", "2", "--goal", "60", "40"], "map: start"),
    (["--map", str(DATA / "nope.map")], "map: cannot read"),
    (["--map", str(DATA / "bad_char.map")], "map:"),
    (["--map", str(DATA / "arena.map"), "--width", "100"], "width"),
    (["--scen", str(DATA / "arena.scen"), "--scen-index", "5"], "scen_index"),
    (["--scen-index", "1"], "scen_index"),
    (["--map-seed", "3"], "map_seed"),
    (["--preset", "maze", "--map-seed", "-1"], "map_seed"),
    (["--preset", "maze", "--width", "4"], "width"),
])
def test_bad_map_input_is_one_line_before_any_simulation(argv, field):
    res = cli("run", *argv, timeout=60)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in res.stderr


def test_disconnected_start_and_goal_raise_from_run_episode():
    sc = ocr.preset("default", **with_map({"start": (2.5, 2.5), "goal": (60.5, 40.5)}, DATA / "split.map"),
                    obstacle_count=3)
    with pytest.raises(ConfigError, match="not connected"):
        ocr.run_episode(sc)


@pytest.mark.parametrize("kind", ["maze", "rooms"])
def test_generated_presets_are_deterministic_connected_and_movers_start_free(kind):
    a, b = ocr.preset(kind), ocr.preset(kind, seed=9)
    assert np.array_equal(a.blocked, b.blocked)  # the episode seed moves obstacles, not walls
    other = generated(kind, map_seed=1)
    assert not np.array_equal(a.blocked, other.blocked)
    maps.check_connected(a.blocked, a.start, a.goal)
    resized = ocr.preset(kind, width=64, height=40)
    assert resized.blocked.shape == (40, 64)
    world = World(a, np.random.default_rng(0))
    cells = np.floor(world.positions).astype(int)
    assert not a.blocked[cells[:, 1], cells[:, 0]].any()


def test_maze_preset_episode_reaches_the_goal_without_collisions():
    r = ocr.run_episode(ocr.preset("maze", seed=1))
    assert r.reached_goal and r.collisions == 0
    # A maze path is much longer than the straight line: the planner went through the corridors.
    assert r.path_length > 1.5 * r.straight_line
    rep = audit_trace(r.trace)
    assert rep.clean, rep


def test_bench_takes_map_files(tmp_path):
    from ompl_checkreset.bench import sweep

    rows = sweep("RRTConnect", scenarios=[str(DATA / "arena.map")], seeds="0:2")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert all(r["scenario_name"] == "arena" for r in rows)
