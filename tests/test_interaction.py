"""The point interaction matrix and the pseudo-inverse.

L is checked against the docs/conventions.md formula written out here, and against a
finite-difference derivative of the projection under a small camera motion,
with the simulator convention P_c' = exp(v dt)^-1 P_c and our own SE(3)
exponential (a truncated matrix-exponential series). pseudo_inverse is checked
against numpy.linalg.pinv.
"""

from __future__ import annotations

import fsvs
import numpy as np
import pytest
from conftest import (
    expm_series,
    interaction_formula,
    project,
    rigid_inverse,
    se3_exp_series,
    skew,
    transform,
)
from hypothesis import given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=40, deadline=None, database=None)
seeds = st.integers(0, 2**32 - 1)


@SETTINGS
@given(seeds, st.integers(1, 40), st.booleans())
def test_interaction_matrix_is_the_design_formula(seed, n, per_point):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.8, 0.8, (n, 2))
    depth = rng.uniform(0.2, 5.0, n) if per_point else float(rng.uniform(0.2, 5.0))
    got = fsvs.interaction_matrix(pts, depth)
    assert got.shape == (2 * n, 6)
    np.testing.assert_allclose(got, interaction_formula(pts, depth), rtol=1e-14, atol=1e-15)


def test_interaction_matrix_rows_are_interleaved():
    pts = np.array([[0.1, -0.2], [0.3, 0.4]])
    lmat = fsvs.interaction_matrix(pts, np.array([2.0, 4.0]))
    # row 0 is x0, row 1 is y0, row 2 is x1, row 3 is y1
    np.testing.assert_allclose(lmat[0], [-0.5, 0, 0.05, -0.02, -1.01, -0.2])
    np.testing.assert_allclose(lmat[1], [0, -0.5, -0.1, 1.04, 0.02, -0.1])
    np.testing.assert_allclose(lmat[2], [-0.25, 0, 0.075, 0.12, -1.09, 0.4])
    np.testing.assert_allclose(lmat[3], [0, -0.25, 0.1, 1.16, -0.12, -0.3])
    # (N, 1, 2) is accepted and a 0-d depth array is a scalar
    np.testing.assert_allclose(fsvs.interaction_matrix(pts[:, None, :], np.array(2.0))[1], lmat[1])


def test_series_exponential_is_a_rigid_motion():
    rng = np.random.default_rng(3)
    for _ in range(20):
        tw = rng.normal(size=6) * 2
        t = se3_exp_series(tw)
        np.testing.assert_allclose(t[:3, :3].T @ t[:3, :3], np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(t[:3, :3]), 1.0, atol=1e-12)
        np.testing.assert_allclose(t[3], [0, 0, 0, 1], atol=1e-14)
        # the core's exponential (used by the simulator) is the same map
        np.testing.assert_allclose(fsvs.se3_exp(tw), t, atol=1e-11)
        np.testing.assert_allclose(fsvs.so3_exp(tw[3:]), expm_series(skew(tw[3:])), atol=1e-12)


