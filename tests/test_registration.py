"""Acceptance properties of the registration of two contours without correspondences.

API under test: ``fsvs.register_contours``, ``fsvs.ContourRegistration``,
``fsvs.contour_pose``, ``fsvs.decompose_homography`` and ``fsvs.target_plane``
(``crates/fsvs-core/src/registration.rs``). Conventions: ``cMo`` is the target pose
in a camera frame (the target lies in its plane z = 0), ``cdMc = dMo @ inv(cMo)``,
``cMd = cMo @ inv(dMo)``; the plane homography desired -> current of the target plane
``n . P_d = d`` (desired camera frame) is ``H ~ cRd + ctd n^T / d``, compared after
normalization to unit Frobenius norm with ``H[2, 2] >= 0``.

Every expected value is computed here with numpy (closed-form Rodrigues rotations,
the pinhole ``x = X/Z``, the plane homography from the two poses, the analytic blob
outline from ``fsvs.config.targets.blob_coefficients``); fsvs provides the target shapes, the
renderer and the contour extraction (``fsvs.imaging``) and the estimate under test.

1. Projected target points, current listed with a cyclic shift (and reversed): the
   homography is the true one to 1e-9, the desired points are mapped onto the current
   ones to 1e-9, ``.shift`` is the roll.
2. Rendered images (640x480, f = 800 px), both contours extracted with
   ``fsvs.imaging.extract_contour`` (independent arc-length samplings, different
   starts, N = 128 or 256): the transfer error of the true outline (720 points of the
   analytic curve projected into the desired view, mapped by the estimated and by the
   true homography) is at most 0.3 px over every view of the sharp renders; blurred and
   noisy renders are measured and held to a looser bound; projected points with
   different sample counts are held to the same 0.3 px.
3. ``contour_pose`` on the sharp renders with the desired camera at 1 m: within 1 mm
   and 0.1 deg of the true ``cdMc``; ``ContourRegistration.pose`` gives the same pose.
4. Flowers and stars (3-6 petals) sampled with their symmetry: ``.ties`` is the number
   of petals and the twin with the smallest implied in-plane rotation is taken.
5. ``decompose_homography`` recovers ``cRd`` and ``ctd`` from a scaled true homography.
6. ``target_plane(cMo)`` is the numpy plane.

Run with ``-s`` to see the measured numbers.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Optional

import fsvs
import numpy as np
import pytest
from conftest import rigid_inverse, rodrigues
from fsvs import imaging
from fsvs.config.targets import TargetError, blob, blob_coefficients, flower, star

cv2 = pytest.importorskip("cv2")

FOCAL_PX = 800.0
WIDTH, HEIGHT = 640, 480
CAMERA = (fsvs.CameraIntrinsics(FOCAL_PX, FOCAL_PX, WIDTH / 2.0, HEIGHT / 2.0), WIDTH, HEIGHT)
#: blob size (metres): a mean radius of 64 px at 1 m
BLOB_SIZE = 0.08
#: points of the analytic outline used to render the target and to measure the transfer
OUTLINE_POINTS = 720
#: margin (pixels) the projected outline keeps from the image border
MARGIN_PX = 4.0
MAX_TILT_DEG = 50.0

#: exact registrations (projected points)
EXACT_H_TOL = 1e-9
EXACT_TRANSFER_TOL = 1e-9
#: largest transfer error (pixels) of the sharp renders and of resampled projections
TRANSFER_TOL_PX = 0.3
#: bounds for the blurred and noisy renders (docs/scripts/registration_study.py, 200
#: views each: max 0.21 px sharp, 0.20 px blurred, 0.71 px noisy; medians 0.036, 0.039
#: and 0.24 px)
BLURRED_TRANSFER_TOL_PX = 0.3
NOISY_TRANSFER_TOL_PX = 1.0
#: contour_pose against the truth, desired camera at 1 m
POSE_TOL_M = 1e-3
POSE_TOL_DEG = 0.1


# --------------------------------------------------------------------------
# numpy ground truth


def target_pose(
    tilt_deg: float, axis_deg: float, inplane_deg: float, translation: Any
) -> np.ndarray:
    """cMo = [R_axis(tilt) @ R_z(inplane), t]: a turn about the target normal, then a
    tilt about the in-plane axis (cos a, sin a, 0); the target centre at ``t``."""
    a = math.radians(axis_deg)
    m = np.eye(4)
    m[:3, :3] = rodrigues([math.cos(a), math.sin(a), 0.0], math.radians(tilt_deg)) @ rodrigues(
        [0.0, 0.0, 1.0], math.radians(inplane_deg)
    )
    m[:3, 3] = translation
    return m


def pinhole(cMo: np.ndarray, planar: np.ndarray) -> np.ndarray:
    """Normalized image (x = X/Z, y = Y/Z) of target-plane points (X, Y, 0)."""
    points = planar @ cMo[:3, :2].T + cMo[:3, 3]
    assert points[:, 2].min() > 0.2, "the target must be in front of the camera"
    return points[:, :2] / points[:, 2:3]


def numpy_plane(cMo: np.ndarray) -> tuple[np.ndarray, float]:
    """The target plane n . P = d in the camera frame, n = +-cRo e_z with d > 0."""
    n = cMo[:3, :3] @ np.array([0.0, 0.0, 1.0])
    d = float(n @ cMo[:3, 3])
    return (n, d) if d > 0.0 else (-n, -d)


def normalize_h(h: np.ndarray) -> np.ndarray:
    """Unit Frobenius norm, H[2, 2] >= 0."""
    h = np.asarray(h, dtype=float) / np.linalg.norm(h)
    return -h if h[2, 2] < 0.0 else h


def plane_homography(cMo: np.ndarray, dMo: np.ndarray) -> np.ndarray:
    """The normalized plane homography desired -> current: cRd + ctd n^T / d."""
    cMd = cMo @ rigid_inverse(dMo)
    n, d = numpy_plane(dMo)
    return normalize_h(cMd[:3, :3] + np.outer(cMd[:3, 3], n) / d)


def apply_h(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    q = np.column_stack([points, np.ones(len(points))]) @ np.asarray(h).T
    return q[:, :2] / q[:, 2:3]


def implied_rotation_deg(h: np.ndarray) -> float:
    """The in-plane rotation of a homography: atan2(H10 - H01, H00 + H11) (H[2, 2] > 0)."""
    h = normalize_h(h)
    return math.degrees(math.atan2(h[1, 0] - h[0, 1], h[0, 0] + h[1, 1]))


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(translation error in metres, rotation error in degrees) between two poses.

    The angle from the chord: |R_a - R_b|_F = 2 sqrt(2) sin(angle / 2) (stable near 0,
    unlike the arccos of the trace)."""
    t = float(np.linalg.norm(estimate[:3, 3] - truth[:3, 3]))
    chord = float(np.linalg.norm(estimate[:3, :3] - truth[:3, :3]))
    return t, math.degrees(2.0 * math.asin(min(1.0, chord / (2.0 * math.sqrt(2.0)))))


