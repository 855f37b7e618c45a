"""Property and hand-written tests for :mod:`validity.raster`.

Raster convention: ``k`` sub-cells per cell unit, sub-cell ``[row, col]``
covers ``x in [col/k, (col+1)/k)``, ``y in [row/k, (row+1)/k)``; True = blocked.
Randomness only through ``np.random.default_rng(seed)`` with ``seed`` drawn by
hypothesis.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.footprints import SHAPES, Footprints
from validity.raster import footprint_raster

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
SHAPE = st.sampled_from(SHAPES)
K = st.sampled_from([1, 2, 4])


def random_world(rng: np.random.Generator, shape: str, n_obs: int):
    """A map of W x H cells, footprints partly outside it, and t_now."""
    W, H = int(rng.integers(5, 21)), int(rng.integers(5, 21))
    t_now = float(rng.uniform(-5, 5))
    centers = np.column_stack([rng.uniform(-2, W + 2, n_obs), rng.uniform(-2, H + 2, n_obs)])
    base = rng.uniform(0.1, 2.0, n_obs)
    speeds = np.where(rng.random(n_obs) < 0.25, 0.0, rng.uniform(0, 1.5, n_obs))
    # Mostly seen in the past, sometimes after t_now (footprint stays at base).
    seen = t_now - np.where(rng.random(n_obs) < 0.2, -rng.uniform(0, 2, n_obs), rng.uniform(0, 3, n_obs))
    return W, H, t_now, Footprints(centers, seen, speeds, base, shape)


def sample_points(rng: np.random.Generator, fp: Footprints, W: int, H: int, t_max: float, m: int = 3000):
    """Uniform points in the map plus points in/near each footprint (up to its radius at t_max)."""
    pts = [np.column_stack([rng.uniform(0, W, m), rng.uniform(0, H, m)])]
    R = fp.radii(t_max)
    for i in range(len(fp)):
        ang = rng.uniform(0, 2 * np.pi, 400)
        w = np.stack([np.cos(ang), np.sin(ang)], axis=1)
        if fp.shape == "square":
            w = w / np.max(np.abs(w), axis=1, keepdims=True)
        rho = np.concatenate([rng.uniform(0, 1.05, 200), rng.uniform(0.95, 1.0, 200)])
        pts.append(fp.centers[i] + R[i] * rho[:, None] * w)
    p = np.vstack(pts)
    keep = (p[:, 0] >= 0) & (p[:, 0] < W) & (p[:, 1] >= 0) & (p[:, 1] < H)
    return p[keep]


def lookup(grid, p, k):
    rows = np.floor(p[:, 1] * k).astype(int)
    cols = np.floor(p[:, 0] * k).astype(int)
    ok = (rows >= 0) & (rows < grid.shape[0]) & (cols >= 0) & (cols < grid.shape[1])
    assert np.all(ok)
    return grid[rows, cols]


# --------------------------------------------------------------------------
# 4. Conservativeness.
# --------------------------------------------------------------------------


@settings(max_examples=250, deadline=None)
@given(seed=SEEDS, shape=SHAPE, k=K, n_obs=st.integers(1, 6), with_margin=st.booleans())
def test_raster_without_origin_is_conservative_and_not_absurd(seed, shape, k, n_obs, with_margin):
    rng = np.random.default_rng(seed)
    W, H, t_now, fp = random_world(rng, shape, n_obs)
    margin = float(rng.uniform(0, 1.0)) if with_margin else 0.0
    grid = footprint_raster(fp, (H * k, W * k), k, t_now, margin=margin)
    assert grid.shape == (H * k, W * k) and grid.dtype == bool
    p = sample_points(rng, fp, W, H, t_now + margin)
    marked = lookup(grid, p, k)
    clr = fp.clearance(p, t_now)
    covered = clr <= 0.0
    assert np.all(marked[covered]), p[covered & ~marked][:5]
    # The margin is extra distance added to every footprint.
    assert np.all(marked[clr <= margin]), p[(clr <= margin) & ~marked][:5]
    # Not absurdly over-conservative.
    far = clr > 1.5 / k + margin
    assert not np.any(marked[far]), p[far & marked][:5]


@settings(max_examples=250, deadline=None)
@given(seed=SEEDS, shape=SHAPE, k=K, n_obs=st.integers(1, 6))
def test_raster_with_origin_covers_points_at_their_arrival_time(seed, shape, k, n_obs):
    """A point p is tested against footprints inflated to
    min(t_now + |p - origin| / robot_speed, t_now + horizon)."""
    rng = np.random.default_rng(seed)
    W, H, t_now, fp = random_world(rng, shape, n_obs)
    origin = np.array([rng.uniform(0, W), rng.uniform(0, H)])
    robot_speed = float(rng.uniform(0.3, 3.0))
    horizon = float(rng.uniform(0.1, 10.0))
    grid = footprint_raster(fp, (H * k, W * k), k, t_now, origin_xy=origin, robot_speed=robot_speed, horizon=horizon)
    p = sample_points(rng, fp, W, H, t_now + horizon)
    t_arr = np.minimum(t_now + np.hypot(*(p - origin).T) / robot_speed, t_now + horizon)
    covered = fp.covers(p, t_arr)
    marked = lookup(grid, p, k)
    bad = covered & ~marked
    assert not np.any(bad), (p[bad][:5], fp.clearance(p[bad][:5], t_arr[bad][:5]))
    # Upper bound: nothing beyond the footprints at the horizon cap is marked.
    far = fp.clearance(p, t_now + horizon) > 1.5 / k
    assert not np.any(marked[far]), p[far & marked][:5]


@settings(max_examples=150, deadline=None)
@given(seed=SEEDS, shape=SHAPE, k=K, n_obs=st.integers(1, 6))
def test_raster_with_origin_contains_raster_now(seed, shape, k, n_obs):
    """Arrival-time inflation only grows footprints: it never unmarks a sub-cell
    that the raster at t_now marks, and horizon=0 disables it."""
    rng = np.random.default_rng(seed)
    W, H, t_now, fp = random_world(rng, shape, n_obs)
    origin = np.array([rng.uniform(0, W), rng.uniform(0, H)])
    now = footprint_raster(fp, (H * k, W * k), k, t_now)
    later = footprint_raster(
        fp, (H * k, W * k), k, t_now, origin_xy=origin, robot_speed=float(rng.uniform(0.3, 3)), horizon=5.0
    )
    assert np.all(later[now])
    off = footprint_raster(fp, (H * k, W * k), k, t_now, origin_xy=origin, robot_speed=1.0, horizon=0.0)
    assert np.array_equal(off, now)


def test_raster_with_origin_hand_case_under_blocks():
    """Obstacle at (5,5) seen at t=0, speed 2, base 0.5; robot at (0.5, 5.5),
    speed 1, horizon 10, k=1. The point q = (1.9, 7.9) is reached at the
    earliest at t = |q - origin| = 2.778, when the footprint radius is 6.06 and
    |q - (5,5)| = 4.24: q is covered (clearance -1.81), so its sub-cell [7, 1]
    must be marked."""
    fp = Footprints(np.array([[5.0, 5.0]]), 0.0, 2.0, 0.5, "disc")
    origin = np.array([0.5, 5.5])
    grid = footprint_raster(fp, (20, 20), 1, 0.0, origin_xy=origin, robot_speed=1.0, horizon=10.0)
    q = np.array([[1.9, 7.9]])
    t_q = float(np.hypot(*(q[0] - origin)))
    assert fp.clearance(q, t_q)[0] < -1.8
    assert grid[7, 1], "sub-cell [7, 1] holds a point covered at its earliest arrival time but is unmarked"


# --------------------------------------------------------------------------
# Hand-written raster cases.
# --------------------------------------------------------------------------


@pytest.mark.parametrize("k", [1, 2, 4])
def test_static_disc_raster_marks_centre_and_not_far_cells(k):
    fp = Footprints(np.array([[5.0, 3.0]]), 0.0, 0.0, 1.0, "disc")
    grid = footprint_raster(fp, (10 * k, 10 * k), k, 0.0)
    assert grid[3 * k, 5 * k]  # sub-cell holding the centre's corner point (5, 3)
    assert grid[int(3 * k) - 1, int(5 * k) - 1]
    assert not grid[0, 0] and not grid[-1, -1]
    # Row index is y, column index is x.
    assert not grid[int(5.5 * k), int(3.5 * k)]  # (x=3.5, y=5.5): distance 2.9 from (5, 3)


def test_raster_row_is_y_col_is_x():
    fp = Footprints(np.array([[8.5, 1.5]]), 0.0, 0.0, 0.3, "square")
    grid = footprint_raster(fp, (4, 10), 1, 0.0)
    assert grid[1, 8]
    assert grid.sum() == 1  # square of half-side 0.3 (+0.5 slack) stays in the cell


def test_raster_growth_with_time():
    fp = Footprints(np.array([[10.0, 10.0]]), 0.0, 1.0, 1.0, "disc")
    g0 = footprint_raster(fp, (20, 20), 1, 0.0)
    g5 = footprint_raster(fp, (20, 20), 1, 5.0)
    assert np.all(g5[g0]) and g5.sum() > g0.sum()
    assert not g0[10, 14] and g5[10, 14]  # cell centre (14.5, 10.5) is 4.53 away; R(5) = 6


def test_raster_empty_and_out():
    empty = Footprints(np.zeros((0, 2)), [], [], [], "disc")
    g = footprint_raster(empty, (5, 7), 2, 0.0)
    assert g.shape == (5, 7) and not g.any()
    out = np.zeros((10, 10), dtype=bool)
    out[9, 9] = True
    fp = Footprints(np.array([[1.0, 1.0]]), 0.0, 0.0, 0.5, "disc")
    res = footprint_raster(fp, (10, 10), 1, 0.0, out=out)
    assert res is out
    assert out[9, 9]  # ORed, not overwritten
    assert out[0, 0] and out[1, 1]
    assert not out[5, 5]


def test_raster_footprint_entirely_outside_map():
    fp = Footprints(np.array([[-10.0, -10.0], [50.0, 3.0]]), 0.0, 0.0, 1.0, "disc")
    g = footprint_raster(fp, (10, 10), 2, 0.0)
    assert not g.any()
