"""The distance-propagating dynamic system against an independent Dijkstra, and the baseline policy."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from independent_audit import audit_trace
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import ompl_checkreset as ocr
from ompl_checkreset.baselines.distance_propagation import BARRIER, descend, distance_field
from ompl_checkreset.maps import read_movingai_map

DATA = Path(__file__).parent / "data"
EIGHT = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def geodesic(free: np.ndarray, target_xy) -> np.ndarray:
    """8-connected, no-corner-cutting shortest distances by scipy's Dijkstra."""
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    src, dst, wt = [], [], []
    r, c = np.nonzero(free)
    for dr, dc in EIGHT:
        r2, c2 = r + dr, c + dc
        ok = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w)
        r1, c1, r2, c2 = r[ok], c[ok], r2[ok], c2[ok]
        ok = free[r2, c2]
        if dr and dc:
            ok &= free[r1 + dr, c1] & free[r1, c1 + dc]
        src.append(idx[r1[ok], c1[ok]])
        dst.append(idx[r2[ok], c2[ok]])
        wt.append(np.full(int(ok.sum()), math.sqrt(2) if dr and dc else 1.0))
    g = coo_matrix((np.concatenate(wt), (np.concatenate(src), np.concatenate(dst))), shape=(h * w, h * w)).tocsr()
    x, y = target_xy
    return dijkstra(g, indices=idx[y, x]).reshape(h, w)


def maze(n: int, rng: np.random.Generator) -> np.ndarray:
    """A perfect maze on a (2n+1)^2 grid by randomized depth-first carving."""
    size = 2 * n + 1
    free = np.zeros((size, size), dtype=bool)
    stack = [(0, 0)]
    seen = {(0, 0)}
    free[1, 1] = True
    while stack:
        cy, cx = stack[-1]
        nbrs = [(cy + dy, cx + dx) for dy, dx in ((0, 1), (1, 0), (0, -1), (-1, 0))
                if 0 <= cy + dy < n and 0 <= cx + dx < n and (cy + dy, cx + dx) not in seen]
        if not nbrs:
            stack.pop()
            continue
        ny, nx = nbrs[rng.integers(len(nbrs))]
        free[2 * ny + 1, 2 * nx + 1] = True
        free[cy + ny + 1, cx + nx + 1] = True
        seen.add((ny, nx))
        stack.append((ny, nx))
    return free


def rooms(size: int, rng: np.random.Generator) -> np.ndarray:
    """Walls every 8 cells with random door gaps, plus scattered blocks."""
    free = np.ones((size, size), dtype=bool)
    for k in range(8, size, 8):
        free[k, :] = False
        free[:, k] = False
    for k in range(8, size, 8):
        for j in range(0, size, 8):
            free[k, min(size - 1, j + 1 + rng.integers(6))] = True
            free[min(size - 1, j + 1 + rng.integers(6)), k] = True
    free &= rng.random((size, size)) > 0.08
    return free


def worlds():
    rng = np.random.default_rng(12)
    out = {"maze": maze(12, rng), "rooms": rooms(41, rng), "random": rng.random((37, 53)) > 0.3}
    for name in ("tiny.map", "corridor.map"):
        out[name] = ~read_movingai_map(DATA / name)  # free mask
    return out


WORLDS = worlds()


def a_free_cell(free, rng):
    r, c = np.nonzero(free)
    i = rng.integers(len(r))
    return int(c[i]), int(r[i])


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_converged_field_equals_dijkstra(name):
    free = WORLDS[name]
    rng = np.random.default_rng(len(name))
    for _ in range(3):
        target = a_free_cell(free, rng)
        values, sweeps = distance_field(free, [target])
        exact = geodesic(free, target)
        assert sweeps >= 1
        reach = free & np.isfinite(exact)
        assert np.max(np.abs(values[reach] - exact[reach]), initial=0.0) < 1e-9
        assert np.all(np.isinf(values[free & ~np.isfinite(exact)]))
        assert np.all(values[~free] == BARRIER)


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_jacobi_sweeps_reach_the_same_fixed_point(name):
    free = WORLDS[name]
    target = a_free_cell(free, np.random.default_rng(3))
    converged, _ = distance_field(free, [target])
    jacobi, done = distance_field(free, [target], sweeps=free.size)
    assert done == free.size
    reach = np.isfinite(converged) & free
    assert np.max(np.abs(jacobi[reach] - converged[reach])) < 1e-9
    # A few sweeps are not enough on a maze: far cells still hold inf.
    if name == "maze":
        partial, _ = distance_field(free, [target], sweeps=3)
        assert np.isinf(partial[reach]).any()


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_descending_the_field_reaches_the_target_along_the_geodesic(name):
    free = WORLDS[name]
    rng = np.random.default_rng(7)
    target = a_free_cell(free, rng)
    values, _ = distance_field(free, [target])
    exact = geodesic(free, target)
    for _ in range(5):
        start = a_free_cell(free, rng)
        if not np.isfinite(exact[start[1], start[0]]):
            assert descend(values, start, free) is None or not np.isfinite(values[start[1], start[0]])
            continue
        cell, length = start, 0.0
        for _ in range(free.size):
            if cell == target:
                break
            nxt = descend(values, cell, free)
            assert nxt is not None
            dx, dy = nxt[0] - cell[0], nxt[1] - cell[1]
            assert max(abs(dx), abs(dy)) == 1
            if dx and dy:  # no corner cutting
                assert free[cell[1], nxt[0]] and free[nxt[1], cell[0]]
            length += math.hypot(dx, dy)
            cell = nxt
        assert cell == target
        assert abs(length - exact[start[1], start[0]]) < 1e-9


def test_targets_are_validated():
    free = np.ones((4, 5), dtype=bool)
    free[1, 2] = False
    with pytest.raises(ValueError, match="free"):
        distance_field(free, [[2, 1]])
    with pytest.raises(ValueError, match="inside"):
        distance_field(free, [[5, 0]])


def onsets(report) -> int:
    """Contact onsets from the independent auditor's per-step contacts."""
    touched = {(s, i) for s, i, *_ in report.obstacle_contacts}
    static = {s for s, *_ in report.static_overlaps}
    n = sum((s - 1, i) not in touched for s, i in touched)
    return n + sum((s - 1) not in static for s in static)


@pytest.mark.parametrize("policy", ["distance-propagation", "plan-once"])
@pytest.mark.parametrize("seed", range(4))
def test_reported_collisions_equal_an_independent_audit(policy, seed):
    sc = ocr.preset("dense", seed=seed, obstacle_speed=0.8, max_steps=400)
    result = ocr.run_episode(sc, policy=policy)
    report = audit_trace(result.trace, substeps=200)
    assert result.collisions == onsets(report)
    assert not report.robot_speed_violations and not report.obstacle_speed_violations


def test_the_baselines_do_collide_where_check_and_reset_does_not():
    # Without checking, collisions happen on a fast, dense world; check-and-reset has none there.
    total = {p: 0 for p in ("plan-once", "check-and-reset")}
    for seed in range(6):
        sc = ocr.preset("dense", seed=seed, obstacle_speed=0.8, max_steps=400)
        for p in total:
            total[p] += ocr.run_episode(sc, policy=p).collisions
    assert total["plan-once"] > 0
    assert total["check-and-reset"] == 0


def test_policies_are_listed():
    assert set(ocr.POLICIES) == {"check-and-reset", "distance-propagation", "plan-once", "replan-every-step"}
