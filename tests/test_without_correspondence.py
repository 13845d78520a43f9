"""Every law that needs a correspondence or a pose runs without one (docs/conventions.md).

The straight-line servo, path following and PBVS align the current contour with the
desired one by the contour registration by default, and take the camera pose from it;
the simulator's true correspondence and pose are explicit options
(``correspondence = "true"``, ``pose_source = "simulator"``). These tests hold:

* from projected points, the estimated correspondence gives the run of the true one
  (the registration of projected points is exact), whatever the listing offset;
* from images, nothing but the image reaches the law: shuffling where the extractor
  starts the contour gives the same run, and the options that would read the truth
  are refused;
* the starts named by the issue converge from images.
"""

from __future__ import annotations

from typing import Any

import fsvs
import numpy as np
import pytest
from fsvs.config import (
    ScenarioError,
    builtin_scenario_path,
    read_scenario_dict,
    scenario_from_dict,
)
from fsvs.sim import Simulator


def builtin(name: str, **changes: Any) -> dict[str, Any]:
    data = read_scenario_dict(builtin_scenario_path(name))
    data.update(changes)
    return data


def with_offset(data: dict[str, Any], offset: int) -> dict[str, Any]:
    out = dict(data)
    out["target"] = dict(data["target"], sample_offset=offset)
    return out


def blob_start(**changes: Any) -> dict[str, Any]:
    """The straight-line start of the issue: blob seed 3, 6 DOF."""
    data = builtin("paper-fig2-straight-line-5dof")
    data.pop("dof")
    data["target"] = {"shape": "blob", "n_points": 128, "size": 0.08, "seed": 3}
    data["start"] = {"cdMc": [0.05, 0.02, -0.1, 15.0, 10.0, -100.0]}
    data.update(changes)
    return data


def run(data: dict[str, Any]) -> fsvs.SimulationResult:
    return fsvs.simulate(scenario_from_dict(data))


# --------------------------------------------------------------------------------------------
# From points: the estimated correspondence is the true one
# --------------------------------------------------------------------------------------------

POINT_CASES = [
    ("paper-fig2-straight-line-5dof", {}),
    ("paper-fig2-straight-line-5dof", {"dof": ["tx", "ty", "tz", "rx", "ry", "rz"]}),
    ("paper-fig4-path-following", {}),
]


@pytest.mark.parametrize(("name", "extra"), POINT_CASES)
@pytest.mark.parametrize("offset", [0, 37])
def test_estimated_correspondence_gives_the_true_correspondence_run(
    name: str, extra: dict[str, Any], offset: int
) -> None:
    truth = run(builtin(name, correspondence="true", **extra))
    got = run(with_offset(builtin(name, **extra), offset))
    assert truth.status == got.status == "converged"
    assert got.iterations == truth.iterations
    # the registration of projected points is exact to ~1e-9; the 5-DOF law's iterative
    # rotation estimate carries that into the trajectory to ~3e-7
    np.testing.assert_allclose(got.poses, truth.poses, rtol=0, atol=1e-6)


def test_the_straight_line_law_gets_the_listed_contour_and_the_registration() -> None:
    sim = Simulator(scenario_from_dict(with_offset(builtin("paper-fig2-straight-line-5dof"), 37)))
    law: Any = sim.law
    assert law.correspondence == "registration"
    m = sim.measure()
    law.velocity(m.points)
    # the law found the offset itself and its aligned contour is the true correspondence
    assert law.shift == 37
    np.testing.assert_allclose(np.roll(law.aligned, 37, axis=0), m.points, rtol=0, atol=1e-9)
    true = Simulator(
        scenario_from_dict(builtin("paper-fig2-straight-line-5dof", correspondence="true"))
    )
    assert true.law.correspondence == "given"  # type: ignore[attr-defined]


def test_pbvs_from_the_contour_equals_pbvs_from_the_true_pose() -> None:
    """Fig. 2 start: the pose from the registration of projected points is exact."""
    data = builtin("paper-fig2-straight-line-5dof", method="pbvs")
    data.pop("dof")
    truth = run(dict(data, pose_source="simulator"))
    got = run(with_offset(data, 19))
    assert got.to_dict()["pose_source"] == "contour"
    assert truth.status == got.status == "converged"
    assert abs(got.max_line_deviation_m - truth.max_line_deviation_m) < 1e-3
    np.testing.assert_allclose(got.poses, truth.poses, rtol=0, atol=1e-9)


def test_pbvs_from_the_contour_in_the_core() -> None:
    # independent check: the pose that PBVS uses is the simulator's true cdMc
    data = builtin("paper-fig2-straight-line-5dof", method="pbvs")
    data.pop("dof")
    sim = Simulator(scenario_from_dict(with_offset(data, 5)))
    m = sim.measure()
    sim.control(m)
    pbvs: Any = sim.law
    np.testing.assert_allclose(pbvs.pose, sim.cdMc, rtol=0, atol=1e-9)
    assert pbvs.shift == 5


