"""The Python API's answers to hostile values (issue 17): each test failed before its fix.

Only the public ``fsvs`` names; the rules are in ``docs/reliability.md``.
"""

from __future__ import annotations

import copy
import pickle
import threading
from typing import Any, Callable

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


def _blob(n: int) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    r = 1 + 0.1 * np.cos(2 * t) + 0.08 * np.sin(3 * t) + 0.05 * np.cos(5 * t)
    return 0.1 * np.column_stack([r * np.cos(t), r * np.sin(t)]) + 0.01


def _call_from_threads(
    call: Callable[[], Any], threads: int, calls: int
) -> tuple[list[Any], list[BaseException]]:
    """``call`` made ``calls`` times in each of ``threads`` threads at once: the results
    and the exceptions raised."""
    results: list[Any] = []
    errors: list[BaseException] = []

    def work() -> None:
        for _ in range(calls):
            try:
                results.append(call())
            except BaseException as err:  # noqa: BLE001 - collected for the assertion
                errors.append(err)

    started = [threading.Thread(target=work) for _ in range(threads)]
    for th in started:
        th.start()
    for th in started:
        th.join()
    return results, errors


def test_one_law_shared_by_threads_serializes_its_calls() -> None:
    desired = _blob(4096)
    current = np.roll(desired, 3, axis=0) * 1.02
    law = fsvs.StraightLineServo(desired, 1.0)
    expected = fsvs.StraightLineServo(desired, 1.0).velocity(current)
    results, errors = _call_from_threads(lambda: law.velocity(current), 4, 10)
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


# --------------------------------------------------------------------------
# more of the same items (issue 17)


@pytest.mark.parametrize("x", [float("nan"), -1.0, float("inf"), True])
def test_adaptive_gain_refuses_bad_error_sizes(x: float) -> None:
    with pytest.raises((TypeError, ValueError), match="x"):
        fsvs.AdaptiveGain(1.0, 0.5, 1.0)(x)


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: fsvs.IBVS(D, 1.0, rcond=True), "rcond"),
        (lambda: fsvs.StraightLineServo(D, 1.0, rotation_gain=True), "rotation_gain"),
        (lambda: fsvs.MomentsServo(D, True), "depth"),
        (lambda: fsvs.AdaptiveGain(True, 0.5, 1.0), "at_zero"),
        (lambda: fsvs.estimate_rotation(D, D, tolerance_deg=True), "tolerance_deg"),
    ],
)
def test_a_bool_is_not_a_float_parameter(make: Any, name: str) -> None:
    with pytest.raises(TypeError) as info:
        make()
    assert name in str(info.value)


def test_a_bool_gain_setter_is_refused() -> None:
    law = fsvs.IBVS(D, 1.0)
    with pytest.raises(TypeError, match="gain"):
        law.gain = True  # type: ignore[assignment]
    with pytest.raises(fsvs.LawError, match="gain"):
        law.gain = 10**400
    assert law.gain == 0.5


def test_a_bool_max_iterations_is_refused() -> None:
    with pytest.raises(fsvs.RotationError, match="max_iterations") as info:
        fsvs.estimate_rotation(D, D, max_iterations=True)
    assert info.value.parameter == "max_iterations"


@pytest.mark.parametrize(
    ("make", "error", "name"),
    [
        (lambda: fsvs.IBVS(D, 1.0, gain=-(10**400)), fsvs.LawError, "gain"),
        (lambda: fsvs.IBVS(D, 1.0, rcond=10**400), fsvs.FsvsError, "rcond"),
        (lambda: fsvs.MomentsServo(D, 10**400), fsvs.MomentError, "depth"),
        (
            lambda: fsvs.moment_features(D, 0.03, 1.0, alpha_frequency=-1),
            fsvs.MomentError,
            "alpha_frequency",
        ),
        (
            lambda: fsvs.moment_features(D, 0.03, 1.0, alpha_frequency=1),
            fsvs.MomentError,
            "alpha_frequency",
        ),
        (
            lambda: fsvs.moment_features(D, 0.03, 1.0, alpha_frequency=10**400),
            fsvs.MomentError,
            "alpha_frequency",
        ),
    ],
)
def test_out_of_range_numbers_are_the_modules_errors(make: Any, error: type, name: str) -> None:
    with pytest.raises(error, match=name) as info:
        make()
    assert info.value.parameter == name


def test_moment_features_accept_every_documented_alpha_frequency() -> None:
    for f in range(2, 7):
        *_, got = fsvs.moment_features(D, 0.03, 1.0, invariants=("c30", "c21"), alpha_frequency=f)
        assert got == f


def test_rotation_max_iterations_is_bounded() -> None:
    with pytest.raises(fsvs.RotationError, match="10000") as info:
        fsvs.estimate_rotation(D, D, max_iterations=10**8, tolerance_deg=1e-300)
    assert info.value.parameter == "max_iterations"
    assert fsvs.estimate_rotation(D, D, max_iterations=10000).iterations <= 10000


