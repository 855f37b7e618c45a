"""Static maps: Moving AI and ROS readers, generators, default endpoints, connectivity."""

from __future__ import annotations

import inspect
import math
import shutil
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from assertions import config_error
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from ompl_checkreset import ConfigError, Scenario
from ompl_checkreset.episode import run_episode
from ompl_checkreset.geometry import discs_hit_static, segments_hit_static, static_raster
from ompl_checkreset.maps import (
    GridMap,
    ScenEntry,
    check_connected,
    default_endpoints,
    load_map,
    maze,
    min_passage_width,
    read_movingai_map,
    read_movingai_scen,
    read_ros_map,
    rooms,
    ros_occupancy,
    select_scen,
)
from ompl_checkreset.planning import PlannerConfig, PlanningProblem, solve

DATA = Path(__file__).resolve().parent / "data" / "maps"

SMALL = np.array(
    [
        [0, 0, 1, 0, 0],
        [1, 1, 0, 1, 0],
        [0, 0, 0, 0, 0],
    ],
    dtype=bool,
)
# tests/data/maps/trinary.pgm, image rows top to bottom (make_data.py), and what ROS
# publishes for it with occupied_thresh 0.6, free_thresh 0.2.
TRINARY_PIXELS = np.array([[0, 254, 204, 101], [102, 205, 255, 128], [254, 254, 0, 254]], dtype=np.uint8)
TRINARY_IMAGE_ORDER = np.array([[100, 0, -1, 100], [-1, 0, 0, -1], [0, 0, 100, 0]])


# -- an independent model of the planner's free space ----------------------------------


def robot_free(blocked: np.ndarray, radius: float = 0.5, margin: float = 0.125) -> np.ndarray:
    """Free sub-cells (k = 2) that hold a robot centre in [radius, side - radius]; radius 0.5 only."""
    assert radius == 0.5
    free = ~static_raster(blocked, radius, 2, margin)
    # Sub-cell 0 is [0, 0.5): no centre at x >= 0.5 maps to it (floor(2 x) >= 1).
    free[0, :] = False
    free[:, 0] = False
    return free


def flood(free: np.ndarray, seed_rc: tuple[int, int], diagonal: bool = True) -> np.ndarray:
    """Breadth-first fill of ``free`` from ``seed_rc``, 8-connected (4 without ``diagonal``)."""
    seen = np.zeros_like(free)
    if not free[seed_rc]:
        return seen
    seen[seed_rc] = True
    todo = deque([seed_rc])
    h, w = free.shape
    while todo:
        r, c = todo.popleft()
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if dr and dc and not diagonal:
                    continue
                if 0 <= rr < h and 0 <= cc < w and free[rr, cc] and not seen[rr, cc]:
                    seen[rr, cc] = True
                    todo.append((rr, cc))
    return seen


def sub_cell(p: tuple[float, float], blocked: np.ndarray) -> tuple[int, int]:
    h, w = blocked.shape
    return min(int(p[1] * 2), 2 * h - 1), min(int(p[0] * 2), 2 * w - 1)


def runs(line: np.ndarray) -> list[int]:
    """Lengths of the maximal runs of True in a 1-D bool array."""
    padded = np.concatenate([[False], line, [False]]).astype(np.int8)
    d = np.diff(padded)
    return list(np.flatnonzero(d == -1) - np.flatnonzero(d == 1))


def min_free_run(blocked: np.ndarray) -> int:
    free = ~blocked
    lengths = [n for row in free for n in runs(row)] + [n for col in free.T for n in runs(col)]
    return min(lengths)


# -- Moving AI .map ----------------------------------------------------------------


def test_movingai_map_exact_array():
    m = read_movingai_map(DATA / "small.map")
    assert m.dtype == bool
    np.testing.assert_array_equal(m, SMALL)
    # Moving AI cell (x, y) = (2, 0) is '@': array [y, x], file row 0 = y in [0, 1).
    assert m[0, 2] and not m[2, 0]


@pytest.mark.parametrize("name", ["crlf.map", "trailing.map", "swapped.map"])
def test_movingai_map_variants_parse_the_same(name):
    np.testing.assert_array_equal(read_movingai_map(DATA / name), SMALL)


def test_crlf_file_really_has_crlf():
    assert b"\r\n" in (DATA / "crlf.map").read_bytes()


