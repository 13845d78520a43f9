//! Images: a borrowed grey-level view, anti-aliased polygon rendering, and the
//! sub-pixel extraction of a target's outer contour.
//!
//! * [`ImageView`]: a `(height, width)` grey image borrowed without copying
//!   (`u8`, `u16` or `f32` samples, rows `stride` samples apart);
//! * [`filter`]: the separable Gaussian blur shared by rendering and extraction;
//! * [`render`]: exact area-coverage rendering of filled polygons;
//! * [`distortion`]: OpenCV's lens distortion model and distorted target polygons;
//! * [`regions`]: the connected regions of a thresholded image and the outer
//!   border of each (8-connected, the border pixels in order);
//! * [`levels`]: Otsu's split and the dark and bright levels of an image;
//! * [`extract`]: the sub-pixel outer contour (`docs/images.md`).
//!
//! Pixel convention (docs/conventions.md): the centre of the pixel in column `i`,
//! row `j` is at `(u, v) = (i, j)`; `u = fx·x + cx`, `v = fy·y + cy`.

use thiserror::Error;

pub mod distortion;
pub mod extract;
pub mod filter;
pub mod levels;
pub mod regions;
pub mod render;

/// Errors of the image functions. Every variant names the offending input.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ImageError {
    /// A buffer sized by the input could not be allocated (Python's `MemoryError`).
    #[error(transparent)]
    Memory(#[from] crate::memory::AllocError),
    /// The call was interrupted ([`crate::interrupt`]; Python's `KeyboardInterrupt`).
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    /// The image (or an option) is malformed: size, stride, non-finite samples.
    #[error("{name}: {reason}")]
    Invalid {
        /// The argument.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// No target contour: no contrast, no region large enough, a degenerate contour.
    #[error("{0}")]
    NoContour(String),
    /// Several regions of nearly the same area: the target is not identified.
    #[error("{0}")]
    Ambiguous(String),
    /// The target's outer border touches the image border: the contour is cut.
    #[error("{0}")]
    BorderContact(String),
    /// A polygon to render is malformed (too few vertices, non-finite, too far).
    #[error("{name}: {reason}")]
    Render {
        /// The argument.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl ImageError {
    pub(crate) fn invalid(name: &'static str, reason: impl Into<String>) -> Self {
        Self::Invalid {
            name,
            reason: reason.into(),
        }
    }
}

/// A grey-level sample type: `u8`, `u16` or `f32`.
pub trait Sample: Copy + Send + Sync + 'static {
    /// The sample as a float.
    fn to_f32(self) -> f32;
    /// The sample as an `f64` (the value of [`Self::to_f32`]; one conversion for the
    /// integer types).
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self.to_f32())
    }
    /// Whether every value of the type is finite (integers: always).
    const ALWAYS_FINITE: bool;
    /// Number of distinct values of an integer type (`u8`: 256, `u16`: 65536); 0 for floats.
    const LEVELS: usize;
    /// The value as a histogram index (integer types; 0 for floats).
    fn index(self) -> usize;
    /// Whether every sample of `values` equals the first (true for an empty slice;
    /// false with a NaN).
    #[inline]
    fn same_value(values: &[Self]) -> bool {
        let first = values.first().map_or(0.0, |v| v.to_f32());
        values
            .iter()
            .fold(true, |same, v| same & (v.to_f32() == first))
    }
}

impl Sample for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    const ALWAYS_FINITE: bool = true;
    const LEVELS: usize = 256;
    #[inline(always)]
    fn index(self) -> usize {
        usize::from(self)
    }
    #[inline]
    fn same_value(values: &[Self]) -> bool {
        let first = values.first().copied().unwrap_or(0);
        // 8 bytes at a time against the first byte repeated
        let f = u64::from(first) * 0x0101_0101_0101_0101;
        let mut words = values.chunks_exact(8);
        let diff = (&mut words).fold(0u64, |diff, w| {
            diff | <[u8; 8]>::try_from(w).map_or(u64::MAX, |a| u64::from_le_bytes(a) ^ f)
        });
        diff == 0 && words.remainder().iter().all(|&v| v == first)
    }
}

impl Sample for u16 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    const ALWAYS_FINITE: bool = true;
    const LEVELS: usize = 65536;
    #[inline(always)]
    fn index(self) -> usize {
        usize::from(self)
    }
}

impl Sample for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    const ALWAYS_FINITE: bool = false;
    const LEVELS: usize = 0;
    #[inline(always)]
    fn index(self) -> usize {
        0
    }
}

/// A borrowed `(height, width)` grey image: sample `(column x, row y)` is
/// `data[y·stride + x]`.
#[derive(Debug, Clone, Copy)]
pub struct ImageView<'a, T> {
    data: &'a [T],
    width: usize,
    height: usize,
    stride: usize,
}

impl<'a, T: Sample> ImageView<'a, T> {
    /// A view of `data` (rows `stride ≥ width` samples apart; the last row may end
    /// at `width`). Errors: a zero size, a stride below the width, too little data.
    pub fn new(
        data: &'a [T],
        width: usize,
        height: usize,
        stride: usize,
    ) -> Result<Self, ImageError> {
        if width == 0 || height == 0 {
            return Err(ImageError::invalid(
                "image",
                format!("expected a non-empty image, got {width}x{height}"),
            ));
        }
        if stride < width {
            return Err(ImageError::invalid(
                "image",
                format!("row stride {stride} is below the width {width}"),
            ));
        }
        let needed = (height - 1)
            .checked_mul(stride)
            .and_then(|v| v.checked_add(width))
            .ok_or_else(|| ImageError::invalid("image", "the image size overflows"))?;
        if data.len() < needed {
            return Err(ImageError::invalid(
                "image",
                format!(
                    "{} samples for a {width}x{height} image of stride {stride}",
                    data.len()
                ),
            ));
        }
        Ok(Self {
            data,
            width,
            height,
            stride,
        })
    }

    /// A view of a contiguous `(height, width)` buffer.
    pub fn contiguous(data: &'a [T], width: usize, height: usize) -> Result<Self, ImageError> {
        Self::new(data, width, height, width)
    }

    /// Width (columns).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height (rows).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row `y` (`width` samples). `y < height`.
    #[inline(always)]
    pub fn row(&self, y: usize) -> &'a [T] {
        let start = y * self.stride;
        &self.data[start..start + self.width]
    }

    /// Sample at column `x`, row `y` (both in range).
    #[inline(always)]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.stride + x].to_f32()
    }

    /// Whether every sample is finite (always for integer images).
    pub fn all_finite(&self) -> bool {
        T::ALWAYS_FINITE
            || (0..self.height).all(|y| self.row(y).iter().all(|v| v.to_f32().is_finite()))
    }
}

impl ImageError {
    /// The argument the error is about (`None` for a contour that was not found).
    pub fn parameter(&self) -> Option<&'static str> {
        match self {
            Self::Memory(e) => e.parameter(),
            Self::Interrupted(e) => e.parameter(),
            Self::Invalid { name, .. } | Self::Render { name, .. } => Some(name),
            Self::NoContour(_) | Self::Ambiguous(_) | Self::BorderContact(_) => None,
        }
    }
}
