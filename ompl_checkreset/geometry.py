"""Exact geometry of discs against the static map.

Conventions (used everywhere in the project):
- continuous ``(x, y)`` in cell units; cell ``[row, col]`` is the unit square
  ``[col, col+1) x [row, row+1)``, its centre at ``(col + 0.5, row + 0.5)``;
- maps are bool arrays ``[H, W]`` indexed ``[row = y, col = x]``, ``True`` = blocked;
- the map's outside counts as blocked: a disc must lie within ``[0, W] x [0, H]``.

A disc *collides* with a blocked cell when they overlap with positive area
(distance between them strictly below the radius; for radius 0, the point is
in the cell's open interior). Touching is not a collision.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _split_long(p0: NDArray, p1: NDArray, max_len: float) -> tuple[NDArray, NDArray, NDArray]:
    """Split segments into pieces no longer than ``max_len``; returns (a, b, owner)."""
    n = np.maximum(1, np.ceil(np.hypot(*(p1 - p0).T) / max_len).astype(int))
    if not (n > 1).any():  # nothing to split (an obstacle's step, a robot's): the pieces are the segments
        return p0, p0 + (p1 - p0), np.arange(len(p0))  # the end as the split computes it, bit for bit
    owner = np.repeat(np.arange(len(p0)), n)
    start = np.concatenate([[0], np.cumsum(n)[:-1]])
    j = np.arange(owner.size) - np.repeat(start, n)
    f0 = (j / np.repeat(n, n))[:, None]
    f1 = ((j + 1) / np.repeat(n, n))[:, None]
    d = (p1 - p0)[owner]
    return p0[owner] + f0 * d, p0[owner] + f1 * d, owner


def point_square_dist(px, py, cx, cy):
    """Distance from points to unit squares with lower-left corners (cx, cy)."""
    dx = np.maximum(np.maximum(cx - px, px - (cx + 1.0)), 0.0)
    dy = np.maximum(np.maximum(cy - py, py - (cy + 1.0)), 0.0)
    return np.hypot(dx, dy)


def _point_segment_dist(qx, qy, ax, ay, bx, by):
    ux, uy = bx - ax, by - ay
    ll = ux * ux + uy * uy
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ll > 0, ((qx - ax) * ux + (qy - ay) * uy) / ll, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.hypot(qx - (ax + s * ux), qy - (ay + s * uy))


def _crosses_open_square(ax, ay, bx, by, cx, cy):
    """Whether segment a->b meets the open unit square at (cx, cy) (Liang-Barsky)."""
    lo = np.zeros(np.broadcast(ax, cx).shape)
    hi = np.ones_like(lo)
    ok = np.ones(lo.shape, dtype=bool)
    for a, b, c in ((ax, bx, cx), (ay, by, cy)):
        d = b - a
        moving = np.abs(d) > 1e-15
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (c - a) / d
            t2 = (c + 1.0 - a) / d
        tmin = np.where(moving, np.minimum(t1, t2), -np.inf)
        tmax = np.where(moving, np.maximum(t1, t2), np.inf)
        ok &= moving | ((a > c) & (a < c + 1.0))
        lo = np.maximum(lo, tmin)
        hi = np.minimum(hi, tmax)
    # A touch rounded into a crossing of 1e-12 of a piece (pieces are at most one cell) is still a touch.
    return ok & (lo < hi - 1e-12)


def _in_bounds(points: NDArray, radius: float, shape_rc: tuple[int, int]) -> NDArray[np.bool_]:
    """(...,) whether discs of ``radius`` centred at ``points`` (..., 2) lie within the map's box."""
    h, w = shape_rc
    x, y = points[..., 0], points[..., 1]
    return (x >= radius) & (y >= radius) & (x <= w - radius) & (y <= h - radius)


