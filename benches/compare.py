"""One control step through the fsvs Python API against numpy (and Corke's toolbox).

Times, in one process and on the same inputs:

* ``fsvs.CorrespondenceFreeIBVS(desired, depth).velocity(current)`` (affine shift
  search, desired interaction matrix, all six DOF) against a vectorized numpy
  implementation of the same step written here: centred contours, real FFTs, the
  affine shift score of docs/conventions.md over all N shifts, the same tie rule, roll,
  error, precomputed pseudo-inverse of the desired interaction matrix,
  ``v = -gain * P @ e``;
* ``fsvs.IBVS(desired, depth).velocity(current)`` against ``-gain * P @ e`` in numpy;
* at N = 256, when ``machinevisiontoolbox`` imports, its IBVS step the way its users
  write it: ``CentralCamera.visjac_p(uv, Z)`` and ``numpy.linalg.pinv`` every step
  (the body of ``machinevisiontoolbox.IBVS.step``), and the ``IBVS.step()`` call itself.

Every pair is checked to give the same velocity (``numpy.testing.assert_allclose``)
before it is timed. Timing: ``time.perf_counter_ns`` around batches of calls, the
median over many batches, in microseconds per call.

Run: ``.venv/bin/python benches/compare.py`` (after ``maturin develop --release``).
"""

from __future__ import annotations

import argparse
import platform
import time
from functools import partial
from typing import Callable, Optional

import fsvs
import numpy as np

GAIN = 0.5
RCOND = 1e-6
TIE_TOLERANCE = 0.01  # fsvs' default relative tie tolerance
SIZES = (64, 256, 1024, 4096)
ROLL = 17  # the current contour starts this many samples later (as in benches/servo.rs)


# --- inputs (the same views as benches/servo.rs) ------------------------------------------


def target(n: int) -> np.ndarray:
    """A smooth asymmetric planar target (metres, plane z = 0), shape (n, 3)."""
    t = 2.0 * np.pi * np.arange(n) / n
    r = 0.08 * (1.0 + 0.2 * np.cos(2 * t) + 0.1 * np.sin(3 * t) + 0.05 * np.cos(5 * t))
    return np.column_stack([r * np.cos(t), r * np.sin(t), np.zeros(n)])


