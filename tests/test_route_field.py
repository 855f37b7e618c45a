"""GridSearch's fast path on big walled maps (planners/route_field.py): a static cost-to-go from the goal,
built once, a window search around the start and the static route beyond.

Run here on small generated mazes with the size threshold and the window lowered (the same code as on a
1024 x 1024 maze, where benchmarks/big_maps.py measures it)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ompl_checkreset import maps
from ompl_checkreset.geometry import static_raster
from ompl_checkreset.planners import route_field
from ompl_checkreset.planners.common import RasterLine, centres_outside, polyline_length
from ompl_checkreset.planners.grid_search import plan_on_raster

K = 2
MARGIN = 2  # sub-cells: the bridge's GridSearch keeps one cell (MARGIN_CELLS) at k = 2
RADIUS = 0.5


def _walls(seed: int, side: int = 40) -> np.ndarray:
    grid = maps.maze(side, side, seed, corridor=5, wall=1)
    walls = static_raster(grid, RADIUS, K, 0.125)
    walls.setflags(write=False)
    return walls


def _free_point(walls: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A point (cells) in a free sub-cell whose 3 x 3 neighbourhood is free."""
    free = ~walls
    roomy = free[1:-1, 1:-1] & free[:-2, 1:-1] & free[2:, 1:-1] & free[1:-1, :-2] & free[1:-1, 2:]
    r, c = np.nonzero(roomy)
    i = rng.integers(len(r))
    return np.array([(c[i] + 1 + 0.5) / K, (r[i] + 1 + 0.5) / K])


def _marks(walls: np.ndarray, rng: np.random.Generator, n: int, keep: list[np.ndarray]) -> np.ndarray:
    """``walls`` with ``n`` discs of radius 1.5 cells marked, none within 2.5 cells of the points ``keep``."""
    out = walls.copy()
    rows, cols = walls.shape
    yy, xx = (np.mgrid[0:rows, 0:cols] + 0.5) / K
    for _ in range(n):
        c = rng.uniform(0, [cols / K, rows / K])
        if min(np.hypot(*(c - p)) for p in keep) < 4.0:
            continue
        out |= np.hypot(xx - c[0], yy - c[1]) <= 1.5
    return out


def _valid_on(raster: np.ndarray, path: np.ndarray, box) -> bool:
    """Every segment of ``path`` (cells) clear of ``raster`` by the exact test."""
    line = RasterLine(raster, box)
    uw = path * K
    return all(line.clear(a[0], a[1], b[0], b[1]) for a, b in zip(uw[:-1], uw[1:], strict=True))


def _box(walls: np.ndarray):
    rows, cols = walls.shape
    lo, hi = RADIUS * K, (cols / K - RADIUS) * K
    return (lo, lo, hi, (rows / K - RADIUS) * K)


def _plan(blocked, walls, start, goal, fast: bool, **kw):
    stats: dict = {}
    path = plan_on_raster(blocked, K, start, goal, margin=MARGIN, walls=walls, box=_box(walls), stats=stats,
                          field_min_subcells=0 if fast else 2**62, **kw)
    return path, stats


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 5), case=st.integers(0, 2**32 - 1), marks=st.integers(0, 12),
       window=st.sampled_from([16, 24, 40, 64]))
def test_fast_path_is_as_valid_as_the_full_search_and_never_longer(seed, case, marks, window):
    """A plan from the field is valid on the raster (exact segment test) wherever the full search's is; a
    complete one is no longer than the full search's grid path when both keep the clearance; a partial one
    starts a path whose lower bound is no more than the full search's length."""
    walls = _walls(seed)
    rng = np.random.default_rng(case)
    start, goal = _free_point(walls, rng), _free_point(walls, rng)
    blocked = _marks(walls, rng, marks, [start, goal])
    full, fs = _plan(blocked, walls, start, goal, fast=False)
    fast, st_ = _plan(blocked, walls, start, goal, fast=True, partial_ok=True, field_window=window)
    box = _box(walls)
    if fast is None:
        assert full is None  # no exit from the window: there is no path at all
        return
    assert np.allclose(fast[0], start)
    assert _valid_on(blocked | centres_outside(blocked.shape, box), fast, box)
    if not st_.get("route"):
        return  # the whole-raster search decided (route_field.FULL)
    if st_["partial"]:
        assert not np.allclose(fast[-1], goal)
    else:
        assert np.allclose(fast[-1], goal)
    if full is None:
        return
    if fs["clearance"] and st_["kept"] and st_["grown"]:
        tol = 1e-3 * fs["grid_length"] + 1e-6
        assert st_["bound"] <= fs["grid_length"] + tol
        if not st_["partial"]:
            assert st_["grid_length"] <= fs["grid_length"] + tol
            assert polyline_length(fast) <= fs["grid_length"] + tol


