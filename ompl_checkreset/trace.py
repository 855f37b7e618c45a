"""The trace of an episode: arrays per step, saved as ``.npz`` (docs/trace.md)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError


@dataclass(frozen=True, eq=False)
class Trace:
    """Everything needed to replay and audit an episode.

    Continuous coordinates in cell units, x along columns, y along rows.

    Attributes:
        time: (T+1,) time of each recorded instant.
        robot: (T+1, 2) robot centre.
        obstacles: (T+1, N, 2) true obstacle centres.
        robot_radius, obstacle_radius (N,), robot_speed (cells per time unit),
        obstacle_speed (N,) speed bounds, dt, start (2,), goal (2,), goal_tolerance.
        checks: (K,) step indices at which a check happened (before that step's motion).
        static_map: (H, W) bool, True = blocked.
        plan_steps: (P,) step index at which each adopted plan was made.
        plan_offsets: (P+1,) plan ``i`` is ``plan_points[plan_offsets[i]:plan_offsets[i+1]]``.
        plan_points: (sum M_i, 2) plan vertices.
        plan_times: (sum M_i,) their arrival times.
        seed: the episode seed.
        seen_step: (T+1, N) step index of the last sighting of each obstacle
            known when step k was decided (row T repeats row T-1); footprint k
            of obstacle i is centred at ``obstacles[seen_step[k, i], i]``; ``-1``:
            not seen yet (a limited sensor, docs/concepts.md).
        footprint: footprint model, ``"disc"``, ``"square"`` or ``"risk"``.
        risk_eps: the risk model's exceedance probability (``nan`` unless
            ``footprint == "risk"``; traces written before it existed load as ``nan``).
    """

    time: NDArray[np.float64]
    robot: NDArray[np.float64]
    obstacles: NDArray[np.float64]
    robot_radius: float
    obstacle_radius: NDArray[np.float64]
    robot_speed: float
    obstacle_speed: NDArray[np.float64]
    dt: float
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    goal_tolerance: float
    checks: NDArray[np.int64]
    static_map: NDArray[np.bool_]
    plan_steps: NDArray[np.int64]
    plan_offsets: NDArray[np.int64]
    plan_points: NDArray[np.float64]
    plan_times: NDArray[np.float64]
    seed: int
    seen_step: NDArray[np.int64]
    footprint: str
    risk_eps: float = float("nan")

    @property
    def steps(self) -> int:
        return len(self.time) - 1

    def plan(self, i: int) -> tuple[NDArray, NDArray]:
        """Plan ``i``'s (vertices (M, 2), arrival times (M,))."""
        a, b = self.plan_offsets[i], self.plan_offsets[i + 1]
        return self.plan_points[a:b], self.plan_times[a:b]

    def save(self, path: str | Path) -> None:
        """Write an uncompressed ``.npz`` with one array per field, at exactly ``path``."""
        # A file object, because np.savez appends ".npz" to a name without it.
        with Path(path).open("wb") as f:
            np.savez(f, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """Read a trace written by :meth:`save`; :class:`ConfigError` if it is not one."""
        try:
            z = np.load(Path(path), allow_pickle=False)
        except OSError as e:
            raise ConfigError("trace", f"cannot read {str(path)!r}: {e.strerror or e}") from None
        except Exception as e:  # numpy raises EOFError, ValueError, BadZipFile... on non-npz input
            raise ConfigError("trace", f"{str(path)!r} is not a trace file (.npz): {type(e).__name__}") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise ConfigError("trace", f"{str(path)!r} is not a trace file (.npz): a single array")
        try:
            with z:
                data = {k: z[k] for k in z.files}
        except Exception as e:
            raise ConfigError("trace", f"{str(path)!r} is a damaged .npz file: {type(e).__name__}") from None
        missing = [f.name for f in fields(cls) if f.name not in data and f.name != "risk_eps"]
        if missing:
            raise ConfigError("trace", f"{str(path)!r} lacks fields: {', '.join(missing)}")
        kw = {f.name: data[f.name] for f in fields(cls) if f.name in data}
        for name in ("robot_radius", "robot_speed", "dt", "goal_tolerance"):
            kw[name] = float(kw[name])
        kw["seed"] = int(kw["seed"])
        kw["footprint"] = str(kw["footprint"])
        if "risk_eps" in kw:
            kw["risk_eps"] = float(kw["risk_eps"])
        return cls(**kw)

    def equals(self, other: Trace) -> bool:
        """Field-by-field exact equality."""
        def same(a, b) -> bool:
            a, b = np.asarray(a), np.asarray(b)
            nan_ok = a.dtype.kind == "f" and b.dtype.kind == "f"  # risk_eps is nan for worst-case traces
            return bool(np.array_equal(a, b, equal_nan=nan_ok))

        return all(same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))
