"""Property and hand-written tests for :mod:`validity.footprints`.

Conventions: continuous ``(x, y)`` in cell units. Randomness only through
``np.random.default_rng(seed)`` with ``seed`` drawn by hypothesis.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from validity.footprints import SHAPES, Conflict, Footprints, first_conflict

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
SHAPE = st.sampled_from(SHAPES)

# Brute-force sampling density and tolerances for the first_conflict oracle.
N_SAMPLES = 2000
TOL_T = 1e-6  # time tolerance
TOL_C = 1e-6  # clearance tolerance (cells)
MUST_HIT = 1e-9  # a sample with clearance below -MUST_HIT is unambiguously covered


def make_fp(centers, seen_at, speeds, base, shape="disc") -> Footprints:
    return Footprints(np.asarray(centers, dtype=float).reshape(-1, 2), seen_at, speeds, base, shape)


def single(fp: Footprints, i: int) -> Footprints:
    """Footprints holding only obstacle ``i`` of ``fp``."""
    return Footprints(fp.centers[[i]], fp.seen_at[[i]], fp.speeds[[i]], fp.base_radius[[i]], fp.shape)


# --------------------------------------------------------------------------
# 1. Containment: a speed-bounded obstacle's collision envelope stays inside
#    its footprint.
# --------------------------------------------------------------------------


def obstacle_knots(rng: np.random.Generator, mode: str, n_steps: int, v: float):
    """Durations and (n_steps, 2) velocities of a piecewise-linear motion, |vel| <= v."""
    dur = rng.uniform(0.01, 3.0, n_steps)
    if mode == "straight":  # adversarial: one direction, full speed
        ang = np.full(n_steps, rng.uniform(0, 2 * np.pi))
        spd = np.full(n_steps, v)
    elif mode == "diagonal":  # full-speed diagonal moves, possibly turning
        dirs = rng.choice([-1.0, 1.0], size=(n_steps, 2)) / np.sqrt(2.0)
        return dur, dirs * v
    elif mode == "diagonal_straight":  # one diagonal, full speed (worst case for the disc)
        d = rng.choice([-1.0, 1.0], size=2) / np.sqrt(2.0)
        return dur, np.tile(d, (n_steps, 1)) * v
    elif mode == "axis":  # full speed along the axes
        axes = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        return dur, axes[rng.integers(0, 4, n_steps)] * v
    else:  # random directions, speeds in [0, v] with some exactly v
        ang = rng.uniform(0, 2 * np.pi, n_steps)
        spd = v * np.where(rng.random(n_steps) < 0.3, 1.0, rng.uniform(0, 1, n_steps))
    return dur, np.stack([np.cos(ang), np.sin(ang)], axis=1) * spd[:, None]


@settings(max_examples=300, deadline=None)
@given(
    seed=SEEDS,
    shape=SHAPE,
    mode=st.sampled_from(["straight", "diagonal", "diagonal_straight", "axis", "random"]),
    n_steps=st.integers(1, 8),
    static=st.booleans(),
)
def test_containment_speed_bounded_obstacle(seed, shape, mode, n_steps, static):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-20, 20, 2)
    t0 = rng.uniform(-5, 5)
    v = 0.0 if static else rng.uniform(0.05, 3.0)
    base = rng.uniform(0.05, 3.0)
    dur, vel = obstacle_knots(rng, mode, n_steps, v)
    # Knots of the obstacle trajectory.
    kt = t0 + np.concatenate([[0.0], np.cumsum(dur)])
    kp = c + np.concatenate([np.zeros((1, 2)), np.cumsum(vel * dur[:, None], axis=0)])
    # Sanity on the generator: the motion keeps to the speed bound.
    step = np.hypot(*np.diff(kp, axis=0).T)
    assert np.all(step <= v * dur * (1 + 1e-12) + 1e-15)

    fp = Footprints(c.reshape(1, 2), t0, v, base, shape)
    times = np.concatenate([kt, rng.uniform(t0, kt[-1] + 1.0, 12)])
    for t in times:
        o = np.array([np.interp(t, kt, kp[:, 0]), np.interp(t, kt, kp[:, 1])])
        # Robot centres in true contact: |p - o| < base. Sample the open disc,
        # including points just inside its rim in many directions.
        m = 64
        ang = rng.uniform(0, 2 * np.pi, m)
        rho = np.concatenate([rng.uniform(0, 1, m // 2), np.full(m - m // 2, 1 - 1e-9)])
        p = o + base * rho[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        p = np.vstack([o, p])
        assert np.all(fp.covers(p, t)), (t, o, p[~fp.covers(p, t)])
        assert np.all(fp.clearance(p, t) <= 0.0)
        # The obstacle centre itself.
        assert fp.covers(o, t)[0]


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, shape=SHAPE)
def test_footprint_is_tight_just_outside(seed, shape):
    """Points just beyond R(t) (in the shape's metric) are not covered: covers is not trivially True."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-10, 10, 2)
    t0, v, base = rng.uniform(-3, 3), rng.uniform(0, 2), rng.uniform(0.1, 2)
    fp = Footprints(c.reshape(1, 2), t0, v, base, shape)
    t = t0 + rng.uniform(0, 5)
    R = base + v * (t - t0)
    ang = rng.uniform(0, 2 * np.pi, 50)
    w = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    if shape == "square":
        w = w / np.max(np.abs(w), axis=1, keepdims=True)  # unit Chebyshev norm
    outside = c + (R + 1e-6) * w
    inside = c + (R - 1e-6) * w
    assert not np.any(fp.covers(outside, t))
    assert np.all(fp.covers(inside, t))
    assert np.allclose(fp.clearance(outside, t), 1e-6, atol=1e-9)
    # Before the sighting the footprint does not shrink below base_radius.
    assert np.isclose(fp.radii(t0 - 10.0)[0], base)


def test_square_contains_disc_but_not_conversely():
    disc = make_fp([[0, 0]], 0.0, 1.0, 1.0, "disc")
    sq = make_fp([[0, 0]], 0.0, 1.0, 1.0, "square")
    corner = np.array([[1.9, 1.9]])  # Chebyshev 1.9 <= 2, Euclidean 2.69 > 2 at t = 1
    assert sq.covers(corner, 1.0)[0]
    assert not disc.covers(corner, 1.0)[0]
    assert np.isclose(sq.clearance(corner, 1.0)[0], -0.1)
    assert np.isclose(disc.clearance(corner, 1.0)[0], np.hypot(1.9, 1.9) - 2.0)


def test_covers_is_closed_on_the_boundary():
    fp = make_fp([[0, 0]], 0.0, 0.5, 1.0, "disc")
    # At t = 2: R = 2 exactly (representable).
    assert fp.covers([[2.0, 0.0]], 2.0)[0]
    assert not fp.covers([[2.0 + 1e-12, 0.0]], 2.0)[0]
    sq = make_fp([[0, 0]], 0.0, 0.5, 1.0, "square")
    assert sq.covers([[2.0, -2.0]], 2.0)[0]
    assert not sq.covers([[2.0, -2.0 - 1e-12]], 2.0)[0]


# --------------------------------------------------------------------------
# 2. first_conflict agrees with brute-force dense sampling.
# --------------------------------------------------------------------------


def random_timed_path(rng: np.random.Generator, n: int, allow_teleport: bool):
    """(n, 2) vertices and (n,) non-decreasing times with waits and zero-duration segments."""
    pts = [rng.uniform(0, 20, 2)]
    times = [rng.uniform(-3, 3)]
    kinds = ["move", "move", "wait", "zero_same"] + (["zero_move"] if allow_teleport else [])
    for _ in range(n - 1):
        kind = kinds[rng.integers(0, len(kinds))]
        if kind == "move":
            pts.append(pts[-1] + rng.uniform(-6, 6, 2))
            times.append(times[-1] + rng.uniform(0.05, 5.0))
        elif kind == "wait":  # same vertex, time passes
            pts.append(pts[-1].copy())
            times.append(times[-1] + rng.uniform(0.05, 5.0))
        elif kind == "zero_same":  # same vertex, no time
            pts.append(pts[-1].copy())
            times.append(times[-1])
        else:  # zero-duration move between distinct vertices
            pts.append(pts[-1] + rng.uniform(-3, 3, 2))
            times.append(times[-1])
    return np.array(pts), np.array(times)


def random_footprints(rng: np.random.Generator, path, times, n_obs: int, shape: str, seen_after: bool):
    lo, hi = path.min(axis=0) - 3, path.max(axis=0) + 3
    centers = rng.uniform(lo, hi, (n_obs, 2))
    base = rng.uniform(0.1, 2.0, n_obs)
    seg = np.diff(path, axis=0)
    dt = np.diff(times)
    with np.errstate(divide="ignore", invalid="ignore"):
        sp = np.where(dt > 0, np.hypot(*seg.T) / dt, 0.0)
    vmax = max(float(sp.max(initial=0.0)), 0.5)
    kind = rng.integers(0, 4, n_obs)
    speeds = np.select(
        [kind == 0, kind == 1, kind == 2],
        [0.0, rng.uniform(0, 0.5, n_obs), rng.uniform(0.5, 1.5, n_obs) * vmax],
        rng.uniform(1.0, 3.0, n_obs) * vmax,  # faster than the robot
    )
    offset = rng.uniform(-3, 3, n_obs) if seen_after else -rng.uniform(0, 3, n_obs)
    seen = times[0] + offset
    return Footprints(centers, seen, speeds, base, shape)


def dense_samples(path, times):
    """Time-ordered samples (positions, times) of the timed polyline, N_SAMPLES per segment.

    A zero-duration segment between distinct vertices is swept at its one time.
    """
    lam = np.linspace(0.0, 1.0, N_SAMPLES)
    ps, ts = [], []
    for k in range(len(path) - 1):
        ps.append(path[k] + lam[:, None] * (path[k + 1] - path[k]))
        ts.append(times[k] + lam * (times[k + 1] - times[k]))
    return np.vstack(ps), np.concatenate(ts)


def point_segment_distance(q, a, b):
    ab = b - a
    L2 = float(ab @ ab)
    s = 0.0 if L2 == 0 else float(np.clip((q - a) @ ab / L2, 0.0, 1.0))
    return float(np.hypot(*(q - (a + s * ab))))


def check_against_brute_force(path, times, fp):
    c = first_conflict(path, times, fp)
    sp, st_ = dense_samples(path, times)
    clr = fp.clearance(sp, st_)
    hit = np.flatnonzero(clr < -MUST_HIT)
    if hit.size:
        tb = st_[hit[0]]
        assert c is not None, f"brute force covered at t={tb}, point {sp[hit[0]]}, but first_conflict is None"
        assert c.time <= tb + TOL_T, (c.time, tb)
    if c is None:
        assert np.all(clr > -TOL_C), clr.min()
        return
    assert isinstance(c, Conflict)
    assert 0 <= c.segment < len(path) - 1
    assert 0 <= c.obstacle < len(fp)
    assert times[0] - TOL_T <= c.time <= times[-1] + TOL_T
    # The reported point is on the path at the reported time.
    k = c.segment
    a, b, ta, tb_ = path[k], path[k + 1], times[k], times[k + 1]
    assert ta - TOL_T <= c.time <= tb_ + TOL_T
    if tb_ > ta:
        expected = a + (b - a) * (c.time - ta) / (tb_ - ta)
        assert np.allclose(c.point, expected, atol=1e-6), (c.point, expected)
    else:
        assert point_segment_distance(c.point, a, b) <= 1e-6
    # The reported obstacle does cover the reported point at the reported time.
    assert single(fp, c.obstacle).clearance(c.point, c.time)[0] <= TOL_C, single(fp, c.obstacle).clearance(
        c.point, c.time
    )[0]
    # Nothing is covered strictly before.
    early = st_ < c.time - TOL_T
    assert np.all(clr[early] > -TOL_C), (st_[early][clr[early] <= -TOL_C][:3], c)


@settings(max_examples=400, deadline=None)
@given(
    seed=SEEDS,
    shape=SHAPE,
    n_vert=st.integers(2, 6),
    n_obs=st.integers(1, 6),
)
def test_first_conflict_matches_brute_force(seed, shape, n_vert, n_obs):
    """The full required property: seen_at before or after the path start,
    zero-duration segments (also between distinct vertices) and waits."""
    rng = np.random.default_rng(seed)
    path, times = random_timed_path(rng, n_vert, allow_teleport=True)
    fp = random_footprints(rng, path, times, n_obs, shape, seen_after=True)
    check_against_brute_force(path, times, fp)


@settings(max_examples=400, deadline=None)
@given(
    seed=SEEDS,
    shape=SHAPE,
    n_vert=st.integers(2, 6),
    n_obs=st.integers(1, 6),
)
def test_first_conflict_matches_brute_force_seen_before_start(seed, shape, n_vert, n_obs):
    """The same property restricted to sightings at or before the path start and
    no zero-duration moves between distinct vertices (waits and zero-duration
    stays are still generated). Separates the core algorithm from the two
    edge cases pinned by hand-written tests below."""
    rng = np.random.default_rng(seed)
    path, times = random_timed_path(rng, n_vert, allow_teleport=False)
    fp = random_footprints(rng, path, times, n_obs, shape, seen_after=False)
    check_against_brute_force(path, times, fp)


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n_obs=st.integers(1, 6))
def test_first_conflict_single_point_path(seed, shape, n_obs):
    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 10, (1, 2))
    t = np.array([rng.uniform(-2, 2)])
    fp = random_footprints(rng, np.vstack([p, p + 1]), np.array([t[0], t[0] + 1]), n_obs, shape, True)
    c = first_conflict(p, t, fp)
    covered = fp.covers(p, t)[0]
    assert (c is not None) == covered
    if c is not None:
        assert c.time == t[0]
        assert c.segment == 0
        assert np.array_equal(c.point, p[0])
        assert single(fp, c.obstacle).covers(p, t)[0]


