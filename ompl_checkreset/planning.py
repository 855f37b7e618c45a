"""The OMPL bridge: the grid as an OMPL state space, planners by name, one solve.

The only module of the project that builds OMPL planners. Facts about the
ompl 2.0.1 wheel it relies on are in ``docs/ompl-notes.md``.

Determinism: every call reseeds OMPL's RNG (``ou.RNG.setSeed``) with the
seed it is given *before* building any OMPL object, so a plan is a pure
function of its inputs and that seed; callers draw a fresh seed per replan
from the episode's stream, so a retry does not replay the same samples.
Non-anytime planners stop at their first solution; anytime planners stop at
an iteration count, their own by default (``PlannerSpec.iterations``: RRT* and
its informed variants 500, so a ``paper`` episode plans in seconds, not
minutes). The wall-clock budget is a safety net only: when it is what
stopped a planner, the result is flagged ``hit_time_budget``.

Objectives: by default OMPL's own (path length; nothing is installed, so a
``"length"`` plan is the plan this bridge always made). ``objective =
"clearance"`` installs :class:`ompl_checkreset.objectives.ClearanceObjective`
(length plus a clearance penalty) and only planners whose search uses the
objective accept it; OMPL's vertex reduction, which ignores the objective,
is then replaced by one that keeps only shortcuts that do not raise the cost.
"""

from __future__ import annotations

import enum
import logging
import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from ompl_checkreset import planners as python_planners
from ompl_checkreset.errors import ConfigError
from ompl_checkreset.objectives import ClearanceObjective, reduce_vertices
from validity.ompl_adapter import raster_validity_fn

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlannerSpec:
    """What the registry knows about one OMPL planner, geometric or control.

    Attributes:
        name: registry name: the class name in ``ompl.geometric``, or for a control
            planner in ``ompl.control`` (prefixed ``control_`` where the registry
            has a geometric planner of that name, as OMPL's benchmark logs name them).
        kind: ``"geometric"`` (planning.py, planning_spacetime.py, planning_se2.py) or
            ``"control"`` (planning_control.py: a diff-drive robot's controls).
        ompl_name: the class name in OMPL when it differs from ``name``.
        anytime: keeps improving until stopped (stopped here by iteration count).
        threaded: builds its roadmap in a thread; a Python termination
            condition deadlocks it, so only the wall-clock budget applies and
            its results are not reproducible.
        crashes: known to crash the process in ompl 2.0.1; refused by ``run``.
        note: one line for ``ompl-checkreset planners``.
        optimizing: its search uses the optimization objective (measured: the
            others never call it, so ``objective="clearance"`` is refused for them).
        iterations: the default of ``PlannerConfig.max_iterations``: where an
            anytime planner stops, where any other gives up.
        budget_s: the default of ``PlannerConfig.budget_s``: a safety net,
            except for threaded planners, which only the wall clock stops.
        factory: ``None`` for OMPL's own planners (``getattr(ompl.geometric,
            name)(si)``); for a planner written in Python, ``factory(si,
            problem) -> ompl.base.Planner`` builds it with the
            :class:`PlanningProblem` (its raster) at hand
            (:mod:`ompl_checkreset.planners`); for a control planner written in
            Python, ``factory(si, seed)`` with the ``oc.SpaceInformation``.
        space_time_factory: the same for the space-time bridge,
            ``factory(si, problem, validity) -> ompl.base.Planner`` with the
            ``SpaceTimeProblem`` and its prepared validator
            (:mod:`ompl_checkreset.planning_spacetime`); ``None`` for a Python
            planner that only plans in (x, y).
    """

    name: str
    kind: str = "geometric"
    ompl_name: str = ""
    anytime: bool = False
    threaded: bool = False
    crashes: bool = False
    note: str = ""
    optimizing: bool = False
    iterations: int = 5000
    budget_s: float = 10.0
    factory: Callable | None = None
    space_time_factory: Callable | None = None


