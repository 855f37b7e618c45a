"""``planning._roomy`` (issue 20: one point by plain floats, many by one gather) against the loop
over the 9 neighbours it replaced."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.planning import _cells, _roomy

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


def reference_roomy(blocked, k, pts):
    r, c, inside = _cells(blocked, k, pts)
    rows, cols = blocked.shape
    ok = inside.copy()
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            rr, cc = r + dr, c + dc
            there = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            ok[there] &= ~blocked[rr[there], cc[there]]
    return ok


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")  # nan and inf points
@settings(max_examples=300, deadline=None)
@given(SEEDS)
def test_roomy_matches_the_neighbour_loop(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.choice([1, 2, 4]))
    rows, cols = int(rng.integers(1, 12)), int(rng.integers(1, 12))
    blocked = rng.random((rows, cols)) < rng.choice([0.0, 0.1, 0.4])
    m = int(rng.integers(1, 40))
    pts = np.column_stack([rng.uniform(-1, cols / k + 1, m), rng.uniform(-1, rows / k + 1, m)])
    # Edges and corners of the raster, and points that are not numbers.
    special = np.array([[0.0, 0.0], [cols / k, rows / k], [cols / k, 0.0], [0.0, rows / k], [np.nan, 1.0],
                        [np.inf, 0.0], [-0.0, 0.5]])
    pts = np.vstack([pts, special[rng.random(len(special)) < 0.5]])
    snap = rng.random(len(pts)) < 0.3
    pts[snap] = np.round(pts[snap] * k) / k  # on sub-cell edges
    want = reference_roomy(blocked, k, pts)
    assert np.array_equal(_roomy(blocked, k, pts), want)
    for i in range(len(pts)):  # the one-point path
        assert _roomy(blocked, k, pts[i : i + 1])[0] == want[i]
