"""The cyclic-shift search: exactness, perspective, equivariance, sub-sample, brute force.

Convention (docs/conventions.md): estimate_shift(current, desired).shift = s with
desired[m] <-> current[(m + s) % N], i.e. np.roll(current, -s, axis=0) is
aligned with desired. Test contours are smooth blobs with harmonics 2..6 whose
|a_h|, |b_h| are all in [0.05, 0.12], so they have no symmetry (weak odd
harmonics can leave a 180-degree near-twin that explains 99% of the energy: the
tie rule judges the unexplained residual, see
test_similarity_exact_for_a_large_rotation_with_the_default_tolerance).

Measured on the current core (recorded here and in the report; 2000-case
numpy sweeps with seed 99, plus the 200-case sweeps below):
* perspective views (tilt <= 45 deg about a random in-plane axis, in-plane
  rotation up to +-60 deg, target radius 0.1-0.3 m at ~1 m, N = 32..160): the
  integer "affine" shift was exact in 2000 of 2000 cases (worst error 0
  samples; the test allows 1); the parabolic sub-sample offset was off by up
  to 0.44 samples (it assumes an affine view);
* sub-sample refinement of band-limited contours shifted by a fractional delta
  (N = 32..160, random similarity maps): worst |offset - true| = 0.019 samples
  (affine), 0.016 (similarity), 0.016 (phase); the test requires < 0.05.
"""

from __future__ import annotations

import math

import fsvs
import numpy as np
import pytest
from conftest import (
    apply_affine,
    bandlimited_shift,
    blob,
    circular_distance,
    coef_strategy,
    random_coefs,
    roll_current,
    rot2,
    tilted_view,
)
from hypothesis import given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=60, deadline=None, database=None)
METHODS = ("affine", "similarity", "phase")
sizes = st.integers(16, 128)
shifts = st.integers(0, 100_000)


def angle_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


# --------------------------------------------------------------------------
# exactness


def _check_similarity(coefs, n, s, angle, log_scale, t, tie_tolerance=None):
    d = blob(coefs, n)
    s %= n
    cur = roll_current(apply_affine(d, math.exp(log_scale) * rot2(angle), t), s)
    for method in METHODS:
        e = fsvs.estimate_shift(cur, d, method, tie_tolerance=tie_tolerance)
        assert e.method == method
        assert e.shift == s, method
        # the scores are symmetric about an exact optimum for similarity/phase;
        # the affine residual's parabola may lean by a few thousandths of a sample
        tol = 0.02 if method == "affine" else 1e-6
        assert circular_distance(e.offset, s, n) < tol, (method, e.offset)
        assert angle_diff(math.radians(e.rotation_deg), angle) < 1e-6, method
        if method != "phase":
            assert e.score == pytest.approx(1.0, abs=1e-9)


similarity_args = (
    coef_strategy,
    sizes,
    shifts,
    st.floats(-2.0, 2.0),
    st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
)


@SETTINGS
@given(*similarity_args[:3], st.floats(-math.pi, math.pi), *similarity_args[3:])
def test_all_methods_exact_for_similarity_maps(coefs, n, s, angle, log_scale, t):
    """Default tie tolerance, any in-plane rotation."""
    _check_similarity(coefs, n, s, angle, log_scale, t)


@SETTINGS
@given(*similarity_args[:3], st.floats(-math.pi, math.pi), *similarity_args[3:])
def test_all_methods_exact_for_any_rotation_with_a_tight_tie_tolerance(
    coefs, n, s, angle, log_scale, t
):
    _check_similarity(coefs, n, s, angle, log_scale, t, tie_tolerance=1e-9)


def test_similarity_exact_for_a_large_rotation_with_the_default_tolerance():
    """The 180-degree near-twin of this blob keeps |rho| = 0.990 of the exact match, i.e.
    it leaves 2% of the energy unexplained against 0: the tie is judged on the
    unexplained energy 1 - |rho|^2, so the exact match wins (a tie on |rho| within 1%
    took the twin)."""
    coefs = np.array(
        [[-0.0625, -0.0625], [-0.05, -0.05], [-0.0625, -0.0625], [-0.05078125, -0.05078125]]
        + [[-0.0625, -0.0625]]
    )
    _check_similarity(coefs, 64, 0, 2.0, 0.0, (0.0, 0.0))


