"""The clearance objective against plain path length: checks against path length.

Usage: python benchmarks/clearance.py [--seeds 40] [--jobs 1] [--iterations 5000]
                                      [--plot docs/img/clearance.png] [--csv FILE]

Check-and-reset on seeds 0..N-1 of `paper` (500 x 500, 50 random-walk
obstacles at half the robot's speed, square footprints), the same seeds (so
the same obstacle motion) for every row:

- RRTConnect with path length, the project's default (for reference);
- BIT* with path length: the baseline every ratio is taken against;
- BIT* with the clearance objective (`PlannerConfig(objective="clearance")`)
  at several weights and scales.

Prints one markdown table: reached, collisions, checks per run, path length,
steps, planning time per replan (mean ± standard error over the seeds), the
ratios of the means against the baseline row, and the paired per-seed
change in checks against it. `--plot` draws checks per run against path
length, one point per row (the trade-off). A crash in one episode is
reported in its row, not lost.
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import ompl_checkreset as ocr
from ompl_checkreset.bench.report import write_rows
from ompl_checkreset.planning import PlannerConfig

BASELINE = 1  # index into CONFIGS of the row the ratios are taken against

# (label, planner, objective, clearance_weight, clearance_scale)
CONFIGS = (
    ("RRTConnect, length (default)", "RRTConnect", "length", None, None),
    ("BIT*, length", "BITstar", "length", None, None),
    ("BIT*, clearance w 0.25, scale 20", "BITstar", "clearance", 0.25, 20.0),
    ("BIT*, clearance w 1, scale 20", "BITstar", "clearance", 1.0, 20.0),
    ("BIT*, clearance w 4, scale 20", "BITstar", "clearance", 4.0, 20.0),
    ("BIT*, clearance w 1, scale 10", "BITstar", "clearance", 1.0, 10.0),
    ("BIT*, clearance w 1, scale 40", "BITstar", "clearance", 1.0, 40.0),
    ("BIT*, clearance w 4, scale 40", "BITstar", "clearance", 4.0, 40.0),
    ("BIT*, clearance w 1, scale 80", "BITstar", "clearance", 1.0, 80.0),
)


def planner_config(ci: int, iterations: int) -> PlannerConfig:
    _, planner, objective, weight, scale = CONFIGS[ci]
    if objective == "length":
        return PlannerConfig(planner, max_iterations=iterations)
    return PlannerConfig(planner, max_iterations=iterations, objective=objective, clearance_weight=weight,
                         clearance_scale=scale)


def one(job: tuple[int, int, int]) -> dict:
    ci, seed, iterations = job
    row = {"config": CONFIGS[ci][0], "seed": seed}
    t = time.perf_counter()
    try:
        r = ocr.run_episode(ocr.preset("paper", seed=seed), planner=planner_config(ci, iterations))
    except Exception as exc:  # noqa: BLE001 (one bad episode must not lose the others)
        row["error"] = f"{type(exc).__name__}: {exc}"
        traceback.print_exc()
        return row
    s = r.summary()
    times = r.planning_times_s
    row.update(reached=r.reached_goal, collisions=r.collisions, checks=r.checks, path=r.path_length, steps=r.steps,
               replans=s["replans"], plan_ms=1000.0 * float(np.mean(times)) if len(times) else 0.0,
               wall_s=time.perf_counter() - t)
    return row


def mean_se(values) -> tuple[float, float]:
    """Mean and standard error of the mean (0 for a single value)."""
    v = np.asarray(values, dtype=float)
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0


def _fmt(values, digits: int = 2) -> str:
    m, se = mean_se(values)
    return f"{m:.{digits}f} ± {se:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (1: run in this process)")
    ap.add_argument("--iterations", type=int, default=5000, help="PlannerConfig.max_iterations for every row")
    ap.add_argument("--configs", default=",".join(str(i) for i in range(len(CONFIGS))),
                    help=f"comma-separated indices into CONFIGS (default: all; {BASELINE} is the baseline)")
    ap.add_argument("--plot", help="write the checks-vs-path-length trade-off here (PNG)")
    ap.add_argument("--csv", help="write one row per episode here")
    args = ap.parse_args(argv)
    chosen = [int(i) for i in args.configs.split(",")]
    jobs = [(ci, s, args.iterations) for ci in chosen for s in range(args.seeds)]
    t0 = time.perf_counter()
    if args.jobs == 1:
        rows = []
        for i, job in enumerate(jobs):
            rows.append(one(job))
            print(f"\r{i + 1}/{len(jobs)} episodes, {time.perf_counter() - t0:.0f} s", end="", file=sys.stderr)
        print(file=sys.stderr)
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(one, jobs, chunksize=2))
    wall = time.perf_counter() - t0
    if args.csv:
        write_rows(rows, args.csv)

    by = {ci: [r for r in rows if r["config"] == CONFIGS[ci][0] and "error" not in r] for ci in chosen}
    base = {r["seed"]: r for r in by.get(BASELINE, [])}
    base_mean = {k: float(np.mean([r[k] for r in base.values()])) for k in ("checks", "path", "steps")} if base else {}
    print(f"paper, seeds 0..{args.seeds - 1}, check-and-reset, max_iterations {args.iterations}; "
          f"mean ± standard error; ratios of means against `{CONFIGS[BASELINE][0]}`; "
          f"{wall / 60:.1f} min with --jobs {args.jobs}\n")
    print("| configuration | reached | collisions | checks per run | path length | steps "
          "| planning per replan (ms) | checks ratio | path ratio | steps ratio | checks vs baseline, paired "
          "| errors |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    points = []
    for ci in chosen:
        label = CONFIGS[ci][0]
        ok = by[ci]
        errors = sum(1 for r in rows if r["config"] == label and "error" in r)
        if not ok:
            print(f"| {label} | 0/{args.seeds} | - | - | - | - | - | - | - | - | - | {errors} |")
            continue
        checks, path, steps = ([r[k] for r in ok] for k in ("checks", "path", "steps"))
        ratios = ["-"] * 3
        paired = "-"
        if base_mean and ci != BASELINE:
            ratios = [f"{np.mean(v) / base_mean[k]:.3f}" for v, k in ((checks, "checks"), (path, "path"),
                                                                       (steps, "steps"))]
            diff = [r["checks"] - base[r["seed"]]["checks"] for r in ok if r["seed"] in base]
            if diff:
                paired = _fmt(diff)
        points.append((label, ci, *mean_se(path), *mean_se(checks)))
        print(f"| {label} | {sum(r['reached'] for r in ok)}/{len(ok)} | {sum(r['collisions'] for r in ok)} "
              f"| {_fmt(checks)} | {_fmt(path, 1)} | {_fmt(steps, 1)} | {_fmt([r['plan_ms'] for r in ok], 1)} "
              f"| {' | '.join(ratios)} | {paired} | {errors} |")
    if args.plot and points:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 5.5))
        scales = sorted({CONFIGS[p[1]][4] for p in points if CONFIGS[p[1]][2] == "clearance"})
        colours = dict(zip(scales, plt.cm.viridis(np.linspace(0.1, 0.8, max(1, len(scales)))), strict=False))
        for _label, ci, x, xe, y, ye in points:
            _, planner, objective, _, _ = CONFIGS[ci]
            if objective == "length":
                ax.errorbar(x, y, xerr=xe, yerr=ye, fmt="s", capsize=3, color="#777777", ms=7)
                ax.annotate(f"{planner}, length", (x, y), textcoords="offset points", xytext=(6, 6), fontsize=8)
        for scale in scales:
            pts = sorted((CONFIGS[p[1]][3], *p[2:]) for p in points
                         if CONFIGS[p[1]][2] == "clearance" and CONFIGS[p[1]][4] == scale)
            ws, xs, xes, ys, yes = (np.array(v) for v in zip(*pts, strict=True))
            ax.errorbar(xs, ys, xerr=xes, yerr=yes, fmt="o-", capsize=3, color=colours[scale], ms=6,
                        label=f"BIT*, clearance, scale {scale:g} cells")
            for i, (w, x, y) in enumerate(zip(ws, xs, ys, strict=True)):
                ax.annotate(f"w {w:g}", (x, y), textcoords="offset points", xytext=(6, 6 if i % 2 else -12),
                            fontsize=8, color=colours[scale])
        ax.legend(fontsize=8, loc="upper right")
        ax.set_xlabel("path length, cells (mean ± s.e.)")
        ax.set_ylabel("checks per run (mean ± s.e.)")
        ax.set_title(f"Clearance objective on paper: checks against path length ({args.seeds} seeds)")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
