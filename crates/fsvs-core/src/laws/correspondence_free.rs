//! Correspondence-free IBVS (paper §3.1, Algorithm 1).
//!
//! Every call: bring the current contour to the desired length (arc-length
//! resampling) and orientation, estimate the cyclic shift `s` in the Fourier
//! domain ([`ShiftEstimator`]), align (`aligned[m] = current[(m + s) mod N]`,
//! or the band-limited sub-sample shift by `s + δ`), then run IBVS on the
//! aligned contour. No point correspondences are given. The alignment is a
//! [`ShiftAligner`] of its own, shared with [`super::NormalContourIbvs`].

use num_complex::Complex64;

use super::servo::servo_law;
use super::{Ibvs, LawError, ServoOptions};
use crate::contour::{resample_into, reverse_keep_first, signed_area, validate};
use crate::descriptors::{apply_shift_ramp, to_complex, FftPair};
use crate::interaction::Depths;
use crate::shift::{ShiftEstimate, ShiftEstimator, ShiftMethod};
use crate::{Point2, Twist};

/// The alignment of a current contour with the desired one by the
/// Fourier-domain shift search (no correspondence).
///
/// [`align`](Self::align): resample `current` (any length ≥ 8) to the desired
/// `N` by arc length, reverse it if its orientation differs from the desired
/// one (keeping the first point), estimate the cyclic shift `s` (and the
/// sub-sample offset `s + δ`) and roll: `aligned[m] = work[(m + s) mod N]`, or,
/// with `subsample`, the band-limited shift by `s + δ` (`Z_k·e^{2πik(s+δ)/N}`).
#[derive(Debug, Clone)]
pub struct ShiftAligner {
    estimator: ShiftEstimator,
    desired_orientation: f64,
    subsample: bool,
    fft: FftPair,
    spec: Vec<Complex64>,
    work: Vec<Point2>,
    aligned: Vec<Point2>,
    last: Option<ShiftEstimate>,
    reversed: bool,
    interpolated: bool,
}

impl ShiftAligner {
    /// An aligner onto `desired` (a validated contour, `N ≥ 8`).
    pub fn new(desired: &[Point2], method: ShiftMethod, subsample: bool) -> Result<Self, LawError> {
        let area = validate(desired, "desired")?;
        let n = desired.len();
        Ok(Self {
            estimator: ShiftEstimator::new(desired, method)?,
            desired_orientation: area.signum(),
            subsample,
            fft: FftPair::new(n),
            spec: vec![Complex64::new(0.0, 0.0); n],
            work: vec![[0.0; 2]; n],
            aligned: vec![[0.0; 2]; n],
            last: None,
            reversed: false,
            interpolated: false,
        })
    }

    /// Number of points `N` of the desired contour.
    pub fn len(&self) -> usize {
        self.aligned.len()
    }

    /// Always false (a contour has at least 8 points).
    pub fn is_empty(&self) -> bool {
        self.aligned.is_empty()
    }

    /// The shift estimate of the last call.
    pub fn last_shift(&self) -> Option<ShiftEstimate> {
        self.last
    }

    /// Whether the last current contour had to be reversed to match the desired orientation.
    pub fn reversed(&self) -> bool {
        self.reversed
    }

    /// Whether the last alignment was a band-limited (sub-sample) interpolation
    /// rather than an integer roll of the checked points.
    pub fn interpolated(&self) -> bool {
        self.interpolated
    }

    /// The aligned current contour of the last call (`N × 2`).
    pub fn aligned(&self) -> &[Point2] {
        &self.aligned
    }

    /// Brings `current` to length N and the desired orientation into `self.work`.
    fn prepare(&mut self, current: &[Point2]) -> Result<(), LawError> {
        let n = self.len();
        // Finite, N ≥ 8 and a non-zero area (a constant or collinear contour has no
        // correspondence to find).
        let area = validate(current, "current")?;
        let area = if current.len() == n {
            self.work.copy_from_slice(current);
            area
        } else {
            resample_into(current, &mut self.work)?;
            signed_area(&self.work)
        };
        self.reversed = area.signum() != self.desired_orientation && area != 0.0;
        if self.reversed {
            reverse_keep_first(&mut self.work);
        }
        Ok(())
    }

    /// Aligns `current` (any length ≥ 8, any start and orientation) into
    /// [`aligned`](Self::aligned); returns the shift estimate.
    pub fn align(&mut self, current: &[Point2]) -> Result<ShiftEstimate, LawError> {
        let n = self.len();
        self.prepare(current)?;
        // `work` is a copy of the checked `current` (maybe reversed), or a resampling
        // of it: only the latter needs the estimator's own finiteness check.
        let est = if current.len() == n {
            self.estimator.estimate_prechecked(&self.work)?
        } else {
            self.estimator.estimate(&self.work)?
        };
        self.last = Some(est);
        let s = est.shift;
        self.interpolated = self.subsample && est.offset != s as f64;
        if self.interpolated {
            to_complex(&self.work, &mut self.spec);
            self.fft.forward(&mut self.spec);
            apply_shift_ramp(&mut self.spec, est.offset);
            self.fft.inverse(&mut self.spec);
            let inv = 1.0 / n as f64;
            for (a, z) in self.aligned.iter_mut().zip(&self.spec) {
                *a = [z.re * inv, z.im * inv];
            }
        } else {
            // aligned[m] = work[(m + s) mod N], as two contiguous copies
            self.aligned[..n - s].copy_from_slice(&self.work[s..]);
            self.aligned[n - s..].copy_from_slice(&self.work[..s]);
        }
        Ok(est)
    }
}

