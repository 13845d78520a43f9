"""Deprecated alias of :mod:`fsvs.config` (the module moved there in issue #16).

Importing ``fsvs.scenario`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.config` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.scenario",
    "fsvs.config",
    ("fsvs.config", "fsvs._fsvs"),
    "ADAPTIVE_GAIN_METHODS CORRESPONDENCES CORRESPONDENCE_METHODS Camera CameraError "
    "CameraIntrinsics DEPTH_MODES DOF_NAMES FEATURES IMAGE_ERRORS IMAGE_METHODS "
    "INTERACTIONS ImageSpec METHODS METHOD_ONLY POSE_SOURCES PathSpec Pose "
    "REGISTERING_METHODS SHAPES SHIFT_METHODS Scenario ScenarioError Target "
    "builtin_scenario_path builtin_scenarios load_scenario read_scenario_dict "
    "scenario_from_dict with_method",
)
