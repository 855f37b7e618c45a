"""Trace.load refuses what is not a trace, naming the array at fault, before reading data it cannot hold
(issue 17): shapes and dtypes from the .npy headers, then finite values and indices in range."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from ompl_checkreset import preset, run_episode
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.limits import MAX_ERROR_LINE, MAX_SIDE
from ompl_checkreset.trace import Trace


@pytest.fixture(scope="module")
def arrays() -> dict[str, np.ndarray]:
    """A real trace's arrays (a short episode with checks, plans and a limited sensor)."""
    sc = preset("dense", seed=2, width=30, height=30, goal=(29.5, 29.5), obstacle_count=6, sensor_range=8.0)
    tr = run_episode(sc).trace
    assert len(tr.checks) and len(tr.plan_steps) and (tr.seen_step == -1).any()
    return {k: np.asarray(getattr(tr, k)) for k in tr.__dataclass_fields__ if getattr(tr, k) is not None}


def npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asanyarray(a), allow_pickle=True)
    return buf.getvalue()


def header_only(shape: tuple, descr: str) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def write_npz(path, members: dict[str, bytes], compress: bool = False) -> None:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED) as z:
        for name, data in members.items():
            z.writestr(name, data)


def refusal(path) -> str:
    with pytest.raises(ConfigError) as err:
        Trace.load(path)
    assert err.value.field == "trace"
    text = str(err.value)
    assert "\n" not in text and len(text) <= MAX_ERROR_LINE - len("ompl-checkreset: error: "), text
    return text


def with_changes(arrays, path, **changes) -> None:
    members = {f"{k}.npy": npy(v) for k, v in arrays.items()}
    members.update({f"{k}.npy": v if isinstance(v, bytes) else npy(v) for k, v in changes.items()})
    write_npz(path, members)


def test_a_real_trace_loads_unchanged(arrays, tmp_path):
    write_npz(tmp_path / "t.npz", {f"{k}.npy": npy(v) for k, v in arrays.items()})
    back = Trace.load(tmp_path / "t.npz")
    assert back.equals(Trace(**{k: (v.item() if v.ndim == 0 else v) for k, v in arrays.items()}))
    assert back.robot.dtype == np.float64 and back.checks.dtype == np.int64 and back.static_map.dtype == bool
    assert isinstance(back.dt, float) and isinstance(back.seed, int) and isinstance(back.footprint, str)


def test_byte_order_fortran_order_and_compression_are_accepted(arrays, tmp_path):
    changed = {"robot": np.asfortranarray(arrays["robot"]).astype(">f8"), "checks": arrays["checks"].astype(np.int32),
               "obstacle_radius": arrays["obstacle_radius"].astype(np.float32)}
    members = {f"{k}.npy": npy(changed.get(k, v)) for k, v in arrays.items()}
    write_npz(tmp_path / "t.npz", members, compress=True)
    back = Trace.load(tmp_path / "t.npz")
    np.testing.assert_array_equal(back.robot, arrays["robot"])
    assert back.robot.dtype == np.float64 and back.checks.dtype == np.int64


def _steps(a) -> int:
    return len(a["time"]) - 1


