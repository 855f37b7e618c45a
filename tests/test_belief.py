"""The belief (``ompl_checkreset.policies.belief``): its invariants on small random worlds, by hypothesis.

What is checked against what:

1. Containment: after the survey and after checks from random places while
   the world steps, every seen obstacle's collision envelope (the disc of
   ``r_o + r_r`` about its true centre) lies inside its footprint in
   ``known`` at the current time; with a limited sensor every never-seen
   obstacle is inside ``unseen`` (the arrival time of every point touching
   it is not later than now) and every lost one inside ``cleared_last``.
2. A shared check (``receive``) never widens what is known: footprint radii
   only shrink (now and later), arrival times of the unseen region never
   decrease, and the receiving robot's own fresh sightings stay fresh.
3. ``last_seen``: ``nan`` exactly for the never-seen obstacles, else the time
   of the latest observation that saw them; the same read-only object until
   the next observation.
4. ``path_conflict`` against brute force: never later than the first sampled
   instant at which a fresh footprint covers the path, nor than the first true
   contact with any obstacle (the world stepped on a copy); with an unlimited
   sensor the reported instant is a real cover (exact, not merely early).
   Some paths are aimed at a never-seen or a lost obstacle (after checks that
   saw every obstacle once), where only the unseen region or the lost
   obstacles' scan can report the conflict in time.

Worlds: 20 to 40 cells square, no walls, 3 to 15 obstacles (random walk or
bounce), disc or square footprints, a sensor range finite or infinite.
Randomness only through ``np.random.default_rng(seed)`` with ``seed`` drawn
by hypothesis.
"""

from __future__ import annotations

import copy
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.path import position_at, time_parameterize
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Sensor
from ompl_checkreset.world import World

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
K = 2  # sub-cells per cell, as CheckResetConfig's default
TOL = 1e-9


@st.composite
def worlds(draw, limited: bool | None = None):
    """A scenario on an open square map; ``limited``: force a finite (True) or infinite (False) range."""
    size = draw(st.integers(min_value=20, max_value=40))
    finite = draw(st.booleans()) if limited is None else limited
    return Scenario(
        width=size, height=size, start=(1.5, 1.5), goal=(size - 1.5, size - 1.5),
        obstacle_count=draw(st.integers(min_value=3, max_value=15)),
        obstacle_speed=draw(st.sampled_from([0.3, 0.5, 0.9])),
        obstacle_motion=draw(st.sampled_from(["random-walk", "bounce"])),
        footprint=draw(st.sampled_from(["disc", "square"])),
        sensor_range=draw(st.sampled_from([4.0, 7.0, 12.0])) if finite else math.inf,
        spawn_clearance=1.0, max_steps=500,
    )


def setup(sc: Scenario, seed: int, robots: int = 1):
    """World, one sensor per robot, random positions and one belief per robot, surveyed at t = 0."""
    rng = np.random.default_rng(seed)
    world = World(sc, np.random.default_rng(rng.integers(2**32)))
    sensors = [Sensor(world, sc.sensor_range, blocked=sc.blocked) for _ in range(robots)]
    r = sc.robot_radius
    pos = [rng.uniform(r, sc.width - r, 2) for _ in range(robots)]
    beliefs = [Belief(sc, K) for _ in range(robots)]
    obs = [b.survey(s, p) for b, s, p in zip(beliefs, sensors, pos, strict=True)]
    return rng, world, sensors, pos, beliefs, obs


def random_point(rng, sc):
    r = sc.robot_radius
    return rng.uniform(r, sc.width - r, 2)


def ids_of(belief: Belief, rows) -> np.ndarray:
    """The obstacle ids of footprint rows (``rows`` a Footprints drawn from ``belief``), matched in ``known``."""
    known = belief.known
    seen = belief.seen_ids
    out = []
    for c, s in zip(rows.centers, rows.seen_at, strict=True):
        j = np.flatnonzero(np.all(known.centers == c, axis=1) & (known.seen_at == s))
        assert len(j) >= 1
        out.append(seen[j[0]])
    return np.sort(np.asarray(out, dtype=int))


