"""The simulator against independent numpy computations, its stops, and the acceptance runs."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import fsvs
import numpy as np
import pytest
from conftest import scenario_with
from fsvs.config import (
    builtin_scenario_path,
    load_scenario,
    read_scenario_dict,
    scenario_from_dict,
    with_method,
)
from fsvs.sim import (
    SimulationResult,
    Simulator,
    integrate,
    invert_pose,
    rms_error,
    saturate,
    segment_distance,
    simulate,
)

BASE: dict[str, Any] = {
    "name": "base",
    "method": "ibvs",
    "gain": 0.5,
    "dt": 0.04,
    "tolerance": 1e-6,
    "max_iterations": 2000,
    "camera": {"fx": 800.0, "fy": 780.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480},
    "target": {"shape": "blob", "seed": 3, "n_points": 48, "size": 0.08},
    "desired": {"cMo": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]},
    "start": {"cdMc": [0.03, -0.02, -0.1, 5.0, -4.0, 15.0]},
}


def make(**changes: Any) -> dict[str, Any]:
    data = scenario_with(BASE, **changes)
    return data


# --------------------------------------------------------------------------------------------
# Independent numpy implementations (the test's own; no fsvs code)
# --------------------------------------------------------------------------------------------


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def expm_series(twist: np.ndarray, terms: int = 40) -> np.ndarray:
    """Matrix exponential of the 4x4 twist matrix [[skew(w), v], [0, 0]] by its series."""
    a = np.zeros((4, 4))
    a[:3, :3] = skew(twist[3:])
    a[:3, 3] = twist[:3]
    result = np.eye(4)
    term = np.eye(4)
    for k in range(1, terms):
        term = term @ a / k
        result = result + term
    return result


def rodrigues(theta_u_deg: np.ndarray) -> np.ndarray:
    theta_u = np.radians(theta_u_deg)
    angle = np.linalg.norm(theta_u)
    if angle == 0.0:
        return np.eye(3)
    k = skew(theta_u / angle)
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def pose_matrix(pose: list[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rodrigues(np.array(pose[3:], dtype=float))
    m[:3, 3] = pose[:3]
    return m


def project(cMo: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    xyz = points @ cMo[:3, :3].T + cMo[:3, 3]
    return xyz[:, :2] / xyz[:, 2:3], xyz[:, 2]


def interaction(points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    rows = []
    for (x, y), z in zip(points, depth):
        rows.append([-1 / z, 0, x / z, x * y, -(1 + x * x), y])
        rows.append([0, -1 / z, y / z, 1 + y * y, -x * y, -x])
    return np.array(rows)


# --------------------------------------------------------------------------------------------
# Geometry and one step against hand computations
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "twist",
    [
        [0.1, -0.2, 0.3, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.3, -0.2, 0.5],
        [0.05, 0.02, -0.1, 1.2, 0.4, -0.9],
        [1.0, 2.0, 3.0, 2.5, -1.0, 0.5],
        [0.0, 0.0, 0.0, 1e-9, 0.0, 0.0],
    ],
)
def test_se3_exp_matches_matrix_series(twist: list[float]) -> None:
    t = np.array(twist)
    assert np.allclose(fsvs.se3_exp(t), expm_series(t), atol=1e-13, rtol=0)


def test_pose_and_projection_conventions() -> None:
    pose = [0.1, -0.05, 1.2, 10.0, -20.0, 30.0]
    assert np.allclose(fsvs.pose_to_matrix(np.array(pose)), pose_matrix(pose), atol=1e-14)
    rotation = rodrigues(np.array([10.0, -20.0, 30.0]))
    assert np.allclose(np.degrees(fsvs.so3_log(rotation)), [10.0, -20.0, 30.0], atol=1e-10)
    points = np.random.default_rng(0).normal(0.0, 0.1, (10, 3))
    image, depth = fsvs.project_points(pose_matrix(pose), points)
    ref_image, ref_depth = project(pose_matrix(pose), points)
    assert np.allclose(image, ref_image, atol=1e-14) and np.allclose(depth, ref_depth, atol=1e-14)


def test_integrate_and_invert_pose() -> None:
    cMo = pose_matrix([0.02, 0.01, 0.9, 5.0, 3.0, -10.0])
    v = np.array([0.1, -0.05, 0.2, 0.3, 0.1, -0.2])
    expected = np.linalg.inv(expm_series(v * 0.04)) @ cMo
    assert np.allclose(integrate(cMo, v, 0.04), expected, atol=1e-14)
    assert np.allclose(invert_pose(cMo) @ cMo, np.eye(4), atol=1e-15)


def test_saturation_scales_the_whole_screw() -> None:
    v = np.array([0.3, 0.4, 0.0, 0.0, 0.0, 2.0])  # |v| = 0.5 m/s, |w| = 2 rad/s
    assert np.array_equal(saturate(v, None), v)
    s = saturate(v, (0.1, 1.0))  # ratios 5 and 2 -> scale by 1/5
    assert np.allclose(s, v / 5.0) and np.isclose(np.linalg.norm(s[:3]), 0.1)
    s = saturate(v, (1.0, 0.5))  # ratios 0.5 and 4 -> scale by 1/4
    assert np.allclose(s, v / 4.0)
    assert np.array_equal(saturate(v, (1.0, 10.0)), v)


def test_metric_helpers() -> None:
    a = np.array([[0.0, 0.0], [1.0, 0.0]])
    b = np.array([[0.0, 3.0], [1.0, 4.0]])
    assert rms_error(a, b) == pytest.approx(math.sqrt((9 + 16) / 2))
    d = segment_distance(np.array([[0.5, 1.0, 0.0], [2.0, 0.0, 0.0]]), np.zeros(3), [1.0, 0, 0])
    assert np.allclose(d, [1.0, 1.0])


@pytest.mark.parametrize(
    ("dof", "depth"),
    [(None, "desired"), (["tx", "ty", "tz", "rx", "rz"], "desired"), (None, 0.8)],
)
def test_one_step_against_hand_computation(dof: Any, depth: Any) -> None:
    data = make(depth=depth)
    if dof is not None:
        data["dof"] = dof
    scenario = scenario_from_dict(data)
    sim = Simulator(scenario)
    points3d = sim.object_points
    assert np.allclose(points3d[:, :2], fsvs.config.targets.blob(48, 0.08, seed=3))

    cdMo = pose_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    cMo = np.linalg.inv(pose_matrix(data["start"]["cdMc"])) @ cdMo
    desired, desired_depth = project(cdMo, points3d)
    current, _ = project(cMo, points3d)
    z = desired_depth if depth == "desired" else np.full(48, depth)
    lmat = interaction(desired, z)
    columns = [0, 1, 2, 3, 4, 5] if dof is None else [0, 1, 2, 3, 5]
    error = (current - desired).reshape(-1)  # interleaved x0, y0, x1, y1, ...
    v = np.zeros(6)
    v[columns] = -0.5 * np.linalg.pinv(lmat[:, columns]) @ error
    next_cMo = np.linalg.inv(expm_series(v * 0.04)) @ cMo

    assert np.allclose(sim.cMo, cMo, atol=1e-14)
    record = sim.step()
    assert record.k == 0 and sim.k == 1
    assert np.allclose(record.measurement.points, current, atol=1e-14)
    assert record.error_rms == pytest.approx(
        math.sqrt(np.mean(np.sum((current - desired) ** 2, 1)))
    )
    assert np.allclose(record.velocity, v, atol=1e-12, rtol=1e-9)
    assert np.allclose(record.next_cMo, next_cMo, atol=1e-12)
    assert np.allclose(sim.cMo, next_cMo, atol=1e-12)


def test_start_cMo_and_start_cdMc_are_equivalent() -> None:
    cdMo = pose_matrix([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    cdMc = pose_matrix(BASE["start"]["cdMc"])
    cMo = np.linalg.inv(cdMc) @ cdMo
    pose = fsvs.matrix_to_pose(cMo)
    a = Simulator(scenario_from_dict(make()))
    data = make()
    data["start"] = {"cMo": [float(x) for x in pose]}
    b = Simulator(scenario_from_dict(data))
    assert np.allclose(a.cMo, b.cMo, atol=1e-12)
    assert np.allclose(a.cdMc, cdMc, atol=1e-12)


def test_correspondence_free_gets_the_shifted_listing() -> None:
    data = make(method="correspondence-free", target={"sample_offset": 53})
    sim = Simulator(scenario_from_dict(data))
    n = 48
    k = 53 % n
    assert sim.offset == k
    for m in (0, 1, 17, 47):
        assert np.array_equal(sim.listed_desired[m], sim.desired[(m + k) % n])


def test_pixel_noise_is_seeded_and_scaled_by_focal_length() -> None:
    data = make(noise={"pixel_sigma": 2.0}, seed=7)
    sim = Simulator(scenario_from_dict(data))
    m = sim.measure()
    rng = np.random.default_rng(7)
    noise = rng.normal(0.0, 1.0, (48, 2)) * 2.0 / np.array([800.0, 780.0])
    assert np.allclose(m.points - m.true_points, noise, atol=1e-15)


# --------------------------------------------------------------------------------------------
# Stops
# --------------------------------------------------------------------------------------------


def test_converged() -> None:
    result = simulate(scenario_from_dict(make()))
    assert result.status == "converged" and result.converged
    assert result.final_feature_rms < 1e-6
    assert result.errors[-1] == result.final_feature_rms and np.all(result.errors[:-1] >= 1e-6)
    assert result.final_translation_error_m < 1e-4 and result.final_rotation_error_deg < 0.01
    t = result.iterations + 1
    assert result.poses.shape == (t, 4, 4) and result.velocities.shape == (t, 6)
    assert result.points.shape == (t, 48, 2) and result.time.shape == (t,)
    assert np.allclose(result.time, np.arange(t) * 0.04)
    # Path metrics from the camera centres in the desired frame.
    centres = result.camera_positions
    assert np.allclose(centres[0], BASE["start"]["cdMc"][:3])
    assert result.path_length_m == pytest.approx(
        np.sum(np.linalg.norm(np.diff(centres, axis=0), axis=1))
    )
    assert result.path_length_m >= np.linalg.norm(centres[0]) - 1e-12
    assert result.shift is None and result.waypoints is None
    assert result.median_iteration_us > 0.0


def test_max_iterations() -> None:
    result = simulate(scenario_from_dict(make(max_iterations=5)))
    assert result.status == "max_iterations" and result.iterations == 5
    assert len(result.poses) == 6 and not result.converged


def test_target_lost_at_the_start() -> None:
    result = simulate(scenario_from_dict(make(start={"cdMc": [0.5, 0.0, 0.0, 0, 0, 0]})))
    assert result.status == "target_lost" and result.iterations == 0
    assert "outside the image" in result.stop_reason


def test_target_lost_during_the_run() -> None:
    # A depth estimate 30x too large makes the translation loop unstable (per-step factor
    # 1 - gain*dt*30 = -1.4): the camera oscillates with growing amplitude until points leave.
    data = make(depth=30.0, gain=2.0, start={"cdMc": [0.02, 0.0, 0.0, 0.0, 0.0, 0.0]})
    result = simulate(scenario_from_dict(data))
    assert result.status == "target_lost" and 0 < result.iterations < 50


def test_target_behind_the_camera_is_lost() -> None:
    result = simulate(scenario_from_dict(make(start={"cdMc": [0.0, 0.0, 1.5, 0, 0, 0]})))
    assert result.status == "target_lost" and "behind the camera" in result.stop_reason


class _Wrapped:
    """A law whose velocity is transformed (the simulator only calls ``velocity``)."""

    def __init__(self, law: Any, transform: Any) -> None:
        self.law = law
        self.transform = transform

    def velocity(self, *args: Any, **kwargs: Any) -> np.ndarray:
        return self.transform(np.asarray(self.law.velocity(*args, **kwargs)))


def test_diverged_on_non_finite_velocity() -> None:
    sim = Simulator(scenario_from_dict(make()))
    calls = {"n": 0}

    def poison(v: np.ndarray) -> np.ndarray:
        calls["n"] += 1
        return v if calls["n"] < 10 else np.full(6, np.inf)

    sim.law = _Wrapped(sim.law, poison)
    result = sim.run()
    assert result.status == "diverged" and result.iterations == 9
    assert "non-finite velocity" in result.stop_reason
    assert json.dumps(result.to_dict(), allow_nan=False)


def test_diverged_on_a_growing_error() -> None:
    # The law's velocity with the wrong sign: the error grows at every step.
    data = make(start={"cdMc": [0.002, 0.0, 0.0, 0.0, 0.0, 1.0]}, gain=0.5)
    sim = Simulator(scenario_from_dict(data))
    sim.law = _Wrapped(sim.law, lambda v: -v)
    result = sim.run()
    assert result.status == "diverged", result.stop_reason
    assert "consecutive" in result.stop_reason and result.iterations == 200
    assert result.errors[-1] > result.errors[0]


def test_a_core_error_mid_run_is_reported_as_diverged() -> None:
    sim = Simulator(scenario_from_dict(make()))
    calls = {"n": 0}

    def fail(v: np.ndarray) -> np.ndarray:
        calls["n"] += 1
        if calls["n"] == 4:
            raise fsvs.ContourError("contour degenerated")
        return v

    sim.law = _Wrapped(sim.law, fail)
    result = sim.run()
    assert result.status == "diverged" and result.iterations == 3
    assert "contour degenerated" in result.stop_reason


def test_method_specific_restrictions() -> None:
    with pytest.raises(fsvs.ScenarioError) as info:
        Simulator(scenario_from_dict(make(method="straight-line", interaction="mean")))
    assert info.value.key == "interaction"
    data = make(method="path-following", dof=["tx", "ty", "tz", "rx", "rz"])
    data["path"] = {"waypoints": [[0.01, 0.0, -0.05, 0.0, 0.0, 5.0]]}
    with pytest.raises(fsvs.ScenarioError) as info:
        Simulator(scenario_from_dict(data))
    assert info.value.key == "dof"


def test_a_goal_out_of_view_is_invalid_input() -> None:
    with pytest.raises(fsvs.ScenarioError, match="desired.cMo"):
        Simulator(scenario_from_dict(make(desired={"cMo": [0.5, 0.0, 1.0, 0, 0, 0]})))
    with pytest.raises(fsvs.ScenarioError, match="desired.cMo.*behind"):
        Simulator(scenario_from_dict(make(desired={"cMo": [0.0, 0.0, -1.0, 0, 0, 0]})))


def test_features_image_validates_its_table() -> None:
    with pytest.raises(fsvs.ScenarioError, match="image.error"):
        scenario_from_dict(make(features="image", image={"error": "x"}))


def test_law_that_is_not_implemented_names_the_method(monkeypatch: pytest.MonkeyPatch) -> None:
    import fsvs.sim.laws as simulator

    class Missing:
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            raise NotImplementedError("not yet")

    monkeypatch.setattr(simulator, "IBVS", Missing)
    with pytest.raises(fsvs.ScenarioError) as info:
        simulate(scenario_from_dict(make()))
    assert info.value.key == "method" and "'ibvs'" in str(info.value)


@pytest.mark.parametrize(
    ("method", "interaction", "depth"),
    [
        ("ibvs", "current", "true"),
        ("ibvs", "mean", "desired"),
        ("ibvs", "desired", 1.1),
        ("fourier-ibvs", "desired", "desired"),
        ("fourier-ibvs", "current", "true"),
        ("correspondence-free", "mean", "true"),
        ("straight-line", "desired", "desired"),
    ],
)
def test_methods_and_depth_modes_converge(method: str, interaction: str, depth: Any) -> None:
    data = make(method=method, interaction=interaction, depth=depth, tolerance=1e-5)
    if method == "correspondence-free":
        data["target"]["sample_offset"] = 5
    if method == "fourier-ibvs" and interaction == "current":
        data["frequencies"] = 16
    result = simulate(scenario_from_dict(data))
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-3


def test_saturation_bounds_every_applied_velocity() -> None:
    result = simulate(scenario_from_dict(make(max_velocity=[0.01, 0.05])))
    assert result.status == "converged"
    linear = np.linalg.norm(result.velocities[:, :3], axis=1)
    angular = np.linalg.norm(result.velocities[:, 3:], axis=1)
    assert np.all(linear <= 0.01 * (1 + 1e-12)) and np.all(angular <= 0.05 * (1 + 1e-12))
    assert np.isclose(max(linear[0] / 0.01, angular[0] / 0.05), 1.0)  # the first is saturated
    free = simulate(scenario_from_dict(make()))
    assert result.iterations > free.iterations


def test_progress_bar_does_not_change_the_result(capsys: pytest.CaptureFixture[str]) -> None:
    quiet = simulate(scenario_from_dict(make(max_iterations=30)))
    shown = simulate(scenario_from_dict(make(max_iterations=30)), progress=True)
    assert np.array_equal(quiet.poses, shown.poses)
    assert capsys.readouterr().out == ""


# --------------------------------------------------------------------------------------------
# Results, determinism
# --------------------------------------------------------------------------------------------

JSON_KEYS = {
    "name",
    "gain",
    "method",
    "status",
    "iterations",
    "final_feature_rms",
    "final_translation_error_m",
    "final_rotation_error_deg",
    "path_length_m",
    "max_line_deviation_m",
    "median_iteration_us",
}


def _cf(**changes: Any) -> dict[str, Any]:
    return make(method="correspondence-free", target={"sample_offset": 11}, **changes)


def test_save_writes_the_design_json_and_npz(tmp_path: Path) -> None:
    result = simulate(scenario_from_dict(_cf(max_iterations=40)))
    json_path, npz_path = result.save(tmp_path / "out")
    data = json.loads(json_path.read_text())
    assert set(data) == JSON_KEYS | {"shift"}
    assert result.shift is not None and result.shifts is not None
    assert data["shift"] == {
        "true": 11,
        "first": result.shift["first"],
        "final": result.shift["final"],
    }
    assert result.shift["first"] == result.shifts[0] and result.shift["final"] == result.shifts[-1]
    assert data["status"] == "max_iterations" and data["iterations"] == 40
    with np.load(npz_path) as npz:
        assert np.array_equal(npz["poses"], result.poses)
        assert np.array_equal(npz["shifts"], result.shifts)
        assert npz["points"].shape == (41, 48, 2)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "result.json",
        "trajectory.npz",
    ]


def test_determinism_bit_for_bit() -> None:
    data = _cf(max_iterations=150, noise={"pixel_sigma": 0.5}, seed=5)
    a = simulate(scenario_from_dict(data))
    b = simulate(scenario_from_dict(data))
    for key, value in a.arrays().items():
        assert np.array_equal(value, b.arrays()[key]), key
    da, db = a.to_dict(), b.to_dict()
    da.pop("median_iteration_us")
    db.pop("median_iteration_us")
    assert da == db
    other = simulate(scenario_from_dict(_cf(max_iterations=150, noise={"pixel_sigma": 0.5})))
    assert not np.array_equal(other.points, a.points)  # another seed, another noise


# --------------------------------------------------------------------------------------------
# Acceptance runs (the paper's experiments)
# --------------------------------------------------------------------------------------------


def _builtin(name: str) -> Any:
    return load_scenario(builtin_scenario_path(name))


@pytest.mark.parametrize(
    "name", ["paper-fig5-correspondence-free", "moment-polygon-correspondence-free"]
)
def test_correspondence_free_reaches_the_pose_and_the_true_shift(name: str) -> None:
    scenario = _builtin(name)
    result = simulate(scenario)
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-4
    assert result.final_rotation_error_deg < 0.01
    assert result.shift is not None and result.shift["final"] == result.shift["true"]
    assert result.shift["true"] == scenario.target.sample_offset % scenario.target.n_points
    ibvs = simulate(with_method(scenario, "ibvs"))
    assert ibvs.status == "converged"
    assert abs(result.path_length_m - ibvs.path_length_m) <= 0.05 * ibvs.path_length_m


def test_fig5_with_pixel_noise_and_the_constant_gain_stays_at_the_noise_floor() -> None:
    """With the paper's constant gain 0.5 and 0.5 px noise the pose error settles at a
    floor of about 2 mm RMS (docs/scenarios.md). The 2 mm requirement of issue #3 is
    met with the adaptive gain: tests/test_baselines.py, paper-fig5-noise."""
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["noise"] = {"pixel_sigma": 0.5}
    data["max_iterations"] = 1500
    result = simulate(scenario_from_dict(data))
    assert result.status == "max_iterations"  # noise-limited: never below 1e-6
    assert result.shift is not None and result.shift["final"] == 20
    cdMc = np.einsum("ij,tjk->tik", result.cdMo, np.linalg.inv(result.poses[500:]))
    steady = np.sqrt(np.mean(np.sum(cdMc[:, :3, 3] ** 2, axis=1)))
    assert 1e-3 < steady < 3e-3
    assert result.final_rotation_error_deg < 0.5


@pytest.mark.parametrize(
    ("shape", "extra", "offset"),
    [
        ("rectangle", {"aspect": 0.6}, 27),
        ("flower", {"petals": 5, "amplitude": 0.3}, 40),
    ],
)
def test_symmetric_shapes_converge_to_the_true_pose_not_a_twin(
    shape: str, extra: dict[str, Any], offset: int
) -> None:
    data = make(
        method="correspondence-free",
        target={"shape": shape, "n_points": 120, "size": 0.1, "sample_offset": offset, **extra},
        start={"cdMc": [0.02, -0.01, -0.1, 3.0, -2.0, 30.0]},
    )
    data["target"].pop("seed")
    result = simulate(scenario_from_dict(data))
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-4
    assert result.final_rotation_error_deg < 0.01
    assert result.shift is not None and result.shift["final"] == offset


def test_fig2_straight_line_is_straighter_than_fig3_ibvs() -> None:
    fig2 = simulate(_builtin("paper-fig2-straight-line-5dof"))
    fig3 = simulate(_builtin("paper-fig3-ibvs-5dof"))
    assert isinstance(fig2, SimulationResult)
    assert fig2.status == "converged", fig2.stop_reason
    assert fig2.final_translation_error_m < 1e-4 and fig2.final_rotation_error_deg < 0.01
    assert fig2.max_line_deviation_m < 1e-3
    # 5-DOF IBVS (no ry) settles in a local minimum of the feature error about 1 mm from
    # the goal, above the scenario's 1e-6 tolerance; its path is visibly curved.
    assert fig3.status in ("converged", "max_iterations")
    assert fig3.final_translation_error_m < 2e-3 and fig3.final_rotation_error_deg < 0.1
    assert fig3.max_line_deviation_m > 5e-3
    assert fig2.max_line_deviation_m < 0.1 * fig3.max_line_deviation_m
    assert np.all(fig2.velocities[:, 4] == 0.0) and np.all(fig3.velocities[:, 4] == 0.0)


def test_fig4_path_following_visits_every_waypoint() -> None:
    fig4 = simulate(_builtin("paper-fig4-path-following"))
    assert fig4.waypoints is not None and fig4.waypoints["total"] == 2
    assert fig4.waypoints["reached"] == 2
    assert fig4.status == "converged", fig4.stop_reason
    # the bound is 15 mm; measured 4.7 mm
    assert float(fig4.waypoints["max_path_deviation_m"]) < 15e-3
    assert fig4.final_translation_error_m < 1e-4
    assert fig4.final_rotation_error_deg < 0.01


def test_a_camera_across_the_target_plane_has_lost_the_target() -> None:
    """The target is in front of the camera and inside the image, but seen from behind
    (the camera crossed the target plane): ``target_lost`` with that reason."""
    # Camera 2 m along the desired optical axis, turned 180 deg about y: it looks back at
    # the target (1 m away) from the far side of its plane.
    data = make(start={"cdMc": [0.0, 0.0, 2.0, 0.0, 180.0, 0.0]})
    sim = Simulator(scenario_from_dict(data))
    m = sim.measure()
    assert np.all(m.depths > 0)  # in front of the camera ...
    pix = m.pixels
    assert np.all((pix >= 0) & (pix < [640, 480]))  # ... and inside the image
    assert not m.visible and "crossed the target plane" in m.reason
    result = sim.run()
    assert result.status == "target_lost" and result.iterations == 0
    # A camera 0.8 m from the target on its front side: visible.
    front = Simulator(scenario_from_dict(make(start={"cdMc": [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]})))
    assert front.measure().visible


def test_result_records_the_gain_as_applied() -> None:
    """result.json's "gain": the constant gain, or the adaptive gain's parameters and the
    law's applied_gain at the last applied step (docs/scenarios.md)."""
    constant = simulate(scenario_from_dict(make(max_iterations=5)))
    assert constant.to_dict()["gain"] == constant.scenario.gain  # type: ignore[union-attr]
    data = make(max_iterations=5)
    data.pop("gain", None)
    data["adaptive_gain"] = {"at_zero": 2.0, "at_infinity": 0.5, "slope_at_zero": 30.0}
    sim = Simulator(scenario_from_dict(data))
    result = sim.run()
    gain = result.to_dict()["gain"]
    assert gain["at_zero"] == 2.0 and gain["at_infinity"] == 0.5
    assert gain["slope_at_zero"] == 30.0
    assert 0.5 <= gain["last_applied"] <= 2.0
    json.dumps(result.to_dict(), allow_nan=False)


