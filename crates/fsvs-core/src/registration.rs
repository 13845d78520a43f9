//! Registration of two closed planar contours without point correspondences:
//! the plane homography between them, and the pose it implies (paper §4.1,
//! "pose computation without correspondence in planar scenes").
//!
//! The homography maps the desired contour onto the current one,
//! `[x_c, y_c, 1]ᵀ ∝ H·[x_d, y_d, 1]ᵀ` (the convention of
//! [`estimate_homography`](crate::geometry::estimate_homography)). The two contours need not correspond point by
//! point: they may be projections of the same target points listed from
//! different starts (a cyclic shift), or two independent arc-length samplings
//! of the outline (contours extracted from two images), with different lengths.
//!
//! Method:
//! 1. Bring the current contour to the desired orientation (a reversed listing
//!    is reversed back) and, if its length differs, resample it by arc length to
//!    the desired `N` for the shift search.
//! 2. The [`ShiftEstimator`]'s affine scores give the candidates: the best
//!    `candidates` local optima, plus every optimum within the shift tie band
//!    (the twins of a symmetric shape).
//! 3. A normalized DLT homography from each candidate's cyclic correspondence,
//!    then Gauss–Newton (Levenberg–Marquardt damped) on the point-to-curve
//!    distance over the 8 homography parameters (`H₃₃ = 1` in Hartley-normalized
//!    coordinates): the residual of each mapped desired point is its signed
//!    distance, along the normal of its nearest segment of the current polyline,
//!    to the cubic through that segment and its two neighbouring vertices (the
//!    chord at a corner): the curve between the samples, so that independently
//!    sampled smooth contours register without the chords' sag (which biases a
//!    point-to-polyline fit by about `κ·L²/8` per segment).
//!    The nearest segment is searched locally around the last one, so an
//!    iteration costs `O(N)`. A candidate that stays far worse than the best one
//!    is abandoned after a few iterations.
//! 4. The lowest final residual wins. Candidates whose final mean squared
//!    residual is within `(1 + tie_tolerance)` of the best one's (plus a rounding
//!    floor) tie, as in the shift search: a symmetric shape, and then the
//!    smallest implied in-plane rotation is taken and `ties > 1` reported.
//!
//! Projected points with a shifted listing register exactly (the mapped
//! desired points land on the current vertices); independently sampled
//! contours register to a fraction of their sampling error (see
//! `docs/conventions.md` for the measured accuracy).

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector, Vector3};
use thiserror::Error;

use crate::memory::{reserve_points, AllocError};

/// The peak working set of [`ContourRegistration::new`] per desired point (bytes;
/// measured at 400–452 by `tests/memory_budget.rs`, prime N with rustfft's Bluestein plans).
const PEAK_BYTES_PER_POINT: usize = 600;

use crate::contour::{
    resample_segments_into, reverse_keep_first, validate, ContourError, MAX_POINTS,
};
use crate::geometry::{
    check_plane, compose, decompose_homography, inverse_rigid, normalization, so3_exp,
    GeometryError,
};
use crate::shift::{
    smallest_rotation, ShiftError, ShiftEstimator, ShiftMethod, CANDIDATE_FACTOR,
    DEFAULT_TIE_TOLERANCE, MAX_RERANK, TIE_FLOOR, WIDE_CANDIDATE_FACTOR,
};
use crate::Point2;

/// Most candidate shifts a registration refines (the shift search's candidates).
pub const MAX_CANDIDATES: usize = MAX_RERANK;

/// Relative band within which the candidate refined from a prior homography is
/// kept over the best one ([`ContourRegistration::register_near`]): its mean
/// squared residual at most `(1 + PRIOR_BAND)` times the best one's. From an
/// image the twins of a symmetric shape leave only the extraction's noise, whose
/// mean square varies by up to ±50 % between twins (the 5-petal flower at
/// 640×480: 2.0e-5 to 3.6e-5 RMS), so the plain tie band (5 %) picks a twin at
/// random frame by frame; a wrong optimum of an asymmetric shape leaves its
/// shape mismatch, many times the noise.
pub const PRIOR_BAND: f64 = 9.0;

/// Absolute part of the prior's band (mean squared residual in the Hartley frame):
/// the Gauss–Newton stops when a step moves the homography by less than 1e-8 of the
/// contour's size, which leaves up to about 1e-16 where the best one reached
/// rounding level (projected points).
pub const PRIOR_FLOOR: f64 = 1e-14;

/// Errors of the registration and of the contour pose.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RegistrationError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// The call was interrupted ([`crate::interrupt`]; Python's `KeyboardInterrupt`).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    /// A contour is invalid (too few points, non-finite, constant or collinear).
    #[error(transparent)]
    Contour(#[from] ContourError),
    /// The shift search failed.
    #[error(transparent)]
    Shift(#[from] ShiftError),
    /// The homography or the pose could not be formed.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
    /// An option outside its range.
    #[error("{name} must be {expected}, got {value}")]
    BadOption {
        /// The option's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// No candidate shift gave a homography.
    #[error(
        "no candidate correspondence gave a homography between current and desired \
         (are they views of the same planar contour?)"
    )]
    NoHomography,
    /// A pose was asked for before a registration succeeded.
    #[error("no registration to take the pose of: register a current contour first")]
    NotRegistered,
}

/// Options of [`ContourRegistration`] (defaults: `RegistrationOptions::default()`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegistrationOptions {
    /// Most candidate correspondences refined (1 to [`MAX_CANDIDATES`]; default
    /// [`MAX_CANDIDATES`]): the shift search's candidates ranked by their projective
    /// residual, of which only those within `CANDIDATE_FACTOR` (4×) of the best one
    /// are refined (one, for most asymmetric shapes; every twin of a symmetric one).
    pub candidates: usize,
    /// Gauss–Newton iterations per candidate (1 to 1000; default 30).
    pub max_iterations: usize,
    /// Stop when an iteration lowers the mean squared residual by less than this
    /// fraction (default 1e-6), when a step changes the homography by less than 1e-8
    /// of the contour's size, or when the residual is at rounding level.
    pub tolerance: f64,
    /// Relative tie band on the final mean squared residual (default
    /// [`DEFAULT_TIE_TOLERANCE`], in `[0, 1)`), as in the shift search.
    pub tie_tolerance: f64,
}

impl Default for RegistrationOptions {
    fn default() -> Self {
        Self {
            candidates: MAX_CANDIDATES,
            max_iterations: 30,
            tolerance: 1e-6,
            tie_tolerance: DEFAULT_TIE_TOLERANCE,
        }
    }
}

