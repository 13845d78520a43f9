"""Independent numpy reference implementations shared by the foundation tests.

Nothing here calls fsvs: these are the "expected value" side of the tests in
test_descriptors.py, test_shift.py, test_interaction.py, test_laws.py and
test_errors.py. Conventions follow docs/conventions.md (camera frame x right,
y down, z forward; interleaved point rows x0, y0, x1, y1, ...; shift s means
desired[m] <-> current[(m + s) % N]).
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Optional

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st

# Property tests run with a fixed seed sequence so that CI is reproducible; set
# HYPOTHESIS_PROFILE=explore to draw fresh examples locally.
settings.register_profile("ci", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", deadline=None, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# --------------------------------------------------------------------------
# contours


def blob(coefs: np.ndarray, n: int, phase0: float = 0.0, size: float = 1.0) -> np.ndarray:
    """Star-shaped smooth contour r(t) = size * (1 + sum_h a_h cos(h t) + b_h sin(h t)).

    ``coefs`` has shape (H, 2) for the harmonics h = 2 .. H + 1, sampled at
    t_n = phase0 + 2 pi n / N. Its complex form has frequencies -H .. H + 2 only
    (band-limited), so for N > 2 (H + 2) + 1 the samples are an exact
    band-limited curve.
    """
    coefs = np.asarray(coefs, dtype=float)
    t = phase0 + 2.0 * np.pi * np.arange(n) / n
    r = np.ones(n)
    for i, (a, b) in enumerate(coefs):
        h = i + 2
        r += a * np.cos(h * t) + b * np.sin(h * t)
    return size * np.column_stack([r * np.cos(t), r * np.sin(t)])


def blob_coefs(draw_signs: np.ndarray, mags: np.ndarray) -> np.ndarray:
    """Coefficients from magnitudes and signs (both shape (5, 2))."""
    return np.where(draw_signs, mags, -mags)


#: Harmonics 2..6, every |a_h|, |b_h| in [0.05, 0.12]: smooth, star-shaped and
#: clearly without rotational or affine symmetry.
coef_strategy = st.tuples(
    st.lists(st.floats(0.05, 0.12), min_size=10, max_size=10),
    st.lists(st.booleans(), min_size=10, max_size=10),
).map(lambda ms: blob_coefs(np.array(ms[1]).reshape(5, 2), np.array(ms[0]).reshape(5, 2)))


def random_coefs(rng: np.random.Generator, lo: float = 0.05, hi: float = 0.12) -> np.ndarray:
    mags = rng.uniform(lo, hi, size=(5, 2))
    signs = rng.random((5, 2)) < 0.5
    return blob_coefs(signs, mags)


def roll_current(mapped_desired: np.ndarray, s: int) -> np.ndarray:
    """The current listing whose true shift is ``s``: current[(m + s) % N] = mapped_desired[m]."""
    return np.roll(mapped_desired, s, axis=0)


def rot2(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def apply_affine(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return points @ np.asarray(a).T + np.asarray(b)


def shoelace(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def signed_frequencies(n: int) -> np.ndarray:
    k = np.arange(n)
    return np.where(k <= n // 2, k, k - n)


def bandlimited_shift(points: np.ndarray, delta: float) -> np.ndarray:
    """out[m] = z(m + delta) for the band-limited z through the samples (numpy FFT phase ramp).

    Only valid for contours whose Nyquist bin is (numerically) zero.
    """
    n = len(points)
    z = points[:, 0] + 1j * points[:, 1]
    spec = np.fft.fft(z) * np.exp(2j * np.pi * signed_frequencies(n) * delta / n)
    out = np.fft.ifft(spec)
    return np.column_stack([out.real, out.imag])


# --------------------------------------------------------------------------
# rigid motions (truncated power series, independent of fsvs.se3_exp)


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def expm_series(a: np.ndarray, terms: int = 40) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a truncated Taylor series."""
    a = np.asarray(a, dtype=float)
    norm = np.abs(a).sum(axis=1).max()
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    b = a / (2.0**squarings)
    out = np.eye(len(a))
    term = np.eye(len(a))
    for k in range(1, terms):
        term = term @ b / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out


def se3_exp_series(twist: np.ndarray) -> np.ndarray:
    """exp of the 4x4 twist matrix [[skew(w), v], [0, 0]] for twist (v, w)."""
    twist = np.asarray(twist, dtype=float)
    m = np.zeros((4, 4))
    m[:3, :3] = skew(twist[3:])
    m[:3, 3] = twist[:3]
    return expm_series(m)


