"""Deprecated alias of :mod:`fsvs.viz.paper_figures` (the module moved there in issue #16).

Importing ``fsvs.paper_figures`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.viz.paper_figures` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.paper_figures",
    "fsvs.viz.paper_figures",
    ("fsvs.viz.paper_figures", "fsvs._fsvs", "fsvs.config", "fsvs.sim"),
    "Camera FIG1_AXES FIG1_MODEL FIG1_ROTATION_DEG FIG1_TAYLOR_DEG FIG2_SCENARIO "
    "FIG3_SCENARIO Fig1Views Scenario SimulationResult Simulator StraightLineServo "
    "builtin_scenario_path estimate_rotation fig1_figures fig1_views fig2_fig3_errors "
    "fig2_fig3_figures invert_pose main orbit_start pose_errors read_scenario_dict "
    "run_start scenario_from_dict so3_exp so3_log taylor_warp warp_rotation",
)

if __name__ == "__main__":  # python -m fsvs.paper_figures DIR: python -m fsvs.viz.paper_figures
    raise SystemExit(__getattr__("main")())
