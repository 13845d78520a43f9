//! Image moments of a planar region bounded by a contour, the moment features
//! of Tahri & Chaumette (2005) and their interaction matrices.
//!
//! The contour is a closed polygon of normalized image points (the region's
//! boundary, any starting point, either orientation). Its moments
//! `m_ij = ∬_R x^i·y^j dx dy` are computed exactly by Green's theorem.
//!
//! For a planar object with `1/Z = A·x + B·y + C` in the current camera frame,
//! the time derivative of a region moment under the camera screw `v` is
//! `ṁ_ij = L_mij·v` with (Chaumette 2004, derived with the Reynolds transport
//! theorem from the point interaction matrix):
//!
//! ```text
//! m_vx = −i·(A·m_ij + B·m_{i−1,j+1} + C·m_{i−1,j}) − A·m_ij
//! m_vy = −j·(A·m_{i+1,j−1} + B·m_ij + C·m_{i,j−1}) − B·m_ij
//! m_vz = (i+j+3)·(A·m_{i+1,j} + B·m_{i,j+1} + C·m_ij) − C·m_ij
//! m_ωx = (i+j+3)·m_{i,j+1} + j·m_{i,j−1}
//! m_ωy = −(i+j+3)·m_{i+1,j} − i·m_{i−1,j}
//! m_ωz = i·m_{i−1,j+1} − j·m_{i+1,j−1}
//! ```
//!
//! The features `s = (x_n, y_n, a_n, c_i, c_j, α)` (decoupled for a goal
//! parallel to the object plane):
//!
//! * `a = m₀₀`, `x_g = m₁₀/a`, `y_g = m₀₁/a`, centred moments `μ_pq`;
//! * `a_n = Z*·√(a*/a)` (metres: the depth the area implies), `x_n = a_n·x_g`, `y_n = a_n·y_g`;
//! * `c_i, c_j`: two moment invariants for the out-of-plane rotations, chosen by
//!   the symmetry of the goal region ([`INVARIANT_NAMES`], [`default_features`]);
//! * `α = arg(C_f0)/f` (radians): `f = 2` is the principal axis
//!   `½·atan2(2μ₁₁, μ₂₀ − μ₀₂)` of Tahri & Chaumette; an n-fold symmetric region
//!   uses the lowest non-vanishing frequency `f ≤ 6`.
//!
//! The interaction matrix of the features is exact: every feature is computed in
//! forward-mode dual arithmetic whose derivative part is seeded with `L_mij`.
//! A feature that the region cannot define (an invariant or an orientation
//! moment that vanishes) is a [`MomentError::Degenerate`] that says which.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::Matrix6;
use thiserror::Error;

use crate::Point2;

