"""Static maps: Moving AI and ROS map_server files, generators, default endpoints, connectivity.

Conventions are those of :mod:`ompl_checkreset.geometry`: a map is a bool array
``[height, width]``, ``True`` = blocked, indexed ``[row = y, col = x]``; row ``i``
covers ``y in [i, i+1)`` and the world is ``[0, width] x [0, height]`` in cells.
One map cell (Moving AI character, ROS pixel) is one cell. Errors are
:class:`ConfigError` with field ``"map"``, ``"scen"`` or ``"scen_index"``.
See ``docs/maps.md``.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import io
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from ompl_checkreset.errors import ConfigError, as_point, quote, shorten
from ompl_checkreset.geometry import discs_hit_static
from ompl_checkreset.limits import (
    MAX_IMAGE_BYTES,
    MAX_MAP_BYTES,
    MAX_SCEN_BYTES,
    MAX_SIDE,
    MAX_YAML_BYTES,
    MAX_YAML_DEPTH,
    QUOTE_PATH_CHARS,
    read_bounded,
)
from ompl_checkreset.static_planning import StaticPlanning, passage_rule, static_planning

MOVINGAI_PASSABLE = ".GS"
MOVINGAI_BLOCKED = "@OTW"
ROS_MODES = ("trinary", "scale", "raw")
ROS_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
MAP_SUFFIXES = (".map", ".yaml", ".yml")
_SCEN_FIELDS = "bucket, map, map width, map height, start x, start y, goal x, goal y, optimal length"

Point = tuple[float, float]


# -- the map -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GridMap:
    """A static map read from a file.

    Attributes:
        blocked: bool ``[height, width]``, ``True`` = blocked, read-only.
        source: the file it was read from.
        resolution: metres per cell in the source (ROS); 1.0 for Moving AI.
        origin: ``(x, y, yaw)`` of the map's lower-left pixel in the source's
            frame (ROS); zeros for Moving AI.
        name: the file's stem.
        metric: whether ``resolution`` and ``origin`` are the file's (a ROS map): a
            scenario on it may be given in metres (``Scenario.units``, docs/maps.md).
    """

    blocked: NDArray[np.bool_] = field(repr=False)
    source: str
    resolution: float = 1.0
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = ""
    metric: bool = False

    def __post_init__(self) -> None:
        m = _as_map(self.blocked).copy()
        m.setflags(write=False)
        object.__setattr__(self, "blocked", m)

    @property
    def height(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def width(self) -> int:
        return int(self.blocked.shape[1])


def load_map(path: str | Path) -> GridMap:
    """Read a map file, by suffix: ``.map`` (Moving AI) or ``.yaml`` / ``.yml`` (ROS map_server)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".map":
        return GridMap(read_movingai_map(p), source=str(p), name=p.stem)
    if suffix in (".yaml", ".yml"):
        return read_ros_map(p)
    raise ConfigError(
        "map", f"unknown map file type {quote(suffix or '(no suffix)')} for {_where(p)}; "
        f"allowed: {', '.join(MAP_SUFFIXES)}"
    )


def _as_map(blocked: Any) -> NDArray[np.bool_]:
    m = np.asarray(blocked)
    if m.ndim != 2 or m.dtype != bool or m.size == 0:
        raise ConfigError(
            "map", f"must be a non-empty 2-D bool array [height, width] (True = blocked), got {m.dtype} {m.shape}"
        )
    return m


def _where(path: str | Path) -> str:
    """A file's name for an error message (quoted, cut if long)."""
    return quote(str(path), QUOTE_PATH_CHARS)


def _read_lines(path: str | Path, field_name: str, limit: int, what: str) -> list[str]:
    p = Path(path)
    data = read_bounded(p, field_name, limit, what)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(field_name, f"{_where(p)} is not a text file (byte {e.start} is not UTF-8)") from None
    # Not str.splitlines: it would also split at form feeds and other odd characters.
    lines = [line.removesuffix("\r") for line in text.split("\n")]
    if lines[-1] == "":
        lines.pop()  # the newline ending the last line
    return lines


# -- Moving AI ---------------------------------------------------------------------


