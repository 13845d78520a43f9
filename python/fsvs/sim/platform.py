"""What carries the camera in the simulator: a free-flying camera or an arm (``docs/robot.md``).

The one loop of :class:`fsvs.sim.Simulator` measures at ``cMo``, runs the law and hands
the (saturated) camera twist to its platform, which returns the next ``cMo``:

- :class:`FreeFlyingCamera`: ``cMo <- inv(se3_exp(v dt)) @ cMo`` (``docs/conventions.md``);
- :class:`ArmPlatform` (a scenario with ``[robot]``): the twist becomes joint velocities
  (:class:`fsvs.robot.SimulatedArm`), the joints move over ``dt`` and the camera pose
  comes from the forward kinematics, ``cMo = inv(wMe(q) @ eMc) @ wMo``.  A step that
  would cross a joint position limit raises :class:`PlatformStop` (status
  ``joint_limit``) and the arm stays where it is.

Frames: ``w`` the arm's world (base) frame, ``e`` its tool frame, ``c`` the camera, ``o``
the target; poses 4x4 in metres, joint angles in rad.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Protocol

import numpy as np
import numpy.typing as npt

from .._fsvs import pose_to_matrix
from ..config.model import Scenario
from ..config.schema import ScenarioError
from ..geometry import integrate, invert_pose
from .result import Status

Array = npt.NDArray[np.float64]


class PlatformStop(Exception):
    """The platform refused a motion: the run stops with ``status`` and ``reason``."""

    def __init__(self, status: Status, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


class Platform(Protocol):
    """The simulator's camera carrier."""

    def begin(self) -> None:
        """A run starts at the current state: the recorded history restarts there."""
        ...

    def move(self, cMo: Array, velocity: Array, dt: float) -> Array:
        """The pose after holding the camera twist ``velocity`` for ``dt`` from ``cMo``;
        raises :class:`PlatformStop` if the platform cannot move so."""
        ...

    def result_fields(self) -> dict[str, Any]:
        """Extra :class:`fsvs.sim.SimulationResult` fields of the run (none: ``{}``)."""
        ...


class FreeFlyingCamera:
    """The camera moves by the exact SE(3) exponential of the twist."""

    def begin(self) -> None:
        pass

    def move(self, cMo: Array, velocity: Array, dt: float) -> Array:
        return integrate(cMo, velocity, dt)

    def result_fields(self) -> dict[str, Any]:
        return {}


def make_platform(scenario: Scenario, cdMo: Array, start_cMo: Array) -> tuple[Platform, Array]:
    """The scenario's platform and the start ``cMo`` on it (an arm: from the forward
    kinematics of the start configuration)."""
    if scenario.robot is None:
        return FreeFlyingCamera(), start_cMo
    arm = ArmPlatform(scenario, cdMo, start_cMo)
    return arm, arm.cMo()