def segments_hit_static(
    p0: ArrayLike, p1: ArrayLike, radius: float, blocked: NDArray[np.bool_], *, any_blocked: bool | None = None
) -> NDArray[np.bool_]:
    """(M,) whether a disc of ``radius`` swept from ``p0[i]`` to ``p1[i]`` collides with the map.

    Exact: blocked cells by segment-to-square distance, the border by the
    endpoints (the free box is convex). ``any_blocked``: ``blocked.any()``
    if the caller knows it (a map without blocked cells is then not scanned);
    ``None`` scans it.
    """
    a = np.asarray(p0, dtype=float).reshape(-1, 2)
    b = np.asarray(p1, dtype=float).reshape(-1, 2)
    h, w = blocked.shape
    hit = ~(_in_bounds(a, radius, (h, w)) & _in_bounds(b, radius, (h, w)))
    if len(a) == 0 or not (blocked.any() if any_blocked is None else any_blocked):
        return hit
    pa, pb, owner = _split_long(a, b, 1.0)
    lo_x = np.floor(np.minimum(pa[:, 0], pb[:, 0]) - radius).astype(int)
    lo_y = np.floor(np.minimum(pa[:, 1], pb[:, 1]) - radius).astype(int)
    span = int(np.ceil(1.0 + 2.0 * radius)) + 1
    # Every cell a piece can reach: offsets (ox, oy) in [0, span]^2 from its corner (lo_x, lo_y).
    off_y, off_x = np.divmod(np.arange((span + 1) ** 2), span + 1)
    piece_hit = np.zeros(len(pa), dtype=bool)
    # All (piece, blocked cell) pairs of a chunk of pieces at once, then one pass of exact tests.
    per = max(1, (1 << 18) // len(off_x))
    for i0 in range(0, len(pa), per):
        cx = lo_x[i0 : i0 + per, None] + off_x
        cy = lo_y[i0 : i0 + per, None] + off_y
        inside = (cx >= 0) & (cy >= 0) & (cx < w) & (cy < h)
        cand = np.zeros(cx.shape, dtype=bool)
        cand[inside] = blocked[cy[inside], cx[inside]]
        piece, cell = np.nonzero(cand)
        if len(piece) == 0:
            continue
        fx, fy = cx[piece, cell].astype(float), cy[piece, cell].astype(float)
        piece += i0
        ax, ay, bx, by = pa[piece, 0], pa[piece, 1], pb[piece, 0], pb[piece, 1]
        if radius > 0:
            d = np.minimum(point_square_dist(ax, ay, fx, fy), point_square_dist(bx, by, fx, fy))
            for qx, qy in ((fx, fy), (fx + 1, fy), (fx, fy + 1), (fx + 1, fy + 1)):
                d = np.minimum(d, _point_segment_dist(qx, qy, ax, ay, bx, by))
            bad = d < radius
        else:
            bad = np.zeros(len(ax), dtype=bool)
        bad |= _crosses_open_square(ax, ay, bx, by, fx, fy)
        piece_hit[piece[bad]] = True
    hit[owner[piece_hit]] = True
    return hit


def discs_hit_static(
    points: ArrayLike, radius: float, blocked: NDArray[np.bool_], *, any_blocked: bool | None = None
) -> NDArray[np.bool_]:
    """(M,) whether discs of ``radius`` centred at ``points`` collide with the map (``any_blocked``:
    as for :func:`segments_hit_static`)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    return segments_hit_static(p, p, radius, blocked, any_blocked=any_blocked)


def _static_raster_periodic(blocked: NDArray[np.bool_], reach: float, k: int,
                            out: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """:func:`static_raster` for ``k`` a power of two: the same test per offset, sub-cell phase and cell, but
    on the cell grid. With ``k`` a power of two every gap below is a multiple of ``1/k``, exact in floating
    point, so whether a sub-cell is near a cell depends only on its phase ``(i, j)`` within its cell and the
    offset: the same raster, bit for bit, in a tenth of the time (2.6 s on a 1024 x 1024 maze before)."""
    h, w = blocked.shape
    side = 1.0 / k
    n = int(np.ceil(reach)) + 1
    view = out.reshape(h, k, w, k)  # view[R, i, C, j] is sub-cell (R k + i, C k + j)
    for dy in range(-n, n + 1):
        for dx in range(-n, n + 1):
            phases = []
            for i in range(k):
                y0 = i * side  # the sub-cell's lower corner in its cell; the cell dy away spans [dy, dy + 1]
                gy = max(max(dy - (y0 + side), y0 - (dy + 1.0)), 0.0)
                for j in range(k):
                    x0 = j * side
                    gx = max(max(dx - (x0 + side), x0 - (dx + 1.0)), 0.0)
                    if gy ** 2 + gx ** 2 < reach * reach:
                        phases.append((i, j))
            if not phases:
                continue
            # shifted[R, C] = blocked[R + dy, C + dx], False beyond the map.
            shifted = np.zeros((h, w), dtype=bool)
            shifted[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)] = \
                blocked[max(0, dy):h + min(0, dy), max(0, dx):w + min(0, dx)]
            for i, j in phases:
                view[:, i, :, j] |= shifted
    return out


def static_raster(
    blocked: NDArray[np.bool_], radius: float, cells_per_unit: int, margin: float
) -> NDArray[np.bool_]:
    """Sub-cell raster of robot centres that might collide with a blocked cell.

    Sub-cell ``[r, c]`` (side ``1/k``) is marked when any of its points lies
    within ``radius + margin`` of a blocked cell. With ``margin`` at least half
    the motion-checking step, a straight motion whose samples all fall in
    unmarked sub-cells cannot collide between samples either. Map borders are
    left to the planner's state-space bounds.
    """
    k = int(cells_per_unit)
    h, w = blocked.shape
    out = np.zeros((h * k, w * k), dtype=bool)
    if not blocked.any():
        return out
    reach = radius + margin
    if k & (k - 1) == 0 and not (radius == 0 and margin == 0):
        return _static_raster_periodic(blocked, reach, k, out)
    side = 1.0 / k
    rows = np.arange(h * k)
    cols = np.arange(w * k)
    # Blocked cells expanded to sub-cells, then test every sub-cell against
    # blocked cells within reach (offsets in whole cells).
    n = int(np.ceil(reach)) + 1
    sub_x0 = cols * side  # sub-cell lower-left corners
    sub_y0 = rows * side
    cell_of_col = cols // k
    cell_of_row = rows // k
    for dy in range(-n, n + 1):
        for dx in range(-n, n + 1):
            cy = cell_of_row + dy
            cx = cell_of_col + dx
            vy = (cy >= 0) & (cy < h)
            vx = (cx >= 0) & (cx < w)
            # Gap between the sub-cell square and the cell square, per axis.
            gx = np.maximum(np.maximum(cx - (sub_x0 + side), sub_x0 - (cx + 1.0)), 0.0)
            gy = np.maximum(np.maximum(cy - (sub_y0 + side), sub_y0 - (cy + 1.0)), 0.0)
            near = (gy[:, None] ** 2 + gx[None, :] ** 2) < reach * reach
            if radius == 0 and margin == 0:
                near = (gx[None, :] == 0) & (gy[:, None] == 0) & (dx == 0) & (dy == 0)
            if not near.any():
                continue
            blk = np.zeros((h * k, w * k), dtype=bool)
            sub = blocked[np.clip(cy, 0, h - 1)][:, np.clip(cx, 0, w - 1)]
            blk[np.ix_(vy, vx)] = sub[np.ix_(vy, vx)]
            out |= blk & near
    return out