/// Errors of the moment computations.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MomentError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// Fewer than three vertices.
    #[error("{name} needs at least 3 points, got {got}")]
    TooFewPoints {
        /// Argument name.
        name: &'static str,
        /// Points given.
        got: usize,
    },
    /// A NaN or infinite coordinate or parameter.
    #[error("{0} contains a non-finite value")]
    NonFinite(&'static str),
    /// Values whose moments do not fit in a double (overflow or underflow).
    #[error("{0}: the moments are not representable in double precision (coordinates too large or too small); give normalized image coordinates")]
    Range(&'static str),
    /// A plane that puts part of the region behind the camera.
    #[error("plane: 1/Z = A·x + B·y + C must be positive at every point of the region (the object in front of the camera), got {value} at point {index}")]
    BehindCamera {
        /// Index of the first offending point.
        index: usize,
        /// `A·x + B·y + C` there.
        value: f64,
    },
    /// A region of (numerically) zero area.
    #[error("{0} encloses no area (collinear or repeated points)")]
    ZeroArea(&'static str),
    /// A feature that the shape cannot define.
    #[error("{name}: {reason}")]
    Degenerate {
        /// Argument name.
        name: &'static str,
        /// What is degenerate.
        reason: &'static str,
    },
    /// An order above the supported maximum.
    #[error("moment order must be at most {max}, got {got}")]
    Order {
        /// Maximum order.
        max: usize,
        /// Requested order.
        got: usize,
    },
    /// An `α` frequency outside `2..=6` (`C₁₀` of centred moments vanishes: `f = 1`
    /// defines no orientation).
    #[error("alpha_frequency must be between 2 and 6 (1 defines no orientation: the centred C10 vanishes), got {0}")]
    AlphaFrequency(usize),
    /// An invariant index outside [`INVARIANT_NAMES`].
    #[error("invariants: index {0} is not one of the {n} invariants", n = INVARIANT_NAMES.len())]
    Invariant(usize),
    /// A bad depth or area parameter.
    #[error("{name} must be a positive finite number, got {}", crate::Shown(*value))]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value.
        value: f64,
    },
}

/// Highest moment order of [`polygon_moments`].
pub const MAX_ORDER: usize = 8;

/// Gauss–Legendre nodes and weights on `[0, 1]` for `n ∈ 2..=6` nodes.
fn gauss_legendre(n: usize) -> ([f64; 6], [f64; 6]) {
    // Nodes on [−1, 1] (positive half) and weights, from the Legendre polynomials.
    let (x, w): (&[f64], &[f64]) = match n {
        2 => (&[0.577_350_269_189_625_8], &[1.0]),
        3 => (&[0.0, 0.774_596_669_241_483_4], &[8.0 / 9.0, 5.0 / 9.0]),
        4 => (
            &[0.339_981_043_584_856_3, 0.861_136_311_594_052_6],
            &[0.652_145_154_862_546_1, 0.347_854_845_137_453_9],
        ),
        5 => (
            &[0.0, 0.538_469_310_105_683_1, 0.906_179_845_938_664],
            &[
                0.568_888_888_888_888_9,
                0.478_628_670_499_366_5,
                0.236_926_885_056_189_1,
            ],
        ),
        _ => (
            &[
                0.238_619_186_083_196_9,
                0.661_209_386_466_264_5,
                0.932_469_514_203_152,
            ],
            &[
                0.467_913_934_572_691,
                0.360_761_573_048_138_6,
                0.171_324_492_379_170_3,
            ],
        ),
    };
    let mut ts = [0.0; 6];
    let mut ws = [0.0; 6];
    let mut k = 0;
    for (xi, wi) in x.iter().zip(w) {
        if *xi == 0.0 {
            ts[k] = 0.5;
            ws[k] = 0.5 * wi;
            k += 1;
        } else {
            for sgn in [-1.0, 1.0] {
                ts[k] = 0.5 * (1.0 + sgn * xi);
                ws[k] = 0.5 * wi;
                k += 1;
            }
        }
    }
    (ts, ws)
}

/// Binomial coefficients `C(n, k)` for `n ≤ 2·MAX_ORDER` (Pascal's triangle, exact).
const BINOMIAL: [[f64; 2 * MAX_ORDER + 1]; 2 * MAX_ORDER + 1] = {
    let mut t = [[0.0; 2 * MAX_ORDER + 1]; 2 * MAX_ORDER + 1];
    let mut n = 0;
    while n <= 2 * MAX_ORDER {
        t[n][0] = 1.0;
        let mut k = 1;
        while k <= n {
            t[n][k] = t[n - 1][k - 1] + if k < n { t[n - 1][k] } else { 0.0 };
            k += 1;
        }
        n += 1;
    }
    t
};

fn binomial(n: usize, k: usize) -> f64 {
    BINOMIAL[n][k]
}

/// Raw moments `m_ij` (`i + j ≤ order`) of the polygon region bounded by `points`.
///
/// Returned as a row-major `(order+1) × (order+1)` table: entry `i·(order+1) + j`
/// is `m_ij` (zero for `i + j > order`). Exact for the polygon (Green's theorem
/// with Gauss–Legendre nodes along each edge, exact for these polynomials); the
/// sign is chosen so that `m₀₀ > 0` whatever the orientation. Units: normalized
/// image units to the power `i + j + 2`.
pub fn polygon_moments(points: &[Point2], order: usize) -> Result<Vec<f64>, MomentError> {
    if order > MAX_ORDER {
        return Err(MomentError::Order {
            max: MAX_ORDER,
            got: order,
        });
    }
    let w = order + 1;
    let mut m = vec![0.0; w * w];
    moments_into(points, order, &mut m)?;
    Ok(m)
}

/// [`polygon_moments`] into a caller's `(order+1)²` table (no allocation).
fn moments_into(points: &[Point2], order: usize, m: &mut [f64]) -> Result<(), MomentError> {
    check_polygon(points, "points")?;
    let w = order + 1;
    m.fill(0.0);
    let n = points.len();
    // Green's theorem: m_pq = ∮ x^{p+1}·y^q/(p+1) dy. Along an edge x, y are linear
    // in t ∈ [0, 1] and dy = (y1 − y0) dt, so the integrand is a polynomial of degree
    // p + q + 1 ≤ 2·MAX_ORDER + 1 in t: Gauss–Legendre with `order/2 + 2` nodes
    // (exact to degree `order + 3`) integrates it exactly.
    let nodes = order / 2 + 2;
    let (ts, ws) = gauss_legendre(nodes);
    let mut xp = [0.0; MAX_ORDER + 2];
    let mut yp = [0.0; MAX_ORDER + 1];
    for k in 0..n {
        let [x0, y0] = points[k];
        let [x1, y1] = points[(k + 1) % n];
        let (dx, dy) = (x1 - x0, y1 - y0);
        for node in 0..nodes {
            let t = ts[node];
            let (x, y) = (x0 + t * dx, y0 + t * dy);
            let wdy = ws[node] * dy;
            xp[0] = 1.0;
            yp[0] = 1.0;
            for e in 1..=order + 1 {
                xp[e] = xp[e - 1] * x;
            }
            for e in 1..=order {
                yp[e] = yp[e - 1] * y;
            }
            for p in 0..=order {
                let a = wdy * xp[p + 1];
                let row = &mut m[p * w..p * w + (order - p) + 1];
                for (q, slot) in row.iter_mut().enumerate() {
                    *slot += a * yp[q];
                }
            }
        }
    }
    for p in 0..=order {
        for q in 0..=(order - p) {
            m[p * w + q] /= (p + 1) as f64;
        }
    }
    let sign = if m[0] < 0.0 { -1.0 } else { 1.0 };
    for v in m.iter_mut() {
        *v *= sign;
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(MomentError::Range("points"));
    }
    let scale = points
        .iter()
        .flatten()
        .fold(0.0_f64, |acc, v| acc.max(v.abs()));
    if !(m[0] > 1e-14 * scale * scale) {
        return Err(MomentError::ZeroArea("points"));
    }
    Ok(())
}

/// The area `m₀₀` of the polygon region (normalized units², no allocation).
pub fn polygon_area(points: &[Point2]) -> Result<f64, MomentError> {
    let mut m = [0.0; 1];
    moments_into(points, 0, &mut m)?;
    Ok(m[0])
}

fn check_polygon(points: &[Point2], name: &'static str) -> Result<(), MomentError> {
    if points.len() < 3 {
        return Err(MomentError::TooFewPoints {
            name,
            got: points.len(),
        });
    }
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(MomentError::NonFinite(name));
    }
    Ok(())
}

