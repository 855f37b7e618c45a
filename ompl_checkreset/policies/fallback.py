"""The fallback step: where to go when no plan may be followed this step.

Candidates are staying put and a full and a half step in each of
``directions`` headings. A candidate is *safe* when it keeps clear of the
map, of every footprint, lost obstacle and the unseen region over the step
(and of the other robots of a fleet), and ends where the robot can stand
(line of sight). The safe candidate ending nearest the goal is taken; if none
is safe (the robot is *cornered*, the guarantee lapses for this step), the
valid one ending farthest from every footprint.

With escapes (:mod:`.escape`) the candidates also include the moves to the
lattice nodes within reach (the first moves of every escape), a candidate
is also safe when the arrival bounds around walls prove it, and only safe
ones whose end holds a full escape are kept if some candidate holds twice
that depth, else only those holding the deepest escape: a robot whose plan
is blocked gets clear of a trap that closes more slowly than the horizon
sees.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.scenario import Scenario

if TYPE_CHECKING:
    from ompl_checkreset.policies.escape import Escapes


@dataclass(frozen=True)
class EscapeReport:
    """What the escape test said of the chosen fallback step: the depth its end holds (up to twice
    ``horizon``; below ``horizon``, no full escape)."""

    depth: int
    horizon: int


def fallback_step(
    t: float,
    robot: NDArray,
    belief: Belief,
    scenario: Scenario,
    directions: int,
    goal: NDArray,
    peer_step_clear: Callable[[NDArray], bool] | None = None,
    escapes: Escapes | None = None,
) -> tuple[NDArray[np.float64], bool, EscapeReport | None]:
    """``(end of the step, safe, escape)``: the fallback motion from ``robot`` over ``[t, t + dt]``
    (module docstring); ``escape`` is ``None`` without escapes or when no candidate is safe.

    ``peer_step_clear(end)``: whether the straight step to ``end`` keeps
    clear of every other robot (fleets); a candidate that does not is never
    safe, and is avoided among the unsafe ones when possible.
    """
    sc = scenario
    ang = np.arange(directions) * (2.0 * np.pi / directions)
    unit = np.column_stack([np.cos(ang), np.sin(ang)])
    reach = sc.robot_speed * sc.dt
    cand = np.vstack([robot[None, :], robot + reach * unit, robot + 0.5 * reach * unit])
    if escapes is not None:
        cand = np.vstack([cand, escapes.first_moves(robot)])
    ok = ~segments_hit_static(np.repeat(robot[None, :], len(cand), 0), cand, sc.robot_radius, sc.blocked)
    here = np.broadcast_to(robot, cand.shape)
    safe = ok & belief.segments_clear(here, cand, t, t + sc.dt)
    if escapes is not None and (ok & ~safe).any():
        # The arrival bounds around walls prove some motions the Euclidean footprints do not.
        more = np.flatnonzero(ok & ~safe)
        safe[more] = escapes.segments_clear(belief, here[more], cand[more], t, t + sc.dt)
    if belief.unseen is not None and escapes is None:
        # With escapes the escape test, which bounds hidden obstacles too, takes this rule's place.
        safe[safe] = belief.standable(cand[safe])
    if peer_step_clear is not None:
        clear_of_peers = np.array([peer_step_clear(c) for c in cand])
        safe &= clear_of_peers
        ok_peers = ok & clear_of_peers
        if ok_peers.any():
            ok = ok_peers
    if safe.any():
        idx = np.flatnonzero(safe)
        report = None
        if escapes is not None:
            # The deepest escape, up to twice the horizon. If some candidate holds that much there is
            # room to spare: any candidate holding a full escape will do. If none does, a trap may be
            # closing more slowly than the horizon sees: keep the deepest.
            horizon = escapes.horizon
            depths = escapes.depth_of(belief, cand[idx], t + sc.dt, 2 * horizon)
            depth = int(depths.max())
            idx = idx[depths >= (horizon if depth == 2 * horizon else depth)]
            report = EscapeReport(depth, horizon)
        best = idx[np.argmin(np.hypot(*(cand[idx] - goal).T), axis=0)]
        return cand[best].copy(), True, report
    # Nothing is provably safe: take the valid move ending farthest from all footprints.
    idx = np.flatnonzero(ok)
    clear = belief.clearance(cand[idx], t + sc.dt)
    return cand[idx[np.argmax(clear)]].copy(), False, None
