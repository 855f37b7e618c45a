"""Validity checking against time-inflated obstacle footprints.

The pure-numpy core (:mod:`validity.footprints`, :mod:`validity.raster`) answers
"could an obstacle last seen at ``c`` at time ``t0`` be close enough to hit the
robot at point ``p`` at time ``t``?" and finds the first such point on a timed
path. :mod:`validity.ompl_adapter` wraps a raster as an OMPL validity checker;
it is the only module here that imports OMPL, and it is imported lazily.
"""

from validity.footprints import (
    SHAPES,
    Conflict,
    Footprints,
    first_conflict,
    segment_hit_times,
)
from validity.raster import footprint_raster

__all__ = ["SHAPES", "Conflict", "Footprints", "first_conflict", "footprint_raster", "segment_hit_times"]