impl RegistrationOptions {
    /// Checks every option's range.
    pub fn check(&self) -> Result<(), RegistrationError> {
        if !(1..=MAX_CANDIDATES).contains(&self.candidates) {
            return Err(RegistrationError::BadOption {
                name: "candidates",
                value: self.candidates as f64,
                expected: "an integer from 1 to 8",
            });
        }
        if !(1..=1000).contains(&self.max_iterations) {
            return Err(RegistrationError::BadOption {
                name: "max_iterations",
                value: self.max_iterations as f64,
                expected: "an integer from 1 to 1000",
            });
        }
        if !(self.tolerance.is_finite() && (0.0..1.0).contains(&self.tolerance)) {
            return Err(RegistrationError::BadOption {
                name: "tolerance",
                value: self.tolerance,
                expected: "a finite number in [0, 1)",
            });
        }
        if !(self.tie_tolerance.is_finite() && (0.0..1.0).contains(&self.tie_tolerance)) {
            return Err(RegistrationError::BadOption {
                name: "tie_tolerance",
                value: self.tie_tolerance,
                expected: "a finite number in [0, 1)",
            });
        }
        Ok(())
    }
}

/// The result of a registration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// `current ∝ H·desired` (homogeneous normalized coordinates), `‖H‖_F = 1`, `H₃₃ ≥ 0`.
    pub homography: Matrix3<f64>,
    /// Index of the current point nearest to the image of `desired[0]` under `H`
    /// (for contours of equal length listed the same way round, the cyclic shift:
    /// `desired[m] ↔ current[(m + shift) mod N]`).
    pub shift: usize,
    /// Sub-sample position of the image of `desired[0]` along the current
    /// contour, in samples of `current` as given (`shift` rounded).
    pub offset: f64,
    /// RMS distance of the mapped desired points to the current contour (the
    /// cubic through its samples; normalized image units).
    pub rms: f64,
    /// Gauss–Newton iterations of the chosen candidate.
    pub iterations: usize,
    /// Candidates that ended equally good (1 for an asymmetric shape; the number
    /// of twins of a symmetric one, of which the smallest rotation was taken).
    pub ties: usize,
    /// Candidates refined.
    pub candidates: usize,
    /// In-plane rotation implied by `H` (radians, positive from x towards y).
    pub rotation: f64,
    /// Whether the current contour runs the other way round than the desired one.
    pub reversed: bool,
    /// Whether the candidate refined from the caller's prior homography was within
    /// its band ([`ContourRegistration::register_near`]): then the result is that
    /// candidate, or the same twin found from the shift search with a lower residual.
    pub tracked: bool,
}

/// One segment of the current polyline in normalized (Hartley) coordinates.
#[derive(Debug, Clone, Copy, Default)]
struct Segment {
    a: Point2,
    /// Unit direction.
    e: Point2,
    /// Length.
    len: f64,
    /// The curve through the segment in its frame (`u` along `e` from `a`, offset
    /// along the normal): `w(u) = u·(u − len)·(α + β·u)`, the cubic through the
    /// segment's ends and its two neighbouring vertices (0 at a corner).
    alpha: f64,
    beta: f64,
}

impl Segment {
    /// Squared distance of `p` to the segment.
    #[inline]
    fn distance2(&self, p: Point2) -> f64 {
        let (dx, dy) = (p[0] - self.a[0], p[1] - self.a[1]);
        let along = dx * self.e[0] + dy * self.e[1];
        // plain comparisons: the points are finite (a NaN-aware clamp costs more)
        let along = if along < 0.0 {
            0.0
        } else if along > self.len {
            self.len
        } else {
            along
        };
        let (fx, fy) = (dx - along * self.e[0], dy - along * self.e[1]);
        fx * fx + fy * fy
    }

