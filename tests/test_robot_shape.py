"""A rectangular robot (ompl_checkreset/shape.py, issue 19): its geometry against brute force, a corridor it
fits lengthwise and not sideways, its errors, episodes of each curved model audited independently with the
true rectangle, its trace file and its recording.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from assertions import config_error
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace, distance_to_polygon, rectangle_corners, rectangle_overlaps_map

import ompl_checkreset as ocr
from ompl_checkreset.audit import count_rect_collisions
from ompl_checkreset.kinematics import violations
from ompl_checkreset.scenario import scenario_from_dict
from ompl_checkreset.shape import (
    Rectangle,
    interpolate_poses,
    point_rect_distance,
    rect_motions_hit_static,
    rects_hit_static,
)
from ompl_checkreset.trace import Trace

sides = st.floats(0.3, 4.0)
headings = st.floats(-math.pi, math.pi)


def _area_points(x, y, h, length, width, spacing):
    """Points on a grid over the rectangle and along its boundary, at most ``spacing`` apart."""
    nu, nv = max(2, math.ceil(length / spacing) + 1), max(2, math.ceil(width / spacing) + 1)
    u, v = np.meshgrid(np.linspace(-0.5, 0.5, nu) * length, np.linspace(-0.5, 0.5, nv) * width)
    u, v = u.ravel(), v.ravel()
    c, s = math.cos(h), math.sin(h)
    return np.column_stack([x + c * u - s * v, y + s * u + c * v])


def _points_hit(points, blocked, depth):
    """Whether some point lies at least ``depth`` inside a blocked cell or outside the map."""
    hgt, wid = blocked.shape
    x, y = points[:, 0], points[:, 1]
    out = (x < -depth) | (y < -depth) | (x > wid + depth) | (y > hgt + depth)
    c, r = np.floor(x).astype(int), np.floor(y).astype(int)
    ok = (c >= 0) & (c < wid) & (r >= 0) & (r < hgt)
    deep = (x - c > depth) & (c + 1 - x > depth) & (y - r > depth) & (r + 1 - y > depth)
    hit = np.zeros(len(points), dtype=bool)
    hit[ok] = blocked[r[ok], c[ok]] & deep[ok]
    return bool((out | hit).any())


@settings(max_examples=150, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), h=headings, length=sides, width=sides,
       qx=st.floats(-4, 4), qy=st.floats(-4, 4), r=st.floats(0.05, 1.5))
def test_the_distance_to_a_rectangle_agrees_with_fine_sampling_of_its_area(x, y, h, length, width, qx, qy, r):
    spacing = 0.01
    exact = float(point_rect_distance(Rectangle(length, width), np.array([[qx, qy]]), np.array([[x, y, h]]))[0])
    brute = float(np.hypot(*(_area_points(x, y, h, length, width, spacing) - (qx, qy)).T).min())
    # Every sampled point is in the rectangle; every point of it within half a grid diagonal of a sample.
    assert exact <= brute + 1e-9
    assert brute <= exact + spacing * math.sqrt(0.5) + 1e-9
    # The audit's contact (an obstacle disc of radius r) agrees wherever it is not within that band.
    if abs(exact - r) > spacing:
        assert (exact < r) == (brute < r)
    # The independent audit's formula (edges and an inside test) is the same distance.
    corners = rectangle_corners(x, y, h, length, width)[None]
    assert float(distance_to_polygon(np.array([[qx, qy]]), corners)[0]) == pytest.approx(exact, abs=1e-9)


@st.composite
def small_maps(draw):
    """A 12 x 12 map with a few blocked cells (most rectangles in it then touch at most a corner of one)."""
    blocked = np.zeros((12, 12), dtype=bool)
    for r, c in draw(st.lists(st.tuples(st.integers(0, 11), st.integers(0, 11)), min_size=1, max_size=8)):
        blocked[r, c] = True
    return blocked


@settings(max_examples=300, deadline=None)
@given(blocked=small_maps(), fx=st.floats(-1, 1), fy=st.floats(-1, 1), h=headings, length=sides, width=sides)
def test_the_rectangle_against_the_map_agrees_with_fine_sampling_of_its_area(blocked, fx, fy, h, length, width):
    # About the first blocked cell, at most its circumscribed radius plus a cell away: mostly near contact.
    r, c = np.argwhere(blocked)[0]
    reach = 0.5 * math.hypot(length, width) + 1.0
    x, y = c + 0.5 + fx * reach, r + 0.5 + fy * reach
    rect = Rectangle(length, width)
    exact = bool(rects_hit_static(rect, np.array([[x, y, h]]), blocked)[0])
    spacing, band = 0.02, 0.03
    # A sample point well inside a blocked cell: the exact test must see it ...
    if _points_hit(_area_points(x, y, h, length, width, spacing), blocked, 1e-6):
        assert exact
    # ... and an overlap the exact test sees must show in the rectangle grown by a little more than a sample.
    if exact:
        assert _points_hit(_area_points(x, y, h, length + 2 * band, width + 2 * band, spacing), blocked, 0.0)
    # The independent audit's test (clipping) agrees up to the same band.
    clipped = rectangle_overlaps_map(rectangle_corners(x, y, h, length, width), blocked)
    if clipped:
        assert exact
    if exact:
        assert rectangle_overlaps_map(rectangle_corners(x, y, h, length + 2 * band, width + 2 * band), blocked)


@settings(max_examples=80, deadline=None)
@given(blocked=small_maps(), a=st.tuples(st.floats(0, 1), st.floats(0, 1), headings),
       d=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1.5, 1.5)), length=sides, width=sides)
def test_the_swept_test_of_a_motion_never_misses_an_overlap(blocked, a, d, length, width):
    # Conservative: no overlap found when the motion is cut into 400 instants means the swept test may
    # say anything; an overlap at any of those instants means it must say so.
    rect = Rectangle(length, width)
    p0 = np.array([[a[0] * blocked.shape[1], a[1] * blocked.shape[0], a[2]]])
    p1 = p0 + np.array([d])
    poses, _ = interpolate_poses(p0, p1, np.array([400]))
    if rects_hit_static(rect, poses, blocked).any():
        assert rect_motions_hit_static(rect, p0, p1, blocked)[0]


def test_a_rectangle_fits_a_corridor_lengthwise_but_not_sideways():
    blocked = np.ones((9, 30), dtype=bool)
    blocked[3:6, :] = False  # a corridor 3 cells wide along x
    rect = Rectangle(4.0, 2.0)
    along, across = np.array([[10.0, 4.5, 0.0]]), np.array([[10.0, 4.5, math.pi / 2]])
    assert not rects_hit_static(rect, along, blocked)[0]
    assert rects_hit_static(rect, across, blocked)[0]
    # Its circumscribed disc (radius 2.24) would not fit at all, its inscribed one (radius 1) at any heading.
    assert rect.bounding_radius > 1.5 > rect.inner_radius


def _corridor_world(model: str, length: float, width: float, heading: float = 0.0):
    rows = ["#" * 40] * 3 + ["." * 40] * 3 + ["#" * 40] * 3  # a corridor 3 cells wide
    return scenario_from_dict(dict(preset="dense", static_map=rows, start=[3.0, 4.5], goal=[36.0, 4.5],
                                       obstacle_count=0, robot_model=model, turning_radius=3.0, max_turn_rate=0.5,
                                       robot_length=length, robot_width=width, start_heading=heading,
                                       max_steps=200, goal_tolerance=1.0))


@pytest.mark.parametrize("model", ["car", "reeds-shepp", "diff-drive"])
def test_a_long_robot_drives_a_corridor_it_fits_only_lengthwise(model):
    sc = _corridor_world(model, 4.0, 2.0)
    res = ocr.run_episode(sc)
    assert res.outcome.name == "REACHED" and res.collisions == 0
    assert audit_trace(res.trace).clean, audit_trace(res.trace).describe()
    assert np.all(np.abs(np.sin(res.trace.robot_heading)) < 0.26)  # along the corridor all the way


def test_a_robot_that_fits_only_lengthwise_cannot_start_sideways():
    config_error("start", _corridor_world, "car", 4.0, 2.0, math.pi / 2)
    config_error("start", _corridor_world, "car", 2.0, 4.0)  # 4 across a 3-cell corridor


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"robot_length": 2.0}, "robot_width"),
    ({"robot_width": 2.0}, "robot_length"),
    ({"robot_length": 0.0, "robot_width": 1.0}, "robot_length"),
    ({"robot_length": 2.0, "robot_width": -1.0}, "robot_width"),
    ({"robot_length": math.inf, "robot_width": 1.0}, "robot_length"),
    ({"robot_length": 2.0, "robot_width": math.nan}, "robot_width"),
    ({"robot_length": "2", "robot_width": 1.0}, "robot_length"),
    ({"robot_length": True, "robot_width": 1.0}, "robot_length"),
])
def test_bad_rectangles_are_refused_naming_the_field(kwargs, field):
    config_error(field, ocr.preset, "dense", robot_model="car", start=(5.0, 5.0), **kwargs)


def test_a_disc_model_has_no_rectangle():
    config_error("robot_length", ocr.preset, "dense", start=(5.0, 5.0), robot_length=2.0, robot_width=1.0)


def test_the_cli_refuses_half_a_rectangle_in_one_line():
    out = subprocess.run([sys.executable, "-m", "ompl_checkreset", "run", "--preset", "dense", "--robot", "car",
                          "--robot-length", "2"], capture_output=True, text=True)
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "robot_width" in out.stderr and "Traceback" not in out.stderr


def _open_world(kind: str, seed: int):
    return ocr.preset("dense", name=f"{kind}-rect", width=60, height=60, goal=(55.0, 50.0), start=(5.0, 5.0),
                      obstacle_count=12, obstacle_speed=0.3, robot_model=kind, turning_radius=4.0,
                      max_turn_rate=0.4, start_heading=math.pi / 2, seed=seed, max_steps=600,
                      robot_length=2.0, robot_width=1.0)


@pytest.mark.parametrize("kind", ["car", "reeds-shepp", "diff-drive"])
def test_rectangular_robots_arrive_audited_clean_with_the_true_rectangle(kind):
    sc = _open_world(kind, 0)
    res = ocr.run_episode(sc)
    tr = res.trace
    assert res.outcome.name == "REACHED"
    assert res.collisions == 0
    rep = audit_trace(tr)
    assert rep.clean, rep.describe()
    assert violations(sc.motion_model, np.column_stack([tr.robot, tr.robot_heading]), sc.dt) == []
    assert tr.robot_length == 2.0 and tr.robot_width == 1.0
    assert tr.robot_radius == pytest.approx(0.5 * math.hypot(2.0, 1.0))  # the footprints' disc


def test_both_audits_see_a_rectangle_hit_an_obstacle_its_centre_misses():
    # The robot drives past an obstacle whose centre stays 1.2 from its path: the 4 x 1 rectangle, turned
    # across its path, sweeps over it; a disc of the inscribed radius would not.
    n = 11
    robot = np.column_stack([np.linspace(0, 10, n) + 5, np.full(n, 10.0)])
    heading = np.full(n, math.pi / 2)
    obstacles = np.tile([[10.0, 11.2]], (n, 1, 1))
    blocked = np.zeros((30, 30), dtype=bool)
    events, steps = count_rect_collisions(np.column_stack([robot, heading]), obstacles, Rectangle(4.0, 1.0),
                                          np.array([0.25]), blocked)
    assert events == 1 and len(steps) >= 1
    tr = ocr.run_episode(_open_world("car", 0).replace(max_steps=5)).trace
    fake = Trace(**{**{f: getattr(tr, f) for f in tr.__dataclass_fields__},
                    "time": np.arange(n, dtype=float), "robot": robot, "robot_heading": heading,
                    "obstacles": obstacles, "obstacle_radius": np.array([0.25]), "obstacle_speed": np.array([0.0]),
                    "seen_step": np.zeros((n, 1), dtype=np.int64), "static_map": blocked,
                    "robot_length": 4.0, "robot_width": 1.0, "robot_speed": 1.0, "checks": np.zeros(0, dtype=np.int64),
                    "plan_steps": np.zeros(0, dtype=np.int64), "plan_offsets": np.zeros(1, dtype=np.int64),
                    "plan_points": np.zeros((0, 2)), "plan_times": np.zeros(0)})
    rep = audit_trace(fake)
    assert rep.obstacle_contacts and not rep.static_overlaps


def test_a_rectangles_trace_file_and_recording(tmp_path):
    from rerun.chunk import RrdReader

    res = ocr.run_episode(_open_world("reeds-shepp", 1).replace(max_steps=25))
    tr = res.trace
    path = tmp_path / "rect.npz"
    tr.save(path)
    back = Trace.load(path)
    assert back.equals(tr) and back.robot_length == 2.0 and back.robot_width == 1.0
    rrd = tmp_path / "rect.rrd"
    ocr.write_rrd(res, str(rrd))
    chunks = [c for c in RrdReader(str(rrd)).stream() if c.entity_path == "/world/robot/shape" and not c.is_static]
    assert sum(c.num_rows for c in chunks) == tr.steps + 1
    # The outline is the rectangle at the trace's heading: read back its corners at the last instant.
    batch = chunks[-1].to_record_batch()
    col = next(n for n in batch.schema.names if n.endswith("strips"))
    last = np.array(batch.column(col).to_pylist()[-1][0])
    want = Rectangle(2.0, 1.0).corners(np.array([[*tr.robot[-1], tr.robot_heading[-1]]]))[0]
    assert last.shape == (5, 2)
    assert np.allclose(last[:4], want, atol=1e-4) and np.allclose(last[4], want[0], atol=1e-4)


def test_a_control_planner_is_refused_for_a_rectangle():
    # The control bridge tests a disc against the map: a rectangle's turns would go untested there.
    config_error("planner", ocr.run_episode, _open_world("diff-drive", 0), "SST")
