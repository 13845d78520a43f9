"""Path following with weighted Fourier errors (paper §3.3, eqs. 27–33, Algorithm 3).

The law (``fsvs.PathFollowingServo``) has one weight per real coefficient of the
Fourier error (2N weights); ``v = M·w`` with ``M = −λ·J_F⁺·diag(e_F)`` (6 × 2N), and
each step picks ``w = argmin ‖M·w − v_des‖² + ρ‖w − 1‖²``, ``ρ = ρ_rel·tr(MMᵀ)/6``,
``v_des = λ·(Rᵀ(t_W − t_C), θu(RᵀR_W))`` toward the current waypoint.

Every expected value here is computed with numpy in this file (the point
interaction matrix from its formula, J_F by numpy's FFT, the ridge solution by a
stacked least-squares problem, θu by the Rodrigues formula).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import fsvs
import numpy as np
import pytest
from fsvs.cli import main
from fsvs.config import (
    ScenarioError,
    builtin_scenario_path,
    read_scenario_dict,
    scenario_from_dict,
    with_method,
)
from fsvs.sim import SimulationResult, Simulator, invert_pose
from fsvs.viz import plot_path_following, plot_weights, polyline_deviation

FIG4 = "paper-fig4-path-following"

#: The three-waypoint path of docs/path-following.md (cdMc poses, metres and degrees).
THREE_START = [-0.12, 0.08, -0.25, 5.0, -5.0, -15.0]
THREE_WAYPOINTS = [
    [-0.15, -0.04, -0.2, 4.0, -4.0, -10.0],
    [-0.05, -0.1, -0.15, 2.0, 2.0, -5.0],
    [0.06, -0.04, -0.08, -3.0, 0.0, 0.0],
]


# --------------------------------------------------------------------------------------------
# numpy references
# --------------------------------------------------------------------------------------------


def interaction(points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Point interaction matrix, rows x0, y0, x1, y1, ... (2N × 6), docs/conventions.md."""
    x, y = points[:, 0], points[:, 1]
    z = np.broadcast_to(np.asarray(depth, dtype=float), x.shape)
    lx = np.column_stack([-1 / z, 0 * x, x / z, x * y, -(1 + x * x), y])
    ly = np.column_stack([0 * x, -1 / z, y / z, 1 + y * y, -x * y, -x])
    out = np.empty((2 * len(x), 6))
    out[0::2], out[1::2] = lx, ly
    return out


def signed(k: int, n: int) -> int:
    return k if k <= n // 2 else k - n


def low_first_order(n: int) -> np.ndarray:
    """DFT indices in the order 0, 1, −1, 2, −2, ... (Nyquist as +N/2)."""
    return np.array(sorted(range(n), key=lambda k: (abs(signed(k, n)), signed(k, n) < 0)))