/// The plane of the object in the camera frame: `1/Z = A·x + B·y + C` (1/m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// `A` (1/m).
    pub a: f64,
    /// `B` (1/m).
    pub b: f64,
    /// `C` (1/m); `1/C` is the depth on the optical axis.
    pub c: f64,
}

impl Plane {
    /// A plane parallel to the image at depth `z` metres: `A = B = 0`, `C = 1/z`.
    pub fn parallel(z: f64) -> Result<Self, MomentError> {
        if !(z.is_finite() && z > 0.0) {
            return Err(MomentError::BadParameter {
                name: "depth",
                value: z,
            });
        }
        let c = 1.0 / z;
        if !c.is_finite() {
            // a depth so small that 1/Z overflows (5e-324)
            return Err(MomentError::BadParameter {
                name: "depth",
                value: z,
            });
        }
        Ok(Self { a: 0.0, b: 0.0, c })
    }

    fn check(&self) -> Result<(), MomentError> {
        if [self.a, self.b, self.c].iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(MomentError::NonFinite("plane"))
        }
    }
}

/// A value with its derivative along the six components of the camera screw.
#[derive(Debug, Clone, Copy)]
struct Dual {
    v: f64,
    d: [f64; 6],
}

impl Dual {
    fn constant(v: f64) -> Self {
        Self { v, d: [0.0; 6] }
    }
    fn scale(self, k: f64) -> Self {
        let mut d = self.d;
        for x in &mut d {
            *x *= k;
        }
        Self { v: self.v * k, d }
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        let k = 0.5 / r;
        let mut d = self.d;
        for x in &mut d {
            *x *= k;
        }
        Self { v: r, d }
    }
    /// `atan2(self, x)`.
    fn atan2(self, x: Self) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        let mut d = [0.0; 6];
        for (k, dk) in d.iter_mut().enumerate() {
            *dk = (x.v * self.d[k] - self.v * x.d[k]) / r2;
        }
        Self {
            v: self.v.atan2(x.v),
            d,
        }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x += y;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x -= y;
        }
        Dual { v: self.v - o.v, d }
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        self.scale(-1.0)
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        let mut d = [0.0; 6];
        for (k, dk) in d.iter_mut().enumerate() {
            *dk = self.d[k] * o.v + self.v * o.d[k];
        }
        Dual { v: self.v * o.v, d }
    }
}

impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        let inv = 1.0 / o.v;
        let mut d = [0.0; 6];
        for (k, dk) in d.iter_mut().enumerate() {
            *dk = (self.d[k] - self.v * inv * o.d[k]) * inv;
        }
        Dual { v: self.v * inv, d }
    }
}

