"""geometry.WallClearance (the world's static test on big maps): the exact swept test's answers, bit for bit,
with a cheap clearance test first."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset import maps
from ompl_checkreset.geometry import WallClearance, segments_hit_static


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), corridor=st.integers(1, 5), radius=st.floats(0.0, 1.5),
       length=st.floats(0.0, 2.5))
def test_wall_clearance_answers_as_the_exact_swept_test(seed, corridor, radius, length):
    rng = np.random.default_rng(seed)
    grid = maps.maze(30, 24, seed % 1000, corridor=corridor, wall=1)
    a = rng.uniform(-1.0, 31.0, (400, 2))
    ang = rng.uniform(0.0, 2 * np.pi, 400)
    b = a + length * rng.uniform(0.0, 1.0, (400, 1)) * np.column_stack([np.cos(ang), np.sin(ang)])
    # Starts and ends on cell edges and corners too (exact ties).
    a[:40] = np.round(a[:40] * 2) / 2
    b[:20] = np.round(b[:20] * 2) / 2
    wc = WallClearance(grid)
    assert np.array_equal(wc.segments_hit(a, b, radius), segments_hit_static(a, b, radius, grid))
    assert np.array_equal(wc.segments_hit(a, a, radius), segments_hit_static(a, a, radius, grid))


def test_wall_clearance_without_walls_is_the_box_test():
    grid = np.zeros((10, 12), dtype=bool)
    a = np.array([[0.2, 5.0], [5.0, 5.0], [11.6, 3.0]])
    b = a + 0.3
    assert np.array_equal(WallClearance(grid).segments_hit(a, b, 0.5), segments_hit_static(a, b, 0.5, grid))
