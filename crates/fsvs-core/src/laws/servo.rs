//! The servo base every law plugs into (in the spirit of ViSP's `vpServo`).
//!
//! A law computes a feature error `e` (`m` values) and, for the `current` and
//! `mean` interaction, a feature Jacobian `L` (`m × 6`); the [`Servo`] holds
//! what every law shares:
//!
//! * the gain `λ` (1/s): a constant or an [`AdaptiveGain`] of the error size,
//!   and the `λ` applied by the last call ([`Servo::applied_gain`]);
//! * the interaction mode ([`InteractionMode`]): `L(s*)`, `L(s)` or `½(L(s) + L(s*))`;
//! * the DOF mask ([`DofMask`]): inactive DOF get zero velocity;
//! * `rcond`, the relative singular-value threshold of the pseudo-inverse;
//! * the desired pseudo-inverse `P = L(s*)⁺` (`6 × m`, computed once for the
//!   `desired` interaction) and the masked least squares
//!   `v = argmin ‖L·v − b‖` over the active DOF for the others.
//!
//! The control law is then `v = −λ·L̂⁺·e` (m/s, rad/s, camera frame).

use nalgebra::{DMatrix, DVector};

use super::gain::Gain;
use super::{apply_pinv, masked_lstsq, masked_pinv, AdaptiveGain, InteractionMode, LawError};
use crate::interaction::{check_rcond, DofMask};
use crate::Twist;

/// Settings shared by every law (`ServoOptions { gain: 0.2, ..Default::default() }`).
///
/// Defaults: `gain = 0.5` 1/s, no adaptive schedule, `desired` interaction,
/// all six DOF, `rcond = 1e-6`. A law ignores the settings it has no use for
/// (documented on the law: PBVS has no interaction matrix, for instance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoOptions {
    /// The constant gain λ (1/s; positive, finite).
    pub gain: f64,
    /// An adaptive gain schedule `λ(x)` of the law's error size `x`; it replaces `gain`.
    pub adaptive: Option<AdaptiveGain>,
    /// Which interaction matrix the law inverts.
    pub interaction: InteractionMode,
    /// The actuated DOF among `(tx, ty, tz, rx, ry, rz)`.
    pub dof: DofMask,
    /// Relative singular-value threshold of the pseudo-inverse (`0 < rcond < 1`).
    pub rcond: f64,
}

impl Default for ServoOptions {
    fn default() -> Self {
        Self {
            gain: 0.5,
            adaptive: None,
            interaction: InteractionMode::Desired,
            dof: DofMask::all(),
            rcond: 1e-6,
        }
    }
}

/// The servo shared by every law: gain, interaction mode, DOF mask, rcond and
/// the desired pseudo-inverse.
#[derive(Debug, Clone)]
pub struct Servo {
    gain: Gain,
    mode: InteractionMode,
    dof: DofMask,
    rcond: f64,
    l_desired: Option<DMatrix<f64>>,
    pinv_desired: Option<DMatrix<f64>>,
}

impl Servo {
    /// A servo with the settings `opts`: checks the gain (positive, finite; an
    /// error names `gain`) and `rcond` (`0 < rcond < 1`).
    pub fn new(opts: &ServoOptions) -> Result<Self, LawError> {
        let mut gain = Gain::new(opts.gain)?;
        check_rcond(opts.rcond)?;
        gain.set_adaptive(opts.adaptive);
        Ok(Self {
            gain,
            mode: opts.interaction,
            dof: opts.dof,
            rcond: opts.rcond,
            l_desired: None,
            pinv_desired: None,
        })
    }

    /// Sets the desired interaction matrix `L(s*)` (`m × 6`): with the
    /// `desired` interaction its masked pseudo-inverse `P` (`6 × m`: the rows of
    /// inactive DOF zero, the active block `pinv(L[:, active])` by SVD with the
    /// singular values below `rcond·σ_max` dropped) is computed here, once.
    pub(crate) fn set_desired(&mut self, l_desired: DMatrix<f64>) -> Result<(), LawError> {
        self.pinv_desired = match self.mode {
            InteractionMode::Desired => Some(masked_pinv(&l_desired, &self.dof, self.rcond)?),
            _ => None,
        };
        self.l_desired = Some(l_desired);
        Ok(())
    }

    /// The constant gain λ (1/s).
    pub fn gain(&self) -> f64 {
        self.gain.constant()
    }

    /// Sets the constant gain λ (positive, finite).
    pub fn set_gain(&mut self, gain: f64) -> Result<(), LawError> {
        self.gain.set_constant(gain)
    }

