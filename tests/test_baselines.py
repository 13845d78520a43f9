"""Baselines: image moments (Tahri & Chaumette 2005), PBVS, and the adaptive gain.

Every check is against an independent computation written here in numpy: Green's
theorem by Gauss-Legendre quadrature for the moments, central finite differences
of re-projected contours for the interaction matrices, the closed-form PBVS law,
and the adaptive-gain formula.
"""

from __future__ import annotations

import math
from typing import Any

import fsvs
import numpy as np
import pytest
from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
from fsvs.sim import Simulator, simulate

INVARIANTS = ("r1", "r2", "c30", "c21", "c40", "c31", "c22", "sx", "sy")


def blob(n: int = 160, seed: int = 0, size: float = 0.08) -> np.ndarray:
    """A smooth star-shaped planar target (metres, z = 0), not symmetric."""
    rng = np.random.default_rng(seed)
    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = np.ones(n)
    for h in range(2, 6):
        a, b = rng.normal(0.0, 0.2 / h, 2)
        r += a * np.cos(h * th) + b * np.sin(h * th)
    pts = size * np.stack([r * np.cos(th), r * np.sin(th), np.zeros(n)], axis=1)
    return pts


def project(cMo: np.ndarray, pts: np.ndarray) -> np.ndarray:
    cam = pts @ cMo[:3, :3].T + cMo[:3, 3]
    return cam[:, :2] / cam[:, 2:3]


def plane_abc(cMo: np.ndarray) -> tuple[float, float, float]:
    """1/Z = A x + B y + C for the plane z = 0 of the object frame."""
    n = cMo[:3, 2]
    d = float(n @ cMo[:3, 3])
    return (float(n[0] / d), float(n[1] / d), float(n[2] / d))


def gl_moments(pts: np.ndarray, order: int) -> np.ndarray:
    """m_ij by Green's theorem, m_ij = closed integral of x^(i+1) y^j / (i+1) dy,
    with 10-point Gauss-Legendre per edge (exact for these polynomial degrees)."""
    t, w = np.polynomial.legendre.leggauss(10)
    t, w = 0.5 * (t + 1.0), 0.5 * w
    p0, p1 = pts, np.roll(pts, -1, axis=0)
    x = p0[:, :1] + t * (p1[:, :1] - p0[:, :1])
    y = p0[:, 1:2] + t * (p1[:, 1:2] - p0[:, 1:2])
    dy = (p1[:, 1] - p0[:, 1])[:, None]
    out = np.zeros((order + 1, order + 1))
    for i in range(order + 1):
        for j in range(order + 1 - i):
            out[i, j] = np.sum(w * x ** (i + 1) * y**j / (i + 1) * dy)
    return out * np.sign(out[0, 0])


# -- moments -----------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_polygon_moments_match_greens_theorem(seed: int) -> None:
    cMo = fsvs.pose_to_matrix([0.01 * seed, -0.02, 0.9, 10.0 * seed, -8.0, 20.0])
    x = project(cMo, blob(seed=seed))
    m = fsvs.polygon_moments(x, 6)
    ref = gl_moments(x, 6)
    assert np.allclose(m, ref, rtol=1e-11, atol=1e-16)
    # any starting point, either orientation
    other = fsvs.polygon_moments(np.roll(x[::-1], 17, axis=0), 6)
    assert np.allclose(other, m, rtol=1e-12, atol=1e-17)


