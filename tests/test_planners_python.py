"""The planners written in Python (ompl_checkreset/planners/): GridSearch, SafeInterval, VoronoiRoadmap.

- GridSearch's grid path is as long as an independent scipy.sparse.csgraph.dijkstra on the same
  8-connected graph (no corner cutting), never longer after shortening, and the shortened path stays
  in free sub-cells at fine sampling; the exact segment test never accepts a segment that dense
  sampling finds blocked.
- SafeInterval's timed plans never meet a footprint at their own times (re-checked by sampling with
  ``Footprints.covers``, not the segment test the planner uses), and its arrival is never later than
  a brute-force time-expanded search that may wait, on small worlds; worst case and risk footprints.
- Each planner runs in a plain SimpleSetup, through ``run_episode`` (SafeInterval in space-time too),
  in a bench sweep, from the CLI, and is deterministic; the example runs.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import ompl_checkreset as ocr
from ompl_checkreset.planners import grid_search as gs
from ompl_checkreset.planners import safe_interval as sip
from ompl_checkreset.planners.common import RasterLine, polyline_length
from ompl_checkreset.planners.grid_search import GridSearch, grid_path, plan_on_raster
from ompl_checkreset.planners.safe_interval import SafeInterval
from ompl_checkreset.planners.voronoi_roadmap import VoronoiRoadmap
from ompl_checkreset.planning import PLANNERS, PlannerConfig
from ompl_checkreset.policies.check_and_reset import CheckResetConfig
from validity.arrival import Window
from validity.footprints import Footprints
from validity.spacetime import TimedValidity

PYTHON_PLANNERS = ("GridSearch", "SafeInterval", "VoronoiRoadmap")
EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def random_raster(seed: int, shape=(48, 64), blobs: int = 14) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rows, cols = shape
    b = np.zeros(shape, dtype=bool)
    for _ in range(blobs):
        r, c = rng.integers(0, rows), rng.integers(0, cols)
        h, w = rng.integers(1, 9, size=2)
        b[r : r + h, c : c + w] = True
    b[:3, :3] = False
    b[-3:, -3:] = False
    return b


def scipy_octile(blocked: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> float:
    """Shortest 8-connected path length without corner cutting, by scipy's Dijkstra (independent)."""
    rows, cols = blocked.shape
    free = ~blocked
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for r in range(rows):
            for c in range(cols):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols) or not (free[r, c] and free[r2, c2]):
                    continue
                if dr and dc and not (free[r2, c] and free[r, c2]):
                    continue
                src.append(idx[r, c])
                dst.append(idx[r2, c2])
                w.append(math.sqrt(2.0) if dr and dc else 1.0)
    graph = coo_matrix((w, (src, dst)), shape=(rows * cols, rows * cols)).tocsr()
    return float(dijkstra(graph, directed=False, indices=idx[s])[idx[g]])


def cell_steps_ok(cells: np.ndarray, blocked: np.ndarray) -> bool:
    d = np.diff(cells, axis=0)
    if not (np.abs(d).max(axis=1) == 1).all():
        return False
    for (r, c), (dr, dc) in zip(cells[:-1], d, strict=True):
        if blocked[r + dr, c + dc] or (dr and dc and (blocked[r + dr, c] or blocked[r, c + dc])):
            return False
    return not blocked[cells[0][0], cells[0][1]]


def samples_free(path_uw: np.ndarray, blocked: np.ndarray, step: float = 0.01) -> bool:
    """Every point every ``step`` grid units along the polyline lies in a free sub-cell (floor lookup,
    far edges to the last sub-cells, as ``validity.ompl_adapter.raster_validity_fn``)."""
    rows, cols = blocked.shape
    for a, b in zip(path_uw[:-1], path_uw[1:], strict=True):
        n = max(2, int(math.ceil(math.dist(a, b) / step)) + 1)
        p = a + np.linspace(0, 1, n)[:, None] * (b - a)
        if (p < 0).any() or (p[:, 0] > cols).any() or (p[:, 1] > rows).any():
            return False
        c = np.minimum(np.floor(p[:, 0]).astype(int), cols - 1)
        r = np.minimum(np.floor(p[:, 1]).astype(int), rows - 1)
        if blocked[r, c].any():
            return False
    return True


