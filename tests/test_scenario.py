"""Scenarios: presets, validation (ConfigError naming the field), TOML files, warnings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from assertions import config_error

from ompl_checkreset import PRESETS, Scenario, load_scenario, preset
from ompl_checkreset.scenario import scenario_from_dict


def small(**kw) -> Scenario:
    base = dict(width=20, height=10, start=(0.5, 0.5), goal=(19.5, 9.5), obstacle_count=3)
    base.update(kw)
    return Scenario(**base)


# -- presets ------------------------------------------------------------------------


def test_presets_exist():
    assert {"default", "paper", "dense"} <= set(PRESETS)
    for name in ("default", "paper", "dense"):
        sc = preset(name)
        assert isinstance(sc, Scenario)
        assert sc.name == name
        assert isinstance(PRESETS[name][1], str) and PRESETS[name][1]


def test_paper_preset_values():
    sc = preset("paper")
    assert (sc.width, sc.height) == (500, 500)
    assert sc.obstacle_count == 50
    assert sc.footprint == "square"
    assert sc.obstacle_motion == "random-walk"
    assert sc.start == (0.5, 0.5) and sc.goal == (499.5, 499.5)
    assert sc.robot_speed == 1.0 and sc.obstacle_speed == 0.5
    assert sc.robot_radius == 0.5 and sc.obstacle_radius == 0.5
    assert sc.static_map is None
    assert not sc.blocked.any() and sc.blocked.shape == (500, 500)
    assert sc.straight_line == pytest.approx(499 * math.sqrt(2))


def test_dense_and_default_presets():
    d = preset("dense")
    assert (d.width, d.height, d.obstacle_count) == (100, 100, 80)
    assert d.obstacle_speed == 0.5 * d.robot_speed
    assert d.goal == (99.5, 99.5)
    default = preset("default")
    assert default.footprint == "disc"
    assert (default.width, default.height, default.obstacle_count) == (500, 500, 50)


def test_preset_overrides_and_revalidation():
    sc = preset("paper", seed=7, obstacle_count=3)
    assert sc.seed == 7 and sc.obstacle_count == 3 and sc.footprint == "square"
    config_error("obstacle_count", preset, "paper", obstacle_count=-1)
    config_error("bogus", preset, "paper", bogus=1)


def test_unknown_preset():
    err = config_error("preset", preset, "nope")
    assert "paper" in str(err)


def test_replace_validates_again():
    sc = preset("dense")
    assert sc.replace(seed=3).seed == 3
    config_error("robot_speed", sc.replace, robot_speed=0)
    config_error("not_a_field", sc.replace, not_a_field=1)
    # The original is untouched (frozen).
    assert sc.seed == 0
    with pytest.raises(AttributeError):
        sc.seed = 5  # type: ignore[misc]


# -- validation ---------------------------------------------------------------------


@pytest.mark.parametrize("field", ["width", "height"])
@pytest.mark.parametrize("value", [0, -1, -100])
def test_non_positive_size(field, value):
    config_error(field, small, **{field: value})


@pytest.mark.parametrize("field", ["width", "height"])
@pytest.mark.parametrize("value", [2.5, "ten", None, True])
def test_non_integer_size(field, value):
    config_error(field, small, **{field: value})


def test_integral_float_size_is_accepted():
    sc = small(width=20.0)
    assert sc.width == 20 and isinstance(sc.width, int)


@pytest.mark.parametrize("value", [0, 0.0, -1.0, float("nan"), float("inf"), "fast"])
def test_bad_robot_speed(value):
    config_error("robot_speed", small, robot_speed=value)


@pytest.mark.parametrize("value", [-0.5, -1e-9, float("nan"), float("inf"), "slow"])
def test_bad_obstacle_speed(value):
    config_error("obstacle_speed", small, obstacle_speed=value)


def test_static_obstacles_are_allowed():
    assert small(obstacle_speed=0).obstacle_speed == 0.0


@pytest.mark.parametrize("value", [0, -1.0, float("nan"), float("inf")])
def test_bad_dt(value):
    config_error("dt", small, dt=value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("robot_radius", -0.1),
        ("obstacle_radius", -0.1),
        ("goal_tolerance", -1),
        ("sensor_range", 0),
        ("sensor_range", float("nan")),
        ("spawn_clearance", -1),
        ("obstacle_count", -1),
        ("obstacle_count", 2.5),
        ("max_steps", 0),
        ("seed", -1),
        ("seed", "abc"),
    ],
)
def test_other_bad_numbers(field, value):
    config_error(field, small, **{field: value})


def test_sensor_range_may_be_infinite():
    assert small(sensor_range=math.inf).sensor_range == math.inf


@pytest.mark.parametrize("value", ["hexagon", "Disc", "", None])
def test_unknown_footprint(value):
    err = config_error("footprint", small, footprint=value)
    assert "disc" in str(err) and "square" in str(err)


@pytest.mark.parametrize("value", ["teleport", "random_walk", "", None])
def test_unknown_motion(value):
    err = config_error("obstacle_motion", small, obstacle_motion=value)
    assert "random-walk" in str(err) and "bounce" in str(err)


@pytest.mark.parametrize("field", ["start", "goal"])
@pytest.mark.parametrize(
    "value",
    [(-1.0, 5.0), (5.0, -1.0), (20.5, 5.0), (5.0, 10.0), (0.2, 5.0), (19.7, 5.0), (5.0, 9.6)],
)
def test_start_goal_out_of_bounds(field, value):
    config_error(field, small, **{field: value})


@pytest.mark.parametrize("field", ["start", "goal"])
@pytest.mark.parametrize("value", [(1.0,), (1, 2, 3), "ab", None, (float("nan"), 1.0), (1.0, float("inf"))])
def test_start_goal_malformed(field, value):
    config_error(field, small, **{field: value})


def test_start_goal_on_the_border_is_allowed():
    sc = small(start=(0.5, 0.5), goal=(19.5, 9.5))
    assert sc.start == (0.5, 0.5) and sc.goal == (19.5, 9.5)


def walls(h=10, w=20) -> np.ndarray:
    m = np.zeros((h, w), dtype=bool)
    m[5, 3:12] = True  # y in [5, 6), x in [3, 12)
    return m


@pytest.mark.parametrize("field", ["start", "goal"])
@pytest.mark.parametrize("value", [(5.5, 5.5), (3.2, 5.5), (11.9, 5.0), (7.0, 4.7), (2.7, 5.5)])
def test_start_goal_in_or_too_close_to_a_static_cell(field, value):
    other = "goal" if field == "start" else "start"
    other_value = (19.5, 9.5) if other == "goal" else (0.5, 0.5)
    config_error(field, Scenario, width=20, height=10, static_map=walls(),
                 **{field: value, other: other_value}, obstacle_count=0)


def test_start_touching_a_static_cell_is_allowed():
    # The disc at (7, 4.5) touches the wall's lower edge y = 5: not an overlap.
    sc = Scenario(width=20, height=10, static_map=walls(), start=(7.0, 4.5), goal=(19.5, 9.5), obstacle_count=0)
    assert sc.start == (7.0, 4.5)


@pytest.mark.parametrize("shape", [(20, 10), (10, 19), (11, 20), (10,), (0, 0)])
def test_static_map_wrong_shape(shape):
    err = config_error("static_map", small, static_map=np.zeros(shape, dtype=bool))
    assert "(10, 20)" in str(err)


def test_static_map_wrong_dtype():
    config_error("static_map", small, static_map=np.zeros((10, 20), dtype=int))


def test_static_map_is_copied_and_read_only():
    m = walls()
    sc = small(static_map=m, goal=(19.5, 9.5))
    m[0, 5] = True
    assert not sc.static_map[0, 5]
    assert not sc.static_map.flags.writeable
    np.testing.assert_array_equal(sc.blocked, walls())


# -- warnings ---------------------------------------------------------------------


@pytest.mark.parametrize("speed, warns", [(0.0, False), (0.5, False), (0.999, False), (1.0, True), (2.5, True)])
def test_warning_when_obstacles_as_fast_as_robot(speed, warns):
    w = small(obstacle_speed=speed, robot_speed=1.0).warnings()
    assert isinstance(w, list)
    if warns:
        assert len(w) == 1 and "obstacle_speed" in w[0] and "robot_speed" in w[0]
    else:
        assert w == []


def test_paper_preset_has_no_warnings():
    assert preset("paper").warnings() == []
    assert preset("dense").warnings() == []


# -- TOML -------------------------------------------------------------------------


def test_load_toml_with_overrides_and_static_map(data_dir):
    sc = load_scenario(data_dir / "walls.toml")
    assert (sc.width, sc.height) == (12, 8)  # taken from the map
    assert sc.seed == 4 and sc.obstacle_count == 3 and sc.obstacle_motion == "bounce"
    assert sc.obstacle_speed == 0.25 and sc.max_steps == 300 and sc.spawn_clearance == 1.0
    assert sc.sensor_range == math.inf
    assert sc.start == (0.5, 0.5) and sc.goal == (11.5, 7.5)
    # Unset fields come from the named preset.
    assert sc.footprint == preset("dense").footprint and sc.robot_speed == 1.0
    m = sc.static_map
    assert m.shape == (8, 12) and m.dtype == bool
    # Row i is y in [i, i+1); column j is x in [j, j+1).
    expected = np.zeros((8, 12), dtype=bool)
    expected[2:4, 6] = True
    expected[4, 0:7] = True
    expected[7, 8] = True  # '@' counts as blocked
    np.testing.assert_array_equal(m, expected)


def test_loaded_toml_scenario_runs_safely(data_dir):
    from independent_audit import audit_trace

    from ompl_checkreset import run_episode

    sc = load_scenario(data_dir / "walls.toml")
    result = run_episode(sc)
    assert result.reached_goal and result.collisions == 0
    rep = audit_trace(result.trace)
    assert rep.clean, rep.describe()


def test_load_toml_scenario_table(data_dir):
    sc = load_scenario(data_dir / "table.toml")
    assert sc.name == "paper" and sc.seed == 9 and sc.obstacle_count == 7 and sc.footprint == "square"


def test_load_toml_str_path(data_dir):
    assert load_scenario(str(data_dir / "table.toml")).seed == 9


def test_to_dict_round_trips_through_scenario_from_dict(data_dir):
    sc = load_scenario(data_dir / "walls.toml")
    d = sc.to_dict()
    assert d["static_map"][7] == "........#..."
    d.pop("name")  # covered by test_toml_name_field
    back = scenario_from_dict(d | {"preset": "default"})
    assert back.to_dict() == d | {"name": "default"}


def test_toml_name_field(tmp_path):
    # `name` is a Scenario field, so a scenario file may set it.
    p = tmp_path / "named.toml"
    p.write_text('preset = "dense"\nname = "my-run"\nseed = 2\n')
    sc = load_scenario(p)
    assert sc.name == "my-run" and sc.seed == 2 and sc.width == 100


def test_preset_name_override():
    sc = preset("paper", name="mine", seed=1)
    assert sc.name == "mine" and sc.footprint == "square"


def test_toml_goal_in_static_cell(data_dir):
    err = config_error("goal", load_scenario, data_dir / "goal_in_wall.toml")
    assert "static" in str(err) or "blocked" in str(err)


def test_malformed_toml(data_dir):
    err = config_error("scenario", load_scenario, data_dir / "malformed.toml")
    assert "malformed.toml" in str(err)


def test_unknown_key_in_toml(data_dir):
    err = config_error("obstacle_cuont", load_scenario, data_dir / "unknown_key.toml")
    assert "obstacle_count" in str(err)  # lists the allowed names


def test_missing_toml_file(tmp_path):
    config_error("scenario", load_scenario, tmp_path / "nope.toml")


def test_toml_path_is_a_directory(tmp_path):
    config_error("scenario", load_scenario, tmp_path)


def test_toml_file_not_utf8(tmp_path):
    p = tmp_path / "binary.toml"
    p.write_bytes(b"\xff\xfe\x00seed = 3\n")
    config_error("scenario", load_scenario, p)


@pytest.mark.parametrize(
    "text, field",
    [
        ('width = "wide"\n', "width"),
        ("seed = -3\n", "seed"),
        ("seed = 1.5\n", "seed"),
        ('footprint = "circle"\n', "footprint"),
        ('obstacle_motion = "jump"\n', "obstacle_motion"),
        ("robot_speed = 0\n", "robot_speed"),
        ("obstacle_speed = -0.5\n", "obstacle_speed"),
        ("dt = 0\n", "dt"),
        ("start = [1.0]\n", "start"),
        ('goal = "corner"\n', "goal"),
        ("preset = 3\n", "preset"),
        ('preset = "huge"\n', "preset"),
        ("[extra]\nx = 1\n", "extra"),
        ('static_map = "#.#"\n', "static_map"),
        ('static_map = []\n', "static_map"),
        ('static_map = ["...", ".."]\n', "static_map"),
        ('static_map = ["..x", "..."]\n', "static_map"),
        ('static_map = [1, 2]\n', "static_map"),
        ('width = 7\nheight = 2\nstart = [0.5, 0.5]\ngoal = [2.5, 1.5]\nstatic_map = ["...", "..."]\n',
         "static_map"),
    ],
)
def test_bad_toml_values_name_the_field(tmp_path, text, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    config_error(field, load_scenario, p)


def test_toml_static_map_start_in_wall(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('start = [1.5, 0.5]\ngoal = [2.5, 2.5]\nstatic_map = [".#.", "...", "..."]\n')
    config_error("start", load_scenario, p)


def test_toml_static_map_defaults_goal_from_preset(tmp_path):
    # A small map with the default preset's far goal: the goal is out of bounds.
    p = tmp_path / "s.toml"
    p.write_text('static_map = ["....", "....", "...."]\n')
    config_error("goal", load_scenario, p)
