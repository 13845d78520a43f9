//! Image-moment servoing for planar objects (Tahri & Chaumette 2005).

use nalgebra::{DMatrix, Matrix6, Vector6};

use super::servo::servo_law;
use super::{check_twist, InteractionMode, LawError, Servo, ServoOptions};
use crate::moments::{alpha_error, default_features, moment_features, MomentFeatures, Plane};
use crate::{Point2, Twist};

/// Settings of [`MomentsServo`] (`..Default::default()`: the goal plane parallel
/// to the image, the default invariants of the goal region).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MomentsOptions {
    /// Gain, interaction, DOF mask and rcond.
    pub servo: ServoOptions,
    /// The goal object plane `1/Z = A·x + B·y + C` (default: parallel at the goal depth).
    pub desired_plane: Option<Plane>,
    /// The two out-of-plane invariants (indices into [`crate::moments::INVARIANT_NAMES`]).
    pub invariants: Option<[usize; 2]>,
}

/// Moment-based IBVS: `v = −λ·L̂⁺·(s − s*)` with `s = (x_n, y_n, a_n, c_i, c_j, α)`.
///
/// The features come from the region the contour bounds (see
/// [`crate::moments`]), so the law needs no point correspondence: the current
/// contour may start anywhere, run either way and have any number of points.
/// `L̂` is `L_s*` at the goal with the goal plane (`desired`, constant; its
/// pseudo-inverse is computed once), `L_s` at the current image with the
/// current plane (`current`, the plane must be given), or their mean. The
/// α error is in `(−π, π]`, its π ambiguity resolved by the third-order
/// moments ([`alpha_error`]). Units: `x_n, y_n, a_n` in metres,
/// `r₁, r₂` unitless, `α` in radians; velocity in m/s and rad/s. Shapes: `s`,
/// `e` of length 6, `L_s` of shape `6 × 6`. The adaptive gain's error size is
/// the RMS feature error `sqrt(‖e‖²/6)` (mixed units).
#[derive(Debug, Clone)]
pub struct MomentsServo {
    desired: MomentFeatures,
    desired_plane: Plane,
    desired_area: f64,
    desired_depth: f64,
    servo: Servo,
    pinv_desired: Option<Matrix6<f64>>,
    current: Option<MomentFeatures>,
    error: [f64; 6],
}

impl MomentsServo {
    /// A law servoing to the region bounded by `desired` (≥ 3 normalized points),
    /// seen with the object plane at depth `desired_depth` (metres) parallel to
    /// the image, or on `opts.desired_plane` when given (`1/Z = A·x + B·y + C`).
    /// `opts.invariants`: the two out-of-plane features (indices into
    /// [`crate::moments::INVARIANT_NAMES`]); default and the α frequency:
    /// [`default_features`] of the goal contour (`c30, c21`; `sx, sy` for a
    /// centrally symmetric region; `ux, uy` and `α` from `C_f0` for an n-fold one).
    pub fn new(
        desired: &[Point2],
        desired_depth: f64,
        opts: MomentsOptions,
    ) -> Result<Self, LawError> {
        let mut servo = Servo::new(&opts.servo)?;
        let plane = match opts.desired_plane {
            Some(p) => p,
            None => Plane::parallel(desired_depth)?,
        };
        let area = crate::moments::polygon_area(desired)?;
        let (default_pair, alpha_frequency) = default_features(desired)?;
        let invariants = opts.invariants.unwrap_or(default_pair);
        let feats = moment_features(
            desired,
            &plane,
            area,
            desired_depth,
            invariants,
            alpha_frequency,
        )?;
        servo.set_desired(DMatrix::from_column_slice(
            6,
            6,
            feats.interaction.as_slice(),
        ))?;
        let pinv_desired = servo
            .pinv_desired()
            .map(|p| Matrix6::from_column_slice(p.as_slice()));
        Ok(Self {
            desired: feats,
            desired_plane: plane,
            desired_area: area,
            desired_depth,
            servo,
            pinv_desired,
            current: None,
            error: [0.0; 6],
        })
    }

