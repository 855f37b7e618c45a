"""Robot models that cannot turn on the spot: their parameters, their curves, and what a step may do.

What the robot models of issue 19 share (the loop: :mod:`ompl_checkreset.policies.curved`):

* :class:`RobotModel`: ``disc`` (today's robot: any direction at up to its
  speed), ``car`` (forward only, a minimum turning radius: Dubins curves),
  ``reeds-shepp`` (forward and reverse, the same radius) and ``diff-drive``
  (a unicycle: linear speed in ``[0, v_max]``, angular speed bounded; it may
  turn in place).
* :func:`arc_end`, :func:`arc_ends`: where an arc of constant curvature
  takes a pose (the fallback's and the escapes' moves).
* :func:`sample_curve`: an OMPL Dubins or Reeds-Shepp curve between two poses
  as poses at arc-length spacing at most ``ds``.
* :func:`swept_margin`: how much a disc test at those samples must be
  inflated to cover the disc swept along the curve between them
  (``ds / 2``: every point of the curve is within arc length ``ds / 2``, so
  within that Euclidean distance, of a sample).
* :func:`violations`: the steps of a pose sequence that break a model's
  constraints (heading change per step at most distance / turning radius for
  the car models, motion along the heading, forward only for ``car``, turn
  rate within its bound for ``diff-drive``), for the tests and the audit.

Angles are radians, counter-clockwise from +x; lengths in cells, time in the
simulation's units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError

ROBOT_MODELS = ("disc", "car", "reeds-shepp", "diff-drive")
CURVED = ("car", "reeds-shepp")  # the models whose paths are OMPL curves with a turning radius

_ANGLE_TOL = 1e-6  # radians: slack for floating point in the constraint tests
_STILL = 1e-9  # cells: a step shorter than this is standing still


def wrap(angle: float | NDArray) -> float | NDArray:
    """``angle`` wrapped to ``[-pi, pi)``."""
    return (np.asarray(angle) + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class RobotModel:
    """How the robot may move (module docstring).

    Attributes:
        kind: one of :data:`ROBOT_MODELS`.
        turning_radius: minimum turning radius, cells (``car``, ``reeds-shepp``).
        max_turn_rate: angular speed bound, radians per time unit (``diff-drive``).
    """

    kind: str = "disc"
    turning_radius: float = 5.0
    max_turn_rate: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ROBOT_MODELS:
            raise ConfigError("robot", f"must be one of {', '.join(ROBOT_MODELS)}, got {self.kind!r}")
        for name in ("turning_radius", "max_turn_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ConfigError(name, f"must be a finite number > 0, got {v!r}")

    @property
    def holonomic(self) -> bool:
        """Whether it may move in any direction at any time (the disc)."""
        return self.kind == "disc"

    def state_space(self):
        """A fresh OMPL state space for the curved models (``ob.DubinsStateSpace`` or
        ``ob.ReedsSheppStateSpace``), bounds not set; ``ConfigError`` for the others."""
        from ompl import base as ob

        if self.kind == "car":
            return ob.DubinsStateSpace(float(self.turning_radius))
        if self.kind == "reeds-shepp":
            return ob.ReedsSheppStateSpace(float(self.turning_radius))
        raise ConfigError("robot", f"{self.kind} has no curve state space (only {', '.join(CURVED)})")


def arc_end(x: float, y: float, h: float, length: float, curvature: float) -> tuple[float, float, float]:
    """The pose after ``length`` (negative: in reverse) along an arc of ``curvature`` from ``(x, y, h)``."""
    if abs(curvature) < 1e-12:
        return x + length * math.cos(h), y + length * math.sin(h), h
    h1 = h + curvature * length
    return (x + (math.sin(h1) - math.sin(h)) / curvature, y - (math.cos(h1) - math.cos(h)) / curvature, h1)


def arc_ends(poses: NDArray, length: float, curvature: float) -> NDArray[np.float64]:
    """(M, 3) :func:`arc_end` of each pose of ``poses`` (M, 3), the same arc for all (headings unwrapped)."""
    p = np.asarray(poses, dtype=float)
    x, y, h = p[:, 0], p[:, 1], p[:, 2]
    if abs(curvature) < 1e-12:
        return np.column_stack([x + length * np.cos(h), y + length * np.sin(h), h])
    h1 = h + curvature * length
    return np.column_stack([x + (np.sin(h1) - np.sin(h)) / curvature, y - (np.cos(h1) - np.cos(h)) / curvature, h1])


def sample_curve(space, a: tuple[float, float, float], b: tuple[float, float, float], ds: float
                 ) -> NDArray[np.float64]:
    """Poses ``(M, 3)`` (x, y, heading) along ``space``'s shortest curve from pose ``a`` to pose ``b``,
    ends included, consecutive samples at most ``ds`` apart in arc length, and every cusp (where a
    Reeds-Shepp curve switches between forward and reverse) a sample of its own.

    ``space`` is an OMPL Dubins or Reeds-Shepp state space; its ``distance``
    is the curve's length and ``interpolate`` moves along it at a uniform
    rate of arc length, so ``n = ceil(length / ds)`` equal fractions give
    equal arc-length spacing. Without its cusps a sampled Reeds-Shepp curve
    would cut them short: the robot goes past the chord between two samples
    and comes back.
    """
    if not ds > 0:
        raise ValueError(f"ds must be > 0, got {ds!r}")
    sa, sb, m = space.allocState(), space.allocState(), space.allocState()
    for s, p in ((sa, a), (sb, b)):
        s.setXY(float(p[0]), float(p[1]))
        s.setYaw(float(p[2]))
    length = float(space.distance(sa, sb))
    n = max(1, math.ceil(length / ds - 1e-12))

    def pose(u: float) -> tuple[float, float, float]:
        space.interpolate(sa, sb, u, m)
        return m.getX(), m.getY(), m.getYaw()

    us = [i / n for i in range(n + 1)]
    if length > 0 and space.hasSymmetricInterpolate():  # Reeds-Shepp may reverse (cusps); Dubins never does
        us = _with_cusps(us, pose, length)
    out = np.array([pose(u) for u in us], dtype=float)
    out[0], out[-1] = a, b  # exact ends (interpolate's ends are the states themselves, up to wrapping)
    return out


def _gear(pose, u: float, length: float) -> int:
    """+1 moving forward along the heading at fraction ``u``, -1 in reverse (a finite difference).

    The difference spans about 1e-8 cells of the curve: within that of a cusp the gear is ambiguous, so
    the bisection places a cusp that near the true one (with 1e-6 of the fraction, 1e-5 cells of a long
    curve, a knot past the cusp made the step between the two turn a few percent more than its chord
    allows)."""
    du = min(1e-6, 1e-8 / max(length, 1e-9))
    lo, hi = (u, u + du) if u + du <= 1.0 else (u - du, u)
    (x0, y0, h0), (x1, y1, _) = pose(lo), pose(hi)
    return 1 if (x1 - x0) * math.cos(h0) + (y1 - y0) * math.sin(h0) >= 0 else -1


_GEAR_PROBES = 64  # at least this many gear probes along a curve (a Reeds-Shepp curve has at most 2 cusps)


def _with_cusps(us: list[float], pose, length: float) -> list[float]:
    """``us`` with the fraction of every gear change added: gears probed at :data:`_GEAR_PROBES` or more
    points (several per sample: two cusps may lie between two samples), each change located by
    bisection to about 1e-12 of the curve."""
    m = max(_GEAR_PROBES, 4 * (len(us) - 1))
    probes = [j / m for j in range(m + 1)]
    gears = [_gear(pose, u, length) for u in probes]
    cusps = []
    for j in range(m):
        if gears[j] != gears[j + 1]:
            lo, hi = probes[j], probes[j + 1]
            for _ in range(48):
                mid = 0.5 * (lo + hi)
                if _gear(pose, mid, length) == gears[j]:
                    lo = mid
                else:
                    hi = mid
            cusps.append(0.5 * (lo + hi))
    return sorted(set(us) | set(cusps))


def swept_margin(ds: float) -> float:
    """Inflation, cells, that makes disc tests at samples ``ds`` apart (arc length) along a curve
    cover the disc swept along it: every point of the curve lies within arc length, hence Euclidean
    distance, ``ds / 2`` of a sample."""
    return 0.5 * float(ds)


def arc_lengths(poses: NDArray) -> NDArray[np.float64]:
    """Cumulative length along the polyline of ``poses``' positions, from 0."""
    p = np.asarray(poses, dtype=float)[:, :2]
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])


