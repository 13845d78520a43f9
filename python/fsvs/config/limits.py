"""Point counts the core requires of its inputs (one place for the Python side).

The core (:mod:`fsvs._fsvs`) checks these itself and does not export them as
constants; they are written here once so that the scenario checker, the target
builders and the image commands give the same rule before a core call.
"""

from __future__ import annotations

__all__ = ["MIN_CONTOUR_POINTS", "MIN_POINT_FEATURES"]

#: The contour functions and contour laws need at least this many points.
MIN_CONTOUR_POINTS = 8
#: Point IBVS (and a target given as points) needs at least this many points.
MIN_POINT_FEATURES = 3
