"""The ``[robot]`` table of a scenario: the camera on an arm (``docs/robot.md``).

Poses are pose vectors ``[tx, ty, tz, tux, tuy, tuz]`` (metres, degrees), joint angles
in degrees.  Whether a start can be reached is known only with the arm's kinematics: the
simulator solves it and names the start key if it cannot (:mod:`fsvs.sim.platform`).
"""

from __future__ import annotations

import math
from typing import Optional

from ..robot.model import MODELS
from .model import RobotSpec
from .schema import Table, type_name

ROBOT_KEYS = (
    "model",
    "eMc",
    "wMo",
    "q0_deg",
    "ik_seed_deg",
    "joint_limits",
    "limit_margin_deg",
    "velocity_limits",
    "damping",
    "manipulability_threshold",
    "substeps",
)
#: ``joint_limits``: what a step that would cross a position limit does.
JOINT_LIMIT_POLICIES = ("stop", "ignore")
#: ``velocity_limits``: whether the joint velocities are scaled to the model's limits.
VELOCITY_LIMIT_POLICIES = ("scale", "ignore")


def _joint_angles(table: Table, name: str, model: str) -> Optional[tuple[float, ...]]:
    if not table.has(name):
        return None
    value = table.raw(name)
    count = len(MODELS[model].home_deg)
    what = f"an array of {count} joint angles (degrees) for '{model}'"
    if not isinstance(value, (list, tuple)) or len(value) != count:
        raise table.error(name, f"expected {what}, got {type_name(value)}")
    angles = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise table.error(name, f"expected {what}, got an element {type_name(item)}")
        if not math.isfinite(float(item)) or abs(float(item)) > 1e4:
            raise table.error(name, f"expected {what}, got the element {item!r}")
        angles.append(float(item))
    return tuple(angles)


def parse_robot(top: Table) -> Optional[RobotSpec]:
    """``[robot]`` (absent: None, the free-flying camera); every problem names its key."""
    table = top.table("robot", required=False)
    if table is None:
        return None
    table.check_keys(ROBOT_KEYS)
    model = table.choice("model", tuple(MODELS), "ur5")
    if table.has("wMo") == table.has("q0_deg"):
        got = "both" if table.has("wMo") else "neither"
        raise table.error(
            None,
            f"expected exactly one of robot.wMo (the target in the world frame; the start "
            f"solved by inverse kinematics) and robot.q0_deg (the start joint angles), got {got}",
        )
    q0_deg = _joint_angles(table, "q0_deg", model)
    if table.has("ik_seed_deg") and q0_deg is not None:
        raise table.error("ik_seed_deg", "only used with robot.wMo (the start is q0_deg)")
    return RobotSpec(
        model=model,
        eMc=table.pose("eMc") if table.has("eMc") else RobotSpec.eMc,
        wMo=table.pose("wMo") if table.has("wMo") else None,
        q0_deg=q0_deg,
        ik_seed_deg=_joint_angles(table, "ik_seed_deg", model),
        joint_limits=table.choice("joint_limits", JOINT_LIMIT_POLICIES, "stop"),
        limit_margin_deg=table.number(
            "limit_margin_deg",
            0.0,
            minimum=0.0,
            strict_minimum=False,
            maximum=90.0,
            what="a margin in [0, 90) degrees",
        ),
        velocity_limits=table.choice("velocity_limits", VELOCITY_LIMIT_POLICIES, "scale"),
        damping=table.number("damping", 0.05, minimum=0.0, what="a positive damping"),
        manipulability_threshold=table.number(
            "manipulability_threshold",
            0.01,
            minimum=0.0,
            what="a positive manipulability (m^3) below which the damping acts",
        ),
        substeps=table.integer("substeps", 1, minimum=1, maximum=100, what="an integer in 1..100"),
    )
