"""``SST``: Stable Sparse RRT (Li, Littlefield and Bekris, 2016), OMPL's ``ompl::control::SST`` written in Python.

The ompl 2.0.1 wheel has ``oc.SST`` without a constructor (its binding is
marked "TODO IMPLEMENT"), so this is the same algorithm as an
``ompl.base.Planner`` on an ``oc.SpaceInformation`` with an SE2 state space
(:mod:`ompl_checkreset.planning_control`). Each iteration:

1. sample a pose (the goal's, at its wanted heading or any, with
   probability ``goal_bias``; else uniform in the bounds);
2. *best near*: among the active nodes within ``selection_radius`` of it
   the one of least cost (time from the start), else the nearest;
3. *Monte Carlo propagation*: a uniform random control and a whole number of
   steps in ``[min, max]`` control duration, propagated by OMPL
   (``si.propagateWhileValid``: the bridge's propagator and validity checker);
   kept only when every step of it is valid (OMPL's SST does the same);
4. *sparsity*: the witness nearest the new node within ``pruning_radius``
   (a new witness if none): the new node is kept only when it is cheaper than
   that witness's representative, which it then replaces; a replaced
   representative leaves the active set and, while it has no children, the
   tree (and so on up its inactive ancestors).

It stops at the first node that satisfies the goal, then goes on for
``improve`` more iterations for a cheaper one (SST is asymptotically
near-optimal; the loop replans all the time, so a hundred iterations of
improvement are what a replan affords), or when the termination condition
(the bridge's iteration count) says so. Distances are OMPL's SE2 metric
(Euclidean plus half the heading difference), computed over numpy arrays.
Deterministic: every draw comes from a numpy generator seeded by the bridge.
"""

from __future__ import annotations

import math

import numpy as np
from ompl import base as ob
from ompl import control as oc

from ompl_checkreset.planners.common import guarded, status

HEADING_WEIGHT = 0.5  # ob.SE2StateSpace's weight of the heading in its distance