def views(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Desired points, desired depths, current points (rolled), current aligned."""
    obj = target(n)
    desired, depth = fsvs.project_points(fsvs.pose_to_matrix([0, 0, 1.0, 0, 0, 0]), obj)
    seen, _ = fsvs.project_points(fsvs.pose_to_matrix([0.03, -0.02, 1.15, 8.0, -6.0, 20.0]), obj)
    current = np.ascontiguousarray(np.roll(seen, -(ROLL % n), axis=0))
    return desired, depth, current, np.ascontiguousarray(seen)


# --- numpy implementation -------------------------------------------------------------------


def interaction_matrix(points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Stacked point interaction matrix (2N, 6), rows x0, y0, x1, y1, ... (docs/conventions.md)."""
    x, y = points[:, 0], points[:, 1]
    iz = 1.0 / depth
    zero = np.zeros_like(x)
    lx = np.column_stack([-iz, zero, x * iz, x * y, -(1 + x * x), y])
    ly = np.column_stack([zero, -iz, y * iz, 1 + y * y, -x * y, -x])
    return np.stack([lx, ly], axis=1).reshape(-1, 6)


def twice_area(p: np.ndarray) -> float:
    """Twice the signed shoelace area of a closed polygon (shape (N, 2))."""
    x, y = p[:, 0], p[:, 1]
    return float(x[:-1] @ y[1:] - x[1:] @ y[:-1] + x[-1] * y[0] - x[0] * y[-1])


class NumpyIBVS:
    """``v = -gain * pinv(L(s*, Z*)) @ (s - s*)``, the pseudo-inverse precomputed."""

    def __init__(self, desired: np.ndarray, depth: np.ndarray, gain: float = GAIN) -> None:
        self.desired = np.asarray(desired, dtype=float)
        self.pinv = np.linalg.pinv(interaction_matrix(self.desired, depth), rcond=RCOND)
        self.scaled = -gain * self.pinv

    def velocity(self, current: np.ndarray) -> np.ndarray:
        return self.scaled @ (current - self.desired).ravel()


class NumpyCorrespondenceFree:
    """The correspondence-free step (affine shift score of docs/conventions.md), vectorized numpy.

    Per step: centre, orient (shoelace sign), rfft of both coordinates, the four
    circular cross-correlations M_ab(s) = irfft(Fc_a * conj(Fd_b)) for all N shifts,
    the score q(s) = clip(tr(M G^-1 M^T) / |c|^2, 0, 1) (0 where det M <= 0), the local
    maxima within the tie tolerance of the best, the one of smallest implied rotation
    atan2(A10 - A01, A00 + A11) of A = M G^-1, roll, error, ``v = -gain * P @ e``.
    """

    def __init__(self, desired: np.ndarray, depth: np.ndarray, gain: float = GAIN) -> None:
        self.ibvs = NumpyIBVS(desired, depth, gain)
        d = self.ibvs.desired
        self.n = len(d)
        dt = d - d.mean(axis=0)
        self.orientation = np.sign(twice_area(dt))
        self.conj_fd = np.conj(np.fft.rfft(dt, axis=0))  # (N/2+1, 2)
        self.g_inv = np.linalg.inv(dt.T @ dt)
        self.shift = -1

    def velocity(self, current: np.ndarray) -> np.ndarray:
        c = np.asarray(current, dtype=float)
        ct = c - c.mean(axis=0)
        area = twice_area(ct)
        if area != 0.0 and np.sign(area) != self.orientation:
            c = np.concatenate([c[:1], c[:0:-1]])  # reverse, keeping the first point
            ct = np.concatenate([ct[:1], ct[:0:-1]])
        energy = float(np.vdot(ct, ct))
        fc = np.fft.rfft(ct, axis=0)
        # m[s, 2a + b] = M_ab(s) = sum_m ct[m + s, a] * dt[m, b]
        m = np.fft.irfft((fc[:, :, None] * self.conj_fd[:, None, :]).reshape(-1, 4), self.n, 0)
        mxx, mxy, myx, myy = m.T
        (g00, g01), (_, g11) = self.g_inv
        explained = (
            g00 * (mxx * mxx + myx * myx)
            + 2.0 * g01 * (mxx * mxy + myx * myy)
            + g11 * (mxy * mxy + myy * myy)
        )
        q = np.clip(explained / energy, 0.0, 1.0)
        q[mxx * myy - mxy * myx <= 0.0] = 0.0  # mirrors
        best = q.max()
        threshold = best - TIE_TOLERANCE * max(best, np.finfo(float).tiny)
        peaks = np.flatnonzero((q >= threshold) & (q >= np.roll(q, 1)) & (q >= np.roll(q, -1)))
        s = int(peaks[0])
        if len(peaks) > 1:  # the tie rule: smallest |rotation|, then the higher score
            a = m[peaks].reshape(-1, 2, 2) @ self.g_inv
            rot = np.abs(np.arctan2(a[:, 1, 0] - a[:, 0, 1], a[:, 0, 0] + a[:, 1, 1]))
            rc = rot[0]
            for k in range(1, len(peaks)):
                rs, p = rot[k], int(peaks[k])
                if rs < rc - 1e-9 or (abs(rs - rc) <= 1e-9 and q[p] > q[s]):
                    s, rc = p, rs
        self.shift = s
        return self.ibvs.velocity(np.concatenate([c[s:], c[:s]]))


# --- Peter Corke's Machine Vision Toolbox -----------------------------------------------------


def mvtb_setup(n: int) -> Optional[dict]:
    """The toolbox's IBVS objects for an n-point target, or None if it does not import."""
    try:
        import machinevisiontoolbox as mvtb
        from spatialmath import SE3
    except Exception as exc:  # noqa: BLE001 - any import failure means "skip"
        return {"error": f"{type(exc).__name__}: {exc}"}
    obj = target(n)
    camera = mvtb.CentralCamera(f=1.0, rho=1.0, pp=(0.0, 0.0), imagesize=(2000, 2000))
    # Corke's convention: P are world points, camera.pose the camera in the world.
    # Goal: the camera 1 m in front of the target (desired image = fsvs' desired view).
    T_goal = SE3(0, 0, -1.0)
    T_start = SE3(fsvs.pose_to_matrix([0.03, -0.02, 1.15, 8.0, -6.0, 20.0])).inv()
    p_star = camera.project_point(obj.T, pose=T_goal)  # (2, N) desired image points
    ibvs = mvtb.IBVS(
        camera, P=obj.T, p_d=p_star, pose_0=T_start, lmbda=GAIN, depth=1.0, graphics=False
    )
    ibvs.init()  # camera.pose = pose_0, empty history
    return {
        "mvtb": mvtb,
        "camera": camera,
        "ibvs": ibvs,
        "p_star": p_star,
        "obj": obj,
        "T_start": T_start,
    }


# --- timing -----------------------------------------------------------------------------------


def median_us(fn: Callable[[], object], min_batch_ns: int, batches: int) -> float:
    """Median time per call (µs) over ``batches`` batches of calls (perf_counter_ns)."""
    t0 = time.perf_counter_ns()
    fn()
    once = max(time.perf_counter_ns() - t0, 1)
    per_batch = max(1, min_batch_ns // once)
    for _ in range(max(1, per_batch // 4)):  # warm-up
        fn()
    samples = np.empty(batches)
    for i in range(batches):
        t0 = time.perf_counter_ns()
        for _ in range(per_batch):
            fn()
        samples[i] = (time.perf_counter_ns() - t0) / per_batch
    return float(np.median(samples)) / 1000.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--batches", type=int, default=300, help="timed batches per case")
    ap.add_argument("--batch-us", type=float, default=200.0, help="minimum batch length, µs")
    ap.add_argument("--mvtb-n", type=int, default=256, help="N for the toolbox IBVS step")
    args = ap.parse_args()
    min_batch = int(args.batch_us * 1000)

    print(f"fsvs {fsvs.__version__}, numpy {np.__version__}, Python {platform.python_version()}")
    print(f"medians of {args.batches} batches (each >= {args.batch_us:.0f} µs), µs per call\n")
    head = (
        f"{'N':>6} | {'CF fsvs':>9} {'CF numpy':>9} {'ratio':>7} | "
        f"{'IBVS fsvs':>9} {'IBVS numpy':>10} {'ratio':>7}"
    )
    print(head)
    print("-" * len(head))
    for n in args.sizes:
        desired, depth, current, aligned = views(n)
        law = fsvs.CorrespondenceFreeIBVS(desired, depth, gain=GAIN)
        ref = NumpyCorrespondenceFree(desired, depth)
        v_fsvs, v_np = law.velocity(current), ref.velocity(current)
        # (the true shift is (n - ROLL) % n; under this perspective view the affine
        # score may pick a neighbour at large N: both implementations must agree)
        assert law.shift == ref.shift, (law.shift, ref.shift)
        np.testing.assert_allclose(v_fsvs, v_np, rtol=1e-9, atol=1e-12)
        ibvs = fsvs.IBVS(desired, depth, gain=GAIN)
        ibvs_np = NumpyIBVS(desired, depth)
        np.testing.assert_allclose(
            ibvs.velocity(aligned), ibvs_np.velocity(aligned), rtol=1e-9, atol=1e-12
        )

        t_cf = median_us(partial(law.velocity, current), min_batch, args.batches)
        t_cf_np = median_us(partial(ref.velocity, current), min_batch, args.batches)
        t_ib = median_us(partial(ibvs.velocity, aligned), min_batch, args.batches)
        t_ib_np = median_us(partial(ibvs_np.velocity, aligned), min_batch, args.batches)
        print(
            f"{n:>6} | {t_cf:>9.2f} {t_cf_np:>9.2f} {t_cf_np / t_cf:>6.1f}x | "
            f"{t_ib:>9.2f} {t_ib_np:>10.2f} {t_ib_np / t_ib:>6.1f}x"
        )
    print("(ratio = numpy time / fsvs time)\n")

    n = args.mvtb_n
    tb = mvtb_setup(n)
    if tb is None or "error" in tb:
        print(f"machinevisiontoolbox IBVS: skipped (import failed: {tb and tb['error']})")
        return
    desired, depth, _, aligned = views(n)
    camera, p_star = tb["camera"], tb["p_star"]
    np.testing.assert_allclose(p_star.T, desired, rtol=1e-9, atol=1e-12)
    uv = camera.project_point(tb["obj"].T)  # (2, N) current image points
    np.testing.assert_allclose(uv.T, aligned, rtol=1e-9, atol=1e-12)
    zc = depth  # depth of the desired view: what fsvs' default "desired" law uses

    def corke_current() -> np.ndarray:
        # IBVS.step's control law with the current interaction matrix L(s, Z)
        jac = camera.visjac_p(uv, zc)
        e = (uv - p_star).ravel("F")  # x0, y0, x1, y1, ...
        return -GAIN * np.linalg.pinv(jac) @ e

    def corke_desired() -> np.ndarray:
        # the same with L(s*, Z*) rebuilt and inverted each step, as a user writes it
        jac = camera.visjac_p(p_star, depth)
        return -GAIN * np.linalg.pinv(jac) @ (uv - p_star).ravel("F")

    ibvs_cur = fsvs.IBVS(desired, depth, gain=GAIN, interaction="current")
    ibvs_des = fsvs.IBVS(desired, depth, gain=GAIN)
    np.testing.assert_allclose(
        corke_current(), ibvs_cur.velocity(aligned, zc), rtol=1e-7, atol=1e-12
    )
    np.testing.assert_allclose(corke_desired(), ibvs_des.velocity(aligned), rtol=1e-7, atol=1e-12)
    step = tb["ibvs"]

    def corke_step() -> None:
        camera.pose = tb["T_start"]
        step.step(0)

    t_cc = median_us(corke_current, min_batch, args.batches)
    t_cd = median_us(corke_desired, min_batch, args.batches)
    t_fc = median_us(partial(ibvs_cur.velocity, aligned, zc), min_batch, args.batches)
    t_fd = median_us(partial(ibvs_des.velocity, aligned), min_batch, args.batches)
    t_step = median_us(corke_step, min_batch, max(20, args.batches // 10))
    ver = getattr(tb["mvtb"], "__version__", "?")
    print(f"machinevisiontoolbox {ver} IBVS, N = {n} points (µs per call)")
    print(
        f"  visjac_p(uv, Z) + pinv + matvec, L(s, Z)      {t_cc:>9.2f}   "
        f"fsvs IBVS interaction='current' {t_fc:>7.2f}   ratio {t_cc / t_fc:>6.1f}x"
    )
    print(
        f"  visjac_p(p*, Z*) + pinv + matvec, L(s*, Z*)   {t_cd:>9.2f}   "
        f"fsvs IBVS interaction='desired' {t_fd:>7.2f}   ratio {t_cd / t_fd:>6.1f}x"
    )
    print(f"  IBVS.step() (project, visjac_p, pinv, pose update)  {t_step:>9.2f}")


if __name__ == "__main__":
    main()
