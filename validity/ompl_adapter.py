"""OMPL adapters over a boolean raster (``True`` = blocked).

Usable with any OMPL setup over a 2D ``RealVectorStateSpace``: install the
callable with ``SimpleSetup.setStateValidityChecker`` or wrap it in the
``StateValidityChecker`` subclass when a clearance is wanted.

The plain callable is the fast path: a C++ to Python call costs about 0.7 us
here, so the per-state work is two float reads and one array lookup.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray


def raster_validity_fn(blocked: NDArray[np.bool_], cells_per_unit: int) -> Callable[[object], bool]:
    """A validity callable for OMPL: state ``s`` is valid iff ``blocked[y*k, x*k]`` is False.

    The raster's far edges belong to its last sub-cells (so a state on the
    upper bound of the space is looked up, not refused); points beyond it are
    invalid. ``blocked`` is indexed ``[row = y, col = x]``.
    """
    k = float(cells_per_unit)
    rows, cols = blocked.shape
    # Indexing bytes is about 3x faster than a numpy scalar lookup from a
    # callback, and tobytes() is a plain memcpy (a 1000 x 1000 raster: ~0.1 ms).
    table = np.ascontiguousarray(blocked, dtype=bool).tobytes()

    def is_valid(state) -> bool:
        x = state[0] * k
        y = state[1] * k
        if 0.0 <= x < cols and 0.0 <= y < rows:  # the hot path: no clamping
            return not table[int(y) * cols + int(x)]
        if x < 0.0 or y < 0.0 or x > cols or y > rows:
            return False
        return not table[min(int(y), rows - 1) * cols + min(int(x), cols - 1)]

    return is_valid


def raster_state_validity_checker(si, blocked: NDArray[np.bool_], cells_per_unit: int):
    """An ``ompl.base.StateValidityChecker`` over the raster, with a sub-cell clearance.

    ``clearance(s)`` is the distance (cells) from ``s`` to the nearest blocked
    sub-cell centre, computed once with a Euclidean distance transform.
    """
    from ompl import base as ob
    from scipy.ndimage import distance_transform_edt

    valid = raster_validity_fn(blocked, cells_per_unit)
    dist = distance_transform_edt(~blocked) / float(cells_per_unit)
    k = float(cells_per_unit)

    class RasterChecker(ob.StateValidityChecker):
        def isValid(self, state) -> bool:  # noqa: N802 (OMPL's name)
            return valid(state)

        def clearance(self, state) -> float:
            r = min(max(int(state[1] * k), 0), dist.shape[0] - 1)
            c = min(max(int(state[0] * k), 0), dist.shape[1] - 1)
            return float(dist[r, c])

    return RasterChecker(si)