PLANNERS: dict[str, PlannerSpec] = {
    s.name: s
    for s in (
        PlannerSpec("RRTConnect", note="bidirectional RRT; fast first solutions"),
        PlannerSpec("RRT", note="single-tree RRT"),
        PlannerSpec("KPIECE1", note="projection-based exploration; long paths before simplification"),
        PlannerSpec("BKPIECE1", note="bidirectional KPIECE"),
        PlannerSpec("LBKPIECE1", note="lazy bidirectional KPIECE (OMPL's SimpleSetup default)"),
        PlannerSpec("FMT", optimizing=True, note="fast marching tree over a fixed sample set"),
        PlannerSpec("BFMT", optimizing=True, note="bidirectional FMT"),
        # The RRT* family: about 0.5 ms per iteration on paper (a Python validity callback per motion), so
        # 500 iterations per solve, about 5 s per paper episode (5000 took 30 s; 1000 took 13 s, and past
        # the bench's 120 s episode timeout on a loaded machine); paths within 0.3 % of the straight line.
        PlannerSpec("RRTstar", anytime=True, optimizing=True, iterations=500, note="asymptotically optimal RRT*"),
        PlannerSpec("InformedRRTstar", anytime=True, optimizing=True, iterations=500,
                    note="RRT* with informed sampling"),
        PlannerSpec("SORRTstar", anytime=True, optimizing=True, iterations=500, note="sorted informed RRT*"),
        PlannerSpec("BITstar", anytime=True, optimizing=True, note="batch informed trees"),
        PlannerSpec("PRM", anytime=True, optimizing=True, threaded=True,
                    note="probabilistic roadmap (threaded: not reproducible)"),
        # Threaded and optimizing: only the wall clock stops it, so its whole budget goes into every solve.
        PlannerSpec("PRMstar", anytime=True, optimizing=True, threaded=True, budget_s=0.5,
                    note="PRM* (threaded: not reproducible; 0.5 s per solve)"),
        PlannerSpec("AORRTC", anytime=True, optimizing=True, crashes=True,
                    note="segfaults or spins forever on the 500 x 500 world, and on re-solve, in ompl 2.0.1"),
        # Written in Python (ompl_checkreset/planners/, docs/planners.md): deterministic (no sampling),
        # not optimizing in the objective's sense (they never consult it: clearance is refused).
        PlannerSpec("GridSearch", factory=python_planners.grid_search_factory,
                    note="A* over the planning raster (8-connected, no corner cutting), then string pulling "
                         "(Python, tcod)"),
        PlannerSpec("SafeInterval", factory=python_planners.safe_interval_factory,
                    space_time_factory=python_planners.safe_interval_space_time_factory,
                    note="earliest arrival over the footprints' arrival times (--planning space-time); "
                         "GridSearch in (x, y) (Python)"),
        PlannerSpec("VoronoiRoadmap", factory=python_planners.voronoi_roadmap_factory,
                    note="the paper's planner: Voronoi roadmap, Dijkstra, recursive waypoint splitting (Python)"),
        # ompl.control planners, for the diff-drive robot (planning_control.py). oc.SST and oc.PDST have no
        # constructor in the ompl 2.0.1 wheel: SST is OMPL's algorithm in Python, PDST is not offered.
        PlannerSpec("SST", kind="control", factory=python_planners.sst_factory, iterations=5000,
                    note="Stable Sparse RRT over unicycle controls (Python: oc.SST is not constructible in "
                         "ompl 2.0.1); first solution plus 100 iterations of improvement"),
        PlannerSpec("control_RRT", kind="control", ompl_name="RRT", iterations=20000,
                    note="ompl.control RRT over unicycle controls"),
        PlannerSpec("control_KPIECE1", kind="control", ompl_name="KPIECE1", iterations=20000,
                    note="ompl.control KPIECE1 over unicycle controls"),
        PlannerSpec("EST", kind="control", iterations=20000, note="ompl.control EST over unicycle controls"),
    )
}

# The defaults, chosen from the side-by-side table in docs/planners.md ("Which default"): in (x, y)
# GridSearch is as safe as RRTConnect, as short as the optimal planners and arrives sooner on `dense`;
# in space-time SafeInterval checks less and replans faster than the sampling planners.
DEFAULT_PLANNER = "GridSearch"
DEFAULT_SPACE_TIME_PLANNER = "SafeInterval"


DEFAULT_CURVED_PLANNER = "RRT"  # car and reeds-shepp robots: single-tree planners only (planning_se2)


