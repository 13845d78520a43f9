"""Straight Cartesian paths (paper §3.2, Algorithm 2; docs/straight-line.md).

The expected values are computed here with numpy, independently of the core:
Rodrigues rotations, the exact infinite-homography warp, its first- and
second-order Taylor expansions, pinhole projections of a planar target, and a
free-flying simulation loop (the SE(3) exponential by a power series from
conftest).  Conventions (docs/conventions.md): camera frame x right, y down, z forward;
``estimate_rotation(current, desired)`` returns ``R = dRc`` with
``x_d = pi(R [x_c; 1])`` for a pure rotation; velocity screws of the camera in the
camera frame; the camera centre in the desired camera frame is the translation of
``cdMc = cdMo @ inv(cMo)``.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import fsvs
import numpy as np
import pytest
from conftest import blob, coef_strategy, rigid_inverse, se3_exp_series, skew
from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
from fsvs.viz.paper_figures import orbit_start
from hypothesis import given, settings
from hypothesis import strategies as st

FIVE_DOF = ["tx", "ty", "tz", "rx", "rz"]
DOF_NAMES = ("tx", "ty", "tz", "rx", "ry", "rz")

# --------------------------------------------------------------------------------------------
# independent geometry


def rodrigues(theta_u: Sequence[float]) -> np.ndarray:
    """exp([theta_u]x) by Rodrigues' formula (radians)."""
    w = np.asarray(theta_u, dtype=float)
    angle = float(np.linalg.norm(w))
    if angle == 0.0:
        return np.eye(3)
    k = skew(w / angle)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def log_rotation(r: np.ndarray) -> np.ndarray:
    """theta-u (radians) of a rotation matrix, for angles below pi."""
    cosine = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    sine = float(np.linalg.norm(axis))
    angle = math.atan2(sine, float(cosine))
    return np.zeros(3) if sine == 0.0 else axis / sine * angle


def angle_deg(r: np.ndarray) -> float:
    return math.degrees(float(np.linalg.norm(log_rotation(r))))


def homogeneous(points: np.ndarray) -> np.ndarray:
    return np.column_stack([points, np.ones(len(points))])


def exact_warp(points: np.ndarray, r: np.ndarray) -> np.ndarray:
    """x' = pi(R [x; 1]) row by row."""
    h = homogeneous(points) @ r.T
    return h[:, :2] / h[:, 2:3]


def taylor_reference(points: np.ndarray, theta_u: np.ndarray, order: int) -> np.ndarray:
    """Taylor expansion in t at t = 0, evaluated at t = 1, of pi(exp(t [w]x) [x; 1]).

    exp(tK) p = p + t K p + t^2/2 K^2 p + ...; with numerator n(t) (first two
    coordinates) and denominator d(t) = 1 + t d1 + t^2/2 d2 + ...:
    n/d = n0 + t (n1 - n0 d1) + t^2 (n2/2 - n1 d1 + n0 d1^2 - n0 d2/2) + O(t^3).
    """
    k = skew(np.asarray(theta_u, dtype=float))
    p = homogeneous(points)
    a1 = p @ k.T
    a2 = a1 @ k.T
    n0, n1, n2 = p[:, :2], a1[:, :2], a2[:, :2]
    d1, d2 = a1[:, 2:3], a2[:, 2:3]
    out = n0 + (n1 - n0 * d1)
    if order >= 2:
        out = out + (n2 / 2.0 - n1 * d1 + n0 * d1**2 - n0 * d2 / 2.0)
    return out


def first_order_formula(points: np.ndarray, w: np.ndarray) -> np.ndarray:
    """docs/conventions.md: dx = -wx xy + wy (1 + x^2) - wz y, etc."""
    x, y = points[:, 0], points[:, 1]
    dx = -w[0] * x * y + w[1] * (1.0 + x * x) - w[2] * y
    dy = -w[0] * (1.0 + y * y) + w[1] * x * y + w[2] * x
    return np.column_stack([x + dx, y + dy])


def pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """[tx, ty, tz, theta-u in degrees] -> 4x4."""
    m = np.eye(4)
    m[:3, :3] = rodrigues(np.radians(pose[3:]))
    m[:3, 3] = pose[:3]
    return m


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return np.linalg.norm(points - a, axis=1)
    t = np.clip((points - a) @ ab / length2, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


# --------------------------------------------------------------------------------------------
# an independent free-flying simulation


#: A smooth asymmetric blob of radius ~0.08 m (the object plane z = 0), 64 points.
BLOB_COEFS = np.array([[0.12, -0.06], [0.07, 0.05], [-0.05, 0.08], [0.06, -0.05], [0.05, 0.05]])
OBJECT = blob(BLOB_COEFS, 64, size=0.08)
OBJECT_3D = np.column_stack([OBJECT, np.zeros(len(OBJECT))])
CDMO = pose_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def view(cMo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = OBJECT_3D @ cMo[:3, :3].T + cMo[:3, 3]
    return p[:, :2] / p[:, 2:3], p[:, 2]


DESIRED, DESIRED_DEPTH = view(CDMO)


class Run:
    def __init__(self, centres: np.ndarray, velocities: np.ndarray, final_cdMc: np.ndarray):
        self.centres = centres
        self.velocities = velocities
        self.final_cdMc = final_cdMc

    @property
    def translation_error(self) -> float:
        return float(np.linalg.norm(self.final_cdMc[:3, 3]))

    @property
    def rotation_error_deg(self) -> float:
        return angle_deg(self.final_cdMc[:3, :3])

    @property
    def max_line_deviation(self) -> float:
        return float(np.max(segment_distance(self.centres, self.centres[0], np.zeros(3))))


def simulate(law, start_cdMc: Sequence[float], steps: int, dt: float) -> Run:
    """cMo <- inv(exp(v dt)) cMo from cMo = inv(cdMc) cdMo; asserts the target stays in front."""
    cMo = rigid_inverse(pose_matrix(start_cdMc)) @ CDMO
    centres, velocities = [], []
    for _ in range(steps):
        points, depths = view(cMo)
        assert np.all(depths > 0.0)
        centres.append((CDMO @ rigid_inverse(cMo))[:3, 3])
        v = np.asarray(law.velocity(points), dtype=float)
        velocities.append(v)
        cMo = rigid_inverse(se3_exp_series(v * dt)) @ cMo
    centres.append((CDMO @ rigid_inverse(cMo))[:3, 3])
    return Run(np.array(centres), np.array(velocities), CDMO @ rigid_inverse(cMo))


def orbit_pose(tilt_deg: float, axis_deg: float, inplane_deg: float = 15.0) -> list[float]:
    """R = exp(tilt (cos a, sin a, 0)) Rz(inplane), c = (0,0,1) - R (0,0,1): [c, theta-u deg]."""
    a = math.radians(axis_deg)
    r = rodrigues(math.radians(tilt_deg) * np.array([math.cos(a), math.sin(a), 0.0]))
    r = r @ rodrigues([0.0, 0.0, math.radians(inplane_deg)])
    centre = np.array([0.0, 0.0, 1.0]) - r @ np.array([0.0, 0.0, 1.0])
    return [*centre, *np.degrees(log_rotation(r))]


# --------------------------------------------------------------------------------------------
# (a) the linearization against the exact warp


OFF_CENTRE = blob(BLOB_COEFS, 64, size=0.12) + np.array([0.1, -0.06])


def test_warp_rotation_is_the_infinite_homography() -> None:
    r = rodrigues([0.2, -0.3, 0.4])
    np.testing.assert_allclose(
        fsvs.warp_rotation(OFF_CENTRE, r), exact_warp(OFF_CENTRE, r), rtol=0, atol=1e-14
    )


@pytest.mark.parametrize("theta_u", [[0.05, 0.0, 0.0], [0.0, -0.08, 0.0], [0.03, 0.04, -0.06]])
def test_taylor_warp_is_the_taylor_expansion(theta_u: list[float]) -> None:
    w = np.array(theta_u)
    first = fsvs.taylor_warp(OFF_CENTRE, w, order=1)
    np.testing.assert_allclose(first, taylor_reference(OFF_CENTRE, w, 1), rtol=0, atol=1e-15)
    np.testing.assert_allclose(first, first_order_formula(OFF_CENTRE, w), rtol=0, atol=1e-15)
    second = fsvs.taylor_warp(OFF_CENTRE, w, order=2)
    np.testing.assert_allclose(second, taylor_reference(OFF_CENTRE, w, 2), rtol=0, atol=1e-14)


@pytest.mark.parametrize("axis", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, -0.48, 0.64]])
def test_taylor_errors_are_of_second_and_third_order(axis: list[float]) -> None:
    u = np.array(axis) / np.linalg.norm(axis)
    errors = {1: [], 2: []}
    for degrees in (2.0, 1.0, 0.5):
        w = math.radians(degrees) * u
        exact = exact_warp(OFF_CENTRE, rodrigues(w))
        for order in (1, 2):
            approx = fsvs.taylor_warp(OFF_CENTRE, w, order=order)
            errors[order].append(float(np.max(np.linalg.norm(approx - exact, axis=1))))
    for order, expected in ((1, 4.0), (2, 8.0)):
        e = errors[order]
        ratios = [e[0] / e[1], e[1] / e[2]]
        assert all(0.85 * expected < q < 1.15 * expected for q in ratios), (order, ratios)
    # and the second order is the better approximation
    assert all(b < 0.2 * a for a, b in zip(errors[1], errors[2]))


