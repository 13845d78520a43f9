//! Rotation between two views of a planar contour by Taylor-linearized least
//! squares in the Fourier domain (paper §3.2, eqs. 6–17, Algorithm 2).
//!
//! The rotation `R` (= `dRc`, the current camera orientation in the desired
//! frame) maps current points to desired ones by the infinite homography
//! `x_d = π(R·[x_c, y_c, 1]ᵀ)`. Linearized about the identity,
//! `R ≈ I + [ω]×` moves a point by
//!
//! ```text
//! Δx = −ωx·x·y + ωy·(1 + x²) − ωz·y
//! Δy = −ωx·(1 + y²) + ωy·x·y + ωz·x
//! ```
//!
//! (for a rotation about x only this is the paper's eqs. 11–12 with
//! `r8 = ωx`, `r6 = −ωx`, `r9 ≈ 1`). In complex form `Δz = Σ_j ω_j b_j` with
//! `b_x = −xy − i(1+y²)`, `b_y = (1+x²) + i·xy`, `b_z = i·z`. The DFT of both
//! sides (pointwise products transformed directly, no convolution) for every
//! kept frequency `k ≠ 0` (dropping `k = 0` removes the constant terms, e.g.
//! `r6`, and any translation) gives two real equations per frequency:
//!
//! * model `rotation` (pure rotation, eq. 15): `D_k − Z_k = Σ_j ω_j B_{j,k}`;
//! * model `scale` (rotation + scale + translation):
//!   `D_k = σ·(Z_k + Σ_j ω_j B_{j,k})`, linear in `(σ, σω)`;
//! * model `affine` (rotation + affine rest, eqs. 16–17):
//!   `D_k = α Z_k + β conj(Z_{−k}) + Σ_j ω_j (α' B_{j,k} + β' conj(B_{j,−k}))`
//!   with `(α', β')` from the previous iteration.
//!
//! Algorithm 2: solve, compose `R ← exp([ω]×)·R`, re-warp the *original*
//! current contour by the exact homography, repeat until `‖ω‖` is below the
//! tolerance.

use std::str::FromStr;

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use num_complex::Complex64;
use thiserror::Error;

use crate::contour::{check_same_length, ContourError};
use crate::descriptors::{lowest_frequencies, to_complex, FftPair};
use crate::geometry::{check_rotation, so3_exp, so3_log, warp_rotation_into, GeometryError};
use crate::Point2;

const MAX_UNKNOWNS: usize = 7;
/// Largest Gauss–Newton update per iteration (radians).
const MAX_STEP: f64 = 0.5;
type Normal = SMatrix<f64, MAX_UNKNOWNS, MAX_UNKNOWNS>;
type Rhs = SVector<f64, MAX_UNKNOWNS>;

/// The most iterations [`RotationOptions::max_iterations`] may ask for (the
/// estimate converges in a few tens; the bound keeps a call short).
pub const MAX_ITERATIONS: usize = 10_000;

/// Errors of the rotation estimation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RotationError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// The call was interrupted ([`crate::interrupt`]; Python's `KeyboardInterrupt`).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    /// An invalid contour.
    #[error(transparent)]
    Contour(#[from] ContourError),
    /// An invalid rotation or a warp behind the camera.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// Unknown axes name.
    #[error(
        "unknown axes {0:?}; expected a combination of x, y, z such as \"x\", \"xy\" or \"xyz\""
    )]
    UnknownAxes(String),
    /// Unknown model name.
    #[error("unknown model {0:?}; expected \"pure\", \"rotation\", \"scale\", \"affine\" or \"general\"")]
    UnknownModel(String),
    /// Frequency count out of range.
    #[error("frequencies must be between {min} and N − 1 = {max}, got {got}")]
    BadFrequencies {
        /// Smallest allowed count.
        min: usize,
        /// Largest allowed count.
        max: usize,
        /// Requested.
        got: usize,
    },
    /// Bad iteration settings.
    #[error("{name} must be {expected}, got {}", crate::Shown(*value))]
    BadSetting {
        /// Parameter.
        name: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value.
        value: f64,
    },
    /// The least-squares system was singular (e.g. too few frequencies).
    #[error("the linearized system is singular: the contour does not constrain the rotation (use more frequencies or fewer axes)")]
    Singular,
}