@pytest.mark.parametrize(
    "name, where, words",
    [
        ("bad_header.map", "line 1:", ["type octile", "type grid"]),
        ("empty.map", "line 1:", ["type octile"]),
        ("bad_height.map", "line 2:", ["height", "positive integer", "'three'"]),
        ("no_map_line.map", "line 4:", ["'map'"]),
        ("few_rows.map", "line 8:", ["4 map rows", "after 3"]),
        ("bad_char.map", "line 6, column 3:", ["'x'", "allowed"]),
        ("short_row.map", "line 7:", ["4 characters", "width is 5"]),
        ("long_row.map", "line 5:", ["6 characters", "width is 5"]),
    ],
)
def test_malformed_movingai_map(name, where, words):
    err = config_error("map", read_movingai_map, DATA / name)
    assert where in str(err)
    for w in words:
        assert w in str(err)


def test_unreadable_map_files_are_config_errors(tmp_path):
    config_error("map", read_movingai_map, tmp_path / "nope.map")
    config_error("map", load_map, tmp_path)  # a directory: no suffix
    (tmp_path / "dir.map").mkdir()
    config_error("map", load_map, tmp_path / "dir.map")
    (tmp_path / "binary.map").write_bytes(b"type octile\nheight 1\nwidth 1\nmap\n\xff\n")
    assert "not a text file" in str(config_error("map", load_map, tmp_path / "binary.map"))


# -- Moving AI .scen ---------------------------------------------------------------


def test_scen_entries_exact():
    entries = read_movingai_scen(DATA / "small.scen")
    assert entries == [
        ScenEntry(0, "small.map", 5, 3, (0, 0), (4, 2), 4.82842712),
        ScenEntry(1, "maps/small.map", 5, 3, (4, 0), (0, 2), 4.82842712),
    ]
    assert entries[0].endpoints() == ((0.5, 0.5), (4.5, 2.5))
    assert entries[1].endpoints() == ((4.5, 0.5), (0.5, 2.5))
    # The scenario's cells are passable cells of its map.
    m = read_movingai_map(DATA / "small.map")
    for e in entries:
        assert not m[e.start[1], e.start[0]] and not m[e.goal[1], e.goal[0]]


def test_scen_version_1_0_and_spaces():
    assert read_movingai_scen(DATA / "version10.scen") == [ScenEntry(3, "small.map", 5, 3, (0, 2), (4, 2), 4.0)]


@pytest.mark.parametrize(
    "name, where, word",
    [
        ("bad_version.scen", "line 1:", "version 1"),
        ("bad_fields.scen", "line 4:", "got 8"),
        ("bad_number.scen", "line 2:", "integers"),
        ("bad_bounds.scen", "line 2:", "start (5, 0)"),
        ("bad_length.scen", "line 2:", "optimal length"),
    ],
)
def test_malformed_scen(name, where, word):
    err = config_error("scen", read_movingai_scen, DATA / name)
    assert where in str(err) and word in str(err)


def test_unreadable_scen(tmp_path):
    config_error("scen", read_movingai_scen, tmp_path / "missing.scen")
    (tmp_path / "empty.scen").write_text("")
    assert "version 1" in str(config_error("scen", read_movingai_scen, tmp_path / "empty.scen"))


def test_select_scen():
    entries = read_movingai_scen(DATA / "small.scen")
    assert select_scen(entries, 1, SMALL) is entries[1]
    assert "[0, 1]" in str(config_error("scen_index", select_scen, entries, 2))
    config_error("scen_index", select_scen, entries, -1)
    config_error("scen_index", select_scen, entries, True)
    config_error("scen_index", select_scen, [], 0)
    err = config_error("scen", select_scen, entries, 0, np.zeros((4, 5), dtype=bool))
    assert "5 x 3" in str(err) and "5 x 4" in str(err)


def test_scen_on_its_map_connectivity():
    grid = load_map(DATA / "walls.map")
    entries = read_movingai_scen(DATA / "walls.scen")
    through_gap = select_scen(entries, 0, grid.blocked)
    check_connected(grid.blocked, *through_gap.endpoints())  # a 3-wide gap: open
    err = config_error("map", check_connected, grid.blocked, *select_scen(entries, 1, grid.blocked).endpoints())
    assert "start (1.5, 1.5) and goal (1.5, 9.5) are not connected" in str(err)  # only a 1-wide gap
    err = config_error("goal", check_connected, grid.blocked, *select_scen(entries, 2, grid.blocked).endpoints())
    assert "(7.5, 0.5)" in str(err) and "blocked" in str(err)


# -- ROS map_server ----------------------------------------------------------------


