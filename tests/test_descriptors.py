"""Fourier descriptors, resampling, area/centroid/orientation and fractional shifts.

Every expected value is computed here with numpy (naive DFT, shoelace, np.interp
along the polyline, the analytic band-limited curve), never with fsvs.
"""

from __future__ import annotations

import math

import fsvs
import numpy as np
import pytest
from conftest import shoelace, signed_frequencies
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

SETTINGS = settings(max_examples=40, deadline=None, database=None)

finite = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)


def point_arrays(min_n: int = 8, max_n: int = 48):
    return st.integers(min_n, max_n).flatmap(
        lambda n: hnp.arrays(np.float64, (n, 2), elements=finite)
    )


@st.composite
def star_polygons(draw, min_n: int = 8, max_n: int = 40):
    """A simple (star-shaped) polygon: sorted random angles, random radii, random offset."""
    n = draw(st.integers(min_n, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # jittered, strictly increasing angles: a simple star-shaped polygon
    angles = 2 * np.pi * (np.arange(n) + rng.uniform(0.1, 0.9, n)) / n
    radii = rng.uniform(0.3, 1.0, n)
    scale = draw(st.sampled_from([1e-3, 1.0, 50.0]))
    offset = rng.uniform(-3.0, 3.0, 2) * scale
    return scale * np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]) + offset


def naive_dft_loop(points: np.ndarray) -> np.ndarray:
    """Z_k = sum_n z_n exp(-2 pi i k n / N), explicit double loop."""
    n = len(points)
    z = [complex(x, y) for x, y in points]
    out = np.zeros(n, dtype=complex)
    for k in range(n):
        acc = 0j
        for j in range(n):
            acc += z[j] * complex(
                math.cos(-2 * math.pi * k * j / n), math.sin(-2 * math.pi * k * j / n)
            )
        out[k] = acc
    return out


def dft_matrix(n: int) -> np.ndarray:
    k = np.arange(n)
    return np.exp(-2j * np.pi * np.outer(k, k) / n)


# --------------------------------------------------------------------------
# descriptors


@SETTINGS
@given(point_arrays())
def test_descriptors_equal_naive_dft_and_numpy_fft(points):
    got = fsvs.fourier_descriptors(points)
    n = len(points)
    z = points[:, 0] + 1j * points[:, 1]
    scale = max(1.0, float(np.abs(z).sum()))
    assert got.shape == (n,)
    assert got.dtype == np.complex128
    np.testing.assert_allclose(got, naive_dft_loop(points), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(got, dft_matrix(n) @ z, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(got, np.fft.fft(z), rtol=0, atol=1e-12 * scale)


def test_descriptors_accept_opencv_shape_and_lists():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(17, 2))
    expected = np.fft.fft(pts[:, 0] + 1j * pts[:, 1])
    np.testing.assert_allclose(fsvs.fourier_descriptors(pts[:, None, :]), expected, atol=1e-12)
    np.testing.assert_allclose(fsvs.fourier_descriptors(pts.tolist()), expected, atol=1e-12)
    np.testing.assert_allclose(
        fsvs.fourier_descriptors(pts.astype(np.float32)),
        np.fft.fft(pts.astype(np.float32).astype(float) @ np.array([1, 1j])),
        atol=1e-5,
    )


@SETTINGS
@given(point_arrays())
def test_inverse_descriptors_round_trip(points):
    n = len(points)
    z = points[:, 0] + 1j * points[:, 1]
    back = fsvs.inverse_fourier_descriptors(np.fft.fft(z))
    assert back.shape == (n, 2)
    np.testing.assert_allclose(back, points, atol=1e-12 * max(1.0, np.abs(z).max()))
    # the inverse is the numpy inverse DFT with the 1/N factor
    spec = np.fft.fft(z) * np.exp(1j * np.arange(n))
    inv = np.conj(dft_matrix(n)) @ spec / n
    np.testing.assert_allclose(
        fsvs.inverse_fourier_descriptors(spec),
        np.column_stack([inv.real, inv.imag]),
        atol=1e-12 * max(1.0, np.abs(spec).max()),
    )
    # and descriptors of the inverse give the spectrum back
    np.testing.assert_allclose(
        fsvs.fourier_descriptors(fsvs.inverse_fourier_descriptors(spec)),
        spec,
        atol=1e-11 * max(1.0, np.abs(spec).max()),
    )


# --------------------------------------------------------------------------
# resampling


def closed_polyline_interp(points: np.ndarray, n: int) -> np.ndarray:
    """n points at arc lengths j * P / n along the closed polyline, by np.interp."""
    closed = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    s = np.arange(n) * cum[-1] / n
    return np.column_stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])])