/// Moment ratios available for the two out-of-plane features.
///
/// With the complex centred moments `C_pq = ∬ (x̃ + iỹ)^p (x̃ − iỹ)^q` (`x̃ = x − x_g`),
/// `C₁₁ = μ₂₀ + μ₀₂`, the area `a` and the normalized `Ĉ_pq = C_pq/(a·(C₁₁/a)^{(p+q)/2})`:
///
/// | index | name | formula | invariant to |
/// |---|---|---|---|
/// | 0 | `r1` | `I₁/I₂ = (μ₁₁² − μ₂₀μ₀₂)/((μ₂₀ − μ₀₂)² + 4μ₁₁²)` (Tahri & Chaumette) | translation, rotation, scale |
/// | 1 | `r2` | `I₃/I₄ = |C₃₀|²/|C₂₁|²` (Tahri & Chaumette) | translation, rotation, scale |
/// | 2 | `c30` | `|Ĉ₃₀|² = a·|C₃₀|²/C₁₁³` | translation, rotation, scale |
/// | 3 | `c21` | `|Ĉ₂₁|² = a·|C₂₁|²/C₁₁³` | translation, rotation, scale |
/// | 4 | `c40` | `|Ĉ₄₀|² = a²·|C₄₀|²/C₁₁⁴` | translation, rotation, scale |
/// | 5 | `c31` | `|Ĉ₃₁|² = a²·|C₃₁|²/C₁₁⁴` | translation, rotation, scale |
/// | 6 | `c22` | `Ĉ₂₂ = a·C₂₂/C₁₁²` | translation, rotation, scale |
/// | 7 | `sx` | `Re(w)`, `w = i·Ĉ₃₀·conj(Ĉ₂₀)/Ĉ₂₀` (ViSP's normalized `sx`) | translation, scale; turns with −θ |
/// | 8 | `sy` | `Im(w)` (ViSP's normalized `sy`) | translation, scale; turns with −θ |
/// | 9 | `ux` | `Re(Ĉ₂₁)` | translation, scale; turns with θ |
/// | 10 | `uy` | `Im(Ĉ₂₁)` | translation, scale; turns with θ |
///
/// At a goal parallel to the object, a symmetric region makes every squared
/// (rotation-invariant) ratio blind to the tilt: for a centrally symmetric region
/// (rectangle, ellipse) their derivatives along `ωx`, `ωy` vanish, and for an
/// n-fold symmetric one (n ≥ 3: a 5-petal flower, a star) the rotation-invariant
/// ones are blind by symmetry. Features linear in an odd moment then observe the
/// tilt: `sx, sy` (C₂ symmetry; they need `C₂₀ ≠ 0`) and `ux, uy` (n ≥ 3). These
/// turn with the image, so they rely on `α`. See [`default_features`].
pub const INVARIANT_NAMES: [&str; 11] = [
    "r1", "r2", "c30", "c21", "c40", "c31", "c22", "sx", "sy", "ux", "uy",
];

/// Highest orientation frequency `f` of `α = arg(C_f0)/f`.
pub const MAX_ALPHA_FREQUENCY: usize = 6;

/// Moment features `s = (x_n, y_n, a_n, c_i, c_j, α)` and their interaction matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentFeatures {
    /// `(x_n, y_n, a_n, c_i, c_j, α)`: metres, metres, metres, 1, 1, radians.
    pub values: [f64; 6],
    /// `L_s` (6 × 6): row `i` is `∂s_i/∂v`, columns `(vx, vy, vz, ωx, ωy, ωz)`.
    pub interaction: Matrix6<f64>,
    /// Area `a = m₀₀` (normalized units²).
    pub area: f64,
    /// Centre of gravity `(x_g, y_g)` (normalized).
    pub centroid: [f64; 2],
    /// Indices into [`INVARIANT_NAMES`] of the two invariants in `values[3..5]`.
    pub invariants: [usize; 2],
    /// `f` of `α = arg(C_f0)/f` (2: Tahri & Chaumette's principal-axis angle).
    pub alpha_frequency: usize,
    /// The centred complex moment `C₂₁ = (μ₃₀ + μ₁₂) + i(μ₂₁ + μ₀₃)` as `[re, im]`, or
    /// `None` when it is negligible (`|Ĉ₂₁|² ≤ 1e-6`: a symmetric region). It turns
    /// with the image (frequency 1), so it tells `α` from its symmetric twins.
    pub c21: Option<[f64; 2]>,
}

