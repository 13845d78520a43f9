//! Closed planar contours: validation, orientation, area, centroid and
//! uniform arc-length resampling.
//!
//! A contour is a closed sequence of `N ≥ 8` points `p_n = [x_n, y_n]`; the
//! segment `p_{N-1} → p_0` closes it. The canonical orientation is the one
//! with a positive shoelace area `A = ½ Σ (x_n y_{n+1} − x_{n+1} y_n)` in the
//! coordinates given (with image coordinates, y down, that is clockwise on
//! the screen).

use thiserror::Error;

use crate::Point2;

/// The fewest points a contour may have.
pub const MIN_POINTS: usize = 8;

/// Fewest points of a point-feature law ([`crate::laws::Ibvs`]): three points give
/// the six rows a 6-DOF interaction matrix needs (the classic target has four);
/// contour methods keep [`MIN_POINTS`].
pub const MIN_FEATURE_POINTS: usize = 3;

/// Largest resampling count [`resample`] accepts (2²⁴ points, 256 MiB of output):
/// a larger `n` is an input error, not an allocation that aborts the process.
pub const MAX_POINTS: usize = 1 << 24;

/// Relative area below which a contour counts as degenerate: `|A| ≤ 1e-10·extent²`.
pub const DEGENERATE_AREA: f64 = 1e-10;

/// Errors of contour validation and processing.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ContourError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// Fewer points than the minimum ([`MIN_POINTS`] for a contour).
    #[error("{name}: a contour needs at least {min} points, got {got}")]
    TooFewPoints {
        /// Argument name.
        name: &'static str,
        /// The minimum.
        min: usize,
        /// The number given.
        got: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{name}: point {index} is not finite ({x}, {y}); coordinates must be finite numbers")]
    NonFinite {
        /// Argument name.
        name: &'static str,
        /// Index of the point.
        index: usize,
        /// Its x.
        x: f64,
        /// Its y.
        y: f64,
    },
    /// The contour encloses (almost) no area: all points coincide or lie on a line.
    #[error(
        "{name}: the contour is degenerate (area {area:e} for an extent of {extent:e}); \
         the points must enclose a non-zero area"
    )]
    Degenerate {
        /// Argument name.
        name: &'static str,
        /// Its shoelace area.
        area: f64,
        /// Its bounding-box diagonal.
        extent: f64,
    },
    /// The contour's area overflows (its extent is near `sqrt(f64::MAX)` or more).
    #[error("{name}: the contour is too large (extent {extent:e}); its area overflows")]
    TooLarge {
        /// Argument name.
        name: &'static str,
        /// Its bounding-box diagonal.
        extent: f64,
    },
    /// Two arrays that must have the same length do not.
    #[error("{name} has {got} entries but {other} has {expected}; they must have the same length")]
    LengthMismatch {
        /// The argument with the wrong length.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The argument it is compared with.
        other: &'static str,
        /// The expected length.
        expected: usize,
    },
    /// A resampling count below [`MIN_POINTS`].
    #[error("n must be at least {min} points, got {got}")]
    BadCount {
        /// The minimum.
        min: usize,
        /// The number given.
        got: usize,
    },
    /// A resampling count above [`MAX_POINTS`].
    #[error("n must be at most {max} points, got {got}")]
    CountTooLarge {
        /// The maximum.
        max: usize,
        /// The number given.
        got: usize,
    },
    /// A value that must be finite is not.
    #[error("{name} must be a finite number, got {value}")]
    NonFiniteValue {
        /// Argument name.
        name: &'static str,
        /// The value.
        value: f64,
    },
}

/// Checks that every coordinate is finite and there are at least [`MIN_POINTS`] points.
pub fn check_points(points: &[Point2], name: &'static str) -> Result<(), ContourError> {
    check_points_min(points, name, MIN_POINTS)
}

