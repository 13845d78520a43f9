"""The paper's figures on straight Cartesian paths (§3.2, §4.1): Fig. 1 and Figs. 2-3.

Headless (matplotlib Agg canvas, no pyplot); every function writes PNG files and
returns their paths.  Conventions as in :mod:`fsvs.viz.plots`: image points in pixels
(u right, v down, the image bounds drawn), camera centres in the desired camera
frame (metres), angles in degrees, time in seconds.

* :func:`fig1_figures` -- Fig. 1: (a) the current and (b) the desired view of the
  Fig. 2 target, separated by a camera rotation of 10 deg about x and 10 deg about z
  (no translation); (c) the first- and second-order Taylor approximations
  (:func:`fsvs.taylor_warp`) of the warp of a rotation about x against the exact
  warp (:func:`fsvs.warp_rotation`); (d) the stages of the iterative estimate
  (Algorithm 2, :func:`fsvs.estimate_rotation` ``history_deg``): the current contour
  warped by each stage's rotation converges onto the desired contour.  A second
  figure plots the Taylor error against the angle (orders 2 and 3) and the error
  of the estimate against the iteration.
* :func:`fig2_fig3_figures` -- Figs. 2-3 side by side: the camera paths of the
  straight-line servo (``paper-fig2-straight-line-5dof``) and of IBVS
  (``paper-fig3-ibvs-5dof``) from the same start (:func:`fsvs.viz.compare_paths`:
  3D, top and side views, distance from the straight segment), and their image,
  rotation and translation errors against time (:func:`fig2_fig3_errors`).
* :func:`orbit_start`, :func:`run_start` -- the 6-DOF starts of
  ``docs/straight-line.md`` (orbiting the target at 1 m) and runs from them.

``python -m fsvs.viz.paper_figures OUT`` writes all of them into ``OUT``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator

from .._fsvs import (
    StraightLineServo,
    estimate_rotation,
    so3_exp,
    so3_log,
    taylor_warp,
    warp_rotation,
)
from ..config.model import Camera, Scenario
from ..config.scenario import builtin_scenario_path, scenario_from_dict
from ..config.schema import read_scenario_dict
from ..geometry import invert_pose, to_pixels
from ..sim.result import SimulationResult
from ..sim.simulator import Simulator
from .figure import closed, new_figure, save_figure

__all__ = [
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

Array = npt.NDArray[np.float64]

FIG2_SCENARIO = "paper-fig2-straight-line-5dof"
FIG3_SCENARIO = "paper-fig3-ibvs-5dof"
#: Fig. 1: theta-u (degrees) of the current camera in the desired camera frame.
FIG1_ROTATION_DEG = (10.0, 0.0, 10.0)
#: Fig. 1c: the angle (degrees) of the rotation about x whose warp is approximated.
FIG1_TAYLOR_DEG = 10.0
#: Fig. 1d: the paper's estimator: eq. 15 (k = 0 dropped) on the 5-DOF axes rx, rz.
FIG1_AXES = "xz"
FIG1_MODEL = "rotation"

_ORDER_STYLES = {1: ("tab:orange", "--"), 2: ("tab:green", "-.")}


def _builtin(name: str) -> dict[str, Any]:
    return read_scenario_dict(builtin_scenario_path(name))


# --------------------------------------------------------------------------------------------
# Fig. 1
# --------------------------------------------------------------------------------------------


class Fig1Views:
    """The two views of Fig. 1: normalized points ``current`` and ``desired`` (N, 2).

    ``rotation`` is ``dRc`` (the current camera orientation in the desired frame,
    the same camera centre), so that ``desired = warp_rotation(current, rotation)``;
    ``camera`` gives the pixel conversion.
    """

    def __init__(self, current: Array, desired: Array, rotation: Array, camera: Camera) -> None:
        self.current = current
        self.desired = desired
        self.rotation = rotation
        self.camera = camera

    def pixels(self, points: Array) -> Array:
        """Normalized points (N, 2) to pixels ``(fx*x + cx, fy*y + cy)``."""
        return to_pixels(points, self.camera.intrinsics)


def fig1_views(rotation_deg: Sequence[float] = FIG1_ROTATION_DEG) -> Fig1Views:
    """The Fig. 2 target seen from the desired pose and from the camera rotated by
    ``rotation_deg`` (theta-u, degrees, of ``dRc``) about its centre."""
    data = _builtin(FIG2_SCENARIO)
    data["start"] = {"cdMc": [0.0, 0.0, 0.0, *[float(a) for a in rotation_deg]]}
    simulator = Simulator(scenario_from_dict(data, source=f"{FIG2_SCENARIO} (Fig. 1)"))
    current = simulator.measure_pose(simulator.start_cMo)
    if not current.visible:
        raise ValueError(f"Fig. 1: the rotated view loses the target ({current.reason})")
    rotation = so3_exp(np.radians(np.asarray(rotation_deg, dtype=np.float64)))
    return Fig1Views(
        current.true_points, simulator.desired.copy(), rotation, simulator.scenario.camera
    )


def _image_axes(ax: Axes, views: Fig1Views, title: str) -> None:
    from matplotlib.patches import Rectangle

    c = views.camera
    ax.add_patch(
        Rectangle((0.0, 0.0), c.width, c.height, edgecolor="0.3", facecolor="0.97", linewidth=1.0)
    )
    margin = 0.04 * max(c.width, c.height)
    ax.set_xlim(-margin, c.width + margin)
    ax.set_ylim(c.height + margin, -margin)  # v points down
    ax.set_aspect("equal")
    ax.set_xlabel("u (pixels)")
    ax.set_ylabel("v (pixels, down)")
    ax.set_title(title, fontsize="medium")


def _draw_contour(ax: Axes, uv: Array, mark_first: bool = True, **style: Any) -> None:
    ax.plot(*closed(uv).T, **style)
    if mark_first:
        ax.plot(*uv[0], "o", color=style.get("color", "k"), markersize=4)


def _rms_pixels(views: Fig1Views, a: Array, b: Array) -> float:
    d = views.pixels(a) - views.pixels(b)
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def _max_pixels(views: Fig1Views, a: Array, b: Array) -> float:
    return float(np.max(np.linalg.norm(views.pixels(a) - views.pixels(b), axis=1)))


def _angle_between_deg(a: Array, b: Array) -> float:
    return math.degrees(float(np.linalg.norm(so3_log(a @ b.T))))


def _taylor_inset(
    ax: Axes, views: Fig1Views, exact: Array, approximations: dict[int, Array]
) -> None:
    """A magnified view around the point where the first-order warp is worst."""
    first = views.pixels(approximations[1])
    target = views.pixels(exact)
    worst = int(np.argmax(np.linalg.norm(first - target, axis=1)))
    centre = 0.5 * (first[worst] + target[worst])
    half = 4.0 * max(float(np.linalg.norm(first[worst] - target[worst])), 1.0)
    inset = ax.inset_axes((0.63, 0.04, 0.35, 0.42))
    inset.plot(*closed(target).T, color="k", linewidth=1.8)
    for order, (colour, style) in _ORDER_STYLES.items():
        inset.plot(
            *closed(views.pixels(approximations[order])).T,
            color=colour,
            linestyle=style,
            linewidth=1.6,
        )
    inset.set_xlim(centre[0] - half, centre[0] + half)
    inset.set_ylim(centre[1] + half, centre[1] - half)
    inset.set_aspect("equal")
    inset.tick_params(labelsize="x-small")
    inset.set_title(f"zoom ({2 * half:.0f} px wide)", fontsize="x-small")
    ax.indicate_inset_zoom(inset, edgecolor="0.3")


def _fig1_panels(views: Fig1Views, out: Path) -> Path:
    figure = new_figure(14.0, 13.5)
    axes = [figure.add_subplot(2, 2, i) for i in range(1, 5)]
    rx, ry, rz = FIG1_ROTATION_DEG
    rotation_text = f"θu = ({rx:g}°, {ry:g}°, {rz:g}°)"

    # (a), (b): the two views.
    _image_axes(axes[0], views, f"(a) Current view: camera rotated by {rotation_text}")
    _draw_contour(
        axes[0],
        views.pixels(views.current),
        color="tab:blue",
        linewidth=1.6,
        label="current contour",
    )
    _draw_contour(
        axes[0],
        views.pixels(views.desired),
        mark_first=False,
        color="tab:red",
        linestyle=":",
        linewidth=1.0,
        label="desired contour (for reference)",
    )
    _image_axes(axes[1], views, "(b) Desired view (fronto-parallel, target at 1 m)")
    _draw_contour(
        axes[1],
        views.pixels(views.desired),
        color="tab:red",
        linewidth=1.6,
        label="desired contour",
    )

    # (c): Taylor approximations of the warp of a rotation about x.
    theta = np.radians([FIG1_TAYLOR_DEG, 0.0, 0.0])
    source = views.desired
    exact = warp_rotation(source, so3_exp(theta))
    _image_axes(
        axes[2],
        views,
        f"(c) Warp x' = π(R·[x; 1]) of the desired contour, R = {FIG1_TAYLOR_DEG:g}° about x",
    )
    _draw_contour(
        axes[2],
        views.pixels(source),
        mark_first=False,
        color="0.6",
        linestyle=":",
        linewidth=1.0,
        label="contour before the warp (desired view)",
    )
    _draw_contour(axes[2], views.pixels(exact), color="k", linewidth=1.8, label="exact warp")
    approximations = {order: taylor_warp(source, theta, order=order) for order in _ORDER_STYLES}
    for order, (colour, style) in _ORDER_STYLES.items():
        worst = _max_pixels(views, approximations[order], exact)
        _draw_contour(
            axes[2],
            views.pixels(approximations[order]),
            color=colour,
            linestyle=style,
            linewidth=1.6,
            label=f"Taylor order {order} (max error {worst:.2f} px)",
        )
    _taylor_inset(axes[2], views, exact, approximations)

    # (d): stages of Algorithm 2.
    estimate = estimate_rotation(views.current, views.desired, axes=FIG1_AXES, model=FIG1_MODEL)
    history = np.atleast_2d(np.asarray(estimate.history_deg, dtype=np.float64))
    _image_axes(
        axes[3],
        views,
        f"(d) Algorithm 2 (model '{FIG1_MODEL}', axes {FIG1_AXES}): current contour "
        "warped by each stage",
    )
    _draw_contour(
        axes[3],
        views.pixels(views.current),
        color="tab:blue",
        linewidth=1.4,
        label=f"current (start), {_rms_pixels(views, views.current, views.desired):.1f} px RMS",
    )
    cmap = _colormap("viridis")
    shown = min(len(history), 6)
    for index in range(shown):
        stage = history[index]
        warped = warp_rotation(views.current, so3_exp(np.radians(stage)))
        error = _angle_between_deg(so3_exp(np.radians(stage)), views.rotation)
        colour = cmap(0.15 + 0.7 * index / max(shown - 1, 1))
        _draw_contour(
            axes[3],
            views.pixels(warped),
            mark_first=False,
            color=colour,
            linewidth=1.2,
            label=f"stage {index + 1}: θu = ({stage[0]:.2f}°, {stage[1]:.2f}°, {stage[2]:.2f}°), "
            f"off by {error:.2g}°, {_rms_pixels(views, warped, views.desired):.2g} px RMS",
        )
    _draw_contour(
        axes[3],
        views.pixels(views.desired),
        mark_first=False,
        color="tab:red",
        linestyle="--",
        linewidth=1.4,
        label="desired",
    )
    for ax in axes[:2]:
        ax.legend(loc="lower left", fontsize="x-small", framealpha=0.85)
    for ax in axes[2:]:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize="x-small", ncol=1)
    figure.suptitle(
        "Fig. 1 — rotation estimation between two views of a planar contour "
        f"(Fig. 2 target, N = {len(views.current)} points, f = {views.camera.fx:g} px); "
        f"Algorithm 2 converged in {estimate.iterations} iterations",
        fontsize="medium",
    )
    figure.tight_layout()
    return save_figure(figure, out)


def _colormap(name: str) -> Any:
    from matplotlib import colormaps

    return colormaps[name]


def _fig1_convergence(views: Fig1Views, out: Path) -> Path:
    figure = new_figure(14.0, 5.2)
    taylor = figure.add_subplot(1, 2, 1)
    iterations = figure.add_subplot(1, 2, 2)

    # Taylor error against the angle (rotation about x), in pixels.
    angles = np.geomspace(0.1, 30.0, 40)
    source = views.desired
    for order, (colour, style) in _ORDER_STYLES.items():
        errors = []
        for angle in angles:
            theta = np.radians([angle, 0.0, 0.0])
            exact = warp_rotation(source, so3_exp(theta))
            errors.append(_max_pixels(views, taylor_warp(source, theta, order=order), exact))
        values = np.array(errors)
        taylor.loglog(
            angles,
            values,
            color=colour,
            linestyle=style,
            linewidth=1.8,
            label=f"Taylor order {order}",
        )
        slope = order + 1
        reference = values[0] * (angles / angles[0]) ** slope
        taylor.loglog(
            angles,
            reference,
            color=colour,
            linestyle=":",
            linewidth=0.9,
            label=f"∝ angle^{slope} (through the first point)",
        )
    ticks = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0]
    taylor.set_xticks(ticks, [f"{t:g}" for t in ticks])
    taylor.set_xlabel("rotation about x (degrees)")
    taylor.set_ylabel("max point error against the exact warp (pixels)")
    taylor.set_title("Taylor approximation of the rotation warp (desired contour)")
    taylor.grid(True, which="both", alpha=0.3)
    taylor.legend(loc="upper left", fontsize="x-small")

    # Error of each stage of Algorithm 2 against the iteration, for three models.
    for model, colour in (
        ("rotation", "tab:purple"),
        ("pure", "tab:blue"),
        ("general", "tab:orange"),
    ):
        estimate = estimate_rotation(views.current, views.desired, axes=FIG1_AXES, model=model)
        history = np.atleast_2d(np.asarray(estimate.history_deg, dtype=np.float64))
        stage_errors: list[float] = []
        for stage in history:
            stage_errors.append(_angle_between_deg(so3_exp(np.radians(stage)), views.rotation))
        steps = np.arange(0, len(stage_errors) + 1)
        start = _angle_between_deg(np.eye(3), views.rotation)
        values = np.maximum(np.array([start, *stage_errors]), 1e-14)
        iterations.semilogy(
            steps,
            values,
            "o-",
            color=colour,
            markersize=4,
            label=f"model '{model}' ({estimate.iterations} iterations)",
        )
    iterations.axhline(0.01, color="0.4", linestyle="--", linewidth=1.0, label="0.01°")
    iterations.set_xlabel("iteration of Algorithm 2 (0: identity)")
    iterations.set_ylabel("error of the estimate (degrees, log)")
    iterations.set_title(f"Iterative estimate on the Fig. 1 views (axes {FIG1_AXES})")
    iterations.xaxis.set_major_locator(MaxNLocator(integer=True))
    iterations.grid(True, which="both", alpha=0.3)
    iterations.legend(loc="upper right", fontsize="x-small")
    figure.tight_layout()
    return save_figure(figure, out)


def fig1_figures(out_dir: Union[str, Path]) -> list[Path]:
    """Write ``fig1-rotation-estimation.png`` (panels a-d) and ``fig1-convergence.png``."""
    directory = Path(out_dir)
    views = fig1_views()
    return [
        _fig1_panels(views, directory / "fig1-rotation-estimation.png"),
        _fig1_convergence(views, directory / "fig1-convergence.png"),
    ]


# --------------------------------------------------------------------------------------------
# Figs. 2-3
# --------------------------------------------------------------------------------------------


def pose_errors(result: SimulationResult) -> tuple[Array, Array]:
    """Per sample: the camera's rotation error (degrees) and translation error (metres)."""
    rotation = []
    translation = []
    for cMo in result.poses:
        cdMc = result.cdMo @ invert_pose(cMo)
        rotation.append(math.degrees(float(np.linalg.norm(so3_log(cdMc[:3, :3])))))
        translation.append(float(np.linalg.norm(cdMc[:3, 3])))
    return np.array(rotation), np.array(translation)


