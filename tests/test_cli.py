"""The command line, in process (`main`) and end to end (a fresh interpreter / the console script)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from independent_audit import audit_trace

from ompl_checkreset import Trace, preset, run_episode
from ompl_checkreset.cli import main

REQUIRED_KEYS = {
    "reached_goal", "collisions", "checks", "replans", "steps", "sim_time", "path_length", "straight_line",
    "planning_time_s", "wall_time_s", "planner", "policy", "seed",
}
# docs/cli.md: the exact key set of `run --json`.
ALL_KEYS = REQUIRED_KEYS | {"outcome", "failed_plans", "fallback_steps", "unsafe_steps", "scenario", "early_checks",
                            "detours", "waits", "slowdowns", "cost", "optimal_length", "bucket", "path_over_optimal",
                            "units"}
TIMING_KEYS = {"planning_time_s", "wall_time_s"}

SMALL = ["--preset", "dense", "--width", "30", "--height", "30", "--obstacles", "5"]


def call_main(argv, capsys) -> tuple[int, str, str]:
    """``main(argv)`` in process: (exit code, stdout, stderr); argparse's SystemExit counts too."""
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def console_script() -> list[str] | None:
    here = Path(sys.executable).with_name("ompl-checkreset")
    if here.exists():
        return [str(here)]
    found = shutil.which("ompl-checkreset")
    return [found] if found else None


# -- run --json ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def dense3_summary() -> dict:
    return run_episode(preset("dense", seed=3)).summary()


def check_json_summary(stdout: str, expected: dict) -> dict:
    lines = stdout.splitlines()
    assert len(lines) == 1, stdout
    data = json.loads(lines[0])
    assert isinstance(data, dict)
    assert set(data) >= REQUIRED_KEYS
    assert set(data) == ALL_KEYS
    assert data["seed"] == 3
    assert data["planner"] == "GridSearch"  # the default
    assert data["policy"] == "check-and-reset"
    assert data["scenario"] == "dense"
    assert data["reached_goal"] is True and data["outcome"] == "reached"
    assert data["collisions"] == 0
    assert isinstance(data["steps"], int) and data["steps"] > 0
    assert data["sim_time"] == pytest.approx(data["steps"] * 1.0)
    assert data["path_length"] >= data["straight_line"] - 0.5
    assert data["straight_line"] == pytest.approx(99 * 2**0.5)
    assert data["wall_time_s"] >= data["planning_time_s"] >= 0
    # Deterministic: the same numbers as the library computes here (timings aside).
    assert {k: v for k, v in data.items() if k not in TIMING_KEYS} == {
        k: v for k, v in expected.items() if k not in TIMING_KEYS}
    return data


def test_run_json_in_process(capsys, dense3_summary):
    code, out, err = call_main(["run", "--json", "--seed", "3", "--preset", "dense"], capsys)
    assert code == 0, err
    check_json_summary(out, dense3_summary)
    assert "Traceback" not in err
    assert "obstacle_speed" not in err  # no speed warning at half the robot's speed


def test_run_json_subprocess(run_cli, dense3_summary):
    proc = run_cli("run", "--json", "--seed", "3", "--preset", "dense")
    assert proc.returncode == 0, proc.stderr
    check_json_summary(proc.stdout, dense3_summary)
    assert "Traceback" not in proc.stderr


