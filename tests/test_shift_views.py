"""Acceptance properties of the cyclic-shift search on perspective views and symmetric shapes.

Reference: docs/conventions.md, "Shift search (correspondence)". Convention:
``fsvs.estimate_shift(current, desired).shift = s`` means desired[m] <->
current[(m + s) % N], i.e. ``np.roll(current, -s, axis=0)`` is aligned with
``desired``; ``.rotation_deg`` is the implied in-plane rotation. Every test here
uses the default arguments (method "affine", default tie tolerance) unless it
names a method.

Ground truth is built with numpy only (closed-form Rodrigues rotations, a pinhole
x = X/Z, y = Y/Z, seeded Gaussian pixel noise); fsvs is used for the target
contours (``fsvs.config.targets``) and for the estimate under test. The current contour is
the projected target listed with a cyclic shift, ``np.roll(projected, s, axis=0)``,
so the true shift is ``s`` exactly, whatever the perspective.

Views of random blobs (``fsvs.config.targets.blob``, size 0.1 m, N = 64..512): the camera is
0.8-1.3 m from the target with an out-of-plane tilt of 0-50 deg about a random
in-plane axis, an in-plane rotation uniform in -180..180 deg and a few cm of
translation. The desired view is fronto-parallel at 1 m for 75% of the views; the
other 25% have a desired view tilted by 0-30 deg at 0.9-1.1 m, and for them the 50 deg
budget is the angle between the two cameras' optical axes seen from the target
(for a fronto-parallel desired view that angle is the tilt itself). Pixel noise:
f = 800 px, 0.5 px, i.e. sigma = 0.5/800 in normalized coordinates.

Symmetric shapes (flowers, stars, rectangles, ellipses) sampled with their symmetry
have exact twins: the search must return the twin with the implied rotation closest
to 0. For rectangles and ellipses the "similarity" method is the documented choice:
under the affine model they have non-rigid twins (an ellipse is an affine image of a
circle, so every shift fits; a rectangle under a quarter-turn shift is still an
affine image of itself), so only a similarity search can single out the rigid twin.
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass

import fsvs
import numpy as np
import pytest
from conftest import blob, circular_distance, rodrigues, so3_exp_series
from fsvs.config import builtin_scenario_path, read_scenario_dict, scenario_from_dict
from fsvs.config.targets import TargetError

#: pixel noise: 0.5 px at f = 800 px, in normalized image coordinates
FOCAL_PX = 800.0
PIXEL_SIGMA = 0.5 / FOCAL_PX
METHODS = ("affine", "similarity", "phase")

# --------------------------------------------------------------------------
# numpy ground truth: rotations, poses, pinhole


def object_rotation(tilt: float, tilt_axis: float, inplane: float) -> np.ndarray:
    """cRo = R_axis(tilt) @ R_z(inplane): a turn about the plane normal, then a tilt
    about the in-plane axis (cos a, sin a, 0). Radians."""
    axis = np.array([math.cos(tilt_axis), math.sin(tilt_axis), 0.0])
    return rodrigues(axis, tilt) @ rodrigues(np.array([0.0, 0.0, 1.0]), inplane)


def pinhole(planar: np.ndarray, rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Normalized image (x = X/Z, y = Y/Z) of target-plane points (X, Y, 0) at cMo = [R, t]."""
    points = planar @ rotation[:, :2].T + translation
    assert points[:, 2].min() > 0.3, "the target must be in front of the camera"
    return points[:, :2] / points[:, 2:3]


def viewing_angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle (rad) between two cameras' optical axes expressed in the target frame."""
    return math.acos(float(np.clip(r_a[2] @ r_b[2], -1.0, 1.0)))


def test_numpy_rotations_match_the_series_reference():
    rng = np.random.default_rng(0)
    for _ in range(20):
        axis, angle = rng.normal(size=3), rng.uniform(-math.pi, math.pi)
        np.testing.assert_allclose(
            rodrigues(axis, angle),
            so3_exp_series(axis / np.linalg.norm(axis) * angle),
            atol=1e-12,
        )
    r = object_rotation(0.7, 0.3, 1.1)
    # the tilt is the angle between the optical axis and the plane normal
    assert viewing_angle(r, np.eye(3)) == pytest.approx(0.7, abs=1e-12)


# --------------------------------------------------------------------------
# perspective views of random blobs


