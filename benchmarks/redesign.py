"""Episode wall time before and after the redesign: the old code and this checkout side by side.

Usage: python benchmarks/redesign.py [--seeds 10] [--presets paper,dense] [--planner RRTConnect]
                                     [--old-commit 8ce429a] [--old-tree /tmp/ocr-old] [--import-runs 5]

The machine this runs on is shared and noisy, so absolute seconds mean
little; what this measures is the ratio of old to new in one run under the
same conditions:

- the OLD code is commit ``--old-commit`` (default 8ce429a, the last commit
  before the redesign), checked out as a git worktree at ``--old-tree``
  (``git worktree add --detach`` creates it when it is missing; remove it
  with ``git worktree remove /tmp/ocr-old``); the NEW code is the checkout
  this script lives in;
- each side runs in its own long-lived subprocess (``PYTHONPATH`` pointing
  at its tree, the same interpreter), warmed up with one episode, then
  asked for one episode at a time, interleaved: for every preset and seed
  0..N-1 the old and the new episode run back to back (which goes first
  alternates), so that load on the machine hits both alike;
- an episode is ``run_episode(preset(name, seed=seed), planner)`` with the
  default check-and-reset policy; its wall time is measured in the worker
  around that call.

Prints, per preset, the median wall time per episode old and new and their
ratio (old / new: above 1 is faster), then the time of ``import
ompl_checkreset`` (best of ``--import-runs`` fresh interpreters per side,
interleaved). Sanity: old and new must take the same number of steps and
checks on every seed (the redesign changes no behaviour); a difference is
printed and the exit status is 1.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

NEW_TREE = Path(__file__).resolve().parents[1]

# Runs in each worker: one JSON line per request on stdin, one JSON line per answer on stdout.
WORKER = r"""
import json, sys, time, logging
logging.disable(logging.WARNING)
import ompl_checkreset as ocr
print(json.dumps({"ready": ocr.__file__}), flush=True)
for line in sys.stdin:
    req = json.loads(line)
    sc = ocr.preset(req["preset"], seed=req["seed"])
    t0 = time.perf_counter()
    r = ocr.run_episode(sc, req["planner"])
    wall = time.perf_counter() - t0
    print(json.dumps({"wall": wall, "steps": r.steps, "checks": r.checks, "collisions": r.collisions}), flush=True)
"""

IMPORT_TIME = "import time; t = time.perf_counter(); import ompl_checkreset; print(time.perf_counter() - t)"


def ensure_old_tree(tree: Path, commit: str) -> None:
    """Create the worktree of ``commit`` at ``tree`` if it is missing; warn if it is at another commit."""
    if not tree.exists():
        subprocess.run(["git", "-C", str(NEW_TREE), "worktree", "add", "--detach", str(tree), commit], check=True,
                       stdout=subprocess.DEVNULL)
    want = subprocess.run(["git", "-C", str(NEW_TREE), "rev-parse", commit], check=True, capture_output=True,
                          text=True).stdout.strip()
    have = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], check=True, capture_output=True,
                          text=True).stdout.strip()
    if have != want:
        print(f"warning: {tree} is at {have[:10]}, not {commit} ({want[:10]})", file=sys.stderr)


def env_for(tree: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env.pop("PYTHONSTARTUP", None)
    return env


class Worker:
    """A subprocess running episodes of one tree's code on request."""

    def __init__(self, label: str, tree: Path):
        self.label = label
        self._err = tempfile.TemporaryFile(mode="w+")  # noqa: SIM115 (closed by close())
        self._proc = subprocess.Popen([sys.executable, "-c", WORKER], env=env_for(tree), cwd=tempfile.gettempdir(),
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._err, text=True,
                                      bufsize=1)
        where = self._read()["ready"]
        if not Path(where).resolve().is_relative_to(tree.resolve()):
            raise RuntimeError(f"{label} worker imported {where}, not the code under {tree}")

    def _read(self) -> dict:
        line = self._proc.stdout.readline()
        if not line:
            self._err.seek(0)
            raise RuntimeError(f"{self.label} worker died:\n{self._err.read()}")
        return json.loads(line)

    def episode(self, preset: str, seed: int, planner: str) -> dict:
        self._proc.stdin.write(json.dumps({"preset": preset, "seed": seed, "planner": planner}) + "\n")
        self._proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self._proc.stdin.close()
        self._proc.wait(timeout=60)
        self._err.close()


def import_time(tree: Path) -> float:
    out = subprocess.run([sys.executable, "-c", IMPORT_TIME], env=env_for(tree), cwd=tempfile.gettempdir(),
                         check=True, capture_output=True, text=True).stdout
    return float(out.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per preset (default 10)")
    ap.add_argument("--presets", default="paper,dense", help="comma-separated presets (default paper,dense)")
    ap.add_argument("--planner", default="RRTConnect")
    ap.add_argument("--old-commit", default="8ce429a")
    ap.add_argument("--old-tree", type=Path, default=Path(tempfile.gettempdir()) / "ocr-old")
    ap.add_argument("--import-runs", type=int, default=5)
    args = ap.parse_args(argv)
    presets = [p for p in args.presets.split(",") if p]

    ensure_old_tree(args.old_tree, args.old_commit)
    trees = {"old": args.old_tree, "new": NEW_TREE}
    workers = {side: Worker(side, tree) for side, tree in trees.items()}
    mismatches = []
    try:
        for w in workers.values():  # warm-up (OMPL, caches), not counted
            w.episode(presets[0], 10_000, args.planner)
        print(f"# episode wall time, old ({args.old_commit}) vs new ({NEW_TREE}), planner {args.planner}, "
              f"seeds 0..{args.seeds - 1}\n")
        print("| preset | episodes | old median s | new median s | old / new |")
        print("|---|---:|---:|---:|---:|")
        for preset in presets:
            walls = {"old": [], "new": []}
            for seed in range(args.seeds):
                order = ("old", "new") if seed % 2 == 0 else ("new", "old")
                got = {side: workers[side].episode(preset, seed, args.planner) for side in order}
                for side in order:
                    walls[side].append(got[side]["wall"])
                a, b = got["old"], got["new"]
                if (a["steps"], a["checks"], a["collisions"]) != (b["steps"], b["checks"], b["collisions"]):
                    mismatches.append((preset, seed, a, b))
            mo, mn = statistics.median(walls["old"]), statistics.median(walls["new"])
            print(f"| {preset} | {args.seeds} | {mo:.3f} | {mn:.3f} | {mo / mn:.2f} |", flush=True)
    finally:
        for w in workers.values():
            w.close()

    best = {"old": float("inf"), "new": float("inf")}
    for _ in range(args.import_runs):
        for side, tree in trees.items():
            best[side] = min(best[side], import_time(tree))
    print(f"\n`import ompl_checkreset` (best of {args.import_runs}): old {best['old'] * 1e3:.0f} ms, "
          f"new {best['new'] * 1e3:.0f} ms, old / new {best['old'] / best['new']:.2f}")

    if mismatches:
        print("\nSANITY FAILED: old and new differ in steps, checks or collisions:")
        for preset, seed, a, b in mismatches:
            print(f"  {preset} seed {seed}: old {a}, new {b}")
        return 1
    print("\nsanity: old and new took the same steps, checks and collisions on every seed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
