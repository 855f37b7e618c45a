"""OMPL planners inside the check-and-reset loop, and how the sweep scales with --jobs.

Usage: python benchmarks/planners.py [--seeds 20] [--out bench-planners] [--docs docs]

1. Every planner the registry does not mark as crashing, on ``paper``, seeds
   0 to N-1, with ``--jobs 2``: the sweep's ``summary.md`` and plots, copied
   to ``docs/planners.md`` and ``docs/img/planners-*.png`` with ``--docs``.
2. Scaling: the fast planners (first solution, no anytime refinement) on the
   same seeds, ``--jobs 1`` then ``--jobs 2`` in the same run, each into a
   fresh folder; prints the wall-time ratio. The machine is shared, so only
   the ratio of the two, measured back to back, means anything.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from ompl_checkreset.bench import sweep
from ompl_checkreset.planning import PLANNERS


def _timed_sweep(planners: list[str], seeds: str, jobs: int) -> float:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        rows = sweep(planners, scenarios="paper", seeds=seeds, jobs=jobs, out=d)
        wall = time.perf_counter() - t
    bad = [r for r in rows if r["status"] != "ok"]
    if bad:
        raise SystemExit(f"scaling sweep: {len(bad)} runs did not finish: {bad[0]['error']}")
    return wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out", default="bench-planners")
    ap.add_argument("--docs", help="docs folder to copy the summary and plots into")
    ap.add_argument("--skip-comparison", action="store_true", help="only the scaling measurement")
    ap.add_argument("--repeats", type=int, default=2, help="scaling: jobs-1/jobs-2 pairs to run")
    args = ap.parse_args(argv)
    seeds = f"0:{args.seeds}"
    # Every geometric planner that does not crash; PRMstar's 0.5 s per solve keeps its episodes near 5 s.
    # (The control planners plan for a diff-drive robot only: docs/planners.md.)
    working = [n for n, s in PLANNERS.items() if not s.crashes and s.kind == "geometric"]

    if not args.skip_comparison:
        t = time.perf_counter()
        rows = sweep(working, scenarios="paper", seeds=seeds, jobs=2, out=args.out, progress=True)
        print(f"comparison: {len(rows)} episodes in {time.perf_counter() - t:.0f} s (jobs 2)")
        print(Path(args.out, "summary.md").read_text())
        if args.docs:
            img = Path(args.docs, "img")
            img.mkdir(parents=True, exist_ok=True)
            for png in Path(args.out, "plots").glob("*.png"):
                shutil.copy(png, img / f"planners-{png.name}")

    fast = [n for n, s in PLANNERS.items() if not (s.crashes or s.anytime) and s.kind == "geometric"]
    ratios = []
    for _ in range(args.repeats):
        one = _timed_sweep(fast, seeds, 1)
        two = _timed_sweep(fast, seeds, 2)
        ratios.append(one / two)
        print(f"scaling ({len(fast)} planners x {args.seeds} seeds): jobs 1 {one:.1f} s, jobs 2 {two:.1f} s, "
              f"ratio {one / two:.2f}x")
    print(f"scaling ratio jobs 2 vs jobs 1: median {statistics.median(ratios):.2f}x over {len(ratios)} pairs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
