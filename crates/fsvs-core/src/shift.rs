//! Cyclic-shift search between two contours (the correspondence of paper §3.1).
//!
//! Convention: the estimate `s` means `desired[m]` corresponds to
//! `current[(m + s) mod N]`, i.e. `numpy.roll(current, -s, axis=0)` is aligned
//! with `desired`. With centred contours `c̃`, `d̃` (mean removed, scaled to unit
//! energy: every score is scale-invariant, so contours at 1e±100 work), three
//! scores are computed for all `N` shifts at once with FFTs (O(N log N)):
//!
//! * `similarity`: `q(s) = |ρ(s)| / (‖c̃‖‖d̃‖)` with `ρ = IFFT(C·conj(D))/N`, the
//!   complex cross-correlation (exact under rotation + scale + translation);
//! * `phase`: `q(s) = |IFFT(w·R/|R|)| / Σ_k w_k`, `R = C·conj(D)`, `R₀ = 0`,
//!   `w_k = |R_k|/(|R_k| + ε)` (phase-only correlation, the robust form of the
//!   paper's eqs. 3–5; bins without energy do not vote, so a perfect match scores 1);
//! * `affine` (default): `q(s) = 1 − r(s)/‖c̃‖²` with the least-squares residual of
//!   the best 2×2 map `r(s) = ‖c̃‖² − tr(M(s) G⁻¹ M(s)ᵀ)`, `M(s) = Σ_m c̃_{m+s} d̃_mᵀ`
//!   (four circular cross-correlations) and `G = Σ d̃ d̃ᵀ`; mirrors
//!   (`det M ≤ 0`) score 0.
//!
//! All scores lie in `[0, 1]`, higher is better. Each score has an *unexplained
//! residual* `u(s) ∈ [0, 1]`: `1 − q²` for `similarity` (the energy fraction the
//! best similarity leaves, `1 − |ρ|²/(‖c̃‖²‖d̃‖²)`), `1 − q` for `affine` and
//! `phase`. Tie rule (symmetric shapes): a local optimum ties with the best one
//! when `u(s) ≤ (1 + τ)·u_best + u_floor` (`τ` = `tie_tolerance`, default
//! [`DEFAULT_TIE_TOLERANCE`]; `u_floor` = [`TIE_FLOOR`], the rounding level of the
//! FFT correlations, not a noise floor); among the tied optima the smallest
//! implied in-plane rotation wins. For a smooth asymmetric shape the second-best
//! optimum leaves well over 1.1× the best residual even with 0.5 px noise, while
//! the twins of a shape sampled with its symmetry leave 1.00× (`docs/conventions.md`).
//! A parabola through `q(s−1), q(s), q(s+1)` gives the sub-sample offset.

use std::str::FromStr;

use num_complex::Complex64;
use thiserror::Error;

use crate::contour::{validate, ContourError};
use crate::descriptors::{to_complex, FftPair};
use crate::Point2;

/// Default relative tie band `τ` on the unexplained residual: a local optimum ties
/// with the best when its residual is at most 5% larger (plus [`TIE_FLOOR`]).
pub const DEFAULT_TIE_TOLERANCE: f64 = 0.05;

/// Absolute part of the tie band, in units of the normalized residual: the
/// rounding level of the FFT correlations (the scores match a brute-force least
/// squares to about 1e-12), so that exact twins (residual ≈ 0) still tie.
pub const TIE_FLOOR: f64 = 1e-10;

/// Affine candidates re-ranked by the projective residual: the local optima whose
/// affine residual is at most this many times the best one's.
pub const CANDIDATE_FACTOR: f64 = 4.0;

/// The registration's affine candidate factor (see
/// [`ShiftEstimator::projective_candidates`]).
pub const WIDE_CANDIDATE_FACTOR: f64 = 1e4;

/// Points on which the ranking residual is summed at most (every k-th point of a
/// longer contour): the projective ranking then costs O(1) in N.
const RANKING_POINTS: usize = 512;

/// Most affine candidates re-ranked by the projective residual.
pub const MAX_RERANK: usize = 8;

/// Most single-sample steps of the projective descent from an affine candidate.
const MAX_DESCENT: usize = 4;

/// A lone affine candidate skips the projective descent when its residual is at
/// most this many times the residual's rise to the neighbouring shifts. Measured on
/// 36 000 perspective views of random blobs (tilt ≤ 50°, in-plane ±180°, half with
/// 0.5 px noise): every affine optimum two or more samples off the truth had a
/// ratio of 23 or more; at most 4, half the views skip the descent.
const DESCENT_GATE: f64 = 4.0;

