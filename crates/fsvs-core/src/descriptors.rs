//! Fourier descriptors of closed contours.
//!
//! With `z_n = x_n + i·y_n` (n = 0..N−1), the descriptors are
//! `Z_k = Σ_n z_n e^{−2πikn/N}`, exactly `numpy.fft.fft(x + 1j*y)`. Index `k`
//! stands for the signed frequency `k` for `k ≤ N/2` and `k − N` above
//! ([`signed_frequency`]). FFT plans come from a per-thread planner and are
//! reused, never rebuilt per call.

use std::cell::RefCell;
use std::sync::Arc;

use num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::contour::{check_points, ContourError, MIN_POINTS};
use crate::memory::{reserve_points, try_collect, try_vec};
use crate::Point2;

/// The peak working set of a one-off transform per point (bytes: the plan, its
/// scratch and the buffers; measured at 32–100 by `tests/memory_budget.rs`, the
/// upper end for a prime N with rustfft's Bluestein plan).
pub(crate) const FFT_BYTES_PER_POINT: usize = 160;

thread_local! {
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// A forward and an inverse FFT plan of one length with their scratch buffer.
///
/// Plans are shared (`Arc`) with the per-thread planner's cache, so building a
/// second `FftPair` of the same length costs a hash lookup.
#[derive(Clone)]
pub struct FftPair {
    n: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    scratch: Vec<Complex64>,
}

impl std::fmt::Debug for FftPair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FftPair").field("n", &self.n).finish()
    }
}

impl FftPair {
    /// Plans of length `n` (from the per-thread cache).
    pub fn new(n: usize) -> Self {
        let (forward, inverse) = PLANNER.with(|p| {
            let mut p = p.borrow_mut();
            (p.plan_fft_forward(n), p.plan_fft_inverse(n))
        });
        let len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        Self {
            n,
            forward,
            inverse,
            scratch: vec![Complex64::new(0.0, 0.0); len],
        }
    }

    /// The transform length.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True for a zero-length plan.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// In-place forward DFT `X_k = Σ x_n e^{−2πikn/N}` (unnormalized). `buf.len()` must be `N`.
    pub fn forward(&mut self, buf: &mut [Complex64]) {
        self.forward.process_with_scratch(buf, &mut self.scratch);
    }

    /// In-place inverse DFT `x_n = Σ X_k e^{+2πikn/N}` (unnormalized: no 1/N).
    pub fn inverse(&mut self, buf: &mut [Complex64]) {
        self.inverse.process_with_scratch(buf, &mut self.scratch);
    }
}

/// Signed frequency of DFT index `k` for length `n`: `k` if `k ≤ n/2`, else `k − n`.
pub fn signed_frequency(k: usize, n: usize) -> i64 {
    if 2 * k <= n {
        k as i64
    } else {
        k as i64 - n as i64
    }
}

/// DFT indices of the `k` lowest |signed frequency| of length `n`, ordered
/// `0, 1, −1, 2, −2, …` (`min(k, n)` indices; ties by the sign, positive first).
pub fn lowest_frequencies(n: usize, k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by_key(|&i| {
        let s = signed_frequency(i, n);
        (s.unsigned_abs(), s < 0)
    });
    idx.truncate(k.min(n));
    idx
}

/// Writes `z_n = x_n + i·y_n` into `buf`.
pub fn to_complex(points: &[Point2], buf: &mut [Complex64]) {
    for (b, p) in buf.iter_mut().zip(points) {
        *b = Complex64::new(p[0], p[1]);
    }
}

/// Fourier descriptors `Z_k = Σ_n (x_n + i y_n) e^{−2πikn/N}`, shape `(N,)`.
///
/// Errors on fewer than 8 points or non-finite coordinates.
pub fn fourier_descriptors(points: &[Point2]) -> Result<Vec<Complex64>, ContourError> {
    check_points(points, "points")?;
    reserve_points("points", points.len(), FFT_BYTES_PER_POINT)?;
    let mut fft = FftPair::new(points.len());
    let mut buf = try_vec(points.len(), Complex64::new(0.0, 0.0), "points")?;
    to_complex(points, &mut buf);
    fft.forward(&mut buf);
    Ok(buf)
}

/// The contour from its descriptors: `z_n = (1/N) Σ_k Z_k e^{2πikn/N}`, shape `(N, 2)`.
pub fn inverse_fourier_descriptors(desc: &[Complex64]) -> Result<Vec<Point2>, ContourError> {
    if desc.len() < MIN_POINTS {
        return Err(ContourError::TooFewPoints {
            name: "descriptors",
            min: MIN_POINTS,
            got: desc.len(),
        });
    }
    if let Some(index) = desc
        .iter()
        .position(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(ContourError::NonFinite {
            name: "descriptors",
            index,
            x: desc[index].re,
            y: desc[index].im,
        });
    }
    let n = desc.len();
    reserve_points("descriptors", n, FFT_BYTES_PER_POINT)?;
    let mut fft = FftPair::new(n);
    let mut buf = try_collect(n, desc.iter().copied(), "descriptors")?;
    fft.inverse(&mut buf);
    let s = 1.0 / n as f64;
    Ok(try_collect(
        n,
        buf.iter().map(|z| [z.re * s, z.im * s]),
        "descriptors",
    )?)
}