/// The rotation axes to estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Axes(pub [bool; 3]);

impl Axes {
    /// Number of axes.
    pub fn count(&self) -> usize {
        self.0.iter().filter(|&&b| b).count()
    }
    /// Does it include axis `i` (0 = x, 1 = y, 2 = z)?
    pub fn has(&self, i: usize) -> bool {
        self.0.get(i).copied().unwrap_or(false)
    }
}

impl FromStr for Axes {
    type Err = RotationError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut a = [false; 3];
        if s.is_empty() {
            return Err(RotationError::UnknownAxes(s.into()));
        }
        for ch in s.chars() {
            let i = match ch {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => return Err(RotationError::UnknownAxes(s.into())),
            };
            if a[i] {
                return Err(RotationError::UnknownAxes(s.into()));
            }
            a[i] = true;
        }
        Ok(Axes(a))
    }
}

/// What else, besides the rotation, may differ between the views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotationModel {
    /// Pure rotation, nothing else moves: every frequency including `k = 0` is used.
    Pure,
    /// Rotation plus an image translation (`k = 0` dropped, which removes `r6`): the paper's eq. 15.
    Rotation,
    /// Rotation, then a scale (and translation): exact for a fronto-parallel desired view.
    Scale,
    /// Rotation, then a 2×2 affine map (and translation): the paper's eqs. 16–17.
    Affine,
}

impl RotationModel {
    /// Parses a name; `general` means `affine` without a z axis and `scale` with one
    /// (a free affine rest would absorb a rotation about z).
    pub fn parse(s: &str, axes: Axes) -> Result<Self, RotationError> {
        match s {
            "pure" => Ok(RotationModel::Pure),
            "rotation" => Ok(RotationModel::Rotation),
            "scale" => Ok(RotationModel::Scale),
            "affine" => Ok(RotationModel::Affine),
            "general" => Ok(if axes.has(2) {
                RotationModel::Scale
            } else {
                RotationModel::Affine
            }),
            other => Err(RotationError::UnknownModel(other.into())),
        }
    }
}

/// Settings of [`RotationEstimator::estimate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotationOptions {
    /// Axes to estimate.
    pub axes: Axes,
    /// Model of the rest of the motion.
    pub model: RotationModel,
    /// Keep the `K` lowest nonzero |k| (None = all `N − 1`).
    pub frequencies: Option<usize>,
    /// Iteration cap (≥ 1).
    pub max_iterations: usize,
    /// Stop when the update `‖ω‖` is below this (radians).
    pub tolerance: f64,
    /// Starting rotation (default identity).
    pub initial: Option<Matrix3<f64>>,
    /// Record θu after every iteration in [`RotationEstimate::history`] (allocates).
    pub record_history: bool,
}

impl Default for RotationOptions {
    fn default() -> Self {
        Self {
            axes: Axes([true, true, false]),
            model: RotationModel::Affine,
            frequencies: None,
            max_iterations: 50,
            tolerance: 1e-7_f64.to_radians(),
            initial: None,
            record_history: true,
        }
    }
}

/// The result of a rotation estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationEstimate {
    /// `R = dRc`: `x_d ≈ π(R·[x_c; 1])` (after the rest of the motion).
    pub matrix: Matrix3<f64>,
    /// θu of `R`, radians.
    pub theta_u: Vector3<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// True if the update fell below the tolerance.
    pub converged: bool,
    /// The scale of the rest of the motion (σ, or `sqrt|det A|` for affine; 1 for pure rotation).
    pub scale: f64,
    /// θu (radians) after each iteration (empty unless `record_history`).
    pub history: Vec<Vector3<f64>>,
}

/// A reusable estimator: FFT plans and buffers for one contour length.
#[derive(Debug, Clone)]
pub struct RotationEstimator {
    n: usize,
    desired: Vec<Point2>,
    fft: FftPair,
    desired_spec: Vec<Complex64>,
    warped: Vec<Point2>,
    z_spec: Vec<Complex64>,
    b_spec: [Vec<Complex64>; 3],
    freq: Vec<usize>,
    freq_key: Option<(Option<usize>, bool)>,
}

