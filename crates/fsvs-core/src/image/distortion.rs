//! OpenCV's lens distortion model, applied to normalized points and to the
//! polygons that a distorted camera images.
//!
//! Coefficients `(k1, k2, p1, p2[, k3[, k4, k5, k6]])` (4, 5 or 8 values, the order
//! of `cv::projectPoints`). For a normalized point `(x, y)`, `r² = x² + y²`:
//!
//! ```text
//! x' = x·R + 2·p1·x·y + p2·(r² + 2x²)
//! y' = y·R + p1·(r² + 2y²) + 2·p2·x·y,   R = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)
//! u = fx·x' + cx,   v = fy·y' + cy.
//! ```
//!
//! A straight edge of the target is a curve in a distorted image: [`distorted_pixels`]
//! cuts each edge of a normalized polygon into pieces of at most `max_step` pixels
//! before distorting the vertices, so that the rendered polygon follows the curve.

use super::ImageError;
use crate::camera::CameraIntrinsics;
use crate::Point2;

/// Most vertices [`distorted_pixels`] produces.
pub const MAX_VERTICES: usize = 1 << 22;

/// OpenCV's radial-tangential distortion (`k4..k6 = 0` and `k3 = 0` when not given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distortion {
    k: [f64; 6],
    p: [f64; 2],
}

impl Distortion {
    /// The model of `coefficients` (`(k1, k2, p1, p2[, k3[, k4, k5, k6]])`, finite).
    pub fn new(coefficients: &[f64]) -> Result<Self, ImageError> {
        if !matches!(coefficients.len(), 4 | 5 | 8) {
            return Err(ImageError::Render {
                name: "coefficients",
                reason: format!(
                    "expected 4, 5 or 8 distortion coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6]]), got {}",
                    coefficients.len()
                ),
            });
        }
        if let Some(i) = coefficients.iter().position(|c| !c.is_finite()) {
            return Err(ImageError::Render {
                name: "coefficients",
                reason: format!("coefficient {i} is not finite"),
            });
        }
        let c = |i: usize| coefficients.get(i).copied().unwrap_or(0.0);
        Ok(Self {
            k: [c(0), c(1), c(4), c(5), c(6), c(7)],
            p: [c(2), c(3)],
        })
    }

    /// The distorted normalized point of `(x, y)` (NaN where the rational model's
    /// denominator vanishes).
    #[inline]
    pub fn distort(&self, q: Point2) -> Point2 {
        let [x, y] = q;
        let [k1, k2, k3, k4, k5, k6] = self.k;
        let [p1, p2] = self.p;
        let r2 = x * x + y * y;
        let num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
        let radial = num / den;
        [
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        ]
    }
}

/// The pixels of the closed normalized polygon `points` seen through `distortion`:
/// each edge cut into `m` equal pieces, `m` the smallest count whose pieces are at
/// most `max_step` pixels long both before and after distortion (at least 1), the
/// vertices distorted and mapped by `intrinsics`.
///
/// Errors ([`ImageError::Render`]): non-finite points, `max_step` not in
/// `[0.01, 1e6]`, a distorted vertex that is not finite, more than
/// [`MAX_VERTICES`] vertices.
pub fn distorted_pixels(
    points: &[Point2],
    intrinsics: &CameraIntrinsics,
    distortion: &Distortion,
    max_step: f64,
) -> Result<Vec<Point2>, ImageError> {
    if !(max_step.is_finite() && (0.01..=1e6).contains(&max_step)) {
        return Err(ImageError::Render {
            name: "max_step",
            reason: format!("expected max_step in [0.01, 1e6] pixels, got {max_step}"),
        });
    }
    if points.len() < 3 {
        return Err(ImageError::Render {
            name: "points",
            reason: format!("expected at least 3 points, got {}", points.len()),
        });
    }
    if let Some(i) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(ImageError::Render {
            name: "points",
            reason: format!("point {i} is not finite"),
        });
    }
    let pixel = |q: Point2| -> Point2 {
        [
            intrinsics.fx * q[0] + intrinsics.cx,
            intrinsics.fy * q[1] + intrinsics.cy,
        ]
    };
    let image = |q: Point2| pixel(distortion.distort(q));
    let n = points.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        let (pa, pb) = (pixel(a), pixel(b));
        let (da, db) = (image(a), image(b));
        let plain = (pb[0] - pa[0]).hypot(pb[1] - pa[1]);
        let chord = (db[0] - da[0]).hypot(db[1] - da[1]);
        let length = plain.max(chord);
        if !length.is_finite() {
            return Err(ImageError::Render {
                name: "points",
                reason: format!("edge {i} has a non-finite distorted image"),
            });
        }
        let pieces = (length / max_step).ceil().max(1.0);
        if pieces > (MAX_VERTICES - out.len()) as f64 {
            return Err(ImageError::Render {
                name: "points",
                reason: format!("the distorted polygon needs more than {MAX_VERTICES} vertices"),
            });
        }
        let m = pieces as usize;
        for j in 0..m {
            let t = j as f64 / m as f64;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let p = image(q);
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(ImageError::Render {
                    name: "points",
                    reason: format!("edge {i} has a non-finite distorted image"),
                });
            }
            out.push(p);
        }
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;

    #[test]
    fn distortion_matches_the_formula_and_zero_coefficients_are_the_identity() {
        let d = Distortion::new(&[0.1, -0.05, 0.001, -0.002, 0.01]).unwrap();
        let (x, y) = (0.3, -0.2);
        let r2: f64 = x * x + y * y;
        let radial = 1.0 + 0.1 * r2 - 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2;
        let want = [
            x * radial + 2.0 * 0.001 * x * y - 0.002 * (r2 + 2.0 * x * x),
            y * radial + 0.001 * (r2 + 2.0 * y * y) + 2.0 * -0.002 * x * y,
        ];
        let got = d.distort([x, y]);
        assert!((got[0] - want[0]).abs() < 1e-15 && (got[1] - want[1]).abs() < 1e-15);
        let id = Distortion::new(&[0.0; 8]).unwrap();
        assert_eq!(id.distort([x, y]), [x, y]);
        assert!(Distortion::new(&[0.1, 0.2, 0.3]).is_err());
        assert!(Distortion::new(&[0.1, 0.2, 0.3, f64::NAN]).is_err());
    }

    #[test]
    fn edges_are_cut_into_pieces_of_at_most_max_step_pixels() {
        let cam = CameraIntrinsics::new(600.0, 600.0, 320.0, 240.0).unwrap();
        let d = Distortion::new(&[-0.3, 0.1, 0.0, 0.0]).unwrap();
        let square = [[-0.2, -0.15], [0.2, -0.15], [0.2, 0.15], [-0.2, 0.15]];
        let px = distorted_pixels(&square, &cam, &d, 1.0).unwrap();
        assert!(px.len() > 4 * 150);
        for i in 0..px.len() {
            let (a, b) = (px[i], px[(i + 1) % px.len()]);
            assert!((b[0] - a[0]).hypot(b[1] - a[1]) <= 1.0 + 1e-9);
        }
        // the corners are distorted exactly and come first on each edge
        let c = d.distort(square[0]);
        assert!((px[0][0] - (600.0 * c[0] + 320.0)).abs() < 1e-12);
        assert!(distorted_pixels(&square, &cam, &d, 0.0).is_err());
    }
}
