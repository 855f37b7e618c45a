"""A rectangular robot's geometry: the rectangle at a pose against the static map and against discs.

The robot is a rectangle of ``length`` (along its heading) by ``width``
(across it) whose *reference point*, the pose ``(x, y, heading)`` the
planner, the loop and the trace use, is its centre, for every robot model
(docs/robots.md, "Shape"). Conventions as :mod:`ompl_checkreset.geometry`:
cell ``[row, col]`` is the unit square ``[col, col+1) x [row, row+1)``, the
map's outside counts as blocked, a contact has positive depth (touching is
not one).

* :func:`rects_hit_static`: the rectangle (optionally padded on every side)
  at each pose overlaps a blocked cell or leaves the map: exact, by the
  separating axis test of two rectangles.
* :func:`rect_motions_hit_static`: the area the rectangle sweeps over a
  motion (position linear, heading linear along the shorter turn, the
  simulation's motion between two instants), provably conservatively: the
  motion is cut into pieces over which no point of the rectangle moves more
  than ``delta`` (a point at distance at most ``rho`` from the centre moves
  at most ``|dp| + rho |dtheta|``), and the rectangle padded by ``delta / 2``
  is tested at every cut. Every point of the swept area lies within
  ``delta / 2`` of the rectangle at some cut, so inside the padded one.
* :func:`motions_hit_static`: the robot, disc or rectangle, over motions
  against the map (the disc's exact segment test, or the swept test above).
* :func:`point_rect_distance`: exact distance from points to the rectangle
  (0 inside), for the audit (an obstacle disc of radius ``r`` touches it
  with positive depth when the distance is below ``r``).

The footprint scans do not use the rectangle: they test the circumscribed
disc (radius ``hypot(length, width) / 2``, centred on the reference point),
which contains the rectangle at every heading, during a turn too
(docs/robots.md says why that is still safe and what it costs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.kinematics import wrap

if TYPE_CHECKING:
    from ompl_checkreset.scenario import Scenario

_TOL = 1e-9  # cells: overlaps shallower than this are touching
SWEEP_DELTA = 0.05  # cells: how far a point of the rectangle moves between two cuts of a swept test


@dataclass(frozen=True)
class Rectangle:
    """A robot rectangle, cells: ``length`` along the heading, ``width`` across, centred on the reference point."""

    length: float
    width: float

    @property
    def bounding_radius(self) -> float:
        """The circumscribed disc's radius (it holds the rectangle at any heading)."""
        return 0.5 * math.hypot(self.length, self.width)

    @property
    def inner_radius(self) -> float:
        """The inscribed disc's radius: a disc every heading of the rectangle holds."""
        return 0.5 * min(self.length, self.width)

    def corners(self, poses: NDArray, pad: float = 0.0) -> NDArray[np.float64]:
        """(M, 4, 2) the corners of the rectangle (padded by ``pad`` on every side) at ``poses`` (M, 3),
        counter-clockwise from the front left."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        hl, hw = 0.5 * self.length + pad, 0.5 * self.width + pad
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        body = np.array([(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)])  # (4, 2) in the robot's frame
        x = p[:, None, 0] + c[:, None] * body[None, :, 0] - s[:, None] * body[None, :, 1]
        y = p[:, None, 1] + s[:, None] * body[None, :, 0] + c[:, None] * body[None, :, 1]
        return np.stack([x, y], axis=-1)


def rects_hit_static(rect: Rectangle, poses: NDArray, blocked: NDArray[np.bool_], pad: float = 0.0
                     ) -> NDArray[np.bool_]:
    """(M,) whether ``rect`` padded by ``pad`` cells on every side, at each of ``poses`` (M, 3), overlaps a
    blocked cell or the map's outside with positive depth (exact: separating axes)."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    h, w = blocked.shape
    hl, hw = 0.5 * rect.length + pad, 0.5 * rect.width + pad
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    ac, as_ = np.abs(c), np.abs(s)
    # The rectangle's axis-aligned extent: it leaves the map exactly when that box does (a corner reaches it).
    ex, ey = ac * hl + as_ * hw, as_ * hl + ac * hw
    x, y = p[:, 0], p[:, 1]
    out = (x - ex < -_TOL) | (y - ey < -_TOL) | (x + ex > w + _TOL) | (y + ey > h + _TOL)
    if not blocked.any() or not len(p):
        return out
    # Candidate cells: those the axis-aligned extent meets (a window as wide as the largest extent).
    span = int(math.ceil(float(np.max(np.maximum(ex, ey))))) + 1
    d = np.arange(-span, span + 1)
    dc, dr = (a.ravel() for a in np.meshgrid(d, d))
    col = np.floor(x).astype(np.int64)[:, None] + dc[None, :]
    row = np.floor(y).astype(np.int64)[:, None] + dr[None, :]
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    cand = np.zeros(col.shape, dtype=bool)
    cand[inside] = blocked[row[inside], col[inside]]
    m, k = np.nonzero(cand)
    if not len(m):
        return out
    # Separating axes: the square's (x, y) and the rectangle's (heading, across); strict overlap on all
    # four is an intersection with positive area.
    qx, qy = col[m, k] + 0.5 - x[m], row[m, k] + 0.5 - y[m]  # square centre relative to the rectangle's
    half_sq_u = 0.5 * (ac[m] + as_[m])  # the unit square's half-projection on either rectangle axis
    hit = ((np.abs(qx) < ex[m] + 0.5 - _TOL) & (np.abs(qy) < ey[m] + 0.5 - _TOL)
           & (np.abs(c[m] * qx + s[m] * qy) < hl + half_sq_u - _TOL)
           & (np.abs(-s[m] * qx + c[m] * qy) < hw + half_sq_u - _TOL))
    out[np.unique(m[hit])] = True
    return out