def fig2_fig3_errors(
    results: Sequence[SimulationResult], labels: Sequence[str], out: Union[str, Path]
) -> Path:
    """Image error (pixels RMS), rotation error and translation error against time.

    The paper's Figs. 2a and 3a plot the image error; the rotation and translation
    errors show the decoupling (Fig. 2b).  Log scales; ``results`` share a camera.
    """
    if len(results) != len(labels) or not results:
        raise ValueError("fig2_fig3_errors needs as many labels as results, at least one")
    figure = new_figure(15.0, 4.8)
    image = figure.add_subplot(1, 3, 1)
    rotation = figure.add_subplot(1, 3, 2)
    translation = figure.add_subplot(1, 3, 3)
    colours = ("tab:purple", "tab:orange", "tab:cyan", "tab:olive")
    for index, (result, label) in enumerate(zip(results, labels)):
        colour = colours[index % len(colours)]
        focal = result.scenario.camera.fx if result.scenario is not None else 1.0
        pixels = np.where(result.errors > 0.0, result.errors * focal, np.nan)
        text = f"{label}: {result.status} at {result.time[-1]:g} s ({result.iterations} it.)"
        image.semilogy(result.time, pixels, color=colour, linewidth=1.6, label=text)
        angle, distance = pose_errors(result)
        rotation.semilogy(
            result.time,
            np.maximum(angle, 1e-12),
            color=colour,
            linewidth=1.6,
            label=f"{label}: final {angle[-1]:.2g}°",
        )
        translation.semilogy(
            result.time,
            np.maximum(distance * 1e3, 1e-12),
            color=colour,
            linewidth=1.6,
            label=f"{label}: final {distance[-1] * 1e3:.2g} mm",
        )
    first = results[0]
    if first.scenario is not None:
        focal = first.scenario.camera.fx
        image.axhline(
            first.scenario.tolerance * focal,
            color="0.4",
            linestyle="--",
            linewidth=1.0,
            label=f"tolerance ({first.scenario.tolerance:g} normalized)",
        )
    # A run that stalls (5-DOF IBVS stops at max_iterations) would squeeze the others.
    converged = [r.time[-1] for r in results if r.converged]
    longest = max(r.time[-1] for r in results)
    if converged and longest > 2.0 * max(converged):
        for ax in (image, rotation, translation):
            ax.set_xlim(0.0, 2.0 * max(converged))
        figure.text(
            0.5,
            0.01,
            f"time axis cut at {2.0 * max(converged):g} s; the run that did not converge "
            f"goes on to {longest:g} s at the level shown",
            ha="center",
            fontsize="small",
            color="0.3",
        )
    image.set_ylabel("RMS image point error (pixels)")
    image.set_title("Image error (paper Figs. 2a, 3a)")
    rotation.set_ylabel("rotation error |θu| (degrees)")
    rotation.set_title("Rotation error of the camera")
    translation.set_ylabel("distance of the camera centre to the goal (mm)")
    translation.set_title("Translation error of the camera")
    for ax in (image, rotation, translation):
        ax.set_xlabel("time (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small")
    figure.tight_layout(rect=(0.0, 0.04, 1.0, 1.0))
    return save_figure(figure, Path(out))


