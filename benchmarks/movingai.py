"""Moving AI at its own rules: generated maps of the benchmark's families, their .scen problems, solved.

Maps in the families of the Moving AI benchmark (https://movingai.com/benchmarks/grids.html), generated
here (the benchmark's own files are not shipped): rooms with 1-cell doors, mazes with 1-, 2- and 4-cell
corridors, random 20 % obstacles, a street-like city map. Each is written as a ``.map`` and a ``.scen``
with 20 problems spread over the buckets; a problem's optimal length is the octile grid agent's
(8-connected, no corner cutting, diagonal sqrt 2), computed here by an exact A*
(``planners.grid_search.grid_path(..., exact=True)``), and its bucket is ``floor(optimal / 4)`` as in the
benchmark. Then ``ompl-checkreset bench --scen`` (``bench.scen_scenarios`` + ``sweep``) runs every problem
with a robot of radius 0.35, with 0 and with 10 moving obstacles at speed 0.3, with GridSearch (every
problem) and RRTConnect (every 4th: it takes tens of seconds in the 1-cell passages); the table:
accepted, reached, collisions, path over optimal (median, p90), wall time per episode (median).

    python benchmarks/movingai.py                 # writes out/movingai/, prints the table
    python benchmarks/movingai.py --quick         # 5 problems per map, GridSearch only
    python benchmarks/movingai.py --map-seed 1 --planners GridSearch --obstacles 10   # other maps
    python benchmarks/movingai.py --write-test-data   # the small maps of tests/data/movingai/

Times are medians measured side by side in one run on a shared machine; compare them, do not quote them.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ompl_checkreset import maps  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "out" / "movingai"  # /out/ is git-ignored
# Steps per problem. In a 1-cell maze an obstacle random-walking in the only corridor to the goal cannot
# be passed, only waited out: at 2000 steps 3 of 120 problems were cut off that way (each arrives, with
# 0 collisions, within 6500 steps).
MAX_STEPS = 10_000
TEST_DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai"


# -- maps ---------------------------------------------------------------------------


def random_map(w: int, h: int, seed: int, density: float = 0.2) -> np.ndarray:
    return np.random.default_rng(seed).random((h, w)) < density


def street_map(w: int, h: int, seed: int) -> np.ndarray:
    """A city: buildings (blocked blocks) between streets 1 to 4 cells wide, some blocks split by alleys."""
    rng = np.random.default_rng(seed)
    m = np.ones((h, w), dtype=bool)
    for axis, side in ((0, h), (1, w)):
        pos = 0
        while pos < side:
            width = int(rng.integers(1, 5))
            sl = slice(pos, min(pos + width, side))
            if axis == 0:
                m[sl, :] = False
            else:
                m[:, sl] = False
            pos += width + int(rng.integers(6, 14))
    # Alleys of one cell through some blocks, and a few plazas.
    for _ in range(w * h // 400):
        y, x = int(rng.integers(0, h)), int(rng.integers(0, w))
        if rng.random() < 0.5:
            m[y, x : x + int(rng.integers(3, 12))] = False
        else:
            m[y : y + int(rng.integers(3, 12)), x] = False
    for _ in range(3):
        y, x = int(rng.integers(0, h - 6)), int(rng.integers(0, w - 6))
        m[y : y + 6, x : x + 6] = False
    return m


def families(size: int, seed: int = 0) -> dict[str, np.ndarray]:
    return {
        f"rooms_door1_{size}": maps.rooms(size, size, seed, room=8, door=1, extra_doors=0.3),
        f"maze_c1_{size}": maps.maze(size, size, seed, corridor=1, wall=1),
        f"maze_c2_{size}": maps.maze(size, size, seed, corridor=2, wall=1),
        f"maze_c4_{size}": maps.maze(size, size, seed, corridor=4, wall=1),
        f"random20_{size}": random_map(size, size, seed),
        f"street_{size}": street_map(size, size, seed),
    }


# -- the octile optimum and the problems ------------------------------------------------


def octile_optimum(blocked: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> float:
    """The Moving AI agent's optimal length from cell ``s`` to cell ``g`` (``(x, y)``), inf if none."""
    from ompl_checkreset.planners.grid_search import grid_path

    _, length = grid_path(blocked, (s[1], s[0]), (g[1], g[0]), exact=True)
    return length