@pytest.mark.parametrize("names", [("r1", "r2"), ("c30", "c21"), ("c40", "c31"), ("c22", "sx")])
@pytest.mark.parametrize(
    "pose", [[0.02, -0.03, 0.9, 15.0, -10.0, 30.0], [-0.05, 0.0, 1.2, -25, 5, -60]]
)
def test_moment_interaction_matrix_matches_finite_differences(
    names: tuple[str, str], pose: list[float]
) -> None:
    pts = blob(seed=1)
    cMo = fsvs.pose_to_matrix(pose)
    abc = plane_abc(cMo)
    a_star, z_star = 0.02, 1.0
    s, L, got, _ = fsvs.moment_features(project(cMo, pts), a_star, z_star, abc, names, 2)
    assert got == names and s.shape == (6,) and L.shape == (6, 6)
    h = 1e-6
    fd = np.zeros((6, 6))
    for k in range(6):
        twist = np.zeros(6)
        twist[k] = h
        plus = np.linalg.inv(fsvs.se3_exp(twist)) @ cMo  # camera moved by +h along axis k
        minus = np.linalg.inv(fsvs.se3_exp(-twist)) @ cMo
        sp, _, _, _ = fsvs.moment_features(
            project(plus, pts), a_star, z_star, plane_abc(plus), names, 2
        )
        sm, _, _, _ = fsvs.moment_features(
            project(minus, pts), a_star, z_star, plane_abc(minus), names, 2
        )
        d = sp - sm
        d[5] = (d[5] + np.pi / 2) % np.pi - np.pi / 2
        fd[:, k] = d / (2 * h)
    scale = np.abs(L).max(axis=1, keepdims=True)
    assert np.all(np.abs(L - fd) <= 1e-6 * np.maximum(scale, 1e-3)), np.abs(L - fd).max()


def test_moment_features_definitions_and_similarity_invariance() -> None:
    x = project(fsvs.pose_to_matrix([0.0, 0.0, 1.0, 8.0, -5.0, 0.0]), blob(seed=2))
    m = gl_moments(x, 3)
    a = m[0, 0]
    xg, yg = m[1, 0] / a, m[0, 1] / a
    u, v = x[:, 0] - xg, x[:, 1] - yg
    mu = gl_moments(np.stack([u, v], axis=1), 3)
    a_star, z_star = 0.7 * a, 1.3
    s, _, _, _ = fsvs.moment_features(x, a_star, z_star, None, ("r1", "r2"), 2)
    an = z_star * math.sqrt(a_star / a)
    i1 = mu[1, 1] ** 2 - mu[2, 0] * mu[0, 2]
    i2 = (mu[2, 0] - mu[0, 2]) ** 2 + 4 * mu[1, 1] ** 2
    i3 = (mu[3, 0] - 3 * mu[1, 2]) ** 2 + (3 * mu[2, 1] - mu[0, 3]) ** 2
    i4 = (mu[3, 0] + mu[1, 2]) ** 2 + (mu[2, 1] + mu[0, 3]) ** 2
    alpha = 0.5 * math.atan2(2 * mu[1, 1], mu[2, 0] - mu[0, 2])
    assert np.allclose(s, [an * xg, an * yg, an, i1 / i2, i3 / i4, alpha], rtol=1e-9, atol=1e-12)

    # Image rotation theta, scale k, translation: the squared invariants are unchanged,
    # alpha turns by theta, (sx + i sy) turns by -theta (frequency -1).
    theta, k = 0.7, 1.6
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    y = k * x @ rot.T + [0.03, -0.02]
    for pair in [("r1", "r2"), ("c30", "c21"), ("c40", "c31"), ("c22", "r1")]:
        s0, _, _, _ = fsvs.moment_features(x, a, 1.0, None, pair, 2)
        s1, _, _, _ = fsvs.moment_features(y, a, 1.0, None, pair, 2)
        assert np.allclose(s1[3:5], s0[3:5], rtol=1e-9)
        assert abs(((s1[5] - s0[5] - theta) + np.pi / 2) % np.pi - np.pi / 2) < 1e-9
    s0, _, _, _ = fsvs.moment_features(x, a, 1.0, None, ("sx", "sy"), 2)
    s1, _, _, _ = fsvs.moment_features(y, a, 1.0, None, ("sx", "sy"), 2)
    w0, w1 = complex(s0[3], s0[4]), complex(s1[3], s1[4])
    assert abs(w1 - w0 * np.exp(-1j * theta)) < 1e-9 * abs(w0)
    # (ux + i uy) = normalized C21 turns by +theta; alpha of frequency 3 by theta
    # (modulo 2 pi / 3).
    s0, _, _, _ = fsvs.moment_features(x, a, 1.0, None, ("ux", "uy"), 3)
    s1, _, _, _ = fsvs.moment_features(y, a, 1.0, None, ("ux", "uy"), 3)
    w0, w1 = complex(s0[3], s0[4]), complex(s1[3], s1[4])
    assert abs(w1 - w0 * np.exp(1j * theta)) < 1e-9 * abs(w0)
    third = 2 * np.pi / 3
    assert abs(((s1[5] - s0[5] - theta) + third / 2) % third - third / 2) < 1e-9
    u, v = x[:, 0] - xg, x[:, 1] - yg
    c21 = complex(mu[3, 0] + mu[1, 2], mu[2, 1] + mu[0, 3])
    spread = (mu[2, 0] + mu[0, 2]) / a
    assert abs(w0 - c21 / (a * spread**1.5)) < 1e-9 * abs(w0)