def test_ros_trinary_exact_and_flipped():
    grid = read_ros_map(DATA / "trinary.yaml")
    assert isinstance(grid, GridMap)
    assert (grid.height, grid.width) == (3, 4)
    assert grid.resolution == 0.05 and grid.origin == (-1.0, 2.5, 0.0) and grid.name == "trinary"
    expected = (TRINARY_IMAGE_ORDER != 0)[::-1]  # occupied and unknown blocked; image row 0 = top
    np.testing.assert_array_equal(grid.blocked, expected)
    # The image's top-left pixel (0 = black = occupied) is the array's top row, height - 1.
    assert TRINARY_PIXELS[0, 0] == 0 and grid.blocked[grid.height - 1, 0]
    # The image's bottom-left pixel (254 = free) is array row 0.
    assert TRINARY_PIXELS[-1, 0] == 254 and not grid.blocked[0, 0]


def test_ros_occupancy_thresholds_are_strict():
    occ = ros_occupancy(TRINARY_PIXELS, occupied_thresh=0.6, free_thresh=0.2)
    assert occ.dtype == np.int8
    np.testing.assert_array_equal(occ, TRINARY_IMAGE_ORDER[::-1])
    top = occ[-1]  # image row 0
    assert top[2] == -1  # 204: p == free_thresh exactly is not free
    assert top[3] == 100  # 101: p just above occupied_thresh
    assert occ[1, 0] == -1  # 102: p == occupied_thresh exactly is not occupied
    assert occ[1, 1] == 0  # 205: p just below free_thresh


def test_ros_png_same_as_pgm():
    np.testing.assert_array_equal(read_ros_map(DATA / "png.yaml").blocked, read_ros_map(DATA / "trinary.yaml").blocked)


def test_ros_negate():
    grid = read_ros_map(DATA / "negate.yaml")
    # p = value / 255: black (0) is free, white (254, 255) occupied, 101 / 102 / 128 unknown.
    image_order = np.array([[0, 1, 1, 1], [1, 1, 1, 1], [1, 1, 0, 1]], dtype=bool)
    np.testing.assert_array_equal(grid.blocked, image_order[::-1])
    occ = ros_occupancy(TRINARY_PIXELS, negate=True, occupied_thresh=0.6, free_thresh=0.2)[::-1]
    np.testing.assert_array_equal(occ, [[0, 100, 100, -1], [-1, 100, 100, -1], [100, 100, 0, 100]])


def test_ros_scale_mode():
    occ = ros_occupancy(TRINARY_PIXELS, mode="scale", occupied_thresh=0.6, free_thresh=0.2)[::-1]
    # Between the thresholds: int(99 * (p - free) / (occupied - free)); 204 (p = free) gives 0, i.e. free.
    np.testing.assert_array_equal(occ, [[100, 0, 0, 100], [99, 0, 0, 73], [0, 0, 100, 0]])
    np.testing.assert_array_equal(read_ros_map(DATA / "scale.yaml").blocked, (occ != 0)[::-1])


def test_ros_rgb_is_a_plain_mean_of_channels():
    rgb = np.asarray(Image.open(DATA / "rgb.png"))
    occ = ros_occupancy(rgb, occupied_thresh=0.65, free_thresh=0.196)[::-1]
    # (255, 255, 0): mean 170, p = 1/3: unknown (its luma, 226, would be free); (0, 0, 255): mean 85, occupied.
    np.testing.assert_array_equal(occ, [[-1, 100], [0, 100]])
    np.testing.assert_array_equal(read_ros_map(DATA / "rgb.yaml").blocked, [[False, True], [True, True]])


def test_ros_alpha_joins_the_mean_in_trinary_mode_only():
    # (255, 255, 255, 0): trinary averages alpha in (191.25: unknown); scale averages the colour only (free).
    np.testing.assert_array_equal(read_ros_map(DATA / "rgba.yaml").blocked, [[True, False]])
    np.testing.assert_array_equal(read_ros_map(DATA / "rgba_scale.yaml").blocked, [[False, False]])


def test_ros_grey_alpha_png_is_expanded_to_rgba(tmp_path):
    # SDL_image (used by map_server) reads grey + alpha as RGBA: (255 * 3 + 100) / 4 = 216.25, free at 0.196;
    # a mean of the two channels (177.5) would be unknown.
    Image.fromarray(np.array([[[255, 100]]], dtype=np.uint8), mode="LA").save(tmp_path / "la.png")
    text = (DATA / "rgb.yaml").read_text().replace("rgb.png", "la.png")
    (tmp_path / "la.yaml").write_text(text)
    np.testing.assert_array_equal(read_ros_map(tmp_path / "la.yaml").blocked, [[False]])


