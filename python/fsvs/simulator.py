"""Deprecated alias of :mod:`fsvs.sim` (the module moved there in issue #16).

Importing ``fsvs.simulator`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.sim` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.simulator",
    "fsvs.sim",
    ("fsvs.sim", "fsvs._fsvs", "fsvs.config", "fsvs.config.targets"),
    "AdaptiveGain CORRESPONDENCE_METHODS ContourRegistration CorrespondenceFreeIBVS "
    "DIVERGENCE_FACTOR DIVERGENCE_GROWTH_STEPS DOF_NAMES FourierIBVS IBVS "
    "MAX_SYMMETRY_ORDER Measurement MomentsServo PBVS PathFollowingServo "
    "REGISTERING_METHODS STATUSES Scenario ScenarioError SimulationResult Simulator "
    "StepRecord StraightLineServo TargetError integrate inverse_depth_plane invert_pose "
    "make_target object_points plane_in_camera pose_to_matrix project_points rms_error "
    "saturate se3_exp segment_distance simulate so3_log symmetry_twins",
)
