"""Planners written in Python, as ``ompl.base.Planner`` subclasses (one module per planner).

* :class:`~ompl_checkreset.planners.grid_search.GridSearch`: the source
  paper's Dijkstra, as A* over the planning raster (8-connected, no corner
  cutting), then any-angle string pulling.
* :class:`~ompl_checkreset.planners.safe_interval.SafeInterval`: earliest
  arrival in space-time over the footprints' arrival-time rasters
  (safe-interval path planning); in (x, y) it plans as GridSearch.
* :class:`~ompl_checkreset.planners.sst.SST`: Stable Sparse RRT, a control
  planner (``ompl.control``'s own SST has no constructor in the 2.0.1 wheel),
  for the differential drive's unicycle controls.
* :class:`~ompl_checkreset.planners.voronoi_roadmap.VoronoiRoadmap`: the
  paper's configuration space: a roadmap from the Voronoi diagram of
  obstacle and wall points, Dijkstra over it, and the paper's recursive
  waypoint splitting when the path found is blocked.

Each works in a plain ``SimpleSetup`` (``examples/python_planner.py``) and
through the bridges, which hand them the planning raster (the factories below,
``PlannerSpec.factory`` in :mod:`ompl_checkreset.planning`). Importing this
package imports OMPL but neither tcod nor SciPy (each is imported on first use).
"""

from __future__ import annotations

from typing import Any


def grid_search_factory(si: Any, problem: Any) -> Any:
    """A :class:`GridSearch` over the bridge's planning raster (``PlanningProblem``), keeping one
    cell of clearance where it can (:data:`~ompl_checkreset.planners.grid_search.MARGIN_CELLS`)."""
    from ompl_checkreset.planners.grid_search import MARGIN_CELLS, GridSearch

    k = problem.cells_per_unit
    if getattr(problem, "lattice", False):
        # The sub-cell raster closes a passage the robot fits through: the static map's node lattice.
        from ompl_checkreset.planners.lattice_search import LatticeSearch

        return LatticeSearch(si, problem.static, problem.moving, margin=round(MARGIN_CELLS * k))
    return GridSearch(si, problem.blocked, k, margin=round(MARGIN_CELLS * k), walls=getattr(problem, "walls", None),
                      partial_ok=getattr(problem, "horizon_ok", False))


def safe_interval_factory(si: Any, problem: Any) -> Any:
    """In (x, y): :class:`SafeInterval` over the planning raster (no time axis: GridSearch's search,
    with its clearance)."""
    from ompl_checkreset.planners.grid_search import MARGIN_CELLS
    from ompl_checkreset.planners.safe_interval import SafeInterval

    k = problem.cells_per_unit
    return SafeInterval(si, problem.blocked, k, margin=round(MARGIN_CELLS * k))


def safe_interval_space_time_factory(si: Any, problem: Any, validity: Any) -> Any:
    """In space-time: :class:`SafeInterval` over the arrival-time rasters of ``validity``
    (a :class:`validity.spacetime.PreparedTimedValidity`) for a ``SpaceTimeProblem``."""
    from ompl_checkreset.planners.safe_interval import SafeInterval

    return SafeInterval.space_time(si, problem, validity)


def voronoi_roadmap_factory(si: Any, problem: Any) -> Any:
    """A :class:`VoronoiRoadmap` over the planning raster."""
    from ompl_checkreset.planners.voronoi_roadmap import VoronoiRoadmap

    return VoronoiRoadmap(si, problem.blocked, problem.cells_per_unit)


def sst_factory(si: Any, seed: int) -> Any:
    """An :class:`~ompl_checkreset.planners.sst.SST` (a control planner) on the control bridge's
    ``oc.SpaceInformation``, seeded with the solve's seed."""
    from ompl_checkreset.planners.sst import sst_factory as build

    return build(si, seed)


__all__ = [
    "grid_search_factory",
    "safe_interval_factory",
    "safe_interval_space_time_factory",
    "sst_factory",
    "voronoi_roadmap_factory",
]
