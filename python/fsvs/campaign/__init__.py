"""Convergence campaigns: many random starts of one base scenario, several methods.

A campaign file (TOML, ``docs/campaign.md``) names a base scenario, a list of
methods, a number of trials, a seed and the distributions of the start pose, the
target shape and the pixel noise.  :func:`sample_starts`
(:mod:`fsvs.campaign.sampling`) draws one start per trial (deterministic: trial
``i`` uses ``numpy.random.default_rng([seed, i])``), :func:`run_campaign`
(:mod:`fsvs.campaign.runner`) runs every method from every start (in-process, in
a process pool, or on a ``dask.distributed`` cluster: the same rows whatever the
backend) and :meth:`CampaignResult.write` (:mod:`fsvs.campaign.results`) writes
the per-run table, the per-method summary (CSV and Markdown) and two
success-rate plots (:mod:`fsvs.campaign.plots`).

Start geometry, in the target frame (the target lies in its plane z = 0 and is
seen from the side of -z): the camera centre is at ``distance`` from the look-at
point (the target frame origin, moved by ``offset`` in the target plane), on the
ray whose angle to the target normal is ``tilt`` (azimuth uniform in [0, 360°));
its optical axis passes through the look-at point; its orientation is the
smallest rotation of the desired-like orientation (camera axes = target axes)
that turns the optical axis onto that ray, followed by a rotation by ``inplane``
about the optical axis.  The start is given to the simulator as
``start.cdMc = matrix_to_pose(cdMo @ inv(cMo))`` with the base scenario's desired
pose ``cdMo``.

The campaign file itself is parsed by :mod:`fsvs.config.campaign`.

Units: metres, degrees (pose vectors theta-u in degrees), pixels for the noise.
"""

from .._fsvs import matrix_to_pose, pose_to_matrix, so3_exp  # noqa: F401
from ..config.campaign import (  # noqa: F401 - the API of the former module
    METHOD_VARIANTS,
    Campaign,
    Range,
    builtin_campaign_path,
    builtin_campaigns,
    campaign_from_dict,
    load_campaign,
    split_method,
)
from ..config.methods import SHAPES  # noqa: F401
from ..config.scenario import builtin_scenario_path, builtin_scenarios, scenario_from_dict  # noqa: F401
from ..config.schema import Pose, ScenarioError, read_scenario_dict  # noqa: F401
from .plots import MAX_BINS, MIN_BINS, TRIALS_PER_BIN, plot_success_rate  # noqa: F401
from .results import SUMMARY_COLUMNS, TRIAL_COLUMNS, CampaignResult, read_trials, wilson_interval  # noqa: F401
from .runner import run_campaign  # noqa: F401
from .sampling import Start, sample_start, sample_starts, start_matrix, trial_scenario_dict  # noqa: F401

__all__ = [
    "METHOD_VARIANTS",
    "SUMMARY_COLUMNS",
    "TRIAL_COLUMNS",
    "Campaign",
    "CampaignResult",
    "Start",
    "builtin_campaign_path",
    "builtin_campaigns",
    "campaign_from_dict",
    "load_campaign",
    "plot_success_rate",
    "read_trials",
    "run_campaign",
    "sample_start",
    "sample_starts",
    "split_method",
    "start_matrix",
    "trial_scenario_dict",
    "wilson_interval",
]
