"""The image pipeline of the core (rendering, levels, borders, sub-pixel extraction).

Checked against independent computations: exact polygon-square areas by clipping in
numpy, ``cv2.findContours`` for the border pixels, OpenCV's ``projectPoints`` for the
lens distortion, and the numpy/OpenCV implementation that the core replaced
(``tests/imaging_reference.py``).
"""

from __future__ import annotations

import math
import sys
from typing import Any

import fsvs
import imaging_reference as ref
import numpy as np
import pytest
from fsvs import imaging

cv2 = pytest.importorskip("cv2")


def star(
    n: int = 400, cx: float = 160.0, cy: float = 120.0, r: float = 60.0, seed: int = 0
) -> np.ndarray:
    """A smooth random star-shaped polygon (pixels, counter-clockwise in pixel axes)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    radius = np.full(n, float(r))
    for k in range(2, 6):
        a, phase = rng.uniform(0.02, 0.12) * r, rng.uniform(0, 2 * np.pi)
        radius += a * np.cos(k * t + phase)
    return np.column_stack([cx + radius * np.cos(t), cy + radius * np.sin(t)])


def clipped_area(poly: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> float:
    """Area of a polygon's intersection with a box (Sutherland–Hodgman, for convex polygons)."""
    pts = [tuple(p) for p in poly]
    for axis, bound, above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):

        def inside(p: tuple[float, float], axis: int = axis, bound: float = bound,
                   above: bool = above) -> bool:  # fmt: skip
            return p[axis] >= bound if above else p[axis] <= bound

        out = []
        for i, a in enumerate(pts):
            b = pts[(i + 1) % len(pts)]
            if inside(a):
                out.append(a)
            if inside(a) != inside(b):
                t = (bound - a[axis]) / (b[axis] - a[axis])
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        pts = out
        if not pts:
            return 0.0
    p = np.array(pts)
    return 0.5 * abs(
        float(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))
    )


def distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Unsigned distance of each point to a closed polyline (numpy, exact)."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.sum(ap * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    closest = a[None, :, :] + t[:, :, None] * ab[None, :, :]
    return np.min(np.linalg.norm(points[:, None, :] - closest, axis=2), axis=1)


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_coverage_is_the_exact_area_of_each_pixel(seed: int) -> None:
    """Grey level = background + (fg - bg) * (exact area of pixel ∩ polygon), rounded."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(3, 9))
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    centre = rng.uniform([4, 4], [36, 26])
    # convex, partly outside the 40x30 image for some seeds
    poly = centre + rng.uniform(6, 14) * np.column_stack([np.cos(angles), np.sin(angles)])
    image = fsvs.render_polygons(poly, 40, 30, foreground=0.0, background=250.0)
    want = np.empty((30, 40))
    for y in range(30):
        for x in range(40):
            want[y, x] = 250.0 - 250.0 * clipped_area(poly, x - 0.5, y - 0.5, x + 0.5, y + 0.5)
    assert image.shape == (30, 40) and image.dtype == np.uint8
    assert np.max(np.abs(image.astype(float) - np.rint(want))) <= 1.0
    assert np.mean(image.astype(float) != np.rint(want)) < 0.01  # only float ties differ


def test_render_area_is_the_polygon_area_for_any_orientation() -> None:
    poly = star(seed=5)
    for p in (poly, poly[::-1]):
        image = fsvs.render_polygons(p, 320, 240, foreground=255.0, background=0.0)
        # sum of coverages = area (each pixel rounds by at most 1/2 grey level)
        area = abs(float(fsvs.contour_area(p)))
        assert abs(image.sum() / 255.0 - area) < 0.002 * area


def test_union_of_overlapping_polygons_is_the_per_pixel_maximum() -> None:
    a, b = star(cx=120, seed=1), star(cx=190, seed=2)
    both = fsvs.render_polygons([a, b], 320, 240, foreground=255.0, background=0.0)
    ia = fsvs.render_polygons(a, 320, 240, foreground=255.0, background=0.0)
    ib = fsvs.render_polygons(b, 320, 240, foreground=255.0, background=0.0)
    assert np.array_equal(both, np.maximum(ia, ib))


def test_blur_and_noise_follow_the_formula() -> None:
    """Blur = OpenCV's GaussianBlur (replicated borders) of the grey image; noise added."""
    poly = star(seed=3)
    grey = fsvs.render_polygons(poly, 320, 240, foreground=255.0, background=0.0)  # coverage*255
    # the unrounded coverage of the core is needed for an exact comparison: use an image
    # where every pixel is inside or outside except the edge pixels, and compare blurs
    sharp = fsvs.render_polygons(poly, 320, 240)
    blurred = fsvs.render_polygons(poly, 320, 240, blur_sigma=1.5)
    reference = cv2.GaussianBlur(
        sharp.astype(np.float32), (0, 0), 1.5, borderType=cv2.BORDER_REPLICATE
    )
    # the core blurs the unrounded image: within one grey level plus the rounding of sharp
    assert np.max(np.abs(blurred.astype(float) - reference)) <= 1.5
    draws = np.random.default_rng(7).standard_normal((240, 320), dtype=np.float32)
    noisy = fsvs.render_polygons(poly, 320, 240, noise=4.0, draws=draws)
    again = imaging.render_polygons(poly, 320, 240, noise=4.0, seed=7)
    assert np.array_equal(noisy, again)
    diff = noisy.astype(float) - sharp.astype(float)
    # away from the edge pixels (those of coverage exactly 0 or 1)
    kernel = np.ones((3, 3), np.uint8)
    full = cv2.erode((grey == 255).astype(np.uint8), kernel)
    empty = cv2.erode((grey == 0).astype(np.uint8), kernel)
    inside = (full | empty).astype(bool)
    np.testing.assert_allclose(
        diff[inside], np.clip(np.rint(sharp[inside] + 4.0 * draws[inside]), 0, 255) - sharp[inside]
    )


