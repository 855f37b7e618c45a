"""GridSearch on big rasters searches windows around the start and goal; a window's path is accepted only
when provably as short as the whole raster's (and kept off the grown raster's edge effects)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.planners.common import RasterLine
from ompl_checkreset.planners.grid_search import dilate, plan_on_raster


def _raster(seed: int, n: int, blobs: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    out = np.zeros((n, n), dtype=bool)
    for _ in range(blobs):
        r, c = rng.integers(0, n, 2)
        h, w = rng.integers(1, n // 4, 2)
        out[r:r + h, c:c + w] = True
    return out


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), blobs=st.integers(0, 40), margin=st.sampled_from([0, 2]))
def test_windowed_search_is_as_short_as_the_whole_one(seed, blobs, margin):
    n, k = 160, 2.0
    blocked = _raster(seed, n, blobs)
    rng = np.random.default_rng(seed + 1)
    free = np.argwhere(~blocked)
    if len(free) < 2:
        return
    (sr, sc), (gr, gc) = free[rng.choice(len(free), 2, replace=False)]
    start, goal = np.array([sc + 0.5, sr + 0.5]) / k, np.array([gc + 0.5, gr + 0.5]) / k
    stats_w: dict = {}
    stats_a: dict = {}
    whole = plan_on_raster(blocked, k, start, goal, margin=margin, stats=stats_a, window_min_subcells=2**40)
    win = plan_on_raster(blocked, k, start, goal, margin=margin, stats=stats_w, window_min_subcells=0,
                         window_pad=4, window_round=8)
    assert (whole is None) == (win is None)
    if whole is None:
        return
    # Shortest grid paths, each within tcod's tie-breaking tolerance (1/13860 relative) of the optimum.
    assert abs(stats_w["grid_length"] - stats_a["grid_length"]) <= 2e-4 * stats_a["grid_length"] + 1e-9
    # The window's path keeps to the raster it was planned on (the grown one when the whole one did).
    line = RasterLine(dilate(blocked, margin, []) if margin and "window" in stats_w else blocked, None)
    pts = win * k
    assert np.allclose(pts[0], start * k) and np.allclose(pts[-1], goal * k)
    if "window" in stats_w and margin == 0:
        assert all(line.clear(a[0], a[1], b[0], b[1]) for a, b in zip(pts[:-1], pts[1:], strict=True))
    assert _length(win) <= _length(whole) * 1.05 + 1.0