@dataclass(frozen=True)
class View:
    blob_seed: int
    n: int
    shift: int
    tilt_deg: float
    axis_deg: float
    inplane_deg: float
    distance: float
    offset: tuple
    desired_tilt_deg: float
    desired_axis_deg: float
    desired_distance: float
    current: np.ndarray
    desired: np.ndarray
    noise: np.ndarray

    def describe(self) -> str:
        return (
            f"blob seed={self.blob_seed} N={self.n} true s={self.shift} "
            f"tilt={self.tilt_deg:.3f} deg about axis {self.axis_deg:.3f} deg, "
            f"in-plane {self.inplane_deg:.3f} deg, distance {self.distance:.4f} m, "
            f"offset ({self.offset[0]:+.4f}, {self.offset[1]:+.4f}) m; desired tilt "
            f"{self.desired_tilt_deg:.3f} deg about {self.desired_axis_deg:.3f} deg at "
            f"{self.desired_distance:.4f} m"
        )


N_VIEWS = 2000
MAX_TILT = math.radians(50.0)
TILTED_DESIRED_SHARE = 0.25


@functools.cache
def perspective_views(count: int = N_VIEWS, seed: int = 12345) -> tuple:
    rng = np.random.default_rng(seed)
    views = []
    while len(views) < count:
        blob_seed = int(rng.integers(0, 2**31))
        n = int(rng.integers(64, 513))
        try:
            planar = fsvs.config.targets.blob(n, 0.1, blob_seed)
        except TargetError:
            continue  # the radius would not stay positive: not a simple contour
        if rng.random() < TILTED_DESIRED_SHARE:
            d_tilt, d_axis = rng.uniform(0.0, math.radians(30.0)), rng.uniform(0.0, 2 * math.pi)
            d_dist = rng.uniform(0.9, 1.1)
        else:
            d_tilt, d_axis, d_dist = 0.0, 0.0, 1.0
        r_desired = object_rotation(d_tilt, d_axis, 0.0)
        inplane = rng.uniform(-math.pi, math.pi)
        while True:  # the tilt budget is relative to the desired view
            tilt, axis = rng.uniform(0.0, MAX_TILT), rng.uniform(0.0, 2 * math.pi)
            r_current = object_rotation(tilt, axis, inplane)
            if viewing_angle(r_current, r_desired) <= MAX_TILT:
                break
        dist = rng.uniform(0.8, 1.3)
        off = rng.uniform(-0.05, 0.05, 2)
        s = int(rng.integers(0, n))
        desired = pinhole(planar, r_desired, np.array([0.0, 0.0, d_dist]))
        projected = pinhole(planar, r_current, np.array([off[0], off[1], dist]))
        current = np.roll(projected, s, axis=0)
        views.append(
            View(
                blob_seed,
                n,
                s,
                math.degrees(tilt),
                math.degrees(axis),
                math.degrees(inplane),
                dist,
                (float(off[0]), float(off[1])),
                math.degrees(d_tilt),
                math.degrees(d_axis),
                d_dist,
                current,
                desired,
                rng.normal(0.0, PIXEL_SIGMA, current.shape),
            )
        )
    return tuple(views)


def test_view_generator_lists_the_true_shift():
    """Without tilt the current view is an exact similarity of the fronto-parallel
    desired view (scale 1/distance, rotation = the in-plane angle), rolled by s."""
    planar = fsvs.config.targets.blob(96, 0.1, 7)
    desired = pinhole(planar, np.eye(3), np.array([0.0, 0.0, 1.0]))
    inplane, dist, off, s = math.radians(130.0), 1.2, np.array([0.03, -0.02]), 41
    current = np.roll(
        pinhole(planar, object_rotation(0.0, 0.0, inplane), np.r_[off, dist]), s, axis=0
    )
    c, si = math.cos(inplane), math.sin(inplane)
    expected = desired @ np.array([[c, -si], [si, c]]).T / dist + off / dist
    np.testing.assert_allclose(np.roll(current, -s, axis=0), expected, atol=1e-15)


def _shift_failures(noisy: bool) -> tuple:
    views = perspective_views()
    failures = []
    for v in views:
        current = v.current + v.noise if noisy else v.current
        e = fsvs.estimate_shift(current, v.desired)
        err = circular_distance(e.shift, v.shift, v.n)
        if err > 1:
            true_score = fsvs.shift_scores(current, v.desired)[v.shift]
            kind = "wrong twin" if err > 3 else "near miss"
            failures.append(
                f"{kind}: got s={e.shift} (off by {err}, offset {e.offset:.3f}, "
                f"score {e.score:.6f}, rotation {e.rotation_deg:.2f} deg; score at the "
                f"true shift {true_score:.6f}) for {v.describe()}"
            )
    return len(views), failures


