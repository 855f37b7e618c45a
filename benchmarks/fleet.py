"""Fleets on the paper's world: K = 1, 2, 4, 8 robots, sharing checks on and off.

Usage: python benchmarks/fleet.py [--seeds 100] [--robots 1,2,4,8] [--jobs 2] [--sensor-range R]
       [--comm-range C] [--plot FILE] [--csv FILE]

Every row runs check-and-reset with RRTConnect on seeds 0..N-1 of `paper`
(500 x 500, 50 random-walk obstacles at half the robot's speed, square
footprints). Robot 0 crosses the map corner to corner as in the paper; the
others start on the border at even angles and cross to the opposite point
(``ompl_checkreset.fleet.crossing_layout``), so every path crosses every
other near the centre. Three modes on the same seeds and layouts:

- ``shared``: a check by any robot resets every robot's footprints;
- ``own``: the same fleet, each robot with its own checks only;
- ``alone``: each robot in the same world with no other robot (the sum over
  the robots is what they would cost one at a time).

Prints a markdown table (reached, collisions with obstacles and between
robots, unsafe steps, checks per robot, total checks, makespan, sum of
arrival times, wall time per simulated step: mean with a 95 % Student-t
half-width) and the saving of sharing, per seed against the two baselines.
A crash in one episode is reported in its row, not lost.
"""

from __future__ import annotations

import argparse
import math
import time
import traceback
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import ompl_checkreset as ocr
from ompl_checkreset.bench.report import mean_ci, write_rows
from ompl_checkreset.fleet import run_alone, run_fleet

MODES = ("shared", "own", "alone")


def one(job: tuple[int, str, int, float, float]) -> dict:
    k, mode, seed, sensor_range, comm_range = job
    row = {"robots": k, "mode": mode, "seed": seed}
    sc = ocr.preset("paper", seed=seed, sensor_range=sensor_range)
    t0 = time.perf_counter()
    try:
        if mode == "alone":
            rs = run_alone(sc, robots=k)
            row.update(reached=all(r.reached_goal for r in rs), collisions=sum(r.collisions for r in rs),
                       robot_collisions=0, unsafe=sum(r.unsafe_steps for r in rs), checks=sum(r.checks for r in rs),
                       makespan=max(r.sim_time for r in rs), arrivals=sum(r.sim_time for r in rs),
                       steps=max(r.steps for r in rs))
        else:
            f = run_fleet(sc, robots=k, share=mode == "shared", comm_range=comm_range)
            row.update(reached=f.reached_goal, collisions=f.collisions, robot_collisions=f.robot_collisions,
                       unsafe=sum(r.unsafe_steps for r in f.robots), checks=f.checks,
                       makespan=f.makespan if f.makespan is not None else np.nan,
                       arrivals=f.sum_of_arrival_times if f.sum_of_arrival_times is not None else np.nan,
                       steps=f.steps)
    except Exception as exc:  # noqa: BLE001 (one bad episode must not lose the others)
        row["error"] = f"{type(exc).__name__}: {exc}"
        traceback.print_exc()
        return row
    row["wall_s"] = time.perf_counter() - t0
    row["ms_per_step"] = 1000.0 * row["wall_s"] / max(1, row["steps"])
    return row