def interpolate_poses(p0: NDArray, p1: NDArray, n: NDArray) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The poses at ``j / n_i`` (``j = 0 .. n_i``) of each motion ``p0[i] -> p1[i]`` (position linear, heading
    linear along the shorter turn), stacked, and the motion each belongs to."""
    p0, p1 = np.asarray(p0, dtype=float).reshape(-1, 3), np.asarray(p1, dtype=float).reshape(-1, 3)
    n = np.asarray(n, dtype=np.int64)
    owner = np.repeat(np.arange(len(p0)), n + 1)
    start = np.concatenate([[0], np.cumsum(n + 1)[:-1]])
    f = (np.arange(owner.size) - np.repeat(start, n + 1)) / np.repeat(n, n + 1)
    a = p0[owner]
    turn = np.asarray(wrap(p1[:, 2] - p0[:, 2]), dtype=float)[owner]
    out = a + f[:, None] * np.column_stack([(p1[:, :2] - p0[:, :2])[owner], turn])
    return out, owner


def motion_cuts(rect: Rectangle, p0: NDArray, p1: NDArray, delta: float) -> NDArray[np.int64]:
    """(M,) how many pieces each motion needs so that no point of ``rect`` moves more than ``delta`` in one."""
    p0, p1 = np.asarray(p0, dtype=float).reshape(-1, 3), np.asarray(p1, dtype=float).reshape(-1, 3)
    travel = np.hypot(*(p1[:, :2] - p0[:, :2]).T) + rect.bounding_radius * np.abs(wrap(p1[:, 2] - p0[:, 2]))
    return np.maximum(1, np.ceil(travel / delta - 1e-12)).astype(np.int64)


def rect_motions_hit_static(rect: Rectangle, p0: NDArray, p1: NDArray, blocked: NDArray[np.bool_],
                            delta: float = SWEEP_DELTA) -> NDArray[np.bool_]:
    """(M,) whether the area ``rect`` sweeps over each motion ``p0[i] -> p1[i]`` (poses (M, 3)) may meet a
    blocked cell or the map's outside: conservative (module docstring), never a miss."""
    p0 = np.asarray(p0, dtype=float).reshape(-1, 3)
    if not len(p0):
        return np.zeros(0, dtype=bool)
    poses, owner = interpolate_poses(p0, p1, motion_cuts(rect, p0, p1, delta))
    hit = rects_hit_static(rect, poses, blocked, pad=0.5 * delta)
    out = np.zeros(len(p0), dtype=bool)
    out[owner[hit]] = True
    return out


def point_rect_distance(rect: Rectangle, points: NDArray, poses: NDArray) -> NDArray[np.float64]:
    """(M,) exact distance from each of ``points`` (M, 2) to ``rect`` at the matching pose (M, 3) (0 inside)."""
    q = np.asarray(points, dtype=float).reshape(-1, 2)
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
    dx, dy = q[:, 0] - p[:, 0], q[:, 1] - p[:, 1]
    u, v = c * dx + s * dy, -s * dx + c * dy  # the point in the robot's frame
    gu = np.maximum(np.abs(u) - 0.5 * rect.length, 0.0)
    gv = np.maximum(np.abs(v) - 0.5 * rect.width, 0.0)
    return np.hypot(gu, gv)


class StaticShapeTest:
    """``free(x, y, heading)``: the rectangle at that pose is clear of the map, fast where walls are far.

    For OMPL's per-state validity callback: a cell whose centre is more than
    the circumscribed radius plus a cell's diagonal from every blocked cell's
    centre (and the map's edge) needs no exact test at any heading.
    """

    def __init__(self, rect: Rectangle, blocked: NDArray[np.bool_]):
        from scipy.ndimage import distance_transform_edt

        self.rect = rect
        self.blocked = blocked
        h, w = blocked.shape
        walled = np.ones((h + 2, w + 2), dtype=bool)  # the outside as a ring of blocked cells
        walled[1:-1, 1:-1] = ~blocked
        # Between cell centres; a point of the cell is within half a diagonal of its centre and a blocked
        # cell's boundary within half a diagonal of that cell's centre.
        centres = distance_transform_edt(walled)[1:-1, 1:-1]
        self._far = centres > rect.bounding_radius + math.sqrt(2.0) + 1e-6

    def free(self, x: float, y: float, heading: float) -> bool:
        h, w = self.blocked.shape
        c, r = int(math.floor(x)), int(math.floor(y))
        if 0 <= c < w and 0 <= r < h and self._far[r, c]:
            return True
        return not bool(rects_hit_static(self.rect, np.array([[x, y, heading]]), self.blocked)[0])


def motions_hit_static(scenario: Scenario, p0: NDArray, p1: NDArray) -> NDArray[np.bool_]:
    """(M,) whether the robot meets the map over each motion ``p0[i] -> p1[i]`` (poses (M, 3); the
    simulation's motion: position linear, heading linear along the shorter turn): the disc's exact
    segment test, or the rectangle's conservative swept test (``rect_motions_hit_static``)."""
    sc = scenario
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    if sc.robot_shape is None:
        return segments_hit_static(np.ascontiguousarray(p0[:, :2]), np.ascontiguousarray(p1[:, :2]),
                                   sc.robot_radius, sc.blocked)
    return rect_motions_hit_static(sc.robot_shape, p0, p1, sc.blocked)