def blob_outline(seed: int, count: int, phase: float = 0.0, size: float = BLOB_SIZE) -> np.ndarray:
    """The analytic blob r(t) = size (1 + sum a_h cos ht + b_h sin ht), t = phase + 2 pi k/count."""
    a, b = blob_coefficients(seed)
    t = phase + 2.0 * np.pi * np.arange(count) / count
    h = np.arange(2, 7)
    r = size * (1.0 + np.cos(np.outer(t, h)) @ a + np.sin(np.outer(t, h)) @ b)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def transfer_px(estimate: np.ndarray, truth: np.ndarray, desired_points: np.ndarray) -> np.ndarray:
    """Distance (pixels) between the desired points mapped by two homographies."""
    diff = apply_h(estimate, desired_points) - apply_h(truth, desired_points)
    return np.linalg.norm(diff, axis=1) * FOCAL_PX


def inside_image(cMo: np.ndarray, planar: np.ndarray) -> bool:
    pixels = pinhole(cMo, planar) * FOCAL_PX + np.array([WIDTH / 2.0, HEIGHT / 2.0])
    return bool(
        pixels.min() >= MARGIN_PX
        and pixels[:, 0].max() <= WIDTH - 1 - MARGIN_PX
        and pixels[:, 1].max() <= HEIGHT - 1 - MARGIN_PX
    )


def test_numpy_truth_is_consistent() -> None:
    """The reference itself: the plane homography maps the desired projections onto the
    current ones, equals G_c G_d^-1 (G = [r1 r2 t]), and the outline is fsvs.config.targets.blob."""
    np.testing.assert_allclose(blob_outline(11, 200), blob(200, BLOB_SIZE, 11), atol=1e-15)
    rng = np.random.default_rng(3)
    planar = blob_outline(11, 200)
    for _ in range(20):
        dMo = target_pose(rng.uniform(0, 30), rng.uniform(0, 360), 0.0, [0.01, 0.0, 1.0])
        cMo = target_pose(
            rng.uniform(0, 50), rng.uniform(0, 360), rng.uniform(-180, 180), [0.02, -0.03, 1.2]
        )
        h = plane_homography(cMo, dMo)
        np.testing.assert_allclose(
            apply_h(h, pinhole(dMo, planar)), pinhole(cMo, planar), atol=1e-14
        )
        g_c, g_d = cMo[:3, [0, 1, 3]], dMo[:3, [0, 1, 3]]
        np.testing.assert_allclose(normalize_h(g_c @ np.linalg.inv(g_d)), h, atol=1e-14)


# --------------------------------------------------------------------------
# view generator (shared by the projected and the rendered properties)


@dataclass(frozen=True)
class Pose:
    tilt_deg: float
    axis_deg: float
    inplane_deg: float
    offset: tuple[float, float]
    distance: float

    @property
    def matrix(self) -> np.ndarray:
        return target_pose(
            self.tilt_deg, self.axis_deg, self.inplane_deg, [*self.offset, self.distance]
        )

    def describe(self) -> str:
        return (
            f"tilt {self.tilt_deg:.3f} deg about {self.axis_deg:.3f} deg, in-plane "
            f"{self.inplane_deg:.3f} deg, offset ({self.offset[0]:+.4f}, "
            f"{self.offset[1]:+.4f}) m, distance {self.distance:.4f} m"
        )


