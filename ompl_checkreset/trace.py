"""The trace of an episode: arrays per step, saved as ``.npz`` (docs/trace.md)."""

from __future__ import annotations

import math
import os
import stat
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.errors import ConfigError, quote, shorten
from ompl_checkreset.limits import (
    MAX_OBSTACLE_STEPS,
    MAX_OBSTACLES,
    MAX_PLAN_POINTS,
    MAX_SIDE,
    MAX_SIM_TIME,
    MAX_STEPS,
    MAX_TRACE_BYTES,
    MAX_TRACE_MEMBERS,
    MAX_TRACE_STRING,
    MAX_TRACE_VALUE,
    QUOTE_PATH_CHARS,
)


@dataclass(frozen=True, eq=False)
class Trace:
    """Everything needed to replay and audit an episode.

    Continuous coordinates in cell units, x along columns, y along rows; or, for a
    scenario in metres (``resolution`` set), every position, length and speed in
    metres of the map frame and headings from its +x (:meth:`in_cells` converts back).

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
        robot_heading: (T+1,) the robot's heading at each instant, radians, for a
            robot model with one (``car``, ``reeds-shepp``); ``None`` (absent
            from the file) for the disc robot.
        robot_length, robot_width: a rectangular robot's size, cells, centred on ``robot`` at
            ``robot_heading`` (``robot_radius`` is then its circumscribed disc's, the radius its
            footprints were inflated by); ``None`` (absent from the file) for a disc robot.
        resolution, origin: a trace in metres: the map's metres per cell and its
            lower-left corner's pose ``(x, y, yaw)`` (3,); ``None`` (absent from the
            file) for a trace in cells, which every trace written before them is.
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
    robot_heading: NDArray[np.float64] | None = None
    robot_length: float | None = None
    robot_width: float | None = None
    resolution: float | None = None
    origin: NDArray[np.float64] | None = None

    @property
    def steps(self) -> int:
        return len(self.time) - 1

    @property
    def units(self) -> str:
        """``"m"`` for a trace in metres, else ``"cells"``."""
        return "cells" if self.resolution is None else "m"

    @property
    def frame(self):
        """The map frame of a trace in metres (:class:`~ompl_checkreset.units.MapFrame`), else ``None``."""
        from ompl_checkreset.units import MapFrame

        return None if self.resolution is None else MapFrame(self.resolution, tuple(self.origin))

    def to_metres(self, frame) -> Trace:
        """This trace (in cells) in metres of ``frame``."""
        if self.resolution is not None:
            raise ValueError("the trace is in metres already")
        return self._converted(frame, frame.to_metres, frame.length_to_metres, frame.origin[2],
                               frame.resolution, np.asarray(frame.origin, dtype=float))

    def in_cells(self) -> Trace:
        """This trace in cells (itself when it is): what the audit and the simulator work in."""
        f = self.frame
        if f is None:
            return self
        return self._converted(f, f.to_cells, f.length_to_cells, -f.origin[2], None, None)

    def _converted(self, frame, point, length, turn: float, resolution, origin) -> Trace:
        from dataclasses import replace

        def lengths(v):
            if not np.ndim(v):
                return length(v)
            return np.array([length(x) for x in np.ravel(v)], dtype=float).reshape(np.shape(v))

        return replace(
            self, robot=point(self.robot), obstacles=point(self.obstacles), plan_points=point(self.plan_points),
            start=point(self.start), goal=point(self.goal), robot_radius=lengths(self.robot_radius),
            obstacle_radius=lengths(self.obstacle_radius), robot_speed=lengths(self.robot_speed),
            obstacle_speed=lengths(self.obstacle_speed), goal_tolerance=lengths(self.goal_tolerance),
            robot_heading=None if self.robot_heading is None else self.robot_heading + turn,
            resolution=resolution, origin=origin)

    def plan(self, i: int) -> tuple[NDArray, NDArray]:
        """Plan ``i``'s (vertices (M, 2), arrival times (M,))."""
        a, b = self.plan_offsets[i], self.plan_offsets[i + 1]
        return self.plan_points[a:b], self.plan_times[a:b]

    def save(self, path: str | Path) -> None:
        """Write an uncompressed ``.npz`` with one array per field, at exactly ``path``."""
        # A file object, because np.savez appends ".npz" to a name without it.
        with Path(path).open("wb") as f:
            np.savez(f, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)
                           if getattr(self, f.name) is not None})

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """Read a trace written by :meth:`save`; :class:`ConfigError` (field ``trace``) naming the array at
        fault if it is not one.

        Every array's shape and dtype are checked against the others from the ``.npy``
        headers before any data is read (a header may declare gigabytes), then its
        values: finite floats, indices in range (``docs/trace.md``; the limits are
        :mod:`ompl_checkreset.limits`).
        """
        return cls(**_read_trace(Path(path)))

    def equals(self, other: Trace) -> bool:
        """Field-by-field exact equality."""
        def same(a, b) -> bool:
            if a is None or b is None:
                return a is None and b is None
            a, b = np.asarray(a), np.asarray(b)
            nan_ok = a.dtype.kind == "f" and b.dtype.kind == "f"  # risk_eps is nan for worst-case traces
            return bool(np.array_equal(a, b, equal_nan=nan_ok))

        return all(same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))