/// Errors of the shift search.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ShiftError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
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
    /// How many local optima tied with the best one (1 for an asymmetric shape; the
    /// number of twins of a symmetric one).
    pub ties: usize,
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
    g_inv: [[f64; 2]; 2],
    /// Monomials `(x², xy, y², x, y)` of the centred unit-energy desired points
    /// (the projective re-ranking).
    d_mono: Vec<[f64; 6]>,
    /// Mean and scale of the desired contour's normalization (`(p − mean)·scale`).
    d_frame: (Point2, f64),
    /// The same for the current contour of the last call.
    c_frame: (Point2, f64),
    /// Centred unit-energy current points of the last call, twice over
    /// (`c2[i] = c2[i + N]`: the points from any shift on are one straight slice).
    c2: Vec<Point2>,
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
        // measured at 240–292 bytes per point by `tests/memory_budget.rs`
        crate::memory::reserve_points("desired", n, 320)?;
        let mut fft = FftPair::new(n);
        let m = crate::contour::mean(desired);
        // Centred and scaled to unit energy (every score is scale-invariant): the
        // correlations and `det G` stay representable for contours at 1e±100.
        let scale = unit_energy_scale(desired.iter().map(|p| [p[0] - m[0], p[1] - m[1]]))
            .ok_or_else(|| {
                ShiftError::Contour(ContourError::Degenerate {
                    name: "desired",
                    area: crate::contour::signed_area(desired),
                    extent: 0.0,
                })
            })?;
        let centred: Vec<Point2> = desired
            .iter()
            .map(|p| [(p[0] - m[0]) * scale, (p[1] - m[1]) * scale])
            .collect();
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
                area: crate::contour::signed_area(desired),
                extent: (gxx + gyy).sqrt() / scale,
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
            g_inv,
            d_frame: (m, scale),
            c_frame: ([0.0, 0.0], 1.0),
            d_mono: centred
                .iter()
                .map(|&[x, y]| [x * x, x * y, y * y, x, y, 0.0])
                .collect(),
            c2: vec![[0.0; 2]; 2 * n],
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

    /// Sets the relative tie band `τ` on the unexplained residual (default
    /// [`DEFAULT_TIE_TOLERANCE`]) for symmetric shapes.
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
            validate(current, "current")?;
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
        // Unit energy (the scores are scale-invariant): keeps `det M` and the
        // products below representable for contours at 1e±100. The energy itself
        // over- or underflows only beyond about 1e±145; then scale by the largest
        // coordinate first.
        let scale = if c_energy > 1e-290 && c_energy < 1e290 {
            1.0 / c_energy.sqrt()
        } else {
            unit_energy_scale(self.buf_c.iter().map(|z| [z.re, z.im])).ok_or_else(|| {
                ShiftError::Contour(ContourError::Degenerate {
                    name: "current",
                    area: crate::contour::signed_area(current),
                    extent: c_energy.sqrt(),
                })
            })?
        };
        let (first, second) = self.c2.split_at_mut(n);
        for ((b, p), p2) in self.buf_c.iter_mut().zip(first).zip(second) {
            *b *= scale;
            *p = [b.re, b.im];
            *p2 = *p;
        }
        self.c_frame = (m, scale);
        self.fft.forward(&mut self.buf_c);
        self.buf_c[0] = Complex64::new(0.0, 0.0);
        match self.method {
            ShiftMethod::Similarity => {
                for k in 0..n {
                    self.buf_a[k] = self.buf_c[k] * self.d_spec[k].conj();
                }
                self.fft.inverse(&mut self.buf_a);
                // both contours have unit energy
                let norm = 1.0 / nf;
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
                // Each bin votes with weight w_k = |R_k|/(|R_k| + ε) ≤ 1; the score is
                // normalized by the total vote, so a perfect match scores 1.
                let mut votes = 0.0;
                for (z, &mag) in self.buf_a.iter_mut().zip(&self.quality).skip(1) {
                    *z /= mag + eps;
                    votes += mag / (mag + eps);
                }
                self.fft.inverse(&mut self.buf_a);
                let norm = 1.0 / votes.max(f64::MIN_POSITIVE);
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
                    // the current contour has unit energy: the fit is the explained energy
                    let fit = explained.clamp(0.0, 1.0);
                    // mirrors (det ≤ 0) score 0; branch-free so the loop vectorizes
                    *q = if det > 0.0 { fit } else { 0.0 };
                    // rotation = atan2(a10 − a01, a00 + a11), evaluated on demand
                    *rv = Complex64::new(a00 + a11, a10 - a01);
                }
            }
        }
        Ok(())
    }

    /// Scores every shift for a `current` the caller has already validated (the
    /// candidates are then read with [`Self::projective_candidates`]).
    pub(crate) fn score_prechecked(&mut self, current: &[Point2]) -> Result<(), ShiftError> {
        self.compute_scores(current, false)
    }

    /// Estimates the shift of `current` against the desired contour.
    pub fn estimate(&mut self, current: &[Point2]) -> Result<ShiftEstimate, ShiftError> {
        self.compute_scores(current, true)?;
        Ok(self.select())
    }

    /// [`estimate`](Self::estimate) for a `current` the caller has already checked
    /// (`validate`: finite, `N ≥ 8`, non-degenerate): skips the second validation pass.
    pub(crate) fn estimate_prechecked(
        &mut self,
        current: &[Point2],
    ) -> Result<ShiftEstimate, ShiftError> {
        self.compute_scores(current, false)?;
        Ok(self.select())
    }

    /// The unexplained residual `u ∈ [0, 1]` of a score (see the module docs).
    fn residual(&self, q: f64) -> f64 {
        match self.method {
            ShiftMethod::Similarity => 1.0 - q * q,
            ShiftMethod::Affine | ShiftMethod::Phase => 1.0 - q,
        }
    }

    /// Whether shift `s` is a local maximum of the scores (cyclic neighbours).
    fn is_local_max(&self, s: usize) -> bool {
        let (n, q) = (self.n, &self.quality);
        let prev = q[if s == 0 { n - 1 } else { s - 1 }];
        let next = q[if s + 1 == n { 0 } else { s + 1 }];
        q[s] >= prev && q[s] >= next
    }

    /// The shifts of the highest-scoring local maxima of the last call, best first,
    /// written to `out` (at most `out.len()` of them); returns how many were written.
    /// Allocation-free (`O(N·out.len())`).
    pub fn best_local_optima(&self, out: &mut [usize]) -> usize {
        let q = &self.quality;
        let mut count = 0;
        for s in 0..self.n {
            if !self.is_local_max(s) {
                continue;
            }
            // insertion into the sorted prefix out[..count]
            let mut pos = count;
            while pos > 0 && q[out[pos - 1]] < q[s] {
                pos -= 1;
            }
            if pos >= out.len() {
                continue;
            }
            let end = count.min(out.len() - 1);
            for k in (pos..end).rev() {
                out[k + 1] = out[k];
            }
            out[pos] = s;
            count = (count + 1).min(out.len());
        }
        count
    }

    /// Picks the shift from the scores of the last `compute_scores`.
    ///
    /// Tie rule: the local optima whose unexplained residual is within
    /// `u ≤ (1 + τ)·u_best + TIE_FLOOR` of the best one tie; among them the
    /// smallest |implied rotation| wins. The affine method judges its candidates
    /// by the projective residual ([`Self::select_projective`]).
    fn select(&self) -> ShiftEstimate {
        let n = self.n;
        let q = &self.quality;
        let (s, ties) = match self.method {
            ShiftMethod::Affine => self.select_projective(),
            ShiftMethod::Similarity | ShiftMethod::Phase => self.select_by_score(),
        };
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
            ties: ties.max(1),
        }
    }

    /// The tie rule on the scores themselves: `(shift, ties)`.
    fn select_by_score(&self) -> (usize, usize) {
        let n = self.n;
        let q = &self.quality;
        let best = q.iter().copied().fold(f64::MIN, f64::max);
        let limit = self.residual(best) * (1.0 + self.tie_tolerance) + TIE_FLOOR;
        let tied = (0..n).filter(|&s| self.residual(q[s]) <= limit && self.is_local_max(s));
        let (chosen, ties) =
            smallest_rotation(tied.map(|s| (s, self.residual(q[s]))), limit, |&s| {
                self.rot_vec[s].arg()
            });
        // A global maximum is always a local maximum, so `chosen` is set; fall back
        // to the arg-max anyway rather than panic.
        (chosen.unwrap_or_else(|| argmax(q)), ties.max(1))
    }

    /// The affine method's selection. Under perspective the affine residual is
    /// biased (its optimum can sit two samples off under a strong tilt) and can
    /// even prefer the twin of a nearly symmetric shape; the projective
    /// (homography) fit has neither fault. Candidates: the local optima of the
    /// affine score whose residual is within [`CANDIDATE_FACTOR`] times the best
    /// one's (at most [`MAX_RERANK`], best first: the twins of a symmetric shape
    /// are all there). Each descends to the nearest local minimum of the
    /// projective residual `u_p(s)`; then the tie rule applies to `u_p`.
    fn select_projective(&self) -> (usize, usize) {
        let mut finals = [(0usize, f64::INFINITY); MAX_RERANK];
        let count = self.projective_candidates(&mut finals, CANDIDATE_FACTOR);
        if count == 0 {
            return (argmax(&self.quality), 1);
        }
        let band = finals[0].1 * (1.0 + self.tie_tolerance) + TIE_FLOOR;
        let (chosen, ties) = smallest_rotation(finals[..count].iter().copied(), band, |&s| {
            self.rot_vec[s].arg()
        });
        (chosen.unwrap_or(finals[0].0), ties.max(1))
    }

    /// The affine method's candidates of the last call, re-ranked by the projective
    /// residual: `(shift, u_p)` pairs written to `out`, lowest `u_p` first, each shift
    /// once; returns how many. Candidates are the local optima of the affine score
    /// whose residual is within `affine_factor` times the best one's (at most
    /// [`MAX_RERANK`]); those whose projective residual is then within
    /// [`CANDIDATE_FACTOR`] of the best one's descend to the nearest local minimum of
    /// `u_p`. The shift search uses `affine_factor` = [`CANDIDATE_FACTOR`]; the
    /// registration a wider one ([`WIDE_CANDIDATE_FACTOR`]: under a tilted desired
    /// view the affine residuals of a symmetric shape's exact twins can differ 300×).
    ///
    /// A lone candidate whose affine optimum is sharp next to its residual (the rise
    /// of the residual to either neighbour is at least `u_best / DESCENT_GATE`) keeps
    /// its shift and affine residual: the perspective part of the residual is then
    /// too small to move the optimum by more than a sample. Allocation-free.
    pub fn projective_candidates(
        &self,
        out: &mut [(usize, f64); MAX_RERANK],
        affine_factor: f64,
    ) -> usize {
        let q = &self.quality;
        let n = self.n;
        let mut optima = [0usize; MAX_RERANK];
        let found = self.best_local_optima(&mut optima);
        if found == 0 {
            return 0;
        }
        let u_best = 1.0 - q[optima[0]];
        let limit = u_best * affine_factor + TIE_FLOOR;
        let count = optima[..found]
            .iter()
            .take_while(|&&s| 1.0 - q[s] <= limit)
            .count()
            .max(1);
        if count == 1 {
            let s = optima[0];
            let rise = (1.0 - q[(s + 1) % n]).min(1.0 - q[(s + n - 1) % n]) - u_best;
            if u_best <= DESCENT_GATE * rise {
                out[0] = (s, u_best.max(0.0));
                return 1;
            }
        }
        let mut first = [0.0f64; MAX_RERANK];
        for (u, &s) in first.iter_mut().zip(&optima[..count]) {
            *u = self.ranking_residual(s);
        }
        let best = first[..count].iter().fold(f64::INFINITY, |b, &u| b.min(u));
        let keep = best * CANDIDATE_FACTOR + TIE_FLOOR;
        let mut written = 0;
        for (&s0, &u0) in optima[..count].iter().zip(&first) {
            if !(u0 <= keep) {
                continue;
            }
            let (s, u) = self.descend(s0);
            if !out[..written].iter().any(|&(f, _)| f == s) {
                out[written] = (s, u);
                written += 1;
            }
        }
        out[..written].sort_unstable_by(|a, b| a.1.total_cmp(&b.1));
        written
    }

    /// From `s`, steps to the neighbour with the lower projective residual while
    /// there is one (at most [`MAX_DESCENT`] steps): `(shift, u_p)`. The residuals
    /// of a shift and its two neighbours come from one pass over the points.
    fn descend(&self, s: usize) -> (usize, f64) {
        let n = self.n;
        let mut s = s;
        for _ in 0..MAX_DESCENT {
            let u = self.ranking_residuals3(s);
            if u[1] <= u[0] && u[1] <= u[2] {
                return (s, u[1]);
            }
            s = if u[0] < u[2] {
                (s + n - 1) % n
            } else {
                (s + 1) % n
            };
        }
        (s, self.ranking_residual(s))
    }

    /// Every how many points the ranking residuals are summed: 1 up to
    /// [`RANKING_POINTS`] points, so that the ranking costs O(1) beyond that.
    fn ranking_stride(&self) -> usize {
        self.n.div_ceil(RANKING_POINTS)
    }

    /// The projective residual used to rank candidates: [`Self::projective_residual`]
    /// up to [`RANKING_POINTS`] points, beyond that the same fit on every
    /// `ranking_stride()`-th point (the same points for every shift).
    fn ranking_residual(&self, s: usize) -> f64 {
        if self.ranking_stride() == 1 {
            return self.projective_residual(s);
        }
        self.decimated_residuals::<1>([s])[0]
    }

    /// [`Self::ranking_residual`] of the shifts `s − 1`, `s`, `s + 1` in one pass.
    fn ranking_residuals3(&self, s: usize) -> [f64; 3] {
        let n = self.n;
        if self.ranking_stride() == 1 {
            let shifts = [(s + n - 1) % n, s, (s + 1) % n];
            let sums = self.projective_sums(shifts);
            // each shift's fit is bounded by its own affine residual
            return [0, 1, 2].map(|k| self.solve_projective(&sums[k], shifts[k]).0);
        }
        self.decimated_residuals([(s + n - 1) % n, s, (s + 1) % n])
    }

    /// The projective fit of each shift on every `ranking_stride()`-th desired point
    /// (the full 8×8 normal equations: the subsample is not centred).
    fn decimated_residuals<const K: usize>(&self, shifts: [usize; K]) -> [f64; K] {
        let n = self.n;
        let stride = self.ranking_stride();
        let mut sums = [[[0.0f64; 2]; 8]; K];
        let mut lin = [[0.0f64; 3]; K]; // Σu, Σv, Σw
        let mut dsum = [0.0f64; 6]; // Σx², Σxy, Σy², Σx, Σy, count
        for m in (0..n).step_by(stride) {
            let mono = &self.d_mono[m];
            for (k, d) in dsum.iter_mut().zip(mono.iter().take(5)) {
                *k += d;
            }
            dsum[5] += 1.0;
            for ((acc, l), &s) in sums.iter_mut().zip(lin.iter_mut()).zip(&shifts) {
                let c = &self.c2[m + s];
                accumulate(acc, mono, c);
                l[0] += c[0];
                l[1] += c[1];
                l[2] += c[0] * c[0] + c[1] * c[1];
            }
        }
        let mut out = [1.0f64; K];
        for ((o, acc), l) in out.iter_mut().zip(&sums).zip(&lin) {
            *o = general_projective_residual(acc, l, &dsum);
        }
        out
    }

    /// The projective residual `u_p(s) ∈ [0, 1]`: the fraction of the current
    /// contour's energy left by the best homography of the correspondence
    /// `desired[m] ↔ current[m + s]` (algebraic DLT error with `h₃₃ = 1`, on the
    /// centred unit-energy contours). With `w = u² + v²` it takes 15 sums over the
    /// points and a 2×2 solve (the 8×8 normal equations eliminated blockwise). The
    /// affine fit is its special case
    /// `h₆ = h₇ = 0`, so `u_p ≤ 1 − q_affine`.
    fn projective_residual(&self, s: usize) -> f64 {
        self.projective_fit(s).0
    }

    /// [`Self::projective_residual`] and the homography parameters
    /// `h = (h₀ … h₇)` (`h₈ = 1`) that map the centred unit-energy desired points
    /// onto the current ones (`None` if the system is singular).
    fn projective_fit(&self, s: usize) -> (f64, Option<[f64; 8]>) {
        let [sums] = self.projective_sums([s]);
        self.solve_projective(&sums, s)
    }

    /// The sums of [`Self::projective_fit`] for each of `shifts`, in one pass over
    /// the points.
    fn projective_sums<const K: usize>(&self, shifts: [usize; K]) -> [ProjectiveSums; K] {
        let n = self.n;
        let currents: [&[Point2]; K] = shifts.map(|s| &self.c2[s..s + n]);
        let mut out = [[[0.0f64; 2]; 8]; K];
        for (m, mono) in self.d_mono.iter().enumerate() {
            for (acc, c) in out.iter_mut().zip(&currents) {
                accumulate(acc, mono, &c[m]);
            }
        }
        out
    }

    /// The projective residual and homography from the sums `(Σu·m, Σv·m, Σw·m)`
    /// over the monomials `m = (x², xy, y², x, y)` (see [`Self::projective_fit`]).
    fn solve_projective(&self, sums: &ProjectiveSums, s: usize) -> (f64, Option<[f64; 8]>) {
        let n = self.n;
        let su: [f64; 5] = std::array::from_fn(|k| sums[k][0]);
        let sv: [f64; 5] = std::array::from_fn(|k| sums[k][1]);
        let sw: [f64; 6] = std::array::from_fn(|k| sums[5 + k / 2][k % 2]);
        // The normal equations in blocks, with G = Σ[x, y]ᵀ[x, y] (Σx = Σy = 0):
        //   G·a₁₂ − Pu·p = gu,  N·a₃ = 0,  G·b₁₂ − Pv·p = gv,  N·b₃ = 0,
        //   −Puᵀ·a₁₂ − Pvᵀ·b₁₂ + W·p = −gw,
        // with Pu = Σu·[x, y]ᵀ[x, y] (2×2; its third row Σu·[x, y] pairs with a₃ = 0),
        // W = Σw·[x, y]ᵀ[x, y], gu = Σu·[x, y], gw = Σw·[x, y]. Eliminating a₁₂, b₁₂
        // leaves a 2×2 system for p = (h₆, h₇).
        let gi = self.g_inv;
        let mul = |m: &[[f64; 2]; 2], v: [f64; 2]| {
            [
                m[0][0] * v[0] + m[0][1] * v[1],
                m[1][0] * v[0] + m[1][1] * v[1],
            ]
        };
        let pu = [[su[0], su[1]], [su[1], su[2]]];
        let pv = [[sv[0], sv[1]], [sv[1], sv[2]]];
        let (gu, gv, gw) = ([su[3], su[4]], [sv[3], sv[4]], [sw[3], sw[4]]);
        // third rows: a₃ = gu·p/N and b₃ = gv·p/N (Σu = Σv = 0)
        let nf = n as f64;
        let (ru, rv) = (gu, gv);
        // S = W − Puᵀ G⁻¹ Pu − Pvᵀ G⁻¹ Pv − ruᵀru/N − rvᵀrv/N, t = −gw + Puᵀ G⁻¹ gu + Pvᵀ G⁻¹ gv
        let mut sm = [[sw[0], sw[1]], [sw[1], sw[2]]];
        let mut t = [-gw[0], -gw[1]];
        for (pm, gvec, rvec) in [(&pu, gu, ru), (&pv, gv, rv)] {
            let gpm = [
                mul(&gi, [pm[0][0], pm[1][0]]),
                mul(&gi, [pm[0][1], pm[1][1]]),
            ]; // columns of G⁻¹·P
            let ggv = mul(&gi, gvec);
            for r in 0..2 {
                for c in 0..2 {
                    sm[r][c] -=
                        pm[0][r] * gpm[c][0] + pm[1][r] * gpm[c][1] + rvec[r] * rvec[c] / nf;
                }
                t[r] += pm[0][r] * ggv[0] + pm[1][r] * ggv[1];
            }
        }
        let affine = (1.0 - self.quality[s]).clamp(0.0, 1.0);
        let det = sm[0][0] * sm[1][1] - sm[0][1] * sm[1][0];
        if !(det > 0.0 && det.is_finite()) {
            return (affine, None);
        }
        let p = [
            (sm[1][1] * t[0] - sm[0][1] * t[1]) / det,
            (sm[0][0] * t[1] - sm[1][0] * t[0]) / det,
        ];
        let a12 = mul(
            &gi,
            [
                gu[0] + pu[0][0] * p[0] + pu[0][1] * p[1],
                gu[1] + pu[1][0] * p[0] + pu[1][1] * p[1],
            ],
        );
        let b12 = mul(
            &gi,
            [
                gv[0] + pv[0][0] * p[0] + pv[0][1] * p[1],
                gv[1] + pv[1][0] * p[0] + pv[1][1] * p[1],
            ],
        );
        let a3 = (ru[0] * p[0] + ru[1] * p[1]) / nf;
        let b3 = (rv[0] * p[0] + rv[1] * p[1]) / nf;
        let explained = gu[0] * a12[0] + gu[1] * a12[1] + gv[0] * b12[0] + gv[1] * b12[1]
            - gw[0] * p[0]
            - gw[1] * p[1];
        let u = 1.0 - explained;
        if !u.is_finite() {
            return (affine, None);
        }
        (
            u.clamp(0.0, affine),
            Some([a12[0], a12[1], a3, b12[0], b12[1], b3, p[0], p[1]]),
        )
    }

    /// The homography of the projective fit at shift `s` for the last call's
    /// contours, in their own coordinates: `[x_c, y_c, 1]ᵀ ∝ H·[x_d, y_d, 1]ᵀ` for
    /// `desired[m] ↔ current[(m + s) mod N]` (algebraic least squares; `None` if
    /// singular). Affine method only (the others keep no current points).
    pub fn projective_homography(&self, s: usize) -> Option<nalgebra::Matrix3<f64>> {
        if self.method != ShiftMethod::Affine || s >= self.n {
            return None;
        }
        let h = self.projective_fit(s % self.n).1?;
        let hn = nalgebra::Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
        let (md, sd) = self.d_frame;
        let (mc, sc) = self.c_frame;
        let td = nalgebra::Matrix3::new(sd, 0.0, -sd * md[0], 0.0, sd, -sd * md[1], 0.0, 0.0, 1.0);
        let tc_inv =
            nalgebra::Matrix3::new(1.0 / sc, 0.0, mc[0], 0.0, 1.0 / sc, mc[1], 0.0, 0.0, 1.0);
        let m = tc_inv * hn * td;
        m.iter().all(|v| v.is_finite()).then_some(m)
    }

    /// Scores of every shift for `current` (see the module docs), shape `(N,)`.
    pub fn score_all(&mut self, current: &[Point2]) -> Result<&[f64], ShiftError> {
        self.compute_scores(current, true)?;
        Ok(&self.quality)
    }
}