def test_a_self_intersecting_contour_says_so() -> None:
    x = np.sin(_t) * (1 + 0.3 * np.sin(_t))
    y = np.sin(_t) * np.cos(_t)
    eight = 0.1 * np.column_stack([x, y])
    with pytest.raises(fsvs.MomentError, match="intersects itself"):
        fsvs.MomentsServo(eight, 1.0)


def test_estimate_homography_refuses_collinear_points_as_pbvs_does() -> None:
    collinear = np.column_stack([np.linspace(-0.1, 0.1, 64), np.linspace(-0.05, 0.05, 64)])
    with pytest.raises(fsvs.GeometryError, match="current"):
        fsvs.estimate_homography(collinear, D)
    with pytest.raises(fsvs.GeometryError, match="desired"):
        fsvs.estimate_homography(D, collinear)


def test_value_equality_of_registration_and_rotation_estimates() -> None:
    current = np.roll(D, 5, axis=0) * 1.01
    assert fsvs.register_contours(current, D) == fsvs.register_contours(current, D)
    assert fsvs.estimate_rotation(current, D) == fsvs.estimate_rotation(current, D)
    assert fsvs.estimate_rotation(current, D) != fsvs.estimate_rotation(D, D)
    with pytest.raises(TypeError):
        hash(fsvs.CameraIntrinsics(800, 800, 320, 240))


@pytest.mark.parametrize("protocol", [0, 2, pickle.HIGHEST_PROTOCOL])
def test_results_round_trip_exactly(protocol: int) -> None:
    current = np.roll(D, 5, axis=0) * 1.01
    values = [
        fsvs.estimate_shift(current, D),
        fsvs.register_contours(current, D),
        fsvs.estimate_rotation(current, D),
        fsvs.CameraIntrinsics(800, 801, 320.5, 240.25),
        fsvs.AdaptiveGain(1.0, 0.5, 3.0),
    ]
    for value in values:
        again = pickle.loads(pickle.dumps(value, protocol=protocol))
        assert type(again) is type(value) and again == value
        assert copy.deepcopy(value) == value
    rot = values[2]
    again = pickle.loads(pickle.dumps(rot, protocol=protocol))
    np.testing.assert_array_equal(again.history_deg, rot.history_deg)
    np.testing.assert_array_equal(again.matrix, rot.matrix)


def _every_law() -> list[Any]:
    waypoints = np.eye(4)[None]
    return [
        fsvs.IBVS(D, 1.0, gain=0.7, adaptive_gain=fsvs.AdaptiveGain(1.0, 0.5, 1.0)),
        fsvs.FourierIBVS(D, 1.0, frequencies=16),
        fsvs.CorrespondenceFreeIBVS(D, 1.0),
        fsvs.NormalContourIBVS(D, 1.0),
        fsvs.StraightLineServo(D, 1.0),
        fsvs.MomentsServo(D, 1.0),
        fsvs.PBVS(plane=([0.0, 0.0, 1.0], 1.0), desired=D),
        fsvs.PathFollowingServo(D, 1.0, waypoints),
    ]


@pytest.mark.parametrize("index", range(8))
def test_every_law_pickles_and_copies(index: int) -> None:
    law = _every_law()[index]
    law.gain = 1.25
    again = pickle.loads(pickle.dumps(law))
    assert type(again) is type(law) and again.gain == 1.25
    assert again.adaptive_gain == law.adaptive_gain
    clone = copy.deepcopy(law)
    assert clone is not law and clone.gain == 1.25


def test_a_deep_copy_carries_the_state_and_is_independent() -> None:
    law = fsvs.CorrespondenceFreeIBVS(D, 1.0)
    law.velocity(np.roll(D, 3, axis=0))
    clone = copy.deepcopy(law)
    assert clone.shift == law.shift == 3
    clone.velocity(np.roll(D, 7, axis=0))
    assert clone.shift == 7 and law.shift == 3


def test_the_pickled_law_does_not_alias_the_callers_array() -> None:
    desired = D.copy()
    law = fsvs.IBVS(desired, 1.0)
    data = pickle.dumps(law)
    desired += 1.0
    again = pickle.loads(data)
    current = D * 1.01
    np.testing.assert_array_equal(again.velocity(current), law.velocity(current))


def test_one_registration_shared_by_threads_serializes_its_calls() -> None:
    desired = _blob(2048)
    reg = fsvs.ContourRegistration(desired)
    current = np.roll(desired, 3, axis=0) * 1.02
    _, errors = _call_from_threads(lambda: reg.register(current), 4, 5)
    assert not errors, errors[:3]