# -- reading a trace file ------------------------------------------------------------------------

# Each array's kind and shape; a letter is a size shared by the arrays that name it (T1 = T + 1 instants,
# N obstacles, K checks, P plans, P1 = P + 1, M plan vertices, H x W the map). Checked in this order: an
# array that disagrees with the ones before it is the one named.
_LAYOUT: dict[str, tuple[str, tuple[str | int, ...]]] = {
    "time": ("float", ("T1",)),
    "robot": ("float", ("T1", 2)),
    "obstacles": ("float", ("T1", "N", 2)),
    "robot_radius": ("float", ()),
    "obstacle_radius": ("float", ("N",)),
    "robot_speed": ("float", ()),
    "obstacle_speed": ("float", ("N",)),
    "dt": ("float", ()),
    "start": ("float", (2,)),
    "goal": ("float", (2,)),
    "goal_tolerance": ("float", ()),
    "checks": ("int", ("K",)),
    "static_map": ("bool", ("H", "W")),
    "plan_steps": ("int", ("P",)),
    "plan_offsets": ("int", ("P1",)),
    "plan_points": ("float", ("M", 2)),
    "plan_times": ("float", ("M",)),
    "seed": ("int", ()),
    "seen_step": ("int", ("T1", "N")),
    "footprint": ("str", ()),
    "risk_eps": ("float", ()),
    "robot_heading": ("float", ("T1",)),
    "robot_length": ("float", ()),
    "robot_width": ("float", ()),
    "resolution": ("float", ()),
    "origin": ("float", (3,)),
}
# Traces written before these existed load with nan; robot_heading is absent for a disc robot, the
# rectangle's size for any but a rectangular one, resolution and origin for a trace in cells.
_OPTIONAL = ("risk_eps", "robot_heading", "robot_length", "robot_width", "resolution", "origin")
_KINDS = {"float": "fiu", "int": "iu", "bool": "b", "str": "U"}
# Most a size may be (T1 and N also by their product, below).
_MOST = {"T1": MAX_STEPS + 1, "N": MAX_OBSTACLES, "H": MAX_SIDE, "W": MAX_SIDE, "M": MAX_PLAN_POINTS,
         "K": MAX_STEPS + 1, "P": MAX_STEPS + 1}


class _ArrayError(Exception):
    """One array is wrong (turned into the ConfigError naming the file and the array)."""

    def __init__(self, name: str, message: str):
        super().__init__(f"{name}: {message}")


def _read_trace(path: Path) -> dict[str, Any]:
    where = quote(str(path), QUOTE_PATH_CHARS)

    def refuse(message: str) -> ConfigError:
        return ConfigError("trace", f"{where}: {message}")

    try:
        f = path.open("rb")
    except OSError as e:
        raise ConfigError("trace", f"cannot read {where}: {e.strerror or e}") from None
    with f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise refuse("is not a regular file (a trace is a zip archive, read by seeking)")
        if st.st_size > MAX_TRACE_BYTES:
            raise refuse(f"is {st.st_size} bytes; a trace may have at most {MAX_TRACE_BYTES} "
                         f"({MAX_TRACE_BYTES / 2**20:g} MiB)")
        if f.read(6) == b"\x93NUMPY":
            raise refuse("is a single array (.npy), not a trace file (.npz)")
        f.seek(0)
        try:
            with zipfile.ZipFile(f) as z:
                return _read_members(z, refuse)
        except _ArrayError as e:
            raise refuse(str(e)) from None
        except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError) as e:
            raise refuse(f"is not a trace file (.npz): {shorten(e, QUOTE_PATH_CHARS)}") from None


