"""Figures (matplotlib, Agg): one run's figures, path comparisons, the weights of path
following and the paper's figures.

:mod:`fsvs.viz.figure` has the figure helpers, :mod:`fsvs.viz.plots` one run's
panels and :func:`save_figures`, :mod:`fsvs.viz.paths` the camera-path comparisons,
:mod:`fsvs.viz.weights` the path-following weights and :mod:`fsvs.viz.paper_figures`
the paper's figures 1-3.  The campaign plots are :mod:`fsvs.campaign.plots`.
"""

from .figure import closed, new_figure, save_figure
from .paths import compare_paths, plot_path_following, polyline_deviation
from .plots import (
    plot_camera_path,
    plot_error,
    plot_image_plane,
    plot_shift,
    plot_velocity,
    save_figures,
)
from .weights import (
    plot_velocity_agreement,
    plot_velocity_residual,
    plot_weight_heatmap,
    plot_weight_spread,
    plot_weights,
)

__all__ = [
    "closed",
    "compare_paths",
    "new_figure",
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
    "save_figure",
    "save_figures",
]
