//! Correspondence-free IBVS on the normal components of the contour error.
//!
//! A contour extracted from an image and resampled by arc length is not a set
//! of physical points: when the camera moves, the samples slide along the
//! contour, and that tangential motion is not in the point interaction
//! matrix. At the goal of the paper's Fig. 5 start, `L(s*)⁺·J` (`J` the
//! Jacobian of the arc-length samples) has the eigenvalues
//! `−0.03, 0.32, 1, 1, 1, 1`: point IBVS on such samples is locally unstable.
//! This law keeps only what the samples do measure, the displacement along the
//! contour normal (the point-to-contour distance of edge trackers):
//!
//! * align the current contour with the desired one by the Fourier-domain shift
//!   search with the sub-sample offset ([`ShiftAligner`]);
//! * `e_n[i] = n_iᵀ(a_i − d_i)`, `L_n[i] = n_iᵀ·L_i` (one row per point; `n_i` the
//!   unit normal of the desired contour for `desired` interaction, of the aligned
//!   contour for `current`, the mean of both rows for `mean`);
//! * `v = −λ·L_n⁺·e_n` over the actuated DOF.
//!
//! Then `L_n⁺·J_n` is the identity to first order (eigenvalues 1.00–1.05 at the
//! same goal). Normals: central differences `t_i = p_{i+1} − p_{i−1}` rotated
//! by −90°, `n_i = (t_y, −t_x)/‖t‖` (outwards for the canonical orientation).

use nalgebra::{DMatrix, DVector};

use super::servo::servo_law;
use super::{check_twist, InteractionMode, LawError, Servo, ServoOptions, ShiftAligner};
use crate::contour::{check_points_min, validate, ContourError, MIN_FEATURE_POINTS};
use crate::interaction::{point_rows, Depths};
use crate::shift::{ShiftEstimate, ShiftMethod};
use crate::{Point2, Twist};

/// The peak working set of the constructor per desired point (bytes; measured at
/// 504–607 by `tests/memory_budget.rs`, prime N with rustfft's Bluestein plans).
const PEAK_BYTES_PER_POINT: usize = 800;

/// Unit normals of a closed contour into `out` (same length): central differences
/// rotated by −90°. Errors if two neighbours of a point coincide.
pub fn contour_normals_into(points: &[Point2], out: &mut [Point2]) -> Result<(), ContourError> {
    let n = points.len();
    for i in 0..n {
        let a = points[(i + n - 1) % n];
        let b = points[(i + 1) % n];
        let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
        let len = tx.hypot(ty);
        if !(len > 0.0 && len.is_finite()) {
            return Err(ContourError::Degenerate {
                name: "points",
                area: 0.0,
                extent: len,
            });
        }
        out[i] = [ty / len, -tx / len];
    }
    Ok(())
}

/// Unit normals `(N, 2)` of a closed contour (N ≥ 8, finite, non-degenerate).
pub fn contour_normals(points: &[Point2]) -> Result<Vec<Point2>, ContourError> {
    validate(points, "points")?;
    let mut out = crate::memory::try_vec(points.len(), [0.0; 2], "points")?;
    contour_normals_into(points, &mut out)?;
    Ok(out)
}

fn fill_normal_rows(points: &[Point2], normals: &[Point2], depth: &Depths, out: &mut DMatrix<f64>) {
    for (i, (p, nrm)) in points.iter().zip(normals).enumerate() {
        let rows = point_rows(p[0], p[1], depth.at(i));
        for c in 0..6 {
            out[(i, c)] = nrm[0] * rows[0][c] + nrm[1] * rows[1][c];
        }
    }
}

/// Settings of [`NormalContourIbvs`] (`..Default::default()`: the affine shift search).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalOptions {
    /// Gain, interaction, DOF mask and rcond.
    pub servo: ServoOptions,
    /// The shift search of the alignment (always with the sub-sample offset).
    pub shift_method: ShiftMethod,
}

impl Default for NormalOptions {
    fn default() -> Self {
        Self {
            servo: ServoOptions::default(),
            shift_method: ShiftMethod::Affine,
        }
    }
}

/// Correspondence-free IBVS on the normal error (for contours sampled by arc length).
///
/// Shapes: `N` desired points, `e_n` of length `N`, `L_n` of shape `N × 6`,
/// `L_n⁺` of shape `6 × N`. The adaptive gain's error size is
/// [`error_rms`](Self::error_rms), the RMS normal error (normalized units).
#[derive(Debug, Clone)]
pub struct NormalContourIbvs {
    aligner: ShiftAligner,
    desired: Vec<Point2>,
    desired_depth: Depths,
    normals: Vec<Point2>,
    servo: Servo,
    rows_work: DMatrix<f64>,
    normals_work: Vec<Point2>,
    depth_work: Vec<f64>,
    error: DVector<f64>,
    rhs: DVector<f64>,
}

