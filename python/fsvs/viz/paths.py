"""Camera-path figures: several runs' paths compared, and path following against IBVS.

Paths are camera centres in the desired camera frame (metres, shown in mm).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence, Union

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes

from ..geometry import invert_pose, polyline_distance, segment_distance
from ..sim.result import SimulationResult
from .figure import new_figure, save_figure
from .plots import PATH_COLOURS, finish_3d, path_extent, triad

Array = npt.NDArray[np.float64]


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
    figure = new_figure(14.0, 11.0)
    ax3d: Any = figure.add_subplot(2, 2, 1, projection="3d")
    top = figure.add_subplot(2, 2, 2)
    side = figure.add_subplot(2, 2, 3)
    deviation = figure.add_subplot(2, 2, 4)
    goal = np.zeros(3)
    start = results[0].camera_positions[0]
    paths: list[Array] = [goal[None, :]]
    views = ((top, (0, 2)), (side, (2, 1)))
    for index, (result, label) in enumerate(zip(results, labels)):
        colour = PATH_COLOURS[index % len(PATH_COLOURS)]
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
            off_path = polyline_distance(c, poly)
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
    extent = path_extent(paths)
    triad(ax3d, results[0].cdMo @ invert_pose(results[0].poses[0]), 0.12 * extent, "start")
    triad(ax3d, np.eye(4), 0.12 * extent, "goal")
    finish_3d(ax3d, paths)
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
    return save_figure(figure, Path(out))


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
    """Distance (metres) of each point (K x 3) from the polyline (V x 3, V >= 2):
    :func:`fsvs.geometry.polyline_distance`."""
    return polyline_distance(points, polyline)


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
    half = 0.6 * path_extent(paths)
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
    (``fsvs.config.with_method(scenario, "ibvs")``).  Top row in 3D, bottom row in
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
    figure = new_figure(17.0, 11.0)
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
        triad(ax3d, result.cdMo @ invert_pose(result.poses[0]), 0.1 * path_extent(everything))
        triad(ax3d, np.eye(4), 0.1 * path_extent(everything))
        finish_3d(ax3d, everything)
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
    return save_figure(figure, Path(out))


def _length(path: Array) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
