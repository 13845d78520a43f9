//! Where the current contour's points come from: the alignment step that every
//! law needing a point correspondence (or a pose) runs before its error.
//!
//! A camera does not know which extracted point images which target point. The
//! laws that compare points one to one (the straight-line servo, path following,
//! PBVS from the contour) therefore align the current contour with the desired
//! one first, in one of three ways:
//!
//! * [`Correspondence::Registered`] (the default): the plane homography `H`
//!   between the two closed contours by [`ContourRegistration`], without any
//!   correspondence; the aligned contour is the image of each desired point under
//!   it, `a_m = π(H·[d_m; 1])`. From the second call on, the last `H` is the
//!   registration's prior ([`ContourRegistration::register_near`]), so that the
//!   twin of a symmetric shape is kept from frame to frame. The current contour may have any length, start
//!   and orientation (an extracted contour sampled by arc length). For projected
//!   points listed from another start, `a_m` is the corresponding current point
//!   to 1e-9.
//! * [`Correspondence::Shift`]: the cyclic shift of the Fourier shift search,
//!   `a_m = current[(m + s) mod N]` (same `N`; paper §3.1).
//! * [`Correspondence::Given`]: the caller guarantees that `current[m]` images
//!   the same target point as `desired[m]` (a simulator's true correspondence,
//!   or tracked markers). Named so because a camera does not provide it.
//!
//! The pose of the current camera in the desired frame follows from the same
//! alignment and the target plane in the desired frame ([`Aligner::pose`]):
//! with the registration, the pose fitted to the registration's residual with
//! the plane known ([`ContourRegistration::refine_pose`]); with a given or
//! shifted correspondence the DLT fit of the aligned points, decomposed
//! ([`decompose_homography`](crate::geometry::decompose_homography)).

use std::str::FromStr;

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::contour::{check_points, check_same_length, validate};
use crate::geometry::{estimate_homography, homography_pose, GeometryError};
use crate::interaction::Depths;
use crate::registration::{ContourRegistration, RegistrationError, RegistrationOptions};
use crate::shift::{ShiftEstimator, ShiftMethod};
use crate::Point2;

/// How the current contour is put in correspondence with the desired one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Correspondence {
    /// The points are already in correspondence (`current[m] ↔ desired[m]`):
    /// information a camera does not have (simulators, tracked markers).
    Given,
    /// The cyclic shift of the shift search (same number of points).
    Shift(ShiftMethod),
    /// The contour registration (any number of points; the default).
    Registered(RegistrationOptions),
}

impl Default for Correspondence {
    fn default() -> Self {
        Correspondence::Registered(RegistrationOptions::default())
    }
}

impl Correspondence {
    /// The name used by the bindings and scenario files: `"registration"`,
    /// `"shift"` or `"given"`.
    pub fn name(&self) -> &'static str {
        match self {
            Correspondence::Given => "given",
            Correspondence::Shift(_) => "shift",
            Correspondence::Registered(_) => "registration",
        }
    }
}

/// An unknown correspondence name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown correspondence {0:?}; expected \"registration\", \"shift\" or \"given\"")]
pub struct UnknownCorrespondence(pub String);

impl FromStr for Correspondence {
    type Err = UnknownCorrespondence;
    /// `"registration"` (default options), `"shift"` (affine shift search) or `"given"`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "registration" => Ok(Correspondence::default()),
            "shift" => Ok(Correspondence::Shift(ShiftMethod::Affine)),
            "given" => Ok(Correspondence::Given),
            other => Err(UnknownCorrespondence(other.to_string())),
        }
    }
}

#[derive(Debug, Clone)]
enum Stage {
    Given,
    Shift(Box<ShiftEstimator>),
    Registered(Box<ContourRegistration>),
}

/// The alignment step of a law: prepared once for a desired contour; after the
/// first call [`Aligner::align`] allocates nothing for current contours no
/// longer than those seen before.
#[derive(Debug, Clone)]
pub struct Aligner {
    mode: Correspondence,
    desired: Vec<Point2>,
    stage: Stage,
    aligned: Vec<Point2>,
    homography: Option<Matrix3<f64>>,
    shift: usize,
    /// The state before the last successful [`align`](Self::align), for
    /// [`revert`](Self::revert) (the buffers are swapped, never reallocated).
    previous: Vec<Point2>,
    previous_homography: Option<Matrix3<f64>>,
    previous_shift: usize,
}

impl Aligner {
    /// An aligner onto `desired` (validated: finite, `N ≥ 8`, not degenerate).
    pub fn new(desired: &[Point2], mode: Correspondence) -> Result<Self, RegistrationError> {
        validate(desired, "desired")?;
        let stage = match mode {
            Correspondence::Given => Stage::Given,
            Correspondence::Shift(m) => Stage::Shift(Box::new(ShiftEstimator::new(desired, m)?)),
            Correspondence::Registered(o) => {
                Stage::Registered(Box::new(ContourRegistration::new(desired, o)?))
            }
        };
        Ok(Self {
            mode,
            desired: desired.to_vec(),
            stage,
            aligned: desired.to_vec(),
            homography: None,
            shift: 0,
            previous: desired.to_vec(),
            previous_homography: None,
            previous_shift: 0,
        })
    }

