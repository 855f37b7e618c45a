"""An auditor of episode traces, written independently of ``ompl_checkreset.audit``.

It deliberately does not import ``ompl_checkreset.audit`` or
``ompl_checkreset.geometry``: it re-derives the project's conventions from
their documented definitions and checks a trace by brute force.

Conventions (docs): continuous ``(x, y)`` in cell units; maps are bool
``[H, W]`` indexed ``[row = y, col = x]``, ``True`` = blocked; cell ``[r, c]``
is the unit square ``[c, c+1) x [r, r+1)``; the outside of ``[0, W] x [0, H]``
counts as blocked. Overlap means positive depth (touching is fine).

Within one step every body moves on a straight segment at constant velocity,
so the auditor samples each step at ``substeps + 1`` evenly spaced instants
(both ends included) and tests every sampled configuration.

A rectangular robot (a trace with ``robot_length`` and ``robot_width``): a
``robot_length`` x ``robot_width`` rectangle centred on ``robot``, its length
along ``robot_heading``, turning between two instants at a constant rate
along the shorter turn (docs/robots.md). At each sampled instant its corners
are rotated out explicitly; an obstacle touches it when the obstacle's
centre is inside it or nearer than its radius to one of its four edges; it
overlaps a blocked cell when clipping it to the cell (Sutherland-Hodgman)
leaves a positive area, and the map's outside when a corner leaves the map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TOL = 1e-9


@dataclass
class AuditReport:
    """What the auditor found; each list holds one tuple per offending step (and body).

    Attributes:
        obstacle_contacts: (step, obstacle, min sampled distance, sum of radii).
        static_overlaps: (step, min sampled clearance to blocked space).
        robot_speed_violations: (step, step length, limit).
        obstacle_speed_violations: (step, obstacle, step length, limit).
        obstacle_static_overlaps: (step, obstacle, min sampled clearance).
    """

    obstacle_contacts: list = field(default_factory=list)
    static_overlaps: list = field(default_factory=list)
    robot_speed_violations: list = field(default_factory=list)
    obstacle_speed_violations: list = field(default_factory=list)
    obstacle_static_overlaps: list = field(default_factory=list)

    @property
    def clean(self) -> bool:
        return not (
            self.obstacle_contacts
            or self.static_overlaps
            or self.robot_speed_violations
            or self.obstacle_speed_violations
            or self.obstacle_static_overlaps
        )

    def describe(self, limit: int = 5) -> str:
        parts = []
        for name in (
            "obstacle_contacts",
            "static_overlaps",
            "robot_speed_violations",
            "obstacle_speed_violations",
            "obstacle_static_overlaps",
        ):
            items = getattr(self, name)
            if items:
                parts.append(f"{name}: {len(items)} (first: {items[:limit]})")
        return "; ".join(parts) if parts else "clean"


def clearance_to_blocked(points, blocked: np.ndarray, reach: float) -> np.ndarray:
    """(M,) distance from each point to the blocked space (cells + the map's outside).

    Only blocked cells that could lie within ``reach`` of a point are considered;
    the result is exact whenever it is below ``reach``. Points inside a blocked
    cell get a distance of 0 (or a negative distance to the border when outside the map).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    h, w = blocked.shape
    x, y = p[:, 0], p[:, 1]
    # Signed distance to the outside of the box [0, W] x [0, H] (negative when outside).
    best = np.minimum.reduce([x, y, w - x, h - y])
    if not blocked.any() or len(p) == 0:
        return best
    n = max(1, int(np.ceil(reach)))
    base_c = np.floor(x).astype(np.int64)
    base_r = np.floor(y).astype(np.int64)
    for dr in range(-n, n + 1):
        for dc in range(-n, n + 1):
            c = base_c + dc
            r = base_r + dr
            inside = (c >= 0) & (c < w) & (r >= 0) & (r < h)
            is_blocked = np.zeros(len(p), dtype=bool)
            is_blocked[inside] = blocked[r[inside], c[inside]]
            if not is_blocked.any():
                continue
            # Distance from point to the closed square [c, c+1] x [r, r+1].
            gx = np.maximum(np.maximum(c - x, x - (c + 1)), 0.0)
            gy = np.maximum(np.maximum(r - y, y - (r + 1)), 0.0)
            d = np.hypot(gx, gy)
            best = np.where(is_blocked, np.minimum(best, d), best)
    return best


def point_in_open_blocked_cell(points, blocked: np.ndarray) -> np.ndarray:
    """(M,) whether each point lies in the open interior of a blocked cell (or outside the map)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    h, w = blocked.shape
    x, y = p[:, 0], p[:, 1]
    out = (x < 0) | (y < 0) | (x > w) | (y > h)
    c = np.floor(x).astype(np.int64)
    r = np.floor(y).astype(np.int64)
    ok = ~out & (c < w) & (r < h)
    interior = (x - c > TOL) & (c + 1 - x > TOL) & (y - r > TOL) & (r + 1 - y > TOL)
    hit = np.zeros(len(p), dtype=bool)
    hit[ok] = blocked[r[ok], c[ok]] & interior[ok]
    return out | hit


def discs_overlap_blocked(points, radius: float, blocked: np.ndarray) -> np.ndarray:
    """(M,) whether discs of ``radius`` at ``points`` overlap blocked space with positive depth."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if radius <= 0:
        return point_in_open_blocked_cell(p, blocked)
    return clearance_to_blocked(p, blocked, radius) < radius - TOL


def sample_segment(a, b, spacing: float) -> np.ndarray:
    """Points along the segment a->b, at most ``spacing`` apart, both ends included."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(1, int(np.ceil(np.hypot(*(b - a)) / spacing)))
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a + s * (b - a)


def audit_trace(trace, substeps: int = 50) -> AuditReport:
    """Audit every step of ``trace`` by dense sampling in time (see the module docstring)."""
    rep = AuditReport()
    robot = np.asarray(trace.robot, dtype=float)
    obs = np.asarray(trace.obstacles, dtype=float)
    rr = float(trace.robot_radius)
    orad = np.asarray(trace.obstacle_radius, dtype=float)
    blocked = np.asarray(trace.static_map, dtype=bool)
    dt = float(trace.dt)
    ospeed = np.asarray(trace.obstacle_speed, dtype=float)
    rlimit = float(trace.robot_speed) * dt + TOL
    steps = len(robot) - 1
    n = obs.shape[1]
    s = np.linspace(0.0, 1.0, substeps + 1)  # (S,)

    # Speeds: plain step lengths.
    rlen = np.hypot(*np.diff(robot, axis=0).T) if steps > 0 else np.empty(0)
    for k in np.flatnonzero(rlen > rlimit):
        rep.robot_speed_violations.append((int(k), float(rlen[k]), rlimit))
    if n and steps > 0:
        olen = np.linalg.norm(np.diff(obs, axis=0), axis=2)  # (T, N)
        olimit = ospeed[None, :] * dt + TOL
        for k, i in zip(*np.nonzero(olen > olimit), strict=True):
            rep.obstacle_speed_violations.append((int(k), int(i), float(olen[k, i]), float(olimit[0, i])))

    # A single instant (no steps): test the configuration itself.
    if steps == 0:
        s = np.zeros(1)
        robot = np.vstack([robot, robot])
        obs = np.concatenate([obs, obs], axis=0)
        steps = 1

    rect = getattr(trace, "robot_length", None) is not None
    if rect:  # the robot's own contacts; the obstacles' with the map below
        _audit_rectangle(rep, trace, robot, obs, orad, blocked, s, steps)
    chunk = max(1, 20000 // max(1, (n + 1) * len(s)))
    for k0 in range(0, steps, chunk):
        k1 = min(steps, k0 + chunk)
        r0, r1 = robot[k0:k1], robot[k0 + 1 : k1 + 1]  # (C, 2)
        rpos = r0[:, None, :] + s[None, :, None] * (r1 - r0)[:, None, :]  # (C, S, 2)
        # Robot vs the static map.
        over = discs_overlap_blocked(rpos.reshape(-1, 2), rr, blocked).reshape(rpos.shape[:2])
        if over.any() and not rect:
            clear = clearance_to_blocked(rpos.reshape(-1, 2), blocked, rr + 1).reshape(rpos.shape[:2])
            for c in np.flatnonzero(over.any(axis=1)):
                rep.static_overlaps.append((int(k0 + c), float(clear[c].min())))
        if n == 0:
            continue
        o0, o1 = obs[k0:k1], obs[k0 + 1 : k1 + 1]  # (C, N, 2)
        opos = o0[:, None, :, :] + s[None, :, None, None] * (o1 - o0)[:, None, :, :]  # (C, S, N, 2)
        # Robot vs obstacles, at the same instants.
        dist = np.linalg.norm(opos - rpos[:, :, None, :], axis=3)  # (C, S, N)
        dmin = dist.min(axis=1)  # (C, N)
        lim = rr + orad[None, :] - TOL
        for c, i in zip(*np.nonzero(dmin < lim), strict=True):
            if not rect:  # (a rectangle's contacts: _audit_rectangle)
                rep.obstacle_contacts.append((int(k0 + c), int(i), float(dmin[c, i]), float(rr + orad[i])))
        # Obstacles vs the static map (radii may differ per obstacle).
        for rad in np.unique(orad):
            sel = np.flatnonzero(orad == rad)
            pts = opos[:, :, sel, :]
            bad = discs_overlap_blocked(pts.reshape(-1, 2), float(rad), blocked).reshape(pts.shape[:3])
            if bad.any():
                clear = clearance_to_blocked(pts.reshape(-1, 2), blocked, rad + 1).reshape(pts.shape[:3])
                for c, j in zip(*np.nonzero(bad.any(axis=1)), strict=True):
                    rep.obstacle_static_overlaps.append((int(k0 + c), int(sel[j]), float(clear[c, :, j].min())))
    return rep


def plan_static_overlaps(vertices, radius: float, blocked: np.ndarray, spacing: float = 0.05) -> list:
    """Indices of segments of the polyline ``vertices`` whose swept disc overlaps blocked space.

    Each segment is sampled every ``spacing`` cells (ends included); a single
    vertex is tested as a point.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 1:
        return [0] if discs_overlap_blocked(v, radius, blocked)[0] else []
    bad = []
    for i in range(len(v) - 1):
        pts = sample_segment(v[i], v[i + 1], spacing)
        if discs_overlap_blocked(pts, radius, blocked).any():
            bad.append(i)
    return bad


# -- a rectangular robot -----------------------------------------------------------------------------


def rectangle_corners(x: float, y: float, heading: float, length: float, width: float) -> np.ndarray:
    """(4, 2) the rectangle's corners, counter-clockwise: front left, rear left, rear right, front right."""
    fwd = np.array([np.cos(heading), np.sin(heading)])
    left = np.array([-np.sin(heading), np.cos(heading)])
    c = np.array([x, y])
    return np.array([c + 0.5 * length * fwd + 0.5 * width * left, c - 0.5 * length * fwd + 0.5 * width * left,
                     c - 0.5 * length * fwd - 0.5 * width * left, c + 0.5 * length * fwd - 0.5 * width * left])


def distance_to_polygon(q: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(M,) distance from points ``q`` (M, 2) to the convex polygon ``corners`` (M, V, 2), counter-clockwise
    (0 inside): the nearest of its edges, unless every edge has the point on its left."""
    a = corners
    b = np.roll(corners, -1, axis=1)
    e = b - a
    w = q[:, None, :] - a
    cross = e[..., 0] * w[..., 1] - e[..., 1] * w[..., 0]
    inside = np.all(cross >= 0, axis=1)
    ll = np.sum(e * e, axis=2)
    t = np.clip(np.sum(w * e, axis=2) / ll, 0.0, 1.0)
    near = a + t[..., None] * e
    d = np.hypot(*(q[:, None, :] - near).transpose(2, 0, 1)).min(axis=1)
    return np.where(inside, 0.0, d)


def _clip(poly: list, inside, cut) -> list:
    out = []
    for i, p in enumerate(poly):
        prev = poly[i - 1]
        if inside(p):
            if not inside(prev):
                out.append(cut(prev, p))
            out.append(p)
        elif inside(prev):
            out.append(cut(prev, p))
    return out


def clipped_area(corners: np.ndarray, c: int, r: int) -> float:
    """Area of the polygon ``corners`` inside the unit square ``[c, c+1] x [r, r+1]`` (Sutherland-Hodgman)."""
    poly = [tuple(p) for p in corners]
    for axis, bound, keep_below in ((0, c, False), (0, c + 1, True), (1, r, False), (1, r + 1, True)):
        def inside(p, axis=axis, bound=bound, keep_below=keep_below):
            return p[axis] <= bound if keep_below else p[axis] >= bound

        def cut(p, q, axis=axis, bound=bound):
            f = (bound - p[axis]) / (q[axis] - p[axis])
            return (p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1]))

        poly = _clip(poly, inside, cut)
        if len(poly) < 3:
            return 0.0
    x = np.array([p[0] for p in poly])
    y = np.array([p[1] for p in poly])
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def rectangle_overlaps_map(corners: np.ndarray, blocked: np.ndarray, area_tol: float = 1e-9) -> bool:
    """Whether the rectangle ``corners`` (4, 2) overlaps a blocked cell (positive area) or leaves the map."""
    h, w = blocked.shape
    if corners[:, 0].min() < -TOL or corners[:, 1].min() < -TOL or corners[:, 0].max() > w + TOL \
            or corners[:, 1].max() > h + TOL:
        return True
    c0, c1 = int(np.floor(corners[:, 0].min())), int(np.floor(corners[:, 0].max()))
    r0, r1 = int(np.floor(corners[:, 1].min())), int(np.floor(corners[:, 1].max()))
    for r in range(max(0, r0), min(h - 1, r1) + 1):
        for c in range(max(0, c0), min(w - 1, c1) + 1):
            if blocked[r, c] and clipped_area(corners, c, r) > area_tol:
                return True
    return False


def _audit_rectangle(rep: AuditReport, trace, robot, obs, orad, blocked, s, steps) -> None:
    length, width = float(trace.robot_length), float(trace.robot_width)
    heading = np.asarray(trace.robot_heading, dtype=float)
    if len(heading) < len(robot):  # the single-instant case above doubled the robot's row
        heading = np.concatenate([heading, heading])
    reach = 0.5 * np.hypot(length, width)
    n = obs.shape[1]
    for k in range(steps):
        turn = (heading[k + 1] - heading[k] + np.pi) % (2 * np.pi) - np.pi
        pos = robot[k] + s[:, None] * (robot[k + 1] - robot[k])  # (S, 2)
        hs = heading[k] + s * turn
        corners = np.array([rectangle_corners(px, py, hh, length, width) for (px, py), hh in zip(pos, hs,
                                                                                                strict=True)])
        # The map: only instants whose circumscribed disc reaches blocked space need the clipping.
        near = clearance_to_blocked(pos, blocked, reach + 1) < reach + TOL
        bad = [j for j in np.flatnonzero(near) if rectangle_overlaps_map(corners[j], blocked)]
        if bad:
            rep.static_overlaps.append((k, float(clearance_to_blocked(pos[bad], blocked, reach + 1).min())))
        for i in range(n):
            op = obs[k, i] + s[:, None] * (obs[k + 1, i] - obs[k, i])
            d = distance_to_polygon(op, corners)
            if d.min() < orad[i] - TOL:
                rep.obstacle_contacts.append((k, i, float(d.min()), float(orad[i])))
