"""Recordings read back without a viewer (rerun.chunk.RrdReader) and verified by `rerun rrd verify`."""

from __future__ import annotations

import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

import ompl_checkreset as ocr
from ompl_checkreset.policies.check_and_reset import CheckAndReset
from ompl_checkreset.recording import episode_blueprint, open_recording, record_trace

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def rows(path: Path) -> Counter:
    """Rows per (entity, static) over the whole file."""
    out: Counter = Counter()
    for c in RrdReader(str(path)).stream():
        out[(c.entity_path, c.is_static)] += c.num_rows
    return out


def record_episode(path: Path, scenario, **kw):
    rec = open_recording(path, f"test-{scenario.seed}", episode_blueprint())
    with rec:
        return ocr.run_episode(scenario, recording=rec, **kw)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "paper.rrd"
    result = record_episode(path, ocr.preset("paper", seed=4))
    return path, result


def test_recording_matches_the_trace(recorded):
    path, result = recorded
    tr = result.trace
    r = rows(path)
    assert r[("/world/robot", False)] == tr.steps + 1
    assert r[("/world/obstacles", False)] == tr.steps + 1
    assert r[("/world/footprints", False)] == tr.steps + 1
    assert r[("/world/travelled", False)] == tr.steps
    assert r[("/events/checks", False)] == len(tr.checks) == result.checks > 0
    assert r[("/world/checks", False)] == len(tr.checks)
    assert r[("/plan/current", False)] == len(tr.plan_steps)
    assert r[("/metrics/planning_time_ms", False)] == len(result.planning_times_s)
    # The map is static, logged once, and never on a timeline.
    assert r[("/world/map", True)] == 1
    assert r[("/world/map", False)] == 0


def test_check_events_are_at_the_trace_check_steps(recorded):
    path, result = recorded
    steps = []
    for c in RrdReader(str(path)).stream():
        if c.entity_path == "/events/checks":
            steps += c.to_record_batch().column("step").to_pylist()
    assert sorted(steps) == sorted(result.trace.checks.tolist())


def test_blueprint_is_embedded_and_file_verifies(recorded):
    path, _ = recorded
    reader = RrdReader(str(path))
    assert [b.application_id for b in reader.blueprints()] == ["ompl-checkreset"]
    assert [r.recording_id for r in reader.recordings()] == ["test-4"]
    done = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_replay_gives_the_same_content_as_the_live_recording(recorded, tmp_path):
    path, result = recorded
    trace_file = tmp_path / "t.npz"
    result.trace.save(trace_file)
    out = tmp_path / "replay.rrd"
    done = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "replay", str(trace_file), "--rrd", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    live, replay = rows(path), rows(out)
    # Planning times are wall-clock: only the live run has them.
    del live[("/metrics/planning_time_ms", False)]
    assert replay == live


def test_same_trace_gives_identical_files(recorded, tmp_path):
    _, result = recorded
    files = []
    for i in range(2):
        p = tmp_path / f"r{i}.rrd"
        rec = open_recording(p, "same", episode_blueprint())
        with rec:
            record_trace(result.trace, rec)
        files.append(p)
    done = subprocess.run([RERUN, "rrd", "compare", str(files[0]), str(files[1])], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Error" not in done.stdout + done.stderr


def test_an_exception_mid_episode_leaves_a_readable_recording(tmp_path, monkeypatch):
    boom_at = 57
    original = CheckAndReset.act

    def act(self, t, robot, sensor):
        if t >= boom_at:
            raise RuntimeError("injected failure")
        return original(self, t, robot, sensor)

    monkeypatch.setattr(CheckAndReset, "act", act)
    path = tmp_path / "broken.rrd"
    with pytest.raises(RuntimeError, match="injected"):
        record_episode(path, ocr.preset("paper", seed=1))
    r = rows(path)
    assert r[("/world/robot", False)] == boom_at + 1  # steps 0..56 done, positions 0..57
    assert r[("/world/map", True)] == 1
    done = subprocess.run([RERUN, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_compare_puts_each_planner_under_its_own_root(tmp_path):
    out = tmp_path / "cmp.rrd"
    done = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "compare", "--planners", "RRTConnect,RRT",
                           "--preset", "dense", "--seed", "2", "--rrd", str(out), "--json"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    r = rows(out)
    a, b = r[("/RRTConnect/world/robot", False)], r[("/RRT/world/robot", False)]
    assert a > 1 and b > 1
    # Same scenario and seed: the same obstacle motion for both, step for step.
    obstacles = {}
    for c in RrdReader(str(out)).stream():
        if c.entity_path.endswith("/world/obstacles"):
            batch = c.to_record_batch()
            obstacles.setdefault(c.entity_path, []).append(batch)
    assert set(obstacles) == {"/RRTConnect/world/obstacles", "/RRT/world/obstacles"}
    n = min(a, b)
    first = [x for bt in obstacles["/RRTConnect/world/obstacles"] for x in bt.column("Points2D:positions").to_pylist()]
    second = [x for bt in obstacles["/RRT/world/obstacles"] for x in bt.column("Points2D:positions").to_pylist()]
    assert first[: n - 1] == second[: n - 1]


def test_rrd_to_an_unwritable_folder_is_a_one_line_error(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "run", "--preset", "dense",
                           "--rrd", str(tmp_path / "no" / "such" / "x.rrd")], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "rrd" in done.stderr
    assert "Traceback" not in done.stderr


def test_write_rrd_one_call(tmp_path):
    import ompl_checkreset as ocr

    result = ocr.run_episode(ocr.preset("dense", seed=4, max_steps=30))
    path = ocr.write_rrd(result, tmp_path / "one.rrd")
    assert path.stat().st_size > 1000
    again = ocr.write_rrd(result.trace, tmp_path / "two.rrd")
    assert again.stat().st_size > 1000
    with pytest.raises(TypeError, match="EpisodeResult or a Trace"):
        ocr.write_rrd(42, tmp_path / "bad.rrd")