#: desired poses: fronto-parallel at 1 m, and two tilted ones (the second also at 1 m)
DESIRED_POSES = (
    Pose(0.0, 0.0, 0.0, (0.0, 0.0), 1.0),
    Pose(20.0, 30.0, 0.0, (0.01, -0.01), 1.0),
    Pose(35.0, 200.0, 60.0, (-0.01, 0.015), 0.95),
)
#: share of the views with the fronto-parallel desired pose
FRONTO_SHARE = 0.5


def random_current_pose(rng: np.random.Generator, max_tilt_deg: float = MAX_TILT_DEG) -> Pose:
    return Pose(
        float(rng.uniform(0.0, max_tilt_deg)),
        float(rng.uniform(0.0, 360.0)),
        float(rng.uniform(-180.0, 180.0)),
        (float(rng.uniform(-0.04, 0.04)), float(rng.uniform(-0.04, 0.04))),
        float(rng.uniform(0.8, 1.3)),
    )


def random_desired(rng: np.random.Generator) -> int:
    if rng.random() < FRONTO_SHARE:
        return 0
    return int(rng.integers(1, len(DESIRED_POSES)))


def random_blob_seed(rng: np.random.Generator) -> int:
    while True:
        seed = int(rng.integers(0, 2**31))
        try:
            blob(64, BLOB_SIZE, seed)
        except TargetError:
            continue  # the radius would not stay positive: not a simple contour
        return seed


# --------------------------------------------------------------------------
# 1. projected points with a shifted listing register exactly


@dataclass(frozen=True)
class ProjectedView:
    seed: int
    n: int
    shift: int
    pose: Pose
    desired_index: int
    desired: np.ndarray
    projected: np.ndarray  # current view of the same target points, unshifted

    @property
    def truth(self) -> np.ndarray:
        return plane_homography(self.pose.matrix, DESIRED_POSES[self.desired_index].matrix)

    def describe(self) -> str:
        return (
            f"blob seed={self.seed} N={self.n} roll={self.shift} current {self.pose.describe()}; "
            f"desired {DESIRED_POSES[self.desired_index].describe()}"
        )


N_PROJECTED = 150


@functools.cache
def projected_views(count: int = N_PROJECTED, seed: int = 2024) -> tuple[ProjectedView, ...]:
    rng = np.random.default_rng(seed)
    views: list[ProjectedView] = []
    while len(views) < count:
        blob_seed = random_blob_seed(rng)
        n = int(rng.integers(16, 400))
        planar = blob(n, BLOB_SIZE, blob_seed)
        pose = random_current_pose(rng)
        k = random_desired(rng)
        desired = pinhole(DESIRED_POSES[k].matrix, planar)
        projected = pinhole(pose.matrix, planar)
        views.append(
            ProjectedView(blob_seed, n, int(rng.integers(0, n)), pose, k, desired, projected)
        )
    return tuple(views)


def _exact_failures(reverse: bool) -> tuple[list[str], float, float]:
    failures = []
    worst_h = worst_transfer = 0.0
    for v in projected_views():
        rolled = np.roll(v.projected, v.shift, axis=0)  # rolled[(m + s) % N] = projected[m]
        current = rolled[::-1] if reverse else rolled
        # the index of the image of desired[0] in the current listing
        first = (v.n - 1 - v.shift) % v.n if reverse else v.shift
        try:
            r = fsvs.register_contours(current, v.desired)
        except ValueError as err:
            failures.append(f"raised {err!r} for {v.describe()}")
            continue
        h_err = float(np.max(np.abs(normalize_h(r.homography) - v.truth)))
        transfer = float(
            np.max(np.linalg.norm(apply_h(r.homography, v.desired) - v.projected, axis=1))
        )
        worst_h, worst_transfer = max(worst_h, h_err), max(worst_transfer, transfer)
        problems = []
        if h_err > EXACT_H_TOL:
            problems.append(f"|H - H_true| = {h_err:.3e}")
        if transfer > EXACT_TRANSFER_TOL:
            problems.append(f"transfer {transfer:.3e}")
        if r.shift != first:
            problems.append(f"shift {r.shift} (expected {first})")
        if r.reversed != reverse:
            problems.append(f"reversed {r.reversed}")
        if r.ties != 1:
            problems.append(f"ties {r.ties}")
        if not r.rms < 1e-9:
            problems.append(f"rms {r.rms:.3e}")
        if problems:
            failures.append(f"{', '.join(problems)} [{r!r}] for {v.describe()}")
    return failures, worst_h, worst_transfer


def _report(failures: list[str], total: int, what: str) -> str:
    lines = "\n  ".join(failures[:20])
    more = f"\n  ... and {len(failures) - 20} more" if len(failures) > 20 else ""
    return f"{len(failures)} of {total} {what}:\n  {lines}{more}"


@pytest.mark.parametrize("reverse", [False, True], ids=["same-orientation", "reversed"])
def test_projected_points_register_exactly(reverse: bool) -> None:
    failures, worst_h, worst_transfer = _exact_failures(reverse)
    print(
        f"\nprojected points ({'reversed' if reverse else 'same orientation'}, "
        f"{N_PROJECTED} views): max |H - H_true| {worst_h:.2e}, max transfer "
        f"{worst_transfer:.2e} (normalized)"
    )
    assert not failures, _report(failures, N_PROJECTED, "projected views not exact")


