"""The ``[robot]`` table of a scenario (docs/robot.md): every bad key is a ScenarioError naming
it, and the CLI exits 2 naming file and key.  Needs no Pinocchio (the table is read without
the arm's kinematics), so it runs with and without the robot extra."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
from conftest import fsvs_cli
from fsvs.config import ScenarioError, builtin_scenario_path, load_scenario, scenario_from_dict
from fsvs.config.model import RobotSpec

ROBOT_SCENARIO = "robot-panda-fig5-inplane135"

BASE: dict[str, Any] = {
    "name": "arm",
    "method": "ibvs",
    "camera": {"fx": 800.0, "fy": 800.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480},
    "target": {"shape": "blob", "seed": 3, "n_points": 48, "size": 0.08},
    "desired": {"cMo": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]},
    "start": {"cdMc": [0.03, -0.02, -0.1, 5.0, -4.0, 15.0]},
    "robot": {"wMo": [0.45, 0.1, -0.6, 180.0, 0.0, 0.0]},
}


def with_robot(**robot: Any) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data["robot"].update(robot)
    return data


def test_defaults_and_the_builtin_scenario() -> None:
    scenario = scenario_from_dict(BASE)
    assert scenario.robot == RobotSpec(wMo=(0.45, 0.1, -0.6, 180.0, 0.0, 0.0))
    assert scenario.robot.model == "ur5" and scenario.robot.joint_limits == "stop"
    builtin = load_scenario(builtin_scenario_path(ROBOT_SCENARIO))
    assert builtin.robot is not None and builtin.robot.model == "panda"
    assert scenario_from_dict({k: v for k, v in BASE.items() if k != "robot"}).robot is None


@pytest.mark.parametrize(
    ("robot", "key"),
    [
        ({"modle": "ur5"}, "robot.modle"),
        ({"model": "kuka"}, "robot.model"),
        ({"eMc": [0.0, 0.0, 0.1]}, "robot.eMc"),
        ({"wMo": "here"}, "robot.wMo"),
        ({"q0_deg": [0.0] * 6}, "robot"),  # both wMo and q0_deg
        ({"joint_limits": "clamp"}, "robot.joint_limits"),
        ({"velocity_limits": "off"}, "robot.velocity_limits"),
        ({"limit_margin_deg": -1.0}, "robot.limit_margin_deg"),
        ({"damping": 0.0}, "robot.damping"),
        ({"manipulability_threshold": -0.1}, "robot.manipulability_threshold"),
        ({"substeps": 0}, "robot.substeps"),
        ({"ik_seed_deg": [0.0] * 5}, "robot.ik_seed_deg"),
    ],
)
def test_bad_robot_keys_name_their_key(robot: dict[str, Any], key: str) -> None:
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(with_robot(**robot), source="case.toml")
    assert err.value.key == key, str(err.value)
    assert str(err.value).startswith(f"case.toml: {key}: ")


def test_q0_deg_has_one_angle_per_joint() -> None:
    data = copy.deepcopy(BASE)
    data["robot"] = {"model": "panda", "q0_deg": [0.0] * 6}
    with pytest.raises(ScenarioError, match="7 joint angles") as err:
        scenario_from_dict(data)
    assert err.value.key == "robot.q0_deg"
    data["robot"] = {"model": "panda", "q0_deg": [0.0] * 7, "ik_seed_deg": [0.0] * 7}
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(data)
    assert err.value.key == "robot.ik_seed_deg"
    data["robot"] = {"model": "ur5"}
    with pytest.raises(ScenarioError, match="exactly one of") as err:
        scenario_from_dict(data)
    assert err.value.key == "robot"


def test_without_the_robot_extra_the_run_names_the_table(monkeypatch: pytest.MonkeyPatch) -> None:
    from fsvs.robot import ArmModel
    from fsvs.sim import Simulator

    def missing(name: str) -> ArmModel:
        raise ImportError("the arm simulation needs Pinocchio: pip install 'fsvs[robot]'")

    monkeypatch.setattr(ArmModel, "load", staticmethod(missing))
    with pytest.raises(ScenarioError, match="fsvs\\[robot\\]") as err:
        Simulator(scenario_from_dict(BASE))
    assert err.value.key == "robot"


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ('model = "panda"', 'modle = "panda"', "robot.modle"),
        ('model = "panda"', 'model = "pand"', "robot.model"),
        ("ik_seed_deg = [0.0, -45.0,", "ik_seed_deg = [-45.0,", "robot.ik_seed_deg"),
    ],
)
def test_cli_bad_robot_key_exits_2_naming_file_and_key(
    tmp_path: Path, old: str, new: str, key: str
) -> None:
    text = builtin_scenario_path(ROBOT_SCENARIO).read_text()
    assert old in text
    path = tmp_path / "bad-arm.toml"
    path.write_text(text.replace(old, new, 1))
    done = fsvs_cli("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.startswith(f"fsvs: error: {path}: {key}: "), done.stderr
