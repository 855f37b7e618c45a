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
from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.policies.check_and_reset import CheckAndReset, CheckResetConfig, escape_horizon, escapes_on
from ompl_checkreset.policies.escape import Escapes, pieces, robot_free
from ompl_checkreset.sensor import Sensor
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


def test_pieces_give_the_squares_holding_each_stretch_and_when_it_ends():
    # Along a lattice line: each stretch lies in the two squares beside it (either one's bound holds there).
    along = pieces(np.array([0.0, 1.0]), np.array([2.0, 1.0]))
    assert [(set(sq), s) for sq, s in along] == [({(0, 0), (0, 1)}, pytest.approx(0.5)),
                                                 ({(1, 0), (1, 1)}, pytest.approx(1.0))]
    # Through the inside of squares, a diagonal crossing a node: one square per stretch.
    diag = pieces(np.array([0.5, 0.5]), np.array([1.5, 1.5]))
    assert [sq for sq, _ in diag] == [((0, 0),), ((1, 1),)]
    # A point on a node is in four squares; off the lattice in one.
    assert set(pieces(np.array([3.0, 2.0]), np.array([3.0, 2.0]))[0][0]) == {(2, 1), (3, 1), (2, 2), (3, 2)}
    assert pieces(np.array([3.2, 2.7]), np.array([3.2, 2.7])) == [(((3, 2),), 1.0)]
    # A rounding error off a line is one square: the conservative side.
    assert len(pieces(np.array([0.0, 1.0 + 1e-12]), np.array([1.0, 1.0 + 1e-12]))[0][0]) == 1


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000), speed=st.floats(0.2, 1.0))
def test_a_point_is_safe_until_the_latest_bound_of_the_squares_holding_it(seed, speed):
    """The escape lattice's nodes and edges lie in two or four closed sub-cells; the largest of their
    bounds is what the test uses there. An obstacle walking at its speed bound, seen again at every step
    (the bounds folded in by a maximum), never comes within reach of such a point before it."""
    rng = np.random.default_rng(seed)
    blocked = _small_maze(seed % 50, corridor=2)
    h, w = blocked.shape
    sc = ocr.Scenario(width=w, height=h, static_map=blocked, start=(1.5, 1.5), goal=(22.5, 16.5),
                      obstacle_count=1, obstacle_speed=speed, obstacle_motion="bounce", spawn_clearance=0.0,
                      seed=seed, robot_radius=0.35)
    world = World(sc, rng)
    k, reach = 2, 0.85
    arr = ObstacleArrival(blocked, k, np.array([speed]), np.array([reach]))
    nodes = Escapes(sc, k, 12).nodes
    ii, jj = np.nonzero(nodes)
    pick = rng.choice(len(ii), size=min(300, len(ii)), replace=False)
    # Nodes, and points halfway along lattice edges from them (valid: the lattice lemma).
    q = np.column_stack([jj[pick] / k, ii[pick] / k])
    q = np.vstack([q, q + [[0.5 / k, 0.0]]])
    q = q[~segments_hit_static(q, q, 0.35, blocked)]
    latest = np.full(len(q), -np.inf)
    for step in range(0, 40):
        o = world.positions[0] if step == 0 else world.step()[0]
        arr.sight([0], [o], float(step))
        a = arr.window(0, h * k, 0, w * k, 100.0)  # exact up to t = 100, past the walk
        for n, p in enumerate(q):
            squares = pieces(p * k, p * k)[0][0]
            b = max(a[iy, ix] for ix, iy in squares if 0 <= ix < w * k and 0 <= iy < h * k)
            latest[n] = max(latest[n], b)  # bounds only grow
        near = np.hypot(*(q - o).T) < reach
        assert (latest[near] <= step * sc.dt + 1e-9).all()
    assert max(len(f) for f in arr._folds) <= 4  # folds of nearby sightings merge (no pile-up)


