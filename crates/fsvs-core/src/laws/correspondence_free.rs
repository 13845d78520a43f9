//! Correspondence-free IBVS (paper §3.1, Algorithm 1).
//!
//! Every call: bring the current contour to the desired length (arc-length
//! resampling) and orientation, estimate the cyclic shift `s` in the Fourier
//! domain ([`ShiftEstimator`]), align (`aligned[m] = current[(m + s) mod N]`,
//! or the band-limited sub-sample shift by `s + δ`), then run IBVS on the
//! aligned contour. No point correspondences are given.

use num_complex::Complex64;

use super::{InteractionMode, LawError};
use crate::contour::{check_points, mean, resample_into, reverse_keep_first, validate};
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
        check_points(current, "current")?;
        if current.len() == n {
            self.work.copy_from_slice(current);
        } else {
            resample_into(current, &mut self.work)?;
        }
        let area = shoelace(&self.work);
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

/// [`crate::contour::signed_area`] with the same arithmetic in the same order
/// (bit-identical), without its per-point `(i + 1) % n`: the closing segment
/// `p_{N−1} → p_0` is handled after the loop. Called once per control step.
fn shoelace(points: &[Point2]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    let m = mean(points);
    let term =
        |a: &Point2, b: &Point2| (a[0] - m[0]) * (b[1] - m[1]) - (b[0] - m[0]) * (a[1] - m[1]);
    let mut twice = 0.0;
    for w in points.windows(2) {
        twice += term(&w[0], &w[1]);
    }
    if let (Some(last), Some(first)) = (points.last(), points.first()) {
        twice += term(last, first);
    }
    0.5 * twice
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contour::signed_area;

    #[test]
    fn shoelace_is_signed_area_bit_for_bit() {
        for n in [3usize, 8, 13, 64, 257] {
            let p: Vec<Point2> = (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / n as f64;
                    let r = 1.0 + 0.3 * (3.0 * t).cos() + 0.1 * (7.0 * t).sin();
                    [3.0 + r * t.cos(), -2.0 + 0.7 * r * t.sin()]
                })
                .collect();
            assert_eq!(shoelace(&p).to_bits(), signed_area(&p).to_bits(), "n = {n}");
            let mut q = p.clone();
            q.reverse();
            assert_eq!(shoelace(&q).to_bits(), signed_area(&q).to_bits(), "n = {n}");
        }
        assert_eq!(shoelace(&[[0.0, 0.0], [1.0, 0.0]]), 0.0);
    }
}