def test_ros_raw_mode():
    raw = np.asarray(Image.open(DATA / "raw.png"))
    np.testing.assert_array_equal(ros_occupancy(raw, mode="raw", occupied_thresh=0.65, free_thresh=0.196), [
        [0, 100, -1, 50]
    ])
    np.testing.assert_array_equal(ros_occupancy(raw, mode="raw", negate=True, occupied_thresh=0.65,
                                                free_thresh=0.196), [[-1, -101, 0, -51]])
    # Only what ROS publishes as 0 is free.
    np.testing.assert_array_equal(read_ros_map(DATA / "raw.yaml").blocked, [[False, True, True, True]])


def test_ros_unknown_is_blocked():
    grid = read_ros_map(DATA / "trinary.yaml")
    unknown = ros_occupancy(TRINARY_PIXELS, occupied_thresh=0.6, free_thresh=0.2) == -1
    assert unknown.sum() == 3
    assert grid.blocked[unknown].all()


def test_ros_absolute_image_path_and_yml(tmp_path):
    text = (DATA / "trinary.yaml").read_text().replace("trinary.pgm", str(DATA / "trinary.pgm"))
    (tmp_path / "abs.yml").write_text(text)
    grid = load_map(tmp_path / "abs.yml")
    np.testing.assert_array_equal(grid.blocked, read_ros_map(DATA / "trinary.yaml").blocked)
    assert grid.source == str(tmp_path / "abs.yml")


@pytest.mark.parametrize(
    "name, words",
    [
        ("missing_image.yaml", ["lacks image", "required"]),
        ("missing_file.yaml", ["does_not_exist.pgm", "does not exist"]),
        ("not_an_image.yaml", ["cannot read image"]),
        ("bad_thresh_order.yaml", ["free_thresh < occupied_thresh", "free_thresh 0.7"]),
        ("bad_thresh_range.yaml", ["<= 1", "occupied_thresh 1.5"]),
        ("bad_thresh_type.yaml", ["free_thresh", "'low'"]),
        ("bad_mode.yaml", ["trinary, scale, raw", "'binary'"]),
        ("bad_origin.yaml", ["[x, y, yaw]"]),
        ("bad_negate.yaml", ["0 or 1", "got 2"]),
        ("bad_resolution.yaml", ["resolution must be > 0"]),
        ("malformed.yaml", ["malformed YAML", "line 2"]),
        ("list.yaml", ["YAML mapping"]),
    ],
)
def test_malformed_ros_yaml(name, words):
    err = config_error("map", read_ros_map, DATA / name)
    assert name in str(err)
    for w in words:
        assert w in str(err)


def test_ros_occupancy_rejects_bad_input():
    config_error("map", ros_occupancy, np.zeros((2, 2), dtype=np.uint16), occupied_thresh=0.6, free_thresh=0.2)
    config_error("map", ros_occupancy, np.zeros((2, 2, 2), dtype=np.uint8), occupied_thresh=0.6, free_thresh=0.2)
    config_error("map", ros_occupancy, TRINARY_PIXELS, occupied_thresh=0.2, free_thresh=0.2)
    config_error("map", ros_occupancy, TRINARY_PIXELS, mode="binary", occupied_thresh=0.6, free_thresh=0.2)


def test_ros_16_bit_image_is_refused(tmp_path):
    Image.fromarray(np.zeros((2, 2), dtype=np.uint16)).save(tmp_path / "deep.png")
    (tmp_path / "deep.yaml").write_text((DATA / "rgb.yaml").read_text().replace("rgb.png", "deep.png"))
    err = config_error("map", read_ros_map, tmp_path / "deep.yaml")
    assert "8-bit" in str(err) and "cannot read" not in str(err) and str(err).count("map: ") == 1


# -- load_map and GridMap ----------------------------------------------------------


def test_load_map_dispatch(tmp_path):
    mai = load_map(DATA / "small.map")
    assert mai.resolution == 1.0 and mai.origin == (0.0, 0.0, 0.0) and mai.name == "small"
    np.testing.assert_array_equal(mai.blocked, SMALL)
    shutil.copy(DATA / "small.map", tmp_path / "UPPER.MAP")
    np.testing.assert_array_equal(load_map(tmp_path / "UPPER.MAP").blocked, SMALL)
    assert load_map(DATA / "trinary.yaml").resolution == 0.05
    err = config_error("map", load_map, DATA / "small.scen")
    assert "'.scen'" in str(err) and ".map, .yaml, .yml" in str(err)


def test_grid_map_is_read_only():
    grid = load_map(DATA / "small.map")
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True
    config_error("map", GridMap, np.zeros((2, 2), dtype=int), source="x")


# -- generators --------------------------------------------------------------------


