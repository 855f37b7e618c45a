"""Risk-bounded radius of the world's ``random-walk`` obstacle motion (``footprint = risk``).

Model (``ompl_checkreset/world.py``): every step an obstacle draws uniformly
one of 9 moves ``Y``: stay, the 4 axis moves of length ``L``, the 4 diagonal
moves of length ``L``; steps are independent; open space (walls: below).
:func:`random_walk_radius` returns ``R`` with ``P(|D_n| >= R) <= eps`` for the
displacement ``D_n`` after ``n`` steps, and ``R <= n L`` (the worst case).

Derivation (``L = 1``; the radius scales with ``L``). ``u`` is a unit vector at angle ``a``.

1. Jacobi-Anger over the 8 move directions gives
   ``M_a(l) = E exp(l u.Y) = 1/9 + 8/9 [I_0(l) + 2 sum_q I_8q(l) cos(8 q a)]``;
   every ``I_8q(l) > 0``, so the axes are the worst direction:
   ``M_a(l) <= M(l) = (3 + 2 cosh l + 4 cosh(l / sqrt 2)) / 9``.
2. ``I_0(l |x|) = (1/2pi) int exp(l u_a.x) da`` is positive and increasing in
   ``|x|``, so for every ``l > 0`` (Markov, then independence of the steps)
   ``P(|D_n| >= R) <= E I_0(l |D_n|) / I_0(l R) = (1/2pi) int M_a(l)^n da / I_0(l R) <= M(l)^n / I_0(l R)``.
3. Hence ``R(n) = min_l h^-1(n log M(l) + log(1/eps)) / l`` with ``h = log I_0``.
   ``h`` is a cumulant generating function (of ``cos`` of a uniform angle), so
   convex; ``h^-1`` is concave, ``R`` is a minimum of concave functions of
   ``n`` and so is ``min(n, R(n))``: :mod:`validity.footprints` relies on it.

Numerics, each step on the safe side: the minimum runs over a fixed grid of
``l`` (any ``l`` gives a valid bound; a fixed family keeps the concavity);
``h^-1`` is replaced by the minimum of its tangents on a grid of arguments
(above it, as it is concave; roots by Newton from above); the result gets a
relative slack of 1e-9. Per ``eps`` the radii of whole step counts are
tabulated once (grown by doubling), so a lookup is an array index.

Fractional step counts are rounded up. While the obstacle moves at constant
velocity within a step, after ``k + f`` steps (``0 <= f <= 1``) it is at
``D_k + f Y`` and ``M_a(f l) <= M_a(l)`` (``M_a`` is even and convex), so
the bound for ``k + 1`` steps holds. This assumes the sightings fall on step
boundaries, as in the world (checks happen between steps), or a move in
progress independent of the sighting.

Walls are ignored: near a wall only the valid moves are drawn, which can
spread the walk faster along the wall (a corridor admitting only the two
moves along it has a variance of 2/3 per step along it, against 4/9 here).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

# scipy.special (0.2 s to import) is imported by the functions that need it: importing
# this module, and with it the whole package, stays cheap.

# Chernoff parameters l (for a unit step); 256 points, ratio 1.05 between neighbours
# (the minimum is flat: the loss against the exact minimum is about 1e-3 relative).
_LAMBDAS = np.geomspace(1e-4, 30.0, 256)
_LOG_MGF = np.log((3.0 + 2.0 * np.cosh(_LAMBDAS) + 4.0 * np.cosh(_LAMBDAS / np.sqrt(2.0))) / 9.0)
# Tangent grid of h^-1 on [0, _Y_MAX]; beyond it a parameter is not used (the bound
# falls back to the worst case only if no parameter stays below, i.e. eps < ~1e-80).
_Y_MAX = 400.0
_DY = 0.02
_REL_SLACK = 1e-9
_TABLE_CAP = 1 << 16  # step counts above this are computed, not tabulated

_tangents: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
_tables: dict[float, NDArray[np.float64]] = {}


def _log_i0(z: NDArray) -> NDArray:
    from scipy.special import i0e

    return np.log(i0e(z)) + z


def _inverse_log_i0_tangents() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(z_k, slope_k)``: ``h(z_k) = y_k = k * _DY`` and ``1 / h'(z_k)``, ``h = log I_0``."""
    global _tangents
    if _tangents is None:
        from scipy.special import i0e, i1e

        y = np.arange(1, round(_Y_MAX / _DY) + 2) * _DY
        z = y + 2.0 * np.sqrt(y) + 1.0  # h(z) >= y here; Newton on a convex h stays above the root
        assert np.all(_log_i0(z) >= y)
        for _ in range(50):  # quadratic: about 7 iterations, then rounding noise
            step = (_log_i0(z) - y) * i0e(z) / i1e(z)
            z = z - step
            if np.all(np.abs(step) <= 1e-12 * z):
                break
        z = np.concatenate([[0.0], z])
        slope = np.concatenate([[np.inf], i0e(z[1:]) / i1e(z[1:])])
        _tangents = (z, slope)
    return _tangents


