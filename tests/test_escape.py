"""Escapes (issue 21): the loop never commits to a stretch an obstacle could close off before it is through.

* The arrival bounds around walls (``validity.geodesic``) are sound against true obstacle motion, and
  only grow.
* A constructed corridor with obstacles entering from both ends: today's loop (``escape="off"``) is
  cornered, the escape-aware one is not, audited independently.
* Random small corridor maps: no cornered step when the start holds a full escape.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset import maps, simulation
from ompl_checkreset.episode import planner_config
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig, escape_horizon, escapes_on
from ompl_checkreset.policies.escape import Escapes, robot_free, touched
from ompl_checkreset.world import World
from validity.geodesic import ObstacleArrival

# -- the bounds ------------------------------------------------------------------------------------------


def _small_maze(seed: int, corridor: int = 3) -> np.ndarray:
    return maps.maze(24, 18, seed, corridor=corridor, wall=1)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), speed=st.floats(0.2, 1.0))
def test_arrival_bounds_are_never_late(seed, speed):
    """An obstacle walking the map at its speed bound is never within reach of a valid robot point before
    the raster's arrival time of that point's sub-cell (Euclidean and around walls)."""
    rng = np.random.default_rng(seed)
    blocked = _small_maze(seed % 50)
    sc = ocr.Scenario(width=blocked.shape[1], height=blocked.shape[0], static_map=blocked, start=(1.5, 1.5),
                      goal=(22.5, 16.5), obstacle_count=1, obstacle_speed=speed, obstacle_motion="bounce",
                      spawn_clearance=0.0, seed=seed)
    world = World(sc, rng)
    k = 2
    arr = ObstacleArrival(blocked, k, np.array([speed]), np.array([1.0]))
    arr.sight([0], world.positions, 0.0)
    a = arr.window(0, blocked.shape[0] * k, 0, blocked.shape[1] * k, 60.0)
    free = robot_free(blocked, 0.5, k)
    rows, cols = np.nonzero(free)
    pick = rng.choice(len(rows), size=min(400, len(rows)), replace=False)
    # Random valid robot points in robot-free sub-cells.
    q = np.column_stack([(cols[pick] + rng.random(len(pick))) / k, (rows[pick] + rng.random(len(pick))) / k])
    for step in range(1, 61):
        o = world.step()[0]
        near = np.hypot(*(q - o).T) < 1.0
        if near.any():
            sub = np.floor(q[near] * k).astype(int)
            assert (a[sub[:, 1], sub[:, 0]] <= step * sc.dt + 1e-9).all()


def test_arrival_bounds_only_grow_and_go_around_walls():
    blocked = np.zeros((10, 30), dtype=bool)
    blocked[2:, 15] = True  # a wall with a gap at the bottom rows 0..1
    arr = ObstacleArrival(blocked, 2, np.array([0.5]), np.array([1.0]))
    arr.sight([0], [[12.5, 8.5]], 0.0)
    first = arr.window(0, 20, 0, 60, 100.0).copy()
    # Just behind the wall: 5 cells away in a straight line (arrival about 7), 17 around it (the
    # 8-connected bound counts a diagonal step as one side, so it sees at least 6.5 + 6.5 less slack).
    behind = first[17, 35]
    assert behind >= (12.0 - 1.0) / 0.5
    arr.sight([0], [[13.0, 8.0]], 1.0)  # seen again, close to the old place
    second = arr.window(0, 20, 0, 60, 100.0)
    assert (second >= first).all()


def test_touched_lists_every_square_a_segment_meets_with_its_exit():
    cells = {(ix, iy): s for ix, iy, s in touched(np.array([0.5, 0.5]), np.array([2.5, 0.5]))}
    assert cells == pytest.approx({(0, 0): 0.25, (1, 0): 0.75, (2, 0): 1.0}, abs=1e-6)
    diag = {(ix, iy) for ix, iy, _ in touched(np.array([0.5, 0.5]), np.array([1.5, 1.5]))}
    assert diag == {(0, 0), (1, 0), (0, 1), (1, 1)}  # through the shared corner


def test_escape_config_is_validated_and_auto_means_walls_and_room():
    with pytest.raises(ConfigError, match="escape"):
        CheckResetConfig(escape="maybe")
    with pytest.raises(ConfigError, match="escape_horizon"):
        CheckResetConfig(escape_horizon=0)
    auto = CheckResetConfig()
    assert escapes_on(auto, ocr.preset("maze")) and escapes_on(auto, ocr.preset("rooms"))
    assert not escapes_on(auto, ocr.preset("default")) and not escapes_on(auto, ocr.preset("dense"))
    assert not escapes_on(auto, ocr.preset("maze", footprint="risk"))
    assert not escapes_on(auto, ocr.preset("maze", sensor_range=30.0))
    # A car's escapes are its own moves (policies/pose_escape.py).
    assert escapes_on(CheckResetConfig(escape="on"), ocr.preset("maze", robot_model="car"))


# -- a corridor entered from both ends ---------------------------------------------------------------------

ROOM, LENGTH = 20, 16


def _corridor() -> tuple[ocr.Scenario, float]:
    w = 2 * ROOM + LENGTH
    blocked = np.ones((ROOM, w), dtype=bool)
    blocked[:, :ROOM] = False
    blocked[:, ROOM + LENGTH:] = False
    y0 = (ROOM - 3) // 2
    blocked[y0:y0 + 3, ROOM:ROOM + LENGTH] = False  # a corridor 3 cells wide: no passing an obstacle in it
    sc = ocr.Scenario(name="corridor", width=w, height=ROOM, static_map=blocked, start=(10.5, 4.5),
                      goal=(w - 10.5, 4.5), obstacle_count=2, obstacle_speed=0.5, obstacle_motion="bounce",
                      footprint="disc", spawn_clearance=0.0, max_steps=400, seed=0)
    return sc, y0 + 1.5


def _run_corridor(monkeypatch, escape: str, planner: str):
    sc, mid = _corridor()

    class BothEnds(World):
        """One obstacle walks into the corridor behind the robot, one comes from the far end."""

        def __init__(self, scenario, rng):
            super().__init__(scenario, rng)
            self.positions = np.array([[2.0, mid], [ROOM + LENGTH + 4.0, mid]])
            self.velocities = np.array([[0.5, 0.0], [-0.5, 0.0]])

    monkeypatch.setattr(simulation, "World", BothEnds)
    pc = planner_config(planner)
    sim = simulation.Simulation(sc, lambda i, s, rng: CheckAndReset(s, pc, CheckResetConfig(escape=escape), rng))
    sim.run()
    return sim.result()


@pytest.mark.parametrize("planner", ["GridSearch", "RRTConnect"])
def test_a_corridor_entered_from_both_ends_corners_the_old_loop_not_the_new(monkeypatch, planner):
    old = _run_corridor(monkeypatch, "off", planner)
    assert old.summary()["unsafe_steps"] > 0  # walked in, got caught between the two
    assert not audit_trace(old.trace, substeps=10).clean
    new = _run_corridor(monkeypatch, "on", planner)
    assert new.summary()["unsafe_steps"] == 0 and new.collisions == 0
    rep = audit_trace(new.trace, substeps=10)
    assert rep.clean, rep.describe()
    assert new.reached_goal  # it waited for its chance and went through


# -- random small corridor maps ----------------------------------------------------------------------------


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          phases=[Phase.explicit, Phase.generate])  # whole episodes: no shrinking
@given(map_seed=st.integers(0, 10_000), seed=st.integers(0, 10_000), corridor=st.sampled_from([3, 4, 5]))
def test_no_cornered_step_when_the_start_holds_a_full_escape(map_seed, seed, corridor):
    blocked = maps.maze(31, 31, map_seed, corridor=corridor, wall=1)
    start, goal = maps.default_endpoints(blocked)
    sc = ocr.Scenario(width=31, height=31, static_map=blocked, start=start, goal=goal, obstacle_count=3,
                      obstacle_speed=0.5, footprint="disc", spawn_clearance=3.0, max_steps=250, seed=seed)
    cfg = CheckResetConfig(escape="on")
    # Does the start hold a full escape after the survey? (the property's premise)
    # RRTConnect: GridSearch's plans can leave the map's box at its border on such maps (reported).
    pol = CheckAndReset(sc, planner_config("RRTConnect"), cfg, np.random.default_rng(0))
    sim = simulation.Simulation(sc, lambda i, s, rng: pol)
    sim.reset()
    esc = Escapes(sc, cfg.cells_per_unit, escape_horizon(cfg, sc))
    if not esc.depths(pol.belief, np.array([start]), 0.0)[0]:
        return  # no refuge at the start: the property says nothing
    r = ocr.run_episode(sc, planner="RRTConnect", policy_config=cfg)
    assert r.summary()["unsafe_steps"] == 0
    assert r.collisions == 0
    assert audit_trace(r.trace, substeps=10).clean