def _read_members(z: zipfile.ZipFile, refuse) -> dict[str, Any]:
    infos = z.infolist()
    if len(infos) > MAX_TRACE_MEMBERS:
        raise refuse(f"has {len(infos)} members; a trace has {len(_LAYOUT)} (at most {MAX_TRACE_MEMBERS} allowed)")
    members = {i.filename.removesuffix(".npy"): i for i in infos if i.filename.endswith(".npy")}
    missing = [k for k in _LAYOUT if k not in members and k not in _OPTIONAL]
    if missing:
        names = ", ".join(missing[:6]) + (", ..." if len(missing) > 6 else "")
        raise refuse(f"lacks {len(missing)} of a trace's arrays: {names}")
    names = [k for k in _LAYOUT if k in members]
    # 1. Shapes and dtypes, from the headers alone.
    headers = {k: _header(z, members[k], k) for k in names}
    sizes: dict[str, int] = {}
    for k in names:
        _check_layout(k, *headers[k], sizes)
    total = sum(math.prod(shape) * dtype.itemsize for shape, dtype in headers.values())
    if total > MAX_TRACE_BYTES:
        raise refuse(f"declares {total} bytes of arrays; a trace may have at most {MAX_TRACE_BYTES}")
    # 2. The data, then the values.
    arrays = {k: _data(z, members[k], k, headers[k]) for k in names}
    return _check_values(arrays)


def _header(z: zipfile.ZipFile, info: zipfile.ZipInfo, name: str) -> tuple[tuple[int, ...], np.dtype]:
    try:
        with z.open(info) as f:
            shape, _, dtype = _read_header(f)
    except _ArrayError:
        raise
    except Exception as e:  # zipfile, zlib and numpy raise their own on damaged input
        raise _ArrayError(name, f"damaged array header ({type(e).__name__}: {shorten(e, 80)})") from None
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None:
        raise _ArrayError(name, f"must be a plain array, got dtype {shorten(dtype, 40)} (objects are never loaded)")
    return shape, dtype


def _read_header(f: IO[bytes]) -> tuple[tuple[int, ...], bool, np.dtype]:
    version = np.lib.format.read_magic(f)
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(f)
    if version == (2, 0):
        return np.lib.format.read_array_header_2_0(f)
    raise ValueError(f".npy format version {version[0]}.{version[1]} (1.0 and 2.0 are read)")


def _check_layout(name: str, shape: tuple[int, ...], dtype: np.dtype, sizes: dict[str, int]) -> None:
    kind, spec = _LAYOUT[name]
    if dtype.kind not in _KINDS[kind] and not (kind == "int" and dtype.kind == "f" and 0 in shape):
        want = {"float": "numbers", "int": "integers", "bool": "booleans", "str": "a string"}[kind]
        raise _ArrayError(name, f"must hold {want}, got dtype {dtype}")
    if kind == "str" and dtype.itemsize > 4 * MAX_TRACE_STRING:
        raise _ArrayError(name, f"must be a short string, got one of {dtype.itemsize // 4} characters")
    shown = _fill(spec, {"T1": "T+1", "P1": "P+1"})
    if len(shape) != len(spec):
        raise _ArrayError(name, f"must have shape {shown}, got {shape}")
    for d, n in zip(spec, shape, strict=True):
        if isinstance(d, int):
            want = d
        elif d == "P1":  # plan_steps, read before, set P
            want = sizes["P"] + 1
        else:
            if d not in sizes:
                low = 1 if d in ("T1", "H", "W") else 0
                if not low <= n <= _MOST[d]:
                    raise _ArrayError(name, f"must have shape {shown} with {d} in [{low}, {_MOST[d]}], got {shape}")
                sizes[d] = n
            want = sizes[d]
        if n != want:
            raise _ArrayError(name, f"must have shape {shown} = {_fill(spec, sizes)}, got {shape}")
    if "N" in spec and (sizes["T1"] - 1) * sizes["N"] > MAX_OBSTACLE_STEPS:
        raise _ArrayError(name, f"holds {sizes['T1'] - 1} steps of {sizes['N']} obstacles; at most "
                          f"{MAX_OBSTACLE_STEPS:.0e} obstacle-steps are allowed")


def _fill(spec: tuple[str | int, ...], sizes: dict[str, Any]) -> str:
    """``spec`` as a shape, its letters replaced by ``sizes`` where known (``P1`` by ``P + 1``)."""
    def one(d: str | int) -> str:
        if d == "P1" and "P1" not in sizes:
            return str(sizes["P"] + 1) if "P" in sizes else "P+1"
        return str(sizes.get(d, d)) if isinstance(d, str) else str(d)

    return "(" + ", ".join(one(d) for d in spec) + ("," if len(spec) == 1 else "") + ")"


def _data(z: zipfile.ZipFile, info: zipfile.ZipInfo, name: str, header: tuple) -> np.ndarray:
    try:
        with z.open(info) as f:
            a = np.lib.format.read_array(f, allow_pickle=False)
    except Exception as e:
        raise _ArrayError(name, f"damaged array data ({type(e).__name__}: {shorten(e, 80)})") from None
    if a.shape != header[0]:
        raise _ArrayError(name, f"damaged array: header and data disagree ({a.shape} read)")
    kind = _LAYOUT[name][0]
    if kind == "float":
        return a.astype(np.float64)
    if kind == "int":
        if a.dtype.kind == "u" and a.size and a.max() >= 2**63:
            raise _ArrayError(name, "holds integers of 2**63 or more")
        return a.astype(np.int64)
    return a