def make_problems(blocked: np.ndarray, n: int, seed: int) -> list[tuple[int, tuple[int, int], tuple[int, int], float]]:
    """``n`` problems ``(bucket, start, goal, optimal)`` between free cells of the largest 8-connected
    component, spread over the buckets (round robin from the shortest)."""
    from scipy import ndimage

    labels, k = ndimage.label(~blocked, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    cells = np.argwhere(labels == int(np.argmax(sizes)))
    rng = np.random.default_rng(seed)
    by_bucket: dict[int, list] = {}
    for _ in range(40 * n):
        a, b = cells[rng.choice(len(cells), 2, replace=False)]
        s, g = (int(a[1]), int(a[0])), (int(b[1]), int(b[0]))
        opt = octile_optimum(blocked, s, g)
        if math.isfinite(opt) and opt > 0:
            by_bucket.setdefault(int(opt // 4), []).append((int(opt // 4), s, g, opt))
    out = []
    buckets = sorted(by_bucket)
    while len(out) < n and any(by_bucket.values()):
        for b in buckets:
            if by_bucket[b] and len(out) < n:
                out.append(by_bucket[b].pop())
    return sorted(out)


def write_map(path: Path, blocked: np.ndarray) -> None:
    h, w = blocked.shape
    rows = ["".join("@" if c else "." for c in row) for row in blocked]
    path.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n")


def write_scen(path: Path, map_name: str, blocked: np.ndarray, problems) -> None:
    h, w = blocked.shape
    lines = ["version 1"]
    for bucket, (sx, sy), (gx, gy), opt in problems:
        lines.append(f"{bucket}\t{map_name}\t{w}\t{h}\t{sx}\t{sy}\t{gx}\t{gy}\t{opt:.8f}")
    path.write_text("\n".join(lines) + "\n")


def write_set(folder: Path, size: int, per_map: int, seed: int = 0) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    scens = []
    for name, m in families(size, seed).items():
        write_map(folder / f"{name}.map", m)
        write_scen(folder / f"{name}.map.scen", f"{name}.map", m, make_problems(m, per_map, seed))
        scens.append(folder / f"{name}.map.scen")
    return scens


# -- the runs ---------------------------------------------------------------------------


def run(scens: list[Path], planners: list[str], obstacle_counts: list[int], jobs: int, radius: float,
        timeout_s: float) -> list[dict]:
    from ompl_checkreset.bench import scen_scenarios, sweep

    rows = []
    for scen in scens:
        for count in obstacle_counts:
            over = dict(robot_radius=radius, obstacle_count=count, obstacle_speed=0.3, max_steps=MAX_STEPS)
            if count:
                over["spawn_clearance"] = 2.0
            scs = scen_scenarios(scen, overrides=over)
            # Each sweep in its own folder: a second run resumes (finished rows are kept).
            folder = scen.parent / "runs" / f"{scen.name}-{count}"
            print(f"{scen.name}, {count} obstacles", file=sys.stderr, flush=True)
            for planner in planners:
                # The sampling planner on every 4th problem (still every bucket range): it is slow in
                # the 1-cell passages (tens of seconds per episode).
                mine = scs if planner == "GridSearch" else scs[::4]
                for r in sweep(planner, "check-and-reset", mine, "0", jobs=jobs, timeout_s=timeout_s, out=folder):
                    r = dict(r, map=scen.name.removesuffix(".map.scen"), obstacles=count)
                    rows.append(r)
    return rows


def table(rows: list[dict]) -> str:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["map"], r["obstacles"], r["planner"]), []).append(r)
    out = ["| map | moving obstacles | planner | problems | accepted | reached | collisions | path / optimal "
           "median | p90 | wall time per episode, median (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    total = {}
    for (name, count, planner), g in sorted(groups.items()):
        ok = [r for r in g if r["status"] == "ok"]
        accepted = sum(r["status"] != "error" for r in g)
        reached = sum(bool(r["reached_goal"]) for r in ok)
        coll = sum(r["collisions"] for r in ok)
        ratios = [r["path_over_optimal"] for r in ok if r["path_over_optimal"] is not None]
        wall = [r["wall_time_s"] for r in ok]
        t = total.setdefault((count, planner), [0, 0, 0, 0, []])
        t[0] += len(g)
        t[1] += accepted
        t[2] += reached
        t[3] += coll
        t[4] += ratios
        out.append(f"| {name} | {count} | {planner} | {len(g)} | {accepted} | {reached} | {coll} | "
                   f"{_q(ratios, 50)} | {_q(ratios, 90)} | {_q(wall, 50, 2)} |")
    for (count, planner), (n, acc, rea, coll, ratios) in sorted(total.items()):
        out.append(f"| **all** | {count} | {planner} | {n} | {acc} | {rea} | {coll} | {_q(ratios, 50)} | "
                   f"{_q(ratios, 90)} | |")
    errors = sorted({r["error"] for r in rows if r["status"] != "ok"})
    if errors:
        out += ["", "Not accepted or not finished:"] + [f"- {e}" for e in errors[:20]]
    return "\n".join(out)


def _q(values: list[float], q: float, digits: int = 3) -> str:
    return f"{np.percentile(values, q):.{digits}f}" if values else "-"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--per-map", type=int, default=20)
    ap.add_argument("--quick", action="store_true", help="5 problems per map, GridSearch only")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--radius", type=float, default=0.35)
    ap.add_argument("--timeout", type=float, default=300.0, help="per episode, s (past it: not reached)")
    ap.add_argument("--map-seed", type=int, default=0, help="seed of the generated maps and problems (0: the table's)")
    ap.add_argument("--planners", default=None, help="comma-separated (default GridSearch,RRTConnect)")
    ap.add_argument("--obstacles", default="0,10", help="comma-separated moving obstacle counts")
    ap.add_argument("--write-test-data", action="store_true", help="write the small maps of tests/data/movingai")
    args = ap.parse_args()
    if args.write_test_data:
        for p in write_set(TEST_DATA, 24, 6, seed=1):
            print(p)
        return 0
    per_map = 5 if args.quick else args.per_map
    # The same maps and problems every time (seeded); another map seed in a folder of its own.
    out = OUT if args.map_seed == 0 else OUT.parent / f"movingai-seed{args.map_seed}"
    scens = write_set(out, args.size, per_map, args.map_seed)
    planners = ["GridSearch"] if args.quick else ["GridSearch", "RRTConnect"]
    if args.planners:
        planners = args.planners.split(",")
    counts = [int(c) for c in args.obstacles.split(",")]
    rows = run(scens, planners, counts, args.jobs, args.radius, args.timeout)
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
