"""The numpy/OpenCV image pipeline that the Rust core replaced, kept as the tests' reference.

This is the implementation of ``fsvs.imaging`` before the rendering and the contour
extraction moved into the core (``docs/images.md``): supersampled ``cv2.fillPoly``
rendering and the numpy sub-pixel refinement.  ``tests/test_image_core.py`` checks
the core against it.  Not part of the package.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence

import cv2
import numpy as np
import numpy.typing as npt
from fsvs import contour_area, resample_contour
from fsvs.imaging import (
    AmbiguousContourError,
    BorderContactError,
    ContourPixels,
    ImageError,
    NoContourError,
    RenderError,
)

Array = npt.NDArray[np.float64]


def require_cv2() -> Any:
    return cv2


def _as_grey(image: npt.ArrayLike) -> Any:
    img = np.asarray(image)
    if img.ndim != 2:
        raise ImageError(f"expected a grayscale (H, W) image, got {img.shape}")
    return np.ascontiguousarray(img, dtype=np.float32)


#: Outward bias of ``cv2.fillPoly(..., LINE_AA)`` in fine pixels (measured on straight
#: edges over random sub-pixel placements: 0.69 for axis-aligned edges, 0.59 at 45°);
#: the polygon is shrunk by this much before it is filled.
_AA_BIAS = 0.65


def _shrink(poly: Array, distance: float) -> Array:
    """Offset a closed polygon inwards by ``distance`` (mitred vertices)."""
    edges = np.roll(poly, -1, axis=0) - poly
    lengths = np.linalg.norm(edges, axis=1, keepdims=True)
    keep = lengths[:, 0] > 1e-9
    if not np.all(keep):
        poly, edges, lengths = poly[keep], edges[keep], lengths[keep]
    twice_area = float(
        np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    )
    sign = 1.0 if twice_area > 0.0 else -1.0
    outward = sign * np.column_stack([edges[:, 1], -edges[:, 0]]) / lengths  # edge i: v_i -> v_i+1
    before = np.roll(outward, 1, axis=0)  # edge i-1: v_i-1 -> v_i
    cosine = np.sum(before * outward, axis=1, keepdims=True)
    miter = (before + outward) / np.maximum(1.0 + cosine, 0.1)
    return np.asarray(poly - distance * miter, dtype=np.float64)


def _coverage(
    polygons: Sequence[Array], width: int, height: int, supersample: int, antialias: str = "aa"
) -> Any:
    """Fraction of each pixel covered by the union of the polygons (float32, 0..1).

    Each polygon is filled on a ``supersample`` times finer grid of a window around
    it (``cv2.fillPoly``, 8 fractional bits) and averaged over the fine pixels of
    each pixel.  ``antialias = "aa"``: ``LINE_AA`` fill of the polygon shrunk by
    :data:`_AA_BIAS` fine pixels (smooth in the vertex positions); ``"box"``:
    ``LINE_8`` fill with the outline counted half (unbiased on average, but it moves
    in steps of fine pixels).
    """
    cv2 = require_cv2()
    coverage = np.zeros((height, width), dtype=np.float32)
    s = int(supersample)
    for poly in polygons:
        lo = np.floor(poly.min(axis=0)).astype(int) - 2
        hi = np.ceil(poly.max(axis=0)).astype(int) + 3
        x0, y0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
        x1, y1 = min(int(hi[0]), width), min(int(hi[1]), height)
        if x1 <= x0 or y1 <= y0:
            continue  # entirely outside the image
        # Fine-grid coordinates: the centre of fine pixel k of coarse pixel i is at
        # u = i + (k + 0.5)/s - 0.5, so U = s*(u - x0 + 0.5) - 0.5.
        fine_poly = s * (poly - np.array([x0, y0], dtype=np.float64) + 0.5) - 0.5
        shape = ((y1 - y0) * s, (x1 - x0) * s)
        fine = np.zeros(shape, dtype=np.uint8)
        if antialias == "aa":
            shrunk = _shrink(fine_poly, _AA_BIAS)
            points = [np.round(shrunk * 256.0).astype(np.int32).reshape(-1, 1, 2)]
            cv2.fillPoly(fine, points, 255, lineType=cv2.LINE_AA, shift=8)
            scale = 1.0 / (255.0 * s * s)
        elif antialias == "box":
            points = [np.round(fine_poly * 256.0).astype(np.int32).reshape(-1, 1, 2)]
            cv2.fillPoly(fine, points, 2, lineType=cv2.LINE_8, shift=8)
            # fillPoly includes the pixels that the outline passes through: count those
            # half (the outline is drawn with value 1 over the filled value 2).
            cv2.polylines(fine, points, True, 1, thickness=1, lineType=cv2.LINE_8, shift=8)
            scale = 0.5 / (s * s)
        else:
            raise RenderError(f"expected antialias 'aa' or 'box', got {antialias!r}")
        # block mean over the s x s fine pixels of each pixel (INTER_AREA with an integer
        # factor is exactly that)
        block = cv2.resize(
            fine.astype(np.float32), (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA
        ) * np.float32(scale * s * s)
        window = coverage[y0:y1, x0:x1]
        np.maximum(window, block, out=window)  # union (overlapping polygons)
    return coverage


def render_polygons_reference(
    polygons: Sequence[npt.ArrayLike],
    width: int,
    height: int,
    *,
    foreground: float = 50.0,
    background: float = 200.0,
    supersample: int = 8,
    blur_sigma: float = 0.0,
    antialias: str = "aa",
) -> npt.NDArray[np.uint8]:
    """The old renderer: supersampled fillPoly coverage, blur, rounding (no noise)."""
    polys = [np.asarray(p, dtype=np.float64) for p in polygons]
    coverage = _coverage(polys, int(width), int(height), int(supersample), antialias)
    image = np.float32(background) + np.float32(foreground - background) * coverage
    if blur_sigma > 0.0:
        image = cv2.GaussianBlur(image, (0, 0), float(blur_sigma), borderType=cv2.BORDER_REPLICATE)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def _levels(
    work: Any, level: Optional[float], levels: Optional[tuple[float, float]] = None
) -> tuple[float, float, float]:
    """(threshold, dark level, bright level): Otsu's split, medians of the two classes."""
    if levels is not None:
        dark, bright = sorted(float(v) for v in levels)
        return (0.5 * (dark + bright) if level is None else float(level)), dark, bright
    cv2 = require_cv2()
    clipped = np.clip(np.rint(work), 0, 255).astype(np.uint8)
    otsu, _ = cv2.threshold(clipped, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    split = float(otsu) if level is None else float(level)
    low = work[work <= split]
    high = work[work > split]
    if low.size == 0 or high.size == 0:
        raise NoContourError("the image is uniform: no contrast, no contour")
    dark, bright = float(np.median(low)), float(np.median(high))
    threshold = 0.5 * (dark + bright) if level is None else float(level)
    return threshold, dark, bright


def _sample(field: Any, points: Array) -> Array:
    """Bilinear samples of a float32 image at ``points[..., 2]`` (x, y), via cv2.remap."""
    cv2 = require_cv2()
    shape = points.shape[:-1]
    flat = points.reshape(-1, 2).astype(np.float32)
    count = len(flat)
    columns = 1024  # remap needs maps of fewer than 32767 rows and columns
    rows = -(-count // columns)
    padded = np.zeros((rows * columns, 2), dtype=np.float32)
    padded[:count] = flat
    mx = np.ascontiguousarray(padded[:, 0].reshape(rows, columns))
    my = np.ascontiguousarray(padded[:, 1].reshape(rows, columns))
    out = cv2.remap(field, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return np.asarray(out, dtype=np.float64).reshape(-1)[:count].reshape(shape)


def _geometric_normals(points: Array, k: int = 2) -> Array:
    tangent = np.roll(points, -k, axis=0) - np.roll(points, k, axis=0)
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    return np.asarray(normal / np.maximum(length, 1e-12), dtype=np.float64)


def _normals(gx: Any, gy: Any, points: Array, fallback: Array, floor: float) -> Array:
    g = np.stack([_sample(gx, points), _sample(gy, points)], axis=-1)
    norm = np.linalg.norm(g, axis=1, keepdims=True)
    weak = norm[:, 0] < floor
    n = g / np.maximum(norm, 1e-12)
    n[weak] = fallback[weak]
    return np.asarray(n, dtype=np.float64)


def _crossings(
    work: Any, points: Array, normals: Array, threshold: float, half_width: float, step: float
) -> tuple[Array, npt.NDArray[np.bool_]]:
    """Offsets t of the level crossing nearest to 0 along ``points + t*normals``."""
    t = np.arange(-half_width, half_width + 0.5 * step, step)
    line = points[:, None, :] + t[None, :, None] * normals[:, None, :]
    profile = _sample(work, line) - threshold
    a, b = profile[:, :-1], profile[:, 1:]
    change = (a == 0.0) | (a * b < 0.0)
    mid = 0.5 * (t[:-1] + t[1:])
    distance = np.where(change, np.abs(mid)[None, :], np.inf)
    j = np.argmin(distance, axis=1)
    found = np.isfinite(distance[np.arange(len(points)), j])
    pa = a[np.arange(len(points)), j]
    pb = b[np.arange(len(points)), j]
    denominator = np.where(pa == pb, 1.0, pa - pb)
    frac = np.where(pa == pb, 0.0, pa / denominator)
    offset = t[j] + frac * step
    return np.where(found, offset, 0.0), found


def _integral_step(
    work: Any,
    gx: Any,
    gy: Any,
    points: Array,
    usable: npt.NDArray[np.bool_],
    dark: float,
    bright: float,
    floor: float,
    half_width: float = 1.5,
    step: float = 0.125,
) -> Array:
    """Move each point to the edge position given by the integral of the edge profile.

    Along the unit gradient ``n`` (towards the bright side), with
    ``a(t) = (I(p + t*n) - bright)/(dark - bright)`` (1 on the dark side, 0 on the
    bright side), the edge lies at ``t_e = integral of a over [-w, w] - w``: exact
    for a straight edge blurred by any symmetric kernel (the box filter of the
    pixels included) once the window covers the transition, and it averages the
    noise along the normal.  A move of more than half a pixel (another edge in
    the window, a thin part of the shape) is not applied.
    """
    n = _normals(gx, gy, points, np.zeros_like(points), floor)
    strong = np.linalg.norm(n, axis=1) > 0.5
    t = np.arange(-half_width, half_width + 0.5 * step, step)
    line = points[:, None, :] + t[None, :, None] * n[:, None, :]
    a = (_sample(work, line) - bright) / (dark - bright)
    offset = np.sum(0.5 * (a[:, 1:] + a[:, :-1]), axis=1) * step - half_width
    apply = usable & strong & (np.abs(offset) <= 0.5)
    return np.asarray(np.where(apply[:, None], points + offset[:, None] * n, points))


def _smooth_closed(points: Array, sigma: float) -> Array:
    """Gaussian smoothing of a closed polyline along its vertex index (``sigma`` vertices).

    A circular convolution done with the FFT: the contour's low frequencies (its
    shape) are kept, the zigzag that image noise puts between neighbouring
    vertices is removed, so that it does not lengthen the contour.
    """
    n = len(points)
    k = np.fft.fftfreq(n) * n
    gain = np.exp(-0.5 * (2.0 * np.pi * k * sigma / n) ** 2)
    spectrum = np.fft.fft(points[:, 0] + 1j * points[:, 1]) * gain
    smooth = np.fft.ifft(spectrum)
    return np.column_stack([smooth.real, smooth.imag])


def _drop_duplicates(points: Array, tolerance: float = 1e-6) -> Array:
    if len(points) < 2:
        return points
    steps = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
    return points[steps > tolerance]


def contour_pixels_reference(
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
    """The numpy/OpenCV ``fsvs.imaging.contour_pixels`` the core replaced: the same
    steps (documented there and in ``docs/images.md``) with ``cv2.findContours`` for
    the border, numpy for the refinement and a trapezoid every 1/8 pixel for the
    integral steps."""
    cv2 = require_cv2()
    work = _as_grey(image)
    height, width = work.shape
    if method not in ("integral", "crossing"):
        raise ImageError(f"expected method 'integral' or 'crossing', got {method!r}")
    if smooth_sigma < 0.0 or not math.isfinite(smooth_sigma):
        raise ImageError(f"expected smooth_sigma >= 0 (pixels), got {smooth_sigma}")
    if contour_sigma < 0.0 or not math.isfinite(contour_sigma):
        raise ImageError(f"expected contour_sigma >= 0 (pixels), got {contour_sigma}")
    if spacing is not None and not (math.isfinite(spacing) and 0.05 <= spacing <= 10.0):
        raise ImageError(f"expected spacing in [0.05, 10] pixels or None, got {spacing}")
    if smooth_sigma > 0.0:
        work = cv2.GaussianBlur(work, (0, 0), float(smooth_sigma), borderType=cv2.BORDER_REPLICATE)
    threshold, dark, bright = _levels(work, level, levels)
    if bright - dark < min_contrast:
        raise NoContourError(
            f"no contrast: the two grey-level classes differ by {bright - dark:.1f} "
            f"< {min_contrast:g} grey levels"
        )
    if polarity not in ("auto", "dark", "bright"):
        raise ImageError(f"expected polarity 'auto', 'dark' or 'bright', got {polarity!r}")
    if polarity == "auto":
        border = np.concatenate([work[0], work[-1], work[1:-1, 0], work[1:-1, -1]])
        dark_target = bool(np.mean(border > threshold) >= 0.5)
    else:
        dark_target = polarity == "dark"
    mask = ((work < threshold) if dark_target else (work > threshold)).astype(np.uint8)
    found = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    contours = found[-2]
    candidates = []
    for c in contours:
        area = float(cv2.contourArea(c)) + 0.5 * float(cv2.arcLength(c, True)) + 1.0
        # (the contour runs through the centres of the boundary pixels; adding half its
        # perimeter and one pixel approximates the pixel count of the region)
        if area >= min_area and len(c) >= 4:
            candidates.append((area, c))
    what = "dark" if dark_target else "bright"
    if not candidates:
        raise NoContourError(
            f"no {what} region of at least {min_area:g} pixels at the mid-level "
            f"{threshold:.1f} (levels {dark:.1f} / {bright:.1f})"
        )
    candidates.sort(key=lambda item: -item[0])
    best_area, best = candidates[0]
    if len(candidates) > 1 and candidates[1][0] >= ambiguity * best_area:
        raise AmbiguousContourError(
            f"{sum(1 for a, _ in candidates if a >= ambiguity * best_area)} {what} regions of "
            f"nearly the same area ({best_area:.0f} and {candidates[1][0]:.0f} pixels): "
            "cannot tell which one is the target"
        )
    boundary = best.reshape(-1, 2).astype(np.int32)
    touching = (
        (boundary[:, 0] <= 0)
        | (boundary[:, 1] <= 0)
        | (boundary[:, 0] >= width - 1)
        | (boundary[:, 1] >= height - 1)
    )
    if np.any(touching):
        raise BorderContactError(
            f"the target contour touches the image border at {int(np.sum(touching))} pixel(s): "
            "it is cut by the image edge"
        )
    pts = boundary.astype(np.float64)
    refined_fraction = 0.0
    if refine:
        gx = cv2.Scharr(work, cv2.CV_32F, 1, 0) / 32.0
        gy = cv2.Scharr(work, cv2.CV_32F, 0, 1) / 32.0
        floor = 0.02 * (bright - dark)
        fallback = _geometric_normals(pts)
        n1 = _normals(gx, gy, pts, fallback, floor)
        t1, ok1 = _crossings(work, pts, n1, threshold, 2.5, 0.125)
        first = pts + t1[:, None] * n1
        n2 = _normals(gx, gy, first, n1, floor)
        t2, ok2 = _crossings(work, first, n2, threshold, 1.0, 0.125)
        second = first + t2[:, None] * n2
        ok = ok1 & ok2
        pts = np.where(ok[:, None], second, np.where(ok1[:, None], first, pts))
        refined_fraction = float(np.mean(ok))
        if method == "integral":
            usable = ok
            if spacing is not None:
                # Re-sample the iso-line at uniform arc length so that the vertices do
                # not depend on which pixels the threshold happened to select.
                kept = _drop_duplicates(pts[ok] if np.sum(ok) >= 8 else pts)
                perimeter = float(np.sum(np.linalg.norm(kept - np.roll(kept, 1, axis=0), axis=1)))
                count = max(8, int(round(perimeter / float(spacing))))
                pts = np.asarray(resample_contour(kept, count), dtype=np.float64)
                usable = np.ones(len(pts), dtype=bool)
            for _ in range(2):
                pts = _integral_step(work, gx, gy, pts, usable, dark, bright, floor)
            if contour_sigma > 0.0 and spacing is not None:
                pts = _smooth_closed(pts, float(contour_sigma) / float(spacing))
    pts = _drop_duplicates(pts)
    if len(pts) < 8:
        raise NoContourError(f"the target contour has only {len(pts)} distinct points")
    try:
        area = contour_area(pts)
    except ValueError as err:
        raise NoContourError(f"the target contour is degenerate: {err}") from None
    if area < 0.0:  # reverse, keeping the first vertex: [p0, p_{M-1}, ..., p1]
        pts = np.concatenate([pts[:1], pts[:0:-1]])
        boundary = np.concatenate([boundary[:1], boundary[:0:-1]])
    return ContourPixels(
        points=pts,
        boundary=boundary,
        threshold=threshold,
        dark=dark,
        bright=bright,
        area=best_area,
        dark_target=dark_target,
        refined=refined_fraction,
    )
