"""The Kalman early warning on and off, on random-walk and bounce obstacles (the same seeds).

Usage: python benchmarks/kalman.py [--seeds 50] [--jobs 2]

Prints per motion model and setting: checks (and how many the warning added),
the checks the footprint rule required, fallback steps (a check that came too
late to replan a safe course), collisions, path length and steps.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor

import ompl_checkreset as ocr


def one(job: tuple[str, bool, int]) -> dict:
    motion, kalman, seed = job
    r = ocr.run_episode(ocr.preset("default", seed=seed, obstacle_motion=motion),
                        policy_config=ocr.CheckResetConfig(kalman=kalman))
    return {"motion": motion, "kalman": kalman, "checks": r.checks, "early": r.early_checks,
            "fallback": r.fallback_steps, "collisions": r.collisions, "path": r.path_length, "steps": r.steps,
            "reached": r.reached_goal}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    jobs = [(m, k, s) for m in ("random-walk", "bounce") for k in (False, True) for s in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=4))
    print(f"default preset, seeds 0..{args.seeds - 1}, RRTConnect\n")
    print("| motion | early warning | reached | collisions | checks | of which early | footprint-rule checks "
          "| fallback steps | path length | steps |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for m in ("random-walk", "bounce"):
        for k in (False, True):
            rr = [r for r in rows if r["motion"] == m and r["kalman"] == k]

            def mean(key: str, rr=rr) -> float:
                return statistics.mean(r[key] for r in rr)

            print(f"| {m} | {'on' if k else 'off'} | {sum(r['reached'] for r in rr)}/{len(rr)} | "
                  f"{sum(r['collisions'] for r in rr)} | {mean('checks'):.2f} | {mean('early'):.2f} | "
                  f"{mean('checks') - mean('early'):.2f} | {mean('fallback'):.2f} | {mean('path'):.1f} | "
                  f"{mean('steps'):.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