def envelope_points(center: np.ndarray, radius: float, sc: Scenario) -> np.ndarray:
    """The centre and 16 points just inside the circle of ``radius`` about it (robot centres touching it),
    kept inside the map."""
    a = np.arange(16) * (2 * np.pi / 16)
    ring = center + 0.999 * radius * np.column_stack([np.cos(a), np.sin(a)])
    pts = np.vstack([center, ring])
    inside = (pts[:, 0] >= 0) & (pts[:, 0] <= sc.width) & (pts[:, 1] >= 0) & (pts[:, 1] <= sc.height)
    return pts[inside]


def assert_contains_truth(belief: Belief, world: World, sc: Scenario, last_obs_ids=None) -> None:
    """Invariant 1 at the world's current time."""
    t = world.time
    truth = world.positions
    seen = belief.seen_ids
    known = belief.known
    assert len(known) == len(seen)
    base = world.radii + sc.robot_radius
    # Seen: the whole envelope inside the footprint, i.e. distance (shape metric) + base <= radius.
    d = known.distance(truth[seen])[np.arange(len(seen)), np.arange(len(seen))]
    r = known.radii(t)
    assert np.all(d + base[seen] <= r + TOL), (t, (d + base[seen] - r).max())
    # The same through clearance: every robot centre touching the obstacle is covered.
    for j, i in enumerate(seen):
        pts = envelope_points(truth[i], base[i], sc)
        assert np.all(known.take([j]).clearance(pts, t) <= TOL)
        assert np.all(belief.clearance(pts, t) <= TOL)
    never = np.setdiff1d(np.arange(len(truth)), seen)
    if belief.unseen is None:
        assert len(never) == 0  # an unlimited sensor sees everything at the survey
        return
    u = belief.unseen
    assert u.count == len(never)
    assert u.active == bool(len(never))
    for i in never:
        pts = envelope_points(truth[i], base[i], sc)
        assert np.all(u.arrival_at(pts) <= t + TOL), (i, t, u.arrival_at(pts).max())
        assert np.all(u.covers(pts, np.full(len(pts), t)))
    if last_obs_ids is not None:
        lost = np.setdiff1d(seen, last_obs_ids)
        if len(lost):
            assert belief.lost is not None and len(belief.lost) == len(lost)
            np.testing.assert_array_equal(ids_of(belief, belief.lost), lost)
            for i in lost:  # outside what the latest check cleared
                pts = envelope_points(truth[i], base[i], sc)
                assert np.all(belief.cleared_last.arrival_at(pts) <= t + TOL)
        else:
            assert belief.lost is None


# -- 1. containment ---------------------------------------------------------------


def sweep(belief: Belief, sensor: Sensor, world: World):
    """Checks at each never-seen obstacle in turn until every one has been seen; the last position and ids.

    With a limited sensor the region of never-seen obstacles is then empty and the obstacles the last of
    these checks missed are lost: the case in which the scans rely on ``lost`` and ``cleared_last`` alone.
    """
    robot, ids = None, None
    while len(belief.seen_ids) < len(world.positions):
        i = np.setdiff1d(np.arange(len(world.positions)), belief.seen_ids)[0]
        robot = world.positions[i].copy()
        ids = belief.check(sensor, robot).ids
    return robot, ids


# How often the robot checks while the world steps (0: never after the survey, so obstacles wander into
# what the survey cleared long ago, the case in which the unseen region's speed bound is tight).
CHECK_RATES = st.sampled_from([0.0, 0.1, 0.3, 1.0])


@settings(max_examples=60, deadline=None)
@given(sc=worlds(), seed=SEEDS, steps=st.integers(min_value=1, max_value=30), rate=CHECK_RATES,
       swept=st.booleans())
def test_footprints_and_the_unseen_region_contain_the_true_obstacles(sc, seed, steps, rate, swept):
    rng, world, sensors, pos, (belief,), (obs,) = setup(sc, seed)
    assert_contains_truth(belief, world, sc, obs.ids)
    last_ids = obs.ids
    robot = pos[0]
    if swept and belief.unseen is not None and belief.unseen.active:
        robot, last_ids = sweep(belief, sensors[0], world)
        assert not belief.unseen.active and belief.unseen.count == 0
        assert_contains_truth(belief, world, sc, last_ids)
    for _ in range(steps):
        world.step()
        if rng.random() < rate:
            robot = random_point(rng, sc)
            last_ids = belief.check(sensors[0], robot).ids
        assert_contains_truth(belief, world, sc, last_ids)
    # A last check right now resets the footprints of what it saw to their true size.
    o = belief.check(sensors[0], robot)
    if len(o.ids):
        j = np.searchsorted(belief.seen_ids, o.ids)
        np.testing.assert_array_equal(belief.known.centers[j], world.positions[o.ids])
        np.testing.assert_allclose(belief.known.radii(world.time)[j], world.radii[o.ids] + sc.robot_radius)
    assert_contains_truth(belief, world, sc, o.ids)