@SETTINGS
@given(seeds, st.integers(1, 12))
def test_interaction_matrix_is_the_derivative_of_the_projection(seed, n):
    """Central difference of x(P_c(t)) with P_c(t) = exp(v t)^-1 P_c, t = +-h."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.4, 3.0, n)
    xy = rng.uniform(-0.6, 0.6, (n, 2)) * z[:, None]
    pc = np.column_stack([xy, z])
    pts = project(pc)
    lmat = fsvs.interaction_matrix(pts, z)
    h = 1e-6
    twists = [np.eye(6)[i] for i in range(6)] + [rng.normal(size=6) for _ in range(3)]
    for v in twists:
        plus = project(transform(rigid_inverse(se3_exp_series(v * h)), pc))
        minus = project(transform(rigid_inverse(se3_exp_series(-v * h)), pc))
        fd = ((plus - minus) / (2 * h)).reshape(-1)  # interleaved x0, y0, x1, ...
        np.testing.assert_allclose(lmat @ v, fd, rtol=0, atol=2e-7 * (1 + np.abs(fd).max()))


def test_interaction_matrix_finite_difference_sign_convention():
    """A camera moving forward (vz > 0) makes an off-axis point move outwards (x/Z grows)."""
    lmat = fsvs.interaction_matrix(np.array([[0.2, 0.1]]), 1.0)
    xdot = lmat @ np.array([0, 0, 1.0, 0, 0, 0])
    assert xdot[0] > 0 and xdot[1] > 0
    # camera moving right (vx > 0): the image moves left
    assert (lmat @ np.array([1.0, 0, 0, 0, 0, 0]))[0] < 0


# --------------------------------------------------------------------------
# pseudo-inverse


def matrix_with_singular_values(rng, m: int, n: int, sv: np.ndarray) -> np.ndarray:
    u, _ = np.linalg.qr(rng.normal(size=(m, m)))
    v, _ = np.linalg.qr(rng.normal(size=(n, n)))
    s = np.zeros((m, n))
    k = min(m, n, len(sv))
    s[np.arange(k), np.arange(k)] = sv[:k]
    return u @ s @ v.T


@SETTINGS
@given(seeds, st.integers(1, 14), st.integers(1, 14), st.sampled_from([1e-6, 1e-3, 0.1]))
def test_pseudo_inverse_matches_numpy_pinv(seed, m, n, rcond):
    rng = np.random.default_rng(seed)
    k = min(m, n)
    # singular values well away from the threshold rcond * s_max: either kept
    # (>= max(10 rcond, 1e-3)) or dropped (<= rcond / 10, including exact zeros).
    # Kept values far below 1e-3 expose the core's squared-condition pinv path:
    # see test_pseudo_inverse_rank_deficient_with_small_kept_singular_value.
    keep = rng.integers(1, k + 1)
    sv = np.r_[
        1.0,
        rng.uniform(max(10 * rcond, 1e-3), 1.0, keep - 1),
        rng.choice([0.0, rcond / 10, rcond / 1000], k - keep),
    ]
    scale = 10.0 ** rng.uniform(-3, 3)
    a = scale * matrix_with_singular_values(rng, m, n, sv)
    got = fsvs.pseudo_inverse(a, rcond=rcond)
    expected = np.linalg.pinv(a, rcond=rcond)
    assert got.shape == (n, m)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8 * np.abs(expected).max())
    # Moore-Penrose conditions on the kept part
    np.testing.assert_allclose(got @ a @ got, got, atol=1e-7 * np.abs(got).max())


def test_pseudo_inverse_default_rcond_and_interaction_matrix():
    rng = np.random.default_rng(7)
    pts = rng.uniform(-0.3, 0.3, (20, 2))
    lmat = interaction_formula(pts, rng.uniform(0.5, 2.0, 20))
    p = fsvs.pseudo_inverse(lmat)
    np.testing.assert_allclose(p, np.linalg.pinv(lmat, rcond=1e-6), atol=1e-10 * np.abs(p).max())
    np.testing.assert_allclose(p @ lmat, np.eye(6), atol=1e-9)


def test_pseudo_inverse_rank_deficient_with_small_kept_singular_value():
    """A kept singular value of 1e-5 s_max (rcond 1e-6) is as accurate as numpy's SVD.

    (It went through eig(A^T A) and lost accuracy like eps (s_max/s)^2: 2e-6 relative;
    the Jacobi SVD gives ~1e-11.)
    """
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(10):
        a = matrix_with_singular_values(rng, 20, 6, np.array([1.0, 0.5, 0.3, 0.1, 1e-5, 0.0]))
        got = fsvs.pseudo_inverse(a, rcond=1e-6)
        expected = np.linalg.pinv(a, rcond=1e-6)
        worst = max(worst, np.abs(got - expected).max() / np.abs(expected).max())
    assert worst < 1e-9, f"relative error {worst:.2e}"


def test_ibvs_rank_deficient_interaction_matches_numpy_pinv():
    """A tiny contour (kept singular values down to 8e-6 s_max): IBVS equals numpy's pinv law."""
    rng = np.random.default_rng(5)
    pts = 1e-4 * rng.uniform(-1, 1, (32, 2))
    lmat = interaction_formula(pts, 1.0)
    sv = np.linalg.svd(lmat, compute_uv=False)
    assert sv[-1] / sv[0] < 1e-6 < sv[3] / sv[0] < 1e-4
    cur = pts * 1.01 + 1e-6
    e = (cur - pts).reshape(-1)
    expected = -0.5 * np.linalg.pinv(lmat, rcond=1e-6) @ e
    got = fsvs.IBVS(pts, 1.0).velocity(cur)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