/// Sums of the projective fit for one shift: `(Σu·m_k, Σv·m_k)` for the monomials
/// `m = (x², xy, y², x, y)` (entries 0..5), then `(Σw·m_{2j}, Σw·m_{2j+1})` with
/// `w = u² + v²` and `m₅ = 0` (entries 5..8). Pairs, so that the products vectorize.
type ProjectiveSums = [[f64; 2]; 8];

/// Adds one point's products to `sums` (see [`ProjectiveSums`]).
#[inline(always)]
fn accumulate(sums: &mut ProjectiveSums, mono: &[f64; 6], c: &Point2) {
    let w = c[0] * c[0] + c[1] * c[1];
    for k in 0..5 {
        sums[k][0] += c[0] * mono[k];
        sums[k][1] += c[1] * mono[k];
    }
    for j in 0..3 {
        sums[5 + j][0] += w * mono[2 * j];
        sums[5 + j][1] += w * mono[2 * j + 1];
    }
}

/// The energy fraction left by the algebraic homography fit (`h₈ = 1`) from its
/// sums over a set of points: `acc` (see [`ProjectiveSums`]), `lin = (Σu, Σv, Σw)`
/// and the desired sums `dsum = (Σx², Σxy, Σy², Σx, Σy, count)`; 1 if singular.
fn general_projective_residual(acc: &ProjectiveSums, lin: &[f64; 3], dsum: &[f64; 6]) -> f64 {
    let su: [f64; 5] = std::array::from_fn(|k| acc[k][0]);
    let sv: [f64; 5] = std::array::from_fn(|k| acc[k][1]);
    let sw: [f64; 6] = std::array::from_fn(|k| acc[5 + k / 2][k % 2]);
    let [xx, xy, yy, x, y, cnt] = *dsum;
    let qq = [[xx, xy, x], [xy, yy, y], [x, y, cnt]];
    let mut a = nalgebra::SMatrix::<f64, 8, 8>::zeros();
    for i in 0..3 {
        for k in 0..3 {
            a[(i, k)] = qq[i][k];
            a[(3 + i, 3 + k)] = qq[i][k];
        }
    }
    for (b, sc) in [(0usize, &su), (3, &sv)] {
        // −Σ c·q·(x, y)ᵀ with q = (x, y, 1)
        let block = [[sc[0], sc[1]], [sc[1], sc[2]], [sc[3], sc[4]]];
        for (r, row) in block.iter().enumerate() {
            for (col, &v) in row.iter().enumerate() {
                a[(b + r, 6 + col)] = -v;
                a[(6 + col, b + r)] = -v;
            }
        }
    }
    a[(6, 6)] = sw[0];
    a[(6, 7)] = sw[1];
    a[(7, 6)] = sw[1];
    a[(7, 7)] = sw[2];
    let g = nalgebra::SVector::<f64, 8>::from([
        su[3], su[4], lin[0], sv[3], sv[4], lin[1], -sw[3], -sw[4],
    ]);
    let energy = lin[2] - (lin[0] * lin[0] + lin[1] * lin[1]) / cnt.max(1.0);
    match a.cholesky() {
        Some(ch) if energy > 0.0 => {
            let left = lin[2] - g.dot(&ch.solve(&g));
            (left / energy).clamp(0.0, 1.0)
        }
        _ => 1.0,
    }
}

