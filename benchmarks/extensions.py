"""The paper's extensions, each against the plain `paper` preset on the same seeds.

Usage: python benchmarks/extensions.py [--seeds 200] [--jobs 2] [--plot docs/img/extensions.png] [--csv FILE]

Every configuration runs check-and-reset with RRTConnect on seeds 0..N-1 of
`paper` (500 x 500, 50 random-walk obstacles at half the robot's speed,
square footprints), changing one thing:

- sensor range 40 / 80 cells (never-seen obstacles tracked as a region);
- obstacles of their own radius in [0.3, 1.5] and speed bound in [0.1, 0.5];
- risk-bounded footprints, eps = 1e-3 (discs; the worst case's disc is
  `default`, also listed);
- the Kalman early warning.

Prints one markdown table: reached, collisions, unsafe steps, checks, path
length and steps (mean with a 95 % Student-t half-width), and draws checks per
run as a bar chart. A crash in one episode is reported in its row, not lost.
"""

from __future__ import annotations

import argparse
import traceback
from concurrent.futures import ProcessPoolExecutor

import ompl_checkreset as ocr
from ompl_checkreset.bench.report import mean_ci, write_rows

# (label, preset, scenario overrides, CheckResetConfig kwargs)
CONFIGS = (
    ("paper (plain)", "paper", {}, {}),
    ("default (disc footprints)", "default", {}, {}),
    ("sensor range 80", "paper", {"sensor_range": 80.0}, {}),
    ("sensor range 40", "paper", {"sensor_range": 40.0}, {}),
    ("own radius and speed", "paper", {"obstacle_radius_range": (0.3, 1.5), "obstacle_speed_range": (0.1, 0.5)}, {}),
    ("risk footprints, eps 1e-3", "paper", {"footprint": "risk", "risk_eps": 1e-3}, {}),
    ("Kalman early warning", "paper", {}, {"kalman": True}),
)


def one(job: tuple[int, int]) -> dict:
    ci, seed = job
    label, preset, changes, loop = CONFIGS[ci]
    row = {"config": label, "seed": seed}
    try:
        r = ocr.run_episode(ocr.preset(preset, seed=seed, **changes), policy_config=ocr.CheckResetConfig(**loop))
    except Exception as exc:  # noqa: BLE001 (one bad episode must not lose the others)
        row["error"] = f"{type(exc).__name__}: {exc}"
        traceback.print_exc()
        return row
    s = r.summary()
    row.update(reached=r.reached_goal, collisions=r.collisions, unsafe=s["unsafe_steps"], checks=r.checks,
               early=s["early_checks"], path=r.path_length, steps=r.steps)
    return row


def _fmt(values: list[float], digits: int = 2) -> str:
    m, h = mean_ci(values)
    return f"{m:.{digits}f} ± {h:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--configs", default=",".join(str(i) for i in range(len(CONFIGS))),
                    help="comma-separated indices into CONFIGS (default: all)")
    ap.add_argument("--plot", help="write a bar chart of checks per run here (PNG)")
    ap.add_argument("--csv", help="write one row per episode here")
    args = ap.parse_args(argv)
    chosen = [int(i) for i in args.configs.split(",")]
    jobs = [(ci, s) for ci in chosen for s in range(args.seeds)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs, chunksize=4))
    if args.csv:
        write_rows(rows, args.csv)
    print(f"seeds 0..{args.seeds - 1}, RRTConnect, check-and-reset\n")
    print("| configuration | reached | collisions | unsafe steps | checks per run | path length | steps | errors |")
    print("|---|---|---|---|---|---|---|---|")
    bars = []
    for ci in chosen:
        label = CONFIGS[ci][0]
        ok = [r for r in rows if r["config"] == label and "error" not in r]
        errors = sum(1 for r in rows if r["config"] == label and "error" in r)
        if not ok:
            print(f"| {label} | 0/{args.seeds} | - | - | - | - | - | {errors} |")
            continue
        checks = [r["checks"] for r in ok]
        bars.append((label, *mean_ci(checks)))
        print(f"| {label} | {sum(r['reached'] for r in ok)}/{len(ok)} | {sum(r['collisions'] for r in ok)} "
              f"| {sum(r['unsafe'] for r in ok)} | {_fmt(checks)} | {_fmt([r['path'] for r in ok], 1)} "
              f"| {_fmt([r['steps'] for r in ok], 1)} | {errors} |")
    if args.plot and bars:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 0.5 * len(bars) + 1.2))
        y = range(len(bars))
        ax.barh(list(y), [b[1] for b in bars], xerr=[b[2] for b in bars], color="#4a7fb5", capsize=3)
        ax.set_yticks(list(y), [b[0] for b in bars])
        ax.invert_yaxis()
        ax.set_xlabel(f"checks per run (mean, 95 % CI; {args.seeds} seeds)")
        ax.set_title("The paper's extensions on the paper's world")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
