"""Deprecated alias of :mod:`fsvs.config` (the module moved there in issue #16).

Importing ``fsvs.scenario`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.config` instead.
"""

from __future__ import annotations

import warnings

from ._fsvs import (  # noqa: F401 - re-exported
    CameraError,
    CameraIntrinsics,
)
from .config import (  # noqa: F401 - re-exported
    ADAPTIVE_GAIN_METHODS,
    CORRESPONDENCE_METHODS,
    CORRESPONDENCES,
    DEPTH_MODES,
    DOF_NAMES,
    FEATURES,
    IMAGE_ERRORS,
    IMAGE_METHODS,
    INTERACTIONS,
    METHOD_ONLY,
    METHODS,
    POSE_SOURCES,
    REGISTERING_METHODS,
    SHAPES,
    SHIFT_METHODS,
    Camera,
    ImageSpec,
    PathSpec,
    Pose,
    Scenario,
    ScenarioError,
    Target,
    builtin_scenario_path,
    builtin_scenarios,
    load_scenario,
    read_scenario_dict,
    scenario_from_dict,
    with_method,
)

__all__ = [
    "ADAPTIVE_GAIN_METHODS",
    "CORRESPONDENCES",
    "CORRESPONDENCE_METHODS",
    "Camera",
    "DEPTH_MODES",
    "DOF_NAMES",
    "FEATURES",
    "IMAGE_ERRORS",
    "IMAGE_METHODS",
    "INTERACTIONS",
    "ImageSpec",
    "METHODS",
    "METHOD_ONLY",
    "POSE_SOURCES",
    "PathSpec",
    "Pose",
    "REGISTERING_METHODS",
    "SHAPES",
    "SHIFT_METHODS",
    "Scenario",
    "ScenarioError",
    "Target",
    "builtin_scenario_path",
    "builtin_scenarios",
    "load_scenario",
    "read_scenario_dict",
    "scenario_from_dict",
    "with_method",
]

warnings.warn(
    "fsvs.scenario is deprecated; import from fsvs.config",
    DeprecationWarning,
    stacklevel=2,
)