def maze_cell_graph_is_tree(blocked: np.ndarray, corridor: int, wall: int) -> bool:
    """Read the cell graph off a maze (open walls) and check it is a spanning tree."""
    h, w = blocked.shape
    pitch = corridor + wall
    nx, ny = (w + wall) // pitch, (h + wall) // pitch
    parent = list(range(nx * ny))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    edges = 0
    for i in range(ny):
        for j in range(nx):
            y0, x0 = i * pitch, j * pitch
            assert not blocked[y0 : y0 + corridor, x0 : x0 + corridor].any()  # cells are free
            for di, dj in ((0, 1), (1, 0)):
                if i + di >= ny or j + dj >= nx:
                    continue
                if dj:
                    seg = blocked[y0 : y0 + corridor, x0 + corridor : x0 + pitch]
                else:
                    seg = blocked[y0 + corridor : y0 + pitch, x0 : x0 + corridor]
                assert seg.all() or not seg.any()  # a wall segment is open or closed as a whole
                if not seg.any():
                    edges += 1
                    parent[find(i * nx + j)] = find((i + di) * nx + j + dj)
    roots = {find(a) for a in range(nx * ny)}
    return edges == nx * ny - 1 and len(roots) == 1


@settings(max_examples=25, deadline=None)
@given(
    w=st.integers(5, 60),
    h=st.integers(5, 60),
    seed=st.integers(0, 2**32),
    corridor=st.integers(3, 5),
    wall=st.integers(1, 2),
)
def test_maze_properties(w, h, seed, corridor, wall):
    m = maze(w, h, seed, corridor=corridor, wall=wall)
    assert m.shape == (h, w) and m.dtype == bool
    np.testing.assert_array_equal(m, maze(w, h, seed, corridor=corridor, wall=wall))
    assert maze_cell_graph_is_tree(m, corridor, wall)
    assert min_free_run(m) >= corridor


@settings(max_examples=20, deadline=None)
@given(w=st.integers(3, 50), h=st.integers(3, 50), seed=st.integers(0, 2**32))
def test_maze_free_space_is_one_component_for_the_robot(w, h, seed):
    m = maze(w, h, seed)
    free = robot_free(m)
    first = tuple(np.argwhere(free)[0])
    assert (flood(free, first) == free).all()


@settings(max_examples=20, deadline=None)
@given(
    w=st.integers(4, 70),
    h=st.integers(4, 70),
    seed=st.integers(0, 2**32),
    room=st.integers(4, 12),
    door=st.integers(3, 4),
    extra=st.sampled_from([0.0, 0.3, 1.0]),
)
def test_rooms_properties(w, h, seed, room, door, extra):
    room = min(room, w, h)
    door = min(door, room)
    m = rooms(w, h, seed, room=room, door=door, extra_doors=extra)
    assert m.shape == (h, w) and m.dtype == bool
    np.testing.assert_array_equal(m, rooms(w, h, seed, room=room, door=door, extra_doors=extra))
    assert min_free_run(m) >= door  # doors (the free runs inside walls) are door wide
    free = robot_free(m)
    first = tuple(np.argwhere(free)[0])
    assert (flood(free, first) == free).all()


def test_rooms_layout():
    m = rooms(38, 25, seed=4, room=8, door=3, extra_doors=0.0)
    # 38 = 4 rooms of 8 + 3 walls + 3: wall columns 8, 17, 26, the last room 11 wide;
    # 25 = 2 rooms of 8 + 1 wall + 8: wall row 8, the top room 16 high.
    walls_x, walls_y = [8, 17, 26], [8]
    others = [x for x in range(38) if x not in walls_x]
    assert not m[np.ix_([y for y in range(25) if y not in walls_y], others)].any()  # rooms are free
    doors = [n for x in walls_x for n in runs(~m[:, x])] + [n for y in walls_y for n in runs(~m[y, :])]
    assert doors == [3] * len(doors)  # doors exactly 3 wide (wall junctions stay blocked)
    assert len(doors) == 4 * 2 - 1  # a spanning tree of the 8 rooms, no extra doors
    assert len(runs(~rooms(38, 25, seed=4, room=8, door=3, extra_doors=1.0)[8, :])) == 4  # every wall has one


def test_generators_seeds_differ():
    assert not np.array_equal(maze(41, 41, 0), maze(41, 41, 1))
    assert not np.array_equal(rooms(60, 60, 0), rooms(60, 60, 1))


def test_maze_remainder_widens_the_last_corridor():
    m = maze(22, 17, seed=3)  # 22 = 5 corridors of 3 + 4 walls + 3: the last corridor is 6 wide
    assert not m[0:3, 16:22].any()  # the corner cell block, 6 x 3
    assert not m[:, 16:22].all(axis=0).any()  # no all-wall column at the end
    assert not m[12:17, 0:3].any()  # 17 = 4 * 3 + 3 + 2: the top corridor is 5 high


