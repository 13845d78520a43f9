"""Images in the loop (fsvs.imaging, features = "image", fsvs velocity / fsvs track).

Every image here is rendered by the project itself, so the true polygon is known.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

import fsvs
import numpy as np
import pytest
from fsvs import imaging
from fsvs.cli import image as image_cli
from fsvs.cli import main
from fsvs.config import (
    ScenarioError,
    Target,
    builtin_scenario_path,
    read_scenario_dict,
    scenario_from_dict,
    targets,
)
from fsvs.sim import Simulator, invert_pose

cv2 = pytest.importorskip("cv2")

FIG5_START = [0.05, 0.03, -0.15, 12.0, -8.0, 25.0]  # cdMc of paper-fig5-correspondence-free


def blob(n_points: int = 100) -> np.ndarray:
    return targets.make_target(Target(shape="blob", n_points=n_points, size=0.08, seed=3))


def camera(scale: float = 1.0) -> tuple[fsvs.CameraIntrinsics, int, int]:
    """The paper's 640x480 fx = 800 camera, or the same field of view at ``scale``."""
    f = 800.0 * scale
    w, h = int(640 * scale), int(480 * scale)
    return fsvs.CameraIntrinsics(f, f, w / 2.0, h / 2.0), w, h


def pose(vector: list[float]) -> np.ndarray:
    return fsvs.pose_to_matrix(np.array(vector, dtype=np.float64))