def test_render_agrees_with_the_old_supersampled_renderer() -> None:
    poly = star(seed=4)
    new = imaging.render_polygons(poly, 320, 240).astype(float)
    old = ref.render_polygons_reference([poly], 320, 240, supersample=8).astype(float)
    edge = new != 200.0
    assert np.max(np.abs(new - old)) <= 12.0  # the fine grid's quantization at an edge
    assert abs(np.mean(new[edge] - old[edge])) < 1.0  # no bias
    assert np.mean(np.abs(new - old)) < 0.2


def test_large_targets_cost_no_more_pixels_than_they_cover() -> None:
    """A polygon far outside the image still renders (clipped), the background elsewhere."""
    huge = np.array([[-5e5, -5e5], [5e5, -4e5], [0.0, 5e5]])
    image = fsvs.render_polygons(huge, 64, 48)
    assert np.all(image == 50)
    outside = np.array([[-50.0, -50.0], [-10.0, -50.0], [-30.0, -20.0]])
    assert np.all(fsvs.render_polygons(outside, 64, 48) == 200)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"polygons": np.zeros((2, 2))}, "polygons"),
        ({"polygons": np.array([[0.0, 0.0], [np.nan, 1.0], [2.0, 3.0]])}, "not finite"),
        ({"polygons": np.array([[0.0, 0.0], [2e6, 1.0], [2.0, 3.0]])}, "pixels away"),
        ({"polygons": "abc"}, "polygons"),
        ({"width": 0}, "size"),
        ({"width": -3}, "size"),
        ({"width": 1 << 15, "height": 1 << 14}, "at most"),
        ({"blur_sigma": -1.0}, "blur_sigma"),
        ({"blur_sigma": float("nan")}, "blur_sigma"),
        ({"foreground": float("inf")}, "foreground"),
        ({"noise": 1.0}, "draws"),
        ({"noise": 1.0, "draws": np.zeros((3, 3), dtype=np.float32)}, "draws"),
        ({"noise": -1.0}, "noise"),
    ],
)
def test_render_bad_arguments_are_render_errors(kwargs: dict[str, Any], match: str) -> None:
    args: dict[str, Any] = {"polygons": star(), "width": 320, "height": 240}
    args.update(kwargs)
    with pytest.raises(fsvs.RenderError, match=match):
        fsvs.render_polygons(args.pop("polygons"), args.pop("width"), args.pop("height"), **args)
    assert issubclass(fsvs.RenderError, fsvs.ImageError)
    assert issubclass(fsvs.ImageError, ValueError)