#: sample counts of the resampled current outline: at least 128, as in the rendered
#: property (a 64-point polyline of a blob tilted by 50 deg is itself up to 0.66 px
#: away from the curve, 96 points up to 0.35 px: the input's chord error, not the
#: registration's)
RESAMPLED_COUNTS = (128, 150, 200, 256, 300)


@functools.cache
def resampled_transfer() -> tuple[tuple[float, str], ...]:
    """Projected outlines with different sample counts and starts (not exact)."""
    rng = np.random.default_rng(77)
    out = []
    for v in projected_views()[:100]:
        m = int(rng.choice(RESAMPLED_COUNTS))
        phase = float(rng.uniform(0.0, 2.0 * np.pi))
        current = pinhole(v.pose.matrix, blob_outline(v.seed, m, phase))
        if rng.random() < 0.5:
            current = current[::-1]
        outline = pinhole(
            DESIRED_POSES[v.desired_index].matrix, blob_outline(v.seed, OUTLINE_POINTS)
        )
        r = fsvs.register_contours(current, v.desired)
        e = float(np.max(transfer_px(r.homography, v.truth, outline)))
        out.append((e, f"M={m} phase={phase:.4f} rad [{r!r}] for {v.describe()}"))
    return tuple(out)


def test_projected_outlines_with_different_sample_counts() -> None:
    results = resampled_transfer()
    errors = np.array([e for e, _ in results])
    print(
        f"\nresampled projections ({len(errors)} views): transfer median "
        f"{np.median(errors):.4f} px, max {errors.max():.4f} px"
    )
    bad = [f"{e:.3f} px: {what}" for e, what in results if not e <= TRANSFER_TOL_PX]
    assert not bad, _report(bad, len(results), f"resampled views above {TRANSFER_TOL_PX} px")


# --------------------------------------------------------------------------
# 2. rendered images


#: render settings: the package defaults (sharp: exact coverage, no blur, no noise), a
#: 1 px Gaussian blur, and the blur with 0.5 px-equivalent grey-level noise
#: (``grey_noise_for_pixel_sigma``: 28.7 grey levels at blur 1 px; without blur 0.5 px
#: would be 75 grey levels, half the contrast)
RENDER_SETTINGS: dict[str, dict[str, float]] = {
    "sharp": {},
    "blurred": {"blur_sigma": 1.0},
    "noisy": {
        "blur_sigma": 1.0,
        "noise": imaging.grey_noise_for_pixel_sigma(
            0.5, imaging.DEFAULT_BACKGROUND - imaging.DEFAULT_FOREGROUND, 1.0
        ),
    },
}
#: extraction options: the defaults, except with noise the known grey levels (as
#: ``ImageSensor`` passes them; Otsu's split of a noisy image where the target covers
#: 2% of the pixels can fall inside the background's noise) and the 2 px
#: pre-smoothing of docs/images.md's noise study
EXTRACT_OPTIONS: dict[str, dict[str, Any]] = {
    "sharp": {},
    "blurred": {},
    "noisy": {
        "levels": (imaging.DEFAULT_FOREGROUND, imaging.DEFAULT_BACKGROUND),
        "smooth_sigma": 2.0,
    },
}
N_RENDERED = {"sharp": 240, "blurred": 80, "noisy": 80}
#: (current N, desired N) of the extracted contours
SAMPLE_COUNTS = ((128, 128), (256, 256), (128, 256), (256, 128))


@dataclass(frozen=True)
class RenderedView:
    seed: int
    pose: Pose
    desired_index: int
    n_current: int
    n_desired: int
    current: np.ndarray
    desired: np.ndarray
    noise_seed: Optional[int]

    @property
    def cMo(self) -> np.ndarray:
        return self.pose.matrix

    @property
    def dMo(self) -> np.ndarray:
        return DESIRED_POSES[self.desired_index].matrix

    @property
    def truth(self) -> np.ndarray:
        return plane_homography(self.cMo, self.dMo)

    @property
    def outline(self) -> np.ndarray:
        """The true desired-view projections of the analytic outline."""
        return pinhole(self.dMo, blob_outline(self.seed, OUTLINE_POINTS))

    def describe(self) -> str:
        noise = f", noise seeds {self.noise_seed}/{self.noise_seed + 1}" if self.noise_seed else ""
        return (
            f"blob seed={self.seed} (size {BLOB_SIZE} m, rendered as {OUTLINE_POINTS} vertices) "
            f"N={self.n_current}/{self.n_desired} (current/desired){noise}; current "
            f"{self.pose.describe()}; desired {DESIRED_POSES[self.desired_index].describe()}"
        )


