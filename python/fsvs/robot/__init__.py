"""A robot arm in the loop: eye-in-hand visual servoing on a real arm model (``docs/robot.md``).

:mod:`fsvs.robot.model` loads an arm from ``example-robot-data`` through Pinocchio
(:class:`ArmModel`: forward kinematics, the frame Jacobian ``eJe``, the joint limits),
:mod:`fsvs.robot.eye_in_hand` turns a camera twist into joint velocities
(:class:`EyeInHand`: ``eMc``, ``cVe``, damped least squares, velocity limits, inverse
kinematics) and :mod:`fsvs.robot.arm` is the :class:`Robot` interface with
:class:`SimulatedArm`, its reference implementation.  Pinocchio is imported only when a
model is loaded (the ``robot`` extra: ``pip install "fsvs[robot]"``).
"""

from .arm import JointLimitReached, Robot, SimulatedArm
from .eye_in_hand import (
    DampingRule,
    EyeInHand,
    InverseKinematicsError,
    JointCommand,
    damped_least_squares,
    manipulability,
    scale_to_limits,
    velocity_twist_matrix,
)
from .model import MODELS, ArmModel, ModelSpec, RobotModelError, import_pinocchio

__all__ = [
    "MODELS",
    "ArmModel",
    "DampingRule",
    "EyeInHand",
    "InverseKinematicsError",
    "JointCommand",
    "JointLimitReached",
    "ModelSpec",
    "Robot",
    "RobotModelError",
    "SimulatedArm",
    "damped_least_squares",
    "import_pinocchio",
    "manipulability",
    "scale_to_limits",
    "velocity_twist_matrix",
]