def real_form(spectrum: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Rows Re, Im of each DFT bin of ``order`` (interleaved)."""
    picked = spectrum[order]
    out = np.empty((2 * len(order),) + picked.shape[1:])
    out[0::2], out[1::2] = picked.real, picked.imag
    return out


def numpy_weight_matrix(
    current: np.ndarray, desired: np.ndarray, depth: np.ndarray, gain: float, order: np.ndarray
) -> np.ndarray:
    """``M = −λ·pinv(J_F)·diag(e_F)`` with J_F = FFT of the columns of L_x + i·L_y."""
    lmat = interaction(desired, depth)
    j_f = real_form(np.fft.fft(lmat[0::2] + 1j * lmat[1::2], axis=0), order)
    e_f = real_form(
        np.fft.fft(current[:, 0] + 1j * current[:, 1])
        - np.fft.fft(desired[:, 0] + 1j * desired[:, 1]),
        order,
    )
    return np.asarray(-gain * np.linalg.pinv(j_f) * e_f[None, :])


def so3_log(r: np.ndarray) -> np.ndarray:
    """θu of a rotation matrix (radians), angle below π."""
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = math.acos(cos)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    if angle < 1e-8:
        return vee
    return vee * angle / math.sin(angle)


def desired_twist(cdMc: np.ndarray, waypoint: np.ndarray, gain: float) -> np.ndarray:
    """``λ·(Rᵀ(t_W − t_C), θu(RᵀR_W))``."""
    r, t = cdMc[:3, :3], cdMc[:3, 3]
    return gain * np.concatenate([r.T @ (waypoint[:3, 3] - t), so3_log(r.T @ waypoint[:3, :3])])


def ridge(m: np.ndarray, v_des: np.ndarray, rho: float) -> np.ndarray:
    """``argmin ‖M·w − v_des‖² + ρ‖w − 1‖²`` as one stacked least-squares problem."""
    n2 = m.shape[1]
    a = np.vstack([m, math.sqrt(rho) * np.eye(n2)])
    b = np.concatenate([v_des, math.sqrt(rho) * np.ones(n2)])
    return np.asarray(np.linalg.lstsq(a, b, rcond=None)[0])


def angle_deg(r: np.ndarray) -> float:
    return math.degrees(float(np.linalg.norm(so3_log(r))))


# --------------------------------------------------------------------------------------------
# fixtures
# --------------------------------------------------------------------------------------------


def fig4_dict() -> dict[str, Any]:
    return copy.deepcopy(read_scenario_dict(builtin_scenario_path(FIG4)))


class Case:
    """The paper-fig4 target seen from a camera pose ``cdMc`` (true correspondence)."""

    def __init__(self) -> None:
        self.sim = Simulator(scenario_from_dict(fig4_dict()))
        self.desired = self.sim.desired
        self.depth = self.sim.desired_depths
        assert self.sim.waypoint_matrices is not None
        self.waypoints: np.ndarray = self.sim.waypoint_matrices
        self.gain = self.sim.scenario.gain

    def points(self, cdMc: np.ndarray) -> np.ndarray:
        measurement = self.sim.measure_pose(invert_pose(cdMc) @ self.sim.cdMo)
        assert measurement.visible, measurement.reason
        return measurement.true_points

    def law(self, **options: Any) -> fsvs.PathFollowingServo:
        return fsvs.PathFollowingServo(
            self.desired, self.depth, self.waypoints, gain=self.gain, **options
        )


@pytest.fixture(scope="module")
def case() -> Case:
    return Case()


@pytest.fixture(scope="module")
def start(case: Case) -> tuple[np.ndarray, np.ndarray]:
    """The fig4 start: (cdMc, current points)."""
    cdMc = case.sim.cdMc
    return cdMc, case.points(cdMc)


#: Camera poses for the unit-weight checks: the fig4 start, near waypoint 1, near the goal.
POSES = (
    [0.15, 0.1, -0.3, 0.0, 0.0, 20.0],
    [0.14, -0.04, -0.21, 3.0, -2.0, 14.0],
    [0.01, -0.005, -0.02, 0.5, 0.3, 1.0],
)


@pytest.fixture(scope="module")
def fig4() -> tuple[SimulationResult, SimulationResult]:
    """The built-in Fig. 4 run and IBVS from the same start."""
    scenario = scenario_from_dict(fig4_dict())
    return fsvs.simulate(scenario), fsvs.simulate(with_method(scenario, "ibvs"))


# --------------------------------------------------------------------------------------------
# the weighted law
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("pose", POSES)
def test_unit_weights_reproduce_fourier_ibvs(case: Case, pose: list[float]) -> None:
    current = case.points(fsvs.pose_to_matrix(np.array(pose)))
    m = case.law().weight_matrix(current)
    assert m.shape == (6, 2 * len(current))
    ones = np.ones(m.shape[1])
    fourier = fsvs.FourierIBVS(case.desired, case.depth, gain=case.gain).velocity(current)
    scale = float(np.linalg.norm(fourier))
    assert scale > 1e-4
    np.testing.assert_allclose(m @ ones, fourier, rtol=0, atol=1e-12 * scale)
    # the numpy law −λ·pinv(J_F)·diag(e_F)·1 (the order of the frequencies does not matter here)
    reference = numpy_weight_matrix(
        current, case.desired, case.depth, case.gain, np.arange(len(current))
    )
    np.testing.assert_allclose(m @ ones, reference @ ones, rtol=0, atol=1e-12 * scale)
    # all frequencies and unit weights: point IBVS (F/sqrt(N) is unitary)
    ibvs = fsvs.IBVS(case.desired, case.depth, gain=case.gain).velocity(current)
    np.testing.assert_allclose(m @ ones, ibvs, rtol=0, atol=1e-12 * scale)


def test_weight_layout_is_re_im_per_frequency_in_fourier_ibvs_order(case: Case, start) -> None:
    """Column j of M is −λ·pinv(J_F)[:, j]·e_F[j], frequencies in the order 0, 1, −1, 2, −2, ...

    docs/conventions.md ("2N weights, DFT order") and the binding's docstring of
    ``weights`` ("DFT order") say DFT order 0..N−1; the core builds its Fourier law
    with all N frequencies in the order of ``FourierIBVS.selected_frequencies``.
    This test pins the layout the core has (see docs/path-following.md).
    """
    _, current = start
    n = len(current)
    m = case.law().weight_matrix(current)
    scale = np.abs(m).max()
    order = low_first_order(n)
    selected = fsvs.FourierIBVS(case.desired, case.depth).selected_frequencies
    assert [signed(int(k), n) for k in order] == list(selected)
    reference = numpy_weight_matrix(current, case.desired, case.depth, case.gain, order)
    np.testing.assert_allclose(m, reference, rtol=0, atol=1e-12 * scale)
    dft = numpy_weight_matrix(current, case.desired, case.depth, case.gain, np.arange(n))
    assert np.abs(m - dft).max() > 0.1 * scale  # not DFT order


def test_desired_velocity_formula(case: Case, start) -> None:
    cdMc, current = start
    law = case.law()
    law.velocity(current, cdMc)
    assert law.waypoint_index == 0
    expected = desired_twist(cdMc, case.waypoints[0], case.gain)
    np.testing.assert_allclose(law.desired_velocity, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("pose", POSES[:2])
def test_tiny_regularization_achieves_the_desired_velocity(case: Case, pose: list[float]) -> None:
    """ρ → 0 is the paper's eq. 33: the achieved velocity is v_des whenever it is reachable."""
    cdMc = fsvs.pose_to_matrix(np.array(pose))
    current = case.points(cdMc)
    law = case.law(regularization=1e-12)
    v = law.velocity(current, cdMc)
    v_des = law.desired_velocity
    m = law.weight_matrix(current)
    assert np.linalg.matrix_rank(m) == 6  # every twist is reachable
    assert law.cosine == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(v - v_des) <= 1e-8 * np.linalg.norm(v_des)
    np.testing.assert_allclose(m @ law.weights, v, rtol=0, atol=1e-14)
    assert not law.bound_active


@pytest.mark.parametrize("regularization", [1e-8, 1e-5, 1e-3])
def test_closed_form_weights_equal_the_numpy_ridge_solution(
    case: Case, start, regularization: float
) -> None:
    cdMc, current = start
    law = case.law(regularization=regularization)
    v = law.velocity(current, cdMc)
    m = law.weight_matrix(current)
    rho = regularization * np.trace(m @ m.T) / 6.0
    expected = ridge(m, law.desired_velocity, rho)
    w = law.weights
    assert w.shape == (m.shape[1],)
    np.testing.assert_allclose(w, expected, rtol=0, atol=1e-12 * np.abs(expected - 1).max())
    np.testing.assert_allclose(v, m @ w, rtol=0, atol=1e-14)
    cosine = v @ law.desired_velocity / np.linalg.norm(v) / np.linalg.norm(law.desired_velocity)
    assert law.cosine == pytest.approx(cosine, abs=1e-12)


def test_weight_bounds_clamp_and_resolve_the_free_weights(case: Case, start) -> None:
    cdMc, current = start
    free_law = case.law()
    free_law.velocity(current, cdMc)
    unbounded = free_law.weights
    lo, hi = 0.0, 3.0
    assert unbounded.max() > hi  # the unbounded solution leaves the box
    assert not free_law.bound_active

    law = case.law(weight_bounds=(lo, hi))
    v = law.velocity(current, cdMc)
    w = law.weights
    assert law.bound_active
    assert np.all(w >= lo) and np.all(w <= hi)
    clamped = (w == lo) | (w == hi)
    assert clamped.any() and not clamped.all()
    # the active set: the free weights solve the ridge problem with the clamped ones fixed
    m = law.weight_matrix(current)
    mf, mc = m[:, ~clamped], m[:, clamped]
    rho = 1e-8 * np.trace(m @ m.T) / 6.0  # rho comes from the full M
    rhs = law.desired_velocity - mf @ np.ones(mf.shape[1]) - mc @ w[clamped]
    expected_free = 1.0 + mf.T @ np.linalg.solve(mf @ mf.T + rho * np.eye(6), rhs)
    np.testing.assert_allclose(w[~clamped], expected_free, rtol=0, atol=1e-8)
    np.testing.assert_allclose(v, m @ w, rtol=0, atol=1e-14)

    tight = case.law(weight_bounds=(0.5, 1.5))
    tight.velocity(current, cdMc)
    assert tight.bound_active
    assert np.all(tight.weights >= 0.5) and np.all(tight.weights <= 1.5)

    wide = case.law(weight_bounds=(-1e3, 1e3))
    wide.velocity(current, cdMc)
    assert not wide.bound_active
    np.testing.assert_allclose(wide.weights, unbounded, rtol=0, atol=1e-12)


def test_waypoint_switching(case: Case) -> None:
    """The waypoint advances only within both tolerances; it never goes back; goal = total."""
    tol_m, tol_deg = 0.01, 2.0
    w1 = fsvs.pose_to_matrix(np.array([0.1, 0.0, -0.2, 0.0, 0.0, 10.0]))
    w2 = fsvs.pose_to_matrix(np.array([0.05, -0.05, -0.1, 0.0, 0.0, 5.0]))
    w3 = fsvs.pose_to_matrix(np.array([0.05, -0.05, -0.097, 0.0, 0.0, 5.5]))  # within tol of w2
    law = fsvs.PathFollowingServo(
        case.desired,
        case.depth,
        np.stack([w1, w2, w3]),
        gain=case.gain,
        reach_tolerance_m=tol_m,
        reach_tolerance_deg=tol_deg,
    )
    assert (law.total, law.reached, law.waypoint_index) == (3, 0, 0)

    def visit(cdMc: np.ndarray) -> tuple[int, int]:
        law.velocity(case.points(cdMc), cdMc)
        return law.reached, law.waypoint_index

    def offset(base: np.ndarray, metres: float = 0.0, degrees: float = 0.0) -> np.ndarray:
        pose = base.copy()
        pose[:3, 3] += metres * np.array([0.6, 0.0, 0.8])  # a unit direction
        axis = np.array([0.0, 1.0, 0.0])
        return pose @ fsvs.pose_to_matrix(np.concatenate([[0.0, 0.0, 0.0], degrees * axis]))

    start = fsvs.pose_to_matrix(np.array([0.15, 0.1, -0.3, 0.0, 0.0, 20.0]))
    assert visit(start) == (0, 0)
    assert visit(offset(w1, metres=1.02 * tol_m)) == (0, 0)  # too far
    assert visit(offset(w1, degrees=1.02 * tol_deg)) == (0, 0)  # close, but turned too much
    assert visit(offset(w1, metres=0.98 * tol_m, degrees=0.98 * tol_deg)) == (1, 1)
    assert visit(start) == (1, 1)  # reached waypoints stay reached
    np.testing.assert_allclose(
        law.desired_velocity, desired_twist(start, w2, case.gain), rtol=0, atol=1e-12
    )
    # at w2 the camera is also within tolerance of w3: both are passed in one call
    assert visit(w2) == (3, 3)
    assert law.reached == law.total
    np.testing.assert_allclose(
        law.desired_velocity, desired_twist(w2, np.eye(4), case.gain), rtol=0, atol=1e-12
    )
    assert visit(start) == (3, 3)


def test_no_waypoints_servos_to_the_goal(case: Case, start) -> None:
    cdMc, current = start
    law = fsvs.PathFollowingServo(case.desired, case.depth, np.zeros((0, 4, 4)), gain=case.gain)
    law.velocity(current, cdMc)
    assert (law.total, law.reached, law.waypoint_index) == (0, 0, 0)
    np.testing.assert_allclose(
        law.desired_velocity, desired_twist(cdMc, np.eye(4), case.gain), rtol=0, atol=1e-12
    )


# --------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------


def _bad(case: Case, **options: Any) -> None:
    kwargs: dict[str, Any] = {"waypoints": case.waypoints, **options}
    fsvs.PathFollowingServo(case.desired, case.depth, **kwargs)


def test_bad_waypoints_raise_geometry_errors(case: Case) -> None:
    scaled = case.waypoints.copy()
    scaled[0, :3, :3] *= 1.1
    sheared = case.waypoints.copy()
    sheared[1, 0, 1] += 0.2
    flipped = case.waypoints.copy()
    flipped[0, :3, 0] *= -1.0  # det = −1
    not_homogeneous = case.waypoints.copy()
    not_homogeneous[0, 3, 0] = 0.5
    nan = case.waypoints.copy()
    nan[1, 0, 3] = np.nan
    for waypoints in (scaled, sheared, flipped, not_homogeneous, nan, np.zeros((2, 3, 3))):
        with pytest.raises(fsvs.GeometryError) as info:
            _bad(case, waypoints=waypoints)
        assert isinstance(info.value, ValueError)
        assert "waypoints" in str(info.value)


@pytest.mark.parametrize(
    ("options", "word"),
    [
        ({"reach_tolerance_m": 0.0}, "reach_tolerance_m"),
        ({"reach_tolerance_m": -0.01}, "reach_tolerance_m"),
        ({"reach_tolerance_m": math.inf}, "reach_tolerance_m"),
        ({"reach_tolerance_deg": 0.0}, "reach_tolerance_deg"),
        ({"reach_tolerance_deg": -1.0}, "reach_tolerance_deg"),
        ({"weight_bounds": (1.1, 2.0)}, "weight_bounds"),
        ({"weight_bounds": (0.0, 0.9)}, "weight_bounds"),
        ({"weight_bounds": (math.nan, 2.0)}, "weight_bounds"),
        ({"weight_bounds": (0.0, math.inf)}, "weight_bounds"),
        ({"regularization": -1e-8}, "regularization"),
        ({"regularization": math.nan}, "regularization"),
    ],
)
def test_bad_settings_raise_path_errors(case: Case, options: dict[str, Any], word: str) -> None:
    with pytest.raises(fsvs.PathError, match=word) as info:
        _bad(case, **options)
    assert isinstance(info.value, ValueError)


def test_a_bad_current_pose_raises_a_geometry_error(case: Case, start) -> None:
    cdMc, current = start
    law = case.law()
    scaled = cdMc.copy()
    scaled[:3, :3] *= 2.0
    with pytest.raises(fsvs.GeometryError, match="cdMc"):
        law.velocity(current, scaled)
    with pytest.raises(fsvs.ContourError):
        law.velocity(current[:7], cdMc)


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("weight_bounds", [1.5, 2.0], "lo <= 1 <= hi"),
        ("weight_bounds", [0.0, 0.5], "lo <= 1 <= hi"),
        ("weight_bounds", [0.5], "two finite numbers"),
        ("weight_bounds", "wide", "two finite numbers"),
        ("weight_bounds", [0.0, "x"], "two finite numbers"),
        ("reach_tolerance_m", 0.0, "positive"),
        ("reach_tolerance_deg", -1.0, "positive"),
    ],
)
def test_bad_path_keys_in_a_scenario(key: str, value: Any, expected: str) -> None:
    data = fig4_dict()
    data["path"][key] = value
    with pytest.raises(ScenarioError, match=expected) as info:
        scenario_from_dict(data)
    assert info.value.key == f"path.{key}"