@pytest.mark.parametrize("seed", range(8))
def test_grid_path_is_as_long_as_scipy_dijkstra_on_the_same_graph(seed):
    b = random_raster(seed)
    s, g = (1, 1), (b.shape[0] - 2, b.shape[1] - 2)
    want = scipy_octile(b, s, g)
    cells, exact_length = grid_path(b, s, g, exact=True)
    if not np.isfinite(want):
        assert cells is None
        return
    assert cell_steps_ok(cells, b)
    assert tuple(cells[0]) == s and tuple(cells[-1]) == g
    assert exact_length == pytest.approx(want, abs=1e-9)
    # The default search breaks ties toward the goal: within a relative 1 / Q of the shortest.
    cells, length = grid_path(b, s, g)
    assert cell_steps_ok(cells, b)
    assert want - 1e-9 <= length <= want * (1 + 1e-4)


@pytest.mark.parametrize("seed", range(8))
def test_shortening_never_lengthens_and_stays_free_at_fine_sampling(seed):
    b = random_raster(100 + seed, shape=(60, 60), blobs=18)
    k = 2
    start, goal = np.array([0.8, 0.6]), np.array([29.3, 29.6])
    raw = plan_on_raster(b, k, start, goal, shorten=False)
    short = plan_on_raster(b, k, start, goal)
    if raw is None:
        assert short is None
        return
    assert np.allclose(short[0], start) and np.allclose(short[-1], goal)
    assert polyline_length(short) <= polyline_length(raw) + 1e-9
    assert samples_free(short * k, b)
    # With a margin the path keeps its clearance where it can (and is valid on the raster itself).
    wide = plan_on_raster(b, k, start, goal, margin=2)
    assert wide is not None and samples_free(wide * k, b)


def test_the_exact_segment_test_never_accepts_what_dense_sampling_finds_blocked():
    b = random_raster(7, shape=(30, 30), blobs=25)
    line = RasterLine(b)
    rng = np.random.default_rng(0)
    accepted = 0
    for _ in range(3000):
        p, q = rng.uniform(0, 30, size=2), rng.uniform(0, 30, size=2)
        if rng.random() < 0.2:  # axis-aligned and on grid lines too
            q[rng.integers(2)] = p[rng.integers(2)] if rng.random() < 0.5 else np.floor(q[0])
        if line.clear(*p, *q):
            accepted += 1
            assert samples_free(np.vstack([p, q]), b, step=0.002)
    assert accepted > 50


def test_grid_search_keeps_clear_of_the_raster_edge_and_handles_blocked_ends():
    b = np.zeros((10, 10), dtype=bool)
    assert grid_path(b, (0, 0), (9, 9))[1] == pytest.approx(9 * math.sqrt(2))
    b[5, :] = True
    assert grid_path(b, (0, 0), (9, 9))[0] is None
    assert grid_path(b, (5, 5), (9, 9))[0] is None


# -- SafeInterval ---------------------------------------------------------------------------------


def small_world(seed: int, risk: bool, shape: str = "disc", n: int = 8, speed: float = 0.12):
    rng = np.random.default_rng(seed)
    size = 24.0
    centers = rng.uniform(3, size - 3, size=(n, 2))
    seen = -rng.uniform(0, 3, size=n)
    fp = Footprints(centers, seen, np.full(n, speed), np.full(n, 1.0), shape,
                    risk_eps=1e-2 if risk else None, dt=1.0)
    k = 2
    static = np.zeros((int(size * k), int(size * k)), dtype=bool)
    static[20:24, 8:30] = True  # a wall
    v = TimedValidity(fp, static, k, 1.0, 0.25)
    return v, size


def plan_timed(v: TimedValidity, size: float, start, goal, t0=0.0, horizon=60.0):
    lo, hi = (0.5, 0.5), (size - 0.5, size - 0.5)
    fast = v.prepare(lo, hi, t0 + horizon, t0)
    return sip.earliest_arrival(fast, v.cells_per_unit, np.asarray(start, float), t0, np.asarray(goal, float),
                                0.5, lo, hi, t0 + horizon), fast


