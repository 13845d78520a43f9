"""Deprecated alias of :mod:`fsvs.sim` (the module moved there in issue #16).

Importing ``fsvs.simulator`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.sim` instead.
"""

from __future__ import annotations

import warnings

from ._fsvs import (  # noqa: F401 - re-exported
    IBVS,
    PBVS,
    AdaptiveGain,
    ContourRegistration,
    CorrespondenceFreeIBVS,
    FourierIBVS,
    MomentsServo,
    PathFollowingServo,
    StraightLineServo,
    pose_to_matrix,
    project_points,
    se3_exp,
    so3_log,
)
from .config import (  # noqa: F401 - re-exported
    CORRESPONDENCE_METHODS,
    DOF_NAMES,
    REGISTERING_METHODS,
    Scenario,
    ScenarioError,
    TargetError,
    make_target,
)
from .config.targets import (  # noqa: F401 - re-exported
    object_points,
)
from .sim import (  # noqa: F401 - re-exported
    DIVERGENCE_FACTOR,
    DIVERGENCE_GROWTH_STEPS,
    MAX_SYMMETRY_ORDER,
    STATUSES,
    Measurement,
    SimulationResult,
    Simulator,
    StepRecord,
    integrate,
    inverse_depth_plane,
    invert_pose,
    plane_in_camera,
    rms_error,
    saturate,
    segment_distance,
    simulate,
    symmetry_twins,
)

__all__ = [
    "DIVERGENCE_FACTOR",
    "DIVERGENCE_GROWTH_STEPS",
    "MAX_SYMMETRY_ORDER",
    "Measurement",
    "STATUSES",
    "SimulationResult",
    "Simulator",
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

warnings.warn(
    "fsvs.simulator is deprecated; import from fsvs.sim",
    DeprecationWarning,
    stacklevel=2,
)