def arc_length_parameter(points: np.ndarray, query: np.ndarray) -> tuple:
    """Arc length of each query point along the closed polyline, and its distance to it."""
    closed = np.vstack([points, points[:1]])
    a, b = closed[:-1], closed[1:]
    seg = np.linalg.norm(b - a, axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    params, dists = [], []
    for q in query:
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.maximum(seg**2, 1e-300), 0.0, 1.0)
        proj = a + t[:, None] * ab
        d = np.linalg.norm(proj - q, axis=1)
        i = int(np.argmin(d))
        params.append(cum[i] + t[i] * seg[i])
        dists.append(d[i])
    return np.array(params), np.array(dists), cum[-1]


@SETTINGS
@given(star_polygons(), st.integers(8, 120))
def test_resample_uniform_arc_length(poly, n):
    out = fsvs.resample_contour(poly, n)
    extent = float(np.ptp(poly, axis=0).max())
    assert out.shape == (n, 2)
    # starts at points[0]
    np.testing.assert_allclose(out[0], poly[0], rtol=0, atol=1e-12 * extent)
    # every point lies on the polyline, consecutive points are P/n apart along it
    params, dists, perimeter = arc_length_parameter(poly, out)
    assert dists.max() <= 1e-9 * extent
    spacing = np.diff(np.r_[params, perimeter])
    np.testing.assert_allclose(spacing, perimeter / n, rtol=0, atol=1e-9 * perimeter)
    # and they are exactly the np.interp points
    np.testing.assert_allclose(out, closed_polyline_interp(poly, n), rtol=0, atol=1e-9 * extent)


@st.composite
def equilateral_polygons(draw):
    """A convex equilateral polygon: edges of equal length in sorted directions theta, theta+pi."""
    m = draw(st.integers(4, 10))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    half = np.sort(rng.uniform(0.0, np.pi, m))
    half = half[0] + np.cumsum(np.r_[0.0, np.maximum(np.diff(half), 0.05)])
    half = half[half < half[0] + np.pi - 0.05]
    dirs = np.r_[half, half + np.pi]
    length = draw(st.sampled_from([0.01, 1.0, 30.0]))
    steps = length * np.column_stack([np.cos(dirs), np.sin(dirs)])
    start = rng.uniform(-1, 1, 2)
    return start + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)[:-1]]), length