def test_an_unlimited_survey_sees_every_obstacle_and_fresh_is_known():
    sc = Scenario(width=20, height=20, start=(1.5, 1.5), goal=(18.5, 18.5), obstacle_count=6, spawn_clearance=1.0)
    _, world, _, _, (belief,), (obs,) = setup(sc, 1)
    np.testing.assert_array_equal(belief.seen_ids, np.arange(6))
    assert belief.unseen is None and belief.lost is None and belief.fresh is belief.known
    np.testing.assert_array_equal(belief.known.centers, world.positions)


# -- 2. a shared check never widens what is known -----------------------------------------


@settings(max_examples=40, deadline=None)
@given(sc=worlds(), seed=SEEDS, before=st.integers(min_value=0, max_value=10),
       own_check=st.booleans())
def test_a_shared_check_never_widens_what_is_known(sc, seed, before, own_check):
    rng, world, (sa, sb), (pa, pb), (a, b), (_, ob) = setup(sc, seed, robots=2)
    b_own = ob.ids
    for _ in range(before):
        world.step()
    if own_check:  # b's own check just before a's, at the same instant
        b_own = b.check(sb, pb).ids
    obs = a.check(sa, pa)
    t = world.time
    n = sc.obstacle_count
    later = (t, t + 3.0, t + 20.0)

    def radii(belief: Belief, when: float) -> np.ndarray:
        out = np.full(n, np.inf)  # never seen: unbounded
        out[belief.seen_ids] = belief.known.radii(when)
        return out

    r_before = [radii(b, w) for w in later]
    fresh_before = ids_of(b, b.fresh)
    arrival_before = None if b.unseen is None else b.unseen.arrival.copy()
    seen_before = b.seen_ids.copy()
    changed = b.receive(obs, pa, sb)
    assert changed == bool(len(obs.ids))
    for w, rb in zip(later, r_before, strict=True):
        assert np.all(radii(b, w) <= rb + TOL)
    # What a saw, b now knows as a saw it.
    if len(obs.ids):
        j = np.searchsorted(b.seen_ids, obs.ids)
        np.testing.assert_array_equal(b.known.centers[j], obs.positions)
        np.testing.assert_array_equal(b.known.seen_at[j], np.full(len(obs.ids), t))
    assert set(seen_before) <= set(b.seen_ids)
    assert set(fresh_before) <= set(ids_of(b, b.fresh))
    assert set(b_own) <= set(ids_of(b, b.fresh))
    if arrival_before is not None:
        assert np.all(b.unseen.arrival >= arrival_before)
        assert b.unseen.count == n - len(b.seen_ids)
    # Still sound: b's belief contains the truth (its lost set is what its own check and a's both missed).
    assert_contains_truth(b, world, sc)
    if b.lost is not None:
        lost = ids_of(b, b.lost)
        assert not set(lost) & set(obs.ids) and not set(lost) & set(b_own)


def test_receiving_an_empty_check_changes_nothing():
    sc = Scenario(width=30, height=30, start=(1.5, 1.5), goal=(28.5, 28.5), obstacle_count=5, sensor_range=4.0,
                  spawn_clearance=1.0)
    _, world, (sa, sb), _, (a, b), _ = setup(sc, 0, robots=2)
    last = b.last_seen
    corner = np.array([0.5, 29.5])
    obs = sa.check(corner)
    obs = type(obs)(obs.time, obs.ids[:0], obs.positions[:0])
    arrival = b.unseen.arrival.copy()
    assert b.receive(obs, corner, sb) is False
    assert b.last_seen is last
    np.testing.assert_array_equal(b.unseen.arrival, arrival)


