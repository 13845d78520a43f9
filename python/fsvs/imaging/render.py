"""Rendering: anti-aliased grayscale images of planar targets (the core's rasterizer).

Pixels ``u = fx*x + cx``, ``v = fy*y + cy`` with the centre of pixel ``(i, j)`` at
``u = i, v = j`` (``docs/conventions.md``); images are ``(height, width)`` uint8.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    MAX_RENDER_PIXELS,
    CameraIntrinsics,
    RenderError,
    distorted_pixels,
    project_points,
)
from .._fsvs import render_polygons as _render_polygons
from .camera_file import CameraFile, camera_tuple

Array = npt.NDArray[np.float64]


#: Default grey levels of the rendered target and background (a dark target).
DEFAULT_FOREGROUND = 50.0
DEFAULT_BACKGROUND = 200.0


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
    intrinsics, width, height = camera_tuple(camera)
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