def test_the_field_is_built_once_and_reused_across_replans():
    """Replans from new starts against new marks reuse the field of the same map and goal; another map
    (or goal) builds a new one."""
    walls = _walls(3)
    rng = np.random.default_rng(7)
    goal = _free_point(walls, rng)
    before = route_field.RouteField.builds
    for _ in range(6):
        start = _free_point(walls, rng)
        blocked = _marks(walls, rng, 6, [start, goal])
        path, stats = _plan(blocked, walls, start, goal, fast=True, partial_ok=True, field_window=24)
        assert path is not None and stats.get("route")
    assert route_field.RouteField.builds == before + 1
    other = _walls(4)
    _plan(other.copy(), other, _free_point(other, rng), _free_point(other, rng), fast=True, field_window=24)
    assert route_field.RouteField.builds == before + 2


def _corridor_case():
    """A maze, a start, a goal far along it, and the static plan between them."""
    walls = _walls(1, side=60)
    rng = np.random.default_rng(3)
    best = None
    for _ in range(40):
        s, g = _free_point(walls, rng), _free_point(walls, rng)
        path, stats = _plan(walls.copy(), walls, s, g, fast=True, field_window=24)
        if path is not None and stats.get("route") and (best is None or stats["grid_length"] > best[3]):
            best = (s, g, path, stats["grid_length"])
    return walls, best[0], best[1], best[2]


def _disc(shape, centre, radius):
    rows, cols = shape
    yy, xx = (np.mgrid[0:rows, 0:cols] + 0.5) / K
    return np.hypot(xx - centre[0], yy - centre[1]) <= radius