@pytest.mark.parametrize(
    "fn, kwargs, field",
    [
        (maze, dict(width=10, height=10, seed=0, corridor=0), "corridor"),
        (maze, dict(width=2, height=10, seed=0), "corridor"),
        (maze, dict(width=10, height=10, seed=0, wall=0), "wall"),
        (maze, dict(width=10, height=10, seed=-1), "seed"),
        (maze, dict(width=10, height=10, seed=True), "seed"),
        (maze, dict(width=10.5, height=10, seed=0), "width"),
        (rooms, dict(width=10, height=10, seed=0, room=11), "room"),
        (rooms, dict(width=10, height=10, seed=0, room=4, door=5), "door"),
        (rooms, dict(width=10, height=10, seed=0, room=4, extra_doors=1.5), "extra_doors"),
        (rooms, dict(width=0, height=10, seed=0), "width"),
    ],
)
def test_generator_arguments(fn, kwargs, field):
    config_error(field, fn, **kwargs)


def test_generators_build_4096_maps():
    # Their speed is a benchmark's business; here that the largest allowed size builds, with free space.
    for fn in (maze, rooms):
        m = fn(4096, 4096, 7)
        assert m.shape == (4096, 4096) and m.dtype == bool
        assert 0 < m.sum() < m.size


# -- default endpoints and connectivity --------------------------------------------


def test_default_endpoints_empty_map_are_the_corner_cells():
    assert default_endpoints(np.zeros((500, 500), dtype=bool)) == ((0.5, 0.5), (499.5, 499.5))
    assert default_endpoints(np.zeros((4, 9), dtype=bool)) == ((0.5, 0.5), (8.5, 3.5))


