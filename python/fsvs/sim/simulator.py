"""Free-flying camera simulation of a scenario.

Frames and units: ``cMo`` is the target pose in the current camera frame (4x4,
metres); ``cdMo`` the target in the desired camera frame; ``cdMc = cdMo @
inv(cMo)`` the current camera in the desired camera frame, whose translation is
the camera centre used for the path metrics.  Image points are normalized
coordinates (``x = X/Z``), pixels only where a name says so.  Velocity screws
``(vx, vy, vz, wx, wy, wz)`` are of the camera in the camera frame (m/s, rad/s).

One sample ``k`` (time ``k*dt``):

1. project the target with :func:`fsvs.project_points` at ``cMo_k``; stop
   ``target_lost`` if a depth is not positive or a true (noise-free) pixel is
   outside ``[0, width) x [0, height)``;
2. add seeded Gaussian pixel noise (``numpy.random.default_rng(seed)``,
   ``sigma/fx`` and ``sigma/fy`` in normalized coordinates);
3. feature error: RMS over the points of the 2D distance between the measured
   and desired points with the true correspondence; stop ``converged`` below
   ``tolerance`` (path following: only once every waypoint is reached),
   ``diverged`` as documented in :class:`Simulator`;
4. evaluate the law (timed), saturate, and move the platform (:mod:`fsvs.sim.platform`):
   ``cMo_{k+1} = inv(se3_exp(v*dt)) @ cMo_k``, or on an arm (``[robot]``) the joints
   and the forward kinematics (a step that would cross a joint limit: ``joint_limit``).

At a ``converged`` or ``max_iterations`` stop the law is evaluated once more at
the final sample (so the last shift estimate is the one at the final pose), but
that velocity is not applied.
"""

from __future__ import annotations

import math
import time
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from .._fsvs import ContourRegistration, contour_area, pose_to_matrix, project_points
from ..config.methods import CORRESPONDENCE_METHODS, REGISTERING_METHODS
from ..config.model import Scenario
from ..config.schema import ScenarioError
from ..config.targets import TargetError, make_target, object_points
from ..geometry import (
    about_target_normal,
    inverse_depth_plane,
    invert_pose,
    plane_in_camera,
    plane_side,
    rms_error,
    saturate,
    symmetry_twins,
    to_pixels,
)
from .laws import LAWS, build_law, method_error
from .metrics import camera_path, path_arrays, path_sample, shift_summary
from .platform import PlatformStop, make_platform
from .progress import progress_bar
from .result import Measurement, SimulationResult, Status, StepRecord, gain_record

Array = npt.NDArray[np.float64]


#: ``diverged`` when the feature error exceeds this factor times its initial value.
DIVERGENCE_FACTOR = 1e3
#: ``diverged`` when the error grew at every one of this many consecutive samples
#: and is above its initial value.
DIVERGENCE_GROWTH_STEPS = 200


