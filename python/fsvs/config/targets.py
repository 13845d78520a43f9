"""Planar target contours in the target plane z = 0 (object frame, metres).

Every function returns an ``(N, 2)`` float64 array of ``(X, Y)`` object
coordinates, one row per contour point, ordered so that the shoelace area is
**positive** in object coordinates.  A camera in front of the target with the
identity orientation (``cMo = [R = I, t = (0, 0, d)]``, camera z forward, y
down) sees ``x = X/d, y = Y/d``, so the projected contour has positive shoelace
area in normalized image coordinates too (on the screen, with y pointing down,
that is a clockwise traversal).  The check uses :func:`fsvs.contour_area`.

Sampling: the smooth shapes (circle, ellipse, flower, blob) are sampled
uniformly in their parameter angle ``theta_n = 2*pi*n/N`` starting at
``theta = 0`` (the +X axis), exact points of the analytic curve.  The polygons
(rectangle, star, points) are oriented with :func:`fsvs.orient_contour` and
resampled uniformly by arc length with :func:`fsvs.resample_contour`, starting
at their first vertex (edges are first split into equal parts when the polygon
has fewer than 8 vertices, as the core needs 8 points; the polyline is the same).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from .._fsvs import contour_area, orient_contour, resample_contour
from .limits import MIN_CONTOUR_POINTS, MIN_POINT_FEATURES

if TYPE_CHECKING:
    from .model import Target

__all__ = [
    "TargetError",
    "blob",
    "circle",
    "ellipse",
    "flower",
    "make_target",
    "object_points",
    "polygon",
    "rectangle",
    "star",
]

Array = npt.NDArray[np.float64]


class TargetError(ValueError):
    """A target cannot be built; ``key`` names the target key at fault (e.g. ``"seed"``)."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        super().__init__(reason)


def _angles(n_points: int) -> Array:
    return 2.0 * np.pi * np.arange(n_points, dtype=np.float64) / n_points


def _check_n(n_points: int) -> None:
    if n_points < MIN_POINT_FEATURES:
        raise TargetError(
            "n_points", f"expected at least {MIN_POINT_FEATURES} points, got {n_points}"
        )


def _polar(n_points: int, radius: Array) -> Array:
    theta = _angles(n_points)
    return np.column_stack([radius * np.cos(theta), radius * np.sin(theta)])


def circle(n_points: int, size: float) -> Array:
    """Circle of radius ``size`` (metres), centred on the origin."""
    _check_n(n_points)
    return _polar(n_points, np.full(n_points, float(size)))


def ellipse(n_points: int, size: float, aspect: float = 0.6) -> Array:
    """Ellipse with semi-major axis ``size`` along X and semi-minor ``aspect*size`` along Y."""
    _check_n(n_points)
    theta = _angles(n_points)
    return np.column_stack([size * np.cos(theta), aspect * size * np.sin(theta)])