def brute_force_arrival(v: TimedValidity, size: float, start_rc, goal_rc, t0: float, horizon: float):
    """The earliest arrival at ``goal_rc`` by a time-expanded search over (cell, step): moves between
    4-neighbours and waits, each taking one step of 1 / (k v); a state at time t is allowed when
    SafeInterval's deadline rule allows it (t + sqrt 2 / (k v) before its 3 x 3 block's deadline)."""
    k, speed = v.cells_per_unit, v.max_speed
    lo, hi = (0.5, 0.5), (size - 0.5, size - 0.5)
    fast = v.prepare(lo, hi, t0 + horizon, t0)
    win = Window.around(lo, hi, k, v.static_blocked.shape, pad=1)
    dl = sip._block_min(sip.deadlines(fast, k, win, t0, t0 + horizon))
    h = 1.0 / (k * speed)
    move = math.sqrt(2.0) * h
    s = (start_rc[0] - win.r0, start_rc[1] - win.c0)
    g = (goal_rc[0] - win.r0, goal_rc[1] - win.c0)
    frontier = {s}
    for n in range(1, int(horizon / h) + 1):
        t = t0 + n * h
        nxt = set()
        for r, c in frontier:
            for dr, dc in ((0, 0), (0, 1), (0, -1), (1, 0), (-1, 0)):
                r2, c2 = r + dr, c + dc
                if 0 <= r2 < dl.shape[0] and 0 <= c2 < dl.shape[1] and t + move < dl[r2, c2]:
                    nxt.add((r2, c2))
        if g in nxt:
            return t
        frontier = nxt
        if not frontier:
            return math.inf
    return math.inf


def sampled_clear(v: TimedValidity, pts: np.ndarray, times: np.ndarray, dt: float = 0.01) -> bool:
    ts = np.arange(times[0], times[-1], dt)
    xy = np.column_stack([np.interp(ts, times, pts[:, 0]), np.interp(ts, times, pts[:, 1])])
    k = v.cells_per_unit
    if v.static_blocked[np.floor(xy[:, 1] * k).astype(int), np.floor(xy[:, 0] * k).astype(int)].any():
        return False
    return not any(v.footprints.covers(p[None], t)[0] for p, t in zip(xy, ts, strict=True))


@pytest.mark.parametrize("shape,risk", [("disc", False), ("square", False), ("disc", True)])
@pytest.mark.parametrize("seed", range(6))
def test_safe_interval_plans_never_meet_a_footprint_and_arrive_no_later_than_brute_force(seed, shape, risk):
    v, size = small_world(seed, risk, shape)
    start, goal = np.array([2.25, 2.25]), np.array([21.25, 21.75])  # sub-cell centres
    out, _ = plan_timed(v, size, start, goal)
    if out is None:
        return
    pts, times, exact = out
    assert np.allclose(pts[0], start) and times[0] == 0.0
    assert (np.diff(times) > 0).all()
    # Full speed on every motion, and clear at every instant (sampled, with covers, not the segment test).
    assert np.allclose(np.hypot(*np.diff(pts, axis=0).T), np.diff(times) * v.max_speed)
    assert sampled_clear(v, pts, times)
    bf = brute_force_arrival(v, size, (int(start[1] * 2), int(start[0] * 2)), (int(goal[1] * 2), int(goal[0] * 2)),
                             0.0, 60.0)
    if np.isfinite(bf):
        assert exact, "brute force reaches the goal, SafeInterval does not"
        assert times[-1] <= bf + 1e-9
    assert times[-1] >= math.dist(start, pts[-1]) / v.max_speed - 1e-9


def test_the_brute_force_comparison_is_not_vacuous():
    # The worlds above: the brute force reaches the goal in 7 of the 18 (the others time out or start covered).
    reached = [np.isfinite(brute_force_arrival(*small_world(seed, risk, shape), (4, 4), (43, 42), 0.0, 60.0))
               for shape, risk in (("disc", False), ("square", False), ("disc", True)) for seed in range(6)]
    assert sum(reached) >= 6


def test_safe_interval_gives_an_approximate_plan_toward_an_unreachable_goal():
    v, size = small_world(1, False, n=14)
    out, _ = plan_timed(v, size, [2.25, 2.25], [21.25, 21.75], horizon=8.0)
    pts, times, exact = out
    assert not exact and times[-1] <= 8.0 + 1e-9
    assert math.dist(pts[-1], (21.25, 21.75)) < math.dist(pts[0], (21.25, 21.75))
    assert sampled_clear(v, pts, times)


