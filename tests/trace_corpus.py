"""A corpus of episodes whose traces must not change through a refactor (issue 20).

Each entry runs one episode (or fleet) and reduces everything the run
produced that a user can see (every trace array, the counters) to one
SHA-256. ``tests/data/trace_hashes.json`` holds the expected hashes;
``test_trace_corpus.py`` compares. A change that must alter a trace updates
the file in its own commit, saying why::

    .venv/bin/python tests/trace_corpus.py --write      # re-record every hash
    .venv/bin/python tests/trace_corpus.py              # print what differs

Episodes are capped in steps so that the corpus runs in about a minute: the
decisions of the first few hundred steps exercise every branch the corpus
names (checks, replans, fallbacks, give-way, shared checks).
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

HASH_FILE = Path(__file__).resolve().parent / "data" / "trace_hashes.json"

# Counters that are part of the behaviour (wall and planning times are not).
_COUNTERS = ("outcome", "collisions", "checks", "replans", "failed_plans", "fallback_steps", "unsafe_steps",
             "early_checks", "detours", "waits", "slowdowns", "steps")


def _digest_array(h, a) -> None:
    a = np.asarray(a)
    if a.dtype.kind == "f":
        # Rounded: a refactor may reorder float operations; a decision changing is what matters.
        a = np.round(a, 9) + 0.0  # + 0.0: -0.0 and 0.0 hash alike
    h.update(str(a.dtype).encode() + str(a.shape).encode())
    h.update(np.ascontiguousarray(a).tobytes())


def episode_digest(result) -> str:
    """One SHA-256 over an ``EpisodeResult``'s trace arrays and behaviour counters."""
    from dataclasses import fields

    h = hashlib.sha256()
    tr = result.trace
    for f in fields(tr):
        v = getattr(tr, f.name)
        if v is None:  # an optional array this trace has not (robot_heading of a disc robot)
            continue
        if isinstance(v, str | int | float):
            h.update(f"{f.name}={v!r};".encode())
        else:
            h.update(f.name.encode())
            _digest_array(h, v)
    for name in _COUNTERS:
        v = getattr(result, name)
        h.update(f"{name}={getattr(v, 'value', v)!r};".encode())
    return h.hexdigest()


def fleet_digest(result) -> str:
    h = hashlib.sha256()
    for r in result.robots:
        h.update(episode_digest(r).encode())
    h.update(f"rc={result.robot_collisions};steps={result.steps};".encode())
    return h.hexdigest()


def _episode(preset: str, policy: str = "check-and-reset", planner: str = "RRTConnect", config: dict | None = None,
             **scenario) -> Callable[[], str]:
    def run() -> str:
        import ompl_checkreset as ocr
        from ompl_checkreset.policies.distance_propagation import DistancePropagationConfig

        sc = ocr.preset(preset, **scenario)
        if policy == "distance-propagation":
            pc = DistancePropagationConfig(**(config or {}))
        else:
            pc = ocr.CheckResetConfig(**(config or {}))
        return episode_digest(ocr.run_episode(sc, planner, policy, policy_config=pc))
    return run


def _fleet(preset: str, robots: int, share: bool = True, config: dict | None = None, comm_range: float = np.inf,
           planner: str = "RRTConnect", **scenario) -> Callable[[], str]:
    def run() -> str:
        import ompl_checkreset as ocr

        sc = ocr.preset(preset, **scenario)
        res = ocr.run_fleet(sc, planner, robots=robots, share=share, comm_range=comm_range,
                            policy_config=ocr.CheckResetConfig(**(config or {})))
        return fleet_digest(res)
    return run