def _report(total: int, failures: list, what: str) -> str:
    lines = "\n  ".join(failures[:25])
    more = f"\n  ... and {len(failures) - 25} more" if len(failures) > 25 else ""
    return f"{len(failures)} of {total} {what} views off by more than 1 sample:\n  {lines}{more}"


def test_perspective_views_within_one_sample_without_noise():
    total, failures = _shift_failures(noisy=False)
    print(f"noiseless perspective views: {len(failures)} of {total} off by more than 1 sample")
    assert not failures, _report(total, failures, "noiseless")


def test_perspective_views_within_one_sample_with_half_pixel_noise():
    total, failures = _shift_failures(noisy=True)
    print(f"0.5 px perspective views: {len(failures)} of {total} off by more than 1 sample")
    assert len(failures) <= 0.01 * total, _report(total, failures, "0.5 px noisy")


# --------------------------------------------------------------------------
# symmetric shapes: the twin with the smallest rotation

#: Tolerance on the implied rotation of a tilted or noisy view (degrees). The view is
#: not an affine image of the desired contour: the 2x2 map's polar rotation is biased
#: by the perspective and the noise (measured, 1000 cases per shape and variant: at
#: most 0.71 deg for flowers and stars tilted by <= 20 deg, 0.13 deg with 0.5 px noise
#: alone; 0.14 deg for the similarity search of rectangles and ellipses with 0.5 px
#: noise, 1500 cases each). The twins are 360/p >= 60 deg apart (180 deg for the
#: 2-fold shapes), so a 2 deg band cannot admit a wrong twin, and the cases within
#: 2 deg of the midpoint between two twins (where the nearer twin is ambiguous) are
#: skipped.
VIEW_ROTATION_TOL_DEG = 2.0
#: exact similarity views: the integer shift is exact and the rotation rounding-level
EXACT_ROTATION_TOL_DEG = 1e-6
MIDPOINT_SKIP_DEG = 2.0

VARIANTS = ("similarity view", "tilt <= 20 deg", "0.5 px noise", "tilt and noise")