@pytest.mark.parametrize("bounds", [(0.0, 3.0), (0.5, 1.5), (0.9, 1.1)])
def test_bounded_weights_are_the_box_qp_optimum(case: Case, start, bounds) -> None:
    """The bounded weights minimise ||M w - v_des||^2 + rho ||w - 1||^2 over the box: they
    satisfy the KKT conditions, and no feasible point found by a long projected-gradient
    run in numpy (from the core's answer and from w = 1) does better."""
    cdMc, current = start
    lo, hi = bounds
    law = case.law(weight_bounds=bounds)
    law.velocity(current, cdMc)
    w = law.weights
    m = law.weight_matrix(current)
    vd = law.desired_velocity
    rho = 1e-8 * np.trace(m @ m.T) / 6.0

    def objective(x: np.ndarray) -> float:
        return float(np.sum((m @ x - vd) ** 2) + rho * np.sum((x - 1.0) ** 2))

    grad = 2.0 * (m.T @ (m @ w - vd)) + 2.0 * rho * (w - 1.0)
    scale = np.abs(grad).max() + 1e-300
    inside = (w > lo + 1e-12) & (w < hi - 1e-12)
    # KKT: zero gradient inside, pushing outwards at the bounds
    assert np.all(np.abs(grad[inside]) <= 1e-6 * scale + 1e-12)
    assert np.all(grad[w <= lo + 1e-12] >= -1e-6 * scale - 1e-12)
    assert np.all(grad[w >= hi - 1e-12] <= 1e-6 * scale + 1e-12)
    lipschitz = 2.0 * (np.linalg.norm(m, 2) ** 2 + rho)
    for x in (w.copy(), np.ones_like(w)):
        for _ in range(20000):
            gradient = 2.0 * (m.T @ (m @ x - vd)) + 2.0 * rho * (x - 1.0)
            x = np.clip(x - gradient / lipschitz, lo, hi)
        assert objective(w) <= objective(x) * (1 + 1e-9) + 1e-18


