"""Metric maps: a ROS map's scenario in metres (``units = "m"``) is the same episode as in cells."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from ompl_checkreset.episode import run_episode
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.scenario import Scenario, build_scenario, load_scenario
from ompl_checkreset.trace import Trace
from ompl_checkreset.units import MapFrame, scenario_to_cells, scenario_to_metres

DATA = Path(__file__).parent / "data"
RES, ORIGIN = 0.05, (-1.0, -2.0, 0.0)


def ros_map(folder: Path, resolution: float | None = RES, origin=ORIGIN) -> Path:
    """A 40 x 30 office: a wall across the middle with a gap; image row 0 is the top (largest y)."""
    img = np.full((30, 40), 254, np.uint8)
    img[14:16, 0:30] = 0
    Image.fromarray(img).save(folder / "office.pgm")
    lines = ["image: office.pgm", f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]", "negate: 0",
             "occupied_thresh: 0.65", "free_thresh: 0.196"]
    if resolution is not None:
        lines.append(f"resolution: {resolution}")
    (folder / "office.yaml").write_text("\n".join(lines) + "\n")
    return folder / "office.yaml"


# The same world in both units: cells, and the metres they are at 0.05 m per cell from (-1, -2).
CELLS = dict(obstacle_count=6, robot_radius=0.4, obstacle_radius=0.5, robot_speed=1.0, obstacle_speed=0.3,
             goal_tolerance=0.5, spawn_clearance=2.0, sensor_range=12.0, max_steps=300, start=(2.5, 2.5),
             goal=(35.5, 27.5))
METRES = dict(units="m", obstacle_count=6, robot_radius=0.02, obstacle_radius=0.025, robot_speed=0.05,
              obstacle_speed=0.015, goal_tolerance=0.025, spawn_clearance=0.1, sensor_range=0.6, max_steps=300,
              start=(-0.875, -1.875), goal=(0.775, -0.625))


@pytest.mark.parametrize("seed", [11, 12])
def test_same_world_in_cells_and_metres_is_the_same_episode(tmp_path, seed):
    path = ros_map(tmp_path)
    a = run_episode(build_scenario("default", map_file=path, overrides=dict(CELLS, seed=seed)))
    sm = build_scenario("default", map_file=path, overrides=dict(METRES, seed=seed))
    assert sm.in_cells().start == (2.5, 2.5) and sm.in_cells().robot_radius == pytest.approx(0.4)
    b = run_episode(sm)
    assert a.units == "cells" and b.units == "m"
    for name in ("outcome", "steps", "checks", "replans", "failed_plans", "fallback_steps", "collisions", "cost"):
        assert getattr(a, name) == getattr(b, name), name
    assert b.path_length == pytest.approx(a.path_length * RES)
    ta, tb = a.trace, b.trace
    assert tb.units == "m" and tb.resolution == RES and list(tb.origin) == list(ORIGIN)
    np.testing.assert_array_equal(ta.checks, tb.checks)
    np.testing.assert_allclose(tb.robot, ta.robot * RES + ORIGIN[:2], atol=1e-9)
    np.testing.assert_allclose(tb.obstacles, ta.obstacles * RES + ORIGIN[:2], atol=1e-9)
    np.testing.assert_allclose(tb.in_cells().robot, ta.robot, atol=1e-7)
    assert tb.robot_radius == pytest.approx(0.02) and tb.in_cells().robot_radius == pytest.approx(0.4)


def test_trace_in_metres_round_trips_and_old_traces_load_in_cells(tmp_path):
    path = ros_map(tmp_path)
    r = run_episode(build_scenario("default", map_file=path, overrides=dict(METRES, seed=3, max_steps=40)))
    r.trace.save(tmp_path / "m.npz")
    back = Trace.load(tmp_path / "m.npz")
    assert back.equals(r.trace) and back.units == "m" and back.frame == MapFrame(RES, ORIGIN)
    cells = back.in_cells()
    assert cells.units == "cells" and cells.resolution is None and cells.origin is None
    np.testing.assert_allclose(cells.to_metres(back.frame).robot, back.robot, atol=1e-9)
    # A trace in cells has neither array in its file, as every trace written before them.
    cells.save(tmp_path / "c.npz")
    old = Trace.load(tmp_path / "c.npz")
    assert old.units == "cells" and old.equals(cells)


def test_a_trace_with_resolution_but_no_origin_is_refused(tmp_path):
    path = ros_map(tmp_path)
    r = run_episode(build_scenario("default", map_file=path, overrides=dict(METRES, seed=3, max_steps=5)))
    arrays = {k: v for k, v in np.load(_saved(r.trace, tmp_path)).items() if k != "origin"}
    with (tmp_path / "bad.npz").open("wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(ConfigError, match="resolution and origin come together"):
        Trace.load(tmp_path / "bad.npz")


def _saved(trace: Trace, folder: Path) -> Path:
    trace.save(folder / "t.npz")
    return folder / "t.npz"


@settings(max_examples=60, deadline=None)
@given(st.floats(0.01, 2.0), st.floats(-50, 50), st.floats(-50, 50), st.floats(-math.pi, math.pi),
       st.lists(st.tuples(st.floats(0, 500), st.floats(0, 500)), min_size=1, max_size=5))
def test_points_round_trip_through_any_frame(res, ox, oy, yaw, points):
    f = MapFrame(res, (ox, oy, yaw))
    p = np.asarray(points)
    np.testing.assert_allclose(f.to_cells(f.to_metres(p)), p, atol=1e-6)
    # Distances scale by the resolution whatever the yaw.
    if len(p) > 1:
        m = f.to_metres(p)
        assert np.linalg.norm(m[1] - m[0]) == pytest.approx(res * np.linalg.norm(p[1] - p[0]), abs=1e-6)


def test_conversion_touches_every_length_speed_point_and_heading():
    f = MapFrame(0.5, (10.0, 20.0, math.pi / 2))
    m = dict(robot_radius=1.0, robot_speed=2.0, obstacle_radius_range=(0.5, 1.0), obstacle_speeds=(1.0, 1.5),
             start=(10.0, 21.0), start_heading=math.pi / 2, cost_per_length=4.0, robots=[{"start": (10, 20),
             "goal": (9.0, 20.0)}], obstacle_count=2, dt=1.0)
    c = scenario_to_cells(m, f)
    assert c["robot_radius"] == 2.0 and c["robot_speed"] == 4.0 and c["obstacle_radius_range"] == (1.0, 2.0)
    assert c["obstacle_speeds"] == (2.0, 3.0) and c["cost_per_length"] == 2.0 and c["obstacle_count"] == 2
    # The grid's +x is the map frame's +y (yaw 90 degrees): one metre along +y is 2 cells along the grid's x.
    assert c["start"] == pytest.approx((2.0, 0.0)) and c["start_heading"] == pytest.approx(0.0)
    assert c["robots"][0][0] == pytest.approx((0.0, 0.0)) and c["robots"][0][1] == pytest.approx((0.0, 2.0))
    back = scenario_to_metres(c, f)
    assert back["start"] == pytest.approx(m["start"]) and back["robot_radius"] == 1.0


def test_units_in_toml_and_the_default_endpoints_in_metres(tmp_path):
    ros_map(tmp_path)
    (tmp_path / "s.toml").write_text('map = "office.yaml"\nunits = "m"\nrobot_radius = 0.02\nobstacle_count = 0\n')
    sc = load_scenario(tmp_path / "s.toml")
    assert sc.units == "m" and sc.resolution == RES and sc.origin == ORIGIN
    # The default endpoints are cell centres near opposite corners, here given in metres.
    assert sc.start == (-0.975, -1.975) and sc.in_cells().start == (0.5, 0.5)
    assert sc.to_dict()["units"] == "m"


def test_bad_units_value():
    with pytest.raises(ConfigError, match=r"^units: must be one of cells, m, got 'metres'$"):
        Scenario(units="metres")


@pytest.mark.parametrize("how", ["movingai", "generated", "rows"])
def test_maps_in_cells_refuse_metres(how):
    with pytest.raises(ConfigError, match="^units: m needs a map with a resolution"):
        if how == "movingai":
            build_scenario("default", map_file=DATA / "maps" / "arena.map", overrides=dict(units="m"))
        elif how == "generated":
            build_scenario("maze", overrides=dict(units="m"))
        else:
            Scenario(width=4, height=4, static_map=np.zeros((4, 4), bool), start=(0.5, 0.5), goal=(3.5, 3.5),
                     obstacle_count=0, units="m")


def test_a_yaml_without_resolution_is_refused(tmp_path):
    path = ros_map(tmp_path, resolution=None)
    with pytest.raises(ConfigError, match="resolution"):
        build_scenario("default", map_file=path, overrides=dict(units="m"))


def test_errors_in_metres_say_they_were_checked_in_cells(tmp_path):
    path = ros_map(tmp_path)
    with pytest.raises(ConfigError, match=r"^start: .*\(in cells of 0\.05 m\)$"):
        build_scenario("default", map_file=path, overrides=dict(METRES, start=(-5.0, -5.0)))


def test_cli_units_m_json_is_in_metres(tmp_path, capsys):
    import json

    from ompl_checkreset.cli import main

    path = ros_map(tmp_path)
    assert main(["run", "--map", str(path), "--units", "m", "--robot-radius", "0.02", "--robot-speed", "0.05",
                 "--obstacles", "0", "--json", "--trace", str(tmp_path / "t.npz")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["units"] == "m" and out["reached_goal"]
    assert out["straight_line"] == pytest.approx(math.dist((-0.975, -1.975), (0.975, -0.525)))
    assert Trace.load(tmp_path / "t.npz").units == "m"
    assert main(["run", "--preset", "maze", "--units", "m"]) == 2
    assert "units: m needs a map with a resolution" in capsys.readouterr().err


def test_a_scenario_in_metres_survives_the_sweeps_plain_values(tmp_path):
    """``bench`` hands a worker ``Scenario.to_dict()``: a scenario in metres comes back the same."""
    from ompl_checkreset.scenario import scenario_from_dict

    sc = build_scenario("default", map_file=ros_map(tmp_path), overrides=dict(METRES, seed=2))
    back = scenario_from_dict({k: v for k, v in sc.to_dict().items() if v is not None})
    assert (back.units, back.resolution, back.origin, back.start) == ("m", RES, ORIGIN, sc.start)
    assert back.in_cells().start == sc.in_cells().start == (2.5, 2.5)
