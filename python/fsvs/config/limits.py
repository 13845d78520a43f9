"""Limits of the inputs: the core's point counts, and the bounds of a simulated run.

The point counts are the core's (:mod:`fsvs._fsvs` exports them; the core checks
them itself): the scenario checker, the target builders and the image commands name
the key with them before a core call. The run's bounds are the Python layer's own.
"""

from __future__ import annotations

from .._fsvs import MIN_CONTOUR_POINTS
from .._fsvs import MIN_FEATURE_POINTS as MIN_POINT_FEATURES

__all__ = [
    "MAX_ITERATIONS",
    "MAX_TARGET_POINTS",
    "MAX_TRAJECTORY_POINTS",
    "MIN_CONTOUR_POINTS",
    "MIN_POINT_FEATURES",
]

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
