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

    chunk = max(1, 20000 // max(1, (n + 1) * len(s)))
    for k0 in range(0, steps, chunk):
        k1 = min(steps, k0 + chunk)
        r0, r1 = robot[k0:k1], robot[k0 + 1 : k1 + 1]  # (C, 2)
        rpos = r0[:, None, :] + s[None, :, None] * (r1 - r0)[:, None, :]  # (C, S, 2)
        # Robot vs the static map.
        over = discs_overlap_blocked(rpos.reshape(-1, 2), rr, blocked).reshape(rpos.shape[:2])
        if over.any():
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