@functools.cache
def rendered_views(
    setting: str, count: Optional[int] = None, seed: int = 4242
) -> tuple[tuple[RenderedView, ...], int]:
    """The views of one render setting (``N_RENDERED[setting]`` unless ``count``; the
    first views are the same for any count) and the number of redrawn poses.
    ``docs/scripts/registration_study.py`` runs the same views at a larger count."""
    options = RENDER_SETTINGS[setting]
    rng = np.random.default_rng(seed)
    views: list[RenderedView] = []
    redrawn = 0
    while len(views) < (N_RENDERED[setting] if count is None else count):
        blob_seed = random_blob_seed(rng)
        planar = blob_outline(blob_seed, OUTLINE_POINTS)
        k = random_desired(rng)
        n_current, n_desired = SAMPLE_COUNTS[int(rng.integers(0, len(SAMPLE_COUNTS)))]
        noise_seed = 2 * len(views) + 1 if "noise" in options else None
        pose = random_current_pose(rng)
        dMo = DESIRED_POSES[k].matrix
        if not (inside_image(pose.matrix, planar) and inside_image(dMo, planar)):
            redrawn += 1
            continue
        try:
            images = [
                imaging.render_target(m, planar, CAMERA, seed=s, **options)
                for m, s in ((pose.matrix, noise_seed), (dMo, noise_seed and noise_seed + 1))
            ]
            extract = EXTRACT_OPTIONS[setting]
            current = imaging.extract_contour(images[0], CAMERA, n_current, **extract)
            desired = imaging.extract_contour(images[1], CAMERA, n_desired, **extract)
        except imaging.ImageError:
            redrawn += 1
            continue
        views.append(
            RenderedView(blob_seed, pose, k, n_current, n_desired, current, desired, noise_seed)
        )
    return tuple(views), redrawn


@functools.cache
def rendered_results(setting: str) -> tuple[tuple[float, int, Any], ...]:
    """(max transfer error in px, iterations, registration or error) per view."""
    out: list[tuple[float, int, Any]] = []
    for v in rendered_views(setting)[0]:
        try:
            r = fsvs.register_contours(v.current, v.desired)
        except ValueError as err:
            out.append((math.inf, -1, err))
            continue
        e = float(np.max(transfer_px(r.homography, v.truth, v.outline)))
        out.append((e, r.iterations, r))
    return tuple(out)


def rendered_views_and_results(setting: str) -> tuple[tuple[RenderedView, ...], tuple[Any, ...]]:
    return rendered_views(setting)[0], rendered_results(setting)


def _transfer_summary(setting: str) -> tuple[np.ndarray, list[str]]:
    views, redrawn = rendered_views(setting)
    results = rendered_results(setting)
    errors = np.array([e for e, _, _ in results])
    iterations = np.array([i for _, i, _ in results])
    by_desired = ", ".join(
        f"desired {k}: max {errors[[v.desired_index == k for v in views]].max():.4f} px"
        for k in range(len(DESIRED_POSES))
    )
    by_counts = ", ".join(
        f"N {a}/{b}: max {errors[[(v.n_current, v.n_desired) == (a, b) for v in views]].max():.4f}"
        for a, b in SAMPLE_COUNTS
    )
    print(
        f"\nrendered ({setting}, {len(views)} views, {redrawn} poses redrawn): transfer "
        f"median {np.median(errors):.4f} px, 95% {np.percentile(errors, 95):.4f} px, max "
        f"{errors.max():.4f} px ({by_desired}; {by_counts} px current/desired); median "
        f"iterations {np.median(iterations):g}"
    )
    detail = [
        f"{e:.4f} px [{r!r}] for {v.describe()}"
        for v, (e, _, r) in zip(views, results)
        if not e
        <= {
            "sharp": TRANSFER_TOL_PX,
            "blurred": BLURRED_TRANSFER_TOL_PX,
            "noisy": NOISY_TRANSFER_TOL_PX,
        }[setting]
    ]
    return errors, detail


def test_rendered_views_transfer_within_a_third_of_a_pixel(record_property: Any) -> None:
    """Sharp renders (the package defaults), >= 200 views: the true outline mapped by
    the estimate lands within 0.3 px of where the true homography maps it."""
    errors, bad = _transfer_summary("sharp")
    record_property("transfer_median_px", float(np.median(errors)))
    record_property("transfer_max_px", float(errors.max()))
    assert len(errors) >= 200
    assert not bad, _report(bad, len(errors), f"sharp renders above {TRANSFER_TOL_PX} px")


@pytest.mark.parametrize("setting", ["blurred", "noisy"])
def test_blurred_and_noisy_renders_transfer(setting: str, record_property: Any) -> None:
    """Measured, with the looser bounds above (blur 1 px; blur 1 px and 0.5 px noise)."""
    errors, bad = _transfer_summary(setting)
    record_property("transfer_median_px", float(np.median(errors)))
    record_property("transfer_max_px", float(errors.max()))
    assert not bad, _report(bad, len(errors), f"{setting} renders above the bound")


# --------------------------------------------------------------------------
# 3. contour_pose on the sharp renders


def test_contour_pose_is_exact_on_projected_points() -> None:
    """The pose convention: exact projections give cdMc = dMo inv(cMo) to 1e-9."""
    bad = []
    for v in projected_views()[:60]:
        dMo = DESIRED_POSES[v.desired_index].matrix
        n, d = numpy_plane(dMo)
        current = np.roll(v.projected, v.shift, axis=0)
        t, a = pose_error(
            fsvs.contour_pose(current, v.desired, [*n, d]), dMo @ rigid_inverse(v.pose.matrix)
        )
        if not (t < 1e-9 and a < 1e-9):
            bad.append(f"{t:.2e} m, {a:.2e} deg for {v.describe()}")
    assert not bad, _report(bad, 60, "exact poses off")


#: contour sizes at which the pose must be within POSE_TOL_M / POSE_TOL_DEG
POSE_SAMPLE_COUNTS = (256, 512)


