//! Path following with weighted Fourier errors (paper §3.3, eqs. 27–33, Algorithm 3).
//!
//! The weighted Fourier law (eq. 29) with one real weight per real
//! coefficient of the Fourier error (`2N` weights `w`) is linear in `w`:
//!
//! `v(w) = −λ·J_F⁺·diag(e_F)·w = M·w`, `M` of shape `6 × 2N`.
//!
//! Each step points a desired twist at the current waypoint (camera pose in
//! the desired frame `dMc = (R, t_C)`, waypoint `(R_W, t_W)`):
//! `v_des = λ·(Rᵀ(t_W − t_C), θu(RᵀR_W))`, and picks
//! `w = argmin ‖M·w − v_des‖² + ρ‖w − 1‖²`, in closed form
//! `w = 1 + Mᵀ(MMᵀ + ρI)⁻¹(v_des − M·1)` (a 6×6 solve), `ρ = ρ_rel·tr(MMᵀ)/6`.
//! `w = 1` is plain Fourier IBVS; `ρ → 0` is the paper's eq. 33. Optional
//! bounds `lo ≤ w ≤ hi` are enforced by an active-set loop (variables that
//! leave the box are clamped and the rest re-solved). The waypoint advances
//! when the camera is within the position and angle tolerances.
//!
//! The current contour is aligned with the desired one first
//! ([`PathOptions::correspondence`], default: the contour registration), and
//! the camera pose `dMc` is either given (a simulator, a tracker) or estimated
//! from the same registration with the target plane fitted to the desired
//! points at their depths ([`Aligner::pose`]).

use nalgebra::{DMatrix, Matrix4, Matrix6, Vector3, Vector6};
use thiserror::Error;

use super::servo::servo_law;
use super::{FourierIbvs, FourierOptions, InteractionMode, LawError, ServoLaw, ServoOptions};
use crate::correspondence::{fit_plane, Aligner, Correspondence};
use crate::geometry::{check_pose, so3_log, split, GeometryError};
use crate::interaction::{Depths, DofMask};
use crate::{Point2, Twist};

/// How far a [`PathFollowingServo::velocity`] call got (what a failure undoes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Progress {
    /// Nothing changed yet.
    None,
    /// The aligner moved.
    Aligned,
    /// The aligner and the law's error moved.
    Error,
}

/// Errors of path following.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PathError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// A law error (contour, depth, gain).
    #[error(transparent)]
    Law(#[from] LawError),
    /// A waypoint or the current pose is not a rigid transform.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// An invalid tolerance or regularization.
    #[error("{name} must be {expected}, got {value:?}")]
    BadSetting {
        /// Parameter.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value.
        value: f64,
    },
    /// The desired twist toward the current waypoint overflows (found by fuzzing:
    /// a finite `cdMc` whose translation is near `f64::MAX`).
    #[error(
        "the desired twist toward waypoint {waypoint} is not finite: the camera pose cdMc \
         is too far from it (distance {distance:e} m)"
    )]
    NonFiniteTwist {
        /// Index of the waypoint (the goal is the last).
        waypoint: usize,
        /// Distance between the camera centre and the waypoint (m).
        distance: f64,
    },
    /// Invalid weight bounds.
    #[error("weight_bounds must be finite with lo <= 1 <= hi, got ({lo}, {hi})")]
    BadBounds {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

/// Settings of [`PathFollowingServo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathOptions {
    /// Gain λ (1/s, constant or adaptive of the RMS point error), shared by the
    /// law and the desired twist, and the relative singular-value threshold
    /// `rcond` of `J_F⁺`. The law always uses the `desired` interaction and all
    /// six DOF (`servo.interaction` and `servo.dof` are unused).
    pub servo: ServoOptions,
    /// Advance when the camera centre is within this distance of the waypoint (m).
    pub reach_tolerance_m: f64,
    /// ... and its orientation within this angle (radians).
    pub reach_tolerance_rad: f64,
    /// ρ relative to `tr(MMᵀ)/6`.
    pub regularization: f64,
    /// Optional bounds on every weight.
    pub weight_bounds: Option<(f64, f64)>,
    /// How the current contour is aligned with the desired one (default: the
    /// registration; [`Correspondence::Given`] for points already in order).
    pub correspondence: Correspondence,
}