def read_movingai_map(path: str | Path) -> NDArray[np.bool_]:
    """A Moving AI ``.map`` file as a bool array; file row 0 is array row 0 (``y in [0, 1)``).

    ``.``, ``G``, ``S`` are passable, ``@``, ``O``, ``T``, ``W`` blocked. Rows must be
    exactly ``width`` characters (trailing whitespace ignored); lines after the
    ``height`` rows are ignored.
    """
    lines = _read_lines(path, "map", MAX_MAP_BYTES, "map file")
    where = _where(path)

    def fail(lineno: int | str, message: str) -> ConfigError:
        return ConfigError("map", f"{where} line {lineno}: {message}")

    def line(i: int) -> str:
        return lines[i] if i < len(lines) else ""

    if line(0).split() != ["type", "octile"]:
        raise fail(1, f"expected 'type octile' (Moving AI header), got {quote(line(0))}")
    size: dict[str, int] = {}
    for i in (1, 2):
        words = line(i).split()
        if len(words) != 2 or words[0] not in ("height", "width") or words[0] in size:
            missing = " or ".join(f"'{k} N'" for k in ("height", "width") if k not in size)
            raise fail(i + 1, f"expected {missing}, got {quote(line(i))}")
        digits = words[1].isascii() and words[1].isdigit()
        value = int(words[1]) if digits and len(words[1]) <= 9 else 0 if not digits else MAX_SIDE + 1
        if not 1 <= value <= MAX_SIDE:
            raise fail(i + 1, f"{words[0]} must be a positive integer, at most {MAX_SIDE}, got {quote(words[1])}")
        size[words[0]] = value
    if line(3).strip() != "map":
        raise fail(4, f"expected 'map', got {quote(line(3))}")
    h, w = size["height"], size["width"]
    rows = [r.rstrip() for r in lines[4 : 4 + h]]
    if len(rows) < h:
        raise fail(len(lines) + 1, f"expected {h} map rows (height {h}), the file ends after {len(rows)}")
    allowed = set(MOVINGAI_PASSABLE + MOVINGAI_BLOCKED)
    for i, row in enumerate(rows):
        bad = set(row) - allowed
        if bad:
            col = min(row.index(c) for c in bad)
            raise fail(
                f"{5 + i}, column {col + 1}",
                f"unknown character {quote(row[col])}; allowed: "
                f"{' '.join(MOVINGAI_PASSABLE)} (passable), {' '.join(MOVINGAI_BLOCKED)} (blocked)",
            )
        if len(row) != w:
            raise fail(5 + i, f"row has {len(row)} characters, width is {w}")
    codes = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(h, w)
    return np.isin(codes, np.frombuffer(MOVINGAI_BLOCKED.encode("ascii"), dtype=np.uint8))


@dataclass(frozen=True)
class ScenEntry:
    """One Moving AI scenario line; ``start`` and ``goal`` are cells ``(x, y)`` of the map."""

    bucket: int
    map: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float

    def endpoints(self) -> tuple[Point, Point]:
        """World start and goal: the centres ``(x + 0.5, y + 0.5)`` of the start and goal cells."""
        return (self.start[0] + 0.5, self.start[1] + 0.5), (self.goal[0] + 0.5, self.goal[1] + 0.5)


