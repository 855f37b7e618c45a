"""The benchmark sweep: isolation, resume, Dask, OMPL's log format, the summary."""

from __future__ import annotations

import csv
import math
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import ompl_checkreset as ocr
from ompl_checkreset.bench import COLUMNS, parse_planners, parse_seeds, sweep
from ompl_checkreset.bench.report import mean_ci, ompl_log, summary_markdown, wilson
from ompl_checkreset.bench.table import METRICS, ResultsFile, key_of, make_row
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.planning import PLANNERS

TIMING = {"elapsed_s", "wall_time_s", "planning_time_s"}


def same_but_timing(a: dict, b: dict) -> bool:
    return {k: v for k, v in a.items() if k not in TIMING} == {k: v for k, v in b.items() if k not in TIMING}


def test_columns_are_the_summary_fields():
    summary = ocr.run_episode(ocr.preset("dense", seed=0, max_steps=5)).summary()
    expected = (set(summary) - {"planner", "policy", "seed", "scenario"}) | {"scenario_name"}
    assert set(METRICS) == expected
    row = make_row(("dense", "RRTConnect", "check-and-reset", 0), "ok", summary=summary)
    assert list(row) == list(COLUMNS)
    assert row["scenario_name"] == "dense" and row["checks"] == summary["checks"]


def test_parse_seeds_and_planners():
    assert parse_seeds("0:3") == [0, 1, 2]
    assert parse_seeds("0:2,7") == [0, 1, 7]
    for bad in ("3:1", "x", "", "1,1", "-1"):
        with pytest.raises(ConfigError, match="seeds"):
            parse_seeds(bad)
    assert parse_planners("all") == [n for n, s in PLANNERS.items() if s.kind == "geometric"]
    assert "AORRTC" in parse_planners("all")  # crashing planners too: their rows say so
    with pytest.raises(ConfigError, match="planners.*RRTConnect"):
        parse_planners("RRTConnect,Nope")


def test_segfaulting_planner_costs_only_its_own_rows(tmp_path):
    # AORRTC segfaults on the paper world in ompl 2.0.1 (seeds 0 and 2 do, deterministically).
    rows = sweep(["AORRTC", "RRTConnect"], scenarios=["paper"], seeds=[0, 2], jobs=2, out=tmp_path, timeout_s=60)
    assert [(r["planner"], r["seed"]) for r in rows] == [("AORRTC", 0), ("AORRTC", 2), ("RRTConnect", 0),
                                                         ("RRTConnect", 2)]
    for r in rows[:2]:
        assert r["status"] == "crashed"
        assert "SIGSEGV" in r["error"]
        assert r["checks"] is None
    for r in rows[2:]:
        assert r["status"] == "ok", r["error"]
        assert r["reached_goal"] and r["collisions"] == 0 and r["checks"] > 0
        # The isolated run is the same episode as an in-process run.
        direct = ocr.run_episode(ocr.preset("paper", seed=r["seed"]), "RRTConnect").summary()
        assert r["checks"] == direct["checks"] and r["path_length"] == direct["path_length"]
    on_disk = ResultsFile(tmp_path / "results.csv").read()
    assert sorted(map(key_of, on_disk)) == sorted(map(key_of, rows))
    assert "crashed" in (tmp_path / "summary.md").read_text()


def test_hang_becomes_a_timeout_row_and_the_sweep_goes_on():
    rows = sweep("RRTConnect", scenarios="paper", seeds="0:2", timeout_s=0.01)
    assert [r["status"] for r in rows] == ["timeout", "timeout"]
    assert all("0.01 s" in r["error"] for r in rows)
    # The worker killed on timeout is replaced: a later sweep with room to finish succeeds.
    assert sweep("RRTConnect", scenarios="dense", seeds="0:1")[0]["status"] == "ok"


def test_errors_in_one_episode_are_rows(tmp_path):
    bad = tmp_path / "bad.toml"
    # Valid at load time, fails in the episode: no point of a 20 x 20 world is 30 cells from start and goal.
    bad.write_text('preset = "dense"\nwidth = 20\nheight = 20\ngoal = [19.5, 19.5]\nspawn_clearance = 30.0\n')
    rows = sweep("RRTConnect", scenarios=[str(bad), "dense"], seeds="0:1")
    assert rows[0]["status"] == "error" and "obstacle" in rows[0]["error"]
    assert rows[1]["status"] == "ok"