# --------------------------------------------------------------------------
# 3. Hand-written cases.
# --------------------------------------------------------------------------


@pytest.mark.parametrize("shape", SHAPES)
def test_straight_at_static_obstacle_exact_time(shape):
    # Robot (0,0) -> (10,0) over t in [0, 10]; static obstacle at (6,0), base 1:
    # contact when x = 5, i.e. t = 5, for both shapes.
    fp = make_fp([[6.0, 0.0]], 0.0, 0.0, 1.0, shape)
    c = first_conflict([[0, 0], [10, 0]], [0, 10], fp)
    assert c is not None
    assert abs(c.time - 5.0) < 1e-12
    assert np.allclose(c.point, [5.0, 0.0], atol=1e-12)
    assert (c.segment, c.obstacle) == (0, 0)


def test_diagonal_approach_exact_time_per_shape():
    # Robot (0,0) -> (10,10) over [0,10]; static obstacle at (6,6), base 1.
    path, times = [[0, 0], [10, 10]], [0, 10]
    sq = first_conflict(path, times, make_fp([[6, 6]], 0.0, 0.0, 1.0, "square"))
    disc = first_conflict(path, times, make_fp([[6, 6]], 0.0, 0.0, 1.0, "disc"))
    assert abs(sq.time - 5.0) < 1e-12  # Chebyshev |6 - s| = 1
    assert abs(disc.time - (6.0 - 1.0 / np.sqrt(2.0))) < 1e-12  # sqrt(2) (6 - s) = 1


