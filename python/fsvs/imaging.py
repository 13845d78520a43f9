"""Images in the loop: render a planar target, extract its contour from the pixels.

Conventions (``docs/conventions.md``): pixels ``u = fx*x + cx``, ``v = fy*y + cy``
with the centre of pixel ``(i, j)`` (column ``i``, row ``j``) at ``u = i, v = j``
(OpenCV's and ViSP's convention); normalized image coordinates ``x = X/Z``.
Images are 2-D ``uint8`` arrays of shape ``(height, width)`` (grey levels 0..255).

Three parts; the rendering and the extraction run in the Rust core (GIL released),
OpenCV (imported lazily: ``pip install opencv-python-headless``) reads files, video
and cameras, converts colour and undistorts:

* :func:`render_target` / :func:`render_polygons`: an anti-aliased grayscale image
  of filled polygons by exact area coverage (:func:`fsvs.render_polygons`: each
  pixel's grey level from the exact fraction of its square inside the polygons),
  then an optional Gaussian blur (``blur_sigma`` pixels) and seeded Gaussian noise
  (``noise`` grey levels, drawn here with numpy).  A camera file with distortion
  coefficients renders the distorted image (:func:`fsvs.distorted_pixels`).
* :func:`contour_pixels` / :func:`extract_contour`: the outer contour of the
  target at sub-pixel precision (:func:`fsvs.contour_outline`: levels, the outer
  border of the largest 8-connected region at the mid-level, crossings and the
  integral placement along the image gradient), then (``extract_contour``)
  converted to normalized coordinates (``cv2.undistortPoints`` when the camera has
  lens distortion), put in the canonical orientation (:func:`fsvs.orient_contour`)
  and resampled to N points by arc length (:func:`fsvs.resample_contour`).
* :func:`load_camera`: a small TOML file (``[camera] fx, fy, cx, cy, width,
  height``) or an OpenCV calibration file (YAML, XML or JSON read with
  ``cv2.FileStorage``: ``camera_matrix``, ``image_width``, ``image_height`` and
  optionally ``distortion_coefficients``).

:class:`ImageSensor` ties them together for the simulator's ``features = "image"``
and :func:`velocity_from_contours` runs one control step on two extracted contours
(the ``fsvs velocity`` and ``fsvs track`` commands).  ``docs/images.md`` documents
the pipeline, its measured accuracy and a noise and blur study.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from ._fsvs import (
    MAX_RENDER_PIXELS,
    PBVS,
    AmbiguousContourError,
    BorderContactError,
    CameraIntrinsics,
    CorrespondenceFreeIBVS,
    ImageError,
    MomentsServo,
    NoContourError,
    NormalContourIBVS,
    RenderError,
    StraightLineServo,
    contour_normals,
    contour_outline,
    distorted_pixels,
    orient_contour,
    project_points,
    resample_contour,
)
from ._fsvs import render_polygons as _render_polygons

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = [
    "AmbiguousContourError",
    "BorderContactError",
    "CameraFile",
    "CameraFileError",
    "ImageError",
    "ImageReadError",
    "ImageSensor",
    "NoContourError",
    "NormalContourIBVS",
    "RenderError",
    "VELOCITY_METHODS",
    "IMAGE_REGISTRATION_FACTOR",
    "anchor_contour",
    "contour_normals",
    "contour_pixels",
    "edge_slope",
    "extract_contour",
    "grey_noise_for_pixel_sigma",
    "load_camera",
    "plane_depths",
    "read_image",
    "render_polygons",
    "render_target",
    "require_cv2",
    "velocity_from_contours",
    "ContourLaw",
    "CORRESPONDENCE_LAWS",
    "check_velocity_method",
]

Array = npt.NDArray[np.float64]

#: Methods that :class:`ContourLaw` (and ``fsvs velocity`` / ``fsvs track``) can run:
#: every law that needs no point correspondence.
VELOCITY_METHODS = (
    "correspondence-free",
    "contour-normal",
    "straight-line",
    "pbvs",
    "moments",
)
#: Laws that pair the i-th current point with the i-th desired one: an image does not
#: give that correspondence, so they are refused from images.
CORRESPONDENCE_LAWS = ("ibvs", "fourier-ibvs")

#: Default grey levels of the rendered target and background (a dark target).
DEFAULT_FOREGROUND = 50.0
DEFAULT_BACKGROUND = 200.0


# --------------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------------


# ImageError (a ValueError), NoContourError, AmbiguousContourError, BorderContactError
# and RenderError are raised by the core (fsvs._fsvs) and re-exported here.


class ImageReadError(ImageError):
    """An image or video file cannot be read; ``path`` names it."""

    def __init__(self, path: Union[str, Path], reason: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {reason}")


class CameraFileError(ImageError):
    """An invalid camera file; ``path`` names it, ``key`` the entry at fault (or None)."""

    def __init__(self, path: Union[str, Path], key: Optional[str], reason: str) -> None:
        self.path = str(path)
        self.key = key
        super().__init__(f"{self.path}: {key}: {reason}" if key else f"{self.path}: {reason}")


def require_cv2() -> Any:
    """Import OpenCV, or raise :class:`ImportError` saying how to install it."""
    try:
        import cv2
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "reading image files, videos and cameras needs OpenCV: "
            'pip install ".[image]" (or: pip install opencv-python-headless)'
        ) from err
    return cv2


# --------------------------------------------------------------------------------------------
# Cameras
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CameraFile:
    """Intrinsics and image size read by :func:`load_camera`.

    ``distortion`` holds OpenCV's distortion coefficients (``k1, k2, p1, p2[, k3...]``)
    when the file has non-zero ones, else ``None``.
    """

    intrinsics: CameraIntrinsics
    width: int
    height: int
    distortion: Optional[Array] = None

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` in pixels."""
        return (self.width, self.height)

    @property
    def matrix(self) -> Array:
        """The 3x3 camera matrix ``K``."""
        k = self.intrinsics
        return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def _camera_from_numbers(
    path: str,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    height: int,
    distortion: Optional[Array] = None,
) -> CameraFile:
    try:
        intrinsics = CameraIntrinsics(fx, fy, cx, cy)
    except ValueError as err:
        raise CameraFileError(path, "camera_matrix", str(err)) from None
    if distortion is not None and not np.any(distortion != 0.0):
        distortion = None
    return CameraFile(intrinsics, int(width), int(height), distortion)