/// All candidate features (values and derivatives).
struct Candidates {
    xn: Dual,
    yn: Dual,
    an: Dual,
    /// `α = arg(C_f0)/f` and `|Ĉ_f0|²`.
    alpha: Option<(Dual, f64)>,
    inv: [Option<Dual>; 11],
    /// `|Ĉ₂₁|²`.
    c21_strength: f64,
    area: f64,
    centroid: [f64; 2],
    c21: [f64; 2],
}

/// Normalized size (`|Ĉ|²`) below which a moment counts as vanishing.
const VANISHING: f64 = 1e-9;

/// Normalized size (`|Ĉ|²`) above which a moment is used to pick default features
/// and to resolve `α`'s symmetric twins (a sampled symmetric shape has `|Ĉ|²` of
/// its forbidden frequencies far below this).
const SIGNIFICANT: f64 = 1e-6;

/// Centred moments are computed up to this order (duals), so the polygon moments
/// to `MU_ORDER + 1`.
const KMAX: usize = MAX_ALPHA_FREQUENCY + 1;

/// `C_pq = Σ_a Σ_b C(p,a)·C(q,b)·i^a·(−i)^b·μ_{p+q−a−b, a+b}` as `(re, im)`.
fn complex_moment(mu: &[[Dual; KMAX]; KMAX], p: usize, q: usize) -> (Dual, Dual) {
    let mut re = Dual::constant(0.0);
    let mut im = Dual::constant(0.0);
    for a in 0..=p {
        for b in 0..=q {
            let c = binomial(p, a) * binomial(q, b);
            // i^a·(−i)^b = i^(a+3b) (mod 4)
            let term = mu[p + q - a - b][a + b].scale(c);
            match (a + 3 * b) % 4 {
                0 => re = re + term,
                1 => im = im + term,
                2 => re = re - term,
                _ => im = im - term,
            }
        }
    }
    (re, im)
}

