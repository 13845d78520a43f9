//! Fourier-descriptor IBVS (paper §3.3, eqs. 23–29).
//!
//! With `Z(s)` the descriptors of the contour (`Z_k = Σ z_n e^{−2πikn/N}`),
//! the Fourier error is `e_F = Z(s) − Z(s*)` and its Jacobian
//! `J_F = F·L_z`, `L_z = L_x + i·L_y` (the x and y rows of the point
//! interaction matrix combined; column `c` of `J_F` is the FFT of column `c`
//! of `L_z`). The law solves the real form
//! `[Re; Im]` (rows interleaved per selected frequency: `Re Z_{k₁}, Im Z_{k₁}, …`):
//!
//! `v = −λ·J_F⁺·(W·e_F)` (eq. 29)
//!
//! Frequencies: the `K` lowest `|k|` in the order `0, 1, −1, 2, −2, …`.
//! Weights: one per selected frequency (applied to its real and imaginary
//! part) or one per real coefficient (`2K`, interleaved). With all `N`
//! frequencies and unit weights the law equals point IBVS (F/√N is unitary).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::servo::servo_law;
use super::{check_twist, InteractionMode, LawError, Servo, ServoOptions};
use crate::contour::{check_points, check_same_length};
use crate::descriptors::{lowest_frequencies, signed_frequency, to_complex, FftPair};
use crate::interaction::{point_rows, Depths};
use crate::{Point2, Twist};

/// The peak working set of the constructor per desired point (bytes; measured at
/// 744–930 by `tests/memory_budget.rs`, prime N with rustfft's Bluestein plans).
const PEAK_BYTES_PER_POINT: usize = 1200;

/// Settings of [`FourierIbvs`] (`FourierOptions { frequencies: Some(16), ..Default::default() }`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FourierOptions {
    /// Gain, interaction, DOF mask and rcond.
    pub servo: ServoOptions,
    /// Keep the `K` lowest |k| (`None`: all `N`).
    pub frequencies: Option<usize>,
    /// `K` (per frequency) or `2K` (per real coefficient) finite weights (`None`: 1).
    pub weights: Option<Vec<f64>>,
}

/// Fourier IBVS with frequency selection and per-frequency weights.
///
/// Shapes: `N` points, `K` selected frequencies, `e_F` and `W` of length `2K`,
/// `J_F` of shape `2K × 6`, `J_F⁺` of shape `6 × 2K`. The adaptive gain's error
/// size is [`error_rms`](Self::error_rms).
#[derive(Debug, Clone)]
pub struct FourierIbvs {
    n: usize,
    desired: Vec<Point2>,
    desired_depth: Depths,
    pub(super) servo: Servo,
    freq: Vec<usize>,
    weights: Vec<f64>,
    fft: FftPair,
    desired_spec: Vec<Complex64>,
    j_work: DMatrix<f64>,
    cols: Vec<Complex64>,
    spec: Vec<Complex64>,
    error: DVector<f64>,
    /// The error before the last [`compute_error`](FourierIbvs::compute_error), for
    /// [`revert_error`](FourierIbvs::revert_error).
    previous_error: DVector<f64>,
    rhs: DVector<f64>,
    point_error_sq: f64,
    previous_point_error_sq: f64,
}

impl FourierIbvs {
    /// A law servoing to `desired` at depths `depth` with the `frequencies`
    /// lowest |k| (None = all `N`) and optional `weights` (`K` or `2K` values,
    /// finite; None = 1), all in `opts`.
    pub fn new(desired: &[Point2], depth: Depths, opts: FourierOptions) -> Result<Self, LawError> {
        check_points(desired, "desired")?;
        let n = desired.len();
        depth.check(n)?;
        crate::memory::reserve_points("desired", desired.len(), PEAK_BYTES_PER_POINT)?;
        let servo = Servo::new(&opts.servo)?;
        let k = opts.frequencies.unwrap_or(n);
        if k == 0 || k > n {
            return Err(LawError::BadFrequencies { n, got: k });
        }
        let freq = lowest_frequencies(n, k);
        let mut fft = FftPair::new(n);
        let mut desired_spec = vec![Complex64::new(0.0, 0.0); n];
        to_complex(desired, &mut desired_spec);
        fft.forward(&mut desired_spec);
        let mut law = Self {
            n,
            desired: desired.to_vec(),
            desired_depth: depth,
            servo,
            weights: vec![1.0; 2 * k],
            freq,
            fft,
            desired_spec,
            j_work: DMatrix::zeros(2 * k, 6),
            cols: vec![Complex64::new(0.0, 0.0); 6 * n],
            spec: vec![Complex64::new(0.0, 0.0); n],
            error: DVector::zeros(2 * k),
            previous_error: DVector::zeros(2 * k),
            rhs: DVector::zeros(2 * k),
            point_error_sq: 0.0,
            previous_point_error_sq: 0.0,
        };
        law.set_weights(opts.weights.as_deref())?;
        let desired_pts = law.desired.clone();
        let depth = law.desired_depth.clone();
        let mut j = DMatrix::zeros(2 * k, 6);
        fourier_jacobian(
            &mut law.fft,
            &mut law.cols,
            &law.freq,
            &desired_pts,
            &depth,
            &mut j,
        );
        law.servo.set_desired(j)?;
        Ok(law)
    }