def test_status_is_a_str_enum_written_as_its_value() -> None:
    from fsvs.sim import STATUSES, Status

    assert STATUSES == ("converged", "max_iterations", "target_lost", "diverged", "joint_limit")
    result = simulate(scenario_from_dict(make(max_iterations=5)))
    assert isinstance(result.status, Status) and result.status == "max_iterations"
    assert f"{result.status}" == str(result.status) == "max_iterations"
    assert json.loads(json.dumps(result.to_dict()))["status"] == "max_iterations"
    assert Status("error") is Status.ERROR


ADAPTIVE_CASES = [
    ("straight-line", {}),
    ("pbvs", {}),
    ("moments", {}),
    ("path-following", {"path": {"waypoints": [[0.01, 0.0, -0.05, 0.0, 0.0, 5.0]]}}),
    ("correspondence-free", {"features": "image", "max_iterations": 40}),
]


@pytest.mark.parametrize(("method", "extra"), ADAPTIVE_CASES, ids=[c[0] for c in ADAPTIVE_CASES])
def test_every_method_takes_an_adaptive_gain(method: str, extra: dict[str, Any]) -> None:
    """The core applies a constant or an adaptive gain for every law (docs/conventions.md):
    a flat schedule (lambda_0 = lambda_inf) runs exactly the constant-gain run, and a real
    one applies a gain between its two ends."""
    base = make(**{"method": method, "max_iterations": 60, **extra})
    constant = simulate(scenario_from_dict(base))
    flat = copy.deepcopy(base)
    flat.pop("gain")
    flat["adaptive_gain"] = {"at_zero": 0.5, "at_infinity": 0.5, "slope_at_zero": 3.0}
    flat_run = simulate(scenario_from_dict(flat))
    np.testing.assert_array_equal(flat_run.poses, constant.poses)
    assert flat_run.to_dict()["gain"]["last_applied"] == 0.5
    real = copy.deepcopy(flat)
    real["adaptive_gain"] = {"at_zero": 2.0, "at_infinity": 0.5, "slope_at_zero": 30.0}
    result = simulate(scenario_from_dict(real))
    applied = result.to_dict()["gain"]["last_applied"]
    assert 0.5 < applied < 2.0, applied
    assert not np.array_equal(result.poses, constant.poses)