def _check_values(a: dict[str, np.ndarray]) -> dict[str, Any]:
    """The trace's fields from its arrays, once every value is checked."""
    from ompl_checkreset.scenario import FOOTPRINTS

    steps = len(a["time"]) - 1
    footprint = str(a["footprint"])
    if footprint not in FOOTPRINTS:
        raise _ArrayError("footprint", f"must be one of {', '.join(FOOTPRINTS)}, got {quote(footprint)}")
    eps = float(a["risk_eps"]) if "risk_eps" in a else math.nan
    if footprint == "risk" and not 0 < eps < 1:
        raise _ArrayError("risk_eps", f"must be in (0, 1) for risk footprints, got {eps!r}")
    if not (math.isnan(eps) or 0 <= eps <= 1):
        raise _ArrayError("risk_eps", f"must be nan or a probability, got {eps!r}")
    for name, (kind, _) in _LAYOUT.items():
        if kind != "float" or name == "risk_eps" or name not in a:
            continue
        v = a[name]
        if not np.all(np.isfinite(v)):
            raise _ArrayError(name, "must be finite (it holds nan or inf)")
        if v.size and np.max(np.abs(v)) > MAX_TRACE_VALUE:
            raise _ArrayError(name, f"must be at most {MAX_TRACE_VALUE:g} in size, got {np.max(np.abs(v)):g}")
    for name in ("robot_radius", "goal_tolerance", "obstacle_radius", "obstacle_speed"):
        if np.any(a[name] < 0):
            raise _ArrayError(name, "must be >= 0")
    for name in ("dt", "robot_speed"):
        if not a[name] > 0:
            raise _ArrayError(name, f"must be > 0, got {float(a[name])!r}")
    dt = float(a["dt"])
    if steps * dt > MAX_SIM_TIME:
        raise _ArrayError("dt", f"times the steps ({steps}) must be at most {MAX_SIM_TIME:g} time units, got {dt:g}")
    if a["time"][0] < 0 or np.any(np.diff(a["time"]) < 0) or a["time"][-1] > MAX_SIM_TIME:
        raise _ArrayError("time", f"must rise from 0 to at most {MAX_SIM_TIME:g}")
    for name in ("checks", "plan_steps"):
        v = a[name]
        if v.size and (v.min() < 0 or v.max() > steps):
            raise _ArrayError(name, f"must be steps in [0, {steps}], got values in [{v.min()}, {v.max()}]")
    if np.any(np.diff(a["plan_steps"]) < 0):
        raise _ArrayError("plan_steps", "must not decrease (plans are adopted in order)")
    off = a["plan_offsets"]
    m = len(a["plan_points"])
    if off[0] != 0 or off[-1] != m or np.any(np.diff(off) < 0):
        raise _ArrayError("plan_offsets", f"must rise from 0 to len(plan_points) = {m}, got {quote(off.tolist())}")
    seen = a["seen_step"]
    if seen.size and (seen.min() < -1 or seen.max() > steps):
        raise _ArrayError("seen_step", f"must be steps in [-1, {steps}], got values in [{seen.min()}, {seen.max()}]")
    if np.any(seen > np.arange(steps + 1)[:, None]):
        raise _ArrayError("seen_step", "row k must hold sightings up to step k (known when step k was decided)")
    if ("resolution" in a) != ("origin" in a):
        raise _ArrayError("resolution" if "origin" in a else "origin",
                          "resolution and origin come together (a trace in metres) or not at all (in cells)")
    if "resolution" in a and not a["resolution"] > 0:
        raise _ArrayError("resolution", f"must be > 0 (metres per cell), got {float(a['resolution'])!r}")
    seed = int(a["seed"])
    if not 0 <= seed < 2**63:
        raise _ArrayError("seed", f"must be in [0, 2**63), got {quote(seed)}")
    if ("robot_length" in a) != ("robot_width" in a):
        raise _ArrayError("robot_width" if "robot_length" in a else "robot_length",
                          "must be present with the other side of the rectangle")
    if "robot_length" in a and "robot_heading" not in a:
        raise _ArrayError("robot_heading", "must be present for a rectangular robot")
    out: dict[str, Any] = dict(a)
    for name in ("robot_length", "robot_width"):
        if name in a:
            if not a[name] > 0:
                raise _ArrayError(name, f"must be > 0, got {float(a[name])!r}")
            out[name] = float(a[name])
    for name in ("robot_radius", "robot_speed", "dt", "goal_tolerance"):
        out[name] = float(a[name])
    out.update(seed=seed, footprint=footprint, risk_eps=eps)
    if "resolution" in a:
        out["resolution"] = float(a["resolution"])
    return out