impl RotationEstimator {
    /// Prepares an estimator for `desired` (finite, `N ≥ 8`).
    pub fn new(desired: &[Point2]) -> Result<Self, RotationError> {
        crate::contour::validate(desired, "desired")?;
        let n = desired.len();
        // measured at 144–196 bytes per point by `tests/memory_budget.rs`
        crate::memory::reserve_points("desired", n, 256)?;
        let mut fft = FftPair::new(n);
        let mut desired_spec = vec![Complex64::new(0.0, 0.0); n];
        to_complex(desired, &mut desired_spec);
        fft.forward(&mut desired_spec);
        let zero = vec![Complex64::new(0.0, 0.0); n];
        Ok(Self {
            n,
            desired: desired.to_vec(),
            fft,
            desired_spec,
            warped: vec![[0.0; 2]; n],
            z_spec: zero.clone(),
            b_spec: [zero.clone(), zero.clone(), zero],
            freq: Vec::new(),
            freq_key: None,
        })
    }

    /// The desired contour.
    pub fn desired(&self) -> &[Point2] {
        &self.desired
    }

    /// Checks a frequency count for this contour length (the K lowest nonzero |k|).
    pub fn check_frequencies(&mut self, k: Option<usize>) -> Result<(), RotationError> {
        self.select(k, false)
    }

    fn select(&mut self, k: Option<usize>, keep_dc: bool) -> Result<(), RotationError> {
        let max = if keep_dc { self.n } else { self.n - 1 };
        let want = k.unwrap_or(max);
        if want < 1 || want > max {
            return Err(RotationError::BadFrequencies {
                min: 1,
                max,
                got: want,
            });
        }
        let key = (k, keep_dc);
        if self.freq_key != Some(key) {
            // the K lowest |k| (index 0 first in that order; skipped unless keep_dc)
            let skip = usize::from(!keep_dc);
            self.freq = lowest_frequencies(self.n, want + skip)
                .into_iter()
                .skip(skip)
                .collect();
            self.freq_key = Some(key);
        }
        Ok(())
    }

