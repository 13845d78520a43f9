"""Type stubs for the compiled core ``fsvs._fsvs`` (Rust, PyO3).

Conventions (see ``docs/conventions.md``):

* Points are float64 arrays of shape ``(N, 2)`` (``(N, 1, 2)`` accepted), one row
  per point, in normalized image coordinates ``x = X/Z, y = Y/Z`` unless a name
  says pixels.  Camera frame: x right, y down, z along the optical axis.
* Depths are metres: a scalar or an ``(N,)`` array.
* Velocity screws are ``(vx, vy, vz, wx, wy, wz)`` of the camera in the camera
  frame, m/s and rad/s.
* Poses are 4x4 homogeneous matrices; pose vectors are
  ``[tx, ty, tz, thetaux, thetauy, thetauz]`` in metres and **degrees**.
* Every invalid input raises a subclass of ``ValueError`` whose ``parameter``
  names the offending argument (or is ``None``).
"""

from typing import Any, ClassVar, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import Self

_Array = npt.ArrayLike
_F64 = npt.NDArray[np.float64]
_C128 = npt.NDArray[np.complex128]
_Depth = Union[float, npt.ArrayLike]

__all__ = [
    "MAX_RENDER_PIXELS",
    "MIN_CONTOUR_POINTS",
    "MIN_FEATURE_POINTS",
    "AdaptiveGain",
    "AmbiguousContourError",
    "BorderContactError",
    "CameraError",
    "CameraIntrinsics",
    "ContourError",
    "ContourRegistration",
    "CorrespondenceFreeIBVS",
    "FourierIBVS",
    "FsvsError",
    "GeometryError",
    "IBVS",
    "ImageError",
    "InteractionError",
    "LawError",
    "MomentError",
    "MomentsServo",
    "NoContourError",
    "NormalContourIBVS",
    "PBVS",
    "PathError",
    "PathFollowingServo",
    "Registration",
    "RegistrationError",
    "RenderError",
    "RotationError",
    "RotationEstimate",
    "ShiftError",
    "ShiftEstimate",
    "StraightLineServo",
    "contour_area",
    "contour_centroid",
    "contour_normals",
    "contour_outline",
    "contour_pose",
    "decompose_homography",
    "distorted_pixels",
    "estimate_homography",
    "estimate_rotation",
    "estimate_shift",
    "fourier_descriptors",
    "fractional_shift",
    "interaction_matrix",
    "inverse_fourier_descriptors",
    "matrix_to_pose",
    "moment_features",
    "orient_contour",
    "polygon_moments",
    "pose_to_matrix",
    "project_points",
    "pseudo_inverse",
    "register_contours",
    "render_polygons",
    "resample_contour",
    "se3_exp",
    "se3_log",
    "shift_scores",
    "so3_exp",
    "so3_log",
    "target_plane",
    "taylor_warp",
    "warp_rotation",
    "__version__",
]

__version__: str
#: The largest image :func:`render_polygons` renders (width * height, pixels).
MAX_RENDER_PIXELS: int
#: the fewest points of a contour (the contour functions and contour laws)
MIN_CONTOUR_POINTS: int
#: the fewest points of point IBVS (a rank-6 interaction matrix: the four-point target works)
MIN_FEATURE_POINTS: int

class FsvsError(ValueError):
    """Base class of every error raised by the core."""

    #: The argument (or option, field) the error is about, as the core names it
    #: (``"gain"``, ``"desired"``, ``"rcond"``, ``"fx"``, ...), or ``None``.
    parameter: Optional[str]

class ContourError(FsvsError):
    """A contour is invalid: shape, non-finite values, too few points, zero area."""

class CameraError(FsvsError):
    """Camera intrinsics are invalid (non-positive or non-finite focal length...)."""

class ShiftError(FsvsError):
    """The cyclic shift search got invalid input (unknown method, length mismatch)."""

class InteractionError(FsvsError):
    """An interaction matrix could not be built (bad depth, bad DOF mask)."""

class LawError(FsvsError):
    """A control law got an invalid parameter (gain, weights, frequencies...)."""

class RotationError(FsvsError):
    """Rotation estimation got invalid input (unknown axes, length mismatch)."""

class GeometryError(FsvsError):
    """A pose, rotation or homography is invalid (not 4x4, not finite, degenerate)."""

class MomentError(FsvsError):
    """Invalid input to the image moments: degenerate region, bad depth or area."""

class PathError(FsvsError):
    """Path following got invalid waypoints, tolerances or weight bounds."""

class RegistrationError(FsvsError):
    """Invalid registration option, or no homography between the contours."""

class ImageError(FsvsError):
    """Base class of the imaging errors: a bad image, image option or camera file."""

class NoContourError(ImageError):
    """The image holds no usable target contour (no contrast, or only tiny blobs)."""

