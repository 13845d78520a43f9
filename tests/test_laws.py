"""IBVS, Fourier IBVS and correspondence-free IBVS against numpy least squares.

Expected velocities are -gain * pinv(L) @ e computed here with numpy.linalg.pinv
(masked columns removed before the pseudo-inverse), and for the Fourier law the
real-form least squares of docs/conventions.md: J_F = FFT of the columns of L_x + i L_y,
rows Re/Im interleaved per selected frequency (order 0, 1, -1, 2, -2, ...),
v = -gain * pinv(J_F) @ (W e_F).
"""

from __future__ import annotations

import fsvs
import numpy as np
import pytest
from conftest import (
    DOF_NAMES,
    blob,
    fourier_real_error,
    fourier_real_jacobian,
    interaction_formula,
    interleave,
    lowest_frequency_order,
    masked_pinv_velocity,
    random_coefs,
    roll_current,
)
from hypothesis import given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=30, deadline=None, database=None)
seeds = st.integers(0, 2**32 - 1)
INTERACTIONS = ("desired", "current", "mean")
DOF_MASKS = [
    None,
    ["tx", "ty", "tz", "rx", "rz"],
    ["rz", "tz", "ty", "tx", "rx"],  # same mask, other order
    ["tx", "ty", "tz"],
    ["rx", "ry", "rz"],
    ["tz"],
    ["tx", "ry"],
]
dof_masks = st.sampled_from(DOF_MASKS)


def scene(seed: int, n: int):
    """Desired and current contours (normalized), desired and current per-point depths."""
    rng = np.random.default_rng(seed)
    desired = 0.15 * blob(random_coefs(rng), n) / 1.3 + rng.uniform(-0.1, 0.1, 2)
    zd = rng.uniform(0.7, 1.3, n)
    t = 2 * np.pi * np.arange(n) / n
    bump = 0.02 * np.column_stack([np.cos(2 * t + 1.0), np.sin(3 * t)])
    current = desired @ (1.1 * np.eye(2) + rng.normal(0, 0.05, (2, 2))).T + bump
    current += rng.uniform(-0.05, 0.05, 2) + rng.normal(0, 0.003, (n, 2))
    zc = zd * rng.uniform(0.8, 1.2, n)
    return rng, desired, current, zd, zc


def expected_l_hat(mode, desired, zd, current, zc):
    ld = interaction_formula(desired, zd)
    if mode == "desired":
        return ld
    lc = interaction_formula(current, zc)
    return lc if mode == "current" else 0.5 * (lc + ld)


def assert_velocity(got, expected, dof, rel=1e-8):
    assert got.shape == (6,)
    assert np.all(np.isfinite(got))
    scale = max(np.abs(expected).max(), 1e-12)
    np.testing.assert_allclose(got, expected, rtol=0, atol=rel * scale)
    if dof is not None:
        for i, name in enumerate(DOF_NAMES):
            if name not in dof:
                assert got[i] == 0.0, f"masked {name} must be exactly 0, got {got[i]!r}"


# --------------------------------------------------------------------------
# point IBVS


@SETTINGS
@given(
    seeds,
    st.integers(8, 64),
    st.sampled_from(INTERACTIONS),
    dof_masks,
    st.booleans(),
    st.floats(0.05, 3.0),
)
def test_ibvs_velocity_is_minus_gain_pinv_l_e(seed, n, mode, dof, per_point, gain):
    _, desired, current, zd, zc = scene(seed, n)
    if not per_point:
        zd, zc = float(zd.mean()), float(zc.mean())
    law = fsvs.IBVS(desired, zd, gain=gain, interaction=mode, dof=dof)
    assert law.n_points == n
    assert law.gain == pytest.approx(gain)
    e = interleave(current) - interleave(desired)
    # with the current depth given
    v = law.velocity(current, depth=zc)
    lhat = expected_l_hat(mode, desired, zd, current, zc)
    assert_velocity(v, masked_pinv_velocity(lhat, e, gain, dof), dof)
    np.testing.assert_allclose(law.error, e, atol=1e-15)
    assert law.error_rms == pytest.approx(np.sqrt(np.sum(e**2) / n), rel=1e-12)
    # without it, the current L uses the desired depths
    v = law.velocity(current)
    lhat = expected_l_hat(mode, desired, zd, current, zd)
    assert_velocity(v, masked_pinv_velocity(lhat, e, gain, dof), dof)


