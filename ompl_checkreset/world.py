"""Ground truth: the obstacles' true motion. Knows nothing about planning.

Obstacles move on straight segments during a step, never faster than their
speed bound (Euclidean), never overlapping a static cell or leaving the map.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.geometry import _in_bounds, discs_hit_static, point_square_dist, segments_hit_static
from ompl_checkreset.scenario import Scenario

# The paper's grid moves: the 8 compass directions plus staying put.
_DIRECTIONS = np.array(
    [[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float
)
_DIRECTIONS[5:] /= np.sqrt(2.0)

# For a 9-bit mask of valid moves (bit d: move d is valid): how many are valid, and the index of the
# j-th valid one (a table lookup instead of a cumulative sum per obstacle and step).
_MASK_BITS = (np.arange(512)[:, None] >> np.arange(9)) & 1
_MASK_COUNT = _MASK_BITS.sum(axis=1)
_MASK_PICK = np.zeros((512, 9), dtype=np.intp)
for _m in range(512):
    _idx = np.flatnonzero(_MASK_BITS[_m])
    _MASK_PICK[_m, : len(_idx)] = _idx
del _m, _idx


def spawn_obstacles(scenario: Scenario, rng: np.random.Generator, radius: float | None = None) -> NDArray[np.float64]:
    """(N, 2) initial obstacle centres: uniform over free space, clear of every start and goal.

    Raises :class:`ConfigError` (field ``obstacle_count``) if the free space
    cannot hold them after many tries.
    """
    n = scenario.obstacle_count
    # With radii that differ, every obstacle is placed as if it had the largest (conservative).
    r = scenario.obstacle_radius if radius is None else radius
    keep_out = scenario.bounding_radius + r + scenario.spawn_clearance
    # Clear of every robot's start and goal (a fleet's too; repeats change nothing).
    anchors = [scenario.start, scenario.goal] + [p for pair in scenario.robots or () for p in pair]
    out = np.empty((0, 2))
    for _ in range(200):
        if len(out) >= n:
            break
        m = 2 * (n - len(out)) + 8
        cand = np.column_stack([
            rng.uniform(r, scenario.width - r, m),
            rng.uniform(r, scenario.height - r, m),
        ])
        ok = ~discs_hit_static(cand, r, scenario.blocked)
        for anchor in anchors:
            ok &= np.hypot(*(cand - np.asarray(anchor)).T) >= keep_out
        out = np.vstack([out, cand[ok]])
    if len(out) < n:
        raise ConfigError(
            "obstacle_count",
            f"cannot place {n} obstacles of radius {r:g} in the free space at least "
            f"{scenario.spawn_clearance:g} cells clear of every start and goal; use fewer or a smaller "
            "spawn_clearance",
        )
    return out[:n].copy()


class World:
    """The true obstacle state of one episode, advanced one step at a time.

    Owns its RNG stream (derived from the episode seed by the caller).
    """

    def __init__(self, scenario: Scenario, rng: np.random.Generator):
        self.scenario = scenario
        self._rng = rng
        self.steps = 0
        # Radii and speed bounds first (drawn only for ranges), then positions.
        self.radii, self.speeds = scenario.obstacle_parameters(rng)
        # Against the static map every obstacle moves as a disc of the largest radius.
        self._wall_radius = float(self.radii.max()) if len(self.radii) else scenario.obstacle_radius
        self.positions = spawn_obstacles(scenario, rng, self._wall_radius)
        n = len(self.positions)
        angle = rng.uniform(0.0, 2.0 * np.pi, n)
        # Bounce: constant velocity at the speed bound, random heading.
        self.velocities = np.column_stack([np.cos(angle), np.sin(angle)]) * self.speeds[:, None]
        # Fixed for the episode: whether the map has any blocked cell (without, validity is the
        # free box alone and no step scans the map), and each obstacle's 9 random-walk moves.
        self._blocked = scenario.blocked
        self._has_map = bool(self._blocked.any())
        self._moves = _DIRECTIONS[None, :, :] * (self.speeds * scenario.dt)[:, None, None]  # (N, 9, 2)
        self._rows = np.arange(n)
        self._stay_is_zero = bool(np.all(self._moves[:, 0] == 0.0))  # speeds * dt finite
        h, w = self._blocked.shape
        self._box_hi = np.array([w - self._wall_radius, h - self._wall_radius])
        # Per map cell, a lower bound on the distance from any of its points to every blocked cell (the
        # distance between centres to the nearest blocked one, less two half-diagonals): a random walk
        # starting in a cell farther than its move plus its radius needs no exact test (_random_walk).
        self._clear = None
        if self._has_map and scenario.obstacle_motion == "random-walk":
            from scipy.ndimage import distance_transform_edt

            self._clear = distance_transform_edt(~self._blocked) - np.sqrt(2.0)

    def _valid(self, p0: NDArray, p1: NDArray) -> NDArray[np.bool_]:
        return ~segments_hit_static(p0, p1, self._wall_radius, self._blocked, any_blocked=self._has_map)

    def _random_walk(self, p: NDArray, cand: NDArray) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """``(valid, end_hit)``, (N, 9) each: whether each move is clear of the map, and whether a disc at
        its end meets it; exactly :func:`segments_hit_static`'s answers, in one call for the obstacles
        near a wall only (one exact call a step instead of two over all: 0.62 against 0.76 ms a step on the
        1024 x 1024 maze, same run)."""
        r = self._wall_radius
        shape = self._blocked.shape
        inside = _in_bounds(cand, r, shape)
        valid = inside & _in_bounds(p, r, shape)[:, None]
        end_hit = ~inside
        h, w = shape
        ix = np.clip(np.floor(p[:, 0]).astype(np.intp), 0, w - 1)
        iy = np.clip(np.floor(p[:, 1]).astype(np.intp), 0, h - 1)
        # Every point of a move is within speed * dt of its start (a margin far above rounding): a start
        # farther than that plus the radius from every blocked cell needs no exact test. First the cell's
        # bound, then, for the rest, the start's exact distance to the blocked cells around it.
        need = r + self.speeds * self.scenario.dt + 1e-6
        near = np.flatnonzero(~(self._clear[iy, ix] > need))
        if len(near):
            span = int(np.ceil(need[near].max())) + 1  # a cell farther than this is at least span away
            off = np.arange(-span, span + 1)
            cx = ix[near, None, None] + off[None, None, :]
            cy = iy[near, None, None] + off[None, :, None]
            cx, cy = np.broadcast_arrays(cx, cy)
            ok = (cx >= 0) & (cy >= 0) & (cx < w) & (cy < h)
            blk = np.zeros(cx.shape, dtype=bool)
            blk[ok] = self._blocked[cy[ok], cx[ok]]
            d = np.where(blk, point_square_dist(p[near, 0, None, None], p[near, 1, None, None], cx, cy), np.inf)
            near = near[~(d.reshape(len(near), -1).min(axis=1) > need[near])]
        if len(near):
            a = np.repeat(p[near], 9, axis=0)
            b = cand[near].reshape(-1, 2)
            hit = segments_hit_static(np.vstack([a, b]), np.vstack([b, b]), r, self._blocked, any_blocked=True)
            m = len(a)
            valid[near] = ~hit[:m].reshape(-1, 9)
            end_hit[near] = hit[m:].reshape(-1, 9)
        return valid, end_hit

    def step(self) -> NDArray[np.float64]:
        """Advance by ``dt``; returns the new (N, 2) positions (also in ``self.positions``)."""
        dt = self.scenario.dt
        p = self.positions
        n = len(p)
        if n == 0:
            self.steps += 1
            return p
        if self.scenario.obstacle_motion == "random-walk":
            # Uniform over the valid moves among the 9 (staying is always valid).
            cand = p[:, None, :] + self._moves
            end_hit = None
            if self._has_map:
                valid, end_hit = self._random_walk(p, cand)
            else:
                # What segments_hit_static decides without a map: both ends within the free box
                # (the comparisons of geometry._in_bounds, per coordinate).
                r = self._wall_radius
                inside = (cand >= r) & (cand <= self._box_hi)
                valid = inside[..., 0] & inside[..., 1]
                # The start of every move, p, in the box: move 0 ends at p + 0.0, which is p.
                valid &= valid[:, :1] if self._stay_is_zero else _in_bounds(p, r, self._blocked.shape)[:, None]
            valid[:, 0] = True
            # The j-th valid move with j uniform in [0, count): one draw per obstacle; the 9 bits
            # as one little-endian 16-bit mask index the tables. u * count >= 0, so the cast floors.
            mask = np.packbits(valid, axis=1, bitorder="little").view("<u2")[:, 0]
            j = (self._rng.random(n) * _MASK_COUNT[mask]).astype(np.intp)
            pick = _MASK_PICK[mask, j]
            new = cand[self._rows, pick]
            if end_hit is not None:
                # The exact disc test of each new position, computed with its move (see below).
                assert not end_hit[self._rows, pick].any()
        else:
            new = p + self.velocities * dt
            ok = self._valid(p, new)
            for i in np.flatnonzero(~ok):
                # Reflect: flip x, then y, then both; if all blocked, reverse and stay.
                for flip in ((-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)):
                    v = self.velocities[i] * flip
                    q = p[i] + v * dt
                    if self._valid(p[i : i + 1], q[None, :])[0]:
                        self.velocities[i] = v
                        new[i] = q
                        break
                else:
                    self.velocities[i] = -self.velocities[i]
                    new[i] = p[i]
        # Every new position is the end of a motion found valid (its end tested exactly for the free
        # box) or the old one, so without a map it is valid by construction. With one, the swept test
        # measures the end as p + 1.0 * (q - p), which may differ from q in the last bit: test q itself.
        if self._has_map and self.scenario.obstacle_motion != "random-walk":
            assert not discs_hit_static(new, self._wall_radius, self._blocked, any_blocked=True).any()
        self.positions = new
        self.steps += 1
        return new

    @property
    def time(self) -> float:
        """``steps * dt`` (counted, not summed, so it does not drift)."""
        return self.steps * self.scenario.dt
