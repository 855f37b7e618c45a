"""The fast paths of :mod:`ompl_checkreset.world` and :mod:`ompl_checkreset.geometry` (issue 20)
against the straightforward code they replace: the same obstacle motion bit for bit, the same
static-map answers."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset.geometry import (
    _crosses_open_square,
    _in_bounds,
    _point_segment_dist,
    _split_long,
    discs_hit_static,
    point_square_dist,
    segments_hit_static,
)
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.world import World

SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


def reference_segments_hit_static(p0, p1, radius, blocked):
    """``segments_hit_static`` as it was: one pass over the pieces per cell offset."""
    a = np.asarray(p0, dtype=float).reshape(-1, 2)
    b = np.asarray(p1, dtype=float).reshape(-1, 2)
    h, w = blocked.shape
    hit = ~(_in_bounds(a, radius, (h, w)) & _in_bounds(b, radius, (h, w)))
    if not blocked.any() or len(a) == 0:
        return hit
    pa, pb, owner = _split_long(a, b, 1.0)
    lo_x = np.floor(np.minimum(pa[:, 0], pb[:, 0]) - radius).astype(int)
    lo_y = np.floor(np.minimum(pa[:, 1], pb[:, 1]) - radius).astype(int)
    span = int(np.ceil(1.0 + 2.0 * radius)) + 1
    piece_hit = np.zeros(len(pa), dtype=bool)
    for oy in range(span + 1):
        for ox in range(span + 1):
            cx, cy = lo_x + ox, lo_y + oy
            inside = (cx >= 0) & (cy >= 0) & (cx < w) & (cy < h)
            cand = np.zeros(len(pa), dtype=bool)
            cand[inside] = blocked[cy[inside], cx[inside]]
            if not cand.any():
                continue
            ax, ay, bx, by = pa[cand, 0], pa[cand, 1], pb[cand, 0], pb[cand, 1]
            fx, fy = cx[cand].astype(float), cy[cand].astype(float)
            if radius > 0:
                d = np.minimum(point_square_dist(ax, ay, fx, fy), point_square_dist(bx, by, fx, fy))
                for qx, qy in ((fx, fy), (fx + 1, fy), (fx, fy + 1), (fx + 1, fy + 1)):
                    d = np.minimum(d, _point_segment_dist(qx, qy, ax, ay, bx, by))
                bad = d < radius
            else:
                bad = np.zeros(len(ax), dtype=bool)
            bad |= _crosses_open_square(ax, ay, bx, by, fx, fy)
            piece_hit[np.flatnonzero(cand)[bad]] = True
    np.logical_or.at(hit, owner, piece_hit)
    return hit


class ReferenceWorld(World):
    """``World.step`` as it was: the map scanned on every test, a cumulative sum per obstacle, and
    the validity of every new position asserted on every step."""

    def step(self):
        dt = self.scenario.dt
        p = self.positions
        n = len(p)
        if n == 0:
            self.steps += 1
            return p
        blocked, r = self.scenario.blocked, self._wall_radius

        def valid_moves(p0, p1):
            return ~reference_segments_hit_static(p0, p1, r, blocked)

        if self.scenario.obstacle_motion == "random-walk":
            from ompl_checkreset.world import _DIRECTIONS

            steps = _DIRECTIONS[None, :, :] * (self.speeds * dt)[:, None, None]
            cand = p[:, None, :] + steps
            valid = valid_moves(np.repeat(p, 9, axis=0), cand.reshape(-1, 2)).reshape(n, 9)
            valid[:, 0] = True
            j = np.floor(self._rng.random(n) * valid.sum(axis=1)).astype(int)
            pick = np.argmax(np.cumsum(valid, axis=1) > j[:, None], axis=1)
            new = cand[np.arange(n), pick]
        else:
            new = p + self.velocities * dt
            ok = valid_moves(p, new)
            for i in np.flatnonzero(~ok):
                for flip in ((-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)):
                    v = self.velocities[i] * flip
                    q = p[i] + v * dt
                    if valid_moves(p[i : i + 1], q[None, :])[0]:
                        self.velocities[i] = v
                        new[i] = q
                        break
                else:
                    self.velocities[i] = -self.velocities[i]
                    new[i] = p[i]
        assert not reference_segments_hit_static(new, new, r, blocked).any()
        self.positions = new
        self.steps += 1
        return new


def random_scenario(rng: np.random.Generator) -> Scenario:
    w, h = int(rng.integers(6, 30)), int(rng.integers(6, 30))
    blocked = None
    if rng.random() < 0.4:
        blocked = rng.random((h, w)) < 0.08
        blocked[:3, :3] = blocked[-3:, -3:] = False
    kw = {}
    if rng.random() < 0.5:
        kw["obstacle_radius_range"] = (0.2, 0.8)
    if rng.random() < 0.5:
        kw["obstacle_speed_range"] = (0.0, 1.5)
    return Scenario(
        width=w, height=h, static_map=blocked, start=(0.5, 0.5), goal=(w - 0.5, h - 0.5),
        obstacle_count=int(rng.integers(0, 12)), obstacle_speed=float(rng.choice([0.5, 1.0, 2.5])),
        obstacle_motion=str(rng.choice(["random-walk", "bounce"])), spawn_clearance=0.5,
        dt=float(rng.choice([0.5, 1.0])), seed=int(rng.integers(0, 1000)), **kw,
    )


@settings(max_examples=60, deadline=None)
@given(SEEDS)
def test_world_steps_as_the_reference_does(seed):
    rng = np.random.default_rng(seed)
    sc = random_scenario(rng)
    stream = int(rng.integers(0, 2**31))
    fast, ref = World(sc, np.random.default_rng(stream)), ReferenceWorld(sc, np.random.default_rng(stream))
    if rng.random() < 0.3:
        fast._stay_is_zero = False  # the explicit test of the start (for speeds * dt not finite) agrees too
    for _ in range(60):
        a, b = fast.step(), ref.step()
        assert np.array_equal(a, b)
        assert np.array_equal(fast.velocities, ref.velocities)
    assert fast._rng.random() == ref._rng.random()  # the same draws were taken
    # The guarantee the per-step assert gave, now checked once here.
    assert not discs_hit_static(fast.positions, fast._wall_radius, sc.blocked).any()


@settings(max_examples=200, deadline=None)
@given(SEEDS)
def test_any_blocked_changes_nothing_but_the_work(seed):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(3, 12)), int(rng.integers(3, 12))
    blocked = rng.random((h, w)) < rng.choice([0.0, 0.1, 0.3])
    m = int(rng.integers(0, 20))
    p0 = rng.uniform(-1, max(h, w) + 1, (m, 2))
    p1 = p0 + rng.uniform(-2, 2, (m, 2))
    r = float(rng.choice([0.0, 0.3, 0.5, 1.0]))
    want = segments_hit_static(p0, p1, r, blocked)
    assert np.array_equal(segments_hit_static(p0, p1, r, blocked, any_blocked=bool(blocked.any())), want)
    assert np.array_equal(discs_hit_static(p0, r, blocked, any_blocked=bool(blocked.any())),
                          discs_hit_static(p0, r, blocked))


@settings(max_examples=300, deadline=None)
@given(SEEDS)
def test_segments_hit_static_as_the_loop_over_cell_offsets(seed):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 16)), int(rng.integers(1, 16))
    blocked = rng.random((h, w)) < rng.choice([0.05, 0.2, 0.5])
    m = int(rng.integers(0, 40))
    p0 = rng.uniform(-2, max(h, w) + 2, (m, 2))
    p1 = p0 + rng.uniform(-1, 1, (m, 2)) * rng.choice([0.0, 0.5, 3.0, 10.0])
    if rng.random() < 0.3:  # on cell edges and corners: touches
        p0, p1 = np.round(p0 * 2) / 2, np.round(p1 * 2) / 2
    r = float(rng.choice([0.0, 0.25, 0.5, 1.0, 2.5]))
    assert np.array_equal(segments_hit_static(p0, p1, r, blocked), reference_segments_hit_static(p0, p1, r, blocked))
