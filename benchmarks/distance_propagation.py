"""The distance-propagation baseline's cost: old sweep against new, converged field against Dijkstra.

Usage: python benchmarks/distance_propagation.py [--steps 40] [--repeat 5]

Side by side in one run, on what the baseline policy really sees: the
obstacle positions of the first ``--steps`` steps of an episode of ``dense``
(100 x 100, 80 obstacles) and of ``paper`` (500 x 500, 50 obstacles),
recorded from the policy itself:

- per step, the implementation of commit 8ce429a (kept below, ``old_*``)
  against the current one: one Jacobi sweep alone (``jacobi_sweep`` against
  ``Propagator.sweep``, as the policy runs it and with its sparse sweeps
  turned off, "whole-grid only"), and the whole planning step the policy
  times (the barrier layout from the positions, the per-step costs or
  barrier update, the sweep), all from the same field and checked equal bit
  for bit;
- the converged field at t = 0: the old alternating-direction Gauss-Seidel
  passes against ``distance_field`` (Dijkstra: graph, solve, sweep bound),
  also on a 500 x 500 grid with 20 % of cells blocked and on the ``maze``
  preset; and the Jacobi system itself swept from scratch with the new
  sweep until a sweep changes nothing; all checked equal bit for bit.

Times are medians over ``--repeat`` runs (per step: over steps and runs), on
whatever else the machine is doing: run it on an idle machine.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

import ompl_checkreset as ocr
from ompl_checkreset.baselines.distance_propagation import Propagator, distance_field
from ompl_checkreset.policies.distance_propagation import DistancePropagation, DistancePropagationConfig

# ---- the implementation of commit 8ce429a, verbatim ---------------------------------------------------------------

SQRT2 = math.sqrt(2.0)
BARRIER = 1e9
MOVES = [(dr, dc, SQRT2 if dr and dc else 1.0) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def old_shift(a, dr, dc, fill):
    h, w = a.shape
    out = np.full_like(a, fill)
    rs, re = max(0, -dr), min(h, h - dr)
    cs, ce = max(0, -dc), min(w, w - dc)
    out[rs:re, cs:ce] = a[rs + dr : re + dr, cs + dc : ce + dc]
    return out


def old_move_costs(free):
    out = []
    for dr, dc, step in MOVES:
        ok = free & old_shift(free, dr, dc, False)
        if dr and dc:
            ok &= old_shift(free, dr, 0, False) & old_shift(free, 0, dc, False)
        out.append(np.where(ok, step, np.inf))
    return out


def old_jacobi_sweep(values, costs, target_mask):
    h, w = values.shape
    new = np.full_like(values, np.inf)
    for (dr, dc, _), cost in zip(MOVES, costs, strict=True):
        rs, re, cs, ce = max(0, -dr), min(h, h - dr), max(0, -dc), min(w, w - dc)
        cand = values[rs + dr : re + dr, cs + dc : ce + dc] + cost[rs:re, cs:ce]
        np.minimum(new[rs:re, cs:ce], cand, out=new[rs:re, cs:ce])
    new[target_mask] = 0.0
    return new


def old_directional_pass(v, free, axis, reverse):
    if axis == 1:
        return old_directional_pass(v.T, free.T, 0, reverse)
    h = v.shape[0]
    rows = range(h - 2, -1, -1) if reverse else range(1, h)
    d = 1 if reverse else -1
    changed = False
    for r in rows:
        p = r + d
        prev, cur_free, prev_free = v[p], free[r], free[p]
        cand = np.where(prev_free, prev + 1.0, np.inf)
        diag = np.full_like(prev, np.inf)
        ok_l = prev_free[:-1] & prev_free[1:] & cur_free[:-1]
        diag[1:] = np.where(ok_l, prev[:-1] + SQRT2, np.inf)
        ok_r = prev_free[1:] & prev_free[:-1] & cur_free[1:]
        diag[:-1] = np.minimum(diag[:-1], np.where(ok_r, prev[1:] + SQRT2, np.inf))
        best = np.where(cur_free, np.minimum(cand, diag), np.inf)
        better = best < v[r]
        if better.any():
            v[r] = np.where(better, best, v[r])
            changed = True
    return changed


def old_free_now(policy, positions):
    """The old policy's barrier layout, one obstacle at a time."""
    sc = policy.scenario
    free = policy._static_free.copy()
    reach = sc.max_obstacle_radius + sc.robot_radius
    for x, y in positions:
        c0, c1 = max(0, int(x - reach - 1)), min(sc.width, int(x + reach + 1) + 1)
        r0, r1 = max(0, int(y - reach - 1)), min(sc.height, int(y + reach + 1) + 1)
        xs = np.arange(c0, c1) + 0.5
        ys = np.arange(r0, r1) + 0.5
        near = (xs[None, :] - x) ** 2 + (ys[:, None] - y) ** 2 < reach * reach
        free[r0:r1, c0:c1] &= ~near
    gx, gy = policy._goal_cell
    free[gy, gx] |= policy._static_free[gy, gx]
    return free


