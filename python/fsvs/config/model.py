"""The validated scenario: frozen dataclasses built by :mod:`fsvs.config.scenario`.

Units and frames: lengths in metres, angles of pose vectors in degrees (theta-u),
focal lengths and image sizes in pixels, ``dt`` in seconds, velocities in m/s and
rad/s (see ``docs/scenarios.md`` for every key).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Union

from .._fsvs import CameraIntrinsics
from .methods import DOF_NAMES
from .schema import Pose


@dataclass(frozen=True)
class Camera:
    """Pinhole camera: ``u = fx*x + cx``, ``v = fy*y + cy`` (pixels), image size in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The core's :class:`fsvs.CameraIntrinsics` of this camera (its pixel formula)."""
        return CameraIntrinsics(self.fx, self.fy, self.cx, self.cy)


@dataclass(frozen=True)
class Target:
    """A closed planar contour in the target plane z = 0 (object frame, metres).

    ``points`` is only set for ``shape = "points"``.  ``sample_offset`` shifts
    the listing of the desired contour (see :class:`Scenario`).
    """

    shape: str
    n_points: int = 100
    size: float = 0.1
    seed: int = 0
    petals: int = 5
    amplitude: float = 0.3
    inner: float = 0.5
    aspect: float = 0.6
    points: Optional[tuple[tuple[float, float], ...]] = None
    sample_offset: int = 0


@dataclass(frozen=True)
class PathSpec:
    """Path following: waypoints are ``cdMc`` pose vectors (metres, degrees), then the goal."""

    waypoints: tuple[Pose, ...]
    reach_tolerance_m: float = 0.005
    reach_tolerance_deg: float = 1.0
    regularization: float = 1e-8
    #: ``(lo, hi)`` with ``lo <= 1 <= hi``: every weight is kept in the box; None = unbounded.
    weight_bounds: Optional[tuple[float, float]] = None


@dataclass(frozen=True)
class ImageSpec:
    """``features = "image"``: how the camera image is rendered and read (``docs/images.md``).

    ``blur_sigma``: Gaussian blur of the render (pixels); ``noise``: Gaussian image
    noise (grey levels; ``[noise] pixel_sigma`` is the alternative, converted with
    :func:`fsvs.imaging.grey_noise_for_pixel_sigma`); ``supersample``: no effect (the
    rendering computes the exact area coverage; accepted for older files);
    ``foreground`` / ``background``: grey levels of the target and the rest
    (0..255); ``smooth_sigma``: Gaussian pre-smoothing of the extraction (pixels);
    ``error``: ``"normal"`` (the correspondence-free law servoes the error along the
    contour normals, :class:`fsvs.imaging.NormalContourIBVS`) or ``"points"``
    (:class:`fsvs.CorrespondenceFreeIBVS` with ``subsample=True``).
    """

    blur_sigma: float = 0.0
    noise: float = 0.0
    supersample: int = 8
    foreground: float = 50.0
    background: float = 200.0
    smooth_sigma: float = 0.0
    error: str = "normal"


@dataclass(frozen=True)
class RobotSpec:
    """``[robot]``: the camera on an arm (``docs/robot.md``).

    ``model``: a key of :data:`fsvs.robot.MODELS`; ``eMc``: the camera pose in the tool
    frame (pose vector, metres and degrees); the start: either ``wMo`` (the target pose in
    the arm's world frame; the start configuration is solved by inverse kinematics, seeded
    at ``ik_seed_deg`` or the model's home) or ``q0_deg`` (the start joint angles; the
    target is placed where the scenario's start pose puts it).  ``joint_limits``:
    ``"stop"`` (status ``joint_limit`` when a step would take a joint within
    ``limit_margin_deg`` of a position limit) or ``"ignore"``; ``velocity_limits``:
    ``"scale"`` (the whole joint velocity vector scaled to the model's limits) or
    ``"ignore"``; ``damping`` and ``manipulability_threshold``: the damped least squares
    (:class:`fsvs.robot.DampingRule`); ``substeps``: Runge-Kutta steps per ``dt``.
    """

    model: str = "ur5"
    eMc: Pose = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    wMo: Optional[Pose] = None
    q0_deg: Optional[tuple[float, ...]] = None
    ik_seed_deg: Optional[tuple[float, ...]] = None
    joint_limits: str = "stop"
    limit_margin_deg: float = 0.0
    velocity_limits: str = "scale"
    damping: float = 0.05
    manipulability_threshold: float = 0.01
    substeps: int = 1


@dataclass(frozen=True)
class Scenario:
    """One validated simulated run.

    Poses are pose vectors ``[tx, ty, tz, tux, tuy, tuz]`` (metres, degrees):
    ``desired_cMo`` is the target in the desired camera frame; exactly one of
    ``start_cMo`` (target in the start camera frame) and ``start_cdMc`` (start
    camera in the desired camera frame) is set.  ``depth`` is ``"desired"``,
    ``"true"`` or a constant depth in metres.  ``max_velocity`` is
    ``(linear m/s, angular rad/s)`` or ``None`` for no saturation.
    ``source`` is the file the scenario came from (``"<dict>"`` otherwise).
    """

    name: str
    method: str
    camera: Camera
    target: Target
    desired_cMo: Pose
    start_cMo: Optional[Pose] = None
    start_cdMc: Optional[Pose] = None
    dof: tuple[str, ...] = DOF_NAMES
    gain: float = 0.5
    dt: float = 0.04
    max_iterations: int = 2000
    tolerance: float = 1e-5
    interaction: str = "desired"
    depth: Union[str, float] = "desired"
    features: str = "points"
    seed: int = 0
    pixel_sigma: float = 0.0
    max_velocity: Optional[tuple[float, float]] = None
    rotation_gain: Optional[float] = None
    shift_method: str = "affine"
    frequencies: Optional[int] = None
    path: Optional[PathSpec] = None
    image: Optional[ImageSpec] = None
    adaptive_gain: Optional[tuple[float, float, float]] = None
    pose_source: str = "contour"
    correspondence: str = "estimated"
    #: the camera on an arm (``[robot]``); None: the free-flying camera
    robot: Optional[RobotSpec] = None
    source: str = "<dict>"

    @property
    def true_shift(self) -> int:
        """The shift in DESIGN's convention: ``sample_offset mod n_points``."""
        return self.target.sample_offset % self.target.n_points
