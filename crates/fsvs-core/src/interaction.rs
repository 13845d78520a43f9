//! The point interaction matrix (image Jacobian), degrees-of-freedom masks and depths.
//!
//! For a normalized point `(x, y)` at depth `Z` (metres) the interaction matrix
//! (Chaumette & Hutchinson 2006; ViSP; Corke) relates the point velocity to
//! the camera velocity screw `(vx, vy, vz, ωx, ωy, ωz)` in the camera frame:
//!
//! ```text
//! L = [ -1/Z    0    x/Z   x·y    -(1+x²)   y ]
//!     [   0   -1/Z   y/Z   1+y²    -x·y    -x ]
//! ```
//!
//! Stacked rows are interleaved `x₀, y₀, x₁, y₁, …` (shape `2N × 6`).

use std::str::FromStr;

use nalgebra::DMatrix;
use thiserror::Error;

use crate::contour::ContourError;
use crate::Point2;

/// Errors of interaction matrices, depths and DOF masks.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InteractionError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// An invalid point set.
    #[error(transparent)]
    Contour(#[from] ContourError),
    /// A depth that is not a positive finite number.
    #[error("depth {index} must be a positive finite number of metres, got {value:?}")]
    BadDepth {
        /// Index of the depth (0 for a scalar).
        index: usize,
        /// The value.
        value: f64,
    },
    /// A per-point depth array of the wrong length.
    #[error("depth has {got} entries but there are {expected} points; give one depth per point or a scalar")]
    DepthLength {
        /// Entries given.
        got: usize,
        /// Points.
        expected: usize,
    },
    /// An unknown DOF name.
    #[error("unknown degree of freedom {0:?}; expected names from tx, ty, tz, rx, ry, rz")]
    UnknownDof(String),
    /// A DOF named twice.
    #[error("degree of freedom {0:?} is listed twice")]
    DuplicateDof(String),
    /// An empty DOF list.
    #[error("dof must list at least one of tx, ty, tz, rx, ry, rz")]
    EmptyDof,
    /// A non-finite or non-positive rcond.
    #[error("rcond must be a finite number in (0, 1), got {0}")]
    BadRcond(f64),
    /// The pseudo-inverse could not be computed (non-finite matrix).
    #[error("the interaction matrix is not finite; check the points and depths")]
    NotFinite,
    /// A matrix argument of the wrong shape.
    #[error("{name} must have shape {expected}, got {got}")]
    Shape {
        /// Argument name.
        name: &'static str,
        /// Expected shape.
        expected: String,
        /// Given shape.
        got: String,
    },
}

/// Depths of the points: one value for all, or one per point (metres, > 0).
#[derive(Debug, Clone, PartialEq)]
pub enum Depths {
    /// The same depth for every point.
    Uniform(f64),
    /// One depth per point.
    PerPoint(Vec<f64>),
}

impl Depths {
    /// Validates positivity and finiteness, and the length against `n` points.
    pub fn check(&self, n: usize) -> Result<(), InteractionError> {
        match self {
            Depths::Uniform(z) => check_depth(0, *z),
            Depths::PerPoint(v) => {
                if v.len() != n {
                    return Err(InteractionError::DepthLength {
                        got: v.len(),
                        expected: n,
                    });
                }
                v.iter()
                    .enumerate()
                    .try_for_each(|(i, &z)| check_depth(i, z))
            }
        }
    }

    /// Depth of point `i`.
    #[inline]
    pub fn at(&self, i: usize) -> f64 {
        match self {
            Depths::Uniform(z) => *z,
            Depths::PerPoint(v) => v.get(i).copied().unwrap_or(f64::NAN),
        }
    }

    /// A per-point copy of length `n`.
    pub fn to_vec(&self, n: usize) -> Vec<f64> {
        (0..n).map(|i| self.at(i)).collect()
    }
}

