"""What recording an episode costs: wall time with and without a Rerun recording, side by side.

Usage: python benchmarks/recording_cost.py [--seeds 10] [--preset paper] [--out DIR]

Each seed runs unrecorded and recorded alternately (three rounds), so both
see the same machine load; the ratio of medians is the figure to read. The
recorded time includes opening, writing and closing the ``.rrd``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import ompl_checkreset as ocr
from ompl_checkreset.recording import episode_blueprint, open_recording


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=None, help="folder for the .rrd files (default: a temporary one)")
    args = ap.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    ocr.run_episode(ocr.preset(args.preset, seed=0))  # warm up imports and OMPL
    plain, recorded, sizes = [], [], []
    for seed in range(args.seeds):
        sc = ocr.preset(args.preset, seed=seed)
        for r in range(args.rounds):
            t = time.perf_counter()
            ocr.run_episode(sc)
            plain.append(time.perf_counter() - t)
            path = out / f"{args.preset}-{seed}-{r}.rrd"
            t = time.perf_counter()
            rec = open_recording(path, f"{args.preset}-{seed}", episode_blueprint())
            with rec:
                ocr.run_episode(sc, recording=rec)
            recorded.append(time.perf_counter() - t)
            sizes.append(path.stat().st_size / 1e6)
    mp, mr = statistics.median(plain), statistics.median(recorded)
    print(f"preset {args.preset}, {args.seeds} seeds x {args.rounds} rounds")
    print("| metric | value |")
    print("|---|---|")
    print(f"| wall time per episode, unrecorded, median (s) | {mp:.3f} |")
    print(f"| wall time per episode, recorded, median (s) | {mr:.3f} |")
    print(f"| recorded / unrecorded (ratio of medians) | {mr / mp:.3f} |")
    print(f"| .rrd size, median / max (MB) | {statistics.median(sizes):.2f} / {max(sizes):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
