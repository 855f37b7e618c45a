"""Tests for :mod:`validity.risk` and risk footprints (``Footprints(risk_eps=..., dt=...)``).

(a) the radius against a Monte Carlo simulation of the world's random walk;
(b) its structure (worst-case cap, monotonicity, concavity);
(c) ``risk_eps=None`` is bit-for-bit the worst-case code (a frozen copy below);
(d) risk footprints: the radius formula, and conservative hit times against
dense brute-force sampling.

Randomness only through ``np.random.default_rng(seed)``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.footprints import SHAPES, Footprints, first_conflict, segment_hit_times
from validity.risk import random_walk_radius, unit_radius_table

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
SHAPE = st.sampled_from(SHAPES)
EPS = st.sampled_from([0.3, 1e-2, 1e-3, 1e-6])

# The world's 9 moves (ompl_checkreset/world.py), unit length.
MOVES = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)
MOVES[5:] /= np.sqrt(2.0)

N_WALKS = 200_000
CHECKPOINTS = (5, 19, 20, 100, 400)
# Measured R / empirical (1 - eps) quantile, rng seed 0, 200 000 walks:
#   eps = 1e-2: 1.10 (5 steps), 1.19 (20), 1.21 (100), 1.22 (400)
#   eps = 1e-3: 1.04 (5 steps), 1.13 (20), 1.15 (100), 1.16 (400)
MAX_RATIO = 1.3


def test_moves_are_the_worlds():
    from ompl_checkreset.world import _DIRECTIONS

    assert np.array_equal(MOVES, _DIRECTIONS)


@pytest.fixture(scope="module")
def walks() -> dict[int, np.ndarray]:
    """(N_WALKS, 2) displacements of unit-step walks after each checkpoint's step count."""
    rng = np.random.default_rng(0)
    pos = np.zeros((N_WALKS, 2))
    out = {}
    for k in range(1, max(CHECKPOINTS) + 1):
        pos += MOVES[rng.integers(0, 9, N_WALKS)]
        if k in CHECKPOINTS:
            out[k] = pos.copy()
    return out


# --------------------------------------------------------------------------
# (a) Monte Carlo
# --------------------------------------------------------------------------


@pytest.mark.parametrize("eps", [1e-2, 1e-3])
@pytest.mark.parametrize("steps", [5, 20, 100, 400])
def test_radius_against_monte_carlo(walks, steps, eps):
    """Exceedance <= eps + 4 sigma (binomial, one-sided; a false alarm has probability
    ~3e-5 per case if the bound is valid), and R <= MAX_RATIO x the empirical quantile."""
    d = np.hypot(*walks[steps].T)
    length = 0.7
    R = random_walk_radius(steps, length, eps)
    exceed = np.mean(length * d >= R)
    assert exceed <= eps + 4.0 * np.sqrt(eps * (1 - eps) / N_WALKS), (exceed, eps)
    q = np.quantile(length * d, 1.0 - eps)
    assert q <= R <= MAX_RATIO * q, (R, q, R / q)


def test_footprint_contains_the_walk_between_steps(walks):
    """End to end: obstacles walking (straight within a step) from the sighting, at a time
    half-way through step 20, are outside their risk footprint with frequency <= eps."""
    eps, speed, dt, seen = 1e-2, 0.4, 2.5, 7.5
    step = speed * dt
    pos = step * (0.5 * (walks[19] + walks[20]))  # half-way through the 20th step
    fp = Footprints(np.zeros((1, 2)), seen, speed, 0.0, "disc", risk_eps=eps, dt=dt)
    t = seen + 19.5 * dt
    outside = ~fp.covers(pos, t)
    assert outside.mean() <= eps + 4.0 * np.sqrt(eps * (1 - eps) / N_WALKS)
    assert np.isclose(fp.radii(t)[0], random_walk_radius(20, step, eps), rtol=0, atol=1e-8)


# --------------------------------------------------------------------------
# (b) structure
# --------------------------------------------------------------------------


@pytest.mark.parametrize("eps", [0.5, 0.1, 1e-2, 1e-3, 1e-6, 1e-12])
def test_table_is_capped_monotone_and_concave(eps):
    T = unit_radius_table(eps, 5000)[:5001]
    n = np.arange(len(T))
    assert T[0] == 0.0
    assert np.all(n >= T)
    assert np.all(np.diff(T) >= 0.0)
    # Concavity (rounding aside): footprints.segment_hit_times relies on it.
    assert np.all(np.diff(T, 2) <= 1e-12)
    # Roughly sqrt(n) far out, much below the worst case.
    assert T[5000] < 6.0 * np.sqrt(5000)
    assert not T.flags.writeable


