"""The arm in the loop (docs/robot.md), each against an independent computation.

Needs the robot extra (Pinocchio, example-robot-data): skipped without it.  The
independent computations are Pinocchio's own (``pin.integrate``, ``pin.log6``,
``pin.SE3.action``, the Jacobian of a frame added to the model), numpy's pseudo-inverse
and the free-flying simulator.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("example_robot_data")

from conftest import fsvs_cli, scenario_with  # noqa: E402
from fsvs import pose_to_matrix  # noqa: E402
from fsvs.config import (  # noqa: E402
    ScenarioError,
    builtin_scenario_path,
    load_scenario,
    scenario_from_dict,
    with_method,
)
from fsvs.robot import (  # noqa: E402
    ArmModel,
    DampingRule,
    EyeInHand,
    JointLimitReached,
    Robot,
    SimulatedArm,
    manipulability,
    velocity_twist_matrix,
)
from fsvs.sim import STATUSES, Simulator, simulate  # noqa: E402

ROBOT_SCENARIO = "robot-panda-fig5-inplane135"
EMC = [0.0, 0.05, 0.02, 0.0, 0.0, 0.0]

BASE: dict[str, Any] = {
    "name": "arm",
    "method": "correspondence-free",
    "gain": 0.5,
    "dt": 0.04,
    "tolerance": 1e-6,
    "max_iterations": 1500,
    "camera": {"fx": 800.0, "fy": 800.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480},
    "target": {"shape": "blob", "seed": 3, "n_points": 100, "size": 0.08, "sample_offset": 20},
    "desired": {"cMo": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]},
    "start": {"cdMc": [0.05, 0.03, -0.15, 12.0, -8.0, 25.0]},
    "robot": {"model": "ur5", "eMc": EMC, "wMo": [0.45, 0.1, -0.6, 180.0, 0.0, 0.0]},
}


def make(**changes: Any) -> dict[str, Any]:
    data = scenario_with(BASE, **changes)
    return data


def random_q(arm: ArmModel, rng: np.random.Generator) -> np.ndarray:
    lower = np.maximum(arm.lower, -math.pi)
    upper = np.minimum(arm.upper, math.pi)
    return lower + (upper - lower) * rng.uniform(0.1, 0.9, size=arm.dof)


@pytest.fixture(scope="module", params=["ur5", "panda"])
def arm(request: pytest.FixtureRequest) -> ArmModel:
    return ArmModel.load(request.param)


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------


def test_model_limits_are_the_urdf_ones(arm: ArmModel) -> None:
    assert arm.dof == (6 if arm.name == "ur5" else 7)
    assert len(arm.joint_names) == arm.dof
    assert np.all(arm.lower < arm.upper) and np.all(arm.velocity_limit > 0)
    if arm.name == "ur5":
        assert arm.lower[2] == pytest.approx(-math.pi) and arm.upper[2] == pytest.approx(math.pi)
    else:  # the Panda's elbow: [-176, -4] deg; no finger joints
        assert math.degrees(arm.upper[3]) == pytest.approx(-4.0, abs=0.1)
        assert all("finger" not in n for n in arm.joint_names)


def test_jacobian_matches_finite_differences_of_the_forward_kinematics(arm: ArmModel) -> None:
    """Column i of eJe = d/dh log6(wMe(q)^-1 wMe(q + h e_i)) at h = 0 (central differences,
    the perturbation by pin.integrate, the logarithm Pinocchio's)."""
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        q = random_q(arm, rng)
        base = pin.SE3(arm.wMe(q))
        numeric = np.zeros((6, arm.dof))
        for i in range(arm.dof):
            step = np.zeros(arm.dof)
            step[i] = h
            plus = pin.SE3(arm.wMe(pin.integrate(arm.model, q, step)))
            minus = pin.SE3(arm.wMe(pin.integrate(arm.model, q, -step)))
            numeric[:, i] = (
                pin.log6(base.actInv(plus)).vector - pin.log6(base.actInv(minus)).vector
            ) / (2 * h)
        np.testing.assert_allclose(arm.eJe(q), numeric, atol=1e-8)


def test_twist_transform_matches_pinocchio_and_numpy() -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        pose = np.concatenate([rng.normal(size=3), rng.uniform(-170, 170, size=3)])
        aMb = pose_to_matrix(pose)
        V = velocity_twist_matrix(aMb)
        np.testing.assert_allclose(V, pin.SE3(aMb).action, atol=1e-12)
        # numpy: a point's velocity under the twist, expressed in either frame
        twist_b = rng.normal(size=6)
        point_b = rng.normal(size=3)
        velocity_b = twist_b[:3] + np.cross(twist_b[3:], point_b)
        twist_a = V @ twist_b
        point_a = aMb[:3, :3] @ point_b + aMb[:3, 3]
        velocity_a = twist_a[:3] + np.cross(twist_a[3:], point_a)
        np.testing.assert_allclose(velocity_a, aMb[:3, :3] @ velocity_b, atol=1e-12)
        bMa = np.linalg.inv(aMb)
        np.testing.assert_allclose(velocity_twist_matrix(bMa) @ V, np.eye(6), atol=1e-12)
    with pytest.raises(ValueError, match="aMb"):
        velocity_twist_matrix(np.eye(3))


def test_camera_jacobian_is_that_of_the_camera_frame(arm: ArmModel) -> None:
    """cVe @ eJe against the LOCAL Jacobian of a camera frame added to a copy of the model."""
    eMc = pose_to_matrix(np.array([0.03, -0.05, 0.08, 20.0, -10.0, 35.0]))
    eye = EyeInHand(arm, eMc)
    model = pin.Model(arm.model)
    tool = model.frames[arm.tool_id]
    camera = model.addFrame(
        pin.Frame(
            "camera",
            tool.parentJoint,
            arm.tool_id,
            tool.placement * pin.SE3(eMc),
            pin.FrameType.OP_FRAME,
        )
    )
    data = model.createData()
    q = random_q(arm, np.random.default_rng(2))
    expected = pin.computeFrameJacobian(model, data, q, camera, pin.LOCAL)
    np.testing.assert_allclose(eye.camera_jacobian(q), expected, atol=1e-12)
    pin.framesForwardKinematics(model, data, q)
    np.testing.assert_allclose(eye.wMc(q), data.oMf[camera].homogeneous, atol=1e-12)


def test_damped_least_squares_is_the_pseudo_inverse_away_from_singularities(arm: ArmModel) -> None:
    eye = EyeInHand(arm, np.eye(4))
    twist = np.array([0.05, -0.02, 0.03, 0.1, -0.2, 0.3])
    command = eye.joint_velocities(arm.home, twist, velocity_limits=False)
    assert command.manipulability > eye.rule.threshold and command.damping == 0.0
    jacobian = eye.camera_jacobian(arm.home)
    np.testing.assert_allclose(command.qdot, np.linalg.pinv(jacobian) @ twist, atol=1e-10)
    np.testing.assert_allclose(jacobian @ command.qdot, twist, atol=1e-10)


def test_damping_rule_and_bound_at_a_singular_configuration() -> None:
    rule = DampingRule(max_damping=0.05, threshold=0.01)
    assert rule.damping(0.02) == 0.0 and rule.damping(0.01) == 0.0
    assert rule.damping(0.005) == pytest.approx(0.025) and rule.damping(0.0) == 0.05
    arm = ArmModel.load("ur5")
    eye = EyeInHand(arm, np.eye(4), rule)
    singular = np.zeros(6)  # the UR5 stretched out: the elbow and the wrist singular
    assert manipulability(eye.camera_jacobian(singular)) < 1e-12
    twist = np.array([0.1, 0.1, -0.1, 0.3, -0.3, 0.3])
    command = eye.joint_velocities(singular, twist, velocity_limits=False)
    assert command.damping == pytest.approx(0.05)
    assert np.all(np.isfinite(command.qdot))
    assert np.linalg.norm(command.qdot) <= np.linalg.norm(twist) / (2 * 0.05) + 1e-12
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError):
            DampingRule(max_damping=bad)


