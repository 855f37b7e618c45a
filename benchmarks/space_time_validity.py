"""Space-time validity: the exact validator against the prepared (raster) one, side by side.

Usage: python benchmarks/space_time_validity.py [--scenarios paper,dense,default-risk] [--seeds 0]
       [--iterations 5000] [--no-episodes]

Per scenario and seed: one space-time episode (RRT) records every planning
query; each is then solved twice, alternately with the exact validator
(``TimedValidity``: numpy over all obstacles per call, the code before the
speed-up) and the prepared one (``TimedValidity.prepare``), and the two
plans must be identical (the prepared validator gives the same answers).
Then the whole episode runs once with each, and the results must agree.
Prints the median time per replan, the total, and the episode wall times,
with the ratios old / new. ``default-risk`` is ``default`` with
``--footprint risk --risk-eps 1e-3``.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time

import numpy as np

import ompl_checkreset as ocr
import ompl_checkreset.planning_spacetime as pst
from ompl_checkreset.planning import PlannerConfig
from validity.spacetime import TimedValidity


@contextlib.contextmanager
def exact_validity():
    """Plan with the exact validator (``prepare`` returns the validator itself), as before the speed-up."""
    prepare = TimedValidity.prepare
    TimedValidity.prepare = lambda self, *a, **kw: self
    try:
        yield
    finally:
        TimedValidity.prepare = prepare


def scenario(name: str, seed: int) -> ocr.Scenario:
    if name.endswith("-risk"):
        return ocr.preset(name.removesuffix("-risk"), seed=seed, footprint="risk", risk_eps=1e-3)
    return ocr.preset(name, seed=seed)


def episode(sc: ocr.Scenario, iterations: int):
    t = time.perf_counter()
    r = ocr.run_episode(sc, PlannerConfig("RRT", max_iterations=iterations),
                        policy_config=ocr.CheckResetConfig(planning="space-time"))
    return r, time.perf_counter() - t


def record_queries(sc: ocr.Scenario, iterations: int) -> list:
    calls = []
    solve = pst.solve_space_time

    def spy(problem, config, seed):
        calls.append((problem, config, seed))
        return solve(problem, config, seed)

    pst.solve_space_time = spy
    try:
        episode(sc, iterations)
    finally:
        pst.solve_space_time = solve
    return calls


def timed_solve(call) -> tuple[float, object]:
    t = time.perf_counter()
    plan = pst.solve_space_time(*call)
    return time.perf_counter() - t, plan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", default="paper,dense,default-risk")
    ap.add_argument("--seeds", default="0", help="comma-separated seeds")
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--no-episodes", action="store_true", help="only the per-replan comparison")
    args = ap.parse_args(argv)
    print(f"RRT, {args.iterations} iterations; old = exact TimedValidity, new = TimedValidity.prepare\n")
    print("| scenario | seed | replans | per replan, median old / new ms | ratio | all replans old / new s | ratio "
          "| episode old / new s | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.scenarios.split(","):
        for seed in (int(s) for s in args.seeds.split(",")):
            sc = scenario(name, seed)
            calls = record_queries(sc, args.iterations)
            old, new = [], []
            for i, call in enumerate(calls):
                for use_exact in ((True, False) if i % 2 == 0 else (False, True)):
                    if use_exact:
                        with exact_validity():
                            dt, plan_old = timed_solve(call)
                        old.append(dt)
                    else:
                        dt, plan_new = timed_solve(call)
                        new.append(dt)
                assert plan_old.status == plan_new.status
                assert np.array_equal(plan_old.path, plan_new.path) and np.array_equal(plan_old.times, plan_new.times)
            m_old, m_new = statistics.median(old), statistics.median(new)
            ep = "| - | - |"
            if not args.no_episodes:
                with exact_validity():
                    r_old, w_old = episode(sc, args.iterations)
                r_new, w_new = episode(sc, args.iterations)
                assert (r_old.checks, r_old.sim_time, r_old.path_length) == (r_new.checks, r_new.sim_time,
                                                                             r_new.path_length)
                ep = f"| {w_old:.2f} / {w_new:.2f} | {w_old / w_new:.1f}x |"
            print(f"| {name} | {seed} | {len(calls)} | {1000 * m_old:.0f} / {1000 * m_new:.0f} | {m_old / m_new:.1f}x "
                  f"| {sum(old):.2f} / {sum(new):.2f} | {sum(old) / sum(new):.1f}x {ep}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