def test_weight_bounds_in_a_scenario_reach_the_law() -> None:
    data = fig4_dict()
    data["path"]["weight_bounds"] = [0.0, 3]
    data["max_iterations"] = 3
    scenario = scenario_from_dict(data)
    assert scenario.path is not None and scenario.path.weight_bounds == (0.0, 3.0)
    result = fsvs.simulate(scenario)
    assert result.bound_active is not None and result.bound_active.shape == (4,)
    assert result.bound_active.all()
    assert result.weights is not None and np.nanmax(result.weights) <= 3.0
    assert scenario_from_dict(fig4_dict()).path.weight_bounds is None  # type: ignore[union-attr]


# --------------------------------------------------------------------------------------------
# simulated runs
# --------------------------------------------------------------------------------------------


def test_paper_fig4_follows_the_path(fig4, capsys) -> None:
    result, ibvs = fig4
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-4
    assert result.final_rotation_error_deg < 0.01
    assert result.waypoints is not None and result.waypoint_positions is not None
    assert result.waypoints["total"] == 2 and result.waypoints["reached"] == 2
    deviation = float(result.waypoints["max_path_deviation_m"])
    assert deviation <= 15e-3
    polyline = np.vstack([result.camera_positions[:1], result.waypoint_positions, np.zeros((1, 3))])
    assert float(polyline_deviation(result.camera_positions, polyline).max()) == pytest.approx(
        deviation, abs=1e-12
    )
    assert ibvs.status == "converged", ibvs.stop_reason
    np.testing.assert_allclose(ibvs.camera_positions[0], result.camera_positions[0], atol=1e-12)
    ibvs_deviation = float(polyline_deviation(ibvs.camera_positions, polyline).max())
    with capsys.disabled():
        print(
            f"\n[fig4] path following: {result.iterations} iterations, "
            f"{result.final_translation_error_m:.2e} m, {result.final_rotation_error_deg:.2e} deg, "
            f"{result.waypoints['reached']}/{result.waypoints['total']} waypoints, "
            f"max path deviation {deviation * 1e3:.2f} mm, "
            f"min cosine {np.nanmin(result.cosines):.6f}; "  # type: ignore[arg-type]
            f"IBVS: {ibvs.iterations} iterations, {ibvs.final_translation_error_m:.2e} m, "
            f"{ibvs.final_rotation_error_deg:.2e} deg, {ibvs_deviation * 1e3:.1f} mm from the "
            f"polyline, {ibvs.max_line_deviation_m * 1e3:.1f} mm from the straight line"
        )
    assert ibvs_deviation > 5.0 * deviation