def test_moment_errors_are_clear() -> None:
    square = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    with pytest.raises(fsvs.MomentError, match="C_f0 of alpha vanishes"):
        fsvs.moment_features(square, 0.04, 1.0, None, ("ux", "uy"), 2)
    with pytest.raises(fsvs.MomentError, match="r1, sx, sy need C20"):
        fsvs.moment_features(square, 0.04, 1.0, None, ("r1", "ux"), 4)
    ring = 0.1 * np.exp(2j * np.pi * np.arange(16) / 16)  # a regular 16-gon
    with pytest.raises(fsvs.MomentError, match="no orientation"):
        fsvs.MomentsServo(np.column_stack([ring.real, ring.imag]), 1.0)
    rect = np.array([[-0.2, -0.1], [0.2, -0.1], [0.2, 0.1], [-0.2, 0.1]])
    with pytest.raises(fsvs.MomentError, match="centrally symmetric"):
        fsvs.moment_features(rect, 0.08, 1.0, None, ("r1", "r2"), 2)
    with pytest.raises(fsvs.MomentError, match="unknown invariant"):
        fsvs.MomentsServo(rect, 1.0, invariants=("r1", "r9"))
    with pytest.raises(fsvs.MomentError, match="encloses no area"):
        fsvs.polygon_moments([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(fsvs.MomentError, match="desired_depth"):
        fsvs.moment_features(rect, 0.08, -1.0, (0.0, 0.0, 1.0), ("sx", "sy"), 2)
    with pytest.raises(fsvs.LawError, match="plane"):
        fsvs.MomentsServo(rect, 1.0, interaction="current").velocity(rect)
    # A rectangle is fine with the default invariants (sx, sy).
    assert fsvs.MomentsServo(rect, 1.0).invariants == ("sx", "sy")


def test_moments_law_is_the_pseudo_inverse_law_and_needs_no_correspondence() -> None:
    pts = blob(seed=3)
    desired = project(fsvs.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), pts)
    cMo = fsvs.pose_to_matrix([0.03, 0.02, 1.1, 6.0, -4.0, 40.0])
    current = project(cMo, pts)
    law = fsvs.MomentsServo(desired, 1.0, gain=0.7)
    a_star = fsvs.polygon_moments(desired, 0)[0, 0]
    names = law.invariants
    assert law.alpha_frequency == 2
    s_star, L_star, _, _ = fsvs.moment_features(desired, a_star, 1.0, (0.0, 0.0, 1.0), names, 2)
    s, _, _, _ = fsvs.moment_features(current, a_star, 1.0, None, names, 2)
    e = s - s_star
    e[5] = (e[5] + np.pi / 2) % np.pi - np.pi / 2
    expected = -0.7 * np.linalg.pinv(L_star) @ e
    v = law.velocity(current)
    assert np.allclose(v, expected, rtol=1e-9, atol=1e-12)
    assert np.allclose(law.error, e, atol=1e-14)
    # Any starting point and the other orientation: the same velocity; another sampling
    # of the same curve (300 points on the 160-gon, which cuts no corner): within 2 %.
    assert np.allclose(law.velocity(np.roll(current[::-1], 41, axis=0)), v, atol=1e-12)
    resampled = fsvs.resample_contour(np.roll(current[::-1], 41, axis=0), 300)
    v2 = law.velocity(resampled)
    assert np.linalg.norm(v2 - v) < 0.02 * np.linalg.norm(v)
    # The current interaction with the current plane: -gain * pinv(L(s)) e.
    law_c = fsvs.MomentsServo(desired, 1.0, gain=0.7, interaction="current")
    _, L, _, _ = fsvs.moment_features(current, a_star, 1.0, plane_abc(cMo), names, 2)
    v_c = law_c.velocity(current, plane_abc(cMo))
    assert np.allclose(v_c, -0.7 * np.linalg.pinv(L) @ e, rtol=1e-9, atol=1e-14)


def test_default_invariants_follow_the_symmetry_of_the_goal() -> None:
    """c30, c21 for a region that is not centrally symmetric; sx, sy for a centrally
    symmetric one, where the squared invariants do not see the tilt; ux, uy and alpha
    from C50 for a 5-fold one."""
    desired = project(fsvs.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), blob(seed=4))
    assert fsvs.MomentsServo(desired, 1.0).invariants == ("c30", "c21")
    assert fsvs.moment_features(desired, 0.02, 1.0)[2:] == (("c30", "c21"), 2)
    rect = np.array([[-0.2, -0.1], [0.2, -0.1], [0.2, 0.1], [-0.2, 0.1]])
    a = fsvs.polygon_moments(rect, 0)[0, 0]
    assert fsvs.MomentsServo(rect, 1.0).invariants == ("sx", "sy")
    # Why: at the parallel goal the (wx, wy) rows of every squared invariant vanish for
    # the rectangle, those of sx, sy do not.
    for pair in [("c40", "c31"), ("c22", "r1")]:
        _, L, _, _ = fsvs.moment_features(rect, a, 1.0, None, pair, 2)
        assert np.abs(L[3:5, 3:5]).max() < 1e-12
    _, L, _, _ = fsvs.moment_features(rect, a, 1.0, None, ("sx", "sy"), 2)
    assert abs(np.linalg.det(L[3:5, 3:5])) > 1e-3
    # A 5-petal flower: alpha from C50 (frequency 5), tilt from ux, uy; the
    # rotation-invariant ratios are blind to the tilt there.
    th = 2 * np.pi * np.arange(200) / 200
    r = 0.08 * (1 + 0.3 * np.cos(5 * th))
    flower = np.column_stack([r * np.cos(th), r * np.sin(th)])
    law = fsvs.MomentsServo(flower, 1.0)
    assert law.invariants == ("ux", "uy") and law.alpha_frequency == 5
    fa = fsvs.polygon_moments(flower, 0)[0, 0]
    _, L, _, _ = fsvs.moment_features(flower, fa, 1.0, None, ("ux", "uy"), 5)
    sv = np.linalg.svd(L[3:5, 3:5], compute_uv=False)  # a scaled rotation, by symmetry
    assert sv[1] > 1e-2 and sv[0] - sv[1] < 1e-9
    _, L, _, _ = fsvs.moment_features(flower, fa, 1.0, None, ("c22", "ux"), 5)
    assert np.abs(L[3, 3:5]).max() < 1e-9