/// The contour moved along itself by `delta` samples with exact band-limited
/// interpolation: `out[m] = z(m + δ)`, i.e. its DFT times `e^{2πi·k_s·δ/N}`
/// (`k_s` the signed frequency; the Nyquist bin of an even `N` gets
/// `cos(πδ)`, keeping a real-symmetric interpolant). `δ = 1` equals
/// `numpy.roll(points, -1, axis=0)`.
pub fn fractional_shift(points: &[Point2], delta: f64) -> Result<Vec<Point2>, ContourError> {
    check_points(points, "points")?;
    if !delta.is_finite() {
        return Err(ContourError::NonFiniteValue {
            name: "delta",
            value: delta,
        });
    }
    let n = points.len();
    reserve_points("points", n, FFT_BYTES_PER_POINT)?;
    let mut fft = FftPair::new(n);
    let mut buf = try_vec(n, Complex64::new(0.0, 0.0), "points")?;
    to_complex(points, &mut buf);
    fft.forward(&mut buf);
    apply_shift_ramp(&mut buf, delta);
    fft.inverse(&mut buf);
    let s = 1.0 / n as f64;
    Ok(try_collect(
        n,
        buf.iter().map(|z| [z.re * s, z.im * s]),
        "points",
    )?)
}

/// Multiplies a spectrum by the phase ramp `e^{2πi·k_s·δ/N}` of a shift by `δ` samples.
pub fn apply_shift_ramp(spectrum: &mut [Complex64], delta: f64) {
    let n = spectrum.len();
    for (k, z) in spectrum.iter_mut().enumerate() {
        if 2 * k == n {
            // Nyquist bin: the symmetric interpolant uses the real part of the ramp.
            *z *= (std::f64::consts::PI * delta).cos();
        } else {
            let ks = signed_frequency(k, n) as f64;
            let phase = std::f64::consts::TAU * ks * delta / n as f64;
            *z *= Complex64::from_polar(1.0, phase);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn naive_dft(points: &[Point2]) -> Vec<Complex64> {
        let n = points.len();
        (0..n)
            .map(|k| {
                points
                    .iter()
                    .enumerate()
                    .fold(Complex64::new(0.0, 0.0), |acc, (j, p)| {
                        let ang = -std::f64::consts::TAU * (k * j) as f64 / n as f64;
                        acc + Complex64::new(p[0], p[1]) * Complex64::from_polar(1.0, ang)
                    })
            })
            .collect()
    }

    proptest! {
        #[test]
        fn equals_naive_dft(pts in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0), 8..70)) {
            let pts: Vec<Point2> = pts.into_iter().map(|(x, y)| [x, y]).collect();
            let fast = fourier_descriptors(&pts).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let slow = naive_dft(&pts);
            for (a, b) in fast.iter().zip(&slow) {
                prop_assert!((a - b).norm() < 1e-9);
            }
            let back = inverse_fourier_descriptors(&fast).map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (a, b) in back.iter().zip(&pts) {
                prop_assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
            }
        }

        #[test]
        fn descriptors_are_linear(
            pts in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0), 8..64),
            a in -3.0f64..3.0, b in -3.0f64..3.0,
        ) {
            let p: Vec<Point2> = pts.iter().map(|t| [t.0, t.1]).collect();
            let q: Vec<Point2> = pts.iter().map(|t| [t.2, t.3]).collect();
            let r: Vec<Point2> = p.iter().zip(&q).map(|(u, v)| [a * u[0] + b * v[0], a * u[1] + b * v[1]]).collect();
            let (fp, fq, fr) = (
                fourier_descriptors(&p).map_err(|e| TestCaseError::fail(e.to_string()))?,
                fourier_descriptors(&q).map_err(|e| TestCaseError::fail(e.to_string()))?,
                fourier_descriptors(&r).map_err(|e| TestCaseError::fail(e.to_string()))?,
            );
            for k in 0..p.len() {
                prop_assert!((fr[k] - (fp[k] * a + fq[k] * b)).norm() < 1e-9);
            }
        }

        #[test]
        fn integer_fractional_shift_is_roll(
            pts in proptest::collection::vec((-5.0f64..5.0, -5.0f64..5.0), 8..64),
            s in 0usize..64,
        ) {
            let p: Vec<Point2> = pts.into_iter().map(|(x, y)| [x, y]).collect();
            let n = p.len();
            let s = s % n;
            let shifted = fractional_shift(&p, s as f64).map_err(|e| TestCaseError::fail(e.to_string()))?;
            for m in 0..n {
                let e = p[(m + s) % n];
                prop_assert!((shifted[m][0] - e[0]).abs() < 1e-9 && (shifted[m][1] - e[1]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn signed_frequencies() {
        assert_eq!(signed_frequency(0, 8), 0);
        assert_eq!(signed_frequency(4, 8), 4);
        assert_eq!(signed_frequency(5, 8), -3);
        assert_eq!(signed_frequency(4, 9), 4);
        assert_eq!(signed_frequency(5, 9), -4);
    }
}
