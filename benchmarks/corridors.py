"""Corridors: mazes and rooms at several widths and obstacle speeds, with and without escapes.

Every configuration runs the same seeds with ``escape="off"`` (the one-step loop) and ``escape="auto"``
(the default: escapes in these worlds with an unlimited sensor, none with line of sight) side by side,
and reports collisions, cornered steps (no provably safe step), how many arrived within a step limit
of ``--limit`` (3) times the static shortest path (8-connected cell distance at the robot's speed) and
within 1.5 times it, checks, and the median arrival over the straight line and over the static
shortest path (an episode that did not arrive counts as infinite).

    python benchmarks/corridors.py --seeds 7000:7010 --kinds maze --widths 7 --speeds 0.5
    python benchmarks/corridors.py --seeds 7000:7004 --kinds maze rooms --widths 5 7 --speeds 0.3 0.9 --los both

Seeds default to 7000 and up (the escape test was tuned on maze seeds 90020 and small 61-cell mazes,
map seed 1): the map seed is the episode seed. Episodes take 10 to 60 s each on a loaded machine.
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import ompl_checkreset as ocr
from ompl_checkreset import maps
from ompl_checkreset.baselines.distance_propagation import distance_field
from ompl_checkreset.policies.check_and_reset import CheckResetConfig


def world(kind: str, width: int, map_seed: int, speed: float, los: bool, seed: int) -> ocr.Scenario:
    """A maze (corridors ``width`` wide, walls 2) or rooms (doors ``width`` wide) world at the presets' sizes."""
    if kind == "maze":
        grid, n, side = maps.maze(121, 121, map_seed, corridor=width, wall=2), 12, 121
    else:
        grid, n, side = maps.rooms(160, 160, map_seed, room=40, door=width), 24, 160
    start, goal = maps.default_endpoints(grid)
    extra = dict(sensor_range=30.0, line_of_sight=True) if los else {}
    return ocr.Scenario(name=f"{kind}{width}", width=side, height=side, static_map=grid, start=start, goal=goal,
                        obstacle_count=n, obstacle_speed=speed, footprint="disc", spawn_clearance=3.0,
                        seed=seed, max_steps=6000, **extra)


def shortest(sc: ocr.Scenario) -> float:
    """Static shortest path, cells: 8-connected over free cells without cutting corners (the distance
    propagation baseline's converged field), from the start's cell to the goal's."""
    field, _ = distance_field(~sc.blocked, [[int(sc.goal[0]), int(sc.goal[1])]])
    return float(field[int(sc.start[1]), int(sc.start[0])])


def episode(kind: str, width: int, speed: float, los: bool, s: int, limit: float, planner: str,
            escape: str) -> tuple:
    """One episode (map seed = seed): (collisions, cornered steps, reached, checks, steps/straight,
    steps/shortest (inf: not arrived within ``limit`` times the shortest path), wall s, seed, steps, failed plans,
    fallback steps)."""
    logging.getLogger("ompl_checkreset").setLevel(logging.ERROR)
    sc = world(kind, width, s, speed, los, s)
    best = shortest(sc)
    sc = sc.replace(max_steps=int(math.ceil(limit * best / (sc.robot_speed * sc.dt))))
    t0 = time.perf_counter()
    r = ocr.run_episode(sc, planner=planner, policy_config=CheckResetConfig(escape=escape))
    sm = r.summary()
    # Arrival over the straight line and the shortest path (inf: not within the limit).
    steps = sm["steps"] if r.reached_goal else math.inf
    return (r.collisions, sm["unsafe_steps"], r.reached_goal, r.checks, steps / r.straight_line, steps / best,
            time.perf_counter() - t0, s, sm["steps"], r.failed_plans, r.fallback_steps)


def _median(rows: list[tuple], i: int) -> float:
    return statistics.median(x[i] for x in rows) if rows else math.nan


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="7000:7004")
    ap.add_argument("--kinds", nargs="+", default=["maze"], choices=["maze", "rooms"])
    ap.add_argument("--widths", nargs="+", type=int, default=[7])
    ap.add_argument("--speeds", nargs="+", type=float, default=[0.5])
    ap.add_argument("--los", choices=["off", "on", "both"], default="off")
    ap.add_argument("--planner", default="GridSearch")
    ap.add_argument("--modes", nargs="+", default=["off", "auto"], choices=["off", "on", "auto"],
                    help="CheckResetConfig.escape values run side by side (auto: the default)")
    ap.add_argument("--limit", type=float, default=3.0, help="step limit over the static shortest path")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--rows", default=None,
                    help="append one CSV row per episode (kind, width, speed, los, escape, seed, collisions, "
                         "cornered, reached, checks, steps, steps/shortest, wall s, failed plans, fallback steps)")
    args = ap.parse_args(argv)
    logging.getLogger("ompl_checkreset").setLevel(logging.ERROR)
    a, b = (int(x) for x in args.seeds.split(":"))
    seeds = range(a, b)
    los_modes = {"off": [False], "on": [True], "both": [False, True]}[args.los]
    print(f"planner {args.planner}, seeds {a}:{b} ({len(seeds)} per configuration and mode)")
    print(f"kind width speed los escape | n coll cornered reached(<= {args.limit:g}x shortest) within-1.5x "
          "checks(median) | median steps/straight, steps/shortest (inf: not arrived) | wall s")
    for kind in args.kinds:
        for width in args.widths:
            for speed in args.speeds:
                for los in los_modes:
                    limit = args.limit
                    for escape in args.modes:
                        jobs = [(kind, width, speed, los, s, limit, args.planner, escape) for s in seeds]
                        pool = ProcessPoolExecutor(args.jobs) if args.jobs > 1 else None
                        done = (pool.map(episode, *zip(*jobs, strict=True)) if pool
                                else (episode(*j) for j in jobs))
                        rows = []
                        for x in done:  # each row written as it comes, so a long run can be read while it runs
                            rows.append(x)
                            if args.rows:
                                with open(args.rows, "a", newline="") as f:
                                    csv.writer(f).writerow([kind, width, speed, int(los), escape, x[7], x[0], x[1],
                                                            int(x[2]), x[3], x[8], f"{x[5]:.4f}", f"{x[6]:.1f}",
                                                            x[9], x[10]])
                        if pool:
                            pool.shutdown()
                        reached = [x for x in rows if x[2]]
                        within = sum(1 for x in rows if x[5] <= 1.5)
                        print(f"{kind} {width} {speed:g} {'on' if los else 'off'} {escape:>3} | {len(rows)} "
                              f"{sum(x[0] for x in rows)} {sum(x[1] for x in rows)} {len(reached)}/{len(rows)} "
                              f"{within}/{len(rows)} "
                              f"{statistics.median(x[3] for x in rows):g} {_median(rows, 4):.2f} "
                              f"{_median(rows, 5):.2f} "
                              f"{sum(x[6] for x in rows):.0f}", flush=True)


if __name__ == "__main__":
    main()