# name -> (change(arrays) -> {field: new array or raw bytes}, the array the line must name)
CORRUPTIONS = {
    "robot rows": (lambda a: {"robot": a["robot"][:-2]}, "robot"),
    "robot columns": (lambda a: {"robot": np.zeros((len(a["robot"]), 3))}, "robot"),
    "robot strings": (lambda a: {"robot": a["robot"].astype(str)}, "robot"),
    "robot nan": (lambda a: {"robot": np.where(np.arange(a["robot"].size).reshape(a["robot"].shape) == 3, np.nan,
                                               a["robot"])}, "robot"),
    "robot huge": (lambda a: {"robot": a["robot"] + 1e300}, "robot"),
    "obstacles rows": (lambda a: {"obstacles": a["obstacles"][1:]}, "obstacles"),
    "obstacles inf": (lambda a: {"obstacles": a["obstacles"] * np.inf}, "obstacles"),
    "radii count": (lambda a: {"obstacle_radius": np.ones(len(a["obstacle_radius"]) + 1)}, "obstacle_radius"),
    "negative radius": (lambda a: {"obstacle_radius": -a["obstacle_radius"]}, "obstacle_radius"),
    "speeds count": (lambda a: {"obstacle_speed": np.ones(1)}, "obstacle_speed"),
    "complex speeds": (lambda a: {"obstacle_speed": a["obstacle_speed"] + 1j}, "obstacle_speed"),
    "time 2-D": (lambda a: {"time": a["time"][:, None]}, "time"),
    "time falls": (lambda a: {"time": a["time"][::-1].copy()}, "time"),
    "dt zero": (lambda a: {"dt": np.asarray(0.0)}, "dt"),
    "dt an array": (lambda a: {"dt": np.ones(2)}, "dt"),
    "dt too long": (lambda a: {"dt": np.asarray(1e11)}, "dt"),
    "robot speed negative": (lambda a: {"robot_speed": np.asarray(-1.0)}, "robot_speed"),
    "start of 3": (lambda a: {"start": np.zeros(3)}, "start"),
    "goal nan": (lambda a: {"goal": np.array([np.nan, 1.0])}, "goal"),
    "checks beyond the end": (lambda a: {"checks": np.array([_steps(a) + 1])}, "checks"),
    "checks negative": (lambda a: {"checks": np.array([-1])}, "checks"),
    "checks fractional": (lambda a: {"checks": np.array([1.5])}, "checks"),
    "map 1-D": (lambda a: {"static_map": a["static_map"][0]}, "static_map"),
    "map scalar": (lambda a: {"static_map": np.asarray(True)}, "static_map"),
    "map of bytes": (lambda a: {"static_map": a["static_map"].astype(np.uint8)}, "static_map"),
    "map empty": (lambda a: {"static_map": np.zeros((0, 5), dtype=bool)}, "static_map"),
    "plan steps beyond": (lambda a: {"plan_steps": a["plan_steps"] + _steps(a) + 1}, "plan_steps"),
    "plan steps fall": (lambda a: {"plan_steps": np.array([3, 1]),
                                   "plan_offsets": np.array([0, 1, len(a["plan_points"])])}, "plan_steps"),
    "offsets count": (lambda a: {"plan_offsets": a["plan_offsets"][:-1]}, "plan_offsets"),
    "offsets past the points": (lambda a: {"plan_offsets": a["plan_offsets"] + 1}, "plan_offsets"),
    "offsets fall": (lambda a: {"plan_steps": np.array([0, 0]),
                                "plan_offsets": np.array([0, len(a["plan_points"]), 1])}, "plan_offsets"),
    "plan points columns": (lambda a: {"plan_points": np.zeros((len(a["plan_points"]), 3))}, "plan_points"),
    "plan times count": (lambda a: {"plan_times": np.zeros(len(a["plan_times"]) + 1)}, "plan_times"),
    "seen beyond the end": (lambda a: {"seen_step": a["seen_step"] + _steps(a) + 2}, "seen_step"),
    "seen below -1": (lambda a: {"seen_step": np.full_like(a["seen_step"], -2)}, "seen_step"),
    "seen in the future": (lambda a: {"seen_step": np.full_like(a["seen_step"], _steps(a))}, "seen_step"),
    "seen columns": (lambda a: {"seen_step": a["seen_step"][:, :-1]}, "seen_step"),
    "seed negative": (lambda a: {"seed": np.asarray(-1)}, "seed"),
    "seed of 2**64 - 1": (lambda a: {"seed": np.asarray(2**64 - 1, dtype=np.uint64)}, "seed"),
    "seed pickled": (lambda a: {"seed": np.array([{"a": 1}], dtype=object)}, "seed"),
    "footprint unknown": (lambda a: {"footprint": np.asarray("hexagon")}, "footprint"),
    "footprint long": (lambda a: {"footprint": np.asarray("x" * 1000)}, "footprint"),
    "footprint a number": (lambda a: {"footprint": np.asarray(3)}, "footprint"),
    "risk without eps": (lambda a: {"footprint": np.asarray("risk"), "risk_eps": np.asarray(np.nan)}, "risk_eps"),
    "structured start": (lambda a: {"start": np.zeros(2, dtype=[("x", "<f8")])}, "start"),
    "truncated data": (lambda a: {"time": npy(a["time"])[:-8]}, "time"),
    "damaged header": (lambda a: {"robot": b"\x93NUMPY\x01\x00\xff\xffgarbage"}, "robot"),
    "npy version 3": (lambda a: {"time": b"\x93NUMPY\x03\x00" + npy(a["time"])[8:]}, "time"),
    "map declared 60000 x 60000": (lambda a: {"static_map": header_only((60000, 60000), "|b1")}, "static_map"),
    "map declared 4097 wide": (lambda a: {"static_map": header_only((10, MAX_SIDE + 1), "|b1")}, "static_map"),
    "obstacles declared 10^6 of them": (lambda a: {"obstacles": header_only((len(a["time"]), 10**6, 2), "<f8")},
                                        "obstacles"),
    "obstacles declared 10^6 steps": (lambda a: {"time": header_only((10**6,), "<f8")}, "robot"),
    "obstacle-steps declared 10^8": (lambda a: {"time": header_only((10**6,), "<f8"),
                                                "robot": header_only((10**6, 2), "<f8"),
                                                "obstacles": header_only((10**6, 100, 2), "<f8")}, "obstacles"),
}


