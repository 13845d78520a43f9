//! Cyclic-shift search between two contours (the correspondence of paper §3.1).
//!
//! Convention: the estimate `s` means `desired[m]` corresponds to
//! `current[(m + s) mod N]`, i.e. `numpy.roll(current, -s, axis=0)` is aligned
//! with `desired`. With centred contours `c̃`, `d̃` (mean removed), three scores
//! are computed for all `N` shifts at once with FFTs (O(N log N)):
//!
//! * `similarity`: `q(s) = |ρ(s)| / (‖c̃‖‖d̃‖)` with `ρ = IFFT(C·conj(D))/N`, the
//!   complex cross-correlation (exact under rotation + scale + translation);
//! * `phase`: `q(s) = |IFFT(R/(|R|+ε))| / (N−1)`, `R = C·conj(D)`, `R₀ = 0`
//!   (phase-only correlation, the robust form of the paper's eqs. 3–5);
//! * `affine` (default): `q(s) = 1 − r(s)/‖c̃‖²` with the least-squares residual of
//!   the best 2×2 map `r(s) = ‖c̃‖² − tr(M(s) G⁻¹ M(s)ᵀ)`, `M(s) = Σ_m c̃_{m+s} d̃_mᵀ`
//!   (four circular cross-correlations) and `G = Σ d̃ d̃ᵀ`; mirrors
//!   (`det M ≤ 0`) score 0.
//!
//! All scores lie in `[0, 1]`, higher is better. Among the local maxima within
//! `tie_tolerance` of the best (symmetric shapes), the one whose implied
//! in-plane rotation is smallest wins. A parabola through `q(s−1), q(s), q(s+1)`
//! gives the sub-sample offset.

use std::str::FromStr;

use num_complex::Complex64;
use thiserror::Error;

use crate::contour::{check_points, validate, ContourError};
use crate::descriptors::{to_complex, FftPair};
use crate::Point2;

/// Default relative tie tolerance between near-optimal shifts (1% of the score range).
pub const DEFAULT_TIE_TOLERANCE: f64 = 0.01;

/// Errors of the shift search.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ShiftError {
    /// A contour is invalid.
    #[error(transparent)]
    Contour(#[from] ContourError),
    /// An unknown method name.
    #[error("unknown shift method {0:?}; expected one of \"affine\", \"similarity\", \"phase\"")]
    UnknownMethod(String),
    /// Current and desired contours of different lengths.
    #[error(
        "current has {current} points but desired has {desired}; resample both to the same N \
         (fsvs.resample_contour) before the shift search"
    )]
    LengthMismatch {
        /// Points in the current contour.
        current: usize,
        /// Points in the desired contour.
        desired: usize,
    },
    /// A tie tolerance outside `[0, 1)`.
    #[error("tie_tolerance must be a finite number in [0, 1), got {0}")]
    BadTolerance(f64),
}

/// The score used to compare cyclic shifts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShiftMethod {
    /// Complex cross-correlation magnitude (rotation + scale + translation).
    Similarity,
    /// Phase-only correlation.
    Phase,
    /// Residual of the best 2×2 linear map (affine views), the default.
    Affine,
}

impl ShiftMethod {
    /// The method's name as used in files and the Python API.
    pub fn name(self) -> &'static str {
        match self {
            ShiftMethod::Similarity => "similarity",
            ShiftMethod::Phase => "phase",
            ShiftMethod::Affine => "affine",
        }
    }
}

impl FromStr for ShiftMethod {
    type Err = ShiftError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "similarity" => Ok(ShiftMethod::Similarity),
            "phase" => Ok(ShiftMethod::Phase),
            "affine" => Ok(ShiftMethod::Affine),
            other => Err(ShiftError::UnknownMethod(other.to_string())),
        }
    }
}

