//! Visual-servoing control laws.
//!
//! Every law maps the current contour (normalized coordinates, `(N, 2)`) to a
//! camera velocity screw `(vx, vy, vz, ωx, ωy, ωz)` in the camera frame
//! (m/s, rad/s). Laws are objects that keep their workspaces (FFT plans,
//! matrices, buffers) between calls.
//!
//! * [`Ibvs`]: `v = −λ·L̂⁺·(s − s*)`;
//! * [`FourierIbvs`]: `v = −λ·J_F⁺·(W·e_F)` (paper eqs. 23–29);
//! * [`CorrespondenceFreeIbvs`]: shift search + IBVS on the aligned contour (Algorithm 1);
//! * [`StraightLineServo`]: decoupled rotation/translation (§3.2, Algorithm 2);
//! * [`PathFollowingServo`]: weighted Fourier law through waypoints (§3.3, Algorithm 3).

use std::str::FromStr;

use nalgebra::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};
use thiserror::Error;

use crate::contour::ContourError;
use crate::geometry::GeometryError;
use crate::interaction::{DofMask, InteractionError};
use crate::rotation::RotationError;
use crate::shift::ShiftError;
use crate::Twist;

mod correspondence_free;
mod fourier;
mod ibvs;
mod path_following;
mod straight_line;

pub use correspondence_free::CorrespondenceFreeIbvs;
pub use fourier::{lowest_frequencies, FourierIbvs};
pub use ibvs::Ibvs;
pub use path_following::{PathError, PathFollowingServo, PathOptions};
pub use straight_line::{RotationSource, StraightLineServo};

/// Errors of the control laws.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LawError {
    /// Invalid contour.
    #[error(transparent)]
    Contour(#[from] ContourError),
    /// Invalid depths, DOF mask or rcond.
    #[error(transparent)]
    Interaction(#[from] InteractionError),
    /// Shift search failure.
    #[error(transparent)]
    Shift(#[from] ShiftError),
    /// Rotation estimation failure.
    #[error(transparent)]
    Rotation(#[from] RotationError),
    /// Geometry failure (warp, homography).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// A gain that is not a positive finite number.
    #[error("{name} must be a positive finite number (1/s), got {value}")]
    BadGain {
        /// Parameter name.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// Unknown interaction mode.
    #[error("unknown interaction {0:?}; expected \"desired\", \"current\" or \"mean\"")]
    UnknownInteraction(String),
    /// Invalid frequency selection.
    #[error("frequencies must be between 1 and N = {n}, got {got}")]
    BadFrequencies {
        /// Points in the contour.
        n: usize,
        /// Requested count.
        got: usize,
    },
    /// Invalid weights.
    #[error("weights: {0}")]
    BadWeights(String),
    /// Unknown rotation estimator.
    #[error("unknown rotation estimator {0:?}; expected \"auto\", \"fourier\" or \"homography\"")]
    UnknownEstimator(String),
    /// A per-point depth was given for a contour that had to be resampled.
    #[error("current has {got} points but desired has {expected}: per-point depths cannot follow a resampling; give a scalar depth")]
    DepthAfterResample {
        /// Current points.
        got: usize,
        /// Desired points.
        expected: usize,
    },
    /// A law produced a non-finite velocity (never returned to the caller as a value).
    #[error("the control law produced a non-finite velocity ({0}); the interaction matrix is singular or the input is degenerate")]
    NonFinite(&'static str),
}

/// Which interaction matrix the law inverts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InteractionMode {
    /// `L(s*, Z*)`, constant (default; its pseudo-inverse is computed once).
    Desired,
    /// `L(s, Z)` at the current points.
    Current,
    /// `½(L(s, Z) + L(s*, Z*))`.
    Mean,
}

impl FromStr for InteractionMode {
    type Err = LawError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "desired" => Ok(InteractionMode::Desired),
            "current" => Ok(InteractionMode::Current),
            "mean" => Ok(InteractionMode::Mean),
            other => Err(LawError::UnknownInteraction(other.to_string())),
        }
    }
}

pub(crate) fn check_gain(name: &'static str, value: f64) -> Result<f64, LawError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(LawError::BadGain { name, value })
    }
}

/// `scale·P·e` for a `6 × m` matrix `P` and an `m`-vector `e`, without allocating.
pub(crate) fn apply_pinv(p: &DMatrix<f64>, e: &DVector<f64>, scale: f64) -> Twist {
    let mut out = [0.0; 6];
    // Column-major storage: walk columns for locality.
    for (j, &ej) in e.iter().enumerate() {
        let col = p.column(j);
        for (o, &pij) in out.iter_mut().zip(col.iter()) {
            *o += pij * ej;
        }
    }
    for o in out.iter_mut() {
        *o *= scale;
    }
    out
}

pub(crate) fn check_twist(v: &Twist, what: &'static str) -> Result<(), LawError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(LawError::NonFinite(what))
    }
}

