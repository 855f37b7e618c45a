"""Every planner of the registry side by side on the same seeds, the Python planners' targets.

Usage::

    python benchmarks/planners_python.py [--seeds 100:110] [--jobs 2] [--docs docs] [--quick]

Three parts, all in one run, every configuration on the same seeds (the same
obstacle motion: a run is a pure function of its scenario and seed):

1. ``paper`` and ``dense``: every planner the registry does not mark as
   crashing, in (x, y) with the scenario's footprints; then the space-time
   rows: ``SafeInterval`` and ``RRT`` with ``--planning space-time``, with the
   scenario's worst-case footprints and with ``risk`` footprints.
2. Moving AI-style maps (each map's own octile optimum, 8-connected without
   corner cutting, computed here by Dijkstra over its cells, stands for the
   ``.scen`` column): ``tests/data/maps/arena.map`` and generated maps of the
   benchmark's families (a maze with 4-cell corridors, rooms with 3-cell
   doors, 64 x 64), 6 random pairs of free cells each, with 0 and with 6 slow
   obstacles (0.3): path over optimal.
3. GridSearch's time per replan on a 1024 x 1024 world (200 obstacles).

``--candidates``: instead, the search libraries measured for GridSearch, on
the planning rasters of ``paper`` replans (two RRTConnect episodes, seeds 0
and 1, captured from the bridge): tcod (GridSearch's search), SciPy's
``csgraph.dijkstra`` over a cached static 8-connected graph with the blocked
cells' edges masked per replan, and scikit-image's ``MCP_Geometric`` (if
installed; it is not a dependency), each from the start's sub-cell to the
goal's; all in one process, one after the other.

Per configuration: success (reached, no collision), collisions, checks
(median), path over straight line (median), arrival steps over straight-line
steps (median), time per replan (median over all replans of all seeds).
Prints Markdown tables (docs/planners.md, docs/results.md) and writes
``docs/img/planners-python-*.png`` with ``--docs``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MAPS = ROOT / "tests" / "data" / "maps"

# (label, planner, planning mode, footprint override or None)
SPACE_TIME = (
    ("SafeInterval st", "SafeInterval", "space-time", None),
    ("SafeInterval st risk", "SafeInterval", "space-time", "risk"),
    ("RRT st", "RRT", "space-time", None),
    ("RRT st risk", "RRT", "space-time", "risk"),
)


def xy_configs(quick: bool) -> list[tuple[str, str, str, str | None]]:
    from ompl_checkreset.planning import PLANNERS

    names = [n for n, s in PLANNERS.items() if not s.crashes and s.kind == "geometric"]
    if quick:
        names = ["RRTConnect", "RRT", "BITstar", "GridSearch", "SafeInterval", "VoronoiRoadmap"]
    return [(n, n, "xy", None) for n in names]


def episode(job: tuple) -> dict:
    """One episode of a configuration; plain values back (the worker's result is pickled)."""
    kind, label, planner, planning, footprint, scenario, seed, extra = job
    import ompl_checkreset as ocr
    from ompl_checkreset.planning import PlannerConfig
    from ompl_checkreset.policies.check_and_reset import CheckResetConfig

    if kind == "preset":
        sc = ocr.preset(scenario, seed=seed)
    elif kind == "big":
        sc = ocr.preset("paper", seed=seed, name="big-1024", width=1024, height=1024, goal=(1023.5, 1023.5),
                        obstacle_count=200, max_steps=4000)
    else:
        sc = movingai_scenario(extra, seed)
    if footprint is not None:
        sc = sc.replace(footprint=footprint)
    t = time.perf_counter()
    try:
        r = ocr.run_episode(sc, PlannerConfig(planner), policy_config=CheckResetConfig(planning=planning))
    except Exception as e:  # noqa: BLE001 (a row, not a lost run)
        return {"label": label, "scenario": scenario, "seed": seed, "error": f"{type(e).__name__}: {e}"}
    straight_steps = sc.straight_line / (sc.robot_speed * sc.dt)
    return {
        "label": label, "scenario": scenario, "seed": seed, "error": "",
        "success": bool(r.reached_goal and r.collisions == 0), "reached": bool(r.reached_goal),
        "collisions": r.collisions, "checks": r.checks, "path": r.path_length / sc.straight_line,
        "path_length": r.path_length, "arrival": r.steps / straight_steps, "steps": r.steps,
        "replan_s": list(r.planning_times_s), "wall_s": time.perf_counter() - t,
        "optimal": None if extra is None else extra["optimal"], "kind": kind,
    }


# -- Moving AI-style maps ---------------------------------------------------------------------------


def octile_optimum(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """Moving AI's optimal length: 8-connected over free cells, no corner cutting; cells (x, y)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    h, w = blocked.shape
    free = ~blocked
    idx = np.arange(h * w).reshape(h, w)
    src, dst, wt = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = 0, h - dr
        c0, c1 = max(0, -dc), w - max(0, dc)
        a = (slice(r0, r1), slice(c0, c1))
        b = (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))
        ok = free[a] & free[b]
        if dr and dc:
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        src.append(idx[a][ok])
        dst.append(idx[b][ok])
        wt.append(np.full(int(ok.sum()), math.sqrt(2.0) if dr and dc else 1.0))
    g = coo_matrix((np.concatenate(wt), (np.concatenate(src), np.concatenate(dst))), shape=(h * w, h * w)).tocsr()
    return float(dijkstra(g, directed=False, indices=idx[start[1], start[0]])[idx[goal[1], goal[0]]])


def movingai_maps() -> dict[str, np.ndarray]:
    from ompl_checkreset import maps

    return {
        "arena": maps.read_movingai_map(MAPS / "arena.map"),
        "maze-64-64-4": maps.maze(64, 64, 1, corridor=4, wall=1),
        "rooms-64-64": maps.rooms(64, 64, 2, room=12, door=3),
    }


def movingai_jobs(pairs: int, seeds: list[int]) -> list[dict]:
    """Per map, ``pairs`` pairs of free cells the robot can join (far apart), with their optimum."""
    from ompl_checkreset import maps
    from ompl_checkreset.errors import ConfigError

    out = []
    for name, grid in movingai_maps().items():
        rng = np.random.default_rng(len(name))
        free = np.argwhere(~grid)  # (row, col)
        found = 0
        for _ in range(400):
            if found >= pairs:
                break
            (sr, sc_), (gr, gc) = free[rng.integers(len(free), size=2)]
            if math.hypot(gr - sr, gc - sc_) < 0.4 * max(grid.shape):
                continue
            start, goal = (int(sc_), int(sr)), (int(gc), int(gr))
            try:
                maps.check_connected(grid, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5))
            except ConfigError:
                continue
            opt = octile_optimum(grid, start, goal)
            if not math.isfinite(opt):
                continue
            found += 1
            for obstacles in (0, 6):
                out.append({"map": name, "grid": grid, "start": start, "goal": goal, "optimal": opt,
                            "obstacles": obstacles, "pair": found})
    return out


def movingai_scenario(extra: dict, seed: int):
    import ompl_checkreset as ocr

    grid = extra["grid"]
    h, w = grid.shape
    s, g = extra["start"], extra["goal"]
    return ocr.preset("dense", seed=seed).replace(
        name=f"{extra['map']}-{extra['pair']}-{extra['obstacles']}", width=w, height=h, static_map=grid,
        start=(s[0] + 0.5, s[1] + 0.5), goal=(g[0] + 0.5, g[1] + 0.5), obstacle_count=extra["obstacles"],
        obstacle_speed=0.3, spawn_clearance=3.0, max_steps=3000)


# -- tables and plots -------------------------------------------------------------------------------


def median(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return statistics.median(xs) if xs else math.nan


def summarize(rows: list[dict]) -> dict:
    ok = [r for r in rows if not r["error"]]
    replans = [t for r in ok for t in r["replan_s"]]
    return {
        "n": len(rows), "errors": len(rows) - len(ok),
        "success": sum(r["success"] for r in ok), "collisions": sum(r["collisions"] for r in ok),
        "checks": median([r["checks"] for r in ok]), "path": median([r["path"] for r in ok if r["reached"]]),
        "arrival": median([r["arrival"] for r in ok if r["reached"]]),
        "replan_ms": 1000 * statistics.median(replans) if replans else math.nan,
        "replan_p90_ms": 1000 * float(np.percentile(replans, 90)) if replans else math.nan,
        "wall_s": statistics.fmean(r["wall_s"] for r in ok) if ok else math.nan,
    }


def table(rows: list[dict], scenario: str, labels: list[str]) -> list[str]:
    out = [f"`{scenario}`:", "",
           "| planner | planning | success | collisions | checks (median) | path / straight | arrival / straight "
           "| per replan p50 (ms) | p90 (ms) | episode (s) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for label in labels:
        mine = [r for r in rows if r["scenario"] == scenario and r["label"] == label]
        if not mine:
            continue
        s = summarize(mine)
        mode = "space-time" if " st" in label else "xy"
        fp = " risk" if label.endswith("risk") else ""
        name = label.split(" ")[0]
        out.append(f"| {name} | {mode}{fp} | {s['success']}/{s['n']} | {s['collisions']} | {s['checks']:.1f} | "
                   f"{s['path']:.3f} | {s['arrival']:.3f} | {s['replan_ms']:.1f} | {s['replan_p90_ms']:.1f} | "
                   f"{s['wall_s']:.2f} |")
    return out


def movingai_table(rows: list[dict], labels: list[str]) -> list[str]:
    out = ["| planner | obstacles | reached | collisions | path / optimal, median | p90 | max | "
           "per replan p50 (ms) |", "|---|---|---|---|---|---|---|---|"]
    for label in labels:
        for n_obs in (0, 6):
            mine = [r for r in rows if r["label"] == label and r["scenario"].endswith(f"-{n_obs}")]
            if not mine:
                continue
            ok = [r for r in mine if not r["error"]]
            ratios = [r["path_length"] / r["optimal"] for r in ok if r["reached"]]
            replans = [t for r in ok for t in r["replan_s"]]
            p = ((statistics.median(ratios), float(np.percentile(ratios, 90)), max(ratios)) if ratios
                 else (math.nan,) * 3)
            out.append(f"| {label} | {n_obs} | {sum(r['reached'] for r in ok)}/{len(mine)} | "
                       f"{sum(r['collisions'] for r in ok)} | {p[0]:.3f} | {p[1]:.3f} | {p[2]:.3f} | "
                       f"{1000 * statistics.median(replans):.1f} |")
    return out


def plot(rows: list[dict], labels: list[str], path: Path) -> None:
    from matplotlib.figure import Figure

    metrics = (("arrival", "arrival / straight-line steps"), ("checks", "checks"), ("replan_ms", "per replan p50 (ms)"))
    fig = Figure(figsize=(15, 8), layout="constrained")
    axes = fig.subplots(2, 3)
    for i, scenario in enumerate(("paper", "dense")):
        present = [lb for lb in labels if any(r["scenario"] == scenario and r["label"] == lb for r in rows)]
        sums = {lb: summarize([r for r in rows if r["scenario"] == scenario and r["label"] == lb]) for lb in present}
        for j, (key, title) in enumerate(metrics):
            ax = axes[i, j]
            vals = [sums[lb][key] for lb in present]
            colors = ["tab:orange" if lb.split(" ")[0] in ("GridSearch", "SafeInterval", "VoronoiRoadmap")
                      else "tab:blue" for lb in present]
            ax.barh(range(len(present)), vals, color=colors)
            ax.set_yticks(range(len(present)), present, fontsize=7)
            ax.invert_yaxis()
            if key == "replan_ms":
                ax.set_xscale("log")
            elif key == "arrival":
                ax.set_xlim(0.9, max(1.3, max(vals) * 1.02))
                ax.axvline(1.0, color="grey", lw=0.8)
            ax.set_title(f"{scenario}: {title}", fontsize=9)
    fig.suptitle("Every registry planner on the same seeds (orange: written in Python); medians", fontsize=10)
    fig.savefig(path, dpi=110)


def capture_paper_problems() -> list[tuple[np.ndarray, tuple[int, int], tuple[int, int]]]:
    """(raster, start cell, goal cell) of every replan of two `paper` episodes (RRTConnect)."""
    import ompl_checkreset as ocr
    from ompl_checkreset import planning
    from ompl_checkreset.policies import replanning

    out = []
    orig = planning.solve

    def spy(problem, config, seed):
        k = problem.cells_per_unit
        b = problem.blocked.copy()
        s = (int(problem.start[1] * k), int(problem.start[0] * k))
        g = (int(problem.goal[1] * k), int(problem.goal[0] * k))
        b[s] = b[g] = False
        out.append((b, s, g))
        return orig(problem, config, seed)

    replanning.solve = spy
    try:
        for seed in (0, 1):
            ocr.run_episode(ocr.preset("paper", seed=seed))
    finally:
        replanning.solve = orig
    return out


def candidates() -> None:
    """Time the search libraries on the captured rasters (module docstring)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from ompl_checkreset.planners.grid_search import grid_path

    problems = capture_paper_problems()
    rows, cols = problems[0][0].shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, wt = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, rows - dr), slice(max(0, -dc), cols - max(0, dc)))
        b = (slice(dr, rows), slice(max(0, dc), cols + min(0, dc)))
        src.append(idx[a].ravel())
        dst.append(idx[b].ravel())
        wt.append(np.full(idx[a].size, math.sqrt(2.0) if dr and dc else 1.0))
    src, dst, wt = np.concatenate(src), np.concatenate(dst), np.concatenate(wt)
    sr, sc_ = np.divmod(src, cols)
    dr_, dc_ = np.divmod(dst, cols)
    diag = (sr != dr_) & (sc_ != dc_)
    corner_a, corner_b = sr * cols + dc_, dr_ * cols + sc_  # the two orthogonal neighbours of a diagonal

    def scipy_search(blocked, s, g):
        flat = blocked.ravel()
        ok = ~flat[src] & ~flat[dst] & (~diag | (~flat[corner_a] & ~flat[corner_b]))
        graph = csr_matrix((wt[ok], (src[ok], dst[ok])), shape=(rows * cols, rows * cols))
        return float(dijkstra(graph, directed=False, indices=idx[s])[idx[g]])

    def tcod_search(blocked, s, g):
        return grid_path(blocked, s, g)[1]

    searches = [("tcod (GridSearch)", tcod_search), ("scipy csgraph.dijkstra, cached graph", scipy_search)]
    try:
        from skimage.graph import MCP_Geometric

        def skimage_search(blocked, s, g):
            m = MCP_Geometric(np.where(blocked, np.inf, 1.0), fully_connected=True)
            cum, _ = m.find_costs([s], [g])
            return float(cum[g])

        searches.append(("skimage MCP_Geometric", skimage_search))
    except ImportError:
        print("scikit-image not installed: MCP_Geometric left out", file=sys.stderr)
    tcod_search(*problems[0])  # tcod's import and the reused searcher, once
    print(f"{len(problems)} replans of `paper` (rasters {rows} x {cols}), one search each:\n")
    print("| search | per search p50 (ms) | p90 (ms) | length / tcod's (median) |")
    print("|---|---|---|---|")
    ref = [tcod_search(*p) for p in problems]
    for name, fn in searches:
        times, ratio = [], []
        for p, want in zip(problems, ref, strict=True):
            t = time.perf_counter()
            length = fn(*p)
            times.append(time.perf_counter() - t)
            ratio.append(length / want if want > 0 else 1.0)
        print(f"| {name} | {1000 * statistics.median(times):.1f} | {1000 * float(np.percentile(times, 90)):.1f} | "
              f"{statistics.median(ratio):.4f} |")


