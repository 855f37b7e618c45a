"""Obstacles with their own radius and speed bound (issue 6, item 2)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.world import World


def test_ranges_are_drawn_per_obstacle_and_lists_taken_as_given():
    sc = ocr.preset("dense", obstacle_radius_range=(0.3, 2.0), obstacle_speed_range=(0.1, 0.6))
    world = World(sc, np.random.default_rng(0))
    assert np.all((world.radii >= 0.3) & (world.radii <= 2.0)) and np.ptp(world.radii) > 0.5
    assert np.all((world.speeds >= 0.1) & (world.speeds <= 0.6)) and np.ptp(world.speeds) > 0.2
    listed = ocr.preset("dense", obstacle_count=3, obstacle_radii=[0.5, 1.0, 1.5], obstacle_speeds=[0.1, 0.2, 0.3])
    w = World(listed, np.random.default_rng(0))
    assert w.radii.tolist() == [0.5, 1.0, 1.5] and w.speeds.tolist() == [0.1, 0.2, 0.3]
    assert listed.max_obstacle_radius == 1.5 and listed.max_obstacle_speed == 0.3


def test_without_ranges_the_world_stream_is_unchanged():
    a = ocr.run_episode(ocr.preset("dense", seed=3))
    b = ocr.run_episode(ocr.preset("dense", seed=3, obstacle_radii=None))
    assert a.trace.equals(b.trace)


@pytest.mark.parametrize("seed", range(6))
def test_sized_obstacles_with_own_speeds_never_collide(seed):
    sc = ocr.preset("dense", seed=seed, obstacle_count=40, obstacle_radius_range=(0.3, 2.5),
                    obstacle_speed_range=(0.1, 0.7))
    r = ocr.run_episode(sc)
    assert r.reached_goal and r.collisions == 0
    rep = audit_trace(r.trace)
    assert rep.clean, rep.describe()
    # Each obstacle kept to its own bound, and the trace holds the per-obstacle values.
    steps = np.hypot(*np.diff(r.trace.obstacles, axis=0).transpose(2, 0, 1))
    assert np.all(steps <= r.trace.obstacle_speed[None, :] * sc.dt + 1e-9)
    assert np.ptp(r.trace.obstacle_radius) > 0


@pytest.mark.parametrize("changes, field", [
    ({"obstacle_radius_range": (2.0, 1.0)}, "obstacle_radius_range"),
    ({"obstacle_speed_range": (-0.1, 0.5)}, "obstacle_speed_range"),
    ({"obstacle_count": 3, "obstacle_radii": [1.0, 2.0]}, "obstacle_radii"),
    ({"obstacle_count": 2, "obstacle_speeds": [0.1, "x"]}, "obstacle_speeds"),
])
def test_bad_sizes_name_their_field(changes, field):
    with pytest.raises(ocr.ConfigError, match=field):
        ocr.preset("dense", **changes)


def test_cli_ranges():
    res = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "run", "--preset", "dense", "--json",
                          "--obstacle-radius-range", "0.5", "1.5", "--obstacle-speed-range", "0.2", "0.4"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    bad = subprocess.run([sys.executable, "-m", "ompl_checkreset.cli", "run", "--obstacle-speed-range", "0.5", "0.1"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "obstacle_speed_range" in bad.stderr and "Traceback" not in bad.stderr