/// Checks that every coordinate is finite and there are at least `min` points.
pub fn check_points_min(
    points: &[Point2],
    name: &'static str,
    min: usize,
) -> Result<(), ContourError> {
    if points.len() < min {
        return Err(ContourError::TooFewPoints {
            name,
            min,
            got: points.len(),
        });
    }
    if let Some(index) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        let p = points[index];
        return Err(ContourError::NonFinite {
            name,
            index,
            x: p[0],
            y: p[1],
        });
    }
    Ok(())
}

/// Full validation: [`check_points`] plus a non-degenerate area
/// (`|A| > 1e-10 · d²`, `d` the bounding-box diagonal). Returns the signed area.
pub fn validate(points: &[Point2], name: &'static str) -> Result<f64, ContourError> {
    if points.len() < MIN_POINTS {
        return Err(ContourError::TooFewPoints {
            name,
            min: MIN_POINTS,
            got: points.len(),
        });
    }
    // One pass for finiteness, the sum (mean), the bounding box and the area about
    // the first point, then one for the area about the mean (the arithmetic of
    // `signed_area`, in its order). This runs once per control step.
    let o = points[0];
    let (mut x0, mut y0, mut x1, mut y1) = (o[0], o[1], o[0], o[1]);
    let (mut sx, mut sy) = (0.0, 0.0);
    let mut finite = true;
    let mut twice0 = 0.0;
    let mut prev = [0.0, 0.0]; // points[i−1] − o
    for p in points {
        let (x, y) = (p[0], p[1]);
        finite &= x.is_finite() & y.is_finite();
        // plain comparisons (finiteness is checked): no NaN-aware min/max needed
        x0 = if x < x0 { x } else { x0 };
        x1 = if x > x1 { x } else { x1 };
        y0 = if y < y0 { y } else { y0 };
        y1 = if y > y1 { y } else { y1 };
        sx += x;
        sy += y;
        let d = [x - o[0], y - o[1]];
        twice0 += prev[0] * d[1] - d[0] * prev[1];
        prev = d;
    }
    if !finite {
        // names the first non-finite point
        check_points(points, name)?;
    }
    // the closing segment p_{N−1} → p_0 (p_0 − o = 0) adds nothing
    let area0 = 0.5 * twice0;
    let nf = points.len() as f64;
    let area = signed_area_about(points, [sx / nf, sy / nf]);
    let extent = (x1 - x0).hypot(y1 - y0);
    // The area about the mean carries the rounding of the mean (about |m|·ε per
    // coordinate): far from the origin (|p| ≫ extent) that alone can pass for an
    // area, e.g. 101 points on the line y = 1e155 (found by fuzzing). About the
    // first point, equal coordinates give exact zero differences; a contour must
    // pass the test both ways, with the same orientation.
    if !(area.is_finite() && area0.is_finite()) {
        // found by fuzzing: a triangle of legs 1e155 passed with area = inf
        return Err(ContourError::TooLarge { name, extent });
    }
    let min_area = DEGENERATE_AREA * extent * extent;
    if !(extent > 0.0
        && area.abs() > min_area
        && area0.abs() > min_area
        && area0.signum() == area.signum())
    {
        return Err(ContourError::Degenerate { name, area, extent });
    }
    Ok(area)
}

/// Checks that two contours have the same length.
pub fn check_same_length(
    a: &[Point2],
    a_name: &'static str,
    b: &[Point2],
    b_name: &'static str,
) -> Result<(), ContourError> {
    if a.len() != b.len() {
        return Err(ContourError::LengthMismatch {
            name: a_name,
            got: a.len(),
            other: b_name,
            expected: b.len(),
        });
    }
    Ok(())
}

fn bbox_diagonal(points: &[Point2]) -> f64 {
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in points {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    (x1 - x0).hypot(y1 - y0)
}

/// Mean of the points `(1/N) Σ p_n` (the DC term of the descriptors divided by N).
pub fn mean(points: &[Point2]) -> Point2 {
    let n = points.len().max(1) as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(sx, sy), p| (sx + p[0], sy + p[1]));
    [sx / n, sy / n]
}

