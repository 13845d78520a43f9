"""The robot interface and the simulated arm, its reference implementation (``docs/robot.md``).

:class:`Robot` is what a visual servo needs from an arm: read the joint state, send joint
velocities or a camera twist, each held for one control period.  A driver for a real arm
implements it (its controller tracks the command until the next one);
:class:`SimulatedArm` implements it on an :class:`fsvs.robot.EyeInHand` and advances
its own clock by ``dt`` at every command.  Units: rad, rad/s; twists ``[v, omega]`` of the
camera in the camera frame (m/s, rad/s, ``docs/conventions.md``).
"""

from __future__ import annotations

from typing import Optional, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from .eye_in_hand import EyeInHand, JointCommand, scale_to_limits
from .model import RobotModelError

Array = npt.NDArray[np.float64]


@runtime_checkable
class Robot(Protocol):
    """An arm driven by velocity commands, each held for one control period."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints, in the order of every joint vector."""
        ...

    def joint_positions(self) -> Array:
        """The measured joint angles (rad)."""
        ...

    def send_joint_velocities(self, qdot: npt.ArrayLike) -> None:
        """Command joint velocities (rad/s) for one control period."""
        ...

    def send_camera_twist(self, twist: npt.ArrayLike) -> Array:
        """Command the camera twist (camera frame) for one control period; returns the joint
        velocities it became."""
        ...


class JointLimitReached(RuntimeError):
    """A command would take ``joint`` (its index; ``joint_name``) past a position limit
    (less its margin); the arm did not move.  ``message`` says where."""

    def __init__(self, joint: int, joint_name: str, side: str, message: str) -> None:
        super().__init__(message)
        self.joint = joint
        self.joint_name = joint_name
        self.side = side
        self.message = message


class SimulatedArm:
    """The :class:`Robot` of the simulator: an exact kinematic arm (no dynamics).

    ``send_camera_twist`` holds the camera twist constant over ``dt`` (as an arm's
    Cartesian velocity controller does) and integrates ``qdot = dls(cJ(q), s v)`` with
    ``substeps`` classical Runge-Kutta steps, ``s`` the velocity-limit factor at the start
    of the period; with no damping the camera then follows the screw ``exp(v dt)`` of the
    free-flying camera.  ``send_joint_velocities`` holds the joint velocities (scaled to
    the limits) constant: ``q <- integrate(q, qdot dt)``.  ``position_limits``:
    ``"stop"`` raises :class:`JointLimitReached` (the arm stays where it is) when a command
    would take a joint within ``margin`` (rad) of a limit; ``"ignore"`` moves anyway.
    """

    def __init__(
        self,
        eye_in_hand: EyeInHand,
        q0: npt.ArrayLike,
        dt: float,
        substeps: int = 1,
        position_limits: str = "stop",
        velocity_limits: bool = True,
        margin: float = 0.0,
    ) -> None:
        if position_limits not in ("stop", "ignore"):
            raise RobotModelError(
                "position_limits", f"expected 'stop' or 'ignore', got {position_limits!r}"
            )
        if not dt > 0.0 or int(substeps) < 1 or not margin >= 0.0:
            raise RobotModelError("dt", "expected dt > 0, substeps >= 1 and margin >= 0")
        self.eye_in_hand = eye_in_hand
        self.arm = eye_in_hand.arm
        self.q = self.arm.check_q(q0, "q0").copy()
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.position_limits = position_limits
        self.velocity_limits = velocity_limits
        self.margin = float(margin)
        #: the last command's joint velocities and how they were obtained
        self.last_command: Optional[JointCommand] = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.arm.joint_names

    def joint_positions(self) -> Array:
        return self.q.copy()

    def send_joint_velocities(self, qdot: npt.ArrayLike) -> None:
        velocity = self.arm.check_q(qdot, "qdot")
        scale = 1.0
        if self.velocity_limits:
            velocity, scale = scale_to_limits(velocity, self.arm.velocity_limit)
        self._commit(self.arm.integrate(self.q, velocity * self.dt))
        self.last_command = JointCommand(velocity, float("nan"), 0.0, scale)

    def send_camera_twist(self, twist: npt.ArrayLike) -> Array:
        v = np.asarray(twist, dtype=np.float64).reshape(6)
        command = self.eye_in_hand.joint_velocities(self.q, v, self.velocity_limits)
        v = v * command.scale

        def field(q: Array) -> Array:
            return self.eye_in_hand.joint_velocities(q, v, velocity_limits=False).qdot

        h = self.dt / self.substeps
        q = self.q
        for _ in range(self.substeps):
            k1 = command.qdot if q is self.q else field(q)
            k2 = field(self.arm.integrate(q, k1 * (h / 2)))
            k3 = field(self.arm.integrate(q, k2 * (h / 2)))
            k4 = field(self.arm.integrate(q, k3 * h))
            q = self.arm.integrate(q, (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6))
            self._check(q)
        self._commit(q)
        self.last_command = command
        return command.qdot.copy()

    def _check(self, q: Array) -> None:
        if self.position_limits != "stop":
            return
        margins = self.arm.limit_margins(q)
        if np.any(margins < self.margin):
            joint = int(np.argmin(margins))
            side = self.arm.limit_side(q, joint)
            extra = f" (margin {np.degrees(self.margin):g} deg)" if self.margin > 0 else ""
            raise JointLimitReached(
                joint,
                self.arm.joint_names[joint],
                side,
                f"the next step would take {self.arm.describe_limit(q, joint)}{extra}",
            )

    def _commit(self, q: Array) -> None:
        self._check(q)
        self.q = q
