"""Contour extraction: the target's outer contour from an image, at sub-pixel precision.

:func:`contour_pixels` runs the core's :func:`fsvs.contour_outline` (pixels
``(M, 2)``, ``u = i`` at the centre of column ``i``); :func:`extract_contour`
converts to normalized coordinates (undistorted when the camera has lens
distortion), orients and resamples to N points by arc length.  See
``docs/images.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    CameraIntrinsics,
    ImageError,
    contour_outline,
    orient_contour,
    resample_contour,
)
from .camera_file import CameraFile, camera_tuple, require_cv2

Array = npt.NDArray[np.float64]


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


def drop_duplicates(points: Array, tolerance: float = 1e-6) -> Array:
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
       pixels either side); with ``method = "crossing"`` or ``spacing = None`` a
       second time (from the first estimate with its own gradient).  Where the
       gradient is too weak the contour's own normal is used; a vertex without a
       crossing keeps its pixel position.  With ``method = "integral"`` (the
       default) one more step places each vertex by the integral of the
       normalized edge profile over 1.5 pixels either side, divided by the
       profile's drop across that window (a Newton step: 1 on a sharp edge), which
       removes most of the bias of the linear interpolation on sharp edges
       (``docs/images.md``); ``"crossing"`` stops after the crossings.  For the
       integral step the crossings are first re-sampled every ``spacing`` pixels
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
    intrinsics = camera if isinstance(camera, CameraIntrinsics) else camera_tuple(camera)[0]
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
        _, width, height = camera_tuple(camera)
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
    return np.asarray(resample_contour(drop_duplicates(polyline), int(n_points)), dtype=np.float64)