@pytest.mark.parametrize("correspondence", ["registration", "shift", "given"])
def test_straight_line_servo_keeps_its_state_when_a_call_raises(correspondence: str) -> None:
    """A call that raises changes no getter (it failed after the alignment with the given
    correspondence: aligned and error_rms moved; issue 17)."""
    law = fsvs.StraightLineServo(D, 1.0, correspondence=correspondence)
    good = D * 1.02 if correspondence == "given" else np.roll(D, 3, axis=0) * 1.02
    collinear = np.column_stack([np.linspace(0.0, 0.1, 64), np.linspace(0.0, 0.1, 64)])
    names = ("aligned", "angles_deg", "error_rms", "rotation", "shift", "applied_gain")
    bads = [np.full((64, 2), 0.1), collinear, D * 1e-200]
    if correspondence != "registration":  # the registration takes any length
        bads.append(np.vstack([D, D[:5]]))
    for bad in bads:
        law.velocity(good)
        before = {n: np.array(getattr(law, n)) for n in names}
        with pytest.raises(ValueError):
            law.velocity(bad)
        for n in names:
            np.testing.assert_array_equal(np.array(getattr(law, n)), before[n], err_msg=n)
        np.testing.assert_array_equal(law.velocity(good), law.velocity(good))


def _getters(law: Any) -> dict[str, Any]:
    """Every public attribute that is not a method, as a comparable value."""
    out = {}
    for name in dir(law):
        if name.startswith("_"):
            continue
        value = getattr(law, name)
        if callable(value):
            continue
        out[name] = np.array(value, dtype=object if value is None else None)
    return out


def _calls(index: int) -> tuple[Any, Any, list[Any]]:
    """(law, good call, bad calls) for every law: each bad call raises a ValueError."""
    collinear = np.column_stack([np.linspace(0.0, 0.1, 64), np.linspace(0.0, 0.1, 64)])
    flat = np.full((64, 2), 0.1)
    nan = D.copy()
    nan[5, 0] = np.nan
    generic = [flat, collinear, D * 1e-200, D * 1e200, nan, np.vstack([D, D[:5]]), D[:7]]
    waypoints = np.stack([np.eye(4), np.eye(4)])
    waypoints[1, 0, 3] = 0.05
    laws: list[tuple[Any, Any]] = [
        (fsvs.IBVS(D, 1.0), D * 1.02),
        (fsvs.FourierIBVS(D, 1.0, frequencies=16), D * 1.02),
        (fsvs.CorrespondenceFreeIBVS(D, 1.0), np.roll(D, 3, axis=0) * 1.02),
        (fsvs.NormalContourIBVS(D, 1.0), np.roll(D, 3, axis=0) * 1.02),
        (fsvs.StraightLineServo(D, 1.0, correspondence="given"), D * 1.02),
        (fsvs.MomentsServo(D, 1.0), D * 1.02),
        (fsvs.PathFollowingServo(D, 1.0, waypoints), np.roll(D, 3, axis=0) * 1.02),
        (fsvs.PathFollowingServo(D, 1.0, waypoints, correspondence="given"), D * 1.02),
        (fsvs.PathFollowingServo(D, 1.0, waypoints, correspondence="shift"), D * 1.02),
        (fsvs.PBVS(plane=([0.0, 0.0, 1.0], 1.0), desired=D), np.roll(D, 3, axis=0) * 1.02),
        (
            fsvs.PBVS(plane=([0.0, 0.0, 1.0], 1.0), desired=D, correspondence="given"),
            D * 1.02,
        ),
    ]
    law, good = laws[index]
    return law, good, generic


def _velocity(law: Any, current: Any) -> Any:
    if isinstance(law, fsvs.PBVS):
        return law.velocity_from_contour(current)
    return law.velocity(current)


@pytest.mark.parametrize("index", range(11))
def test_every_law_keeps_its_state_when_a_call_raises(index: int) -> None:
    """A velocity call that raises changes no getter of any law (issue 17: the path
    following servo with the given correspondence moved ``error_rms``)."""
    law, good, bads = _calls(index)
    raised = 0
    for bad in bads:
        _velocity(law, good)
        before = _getters(law)
        try:
            _velocity(law, bad)
        except ValueError:
            raised += 1
        else:
            continue  # an input this law accepts (a point law takes collinear points)
        after = _getters(law)
        assert after.keys() == before.keys()
        for name in before:
            np.testing.assert_array_equal(after[name], before[name], err_msg=f"{name} {bad[:2]}")
        np.testing.assert_array_equal(_velocity(law, good), _velocity(law, good))
    assert raised >= 3, raised


@pytest.mark.parametrize("protocol", [2, pickle.HIGHEST_PROTOCOL])
def test_a_contour_registration_pickles_and_copies(protocol: int) -> None:
    """Rebuilt from its desired contour and options (issue 17: it could not be pickled)."""
    desired = D.copy()
    reg = fsvs.ContourRegistration(desired, candidates=2, max_iterations=7, tolerance=1e-5)
    data = pickle.dumps(reg, protocol=protocol)
    desired += 1.0  # the pickle does not alias the caller's array
    current = np.roll(D, 5, axis=0) * 1.03 + 0.002
    expected = reg.register(current)
    for again in (pickle.loads(data), copy.deepcopy(reg), copy.copy(reg)):
        assert type(again) is fsvs.ContourRegistration and again is not reg
        assert again.n_points == reg.n_points
        got = again.register(current)
        assert got == expected
        np.testing.assert_array_equal(got.homography, expected.homography)
    plane = [0.0, 0.0, 1.0, 1.0]
    np.testing.assert_array_equal(pickle.loads(data).pose(current, plane), reg.pose(current, plane))
