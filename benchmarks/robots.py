"""A car, a Reeds-Shepp car or a differential drive beside the disc robot, seed by seed, in one run.

    python benchmarks/robots.py --preset paper --robot car --seeds 100:120 --turning-radius 5
    python benchmarks/robots.py --preset dense --robot diff-drive --planner GridSearch,SST --seeds 300:320
    python benchmarks/robots.py --preset dense --robot diff-drive --max-turn-rate 0.5 --escapes off,auto,4

For every seed: the disc robot, then the curved robot with each planner of ``--planner`` (default: the
model's own default) on the same world (the obstacles' stream does not depend on the robot or the
planner), then the ratios the issue's targets name: reached, audited collisions (and the cornered steps
behind them), checks and path length over the disc's, the planning time per replan (wall clock, and
for the curve planners CPU time, which other jobs on the machine do not inflate), and the steps that
break the robot's model (kinematics.violations on the trace). ``--escapes`` runs each planner with each
escape setting side by side: ``off``, ``on``, ``auto`` (the default) or a horizon in steps (on, that deep).
Ratios, not seconds, are what compare on a shared machine; every variant runs seed by seed in the same
process.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import ompl_checkreset as ocr
from ompl_checkreset.kinematics import violations
from ompl_checkreset.policies import CheckResetConfig, curved

_cpu: list[float] = []


def _timed_se2(solve):
    """``solve_se2`` that also logs each solve's CPU time (thread time): on a shared machine the wall
    clock of ``planning_times_s`` counts the other jobs too."""
    def timed(*args, **kwargs):
        t = time.thread_time()
        out = solve(*args, **kwargs)
        _cpu.append(time.thread_time() - t)
        return out
    return timed


curved.solve_se2 = _timed_se2(curved.solve_se2)


def escape_config(v: str) -> CheckResetConfig:
    """``off``, ``on``, ``auto`` or a horizon (escapes on, that many steps)."""
    return CheckResetConfig(escape=v) if v in ("off", "on", "auto") else CheckResetConfig(escape="on",
                                                                                          escape_horizon=int(v))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--robot", default="car", choices=["car", "reeds-shepp", "diff-drive"])
    ap.add_argument("--turning-radius", type=float, default=5.0)
    ap.add_argument("--max-turn-rate", type=float, default=1.0)
    ap.add_argument("--planner", default=None, help="comma-separated registry planners (default: the model's)")
    ap.add_argument("--seeds", default="100:110", help="A:B, seeds A to B - 1")
    ap.add_argument("--escapes", default="auto", help="comma-separated: off, on, auto or a horizon in steps")
    args = ap.parse_args()
    a, b = (int(x) for x in args.seeds.split(":"))
    planners = args.planner.split(",") if args.planner else [None]
    variants = [(p, e) for p in planners for e in args.escapes.split(",")]
    configs = {e: escape_config(e) for e in args.escapes.split(",")}
    rows: dict[tuple[str | None, str], list] = {v: [] for v in variants}
    print("planner escapes seed reached collisions cornered checks/disc path/disc replan_p50_ms violations "
          "replan_p50_cpu_ms")
    for seed in range(a, b):
        d = ocr.run_episode(ocr.preset(args.preset, seed=seed))
        for planner, esc in variants:
            sc = ocr.preset(args.preset, seed=seed, robot_model=args.robot, turning_radius=args.turning_radius,
                            max_turn_rate=args.max_turn_rate)
            _cpu.clear()
            r = ocr.run_episode(sc, planner, policy_config=configs[esc])
            bad = violations(sc.motion_model, np.column_stack([r.trace.robot, r.trace.robot_heading]), sc.dt)
            row = (r.outcome.name == "REACHED", r.collisions, r.unsafe_steps, r.checks / max(d.checks, 1),
                   r.path_length / d.path_length, 1000 * float(np.median(r.planning_times_s)), len(bad),
                   1000 * float(np.median(_cpu)) if _cpu else float("nan"))
            rows[(planner, esc)].append(row)
            print(r.planner, esc, seed, *(f"{v:.3f}" if isinstance(v, float) else v for v in row), flush=True)
    what = f"W={args.max_turn_rate:g}" if args.robot == "diff-drive" else f"R={args.turning_radius:g}"
    print()
    for (planner, esc), got in rows.items():
        x = np.array(got, dtype=float)
        print(f"{args.preset}, {args.robot} {what}, planner {planner or 'default'}, escapes {esc}, {len(x)} seeds: "
              f"reached "
              f"{int(x[:, 0].sum())}/{len(x)}, collisions {int(x[:, 1].sum())} (episodes with cornered steps: "
              f"{int((x[:, 2] > 0).sum())}), checks / disc median {np.median(x[:, 3]):.2f}, path / disc median "
              f"{np.median(x[:, 4]):.3f} (max {x[:, 4].max():.3f}), replan p50 median {np.median(x[:, 5]):.1f} ms "
              f"wall, {np.median(x[:, 7]):.1f} ms CPU (curve planners), steps breaking the model {int(x[:, 6].sum())}")


if __name__ == "__main__":
    main()