def corpus() -> dict[str, Callable[[], str]]:
    """name -> a function running that episode and returning its digest."""
    c: dict[str, Callable[[], str]] = {}
    small_maze = dict(width=41, height=41)
    for s in (0, 1, 2):
        c[f"default-{s}"] = _episode("default", seed=s, max_steps=400)
        c[f"paper-{s}"] = _episode("paper", seed=s, max_steps=400)
        c[f"dense-{s}"] = _episode("dense", seed=s, max_steps=300)
        c[f"maze-{s}"] = _episode("maze", seed=s, map_seed=s, max_steps=300, **small_maze)
        c[f"rooms-{s}"] = _episode("rooms", seed=s, map_seed=s, max_steps=300, width=60, height=60)
    for s in (0, 1):
        c[f"paper-space-time-{s}"] = _episode("paper", seed=s, planner="RRT", max_steps=150,
                                              config=dict(planning="space-time"))
        c[f"dense-risk-space-time-{s}"] = _episode("dense", seed=s, planner="RRT", max_steps=120,
                                                   footprint="risk", config=dict(planning="space-time"))
        c[f"dense-risk-{s}"] = _episode("dense", seed=s, footprint="risk", max_steps=300)
        c[f"paper-square-risk-{s}"] = _episode("paper", seed=s, footprint="risk", risk_eps=1e-2, max_steps=300)
        c[f"default-sensor-{s}"] = _episode("default", seed=s, sensor_range=40.0, max_steps=300)
        c[f"dense-sensor-{s}"] = _episode("dense", seed=s, sensor_range=15.0, max_steps=300)
        c[f"maze-sensor-los-{s}"] = _episode("maze", seed=s, map_seed=s + 10, sensor_range=12.0, line_of_sight=True,
                                             max_steps=250, **small_maze)
        c[f"maze-sensor-{s}"] = _episode("maze", seed=s, map_seed=s + 10, sensor_range=12.0, max_steps=250,
                                         **small_maze)
        c[f"bounce-kalman-{s}"] = _episode("dense", seed=s, obstacle_motion="bounce", max_steps=300,
                                           config=dict(kalman=True))
        c[f"paper-kalman-{s}"] = _episode("paper", seed=s, obstacle_motion="bounce", max_steps=300,
                                          config=dict(kalman=True))
        c[f"dense-variable-speed-{s}"] = _episode("dense", seed=s, max_steps=200, config=dict(variable_speed=True))
        c[f"dense-variable-space-time-{s}"] = _episode("dense", seed=s, planner="RRT", max_steps=100,
                                                       config=dict(variable_speed=True, planning="space-time"))
        c[f"dense-horizon-{s}"] = _episode("dense", seed=s, max_steps=200, config=dict(horizon=20.0))
        c[f"dense-sizes-{s}"] = _episode("dense", seed=s, max_steps=250, obstacle_radius_range=(0.3, 1.5),
                                         obstacle_speed_range=(0.1, 0.6))
        c[f"dense-plan-once-{s}"] = _episode("dense", policy="plan-once", seed=s, max_steps=200)
        c[f"dense-replan-every-step-{s}"] = _episode("dense", policy="replan-every-step", seed=s, max_steps=60)
        c[f"paper-distance-propagation-{s}"] = _episode("paper", policy="distance-propagation", seed=s,
                                                        max_steps=150)
        c[f"dense-distance-propagation-{s}"] = _episode("dense", policy="distance-propagation", seed=s,
                                                        max_steps=200)
        c[f"dense-fleet3-share-{s}"] = _fleet("dense", 3, seed=s, max_steps=250)
        c[f"dense-fleet3-noshare-{s}"] = _fleet("dense", 3, share=False, seed=s, max_steps=250)
        c[f"dense-fleet4-sensor-{s}"] = _fleet("dense", 4, seed=s, sensor_range=20.0, comm_range=60.0,
                                               max_steps=200)
        c[f"maze-fleet2-{s}"] = _fleet("maze", 2, seed=s, map_seed=s, max_steps=200, **small_maze)
    # The default planners (GridSearch in (x, y), SafeInterval in space-time); the entries above name
    # RRTConnect and RRT, the OMPL planners they were recorded with.
    for s in (0, 1):
        c[f"default-grid-{s}"] = _episode("default", planner="GridSearch", seed=s, max_steps=400)
        c[f"dense-grid-{s}"] = _episode("dense", planner="GridSearch", seed=s, max_steps=300)
        c[f"paper-safe-interval-{s}"] = _episode("paper", planner="SafeInterval", seed=s, max_steps=150,
                                                 config=dict(planning="space-time"))
    c["maze-grid-0"] = _episode("maze", planner="GridSearch", seed=0, map_seed=0, max_steps=300, **small_maze)
    c["dense-risk-safe-interval-0"] = _episode("dense", planner="SafeInterval", seed=0, max_steps=120,
                                               footprint="risk", config=dict(planning="space-time"))
    c["maze-safe-interval-0"] = _episode("maze", planner="SafeInterval", seed=0, map_seed=0, max_steps=300,
                                         config=dict(planning="space-time"), **small_maze)
    c["dense-fleet3-grid-0"] = _fleet("dense", 3, planner="GridSearch", seed=0, max_steps=250)
    c["maze-plan-once-0"] = _episode("maze", policy="plan-once", seed=0, max_steps=200, **small_maze)
    c["maze-distance-propagation-0"] = _episode("maze", policy="distance-propagation", seed=0, max_steps=200,
                                                **small_maze)
    return c


def main(argv: list[str]) -> int:
    write = "--write" in argv
    names = [a for a in argv if not a.startswith("--")]
    want = json.loads(HASH_FILE.read_text()) if HASH_FILE.exists() else {}
    got = {}
    bad = 0
    for name, run in corpus().items():
        if names and name not in names:
            continue
        got[name] = run()
        if want.get(name) != got[name]:
            bad += 1
            print(f"{name}: {want.get(name, 'missing')[:12]} -> {got[name][:12]}")
    if write:
        HASH_FILE.write_text(json.dumps({**want, **got}, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(got)} hashes to {HASH_FILE}")
    else:
        print(f"{len(got) - bad} of {len(got)} identical")
    return 0 if write or not bad else 1


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    sys.exit(main(sys.argv[1:]))