def violations(model: RobotModel, poses: NDArray, dt: float, *, rel_tol: float = 0.02,
               abs_tol: float = 1e-6) -> list[tuple[int, str]]:
    """The steps ``k`` (pose ``k`` to ``k + 1``) of ``poses`` ((T+1, 3): x, y, heading) that break
    ``model``'s constraints, each with the reason; ``[]`` when every step respects it.

    * ``car`` and ``reeds-shepp``: the heading changes by at most what an arc
      of the turning radius turns over a chord of the distance moved
      (``2 asin(d / 2R)``, about ``d / R``; ``rel_tol`` of slack for a step
      over a knot of a sampled curve), and the motion is along
      the heading (the chord of an arc leaves at half the turn from it):
      forward for ``car``, forward or backward for ``reeds-shepp``.
    * ``diff-drive``: the heading changes by at most ``max_turn_rate * dt``
      and the motion is forward along the heading (turning in place is allowed).
    * ``disc``: nothing to break.
    """
    p = np.asarray(poses, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must be (T+1, 3), got {p.shape}")
    if model.holonomic or len(p) < 2:
        return []
    out: list[tuple[int, str]] = []
    d = np.diff(p[:, :2], axis=0)
    dist = np.hypot(d[:, 0], d[:, 1])
    turn = np.abs(wrap(p[1:, 2] - p[:-1, 2]))
    for k in range(len(d)):
        moved = dist[k] > _STILL
        if model.kind in CURVED:
            # A chord of length c of an arc of radius >= R turns by at most 2 asin(c / 2R).
            bound = 2 * math.asin(min(1.0, dist[k] / (2 * model.turning_radius))) * (1 + rel_tol) + _ANGLE_TOL
            if turn[k] > bound:
                out.append((k, f"turned {turn[k]:.4g} rad over {dist[k]:.4g} cells (at most {bound:.4g})"))
                continue
        else:
            bound = model.max_turn_rate * dt * (1 + rel_tol) + _ANGLE_TOL
            if turn[k] > bound:
                out.append((k, f"turned {turn[k]:.4g} rad in one step (at most {bound:.4g})"))
                continue
        if not moved:
            continue
        # A chord of a circular arc leaves at half the turn from the start heading.
        mid = p[k, 2] + 0.5 * float(wrap(p[k + 1, 2] - p[k, 2]))
        off = abs(float(wrap(math.atan2(d[k, 1], d[k, 0]) - mid)))
        # A chord of one arc leaves at exactly half the turn; over a step of several arcs (an S-bend,
        # or a knot of a sampled curve) the heading along it stays within distance / R of its
        # start, and so does the chord's direction.
        curl = dist[k] / model.turning_radius * (1 + rel_tol) if model.kind in CURVED else rel_tol
        tol = 0.5 * turn[k] + curl + abs_tol
        if off <= tol:
            continue
        if model.kind == "reeds-shepp" and abs(off - math.pi) <= tol:
            continue  # reverse
        what = "forward or backward" if model.kind == "reeds-shepp" else "forward"
        out.append((k, f"moved {math.degrees(off):.3g} deg off its heading (only {what} along it)"))
    return out
