"""A run cut short (an exception, Ctrl-C) still leaves a consistent trace: one row per instant in every array."""

from __future__ import annotations

import numpy as np
import pytest

import ompl_checkreset as ocr
from ompl_checkreset.policies import PolicyStats
from ompl_checkreset.simulation import Simulation


class _Creep:
    name = "creep"

    def __init__(self, scenario):
        self.stats = PolicyStats()
        self.goal = np.asarray(scenario.goal, dtype=float)
        self.last_seen = np.zeros(scenario.obstacle_count)

    def begin(self, t, robot, sensor):
        pass

    def act(self, t, robot, sensor):
        d = self.goal - robot
        return robot + 0.5 * d / np.hypot(*d)


@pytest.mark.parametrize("stop_at", [1, 7, 30])
def test_interrupted_during_the_world_step(stop_at, monkeypatch):
    sc = ocr.preset("dense", seed=1, obstacle_count=10)
    sim = Simulation(sc, lambda i, rsc, rng: _Creep(rsc))
    sim.reset()
    world_step = sim.world.step
    calls = {"n": 0}

    def interrupted():
        calls["n"] += 1
        if calls["n"] == stop_at:
            raise KeyboardInterrupt
        return world_step()

    monkeypatch.setattr(sim.world, "step", interrupted)
    with pytest.raises(KeyboardInterrupt):
        while not sim.done:
            sim.step()
    tr = sim.trace(0)
    rows = len(tr.robot)
    assert rows == stop_at  # the instants reached: t = 0 .. stop_at - 1
    assert tr.obstacles.shape[0] == rows and tr.seen_step.shape[0] == rows and len(tr.time) == rows