def fig2_fig3_figures(
    out_dir: Union[str, Path],
    straight: Optional[SimulationResult] = None,
    ibvs: Optional[SimulationResult] = None,
    paths: bool = True,
) -> list[Path]:
    """Figs. 2 vs 3: ``compare-fig2-fig3.png`` (paths, with ``paths``) and
    ``fig2-fig3-errors.png``.  Runs the two built-in scenarios when not given."""
    from ..sim.simulator import simulate
    from .paths import compare_paths

    directory = Path(out_dir)
    if straight is None:
        straight = simulate(scenario_from_dict(_builtin(FIG2_SCENARIO), source=FIG2_SCENARIO))
    if ibvs is None:
        ibvs = simulate(scenario_from_dict(_builtin(FIG3_SCENARIO), source=FIG3_SCENARIO))
    runs = [straight, ibvs]
    labels = ["straight-line (Fig. 2)", "IBVS (Fig. 3)"]
    written = []
    if paths:
        written.append(compare_paths(runs, labels, directory / "compare-fig2-fig3.png"))
    written.append(fig2_fig3_errors(runs, labels, directory / "fig2-fig3-errors.png"))
    return written


# --------------------------------------------------------------------------------------------
# 6-DOF starts
# --------------------------------------------------------------------------------------------


