"""``validity.trajectories.first_contact`` against brute force on random timed paths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.trajectories import first_contact, hold


def _position(knots, times, t):
    """Independent of the module: linear between knots, held before the first and after the last."""
    if t <= times[0]:
        return knots[0]
    if t >= times[-1]:
        return knots[-1]
    i = np.searchsorted(times, t, side="right") - 1
    if times[i + 1] == times[i]:
        return knots[i + 1]
    f = (t - times[i]) / (times[i + 1] - times[i])
    return knots[i] + f * (knots[i + 1] - knots[i])


@st.composite
def timed_paths(draw, start_time=0.0):
    m = draw(st.integers(1, 5))
    knots = np.array([[draw(st.floats(-8, 8)), draw(st.floats(-8, 8))] for _ in range(m)])
    gaps = [draw(st.floats(0.1, 4.0)) for _ in range(m - 1)]
    times = start_time + draw(st.floats(-2, 2)) + np.concatenate([[0.0], np.cumsum(gaps)])
    return knots, times


@settings(max_examples=300, deadline=None)
@given(a=timed_paths(), b=timed_paths(), distance=st.floats(0.2, 3.0), t_from=st.floats(-1, 3),
       span=st.one_of(st.just(np.inf), st.floats(0.5, 10)))
def test_first_contact_matches_dense_sampling(a, b, distance, t_from, span):
    t_to = t_from + span
    got = first_contact(*a, *b, distance, t_from, t_to)
    # Sample densely up to the last breakpoint (or t_to); nothing moves after it.
    end = min(t_to, max(t_from, a[1][-1], b[1][-1]) + 1.0)
    ts = np.linspace(t_from, end, 4001)
    d = np.array([np.hypot(*(_position(*a, t) - _position(*b, t))) for t in ts])
    inside = d <= distance - 1e-6
    if np.isinf(got):
        assert not inside.any(), f"missed a contact at t={ts[np.argmax(inside)]}"
        return
    assert t_from - 1e-9 <= got <= t_to + 1e-9
    # At the reported time they are (within rounding) at the distance or closer ...
    gap = np.hypot(*(_position(*a, got) - _position(*b, got)))
    assert gap <= distance + 1e-6
    # ... and no sample before it is clearly inside.
    assert not inside[ts < got - 1e-6].any()


def test_head_on_contact_time_is_exact():
    # Two movers approach along x at 1 cell per time unit each, 10 cells apart: within 1 at t = 4.5.
    a = (np.array([[0.0, 0.0], [10.0, 0.0]]), np.array([0.0, 10.0]))
    b = (np.array([[10.0, 0.0], [0.0, 0.0]]), np.array([0.0, 10.0]))
    assert first_contact(*a, *b, 1.0, 0.0) == pytest.approx(4.5)
    # A window that ends before it sees none; one that starts inside it reports its start.
    assert first_contact(*a, *b, 1.0, 0.0, 4.0) == np.inf
    assert first_contact(*a, *b, 1.0, 5.0) == 5.0


def test_holds_count_after_the_last_knot():
    # b parks at (5, 0) at t = 1; a arrives there at t = 20, long after b's path ended.
    a = (np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([0.0, 20.0]))
    b = hold([5.0, 0.0], 1.0)
    assert first_contact(*a, *b, 1.0, 0.0) == pytest.approx(16.0)
    # Passing beside it at 2 cells never comes within 1.
    c = (np.array([[0.0, 2.0], [10.0, 2.0]]), np.array([0.0, 10.0]))
    assert first_contact(*c, *b, 1.0, 0.0) == np.inf


def test_paths_must_be_well_formed():
    with pytest.raises(ValueError, match="as many times as knots"):
        first_contact(np.zeros((2, 2)), np.zeros(3), np.zeros((1, 2)), np.zeros(1), 1.0, 0.0)