    /// The adaptive gain schedule, if any (it replaces the constant gain).
    pub fn adaptive_gain(&self) -> Option<AdaptiveGain> {
        self.gain.adaptive()
    }

    /// Sets (or, with `None`, removes) the adaptive gain schedule.
    pub fn set_adaptive_gain(&mut self, schedule: Option<AdaptiveGain>) {
        self.gain.set_adaptive(schedule);
    }

    /// The gain λ used by the last velocity call (1/s; the constant gain before any call).
    pub fn applied_gain(&self) -> f64 {
        self.gain.applied()
    }

    /// The interaction mode.
    pub fn interaction(&self) -> InteractionMode {
        self.mode
    }

    /// The DOF mask.
    pub fn dof(&self) -> DofMask {
        self.dof
    }

    /// The relative singular-value threshold.
    pub fn rcond(&self) -> f64 {
        self.rcond
    }

    /// The desired interaction matrix `L(s*)` (`m × 6`), once set.
    pub fn desired_interaction(&self) -> Option<&DMatrix<f64>> {
        self.l_desired.as_ref()
    }

    /// The pseudo-inverse `P = L(s*)⁺` (`6 × m`; `desired` interaction only).
    pub fn pinv_desired(&self) -> Option<&DMatrix<f64>> {
        self.pinv_desired.as_ref()
    }

    /// `λ` for a call: the schedule's value at the error size `size()` (evaluated
    /// only with a schedule), or the constant; remembered as the applied gain.
    pub(crate) fn lambda(&mut self, size: impl FnOnce() -> f64) -> f64 {
        self.gain.for_error(size)
    }

    /// Puts back the applied gain of an earlier call (a law's failed step changes nothing).
    pub(crate) fn set_applied_gain(&mut self, applied: f64) {
        self.gain.restore_applied(applied);
    }

    /// `scale·P·e` with the desired pseudo-inverse `P` (`6 × m`) and `e` (`m`).
    pub(crate) fn apply_desired(&self, e: &DVector<f64>, scale: f64) -> Result<Twist, LawError> {
        let p = self
            .pinv_desired
            .as_ref()
            .ok_or(LawError::NonFinite("missing pseudo-inverse"))?;
        Ok(apply_pinv(p, e, scale))
    }

    /// `v = argmin ‖L̂·v − b‖` over the active DOF (others 0) for the current
    /// Jacobian `l` (`m × 6`, overwritten by `½(l + L(s*))` for the `mean`
    /// interaction) and `b` (`m`, already `−λ·e`).
    pub(crate) fn solve(&self, l: &mut DMatrix<f64>, b: &DVector<f64>) -> Result<Twist, LawError> {
        if self.mode == InteractionMode::Mean {
            if let Some(ld) = &self.l_desired {
                *l += ld;
                *l *= 0.5;
            }
        }
        let x = masked_lstsq(l, b, &self.dof, self.rcond)?;
        Ok([x[0], x[1], x[2], x[3], x[4], x[5]])
    }
}

/// `impl ServoLaw for $law` with the servo at the field path `$($field).+`.
macro_rules! servo_law {
    ($law:ty => $($field:ident).+) => {
        impl $crate::laws::ServoLaw for $law {
            fn servo(&self) -> &$crate::laws::Servo {
                &self.$($field).+
            }
            fn servo_mut(&mut self) -> &mut $crate::laws::Servo {
                &mut self.$($field).+
            }
        }
    };
}
pub(crate) use servo_law;

/// A control law plugged into a [`Servo`]: the shared settings through one
/// accessor, so that every law has the same gain API.
pub trait ServoLaw {
    /// The law's servo.
    fn servo(&self) -> &Servo;

    /// The law's servo, mutably.
    fn servo_mut(&mut self) -> &mut Servo;

    /// The constant gain λ (1/s).
    fn gain(&self) -> f64 {
        self.servo().gain()
    }

    /// Sets the constant gain λ (positive, finite).
    fn set_gain(&mut self, gain: f64) -> Result<(), LawError> {
        self.servo_mut().set_gain(gain)
    }

    /// The adaptive gain schedule, if any.
    fn adaptive_gain(&self) -> Option<AdaptiveGain> {
        self.servo().adaptive_gain()
    }

    /// Sets (or removes) the adaptive gain: each call then uses
    /// `λ = schedule.value(x)` with `x` the law's error size of that call.
    fn set_adaptive_gain(&mut self, schedule: Option<AdaptiveGain>) {
        self.servo_mut().set_adaptive_gain(schedule);
    }

    /// The gain λ used by the last velocity call (1/s).
    fn applied_gain(&self) -> f64 {
        self.servo().applied_gain()
    }