    /// Estimates `R = dRc` between `current` and the desired contour (same order).
    ///
    /// The unknown is `θ = θu(R)` restricted to the chosen axes (the other
    /// components keep their initial value); each Gauss–Newton step uses the
    /// left Jacobian `J_l(θ)` of SO(3) to map a change of θ to the
    /// infinitesimal rotation of the linearization.
    pub fn estimate(
        &mut self,
        current: &[Point2],
        opts: &RotationOptions,
    ) -> Result<RotationEstimate, RotationError> {
        check_same_length(current, "current", &self.desired, "desired")?;
        crate::contour::validate(current, "current")?;
        if !(1..=MAX_ITERATIONS).contains(&opts.max_iterations) {
            return Err(RotationError::BadSetting {
                name: "max_iterations",
                expected: "between 1 and 10000 (MAX_ITERATIONS)",
                value: opts.max_iterations as f64,
            });
        }
        if !(opts.tolerance.is_finite() && opts.tolerance > 0.0) {
            return Err(RotationError::BadSetting {
                name: "tolerance",
                expected: "a positive finite angle",
                value: opts.tolerance,
            });
        }
        if opts.axes.count() == 0 {
            return Err(RotationError::UnknownAxes(String::new()));
        }
        self.select(opts.frequencies, opts.model == RotationModel::Pure)?;
        let r0 = opts.initial.unwrap_or_else(Matrix3::identity);
        check_rotation(&r0, "initial")?;
        let mut theta = so3_log(&r0);
        if opts.initial.is_none() && opts.axes.has(2) {
            // A global start for the rotation about the optical axis: the argument of
            // the best complex scale D ≈ α·Z over the kept frequencies (an in-plane
            // rotation multiplies every descriptor by e^{iθ}). Without it a large
            // in-plane rotation (≥ 75°) converged to its 180° twin with σ < 0.
            self.spectra(current, &Matrix3::identity())?;
            let (mut num, mut den) = (Complex64::new(0.0, 0.0), 0.0);
            for &k in &self.freq {
                num += self.desired_spec[k] * self.z_spec[k].conj();
                den += self.z_spec[k].norm_sqr();
            }
            if den > 0.0 && num.norm() > 0.0 {
                theta.z = num.arg();
            }
        }
        let mut history = Vec::new();
        let mut converged = false;
        let mut scale = 1.0;
        // affine rest of the previous iteration (α', β'), first fitted with ω = 0
        let mut ab = (Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0));
        if opts.model == RotationModel::Affine {
            self.spectra(current, &so3_exp(&theta))?;
            if let Some(x) = self.solve(opts, &Matrix3::identity(), ab, true) {
                ab = (Complex64::new(x[0], x[1]), Complex64::new(x[2], x[3]));
            }
        }
        let mut iterations = 0;
        'outer: for _ in 0..opts.max_iterations {
            crate::interrupt::poll()?;
            iterations += 1;
            self.spectra(current, &so3_exp(&theta))?;
            let jl = crate::geometry::left_jacobian(&theta);
            let x = self
                .solve(opts, &jl, ab, false)
                .ok_or(RotationError::Singular)?;
            let (mut dtheta, s) = unpack(opts, &x, &mut ab);
            scale = s;
            if !dtheta.iter().all(|v| v.is_finite()) {
                return Err(RotationError::Singular);
            }
            // Trust region: at most MAX_STEP per iteration, and halve the step while
            // the warp would put a point behind the camera.
            let norm = dtheta.norm();
            if norm > MAX_STEP {
                dtheta *= MAX_STEP / norm;
            }
            let mut halvings = 0;
            while warp_rotation_into(current, &so3_exp(&(theta + dtheta)), &mut self.warped)
                .is_err()
            {
                halvings += 1;
                if halvings > 30 {
                    break 'outer;
                }
                dtheta *= 0.5;
            }
            theta += dtheta;
            if opts.record_history {
                history.push(theta);
            }
            if dtheta.norm() < opts.tolerance {
                converged = true;
                break;
            }
        }
        let matrix = so3_exp(&theta);
        Ok(RotationEstimate {
            matrix,
            theta_u: so3_log(&matrix),
            iterations,
            converged,
            scale,
            history,
        })
    }

    /// Warps `current` by `r` and computes the spectra of the warped contour and of the
    /// three infinitesimal-rotation fields `b_x, b_y, b_z` evaluated on it.
    fn spectra(&mut self, current: &[Point2], r: &Matrix3<f64>) -> Result<(), RotationError> {
        warp_rotation_into(current, r, &mut self.warped)?;
        to_complex(&self.warped, &mut self.z_spec);
        self.fft.forward(&mut self.z_spec);
        for a in 0..3 {
            for (b, p) in self.b_spec[a].iter_mut().zip(&self.warped) {
                let (x, y) = (p[0], p[1]);
                *b = match a {
                    0 => Complex64::new(-x * y, -(1.0 + y * y)),
                    1 => Complex64::new(1.0 + x * x, x * y),
                    _ => Complex64::new(-y, x),
                };
            }
            let (fft, buf) = (&mut self.fft, &mut self.b_spec[a]);
            fft.forward(buf);
        }
        Ok(())
    }

    /// Accumulates and solves the normal equations of the real-form system
    /// (two rows per kept frequency). The column of active axis `a` is
    /// `Σ_b B_b·J_l[b, a]`. `rest_only`: only the affine rest (α, β), ω = 0.
    fn solve(
        &self,
        opts: &RotationOptions,
        jl: &Matrix3<f64>,
        ab: (Complex64, Complex64),
        rest_only: bool,
    ) -> Option<Rhs> {
        let n = self.n;
        let model = if rest_only {
            RotationModel::Affine
        } else {
            opts.model
        };
        let mut axes = [0usize; 3];
        let mut na = 0;
        if !rest_only {
            for a in 0..3 {
                if opts.axes.has(a) {
                    axes[na] = a;
                    na += 1;
                }
            }
        }
        let n_rest = match model {
            RotationModel::Pure | RotationModel::Rotation => 0,
            RotationModel::Scale => 1,
            RotationModel::Affine => 4,
        };
        let p = n_rest + na;
        let mut ata = Normal::zeros();
        let mut atb = Rhs::zeros();
        let mut cols = [Complex64::new(0.0, 0.0); MAX_UNKNOWNS];
        for &k in &self.freq {
            let kr = (n - k) % n;
            let z = self.z_spec[k];
            let d = self.desired_spec[k];
            let mut c = 0;
            let target = match model {
                RotationModel::Pure | RotationModel::Rotation => d - z,
                RotationModel::Scale => {
                    cols[c] = z;
                    c += 1;
                    d
                }
                RotationModel::Affine => {
                    let zr = self.z_spec[kr].conj();
                    cols[c] = z;
                    cols[c + 1] = z * Complex64::i();
                    cols[c + 2] = zr;
                    cols[c + 3] = zr * Complex64::i();
                    c += 4;
                    d
                }
            };
            for &a in &axes[..na] {
                let mut b = Complex64::new(0.0, 0.0);
                let mut br = Complex64::new(0.0, 0.0);
                for m in 0..3 {
                    b += self.b_spec[m][k] * jl[(m, a)];
                    br += self.b_spec[m][kr] * jl[(m, a)];
                }
                cols[c] = match model {
                    RotationModel::Affine => ab.0 * b + ab.1 * br.conj(),
                    _ => b,
                };
                c += 1;
            }
            for part in 0..2 {
                let val = |z: Complex64| if part == 0 { z.re } else { z.im };
                let t = val(target);
                for i in 0..p {
                    let ci = val(cols[i]);
                    atb[i] += ci * t;
                    for j in i..p {
                        ata[(i, j)] += ci * val(cols[j]);
                    }
                }
            }
        }
        for i in 0..p {
            for j in 0..i {
                ata[(i, j)] = ata[(j, i)];
            }
        }
        let diag_mean = (0..p).map(|i| ata[(i, i)]).sum::<f64>() / p.max(1) as f64;
        if !(diag_mean > 0.0 && diag_mean.is_finite()) {
            return None;
        }
        for i in p..MAX_UNKNOWNS {
            ata[(i, i)] = diag_mean;
        }
        let svd = nalgebra::SVD::try_new(
            ata,
            true,
            true,
            f64::EPSILON,
            crate::geometry::SVD_MAX_ITERATIONS,
        )?;
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        if !(smin > 1e-14 * smax) {
            return None;
        }
        match svd.solve(&atb, 1e-14 * smax) {
            Ok(x) if x.iter().all(|v| v.is_finite()) => Some(x),
            _ => None,
        }
    }
}