# -- PBVS --------------------------------------------------------------------------------------


def theta_u(r: np.ndarray) -> np.ndarray:
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
    if angle < 1e-12:
        return np.zeros(3)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return angle * axis / (2.0 * math.sin(angle))


def test_pbvs_law_and_homography_pose() -> None:
    cdMo = fsvs.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    cdMc = fsvs.pose_to_matrix([0.05, -0.03, -0.2, 10.0, -15.0, 40.0])
    law = fsvs.PBVS(gain=0.8, plane=([0.0, 0.0, 1.0], 1.0))
    v = law.velocity(cdMc)
    r, t = cdMc[:3, :3], cdMc[:3, 3]
    assert np.allclose(v[:3], -0.8 * r.T @ t, atol=1e-14)
    assert np.allclose(v[3:], -0.8 * theta_u(r), atol=1e-12)
    # The same pose from the homography of exact projections.
    pts = blob(seed=5, n=40)
    cMo = np.linalg.inv(cdMc) @ cdMo
    v_h = law.velocity_from_points(project(cMo, pts), project(cdMo, pts))
    assert np.allclose(law.pose, cdMc, atol=1e-9)
    assert np.allclose(v_h, v, atol=1e-9)
    # DOF mask: inactive components are zero, the others unchanged.
    masked = fsvs.PBVS(gain=0.8, dof=["tx", "ty", "tz", "rx", "rz"]).velocity(cdMc)
    assert masked[4] == 0.0 and np.allclose(np.delete(masked, 4), np.delete(v, 4))
    with pytest.raises(fsvs.GeometryError, match="plane"):
        fsvs.PBVS().velocity_from_points(project(cMo, pts), project(cdMo, pts))
    with pytest.raises(fsvs.LawError, match="gain"):
        fsvs.PBVS(gain=-1.0)
    with pytest.raises(fsvs.GeometryError):
        fsvs.PBVS().velocity(np.full((4, 4), np.nan))