def test_distorted_pixels_match_opencv_project_points() -> None:
    cam = fsvs.CameraIntrinsics(600.0, 610.0, 320.0, 240.0)
    coefficients = np.array([-0.28, 0.09, 0.0012, -0.0008, -0.01])
    square = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])
    pixels = fsvs.distorted_pixels(square, cam, coefficients, max_step=1.0)
    steps = np.linalg.norm(np.diff(np.vstack([pixels, pixels[:1]]), axis=0), axis=1)
    assert np.max(steps) <= 1.0 + 1e-9 and len(pixels) > 1000
    # every output vertex is OpenCV's projection of a point on the square's edges
    normalized = imaging.pixels_to_normalized(
        pixels, imaging.CameraFile(intrinsics=cam, width=640, height=480, distortion=coefficients)
    )
    assert np.max(distance_to_polygon(normalized, square)) * 600 < 1e-3
    matrix = np.array([[600.0, 0, 320.0], [0, 610.0, 240.0], [0, 0, 1]])
    obj = np.column_stack([square, np.ones(4)])
    projected, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), matrix, coefficients)
    corners = [0]
    for i in range(1, len(pixels)):
        if np.min(np.linalg.norm(projected.reshape(-1, 2) - pixels[i], axis=1)) < 1e-9:
            corners.append(i)
    assert len(corners) == 4
    np.testing.assert_allclose(pixels[corners], projected.reshape(-1, 2), atol=1e-9)
    with pytest.raises(fsvs.RenderError, match="coefficients"):
        fsvs.distorted_pixels(square, cam, [0.1, 0.2, 0.3])
    with pytest.raises(fsvs.RenderError, match="max_step"):
        fsvs.distorted_pixels(square, cam, coefficients, max_step=0.0)


# --------------------------------------------------------------------------------------------
# Extraction against the numpy implementation it replaced
# --------------------------------------------------------------------------------------------


def rendered(seed: int, blur: float = 0.0, noise: float = 0.0, size=(320, 240), r=60.0):
    w, h = size
    poly = star(cx=w / 2 + 0.37, cy=h / 2 - 0.21, r=r, seed=seed)
    image = imaging.render_polygons(poly, w, h, blur_sigma=blur, noise=noise, seed=seed)
    return poly, image


@pytest.mark.parametrize("seed", range(6))
def test_border_pixels_are_those_of_cv2_find_contours(seed: int) -> None:
    _, image = rendered(seed, blur=1.0, noise=6.0)
    new = imaging.contour_pixels(image, refine=False)
    old = ref.contour_pixels_reference(image, refine=False)
    assert np.array_equal(new.boundary, old.boundary)
    assert np.array_equal(new.points, old.points)
    assert (new.threshold, new.dark, new.bright) == (old.threshold, old.dark, old.bright)
    assert new.area == pytest.approx(old.area)


@pytest.mark.parametrize("seed", range(5))
def test_border_of_random_masks_matches_cv2(seed: int) -> None:
    """8-connected outer borders of noisy masks: same pixels, same order as OpenCV."""
    rng = np.random.default_rng(100 + seed)
    mask = cv2.GaussianBlur(rng.uniform(0, 1, (60, 80)).astype(np.float32), (0, 0), 2.0) > 0.5
    mask[:2, :] = mask[-2:, :] = False
    mask[:, :2] = mask[:, -2:] = False
    image = np.where(mask, 30, 220).astype(np.uint8)
    try:
        new = imaging.contour_pixels(image, refine=False, min_area=1.0, ambiguity=1.01)
    except imaging.NoContourError:
        pytest.skip("no region in this mask")
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    largest = max(contours, key=lambda c: cv2.contourArea(c) + len(c) / 2)
    pts = largest.reshape(-1, 2)
    if fsvs.contour_area(pts.astype(float)) < 0:
        pts = np.vstack([pts[:1], pts[1:][::-1]])
    assert np.array_equal(new.boundary, pts)


