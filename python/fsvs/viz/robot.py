"""The joints of a run on an arm against their limits (``docs/robot.md``).

:func:`plot_joints` draws one panel per joint: its angle over time (degrees against
seconds) inside its position limits (shaded beyond), the smallest margin written in the
panel, and the joint that stopped a ``joint_limit`` run marked.  The y range is the
joint's motion widened to show the nearer limit when it is within 60 degrees of it, so
that a small motion far from the limits stays readable.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..sim.result import SimulationResult
from .figure import new_figure, save_figure

#: A limit closer than this to a joint's motion (degrees) is drawn in the panel's range.
SHOW_LIMIT_WITHIN_DEG = 60.0


def plot_joints(result: SimulationResult, path: Path) -> Path:
    """Write the joint figure of an arm run (``joints.png``) to ``path``; returns it."""
    if result.joint_positions is None or result.joint_limits is None or result.robot is None:
        raise ValueError("result: not a run on an arm (no joint positions)")
    angles = np.degrees(result.joint_positions)
    limits = np.degrees(result.joint_limits)
    names = list(result.robot.get("joint_names", []))
    stop = result.robot.get("joint_limit")
    dof = angles.shape[1]
    columns = 2 if dof <= 6 else 3
    rows = math.ceil(dof / columns)
    figure = new_figure(5.2 * columns, 2.3 * rows + 0.8)
    time = result.time
    for j in range(dof):
        ax = figure.add_subplot(rows, columns, j + 1)
        lower, upper = limits[j]
        lo, hi = float(np.min(angles[:, j])), float(np.max(angles[:, j]))
        span = max(hi - lo, 5.0)
        bottom, top = lo - 0.25 * span, hi + 0.25 * span
        if lo - lower < SHOW_LIMIT_WITHIN_DEG:
            bottom = lower - 0.1 * span
        if upper - hi < SHOW_LIMIT_WITHIN_DEG:
            top = upper + 0.1 * span
        ax.axhspan(min(bottom, lower), lower, color="tab:red", alpha=0.18, lw=0)
        ax.axhspan(upper, max(top, upper), color="tab:red", alpha=0.18, lw=0)
        for value in (lower, upper):
            if bottom <= value <= top:
                ax.axhline(value, color="tab:red", lw=1.0)
        name = names[j] if j < len(names) else f"joint {j + 1}"
        stopped = isinstance(stop, dict) and stop.get("joint") == name
        ax.plot(time, angles[:, j], color="tab:red" if stopped else "tab:blue", lw=1.5)
        ax.set_ylim(bottom, top)
        margin = float(np.min(np.minimum(angles[:, j] - lower, upper - angles[:, j])))
        ax.set_title(f"{name}{'  (stopped here)' if stopped else ''}", fontsize="small", loc="left")
        ax.text(
            0.99,
            0.04,
            f"limits [{lower:.0f}, {upper:.0f}] deg, smallest margin {margin:.1f} deg",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize="x-small",
            bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
        )
        ax.set_ylabel("deg")
        ax.grid(alpha=0.3)
        if j >= dof - columns:
            ax.set_xlabel("time (s)")
    model = result.robot.get("model", "arm")
    figure.suptitle(
        f"{result.name} — {result.method} on {model}: {result.status} after "
        f"{result.iterations} iterations (joint angles, red: beyond the position limits)",
        fontsize="small",
    )
    figure.tight_layout()
    return save_figure(figure, path)