    /// The foot parameter `t ∈ [0, 1]` of `p` on the segment.
    fn foot(&self, p: Point2) -> f64 {
        let along = (p[0] - self.a[0]) * self.e[0] + (p[1] - self.a[1]) * self.e[1];
        if self.len > 0.0 {
            (along / self.len).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Signed distance of `p` to the cubic through the segment, measured along the
    /// normal, and the residual's gradient `∂r/∂p = n − w'(u)·e`.
    #[inline]
    fn curve_distance(&self, p: Point2) -> (f64, Point2) {
        let (dx, dy) = (p[0] - self.a[0], p[1] - self.a[1]);
        let along = dx * self.e[0] + dy * self.e[1];
        let line = dy * self.e[0] - dx * self.e[1];
        let n = [-self.e[1], self.e[0]];
        if !(along > 0.0 && along < self.len) {
            return (line, n);
        }
        let (u, l) = (along, self.len);
        let poly = self.alpha + self.beta * u;
        let w = u * (u - l) * poly;
        let dw = (2.0 * u - l) * poly + u * (u - l) * self.beta;
        (line - w, [n[0] - dw * self.e[0], n[1] - dw * self.e[1]])
    }

    /// The cubic's coefficients from the neighbouring vertices `prev` (before `a`)
    /// and `next` (after the segment's end); the chord (0, 0) where the contour
    /// turns by more than 45° at either end (a corner) or the fit is degenerate.
    fn fit_curve(&mut self, prev: Point2, next: Point2) {
        let local = |v: Point2| {
            let (dx, dy) = (v[0] - self.a[0], v[1] - self.a[1]);
            (
                dx * self.e[0] + dy * self.e[1],
                dy * self.e[0] - dx * self.e[1],
            )
        };
        let ((u1, w1), (u2, w2)) = (local(prev), local(next));
        let l = self.len;
        // a turn of more than 45° at an end: |w| > |u| for that neighbour, in the
        // frame of this segment (u measured from the nearer end)
        let corner = w1.abs() >= -u1 || w2.abs() >= u2 - l;
        let (q1, q2) = (u1 * (u1 - l), u2 * (u2 - l));
        if corner || !(q1 > 0.0 && q2 > 0.0 && u2 > u1) {
            return;
        }
        let (k1, k2) = (w1 / q1, w2 / q2);
        let beta = (k2 - k1) / (u2 - u1);
        let alpha = k1 - beta * u1;
        if alpha.is_finite() && beta.is_finite() {
            self.alpha = alpha;
            self.beta = beta;
        }
    }
}

/// Gauss–Newton stops when a step changes no homography parameter (Hartley frames,
/// points at distance √2 on average) by more than this: 1e-8 of the contour's size.
const STEP_TOLERANCE: f64 = 1e-8;

/// Segments looked at past the last improvement when a search starts from a
/// correspondence guess; [`TRACK_WINDOW`] while tracking between iterations.
const SEARCH_WINDOW: usize = 3;
/// See [`SEARCH_WINDOW`].
const TRACK_WINDOW: usize = 1;

/// The nearest segment to `p`, searched from `start` downhill in both
/// directions, looking `window` segments past the last improvement.
#[inline]
fn nearest_segment(segs: &[Segment], p: Point2, start: usize, window: usize) -> (usize, f64) {
    let n = segs.len();
    let (mut best, mut bd) = (start, segs[start].distance2(p));
    for dir in [1usize, n - 1] {
        let mut j = best;
        let mut misses = 0;
        while misses < window {
            j += dir;
            if j >= n {
                j -= n;
            }
            let d = segs[j].distance2(p);
            if d < bd {
                best = j;
                bd = d;
                misses = 0;
            } else {
                misses += 1;
            }
        }
    }
    (best, bd)
}

fn apply(t: &Matrix3<f64>, p: Point2) -> Point2 {
    [
        t[(0, 0)] * p[0] + t[(0, 1)] * p[1] + t[(0, 2)],
        t[(1, 0)] * p[0] + t[(1, 1)] * p[1] + t[(1, 2)],
    ]
}

/// `H·p` dehomogenized, with the 8 parameters `h` (`h₈ = 1`); `None` at infinity.
#[inline]
fn map(h: &[f64; 8], p: Point2) -> Option<(Point2, f64)> {
    let w = h[6] * p[0] + h[7] * p[1] + 1.0;
    if !(w.abs() > 1e-12) {
        return None;
    }
    let iw = 1.0 / w;
    Some((
        [
            (h[0] * p[0] + h[1] * p[1] + h[2]) * iw,
            (h[3] * p[0] + h[4] * p[1] + h[5]) * iw,
        ],
        iw,
    ))
}

/// The 8 entries of `m` before `m₃₃`, row by row (the homography parameters of
/// `ContourRegistration` when `m₃₃ = 1`).
fn leading8(m: &Matrix3<f64>) -> [f64; 8] {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
    ]
}

/// The parameters of `m / m₃₃` (`h₈ = 1`); `None` when `m₃₃` vanishes next to `‖m‖`.
fn scaled_params(m: &Matrix3<f64>) -> Option<[f64; 8]> {
    let w = m[(2, 2)];
    if !(w.abs() > 1e-9 * m.norm()) {
        return None;
    }
    Some(leading8(&(m / w)))
}

/// Outcome of refining one candidate.
#[derive(Debug, Clone, Copy)]
struct Refined {
    h: [f64; 8],
    /// Mean squared point-to-curve residual (Hartley units).
    cost: f64,
    iterations: usize,
}

/// A reusable registration against one desired contour: the desired contour's
/// normalization and the shift estimator are prepared once; after the first
/// call, [`ContourRegistration::register`] allocates nothing for current
/// contours no longer than those seen before.
#[derive(Debug, Clone)]
pub struct ContourRegistration {
    options: RegistrationOptions,
    n: usize,
    desired_orientation: f64,
    /// The desired contour in its Hartley frame.
    dn: Vec<Point2>,
    /// Its monomials `(x², xy, y², x, y, 1)` (the Gauss–Newton sums).
    dmono: Vec<[f64; 6]>,
    td: Matrix3<f64>,
    /// `td⁻¹`.
    td_inv: Matrix3<f64>,
    estimator: ShiftEstimator,
    /// The current contour, oriented like the desired one (`current.len()` points).
    cur: Vec<Point2>,
    /// `cur` resampled to `N` (when the lengths differ).
    work: Vec<Point2>,
    /// For each point of the shift-search contour, the segment of `cur` it lies on.
    seg_of_work: Vec<usize>,
    /// Segments of `cur` in its Hartley frame.
    segs: Vec<Segment>,
    /// Per desired point, the nearest segment found last (the search start).
    nearest: Vec<usize>,
    /// `nearest` of the best candidate.
    best_nearest: Vec<usize>,
    /// The last successful registration's state, for [`refine_pose`](Self::refine_pose).
    last: Option<Last>,
}

/// What [`ContourRegistration::refine_pose`] needs of the last registration (its
/// current polyline and nearest segments stay in the registration's buffers).
#[derive(Debug, Clone, Copy)]
struct Last {
    /// The current contour's Hartley frame.
    tc: Matrix3<f64>,
    /// The chosen homography (`‖H‖_F = 1`, normalized image coordinates).
    homography: Matrix3<f64>,
}

impl ContourRegistration {
    /// Prepares registrations against `desired` (validated: finite, `N ≥ 8`,
    /// non-degenerate) with `options` (checked).
    pub fn new(
        desired: &[Point2],
        options: RegistrationOptions,
    ) -> Result<Self, RegistrationError> {
        options.check()?;
        let area = validate(desired, "desired")?;
        let n = desired.len();
        reserve_points("desired", n, PEAK_BYTES_PER_POINT)?;
        let td = normalization(desired);
        let td_inv = td.try_inverse().ok_or_else(|| {
            RegistrationError::Geometry(GeometryError::Homography(
                "degenerate normalization of desired".into(),
            ))
        })?;
        let dn: Vec<Point2> = desired.iter().map(|&p| apply(&td, p)).collect();
        let dmono = dn
            .iter()
            .map(|&[x, y]| [x * x, x * y, y * y, x, y, 1.0])
            .collect();
        Ok(Self {
            options,
            n,
            desired_orientation: area.signum(),
            dn,
            dmono,
            td,
            td_inv,
            estimator: ShiftEstimator::new(desired, ShiftMethod::Affine)?,
            cur: Vec::with_capacity(n),
            work: vec![[0.0; 2]; n],
            seg_of_work: vec![0; n],
            segs: Vec::with_capacity(n),
            nearest: vec![0; n],
            best_nearest: vec![0; n],
            last: None,
        })
    }

    /// The options.
    pub fn options(&self) -> &RegistrationOptions {
        &self.options
    }

    /// Number of points of the desired contour.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True if the desired contour is empty (never, for a constructed registration).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Registers `current` (any length from 8 to [`MAX_POINTS`], any start, either
    /// orientation) onto the desired contour.
    pub fn register(&mut self, current: &[Point2]) -> Result<Registration, RegistrationError> {
        self.register_near(current, None)
    }