def test_small_step_counts_are_the_worst_case():
    """One step: |D| = L with probability 8/9; two: |D| = 2 L with probability 8/81.
    A valid radius must then be the worst case."""
    for eps in (0.5, 1e-2, 1e-6):
        assert random_walk_radius(1, 2.0, eps) == 2.0
    for eps in (0.09, 1e-3):
        assert random_walk_radius(2, 1.5, eps) == 3.0
    assert random_walk_radius(0, 1.0, 1e-3) == 0.0


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS)
def test_radius_is_monotone_and_below_worst_case(seed):
    rng = np.random.default_rng(seed)
    e1, e2 = np.sort(rng.choice([0.6, 0.2, 0.05, 1e-2, 1e-3, 1e-4, 1e-6, 1e-9], 2, replace=False))
    steps = np.sort(rng.integers(0, 3000, 40))
    length = rng.uniform(0.0, 3.0)
    r1 = random_walk_radius(steps, length, e1)
    r2 = random_walk_radius(steps, length, e2)
    assert r1.shape == steps.shape
    assert np.all(r1 <= steps * length) and np.all(r2 <= steps * length)
    assert np.all(np.diff(r1) >= 0.0) and np.all(np.diff(r2) >= 0.0)
    assert np.all(r1 >= r2)  # smaller eps, larger radius
    assert np.allclose(r1, length * random_walk_radius(steps, 1.0, e1), rtol=1e-14, atol=0)


def test_radius_api():
    assert isinstance(random_walk_radius(10, 1.0, 1e-3), float)
    assert random_walk_radius(2.3, 1.0, 1e-3) == random_walk_radius(3, 1.0, 1e-3)  # rounded up
    assert random_walk_radius([[1, 2], [3, 4]], [1.0, 2.0], 1e-3).shape == (2, 2)
    big = random_walk_radius([2**20, 2**21, 2**22], 1.0, 1e-3)  # beyond the table: computed
    assert np.all(np.diff(big) > 0) and np.allclose(big[1:] / big[:-1], np.sqrt(2), rtol=1e-3)
    for bad in (0.0, 1.0, -0.1, 2.0):
        with pytest.raises(ValueError, match="eps"):
            random_walk_radius(5, 1.0, bad)
    with pytest.raises(ValueError, match="steps"):
        random_walk_radius(-1, 1.0, 1e-3)
    with pytest.raises(ValueError, match="step_length"):
        random_walk_radius(1, -1.0, 1e-3)


def test_footprints_risk_validation():
    c = np.zeros((2, 2))
    with pytest.raises(ValueError, match="dt"):
        Footprints(c, 0.0, 1.0, 1.0, risk_eps=1e-3)
    with pytest.raises(ValueError, match="dt"):
        Footprints(c, 0.0, 1.0, 1.0, risk_eps=1e-3, dt=0.0)
    with pytest.raises(ValueError, match="risk_eps"):
        Footprints(c, 0.0, 1.0, 1.0, risk_eps=1.0, dt=1.0)
    fp = Footprints(c, 0.0, 1.0, 1.0, "square", 1e-3, 0.5)
    moved = fp.reset([1], [[3.0, 4.0]], 2.0)
    assert (moved.risk_eps, moved.dt, moved.shape) == (1e-3, 0.5, "square")
    assert moved.radii(2.0)[1] == 1.0 and moved.radii(2.0)[0] > 1.0


# --------------------------------------------------------------------------
# (c) risk_eps=None: bit-for-bit the worst-case code. Frozen copy of
#     validity/footprints.py before risk footprints existed.
# --------------------------------------------------------------------------

_EPS = 1e-9