class AmbiguousContourError(ImageError):
    """Several closed contours of (nearly) the same area: which one is the target?"""

class BorderContactError(ImageError):
    """The target contour touches the image border: it is cut, not closed."""

class RenderError(ImageError):
    """The target cannot be rendered (a point behind the camera, bad parameters)."""

# --- camera -----------------------------------------------------------------

@final
class CameraIntrinsics:
    """Pinhole intrinsics: u = fx*x + cx, v = fy*y + cy (pixels)."""

    fx: float
    fy: float
    cx: float
    cy: float
    def __new__(cls, fx: float, fy: float, cx: float, cy: float) -> CameraIntrinsics: ...
    def pixels_to_normalized(self, pixels: _Array) -> _F64: ...
    def normalized_to_pixels(self, points: _Array) -> _F64: ...
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __repr__(self) -> str: ...

# --- contours & descriptors --------------------------------------------------

def fourier_descriptors(points: _Array) -> _C128: ...
def inverse_fourier_descriptors(descriptors: _Array) -> _F64: ...
def resample_contour(points: _Array, n: int) -> _F64: ...
def contour_area(points: _Array) -> float: ...
def contour_centroid(points: _Array) -> _F64: ...
def orient_contour(points: _Array) -> _F64: ...
def fractional_shift(points: _Array, delta: float) -> _F64: ...
def contour_normals(points: _Array) -> _F64: ...

class _Value:
    """What every result type shares (stub only: the runtime classes are independent):
    value equality (not hashable), pickling, ``repr`` and ``get_all()``."""

    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __repr__(self) -> str: ...
    def get_all(self) -> dict[str, Any]: ...

# --- shift search ----------------------------------------------------------------

@final
class ShiftEstimate(_Value):
    shift: int
    offset: float
    score: float
    rotation_deg: float
    ties: int
    method: str

def estimate_shift(
    current: _Array,
    desired: _Array,
    method: str = "affine",
    refine: bool = True,
    tie_tolerance: Optional[float] = None,
) -> ShiftEstimate: ...
def shift_scores(current: _Array, desired: _Array, method: str = "affine") -> _F64: ...

# --- geometry --------------------------------------------------------------------

def se3_exp(twist: _Array) -> _F64: ...
def se3_log(matrix: _Array) -> _F64: ...
def so3_exp(theta_u: _Array) -> _F64: ...
def so3_log(rotation: _Array) -> _F64: ...
def pose_to_matrix(pose: _Array) -> _F64: ...
def matrix_to_pose(matrix: _Array) -> _F64: ...
def project_points(cMo: _Array, points: _Array) -> tuple[_F64, _F64]: ...
def warp_rotation(points: _Array, rotation: _Array) -> _F64: ...
def estimate_homography(current: _Array, desired: _Array) -> _F64: ...
def decompose_homography(
    homography: _Array, normal: _Array, distance: float
) -> tuple[_F64, _F64]: ...
def target_plane(cMo: _Array) -> _F64: ...

# --- registration without correspondences ---------------------------------------

@final
class Registration(_Value):
    shift: int
    offset: float
    rms: float
    iterations: int
    ties: int
    candidates: int
    rotation_deg: float
    tracked: bool
    reversed: bool
    @property
    def homography(self) -> _F64: ...

@final
class ContourRegistration:
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        *,
        candidates: Optional[int] = None,
        max_iterations: Optional[int] = None,
        tolerance: float = 1e-6,
        tie_tolerance: Optional[float] = None,
    ) -> ContourRegistration: ...
    def register(self, current: _Array, prior: Optional[_Array] = None) -> Registration: ...
    def pose(self, current: _Array, desired_plane: _Array) -> _F64: ...
    def __reduce__(self) -> tuple[Any, ...]: ...

def register_contours(
    current: _Array,
    desired: _Array,
    *,
    candidates: Optional[int] = None,
    max_iterations: Optional[int] = None,
    tolerance: float = 1e-6,
    tie_tolerance: Optional[float] = None,
) -> Registration: ...
def contour_pose(
    current: _Array,
    desired: _Array,
    desired_plane: _Array,
    *,
    candidates: Optional[int] = None,
    max_iterations: Optional[int] = None,
    tolerance: float = 1e-6,
    tie_tolerance: Optional[float] = None,
) -> _F64: ...

# --- interaction ---------------------------------------------------------------

def interaction_matrix(points: _Array, depth: _Depth) -> _F64: ...
def pseudo_inverse(matrix: _Array, rcond: float = 1e-6) -> _F64: ...

# --- rotation estimation -----------------------------------------------------

@final
class RotationEstimate(_Value):
    matrix: _F64
    angles_deg: _F64
    iterations: int
    scale: float
    converged: bool
    history_deg: _F64