# -- adaptive gain ----------------------------------------------------------------------------


def test_adaptive_gain_formula() -> None:
    g = fsvs.AdaptiveGain(0.1, 0.5, 20.0)
    for x in [0.0, 1e-4, 1e-3, 0.01, 0.1, 10.0]:
        assert math.isclose(g(x), 0.5 + (0.1 - 0.5) * math.exp(-20.0 * x / 0.4), rel_tol=1e-14)
    visp = fsvs.AdaptiveGain(4.0, 0.4, 30.0)  # ViSP's vpAdaptiveGain(4, 0.4, 30)
    for x in [0.0, 0.05, 0.5]:
        assert math.isclose(visp(x), (4.0 - 0.4) * math.exp(-30.0 * x / 3.6) + 0.4, rel_tol=1e-14)
    assert (g.at_zero, g.at_infinity, g.slope_at_zero) == (0.1, 0.5, 20.0)
    for bad in [(0.0, 0.5, 1.0), (0.1, math.inf, 1.0), (0.1, 0.5, -2.0)]:
        with pytest.raises(fsvs.LawError):
            fsvs.AdaptiveGain(*bad)


@pytest.mark.parametrize("cls", ["IBVS", "FourierIBVS", "CorrespondenceFreeIBVS"])
def test_adaptive_gain_scales_the_law_by_lambda_of_the_rms_error(cls: str) -> None:
    pts = blob(seed=6, n=64)
    desired = project(fsvs.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), pts)
    current = project(fsvs.pose_to_matrix([0.01, 0.0, 1.05, 2.0, -1.0, 5.0]), pts)
    schedule = fsvs.AdaptiveGain(0.1, 0.5, 20.0)
    law: Any = getattr(fsvs, cls)(desired, 1.0, gain=0.5, adaptive_gain=schedule)
    plain: Any = getattr(fsvs, cls)(desired, 1.0, gain=1.0)
    assert law.adaptive_gain is not None and law.adaptive_gain.at_zero == 0.1
    v = law.velocity(current)
    rms = math.sqrt(np.sum((current - desired) ** 2) / len(desired))
    lam = 0.5 + (0.1 - 0.5) * math.exp(-20.0 * rms / 0.4)
    assert math.isclose(law.applied_gain, lam, rel_tol=1e-12)
    assert np.allclose(v, lam * plain.velocity(current), rtol=1e-10, atol=1e-15)
    law.adaptive_gain = None
    assert np.allclose(law.velocity(current), 0.5 * plain.velocity(current), rtol=1e-12)


# -- simulator runs ----------------------------------------------------------------------------


def _run(name: str, method: str, **extra: Any) -> Any:
    data = read_scenario_dict(builtin_scenario_path(name))
    data["method"] = method
    for key in ("shift_method", "rotation_gain", "frequencies", "path", "interaction"):
        data.pop(key, None)
    data.update(extra)
    return simulate(scenario_from_dict(data))