fn candidates(
    points: &[Point2],
    plane: &Plane,
    desired_area: f64,
    desired_depth: f64,
    alpha_frequency: usize,
) -> Result<Candidates, MomentError> {
    for (name, value) in [
        ("desired_area", desired_area),
        ("desired_depth", desired_depth),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(MomentError::BadParameter { name, value });
        }
    }
    if !(2..=MAX_ALPHA_FREQUENCY).contains(&alpha_frequency) {
        return Err(MomentError::AlphaFrequency(alpha_frequency));
    }
    plane.check()?;
    check_polygon(points, "points")?;
    for (index, p) in points.iter().enumerate() {
        let value = plane.a * p[0] + plane.b * p[1] + plane.c;
        if !(value > 0.0) {
            return Err(MomentError::BehindCamera { index, value });
        }
    }
    // Centred moments to order `mu_order` (≥ 4 for the invariants, ≥ f for α); their
    // interaction matrices need the raw moments one order higher.
    let mu_order = alpha_frequency.max(4);
    let order = mu_order + 1;
    let w = order + 1;
    let k = mu_order + 1; // duals for i + j ≤ mu_order
    let mut m = [0.0; (MAX_ORDER + 1) * (MAX_ORDER + 1)];
    moments_into(points, order, &mut m[..w * w])?;
    let at = |i: isize, j: isize| -> f64 {
        if i < 0 || j < 0 || (i + j) as usize > order {
            0.0
        } else {
            m[i as usize * w + j as usize]
        }
    };
    // Duals m_ij for i + j ≤ mu_order, derivative = L_mij.
    let (a_, b_, c_) = (plane.a, plane.b, plane.c);
    let mut dm = [[Dual::constant(0.0); KMAX]; KMAX];
    for i in 0..k {
        for j in 0..(k - i) {
            let (ii, jj) = (i as isize, j as isize);
            let (fi, fj) = (i as f64, j as f64);
            let mij = at(ii, jj);
            let l = [
                -fi * (a_ * mij + b_ * at(ii - 1, jj + 1) + c_ * at(ii - 1, jj)) - a_ * mij,
                -fj * (a_ * at(ii + 1, jj - 1) + b_ * mij + c_ * at(ii, jj - 1)) - b_ * mij,
                (fi + fj + 3.0) * (a_ * at(ii + 1, jj) + b_ * at(ii, jj + 1) + c_ * mij) - c_ * mij,
                (fi + fj + 3.0) * at(ii, jj + 1) + fj * at(ii, jj - 1),
                -(fi + fj + 3.0) * at(ii + 1, jj) - fi * at(ii - 1, jj),
                fi * at(ii - 1, jj + 1) - fj * at(ii + 1, jj - 1),
            ];
            dm[i][j] = Dual { v: mij, d: l };
        }
    }
    let a = dm[0][0];
    let xg = dm[1][0] / a;
    let yg = dm[0][1] / a;
    // Centred moments μ_pq = Σ_k Σ_l C(p,k)·C(q,l)·(−x_g)^{p−k}·(−y_g)^{q−l}·m_kl.
    let mut mu = [[Dual::constant(0.0); KMAX]; KMAX];
    let mut powx = [Dual::constant(1.0); KMAX];
    let mut powy = [Dual::constant(1.0); KMAX];
    for e in 1..k {
        powx[e] = powx[e - 1] * (-xg);
        powy[e] = powy[e - 1] * (-yg);
    }
    for p in 0..k {
        for q in 0..(k - p) {
            let mut acc = Dual::constant(0.0);
            for kk in 0..=p {
                for l in 0..=q {
                    let c = binomial(p, kk) * binomial(q, l);
                    acc = acc + (powx[p - kk] * powy[q - l] * dm[kk][l]).scale(c);
                }
            }
            mu[p][q] = acc;
        }
    }
    let (mu20, mu02, mu11) = (mu[2][0], mu[0][2], mu[1][1]);
    let c11 = mu20 + mu02;
    if c11.v.is_finite() && c11.v <= 0.0 {
        // the polar moment of a simple region is positive: lobes of opposite
        // orientation (a self-intersecting contour) cancel it
        return Err(MomentError::Degenerate {
            name: "points",
            reason: "the region's polar second moment mu20 + mu02 is not positive: the contour \
                     intersects itself (lobes of opposite orientation cancel); give a simple \
                     closed contour",
        });
    }
    if !(c11.v.is_normal() && c11.v > 0.0 && (c11.v * c11.v * c11.v).is_normal()) {
        return Err(MomentError::Range("points"));
    }
    // Ĉ_pq = C_pq / (a·(C11/a)^{(p+q)/2})
    let spread = c11 / a;
    let mut spread_pow = [Dual::constant(1.0); 2 * KMAX];
    let root = spread.sqrt();
    for e in 1..2 * KMAX {
        spread_pow[e] = spread_pow[e - 1] * root;
    }
    let hat = |p: usize, q: usize| {
        let (re, im) = complex_moment(&mu, p, q);
        let n = a * spread_pow[p + q];
        (re / n, im / n)
    };
    let sq = |(re, im): (Dual, Dual)| re * re + im * im;
    let c20 = hat(2, 0);
    let c30 = hat(3, 0);
    let c21 = hat(2, 1);
    let n20 = sq(c20);
    let n30 = sq(c30);
    let n21 = sq(c21);
    let keep = |d: Dual| if d.v.abs() > VANISHING { Some(d) } else { None };
    let c20_ok = n20.v > VANISHING;
    let (r1, sx, sy) = if c20_ok {
        let i1 = mu11 * mu11 - mu20 * mu02;
        let d2 = mu20 - mu02;
        let i2 = d2 * d2 + (mu11 * mu11).scale(4.0);
        // w = i·Ĉ30·conj(Ĉ20)/Ĉ20 = i·Ĉ30·conj(Ĉ20)²/|Ĉ20|²; i·Ĉ30 = (−im, re).
        let (q_r, q_i) = (c20.0 * c20.0 - c20.1 * c20.1, -((c20.0 * c20.1).scale(2.0)));
        let (ir, ii) = (-c30.1, c30.0);
        (
            Some(i1 / i2),
            Some((ir * q_r - ii * q_i) / n20),
            Some((ir * q_i + ii * q_r) / n20),
        )
    } else {
        (None, None, None)
    };
    let inv = [
        r1,
        if n30.v > VANISHING && n21.v > VANISHING {
            Some(n30 / n21)
        } else {
            None
        },
        keep(n30),
        keep(n21),
        keep(sq(hat(4, 0))),
        keep(sq(hat(3, 1))),
        keep(hat(2, 2).0),
        sx,
        sy,
        Some(c21.0),
        Some(c21.1),
    ];
    let cf = hat(alpha_frequency, 0);
    let nf = sq(cf).v;
    let alpha =
        (nf > VANISHING).then(|| (cf.1.atan2(cf.0).scale(1.0 / alpha_frequency as f64), nf));
    let an = (Dual::constant(desired_area) / a)
        .sqrt()
        .scale(desired_depth);
    Ok(Candidates {
        xn: an * xg,
        yn: an * yg,
        an,
        alpha,
        inv,
        c21_strength: n21.v,
        area: a.v,
        centroid: [xg.v, yg.v],
        c21: [c21.0.v, c21.1.v],
    })
}