/// The tie rule's choice among `(item, residual)` candidates: of those whose
/// residual is at most `limit` (the tied ones), the one whose implied in-plane
/// rotation (`rotation(item)`, radians, evaluated for tied candidates only) is
/// smallest in magnitude; within 1e-9 rad, the lower residual. Returns it and how
/// many tied. The shift search and the registration both decide with it.
pub(crate) fn smallest_rotation<T: Copy>(
    candidates: impl IntoIterator<Item = (T, f64)>,
    limit: f64,
    rotation: impl Fn(&T) -> f64,
) -> (Option<T>, usize) {
    let mut chosen: Option<(T, f64, f64)> = None;
    let mut ties = 0;
    for (item, u) in candidates {
        if !(u <= limit) {
            continue;
        }
        ties += 1;
        let r = rotation(&item).abs();
        let better = match chosen {
            None => true,
            Some((_, rc, uc)) => r < rc - 1e-9 || ((r - rc).abs() <= 1e-9 && u < uc),
        };
        if better {
            chosen = Some((item, r, u));
        }
    }
    (chosen.map(|(item, _, _)| item), ties)
}

/// Index of the largest value (0 for an empty slice).
fn argmax(q: &[f64]) -> usize {
    q.iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
        )
        .0
}

/// `1/‖p‖` for centred points `p` (`‖p‖² = Σ x² + y²`), computed without over- or
/// underflow by scaling with the largest coordinate first; `None` if the points are
/// all zero or not finite.
fn unit_energy_scale(points: impl Iterator<Item = Point2> + Clone) -> Option<f64> {
    let amax = points
        .clone()
        .fold(0.0f64, |a, p| a.max(p[0].abs()).max(p[1].abs()));
    if !(amax > 0.0 && amax.is_finite()) {
        return None;
    }
    let inv = 1.0 / amax;
    let e: f64 = points
        .map(|p| (p[0] * inv).powi(2) + (p[1] * inv).powi(2))
        .sum();
    let scale = inv / e.sqrt();
    (scale > 0.0 && scale.is_finite()).then_some(scale)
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

impl ShiftError {
    /// The argument the error is about (`current`, `method`, `tie_tolerance`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Contour(e) => e.parameter(),
            Self::UnknownMethod(_) => Some("method"),
            Self::LengthMismatch { .. } => Some("current"),
            Self::BadTolerance(_) => Some("tie_tolerance"),
        }
    }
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

    /// A fixed asymmetric blob of the brute-force tests.
    const BRUTE_FORCE_BLOB: [(f64, f64); 5] = [
        (0.1, 0.05),
        (-0.08, 0.02),
        (0.03, 0.0),
        (0.0, 0.04),
        (0.02, -0.01),
    ];

    #[test]
    fn brute_force_affine_residual() -> Result<(), ShiftError> {
        let d = blob(&BRUTE_FORCE_BLOB, 64, 0.0);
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

    /// The block-eliminated projective fit equals the least squares of the full
    /// 2N×8 DLT system (h₈ = 1) solved by SVD, and its homography maps an exact
    /// perspective view onto the current contour.
    #[test]
    fn projective_fit_equals_full_least_squares() -> Result<(), ShiftError> {
        let d = blob(&BRUTE_FORCE_BLOB, 48, 0.0);
        // a homography of the desired contour, plus a small non-projective ripple
        let hm = nalgebra::Matrix3::new(0.9, -0.3, 0.2, 0.25, 1.1, -0.1, 0.15, -0.2, 1.0);
        let mapped: Vec<Point2> = d
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let v = hm * nalgebra::Vector3::new(p[0], p[1], 1.0);
                [v.x / v.z + 1e-3 * (i as f64).sin(), v.y / v.z]
            })
            .collect();
        let cur = roll(&mapped, 48 - 5);
        let mut est = ShiftEstimator::new(&d, ShiftMethod::Affine)?;
        est.compute_scores(&cur, true)?;
        for s in [5usize, 6, 20] {
            let (u, _) = est.projective_fit(s);
            // full system on the estimator's normalized points
            let n = d.len();
            let mut a = nalgebra::DMatrix::<f64>::zeros(2 * n, 8);
            let mut b = nalgebra::DVector::<f64>::zeros(2 * n);
            for m in 0..n {
                let [x, y] = [est.d_mono[m][3], est.d_mono[m][4]];
                let [cu, cv] = est.c2[(m + s) % n];
                let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -cu * x, -cu * y];
                let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -cv * x, -cv * y];
                for k in 0..8 {
                    a[(2 * m, k)] = r0[k];
                    a[(2 * m + 1, k)] = r1[k];
                }
                b[2 * m] = cu;
                b[2 * m + 1] = cv;
            }
            let h = a
                .clone()
                .svd(true, true)
                .solve(&b, 1e-14)
                .map_err(|_| ShiftError::BadTolerance(0.0))?;
            let resid = (&a * &h - &b).norm_squared();
            assert!((u - resid).abs() < 1e-12, "s = {s}: {u} vs {resid}");
            // the general (uncentred, full 8×8) form used on subsamples agrees
            let (mut acc, mut lin, mut dsum) = ([[0.0f64; 2]; 8], [0.0f64; 3], [0.0f64; 6]);
            for m in 0..n {
                let c = est.c2[(m + s) % n];
                accumulate(&mut acc, &est.d_mono[m], &c);
                lin[0] += c[0];
                lin[1] += c[1];
                lin[2] += c[0] * c[0] + c[1] * c[1];
                for (k, d) in dsum.iter_mut().zip(est.d_mono[m].iter().take(5)) {
                    *k += d;
                }
                dsum[5] += 1.0;
            }
            let general = general_projective_residual(&acc, &lin, &dsum);
            assert!(
                (general - resid).abs() < 1e-10,
                "s = {s}: {general} vs {resid}"
            );
        }
        // without the ripple the fit is exact and the homography maps desired onto current
        let exact: Vec<Point2> = d
            .iter()
            .map(|p| {
                let v = hm * nalgebra::Vector3::new(p[0], p[1], 1.0);
                [v.x / v.z, v.y / v.z]
            })
            .collect();
        let cur = roll(&exact, 48 - 5);
        est.compute_scores(&cur, true)?;
        assert!(est.projective_fit(5).0 < 1e-12);
        let h = est
            .projective_homography(5)
            .ok_or(ShiftError::BadTolerance(0.0))?;
        for (m, p) in d.iter().enumerate() {
            let v = h * nalgebra::Vector3::new(p[0], p[1], 1.0);
            let c = cur[(m + 5) % 48];
            assert!((v.x / v.z - c[0]).abs() < 1e-9 && (v.y / v.z - c[1]).abs() < 1e-9);
        }
        assert_eq!(
            estimate_shift(&cur, &d, ShiftMethod::Affine, true, None)?.shift,
            5
        );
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
