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
4. evaluate the law (timed), saturate, and integrate
   ``cMo_{k+1} = inv(se3_exp(v*dt)) @ cMo_k``.

At a ``converged`` or ``max_iterations`` stop the law is evaluated once more at
the final sample (so the last shift estimate is the one at the final pose), but
that velocity is not applied.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Protocol, Union

import numpy as np
import numpy.typing as npt

from ._fsvs import (
    IBVS,
    PBVS,
    AdaptiveGain,
    ContourRegistration,
    CorrespondenceFreeIBVS,
    FourierIBVS,
    MomentsServo,
    PathFollowingServo,
    StraightLineServo,
    pose_to_matrix,
    project_points,
    se3_exp,
    so3_log,
)
from .scenario import (
    CORRESPONDENCE_METHODS,
    DOF_NAMES,
    REGISTERING_METHODS,
    Scenario,
    ScenarioError,
)
from .targets import TargetError, make_target, object_points

__all__ = [
    "DIVERGENCE_FACTOR",
    "DIVERGENCE_GROWTH_STEPS",
    "Measurement",
    "SimulationResult",
    "Simulator",
    "StepRecord",
    "integrate",
    "invert_pose",
    "rms_error",
    "saturate",
    "segment_distance",
    "simulate",
]

Array = npt.NDArray[np.float64]

#: ``diverged`` when the feature error exceeds this factor times its initial value.
DIVERGENCE_FACTOR = 1e3
#: ``diverged`` when the error grew at every one of this many consecutive samples
#: and is above its initial value.
DIVERGENCE_GROWTH_STEPS = 200

STATUSES = ("converged", "max_iterations", "target_lost", "diverged")


class _Law(Protocol):
    def velocity(self, current: Any, *args: Any, **kwargs: Any) -> Array: ...


# --------------------------------------------------------------------------------------------
# Small geometric helpers
# --------------------------------------------------------------------------------------------