def test_ibvs_zero_error_gives_zero_velocity_and_gain_setter():
    _, desired, current, zd, _ = scene(11, 40)
    law = fsvs.IBVS(desired, zd)
    assert law.gain == 0.5
    np.testing.assert_array_equal(law.velocity(desired), np.zeros(6))
    v1 = law.velocity(current)
    law.gain = 2.0
    np.testing.assert_allclose(law.velocity(current), 4.0 * v1, rtol=1e-12)


def test_ibvs_rcond_drops_small_singular_values():
    # a small centred contour: the tx/ry and ty/rx columns of L are nearly parallel
    # (singular values relative to the largest: 8e-3, 8e-3, 4e-5, 3e-5)
    _, desired, _, _, _ = scene(5, 32)
    small = 0.1 * (desired - desired.mean(axis=0))
    lmat = interaction_formula(small, 1.0)
    sv = np.linalg.svd(lmat, compute_uv=False)
    assert 1e-5 < sv[-1] / sv[0] < 1e-4 and sv[3] / sv[0] > 1e-3
    cur = small * 1.01 + 1e-4
    e = interleave(cur) - interleave(small)
    velocities = []
    for rcond in (1e-6, 1e-3):
        law = fsvs.IBVS(small, 1.0, rcond=rcond)
        expected = -0.5 * np.linalg.pinv(lmat, rcond=rcond) @ e
        v = law.velocity(cur)
        assert_velocity(v, expected, None, rel=1e-9)
        velocities.append(v)
    # dropping the two smallest singular values changes the answer
    assert np.abs(velocities[0] - velocities[1]).max() > 1e-3 * np.abs(velocities[0]).max()


# --------------------------------------------------------------------------
# Fourier IBVS


@SETTINGS
@given(seeds, st.integers(8, 64), st.sampled_from(INTERACTIONS), dof_masks, st.booleans())
def test_fourier_ibvs_all_frequencies_equals_point_ibvs(seed, n, mode, dof, per_point):
    _, desired, current, zd, zc = scene(seed, n)
    if not per_point:
        zd, zc = float(zd.mean()), float(zc.mean())
    point = fsvs.IBVS(desired, zd, gain=0.7, interaction=mode, dof=dof)
    fourier = fsvs.FourierIBVS(desired, zd, gain=0.7, interaction=mode, dof=dof)
    vp = point.velocity(current, depth=zc)
    vf = fourier.velocity(current, depth=zc)
    assert_velocity(vf, vp, dof, rel=1e-9)
    assert fourier.error_rms == pytest.approx(point.error_rms, rel=1e-9)


@st.composite
def fourier_cases(draw):
    seed = draw(seeds)
    n = draw(st.integers(8, 48))
    k = draw(st.integers(1, n))
    kind = draw(st.sampled_from(["none", "per-frequency", "per-coefficient"]))
    mode = draw(st.sampled_from(INTERACTIONS))
    dof = draw(dof_masks)
    return seed, n, k, kind, mode, dof


@SETTINGS
@given(fourier_cases())
def test_fourier_ibvs_selected_frequencies_and_weights_equal_numpy_least_squares(case):
    seed, n, k, kind, mode, dof = case
    rng, desired, current, zd, zc = scene(seed, n)
    freqs = lowest_frequency_order(n, k)
    if kind == "none":
        weights, w_real = None, np.ones(2 * k)
    elif kind == "per-frequency":
        weights = rng.uniform(0.2, 3.0, k)
        w_real = np.repeat(weights, 2)
    else:
        weights = rng.uniform(-1.0, 3.0, 2 * k)
        w_real = weights
    law = fsvs.FourierIBVS(
        desired, zd, gain=0.4, frequencies=k, weights=weights, interaction=mode, dof=dof
    )
    np.testing.assert_array_equal(law.selected_frequencies, freqs)
    v = law.velocity(current, depth=zc)
    lhat = expected_l_hat(mode, desired, zd, current, zc)
    jf = fourier_real_jacobian(lhat, freqs)
    e = fourier_real_error(current, desired, freqs)
    assert_velocity(v, masked_pinv_velocity(jf, w_real * e, 0.4, dof), dof, rel=1e-8)