/// Signed shoelace area `A = ½ Σ (x_n y_{n+1} − x_{n+1} y_n)` (units²), computed
/// about the mean for accuracy far from the origin.
pub fn signed_area(points: &[Point2]) -> f64 {
    if points.len() < 3 {
        return 0.0;
    }
    signed_area_about(points, mean(points))
}

/// The shoelace area computed about the point `o` (`A` for any `o` in exact arithmetic).
///
/// One pass over consecutive pairs, then the closing segment `p_{N−1} → p_0`
/// (no per-point `(i + 1) % N`: this runs once per control step).
fn signed_area_about(points: &[Point2], o: Point2) -> f64 {
    let term =
        |a: &Point2, b: &Point2| (a[0] - o[0]) * (b[1] - o[1]) - (b[0] - o[0]) * (a[1] - o[1]);
    let mut twice = 0.0;
    for w in points.windows(2) {
        twice += term(&w[0], &w[1]);
    }
    if let (Some(last), Some(first)) = (points.last(), points.first()) {
        twice += term(last, first);
    }
    0.5 * twice
}

/// Area centroid of the closed polygon:
/// `c = (1/6A) Σ (p_n + p_{n+1}) (x_n y_{n+1} − x_{n+1} y_n)`.
///
/// Computed about the mean and in coordinates scaled by a power of two of the
/// extent (exact): the cubic sums neither overflow (from about 1e110) nor fall
/// into subnormals (below about 1e-110), so the centroid is scale-equivariant
/// wherever the contour validates.
///
/// Validates the contour (finite, `N ≥ 8`, non-degenerate).
pub fn centroid(points: &[Point2]) -> Result<Point2, ContourError> {
    validate(points, "points")?;
    let m = mean(points);
    let reach = points.iter().fold(0.0f64, |r, p| {
        r.max((p[0] - m[0]).abs()).max((p[1] - m[1]).abs())
    });
    let s = pow2_near_inverse(reach);
    let q = |p: &Point2| [(p[0] - m[0]) * s, (p[1] - m[1]) * s];
    let n = points.len();
    let (mut cx, mut cy, mut twice) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let a = q(&points[i]);
        let b = q(&points[(i + 1) % n]);
        let cross = a[0] * b[1] - b[0] * a[1];
        twice += cross;
        cx += (a[0] + b[0]) * cross;
        cy += (a[1] + b[1]) * cross;
    }
    let six_area = 3.0 * twice;
    Ok([m[0] + cx / six_area / s, m[1] + cy / six_area / s])
}

/// A power of two `2^k` with `x·2^k` in `[1, 2)` for a positive normal `x`
/// (`k` clamped to ±1000, 1 for zero or non-finite `x`): multiplying by it is exact.
fn pow2_near_inverse(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let k = -(x.log2().floor() as i32);
    2f64.powi(k.clamp(-1000, 1000))
}

/// The contour in canonical (positive-area) orientation. A contour with a
/// negative area is reversed keeping its first point: `[p0, p_{N-1}, …, p1]`.
pub fn orient(points: &[Point2]) -> Result<Vec<Point2>, ContourError> {
    let area = validate(points, "points")?;
    let mut out = crate::memory::try_collect(points.len(), points.iter().copied(), "points")?;
    if area < 0.0 {
        reverse_keep_first(&mut out);
    }
    Ok(out)
}

/// Reverses the traversal in place while keeping the first point first.
pub fn reverse_keep_first(points: &mut [Point2]) {
    if points.len() > 1 {
        points[1..].reverse();
    }
}