fn check_depth(index: usize, value: f64) -> Result<(), InteractionError> {
    // 1/Z must be finite too (a subnormal depth would give an infinite row).
    if value.is_finite() && value > 0.0 && (1.0 / value).is_finite() {
        Ok(())
    } else {
        Err(InteractionError::BadDepth { index, value })
    }
}

/// A degrees-of-freedom mask over `(tx, ty, tz, rx, ry, rz)`: `true` = actuated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofMask(pub [bool; 6]);

/// The DOF names in screw order.
pub const DOF_NAMES: [&str; 6] = ["tx", "ty", "tz", "rx", "ry", "rz"];

impl Default for DofMask {
    fn default() -> Self {
        DofMask([true; 6])
    }
}

impl DofMask {
    /// All six DOF.
    pub fn all() -> Self {
        Self::default()
    }

    /// Builds a mask from names such as `["tx", "ty", "tz", "rx", "rz"]`.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, InteractionError> {
        if names.is_empty() {
            return Err(InteractionError::EmptyDof);
        }
        let mut m = [false; 6];
        for name in names {
            let s = name.as_ref();
            let i = DOF_NAMES
                .iter()
                .position(|d| *d == s)
                .ok_or_else(|| InteractionError::UnknownDof(s.to_string()))?;
            if m[i] {
                return Err(InteractionError::DuplicateDof(s.to_string()));
            }
            m[i] = true;
        }
        Ok(DofMask(m))
    }

    /// Indices of the actuated DOF, ascending.
    pub fn active(&self) -> impl Iterator<Item = usize> + '_ {
        (0..6).filter(move |&i| self.0[i])
    }

    /// Number of actuated DOF.
    pub fn count(&self) -> usize {
        self.0.iter().filter(|&&b| b).count()
    }

    /// Is DOF `i` actuated?
    pub fn is_active(&self, i: usize) -> bool {
        self.0.get(i).copied().unwrap_or(false)
    }
}

impl FromStr for DofMask {
    type Err = InteractionError;
    /// Parses a comma-separated list, e.g. `"tx,ty,tz,rx,rz"`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let names: Vec<&str> = s
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty())
            .collect();
        DofMask::from_names(&names)
    }
}

/// Writes the two rows of the interaction matrix of `(x, y)` at depth `z` into `rows`.
#[inline]
pub fn point_rows(x: f64, y: f64, z: f64) -> [[f64; 6]; 2] {
    let iz = 1.0 / z;
    [
        [-iz, 0.0, x * iz, x * y, -(1.0 + x * x), y],
        [0.0, -iz, y * iz, 1.0 + y * y, -x * y, -x],
    ]
}

/// Fills `out` (`2N × 6`) with the stacked interaction matrix (no validation).
pub fn fill_interaction(points: &[Point2], depths: &Depths, out: &mut DMatrix<f64>) {
    for (i, p) in points.iter().enumerate() {
        let rows = point_rows(p[0], p[1], depths.at(i));
        for (r, row) in rows.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                out[(2 * i + r, c)] = *v;
            }
        }
    }
}

/// The stacked interaction matrix `L` (`2N × 6`, rows `x₀, y₀, x₁, y₁, …`).
///
/// Errors on non-finite points, an empty point set, depths that are not
/// positive finite (or of the wrong length), or an entry that overflows.
pub fn interaction_matrix(
    points: &[Point2],
    depths: &Depths,
) -> Result<DMatrix<f64>, InteractionError> {
    if points.is_empty() {
        return Err(InteractionError::Contour(ContourError::TooFewPoints {
            name: "points",
            min: 1,
            got: 0,
        }));
    }
    if let Some(index) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(InteractionError::Contour(ContourError::NonFinite {
            name: "points",
            index,
            x: points[index][0],
            y: points[index][1],
        }));
    }
    depths.check(points.len())?;
    crate::memory::reserve("points", crate::memory::bytes_of::<[f64; 12]>(points.len()))?;
    let mut out = DMatrix::zeros(2 * points.len(), 6);
    fill_interaction(points, depths, &mut out);
    // finite points can still overflow an entry: 1 + y² for |y| > 1.3e154, x/Z, ...
    if out.as_slice().iter().any(|v| !v.is_finite()) {
        return Err(InteractionError::NotFinite);
    }
    Ok(out)
}