    /// Registers `current` as [`register`](Self::register) does and, with a
    /// `prior` homography (the last frame's, in a servo loop or a tracker), also
    /// refines from it; that candidate is kept when its mean squared residual is
    /// within [`PRIOR_BAND`] of the best one's (`Registration::tracked`). This
    /// keeps a symmetric shape's twin from frame to frame instead of letting the
    /// extraction noise pick one; without a usable prior it is `register`.
    pub fn register_near(
        &mut self,
        current: &[Point2],
        prior: Option<&Matrix3<f64>>,
    ) -> Result<Registration, RegistrationError> {
        self.last = None;
        if current.len() > MAX_POINTS {
            return Err(ContourError::CountTooLarge {
                max: MAX_POINTS,
                got: current.len(),
            }
            .into());
        }
        let area = validate(current, "current")?;
        let n = self.n;
        let nc = current.len();
        // `cur` and `segs` follow the current contour's length (any M ≥ 8)
        let grow = nc.saturating_sub(self.cur.capacity());
        self.cur.try_reserve_exact(grow).map_err(|_| AllocError {
            name: "current",
            bytes: crate::memory::bytes_of::<Point2>(nc),
        })?;
        let grow = nc.saturating_sub(self.segs.capacity());
        self.segs.try_reserve_exact(grow).map_err(|_| AllocError {
            name: "current",
            bytes: crate::memory::bytes_of::<Segment>(nc),
        })?;
        self.cur.clear();
        self.cur.extend_from_slice(current);
        let reversed = area.signum() != self.desired_orientation;
        if reversed {
            reverse_keep_first(&mut self.cur);
        }
        // The shift-search contour and, for each of its points, the segment of `cur`.
        if nc == n {
            self.work.copy_from_slice(&self.cur);
            for (i, s) in self.seg_of_work.iter_mut().enumerate() {
                *s = i;
            }
        } else {
            resample_segments_into(&self.cur, &mut self.work, Some(&mut self.seg_of_work))?;
        }
        // Candidates: the affine optima re-ranked by the projective residual, lowest
        // first; those within CANDIDATE_FACTOR of the best are refined.
        self.estimator.score_prechecked(&self.work)?;
        let mut ranked = [(0usize, f64::INFINITY); MAX_CANDIDATES];
        let found = self
            .estimator
            .projective_candidates(&mut ranked, WIDE_CANDIDATE_FACTOR);
        if found == 0 {
            return Err(RegistrationError::NoHomography);
        }
        let limit = ranked[0].1 * CANDIDATE_FACTOR + TIE_FLOOR;
        let count = ranked[..found]
            .iter()
            .take(self.options.candidates)
            .take_while(|&&(_, u)| u <= limit)
            .count()
            .max(1);
        // Current polyline in its own Hartley frame.
        let tc = normalization(&self.cur);
        self.segs.clear();
        for i in 0..nc {
            let a = apply(&tc, self.cur[i]);
            let b = apply(&tc, self.cur[(i + 1) % nc]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            // Hartley-normalized coordinates are O(1): no overflow to guard against
            let len = (dx * dx + dy * dy).sqrt();
            let e = if len > 0.0 {
                [dx / len, dy / len]
            } else {
                [1.0, 0.0]
            };
            self.segs.push(Segment {
                a,
                e,
                len,
                alpha: 0.0,
                beta: 0.0,
            });
        }
        // the cubic through each segment and its neighbouring vertices
        for i in 0..nc {
            let prev = self.segs[(i + nc - 1) % nc].a;
            let next = self.segs[(i + 2) % nc].a;
            self.segs[i].fit_curve(prev, next);
        }
        let tc_inv = tc.try_inverse().ok_or_else(|| {
            RegistrationError::Geometry(GeometryError::Homography(
                "degenerate normalization of current".into(),
            ))
        })?;

        let mut results: [Option<(Refined, f64, usize)>; MAX_CANDIDATES] = [None; MAX_CANDIDATES];
        let mut best_cost = f64::INFINITY;
        let mut refined = 0;
        for (slot, &(s, _)) in results.iter_mut().zip(&ranked[..count]) {
            let Some(h0) = self.initial(s, &tc) else {
                continue;
            };
            for m in 0..n {
                self.nearest[m] = self.seg_of_work[(m + s) % n];
            }
            refined += 1;
            let Some(r) = self.refine(h0, best_cost)? else {
                continue;
            };
            if r.cost < best_cost {
                best_cost = r.cost;
                self.best_nearest.copy_from_slice(&self.nearest);
            }
            let rotation = in_plane_rotation(&self.denormalize(&r.h, &tc_inv));
            *slot = Some((r, rotation, s));
        }
        // The candidate from the prior homography, seeded at the work point nearest
        // to the image of desired[0].
        let mut tracked: Option<(Refined, f64, usize)> = None;
        if let Some(h0) = prior.and_then(|p| self.hartley(p, &tc)) {
            if let Some((p0, _)) = map(&h0, self.dn[0]) {
                let s = self
                    .work
                    .iter()
                    .map(|&w| {
                        let q = apply(&tc, w);
                        (q[0] - p0[0]).powi(2) + (q[1] - p0[1]).powi(2)
                    })
                    .enumerate()
                    .fold(
                        (0, f64::INFINITY),
                        |b, (i, d)| if d < b.1 { (i, d) } else { b },
                    )
                    .0;
                for m in 0..n {
                    self.nearest[m] = self.seg_of_work[(m + s) % n];
                }
                refined += 1;
                // never abandoned: it is judged against the best one only at the end; a
                // prior far off can slide into a degenerate homography that folds the
                // desired contour onto a piece of the current one (a small point-to-curve
                // residual): such a candidate is dropped
                if let Some(r) = self
                    .refine(h0, f64::INFINITY)?
                    .filter(|r| self.covers(&r.h))
                {
                    if r.cost < best_cost {
                        best_cost = r.cost;
                        self.best_nearest.copy_from_slice(&self.nearest);
                    }
                    let rotation = in_plane_rotation(&self.denormalize(&r.h, &tc_inv));
                    tracked = Some((r, rotation, s));
                }
            }
        }
        if !best_cost.is_finite() {
            return Err(RegistrationError::NoHomography);
        }
        // Tie rule on the final mean squared residual; the smallest rotation wins,
        // unless the prior's candidate is within its band.
        let limit = best_cost * (1.0 + self.options.tie_tolerance) + 1e-20;
        let tied = results
            .iter()
            .flatten()
            .map(|&(r, rot, s)| ((r, rot, s), r.cost));
        let (chosen, ties) = smallest_rotation(tied, limit, |c| c.1);
        let in_band = tracked
            .as_ref()
            .is_some_and(|t| t.0.cost <= best_cost * (1.0 + PRIOR_BAND) + PRIOR_FLOOR);
        // the prior's candidate replaces the chosen one when it is another twin; when
        // it found the same one, the chosen (lower) residual is kept
        let other_twin = match (&tracked, &chosen) {
            (Some(t), Some(c)) => {
                (t.1 - c.1 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI
            }
            _ => f64::INFINITY,
        }
        .abs()
            > 1e-3;
        let keep_prior = in_band && other_twin;
        let chosen = if keep_prior { tracked } else { chosen };
        let (r, rotation, s) = chosen.ok_or(RegistrationError::NoHomography)?;
        let cost = if r.cost == best_cost {
            self.nearest.copy_from_slice(&self.best_nearest);
            r.cost
        } else {
            // a twin of the best: its nearest segments by a search from its shift
            for m in 0..n {
                self.nearest[m] = self.seg_of_work[(m + s) % n];
            }
            self.pass(&r.h, SEARCH_WINDOW, false)
                .ok_or(RegistrationError::NoHomography)?;
            self.pass(&r.h, TRACK_WINDOW, false)
                .ok_or(RegistrationError::NoHomography)?
                .cost
        };
        let mut homography = self.denormalize(&r.h, &tc_inv);
        let norm = homography.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(RegistrationError::NoHomography);
        }
        homography /= norm;
        if homography[(2, 2)] < 0.0 {
            homography = -homography;
        }
        // RMS point-to-curve distance in normalized image units, and where desired[0] lands.
        let rms = cost.sqrt() / tc[(0, 0)];
        let first = match map(&r.h, self.dn[0]) {
            Some((p, _)) => (self.nearest[0], self.segs[self.nearest[0]].foot(p)),
            None => (self.nearest[0], 0.0),
        };
        let pos = first.0 as f64 + first.1;
        let ncf = nc as f64;
        let mut offset = if reversed {
            (ncf - pos).rem_euclid(ncf)
        } else {
            pos
        };
        if offset >= ncf {
            offset -= ncf;
        }
        let shift = (offset.round() as usize) % nc;
        self.last = Some(Last { tc, homography });
        Ok(Registration {
            homography,
            shift,
            offset,
            rms,
            iterations: r.iterations,
            ties,
            candidates: refined,
            rotation,
            reversed,
            tracked: in_band,
        })
    }

    /// Whether the desired contour mapped by `h` (Hartley frames) encloses about the
    /// current contour's area (a ratio within 1/2 to 2), as every homography between
    /// two views of the same outline does; a degenerate one folds it onto a piece.
    fn covers(&self, h: &[f64; 8]) -> bool {
        // twice the shoelace area of the mapped desired points and of the current
        // polyline's vertices, both in the current contour's Hartley frame
        let Some(mut prev) = self.dn.last().and_then(|&d| map(h, d)).map(|(p, _)| p) else {
            return false;
        };
        let mut mapped = 0.0;
        for &d in &self.dn {
            let Some((p, _)) = map(h, d) else {
                return false;
            };
            mapped += prev[0] * p[1] - prev[1] * p[0];
            prev = p;
        }
        let nc = self.segs.len();
        let current: f64 = (0..nc)
            .map(|i| {
                let (a, b) = (self.segs[i].a, self.segs[(i + 1) % nc].a);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum();
        let ratio = mapped / current;
        ratio.is_finite() && (0.5..=2.0).contains(&ratio)
    }

    /// A homography `current ∝ H·desired` (normalized image coordinates) in the
    /// Hartley frames with `h₈ = 1`; `None` if it is not finite or `h₃₃` vanishes.
    fn hartley(&self, h: &Matrix3<f64>, tc: &Matrix3<f64>) -> Option<[f64; 8]> {
        if !h.iter().all(|v| v.is_finite()) {
            return None;
        }
        scaled_params(&(tc * h * self.td_inv))
    }

    /// The homography of the cyclic correspondence `desired[m] ↔ work[(m + s) mod N]`
    /// (the shift search's projective fit), in the Hartley frames (`h₈ = 1`).
    fn initial(&self, s: usize, tc: &Matrix3<f64>) -> Option<[f64; 8]> {
        let h = self.estimator.projective_homography(s)?;
        self.hartley(&h, tc)
    }

    /// `H` in normalized image coordinates from the Hartley-frame parameters.
    fn denormalize(&self, h: &[f64; 8], tc_inv: &Matrix3<f64>) -> Matrix3<f64> {
        let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
        tc_inv * hn * self.td
    }

    /// One pass over the desired points at `h`: the nearest segments are updated
    /// (searched `window` segments past the last improvement), and the sums of the
    /// squared point-to-curve residuals is returned,
    /// with JᵀJ and Jᵀr of the residuals when `jacobian` is set. `None` if a point
    /// maps to infinity.
    fn pass(&mut self, h: &[f64; 8], window: usize, jacobian: bool) -> Option<Pass> {
        // With q = (x, y, 1) and the normal (n_x, n_y) scaled by 1/w, the residual's
        // gradient is J = [n_x·q, n_y·q, b·(x, y)] (b = −n·p), so JᵀJ and Jᵀr are
        // weighted sums of the desired monomials M = (x², xy, y², x, y, 1):
        // sums[k][i] = Σ w_k·M_i for w = (n_x², n_x n_y, n_y², n_x b, n_y b, b²), and
        // rsums[k][i] = Σ r·(n_x, n_y, b)_k·(x, y, 1)_i.
        let mut sums = [[0.0f64; 6]; 6];
        let mut rsums = [[0.0f64; 3]; 3];
        let mut cost = 0.0;
        for ((d, mono), j) in self.dn.iter().zip(&self.dmono).zip(self.nearest.iter_mut()) {
            let (p, iw) = map(h, *d)?;
            let (k, _) = nearest_segment(&self.segs, p, *j, window);
            *j = k;
            let (r, grad) = self.segs[k].curve_distance(p);
            cost += r * r;
            if jacobian {
                let (nx, ny) = (grad[0] * iw, grad[1] * iw);
                let b = -(nx * p[0] + ny * p[1]);
                let w = [nx * nx, nx * ny, ny * ny, nx * b, ny * b, b * b];
                for (row, wk) in sums.iter_mut().zip(w) {
                    for (acc, m) in row.iter_mut().zip(mono) {
                        *acc += wk * m;
                    }
                }
                for (row, rk) in rsums.iter_mut().zip([r * nx, r * ny, r * b]) {
                    for (acc, m) in row.iter_mut().zip(&mono[3..]) {
                        *acc += rk * m;
                    }
                }
            }
        }
        let mut a = M8::zeros();
        let mut g = V8::zeros();
        if jacobian {
            // index of M for the entries of q·qᵀ and q·(x, y)ᵀ
            const QQ: [[usize; 3]; 3] = [[0, 1, 3], [1, 2, 4], [3, 4, 5]];
            const QP: [[usize; 2]; 3] = [[0, 1], [1, 2], [3, 4]];
            for (block, (r0, c0)) in [(0usize, (0usize, 0usize)), (1, (0, 3)), (2, (3, 3))] {
                for i in 0..3 {
                    for k in 0..3 {
                        a[(r0 + i, c0 + k)] = sums[block][QQ[i][k]];
                    }
                }
            }
            for (block, r0) in [(3usize, 0usize), (4, 3)] {
                for i in 0..3 {
                    for k in 0..2 {
                        a[(r0 + i, 6 + k)] = sums[block][QP[i][k]];
                    }
                }
            }
            for i in 0..2 {
                for k in 0..2 {
                    a[(6 + i, 6 + k)] = sums[5][QP[i][k]];
                }
            }
            for i in 0..8 {
                for k in 0..i {
                    a[(i, k)] = a[(k, i)];
                }
            }
            // Jᵀr = [Σ r n_x q, Σ r n_y q, Σ r b (x, y)]
            for i in 0..3 {
                g[i] = rsums[0][i];
                g[3 + i] = rsums[1][i];
            }
            g[6] = rsums[2][0];
            g[7] = rsums[2][1];
        }
        let n = self.n as f64;
        Some(Pass {
            cost: cost / n,
            a,
            g,
        })
    }

    /// Gauss–Newton with Levenberg–Marquardt damping from `h` on the point-to-curve
    /// residual; abandons the candidate when it stays far above `best_cost`. Leaves
    /// the nearest segments of the accepted parameters in `self.nearest`.
    fn refine(
        &mut self,
        h: [f64; 8],
        best_cost: f64,
    ) -> Result<Option<Refined>, crate::interrupt::Interrupted> {
        let mut stopped = false;
        let out = self.refine_polled(h, best_cost, &mut stopped);
        if stopped {
            Err(crate::interrupt::Interrupted)
        } else {
            Ok(out)
        }
    }

    /// [`refine`](Self::refine), polling [`crate::interrupt`] every iteration (`stopped`
    /// set and `None` when it says stop).
    fn refine_polled(
        &mut self,
        mut h: [f64; 8],
        best_cost: f64,
        stopped: &mut bool,
    ) -> Option<Refined> {
        let mut mu: f64 = 1e-4;
        let mut accepted: Option<(Pass, [f64; 8])> = None;
        let mut iterations = 0;
        let mut last_accepted = false;
        for it in 0..=self.options.max_iterations {
            if crate::interrupt::poll().is_err() {
                *stopped = true;
                return None;
            }
            // a wide nearest-segment search on the first pass only
            let window = if it == 0 { SEARCH_WINDOW } else { TRACK_WINDOW };
            let now = self.pass(&h, window, true);
            let cost = now.as_ref().map_or(f64::INFINITY, |p| p.cost);
            let previous = accepted.as_ref().map(|(p, _)| p.cost);
            last_accepted = match previous {
                None => cost.is_finite(),
                Some(c0) => cost < c0,
            };
            if let (true, Some(now)) = (last_accepted, now) {
                let done = previous.is_some_and(|c0| c0 - cost <= self.options.tolerance * c0)
                    || cost <= 1e-30;
                accepted = Some((now, h));
                iterations = it;
                mu = (mu * 0.3).max(1e-12);
                // converged, or a candidate that stays far above the best one so far
                if done || (it >= 2 && cost > 25.0 * best_cost) {
                    break;
                }
            } else {
                mu *= 10.0;
                if mu > 1e8 {
                    break;
                }
            }
            if it == self.options.max_iterations {
                break;
            }
            let (p0, h0) = accepted.as_ref()?;
            let mut damped = p0.a;
            for i in 0..8 {
                damped[(i, i)] += mu * p0.a[(i, i)] + 1e-15;
            }
            let step = damped.cholesky()?.solve(&(-p0.g));
            if last_accepted && step.amax() < STEP_TOLERANCE {
                // converged: the accepted parameters are within the step of the optimum
                break;
            }
            for (hi, (h0i, si)) in h.iter_mut().zip(h0.iter().zip(step.iter())) {
                *hi = h0i + si;
            }
        }
        let (pass, h) = accepted?;
        if !last_accepted {
            // the nearest segments of the accepted parameters
            self.pass(&h, TRACK_WINDOW, false)?;
        }
        Some(Refined {
            h,
            cost: pass.cost,
            iterations,
        })
    }
}

impl ContourRegistration {
    /// The homography of the last registration (`None` before the first one and
    /// after a call that failed).
    pub fn last_homography(&self) -> Option<&Matrix3<f64>> {
        self.last.as_ref().map(|l| &l.homography)
    }

    /// The pose of the last registered contour's camera in the desired frame,
    /// with the target plane `nᵀP_d = d` known in the desired frame (unit `normal`,
    /// `distance > 0` metres).
    ///
    /// The registration's homography is decomposed ([`decompose_homography`]) and
    /// the pose refined by Levenberg–Marquardt on the registration's own
    /// point-to-curve residual over the 6 pose parameters,
    /// `H(cRd, ctd) ∝ cRd + ctd·nᵀ/d`, with updates `cRd ← exp([δω]×)·cRd`,
    /// `ctd ← ctd + δt`. A free homography spends 2 of its 8 parameters on the
    /// plane's orientation; with the plane known they only absorb the contours'
    /// sub-pixel error, which decomposition then turns into pose error (about
    /// 100 mm per pixel for a 16 cm target at 1 m). The constrained fit is the
    /// least-squares pose of the same residual (`docs/conventions.md` gives the
    /// measured accuracy). Projected points keep their exact pose. It stops when a
    /// step changes the mean squared residual by less than `tolerance` (relative,
    /// either way), moves the homography by less than 1e-8 of the contour's size, or
    /// after `max_iterations` (the registration's options).
    pub fn refine_pose(
        &mut self,
        normal: &Vector3<f64>,
        distance: f64,
    ) -> Result<PoseFit, RegistrationError> {
        let n = check_plane(normal, distance, "desired_plane", "desired_plane")?;
        let last = self.last.ok_or(RegistrationError::NotRegistered)?;
        let (r0, t0) = decompose_homography(&last.homography, &n, distance)?;
        let td_inv = self.td_inv;
        let nd = n.transpose() / distance;
        // the Hartley-frame parameters (h₈ = 1) of a pose, and the unscaled matrix
        let params = |r: &Matrix3<f64>, t: &Vector3<f64>| -> Option<([f64; 8], Matrix3<f64>)> {
            let m = last.tc * (r + t * nd) * td_inv;
            Some((scaled_params(&m)?, m))
        };
        let (mut r, mut t) = (r0, t0);
        let mut mu: f64 = 1e-4;
        let mut accepted: Option<PoseState> = None;
        let mut iterations = 0;
        let mut last_accepted = false;
        for it in 0..=self.options.max_iterations {
            // Ctrl-C from Python (a pass is O(N); up to 1000 iterations at 10⁶ points)
            crate::interrupt::poll()?;
            let now = params(&r, &t)
                .and_then(|(h, m)| self.pass(&h, TRACK_WINDOW, true).map(|p| (p, h, m)));
            let cost = now.as_ref().map_or(f64::INFINITY, |(p, _, _)| p.cost);
            let previous = accepted.as_ref().map(|a| a.pass.cost);
            last_accepted = match previous {
                None => cost.is_finite(),
                Some(c0) => cost < c0,
            };
            if let (true, Some((pass, h, m))) = (last_accepted, now) {
                let done = previous.is_some_and(|c0| c0 - cost <= self.options.tolerance * c0)
                    || cost <= 1e-30;
                accepted = Some(PoseState { pass, r, t, h, m });
                iterations = it;
                mu = (mu * 0.3).max(1e-12);
                if done {
                    break;
                }
            } else {
                // a step that changes the residual by less than the tolerance either
                // way: at the optimum (rounding decides the sign of the change)
                if previous.is_some_and(|c0| cost - c0 <= self.options.tolerance * c0) {
                    break;
                }
                mu *= 10.0;
                if mu > 1e8 {
                    break;
                }
            }
            if it == self.options.max_iterations {
                break;
            }
            let Some(PoseState {
                pass: p0,
                r: ra,
                t: ta,
                h: h0,
                m: m0,
            }) = accepted.as_ref()
            else {
                break;
            };
            // G = ∂h/∂(δω, δt) at the accepted pose: ∂H/∂δω_k = [e_k]×·cRd,
            // ∂H/∂δt_k = e_k·nᵀ/d, ∂M = T_c·∂H·T_d⁻¹, ∂h_i = (∂M_i − h_i·∂M₃₃)/M₃₃
            let mut g = SMatrix::<f64, 8, 6>::zeros();
            for k in 0..6 {
                let mut e = Vector3::zeros();
                e[k % 3] = 1.0;
                let dh = if k < 3 { e.cross_matrix() * ra } else { e * nd };
                let dm = last.tc * dh * td_inv;
                let w = m0[(2, 2)];
                let entries = leading8(&dm);
                for i in 0..8 {
                    g[(i, k)] = (entries[i] - h0[i] * dm[(2, 2)]) / w;
                }
            }
            let a6 = g.transpose() * p0.a * g;
            let g6 = g.transpose() * p0.g;
            let mut damped = a6;
            for i in 0..6 {
                damped[(i, i)] += mu * a6[(i, i)] + 1e-15;
            }
            let Some(chol) = damped.cholesky() else {
                break;
            };
            let step = chol.solve(&(-g6));
            if last_accepted && (g * step).amax() < STEP_TOLERANCE {
                break;
            }
            let dw = Vector3::new(step[0], step[1], step[2]);
            r = so3_exp(&dw) * ra;
            t = ta + Vector3::new(step[3], step[4], step[5]);
        }
        let Some(PoseState { pass, r, t, h, .. }) = accepted else {
            return Err(RegistrationError::NoHomography);
        };
        if !last_accepted {
            // the nearest segments of the accepted pose
            self.pass(&h, TRACK_WINDOW, false)
                .ok_or(RegistrationError::NoHomography)?;
        }
        Ok(PoseFit {
            pose: inverse_rigid(&compose(&r, &t)),
            rms: pass.cost.sqrt() / last.tc[(0, 0)],
            iterations,
        })
    }
}

/// An accepted pose of [`ContourRegistration::refine_pose`]: its pass, the pose
/// `(cRd, ctd)`, its Hartley-frame parameters `h` (`h₈ = 1`) and the unscaled matrix.
#[derive(Debug, Clone, Copy)]
struct PoseState {
    pass: Pass,
    r: Matrix3<f64>,
    t: Vector3<f64>,
    h: [f64; 8],
    m: Matrix3<f64>,
}

/// The pose fitted by [`ContourRegistration::refine_pose`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseFit {
    /// `cdMc`: the current camera's pose in the desired camera frame (4×4, metres).
    pub pose: Matrix4<f64>,
    /// RMS distance of the desired points mapped by the pose's homography to the
    /// current contour (normalized image units; at least the registration's `rms`).
    pub rms: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
}

type M8 = SMatrix<f64, 8, 8>;
type V8 = SVector<f64, 8>;

/// The sums of one pass over the desired points (see `ContourRegistration::pass`).
#[derive(Debug, Clone, Copy)]
struct Pass {
    /// Mean squared point-to-curve residual.
    cost: f64,
    a: M8,
    g: V8,
}

/// The in-plane rotation implied by a homography (radians, from x towards y).
fn in_plane_rotation(h: &Matrix3<f64>) -> f64 {
    (h[(1, 0)] - h[(0, 1)]).atan2(h[(0, 0)] + h[(1, 1)])
}

/// One-shot registration (builds a [`ContourRegistration`]; reuse one in loops).
pub fn register_contours(
    current: &[Point2],
    desired: &[Point2],
    options: RegistrationOptions,
) -> Result<Registration, RegistrationError> {
    ContourRegistration::new(desired, options)?.register(current)
}

/// The target plane `nᵀP = d` in a camera frame from the target pose `cMo`
/// (the target lies in its plane `z = 0`): `n = ±cRo·e_z` and `d = n·cto`,
/// the sign chosen so that `d > 0` (metres, the camera centre's distance to the plane).
pub fn target_plane(c_m_o: &Matrix4<f64>) -> Result<(Vector3<f64>, f64), GeometryError> {
    crate::geometry::check_pose(c_m_o, "cMo")?;
    let n = Vector3::new(c_m_o[(0, 2)], c_m_o[(1, 2)], c_m_o[(2, 2)]);
    let t = Vector3::new(c_m_o[(0, 3)], c_m_o[(1, 3)], c_m_o[(2, 3)]);
    let d = n.dot(&t);
    if !(d.abs() > 0.0 && d.is_finite()) {
        return Err(GeometryError::Plane {
            name: "cMo",
            reason: "the camera centre lies in the target plane",
        });
    }
    Ok(if d > 0.0 { (n, d) } else { (-n, -d) })
}

/// The pose of the current camera in the desired camera frame, `cdMc` (4×4),
/// from the registration of `current` onto `desired`, with the target plane
/// `nᵀP_d = d` known in the desired camera frame (unit `normal`, `distance > 0`
/// metres). Returns the pose and the registration.
pub fn contour_pose(
    registration: &mut ContourRegistration,
    current: &[Point2],
    normal: &Vector3<f64>,
    distance: f64,
) -> Result<(Matrix4<f64>, Registration), RegistrationError> {
    check_plane(normal, distance, "desired_plane", "desired_plane")?;
    let reg = registration.register(current)?;
    Ok((registration.refine_pose(normal, distance)?.pose, reg))
}

impl RegistrationError {
    /// The argument or option the error is about (`None` when no homography was found).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Interrupted(e) => e.parameter(),
            Self::Contour(e) => e.parameter(),
            Self::Shift(e) => e.parameter(),
            Self::Geometry(e) => e.parameter(),
            Self::BadOption { name, .. } => Some(name),
            Self::NoHomography | Self::NotRegistered => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{inverse_rigid, pose_to_matrix, project_points};

    fn blob(n: usize, phase: f64) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = phase + std::f64::consts::TAU * i as f64 / n as f64;
                let r = 0.1
                    * (1.0 + 0.12 * (2.0 * t).cos() - 0.08 * (3.0 * t).sin()
                        + 0.05 * (4.0 * t + 0.3).cos());
                [r * t.cos(), r * t.sin(), 0.0]
            })
            .collect()
    }