@pytest.mark.parametrize("name", ["maze", "rooms"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_endpoints_on_generated_maps(name, seed):
    m = maze(45, 37, seed) if name == "maze" else rooms(57, 43, seed)
    start, goal = default_endpoints(m)
    assert start != goal
    assert not discs_hit_static([start, goal], 0.5, m).any()
    free = robot_free(m)
    reach = flood(free, sub_cell(start, m))
    assert reach[sub_cell(goal, m)]
    check_connected(m, start, goal)
    Scenario(width=m.shape[1], height=m.shape[0], static_map=m, start=start, goal=goal, obstacle_count=0)


def test_default_endpoints_skip_a_small_pocket():
    m = np.zeros((20, 20), dtype=bool)
    m[:, 4] = True  # a 4-wide pocket at x < 4, the rest at x > 5
    start, goal = default_endpoints(m)
    assert start == (6.5, 0.5) and goal == (19.5, 19.5)  # (5.5, y) is too close to the wall
    check_connected(m, start, goal)
    err = config_error("map", check_connected, m, (1.5, 1.5), goal)
    assert "start (1.5, 1.5) and goal (19.5, 19.5) are not connected for a robot of radius 0.5" in str(err)


def test_default_endpoints_on_the_scen_map():
    grid = load_map(DATA / "walls.map")
    # The top part (rows 0 to 6, the larger component). Cell centres of row 6 are 0.5 from the wall row
    # (y = 7), less than radius + margin 0.625, except (12.5, 6.5) under the 1-wide gap, the nearest to
    # the far corner of those that keep it.
    assert default_endpoints(grid.blocked) == ((0.5, 0.5), (12.5, 6.5))


def test_default_endpoints_without_room():
    config_error("map", default_endpoints, np.ones((10, 10), dtype=bool))
    m = np.ones((10, 12), dtype=bool)
    m[2, 1:11] = m[6, 1:11] = False  # corridors 1 wide: fine for discs, closed to the planner (1 < 1.25)
    assert not discs_hit_static([(1.5, 2.5), (10.5, 6.5)], 0.5, m).any()
    assert "= 1.25 cells wide" in str(config_error("map", default_endpoints, m))
    m[2:4, 1:11] = m[6:8, 1:11] = False  # 2 wide: open along their centre lines (between the cell centres)
    start, goal = default_endpoints(m)
    assert start == (2.0, 3.0) and goal == (10.0, 3.0)
    check_connected(m, start, goal)
    assert default_endpoints(np.zeros((1, 3), dtype=bool)) == ((0.5, 0.5), (2.5, 0.5))


# A passage of `width` whole cells is open exactly when width >= 2 (radius + margin); margin 0.125.
@pytest.mark.parametrize("width", [1, 2, 3])
@pytest.mark.parametrize("slack, ok", [(0.0, True), (1e-3, False), (-0.1, True)])
def test_passage_width(width, slack, ok):
    radius = width / 2 - 0.125 + slack
    m = np.zeros((20, 20), dtype=bool)
    m[10, :] = True
    m[10, 8 : 8 + width] = False
    args = (m, (3.5, 3.5), (16.5, 16.5), radius)
    if ok:
        check_connected(*args)
    else:
        err = config_error("map", check_connected, *args)
        assert f"= {2 * (radius + 0.125):g} cells wide" in str(err)
    assert min_passage_width(radius) == math.ceil(2 * (radius + 0.125) - 1e-12)


@pytest.mark.parametrize("width", [1, 2, 3])
def test_passage_width_of_a_long_corridor(width):
    """A corridor `width` cells wide and 10 long, between two rooms: open at the rule, closed just above."""
    m = np.ones((12, 30), dtype=bool)
    m[1:11, 1:9] = m[1:11, 21:29] = False
    m[5 : 5 + width, 9:21] = False
    for slack, ok in ((0.0, True), (1e-3, False)):
        radius = width / 2 - 0.125 + slack
        args = (m, (3.5, 3.5), (25.5, 8.5), radius)
        if ok:
            check_connected(*args)
        else:
            config_error("map", check_connected, *args)


def test_check_connected_endpoint_errors():
    m = np.zeros((10, 10), dtype=bool)
    m[5, 5] = True
    assert "(5.5, 5.5)" in str(config_error("start", check_connected, m, (5.5, 5.5), (1, 1)))
    assert "(5.5, 4.6)" in str(config_error("goal", check_connected, m, (1, 1), (5.5, 4.6)))  # disc overlaps
    assert "inside the map" in str(config_error("goal", check_connected, m, (1, 1), (9.8, 1)))
    config_error("start", check_connected, m, (1, "a"), (2, 2))
    config_error("robot_radius", check_connected, m, (1, 1), (2, 2), -1.0)


def test_check_connected_attaches_an_endpoint_touching_a_wall():
    m = np.zeros((10, 10), dtype=bool)
    m[:, 2] = True
    m[9, 2] = False  # pass at the top... too narrow
    m[6:9, 2] = False  # a 3-wide gap
    start = (1.5, 1.5)  # touches the wall (x = 2): valid, but its planning sub-cell is blocked
    assert not discs_hit_static([start], 0.5, m)[0]
    assert static_raster(m, 0.5, 2, 0.125)[sub_cell(start, m)]
    check_connected(m, start, (8.5, 1.5))


def test_check_connected_no_room_for_the_planner():
    m = np.zeros((3, 10), dtype=bool)
    m[0, :] = m[2, :] = True  # a 1-wide corridor: valid discs, no free planning sub-cell
    err = config_error("start", check_connected, m, (1.5, 1.5), (8.5, 1.5))
    assert "no room" in str(err)


def test_planner_defaults_are_the_planners_own():
    from ompl_checkreset.maps import planner_defaults
    from ompl_checkreset.planning import attach_point
    from ompl_checkreset.policies import CheckResetConfig

    d = planner_defaults()
    assert d.margin == 0.5 * PlannerConfig().resolution == 0.125
    assert d.cells_per_unit == CheckResetConfig().cells_per_unit == 2
    assert d.attach_reach == inspect.signature(attach_point).parameters["reach"].default == 3.0


def test_planning_parameters_can_be_given():
    assert min_passage_width(0.5, 0.125, 2) == min_passage_width() == 2
    assert min_passage_width(0.5, margin=0.0) == 1
    # Without a margin a 1-wide corridor opens to a robot of radius 0.5 (its centre line keeps 0.5).
    m = np.ones((10, 12), dtype=bool)
    m[2:8, 1] = m[2, 1:11] = False
    config_error("map", default_endpoints, m)
    start, goal = default_endpoints(m, margin=0.0)
    assert start == (1.5, 2.5) and goal[0] > 8
    check_connected(m, start, goal, margin=0.0)
    check_connected(m, start, goal, margin=0.0, cells_per_unit=4)
    config_error("start", check_connected, m, start, goal)  # no room at the default margin
    # The wall-touching start of test_check_connected_attaches_an_endpoint_touching_a_wall
    # needs the attach step: without its reach it has no room.
    m = np.zeros((10, 10), dtype=bool)
    m[:, 2] = True
    m[6:9, 2] = False
    check_connected(m, (1.5, 1.5), (8.5, 1.5), attach_reach=1.0)
    assert "within 0.1 cells" in str(config_error("start", check_connected, m, (1.5, 1.5), (8.5, 1.5),
                                                  attach_reach=0.1))


def test_check_connected_diagonal_contact_counts_as_connected():
    # Two regions of the planning raster that touch only at a sub-cell corner: OMPL's
    # motion check (points 0.25 apart) cuts such corners, so the planner gets through
    # and check_connected must count diagonal contact (8-connectivity).
    m = np.zeros((8, 8), dtype=bool)
    m[0, 4] = m[3, 6] = m[4, 6] = True
    start, goal = (0.5, 0.5), (6.5, 0.5)
    free = robot_free(m)
    assert not flood(free, sub_cell(start, m), diagonal=False)[sub_cell(goal, m)]
    assert flood(free, sub_cell(start, m))[sub_cell(goal, m)]
    check_connected(m, start, goal)
    problem = PlanningProblem(
        blocked=~free, cells_per_unit=2, lower=(0.5, 0.5), upper=(7.5, 7.5), start=np.array(start),
        goal=np.array(goal), goal_tolerance=0.5, segment_ok=lambda a, b: not segments_hit_static(a, b, 0.5, m)[0],
    )
    assert all(solve(problem, PlannerConfig("RRTConnect"), seed).ok for seed in (1, 2, 3))


def lattice_connected(m: np.ndarray, start, goal, radius: float = 0.5, margin: float = 0.125) -> bool:
    """An independent model of the planner's lattice: points (j / 2, i / 2) whose disc of radius + margin
    misses the map (discs_hit_static, one by one) inside [radius, side - radius], 4-connected (a diagonal
    move needs both orthogonal neighbours, so it adds no connection); an endpoint joins the free points
    within 3 cells that a straight disc of `radius` reaches."""
    h, w = m.shape
    free = np.zeros((2 * h + 1, 2 * w + 1), dtype=bool)
    padded = np.pad(m, 2)  # the border is the bounds' (radius), the walls get the margin too
    for i in range(2 * h + 1):
        for j in range(2 * w + 1):
            x, y = j / 2, i / 2
            inside = radius <= x <= w - radius and radius <= y <= h - radius
            free[i, j] = inside and not discs_hit_static([(x + 2, y + 2)], radius + margin, padded)[0]

    def joined(p):
        out = []
        for i, j in np.argwhere(free):
            q = (j / 2, i / 2)
            if math.dist(p, q) <= 3.0 and not segments_hit_static(p, q, radius, m)[0]:
                out.append((int(i), int(j)))
        return out

    seen = np.zeros_like(free)
    todo = joined(start)
    for n in todo:
        seen[n] = True
    while todo:
        i, j = todo.pop()
        for di, dj in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            n = (i + di, j + dj)
            if 0 <= n[0] < free.shape[0] and 0 <= n[1] < free.shape[1] and free[n] and not seen[n]:
                seen[n] = True
                todo.append(n)
    return any(seen[n] for n in joined(goal))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32), density=st.sampled_from([0.03, 0.08, 0.15, 0.25]))