@st.composite
def affine_maps(draw):
    """A = R(a) diag(exp(l1), exp(l2)) R(b): det > 0, condition up to e^1.6 ~ 5."""
    a = draw(st.floats(-math.pi, math.pi))
    b = draw(st.floats(-math.pi, math.pi))
    l1 = draw(st.floats(-0.8, 0.8))
    l2 = draw(st.floats(-0.8, 0.8))
    return rot2(a) @ np.diag([math.exp(l1), math.exp(l2)]) @ rot2(b)


@SETTINGS
@given(coef_strategy, sizes, shifts, affine_maps(), st.tuples(st.floats(-3, 3), st.floats(-3, 3)))
def test_affine_method_exact_for_affine_maps(coefs, n, s, a, t):
    d = blob(coefs, n)
    s %= n
    cur = roll_current(apply_affine(d, a, t), s)
    e = fsvs.estimate_shift(cur, d, "affine")
    assert e.shift == s
    assert e.score == pytest.approx(1.0, abs=1e-9)
    # the implied rotation is the angle of the closest similarity of A
    assert (
        angle_diff(math.radians(e.rotation_deg), math.atan2(a[1, 0] - a[0, 1], a[0, 0] + a[1, 1]))
        < 1e-6
    )


# --------------------------------------------------------------------------
# perspective


@st.composite
def perspective_cases(draw):
    coefs = draw(coef_strategy)
    n = draw(st.integers(32, 128))
    size = draw(st.floats(0.1, 0.3))
    tilt = draw(st.floats(0.0, math.radians(45)))
    axis = draw(st.floats(0.0, 2 * math.pi))
    inplane = draw(st.floats(math.radians(-60), math.radians(60)))
    dist = draw(st.floats(0.9, 1.1))
    off = draw(st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1)))
    s = draw(shifts) % n
    return coefs, n, size, tilt, axis, inplane, dist, off, s


def perspective_pair(case):
    coefs, n, size, tilt, axis, inplane, dist, off, s = case
    planar = blob(coefs, n, size=size)
    desired, _ = tilted_view(planar, 0.0, 0.0, 0.0, 1.0)
    view, depth = tilted_view(planar, tilt, axis, inplane, dist, off)
    assert depth.min() > 0.5
    return roll_current(view, s), desired


@SETTINGS
@given(perspective_cases())
def test_affine_within_one_sample_under_perspective(case):
    cur, d = perspective_pair(case)
    n, s = case[1], case[-1]
    e = fsvs.estimate_shift(cur, d, "affine")
    assert circular_distance(e.shift, s, n) <= 1
    assert circular_distance(e.offset, s, n) <= 1.0


def test_perspective_sweep_worst_error():
    rng = np.random.default_rng(2024)
    worst_int, worst_off = 0, 0.0
    for _ in range(200):
        n = int(rng.integers(32, 161))
        case = (
            random_coefs(rng),
            n,
            rng.uniform(0.1, 0.3),
            rng.uniform(0, math.radians(45)),
            rng.uniform(0, 2 * math.pi),
            rng.uniform(math.radians(-60), math.radians(60)),
            rng.uniform(0.9, 1.1),
            tuple(rng.uniform(-0.1, 0.1, 2)),
            int(rng.integers(0, n)),
        )
        cur, d = perspective_pair(case)
        e = fsvs.estimate_shift(cur, d, "affine")
        worst_int = max(worst_int, circular_distance(e.shift, case[-1], n))
        worst_off = max(worst_off, circular_distance(e.offset, case[-1], n))
    print(f"perspective: worst integer shift error {worst_int}, worst offset error {worst_off:.3f}")
    assert worst_int <= 1
    assert worst_off <= 1.0


# --------------------------------------------------------------------------
# equivariance


