//! Classic point IBVS: `e = s − s*`, `v = −λ·L̂⁺·e`.

use nalgebra::{DMatrix, DVector};

use super::{
    check_twist, masked_lstsq, masked_pinv, AdaptiveGain, Gain, InteractionMode, LawError,
};
use crate::contour::{check_points_min, check_same_length, MIN_FEATURE_POINTS};
use crate::interaction::{check_rcond, fill_interaction, Depths, DofMask};
use crate::{Point2, Twist};

/// Point IBVS with a chosen interaction matrix and DOF mask.
///
/// `s` and `s*` are stacked interleaved (`x₀, y₀, x₁, y₁, …`); `L̂` is
/// `L(s*, Z*)` (`desired`, pseudo-inverse computed once), `L(s, Z)` (`current`)
/// or their mean. The pseudo-inverse is by SVD with singular values below
/// `rcond·σ_max` zeroed (per-step solves use the 6×6 normal equations with an
/// SVD fallback). Inactive DOF get zero velocity.
#[derive(Debug, Clone)]
pub struct Ibvs {
    desired: Vec<Point2>,
    desired_depth: Depths,
    gain: Gain,
    mode: InteractionMode,
    dof: DofMask,
    rcond: f64,
    pinv_desired: Option<DMatrix<f64>>,
    l_desired: DMatrix<f64>,
    l_work: DMatrix<f64>,
    error: DVector<f64>,
    rhs: DVector<f64>,
}

impl Ibvs {
    /// A law servoing to `desired` (`N ≥ 3` finite points, [`MIN_FEATURE_POINTS`]:
    /// the classic four-point target works) at depths `depth` (metres). A
    /// rank-deficient interaction matrix (collinear points) is pseudo-inverted with
    /// its small singular values (below `rcond` of the largest) dropped.
    pub fn new(
        desired: &[Point2],
        depth: Depths,
        gain: f64,
        mode: InteractionMode,
        dof: DofMask,
        rcond: f64,
    ) -> Result<Self, LawError> {
        check_points_min(desired, "desired", MIN_FEATURE_POINTS)?;
        depth.check(desired.len())?;
        let gain = Gain::new(gain)?;
        check_rcond(rcond)?;
        let n = desired.len();
        let mut l_desired = DMatrix::zeros(2 * n, 6);
        fill_interaction(desired, &depth, &mut l_desired);
        let pinv_desired = match mode {
            InteractionMode::Desired => Some(masked_pinv(&l_desired, &dof, rcond)?),
            _ => None,
        };
        Ok(Self {
            desired: desired.to_vec(),
            desired_depth: depth,
            gain,
            mode,
            dof,
            rcond,
            pinv_desired,
            l_work: DMatrix::zeros(2 * n, 6),
            l_desired,
            error: DVector::zeros(2 * n),
            rhs: DVector::zeros(2 * n),
        })
    }

    /// Number of points `N`.
    pub fn len(&self) -> usize {
        self.desired.len()
    }

    /// Always false (a law has at least 3 points).
    pub fn is_empty(&self) -> bool {
        self.desired.is_empty()
    }

    /// The gain λ (1/s).
    pub fn gain(&self) -> f64 {
        self.gain.constant()
    }

    /// Sets the gain λ (positive, finite).
    pub fn set_gain(&mut self, gain: f64) -> Result<(), LawError> {
        self.gain.set_constant(gain)
    }

    /// The adaptive gain schedule, if any (it replaces the constant gain).
    pub fn adaptive_gain(&self) -> Option<AdaptiveGain> {
        self.gain.adaptive()
    }

    /// Sets (or, with `None`, removes) an adaptive gain: each call then uses
    /// `λ = schedule.value(rms)` with `rms` the RMS point error of that call.
    pub fn set_adaptive_gain(&mut self, schedule: Option<AdaptiveGain>) {
        self.gain.set_adaptive(schedule);
    }

    /// The gain λ used by the last velocity call (1/s; the constant gain before any call).
    pub fn applied_gain(&self) -> f64 {
        self.gain.applied()
    }

    /// The desired points.
    pub fn desired(&self) -> &[Point2] {
        &self.desired
    }

    /// The DOF mask.
    pub fn dof(&self) -> DofMask {
        self.dof
    }

    /// The last error `e = s − s*` (`2N`, interleaved).
    pub fn error(&self) -> &DVector<f64> {
        &self.error
    }

    /// RMS point error of the last call: `sqrt(‖e‖²/N)` (normalized units).
    pub fn error_rms(&self) -> f64 {
        (self.error.norm_squared() / self.len().max(1) as f64).sqrt()
    }

    /// The velocity screw for the `current` points (same order as `desired`).
    ///
    /// `current_depth` is the depth of the current points, used by the
    /// `current` and `mean` interaction (default: the desired depths).
    pub fn velocity(
        &mut self,
        current: &[Point2],
        current_depth: Option<&Depths>,
    ) -> Result<Twist, LawError> {
        check_same_length(current, "current", &self.desired, "desired")?;
        check_points_min(current, "current", MIN_FEATURE_POINTS)?;
        self.velocity_prechecked(current, current_depth)
    }

    /// [`velocity`](Self::velocity) for points the caller has already checked
    /// (`check_points`): skips the second finiteness pass (a non-finite point
    /// still fails, as a non-finite velocity).
    pub(crate) fn velocity_prechecked(
        &mut self,
        current: &[Point2],
        current_depth: Option<&Depths>,
    ) -> Result<Twist, LawError> {
        check_same_length(current, "current", &self.desired, "desired")?;
        if let Some(z) = current_depth {
            z.check(current.len())?;
        }
        for ((e, c), d) in self
            .error
            .as_mut_slice()
            .chunks_exact_mut(2)
            .zip(current)
            .zip(&self.desired)
        {
            e[0] = c[0] - d[0];
            e[1] = c[1] - d[1];
        }
        // the RMS (an O(N) norm) only when a schedule asks for it; same formula as
        // `error_rms`
        let n = self.desired.len().max(1) as f64;
        let error = &self.error;
        let lambda = self.gain.for_error(|| (error.norm_squared() / n).sqrt());
        let v = match self.mode {
            InteractionMode::Desired => {
                let p = self
                    .pinv_desired
                    .as_ref()
                    .ok_or(LawError::NonFinite("missing pseudo-inverse"))?;
                super::apply_pinv(p, &self.error, -lambda)
            }
            InteractionMode::Current | InteractionMode::Mean => {
                let depth = current_depth.unwrap_or(&self.desired_depth);
                fill_interaction(current, depth, &mut self.l_work);
                if self.mode == InteractionMode::Mean {
                    self.l_work += &self.l_desired;
                    self.l_work *= 0.5;
                }
                self.rhs.copy_from(&self.error);
                self.rhs *= -lambda;
                let x = masked_lstsq(&self.l_work, &self.rhs, &self.dof, self.rcond)?;
                [x[0], x[1], x[2], x[3], x[4], x[5]]
            }
        };
        check_twist(&v, "IBVS")?;
        Ok(v)
    }
}