/// The masked pseudo-inverse `P` (`6 × m`) of `L` (`m × 6`) by SVD: the rows of
/// inactive DOF are zero, the active block is `pinv(L[:, active])`.
pub(crate) fn masked_pinv(
    l: &DMatrix<f64>,
    dof: &DofMask,
    rcond: f64,
) -> Result<DMatrix<f64>, LawError> {
    let active: Vec<usize> = dof.active().collect();
    let sub = l.select_columns(active.iter());
    let p = crate::linalg::pinv(&sub, rcond)
        .ok_or(LawError::Interaction(InteractionError::NotFinite))?;
    let mut out = DMatrix::zeros(6, l.nrows());
    for (r, &i) in active.iter().enumerate() {
        out.row_mut(i).copy_from(&p.row(r));
    }
    Ok(out)
}

/// Least squares `min ‖L·x − b‖` over the active DOF (others 0), without a
/// per-step SVD of the tall matrix: the 6×6 normal equations `LᵀL·x = Lᵀb`
/// solved by a symmetric eigendecomposition (inactive DOF padded on the
/// diagonal). When the active block is ill-conditioned
/// (`λ_min < rcond²·λ_max`, i.e. `σ_min < rcond·σ_max`) it falls back to
/// the SVD pseudo-inverse of `L`, which matches `masked_pinv`.
pub(crate) fn masked_lstsq(
    l: &DMatrix<f64>,
    b: &DVector<f64>,
    dof: &DofMask,
    rcond: f64,
) -> Result<Vector6<f64>, LawError> {
    let mut ata = Matrix6::<f64>::zeros();
    let mut atb = Vector6::<f64>::zeros();
    for r in 0..l.nrows() {
        let br = b[r];
        for i in 0..6 {
            let li = l[(r, i)];
            atb[i] += li * br;
            for j in i..6 {
                ata[(i, j)] += li * l[(r, j)];
            }
        }
    }
    for i in 0..6 {
        for j in 0..i {
            ata[(i, j)] = ata[(j, i)];
        }
    }
    let k = dof.count().max(1) as f64;
    let pad = dof.active().map(|i| ata[(i, i)]).sum::<f64>() / k;
    for i in 0..6 {
        if !dof.is_active(i) {
            for j in 0..6 {
                ata[(i, j)] = 0.0;
                ata[(j, i)] = 0.0;
            }
            ata[(i, i)] = if pad > 0.0 { pad } else { 1.0 };
            atb[i] = 0.0;
        }
    }
    if ata.iter().any(|v| !v.is_finite()) || atb.iter().any(|v| !v.is_finite()) {
        return Err(LawError::NonFinite("normal equations"));
    }
    let eig = SymmetricEigen::new(ata);
    let lmax = eig.eigenvalues.max();
    let lmin = eig.eigenvalues.min();
    if lmax > 0.0 && lmin > 1e4 * rcond * rcond * lmax && lmin > 1e-12 * lmax {
        let q = eig.eigenvectors;
        let mut y = q.transpose() * atb;
        for i in 0..6 {
            y[i] /= eig.eigenvalues[i];
        }
        let mut x = q * y;
        for i in 0..6 {
            if !dof.is_active(i) {
                x[i] = 0.0;
            }
        }
        return Ok(x);
    }
    let p = masked_pinv(l, dof, rcond)?;
    Ok(Vector6::from_column_slice((p * b).as_slice()))
}