@pytest.mark.parametrize(
    "name",
    [
        "paper-fig5-correspondence-free",
        "moment-polygon-correspondence-free",
        "paper-fig2-straight-line-5dof",  # 5-petal flower, 5 DOF (no ry)
        "paper-fig4-path-following",
    ],
)
@pytest.mark.parametrize(
    ("method", "extra"),
    [("pbvs", {}), ("pbvs", {"pose_source": "homography"}), ("moments", {})],
)
def test_baselines_converge_on_the_paper_and_visp_polygon_scenarios(
    name: str, method: str, extra: dict[str, Any]
) -> None:
    result = _run(name, method, **extra)
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-4
    assert result.final_rotation_error_deg < 0.01
    if method == "pbvs":
        # the camera centre on the straight line (IBVS: 62 mm and 130 mm off)
        assert result.max_line_deviation_m < 2e-3
        assert result.to_dict()["pose_source"] == extra.get("pose_source", "contour")
    else:
        assert "pose_source" not in result.to_dict()


def test_moments_ignore_the_listing_of_the_contour() -> None:
    """The moment law is given the desired contour listed from sample_offset (like the
    correspondence-free method); the run is the same with any other offset."""
    a = _run("paper-fig5-correspondence-free", "moments")
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["method"] = "moments"
    data.pop("shift_method", None)
    data["target"]["sample_offset"] = 0
    sim = Simulator(scenario_from_dict(data))
    b = sim.run()
    # The moment sums differ only by rounding (1e-13 in the first velocity); this start's
    # transient amplifies that (about 1.4x per step while r2's denominator is small), so
    # compare the start of the runs and their ends.
    assert np.allclose(a.poses[:10], b.poses[:10], atol=1e-10)
    assert a.status == b.status == "converged" and abs(a.iterations - b.iterations) <= 2
    assert b.final_translation_error_m < 1e-5


def test_moments_rejects_a_depth_key() -> None:
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data.update(method="moments", depth="true")
    data.pop("shift_method", None)
    with pytest.raises(fsvs.ScenarioError, match="depth"):
        simulate(scenario_from_dict(data))


def test_fig5_with_noise_and_the_adaptive_gain_ends_within_2_mm() -> None:
    """Issue #3: the built-in noisy Fig. 5 run (0.5 px) ends within 2 mm and 0.5 degrees."""
    result = simulate(
        scenario_from_dict(read_scenario_dict(builtin_scenario_path("paper-fig5-noise")))
    )
    assert result.status == "max_iterations"  # under noise the RMS never gets below 1e-6
    assert result.iterations == 3000
    assert result.final_translation_error_m < 2e-3
    assert result.final_rotation_error_deg < 0.5
    assert result.shift is not None and result.shift["final"] == result.shift["true"] == 20


@pytest.mark.parametrize("angle", [30.0, 100.0, 150.0, -170.0])
def test_alpha_error_covers_the_full_turn(angle: float) -> None:
    """alpha is defined modulo pi; the law takes the branch that C21 (frequency 1) says,
    so a 150-degree image rotation is a 150-degree error, not -30 (ViSP does the same
    with the reference's third-order moments)."""
    pts = blob(seed=7)
    desired = project(fsvs.pose_to_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), pts)
    theta = math.radians(angle)
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    law = fsvs.MomentsServo(desired, 1.0)
    law.velocity(desired @ rot.T)
    assert math.isclose(law.error[5], theta, abs_tol=1e-9)
    # A centrally symmetric region keeps the modulo-pi error (its 180-degree twin is
    # the same image).
    rect = np.array([[-0.2, -0.1], [0.2, -0.1], [0.2, 0.1], [-0.2, 0.1]])
    sym = fsvs.MomentsServo(rect, 1.0)
    sym.velocity(rect @ rot.T)
    assert math.isclose(sym.error[5], (theta + np.pi / 2) % np.pi - np.pi / 2, abs_tol=1e-9)