    fn view(pose: [f64; 6], pts: &[[f64; 3]]) -> Vec<Point2> {
        let m = pose_to_matrix(&pose).unwrap_or_else(|_| Matrix4::identity());
        project_points(&m, pts).map(|(p, _)| p).unwrap_or_default()
    }

    #[test]
    fn projected_points_register_exactly() -> Result<(), RegistrationError> {
        let target = blob(128, 0.0);
        let d_pose = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let c_pose = [0.03, -0.02, 1.1, 20.0, -15.0, 140.0];
        let desired = view(d_pose, &target);
        let mut current = view(c_pose, &target);
        current.rotate_left(37);
        let reg = register_contours(&current, &desired, RegistrationOptions::default())?;
        assert!(reg.rms < 1e-12, "rms {}", reg.rms);
        assert_eq!(reg.shift, 128 - 37);
        // the exact homography maps desired onto current
        let h = reg.homography;
        for (m, d) in desired.iter().enumerate() {
            let p = h * Vector3::new(d[0], d[1], 1.0);
            let c = current[(m + reg.shift) % 128];
            assert!((p.x / p.z - c[0]).abs() < 1e-9 && (p.y / p.z - c[1]).abs() < 1e-9);
        }
        // and the pose
        let c_m_o = pose_to_matrix(&c_pose)?;
        let d_m_o = pose_to_matrix(&d_pose)?;
        let (n, dist) = target_plane(&d_m_o)?;
        let mut r = ContourRegistration::new(&desired, RegistrationOptions::default())?;
        let (d_m_c, _) = contour_pose(&mut r, &current, &n, dist)?;
        let truth = d_m_o * inverse_rigid(&c_m_o);
        assert!((d_m_c - truth).amax() < 1e-9, "{d_m_c} vs {truth}");
        Ok(())
    }