@SETTINGS
@given(equilateral_polygons(), st.integers(1, 5))
def test_equilateral_polygon_is_a_fixed_point(poly_len, k):
    poly, length = poly_len
    m = len(poly)
    edges = np.linalg.norm(np.diff(np.vstack([poly, poly[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(edges, length, rtol=1e-12)
    if m >= 8:
        np.testing.assert_allclose(fsvs.resample_contour(poly, m), poly, atol=1e-9 * length)
    # k-fold subdivision keeps every vertex; resampling back gives the polygon
    n_fine = k * m
    if n_fine >= 8:
        fine = fsvs.resample_contour(np.vstack(_subdivide(poly, 8)), n_fine)
        np.testing.assert_allclose(fine[::k], poly, atol=1e-9 * length)


def _subdivide(poly: np.ndarray, parts: int) -> list:
    nxt = np.roll(poly, -1, axis=0)
    t = np.arange(parts)[:, None] / parts
    return [p + t * (q - p) for p, q in zip(poly, nxt)]


def test_regular_polygon_fixed_point():
    for n in (8, 9, 24, 101):
        t = 2 * np.pi * np.arange(n) / n + 0.3
        poly = np.column_stack([2.0 + np.cos(t), -1.0 + np.sin(t)])
        np.testing.assert_allclose(fsvs.resample_contour(poly, n), poly, atol=1e-12)
        # the (N, 1, 2) OpenCV shape is accepted
        np.testing.assert_allclose(fsvs.resample_contour(poly[:, None, :], n), poly, atol=1e-12)


def test_resample_square_hits_corners():
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    poly = np.vstack(_subdivide(corners, 3))
    out = fsvs.resample_contour(poly, 8)
    expected = np.array(
        [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1], [0.5, 1], [0, 1], [0, 0.5]], dtype=float
    )
    np.testing.assert_allclose(out, expected, atol=1e-12)


# --------------------------------------------------------------------------
# area, orientation, centroid


@SETTINGS
@given(star_polygons())
def test_area_is_shoelace_and_flips_sign(poly):
    a = fsvs.contour_area(poly)
    expected = shoelace(poly)
    assert expected > 0  # sorted angles: counter-clockwise in (x, y)
    assert a == pytest.approx(expected, rel=1e-9)
    assert fsvs.contour_area(poly[::-1]) == pytest.approx(-expected, rel=1e-9)
    # independent of the starting point
    assert fsvs.contour_area(np.roll(poly, 3, axis=0)) == pytest.approx(expected, rel=1e-9)


@SETTINGS
@given(star_polygons(), st.booleans())
def test_orient_contour(poly, reverse):
    src = poly[::-1].copy() if reverse else poly
    out = fsvs.orient_contour(src)
    assert out.shape == src.shape
    assert shoelace(out) > 0
    np.testing.assert_array_equal(out[0], src[0])
    if shoelace(src) > 0:
        np.testing.assert_array_equal(out, src)
    else:
        np.testing.assert_array_equal(out, np.roll(src[::-1], 1, axis=0))


def polygon_centroid(points: np.ndarray) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    a = 0.5 * cross.sum()
    return np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / (6.0 * a)


@SETTINGS
@given(star_polygons())
def test_centroid_is_polygon_centroid(poly):
    extent = float(np.ptp(poly, axis=0).max())
    c = fsvs.contour_centroid(poly)
    assert c.shape == (2,)
    np.testing.assert_allclose(c, polygon_centroid(poly), rtol=0, atol=1e-9 * extent)
    np.testing.assert_allclose(fsvs.contour_centroid(poly[::-1]), c, rtol=0, atol=1e-9 * extent)


def test_centroid_is_the_area_centroid_not_the_vertex_mean():
    # unit square with 20 extra vertices crowded on the bottom edge
    bottom = np.column_stack([np.linspace(0.0, 1.0, 22), np.zeros(22)])
    poly = np.vstack([bottom, [[1.0, 1.0], [0.0, 1.0]]])
    np.testing.assert_allclose(fsvs.contour_centroid(poly), [0.5, 0.5], atol=1e-12)
    assert abs(poly.mean(axis=0)[1] - 0.5) > 0.3


# --------------------------------------------------------------------------
# fractional shift


@SETTINGS
@given(point_arrays(), st.integers(-200, 200))
def test_fractional_shift_by_integer_is_roll(points, k):
    out = fsvs.fractional_shift(points, float(k))
    scale = max(1.0, float(np.abs(points).max()))
    np.testing.assert_allclose(out, np.roll(points, -k, axis=0), rtol=0, atol=1e-11 * scale)


@st.composite
def bandlimited(draw):
    n = draw(st.integers(8, 96))
    h = draw(st.integers(1, (n - 1) // 2))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    coefs = (rng.normal(size=2 * h + 1) + 1j * rng.normal(size=2 * h + 1)) / (
        1 + np.abs(np.arange(-h, h + 1))
    )
    return n, h, coefs


def analytic_curve(coefs: np.ndarray, h: int, n: int, t: np.ndarray) -> np.ndarray:
    """z(t) = sum_{k=-h..h} c_k exp(2 pi i k t / n): the band-limited curve at real t."""
    k = np.arange(-h, h + 1)
    z = np.exp(2j * np.pi * np.outer(t, k) / n) @ coefs
    return np.column_stack([z.real, z.imag])


@SETTINGS
@given(bandlimited(), st.floats(-3.0, 3.0))
def test_fractional_shift_of_bandlimited_contour_is_the_analytic_curve(blc, delta):
    n, h, coefs = blc
    m = np.arange(n, dtype=float)
    points = analytic_curve(coefs, h, n, m)
    out = fsvs.fractional_shift(points, delta)
    scale = float(np.abs(coefs).sum())
    np.testing.assert_allclose(out, analytic_curve(coefs, h, n, m + delta), atol=1e-12 * scale * n)
    # shifting back returns the samples
    np.testing.assert_allclose(fsvs.fractional_shift(out, -delta), points, atol=1e-12 * scale * n)


@SETTINGS
@given(st.integers(4, 48).map(lambda k: 2 * k), st.floats(-1.0, 1.0))
def test_fractional_shift_interpolates_x_and_y_as_real_signals(n, delta):
    """Even N: the Nyquist bin is split symmetrically (cos(pi t)), x and y stay real-interpolated.

    the literal ramp e^{2 pi i k delta/N} with k = +N/2 would mix x into
    y at the Nyquist bin; the core (correctly) interpolates each real coordinate.
    """
    rng = np.random.default_rng(n)
    x, y = rng.normal(size=n), rng.normal(size=n)
    out = fsvs.fractional_shift(np.column_stack([x, y]), delta)

    def real_interp(v: np.ndarray, t: np.ndarray) -> np.ndarray:
        spec = np.fft.fft(v)
        k = signed_frequencies(n)
        terms = spec[None, :] * np.exp(2j * np.pi * np.outer(t, k) / n)
        nyq = n // 2
        terms[:, nyq] = spec[nyq] * np.cos(np.pi * t)
        return terms.sum(axis=1).real / n

    t = np.arange(n) + delta
    np.testing.assert_allclose(out[:, 0], real_interp(x, t), atol=1e-10)
    np.testing.assert_allclose(out[:, 1], real_interp(y, t), atol=1e-10)


# --------------------------------------------------------------------------
# algebraic properties


@SETTINGS
@given(
    st.integers(8, 64).flatmap(
        lambda n: st.tuples(
            hnp.arrays(np.float64, (n, 2), elements=finite),
            hnp.arrays(np.float64, (n, 2), elements=finite),
        )
    ),
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
)
def test_descriptors_are_linear(pair, a, b):
    """F(a*p + b*q) = a*F(p) + b*F(q) (real a, b), and a translation only moves Z_0."""
    p, q = pair
    n = len(p)
    fp, fq = fsvs.fourier_descriptors(p), fsvs.fourier_descriptors(q)
    scale = 1.0 + np.abs(fp).max() + np.abs(fq).max()
    got = fsvs.fourier_descriptors(a * p + b * q)
    np.testing.assert_allclose(got, a * fp + b * fq, rtol=0, atol=1e-12 * scale * n)
    shifted = fsvs.fourier_descriptors(p + [a, b])
    np.testing.assert_allclose(shifted[1:], fp[1:], rtol=0, atol=1e-12 * scale * n)
    assert shifted[0] == pytest.approx(fp[0] + n * complex(a, b), abs=1e-12 * scale * n)
    # multiplying by i (a 90-degree rotation of the plane) multiplies every descriptor by i
    rot = np.column_stack([-p[:, 1], p[:, 0]])
    np.testing.assert_allclose(fsvs.fourier_descriptors(rot), 1j * fp, atol=1e-12 * scale * n)


@SETTINGS
@given(equilateral_polygons(), st.integers(2, 6))
def test_resampling_is_idempotent_on_uniformly_spaced_polylines(poly_len, k):
    """On an equilateral closed polyline (uniformly spaced points), resampling to k times
    as many points gives a uniformly spaced polyline again, so resample o resample =
    resample; every k-th point is a vertex."""
    poly, length = poly_len
    n = k * len(poly)
    once = fsvs.resample_contour(poly, n)
    chords = np.linalg.norm(np.roll(once, -1, axis=0) - once, axis=1)
    np.testing.assert_allclose(chords, length / k, rtol=1e-9)
    np.testing.assert_allclose(once[::k], poly, rtol=0, atol=1e-9 * length)
    twice = fsvs.resample_contour(once, n)
    np.testing.assert_allclose(twice, once, rtol=0, atol=1e-9 * length)
    np.testing.assert_allclose(fsvs.resample_contour(twice, n), once, rtol=0, atol=1e-9 * length)


@SETTINGS
@given(
    st.integers(8, 200),
    st.sampled_from([1e-6, 1.0, 1e4]),
    st.floats(-math.pi, math.pi),
    st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0)),
)
def test_resampling_a_regular_polygon_is_the_identity(n, radius, phase, centre):
    k = np.arange(n)
    t = phase + 2 * np.pi * k / n
    poly = radius * (np.column_stack([np.cos(t), np.sin(t)]) + centre)
    once = fsvs.resample_contour(poly, n)
    scale = radius * (1.0 + np.abs(centre).max())
    np.testing.assert_allclose(once, poly, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(fsvs.resample_contour(once, n), once, rtol=0, atol=1e-9 * scale)
