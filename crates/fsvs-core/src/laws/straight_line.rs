//! Straight Cartesian paths by decoupling rotation and translation
//! (paper §3.2, Algorithm 2; 5-DOF as in the paper and a 6-DOF generalisation).
//!
//! Each call estimates `R̂ = dRc` from the contours, then
//!
//! * rotation: `ω = −λ_ω·θu(R̂)` (masked);
//! * translation:
//!   - `fourier` estimator: the current contour is de-rotated,
//!     `x_v = π(R̂·[x; 1])` (the view of a virtual camera at the current
//!     centre with the desired orientation), and IBVS with the translational
//!     columns `L_t` of `L(s*, Z*)` runs on it, expressed in the real camera
//!     frame: `v = argmin ‖L_t·R̂·v + λ_t·(x_v − s*)‖` over the active
//!     translations (`v = −λ_t·R̂ᵀ·L_t⁺·e_v` with all three);
//!   - `homography` estimator: the pose `cRd`, `ctd` from the alignment with the
//!     desired plane (fitted to the desired points and depths): with the
//!     registration, its pose fitted with the plane known
//!     ([`Aligner::pose`]); with a given or shifted correspondence, the DLT
//!     homography of the aligned contours decomposed. The camera centre
//!     `c_d = −R̂·ctd` (desired frame) is driven along the straight line:
//!     `v = −λ_t·R̂ᵀ·c_d`.
//!
//! For a fronto-parallel desired view the de-rotated error is exactly
//! `L_t·t·Z*/(Z* − t_z)`, so the camera centre moves on the straight segment.

use std::str::FromStr;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::servo::servo_law;
use super::{check_gain, check_twist, masked_lstsq, LawError, Servo, ServoOptions};
use crate::contour::validate;
use crate::correspondence::{fit_plane, Aligner, Correspondence};
use crate::geometry::{so3_log, warp_rotation_into};
use crate::interaction::{point_rows, Depths, DofMask};
use crate::rotation::{Axes, RotationEstimator, RotationModel, RotationOptions};
use crate::{Point2, Twist};

/// The peak working set of the constructor per desired point (bytes; measured at
/// 776–879 by `tests/memory_budget.rs`, prime N with rustfft's Bluestein plans).
const PEAK_BYTES_PER_POINT: usize = 1200;

/// How the straight-line servo estimates the rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotationSource {
    /// Fourier–Taylor least squares on the active rotation axes (the paper's method).
    Fourier,
    /// The pose from the plane homography with the known desired plane (global,
    /// 6-DOF; see [`Aligner::pose`]).
    Homography,
}

impl RotationSource {
    /// `auto` picks `homography` when rx, ry and rz are all active, else `fourier`.
    pub fn parse(s: &str, dof: &DofMask) -> Result<Self, LawError> {
        match s {
            "fourier" => Ok(RotationSource::Fourier),
            "homography" => Ok(RotationSource::Homography),
            "auto" => Ok(if (3..6).all(|i| dof.is_active(i)) {
                RotationSource::Homography
            } else {
                RotationSource::Fourier
            }),
            other => Err(LawError::UnknownEstimator(other.to_string())),
        }
    }
}

impl FromStr for RotationSource {
    type Err = LawError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        RotationSource::parse(s, &DofMask::all())
    }
}

/// Settings of [`StraightLineServo`] (`..Default::default()`: `λ_ω = λ_t`,
/// the homography, the registration, all frequencies, `servo.rcond = 1e-9`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightLineOptions {
    /// The translation gain λ_t (constant or adaptive), the DOF mask and the
    /// rcond of the translational least squares (the interaction is always
    /// `L_t(s*, Z*)`: `servo.interaction` is unused).
    pub servo: ServoOptions,
    /// The rotation gain λ_ω (1/s; default: the constant `servo.gain`).
    pub rotation_gain: Option<f64>,
    /// How the rotation is estimated.
    pub source: RotationSource,
    /// How the current contour is aligned with the desired one.
    pub correspondence: Correspondence,
    /// Limit the Fourier–Taylor fit to the lowest |k| (`None`: all).
    pub frequencies: Option<usize>,
}