class ArmPlatform:
    """The camera on the arm of ``scenario.robot`` (:class:`fsvs.config.model.RobotSpec`).

    With ``wMo`` the desired camera pose ``wMo @ inv(cdMo)`` is solved by inverse
    kinematics from ``ik_seed_deg`` (or the model's home), then the start from the desired
    configuration (so both are on the same branch); with ``q0_deg`` the target is placed at
    ``wMo = wMc(q0) @ start_cMo``.  Unreachable poses raise :class:`ScenarioError` naming
    ``desired.cMo`` or the start key.
    """

    def __init__(self, scenario: Scenario, cdMo: Array, start_cMo: Array) -> None:
        from ..robot import (
            ArmModel,
            DampingRule,
            EyeInHand,
            InverseKinematicsError,
            RobotModelError,
            SimulatedArm,
        )

        spec = scenario.robot
        assert spec is not None
        source = scenario.source
        try:
            self.arm = ArmModel.load(spec.model)
        except ImportError as err:
            raise ScenarioError(source, "robot", str(err)) from None
        except RobotModelError as err:
            raise ScenarioError(source, f"robot.{err.parameter}", str(err)) from None
        self.eye_in_hand = EyeInHand(
            self.arm,
            pose_to_matrix(np.array(spec.eMc)),
            DampingRule(spec.damping, spec.manipulability_threshold),
        )
        start_key = "start.cMo" if scenario.start_cMo is not None else "start.cdMc"
        if spec.q0_deg is not None:
            q0 = np.radians(np.array(spec.q0_deg, dtype=np.float64))
            self._check_inside(q0, source, "robot.q0_deg")
            self.wMo = self.eye_in_hand.wMc(q0) @ start_cMo
            #: the configuration whose camera is at the desired pose (None: not solved)
            self.q_desired: Optional[Array] = None
        else:
            assert spec.wMo is not None
            self.wMo = pose_to_matrix(np.array(spec.wMo))
            seed = self.arm.home
            if spec.ik_seed_deg is not None:
                seed = np.radians(np.array(spec.ik_seed_deg, dtype=np.float64))
            solved: list[Array] = []
            for key, cMo, start in (("desired.cMo", cdMo, seed), (start_key, start_cMo, None)):
                try:
                    q = self.eye_in_hand.inverse_kinematics(
                        self.wMo @ invert_pose(cMo), start if start is not None else solved[0]
                    )
                except InverseKinematicsError as err:
                    raise ScenarioError(
                        source,
                        key,
                        f"the camera on '{spec.model}' cannot reach this pose with the "
                        f"target at robot.wMo: {err}",
                    ) from None
                solved.append(q)
            self.q_desired, q0 = solved
        self.robot = SimulatedArm(
            self.eye_in_hand,
            q0,
            scenario.dt,
            substeps=spec.substeps,
            position_limits=spec.joint_limits,
            velocity_limits=spec.velocity_limits == "scale",
            margin=math.radians(spec.limit_margin_deg),
        )
        self.spec = spec
        self.begin()

    def _check_inside(self, q: Array, source: str, key: str) -> None:
        margins = self.arm.limit_margins(q)
        if np.any(margins < 0.0):
            joint = int(np.argmin(margins))
            raise ScenarioError(
                source, key, f"outside the joint limits: {self.arm.describe_limit(q, joint)}"
            )

    def cMo(self) -> Array:
        """The target in the camera frame at the arm's current configuration."""
        return invert_pose(self.eye_in_hand.wMc(self.robot.q)) @ self.wMo

    def _manipulability(self) -> float:
        from ..robot import manipulability

        return manipulability(self.eye_in_hand.camera_jacobian(self.robot.q))

    def begin(self) -> None:
        self.positions: list[Array] = [self.robot.joint_positions()]
        self.velocities: list[Array] = []
        self.manipulabilities: list[float] = [self._manipulability()]
        self.scaled_steps = 0
        self.max_damping = 0.0
        self.stop: Optional[dict[str, Any]] = None

    def move(self, cMo: Array, velocity: Array, dt: float) -> Array:
        from ..robot import JointLimitReached

        try:
            qdot = self.robot.send_camera_twist(velocity)
        except JointLimitReached as err:
            side = err.side
            limit = self.arm.lower[err.joint] if side == "lower" else self.arm.upper[err.joint]
            self.stop = {"joint": err.joint_name, "side": side, "limit_deg": math.degrees(limit)}
            raise PlatformStop(Status.JOINT_LIMIT, err.message) from None
        command = self.robot.last_command
        assert command is not None
        self.scaled_steps += int(command.scale < 1.0)
        self.max_damping = max(self.max_damping, command.damping)
        self.velocities.append(qdot)
        self.positions.append(self.robot.joint_positions())
        self.manipulabilities.append(self._manipulability())
        return self.cMo()

    def result_fields(self) -> dict[str, Any]:
        positions = np.stack(self.positions)
        velocities = np.zeros_like(positions)
        if self.velocities:
            velocities[: len(self.velocities)] = np.stack(self.velocities)
        margins = np.minimum(positions - self.arm.lower, self.arm.upper - positions)
        sample, joint = np.unravel_index(int(np.argmin(margins)), margins.shape)
        steps = np.diff(positions, axis=0)
        summary: dict[str, Any] = {
            "model": self.spec.model,
            "joint_names": list(self.arm.joint_names),
            "joint_limit": self.stop,
            "min_limit_margin_deg": math.degrees(float(margins[sample, joint])),
            "min_limit_margin_joint": self.arm.joint_names[int(joint)],
            "joint_path_length_rad": float(np.sum(np.linalg.norm(steps, axis=1))),
            "min_manipulability": float(np.min(self.manipulabilities)),
            "max_damping": float(self.max_damping),
            "velocity_scaled_steps": int(self.scaled_steps),
            "q_start_deg": np.degrees(positions[0]).tolist(),
            "q_final_deg": np.degrees(positions[-1]).tolist(),
        }
        return {
            "robot": summary,
            "joint_positions": positions,
            "joint_velocities": velocities,
            "manipulability": np.asarray(self.manipulabilities, dtype=np.float64),
            "joint_limits": np.stack([self.arm.lower, self.arm.upper], axis=1),
        }