@pytest.mark.parametrize(
    ("blur", "noise"), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 4.0), (2.0, 8.0)]
)
def test_crossings_match_the_numpy_reference(blur: float, noise: float) -> None:
    """Mid-level crossings: the same vertices as the numpy implementation."""
    for seed in range(3):
        _, image = rendered(seed, blur=blur, noise=noise)
        new = imaging.contour_pixels(image, method="crossing")
        old = ref.contour_pixels_reference(image, method="crossing")
        assert new.points.shape == old.points.shape
        assert np.max(np.abs(new.points - old.points)) < 2e-3
        assert new.refined == pytest.approx(old.refined)


@pytest.mark.parametrize(("blur", "noise"), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 4.0)])
def test_integral_placement_is_as_accurate_as_the_numpy_reference(
    blur: float, noise: float
) -> None:
    """The integral steps integrate the bilinear profile exactly (the reference: a
    trapezoid every 1/8 px): the vertices stay within 0.01 px of the reference's and
    are at least as close to the true polygon (RMS, within 0.001 px)."""
    for seed in range(4):
        truth, image = rendered(seed, blur=blur, noise=noise)
        new = imaging.contour_pixels(image)
        old = ref.contour_pixels_reference(image)
        assert new.points.shape == old.points.shape
        assert np.max(np.abs(new.points - old.points)) < 0.01
        rms_new = math.sqrt(np.mean(distance_to_polygon(new.points, truth) ** 2))
        rms_old = math.sqrt(np.mean(distance_to_polygon(old.points, truth) ** 2))
        assert rms_new <= rms_old + 1e-3, (rms_new, rms_old)


@pytest.mark.parametrize("seed", range(8))
def test_sharp_renders_are_extracted_within_three_hundredths_of_a_pixel(seed: int) -> None:
    poly, image = rendered(seed, size=(640, 480), r=150.0)
    found = imaging.contour_pixels(image)
    d = distance_to_polygon(found.points, poly)
    assert math.sqrt(np.mean(d**2)) <= 0.03
    assert np.max(d) < 0.1


def test_uint16_float32_and_strided_images_give_the_same_contour() -> None:
    _, image = rendered(2, blur=1.0)
    base = imaging.contour_pixels(image)
    as_u16 = imaging.contour_pixels(image.astype(np.uint16) * 257)
    np.testing.assert_allclose(as_u16.points, base.points, atol=1e-6)
    assert as_u16.dark == pytest.approx(base.dark * 257)
    # float images: the class medians are interpolated in 4096 bins over the grey range
    as_f32 = imaging.contour_pixels(image.astype(np.float32))
    bin_width = (float(image.max()) - float(image.min())) / 4096
    assert abs(as_f32.dark - base.dark) <= bin_width
    assert abs(as_f32.bright - base.bright) <= bin_width
    np.testing.assert_allclose(as_f32.points, base.points, atol=1e-3)
    big = np.zeros((240, 640), dtype=np.uint8)
    big[:, ::2] = image
    strided = big[:, ::2]
    assert not strided.flags.c_contiguous
    np.testing.assert_array_equal(imaging.contour_pixels(strided).points, base.points)
    fortran = np.asfortranarray(image)
    np.testing.assert_array_equal(imaging.contour_pixels(fortran).points, base.points)
    # the core function reads the array in place and gives the same tuple
    points, boundary, *_ = fsvs.contour_outline(image)
    np.testing.assert_array_equal(points, base.points)
    np.testing.assert_array_equal(boundary, base.boundary)


# --------------------------------------------------------------------------------------------
# Bad images: the ImageError subclasses, never a panic
# --------------------------------------------------------------------------------------------


def two_blobs() -> np.ndarray:
    return imaging.render_polygons(
        [star(cx=80, r=40, seed=1), star(cx=240, r=40, seed=1)], 320, 240
    )


