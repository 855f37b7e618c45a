"""The fallback step: where to go when no plan may be followed this step.

Candidates are staying put and a full and a half step in each of
``directions`` headings. A candidate is *safe* when it keeps clear of the
map, of every footprint, lost obstacle and the unseen region over the step
(and of the other robots of a fleet), and ends where the robot can stand
(line of sight). The safe candidate ending nearest the goal is taken; if none
is safe (the robot is *cornered*, the guarantee lapses for this step), the
valid one ending farthest from every footprint.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ompl_checkreset.geometry import segments_hit_static
from ompl_checkreset.policies.belief import Belief
from ompl_checkreset.scenario import Scenario


def fallback_step(
    t: float,
    robot: NDArray,
    belief: Belief,
    scenario: Scenario,
    directions: int,
    goal: NDArray,
    peer_step_clear: Callable[[NDArray], bool] | None = None,
) -> tuple[NDArray[np.float64], bool]:
    """``(end of the step, safe)``: the fallback motion from ``robot`` over ``[t, t + dt]`` (module docstring).

    ``peer_step_clear(end)``: whether the straight step to ``end`` keeps
    clear of every other robot (fleets); a candidate that does not is never
    safe, and is avoided among the unsafe ones when possible.
    """
    sc = scenario
    ang = np.arange(directions) * (2.0 * np.pi / directions)
    unit = np.column_stack([np.cos(ang), np.sin(ang)])
    reach = sc.robot_speed * sc.dt
    cand = np.vstack([robot[None, :], robot + reach * unit, robot + 0.5 * reach * unit])
    ok = ~segments_hit_static(np.repeat(robot[None, :], len(cand), 0), cand, sc.robot_radius, sc.blocked)
    here = np.broadcast_to(robot, cand.shape)
    safe = ok & belief.segments_clear(here, cand, t, t + sc.dt)
    if belief.unseen is not None:
        safe[safe] = belief.standable(cand[safe])
    if peer_step_clear is not None:
        clear_of_peers = np.array([peer_step_clear(c) for c in cand])
        safe &= clear_of_peers
        ok_peers = ok & clear_of_peers
        if ok_peers.any():
            ok = ok_peers
    if safe.any():
        idx = np.flatnonzero(safe)
        best = idx[np.argmin(np.hypot(*(cand[idx] - goal).T), axis=0)]
        return cand[best].copy(), True
    # Nothing is provably safe: take the valid move ending farthest from all footprints.
    idx = np.flatnonzero(ok)
    clear = belief.clearance(cand[idx], t + sc.dt)
    return cand[idx[np.argmax(clear)]].copy(), False
