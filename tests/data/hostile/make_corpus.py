"""Writes the corpus of hostile inputs of tests/test_hostile.py (issue 17); the outputs are committed.

    .venv/bin/python tests/data/hostile/make_corpus.py

Every file is small (the largest, a PNG declaring 12000 x 12000 pixels, is
~170 KB) and the same on every run (no time stamps: the zip archives are
written by hand). ``cases.json`` lists the cases: a name, the command line
(``{here}``: this folder, ``{tmp}``: an empty folder of the test's own) and
a word the one error line must hold; ``{repeat:N:TEXT}`` in an argument
stands for ``TEXT`` repeated ``N`` times. ``sparse`` cases need a file of that
many bytes in ``{tmp}``, which the test makes sparse (no disk is used); ``links`` and ``files``
are symbolic links and small files the test makes there.
Every case must exit with code 2 and one line on stderr.
"""

from __future__ import annotations

import io
import json
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
H = "{here}"
T = "{tmp}"
CASES: list[dict] = []
# A quick run (for the cases that must fail on something else than the scenario).
SMALL = ["--preset", "dense", "--width", "30", "--height", "30", "--obstacles", "5"]


def case(name: str, argv: list[str], word: str, **extra) -> None:
    CASES.append({"name": name, "argv": argv, "word": word, **extra})


def rep(text: str, times: int) -> str:
    """``text`` repeated, written ``{repeat:TIMES:TEXT}`` (the test expands it; cases.json stays small)."""
    return f"{{repeat:{times}:{text}}}"


def write(name: str, data: bytes | str) -> str:
    (HERE / name).write_bytes(data.encode() if isinstance(data, str) else data)
    return f"{H}/{name}"


def zero(name: str) -> tuple[str, dict]:
    """``{tmp}/name``, a symbolic link to /dev/zero that the test makes (none is committed: tools that
    read every file of the repository would read it for ever)."""
    return f"{T}/{name}", {"links": {name: "/dev/zero"}}


# -- images -------------------------------------------------------------------------------


def png(width: int, height: int, *, bit_depth: int = 8, color: int = 0, rows: int | None = None) -> bytes:
    """A PNG of zero pixels, compressed row by row (so a huge one takes no memory to write);
    ``rows``: stop after that many rows (a truncated image)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    channels = {0: 1, 2: 3, 4: 2, 6: 4}[color]
    row = b"\x00" + bytes(width * channels * bit_depth // 8)
    z = zlib.compressobj(9)
    parts = [z.compress(row) for _ in range(height if rows is None else rows)]
    parts.append(z.flush())
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"".join(parts)) + chunk(b"IEND", b"")


def ros_yaml(image: str, **changes) -> str:
    keys = {"image": image, "resolution": "0.05", "origin": "[0.0, 0.0, 0.0]", "negate": "0",
            "occupied_thresh": "0.65", "free_thresh": "0.196"}
    keys.update(changes)
    return "".join(f"{k}: {v}\n" for k, v in keys.items())


# -- traces -----------------------------------------------------------------------------------


def npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asanyarray(a), allow_pickle=True)
    return buf.getvalue()


def npy_header_only(shape: tuple, dtype: str, fill: int = 64) -> bytes:
    """An .npy header declaring ``shape`` followed by only ``fill`` bytes of data."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue() + bytes(fill)


def npz(members: dict[str, bytes], compress: bool = False) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, data in members.items():
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
            z.writestr(info, data)
    return buf.getvalue()