@pytest.mark.parametrize(
    ("image", "error"),
    [
        (np.zeros((0, 0), dtype=np.uint8), fsvs.ImageError),
        (np.zeros((2, 50), dtype=np.uint8), fsvs.ImageError),
        (np.full((40, 40), 128, dtype=np.uint8), fsvs.NoContourError),
        (np.full((40, 40), 128, dtype=np.uint16), fsvs.NoContourError),
        (np.full((40, 40), 0.5, dtype=np.float32), fsvs.NoContourError),
        (np.zeros((40, 40, 2), dtype=np.uint8), fsvs.ImageError),
        (np.zeros(40, dtype=np.uint8), fsvs.ImageError),
        (np.zeros((40, 40), dtype=np.complex64), fsvs.ImageError),
        (np.full((40, 40), np.nan, dtype=np.float32), fsvs.ImageError),
        (np.array([["a"] * 5] * 5), fsvs.ImageError),
    ],
)
def test_bad_images_raise_image_errors(image: np.ndarray, error: type) -> None:
    with pytest.raises(error):
        imaging.contour_pixels(image)


def test_several_blobs_border_contact_and_direct_core_calls() -> None:
    with pytest.raises(fsvs.AmbiguousContourError, match="nearly the same area"):
        imaging.contour_pixels(two_blobs())
    cut = imaging.render_polygons(star(cx=20.0, r=60.0), 320, 240)
    with pytest.raises(fsvs.BorderContactError, match="border"):
        imaging.contour_pixels(cut)
    # the compiled function itself refuses other dtypes and shapes with ImageError
    for bad in (np.zeros((40, 40), dtype=np.int64), np.zeros((4, 4, 4)), [[1, 2], [3, 4]], "x"):
        with pytest.raises(fsvs.ImageError, match="image"):
            fsvs.contour_outline(bad)
    with pytest.raises(fsvs.ImageError, match="polarity"):
        fsvs.contour_outline(two_blobs(), polarity="grey")
    with pytest.raises(fsvs.ImageError, match="smooth_sigma"):
        fsvs.contour_outline(two_blobs(), smooth_sigma=-1.0)
    with pytest.raises(fsvs.ImageError, match="spacing"):
        fsvs.contour_outline(two_blobs(), spacing=0.0)


# --------------------------------------------------------------------------------------------
# Lens distortion end to end
# --------------------------------------------------------------------------------------------


def test_distorted_render_is_undistorted_by_extract_contour() -> None:
    """A camera file with distortion renders curved edges; extract_contour undoes them."""
    cam = fsvs.CameraIntrinsics(800.0, 800.0, 320.0, 240.0)
    coefficients = np.array([-0.25, 0.12, 0.001, -0.0005, 0.0])
    with_distortion = imaging.CameraFile(
        intrinsics=cam, width=640, height=480, distortion=coefficients
    )
    pinhole = imaging.CameraFile(intrinsics=cam, width=640, height=480, distortion=None)
    square = 0.08 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    cMo = fsvs.pose_to_matrix(np.array([0.03, -0.02, 0.45, 8.0, -5.0, 20.0]))
    truth, _ = fsvs.project_points(cMo, np.column_stack([square, np.zeros(4)]))
    image = imaging.render_target(cMo, square, with_distortion)
    found = imaging.extract_contour(image, with_distortion, n_points=400)
    error_px = distance_to_polygon(found, truth) * 800.0
    assert math.sqrt(np.mean(error_px**2)) < 0.05
    # without undistortion the contour is off by pixels: the distortion was rendered
    naive = imaging.extract_contour(image, pinhole, n_points=400)
    assert np.max(distance_to_polygon(naive, truth) * 800.0) > 2.0


def test_simulated_images_need_no_opencv(monkeypatch: Any) -> None:
    """features = "image" renders, extracts and normalizes in the core: it runs with
    OpenCV unimportable, while reading an image file says what to install."""
    from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
    from fsvs.sim import simulate

    monkeypatch.setitem(sys.modules, "cv2", None)  # import cv2 -> ImportError
    data = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    data["features"] = "image"
    data["max_iterations"] = 5
    result = simulate(scenario_from_dict(data))
    assert result.status == "max_iterations" and result.iterations == 5
    assert np.all(np.isfinite(result.velocities))
    with pytest.raises(ImportError, match="opencv"):
        imaging.read_image("missing.png")