def test_path_following_takes_the_pose_from_the_contour() -> None:
    sim = Simulator(scenario_from_dict(with_offset(builtin("paper-fig4-path-following"), 11)))
    law: Any = sim.law
    m = sim.measure()
    law.velocity(m.points)  # no pose given
    np.testing.assert_allclose(law.pose, sim.cdMc, rtol=0, atol=1e-9)
    n, d = sim.desired_plane
    np.testing.assert_allclose(law.plane, [*n, d], rtol=0, atol=1e-9)


# --------------------------------------------------------------------------------------------
# From images
# --------------------------------------------------------------------------------------------


def test_image_scenarios_refuse_what_reads_the_truth() -> None:
    cases = [
        ({"method": "ibvs"}, "method", "correspondence-free, straight-line"),
        ({"method": "fourier-ibvs"}, "method", "needs the point correspondence"),
        ({"correspondence": "true"}, "correspondence", "features = 'points'"),
        ({"depth": "true"}, "depth", "true current depths"),
    ]
    for change, key, text in cases:
        data = blob_start(features="image", **change)
        with pytest.raises(ScenarioError, match=text) as info:
            scenario_from_dict(data)
        assert info.value.key == key
    for source in ("simulator", "homography"):
        data = blob_start(features="image", method="pbvs", pose_source=source)
        with pytest.raises(ScenarioError, match="use 'contour'"):
            scenario_from_dict(data)


def test_correspondence_key_belongs_to_the_methods_that_pair_points() -> None:
    data = builtin("paper-fig5-correspondence-free", correspondence="true")
    with pytest.raises(ScenarioError, match="'straight-line' or 'path-following'"):
        scenario_from_dict(data)


def path_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance (m) of a point of path ``a`` to the polyline ``b`` (brute force)."""
    start, seg = b[:-1], np.diff(b, axis=0)
    rel = a[:, None, :] - start[None, :, :]
    length2 = np.maximum(np.sum(seg * seg, axis=1), 1e-300)
    u = np.clip(np.sum(rel * seg[None], axis=2) / length2, 0.0, 1.0)
    foot = start[None] + u[..., None] * seg[None]
    return float(np.max(np.min(np.linalg.norm(a[:, None, :] - foot, axis=2), axis=1)))


def image_run(
    monkeypatch: pytest.MonkeyPatch, data: dict[str, Any], roll: int
) -> fsvs.SimulationResult:
    """The run with the extractor's start moved by ``roll`` vertices of the extracted
    outline (in the desired image and in every current one)."""
    from fsvs import imaging

    real = imaging.ImageSensor.measure

    def measure(self: Any, *args: Any, **kwargs: Any) -> Any:
        return np.roll(real(self, *args, **kwargs), roll, axis=0)

    with monkeypatch.context() as patch:
        patch.setattr(imaging.ImageSensor, "measure", measure)
        return run(data)


@pytest.mark.parametrize(
    ("data", "path_tol_m"),
    [
        pytest.param(blob_start(features="image"), 5e-4, id="straight-line"),
        pytest.param(builtin("paper-fig4-path-following", features="image"), 5e-4, id="path"),
        pytest.param(blob_start(features="image", method="pbvs"), 5e-4, id="pbvs-contour"),
        # the normal-error law on N arc-length samples follows the sampling more closely
        pytest.param(
            builtin("paper-fig5-correspondence-free", features="image"), 5e-3, id="corr-free"
        ),
    ],
)
def test_no_law_in_the_image_loop_depends_on_where_the_extractor_starts(
    data: dict[str, Any], path_tol_m: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Another start is another arc-length sampling of the same outline: the run ends the
    same way, on the same path to within the sampling's effect."""
    base = image_run(monkeypatch, data, 0)
    assert base.status == "converged", base.stop_reason
    for roll in (17, 640):
        other = image_run(monkeypatch, data, roll)
        assert other.status == "converged", (roll, other.stop_reason)
        assert other.final_translation_error_m < 1e-3
        gap = path_gap(other.camera_positions, base.camera_positions)
        assert gap < path_tol_m, (roll, gap)


def test_the_image_loop_gives_the_law_the_extractor_listing() -> None:
    data = blob_start(features="image")
    sim = Simulator(scenario_from_dict(data))
    m = sim.measure()
    outline = sim.sensor.measure(sim.cMo, sim.contour)
    # the law's contour starts at the extractor's first vertex, with 4 N points
    assert m.observed is not None and len(m.observed) == 4 * 128
    np.testing.assert_allclose(m.observed[0], outline[0], rtol=0, atol=1e-12)
    # and not at the image of target point 0 (the metrics' listing)
    assert np.linalg.norm(m.observed[0] - m.true_points[0]) > 5 / 800