def test_fig4_records_the_weights(fig4, case: Case, tmp_path: Path) -> None:
    result, _ = fig4
    t = result.iterations + 1
    n2 = 2 * case.sim.n_points
    assert result.weights is not None and result.weights.shape == (t, n2)
    assert result.desired_velocities is not None and result.desired_velocities.shape == (t, 6)
    assert result.bound_active is not None and result.bound_active.shape == (t,)
    assert result.bound_active.dtype == np.bool_ and not result.bound_active.any()
    assert np.all(np.isfinite(result.weights)) and np.all(np.isfinite(result.desired_velocities))
    frequencies = result.weight_frequencies
    assert frequencies is not None
    order = low_first_order(case.sim.n_points)
    assert list(frequencies) == [signed(int(k), len(order)) for k in order for _ in (0, 1)]
    # the recorded weights and desired twists are the law's at each sample
    law = case.law()
    for k in (0, 100, len(result.weights) // 2, t - 2):
        m = law.weight_matrix(result.points[k])
        # (the run's law registered each contour from the last frame's homography, this
        # fresh one from scratch: the two registrations agree to ~1e-10)
        np.testing.assert_allclose(m @ result.weights[k], result.velocities[k], atol=1e-9)
        cdMc = result.cdMo @ invert_pose(result.poses[k])
        target = result.waypoint_index[k]  # type: ignore[index]
        waypoint = case.waypoints[target] if target < len(case.waypoints) else np.eye(4)
        # the law's pose comes from the contour registration (exact to ~1e-9)
        np.testing.assert_allclose(
            result.desired_velocities[k], desired_twist(cdMc, waypoint, case.gain), atol=1e-9
        )
    # the waypoint index advances one at a time, only within the tolerances, to the goal
    index = result.waypoint_index
    assert index is not None and index[0] == 0 and index[-1] == 2
    steps = np.diff(index)
    assert set(np.unique(steps)) <= {0, 1}
    tolerance = case.sim.scenario.path.reach_tolerance_m  # type: ignore[union-attr]
    for k in np.flatnonzero(steps) + 1:
        cdMc = result.cdMo @ invert_pose(result.poses[k])
        before = result.cdMo @ invert_pose(result.poses[k - 1])
        waypoint = case.waypoints[index[k - 1]]
        assert np.linalg.norm(cdMc[:3, 3] - waypoint[:3, 3]) <= tolerance
        assert angle_deg(cdMc[:3, :3].T @ waypoint[:3, :3]) <= 1.0
        assert np.linalg.norm(before[:3, 3] - waypoint[:3, 3]) > tolerance or (
            angle_deg(before[:3, :3].T @ waypoint[:3, :3]) > 1.0
        )
    # saved with the trajectory
    result.save(tmp_path)
    with np.load(tmp_path / "trajectory.npz") as npz:
        for key in ("weights", "weight_frequencies", "desired_velocities", "bound_active"):
            np.testing.assert_array_equal(npz[key], getattr(result, key))
    assert set(json.loads((tmp_path / "result.json").read_text())) >= {"waypoints"}


def test_a_three_waypoint_path(capsys) -> None:
    data = fig4_dict()
    data["name"] = "three-waypoints"
    data["start"] = {"cdMc": THREE_START}
    data["path"]["waypoints"] = THREE_WAYPOINTS
    scenario = scenario_from_dict(data)
    result = fsvs.simulate(scenario)
    assert result.status == "converged", result.stop_reason
    assert result.waypoints is not None and result.waypoint_positions is not None
    assert result.waypoints["reached"] == 3 and result.waypoints["total"] == 3
    deviation = float(result.waypoints["max_path_deviation_m"])
    ibvs = fsvs.simulate(with_method(scenario, "ibvs"))
    polyline = np.vstack([result.camera_positions[:1], result.waypoint_positions, np.zeros((1, 3))])
    ibvs_deviation = float(polyline_deviation(ibvs.camera_positions, polyline).max())
    with capsys.disabled():
        print(
            f"\n[three waypoints] {result.iterations} iterations, "
            f"{result.final_translation_error_m:.2e} m, {result.final_rotation_error_deg:.2e} deg, "
            f"3/3 waypoints, max path deviation {deviation * 1e3:.2f} mm, "
            f"min cosine {np.nanmin(result.cosines):.6f}; "  # type: ignore[arg-type]
            f"IBVS: {ibvs.status}, {ibvs.iterations} iterations, "
            f"{ibvs.final_translation_error_m:.2e} m, {ibvs.final_rotation_error_deg:.2e} deg, "
            f"{ibvs_deviation * 1e3:.1f} mm from the polyline"
        )
    assert deviation <= 15e-3
    assert result.final_translation_error_m < 1e-4 and result.final_rotation_error_deg < 0.01
    assert ibvs_deviation > 5.0 * deviation


# --------------------------------------------------------------------------------------------
# figures and the command line
# --------------------------------------------------------------------------------------------


def test_fig4_figures(fig4, tmp_path: Path) -> None:
    result, ibvs = fig4
    for path in (
        plot_path_following(result, ibvs, tmp_path / "path_following.png"),
        plot_weights(result, tmp_path / "weights.png"),
    ):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="path-following"):
        plot_path_following(ibvs, ibvs, tmp_path / "x.png")
    with pytest.raises(ValueError, match="weights"):
        plot_weights(ibvs, tmp_path / "x.png")


def test_cli_run_writes_the_path_following_figures(tmp_path: Path) -> None:
    data = fig4_dict()
    data.update(name="tiny-path", gain=1.0, tolerance=1e-5, max_iterations=400)
    data["target"]["n_points"] = 32
    data["start"] = {"cdMc": [0.03, 0.0, -0.04, 0.0, 0.0, 4.0]}
    data["path"]["waypoints"] = [[0.03, -0.03, -0.02, 0.0, 0.0, 2.0]]
    lines = ["name = 'tiny-path'", "method = 'path-following'"]
    for key in ("gain", "dt", "max_iterations", "tolerance"):
        lines.append(f"{key} = {data[key]!r}")
    for table in ("camera", "target", "desired", "start", "path"):
        lines.append(f"[{table}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in data[table].items()]
    scenario = tmp_path / "tiny.toml"
    scenario.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--quiet"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"weights.png", "path_following.png", "summary.png", "trajectory.npz"} <= names
    with np.load(out / "trajectory.npz") as npz:
        assert npz["weights"].shape == (len(npz["time"]), 64)
