"""Deprecated alias of :mod:`fsvs.viz.paper_figures` (the module moved there in issue #16).

Importing ``fsvs.paper_figures`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.viz.paper_figures` instead.
"""

from __future__ import annotations

import warnings

from ._fsvs import (  # noqa: F401 - re-exported
    StraightLineServo,
    estimate_rotation,
    so3_exp,
    so3_log,
    taylor_warp,
    warp_rotation,
)
from .config import (  # noqa: F401 - re-exported
    Camera,
    Scenario,
    builtin_scenario_path,
    read_scenario_dict,
    scenario_from_dict,
)
from .sim import (  # noqa: F401 - re-exported
    SimulationResult,
    Simulator,
    invert_pose,
)
from .viz.paper_figures import (  # noqa: F401 - re-exported
    FIG1_AXES,
    FIG1_MODEL,
    FIG1_ROTATION_DEG,
    FIG1_TAYLOR_DEG,
    FIG2_SCENARIO,
    FIG3_SCENARIO,
    Fig1Views,
    fig1_figures,
    fig1_views,
    fig2_fig3_errors,
    fig2_fig3_figures,
    main,
    orbit_start,
    pose_errors,
    run_start,
)

__all__ = [
    "FIG1_AXES",
    "FIG1_MODEL",
    "FIG1_ROTATION_DEG",
    "FIG1_TAYLOR_DEG",
    "FIG2_SCENARIO",
    "FIG3_SCENARIO",
    "Fig1Views",
    "fig1_figures",
    "fig1_views",
    "fig2_fig3_errors",
    "fig2_fig3_figures",
    "main",
    "orbit_start",
    "pose_errors",
    "run_start",
]

warnings.warn(
    "fsvs.paper_figures is deprecated; import from fsvs.viz.paper_figures",
    DeprecationWarning,
    stacklevel=2,
)

if __name__ == "__main__":  # python -m fsvs.paper_figures DIR: python -m fsvs.viz.paper_figures
    raise SystemExit(main())
