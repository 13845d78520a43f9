"""Headless figures of simulation results (matplotlib, Agg canvas; pyplot is not used).

Frames and units: image plane in pixels (u right, v down, the image bounds
drawn); camera paths are camera centres in the desired camera frame (metres;
x right, y down, z along the desired optical axis, drawn with y pointing down);
velocities are the camera screw in the camera frame (m/s and rad/s) against
time in seconds; errors are the feature RMS in normalized image coordinates.

:func:`save_figures` writes ``summary.png`` and one PNG per panel
(``image_plane.png``, ``camera_path.png``, ``velocity.png``, ``error.png``, and
``shift.png`` for correspondence-free runs).  :func:`compare_paths` draws the
camera paths of several results side by side (3D and top view).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .simulator import SimulationResult, invert_pose, segment_distance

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

Array = npt.NDArray[np.float64]

_DPI = 110
_AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
_PATH_COLOURS = ("tab:purple", "tab:orange", "tab:cyan", "tab:olive", "tab:brown", "tab:pink")


def _new_figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), dpi=_DPI)
    FigureCanvasAgg(figure)
    return figure


def _save(figure: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=_DPI)
    return path


def _closed(points: Array) -> Array:
    return np.vstack([points, points[:1]])


def _camera(result: SimulationResult) -> tuple[float, float, float, float, int, int]:
    if result.scenario is None:
        raise ValueError("the result has no scenario attached (needed for the camera)")
    c = result.scenario.camera
    return c.fx, c.fy, c.cx, c.cy, c.width, c.height


# --------------------------------------------------------------------------------------------
# Panels
# --------------------------------------------------------------------------------------------


def plot_image_plane(ax: Axes, result: SimulationResult, tracks: int = 12) -> None:
    """Start and goal contours and the tracks of ``tracks`` points, in pixels (v down)."""
    fx, fy, cx, cy, width, height = _camera(result)

    def to_pixels(points: Array) -> Array:
        return np.column_stack([fx * points[..., 0] + cx, fy * points[..., 1] + cy])

    ax.add_patch(
        _rectangle((0.0, 0.0), width, height, edgecolor="0.3", facecolor="0.97", linewidth=1.0)
    )
    n = result.points.shape[1]
    step = max(1, n // max(tracks, 1))
    for index in range(0, n, step):
        track = result.points[:, index, :]
        uv = np.column_stack([fx * track[:, 0] + cx, fy * track[:, 1] + cy])
        ax.plot(
            uv[:, 0],
            uv[:, 1],
            color="0.55",
            linewidth=0.7,
            label="point tracks" if index == 0 else None,
        )
    start = to_pixels(result.points[0])
    goal = to_pixels(result.desired_points)
    final = to_pixels(result.points[-1])
    ax.plot(*_closed(start).T, color="tab:blue", linewidth=1.5, label="start contour")
    ax.plot(*_closed(goal).T, color="tab:red", linestyle="--", linewidth=1.5, label="goal contour")
    if result.status != "converged":
        ax.plot(*_closed(final).T, color="tab:purple", linewidth=1.0, label="final contour")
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


def _triad(ax: Any, cdMc: Array, length: float, label: Optional[str] = None) -> None:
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


def _path_extent(paths: Sequence[Array]) -> float:
    stacked = np.vstack([p for p in paths if len(p)])
    span = float(np.max(np.ptp(stacked, axis=0))) if len(stacked) > 1 else 0.0
    return span if span > 0.0 else 0.1


def _finish_3d(ax: Any, paths: Sequence[Array]) -> None:
    stacked = np.vstack(paths)
    centre = (stacked.max(axis=0) + stacked.min(axis=0)) / 2.0
    half = 0.6 * _path_extent(paths)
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
    extent = _path_extent([centres, goal[None, :]])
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
    _triad(ax, start_cdMc, 0.15 * extent, "start")
    _triad(ax, np.eye(4), 0.15 * extent, "goal")
    _finish_3d(ax, [centres, goal[None, :]])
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


def _plot_metrics(ax: Axes, result: SimulationResult) -> None:
    data = result.to_dict()
    lines = []
    for key, value in data.items():
        if isinstance(value, dict):
            value = ", ".join(f"{k}={v}" for k, v in value.items())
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

    summary = _new_figure(16.0, 9.5)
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
    written.append(_save(summary, directory / "summary.png"))

    figure = _new_figure(7.0, 5.6)
    plot_image_plane(figure.add_subplot(), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(_save(figure, directory / "image_plane.png"))

    figure = _new_figure(7.0, 6.5)
    plot_camera_path(figure.add_subplot(projection="3d"), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(_save(figure, directory / "camera_path.png"))

    figure = _new_figure(7.0, 6.5)
    plot_velocity(figure.add_subplot(2, 1, 1), figure.add_subplot(2, 1, 2), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(_save(figure, directory / "velocity.png"))

    figure = _new_figure(7.0, 4.5)
    plot_error(figure.add_subplot(), result)
    figure.suptitle(title, fontsize="small")
    figure.tight_layout()
    written.append(_save(figure, directory / "error.png"))

    if result.shift is not None:
        figure = _new_figure(7.0, 4.5)
        plot_shift(figure.add_subplot(), result)
        figure.suptitle(title, fontsize="small")
        figure.tight_layout()
        written.append(_save(figure, directory / "shift.png"))
    if result.weights is not None:
        written.append(plot_weights(result, directory / "weights.png"))
    return written


def compare_paths(
    results: Sequence[SimulationResult], labels: Sequence[str], out: Union[str, Path]
) -> Path:
    """Camera paths of several results in one figure (paper Figs. 2 vs 3, Fig. 4).

    Four panels, all in the desired camera frame (metres): 3D, top view (x-z),
    side view (z-y, y down), and the distance of the camera centre from the
    straight segment start -> goal against the distance travelled (mm).  The
    straight segment from the first result's start to the goal is dashed;
    waypoint polylines of path-following results are dotted.  Writes the PNG
    ``out`` and returns its path.
    """
    if len(results) != len(labels) or not results:
        raise ValueError("compare_paths needs as many labels as results, at least one")
    figure = _new_figure(14.0, 11.0)
    ax3d: Any = figure.add_subplot(2, 2, 1, projection="3d")
    top = figure.add_subplot(2, 2, 2)
    side = figure.add_subplot(2, 2, 3)
    deviation = figure.add_subplot(2, 2, 4)
    goal = np.zeros(3)
    start = results[0].camera_positions[0]
    paths: list[Array] = [goal[None, :]]
    views = ((top, (0, 2)), (side, (2, 1)))
    for index, (result, label) in enumerate(zip(results, labels)):
        colour = _PATH_COLOURS[index % len(_PATH_COLOURS)]
        c = result.camera_positions
        paths.append(c)
        text = f"{label}: {result.status}, {result.path_length_m:.3f} m"
        ax3d.plot(c[:, 0], c[:, 2], c[:, 1], color=colour, linewidth=1.6, label=text)
        for ax_plot, (i, j) in views:
            ax_plot.plot(c[:, i], c[:, j], color=colour, linewidth=1.6, label=text)
        travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))])
        off_line = segment_distance(c, c[0], goal) * 1e3
        deviation.plot(
            travelled,
            off_line,
            color=colour,
            linewidth=1.6,
            label=f"{label}: max {result.max_line_deviation_m * 1e3:.2f} mm",
        )
        if result.waypoint_positions is not None:
            poly = np.vstack([c[:1], result.waypoint_positions, goal[None, :]])
            paths.append(poly)
            off_path = np.min(
                np.vstack(
                    [segment_distance(c, poly[i], poly[i + 1]) for i in range(len(poly) - 1)]
                ),
                axis=0,
            )
            deviation.plot(
                travelled,
                off_path * 1e3,
                ":",
                color=colour,
                linewidth=1.6,
                label=f"{label}: from the waypoint path, max {off_path.max() * 1e3:.2f} mm",
            )
            ax3d.plot(poly[:, 0], poly[:, 2], poly[:, 1], ":o", color=colour, markersize=3)
            for ax_plot, (i, j) in views:
                ax_plot.plot(
                    poly[:, i],
                    poly[:, j],
                    ":o",
                    color=colour,
                    markersize=3,
                    label=f"{label}: waypoint path",
                )
    ax3d.plot(
        [start[0], 0.0],
        [start[2], 0.0],
        [start[1], 0.0],
        "--",
        color="0.4",
        linewidth=1.0,
        label="straight line",
    )
    ax3d.plot([start[0]], [start[2]], [start[1]], "s", color="k", markersize=5)
    ax3d.plot([0.0], [0.0], [0.0], "*", color="k", markersize=9)
    for ax_plot, (i, j) in views:
        ax_plot.plot(
            [start[i], 0.0],
            [start[j], 0.0],
            "--",
            color="0.4",
            linewidth=1.0,
            label="straight line",
        )
        ax_plot.plot([start[i]], [start[j]], "s", color="k", markersize=5)
        ax_plot.plot([0.0], [0.0], "*", color="k", markersize=9)
        ax_plot.set_aspect("equal", adjustable="datalim")
        ax_plot.grid(True, alpha=0.3)
        ax_plot.legend(loc="best", fontsize="x-small")
    extent = _path_extent(paths)
    _triad(ax3d, results[0].cdMo @ invert_pose(results[0].poses[0]), 0.12 * extent, "start")
    _triad(ax3d, np.eye(4), 0.12 * extent, "goal")
    _finish_3d(ax3d, paths)
    ax3d.set_title("Camera paths (desired camera frame)")
    ax3d.legend(loc="upper left", fontsize="x-small")
    top.set_xlabel("x (m)")
    top.set_ylabel("z (m, optical axis)")
    top.set_title("Top view, x-z (square: start, star: goal)")
    side.set_xlabel("z (m, optical axis)")
    side.set_ylabel("y (m, down)")
    side.invert_yaxis()
    side.set_title("Side view, z-y")
    deviation.set_xlabel("distance travelled by the camera centre (m)")
    deviation.set_ylabel("distance of the camera centre (mm)")
    deviation.set_title("Deviation from the straight line start → goal (dotted: waypoint path)")
    deviation.grid(True, alpha=0.3)
    deviation.legend(loc="best", fontsize="x-small")
    figure.tight_layout()
    return _save(figure, Path(out))


# --------------------------------------------------------------------------------------------
# Path following (paper §3.3, Algorithm 3, Fig. 4)
# --------------------------------------------------------------------------------------------

_IBVS_COLOUR = "tab:blue"
_SPEC_COLOUR = "tab:orange"
_FOLLOWED_COLOUR = "tab:purple"


def _specified_path(result: SimulationResult) -> Array:
    """The polyline start -> waypoints -> goal of a path-following result (K x 3, metres)."""
    if result.waypoint_positions is None:
        raise ValueError(f"'{result.name}' is not a path-following result (no waypoints)")
    start = result.camera_positions[:1]
    return np.vstack([start, result.waypoint_positions, np.zeros((1, 3))])


def polyline_deviation(points: npt.ArrayLike, polyline: npt.ArrayLike) -> Array:
    """Distance (metres) of each point (K x 3) from the polyline (V x 3, V >= 2)."""
    p = np.asarray(points, dtype=np.float64)
    v = np.asarray(polyline, dtype=np.float64)
    distances = [segment_distance(p, v[i], v[i + 1]) for i in range(len(v) - 1)]
    return np.asarray(np.min(np.vstack(distances), axis=0), dtype=np.float64)


def _mark_path(ax: Any, poly: Array, three_d: bool, faint: bool = False) -> None:
    """Start (square), numbered waypoints (circles W1, W2, ...) and goal (star)."""
    alpha = 0.45 if faint else 1.0

    def at(point: Array) -> tuple[Any, ...]:
        return (point[0], point[2], point[1]) if three_d else (point[0], point[2])

    ax.plot(*[[c] for c in at(poly[0])], "s", color="k", markersize=6, alpha=alpha)
    ax.plot(*[[c] for c in at(poly[-1])], "*", color="k", markersize=11, alpha=alpha)
    for index, point in enumerate(poly[1:-1], start=1):
        ax.plot(
            *[[c] for c in at(point)],
            "o",
            color=_SPEC_COLOUR,
            markeredgecolor="k",
            markersize=7,
            alpha=alpha,
        )
        if not faint:
            ax.text(*at(point), f"  W{index}", fontsize="small", fontweight="bold")


def _draw(ax: Any, path: Array, three_d: bool, **kwargs: Any) -> None:
    if three_d:
        ax.plot(path[:, 0], path[:, 2], path[:, 1], **kwargs)
    else:
        ax.plot(path[:, 0], path[:, 2], **kwargs)


def _finish_top(ax: Axes, paths: Sequence[Array]) -> None:
    stacked = np.vstack(paths)
    centre = (stacked.max(axis=0) + stacked.min(axis=0)) / 2.0
    half = 0.6 * _path_extent(paths)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[2] - half, centre[2] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m, optical axis)")
    ax.grid(True, alpha=0.3)


def plot_path_following(
    result: SimulationResult, ibvs: SimulationResult, out: Union[str, Path]
) -> Path:
    """The paper's Fig. 4: (a) IBVS, (b) the specified path, (c) the followed path.

    ``result`` is a path-following run and ``ibvs`` an IBVS run from the same start
    (``fsvs.scenario.with_method(scenario, "ibvs")``).  Top row in 3D, bottom row in
    top view (x-z plane), all in the desired camera frame (metres, y drawn down) and
    on the same scale; start square, waypoints W1, W2, ... circles, goal star.  The
    specified polyline is repeated faintly in (a) and (c), and each title gives the
    largest distance of the camera centre from it.  Writes the PNG ``out``.
    """
    poly = _specified_path(result)
    followed = result.camera_positions
    ibvs_path = ibvs.camera_positions
    pf_dev = float(np.max(polyline_deviation(followed, poly))) * 1e3
    ibvs_dev = float(np.max(polyline_deviation(ibvs_path, poly))) * 1e3
    reached = result.waypoints["reached"] if result.waypoints is not None else 0
    total = len(poly) - 2
    panels = (
        (
            "(a) Image-based visual servoing (IBVS)",
            f"{ibvs.status}, {ibvs.iterations} it.; {ibvs_dev:.1f} mm max from the path (b)",
            ibvs_path,
            _IBVS_COLOUR,
            "IBVS camera path",
        ),
        (
            "(b) Specified path to be followed",
            f"start → {total} waypoint(s) → goal, {_length(poly):.3f} m",
            poly,
            _SPEC_COLOUR,
            "specified path",
        ),
        (
            "(c) Path followed (weighted Fourier servoing)",
            f"{result.status}, {result.iterations} it., {reached}/{total} waypoints; "
            f"{pf_dev:.1f} mm max from (b)",
            followed,
            _FOLLOWED_COLOUR,
            "followed camera path",
        ),
    )
    figure = _new_figure(17.0, 11.0)
    everything = [ibvs_path, followed, poly]
    for column, (title, subtitle, path, colour, label) in enumerate(panels):
        ax3d: Any = figure.add_subplot(2, 3, column + 1, projection="3d")
        top = figure.add_subplot(2, 3, column + 4)
        for ax, three_d in ((ax3d, True), (top, False)):
            if column != 1:
                _draw(
                    ax,
                    poly,
                    three_d,
                    color=_SPEC_COLOUR,
                    linestyle=":",
                    linewidth=1.4,
                    alpha=0.8,
                    label="specified path (b), for reference",
                )
            _draw(
                ax,
                path,
                three_d,
                color=colour,
                linewidth=2.2 if column != 1 else 1.8,
                linestyle="-" if column != 1 else "--",
                label=label,
            )
            _mark_path(ax, poly, three_d)
        _triad(ax3d, result.cdMo @ invert_pose(result.poses[0]), 0.1 * _path_extent(everything))
        _triad(ax3d, np.eye(4), 0.1 * _path_extent(everything))
        _finish_3d(ax3d, everything)
        ax3d.set_title(f"{title}\n{subtitle}", fontsize="medium")
        ax3d.legend(loc="upper left", fontsize="x-small")
        _finish_top(top, everything)
        top.set_title(f"{title.split(' ', 1)[0]} top view (x-z), lines as above", fontsize="medium")
    figure.suptitle(
        f"{result.name}: path following (paper Fig. 4); camera centre in the desired camera "
        "frame. Square: start, circles: waypoints, star: goal",
        fontsize="medium",
    )
    figure.tight_layout()
    return _save(figure, Path(out))


def _length(path: Array) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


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
    figure = _new_figure(12.0, 13.0)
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
    return _save(figure, Path(out))