def _corridor2(obstacle: tuple[float, float]) -> tuple[ocr.Scenario, Belief]:
    """A 2-cell corridor (y in [1, 3]) with one obstacle at ``obstacle``, seen at t = 0."""
    blocked = np.zeros((4, 40), dtype=bool)
    blocked[0], blocked[3] = True, True
    sc = ocr.Scenario(width=40, height=4, static_map=blocked, start=(2.5, 2.0), goal=(37.5, 2.0),
                      robot_radius=0.35, obstacle_count=1, obstacle_speed=0.3, footprint="disc",
                      spawn_clearance=0.0, seed=0)
    world = World(sc, np.random.default_rng(0))
    world.positions = np.array([obstacle], dtype=float)
    belief = Belief(sc, 2)
    belief.survey(Sensor(world, np.inf), np.array(sc.start))
    return sc, belief


def test_a_robot_beside_an_obstacle_in_a_two_cell_corridor_holds_an_escape_ahead():
    """The cause of issue 15's corridor timeouts: an obstacle (radius 0.5) hugging one wall of a 2-cell
    corridor leaves room for a robot of radius 0.35 along the other (centres 1.12 apart, 0.85 needed), but
    the old escape lattice (sub-cell centres, 0.75 and 1.25 from the wall) had no point there and judged
    a sub-cell by its point nearest the obstacle: beside it no escape, so the robot never passed. On
    the node lattice (0.5 from the wall) it holds a full one, running ahead along the wall."""
    sc, belief = _corridor2((9.5, 2.5))
    esc = Escapes(sc, 2, 12)
    here = np.array([[10.0, 1.5]])
    assert esc.depth_of(belief, here, 0.0, 12)[0] == 12
    # Squarely beside it (centres 1.0 apart) the footprint reaches the robot's way within half a step.
    assert esc.depth_of(belief, np.array([[9.5, 1.5]]), 0.0, 12)[0] < 12


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), x=st.floats(4.0, 30.0), y=st.floats(1.5, 2.5))
def test_every_escape_found_is_one_when_checked_densely(seed, x, y):
    """Soundness of the one-pass depth: rebuild an escape of the depth found (a stay, a first move, node
    moves) by a search over the same moves checked independently: walls exactly along each move, and at
    41 instants per step the robot's point in some closed sub-cell whose bound is later."""
    rng = np.random.default_rng(seed)
    sc, belief = _corridor2((float(rng.uniform(4.0, 30.0)), float(rng.uniform(1.5, 2.5))))
    esc = Escapes(sc, 2, 12)
    q = np.array([x, y])
    if segments_hit_static(q, q, sc.robot_radius, sc.blocked)[0]:
        return
    cap = 5
    found = int(esc.depth_of(belief, q[None, :], 0.0, cap)[0])
    k = esc.k
    a = esc._raster(belief, 0, 4 * k, 0, 40 * k, 10.0)

    def safe_at(p, t):
        return any(a[iy, ix] > t for ix, iy in pieces(p * k, p * k)[0][0]
                   if 0 <= ix < 40 * k and 0 <= iy < 4 * k)

    def move_ok(p0, p1, t):
        if segments_hit_static(p0, p1, sc.robot_radius, sc.blocked)[0]:
            return False
        return all(safe_at(p0 + s * (p1 - p0), t + s * sc.dt) for s in np.linspace(0.0, 1.0, 41))

    def run(p, j):  # the longest run of safe node moves from node p at time j, up to cap - j
        if j >= cap:
            return 0
        best = 0
        for dy, dx in esc.offsets:
            n = p + np.array([dx, dy]) / k
            if move_ok(p, n, j * sc.dt):
                best = max(best, 1 + run(n, j + 1))
                if best == cap - j:
                    break
        return best

    stay = 0
    while stay < cap and all(safe_at(q, s) for s in np.linspace(0.0, stay + 1.0, 8 * (stay + 1))):
        stay += 1
    dense = stay
    for m in range(cap):
        if m and not all(safe_at(q, s) for s in np.linspace(0.0, float(m), 8 * m)):
            break
        for n in esc.first_moves(q):
            if move_ok(q, n, float(m)):
                dense = max(dense, m + 1 + run(n, m + 1))
    assert found <= dense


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