CDMO = pose([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def start_cMo(cdMc: list[float]) -> np.ndarray:
    return invert_pose(pose(cdMc)) @ CDMO


def polygon_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Signed distance (pixels, positive outside) of points to a closed polygon."""
    poly = polygon.astype(np.float32).reshape(-1, 1, 2)
    return np.array([-cv2.pointPolygonTest(poly, (float(p[0]), float(p[1])), True) for p in points])


def projected_pixels(cMo: np.ndarray, contour: np.ndarray, cam: Any) -> np.ndarray:
    pixels, _ = imaging.project_pixels(cMo, contour, cam[0])
    return pixels


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


def test_render_shape_levels_and_seeded_noise() -> None:
    cam = camera(0.25)
    image = imaging.render_target(CDMO, blob(), cam)
    assert image.shape == (120, 160) and image.dtype == np.uint8
    assert image[0, 0] == 200 and image[60, 80] == 50  # background, target centre
    a = imaging.render_target(CDMO, blob(), cam, noise=5.0, seed=7)
    b = imaging.render_target(CDMO, blob(), cam, noise=5.0, seed=7)
    c = imaging.render_target(CDMO, blob(), cam, noise=5.0, seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 4.0 < float(np.std(a.astype(float) - image)) < 6.0


def test_render_area_is_unbiased() -> None:
    """The anti-aliased coverage integrates to the polygon area (sub-pixel placements)."""
    rng = np.random.default_rng(0)
    biases = []
    for _ in range(10):
        centre = rng.uniform(40.0, 41.0, 2)
        t = rng.uniform(0.0, np.pi) + np.arange(5) * 2.0 * np.pi / 5.0
        poly = np.column_stack([centre[0] + 25.0 * np.cos(t), centre[1] + 25.0 * np.sin(t)])
        image = imaging.render_polygons(poly, 80, 80, foreground=255.0, background=0.0)
        x, y = poly[:, 0], poly[:, 1]
        area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        perimeter = np.sum(np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1))
        biases.append((float(image.sum()) / 255.0 - area) / perimeter)  # edge shift, pixels
    assert abs(np.mean(biases)) < 0.01 and np.max(np.abs(biases)) < 0.03


def test_render_rejects_a_target_behind_the_camera() -> None:
    with pytest.raises(imaging.RenderError, match="not in front"):
        imaging.render_target(pose([0.0, 0.0, -1.0, 0.0, 0.0, 0.0]), blob(), camera(0.25))


def test_grey_noise_mapping() -> None:
    assert imaging.edge_slope(150.0, 0.0) == 150.0
    assert imaging.edge_slope(150.0, 1.0) == pytest.approx(150.0 * math.erf(1 / (2 * math.sqrt(2))))
    assert imaging.grey_noise_for_pixel_sigma(0.5, 150.0, 2.0) == pytest.approx(
        0.5 * imaging.edge_slope(150.0, 2.0)
    )


# --------------------------------------------------------------------------------------------
# Extraction accuracy against the known polygon
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "cMo_vector",
    [[0.003, 0.002, 1.0, 0.0, 0.0, 0.0], [0.05, -0.03, 0.9, 20.0, -15.0, 30.0]],
    ids=["fronto-parallel", "tilted"],
)
def test_subpixel_accuracy_on_a_sharp_render(cMo_vector: list[float], record_property: Any) -> None:
    cam = camera()
    contour = blob()
    cMo = pose(cMo_vector)
    image = imaging.render_target(cMo, contour, cam, supersample=8)
    found = imaging.contour_pixels(image)
    truth = projected_pixels(cMo, contour, cam)
    d = polygon_distance(found.points, truth)
    rms, bias = float(np.sqrt(np.mean(d**2))), float(np.mean(d))
    raw = polygon_distance(found.boundary.astype(np.float64), truth)
    record_property("subpixel_rms_px", rms)
    print(
        f"sub-pixel error: rms {rms:.4f} px, mean {bias:+.4f} px, max {np.max(np.abs(d)):.3f} px "
        f"(boundary pixels: rms {np.sqrt(np.mean(raw**2)):.3f} px)"
    )
    assert rms < 0.06 and abs(bias) < 0.02 and np.max(np.abs(d)) < 0.25
    assert np.sqrt(np.mean(raw**2)) > 0.4  # the refinement does something
    assert abs(found.threshold - 125.0) < 1.0 and found.dark_target


def test_extract_contour_normalized_orientation_and_length() -> None:
    cam = camera(0.5)
    cMo = pose([0.01, 0.0, 1.0, 5.0, 0.0, 10.0])
    image = imaging.render_target(cMo, blob(), cam)
    points = imaging.extract_contour(image, cam, 64)
    assert points.shape == (64, 2)
    assert fsvs.contour_area(points) > 0.0
    steps = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
    assert np.ptp(steps) < 0.1 * np.mean(steps)  # uniform in arc length
    truth, _ = fsvs.project_points(cMo, targets.object_points(blob()))
    d = polygon_distance(points * 400.0, np.asarray(truth) * 400.0)
    assert np.sqrt(np.mean(d**2)) < 0.1
    # a bright target on a dark background is found too
    bright = 255 - image
    again = imaging.extract_contour(bright, cam, 64)
    assert imaging.contour_pixels(bright).dark_target is False
    assert np.max(np.abs(again - points)) < 1e-9 + 0.02 / 400.0


def test_extraction_with_noise_and_blur() -> None:
    cam = camera(0.5)
    cMo = pose([0.01, 0.0, 1.0, 5.0, 0.0, 10.0])
    truth = projected_pixels(cMo, blob(), cam)
    image = imaging.render_target(cMo, blob(), cam, blur_sigma=1.0, noise=10.0, seed=1)
    found = imaging.contour_pixels(image, smooth_sigma=1.0)
    d = polygon_distance(found.points, truth)
    assert np.sqrt(np.mean(d**2)) < 0.3


# --------------------------------------------------------------------------------------------
# Error cases
# --------------------------------------------------------------------------------------------


def test_blank_image_has_no_contour() -> None:
    with pytest.raises(imaging.NoContourError, match="contrast|uniform"):
        imaging.contour_pixels(np.full((60, 80), 128, dtype=np.uint8))
    speckle = np.clip(np.random.default_rng(0).normal(128, 3, (60, 80)), 0, 255).astype(np.uint8)
    with pytest.raises(imaging.NoContourError):
        imaging.contour_pixels(speckle)


def test_two_equal_blobs_are_ambiguous() -> None:
    square = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]])
    image = imaging.render_polygons([square + 10.0, square + [50.0, 15.0]], 100, 60)
    with pytest.raises(imaging.AmbiguousContourError, match="same area"):
        imaging.contour_pixels(image)
    # clearly different sizes: the larger one is the target
    image = imaging.render_polygons([square + 10.0, 0.5 * square + [50.0, 15.0]], 100, 60)
    found = imaging.contour_pixels(image)
    assert np.all(found.points[:, 0] < 31.0)


def test_contour_touching_the_border_is_rejected() -> None:
    square = np.array([[-5.0, 10.0], [30.0, 10.0], [30.0, 40.0], [-5.0, 40.0]])
    with pytest.raises(imaging.BorderContactError, match="border"):
        imaging.contour_pixels(imaging.render_polygons(square, 80, 60))


def test_image_errors_are_value_errors() -> None:
    for cls in (
        imaging.NoContourError,
        imaging.AmbiguousContourError,
        imaging.BorderContactError,
        imaging.CameraFileError,
        imaging.ImageReadError,
        imaging.RenderError,
    ):
        assert issubclass(cls, imaging.ImageError) and issubclass(cls, ValueError)


def test_camera_size_mismatch() -> None:
    cam = camera(0.25)
    image = imaging.render_target(CDMO, blob(), camera(0.5))
    with pytest.raises(imaging.ImageError, match="320x240 pixels but the camera is 160x120"):
        imaging.extract_contour(image, cam, 50)


# --------------------------------------------------------------------------------------------
# Camera files
# --------------------------------------------------------------------------------------------


def write_opencv_camera(path: Path, distortion: Any = None, **overrides: Any) -> Path:
    storage = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    matrix = overrides.get(
        "camera_matrix", np.array([[800.0, 0, 320.0], [0, 810.0, 240.0], [0, 0, 1]])
    )
    if matrix is not None:
        storage.write("camera_matrix", matrix)
    storage.write("image_width", overrides.get("image_width", 640))
    storage.write("image_height", 480)
    if distortion is not None:
        storage.write("distortion_coefficients", np.asarray(distortion, dtype=np.float64))
    storage.release()
    return path


def test_camera_toml(tmp_path: Path) -> None:
    path = tmp_path / "cam.toml"
    path.write_text(
        "[camera]\nfx = 800.0\nfy = 810\ncx = 320.0\ncy = 240.0\nwidth = 640\nheight = 480\n"
    )
    cam = imaging.load_camera(path)
    assert (cam.intrinsics.fx, cam.intrinsics.fy, cam.size) == (800.0, 810.0, (640, 480))
    assert cam.distortion is None


@pytest.mark.parametrize("suffix", [".yaml", ".xml"])
def test_camera_opencv_file(tmp_path: Path, suffix: str) -> None:
    cam = imaging.load_camera(write_opencv_camera(tmp_path / f"cam{suffix}"))
    assert (cam.intrinsics.fx, cam.intrinsics.fy, cam.intrinsics.cx) == (800.0, 810.0, 320.0)
    assert cam.size == (640, 480) and cam.distortion is None


def test_camera_with_distortion_undistorts_the_contour(tmp_path: Path) -> None:
    cam = imaging.load_camera(
        write_opencv_camera(tmp_path / "cam.yaml", distortion=[0.1, -0.05, 0.0, 0.0, 0.0])
    )
    assert cam.distortion is not None and cam.distortion.shape == (5,)
    pixels = np.array([[320.0, 240.0], [600.0, 400.0]])
    normalized = imaging.pixels_to_normalized(pixels, cam)
    assert np.allclose(normalized[0], 0.0, atol=1e-12)
    plain = imaging.pixels_to_normalized(pixels, cam.intrinsics)
    assert np.linalg.norm(normalized[1]) < np.linalg.norm(plain[1])  # barrel: k1 > 0


@pytest.mark.parametrize(
    "name, text, match",
    [
        ("missing.toml", None, "no such file"),
        ("nocam.toml", "[other]\nx = 1\n", "camera"),
        (
            "bad.toml",
            "[camera]\nfx = -1.0\nfy = 1.0\ncx = 0\ncy = 0\nwidth = 10\nheight = 10\n",
            "camera.fx",
        ),
        ("short.toml", "[camera]\nfx = 1.0\n", "camera.fy"),
        ("garbage.yaml", "this: [is: not", "cam"),
        ("missing.yaml", None, "no such file"),
    ],
)
def test_bad_camera_files(tmp_path: Path, name: str, text: Any, match: str) -> None:
    path = tmp_path / name
    if text is not None:
        path.write_text(text)
    with pytest.raises(imaging.CameraFileError, match=match) as info:
        imaging.load_camera(path)
    assert str(path) in str(info.value)


def test_opencv_camera_file_without_matrix(tmp_path: Path) -> None:
    path = write_opencv_camera(tmp_path / "cam.yaml", camera_matrix=None)
    with pytest.raises(imaging.CameraFileError, match="camera_matrix"):
        imaging.load_camera(path)


# --------------------------------------------------------------------------------------------
# The normal-error law
# --------------------------------------------------------------------------------------------


def jacobian(features: Any, h: float = 1e-6) -> np.ndarray:
    columns = []
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        plus = features(invert_pose(fsvs.se3_exp(e)) @ CDMO)
        minus = features(invert_pose(fsvs.se3_exp(-e)) @ CDMO)
        columns.append(((plus - minus) / (2 * h)).reshape(-1))
    return np.column_stack(columns)


def test_arc_length_samples_make_point_ibvs_locally_unstable() -> None:
    """At the Fig. 5 goal, L(s*)^+ J has a negative eigenvalue for arc-length samples;
    the normal-error law's linearization is the identity to a few percent."""
    object_points = targets.object_points(blob())

    def arc(cMo: np.ndarray) -> np.ndarray:
        points, _ = fsvs.project_points(cMo, object_points)
        points = np.asarray(points)
        return imaging.anchor_contour(points, points[0], 100)

    s_star = arc(CDMO)
    J = jacobian(arc)
    L = fsvs.interaction_matrix(s_star, 1.0)
    eig = np.linalg.eigvals(np.linalg.pinv(L) @ J)
    assert np.min(eig.real) < 0.0
    normals = imaging.contour_normals(s_star)
    rows = normals[:, :1] * L[0::2] + normals[:, 1:] * L[1::2]
    J_n = normals[:, :1] * J[0::2] + normals[:, 1:] * J[1::2]
    eig_n = np.linalg.eigvals(np.linalg.pinv(rows) @ J_n)
    assert np.all(np.abs(eig_n - 1.0) < 0.1)


def test_normal_law_is_zero_at_the_goal_and_finds_the_shift() -> None:
    desired = fsvs.resample_contour(
        np.asarray(fsvs.project_points(CDMO, targets.object_points(blob()))[0]), 100
    )
    law = imaging.NormalContourIBVS(np.roll(desired, -20, axis=0), 1.0)
    v = law.velocity(desired)
    assert np.allclose(v, 0.0, atol=1e-6) and law.shift == 20 and law.error_rms < 1e-6
    moved = desired + [0.01, 0.0]  # the image moved right: the camera follows it (vx > 0)
    v = law.velocity(moved)
    assert v[0] == pytest.approx(0.5 * 0.01, rel=0.02) and abs(v[0]) > 10 * np.max(np.abs(v[1:]))
    masked = imaging.NormalContourIBVS(desired, 1.0, dof=["tx", "ty", "tz", "rx", "rz"])
    assert masked.velocity(moved)[4] == 0.0


# --------------------------------------------------------------------------------------------
# Scenarios and the simulator
# --------------------------------------------------------------------------------------------


def fig5_image_scenario(**image: Any) -> dict[str, Any]:
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["features"] = "image"
    # the same field of view at half the resolution (a faster test)
    data["camera"] = {
        "fx": 400.0,
        "fy": 400.0,
        "cx": 160.0,
        "cy": 120.0,
        "width": 320,
        "height": 240,
    }
    data["gain"] = 2.0  # (the paper's 0.5 takes four times as many steps)
    data["tolerance"] = 1e-5
    data["max_iterations"] = 400
    if image:
        data["image"] = image
    return data


def test_image_keys_are_validated() -> None:
    data = fig5_image_scenario(blur_sigma=0.5, noise=2.0, supersample=4)
    spec = scenario_from_dict(data).image
    assert spec is not None and (spec.blur_sigma, spec.noise, spec.supersample) == (0.5, 2.0, 4)
    assert scenario_from_dict(fig5_image_scenario()).image == imaging_spec_default()
    bad = [
        ({"blur": 1.0}, "image.blur"),
        ({"supersample": 0}, "image.supersample"),
        ({"supersample": 65}, "image.supersample"),
        ({"foreground": 300.0}, "image.foreground"),
        ({"foreground": 100.0, "background": 110.0}, "image.background"),
        ({"error": "tangent"}, "image.error"),
    ]
    for image, key in bad:
        with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
            scenario_from_dict(fig5_image_scenario(**image))
    both = fig5_image_scenario(noise=2.0)
    both["noise"] = {"pixel_sigma": 0.5}
    with pytest.raises(ScenarioError, match="image.noise"):
        scenario_from_dict(both)
    points = fig5_image_scenario(blur_sigma=1.0)
    points["features"] = "points"
    with pytest.raises(ScenarioError, match="only allowed with features = 'image'"):
        scenario_from_dict(points)


def imaging_spec_default() -> Any:
    from fsvs.config import ImageSpec

    return ImageSpec()


def test_simulator_measures_from_the_image() -> None:
    sim = Simulator(scenario_from_dict(fig5_image_scenario()))
    # the desired contour comes from the rendered desired image; the law gets it listed
    # from where the extractor starts it (not from the image of target point 0: that is
    # the true correspondence, which a camera does not have)
    m = sim.measure_pose(sim.cdMo)
    assert np.array_equal(sim.desired, m.points)
    found = imaging.contour_pixels(sim.sensor.last_image, polarity="dark")
    start = sim.sensor.intrinsics.pixels_to_normalized(found.points[:1])[0]
    assert m.observed is not None
    np.testing.assert_allclose(m.observed[0], start, atol=1e-12)
    law_desired = np.roll(sim.listed_desired, sim.offset, axis=0)
    np.testing.assert_allclose(law_desired, m.observed, atol=1e-12)
    assert not np.allclose(m.observed[0], m.true_points[0], atol=1.0 / 400.0)
    # the metrics' listing starts at the image of target point 0
    assert np.allclose(m.points[0], m.true_points[0], atol=0.05 / 400.0)
    assert not np.allclose(m.points, m.true_points, atol=1e-3)  # arc-length, not the targets'
    assert np.allclose(sim.desired_depths, 1.0)
    assert isinstance(sim.law, imaging.NormalContourIBVS)
    # a pose where the target leaves the image is target_lost, without rendering
    lost = sim.measure_pose(pose([0.5, 0.0, 1.0, 0.0, 0.0, 0.0]))
    assert not lost.visible and "outside the image" in lost.reason


def test_simulator_noise_comes_from_the_seeded_generator() -> None:
    image = {"blur_sigma": 1.0, "smooth_sigma": 1.0}
    data = fig5_image_scenario(**image)
    data["noise"] = {"pixel_sigma": 0.2}  # 11.5 grey levels at this blur
    sim = Simulator(scenario_from_dict(data))
    assert sim.sensor.noise == pytest.approx(0.2 * imaging.edge_slope(150.0, 1.0))
    a = sim.measure()
    b = Simulator(scenario_from_dict(data)).measure()
    assert np.array_equal(a.points, b.points)
    clean = Simulator(scenario_from_dict(fig5_image_scenario(**image))).measure()
    assert 0.0 < np.max(np.abs(a.points - clean.points)) * 400.0 < 2.0


def test_correspondence_free_servo_from_rendered_images(record_property: Any) -> None:
    result = fsvs.simulate(scenario_from_dict(fig5_image_scenario()))
    record_property("translation_mm", 1e3 * result.final_translation_error_m)
    record_property("rotation_deg", result.final_rotation_error_deg)
    print(result.to_dict())
    assert result.status == "converged"
    assert result.final_translation_error_m < 0.002
    assert result.final_rotation_error_deg < 0.2
    # the shift relates the two extractor starts; at the goal the images agree, so the
    # law ends at the listing offset (the scenario's sample_offset rolls the desired one)
    assert result.shift["final"] == 20


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def write_camera_toml(path: Path, cam: Any) -> Path:
    k, w, h = cam
    path.write_text(
        f"[camera]\nfx = {k.fx}\nfy = {k.fy}\ncx = {k.cx}\ncy = {k.cy}\nwidth = {w}\nheight = {h}\n"
    )
    return path


def test_velocity_command_matches_the_point_law(tmp_path: Path, capsys: Any) -> None:
    """One step from two rendered images vs CorrespondenceFreeIBVS on the projected
    polygons resampled by arc length (the same contours, without the pixels)."""
    cam = camera()
    contour = blob(400)
    current_cMo = start_cMo(FIG5_START)
    desired_png, current_png = tmp_path / "desired.png", tmp_path / "current.png"
    cv2.imwrite(str(desired_png), imaging.render_target(CDMO, contour, cam))
    cv2.imwrite(str(current_png), imaging.render_target(current_cMo, contour, cam))
    cam_file = write_camera_toml(tmp_path / "cam.toml", cam)
    args = ["velocity", "--camera", str(cam_file), "--desired", str(desired_png), str(current_png)]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"velocity", "shift", "offset", "score", "error_rms"}

    def projected(cMo: np.ndarray) -> np.ndarray:
        points, _ = fsvs.project_points(cMo, targets.object_points(contour))
        return fsvs.resample_contour(np.asarray(points), 100)

    law = fsvs.CorrespondenceFreeIBVS(projected(CDMO), 1.0, gain=0.5, subsample=True)
    reference = law.velocity(projected(current_cMo))
    difference = np.linalg.norm(np.array(out["velocity"]) - reference) / np.linalg.norm(reference)
    assert difference < 0.02, f"image vs point velocity: {difference:.2%} of its norm"
    assert out["score"] > 0.99 and out["error_rms"] == pytest.approx(law.error_rms, rel=0.02)

    # the other methods run too, with no correspondence
    for method in ("contour-normal", "straight-line", "pbvs", "moments"):
        assert main(args + ["--method", method, "--depth", "1.0", "--gain", "0.3"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["method"] == method and np.all(np.isfinite(out["velocity"]))
    # the 6-DOF straight-line servo's velocity depends on the pose alone: from the images
    # it agrees with the same law on the target's vertices with the true correspondence
    assert main(args + ["--method", "straight-line"]) == 0
    out = json.loads(capsys.readouterr().out)

    def vertices(cMo: np.ndarray) -> np.ndarray:
        return np.asarray(fsvs.project_points(cMo, targets.object_points(contour))[0])

    true = fsvs.StraightLineServo(vertices(CDMO), 1.0, correspondence="given")
    reference = true.velocity(vertices(current_cMo))
    difference = np.linalg.norm(np.array(out["velocity"]) - reference) / np.linalg.norm(reference)
    assert difference < 0.02, f"straight-line from images vs points: {difference:.2%}"
    # the laws that need the correspondence are refused, naming those that can run
    for method in ("ibvs", "fourier-ibvs", "bogus"):
        assert main(args + ["--method", method]) == 2
        err = capsys.readouterr().err
        assert err.startswith("fsvs: error: --method") and "straight-line, pbvs" in err


def test_velocity_command_bad_inputs(tmp_path: Path, capsys: Any) -> None:
    cam = camera(0.25)
    cam_file = write_camera_toml(tmp_path / "cam.toml", cam)
    good = tmp_path / "good.png"
    cv2.imwrite(str(good), imaging.render_target(CDMO, blob(), cam))
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((120, 160), 200, np.uint8))
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    bad_cam = tmp_path / "bad.toml"
    bad_cam.write_text("[camera]\nfx = 1\n")
    cases = [
        (
            ["--camera", str(cam_file), "--desired", str(good), str(tmp_path / "none.png")],
            "none.png",
        ),
        (["--camera", str(cam_file), "--desired", str(junk), str(good)], "junk.png"),
        (["--camera", str(cam_file), "--desired", str(good), str(blank)], "blank.png"),
        (["--camera", str(bad_cam), "--desired", str(good), str(good)], "bad.toml"),
        (
            ["--camera", str(cam_file), "--desired", str(good), str(good), "--depth", "-1"],
            "--depth",
        ),
    ]
    for extra, name in cases:
        assert main(["velocity", *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith("fsvs: error: ") and name in err and "Traceback" not in err


def track_inputs(tmp_path: Path) -> tuple[Any, Any, Path, Path, Path]:
    """A 160x120 camera, the blob, its camera file, the desired image and a video path."""
    cam = camera(0.25)
    contour = blob()
    cam_file = write_camera_toml(tmp_path / "cam.toml", cam)
    desired = tmp_path / "desired.png"
    cv2.imwrite(str(desired), imaging.render_target(CDMO, contour, cam))
    return cam, contour, cam_file, desired, tmp_path / "run.avi"


def test_track_command_writes_the_csv(tmp_path: Path, capsys: Any) -> None:
    cam, contour, cam_file, desired, video = track_inputs(tmp_path)
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (160, 120), False)
    assert writer.isOpened()
    poses = [
        [0.02 * (1 - k / 4), 0.0, -0.05 * (1 - k / 4), 0.0, 0.0, 10.0 * (1 - k / 4)]
        for k in range(5)
    ]
    for p in poses:
        writer.write(imaging.render_target(start_cMo(p), contour, cam))
    writer.write(np.full((120, 160), 200, np.uint8))  # a frame without the target
    writer.release()
    out = tmp_path / "track.csv"
    code = main(
        [
            "track",
            str(video),
            "--camera",
            str(cam_file),
            "--desired",
            str(desired),
            "--out",
            str(out),
        ]
    )
    assert code == 1  # the blank frame has no contour
    with open(out, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 6 and list(rows[0]) == list(image_cli.TRACK_COLUMNS)
    assert [r["ok"] for r in rows] == ["1"] * 5 + ["0"]
    assert rows[-1]["vx"] == "" and rows[-1]["message"]
    vz = [float(r["vz"]) for r in rows[:5]]
    assert vz[0] > 0.0 and abs(vz[-1]) < 1e-3  # the camera is behind the goal, then at it
    assert float(rows[0]["time_s"]) == 0.0 and float(rows[1]["time_s"]) == pytest.approx(0.1)
    printed = capsys.readouterr().out
    assert "6 frames, 5 with a velocity" in printed
    # frames per second and the p50/p99 latency of each stage and of a whole frame
    summary = printed.strip().splitlines()[-1]
    assert "frames/s" in summary and "latency p50/p99 ms" in summary
    latencies = {}
    for part in summary.split(": ", 1)[1].split(", "):
        name, values = part.split(" ")
        p50, p99 = (float(v) for v in values.split("/"))
        assert 0.0 <= p50 <= p99
        latencies[name] = p50
    assert set(latencies) == {*image_cli.TRACK_STAGES, "frame"}
    assert latencies["frame"] >= latencies["extract"]
    # a video of another size than the camera's
    other = write_camera_toml(tmp_path / "other.toml", camera(0.5))
    desired_other = tmp_path / "desired-320.png"
    cv2.imwrite(str(desired_other), imaging.render_target(CDMO, contour, camera(0.5)))
    args = ["--desired", str(desired_other), "--out", str(out)]
    assert main(["track", str(video), "--camera", str(other), *args]) == 2
    assert "run.avi: the frames are 160x120" in capsys.readouterr().err
    # bad video
    bad = tmp_path / "bad.avi"
    bad.write_bytes(b"nothing")
    assert (
        main(
            [
                "track",
                str(bad),
                "--camera",
                str(cam_file),
                "--desired",
                str(desired),
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "bad.avi" in capsys.readouterr().err


def test_track_command_takes_each_method_and_a_camera_index(tmp_path: Path, capsys: Any) -> None:
    cam, contour, cam_file, desired, video = track_inputs(tmp_path)
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (160, 120), False)
    for k in range(4):
        p = [0.02 * (1 - k / 3), 0.0, -0.05 * (1 - k / 3), 0.0, 0.0, 10.0 * (1 - k / 3)]
        writer.write(imaging.render_target(start_cMo(p), contour, cam))
    writer.release()
    out = tmp_path / "track.csv"
    common = ["--camera", str(cam_file), "--desired", str(desired), "--out", str(out), "--quiet"]
    for method in ("straight-line", "pbvs", "moments", "contour-normal"):
        assert main(["track", str(video), *common, "--method", method]) == 0
        with open(out, newline="") as handle:
            rows = list(csv.DictReader(handle))
        assert [r["ok"] for r in rows] == ["1"] * 4
        vz = [float(r["vz"]) for r in rows]
        assert vz[0] > 0.0 and abs(vz[-1]) < 2e-3, (method, vz)
    # --frames stops early
    assert main(["track", str(video), *common, "--frames", "2"]) == 0
    with open(out, newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 2
    # a camera index that opens nothing, a method that needs the correspondence
    assert main(["track", "97", *common]) == 2
    assert "camera 97: cannot open" in capsys.readouterr().err
    assert main(["track", str(video), *common, "--method", "ibvs"]) == 2
    assert "needs the point correspondence" in capsys.readouterr().err


def test_image_commands_without_opencv_end_with_a_message(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    cam_file = write_camera_toml(tmp_path / "cam.toml", camera(0.25))
    png = tmp_path / "x.png"
    cv2.imwrite(str(png), imaging.render_target(CDMO, blob(), camera(0.25)))
    monkeypatch.setitem(sys.modules, "cv2", None)  # import cv2 raises ImportError
    args = ["--camera", str(cam_file), "--desired", str(png)]
    assert main(["velocity", str(png), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fsvs: error: ") and 'pip install ".[image]"' in err
    assert "Traceback" not in err
    assert main(["track", str(png), *args, "--out", str(tmp_path / "t.csv")]) == 2
    assert 'pip install ".[image]"' in capsys.readouterr().err


def test_render_command_writes_images_a_camera_and_a_video(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "r"
    name = "paper-fig5-correspondence-free"
    assert main(["render", name, "--out", str(out), "--video", "--every", "50", "--quiet"]) == 0
    desired = cv2.imread(str(out / "desired.png"), cv2.IMREAD_GRAYSCALE)
    start = cv2.imread(str(out / "start.png"), cv2.IMREAD_GRAYSCALE)
    cam = imaging.load_camera(out / "camera.toml")
    assert desired.shape == start.shape == (cam.height, cam.width) == (480, 640)
    # the images are the simulator's renders of the scenario's desired and start poses
    sim = Simulator(scenario_from_dict(read_scenario_dict(builtin_scenario_path(name))))
    sensor = imaging.ImageSensor(sim.scenario)
    assert np.array_equal(desired, sensor.render(sim.cdMo, sim.contour, None))
    assert np.array_equal(start, sensor.render(sim.start_cMo, sim.contour, None))
    capture = cv2.VideoCapture(str(out / "run.avi"))
    frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    capture.release()
    assert frames == len(range(0, 616, 50))  # converged after 615 iterations
    # the image commands run on them
    args = ["--desired", str(out / "desired.png"), "--camera", str(out / "camera.toml")]
    assert main(["velocity", str(out / "start.png"), *args, "--method", "straight-line"]) == 0
    assert np.all(np.isfinite(json.loads(capsys.readouterr().out)["velocity"]))
    # a bad scenario name is an exit-2 message
    assert main(["render", "no-such-scenario", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fsvs: error: no-such-scenario") and "Traceback" not in err