impl Default for PathOptions {
    fn default() -> Self {
        Self {
            servo: ServoOptions::default(),
            reach_tolerance_m: 0.005,
            reach_tolerance_rad: 1f64.to_radians(),
            regularization: 1e-8,
            weight_bounds: None,
            correspondence: Correspondence::default(),
        }
    }
}

/// The path-following servo (Algorithm 3).
#[derive(Debug, Clone)]
pub struct PathFollowingServo {
    law: FourierIbvs,
    aligner: Aligner,
    /// The target plane in the desired frame (unit normal, distance in metres).
    plane: (Vector3<f64>, f64),
    pose: Matrix4<f64>,
    waypoints: Vec<Matrix4<f64>>,
    index: usize,
    opts: PathOptions,
    m: DMatrix<f64>,
    weights: Vec<f64>,
    free: Vec<bool>,
    /// `weights` and `free` of the last call, swapped back when a call fails.
    previous_weights: Vec<f64>,
    previous_free: Vec<bool>,
    v_des: Twist,
    cosine: f64,
    bound_active: bool,
}

impl PathFollowingServo {
    /// A servo to `desired` through `waypoints` (`dMw` poses; the goal, the
    /// identity, is appended).
    pub fn new(
        desired: &[Point2],
        depth: Depths,
        waypoints: &[Matrix4<f64>],
        opts: PathOptions,
    ) -> Result<Self, PathError> {
        for (name, v, pos) in [
            ("reach_tolerance_m", opts.reach_tolerance_m, true),
            ("reach_tolerance_deg", opts.reach_tolerance_rad, true),
            ("regularization", opts.regularization, false),
        ] {
            let ok = v.is_finite() && if pos { v > 0.0 } else { v >= 0.0 };
            if !ok {
                return Err(PathError::BadSetting {
                    name,
                    expected: if pos {
                        "a positive finite number"
                    } else {
                        "a non-negative finite number"
                    },
                    value: v,
                });
            }
        }
        if let Some((lo, hi)) = opts.weight_bounds {
            if !(lo.is_finite() && hi.is_finite() && lo <= 1.0 && hi >= 1.0) {
                return Err(PathError::BadBounds { lo, hi });
            }
        }
        for w in waypoints {
            check_pose(w, "waypoints")?;
        }
        crate::contour::check_points(desired, "desired").map_err(LawError::from)?;
        // the aligner and the Fourier law: measured at 1160–1700 bytes per point by
        // `tests/memory_budget.rs`
        crate::memory::reserve_points("desired", desired.len(), 2000)?;
        let aligner = Aligner::new(desired, opts.correspondence).map_err(LawError::from)?;
        let law = FourierIbvs::new(
            desired,
            depth.clone(),
            FourierOptions {
                servo: ServoOptions {
                    interaction: InteractionMode::Desired,
                    dof: DofMask::all(),
                    ..opts.servo
                },
                frequencies: None,
                weights: None,
            },
        )?;
        // after the law has checked the desired points, the depths and the settings
        let plane = fit_plane(desired, &depth)?;
        let n2 = 2 * law.len();
        let mut wps = waypoints.to_vec();
        wps.push(Matrix4::identity());
        Ok(Self {
            law,
            aligner,
            plane,
            pose: Matrix4::identity(),
            waypoints: wps,
            index: 0,
            opts,
            m: DMatrix::zeros(6, n2),
            weights: vec![1.0; n2],
            free: vec![true; n2],
            previous_weights: vec![1.0; n2],
            previous_free: vec![true; n2],
            v_des: [0.0; 6],
            cosine: 1.0,
            bound_active: false,
        })
    }

    /// Index of the current target (0-based; `total()` means the goal).
    pub fn waypoint_index(&self) -> usize {
        self.index
    }

    /// Number of user waypoints reached so far.
    pub fn reached(&self) -> usize {
        self.index.min(self.total())
    }

    /// Number of user waypoints (the goal excluded).
    pub fn total(&self) -> usize {
        self.waypoints.len() - 1
    }