@pytest.mark.parametrize("shape", SHAPES)
def test_approaching_moving_obstacle_exact_time(shape):
    # Obstacle at (6,0) seen at t=0 with speed 0.5: |6 - s| <= 1 + 0.5 s  ->  s = 10/3.
    fp = make_fp([[6.0, 0.0]], 0.0, 0.5, 1.0, shape)
    c = first_conflict([[0, 0], [10, 0]], [0, 10], fp)
    assert c is not None
    assert abs(c.time - 10.0 / 3.0) < 1e-12
    assert np.allclose(c.point, [10.0 / 3.0, 0.0], atol=1e-12)


def test_conflict_on_later_segment_and_nearest_obstacle():
    # Segment 0 goes right (away from both), segment 1 goes up towards obstacle 1.
    path = [[0, 0], [4, 0], [4, 10]]
    times = [1.0, 5.0, 15.0]
    fp = make_fp([[-5, 0], [4, 8]], [0.0, 0.0], [0.0, 0.0], [1.0, 1.0], "disc")
    c = first_conflict(path, times, fp)
    assert c is not None
    assert (c.segment, c.obstacle) == (1, 1)
    assert abs(c.time - 12.0) < 1e-12  # y = 7 at t = 5 + 7
    assert np.allclose(c.point, [4.0, 7.0])