def test_joint_velocity_limits_scale_the_whole_vector() -> None:
    arm = ArmModel.load("ur5")
    eye = EyeInHand(arm, np.eye(4))
    twist = np.array([3.0, -2.0, 1.0, 4.0, 0.0, -6.0])  # far beyond the joints' speed
    free = eye.joint_velocities(arm.home, twist, velocity_limits=False)
    limited = eye.joint_velocities(arm.home, twist)
    ratio = np.abs(limited.qdot) / arm.velocity_limit
    assert ratio.max() == pytest.approx(1.0) and limited.scale < 1.0
    np.testing.assert_allclose(limited.qdot, free.qdot * limited.scale, atol=1e-12)


def test_inverse_kinematics_reaches_the_pose_or_says_why(arm: ArmModel) -> None:
    eye = EyeInHand(arm, pose_to_matrix(np.array(EMC)))
    goal = eye.wMc(arm.home) @ pose_to_matrix(np.array([0.05, -0.04, 0.1, 10.0, -15.0, 30.0]))
    q = eye.inverse_kinematics(goal, arm.home)
    np.testing.assert_allclose(eye.wMc(q), goal, atol=1e-10)
    far = goal.copy()
    far[:3, 3] += [3.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="out of reach"):
        eye.inverse_kinematics(far, arm.home)


