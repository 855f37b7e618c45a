"""The clearance objective (issue 8): the field, the cost, the planner's use of it, its config."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ompl_checkreset import ConfigError, preset, run_episode
from ompl_checkreset.objectives import ClearanceCost, clearance_field, clearance_penalty, reduce_vertices
from ompl_checkreset.planning import PLANNERS, PlannerConfig, PlanningProblem, clearance_planners, solve

K = 2


def brute_clearance(blocked: np.ndarray, k: int) -> np.ndarray:
    """Distance (cells) from every sub-cell centre to the nearest blocked one, by exhaustion."""
    rows, cols = np.nonzero(blocked)
    out = np.full(blocked.shape, np.inf)
    for r in range(blocked.shape[0]):
        for c in range(blocked.shape[1]):
            if len(rows):
                out[r, c] = np.min(np.hypot(rows - r, cols - c)) / k
    return out


def blob_problem(centre=(50.0, 53.0), radius=4.0) -> tuple[PlanningProblem, np.ndarray]:
    """A 100 x 100 world, one disc of blocked sub-cells just off the start-goal diagonal."""
    yy, xx = np.mgrid[0:100 * K, 0:100 * K]
    blocked = np.hypot((xx + 0.5) / K - centre[0], (yy + 0.5) / K - centre[1]) < radius
    problem = PlanningProblem(blocked=blocked, cells_per_unit=K, lower=(0.5, 0.5), upper=(99.5, 99.5),
                              start=np.array([2.0, 2.0]), goal=np.array([98.0, 98.0]), goal_tolerance=0.5,
                              segment_ok=lambda a, b: True)
    return problem, blocked


def along(path: np.ndarray, field: np.ndarray, k: int = K) -> np.ndarray:
    """The field read every 1/8 cell along a polyline."""
    pts = np.concatenate([np.linspace(a, b, max(2, int(np.hypot(*(b - a)) * 8)))
                          for a, b in zip(path[:-1], path[1:], strict=True)])
    r = np.clip((pts[:, 1] * k).astype(int), 0, field.shape[0] - 1)
    c = np.clip((pts[:, 0] * k).astype(int), 0, field.shape[1] - 1)
    return field[r, c]


# -- the field and the cost ---------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [1, 2, 3])
def test_clearance_field_matches_brute_force(seed, k):
    rng = np.random.default_rng(seed)
    blocked = rng.random((rng.integers(3, 14), rng.integers(3, 14))) < rng.uniform(0.02, 0.4)
    blocked[rng.integers(blocked.shape[0]), rng.integers(blocked.shape[1])] = True
    np.testing.assert_allclose(clearance_field(blocked, k), brute_clearance(blocked, k), rtol=0, atol=1e-12)


def test_clearance_field_edge_cases():
    assert np.all(np.isinf(clearance_field(np.zeros((4, 5), bool), 2)))
    assert np.all(clearance_field(np.ones((4, 5), bool), 2) == 0)
    one = np.zeros((1, 7), bool)
    one[0, 0] = True
    # The raster's edge is not an obstacle: distance grows along the row only.
    np.testing.assert_allclose(clearance_field(one, 2)[0], np.arange(7) / 2)


def test_penalty_is_a_hinge():
    np.testing.assert_allclose(clearance_penalty(np.array([0.0, 5.0, 10.0, 30.0, np.inf]), 10.0),
                               [1.0, 0.5, 0.0, 0.0, 0.0])


def test_segment_cost_is_length_in_open_space_and_close_to_the_integral():
    free = ClearanceCost(np.zeros((40, 40), bool), K, weight=3.0, scale=5.0)
    assert free.segment_cost((1.0, 1.0), (19.0, 7.0)) == pytest.approx(math.hypot(18, 6))
    _, blocked = blob_problem()
    w, scale = 2.0, 10.0
    cost = ClearanceCost(blocked, K, w, scale)
    pen = w * clearance_penalty(clearance_field(blocked, K), scale)
    for a, b in [((2, 2), (98, 98)), ((40, 60), (60, 45)), ((30, 53), (70, 53)), ((50, 40), (51, 41))]:
        a, b = np.array(a, float), np.array(b, float)
        length = np.hypot(*(b - a))
        exact = length * (1 + along(np.array([a, b]), pen).mean())
        # Documented bound: the mean penalty is within 1/8 of the integral's (plus the 1/255 storage step).
        assert abs(cost.segment_cost(a, b) - exact) <= length * w * (1 / 8 + 1 / 255) + 1e-9
        assert cost.segment_cost(a, b) >= length


def test_reduce_vertices_never_raises_the_cost_and_keeps_the_ends():
    rng = np.random.default_rng(3)
    pts = np.cumsum(rng.normal(size=(12, 2)), axis=0)

    def cost(a, b):  # shortcuts through the band |y| < 1 are dear
        mid = (np.asarray(a) + np.asarray(b)) / 2
        return float(np.hypot(*(np.asarray(b) - a)) * (1 + 5 * (abs(mid[1]) < 1)))

    out = reduce_vertices(pts, cost, lambda a, b: True)
    total = sum(cost(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
    assert sum(cost(a, b) for a, b in zip(out[:-1], out[1:], strict=True)) <= total + 1e-9
    assert np.array_equal(out[0], pts[0]) and np.array_equal(out[-1], pts[-1])
    # Every kept vertex is a vertex of the input, in order.
    idx = [int(np.flatnonzero((pts == p).all(axis=1))[0]) for p in out]
    assert idx == sorted(idx)
    # No valid motion at all: nothing can be dropped.
    assert np.array_equal(reduce_vertices(pts, cost, lambda a, b: False), pts)


# -- the planner --------------------------------------------------------------


@pytest.mark.parametrize("simplify", ["none", "reduce"])
def test_clearance_objective_keeps_farther_from_the_blob(simplify):
    problem, blocked = blob_problem()
    field = clearance_field(blocked, K)
    seeds = (1, 2, 3)
    stats = {}
    for objective in ("length", "clearance"):
        cfg = PlannerConfig("BITstar", objective=objective, simplify=simplify, clearance_scale=10.0,
                            max_iterations=3000)
        runs = [solve(problem, cfg, s) for s in seeds]
        assert all(r.ok for r in runs)
        clear = [along(r.path, field) for r in runs]
        stats[objective] = (np.array([c.min() for c in clear]), np.array([np.minimum(c, 10).mean() for c in clear]),
                            np.array([np.hypot(*np.diff(r.path, axis=0).T).sum() for r in runs]))
    min_l, mean_l, len_l = stats["length"]
    min_c, mean_c, len_c = stats["clearance"]
    # Path length hugs the blob (within 2 cells); the clearance plans stay about `scale` away, seed by seed.
    assert np.all(min_l < 2.0)
    assert np.all(min_c > 8.0), min_c
    assert np.all(mean_c > mean_l)
    # ... for a few cells more of path, not a wild detour.
    assert np.all(len_c >= len_l - 1e-6) and np.all(len_c < len_l + 6.0)


def test_cost_blind_shortcuts_would_undo_the_clearance():
    """The reason for the cost-aware reduction: shortcutting ignoring the cost cuts back to the blob."""
    problem, blocked = blob_problem()
    field = clearance_field(blocked, K)
    cfg = PlannerConfig("BITstar", objective="clearance", simplify="none", clearance_scale=10.0, max_iterations=3000)
    raw = solve(problem, cfg, 2).path
    cost = ClearanceCost(blocked, K, cfg.clearance_weight, cfg.clearance_scale)

    def ok(a, b):
        return along(np.array([a, b]), field).min() > 0

    blind = reduce_vertices(raw, lambda a, b: 0.0, ok)
    aware = reduce_vertices(raw, cost.segment_cost, ok)
    assert along(blind, field).min() < 2.0
    assert along(aware, field).min() > 8.0
    assert cost.path_cost(aware) <= cost.path_cost(raw) + 1e-9


def test_same_seed_same_plan():
    problem, _ = blob_problem()
    cfg = PlannerConfig("BITstar", objective="clearance", clearance_weight=2.0, clearance_scale=10.0,
                        max_iterations=2000)
    a, b = solve(problem, cfg, 11), solve(problem, cfg, 11)
    assert a.ok and np.array_equal(a.path, b.path)


def test_an_episode_with_the_clearance_objective_is_safe_and_deterministic():
    sc = preset("dense", seed=4)
    cfg = PlannerConfig("BITstar", objective="clearance", clearance_scale=5.0, max_iterations=1000)
    r1, r2 = run_episode(sc, planner=cfg), run_episode(sc, planner=cfg)
    assert r1.reached_goal and r1.collisions == 0
    assert r1.summary()["steps"] == r2.summary()["steps"]
    assert np.array_equal(r1.trace.robot, r2.trace.robot)


# -- configuration ------------------------------------------------------------


@pytest.mark.parametrize(("kwargs", "field", "names"), [
    ({"objective": "clearence"}, "objective", ["length", "clearance"]),
    ({"objective": "clearance"}, "objective", ["BITstar", "RRTstar"]),  # RRTConnect, the default, ignores it
    ({"planner": "RRT", "objective": "clearance"}, "objective", ["BITstar"]),
    ({"planner": "PRM", "objective": "clearance"}, "objective", ["deadlock"]),
    ({"planner": "AORRTC", "objective": "clearance"}, "objective", ["crash"]),
    ({"planner": "BITstar", "objective": "clearance", "simplify": "max"}, "simplify", ["reduce", "none"]),
    ({"planner": "BITstar", "objective": "clearance", "simplify": "partial"}, "simplify", ["reduce", "none"]),
    ({"clearance_weight": -1.0}, "clearance_weight", [">= 0"]),
    ({"clearance_weight": float("nan")}, "clearance_weight", [">= 0"]),
    ({"clearance_weight": float("inf")}, "clearance_weight", [">= 0"]),
    ({"clearance_weight": True}, "clearance_weight", [">= 0"]),
    ({"clearance_weight": "1"}, "clearance_weight", [">= 0"]),
    ({"clearance_scale": 0.0}, "clearance_scale", ["> 0"]),
    ({"clearance_scale": -3}, "clearance_scale", ["> 0"]),
    ({"clearance_scale": float("inf")}, "clearance_scale", ["> 0"]),
])
def test_bad_values_name_the_field(kwargs, field, names):
    with pytest.raises(ConfigError) as err:
        PlannerConfig(**kwargs)
    assert err.value.field == field
    for name in names:
        assert name in str(err.value)


def test_good_values_are_accepted():
    for name in clearance_planners():
        PlannerConfig(name, objective="clearance", clearance_weight=0, clearance_scale=np.float64(7.5))
    assert set(clearance_planners()) == {"FMT", "BFMT", "RRTstar", "InformedRRTstar", "SORRTstar", "BITstar"}
    assert PlannerConfig().objective == "length"
    # "length" leaves every planner and simplifier available, as before.
    for name in PLANNERS:
        PlannerConfig(name, simplify="max")