def base_trace() -> dict[str, np.ndarray]:
    """A small consistent trace: 4 steps, 2 obstacles, a 10 x 10 map, one plan, one check."""
    steps, n = 4, 2
    robot = np.array([[0.5 + k, 0.5 + k] for k in range(steps + 1)], dtype=float)
    obstacles = np.array([[[5.0, 2.0 + 0.25 * k], [8.0, 8.0]] for k in range(steps + 1)], dtype=float)
    return {
        "time": np.arange(steps + 1) * 1.0, "robot": robot, "obstacles": obstacles,
        "robot_radius": np.asarray(0.5), "obstacle_radius": np.full(n, 0.5), "robot_speed": np.asarray(1.5),
        "obstacle_speed": np.full(n, 0.5), "dt": np.asarray(1.0), "start": np.array([0.5, 0.5]),
        "goal": np.array([9.5, 9.5]), "goal_tolerance": np.asarray(0.5), "checks": np.array([2], dtype=np.int64),
        "static_map": np.zeros((10, 10), dtype=bool), "plan_steps": np.array([0], dtype=np.int64),
        "plan_offsets": np.array([0, 2], dtype=np.int64), "plan_points": np.array([[0.5, 0.5], [9.5, 9.5]]),
        "plan_times": np.array([0.0, 9.0 * 2**0.5 / 1.5]), "seed": np.asarray(7, dtype=np.int64),
        "seen_step": np.array([[0, 0], [0, 0], [2, 2], [2, 2], [2, 2]], dtype=np.int64),
        "footprint": np.asarray("disc"), "risk_eps": np.asarray(float("nan")),
    }


def trace_file(name: str, word: str, change=None, *, raw: dict[str, bytes] | None = None,
               compress: bool = False) -> None:
    """A trace case: the base trace with ``change(arrays)`` applied, ``raw`` members replaced as bytes."""
    arrays = base_trace()
    if change is not None:
        change(arrays)
    members = {f"{k}.npy": npy(v) for k, v in arrays.items()}
    members.update(raw or {})
    path = write(f"{name}.npz", npz(members, compress))
    case(f"replay {name}", ["replay", path, "--rrd", f"{T}/out.rrd"], word)


def setitem(key: str, value):
    def change(a: dict) -> None:
        a[key] = value
    return change


def drop(key: str):
    def change(a: dict) -> None:
        del a[key]
    return change