def _load_camera_toml(path: Path) -> CameraFile:
    from .scenario import ScenarioError, _parse_camera, _Table, read_scenario_dict

    try:
        data = read_scenario_dict(path)
        if "camera" not in data:
            raise CameraFileError(path, "camera", "missing required table [camera]")
        camera = _parse_camera(_Table(data, "", str(path)))
    except ScenarioError as err:
        raise CameraFileError(path, err.key, err.reason) from None
    return _camera_from_numbers(
        str(path), camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height
    )


def _load_camera_opencv(path: Path) -> CameraFile:
    cv2 = require_cv2()
    source = str(path)
    if not path.is_file():
        raise CameraFileError(path, None, "no such file")
    try:
        storage = cv2.FileStorage(source, cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as err:
        # (OpenCV 5 raises a SystemError whose cause is the cv2.error)
        cause = err.__cause__ if err.__cause__ is not None else err
        detail = str(getattr(cause, "msg", "") or cause).strip()
        raise CameraFileError(
            path, None, f"not a readable OpenCV YAML/XML/JSON file ({detail})"
        ) from None
    try:
        if not storage.isOpened():
            raise CameraFileError(path, None, "cannot open as an OpenCV YAML/XML/JSON file")
        node = storage.getNode("camera_matrix")
        if node.empty():
            raise CameraFileError(path, "camera_matrix", "missing (a 3x3 matrix is expected)")
        matrix = node.mat()
        if matrix is None or matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            shape = None if matrix is None else matrix.shape
            raise CameraFileError(path, "camera_matrix", f"expected a 3x3 matrix, got {shape}")
        size = []
        for key in ("image_width", "image_height"):
            item = storage.getNode(key)
            if item.empty() or not item.isInt() or int(item.real()) < 1:
                raise CameraFileError(path, key, "expected a positive integer (pixels)")
            size.append(int(item.real()))
        distortion = None
        item = storage.getNode("distortion_coefficients")
        if not item.empty():
            coefficients = item.mat()
            if coefficients is None or not np.all(np.isfinite(coefficients)):
                raise CameraFileError(path, "distortion_coefficients", "expected finite numbers")
            distortion = np.asarray(coefficients, dtype=np.float64).reshape(-1)
            if distortion.size not in (4, 5, 8, 12, 14):
                raise CameraFileError(
                    path,
                    "distortion_coefficients",
                    f"expected 4, 5, 8, 12 or 14 coefficients, got {distortion.size}",
                )
    finally:
        storage.release()
    if abs(matrix[0, 1]) > 1e-9 * abs(matrix[0, 0]) or np.any(matrix[2] != (0.0, 0.0, 1.0)):
        raise CameraFileError(
            path, "camera_matrix", "expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)"
        )
    return _camera_from_numbers(
        source,
        float(matrix[0, 0]),
        float(matrix[1, 1]),
        float(matrix[0, 2]),
        float(matrix[1, 2]),
        size[0],
        size[1],
        distortion,
    )


def load_camera(path: Union[str, Path]) -> CameraFile:
    """Read a camera file: TOML (``.toml``) or OpenCV's calibration output (other names).

    TOML: a ``[camera]`` table with ``fx, fy, cx, cy`` (pixels) and ``width, height``
    (integers), exactly as in a scenario file.  OpenCV (``cv2.FileStorage``: YAML,
    XML or JSON, e.g. what ``calibrateCamera`` samples write): ``camera_matrix``
    (3x3), ``image_width``, ``image_height`` and optionally
    ``distortion_coefficients``.  Raises :class:`CameraFileError` naming the file
    and the key.
    """
    p = Path(path)
    if p.suffix.lower() == ".toml":
        return _load_camera_toml(p)
    return _load_camera_opencv(p)


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


def edge_slope(contrast: float, blur_sigma: float) -> float:
    """Grey levels per pixel across a straight edge of the rendered image, at the edge.

    The render is the pixel box filter (supersampling) followed by a Gaussian of
    ``blur_sigma`` pixels; the derivative of that blurred step at the edge is
    ``contrast * erf(1 / (2*sqrt(2)*blur_sigma))`` (``contrast`` for no blur).
    """
    c = abs(float(contrast))
    if blur_sigma <= 0.0:
        return c
    return c * math.erf(1.0 / (2.0 * math.sqrt(2.0) * float(blur_sigma)))


def grey_noise_for_pixel_sigma(pixel_sigma: float, contrast: float, blur_sigma: float) -> float:
    """The grey-level noise that stands for ``pixel_sigma`` pixels of edge noise.

    ``pixel_sigma * edge_slope(contrast, blur_sigma)``: a grey-level error of that
    size on the pixels at an edge moves the mid-level crossing by about
    ``pixel_sigma`` pixels along the gradient (``docs/images.md`` measures it).
    """
    return float(pixel_sigma) * edge_slope(contrast, blur_sigma)


def render_polygons(
    polygons: Union[npt.ArrayLike, Sequence[npt.ArrayLike]],
    width: int,
    height: int,
    *,
    foreground: float = DEFAULT_FOREGROUND,
    background: float = DEFAULT_BACKGROUND,
    supersample: Optional[int] = None,
    blur_sigma: float = 0.0,
    noise: float = 0.0,
    rng: Optional[np.random.Generator] = None,
    seed: Optional[int] = None,
) -> npt.NDArray[np.uint8]:
    """A ``(height, width)`` uint8 image of filled polygons given in pixels.

    ``polygons``: one ``(M, 2)`` array of pixel vertices ``(u, v)`` or a sequence of
    them (their union is filled with ``foreground``, the rest is ``background``,
    grey levels).  Each pixel's grey level is ``background + (foreground -
    background)*coverage`` with the exact fraction of the pixel's square that the
    polygons cover (the core's area-coverage rasterizer), then a Gaussian blur of
    ``blur_sigma`` pixels, then Gaussian noise of ``noise`` grey levels drawn from
    ``rng`` (or ``numpy.random.default_rng(seed)``, one float32 standard normal per
    pixel), then rounding and clipping to 0..255 (all in the core but the draw).
    ``supersample`` is accepted for compatibility and has no effect (the coverage
    is exact).  Bad arguments raise :class:`RenderError`.
    """
    if supersample is not None and not (1 <= int(supersample) <= 64):
        raise RenderError(f"supersample: expected an integer in 1..64, got {supersample}")
    items: list[Any] = [polygons] if np.ndim(polygons) == 2 else list(polygons)  # type: ignore[arg-type]
    draws = None
    if noise > 0.0:
        # the core's size limit, checked here before a draw of that size
        if int(width) * int(height) > MAX_RENDER_PIXELS:
            raise RenderError(
                f"size: expected at most {MAX_RENDER_PIXELS} pixels, got {width}x{height}"
            )
        generator = rng if rng is not None else np.random.default_rng(seed)
        draws = generator.standard_normal((int(height), int(width)), dtype=np.float32)
    return np.asarray(
        _render_polygons(
            items,
            int(width),
            int(height),
            foreground=float(foreground),
            background=float(background),
            blur_sigma=float(blur_sigma),
            noise=float(noise),
            draws=draws,
        ),
        dtype=np.uint8,
    )


def _object_points3(contour: npt.ArrayLike) -> Array:
    pts = np.asarray(contour, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise RenderError(f"expected an (N, 2) or (N, 3) target contour, got {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    return pts


def project_pixels(
    cMo: npt.ArrayLike, contour: npt.ArrayLike, intrinsics: CameraIntrinsics
) -> tuple[Array, Array]:
    """Pixels ``(N, 2)`` and depths ``(N,)`` of target points (object frame, metres)."""
    points, depths = project_points(np.asarray(cMo, dtype=np.float64), _object_points3(contour))
    pixels = np.asarray(intrinsics.normalized_to_pixels(points), dtype=np.float64)
    return pixels, np.asarray(depths, dtype=np.float64)


def render_target(
    cMo: npt.ArrayLike,
    contour: npt.ArrayLike,
    camera: Union[CameraFile, tuple[CameraIntrinsics, int, int]],
    **options: Any,
) -> npt.NDArray[np.uint8]:
    """The camera image of a planar target polygon seen from ``cMo``.

    ``contour``: the target polygon in its plane z = 0 (``(N, 2)`` metres, or
    ``(N, 3)`` object points); ``cMo``: the target pose in the camera frame (4x4).
    ``camera``: a :class:`CameraFile` or ``(intrinsics, width, height)``.
    ``options`` are those of :func:`render_polygons`.  Raises :class:`RenderError` if
    a point is not in front of the camera.  A :class:`CameraFile` with distortion
    coefficients renders the distorted image: each edge is cut into pieces of at most
    one pixel, whose vertices go through OpenCV's distortion model
    (:func:`fsvs.distorted_pixels`), so that :func:`extract_contour`'s undistortion is
    exercised end to end.
    """
    intrinsics, width, height = _camera_tuple(camera)
    points, depths = project_points(np.asarray(cMo, dtype=np.float64), _object_points3(contour))
    depths = np.asarray(depths, dtype=np.float64)
    if not np.all(np.isfinite(depths)) or np.any(depths <= 0.0):
        raise RenderError(
            f"{int(np.sum(~(depths > 0.0)))} target point(s) not in front of the camera"
        )
    if isinstance(camera, CameraFile) and camera.distortion is not None:
        pixels = distorted_pixels(points, intrinsics, np.ravel(camera.distortion))
    else:
        pixels = intrinsics.normalized_to_pixels(points)
    return render_polygons(pixels, width, height, **options)


def _camera_tuple(
    camera: Union[CameraFile, tuple[CameraIntrinsics, int, int]],
) -> tuple[CameraIntrinsics, int, int]:
    if isinstance(camera, CameraFile):
        return camera.intrinsics, camera.width, camera.height
    intrinsics, width, height = camera
    return intrinsics, int(width), int(height)


# --------------------------------------------------------------------------------------------
# Contour extraction
# --------------------------------------------------------------------------------------------


def _as_grey(image: npt.ArrayLike) -> Any:
    """A 2-D uint8, uint16 or float32 array for the core (colour converted by OpenCV).

    uint8, uint16 and float32 images pass through without a copy when C-contiguous;
    other numeric dtypes are converted to float32.
    """
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] in (3, 4):
        cv2 = require_cv2()
        code = cv2.COLOR_BGR2GRAY if img.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        img = cv2.cvtColor(np.ascontiguousarray(img), code)
    if img.ndim != 2:
        raise ImageError(f"expected a grayscale (H, W) or colour (H, W, 3) image, got {img.shape}")
    if img.dtype in (np.uint8, np.uint16, np.float32):
        return img
    if not np.issubdtype(img.dtype, np.number) or np.issubdtype(img.dtype, np.complexfloating):
        raise ImageError("expected a uint8 image (or finite numbers)")
    return np.asarray(img, dtype=np.float32)


def _drop_duplicates(points: Array, tolerance: float = 1e-6) -> Array:
    if len(points) < 2:
        return points
    steps = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
    return np.asarray(points[steps > tolerance], dtype=np.float64)


@dataclass(frozen=True)
class ContourPixels:
    """The sub-pixel outline found by :func:`contour_pixels` (pixels, canonical orientation).

    ``points``: ``(M, 2)`` sub-pixel vertices ``(u, v)`` (every ``spacing`` pixels
    along the contour, or one per boundary pixel), positive shoelace area;
    ``boundary``: the integer boundary pixels of the thresholded target (as
    ``cv2.findContours`` gives them, same orientation); ``threshold``, ``dark`` and
    ``bright``: the grey levels used; ``area``: the area of the thresholded region
    (pixels); ``dark_target``: the polarity; ``refined``: the fraction of the
    boundary pixels that found a mid-level crossing.
    """

    points: Array
    boundary: npt.NDArray[np.int32]
    threshold: float
    dark: float
    bright: float
    area: float
    dark_target: bool
    refined: float


def contour_pixels(
    image: npt.ArrayLike,
    *,
    level: Optional[float] = None,
    polarity: str = "auto",
    smooth_sigma: float = 0.0,
    min_area: float = 20.0,
    min_contrast: float = 10.0,
    ambiguity: float = 0.9,
    refine: bool = True,
    method: str = "integral",
    spacing: Optional[float] = 0.5,
    levels: Optional[tuple[float, float]] = None,
    contour_sigma: float = 0.5,
) -> ContourPixels:
    """The outer contour of the target in an image, at sub-pixel precision (pixels).

    Runs in the core (:func:`fsvs.contour_outline`, ``docs/images.md``), with the
    GIL released; a C-contiguous uint8, uint16 or float32 image is read in place.

    1. Optional Gaussian pre-smoothing (``smooth_sigma`` pixels, against noise).
    2. Levels: Otsu's threshold splits the grey levels; the medians of the two
       classes are the ``dark`` and ``bright`` levels and the threshold is their
       mean (the mid-level), unless ``level`` is given.  Less than
       ``min_contrast`` grey levels between them: :class:`NoContourError`.
    3. Polarity: ``"dark"`` (a dark target on a bright background), ``"bright"``,
       or ``"auto"``: the background is the class of most image-border pixels.
    4. The outer borders of the 8-connected target regions (the pixels of
       ``cv2.findContours(RETR_EXTERNAL, CHAIN_APPROX_NONE)``, from the topmost,
       leftmost pixel); the largest by area is the target.  None of at least
       ``min_area`` pixels: :class:`NoContourError`; a second one of at least
       ``ambiguity`` times its area: :class:`AmbiguousContourError`; a boundary
       pixel on the image border: :class:`BorderContactError`.
    5. Refinement (``refine``): every boundary pixel is moved along the image
       gradient (Scharr, bilinear) to the nearest crossing of the mid-level on the
       bilinear interpolation of the image (profile sampled every 1/8 pixel, 2.5
       pixels either side), twice (the second time from the first estimate with
       its own gradient).  Where the gradient is too weak the contour's own normal
       is used; a vertex without a crossing keeps its pixel position.  With
       ``method = "integral"`` (the default) two more steps place each vertex by
       the integral of the normalized edge profile over 1.5 pixels either side,
       which removes most of the bias of the linear interpolation on sharp edges
       (``docs/images.md``); ``"crossing"`` stops after the crossings.  For the
       integral steps the crossings are first re-sampled every ``spacing`` pixels
       along the contour (so that the vertices do not depend on which pixels the
       threshold selected), and afterwards the vertices are smoothed along the
       contour by a Gaussian of ``contour_sigma`` pixels (the vertex-to-vertex
       ripple of the edge estimates would otherwise lengthen the contour by about
       0.1-0.3%, which the arc-length resampling turns into a tangential drift of
       the samples).
    6. Canonical orientation: positive shoelace area in pixel coordinates (the
       same sign as in normalized coordinates), keeping the first vertex.

    ``levels = (dark, bright)`` gives the two grey levels when they are known (a
    rendered image) instead of step 2's estimate; ``spacing = None`` keeps one
    vertex per boundary pixel (and no contour smoothing).  Colour images are
    converted to grey (``cv2.cvtColor``, BGR as OpenCV reads them).
    """
    work = _as_grey(image)
    if refine:
        if method not in ("integral", "crossing"):
            raise ImageError(f"expected method 'integral' or 'crossing', got {method!r}")
        placement = method
    else:
        placement = "none"
    points, boundary, threshold, dark, bright, area, dark_target, refined = contour_outline(
        work,
        level=level,
        levels=levels,
        polarity=polarity,
        smooth_sigma=smooth_sigma,
        min_area=min_area,
        min_contrast=min_contrast,
        ambiguity=ambiguity,
        method=placement,
        spacing=spacing,
        contour_sigma=contour_sigma,
    )
    return ContourPixels(
        points=np.asarray(points, dtype=np.float64),
        boundary=np.asarray(boundary, dtype=np.int32),
        threshold=float(threshold),
        dark=float(dark),
        bright=float(bright),
        area=float(area),
        dark_target=bool(dark_target),
        refined=float(refined),
    )


def pixels_to_normalized(
    pixels: npt.ArrayLike,
    camera: Union[CameraFile, CameraIntrinsics, tuple[CameraIntrinsics, int, int]],
) -> Array:
    """Normalized coordinates of pixel points (``cv2.undistortPoints`` with distortion)."""
    pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if isinstance(camera, CameraFile) and camera.distortion is not None:
        cv2 = require_cv2()
        out = cv2.undistortPoints(pts.reshape(-1, 1, 2), camera.matrix, camera.distortion)
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)
    intrinsics = camera if isinstance(camera, CameraIntrinsics) else _camera_tuple(camera)[0]
    return np.asarray(intrinsics.pixels_to_normalized(pts), dtype=np.float64)


def extract_contour(
    image: npt.ArrayLike,
    camera: Union[CameraFile, CameraIntrinsics, tuple[CameraIntrinsics, int, int]],
    n_points: int = 100,
    **options: Any,
) -> Array:
    """The target contour of an image as ``(n_points, 2)`` normalized points.

    :func:`contour_pixels` (``options`` are its keywords), then normalized
    coordinates (:func:`pixels_to_normalized`), the canonical orientation
    (:func:`fsvs.orient_contour`: positive shoelace area) and ``n_points`` points
    uniformly spaced in arc length (:func:`fsvs.resample_contour`, in normalized
    coordinates), starting at the contour's first vertex.  Raises an
    :class:`ImageError` subclass when there is no single, whole target contour.
    """
    found = contour_pixels(image, **options)
    if isinstance(camera, CameraFile) or isinstance(camera, tuple):
        _, width, height = _camera_tuple(camera)
        shape = np.shape(image)[:2]
        if shape != (height, width):
            raise ImageError(
                f"the image is {shape[1]}x{shape[0]} pixels but the camera is {width}x{height}"
            )
    normalized = orient_contour(pixels_to_normalized(found.points, camera))
    return np.asarray(resample_contour(normalized, int(n_points)), dtype=np.float64)


def _closest_on_polyline(points: Array, query: Array) -> tuple[int, float]:
    """Segment index i and parameter u in [0, 1) of the closest point to ``query``."""
    a = points
    b = np.roll(points, -1, axis=0)
    ab = b - a
    length2 = np.sum(ab * ab, axis=1)
    u = np.clip(np.sum((query - a) * ab, axis=1) / np.maximum(length2, 1e-300), 0.0, 1.0)
    distance = np.sum((a + u[:, None] * ab - query) ** 2, axis=1)
    i = int(np.argmin(distance))
    return i, float(u[i])


def anchor_contour(points: npt.ArrayLike, anchor: npt.ArrayLike, n_points: int) -> Array:
    """Resample a closed polyline by arc length starting at its point nearest ``anchor``.

    For measurements against the truth (tests, studies): listing an extracted
    contour from the image of a known target point uses the true correspondence,
    which a camera does not know, so the simulator never does it.
    """
    pts = np.asarray(points, dtype=np.float64)
    i, u = _closest_on_polyline(pts, np.asarray(anchor, dtype=np.float64))
    start = pts[i] + u * (pts[(i + 1) % len(pts)] - pts[i])
    rolled = np.roll(pts, -(i + 1), axis=0)  # pts[i+1], ..., pts[i]
    polyline = np.vstack([start[None, :], rolled])
    return np.asarray(resample_contour(_drop_duplicates(polyline), int(n_points)), dtype=np.float64)


def plane_depths(cMo: npt.ArrayLike, points: npt.ArrayLike) -> Array:
    """Depth Z of the target plane (z = 0 of the object frame) along each image ray.

    ``points``: normalized ``(N, 2)``; the ray of ``(x, y)`` is ``Z*(x, y, 1)``.
    """
    m = np.asarray(cMo, dtype=np.float64)
    normal = m[:3, 2]
    offset = float(normal @ m[:3, 3])
    pts = np.asarray(points, dtype=np.float64)
    rays = np.column_stack([pts, np.ones(len(pts))])
    return np.asarray(offset / (rays @ normal), dtype=np.float64)


def read_image(path: Union[str, Path]) -> npt.NDArray[np.uint8]:
    """A grayscale uint8 image from a file (``cv2.imread``); :class:`ImageReadError` if not."""
    cv2 = require_cv2()
    p = Path(path)
    if not p.is_file():
        raise ImageReadError(p, "no such file")
    image = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise ImageReadError(p, "cannot read the file as an image (PNG, JPEG, TIFF, ...)")
    return np.asarray(image, dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# A correspondence-free law for contours sampled by arc length
# --------------------------------------------------------------------------------------------

# The normal-error law and the contour normals live in the core:
# fsvs.NormalContourIBVS and fsvs.contour_normals (re-exported here).


# --------------------------------------------------------------------------------------------
# One control step from two contours (fsvs velocity / fsvs track)
# --------------------------------------------------------------------------------------------


def check_velocity_method(method: str) -> None:
    """``ValueError`` naming the usable methods unless ``method`` runs from contours."""
    if method in CORRESPONDENCE_LAWS:
        raise ValueError(
            f"method {method!r} needs the point correspondence, which images do not give; "
            f"use one of {', '.join(VELOCITY_METHODS)}"
        )
    if method not in VELOCITY_METHODS:
        raise ValueError(
            f"unknown method {method!r}; expected one of {', '.join(VELOCITY_METHODS)}"
        )


class ContourLaw:
    """One control law on extracted contours, built once for the desired contour.

    ``method`` (:data:`VELOCITY_METHODS`; none needs a point correspondence):

    * ``correspondence-free``: :class:`fsvs.CorrespondenceFreeIBVS` with
      ``subsample=True`` (the shift search, then the point law);
    * ``contour-normal``: :class:`NormalContourIBVS` (the normal error; the law the
      simulator runs from images, stable in a closed loop on arc-length samples);
    * ``straight-line``: :class:`fsvs.StraightLineServo` on the registered contour;
    * ``pbvs``: :class:`fsvs.PBVS` with the pose from the contour registration;
    * ``moments``: :class:`fsvs.MomentsServo` (image moments).

    ``depth``: the desired depth Z* (metres); the target plane is taken
    fronto-parallel at that depth in the desired view (for ``pbvs`` and the
    straight-line servo's plane).  ``model``: for the registering methods, a denser
    sampling of the desired outline to register onto (``fsvs.scenario.REGISTERING_METHODS``).
    The laws keep their state between calls: in a video, the registration starts
    from the last frame's homography.  :meth:`step` returns ``velocity`` (the camera
    screw, m/s and rad/s), ``shift``, ``offset`` (sub-sample, ``None`` where the law
    has none), ``score`` (the affine shift score, ``None`` for the registering and
    moment laws), ``error_rms`` (the law's feature RMS, normalized; ``None`` for
    ``pbvs``) and ``method``.
    """

    def __init__(
        self,
        desired: npt.ArrayLike,
        method: str = "correspondence-free",
        depth: float = 1.0,
        gain: float = 0.5,
        dof: Optional[Sequence[str]] = None,
        model: Optional[npt.ArrayLike] = None,
    ) -> None:
        check_velocity_method(method)
        self.method = method
        d = np.asarray(desired, dtype=np.float64)
        self._law: Any
        if method == "correspondence-free":
            self._law = CorrespondenceFreeIBVS(d, depth, gain=gain, dof=dof, subsample=True)
        elif method == "contour-normal":
            self._law = NormalContourIBVS(d, depth, gain=gain, dof=dof)
        elif method == "straight-line":
            self._law = StraightLineServo(d, depth, gain=gain, dof=dof, model=model)
        elif method == "pbvs":
            plane = (np.array([0.0, 0.0, 1.0]), float(depth))
            self._law = PBVS(gain=gain, dof=dof, plane=plane, desired=d if model is None else model)
        else:
            self._law = MomentsServo(d, depth, gain=gain, dof=dof)

    def step(self, current: npt.ArrayLike) -> dict[str, Any]:
        """One control step for the current contour (see the class docstring)."""
        law = self._law
        if self.method == "pbvs":
            velocity = law.velocity_from_contour(current)
        else:
            velocity = law.velocity(current)
        out: dict[str, Any] = {
            "method": self.method,
            "velocity": [float(v) for v in np.asarray(velocity, dtype=np.float64)],
            "shift": int(getattr(law, "shift", 0)),
            "offset": None,
            "score": None,
            "error_rms": None if self.method == "pbvs" else float(law.error_rms),
        }
        if self.method in ("correspondence-free", "contour-normal"):
            out["offset"] = float(law.offset)
            out["score"] = float(law.score)
        return out


def velocity_from_contours(
    current: npt.ArrayLike,
    desired: npt.ArrayLike,
    method: str = "correspondence-free",
    depth: float = 1.0,
    gain: float = 0.5,
    dof: Optional[Sequence[str]] = None,
) -> dict[str, Any]:
    """One control step between two extracted contours: :class:`ContourLaw` built for
    ``desired`` and stepped once on ``current`` (see it for the methods and the result).
    The correspondence is unknown; ``ibvs`` and ``fourier-ibvs``, which need it, raise a
    ``ValueError`` naming the methods that can run."""
    return ContourLaw(desired, method, depth=depth, gain=gain, dof=dof).step(current)


# --------------------------------------------------------------------------------------------
# The simulator's image sensor (features = "image")
# --------------------------------------------------------------------------------------------

#: From an image, the laws that register the current contour onto the desired one
#: (straight-line, path-following, pbvs from the contour) get both contours sampled at
#: this many times the target's N points (the law itself keeps N desired points): the
#: registration's pose error from 640x480 renders fell from 1.1 mm median / 6.3 mm max
#: at 128 points to 0.19 mm / 0.61 mm at 512 (docs/images.md).
IMAGE_REGISTRATION_FACTOR = 4


class ImageSensor:
    """Renders the scenario's target and extracts its contour (``features = "image"``).

    Built from a scenario (its ``[camera]``, its ``[image]`` table or the
    defaults, and ``[noise] pixel_sigma`` mapped to grey levels by
    :func:`grey_noise_for_pixel_sigma`).  :meth:`measure` returns the extracted
    contour as ``N`` normalized points listed from where the extractor starts
    (no correspondence with the target points) and the depth of the target plane
    along each of their rays.
    """

    def __init__(self, scenario: Scenario) -> None:
        # Rendering, extraction and normalization run in the core: no OpenCV needed.
        from .scenario import ImageSpec

        spec = scenario.image if scenario.image is not None else ImageSpec()
        self.scenario = scenario
        self.spec = spec
        cam = scenario.camera
        self.intrinsics = CameraIntrinsics(cam.fx, cam.fy, cam.cx, cam.cy)
        self.width = cam.width
        self.height = cam.height
        self.n_points = scenario.target.n_points
        contrast = spec.background - spec.foreground
        if scenario.pixel_sigma > 0.0:
            self.noise = grey_noise_for_pixel_sigma(scenario.pixel_sigma, contrast, spec.blur_sigma)
        else:
            self.noise = spec.noise
        #: the known mid-level between the target and the background (grey levels).
        self.level = 0.5 * (spec.foreground + spec.background)
        self.last_image: Optional[npt.NDArray[np.uint8]] = None

    def correspondence_free_law(
        self,
        desired: npt.ArrayLike,
        depth: Union[float, npt.ArrayLike],
        dof: Optional[Sequence[str]] = None,
    ) -> Any:
        """The ``correspondence-free`` law of an image scenario.

        ``[image] error = "normal"`` (default): :class:`NormalContourIBVS`;
        ``"points"``: :class:`fsvs.CorrespondenceFreeIBVS` with ``subsample=True``
        (the 2-D point error, locally unstable on arc-length samples, see
        ``docs/images.md``).
        """
        s = self.scenario
        if self.spec.error == "points":
            return CorrespondenceFreeIBVS(
                desired,
                depth,
                gain=s.gain,
                shift_method=s.shift_method,
                interaction=s.interaction,
                dof=dof,
                subsample=True,
            )
        return NormalContourIBVS(
            desired,
            depth,
            gain=s.gain,
            shift_method=s.shift_method,
            interaction=s.interaction,
            dof=dof,
        )

    def render(
        self, cMo: npt.ArrayLike, contour: npt.ArrayLike, rng: Optional[np.random.Generator]
    ) -> npt.NDArray[np.uint8]:
        """The camera image at ``cMo``; noise only when ``rng`` is given."""
        s = self.spec
        return render_target(
            cMo,
            contour,
            (self.intrinsics, self.width, self.height),
            foreground=s.foreground,
            background=s.background,
            supersample=s.supersample,
            blur_sigma=s.blur_sigma,
            noise=self.noise if rng is not None else 0.0,
            rng=rng,
        )

    def measure(
        self,
        cMo: npt.ArrayLike,
        contour: npt.ArrayLike,
        rng: Optional[np.random.Generator] = None,
    ) -> Array:
        """The extracted outline of the camera image at ``cMo``, normalized ``(M, 2)``.

        As a camera gives it: the sub-pixel polygon from wherever the extractor
        starts it, no correspondence with the target points (:meth:`resampled`
        gives the law's sampling).  Raises an :class:`ImageError` subclass if no
        single whole contour is found.
        """
        image = self.render(cMo, contour, rng if self.noise > 0.0 else None)
        self.last_image = image
        s = self.spec
        found = contour_pixels(
            image,
            polarity="dark" if s.foreground < s.background else "bright",
            smooth_sigma=s.smooth_sigma,
            levels=(s.foreground, s.background),
        )
        normalized = np.asarray(self.intrinsics.pixels_to_normalized(found.points))
        return _drop_duplicates(normalized)

    def resampled(self, outline: npt.ArrayLike, n_points: int) -> Array:
        """``outline`` resampled by arc length from its first point to ``n_points``
        (0: :data:`IMAGE_REGISTRATION_FACTOR` times the target's N, the sampling that
        the registering laws get)."""
        n = n_points if n_points > 0 else IMAGE_REGISTRATION_FACTOR * self.n_points
        return np.asarray(resample_contour(outline, n), dtype=np.float64)