def invert_pose(matrix: npt.ArrayLike) -> Array:
    """Inverse of a rigid 4x4 transform, ``[R^T, -R^T t]`` (exact for rotations)."""
    m = np.asarray(matrix, dtype=np.float64)
    inverse = np.eye(4)
    inverse[:3, :3] = m[:3, :3].T
    inverse[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inverse


def integrate(cMo: npt.ArrayLike, velocity: npt.ArrayLike, dt: float) -> Array:
    """One free-flying step: ``inv(se3_exp(v*dt)) @ cMo``.

    ``velocity`` is the camera screw in the camera frame (m/s, rad/s), held for
    ``dt`` seconds; the camera moves by ``se3_exp(v*dt)`` in its own frame, so the
    target seen from the new camera frame is the inverse of that motion times ``cMo``.
    """
    motion = se3_exp(np.asarray(velocity, dtype=np.float64) * float(dt))
    return invert_pose(motion) @ np.asarray(cMo, dtype=np.float64)


def saturate(velocity: npt.ArrayLike, max_velocity: Optional[tuple[float, float]]) -> Array:
    """Scale the whole screw so that ``max(|v|/vmax_lin, |w|/vmax_ang) <= 1``.

    ``max_velocity`` is ``(linear m/s, angular rad/s)``; ``None`` disables it.  The
    direction of the screw is kept.
    """
    v = np.array(velocity, dtype=np.float64)
    if max_velocity is None:
        return v
    ratio = max(
        float(np.linalg.norm(v[:3])) / max_velocity[0],
        float(np.linalg.norm(v[3:])) / max_velocity[1],
    )
    if ratio > 1.0:
        v = v / ratio
    return v


def plane_in_camera(cMo: npt.ArrayLike) -> tuple[Array, float]:
    """The target plane ``z = 0`` of ``cMo`` in the camera frame: unit normal ``n`` and
    distance ``d > 0`` (metres) with ``n . P = d``; ``1/Z = (n / d) . (x, y, 1)``."""
    m = np.asarray(cMo, dtype=np.float64)
    normal = m[:3, 2].copy()
    distance = float(normal @ m[:3, 3])
    if distance < 0.0:
        normal, distance = -normal, -distance
    return normal, distance


def inverse_depth_plane(cMo: npt.ArrayLike) -> tuple[float, float, float]:
    """``(A, B, C)`` (1/m) with ``1/Z = A x + B y + C`` for the target plane of ``cMo``
    (the plane argument of :class:`fsvs.MomentsServo`)."""
    normal, distance = plane_in_camera(cMo)
    a, b, c = normal / distance
    return float(a), float(b), float(c)


def rms_error(current: npt.ArrayLike, desired: npt.ArrayLike) -> float:
    """``sqrt(mean over points of the squared 2D distance)`` between two (N, 2) arrays."""
    diff = np.asarray(current, dtype=np.float64) - np.asarray(desired, dtype=np.float64)
    return float(np.sqrt(np.mean(np.sum(diff * diff, axis=1))))


def segment_distance(points: npt.ArrayLike, start: npt.ArrayLike, end: npt.ArrayLike) -> Array:
    """Distance of each row of ``points`` (K, 3) to the segment ``start -> end`` (metres)."""
    p = np.asarray(points, dtype=np.float64)
    a = np.asarray(start, dtype=np.float64)
    b = np.asarray(end, dtype=np.float64)
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return np.asarray(np.linalg.norm(p - a, axis=1), dtype=np.float64)
    t = np.clip((p - a) @ ab / length2, 0.0, 1.0)
    return np.asarray(np.linalg.norm(p - (a + t[:, None] * ab), axis=1), dtype=np.float64)


def _polyline_distance(points: Array, vertices: Array) -> Array:
    distances = [
        segment_distance(points, vertices[i], vertices[i + 1]) for i in range(len(vertices) - 1)
    ]
    return np.asarray(np.min(np.vstack(distances), axis=0), dtype=np.float64)


def _rotation_angle_deg(matrix: Array) -> float:
    return math.degrees(float(np.linalg.norm(so3_log(matrix[:3, :3]))))


# --------------------------------------------------------------------------------------------
# Records and results
# --------------------------------------------------------------------------------------------


@dataclass
class Measurement:
    """One observation at ``cMo``: true and measured (noisy) normalized points, depths (m)."""

    cMo: Array
    true_points: Array
    depths: Array
    points: Array
    pixels: Array
    visible: bool
    reason: str = ""
    #: features = "image": what the law receives, the extracted contour resampled by arc
    #: length from wherever the extractor starts it (no correspondence); None for
    #: features = "points", where the law receives ``points``.
    observed: Optional[Array] = None
    #: features = "image": the extracted outline itself (normalized), for the metrics.
    outline: Optional[Array] = None

    @property
    def law_input(self) -> Array:
        """The contour given to the law: ``observed`` from an image, else ``points``."""
        return self.points if self.observed is None else self.observed


@dataclass
class StepRecord:
    """One control step: the measurement, the law's velocity (raw and applied), timing."""

    k: int
    cMo: Array
    measurement: Measurement
    error_rms: float
    raw_velocity: Array
    velocity: Array
    next_cMo: Array
    elapsed_ns: int
    shift: Optional[int] = None


#: Most rotational symmetry orders looked for in a target (the n-fold flowers and stars).
MAX_SYMMETRY_ORDER = 64


def symmetry_twins(contour: npt.ArrayLike, tolerance: float = 1e-9) -> list[tuple[int, float]]:
    """The rotational symmetries of a planar target polygon that map its points onto its
    points: ``(k, theta)`` with ``R(theta) @ c[n] = c[(n + k) % N]`` about the centroid
    for every n (``theta`` in radians), ``(0, 0.0)`` first.  An n-fold flower sampled with
    its symmetry (N a multiple of n) has n; an asymmetric blob only the identity.
    ``tolerance`` is relative to the polygon's radius.
    """
    c = np.asarray(contour, dtype=np.float64)[:, :2]
    n = len(c)
    centred = c - c.mean(axis=0)
    radius = float(np.max(np.linalg.norm(centred, axis=1)))
    z = centred[:, 0] + 1j * centred[:, 1]
    best: list[tuple[int, float]] = [(0, 0.0)]
    for order in range(min(n, MAX_SYMMETRY_ORDER), 1, -1):
        if n % order:
            continue
        k = n // order
        rolled = np.roll(z, -k)
        rotation = np.vdot(z, rolled)  # sum conj(z) * rolled: the best rotation's phase
        if abs(rotation) == 0.0:
            continue
        unit = rotation / abs(rotation)
        if np.max(np.abs(rolled - unit * z)) <= tolerance * radius:
            theta = float(np.angle(unit))
            best = [(j * k, j * theta) for j in range(order)]
            break
    return best


def _finite_or_none(value: Optional[float]) -> Optional[float]:
    if value is None or not math.isfinite(value):
        return None
    return float(value)


@dataclass
class SimulationResult:
    """The outcome of :func:`simulate`: the documented metrics plus the trajectory arrays.

    Arrays have one row per sample ``k = 0..T-1`` (``T = iterations + 1``):
    ``time`` (s), ``poses`` (``cMo``, T x 4 x 4), ``camera_positions`` (camera
    centre in the desired camera frame, T x 3, metres), ``velocities`` (the law's
    screw at each sample, T x 6, m/s and rad/s; applied for ``k < T-1``, zeros
    where the law was not evaluated), ``errors`` (feature RMS, normalized),
    ``points`` (measured normalized image points in true target order, T x N x 2),
    ``shifts`` (correspondence-free: the law's shift estimate, -1 before the first).
    ``desired_points`` are the goal image points in true target order and ``cdMo``
    the target pose in the desired camera frame.  Path following adds
    ``waypoint_index``, ``cosines``, ``weights`` (T x 2N), ``weight_frequencies``
    (2N), ``desired_velocities`` (T x 6) and ``bound_active`` (T,).
    """

    name: str
    method: str
    status: str
    iterations: int
    final_feature_rms: float
    final_translation_error_m: float
    final_rotation_error_deg: float
    path_length_m: float
    max_line_deviation_m: float
    median_iteration_us: float
    time: Array
    poses: Array
    camera_positions: Array
    velocities: Array
    errors: Array
    points: Array
    desired_points: Array
    cdMo: Array
    stop_reason: str = ""
    shift: Optional[dict[str, int]] = None
    shifts: Optional[npt.NDArray[np.int64]] = None
    waypoints: Optional[dict[str, Union[int, float]]] = None
    waypoint_positions: Optional[Array] = None
    waypoint_index: Optional[npt.NDArray[np.int64]] = None
    cosines: Optional[Array] = None
    #: path following: the law's 2N weights at each sample (T x 2N, NaN where not evaluated),
    #: in the core's layout (Re, Im of each frequency of ``weight_frequencies``).
    weights: Optional[Array] = None
    #: path following: the signed frequency of each weight column (2N,).
    weight_frequencies: Optional[npt.NDArray[np.int64]] = None
    #: path following: the desired twist toward the current waypoint (T x 6, NaN where not
    #: evaluated).
    desired_velocities: Optional[Array] = None
    #: path following: whether a weight bound was active at each sample (T,).
    bound_active: Optional[npt.NDArray[np.bool_]] = None
    #: pbvs: where the pose came from ("contour", "simulator" or "homography").
    pose_source: Optional[str] = None
    #: straight-line and path-following: "estimated" (the contour registration) or "true".
    correspondence: Optional[str] = None
    #: a symmetric target reached at a symmetry twin of the desired pose: its shift k and
    #: rotation about the target normal (the pose metrics are against that twin goal).
    goal_twin: Optional[dict[str, Union[int, float]]] = None
    #: the gain as applied: the constant gain (1/s), or for an adaptive gain its
    #: ``at_zero``, ``at_infinity``, ``slope_at_zero`` and ``last_applied`` (the law's
    #: ``applied_gain`` at the last applied step, None before one).
    gain: Optional[Union[float, dict[str, Optional[float]]]] = None
    scenario: Optional[Scenario] = field(default=None, repr=False)

    @property
    def converged(self) -> bool:
        """True when the run stopped with status ``converged``."""
        return self.status == "converged"

    def to_dict(self) -> dict[str, Any]:
        """The result JSON of docs/scenarios.md (non-finite numbers become ``None``)."""
        data: dict[str, Any] = {
            "name": self.name,
            "method": self.method,
            "status": self.status,
            "iterations": int(self.iterations),
            "final_feature_rms": _finite_or_none(self.final_feature_rms),
            "final_translation_error_m": _finite_or_none(self.final_translation_error_m),
            "final_rotation_error_deg": _finite_or_none(self.final_rotation_error_deg),
            "path_length_m": _finite_or_none(self.path_length_m),
            "max_line_deviation_m": _finite_or_none(self.max_line_deviation_m),
        }
        if self.shift is not None:
            data["shift"] = dict(self.shift)
        if self.waypoints is not None:
            data["waypoints"] = {
                "reached": int(self.waypoints["reached"]),
                "total": int(self.waypoints["total"]),
                "max_path_deviation_m": _finite_or_none(
                    float(self.waypoints["max_path_deviation_m"])
                ),
            }
        if self.pose_source is not None:
            data["pose_source"] = self.pose_source
        if self.correspondence is not None:
            data["correspondence"] = self.correspondence
        if self.goal_twin is not None:
            data["goal_twin"] = dict(self.goal_twin)
        if isinstance(self.gain, dict):
            data["gain"] = {k: _finite_or_none(v) for k, v in self.gain.items()}
        elif self.gain is not None:
            data["gain"] = _finite_or_none(self.gain)
        data["median_iteration_us"] = _finite_or_none(self.median_iteration_us)
        return data

    def arrays(self) -> dict[str, npt.NDArray[Any]]:
        """The arrays written to ``trajectory.npz`` (see ``docs/scenarios.md``)."""
        out: dict[str, npt.NDArray[Any]] = {
            "time": self.time,
            "poses": self.poses,
            "camera_positions": self.camera_positions,
            "velocities": self.velocities,
            "errors": self.errors,
            "points": self.points,
            "desired_points": self.desired_points,
            "cdMo": self.cdMo,
        }
        if self.shifts is not None:
            out["shifts"] = self.shifts
        if self.waypoint_positions is not None:
            out["waypoint_positions"] = self.waypoint_positions
        if self.waypoint_index is not None:
            out["waypoint_index"] = self.waypoint_index
        if self.cosines is not None:
            out["cosines"] = self.cosines
        for key in ("weights", "weight_frequencies", "desired_velocities", "bound_active"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value
        return out

    def save(self, out_dir: Union[str, Path]) -> tuple[Path, Path]:
        """Write ``result.json`` and ``trajectory.npz`` into ``out_dir`` (created).

        Both files are written to a temporary file in ``out_dir`` first and moved
        into place with :func:`os.replace`, so a reader never sees a partial file.
        """
        directory = Path(out_dir)
        directory.mkdir(parents=True, exist_ok=True)
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        json_path = directory / "result.json"
        npz_path = directory / "trajectory.npz"
        arrays = self.arrays()
        # The trajectory first: if it cannot be written, the old result.json is not
        # replaced by one that describes a trajectory that is not there.
        _atomic_write(npz_path, lambda f: np.savez_compressed(f, **arrays))  # type: ignore[arg-type]
        _atomic_write(json_path, lambda f: f.write(text.encode("utf-8")))
        return json_path, npz_path


def _atomic_write(path: Path, write: Callable[[Any], Any]) -> None:
    # A fresh temporary file created like a plain open() would create it (mode 0666
    # less the umask, as the figures beside it; mkstemp would make it 0600), then
    # moved into place. O_EXCL with a random name: no other writer's file is reused.
    while True:
        tmp = str(path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            continue
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# --------------------------------------------------------------------------------------------
# The simulator
# --------------------------------------------------------------------------------------------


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
    a ``ValueError`` from the core during a step, stops ``diverged``.
    """

    def __init__(self, scenario: Scenario) -> None:
        #: features = "image": the renderer and contour extractor (fsvs.imaging.ImageSensor),
        #: used by measure_pose; None for features = "points".
        self._imaging: Any = None
        if scenario.features == "image":
            from .imaging import ImageSensor

            try:
                self._imaging = ImageSensor(scenario)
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
        self._centre = np.array([camera.cx, camera.cy])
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
        desired = self.measure_pose(self.cdMo)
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
        self._law_desired_depths = desired.depths
        #: features = "image", laws that register: the desired outline resampled to
        #: :data:`IMAGE_REGISTRATION_FACTOR` x N points, the registration's model.
        self.registration_model: Optional[Array] = None
        if self._imaging is not None:
            from .imaging import plane_depths

            if self._registers:
                self.registration_model = self._imaging.resampled(desired.outline, 0)
                self._law_desired = self._imaging.resampled(desired.outline, self.n_points)
            self._law_desired_depths = plane_depths(self.cdMo, self._law_desired)
        self._front_side = self._side(self.cdMo)
        if scenario.start_cMo is not None:
            self.start_cMo = pose_to_matrix(np.array(scenario.start_cMo))
        else:
            assert scenario.start_cdMc is not None
            cdMc = pose_to_matrix(np.array(scenario.start_cdMc))
            self.start_cMo = invert_pose(cdMc) @ self.cdMo
        self.offset = scenario.true_shift
        self.waypoint_matrices: Optional[Array] = None
        if scenario.path is not None:
            self.waypoint_matrices = np.stack(
                [pose_to_matrix(np.array(w)) for w in scenario.path.waypoints]
            )
        self.law = self._build_law()
        self.rng = np.random.default_rng(scenario.seed)
        self.cMo = self.start_cMo.copy()
        self.k = 0
        self._law_checked = False
        #: the law's applied_gain at the last applied step of run() (adaptive gains)
        self._last_gain: Optional[float] = None

    # -- construction -----------------------------------------------------------------------

    def _method_error(self, err: BaseException) -> ScenarioError:
        return ScenarioError(
            self.scenario.source,
            "method",
            f"method '{self.scenario.method}' is not usable with this build of the core "
            f"({type(err).__name__}: {err})",
        )

    def _build_law(self) -> _Law:
        s = self.scenario
        dof = list(s.dof)
        depth: Union[float, Array] = (
            float(s.depth) if isinstance(s.depth, float) else self.desired_depths
        )
        law_depth: Union[float, Array] = (
            float(s.depth) if isinstance(s.depth, float) else self._law_desired_depths
        )
        try:
            if s.method in ("straight-line", "path-following") and s.interaction != "desired":
                raise ScenarioError(
                    s.source,
                    "interaction",
                    f"method '{s.method}' builds its own interaction matrix; "
                    "expected interaction = 'desired' (the default)",
                )
            adaptive = AdaptiveGain(*s.adaptive_gain) if s.adaptive_gain is not None else None
            gain = s.adaptive_gain[1] if s.adaptive_gain is not None else s.gain
            if s.method == "ibvs":
                return IBVS(
                    self.desired,
                    depth,
                    gain=gain,
                    interaction=s.interaction,
                    dof=dof,
                    adaptive_gain=adaptive,
                )
            if s.method == "fourier-ibvs":
                return FourierIBVS(
                    self.desired,
                    depth,
                    gain=gain,
                    frequencies=s.frequencies,
                    interaction=s.interaction,
                    dof=dof,
                    adaptive_gain=adaptive,
                )
            # The desired depths in the order of the listed desired contour.
            shifted_depth = (
                law_depth if isinstance(law_depth, float) else np.roll(law_depth, -self.offset)
            )
            model = self.registration_model
            estimated = s.correspondence == "estimated"
            if s.method == "correspondence-free":
                if self._imaging is not None:  # features = "image": see docs/images.md
                    if adaptive is not None:
                        raise ScenarioError(
                            s.source,
                            "adaptive_gain",
                            "not supported with features = 'image' (the normal-error law "
                            "takes a constant gain)",
                        )
                    law: _Law = self._imaging.correspondence_free_law(
                        self.listed_desired, shifted_depth, dof
                    )
                    return law
                return CorrespondenceFreeIBVS(
                    self.listed_desired,
                    shifted_depth,
                    gain=gain,
                    shift_method=s.shift_method,
                    interaction=s.interaction,
                    dof=dof,
                    adaptive_gain=adaptive,
                )
            if s.method == "pbvs":
                normal, distance = self.desired_plane
                if s.pose_source == "contour":
                    return PBVS(
                        gain=gain,
                        dof=dof,
                        plane=(normal, distance),
                        desired=self.listed_desired if model is None else model,
                    )
                return PBVS(gain=gain, dof=dof, plane=(normal, distance))
            if s.method == "moments":
                if s.depth != "desired":
                    raise ScenarioError(
                        s.source,
                        "depth",
                        "method 'moments' takes the goal depth from the desired pose and the "
                        "current plane from the simulator; remove 'depth'",
                    )
                abc = inverse_depth_plane(self.cdMo)
                # The goal contour as listed for the correspondence-free method: moments
                # need no correspondence.
                return MomentsServo(
                    self.listed_desired,
                    1.0 / abc[2],
                    gain=gain,
                    interaction=s.interaction,
                    dof=dof,
                    desired_plane=abc,
                )
            if s.method == "straight-line":
                return StraightLineServo(
                    self.listed_desired if estimated else self.desired,
                    shifted_depth if estimated else depth,
                    gain=s.gain,
                    rotation_gain=s.rotation_gain,
                    dof=dof,
                    correspondence="registration" if estimated else "given",
                    model=model,
                )
            if s.method == "path-following":
                if tuple(s.dof) != DOF_NAMES:
                    raise ScenarioError(
                        s.source, "dof", "path-following drives all six DOF; remove 'dof'"
                    )
                assert s.path is not None and self.waypoint_matrices is not None
                return PathFollowingServo(
                    self.listed_desired if estimated else self.desired,
                    shifted_depth if estimated else depth,
                    self.waypoint_matrices,
                    gain=s.gain,
                    reach_tolerance_m=s.path.reach_tolerance_m,
                    reach_tolerance_deg=s.path.reach_tolerance_deg,
                    regularization=s.path.regularization,
                    weight_bounds=s.path.weight_bounds,
                    correspondence="registration" if estimated else "given",
                    model=model,
                )
        except (NotImplementedError, AttributeError) as err:
            raise self._method_error(err) from None
        except ScenarioError:
            raise
        except ValueError as err:
            raise ScenarioError(
                s.source, "method", f"the core rejected the parameters of '{s.method}': {err}"
            ) from None
        raise ScenarioError(s.source, "method", f"unknown method '{s.method}'")

    def _current_plane(self, measurement: Measurement) -> tuple[float, float, float]:
        """The current target plane ``1/Z = a x + b y + c`` of the moment law: from the
        simulator's pose with ``features = "points"``; from an image, from the pose of the
        contour registration (``ContourRegistration.pose``) and the desired plane, since
        nothing but the image may reach the law."""
        if self._imaging is None:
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
                from .imaging import anchor_contour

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
        theta = dict(self.twins)[k]
        rz = np.eye(4)
        rz[:2, :2] = [[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]]
        return np.asarray(self.cdMo @ rz, dtype=np.float64)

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
        pixels = points * self._focal + self._centre
        visible, reason = True, ""
        if not (np.all(np.isfinite(depths)) and np.all(np.isfinite(points))):
            visible, reason = False, "non-finite projection"
        elif np.any(depths <= 0.0):
            visible = False
            reason = f"{int(np.sum(depths <= 0.0))} point(s) behind the camera"
        elif self._front_side is not None and self._side(cMo) != self._front_side:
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
        if self._imaging is not None:
            if visible:
                from .imaging import ImageError, anchor_contour, plane_depths

                rng = self.rng if noise else None
                try:
                    outline = self._imaging.measure(cMo, self.contour, rng)
                except ImageError as err:
                    visible, reason = False, f"contour extraction failed: {err}"
                else:
                    # the metrics' listing (the image of target point 0) ...
                    measured = anchor_contour(outline, points[0], self.n_points)
                    measured_depths = plane_depths(cMo, measured)
                    # ... and the law's: where the extractor starts
                    observed = self._imaging.resampled(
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

    @staticmethod
    def _side(cMo: Array) -> float:
        """Which side of the target plane z = 0 the camera centre is on: the sign of its
        z in the target frame, ``-(R[:, 2] . t)`` (0 in the plane)."""
        m = np.asarray(cMo, dtype=np.float64)
        return float(np.sign(-(m[:3, 2] @ m[:3, 3])))

    def measure(self) -> Measurement:
        """Observe the target from the current pose (consumes the noise generator)."""
        return self.measure_pose(self.cMo, noise=True)

    @property
    def cdMc(self) -> Array:
        """The current camera pose in the desired camera frame, ``cdMo @ inv(cMo)``."""
        return self.cdMo @ invert_pose(self.cMo)

    def control(self, measurement: Measurement) -> tuple[Array, int]:
        """The law's raw velocity screw for a measurement and the call's wall time (ns)."""
        s = self.scenario
        current = measurement.law_input
        law = self.law
        try:
            start = time.perf_counter_ns()
            if s.method == "path-following":
                if s.correspondence == "estimated":  # the pose from the contour
                    velocity = law.velocity(current)
                else:
                    velocity = law.velocity(current, self.cdMo @ invert_pose(measurement.cMo))
            elif s.method == "straight-line":
                velocity = law.velocity(current)
            elif s.method == "pbvs":
                pbvs: Any = law  # fsvs.PBVS
                if s.pose_source == "contour":
                    velocity = pbvs.velocity_from_contour(current)
                elif s.pose_source == "homography":
                    velocity = pbvs.velocity_from_points(current, self.desired)
                else:
                    velocity = law.velocity(self.cdMo @ invert_pose(measurement.cMo))
            elif s.method == "moments":
                if s.interaction == "desired":
                    velocity = law.velocity(current)
                else:
                    velocity = law.velocity(current, plane=self._current_plane(measurement))
            elif s.depth == "true":
                velocity = law.velocity(current, depth=measurement.depths)
            elif isinstance(s.depth, float):
                velocity = law.velocity(current, depth=s.depth)
            else:
                velocity = law.velocity(current)
            elapsed = time.perf_counter_ns() - start
        except (NotImplementedError, AttributeError) as err:
            raise self._method_error(err) from None
        return np.array(velocity, dtype=np.float64).reshape(6), elapsed

    def apply(self, velocity: npt.ArrayLike) -> Array:
        """Integrate the (already saturated) screw for ``dt``; returns the new ``cMo``."""
        self.cMo = integrate(self.cMo, velocity, self.scenario.dt)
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

    def _path_sample(self, evaluated: bool) -> tuple[Array, Array, bool]:
        """Path following: the law's weights (2N), desired twist (6) and bound flag of the
        last call; NaN and False when the law was not evaluated (or failed) at this sample."""
        if not evaluated:
            return np.full(2 * self.n_points, np.nan), np.full(6, np.nan), False
        law: Any = self.law
        return (
            np.array(law.weights, dtype=np.float64),
            np.array(law.desired_velocity, dtype=np.float64),
            bool(law.bound_active),
        )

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
        status = ""
        reason = ""
        initial_error = math.nan
        growth = 0
        last_shift = -1
        last_gain: Optional[float] = None
        bar = _progress_bar(s.max_iterations, s.name) if progress else None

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
                status, reason = "diverged", "non-finite pose or image points"
            elif not measurement.visible:
                status, reason = "target_lost", measurement.reason
            else:
                if len(errors) == 1:
                    initial_error = error
                elif error > errors[-2]:
                    growth += 1
                else:
                    growth = 0
                if error < s.tolerance and self._all_waypoints_reached():
                    status, reason = "converged", f"feature RMS {error:.3g} < {s.tolerance:g}"
                    evaluate_only = True
                elif error > DIVERGENCE_FACTOR * initial_error and initial_error > 0.0:
                    status = "diverged"
                    reason = f"feature RMS grew above {DIVERGENCE_FACTOR:g} x its initial value"
                elif growth >= DIVERGENCE_GROWTH_STEPS and error > initial_error:
                    status = "diverged"
                    reason = f"feature RMS grew for {growth} consecutive steps"
                elif self.k >= s.max_iterations:
                    status, reason = "max_iterations", f"{s.max_iterations} iterations"
                    evaluate_only = True

            if not status or evaluate_only:
                try:
                    raw, elapsed = self.control(measurement)
                except ValueError as err:
                    if isinstance(err, ScenarioError):
                        raise
                    raw, elapsed = np.full(6, np.nan), 0
                    if not status:
                        status, reason = "diverged", f"the core failed: {err}"
                    evaluate_only = True
                else:
                    timings.append(elapsed)
                velocity = saturate(raw, s.max_velocity)
                if not status and not np.all(np.isfinite(velocity)):
                    status, reason = "diverged", "non-finite velocity"
                if not status:  # this velocity is applied
                    last_gain = self._applied_gain()
                shift = self.law_shift()
                if shift is not None and np.all(np.isfinite(raw)):
                    last_shift = shift
                if s.method == "path-following":
                    cosines.append(float(getattr(self.law, "cosine")))  # noqa: B009
                    waypoint_index.append(int(getattr(self.law, "waypoint_index")))  # noqa: B009
                    path_samples.append(self._path_sample(bool(np.all(np.isfinite(raw)))))
            elif s.method == "path-following":
                cosines.append(math.nan)
                waypoint_index.append(waypoint_index[-1] if waypoint_index else 0)
                path_samples.append(self._path_sample(False))
            velocities.append(velocity)
            shifts.append(last_shift)
            if status:
                break
            try:
                self.apply(velocity)
            except ValueError as err:
                # e.g. a finite but huge angular velocity that the SE(3) exponential
                # rejects: report it, never raise mid-run.
                status, reason = "diverged", f"the camera motion could not be integrated: {err}"
                break
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        self._last_gain = last_gain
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
        status: str,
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
        inverses = np.stack([invert_pose(p) for p in poses])
        cdMc = np.einsum("ij,tjk->tik", goal_pose, inverses)
        centres = cdMc[:, :3, 3].copy()
        final = cdMc[-1]
        finite_final = bool(np.all(np.isfinite(final)))
        translation_error = float(np.linalg.norm(final[:3, 3])) if finite_final else math.nan
        rotation_error = _rotation_angle_deg(final) if finite_final else math.nan
        steps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
        path_length = float(np.sum(steps)) if len(steps) else 0.0
        goal = np.zeros(3)
        line_deviation = float(np.max(segment_distance(centres, centres[0], goal)))
        shift_block = None
        shift_array = None
        if s.method == "correspondence-free":
            shift_array = np.asarray(shifts, dtype=np.int64)
            known = shift_array[shift_array >= 0]
            shift_block = {
                "true": int(self.offset),
                "first": int(known[0]) if len(known) else -1,
                "final": int(known[-1]) if len(known) else -1,
            }
        waypoint_block = None
        waypoint_positions = None
        if s.method == "path-following" and self.waypoint_matrices is not None:
            waypoint_positions = self.waypoint_matrices[:, :3, 3].copy()
            polyline = np.vstack([centres[:1], waypoint_positions, goal[None, :]])
            waypoint_block = {
                "reached": self._waypoints_reached(),
                "total": len(self.waypoint_matrices),
                "max_path_deviation_m": float(np.max(_polyline_distance(centres, polyline))),
            }
        median_us = float(np.median(timings)) / 1e3 if timings else math.nan
        return SimulationResult(
            name=s.name,
            method=s.method,
            status=status,
            iterations=len(poses) - 1,
            final_feature_rms=float(errors[-1]),
            final_translation_error_m=translation_error,
            final_rotation_error_deg=rotation_error,
            path_length_m=path_length,
            max_line_deviation_m=line_deviation,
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
            **self._path_arrays(path_samples),
            pose_source=s.pose_source if s.method == "pbvs" else None,
            correspondence=s.correspondence if s.method in CORRESPONDENCE_METHODS else None,
            goal_twin=(
                {"shift": int(twin), "rotation_deg": math.degrees(dict(self.twins)[twin])}
                if twin
                else None
            ),
            gain=self._gain_record(),
            scenario=s,
        )

    def _applied_gain(self) -> Optional[float]:
        """The gain the law applied at its last call (``applied_gain``), None if it has none."""
        value = getattr(self.law, "applied_gain", None)
        return None if value is None else float(value)

    def _gain_record(self) -> Union[float, dict[str, Optional[float]]]:
        """The result's ``gain``: the constant gain, or the adaptive gain's parameters
        and the last applied value."""
        s = self.scenario
        if s.adaptive_gain is None:
            return float(s.gain)
        at_zero, at_infinity, slope_at_zero = s.adaptive_gain
        return {
            "at_zero": float(at_zero),
            "at_infinity": float(at_infinity),
            "slope_at_zero": float(slope_at_zero),
            "last_applied": self._last_gain,
        }

    def _path_arrays(
        self, samples: Optional[list[tuple[Array, Array, bool]]]
    ) -> dict[str, Optional[npt.NDArray[Any]]]:
        """The per-sample path-following records of :meth:`run` as result arrays."""
        if self.scenario.method != "path-following" or samples is None:
            return {}
        # The law orders its weights like Fourier IBVS with all N frequencies: 0, 1, -1, 2, ...
        frequencies = np.asarray(FourierIBVS(self.desired, 1.0).selected_frequencies)
        return {
            "weights": np.array([w for w, _, _ in samples], dtype=np.float64).reshape(
                -1, 2 * self.n_points
            ),
            "weight_frequencies": np.repeat(frequencies.astype(np.int64), 2),
            "desired_velocities": np.array([v for _, v, _ in samples], dtype=np.float64).reshape(
                -1, 6
            ),
            "bound_active": np.array([b for _, _, b in samples], dtype=np.bool_),
        }


class _Bar(Protocol):
    def update(self, n: int = 1) -> Any: ...
    def close(self) -> None: ...


def _progress_bar(total: int, name: str, unit: str = "it", leave: bool = False) -> Optional[_Bar]:
    """A tqdm bar (``None`` when tqdm is not installed)."""
    try:
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]
    except ImportError:
        return None
    bar: _Bar = tqdm(total=total, desc=name, unit=unit, leave=leave)
    return bar


def simulate(scenario: Scenario, progress: bool = False) -> SimulationResult:
    """Run a scenario from its start pose to a stop and return the result.

    Raises :class:`ScenarioError` only for invalid input (a goal that is not in
    view, a method the core cannot run, ...); every stop of the run itself
    (``converged``, ``max_iterations``, ``target_lost``, ``diverged``) is reported
    in ``result.status``.  ``progress`` shows a tqdm bar if tqdm is installed.
    """
    return Simulator(scenario).run(progress=progress)
