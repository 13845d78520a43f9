//! Correspondence-free IBVS (paper §3.1, Algorithm 1).
//!
//! Every call: bring the current contour to the desired length (arc-length
//! resampling) and orientation, estimate the cyclic shift `s` in the Fourier
//! domain ([`ShiftEstimator`]), align (`aligned[m] = current[(m + s) mod N]`,
//! or the band-limited sub-sample shift by `s + δ`), then run IBVS on the
//! aligned contour. No point correspondences are given.

use num_complex::Complex64;

use super::{InteractionMode, LawError};
use crate::contour::{resample_into, reverse_keep_first, signed_area, validate};
use crate::descriptors::{apply_shift_ramp, to_complex, FftPair};
use crate::interaction::{Depths, DofMask};
use crate::laws::Ibvs;
use crate::shift::{ShiftEstimate, ShiftEstimator, ShiftMethod};
use crate::{Point2, Twist};

/// IBVS on a contour aligned by the Fourier-domain shift search.
#[derive(Debug, Clone)]
pub struct CorrespondenceFreeIbvs {
    estimator: ShiftEstimator,
    ibvs: Ibvs,
    desired_orientation: f64,
    subsample: bool,
    fft: FftPair,
    spec: Vec<Complex64>,
    work: Vec<Point2>,
    aligned: Vec<Point2>,
    aligned_depth: Vec<f64>,
    last: Option<ShiftEstimate>,
    reversed: bool,
}

impl CorrespondenceFreeIbvs {
    /// A law servoing to `desired` (validated contour) at depths `depth`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        desired: &[Point2],
        depth: Depths,
        gain: f64,
        shift_method: ShiftMethod,
        mode: InteractionMode,
        dof: DofMask,
        subsample: bool,
        rcond: f64,
    ) -> Result<Self, LawError> {
        let area = validate(desired, "desired")?;
        let n = desired.len();
        Ok(Self {
            estimator: ShiftEstimator::new(desired, shift_method)?,
            ibvs: Ibvs::new(desired, depth, gain, mode, dof, rcond)?,
            desired_orientation: area.signum(),
            subsample,
            fft: FftPair::new(n),
            spec: vec![Complex64::new(0.0, 0.0); n],
            work: vec![[0.0; 2]; n],
            aligned: vec![[0.0; 2]; n],
            aligned_depth: vec![0.0; n],
            last: None,
            reversed: false,
        })
    }

    /// The wrapped IBVS law.
    pub fn ibvs(&self) -> &Ibvs {
        &self.ibvs
    }

    /// Mutable access to the wrapped IBVS law (gain).
    pub fn ibvs_mut(&mut self) -> &mut Ibvs {
        &mut self.ibvs
    }

    /// The shift estimate of the last call.
    pub fn last_shift(&self) -> Option<ShiftEstimate> {
        self.last
    }

    /// Whether the last current contour had to be reversed to match the desired orientation.
    pub fn reversed(&self) -> bool {
        self.reversed
    }

    /// The aligned current contour of the last call (`N × 2`).
    pub fn aligned(&self) -> &[Point2] {
        &self.aligned
    }

    /// Brings `current` to length N and the desired orientation into `self.work`.
    fn prepare(&mut self, current: &[Point2]) -> Result<(), LawError> {
        let n = self.ibvs.len();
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
        if let Some(Depths::PerPoint(v)) = current_depth {
            if current.len() != n {
                return Err(LawError::DepthAfterResample {
                    got: current.len(),
                    expected: n,
                });
            }
            current_depth.map(|d| d.check(current.len())).transpose()?;
            let _ = v;
        }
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
        if self.subsample && est.offset != s as f64 {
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
        let depth = match current_depth {
            Some(Depths::PerPoint(v)) => {
                for m in 0..n {
                    let j = if self.reversed {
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
        let aligned = std::mem::take(&mut self.aligned);
        // An integer roll of the checked `work` is finite; a band-limited interpolation
        // is checked again.
        let out = if self.subsample && est.offset != s as f64 {
            self.ibvs.velocity(&aligned, depth.as_ref())
        } else {
            self.ibvs.velocity_prechecked(&aligned, depth.as_ref())
        };
        self.aligned = aligned;
        if let Some(Depths::PerPoint(v)) = depth {
            self.aligned_depth = v;
        }
        out
    }
}