@SETTINGS
@given(perspective_cases(), st.integers(0, 100_000), st.sampled_from(METHODS), st.booleans())
def test_rolling_current_adds_to_the_shift(case, r, method, refine):
    cur, d = perspective_pair(case)
    n = case[1]
    r %= n
    e1 = fsvs.estimate_shift(cur, d, method, refine=refine)
    e2 = fsvs.estimate_shift(np.roll(cur, r, axis=0), d, method, refine=refine)
    assert e2.shift == (e1.shift + r) % n
    assert circular_distance(e2.offset, e1.offset + r, n) < 1e-9
    assert e2.score == pytest.approx(e1.score, abs=1e-12)
    assert e2.rotation_deg == pytest.approx(e1.rotation_deg, abs=1e-9)
    q1 = fsvs.shift_scores(cur, d, method)
    q2 = fsvs.shift_scores(np.roll(cur, r, axis=0), d, method)
    np.testing.assert_allclose(q2, np.roll(q1, r), atol=1e-12)


# --------------------------------------------------------------------------
# sub-sample refinement


def fractional_case(coefs, n, s, delta, angle, scale, t):
    d = blob(coefs, n)
    true = s + delta
    # current[j] = z(j - true), so desired[m] = z(m) = current[m + true]
    cur = apply_affine(bandlimited_shift(d, -true), scale * rot2(angle), t)
    return cur, d, true


@SETTINGS
@given(
    coef_strategy,
    st.integers(32, 160),
    shifts,
    st.floats(-0.5, 0.5),
    st.floats(-math.pi, math.pi),
    st.floats(0.3, 3.0),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
)
def test_subsample_refinement_recovers_fractional_shifts(coefs, n, s, delta, angle, scale, t):
    cur, d, true = fractional_case(coefs, n, s % n, delta, angle, scale, t)
    for method in METHODS:
        e = fsvs.estimate_shift(cur, d, method)
        assert circular_distance(e.offset, true, n) < 0.05, (method, e.offset, true)
        assert abs(e.offset - e.shift) <= 0.5
        assert circular_distance(e.shift, true, n) <= 0.5 + 0.05


def test_subsample_sweep_worst_error():
    rng = np.random.default_rng(7)
    worst = dict.fromkeys(METHODS, 0.0)
    for _ in range(200):
        n = int(rng.integers(32, 161))
        cur, d, true = fractional_case(
            random_coefs(rng),
            n,
            int(rng.integers(0, n)),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-math.pi, math.pi),
            rng.uniform(0.3, 3.0),
            rng.uniform(-1, 1, 2),
        )
        for method in METHODS:
            e = fsvs.estimate_shift(cur, d, method)
            worst[method] = max(worst[method], circular_distance(e.offset, true, n))
    print("sub-sample worst |offset - true| (samples):", {k: round(v, 4) for k, v in worst.items()})
    assert max(worst.values()) < 0.05


def test_refine_false_gives_integer_offset():
    rng = np.random.default_rng(1)
    cur, d, _ = fractional_case(random_coefs(rng), 64, 10, 0.3, 0.4, 1.2, (0.1, 0.2))
    for method in METHODS:
        e = fsvs.estimate_shift(cur, d, method, refine=False)
        assert e.offset == float(e.shift) == 10.0


# --------------------------------------------------------------------------
# brute force


def brute_force_affine_scores(current: np.ndarray, desired: np.ndarray) -> np.ndarray:
    """1 - r(s)/||c~||^2 with r(s) the residual of the best 2x2 map (numpy lstsq); 0 if mirror."""
    c = current - current.mean(axis=0)
    dd = desired - desired.mean(axis=0)
    energy = float(np.sum(c**2))
    n = len(c)
    out = np.zeros(n)
    for s in range(n):
        target = np.roll(c, -s, axis=0)  # target[m] = c~[m + s]
        x, *_ = np.linalg.lstsq(dd, target, rcond=None)  # target ~ dd @ x, map M = x.T
        resid = float(np.sum((target - dd @ x) ** 2))
        out[s] = 0.0 if np.linalg.det(x.T) <= 0 else 1.0 - resid / energy
    return out


