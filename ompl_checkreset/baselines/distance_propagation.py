"""Willms and Yang's distance-propagating dynamic system (IEEE Trans. SMC-B 36(4), 2006).

Every grid cell holds an estimate of the distance to the nearest target.
Targets hold 0, barrier cells a large value, and every other cell takes the
minimum over its 8 neighbours of (neighbour's value + step length, 1 or
sqrt 2); a diagonal step is allowed only where both orthogonal neighbours are
free (no corner cutting, the Moving AI convention). The robot steps to the
neighbour its cell points to.

Arrays are indexed ``[row = y, col = x]``; targets are given as ``(x, y)``
cells. All updates are whole-grid numpy operations; no Python loop runs over
cells.

:func:`jacobi_sweep` is the update in its general form (any per-move costs);
:class:`Propagator` computes the same values, bit for bit, for the costs the
system uses (step length, optionally plus a per-cell penalty) several times
faster, and is what the baseline policy sweeps with. The converged field
(:func:`distance_field`) is the system's fixed point, computed by Dijkstra.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

BARRIER = 1e9  # value reported for barrier cells
SQRT2 = math.sqrt(2.0)

# (d_row, d_col, step length) of the 8 neighbour moves.
MOVES = [(dr, dc, SQRT2 if dr and dc else 1.0) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc]


def shift(a: NDArray, dr: int, dc: int, fill) -> NDArray:
    """``out[r, c] = a[r + dr, c + dc]`` (``fill`` outside the array)."""
    h, w = a.shape
    out = np.full_like(a, fill)
    rs, re = max(0, -dr), min(h, h - dr)
    cs, ce = max(0, -dc), min(w, w - dc)
    out[rs:re, cs:ce] = a[rs + dr : re + dr, cs + dc : ce + dc]
    return out


def move_costs(free: NDArray[np.bool_]) -> list[NDArray[np.float64]]:
    """Per move of :data:`MOVES`, the cost of stepping from the neighbour into each cell:
    the step length where allowed (both cells free, and for diagonals both
    orthogonal neighbours free), ``inf`` elsewhere."""
    out = []
    for dr, dc, step in MOVES:
        ok = free & shift(free, dr, dc, False)
        if dr and dc:
            ok &= shift(free, dr, 0, False) & shift(free, 0, dc, False)
        out.append(np.where(ok, step, np.inf))
    return out


def jacobi_sweep(values: NDArray, costs: list[NDArray[np.float64]], target_mask: NDArray[np.bool_]) -> NDArray:
    """One whole-grid update of the dynamic system: every non-target cell takes
    min over its neighbours of (value + step cost); targets stay 0. Values may
    rise as well as fall (the cell's own old value is not in the minimum).

    The general form, for any ``costs`` (one array per move of :data:`MOVES`);
    :class:`Propagator` is the fast form for ``move_costs(free)`` (+ a penalty)."""
    h, w = values.shape
    new = np.full_like(values, np.inf)
    for (dr, dc, _), cost in zip(MOVES, costs, strict=True):
        # new[r, c] = min(new[r, c], values[r + dr, c + dc] + cost[r, c]) on the overlap.
        rs, re, cs, ce = max(0, -dr), min(h, h - dr), max(0, -dc), min(w, w - dc)
        cand = values[rs + dr : re + dr, cs + dc : ce + dc] + cost[rs:re, cs:ce]
        np.minimum(new[rs:re, cs:ce], cand, out=new[rs:re, cs:ce])
    new[target_mask] = 0.0
    return new


_INF_BITS = np.uint64(0x7FF0000000000000)  # the bit pattern of +inf (0 is +0.0)
CHUNK_CELLS = 16384  # cells per chunk of a sweep: 7 arrays of it (900 kB) stay in a 1 MB L2 cache


def _inf_where_not(mask: NDArray[np.bool_], out: NDArray[np.float64], scratch: NDArray[np.bool_]) -> None:
    """``out = where(mask, 0.0, inf)``, written through the bit patterns (3x faster than ``np.where``)."""
    np.logical_not(mask, out=scratch)
    np.multiply(scratch.view(np.uint8), _INF_BITS, out=out.view(np.uint64))


class Propagator:
    """Whole-grid Jacobi sweeps of the dynamic system, for the costs it uses.

    The same values, bit for bit, as :func:`jacobi_sweep` with
    ``move_costs(free)`` (plus a per-cell ``penalty`` added to every move
    into the cell, as the clearance variant does), computed in preallocated
    buffers and in fewer passes:

    * the grid lives in a flat array with a one-cell border of barriers, so
      every neighbour is a constant offset and every pass is one contiguous
      numpy operation on views (no shifted copies, no temporaries);
    * rounding is monotone, so ``min_n fl(v_n + c) == fl(min_n v_n + c)``:
      the four straight moves and the four diagonals each take one addition
      of the cell's step cost after the minimum, not four;
    * barrier cells are held at ``inf`` (the model's "held high") from the
      moment they become barriers, so a straight move needs no mask; a
      diagonal is masked by its 2 x 2 block being free (no corner cutting);
    * between :meth:`set_free` calls only the cells whose freedom changed
      (and the blocks around them) are updated;
    * a cell's new value depends only on its 3 x 3 neighbourhood, so when few
      cells changed (their values in the last sweep, or their freedom since)
      a sweep recomputes only the cells within one of them (at most
      ``sparse_limit``; the default leaves grids under about 160 x 160 to
      whole-grid sweeps) and every other cell keeps its value, as a
      whole-grid sweep would leave it. With a per-cell penalty or a target
      that is a barrier every sweep is whole-grid.

    The field is :attr:`field` (``[H, W]``, a view into the buffers, valid
    until the next :meth:`sweep`, :meth:`set_free` or :meth:`load`).
    """

    def __init__(self, target_mask: ArrayLike, sparse_limit: int | None = None):
        target_mask = np.asarray(target_mask, dtype=bool)
        h, w = target_mask.shape
        self.shape = (h, w)
        self._W = W = w + 2
        n = (h + 2) * W
        # Cells swept: flat [lo, hi), padded rows 1..h (their side padding swept too: it stays inf).
        self._lo, self._hi = lo, hi = W + 1, n - W - 1
        self._free = np.zeros(n, dtype=bool)  # padded free mask (border: barrier)
        self._scratch_n = np.zeros(n, dtype=bool)
        self._block = np.zeros(n, dtype=bool)  # block[j]: the 2 x 2 block with top-left j is free
        self._hold = np.full(n, np.inf)  # 0 free, inf barrier: added to hold barriers high
        self._straight = np.full(n, np.inf)  # cost of a straight move into the cell (inf: barrier)
        self._diag_mask = np.full(n, np.inf)  # per block: 0 free (sqrt 2 when folded), inf not
        self._diag_cost: NDArray | None = None  # per cell sqrt 2 + penalty; None: folded into the mask
        self._vals = [np.full(n, np.inf), np.full(n, np.inf)]
        self._cur = 0
        # Swept in chunks of rows small enough for the working set to stay in cache.
        rows = max(1, CHUNK_CELLS // W)
        self._chunks = [(a, min(a + rows * W, hi)) for a in range(lo, hi, rows * W)]
        size = self._chunks[0][1] - self._chunks[0][0]
        self._s, self._d, self._t = np.empty(size), np.empty(size), np.empty(size)
        self._wv = np.full(n, np.inf)
        self._incoming = np.zeros(n, dtype=bool)  # set_free's new mask (its border stays False)
        padded_targets = np.zeros((h + 2, W), dtype=bool)
        padded_targets[1:-1, 1:-1] = target_mask
        self._targets = np.flatnonzero(padded_targets)
        self._ready = False
        self._leaky = False  # a target is a barrier: mask the values every sweep
        # Cells where the two value buffers may differ or whose inputs changed since the last sweep
        # (None: not known, sweep the whole grid); a sweep recomputes only their 3 x 3 neighbourhood
        # when it holds at most sparse_limit cells. Measured: a whole-grid sweep costs about 5 ns a
        # cell, a sparse one about 70 us + 0.4 ns a cell of the grid + 65 ns a cell swept; the default
        # keeps a margin (no sparse sweeps below about 160 x 160).
        self._seed: NDArray | None = None
        self._sparse_limit = max(0, n // 24 - 1000) if sparse_limit is None else int(sparse_limit)
        self._backoff = 0  # whole-grid sweeps left before tracking changes again
        self._mark = np.zeros(n, dtype=bool)
        self._nbhd = np.array([dr * W + dc for dr in (-1, 0, 1) for dc in (-1, 0, 1)])
        self._views = [self._make_views(k) for k in (0, 1)]

    def _grid(self, a: NDArray) -> NDArray:
        return a.reshape(self.shape[0] + 2, self._W)[1:-1, 1:-1]

    def _make_views(self, k: int) -> list[tuple]:
        """Per chunk: the views one sweep from buffer ``k`` into the other reads and writes."""
        W = self._W
        v, out, wv, dm = self._vals[k], self._vals[1 - k], self._wv, self._diag_mask
        views = []
        for a, b in self._chunks:

            def at(x, o, a=a, b=b):
                return x[a + o : b + o]

            m = b - a
            straight = tuple(tuple(at(src, o) for o in (-1, 1, -W, W)) for src in (v, wv))
            # A diagonal into i from i + o is allowed when the 2 x 2 block the two cells
            # span is free: its top-left is i + q.
            diag = tuple((at(v, o), at(dm, q)) for o, q in ((-W - 1, -W - 1), (-W + 1, -W), (W - 1, -1), (W + 1, 0)))
            views.append((straight, diag, at(out, 0), at(self._straight, 0), self._s[:m], self._d[:m], self._t[:m],
                          (a - self._lo, b - self._lo)))
        return views

    @property
    def field(self) -> NDArray[np.float64]:
        """The current field, ``[H, W]`` (a read-only view into the buffers)."""
        f = self._grid(self._vals[self._cur])
        f.flags.writeable = False
        return f

    def set_free(self, free: ArrayLike, penalty: ArrayLike | None = None) -> None:
        """The barriers (``free`` is ``False`` there) and the per-cell ``penalty`` of the next sweeps.

        Cells that become barriers are held at ``inf`` in the current field.
        """
        free = np.asarray(free, dtype=bool)
        if free.shape != self.shape:
            raise ValueError(f"free must have shape {self.shape}, got {free.shape}")
        W, n = self._W, self._free.size
        fp = self._free
        if not self._ready:
            self._grid(fp)[...] = free
            changed = None
        else:
            new = self._incoming
            self._grid(new)[...] = free
            changed = np.flatnonzero(new != fp)  # interior cells only: the borders never change
            if len(changed) > n // 16:
                fp[...] = new
                changed = None
            else:
                fp[changed] = new[changed]
        fold = penalty is None
        if changed is None or fold != (self._diag_cost is None):
            _inf_where_not(fp, self._hold, self._scratch_n)
            b = self._block
            np.logical_and(fp[: -W - 1], fp[1:-W], out=b[: -W - 1])
            b[: -W - 1] &= fp[W:-1]
            b[: -W - 1] &= fp[W + 1 :]
            _inf_where_not(b, self._diag_mask, self._scratch_n)
            if fold:
                self._diag_mask += SQRT2
            np.add(self._hold, 1.0, out=self._straight)
        else:
            self._hold[changed] = np.where(fp[changed], 0.0, np.inf)
            self._straight[changed] = self._hold[changed] + 1.0
            # The blocks holding a changed cell (repeats are harmless: the same value is written).
            blocks = np.concatenate([changed, changed - 1, changed - W, changed - W - 1])
            ok = fp[blocks] & fp[blocks + 1] & fp[blocks + W] & fp[blocks + W + 1]
            self._block[blocks] = ok
            self._diag_mask[blocks] = np.where(ok, SQRT2 if fold else 0.0, np.inf)
        if not fold:
            pen = np.zeros((self.shape[0] + 2, W))
            self._grid(pen)[...] = penalty
            pen = pen.ravel()
            # fl(step + penalty), as move_costs(free)[k] + penalty gives it.
            np.add(self._hold, 1.0 + pen, out=self._straight)
            self._diag_cost = (SQRT2 + pen)[self._lo : self._hi]
        else:
            self._diag_cost = None
        self._leaky = not fp[self._targets].all()
        if changed is None or self._seed is None or not fold or self._leaky:
            self._seed = None
        else:
            self._seed = np.concatenate([self._seed, changed])
        self._ready = True
        v = self._vals[self._cur]
        np.add(v, self._hold, out=v)

    def load(self, values: ArrayLike) -> None:
        """Make ``values`` (``[H, W]``) the current field (barrier cells held at ``inf``)."""
        if not self._ready:
            raise RuntimeError("call set_free before load")
        v = self._vals[self._cur]
        self._grid(v)[...] = values
        np.add(v, self._hold, out=v)
        self._seed = None

    def sweep(self, sweeps: int = 1) -> None:
        """Run ``sweeps`` whole-grid Jacobi sweeps."""
        if not self._ready:
            raise RuntimeError("call set_free before sweep")
        for _ in range(sweeps):
            k = self._cur
            v, out = self._vals[k], self._vals[1 - k]
            cells = self._dirty_cells()
            if cells is not None:
                self._sweep_cells(v, out, cells)
            else:
                self._sweep_all(k)
                out[self._targets] = 0.0
                # Track the changes (for the next sweep to be sparse) only where it may pay.
                tracked = (self._sparse_limit > 0 and not self._leaky and self._diag_cost is None
                           and self._backoff == 0)
                self._seed = np.flatnonzero(out != v) if tracked else None
                if self._seed is not None and len(self._seed) > self._sparse_limit:
                    self._seed, self._backoff = None, 8
                elif not tracked:
                    self._backoff = max(0, self._backoff - 1)
            self._cur = 1 - k

    def _dirty_cells(self) -> NDArray | None:
        """The sorted cells whose value the next sweep may change (3 x 3 around the seed), or ``None``
        for a whole-grid sweep."""
        seed = self._seed
        if seed is None or len(seed) * 9 > 2 * self._sparse_limit:
            return None
        mark = self._mark
        for o in self._nbhd:
            mark[seed + o] = True
        lo, hi = self._lo, self._hi
        cells = np.flatnonzero(mark[lo:hi]) + lo
        mark.fill(False)
        return cells if len(cells) <= self._sparse_limit else None

    def _sweep_cells(self, v: NDArray, out: NDArray, c: NDArray) -> None:
        """The sweep at cells ``c`` only: elsewhere nothing it reads changed, so ``out`` (which already
        equals ``v`` there: the buffers differ only at the seed) keeps its value. The same floating-point
        operations per cell as :meth:`_sweep_all` (no penalty, no barrier target: those sweep it all)."""
        W, dm = self._W, self._diag_mask
        s = np.minimum(v[c - 1], v[c + 1])
        np.minimum(s, v[c - W], out=s)
        np.minimum(s, v[c + W], out=s)
        s += self._straight[c]
        d = v[c - W - 1] + dm[c - W - 1]
        np.minimum(d, v[c - W + 1] + dm[c - W], out=d)
        np.minimum(d, v[c + W - 1] + dm[c - 1], out=d)
        np.minimum(d, v[c + W + 1] + dm[c], out=d)
        np.minimum(s, d, out=s)
        out[c] = s
        out[self._targets] = 0.0
        self._seed = c[out[c] != v[c]]

    def _sweep_all(self, k: int) -> None:
        """The whole-grid sweep from buffer ``k`` into the other, chunk by chunk."""
        diag_cost = self._diag_cost
        if self._leaky:
            np.add(self._vals[k], self._hold, out=self._wv)
        src = 1 if self._leaky else 0
        for straight, diag, out, straight_cost, s, dd, t, (ca, cb) in self._views[k]:
            a, b, c, d = straight[src]
            np.minimum(a, b, out=s)
            np.minimum(s, c, out=s)
            np.minimum(s, d, out=s)
            np.add(s, straight_cost, out=s)
            (v0, m0), (v1, m1), (v2, m2), (v3, m3) = diag
            np.add(v0, m0, out=dd)
            np.add(v1, m1, out=t)
            np.minimum(dd, t, out=dd)
            np.add(v2, m2, out=t)
            np.minimum(dd, t, out=dd)
            np.add(v3, m3, out=t)
            np.minimum(dd, t, out=dd)
            if diag_cost is not None:
                np.add(dd, diag_cost[ca:cb], out=dd)
            np.minimum(s, dd, out=out)

    def settled(self) -> bool:
        """Whether the last :meth:`sweep` left the field as it was (a fixed point: so will every later one)."""
        return np.array_equal(self._vals[0], self._vals[1])


def _grid_graph(free: NDArray[np.bool_]):
    """The 8-connected, no-corner-cutting grid graph of ``free`` as CSR, in padded flat indexing.

    Every swept cell has 8 edge slots, one per move; a move that is not
    allowed weighs ``inf`` (Dijkstra with a finite ``limit`` never takes it).
    """
    from scipy.sparse import csr_array

    h, w = free.shape
    W = w + 2
    fp = np.zeros((h + 2, W), dtype=bool)
    fp[1:-1, 1:-1] = free
    f = fp.ravel()
    n = f.size
    lo, hi = W + 1, n - W - 1
    m = hi - lo
    weights = np.empty((m, 8))
    here = f[lo:hi]
    offsets = np.empty(8, dtype=np.int32)
    for k, (dr, dc, step) in enumerate(MOVES):
        o = dr * W + dc
        ok = here & f[lo + o : hi + o]
        if dr and dc:
            ok &= f[lo + dr * W : hi + dr * W] & f[lo + dc : hi + dc]
        weights[:, k] = np.where(ok, step, np.inf)
        offsets[k] = o
    indices = np.arange(lo, hi, dtype=np.int32)[:, None] + offsets
    indptr = np.empty(n + 1, dtype=np.int32)
    indptr[: lo + 1] = 0
    indptr[lo + 1 : hi + 1] = np.arange(8, 8 * m + 1, 8, dtype=np.int32)
    indptr[hi + 1 :] = 8 * m
    return csr_array((weights.ravel(), indices.ravel(), indptr), shape=(n, n)), W


def _hops_bound(pred: NDArray, reached: NDArray[np.bool_]) -> int:
    """The deepest node of the predecessor tree (edges from a root), by pointer jumping."""
    par = pred.astype(np.int64)
    roots = par < 0
    par[roots] = np.flatnonzero(roots)
    depth = (~roots).astype(np.int64)
    while True:
        up = par[par]
        if np.array_equal(up, par):
            break
        depth += depth[par]
        par = up
    return int(depth[reached].max(initial=0))


def _fixed_point(free: NDArray[np.bool_], target_mask: NDArray[np.bool_]) -> tuple[NDArray[np.float64], int]:
    """The dynamic system's fixed point by Dijkstra, and a number of sweeps from scratch that reaches it.

    The fixed point of ``v(c) = min_n fl(v(n) + cost)`` with positive costs
    is unique, and Dijkstra's labels satisfy it exactly in floating point
    (a neighbour that could lower a label is settled before it, and
    ``fl(a + w) >= a``), so they equal the converged sweeps bit for bit.
    The sweep count is the depth of Dijkstra's predecessor tree: every edge
    of it is tight (``fl(v(parent) + cost) == v(child)``), so that many
    Jacobi sweeps from scratch reach every value; it bounds the sweeps the
    system needs from above.
    """
    from scipy.sparse.csgraph import dijkstra

    h, w = free.shape
    g, W = _grid_graph(free)
    padded_targets = np.zeros((h + 2, W), dtype=bool)
    padded_targets[1:-1, 1:-1] = target_mask
    sources = np.flatnonzero(padded_targets)
    if not len(sources):
        return np.full((h, w), np.inf), 0
    limit = np.finfo(float).max  # finite: an inf-weight slot (a move not allowed) is never taken
    if len(sources) == 1:  # scipy's single-source search is a third faster than its multi-source one
        dist, pred = dijkstra(g, indices=sources[0], return_predecessors=True, limit=limit)
    else:
        dist, pred, _ = dijkstra(g, indices=sources, min_only=True, return_predecessors=True, limit=limit)
    hops = _hops_bound(pred, np.isfinite(dist))
    return dist.reshape(h + 2, W)[1:-1, 1:-1].copy(), hops


def distance_field(
    free: ArrayLike, targets: ArrayLike, sweeps: int | None = None
) -> tuple[NDArray[np.float64], int]:
    """The dynamic system's field: (values [H, W], sweeps).

    Args:
        free: bool [H, W], ``True`` where the robot may be (row = y, col = x).
        targets: int [K, 2] target cells as (x, y); they must be free.
        sweeps: ``None`` gives the converged field (the fixed point: the
            8-connected, no-corner-cutting geodesic distance), computed by
            Dijkstra; an integer gives the field after that many whole-grid
            Jacobi sweeps of the dynamic system from scratch (every cell
            ``inf`` but the targets), by Dijkstra when the predecessor tree
            proves that many sweeps reach the fixed point, else by sweeping.

    Returns the field and, for ``sweeps=None``, a number of Jacobi sweeps
    from scratch that reaches it (an upper bound on the sweeps to
    convergence); for an integer, that integer. Free cells that cannot reach
    a target hold ``inf``; barrier cells hold :data:`BARRIER`.
    """
    free = np.asarray(free, dtype=bool)
    t = np.asarray(targets, dtype=int).reshape(-1, 2)
    h, w = free.shape
    if t.size and (np.any(t < 0) or np.any(t[:, 0] >= w) or np.any(t[:, 1] >= h)):
        raise ValueError(f"targets must be (x, y) cells inside the {w} x {h} grid")
    if t.size and not free[t[:, 1], t[:, 0]].all():
        raise ValueError("targets must be free cells")
    target_mask = np.zeros_like(free)
    target_mask[t[:, 1], t[:, 0]] = True
    v, done = _fixed_point(free, target_mask)
    if sweeps is not None:
        k = int(sweeps)
        if k < done:
            # Not provably converged in k sweeps: sweep (stopping once a sweep changes nothing).
            prop = Propagator(target_mask)
            prop.set_free(free)
            start = np.full(free.shape, np.inf)
            start[target_mask] = 0.0
            prop.load(start)
            for _ in range(k):
                prop.sweep()
                if prop.settled():
                    break
            v = np.array(prop.field)
        done = k
    v[~free] = BARRIER
    return v, done


def descend(values: NDArray, cell_xy: tuple[int, int], free: NDArray[np.bool_] | None = None
            ) -> tuple[int, int] | None:
    """The neighbour (x, y) of ``cell_xy`` that its value points to (lowest value + step), or ``None``.

    ``None`` when no allowed neighbour has a finite value.
    """
    x, y = cell_xy
    h, w = values.shape
    best, arg = np.inf, None
    for dr, dc, step in MOVES:
        r, c = y - dr, x - dc  # the neighbour we would step to
        if not (0 <= r < h and 0 <= c < w):
            continue
        if free is not None and (not free[r, c] or (dr and dc and not (free[y - dr, x] and free[y, x - dc]))):
            continue
        val = values[r, c] + step
        if val < best:
            best, arg = val, (c, r)
    return arg if np.isfinite(best) and best < BARRIER else None