def test_run_json_console_script(dense3_summary):
    script = console_script()
    if script is None:
        pytest.skip("console script ompl-checkreset is not installed next to this interpreter nor on PATH")
    proc = subprocess.run([*script, "run", "--json", "--seed", "3", "--preset", "dense"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    check_json_summary(proc.stdout, dense3_summary)


def test_run_human_output(capsys):
    code, out, err = call_main(["run", *SMALL, "--seed", "1"], capsys)
    assert code == 0, err
    assert "collisions" in out and "outcome" in out and "seed 1" in out
    with pytest.raises(json.JSONDecodeError):
        json.loads(out)


def test_run_overrides_reach_the_scenario(capsys):
    code, out, _ = call_main(["run", "--json", *SMALL, "--seed", "2", "--motion", "bounce",
                              "--footprint", "square", "--max-steps", "500"], capsys)
    assert code == 0
    data = json.loads(out)
    sc = preset("dense", seed=2, width=30, height=30, goal=(29.5, 29.5), obstacle_count=5,
                obstacle_motion="bounce", footprint="square", max_steps=500)
    expected = run_episode(sc).summary()
    assert {k: v for k, v in data.items() if k not in TIMING_KEYS} == {
        k: v for k, v in expected.items() if k not in TIMING_KEYS}
    assert data["straight_line"] == pytest.approx(29 * 2**0.5)  # goal moved to the far corner


# -- --trace -----------------------------------------------------------------------------


def test_run_trace_in_process(tmp_path, capsys):
    out_file = tmp_path / "run.npz"
    code, out, err = call_main(["run", "--json", *SMALL, "--seed", "4", "--trace", str(out_file)], capsys)
    assert code == 0, err
    data = json.loads(out)
    tr = Trace.load(out_file)
    assert tr.steps == data["steps"]
    assert tr.seed == 4
    assert len(tr.checks) == data["checks"]
    assert tr.obstacles.shape[1] == 5
    assert tr.static_map.shape == (30, 30)
    rep = audit_trace(tr)
    assert rep.clean, rep.describe()
    sc = preset("dense", seed=4, width=30, height=30, goal=(29.5, 29.5), obstacle_count=5)
    assert tr.equals(run_episode(sc).trace)


def test_run_trace_subprocess(tmp_path, run_cli):
    out_file = tmp_path / "sub.npz"
    proc = run_cli("run", "--json", "--seed", "3", "--preset", "dense", "--trace", out_file)
    assert proc.returncode == 0, proc.stderr
    tr = Trace.load(out_file)
    assert tr.equals(run_episode(preset("dense", seed=3)).trace)
    assert tr.steps == json.loads(proc.stdout)["steps"]


def test_run_trace_unwritable(tmp_path, capsys):
    code, out, err = call_main(["run", *SMALL, "--trace", str(tmp_path / "no" / "such" / "dir" / "t.npz")], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "trace" in lines[0]
    assert "Traceback" not in err


# -- bad input ---------------------------------------------------------------------------


def _bad_cases(data_dir: Path, tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    """name -> (argv, a word the one stderr line must contain)."""
    return {
        "unknown planner": (["run", "--planner", "NoSuchPlanner"], "planner"),
        "crashing planner": (["run", "--planner", "AORRTC"], "planner"),
        "unknown policy": (["run", *SMALL, "--policy", "teleport"], "policy"),
        "unknown footprint": (["run", "--footprint", "hexagon"], "footprint"),
        "unknown motion": (["run", "--motion", "fly"], "obstacle_motion"),
        "unknown preset": (["run", "--preset", "nope"], "preset"),
        "negative obstacle speed": (["run", "--obstacle-speed", "-1"], "obstacle_speed"),
        "zero robot speed": (["run", "--robot-speed", "0"], "robot_speed"),
        "negative robot speed": (["run", "--robot-speed", "-2"], "robot_speed"),
        "zero width": (["run", "--width", "0"], "width"),
        "negative height": (["run", "--height", "-5"], "height"),
        "negative seed": (["run", "--seed", "-1"], "seed"),
        "negative obstacles": (["run", "--obstacles", "-3"], "obstacle_count"),
        "zero sensor range": (["run", "--sensor-range", "0"], "sensor_range"),
        "zero max steps": (["run", "--max-steps", "0"], "max_steps"),
        "negative horizon": (["run", *SMALL, "--horizon", "-1"], "horizon"),
        "start out of bounds": (["run", "--start", "600", "600"], "start"),
        "start negative": (["run", "--preset", "dense", "--start", "-1", "3"], "start"),
        "goal out of bounds": (["run", "--preset", "dense", "--goal", "100", "50"], "goal"),
        "goal in a static cell": (["run", "--scenario", str(data_dir / "goal_in_wall.toml")], "goal"),
        "resize a static map": (["run", "--scenario", str(data_dir / "walls.toml"), "--width", "20"], "width"),
        "missing TOML file": (["run", "--scenario", str(tmp_path / "missing.toml")], "scenario"),
        "TOML path is a directory": (["run", "--scenario", str(tmp_path)], "scenario"),
        "binary TOML file": (["run", "--scenario", str(tmp_path / "binary.toml")], "scenario"),
        "malformed TOML": (["run", "--scenario", str(data_dir / "malformed.toml")], "scenario"),
        "unknown TOML key": (["run", "--scenario", str(data_dir / "unknown_key.toml")], "obstacle_cuont"),
        "obstacles not an int": (["run", "--obstacles", "x"], "obstacles"),
        "seed not an int": (["run", "--seed", "3.5"], "seed"),
        "speed not a number": (["run", "--robot-speed", "fast"], "robot-speed"),
        "start needs two numbers": (["run", "--start", "1"], "start"),
        "unknown option": (["run", "--colour", "red"], "--colour"),
        "unknown command": (["fly"], "fly"),
    }


BAD = list(_bad_cases(Path("."), Path(".")))


@pytest.fixture
def bad_cases(data_dir, tmp_path):
    (tmp_path / "binary.toml").write_bytes(b"\xff\xfe\x00\x81 not utf-8\n")
    return _bad_cases(data_dir, tmp_path)


def check_one_line_error(code, out, err, word):
    assert code == 2, f"exit code {code}; stderr: {err!r}"
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one stderr line, got {lines!r}"
    assert word in lines[0], lines[0]
    assert "error" in lines[0]
    assert out == ""


@pytest.mark.parametrize("case", BAD)
def test_bad_input_in_process(case, bad_cases, capsys):
    argv, word = bad_cases[case]
    code, out, err = call_main(argv, capsys)
    check_one_line_error(code, out, err, word)


@pytest.mark.parametrize("case", ["unknown planner", "unknown footprint", "unknown motion", "unknown preset",
                                  "negative obstacle speed", "zero robot speed", "start out of bounds",
                                  "goal in a static cell", "missing TOML file", "binary TOML file",
                                  "malformed TOML", "obstacles not an int", "crashing planner"])
def test_bad_input_subprocess(case, bad_cases, run_cli):
    argv, word = bad_cases[case]
    proc = run_cli(*argv)
    check_one_line_error(proc.returncode, proc.stdout, proc.stderr, word)


def test_unknown_planner_lists_the_allowed(capsys):
    _, _, err = call_main(["run", "--planner", "Nope"], capsys)
    assert "RRTConnect" in err and "'Nope'" in err


# -- listings ------------------------------------------------------------------------------


def test_planners_listing(capsys):
    code, out, err = call_main(["planners"], capsys)
    assert code == 0 and err == ""
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "RRTConnect" in lines
    assert "[default" in lines["GridSearch"] and "default" not in lines["RRTConnect"]
    assert "space-time default" in lines["SafeInterval"]
    assert "KNOWN TO CRASH" not in lines["RRTConnect"]
    assert "AORRTC" in lines
    assert "KNOWN TO CRASH" in lines["AORRTC"]
    crashing = [name for name, line in lines.items() if "KNOWN TO CRASH" in line]
    assert crashing == ["AORRTC"]


def test_planners_listing_subprocess(run_cli):
    proc = run_cli("planners")
    assert proc.returncode == 0
    assert any(line.startswith("RRTConnect") for line in proc.stdout.splitlines())
    assert any(line.startswith("AORRTC") and "KNOWN TO CRASH" in line for line in proc.stdout.splitlines())


def test_presets_and_policies_listing(capsys):
    code, out, _ = call_main(["presets"], capsys)
    assert code == 0
    names = [line.split()[0] for line in out.splitlines() if line.strip()]
    assert {"default", "paper", "dense"} <= set(names)
    code, out, _ = call_main(["policies"], capsys)
    assert code == 0 and out.split()[0] == "check-and-reset"


def test_no_command_is_an_error(capsys):
    code, _, err = call_main([], capsys)
    assert code == 2
    assert "Traceback" not in err


# -- warnings -------------------------------------------------------------------------------


@pytest.mark.parametrize("speed", ["1.0", "1.5"])
def test_fast_obstacles_run_with_a_warning(run_cli, speed):
    proc = run_cli("run", "--json", *SMALL, "--obstacles", "3", "--seed", "2", "--max-steps", "300",
                   "--obstacle-speed", speed)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data) == ALL_KEYS
    assert "Traceback" not in proc.stderr
    warn = [line for line in proc.stderr.splitlines() if "obstacle_speed" in line]
    assert len(warn) == 1, proc.stderr
    assert "robot_speed" in warn[0]


def test_slow_obstacles_run_without_a_speed_warning(run_cli):
    proc = run_cli("run", "--json", *SMALL, "--obstacles", "3", "--seed", "2", "--obstacle-speed", "0.9")
    assert proc.returncode == 0, proc.stderr
    assert "obstacle_speed" not in proc.stderr
    assert json.loads(proc.stdout)["collisions"] == 0


def test_json_stdout_is_clean_with_verbose(run_cli):
    # OMPL's and the loop's log go to stderr; stdout stays one JSON object.
    proc = run_cli("run", "--json", "--verbose", *SMALL, "--seed", "5")
    assert proc.returncode == 0, proc.stderr
    assert set(json.loads(proc.stdout)) == ALL_KEYS


def test_trace_written_by_cli_has_documented_fields(tmp_path, run_cli):
    out_file = tmp_path / "t.npz"
    proc = run_cli("run", *SMALL, "--seed", "6", "--trace", out_file)
    assert proc.returncode == 0, proc.stderr
    with np.load(out_file, allow_pickle=False) as z:
        names = set(z.files)
    assert names == {
        "time", "robot", "obstacles", "robot_radius", "obstacle_radius", "robot_speed", "obstacle_speed",
        "dt", "start", "goal", "goal_tolerance", "checks", "static_map", "plan_steps", "plan_offsets",
        "plan_points", "plan_times", "seed", "seen_step", "footprint", "risk_eps",
    }


def test_objective_flags_reach_the_planner(capsys):
    code, out, err = call_main(["run", *SMALL, "--planner", "BITstar", "--objective", "clearance",
                                "--clearance-weight", "2", "--clearance-scale", "5", "--json"], capsys)
    assert code == 0, err
    s = json.loads(out)
    assert s["planner"] == "BITstar" and s["collisions"] == 0


@pytest.mark.parametrize(("argv", "field"), [
    (["--objective", "clearance"], "objective"),  # the default planner ignores objectives
    (["--planner", "BITstar", "--objective", "shortest"], "objective"),
    (["--planner", "BITstar", "--objective", "clearance", "--clearance-scale", "0"], "clearance_scale"),
])
def test_bad_objective_flags_are_one_line_errors(argv, field, capsys):
    code, out, err = call_main(["run", *SMALL, *argv], capsys)
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0 and f"error: {field}:" in err