def parse_seeds(text: str) -> list[int]:
    if ":" in text:
        a, b = text.split(":")
        return list(range(int(a), int(b)))
    return [int(x) for x in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="100:110", help="episode seeds, e.g. 100:110 (not those tuned on)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--pairs", type=int, default=6, help="start-goal pairs per Moving AI-style map")
    p.add_argument("--big-seeds", type=int, default=2, help="seeds of the 1024 x 1024 world (0: skip)")
    p.add_argument("--quick", action="store_true", help="a few planners only")
    p.add_argument("--docs", help="write the plot into DOCS/img/")
    p.add_argument("--save", help="write the rows and jobs' keys to this JSON file")
    p.add_argument("--load", help="report rows saved by --save instead of running")
    p.add_argument("--candidates", action="store_true", help="time the search libraries instead (docstring)")
    args = p.parse_args(argv)
    if args.candidates:
        candidates()
        return 0
    seeds = parse_seeds(args.seeds)
    xy = xy_configs(args.quick)
    labels = [c[0] for c in xy] + [c[0] for c in SPACE_TIME]
    jobs = [("preset", *c, scenario, seed, None) for scenario in ("paper", "dense") for c in xy + list(SPACE_TIME)
            for seed in seeds]
    mai_labels = ["RRTConnect", "GridSearch", "VoronoiRoadmap", "BITstar"]
    mai = [] if args.load else movingai_jobs(args.pairs, seeds)
    jobs += [("movingai", lb, lb, "xy", None, f"{m['map']}-{m['pair']}-{m['obstacles']}", seeds[0], m)
             for lb in mai_labels for m in mai]
    jobs += [("big", "GridSearch", "GridSearch", "xy", None, "big-1024", seed, None)
             for seed in seeds[: args.big_seeds]]
    # Slow configurations first, so the pool does not end on one long straggler.
    slow = ("RRTstar", "InformedRRTstar", "SORRTstar", "PRMstar", "FMT")
    jobs.sort(key=lambda j: (j[2] not in slow and j[0] != "big"))
    t0 = time.perf_counter()
    if args.load:
        saved = json.loads(Path(args.load).read_text())
        rows, kinds = saved["rows"], saved["kinds"]
    else:
        print(f"{len(jobs)} episodes, seeds {seeds[0]}..{seeds[-1]}, {args.jobs} workers", file=sys.stderr)
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(episode, jobs, chunksize=1))
        kinds = [j[0] for j in jobs]
        print(f"done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        if args.save:
            Path(args.save).write_text(json.dumps({"rows": rows, "kinds": kinds}, default=float))
    for r in rows:
        if r["error"]:
            print(f"  {r['label']} {r['scenario']} seed {r['seed']}: {r['error']}", file=sys.stderr)
    preset_rows = [r for r, kind in zip(rows, kinds, strict=True) if kind == "preset"]
    for scenario in ("paper", "dense"):
        print("\n".join(table(preset_rows, scenario, labels)) + "\n")
    print("Moving AI-style maps (path over each map's octile optimum, reached runs):\n")
    print("\n".join(movingai_table([r for r, kind in zip(rows, kinds, strict=True) if kind == "movingai"],
                                   mai_labels)))
    big = [r for r, kind in zip(rows, kinds, strict=True) if kind == "big" and not r["error"]]
    if big:
        replans = [t for r in big for t in r["replan_s"]]
        print(f"\n1024 x 1024, 200 obstacles, GridSearch: {sum(r['success'] for r in big)}/{len(big)} success, "
              f"per replan p50 {1000 * statistics.median(replans):.1f} ms, p90 "
              f"{1000 * float(np.percentile(replans, 90)):.1f} ms over {len(replans)} replans")
    if args.docs:
        img = Path(args.docs) / "img"
        img.mkdir(parents=True, exist_ok=True)
        plot(preset_rows, labels, img / "planners-python.png")
        print(f"\nwrote {img / 'planners-python.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
