"""Campaign plots: the success rate against a start variable, with Wilson intervals."""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

import numpy as np
import numpy.typing as npt

from .results import CampaignResult, wilson_interval

Array = npt.NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# Plots
# --------------------------------------------------------------------------------------------

_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
_PLOT_LABELS = {
    "tilt_deg": ("out-of-plane tilt (deg)", "Success rate against the out-of-plane tilt"),
    "inplane_deg": ("in-plane angle (deg)", "Success rate against the in-plane angle"),
}


#: Trials per bin of the success-rate plots, and the fewest bins: a campaign with fewer
#: than MIN_BINS x TRIALS_PER_BIN trials gets MIN_BINS bins of fewer trials (their
#: confidence intervals show it).
TRIALS_PER_BIN = 25
MIN_BINS = 4
MAX_BINS = 12


def _bin_edges(result: CampaignResult, variable: str, bins: Optional[int]) -> Array:
    bounds = result.campaign.tilt_deg if variable == "tilt_deg" else result.campaign.inplane_deg
    if variable not in _PLOT_LABELS:
        values = result.column(variable).astype(np.float64)
        bounds = (float(np.min(values)), float(np.max(values)))
    count = (
        bins
        if bins is not None
        else min(MAX_BINS, max(MIN_BINS, result.campaign.trials // TRIALS_PER_BIN))
    )
    if bounds[0] == bounds[1]:
        return np.array([bounds[0] - 0.5, bounds[1] + 0.5])
    return np.linspace(bounds[0], bounds[1], count + 1)


_LINESTYLES = ("--", "-", "-.", ":", "-")


def plot_success_rate(
    result: CampaignResult,
    variable: str,
    path: Union[str, Path],
    bins: Optional[int] = None,
) -> Path:
    """Binned success rate (%) of every method against ``variable`` (a trial column in
    degrees, ``"tilt_deg"`` or ``"inplane_deg"``), one line with markers per method.

    ``bins`` equal-width bins over the campaign's range (default one per
    :data:`TRIALS_PER_BIN` trials, at least :data:`MIN_BINS`, at most :data:`MAX_BINS`);
    a bin without runs is left out.  Error bars: the 95 % Wilson interval of each bin's
    rate (:func:`wilson_interval`).  Written as a PNG to ``path``.
    """
    from ..viz.figure import new_figure, save_figure

    edges = _bin_edges(result, variable, bins)
    centres = 0.5 * (edges[:-1] + edges[1:])
    figure = new_figure(6.4, 4.2)
    ax = figure.add_subplot(1, 1, 1)
    for i, method in enumerate(result.campaign.methods):
        values = result.column(variable, method).astype(np.float64)
        success = result.column("status", method) == "converged"
        index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(centres) - 1)
        rates = np.full(len(centres), np.nan)
        low = np.full(len(centres), np.nan)
        high = np.full(len(centres), np.nan)
        for b in range(len(centres)):
            members = index == b
            if np.any(members):
                rates[b] = 100.0 * float(np.mean(success[members]))
                lo, hi = wilson_interval(int(np.sum(success[members])), int(np.sum(members)))
                low[b], high[b] = 100.0 * lo, 100.0 * hi
        # Methods can coincide (IBVS and correspondence-free from the same starts):
        # the earlier lines are drawn wider, dashed and with larger hollow markers so
        # that a line hidden under a later one still shows.
        n_methods = len(result.campaign.methods)
        # the methods' bars side by side within a bin, so that they do not hide each other
        spread = 0.25 * (edges[1] - edges[0]) if len(edges) > 1 else 0.0
        dx = spread * ((i - (n_methods - 1) / 2) / max(n_methods - 1, 1))
        ax.errorbar(
            centres + dx,
            rates,
            yerr=np.vstack([rates - low, high - rates]),
            fmt="none",
            ecolor=f"C{i % 10}",
            elinewidth=0.8,
            capsize=2.0,
            alpha=0.7,
            zorder=1 + i,
        )
        ax.plot(
            centres + dx,
            rates,
            color=f"C{i % 10}",
            marker=_MARKERS[i % len(_MARKERS)],
            linestyle=_LINESTYLES[i % len(_LINESTYLES)],
            linewidth=1.2 + 1.2 * (n_methods - 1 - i) / max(n_methods - 1, 1),
            markersize=5 + 4 * (n_methods - 1 - i) / max(n_methods - 1, 1),
            markerfacecolor="none" if i < n_methods - 1 else None,
            label=method,
            zorder=2 + i,
        )
    xlabel, title = _PLOT_LABELS.get(variable, (variable, f"Success rate against {variable}"))
    ax.set_xlabel(xlabel)
    ax.set_ylabel("success rate (%, converged runs)")
    ax.set_ylim(-5.0, 105.0)
    ax.set_xlim(float(edges[0]), float(edges[-1]))
    c = result.campaign
    ax.set_title(
        f"{title}\n{c.name}: {c.trials} trials, {len(centres)} bins, 95 % Wilson intervals",
        fontsize="medium",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    figure.tight_layout()
    return save_figure(figure, Path(path))