def main() -> None:
    for old in HERE.iterdir():
        if old.name not in ("make_corpus.py", "README.md"):
            old.unlink()

    # -- issue 17, 1: images bigger than allowed, refused from their header -----------------
    write("png12000.png", png(12000, 12000))
    case("png 12000 x 12000 (issue 17.1)", ["run", "--map", write("png12000.yaml", ros_yaml("png12000.png"))],
         "12000")
    write("png100000.png", png(100000, 100000, rows=2))
    case("png 100000 x 100000 header", ["run", "--map", write("png100000.yaml", ros_yaml("png100000.png"))], "map")
    write("png4097.png", png(4097, 8))
    case("png 4097 wide", ["run", "--map", write("png4097.yaml", ros_yaml("png4097.png"))], "4097")
    write("pgm5000.pgm", b"P5\n5000 5000\n255\n" + bytes(100))
    case("pgm 5000 x 5000 truncated", ["run", "--map", write("pgm5000.yaml", ros_yaml("pgm5000.pgm"))], "5000")
    write("png16.png", png(16, 16, bit_depth=16))
    case("png 16-bit", ["run", "--map", write("png16.yaml", ros_yaml("png16.png"))], "mode")
    write("not_image.png", "this is text, not a PNG\n")
    case("image is text", ["run", "--map", write("not_image.yaml", ros_yaml("not_image.png"))], "image")
    case("image is /dev/zero", ["run", "--map", write("image_zero.yaml", ros_yaml("/dev/zero"))], "image")
    case("image is a folder", ["run", "--map", write("image_dir.yaml", ros_yaml("."))], "image")
    case("image path traversal", ["run", "--map", write("image_traversal.yaml",
                                                        ros_yaml("../../../../../../../../etc/passwd"))], "image")
    case("image absolute /etc/hostname", ["run", "--map", write("image_abs.yaml", ros_yaml("/etc/hostname"))],
         "image")
    case("image missing", ["run", "--map", write("image_missing.yaml", ros_yaml("no_such.png"))], "image")

    # -- issue 17, 2: YAML alias bombs, tags, nesting, long values -----------------------------
    levels = ["a: &a [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        levels.append(f"{chr(97 + i)}: &{chr(97 + i)} [{', '.join(['*' + chr(96 + i)] * 9)}]")
    bomb = "\n".join(levels) + "\nimage: *i\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n" \
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    case("yaml alias bomb (issue 17.2)", ["run", "--map", write("alias_bomb.yaml", bomb)], "alias")
    case("yaml alias bomb in a list", ["run", "--map", write(
        "alias_bomb2.yaml", "\n".join(levels) + "\norigin: [*i, *i, *i]\n")], "alias")
    case("yaml one alias", ["run", "--map", write("alias_one.yaml", ros_yaml("&img png4097.png").replace(
        "resolution: 0.05", "resolution: 0.05\nother: *img"))], "alias")
    case("yaml deep nesting", ["run", "--map", write("deep.yaml", "image: " + "[" * 5000 + "]" * 5000 + "\n")],
         "map")
    case("yaml !!python/object/apply", ["run", "--map", write(
        "python_tag.yaml", "image: !!python/object/apply:os.system ['echo pwned']\n")], "map")
    case("yaml !!python/name", ["run", "--map", write("python_name.yaml", ros_yaml("!!python/name:os.system"))],
         "map")
    case("yaml long image name", ["run", "--map", write("long_image.yaml", ros_yaml("x" * 10_000))], "image")
    case("yaml long origin", ["run", "--map", write("long_origin.yaml", ros_yaml(
        "trinary.png", origin="[" + ", ".join(["1"] * 3000) + "]"))], "origin")
    case("yaml 5000-digit number", ["run", "--map", write("big_number.yaml", ros_yaml(
        "trinary.png", resolution="1" + "0" * 5000))], "map")
    case("yaml nan resolution", ["run", "--map", write("nan.yaml", ros_yaml("trinary.png", resolution=".nan"))],
         "resolution")
    case("yaml not a mapping", ["run", "--map", write("list.yaml", "- 1\n- 2\n")], "map")
    case("yaml empty", ["run", "--map", write("empty.yaml", "")], "map")
    case("yaml malformed", ["run", "--map", write("malformed.yaml", "image: [unclosed\n")], "map")
    case("yaml not utf-8", ["run", "--map", write("latin1.yaml", b"image: caf\xe9.png\n")], "map")
    path, extra = zero("zero.yaml")
    case("yaml is /dev/zero", ["run", "--map", path], "map", **extra)
    case("yaml bigger than the limit", ["run", "--map", f"{T}/big.yaml"], "map", sparse={"big.yaml": 3 * 2**30})

    # -- Moving AI maps and .scen files ---------------------------------------------------------
    path, extra = zero("zero.map")
    case("map is /dev/zero", ["run", "--map", path], "map", **extra)
    case("map bigger than the limit", ["run", "--map", f"{T}/big.map"], "map", sparse={"big.map": 3 * 2**30})
    case("map of 20 MB of NULs", ["run", "--map", f"{T}/nul.map"], "octile", sparse={"nul.map": 20 * 2**20})
    case("map header 99999999", ["run", "--map", write(
        "huge_header.map", "type octile\nheight 99999999\nwidth 99999999\nmap\n")], "height")
    case("map 5000 wide", ["run", "--map", write("wide.map", "type octile\nheight 1\nwidth 5000\nmap\n"
                                                 + "." * 5000 + "\n")], "width")
    case("map negative height", ["run", "--map", write(
        "negative.map", "type octile\nheight -3\nwidth 3\nmap\n...\n")], "height")
    case("map unicode digits", ["run", "--map", write(
        "unicode_digits.map", "type octile\nheight \u0663\nwidth 3\nmap\n...\n...\n...\n")], "height")
    case("map no header", ["run", "--map", write("no_header.map", "....\n....\n")], "octile")
    case("map long first line", ["run", "--map", write("long_line.map", "x" * 20_000 + "\n")], "octile")
    case("map unknown character", ["run", "--map", write(
        "bad_char.map", "type octile\nheight 2\nwidth 3\nmap\n...\n.X.\n")], "character")
    case("map short row", ["run", "--map", write("short_row.map", "type octile\nheight 2\nwidth 3\nmap\n...\n..\n")],
         "width")
    case("map few rows", ["run", "--map", write("few_rows.map", "type octile\nheight 5\nwidth 3\nmap\n...\n")],
         "rows")
    case("map not utf-8", ["run", "--map", write("binary.map", b"type octile\nheight 1\nwidth 1\nmap\n\xff\n")],
         "UTF-8")
    case("map empty", ["run", "--map", write("empty.map", "")], "octile")
    case("map unknown suffix", ["run", "--map", write("map.txt", "type octile\n")], "file type")
    write("small.map", "type octile\nheight 16\nwidth 16\nmap\n" + ("." * 16 + "\n") * 16)
    path, extra = zero("zero.scen")
    case("scen is /dev/zero", ["run", "--map", f"{H}/small.map", "--scen", path], "scen", **extra)
    case("scen bigger than the limit", ["run", "--map", f"{H}/small.map", "--scen", f"{T}/big.scen"], "scen",
         sparse={"big.scen": 3 * 2**30})
    case("scen bad version", ["run", "--map", f"{H}/small.map", "--scen", write("bad_version.scen", "version 7\n")],
         "version")
    case("scen bad field count", ["run", "--map", f"{H}/small.map", "--scen", write(
        "bad_fields.scen", "version 1\n0\tsmall.map\t16\t16\t1\t1\n")], "fields")
    case("scen out of bounds", ["run", "--map", f"{H}/small.map", "--scen", write(
        "bad_bounds.scen", "version 1\n0\tsmall.map\t16\t16\t99\t1\t2\t2\t3.0\n")], "start")
    case("scen not a number", ["run", "--map", f"{H}/small.map", "--scen", write(
        "bad_number.scen", "version 1\n0\tsmall.map\t16\t16\tone\t1\t2\t2\t3.0\n")], "integers")
    write("ok.scen", "version 1\n0\tsmall.map\t16\t16\t1\t1\t14\t14\t18.4\n")
    case("scen index beyond", ["run", "--scen", f"{H}/ok.scen", "--scen-index", "5"], "scen_index")
    case("scen index huge", ["run", "--scen", f"{H}/ok.scen", "--scen-index", "9" * 40], "scen_index")
    case("scen for another size", ["run", "--map", f"{H}/wide16.map", "--scen", f"{H}/ok.scen"], "scen")
    write("wide16.map", "type octile\nheight 8\nwidth 16\nmap\n" + ("." * 16 + "\n") * 8)
    case("scen map path traversal", ["run", "--scen", write(
        "traversal.scen", "version 1\n0\t../../../../../../../../etc/passwd\t16\t16\t1\t1\t2\t2\t3.0\n")], "map")
    case("scen names a map of 5000 characters", ["run", "--scen", write(
        "long_map_name.scen", f"version 1\n0\t{'n' * 5000}.map\t16\t16\t1\t1\t2\t2\t3.0\n")], "map")
    case("scen long line", ["run", "--map", f"{H}/small.map", "--scen", write(
        "long_line.scen", "version 1\n" + "\t".join(["9" * 3000] * 9) + "\n")], "scen")

    # -- TOML scenarios -------------------------------------------------------------------------
    case("scenario is /dev/zero (issue 17.9)", ["run", "--scenario", "/dev/zero"], "scenario")
    case("scenario bigger than the limit", ["run", "--scenario", f"{T}/big.toml"], "scenario",
         sparse={"big.toml": 3 * 2**30})
    case("scenario is a folder", ["run", "--scenario", H], "scenario")
    case("scenario obstacle_radius 60 on dense (issue 17.5)", ["run", "--scenario", write(
        "radius60.toml", 'preset = "dense"\nobstacle_radius = 60\n')], "obstacle_radius")
    case("scenario deep nesting", ["run", "--scenario", write("deep.toml", "a = " + "[" * 5000 + "]" * 5000)],
         "scenario")
    case("scenario 5000-digit seed", ["run", "--scenario", write("big_int.toml", "seed = 1" + "0" * 5000 + "\n")],
         "scenario")
    case("scenario long unknown key", ["run", "--scenario", write("long_key.toml", "k" * 50_000 + " = 1\n")],
         "unknown")
    case("scenario long footprint", ["run", "--scenario", write(
        "long_value.toml", f'footprint = "{"x" * 10_000}"\n')], "footprint")
    case("scenario 250000 obstacles", ["run", "--scenario", write("obstacles.toml", "obstacle_count = 250000\n")],
         "obstacle_count")
    case("scenario 1000 robots", ["run", "--scenario", write("robots.toml", 'preset = "paper"\n' + "".join(
        f"[[robots]]\nstart = [{1 + i % 490}.5, 0.5]\ngoal = [{1 + i % 490}.5, 499.5]\n" for i in range(1000)))],
        "robots")
    case("scenario 10001 radii", ["run", "--scenario", write(
        "radii.toml", "obstacle_count = 10001\nobstacle_radii = [" + ", ".join(["0.5"] * 10001) + "]\n")],
        "obstacle_count")
    case("scenario 4097 map rows", ["run", "--scenario", write(
        "tall_map.toml", "static_map = [" + ", ".join(['"."'] * 4097) + "]\n")], "height")
    case("scenario dt 1e300", ["run", "--scenario", write("dt.toml", "dt = 1e300\n")], "dt")
    case("scenario max_steps 10^15", ["run", "--scenario", write("max_steps.toml", "max_steps = 1000000000000000\n")],
         "max_steps")
    case("scenario nan speed", ["run", "--scenario", write("nan.toml", "robot_speed = nan\n")], "robot_speed")
    case("scenario map /dev/zero", ["run", "--scenario", f"{T}/map_zero.toml"], "map",
         links={"zero.map": "/dev/zero"}, files={"map_zero.toml": 'map = "zero.map"\n'})
    case("scenario map path traversal", ["run", "--scenario", write(
        "map_traversal.toml", 'map = "../../../../../../../../etc/passwd"\n')], "map")
    case("scenario preset not a string", ["run", "--scenario", write("preset_int.toml", "preset = 5\n")], "preset")
    case("scenario not utf-8", ["run", "--scenario", write("latin1.toml", b'name = "caf\xe9"\n')], "scenario")
    case("scenario malformed", ["run", "--scenario", write("malformed.toml", "width = = 3\n")], "scenario")
    case("scenario number too big for a float", ["run", "--scenario", write(
        "huge_speed.toml", "robot_speed = 1" + "0" * 400 + "\n")], "robot_speed")
    case("scenario long map name", ["run", "--scenario", write("long_map.toml", f'map = "{"m" * 5000}.map"\n')],
         "map")
    case("scenario robots not a list", ["run", "--scenario", write("robots_str.toml", 'robots = "many"\n')],
         "robots")

    # -- traces for replay (issue 17.3) ---------------------------------------------------------
    trace_file("trace_rows", "robot", setitem("robot", np.zeros((3, 2))))
    trace_file("trace_radii", "obstacle_radius", setitem("obstacle_radius", np.full(5, 0.5)))
    trace_file("trace_3cols", "robot", setitem("robot", np.zeros((5, 3))))
    trace_file("trace_str_robot", "robot", setitem("robot", np.array([["a", "b"]] * 5)))
    trace_file("trace_seen_range", "seen_step", setitem("seen_step", np.full((5, 2), 9, dtype=np.int64)))
    trace_file("trace_scalar_map", "static_map", setitem("static_map", np.asarray(True)))
    trace_file("trace_map_60000", "static_map", raw={"static_map.npy": npy_header_only((60000, 60000), "|b1")},
               compress=True)
    trace_file("trace_map_5000", "static_map", setitem("static_map", np.zeros((5000, 5000), dtype=bool)),
               compress=True)
    trace_file("trace_obstacles_huge", "obstacles", raw={"obstacles.npy": npy_header_only((10**6, 10**4, 2), "<f8")})
    trace_file("trace_nan_robot", "robot", lambda a: a["robot"].__setitem__((2, 0), np.nan))
    trace_file("trace_inf_obstacle", "obstacles", lambda a: a["obstacles"].__setitem__((1, 1, 1), np.inf))
    trace_file("trace_offsets_range", "plan_offsets", setitem("plan_offsets", np.array([0, 50], dtype=np.int64)))
    trace_file("trace_offsets_decreasing", "plan_offsets", lambda a: (
        a.__setitem__("plan_steps", np.array([0, 1], dtype=np.int64)),
        a.__setitem__("plan_offsets", np.array([0, 2, 1], dtype=np.int64))))
    trace_file("trace_offsets_start", "plan_offsets", setitem("plan_offsets", np.array([1, 2], dtype=np.int64)))
    trace_file("trace_checks_range", "checks", setitem("checks", np.array([40], dtype=np.int64)))
    trace_file("trace_checks_float", "checks", setitem("checks", np.array([1.5])))
    trace_file("trace_plan_steps_range", "plan_steps", setitem("plan_steps", np.array([-3], dtype=np.int64)))
    trace_file("trace_plan_points_shape", "plan_points", setitem("plan_points", np.zeros((2, 3))))
    trace_file("trace_plan_times_len", "plan_times", setitem("plan_times", np.zeros(7)))
    trace_file("trace_time_2d", "time", setitem("time", np.zeros((5, 1))))
    trace_file("trace_time_huge", "time", lambda a: (a.__setitem__("dt", np.asarray(1e300)),
                                                      a.__setitem__("time", np.arange(5) * 1e300)))
    trace_file("trace_negative_dt", "dt", setitem("dt", np.asarray(-1.0)))
    trace_file("trace_dt_array", "dt", setitem("dt", np.ones(3)))
    trace_file("trace_footprint_unknown", "footprint", setitem("footprint", np.asarray("hexagon")))
    trace_file("trace_footprint_long", "footprint", setitem("footprint", np.asarray("x" * 5000)))
    trace_file("trace_risk_eps", "risk_eps", lambda a: (a.__setitem__("footprint", np.asarray("risk")),
                                                         a.__setitem__("risk_eps", np.asarray(5.0))))
    trace_file("trace_map_uint8", "static_map", setitem("static_map", np.zeros((10, 10), dtype=np.uint8)))
    trace_file("trace_robot_outside", "robot", lambda a: a["robot"].__setitem__((3, 1), 1e300))
    trace_file("trace_complex", "obstacle_speed", setitem("obstacle_speed", np.full(2, 1 + 1j)))
    trace_file("trace_structured", "start", setitem("start", np.zeros(2, dtype=[("x", "<f8")])))
    trace_file("trace_seed_negative", "seed", setitem("seed", np.asarray(-4)))
    trace_file("trace_pickled", "seed", setitem("seed", np.array([{"a": 1}], dtype=object)))
    trace_file("trace_missing_field", "lacks", drop("seen_step"))
    trace_file("trace_truncated_member", "time", raw={"time.npy": npy(np.arange(5.0))[:-8]})
    trace_file("trace_many_members", "members", raw={f"x{i}.npy": b"" for i in range(200)})
    trace_file("trace_npy_v3", "time", raw={"time.npy": b"\x93NUMPY\x03\x00" + npy(np.arange(5.0))[8:]})
    case("replay a single .npy", ["replay", write("single.npz", npy(np.arange(5.0))), "--rrd", f"{T}/out.rrd"],
         "trace")
    case("replay text", ["replay", write("text.npz", "not a zip\n"), "--rrd", f"{T}/out.rrd"], "trace")
    case("replay empty file", ["replay", write("empty.npz", ""), "--rrd", f"{T}/out.rrd"], "trace")
    case("replay a zip of text", ["replay", write("zip_text.npz", npz({"readme.txt": b"hello"})), "--rrd",
                                  f"{T}/out.rrd"], "trace")
    path, extra = zero("zero.npz")
    case("replay /dev/zero", ["replay", path, "--rrd", f"{T}/out.rrd"], "trace", **extra)
    case("replay a folder", ["replay", H, "--rrd", f"{T}/out.rrd"], "trace")
    case("replay bigger than the limit", ["replay", f"{T}/big.npz", "--rrd", f"{T}/out.rrd"], "trace",
         sparse={"big.npz": 3 * 2**30})
    write("trace_ok.npz", npz({f"{k}.npy": npy(v) for k, v in base_trace().items()}))

    # -- command-line numbers and names ---------------------------------------------------------
    dense = ["run", "--preset", "dense"]
    case("--obstacle-radius-range 60 60 on dense (issue 17.5)", [*dense, "--obstacle-radius-range", "60", "60"],
         "obstacle_radius_range")
    case("--obstacle-radius-range 0.5 1e12", [*dense, "--obstacle-radius-range", "0.5", "1e12"],
         "obstacle_radius_range")
    case("--obstacle-radius-range nan nan", [*dense, "--obstacle-radius-range", "nan", "nan"],
         "obstacle_radius_range")
    case("--obstacle-radius-range 3 2", [*dense, "--obstacle-radius-range", "3", "2"], "obstacle_radius_range")
    case("--obstacle-speed-range 0 inf", [*dense, "--obstacle-speed-range", "0", "inf"], "obstacle_speed_range")
    case("bench --seeds 0:1000000000 (issue 17.6)", ["bench", "--seeds", "0:1000000000", "--out", f"{T}/b"], "seeds")
    case("bench --seeds 0:10^30", ["bench", "--seeds", "0:" + "9" * 30, "--out", f"{T}/b"], "seeds")
    case("bench --seeds 10^30", ["bench", "--seeds", "9" * 30, "--out", f"{T}/b"], "seeds")
    case("bench --seeds 5:3", ["bench", "--seeds", "5:3", "--out", f"{T}/b"], "seeds")
    case("bench --seeds long", ["bench", "--seeds", rep("1,", 50_000), "--out", f"{T}/b"], "seeds")
    case("--robots 10^12 (issue 17.7)", ["run", "--robots", "1000000000000"], "robots")
    case("--robots 1000", ["run", "--robots", "1000"], "robots")
    case("--robots 0", ["run", "--robots", "0"], "robots")
    case("bench --timeout inf (issue 17.8)", ["bench", "--timeout", "inf", "--out", f"{T}/b"], "timeout")
    case("bench --timeout 1e12", ["bench", "--timeout", "1e12", "--out", f"{T}/b"], "timeout")
    case("bench --timeout nan", ["bench", "--timeout", "nan", "--out", f"{T}/b"], "timeout")
    case("bench --timeout -1", ["bench", "--timeout", "-1", "--out", f"{T}/b"], "timeout")
    case("bench --jobs 0", ["bench", "--jobs", "0", "--seeds", "0", "--out", f"{T}/b"], "jobs")
    case("bench --out is a file", ["bench", "--seeds", "0", "--out", f"{H}/small.map"], "out")
    case("bench --planners long", ["bench", "--planners", rep("P", 100_000), "--out", f"{T}/b"], "planners")
    case("bench --scenarios long", ["bench", "--scenarios", rep("s", 100_000) + ".toml", "--out", f"{T}/b"], "scenario")
    case("--rrd a folder (issue 17.10)", ["run", *SMALL, "--rrd", T], "rrd")
    case("--rrd under a file", ["run", *SMALL, "--rrd", f"{H}/small.map/x.rrd"], "rrd")
    case("--rrd in /proc", ["run", *SMALL, "--rrd", "/proc/hostile.rrd"], "rrd")
    case("--rrd empty", ["run", *SMALL, "--rrd", ""], "rrd")
    case("replay --rrd a folder", ["replay", f"{H}/trace_ok.npz", "--rrd", T], "rrd")
    case("compare --rrd a folder", ["compare", *SMALL[:2], "--planners", "RRTConnect", "--rrd", T], "rrd")
    case("--rrd name too long", ["run", *SMALL, "--rrd", f"{T}/" + "r" * 300 + ".rrd"], "rrd")
    case("--trace name too long", ["run", *SMALL, "--trace", f"{T}/" + "t" * 300 + ".npz"], "trace")
    case("--trace under a file", ["run", *SMALL, "--trace", f"{H}/small.map/t.npz"], "trace")
    case("--robots 3 --trace under a file", ["run", *SMALL, "--robots", "3", "--trace", f"{H}/small.map/t.npz"],
         "trace")
    case("--trace a folder", ["run", *SMALL, "--trace", T], "trace")
    case("--obstacles 250000 (issue 17.11)", ["run", "--obstacles", "250000"], "obstacle_count")
    case("--obstacles 10001", ["run", "--obstacles", "10001"], "obstacle_count")
    case("--obstacles 5000 for 5000 steps", ["run", "--obstacles", "5000"], "max_steps")
    case("--max-steps 10^15", ["run", "--max-steps", "1000000000000000"], "max_steps")
    case("--obstacle-speed 1e300", [*dense, "--obstacle-speed", "1e300"], "obstacle_speed")
    case("--robot-speed 1e300", [*dense, "--robot-speed", "1e300"], "robot_speed")
    case("scenario obstacle_speeds 1e300", ["run", "--scenario", write(
        "speeds.toml", 'preset = "dense"\nobstacle_count = 2\nobstacle_speeds = [0.5, 1e300]\n')], "obstacle_speeds")
    case("--width 0", ["run", "--width", "0"], "width")
    case("--width 5000", ["run", "--width", "5000"], "width")
    case("--seed -1", ["run", "--seed", "-1"], "seed")
    case("--seed 2^64", ["run", "--seed", str(2**64)], "seed")
    case("--seed 5000 digits", ["run", "--seed", rep("9", 5000)], "seed")
    case("--robot-speed nan", ["run", "--robot-speed", "nan"], "robot_speed")
    case("--robot-speed inf", ["run", "--robot-speed", "inf"], "robot_speed")
    case("--obstacle-speed -1", ["run", "--obstacle-speed", "-1"], "obstacle_speed")
    case("--sensor-range nan", ["run", "--sensor-range", "nan"], "sensor_range")
    case("--risk-eps 2", ["run", "--footprint", "risk", "--risk-eps", "2"], "risk_eps")
    case("--horizon -1", ["run", *SMALL, "--horizon", "-1"], "horizon")
    case("--start nan nan", ["run", "--start", "nan", "nan"], "start")
    case("--goal 1e308 1e308", ["run", "--goal", "1e308", "1e308"], "goal")
    case("--map-seed -1", ["run", "--preset", "maze", "--map-seed", "-1"], "map_seed")
    case("--scen-index without --scen", ["run", "--scen-index", "1"], "scen_index")
    case("--preset long", ["run", "--preset", rep("p", 100_000)], "preset")
    case("--policy long", ["run", *SMALL, "--policy", rep("q", 100_000)], "policy")
    case("--planner long", ["run", *SMALL, "--planner", rep("R", 100_000)], "planner")
    case("--footprint long", ["run", "--footprint", rep("f", 100_000)], "footprint")
    case("--seed not a number, long", ["run", "--seed", rep("x", 100_000)], "seed")
    case("--map long missing path", ["run", "--map", rep("m", 4000) + ".map"], "map")
    case("unknown option, long", ["run", "--" + rep("o", 100_000)], "unrecognized")
    case("--planning bogus", ["run", *SMALL, "--planning", "warp"], "planning")

    (HERE / "cases.json").write_text(json.dumps(CASES, indent=1) + "\n")
    print(f"{len(CASES)} cases, {sum(1 for _ in HERE.iterdir())} files in {HERE}")


if __name__ == "__main__":
    main()
