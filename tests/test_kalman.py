"""The Kalman early warning (issue 6, item 4): the filter, and that it only ever adds checks."""

from __future__ import annotations

import numpy as np
import pytest
from independent_audit import audit_trace

import ompl_checkreset as ocr
from ompl_checkreset.kalman import ConstantVelocityKF
from ompl_checkreset.recording import _footprints_at
from validity.footprints import segment_hit_times


def test_the_filter_recovers_a_constant_velocity_from_sparse_checks():
    rng = np.random.default_rng(0)
    v = rng.uniform(-0.5, 0.5, (20, 2))
    p0 = rng.uniform(0, 100, (20, 2))
    kf = ConstantVelocityKF(20, measurement_std=0.01)
    for t in (0.0, 7.0, 19.0, 30.0):
        kf.update(np.arange(20), p0 + v * t, t)
    assert np.allclose(kf.velocity(), v, atol=0.02)
    assert np.allclose(kf.predict(50.0), p0 + v * 50.0, atol=0.5)
    assert kf.predict(np.array([40.0, 50.0])).shape == (2, 20, 2)


def test_unseen_obstacles_keep_their_first_sighting():
    kf = ConstantVelocityKF(3)
    kf.update([1], [[5.0, 6.0]], 2.0)
    assert kf.seen.tolist() == [False, True, False]
    assert np.allclose(kf.predict(10.0)[1], [5.0, 6.0])  # velocity unknown: zero mean


@pytest.mark.parametrize("motion", ["bounce", "random-walk"])
@pytest.mark.parametrize("seed", range(3))
def test_the_early_warning_adds_checks_and_every_step_stays_outside_the_footprints(motion, seed):
    sc = ocr.preset("dense", seed=seed, obstacle_motion=motion)
    r = ocr.run_episode(sc, policy_config=ocr.CheckResetConfig(kalman=True, warning_distance=4.0))
    assert r.reached_goal and r.collisions == 0
    assert audit_trace(r.trace).clean
    assert 0 <= r.early_checks <= r.checks
    # The footprint rule still holds on every step that followed a plan: no footprint (as the robot
    # knew it when deciding the step) covers the step's segment.
    tr = r.trace
    bad = 0
    for k in range(tr.steps):
        fp = _footprints_at(tr, k)
        hit, _ = segment_hit_times(tr.robot[k], tr.robot[k + 1], k * tr.dt, (k + 1) * tr.dt, fp)
        bad += bool(np.isfinite(hit).any())
    assert bad <= r.unsafe_steps


def test_early_warnings_happen_and_are_counted_in_checks():
    warned = [ocr.run_episode(ocr.preset("default", seed=s),
                              policy_config=ocr.CheckResetConfig(kalman=True)) for s in range(3)]
    assert sum(r.early_checks for r in warned) > 0


def test_warning_knobs_are_validated():
    with pytest.raises(ocr.ConfigError, match="warning_horizon"):
        ocr.CheckResetConfig(kalman=True, warning_horizon=-1)