    /// The DOF mask.
    fn dof(&self) -> DofMask {
        self.servo().dof()
    }

    /// The interaction mode.
    fn interaction(&self) -> InteractionMode {
        self.servo().interaction()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::Depths;
    use crate::laws::{
        FourierIbvs, FourierOptions, Ibvs, MomentsOptions, MomentsServo, Pbvs, PbvsOptions,
    };

    fn ellipse(n: usize, scale: f64) -> Vec<crate::Point2> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                [
                    scale * (0.2 * t.cos() + 0.02 * (3.0 * t).cos()) + 0.01,
                    scale * 0.1 * t.sin(),
                ]
            })
            .collect()
    }

    #[test]
    fn options_default_and_checks_name_the_parameter() {
        let o = ServoOptions::default();
        assert_eq!(
            (o.gain, o.adaptive, o.interaction, o.dof, o.rcond),
            (0.5, None, InteractionMode::Desired, DofMask::all(), 1e-6)
        );
        let bad_gain = Servo::new(&ServoOptions { gain: -1.0, ..o });
        assert_eq!(bad_gain.err().and_then(|e| e.parameter()), Some("gain"));
        let bad_rcond = Servo::new(&ServoOptions { rcond: 2.0, ..o });
        assert_eq!(bad_rcond.err().and_then(|e| e.parameter()), Some("rcond"));
        let short = Ibvs::new(&ellipse(2, 1.0), Depths::Uniform(1.0), o);
        assert_eq!(short.err().and_then(|e| e.parameter()), Some("desired"));
        let depth = Ibvs::new(&ellipse(8, 1.0), Depths::Uniform(-1.0), o);
        assert_eq!(depth.err().and_then(|e| e.parameter()), Some("depth"));
        let dof = DofMask::from_names(&["tq".to_string()]).map_err(LawError::from);
        assert_eq!(dof.err().and_then(|e| e.parameter()), Some("dof"));
        let path = crate::laws::PathFollowingServo::new(
            &ellipse(16, 1.0),
            Depths::Uniform(1.0),
            &[],
            crate::laws::PathOptions {
                weight_bounds: Some((2.0, 3.0)),
                ..Default::default()
            },
        );
        assert_eq!(
            path.err().and_then(|e| e.parameter()),
            Some("weight_bounds")
        );
        assert_eq!(LawError::NonFinite("IBVS").parameter(), None);
    }

    #[test]
    fn the_schedule_sets_the_applied_gain_of_every_kind_of_law() -> Result<(), LawError> {
        let d = ellipse(64, 1.0);
        let c = ellipse(64, 1.05);
        let schedule = AdaptiveGain::new(0.1, 0.9, 5.0)?;
        let opts = ServoOptions {
            adaptive: Some(schedule),
            ..ServoOptions::default()
        };
        let mut ibvs = Ibvs::new(&d, Depths::Uniform(1.0), opts)?;
        assert_eq!(ibvs.applied_gain(), 0.5);
        ibvs.velocity(&c, None)?;
        assert_eq!(ibvs.applied_gain(), schedule.value(ibvs.error_rms()));
        let mut fourier = FourierIbvs::new(
            &d,
            Depths::Uniform(1.0),
            FourierOptions {
                servo: opts,
                ..FourierOptions::default()
            },
        )?;
        fourier.velocity(&c, None)?;
        // all frequencies: the Fourier RMS is the point RMS (Parseval)
        assert!((fourier.applied_gain() - ibvs.applied_gain()).abs() < 1e-12);
        let mut moments = MomentsServo::new(
            &d,
            1.0,
            MomentsOptions {
                servo: opts,
                ..MomentsOptions::default()
            },
        )?;
        moments.velocity(&c, None)?;
        assert_eq!(moments.applied_gain(), schedule.value(moments.error_rms()));
        let mut pbvs = Pbvs::new(PbvsOptions {
            servo: opts,
            plane: None,
        })?;
        let pose = crate::geometry::pose_to_matrix(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
            .map_err(LawError::from)?;
        let v = pbvs.velocity(&pose)?;
        let lambda = schedule.value(0.1 / 6f64.sqrt());
        assert!((pbvs.applied_gain() - lambda).abs() < 1e-15);
        assert!((v[0] + lambda * 0.1).abs() < 1e-15, "{v:?}");
        // no schedule: the constant, bit for bit
        pbvs.set_adaptive_gain(None);
        pbvs.set_gain(0.25)?;
        let v = pbvs.velocity(&pose)?;
        assert_eq!((pbvs.applied_gain(), v[0]), (0.25, -(0.1 * 0.25)));
        Ok(())
    }
}