/// Checks `rcond ∈ (0, 1)`.
pub fn check_rcond(rcond: f64) -> Result<(), InteractionError> {
    if rcond.is_finite() && rcond > 0.0 && rcond < 1.0 {
        Ok(())
    } else {
        Err(InteractionError::BadRcond(rcond))
    }
}

/// Moore–Penrose pseudo-inverse by SVD with singular values below `rcond·σ_max` zeroed.
pub fn pseudo_inverse(m: &DMatrix<f64>, rcond: f64) -> Result<DMatrix<f64>, InteractionError> {
    check_rcond(rcond)?;
    // the SVD's copies, U and Vᵀ, and the result: at most 5 matrices of the input's
    // size (measured at 2 for a tall and 4 for a wide matrix by `tests/memory_budget.rs`)
    // plus the min(R, C)² factors
    let k = m.nrows().min(m.ncols());
    let entries = m
        .len()
        .saturating_mul(5)
        .saturating_add(k.saturating_mul(k).saturating_mul(2));
    crate::memory::reserve("matrix", crate::memory::bytes_of::<f64>(entries))?;
    crate::linalg::pinv(m, rcond).ok_or(InteractionError::NotFinite)
}

impl InteractionError {
    /// The argument the error is about (`depth`, `dof`, `rcond`, a contour's name, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Contour(e) => e.parameter(),
            Self::BadDepth { .. } | Self::DepthLength { .. } => Some("depth"),
            Self::UnknownDof(_) | Self::DuplicateDof(_) | Self::EmptyDof => Some("dof"),
            Self::BadRcond(_) => Some("rcond"),
            Self::NotFinite => None,
            Self::Shape { name, .. } => Some(name),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_finite_difference_of_projection() -> Result<(), InteractionError> {
        // Point P in the camera frame; camera moves with twist v for dt: P' = exp(v dt)^-1 P.
        let p = nalgebra::Vector3::new(0.12, -0.07, 1.3);
        let pts = [[p.x / p.z, p.y / p.z]];
        let l = interaction_matrix(&pts, &Depths::Uniform(p.z))?;
        let h = 1e-6;
        for j in 0..6 {
            let mut v = [0.0; 6];
            v[j] = h;
            let m = crate::geometry::inverse_rigid(&crate::geometry::se3_exp(&v));
            let q = m * nalgebra::Vector4::new(p.x, p.y, p.z, 1.0);
            let dx = (q.x / q.z - pts[0][0]) / h;
            let dy = (q.y / q.z - pts[0][1]) / h;
            assert!(
                (dx - l[(0, j)]).abs() < 1e-5,
                "col {j}: {dx} vs {}",
                l[(0, j)]
            );
            assert!(
                (dy - l[(1, j)]).abs() < 1e-5,
                "col {j}: {dy} vs {}",
                l[(1, j)]
            );
        }
        Ok(())
    }

    #[test]
    fn bad_depths_and_dofs() {
        let pts = vec![[0.0, 0.0]; 3];
        assert!(interaction_matrix(&pts, &Depths::Uniform(0.0)).is_err());
        assert!(interaction_matrix(&pts, &Depths::PerPoint(vec![1.0, 1.0])).is_err());
        assert!(interaction_matrix(&pts, &Depths::PerPoint(vec![1.0, -1.0, 1.0])).is_err());
        assert!(DofMask::from_names(&["tx", "qq"]).is_err());
        assert!(DofMask::from_names(&["tx", "tx"]).is_err());
        assert!(DofMask::from_names::<&str>(&[]).is_err());
        assert_eq!(
            "tx, ty,tz,rx,rz".parse::<DofMask>(),
            Ok(DofMask([true, true, true, true, false, true]))
        );
    }
}
