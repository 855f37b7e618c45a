"""(x, y) against space-time planning, with worst-case and risk footprints (issue 7, in progress).

Usage: python benchmarks/space_time.py [--seeds 20] [--jobs 2] [--iterations 2000]

Every configuration on the same seeds 0..N-1 of ``default`` (the paper's
world with disc footprints) and ``dense``. RRT for every configuration (the
space-time mode needs a planner with approximate solutions). Prints checks,
collisions, arrival time against the straight-line time, path length, and
planning time per replan.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor

import ompl_checkreset as ocr
from ompl_checkreset.planning import PlannerConfig

# (label, footprint overrides, CheckResetConfig kwargs)
CONFIGS = (
    ("xy, worst case", {}, {}),
    ("space-time, worst case", {}, {"planning": "space-time"}),
    ("xy, risk 1e-3", {"footprint": "risk", "risk_eps": 1e-3}, {}),
    ("space-time, risk 1e-3", {"footprint": "risk", "risk_eps": 1e-3}, {"planning": "space-time"}),
    ("space-time + variable speed, risk 1e-3", {"footprint": "risk", "risk_eps": 1e-3},
     {"planning": "space-time", "variable_speed": True}),
)


def one(job: tuple[str, int, int, int]) -> dict:
    preset, ci, seed, iterations = job
    label, fp, loop = CONFIGS[ci]
    sc = ocr.preset(preset, seed=seed, **fp)
    r = ocr.run_episode(sc, PlannerConfig("RRT", max_iterations=iterations),
                        policy_config=ocr.CheckResetConfig(**loop))
    return {"preset": preset, "config": label, "checks": r.checks, "collisions": r.collisions,
            "reached": r.reached_goal, "arrival": r.sim_time / (r.straight_line / sc.robot_speed),
            "path": r.path_length / r.straight_line, "detours": r.detours,
            "per_replan_ms": 1000 * r.planning_time_s / max(1, len(r.planning_times_s))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=2000)
    ap.add_argument("--scenarios", default="default,dense", help="comma-separated presets")
    ap.add_argument("--configs", default=",".join(str(i) for i in range(len(CONFIGS))),
                    help="comma-separated indices into CONFIGS (default: all)")
    args = ap.parse_args(argv)
    scenarios = args.scenarios.split(",")
    chosen = [int(i) for i in args.configs.split(",")]
    jobs = [(p, ci, s, args.iterations) for p in scenarios for ci in chosen for s in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    print(f"seeds 0..{args.seeds - 1}, RRT ({args.iterations} iterations)\n")
    print("| scenario | configuration | reached | collisions | checks, mean (median) | detours "
          "| arrival / straight-line time | path / straight line | planning per replan, median ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for preset in scenarios:
        for label, _, _ in (CONFIGS[i] for i in chosen):
            rr = [r for r in rows if r["preset"] == preset and r["config"] == label]
            print(f"| {preset} | {label} | {sum(r['reached'] for r in rr)}/{len(rr)} | "
                  f"{sum(r['collisions'] for r in rr)} | {statistics.mean(r['checks'] for r in rr):.2f} "
                  f"({statistics.median(r['checks'] for r in rr):g}) | "
                  f"{statistics.mean(r['detours'] for r in rr):.1f} | "
                  f"{statistics.median(r['arrival'] for r in rr):.3f} | "
                  f"{statistics.median(r['path'] for r in rr):.3f} | "
                  f"{statistics.median(r['per_replan_ms'] for r in rr):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