def test_simulated_arm_is_a_robot_and_stops_before_a_limit() -> None:
    arm = ArmModel.load("panda")
    eye = EyeInHand(arm, np.eye(4))
    q0 = arm.home.copy()
    q0[6] = arm.upper[6] - math.radians(1.0)
    robot = SimulatedArm(eye, q0, dt=0.04)
    assert isinstance(robot, Robot)
    assert robot.joint_names == arm.joint_names
    qdot = np.zeros(7)
    qdot[0] = 0.5
    robot.send_joint_velocities(qdot)
    np.testing.assert_allclose(robot.joint_positions() - q0, qdot * 0.04, atol=1e-12)
    qdot = np.zeros(7)
    qdot[6] = 1.0  # 0.04 rad a step: the second step crosses the 1 deg margin
    with pytest.raises(JointLimitReached) as stop:
        for _ in range(3):
            robot.send_joint_velocities(qdot)
    assert stop.value.joint_name == "panda_joint7" and stop.value.side == "upper"
    assert robot.joint_positions()[6] <= arm.upper[6]
    # a camera twist: the joints move as the camera Jacobian says
    robot = SimulatedArm(eye, arm.home, dt=0.04)
    twist = np.array([0.02, 0.0, 0.01, 0.0, 0.0, 0.1])
    sent = robot.send_camera_twist(twist)
    np.testing.assert_allclose(eye.camera_jacobian(arm.home) @ sent, twist, atol=1e-10)


# --------------------------------------------------------------------------------------------
# The simulator on the arm
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("start", ["wMo", "q0_deg"])
def test_limits_far_away_the_camera_path_is_the_free_flying_one(start: str) -> None:
    data = make()
    if start == "q0_deg":
        data["robot"] = {"model": "ur5", "eMc": EMC, "q0_deg": [5, -80, 70, -80, -85, 10]}
    arm_run = simulate(scenario_from_dict(data))
    free_data = copy.deepcopy(data)
    del free_data["robot"]
    free_run = simulate(scenario_from_dict(free_data))
    assert arm_run.status == free_run.status == "converged"
    assert arm_run.iterations == free_run.iterations
    gap = np.linalg.norm(arm_run.camera_positions - free_run.camera_positions, axis=1)
    assert gap.max() < 1e-6
    assert arm_run.robot is not None and arm_run.robot["joint_limit"] is None
    assert arm_run.robot["max_damping"] == 0.0
    assert arm_run.joint_positions is not None
    assert arm_run.joint_positions.shape == (arm_run.iterations + 1, 6)


def test_from_images_the_arm_sees_what_the_free_camera_sees() -> None:
    """features = "image": the same renders at the same poses, so the same run."""
    pytest.importorskip("cv2")
    data = make(features="image", max_iterations=25, method="correspondence-free")
    arm_run = simulate(scenario_from_dict(data))
    free_data = copy.deepcopy(data)
    del free_data["robot"]
    free_run = simulate(scenario_from_dict(free_data))
    assert arm_run.status == free_run.status and arm_run.iterations == free_run.iterations
    np.testing.assert_allclose(arm_run.camera_positions, free_run.camera_positions, atol=1e-6)
    np.testing.assert_allclose(arm_run.errors, free_run.errors, rtol=1e-6, atol=1e-9)


def test_joint_limit_stop_names_the_joint(tmp_path: Path) -> None:
    scenario = with_method(load_scenario(builtin_scenario_path(ROBOT_SCENARIO)), "ibvs")
    result = simulate(scenario)
    assert result.status == "joint_limit" and "joint_limit" in STATUSES
    assert result.robot is not None
    assert result.robot["joint_limit"]["joint"] == "panda_joint7"
    assert result.robot["joint_limit"]["side"] == "upper"
    assert "panda_joint7" in result.stop_reason
    q = result.joint_positions
    limits = result.joint_limits
    assert q is not None and limits is not None
    assert np.all(q >= limits[:, 0]) and np.all(q <= limits[:, 1])  # never crossed
    assert result.robot["min_limit_margin_joint"] == "panda_joint7"
    result.save(tmp_path)
    written = json.loads((tmp_path / "result.json").read_text())
    assert written["status"] == "joint_limit"
    assert written["robot"]["joint_limit"]["joint"] == "panda_joint7"
    with np.load(tmp_path / "trajectory.npz") as trajectory:
        assert trajectory["joint_positions"].shape == (result.iterations + 1, 7)
        assert trajectory["joint_limits"].shape == (7, 2)
    # with the limits ignored the same run goes on past the limit (and loses the target)
    raw = _raw(ROBOT_SCENARIO)
    raw["method"] = "ibvs"
    raw["robot"]["joint_limits"] = "ignore"
    assert simulate(scenario_from_dict(raw)).status == "target_lost"


