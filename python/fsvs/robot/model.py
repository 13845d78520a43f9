"""An arm model from ``example-robot-data``, its kinematics from Pinocchio (``docs/robot.md``).

Frames and units (``docs/conventions.md``, ``docs/robot.md``): ``w`` is the model's world
frame (Pinocchio's ``universe``, the arm's base), ``e`` the end-effector (tool) frame
named by :data:`MODELS`; poses are 4x4 rigid transforms in metres, joint angles in
radians, joint velocities in rad/s.  A twist is ``[v, omega]`` (m/s, rad/s), the order of
Pinocchio's ``Motion`` and of fsvs's camera screws.  Nothing here is hand-written
kinematics: the forward kinematics, the frame Jacobian, the joint integration and the
limits are Pinocchio's, read from the URDF that ``example-robot-data`` ships.

Pinocchio is imported when a model is loaded, so the package imports without the
``robot`` extra (``pip install "fsvs[robot]"``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]


class RobotModelError(ValueError):
    """A model that cannot be loaded or a joint vector it cannot take; ``parameter`` names
    the argument (``"model"``, ``"q"``)."""

    def __init__(self, parameter: str, message: str) -> None:
        super().__init__(message)
        self.parameter = parameter


@dataclass(frozen=True)
class ModelSpec:
    """How to load one arm: the ``example-robot-data`` name, the tool frame ``e`` and the
    home configuration (degrees) that seeds the inverse kinematics."""

    robot: str
    tool_frame: str
    home_deg: tuple[float, ...]


#: The arms fsvs knows: ``ur5`` (Universal Robots UR5, 6 revolute joints, the flange frame
#: ``tool0``: z out of the flange) and ``panda`` (Franka Emika Panda, 7 revolute joints,
#: the hand frame ``panda_hand``; its finger joints are locked at the model's reference
#: configuration).  The home configurations point the tool's z axis down.
MODELS: dict[str, ModelSpec] = {
    "ur5": ModelSpec("ur5", "tool0", (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)),
    "panda": ModelSpec("panda", "panda_hand", (0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0)),
}


def import_pinocchio() -> Any:
    """The ``pinocchio`` module, or an ``ImportError`` that says how to install it."""
    try:
        import pinocchio
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"the arm simulation needs Pinocchio and example-robot-data: "
            f"pip install 'fsvs[robot]' ({err})"
        ) from None
    return pinocchio


def robot_extra_installed() -> bool:
    """Whether Pinocchio and example-robot-data are importable (the ``robot`` extra)."""
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("pinocchio", "example_robot_data"))


@functools.cache
def _reduced_model(robot_name: str, tool_frame: str) -> Any:
    """The Pinocchio model of ``robot_name`` with the joints that do not move
    ``tool_frame`` locked at the reference configuration (parsed once per process: the
    URDF takes about a second; the model is only read afterwards)."""
    pin = import_pinocchio()
    robot = _load_robot(robot_name)
    full = robot.model
    tool = full.frames[full.getFrameId(tool_frame)]
    moving = set(full.supports[tool.parentJoint])
    locked = [j for j in range(1, full.njoints) if j not in moving]
    reference = np.array(robot.q0, dtype=np.float64)
    return pin.buildReducedModel(full, locked, reference) if locked else full


def _load_robot(name: str) -> Any:
    try:
        import example_robot_data
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"the arm models come from example-robot-data: pip install 'fsvs[robot]' ({err})"
        ) from None
    return example_robot_data.load(name)


class ArmModel:
    """A fixed-base arm: Pinocchio's model of an ``example-robot-data`` robot, reduced to
    the joints that move the tool frame (the others locked at the reference configuration).

    ``joint_names``, ``lower`` / ``upper`` (rad) and ``velocity_limit`` (rad/s) are the
    URDF's, as Pinocchio reads them.  Build with :meth:`load`.
    """

    def __init__(self, name: str, pin: Any, model: Any, tool_frame: str, home: Array) -> None:
        self.name = name
        self._pin = pin
        self.model = model
        self.data = model.createData()
        self.tool_frame = tool_frame
        self.tool_id = int(model.getFrameId(tool_frame))
        #: the home configuration (rad): the default seed of the inverse kinematics.
        self.home = home
        self.joint_names = tuple(str(model.names[i]) for i in range(1, model.njoints))
        self.lower = np.array(model.lowerPositionLimit, dtype=np.float64)
        self.upper = np.array(model.upperPositionLimit, dtype=np.float64)
        self.velocity_limit = np.array(model.velocityLimit, dtype=np.float64)

    @classmethod
    def load(cls, name: str) -> ArmModel:
        """Load the arm ``name`` (a key of :data:`MODELS`) from example-robot-data.

        Raises :class:`RobotModelError` (``parameter = "model"``) for an unknown name and
        ``ImportError`` without the ``robot`` extra."""
        if name not in MODELS:
            raise RobotModelError(
                "model", f"unknown arm '{name}'; expected one of {', '.join(MODELS)}"
            )
        spec = MODELS[name]
        pin = import_pinocchio()
        model = _reduced_model(spec.robot, spec.tool_frame)
        revolute = all(
            str(model.joints[j].shortname()).startswith("JointModelR")
            for j in range(1, model.njoints)
        )
        if model.nq != model.nv or not revolute:
            raise RobotModelError("model", f"'{name}': fsvs takes arms of revolute joints only")
        home = np.radians(np.array(spec.home_deg, dtype=np.float64))
        return cls(name, pin, model, spec.tool_frame, home)

    @property
    def dof(self) -> int:
        """The number of joints."""
        return int(self.model.nv)

    def check_q(self, q: npt.ArrayLike, parameter: str = "q") -> Array:
        """``q`` as a float vector of :attr:`dof` finite angles, else :class:`RobotModelError`."""
        vector = np.asarray(q, dtype=np.float64).reshape(-1)
        if vector.shape != (self.dof,) or not np.all(np.isfinite(vector)):
            raise RobotModelError(
                parameter,
                f"expected {self.dof} finite joint angles for '{self.name}' "
                f"({', '.join(self.joint_names)}), got {np.asarray(q).shape}",
            )
        return vector

    def wMe(self, q: npt.ArrayLike) -> Array:
        """The tool frame in the world frame at ``q`` (Pinocchio's forward kinematics)."""
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, self.check_q(q))
        return np.array(self.data.oMf[self.tool_id].homogeneous, dtype=np.float64)

    def eJe(self, q: npt.ArrayLike) -> Array:
        """The tool frame's Jacobian in the tool frame (6 x dof, Pinocchio's ``LOCAL``): the
        tool's twist ``[v, omega]`` in its own frame is ``eJe @ qdot``."""
        pin = self._pin
        jacobian = pin.computeFrameJacobian(
            self.model, self.data, self.check_q(q), self.tool_id, pin.LOCAL
        )
        return np.array(jacobian, dtype=np.float64)

    def integrate(self, q: npt.ArrayLike, dq: npt.ArrayLike) -> Array:
        """``q`` moved by the joint displacement ``dq`` (Pinocchio's ``integrate``)."""
        moved = self._pin.integrate(self.model, self.check_q(q), np.asarray(dq, dtype=np.float64))
        return np.array(moved, dtype=np.float64)

    def limit_margins(self, q: npt.ArrayLike) -> Array:
        """Each joint's distance to its nearer position limit (rad; negative outside)."""
        vector = self.check_q(q)
        return np.minimum(vector - self.lower, self.upper - vector)

    def limit_side(self, q: npt.ArrayLike, joint: int) -> str:
        """``"lower"`` or ``"upper"``: the position limit of ``joint`` nearer to ``q``."""
        vector = self.check_q(q)
        below = vector[joint] - self.lower[joint] < self.upper[joint] - vector[joint]
        return "lower" if below else "upper"

    def describe_limit(self, q: npt.ArrayLike, joint: int) -> str:
        """``"<joint> at <angle> deg, its <lower|upper> limit <angle> deg"``."""
        vector = self.check_q(q)
        side = self.limit_side(vector, joint)
        limit = self.lower[joint] if side == "lower" else self.upper[joint]
        return (
            f"{self.joint_names[joint]} at {math.degrees(vector[joint]):.2f} deg, its {side} "
            f"limit {math.degrees(limit):.2f} deg"
        )
