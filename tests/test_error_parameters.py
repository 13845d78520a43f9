"""The ``parameter`` attribute of the fsvs exceptions, ``get_all()`` of the result
types and ``applied_gain`` of every law (see docs/conventions.md).

Every exception raised by the bindings is a ``FsvsError`` (a ``ValueError``) whose
``parameter`` names the offending argument as the core knows it, or is ``None``.
"""

from __future__ import annotations

import fsvs
import numpy as np
import pytest


def ellipse(n: int = 64, a: float = 0.2, b: float = 0.1, phase: float = 0.0) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n + phase
    return np.stack([a * np.cos(t) + 0.02 * np.cos(3 * t), b * np.sin(t)], axis=1)


D = ellipse()


@pytest.mark.parametrize(
    ("call", "kind", "parameter"),
    [
        (lambda: fsvs.IBVS(D, 1.0, gain=-1.0), fsvs.LawError, "gain"),
        (lambda: fsvs.IBVS(D, 1.0, rcond=2.0), fsvs.InteractionError, "rcond"),
        (lambda: fsvs.IBVS(D, 1.0, interaction="sideways"), fsvs.LawError, "interaction"),
        (lambda: fsvs.IBVS(D, 1.0, dof=["tq"]), fsvs.InteractionError, "dof"),
        (lambda: fsvs.IBVS(D, -1.0), fsvs.InteractionError, "depth"),
        (lambda: fsvs.IBVS(D[:2], 1.0), fsvs.ContourError, "desired"),
        (lambda: fsvs.IBVS(np.zeros((4, 3)), 1.0), fsvs.ContourError, "desired"),
        (lambda: fsvs.FourierIBVS(D, 1.0, frequencies=0), fsvs.LawError, "frequencies"),
        (lambda: fsvs.FourierIBVS(D, 1.0, weights=[1.0, 2.0]), fsvs.LawError, "weights"),
        (
            lambda: fsvs.CorrespondenceFreeIBVS(D, 1.0, shift_method="nope"),
            fsvs.ShiftError,
            "shift_method",
        ),
        (lambda: fsvs.NormalContourIBVS(D, 1.0, gain=0.0), fsvs.LawError, "gain"),
        (
            lambda: fsvs.StraightLineServo(D, 1.0, rotation_gain=-2.0),
            fsvs.LawError,
            "rotation_gain",
        ),
        (lambda: fsvs.MomentsServo(D, 1.0, gain=float("nan")), fsvs.LawError, "gain"),
        (lambda: fsvs.MomentsServo(D, 1.0, invariants=("a", "b")), fsvs.MomentError, "invariants"),
        (lambda: fsvs.PBVS(gain=float("inf")), fsvs.LawError, "gain"),
        (
            lambda: fsvs.PathFollowingServo(D, 1.0, np.eye(4)[None], reach_tolerance_deg=-1.0),
            fsvs.PathError,
            "reach_tolerance_deg",
        ),
        (
            lambda: fsvs.PathFollowingServo(D, 1.0, np.eye(4)[None], weight_bounds=(2.0, 3.0)),
            fsvs.PathError,
            "weight_bounds",
        ),
        (lambda: fsvs.AdaptiveGain(0.1, 0.5, -1.0), fsvs.LawError, "slope_at_zero"),
        (lambda: fsvs.IBVS(D, 1.0).velocity(D[:10]), fsvs.ContourError, "current"),
        (lambda: fsvs.estimate_shift(D, D, method="nope"), fsvs.ShiftError, "method"),
        (lambda: fsvs.CameraIntrinsics(-1.0, 500.0, 320.0, 240.0), fsvs.CameraError, "fx"),
        (lambda: fsvs.resample_contour(D, 2), fsvs.ContourError, "n"),
        (lambda: fsvs.PBVS().velocity(np.zeros((3, 3))), fsvs.GeometryError, "cdMc"),
    ],
)
def test_errors_name_their_parameter(call, kind, parameter) -> None:
    with pytest.raises(kind) as info:
        call()
    assert isinstance(info.value, fsvs.FsvsError)
    assert info.value.parameter == parameter, str(info.value)


def test_parameter_defaults_to_none() -> None:
    assert fsvs.FsvsError.parameter is None
    assert fsvs.NoContourError("x").parameter is None
    law = fsvs.PBVS()
    with pytest.raises(fsvs.LawError) as info:
        law.velocity_from_contour(D)  # needs plane=...: a missing input, no parameter
    assert info.value.parameter is None


def test_get_all_holds_every_field() -> None:
    est = fsvs.estimate_shift(np.roll(D, -5, axis=0), D)
    d = est.get_all()
    assert set(d) == {"shift", "offset", "score", "rotation_deg", "ties", "method"}
    assert d["shift"] == est.shift and d["method"] == est.method
    rot = fsvs.estimate_rotation(D, D, axes="z")
    r = rot.get_all()
    assert set(r) == {"matrix", "angles_deg", "iterations", "converged", "scale", "history_deg"}
    np.testing.assert_array_equal(r["matrix"], rot.matrix)
    reg = fsvs.register_contours(np.roll(D, 7, axis=0), D)
    g = reg.get_all()
    assert g["shift"] == reg.shift and g["reversed"] == reg.reversed
    np.testing.assert_array_equal(g["homography"], reg.homography)


def laws():
    pose = fsvs.pose_to_matrix([0.01, -0.01, 0.02, 1.0, -1.0, 2.0])
    yield fsvs.IBVS(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.FourierIBVS(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.CorrespondenceFreeIBVS(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.NormalContourIBVS(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.StraightLineServo(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.MomentsServo(D, 1.0), lambda law, c: law.velocity(c)
    yield fsvs.PBVS(), lambda law, c: law.velocity(pose)
    yield (
        fsvs.PathFollowingServo(D, 1.0, pose[None], correspondence="given"),
        lambda law, c: law.velocity(c, pose),
    )


@pytest.mark.parametrize("index", range(8))
def test_every_law_records_its_applied_gain(index: int) -> None:
    law, step = list(laws())[index]
    current = ellipse(phase=0.0) * 1.05 + 0.01
    assert law.applied_gain == law.gain == 0.5
    step(law, current)
    assert law.applied_gain == 0.5
    law.gain = 0.25
    step(law, current)
    assert law.applied_gain == 0.25
    law.adaptive_gain = fsvs.AdaptiveGain(0.1, 0.9, 5.0)
    step(law, current)
    assert 0.1 < law.applied_gain < 0.9
    assert law.adaptive_gain is not None
    law.adaptive_gain = None
    step(law, current)
    assert law.applied_gain == 0.25
