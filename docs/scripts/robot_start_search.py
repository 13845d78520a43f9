"""The start search behind the built-in scenario on an arm (docs/robot.md).

The Fig. 5 blob seen by a camera on a Franka Panda's hand (the [robot] table of
robot-panda-fig5-inplane135), from starts turned about the optical axis by 100 to 165 deg,
with two seeds of the inverse kinematics (the wrist at -80 or +80 deg) and with or
without the camera speed saturated at 0.1 m/s, 0.3 rad/s.  For each start: IBVS (true
correspondence) and the correspondence-free straight-line servo on the arm, and IBVS on
the free-flying camera from the same start.  Prints one line per start.

    python docs/scripts/robot_start_search.py        # needs pip install ".[robot]"

About 15 s on one core.
"""

from __future__ import annotations

import copy
from typing import Any, Optional

from fsvs.config import ScenarioError, builtin_scenario_path, read_scenario_dict
from fsvs.config import scenario_from_dict as parse
from fsvs.sim import simulate

BASE = read_scenario_dict(builtin_scenario_path("robot-panda-fig5-inplane135"))


def run(method: str, inplane: float, seed7: float, limit: Optional[list[float]], arm: bool) -> str:
    data: dict[str, Any] = copy.deepcopy(BASE)
    data["method"] = method
    data["max_iterations"] = 1500
    data["start"] = {"cdMc": [0.05, 0.03, -0.1, 8.0, -6.0, inplane]}
    data["robot"]["ik_seed_deg"] = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, seed7]
    if limit is None:
        data.pop("max_velocity", None)
    else:
        data["max_velocity"] = limit
    if not arm:
        del data["robot"]
    try:
        result = simulate(parse(data))
    except ScenarioError as err:
        return f"unreachable ({err.reason.split(': ')[-1]})"
    text = f"{result.status} after {result.iterations}"
    if result.robot is not None and result.robot["joint_limit"] is not None:
        text += f" ({result.robot['joint_limit']['joint']})"
    elif result.robot is not None:
        text += (
            f" (margin {result.robot['min_limit_margin_deg']:.1f} deg, "
            f"{result.robot['min_limit_margin_joint']})"
        )
    return text


def main() -> None:
    for limit in (None, [0.1, 0.3]):
        for seed7 in (-80.0, 80.0):
            for inplane in (100.0, 120.0, 135.0, 150.0, 165.0):
                arm_ibvs = run("ibvs", inplane, seed7, limit, arm=True)
                line = f"saturation {limit}, wrist seed {seed7:+.0f}, in-plane {inplane:.0f}: "
                if arm_ibvs.startswith("unreachable"):
                    print(line + arm_ibvs, flush=True)
                    continue
                free = run("ibvs", inplane, seed7, limit, arm=False)
                straight = run("straight-line", inplane, seed7, limit, arm=True)
                print(
                    line + f"IBVS on the arm {arm_ibvs}; free-flying {free}; "
                    f"straight-line on the arm {straight}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