def estimate_rotation(
    current: _Array,
    desired: _Array,
    axes: str = "xy",
    model: str = "general",
    frequencies: Optional[int] = None,
    max_iterations: int = 50,
    tolerance_deg: float = 1e-7,
    initial: Optional[_Array] = None,
) -> RotationEstimate: ...
def taylor_warp(points: _Array, theta_u: _Array, order: int = 1) -> _F64: ...

# -- image moments ---------------------------------------------------------------------------

def polygon_moments(points: _Array, order: int = 3) -> _F64: ...
def moment_features(
    points: _Array,
    desired_area: float,
    depth: float,
    plane: Optional[tuple[float, float, float]] = None,
    invariants: Optional[tuple[str, str]] = None,
    alpha_frequency: Optional[int] = None,
) -> tuple[_F64, _F64, tuple[str, str], int]: ...

# --- control laws ------------------------------------------------------------

@final
class AdaptiveGain:
    """lambda(x) = at_infinity + (at_zero - at_infinity) * exp(-slope_at_zero * x / |at_zero - at_infinity|)."""

    def __new__(cls, at_zero: float, at_infinity: float, slope_at_zero: float) -> AdaptiveGain: ...
    def __eq__(self, other: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __reduce__(self) -> tuple[Any, ...]: ...
    def __call__(self, x: float) -> float: ...
    @property
    def at_zero(self) -> float: ...
    @property
    def at_infinity(self) -> float: ...
    @property
    def slope_at_zero(self) -> float: ...

class _ServoLaw:
    """What every law shares (the core's servo base; stub only: the runtime classes
    are independent, each written by the bindings' `law_pymethods!`)."""

    gain: float
    adaptive_gain: Optional[AdaptiveGain]
    def __copy__(self) -> Self: ...
    def __deepcopy__(self, memo: Any, /) -> Self: ...
    def __reduce__(self) -> tuple[Any, ...]: ...
    @property
    def applied_gain(self) -> float: ...

@final
class IBVS(_ServoLaw):
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        gain: float = 0.5,
        interaction: str = "desired",
        dof: Optional[Sequence[str]] = None,
        rcond: float = 1e-6,
        adaptive_gain: Optional[AdaptiveGain] = None,
    ) -> IBVS: ...
    def velocity(self, current: _Array, depth: Optional[_Depth] = None) -> _F64: ...
    @property
    def error(self) -> _F64: ...
    @property
    def error_rms(self) -> float: ...

@final
class FourierIBVS(_ServoLaw):
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        gain: float = 0.5,
        frequencies: Optional[int] = None,
        weights: Optional[_Array] = None,
        interaction: str = "desired",
        dof: Optional[Sequence[str]] = None,
        rcond: float = 1e-6,
        adaptive_gain: Optional[AdaptiveGain] = None,
    ) -> FourierIBVS: ...
    def velocity(self, current: _Array, depth: Optional[_Depth] = None) -> _F64: ...
    def set_weights(self, weights: Optional[_Array]) -> None: ...
    @property
    def selected_frequencies(self) -> npt.NDArray[np.int64]: ...
    @property
    def error_rms(self) -> float: ...

@final
class CorrespondenceFreeIBVS(_ServoLaw):
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        gain: float = 0.5,
        shift_method: str = "affine",
        interaction: str = "desired",
        dof: Optional[Sequence[str]] = None,
        subsample: bool = False,
        rcond: float = 1e-6,
        adaptive_gain: Optional[AdaptiveGain] = None,
    ) -> CorrespondenceFreeIBVS: ...
    def velocity(self, current: _Array, depth: Optional[_Depth] = None) -> _F64: ...
    @property
    def shift(self) -> int: ...
    @property
    def offset(self) -> float: ...
    @property
    def score(self) -> float: ...
    @property
    def aligned(self) -> _F64: ...
    @property
    def error_rms(self) -> float: ...

@final
class NormalContourIBVS(_ServoLaw):
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        gain: float = 0.5,
        shift_method: str = "affine",
        interaction: str = "desired",
        dof: Optional[Sequence[str]] = None,
        rcond: float = 1e-6,
    ) -> NormalContourIBVS: ...
    def velocity(self, current: _Array, depth: Optional[_Depth] = None) -> _F64: ...
    @property
    def shift(self) -> int: ...
    @property
    def offset(self) -> float: ...
    @property
    def score(self) -> float: ...
    @property
    def aligned(self) -> _F64: ...
    @property
    def normals(self) -> _F64: ...
    @property
    def error(self) -> _F64: ...
    @property
    def error_rms(self) -> float: ...