def _inverse_log_i0_upper(y: NDArray) -> NDArray:
    """An upper bound of ``h^-1(y)``, concave in ``y`` (a minimum of tangents); ``inf`` above the grid."""
    z, slope = _inverse_log_i0_tangents()
    k = np.clip(np.floor(y / _DY).astype(np.int64), 0, len(z) - 2)
    with np.errstate(invalid="ignore"):
        lo = np.where(k == 0, np.inf, z[k] + slope[k] * (y - k * _DY))
    hi = z[k + 1] + slope[k + 1] * (y - (k + 1) * _DY)
    return np.where(y > _Y_MAX, np.inf, np.minimum(lo, hi))


def _unit_radii(eps: float, steps: NDArray) -> NDArray[np.float64]:
    """``min(n, R(n))`` for unit steps, computed (not tabulated), for float counts ``n >= 0``."""
    n = np.asarray(steps, dtype=float).reshape(-1)
    out = np.empty(len(n))
    c = np.log(1.0 / eps)
    for i in range(0, len(n), 2048):
        nn = n[i : i + 2048, None]
        r = np.min(_inverse_log_i0_upper(nn * _LOG_MGF[None, :] + c) / _LAMBDAS[None, :], axis=1)
        out[i : i + 2048] = np.minimum(nn[:, 0], r * (1.0 + _REL_SLACK))
    return out


def _check_eps(eps: float) -> float:
    e = float(eps)
    if not 0.0 < e < 1.0:
        raise ValueError(f"eps: must be in (0, 1), got {eps!r}")
    return e


def unit_radius_table(eps: float, n_max: int) -> NDArray[np.float64]:
    """Read-only table ``T`` with ``T[n] = random_walk_radius(n, 1.0, eps)`` for ``n = 0 .. >= n_max``.

    ``T`` is non-decreasing and concave (up to rounding), ``T[n] <= n``.
    Cached per ``eps`` (about 0.1 s per 10 000 steps to build); raises
    ``ValueError`` above ``2**16`` steps (:func:`unit_radii` computes those).
    """
    e = _check_eps(eps)
    if n_max > _TABLE_CAP:
        raise ValueError(f"n_max: at most {_TABLE_CAP}, got {n_max}")
    table = _tables.get(e)
    if table is None or len(table) <= n_max:
        old = 0 if table is None else len(table)
        size = min(_TABLE_CAP + 1, max(64, 2 * old, n_max + 1))
        new = _unit_radii(e, np.arange(old, size, dtype=float))
        table = new if table is None else np.concatenate([table, new])
        table.flags.writeable = False
        _tables[e] = table
    return table


def unit_radii(eps: float, steps: NDArray[np.int64]) -> NDArray[np.float64]:
    """``T[steps]`` for an integer array ``steps >= 0`` of any size (tabulated up to ``2**16``)."""
    n_max = int(steps.max(initial=0))
    if n_max <= _TABLE_CAP:
        return unit_radius_table(eps, n_max)[steps]
    out = np.empty(steps.shape)
    small = steps <= _TABLE_CAP
    out[small] = unit_radius_table(eps, int(steps[small].max(initial=0)))[steps[small]]
    out[~small] = _unit_radii(_check_eps(eps), steps[~small])
    return out


def random_walk_radius(steps: ArrayLike, step_length: ArrayLike, eps: float) -> float | NDArray[np.float64]:
    """A radius ``R`` with ``P(|displacement| >= R) <= eps`` after ``steps`` steps of the random walk.

    Open space, the world's 9-move walk with moves of length ``step_length``
    (see the module docstring for the derivation). ``R <= steps * step_length``
    (the worst case), non-decreasing in ``steps``, non-increasing in ``eps``.
    Fractional ``steps`` are rounded up. Broadcasts ``steps`` against
    ``step_length``; a float for scalar inputs.
    """
    e = _check_eps(eps)
    n = np.ceil(np.asarray(steps, dtype=float))
    length = np.asarray(step_length, dtype=float)
    if not np.all(np.isfinite(n)) or np.any(n < 0):
        raise ValueError("steps: must be finite and non-negative")
    if np.any(length < 0) or not np.all(np.isfinite(length)):
        raise ValueError("step_length: must be finite and non-negative")
    out = length * unit_radii(e, n.astype(np.int64))
    return float(out) if out.ndim == 0 else out