def rodrigues(axis, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about ``axis``: I + sin(a) K + (1 - cos(a)) K^2."""
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    k = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def so3_exp_series(theta_u: np.ndarray) -> np.ndarray:
    return expm_series(skew(np.asarray(theta_u, dtype=float)))


def rigid_inverse(t: np.ndarray) -> np.ndarray:
    r, p = t[:3, :3], t[:3, 3]
    out = np.eye(4)
    out[:3, :3] = r.T
    out[:3, 3] = -r.T @ p
    return out


def project(points_c: np.ndarray) -> np.ndarray:
    """Pinhole projection of camera-frame points (N, 3) to normalized (N, 2)."""
    return points_c[:, :2] / points_c[:, 2:3]


def transform(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ t[:3, :3].T + t[:3, 3]


# --------------------------------------------------------------------------
# interaction matrix and laws


def interaction_formula(points: np.ndarray, depth) -> np.ndarray:
    """docs/conventions.md point interaction matrix, rows interleaved x0, y0, x1, y1, ..."""
    points = np.asarray(points, dtype=float)
    n = len(points)
    z = np.broadcast_to(np.asarray(depth, dtype=float), (n,))
    out = np.zeros((2 * n, 6))
    for i in range(n):
        x, y = points[i]
        zi = z[i]
        out[2 * i] = [-1.0 / zi, 0.0, x / zi, x * y, -(1.0 + x * x), y]
        out[2 * i + 1] = [0.0, -1.0 / zi, y / zi, 1.0 + y * y, -x * y, -x]
    return out


DOF_NAMES = ("tx", "ty", "tz", "rx", "ry", "rz")


def masked_pinv_velocity(
    lmat: np.ndarray, e: np.ndarray, gain: float, dof: Optional[list] = None, rcond: float = 1e-6
) -> np.ndarray:
    """-gain * pinv(L[:, active]) @ e, inactive DOF exactly 0."""
    active = [DOF_NAMES.index(d) for d in (dof if dof is not None else DOF_NAMES)]
    active.sort()
    v = np.zeros(6)
    v[active] = -gain * np.linalg.pinv(lmat[:, active], rcond=rcond) @ e
    return v


def interleave(points: np.ndarray) -> np.ndarray:
    return np.asarray(points, dtype=float).reshape(-1)


def lowest_frequency_order(n: int, k: int) -> list:
    """Signed frequencies 0, 1, -1, 2, -2, ... as DFT indices are met, first K distinct."""
    out: list = []
    seen: set = set()
    m = 0
    while len(out) < k:
        for f in (0,) if m == 0 else (m, -m):
            idx = f % n
            if idx not in seen:
                seen.add(idx)
                out.append(f)
                if len(out) == k:
                    break
        m += 1
    return out


def fourier_real_jacobian(lmat: np.ndarray, freqs: list) -> np.ndarray:
    """[Re; Im] rows interleaved per selected frequency of J_F = FFT(L_x + i L_y) (columns)."""
    lz = lmat[0::2] + 1j * lmat[1::2]
    jf = np.fft.fft(lz, axis=0)
    n = lmat.shape[0] // 2
    rows = []
    for f in freqs:
        rows.append(jf[f % n].real)
        rows.append(jf[f % n].imag)
    return np.array(rows)


def fourier_real_error(current: np.ndarray, desired: np.ndarray, freqs: list) -> np.ndarray:
    zc = np.fft.fft(current[:, 0] + 1j * current[:, 1])
    zd = np.fft.fft(desired[:, 0] + 1j * desired[:, 1])
    n = len(current)
    e = []
    for f in freqs:
        d = zc[f % n] - zd[f % n]
        e.extend([d.real, d.imag])
    return np.array(e)


# --------------------------------------------------------------------------
# perspective views of a planar contour


def axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return so3_exp_series(axis * angle)


def tilted_view(
    planar: np.ndarray,
    tilt: float,
    tilt_axis_angle: float,
    inplane: float,
    distance: float = 1.0,
    offset: tuple = (0.0, 0.0),
) -> tuple:
    """Project a contour of the object plane z = 0 seen from a tilted camera.

    The object pose in the camera frame is R = R_axis(tilt) @ R_z(inplane),
    t = (offset, distance): a rotation about the plane normal, then a tilt about
    the in-plane axis (cos a, sin a, 0). Returns (normalized points, depths).
    """
    p = np.column_stack([planar, np.zeros(len(planar))])
    r = axis_angle_matrix(
        np.array([math.cos(tilt_axis_angle), math.sin(tilt_axis_angle), 0.0]), tilt
    ) @ so3_exp_series(np.array([0.0, 0.0, inplane]))
    pc = p @ r.T + np.array([offset[0], offset[1], distance])
    return project(pc), pc[:, 2]


def circular_distance(a: float, b: float, n: int) -> float:
    d = (a - b) % n
    return min(d, n - d)


def scenario_with(base: dict, **changes: Any) -> dict:
    """A deep copy of the scenario dict ``base`` with ``changes``: a dict value updates
    the table of that name, any other value replaces the key."""
    data = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    return data


def fsvs_cli(*args: str, cwd: Optional[Path] = None) -> subprocess.CompletedProcess[str]:
    """``python -m fsvs *args`` in a child process (output captured as text, 300 s)."""
    return subprocess.run(
        [sys.executable, "-m", "fsvs", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        timeout=300,
    )
