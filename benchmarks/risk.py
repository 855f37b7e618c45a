"""Risk-bounded footprints against the worst case: collision rates and the checks they save.

Usage: python benchmarks/risk.py [--episodes 2000] [--jobs 2] [--preset default]

For each footprint model (worst-case discs, then ``risk`` with eps 1e-2,
1e-3, 1e-4), the same seeds 0..N-1 of the preset (random-walk obstacles).
Prints per model: episodes with a collision (rate, 95 % Wilson interval),
collisions per obstacle encounter, checks per run and the saving against the
worst case, path length and steps.

An *encounter* is a maximal run of steps during which the robot is inside an
obstacle's worst-case footprint (where the worst-case loop would have had to
check); a risk footprint lets the robot through some of them, and each such
pass is a chance to collide.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import ompl_checkreset as ocr
from ompl_checkreset.bench.report import wilson

MODELS = (("worst case", None), ("risk 1e-2", 1e-2), ("risk 1e-3", 1e-3), ("risk 1e-4", 1e-4))


def encounters(trace) -> int:
    n = trace.obstacles.shape[1]
    k = np.arange(trace.steps + 1)
    seen = trace.seen_step  # (T+1, N)
    centers = trace.obstacles[seen, np.arange(n)[None, :]]  # (T+1, N, 2)
    reach = trace.obstacle_radius + trace.robot_radius + trace.obstacle_speed * (k[:, None] - seen) * trace.dt
    inside = np.hypot(*(trace.robot[:, None, :] - centers).transpose(2, 0, 1)) <= reach
    starts = inside[1:] & ~inside[:-1]
    return int(starts.sum() + inside[0].sum())


def one(job: tuple[str, float | None, int]) -> dict:
    preset, eps, seed = job
    sc = ocr.preset(preset, seed=seed)
    if eps is not None:
        sc = sc.replace(footprint="risk", risk_eps=eps)
    r = ocr.run_episode(sc)
    return {"eps": eps, "seed": seed, "collisions": r.collisions, "checks": r.checks, "steps": r.steps,
            "path": r.path_length, "reached": r.reached_goal, "encounters": encounters(r.trace)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--preset", default="default")
    args = ap.parse_args(argv)
    jobs = [(args.preset, eps, s) for _, eps in MODELS for s in range(args.episodes)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=8))
    base = statistics.mean(r["checks"] for r in rows if r["eps"] is None)
    print(f"{args.preset}, seeds 0..{args.episodes - 1}, RRTConnect, random-walk obstacles\n")
    print("| footprint | episodes | reached | episodes with a collision (95 % CI) | collisions | encounters "
          "| collisions per encounter | checks per run | saved vs worst case | steps | path length |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, eps in MODELS:
        rr = [r for r in rows if r["eps"] == eps]
        bad = sum(r["collisions"] > 0 for r in rr)
        p, lo, hi = wilson(bad, len(rr))
        col = sum(r["collisions"] for r in rr)
        enc = sum(r["encounters"] for r in rr)
        checks = statistics.mean(r["checks"] for r in rr)
        print(f"| {name} | {len(rr)} | {sum(r['reached'] for r in rr)} | {p:.2%} [{lo:.2%}, {hi:.2%}] | {col} "
              f"| {enc} | {col / enc if enc else float('nan'):.2e} | {checks:.2f} | {1 - checks / base:.0%} "
              f"| {statistics.mean(r['steps'] for r in rr):.0f} | {statistics.mean(r['path'] for r in rr):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