def test_straight_line_from_images_converges_on_the_issue_start() -> None:
    """Blob seed 3 from cdMc = [0.05, 0.02, -0.1, 15, 10, -100]: it ended target_lost."""
    result = run(blob_start(features="image", tolerance=1e-4))
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 2e-3
    assert result.final_rotation_error_deg < 0.1
    assert result.max_line_deviation_m < 2e-3


def test_straight_line_5dof_from_images_keeps_the_flower_twin() -> None:
    """Fig. 2 (5-petal flower, 5 DOF) from images: the registration's prior keeps the
    twin from frame to frame (without it the noise picked a twin at random and the
    camera stalled 15 mm off)."""
    result = run(builtin("paper-fig2-straight-line-5dof", features="image", tolerance=1e-4))
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 2e-3
    assert result.final_rotation_error_deg < 0.1


def test_path_following_from_images_reaches_every_waypoint() -> None:
    result = run(builtin("paper-fig4-path-following", features="image"))
    data = result.to_dict()
    assert result.status == "converged", result.stop_reason
    assert data["waypoints"]["reached"] == data["waypoints"]["total"] == 2
    assert data["waypoints"]["max_path_deviation_m"] < 0.015


# --------------------------------------------------------------------------------------------
# Symmetric targets: a correspondence-free law may reach a twin of the goal
# --------------------------------------------------------------------------------------------


def test_symmetry_twins_of_the_built_in_shapes() -> None:
    from fsvs.config import targets
    from fsvs.sim import symmetry_twins

    flower = symmetry_twins(targets.flower(100, 0.08, petals=5))
    assert [k for k, _ in flower] == [0, 20, 40, 60, 80]
    np.testing.assert_allclose([t for _, t in flower], np.radians([0, 72, 144, 216, 288]))
    # brute force: each twin maps the polygon onto its rolled self
    c = targets.flower(100, 0.08, petals=5)
    for k, theta in flower:
        r = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        np.testing.assert_allclose(c @ r.T, np.roll(c, -k, axis=0), atol=1e-12)
    assert len(symmetry_twins(targets.star(100, 0.08))) == 5
    assert len(symmetry_twins(targets.rectangle(100, 0.08))) == 2
    assert len(symmetry_twins(targets.blob(100, 0.08, 3))) == 1
    # sampled without the symmetry (128 points of a 5-petal flower): no twin of its points
    assert len(symmetry_twins(targets.flower(128, 0.08, petals=5))) == 1


def test_a_flower_seen_half_a_turn_away_converges_at_a_twin() -> None:
    data = builtin("paper-fig5-correspondence-free", method="straight-line")
    data["target"] = {"shape": "flower", "n_points": 100, "size": 0.08}
    data["start"] = {"cdMc": [0.02, -0.01, -0.1, 8.0, -5.0, 150.0]}
    estimated = run(data)
    assert estimated.status == "converged", estimated.stop_reason
    twin = estimated.to_dict()["goal_twin"]
    assert twin["shift"] in (20, 40, 60, 80)
    # the nearest twin, 144 deg about the target normal: the camera turns by about 6 deg
    # about its axis (plus the tilt it removes), not by 150
    assert twin["rotation_deg"] in (pytest.approx(144.0), pytest.approx(216.0))
    turn = estimated.poses[0][:3, :3].T @ estimated.poses[-1][:3, :3]
    assert np.degrees(np.linalg.norm(fsvs.so3_log(turn))) < 12.0
    assert estimated.final_translation_error_m < 1e-4
    assert estimated.final_rotation_error_deg < 0.01
    assert estimated.path_length_m < 0.2
    # with the true correspondence the camera must turn 150 deg to the one goal
    truth = run(dict(data, correspondence="true"))
    assert truth.to_dict().get("goal_twin") is None


def test_moments_from_images_take_the_current_plane_from_the_contour() -> None:
    """The moment law's mean interaction needs the current plane: from an image it comes
    from the contour registration's pose, not from the simulator."""
    data = blob_start(method="moments", features="image")
    data["start"] = {"cdMc": [0.03, 0.02, -0.1, 8.0, 5.0, 30.0]}
    sim = Simulator(scenario_from_dict(data))
    m = sim.measure()
    from fsvs.sim import inverse_depth_plane

    estimated = np.array(sim.current_plane(m))
    true = np.array(inverse_depth_plane(m.cMo))
    np.testing.assert_allclose(estimated, true, rtol=0, atol=2e-3 * np.abs(true).max())
    result = run(data)
    assert result.status == "converged", result.stop_reason
    assert result.final_translation_error_m < 1e-3