def _ref_earliest_disc(d, u, r0, v, dur):
    a = np.sum(u * u, axis=-1) - v * v
    b = 2.0 * (np.sum(d * u, axis=-1) - r0 * v)
    c = np.sum(d * d, axis=-1) - r0 * r0
    out = np.full(np.broadcast(a, b, c, dur).shape, np.inf)
    inside = c <= 0.0
    out[inside] = 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4.0 * a * c
        q = -0.5 * (b + np.where(b >= 0.0, 1.0, -1.0) * np.sqrt(np.maximum(disc, 0.0)))
        r1, r2 = q / a, c / q
        root = np.where(a > 0, np.minimum(r1, r2), np.maximum(r1, r2))
        lin = -c / b
    quad = ~inside & (np.abs(a) > 1e-12) & (disc >= 0.0) & (root >= 0.0)
    out[quad] = root[quad]
    linear = ~inside & (np.abs(a) <= 1e-12) & (b < 0.0)
    out[linear] = lin[linear]
    out[out > dur + _EPS] = np.inf
    return out


def _ref_earliest_square(d, u, r0, v, dur):
    lo = np.zeros(np.broadcast(d[..., 0], dur).shape)
    hi = np.broadcast_to(np.asarray(dur, dtype=float), lo.shape).copy()
    for k in range(2):
        for g, h in ((u[..., k] - v, r0 - d[..., k]), (-u[..., k] - v, r0 + d[..., k])):
            g, h = np.broadcast_arrays(g, h)
            with np.errstate(divide="ignore", invalid="ignore"):
                bound = h / g
            pos = g > 1e-12
            neg = g < -1e-12
            zero = ~pos & ~neg
            hi = np.where(pos, np.minimum(hi, bound), hi)
            lo = np.where(neg, np.maximum(lo, bound), lo)
            lo = np.where(zero & (h < 0), np.inf, lo)
    return np.where(lo <= hi + _EPS, lo, np.inf)


def _ref_segment_hit_times(p0, p1, t0, t1, footprints):
    p0 = np.asarray(p0, dtype=float).reshape(-1, 2)
    p1 = np.asarray(p1, dtype=float).reshape(-1, 2)
    t0 = np.broadcast_to(np.asarray(t0, dtype=float), (len(p0),))
    dur = np.broadcast_to(np.asarray(t1, dtype=float), (len(p0),)) - t0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(dur[:, None] > 0, (p1 - p0) / dur[:, None], 0.0)
    earliest = _ref_earliest_disc if footprints.shape == "disc" else _ref_earliest_square
    seen = footprints.seen_at[None, :]
    v = footprints.speeds[None, :]
    base = footprints.base_radius[None, :]
    split = np.clip(seen - t0[:, None], 0.0, dur[:, None])
    d_a = p0[:, None, :] - footprints.centers[None, :, :]
    uu = np.broadcast_to(u[:, None, :], d_a.shape)
    s_a = earliest(d_a, uu, base, np.zeros_like(v), split)
    s_a = np.where(split > 0, s_a, np.inf)
    d_b = d_a + uu * split[..., None]
    r_b = base + v * np.maximum(0.0, t0[:, None] + split - seen)
    s_b = split + earliest(d_b, uu, r_b, v, dur[:, None] - split)
    hit_time = t0[:, None] + np.minimum(s_a, s_b)
    lam = np.zeros(hit_time.shape)
    jump = np.flatnonzero((dur <= 0) & np.any(p1 != p0, axis=1))
    if jump.size:
        w = np.broadcast_to((p1 - p0)[jump, None, :], d_a[jump].shape)
        r_now = base + v * np.maximum(0.0, t0[jump, None] - seen)
        lam_j = earliest(d_a[jump], w, r_now, np.zeros_like(v), np.ones((jump.size, 1)))
        lam[jump] = np.where(np.isfinite(lam_j), lam_j, 0.0)
        hit_time[jump] = np.where(np.isfinite(lam_j), t0[jump, None], np.inf)
    return hit_time, lam


def _ref_clearance(fp, points, times):
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    t = np.broadcast_to(np.asarray(times, dtype=float), (len(p),))
    if len(fp) == 0:
        return np.full(len(p), np.inf)
    r = fp.base_radius[None, :] + fp.speeds[None, :] * np.maximum(0.0, t[:, None] - fp.seen_at[None, :])
    return np.min(fp.distance(p) - r, axis=1)


def random_segments(rng, n_seg: int, t_lo: float, t_hi: float):
    """Segments near the origin: ordinary, waits, zero-duration (still or jumping), long."""
    p0 = rng.uniform(-8, 8, (n_seg, 2))
    t0 = rng.uniform(t_lo, t_hi, n_seg)
    dur = rng.choice([0.0, 0.3, 1.0, 4.0, 15.0], n_seg) * rng.uniform(0.5, 1.0, n_seg)
    p1 = p0 + rng.uniform(-1.5, 1.5, (n_seg, 2)) * np.maximum(dur, 1.0)[:, None]
    still = rng.random(n_seg) < 0.15
    p1[still] = p0[still]
    return p0, p1, t0, t0 + dur