/// The result of a shift search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftEstimate {
    /// Integer shift `s ∈ [0, N)`: `desired[m] ↔ current[(m + s) mod N]`.
    pub shift: usize,
    /// Sub-sample shift `s + δ`, `|δ| ≤ 0.5` (equal to `shift` without refinement).
    pub offset: f64,
    /// Score `q(s) ∈ [0, 1]` of the chosen shift (1 = perfect fit).
    pub score: f64,
    /// In-plane rotation implied by the chosen shift, radians (positive from x towards y).
    pub rotation: f64,
}

/// A reusable shift search against one desired contour: the desired spectra
/// and all work buffers are computed once; [`ShiftEstimator::estimate`]
/// allocates nothing.
#[derive(Debug, Clone)]
pub struct ShiftEstimator {
    method: ShiftMethod,
    n: usize,
    fft: FftPair,
    /// Spectrum of the centred desired contour `D_k` (`D_0 = 0`).
    d_spec: Vec<Complex64>,
    /// `½·D_{−k}` (`D_{−k} = conj(Fd_x) + i·conj(Fd_y)`, the affine correlation
    /// kernel), with the ½ of `Fc_x = (C_k + conj C_{−k})/2` folded in (exact).
    kern_x: Vec<Complex64>,
    /// `−½i·D_{−k}`: the kernel for `Fc_y = (C_k − conj C_{−k})/(2i)` (exact).
    kern_y: Vec<Complex64>,
    d_energy: f64,
    g_inv: [[f64; 2]; 2],
    buf_c: Vec<Complex64>,
    buf_a: Vec<Complex64>,
    buf_b: Vec<Complex64>,
    quality: Vec<f64>,
    /// Per shift, a complex number whose argument is the implied in-plane rotation
    /// (`atan2` is evaluated only for the few tie candidates, not for all `N` shifts).
    rot_vec: Vec<Complex64>,
    /// `arg(rot_vec)`, filled on demand by [`ShiftEstimator::rotations`].
    rotation: Vec<f64>,
    tie_tolerance: f64,
    refine: bool,
}

impl ShiftEstimator {
    /// Prepares a search against `desired` (validated: finite, `N ≥ 8`, non-zero area).
    pub fn new(desired: &[Point2], method: ShiftMethod) -> Result<Self, ShiftError> {
        validate(desired, "desired")?;
        let n = desired.len();
        let mut fft = FftPair::new(n);
        let m = crate::contour::mean(desired);
        let centred: Vec<Point2> = desired.iter().map(|p| [p[0] - m[0], p[1] - m[1]]).collect();
        let mut d_spec = vec![Complex64::new(0.0, 0.0); n];
        to_complex(&centred, &mut d_spec);
        fft.forward(&mut d_spec);
        d_spec[0] = Complex64::new(0.0, 0.0);
        let d_rev = (0..n).map(|k| d_spec[(n - k) % n]);
        let kern_x: Vec<Complex64> = d_rev.clone().map(|d| d * 0.5).collect();
        let kern_y: Vec<Complex64> = d_rev
            .map(|d| Complex64::new(0.5 * d.im, -0.5 * d.re))
            .collect();
        let (mut gxx, mut gxy, mut gyy) = (0.0, 0.0, 0.0);
        for p in &centred {
            gxx += p[0] * p[0];
            gxy += p[0] * p[1];
            gyy += p[1] * p[1];
        }
        let det = gxx * gyy - gxy * gxy;
        if !(det > 0.0 && det.is_finite()) {
            return Err(ShiftError::Contour(ContourError::Degenerate {
                name: "desired",
                area: 0.0,
                extent: (gxx + gyy).sqrt(),
            }));
        }
        let g_inv = [[gyy / det, -gxy / det], [-gxy / det, gxx / det]];
        Ok(Self {
            method,
            n,
            fft,
            d_spec,
            kern_x,
            kern_y,
            d_energy: gxx + gyy,
            g_inv,
            buf_c: vec![Complex64::new(0.0, 0.0); n],
            buf_a: vec![Complex64::new(0.0, 0.0); n],
            buf_b: vec![Complex64::new(0.0, 0.0); n],
            quality: vec![0.0; n],
            rot_vec: vec![Complex64::new(0.0, 0.0); n],
            rotation: vec![0.0; n],
            tie_tolerance: DEFAULT_TIE_TOLERANCE,
            refine: true,
        })
    }

