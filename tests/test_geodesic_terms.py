"""The arrival bounds kept as terms (``validity.geodesic``) equal, bit for bit, the dense rasters folded by
maxima that they replace (a copy of that implementation is the reference here)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ompl_checkreset import maps
from validity.geodesic import ObstacleArrival

_FAR = np.iinfo(np.int32).max


class DenseArrival:
    """The dense implementation: one raster per obstacle, every bound folded in by a maximum."""

    def __init__(self, blocked, k, speeds, base_radius):
        self.k, self.h = k, 1.0 / k
        self.passable = np.repeat(np.repeat(~blocked, k, 0), k, 1)
        self._cost = self.passable.astype(np.int8)
        rows, cols = self.passable.shape
        self.speeds = np.maximum(np.asarray(speeds, dtype=float), 1e-6)
        self.base_radius = np.asarray(base_radius, dtype=float)
        n = len(self.speeds)
        self.arrival = np.full((n, rows, cols), -np.inf)
        self.centers = np.full((n, 2), np.nan)
        self.seen_at = np.full(n, np.nan)
        self._cover = np.zeros(n)
        self._lo_x, self._lo_y = np.arange(cols) * self.h, np.arange(rows) * self.h

    def sight(self, ids, centers, times):
        h = self.h
        for i, c, t in zip(ids, np.asarray(centers, float).reshape(-1, 2), np.broadcast_to(times, len(ids)),
                           strict=True):
            if self.seen_at[i] == t and np.array_equal(self.centers[i], c):
                continue
            dx = np.maximum(0.0, np.maximum(self._lo_x - c[0], c[0] - (self._lo_x + h)))
            dy = np.maximum(0.0, np.maximum(self._lo_y - c[1], c[1] - (self._lo_y + h)))
            d = np.hypot(dy[:, None], dx[None, :])
            np.maximum(self.arrival[i], t + (d - self.base_radius[i]) / self.speeds[i], out=self.arrival[i])
            self.centers[i], self.seen_at[i], self._cover[i] = c, t, 0.0

    def _fold(self, i, reach):
        import tcod.path

        k, h = self.k, self.h
        rows, cols = self.passable.shape
        c = self.centers[i]
        box = int(math.ceil(reach * k)) + 2
        xs = {int(math.floor(c[0] * k - 1e-9)), int(math.floor(c[0] * k + 1e-9))}
        ys = {int(math.floor(c[1] * k - 1e-9)), int(math.floor(c[1] * k + 1e-9))}
        cx, cy = int(math.floor(c[0] * k)), int(math.floor(c[1] * k))
        r0, r1, c0, c1 = max(0, cy - box), min(rows, cy + box + 1), max(0, cx - box), min(cols, cx + box + 1)
        dist = np.full((r1 - r0, c1 - c0), _FAR, dtype=np.int32)
        src = False
        for y in ys:
            for x in xs:
                if r0 <= y < r1 and c0 <= x < c1 and self.passable[y, x]:
                    dist[y - r0, x - c0] = 0
                    src = True
        if not src:
            self._cover[i] = np.inf
            return
        tcod.path.dijkstra2d(dist, self._cost[r0:r1, c0:c1], 1, 1, out=dist)
        geo = (np.minimum(dist, box + 1).astype(float) - 1.0) * h
        bound = self.seen_at[i] + (geo - self.base_radius[i]) / self.speeds[i]
        win, free = self.arrival[i, r0:r1, c0:c1], self.passable[r0:r1, c0:c1]
        win[free] = np.maximum(win[free], bound[free])
        self._cover[i] = box * h

    def window(self, r0, r1, c0, c1, t_end):
        out = np.full((r1 - r0, c1 - c0), np.inf)
        for i in np.flatnonzero(np.isfinite(self.seen_at)):
            part = self.arrival[i, r0:r1, c0:c1]
            if (part < t_end).any():
                need = self.speeds[i] * (t_end - self.seen_at[i]) + self.base_radius[i] + 2.0 * self.h
                if need > self._cover[i]:
                    self._fold(i, max(need * 1.5, 4.0))
                    part = self.arrival[i, r0:r1, c0:c1]
            out = np.minimum(out, part)
        return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(1, 4), events=st.integers(3, 25),
       violate=st.booleans(), size=st.sampled_from([(20, 16), (48, 40)]))
def test_terms_equal_the_dense_rasters(seed, n, events, violate, size):
    rng = np.random.default_rng(seed)
    # The larger map: geodesic boxes smaller than the map, so older folds merge into newer ones or stay apart
    # (ObstacleArrival widens a fold's domain to multiples of 8 sub-cells: beyond the box the Euclidean
    # bound is already the larger, so the values are the dense rasters' all the same).
    blocked = maps.maze(size[0], size[1], seed % 97, corridor=2, wall=1)
    k = 2
    speeds = rng.uniform(0.2, 0.8, n)
    radii = rng.uniform(0.5, 1.2, n)
    lazy, dense = ObstacleArrival(blocked, k, speeds, radii), DenseArrival(blocked, k, speeds, radii)
    free = np.argwhere(~blocked)
    pos = (free[rng.integers(len(free), size=n)][:, ::-1] + 0.5).astype(float)
    t = 0.0
    floor = rng.uniform(-5, 40, (blocked.shape[0] * k, blocked.shape[1] * k))
    for e in range(events):
        t += float(rng.choice([1.0, 2.0, 5.0]))
        # Obstacles move within their bound (or, sometimes, break it: the terms must still agree).
        step = rng.normal(size=(n, 2))
        step *= (speeds * t if violate and rng.random() < 0.3 else speeds * rng.uniform(0, 1, n))[:, None] / \
            np.maximum(np.linalg.norm(step, axis=1), 1e-9)[:, None]
        pos = np.clip(pos + step, 0.1, np.array(blocked.shape[::-1]) - 0.1)
        ids = np.flatnonzero(rng.random(n) < 0.7)
        if e == 1 and len(ids):
            first = ids[~np.isfinite(lazy.seen_at[ids])]
            lazy.raise_to(first, floor)
            dense.arrival[first] = np.maximum(dense.arrival[first], floor)
        lazy.sight(ids, pos[ids], t)
        dense.sight(ids, pos[ids], t)
        rows, cols = lazy.passable.shape
        r0, c0 = int(rng.integers(0, rows - 1)), int(rng.integers(0, cols - 1))
        r1, c1 = int(rng.integers(r0 + 1, rows + 1)), int(rng.integers(c0 + 1, cols + 1))
        t_end = t + float(rng.uniform(0, 30))
        _assert_same_until(lazy.window(r0, r1, c0, c1, t_end), dense.window(r0, r1, c0, c1, t_end), t_end)
    _assert_same_until(lazy.window(0, rows, 0, cols, t + 50), dense.window(0, rows, 0, cols, t + 50), t + 50)


def _assert_same_until(got: np.ndarray, want: np.ndarray, t_end: float) -> None:
    """Bit for bit where the bound is at most ``t_end`` (what a query up to ``t_end`` reads); above it,
    ``window`` may give ``inf`` for an obstacle too far to matter."""
    early = want <= t_end
    assert np.array_equal(got[early], want[early])
    assert (got[~early] > t_end).all()