/// The default features for a goal region: `(invariants, α frequency)`.
///
/// * `α` from `C₂₀` (Tahri & Chaumette's principal axis, `f = 2`) when it is
///   significant (`|Ĉ₂₀|² > 1e-6`), otherwise from the lowest frequency
///   `f ∈ 3..=6` with `|Ĉ_f0|² > 1e-6` (an n-fold symmetric region: `α` is then
///   defined modulo `2π/f`, its twins are the same image);
/// * invariants: `c30, c21` (`|Ĉ₃₀|²`, `|Ĉ₂₁|²`) for a region that is not
///   symmetric (`|Ĉ₂₁|² > 1e-6`), `sx, sy` for a centrally symmetric one, `ux, uy`
///   when `f ≥ 3`. Tahri & Chaumette's `r1, r2` are available by name; `r2`, a
///   ratio of two third-order invariants, amplified 0.5 px of image noise into
///   pose errors of decimetres on the Fig. 5 blob (docs/baselines.md).
///
/// Fails for a region with no significant orientation moment (a circle).
pub fn default_features(points: &[Point2]) -> Result<([usize; 2], usize), MomentError> {
    let plane = Plane {
        a: 0.0,
        b: 0.0,
        c: 1.0,
    };
    let area = polygon_area(points)?;
    for f in [2, 3, 4, 5, 6] {
        let c = candidates(points, &plane, area, 1.0, f)?;
        if let Some((_, strength)) = c.alpha {
            if strength > SIGNIFICANT {
                let pair = if f >= 3 {
                    [9, 10]
                } else if c.c21_strength > SIGNIFICANT {
                    [2, 3]
                } else {
                    [7, 8]
                };
                return Ok((pair, f));
            }
        }
    }
    Err(MomentError::Degenerate {
        name: "points",
        reason: "the region has no orientation: its complex moments C20 ... C60 vanish \
                 (a circle or a regular polygon with more than 6 sides); alpha is undefined",
    })
}

/// The moment features of the region bounded by `points` and their interaction
/// matrix for the object plane `plane` (current frame).
///
/// `desired_area` is `a*` (normalized units², the area in the goal image) and
/// `desired_depth` is `Z*` (metres, the depth of the object plane at the goal);
/// together they define `a_n = Z*·√(a*/a)`, which equals the depth for a plane
/// parallel to the image. `invariants` picks the two out-of-plane features
/// (indices into [`INVARIANT_NAMES`]) and `alpha_frequency` the `f` of
/// `α = arg(C_f0)/f` (see [`default_features`]).
pub fn moment_features(
    points: &[Point2],
    plane: &Plane,
    desired_area: f64,
    desired_depth: f64,
    invariants: [usize; 2],
    alpha_frequency: usize,
) -> Result<MomentFeatures, MomentError> {
    for k in invariants {
        if k >= INVARIANT_NAMES.len() {
            return Err(MomentError::Invariant(k));
        }
    }
    let c = candidates(points, plane, desired_area, desired_depth, alpha_frequency)?;
    let pick = |k: usize| {
        c.inv[k].ok_or(MomentError::Degenerate {
            name: "points",
            reason: "a selected moment invariant vanishes for this region (the third-order \
                     ones for centrally symmetric shapes; r1, sx, sy need C20 ≠ 0)",
        })
    };
    let (alpha, _) = c.alpha.ok_or(MomentError::Degenerate {
        name: "points",
        reason: "the orientation moment C_f0 of alpha vanishes for this region (|C20| = 0 \
                 for a circle, a square or an n-fold symmetric shape, n ≥ 3: use the \
                 default features)",
    })?;
    let feats = [
        c.xn,
        c.yn,
        c.an,
        pick(invariants[0])?,
        pick(invariants[1])?,
        alpha,
    ];
    let mut values = [0.0; 6];
    let mut interaction = Matrix6::zeros();
    for (r, f) in feats.iter().enumerate() {
        values[r] = f.v;
        for col in 0..6 {
            interaction[(r, col)] = f.d[col];
        }
    }
    if values.iter().any(|v| !v.is_finite()) || interaction.iter().any(|v| !v.is_finite()) {
        return Err(MomentError::NonFinite("moment features"));
    }
    Ok(MomentFeatures {
        values,
        interaction,
        area: c.area,
        centroid: c.centroid,
        invariants,
        alpha_frequency,
        c21: (c.c21_strength > SIGNIFICANT).then_some(c.c21),
    })
}

