"""The `validity` package on its own, with plain OMPL: footprints, a raster, a plan, its first conflict.

No check-and-reset loop and no ``ompl_checkreset`` here. Four obstacles were last
seen at t = 0; each could since have moved anywhere within ``speed * t`` of where it
was seen, its time-inflated *footprint*. At ``--plan-time`` the footprints are burned
into a raster, an OMPL ``SimpleSetup`` over a 2D ``RealVectorStateSpace`` plans
around them with RRTConnect, and the path is timed at the robot's speed. The
footprints keep growing while the robot drives, so the plan is only safe for a
while: ``validity.first_conflict`` tells when and where a footprint could first
reach the robot on it (the moment the robot would have to look again).

Run it::

    python examples/custom_validity.py --seed 2
"""

from __future__ import annotations

import argparse

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from validity import Conflict, Footprints, first_conflict, footprint_raster
from validity.ompl_adapter import raster_validity_fn

WORLD = (100.0, 100.0)  # width, height in cells
CELLS_PER_UNIT = 2  # raster sub-cells per cell
START = (5.0, 5.0)
GOAL = (95.0, 95.0)
ROBOT_SPEED = 1.0  # cells per time unit
ROBOT_RADIUS = 0.5

# The belief: where each obstacle was last seen, when, and how fast it may move.
OBSTACLES = Footprints(
    centers=[[30.0, 25.0], [50.0, 55.0], [70.0, 60.0], [60.0, 85.0]],
    seen_at=[0.0, 0.0, 0.0, 0.0],
    speeds=[0.5, 0.3, 0.5, 0.4],
    base_radius=1.0 + ROBOT_RADIUS,  # obstacle radius + robot radius: the robot's centre must stay out
    shape="disc",
)


def plan(blocked: NDArray[np.bool_], seed: int) -> NDArray[np.float64]:
    """An RRTConnect path (M, 2) from START to GOAL avoiding the raster ``blocked``; empty if none found."""
    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs at DEBUG by default
    ou.RNG.setSeed(seed)  # before building any OMPL object, so the samples are reproducible

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for axis, side in enumerate(WORLD):
        bounds.setLow(axis, ROBOT_RADIUS)
        bounds.setHigh(axis, side - ROBOT_RADIUS)
    space.setBounds(bounds)

    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(raster_validity_fn(blocked, CELLS_PER_UNIT))
    # The resolution is a fraction of the space's extent: check motions every quarter cell.
    setup.getSpaceInformation().setStateValidityCheckingResolution(0.25 / space.getMaximumExtent())
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))  # SimpleSetup's default is LBKPIECE1

    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = START
    goal[0], goal[1] = GOAL
    setup.setStartAndGoalStates(start, goal, 0.5)
    setup.solve(5.0)
    if not setup.haveExactSolutionPath():  # bool(solve(...)) is also true for approximate solutions
        return np.empty((0, 2))
    setup.simplifySolution()
    path = setup.getSolutionPath()
    # Copy the coordinates out now: OMPL's states die with the setup.
    return np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])


def arrival_times(path: NDArray[np.float64], speed: float, t0: float) -> NDArray[np.float64]:
    """When the robot, leaving ``path[0]`` at ``t0`` at constant ``speed``, reaches each vertex."""
    lengths = np.hypot(*np.diff(path, axis=0).T)
    return t0 + np.concatenate([[0.0], np.cumsum(lengths)]) / speed


def run(seed: int, plan_time: float) -> tuple[NDArray[np.float64], NDArray[np.float64], Conflict | None]:
    """Plan at ``plan_time`` and scan the timed plan: (path, arrival times, first conflict or None)."""
    shape_rc = (int(WORLD[1]) * CELLS_PER_UNIT, int(WORLD[0]) * CELLS_PER_UNIT)
    blocked = footprint_raster(OBSTACLES, shape_rc, CELLS_PER_UNIT, t_now=plan_time)
    path = plan(blocked, seed)
    if len(path) == 0:
        return path, np.empty(0), None
    times = arrival_times(path, ROBOT_SPEED, plan_time)
    return path, times, first_conflict(path, times, OBSTACLES)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1, help="OMPL's RNG seed, >= 1 (default 1)")
    parser.add_argument("--plan-time", type=float, default=5.0, help="when the robot plans (default 5)")
    args = parser.parse_args(argv)
    if args.seed < 1:
        parser.error("--seed must be >= 1 (OMPL treats 0 as 'no seed')")

    path, times, conflict = run(args.seed, args.plan_time)
    radii = ", ".join(f"{r:.2f}" for r in OBSTACLES.radii(args.plan_time))
    print(f"{len(OBSTACLES)} obstacles seen at t = 0; footprint radii at t = {args.plan_time:g}: {radii}")
    if len(path) == 0:
        print("RRTConnect found no path")
        return 1
    length = float(np.hypot(*np.diff(path, axis=0).T).sum())
    print(f"plan: {len(path)} vertices, {length:.2f} cells, arrives at t = {times[-1]:.3f}")
    if conflict is None:
        print("no footprint can reach the robot on this plan")
    else:
        x, y = conflict.point
        print(
            f"first conflict: t = {conflict.time:.6f} at ({x:.6f}, {y:.6f}), "
            f"obstacle {conflict.obstacle}, segment {conflict.segment}"
        )
        print(f"the plan is safe for {conflict.time - args.plan_time:.3f} time units; check again before then")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
