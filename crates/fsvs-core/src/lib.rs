//! # fsvs-core
//!
//! Frequency-domain visual servoing on planar contours: the pure Rust core of
//! `fsvs` (no Python). It holds the real-time pieces:
//!
//! * [`camera`]: pinhole intrinsics, pixel ↔ normalized coordinates;
//! * [`contour`]: validation, orientation, area, centroid, arc-length resampling;
//! * [`descriptors`]: Fourier descriptors `Z_k = Σ z_n e^{-2πikn/N}` with cached FFT plans;
//! * [`shift`]: the cyclic-shift search (`similarity`, `phase`, `affine`) in O(N log N);
//! * [`image`]: grey images, polygon rendering, sub-pixel contour extraction;
//! * [`geometry`]: SE(3)/SO(3) exponential and logarithm, projection, homographies;
//! * [`interaction`]: the point interaction matrix, pseudo-inverses, DOF masks;
//! * [`moments`]: region moments of a contour, Tahri–Chaumette features and their interaction matrix;
//! * [`correspondence`]: the alignment step (given, shift search or registration) of the laws
//!   that compare points one to one;
//! * [`registration`]: homography and pose between two contours without correspondences;
//! * [`rotation`]: the Fourier–Taylor rotation estimate (paper §3.2, Algorithm 2);
//! * [`interrupt`]: cooperative interruption of the long calls (Ctrl-C);
//! * [`memory`]: fallible allocation of the buffers sized by the input (`AllocError`);
//! * [`laws`]: the control laws (IBVS, Fourier IBVS, correspondence-free IBVS,
//!   straight-line servo, path following).
//!
//! Conventions (docs/conventions.md): camera frame x right,
//! y down, z forward; normalized coordinates `x = X/Z`, `y = Y/Z`; velocity
//! screws `(vx, vy, vz, ωx, ωy, ωz)` of the camera in the camera frame (m/s,
//! rad/s); contours are slices of `[x, y]` points.
#![deny(missing_docs)]

pub mod camera;
pub mod contour;
pub mod correspondence;
pub mod descriptors;
pub mod geometry;
pub mod image;
pub mod interaction;
pub mod interrupt;
pub mod laws;
mod linalg;
pub mod memory;
pub mod moments;
pub mod registration;
pub mod rotation;
pub mod shift;
#[cfg(test)]
mod test_rng;

/// A 2D point `[x, y]` (normalized image coordinates unless stated otherwise).
pub type Point2 = [f64; 2];

/// A camera velocity screw `(vx, vy, vz, ωx, ωy, ωz)` in the camera frame, m/s and rad/s.
pub type Twist = [f64; 6];

/// A value for an error message: as `{}` for ordinary magnitudes, in the shortest
/// exponent form (`5e-324`, `1e300`) for very small or very large ones, where `{}`
/// would print hundreds of digits (or a tiny value that reads as 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:?}", self.0)
        }
    }
}