    #[test]
    fn independent_samplings_register_closely() -> Result<(), RegistrationError> {
        // desired sampled at 200 points, current at 150 from another start, reversed
        let desired = view([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], &blob(200, 0.0));
        let mut current = view([0.02, 0.01, 0.9, -25.0, 10.0, -120.0], &blob(150, 0.37));
        current.reverse();
        let reg = register_contours(&current, &desired, RegistrationOptions::default())?;
        assert!(reg.reversed);
        assert!(reg.rms < 2e-5, "rms {}", reg.rms);
        Ok(())
    }

    #[test]
    fn bad_options_and_contours_are_named() {
        let d = view([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], &blob(32, 0.0));
        let bad = RegistrationOptions {
            candidates: 0,
            ..Default::default()
        };
        assert!(matches!(
            ContourRegistration::new(&d, bad),
            Err(RegistrationError::BadOption {
                name: "candidates",
                ..
            })
        ));
        let flat = vec![[0.02, 0.02]; 32];
        assert!(matches!(
            register_contours(&flat, &d, RegistrationOptions::default()),
            Err(RegistrationError::Contour(ContourError::Degenerate {
                name: "current",
                ..
            }))
        ));
        assert!(matches!(
            register_contours(&d, &flat, RegistrationOptions::default()),
            Err(RegistrationError::Contour(ContourError::Degenerate {
                name: "desired",
                ..
            }))
        ));
    }