def test_conflict_during_wait():
    # The robot waits at (0,0) from t=0 to t=10; obstacle at (3,0) seen at t=0,
    # speed 0.5, base 1: covers (0,0) when 1 + 0.5 t = 3, t = 4.
    fp = make_fp([[3.0, 0.0]], 0.0, 0.5, 1.0, "disc")
    c = first_conflict([[0, 0], [0, 0], [5, 5]], [0, 10, 20], fp)
    assert c is not None
    assert c.segment == 0
    assert abs(c.time - 4.0) < 1e-12
    assert np.allclose(c.point, [0.0, 0.0])


@pytest.mark.parametrize("shape", SHAPES)
def test_obstacle_already_covering_start(shape):
    fp = make_fp([[1.0, 1.0], [20, 20]], [0.0, 0.0], [0.3, 0.0], [1.0, 1.0], shape)
    times = [2.5, 4.0, 9.0]
    c = first_conflict([[1.2, 0.9], [5, 5], [9, 1]], times, fp)
    assert c is not None
    assert c.time == times[0]
    assert (c.segment, c.obstacle) == (0, 0)
    assert np.allclose(c.point, [1.2, 0.9])


def test_empty_footprints():
    fp = Footprints(np.zeros((0, 2)), [], [], [], "disc")
    assert len(fp) == 0
    assert first_conflict([[0, 0], [5, 5]], [0, 1], fp) is None
    assert np.all(np.isinf(fp.clearance([[0, 0], [1, 1]], 0.0)))
    assert not np.any(fp.covers([[0, 0], [1, 1]], 0.0))