    /// Registers onto `model` instead of the desired contour itself: another
    /// sampling of the same desired outline, typically denser (an extracted
    /// contour resampled to more points than the law uses). The homography of the
    /// model then maps the law's desired points, so the aligned contour keeps the
    /// desired contour's `N` points; `shift` then refers to the model's first
    /// point. Only for [`Correspondence::Registered`] (an error otherwise).
    ///
    /// Why: the registration's accuracy is that of the two samplings. From 640×480
    /// renders of 16 cm blobs at 1 m (tilt ≤ 30°), the pose from two 128-point
    /// contours was off by 1.1 mm median and 6.3 mm at most, from two 512-point
    /// contours by 0.19 mm and 0.61 mm (`docs/conventions.md`).
    pub fn set_model(&mut self, model: &[Point2]) -> Result<(), RegistrationError> {
        let Correspondence::Registered(options) = self.mode else {
            return Err(RegistrationError::BadOption {
                name: "model",
                value: model.len() as f64,
                expected: "given only with correspondence = registration",
            });
        };
        self.stage = Stage::Registered(Box::new(ContourRegistration::new(model, options)?));
        self.reset();
        Ok(())
    }

    /// The correspondence mode.
    pub fn mode(&self) -> Correspondence {
        self.mode
    }

    /// Aligns `current` and returns the aligned contour (`N` points, `aligned[m] ↔
    /// desired[m]`). `Given` and `Shift` need `N` points; `Registered` any count
    /// from 8 (the current contour is validated: finite, not constant or collinear).
    pub fn align(&mut self, current: &[Point2]) -> Result<&[Point2], RegistrationError> {
        // the last state moves to `previous`; a failed call puts it back, so that an
        // error leaves the aligner (and the law's getters) as they were
        std::mem::swap(&mut self.aligned, &mut self.previous);
        let (homography, shift) = (self.homography, self.shift);
        if let Err(err) = self.align_into(current) {
            std::mem::swap(&mut self.aligned, &mut self.previous);
            (self.homography, self.shift) = (homography, shift);
            return Err(err);
        }
        (self.previous_homography, self.previous_shift) = (homography, shift);
        Ok(&self.aligned)
    }

    /// Undoes the last successful [`align`](Self::align): for a law whose step fails
    /// after the alignment, so that the failed call changes nothing (call it at most
    /// once after an `align`).
    pub fn revert(&mut self) {
        std::mem::swap(&mut self.aligned, &mut self.previous);
        self.homography = self.previous_homography;
        self.shift = self.previous_shift;
    }

    fn align_into(&mut self, current: &[Point2]) -> Result<(), RegistrationError> {
        let n = self.desired.len();
        match &mut self.stage {
            Stage::Given => {
                check_same_length(current, "current", &self.desired, "desired")?;
                check_points(current, "current")?;
                self.aligned.copy_from_slice(current);
                self.shift = 0;
                self.homography = None;
            }
            Stage::Shift(est) => {
                check_same_length(current, "current", &self.desired, "desired")?;
                let s = est.estimate(current)?.shift;
                for m in 0..n {
                    self.aligned[m] = current[(m + s) % n];
                }
                self.shift = s;
                self.homography = None;
            }
            Stage::Registered(reg) => {
                // From the second call on, the last homography is the prior: the
                // camera moves little between frames, so a symmetric shape keeps
                // its twin (see `register_near`).
                let r = reg.register_near(current, self.homography.as_ref())?;
                let h = r.homography;
                for (a, d) in self.aligned.iter_mut().zip(&self.desired) {
                    let w = h[(2, 0)] * d[0] + h[(2, 1)] * d[1] + h[(2, 2)];
                    *a = [
                        (h[(0, 0)] * d[0] + h[(0, 1)] * d[1] + h[(0, 2)]) / w,
                        (h[(1, 0)] * d[0] + h[(1, 1)] * d[1] + h[(1, 2)]) / w,
                    ];
                }
                if !self
                    .aligned
                    .iter()
                    .all(|p| p[0].is_finite() && p[1].is_finite())
                {
                    return Err(RegistrationError::NoHomography);
                }
                self.shift = r.shift;
                self.homography = Some(h);
            }
        }
        Ok(())
    }

    /// Forgets the last homography (the prior of the next registration): call it
    /// when the next contour does not follow the last one (a new run, a jump).
    pub fn reset(&mut self) {
        self.homography = None;
    }

    /// The last aligned contour.
    pub fn aligned(&self) -> &[Point2] {
        &self.aligned
    }

    /// The last shift (the registration's shift, the shift search's, or 0).
    pub fn shift(&self) -> usize {
        self.shift
    }

    /// The homography `current ∝ H·desired` of the last call: the registration's,
    /// or the DLT fit of the aligned points.
    pub fn homography(&self) -> Result<Matrix3<f64>, GeometryError> {
        match self.homography {
            Some(h) => Ok(h),
            None => estimate_homography(&self.aligned, &self.desired),
        }
    }