/// Splits the solution into the θ update and the scale; updates the affine rest.
fn unpack(opts: &RotationOptions, x: &Rhs, ab: &mut (Complex64, Complex64)) -> (Vector3<f64>, f64) {
    let mut w = Vector3::zeros();
    let (offset, scale) = match opts.model {
        RotationModel::Pure | RotationModel::Rotation => (0, 1.0),
        RotationModel::Scale => (1, x[0]),
        RotationModel::Affine => {
            *ab = (Complex64::new(x[0], x[1]), Complex64::new(x[2], x[3]));
            let det = ab.0.norm_sqr() - ab.1.norm_sqr();
            (4, det.abs().sqrt())
        }
    };
    let mut c = offset;
    for a in 0..3 {
        if opts.axes.has(a) {
            w[a] = x[c];
            c += 1;
        }
    }
    if opts.model == RotationModel::Scale && scale.abs() > 1e-300 {
        w /= scale;
    }
    (w, scale)
}

/// One-shot [`RotationEstimator::estimate`].
pub fn estimate_rotation(
    current: &[Point2],
    desired: &[Point2],
    opts: &RotationOptions,
) -> Result<RotationEstimate, RotationError> {
    RotationEstimator::new(desired)?.estimate(current, opts)
}

/// Taylor approximation of the rotation warp `x' = π(exp([ω]×)·[x, y, 1]ᵀ)` in ω.
///
/// `order = 1` is the linearization above; `order = 2` adds the second-order
/// terms (from `exp ≈ I + W + W²/2` and `1/(1+a) ≈ 1 − a + a²`). Used for the
/// paper's Fig. 1c.
pub fn taylor_warp(
    points: &[Point2],
    theta_u: &Vector3<f64>,
    order: usize,
) -> Result<Vec<Point2>, RotationError> {
    if !(1..=2).contains(&order) {
        return Err(RotationError::BadSetting {
            name: "order",
            expected: "1 or 2",
            value: order as f64,
        });
    }
    crate::geometry::check_rotation_vector(theta_u, "theta_u")?;
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(RotationError::Geometry(GeometryError::NonFinite {
            name: "points",
        }));
    }
    let w = crate::geometry::skew(theta_u);
    let w2 = w * w * 0.5;
    let warped = points.iter().map(|p| {
        let x0 = Vector3::new(p[0], p[1], 1.0);
        let a1 = w * x0;
        let a2 = w2 * x0;
        let (c1, c2) = (a1.z, a2.z);
        let f = |n0: f64, n1: f64, n2: f64| {
            let first = n0 + (n1 - n0 * c1);
            if order == 1 {
                first
            } else {
                first + (n2 - n1 * c1 + n0 * (c1 * c1 - c2))
            }
        };
        [f(x0.x, a1.x, a2.x), f(x0.y, a1.y, a2.y)]
    });
    Ok(crate::memory::try_collect(points.len(), warped, "points")?)
}