@functools.cache
def pose_views(n_points: int) -> tuple[tuple[RenderedView, np.ndarray, np.ndarray], ...]:
    """The sharp views with the desired camera at 1 m, both contours extracted again at
    ``n_points``: (view, current, desired)."""
    out = []
    for v in rendered_views("sharp")[0]:
        if DESIRED_POSES[v.desired_index].distance != 1.0:
            continue
        planar = blob_outline(v.seed, OUTLINE_POINTS)
        current, desired = (
            imaging.extract_contour(imaging.render_target(m, planar, CAMERA), CAMERA, n_points)
            for m in (v.cMo, v.dMo)
        )
        out.append((v, current, desired))
    return tuple(out)


def _pose_errors(
    triples: Any,
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(translation errors in m, rotation errors in deg, mismatches of the reused
    registration) of contour_pose against dMo inv(cMo)."""
    translation, rotation, mismatch = [], [], []
    for v, current, desired in triples:
        n, d = numpy_plane(v.dMo)
        plane = np.array([*n, d])
        estimate = fsvs.contour_pose(current, desired, plane)
        reused = fsvs.ContourRegistration(desired).pose(current, plane)
        if not np.allclose(reused, estimate, rtol=0.0, atol=1e-12):
            mismatch.append(
                f"ContourRegistration.pose differs by {np.max(np.abs(reused - estimate)):.2e} "
                f"for {v.describe()}"
            )
        t, a = pose_error(estimate, v.dMo @ rigid_inverse(v.cMo))
        translation.append(t)
        rotation.append(a)
    return np.array(translation), np.array(rotation), mismatch


@pytest.mark.parametrize("n_points", POSE_SAMPLE_COUNTS)
def test_contour_pose_on_sharp_renders(n_points: int, record_property: Any) -> None:
    """contour_pose within 1 mm and 0.1 deg of dMo inv(cMo), desired camera at 1 m
    (fronto-parallel or tilted by 20 deg), >= 150 sharp 640x480 views (tilt <= 50 deg,
    in-plane +-180 deg), both contours extracted at 256 or 512 points (the image loop
    registers 4 N = 512); ContourRegistration.pose gives the same pose."""
    triples = pose_views(n_points)
    assert len(triples) >= 150
    t, a, mismatch = _pose_errors(triples)
    record_property("translation_max_mm", float(t.max() * 1e3))
    record_property("rotation_max_deg", float(a.max()))
    bad = [
        f"pose error {ti * 1e3:.3f} mm, {ai:.4f} deg for {v.describe()}"
        for (v, _, _), ti, ai in zip(triples, t, a)
        if not (ti <= POSE_TOL_M and ai <= POSE_TOL_DEG)
    ]
    print(
        f"\ncontour_pose ({len(triples)} sharp views, N = {n_points}, desired at 1 m): "
        f"translation median {np.median(t) * 1e3:.4f} mm, max {t.max() * 1e3:.4f} mm; "
        f"rotation median {np.median(a):.5f} deg, max {a.max():.5f} deg"
    )
    assert not mismatch, _report(mismatch, len(triples), "reused registrations off")
    assert not bad, _report(bad, len(triples), "poses off")


def test_contour_pose_from_128_points_is_at_the_floor_of_its_data() -> None:
    """With 128 or 256 points per contour (the transfer tests' views) the pose is as good
    as those points allow, not 1 mm everywhere: median within 0.25 mm / 0.015 deg,
    at most 2 % of the views over 1 mm, none over 2.5 mm or 0.1 deg. Why: the
    Cramér-Rao bound of the 6 pose parameters for 128 points with the extraction's
    0.012 px RMS error (both contours) has a translation standard deviation of 0.2 mm
    median but up to 2 mm for small distant views (``docs/conventions.md``)."""
    views = [
        v for v in rendered_views("sharp")[0] if DESIRED_POSES[v.desired_index].distance == 1.0
    ]
    assert len(views) >= 150
    t, a, mismatch = _pose_errors((v, v.current, v.desired) for v in views)
    print(
        f"\ncontour_pose ({len(views)} sharp views, N = 128/256): translation median "
        f"{np.median(t) * 1e3:.4f} mm, max {t.max() * 1e3:.4f} mm, "
        f"{int(np.sum(t > POSE_TOL_M))} over 1 mm; rotation median {np.median(a):.5f} deg, "
        f"max {a.max():.5f} deg"
    )
    assert not mismatch, _report(mismatch, len(views), "reused registrations off")
    assert np.median(t) <= 0.25e-3 and np.median(a) <= 0.015
    assert np.sum(t > POSE_TOL_M) <= 0.02 * len(views)
    assert t.max() <= 2.5e-3 and a.max() <= POSE_TOL_DEG


def test_reused_registration_matches_one_shot_calls() -> None:
    """One ContourRegistration against one extracted desired contour, currents of
    several lengths and both orientations in a row: every result equals the one-shot
    call's (no state carried over), and is close to the truth."""
    view = next(v for v in rendered_views("sharp")[0] if v.desired_index == 0)
    rng = np.random.default_rng(5)
    outline = view.outline
    n, d = numpy_plane(view.dMo)
    reg = fsvs.ContourRegistration(view.desired)
    assert reg.n_points == len(view.desired)
    for m in (300, 128, 256, 512, 150, 200):
        pose = random_current_pose(rng, 40.0)
        current = pinhole(pose.matrix, blob_outline(view.seed, m, rng.uniform(0.0, 2.0 * np.pi)))
        if m % 3 == 0:
            current = current[::-1]
        a, b = reg.register(current), fsvs.register_contours(current, view.desired)
        assert repr(a) == repr(b)
        np.testing.assert_array_equal(a.homography, b.homography)
        truth = plane_homography(pose.matrix, view.dMo)
        assert np.max(transfer_px(a.homography, truth, outline)) < TRANSFER_TOL_PX
        np.testing.assert_array_equal(
            reg.pose(current, [*n, d]), fsvs.contour_pose(current, view.desired, [*n, d])
        )


# --------------------------------------------------------------------------
# 4. symmetric shapes: ties and the twin with the smallest rotation

#: twins whose implied rotations have |angle| within this of each other are skipped
#: (which twin is "smallest" would be a rounding question)
AMBIGUOUS_DEG = 0.5
SYMMETRIC_PER_SHAPE = 6


@dataclass(frozen=True)
class SymmetricCase:
    shape: str
    petals: int
    n: int
    roll: int
    pose: Pose
    desired_pose: Pose
    current: np.ndarray
    desired: np.ndarray
    #: implied rotation (deg) and normalized homography of the twin nearest 0 deg
    rotation_deg: float
    homography: np.ndarray
    twin_rotations_deg: tuple[float, ...]

    def describe(self) -> str:
        return (
            f"{self.shape} petals={self.petals} N={self.n} roll={self.roll} size 0.1 m; "
            f"current {self.pose.describe()}; desired {self.desired_pose.describe()}; "
            f"twin rotations {', '.join(f'{r:.3f}' for r in self.twin_rotations_deg)} deg"
        )


@functools.cache
def symmetric_cases(max_desired_tilt_deg: float, seed: int) -> tuple[SymmetricCase, ...]:
    """Flowers and stars of 3-6 petals, N a multiple of the petals (the sample set is
    symmetric), projected points, current tilted by <= 20 deg, listed with a roll.

    The twins: the turn by k petals about the target normal maps the sample set onto
    itself, so desired -> current is exactly G_c R_z(2 pi k / p) G_d^-1 for every k
    (G = [r1 r2 t] of cMo, the plane-to-image homography)."""
    rng = np.random.default_rng(seed)
    cases = []
    for shape in ("flower", "star"):
        for petals in (3, 4, 5, 6):
            done = 0
            while done < SYMMETRIC_PER_SHAPE:
                n = petals * int(rng.integers(12, 40))
                planar = flower(n, 0.1, petals, 0.3) if shape == "flower" else star(n, 0.1, petals)
                desired_pose = Pose(
                    float(rng.uniform(0.0, max_desired_tilt_deg)),
                    float(rng.uniform(0.0, 360.0)) if max_desired_tilt_deg > 0.0 else 0.0,
                    0.0,
                    (0.0, 0.0),
                    1.0,
                )
                pose = random_current_pose(rng, 20.0)
                g_c, g_d = pose.matrix[:3, [0, 1, 3]], desired_pose.matrix[:3, [0, 1, 3]]
                twins = []
                for k in range(petals):
                    turn = rodrigues([0.0, 0.0, 1.0], 2.0 * math.pi * k / petals)
                    h = normalize_h(g_c @ turn @ np.linalg.inv(g_d))
                    twins.append((implied_rotation_deg(h), h))
                ranked = sorted(twins, key=lambda item: abs(item[0]))
                if abs(ranked[1][0]) - abs(ranked[0][0]) < AMBIGUOUS_DEG:
                    continue
                roll = int(rng.integers(0, n))
                cases.append(
                    SymmetricCase(
                        shape,
                        petals,
                        n,
                        roll,
                        pose,
                        desired_pose,
                        np.roll(pinhole(pose.matrix, planar), roll, axis=0),
                        pinhole(desired_pose.matrix, planar),
                        ranked[0][0],
                        ranked[0][1],
                        tuple(r for r, _ in twins),
                    )
                )
                done += 1
    return tuple(cases)


def _symmetric_failures(cases: tuple[SymmetricCase, ...]) -> list[str]:
    bad = []
    for c in cases:
        r = fsvs.register_contours(c.current, c.desired)
        problems = []
        if r.ties != c.petals:
            problems.append(f"ties {r.ties} (expected {c.petals})")
        if not abs(r.rotation_deg - c.rotation_deg) < 1e-6:
            problems.append(f"rotation {r.rotation_deg:.6f} deg (expected {c.rotation_deg:.6f})")
        h_err = float(np.max(np.abs(normalize_h(r.homography) - c.homography)))
        if not h_err < EXACT_H_TOL:
            problems.append(f"|H - H_twin| = {h_err:.3e}")
        if problems:
            bad.append(f"{', '.join(problems)} [{r!r}] for {c.describe()}")
    return bad


@pytest.mark.parametrize(
    "max_desired_tilt_deg", [0.0, 10.0], ids=["fronto-parallel-desired", "tilted-desired"]
)
def test_symmetric_shapes_tie_and_take_the_smallest_rotation(max_desired_tilt_deg: float) -> None:
    """Every twin is an exact homography: all of them tie, the smallest rotation wins,
    whether the desired view is fronto-parallel or tilted (by <= 10 deg)."""
    cases = symmetric_cases(max_desired_tilt_deg, 99)
    bad = _symmetric_failures(cases)
    print(
        f"\nsymmetric shapes (desired tilt <= {max_desired_tilt_deg:g} deg): "
        f"{len(cases) - len(bad)} of {len(cases)} right"
    )
    assert not bad, _report(bad, len(cases), "symmetric views wrong")


# --------------------------------------------------------------------------
# 5. decompose_homography round trip


def test_decompose_homography_round_trip() -> None:
    rng = np.random.default_rng(8)
    for _ in range(200):
        dMo = random_current_pose(rng, 40.0).matrix
        cMo = random_current_pose(rng, MAX_TILT_DEG).matrix
        cMd = cMo @ rigid_inverse(dMo)
        n, d = numpy_plane(dMo)
        factor = float(rng.uniform(0.05, 20.0)) * (1.0 if rng.random() < 0.5 else -1.0)
        h = factor * (cMd[:3, :3] + np.outer(cMd[:3, 3], n) / d)
        c_r_d, c_t_d = fsvs.decompose_homography(h, n, d)
        np.testing.assert_allclose(c_r_d, cMd[:3, :3], rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(c_t_d, cMd[:3, 3], rtol=0.0, atol=1e-9)


# --------------------------------------------------------------------------
# 6. target_plane


def test_target_plane_is_the_numpy_plane() -> None:
    rng = np.random.default_rng(6)
    for i in range(200):
        m = np.eye(4)
        m[:3, :3] = rodrigues(rng.normal(size=3), float(rng.uniform(0.0, math.pi)))
        m[:3, 3] = [*rng.uniform(-0.3, 0.3, 2), rng.uniform(0.3, 2.0)]
        if i % 2:  # the target seen from the back: the normal cRo e_z must flip
            m[:3, :3] = m[:3, :3] @ rodrigues([1.0, 0.0, 0.0], math.pi)
        n, d = numpy_plane(m)
        np.testing.assert_allclose(fsvs.target_plane(m), [*n, d], rtol=0.0, atol=1e-12)


# --------------------------------------------------------------------------------------------
# The prior homography (a registration in a loop)
# --------------------------------------------------------------------------------------------


def _rotation_about(centre: np.ndarray, degrees: float) -> np.ndarray:
    a = math.radians(degrees)
    shift = np.array([[1.0, 0.0, centre[0]], [0.0, 1.0, centre[1]], [0.0, 0.0, 1.0]])
    rot = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0, 0, 1]])
    return shift @ rot @ np.linalg.inv(shift)