    /// Deterministic noise of `amp` (normalized units) on every coordinate.
    fn jitter(points: &mut [Point2], amp: f64, seed: u64) {
        let mut rng = crate::test_rng::Lcg::new(seed);
        let mut next = || rng.unit() - 0.5;
        for p in points.iter_mut() {
            p[0] += 2.0 * amp * next();
            p[1] += 2.0 * amp * next();
        }
    }

    #[test]
    fn the_plane_constrained_pose_beats_the_decomposition_on_noisy_contours(
    ) -> Result<(), RegistrationError> {
        // 10 views of a 16 cm blob at about 1 m, both contours with 0.01 px of
        // noise at f = 800 px and sampled from different phases (no correspondence)
        let d_pose = [0.01, -0.01, 1.0, 8.0, -12.0, 0.0];
        let d_m_o = pose_to_matrix(&d_pose)?;
        let (n, dist) = target_plane(&d_m_o)?;
        let amp = 0.01 / 800.0;
        let mut desired = view(d_pose, &blob(256, 0.0));
        jitter(&mut desired, amp, 1);
        let mut reg = ContourRegistration::new(&desired, RegistrationOptions::default())?;
        assert_eq!(
            reg.refine_pose(&n, dist),
            Err(RegistrationError::NotRegistered)
        );
        let (mut decomposed, mut refined) = (0.0, 0.0);
        for k in 0..10 {
            let kf = k as f64;
            let c_pose = [
                0.02 * (kf - 5.0) / 5.0,
                0.01 * (kf % 3.0 - 1.0),
                1.0 + 0.03 * kf,
                4.0 * kf - 15.0,
                25.0 - 5.0 * kf,
                36.0 * kf - 170.0,
            ];
            let mut current = view(c_pose, &blob(200, 0.37 * kf));
            jitter(&mut current, amp, 10 + k);
            let r = reg.register(&current)?;
            let fit = reg.refine_pose(&n, dist)?;
            // the constrained fit of the same residual cannot beat the free one
            assert!(fit.rms >= r.rms * (1.0 - 1e-9), "{} < {}", fit.rms, r.rms);
            let truth = d_m_o * inverse_rigid(&pose_to_matrix(&c_pose)?);
            let error = |m: &Matrix4<f64>| {
                (m.fixed_view::<3, 1>(0, 3) - truth.fixed_view::<3, 1>(0, 3)).norm()
            };
            decomposed += error(&crate::geometry::homography_pose(&r.homography, &n, dist)?);
            refined += error(&fit.pose);
        }
        assert!(
            refined < 0.5 * decomposed,
            "refined {refined} vs decomposed {decomposed}"
        );
        // a failed registration forgets the last one
        let flat = vec![[0.02, 0.02]; 32];
        assert!(reg.register(&flat).is_err());
        assert_eq!(reg.last_homography(), None);
        assert_eq!(
            reg.refine_pose(&n, dist),
            Err(RegistrationError::NotRegistered)
        );
        Ok(())
    }
}