    /// Replaces the weights: `K` (per frequency) or `2K` (per real coefficient) finite values.
    pub fn set_weights(&mut self, weights: Option<&[f64]>) -> Result<(), LawError> {
        let k = self.freq.len();
        match weights {
            None => self.weights.iter_mut().for_each(|w| *w = 1.0),
            Some(w) => {
                if let Some(i) = w.iter().position(|x| !x.is_finite()) {
                    return Err(LawError::BadWeights(format!(
                        "weight {i} is not finite ({})",
                        w[i]
                    )));
                }
                if w.len() == k {
                    for (j, &x) in w.iter().enumerate() {
                        self.weights[2 * j] = x;
                        self.weights[2 * j + 1] = x;
                    }
                } else if w.len() == 2 * k {
                    self.weights.copy_from_slice(w);
                } else {
                    return Err(LawError::BadWeights(format!(
                        "expected {k} (one per selected frequency) or {} (one per real coefficient) values, got {}",
                        2 * k,
                        w.len()
                    )));
                }
            }
        }
        Ok(())
    }

    /// Number of points `N`.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Signed frequencies of the selected components, in order.
    pub fn selected_frequencies(&self) -> Vec<i64> {
        self.freq
            .iter()
            .map(|&k| signed_frequency(k, self.n))
            .collect()
    }

    /// The pseudo-inverse `J_F⁺` at the desired contour (`6 × 2K`; desired interaction only).
    pub fn pinv_desired(&self) -> Option<&DMatrix<f64>> {
        self.servo.pinv_desired()
    }

    /// The unweighted real-form Fourier error of the last call (`2K`).
    pub fn error(&self) -> &DVector<f64> {
        &self.error
    }

    /// RMS point error of the last call: `sqrt(Σ|z_n − z*_n|²/N)` (via Parseval, all N bins).
    pub fn error_rms(&self) -> f64 {
        (self.point_error_sq / self.n.max(1) as f64).sqrt()
    }

    /// Computes the unweighted real-form error `e_F` of `current` into `self.error`.
    pub fn compute_error(&mut self, current: &[Point2]) -> Result<&DVector<f64>, LawError> {
        check_same_length(current, "current", &self.desired, "desired")?;
        check_points(current, "current")?;
        // the last error moves to `previous_error` (for `revert_error`); every entry
        // of `error` is written below
        std::mem::swap(&mut self.error, &mut self.previous_error);
        self.previous_point_error_sq = self.point_error_sq;
        to_complex(current, &mut self.spec);
        self.fft.forward(&mut self.spec);
        let mut total = 0.0;
        for k in 0..self.n {
            total += (self.spec[k] - self.desired_spec[k]).norm_sqr();
        }
        self.point_error_sq = total / self.n as f64;
        for (j, &k) in self.freq.iter().enumerate() {
            let e = self.spec[k] - self.desired_spec[k];
            self.error[2 * j] = e.re;
            self.error[2 * j + 1] = e.im;
        }
        Ok(&self.error)
    }

    /// Undoes the last successful [`compute_error`](Self::compute_error) (the error
    /// and its RMS): for a law whose step fails after it, so that the failed call
    /// changes no getter (call it at most once after a `compute_error`).
    pub(crate) fn revert_error(&mut self) {
        std::mem::swap(&mut self.error, &mut self.previous_error);
        self.point_error_sq = self.previous_point_error_sq;
    }

    /// The velocity `v = −λ·J_F⁺·(W·e_F)` for `current` (same order as `desired`).
    pub fn velocity(
        &mut self,
        current: &[Point2],
        current_depth: Option<&Depths>,
    ) -> Result<Twist, LawError> {
        if let Some(z) = current_depth {
            z.check(current.len())?;
        }
        self.compute_error(current)?;
        let rms = self.error_rms(); // a scalar: compute_error keeps the sum
        let lambda = self.servo.lambda(|| rms);
        for i in 0..self.rhs.len() {
            self.rhs[i] = -lambda * self.weights[i] * self.error[i];
        }
        let v = match self.servo.interaction() {
            InteractionMode::Desired => self.servo.apply_desired(&self.rhs, 1.0)?,
            InteractionMode::Current | InteractionMode::Mean => {
                let depth = current_depth.unwrap_or(&self.desired_depth);
                fourier_jacobian(
                    &mut self.fft,
                    &mut self.cols,
                    &self.freq,
                    current,
                    depth,
                    &mut self.j_work,
                );
                self.servo.solve(&mut self.j_work, &self.rhs)?
            }
        };
        check_twist(&v, "Fourier IBVS")?;
        Ok(v)
    }
}

servo_law!(FourierIbvs => servo);

/// Real-form Fourier Jacobian `[Re J_F; Im J_F]` (rows interleaved per selected
/// frequency): column `c` is the FFT of column `c` of `L_z = L_x + i·L_y`.
fn fourier_jacobian(
    fft: &mut FftPair,
    cols: &mut [Complex64],
    freq: &[usize],
    pts: &[Point2],
    depth: &Depths,
    out: &mut DMatrix<f64>,
) {
    let n = pts.len();
    for (i, p) in pts.iter().enumerate() {
        let rows = point_rows(p[0], p[1], depth.at(i));
        for c in 0..6 {
            cols[c * n + i] = Complex64::new(rows[0][c], rows[1][c]);
        }
    }
    for c in 0..6 {
        fft.forward(&mut cols[c * n..(c + 1) * n]);
    }
    for (j, &k) in freq.iter().enumerate() {
        for c in 0..6 {
            let z = cols[c * n + k];
            out[(2 * j, c)] = z.re;
            out[(2 * j + 1, c)] = z.im;
        }
    }
}
