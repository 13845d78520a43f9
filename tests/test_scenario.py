"""Scenario parsing/validation and the target contours, against independent computations."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import fsvs
import numpy as np
import pytest
from fsvs.config import (
    Scenario,
    ScenarioError,
    builtin_scenario_path,
    builtin_scenarios,
    load_scenario,
    scenario_from_dict,
    targets,
    with_method,
)

PAPER = [
    "moment-polygon-correspondence-free",
    "paper-fig2-straight-line-5dof",
    "paper-fig3-ibvs-5dof",
    "paper-fig4-path-following",
    "paper-fig5-correspondence-free",
    "paper-fig5-noise",
    "robot-panda-fig5-inplane135",
]

MINIMAL = """
name = "minimal"
method = "ibvs"

[camera]
fx = 800.0
fy = 810.0
cx = 320.0
cy = 240.0
width = 640
height = 480

[target]
shape = "circle"

[desired]
cMo = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]

[start]
cdMc = [0.01, 0.0, -0.05, 0.0, 0.0, 5.0]
"""


MINIMAL_DICT: dict[str, Any] = {
    "name": "minimal",
    "method": "ibvs",
    "camera": {"fx": 800.0, "fy": 810.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480},
    "target": {"shape": "circle"},
    "desired": {"cMo": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]},
    "start": {"cdMc": [0.01, 0.0, -0.05, 0.0, 0.0, 5.0]},
}


def minimal() -> dict[str, Any]:
    """The scenario of ``MINIMAL`` as a fresh dict (what the TOML parser returns)."""
    return copy.deepcopy(MINIMAL_DICT)


def test_minimal_text_and_dict_agree(tmp_path: Path) -> None:
    path = tmp_path / "minimal.toml"
    path.write_text(MINIMAL)
    from_file = load_scenario(path)
    from_dict = scenario_from_dict(minimal(), source=str(path))
    assert from_file == from_dict


def shoelace(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# --------------------------------------------------------------------------------------------
# Built-ins and defaults
# --------------------------------------------------------------------------------------------


def test_builtin_scenarios_are_the_paper_experiments() -> None:
    assert builtin_scenarios() == PAPER
    for name in PAPER:
        path = builtin_scenario_path(name)
        assert path == builtin_scenario_path(name + ".toml")
        scenario = load_scenario(path)
        assert scenario.name == name
        assert scenario.source == str(path)


def test_builtin_fig5_values() -> None:
    s = load_scenario(builtin_scenario_path("paper-fig5-correspondence-free"))
    assert s.method == "correspondence-free"
    assert s.target.shape == "blob" and s.target.n_points == 100 and s.target.seed == 3
    assert s.target.sample_offset == 20 and s.true_shift == 20
    assert s.start_cdMc == (0.05, 0.03, -0.15, 12.0, -8.0, 25.0) and s.start_cMo is None
    assert s.tolerance == 1e-6 and s.max_iterations == 3000
    fig2 = load_scenario(builtin_scenario_path("paper-fig2-straight-line-5dof"))
    assert fig2.dof == ("tx", "ty", "tz", "rx", "rz")
    fig4 = load_scenario(builtin_scenario_path("paper-fig4-path-following"))
    assert fig4.path is not None and len(fig4.path.waypoints) == 2
    assert fig4.path.reach_tolerance_m == 0.005


def test_unknown_builtin() -> None:
    with pytest.raises(ScenarioError, match="available: moment-polygon"):
        builtin_scenario_path("nope")


def test_defaults_follow_design() -> None:
    s = scenario_from_dict(minimal())
    assert isinstance(s, Scenario)
    assert s.dof == ("tx", "ty", "tz", "rx", "ry", "rz")
    assert (s.gain, s.dt, s.max_iterations, s.tolerance) == (0.5, 0.04, 2000, 1e-5)
    assert (s.interaction, s.depth, s.features, s.seed) == ("desired", "desired", "points", 0)
    assert s.pixel_sigma == 0.0 and s.max_velocity is None and s.path is None
    t = s.target
    assert (t.petals, t.amplitude, t.inner, t.aspect) == (5, 0.3, 0.5, 0.6)
    assert (t.size, t.n_points, t.sample_offset, t.seed) == (0.1, 100, 0, 0)
    assert s.camera == fsvs.config.Camera(800.0, 810.0, 320.0, 240.0, 640, 480)
    assert s.shift_method == "affine" and s.rotation_gain is None


def test_name_defaults_to_the_file_stem(tmp_path: Path) -> None:
    text = MINIMAL.replace('name = "minimal"\n', "")
    path = tmp_path / "my-run.toml"
    path.write_text(text)
    assert load_scenario(path).name == "my-run"


def test_optional_keys() -> None:
    data = minimal()
    data.update(
        method="correspondence-free",
        shift_method="phase",
        max_velocity=[0.1, 0.5],
        depth=0.8,
        dof=["rz", "tx"],
    )
    data["noise"] = {"pixel_sigma": 0.25}
    s = scenario_from_dict(data)
    assert s.shift_method == "phase" and s.max_velocity == (0.1, 0.5)
    assert s.depth == 0.8 and s.dof == ("tx", "rz") and s.pixel_sigma == 0.25
    data["max_velocity"] = 0.2
    assert scenario_from_dict(data).max_velocity == (0.2, 0.2)


def test_with_method_drops_foreign_options() -> None:
    fig4 = load_scenario(builtin_scenario_path("paper-fig4-path-following"))
    ibvs = with_method(fig4, "ibvs")
    assert ibvs.method == "ibvs" and ibvs.path is None
    assert ibvs.name == "paper-fig4-path-following--ibvs"
    assert ibvs.start_cdMc == fig4.start_cdMc and ibvs.target == fig4.target


# --------------------------------------------------------------------------------------------
# Validation errors: message names the file, the dotted key and what was expected
# --------------------------------------------------------------------------------------------


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *tables, key = dotted.split(".")
    node = data
    for table in tables:
        node = node.setdefault(table, {})
    node[key] = value


def _delete(data: dict[str, Any], dotted: str) -> None:
    *tables, key = dotted.split(".")
    node = data
    for table in tables:
        node = node[table]
    del node[key]


#: (description, mutation, expected key, a fragment of the expected reason)
BAD: list[tuple[str, Any, str, str]] = [
    ("unknown top key", lambda d: _set(d, "gian", 0.5), "gian", "did you mean 'gain'"),
    ("unknown camera key", lambda d: _set(d, "camera.f", 1.0), "camera.f", "unknown key"),
    ("unknown target key", lambda d: _set(d, "target.radius", 1.0), "target.radius", "unknown"),
    ("unknown desired key", lambda d: _set(d, "desired.cdMc", [0] * 6), "desired.cdMc", "cMo"),
    ("unknown noise key", lambda d: _set(d, "noise.sigma", 1.0), "noise.sigma", "pixel_sigma"),
    ("unknown table", lambda d: _set(d, "gripper.x", 1), "gripper", "unknown key"),
    ("zero fx", lambda d: _set(d, "camera.fx", 0.0), "camera.fx", "positive focal length"),
    ("negative fy", lambda d: _set(d, "camera.fy", -5.0), "camera.fy", "positive"),
    ("string fx", lambda d: _set(d, "camera.fx", "800"), "camera.fx", "got string"),
    ("bool cx", lambda d: _set(d, "camera.cx", True), "camera.cx", "got boolean"),
    ("inf cy", lambda d: _set(d, "camera.cy", math.inf), "camera.cy", "finite"),
    ("zero width", lambda d: _set(d, "camera.width", 0), "camera.width", "positive integer"),
    ("float height", lambda d: _set(d, "camera.height", 480.0), "camera.height", "integer"),
    ("missing fx", lambda d: _delete(d, "camera.fx"), "camera.fx", "missing required key"),
    ("missing camera", lambda d: _delete(d, "camera"), "camera", "missing required table"),
    ("camera not a table", lambda d: _set(d, "camera", 3), "camera", "expected a table"),
    ("missing method", lambda d: _delete(d, "method"), "method", "missing required key"),
    ("unknown method", lambda d: _set(d, "method", "vvs"), "method", "'pbvs'"),
    ("typo method", lambda d: _set(d, "method", "ibv"), "method", "did you mean 'ibvs'"),
    ("few points", lambda d: _set(d, "target.n_points", 7), "target.n_points", ">= 8"),
    ("float points", lambda d: _set(d, "target.n_points", 64.0), "target.n_points", "integer"),
    ("zero gain", lambda d: _set(d, "gain", 0.0), "gain", "positive gain"),
    ("negative gain", lambda d: _set(d, "gain", -0.5), "gain", "positive gain"),
    ("zero dt", lambda d: _set(d, "dt", 0), "dt", "positive time step"),
    ("zero iterations", lambda d: _set(d, "max_iterations", 0), "max_iterations", ">= 1"),
    ("zero tolerance", lambda d: _set(d, "tolerance", 0.0), "tolerance", "positive"),
    ("unknown interaction", lambda d: _set(d, "interaction", "avg"), "interaction", "'mean'"),
    ("unknown features", lambda d: _set(d, "features", "edges"), "features", "'image'"),
    ("unknown depth", lambda d: _set(d, "depth", "estimated"), "depth", "'true'"),
    ("negative depth", lambda d: _set(d, "depth", -1.0), "depth", "positive depth"),
    ("unknown dof", lambda d: _set(d, "dof", ["tx", "yaw"]), "dof", "distinct names"),
    ("duplicate dof", lambda d: _set(d, "dof", ["tx", "tx"]), "dof", "duplicates"),
    ("empty dof", lambda d: _set(d, "dof", []), "dof", "non-empty"),
    ("negative seed", lambda d: _set(d, "seed", -1), "seed", "non-negative"),
    ("unknown shape", lambda d: _set(d, "target.shape", "heart"), "target.shape", "'blob'"),
    ("shape key misuse", lambda d: _set(d, "target.petals", 4), "target.petals", "not used"),
    ("zero size", lambda d: _set(d, "target.size", 0.0), "target.size", "positive size"),
    ("bad pose length", lambda d: _set(d, "desired.cMo", [0, 0, 1]), "desired.cMo", "6 numbers"),
    ("bad pose element", lambda d: _set(d, "start.cdMc", [0, 0, "a", 0, 0, 0]), "start.cdMc", "6"),
    ("missing desired", lambda d: _delete(d, "desired"), "desired", "missing required table"),
    ("start both", lambda d: _set(d, "start.cMo", [0, 0, 1, 0, 0, 0]), "start", "got both"),
    ("start neither", lambda d: _delete(d, "start.cdMc"), "start", "got neither"),
    (
        "negative noise",
        lambda d: _set(d, "noise.pixel_sigma", -0.1),
        "noise.pixel_sigma",
        "non-neg",
    ),
    ("path without pf", lambda d: _set(d, "path.waypoints", [[0] * 6]), "path", "path-following"),
    ("pf without path", lambda d: _set(d, "method", "path-following"), "path", "required"),
    ("rotation_gain ibvs", lambda d: _set(d, "rotation_gain", 1.0), "rotation_gain", "only"),
    ("shift_method ibvs", lambda d: _set(d, "shift_method", "phase"), "shift_method", "only"),
    ("bad max_velocity", lambda d: _set(d, "max_velocity", [0.1, 0.0]), "max_velocity", "positive"),
    ("name not string", lambda d: _set(d, "name", 3), "name", "non-empty string"),
    (
        "adaptive with gain",
        lambda d: (
            _set(d, "gain", 0.5),
            _set(d, "adaptive_gain", {"at_zero": 0.1, "at_infinity": 0.5, "slope_at_zero": 20}),
        ),
        "gain",
        "not both",
    ),
    (
        "adaptive missing key",
        lambda d: _set(d, "adaptive_gain", {"at_zero": 0.1, "at_infinity": 1}),
        "adaptive_gain.slope_at_zero",
        "missing required key",
    ),
    (
        "adaptive zero",
        lambda d: _set(
            d, "adaptive_gain", {"at_zero": 0.0, "at_infinity": 0.5, "slope_at_zero": 1}
        ),
        "adaptive_gain.at_zero",
        "positive gain",
    ),
    (
        "adaptive unknown key",
        lambda d: _set(d, "adaptive_gain", {"lambda0": 1.0}),
        "adaptive_gain.lambda0",
        "unknown key",
    ),
    ("pose_source ibvs", lambda d: _set(d, "pose_source", "homography"), "pose_source", "only"),
    (
        "bad pose_source",
        lambda d: (_set(d, "method", "pbvs"), _set(d, "pose_source", "tracker")),
        "pose_source",
        "'homography'",
    ),
]


@pytest.mark.parametrize(("what", "mutate", "key", "fragment"), BAD, ids=[b[0] for b in BAD])
def test_invalid_values_name_the_key(what: str, mutate: Any, key: str, fragment: str) -> None:
    data = minimal()
    mutate(data)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, source="bad.toml")
    err = info.value
    assert isinstance(err, ValueError)
    assert err.key == key and err.path == "bad.toml"
    assert str(err).startswith(f"bad.toml: {key}: ")
    assert fragment in str(err)


PF_BAD: list[tuple[str, Any, str, str]] = [
    ("empty waypoints", lambda d: _set(d, "path.waypoints", []), "path.waypoints", "non-empty"),
    ("bad waypoint", lambda d: _set(d, "path.waypoints", [[0, 0, 0]]), "path.waypoints", "0"),
    ("zero reach", lambda d: _set(d, "path.reach_tolerance_m", 0.0), "path.reach_tolerance_m", ""),
    ("unknown path key", lambda d: _set(d, "path.speed", 1.0), "path.speed", "unknown"),
    ("missing waypoints", lambda d: _delete(d, "path.waypoints"), "path.waypoints", "missing"),
]


@pytest.mark.parametrize(("what", "mutate", "key", "fragment"), PF_BAD, ids=[b[0] for b in PF_BAD])
def test_invalid_path(what: str, mutate: Any, key: str, fragment: str) -> None:
    data = minimal()
    data["method"] = "path-following"
    data["path"] = {"waypoints": [[0.0, 0.0, -0.02, 0.0, 0.0, 2.0]], "reach_tolerance_m": 0.01}
    scenario_from_dict(data)  # valid as is
    mutate(data)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.key == key and fragment in str(info.value)


def test_points_polygon_validation() -> None:
    data = minimal()
    data["target"] = {"shape": "points"}
    with pytest.raises(ScenarioError, match="target.points: missing"):
        scenario_from_dict(data)
    data["target"]["points"] = [[0.0, 0.0], [0.1, 0.0]]
    with pytest.raises(ScenarioError, match="target.points: expected a closed polygon"):
        scenario_from_dict(data)
    data["target"]["points"] = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]
    with pytest.raises(ScenarioError, match="target.points: the polygon has zero area"):
        scenario_from_dict(data)
    data["target"]["points"] = [[0.0, 0.0], [0.1, 0.0], [0.1, "x"]]
    with pytest.raises(ScenarioError, match="vertex 2"):
        scenario_from_dict(data)
    data["target"]["size"] = 0.1
    data["target"]["points"] = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1]]
    with pytest.raises(ScenarioError, match="target.size: not used by shape 'points'"):
        scenario_from_dict(data)


def test_missing_file_and_bad_toml(tmp_path: Path) -> None:
    missing = tmp_path / "absent.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(missing)
    assert info.value.path == str(missing) and info.value.key is None
    assert str(info.value) == f"{missing}: no such file"
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\nmethod = \n')
    with pytest.raises(ScenarioError, match=r"broken\.toml: invalid TOML: .*line 2"):
        load_scenario(broken)
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(ScenarioError, match="folder.toml: is a directory, not a file"):
        load_scenario(folder)


def test_file_errors_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "neg.toml"
    path.write_text(MINIMAL.replace("fx = 800.0", "fx = -1.0"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: camera.fx: expected a positive focal length")


# --------------------------------------------------------------------------------------------
# Targets
# --------------------------------------------------------------------------------------------

SHAPES = [
    ("circle", {}),
    ("ellipse", {"aspect": 0.5}),
    ("rectangle", {"aspect": 0.4}),
    ("star", {"petals": 6, "inner": 0.4}),
    ("flower", {"petals": 5, "amplitude": 0.3}),
    ("blob", {"seed": 3}),
    ("points", {"points": [[0.1, 0.1], [0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1]]}),
]


@pytest.mark.parametrize(("shape", "extra"), SHAPES, ids=[s[0] for s in SHAPES])
def test_targets_are_positively_oriented_in_the_image(shape: str, extra: dict[str, Any]) -> None:
    data = minimal()
    data["target"] = {"shape": shape, "n_points": 64, **extra}
    scenario = scenario_from_dict(data)
    contour = targets.make_target(scenario.target)
    assert contour.shape == (64, 2) and contour.dtype == np.float64
    assert shoelace(contour) > 0.0
    # Seen by a fronto-parallel camera 1 m in front, y down: still positive area.
    cMo = fsvs.pose_to_matrix(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    image, depth = fsvs.project_points(cMo, targets.object_points(contour))
    assert np.allclose(depth, 1.0)
    assert fsvs.contour_area(image) > 0.0 and shoelace(image) > 0.0


def test_circle_and_flower_formulas() -> None:
    theta = 2 * np.pi * np.arange(50) / 50
    c = targets.circle(50, 0.2)
    assert np.allclose(c, 0.2 * np.column_stack([np.cos(theta), np.sin(theta)]), atol=1e-15)
    f = targets.flower(50, 0.1, petals=4, amplitude=0.25)
    r = 0.1 * (1 + 0.25 * np.cos(4 * theta))
    assert np.allclose(np.hypot(f[:, 0], f[:, 1]), r, atol=1e-15)
    assert np.allclose(np.arctan2(f[:, 1], f[:, 0]) % (2 * np.pi), theta % (2 * np.pi))
    e = targets.ellipse(50, 0.1, 0.5)
    assert np.allclose((e[:, 0] / 0.1) ** 2 + (e[:, 1] / 0.05) ** 2, 1.0)


def test_blob_matches_design_formula() -> None:
    rng = np.random.default_rng(3)
    h = np.arange(2, 7)
    a = rng.normal(0.0, 0.25 / h)
    b = rng.normal(0.0, 0.25 / h)
    theta = 2 * np.pi * np.arange(100) / 100
    r = 0.08 * (
        1 + sum(a[i] * np.cos(h[i] * theta) + b[i] * np.sin(h[i] * theta) for i in range(5))
    )
    expected = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    assert np.allclose(targets.blob(100, 0.08, seed=3), expected, atol=1e-15)
    assert not np.allclose(targets.blob(100, 0.08, seed=4), expected)


def test_rectangle_starts_at_a_corner_and_is_uniform_in_arc_length() -> None:
    r = targets.rectangle(80, 0.2, 0.5)
    assert np.allclose(r[0], [0.2, -0.1])
    assert np.allclose(r[1], [0.2, -0.1 + 1.2 / 80])  # perimeter 1.2 m, first along X = size
    steps = np.linalg.norm(np.diff(np.vstack([r, r[:1]]), axis=0), axis=1)
    # Uniform arc length: straight steps are 1.2/80; those cutting a corner are shorter chords.
    assert np.allclose(steps.max(), 1.2 / 80)
    assert np.all(np.isclose(np.abs(r[:, 0]), 0.2) | np.isclose(np.abs(r[:, 1]), 0.1))


def test_star_vertices() -> None:
    s = targets.star(100, 0.1, petals=5, inner=0.5)
    radius = np.hypot(s[:, 0], s[:, 1])
    assert np.allclose(s[0], [0.1, 0.0])
    assert radius.max() <= 0.1 + 1e-12 and radius.min() >= 0.05 * np.cos(np.pi / 5) - 1e-12


def test_clockwise_polygon_is_reversed_keeping_its_first_vertex() -> None:
    clockwise = [[0.1, 0.1], [0.1, -0.1], [-0.1, -0.1], [-0.1, 0.1]]
    assert shoelace(np.array(clockwise)) < 0
    p = targets.polygon(clockwise, 40)
    assert np.allclose(p[0], [0.1, 0.1]) and shoelace(p) > 0
    # The next vertex in the reversed order is (-0.1, 0.1); spacing 0.8 m / 40 = 0.02 m.
    assert np.allclose(p[1], [0.08, 0.1]) and np.allclose(p[5], [0.0, 0.1])


def test_blob_with_non_positive_radius_is_rejected(monkeypatch: pytest.MonkeyPatch) -> None:
    # No seed in the first thousands gives such a blob; force large coefficients instead.
    big = (np.array([1.5, 0.0, 0.0, 0.0, 0.0]), np.zeros(5))
    monkeypatch.setattr(targets, "blob_coefficients", lambda seed: big)
    with pytest.raises(targets.TargetError) as info:
        targets.blob(64, 0.1, seed=1)
    assert info.value.key == "seed"
    data = minimal()
    data["target"] = {"shape": "blob", "seed": 1, "n_points": 64}
    with pytest.raises(ScenarioError, match="target.seed: blob seed 1"):
        scenario_from_dict(data)


@pytest.mark.parametrize(
    ("key", "value"), [("fx", 5e-324), ("fy", 1e-320), ("cx", float("inf")), ("fx", 1e309)]
)
def test_camera_intrinsics_follow_the_core_rule(key: str, value: float) -> None:
    """The scenario parser refuses what fsvs.CameraIntrinsics refuses, at the key."""
    from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict

    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["camera"] = dict(data["camera"], **{key: value})
    with pytest.raises(fsvs.ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.key == f"camera.{key}"
    with pytest.raises(fsvs.CameraError):
        c = data["camera"]
        fsvs.CameraIntrinsics(c["fx"], c["fy"], c["cx"], c["cy"])