def old_distance_field(free, targets):
    """The old converged field (alternating Gauss-Seidel passes) and the passes it took."""
    t = np.asarray(targets, dtype=int).reshape(-1, 2)
    target_mask = np.zeros_like(free)
    target_mask[t[:, 1], t[:, 0]] = True
    v = np.full(free.shape, np.inf)
    v[target_mask] = 0.0
    done, changed = 0, True
    while changed:
        changed = False
        for axis, rev in ((0, False), (0, True), (1, False), (1, True)):
            changed |= old_directional_pass(v, free, axis, rev)
        done += 1
    v[~free] = BARRIER
    return v, done


# ---- measurement ---------------------------------------------------------------------------------------------------


def recorded(preset: str, steps: int) -> tuple[DistancePropagation, list[np.ndarray]]:
    """A baseline policy for ``preset`` (seed 0) and the obstacle positions it saw over ``steps`` steps."""
    seen: list[np.ndarray] = []
    original = DistancePropagation._free_now

    def record(self, positions):
        seen.append(np.array(positions, dtype=float))
        return original(self, positions)

    DistancePropagation._free_now = record
    try:
        ocr.run_episode(ocr.preset(preset, seed=0, max_steps=steps), policy="distance-propagation")
    finally:
        DistancePropagation._free_now = original
    return DistancePropagation(ocr.preset(preset, seed=0), DistancePropagationConfig()), seen


def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def step_costs(policy: DistancePropagation, positions: list[np.ndarray], repeat: int) -> dict[str, float]:
    """Median seconds per step, old and new: the sweep alone, and the whole planning step (the barrier
    layout from the obstacles' positions, the barrier update, the sweep: what ``planning_times_s`` times).

    A first pass checks layouts and fields equal bit for bit after every
    step; then each is timed in passes of its own over the whole sequence,
    alternately (so neither evicts the other's buffers from the cache between
    its steps, as nothing does in an episode)."""
    target = policy._target
    goal = policy._goal_cell
    first = policy._free_now(positions[0])
    start, _ = distance_field(first, [goal])
    start = np.where(first, start, np.inf)

    def new_pass(times=None, check=None, sparse_limit=None, key="new"):
        prop = Propagator(target, sparse_limit)
        prop.set_free(first)
        prop.load(start)
        for i, pos in enumerate(positions[1:]):
            t0 = time.perf_counter()
            free = policy._free_now(pos)
            prop.set_free(free)
            t1 = time.perf_counter()
            prop.sweep()
            t2 = time.perf_counter()
            if times is not None:
                times[f"{key} sweep"].append(t2 - t1)
                times[f"{key} step"].append(t2 - t0)
            if check is not None and not (np.array_equal(free, check[i][0])
                                          and np.array_equal(prop.field, check[i][1])):
                raise AssertionError("the new barrier layout or sweep differs from the old")

    def old_pass(times=None):
        v, out = start, []
        for pos in positions[1:]:
            t0 = time.perf_counter()
            free = old_free_now(policy, pos)
            costs = old_move_costs(free)
            t1 = time.perf_counter()
            v = old_jacobi_sweep(v, costs, target)
            t2 = time.perf_counter()
            if times is not None:
                times["old sweep"].append(t2 - t1)
                times["old step"].append(t2 - t0)
            else:
                out.append((free, v))
        return out

    check = old_pass()
    new_pass(check=check)
    new_pass(check=check, sparse_limit=0)
    times: dict[str, list[float]] = {f"{k} {x}": [] for k in ("old", "new", "whole") for x in ("sweep", "step")}
    for _ in range(repeat):
        old_pass(times)
        new_pass(times)
        new_pass(times, sparse_limit=0, key="whole")
    return {k: statistics.median(x) for k, x in times.items()}