    /// The weights of the last call (`2N`, interleaved Re/Im per frequency).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The `6 × 2N` matrix `M` of the last call (`v = M·w`).
    pub fn weight_matrix(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// Cosine between the achieved and the desired twist of the last call.
    pub fn cosine(&self) -> f64 {
        self.cosine
    }

    /// The desired twist of the last call.
    pub fn desired_velocity(&self) -> Twist {
        self.v_des
    }

    /// Whether a weight bound was active in the last call.
    pub fn bound_active(&self) -> bool {
        self.bound_active
    }

    /// RMS point error of the last call.
    pub fn error_rms(&self) -> f64 {
        self.law.error_rms()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.law.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.law.is_empty()
    }

    /// The camera pose `dMc` used by the last [`velocity`](Self::velocity) call
    /// (given, or estimated from the contour).
    pub fn pose(&self) -> &Matrix4<f64> {
        &self.pose
    }

    /// The last shift of the alignment (0 with a given correspondence).
    pub fn shift(&self) -> usize {
        self.aligner.shift()
    }

    /// How the current contour is aligned.
    pub fn correspondence(&self) -> Correspondence {
        self.aligner.mode()
    }

    /// Registers the current contour onto `model`, a (denser) sampling of the
    /// desired outline, instead of the desired points ([`Aligner::set_model`]).
    pub fn set_registration_model(&mut self, model: &[Point2]) -> Result<(), PathError> {
        self.aligner.set_model(model).map_err(LawError::from)?;
        Ok(())
    }

    /// The target plane in the desired frame fitted to the desired points at
    /// their depths: unit normal and distance (metres).
    pub fn plane(&self) -> (Vector3<f64>, f64) {
        self.plane
    }

    /// Aligns `current` and fills `M` (6 × 2N): column `j` is `−λ·P[:, j]·e_j`
    /// (`λ` the applied gain of this call).
    pub fn compute_weight_matrix(
        &mut self,
        current: &[Point2],
    ) -> Result<&DMatrix<f64>, PathError> {
        let aligned = self.aligner.align(current).map_err(LawError::from)?;
        self.law.compute_error(aligned)?;
        self.fill_weight_matrix()?;
        Ok(&self.m)
    }

    /// `M` from the law's error just computed.
    fn fill_weight_matrix(&mut self) -> Result<(), PathError> {
        let rms = self.law.error_rms();
        let g = self.law.servo_mut().lambda(|| rms);
        let p = self
            .law
            .pinv_desired()
            .ok_or(LawError::NonFinite("missing pseudo-inverse"))?;
        let e = self.law.error();
        for j in 0..e.len() {
            for i in 0..6 {
                self.m[(i, j)] = -g * p[(i, j)] * e[j];
            }
        }
        Ok(())
    }

    fn twist_to(&self, d_m_c: &Matrix4<f64>, target: &Matrix4<f64>) -> (Twist, f64, f64) {
        let (r, t) = split(d_m_c);
        let (rw, tw) = split(target);
        let dt = tw - t;
        let lin = r.transpose() * dt;
        let ang = so3_log(&(r.transpose() * rw));
        let g = self.law.applied_gain();
        (
            [
                g * lin.x,
                g * lin.y,
                g * lin.z,
                g * ang.x,
                g * ang.y,
                g * ang.z,
            ],
            dt.norm(),
            ang.norm(),
        )
    }

    /// The velocity screw for `current` at the camera pose `d_m_c` (camera in
    /// the desired frame). `None` estimates the pose from the contour (the
    /// alignment's homography and the desired plane); a given pose comes from
    /// outside (a simulator, a tracker).
    pub fn velocity(
        &mut self,
        current: &[Point2],
        d_m_c: Option<&Matrix4<f64>>,
    ) -> Result<Twist, PathError> {
        if let Some(m) = d_m_c {
            check_pose(m, "cdMc")?;
        }
        // A call that raises changes no getter: the scalars are saved, the weights
        // double-buffered, and the alignment and the law's error reverted when the
        // step fails after them.
        let saved = (
            self.pose,
            self.index,
            self.v_des,
            self.cosine,
            self.bound_active,
            self.law.applied_gain(),
        );
        std::mem::swap(&mut self.weights, &mut self.previous_weights);
        std::mem::swap(&mut self.free, &mut self.previous_free);
        let mut progress = Progress::None;
        let out = self.step(current, d_m_c, &mut progress);
        if out.is_err() {
            if progress != Progress::None {
                self.aligner.revert();
            }
            if progress == Progress::Error {
                self.law.revert_error();
            }
            (
                self.pose,
                self.index,
                self.v_des,
                self.cosine,
                self.bound_active,
            ) = (saved.0, saved.1, saved.2, saved.3, saved.4);
            self.law.servo_mut().set_applied_gain(saved.5);
            std::mem::swap(&mut self.weights, &mut self.previous_weights);
            std::mem::swap(&mut self.free, &mut self.previous_free);
        }
        out
    }

    /// [`velocity`](Self::velocity) after its checks; `progress` says how far the
    /// alignment and the error got, for the caller to undo them on a failure.
    fn step(
        &mut self,
        current: &[Point2],
        d_m_c: Option<&Matrix4<f64>>,
        progress: &mut Progress,
    ) -> Result<Twist, PathError> {
        self.aligner.align(current).map_err(LawError::from)?;
        *progress = Progress::Aligned;
        self.law.compute_error(self.aligner.aligned())?;
        *progress = Progress::Error;
        self.fill_weight_matrix()?;
        self.pose = match d_m_c {
            Some(m) => *m,
            None => self
                .aligner
                .pose(&self.plane.0, self.plane.1)
                .map_err(LawError::from)?,
        };
        let pose = self.pose;
        let d_m_c = &pose;
        let last = self.waypoints.len() - 1;
        while self.index < last {
            let (_, dist, ang) = self.twist_to(d_m_c, &self.waypoints[self.index]);
            if dist <= self.opts.reach_tolerance_m && ang <= self.opts.reach_tolerance_rad {
                self.index += 1;
            } else {
                break;
            }
        }
        let (v_des, distance, _) = self.twist_to(d_m_c, &self.waypoints[self.index]);
        if v_des.iter().any(|x| !x.is_finite()) {
            return Err(PathError::NonFiniteTwist {
                waypoint: self.index,
                distance,
            });
        }
        self.v_des = v_des;
        self.solve_weights()?;
        let mut v = [0.0; 6];
        for (j, &w) in self.weights.iter().enumerate() {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi += self.m[(i, j)] * w;
            }
        }
        super::check_twist(&v, "path following")?;
        let vd = Vector6::from_column_slice(&self.v_des);
        let va = Vector6::from_column_slice(&v);
        let denom = vd.norm() * va.norm();
        self.cosine = if denom > 0.0 {
            vd.dot(&va) / denom
        } else {
            1.0
        };
        Ok(v)
    }