def random_obstacles(rng, n_obs: int, shape: str, **risk):
    centers = rng.uniform(-8, 8, (n_obs, 2))
    speeds = np.where(rng.random(n_obs) < 0.2, 0.0, rng.uniform(0.05, 1.5, n_obs))
    base = rng.uniform(0.0, 2.0, n_obs)
    seen = rng.uniform(-20, 5, n_obs)
    return Footprints(centers, seen, speeds, base, shape, **risk)


@settings(max_examples=150, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n_obs=st.integers(0, 6), n_seg=st.integers(1, 8), with_dt=st.booleans())
def test_without_risk_bit_for_bit(seed, shape, n_obs, n_seg, with_dt):
    rng = np.random.default_rng(seed)
    fp = random_obstacles(rng, n_obs, shape, **({"dt": 0.5} if with_dt else {}))
    assert fp.risk_eps is None
    p0, p1, t0, t1 = random_segments(rng, n_seg, -25.0, 10.0)
    hit, lam = segment_hit_times(p0, p1, t0, t1, fp)
    ref_hit, ref_lam = _ref_segment_hit_times(p0, p1, t0, t1, fp)
    assert np.array_equal(hit, ref_hit) and np.array_equal(lam, ref_lam)
    # first_conflict on a timed path: the argmin of the reference hit times.
    path = rng.uniform(-8, 8, (n_seg + 1, 2))
    times = np.sort(rng.uniform(-25, 10, n_seg + 1))
    c = first_conflict(path, times, fp)
    ref, _ = _ref_segment_hit_times(path[:-1], path[1:], times[:-1], times[1:], fp)
    if n_obs == 0 or not np.isfinite(ref).any():
        assert c is None
    else:
        seg, obs = np.unravel_index(np.argmin(ref), ref.shape)
        assert (c.time, c.segment, c.obstacle) == (ref[seg, obs], seg, obs)
    pts = rng.uniform(-10, 10, (30, 2))
    ts = rng.uniform(-25, 10, 30)
    assert np.array_equal(fp.clearance(pts, ts), _ref_clearance(fp, pts, ts))
    assert np.array_equal(fp.covers(pts, ts), _ref_clearance(fp, pts, ts) <= 0.0)
    for t in ts[:5]:
        assert np.array_equal(fp.radii(t), fp.base_radius + fp.speeds * np.maximum(0.0, t - fp.seen_at))
    ids = np.arange(n_obs)[::2]
    r = fp.reset(ids, pts[: len(ids)], 3.0)
    assert r.risk_eps is None
    assert np.array_equal(r.radii(4.0), r.base_radius + r.speeds * np.maximum(0.0, 4.0 - r.seen_at))


def test_positional_constructor_unchanged():
    fp = Footprints(np.zeros((1, 2)), 0.0, 1.0, 0.5, "square")
    assert (fp.shape, fp.risk_eps, fp.dt) == ("square", None, None)


# --------------------------------------------------------------------------
# (d) risk footprints
# --------------------------------------------------------------------------

TOL_T = 1e-9


def risk_obstacles(rng, n_obs: int, shape: str):
    eps = float(rng.choice([0.3, 1e-2, 1e-3, 1e-6]))
    dt = float(rng.choice([0.5, 1.0, 2.0]))
    fp = random_obstacles(rng, n_obs, shape, risk_eps=eps, dt=dt)
    # Sightings mostly on the step grid, as in the world.
    on_grid = rng.random(n_obs) < 0.7
    seen = np.where(on_grid, dt * np.round(fp.seen_at / dt), fp.seen_at)
    return Footprints(fp.centers, seen, fp.speeds, fp.base_radius, shape, eps, dt)


def expected_radii(fp: Footprints, t: float) -> np.ndarray:
    """The documented formula, computed through the public random_walk_radius."""
    tau = np.maximum(0.0, t - fp.seen_at)
    steps = np.maximum(0.0, np.ceil(tau / fp.dt - 1e-9))
    step = fp.speeds * fp.dt
    risk = random_walk_radius(steps, step, fp.risk_eps) + step * 1e-9
    return fp.base_radius + np.minimum(fp.speeds * tau, risk)