def _subdivide(poly: Array, minimum: int) -> Array:
    """Split every edge of a closed polygon into ``k`` equal parts so that it has at
    least ``minimum`` vertices (the same polyline; the core's contour functions need
    at least :data:`~fsvs.config.limits.MIN_CONTOUR_POINTS` points)."""
    k = -(-minimum // len(poly))  # ceil
    if k <= 1:
        return poly
    following = np.roll(poly, -1, axis=0)
    t = np.arange(k, dtype=np.float64)[None, :, None] / k
    return (poly[:, None, :] + t * (following - poly)[:, None, :]).reshape(-1, 2)


def polygon(vertices: npt.ArrayLike, n_points: int) -> Array:
    """A closed polygon (metres) resampled by arc length to ``n_points``.

    The polygon is closed implicitly (last vertex back to the first).  If its
    shoelace area is negative the vertex order is reversed with
    :func:`fsvs.orient_contour`, keeping the first vertex first, so the result
    starts at ``vertices[0]``; then :func:`fsvs.resample_contour` spaces the
    points uniformly in arc length.
    """
    _check_n(n_points)
    poly = np.asarray(vertices, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
        raise TargetError("points", f"expected an (M >= 3, 2) polygon, got shape {poly.shape}")
    if not np.all(np.isfinite(poly)):
        raise TargetError("points", "the polygon has non-finite vertices")
    dense = _subdivide(poly, MIN_CONTOUR_POINTS)
    scale = float(np.max(np.abs(poly - poly.mean(axis=0)))) or 1.0
    try:
        area = contour_area(dense)
    except ValueError:
        area = 0.0
    if not abs(area) > 1e-12 * scale * scale:
        raise TargetError("points", "the polygon has zero area")
    try:
        oriented = orient_contour(dense)
        return np.ascontiguousarray(resample_contour(oriented, n_points), dtype=np.float64)
    except ValueError as err:
        raise TargetError("points", f"invalid polygon: {err}") from None


def rectangle(n_points: int, size: float, aspect: float = 0.6) -> Array:
    """Rectangle of half-width ``size`` (X) and half-height ``aspect*size`` (Y).

    Starts at the corner ``(size, -aspect*size)`` (top right in a fronto-parallel
    image, y down) and runs along the edge ``X = size`` first; resampled by arc
    length, so the corners are sample points only when the spacing hits them.
    """
    a, b = float(size), float(aspect) * float(size)
    corners = [[a, -b], [a, b], [-a, b], [-a, -b]]
    return polygon(corners, n_points)


def star(n_points: int, size: float, petals: int = 5, inner: float = 0.5) -> Array:
    """Star polygon: ``petals`` outer vertices at radius ``size``, inner ones at ``inner*size``.

    The first outer vertex is on the +X axis; resampled by arc length from it.
    """
    if petals < 2:
        raise TargetError("petals", f"expected at least 2 petals, got {petals}")
    k = np.arange(2 * petals)
    radius = np.where(k % 2 == 0, float(size), float(inner) * float(size))
    phi = np.pi * k / petals
    return polygon(np.column_stack([radius * np.cos(phi), radius * np.sin(phi)]), n_points)


def flower(n_points: int, size: float, petals: int = 5, amplitude: float = 0.3) -> Array:
    """Flower ``r(theta) = size*(1 + amplitude*cos(petals*theta))``, uniform in theta."""
    _check_n(n_points)
    if not 0.0 <= amplitude < 1.0:
        raise TargetError("amplitude", f"expected an amplitude in [0, 1), got {amplitude}")
    theta = _angles(n_points)
    return _polar(n_points, size * (1.0 + amplitude * np.cos(petals * theta)))


def blob_coefficients(seed: int) -> tuple[Array, Array]:
    """The blob's harmonic coefficients ``(a_h, b_h)`` for ``h = 2..6``.

    Drawn from ``numpy.random.default_rng(seed)``: first the five ``a_h``, then the
    five ``b_h``, each ``Normal(0, (0.25/h)^2)``.
    """
    rng = np.random.default_rng(seed)
    sigma = 0.25 / np.arange(2, 7, dtype=np.float64)
    a = rng.normal(0.0, sigma)
    b = rng.normal(0.0, sigma)
    return a, b


def blob(n_points: int, size: float, seed: int = 0) -> Array:
    """Random smooth blob ``r(theta) = size*(1 + sum_h a_h cos(h theta) + b_h sin(h theta))``.

    ``h = 2..6`` (see :func:`blob_coefficients`), sampled uniformly in theta.
    Raises :class:`TargetError` (key ``seed``) if the radius is not positive
    everywhere (at least 5% of ``size``), which would not be a simple contour.
    """
    _check_n(n_points)
    a, b = blob_coefficients(seed)
    theta = _angles(n_points)
    h = np.arange(2, 7, dtype=np.float64)
    ripple = np.cos(np.outer(theta, h)) @ a + np.sin(np.outer(theta, h)) @ b
    radius = size * (1.0 + ripple)
    if float(radius.min()) < 0.05 * size:
        raise TargetError(
            "seed", f"blob seed {seed} gives a radius below 5% of size; choose another seed"
        )
    return _polar(n_points, radius)


def make_target(target: Target) -> Array:
    """The ``(N, 2)`` contour (metres, object plane z = 0) described by a scenario target."""
    shape = target.shape
    n = target.n_points
    if shape == "circle":
        contour = circle(n, target.size)
    elif shape == "ellipse":
        contour = ellipse(n, target.size, target.aspect)
    elif shape == "rectangle":
        contour = rectangle(n, target.size, target.aspect)
    elif shape == "star":
        contour = star(n, target.size, target.petals, target.inner)
    elif shape == "flower":
        contour = flower(n, target.size, target.petals, target.amplitude)
    elif shape == "blob":
        contour = blob(n, target.size, target.seed)
    elif shape == "points":
        if target.points is None:
            raise TargetError("points", "shape 'points' needs target.points")
        contour = polygon(target.points, n)
    else:
        raise TargetError("shape", f"unknown shape '{shape}'")
    try:
        area = contour_area(contour)
    except ValueError as err:  # the core's rule: e.g. an area that overflows or underflows
        raise TargetError("points" if shape == "points" else "size", str(err)) from None
    if not area > 0.0:
        raise TargetError("shape", "the contour does not have a positive area")
    return contour


def object_points(contour: npt.ArrayLike) -> Array:
    """Lift an ``(N, 2)`` target-plane contour to ``(N, 3)`` object points with Z = 0."""
    xy = np.asarray(contour, dtype=np.float64)
    return np.column_stack([xy, np.zeros(len(xy))])