    /// The weights `w = argmin ‖M·w − v_des‖² + ρ‖w − 1‖²` (within the bounds).
    ///
    /// Without bounds: `w = 1 + Mᵀ(MMᵀ + ρI)⁻¹(v_des − M·1)`. With bounds, a
    /// primal active-set method for this strongly convex box QP: on the free set
    /// `w_F = 1 + M_Fᵀy`, `y = (M_F M_Fᵀ + ρI)⁻¹(v_des − M_B w_B − M_F·1)`; free
    /// weights that leave the box are clamped; a clamped weight is released when
    /// its KKT multiplier has the wrong sign, i.e. when `1 + m_jᵀy` lies strictly
    /// inside its bound (at the optimum `M·w − v_des = −ρ·y`, so the gradient of
    /// weight j is `ρ·(w_j − 1 − m_jᵀy)`). `ρ` comes from the full `M`.
    fn solve_weights(&mut self) -> Result<(), PathError> {
        let n2 = self.weights.len();
        self.weights.iter_mut().for_each(|w| *w = 1.0);
        self.free.iter_mut().for_each(|f| *f = true);
        self.bound_active = false;
        let vd = Vector6::from_column_slice(&self.v_des);
        let column = |m: &DMatrix<f64>, j: usize| -> Vector6<f64> {
            let c = m.column(j);
            Vector6::new(c[0], c[1], c[2], c[3], c[4], c[5])
        };
        let mut tr = 0.0;
        for j in 0..n2 {
            tr += column(&self.m, j).norm_squared();
        }
        if !(tr > 1e-300) || !tr.is_finite() {
            // e_F = 0 (at the goal): there is no direction to weight; keep w = 1.
            return Ok(());
        }
        let rho = (self.opts.regularization * tr / 6.0).max(1e-15 * tr);
        let max_iterations = 4 * n2 + 20;
        for _ in 0..max_iterations {
            let mut g = Matrix6::<f64>::zeros();
            let mut mw = Vector6::<f64>::zeros();
            for j in 0..n2 {
                let cj = column(&self.m, j);
                if self.free[j] {
                    mw += cj;
                    g += cj * cj.transpose();
                } else {
                    mw += cj * self.weights[j];
                }
            }
            for i in 0..6 {
                g[(i, i)] += rho;
            }
            let y = match g.cholesky() {
                Some(ch) => ch.solve(&(vd - mw)),
                None => {
                    // bounded: nalgebra's `svd` iterates without a cap
                    let svd = g
                        .try_svd(
                            true,
                            true,
                            f64::EPSILON,
                            crate::geometry::SVD_MAX_ITERATIONS,
                        )
                        .ok_or(LawError::NonFinite("weight solve"))?;
                    svd.solve(&(vd - mw), 1e-15 * tr)
                        .map_err(|_| LawError::NonFinite("weight solve"))?
                }
            };
            let Some((lo, hi)) = self.opts.weight_bounds else {
                for j in 0..n2 {
                    self.weights[j] = 1.0 + column(&self.m, j).dot(&y);
                }
                break;
            };
            // Step from the current feasible w towards the free-set optimum, stopping
            // at the first bound (the blocking weight is fixed there): the objective
            // decreases at every step, so the method cannot cycle.
            let mut alpha: f64 = 1.0;
            let mut blocking: Option<usize> = None;
            for j in 0..n2 {
                if self.free[j] {
                    let target = 1.0 + column(&self.m, j).dot(&y);
                    let w = self.weights[j];
                    let step = if target < lo {
                        (lo - w) / (target - w)
                    } else if target > hi {
                        (hi - w) / (target - w)
                    } else {
                        1.0
                    };
                    if step < alpha {
                        alpha = step.max(0.0);
                        blocking = Some(j);
                    }
                }
            }
            for j in 0..n2 {
                if self.free[j] {
                    let target = 1.0 + column(&self.m, j).dot(&y);
                    let w = self.weights[j];
                    self.weights[j] = (w + alpha * (target - w)).clamp(lo, hi);
                }
            }
            if let Some(j) = blocking {
                let target = 1.0 + column(&self.m, j).dot(&y);
                self.weights[j] = if target < lo { lo } else { hi };
                self.free[j] = false;
                continue;
            }
            // KKT check of the clamped weights: release the most violating one.
            let mut worst: Option<(usize, f64)> = None;
            for j in 0..n2 {
                if self.free[j] {
                    continue;
                }
                let cand = 1.0 + column(&self.m, j).dot(&y);
                let at_lo = self.weights[j] <= lo;
                let violation = if at_lo { cand - lo } else { hi - cand };
                if violation > 1e-12 * (1.0 + cand.abs())
                    && worst.is_none_or(|(_, v)| violation > v)
                {
                    worst = Some((j, violation));
                }
            }
            match worst {
                Some((j, _)) => self.free[j] = true,
                None => break,
            }
        }
        self.bound_active = self.free.iter().any(|f| !f);
        if self.weights.iter().any(|w| !w.is_finite()) {
            return Err(PathError::Law(LawError::NonFinite("weights")));
        }
        Ok(())
    }
}

servo_law!(PathFollowingServo => law.servo);

impl PathError {
    /// The argument the error is about (`reach_tolerance_m`, `weight_bounds`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Law(e) => e.parameter(),
            Self::Geometry(e) => e.parameter(),
            Self::BadSetting { name, .. } => Some(name),
            Self::NonFiniteTwist { .. } => Some("cdMc"),
            Self::BadBounds { .. } => Some("weight_bounds"),
        }
    }
}