@settings(max_examples=80, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n_obs=st.integers(1, 6))
def test_covers_agrees_with_radius_formula(seed, shape, n_obs):
    rng = np.random.default_rng(seed)
    fp = risk_obstacles(rng, n_obs, shape)
    worst = Footprints(fp.centers, fp.seen_at, fp.speeds, fp.base_radius, shape)
    ts = np.concatenate([rng.uniform(-30, 300, 40), fp.seen_at + fp.dt * rng.integers(0, 50, n_obs)])
    pts = rng.uniform(-60, 60, (len(ts), 2))
    r_prev = fp.radii(-1e9)
    for t in np.sort(ts):
        r = fp.radii(t)
        assert np.allclose(r, expected_radii(fp, t), rtol=1e-13, atol=1e-12)
        assert np.all(r <= worst.radii(t) + 1e-12) and np.all(r >= fp.base_radius)
        assert np.all(r >= r_prev)  # footprints only grow
        r_prev = r
    r = np.stack([fp.radii(t) for t in ts])
    assert np.array_equal(fp.clearance(pts, ts), np.min(fp.distance(pts) - r, axis=1))
    assert np.array_equal(fp.covers(pts, ts), np.any(fp.distance(pts) <= r, axis=1))


@settings(max_examples=150, deadline=None)
@given(seed=SEEDS, eps=EPS, dt=st.sampled_from([0.25, 1.0, 3.0]))
def test_risk_envelope_is_above_the_radius(seed, eps, dt):
    """The affine bound used in segment_hit_times, sampled densely, also around step boundaries."""
    rng = np.random.default_rng(seed)
    n = 5
    fp = Footprints(np.zeros((n, 2)), 0.0, rng.uniform(0.0, 2.0, n), rng.uniform(0, 1, n), risk_eps=eps, dt=dt)
    ids = np.arange(n)
    ta = dt * np.where(rng.random(n) < 0.5, rng.integers(0, 60, n), rng.uniform(0, 3000, n))
    tb = ta + dt * rng.choice([0.0, 0.5, 1.0, 3.0, 40.0, 400.0], n) * rng.uniform(0.5, 1.0, n)
    tb = np.where(rng.random(n) < 0.3, dt * np.ceil(tb / dt), tb)  # whole steps
    r0, v = fp._risk_envelope(ta, tb, ids)
    f = np.linspace(0.0, 1.0, 1001)
    grid = dt * np.arange(0, np.ceil(tb.max() / dt) + 2)
    for i in ids:
        t = np.concatenate([ta[i] + f * (tb[i] - ta[i]), grid[(grid >= ta[i]) & (grid <= tb[i])]])
        t = np.concatenate([t, np.nextafter(t, np.inf), np.nextafter(t, -np.inf)])
        t = t[(t >= ta[i]) & (t <= tb[i])]
        true = fp._radius(t[:, None])[:, i]
        assert np.all(r0[i] + v[i] * (t - ta[i]) >= true), (i, ta[i], tb[i])


N_BRUTE = 3001


@settings(max_examples=120, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n_obs=st.integers(1, 5), n_seg=st.integers(1, 6))
def test_risk_hits_never_later_than_brute_force(seed, shape, n_obs, n_seg):
    rng = np.random.default_rng(seed)
    fp = risk_obstacles(rng, n_obs, shape)
    worst = Footprints(fp.centers, fp.seen_at, fp.speeds, fp.base_radius, shape)
    p0, p1, t0, t1 = random_segments(rng, n_seg, -20.0, 20.0)
    # Some segments on whole steps, starting at or after the sighting: the loop's case.
    aligned = rng.random(n_seg) < 0.4
    k0 = rng.integers(0, 12, n_seg)
    t0 = np.where(aligned, fp.seen_at[0] + fp.dt * k0, t0)
    t1 = np.where(aligned, t0 + fp.dt, t1)
    hit, lam = segment_hit_times(p0, p1, t0, t1, fp)
    hit_w, _ = segment_hit_times(p0, p1, t0, t1, worst)
    # Never earlier than the worst case, and no hit where it has none.
    assert np.all(hit >= hit_w - TOL_T)
    f = np.linspace(0.0, 1.0, N_BRUTE)
    for i in range(n_seg):
        pts = p0[i] + f[:, None] * (p1[i] - p0[i])
        ts = t0[i] + f * (t1[i] - t0[i])
        covered = fp.distance(pts) <= fp._radius(ts[:, None])  # (N_BRUTE, N)
        for j in range(n_obs):
            first = np.flatnonzero(covered[:, j])
            if t1[i] > t0[i]:
                if first.size:
                    assert hit[i, j] <= ts[first[0]] + TOL_T, (i, j, hit[i, j], ts[first[0]])
                    if aligned[i] and j == 0:
                        # One whole step after the sighting: exact but at the opening instant.
                        assert ts[first[0]] <= max(hit[i, j], t0[i]) + (t1[i] - t0[i]) / (N_BRUTE - 1) + TOL_T
            elif first.size:  # zero-duration: swept at its one instant
                assert hit[i, j] == t0[i] and lam[i, j] <= f[first[0]] + 1e-9


