"""Deprecated alias of :mod:`fsvs.viz` (the module moved there in issue #16).

Importing ``fsvs.plots`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.viz` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.plots",
    "fsvs.viz",
    ("fsvs.viz", "fsvs.sim"),
    "SimulationResult compare_paths invert_pose plot_camera_path plot_error "
    "plot_image_plane plot_path_following plot_shift plot_velocity "
    "plot_velocity_agreement plot_velocity_residual plot_weight_heatmap "
    "plot_weight_spread plot_weights polyline_deviation save_figures segment_distance",
)