@pytest.mark.parametrize("case", CORRUPTIONS)
def test_a_corrupt_trace_is_refused_naming_the_array(case, arrays, tmp_path):
    change, name = CORRUPTIONS[case]
    with_changes(arrays, tmp_path / "bad.npz", **change(arrays))
    text = refusal(tmp_path / "bad.npz")
    assert f": {name}: " in text or f"arrays: {name}" in text, text


def test_declared_sizes_are_refused_before_any_data_is_read(arrays, tmp_path, monkeypatch):
    import ompl_checkreset.trace as trace_module

    def no_data(*args, **kwargs):
        raise AssertionError("array data read before the headers were all checked")

    monkeypatch.setattr(trace_module, "_data", no_data)
    with_changes(arrays, tmp_path / "bad.npz", static_map=header_only((60000, 60000), "|b1"))
    assert "static_map" in refusal(tmp_path / "bad.npz")
    # A declared shape that disagrees with the others also fails on headers alone.
    with_changes(arrays, tmp_path / "bad2.npz", seen_step=header_only((3, 3), "<i8"))
    assert "seen_step" in refusal(tmp_path / "bad2.npz")


def test_a_missing_array_is_named(arrays, tmp_path):
    write_npz(tmp_path / "t.npz", {f"{k}.npy": npy(v) for k, v in arrays.items() if k != "plan_times"})
    assert "plan_times" in refusal(tmp_path / "t.npz")


def test_a_trace_without_risk_eps_loads_with_nan(arrays, tmp_path):
    write_npz(tmp_path / "t.npz", {f"{k}.npy": npy(v) for k, v in arrays.items() if k != "risk_eps"})
    assert np.isnan(Trace.load(tmp_path / "t.npz").risk_eps)


@pytest.mark.parametrize("kind", ["not a zip", "empty", "a single .npy", "zip of text", "many members", "device",
                                  "folder", "missing"])
def test_what_is_not_a_trace_file_is_one_line(kind, arrays, tmp_path):
    p = tmp_path / "x.npz"
    if kind == "not a zip":
        p.write_text("hello\n")
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "a single .npy":
        p.write_bytes(npy(arrays["time"]))
    elif kind == "zip of text":
        write_npz(p, {"readme.txt": b"hi"})
    elif kind == "many members":
        write_npz(p, {f"{k}.npy": npy(v) for k, v in arrays.items()} | {f"x{i}.npy": b"" for i in range(100)})
    elif kind == "device":
        p = "/dev/zero"
    elif kind == "folder":
        p = tmp_path
    else:
        p = tmp_path / "missing.npz"
    refusal(p)
