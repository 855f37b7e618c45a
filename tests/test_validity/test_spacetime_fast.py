"""The prepared (raster) space-time validator against the exact one (issue 7: the speed-up stays sound).

``TimedValidity`` is the exact test (``Footprints.covers`` for states,
``segment_hit_times`` plus the sampled static check for motions);
``TimedValidity.prepare`` decides most queries from arrival-time rasters and
asks the exact test otherwise. It must never accept what the exact test
rejects; it is also built never to reject what the exact test accepts, so
the properties below assert equal answers, for disc, square and risk
footprints, with a static map and with an ``extra_arrival`` raster.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.arrival import segment_cells
from validity.footprints import Footprints
from validity.spacetime import TimedValidity

K = 2
SIZE = 40  # cells
coord = st.floats(0.0, float(SIZE))
SEEDS = st.integers(0, 2**32 - 1)


def make_validity(seed: int, shape: str, risk: bool, n: int, walls: bool, extra: bool) -> TimedValidity:
    rng = np.random.default_rng(seed)
    fp = Footprints(
        centers=rng.uniform(0, SIZE, (n, 2)),
        seen_at=rng.choice([0.0, 0.0, 3.0, rng.uniform(-20, 10)], n),
        speeds=rng.choice([0.5, 0.5, 0.25, 0.0, 1.0], n),
        base_radius=rng.uniform(0.5, 1.5, n),
        shape=shape,
        risk_eps=float(rng.choice([1e-3, 0.1])) if risk else None,
        dt=1.0 if risk else None,
    )
    blocked = np.zeros((SIZE * K, SIZE * K), dtype=bool)
    if walls:
        r, c = rng.integers(0, SIZE * K - 10, 2)
        blocked[r : r + 10, c : c + 3] = True
    arrival = synthetic_arrival(rng) if extra else None
    return TimedValidity(fp, blocked, K, max_speed=1.0, extra_arrival=arrival, extra_slope=2.0)


def synthetic_arrival(rng: np.random.Generator) -> np.ndarray:
    """An 'unknown obstacles' raster: arrival from a point outside at speed 0.5, conservative per cell."""
    src = rng.uniform(-10, SIZE + 10, 2)
    h = 1.0 / K
    lo = np.arange(SIZE * K) * h
    gx = np.maximum(np.maximum(lo - src[0], src[0] - (lo + h)), 0.0)
    gy = np.maximum(np.maximum(lo - src[1], src[1] - (lo + h)), 0.0)
    return rng.uniform(0, 10) + np.hypot(gy[:, None], gx[None, :]) / 0.5


def motion_near(v: TimedValidity, data, t_start: float) -> tuple[float, ...]:
    """A motion, often ending near a footprint's boundary at about the time it arrives there."""
    fp = v.footprints
    x0, y0 = data.draw(coord), data.draw(coord)
    t0 = t_start + data.draw(st.floats(0.0, 40.0))
    if len(fp) and data.draw(st.booleans()):
        i = data.draw(st.integers(0, len(fp) - 1))
        ang = data.draw(st.floats(0, 2 * math.pi))
        d = data.draw(st.floats(0.0, 30.0))
        x1 = float(np.clip(fp.centers[i, 0] + d * math.cos(ang), 0, SIZE))
        y1 = float(np.clip(fp.centers[i, 1] + d * math.sin(ang), 0, SIZE))
        dist = math.hypot(x1 - x0, y1 - y0)
        reach = fp.seen_at[i] + max(0.0, d - fp.base_radius[i]) / max(fp.speeds[i], 1e-3)
        t1 = max(t0 + dist * (1 + 1e-6) + 1e-6, reach + data.draw(st.floats(-1.0, 1.0)))
    else:
        x1, y1 = data.draw(coord), data.draw(coord)
        t1 = t0 + data.draw(st.floats(-1.0, 60.0))
    return x0, y0, t0, x1, y1, t1


@pytest.mark.parametrize("shape", ["disc", "square"])
@pytest.mark.parametrize("risk", [False, True])
@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, n=st.integers(0, 8), walls=st.booleans(), extra=st.booleans(), data=st.data())
def test_prepared_validator_answers_as_the_exact_one(shape, risk, seed, n, walls, extra, data):
    v = make_validity(seed, shape, risk, n, walls, extra)
    lo = (data.draw(st.floats(0, 20)), data.draw(st.floats(0, 20)))
    hi = (lo[0] + data.draw(st.floats(1, 20)), lo[1] + data.draw(st.floats(1, 20)))
    t_start = data.draw(st.floats(0.0, 20.0))
    fast = v.prepare(lo, hi, t_start + 60.0, t_start)
    for _ in range(25):
        m = motion_near(v, data, t_start)
        assert fast.motion_valid(*m) == v.motion_valid(*m), m
        x, y, t = m[3], m[4], m[5]
        assert fast.state_valid(x, y, t) == v.state_valid(x, y, t), (x, y, t)
    assert fast.counts["motion_fast"] > 0


def sampled_clear(v: TimedValidity, m, step: float = 0.01) -> bool:
    """Independent check: dense samples clear of every footprint (its radii) and before extra_arrival."""
    x0, y0, t0, x1, y1, t1 = m
    fp = v.footprints
    n = max(2, int(math.ceil(max(math.hypot(x1 - x0, y1 - y0), t1 - t0) / step)) + 1)
    for f in np.linspace(0.0, 1.0, n):
        p = np.array([x0 + f * (x1 - x0), y0 + f * (y1 - y0)])
        t = t0 + f * (t1 - t0)
        if len(fp) and (fp.distance(p)[0] <= fp.radii(t)).any():
            return False
        if v.extra_arrival is not None:
            r, c = min(int(p[1] * K), SIZE * K - 1), min(int(p[0] * K), SIZE * K - 1)
            if t >= v.extra_arrival[r, c]:
                return False
    return True