/// The in-plane rotation error `α − α*` in `(−π, π]`.
///
/// `α = arg(C_f0)/f` is defined modulo `2π/f`: `Δ` is the difference wrapped to
/// `(−π/f, π/f]`. When both regions have a significant `C₂₁` (frequency 1, so it
/// turns by the full image rotation θ), the branch `Δ + k·2π/f` nearest to
/// `arg(C₂₁/C₂₁*)` is taken; otherwise (a symmetric region, whose twins are the
/// same image) `Δ`. ViSP resolves the same ambiguity of its α with the reference's
/// third-order moments.
pub fn alpha_error(current: &MomentFeatures, desired: &MomentFeatures) -> f64 {
    let f = desired.alpha_frequency.max(1) as f64;
    let period = std::f64::consts::TAU / f;
    let delta = wrap_period(current.values[5] - desired.values[5], period);
    let (Some(c), Some(d)) = (current.c21, desired.c21) else {
        return delta;
    };
    // arg(c / d) = arg(c · conj(d))
    let theta = (c[1] * d[0] - c[0] * d[1]).atan2(c[0] * d[0] + c[1] * d[1]);
    let mut best = delta;
    let mut best_dist = wrap_angle(delta - theta).abs();
    for k in 1..desired.alpha_frequency {
        let cand = wrap_angle(delta + k as f64 * period);
        let dist = wrap_angle(cand - theta).abs();
        if dist < best_dist {
            best = cand;
            best_dist = dist;
        }
    }
    best
}

/// `d` wrapped to `(−period/2, period/2]`.
fn wrap_period(d: f64, period: f64) -> f64 {
    let half = 0.5 * period;
    let mut x = (d + half).rem_euclid(period) - half;
    if x <= -half {
        x += period;
    }
    x
}

/// An angle wrapped to `(−π, π]`.
fn wrap_angle(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut x = (a + pi).rem_euclid(2.0 * pi) - pi;
    if x <= -pi {
        x += 2.0 * pi;
    }
    x
}

impl MomentError {
    /// The argument the error is about (`desired`, `plane`, `order`, `invariants`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::TooFewPoints { name, .. }
            | Self::Degenerate { name, .. }
            | Self::BadParameter { name, .. } => Some(name),
            Self::NonFinite(name) | Self::Range(name) | Self::ZeroArea(name) => Some(name),
            Self::BehindCamera { .. } => Some("plane"),
            Self::Order { .. } => Some("order"),
            Self::AlphaFrequency(_) => Some("alpha_frequency"),
            Self::Invariant(_) => Some("invariants"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(h: f64, cx: f64, cy: f64) -> Vec<Point2> {
        vec![
            [cx - h, cy - h],
            [cx + h, cy - h],
            [cx + h, cy + h],
            [cx - h, cy + h],
        ]
    }

    #[test]
    fn moments_of_a_square_match_the_integrals() -> Result<(), MomentError> {
        // ∬ x^i y^j over [cx−h, cx+h] × [cy−h, cy+h], separable.
        let (h, cx, cy) = (0.3, 0.1, -0.2);
        let m = polygon_moments(&square(h, cx, cy), 4)?;
        let one = |i: i32, c: f64| ((c + h).powi(i + 1) - (c - h).powi(i + 1)) / (i + 1) as f64;
        for i in 0..=4 {
            for j in 0..=(4 - i) {
                let exact = one(i, cx) * one(j, cy);
                let got = m[i as usize * 5 + j as usize];
                assert!((got - exact).abs() < 1e-14, "m{i}{j}: {got} vs {exact}");
            }
        }
        // Reversed orientation, other start: same moments.
        let mut rev = square(h, cx, cy);
        rev.reverse();
        rev.rotate_left(1);
        let m2 = polygon_moments(&rev, 4)?;
        for (a, b) in m.iter().zip(&m2) {
            assert!((a - b).abs() < 1e-15);
        }
        Ok(())
    }

    #[test]
    fn wrap_period_is_modulo_the_period() {
        let pi = std::f64::consts::PI;
        for d in [-3.0, -1.0, 0.0, 0.5, 1.6, 3.0, 7.0] {
            let w = wrap_period(d, pi);
            assert!(w > -pi / 2.0 - 1e-12 && w <= pi / 2.0 + 1e-12);
            let k = ((d - w) / pi).round();
            assert!((d - w - k * pi).abs() < 1e-12);
        }
    }

    #[test]
    fn degenerate_shapes_are_named() {
        let plane = Plane {
            a: 0.0,
            b: 0.0,
            c: 1.0,
        };
        let r = moment_features(&square(0.1, 0.0, 0.0), &plane, 0.04, 1.0, [0, 1], 2);
        assert!(matches!(r, Err(MomentError::Degenerate { .. })));
        let line = vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
        assert!(matches!(
            polygon_moments(&line, 2),
            Err(MomentError::ZeroArea(_))
        ));
    }
}