# -- 3. last_seen --------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(sc=worlds(), seed=SEEDS, steps=st.integers(min_value=1, max_value=20))
def test_last_seen_is_nan_exactly_for_never_seen_and_the_same_object_between_observations(sc, seed, steps):
    rng, world, (sa, sb), (pa, pb), (a, b), (oa, _) = setup(sc, seed, robots=2)
    expect = np.full(sc.obstacle_count, np.nan)
    expect[oa.ids] = 0.0
    prev = a.last_seen
    for _ in range(steps):
        np.testing.assert_array_equal(np.isnan(prev), ~np.isin(np.arange(sc.obstacle_count), a.seen_ids))
        np.testing.assert_array_equal(prev, expect)  # nan where nan (assert_array_equal treats nan == nan)
        assert not prev.flags.writeable
        world.step()
        assert a.last_seen is prev  # no observation: the same object
        u = rng.random()
        if u < 0.3:
            o = a.check(sa, random_point(rng, sc))
        elif u < 0.5:
            q = random_point(rng, sc)
            o = sb.check(q)
            if not a.receive(o, q, sa):
                assert a.last_seen is prev
                continue
        else:
            continue
        expect[o.ids] = world.time
        cur = a.last_seen
        assert cur is not prev  # an observation: a new object (the simulation caches on identity)
        assert a.last_seen is cur
        prev = cur
    np.testing.assert_array_equal(a.last_seen, expect)


def test_last_seen_is_none_before_the_survey():
    sc = Scenario(width=20, height=20, start=(1.5, 1.5), goal=(18.5, 18.5), obstacle_count=3)
    b = Belief(sc, K)
    assert b.last_seen is None and not b.ready


# -- 4. path_conflict against brute force ---------------------------------------------------


SAMPLE_DT = 0.01  # brute-force sampling of timed paths, time units


def true_positions(world: World, until: float) -> np.ndarray:
    """(S + 1, N, 2) true obstacle centres at the step boundaries from now to ``until`` (a copy is stepped)."""
    w = copy.deepcopy(world)
    out = [w.positions.copy()]
    while w.time < until + w.scenario.dt:
        out.append(w.step().copy())
    return np.asarray(out)


STEPS = st.integers(min_value=0, max_value=15)
VERTICES = st.integers(min_value=2, max_value=4)
PATH_SPEEDS = st.sampled_from([1.0, 0.5])


@settings(max_examples=50, deadline=None)
@given(sc=worlds(), seed=SEEDS, steps=STEPS, vertices=VERTICES, speed=PATH_SPEEDS,
       aim=st.sampled_from(["anywhere", "never seen", "lost"]), rate=CHECK_RATES, swept=st.booleans())
def test_path_conflict_is_never_later_than_brute_force(sc, seed, steps, vertices, speed, aim, rate, swept):
    check_path_conflict(sc, seed, steps, vertices, speed, aim, rate, swept)


@settings(max_examples=25, deadline=None)
@given(sc=worlds(limited=True), seed=SEEDS, steps=STEPS, vertices=VERTICES, speed=PATH_SPEEDS, rate=CHECK_RATES)
def test_path_conflict_meets_never_seen_obstacles_in_time(sc, seed, steps, vertices, speed, rate):
    check_path_conflict(sc, seed, steps, vertices, speed, "never seen", rate, False)


@settings(max_examples=25, deadline=None)
@given(sc=worlds(limited=True), seed=SEEDS, steps=STEPS, vertices=VERTICES, speed=PATH_SPEEDS, rate=CHECK_RATES)
def test_path_conflict_meets_lost_obstacles_in_time(sc, seed, steps, vertices, speed, rate):
    # Every obstacle seen (no unseen region left), some missed by the latest check: lost ones decide.
    check_path_conflict(sc, seed, steps, vertices, speed, "lost", rate, True)