@final
class StraightLineServo(_ServoLaw):
    rotation_gain: float
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        gain: float = 0.5,
        rotation_gain: Optional[float] = None,
        dof: Optional[Sequence[str]] = None,
        estimator: str = "auto",
        shift_method: Optional[str] = None,
        frequencies: Optional[int] = None,
        correspondence: Optional[str] = None,
        model: Optional[_Array] = None,
    ) -> StraightLineServo: ...
    def velocity(self, current: _Array) -> _F64: ...
    @property
    def correspondence(self) -> str: ...
    @property
    def aligned(self) -> _F64: ...
    @property
    def rotation(self) -> _F64: ...
    @property
    def angles_deg(self) -> _F64: ...
    @property
    def shift(self) -> int: ...
    @property
    def estimator(self) -> str: ...
    @property
    def error_rms(self) -> float: ...

@final
class MomentsServo(_ServoLaw):
    def __new__(
        cls,
        desired: _Array,
        depth: float,
        gain: float = 0.5,
        interaction: str = "desired",
        dof: Optional[Sequence[str]] = None,
        desired_plane: Optional[tuple[float, float, float]] = None,
        invariants: Optional[tuple[str, str]] = None,
        rcond: float = 1e-6,
    ) -> MomentsServo: ...
    def velocity(
        self, current: _Array, plane: Optional[tuple[float, float, float]] = None
    ) -> _F64: ...
    @property
    def invariants(self) -> tuple[str, str]: ...
    @property
    def alpha_frequency(self) -> int: ...
    @property
    def desired_features(self) -> _F64: ...
    @property
    def features(self) -> _F64: ...
    @property
    def error(self) -> _F64: ...
    @property
    def desired_interaction(self) -> _F64: ...
    @property
    def error_rms(self) -> float: ...

@final
class PBVS(_ServoLaw):
    def __new__(
        cls,
        gain: float = 0.5,
        dof: Optional[Sequence[str]] = None,
        plane: Optional[tuple[_Array, float]] = None,
        desired: Optional[_Array] = None,
        correspondence: Optional[str] = None,
    ) -> PBVS: ...
    def velocity(self, cdMc: _Array) -> _F64: ...
    def velocity_from_points(self, current: _Array, desired: _Array) -> _F64: ...
    def velocity_from_contour(self, current: _Array) -> _F64: ...
    @property
    def shift(self) -> int: ...
    @property
    def pose(self) -> _F64: ...

@final
class PathFollowingServo(_ServoLaw):
    n_points: int
    def __new__(
        cls,
        desired: _Array,
        depth: _Depth,
        waypoints: _Array,
        gain: float = 0.5,
        reach_tolerance_m: float = 0.005,
        reach_tolerance_deg: float = 1.0,
        regularization: float = 1e-8,
        weight_bounds: Optional[tuple[float, float]] = None,
        rcond: float = 1e-6,
        correspondence: Optional[str] = None,
        model: Optional[_Array] = None,
    ) -> PathFollowingServo: ...
    def velocity(self, current: _Array, cdMc: Optional[_Array] = None) -> _F64: ...
    @property
    def pose(self) -> _F64: ...
    @property
    def shift(self) -> int: ...
    @property
    def correspondence(self) -> str: ...
    @property
    def plane(self) -> _F64: ...
    def weight_matrix(self, current: _Array) -> _F64: ...
    @property
    def weights(self) -> _F64: ...
    @property
    def waypoint_index(self) -> int: ...
    @property
    def reached(self) -> int: ...
    @property
    def total(self) -> int: ...
    @property
    def cosine(self) -> float: ...
    @property
    def desired_velocity(self) -> _F64: ...
    @property
    def bound_active(self) -> bool: ...
    @property
    def error_rms(self) -> float: ...

# --- images --------------------------------------------------------------------

def contour_outline(
    image: _Array,
    *,
    level: Optional[float] = None,
    levels: Optional[tuple[float, float]] = None,
    polarity: str = "auto",
    smooth_sigma: float = 0.0,
    min_area: float = 20.0,
    min_contrast: float = 10.0,
    ambiguity: float = 0.9,
    method: str = "integral",
    spacing: Optional[float] = ...,  # 0.5 pixels
    contour_sigma: float = 0.5,
) -> tuple[_F64, npt.NDArray[np.int32], float, float, float, float, bool, float]: ...
def render_polygons(
    polygons: Union[_Array, Sequence[_Array]],
    width: int,
    height: int,
    *,
    foreground: float = 50.0,
    background: float = 200.0,
    blur_sigma: float = 0.0,
    noise: float = 0.0,
    draws: Optional[npt.NDArray[np.float32]] = None,
) -> npt.NDArray[np.uint8]: ...
def distorted_pixels(
    points: _Array,
    intrinsics: CameraIntrinsics,
    coefficients: _Array,
    max_step: float = 1.0,
) -> _F64: ...
