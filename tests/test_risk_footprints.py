"""`footprint = risk` in scenarios, the loop, traces and recordings (issue 6, item 3: wiring)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import ompl_checkreset as ocr
from validity.footprints import Footprints, first_conflict
from validity.risk import random_walk_radius


def test_risk_needs_the_random_walk_and_a_probability():
    with pytest.raises(ocr.ConfigError, match="footprint.*random-walk"):
        ocr.preset("default", footprint="risk", obstacle_motion="bounce")
    for bad in (0.0, 1.0, -1e-3, float("nan")):
        with pytest.raises(ocr.ConfigError, match="risk_eps"):
            ocr.preset("default", footprint="risk", risk_eps=bad)
    sc = ocr.preset("default", footprint="risk", risk_eps=1e-2)
    assert sc.footprint_shape == "disc"


@pytest.mark.parametrize("argv, field", [
    (["--footprint", "risk", "--risk-eps", "0"], "risk_eps"),
    (["--footprint", "risk", "--motion", "bounce"], "footprint"),
])
def test_cli_rejects_bad_risk_input_in_one_line(argv, field):
    res = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "run", *argv], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ompl-checkreset: error: {field}:")


@pytest.mark.parametrize("eps", [1e-2, 1e-4])
def test_an_open_ended_hold_is_hit_no_later_than_the_risk_radius_reaches_it(eps):
    # The loop scans a plan's end as a hold lasting forever; the risk model must still find its hit.
    fp = Footprints(centers=[[0.0, 0.0]], seen_at=[0.0], speeds=0.5, base_radius=1.0, shape="disc",
                    risk_eps=eps, dt=1.0)
    point = np.array([30.0, 0.0])
    c = first_conflict(np.array([point, point]), np.array([0.0, np.inf]), fp)
    assert c is not None and np.isfinite(c.time)
    # Brute force: the first whole step at which the radius covers the point.
    n = np.arange(0, 20000)
    covered = 1.0 + np.minimum(0.5 * n, 0.5 * random_walk_radius(n, 1.0, eps)) >= 30.0
    first = int(np.argmax(covered))
    assert covered.any() and c.time <= first + 1e-9
    assert c.time >= 30.0 / 0.5 - 2 - 1e-9  # never earlier than the worst case allows (58 steps)


def test_risk_episodes_check_less_and_record_their_model(tmp_path):
    worst, risk = [], []
    for seed in range(4):
        worst.append(ocr.run_episode(ocr.preset("default", seed=seed)))
        risk.append(ocr.run_episode(ocr.preset("default", seed=seed, footprint="risk", risk_eps=1e-3)))
    assert all(r.reached_goal for r in worst + risk)
    assert sum(r.checks for r in risk) < 0.8 * sum(r.checks for r in worst)
    trace = risk[0].trace
    assert trace.footprint == "risk" and trace.risk_eps == 1e-3
    trace.save(tmp_path / "t.npz")
    back = ocr.Trace.load(tmp_path / "t.npz")
    assert back.risk_eps == 1e-3 and back.equals(trace)
    assert np.isnan(worst[0].trace.risk_eps)


def test_a_trace_written_before_risk_eps_existed_still_loads(tmp_path):
    trace = ocr.run_episode(ocr.preset("dense", seed=1, max_steps=20)).trace
    trace.save(tmp_path / "t.npz")
    with np.load(tmp_path / "t.npz") as z:
        old = {k: z[k] for k in z.files if k != "risk_eps"}
    np.savez(tmp_path / "old.npz", **old)
    back = ocr.Trace.load(tmp_path / "old.npz")
    assert np.isnan(back.risk_eps) and np.array_equal(back.robot, trace.robot)


def test_risk_trace_records(tmp_path):
    from ompl_checkreset.recording import open_recording, record_trace

    trace = ocr.run_episode(ocr.preset("dense", seed=2, footprint="risk", risk_eps=1e-2, max_steps=40)).trace
    path = tmp_path / "r.rrd"
    with open_recording(str(path), "risk") as rec:
        record_trace(trace, rec)
    assert path.stat().st_size > 1000