class SST(ob.Planner):
    """Stable Sparse RRT over an SE2 ``oc.SpaceInformation`` with a 2D real control space (module docstring).

    Args:
        si: the control space information (propagator, checker, step size and durations set up).
        seed: seeds every draw.
        selection_radius: best-near radius, in SE2 distance (cells).
        pruning_radius: witness radius, in SE2 distance (cells).
        goal_bias: probability of sampling the goal.
        improve: iterations after the first solution spent looking for a cheaper one.
    """

    def __init__(self, si: oc.SpaceInformation, seed: int, *, selection_radius: float = 2.0,
                 pruning_radius: float = 1.0, goal_bias: float = 0.1, improve: int = 100):
        super().__init__(si, "SST")
        self._si = si
        self._rng = np.random.default_rng(seed)
        self.selection_radius = float(selection_radius)
        self.pruning_radius = float(pruning_radius)
        self.goal_bias = float(goal_bias)
        self.improve = int(improve)
        self.nodes = 0  # nodes in the tree at the end of the last solve (for tests and notes)

    @guarded
    def solve(self, ptc):
        si = self._si
        pdef = self.getProblemDefinition()
        goal = pdef.getGoal()
        pis = ob.PlannerInputStates(self)
        s0 = pis.nextStart()
        if s0 is None:
            return status("INVALID_START")
        space = si.getStateSpace()
        bounds = space.getBounds()
        lo = np.array([bounds.low[0], bounds.low[1]])
        hi = np.array([bounds.high[0], bounds.high[1]])
        cb = si.getControlSpace().getBounds()
        clo = np.array([cb.low[0], cb.low[1]])
        chi = np.array([cb.high[0], cb.high[1]])
        dmin, dmax = si.getMinControlDuration(), si.getMaxControlDuration()
        rng = self._rng

        # Growable arrays of the tree: pose, cost (time), parent, control, steps; and the active set.
        cap = 1024
        xyh = np.empty((cap, 3))
        cost = np.empty(cap)
        parent = np.full(cap, -1, dtype=np.int64)
        ctrl = np.zeros((cap, 2))
        steps = np.zeros(cap, dtype=np.int64)
        children = np.zeros(cap, dtype=np.int64)
        active = np.zeros(cap, dtype=bool)
        alive = np.zeros(cap, dtype=bool)
        xyh[0] = (s0.getX(), s0.getY(), s0.getYaw())
        cost[0], active[0], alive[0] = 0.0, True, True
        n = 1
        wit = np.empty((cap, 3))
        rep = np.empty(cap, dtype=np.int64)
        wit[0], rep[0] = xyh[0], 0
        nw = 1

        src, dst = si.allocState(), si.allocState()
        goal_state = si.allocState()
        c = si.allocControl()
        dt = si.getPropagationStepSize()
        best, best_cost, since = -1, math.inf, 0

        def dist(points: np.ndarray, q: np.ndarray) -> np.ndarray:
            dh = np.abs((points[:, 2] - q[2] + math.pi) % (2 * math.pi) - math.pi)
            return np.hypot(points[:, 0] - q[0], points[:, 1] - q[1]) + HEADING_WEIGHT * dh

        while not ptc():
            if best >= 0:
                since += 1
                if since > self.improve:
                    break
            # 1. sample
            if rng.random() < self.goal_bias and hasattr(goal, "sampleGoal"):
                goal.sampleGoal(goal_state)
                q = np.array([goal_state.getX(), goal_state.getY(), goal_state.getYaw()])
            else:
                q = np.array([*rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)])
            # 2. best near
            idx = np.flatnonzero(active[:n])
            d = dist(xyh[idx], q)
            near = idx[d <= self.selection_radius]
            i = int(near[np.argmin(cost[near])]) if len(near) else int(idx[np.argmin(d)])
            # 3. Monte Carlo propagation through OMPL
            u = rng.uniform(clo, chi)
            k = int(rng.integers(dmin, dmax + 1))
            src.setXY(float(xyh[i, 0]), float(xyh[i, 1]))
            src.setYaw(float(xyh[i, 2]))
            c[0], c[1] = float(u[0]), float(u[1])
            if si.propagateWhileValid(src, c, k, dst) != k:
                continue
            p = np.array([dst.getX(), dst.getY(), dst.getYaw()])
            new_cost = cost[i] + k * dt
            # 4. sparsity: the nearest witness
            dw = dist(wit[:nw], p)
            j = int(np.argmin(dw))
            if dw[j] > self.pruning_radius:
                if nw == len(wit):
                    wit = np.concatenate([wit, np.empty_like(wit)])
                    rep = np.concatenate([rep, np.empty_like(rep)])
                j, nw = nw, nw + 1
                wit[j], rep[j] = p, -1
            old = int(rep[j])
            if old >= 0 and cost[old] <= new_cost:
                continue
            if n == len(xyh):
                grow = len(xyh)
                xyh = np.concatenate([xyh, np.empty((grow, 3))])
                cost = np.concatenate([cost, np.empty(grow)])
                parent = np.concatenate([parent, np.full(grow, -1, dtype=np.int64)])
                ctrl = np.concatenate([ctrl, np.zeros((grow, 2))])
                steps = np.concatenate([steps, np.zeros(grow, dtype=np.int64)])
                children = np.concatenate([children, np.zeros(grow, dtype=np.int64)])
                active = np.concatenate([active, np.zeros(grow, dtype=bool)])
                alive = np.concatenate([alive, np.zeros(grow, dtype=bool)])
            m, n = n, n + 1
            xyh[m], cost[m], parent[m], ctrl[m], steps[m] = p, new_cost, i, u, k
            active[m] = alive[m] = True
            children[i] += 1
            rep[j] = m
            if old >= 0:
                active[old] = False
                # Prune the replaced representative and its inactive ancestors while they are leaves
                # (never the start, never the best solution's chain: its nodes have children or are best).
                while old > 0 and not active[old] and children[old] == 0 and old != best:
                    alive[old] = False
                    up = int(parent[old])
                    children[up] -= 1
                    old = up
            if goal.isSatisfied(dst) and new_cost < best_cost:
                best, best_cost = m, new_cost
        self.nodes = int(alive[:n].sum())
        if best < 0:
            return status("TIMEOUT")
        chain = []
        while best > 0:
            chain.append(best)
            best = int(parent[best])
        chain.reverse()
        path = oc.PathControl(si)
        path.append(s0)
        for m in chain:
            dst.setXY(float(xyh[m, 0]), float(xyh[m, 1]))
            dst.setYaw(float(xyh[m, 2]))
            c[0], c[1] = float(ctrl[m, 0]), float(ctrl[m, 1])
            path.append(dst, c, float(steps[m] * dt))
        pdef.addSolutionPath(path, False, 0.0, self.getName())
        return status("EXACT_SOLUTION")


def sst_factory(si: oc.SpaceInformation, seed: int) -> SST:
    """An :class:`SST` for the control bridge, its radii in cells."""
    return SST(si, seed)
