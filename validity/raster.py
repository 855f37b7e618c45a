"""Footprints burned into a boolean raster, for fast per-state lookups by a planner.

A raster has ``k`` sub-cells per cell unit (``cells_per_unit``): sub-cell
``[row, col]`` covers ``x in [col/k, (col+1)/k)``, ``y in [row/k, (row+1)/k)``.
Arrays are indexed ``[row = y, col = x]``.

The raster is *conservative*: a sub-cell is marked blocked when any of its
points could be covered, plus ``margin``. It shapes the plans; safety does not
depend on it, because the loop re-scans every plan exactly with
:func:`validity.footprints.first_conflict`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from validity.footprints import Footprints


def footprint_raster(
    footprints: Footprints,
    shape_rc: tuple[int, int],
    cells_per_unit: int,
    t_now: float,
    *,
    origin_xy: ArrayLike | None = None,
    robot_speed: float | None = None,
    horizon: float = 0.0,
    margin: float = 0.0,
    out: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """Mark the sub-cells any footprint could cover; returns the raster.

    Without ``origin_xy`` every footprint is inflated to ``t_now``. With it,
    a point ``q`` is tested against footprints inflated to the earliest time
    the robot could get there, ``t_now + |q - origin| / robot_speed``, capped
    at ``t_now + horizon`` (without a cap every footprint would eventually
    cover the whole map).

    Args:
        footprints: the belief.
        shape_rc: raster shape (rows, cols) in sub-cells.
        cells_per_unit: sub-cells per cell unit, k >= 1.
        t_now: current time.
        origin_xy: where the robot stands now (cells), for arrival-time inflation.
        robot_speed: robot's maximum speed (cells per time unit).
        horizon: cap on the look-ahead, time units.
        margin: extra distance added to every footprint, cells.
        out: raster to OR into (modified in place); a new one if ``None``.
    """
    k = int(cells_per_unit)
    grid = np.zeros(shape_rc, dtype=bool) if out is None else out
    if len(footprints) == 0:
        return grid
    h = 1.0 / k
    # Conservative: distance from a sub-cell's centre to its farthest point.
    slack = margin + (h * np.sqrt(0.5) if footprints.shape == "disc" else 0.5 * h)
    inflate = origin_xy is not None and robot_speed is not None and horizon > 0
    t_cap = t_now + (horizon if inflate else 0.0)
    r_max = footprints.radii(t_cap) + slack
    cx, cy = footprints.centers[:, 0], footprints.centers[:, 1]
    lo_x, hi_x = np.floor((cx - r_max) * k), np.ceil((cx + r_max) * k) + 1
    lo_y, hi_y = np.floor((cy - r_max) * k), np.ceil((cy + r_max) * k) + 1
    if not (np.isfinite(lo_x).all() and np.isfinite(hi_x).all() and np.isfinite(lo_y).all()
            and np.isfinite(hi_y).all()):
        # A window without finite bounds: the loop raises as it always did.
        return _footprint_raster_loop(footprints, shape_rc, k, t_now, origin_xy, robot_speed, horizon, margin, grid)
    rows, cols = shape_rc
    # Each footprint's window of sub-cells (clipped to the raster; as in the loop, in floats first
    # so that huge radii do not overflow).
    c0, c1 = np.clip(lo_x, 0, cols).astype(np.int64), np.clip(hi_x, 0, cols).astype(np.int64)
    r0, r1 = np.clip(lo_y, 0, rows).astype(np.int64), np.clip(hi_y, 0, rows).astype(np.int64)
    keep = np.flatnonzero((c0 < c1) & (r0 < r1))
    if len(keep) == 0:
        return grid
    # Windows padded to a common size, in groups of similar sizes (within a factor 2 per axis)
    # and chunks of at most about a million sub-cells.
    nh, nw = r1[keep] - r0[keep], c1[keep] - c0[keep]
    group = (np.ceil(np.log2(nh)).astype(np.int64) << 32) | np.ceil(np.log2(nw)).astype(np.int64)
    order = np.argsort(group, kind="stable")
    bounds = np.flatnonzero(np.diff(group[order])) + 1
    for members in np.split(keep[order], bounds):
        hm, wm = int((r1[members] - r0[members]).max()), int((c1[members] - c0[members]).max())
        per = max(1, (1 << 20) // (hm * wm))
        for j0 in range(0, len(members), per):
            _mark(grid, footprints, members[j0 : j0 + per], hm, wm, r0, r1, c0, c1, r_max, h, slack, t_now,
                  t_cap, origin_xy if inflate else None, robot_speed)
    return grid


def _mark(grid, footprints: Footprints, ids, hm: int, wm: int, r0, r1, c0, c1, r_max, h: float, slack: float,
          t_now: float, t_cap: float, origin_xy, robot_speed) -> None:
    """Mark the sub-cells of footprints ``ids`` in their windows padded to ``hm`` x ``wm``: the loop's
    arithmetic element for element (so the same bits), on (n, hm, wm) arrays."""
    col = c0[ids, None] + np.arange(wm)  # (n, wm)
    row = r0[ids, None] + np.arange(hm)  # (n, hm)
    xs = (col + 0.5) * h
    ys = (row + 0.5) * h
    cx, cy = footprints.centers[ids, 0], footprints.centers[ids, 1]
    dx = np.abs(xs - cx[:, None])
    dy = np.abs(ys - cy[:, None])
    r = r_max[ids]
    disc = footprints.shape == "disc"
    if origin_xy is None:
        if disc:
            hit = (dy * dy)[:, :, None] + (dx * dx)[:, None, :] <= (r * r)[:, None, None]
        else:
            hit = (dy <= r[:, None])[:, :, None] & (dx <= r[:, None])[:, None, :]
    else:
        dx3, dy3 = dx[:, None, :], dy[:, :, None]
        dist = np.hypot(dx3, dy3) if disc else np.maximum(dx3, dy3)
        ox, oy = origin_xy
        reach = np.hypot(xs[:, None, :] - ox, ys[:, :, None] - oy) + h * np.sqrt(0.5)
        t_arr = np.minimum(t_now + reach / robot_speed, t_cap)
        base = footprints.base_radius[ids, None, None]
        speed = footprints.speeds[ids, None, None]
        seen = footprints.seen_at[ids, None, None]
        hit = dist <= base + speed * np.maximum(0.0, t_arr - seen) + slack
    # Padding beyond each window is not part of it.
    hit &= (row < r1[ids, None])[:, :, None] & (col < c1[ids, None])[:, None, :]
    n, i, j = np.nonzero(hit)
    grid[row[n, i], col[n, j]] = True


def _footprint_raster_loop(footprints: Footprints, shape_rc, k: int, t_now, origin_xy, robot_speed, horizon,
                           margin, grid) -> NDArray[np.bool_]:
    """:func:`footprint_raster` one footprint at a time (the reference the vectorised version matches)."""
    rows, cols = shape_rc
    if len(footprints) == 0:
        return grid
    h = 1.0 / k
    slack = margin + (h * np.sqrt(0.5) if footprints.shape == "disc" else 0.5 * h)
    inflate = origin_xy is not None and robot_speed is not None and horizon > 0
    t_cap = t_now + (horizon if inflate else 0.0)
    r_max = footprints.radii(t_cap) + slack
    for i in range(len(footprints)):
        cx, cy = footprints.centers[i]
        r = r_max[i]
        c0, c1 = max(0, int(np.floor((cx - r) * k))), min(cols, int(np.ceil((cx + r) * k)) + 1)
        r0, r1 = max(0, int(np.floor((cy - r) * k))), min(rows, int(np.ceil((cy + r) * k)) + 1)
        if c0 >= c1 or r0 >= r1:
            continue
        xs = (np.arange(c0, c1) + 0.5) * h
        ys = (np.arange(r0, r1) + 0.5) * h
        dx = np.abs(xs - cx)
        dy = np.abs(ys - cy)
        if not inflate:
            # Fast path: squared distances from 1D terms, one 2D compare.
            if footprints.shape == "disc":
                grid[r0:r1, c0:c1] |= (dy * dy)[:, None] + (dx * dx)[None, :] <= r * r
            else:
                grid[r0:r1, c0:c1] |= (dy <= r)[:, None] & (dx <= r)[None, :]
            continue
        dx, dy = dx[None, :], dy[:, None]
        dist = np.hypot(dx, dy) if footprints.shape == "disc" else np.maximum(dx, dy)
        ox, oy = origin_xy
        # Latest earliest-arrival over the sub-cell (its farthest point from
        # the robot): points reached later meet a larger footprint.
        reach = np.hypot(xs[None, :] - ox, ys[:, None] - oy) + h * np.sqrt(0.5)
        t_arr = np.minimum(t_now + reach / robot_speed, t_cap)
        rad = footprints.base_radius[i] + footprints.speeds[i] * np.maximum(0.0, t_arr - footprints.seen_at[i])
        hit = dist <= rad + slack
        grid[r0:r1, c0:c1] |= hit
    return grid