impl NormalContourIbvs {
    /// A law servoing to `desired` (a contour, canonical orientation recommended) at `depth`.
    pub fn new(desired: &[Point2], depth: Depths, opts: NormalOptions) -> Result<Self, LawError> {
        validate(desired, "desired")?;
        let n = desired.len();
        depth.check(n)?;
        crate::memory::reserve_points("desired", desired.len(), PEAK_BYTES_PER_POINT)?;
        let mut servo = Servo::new(&opts.servo)?;
        let aligner = ShiftAligner::new(desired, opts.shift_method, true)?;
        let normals = contour_normals(desired)?;
        let mut rows_desired = DMatrix::zeros(n, 6);
        fill_normal_rows(desired, &normals, &depth, &mut rows_desired);
        servo.set_desired(rows_desired)?;
        Ok(Self {
            aligner,
            desired: desired.to_vec(),
            desired_depth: depth,
            normals,
            servo,
            rows_work: DMatrix::zeros(n, 6),
            normals_work: vec![[0.0; 2]; n],
            depth_work: vec![0.0; n],
            error: DVector::zeros(n),
            rhs: DVector::zeros(n),
        })
    }

    /// Number of points N.
    pub fn len(&self) -> usize {
        self.desired.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.desired.is_empty()
    }

    /// Unit normals of the desired contour.
    pub fn normals(&self) -> &[Point2] {
        &self.normals
    }

    /// The shift estimate of the last call.
    pub fn last_shift(&self) -> Option<ShiftEstimate> {
        self.aligner.last_shift()
    }

    /// The aligned current contour of the last call.
    pub fn aligned(&self) -> &[Point2] {
        self.aligner.aligned()
    }

    /// The normal error `e_n` of the last call (`N`).
    pub fn error(&self) -> &DVector<f64> {
        &self.error
    }

    /// RMS of the normal error of the last call.
    pub fn error_rms(&self) -> f64 {
        (self.error.norm_squared() / self.len().max(1) as f64).sqrt()
    }

    /// The velocity screw for `current` (any length ≥ 8, any start and orientation).
    pub fn velocity(
        &mut self,
        current: &[Point2],
        current_depth: Option<&Depths>,
    ) -> Result<Twist, LawError> {
        let n = self.len();
        // as CorrespondenceFreeIbvs: per-point depths need a current of N points (no
        // resampling), then one depth per current point (an error naming `depth`)
        if let Some(Depths::PerPoint(_)) = current_depth {
            if current.len() != n {
                return Err(LawError::DepthAfterResample {
                    got: current.len(),
                    expected: n,
                });
            }
        }
        if let Some(z) = current_depth {
            z.check(current.len())?;
        }
        self.aligner.align(current)?;
        let aligned = self.aligner.aligned();
        if self.aligner.interpolated() {
            // a band-limited interpolation is checked again
            check_points_min(aligned, "current", MIN_FEATURE_POINTS)?;
        }
        for i in 0..n {
            let (a, d, nrm) = (aligned[i], self.desired[i], self.normals[i]);
            self.error[i] = nrm[0] * (a[0] - d[0]) + nrm[1] * (a[1] - d[1]);
        }
        let error = &self.error;
        let lambda = self
            .servo
            .lambda(|| (error.norm_squared() / n.max(1) as f64).sqrt());
        let v = match self.servo.interaction() {
            InteractionMode::Desired => self.servo.apply_desired(&self.error, -lambda)?,
            InteractionMode::Current | InteractionMode::Mean => {
                contour_normals_into(aligned, &mut self.normals_work)?;
                let shift = self.aligner.last_shift().map_or(0, |e| e.shift);
                let depth = match current_depth {
                    Some(Depths::PerPoint(z)) => {
                        for m in 0..n {
                            self.depth_work[m] = z[(m + shift) % n];
                        }
                        Depths::PerPoint(std::mem::take(&mut self.depth_work))
                    }
                    Some(Depths::Uniform(z)) => Depths::Uniform(*z),
                    None => std::mem::replace(&mut self.desired_depth, Depths::Uniform(1.0)),
                };
                fill_normal_rows(aligned, &self.normals_work, &depth, &mut self.rows_work);
                match (current_depth, depth) {
                    (Some(Depths::PerPoint(_)), Depths::PerPoint(v)) => self.depth_work = v,
                    (None, d) => self.desired_depth = d,
                    _ => {}
                }
                for i in 0..n {
                    self.rhs[i] = -lambda * self.error[i];
                }
                self.servo.solve(&mut self.rows_work, &self.rhs)?
            }
        };
        check_twist(&v, "normal-error IBVS")?;
        Ok(v)
    }
}

servo_law!(NormalContourIbvs => servo);
