"""Property tests for :mod:`validity.unseen` and the negative information of checks.

What is checked against what:

1. The region against a ground truth: a disc obstacle moving at most ``v``
   per time unit on a small map (walls optional, never overlapping them),
   missed by checks (the range and line-of-sight rules of ``Sensor``) that
   are folded in as ``CheckAndReset._fold_in`` does. Every robot point in
   real contact with it later is covered; every timed path and every segment
   that really meets it is flagged no later than the contact; an obstacle
   seen once and then missed is inside its footprint *and* the latest check's
   region (``first_conflict_unless_cleared``). A dedicated scenario hides the
   obstacle behind a wall and lets it race around the wall's end, where the
   bound around walls (not the Euclidean one) decides.
2. The motion queries against the region's own arrival function ``A``
   (module docstring of ``validity.unseen``), computed exactly by brute force
   for regions without walls (Euclidean): the raster never exceeds it, and no
   fine sample of a timed path or segment with ``t >= A(x)`` precedes the
   reported conflict (any query resolution). Waits and holds are tested
   against ``covers`` itself (a robot standing still is safe exactly until its
   sub-cell's arrival). Moving pieces are *not* tested against ``covers``:
   the raster is a per-sub-cell lower bound, not Lipschitz across sub-cell
   borders, and a motion may legitimately be clear where the raster alone
   would flag one of its samples (``A`` is what the queries are sound for).
3. The same for ``first_conflict_unless_cleared`` with footprints.
4. ``cleared_subcells`` against the range rule, ``cells_in_sight`` and a
   ``Sensor`` check.
5. The empty and the everywhere regions.

Conventions: continuous ``(x, y)`` in cell units, rasters ``[row = y * k,
col = x * k]``. Randomness only through ``np.random.default_rng(seed)`` with
``seed`` drawn by hypothesis.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.geometry import discs_hit_static, segments_hit_static
from ompl_checkreset.sensor import Sensor, cell_of, cells_in_sight, cleared_subcells
from validity.footprints import Footprints
from validity.unseen import UnseenRegion, first_conflict_unless_cleared, segments_clear_unless_cleared

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
K = st.sampled_from([1, 2])
SPEEDS = st.sampled_from([0.0, 0.3, 1.0, 1.6])
# "range": finite range, no occlusion; "los": line of sight through walls (finite or infinite range).
SENSING = st.sampled_from(["range", "los", "los_inf"])
MAPS = st.sampled_from(["open", "scatter", "walls"])

SIZE = 20  # map side, cells
SIM_DT = 0.05  # ground-truth step, time units
T_END = 8.0  # ground-truth horizon
SAMPLE_DT = 0.01  # fine sampling of timed paths, time units
TOL_T = 1e-9  # time tolerance of "no later than"
_MIN_SPEED = 1e-6  # validity.unseen treats a speed bound of 0 as this


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------


def random_map(rng: np.random.Generator, kind: str, size: int = SIZE) -> np.ndarray:
    m = np.zeros((size, size), dtype=bool)
    if kind == "scatter":
        m |= rng.random((size, size)) < rng.uniform(0.05, 0.2)
    elif kind == "walls":
        for _ in range(int(rng.integers(2, 5))):
            if rng.random() < 0.5:
                r, c0 = int(rng.integers(1, size - 1)), int(rng.integers(0, size - 4))
                m[r, c0:c0 + int(rng.integers(3, size))] = True
            else:
                c, r0 = int(rng.integers(1, size - 1)), int(rng.integers(0, size - 4))
                m[r0:r0 + int(rng.integers(3, size)), c] = True
        # A few doors.
        for _ in range(3):
            m[int(rng.integers(0, size)), int(rng.integers(0, size))] = False
    return m


def free_point(rng: np.random.Generator, blocked: np.ndarray, radius: float, tries: int = 400) -> np.ndarray | None:
    """A point whose disc of ``radius`` collides with neither a blocked cell nor the border."""
    h, w = blocked.shape
    for _ in range(tries):
        p = np.array([rng.uniform(radius, w - radius), rng.uniform(radius, h - radius)])
        if not discs_hit_static(p, radius, blocked)[0]:
            return p
    return None


def sees(robot: np.ndarray, centre: np.ndarray, sensor_range: float, line_of_sight: bool,
         blocked: np.ndarray) -> bool:
    """Whether a check at ``robot`` sees an obstacle centred at ``centre`` (the rule of ``Sensor._observe``)."""
    if math.hypot(*(centre - robot)) > sensor_range:
        return False
    if line_of_sight:
        return bool(cells_in_sight(robot, cell_of(centre, blocked.shape), blocked)[0])
    return True


def sensor_for(centres: np.ndarray, sensor_range: float, line_of_sight: bool, blocked: np.ndarray) -> Sensor:
    """A real ``Sensor`` on a stand-in world holding obstacles at ``centres``."""
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    world = SimpleNamespace(positions=c, time=0.0, speeds=np.zeros(len(c)), radii=np.zeros(len(c)))
    return Sensor(world, sensor_range, line_of_sight=line_of_sight, blocked=blocked)


def check_window(robot, sensor_range, blocked, k, line_of_sight, r):
    """``(origin, cleared, passable)`` of a check, built as ``CheckAndReset._fold_in`` does."""
    origin, cleared = cleared_subcells(robot, sensor_range, blocked, k, line_of_sight=line_of_sight,
                                       walls_clear=r > 0)
    passable = None
    if blocked.any() and r > 0:
        rows = np.arange(origin[0], origin[0] + cleared.shape[0]) // k
        cols = np.arange(origin[1], origin[1] + cleared.shape[1]) // k
        passable = ~blocked[np.ix_(rows, cols)]
    return origin, cleared, passable


def simulate(rng, blocked, r, v, sensor_range, line_of_sight, n_checks):
    """Ground truth and checks: ``(times, positions, checks)``, ``checks`` a list of ``(step, robot, seen)``.

    The obstacle (a disc of radius ``r``) moves in straight steps of at most
    ``v * SIM_DT`` that never collide with the map. Between checks it
    mostly runs at full speed towards where the robot last checked (into
    the cleared space, the worst case for the arrival bound), otherwise
    wanders. Some checks are made from just out of range of it.
    """
    n = int(round(T_END / SIM_DT))
    times = np.arange(n + 1) * SIM_DT
    pos = np.empty((n + 1, 2))
    p = free_point(rng, blocked, r)
    assert p is not None
    check_steps = set(rng.choice(np.arange(0, n), size=n_checks, replace=False).tolist())
    chase = rng.random() < 0.7
    heading = rng.uniform(0, 2 * np.pi)
    target = None
    checks = []
    for j in range(n + 1):
        pos[j] = p
        if j in check_steps:
            robot = None
            if math.isfinite(sensor_range) and rng.random() < 0.5:
                # Just out of range (an ambush): the check clears space right next to the obstacle.
                ang = rng.uniform(0, 2 * np.pi)
                cand = p + (sensor_range + rng.uniform(1e-6, 0.6)) * np.array([np.cos(ang), np.sin(ang)])
                if 0 < cand[0] < blocked.shape[1] and 0 < cand[1] < blocked.shape[0] and not \
                        discs_hit_static(cand, 0.0, blocked)[0]:
                    robot = cand
            if robot is None:
                robot = free_point(rng, blocked, 0.0)
            checks.append((j, robot, sees(robot, p, sensor_range, line_of_sight, blocked)))
            target = robot
        if j == n or v == 0:
            continue
        step = v * SIM_DT
        if chase and target is not None:
            d = target - p
            dist = math.hypot(*d)
            direction = d / dist if dist > 1e-12 else np.zeros(2)
            step = min(step, dist)
        else:
            heading += rng.normal(0, 0.6)
            direction = np.array([np.cos(heading), np.sin(heading)])
        moved = False
        for attempt in range(12):
            q = p + step * direction
            if not segments_hit_static(p, q, r, blocked)[0]:
                p, moved = q, True
                break
            ang = rng.uniform(0, 2 * np.pi)
            direction = np.array([np.cos(ang), np.sin(ang)])
            step = v * SIM_DT * (1.0 if attempt < 8 else 0.3)
            heading = ang
        if not moved:
            assert not discs_hit_static(p, r, blocked)[0]
    # The generator keeps its promises: speed bound, clear of the map.
    assert np.all(np.hypot(*np.diff(pos, axis=0).T) <= v * SIM_DT * (1 + 1e-9) + 1e-12)
    assert not discs_hit_static(pos, r, blocked).any()
    return times, pos, checks


def contact_points(rng, centres: np.ndarray, rb: float, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``m`` robot points in contact (within ``rb``) with each of ``centres``; returns (points, owner index)."""
    n = len(centres)
    ang = rng.uniform(0, 2 * np.pi, (n, m))
    rho = np.concatenate([np.sqrt(rng.uniform(0, 1, (n, m // 2))), np.full((n, m - m // 2), 1 - 1e-9)], axis=1)
    rho[:, 0] = 0.0  # the centre itself
    pts = centres[:, None, :] + rb * rho[..., None] * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    return pts.reshape(-1, 2), np.repeat(np.arange(n), m)


def obstacle_at(times: np.ndarray, pos: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t, times, pos[:, 0]), np.interp(t, times, pos[:, 1])])


def sample_path(knots: np.ndarray, times: np.ndarray, hold_until: float):
    """Fine samples ``(points, times, segment)`` of a timed polyline; an infinite last time holds until
    ``hold_until``. Every knot time is a sample."""
    pts, ts, seg = [], [], []
    for i in range(len(knots) - 1):
        t0, t1 = times[i], times[i + 1]
        if not math.isfinite(t1):
            t1 = max(t0, hold_until)
        m = max(2, int(math.ceil((t1 - t0) / SAMPLE_DT)) + 1)
        s = np.linspace(0.0, 1.0, m)
        pts.append(knots[i] + s[:, None] * (knots[i + 1] - knots[i]))
        ts.append(t0 + s * (t1 - t0))
        seg.append(np.full(m, i))
    return np.vstack(pts), np.concatenate(ts), np.concatenate(seg)


def first_true(flags: np.ndarray, ts: np.ndarray) -> float:
    return float(ts[np.argmax(flags)]) if flags.any() else math.inf


def contact_path(rng, blocked, robot_r, x_star, t_star, t_start, t_end):
    """A statically valid timed polyline for a robot of radius ``robot_r`` that is at ``x_star`` at ``t_star``.

    Variants: a wait there from ``t_start``; an approach from another point
    (straight, never through a wall), possibly waiting on arrival, then
    leaving or holding forever (last time ``inf``).
    """
    kind = rng.integers(0, 3)
    if kind == 0:  # the contact instant is a knot of the wait
        end = math.inf if rng.random() < 0.5 else t_star + rng.uniform(0, 1)
        return np.array([x_star, x_star, x_star]), np.array([t_start, t_star, end])
    a = None
    for _ in range(30):
        cand = x_star + rng.uniform(-4, 4, 2)
        if not segments_hit_static(cand, x_star, robot_r, blocked)[0]:
            a = cand
            break
    if a is None or t_star <= t_start:
        t0 = min(t_start, t_star)
        return np.array([x_star, x_star, x_star]), np.array([t0, t_star, t_star + 0.5])
    knots, times = [a, x_star], [t_start, t_star]
    if rng.random() < 0.5:  # a wait on arrival
        knots.append(x_star)
        times.append(t_star + rng.uniform(0.05, 1.0))
    b = x_star + rng.uniform(-3, 3, 2)
    if not segments_hit_static(knots[-1], b, robot_r, blocked)[0] and times[-1] < t_end:
        knots.append(b)
        times.append(times[-1] + rng.uniform(0.1, 2.0))
    if rng.random() < 0.4:  # an open-ended hold
        knots.append(knots[-1])
        times.append(math.inf)
    return np.array(knots), np.array(times)


def fine_contact(knots, times, obs_times, obs_pos, rb):
    """First sampled instant at which the robot on the timed polyline is in contact with the obstacle,
    and per segment whether any of its samples is."""
    pts, ts, seg = sample_path(knots, times, obs_times[-1])
    keep = ts <= obs_times[-1]
    pts, ts, seg = pts[keep], ts[keep], seg[keep]
    touch = np.hypot(*(pts - obstacle_at(obs_times, obs_pos, ts)).T) <= rb
    per_seg = np.zeros(len(knots) - 1, dtype=bool)
    np.logical_or.at(per_seg, seg, touch)
    return first_true(touch, ts), per_seg


def scenario_params(rng, kind, sensing):
    blocked = random_map(rng, kind)
    if sensing == "range":
        sensor_range, los = float(rng.uniform(1.0, 6.0)), False
    elif sensing == "los":
        sensor_range, los = float(rng.uniform(2.0, 12.0)), True
    else:
        sensor_range, los = math.inf, True
    r = float(rng.uniform(0.05, 0.45))
    robot_r = float(rng.choice([0.0, rng.uniform(0.05, 0.4)]))
    return blocked, sensor_range, los, r, robot_r


# --------------------------------------------------------------------------
# 1. Soundness against a ground truth.
# --------------------------------------------------------------------------


@settings(deadline=None, max_examples=70)
@given(seed=SEEDS, kind=MAPS, sensing=SENSING, v=SPEEDS, k=K)
def test_region_covers_every_real_contact(seed, kind, sensing, v, k):
    """After checks that missed it, every robot point within ``r + robot_r`` of the true obstacle is covered."""
    rng = np.random.default_rng(seed)
    blocked, sensor_range, los, r, robot_r = scenario_params(rng, kind, sensing)
    rb = r + robot_r
    times, pos, checks = simulate(rng, blocked, r, v, sensor_range, los, int(rng.integers(2, 9)))
    region = UnseenRegion.everywhere((SIZE * k, SIZE * k), k, 0.0, 0.0, 1)
    for j, robot, seen in checks:
        if seen:
            break
        origin, cleared, passable = check_window(robot, sensor_range, blocked, k, los, r)
        # The model's premise: the obstacle's centre is in no cleared sub-cell.
        col, row = int(math.floor(pos[j, 0] * k)), int(math.floor(pos[j, 1] * k))
        lr, lc = row - origin[0], col - origin[1]
        assert not (0 <= lr < cleared.shape[0] and 0 <= lc < cleared.shape[1] and cleared[lr, lc])
        prev = region.arrival
        region = region.observe(times[j], cleared, origin, count=1, speed=v, base_radius=rb, passable=passable)
        assert np.all(region.arrival >= prev)  # checks only ever rule more out
        # Every later instant of the ground truth (the region holds from the check on).
        later = np.arange(j, len(times))
        pts, owner = contact_points(rng, pos[later], rb, 10)
        t = times[later][owner]
        ok = region.covers(pts, t)
        assert ok.all(), (f"not covered: x={pts[~ok][:3]}, t={t[~ok][:3]}, arrival="
                          f"{region.arrival_at(pts[~ok][:3])}, check at {times[j]}")
        # Between steps the obstacle moves linearly: instants off the grid too.
        tq = rng.uniform(times[j], T_END, 20)
        pts, owner = contact_points(rng, obstacle_at(times, pos, tq), rb, 6)
        assert region.covers(pts, tq[owner]).all()


@settings(deadline=None, max_examples=50)
@given(seed=SEEDS, kind=MAPS, sensing=SENSING, v=SPEEDS, k=K)
def test_motion_queries_flag_every_real_contact(seed, kind, sensing, v, k):
    """``first_conflict_time`` is no later than a real contact on the timed path (waits and holds included),
    and ``segments_clear`` is False for every segment that really meets the obstacle."""
    rng = np.random.default_rng(seed)
    blocked, sensor_range, los, r, robot_r = scenario_params(rng, kind, sensing)
    rb = r + robot_r
    times, pos, checks = simulate(rng, blocked, r, v, sensor_range, los, int(rng.integers(2, 9)))
    region = UnseenRegion.everywhere((SIZE * k, SIZE * k), k, 0.0, 0.0, 1)
    for j, robot, seen in checks:
        if seen:
            break
        origin, cleared, passable = check_window(robot, sensor_range, blocked, k, los, r)
        region = region.observe(times[j], cleared, origin, count=1, speed=v, base_radius=rb, passable=passable)
        t_c = times[j]
        res = dict(spacing=float(rng.choice([0.25, rng.uniform(0.05, 1.5)])), time_step=float(rng.uniform(0.05, 1.5)))
        for _ in range(4):
            js = int(rng.integers(j, len(times)))
            x_star = None
            for _ in range(20):
                ang, rho = rng.uniform(0, 2 * np.pi), rb * math.sqrt(rng.uniform(0, 1))
                cand = pos[js] + rho * np.array([np.cos(ang), np.sin(ang)])
                if not discs_hit_static(cand, robot_r, blocked)[0]:
                    x_star = cand
                    break
            if x_star is None:
                continue
            knots, ktimes = contact_path(rng, blocked, robot_r, x_star, times[js],
                                         t_c + rng.uniform(0, times[js] - t_c), T_END)
            first, per_seg = fine_contact(knots, ktimes, times, pos, rb)
            assert first < math.inf  # the path meets the obstacle at x_star
            fct = region.first_conflict_time(knots, ktimes, **res)
            assert fct <= first + TOL_T, (fct, first, knots, ktimes)
            for i in np.flatnonzero(per_seg):
                if math.isfinite(ktimes[i + 1]):
                    assert not region.segments_clear(knots[i], knots[i + 1], ktimes[i], ktimes[i + 1], **res)[0]
        # Batches of one-step motions ending in contact (as the fallback step uses them).
        js = int(rng.integers(j, len(times)))
        ends, _ = contact_points(rng, pos[[js]], rb, 8)
        starts = ends + rng.uniform(-0.5, 0.5, ends.shape)
        valid = ~segments_hit_static(starts, ends, robot_r, blocked)
        t0 = max(t_c, times[js] - rng.uniform(0, 0.5))
        if valid.any():  # (an empty batch: test_no_segments_give_an_empty_answer)
            assert not region.segments_clear(starts[valid], ends[valid], t0, times[js], **res).any()


@settings(deadline=None, max_examples=40)
@given(seed=SEEDS, kind=MAPS, sensing=SENSING, v=SPEEDS, k=K, shape=st.sampled_from(["disc", "square"]))
def test_lost_obstacle_is_in_footprint_and_last_region(seed, kind, sensing, v, k, shape):
    """An obstacle seen and then missed by the latest check: every contact is covered by its footprint and by
    that check's region, and ``first_conflict_unless_cleared`` / ``segments_clear_unless_cleared`` flag it."""
    rng = np.random.default_rng(seed)
    blocked, sensor_range, los, r, robot_r = scenario_params(rng, kind, sensing)
    rb = r + robot_r
    times, pos, checks = simulate(rng, blocked, r, v, sensor_range, los, int(rng.integers(3, 12)))
    fp = None
    for j, robot, seen in checks:
        if seen:
            fp = Footprints(pos[[j]], [times[j]], [v], [rb], shape)
            continue
        if fp is None:
            continue
        origin, cleared, passable = check_window(robot, sensor_range, blocked, k, los, r)
        blank = UnseenRegion.everywhere((SIZE * k, SIZE * k), k, 0.0, 0.0, 1)
        last = blank.observe(times[j], cleared, origin, count=1, speed=v, base_radius=rb, passable=passable)
        later = np.arange(j, len(times))
        pts, owner = contact_points(rng, pos[later], rb, 8)
        t = times[later][owner]
        assert fp.covers(pts, t).all()
        assert last.covers(pts, t).all()
        for _ in range(3):
            js = int(rng.integers(j, len(times)))
            ang, rho = rng.uniform(0, 2 * np.pi), rb * math.sqrt(rng.uniform(0, 1))
            x_star = pos[js] + rho * np.array([np.cos(ang), np.sin(ang)])
            if discs_hit_static(x_star, robot_r, blocked)[0]:
                continue
            knots, ktimes = contact_path(rng, blocked, robot_r, x_star, times[js],
                                         times[j] + rng.uniform(0, times[js] - times[j]), T_END)
            first, per_seg = fine_contact(knots, ktimes, times, pos, rb)
            res = dict(spacing=float(rng.uniform(0.05, 1.5)), time_step=float(rng.uniform(0.05, 1.5)))
            got = first_conflict_unless_cleared(fp, last, knots, ktimes, **res)
            assert got <= first + TOL_T, (got, first, knots, ktimes)
            for i in np.flatnonzero(per_seg):
                if math.isfinite(ktimes[i + 1]):
                    assert not segments_clear_unless_cleared(fp, last, knots[i], knots[i + 1], ktimes[i],
                                                             ktimes[i + 1], **res)[0]


def wall_with_an_end(rng: np.random.Generator, size: int = 16):
    """A horizontal wall from the left border to ``x = xd``, rows ``yw .. top - 1``: ``(blocked, yw, xd, top)``."""
    blocked = np.zeros((size, size), dtype=bool)
    yw, xd, th = int(rng.integers(5, 10)), int(rng.integers(5, 12)), int(rng.integers(1, 3))
    blocked[yw:yw + th, 0:xd] = True
    return blocked, yw, xd, yw + th


def transform(points: np.ndarray, size: int, flip: bool, swap: bool) -> np.ndarray:
    p = np.array(points, dtype=float).reshape(-1, 2)
    if flip:
        p[:, 0] = size - p[:, 0]
    if swap:
        p = p[:, ::-1].copy()
    return p


@settings(deadline=None, max_examples=60)
@given(seed=SEEDS, v=st.sampled_from([0.3, 1.0, 1.6]), k=K, finite=st.booleans(), flip=st.booleans(),
       swap=st.booleans())
def test_region_covers_an_obstacle_racing_around_a_wall(seed, v, k, finite, flip, swap):
    """Line of sight: the space behind a wall stays unseen, and an obstacle hidden there as close to the
    wall's end as it can be races around the end at full speed, then along the wall on the checked side
    (the geodesic bound is the binding one there). Every contact is covered, and flagged by the motion
    queries."""
    rng = np.random.default_rng(seed)
    size = 16
    blocked, yw, xd, top = wall_with_an_end(rng, size)
    r = float(rng.uniform(0.1, 0.45))
    robot_r = float(rng.choice([0.0, rng.uniform(0.05, 0.4)]))
    rb = r + robot_r
    sensor_range = float(rng.uniform(4.0, 12.0)) if finite else math.inf
    robot = np.array([rng.uniform(0.5, xd - 0.5), rng.uniform(top + 0.5, size - 0.5)])
    rp = r * 1.02 + 1e-3  # the wall's end corners, cleared by a little more than the radius
    c_lo, c_hi = np.array([xd + rp, yw - rp]), np.array([xd + rp, top + rp])
    if rng.random() < 0.5:  # along the wall on the checked side (axis-aligned: the grid distance is tight)
        goal = np.array([rng.uniform(rp, xd), top + rp])
    else:  # away from it, diagonally (the grid distance is not tight, but must stay below the truth)
        goal = np.array([rng.uniform(rp, xd), rng.uniform(top + rp, min(size - rp, top + 5))])
    # The hidden start with the shortest way round the end (straight to the upper corner, or via the lower).
    cand = np.column_stack([rng.uniform(xd - 3, xd + 3, 300), rng.uniform(max(r, yw - 3), top - r, 300)])
    cand = cand[~discs_hit_static(cand, r, blocked)]
    far = np.hypot(*(cand - robot).T) > sensor_range
    hidden = far | ~cells_in_sight(robot, cell_of(cand, blocked.shape), blocked)
    cand = cand[hidden]
    if len(cand) == 0:
        return
    m = len(cand)
    direct = ~segments_hit_static(cand, np.broadcast_to(c_hi, (m, 2)), r, blocked)
    via = ~segments_hit_static(cand, np.broadcast_to(c_lo, (m, 2)), r, blocked) & \
        ~segments_hit_static(c_lo, c_hi, r, blocked)[0]
    length = np.where(direct, np.hypot(*(cand - c_hi).T),
                      np.where(via, np.hypot(*(cand - c_lo).T) + np.hypot(*(c_hi - c_lo)), np.inf))
    i = int(np.argmin(length))
    if not np.isfinite(length[i]):
        return
    path = np.array([cand[i], c_hi, goal]) if direct[i] else np.array([cand[i], c_lo, c_hi, goal])
    assert not segments_hit_static(path[:-1], path[1:], r, blocked).any()
    # One of the eight orientations.
    blocked = blocked[:, ::-1] if flip else blocked
    blocked = blocked.T.copy() if swap else blocked
    robot = transform(robot, size, flip, swap)[0]
    path = transform(path, size, flip, swap)
    assert not sees(robot, path[0], sensor_range, True, blocked)
    t_c = float(rng.uniform(0.0, 3.0))
    origin, cleared, passable = check_window(robot, sensor_range, blocked, k, True, r)
    region = UnseenRegion.everywhere((size * k, size * k), k, 0.0, 0.0, 1).observe(
        t_c, cleared, origin, count=1, speed=v, base_radius=rb, passable=passable)
    # The obstacle from the check on: along the path at full speed, then it stays.
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    times = t_c + np.arange(0.0, cum[-1] / v + 0.5, SIM_DT)
    arc = np.minimum((times - t_c) * v, cum[-1])
    pos = np.column_stack([np.interp(arc, cum, path[:, 0]), np.interp(arc, cum, path[:, 1])])
    assert not discs_hit_static(pos, r, blocked).any()
    pts, owner = contact_points(rng, pos, rb, 10)
    ok = region.covers(pts, times[owner])
    assert ok.all(), (pts[~ok][:3], times[owner][~ok][:3], region.arrival_at(pts[~ok][:3]))
    spacing, time_step = float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.05, 1.0))
    for _ in range(6):
        js = int(rng.integers(0, len(times)))
        ang, rho = rng.uniform(0, 2 * np.pi), rb * math.sqrt(rng.uniform(0, 1))
        x_star = pos[js] + rho * np.array([np.cos(ang), np.sin(ang)])
        if discs_hit_static(x_star, robot_r, blocked)[0]:
            continue
        knots, ktimes = contact_path(rng, blocked, robot_r, x_star, times[js],
                                     t_c + rng.uniform(0, times[js] - t_c), times[-1])
        first, per_seg = fine_contact(knots, ktimes, times, pos, rb)
        fct = region.first_conflict_time(knots, ktimes, spacing=spacing, time_step=time_step)
        assert fct <= first + TOL_T, (fct, first, knots, ktimes)
        for i in np.flatnonzero(per_seg):
            if math.isfinite(ktimes[i + 1]):
                assert not region.segments_clear(knots[i], knots[i + 1], ktimes[i], ktimes[i + 1],
                                                 spacing=spacing, time_step=time_step)[0]


# --------------------------------------------------------------------------
# 2. and 3. Motion queries against the region's exact arrival function.
# --------------------------------------------------------------------------


def exact_arrival(checks, points: np.ndarray, shape_rc, k: int, v: float, rb: float) -> np.ndarray:
    """``A(x) = max_c t_c + (dist(x, U_c) - rb) / v``, ``U_c`` the closed sub-cells of the map not cleared by
    check ``c`` (outside its window included); Euclidean distances to the squares, exactly."""
    h = 1.0 / k
    out = np.full(len(points), -np.inf)
    for t_c, origin, cleared in checks:
        full = np.zeros(shape_rc, dtype=bool)
        full[origin[0]:origin[0] + cleared.shape[0], origin[1]:origin[1] + cleared.shape[1]] = cleared
        rr, cc = np.nonzero(~full)
        if len(rr) == 0:
            return np.full(len(points), np.inf)
        x0, y0 = cc * h, rr * h
        px, py = points[:, :1], points[:, 1:]
        dx = np.maximum(np.maximum(x0[None] - px, px - (x0[None] + h)), 0.0)
        dy = np.maximum(np.maximum(y0[None] - py, py - (y0[None] + h)), 0.0)
        d = np.hypot(dx, dy).min(axis=1)
        out = np.maximum(out, t_c + (d - rb) / max(v, _MIN_SPEED))
    return out


def random_region(rng, k: int, v: float, rb: float, n_checks: int, size: int = 12):
    """A Euclidean region (no ``passable``) from random checks, and the checks ``(t, origin, cleared)``."""
    blocked = random_map(rng, str(rng.choice(["open", "scatter", "walls"])), size)
    los = bool(rng.random() < 0.5)
    region = UnseenRegion.everywhere((size * k, size * k), k, 0.0, 0.0, 1)
    t, checks = 0.0, []
    for _ in range(n_checks):
        t += rng.uniform(0.0, 1.5)
        if rng.random() < 0.4:
            # Any bool window is a valid check: mostly cleared with a few sub-cells not (isolated corners and
            # diagonals, where the raster is tightest).
            r0, c0 = (int(i) for i in rng.integers(0, size * k // 2, 2))
            rows, cols = (int(i) for i in rng.integers(1, size * k // 2 + 1, 2))
            origin, cleared = (r0, c0), rng.random((rows, cols)) > rng.uniform(0.0, 0.1)
        else:
            robot = rng.uniform(0, size, 2)
            sensor_range = float(rng.choice([rng.uniform(0.5, 6.0), math.inf])) if los else \
                float(rng.uniform(0.5, 6.0))
            origin, cleared = cleared_subcells(robot, sensor_range, blocked, k, line_of_sight=los,
                                               walls_clear=bool(rng.random() < 0.5))
        region = region.observe(t, cleared, origin, count=1, speed=v, base_radius=rb)
        checks.append((t, origin, cleared))
    return region, checks, t, size


def random_timed_path(rng, size: int, t_start: float):
    """Knots with waits (repeated knots) and sometimes an open-ended hold (last time ``inf``)."""
    n = int(rng.integers(1, 6))
    knots, times = [rng.uniform(0, size, 2)], [t_start]
    for _ in range(n - 1):
        if rng.random() < 0.3:
            knots.append(knots[-1])  # a wait
            times.append(times[-1] + rng.uniform(0.0, 1.5))
        else:
            knots.append(np.clip(knots[-1] + rng.uniform(-5, 5, 2), 0, size))
            times.append(times[-1] + rng.uniform(0.02, 2.5))
    if len(knots) > 1 and rng.random() < 0.35:
        knots.append(knots[-1])
        times.append(math.inf)
    return np.array(knots), np.array(times)


@settings(deadline=None, max_examples=120)
@given(seed=SEEDS, v=SPEEDS, k=st.sampled_from([1, 2, 3]), n_checks=st.integers(1, 4))
def test_first_conflict_time_and_segments_clear_vs_exact_arrival(seed, v, k, n_checks):
    """No fine sample of a timed path (waits, holds) or of a segment with ``t >= A(x)`` is reported clear, nor
    before the conflict time; the raster never exceeds ``A``."""
    rng = np.random.default_rng(seed)
    rb = float(rng.uniform(0.0, 1.0))
    region, checks, t_last, size = random_region(rng, k, v, rb, n_checks)
    shape = region.arrival.shape
    knots, ktimes = random_timed_path(rng, size, t_last + rng.uniform(-1.0, 1.0))
    # The query's resolution is the caller's (the Lipschitz margin must cover long pieces too).
    spacing, time_step = float(rng.choice([0.25, rng.uniform(0.05, 2.0)])), float(rng.uniform(0.05, 2.0))
    fct = region.first_conflict_time(knots, ktimes, spacing=spacing, time_step=time_step)
    if len(knots) == 1:  # a single knot: a hold from its time on
        knots, ktimes = np.vstack([knots, knots]), np.array([ktimes[0], math.inf])
    pts, ts, seg = sample_path(knots, ktimes, ktimes[np.isfinite(ktimes)].max())
    A = exact_arrival(checks, pts, shape, k, v, rb)
    # The documented raster invariant: arrival[X] <= A(x) for every point x of X.
    assert np.all(region.arrival_at(pts) <= A + 1e-6)
    bound = first_true(ts >= A, ts)
    # Waits and holds: at risk from the arrival of the sub-cell on, as covers says; a hold past the samples too.
    for i in range(len(knots) - 1):
        if np.array_equal(knots[i], knots[i + 1]):
            a = region.arrival_at(knots[i:i + 1])[0]
            if a <= ktimes[i + 1] and a < math.inf:
                at = max(ktimes[i], a)
                assert region.covers(knots[i], at)[0]
                bound = min(bound, at)
            if not math.isfinite(ktimes[i + 1]):
                a_exact = exact_arrival(checks, knots[i:i + 1], shape, k, v, rb)[0]
                if a_exact < math.inf:
                    bound = min(bound, max(ktimes[i], a_exact))
    assert fct <= bound + TOL_T, (fct, bound, knots, ktimes)
    # Segments over a common interval.
    t0 = t_last + rng.uniform(-0.5, 1.0)
    t1 = t0 + rng.uniform(0.01, 2.0)
    p0 = rng.uniform(0, size, (6, 2))
    p1 = np.clip(p0 + rng.uniform(-3, 3, (6, 2)), 0, size)
    p1[0] = p0[0]  # a wait
    clear = region.segments_clear(p0, p1, t0, t1, spacing=spacing, time_step=time_step)
    for i in range(len(p0)):
        s, tt, _ = sample_path(np.array([p0[i], p1[i]]), np.array([t0, t1]), t1)
        if np.any(tt >= exact_arrival(checks, s, shape, k, v, rb)):
            assert not clear[i], (i, p0[i], p1[i], t0, t1)
        if np.array_equal(p0[i], p1[i]) and np.any(region.covers(np.repeat(p0[i:i + 1], len(tt), 0), tt)):
            assert not clear[i]


@settings(deadline=None, max_examples=150)
@given(seed=SEEDS, v=st.sampled_from([0.0, 0.3, 1.0, 1.6]), k=st.sampled_from([1, 2, 3]))
def test_motion_margin_towards_an_isolated_unseen_subcell(seed, v, k):
    """Where the raster is tightest: a single sub-cell not cleared, a straight motion heading for it with its
    (single) piece's midpoint on a sub-cell corner. The Lipschitz margin has to cover the half-piece."""
    rng = np.random.default_rng(seed)
    size, t_c = 8, float(rng.uniform(0, 2))
    n, h = size * k, 1.0 / k
    y_rc = rng.integers(0, n, 2)
    cleared = np.ones((n, n), dtype=bool)
    cleared[y_rc[0], y_rc[1]] = False
    rb = float(rng.uniform(0.0, 0.5))
    region = UnseenRegion.everywhere((n, n), k, 0.0, 0.0, 1).observe(t_c, cleared, (0, 0), count=1, speed=v,
                                                                     base_radius=rb)
    c_y = (y_rc[::-1] + 0.5) * h
    mid = (y_rc[::-1] + rng.integers(0, 2, 2) + rng.integers(-5, 6, 2)) * h + rng.normal(0, 0.01 * h, 2)
    half = float(rng.uniform(0.05, 1.5))
    ang = math.atan2(*(c_y - mid)[::-1]) + rng.normal(0, 0.1)
    u = np.array([math.cos(ang), math.sin(ang)])
    p0, p1 = mid - half * u, mid + half * u
    if not (np.all((p0 >= 0) & (p0 <= size)) and np.all((p1 >= 0) & (p1 <= size))):
        return
    s = np.linspace(0.0, 1.0, 801)
    pts = p0 + s[:, None] * (p1 - p0)
    A = exact_arrival([(t_c, (0, 0), cleared)], pts, (n, n), k, v, rb)
    # Timed so that the motion ends around its first possible contact.
    dur = float(rng.uniform(0.01, 1.0))
    t1 = float(A[-1] + rng.normal(0, 0.2) / max(v, _MIN_SPEED)) if np.isfinite(A[-1]) else t_c + dur
    t0 = t1 - dur
    ts = t0 + s * dur
    bound = first_true(ts >= A, ts)
    one = dict(spacing=2 * half + 1.0, time_step=dur + 1.0)  # a single piece
    assert region.first_conflict_time(np.array([p0, p1]), np.array([t0, t1]), **one) <= bound + TOL_T
    if bound < math.inf:
        assert not region.segments_clear(p0, p1, t0, t1, **one)[0]


def random_footprints(rng, size: int, t_now: float) -> Footprints:
    n = int(rng.integers(1, 4))
    return Footprints(rng.uniform(0, size, (n, 2)), t_now - rng.uniform(0, 3, n), rng.uniform(0, 1.5, n),
                      rng.uniform(0.1, 1.0, n), str(rng.choice(["disc", "square"])))


@settings(deadline=None, max_examples=100)
@given(seed=SEEDS, v=SPEEDS, k=st.sampled_from([1, 2, 3]))
def test_first_conflict_unless_cleared_vs_exact_arrival(seed, v, k):
    """Never later than the first fine sample that a footprint covers and with ``t >= A(x)``; segments with
    such a sample are not clear."""
    rng = np.random.default_rng(seed)
    rb = float(rng.uniform(0.0, 1.0))
    region, checks, t_last, size = random_region(rng, k, v, rb, 1)
    shape = region.arrival.shape
    fp = random_footprints(rng, size, t_last)
    knots, ktimes = random_timed_path(rng, size, t_last + rng.uniform(-0.5, 1.0))
    spacing, time_step = float(rng.choice([0.25, rng.uniform(0.05, 2.0)])), float(rng.uniform(0.05, 2.0))
    got = first_conflict_unless_cleared(fp, region, knots, ktimes, spacing=spacing, time_step=time_step)
    if len(knots) == 1:
        knots, ktimes = np.vstack([knots, knots]), np.array([ktimes[0], math.inf])
    # Holds are sampled far enough for footprints to grow over the point.
    pts, ts, _ = sample_path(knots, ktimes, ktimes[np.isfinite(ktimes)].max() + 15.0)
    both = fp.covers(pts, ts) & (ts >= exact_arrival(checks, pts, shape, k, v, rb))
    bound = first_true(both, ts)
    for i in range(len(knots) - 1):  # waits and holds: both as covers says
        if np.array_equal(knots[i], knots[i + 1]):
            s, tt, _ = sample_path(knots[i:i + 2], ktimes[i:i + 2], ktimes[i] + 15.0)
            bound = min(bound, first_true(fp.covers(s, tt) & region.covers(s, tt), tt))
    assert got <= bound + TOL_T, (got, bound, knots, ktimes)
    # Segments over a common interval.
    t0 = t_last + rng.uniform(-0.5, 1.0)
    t1 = t0 + rng.uniform(0.01, 2.0)
    p0 = rng.uniform(0, size, (6, 2))
    p1 = np.clip(p0 + rng.uniform(-3, 3, (6, 2)), 0, size)
    p1[0] = p0[0]
    clear = segments_clear_unless_cleared(fp, region, p0, p1, t0, t1, spacing=spacing, time_step=time_step)
    for i in range(len(p0)):
        s, tt, _ = sample_path(np.array([p0[i], p1[i]]), np.array([t0, t1]), t1)
        if np.any(fp.covers(s, tt) & (tt >= exact_arrival(checks, s, shape, k, v, rb))):
            assert not clear[i], (i, p0[i], p1[i], t0, t1)
    # Without footprints or without unseen obstacles nothing is at risk.
    empty = Footprints(np.zeros((0, 2)), [], [], [])
    assert first_conflict_unless_cleared(empty, region, knots, ktimes) == math.inf
    assert segments_clear_unless_cleared(empty, region, p0, p1, t0, t1).all()


# --------------------------------------------------------------------------
# 4. What a check clears.
# --------------------------------------------------------------------------


@settings(deadline=None, max_examples=120)
@given(seed=SEEDS, k=st.sampled_from([1, 2, 3]), los=st.booleans(), walls_clear=st.booleans(),
       kind=MAPS, infinite=st.booleans(), on_grid=st.booleans())
def test_cleared_subcells_are_seen(seed, k, los, walls_clear, kind, infinite, on_grid):
    """A cleared sub-cell is blocked (with ``walls_clear``) or entirely in range with its map cell in sight,
    and an obstacle centred anywhere in a cleared free sub-cell is seen by ``Sensor.check``."""
    rng = np.random.default_rng(seed)
    size = 12
    blocked = random_map(rng, kind, size)
    sensor_range = math.inf if infinite and los else float(rng.uniform(0.2, 7.0))
    robot = free_point(rng, blocked, 0.0)
    if on_grid:  # on cell edges and corners, where sight lines graze walls
        robot = np.round(robot * 2) / 2
        if discs_hit_static(robot, 0.0, blocked)[0]:
            robot = free_point(rng, blocked, 0.0)
    origin, mask = cleared_subcells(robot, sensor_range, blocked, k, line_of_sight=los, walls_clear=walls_clear)
    n = size * k
    assert origin[0] >= 0 and origin[1] >= 0
    assert origin[0] + mask.shape[0] <= n and origin[1] + mask.shape[1] <= n
    full = np.zeros((n, n), dtype=bool)
    full[origin[0]:origin[0] + mask.shape[0], origin[1]:origin[1] + mask.shape[1]] = mask
    h = 1.0 / k
    rows, cols = np.mgrid[0:n, 0:n]
    wall = blocked[rows // k, cols // k]
    # Farthest point of each closed sub-cell from the robot: a corner.
    fx = np.maximum(np.abs(cols * h - robot[0]), np.abs((cols + 1) * h - robot[0]))
    fy = np.maximum(np.abs(rows * h - robot[1]), np.abs((rows + 1) * h - robot[1]))
    in_range = np.hypot(fx, fy) <= sensor_range
    cells = np.column_stack([cols.ravel() // k, rows.ravel() // k])
    in_sight = cells_in_sight(robot, cells, blocked).reshape(n, n) if los else np.ones((n, n), dtype=bool)
    allowed = in_range & in_sight
    if walls_clear:
        allowed |= wall
    bad = full & ~allowed
    assert not bad.any(), np.argwhere(bad)[:5]
    if walls_clear:  # blocked sub-cells within range are cleared (no obstacle centre can be in them)
        assert full[wall & in_range].all()
    # Not vacuous: sub-cells whose circumscribed circle is within range and that are in sight are cleared.
    near = np.hypot((cols + 0.5) * h - robot[0], (rows + 0.5) * h - robot[1]) + h * (math.sqrt(0.5) + 1e-9) \
        <= sensor_range
    assert full[near & in_sight & ~wall].all()
    # An obstacle centred anywhere in a cleared, free sub-cell is seen by a check from there.
    idx = np.argwhere(full & ~wall)
    if len(idx):
        pick = idx[rng.integers(0, len(idx), min(len(idx), 60))]
        # Inside, and on the sub-cell's lower-left corner and just short of its far edges.
        frac = np.vstack([rng.uniform(0, 1, (len(pick), 2)), np.zeros((len(pick), 2)),
                          np.full((len(pick), 2), 1 - 1e-9)])
        pick = np.vstack([pick, pick, pick])
        centres = (pick[:, ::-1] + frac) * h
        sensor = sensor_for(centres, sensor_range, los, blocked)
        obs = sensor.check(robot)
        assert set(obs.ids.tolist()) == set(range(len(centres))), np.setdiff1d(np.arange(len(centres)), obs.ids)
        assert all(sees(robot, c, sensor_range, los, blocked) for c in centres[:20])


@settings(deadline=None, max_examples=30)
@given(seed=SEEDS, k=st.sampled_from([1, 2, 3]), los=st.booleans(), walls_clear=st.booleans())
def test_cleared_subcells_everything_without_walls_and_range(seed, k, los, walls_clear):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 15)), int(rng.integers(1, 15))
    blocked = np.zeros((h, w), dtype=bool)
    robot = rng.uniform(0, [w, h])
    origin, mask = cleared_subcells(robot, math.inf, blocked, k, line_of_sight=los, walls_clear=walls_clear)
    assert origin == (0, 0)
    assert mask.shape == (h * k, w * k)
    assert mask.all()
    # Folded in, such a check rules the obstacle out everywhere, forever.
    region = UnseenRegion.everywhere((h * k, w * k), k, 1.0, 0.5, 1).observe(
        1.0, mask, origin, count=1, speed=1.0, base_radius=0.5)
    assert np.all(region.arrival == np.inf)
    assert not region.covers(rng.uniform(0, [w, h], (20, 2)), 1e9).any()


def test_cleared_subcells_occlusion_by_a_wall():
    """Hand-made: a wall column hides the cells behind it (sight lines grazing its corners: the next test)."""
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[1:4, 2] = True  # a wall x in [2, 3), y in [1, 4)
    robot = np.array([0.5, 2.5])
    origin, mask = cleared_subcells(robot, math.inf, blocked, 1, line_of_sight=True, walls_clear=False)
    full = np.zeros((5, 5), dtype=bool)
    full[origin[0]:origin[0] + mask.shape[0], origin[1]:origin[1] + mask.shape[1]] = mask
    assert not full[2, 3] and not full[2, 4]  # straight behind the wall
    assert not full[0, 4] and not full[4, 4] and not full[0, 3]  # sight lines through the wall
    assert full[2, 0] and full[2, 1] and full[0, 0] and full[4, 1]
    assert not full[1:4, 2].any()  # walls are not "seen" without walls_clear
    s = sensor_for(np.array([[3.5, 2.5], [1.5, 4.5], [4.5, 0.5]]), math.inf, True, blocked)
    assert s.check(robot).ids.tolist() == [1]
    _, with_walls = cleared_subcells(robot, math.inf, blocked, 1, line_of_sight=True, walls_clear=True)
    assert with_walls[1:4, 2].all() and not with_walls[2, 3]


@pytest.mark.parametrize("target", [(2, 0), (2, 4)])
def test_sight_line_grazing_a_wall_corner_is_not_blocked(target):
    """``cells_in_sight`` (module docstring of ``ompl_checkreset.sensor``): exact, touching a corner does not block.

    From (0.5, 2.5) the segments to the centres of cells (col 2, row 0) and
    (col 2, row 4), mirror images of each other, touch the wall x in [2, 3),
    y in [1, 4) only at its corners (2, 1) and (2, 4): both cells are free and
    in sight, and an obstacle there is seen. (The segment is cut into pieces
    by ``geometry._split_long`` and rounding at the piece ends can turn a
    touch into a crossing.)
    """
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[1:4, 2] = True
    robot = np.array([0.5, 2.5])
    assert cells_in_sight(robot, [target], blocked)[0]
    origin, mask = cleared_subcells(robot, math.inf, blocked, 1, line_of_sight=True, walls_clear=False)
    assert origin == (0, 0) and mask[target[1], target[0]]
    centre = np.array(target, dtype=float) + 0.5
    assert sensor_for(centre, math.inf, True, blocked).check(robot).ids.tolist() == [0]


# --------------------------------------------------------------------------
# 5. Empty and full regions.
# --------------------------------------------------------------------------


@settings(deadline=None, max_examples=40)
@given(seed=SEEDS, k=st.sampled_from([1, 2, 3]), v=SPEEDS)
def test_count_zero_is_inactive_and_everywhere_covers_all(seed, k, v):
    """``count = 0`` (from ``everywhere`` or ``observe``): covers nothing, no conflict; ``everywhere`` with
    ``count > 0``: covers every point at every time, every motion at risk from its start."""
    rng = np.random.default_rng(seed)
    size = 10
    shape = (size * k, size * k)
    pts = np.vstack([rng.uniform(0, size, (30, 2)), [[0.0, 0.0], [size, size], [-3.0, 2.0]]])
    ts = rng.uniform(-100, 100, len(pts))
    knots, ktimes = random_timed_path(rng, size, float(rng.uniform(-5, 5)))
    fp = random_footprints(rng, size, 0.0)

    full = UnseenRegion.everywhere(shape, k, v, 0.5, int(rng.integers(1, 4)))
    assert full.active
    assert full.covers(pts, ts).all()
    assert full.covered_at(-1e9).all()
    assert full.first_conflict_time(knots, ktimes) == ktimes[0]  # at risk from the start
    assert not full.segments_clear(pts[:-1], pts[1:], 0.0, 1.0).any()
    assert not full.segments_clear(pts[:3], pts[:3], 0.0, 0.5).any()  # waits too

    origin, cleared = cleared_subcells(rng.uniform(0, size, 2), float(rng.uniform(0.5, 5)),
                                       np.zeros((size, size), dtype=bool), k, line_of_sight=False, walls_clear=True)
    for empty in (UnseenRegion.everywhere(shape, k, v, 0.5, 0),
                  full.observe(1.0, cleared, origin, count=0, speed=v, base_radius=0.5)):
        assert not empty.active
        assert empty.count == 0
        assert np.all(empty.arrival == np.inf)  # "inf: never"
        assert not empty.covers(pts, ts).any()
        assert not empty.covers(pts, math.inf).any()
        assert not empty.covered_at(1e9).any()
        assert empty.first_conflict_time(knots, ktimes) == math.inf
        assert empty.segments_clear(pts[:-1], pts[1:], 0.0, 1e6).all()
        assert first_conflict_unless_cleared(fp, empty, knots, ktimes) == math.inf
        assert segments_clear_unless_cleared(fp, empty, pts[:-1], pts[1:], 0.0, 1e6).all()
    # With some obstacle unseen, a check in range clears only part of the map: not everything is covered.
    part = full.observe(1.0, cleared, origin, count=1, speed=v, base_radius=0.0)
    assert part.active and part.covers(pts, 1.0 + 1e-9).any()


def test_no_segments_give_an_empty_answer():
    """``segments_clear`` and ``segments_clear_unless_cleared`` return ``(M,)``: ``M = 0`` is a valid batch."""
    region = UnseenRegion.everywhere((4, 4), 1, 1.0, 0.5, 1)
    none = np.zeros((0, 2))
    assert region.segments_clear(none, none, 0.0, 1.0).shape == (0,)
    fp = Footprints(np.array([[1.0, 1.0]]), [0.0], [1.0], [0.5])
    assert segments_clear_unless_cleared(fp, region, none, none, 0.0, 1.0).shape == (0,)


def test_observe_rejects_a_window_outside_the_raster():
    region = UnseenRegion.everywhere((4, 4), 1, 1.0, 0.5, 1)
    with pytest.raises(ValueError):
        region.observe(0.0, np.ones((3, 3), dtype=bool), (2, 0), count=1, speed=1.0, base_radius=0.5)
    with pytest.raises(ValueError):
        region.observe(0.0, np.ones((1, 1), dtype=bool), (-1, 0), count=1, speed=1.0, base_radius=0.5)