def test_fourier_weights_can_be_replaced():
    rng, desired, current, zd, _ = scene(21, 32)
    k = 7
    freqs = lowest_frequency_order(32, k)
    law = fsvs.FourierIBVS(desired, zd, frequencies=k)
    jf = fourier_real_jacobian(interaction_formula(desired, zd), freqs)
    e = fourier_real_error(current, desired, freqs)
    w = rng.uniform(0.5, 2.0, 2 * k)
    law.set_weights(w)
    np.testing.assert_allclose(
        law.velocity(current), -0.5 * np.linalg.pinv(jf, rcond=1e-6) @ (w * e), atol=1e-12
    )
    law.set_weights(None)
    np.testing.assert_allclose(
        law.velocity(current), -0.5 * np.linalg.pinv(jf, rcond=1e-6) @ e, atol=1e-12
    )


@pytest.mark.parametrize("n", [8, 9, 16, 17, 33, 64])
def test_selected_frequencies_order(n):
    _, desired, _, _, _ = scene(n, n)
    expected_all = [0]
    for m in range(1, n):
        expected_all += [m, -m]
    # as DFT indices: keep the first occurrence (for even N, +N/2 and -N/2 coincide)
    seen, order = set(), []
    for f in expected_all:
        if f % n not in seen and abs(f) <= n // 2:
            seen.add(f % n)
            order.append(f)
    assert len(order) == n
    for k in range(1, n + 1):
        law = fsvs.FourierIBVS(desired, 1.0, frequencies=k)
        got = law.selected_frequencies
        assert got.dtype == np.int64
        assert got.tolist() == order[:k]
    assert fsvs.FourierIBVS(desired, 1.0).selected_frequencies.tolist() == order
    if n % 2 == 0:
        assert order[-1] == n // 2  # the Nyquist bin is reported as +N/2


# --------------------------------------------------------------------------
# correspondence-free IBVS


def affine_scene(seed: int, n: int):
    """Desired contour and an exact affine view of it (the shift search is exact)."""
    rng, desired, _, zd, zc = scene(seed, n)
    a = 1.2 * np.eye(2) + rng.normal(0, 0.1, (2, 2))
    current = (desired - desired.mean(axis=0)) @ a.T + desired.mean(axis=0)
    current += rng.uniform(-0.03, 0.03, 2)
    return desired, current, zd, zc


@SETTINGS
@given(seeds, st.integers(16, 64), st.integers(0, 10_000), st.sampled_from(INTERACTIONS), dof_masks)
def test_correspondence_free_equals_ibvs_on_the_aligned_contour(seed, n, s, mode, dof):
    desired, current_true, zd, zc = affine_scene(seed, n)
    s %= n
    current = roll_current(current_true, s)
    zc_listed = roll_current(zc, s)
    law = fsvs.CorrespondenceFreeIBVS(desired, zd, gain=0.3, interaction=mode, dof=dof)
    assert law.shift == -1 and np.isnan(law.offset) and np.isnan(law.score)
    v = law.velocity(current, depth=zc_listed)
    assert law.shift == s
    assert law.score == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_array_equal(law.aligned, np.roll(current, -s, axis=0))
    expected = masked_pinv_velocity(
        expected_l_hat(mode, desired, zd, current_true, zc),
        interleave(current_true) - interleave(desired),
        0.3,
        dof,
    )
    assert_velocity(v, expected, dof, rel=1e-8)


def test_correspondence_free_handles_reversed_listing():
    desired, current_true, zd, zc = affine_scene(4, 40)
    n = 40
    s = 13
    rolled = roll_current(current_true, s)
    rolled_z = roll_current(zc, s)
    # the same contour traversed the other way, starting at the same point
    rev = np.roll(rolled[::-1], 1, axis=0)
    rev_z = np.roll(rolled_z[::-1], 1)
    law = fsvs.CorrespondenceFreeIBVS(desired, zd, interaction="current")
    v = law.velocity(rev, depth=rev_z)
    assert law.shift == s
    np.testing.assert_array_equal(law.aligned, current_true)
    expected = fsvs.IBVS(desired, zd, interaction="current").velocity(current_true, depth=zc)
    np.testing.assert_allclose(v, expected, atol=1e-12)
    assert law.n_points == n


