"""A constant-velocity Kalman filter per obstacle, fed by check observations (the early warning).

State per obstacle ``[x, y, vx, vy]``; a check observes ``(x, y)`` exactly up
to ``measurement_std``; between observations the velocity follows a white-
noise acceleration of spectral density ``accel_std**2``. Written here rather
than taken from ``filterpy``: it is 40 lines, vectorized over all obstacles
at once (filterpy filters one target per object), and needs no dependency.

The filter only *predicts*; it never shrinks a footprint. The loop uses it
to check earlier when a predicted course crosses the plan soon
(``CheckResetConfig.kalman``), never to skip a check the footprint rule
requires.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


class ConstantVelocityKF:
    """Filters for ``n`` obstacles (vectorized)."""

    def __init__(self, n: int, *, accel_std: float = 0.1, measurement_std: float = 0.05,
                 initial_speed_std: float = 1.0):
        self.x = np.zeros((n, 4))
        self.P = np.tile(np.diag([1e6, 1e6, initial_speed_std**2, initial_speed_std**2]), (n, 1, 1))
        self.t = np.zeros(n)
        self.seen = np.zeros(n, dtype=bool)
        self._q = accel_std**2
        self._r = measurement_std**2

    def _transition(self, dt: NDArray) -> tuple[NDArray, NDArray]:
        k = len(dt)
        F = np.tile(np.eye(4), (k, 1, 1))
        F[:, 0, 2] = F[:, 1, 3] = dt
        q = self._q
        Q = np.zeros((k, 4, 4))
        for i in (0, 1):
            Q[:, i, i] = q * dt**3 / 3
            Q[:, i, i + 2] = Q[:, i + 2, i] = q * dt**2 / 2
            Q[:, i + 2, i + 2] = q * dt
        return F, Q

    def update(self, ids: ArrayLike, positions: ArrayLike, t: float) -> None:
        """Fold in observations of obstacles ``ids`` at ``positions`` (k, 2) made at time ``t``."""
        ids = np.asarray(ids, dtype=int)
        if ids.size == 0:
            return
        z = np.asarray(positions, dtype=float).reshape(-1, 2)
        first = ~self.seen[ids]
        # A first sighting sets the position; the velocity stays unknown (wide prior).
        self.x[ids[first], :2] = z[first]
        self.x[ids[first], 2:] = 0.0
        self.P[ids[first]] = np.diag([self._r, self._r, 1.0, 1.0])
        self.t[ids[first]] = t
        self.seen[ids] = True
        old = ids[~first]
        if old.size:
            F, Q = self._transition(t - self.t[old])
            x = np.einsum("kij,kj->ki", F, self.x[old])
            P = F @ self.P[old] @ F.transpose(0, 2, 1) + Q
            S = P[:, :2, :2] + self._r * np.eye(2)
            K = P[:, :, :2] @ np.linalg.inv(S)  # (k, 4, 2)
            innov = z[~first] - x[:, :2]
            self.x[old] = x + np.einsum("kij,kj->ki", K, innov)
            H = np.zeros((1, 2, 4))
            H[0, 0, 0] = H[0, 1, 1] = 1.0
            self.P[old] = (np.eye(4) - K @ H) @ P
            self.t[old] = t

    def predict(self, t: float | NDArray) -> NDArray[np.float64]:
        """Predicted (mean) positions at time(s) ``t``: (N, 2), or (T, N, 2) for an array of times."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        dt = times[:, None] - self.t[None, :]
        out = self.x[None, :, :2] + dt[..., None] * self.x[None, :, 2:]
        return out[0] if np.ndim(t) == 0 else out

    def velocity(self) -> NDArray[np.float64]:
        """(N, 2) estimated velocities."""
        return self.x[:, 2:].copy()
