"""Eye-in-hand control: from the camera twist to joint velocities (``docs/robot.md``).

The names are ViSP's (``vpServo::set_cVe`` / ``set_eJe``, ``vpVelocityTwistMatrix``):
``eMc`` is the camera pose in the end-effector (tool) frame, ``cVe`` the 6x6 twist
transform from the tool frame to the camera frame, ``eJe`` the tool's Jacobian in its own
frame (Pinocchio's ``LOCAL``, :meth:`fsvs.robot.ArmModel.eJe`) and ``cJ = cVe @ eJe`` the
camera's.  Twists are ``[v, omega]`` in m/s and rad/s (``docs/conventions.md``), joint
velocities in rad/s.

Joint velocities are the damped least-squares solution ``qdot = cJ^T (cJ cJ^T +
lambda^2 I)^-1 v`` with the damping of :class:`DampingRule` (zero away from
singularities, so that there ``qdot = cJ^+ v`` exactly), then scaled as a whole vector so
that every joint respects its velocity limit (the camera keeps the twist's direction).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import numpy.typing as npt

from .._fsvs import se3_log
from ..geometry import invert_pose
from .model import ArmModel, RobotModelError

Array = npt.NDArray[np.float64]


def velocity_twist_matrix(aMb: npt.ArrayLike) -> Array:
    """``aVb`` (ViSP's ``vpVelocityTwistMatrix(aMb)``): the 6x6 matrix that maps a twist
    ``[v, omega]`` expressed in frame ``b`` to the same rigid motion's twist in frame ``a``,
    ``[[R, [t]x R], [0, R]]`` with ``aMb = [R, t]`` (``cVe = velocity_twist_matrix(cMe)``).
    """
    m = np.asarray(aMb, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise RobotModelError(
            "aMb", f"aMb: expected a finite 4x4 rigid transform, got shape {m.shape}"
        )
    rotation, t = m[:3, :3], m[:3, 3]
    skew = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    twist = np.zeros((6, 6))
    twist[:3, :3] = rotation
    twist[:3, 3:] = skew @ rotation
    twist[3:, 3:] = rotation
    return twist


def manipulability(jacobian: npt.ArrayLike) -> float:
    """Yoshikawa's manipulability ``sqrt(det(J J^T))`` of a 6 x n Jacobian (0 at a
    singular configuration; m^3 for the camera Jacobian, whose rows are 3 linear and 3
    angular)."""
    j = np.asarray(jacobian, dtype=np.float64)
    return math.sqrt(max(float(np.linalg.det(j @ j.T)), 0.0))


@dataclass(frozen=True)
class DampingRule:
    """The damping of the least squares as the manipulability ``w`` falls (Nakamura and
    Hanafusa's rule): ``lambda = max_damping * (1 - w / threshold)`` for ``w < threshold``,
    else 0.  Away from singularities the solution is the exact pseudo-inverse; at a
    singular configuration (``w = 0``) ``lambda = max_damping`` and every joint velocity is
    bounded by ``|v| / (2 max_damping)``."""

    max_damping: float = 0.05
    threshold: float = 0.01

    def __post_init__(self) -> None:
        if not (math.isfinite(self.max_damping) and self.max_damping > 0.0):
            raise RobotModelError(
                "max_damping", f"expected a positive damping, got {self.max_damping!r}"
            )
        if not (math.isfinite(self.threshold) and self.threshold > 0.0):
            raise RobotModelError(
                "threshold", f"expected a positive threshold, got {self.threshold!r}"
            )

    def damping(self, w: float) -> float:
        """``lambda`` at manipulability ``w``."""
        if w >= self.threshold:
            return 0.0
        return self.max_damping * (1.0 - w / self.threshold)


def damped_least_squares(jacobian: npt.ArrayLike, twist: npt.ArrayLike, damping: float) -> Array:
    """``J^T (J J^T + damping^2 I)^-1 twist``: ``J^+ twist`` (least norm) at zero damping."""
    j = np.asarray(jacobian, dtype=np.float64)
    v = np.asarray(twist, dtype=np.float64).reshape(6)
    gram = j @ j.T + damping * damping * np.eye(6)
    return np.asarray(j.T @ np.linalg.solve(gram, v), dtype=np.float64)


def scale_to_limits(qdot: npt.ArrayLike, limits: npt.ArrayLike) -> tuple[Array, float]:
    """The whole vector scaled so that ``|qdot_i| <= limits_i`` for every joint, and the
    factor (1 when no joint exceeds its limit)."""
    velocity = np.asarray(qdot, dtype=np.float64)
    bound = np.asarray(limits, dtype=np.float64)
    ratio = float(np.max(np.abs(velocity) / bound)) if velocity.size else 0.0
    if ratio <= 1.0 or not math.isfinite(ratio):
        return velocity.copy(), 1.0
    return velocity / ratio, 1.0 / ratio


@dataclass(frozen=True)
class JointCommand:
    """The joint velocities for one camera twist, with how they were obtained."""

    qdot: Array
    #: the manipulability of the camera Jacobian at the configuration
    manipulability: float
    #: the damping applied (0 away from singularities)
    damping: float
    #: the factor applied to respect the joint velocity limits (1: none exceeded)
    scale: float


class InverseKinematicsError(ValueError):
    """The arm cannot put the camera at the pose asked (``parameter = "wMc"``)."""

    parameter = "wMc"


class EyeInHand:
    """A camera on an arm's tool: ``eMc`` (4x4, metres) and the damping rule."""

    def __init__(
        self, arm: ArmModel, eMc: npt.ArrayLike, rule: Optional[DampingRule] = None
    ) -> None:
        self.arm = arm
        self.eMc = np.asarray(eMc, dtype=np.float64)
        if self.eMc.shape != (4, 4) or not np.all(np.isfinite(self.eMc)):
            raise RobotModelError("eMc", "expected a finite 4x4 rigid transform")
        self.rule = rule if rule is not None else DampingRule()
        #: the tool twist -> camera twist transform (constant: the camera is rigidly mounted)
        self.cVe = velocity_twist_matrix(invert_pose(self.eMc))

    def wMc(self, q: npt.ArrayLike) -> Array:
        """The camera pose in the world frame at ``q``: ``wMe(q) @ eMc``."""
        return self.arm.wMe(q) @ self.eMc

    def camera_jacobian(self, q: npt.ArrayLike) -> Array:
        """``cVe @ eJe(q)``: the camera twist in the camera frame is ``cJ @ qdot``."""
        return self.cVe @ self.arm.eJe(q)

    def joint_velocities(
        self, q: npt.ArrayLike, twist: npt.ArrayLike, velocity_limits: bool = True
    ) -> JointCommand:
        """The joint velocities that move the camera by ``twist`` (camera frame): damped
        least squares, then (``velocity_limits``) the whole vector scaled to the limits."""
        jacobian = self.camera_jacobian(q)
        w = manipulability(jacobian)
        damping = self.rule.damping(w)
        qdot = damped_least_squares(jacobian, twist, damping)
        scale = 1.0
        if velocity_limits:
            qdot, scale = scale_to_limits(qdot, self.arm.velocity_limit)
        return JointCommand(qdot=qdot, manipulability=w, damping=damping, scale=scale)

    def inverse_kinematics(
        self,
        wMc: npt.ArrayLike,
        seed: npt.ArrayLike,
        tolerance: float = 1e-12,
        max_iterations: int = 300,
    ) -> Array:
        """Joint angles that put the camera at ``wMc``, by closed-loop inverse kinematics
        from ``seed``: ``q <- integrate(q, dls(cJ(q), log(wMc(q)^-1 wMc)))``, the step at most
        0.5 rad, until the pose error (``|log|``, m and rad) is below ``tolerance``.

        Raises :class:`InverseKinematicsError` if it does not converge or ends outside
        the joint position limits."""
        goal = np.asarray(wMc, dtype=np.float64)
        q = self.arm.check_q(seed, "seed")
        error = math.inf
        for _ in range(max_iterations):
            twist = np.asarray(se3_log(invert_pose(self.wMc(q)) @ goal), dtype=np.float64)
            error = float(np.linalg.norm(twist))
            if error < tolerance:
                break
            step = damped_least_squares(self.camera_jacobian(q), twist, 1e-6)
            size = float(np.linalg.norm(step))
            if size > 0.5:
                step *= 0.5 / size
            q = self.arm.integrate(q, step)
        else:
            raise InverseKinematicsError(
                f"the inverse kinematics of '{self.arm.name}' did not converge "
                f"(pose error {error:.3g} after {max_iterations} iterations): out of reach"
            )
        margins = self.arm.limit_margins(q)
        if np.any(margins < 0.0):
            joint = int(np.argmin(margins))
            raise InverseKinematicsError(
                f"the only configuration found puts {self.arm.describe_limit(q, joint)}"
            )
        return q