def test_correspondence_free_subsample_alignment_reduces_the_error():
    rng = np.random.default_rng(8)
    n = 64
    desired = 0.1 * blob(random_coefs(rng), n)
    # current[j] = z(j - 5.3): true offset 5.3 samples
    z = desired[:, 0] + 1j * desired[:, 1]
    k = np.where(np.arange(n) <= n // 2, np.arange(n), np.arange(n) - n)
    zz = np.fft.ifft(np.fft.fft(z) * np.exp(-2j * np.pi * k * 5.3 / n))
    current = np.column_stack([zz.real, zz.imag])
    coarse = fsvs.CorrespondenceFreeIBVS(desired, 1.0)
    fine = fsvs.CorrespondenceFreeIBVS(desired, 1.0, subsample=True)
    coarse.velocity(current)
    fine.velocity(current)
    assert coarse.shift == fine.shift == 5
    assert abs(fine.offset - 5.3) < 0.05
    assert fine.error_rms < 0.2 * coarse.error_rms


# --------------------------------------------------------------------------------------------
# Point IBVS with few points (the classic four-point target)
# --------------------------------------------------------------------------------------------


def _numpy_interaction(points: np.ndarray, z: float) -> np.ndarray:
    """The point interaction matrix written out in numpy (Chaumette & Hutchinson)."""
    rows = []
    for x, y in points:
        rows.append([-1 / z, 0, x / z, x * y, -(1 + x * x), y])
        rows.append([0, -1 / z, y / z, 1 + y * y, -x * y, -x])
    return np.array(rows)


@pytest.mark.parametrize("n", [3, 4, 5])
def test_ibvs_runs_on_three_to_five_points_as_the_textbook_law(n: int) -> None:
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.3
    target = np.c_[0.1 * np.cos(angles), 0.1 * np.sin(angles), np.zeros(n)]
    desired = np.asarray(fsvs.project_points(fsvs.pose_to_matrix([0, 0, 1, 0, 0, 0]), target)[0])
    current = np.asarray(
        fsvs.project_points(fsvs.pose_to_matrix([0.02, -0.01, 1.1, 4, -3, 10]), target)[0]
    )
    law = fsvs.IBVS(desired, 1.0, gain=0.5)
    expected = -0.5 * np.linalg.pinv(_numpy_interaction(desired, 1.0)) @ (current - desired).ravel()
    np.testing.assert_allclose(law.velocity(current), expected, rtol=1e-9, atol=1e-12)


def test_four_point_ibvs_converges_in_a_closed_loop() -> None:
    square = np.array([[-0.1, -0.1, 0], [0.1, -0.1, 0], [0.1, 0.1, 0], [-0.1, 0.1, 0]])
    cdMo = fsvs.pose_to_matrix([0, 0, 1, 0, 0, 0])
    desired, depth = fsvs.project_points(cdMo, square)
    law = fsvs.IBVS(desired, depth, gain=1.0)
    cMo = np.linalg.inv(fsvs.pose_to_matrix([0.05, -0.03, -0.2, 10, -8, 30])) @ cdMo
    for _ in range(400):
        current, _ = fsvs.project_points(cMo, square)
        v = law.velocity(current)
        cMo = np.linalg.inv(fsvs.se3_exp(np.asarray(v) * 0.04)) @ cMo
    assert law.error_rms < 1e-6
    np.testing.assert_allclose(cMo, cdMo, atol=1e-5)


def test_point_ibvs_refuses_fewer_than_three_points() -> None:
    two = np.array([[0.0, 0.0], [0.1, 0.0]])
    with pytest.raises(fsvs.ContourError, match="at least 3 points, got 2"):
        fsvs.IBVS(two, 1.0)
    # contour laws keep the contour minimum
    four = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])
    with pytest.raises(fsvs.ContourError, match="at least 8 points"):
        fsvs.CorrespondenceFreeIBVS(four, 1.0)