# --------------------------------------------------------------------------
# SE(3) / SO(3) exponential and logarithm against the numpy series

twists = st.tuples(
    st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    st.floats(0.0, 3.1),
)


def _twist(parts):
    v, axis, angle = parts
    axis = np.asarray(axis)
    norm = np.linalg.norm(axis)
    w = axis / norm * angle if norm > 1e-6 else np.zeros(3)
    return np.r_[v, w]


@settings(max_examples=150, deadline=None, database=None)
@given(twists)
def test_se3_exp_log_round_trip_against_the_series(parts):
    """exp(twist) equals the matrix-exponential series of the twist matrix, and
    log(exp(twist)) = twist for rotation angles below pi (log is the inverse there)."""
    tw = _twist(parts)
    expected = se3_exp_series(tw)
    t = fsvs.se3_exp(tw)
    np.testing.assert_allclose(t, expected, rtol=0, atol=1e-12 * (1 + np.abs(tw).max()))
    np.testing.assert_allclose(fsvs.se3_log(t), tw, rtol=0, atol=1e-9 * (1 + np.abs(tw).max()))
    np.testing.assert_allclose(fsvs.se3_exp(fsvs.se3_log(expected)), expected, atol=1e-11)
    r = fsvs.so3_exp(tw[3:])
    np.testing.assert_allclose(r, expm_series(skew(tw[3:])), rtol=0, atol=1e-13)
    np.testing.assert_allclose(fsvs.so3_log(r), tw[3:], rtol=0, atol=1e-9)


@settings(max_examples=100, deadline=None, database=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), st.floats(3.1, 40.0))
def test_log_of_a_large_rotation_is_the_equivalent_angle_below_pi(axis, angle):
    axis = np.asarray(axis)
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([0.0, 0.0, 1.0])
    w = axis / np.linalg.norm(axis) * angle
    r = expm_series(skew(w))
    log = fsvs.so3_log(r)
    assert np.linalg.norm(log) <= np.pi + 1e-9
    np.testing.assert_allclose(fsvs.so3_exp(log), r, rtol=0, atol=1e-9)
    t = se3_exp_series(np.r_[0.1, -0.2, 0.3, w])
    np.testing.assert_allclose(fsvs.se3_exp(fsvs.se3_log(t)), t, rtol=0, atol=1e-9)


@settings(max_examples=60, deadline=None, database=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), st.floats(0.0, 1e-7))
def test_log_near_pi_is_stable(axis, eps):
    axis = np.asarray(axis)
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([1.0, 0.0, 0.0])
    u = axis / np.linalg.norm(axis)
    r = expm_series(skew(u * (np.pi - eps)))
    log = fsvs.so3_log(r)
    assert np.all(np.isfinite(log))
    assert np.linalg.norm(log) == pytest.approx(np.pi - eps, abs=1e-6)
    np.testing.assert_allclose(fsvs.so3_exp(log), r, rtol=0, atol=1e-9)


@settings(max_examples=60, deadline=None, database=None)
@given(twists)
def test_pose_vector_round_trip_in_degrees(parts):
    tw = _twist(parts)
    pose = np.r_[tw[:3], np.degrees(tw[3:])]
    m = fsvs.pose_to_matrix(pose)
    np.testing.assert_allclose(m[:3, :3], expm_series(skew(tw[3:])), rtol=0, atol=1e-12)
    np.testing.assert_allclose(m[:3, 3], tw[:3], rtol=0, atol=0)
    np.testing.assert_allclose(fsvs.matrix_to_pose(m), pose, rtol=0, atol=1e-7)