def _point_along(path: np.ndarray, dist: float) -> np.ndarray:
    seg = np.hypot(*np.diff(path, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    i = min(int(np.searchsorted(cum, dist)) - 1, len(seg) - 1)
    f = (dist - cum[i]) / seg[i]
    return path[i] + f * (path[i + 1] - path[i])


def test_a_marked_region_near_the_robot_is_respected():
    """A mark on the static route inside the window: the plan goes round it (or the planner finds none);
    it never crosses it."""
    walls, start, goal, static = _corridor_case()
    mark = _disc(walls.shape, _point_along(static, 6.0), 1.0)
    blocked = walls | mark
    path, stats = _plan(blocked, walls, start, goal, fast=True, partial_ok=True, field_window=24)
    box = _box(walls)
    assert not _valid_on(blocked, static, box)  # the static plan crosses the mark
    assert path is not None and stats.get("route")
    assert _valid_on(blocked | centres_outside(blocked.shape, box), path, box)


def test_a_mark_beyond_the_window_ends_a_horizon_plan_before_it():
    """A mark on the route beyond the window: with partial plans allowed the plan ends before it (valid, short
    of the goal); without, the whole-raster search plans round it."""
    walls, start, goal, static = _corridor_case()
    length = polyline_length(static)
    mark = _disc(walls.shape, _point_along(static, 0.7 * length), 1.0)
    blocked = walls | mark
    box = _box(walls)
    path, stats = _plan(blocked, walls, start, goal, fast=True, partial_ok=True, field_window=16)
    assert path is not None and stats["route"] and stats["partial"]
    assert _valid_on(blocked, path, box)
    assert polyline_length(path) < 0.7 * length
    whole, stats = _plan(blocked, walls, start, goal, fast=True, partial_ok=False, field_window=16)
    if whole is not None:
        assert not stats.get("partial") and np.allclose(whole[-1], goal)
        assert _valid_on(blocked, whole, box)


def test_small_maps_are_searched_whole():
    """Below the size threshold (every preset) GridSearch does not take the fast path."""
    walls = _walls(0)
    rng = np.random.default_rng(0)
    s, g = _free_point(walls, rng), _free_point(walls, rng)
    stats: dict = {}
    plan_on_raster(walls.copy(), K, s, g, margin=MARGIN, walls=walls, box=_box(walls), stats=stats)
    assert walls.size < route_field.FIELD_MIN_SUBCELLS and "route" not in stats
    assert math.isfinite(stats["grid_length"])


@pytest.mark.parametrize("seed", [0])
def test_an_episode_plans_on_the_field_once_and_arrives(monkeypatch, seed):
    """The loop with the fast path on a generated maze (threshold and window lowered): one field for the
    whole episode, horizon plans followed, the goal reached with no collision."""
    from ompl_checkreset.episode import run_episode
    from ompl_checkreset.scenario import build_scenario

    monkeypatch.setattr(route_field, "FIELD_MIN_SUBCELLS", 0)
    monkeypatch.setattr(route_field, "WINDOW", 40)
    monkeypatch.setattr(route_field, "HORIZON", 60)
    sc = build_scenario("maze", overrides=dict(width=61, height=61, obstacle_count=4, seed=seed, max_steps=3000))
    before = route_field.RouteField.builds
    r = run_episode(sc, "GridSearch")
    assert r.reached_goal and r.collisions == 0
    assert r.replans > 1
    assert route_field.RouteField.builds == before + 1


def test_a_plan_does_not_depend_on_the_queries_before_it():
    """The same query gives the same plan on a fresh field and on one that answered other queries first
    (the clearance rule is judged per query; runs are pure functions of their inputs)."""
    walls = _walls(5)
    rng = np.random.default_rng(11)
    goal = _free_point(walls, rng)
    queries = [(_free_point(walls, rng), _marks(walls, rng, 5, [goal])) for _ in range(5)]
    first = []
    for s, b in queries:
        route_field._fields.clear()
        first.append(_plan(b | walls, walls, s, goal, fast=True, partial_ok=True, field_window=24)[0])
    route_field._fields.clear()
    for (s, b), want in zip(reversed(queries), reversed(first), strict=True):
        got = _plan(b | walls, walls, s, goal, fast=True, partial_ok=True, field_window=24)[0]
        assert (got is None and want is None) or np.array_equal(got, want)


def test_a_512_maze_arrives_on_the_field_with_its_own_thresholds():
    """End to end at the real size threshold (a 512 x 512 maze is 2^20 sub-cells): one field, horizon
    plans through the OMPL bridge, the goal reached, no collision (slow: 15 to 30 s)."""
    from ompl_checkreset.episode import run_episode, shortest_path_bound
    from ompl_checkreset.planning import PlannerConfig
    from ompl_checkreset.scenario import build_scenario

    sc = build_scenario("maze", overrides=dict(width=512, height=512, obstacle_count=10, seed=3))
    bound = shortest_path_bound(sc, sc.start, sc.goal, PlannerConfig("GridSearch").margin)
    sc = sc.replace(max_steps=2 * sc.steps_needed(bound))
    before = route_field.RouteField.builds
    r = run_episode(sc, "GridSearch")
    assert r.reached_goal and r.collisions == 0 and r.failed_plans == 0
    assert route_field.RouteField.builds == before + 1
    tr = r.trace
    ends = tr.plan_points[tr.plan_offsets[1:] - 1]
    assert (np.hypot(*(ends - np.asarray(sc.goal)).T) > sc.goal_tolerance).any()  # some were horizon plans


def test_with_nothing_marked_the_plan_reaches_the_goal():
    """No marks anywhere (no obstacle): the plan follows the static route to the goal whatever the horizon
    (a horizon plan would only cost a check at its end)."""
    walls, start, goal, static = _corridor_case()
    path, stats = _plan(walls.copy(), walls, start, goal, fast=True, partial_ok=True, field_window=16,
                        field_horizon=8)
    assert stats["route"] and not stats["partial"] and np.allclose(path[-1], goal)
    assert _valid_on(walls, path, _box(walls))
