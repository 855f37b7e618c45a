"""Smoke tests of the scripts in examples/: each main() runs, writes its file and prints checkable numbers."""

from __future__ import annotations

import importlib.util
import re
import statistics
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from rerun.chunk import RrdReader

import ompl_checkreset as ocr

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def load(name: str) -> ModuleType:
    """Import ``examples/<name>.py`` by path (examples/ is not a package)."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rrd_rows(path: Path) -> dict[str, int]:
    """Non-static rows per entity of a recording."""
    out: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream():
        if not chunk.is_static:
            out[chunk.entity_path] = out.get(chunk.entity_path, 0) + chunk.num_rows
    return out


def number(pattern: str, text: str) -> float:
    m = re.search(pattern, text)
    assert m, f"{pattern!r} not in output:\n{text}"
    return float(m.group(1))


def test_quickstart_prints_the_episode_and_records_it(tmp_path, capsys):
    out = tmp_path / "q.rrd"
    assert load("quickstart").main(["--seed", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    direct = ocr.run_episode(ocr.preset("paper", seed=1))
    assert number(r"after (\d+) steps", text) == direct.steps
    assert number(r"checks\s+(\d+)", text) == direct.checks
    assert number(r"path length\s+([\d.]+)", text) == pytest.approx(direct.path_length, abs=0.05)
    assert "reached" in text and direct.reached_goal
    rows = rrd_rows(out)
    assert rows["/world/robot"] == direct.steps + 1
    assert rows["/events/checks"] == direct.checks


def test_compare_planners_table_matches_direct_runs_and_writes_a_png(tmp_path, capsys):
    out = tmp_path / "c.png"
    argv = ["--planners", "RRTConnect,RRT", "--count", "2", "--seed", "0", "--jobs", "2", "--out", str(out)]
    assert load("compare_planners").main(argv) == 0
    text = capsys.readouterr().out
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    for planner in ("RRTConnect", "RRT"):
        runs = [ocr.run_episode(ocr.preset("dense", seed=s), planner=planner) for s in (0, 1)]
        wins = sum(r.reached_goal and r.collisions == 0 for r in runs)
        line = re.search(rf"^{planner}\s+(\d+)/2\s+([\d.]+)\s+([\d.]+)", text, re.MULTILINE)
        assert line, text
        assert int(line.group(1)) == wins
        assert float(line.group(2)) == pytest.approx(statistics.fmean(r.checks for r in runs), abs=0.05)
        assert float(line.group(3)) == pytest.approx(statistics.fmean(r.path_length for r in runs), abs=0.05)


def test_custom_validity_conflict_is_on_a_footprint_boundary_and_reproducible(capsys):
    example = load("custom_validity")
    assert example.main(["--seed", "3"]) == 0
    text = capsys.readouterr().out
    m = re.search(r"first conflict: t = ([\d.]+) at \(([\d.]+), ([\d.]+)\), obstacle (\d+)", text)
    assert m, text
    t, x, y, i = float(m.group(1)), float(m.group(2)), float(m.group(3)), int(m.group(4))
    belief = example.OBSTACLES
    # Where the robot is at the printed time, on a footprint's boundary inflated to that time...
    dist = float(np.hypot(x - belief.centers[i, 0], y - belief.centers[i, 1]))
    assert dist == pytest.approx(belief.radii(t)[i], abs=1e-5)
    # ...and clear of every footprint until then (sampled along the timed path, independently of first_conflict).
    path, times, conflict = example.run(3, 5.0)
    assert conflict is not None and conflict.time == pytest.approx(t, abs=1e-6)
    ts = np.linspace(times[0], t - 1e-3, 2000)
    pts = np.column_stack([np.interp(ts, times, path[:, 0]), np.interp(ts, times, path[:, 1])])
    assert belief.clearance(pts, ts).min() > 0
    # The plan avoids the footprints as they were when it was made.
    assert belief.clearance(path, 5.0).min() > 0


def test_maze_with_movers_reaches_the_goal_and_records_the_maze(tmp_path, capsys):
    out = tmp_path / "m.rrd"
    example = load("maze_with_movers")
    assert example.main(["--seed", "0", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "reached after" in text and re.search(r"(?<!\d)0 collisions", text)
    steps = int(number(r"after (\d+) steps", text))
    assert rrd_rows(out)["/world/robot"] == steps + 1
    static = {c.entity_path for c in RrdReader(str(out)).stream() if c.is_static}
    assert "/world/map" in static
    assert number(r"(\d+) blocked cells", text) == example.maze_scenario(0).blocked.sum() > 0