def orbit_start(
    tilt_deg: float, axis_deg: float, inplane_deg: float = 15.0, distance: float = 1.0
) -> list[float]:
    """A start ``cdMc`` pose vector orbiting the target centre ``(0, 0, distance)``.

    ``R = exp(tilt * (cos a, sin a, 0)) @ Rz(inplane)`` (``a = axis_deg``) and the
    camera centre ``c = p - R p`` with ``p = (0, 0, distance)``: the target centre
    stays on the optical axis at ``distance``.  Returns ``[c, theta-u of R in deg]``.
    """
    a = math.radians(axis_deg)
    tilt = math.radians(tilt_deg) * np.array([math.cos(a), math.sin(a), 0.0])
    rotation = so3_exp(tilt) @ so3_exp(np.array([0.0, 0.0, math.radians(inplane_deg)]))
    target = np.array([0.0, 0.0, distance])
    centre = target - rotation @ target
    theta_u = np.degrees(so3_log(rotation))
    return [float(v) for v in (*centre, *theta_u)]


def run_start(
    start_cdMc: Sequence[float],
    method: str = "straight-line",
    estimator: Optional[str] = None,
    dof: Optional[Sequence[str]] = None,
    base: str = FIG2_SCENARIO,
    name: Optional[str] = None,
    **overrides: Any,
) -> SimulationResult:
    """Run the built-in scenario ``base`` (camera, target, goal) from another start.

    ``dof=None`` actuates all six axes; ``estimator`` (``straight-line`` only) builds
    :class:`fsvs.StraightLineServo` with that estimator instead of the default
    ``"auto"``; ``overrides`` replace top-level scenario keys (``dt``, ``gain``...).
    """
    data = _builtin(base)
    data.pop("dof", None)
    if dof is not None:
        data["dof"] = list(dof)
    data["method"] = method
    data["start"] = {"cdMc": [float(v) for v in start_cdMc]}
    data["name"] = name or f"{base}--{method}" + (f"-{estimator}" if estimator else "")
    data.update(overrides)
    scenario: Scenario = scenario_from_dict(data, source=f"{base} (variant)")
    simulator = Simulator(scenario)
    if estimator is not None:
        if method != "straight-line":
            raise ValueError("estimator is only used by method 'straight-line'")
        simulator.law = StraightLineServo(
            simulator.desired,
            simulator.desired_depths,
            gain=scenario.gain,
            rotation_gain=scenario.rotation_gain,
            dof=list(scenario.dof),
            estimator=estimator,
        )
    return simulator.run()


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m fsvs.viz.paper_figures OUT``: write the Fig. 1 and Figs. 2-3 figures."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1 or args[0].startswith("-"):
        print("usage: python -m fsvs.paper_figures OUT_DIR", file=sys.stderr)
        return 2
    written = fig1_figures(args[0]) + fig2_fig3_figures(args[0])
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