/// `n` points uniformly spaced in arc length along the closed polyline,
/// the first at `points[0]`: point `j` lies at arc length `j·L/n` (`L` the perimeter).
///
/// Errors on fewer than 8 input points, non-finite values, `n < 8`,
/// `n >` [`MAX_POINTS`], or a zero perimeter.
pub fn resample(points: &[Point2], n: usize) -> Result<Vec<Point2>, ContourError> {
    check_points(points, "points")?;
    if n > MAX_POINTS {
        return Err(ContourError::CountTooLarge {
            max: MAX_POINTS,
            got: n,
        });
    }
    let mut out = crate::memory::try_vec(n, [0.0; 2], "n")?;
    resample_into(points, &mut out)?;
    Ok(out)
}

/// [`resample`] into a caller-provided buffer (its length is the count `n`).
pub fn resample_into(points: &[Point2], out: &mut [Point2]) -> Result<(), ContourError> {
    resample_segments_into(points, out, None)
}

/// [`resample_into`], also writing for every output point the index `i` of the
/// segment `points[i] → points[i + 1]` it lies on (`segments.len() == out.len()`).
pub(crate) fn resample_segments_into(
    points: &[Point2],
    out: &mut [Point2],
    mut segments: Option<&mut [usize]>,
) -> Result<(), ContourError> {
    check_points(points, "points")?;
    let n = out.len();
    if n < MIN_POINTS {
        return Err(ContourError::BadCount {
            min: MIN_POINTS,
            got: n,
        });
    }
    let m = points.len();
    let seg = |i: usize| -> f64 {
        let a = points[i];
        let b = points[(i + 1) % m];
        (b[0] - a[0]).hypot(b[1] - a[1])
    };
    let perimeter: f64 = (0..m).map(seg).sum();
    let extent = bbox_diagonal(points);
    if !(perimeter > 0.0 && extent > 0.0) {
        return Err(ContourError::Degenerate {
            name: "points",
            area: 0.0,
            extent,
        });
    }
    let step = perimeter / n as f64;
    let mut i = 0usize; // current segment
    let mut start = 0.0; // arc length at points[i]
    let mut len = seg(0);
    for (j, o) in out.iter_mut().enumerate() {
        let target = j as f64 * step;
        while i + 1 < m && start + len < target {
            start += len;
            i += 1;
            len = seg(i);
        }
        let a = points[i];
        let b = points[(i + 1) % m];
        let t = if len > 0.0 {
            ((target - start) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        *o = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        if let Some(s) = segments.as_deref_mut() {
            if let Some(slot) = s.get_mut(j) {
                *slot = i;
            }
        }
    }
    Ok(())
}

impl ContourError {
    /// The argument the error is about (`desired`, `current`, `n`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::TooFewPoints { name, .. }
            | Self::NonFinite { name, .. }
            | Self::Degenerate { name, .. }
            | Self::TooLarge { name, .. }
            | Self::LengthMismatch { name, .. }
            | Self::NonFiniteValue { name, .. } => Some(name),
            Self::BadCount { .. } | Self::CountTooLarge { .. } => Some("n"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn square(n_side: usize) -> Vec<Point2> {
        let mut p = Vec::new();
        for i in 0..n_side {
            p.push([i as f64 / n_side as f64, 0.0]);
        }
        for i in 0..n_side {
            p.push([1.0, i as f64 / n_side as f64]);
        }
        for i in 0..n_side {
            p.push([1.0 - i as f64 / n_side as f64, 1.0]);
        }
        for i in 0..n_side {
            p.push([0.0, 1.0 - i as f64 / n_side as f64]);
        }
        p
    }

    #[test]
    fn area_and_centroid_of_square() -> Result<(), ContourError> {
        let sq = square(3);
        assert!((signed_area(&sq) - 1.0).abs() < 1e-12);
        let c = centroid(&sq)?;
        assert!((c[0] - 0.5).abs() < 1e-12 && (c[1] - 0.5).abs() < 1e-12);
        let o = orient(&sq.iter().rev().copied().collect::<Vec<_>>())?;
        assert!(signed_area(&o) > 0.0);
        Ok(())
    }

    #[test]
    fn centroid_is_scale_equivariant() -> Result<(), ContourError> {
        let sq: Vec<Point2> = square(3)
            .iter()
            .map(|p| [p[0] + 0.25, p[1] - 0.5])
            .collect();
        let c1 = centroid(&sq)?;
        for scale in [1e-150, 1e-110, 1e-60, 1e60, 1e110, 1e150] {
            let big: Vec<Point2> = sq.iter().map(|p| [p[0] * scale, p[1] * scale]).collect();
            let c = centroid(&big)?;
            for k in 0..2 {
                // the square has extent 1: an absolute tolerance in scaled units
                assert!((c[k] / scale - c1[k]).abs() <= 1e-12, "{scale}");
            }
        }
        Ok(())
    }

    #[test]
    fn rejects_bad_contours() {
        assert!(matches!(
            validate(&square(1), "c"),
            Err(ContourError::TooFewPoints { .. })
        ));
        let mut sq = square(3);
        sq[4][1] = f64::NAN;
        assert!(matches!(
            validate(&sq, "c"),
            Err(ContourError::NonFinite { index: 4, .. })
        ));
        let line: Vec<Point2> = (0..10).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert!(matches!(
            validate(&line, "c"),
            Err(ContourError::Degenerate { .. })
        ));
        let same = vec![[1.0, 1.0]; 10];
        assert!(validate(&same, "c").is_err());
        assert!(resample(&same, 10).is_err());
        assert!(resample(&square(3), 3).is_err());
    }

    #[test]
    fn resample_square_corners() -> Result<(), ContourError> {
        let r = resample(&square(2), 8)?;
        let expect = [
            [0.0, 0.0],
            [0.5, 0.0],
            [1.0, 0.0],
            [1.0, 0.5],
            [1.0, 1.0],
            [0.5, 1.0],
            [0.0, 1.0],
            [0.0, 0.5],
        ];
        for (a, b) in r.iter().zip(expect.iter()) {
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
        Ok(())
    }

    proptest! {
        /// Resampling is idempotent on polylines that are already uniform in arc length:
        /// an equilateral polygon P (unit steps in sorted directions and their opposites,
        /// which always closes) resampled to k·m points keeps every vertex, and resampling
        /// that back to m points returns P.
        #[test]
        fn resampling_is_idempotent(
            mut angles in proptest::collection::vec(0.0f64..std::f64::consts::PI, 4..12),
            k in 1usize..6,
            scale in 0.01f64..100.0,
        ) {
            angles.sort_by(|a, b| a.total_cmp(b));
            angles.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
            prop_assume!(angles.len() >= 4);
            let mut dirs: Vec<f64> = angles.clone();
            dirs.extend(angles.iter().map(|a| a + std::f64::consts::PI));
            let mut poly = Vec::with_capacity(dirs.len());
            let mut p = [0.3, -0.2];
            for d in &dirs {
                poly.push(p);
                p = [p[0] + scale * d.cos(), p[1] + scale * d.sin()];
            }
            let m = poly.len();
            let fine = resample(&poly, k * m).map_err(|e| TestCaseError::fail(e.to_string()))?;
            for i in 0..m {
                let (a, b) = (poly[i], fine[k * i]);
                prop_assert!((a[0] - b[0]).hypot(a[1] - b[1]) <= 1e-9 * scale);
            }
            let back = resample(&fine, m).map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (a, b) in poly.iter().zip(&back) {
                prop_assert!((a[0] - b[0]).hypot(a[1] - b[1]) <= 1e-9 * scale);
            }
            let again = resample(&back, m).map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (a, b) in back.iter().zip(&again) {
                prop_assert!((a[0] - b[0]).hypot(a[1] - b[1]) <= 1e-12 * scale);
            }
        }
    }
}