/// Settings of [`CorrespondenceFreeIbvs`] (`..Default::default()`: the affine
/// shift search, integer alignment).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrespondenceFreeOptions {
    /// Gain, interaction, DOF mask and rcond of the IBVS on the aligned contour.
    pub servo: ServoOptions,
    /// The shift search.
    pub shift_method: ShiftMethod,
    /// Align by the sub-sample offset (band-limited interpolation) instead of the integer shift.
    pub subsample: bool,
}

impl Default for CorrespondenceFreeOptions {
    fn default() -> Self {
        Self {
            servo: ServoOptions::default(),
            shift_method: ShiftMethod::Affine,
            subsample: false,
        }
    }
}

/// IBVS on a contour aligned by the Fourier-domain shift search.
///
/// Shapes: `N` desired points, current `(M, 2)` with `M ≥ 8`; the IBVS runs on
/// `2N` interleaved coordinates (`L` of shape `2N × 6`). The adaptive gain's
/// error size is the RMS point error after alignment.
#[derive(Debug, Clone)]
pub struct CorrespondenceFreeIbvs {
    aligner: ShiftAligner,
    ibvs: Ibvs,
    aligned_depth: Vec<f64>,
}

impl CorrespondenceFreeIbvs {
    /// A law servoing to `desired` (validated contour) at depths `depth`.
    pub fn new(
        desired: &[Point2],
        depth: Depths,
        opts: CorrespondenceFreeOptions,
    ) -> Result<Self, LawError> {
        validate(desired, "desired")?;
        // the aligner and the IBVS law: measured at 672–775 bytes per point by
        // `tests/memory_budget.rs`
        crate::memory::reserve_points("desired", desired.len(), 1000)?;
        let aligner = ShiftAligner::new(desired, opts.shift_method, opts.subsample)?;
        let n = desired.len();
        Ok(Self {
            aligner,
            ibvs: Ibvs::new(desired, depth, opts.servo)?,
            aligned_depth: vec![0.0; n],
        })
    }

    /// The wrapped IBVS law.
    pub fn ibvs(&self) -> &Ibvs {
        &self.ibvs
    }

    /// Mutable access to the wrapped IBVS law.
    pub fn ibvs_mut(&mut self) -> &mut Ibvs {
        &mut self.ibvs
    }

    /// The alignment.
    pub fn aligner(&self) -> &ShiftAligner {
        &self.aligner
    }

    /// Number of points `N` of the desired contour.
    pub fn len(&self) -> usize {
        self.ibvs.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.ibvs.is_empty()
    }

    /// RMS point error of the last call after alignment (normalized units).
    pub fn error_rms(&self) -> f64 {
        self.ibvs.error_rms()
    }

    /// The shift estimate of the last call.
    pub fn last_shift(&self) -> Option<ShiftEstimate> {
        self.aligner.last_shift()
    }

    /// Whether the last current contour had to be reversed to match the desired orientation.
    pub fn reversed(&self) -> bool {
        self.aligner.reversed()
    }

    /// The aligned current contour of the last call (`N × 2`).
    pub fn aligned(&self) -> &[Point2] {
        self.aligner.aligned()
    }

    /// The velocity screw for `current` (any length ≥ 8, any starting point).
    ///
    /// `current_depth` (the current points' depths, for `current`/`mean`
    /// interaction) must be a scalar if `current` needs resampling.
    pub fn velocity(
        &mut self,
        current: &[Point2],
        current_depth: Option<&Depths>,
    ) -> Result<Twist, LawError> {
        let n = self.ibvs.len();
        if let Some(Depths::PerPoint(_)) = current_depth {
            if current.len() != n {
                return Err(LawError::DepthAfterResample {
                    got: current.len(),
                    expected: n,
                });
            }
            current_depth.map(|d| d.check(current.len())).transpose()?;
        }
        let est = self.aligner.align(current)?;
        let s = est.shift;
        let reversed = self.aligner.reversed();
        let depth = match current_depth {
            Some(Depths::PerPoint(v)) => {
                for m in 0..n {
                    let j = if reversed {
                        (n - (m + s) % n) % n
                    } else {
                        (m + s) % n
                    };
                    self.aligned_depth[m] = v[j];
                }
                Some(Depths::PerPoint(std::mem::take(&mut self.aligned_depth)))
            }
            Some(Depths::Uniform(z)) => Some(Depths::Uniform(*z)),
            None => None,
        };
        // An integer roll of the checked `work` is finite; a band-limited interpolation
        // is checked again.
        let aligned = self.aligner.aligned();
        let out = if self.aligner.interpolated() {
            self.ibvs.velocity(aligned, depth.as_ref())
        } else {
            self.ibvs.velocity_prechecked(aligned, depth.as_ref())
        };
        if let Some(Depths::PerPoint(v)) = depth {
            self.aligned_depth = v;
        }
        out
    }
}

servo_law!(CorrespondenceFreeIbvs => ibvs.servo);