def brute_force_similarity(current: np.ndarray, desired: np.ndarray) -> np.ndarray:
    c = current - current.mean(axis=0)
    dd = desired - desired.mean(axis=0)
    zc = c[:, 0] + 1j * c[:, 1]
    zd = dd[:, 0] + 1j * dd[:, 1]
    norm = np.linalg.norm(zc) * np.linalg.norm(zd)
    return np.array([np.sum(np.roll(zc, -s) * np.conj(zd)) for s in range(len(zc))]) / norm


@st.composite
def brute_force_cases(draw):
    kind = draw(st.sampled_from(["perspective", "unrelated", "mirror", "noisy-affine"]))
    n = draw(st.integers(8, 64))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    d = blob(random_coefs(rng), n, size=0.2)
    s = int(rng.integers(0, n))
    if kind == "perspective":
        cur, _ = tilted_view(
            d, rng.uniform(0, 0.8), rng.uniform(0, 6.3), rng.uniform(-1, 1), 1.0, (0.05, -0.02)
        )
    elif kind == "unrelated":
        cur = blob(random_coefs(rng), n, size=0.3) + rng.normal(size=2)
    elif kind == "mirror":
        cur = apply_affine(d, np.diag([-1.0, 1.0]) @ rot2(rng.uniform(-3, 3)), (0.3, 0.1))
    else:
        cur = apply_affine(d, rng.normal(size=(2, 2)), rng.normal(size=2))
        cur += rng.normal(0, 0.02, cur.shape)
    return roll_current(cur, s), d, kind


@SETTINGS
@given(brute_force_cases())
def test_affine_scores_equal_brute_force_least_squares(case):
    cur, d, kind = case
    got = fsvs.shift_scores(cur, d, "affine")
    expected = brute_force_affine_scores(cur, d)
    assert got.shape == (len(d),)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert np.all((got >= 0) & (got <= 1))
    e = fsvs.estimate_shift(cur, d, "affine")
    assert e.score == got[e.shift]
    if kind == "mirror":
        # the true correspondence is a reflection: no shift may claim a good fit
        assert np.all(expected[np.isfinite(expected)] < 1 - 1e-6)


@SETTINGS
@given(brute_force_cases())
def test_similarity_scores_and_rotation_equal_brute_force(case):
    cur, d, _ = case
    rho = brute_force_similarity(cur, d)
    got = fsvs.shift_scores(cur, d, "similarity")
    np.testing.assert_allclose(got, np.minimum(np.abs(rho), 1.0), rtol=0, atol=1e-9)
    e = fsvs.estimate_shift(cur, d, "similarity")
    assert e.score == got[e.shift]
    assert angle_diff(math.radians(e.rotation_deg), float(np.angle(rho[e.shift]))) < 1e-7


# --------------------------------------------------------------------------
# symmetric shapes


def rectangle(n: int, a: float = 1.0, b: float = 0.6) -> np.ndarray:
    """Uniform arc-length samples of the rectangle, starting at the corner (a, -b) (numpy)."""
    corners = np.array([[a, -b], [a, b], [-a, b], [-a, -b], [a, -b]])
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))]
    s = np.arange(n) * cum[-1] / n
    return np.column_stack([np.interp(s, cum, corners[:, 0]), np.interp(s, cum, corners[:, 1])])


def flower(n: int, petals: int = 5, amp: float = 0.3, eps: float = 0.0) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    r = 1 + amp * np.cos(petals * t) + eps * np.cos(t)
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