    /// The desired features `s*` and `L_s*`.
    pub fn desired(&self) -> &MomentFeatures {
        &self.desired
    }

    /// The current features of the last call.
    pub fn current(&self) -> Option<&MomentFeatures> {
        self.current.as_ref()
    }

    /// The error `s − s*` of the last call (α wrapped).
    pub fn error(&self) -> [f64; 6] {
        self.error
    }

    /// The interaction mode.
    pub fn mode(&self) -> InteractionMode {
        self.servo.interaction()
    }

    /// RMS of the feature error of the last call, `sqrt(‖e‖²/6)` (mixed units: m and rad).
    pub fn error_rms(&self) -> f64 {
        (self.error.iter().map(|x| x * x).sum::<f64>() / 6.0).sqrt()
    }

    /// The velocity screw for the `current` contour; `plane` is the current
    /// object plane (needed by the `current` and `mean` interaction; the
    /// `desired` interaction ignores it).
    pub fn velocity(
        &mut self,
        current: &[Point2],
        plane: Option<&Plane>,
    ) -> Result<Twist, LawError> {
        let mode = self.servo.interaction();
        let needs_plane = mode != InteractionMode::Desired;
        let plane = match (plane, needs_plane) {
            (Some(p), _) => *p,
            (None, false) => self.desired_plane,
            (None, true) => {
                return Err(LawError::MissingInput(
                    "the current and mean interaction of the moment law need the current \
                     object plane (A, B, C)",
                ))
            }
        };
        let feats = moment_features(
            current,
            &plane,
            self.desired_area,
            self.desired_depth,
            self.desired.invariants,
            self.desired.alpha_frequency,
        )?;
        for k in 0..6 {
            self.error[k] = feats.values[k] - self.desired.values[k];
        }
        self.error[5] = alpha_error(&feats, &self.desired);
        self.current = Some(feats);
        let e = Vector6::from_column_slice(&self.error);
        let error = self.error;
        let lambda = self
            .servo
            .lambda(|| (error.iter().map(|x| x * x).sum::<f64>() / 6.0).sqrt());
        let v = match mode {
            InteractionMode::Desired => {
                let p = self
                    .pinv_desired
                    .as_ref()
                    .ok_or(LawError::NonFinite("missing pseudo-inverse"))?;
                let x = p * e * (-lambda);
                [x[0], x[1], x[2], x[3], x[4], x[5]]
            }
            InteractionMode::Current | InteractionMode::Mean => {
                let l: Matrix6<f64> = if mode == InteractionMode::Mean {
                    (feats.interaction + self.desired.interaction) * 0.5
                } else {
                    feats.interaction
                };
                // A 6 × 6 system whose rows have very different scales (metres,
                // unitless invariants, radians): the normal equations of
                // `masked_lstsq` would square its condition number, so solve by a
                // (stack-allocated) SVD of the masked matrix instead.
                let mut masked = l;
                for col in 0..6 {
                    if !self.servo.dof().is_active(col) {
                        masked.column_mut(col).fill(0.0);
                    }
                }
                let x = pinv6(&masked, self.servo.rcond())? * e * (-lambda);
                [x[0], x[1], x[2], x[3], x[4], x[5]]
            }
        };
        check_twist(&v, "moments")?;
        Ok(v)
    }
}

servo_law!(MomentsServo => servo);

/// Pseudo-inverse of a 6 × 6 matrix by SVD, singular values below `rcond·σ_max`
/// dropped (no heap allocation).
fn pinv6(m: &Matrix6<f64>, rcond: f64) -> Result<Matrix6<f64>, LawError> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(LawError::NonFinite("moment interaction matrix"));
    }
    let svd = nalgebra::SVD::try_new(*m, true, true, f64::EPSILON, 0)
        .ok_or(LawError::NonFinite("SVD of the moment interaction matrix"))?;
    let smax = svd.singular_values.max();
    svd.pseudo_inverse(rcond * smax)
        .map_err(|_| LawError::NonFinite("pseudo-inverse of the moment interaction matrix"))
}
