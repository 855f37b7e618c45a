"""All four policies on the same seeds of several scenarios, and the propagation's throughput.

Usage: python benchmarks/policies.py [--seeds 100] [--jobs 2] [--plot docs/img/policies.png]

Scenarios: ``paper``; ``paper-dense`` (the paper's world with 200 obstacles);
``paper-fast`` (obstacles at 0.8 x the robot's speed). Prints Markdown tables
(copied into docs/results.md) and, with matplotlib installed (the ``bench``
extra), writes a bar chart.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import ompl_checkreset as ocr

POLICIES = ("check-and-reset", "distance-propagation", "plan-once", "replan-every-step")
SCENARIOS = {
    "paper": {},
    "paper-dense": {"obstacle_count": 200},
    "paper-fast": {"obstacle_speed": 0.8},
}


def one(job: tuple[str, str, int]) -> dict:
    scenario, policy, seed = job
    sc = ocr.preset("paper", seed=seed, name=scenario, **SCENARIOS[scenario])
    r = ocr.run_episode(sc, policy=policy)
    return {
        "scenario": scenario, "policy": policy, "seed": seed, "reached": r.reached_goal,
        "collisions": r.collisions, "steps": r.steps, "path": r.path_length, "checks": r.checks,
        "compute_ms_per_step": 1000 * r.wall_time_s / max(1, r.steps),
    }


def throughput() -> tuple[float, float, float]:
    """(Jacobi cell updates per second, converged-field seconds, Dijkstra seconds) on 500 x 500."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    from ompl_checkreset.baselines.distance_propagation import MOVES, distance_field, jacobi_sweep, move_costs

    rng = np.random.default_rng(0)
    free = rng.random((500, 500)) > 0.2
    free[0, 0] = True
    costs = move_costs(free)
    target = np.zeros_like(free)
    target[0, 0] = True
    v = np.full(free.shape, np.inf)
    t = time.perf_counter()
    for _ in range(20):
        v = jacobi_sweep(v, costs, target)
    per_sweep = (time.perf_counter() - t) / 20
    t = time.perf_counter()
    distance_field(free, [[0, 0]])
    t_field = time.perf_counter() - t
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    src, dst, wt = [], [], []
    r, c = np.nonzero(free)
    for dr, dc, step in MOVES:
        r2, c2 = r + dr, c + dc
        ok = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w)
        r1, c1, r2, c2 = r[ok], c[ok], r2[ok], c2[ok]
        ok = free[r2, c2] & ((not (dr and dc)) | (free[r1 + dr, c1] & free[r1, c1 + dc]))
        src.append(idx[r1[ok], c1[ok]])
        dst.append(idx[r2[ok], c2[ok]])
        wt.append(np.full(int(ok.sum()), step))
    t = time.perf_counter()
    g = coo_matrix((np.concatenate(wt), (np.concatenate(src), np.concatenate(dst))), shape=(h * w, h * w)).tocsr()
    dijkstra(g, indices=0)
    t_dij = time.perf_counter() - t
    return free.size / per_sweep, t_field, t_dij


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--plot", default=None, help="PNG to write (needs matplotlib)")
    args = ap.parse_args(argv)
    jobs = [(s, p, seed) for s in SCENARIOS for p in POLICIES for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=4))
    print(f"{args.seeds} seeds per scenario and policy, planner RRTConnect")
    print()
    print("| scenario | policy | success | collisions (total) | runs with a collision | steps | path | checks "
          "| compute per step (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    table = {}
    for s in SCENARIOS:
        for p in POLICIES:
            rs = [r for r in rows if r["scenario"] == s and r["policy"] == p]
            stats = {
                "success": sum(r["reached"] for r in rs) / len(rs),
                "collisions": sum(r["collisions"] for r in rs),
                "collided": sum(r["collisions"] > 0 for r in rs),
                "steps": statistics.mean(r["steps"] for r in rs),
                "path": statistics.mean(r["path"] for r in rs),
                "checks": statistics.mean(r["checks"] for r in rs),
                "ms": statistics.median(r["compute_ms_per_step"] for r in rs),
            }
            table[(s, p)] = stats
            print(f"| {s} | {p} | {stats['success']:.0%} | {stats['collisions']} | {stats['collided']}/{len(rs)} "
                  f"| {stats['steps']:.0f} | {stats['path']:.1f} | {stats['checks']:.1f} | {stats['ms']:.2f} |")
    ups, t_field, t_dij = throughput()
    print()
    print("| propagation on 500 x 500, 20 % blocked | value |")
    print("|---|---|")
    print(f"| Jacobi sweep: cell updates per second | {ups / 1e6:.1f} M |")
    print(f"| converged field (alternating Gauss-Seidel passes), s | {t_field:.2f} |")
    print(f"| scipy.sparse.csgraph.dijkstra (graph build + solve), s | {t_dij:.3f} |")
    print(f"| converged field / Dijkstra | {t_field / t_dij:.0f}x slower |")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        xs = np.arange(len(SCENARIOS))
        wbar = 0.2
        for i, p in enumerate(POLICIES):
            axes[0].bar(xs + i * wbar, [table[(s, p)]["collided"] / args.seeds for s in SCENARIOS], wbar, label=p)
            axes[1].bar(xs + i * wbar, [table[(s, p)]["checks"] for s in SCENARIOS], wbar, label=p)
        for ax, title in zip(axes, ("runs with a collision (fraction)", "checks per run (log)"), strict=True):
            ax.set_xticks(xs + 1.5 * wbar, list(SCENARIOS))
            ax.set_title(title)
        axes[1].set_yscale("log")
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