def _symmetric_cases(make, folds, variant: str, count: int, seed: int, tilt_ok: bool = True):
    """(petals, N, true rotation deg, s, current, desired) with N a multiple of the
    symmetry order and the desired view fronto-parallel at 1 m."""
    rng = np.random.default_rng(seed)
    done = 0
    while done < count:
        p = int(rng.choice(folds))
        n = p * int(rng.integers(-(-64 // p), 400 // p + 1))
        planar = make(n, p)
        deg = rng.uniform(-180.0, 180.0)
        tilt = rng.uniform(0.0, math.radians(20.0)) if "tilt" in variant and tilt_ok else 0.0
        axis = rng.uniform(0.0, 2 * math.pi)
        off = rng.uniform(-0.05, 0.05, 2)
        dist = rng.uniform(0.8, 1.3)
        s = int(rng.integers(0, n))
        noise = rng.normal(0.0, PIXEL_SIGMA, (n, 2))
        reduced = math.remainder(deg, 360.0 / p)
        if abs(abs(reduced) - 180.0 / p) < MIDPOINT_SKIP_DEG:
            continue
        desired = pinhole(planar, np.eye(3), np.array([0.0, 0.0, 1.0]))
        view = pinhole(planar, object_rotation(tilt, axis, math.radians(deg)), np.r_[off, dist])
        current = np.roll(view, s, axis=0)
        if "noise" in variant:
            current = current + noise
        done += 1
        yield p, n, deg, s, current, desired


def _check_smallest_twin(cases, variant: str, method: str = "affine"):
    exact = variant == "similarity view"
    tol = EXACT_ROTATION_TOL_DEG if exact else VIEW_ROTATION_TOL_DEG
    failures = []
    worst = 0.0
    for p, n, deg, s, current, desired in cases:
        reduced = math.remainder(deg, 360.0 / p)
        # shift s - j N/p pairs desired[m] with the image of the point turned back by
        # j twins: its implied rotation is deg - j * 360/p
        twin_shift = (s - round((deg - reduced) / (360.0 / p)) * (n // p)) % n
        e = fsvs.estimate_shift(current, desired, method)
        dev = abs(math.remainder(e.rotation_deg - reduced, 360.0))
        worst = max(worst, dev)
        shift_err = circular_distance(e.shift, twin_shift, n)
        if dev > tol or shift_err > (0 if exact else 1):
            failures.append(
                f"p={p} N={n} rotation {deg:.3f} deg (expected twin {reduced:.3f} deg at "
                f"s={twin_shift}): got s={e.shift}, rotation {e.rotation_deg:.3f} deg"
            )
    print(f"{variant} ({method}): worst rotation deviation {worst:.3g} deg")
    assert not failures, f"{len(failures)} wrong twins:\n  " + "\n  ".join(failures[:20])


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("shape", ["flower", "star"])
def test_symmetric_shape_takes_the_smallest_rotation(shape, variant):
    """n-fold flowers and stars (3..6 petals, N a multiple of the petals), default search."""
    if shape == "flower":

        def make(n, p):
            return fsvs.config.targets.flower(n, 0.1, petals=p)
    else:

        def make(n, p):
            return fsvs.config.targets.star(n, 0.1, petals=p)

    seed = 100 * VARIANTS.index(variant) + (0 if shape == "flower" else 1)
    cases = _symmetric_cases(make, (3, 4, 5, 6), variant, 150, seed)
    _check_smallest_twin(cases, variant)


@pytest.mark.parametrize("variant", ["similarity view", "0.5 px noise"])
@pytest.mark.parametrize("shape", ["rectangle", "ellipse"])
def test_two_fold_shape_takes_the_smallest_rotation_with_the_similarity_method(shape, variant):
    """Rectangles and ellipses (aspect 0.6, N even) under rotation and scale only:
    method "similarity", the documented choice for them, takes the rotation reduced
    mod 180 deg."""
    if shape == "rectangle":

        def make(n, p):
            return fsvs.config.targets.rectangle(n, 0.1)
    else:

        def make(n, p):
            return fsvs.config.targets.ellipse(n, 0.1)

    seed = 1000 + 10 * (variant == "0.5 px noise") + (shape == "ellipse")
    cases = _symmetric_cases(make, (2,), variant, 150, seed, tilt_ok=False)
    _check_smallest_twin(cases, variant, method="similarity")


def test_ellipse_has_an_affine_twin_at_every_shift():
    """Why the ellipse needs the similarity method: every shift of its listing is an
    affine image of it (it is an affine image of a circle)."""
    d = fsvs.config.targets.ellipse(64, 0.1)
    q = fsvs.shift_scores(d, d, "affine")
    assert q.min() == pytest.approx(1.0, abs=1e-9)
    qs = fsvs.shift_scores(d, d, "similarity")
    assert np.sum(qs > 1 - 1e-9) == 2  # the rigid twins: shifts 0 and N/2


# --------------------------------------------------------------------------
# invalid current contours


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("kind", ["constant", "collinear"])
def test_degenerate_current_contour_is_rejected(kind, method):
    d = fsvs.config.targets.blob(100, 0.1, 3)
    if kind == "constant":
        current = np.full((100, 2), 0.02)
    else:
        t = np.linspace(-1.0, 1.0, 100)
        current = np.column_stack([0.1 * t + 0.02, -0.05 * t])
    with pytest.raises(fsvs.ContourError, match="current") as info:
        fsvs.estimate_shift(current, d, method)
    assert isinstance(info.value, ValueError)


# --------------------------------------------------------------------------
# the phase score of a perfect match


def rot2(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("seed", [3, 7, 11])
def test_phase_score_of_a_perfect_match_is_one(seed):
    d = fsvs.config.targets.blob(100, 0.1, seed)
    current = np.roll(d @ (1.5 * rot2(0.7)).T + np.array([0.2, 0.3]), 17, axis=0)
    e = fsvs.estimate_shift(current, d, "phase")
    assert e.shift == 17
    assert e.score == pytest.approx(1.0, abs=1e-6)
    assert e.rotation_deg == pytest.approx(math.degrees(0.7), abs=1e-6)


# --------------------------------------------------------------------------
# similarity method, default tie tolerance, large rotations


def test_similarity_exact_for_a_large_rotation_with_the_default_tolerance():
    """115 deg of an asymmetric blob whose 180 deg near-twin keeps |rho| = 0.990: the
    tie must be judged on the unexplained energy 1 - |rho|^2 (here 0.02), not on |rho|."""
    coefs = np.array(
        [[-0.0625, -0.0625], [-0.05, -0.05], [-0.0625, -0.0625], [-0.05078125, -0.05078125]]
        + [[-0.0625, -0.0625]]
    )
    d = blob(coefs, 64)
    current = np.roll(d @ rot2(math.radians(115.0)).T, 9, axis=0)
    e = fsvs.estimate_shift(current, d, "similarity")
    assert e.shift == 9
    assert e.rotation_deg == pytest.approx(115.0, abs=1e-6)
    assert e.score == pytest.approx(1.0, abs=1e-9)


def test_similarity_exact_for_any_rotation_of_package_blobs():
    """Similarity maps (rotation -180..180 deg, scale 0.5..2) of fsvs.config.targets blobs:
    the exact shift and rotation with the default tie tolerance."""
    rng = np.random.default_rng(4)
    failures, total = [], 0
    while total < 500:
        seed, n = int(rng.integers(0, 2**31)), int(rng.integers(64, 513))
        try:
            d = fsvs.config.targets.blob(n, 0.1, seed)
        except TargetError:
            continue
        total += 1
        deg, scale, s = rng.uniform(-180, 180), rng.uniform(0.5, 2.0), int(rng.integers(0, n))
        current = np.roll(d @ (scale * rot2(math.radians(deg))).T + rng.uniform(-1, 1, 2), s, 0)
        e = fsvs.estimate_shift(current, d, "similarity")
        if e.shift != s or abs(math.remainder(e.rotation_deg - deg, 360.0)) > 1e-6:
            failures.append(
                f"blob seed={seed} N={n} rotation {deg:.3f} deg s={s}: got s={e.shift}, "
                f"rotation {e.rotation_deg:.3f} deg, score {e.score:.6f}"
            )
    assert not failures, f"{len(failures)} of {total} wrong:\n  " + "\n  ".join(failures[:20])


# --------------------------------------------------------------------------
# extreme scales


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("which", ["both", "current", "desired"])
@pytest.mark.parametrize("factor", [1e100, 1e-100])
def test_extreme_scales_give_the_same_shift(factor, which, method):
    v = perspective_views()[0]
    e = fsvs.estimate_shift(v.current, v.desired, method)
    current = v.current * factor if which in ("both", "current") else v.current
    desired = v.desired * factor if which in ("both", "desired") else v.desired
    scaled = fsvs.estimate_shift(current, desired, method)
    assert scaled.shift == e.shift
    assert scaled.rotation_deg == pytest.approx(e.rotation_deg, abs=1e-6)
    assert scaled.score == pytest.approx(e.score, abs=1e-9)


# --------------------------------------------------------------------------
# the correspondence-free servo from random starts


def _servo_status(data: dict, method: str) -> str:
    run = copy.deepcopy(data)
    run["method"] = method
    if method != "correspondence-free":
        run.pop("shift_method", None)
    return fsvs.simulate(scenario_from_dict(run)).status


def test_correspondence_free_converges_wherever_ibvs_does():
    """Blobs other than seed 3 (the paper scenario's), random listings, start
    cdMc = [0.02, 0.01, -0.1, 5, 3, rz] with rz in -180..180 deg: every start where
    IBVS with the true correspondence converges, the correspondence-free law
    (default shift search) converges too."""
    base = read_scenario_dict(builtin_scenario_path("paper-fig5-correspondence-free"))
    rng = np.random.default_rng(21)
    rzs = [-100.0] + list(rng.uniform(-180.0, 180.0, 15))
    rows, failures = [], []
    for rz in rzs:
        while True:
            seed = int(rng.integers(0, 10_000))
            if seed == 3:
                continue
            try:
                fsvs.config.targets.blob(100, 0.08, seed)
                break
            except TargetError:
                continue
        data = copy.deepcopy(base)
        data["target"].update(seed=seed, sample_offset=int(rng.integers(0, 100)))
        data["start"] = {"cdMc": [0.02, 0.01, -0.1, 5.0, 3.0, float(rz)]}
        ibvs = _servo_status(data, "ibvs")
        free = _servo_status(data, "correspondence-free")
        rows.append((seed, rz, ibvs, free))
        if ibvs == "converged" and free != "converged":
            failures.append(
                f"blob seed={seed} sample_offset={data['target']['sample_offset']} "
                f"rz={rz:.2f} deg: ibvs {ibvs}, correspondence-free {free}"
            )
    print(
        "\n".join(f"seed {s} rz {r:+.1f}: ibvs {a}, correspondence-free {b}" for s, r, a, b in rows)
    )
    converged = [r for r in rows if r[2] == "converged"]
    # the comparison is not vacuous: IBVS converges from several starts, one beyond 90 deg
    assert len(converged) >= 4 and any(abs(r[1]) > 90.0 for r in converged), rows
    assert not failures, "\n".join(failures)
