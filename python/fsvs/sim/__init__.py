"""The simulator: one scenario run in closed loop with the core's control laws.

:mod:`fsvs.sim.simulator` runs the loop (:class:`Simulator`, :func:`simulate`),
:mod:`fsvs.sim.laws` holds the method -> law table (construction and call of each
law), :mod:`fsvs.sim.result` the result type, its statuses and its files
(``result.json``, ``trajectory.npz``); the geometry helpers are
:mod:`fsvs.geometry`'s.  See ``docs/scenarios.md``.
"""

from ..geometry import (
    MAX_SYMMETRY_ORDER,
    integrate,
    inverse_depth_plane,
    invert_pose,
    plane_in_camera,
    rms_error,
    saturate,
    segment_distance,
    symmetry_twins,
)
from .laws import LAWS, Law, LawSpec
from .result import STATUSES, Measurement, SimulationResult, Status, StepRecord
from .simulator import (
    DIVERGENCE_FACTOR,
    DIVERGENCE_GROWTH_STEPS,
    Simulator,
    simulate,
)

__all__ = [
    "DIVERGENCE_FACTOR",
    "DIVERGENCE_GROWTH_STEPS",
    "LAWS",
    "MAX_SYMMETRY_ORDER",
    "STATUSES",
    "Law",
    "LawSpec",
    "Measurement",
    "SimulationResult",
    "Simulator",
    "Status",
    "StepRecord",
    "integrate",
    "inverse_depth_plane",
    "invert_pose",
    "plane_in_camera",
    "rms_error",
    "saturate",
    "segment_distance",
    "simulate",
    "symmetry_twins",
]
