"""Bring your own map: a generated maze with moving obstacles, check-and-reset, a Rerun recording.

``ompl_checkreset.maps.maze`` makes a perfect maze (one route between any two
places) as a bool array, ``True`` = blocked. ``maps.default_endpoints`` picks a
start and a goal near opposite corners that the robot can travel between, and an
``ocr.Scenario`` puts obstacles random-walking in the corridors. Any bool array of
shape ``(height, width)`` can be the ``static_map`` (see ``maps.load_map`` for Moving
AI and ROS map files).

Run it, then open the recording in the Rerun viewer::

    python examples/maze_with_movers.py --seed 4
    rerun maze_with_movers.rrd
"""

from __future__ import annotations

import argparse

import ompl_checkreset as ocr
from ompl_checkreset import maps
from ompl_checkreset.recording import episode_blueprint, open_recording


def maze_scenario(seed: int, size: int = 120, corridor: int = 8, obstacles: int = 10) -> ocr.Scenario:
    """A ``size x size`` maze (the map and the obstacles both from ``seed``) with ``obstacles`` movers."""
    blocked = maps.maze(size, size, seed, corridor=corridor)
    start, goal = maps.default_endpoints(blocked)
    return ocr.Scenario(
        name="maze",
        width=size,
        height=size,
        static_map=blocked,
        start=start,
        goal=goal,
        obstacle_count=obstacles,
        obstacle_speed=0.5,
        spawn_clearance=3.0,  # obstacles start at least 3 cells from the start and the goal
        max_steps=3000,
        seed=seed,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the maze and the episode (default 0)")
    parser.add_argument("--size", type=int, default=120, help="maze width and height, cells (default 120)")
    parser.add_argument("--corridor", type=int, default=8, help="corridor width, cells (default 8)")
    parser.add_argument("--obstacles", type=int, default=10, help="moving obstacles (default 10)")
    parser.add_argument("--out", default="maze_with_movers.rrd", help="Rerun recording (default maze_with_movers.rrd)")
    args = parser.parse_args(argv)

    scenario = maze_scenario(args.seed, args.size, args.corridor, args.obstacles)
    # A maze's one route is long and narrow: RRTConnect needs far more than the default
    # 5000 iterations per solve to find it (with too few, every replan fails and the robot
    # only creeps on its fallback motion until the step limit).
    planner = ocr.PlannerConfig("RRTConnect", max_iterations=50_000)
    with open_recording(args.out, f"maze-{args.seed}", episode_blueprint()) as rec:
        result = ocr.run_episode(scenario, planner, recording=rec)

    s = result.summary()
    print(
        f"maze {scenario.width} x {scenario.height}, corridor {args.corridor}, "
        f"{int(scenario.blocked.sum())} blocked cells, {scenario.obstacle_count} moving obstacles"
    )
    print(f"start {scenario.start} -> goal {scenario.goal}, seed {scenario.seed}")
    print(f"  outcome      {s['outcome']} after {s['steps']} steps, {s['collisions']} collisions")
    print(
        f"  checks       {s['checks']} (replans {s['replans']}, failed plans {s['failed_plans']}, "
        f"fallback steps {s['fallback_steps']})"
    )
    print(f"  path length  {s['path_length']:.1f} cells (straight line {s['straight_line']:.1f})")
    print(f"  time         planning {s['planning_time_s']:.3f} s, episode {s['wall_time_s']:.3f} s")
    print(f"wrote {args.out}; view it with: rerun {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