@pytest.mark.parametrize("shape", SHAPES)
def test_passing_just_outside(shape):
    path, times = [[0, 0], [10, 0]], [0, 10]
    outside = make_fp([[5.0, 1.0 + 1e-6]], 0.0, 0.0, 1.0, shape)
    inside = make_fp([[5.0, 1.0 - 1e-6]], 0.0, 0.0, 1.0, shape)
    assert first_conflict(path, times, outside) is None
    c = first_conflict(path, times, inside)
    # Disc: (x - 5)^2 + (1 - 1e-6)^2 = 1; square: |x - 5| = 1.
    expected = 5.0 - np.sqrt(1.0 - (1.0 - 1e-6) ** 2) if shape == "disc" else 4.0
    assert c is not None and abs(c.time - expected) < 1e-9


def test_passing_just_outside_a_growing_footprint():
    # Obstacle at (5, 3) seen at t=0, speed 0.2, base 1; the robot is at (t, 0).
    # Distance sqrt((t-5)^2 + 9) >= 3 >= R(t) = 1 + 0.2 t on [0, 10], with the
    # closest call at t=5 (distance 3, R = 2).
    fp = make_fp([[5.0, 3.0]], 0.0, 0.2, 1.0, "disc")
    assert first_conflict([[0, 0], [10, 0]], [0, 10], fp) is None
    # Waiting at the end long enough is a conflict: R reaches |(10,0)-(5,3)|.
    c = first_conflict([[0, 0], [10, 0], [10, 0]], [0, 10, 40], fp)
    assert c is not None and c.segment == 1
    assert abs(c.time - (np.hypot(5, 3) - 1.0) / 0.2) < 1e-9


def test_zero_duration_final_segment_checks_last_vertex():
    """The last vertex is reached at arrival_times[-1]; if it is covered there,
    that is a conflict, whatever the previous segment's duration."""
    fp = make_fp([[5.0, 0.0]], 0.0, 0.0, 0.5, "disc")
    path, times = [[0.0, 0.0], [5.0, 0.0]], [0.0, 0.0]
    assert fp.covers([[5.0, 0.0]], 0.0)[0]
    c = first_conflict(path, times, fp)
    assert c is not None, "final vertex (5, 0) is covered at t=0 but first_conflict returned None"
    assert c.time == 0.0


def test_sighting_after_path_start_no_false_conflict():
    """Footprint semantics (covers/radii): R(t) = base for t <= seen_at. A robot
    waiting at (0,0) during [0, 4] next to an obstacle seen at t=5 at (0,3)
    (base 0.5, speed 1) is never covered, so there is no conflict."""
    fp = make_fp([[0.0, 3.0]], 5.0, 1.0, 0.5, "disc")
    path, times = [[0.0, 0.0], [0.0, 0.0]], [0.0, 4.0]
    assert not np.any(fp.covers(np.zeros((50, 2)), np.linspace(0, 4, 50)))
    c = first_conflict(path, times, fp)
    assert c is None, f"reported {c} where clearance is {fp.clearance(c.point, c.time)[0]}"


