"""What one robot knows about the moving obstacles: its belief, fed by checks.

The belief is every obstacle's time-inflated footprint from its last sighting,
and, with a range-limited sensor, where the obstacles it has not seen could
be. It changes only at observations (the survey at t = 0, the robot's own
checks, checks other robots share), so every scan of a timed path against it
is a pure function of the path until the next observation.

Views of the obstacles (all :class:`~validity.footprints.Footprints`):

* ``known``: every obstacle seen so far (rows in the order of ``seen_ids``).
* ``fresh``: those the latest observation saw (exact discs, reset then).
* ``lost``: seen before, missed by the own latest check and every shared
  check since: a disc, but outside what that check cleared
  (``cleared_last``), so scans test them "unless cleared"
  (:func:`validity.unseen.first_conflict_unless_cleared`).
* ``unseen``: never seen, as an arrival-time region (:mod:`validity.unseen`).

With an unlimited sensor ``fresh`` is ``known`` and the rest is empty.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import point_square_dist
from ompl_checkreset.scenario import Scenario
from ompl_checkreset.sensor import Observation, Sensor, cells_in_sight, cleared_subcells, walls_in_window
from validity.footprints import Footprints, first_conflict, segment_hit_times
from validity.unseen import UnseenRegion, first_conflict_unless_cleared, segments_clear_unless_cleared


class Belief:
    """One robot's belief about the obstacles (module docstring).

    Invariant (while obstacles keep to their speed bounds): every obstacle
    lies inside its footprint in ``known`` at every time after its last
    sighting, and every never-seen obstacle inside ``unseen``.
    """

    def __init__(self, scenario: Scenario, cells_per_unit: int):
        self.scenario = scenario
        self.cells_per_unit = cells_per_unit
        self._all: Footprints | None = None  # every obstacle; rows of the never-seen ones are placeholders
        self._seen = np.zeros(0, dtype=bool)
        self.known: Footprints | None = None
        self.fresh: Footprints | None = None
        self.lost: Footprints | None = None
        self.cleared_last: UnseenRegion | None = None  # what the own latest check cleared, for ``lost``
        self.unseen: UnseenRegion | None = None
        self.stand_reach: float | None = None  # with line of sight: how near a hidden cell may be
        self._fresh_mask = np.zeros(0, dtype=bool)
        self.observed_at = -np.inf  # the latest observation that told everything a check would
        self._last_seen: NDArray[np.float64] | None = None
        self._speeds = np.zeros(0)
        self._radii = np.zeros(0)

    # -- observations -------------------------------------------------------

    def survey(self, sensor: Sensor, robot: NDArray) -> Observation:
        """The initial view (not a check): every obstacle, or those in range with a limited sensor."""
        sc = self.scenario
        obs = sensor.survey(robot)
        self._speeds, self._radii = sensor.speeds, sensor.radii
        empty = Footprints(
            centers=np.zeros((len(sensor), 2)),
            seen_at=np.zeros(len(sensor)),
            speeds=self._speeds,
            base_radius=self._radii + sc.bounding_radius,  # a rectangle: its circumscribed disc
            shape=sc.footprint_shape,
            risk_eps=sc.risk_eps if sc.footprint == "risk" else None,
            dt=sc.dt,
        )
        self._all = empty.reset(obs.ids, obs.positions, obs.time)
        self._seen = np.zeros(len(sensor), dtype=bool)
        self.observed_at = obs.time
        if sensor.limited:
            k = self.cells_per_unit
            self.unseen = UnseenRegion.everywhere((sc.height * k, sc.width * k), k, 0.0, 0.0, len(sensor))
            if sensor.line_of_sight and sc.blocked.any():
                # One step of the fastest obstacle, both radii and the raster's discretization
                # (validity.unseen: two half-diagonals, and one more for the robot's own sub-cell).
                self.stand_reach = (sc.max_obstacle_radius + sc.bounding_radius + sc.max_obstacle_speed * sc.dt
                                    + 1.5 * np.sqrt(2.0) / k + 0.05)
        self._fold_in(obs.ids, robot, obs.time, sensor)
        return obs

    def check(self, sensor: Sensor, robot: NDArray) -> Observation:
        """A check: observe, and reset the footprints of the obstacles seen to their true size."""
        obs = sensor.check(robot)
        self._all = self._all.reset(obs.ids, obs.positions, obs.time)
        self.observed_at = obs.time
        self._fold_in(obs.ids, robot, obs.time, sensor)
        return obs

    def receive(self, obs: Observation, origin: NDArray, sensor: Sensor) -> bool:
        """A check another robot took at ``origin``; returns whether it changed anything.

        It resets the obstacles it saw, like an own check, and what it
        missed shrinks the never-seen region; it demotes none of this
        robot's own fresh sightings, so it never widens what is known. With
        an unlimited sensor it tells everything an own check now would.
        """
        if self._all is None or not len(obs.ids):
            return False
        self._all = self._all.reset(obs.ids, obs.positions, obs.time)
        self._fold_in(obs.ids, np.asarray(origin, dtype=float), obs.time, sensor, own=False)
        if not sensor.limited:
            self.observed_at = max(self.observed_at, obs.time)
        return True

    def _fold_in(self, ids: NDArray, robot: NDArray, t: float, sensor: Sensor, own: bool = True) -> None:
        """After an observation from ``robot``: which obstacles are known, and what it says of the others."""
        self._seen[ids] = True
        self._last_seen = None
        self.known = self._all if self._seen.all() else self._all.take(np.flatnonzero(self._seen))
        if own or len(self._fresh_mask) != len(self._seen):
            self._fresh_mask = np.zeros(len(self._seen), dtype=bool)
        self._fresh_mask[ids] = True
        if own:
            self.lost, self.cleared_last = None, None
        if self.unseen is None:
            self.fresh = self.known
            return
        sc = self.scenario
        k = self.cells_per_unit
        # What the observation proves about the obstacles it missed: only needed for the never-seen
        # ones and, after an own check, for the lost ones (a shared check does not demote any).
        lost = self._seen & ~self._fresh_mask
        if self.unseen.active or (own and lost.any()):
            origin, cleared = cleared_subcells(
                robot, sensor.sensor_range, sc.blocked, k, line_of_sight=sensor.line_of_sight,
                # The world moves every obstacle as a disc of the largest radius clear of the map.
                walls_clear=sc.max_obstacle_radius > 0,
            )
            passable = None
            if sc.blocked.any() and sc.max_obstacle_radius > 0:
                passable = ~walls_in_window(sc.blocked, origin, cleared.shape, k)

            def region(prior: UnseenRegion, who: NDArray[np.bool_]) -> UnseenRegion:
                n = int(who.sum())
                speed = float(self._speeds[who].max()) if n else 0.0
                radius = float(self._radii[who].max()) + sc.bounding_radius if n else 0.0
                return prior.observe(t, cleared, origin, count=n, speed=speed, base_radius=radius,
                                     passable=passable)

            if self.unseen.active:
                self.unseen = region(self.unseen, ~self._seen)
            if own and lost.any():
                blank = UnseenRegion.everywhere(self.unseen.arrival.shape, k, 0.0, 0.0, int(lost.sum()))
                self.cleared_last = region(blank, lost)
        if lost.any():
            # Lost: seen before, missed by the own latest check and by every shared check since (each of
            # them outside ``cleared_last``; a subset of the obstacles that region was made for).
            self.fresh = self._all.take(np.flatnonzero(self._fresh_mask))
            self.lost = self._all.take(np.flatnonzero(lost))
        else:
            self.fresh, self.lost = self.known, None

    # -- what is known --------------------------------------------------------

    @property
    def ready(self) -> bool:
        """Whether the survey has happened."""
        return self._all is not None

    @property
    def seen_ids(self) -> NDArray[np.int64]:
        """Indices of the obstacles seen so far."""
        return np.flatnonzero(self._seen)

    @property
    def last_seen(self) -> NDArray[np.float64] | None:
        """(N,) time of each obstacle's last sighting, ``nan`` if never seen (``None`` before the survey).

        The same array object until the next observation (callers may cache on it).
        """
        if self._all is None:
            return None
        if self._last_seen is None:
            self._last_seen = np.where(self._seen, self._all.seen_at, np.nan)
            self._last_seen.setflags(write=False)
        return self._last_seen

    @property
    def speeds(self) -> NDArray[np.float64]:
        return self._speeds

    @property
    def radii(self) -> NDArray[np.float64]:
        return self._radii

    # -- scans ----------------------------------------------------------------

    def path_conflict(self, knots: NDArray, times: NDArray) -> float:
        """First time any footprint or unseen obstacle could meet a timed path (``inf``: never)."""
        c = first_conflict(knots, times, self.fresh)
        out = np.inf if c is None else c.time
        if self.unseen is not None:
            out = min(out, self.unseen.first_conflict_time(knots, times))
        if self.lost is not None:
            out = min(out, first_conflict_unless_cleared(self.lost, self.cleared_last, knots, times))
        return out

    def conflict_of(self, knots: NDArray, times: NDArray, partial: bool) -> float:
        """First conflict time of a timed plan, with the open-ended hold at its end unless it is ``partial``."""
        if not partial:
            knots = np.vstack([knots, knots[-1:]])
            times = np.append(times, np.inf)
        return self.path_conflict(knots, times)

    def segments_clear(self, starts: NDArray, ends: NDArray, t0: float, t1: float) -> NDArray[np.bool_]:
        """(M,) whether each straight motion ``starts -> ends`` over ``[t0, t1]`` is clear of every footprint,
        lost obstacle and the unseen region."""
        hit, _ = segment_hit_times(starts, ends, t0, t1, self.fresh)
        ok = ~np.isfinite(hit).any(axis=1)
        if self.unseen is not None:
            ok &= self.unseen.segments_clear(starts, ends, t0, t1)
        if self.lost is not None:
            ok &= segments_clear_unless_cleared(self.lost, self.cleared_last, starts, ends, t0, t1)
        return ok

    def clearance(self, points: NDArray, t: float) -> NDArray[np.float64]:
        """(M,) how far each point is from every known footprint and from the unseen region at ``t``, cells."""
        clear = self.known.clearance(points, t)
        if self.unseen is not None and self.unseen.active:
            slack = (self.unseen.arrival_at(points) - t) / self.unseen.slope
            clear = np.minimum(clear, slack)
        return clear

    def standable(self, points: NDArray) -> NDArray[np.bool_]:
        """(M,) whether a check at each point would see every cell an unseen obstacle could reach it from
        within one step (docs/concepts.md, "Limited sensor range").

        Only line of sight makes this a question: a range-only check clears
        a disc about the robot. With occlusion, a corner can hide a cell
        within reach; a robot that stopped there could find no safe move, so
        it never steps there. The robot therefore always stands where
        staying put is safe after a check.
        """
        out = np.ones(len(points), dtype=bool)
        if self.stand_reach is None or not self.unseen.active:
            return out
        sc = self.scenario
        h, w = sc.blocked.shape
        reach = self.stand_reach
        span = int(np.ceil(reach)) + 1
        for i, p in enumerate(points):
            x0, x1 = max(0, int(p[0]) - span), min(w, int(p[0]) + span + 1)
            y0, y1 = max(0, int(p[1]) - span), min(h, int(p[1]) + span + 1)
            cy, cx = np.mgrid[y0:y1, x0:x1]
            cy, cx = cy.ravel(), cx.ravel()
            near = (point_square_dist(p[0], p[1], cx, cy) <= reach) & ~sc.blocked[cy, cx]
            if near.any():
                out[i] = bool(cells_in_sight(p, np.column_stack([cx[near], cy[near]]), sc.blocked).all())
        return out