def check_path_conflict(sc, seed, steps, vertices, speed, aim, rate, swept):
    """The brute-force comparison of test 4 for one world, history and path."""
    rng, world, (sensor,), (robot,), (belief,), (obs,) = setup(sc, seed)
    last_ids = obs.ids
    if swept and belief.unseen is not None and belief.unseen.active:
        robot, last_ids = sweep(belief, sensor, world)
    for _ in range(steps):
        world.step()
        if rng.random() < rate:
            robot = random_point(rng, sc)
            last_ids = belief.check(sensor, robot).ids
    t0 = world.time
    path = np.vstack([robot] + [random_point(rng, sc) for _ in range(vertices - 1)])
    # Aimed: the path starts 3 cells from an obstacle the robot never saw, or lost (seen, missed since),
    # and heads for it, so that it meets it before any fresh footprint (the unseen and lost parts of the scan).
    targets = {"anywhere": [], "never seen": np.setdiff1d(np.arange(sc.obstacle_count), belief.seen_ids),
               "lost": np.setdiff1d(belief.seen_ids, last_ids)}[aim]
    if len(targets):
        q = world.positions[rng.choice(targets)]
        a = rng.uniform(0, 2 * np.pi)
        r = sc.robot_radius
        path[0] = np.clip(q + 3.0 * np.array([np.cos(a), np.sin(a)]), r, [sc.width - r, sc.height - r])
        path[1] = q
    knots, times = time_parameterize(path, speed, sc.dt, t0)
    t_star = belief.path_conflict(knots, times)
    assert t_star >= t0 - TOL
    ts = np.arange(t0, times[-1] + 0.5 * SAMPLE_DT, SAMPLE_DT)
    xs = np.column_stack([np.interp(ts, times, knots[:, 0]), np.interp(ts, times, knots[:, 1])])
    # Fresh footprints, sampled (what path_conflict scans exactly).
    covered = belief.fresh.covers(xs, ts)
    if covered.any():
        assert t_star <= ts[np.argmax(covered)] + TOL, (t_star, ts[np.argmax(covered)])
    # The truth: the first sampled contact with any obstacle (seen, lost or never seen).
    truth = true_positions(world, times[-1])
    k = np.minimum(np.floor((ts - t0) / sc.dt + 1e-9).astype(int), len(truth) - 2)
    f = ((ts - t0) / sc.dt - k)[:, None, None]
    p = truth[k] + f * (truth[k + 1] - truth[k])  # (S, N, 2): straight within a step
    gap = np.hypot(*(p - xs[:, None, :]).transpose(2, 0, 1)) - (world.radii + sc.robot_radius)
    contact = (gap < 0).any(axis=1)
    if contact.any():
        assert t_star <= ts[np.argmax(contact)] + TOL, (t_star, ts[np.argmax(contact)])
    if belief.unseen is None and belief.lost is None and np.isfinite(t_star):
        # Exact: the reported instant is a real cover of the path by a fresh footprint.
        x = position_at(knots, times, t_star)
        assert belief.fresh.clearance(x[None, :], t_star)[0] <= 1e-6
        # and nothing earlier was covered (up to the sampling).
        assert not covered[ts < t_star - 1e-6].any()
    if not np.isfinite(t_star):
        assert not covered.any() and not contact.any()


@settings(max_examples=30, deadline=None)
@given(sc=worlds(), seed=SEEDS, steps=st.integers(min_value=0, max_value=10))
def test_conflict_of_adds_the_hold_and_segments_clear_agrees_with_path_conflict(sc, seed, steps):
    rng, world, (sensor,), (robot,), (belief,), _ = setup(sc, seed)
    for _ in range(steps):
        world.step()
    t0 = world.time
    knots, times = time_parameterize(np.vstack([robot, random_point(rng, sc)]), 1.0, sc.dt, t0)
    moving = belief.conflict_of(knots, times, partial=True)
    held = belief.conflict_of(knots, times, partial=False)
    assert moving == belief.path_conflict(knots, times)
    assert held <= moving  # the open-ended hold only adds conflicts
    if belief.known is not None and len(belief.known) and belief.unseen is None:
        assert np.isfinite(held)  # footprints grow without bound: a hold forever meets one
    # One step of the path as a segment: clear exactly when the first conflict is after it.
    end = position_at(knots, times, t0 + sc.dt)
    clear = belief.segments_clear(robot[None, :], end[None, :], t0, t0 + sc.dt)[0]
    first = belief.path_conflict(np.vstack([robot, end]), np.array([t0, t0 + sc.dt]))
    assert clear == (not np.isfinite(first))