class Simulator:
    """Step-by-step simulation of one scenario (see the module docstring for a sample).

    ``step()`` runs one control step without stop checks (for tests and
    interactive use); ``run()`` runs to a stop.  Stops, checked in this order at
    every sample: ``target_lost`` (a depth <= 0, the camera on the other side of the target
    plane than the desired camera, or a true pixel outside the
    image), ``diverged`` (a non-finite pose, point or error), ``converged``,
    ``diverged`` (error above :data:`DIVERGENCE_FACTOR` times the initial error,
    or growing at each of :data:`DIVERGENCE_GROWTH_STEPS` consecutive samples while
    above the initial error), ``max_iterations``; then a non-finite velocity, or
    a ``ValueError`` from the core during a step, stops ``diverged``; on an arm, a step
    that would cross a joint position limit stops ``joint_limit`` (``docs/robot.md``).
    """

    def __init__(self, scenario: Scenario) -> None:
        #: features = "image": the renderer and contour extractor (fsvs.imaging.ImageSensor),
        #: used by measure_pose; None for features = "points".
        self.sensor: Any = None
        if scenario.features == "image":
            from ..imaging.sensor import ImageSensor

            try:
                self.sensor = ImageSensor(scenario)
            except ImportError as err:
                raise ScenarioError(scenario.source, "features", str(err)) from None
        #: whether the law registers the current contour onto the desired one (then, from
        #: an image, it gets the denser sampling of IMAGE_REGISTRATION_FACTOR x N points;
        #: from an image PBVS takes its pose from the contour).
        self._registers = scenario.method in REGISTERING_METHODS
        #: features = "image", moments with the current or mean interaction: the
        #: registration that estimates the current plane (built at the first step).
        self._plane_registration: Optional[Any] = None
        self.scenario = scenario
        camera = scenario.camera
        self._focal = np.array([camera.fx, camera.fy])
        self._intrinsics = camera.intrinsics
        try:
            self.contour = make_target(scenario.target)
        except TargetError as err:
            raise ScenarioError(scenario.source, f"target.{err.key}", str(err)) from None
        self.object_points = object_points(self.contour)
        self.n_points = len(self.contour)
        #: the target's rotational symmetries (docs/scenarios.md, "Symmetric targets"):
        #: (k, theta); the camera at ``cdMo @ Rz(theta)`` sees the desired image with
        #: every point n where the desired view has point n + k.
        self.twins = symmetry_twins(self.contour)
        #: the twin k of the last feature error (0: the desired pose itself).
        self.twin = 0

        self.cdMo = pose_to_matrix(np.array(scenario.desired_cMo))
        #: the side of the target plane the desired camera is on (+1/-1); a camera on the
        #: other side has lost the target (set after the desired view is measured).
        self._front_side: Optional[float] = None
        try:
            desired = self.measure_pose(self.cdMo)
            if desired.visible:  # the core's rule: the desired view encloses an area
                contour_area(desired.points)
        except ValueError as err:  # e.g. a depth the projection or the contour cannot take
            raise ScenarioError(scenario.source, "desired.cMo", str(err)) from None
        if not desired.visible:
            raise ScenarioError(
                scenario.source,
                "desired.cMo",
                f"expected the whole target in front of the desired camera and inside the image; "
                f"{desired.reason}",
            )
        #: desired points and depths with the true correspondence (row n = target point n),
        #: for the metrics and the laws that take the true correspondence.
        #: (``points`` is ``true_points`` without noise; features = "image": the contour
        #: extracted from the rendered desired image, listed from the image of target
        #: point 0 for the metrics only.)
        self.desired = desired.points
        self.desired_depths = desired.depths
        #: the desired contour and depths as a law that finds the correspondence itself
        #: sees them before the listing offset (features = "image": the extracted contour
        #: from where the extractor starts it, N points, and the depths of the desired
        #: plane along its rays); see :attr:`listed_desired`.
        self._law_desired = desired.law_input
        self.law_desired_depths = desired.depths
        #: features = "image", laws that register: the desired outline resampled to
        #: :data:`IMAGE_REGISTRATION_FACTOR` x N points, the registration's model.
        self.registration_model: Optional[Array] = None
        if self.sensor is not None:
            from ..geometry import plane_depths

            if self._registers:
                self.registration_model = self.sensor.resampled(desired.outline, 0)
                self._law_desired = self.sensor.resampled(desired.outline, self.n_points)
            self.law_desired_depths = plane_depths(self.cdMo, self._law_desired)
        self._front_side = plane_side(self.cdMo)
        if scenario.start_cMo is not None:
            self.start_cMo = pose_to_matrix(np.array(scenario.start_cMo))
        else:
            assert scenario.start_cdMc is not None
            cdMc = pose_to_matrix(np.array(scenario.start_cdMc))
            self.start_cMo = invert_pose(cdMc) @ self.cdMo
        #: what carries the camera: the free-flying camera, or the arm of [robot]
        self.platform, self.start_cMo = make_platform(scenario, self.cdMo, self.start_cMo)
        self.offset = scenario.true_shift
        self.waypoint_matrices: Optional[Array] = None
        if scenario.path is not None:
            self.waypoint_matrices = np.stack(
                [pose_to_matrix(np.array(w)) for w in scenario.path.waypoints]
            )
        self.law = build_law(self)
        self.rng = np.random.default_rng(scenario.seed)
        self.cMo = self.start_cMo.copy()
        self.k = 0
        self._law_checked = False
        #: the law's applied_gain at the last applied step of run() (adaptive gains)
        self._last_gain: Optional[float] = None

    # -- construction -----------------------------------------------------------------------

    def current_plane(self, measurement: Measurement) -> tuple[float, float, float]:
        """The current target plane ``1/Z = a x + b y + c`` of the moment law: from the
        simulator's pose with ``features = "points"``; from an image, from the pose of the
        contour registration (``ContourRegistration.pose``) and the desired plane, since
        nothing but the image may reach the law."""
        if self.sensor is None:
            return inverse_depth_plane(measurement.cMo)
        if self._plane_registration is None:
            model = self.registration_model
            self._plane_registration = ContourRegistration(
                self.listed_desired if model is None else model
            )
        normal, distance = self.desired_plane
        cdMc = self._plane_registration.pose(
            measurement.law_input, np.array([*normal, distance], dtype=np.float64)
        )
        return inverse_depth_plane(invert_pose(np.asarray(cdMc)) @ self.cdMo)

    def feature_error(self, measurement: Measurement) -> float:
        """The feature RMS that decides the stops: the RMS distance of the measured points
        to the desired ones, the smallest over the target's symmetry twins (a symmetric
        target's goal image is reached from any twin pose; :attr:`twin` records which).

        At twin k the image of target point n is where the desired view has point n + k:
        the projected points are compared with ``roll(desired, -k)``; an extracted
        contour (``features = "image"``) is listed again from the image of target point
        -k, which images like desired point 0."""
        best, self.twin = math.inf, 0
        for k, _ in self.twins:
            if k == 0:
                points = measurement.points
                desired = self.desired
            elif measurement.outline is not None:
                from ..imaging.extract import anchor_contour

                anchor = measurement.true_points[(-k) % self.n_points]
                points = anchor_contour(measurement.outline, anchor, self.n_points)
                desired = self.desired
            else:
                points = measurement.points
                desired = np.roll(self.desired, -k, axis=0)
            error = rms_error(points, desired)
            if error < best or not math.isfinite(best):
                best, self.twin = error, k
        return best

    def twin_goal(self, k: int) -> Array:
        """The desired target pose of symmetry twin ``k`` (``cdMo`` for k = 0)."""
        return about_target_normal(self.cdMo, dict(self.twins)[k])

    @property
    def desired_plane(self) -> tuple[Array, float]:
        """The target plane in the desired camera frame: unit normal ``n`` and distance
        ``d`` (metres) with ``n . P = d`` for its points (``d > 0``)."""
        return plane_in_camera(self.cdMo)

    @property
    def listed_desired(self) -> Array:
        """The desired contour as listed for the law: ``roll(desired, -sample_offset)``.

        Every law that finds the correspondence itself gets this listing
        (``correspondence-free``, ``moments``, ``pbvs`` from the contour, and
        ``straight-line`` / ``path-following`` with ``correspondence = "estimated"``);
        ``ibvs``, ``fourier-ibvs`` and ``correspondence = "true"`` get :attr:`desired`
        (the true correspondence).
        """
        return np.roll(self._law_desired, -self.offset, axis=0)

    # -- one sample ---------------------------------------------------------------------------

    def measure_pose(self, cMo: Array, noise: bool = False) -> Measurement:
        """Project the target at ``cMo``; with ``noise`` add the seeded pixel noise.

        ``visible`` is False (with ``reason``) if a depth is not positive or a true
        pixel lies outside ``[0, width) x [0, height)``.

        ``features = "image"``: ``points`` is the contour extracted from the rendered
        camera image (with ``noise``, the seeded image noise), resampled to N points by
        arc length from wherever the extractor starts it (no correspondence), and
        ``depths`` are the depths of the target plane along their rays (given to a
        law only at the desired pose); ``true_points`` and
        ``pixels`` stay the projected target points, which decide ``visible``.  A
        failed extraction (no single whole contour) makes ``visible`` False, and
        ``points`` are then the projected points.  See ``docs/images.md``.
        """
        camera = self.scenario.camera
        points, depths = project_points(cMo, self.object_points)
        points = np.asarray(points, dtype=np.float64)
        depths = np.asarray(depths, dtype=np.float64)
        pixels = to_pixels(points, self._intrinsics)
        visible, reason = True, ""
        if not (np.all(np.isfinite(depths)) and np.all(np.isfinite(points))):
            visible, reason = False, "non-finite projection"
        elif np.any(depths <= 0.0):
            visible = False
            reason = f"{int(np.sum(depths <= 0.0))} point(s) behind the camera"
        elif self._front_side is not None and plane_side(cMo) != self._front_side:
            visible = False
            reason = (
                "the camera crossed the target plane (it would see the target edge-on, "
                "then from behind)"
            )
        else:
            outside = (
                (pixels[:, 0] < 0.0)
                | (pixels[:, 0] >= camera.width)
                | (pixels[:, 1] < 0.0)
                | (pixels[:, 1] >= camera.height)
            )
            if np.any(outside):
                visible = False
                reason = f"{int(np.sum(outside))} point(s) outside the image"
        measured = points
        measured_depths = depths
        observed: Optional[Array] = None
        outline: Optional[Array] = None
        if self.sensor is not None:
            if visible:
                from .._fsvs import ImageError
                from ..geometry import plane_depths
                from ..imaging.extract import anchor_contour
                from ..imaging.sensor import SCENARIO_KEYS

                rng = self.rng if noise else None
                try:
                    outline = self.sensor.measure(cMo, self.contour, rng)
                except ImageError as err:
                    key = SCENARIO_KEYS.get(err.parameter or "")
                    if key is not None:  # an option (or image size) the core refused
                        raise ScenarioError(self.scenario.source, key, str(err)) from None
                    visible, reason = False, f"contour extraction failed: {err}"
                else:
                    # the metrics' listing (the image of target point 0) ...
                    measured = anchor_contour(outline, points[0], self.n_points)
                    measured_depths = plane_depths(cMo, measured)
                    # ... and the law's: where the extractor starts
                    observed = self.sensor.resampled(
                        outline, 0 if self._registers else self.n_points
                    )
        elif noise and self.scenario.pixel_sigma > 0.0:
            sigma = self.scenario.pixel_sigma / self._focal
            measured = points + self.rng.normal(0.0, 1.0, size=points.shape) * sigma
        return Measurement(
            cMo=np.array(cMo, dtype=np.float64),
            true_points=points,
            depths=measured_depths,
            points=measured,
            pixels=pixels,
            visible=visible,
            reason=reason,
            observed=observed,
            outline=outline,
        )

    def measure(self) -> Measurement:
        """Observe the target from the current pose (consumes the noise generator)."""
        return self.measure_pose(self.cMo, noise=True)

    @property
    def cdMc(self) -> Array:
        """The current camera pose in the desired camera frame, ``cdMo @ inv(cMo)``."""
        return self.cdMo @ invert_pose(self.cMo)

    def control(self, measurement: Measurement) -> tuple[Array, int]:
        """The law's raw velocity screw for a measurement and the call's wall time (ns)."""
        call = LAWS[self.scenario.method].velocity
        law = self.law
        try:
            start = time.perf_counter_ns()
            velocity = call(law, measurement, self)
            elapsed = time.perf_counter_ns() - start
        except (NotImplementedError, AttributeError) as err:
            raise method_error(self.scenario, err) from None
        return np.array(velocity, dtype=np.float64).reshape(6), elapsed

    def apply(self, velocity: npt.ArrayLike) -> Array:
        """Move the platform by the (already saturated) screw for ``dt``; the new ``cMo``."""
        twist = np.asarray(velocity, dtype=np.float64)
        self.cMo = self.platform.move(self.cMo, twist, self.scenario.dt)
        self.k += 1
        return self.cMo

    def law_shift(self) -> Optional[int]:
        """The correspondence-free law's current shift estimate (None for other methods)."""
        if self.scenario.method != "correspondence-free":
            return None
        return int(getattr(self.law, "shift"))  # noqa: B009 - the law is typed by Protocol

    def step(self) -> StepRecord:
        """Measure, evaluate the law, saturate and integrate once (no stop checks)."""
        cMo = self.cMo.copy()
        measurement = self.measure()
        error = self.feature_error(measurement)
        raw, elapsed = self.control(measurement)
        velocity = saturate(raw, self.scenario.max_velocity)
        next_cMo = self.apply(velocity)
        return StepRecord(
            k=self.k - 1,
            cMo=cMo,
            measurement=measurement,
            error_rms=error,
            raw_velocity=raw,
            velocity=velocity,
            next_cMo=next_cMo.copy(),
            elapsed_ns=elapsed,
            shift=self.law_shift(),
        )

    # -- full run -----------------------------------------------------------------------------

    def _all_waypoints_reached(self) -> bool:
        if self.scenario.method != "path-following" or self.waypoint_matrices is None:
            return True
        return self._waypoints_reached() >= len(self.waypoint_matrices)

    def _waypoints_reached(self) -> int:
        assert self.waypoint_matrices is not None
        reached = int(getattr(self.law, "reached"))  # noqa: B009
        return min(reached, len(self.waypoint_matrices))

    def run(self, progress: bool = False) -> SimulationResult:
        """Run from the current state until a stop; see :class:`Simulator` for the stops."""
        s = self.scenario
        poses: list[Array] = []
        velocities: list[Array] = []
        errors: list[float] = []
        points: list[Array] = []
        shifts: list[int] = []
        cosines: list[float] = []
        waypoint_index: list[int] = []
        path_samples: list[tuple[Array, Array, bool]] = []
        timings: list[int] = []
        status: Optional[Status] = None
        reason = ""
        initial_error = math.nan
        growth = 0
        last_shift = -1
        last_gain: Optional[float] = None
        bar = progress_bar(s.max_iterations, s.name) if progress else None
        self.platform.begin()

        while True:
            measurement = self.measure()
            poses.append(self.cMo.copy())
            points.append(measurement.points)
            error = self.feature_error(measurement)
            errors.append(error)
            velocity = np.zeros(6)
            finite = bool(np.all(np.isfinite(self.cMo))) and math.isfinite(error)
            evaluate_only = False
            if not finite:
                status, reason = Status.DIVERGED, "non-finite pose or image points"
            elif not measurement.visible:
                status, reason = Status.TARGET_LOST, measurement.reason
            else:
                if len(errors) == 1:
                    initial_error = error
                elif error > errors[-2]:
                    growth += 1
                else:
                    growth = 0
                if error < s.tolerance and self._all_waypoints_reached():
                    status, reason = Status.CONVERGED, f"feature RMS {error:.3g} < {s.tolerance:g}"
                    evaluate_only = True
                elif error > DIVERGENCE_FACTOR * initial_error and initial_error > 0.0:
                    status = Status.DIVERGED
                    reason = f"feature RMS grew above {DIVERGENCE_FACTOR:g} x its initial value"
                elif growth >= DIVERGENCE_GROWTH_STEPS and error > initial_error:
                    status = Status.DIVERGED
                    reason = f"feature RMS grew for {growth} consecutive steps"
                elif self.k >= s.max_iterations:
                    status, reason = Status.MAX_ITERATIONS, f"{s.max_iterations} iterations"
                    evaluate_only = True

            if not status or evaluate_only:
                try:
                    raw, elapsed = self.control(measurement)
                except ValueError as err:
                    if isinstance(err, ScenarioError):
                        raise
                    raw, elapsed = np.full(6, np.nan), 0
                    if not status:
                        status, reason = Status.DIVERGED, f"the core failed: {err}"
                    evaluate_only = True
                else:
                    timings.append(elapsed)
                velocity = saturate(raw, s.max_velocity)
                if not status and not np.all(np.isfinite(velocity)):
                    status, reason = Status.DIVERGED, "non-finite velocity"
                if not status:  # this velocity is applied
                    last_gain = self._applied_gain()
                shift = self.law_shift()
                if shift is not None and np.all(np.isfinite(raw)):
                    last_shift = shift
                if s.method == "path-following":
                    cosines.append(float(getattr(self.law, "cosine")))  # noqa: B009
                    waypoint_index.append(int(getattr(self.law, "waypoint_index")))  # noqa: B009
                    evaluated = bool(np.all(np.isfinite(raw)))
                    path_samples.append(path_sample(self.law, evaluated, self.n_points))
            elif s.method == "path-following":
                cosines.append(math.nan)
                waypoint_index.append(waypoint_index[-1] if waypoint_index else 0)
                path_samples.append(path_sample(self.law, False, self.n_points))
            velocities.append(velocity)
            shifts.append(last_shift)
            if status is not None:
                break
            try:
                self.apply(velocity)
            except PlatformStop as stop:  # e.g. a joint position limit (docs/robot.md)
                status, reason = stop.status, stop.reason
                break
            except ValueError as err:
                # e.g. a finite but huge angular velocity that the SE(3) exponential
                # rejects: report it, never raise mid-run.
                status, reason = (
                    Status.DIVERGED,
                    f"the camera motion could not be integrated: {err}",
                )
                break
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        self._last_gain = last_gain
        assert status is not None
        return self._result(
            status,
            reason,
            poses,
            velocities,
            errors,
            points,
            shifts,
            cosines,
            waypoint_index,
            timings,
            path_samples=path_samples,
        )

    def _result(
        self,
        status: Status,
        reason: str,
        poses: list[Array],
        velocities: list[Array],
        errors: list[float],
        points: list[Array],
        shifts: list[int],
        cosines: list[float],
        waypoint_index: list[int],
        timings: list[int],
        path_samples: Optional[list[tuple[Array, Array, bool]]] = None,
    ) -> SimulationResult:
        s = self.scenario
        pose_array = np.stack(poses)
        # a symmetric target: the pose metrics against the twin goal whose image the run
        # reached (the one with the smallest final feature RMS)
        twin = self.twin if len(self.twins) > 1 else 0
        goal_pose = self.twin_goal(twin) if twin else self.cdMo
        path = camera_path(poses, goal_pose)
        centres = path.centres
        shift_block = None
        shift_array = None
        if s.method == "correspondence-free":
            shift_array = np.asarray(shifts, dtype=np.int64)
            shift_block = shift_summary(shift_array, self.offset)
        waypoint_block = None
        waypoint_positions = None
        if s.method == "path-following" and self.waypoint_matrices is not None:
            waypoint_positions = self.waypoint_matrices[:, :3, 3].copy()
            waypoint_block = {
                "reached": self._waypoints_reached(),
                "total": len(self.waypoint_matrices),
                "max_path_deviation_m": path.max_polyline_deviation(waypoint_positions),
            }
        median_us = float(np.median(timings)) / 1e3 if timings else math.nan
        return SimulationResult(
            name=s.name,
            method=s.method,
            status=status,
            iterations=len(poses) - 1,
            final_feature_rms=float(errors[-1]),
            final_translation_error_m=path.translation_error_m,
            final_rotation_error_deg=path.rotation_error_deg,
            path_length_m=path.length_m,
            max_line_deviation_m=path.max_line_deviation_m,
            median_iteration_us=median_us,
            time=np.arange(len(poses), dtype=np.float64) * s.dt,
            poses=pose_array,
            camera_positions=centres,
            velocities=np.stack(velocities),
            errors=np.asarray(errors, dtype=np.float64),
            points=np.stack(points),
            desired_points=self.desired.copy(),
            cdMo=self.cdMo.copy(),
            stop_reason=reason,
            shift=shift_block,
            shifts=shift_array,
            waypoints=waypoint_block,
            waypoint_positions=waypoint_positions,
            waypoint_index=(
                np.asarray(waypoint_index, dtype=np.int64) if s.method == "path-following" else None
            ),
            cosines=np.asarray(cosines, dtype=np.float64) if s.method == "path-following" else None,
            **(path_arrays(path_samples, self.desired) if s.method == "path-following" else {}),
            pose_source=s.pose_source if s.method == "pbvs" else None,
            correspondence=s.correspondence if s.method in CORRESPONDENCE_METHODS else None,
            goal_twin=(
                {"shift": int(twin), "rotation_deg": math.degrees(dict(self.twins)[twin])}
                if twin
                else None
            ),
            gain=gain_record(s, self._last_gain),
            scenario=s,
            **self.platform.result_fields(),
        )

    def _applied_gain(self) -> Optional[float]:
        """The gain the law applied at its last call (``applied_gain``), None if it has none."""
        value = getattr(self.law, "applied_gain", None)
        return None if value is None else float(value)


def simulate(scenario: Scenario, progress: bool = False) -> SimulationResult:
    """Run a scenario from its start pose to a stop and return the result.

    Raises :class:`ScenarioError` only for invalid input (a goal that is not in
    view, a method the core cannot run, ...); every stop of the run itself
    (``converged``, ``max_iterations``, ``target_lost``, ``diverged``) is reported
    in ``result.status``.  ``progress`` shows a tqdm bar if tqdm is installed.
    """
    return Simulator(scenario).run(progress=progress)
