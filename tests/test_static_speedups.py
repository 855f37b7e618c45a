"""Speed-ups for big maps, each equal bit for bit to what it replaced: the world's
random walk (one exact wall test a step, for the obstacles near a wall) and the static sub-cell raster (its
periodic form for k a power of two)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset import maps
from ompl_checkreset.geometry import discs_hit_static, segments_hit_static
from ompl_checkreset.scenario import generated
from ompl_checkreset.world import _MASK_COUNT, _MASK_PICK, World


def _reference_step(world: World) -> np.ndarray:
    """The random walk's step as it was: every move and every new position tested exactly."""
    p = world.positions
    n = len(p)
    cand = p[:, None, :] + world._moves
    r, blocked = world._wall_radius, world._blocked
    valid = ~segments_hit_static(np.repeat(p, 9, axis=0), cand.reshape(-1, 2), r, blocked,
                                 any_blocked=True).reshape(n, 9)
    valid[:, 0] = True
    mask = np.packbits(valid, axis=1, bitorder="little").view("<u2")[:, 0]
    j = (world._rng.random(n) * _MASK_COUNT[mask]).astype(np.intp)
    new = cand[world._rows, _MASK_PICK[mask, j]]
    assert not discs_hit_static(new, r, blocked, any_blocked=True).any()
    world.positions = new
    world.steps += 1
    return new


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), corridor=st.integers(2, 5), radius=st.sampled_from([0.3, 0.5, 0.8]),
       speed=st.sampled_from([0.3, 0.5, 1.0]))
def test_the_random_walk_takes_the_moves_the_exact_test_allows(seed, corridor, radius, speed):
    """The same positions, step by step, as the walk that tests every move exactly (so the same draws)."""
    grid = maps.maze(40, 32, seed % 97, corridor=corridor, wall=1)
    sc = generated("maze", width=40, height=32, static_map=grid, obstacle_count=12, obstacle_radius=radius,
                   obstacle_speed=speed, spawn_clearance=0.0, seed=seed % 1000)
    fast = World(sc, np.random.default_rng(seed))
    slow = World(sc, np.random.default_rng(seed))
    for _ in range(120):
        assert np.array_equal(fast.step(), _reference_step(slow))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.sampled_from([1, 2, 4]),
       radius=st.sampled_from([0.0, 0.25, 0.35, 0.5, 1.0, 1.3]), margin=st.sampled_from([0.0, 0.125, 0.25]))
def test_static_raster_marks_exactly_the_subcells_within_reach(seed, k, radius, margin):
    """The periodic static raster (k a power of two) against a brute force over every sub-cell and cell."""
    from ompl_checkreset.geometry import static_raster

    if radius == 0 and margin == 0:
        return
    rng = np.random.default_rng(seed)
    grid = rng.random((int(rng.integers(2, 9)), int(rng.integers(2, 9)))) < 0.3
    got = static_raster(grid, radius, k, margin)
    h, w = grid.shape
    side, reach = 1.0 / k, radius + margin
    want = np.zeros((h * k, w * k), dtype=bool)
    for r in range(h * k):
        for c in range(w * k):
            x0, y0 = c * side, r * side
            for cy, cx in zip(*np.nonzero(grid), strict=True):
                gx = max(cx - (x0 + side), x0 - (cx + 1.0), 0.0)
                gy = max(cy - (y0 + side), y0 - (cy + 1.0), 0.0)
                want[r, c] |= gx * gx + gy * gy < reach * reach
    assert np.array_equal(got, want)

