"""Big maps finish: the 1024 x 1024 maze and the 4096 x 4096 open map, measured.

Targets (on the 2-core machine): a generated 1024 x 1024 maze with 40 obstacles reaches its goal in under
60 s with peak memory under 1 GB; a 4096 x 4096 open map with 800 obstacles in under 120 s and 1.5 GB.
Each episode runs in its own process (peak memory is that process's ``ru_maxrss``), the step limit set to
twice the steps of a lower bound of the shortest path (``episode.shortest_path_bound``), so that it can be
met. Also printed: the time to build the scenario (map, default endpoints) and the static planning
representation, and what the first steps cost.

    python benchmarks/big_maps.py                    # both targets, GridSearch
    python benchmarks/big_maps.py --planner RRTConnect --only maze
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "maze": dict(preset="maze", width=1024, height=1024, obstacles=40, target_s=60.0, target_gb=1.0),
    "open": dict(preset="default", width=4096, height=4096, obstacles=800, target_s=120.0, target_gb=1.5),
}


def child(case: str, planner: str, seed: int, cap: int | None = None) -> None:
    sys.path.insert(0, str(ROOT))
    from ompl_checkreset.episode import run_episode, shortest_path_bound
    from ompl_checkreset.planning import PlannerConfig
    from ompl_checkreset.scenario import build_scenario

    c = CASES[case]
    t0 = time.perf_counter()
    sc = build_scenario(c["preset"], overrides=dict(width=c["width"], height=c["height"],
                                                    obstacle_count=c["obstacles"], seed=seed))
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    bound = shortest_path_bound(sc, sc.start, sc.goal, PlannerConfig(planner).margin)
    t_bound = time.perf_counter() - t1
    steps = max(sc.steps_needed(bound) * 2, 100)
    from ompl_checkreset.limits import MAX_OBSTACLE_STEPS, MAX_STEPS

    sc = sc.replace(max_steps=min(steps, MAX_STEPS, MAX_OBSTACLE_STEPS // max(1, sc.obstacle_count)))
    needed = sc.max_steps
    if cap is not None:
        sc = sc.replace(max_steps=min(sc.max_steps, cap))  # a sample of the steps: their cost, extrapolated
    t2 = time.perf_counter()
    r = run_episode(sc, planner)
    t_run = time.perf_counter() - t2
    peak_gb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    extra = dict(checks=r.checks, **horizon_counts(sc, r))
    if case == "maze" and planner == "GridSearch":
        extra.update(replan_ratio(sc, r))
    print(json.dumps(dict(case=case, planner=planner, seed=seed, reached=r.reached_goal, steps=r.steps,
                          max_steps=sc.max_steps, collisions=r.collisions, shortest_bound=round(bound, 1),
                          path=round(r.path_length, 1), failed_plans=r.failed_plans, replans=r.replans,
                          build_s=round(t_build, 2), bound_s=round(t_bound, 2), run_s=round(t_run, 1),
                          total_s=round(t_build + t_bound + t_run, 1), peak_gb=round(peak_gb, 2),
                          step_limit_needed=needed, per_step_s=round(t_run / max(1, r.steps), 4), **extra)))


def horizon_counts(sc, result) -> dict:
    """Plans that end short of the goal (horizon plans, planners/route_field.py) and how many of them the
    robot followed to their end (the next plan made at the step the horizon plan ends)."""
    import numpy as np

    tr = result.trace
    off, pts, times, steps = tr.plan_offsets, tr.plan_points, tr.plan_times, tr.plan_steps
    goal = np.asarray(sc.goal, dtype=float)
    short = [i for i in range(len(steps)) if np.hypot(*(pts[off[i + 1] - 1] - goal)) > sc.goal_tolerance + 1e-9]
    ends = sum(1 for i in short if i + 1 < len(steps)
               and steps[i + 1] >= round(times[off[i + 1] - 1] / sc.dt))
    return dict(horizon_plans=len(short), horizon_ends_reached=ends)


def replan_ratio(sc, result, repeats: int = 3) -> dict:
    """One replan's search both ways, side by side in this process: GridSearch on the whole raster (the
    path before planners/route_field.py) and on the cached static cost-to-go, from the same points of the
    episode's path against the footprints of obstacles placed near them (median of ``repeats`` each)."""
    import numpy as np

    from ompl_checkreset.planners import route_field
    from ompl_checkreset.planners.common import grid_box
    from ompl_checkreset.planners.grid_search import MARGIN_CELLS, plan_on_raster
    from ompl_checkreset.planning import PlannerConfig
    from ompl_checkreset.static_planning import static_planning

    k = 2
    r = sc.inner_radius
    walls = static_planning(sc.blocked, r, PlannerConfig("GridSearch").margin, k).raster
    box = grid_box(k, np.zeros(2), np.array([r, r]), np.array([sc.width - r, sc.height - r]))
    xy = np.asarray(result.trace.robot)
    rows, cols = walls.shape
    yy, xx = np.ogrid[0:rows, 0:cols]
    times = {"whole": [], "field": []}
    builds = route_field.RouteField.builds
    for i in np.linspace(0, max(0, len(xy) - 50), repeats).astype(int):
        start = xy[i]
        blocked = walls.copy()
        c = xy[min(i + 40, len(xy) - 1)] * k  # a footprint of radius 1.2 cells on the path ahead
        blocked |= (xx + 0.5 - c[0]) ** 2 + (yy + 0.5 - c[1]) ** 2 <= (1.2 * k) ** 2
        for name, lo in (("whole", 2**62), ("field", None)):
            t0 = time.perf_counter()
            plan_on_raster(blocked, k, start, np.asarray(sc.goal, dtype=float), margin=round(MARGIN_CELLS * k),
                           box=box, walls=walls, partial_ok=True, field_min_subcells=lo)
            times[name].append(time.perf_counter() - t0)
    whole, field = float(np.median(times["whole"])), float(np.median(times["field"]))
    return dict(replan_whole_s=round(whole, 3), replan_field_s=round(field, 4), replan_ratio=round(whole / field, 1),
                field_rebuilt=route_field.RouteField.builds - builds)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--planner", default="GridSearch")
    ap.add_argument("--only", choices=list(CASES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, help="run at most this many steps (a sample: the per-step cost)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.planner, args.seed, args.steps)
        return 0
    for case in [args.only] if args.only else list(CASES):
        extra = [] if args.steps is None else ["--steps", str(args.steps)]
        out = subprocess.run([sys.executable, __file__, "--child", case, "--planner", args.planner,
                              "--seed", str(args.seed), *extra], capture_output=True, text=True)
        if out.returncode:
            print(out.stderr[-2000:])
            continue
        row = json.loads(out.stdout.strip().splitlines()[-1])
        c = CASES[case]
        row["meets_target"] = bool(row["reached"] and row["total_s"] < c["target_s"]
                                   and row["peak_gb"] < c["target_gb"])
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