def convergence_costs(free: np.ndarray, goal: tuple[int, int], repeat: int) -> dict[str, float]:
    """Seconds for the converged field: the old Gauss-Seidel passes, the Jacobi system itself swept from
    scratch until a sweep changes nothing (new sweep), and ``distance_field`` (Dijkstra); all equal."""
    old, passes = old_distance_field(free, [goal])
    new, bound = distance_field(free, [goal])
    target = np.zeros_like(free)
    target[goal[1], goal[0]] = True

    def jacobi():
        prop = Propagator(target)
        prop.set_free(free)
        prop.load(np.where(target, 0.0, np.inf))
        sweeps = 0
        while True:
            prop.sweep()
            sweeps += 1
            if prop.settled():
                return np.where(free, prop.field, BARRIER), sweeps

    swept, sweeps = jacobi()
    if not (np.array_equal(old, new) and np.array_equal(swept, new)):
        raise AssertionError("the Dijkstra field differs from the converged iteration")
    if sweeps - 1 > bound:
        raise AssertionError("distance_field's sweep bound is too small")
    t_old = statistics.median(timed(lambda: old_distance_field(free, [goal])) for _ in range(max(1, repeat // 2)))
    t_jacobi = statistics.median(timed(jacobi) for _ in range(max(1, repeat // 2)))
    t_new = statistics.median(timed(lambda: distance_field(free, [goal])) for _ in range(repeat))
    return {"passes": passes, "old": t_old, "dijkstra": t_new, "sweeps": sweeps - 1, "jacobi": t_jacobi}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=40, help="episode steps whose barrier layouts are swept")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    print("| grid | old sweep, ms | new sweep, ms | ratio | whole-grid only, ms | ratio "
          "| old planning step, ms | new, ms | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    firsts = {}
    for preset in ("dense", "paper", "maze"):
        policy, positions = recorded(preset, args.steps)
        firsts[preset] = (policy._free_now(positions[0]), policy._goal_cell)
        if preset == "maze":
            continue
        c = {k: 1e3 * x for k, x in step_costs(policy, positions, args.repeat).items()}
        sc = policy.scenario
        print(f"| {preset}, {sc.width} x {sc.height} | {c['old sweep']:.3f} | {c['new sweep']:.3f} "
              f"| **{c['old sweep'] / c['new sweep']:.1f}x** | {c['whole sweep']:.3f} "
              f"| {c['old sweep'] / c['whole sweep']:.1f}x | {c['old step']:.3f} | {c['new step']:.3f} "
              f"| {c['old step'] / c['new step']:.1f}x |")

    print()
    rng = np.random.default_rng(0)
    random20 = rng.random((500, 500)) > 0.2
    random20[0, 0] = True
    maze = firsts["maze"][0]
    grids = [
        ("dense at t = 0, 100 x 100", *firsts["dense"]),
        ("paper at t = 0, 500 x 500", *firsts["paper"]),
        ("500 x 500, 20 % blocked", random20, (0, 0)),
        (f"maze at t = 0, {maze.shape[1]} x {maze.shape[0]}", *firsts["maze"]),
    ]
    print("| converged field on | Gauss-Seidel (old), s | passes | Jacobi from scratch (new sweep), s | sweeps "
          "| Dijkstra (`distance_field`), s | old / Dijkstra | Jacobi / Dijkstra |")
    print("|---|---|---|---|---|---|---|---|")
    for label, free, goal in grids:
        c = convergence_costs(free, goal, args.repeat)
        print(f"| {label} | {c['old']:.3f} | {c['passes']} | {c['jacobi']:.3f} | {c['sweeps']} | {c['dijkstra']:.3f} "
              f"| **{c['old'] / c['dijkstra']:.0f}x** | {c['jacobi'] / c['dijkstra']:.0f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