@pytest.mark.parametrize("shape", ["rectangle", "flower"])
@pytest.mark.parametrize("deg", [25.0, -30.0])
@pytest.mark.parametrize("s", [0, 7, 33])
@pytest.mark.parametrize("method", METHODS)
def test_symmetric_shape_picks_the_smallest_rotation(shape, deg, s, method):
    d = rectangle(64) if shape == "rectangle" else flower(100)
    cur = roll_current(apply_affine(d, 1.3 * rot2(math.radians(deg)), (0.2, -0.1)), s)
    e = fsvs.estimate_shift(cur, d, method)
    assert e.rotation_deg == pytest.approx(deg, abs=1e-6)
    assert e.shift == s
    # the twins are there: the score at the twin shift is (nearly) as good
    twin = (s + (len(d) // 2 if shape == "rectangle" else len(d) // 5)) % len(d)
    q = fsvs.shift_scores(cur, d, method)
    assert q[twin] > 0.99 * q[s]


@given(st.floats(-180.0, 180.0), st.integers(0, 99))
@settings(max_examples=40, deadline=None, database=None)
def test_flower_rotation_is_reduced_to_the_smallest_twin(deg, s):
    """Any rotation of the 5-petal flower is reported as the twin within +-36 degrees."""
    d = flower(100)
    cur = roll_current(apply_affine(d, rot2(math.radians(deg)), (0.0, 0.0)), s)
    # avoid the exact midpoint between two twins, where both are equally small
    reduced = math.remainder(deg, 72.0)
    if abs(abs(reduced) - 36.0) < 0.5:
        return
    for method in METHODS:
        e = fsvs.estimate_shift(cur, d, method)
        assert e.rotation_deg == pytest.approx(reduced, abs=1e-6), method
        # and the reported shift aligns the contours under that rotation
        aligned = np.roll(cur, -e.shift, axis=0)
        np.testing.assert_allclose(
            aligned, apply_affine(d, rot2(math.radians(reduced)), (0, 0)), atol=1e-9
        )


def test_tie_band_is_relative_to_the_unexplained_residual():
    """A flower with a small one-fold bump is not symmetric: its twins score 0.9967, i.e.
    they leave 0.33% of the energy unexplained where the true shift leaves none. Judged
    on the residual, no band ties them (the old rule, 1% of the score, took the -32
    degree twin). An exactly symmetric flower ties its twins at any band, and a band of
    0 still ties them (the rounding floor)."""
    d = flower(100, eps=0.1)
    cur = roll_current(apply_affine(d, rot2(math.radians(40)), (0, 0)), 7)
    q = fsvs.shift_scores(cur, d)
    assert q[7] == pytest.approx(1.0, abs=1e-12)
    assert 0.99 < q[87] < 0.999
    for tol in (None, 0.0, 0.5, 0.99):
        e = fsvs.estimate_shift(cur, d, tie_tolerance=tol)
        assert e.shift == 7 and e.rotation_deg == pytest.approx(40.0, abs=1e-6), tol
        assert e.ties == 1
    sym = flower(100)
    cur = roll_current(apply_affine(sym, rot2(math.radians(40)), (0, 0)), 7)
    for tol in (None, 0.0):
        e = fsvs.estimate_shift(cur, sym, tie_tolerance=tol)
        assert e.ties == 5
        assert e.rotation_deg == pytest.approx(40.0 - 72.0, abs=1e-6)
        assert e.shift == (7 - 20) % 100


def test_twins_under_noise_tie_and_a_near_twin_does_not():
    """The measured scale of the band: with 0.5 px of noise (f = 800 px) the twins of a
    5-fold flower leave residuals within a few percent of each other and tie; the
    second-best optimum of an asymmetric blob leaves more than 1.1x the best one's."""
    rng = np.random.default_rng(11)
    sigma = 0.5 / 800
    sym = 0.1 * flower(100)
    cur = apply_affine(sym, rot2(math.radians(100)), (0.01, 0.0))
    cur = roll_current(cur + rng.normal(0, sigma, cur.shape), 3)
    e = fsvs.estimate_shift(cur, sym)
    assert e.ties == 5
    assert e.rotation_deg == pytest.approx(100.0 - 72.0, abs=1.0)
    d = blob(random_coefs(rng), 100, size=0.1)
    cur = apply_affine(d, rot2(math.radians(150)), (0.01, 0.0))
    cur = roll_current(cur + rng.normal(0, sigma, cur.shape), 3)
    e = fsvs.estimate_shift(cur, d)
    assert e.ties == 1 and e.shift == 3


def test_phase_score_of_a_perfect_match_is_one():
    rng = np.random.default_rng(3)
    d = blob(random_coefs(rng), 100)
    cur = roll_current(apply_affine(d, 1.5 * rot2(0.7), (0.2, 0.3)), 17)
    e = fsvs.estimate_shift(cur, d, "phase")
    assert e.shift == 17
    assert e.score == pytest.approx(1.0, abs=1e-6)
