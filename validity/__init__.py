"""Validity checking against time-inflated obstacle footprints.

The pure-numpy core (:mod:`validity.footprints`, :mod:`validity.raster`) answers
"could an obstacle last seen at ``c`` at time ``t0`` be close enough to hit the
robot at point ``p`` at time ``t``?" and finds the first such point on a timed
path. :mod:`validity.ompl_adapter` wraps a raster as an OMPL validity checker;
it is the only module here that imports OMPL, and it is imported lazily.
:mod:`validity.risk` bounds the random walk's displacement for risk footprints.
:mod:`validity.unseen` tracks where obstacles never seen could be, from what
range-limited checks cleared.
"""

from validity.footprints import (
    SHAPES,
    Conflict,
    Footprints,
    first_conflict,
    segment_hit_times,
)
from validity.raster import footprint_raster
from validity.risk import random_walk_radius, unit_radii, unit_radius_table
from validity.unseen import UnseenRegion, first_conflict_unless_cleared, segments_clear_unless_cleared

__all__ = [
    "SHAPES",
    "Conflict",
    "UnseenRegion",
    "Footprints",
    "first_conflict",
    "first_conflict_unless_cleared",
    "footprint_raster",
    "random_walk_radius",
    "segment_hit_times",
    "segments_clear_unless_cleared",
    "unit_radii",
    "unit_radius_table",
]