@settings(max_examples=80, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n_obs=st.integers(1, 6), n_vert=st.integers(1, 7))
def test_risk_first_conflict_never_later_than_brute_force(seed, shape, n_obs, n_vert):
    rng = np.random.default_rng(seed)
    fp = risk_obstacles(rng, n_obs, shape)
    steps = rng.uniform(-1.2, 1.2, (n_vert, 2)) * fp.dt
    path = rng.uniform(-6, 6, 2) + np.cumsum(steps, axis=0)
    durations = rng.choice([0.0, 0.5, 1.0, 1.0, 3.0], n_vert - 1)  # in steps, some zero
    times = rng.uniform(-5, 15) + fp.dt * np.concatenate([[0.0], np.cumsum(durations)])
    c = first_conflict(path, times, fp)
    f = np.linspace(0.0, 1.0, 1001)
    if n_vert == 1:
        pts, ts = path, times
    else:
        pts = np.vstack([path[k] + f[:, None] * (path[k + 1] - path[k]) for k in range(n_vert - 1)])
        ts = np.concatenate([times[k] + f * (times[k + 1] - times[k]) for k in range(n_vert - 1)])
    covered = np.flatnonzero(fp.covers(pts, ts))
    if covered.size:
        assert c is not None and c.time <= ts[covered[0]] + TOL_T
    if c is not None:
        assert times[0] - TOL_T <= c.time <= times[-1] + TOL_T


@settings(max_examples=200, deadline=None)
@given(seed=SEEDS, shape=SHAPE)
def test_span_is_the_covered_interval(seed, shape):
    """The (entry, exit) solvers behind the risk refinement: entry is the worst-case
    solver's, and every covered instant lies in [entry, exit] (an interval)."""
    from validity.footprints import _earliest_disc, _earliest_square, _span_disc, _span_square

    rng = np.random.default_rng(seed)
    k = 40
    d = rng.uniform(-6, 6, (k, 2))
    u = rng.uniform(-2, 2, (k, 2)) * (rng.random((k, 1)) < 0.9)
    r0 = rng.uniform(0, 3, (2, k))
    v = np.where(rng.random((2, k)) < 0.3, 0.0, rng.uniform(0, 2.5, (2, k)))
    v[0, :5] = np.hypot(*u[:5].T)  # radius as fast as the robot: the linear case
    dur = rng.choice([0.0, 0.5, 3.0, 10.0], k)
    span, earliest = (_span_disc, _earliest_disc) if shape == "disc" else (_span_square, _earliest_square)
    entry, leave = span(d, u, r0, v, dur)
    for i in range(2):
        assert np.array_equal(np.isfinite(entry[i]), np.isfinite(earliest(d, u, r0[i], v[i], dur)))
        assert np.allclose(entry[i], earliest(d, u, r0[i], v[i], dur), rtol=0, atol=1e-9, equal_nan=False)
    s = np.linspace(0.0, 1.0, 2001)[:, None] * dur[None, :]  # (samples, k)
    pos = d[None] + u[None] * s[..., None]
    dist = np.hypot(pos[..., 0], pos[..., 1]) if shape == "disc" else np.max(np.abs(pos), axis=-1)
    for i in range(2):
        covered = dist <= r0[i] + v[i] * s
        for j in np.flatnonzero(covered.any(axis=0)):
            cs = s[covered[:, j], j]
            assert entry[i, j] <= cs.min() + 1e-9 and cs.max() <= leave[i, j] + 1e-9
