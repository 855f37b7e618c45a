"""build_scenario: the rules that combine a preset or TOML file, map files and overrides (the CLI's and bench's)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from assertions import config_error

from ompl_checkreset import maps
from ompl_checkreset.bench import resolve_scenario
from ompl_checkreset.scenario import Scenario, build_scenario, generated, load_scenario, preset, with_map

DATA = Path(__file__).parent / "data"
MAPS = DATA / "maps"


def same(a: Scenario, b: Scenario) -> bool:
    return a.to_dict() == b.to_dict()


def test_a_preset_alone_is_the_preset():
    assert same(build_scenario(), preset("default"))
    for name in ("paper", "dense", "maze", "rooms"):
        assert same(build_scenario(name), preset(name)), name


def test_overrides_are_applied_and_not_changed():
    overrides = {"seed": 4, "obstacle_count": 7, "start": (1.5, 2.5)}
    sc = build_scenario("dense", overrides=overrides)
    assert same(sc, preset("dense", seed=4, obstacle_count=7, start=(1.5, 2.5)))
    assert overrides == {"seed": 4, "obstacle_count": 7, "start": (1.5, 2.5)}


def test_a_resized_world_keeps_the_goal_in_the_far_corner():
    sc = build_scenario("dense", overrides={"width": 30, "height": 20})
    assert (sc.width, sc.height, sc.goal) == (30, 20, (29.5, 19.5))
    assert build_scenario("dense", overrides={"width": 30}).goal == (29.5, 99.5)
    assert build_scenario("dense", overrides={"width": 30, "goal": (3.5, 4.5)}).goal == (3.5, 4.5)


def test_a_generated_preset_is_generated_at_the_size_and_map_seed_asked_for():
    sc = build_scenario("maze", map_seed=2, overrides={"width": 64, "height": 40, "seed": 5})
    ref = generated("maze", width=64, height=40, map_seed=2)
    assert np.array_equal(sc.blocked, ref.blocked)
    assert (sc.start, sc.goal, sc.seed) == (ref.start, ref.goal, 5)  # the goal is the map's, not the corner
    assert not np.array_equal(sc.blocked, build_scenario("maze", overrides={"width": 64, "height": 40}).blocked)


def test_a_toml_file_takes_the_place_of_the_preset():
    walls = DATA / "walls.toml"
    assert same(build_scenario("dense", scenario_file=walls), load_scenario(walls))
    assert build_scenario(scenario_file=walls, overrides={"seed": 8}).seed == 8


def test_a_map_file_sets_the_map_size_and_endpoints():
    sc = build_scenario(map_file=MAPS / "arena.map", overrides={"obstacle_count": 6})
    assert same(sc, preset("default", **with_map({"obstacle_count": 6}, MAPS / "arena.map")))
    assert (sc.name, sc.width, sc.height) == ("arena", 64, 48)
    assert (sc.start, sc.goal) == maps.default_endpoints(sc.blocked)
    given = build_scenario(map_file=MAPS / "arena.map", overrides={"start": (2.5, 2.5)})
    assert given.start == (2.5, 2.5) and given.goal == sc.goal


def test_a_scen_line_gives_start_and_goal_on_the_map_it_names():
    entry = maps.read_movingai_scen(MAPS / "arena.scen")[1]
    sc = build_scenario(scen_file=MAPS / "arena.scen", scen_index=1)
    assert (sc.start, sc.goal) == entry.endpoints()
    assert np.array_equal(sc.blocked, maps.read_movingai_map(MAPS / "arena.map"))
    first = build_scenario(scen_file=MAPS / "arena.scen", map_file=MAPS / "arena.map")
    assert (first.start, first.goal) == maps.read_movingai_scen(MAPS / "arena.scen")[0].endpoints()
    kept = build_scenario(scen_file=MAPS / "arena.scen", scen_index=1, overrides={"goal": (60.5, 40.5)})
    assert (kept.start, kept.goal) == (entry.endpoints()[0], (60.5, 40.5))


@pytest.mark.parametrize(("field", "kwargs"), [
    ("preset", dict(name="nope")),
    ("scen_index", dict(scen_index=1)),
    ("map_seed", dict(name="dense", map_seed=3)),
    ("map_seed", dict(name="maze", scenario_file=DATA / "walls.toml", map_seed=3)),
    ("map_seed", dict(name="maze", map_seed=-1)),
    ("width", dict(name="maze", overrides={"width": 4})),
    ("width", dict(map_file=MAPS / "arena.map", overrides={"width": 100})),
    ("width", dict(scen_file=MAPS / "arena.scen", overrides={"height": 100})),
    ("width", dict(scenario_file=DATA / "walls.toml", overrides={"width": 20})),
    ("scen_index", dict(scen_file=MAPS / "arena.scen", scen_index=5)),
    ("map", dict(map_file=MAPS / "nope.map")),
    ("obstacle_count", dict(overrides={"obstacle_count": -1})),
])
def test_bad_requests_name_the_field(field, kwargs):
    kwargs = dict(kwargs)
    name = kwargs.pop("name", "default")
    config_error(field, build_scenario, name, **kwargs)


def test_messages_are_the_clis():
    assert str(config_error("scen_index", build_scenario, scen_index=0)) == "scen_index: needs --scen FILE.scen"
    assert "leave out --width and --height" in str(
        config_error("width", build_scenario, map_file=MAPS / "arena.map", overrides={"width": 9}))
    assert str(config_error("width", build_scenario, scenario_file=DATA / "walls.toml", overrides={"width": 20})
               ) == "width: cannot resize a scenario with a static map"


def test_bench_resolves_its_scenarios_with_it():
    assert same(resolve_scenario("dense"), build_scenario("dense"))
    assert same(resolve_scenario(str(DATA / "walls.toml")), build_scenario(scenario_file=DATA / "walls.toml"))
    assert same(resolve_scenario(str(MAPS / "arena.map")), build_scenario(map_file=MAPS / "arena.map"))
    config_error("scenarios", resolve_scenario, "arena.png")