def _fmt(values, digits: int = 2) -> str:
    v = [x for x in values if np.isfinite(x)]
    if not v:
        return "-"
    m, h = mean_ci(v)
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--robots", default="1,2,4,8", help="comma-separated fleet sizes")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sensor-range", type=float, default=math.inf, help="every robot's check range, cells")
    ap.add_argument("--comm-range", type=float, default=math.inf, help="how far a shared check carries, cells")
    ap.add_argument("--plot", help="write checks per robot and makespan against K here (PNG)")
    ap.add_argument("--csv", help="write one row per episode here")
    args = ap.parse_args(argv)
    sizes = [int(k) for k in args.robots.split(",")]
    # A fleet of one is the same robot alone: no "own" or "alone" rows for it.
    jobs = [(k, m, s, args.sensor_range, args.comm_range) for k in sizes for m in (MODES if k > 1 else ("shared",))
            for s in range(args.seeds)]
    # Biggest fleets first, so the pool does not end on one long job.
    jobs.sort(key=lambda j: -j[0])
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=1))
    if args.csv:
        write_rows(rows, args.csv)
    print(f"`paper`, seeds 0..{args.seeds - 1}, RRTConnect, check-and-reset, crossing layout, "
          f"sensor range {args.sensor_range:g}, communication range {args.comm_range:g}\n")
    print("| robots | mode | reached | collisions (obstacles) | collisions (robots) | unsafe steps | checks per robot "
          "| checks in all | makespan | sum of arrival times | wall ms per step | errors |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    by = {}
    for k in sizes:
        for mode in MODES if k > 1 else ("shared",):
            sel = [r for r in rows if r["robots"] == k and r["mode"] == mode]
            ok = [r for r in sel if "error" not in r]
            by[k, mode] = {r["seed"]: r for r in ok}
            errors = len(sel) - len(ok)
            if not ok:
                print(f"| {k} | {mode} | 0/{len(sel)} | - | - | - | - | - | - | - | - | {errors} |")
                continue
            print(f"| {k} | {mode} | {sum(r['reached'] for r in ok)}/{len(ok)} | {sum(r['collisions'] for r in ok)} "
                  f"| {sum(r['robot_collisions'] for r in ok)} | {sum(r['unsafe'] for r in ok)} "
                  f"| {_fmt([r['checks'] / k for r in ok])} | {_fmt([r['checks'] for r in ok], 1)} "
                  f"| {_fmt([r['makespan'] for r in ok], 1)} | {_fmt([r['arrivals'] for r in ok], 0)} "
                  f"| {_fmt([r['ms_per_step'] for r in ok])} | {errors} |")
    print("\nThe saving of sharing, per seed (same seeds, same layout):\n")
    print("| robots | checks shared / own (mean ratio) | saved against own | shared / alone (mean ratio) "
          "| seeds where shared > alone | worst seed: shared - alone |")
    print("|---|---|---|---|---|---|")
    for k in sizes:
        if k == 1:
            continue
        sh, own, alone = by.get((k, "shared"), {}), by.get((k, "own"), {}), by.get((k, "alone"), {})
        both = sorted(set(sh) & set(own) & set(alone))
        if not both:
            continue
        r_own = [sh[s]["checks"] / own[s]["checks"] for s in both if own[s]["checks"]]
        r_alone = [sh[s]["checks"] / alone[s]["checks"] for s in both if alone[s]["checks"]]
        saved = [own[s]["checks"] - sh[s]["checks"] for s in both]
        over = [sh[s]["checks"] - alone[s]["checks"] for s in both]
        print(f"| {k} | {_fmt(r_own, 3)} | {_fmt(saved, 1)} | {_fmt(r_alone, 3)} "
              f"| {sum(o > 0 for o in over)}/{len(both)} | {max(over):+d} |")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for mode, colour in zip(MODES, ("#2a7ab0", "#d08020", "#888888"), strict=True):
            # One robot: the three modes are the same run.
            src = {k: by.get((k, "shared" if k == 1 else mode)) for k in sizes}
            ks = [k for k in sizes if src[k]]
            for ax, key, per in ((axes[0], "checks", True), (axes[1], "makespan", False)):
                stats = [mean_ci([r[key] / (k if per else 1) for r in src[k].values() if np.isfinite(r[key])])
                         for k in ks]
                ax.errorbar(ks, [m for m, _ in stats], yerr=[h for _, h in stats], label=mode, color=colour,
                            marker="o", capsize=3)
        axes[0].set_ylabel("checks per robot")
        axes[1].set_ylabel("makespan (time units)")
        for ax in axes:
            ax.set_xscale("log", base=2)
            ax.set_xticks(sizes, [str(k) for k in sizes])
            ax.set_xlabel("robots")
            ax.legend()
        fig.suptitle(f"Fleets on `paper` ({args.seeds} seeds, mean and 95 % CI)")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