def read_movingai_scen(path: str | Path) -> list[ScenEntry]:
    """A Moving AI ``.scen`` file (``version 1``): one :class:`ScenEntry` per non-blank line."""
    lines = _read_lines(path, "scen", MAX_SCEN_BYTES, ".scen file")
    where = _where(path)

    def fail(lineno: int, message: str) -> ConfigError:
        return ConfigError("scen", f"{where} line {lineno}: {message}")

    first = next((i for i, ln in enumerate(lines) if ln.strip()), None)
    if first is None or lines[first].split() not in (["version", "1"], ["version", "1.0"]):
        got = lines[first] if first is not None else "an empty file"
        raise fail(1 if first is None else first + 1, f"expected 'version 1' (Moving AI scenario), got {quote(got)}")
    out = []
    for i in range(first + 1, len(lines)):
        ln = lines[i]
        if not ln.strip():
            continue
        parts = ln.split("\t")
        if len(parts) != 9:
            parts = ln.split()
        if len(parts) != 9:
            raise fail(i + 1, f"expected 9 tab-separated fields ({_SCEN_FIELDS}), got {len(parts)}")
        try:
            bucket, width, height, sx, sy, gx, gy = (int(parts[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            length = float(parts[8])
        except ValueError:
            raise fail(i + 1, f"fields 1, 3-8 must be integers and field 9 a number ({_SCEN_FIELDS})") from None
        if not (1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE):
            raise fail(i + 1, f"map width and height must be in [1, {MAX_SIDE}], got {quote(width)} x {quote(height)}")
        for what, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise fail(i + 1, f"{what} ({quote(x, 12)}, {quote(y, 12)}) must be a cell of the {width} x {height} "
                           "map")
        if not (math.isfinite(length) and length >= 0 and bucket >= 0):
            raise fail(i + 1, f"bucket must be >= 0 and optimal length a finite number >= 0, got {quote(bucket, 12)}, "
                       f"{length}")
        out.append(ScenEntry(bucket, parts[1].strip(), width, height, (sx, sy), (gx, gy), length))
    return out


def select_scen(entries: list[ScenEntry], index: int, blocked: NDArray[np.bool_] | None = None) -> ScenEntry:
    """Entry ``index`` of a scenario file, checked against the map's size when ``blocked`` is given."""
    n = len(entries)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not 0 <= index < n:
        allowed = f"an integer in [0, {n - 1}]" if n else "nothing (the scenario file has no entries)"
        raise ConfigError("scen_index", f"must be {allowed}, got {quote(index)}")
    e = entries[int(index)]
    if blocked is not None:
        h, w = _as_map(blocked).shape
        if (e.width, e.height) != (w, h):
            raise ConfigError(
                "scen", f"entry {index} is for a {e.width} x {e.height} map ({quote(e.map)}), the map is {w} x {h}"
            )
    return e


# -- ROS map_server ----------------------------------------------------------------


def _number(where: str, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError("map", f"{where}: {key} must be a finite number, got {quote(v)}")
    return float(v)


def _check_thresholds(where: str, occupied: float, free: float) -> None:
    if not (0.0 <= free < occupied <= 1.0):
        raise ConfigError(
            "map",
            f"{where}: thresholds must satisfy 0 <= free_thresh < occupied_thresh <= 1, "
            f"got free_thresh {free:g}, occupied_thresh {occupied:g}",
        )


class _MapYamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader without aliases (``*name``: a few hundred bytes of them expand to
    gigabytes) and nested at most ``MAX_YAML_DEPTH`` deep (the composer recurses)."""

    _depth = 0

    def compose_node(self, parent, index):  # noqa: D102
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed in a map file", mark)
        if self._depth >= MAX_YAML_DEPTH:
            mark = self.peek_event().start_mark
            raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels", mark)
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _load_yaml(text: str, where: str):
    """The YAML document in ``text`` (:class:`_MapYamlLoader`); :class:`ConfigError` if malformed."""
    try:
        return yaml.load(text, Loader=_MapYamlLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or e
        raise ConfigError("map", f"malformed YAML in {where}{at}: {shorten(problem, QUOTE_PATH_CHARS)}") from None
    except (ValueError, RecursionError) as e:  # an integer of 5000 digits
        raise ConfigError("map", f"malformed YAML in {where}: {shorten(e, QUOTE_PATH_CHARS)}") from None


def read_ros_map(path: str | Path) -> GridMap:
    """A ROS map_server map (YAML beside a PGM or PNG), flipped so that array row 0 is the image's bottom row.

    Cells that ROS would publish as free (0) are free; occupied (100), unknown
    (-1) and partial occupancies (1..99, ``scale`` mode) are blocked.
    """
    p = Path(path)
    where = _where(p)
    doc = _load_yaml("\n".join(_read_lines(p, "map", MAX_YAML_BYTES, "map file (.yaml)")), where)
    if not isinstance(doc, dict):
        raise ConfigError("map", f"{where} must be a YAML mapping with keys {', '.join(ROS_REQUIRED)} (mode optional)")
    missing = [k for k in ROS_REQUIRED if k not in doc]
    if missing:
        raise ConfigError(
            "map", f"{where} lacks {', '.join(missing)}; required: {', '.join(ROS_REQUIRED)} (mode optional)"
        )
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise ConfigError("map", f"{where}: image must be a file name, got {quote(image)}")
    resolution = _number(where, "resolution", doc["resolution"])
    if resolution <= 0:
        raise ConfigError("map", f"{where}: resolution must be > 0, got {resolution:g}")
    origin = doc["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise ConfigError("map", f"{where}: origin must be [x, y, yaw], got {quote(origin)}")
    x0, y0, yaw = (_number(where, "origin", v) for v in origin)
    negate = doc["negate"]
    if negate not in (0, 1) or not isinstance(negate, (int, bool)):
        raise ConfigError("map", f"{where}: negate must be 0 or 1, got {quote(negate)}")
    occupied = _number(where, "occupied_thresh", doc["occupied_thresh"])
    free = _number(where, "free_thresh", doc["free_thresh"])
    _check_thresholds(where, occupied, free)
    mode = doc.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise ConfigError("map", f"{where}: mode must be one of {', '.join(ROS_MODES)}, got {quote(mode)}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = p.parent / image_path
    pixels = _read_image(image_path, where)
    occ = ros_occupancy(pixels, mode=mode, negate=bool(negate), occupied_thresh=occupied, free_thresh=free)
    return GridMap(occ != 0, source=str(p), resolution=resolution, origin=(x0, y0, yaw), name=p.stem,
                   metric=True)


def _read_image(path: Path, where: str) -> NDArray[np.uint8]:
    """The pixels of a map image, refused from its header when it is bigger than
    ``MAX_SIDE`` x ``MAX_SIDE`` or of a mode map_server does not read (before decoding)."""
    from PIL import Image  # imported on first use, as SciPy below: a refusal needs neither

    name = _where(path)
    try:
        path.stat()
    except FileNotFoundError:
        raise ConfigError("map", f"image file {name} of {where} does not exist") from None
    except OSError as e:  # a name too long...
        raise ConfigError("map", f"cannot read image {name} of {where}: {e.strerror or e}") from None
    data = read_bounded(path, "map", MAX_IMAGE_BYTES, "map image")
    try:
        with warnings.catch_warnings():
            # Pillow warns from 89 M pixels on (and refuses from twice that): ours is the lower limit.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(io.BytesIO(data))
        with im:
            w, h = im.size
            if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
                raise ConfigError("map", f"image {name} of {where} is {w} x {h} pixels; a map may have at most "
                                  f"{MAX_SIDE} x {MAX_SIDE}")
            if im.mode not in ("1", "L", "LA", "P", "PA", "RGB", "RGBA"):
                raise ConfigError(
                    "map", f"{name} (image of {where}): 8-bit L, LA, P, RGB or RGBA images only, got mode {im.mode}"
                )
            im.load()
            mode = im.mode
            if mode == "1":
                im = im.convert("L")
            elif mode in ("LA", "PA") or (mode == "P" and "transparency" in im.info):
                # SDL_image, which ROS map_server uses, expands grey + alpha to RGBA.
                im = im.convert("RGBA")
            elif mode == "P":
                im = im.convert("RGB")
            elif mode not in ("L", "RGB", "RGBA"):
                raise ConfigError(
                    "map", f"{name} (image of {where}): 8-bit L, LA, P, RGB or RGBA images only, got mode {mode}"
                )
            return np.asarray(im, dtype=np.uint8)
    except ConfigError:
        raise
    except (OSError, ValueError, Image.DecompressionBombError) as e:
        raise ConfigError("map", f"cannot read image {name} of {where}: {shorten(e, QUOTE_PATH_CHARS)}") from None


def ros_occupancy(
    pixels: ArrayLike, *, mode: str = "trinary", negate: bool = False, occupied_thresh: float, free_thresh: float
) -> NDArray[np.int8]:
    """What ROS 1 map_server publishes for an image, as ``[height, width]`` int8, row 0 = the image's bottom row.

    ``pixels``: uint8 ``[h, w]`` or ``[h, w, 1 | 3 | 4]`` (RGBA: alpha last). Values:
    100 occupied, 0 free, -1 unknown; ``scale`` mode gives ``int(99 * ratio)``
    (0..99) between the thresholds; ``raw`` the (negated) pixel value itself as int8.
    """
    px = np.asarray(pixels)
    if px.ndim == 2:
        px = px[:, :, None]
    if px.ndim != 3 or px.shape[2] not in (1, 3, 4) or px.dtype != np.uint8 or px.size == 0:
        raise ConfigError("map", f"pixels must be uint8 [h, w] or [h, w, 1|3|4], got {px.dtype} {px.shape}")
    if mode not in ROS_MODES:
        raise ConfigError("map", f"mode must be one of {', '.join(ROS_MODES)}, got {quote(mode)}")
    _check_thresholds("ros_occupancy", occupied_thresh, free_thresh)
    n = px.shape[2]
    # map_server (image_loader.cpp): a plain mean of the channels (not luma); the
    # alpha channel joins the mean in trinary mode only; "alpha" is the last
    # channel of any multi-channel image (so the blue channel of an RGB image).
    n_avg = n if (mode == "trinary" or n != 4) else n - 1
    color = px[:, :, :n_avg].astype(np.int64).sum(axis=2) / float(n_avg)
    alpha = px[:, :, -1] if n > 1 else np.ones(px.shape[:2], dtype=np.uint8)
    if negate:
        color = 255.0 - color
    if mode == "raw":
        value = color.astype(np.uint8).view(np.int8)  # C's double -> unsigned char -> int8
    else:
        occ = (255.0 - color) / 255.0
        value = np.where(occ > occupied_thresh, 100, np.where(occ < free_thresh, 0, -1)).astype(np.int8)
        if mode == "scale":
            partial = (value == -1) & (alpha >= 1)
            ratio = (occ[partial] - free_thresh) / (occupied_thresh - free_thresh)
            value[partial] = (99.0 * ratio).astype(np.int8)
    return np.ascontiguousarray(value[::-1])


# -- generators ----------------------------------------------------------------------


def _int_arg(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ConfigError(name, f"must be an integer >= {low}, got {quote(value)}")
    return int(value)


def _spans(total: int, cell: int, wall: int) -> tuple[int, NDArray[np.int64]]:
    """(cells, widths of cell, wall, cell, ..., cell); the last cell takes the remainder."""
    n = (total + wall) // (cell + wall)
    widths = np.full(2 * n - 1, wall, dtype=np.int64)
    widths[::2] = cell
    widths[-1] += total - int(widths.sum())
    return n, widths


def _spanning_tree(ny: int, nx: int, rng: np.random.Generator) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """A random spanning tree of the ``ny x nx`` grid graph by depth-first search from cell (0, 0).

    Returns the open walls: ``east[ny, nx - 1]`` (between (i, j) and (i, j+1)) and
    ``north[ny - 1, nx]`` (between (i, j) and (i+1, j)).
    """
    east = np.zeros((ny, nx - 1), dtype=bool)
    north = np.zeros((ny - 1, nx), dtype=bool)
    n = ny * nx
    if n == 1:
        return east, north
    idx = np.arange(n).reshape(ny, nx)
    a = np.concatenate([idx[:, :-1].ravel(), idx[:-1, :].ravel()])
    b = np.concatenate([idx[:, 1:].ravel(), idx[1:, :].ravel()])
    # scipy's DFS tries a node's neighbours in ascending index order, so random
    # labels make a randomized DFS, run in compiled code (a Python loop over
    # 10^6 cells would take seconds).
    label = rng.permutation(n)
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import depth_first_order

    g = csr_matrix(
        (np.ones(2 * a.size, dtype=np.int8), (np.r_[label[a], label[b]], np.r_[label[b], label[a]])), shape=(n, n)
    )
    g.sort_indices()
    _, pred = depth_first_order(g, int(label[0]), directed=True, return_predecessors=True)
    cell = np.empty(n, dtype=np.int64)
    cell[label] = np.arange(n)
    child = np.flatnonzero(pred >= 0)
    u, v = cell[child], cell[pred[child]]
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    vertical = hi - lo == nx
    north[lo[vertical] // nx, lo[vertical] % nx] = True
    east[lo[~vertical] // nx, lo[~vertical] % nx] = True
    return east, north


def _layout(ny: int, nx: int, east: NDArray, north: NDArray, rows: NDArray, cols: NDArray) -> NDArray[np.bool_]:
    """Blocked array of cells and walls: cell blocks free, walls open where ``east`` / ``north`` say."""
    fine = np.zeros((2 * ny - 1, 2 * nx - 1), dtype=bool)
    fine[::2, ::2] = True
    fine[::2, 1::2] = east
    fine[1::2, ::2] = north
    return ~np.repeat(np.repeat(fine, rows, axis=0), cols, axis=1)


def maze(width: int, height: int, seed: int, corridor: int = 3, wall: int = 1) -> NDArray[np.bool_]:
    """A perfect maze (randomized depth-first search) filling ``width x height``.

    Corridors are ``corridor`` cells wide and walls ``wall`` thick; the last
    row and column of corridors absorb the remainder, so they can be wider.
    The map's border is the outer wall (no wall cells along it).
    """
    width, height = _int_arg("width", width, 1), _int_arg("height", height, 1)
    seed, corridor, wall = _int_arg("seed", seed, 0), _int_arg("corridor", corridor, 1), _int_arg("wall", wall, 1)
    if corridor > min(width, height):
        raise ConfigError("corridor", f"must be at most min(width, height) = {min(width, height)}, got {corridor}")
    rng = np.random.default_rng(seed)
    nx, cols = _spans(width, corridor, wall)
    ny, rows = _spans(height, corridor, wall)
    east, north = _spanning_tree(ny, nx, rng)
    return _layout(ny, nx, east, north, rows, cols)


def rooms(
    width: int, height: int, seed: int, room: int = 12, door: int = 3, extra_doors: float = 0.2
) -> NDArray[np.bool_]:
    """A grid of ``room x room`` rooms, walls 1 cell thick, doors ``door`` cells wide.

    The doors of a random spanning tree of the rooms (randomized depth-first
    search) connect them all; every other wall gets a door with probability
    ``extra_doors`` (loops). A door sits at a random place along its wall. The
    last row and column of rooms absorb the remainder of the size.
    """
    width, height = _int_arg("width", width, 1), _int_arg("height", height, 1)
    seed, room, door = _int_arg("seed", seed, 0), _int_arg("room", room, 1), _int_arg("door", door, 1)
    if room > min(width, height):
        raise ConfigError("room", f"must be at most min(width, height) = {min(width, height)}, got {room}")
    if door > room:
        raise ConfigError("door", f"must be at most room = {room}, got {door}")
    if isinstance(extra_doors, bool) or not isinstance(extra_doors, (int, float)) or not 0 <= extra_doors <= 1:
        raise ConfigError("extra_doors", f"must be a probability in [0, 1], got {quote(extra_doors)}")
    rng = np.random.default_rng(seed)
    nx, cols = _spans(width, room, 1)
    ny, rows = _spans(height, room, 1)
    east, north = _spanning_tree(ny, nx, rng)
    east |= rng.random(east.shape) < extra_doors
    north |= rng.random(north.shape) < extra_doors
    blocked = _layout(ny, nx, np.zeros_like(east), np.zeros_like(north), rows, cols)
    starts_r = np.concatenate([[0], np.cumsum(rows)[:-1]])[::2]  # first row of each room row
    starts_c = np.concatenate([[0], np.cumsum(cols)[:-1]])[::2]
    len_r, len_c = rows[::2], cols[::2]
    steps = np.arange(door)
    # East walls: the wall column right after room column j, the door along room row i.
    off = np.floor(rng.random(east.shape) * (len_r[:, None] - door + 1)).astype(np.int64)
    i, j = np.nonzero(east)
    y = (starts_r[i] + off[i, j])[:, None] + steps
    x = np.broadcast_to((starts_c[j] + len_c[j])[:, None], y.shape)
    blocked[y, x] = False
    off = np.floor(rng.random(north.shape) * (len_c[None, :] - door + 1)).astype(np.int64)
    i, j = np.nonzero(north)
    x = (starts_c[j] + off[i, j])[:, None] + steps
    y = np.broadcast_to((starts_r[i] + len_r[i])[:, None], x.shape)
    blocked[y, x] = False
    return blocked


# -- endpoints and connectivity -------------------------------------------------------


@dataclass(frozen=True)
class PlannerDefaults:
    """The planner's defaults that shape the free space it sees in a static map.

    Attributes:
        margin: the planning margin, cells (``PlannerConfig.margin``: half the default
            motion-checking step).
        cells_per_unit: sub-cells per cell of the planning raster (``CheckResetConfig.cells_per_unit``).
        attach_reach: how far ``planning.attach_point`` looks for room around a start or goal, cells.
    """

    margin: float
    cells_per_unit: int
    attach_reach: float


@functools.cache
def planner_defaults() -> PlannerDefaults:
    """The defaults, read from the modules that define them (which import OMPL: this module
    does not, so they are read on the first call that needs one)."""
    from ompl_checkreset.planning import PlannerConfig, attach_point
    from ompl_checkreset.policies import CheckResetConfig

    def default(cls: type, name: str) -> Any:
        return next(f.default for f in dataclasses.fields(cls) if f.name == name)

    return PlannerDefaults(
        margin=PlannerConfig().margin,
        cells_per_unit=default(CheckResetConfig, "cells_per_unit"),
        attach_reach=inspect.signature(attach_point).parameters["reach"].default,
    )


def _defaults(margin: float | None, cells_per_unit: int | None) -> tuple[float, int]:
    d = planner_defaults() if margin is None or cells_per_unit is None else None
    return (d.margin if margin is None else margin), (d.cells_per_unit if cells_per_unit is None else cells_per_unit)


def min_passage_width(
    robot_radius: float = 0.5, margin: float | None = None, cells_per_unit: int | None = None
) -> int:
    """Narrowest straight corridor of whole cells the planner leaves open: the smallest integer at
    least ``2 * (robot_radius + margin)`` (``static_planning.passage_rule``; the node lattice holds the
    centre line of every such corridor). ``margin``: ``None`` for the planner's (:func:`planner_defaults`);
    ``cells_per_unit`` is accepted for the old signature and does not matter."""
    margin, _ = _defaults(margin, cells_per_unit)
    return max(1, math.ceil(passage_rule(robot_radius, margin) - 1e-12))


def _rule(r: float, margin: float) -> str:
    """The passage rule in words, for the errors."""
    return (f"a passage must be at least 2 x (robot radius {r:g} + planning margin {margin:g}) = "
            f"{passage_rule(r, margin):g} cells wide")


def _check_robot(robot_radius: float, margin: float, cells_per_unit: int) -> tuple[float, float, int]:
    for name, v in (("robot_radius", robot_radius), ("margin", margin)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v >= 0):
            raise ConfigError(name, f"must be a finite number >= 0, got {quote(v)}")
    return float(robot_radius), float(margin), _int_arg("cells_per_unit", cells_per_unit, 1)


def _planning(blocked: NDArray[np.bool_], r: float, margin: float, k: int) -> StaticPlanning:
    return static_planning(blocked, r, margin, k)


def default_endpoints(
    blocked: NDArray[np.bool_],
    robot_radius: float = 0.5,
    margin: float | None = None,
    *,
    cells_per_unit: int | None = None,
) -> tuple[Point, Point]:
    """Start and goal cell centres near the corners ``(0, 0)`` and ``(width, height)``, connected for the robot.

    Among the components of the planner's node lattice (``static_planning``; a
    cell centre is a node) that hold at least two free cell centres, the
    largest (in nodes; ties: the first in row-major order) is used; the start
    is its cell centre nearest ``(0, 0)``, the goal its other cell centre
    nearest ``(width, height)`` (ties: smaller y, then smaller x). When no
    component holds two free cell centres (corridors of even width only), the
    same rule over every node of the lattice.
    ``margin`` and ``cells_per_unit``: ``None`` for the planner's (:func:`planner_defaults`).
    """
    b = _as_map(blocked)
    r, margin, k = _check_robot(robot_radius, *_defaults(margin, cells_per_unit))
    sp = _planning(b, r, margin, k)
    h, w = b.shape
    labels, n = sp.node_labels
    # Cell centre (c + 0.5, r + 0.5) is node (k r + k / 2, k c + k / 2) when k is even; for odd k the
    # nearest node (a cell centre is then no node; the planner attaches it).
    half = k // 2
    cand = labels[half::k, half::k][:h, :w] if k % 2 == 0 else labels[:0, :0]
    xs, ys = np.arange(w) + 0.5, np.arange(h) + 0.5
    if k % 2:
        nodes_r = np.clip(np.round(ys * k).astype(np.int64), 0, h * k)
        nodes_c = np.clip(np.round(xs * k).astype(np.int64), 0, w * k)
        cand = labels[np.ix_(nodes_r, nodes_c)]
    counts = np.bincount(cand.ravel(), minlength=n + 1)
    counts[0] = 0
    if n and counts.max() < 2:
        # No component holds two free cell centres (corridors of even width: their centre lines run
        # between the centres): any node will do.
        cand = labels
        xs, ys = np.arange(labels.shape[1]) / k, np.arange(labels.shape[0]) / k
        counts = np.bincount(cand.ravel(), minlength=n + 1)
        counts[0] = 0
    if n == 0 or counts.max() < 2:
        raise ConfigError(
            "map", f"has no two connected free points for a robot of radius {r:g}: {_rule(r, margin)}")
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    best = int(np.argmax(np.where(counts >= 2, sizes, -1)))
    rr, cc = np.nonzero(cand == best)  # row-major: ties go to smaller y, then smaller x
    px, py = xs[cc], ys[rr]
    s = int(np.argmin(px**2 + py**2))
    d_goal = (px - w) ** 2 + (py - h) ** 2
    d_goal[s] = np.inf
    g = int(np.argmin(d_goal))
    return (float(px[s]), float(py[s])), (float(px[g]), float(py[g]))


def check_connected(
    blocked: NDArray[np.bool_],
    start: ArrayLike,
    goal: ArrayLike,
    robot_radius: float = 0.5,
    margin: float | None = None,
    *,
    cells_per_unit: int | None = None,
    attach_reach: float | None = None,
) -> str:
    """Raise :class:`ConfigError` unless the robot can get from ``start`` to ``goal`` through the static map.

    Uses the planner's view (:mod:`ompl_checkreset.static_planning`): the
    sub-cell raster if it connects them, else the node lattice, whose nodes
    keep ``robot_radius + margin`` from the walls. Field ``"start"`` /
    ``"goal"`` when an endpoint itself is blocked or has no room, ``"map"``
    when they are not connected. ``margin``, ``cells_per_unit`` and
    ``attach_reach`` (how far from an endpoint the planner looks for room):
    ``None`` for the planner's (:func:`planner_defaults`). Returns the mode the
    planner will use (``"subcell"`` or ``"lattice"``).
    """
    b = _as_map(blocked)
    r, margin, k = _check_robot(robot_radius, *_defaults(margin, cells_per_unit))
    reach = planner_defaults().attach_reach if attach_reach is None else attach_reach
    h, w = b.shape
    pts = {"start": as_point("start", start), "goal": as_point("goal", goal)}
    for name, (x, y) in pts.items():
        if not (r <= x <= w - r and r <= y <= h - r):
            raise ConfigError(
                name,
                f"must keep the robot (radius {r:g}) inside the map: x in [{r:g}, {w - r:g}], "
                f"y in [{r:g}, {h - r:g}], got ({x:g}, {y:g})",
            )
        if discs_hit_static([(x, y)], r, b)[0]:
            raise ConfigError(
                name,
                f"({x:g}, {y:g}) lies in a blocked cell of the map or too close to one: the robot (radius {r:g}) "
                "does not fit there",
            )
    sp = _planning(b, r, margin, k)
    if not b.any():
        return "subcell"
    if sp.subcell_components_at(pts["start"], reach) & sp.subcell_components_at(pts["goal"], reach):
        return "subcell"
    found = {}
    for name, p in pts.items():
        found[name] = sp.node_components_at(p, reach)
        if not found[name]:
            raise ConfigError(
                name,
                f"({p[0]:g}, {p[1]:g}) has no room for the planner: no point within {reach:g} cells in a straight "
                f"line keeps robot radius {r:g} + planning margin {margin:g} = {r + margin:g} from the walls",
            )
    if not found["start"] & found["goal"]:
        (sx, sy), (gx, gy) = pts["start"], pts["goal"]
        raise ConfigError(
            "map",
            f"start ({sx:g}, {sy:g}) and goal ({gx:g}, {gy:g}) are not connected for a robot of radius {r:g}: "
            f"{_rule(r, margin)}",
        )
    return "lattice"
