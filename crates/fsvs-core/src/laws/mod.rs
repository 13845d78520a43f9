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
//! * [`PathFollowingServo`]: weighted Fourier law through waypoints (§3.3, Algorithm 3);
//! * [`MomentsServo`]: image-moment features (Tahri & Chaumette 2005), no correspondence;
//! * [`Pbvs`]: position-based servoing, camera centre on a straight line.
//!
//! Every law plugs into one [`Servo`] (gain, constant or [`AdaptiveGain`];
//! interaction mode; DOF mask; rcond; the desired pseudo-inverse), reached
//! through the [`ServoLaw`] trait, and is built from the law's input and an
//! options struct with `Default` ([`ServoOptions`], or a law-specific one that
//! holds it: `FourierOptions { frequencies: Some(16), ..Default::default() }`).

use std::str::FromStr;

use nalgebra::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};
use thiserror::Error;

use crate::contour::ContourError;
use crate::geometry::GeometryError;
use crate::interaction::{DofMask, InteractionError};
use crate::moments::MomentError;
use crate::registration::RegistrationError;
use crate::rotation::RotationError;
use crate::shift::ShiftError;
use crate::Twist;

mod correspondence_free;
mod fourier;
mod gain;
mod ibvs;
mod moments;
mod normal;
mod path_following;
mod pbvs;
mod servo;
mod straight_line;

pub use crate::descriptors::lowest_frequencies;
pub use correspondence_free::{CorrespondenceFreeIbvs, CorrespondenceFreeOptions, ShiftAligner};
pub use fourier::{FourierIbvs, FourierOptions};
pub use gain::AdaptiveGain;
pub use ibvs::Ibvs;
pub use moments::{MomentsOptions, MomentsServo};
pub use normal::{contour_normals, NormalContourIbvs, NormalOptions};
pub use path_following::{PathError, PathFollowingServo, PathOptions};
pub use pbvs::{Pbvs, PbvsOptions};
pub use servo::{Servo, ServoLaw, ServoOptions};
pub use straight_line::{RotationSource, StraightLineOptions, StraightLineServo};