def test_resume_after_a_torn_write_neither_duplicates_nor_loses(tmp_path):
    args = dict(planners="RRTConnect", scenarios="dense", seeds="0:3", out=tmp_path)
    first = sweep(**args)
    path = tmp_path / "results.csv"
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 4
    # As if killed while writing the third row: keep header, one row and half a line.
    path.write_text(lines[0] + lines[1] + lines[2][: len(lines[2]) // 2])
    again = sweep(**args)
    assert [key_of(r) for r in again] == [key_of(r) for r in first]
    assert again[0] == first[0]  # kept, not rerun (its timings are the same floats)
    for a, b in zip(first[1:], again[1:], strict=True):
        assert same_but_timing(a, b)
    with path.open() as f:
        keys = [tuple(r[:4]) for r in csv.reader(f)][1:]
    assert len(keys) == len(set(keys)) == 3


def test_ctrl_c_keeps_finished_rows_and_the_same_command_resumes(tmp_path):
    out = tmp_path / "sweep"
    # paper episodes take ~0.25 s: 24 of them outlast the interrupt by seconds.
    cmd = [sys.executable, "-m", "ompl_checkreset.cli", "bench", "--scenarios", "paper", "--seeds", "0:24",
           "--out", str(out), "--quiet"]
    # A shell running us in the background may ignore SIGINT, and children inherit that:
    # restore the default so Python installs its KeyboardInterrupt handler, as in a terminal.
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    csv_path = out / "results.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "resume" in err and "Traceback" not in err
    kept = ResultsFile(csv_path).read()
    assert 2 <= len(kept) < 24
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = ResultsFile(csv_path).read()
    assert sorted(r["seed"] for r in rows) == list(range(24))
    assert rows[: len(kept)] == kept
    assert all(r["status"] == "ok" for r in rows)


def test_dask_gives_the_rows_of_the_local_pool():
    distributed = pytest.importorskip("dask.distributed")
    args = dict(planners="RRTConnect,RRT", scenarios="dense", seeds="0:2")
    local = sweep(**args, jobs=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        remote = sweep(**args, dask=cluster.scheduler_address)
    assert [key_of(r) for r in remote] == [key_of(r) for r in local]
    for a, b in zip(local, remote, strict=True):
        assert a["status"] == b["status"] == "ok"
        assert same_but_timing(a, b)


def test_bad_dask_address_is_a_config_error():
    with pytest.raises(ConfigError, match="dask"):
        sweep("RRTConnect", scenarios="dense", seeds="0:1", dask="tcp://127.0.0.1:9")


def test_ompl_log_converts_to_a_planner_arena_database(tmp_path):
    rows = sweep(["RRTConnect", "RRT"], scenarios=["dense"], seeds="0:3", out=tmp_path, jobs=2)
    rows.append(make_row(("dense", "AORRTC", "check-and-reset", 0), "crashed", error="worker killed by SIGSEGV",
                         elapsed_s=0.1))
    log = tmp_path / "dense.log"
    log.write_text(ompl_log("dense", rows, timeout_s=60))
    db = tmp_path / "bench.db"
    tool = Path(sys.executable).with_name("ompl_benchmark_statistics")
    res = subprocess.run([str(tool), "-d", str(db), str(log)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    con = sqlite3.connect(db)
    (n,) = con.execute("SELECT COUNT(*) FROM runs").fetchone()
    assert n == len(rows)
    got = dict(((name, seed), (checks, solved, length, status)) for name, seed, checks, solved, length, status in
               con.execute("SELECT p.name, r.seed, r.checks, r.solved, r.solution_length, r.status FROM runs r "
                           "JOIN plannerConfigs p ON p.id = r.plannerid"))
    statuses = dict(con.execute("SELECT value, description FROM enums WHERE name = 'status'").fetchall())
    for r in rows:
        checks, solved, length, status = got[(r["planner"], r["seed"])]
        assert statuses[status] == r["status"]
        if r["status"] == "ok":
            assert checks == r["checks"] and solved == int(r["reached_goal"])
            assert length == pytest.approx(r["path_length"], rel=1e-12)
        else:
            assert checks is None and solved == 0
    (exp,) = con.execute("SELECT name FROM experiments").fetchone()
    assert exp == "dense"
    # The sweep wrote its own log too, one per scenario.
    assert (tmp_path / "ompl" / "dense.log").exists()


def test_sweep_outputs_parquet_summary_and_plots(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    rows = sweep("RRTConnect", policies="check-and-reset,distance-propagation", scenarios="dense",
                 seeds="0:2", out=tmp_path)
    # A policy without OMPL runs once per seed, not once per planner.
    assert [(r["policy"], r["planner"]) for r in rows] == [("check-and-reset", "RRTConnect")] * 2 + [
        ("distance-propagation", "none")] * 2
    table = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert table == rows
    md = (tmp_path / "summary.md").read_text()
    assert md.count("| dense |") == 2
    for name in ("checks", "path_length", "planning_time_s", "success_rate"):
        png = tmp_path / "plots" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mean_ci_and_wilson_against_known_values():
    m, half = mean_ci([1.0, 2.0, 3.0, 4.0])
    assert m == 2.5
    # t(0.975, 3) = 3.182446; sd = 1.290994
    assert half == pytest.approx(3.182446 * 1.290994 / 2, rel=1e-5)
    assert math.isnan(mean_ci([5.0])[1])
    p, lo, hi = wilson(0, 10)
    assert p == 0 and lo == 0 and hi == pytest.approx(0.2775, abs=1e-4)
    p, lo, hi = wilson(10, 10)
    assert p == 1 and hi == 1 and lo == pytest.approx(0.7225, abs=1e-4)
    rng = np.random.default_rng(0)
    # Coverage: the 95 % interval holds the true mean in about 95 % of samples.
    hits = 0
    for _ in range(2000):
        x = rng.normal(3.0, 2.0, size=8)
        m, h = mean_ci(x)
        hits += abs(m - 3.0) <= h
    assert 0.93 < hits / 2000 < 0.97


def test_summary_counts_failures_as_failures():
    ok = make_row(("s", "A", "p", 0), "ok", summary={"reached_goal": True, "collisions": 0, "checks": 3,
                                                      "path_length": 10.0, "planning_time_s": 0.1,
                                                      "wall_time_s": 0.2})
    crash = make_row(("s", "A", "p", 1), "crashed", error="boom")
    md = summary_markdown([ok, crash])
    line = next(ln for ln in md.splitlines() if ln.startswith("| s |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[3] == "2" and cells[4] == "1" and cells[5] == "1"
    assert cells[8].startswith("50%")
    assert "boom" in md


@pytest.mark.parametrize("argv, field", [
    (["--planners", "Nope"], "planners"),
    (["--planners", ""], "planners"),
    (["--policies", "nope"], "policies"),
    (["--scenarios", "nope"], "scenarios"),
    (["--seeds", "9:2"], "seeds"),
    (["--jobs", "0"], "jobs"),
    (["--timeout", "-1"], "timeout"),
])
def test_bench_bad_input_is_one_line(argv, field, tmp_path):
    res = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "bench", "--out", str(tmp_path), *argv],
                         capture_output=True, text=True, timeout=60, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in res.stderr


def test_sweep_takes_scenario_objects():
    sc = ocr.preset("dense", name="tiny-dense", width=40, height=40, goal=(39.5, 39.5), obstacle_count=10)
    rows = sweep("RRTConnect", scenarios=[sc], seeds="0:2")
    assert [(r["scenario"], r["status"]) for r in rows] == [("tiny-dense", "ok")] * 2
    direct = ocr.run_episode(sc.replace(seed=1), "RRTConnect").summary()
    assert rows[1]["checks"] == direct["checks"] and rows[1]["path_length"] == direct["path_length"]
    with pytest.raises(ConfigError, match="two scenarios"):
        sweep("RRTConnect", scenarios=[sc, sc], seeds="0:1")


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


# A supervisor that starts one worker, hands it a long job, says the worker's pid and waits.
SUPERVISOR = """
import json, sys, time
from dataclasses import asdict
from ompl_checkreset.bench.runner import resolve_scenario
from ompl_checkreset.bench.worker import Job, Worker
sc = resolve_scenario(sys.argv[1])
job = Job("slow", "RRTConnect", "check-and-reset", 0, {k: v for k, v in sc.to_dict().items() if v is not None})
w = Worker()
w._start()
w._proc.stdin.write((json.dumps(asdict(job)) + "\\n").encode())
print(w._proc.pid, flush=True)
time.sleep(600)
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from Linux /proc")
def test_a_worker_exits_when_its_supervisor_is_killed(tmp_path):
    # SIGKILL gives the supervisor no chance to close its worker: the worker must notice on its own,
    # mid-episode (a robot this slow needs over ten thousand steps, far longer than the wait below).
    slow = tmp_path / "slow.toml"
    slow.write_text('preset = "paper"\nrobot_speed = 0.02\nmax_steps = 200000\n')
    proc = subprocess.Popen([sys.executable, "-c", SUPERVISOR, str(slow)], stdout=subprocess.PIPE, text=True)
    worker = int(proc.stdout.readline())
    time.sleep(1.0)
    assert _alive(worker), "the worker should be busy with its episode"
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.monotonic() + 5  # the worker polls every ORPHAN_POLL_S
    while time.monotonic() < deadline and _alive(worker):
        time.sleep(0.1)
    alive = _alive(worker)
    if alive:
        os.kill(worker, signal.SIGKILL)
    assert not alive, "a worker outlived its killed supervisor"


def test_a_worker_stopped_from_outside_interrupts_the_sweep_and_leaves_no_row(tmp_path, monkeypatch):
    from ompl_checkreset.bench import worker as worker_mod
    from ompl_checkreset.bench.runner import resolve_scenario
    from ompl_checkreset.bench.worker import Job, Worker, WorkerInterrupted

    plain = {k: v for k, v in resolve_scenario("maze").to_dict().items() if v is not None}
    job = Job("maze", "RRTConnect", "check-and-reset", 0, plain)
    w = Worker()
    w._start()
    threading.Timer(1.0, os.kill, args=(w._proc.pid, signal.SIGTERM)).start()
    with pytest.raises(WorkerInterrupted, match="SIGTERM"):
        w.run(job, timeout_s=120)
    w.close()
    assert signal.SIGKILL not in worker_mod.OUTSIDE_SIGNALS  # the OOM killer's signal stays a crash
    # Inside a sweep the interruption ends the sweep as Ctrl-C does, and the job has no row to skip.
    out = tmp_path / "sweep"
    real_run = Worker.run

    def stopped(self, job, timeout_s):
        if job.seed == 1:
            raise WorkerInterrupted("worker killed by SIGTERM")
        return real_run(self, job, timeout_s)

    monkeypatch.setattr(Worker, "run", stopped)
    with pytest.raises(KeyboardInterrupt):
        sweep("RRTConnect", scenarios="dense", seeds="0:2", out=out)
    monkeypatch.undo()
    assert [r["seed"] for r in ResultsFile(out / "results.csv").read()] == [0]
    rows = sweep("RRTConnect", scenarios="dense", seeds="0:2", out=out)
    assert [(r["seed"], r["status"]) for r in rows] == [(0, "ok"), (1, "ok")]


def test_a_huge_seed_range_from_python_is_refused_before_it_is_spelled_out():
    from ompl_checkreset.limits import MAX_SEEDS

    taken = []

    def endless():
        i = 0
        while True:
            if len(taken) > MAX_SEEDS + 1:
                raise AssertionError("the sweep kept taking seeds past the limit")
            taken.append(i)
            yield i
            i += 1

    with pytest.raises(ConfigError, match="seeds.*at most"):
        sweep("RRTConnect", scenarios="dense", seeds=endless())
    assert len(taken) == MAX_SEEDS + 1
    with pytest.raises(ConfigError, match="seeds.*at most"):
        sweep("RRTConnect", scenarios="dense", seeds=range(10**12))
    with pytest.raises(ConfigError, match="seeds"):
        sweep("RRTConnect", scenarios="dense", seeds=iter([]))
