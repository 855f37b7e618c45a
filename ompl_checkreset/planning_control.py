"""The OMPL control bridge for the differential drive: ``ompl.control`` planning of a unicycle.

Used by :class:`ompl_checkreset.policies.curved.ControlReplanner`. The state
space is ``ob.SE2StateSpace`` (x, y, heading), the control space a 2D
``oc.RealVectorControlSpace``: linear speed ``v`` in ``[0, v_max]`` and
angular speed ``w`` in ``[-max_turn_rate, max_turn_rate]``. The state
propagator (:func:`unicycle`, installed with ``setStatePropagator``)
integrates the unicycle exactly: an arc of radius ``v / w``, a straight line
when ``w == 0``, a turn in place when ``v == 0``. The propagation step is the
simulation's ``dt`` and every control lasts a whole number of steps
(``setMinMaxControlDuration(1, max_control_steps)``), so every step of a plan
the robot drives is one constant control: its chord is the chord of one arc
(the motion ``kinematics.violations`` accepts for the model) and its heading
turns by at most ``max_turn_rate * dt``.

Validity of a pose is the SE2 bridge's (``planning_se2.state_validity``: the
planning raster at its position, the exact disc test near the start). OMPL's
control planners check the states at each propagation step only; the plan
handed back is re-integrated from the start, step by step, with the same
closed form, and every step position is re-checked; the loop tests the
chords between them exactly against the static map and scans them against
the footprints.

Planners (``PlannerSpec.kind == "control"`` in :data:`ompl_checkreset.planning.PLANNERS`):
``oc.RRT``, ``oc.KPIECE1`` and ``oc.EST`` are OMPL's own. ``oc.SST`` and
``oc.PDST`` are in the wheel but have no constructor bound (their
bindings are marked "TODO IMPLEMENT" in ompl 2.0.1), so ``SST`` is
:class:`ompl_checkreset.planners.sst.SST`, OMPL's algorithm written in Python on
the same ``oc.SpaceInformation`` (its propagation goes through
``propagateWhileValid``, so through the same propagator and checker), and
PDST is not offered.

Determinism as in ``planning.py``: ``seed_ompl`` before any OMPL object,
iteration-count termination, the wall clock as a safety net; SST draws from
a numpy generator seeded with the same seed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import control as oc

from ompl_checkreset.errors import ConfigError
from ompl_checkreset.kinematics import wrap
from ompl_checkreset.planning import Budget, PlannerConfig, PlanStatus, planner_spec, seed_ompl, set_box
from ompl_checkreset.planning_se2 import START_ROOM, SE2Goal
from validity.ompl_adapter import raster_validity_fn

MAX_CONTROL_STEPS = 10  # the longest a control lasts, steps: short enough that a turn can follow soon


def unicycle(x: float, y: float, h: float, v: float, w: float, duration: float) -> tuple[float, float, float]:
    """The unicycle's pose after ``duration`` at linear speed ``v`` and angular speed ``w`` from
    ``(x, y, h)``, exactly: an arc of radius ``v / w``, a straight line when ``w == 0``."""
    # As the chord of the arc: length v d sin(a) / a with a = w d / 2, leaving at h + a. The radius form
    # r (sin h1 - sin h) loses r * 1e-16 to cancellation: 1e-4 cells at w = 1e-12.
    a = 0.5 * w * duration
    ratio = math.sin(a) / a if abs(a) > 1e-4 else 1.0 - a * a / 6.0  # sin(a)/a, its series below 1e-4
    chord = v * duration * ratio
    return x + chord * math.cos(h + a), y + chord * math.sin(h + a), h + w * duration


@dataclass(frozen=True)
class ControlProblem:
    """One planning query for a differential drive.

    Attributes:
        blocked, cells_per_unit, lower, upper: the planning raster and bounds (as ``SE2Problem``).
        start: ``(x, y, heading)``.
        goal: ``(x, y)``; reached within ``goal_tolerance`` cells.
        goal_heading: required heading at the goal (``None``: any), within ``heading_tolerance`` rad.
        v_max: linear speed bound, cells per time unit.
        max_turn_rate: angular speed bound, radians per time unit.
        dt: the propagation step (the simulation's step), time units.
        exact_free: as ``SE2Problem.exact_free``.
    """

    blocked: NDArray[np.bool_]
    cells_per_unit: int
    lower: tuple[float, float]
    upper: tuple[float, float]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    v_max: float
    max_turn_rate: float
    dt: float = 1.0
    goal_tolerance: float = 0.5
    goal_heading: float | None = None
    heading_tolerance: float = 0.3
    exact_free: Callable[[float, float], bool] | None = None


@dataclass(frozen=True)
class ControlPlan:
    """How a control solve ended.

    Attributes:
        status: how it ended.
        poses: ``(M, 3)`` the robot's pose at each step of ``dt`` from the start (empty unless EXACT).
        controls: ``(M - 1, 2)`` the ``(v, w)`` of each step.
        planning_time_s: wall time of the call.
        iterations: termination-condition evaluations used.
    """

    status: PlanStatus
    poses: NDArray[np.float64]
    controls: NDArray[np.float64]
    planning_time_s: float
    iterations: int = 0


def _validity(problem: ControlProblem) -> Callable[[float, float], bool]:
    valid_xy = raster_validity_fn(problem.blocked, problem.cells_per_unit)
    (lx, ly), (hx, hy) = problem.lower, problem.upper
    sx, sy = float(problem.start[0]), float(problem.start[1])
    near = problem.exact_free

    def valid(x: float, y: float) -> bool:
        if not (lx <= x <= hx and ly <= y <= hy):
            return False
        if near is not None and math.hypot(x - sx, y - sy) <= START_ROOM:
            return bool(near(x, y))
        return valid_xy((x, y))

    return valid


def solve_control(problem: ControlProblem, config: PlannerConfig, seed: int) -> ControlPlan:
    """Plan controls from ``problem.start`` to the goal with the control planner ``config.planner``; pure
    given ``seed``. The poses start at the start pose exactly, one per step of ``problem.dt``, each
    valid; consecutive poses are one constant control apart."""
    t_begin = time.perf_counter()
    spec = planner_spec(config.planner)
    if spec.kind != "control":
        raise ConfigError("planner", f"{config.planner} is not a control planner")
    empty, none = np.empty((0, 3)), np.empty((0, 2))
    valid = _validity(problem)
    sx, sy, sh = (float(v) for v in problem.start)
    dt = float(problem.dt)
    seed_ompl(seed)
    space = ob.SE2StateSpace()
    set_box(space, problem.lower, problem.upper)
    cspace = oc.RealVectorControlSpace(space, 2)
    cb = ob.RealVectorBounds(2)
    cb.setLow(0, 0.0)
    cb.setHigh(0, float(problem.v_max))
    cb.setLow(1, -float(problem.max_turn_rate))
    cb.setHigh(1, float(problem.max_turn_rate))
    cspace.setBounds(cb)
    si = oc.SpaceInformation(space, cspace)

    def propagate(s, c, duration: float, out) -> None:
        x, y, h = unicycle(s.getX(), s.getY(), s.getYaw(), c[0], c[1], duration)
        out.setXY(x, y)
        out.setYaw(float(wrap(h)))

    si.setStateValidityChecker(lambda s: valid(s.getX(), s.getY()))
    si.setStatePropagator(propagate)
    si.setPropagationStepSize(dt)
    si.setMinMaxControlDuration(1, MAX_CONTROL_STEPS)
    si.setup()
    start = space.allocState()
    start.setXY(sx, sy)
    start.setYaw(sh)
    if not si.isValid(start):
        return ControlPlan(PlanStatus.INVALID_START, empty, none, time.perf_counter() - t_begin)
    goal = SE2Goal(si, problem.goal, problem.goal_tolerance, problem.goal_heading,
                   problem.heading_tolerance, np.random.default_rng(seed))
    ss = oc.SimpleSetup(si)
    ss.setStartState(start)
    ss.setGoal(goal)
    # OMPL's own by name; SST from its factory (kept referenced until the end of the solve).
    planner = spec.factory(si, seed) if spec.factory is not None else getattr(oc, spec.ompl_name or spec.name)(si)
    ss.setPlanner(planner)
    budget = Budget(spec, config)
    ss.solve(budget.ptc)
    if not ss.haveExactSolutionPath():
        status = PlanStatus.APPROXIMATE if ss.haveSolutionPath() else PlanStatus.FAILED
        return ControlPlan(status, empty, none, time.perf_counter() - t_begin, budget.count[0])
    path = ss.getSolutionPath()
    # Copy the controls out now (OMPL's objects die with the setup); durations are whole steps.
    steps = []
    for i in range(path.getControlCount()):
        c = path.getControl(i)
        n = round(path.getControlDuration(i) / dt)
        steps += [(float(c[0]), float(c[1]))] * n
    controls = np.asarray(steps, dtype=float).reshape(-1, 2)
    poses = integrate((sx, sy, sh), controls, dt)
    # OMPL checked its own states; the poses handed on are integrated again here and re-checked.
    if len(poses) < 2 or not all(valid(x, y) for x, y, _ in poses):
        return ControlPlan(PlanStatus.FAILED, empty, none, time.perf_counter() - t_begin, budget.count[0])
    if goal.distanceGoal(_state(space, poses[-1])) > 1e-9:
        return ControlPlan(PlanStatus.FAILED, empty, none, time.perf_counter() - t_begin, budget.count[0])
    return ControlPlan(PlanStatus.EXACT, poses, controls, time.perf_counter() - t_begin, budget.count[0])


def _state(space, pose) -> object:
    s = space.allocState()
    s.setXY(float(pose[0]), float(pose[1]))
    s.setYaw(float(wrap(pose[2])))
    return s


def integrate(start: tuple[float, float, float], controls: NDArray, dt: float) -> NDArray[np.float64]:
    """Poses ``(N + 1, 3)`` of the unicycle from ``start`` under ``controls`` ``(N, 2)``, each held for
    ``dt`` (:func:`unicycle`); headings unwrapped (continuous)."""
    out = [tuple(float(v) for v in start)]
    for v, w in np.asarray(controls, dtype=float).reshape(-1, 2):
        out.append(unicycle(*out[-1], float(v), float(w), dt))
    return np.asarray(out, dtype=float)
