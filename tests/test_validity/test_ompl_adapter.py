"""The OMPL adapters over a raster: the callable and the StateValidityChecker subclass."""

import numpy as np
from ompl import base as ob

from validity.ompl_adapter import raster_state_validity_checker, raster_validity_fn


def _state(space, x, y):
    s = space.allocState()
    s[0], s[1] = x, y
    return s


def _space(w, h):
    space = ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2)
    b.setLow(0, 0.0)
    b.setHigh(0, float(w))
    b.setLow(1, 0.0)
    b.setHigh(1, float(h))
    space.setBounds(b)
    return space


def test_callable_reads_rows_as_y_and_accepts_the_far_edge():
    blocked = np.zeros((4, 6), dtype=bool)  # k = 2 over a 3 x 2 world
    blocked[1, 4] = True  # y in [0.5, 1), x in [2, 2.5)
    fn = raster_validity_fn(blocked, 2)
    space = _space(3, 2)
    assert not fn(_state(space, 2.2, 0.7))
    assert fn(_state(space, 0.7, 2.2 - 1.5))  # the transposed cell is free
    assert fn(_state(space, 3.0, 2.0))  # the far corner belongs to the last sub-cell
    assert not fn(_state(space, 3.01, 1.0))
    assert not fn(_state(space, -0.01, 1.0))


def test_checker_subclass_agrees_and_gives_clearance():
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[10, 10] = True  # sub-cell centre (5.25, 5.25) with k = 2
    space = _space(10, 10)
    si = ob.SpaceInformation(space)
    checker = raster_state_validity_checker(si, blocked, 2)
    fn = raster_validity_fn(blocked, 2)
    rng = np.random.default_rng(4)
    for x, y in rng.uniform(0, 10, (200, 2)):
        s = _state(space, x, y)
        assert checker.isValid(s) == fn(s)
    assert checker.clearance(_state(space, 5.2, 5.2)) == 0.0
    far = checker.clearance(_state(space, 0.2, 0.2))
    assert abs(far - np.hypot(5.0, 5.0)) < 1e-9  # sub-cell (0, 0) centre to (5.25, 5.25), in cells
