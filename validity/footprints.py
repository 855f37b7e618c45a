"""Time-inflated footprints of obstacles and the first conflict on a timed path.

Geometry convention: continuous ``(x, y)`` in cell units, arrays of points are
``(M, 2)`` with column 0 = x and column 1 = y.

An obstacle ``i`` last seen at ``centers[i]`` at time ``seen_at[i]`` with speed
bound ``speeds[i]`` can be, at time ``t``, anywhere within
``speeds[i] * (t - seen_at[i])`` of that point. The robot (radius ``r_r``)
touches the obstacle (radius ``r_o``) only if its centre is closer than
``r_o + r_r`` to the obstacle's centre. The *footprint* at time ``t`` is
therefore the set of robot centres within

    R_i(t) = base_radius[i] + speeds[i] * max(0, t - seen_at[i])

of ``centers[i]``, with ``base_radius = r_o + r_r``: a Euclidean disc
(``shape="disc"``, tight for a Euclidean speed bound) or the square of
half-side ``R_i(t)`` (``shape="square"``, the source paper's ``grow_obst``;
it contains the disc, so it is conservative).

With a risk model (``risk_eps`` and ``dt``, ``footprint = risk``, for the
world's ``random-walk`` obstacles; :mod:`validity.risk`) the growth is the
smaller of the worst case and a radius the walk exceeds with probability at
most ``risk_eps``:

    R_i(t) = base_radius[i] + min(speeds[i] * tau, L_i * (T[ceil(tau / dt - 1e-9)] + 1e-9))

with ``tau = max(0, t - seen_at[i])``, ``L_i = speeds[i] * dt`` the step
length and ``T[n] = validity.risk.random_walk_radius(n, 1.0, risk_eps)``. The step
count is rounded up (the ``1e-9`` steps of slack cover rounding of ``tau /
dt`` at step boundaries: the obstacle moves at most ``L_i * 1e-9`` in that
time). The containment claim below then holds per obstacle and instant with
probability at least ``1 - risk_eps`` instead of surely.

Every safety claim of the project rests on: *the true obstacle's collision
envelope at time t lies inside its footprint at time t* whenever the obstacle
keeps to its speed bound. ``tests/validity`` checks it by property tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from validity.risk import unit_radii, unit_radius_table

SHAPES = ("disc", "square")

# Time tolerance for "at or before"; robot and obstacles move O(1) cells per
# unit time, so this is far below a cell.
_EPS = 1e-9
# Risk footprints: slack, in steps, on the rounded-up step count (see the module docstring).
_STEP_TOL = 1e-9
# Open-ended holds are searched this many steps past the sighting (longer than any episode).
_HOLD_STEPS = 8192


@dataclass(frozen=True)
class Footprints:
    """The belief about N obstacles as time-inflated footprints.

    Attributes:
        centers: (N, 2) last seen positions, cells.
        seen_at: (N,) time of the last sighting, time units.
        speeds: (N,) speed bounds, cells per time unit (Euclidean).
        base_radius: (N,) obstacle radius + robot radius, cells.
        shape: ``"disc"`` or ``"square"``.
        risk_eps: ``None`` (worst case) or the risk model's exceedance
            probability in (0, 1): footprints of the random walk's
            ``(1 - risk_eps)`` region (module docstring). The square of a
            risk footprint contains its disc, so both shapes are sound.
        dt: duration of one obstacle step (the world's ``dt``), time units;
            required with ``risk_eps``, ignored without.
    """

    centers: NDArray[np.float64]
    seen_at: NDArray[np.float64]
    speeds: NDArray[np.float64]
    base_radius: NDArray[np.float64]
    shape: str = "disc"
    risk_eps: float | None = None
    dt: float | None = None

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"shape: must be one of {', '.join(SHAPES)}, got {self.shape!r}")
        n = len(self.centers)
        c = np.asarray(self.centers, dtype=float).reshape(n, 2)
        object.__setattr__(self, "centers", c)
        for name in ("seen_at", "speeds", "base_radius"):
            a = np.broadcast_to(np.asarray(getattr(self, name), dtype=float), (n,)).copy()
            object.__setattr__(self, name, a)
        if np.any(self.speeds < 0) or np.any(self.base_radius < 0):
            raise ValueError("speeds and base_radius must be non-negative")
        if self.risk_eps is not None:
            eps = float(self.risk_eps)
            if not 0.0 < eps < 1.0:
                raise ValueError(f"risk_eps: must be in (0, 1) or None, got {self.risk_eps!r}")
            if self.dt is None or not (np.isfinite(self.dt) and self.dt > 0):
                raise ValueError(f"dt: risk footprints need a positive step duration, got {self.dt!r}")
            object.__setattr__(self, "risk_eps", eps)
            object.__setattr__(self, "dt", float(self.dt))

    def __len__(self) -> int:
        return len(self.centers)

    def _radius(self, t: ArrayLike) -> NDArray[np.float64]:
        """Radii at times ``t`` broadcast against the (N,) obstacle axis (last axis)."""
        grow = self.speeds * np.maximum(0.0, t - self.seen_at)
        if self.risk_eps is None:
            return self.base_radius + grow
        tau = np.maximum(0.0, t - self.seen_at)
        steps = np.maximum(0, np.ceil(tau / self.dt - _STEP_TOL)).astype(np.int64)
        risk = (self.speeds * self.dt) * (unit_radii(self.risk_eps, steps) + _STEP_TOL)
        return self.base_radius + np.minimum(grow, risk)

    def _risk_envelope(self, ta: NDArray, tb: NDArray, ids: NDArray) -> tuple[NDArray, NDArray]:
        """``(r0, v)``: an affine ``r0 + v (t - ta) >= radius(t)`` of obstacle ``ids`` for ``t <= tb``.

        For ``ta >= seen_at``; the worst case, the other affine upper bound,
        is applied by the caller. With ``n`` the steps since the sighting,
        ``L`` the step length and ``T`` the unit table (non-decreasing and
        concave), the risk growth ``L (T[ceil n] + tol)`` is a step function
        of ``n`` below both of these lines; the one with the smaller mean
        over ``[ta, tb]`` is returned:

        1. the constant ``L (T[J] + tol)``, ``J`` the step count at ``tb``
           (the step function is non-decreasing);
        2. the line through the corner ``(j - 1, T[j])`` of slope
           ``T[j + 1] - T[j]``, ``j`` the step in progress at the midpoint of
           ``[ta, tb]``: as ``T`` is concave it passes above every corner
           ``(i - 1, T[i])``, hence above the step function for all ``n >= 0``.

        A segment within one step gets the constant, exact on it but at its
        opening instant.
        """
        dt = self.dt
        seen, speeds = self.seen_at[ids], self.speeds[ids]
        na = np.maximum(0.0, ta - seen) / dt
        nb = np.maximum(na, (tb - seen) / dt)
        mid = 0.5 * (na + nb)
        jb = np.maximum(0, np.ceil(nb - _STEP_TOL)).astype(np.int64)
        jm = np.floor(mid).astype(np.int64) + 1
        tj, tj1, a_const = unit_radii(self.risk_eps, np.stack([jm, jm + 1, jb]))
        slope = tj1 - tj
        a_const = a_const + _STEP_TOL
        a_line = tj + _STEP_TOL + slope * (na - (jm - 1))
        line = a_line + slope * (mid - na) < a_const
        r0 = self.base_radius[ids] + (speeds * dt) * np.where(line, a_line, a_const)
        return r0, np.where(line, speeds * slope, 0.0)

    def radii(self, t: float) -> NDArray[np.float64]:
        """(N,) footprint radius (disc) or half-side (square) at time ``t``."""
        return self._radius(t)

    def distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """(M, N) distance from each point to each centre in the shape's metric.

        Euclidean for discs, Chebyshev for squares.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        d = p[:, None, :] - self.centers[None, :, :]
        if self.shape == "disc":
            return np.hypot(d[..., 0], d[..., 1])
        return np.max(np.abs(d), axis=-1)

    def clearance(self, points: ArrayLike, times: ArrayLike) -> NDArray[np.float64]:
        """(M,) distance from each point, at its time, to the nearest footprint.

        Negative inside a footprint, ``inf`` when there are no obstacles.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        t = np.broadcast_to(np.asarray(times, dtype=float), (len(p),))
        if len(self) == 0:
            return np.full(len(p), np.inf)
        return np.min(self.distance(p) - self._radius(t[:, None]), axis=1)

    def covers(self, points: ArrayLike, times: ArrayLike) -> NDArray[np.bool_]:
        """(M,) whether any footprint, inflated to the point's time, covers the point.

        Closed sets: a point on the boundary counts as covered.
        """
        return self.clearance(points, times) <= 0.0

    def reset(self, ids: ArrayLike, positions: ArrayLike, t: float) -> Footprints:
        """A copy with obstacles ``ids`` seen at ``positions`` at time ``t``."""
        ids = np.asarray(ids, dtype=int)
        centers = self.centers.copy()
        seen_at = self.seen_at.copy()
        centers[ids] = np.asarray(positions, dtype=float).reshape(-1, 2)
        seen_at[ids] = t
        return Footprints(centers, seen_at, self.speeds, self.base_radius, self.shape, self.risk_eps, self.dt)

    def take(self, ids: ArrayLike) -> Footprints:
        """The footprints of obstacles ``ids`` only (rows in that order)."""
        ids = np.asarray(ids, dtype=int)
        return Footprints(self.centers[ids], self.seen_at[ids], self.speeds[ids], self.base_radius[ids],
                          self.shape, self.risk_eps, self.dt)


@dataclass(frozen=True)
class Conflict:
    """The first point of a timed path that a footprint could cover.

    Attributes:
        time: when the robot would be there.
        point: (2,) where, cells.
        segment: index ``k`` of the path segment ``path[k] -> path[k+1]``
            (``0`` for a one-point path).
        obstacle: index of the footprint.
    """

    time: float
    point: NDArray[np.float64]
    segment: int
    obstacle: int


def _earliest_disc(d, u, r0, v, dur):
    """Earliest s in [0, dur] with |d + u s| <= r0 + v s, else inf (broadcast).

    Squaring is exact because r0 + v s >= 0: the set is
    A s^2 + B s + C <= 0 with A = |u|^2 - v^2, B = 2(d.u - r0 v), C = |d|^2 - r0^2.
    """
    a = np.sum(u * u, axis=-1) - v * v
    b = 2.0 * (np.sum(d * u, axis=-1) - r0 * v)
    c = np.sum(d * d, axis=-1) - r0 * r0
    out = np.full(np.broadcast(a, b, c, dur).shape, np.inf)
    inside = c <= 0.0
    out[inside] = 0.0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # inf results are filtered below
        disc = b * b - 4.0 * a * c
        # Numerically stable roots q/a and c/q (no cancellation when |a| is
        # tiny, i.e. robot and obstacle speeds nearly equal). For a > 0 the
        # entry time is the smaller root; for a < 0 the positive one (the
        # product of the roots, c/a, is negative).
        q = -0.5 * (b + np.where(b >= 0.0, 1.0, -1.0) * np.sqrt(np.maximum(disc, 0.0)))
        r1, r2 = q / a, c / q
        root = np.where(a > 0, np.minimum(r1, r2), np.maximum(r1, r2))
        lin = -c / b  # a == 0: b s + c <= 0 needs b < 0
    quad = ~inside & (np.abs(a) > 1e-12) & (disc >= 0.0) & (root >= 0.0)
    out[quad] = root[quad]
    linear = ~inside & (np.abs(a) <= 1e-12) & (b < 0.0)
    out[linear] = lin[linear]
    out[out > dur + _EPS] = np.inf
    return out


def _earliest_square(d, u, r0, v, dur):
    """Earliest s in [0, dur] with |d_k + u_k s| <= r0 + v s for k = x, y."""
    lo = np.zeros(np.broadcast(d[..., 0], dur).shape)
    hi = np.broadcast_to(np.asarray(dur, dtype=float), lo.shape).copy()
    # Each axis gives two linear constraints  g s <= h  with
    # (u - v) s <= r0 - d  and  (-u - v) s <= r0 + d.
    for k in range(2):
        for g, h in ((u[..., k] - v, r0 - d[..., k]), (-u[..., k] - v, r0 + d[..., k])):
            g, h = np.broadcast_arrays(g, h)
            # Tiny |g| overflows to inf; those entries are masked out below.
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                bound = h / g
            pos = g > 1e-12
            neg = g < -1e-12
            zero = ~pos & ~neg
            hi = np.where(pos, np.minimum(hi, bound), hi)
            lo = np.where(neg, np.maximum(lo, bound), lo)
            # g == 0: constraint is h >= 0 for all s
            lo = np.where(zero & (h < 0), np.inf, lo)
    return np.where(lo <= hi + _EPS, lo, np.inf)


def _span_disc(d, u, r0, v, dur):
    """``(entry, exit)``: first and last s in [0, dur] with |d + u s| <= r0 + v s (broadcast).

    ``entry`` is ``inf`` where there is none, as in :func:`_earliest_disc`.
    For ``r0 + v s >= 0`` on [0, dur] the covered set is an interval, as
    ``|d + u s| - r0 - v s`` is convex in s; ``exit`` errs late (by
    ``_EPS``, safe for an intersection of such sets) and means something
    only where ``entry`` is finite.
    """
    ux, uy, dx, dy = u[..., 0], u[..., 1], d[..., 0], d[..., 1]
    a = (ux * ux + uy * uy) - v * v
    b = 2.0 * ((dx * ux + dy * uy) - r0 * v)
    c = (dx * dx + dy * dy) - r0 * r0
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4.0 * a * c
        q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
        r1, r2 = q / a, c / q
        lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
        lin = -c / b
        q_end = (a * dur + b) * dur + c
    quad = np.abs(a) > 1e-12
    # Entry: inside at 0; else the smaller root (a > 0) or the positive one
    # (a < 0, roots of opposite signs); a == 0: b s + c <= 0 needs b < 0.
    root = np.where(a > 0, lo, hi)
    entry = np.where(quad, np.where((disc >= 0.0) & (root >= 0.0), root, np.inf), np.where(b < 0.0, lin, np.inf))
    entry = np.where(c <= 0.0, 0.0, entry)
    entry = np.where(entry > dur + _EPS, np.inf, entry)
    # Exit: dur if covered then; else where the set ends (a > 0: the larger
    # root; a == 0, b > 0: -c / b); a < 0 cannot leave (dur, safe).
    leave = np.where(quad, np.where((a > 0) & np.isfinite(hi), hi, dur), np.where(b > 0.0, lin, dur))
    return entry, np.where(q_end <= 0.0, dur, leave) + _EPS


def _span_square(d, u, r0, v, dur):
    """``(entry, exit)`` as :func:`_span_disc`, for the square: 4 linear constraints ``g s <= h``."""
    ux, uy, dx, dy = u[..., 0], u[..., 1], d[..., 0], d[..., 1]
    g = np.stack(np.broadcast_arrays(ux - v, -ux - v, uy - v, -uy - v))
    h = np.stack(np.broadcast_arrays(r0 - dx, r0 + dx, r0 - dy, r0 + dy))
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = h / g
    pos = g > 1e-12
    neg = g < -1e-12
    hi = np.minimum(dur, np.min(np.where(pos, bound, np.inf), axis=0))
    lo = np.maximum(0.0, np.max(np.where(neg, bound, 0.0), axis=0))
    lo = np.where(np.any(~pos & ~neg & (h < 0), axis=0), np.inf, lo)  # g == 0: needs h >= 0
    return np.where(lo <= hi + _EPS, lo, np.inf), hi + _EPS


def segment_hit_times(
    p0: ArrayLike, p1: ArrayLike, t0: ArrayLike, t1: ArrayLike, footprints: Footprints
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Earliest time each footprint covers each straight timed segment, exactly (worst case).

    Segment ``i`` goes from ``p0[i]`` at ``t0[i]`` to ``p1[i]`` at ``t1[i]`` at
    constant velocity (a zero-duration segment that moves is swept at its one
    instant). Returns ``(hit_time (S, N), lam (S, N))``: ``inf`` where footprint
    ``j`` never covers segment ``i``; ``lam`` is the covered fraction along a
    zero-duration segment (0 elsewhere).

    Risk footprints (``footprints.risk_eps``) are conservative instead: after
    the sighting, the radius on a segment is bounded above by the smaller of
    two affine functions, the worst case and a risk line
    (:meth:`Footprints._risk_envelope`). Against an affine radius the
    covered times form an interval (the clearance is convex in time), so the
    covered times under the smaller radius are the intersection of two
    intervals: its start is the reported hit. A reported time is therefore
    never later than the true earliest cover, no cover is missed, and never
    earlier than the worst case's. A hit may be reported where the true
    (step-function) radius just misses: on a segment within one step the
    bound is exact except at the step's opening instant; on longer ones it
    exceeds the true radius by up to about one step's growth plus the gap
    between the radius and its tangent at the segment's midpoint (small
    while the segment is short against the time since the sighting). Only
    the pairs that the worst case hits are refined, so the cost over the
    worst case is proportional to those.
    """
    p0 = np.asarray(p0, dtype=float).reshape(-1, 2)
    p1 = np.asarray(p1, dtype=float).reshape(-1, 2)
    t0 = np.broadcast_to(np.asarray(t0, dtype=float), (len(p0),))
    t1 = np.broadcast_to(np.asarray(t1, dtype=float), (len(p0),))
    dur = t1 - t0
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(dur[:, None] > 0, (p1 - p0) / dur[:, None], 0.0)  # (S, 2)
    earliest = _earliest_disc if footprints.shape == "disc" else _earliest_square
    seen = footprints.seen_at[None, :]
    v = footprints.speeds[None, :]
    base = footprints.base_radius[None, :]
    # Each segment in two parts, so the radius is affine in time on each:
    # before the sighting (constant base radius), then growing from it.
    split = np.clip(seen - t0[:, None], 0.0, dur[:, None])  # (S, N)
    d_a = p0[:, None, :] - footprints.centers[None, :, :]  # (S, N, 2)
    uu = np.broadcast_to(u[:, None, :], d_a.shape)
    s_a = earliest(d_a, uu, base, np.zeros_like(v), split)
    s_a = np.where(split > 0, s_a, np.inf)
    d_b = d_a + uu * split[..., None]
    r_b = base + v * np.maximum(0.0, t0[:, None] + split - seen)
    s_b = split + earliest(d_b, uu, r_b, v, dur[:, None] - split)
    if footprints.risk_eps is not None:
        # Risk radius <= min(worst case, risk line): covered times are the
        # intersection of the two intervals, inside the worst case's, so
        # only the pairs the worst case hits need a second look.
        hit = np.nonzero(np.isfinite(s_b) & np.isfinite(dur)[:, None])
        held = np.nonzero(np.isfinite(s_b) & ~np.isfinite(dur)[:, None])
        if held[0].size:
            # An open-ended hold (a point, forever): the first step count whose
            # risk radius reaches the point, searched up to _HOLD_STEPS after the
            # sighting (beyond that the hit is reported there: early, so sound).
            table = unit_radius_table(footprints.risk_eps, _HOLD_STEPS)
            ids = held[1]
            step_len = footprints.speeds[ids] * footprints.dt
            need = np.where(step_len > 0, (footprints.distance(p0[held[0]]).reshape(-1, len(footprints))[
                np.arange(len(ids)), ids] - footprints.base_radius[ids]) / np.where(step_len > 0, step_len, 1.0)
                - _STEP_TOL, np.inf)
            m = np.searchsorted(table, need, side="left").astype(float)
            m = np.where(need <= 0, 0.0, m)
            # The radius is T[m] once more than m - 1 steps have passed.
            t_risk = footprints.seen_at[ids] + np.maximum(0.0, m - 1) * footprints.dt
            s_b[held] = np.maximum(s_b[held], t_risk - t0[held[0]])
        if hit[0].size:
            span = _span_disc if footprints.shape == "disc" else _span_square
            sp = split[hit]
            ta = t0[hit[0]] + sp
            dur_h = dur[hit[0]] - sp
            r_e, v_e = footprints._risk_envelope(ta, t1[hit[0]], hit[1])
            # Both radii at once, stacked on a leading axis of length 2.
            entry, leave = span(d_b[hit], uu[hit], np.stack([r_b[hit], r_e]), np.stack([v[0, hit[1]], v_e]), dur_h)
            entry, leave = entry.max(axis=0), leave.min(axis=0)
            s_b[hit] = sp + np.where(entry <= leave, entry, np.inf)
    hit_time = t0[:, None] + np.minimum(s_a, s_b)  # (S, N); inf where none
    # A zero-duration segment that moves is swept at its one instant: solve
    # for the first covered fraction lam in [0, 1] along it, radius frozen.
    lam = np.zeros(hit_time.shape)
    jump = np.flatnonzero((dur <= 0) & np.any(p1 != p0, axis=1))
    if jump.size:
        w = np.broadcast_to((p1 - p0)[jump, None, :], d_a[jump].shape)
        r_now = footprints._radius(t0[jump, None])
        lam_j = earliest(d_a[jump], w, r_now, np.zeros_like(v), np.ones((jump.size, 1)))
        lam[jump] = np.where(np.isfinite(lam_j), lam_j, 0.0)
        hit_time[jump] = np.where(np.isfinite(lam_j), t0[jump, None], np.inf)
    return hit_time, lam


def first_conflict(
    path: ArrayLike, arrival_times: ArrayLike, footprints: Footprints
) -> Conflict | None:
    """The first point of a timed path that a footprint could cover, or ``None``.

    The robot moves on straight segments at constant velocity between
    consecutive vertices ``path[k]`` (reached at ``arrival_times[k]``), so the
    test is exact in continuous time, between vertices too. A point is in
    conflict if a footprint inflated to the robot's time at that point covers
    it (boundary included).

    Args:
        path: (M, 2) vertices, cells; M >= 1.
        arrival_times: (M,) non-decreasing times of the vertices.
        footprints: the belief.
    """
    p = np.asarray(path, dtype=float).reshape(-1, 2)
    t = np.asarray(arrival_times, dtype=float).reshape(-1)
    if len(p) != len(t) or len(p) == 0:
        raise ValueError("path and arrival_times must have the same non-zero length")
    if np.any(np.diff(t) < 0):
        raise ValueError("arrival_times must be non-decreasing")
    if len(footprints) == 0:
        return None
    if len(p) == 1:
        p = np.vstack([p, p])
        t = np.concatenate([t, t])
    p0, p1 = p[:-1], p[1:]
    t0, dur = t[:-1], np.diff(t)
    hit_time, lam = segment_hit_times(p0, p1, t0, t[1:], footprints)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(dur[:, None] > 0, (p1 - p0) / dur[:, None], 0.0)
    if not np.isfinite(hit_time).any():
        return None
    seg, obs = np.unravel_index(np.argmin(hit_time), hit_time.shape)
    when = float(hit_time[seg, obs])
    point = p0[seg] + u[seg] * (when - t0[seg]) + lam[seg, obs] * (p1[seg] - p0[seg]) * (dur[seg] <= 0)
    return Conflict(time=when, point=point, segment=int(seg), obstacle=int(obs))