@settings(max_examples=80, deadline=None)
@given(seed=SEEDS, shape=st.sampled_from(["disc", "square"]), risk=st.booleans(), data=st.data())
def test_an_accepted_motion_is_clear_at_every_sampled_instant(seed, shape, risk, data):
    v = make_validity(seed, shape, risk, 6, walls=False, extra=True)
    fast = v.prepare((0.0, 0.0), (SIZE, SIZE), 80.0, 0.0)
    for _ in range(20):
        m = motion_near(v, data, 0.0)
        if fast.motion_valid(*m):
            assert sampled_clear(v, m), m


def test_extra_arrival_is_tested_on_every_cell_a_motion_crosses():
    fp = Footprints(np.zeros((0, 2)), np.zeros(0), 0.5, 1.0)
    extra = np.full((20, 20), np.inf)
    extra[5, 5] = 0.0  # cell x in [2.5, 3], y in [2.5, 3]: closed from the start
    v = TimedValidity(fp, np.zeros((20, 20), dtype=bool), 2, 1.0, resolution=0.25, extra_arrival=extra)
    fast = v.prepare((0, 0), (10, 10), 50.0, 0.0)
    # Clips the cell's corner (2.5, 3.0) between two samples of 0.25 cells.
    clip = (2.0, 3.4, 0.0, 3.1, 2.3, 5.0)
    far = (2.0, 3.6, 0.0, 3.1, 2.5, 5.0)
    for w in (v, fast):
        assert not w.motion_valid(*clip)
        assert w.motion_valid(*far) == all(r != 5 or c != 5 for r, c, _ in segment_cells(4.0, 7.2, 6.2, 5.0))
        assert not w.state_valid(2.7, 2.7, 0.0) and w.state_valid(2.7, 2.4, 0.0)
    with pytest.raises(ValueError, match="extra_arrival"):
        TimedValidity(fp, np.zeros((20, 20), dtype=bool), 2, 1.0, extra_arrival=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="extra_slope"):
        TimedValidity(fp, np.zeros((20, 20), dtype=bool), 2, 1.0, extra_slope=-1.0)


@settings(max_examples=300, deadline=None)
@given(u0=st.floats(-5, 25), w0=st.floats(-5, 25), u1=st.floats(-5, 25), w1=st.floats(-5, 25))
def test_segment_cells_holds_every_point_of_the_segment_until_it_leaves(u0, w0, u1, w1):
    cells: dict[tuple[int, int], float] = {}
    for r, c, f in segment_cells(u0, w0, u1, w1):
        cells[(r, c)] = max(f, cells.get((r, c), -1.0))
    for f in np.linspace(0.0, 1.0, 501):
        u, w = u0 + f * (u1 - u0), w0 + f * (w1 - w0)
        key = (math.floor(w), math.floor(u))
        assert key in cells and cells[key] >= f - 1e-12, (f, key)


def test_prepared_validator_decides_most_planner_queries_by_lookup():
    rng = np.random.default_rng(4)
    fp = Footprints(rng.uniform(0, SIZE, (10, 2)), np.zeros(10), 0.5, 1.0, "square")
    v = TimedValidity(fp, np.zeros((SIZE * K, SIZE * K), dtype=bool), K, 1.0)
    fast = v.prepare((0.0, 0.0), (SIZE, SIZE), 60.0, 0.0)
    for _ in range(500):
        x0, y0, x1, y1 = rng.uniform(0, SIZE, 4)
        t0 = rng.uniform(0, 30)
        m = (x0, y0, t0, x1, y1, t0 + math.hypot(x1 - x0, y1 - y0) * rng.uniform(1, 2) + 1e-3)
        assert fast.motion_valid(*m) == v.motion_valid(*m)
    assert fast.counts["motion_fast"] >= 0.9 * 500


@settings(max_examples=150, deadline=None)
@given(eps=st.sampled_from([1e-3, 1e-2]), seen=st.floats(-30.0, 0.0), t0=st.floats(0.0, 20.0),
       dur=st.floats(5.0, 80.0), ang=st.floats(0, 2 * math.pi), extra_d=st.floats(-0.05, 0.6),
       drift=st.floats(-0.3, 0.3))
def test_risk_motions_just_outside_the_end_radius_get_the_exact_answer(eps, seen, t0, dur, ang, extra_d, drift):
    # segment_hit_times bounds a risk radius on a long motion by a line that ends above the true radius at
    # its end: a robot waiting just outside that radius is rejected by the exact test, and must be here too.
    k = 8
    fp = Footprints(np.array([[20.0, 20.0]]), np.array([seen]), 0.5, 1.0, "disc", risk_eps=eps, dt=1.0)
    v = TimedValidity(fp, np.zeros((40 * k, 40 * k), dtype=bool), k, max_speed=1.0)
    t1 = t0 + dur
    d = float(fp.radii(t1)[0]) + extra_d
    p0 = np.array([20.0 + d * math.cos(ang), 20.0 + d * math.sin(ang)])
    p1 = p0 + drift * np.array([-math.sin(ang), math.cos(ang)])  # along the circle, slowly
    fast = v.prepare((0.0, 0.0), (40.0, 40.0), t1 + 1.0, 0.0)
    m = (*p0, t0, *p1, t1)
    assert fast.motion_valid(*m) == v.motion_valid(*m)
