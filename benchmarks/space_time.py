"""(x, y) against space-time planning, with worst-case and risk footprints, with and without variable speed.

Usage: python benchmarks/space_time.py [--seeds 20] [--jobs 2] [--iterations 2000]
       [--scenarios default,dense] [--configs 0,1,...] [--csv rows.csv] [--plot docs/img/space-time.png]

Every configuration on the same seeds 0..N-1 of each scenario (default:
``default``, the paper's world with disc footprints, and ``dense``). RRT for
every configuration (the space-time mode needs a planner with approximate
solutions). Prints checks, collisions, arrival time against the
straight-line time, path length, and planning time per replan; ``--csv``
keeps one row per episode, ``--plot`` draws checks and arrival per
configuration.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import time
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
    ("xy + variable speed, worst case", {}, {"variable_speed": True}),
    ("space-time + variable speed, worst case", {}, {"planning": "space-time", "variable_speed": True}),
)


def one(job: tuple[str, int, int, int]) -> dict:
    preset, ci, seed, iterations = job
    label, fp, loop = CONFIGS[ci]
    sc = ocr.preset(preset, seed=seed, **fp)
    t = time.perf_counter()
    r = ocr.run_episode(sc, PlannerConfig("RRT", max_iterations=iterations),
                        policy_config=ocr.CheckResetConfig(**loop))
    return {"preset": preset, "config": label, "seed": seed, "wall_s": time.perf_counter() - t,
            "checks": r.checks, "collisions": r.collisions,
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
    ap.add_argument("--csv", help="write one row per episode here")
    ap.add_argument("--plot", help="write a PNG of checks and arrival per configuration here")
    args = ap.parse_args(argv)
    scenarios = args.scenarios.split(",")
    chosen = [int(i) for i in args.configs.split(",")]
    jobs = [(p, ci, s, args.iterations) for p in scenarios for ci in chosen for s in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=4))
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    print(f"seeds 0..{args.seeds - 1}, RRT ({args.iterations} iterations)\n")
    print("| scenario | configuration | reached | collisions | checks, mean (median) | detours "
          "| arrival / straight-line time, median (90th pct) | path / straight line "
          "| planning per replan, median ms | episode wall time, median s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for preset in scenarios:
        for label, _, _ in (CONFIGS[i] for i in chosen):
            rr = [r for r in rows if r["preset"] == preset and r["config"] == label]
            print(f"| {preset} | {label} | {sum(r['reached'] for r in rr)}/{len(rr)} | "
                  f"{sum(r['collisions'] for r in rr)} | {statistics.mean(r['checks'] for r in rr):.2f} "
                  f"({statistics.median(r['checks'] for r in rr):g}) | "
                  f"{statistics.mean(r['detours'] for r in rr):.1f} | "
                  f"{statistics.median(r['arrival'] for r in rr):.3f} "
                  f"({statistics.quantiles([r['arrival'] for r in rr], n=10)[-1]:.3f}) | "
                  f"{statistics.median(r['path'] for r in rr):.3f} | "
                  f"{statistics.median(r['per_replan_ms'] for r in rr):.1f} | "
                  f"{statistics.median(r['wall_s'] for r in rr):.2f} |")
    if args.plot:
        plot(rows, scenarios, [CONFIGS[i][0] for i in chosen], args.plot)
    return 0


def plot(rows: list[dict], scenarios: list[str], labels: list[str], path: str) -> None:
    """Checks per run (mean, with the 10th to 90th percentile) against median arrival, per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, len(scenarios), figsize=(6.5 * len(scenarios), 4.8), squeeze=False)
    markers = "osD^v<>p*"
    for ax, preset in zip(axes[0], scenarios, strict=True):
        for i, label in enumerate(labels):
            rr = [r for r in rows if r["preset"] == preset and r["config"] == label]
            checks = np.array([r["checks"] for r in rr], dtype=float)
            arrival = np.array([r["arrival"] for r in rr], dtype=float)
            lo, hi = np.percentile(checks, [10, 90])
            m, a = checks.mean(), np.median(arrival)
            ax.errorbar(a, m, yerr=[[m - lo], [hi - m]], fmt=markers[i % len(markers)], capsize=3, label=label)
        xy = [r for r in rows if r["preset"] == preset and r["config"] == "xy, worst case"]
        if xy:
            ax.axhline(np.mean([r["checks"] for r in xy]) / 3, color="grey", ls=":", lw=1, label="xy / 3 (target)")
        ax.axvline(1.10, color="grey", ls="--", lw=1, label="arrival 1.10 (target)")
        ax.set_title(f"{preset}: {len(rr)} seeds")
        ax.set_xlabel("arrival / straight-line time (median)")
        ax.set_ylabel("checks per run (mean, 10th-90th percentile)")
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    raise SystemExit(main())