def _angle_gap(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("setting", ["sharp", "noisy"])
def test_a_wrong_prior_never_keeps_a_wrong_optimum_of_an_asymmetric_shape(setting: str) -> None:
    """Asymmetric blobs from renders: priors rotated 20..340 deg off the registered
    homography (about the contour's centroid) either come back to it or lose to it."""
    views = rendered_views(setting, count=30)[0]
    kept_wrong, tracked = [], 0
    for v in views:
        reg = fsvs.ContourRegistration(v.desired)
        best = reg.register(v.current)
        centre = v.current.mean(axis=0)
        for degrees in range(20, 360, 20):
            prior = _rotation_about(centre, degrees) @ best.homography
            r = reg.register(v.current, prior=prior)
            tracked += r.tracked
            if r.tracked and _angle_gap(r.rotation_deg, best.rotation_deg) > 1.0:
                kept_wrong.append(f"{degrees} deg prior kept at {r.rotation_deg:.1f} deg")
        # the right prior is kept, and gives the same homography
        same = reg.register(v.current, prior=best.homography)
        assert same.tracked
        # (to the Gauss-Newton's stopping tolerance: the outline moves < 0.05 px, a
        # fraction of the noisy renders' 0.5 px noise)
        gap = transfer_px(same.homography, best.homography, v.desired)
        assert np.max(gap) < 0.05, np.max(gap)
    assert not kept_wrong, kept_wrong[:5]
    assert tracked > 0  # small prior errors come back to the truth and are kept


def test_the_prior_keeps_the_twin_of_a_symmetric_shape() -> None:
    """A 5-petal flower: without a prior the smallest rotation; with the prior of the
    twin 72 deg away, that twin (the prior's residual ties)."""
    target = flower(160, 0.08, petals=5, amplitude=0.25)
    pts = np.column_stack([target, np.zeros(len(target))])
    desired = fsvs.project_points(fsvs.pose_to_matrix([0, 0, 1.0, 0, 0, 0]), pts)[0]
    current = fsvs.project_points(fsvs.pose_to_matrix([0.02, 0.01, 1.1, 5, -4, 10]), pts)[0]
    reg = fsvs.ContourRegistration(desired)
    free = reg.register(current)
    assert free.ties == 5 and abs(free.rotation_deg - 10.0) < 1.0
    twin = _rotation_about(current.mean(axis=0), 72.0) @ free.homography
    kept = reg.register(current, prior=twin)
    assert kept.tracked and abs(kept.rotation_deg - 82.0) < 1.0
    assert kept.rms < 1e-9
