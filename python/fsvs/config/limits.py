"""Point counts the core requires of its inputs (one place for the Python side).

The core (:mod:`fsvs._fsvs`) checks these itself and does not export them as
constants; they are written here once so that the scenario checker, the target
builders and the image commands give the same rule before a core call.
"""

from __future__ import annotations

__all__ = [
    "MAX_ITERATIONS",
    "MAX_TARGET_POINTS",
    "MAX_TRAJECTORY_POINTS",
    "MIN_CONTOUR_POINTS",
    "MIN_POINT_FEATURES",
]

#: The contour functions and contour laws need at least this many points.
MIN_CONTOUR_POINTS = 8
#: Point IBVS (and a target given as points) needs at least this many points.
MIN_POINT_FEATURES = 3

# Bounds of a simulated run (docs/scenarios.md, "Bounds"): values beyond them are
# refused when the file is read, naming the key, instead of running out of memory
# or for days.

#: Most points of a scenario's target (a 10^6-point run takes seconds a step).
MAX_TARGET_POINTS = 1_000_000
#: Most control steps of a run.
MAX_ITERATIONS = 1_000_000
#: Most image points a run's trajectory may hold: ``n_points * (max_iterations + 1)``
#: (16 bytes each, so at most about 2 GB of stored points).
MAX_TRAJECTORY_POINTS = 128_000_000
