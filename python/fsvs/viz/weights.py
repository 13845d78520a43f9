"""Path-following figures: the law's weights and its velocity against the desired twist."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes

from ..sim.result import SimulationResult
from .figure import new_figure, save_figure

Array = npt.NDArray[np.float64]


def _weight_order(result: SimulationResult) -> tuple[npt.NDArray[np.int64], Array]:
    """Column order of the weights by signed frequency (Re before Im) and the row labels."""
    assert result.weights is not None
    n2 = result.weights.shape[1]
    if result.weight_frequencies is not None:
        frequencies = np.asarray(result.weight_frequencies, dtype=np.int64)
    else:
        frequencies = np.repeat(np.arange(n2 // 2, dtype=np.int64), 2)
    part = np.arange(n2) % 2  # 0: real part, 1: imaginary part
    order = np.lexsort((part, frequencies)).astype(np.int64)
    return order, frequencies[order] + 0.5 * part[order] - 0.25


def _switches(result: SimulationResult) -> list[int]:
    if result.waypoint_index is None:
        return []
    return [int(i) for i in np.flatnonzero(np.diff(result.waypoint_index) > 0) + 1]


def _mark_switches(ax: Axes, result: SimulationResult, text: bool = False) -> None:
    for number, k in enumerate(_switches(result), start=1):
        ax.axvline(k, color="tab:orange", linestyle="--", linewidth=1.0)
        if text:
            ax.text(
                k,
                1.0,
                f" W{number} reached",
                transform=ax.get_xaxis_transform(),
                va="top",
                fontsize="x-small",
                color="tab:orange",
            )


def plot_weight_spread(ax: Axes, result: SimulationResult) -> None:
    """Min, max, 5-95 % and 25-75 % bands and median of the 2N weights per iteration.

    Drawn as ``w - 1`` on a symmetric-log axis (linear within ±0.01), so that the
    bands near ``w = 1`` (Fourier IBVS) and the rare large weights are both visible.
    """
    assert result.weights is not None
    w = result.weights - 1.0
    k = np.arange(len(w))
    rows = np.all(np.isfinite(w), axis=1)
    stats = np.full((len(w), 7), np.nan)
    if rows.any():
        stats[rows] = np.percentile(w[rows], [0, 5, 25, 50, 75, 95, 100], axis=1).T
    ax.fill_between(k, stats[:, 1], stats[:, 5], color="tab:blue", alpha=0.2, label="5–95 %")
    ax.fill_between(k, stats[:, 2], stats[:, 4], color="tab:blue", alpha=0.45, label="25–75 %")
    ax.plot(k, stats[:, 3], color="tab:blue", linewidth=1.2, label="median")
    ax.plot(k, stats[:, 0], color="tab:green", linewidth=0.9, label="min")
    ax.plot(k, stats[:, 6], color="tab:red", linewidth=0.9, label="max")
    ax.axhline(0.0, color="0.3", linewidth=0.8, linestyle=":", label="w = 1 (Fourier IBVS)")
    path = result.scenario.path if result.scenario is not None else None
    bounds = path.weight_bounds if path is not None else None
    if bounds is not None:
        for number, value in enumerate(bounds):
            ax.axhline(
                value - 1.0,
                color="k",
                linewidth=1.0,
                linestyle="-.",
                label="weight bounds" if number == 0 else None,
            )
    ax.set_yscale("symlog", linthresh=0.01)
    _mark_switches(ax, result, text=True)
    active = result.bound_active
    title = f"The {w.shape[1]} weights per iteration"
    if active is not None and active.any():
        title += f" (a bound was active at {int(active.sum())} of {len(active)} samples)"
    ax.set_title(title)
    ax.set_xlabel("iteration")
    ax.set_ylabel("w − 1 (symlog, linear within ±0.01)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="x-small", ncol=4)


def plot_weight_heatmap(ax: Axes, result: SimulationResult, max_frequency: int = 12) -> Any:
    """Heat map of ``w - 1`` (iteration x weight), weights by signed frequency, Re then Im.

    Only the frequencies ``|k| <= max_frequency`` are drawn (the weights of the other
    frequencies multiply Fourier errors near zero and stay close to 1; the title
    gives their largest ``|w - 1|``).  The colour scale is symmetric about 0 and
    logarithmic beyond 0.01.  Returns the image (for a colour bar).
    """
    from matplotlib.colors import SymLogNorm

    assert result.weights is not None
    order, rows = _weight_order(result)
    w = result.weights[:, order] - 1.0
    frequencies = np.floor(rows + 0.5).astype(np.int64)
    shown = np.abs(frequencies) <= max_frequency
    rest = w[:, ~shown]
    rest_max = float(np.nanmax(np.abs(rest))) if rest.size and np.isfinite(rest).any() else 0.0
    data = w[:, shown].T
    finite = data[np.isfinite(data)]
    limit = float(np.max(np.abs(finite))) if finite.size else 1.0
    limit = max(limit, 0.011)
    image = ax.imshow(
        data,
        aspect="auto",
        origin="lower",
        interpolation="nearest",
        cmap="RdBu_r",
        norm=SymLogNorm(linthresh=0.01, vmin=-limit, vmax=limit, base=10),
        extent=(-0.5, len(w) - 0.5, -0.5, data.shape[0] - 0.5),
    )
    shown_rows = rows[shown]
    ticks = [i for i, r in enumerate(shown_rows) if r % 1 < 0.5 and int(np.floor(r + 0.5)) % 2 == 0]
    ax.set_yticks(np.asarray(ticks, dtype=np.float64) + 0.5)
    ax.set_yticklabels([str(int(np.floor(shown_rows[i] + 0.5))) for i in ticks])
    _mark_switches(ax, result)
    ax.set_xlabel("iteration")
    ax.set_ylabel("signed frequency k (Re, Im rows)")
    ax.set_title(
        f"w − 1 per weight, |k| ≤ {max_frequency} "
        f"(the other {int((~shown).sum())} weights: |w − 1| ≤ {rest_max:.2g})"
    )
    return image


def plot_velocity_agreement(ax: Axes, result: SimulationResult) -> None:
    """Cosine between the achieved and the desired velocity, and the waypoint index."""
    assert result.cosines is not None
    k = np.arange(len(result.cosines))
    cosine = result.cosines
    ax.plot(k, cosine, color="tab:blue", linewidth=1.2, label="cos(v, v_des)")
    finite = cosine[np.isfinite(cosine)]
    low = float(finite.min()) if finite.size else 0.0
    ax.set_ylim(min(low - 0.05 * (1.0 - low) - 1e-4, 0.999), 1.0 + 0.05 * (1.0 - low) + 1e-4)
    ax.set_xlabel("iteration")
    ax.set_ylabel("cosine (achieved, desired velocity)", color="tab:blue")
    ax.set_title(f"Velocity agreement (min cosine {low:.6f}) and current waypoint")
    ax.grid(True, alpha=0.3)
    if result.waypoint_index is not None:
        twin = ax.twinx()
        twin.step(k, result.waypoint_index, where="post", color="tab:orange", label="waypoint")
        total = len(result.waypoint_positions) if result.waypoint_positions is not None else 0
        twin.set_ylim(-0.3, total + 0.3)
        twin.set_yticks(range(total + 1))
        twin.set_yticklabels([f"W{i + 1}" for i in range(total)] + ["goal"])
        twin.set_ylabel("current target", color="tab:orange")


def plot_velocity_residual(ax: Axes, result: SimulationResult) -> None:
    """‖v − v_des‖ / ‖v_des‖ (log scale): how far the weighted law is from the desired twist."""
    assert result.desired_velocities is not None
    v = result.velocities
    vd = result.desired_velocities
    norm = np.linalg.norm(vd, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        residual = np.linalg.norm(v - vd, axis=1) / norm
    residual = np.where(residual > 0.0, residual, np.nan)
    ax.semilogy(np.arange(len(v)), residual, color="tab:purple", linewidth=1.0)
    if result.bound_active is not None and result.bound_active.any():
        active = np.flatnonzero(result.bound_active)
        ax.plot(active, residual[active], "|", color="k", markersize=4, label="bound active")
        ax.legend(loc="upper right", fontsize="x-small")
    _mark_switches(ax, result)
    ax.set_xlabel("iteration")
    ax.set_ylabel("‖v − v_des‖ / ‖v_des‖")
    ax.set_title("Relative velocity residual (applied v, after saturation)")
    ax.grid(True, which="both", alpha=0.3)


def plot_weights(result: SimulationResult, out: Union[str, Path]) -> Path:
    """The weights over time of a path-following run: spread, heat map, cosine, residual.

    Writes the PNG ``out`` (four panels sharing the iteration axis; dashed orange
    lines where a waypoint was reached) and returns its path.
    """
    if result.weights is None or result.cosines is None:
        raise ValueError(f"'{result.name}' has no recorded weights (not a path-following run)")
    figure = new_figure(12.0, 13.0)
    grid = figure.add_gridspec(4, 2, width_ratios=(40, 1), height_ratios=(1.0, 1.3, 0.8, 0.8))
    spread = figure.add_subplot(grid[0, 0])
    plot_weight_spread(spread, result)
    heat = figure.add_subplot(grid[1, 0], sharex=spread)
    image = plot_weight_heatmap(heat, result)
    figure.colorbar(image, cax=figure.add_subplot(grid[1, 1]), label="w − 1")
    plot_velocity_agreement(figure.add_subplot(grid[2, 0], sharex=spread), result)
    plot_velocity_residual(figure.add_subplot(grid[3, 0], sharex=spread), result)
    figure.suptitle(
        f"{result.name}: weights of the weighted Fourier law "
        f"({result.status} after {result.iterations} iterations)"
    )
    figure.tight_layout()
    return save_figure(figure, Path(out))
