"""The vectorised :func:`validity.raster.footprint_raster` against the loop over footprints it
replaced (kept as ``_footprint_raster_loop``): the same raster bit for bit (issue 20)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.footprints import SHAPES, Footprints
from validity.raster import _footprint_raster_loop, footprint_raster

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


def random_case(rng: np.random.Generator):
    shape = str(rng.choice(SHAPES))
    k = int(rng.choice([1, 2, 3, 4]))
    w, h = int(rng.integers(1, 25)), int(rng.integers(1, 25))
    n = int(rng.integers(0, 30))
    t_now = float(rng.uniform(-3, 3))
    centers = np.column_stack([rng.uniform(-4, w + 4, n), rng.uniform(-4, h + 4, n)])
    if rng.random() < 0.3:
        centers = np.round(centers * 2 * k) / (2 * k)  # on sub-cell centres and edges: exact ties
    base = rng.choice([0.0, 0.25, 0.5, 1.0, 3.0], n) + np.where(rng.random(n) < 0.5, rng.uniform(0, 1, n), 0.0)
    speeds = np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0, 2, n))
    if n and rng.random() < 0.1:
        speeds[0] = 50.0  # one footprint much larger than the others (its own group)
    seen = t_now - rng.uniform(-1, 4, n)
    risk = {"risk_eps": 1e-3, "dt": 1.0} if rng.random() < 0.2 else {}
    fp = Footprints(centers, seen, speeds, base, shape, **risk)
    kw = {"margin": float(rng.choice([0.0, 0.125, 0.3]))}
    if rng.random() < 0.5:
        kw |= {"origin_xy": rng.uniform(0, max(w, h), 2), "robot_speed": float(rng.choice([0.5, 1.0, 2.0])),
               "horizon": float(rng.choice([0.0, 1.0, 5.0]))}
    return fp, (h * k, w * k), k, t_now, kw


@settings(max_examples=400, deadline=None)
@given(SEEDS)
def test_vectorised_raster_is_the_loop_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    fp, shape_rc, k, t_now, kw = random_case(rng)
    prior = rng.random(shape_rc) < 0.05  # an `out` raster that already has marks
    want = _footprint_raster_loop(fp, shape_rc, k, t_now, kw.get("origin_xy"), kw.get("robot_speed"),
                                  kw.get("horizon", 0.0), kw["margin"], prior.copy())
    got = footprint_raster(fp, shape_rc, k, t_now, out=prior.copy(), **kw)
    assert np.array_equal(got, want)
    fresh = footprint_raster(fp, shape_rc, k, t_now, **kw)
    assert np.array_equal(fresh | prior, want)


def test_a_footprint_without_finite_bounds_raises_as_the_loop_did():
    fp = Footprints(np.array([[2.0, 2.0], [3.0, 3.0]]), np.array([0.0, -np.inf]), 1.0, 0.5)
    with pytest.raises(OverflowError):
        _footprint_raster_loop(fp, (10, 10), 1, 0.0, None, None, 0.0, 0.0, np.zeros((10, 10), bool))
    with pytest.raises(OverflowError):
        footprint_raster(fp, (10, 10), 1, 0.0)
