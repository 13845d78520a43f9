"""Headless figures of simulation results (matplotlib, Agg canvas; pyplot is not used).

Frames and units: image plane in pixels (u right, v down, the image bounds
drawn); camera paths are camera centres in the desired camera frame (metres;
x right, y down, z along the desired optical axis, drawn with y pointing down);
velocities are the camera screw in the camera frame (m/s and rad/s) against
time in seconds; errors are the feature RMS in normalized image coordinates.

:func:`save_figures` writes ``summary.png`` and one PNG per panel
(``image_plane.png``, ``camera_path.png``, ``velocity.png``, ``error.png``, and
``shift.png`` for correspondence-free runs, ``joints.png`` on an arm,
:func:`fsvs.viz.robot.plot_joints`).  :func:`fsvs.viz.paths.compare_paths` draws
the camera paths of several results side by side (3D and top view).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator

from ..config.model import Camera
from ..geometry import invert_pose, to_pixels
from ..sim.result import SimulationResult
from .figure import closed, new_figure, save_figure
from .weights import plot_weights

Array = npt.NDArray[np.float64]


_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
PATH_COLOURS = ("tab:purple", "tab:orange", "tab:cyan", "tab:olive", "tab:brown", "tab:pink")


def _camera(result: SimulationResult) -> Camera:
    if result.scenario is None:
        raise ValueError("the result has no scenario attached (needed for the camera)")
    return result.scenario.camera


# --------------------------------------------------------------------------------------------
# Panels
# --------------------------------------------------------------------------------------------


def plot_image_plane(ax: Axes, result: SimulationResult, tracks: int = 12) -> None:
    """Start and goal contours and the tracks of ``tracks`` points, in pixels (v down)."""
    camera = _camera(result)
    intrinsics, width, height = camera.intrinsics, camera.width, camera.height
    ax.add_patch(
        _rectangle((0.0, 0.0), width, height, edgecolor="0.3", facecolor="0.97", linewidth=1.0)
    )
    n = result.points.shape[1]
    step = max(1, n // max(tracks, 1))
    for index in range(0, n, step):
        track = result.points[:, index, :]
        uv = to_pixels(track, intrinsics)
        ax.plot(
            uv[:, 0],
            uv[:, 1],
            color="0.55",
            linewidth=0.7,
            label="point tracks" if index == 0 else None,
        )
    start = to_pixels(result.points[0], intrinsics)
    goal = to_pixels(result.desired_points, intrinsics)
    final = to_pixels(result.points[-1], intrinsics)
    ax.plot(*closed(start).T, color="tab:blue", linewidth=1.5, label="start contour")
    ax.plot(*closed(goal).T, color="tab:red", linestyle="--", linewidth=1.5, label="goal contour")
    if result.status != "converged":
        ax.plot(*closed(final).T, color="tab:purple", linewidth=1.0, label="final contour")
    ax.plot(*start[0], "o", color="tab:blue", markersize=4)
    ax.plot(*goal[0], "o", color="tab:red", markersize=4)
    margin = 0.05 * max(width, height)
    ax.set_xlim(-margin, width + margin)
    ax.set_ylim(height + margin, -margin)  # v grows downwards
    ax.set_aspect("equal")
    ax.set_xlabel("u (pixels)")
    ax.set_ylabel("v (pixels, down)")
    ax.set_title("Image plane")
    ax.legend(loc="lower right", fontsize="x-small", framealpha=0.8)


def _rectangle(xy: tuple[float, float], width: float, height: float, **kwargs: Any) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle(xy, width, height, **kwargs)


def triad(ax: Any, cdMc: Array, length: float, label: Optional[str] = None) -> None:
    """Axes of a camera frame (x red, y green, z blue), plotted as (x, z, y)."""
    origin = cdMc[:3, 3]
    for axis in range(3):
        tip = origin + length * cdMc[:3, axis]
        ax.plot(
            [origin[0], tip[0]],
            [origin[2], tip[2]],
            [origin[1], tip[1]],
            color=_AXIS_COLOURS[axis],
            linewidth=1.4,
        )
    if label:
        ax.text(origin[0], origin[2], origin[1], f" {label}", fontsize="small")


def path_extent(paths: Sequence[Array]) -> float:
    stacked = np.vstack([p for p in paths if len(p)])
    span = float(np.max(np.ptp(stacked, axis=0))) if len(stacked) > 1 else 0.0
    return span if span > 0.0 else 0.1


def finish_3d(ax: Any, paths: Sequence[Array]) -> None:
    stacked = np.vstack(paths)
    centre = (stacked.max(axis=0) + stacked.min(axis=0)) / 2.0
    half = 0.6 * path_extent(paths)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[2] - half, centre[2] + half)
    ax.set_zlim(centre[1] + half, centre[1] - half)  # y of the camera frame points down
    ax.set_box_aspect((1.0, 1.0, 1.0))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.tick_params(labelsize="small")
    ax.set_xlabel("x (m)", labelpad=6)
    ax.set_ylabel("z (m, optical axis)", labelpad=6)
    ax.set_zlabel("y (m, down)", labelpad=8)
    ax.view_init(elev=20.0, azim=-60.0)


def plot_camera_path(ax: Any, result: SimulationResult) -> None:
    """Camera centre in the desired camera frame (3D axes), start/goal triads, straight line.

    ``ax`` must be a 3D axes (``figure.add_subplot(projection="3d")``).  For
    path following the polyline start -> waypoints -> goal is drawn dotted.
    """
    centres = result.camera_positions
    goal = np.zeros(3)
    extent = path_extent([centres, goal[None, :]])
    ax.plot(centres[:, 0], centres[:, 2], centres[:, 1], color="tab:purple", label="camera path")
    ax.plot(
        [centres[0, 0], 0.0],
        [centres[0, 2], 0.0],
        [centres[0, 1], 0.0],
        color="0.4",
        linestyle="--",
        linewidth=1.0,
        label="straight line",
    )
    if result.waypoint_positions is not None:
        poly = np.vstack([centres[:1], result.waypoint_positions, goal[None, :]])
        ax.plot(
            poly[:, 0],
            poly[:, 2],
            poly[:, 1],
            color="tab:orange",
            linestyle=":",
            marker="o",
            markersize=3,
            label="waypoint path",
        )
    start_cdMc = result.cdMo @ invert_pose(result.poses[0])
    triad(ax, start_cdMc, 0.15 * extent, "start")
    triad(ax, np.eye(4), 0.15 * extent, "goal")
    finish_3d(ax, [centres, goal[None, :]])
    ax.set_title("Camera path (desired frame)")
    ax.legend(loc="upper left", fontsize="x-small")


def plot_velocity(ax_linear: Axes, ax_angular: Axes, result: SimulationResult) -> None:
    """Linear (m/s) and angular (rad/s) camera velocity against time (s), two panels."""
    t = result.time
    v = result.velocities
    for i, name in enumerate(("x", "y", "z")):
        ax_linear.plot(t, v[:, i], color=_AXIS_COLOURS[i], label=f"v{name}")
        ax_angular.plot(t, v[:, 3 + i], color=_AXIS_COLOURS[i], label=f"ω{name}")
    ax_linear.set_ylabel("linear velocity (m/s)")
    ax_angular.set_ylabel("angular velocity (rad/s)")
    for ax in (ax_linear, ax_angular):
        ax.axhline(0.0, color="0.7", linewidth=0.6)
        ax.set_xlabel("time (s)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small")
    ax_linear.set_title("Camera velocity, translation")
    ax_angular.set_title("Camera velocity, rotation")


def plot_error(ax: Axes, result: SimulationResult) -> None:
    """Feature RMS error (normalized coordinates, log scale) against iteration."""
    errors = np.where(result.errors > 0.0, result.errors, np.nan)
    ax.semilogy(np.arange(len(errors)), errors, color="tab:blue", label="feature RMS")
    if result.scenario is not None:
        ax.axhline(
            result.scenario.tolerance,
            color="tab:red",
            linestyle="--",
            linewidth=1.0,
            label=f"tolerance {result.scenario.tolerance:g}",
        )
    ax.set_xlabel("iteration")
    ax.set_ylabel("RMS point error (normalized)")
    ax.set_title(f"Feature error ({result.status})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize="x-small")


def plot_shift(ax: Axes, result: SimulationResult) -> None:
    """Correspondence-free: the estimated cyclic shift (samples) against iteration, vs the true."""
    if result.shifts is None or result.shift is None:
        ax.text(0.5, 0.5, "no shift estimate\n(not correspondence-free)", ha="center", va="center")
        ax.set_axis_off()
        return
    iterations = np.arange(len(result.shifts))
    shifts = np.where(result.shifts >= 0, result.shifts, np.nan).astype(np.float64)
    ax.axhline(
        result.shift["true"], color="tab:red", linestyle="--", linewidth=1.2, label="true shift"
    )
    ax.step(
        iterations,
        shifts,
        where="post",
        color="tab:blue",
        linewidth=3.0,
        alpha=0.6,
        label="estimated shift",
        zorder=1,
    )
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    finite = shifts[np.isfinite(shifts)]
    low = min(float(finite.min()) if len(finite) else 0.0, result.shift["true"])
    high = max(float(finite.max()) if len(finite) else 0.0, result.shift["true"])
    ax.set_ylim(low - 2.0, high + 2.0)
    ax.set_xlabel("iteration")
    ax.set_ylabel("shift (samples)")
    ax.set_title("Correspondence shift estimate")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="x-small")


def _plot_cosine(ax: Axes, result: SimulationResult) -> None:
    assert result.cosines is not None
    ax.plot(np.arange(len(result.cosines)), result.cosines, color="tab:blue", label="cosine")
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("iteration")
    ax.set_ylabel("cos(achieved, desired velocity)")
    ax.set_title("Path following: velocity agreement")
    ax.grid(True, alpha=0.3)
    if result.waypoint_index is not None:
        twin = ax.twinx()
        twin.step(
            np.arange(len(result.waypoint_index)),
            result.waypoint_index,
            where="post",
            color="tab:orange",
            label="waypoint index",
        )
        twin.set_ylabel("current waypoint index", color="tab:orange")
        total = len(result.waypoint_positions) if result.waypoint_positions is not None else 0
        twin.set_ylim(-0.5, max(float(np.max(result.waypoint_index)), float(total)) + 0.5)
        twin.yaxis.set_major_locator(MaxNLocator(integer=True))


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, dict) and "joint" in value:  # a joint-limit stop
        return f"{value['joint']} ({value.get('side', '')})"
    return str(value)


def _plot_metrics(ax: Axes, result: SimulationResult) -> None:
    data = result.to_dict()
    lines = []
    for key, value in data.items():
        if isinstance(value, dict):  # (lists: the robot's joint names and angles)
            items = [(k, _short(v)) for k, v in value.items() if not isinstance(v, list)]
            if len(items) > 4:  # the robot block: one line per item
                lines.append(f"{key}:")
                lines += [f"  {k}: {v}" for k, v in items]
                continue
            value = ", ".join(f"{k}={v}" for k, v in items)
        elif isinstance(value, float):
            value = f"{value:.4g}"
        lines.append(f"{key}: {value}")
    ax.text(0.02, 0.98, "\n".join(lines), va="top", ha="left", family="monospace", fontsize=8)
    ax.set_axis_off()
    ax.set_title("Metrics")


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------


def save_figures(result: SimulationResult, out_dir: Union[str, Path]) -> list[Path]:
    """Write ``summary.png`` and one PNG per panel into ``out_dir``; returns the paths."""
    directory = Path(out_dir)
    written: list[Path] = []
    title = f"{result.name} — {result.method}: {result.status} after {result.iterations} iterations"

    summary = new_figure(16.0, 9.5)
    grid = summary.add_gridspec(2, 3)
    plot_image_plane(summary.add_subplot(grid[0, 0]), result)
    plot_camera_path(summary.add_subplot(grid[0, 1], projection="3d"), result)
    plot_error(summary.add_subplot(grid[0, 2]), result)
    plot_velocity(summary.add_subplot(grid[1, 0]), summary.add_subplot(grid[1, 1]), result)
    last = summary.add_subplot(grid[1, 2])
    if result.shift is not None:
        plot_shift(last, result)
    elif result.cosines is not None:
        _plot_cosine(last, result)
    else:
        _plot_metrics(last, result)
    summary.suptitle(title)
    summary.tight_layout()
    written.append(save_figure(summary, directory / "summary.png"))

    figure = new_figure(7.0, 5.6)
    plot_image_plane(figure.add_subplot(), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(save_figure(figure, directory / "image_plane.png"))

    figure = new_figure(7.0, 6.5)
    plot_camera_path(figure.add_subplot(projection="3d"), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(save_figure(figure, directory / "camera_path.png"))

    figure = new_figure(7.0, 6.5)
    plot_velocity(figure.add_subplot(2, 1, 1), figure.add_subplot(2, 1, 2), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(save_figure(figure, directory / "velocity.png"))

    figure = new_figure(7.0, 4.5)
    plot_error(figure.add_subplot(), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(save_figure(figure, directory / "error.png"))

    if result.shift is not None:
        figure = new_figure(7.0, 4.5)
        plot_shift(figure.add_subplot(), result)
        figure.suptitle(title, fontsize="small")
        figure.tight_layout()
        written.append(save_figure(figure, directory / "shift.png"))
    if result.weights is not None:
        written.append(plot_weights(result, directory / "weights.png"))
    if result.joint_positions is not None:  # on an arm: the joints against their limits
        from .robot import plot_joints

        written.append(plot_joints(result, directory / "joints.png"))
    return written