def default_planner(planning: str = "xy", robot_model: str = "disc") -> str:
    """The registry's default planner for a check-and-reset planning mode (``"xy"`` or ``"space-time"``)
    and robot model."""
    if robot_model in ("car", "reeds-shepp"):
        return DEFAULT_CURVED_PLANNER
    return DEFAULT_SPACE_TIME_PLANNER if planning == "space-time" else DEFAULT_PLANNER

# name -> the OMPL PathSimplifier calls it makes, in order.
SIMPLIFIERS: dict[str, tuple[str, ...]] = {
    "reduce": ("reduceVertices",),
    "partial": ("reduceVertices", "partialShortcutPath", "reduceVertices"),
    "max": ("simplifyMax",),
    "none": (),
}


# Values of PlannerConfig.objective.
OBJECTIVES = ("length", "clearance")
# Values of PlannerConfig.simplify allowed with objective "clearance".
CLEARANCE_SIMPLIFIERS = ("reduce", "none")


def clearance_planners() -> list[str]:
    """Registry names that accept ``objective="clearance"``: optimizing, not threaded, not crashing."""
    return [s.name for s in PLANNERS.values() if s.optimizing and not s.threaded and not s.crashes]


def _real(x: object) -> bool:
    """A finite real number (numpy scalars too), not a bool."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)


def planner_spec(name: str) -> PlannerSpec:
    """The registry entry for ``name``; :class:`ConfigError` naming the allowed ones otherwise."""
    if name not in PLANNERS:
        raise ConfigError("planner", f"must be one of {', '.join(PLANNERS)}, got {name!r}")
    return PLANNERS[name]


def control_planners() -> list[str]:
    """Registry names of the control planners (``PlannerSpec.kind == "control"``)."""
    return [s.name for s in PLANNERS.values() if s.kind == "control"]


def check_planner_kind(name: str, robot_model: str) -> None:
    """``ConfigError`` for a control planner with a robot other than ``diff-drive`` (only its unicycle
    controls are bridged: planning_control.py)."""
    if planner_spec(name).kind == "control" and robot_model != "diff-drive":
        raise ConfigError("planner", f"{name} is a control planner (ompl.control): only a diff-drive robot "
                          f"plans with one, not a {robot_model} robot")


@dataclass(frozen=True)
class PlannerConfig:
    """How the bridge runs one planner.

    Attributes:
        planner: registry name.
        max_iterations: termination-condition evaluations before giving up
            (non-anytime planners) or stopping (anytime planners); ``None``
            (the default): the planner's own (``PlannerSpec.iterations``:
            5000, 500 for RRTstar, InformedRRTstar and SORRTstar). Always an
            int once constructed.
        budget_s: wall-clock safety cap per solve, seconds. Only a safety
            net (a run it stops is not reproducible; a warning is logged):
            the iteration count is what ends a solve normally. ``None`` (the
            default): the planner's own (``PlannerSpec.budget_s``: 10 s, 0.5 s
            for PRMstar, which only the wall clock stops).
        resolution: motion-checking step, cells.
        simplify: ``"reduce"`` (OMPL's reduceVertices), ``"partial"``
            (reduceVertices, partialShortcutPath, reduceVertices), ``"max"``
            (simplifyMax, slower, shorter) or ``"none"``. With the clearance
            objective only ``"reduce"`` (a cost-aware vertex reduction, see
            :func:`ompl_checkreset.objectives.reduce_vertices`) and ``"none"``:
            OMPL's shortcutting ignores the objective and cuts back toward the
            footprints.
        objective: ``"length"`` (OMPL's default, path length) or
            ``"clearance"`` (path length plus ``clearance_weight`` times the
            integral of ``max(0, 1 - clearance / clearance_scale)`` along the
            path, clearance from the planning raster's blocked sub-cells; see
            :mod:`ompl_checkreset.objectives`). ``"clearance"`` needs a planner
            that optimizes and is not threaded: FMT, BFMT, RRTstar,
            InformedRRTstar, SORRTstar, BITstar (the others never consult
            the objective; PRM and PRMstar deadlock on a Python objective).
        clearance_weight: extra cost per cell of path at zero clearance, in
            cells of length (>= 0); used by ``"clearance"`` only.
        clearance_scale: clearance, cells, from which on the penalty is zero
            (> 0); used by ``"clearance"`` only.

    ``margin`` (a property, half of ``resolution``) is the planning margin
    every planning raster and clearance test adds to the robot's radius.
    """

    planner: str = DEFAULT_PLANNER
    max_iterations: int | None = None
    budget_s: float | None = None
    resolution: float = 0.25
    simplify: str = "reduce"
    objective: str = "length"
    clearance_weight: float = 1.0
    clearance_scale: float = 20.0

    @property
    def margin(self) -> float:
        """The planning margin, cells: half the motion-checking step. A motion whose samples, ``resolution``
        apart, all keep ``radius + margin`` from the walls keeps ``radius`` between them (docs/concepts.md)."""
        return 0.5 * self.resolution

    def __post_init__(self) -> None:
        spec = planner_spec(self.planner)
        # None: the planner's own budgets (frozen, so set through object.__setattr__).
        if self.max_iterations is None:
            object.__setattr__(self, "max_iterations", spec.iterations)
        if self.budget_s is None:
            object.__setattr__(self, "budget_s", spec.budget_s)
        if self.max_iterations < 1:
            raise ConfigError("max_iterations", f"must be >= 1, got {self.max_iterations}")
        if not self.budget_s > 0:
            raise ConfigError("budget_s", f"must be > 0, got {self.budget_s}")
        if not self.resolution > 0:
            raise ConfigError("resolution", f"must be > 0 cells, got {self.resolution}")
        if self.simplify not in SIMPLIFIERS:
            raise ConfigError("simplify", f"must be one of {', '.join(SIMPLIFIERS)}, got {self.simplify!r}")
        if self.objective not in OBJECTIVES:
            raise ConfigError("objective", f"must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        if not (_real(self.clearance_weight) and self.clearance_weight >= 0):
            raise ConfigError("clearance_weight", f"must be a finite number >= 0, got {self.clearance_weight!r}")
        if not (_real(self.clearance_scale) and self.clearance_scale > 0):
            raise ConfigError("clearance_scale", f"must be a finite number > 0 cells, got {self.clearance_scale!r}")
        if self.objective == "clearance":
            spec = PLANNERS[self.planner]
            if not spec.optimizing or spec.threaded or spec.crashes:
                raise ConfigError("objective", f"'clearance' needs a planner that optimizes: one of "
                                  f"{', '.join(clearance_planners())}; {self.planner} "
                                  + ("deadlocks on a Python objective (threaded)" if spec.threaded else
                                     "crashes in ompl 2.0.1" if spec.crashes else "ignores the objective"))
            if self.simplify not in CLEARANCE_SIMPLIFIERS:
                raise ConfigError("simplify", f"must be one of {', '.join(CLEARANCE_SIMPLIFIERS)} with objective "
                                  f"'clearance' (OMPL's shortcutting ignores the objective), got {self.simplify!r}")


class PlanStatus(enum.Enum):
    """How a solve ended (mirrors OMPL's PlannerStatus where it can)."""

    EXACT = "exact"
    APPROXIMATE = "approximate"  # reported, never executed
    PARTIAL = "partial"  # a valid path toward the goal, ending short of it (a horizon plan, when asked for)
    FAILED = "failed"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one solve.

    Attributes:
        status: how it ended.
        path: (M, 2) vertices, cells, from start to goal (empty unless EXACT).
        planning_time_s: wall time of the whole call (raster lookup set-up,
            solve, simplification).
        iterations: termination-condition evaluations used.
        hit_time_budget: the wall-clock cap, not the iteration count, stopped it.
    """

    status: PlanStatus
    path: NDArray[np.float64]
    planning_time_s: float
    iterations: int = 0
    hit_time_budget: bool = False

    @property
    def ok(self) -> bool:
        return self.status is PlanStatus.EXACT


@dataclass(frozen=True)
class PlanningProblem:
    """One query: a raster of forbidden robot centres and the endpoints.

    Attributes:
        blocked: bool raster ``[row = y * k, col = x * k]`` of sub-cells the
            robot's centre must avoid.
        cells_per_unit: ``k``.
        lower, upper: state-space bounds for the robot centre, cells.
        start, goal: (2,) cells.
        goal_tolerance: cells.
        segment_ok: exact check of a straight robot motion against the static
            map, used to attach a start or goal that lies in a conservatively
            blocked sub-cell to the nearest free one.
        static, moving: lattice mode (``static_planning``: the sub-cell raster
            does not connect the start and the goal): the static map's
            :class:`~ompl_checkreset.static_planning.StaticPlanning` and the
            raster's moving part (footprints, other robots; ``blocked`` is it
            plus the conservative static raster). A state is then valid when
            its sub-cell is free in ``moving`` and it keeps ``radius + margin``
            from the walls, exactly; GridSearch searches the node lattice.
            ``None`` (the default): the sub-cell raster ``blocked`` alone.
        walls: the static part of ``blocked`` (the sub-cell raster of the map), when
            known: GridSearch gives up its clearance from the walls where it costs a detour, and
            plans a big walled map on its static cost-to-go (``planners/route_field.py``).
        horizon_ok: a planner may return a valid path that ends short of the goal
            (``PlanStatus.PARTIAL``; GridSearch does on big walled maps).
    """

    blocked: NDArray[np.bool_]
    cells_per_unit: int
    lower: tuple[float, float]
    upper: tuple[float, float]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    goal_tolerance: float
    segment_ok: Callable[[NDArray, NDArray], bool]
    static: Any = None
    moving: NDArray[np.bool_] | None = None
    walls: NDArray[np.bool_] | None = None
    horizon_ok: bool = False

    @property
    def lattice(self) -> bool:
        return self.static is not None and self.moving is not None


class Budget:
    """OMPL's stop condition for one solve: an iteration count (reproducible), with the
    wall-clock budget as a safety net; threaded planners get the wall clock only (a
    Python condition deadlocks them). ``count[0]`` is the number of evaluations so far."""

    def __init__(self, spec: PlannerSpec, config: PlannerConfig):
        count = self.count = [0]
        limit = config.max_iterations

        # A closure over plain values, not a bound method: the condition must not
        # reference the object that holds it (a cycle through C++ is never collected).
        def stop() -> bool:
            count[0] += 1
            return count[0] > limit

        self._stop = stop  # referenced for as long as OMPL may call it
        timed = ob.timedPlannerTerminationCondition(config.budget_s)
        self.ptc = timed if spec.threaded else ob.plannerOrTerminationCondition(
            ob.PlannerTerminationCondition(stop), timed)


def set_box(space, lower, upper) -> None:
    """Bound the (x, y) of an OMPL state space (2D real vector, SE2, Dubins, ...) to ``lower .. upper``."""
    bounds = ob.RealVectorBounds(2)
    for i in range(2):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)


def seed_ompl(seed: int) -> None:
    """Reseed OMPL's RNG (``ou.RNG.setSeed``) for the OMPL objects built next, without its false alarm.

    From the second call in a process on, OMPL logs "Random number generation
    already started. Changing seed now will not lead to deterministic
    sampling." at ERROR level. The reseed still takes effect: it reseeds the
    generator that every RNG built afterwards (the new planner's samplers)
    draws its own seed from, which is what makes a solve a pure function of
    its seed here (tests/test_trace_corpus.py). So OMPL's log is muted for
    that one call, and only that call.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def set_ompl_verbosity(verbose: bool) -> None:
    """Silence OMPL's console output (its default level is DEBUG) unless ``verbose``.

    OMPL's log level is process-wide; importing this module silences it.
    """
    ou.setLogLevel(ou.LOG_INFO if verbose else ou.LOG_NONE)


def _cells(blocked: NDArray[np.bool_], k: int, pts: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """(rows, cols, inside) of points in the raster; far edges belong to the last sub-cells."""
    rows, cols = blocked.shape
    x, y = pts[:, 0] * k, pts[:, 1] * k
    inside = (x >= 0) & (y >= 0) & (x <= cols) & (y <= rows)
    r = np.clip(np.floor(y).astype(int), 0, rows - 1)
    c = np.clip(np.floor(x).astype(int), 0, cols - 1)
    return r, c, inside


def _roomy(blocked: NDArray[np.bool_], k: int, pts: NDArray) -> NDArray[np.bool_]:
    """Whether each point's sub-cell and its 8 neighbours are free (neighbours
    beyond the raster ignored): a planner can then reach it from several
    directions, not only along a knife edge."""
    rows, cols = blocked.shape
    if len(pts) == 1:
        # One point (the common call): plain floats and one 3 x 3 slice.
        x, y = float(pts[0, 0]) * k, float(pts[0, 1]) * k
        if not (x >= 0 and y >= 0 and x <= cols and y <= rows):
            return np.zeros(1, dtype=bool)
        r, c = min(math.floor(y), rows - 1), min(math.floor(x), cols - 1)
        return np.array([not blocked[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2].any()])
    r, c, inside = _cells(blocked, k, pts)
    # A neighbour beyond the raster, clipped back in, is the point's own row or column: one of the 9.
    d = np.array([-1, 0, 1])
    near = blocked[np.clip(r[:, None, None] + d[:, None], 0, rows - 1), np.clip(c[:, None, None] + d, 0, cols - 1)]
    return inside & ~near.any(axis=(1, 2))


def attach_point(problem: PlanningProblem, p: ArrayLike, reach: float = 3.0) -> NDArray[np.float64] | None:
    """``p`` if it has room (its sub-cell and their neighbours free), else the nearest
    point with room within ``reach`` cells that an exactly valid straight motion
    joins to ``p``, else ``None``.

    Candidates lie on 32 rays from ``p`` (so motions along a wall the robot
    touches are found) every eighth of a cell.
    """
    p = np.asarray(p, dtype=float)
    k = problem.cells_per_unit
    if problem.lattice:
        return _attach_exact(problem, p, reach)
    if _roomy(problem.blocked, k, p.reshape(1, 2))[0]:
        return p
    return _attach_on_rays(problem, p, reach, lambda pts: _roomy(problem.blocked, k, pts))


def _attach_on_rays(problem: PlanningProblem, p: NDArray, reach: float,
                    free: Callable[[NDArray], NDArray[np.bool_]]) -> NDArray[np.float64] | None:
    """The nearest point on :func:`attach_point`'s rays from ``p`` within the bounds that ``free``
    accepts ((M, 2) points -> (M,) bools) and an exactly valid straight motion joins to ``p``."""
    ang = np.arange(32) * (np.pi / 16)
    dist = np.arange(1, int(reach * 8) + 1) / 8.0
    pts = (p[None, None, :] + dist[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]).reshape(-1, 2)
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    pts = pts[np.all((pts >= lo) & (pts <= hi), axis=1)]
    pts = pts[free(pts)] if len(pts) else pts
    order = np.argsort(np.hypot(*(pts - p).T), kind="stable")
    for q in pts[order[:64]]:
        if problem.segment_ok(p, q):
            return q
    return None


def _attach_exact(problem: PlanningProblem, p: NDArray, reach: float) -> NDArray[np.float64] | None:
    """Lattice mode: ``p`` if it is a valid state, else the nearest valid point on the rays of
    :func:`attach_point` that an exactly valid straight motion joins to ``p``."""
    valid = problem.static.validity_fn(problem.moving)
    if valid(p):
        return p
    return _attach_on_rays(problem, p, reach, lambda pts: np.array([valid(q) for q in pts], dtype=bool))


def solve(problem: PlanningProblem, config: PlannerConfig, seed: int) -> PlanResult:
    """Plan from ``problem.start`` to ``problem.goal``; pure given ``seed`` (1 <= seed < 2**31).

    The returned path starts exactly at the start and ends within the goal
    tolerance; every motion of it passed OMPL's check at ``config.resolution``
    against the raster (plus the exact attach segments at its ends).
    """
    t_begin = time.perf_counter()
    empty = np.empty((0, 2))
    spec = planner_spec(config.planner)
    start = np.asarray(problem.start, dtype=float)
    goal = np.asarray(problem.goal, dtype=float)
    s_attach = attach_point(problem, start)
    if s_attach is None:
        return PlanResult(PlanStatus.INVALID_START, empty, time.perf_counter() - t_begin)
    g_attach = attach_point(problem, goal)
    if g_attach is None:
        return PlanResult(PlanStatus.INVALID_GOAL, empty, time.perf_counter() - t_begin)

    # Seed before any OMPL object exists: samplers built below draw from it.
    seed_ompl(seed)
    space = ob.RealVectorStateSpace(2)
    set_box(space, problem.lower, problem.upper)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(problem.static.validity_fn(problem.moving) if problem.lattice else
                               raster_validity_fn(problem.blocked, problem.cells_per_unit))
    si = ss.getSpaceInformation()
    # OMPL's resolution is a fraction of the space's extent.
    si.setStateValidityCheckingResolution(config.resolution / space.getMaximumExtent())
    # OMPL's own by name; a Python planner from its factory, with the raster (kept referenced until the end).
    planner = getattr(og, spec.name)(si) if spec.factory is None else spec.factory(si, problem)
    ss.setPlanner(planner)
    s = space.allocState()
    s[0], s[1] = float(s_attach[0]), float(s_attach[1])
    g = space.allocState()
    g[0], g[1] = float(g_attach[0]), float(g_attach[1])
    ss.setStartAndGoalStates(s, g, max(1e-6, min(problem.goal_tolerance, 0.5)))
    objective = None
    if config.objective == "clearance":
        # Referenced until the end of this call: OMPL calls it during solve and simplification.
        objective = ClearanceObjective(si, problem.blocked, problem.cells_per_unit, config.clearance_weight,
                                       config.clearance_scale)
        ss.setOptimizationObjective(objective)

    budget = Budget(spec, config)
    count = budget.count
    t_solve = time.perf_counter()
    ss.solve(budget.ptc)
    elapsed = time.perf_counter() - t_solve
    hit_budget = elapsed >= config.budget_s * 0.999 and count[0] <= config.max_iterations
    if hit_budget and not spec.threaded:
        log.warning("%s stopped by its %g s wall-clock budget: this run is not reproducible", spec.name,
                    config.budget_s)
    # A horizon plan: a Python planner's valid path toward the goal, when the problem allows one.
    partial = not ss.haveExactSolutionPath() and problem.horizon_ok and ss.haveSolutionPath() and \
        bool(getattr(planner, "last_stats", {}).get("partial"))
    if not ss.haveExactSolutionPath() and not partial:
        status = PlanStatus.APPROXIMATE if ss.haveSolutionPath() else PlanStatus.FAILED
        return PlanResult(status, empty, time.perf_counter() - t_begin, count[0], hit_budget)
    path = og.PathGeometric(ss.getSolutionPath())
    if SIMPLIFIERS[config.simplify] and objective is None:
        ps = og.PathSimplifier(si)
        for call in SIMPLIFIERS[config.simplify]:
            getattr(ps, call)(path)
    # Copy the floats out now: OMPL's states die with the setup.
    pts = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
    if objective is not None and config.simplify != "none":
        # OMPL's reduceVertices takes any valid shortcut, straight back toward
        # the footprints the objective kept clear of: keep only those that do
        # not raise the objective's cost.
        a, b = space.allocState(), space.allocState()

        def motion_ok(p: NDArray, q: NDArray) -> bool:
            a[0], a[1] = float(p[0]), float(p[1])
            b[0], b[1] = float(q[0]), float(q[1])
            return bool(si.checkMotion(a, b))

        pts = reduce_vertices(pts, objective.cost.segment_cost, motion_ok)
    # Join the exact start and goal by the attach segments (checked exactly);
    # a plan that cannot be joined to the goal is not a plan.
    pieces = [pts]
    if not np.array_equal(pts[0], start):
        pieces.insert(0, start[None, :])
    if partial:
        return PlanResult(PlanStatus.PARTIAL, np.vstack(pieces), time.perf_counter() - t_begin, count[0], hit_budget)
    tail = pts[-1]
    for q in (g_attach, goal):
        if np.array_equal(tail, q):
            continue
        if not problem.segment_ok(tail, q):
            return PlanResult(PlanStatus.FAILED, empty, time.perf_counter() - t_begin, count[0], hit_budget)
        pieces.append(q[None, :])
        tail = q
    out = np.vstack(pieces)
    return PlanResult(PlanStatus.EXACT, out, time.perf_counter() - t_begin, count[0], hit_budget)


set_ompl_verbosity(False)
