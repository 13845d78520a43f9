"""Input files: the TOML schema checker, scenarios, targets and campaign files.

:mod:`fsvs.config.schema` reads TOML and checks tables key by key
(:class:`ScenarioError`); :mod:`fsvs.config.methods` names the methods and the keys
each takes; :mod:`fsvs.config.model` holds the validated scenario dataclasses,
:mod:`fsvs.config.scenario` parses them (``docs/scenarios.md``),
:mod:`fsvs.config.targets` builds the target contours and
:mod:`fsvs.config.campaign` parses campaign files (``docs/campaign.md``).
"""

from .campaign import (
    METHOD_VARIANTS,
    Campaign,
    builtin_campaign_path,
    builtin_campaigns,
    campaign_from_dict,
    load_campaign,
    split_method,
)
from .limits import MIN_CONTOUR_POINTS, MIN_POINT_FEATURES
from .methods import (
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
)
from .model import Camera, ImageSpec, PathSpec, Scenario, Target
from .scenario import (
    builtin_scenario_path,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
    with_method,
)
from .schema import Pose, ScenarioError, read_scenario_dict
from .targets import TargetError, make_target

__all__ = [
    "ADAPTIVE_GAIN_METHODS",
    "CORRESPONDENCES",
    "CORRESPONDENCE_METHODS",
    "DEPTH_MODES",
    "DOF_NAMES",
    "FEATURES",
    "IMAGE_ERRORS",
    "IMAGE_METHODS",
    "INTERACTIONS",
    "METHODS",
    "METHOD_ONLY",
    "METHOD_VARIANTS",
    "MIN_CONTOUR_POINTS",
    "MIN_POINT_FEATURES",
    "POSE_SOURCES",
    "REGISTERING_METHODS",
    "SHAPES",
    "SHIFT_METHODS",
    "Camera",
    "Campaign",
    "ImageSpec",
    "PathSpec",
    "Pose",
    "Scenario",
    "ScenarioError",
    "Target",
    "TargetError",
    "builtin_campaign_path",
    "builtin_campaigns",
    "builtin_scenario_path",
    "builtin_scenarios",
    "campaign_from_dict",
    "load_campaign",
    "load_scenario",
    "make_target",
    "read_scenario_dict",
    "scenario_from_dict",
    "split_method",
    "with_method",
]