    /// Sets the tie tolerance (in score units, default 0.01) for symmetric shapes.
    pub fn set_tie_tolerance(&mut self, tol: f64) -> Result<(), ShiftError> {
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(ShiftError::BadTolerance(tol));
        }
        self.tie_tolerance = tol;
        Ok(())
    }

    /// Turns the sub-sample (parabola) refinement on or off (default on).
    pub fn set_refine(&mut self, refine: bool) {
        self.refine = refine;
    }

    /// The score method.
    pub fn method(&self) -> ShiftMethod {
        self.method
    }

    /// Number of points `N` of the desired contour.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True if `N == 0` (never, for a constructed estimator).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Scores `q(s)` of every shift from the last [`estimate`](Self::estimate) call.
    pub fn scores(&self) -> &[f64] {
        &self.quality
    }

    /// Implied in-plane rotation of every shift (radians) from the last call.
    ///
    /// Computed on demand (`N` `atan2`s): the search itself only evaluates the
    /// rotation of its tie candidates.
    pub fn rotations(&mut self) -> &[f64] {
        for (r, z) in self.rotation.iter_mut().zip(&self.rot_vec) {
            *r = z.arg();
        }
        &self.rotation
    }

    /// Computes the score of every shift for `current` (same `N`, finite).
    ///
    /// `checked = false` skips the per-point finiteness check, for callers that
    /// have just validated `current` (a non-finite point then still fails, as a
    /// non-finite energy: no panic, only another error message).
    fn compute_scores(&mut self, current: &[Point2], checked: bool) -> Result<(), ShiftError> {
        if current.len() != self.n {
            return Err(ShiftError::LengthMismatch {
                current: current.len(),
                desired: self.n,
            });
        }
        if checked {
            check_points(current, "current")?;
        }
        let n = self.n;
        let nf = n as f64;
        let m = crate::contour::mean(current);
        let mut c_energy = 0.0;
        for (b, p) in self.buf_c.iter_mut().zip(current) {
            let (x, y) = (p[0] - m[0], p[1] - m[1]);
            c_energy += x * x + y * y;
            *b = Complex64::new(x, y);
        }
        if !(c_energy > 0.0 && c_energy.is_finite()) {
            return Err(ShiftError::Contour(ContourError::Degenerate {
                name: "current",
                area: 0.0,
                extent: c_energy.sqrt(),
            }));
        }
        self.fft.forward(&mut self.buf_c);
        self.buf_c[0] = Complex64::new(0.0, 0.0);
        match self.method {
            ShiftMethod::Similarity => {
                for k in 0..n {
                    self.buf_a[k] = self.buf_c[k] * self.d_spec[k].conj();
                }
                self.fft.inverse(&mut self.buf_a);
                let norm = 1.0 / (nf * (c_energy * self.d_energy).sqrt());
                for ((q, rv), &a) in self
                    .quality
                    .iter_mut()
                    .zip(&mut self.rot_vec)
                    .zip(&self.buf_a)
                {
                    let r = a * norm;
                    *q = r.norm().min(1.0);
                    *rv = r;
                }
            }
            ShiftMethod::Phase => {
                // |R_k| is computed once (`hypot` is costly) and kept in `quality`,
                // which is overwritten with the scores below.
                let mut max_mag: f64 = 0.0;
                let spectra = self.buf_c.iter().zip(&self.d_spec);
                for ((a, mag), (&c, &d)) in
                    self.buf_a.iter_mut().zip(&mut self.quality).zip(spectra)
                {
                    let r = c * d.conj();
                    *mag = r.norm();
                    max_mag = max_mag.max(*mag);
                    *a = r;
                }
                let eps = 1e-6 * max_mag + f64::MIN_POSITIVE;
                self.buf_a[0] = Complex64::new(0.0, 0.0);
                for (z, &mag) in self.buf_a.iter_mut().zip(&self.quality).skip(1) {
                    *z /= mag + eps;
                }
                self.fft.inverse(&mut self.buf_a);
                let norm = 1.0 / (nf - 1.0);
                for ((q, rv), &a) in self
                    .quality
                    .iter_mut()
                    .zip(&mut self.rot_vec)
                    .zip(&self.buf_a)
                {
                    let r = a * norm;
                    *q = r.norm().min(1.0);
                    *rv = r;
                }
            }
            ShiftMethod::Affine => {
                // Fc_x[k] = (C_k + conj C_{-k})/2, Fc_y[k] = (C_k - conj C_{-k})/(2i), times
                // D_{-k}; the ½ and the 1/i live in the kernels. Index k pairs with
                // (N − k) mod N: k = 0 with itself, then 1..N with N−1..1 (iterators over
                // local slices: no `% n`, no bounds checks).
                let c = &self.buf_c[..n];
                let pairs = std::iter::once(&c[0]).chain(c[1..].iter().rev());
                let kernels = self.kern_x.iter().zip(&self.kern_y);
                let outs = self.buf_a.iter_mut().zip(self.buf_b.iter_mut());
                for (((a, b), (&ck, &ckr)), (&kx, &ky)) in
                    outs.zip(c.iter().zip(pairs)).zip(kernels)
                {
                    let cr = ckr.conj();
                    *a = (ck + cr) * kx;
                    *b = (ck - cr) * ky;
                }
                self.fft.inverse(&mut self.buf_a);
                self.fft.inverse(&mut self.buf_b);
                let gi = self.g_inv;
                let inv_n = 1.0 / nf;
                let rows = self.buf_a.iter().zip(&self.buf_b);
                let outs = self.quality.iter_mut().zip(&mut self.rot_vec);
                for ((ma, mb), (q, rv)) in rows.zip(outs) {
                    let (mxx, mxy) = (ma.re * inv_n, ma.im * inv_n);
                    let (myx, myy) = (mb.re * inv_n, mb.im * inv_n);
                    // A = M G^-1
                    let a00 = mxx * gi[0][0] + mxy * gi[1][0];
                    let a01 = mxx * gi[0][1] + mxy * gi[1][1];
                    let a10 = myx * gi[0][0] + myy * gi[1][0];
                    let a11 = myx * gi[0][1] + myy * gi[1][1];
                    let det = mxx * myy - mxy * myx;
                    let explained = a00 * mxx + a01 * mxy + a10 * myx + a11 * myy;
                    let fit = (explained / c_energy).clamp(0.0, 1.0);
                    // mirrors (det ≤ 0) score 0; branch-free so the loop vectorizes
                    *q = if det > 0.0 { fit } else { 0.0 };
                    // rotation = atan2(a10 − a01, a00 + a11), evaluated on demand
                    *rv = Complex64::new(a00 + a11, a10 - a01);
                }
            }
        }
        Ok(())
    }

    /// Estimates the shift of `current` against the desired contour.
    pub fn estimate(&mut self, current: &[Point2]) -> Result<ShiftEstimate, ShiftError> {
        self.compute_scores(current, true)?;
        Ok(self.select())
    }

    /// [`estimate`](Self::estimate) for a `current` the caller has already checked
    /// (`check_points`): skips the second finiteness pass.
    pub(crate) fn estimate_prechecked(
        &mut self,
        current: &[Point2],
    ) -> Result<ShiftEstimate, ShiftError> {
        self.compute_scores(current, false)?;
        Ok(self.select())
    }

    /// Picks the shift from the scores of the last `compute_scores`.
    fn select(&self) -> ShiftEstimate {
        let n = self.n;
        let q = &self.quality;
        let best = q.iter().copied().fold(f64::MIN, f64::max);
        let threshold = best - self.tie_tolerance * best.max(f64::MIN_POSITIVE);
        // Local maxima (cyclic neighbours) at or above the threshold; among them the
        // smallest |rotation| wins, then the higher score. `atan2` is evaluated only
        // for these candidates.
        let mut chosen: Option<(usize, f64)> = None;
        for s in 0..n {
            let qs = q[s];
            if !(qs >= threshold) {
                continue;
            }
            let prev = q[if s == 0 { n - 1 } else { s - 1 }];
            let next = q[if s + 1 == n { 0 } else { s + 1 }];
            if qs >= prev && qs >= next {
                let rs = self.rot_vec[s].arg().abs();
                chosen = match chosen {
                    None => Some((s, rs)),
                    Some((c, rc)) => {
                        if rs < rc - 1e-9 || ((rs - rc).abs() <= 1e-9 && qs > q[c]) {
                            Some((s, rs))
                        } else {
                            Some((c, rc))
                        }
                    }
                };
            }
        }
        // A global maximum is always a local maximum, so `chosen` is set; fall back
        // to the arg-max anyway rather than panic.
        let s = chosen.map(|(c, _)| c).unwrap_or_else(|| {
            q.iter()
                .enumerate()
                .fold(
                    (0, f64::MIN),
                    |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
                )
                .0
        });
        let mut delta = 0.0;
        if self.refine {
            let (ym, y0, yp) = (q[(s + n - 1) % n], q[s], q[(s + 1) % n]);
            let denom = ym - 2.0 * y0 + yp;
            if denom < 0.0 && ym > 0.0 && yp > 0.0 {
                delta = (0.5 * (ym - yp) / denom).clamp(-0.5, 0.5);
            }
        }
        ShiftEstimate {
            shift: s,
            offset: s as f64 + delta,
            score: q[s],
            rotation: self.rot_vec[s].arg(),
        }
    }

    /// Scores of every shift for `current` (see the module docs), shape `(N,)`.
    pub fn score_all(&mut self, current: &[Point2]) -> Result<&[f64], ShiftError> {
        self.compute_scores(current, true)?;
        Ok(&self.quality)
    }
}