    /// The pose of the current camera in the desired frame, `cdMc`, from the last
    /// call and the target plane `nᵀP = d` in the desired frame: with the
    /// registration, its pose fitted with the plane known
    /// ([`ContourRegistration::refine_pose`]); otherwise (and after a
    /// [`revert`](Self::revert)) the decomposition of the homography
    /// ([`homography_pose`]).
    pub fn pose(
        &mut self,
        normal: &Vector3<f64>,
        distance: f64,
    ) -> Result<Matrix4<f64>, RegistrationError> {
        let h = self.homography()?;
        if let Stage::Registered(reg) = &mut self.stage {
            if reg.last_homography() == Some(&h) {
                return Ok(reg.refine_pose(normal, distance)?.pose);
            }
        }
        Ok(homography_pose(&h, normal, distance)?)
    }
}

/// The target plane `nᵀP = d` in the desired frame (unit `n` with `d > 0`, metres):
/// the least-squares plane through the desired points at their depths,
/// `P_i = Z_i·(x_i, y_i, 1)` (`n = e_z` for a scalar depth).
pub fn fit_plane(desired: &[Point2], depth: &Depths) -> Result<(Vector3<f64>, f64), GeometryError> {
    let point = |i: usize, p: &Point2| {
        let z = depth.at(i);
        Vector3::new(p[0] * z, p[1] * z, z)
    };
    let c = desired
        .iter()
        .enumerate()
        .fold(Vector3::zeros(), |a, (i, p)| a + point(i, p))
        / desired.len().max(1) as f64;
    let mut cov = Matrix3::zeros();
    for (i, p) in desired.iter().enumerate() {
        let d = point(i, p) - c;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let i = eig.eigenvalues.imin();
    let mut n: Vector3<f64> = eig.eigenvectors.column(i).into_owned();
    let mut d = n.dot(&c);
    if d < 0.0 {
        n = -n;
        d = -d;
    }
    if !(d > 0.0 && d.is_finite()) {
        return Err(GeometryError::Homography(
            "the desired points and depths do not define a plane in front of the camera".into(),
        ));
    }
    Ok((n, d))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::contour::ContourError;
    use crate::geometry::{inverse_rigid, pose_to_matrix, project_points};

    fn blob(n: usize, phase: f64) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = phase + std::f64::consts::TAU * i as f64 / n as f64;
                let r = 0.1 * (1.0 + 0.12 * (2.0 * t).cos() - 0.08 * (3.0 * t).sin());
                [r * t.cos(), r * t.sin(), 0.0]
            })
            .collect()
    }

    fn view(pose: [f64; 6], pts: &[[f64; 3]]) -> Vec<Point2> {
        let m = pose_to_matrix(&pose).unwrap();
        project_points(&m, pts).map(|(p, _)| p).unwrap()
    }

    #[test]
    fn every_mode_recovers_the_true_listing_and_pose() {
        let target = blob(96, 0.0);
        let d_pose = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let c_pose = [0.02, -0.01, 1.1, 12.0, -8.0, 120.0];
        let desired = view(d_pose, &target);
        let truth = view(c_pose, &target);
        let mut rolled = truth.clone();
        rolled.rotate_left(29);
        let plane = (Vector3::new(0.0, 0.0, 1.0), 1.0);
        let want =
            pose_to_matrix(&d_pose).unwrap() * inverse_rigid(&pose_to_matrix(&c_pose).unwrap());
        for (mode, input) in [
            (Correspondence::Given, &truth),
            (Correspondence::Shift(ShiftMethod::Affine), &rolled),
            (Correspondence::default(), &rolled),
        ] {
            let mut a = Aligner::new(&desired, mode).unwrap();
            let aligned = a.align(input).unwrap().to_vec();
            for (p, q) in aligned.iter().zip(&truth) {
                assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9);
            }
            let pose = a.pose(&plane.0, plane.1).unwrap();
            assert!((pose - want).amax() < 1e-8, "{mode:?}: {pose} vs {want}");
        }
    }

    #[test]
    fn registration_takes_other_lengths_and_others_refuse_them() {
        let desired = view([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], &blob(64, 0.0));
        let current = view([0.0, 0.0, 1.2, 5.0, 0.0, 40.0], &blob(80, 0.3));
        let mut a = Aligner::new(&desired, Correspondence::default()).unwrap();
        assert_eq!(a.align(&current).unwrap().len(), 64);
        let mut g = Aligner::new(&desired, Correspondence::Given).unwrap();
        assert!(matches!(
            g.align(&current),
            Err(RegistrationError::Contour(
                ContourError::LengthMismatch { .. }
            ))
        ));
    }

    #[test]
    fn names_round_trip() {
        for name in ["registration", "shift", "given"] {
            assert_eq!(name.parse::<Correspondence>().unwrap().name(), name);
        }
        assert!("true".parse::<Correspondence>().is_err());
    }
}
