//! Position-based visual servoing (PBVS) with the camera centre on a straight line.

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::servo::servo_law;
use super::{check_twist, LawError, Servo, ServoOptions};
use crate::correspondence::{Aligner, Correspondence};
use crate::geometry::{
    check_pose, estimate_homography, homography_pose, so3_log, split, GeometryError,
};
use crate::{Point2, Twist};

/// PBVS on `e = (c*t_c, θu(c*R_c))`: `v = −λ·c*R_cᵀ·c*t_c`, `ω = −λ·θu`.
///
/// `c*M_c` is the current camera pose in the desired camera frame. With this
/// law the camera centre moves on the straight line to the goal
/// (`d(c*t_c)/dt = −λ·c*t_c`) and the rotation follows the geodesic; the
/// image is not controlled (the target may leave the view). Inactive DOF get
/// zero velocity (the decoupled law has no coupling to redistribute).
/// Units: metres, radians, m/s, rad/s.
///
/// The pose comes from outside (a simulator, a tracker) through
/// [`velocity`](Self::velocity), from the contour alone through
/// [`velocity_from_contour`](Self::velocity_from_contour) (registration, no
/// correspondence), or from corresponded points through
/// [`velocity_from_points`](Self::velocity_from_points): the homography
/// between corresponded current and desired points, decomposed with the
/// object plane known in the desired frame (`nᵀ·P = d`).
///
/// Of the [`ServoOptions`], PBVS uses the gain (constant or adaptive, the
/// error size being `‖e‖/√6` with `e = (c*t_c, θu)`, metres and radians) and the
/// DOF mask; it has no interaction matrix (interaction and rcond, checked, are unused).
#[derive(Debug, Clone)]
pub struct Pbvs {
    servo: Servo,
    plane: Option<(Vector3<f64>, f64)>,
    aligner: Option<Aligner>,
    pose: Matrix4<f64>,
}

/// Settings of [`Pbvs`] (`PbvsOptions { plane: Some((n, d)), ..Default::default() }`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PbvsOptions {
    /// Gain and DOF mask.
    pub servo: ServoOptions,
    /// (unit normal, distance in metres) of the object plane in the desired
    /// camera frame, needed by `velocity_from_points` and `velocity_from_contour`.
    pub plane: Option<(Vector3<f64>, f64)>,
}

impl Pbvs {
    /// A PBVS law with the settings `opts`.
    pub fn new(opts: PbvsOptions) -> Result<Self, LawError> {
        let servo = Servo::new(&opts.servo)?;
        let plane = opts.plane;
        if let Some((n, d)) = plane {
            if !(n.iter().all(|v| v.is_finite()) && n.norm() > 0.0 && d.is_finite() && d > 0.0) {
                return Err(LawError::Geometry(GeometryError::Homography(
                    "the desired plane needs a finite non-zero normal and a positive distance"
                        .into(),
                )));
            }
        }
        Ok(Self {
            servo,
            plane: plane.map(|(n, d)| (n / n.norm(), d)),
            aligner: None,
            pose: Matrix4::identity(),
        })
    }

    /// The desired contour for [`velocity_from_contour`](Self::velocity_from_contour)
    /// and how the current contour is aligned with it (default: the registration).
    pub fn set_desired_contour(
        &mut self,
        desired: &[Point2],
        correspondence: Correspondence,
    ) -> Result<(), LawError> {
        self.aligner = Some(Aligner::new(desired, correspondence)?);
        Ok(())
    }

    /// The velocity from the current contour alone: the pose `cdMc` from the
    /// alignment with the desired contour (the registration's homography by
    /// default, no correspondence) and the desired plane.
    pub fn velocity_from_contour(&mut self, current: &[Point2]) -> Result<Twist, LawError> {
        let (n, d) = self.plane.ok_or(LawError::MissingInput(
            "velocity_from_contour needs the object plane in the desired frame (plane=...)",
        ))?;
        let aligner = self.aligner.as_mut().ok_or(LawError::MissingInput(
            "velocity_from_contour needs the desired contour (desired=...)",
        ))?;
        aligner.align(current)?;
        let pose = aligner.pose(&n, d);
        let out = self.transaction(|law| {
            law.pose = pose?;
            let (r, t) = split(&law.pose);
            law.law(&r, &t)
        });
        if out.is_err() {
            // the alignment succeeded: a call that raises changes no getter
            if let Some(a) = self.aligner.as_mut() {
                a.revert();
            }
        }
        out
    }

    /// Runs `step`, putting back the pose and the applied gain if it fails (a call
    /// that raises changes no getter).
    fn transaction(
        &mut self,
        step: impl FnOnce(&mut Self) -> Result<Twist, LawError>,
    ) -> Result<Twist, LawError> {
        let (pose, applied) = (self.pose, self.servo.applied_gain());
        let out = step(self);
        if out.is_err() {
            self.pose = pose;
            self.servo.set_applied_gain(applied);
        }
        out
    }

    /// The last shift of the contour alignment (0 before the first call or
    /// without a desired contour).
    pub fn shift(&self) -> usize {
        self.aligner.as_ref().map_or(0, Aligner::shift)
    }

    /// The pose `c*M_c` used by the last call.
    pub fn pose(&self) -> &Matrix4<f64> {
        &self.pose
    }

    /// The velocity for the camera pose `cdMc` (4 × 4, desired frame).
    pub fn velocity(&mut self, cd_m_c: &Matrix4<f64>) -> Result<Twist, LawError> {
        check_pose(cd_m_c, "cdMc")?;
        self.transaction(|law| {
            law.pose = *cd_m_c;
            let (r, t) = split(cd_m_c);
            law.law(&r, &t)
        })
    }

    /// The velocity from corresponded `current` and `desired` points (normalized,
    /// same order, ≥ 4, not collinear) through the plane homography.
    pub fn velocity_from_points(
        &mut self,
        current: &[Point2],
        desired: &[Point2],
    ) -> Result<Twist, LawError> {
        let (n, d) = self.plane.ok_or_else(|| {
            LawError::Geometry(GeometryError::Homography(
                "velocity_from_points needs the object plane in the desired frame".into(),
            ))
        })?;
        let pose = homography_pose(&estimate_homography(current, desired)?, &n, d)?;
        self.transaction(|law| {
            law.pose = pose;
            let (r, t) = split(&law.pose);
            law.law(&r, &t)
        })
    }

    fn law(&mut self, r: &Matrix3<f64>, t: &Vector3<f64>) -> Result<Twist, LawError> {
        let theta_u = so3_log(r);
        let lambda = self
            .servo
            .lambda(|| ((t.norm_squared() + theta_u.norm_squared()) / 6.0).sqrt());
        let lin = -(r.transpose() * t) * lambda;
        let ang = -theta_u * lambda;
        let dof = self.servo.dof();
        let mut v = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
        for (k, x) in v.iter_mut().enumerate() {
            if !dof.0[k] {
                *x = 0.0;
            }
        }
        check_twist(&v, "PBVS")?;
        Ok(v)
    }
}

servo_law!(Pbvs => servo);