impl RotationError {
    /// The argument the error is about (`axes`, `model`, `frequencies`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Interrupted(e) => e.parameter(),
            Self::Contour(e) => e.parameter(),
            Self::Geometry(e) => e.parameter(),
            Self::UnknownAxes(_) => Some("axes"),
            Self::UnknownModel(_) => Some("model"),
            Self::BadFrequencies { .. } => Some("frequencies"),
            Self::BadSetting { name, .. } => Some(name),
            Self::Singular => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::warp_rotation;
    use proptest::prelude::*;

    fn contour(n: usize, cx: f64, cy: f64) -> Vec<Point2> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let r = 0.1 * (1.0 + 0.25 * (3.0 * t).cos() + 0.1 * (2.0 * t).sin());
                [cx + r * t.cos(), cy + r * t.sin()]
            })
            .collect()
    }

    #[test]
    fn linearization_error_is_second_order() -> Result<(), RotationError> {
        let pts = contour(64, 0.05, -0.03);
        let axis = Vector3::new(0.6, -0.3, 0.2).normalize();
        let mut errs = Vec::new();
        for &a in &[1e-2, 5e-3, 2.5e-3] {
            let w = axis * a;
            let exact = warp_rotation(&pts, &so3_exp(&w))?;
            let lin = taylor_warp(&pts, &w, 1)?;
            let quad = taylor_warp(&pts, &w, 2)?;
            let e1 = exact
                .iter()
                .zip(&lin)
                .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(0.0, f64::max);
            let e2 = exact
                .iter()
                .zip(&quad)
                .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
                .fold(0.0, f64::max);
            errs.push((e1, e2));
        }
        // halving the angle divides the first-order error by ~4 and the second-order by ~8
        for w in errs.windows(2) {
            let r1 = w[0].0 / w[1].0;
            let r2 = w[0].1 / w[1].1;
            assert!((r1 - 4.0).abs() < 0.2, "first-order ratio {r1}");
            assert!((r2 - 8.0).abs() < 0.5, "second-order ratio {r2}");
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn recovers_pure_rotations(w in proptest::array::uniform3(-0.5f64..0.5), cx in -0.2f64..0.2, cy in -0.2f64..0.2) {
            let desired = contour(96, cx, cy);
            let wv = Vector3::from(w);
            prop_assume!(wv.norm() < 0.5);
            // desired = π(R·current) with R = exp(w): current = π(Rᵀ·desired)
            let r = so3_exp(&wv);
            let current = warp_rotation(&desired, &r.transpose()).map_err(|e| TestCaseError::fail(e.to_string()))?;
            // pure rotation, all axes, every frequency
            let opts = RotationOptions { axes: Axes([true; 3]), model: RotationModel::Pure, ..Default::default() };
            let est = estimate_rotation(&current, &desired, &opts).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(est.converged);
            prop_assert!((est.theta_u - wv).norm() < 1e-8, "{:?} vs {:?}", est.theta_u, wv);
            // rotation about x and y only with the affine rest of eqs. 16-17 (k = 0 dropped)
            let wxy = Vector3::new(wv.x, wv.y, 0.0);
            let current = warp_rotation(&desired, &so3_exp(&wxy).transpose()).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let opts = RotationOptions { axes: Axes([true, true, false]), model: RotationModel::Affine, ..Default::default() };
            let est = estimate_rotation(&current, &desired, &opts).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!((est.theta_u - wxy).norm() < 1e-8, "{:?} vs {:?}", est.theta_u, wxy);
        }
    }
}