# --------------------------------------------------------------------------------------------
# (b) rotation recovery on synthetic pure rotations


def pure_rotation_views(
    coefs: np.ndarray, size: float, centre: tuple[float, float], theta_u: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired points (target at depth 1) and the view from the camera rotated by dRc."""
    desired = blob(coefs, 64, size=size) + np.asarray(centre)
    r = rodrigues(theta_u)
    current = exact_warp(desired, r.T)  # P_c = R^T P_d
    return current, desired, r


def check_estimate(estimate, true: np.ndarray) -> None:
    r = np.asarray(estimate.matrix)
    np.testing.assert_allclose(r.T @ r, np.eye(3), rtol=0, atol=1e-12)
    assert abs(np.linalg.det(r) - 1.0) < 1e-12
    np.testing.assert_allclose(estimate.angles_deg, np.degrees(log_rotation(r)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.asarray(estimate.history_deg)[-1], estimate.angles_deg, rtol=0, atol=1e-9
    )
    assert estimate.converged
    assert angle_deg(r @ true.T) < 0.01


directions = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: np.linalg.norm(v) > 0.2
)
sizes = st.floats(0.06, 0.2)
centres = st.tuples(st.floats(-0.12, 0.12), st.floats(-0.12, 0.12))
angles = st.floats(0.5, 30.0)
frequency_counts = st.sampled_from([None, 12, 24])


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    coefs=coef_strategy,
    size=sizes,
    centre=centres,
    direction=directions,
    degrees=angles,
    frequencies=frequency_counts,
)
def test_pure_model_recovers_any_rotation(
    coefs, size, centre, direction, degrees, frequencies
) -> None:
    w = math.radians(degrees) * np.array(direction) / np.linalg.norm(direction)
    current, desired, true = pure_rotation_views(coefs, size, centre, w)
    estimate = fsvs.estimate_rotation(
        current, desired, axes="xyz", model="pure", frequencies=frequencies
    )
    check_estimate(estimate, true)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    coefs=coef_strategy,
    size=sizes,
    centre=centres,
    azimuth=st.floats(0.0, 360.0),
    degrees=angles,
    frequencies=frequency_counts,
)
def test_general_model_recovers_in_plane_axes(
    coefs, size, centre, azimuth, degrees, frequencies
) -> None:
    a = math.radians(azimuth)
    w = math.radians(degrees) * np.array([math.cos(a), math.sin(a), 0.0])
    current, desired, true = pure_rotation_views(coefs, size, centre, w)
    estimate = fsvs.estimate_rotation(
        current, desired, axes="xy", model="general", frequencies=frequencies
    )
    check_estimate(estimate, true)


@pytest.mark.parametrize(
    "axes, direction", [("x", [1, 0, 0]), ("y", [0, 1, 0]), ("xy", [1, 1, 0]), ("xyz", [1, 1, 1])]
)
@pytest.mark.parametrize("degrees", [1.0, 10.0, 30.0])
def test_single_axis_sets(axes: str, direction: list[float], degrees: float) -> None:
    """Each axis set on a rotation about its own axis; the unestimated axes stay 0."""
    w = math.radians(degrees) * np.array(direction, dtype=float) / np.linalg.norm(direction)
    current, desired, true = pure_rotation_views(BLOB_COEFS, 0.1, (0.03, -0.02), w)
    for model in ("pure", "general"):
        estimate = fsvs.estimate_rotation(current, desired, axes=axes, model=model)
        check_estimate(estimate, true)
        for index, name in enumerate("xyz"):
            if name not in axes:
                assert estimate.angles_deg[index] == 0.0


def test_one_taylor_step_is_worse_than_the_iteration() -> None:
    w = math.radians(20.0) * np.array([0.8, 0.6, 0.0])
    current, desired, true = pure_rotation_views(BLOB_COEFS, 0.1, (0.0, 0.0), w)
    one = fsvs.estimate_rotation(current, desired, axes="xy", model="pure", max_iterations=1)
    full = fsvs.estimate_rotation(current, desired, axes="xy", model="pure")
    assert one.iterations == 1 and full.iterations > 1
    assert angle_deg(one.matrix @ true.T) > 0.1
    assert angle_deg(full.matrix @ true.T) < 1e-6


# --------------------------------------------------------------------------------------------
# (c) servo convergence


GAIN, DT = 1.0, 0.1  # lambda * dt = 0.1: about 100 steps per decade-5 of error


@pytest.mark.parametrize(
    "dof, start",
    [
        (FIVE_DOF, [0.08, 0.04, -0.2, 10.0, 0.0, 10.0]),
        (FIVE_DOF, [-0.05, 0.03, 0.1, -8.0, 0.0, 15.0]),
        (None, [0.05, -0.04, -0.1, 5.0, -8.0, 12.0]),
        (None, [-0.06, 0.02, 0.15, -6.0, 10.0, -20.0]),
    ],
)
def test_straight_line_servo_converges(dof: Optional[list[str]], start: list[float]) -> None:
    law = fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, gain=GAIN, dof=dof)
    assert law.estimator == ("fourier" if dof == FIVE_DOF else "homography")
    run = simulate(law, start, steps=160, dt=DT)
    assert run.translation_error < 1e-4 and run.rotation_error_deg < 0.01
    if dof == FIVE_DOF:
        assert np.all(run.velocities[:, 4] == 0.0)


def test_paper_fig2_is_straighter_than_fig3() -> None:
    def load(name: str, **changes):
        data = read_scenario_dict(builtin_scenario_path(name))
        data.update(changes)
        return scenario_from_dict(data, source=name)

    straight = fsvs.simulate(load("paper-fig2-straight-line-5dof"))
    # IBVS's largest deviation is reached long before 600 iterations (its run ends at a
    # 5-DOF plateau above the tolerance: max_iterations after 3000).
    ibvs = fsvs.simulate(load("paper-fig3-ibvs-5dof", max_iterations=600))
    assert straight.converged
    cdMc = CDMO @ rigid_inverse(straight.poses[-1])
    assert np.linalg.norm(cdMc[:3, 3]) < 1e-4 and angle_deg(cdMc[:3, :3]) < 0.01
    deviations = []
    for result in (straight, ibvs):
        centres = np.array([(result.cdMo @ rigid_inverse(p))[:3, 3] for p in result.poses])
        np.testing.assert_allclose(centres[0], [0.08, 0.04, -0.2], atol=1e-12)
        deviation = float(np.max(segment_distance(centres, centres[0], np.zeros(3))))
        assert deviation == pytest.approx(result.max_line_deviation_m, rel=1e-9)
        deviations.append(deviation)
    assert deviations[0] < 0.1 * deviations[1]
    # (f) the 5-DOF mask: ry is exactly 0 at every step
    assert np.all(straight.velocities[:, 4] == 0.0)


# --------------------------------------------------------------------------------------------
# (d) 6-DOF starts orbiting the target, (e) the 90 degree turn about the optical axis


@pytest.mark.parametrize("tilt, axis", [(20.0, 0.0), (30.0, 120.0), (25.0, 250.0)])
def test_orbit_starts_straighter_than_ibvs(tilt: float, axis: float) -> None:
    start = orbit_pose(tilt, axis)
    np.testing.assert_allclose(orbit_start(tilt, axis), start, atol=1e-12)
    straight = simulate(fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, gain=GAIN), start, 160, DT)
    ibvs = simulate(fsvs.IBVS(DESIRED, DESIRED_DEPTH, gain=GAIN), start, 160, DT)
    assert straight.translation_error < 1e-4 and straight.rotation_error_deg < 0.01
    assert straight.max_line_deviation <= 0.3 * ibvs.max_line_deviation


def test_pure_turn_about_the_optical_axis() -> None:
    start = [0.0, 0.0, 0.0, 0.0, 0.0, 90.0]
    straight = simulate(fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, gain=GAIN), start, 160, DT)
    ibvs = simulate(fsvs.IBVS(DESIRED, DESIRED_DEPTH, gain=GAIN), start, 160, DT)
    assert straight.translation_error < 1e-4 and straight.rotation_error_deg < 0.01
    # the start is the goal's centre: the deviation is the distance from it.  IBVS backs
    # away along the optical axis (the classic retreat); the straight line turns in place.
    assert 0.25 < ibvs.max_line_deviation < 0.45
    assert straight.max_line_deviation <= 0.05 * ibvs.max_line_deviation


# --------------------------------------------------------------------------------------------
# (f) DOF masks, (g) the correspondence search


def perspective_view(pose: Sequence[float]) -> np.ndarray:
    return view(rigid_inverse(pose_matrix(pose)) @ CDMO)[0]


GENERIC = [0.04, -0.03, -0.08, 6.0, -7.0, 12.0]


@pytest.mark.parametrize(
    "dof",
    [
        FIVE_DOF,
        ["tx", "ty", "tz", "rx", "ry"],
        ["tx", "ty", "tz", "rz"],
        ["tx", "ty", "rx", "ry", "rz"],
        ["tz", "rx", "ry", "rz"],
        ["rx", "ry", "rz"],
        ["tx", "ty", "tz"],
    ],
)
@pytest.mark.parametrize("estimator", ["auto", "fourier", "homography"])
def test_masked_axes_are_exactly_zero(dof: list[str], estimator: str) -> None:
    law = fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, dof=dof, estimator=estimator)
    v = law.velocity(perspective_view(GENERIC))
    for index, name in enumerate(DOF_NAMES):
        if name not in dof:
            assert v[index] == 0.0, (name, v)
    assert np.all(np.isfinite(v)) and np.any(v != 0.0)


@pytest.mark.parametrize("dof", [FIVE_DOF, None])
@pytest.mark.parametrize("roll", [0, 7, 41])
def test_affine_shift_recovers_the_correspondence(dof: Optional[list[str]], roll: int) -> None:
    current = perspective_view(GENERIC if dof is None else [0.04, -0.03, -0.08, 6.0, 0.0, 12.0])
    aligned = fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, dof=dof, correspondence="given")
    searching = fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, dof=dof, shift_method="affine")
    expected = aligned.velocity(current)
    got = searching.velocity(np.roll(current, roll, axis=0))
    assert searching.shift == roll
    assert searching.correspondence == "shift"
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # the default, the registration, recovers it as well (to its 1e-9 exactness)
    registering = fsvs.StraightLineServo(DESIRED, DESIRED_DEPTH, dof=dof)
    assert registering.correspondence == "registration"
    got = registering.velocity(np.roll(current, roll, axis=0))
    assert registering.shift == roll
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(registering.aligned, current, rtol=0, atol=1e-9)
