"""Robot size and narrow passages (issue 15): a passage at least 2 (radius + margin) wide is open, to every
planning part alike (connectivity check, default endpoints, planner, audit)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from assertions import config_error
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset import maps
from ompl_checkreset.episode import run_episode
from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.scenario import Scenario, build_scenario
from ompl_checkreset.static_planning import node_clearance_ok, static_planning

# A Moving AI-style map: two rooms joined by a 1-cell door and a 1-cell corridor with a bend.
ROWS = [
    "@@@@@@@@@@@@@@@@",
    "@.....@........@",
    "@.....@........@",
    "@..............@",  # the door: (6, 3)
    "@.....@........@",
    "@@@@@@@@@@@@@.@@",  # the corridor's mouth: (13, 5)
    "@@@@@@@@@@@@@.@@",
    "@@.............@",
    "@@@@@@@@@@@@@@@@",
]


def movingai(rows: list[str]) -> np.ndarray:
    return np.array([[c == "@" for c in r] for r in rows], dtype=bool)


def corridor_scenario(radius: float, **kw) -> Scenario:
    m = movingai(ROWS)
    return Scenario(name="narrow", width=m.shape[1], height=m.shape[0], static_map=m, start=(1.5, 1.5),
                    goal=(2.5, 7.5), robot_radius=radius, obstacle_count=0, max_steps=300, **kw)


@pytest.mark.parametrize("planner", ["GridSearch", "RRTConnect"])
def test_a_one_cell_corridor_is_solved_and_audited_clean_at_radius_035(planner):
    sc = corridor_scenario(0.35)
    assert maps.check_connected(sc.blocked, sc.start, sc.goal, 0.35) == "lattice"
    result = run_episode(sc, planner)
    assert result.reached_goal
    assert result.collisions == 0
    path = result.trace.robot
    # The audit is exact; check the path against the walls independently as well.
    assert not segments_hit_static(path[:-1], path[1:], 0.35, sc.blocked).any()
    # Through the corridor (the only way down): every point in its rows is in its column.
    inside = (path[:, 1] > 5) & (path[:, 1] < 7)
    assert inside.any() and np.all(np.abs(path[inside, 0] - 13.5) <= 0.15 + 1e-9)


def test_a_one_cell_corridor_is_refused_to_the_default_robot():
    sc = corridor_scenario(0.5)  # the goal is in the 1-cell corridor of the last row
    err = config_error("goal", run_episode, sc, "GridSearch")
    assert "robot radius 0.5 + planning margin 0.125 = 0.625 from the walls" in str(err)
    rooms = movingai(ROWS[:5] + ["@" * 16])  # the two rooms and the 1-cell door
    two = Scenario(width=16, height=6, static_map=rooms, start=(2.5, 2.5), goal=(10.5, 2.5), obstacle_count=0)
    err = config_error("map", run_episode, two, "GridSearch")
    assert "2 x (robot radius 0.5 + planning margin 0.125) = 1.25 cells wide" in str(err)


def test_the_default_robot_keeps_the_sub_cell_raster():
    # Wide passages: the representation the planners always used (the traces of the default scenarios).
    m = maps.maze(30, 30, 1, corridor=3, wall=1)
    start, goal = maps.default_endpoints(m)
    assert maps.check_connected(m, start, goal) == "subcell"


@pytest.mark.parametrize("radius, margin", [(0.35, 0.125), (0.5, 0.125), (0.2, 0.0), (0.9, 0.05), (1.3, 0.125)])
def test_lattice_nodes_are_exact(radius, margin):
    rng = np.random.default_rng(7)
    m = rng.random((9, 11)) < 0.25
    reach = radius + margin
    ok = node_clearance_ok(m, reach, 2)
    pad = np.pad(m, 3)
    for i in range(ok.shape[0]):
        for j in range(ok.shape[1]):
            want = not maps.discs_hit_static([(j / 2 + 3, i / 2 + 3)], reach, pad)[0]
            assert ok[i, j] == want


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32), radius=st.sampled_from([0.2, 0.35, 0.45, 0.6]))
def test_lattice_edges_keep_the_reach(seed, radius):
    """The lemma the lattice planner relies on: every 4-neighbour edge between free nodes, and every
    diagonal one whose orthogonal neighbours are free, keeps radius + margin from the walls."""
    m = np.random.default_rng(seed).random((8, 8)) < 0.3
    m.setflags(write=False)
    sp = static_planning(m, radius, 0.125, 2)
    nodes = sp.nodes
    a, b = [], []
    rows, cols = nodes.shape
    for i in range(rows):
        for j in range(cols):
            if not nodes[i, j]:
                continue
            for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
                i2, j2 = i + di, j + dj
                if not (0 <= i2 < rows and 0 <= j2 < cols) or not nodes[i2, j2]:
                    continue
                if di and dj and not (nodes[i + di, j] and nodes[i, j + dj]):
                    continue
                a.append((j / 2, i / 2))
                b.append((j2 / 2, i2 / 2))
    if a:
        # Slightly less than the reach: the exact distance along the edge is at least the reach. (The
        # border is the bounds', at the radius: the map is padded so that only the walls count.)
        pad = np.pad(m, 2)
        assert not segments_hit_static(np.add(a, 2), np.add(b, 2), sp.reach - 1e-9, pad).any()


@pytest.mark.parametrize("bad", [0.0, -0.1, math.inf, math.nan, "big"])
def test_bad_robot_radius(bad):
    config_error("robot_radius", Scenario, robot_radius=bad)


def test_a_robot_that_does_not_fit_at_its_start():
    m = movingai(ROWS)
    err = config_error("start", Scenario, width=16, height=9, static_map=m, start=(6.5, 3.5), goal=(2.5, 7.5),
                       robot_radius=0.6, obstacle_count=0)
    assert "the robot (radius 0.6) does not fit at (6.5, 3.5)" in str(err)
    config_error("goal", Scenario, width=16, height=9, static_map=m, start=(3.5, 2.5), goal=(13.5, 5.5),
                 robot_radius=0.51, obstacle_count=0)


@pytest.mark.parametrize("bad", [-1e-9, -1.0, math.inf, math.nan, 250.0])
def test_bad_obstacle_radius(bad):
    # 0 is a point obstacle (allowed); 250 does not fit in the 500 x 500 world with room to move.
    config_error("obstacle_radius", Scenario, obstacle_radius=bad, obstacle_count=3)


def test_radius_overrides_through_build_scenario():
    sc = build_scenario("dense", overrides={"robot_radius": 0.35, "obstacle_radius": 0.3})
    assert sc.robot_radius == 0.35 and sc.obstacle_radius == 0.3
