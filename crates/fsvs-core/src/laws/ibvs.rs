//! Classic point IBVS: `e = s − s*`, `v = −λ·L̂⁺·e`.

use nalgebra::{DMatrix, DVector};

use super::servo::servo_law;
use super::{check_twist, InteractionMode, LawError, Servo, ServoOptions};
use crate::contour::{check_points_min, check_same_length, MIN_FEATURE_POINTS};
use crate::interaction::{fill_interaction, Depths};
use crate::{Point2, Twist};

/// The peak working set of the constructor per desired point (bytes; measured at
/// 384 by `tests/memory_budget.rs`, prime N with rustfft's Bluestein plans).
const PEAK_BYTES_PER_POINT: usize = 480;

/// Point IBVS with a chosen interaction matrix and DOF mask.
///
/// Shapes: `N` points, `e` and `s` of length `2N`, `L` of shape `2N × 6`,
/// `L̂⁺` of shape `6 × 2N`; depths in metres, velocity in m/s and rad/s.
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
    pub(super) servo: Servo,
    l_work: DMatrix<f64>,
    error: DVector<f64>,
    rhs: DVector<f64>,
}

impl Ibvs {
    /// A law servoing to `desired` (`N ≥ 3` finite points, [`MIN_FEATURE_POINTS`]:
    /// the classic four-point target works) at depths `depth` (metres). A
    /// rank-deficient interaction matrix (collinear points) is pseudo-inverted with
    /// its small singular values (below `rcond` of the largest) dropped.
    /// `opts`: gain, interaction, DOF mask and rcond ([`ServoOptions`]); the
    /// adaptive gain's error size is the RMS point error [`error_rms`](Self::error_rms).
    pub fn new(desired: &[Point2], depth: Depths, opts: ServoOptions) -> Result<Self, LawError> {
        check_points_min(desired, "desired", MIN_FEATURE_POINTS)?;
        depth.check(desired.len())?;
        crate::memory::reserve_points("desired", desired.len(), PEAK_BYTES_PER_POINT)?;
        let mut servo = Servo::new(&opts)?;
        let n = desired.len();
        let mut l_desired = DMatrix::zeros(2 * n, 6);
        fill_interaction(desired, &depth, &mut l_desired);
        servo.set_desired(l_desired)?;
        Ok(Self {
            desired: desired.to_vec(),
            desired_depth: depth,
            servo,
            l_work: DMatrix::zeros(2 * n, 6),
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

    /// The desired points.
    pub fn desired(&self) -> &[Point2] {
        &self.desired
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
        let lambda = self.servo.lambda(|| (error.norm_squared() / n).sqrt());
        let v = match self.servo.interaction() {
            InteractionMode::Desired => self.servo.apply_desired(&self.error, -lambda)?,
            InteractionMode::Current | InteractionMode::Mean => {
                let depth = current_depth.unwrap_or(&self.desired_depth);
                fill_interaction(current, depth, &mut self.l_work);
                self.rhs.copy_from(&self.error);
                self.rhs *= -lambda;
                self.servo.solve(&mut self.l_work, &self.rhs)?
            }
        };
        check_twist(&v, "IBVS")?;
        Ok(v)
    }
}

servo_law!(Ibvs => servo);
