"""Deprecated alias of :mod:`fsvs.viz` (the module moved there in issue #16).

Importing ``fsvs.plots`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.viz` instead.
"""

from __future__ import annotations

import warnings

from .sim import (  # noqa: F401 - re-exported
    SimulationResult,
    invert_pose,
    segment_distance,
)
from .viz import (  # noqa: F401 - re-exported
    compare_paths,
    plot_camera_path,
    plot_error,
    plot_image_plane,
    plot_path_following,
    plot_shift,
    plot_velocity,
    plot_velocity_agreement,
    plot_velocity_residual,
    plot_weight_heatmap,
    plot_weight_spread,
    plot_weights,
    polyline_deviation,
    save_figures,
)

__all__ = [
    "compare_paths",
    "plot_camera_path",
    "plot_error",
    "plot_image_plane",
    "plot_path_following",
    "plot_shift",
    "plot_velocity",
    "plot_velocity_agreement",
    "plot_velocity_residual",
    "plot_weight_heatmap",
    "plot_weight_spread",
    "plot_weights",
    "polyline_deviation",
    "save_figures",
]

warnings.warn(
    "fsvs.plots is deprecated; import from fsvs.viz",
    DeprecationWarning,
    stacklevel=2,
)
