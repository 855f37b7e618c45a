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
    assert r[("/world/plan", False)] == len(tr.plan_steps)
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
        if c.entity_path.endswith("/world/obstacles") and not c.is_static:  # (static: the draw order)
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


# --- What the world view shows: every drawn entity under a 2D view's origin ---------------------------

DRAWN = ("Points2D:", "LineStrips2D:", "Ellipses2D:", "Boxes2D:", "SegmentationImage:")


def view_origins(path: Path) -> dict[str, list[str]]:
    """The embedded blueprint's views: class (``2D``, ``TimeSeries``, ``TextLog``) -> their origins."""
    reader = RrdReader(str(path))
    (blueprint,) = reader.blueprints()
    out: dict[str, list[str]] = {}
    for c in reader.stream(store=blueprint):
        batch = c.to_record_batch()
        if "ViewBlueprint:space_origin" in batch.schema.names:
            (cls,) = batch.column("ViewBlueprint:class_identifier").to_pylist()[-1]
            (origin,) = batch.column("ViewBlueprint:space_origin").to_pylist()[-1]
            out.setdefault(cls, []).append("/" + origin.strip("/"))
    return out


def drawn_entities(path: Path) -> set[str]:
    """Entities holding a 2D archetype (what a 2D view draws)."""
    return {c.entity_path for c in RrdReader(str(path)).stream()
            if any(n.startswith(DRAWN) for n in c.to_record_batch().schema.names)}


def under(entity: str, origin: str) -> bool:
    return origin == "/" or entity == origin or entity.startswith(origin.rstrip("/") + "/")


def assert_world_view_shows(path: Path, expected: set[str]) -> None:
    origins = view_origins(path)["2D"]
    drawn = drawn_entities(path)
    outside = sorted(e for e in drawn if not any(under(e, o) for o in origins))
    assert not outside, f"drawn outside every 2D view's origin {origins}: {outside}"
    assert expected <= drawn, f"missing: {sorted(expected - drawn)}"


PER_ROBOT = ("robot", "goal", "travelled", "checks", "plan")


def test_single_robot_world_view_shows_the_plan_and_everything_else(recorded):
    path, _ = recorded
    assert view_origins(path)["2D"] == ["/world"]
    assert_world_view_shows(path, {f"/world/{e}" for e in (*PER_ROBOT, "map", "obstacles", "footprints")})


def test_compare_world_views_show_each_planner_s_plan(tmp_path):
    out = tmp_path / "cmp.rrd"
    done = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "compare", "--planners", "RRTConnect,RRT",
                           "--preset", "dense", "--seed", "1", "--max-steps", "40", "--rrd", str(out), "--json"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert sorted(view_origins(out)["2D"]) == ["/RRT/world", "/RRTConnect/world"]
    assert_world_view_shows(out, {f"/{p}/world/{e}" for p in ("RRTConnect", "RRT")
                                  for e in (*PER_ROBOT, "map", "obstacles", "footprints")})


@pytest.mark.parametrize("share", [True, False])
def test_fleet_world_view_shows_every_robot_s_plan(tmp_path, share):
    out = tmp_path / "fleet.rrd"
    args = ["run", "--preset", "paper", "--robots", "3", "--seed", "2", "--max-steps", "40", "--rrd", str(out)]
    done = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", *args, *([] if share else ["--no-share"])],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert view_origins(out)["2D"] == ["/world"]
    footprints = {"/world/footprints"} if share else {f"/world/robots/{i}/footprints" for i in range(3)}
    # (Within 40 steps only robot 0 is sure to have checked.)
    assert_world_view_shows(out, {f"/world/robots/{i}/{e}" for i in range(3) for e in PER_ROBOT if e != "checks"}
                            | {"/world/robots/0/checks", "/world/map", "/world/obstacles"} | footprints)


def test_checks_are_info_events_not_warnings(recorded):
    path, result = recorded
    levels = []
    for c in RrdReader(str(path)).stream():
        if c.entity_path == "/events/checks":
            levels += c.to_record_batch().column("TextLog:level").to_pylist()
    assert len(levels) == result.checks > 0
    assert {x for (x,) in levels} == {"INFO"}


def test_metrics_are_named_and_coloured_once(recorded):
    path, _ = recorded
    styled = {c.entity_path for c in RrdReader(str(path)).stream()
              if c.is_static and "SeriesLines:names" in c.to_record_batch().schema.names}
    assert styled == {f"/metrics/{m}" for m in ("clearance", "checks", "footprints_on_plan", "planning_time_ms")}


def test_markers_keep_a_legible_size_on_a_large_map(recorded):
    # On 500 x 500 cells a robot of radius 1 cell is under 2 points at true size: drawn at a minimum in UI
    # points (a negative radius) instead; footprints keep their true size.
    path, _ = recorded
    radii = {}
    for c in RrdReader(str(path)).stream():
        batch = c.to_record_batch()
        if c.entity_path in ("/world/robot", "/world/obstacles") and "Points2D:radii" in batch.schema.names:
            radii.setdefault(c.entity_path, []).extend(x for row in batch.column("Points2D:radii").to_pylist()
                                                       for x in row)
    assert radii["/world/robot"] and all(r < 0 for r in radii["/world/robot"])
    assert radii["/world/obstacles"] and all(r < 0 for r in radii["/world/obstacles"])