/// Errors of the control laws.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LawError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// The call was interrupted ([`crate::interrupt`]; Python's `KeyboardInterrupt`).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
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
    /// Registration failure (the alignment of a law without given correspondence).
    #[error(transparent)]
    Registration(#[from] RegistrationError),
    /// Moment failure (degenerate region, bad parameters).
    #[error(transparent)]
    Moment(#[from] MomentError),
    /// A gain that is not a positive finite number.
    #[error("{name} must be a positive finite number (1/s), got {}", crate::Shown(*value))]
    BadGain {
        /// Parameter name.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// An error size given to a gain schedule that is not a finite non-negative number.
    #[error("the error size x must be a finite non-negative number, got {}", crate::Shown(*value))]
    BadErrorSize {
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
    /// An input that this configuration of the law needs was not given.
    #[error("{0}")]
    MissingInput(&'static str),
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
///
/// Walks the column-major storage directly (six contiguous values per column),
/// with two accumulators (even and odd columns, i.e. the x and the y rows of
/// the interleaved error) so consecutive columns do not wait on each other's adds.
pub(crate) fn apply_pinv(p: &DMatrix<f64>, e: &DVector<f64>, scale: f64) -> Twist {
    debug_assert_eq!(p.nrows(), 6);
    debug_assert_eq!(p.ncols(), e.len());
    let (mut even, mut odd) = ([0.0; 6], [0.0; 6]);
    let cols = p.as_slice().chunks_exact(12);
    let tail = cols.remainder();
    let pairs = e.as_slice().chunks_exact(2);
    let e_tail = pairs.remainder();
    for (c, ej) in cols.zip(pairs) {
        let (e0, e1) = (ej[0], ej[1]);
        for i in 0..6 {
            even[i] += c[i] * e0;
            odd[i] += c[6 + i] * e1;
        }
    }
    if let (Some(&el), true) = (e_tail.first(), tail.len() == 6) {
        for i in 0..6 {
            even[i] += tail[i] * el;
        }
    }
    let mut out = [0.0; 6];
    for i in 0..6 {
        out[i] = scale * (even[i] + odd[i]);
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
        let solve = |rhs: &Vector6<f64>| -> Vector6<f64> {
            let mut y = q.transpose() * rhs;
            for i in 0..6 {
                y[i] /= eig.eigenvalues[i];
            }
            let mut x = q * y;
            for i in 0..6 {
                if !dof.is_active(i) {
                    x[i] = 0.0;
                }
            }
            x
        };
        let mut x = solve(&atb);
        // One step of iterative refinement (semi-normal equations): r = b − L·x,
        // x += (LᵀL)⁻¹Lᵀr. It brings the error from O(κ²ε) close to the SVD's O(κε).
        let mut atr = Vector6::<f64>::zeros();
        for r in 0..l.nrows() {
            let mut lx = 0.0;
            for i in 0..6 {
                lx += l[(r, i)] * x[i];
            }
            let res = b[r] - lx;
            for i in 0..6 {
                atr[i] += l[(r, i)] * res;
            }
        }
        for i in 0..6 {
            if !dof.is_active(i) {
                atr[i] = 0.0;
            }
        }
        x += solve(&atr);
        return Ok(x);
    }
    let p = masked_pinv(l, dof, rcond)?;
    Ok(Vector6::from_column_slice((p * b).as_slice()))
}

impl LawError {
    /// The argument the error is about (`gain`, `interaction`, `frequencies`,
    /// `weights`, `depth`, `rcond`, `desired`, `current`, ...), if it names one.
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Interrupted(e) => e.parameter(),
            Self::Contour(e) => e.parameter(),
            Self::Interaction(e) => e.parameter(),
            Self::Shift(e) => e.parameter(),
            Self::Rotation(e) => e.parameter(),
            Self::Geometry(e) => e.parameter(),
            Self::Registration(e) => e.parameter(),
            Self::Moment(e) => e.parameter(),
            Self::BadGain { name, .. } => Some(name),
            Self::BadErrorSize { .. } => Some("x"),
            Self::UnknownInteraction(_) => Some("interaction"),
            Self::BadFrequencies { .. } => Some("frequencies"),
            Self::BadWeights(_) => Some("weights"),
            Self::UnknownEstimator(_) => Some("estimator"),
            Self::DepthAfterResample { .. } => Some("depth"),
            Self::MissingInput(_) | Self::NonFinite(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interaction::{interaction_matrix, Depths};
    use proptest::prelude::*;

    proptest! {
        /// The 6×6 normal-equation route agrees with the SVD pseudo-inverse to 1e-9
        /// relative on well-conditioned interaction matrices, with and without a mask.
        #[test]
        fn normal_equations_match_svd(
            pts in proptest::collection::vec((-0.4f64..0.4, -0.4f64..0.4, 0.5f64..2.0), 8..200),
            x0 in proptest::array::uniform6(-0.5f64..0.5),
            e in proptest::collection::vec(-0.01f64..0.01, 400),
            mask_bits in 1u8..64,
        ) {
            let p: Vec<[f64; 2]> = pts.iter().map(|t| [t.0, t.1]).collect();
            let z = Depths::PerPoint(pts.iter().map(|t| t.2).collect());
            let l = interaction_matrix(&p, &z).map_err(|e| TestCaseError::fail(e.to_string()))?;
            // an error near the range of L, as in a servo: e = L·x0 + noise
            let noise = DVector::from_iterator(l.nrows(), e.iter().copied().take(l.nrows()));
            let b = &l * nalgebra::DVector::from_column_slice(&x0) + noise;
            let mask = DofMask(std::array::from_fn(|i| mask_bits & (1 << i) != 0));
            let sub = l.select_columns(mask.active().collect::<Vec<_>>().iter());
            let sv = sub.singular_values();
            prop_assume!(sv.min() > 1e-3 * sv.max());
            let fast = masked_lstsq(&l, &b, &mask, 1e-6).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let slow = masked_pinv(&l, &mask, 1e-6).map_err(|e| TestCaseError::fail(e.to_string()))? * &b;
            let scale = slow.norm().max(1e-300);
            for i in 0..6 {
                prop_assert!((fast[i] - slow[i]).abs() <= 1e-9 * scale, "{} vs {}", fast[i], slow[i]);
                if !mask.is_active(i) {
                    prop_assert_eq!(fast[i], 0.0);
                }
            }
        }
    }
}