def test_check_connected_agrees_with_an_independent_flood_fill(seed, density):
    rng = np.random.default_rng(seed)
    m = rng.random((12, 15)) < density
    cells = np.argwhere(~m)
    if len(cells) < 2:
        return
    a, b = cells[rng.choice(len(cells), 2, replace=False)]
    start, goal = (a[1] + 0.5, a[0] + 0.5), (b[1] + 0.5, b[0] + 0.5)
    free = robot_free(m)
    connected = flood(free, sub_cell(start, m))[sub_cell(goal, m)] or lattice_connected(m, start, goal)
    if connected:
        check_connected(m, start, goal)
    else:
        with pytest.raises(ConfigError):
            check_connected(m, start, goal)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32), density=st.sampled_from([0.02, 0.06, 0.12, 0.25]))
def test_default_endpoints_always_connected(seed, density):
    m = np.random.default_rng(seed).random((10, 13)) < density
    try:
        start, goal = default_endpoints(m)
    except ConfigError as e:
        assert e.field == "map"
        return
    assert lattice_connected(m, start, goal)
    check_connected(m, start, goal)


def test_check_connected_on_a_500_maze():
    # Speed lives in benchmarks; here only that the default endpoints of a big maze are found connected.
    m = maze(500, 500, 0)
    start, goal = default_endpoints(m)
    check_connected(m, start, goal)
    with pytest.raises(ConfigError):
        check_connected(m, start, (goal[0], 600.0))


@pytest.mark.parametrize("gen", [lambda: maze(21, 21, 5), lambda: rooms(31, 31, 5, room=6)])
def test_planner_gets_through_generated_maps(gen):
    m = gen()
    start, goal = default_endpoints(m)
    sc = Scenario(width=m.shape[1], height=m.shape[0], static_map=m, start=start, goal=goal,
                  obstacle_count=0, max_steps=600)
    result = run_episode(sc)
    assert result.reached_goal
    assert result.collisions == 0