impl Default for StraightLineOptions {
    fn default() -> Self {
        Self {
            servo: ServoOptions {
                rcond: 1e-9,
                ..ServoOptions::default()
            },
            rotation_gain: None,
            source: RotationSource::Homography,
            correspondence: Correspondence::default(),
            frequencies: None,
        }
    }
}

/// The decoupled straight-line servo.
///
/// Shapes: `N` desired points, `L_t` of shape `2N × 3`; `R̂` is `3 × 3`. The
/// adaptive gain (λ_t only; λ_ω stays constant) has the error size
/// [`error_rms`](Self::error_rms), the RMS aligned point error.
#[derive(Debug, Clone)]
pub struct StraightLineServo {
    n: usize,
    desired: Vec<Point2>,
    servo: Servo,
    rotation_gain: f64,
    source: RotationSource,
    rot: RotationEstimator,
    rot_opts: RotationOptions,
    aligner: Aligner,
    l_t: DMatrix<f64>,
    a_work: DMatrix<f64>,
    rhs: DVector<f64>,
    normal: Vector3<f64>,
    distance: f64,
    derotated: Vec<Point2>,
    rotation: Matrix3<f64>,
    error_sq: f64,
}

impl StraightLineServo {
    /// A servo to `desired` at depths `depth`.
    ///
    /// `opts.servo.gain` is the translation gain λ_t, `opts.rotation_gain` λ_ω (default λ_t);
    /// `opts.correspondence` says how the current contour is aligned with the desired
    /// one before each step (default: the registration, any number of points; see
    /// [`crate::correspondence`]); `opts.frequencies` limits the Fourier–Taylor fit to
    /// the lowest |k|.
    pub fn new(
        desired: &[Point2],
        depth: Depths,
        opts: StraightLineOptions,
    ) -> Result<Self, LawError> {
        let StraightLineOptions {
            servo,
            rotation_gain,
            source,
            correspondence,
            frequencies,
        } = opts;
        let dof = servo.dof;
        validate(desired, "desired")?;
        let n = desired.len();
        depth.check(n)?;
        crate::memory::reserve_points("desired", desired.len(), PEAK_BYTES_PER_POINT)?;
        check_gain("gain", servo.gain)?;
        let rotation_gain = check_gain("rotation_gain", rotation_gain.unwrap_or(servo.gain))?;
        let servo = Servo::new(&servo)?;
        let mut l_t = DMatrix::zeros(2 * n, 3);
        for (i, p) in desired.iter().enumerate() {
            let z = depth.at(i);
            let rows = point_rows(p[0], p[1], z);
            for r in 0..2 {
                for c in 0..3 {
                    l_t[(2 * i + r, c)] = rows[r][c];
                }
            }
        }
        let (normal, distance) = fit_plane(desired, &depth)?;
        let axes = Axes([dof.is_active(3), dof.is_active(4), dof.is_active(5)]);
        let rot_opts = RotationOptions {
            axes: if axes.count() == 0 {
                Axes([false, false, true])
            } else {
                axes
            },
            model: RotationModel::Scale,
            frequencies,
            max_iterations: 30,
            tolerance: 1e-9,
            initial: None,
            record_history: false,
        };
        let aligner = Aligner::new(desired, correspondence)?;
        Ok(Self {
            n,
            desired: desired.to_vec(),
            servo,
            rotation_gain,
            source,
            rot: {
                let mut r = RotationEstimator::new(desired)?;
                r.check_frequencies(frequencies)?;
                r
            },
            rot_opts,
            aligner,
            l_t,
            a_work: DMatrix::zeros(2 * n, 6),
            rhs: DVector::zeros(2 * n),
            normal,
            distance,
            derotated: vec![[0.0; 2]; n],
            rotation: Matrix3::identity(),
            error_sq: 0.0,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Rotation gain λ_ω.
    pub fn rotation_gain(&self) -> f64 {
        self.rotation_gain
    }

    /// Sets λ_ω.
    pub fn set_rotation_gain(&mut self, g: f64) -> Result<(), LawError> {
        self.rotation_gain = check_gain("rotation_gain", g)?;
        Ok(())
    }

    /// The rotation source in use.
    pub fn source(&self) -> RotationSource {
        self.source
    }

    /// The last rotation estimate `R̂ = dRc`.
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// The last estimated shift (0 when correspondences are given).
    pub fn shift(&self) -> usize {
        self.aligner.shift()
    }

    /// How the current contour is aligned.
    pub fn correspondence(&self) -> Correspondence {
        self.aligner.mode()
    }

    /// Registers the current contour onto `model`, a (denser) sampling of the
    /// desired outline, instead of the desired points ([`Aligner::set_model`]).
    pub fn set_registration_model(&mut self, model: &[Point2]) -> Result<(), LawError> {
        Ok(self.aligner.set_model(model)?)
    }

    /// The last aligned current contour (`N` points, in the desired listing).
    pub fn aligned(&self) -> &[Point2] {
        self.aligner.aligned()
    }

    /// RMS point error of the last call against the desired contour (aligned).
    pub fn error_rms(&self) -> f64 {
        (self.error_sq / self.n as f64).sqrt()
    }

    /// The velocity screw for `current`.
    pub fn velocity(&mut self, current: &[Point2]) -> Result<Twist, LawError> {
        // a failed alignment leaves the aligner as it was; a step that fails after it
        // reverts it, so a call that raises changes no getter
        self.aligner.align(current)?;
        let (error_sq, rotation, applied) =
            (self.error_sq, self.rotation, self.servo.applied_gain());
        let out = self.step();
        if out.is_err() {
            self.aligner.revert();
            self.error_sq = error_sq;
            self.rotation = rotation;
            self.servo.set_applied_gain(applied);
        }
        out
    }

    /// The law on the contour just aligned.
    fn step(&mut self) -> Result<Twist, LawError> {
        let n = self.n;
        let aligned = self.aligner.aligned();
        self.error_sq = aligned
            .iter()
            .zip(&self.desired)
            .map(|(a, d)| (a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2))
            .sum();
        let error_sq = self.error_sq;
        let lambda = self.servo.lambda(|| (error_sq / n as f64).sqrt());
        let dof = self.servo.dof();
        let mut v = [0.0; 6];
        match self.source {
            RotationSource::Fourier => {
                let aligned = self.aligner.aligned();
                let est = self.rot.estimate(aligned, &self.rot_opts)?;
                self.rotation = est.matrix;
                warp_rotation_into(aligned, &self.rotation, &mut self.derotated)?;
                // A = L_t·R̂ (2N×3), padded to 6 columns with the rotation columns masked out.
                let r = self.rotation;
                for row in 0..2 * n {
                    for c in 0..3 {
                        let mut s = 0.0;
                        for k in 0..3 {
                            s += self.l_t[(row, k)] * r[(k, c)];
                        }
                        self.a_work[(row, c)] = s;
                    }
                    for c in 3..6 {
                        self.a_work[(row, c)] = 0.0;
                    }
                }
                for (i, (p, d)) in self.derotated.iter().zip(&self.desired).enumerate() {
                    self.rhs[2 * i] = -lambda * (p[0] - d[0]);
                    self.rhs[2 * i + 1] = -lambda * (p[1] - d[1]);
                }
                let tmask = DofMask([
                    dof.is_active(0),
                    dof.is_active(1),
                    dof.is_active(2),
                    false,
                    false,
                    false,
                ]);
                if tmask.count() > 0 {
                    let x = masked_lstsq(&self.a_work, &self.rhs, &tmask, self.servo.rcond())?;
                    v[..3].copy_from_slice(&[x[0], x[1], x[2]]);
                }
            }
            RotationSource::Homography => {
                // cdMc: with the registration, fitted with the desired plane known
                let d_m_c = self.aligner.pose(&self.normal, self.distance)?;
                self.rotation = d_m_c.fixed_view::<3, 3>(0, 0).into_owned();
                // camera centre in the desired frame, then the velocity in the camera frame
                let centre: Vector3<f64> = d_m_c.fixed_view::<3, 1>(0, 3).into_owned();
                let vc = -(self.rotation.transpose() * centre) * lambda;
                for i in 0..3 {
                    v[i] = if dof.is_active(i) { vc[i] } else { 0.0 };
                }
            }
        }
        let theta = so3_log(&self.rotation);
        for i in 0..3 {
            v[3 + i] = if dof.is_active(3 + i) {
                -self.rotation_gain * theta[i]
            } else {
                0.0
            };
        }
        check_twist(&v, "straight-line servo")?;
        Ok(v)
    }
}

servo_law!(StraightLineServo => servo);
