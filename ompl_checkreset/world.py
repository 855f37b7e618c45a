"""Ground truth: the obstacles' true motion. Knows nothing about planning.

Obstacles move on straight segments during a step, never faster than their
speed bound (Euclidean), never overlapping a static cell or leaving the map.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.geometry import WallClearance, _in_bounds, discs_hit_static, segments_hit_static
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
        # The exact static test, skipped for motions far from every wall (on a 1024 x 1024 maze it was
        # 1.8 ms of every step): the same answers, so the same draws.
        self._walls = WallClearance(self._blocked) if self._has_map else None

    def _valid(self, p0: NDArray, p1: NDArray) -> NDArray[np.bool_]:
        if self._walls is not None:
            return ~self._walls.segments_hit(p0, p1, self._wall_radius)
        return ~segments_hit_static(p0, p1, self._wall_radius, self._blocked, any_blocked=self._has_map)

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
            if self._has_map:
                valid = self._valid(np.repeat(p, 9, axis=0), cand.reshape(-1, 2)).reshape(n, 9)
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
            new = cand[self._rows, _MASK_PICK[mask, j]]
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
        if self._has_map:
            assert not self._walls.segments_hit(new, new, self._wall_radius).any()
        self.positions = new
        self.steps += 1
        return new

    @property
    def time(self) -> float:
        """``steps * dt`` (counted, not summed, so it does not drift)."""
        return self.steps * self.scenario.dt
