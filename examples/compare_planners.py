"""Compare OMPL planners inside the check-and-reset loop, on the same scenario and seeds.

Every planner meets the same obstacles at the same places (a run is a pure function
of its scenario and seed). Each episode runs in its own worker process
(``ompl_checkreset.bench.sweep``), so a planner that crashes costs only its own rows.
Prints a table per planner and writes box plots of checks, path length and planning
time to a PNG.

Run it::

    python examples/compare_planners.py                       # RRTConnect, RRT, BITstar on `dense`, seeds 0-2
    python examples/compare_planners.py --preset paper --count 5 --planners RRTConnect,RRTstar

For full sweeps (CSV, Parquet, summary, Planner Arena logs) use ``ompl-checkreset bench``.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Sequence

from matplotlib.figure import Figure

from ompl_checkreset.bench import Row, sweep

# (row column, axis label) of the metrics compared.
METRICS = (("checks", "checks"), ("path_length", "path length (cells)"), ("planning_time_s", "planning time (s)"))


def succeeded(row: Row) -> bool:
    """Reached the goal without a collision (crashed, timed-out and failed runs are not successes)."""
    return row["status"] == "ok" and bool(row["reached_goal"]) and row["collisions"] == 0


def by_planner(rows: Sequence[Row]) -> dict[str, list[Row]]:
    """Rows grouped by planner, in the order they first appear."""
    groups: dict[str, list[Row]] = {}
    for row in rows:
        groups.setdefault(row["planner"], []).append(row)
    return groups


def print_table(rows: Sequence[Row]) -> None:
    """One line per planner: successes, and means over the episodes that finished."""
    print(f"{'planner':<12} {'success':>8} {'checks':>8} {'path length':>12} {'planning s':>11}")
    for planner, group in by_planner(rows).items():
        done = [r for r in group if r["status"] == "ok"]
        wins = sum(succeeded(r) for r in group)
        means = [statistics.fmean(r[col] for r in done) if done else float("nan") for col, _ in METRICS]
        print(f"{planner:<12} {f'{wins}/{len(group)}':>8} {means[0]:>8.1f} {means[1]:>12.1f} {means[2]:>11.3f}")
    for r in rows:
        if r["status"] != "ok":
            print(f"  {r['planner']} seed {r['seed']}: {r['status']} {r['error']}")


def plot(rows: Sequence[Row], path: str, title: str) -> None:
    """Box plots of each metric per planner, saved as a PNG (matplotlib's Agg renderer, no display needed)."""
    groups = by_planner(rows)
    fig = Figure(figsize=(4 * len(METRICS), 4), layout="constrained")
    for ax, (col, label) in zip(fig.subplots(1, len(METRICS)), METRICS, strict=True):
        data = [[r[col] for r in group if r["status"] == "ok"] for group in groups.values()]
        ax.boxplot(data)
        ax.set_xticks(range(1, len(groups) + 1), list(groups))
        ax.set_ylabel(label)
    fig.suptitle(title)
    fig.savefig(path, dpi=100)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--planners", default="RRTConnect,RRT,BITstar", help="comma-separated OMPL planners")
    parser.add_argument("--preset", default="dense", help="scenario preset (default dense: 100 x 100, quick)")
    parser.add_argument("--count", type=int, default=3, help="how many seeds, from --seed on (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes in parallel (default 1)")
    parser.add_argument("--out", default="compare_planners.png", help="PNG to write (default compare_planners.png)")
    args = parser.parse_args(argv)
    if args.count < 1:
        parser.error("--count must be at least 1")

    seeds = range(args.seed, args.seed + args.count)
    rows = sweep(args.planners, scenarios=[args.preset], seeds=seeds, jobs=args.jobs, progress=True)

    print(f"preset {args.preset}, seeds {seeds.start}-{seeds.stop - 1}, policy check-and-reset")
    print_table(rows)
    plot(rows, args.out, f"{args.preset}: {len(seeds)} seeds per planner")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
