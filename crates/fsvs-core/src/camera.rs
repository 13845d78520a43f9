//! Pinhole camera intrinsics and the pixel ↔ normalized coordinate maps.
//!
//! `u = fx·x + cx`, `v = fy·y + cy`, with `(x, y) = (X/Z, Y/Z)` normalized
//! coordinates in the camera frame (x right, y down) and `(u, v)` pixels.

use thiserror::Error;

use crate::Point2;

/// Errors of [`CameraIntrinsics`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CameraError {
    /// A focal length is not a positive finite number.
    #[error("camera {name} must be a positive finite number of pixels, got {value:?}")]
    BadFocal {
        /// `fx` or `fy`.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A principal point coordinate is not finite.
    #[error("camera {name} must be a finite number of pixels, got {value}")]
    BadPrincipalPoint {
        /// `cx` or `cy`.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// An input coordinate is not finite.
    #[error("{name}: point {index} is not finite; coordinates must be finite numbers")]
    NonFinite {
        /// Argument name.
        name: &'static str,
        /// Index of the offending point.
        index: usize,
    },
    /// A finite input point maps to a non-finite output (the coordinates are too large).
    #[error("{name}: point {index} overflows the conversion; coordinates are too large")]
    Overflow {
        /// Argument name.
        name: &'static str,
        /// Index of the offending point.
        index: usize,
    },
}

/// Pinhole intrinsics (pixels): focal lengths `fx, fy` and principal point `cx, cy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraIntrinsics {
    /// Horizontal focal length, pixels.
    pub fx: f64,
    /// Vertical focal length, pixels.
    pub fy: f64,
    /// Principal point, horizontal, pixels.
    pub cx: f64,
    /// Principal point, vertical, pixels.
    pub cy: f64,
}

impl CameraIntrinsics {
    /// Validated intrinsics: `fx, fy > 0` and finite (and so is `1/fx`, `1/fy`:
    /// a subnormal focal length is rejected), `cx, cy` finite.
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self, CameraError> {
        for (name, value) in [("fx", fx), ("fy", fy)] {
            if !(value.is_finite() && value > 0.0 && (1.0 / value).is_finite()) {
                return Err(CameraError::BadFocal { name, value });
            }
        }
        for (name, value) in [("cx", cx), ("cy", cy)] {
            if !value.is_finite() {
                return Err(CameraError::BadPrincipalPoint { name, value });
            }
        }
        Ok(Self { fx, fy, cx, cy })
    }

    /// Pixels → normalized: `x = (u − cx)/fx`, `y = (v − cy)/fy`.
    pub fn pixels_to_normalized(&self, pixels: &[Point2]) -> Result<Vec<Point2>, CameraError> {
        check_finite(pixels, "pixels")?;
        let out: Vec<Point2> = pixels
            .iter()
            .map(|p| [(p[0] - self.cx) / self.fx, (p[1] - self.cy) / self.fy])
            .collect();
        check_overflow(out, "pixels")
    }

    /// Normalized → pixels: `u = fx·x + cx`, `v = fy·y + cy`.
    pub fn normalized_to_pixels(&self, points: &[Point2]) -> Result<Vec<Point2>, CameraError> {
        check_finite(points, "points")?;
        let out: Vec<Point2> = points
            .iter()
            .map(|p| [self.fx * p[0] + self.cx, self.fy * p[1] + self.cy])
            .collect();
        check_overflow(out, "points")
    }
}

fn check_overflow(out: Vec<Point2>, name: &'static str) -> Result<Vec<Point2>, CameraError> {
    match out
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(index) => Err(CameraError::Overflow { name, index }),
        None => Ok(out),
    }
}

fn check_finite(points: &[Point2], name: &'static str) -> Result<(), CameraError> {
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(index) => Err(CameraError::NonFinite { name, index }),
        None => Ok(()),
    }
}

impl CameraError {
    /// The argument or intrinsic the error is about (`fx`, `cy`, `points`, ...).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::BadFocal { name, .. }
            | Self::BadPrincipalPoint { name, .. }
            | Self::NonFinite { name, .. }
            | Self::Overflow { name, .. } => Some(name),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() -> Result<(), CameraError> {
        let cam = CameraIntrinsics::new(800.0, 790.0, 320.0, 240.0)?;
        let px = vec![[0.0, 0.0], [640.0, 480.0], [321.5, 17.25]];
        let back = cam.normalized_to_pixels(&cam.pixels_to_normalized(&px)?)?;
        for (a, b) in px.iter().zip(&back) {
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
        }
        Ok(())
    }

    #[test]
    fn rejects_bad_focal() {
        assert!(CameraIntrinsics::new(0.0, 1.0, 0.0, 0.0).is_err());
        assert!(CameraIntrinsics::new(1.0, f64::NAN, 0.0, 0.0).is_err());
        assert!(CameraIntrinsics::new(1.0, 1.0, f64::INFINITY, 0.0).is_err());
    }
}
