"""A planner written in Python, used with OMPL directly: no scenario, no loop, no raster handed in.

``GridSearch`` (``ompl_checkreset.planners``) is an ``ompl.base.Planner``
subclass, so a plain ``SimpleSetup`` takes it like any of OMPL's own. Given no
raster, it samples the setup's validity checker at the centres of a grid
(``cells_per_unit`` cells per unit of the space), runs A* on it, pulls the
path taut, and checks each motion of the result with ``si.checkMotion``
(the checker is only known at cell centres). OMPL's path simplifier works on
its solution as on any other.

Run it::

    python examples/python_planner.py              # GridSearch and RRTConnect on the same discs
    python examples/python_planner.py --planner VoronoiRoadmap --seed 3
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

SIZE = 60.0  # the square world's side


def discs(seed: int, count: int = 40) -> np.ndarray:
    """(count, 3) discs (x, y, radius), clear of the corners (start and goal); the first on the diagonal."""
    rng = np.random.default_rng(seed)
    out = [(SIZE / 2, SIZE / 2, 6.0)]
    while len(out) < count:
        x, y, r = rng.uniform(5, SIZE - 5), rng.uniform(5, SIZE - 5), rng.uniform(2, 5)
        if min(math.hypot(x - 2, y - 2), math.hypot(x - SIZE + 2, y - SIZE + 2)) > r + 3:
            out.append((x, y, r))
    return np.array(out)


def build(obstacles: np.ndarray) -> og.SimpleSetup:
    """A ``SimpleSetup`` over ``[0, SIZE]^2`` whose states are valid outside every disc."""
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(SIZE)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)

    def valid(state) -> bool:
        x, y = state[0], state[1]
        return bool(np.all(np.hypot(obstacles[:, 0] - x, obstacles[:, 1] - y) > obstacles[:, 2]))

    ss.setStateValidityChecker(valid)
    ss.getSpaceInformation().setStateValidityCheckingResolution(0.002)
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = 2.0, 2.0
    goal[0], goal[1] = SIZE - 2.0, SIZE - 2.0
    ss.setStartAndGoalStates(start, goal, 0.1)
    return ss


def make_planner(name: str, si):
    """An OMPL planner by name: one of ``ompl_checkreset.planners``' or of ``ompl.geometric``."""
    if name == "GridSearch":
        from ompl_checkreset.planners.grid_search import GridSearch

        return GridSearch(si, cells_per_unit=2)
    if name == "VoronoiRoadmap":
        from ompl_checkreset.planners.voronoi_roadmap import VoronoiRoadmap

        return VoronoiRoadmap(si, cells_per_unit=2)
    return getattr(og, name)(si)


def run(name: str, seed: int) -> tuple[bool, float, int, np.ndarray]:
    """Solve the seed's world with planner ``name``: (exact, length, states, path (M, 2))."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # OMPL logs a false alarm when it is reseeded (docs/ompl-notes.md)
    ou.RNG.setSeed(seed + 1)
    ou.setLogLevel(level)
    ss = build(discs(seed))
    planner = make_planner(name, ss.getSpaceInformation())  # referenced while OMPL uses it
    ss.setPlanner(planner)
    ss.solve(10.0)
    if not ss.haveExactSolutionPath():
        return False, math.nan, 0, np.empty((0, 2))
    path = ss.getSolutionPath()
    pts = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
    return True, float(path.length()), path.getStateCount(), pts


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--planner", default="GridSearch", help="GridSearch, VoronoiRoadmap or an OMPL planner")
    p.add_argument("--compare", default="RRTConnect", help="an OMPL planner to compare with ('' for none)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    ou.setLogLevel(ou.LOG_WARN)
    straight = math.hypot(SIZE - 4.0, SIZE - 4.0)
    print(f"{len(discs(args.seed))} discs in a {SIZE:g} x {SIZE:g} world, straight line {straight:.2f}")
    for name in [args.planner] + ([args.compare] if args.compare else []):
        exact, length, states, _ = run(name, args.seed)
        if exact:
            print(f"{name:<14} exact  length {length:.2f}  ({length / straight:.3f} x straight)  {states} states")
        else:
            print(f"{name:<14} no exact solution")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
