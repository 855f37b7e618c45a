"""The distance-propagating dynamic system against an independent Dijkstra and a reference sweep, and the
baseline policy."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_audit import audit_trace
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import ompl_checkreset as ocr
from ompl_checkreset.baselines.distance_propagation import (
    BARRIER,
    MOVES,
    Propagator,
    descend,
    distance_field,
    jacobi_sweep,
    move_costs,
)
from ompl_checkreset.maps import read_movingai_map

DATA = Path(__file__).parent / "data"
EIGHT = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def reference_sweep(values, free, target_mask, penalty=None):
    """One Jacobi sweep of the dynamic system written out cell by cell: every free non-target cell takes
    the minimum over its allowed neighbours of (neighbour's value + (step + penalty of the cell)), a
    diagonal only where both orthogonal neighbours are free; barriers get inf; targets 0."""
    h, w = free.shape
    new = np.full((h, w), np.inf)
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            for dr, dc in EIGHT:
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < h and 0 <= c2 < w) or not free[r2, c2]:
                    continue
                if dr and dc and not (free[r2, c] and free[r, c2]):
                    continue
                cost = (math.sqrt(2) if dr and dc else 1.0) + (0.0 if penalty is None else penalty[r, c])
                new[r, c] = min(new[r, c], values[r2, c2] + cost)
    new[target_mask] = 0.0
    return new


def reference_from_scratch(free, target_mask, sweeps=None):
    """Reference sweeps from every cell at inf but the targets: ``sweeps`` of them, or until nothing changes."""
    v = np.where(target_mask, 0.0, np.inf)
    done = 0
    while sweeps is None or done < sweeps:
        new = reference_sweep(v, free, target_mask)
        done += 1
        if np.array_equal(new, v) and sweeps is None:
            break
        v = new
    return v, done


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
        # Bit for bit: both are the unique fixed point of the floating-point update.
        assert np.array_equal(values[free], exact[free])
        assert np.all(values[~free] == BARRIER)


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_jacobi_sweeps_reach_the_same_fixed_point(name):
    free = WORLDS[name]
    target = a_free_cell(free, np.random.default_rng(3))
    mask = np.zeros_like(free)
    mask[target[1], target[0]] = True
    converged, bound = distance_field(free, [target])
    # The dynamic system itself, swept from scratch until it stops changing: the same field, bit for bit,
    # within the number of sweeps distance_field reports.
    swept, done = reference_from_scratch(free, mask)
    assert np.array_equal(np.where(free, swept, BARRIER), converged)
    assert done - 1 <= bound
    at_bound, _ = reference_from_scratch(free, mask, sweeps=bound)
    assert np.array_equal(np.where(free, at_bound, BARRIER), converged)
    # A few sweeps are not enough on a maze: far cells still hold inf (and distance_field sweeps them).
    if name == "maze":
        partial, done = distance_field(free, [target], sweeps=3)
        assert done == 3
        assert np.isinf(partial[free & np.isfinite(converged)]).any()
        assert np.array_equal(partial, np.where(free, reference_from_scratch(free, mask, sweeps=3)[0], BARRIER))


@st.composite
def worlds_and_steps(draw):
    """A small grid, its targets, a start field and a few steps, each with a new barrier layout, maybe a
    per-cell penalty, and a number of sweeps."""
    h, w = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    density = draw(st.sampled_from([0.0, 0.1, 0.3, 0.6]))
    targets = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.05, 0.2]))
    if not targets.any():
        targets[rng.integers(h), rng.integers(w)] = True
    start = np.where(rng.random((h, w)) < 0.3, np.inf, rng.random((h, w)) * 20)
    steps = []
    free = rng.random((h, w)) >= density
    for _ in range(draw(st.integers(1, 8))):
        if draw(st.integers(0, 3)) == 0:
            free = rng.random((h, w)) >= density
        else:  # a few cells flip, as when obstacles move a little
            free = free.copy()
            for _ in range(draw(st.integers(0, 3))):
                free[rng.integers(h), rng.integers(w)] ^= True
        if draw(st.booleans()):
            free |= targets  # the policy keeps its target free; a covered target must work too
        penalty = None
        if draw(st.integers(0, 3)) == 0:
            penalty = np.where(free & (rng.random((h, w)) < 0.5), draw(st.sampled_from([0.25, 0.7, 3.0])), 0.0)
        steps.append((free, penalty, draw(st.integers(1, 4))))
    return targets, start, steps


@settings(max_examples=300, deadline=None)
@given(worlds_and_steps(), st.sampled_from([None, 0, 10, 10**6]))
def test_propagator_sweeps_equal_the_reference_sweep_bit_for_bit(case, sparse_limit):
    targets, start, steps = case
    # sparse_limit: None, the default (whole-grid sweeps on grids this small); 10**6: sweep only the
    # cells that can change whenever they are known; 10: sometimes.
    prop = Propagator(targets, sparse_limit)
    prop.set_free(steps[0][0])
    prop.load(start)
    ref = start
    for free, penalty, sweeps in steps:
        prop.set_free(free, penalty)
        costs = move_costs(free) if penalty is None else [c + penalty for c in move_costs(free)]
        before = np.where(free, ref, np.inf)  # what the last sweep started from: barriers held high
        for _ in range(sweeps):
            general = jacobi_sweep(ref, costs, targets)
            ref = reference_sweep(ref, free, targets, penalty)
            assert np.array_equal(general, ref)  # the module's general form agrees with the reference
            if _ + 1 < sweeps:
                before = ref
        prop.sweep(sweeps)
        assert np.array_equal(prop.field, ref)
        assert prop.settled() == np.array_equal(before, ref)


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 11), st.integers(1, 11), st.sampled_from([0.0, 0.2, 0.45, 0.7]), st.integers(0, 2**32 - 1),
       st.integers(1, 3), st.sampled_from([None, 0, 1, 2, 5, 40]))
def test_distance_field_equals_the_reference_from_scratch(h, w, density, seed, n_targets, sweeps):
    rng = np.random.default_rng(seed)
    free = rng.random((h, w)) >= density
    cells = np.argwhere(free)
    if not len(cells):
        return
    picked = cells[rng.choice(len(cells), size=min(n_targets, len(cells)), replace=False)]
    targets = [(int(c), int(r)) for r, c in picked]
    mask = np.zeros_like(free)
    mask[picked[:, 0], picked[:, 1]] = True
    values, done = distance_field(free, targets, sweeps=sweeps)
    ref, ref_done = reference_from_scratch(free, mask, sweeps)
    assert np.array_equal(values, np.where(free, ref, BARRIER))
    if sweeps is None:
        assert ref_done - 1 <= done  # the reported count of sweeps is enough
        assert np.array_equal(values, np.where(free, reference_from_scratch(free, mask, done)[0], BARRIER))
    else:
        assert done == sweeps


def test_propagator_is_validated():
    prop = Propagator(np.ones((3, 4), dtype=bool))
    with pytest.raises(RuntimeError, match="set_free"):
        prop.sweep()
    with pytest.raises(ValueError, match="shape"):
        prop.set_free(np.ones((4, 3), dtype=bool))
    assert len(MOVES) == 8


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


@pytest.mark.parametrize("seed", range(5))
def test_clearance_penalty_marks_free_cells_next_to_a_barrier_or_the_edge(seed):
    from ompl_checkreset.policies.distance_propagation import DistancePropagation, DistancePropagationConfig

    sc = ocr.preset("dense", seed=seed, width=23, height=17, goal=(20.5, 15.5), obstacle_count=5)
    policy = DistancePropagation(sc, DistancePropagationConfig(clearance_penalty=0.75))
    free = np.random.default_rng(seed).random((17, 23)) > 0.25
    expected = np.zeros(free.shape)
    for r, c in np.argwhere(free):
        window = [(r + dr, c + dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)]
        if any(not (0 <= y < 17 and 0 <= x < 23) or not free[y, x] for y, x in window):
            expected[r, c] = 0.75
    assert np.array_equal(policy._penalty(free), expected)
    assert DistancePropagation(sc, DistancePropagationConfig())._penalty(free) is None


def loop_free_now(policy, positions):
    """The barrier layout one obstacle at a time (the policy's former loop), for reference."""
    sc = policy.scenario
    free = policy._static_free.copy()
    reach = sc.max_obstacle_radius + sc.robot_radius
    for x, y in positions:
        c0, c1 = max(0, int(x - reach - 1)), min(sc.width, int(x + reach + 1) + 1)
        r0, r1 = max(0, int(y - reach - 1)), min(sc.height, int(y + reach + 1) + 1)
        xs = np.arange(c0, c1) + 0.5
        ys = np.arange(r0, r1) + 0.5
        near = (xs[None, :] - x) ** 2 + (ys[:, None] - y) ** 2 < reach * reach
        free[r0:r1, c0:c1] &= ~near
    gx, gy = policy._goal_cell
    free[gy, gx] |= policy._static_free[gy, gx]
    return free


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 40), st.integers(0, 2**32 - 1), st.sampled_from([0.3, 0.5, 1.2, 2.7]))
def test_barrier_layout_equals_the_one_obstacle_at_a_time_loop(count, seed, radius):
    from ompl_checkreset.policies.distance_propagation import DistancePropagation, DistancePropagationConfig

    sc = ocr.preset("dense", seed=0, width=31, height=23, goal=(29.5, 21.5), obstacle_count=3, obstacle_radius=radius,
                    spawn_clearance=1.0)
    policy = DistancePropagation(sc, DistancePropagationConfig())
    rng = np.random.default_rng(seed)
    # Anywhere in the map (the former loop mis-slices a centre more than reach + 1 outside it), on cell
    # borders and centres too.
    positions = rng.uniform([0, 0], [31, 23], size=(count, 2))
    positions[: count // 3] = np.round(positions[: count // 3] * 2) / 2
    positions[count // 2 :][:1] = sc.goal  # one on the goal, which stays free
    assert np.array_equal(policy._free_now(positions), loop_free_now(policy, positions))