# -- in OMPL, in the loop, in bench, from the CLI --------------------------------------------------


def simple_setup(discs: np.ndarray) -> og.SimpleSetup:
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(30.0)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(
        lambda s: bool(np.all(np.hypot(discs[:, 0] - s[0], discs[:, 1] - s[1]) > discs[:, 2])))
    ss.getSpaceInformation().setStateValidityCheckingResolution(0.002)
    a, b = space.allocState(), space.allocState()
    a[0], a[1] = 1.0, 1.0
    b[0], b[1] = 29.0, 28.0
    ss.setStartAndGoalStates(a, b, 0.1)
    return ss


@pytest.mark.parametrize("cls", [GridSearch, SafeInterval, VoronoiRoadmap])
def test_each_planner_solves_in_a_plain_simple_setup_deterministically(cls):
    discs = np.array([[15.0, 15.0, 6.0], [8.0, 20.0, 3.0], [22.0, 8.0, 3.0]])
    paths = []
    for _ in range(2):
        ss = simple_setup(discs)
        si = ss.getSpaceInformation()
        planner = cls(si)
        ss.setPlanner(planner)
        ss.solve(5.0)
        assert ss.haveExactSolutionPath()
        path = ss.getSolutionPath()
        assert path.check()
        pts = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
        assert np.allclose(pts[0], (1, 1)) and np.allclose(pts[-1], (29, 28))
        a, b = si.allocState(), si.allocState()
        for p, q in zip(pts[:-1], pts[1:], strict=True):
            a[0], a[1], b[0], b[1] = *map(float, p), *map(float, q)
            assert si.checkMotion(a, b)
        ss.simplifySolution()  # OMPL's tools work on its solution
        paths.append(pts)
    assert np.array_equal(paths[0], paths[1])


@pytest.mark.parametrize("cls", [GridSearch, VoronoiRoadmap])
def test_no_path_is_reported_as_no_solution(cls):
    ss = simple_setup(np.array([[15.0, 15.0, 6.0]]))
    ss.setStateValidityChecker(lambda s: not 14.0 <= s[0] <= 16.0)  # a wall across the world
    ss.setPlanner(cls(ss.getSpaceInformation()))
    ss.solve(1.0)
    assert not ss.haveSolutionPath()


def test_an_exception_in_a_python_planner_is_reported_not_a_crash(monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(gs, "plan_on_raster", boom)
    ss = simple_setup(np.array([[15.0, 15.0, 6.0]]))
    ss.setPlanner(GridSearch(ss.getSpaceInformation()))
    ss.solve(1.0)  # an exception escaping solve would segfault the process
    assert not ss.haveSolutionPath()


def test_the_registry_flags_the_python_planners_honestly():
    for name in PYTHON_PLANNERS:
        spec = PLANNERS[name]
        assert spec.factory is not None and not (spec.anytime or spec.threaded or spec.crashes or spec.optimizing)
    assert PLANNERS["SafeInterval"].space_time_factory is not None
    assert PLANNERS["GridSearch"].space_time_factory is None
    assert PLANNERS["RRTConnect"].factory is None


def tiny(seed: int = 0, **kw) -> ocr.Scenario:
    return ocr.preset("dense", seed=seed, width=40, height=40, goal=(39.5, 39.5), obstacle_count=14, **kw)


@pytest.mark.parametrize("name", PYTHON_PLANNERS)
def test_each_planner_runs_an_episode_safely_and_reproducibly(name):
    a = ocr.run_episode(tiny(1), PlannerConfig(name))
    b = ocr.run_episode(tiny(1), PlannerConfig(name))
    assert a.reached_goal and a.collisions == 0
    assert (a.steps, a.checks, a.path_length) == (b.steps, b.checks, b.path_length)
    assert np.array_equal(a.trace.robot, b.trace.robot)


@pytest.mark.parametrize("footprint", ["disc", "risk"])
def test_safe_interval_plans_space_time_episodes(footprint):
    sc = tiny(2, footprint=footprint)
    r = ocr.run_episode(sc, PlannerConfig("SafeInterval"), policy_config=CheckResetConfig(planning="space-time"))
    assert r.reached_goal and r.collisions == 0
    assert r.steps <= 1.4 * r.straight_line / (sc.robot_speed * sc.dt)


def test_an_xy_only_python_planner_in_space_time_falls_back_to_xy_plans():
    r = ocr.run_episode(tiny(3), PlannerConfig("GridSearch"), policy_config=CheckResetConfig(planning="space-time"))
    assert r.reached_goal and r.collisions == 0


def test_one_bench_row_each(tmp_path):
    from ompl_checkreset.bench import sweep

    rows = sweep(",".join(PYTHON_PLANNERS), scenarios=[tiny(0)], seeds=[0], jobs=1, out=tmp_path)
    assert [r["planner"] for r in rows] == list(PYTHON_PLANNERS)
    for r in rows:
        assert r["status"] == "ok" and r["reached_goal"] and r["collisions"] == 0, r


def test_the_cli_takes_a_python_planner(capsys):
    from ompl_checkreset.cli import main

    assert main(["run", "--preset", "dense", "--width", "40", "--height", "40", "--obstacles", "14",
                 "--planner", "GridSearch", "--json"]) == 0
    assert '"planner": "GridSearch"' in capsys.readouterr().out


def test_the_example_runs(capsys):
    spec = importlib.util.spec_from_file_location("example_python_planner", EXAMPLES / "python_planner.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--seed", "1"]) == 0
    text = capsys.readouterr().out
    assert "GridSearch     exact" in text and "RRTConnect" in text
    exact, length, _, pts = module.run("GridSearch", 1)
    assert exact and length >= math.hypot(56, 56) - 1e-9


