"""Willms and Yang's distance-propagating dynamic system (IEEE Trans. SMC-B 36(4), 2006).

Every grid cell holds an estimate of the distance to the nearest target.
Targets hold 0, barrier cells a large value, and every other cell takes the
minimum over its 8 neighbours of (neighbour's value + step length, 1 or
sqrt 2); a diagonal step is allowed only where both orthogonal neighbours are
free (no corner cutting, the Moving AI convention). The robot steps to the
neighbour its cell points to.

Arrays are indexed ``[row = y, col = x]``; targets are given as ``(x, y)``
cells. All updates are whole-grid numpy operations; no Python loop runs over
cells.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

BARRIER = 1e9  # value reported for barrier cells
SQRT2 = math.sqrt(2.0)

# (d_row, d_col, step length) of the 8 neighbour moves.
MOVES = [(dr, dc, SQRT2 if dr and dc else 1.0) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def shift(a: NDArray, dr: int, dc: int, fill) -> NDArray:
    """``out[r, c] = a[r + dr, c + dc]`` (``fill`` outside the array)."""
    h, w = a.shape
    out = np.full_like(a, fill)
    rs, re = max(0, -dr), min(h, h - dr)
    cs, ce = max(0, -dc), min(w, w - dc)
    out[rs:re, cs:ce] = a[rs + dr : re + dr, cs + dc : ce + dc]
    return out


def move_costs(free: NDArray[np.bool_]) -> list[NDArray[np.float64]]:
    """Per move of :data:`MOVES`, the cost of stepping from the neighbour into each cell:
    the step length where allowed (both cells free, and for diagonals both
    orthogonal neighbours free), ``inf`` elsewhere."""
    out = []
    for dr, dc, step in MOVES:
        ok = free & shift(free, dr, dc, False)
        if dr and dc:
            ok &= shift(free, dr, 0, False) & shift(free, 0, dc, False)
        out.append(np.where(ok, step, np.inf))
    return out


def jacobi_sweep(values: NDArray, costs: list[NDArray[np.float64]], target_mask: NDArray[np.bool_]) -> NDArray:
    """One whole-grid update of the dynamic system: every non-target cell takes
    min over its neighbours of (value + step cost); targets stay 0. Values may
    rise as well as fall (the cell's own old value is not in the minimum)."""
    h, w = values.shape
    new = np.full_like(values, np.inf)
    for (dr, dc, _), cost in zip(MOVES, costs, strict=True):
        # new[r, c] = min(new[r, c], values[r + dr, c + dc] + cost[r, c]) on the overlap.
        rs, re, cs, ce = max(0, -dr), min(h, h - dr), max(0, -dc), min(w, w - dc)
        cand = values[rs + dr : re + dr, cs + dc : ce + dc] + cost[rs:re, cs:ce]
        np.minimum(new[rs:re, cs:ce], cand, out=new[rs:re, cs:ce])
    new[target_mask] = 0.0
    return new


def _directional_pass(v: NDArray, free: NDArray[np.bool_], axis: int, reverse: bool) -> bool:
    """Gauss-Seidel pass along ``axis``: each line updated from the one before it,
    vectorized along the line. Returns whether anything changed."""
    if axis == 1:  # work on columns through the transposed view
        return _directional_pass(v.T, free.T, 0, reverse)
    h = v.shape[0]
    rows = range(h - 2, -1, -1) if reverse else range(1, h)
    d = 1 if reverse else -1  # the previous line is r + d
    changed = False
    for r in rows:
        p = r + d
        prev, cur_free, prev_free = v[p], free[r], free[p]
        cand = np.where(prev_free, prev + 1.0, np.inf)
        # Diagonals from (p, c - 1) and (p, c + 1): both orthogonals (r, c -+ 1) and (p, c) free.
        diag = np.full_like(prev, np.inf)
        ok_l = prev_free[:-1] & prev_free[1:] & cur_free[:-1]
        diag[1:] = np.where(ok_l, prev[:-1] + SQRT2, np.inf)
        ok_r = prev_free[1:] & prev_free[:-1] & cur_free[1:]
        diag[:-1] = np.minimum(diag[:-1], np.where(ok_r, prev[1:] + SQRT2, np.inf))
        best = np.where(cur_free, np.minimum(cand, diag), np.inf)
        better = best < v[r]
        if better.any():
            v[r] = np.where(better, best, v[r])
            changed = True
    return changed


def distance_field(
    free: ArrayLike, targets: ArrayLike, sweeps: int | None = None
) -> tuple[NDArray[np.float64], int]:
    """The dynamic system's field: (values [H, W], sweeps done).

    Args:
        free: bool [H, W], ``True`` where the robot may be (row = y, col = x).
        targets: int [K, 2] target cells as (x, y); they must be free.
        sweeps: ``None`` runs to convergence (exact: the 8-connected,
            no-corner-cutting geodesic distance); an integer runs that many
            whole-grid Jacobi sweeps of the dynamic system from scratch.

    Free cells that cannot reach a target hold ``inf``; barrier cells hold
    :data:`BARRIER`.
    """
    free = np.asarray(free, dtype=bool)
    t = np.asarray(targets, dtype=int).reshape(-1, 2)
    h, w = free.shape
    if t.size and (np.any(t < 0) or np.any(t[:, 0] >= w) or np.any(t[:, 1] >= h)):
        raise ValueError(f"targets must be (x, y) cells inside the {w} x {h} grid")
    if t.size and not free[t[:, 1], t[:, 0]].all():
        raise ValueError("targets must be free cells")
    target_mask = np.zeros_like(free)
    target_mask[t[:, 1], t[:, 0]] = True
    v = np.full(free.shape, np.inf)
    v[target_mask] = 0.0
    done = 0
    if sweeps is None:
        # Converged by alternating-direction Gauss-Seidel passes (the fixed
        # point is the same as the Jacobi system's; it takes far fewer passes).
        changed = True
        while changed:
            changed = False
            for axis, rev in ((0, False), (0, True), (1, False), (1, True)):
                changed |= _directional_pass(v, free, axis, rev)
            done += 1
    else:
        costs = move_costs(free)
        for _ in range(int(sweeps)):
            v = jacobi_sweep(v, costs, target_mask)
            done += 1
    v[~free] = BARRIER
    return v, done


def descend(values: NDArray, cell_xy: tuple[int, int], free: NDArray[np.bool_] | None = None
            ) -> tuple[int, int] | None:
    """The neighbour (x, y) of ``cell_xy`` that its value points to (lowest value + step), or ``None``.

    ``None`` when no allowed neighbour has a finite value.
    """
    x, y = cell_xy
    h, w = values.shape
    best, arg = np.inf, None
    for dr, dc, step in MOVES:
        r, c = y - dr, x - dc  # the neighbour we would step to
        if not (0 <= r < h and 0 <= c < w):
            continue
        if free is not None and (not free[r, c] or (dr and dc and not (free[y - dr, x] and free[y, x - dc]))):
            continue
        val = values[r, c] + step
        if val < best:
            best, arg = val, (c, r)
    return arg if np.isfinite(best) and best < BARRIER else None
