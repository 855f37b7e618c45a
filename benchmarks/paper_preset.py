"""The paper preset over many seeds: collisions, success, checks, path length, timings.

Usage: python benchmarks/paper_preset.py [--seeds 100] [--preset paper] [--planner RRTConnect]

Prints a Markdown table (copied into docs/results.md). Timings are medians and
percentiles of this run on this machine; compare ratios, not seconds.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

import ompl_checkreset as ocr


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--planner", default="RRTConnect")
    ap.add_argument("--horizon", type=float, default=None)
    args = ap.parse_args(argv)
    cfg = ocr.CheckResetConfig() if args.horizon is None else ocr.CheckResetConfig(horizon=args.horizon)
    rows = []
    plan_ms: list[float] = []
    t0 = time.perf_counter()
    for seed in range(args.seeds):
        r = ocr.run_episode(ocr.preset(args.preset, seed=seed), args.planner, policy_config=cfg)
        rows.append(r)
        plan_ms.extend(1000 * np.asarray(r.planning_times_s))
    total = time.perf_counter() - t0
    checks = np.array([r.checks for r in rows])
    ratio = np.array([r.path_length / r.straight_line for r in rows])
    wall = np.array([r.wall_time_s for r in rows])
    steps = np.array([r.steps for r in rows])
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    pm = np.asarray(plan_ms)
    print(f"preset {args.preset}, planner {args.planner}, horizon {cfg.horizon:g}, {args.seeds} seeds, "
          f"{total:.1f} s in all")
    print()
    print("| metric | value |")
    print("|---|---|")
    print(f"| success | {sum(r.reached_goal for r in rows)}/{len(rows)} |")
    print(f"| collisions (total) | {sum(r.collisions for r in rows)} |")
    print(f"| checks per run, mean / median / max | {checks.mean():.1f} / {np.median(checks):.0f} / {checks.max()} |")
    print(f"| failed plans (total) / fallback steps (total) | {sum(r.failed_plans for r in rows)} / "
          f"{sum(r.fallback_steps for r in rows)} |")
    print(f"| path length / straight line, mean / median | {ratio.mean():.3f} / {np.median(ratio):.3f} |")
    print(f"| path length, mean (straight line {rows[0].straight_line:.1f}) | "
          f"{np.mean([r.path_length for r in rows]):.1f} |")
    print(f"| steps, mean / median | {steps.mean():.0f} / {np.median(steps):.0f} |")
    print(f"| planning time per replan, p50 / p95 (ms) | {np.percentile(pm, 50):.2f} / {np.percentile(pm, 95):.2f} |")
    print(f"| wall time per episode, median / p95 (s) | {np.median(wall):.3f} / {np.percentile(wall, 95):.3f} |")
    print(f"| peak memory (MB) | {peak_mb:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
