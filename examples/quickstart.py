"""Quickstart: one check-and-reset episode in the source paper's scenario, recorded for Rerun.

The robot crosses the paper's 500 x 500 world among 50 random-walk obstacles with
RRTConnect plans; it checks the true obstacle positions only when a footprint could
reach its path. This script runs one episode through the Python API, prints its
summary and writes a Rerun recording of it.

Run it, then open the recording in the Rerun viewer::

    python examples/quickstart.py --seed 3
    rerun quickstart.rrd
"""

from __future__ import annotations

import argparse

import ompl_checkreset as ocr
from ompl_checkreset.recording import episode_blueprint, open_recording


def print_summary(result: ocr.EpisodeResult) -> None:
    """A few readable lines about ``result``."""
    s = result.summary()
    print(f"scenario {s['scenario']}  seed {s['seed']}  planner {s['planner']}  policy {s['policy']}")
    print(f"  outcome      {s['outcome']} after {s['steps']} steps, {s['collisions']} collisions")
    print(f"  checks       {s['checks']} (replans {s['replans']}, failed plans {s['failed_plans']})")
    print(f"  path length  {s['path_length']:.1f} cells (straight line {s['straight_line']:.1f})")
    print(f"  time         planning {s['planning_time_s']:.3f} s, episode {s['wall_time_s']:.3f} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="the episode's seed (default 0)")
    parser.add_argument("--planner", default="RRTConnect", help="OMPL planner (default RRTConnect)")
    parser.add_argument("--out", default="quickstart.rrd", help="Rerun recording to write (default quickstart.rrd)")
    args = parser.parse_args(argv)

    scenario = ocr.preset("paper", seed=args.seed)
    # The recording is complete once the `with` block exits (the file sink is finalized there).
    with open_recording(args.out, f"quickstart-{args.seed}", episode_blueprint()) as rec:
        result = ocr.run_episode(scenario, planner=args.planner, recording=rec)

    print_summary(result)
    print(f"wrote {args.out}; view it with: rerun {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
