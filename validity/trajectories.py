"""Contacts between two timed paths: other robots as obstacles whose motion is announced.

A timed path is ``(knots (M, 2), times (M,))`` with non-decreasing times: the
mover goes at constant velocity between consecutive knots and, after the last
one, holds there for ever (before the first it is taken to be at the first).
Between two consecutive breakpoints of either path, both move at constant
velocity, so their separation is a quadratic's square root in time and the
first instant it drops to a distance is exact: no sampling, no tolerance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _at(knots: NDArray, times: NDArray, t: NDArray) -> NDArray[np.float64]:
    """(T, 2) positions at times ``t`` (clamped to the ends: the hold before and after)."""
    if len(knots) == 1:
        return np.broadcast_to(knots[0], (len(t), 2)).copy()
    return np.column_stack([np.interp(t, times, knots[:, 0]), np.interp(t, times, knots[:, 1])])


def first_contact(
    a_knots: ArrayLike,
    a_times: ArrayLike,
    b_knots: ArrayLike,
    b_times: ArrayLike,
    distance: float,
    t_from: float,
    t_to: float = np.inf,
) -> float:
    """The first time in ``[t_from, t_to]`` at which ``a`` and ``b`` are within ``distance``; ``inf`` if never.

    Closed: being exactly ``distance`` apart counts as a contact. ``t_to``
    may be ``inf``: after both paths end they hold, so the answer is decided
    by their last breakpoint.
    """
    ak = np.asarray(a_knots, dtype=float).reshape(-1, 2)
    at = np.asarray(a_times, dtype=float).reshape(-1)
    bk = np.asarray(b_knots, dtype=float).reshape(-1, 2)
    bt = np.asarray(b_times, dtype=float).reshape(-1)
    if len(ak) != len(at) or len(bk) != len(bt) or not len(ak) or not len(bk):
        raise ValueError("each path needs as many times as knots, and at least one")
    # Past the last breakpoint of both, nothing moves: that breakpoint decides.
    last = max(t_from, float(at[-1]), float(bt[-1]))
    end = min(t_to, last)
    cuts = np.concatenate([at, bt])
    cuts = np.unique(np.concatenate([[t_from, end], cuts[(cuts > t_from) & (cuts < end)]]))
    rel = _at(ak, at, cuts) - _at(bk, bt, cuts)  # (T, 2) a - b at each breakpoint
    d2 = distance * distance
    c = np.sum(rel * rel, axis=1) - d2
    if c[0] <= 0:
        return float(t_from)
    if len(cuts) == 1:
        return np.inf
    r0, w = rel[:-1], np.diff(rel, axis=0)  # relative motion on each piece, s in [0, 1]
    a = np.sum(w * w, axis=1)
    b = np.sum(r0 * w, axis=1)
    disc = b * b - a * c[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where((a > 0) & (disc >= 0), (-b - np.sqrt(np.maximum(disc, 0.0))) / a, np.inf)
    # The piece's end point itself (a root at s = 1 lost to rounding is found there).
    s = np.where(c[1:] <= 0, np.minimum(s, 1.0), s)
    s = np.where((s >= 0) & (s <= 1), s, np.inf)
    if not np.isfinite(s).any():
        return np.inf
    when = cuts[:-1] + np.where(np.isfinite(s), s, 0.0) * np.diff(cuts)
    return float(np.min(np.where(np.isfinite(s), when, np.inf)))


def hold(point: ArrayLike, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The timed path of a mover that stays at ``point`` from ``t`` on."""
    return np.asarray(point, dtype=float).reshape(1, 2).copy(), np.array([float(t)])
