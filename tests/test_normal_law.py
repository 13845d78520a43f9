"""fsvs.NormalContourIBVS (core) against a numpy implementation of the same law.

The law: align by the shift search with the sub-sample offset, e_n[i] = n_i . (a_i - d_i),
L_n[i] = n_i^T L_i, v = -gain * pinv(L_n) e_n over the actuated DOF; normals by central
differences rotated by -90 degrees.
"""

import fsvs
import numpy as np
import pytest

DOF = ("tx", "ty", "tz", "rx", "ry", "rz")


def numpy_normals(points: np.ndarray) -> np.ndarray:
    tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    return normal / np.linalg.norm(normal, axis=1, keepdims=True)


def numpy_interaction(points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    x, y, z = points[:, 0], points[:, 1], depth
    lx = np.column_stack([-1 / z, 0 * x, x / z, x * y, -(1 + x * x), y])
    ly = np.column_stack([0 * x, -1 / z, y / z, 1 + y * y, -x * y, -x])
    return lx, ly


def numpy_normal_rows(points, normals, depth):
    lx, ly = numpy_interaction(points, depth)
    return normals[:, :1] * lx + normals[:, 1:] * ly


def numpy_velocity(aligned, desired, zd, zc, gain, interaction, dof):
    active = np.array([d in dof for d in DOF])
    nd = numpy_normals(desired)
    error = np.sum(nd * (aligned - desired), axis=1)
    rows = numpy_normal_rows(desired, nd, zd)
    if interaction != "desired":
        cur = numpy_normal_rows(aligned, numpy_normals(aligned), zc)
        rows = cur if interaction == "current" else 0.5 * (cur + rows)
    v = np.zeros(6)
    v[active] = -gain * np.linalg.pinv(rows[:, active]) @ error
    return v, error


@pytest.fixture(scope="module")
def views():
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    r = 0.08 * (1 + 0.2 * np.cos(2 * t) + 0.1 * np.sin(3 * t))
    obj = np.c_[r * np.cos(t), r * np.sin(t), 0 * t]
    des, zd = fsvs.project_points(fsvs.pose_to_matrix([0, 0, 1, 0, 0, 0]), obj)
    cur, zc = fsvs.project_points(fsvs.pose_to_matrix([0.03, -0.02, 1.1, 8, -5, 20]), obj)
    return des, zd, cur, zc


@pytest.mark.parametrize("interaction", ["desired", "current", "mean"])
@pytest.mark.parametrize("dof", [DOF, ("tx", "ty", "tz", "rx", "rz")])
def test_core_normal_law_matches_numpy(views, interaction, dof) -> None:
    des, zd, cur, zc = views
    shift = 13
    rolled, zrolled = np.roll(cur, shift, axis=0), np.roll(zc, shift)
    law = fsvs.NormalContourIBVS(des, zd, gain=0.7, interaction=interaction, dof=list(dof))
    v = law.velocity(rolled, zrolled)
    assert law.shift == shift
    # the same alignment, written here: the sub-sample shift by the exact FFT phase ramp
    n = len(des)
    k = np.fft.fftfreq(n, 1.0 / n)
    spec = np.fft.fft(rolled[:, 0] + 1j * rolled[:, 1]) * np.exp(2j * np.pi * k * law.offset / n)
    if n % 2 == 0:
        spec[n // 2] = np.fft.fft(rolled[:, 0] + 1j * rolled[:, 1])[n // 2] * np.cos(
            np.pi * law.offset
        )
    z = np.fft.ifft(spec)
    aligned = np.c_[z.real, z.imag]
    np.testing.assert_allclose(law.aligned, aligned, atol=1e-12)
    expected, error = numpy_velocity(
        aligned, des, zd, np.roll(zrolled, -shift), 0.7, interaction, dof
    )
    np.testing.assert_allclose(v, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(law.error, error, atol=1e-12)
    assert law.error_rms == pytest.approx(np.sqrt(np.mean(error**2)))
    for i, name in enumerate(DOF):
        if name not in dof:
            assert v[i] == 0.0


def test_contour_normals_match_numpy(views) -> None:
    des = views[0]
    np.testing.assert_allclose(fsvs.contour_normals(des), numpy_normals(des), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(fsvs.contour_normals(des), axis=1), 1.0)


def test_normal_law_is_zero_at_the_goal_and_rejects_bad_input(views) -> None:
    des, zd, _, _ = views
    law = fsvs.NormalContourIBVS(des, zd)
    np.testing.assert_allclose(law.velocity(np.roll(des, 40, axis=0)), 0.0, atol=1e-12)
    with pytest.raises(fsvs.ContourError):
        fsvs.NormalContourIBVS(des[:5], 1.0)
    with pytest.raises(fsvs.InteractionError):
        fsvs.NormalContourIBVS(des, -1.0)
    with pytest.raises(fsvs.LawError):
        fsvs.NormalContourIBVS(des, 1.0, gain=0.0)
    with pytest.raises(fsvs.ContourError):
        fsvs.contour_normals(np.zeros((10, 2)))