@pytest.mark.parametrize("eps", [2e-12, 1e-11, 1e-10])
def test_robot_speed_nearly_equal_to_obstacle_speed(eps):
    """Head-on approach with the robot's speed a hair above the obstacle's.

    Obstacle at (10,0), speed 1, base 1; robot along +x at u = sqrt(1 + eps):
    contact at s* = 9 / (u + 1) (about 4.5). The quadratic's leading coefficient
    is |u|^2 - v^2 = eps, just above the linear-case threshold.
    """
    u = np.sqrt(1.0 + eps)
    fp = make_fp([[10.0, 0.0]], 0.0, 1.0, 1.0, "disc")
    c = first_conflict([[0.0, 0.0], [20.0 * u, 0.0]], [0.0, 20.0], fp)
    s_true = 9.0 / (u + 1.0)
    assert c is not None
    assert abs(c.time - s_true) <= 1e-7, (c.time, s_true)
    assert abs(fp.clearance(c.point, c.time)[0]) <= 1e-6


def test_first_conflict_input_validation():
    fp = make_fp([[0, 0]], 0.0, 0.0, 1.0)
    with pytest.raises(ValueError):
        first_conflict([[0, 0], [1, 1]], [0.0], fp)
    with pytest.raises(ValueError):
        first_conflict(np.zeros((0, 2)), [], fp)
    with pytest.raises(ValueError):
        first_conflict([[0, 0], [1, 1]], [1.0, 0.5], fp)


# --------------------------------------------------------------------------
# 5. Footprints validation and reset.
# --------------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["circle", "Disc", "SQUARE", "", "box"])
def test_bad_shape_raises(bad):
    with pytest.raises(ValueError):
        make_fp([[0, 0]], 0.0, 1.0, 1.0, bad)


def test_good_shapes_and_broadcasting():
    for shape in ("disc", "square"):
        fp = Footprints(np.zeros((3, 2)), 1.5, 2.0, 0.5, shape)
        assert fp.shape == shape and len(fp) == 3
        assert fp.seen_at.shape == fp.speeds.shape == fp.base_radius.shape == (3,)
        assert np.allclose(fp.radii(3.5), 0.5 + 2.0 * 2.0)
        assert np.allclose(fp.radii(0.0), 0.5)


def test_negative_speed_or_radius_raises():
    with pytest.raises(ValueError):
        make_fp([[0, 0]], 0.0, -0.1, 1.0)
    with pytest.raises(ValueError):
        make_fp([[0, 0]], 0.0, 0.1, -1.0)


@settings(max_examples=60, deadline=None)
@given(seed=SEEDS, shape=SHAPE, n=st.integers(1, 8))
def test_reset_changes_only_given_obstacles(seed, shape, n):
    rng = np.random.default_rng(seed)
    fp = Footprints(
        rng.uniform(-10, 10, (n, 2)), rng.uniform(-5, 5, n), rng.uniform(0, 2, n), rng.uniform(0.1, 2, n), shape
    )
    before = (fp.centers.copy(), fp.seen_at.copy(), fp.speeds.copy(), fp.base_radius.copy())
    ids = np.flatnonzero(rng.random(n) < 0.5)
    pos = rng.uniform(-10, 10, (len(ids), 2))
    t = float(rng.uniform(5, 10))
    new = fp.reset(ids, pos, t)
    assert new is not fp
    assert isinstance(new, Footprints) and len(new) == n and new.shape == shape
    other = np.setdiff1d(np.arange(n), ids)
    assert np.array_equal(new.centers[ids], pos)
    assert np.all(new.seen_at[ids] == t)
    assert np.array_equal(new.centers[other], before[0][other])
    assert np.array_equal(new.seen_at[other], before[1][other])
    assert np.array_equal(new.speeds, before[2])
    assert np.array_equal(new.base_radius, before[3])
    # The original is untouched.
    assert np.array_equal(fp.centers, before[0])
    assert np.array_equal(fp.seen_at, before[1])
    # A reset obstacle's footprint is back to base_radius at t.
    if len(ids):
        assert np.allclose(new.radii(t)[ids], fp.base_radius[ids])
        assert np.all(new.covers(pos, t))