/// One-shot shift search (builds a [`ShiftEstimator`]; use the estimator in loops).
pub fn estimate_shift(
    current: &[Point2],
    desired: &[Point2],
    method: ShiftMethod,
    refine: bool,
    tie_tolerance: Option<f64>,
) -> Result<ShiftEstimate, ShiftError> {
    if current.len() != desired.len() {
        return Err(ShiftError::LengthMismatch {
            current: current.len(),
            desired: desired.len(),
        });
    }
    let mut est = ShiftEstimator::new(desired, method)?;
    est.set_refine(refine);
    if let Some(t) = tie_tolerance {
        est.set_tie_tolerance(t)?;
    }
    est.estimate(current)
}

/// The score `q(s)` of every shift, shape `(N,)`.
pub fn shift_scores(
    current: &[Point2],
    desired: &[Point2],
    method: ShiftMethod,
) -> Result<Vec<f64>, ShiftError> {
    if current.len() != desired.len() {
        return Err(ShiftError::LengthMismatch {
            current: current.len(),
            desired: desired.len(),
        });
    }
    let mut est = ShiftEstimator::new(desired, method)?;
    Ok(est.score_all(current)?.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A smooth random star-shaped contour with harmonics 2..6.
    fn blob(coef: &[(f64, f64)], n: usize, phase0: f64) -> Vec<Point2> {
        (0..n)
            .map(|i| {
                let t = phase0 + std::f64::consts::TAU * i as f64 / n as f64;
                let mut r = 1.0;
                for (h, (a, b)) in coef.iter().enumerate() {
                    let hh = (h + 2) as f64;
                    r += a * (hh * t).cos() + b * (hh * t).sin();
                }
                [r * t.cos(), r * t.sin()]
            })
            .collect()
    }

    fn roll(p: &[Point2], s: usize) -> Vec<Point2> {
        let n = p.len();
        (0..n).map(|m| p[(m + s) % n]).collect()
    }

    fn map_affine(p: &[Point2], a: [[f64; 2]; 2], b: [f64; 2]) -> Vec<Point2> {
        p.iter()
            .map(|q| {
                [
                    a[0][0] * q[0] + a[0][1] * q[1] + b[0],
                    a[1][0] * q[0] + a[1][1] * q[1] + b[1],
                ]
            })
            .collect()
    }

    /// The exactness properties compare the best score only: random blobs with small
    /// harmonics can be near-symmetric, and the default tie rule (prefer the smallest
    /// rotation within 1% of the best score) then legitimately picks a twin. The tie
    /// rule has its own tests (symmetric shapes, in the Python suite).
    const EXACT: Option<f64> = Some(1e-9);

    /// Harmonics 2..6 all present (|a_h|, |b_h| in [0.03, 0.12]): no rotational symmetry.
    fn coefs() -> impl Strategy<Value = Vec<(f64, f64)>> {
        let c = || (0.03f64..0.12, proptest::bool::ANY).prop_map(|(m, s)| if s { m } else { -m });
        proptest::collection::vec((c(), c()), 5)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn similarity_maps_all_methods_exact(
            c in coefs(), n in 32usize..160, s in 0usize..1000,
            ang in -1.0f64..1.0, scale in 0.3f64..3.0, tx in -2.0f64..2.0, ty in -2.0f64..2.0,
        ) {
            let d = blob(&c, n, 0.0);
            let s = s % n;
            let (co, si) = (scale * ang.cos(), scale * ang.sin());
            let cur = roll(&map_affine(&d, [[co, -si], [si, co]], [tx, ty]), (n - s) % n);
            // cur[m] = T(d[m - s]) so desired[m] ↔ current[m + s].
            for method in [ShiftMethod::Affine, ShiftMethod::Similarity, ShiftMethod::Phase] {
                let e = estimate_shift(&cur, &d, method, true, EXACT)
                    .map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert_eq!(e.shift, s, "method {:?}", method);
                // similarity and phase scores are symmetric about an exact integer optimum;
                // the affine residual is not quite (M(s+u) = A·Γ(u), Γ(−u) = Γ(u)ᵀ), so its
                // parabola may lean by a few thousandths of a sample.
                let tol = if method == ShiftMethod::Affine { 0.01 } else { 1e-6 };
                prop_assert!((e.offset - s as f64).abs() < tol, "method {:?} offset {} shift {}", method, e.offset, s);
                prop_assert!((e.rotation - ang).abs() < 1e-6);
            }
        }

        #[test]
        fn affine_maps_affine_exact(
            c in coefs(), n in 32usize..160, s in 0usize..1000,
            a in (0.5f64..1.5, -0.4f64..0.4, -0.4f64..0.4, 0.5f64..1.5),
        ) {
            let d = blob(&c, n, 0.0);
            let s = s % n;
            let cur = roll(&map_affine(&d, [[a.0, a.1], [a.2, a.3]], [0.3, -0.1]), (n - s) % n);
            let e = estimate_shift(&cur, &d, ShiftMethod::Affine, true, EXACT)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(e.shift, s);
            prop_assert!(e.score > 1.0 - 1e-9);
        }

        #[test]
        fn shift_is_equivariant(c in coefs(), n in 32usize..128, s in 0usize..1000, r in 0usize..1000) {
            let d = blob(&c, n, 0.0);
            let (s, r) = (s % n, r % n);
            let cur = roll(&map_affine(&d, [[0.9, 0.2], [-0.1, 1.1]], [0.0, 0.0]), s);
            let e1 = estimate_shift(&cur, &d, ShiftMethod::Affine, false, EXACT)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let e2 = estimate_shift(&roll(&cur, r), &d, ShiftMethod::Affine, false, EXACT)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!((e1.shift + n - r) % n, e2.shift);
        }
    }

    #[test]
    fn brute_force_affine_residual() -> Result<(), ShiftError> {
        let d = blob(
            &[
                (0.1, 0.05),
                (-0.08, 0.02),
                (0.03, 0.0),
                (0.0, 0.04),
                (0.02, -0.01),
            ],
            64,
            0.0,
        );
        let cur: Vec<Point2> = roll(&map_affine(&d, [[1.1, 0.3], [-0.2, 0.8]], [0.5, 0.1]), 9)
            .iter()
            .enumerate()
            .map(|(i, p)| {
                [
                    p[0] + 0.01 * (i as f64).sin(),
                    p[1] + 0.01 * (3.0 * i as f64).cos(),
                ]
            })
            .collect();
        let q = shift_scores(&cur, &d, ShiftMethod::Affine)?;
        let n = d.len();
        let mc = crate::contour::mean(&cur);
        let md = crate::contour::mean(&d);
        let ct: Vec<Point2> = cur.iter().map(|p| [p[0] - mc[0], p[1] - mc[1]]).collect();
        let dt: Vec<Point2> = d.iter().map(|p| [p[0] - md[0], p[1] - md[1]]).collect();
        let energy: f64 = ct.iter().map(|p| p[0] * p[0] + p[1] * p[1]).sum();
        for s in 0..n {
            // explicit normal equations for A (2x2): A G = M
            let (mut m, mut g) = ([[0.0; 2]; 2], [[0.0; 2]; 2]);
            for j in 0..n {
                let c = ct[(j + s) % n];
                let dd = dt[j];
                for a in 0..2 {
                    for b in 0..2 {
                        m[a][b] += c[a] * dd[b];
                        g[a][b] += dd[a] * dd[b];
                    }
                }
            }
            let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
            let gi = [
                [g[1][1] / det, -g[0][1] / det],
                [-g[1][0] / det, g[0][0] / det],
            ];
            let a = [
                [
                    m[0][0] * gi[0][0] + m[0][1] * gi[1][0],
                    m[0][0] * gi[0][1] + m[0][1] * gi[1][1],
                ],
                [
                    m[1][0] * gi[0][0] + m[1][1] * gi[1][0],
                    m[1][0] * gi[0][1] + m[1][1] * gi[1][1],
                ],
            ];
            let mut r = 0.0;
            for j in 0..n {
                let c = ct[(j + s) % n];
                let dd = dt[j];
                let px = a[0][0] * dd[0] + a[0][1] * dd[1];
                let py = a[1][0] * dd[0] + a[1][1] * dd[1];
                r += (c[0] - px).powi(2) + (c[1] - py).powi(2);
            }
            let detm = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            let expect = if detm > 0.0 { 1.0 - r / energy } else { 0.0 };
            assert!(
                (q[s] - expect.clamp(0.0, 1.0)).abs() < 1e-9,
                "s={s}: {} vs {}",
                q[s],
                expect
            );
        }
        Ok(())
    }

    #[test]
    fn errors() {
        let d = blob(&[(0.1, 0.0); 5], 32, 0.0);
        assert!(matches!(
            estimate_shift(&d[..20], &d, ShiftMethod::Affine, true, None),
            Err(ShiftError::LengthMismatch { .. })
        ));
        assert!("bogus".parse::<ShiftMethod>().is_err());
        let mut bad = d.clone();
        bad[3][0] = f64::NAN;
        assert!(estimate_shift(&bad, &d, ShiftMethod::Affine, true, None).is_err());
        let flat = vec![[1.0, 2.0]; 32];
        assert!(estimate_shift(&flat, &d, ShiftMethod::Affine, true, None).is_err());
        assert!(estimate_shift(&d, &flat, ShiftMethod::Phase, true, None).is_err());
    }
}