def test_grid_search_reuses_its_searcher_between_solves():
    b = random_raster(3)
    grid_path(b, (1, 1), (40, 60))
    first = next(iter(gs._searches.values()))
    grid_path(b, (2, 2), (41, 61))
    assert next(iter(gs._searches.values())) is first


def _walls_world(seed: int):
    """60 x 60 with interior walls and the goal in the far corner, on the state space's bound."""
    walls = np.zeros((60, 60), dtype=bool)
    walls[20, 0:45] = True
    walls[40, 15:60] = True
    return ocr.preset("dense").replace(name="walls", width=60, height=60, start=(0.5, 0.5), goal=(59.5, 59.5),
                                       static_map=walls, obstacle_count=20, seed=seed)


@pytest.mark.parametrize(("name", "planning"), [("GridSearch", "xy"), ("VoronoiRoadmap", "xy"),
                                                ("SafeInterval", "space-time")])
def test_plans_stay_inside_the_state_space_and_off_the_walls(name, planning):
    # A raster covering the whole world let GridSearch's and VoronoiRoadmap's segments take the robot's
    # disc past the world's edge (a goal on the bound, x = 59.75 for radius 0.5 in a 60-wide world).
    from independent_audit import plan_static_overlaps

    sc = _walls_world(3)
    res = ocr.run_episode(sc, name, policy_config=CheckResetConfig(planning=planning))
    tr = res.trace
    assert res.outcome.name == "REACHED" and res.collisions == 0
    r = tr.robot_radius
    for i in range(len(tr.plan_steps)):
        verts, _ = tr.plan(i)
        assert verts.min() >= r - 1e-9 and verts.max() <= 60 - r + 1e-9, (i, verts)
        assert plan_static_overlaps(verts, r, tr.static_map, spacing=0.05) == [], i


def test_safe_interval_heads_around_walls_not_into_the_pocket_nearest_the_goal():
    # Beyond its horizon SafeInterval plans toward the reached cell nearest the goal: in a straight
    # line that was the dead end below a wall (500 to 2000 steps on this world); around the walls it
    # arrives about as soon as an (x, y) plan.
    sc = _walls_world(4)
    st = ocr.run_episode(sc, "SafeInterval", policy_config=CheckResetConfig(planning="space-time"))
    xy = ocr.run_episode(sc, "GridSearch")
    assert st.outcome.name == "REACHED" and xy.outcome.name == "REACHED"
    assert st.steps <= 1.5 * xy.steps, (st.steps, xy.steps)
