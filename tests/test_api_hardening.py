"""The Python API's answers to hostile values (issue 17): each test failed before its fix.

Only the public ``fsvs`` names; the rules are in ``docs/reliability.md``.
"""

from __future__ import annotations

import copy
import pickle
import threading
from typing import Any

import fsvs
import numpy as np
import pytest

# --------------------------------------------------------------------------
# the Python API

_t = 2 * np.pi * np.arange(64) / 64
_r = 1 + 0.1 * np.cos(2 * _t) + 0.08 * np.sin(3 * _t) + 0.05 * np.cos(5 * _t)
D = 0.1 * np.column_stack([_r * np.cos(_t), _r * np.sin(_t)]) + 0.01


def numpy_centroid(p: np.ndarray) -> np.ndarray:
    q = np.roll(p, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    return np.array([((p + q)[:, i] * cross).sum() for i in (0, 1)]) / (3.0 * cross.sum())


@pytest.mark.parametrize("scale", [1e-160, 1e-110, 1.0, 1e110, 1e150])
def test_contour_centroid_is_scale_equivariant(scale: float) -> None:
    expected = numpy_centroid(D)
    got = fsvs.contour_centroid(D * scale) / scale
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=0.0)


def test_adaptive_gain_of_a_nan_error_is_an_error() -> None:
    gain = fsvs.AdaptiveGain(1.0, 0.5, 1.0)
    with pytest.raises(ValueError, match="error"):
        gain(float("nan"))


@pytest.mark.parametrize("value", [True, False])
def test_a_bool_is_not_a_gain(value: bool) -> None:
    with pytest.raises((TypeError, ValueError), match="gain"):
        fsvs.CorrespondenceFreeIBVS(D, 1.0, gain=value)


def test_a_huge_integer_gain_is_a_law_error() -> None:
    with pytest.raises(fsvs.LawError, match="gain"):
        fsvs.CorrespondenceFreeIBVS(D, 1.0, gain=10**400)


def test_value_equality_of_small_value_types() -> None:
    assert fsvs.estimate_shift(np.roll(D, 3, axis=0), D) == fsvs.estimate_shift(
        np.roll(D, 3, axis=0), D
    )
    assert fsvs.estimate_shift(np.roll(D, 3, axis=0), D) != fsvs.estimate_shift(D, D)
    assert fsvs.CameraIntrinsics(800, 800, 320, 240) == fsvs.CameraIntrinsics(800, 800, 320, 240)
    assert fsvs.CameraIntrinsics(800, 800, 320, 240) != fsvs.CameraIntrinsics(800, 801, 320, 240)
    assert fsvs.AdaptiveGain(1.0, 0.5, 1.0) == fsvs.AdaptiveGain(1.0, 0.5, 1.0)
    assert fsvs.AdaptiveGain(1.0, 0.5, 1.0) != fsvs.AdaptiveGain(1.0, 0.5, 2.0)


def _laws() -> list[Any]:
    return [
        fsvs.CorrespondenceFreeIBVS(D, 1.0),
        fsvs.IBVS(D, 1.0),
        fsvs.StraightLineServo(D, 1.0),
    ]


@pytest.mark.parametrize("make", [pickle.loads, copy.deepcopy])
def test_laws_and_results_pickle_and_deep_copy(make: Any) -> None:
    current = np.roll(D, 3, axis=0) * 1.02
    for law in _laws():
        first = law.velocity(current)
        clone = make(pickle.dumps(law)) if make is pickle.loads else make(law)
        np.testing.assert_array_equal(clone.velocity(current), law.velocity(current))
        assert first is not None
    shift = fsvs.estimate_shift(current, D)
    again = pickle.loads(pickle.dumps(shift)) if make is pickle.loads else make(shift)
    assert again == shift


def test_one_law_shared_by_threads_serializes_its_calls() -> None:
    n = 4096
    t = 2 * np.pi * np.arange(n) / n
    r = 1 + 0.1 * np.cos(2 * t) + 0.08 * np.sin(3 * t) + 0.05 * np.cos(5 * t)
    desired = 0.1 * np.column_stack([r * np.cos(t), r * np.sin(t)]) + 0.01
    current = np.roll(desired, 3, axis=0) * 1.02
    law = fsvs.StraightLineServo(desired, 1.0)
    expected = fsvs.StraightLineServo(desired, 1.0).velocity(current)
    errors: list[BaseException] = []
    results: list[np.ndarray] = []

    def work() -> None:
        for _ in range(10):
            try:
                results.append(law.velocity(current))
            except BaseException as err:  # noqa: BLE001 - collected for the assertion
                errors.append(err)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors, errors[:3]
    assert len(results) == 40
    assert np.allclose(results[0], expected)


def test_rotation_tolerance_message_shows_the_value() -> None:
    with pytest.raises(fsvs.RotationError, match="5e-324"):
        fsvs.estimate_rotation(D, D, tolerance_deg=5e-324)


def test_moments_servo_blames_the_depth() -> None:
    with pytest.raises(ValueError, match="depth"):
        fsvs.MomentsServo(D, 5e-324)


def test_pbvs_from_collinear_points_is_an_error() -> None:
    collinear = np.column_stack([np.linspace(-0.1, 0.1, 64), np.linspace(-0.05, 0.05, 64)])
    law = fsvs.PBVS(plane=([0.0, 0.0, 1.0], 1.0))
    with pytest.raises(ValueError, match="current"):
        law.velocity_from_points(collinear, D)