def _raw(name: str) -> dict[str, Any]:
    from fsvs.config import read_scenario_dict

    return read_scenario_dict(builtin_scenario_path(name))


def test_builtin_arm_scenario_converges_with_the_straight_line_servo(tmp_path: Path) -> None:
    result = simulate(load_scenario(builtin_scenario_path(ROBOT_SCENARIO)))
    assert result.status == "converged" and result.method == "straight-line"
    assert result.robot is not None and result.robot["joint_limit"] is None
    assert result.robot["min_limit_margin_deg"] > 1.0
    from fsvs.viz.plots import save_figures

    written = save_figures(result, tmp_path)
    assert tmp_path / "joints.png" in written and (tmp_path / "joints.png").stat().st_size > 0


def test_a_singular_start_is_handled() -> None:
    """The UR5 wrist singular at the start (wrist_2 = 0): the damping bounds the joint
    velocities, the run goes on (documented: no special status) and converges."""
    data = make(robot={"model": "ur5", "eMc": EMC, "q0_deg": [0, -90, 90, -90, 0, 0]})
    del data["robot"]["wMo"]
    result = simulate(scenario_from_dict(data))
    assert result.status in STATUSES
    assert result.robot is not None
    assert result.robot["min_manipulability"] < 1e-9
    assert result.robot["max_damping"] == pytest.approx(0.05)
    assert result.joint_velocities is not None and np.all(np.isfinite(result.joint_velocities))
    twist = np.linalg.norm(result.velocities, axis=1)
    assert np.all(np.linalg.norm(result.joint_velocities, axis=1) <= twist / (2 * 0.05) + 1e-9)
    assert result.status == "converged"


def test_unreachable_start_and_goal_name_their_key() -> None:
    with pytest.raises(ScenarioError) as err:
        Simulator(scenario_from_dict(make(start={"cdMc": [0.0, 0.0, -3.0, 0.0, 0.0, 0.0]})))
    assert err.value.key == "start.cdMc" and "cannot reach" in str(err.value)
    start = {"cMo": [0.0, 0.0, 4.0, 0.0, 0.0, 0.0]}
    data = make()
    data["start"] = start
    with pytest.raises(ScenarioError) as err:
        Simulator(scenario_from_dict(data))
    assert err.value.key == "start.cMo"
    with pytest.raises(ScenarioError) as err:
        Simulator(scenario_from_dict(make(robot={"wMo": [3.0, 0.0, -0.6, 180.0, 0.0, 0.0]})))
    assert err.value.key == "desired.cMo"
    data = make(robot={"model": "ur5", "q0_deg": [0, -90, 200, -90, -90, 0]})
    del data["robot"]["wMo"]
    with pytest.raises(ScenarioError) as err:
        Simulator(scenario_from_dict(data))
    assert err.value.key == "robot.q0_deg" and "elbow_joint" in str(err.value)


def test_cli_runs_the_arm_scenario_and_reports_the_joint(tmp_path: Path) -> None:
    text = builtin_scenario_path(ROBOT_SCENARIO).read_text()
    path = tmp_path / "arm.toml"
    path.write_text(text.replace('method = "straight-line"', 'method = "ibvs"', 1))
    done = fsvs_cli("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 1, done.stderr
    assert "joint_limit" in done.stdout and "panda_joint7" in done.stdout
    assert (tmp_path / "out" / "joints.png").exists()


def test_campaign_on_the_arm_counts_joint_limit_stops() -> None:
    from fsvs.campaign import campaign_from_dict, run_campaign

    campaign = campaign_from_dict(
        {
            "base": ROBOT_SCENARIO,
            "methods": ["ibvs", "straight-line"],
            "trials": 3,
            "seed": 18,
            "start": {
                "tilt_deg": [0.0, 20.0],
                "inplane_deg": [-135.0, 135.0],
                "distance_m": [0.9, 1.1],
                "offset_m": 0.0,
            },
            "override": {"max_iterations": 400, "tolerance": 1e-5},
        }
    )
    result = run_campaign(campaign)
    assert len(result.trials) == 6
    for row in result.summary():
        assert "joint_limit_rate" in row and 0.0 <= row["joint_limit_rate"] <= 1.0
    assert {r["status"] for r in result.trials} <= set(STATUSES) | {"error"}
