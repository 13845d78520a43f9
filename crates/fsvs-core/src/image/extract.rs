//! The sub-pixel outer contour of a planar target in a grey image (`docs/images.md`).
//!
//! 1. Optional Gaussian pre-smoothing (`smooth_sigma` pixels, [`super::filter`]).
//! 2. Levels ([`super::levels`]): Otsu's split, the class medians `dark` and
//!    `bright`, the mid-level `(dark + bright)/2`; less than `min_contrast` grey
//!    levels between them is [`ImageError::NoContour`]. Known levels skip this.
//! 3. Polarity: a dark target on a bright background or the reverse (`Auto`: the
//!    background is the class of most image-border pixels).
//! 4. The outer borders of the 8-connected target regions ([`super::regions`]); the
//!    largest (by its border area) is the target. None of at least `min_area`
//!    pixels: `NoContour`; a second one of at least `ambiguity` times its area:
//!    [`ImageError::Ambiguous`]; a border pixel on the image border:
//!    [`ImageError::BorderContact`].
//! 5. Refinement: each border pixel moves along the image gradient `g` (Scharr/32,
//!    bilinear) to the mid-level crossing nearest to it on the bilinear image
//!    (profile every 1/8 pixel over ±2.5 pixels; with [`Refinement::Crossing`], or
//!    without a `spacing`, then again over ±1 pixel from the first estimate). With
//!    [`Refinement::Integral`] the crossings are re-sampled every `spacing` pixels
//!    by arc length and one step then places each vertex at
//!    `t_e = (∫_{−w}^{w} a(t) dt − w)/κ` along `g`, `a = (I − bright)/(dark − bright)`,
//!    `w = 1.5` pixels (exact for a straight edge blurred by any symmetric kernel
//!    whose profile is flat at ±w; the integral of the bilinear image is computed
//!    exactly, cell by cell), `κ = a(−w) − a(w)` clamped to `[½, 1]` (a Newton step:
//!    the slope of the offset in the edge position, 1 for a sharp edge; for a
//!    blurred one it replaces the second step of before and lands nearer the fixed
//!    point), and a Gaussian of `contour_sigma` pixels along the contour (circular: a
//!    direct convolution up to 4 vertices of σ, else in the Fourier domain,
//!    `ContourExtractor::smooth_closed`) removes the vertex-to-vertex ripple.
//! 6. Orientation: positive shoelace area in pixel coordinates, first vertex kept.
//!
//! Bilinear samples read the image with replicated borders; the Scharr stencil
//! reflects at the border (OpenCV's `BORDER_REFLECT_101`).
//!
//! Cost (640×480, a target of about 150 px radius: 888 border pixels, 1970
//! vertices; about 3.8 M instructions): the levels and the region scan skip runs of
//! 64 or 16 equal samples at once; each integral step reads the 6×8 pixels around
//! its vertex once (`Patch`, kept while the next vertex needs the same ones) and
//! walks the pieces of the segment in order. On x86-64 with AVX2 (detected at run
//! time) the whole extraction is the same code compiled for AVX2: the same results
//! bit for bit (no fused multiply-adds), fewer instructions.

use num_complex::Complex64;
use rustfft::FftPlanner;

use super::filter::{blur_region, gaussian_kernel, MAX_SIGMA};
use super::levels::{LevelEstimator, Levels};
use super::regions::RegionFinder;
use super::{ImageError, ImageView, Sample};
use crate::contour;
use crate::Point2;

/// Which side of the mid-level the target is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Polarity {
    /// The background is the class of most image-border pixels.
    #[default]
    Auto,
    /// A dark target on a bright background.
    Dark,
    /// A bright target on a dark background.
    Bright,
}

/// The sub-pixel placement of the vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Refinement {
    /// Mid-level crossings, then the integral of the edge profile (the default).
    #[default]
    Integral,
    /// Mid-level crossings only (linear interpolation of the bilinear profile).
    Crossing,
    /// No refinement: the border pixel centres.
    None,
}

/// Options of [`extract_outline`]; `ExtractOptions { smooth_sigma: 1.0, ..Default::default() }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtractOptions {
    /// The threshold (grey levels) instead of the mid-level; `None`: the mid-level.
    pub level: Option<f64>,
    /// The known `(dark, bright)` levels (a rendered image), instead of Otsu's estimate.
    pub levels: Option<(f64, f64)>,
    /// Polarity of the target.
    pub polarity: Polarity,
    /// Gaussian pre-smoothing, pixels (0: none).
    pub smooth_sigma: f64,
    /// Smallest target region, pixels.
    pub min_area: f64,
    /// Smallest grey-level difference between the dark and the bright level.
    pub min_contrast: f64,
    /// A second region of at least this fraction of the largest one's area is ambiguous.
    pub ambiguity: f64,
    /// Vertex placement.
    pub refinement: Refinement,
    /// Vertex spacing along the contour for the integral steps, pixels (`None`: one
    /// vertex per border pixel, no contour smoothing).
    pub spacing: Option<f64>,
    /// Gaussian along the contour after the integral steps, pixels (0: none).
    pub contour_sigma: f64,
}

impl Default for ExtractOptions {
    fn default() -> Self {
        Self {
            level: None,
            levels: None,
            polarity: Polarity::Auto,
            smooth_sigma: 0.0,
            min_area: 20.0,
            min_contrast: 10.0,
            ambiguity: 0.9,
            refinement: Refinement::Integral,
            spacing: Some(0.5),
            contour_sigma: 0.5,
        }
    }
}

/// The outline found by [`extract_outline`] (pixels, positive shoelace area).
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// Sub-pixel vertices `[u, v]`.
    pub points: Vec<Point2>,
    /// The integer border pixels `[x, y]` of the thresholded target, same orientation.
    pub boundary: Vec<[i32; 2]>,
    /// The threshold used (grey levels).
    pub threshold: f64,
    /// The dark level.
    pub dark: f64,
    /// The bright level.
    pub bright: f64,
    /// Area of the thresholded target (border polygon + half perimeter + 1), pixels².
    pub area: f64,
    /// Whether the target is darker than the background.
    pub dark_target: bool,
    /// Fraction of the border pixels that found a mid-level crossing (0 without refinement).
    pub refined: f64,
}

/// Reusable state of the extraction: histograms, runs, the smoothing buffers, the
/// kernel and the FFT plans of the contour smoothing.
pub struct ContourExtractor {
    levels: LevelEstimator,
    regions: RegionFinder,
    smoothed: Vec<f32>,
    scratch: Vec<f32>,
    fft: FftPlanner<f64>,
    spectrum: Vec<Complex64>,
    kernel: Vec<f64>,
    ring: Vec<Point2>,
}

impl Default for ContourExtractor {
    fn default() -> Self {
        Self {
            levels: LevelEstimator::new(),
            regions: RegionFinder::new(),
            smoothed: Vec::new(),
            scratch: Vec::new(),
            fft: FftPlanner::new(),
            spectrum: Vec::new(),
            kernel: Vec::new(),
            ring: Vec::new(),
        }
    }
}

impl std::fmt::Debug for ContourExtractor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContourExtractor").finish_non_exhaustive()
    }
}

fn check_options(o: &ExtractOptions) -> Result<(), ImageError> {
    let nonneg = |v: f64, name: &'static str, max: f64| {
        if v.is_finite() && v >= 0.0 && v <= max {
            Ok(())
        } else {
            Err(ImageError::invalid(
                name,
                format!("expected a value in [0, {max}], got {v}"),
            ))
        }
    };
    nonneg(o.smooth_sigma, "smooth_sigma", MAX_SIGMA)?;
    nonneg(o.contour_sigma, "contour_sigma", MAX_SIGMA)?;
    nonneg(o.min_area, "min_area", f64::MAX)?;
    nonneg(o.min_contrast, "min_contrast", f64::MAX)?;
    nonneg(o.ambiguity, "ambiguity", f64::MAX)?;
    if let Some(s) = o.spacing {
        if !(s.is_finite() && (0.05..=10.0).contains(&s)) {
            return Err(ImageError::invalid(
                "spacing",
                format!("expected spacing in [0.05, 10] pixels, got {s}"),
            ));
        }
    }
    if let Some(l) = o.level {
        if !l.is_finite() {
            return Err(ImageError::invalid(
                "level",
                format!("expected a finite level, got {l}"),
            ));
        }
    }
    if let Some((a, b)) = o.levels {
        if !(a.is_finite() && b.is_finite()) {
            return Err(ImageError::invalid(
                "levels",
                format!("expected finite levels, got ({a}, {b})"),
            ));
        }
    }
    Ok(())
}

/// Bilinear and Scharr access to the working image (the input, or its smoothed copy).
#[derive(Clone, Copy)]
struct Field<'a, T> {
    view: ImageView<'a, T>,
    w: usize,
    h: usize,
}

impl<T: Sample> Field<'_, T> {
    #[inline(always)]
    fn at(&self, x: usize, y: usize) -> f32 {
        self.view.at(x, y)
    }

    /// Bilinear sample at `(x, y)`, replicated borders.
    #[inline]
    fn sample(&self, x: f64, y: f64) -> f64 {
        // Inside the image (the usual case) `floor` is the truncation and no clamping
        // is needed; the arithmetic is the same as on the border path.
        // (Conversions through `i64`: `f64 ↔ u64` takes several instructions on x86-64.)
        if x >= 0.0 && y >= 0.0 {
            let (xi, yi) = (x as i64, y as i64);
            let (x0, y0) = (xi as usize, yi as usize);
            if x0 + 1 < self.w && y0 + 1 < self.h {
                let (fx, fy) = (x - xi as f64, y - yi as f64);
                let (r0, r1) = (self.view.row(y0), self.view.row(y0 + 1));
                let (a, b) = (&r0[x0..x0 + 2], &r1[x0..x0 + 2]);
                let top = a[0].to_f64() * (1.0 - fx) + a[1].to_f64() * fx;
                let bottom = b[0].to_f64() * (1.0 - fx) + b[1].to_f64() * fx;
                return top * (1.0 - fy) + bottom * fy;
            }
        }
        self.sample_border(x, y)
    }

    /// [`Self::sample`] at `0 ≤ x < w − 1`, `0 ≤ y < h − 1` (no border handling).
    #[inline(always)]
    fn sample_inside(&self, x: f64, y: f64) -> f64 {
        // ⌊x⌋ by `floor_small` (at an integer x possibly x − 1 with fx = 1: the
        // same value); the four samples from one slice of the rows y0, y0 + 1
        let ((xf, xi), (yf, yi)) = (floor_small(x), floor_small(y));
        let (fx, fy) = (x - xf, y - yf);
        let stride = self.view.stride;
        let at = (yi as usize).wrapping_mul(stride).wrapping_add(xi as usize);
        let below = at.wrapping_add(stride);
        let (Some(&[a0, a1]), Some(&[b0, b1])) = (
            self.view.data.get(at..at.wrapping_add(2)),
            self.view.data.get(below..below.wrapping_add(2)),
        ) else {
            return self.sample(x, y);
        };
        let (a0, a1, b0, b1) = (a0.to_f64(), a1.to_f64(), b0.to_f64(), b1.to_f64());
        let top = a0 * (1.0 - fx) + a1 * fx;
        let bottom = b0 * (1.0 - fx) + b1 * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// [`Self::sample`] near (or beyond) the image border.
    #[cold]
    fn sample_border(&self, x: f64, y: f64) -> f64 {
        let (xf, yf) = (x.floor(), y.floor());
        let (fx, fy) = (x - xf, y - yf);
        let cx = |i: f64| i.clamp(0.0, (self.w - 1) as f64) as usize;
        let cy = |i: f64| i.clamp(0.0, (self.h - 1) as f64) as usize;
        let (x0, x1, y0, y1) = (cx(xf), cx(xf + 1.0), cy(yf), cy(yf + 1.0));
        let top = f64::from(self.at(x0, y0)) * (1.0 - fx) + f64::from(self.at(x1, y0)) * fx;
        let bottom = f64::from(self.at(x0, y1)) * (1.0 - fx) + f64::from(self.at(x1, y1)) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Scharr gradient / 32 at the integer pixel `(x, y)` (reflect-101 borders).
    #[inline]
    fn scharr(&self, x: usize, y: usize) -> [f64; 2] {
        if x >= 1 && y >= 1 && x + 1 < self.w && y + 1 < self.h {
            let (a, b, c) = (
                &self.view.row(y - 1)[x - 1..x + 2],
                &self.view.row(y)[x - 1..x + 2],
                &self.view.row(y + 1)[x - 1..x + 2],
            );
            let p = |r: &[T], i: usize| f64::from(r[i].to_f32());
            let gx =
                3.0 * (p(a, 2) - p(a, 0)) + 10.0 * (p(b, 2) - p(b, 0)) + 3.0 * (p(c, 2) - p(c, 0));
            let gy =
                3.0 * (p(c, 0) - p(a, 0)) + 10.0 * (p(c, 1) - p(a, 1)) + 3.0 * (p(c, 2) - p(a, 2));
            return [gx / 32.0, gy / 32.0];
        }
        self.scharr_border(x, y)
    }

    /// [`Self::scharr`] on the image border (reflect-101).
    #[cold]
    fn scharr_border(&self, x: usize, y: usize) -> [f64; 2] {
        let r = |i: isize, n: usize| -> usize {
            if n == 1 {
                0
            } else if i < 0 {
                (-i) as usize
            } else if i as usize >= n {
                2 * (n - 1) - i as usize
            } else {
                i as usize
            }
        };
        let (xi, yi) = (x as isize, y as isize);
        let (xm, xp) = (r(xi - 1, self.w), r(xi + 1, self.w));
        let (ym, yp) = (r(yi - 1, self.h), r(yi + 1, self.h));
        let p = |a: usize, b: usize| f64::from(self.at(a, b));
        let gx = 3.0 * (p(xp, ym) - p(xm, ym))
            + 10.0 * (p(xp, y) - p(xm, y))
            + 3.0 * (p(xp, yp) - p(xm, yp));
        let gy = 3.0 * (p(xm, yp) - p(xm, ym))
            + 10.0 * (p(x, yp) - p(x, ym))
            + 3.0 * (p(xp, yp) - p(xp, ym));
        [gx / 32.0, gy / 32.0]
    }

    /// The bilinear interpolation of the Scharr gradient at `p` (replicated borders).
    #[inline]
    fn gradient(&self, p: Point2) -> [f64; 2] {
        let (xf, yf) = (fast_floor(p[0]), fast_floor(p[1]));
        let (fx, fy) = (p[0] - xf, p[1] - yf);
        let (xi, yi) = (xf as i64, yf as i64);
        let cx = |i: i64| i.clamp(0, self.w as i64 - 1) as usize;
        let cy = |i: i64| i.clamp(0, self.h as i64 - 1) as usize;
        let (x0, x1, y0, y1) = (cx(xi), cx(xi + 1), cy(yi), cy(yi + 1));
        let (a, b, c, d) = (
            self.scharr(x0, y0),
            self.scharr(x1, y0),
            self.scharr(x0, y1),
            self.scharr(x1, y1),
        );
        bilinear_gradient([a, b, c, d], fx, fy)
    }

    /// Offset `t` of the mid-level crossing nearest to 0 along `p + t·n`, `t` sampled
    /// every [`CROSSING_STEP`] over `±steps` steps (at most [`MAX_CROSSING_STEPS`]);
    /// `None` without a crossing. Of two crossings equally near, the one at negative
    /// `t`. The intervals are visited from the middle outwards, each new one needing
    /// one new sample; where the whole segment is inside the image the samples skip
    /// the border handling (the same values).
    #[inline(always)]
    fn crossing(
        &self,
        p: Point2,
        n: Point2,
        threshold: f64,
        steps: usize,
        at_p: Option<f64>,
    ) -> Option<f64> {
        let steps = steps.min(MAX_CROSSING_STEPS);
        let reach = steps as f64 * CROSSING_STEP;
        let (rx, ry) = (reach * n[0].abs(), reach * n[1].abs());
        let inside = p[0] - rx >= 0.0
            && p[1] - ry >= 0.0
            && p[0] + rx < (self.w - 1) as i64 as f64
            && p[1] + ry < (self.h - 1) as i64 as f64;
        if inside {
            self.crossing_with::<true>(p, n, threshold, steps, at_p)
        } else {
            self.crossing_with::<false>(p, n, threshold, steps, at_p)
        }
    }

    /// [`Self::crossing`], the samples by [`Self::sample_inside`] when `INSIDE`.
    #[inline(always)]
    fn crossing_with<const INSIDE: bool>(
        &self,
        p: Point2,
        n: Point2,
        threshold: f64,
        steps: usize,
        at_p: Option<f64>,
    ) -> Option<f64> {
        // (small integers: through i32, the cheap conversion; the same values)
        let s0 = f64::from(steps as i32);
        let t = |i: usize| (f64::from(i as i32) - s0) * CROSSING_STEP;
        // interval i joins samples i and i + 1; intervals steps − 1 and steps are the
        // two nearest to 0, then steps − 1 − k and steps + k
        let found = |i: usize, a: f64, b: f64| {
            if a == 0.0 || a * b < 0.0 {
                let frac = if a == b { 0.0 } else { a / (a - b) };
                Some(t(i) + frac * CROSSING_STEP)
            } else {
                None
            }
        };
        let mut left = match at_p {
            Some(v) => v,
            None => self.profile_at::<INSIDE>(p, n, t(steps)),
        } - threshold;
        let (mut middle, mut right) = (left, 0.0);
        for k in 0..steps {
            let i = steps - 1 - k;
            let a = self.profile_at::<INSIDE>(p, n, t(i)) - threshold;
            if let Some(t) = found(i, a, left) {
                return Some(t);
            }
            left = a;
            let i = steps + k;
            let b = self.profile_at::<INSIDE>(p, n, t(i + 1)) - threshold;
            if k > 0 {
                middle = right;
            }
            if let Some(t) = found(i, middle, b) {
                return Some(t);
            }
            right = b;
        }
        None
    }

    /// The bilinear image at `p + t·n` ([`Self::sample_inside`] when `INSIDE`).
    #[inline(always)]
    fn profile_at<const INSIDE: bool>(&self, p: Point2, n: Point2, t: f64) -> f64 {
        let (x, y) = (p[0] + t * n[0], p[1] + t * n[1]);
        if INSIDE {
            self.sample_inside(x, y)
        } else {
            self.sample(x, y)
        }
    }

    /// [`Patch::gradient`] at `p` read straight from the image (the 4×4 pixels
    /// `⌊p⌋ − 1 … ⌊p⌋ + 2` it uses; the same values), or [`Self::gradient`] near the
    /// image border.
    #[inline(always)]
    fn gradient_at(&self, p: Point2) -> [f64; 2] {
        if p[0] >= 2.0 && p[1] >= 2.0 {
            let (xi, yi) = (p[0] as i64, p[1] as i64);
            let (x, y) = (xi as usize, yi as usize);
            if x + 3 < self.w && y + 3 < self.h {
                let mut v = [[0.0f64; 4]; 4];
                for (r, out) in v.iter_mut().enumerate() {
                    let row = &self.view.row(y - 1 + r)[x - 1..x + 3];
                    for (o, s) in out.iter_mut().zip(row) {
                        *o = s.to_f64();
                    }
                }
                let (fx, fy) = (p[0] - xi as f64, p[1] - yi as f64);
                return stencil_gradient(|r, c| v[r - 1][c - 1], fx, fy);
            }
        }
        self.gradient(p)
    }

    /// The integral-of-the-profile offset along the unit normal `n` ([`profile_offset`]),
    /// replicated borders.
    fn integral_offset(&self, p: Point2, n: Point2, dark: f64, bright: f64) -> f64 {
        let (w, h) = (self.w as i64 - 1, self.h as i64 - 1);
        profile_offset(p, n, dark, bright, |i, j| {
            let (x0, x1) = (i.clamp(0, w) as usize, (i + 1).clamp(0, w) as usize);
            let (y0, y1) = (j.clamp(0, h) as usize, (j + 1).clamp(0, h) as usize);
            let v = |x: usize, y: usize| f64::from(self.at(x, y));
            [v(x0, y0), v(x1, y0), v(x0, y1), v(x1, y1)]
        })
    }

    /// One integral step at `p`: the unit gradient `n` (none weaker than `floor`:
    /// `p` stays), the offset `t` of [`Self::integral_offset`], and `p + t·n` when
    /// `|t| ≤ 0.5`, where the offset is divided by the slope `κ = a(−w) − a(w)` of
    /// `t` as a function of the edge position (one Newton step on `t = 0`: the profile
    /// at the window's ends, clamped to `[½, 1]`; 1 for a sharp edge, whose offset is
    /// exact without it). Away from the image border the pixels around `p` are read
    /// once into `patch` (kept for the next step when it covers its point).
    #[inline(always)]
    fn integral_move(
        &self,
        p: Point2,
        patch: &mut Patch,
        floor: f64,
        dark: f64,
        bright: f64,
    ) -> Point2 {
        let inside = patch.load(self, p);
        let g = if inside {
            patch.gradient(p)
        } else {
            self.gradient(p)
        };
        let n = unit(g, floor, [0.0, 0.0]);
        if n[0] * n[0] + n[1] * n[1] <= 0.25 {
            return p;
        }
        const W: f64 = PROFILE_HALF;
        let (lo, hi) = (
            [p[0] - W * n[0], p[1] - W * n[1]],
            [p[0] + W * n[0], p[1] + W * n[1]],
        );
        let (t, ends) = if inside {
            (
                patch.integral_offset(p, n, dark, bright),
                patch.sample(lo) - patch.sample(hi),
            )
        } else {
            (
                self.integral_offset(p, n, dark, bright),
                self.sample(lo[0], lo[1]) - self.sample(hi[0], hi[1]),
            )
        };
        // κ = a(−w) − a(w) = (I(−w) − I(w))/(dark − bright)
        let t = t / (ends / (dark - bright)).clamp(0.5, 1.0);
        if t.abs() <= 0.5 {
            [p[0] + t * n[0], p[1] + t * n[1]]
        } else {
            p
        }
    }
}

/// `v.floor()`, by truncation for `0 ≤ v < 10¹⁵` (the usual case: no library call on
/// x86-64 without SSE4.1; through `i64`, one instruction each way, where `u64` takes
/// several).
#[inline(always)]
fn fast_floor(v: f64) -> f64 {
    if (0.0..1e15).contains(&v) {
        (v as i64) as f64
    } else {
        v.floor()
    }
}

/// Sampling step of the mid-level profile of [`Field::crossing`], pixels.
const CROSSING_STEP: f64 = 0.125;

/// Most steps either side of [`Field::crossing`]'s profile (2.5 pixels).
const MAX_CROSSING_STEPS: usize = 20;

/// Half-width of the edge profile integrated by [`profile_offset`], pixels.
const PROFILE_HALF: f64 = 1.5;

/// The edge offset `t_e = ∫_{−w}^{w} a(t) dt − w` along the unit normal `n` from `p`,
/// `a = (I − bright)/(dark − bright)`, `w` = [`PROFILE_HALF`], with `I` the bilinear
/// interpolation of the image, integrated exactly: the segment is cut where it
/// crosses a pixel row or column, and on each piece, inside one cell with corners
/// `v00, v10, v01, v11` and local coordinates `fx, fy` linear in `t`,
/// `∫ I dt = Δ·(A + B·fx_m + C·fy_m + D·(fx_m·fy_m + nx·ny·Δ²/12))` (`_m`: at the
/// piece's middle, `A = v00`, `B = v10 − v00`, `C = v01 − v00`,
/// `D = v11 − v10 − v01 + v00`). `cell(i, j)` gives the corners of the cell whose
/// top-left pixel is `(i, j)`.
///
/// The cells are walked along the segment (a 2-D DDA): two floors at the start, then
/// each cut moves the cell by one column or row (at most 3 + 3 cuts, 7 pieces).
#[inline(always)]
fn profile_offset(
    p: Point2,
    n: Point2,
    dark: f64,
    bright: f64,
    cell: impl Fn(i64, i64) -> [f64; 4],
) -> f64 {
    const W: f64 = PROFILE_HALF;
    // Per axis: the cuts, where p + t·n crosses an integer coordinate `k` strictly
    // inside the segment, `t = (k − p)/n`, in increasing t (the coordinate spans at
    // most 2W = 3 pixels: at most 3 cuts); the cell at t = −W and its step per cut.
    let mut next = [f64::INFINITY; 2]; // t of the next cut
    let mut k = [0.0f64; 2]; // its integer coordinate
    let mut dk = [0.0f64; 2]; // ±1: the next cut's coordinate
    let mut left = [0u32; 2]; // cuts still to come
    let mut inv = [0.0f64; 2];
    let mut at = [0i64; 2]; // the current cell
    let mut step = [0i64; 2];
    for axis in 0..2 {
        let (pc, nc) = (p[axis], n[axis]);
        if nc.abs() < 1e-12 {
            at[axis] = fast_floor(pc) as i64;
            continue;
        }
        let (lo, hi) = (pc - W * nc.abs(), pc + W * nc.abs());
        let below = fast_floor(lo);
        let mut m = 0u32;
        let mut kk = below + 1.0;
        while kk < hi && m < 4 {
            m += 1;
            kk += 1.0;
        }
        inv[axis] = 1.0 / nc;
        left[axis] = m;
        // increasing coordinate for n > 0 (cells below, below + 1, …), decreasing from
        // the top for n < 0 (cells below + m, …, below)
        let (first_cell, first_cut, s) = if nc > 0.0 {
            (below, below + 1.0, 1)
        } else {
            (below + f64::from(m), below + f64::from(m), -1)
        };
        at[axis] = first_cell as i64;
        step[axis] = s;
        k[axis] = first_cut;
        dk[axis] = s as f64;
        if m > 0 {
            next[axis] = (first_cut - pc) * inv[axis];
        }
    }
    let nxy = n[0] * n[1];
    let mut total = 0.0;
    let mut t0 = -W;
    loop {
        let axis = if left[1] == 0 || (left[0] > 0 && next[0] <= next[1]) {
            0
        } else {
            1
        };
        let done = left[axis] == 0;
        let t1 = if done { W } else { next[axis] };
        let d = t1 - t0;
        if d > 0.0 {
            let tm = 0.5 * (t0 + t1);
            let fx = p[0] + tm * n[0] - at[0] as f64;
            let fy = p[1] + tm * n[1] - at[1] as f64;
            let [v00, v10, v01, v11] = cell(at[0], at[1]);
            let (b, c, e) = (v10 - v00, v01 - v00, v11 - v10 - v01 + v00);
            total += d * (v00 + b * fx + c * fy + e * (fx * fy + nxy * d * d / 12.0));
        }
        if done {
            break;
        }
        t0 = t1;
        left[axis] -= 1;
        at[axis] += step[axis];
        k[axis] += dk[axis];
        next[axis] = (k[axis] - p[axis]) * inv[axis];
    }
    (total - 2.0 * W * bright) / (dark - bright) - W
}

/// The bilinear interpolation at `(fx, fy)` of the gradients at the four pixels
/// `[(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)]`.
#[inline(always)]
fn bilinear_gradient(g: [[f64; 2]; 4], fx: f64, fy: f64) -> [f64; 2] {
    let [a, b, c, d] = g;
    let mut out = [0.0; 2];
    for k in 0..2 {
        let top = a[k] * (1.0 - fx) + b[k] * fx;
        let bottom = c[k] * (1.0 - fx) + d[k] * fx;
        out[k] = top * (1.0 - fy) + bottom * fy;
    }
    out
}

/// `g/|g|`, or `fallback()` where `|g| < floor`.
#[inline(always)]
fn unit_or(g: [f64; 2], floor: f64, fallback: impl FnOnce() -> Point2) -> Point2 {
    let norm = (g[0] * g[0] + g[1] * g[1]).sqrt();
    if norm < floor {
        fallback()
    } else {
        let n = norm.max(1e-12);
        [g[0] / n, g[1] / n]
    }
}

/// `g/|g|`, or `fallback` where `|g| < floor`.
#[inline]
fn unit(g: [f64; 2], floor: f64, fallback: Point2) -> Point2 {
    let norm = (g[0] * g[0] + g[1] * g[1]).sqrt();
    if norm < floor {
        fallback
    } else {
        let n = norm.max(1e-12);
        [g[0] / n, g[1] / n]
    }
}

/// The 6×6 pixels `⌊p⌋ − 2 … ⌊p⌋ + 3` (both axes) as `f64`, row-major in rows of
/// [`PATCH_STRIDE`] (the rows read 8 pixels, to `⌊p⌋ + 5`: whole vectors): everything
/// an integral step at `p` reads (the Scharr stencils of the gradient's four pixels
/// and the cells within 1.5 pixels of `p`).
struct Patch {
    ox: usize,
    oy: usize,
    /// Whether `v` holds the pixels (false: not loaded, or near the image border).
    valid: bool,
    v: [f64; 6 * PATCH_STRIDE],
}

/// Row length of a [`Patch`].
const PATCH_STRIDE: usize = 8;

/// The largest cell index in a [`Patch`] (the cell's four pixels within it).
const PATCH_LAST_CELL: usize = 4 * PATCH_STRIDE + 6;

impl Patch {
    /// An empty patch.
    fn new() -> Self {
        Self {
            ox: 0,
            oy: 0,
            valid: false,
            v: [0.0; 6 * PATCH_STRIDE],
        }
    }

    /// Reads the patch around `p` unless it holds it already; false near the image
    /// border (no patch).
    #[inline(always)]
    fn load<T: Sample>(&mut self, field: &Field<'_, T>, p: Point2) -> bool {
        if !(p[0] >= 2.0 && p[1] >= 2.0) {
            self.valid = false;
            return false;
        }
        let (x, y) = (p[0] as i64 as usize, p[1] as i64 as usize);
        if x + PATCH_STRIDE - 2 > field.w || y + 3 >= field.h {
            self.valid = false;
            return false;
        }
        let (ox, oy) = (x - 2, y - 2);
        if self.valid && (ox, oy) == (self.ox, self.oy) {
            return true;
        }
        for (r, out) in self.v.chunks_exact_mut(PATCH_STRIDE).enumerate() {
            let row = &field.view.row(oy + r)[ox..];
            if let (Ok(out), Some(Ok(row))) = (
                <&mut [f64; PATCH_STRIDE]>::try_from(out),
                row.get(..PATCH_STRIDE).map(<&[T; PATCH_STRIDE]>::try_from),
            ) {
                *out = row.map(|s| s.to_f64());
            }
        }
        (self.ox, self.oy, self.valid) = (ox, oy, true);
        true
    }

    /// [`Field::gradient`] at `p`, the point the patch was loaded for (`⌊p⌋` is the
    /// patch pixel (2, 2)). The bilinear interpolation of the four Scharr stencils
    /// is one separable 4×4 stencil,
    /// `32·gx = Σ_r wy_r·((1 − fx)·(v[r][3] − v[r][1]) + fx·(v[r][4] − v[r][2]))`
    /// over the rows `r = 1…4` with
    /// `wy = [3(1 − fy), 10(1 − fy) + 3fy, 3(1 − fy) + 10fy, 3fy]`, and `gy` the
    /// same with rows and columns swapped (the same gradient up to rounding).
    #[inline(always)]
    fn gradient(&self, p: Point2) -> [f64; 2] {
        let (xi, yi) = (p[0] as i64, p[1] as i64);
        let (fx, fy) = (p[0] - xi as f64, p[1] - yi as f64);
        stencil_gradient(|r, c| self.v[PATCH_STRIDE * r + c], fx, fy)
    }

    /// The bilinear image at `q`, within 2 pixels of the point the patch was loaded
    /// for ([`Field::sample`]).
    #[inline]
    fn sample(&self, q: Point2) -> f64 {
        let (qx, qy) = (q[0] - self.ox as f64, q[1] - self.oy as f64);
        let ((xf, xi), (yf, yi)) = (floor_small(qx), floor_small(qy));
        let (fx, fy) = (qx - xf, qy - yf);
        let at = ((PATCH_STRIDE as i64 * yi + xi).clamp(0, PATCH_LAST_CELL as i64)) as usize;
        let c = &self.v[at..at + PATCH_STRIDE + 2];
        let top = c[0] * (1.0 - fx) + c[1] * fx;
        let bottom = c[PATCH_STRIDE] * (1.0 - fx) + c[PATCH_STRIDE + 1] * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// [`profile_offset`] from the patch: the cuts of each axis (at most 3, in
    /// increasing `t`, computed without branches), then the pieces between `−W`, the
    /// cuts and `W` in increasing `t` (the two axes' cuts merged as they come), each
    /// in the cell of its middle. The same integral up to rounding.
    #[inline(always)]
    fn integral_offset(&self, p: Point2, n: Point2, dark: f64, bright: f64) -> f64 {
        const W: f64 = PROFILE_HALF;
        // per axis the cuts strictly inside the segment, then `W`
        let mut cuts = [[W; 4]; 2];
        let mut count = 0usize;
        for axis in 0..2 {
            let (pc, nc) = (p[axis], n[axis]);
            let a = nc.abs();
            if a < 1e-12 {
                continue;
            }
            let inv = 1.0 / nc;
            // the integer coordinates strictly inside (pc − W·a, pc + W·a), from the
            // end at t = −W on: upwards from ⌊lo⌋ + 1 for n > 0, downwards from the
            // largest integer below hi for n < 0
            let (first, step) = if nc > 0.0 {
                (floor_small(pc - W * a).0 + 1.0, 1.0)
            } else {
                let hi = pc + W * a;
                let f = floor_small(hi).0;
                (if f < hi { f } else { f - 1.0 }, -1.0)
            };
            let t0 = (first - pc) * inv;
            let dt = step * inv;
            for i in 0..3 {
                let t = t0 + dt * i as f64;
                let inside = t < W;
                cuts[axis][i] = if inside { t } else { W };
                count += usize::from(inside);
            }
        }
        let (px, py) = (p[0] - self.ox as f64, p[1] - self.oy as f64);
        let nxy = n[0] * n[1] / 12.0;
        const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵², as in floor_small
        let (mut i, mut j) = (0usize, 0usize);
        let (mut t0, mut total) = (-W, 0.0);
        for _ in 0..=count {
            // the next cut of either axis (`W` after the last one)
            let (a, b) = (cuts[0][i & 3], cuts[1][j & 3]);
            let take_x = a <= b;
            let t1 = if take_x { a } else { b };
            i += usize::from(take_x);
            j += usize::from(!take_x);
            let d = t1 - t0;
            let tm = 0.5 * (t0 + t1);
            // patch coordinates of the middle: within 0.5 … 4.5 (|t| ≤ 1.5)
            let (qx, qy) = (px + tm * n[0], py + tm * n[1]);
            let (rx, ry) = ((qx - 0.5) + MAGIC, (qy - 0.5) + MAGIC);
            let (ix, iy) = (rx - MAGIC, ry - MAGIC);
            let (fx, fy) = (qx - ix, qy - iy);
            // the cell's index in the patch (exact small integers in the low bits)
            let at = ((ry.to_bits() as u32 as usize) * PATCH_STRIDE
                + (rx.to_bits() as u32 as usize))
                .min(PATCH_LAST_CELL);
            let c = &self.v[at..at + PATCH_STRIDE + 2];
            let (c0, c1, c2, c3) = (c[0], c[1], c[PATCH_STRIDE], c[PATCH_STRIDE + 1]);
            let (bx, cy, e) = (c1 - c0, c2 - c0, c3 - c1 - c2 + c0);
            total += d * (c0 + bx * fx + cy * fy + e * (fx * fy + nxy * d * d));
            t0 = t1;
        }
        (total - 2.0 * W * bright) / (dark - bright) - W
    }
}

/// [`Patch::gradient`]'s separable 4×4 stencil on the pixels `v(r, c)`, rows and
/// columns `1..=4` (`⌊p⌋` is `(2, 2)`), at the fractions `fx`, `fy` of `p`.
#[inline(always)]
fn stencil_gradient(v: impl Fn(usize, usize) -> f64, fx: f64, fy: f64) -> [f64; 2] {
    let (gx, gy) = (1.0 - fx, 1.0 - fy);
    let weights = |f: f64, g: f64| [3.0 * g, 10.0 * g + 3.0 * f, 3.0 * g + 10.0 * f, 3.0 * f];
    let (wx, wy) = (weights(fx, gx), weights(fy, gy));
    let (mut sx, mut sy) = (0.0, 0.0);
    for k in 0..4 {
        let i = k + 1;
        sx += wy[k] * (gx * (v(i, 3) - v(i, 1)) + fx * (v(i, 4) - v(i, 2)));
        sy += wx[k] * (gy * (v(3, i) - v(1, i)) + fy * (v(4, i) - v(2, i)));
    }
    [sx / 32.0, sy / 32.0]
}

/// `(⌊v⌋, ⌊v⌋ as an integer)` for `|v| < 2³¹` without a library call or a saturating
/// conversion: `v − ½ + 1.5·2⁵²` rounds to the integer `⌊v⌋` (ties to even: at an
/// integer `v` possibly `v − 1`, where `v − ⌊v⌋ = 1` gives the same bilinear value)
/// and holds it in its low mantissa bits.
#[inline(always)]
fn floor_small(v: f64) -> (f64, i64) {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5·2⁵²
    let r = (v - 0.5) + MAGIC;
    (r - MAGIC, i64::from(r.to_bits() as u32 as i32))
}

/// The integral step ([`Field::integral_move`]) of every usable vertex.
#[inline(always)]
fn integral_pass<T: Sample>(
    field: &Field<'_, T>,
    points: &mut [Point2],
    usable: &[bool],
    floor: f64,
    dark: f64,
    bright: f64,
) {
    let mut patch = Patch::new();
    for (p, &u) in points.iter_mut().zip(usable) {
        if u {
            *p = field.integral_move(*p, &mut patch, floor, dark, bright);
        }
    }
}

/// `count` points uniformly spaced in arc length along the closed polyline `points`,
/// from its first vertex (`contour::resample`'s rule, the segment lengths by a square
/// root instead of `hypot`: the coordinates are small); `None` for a degenerate one.
fn resample_closed(points: &[Point2], count: usize) -> Option<Vec<Point2>> {
    let m = points.len();
    if m < contour::MIN_POINTS || count < contour::MIN_POINTS {
        return None;
    }
    if !points.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
        return None;
    }
    let length = |i: usize| {
        let (a, b) = (points[i], points[(i + 1) % m]);
        let d = [b[0] - a[0], b[1] - a[1]];
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    };
    let lengths: Vec<f64> = (0..m).map(length).collect();
    let perimeter: f64 = lengths.iter().sum();
    if !(perimeter > 0.0) {
        return None;
    }
    let step = perimeter / count as f64;
    let (mut i, mut start, mut len) = (0usize, 0.0, lengths[0]);
    let mut out = Vec::with_capacity(count);
    for j in 0..count {
        let target = j as f64 * step;
        while i + 1 < m && start + len < target {
            start += len;
            i += 1;
            len = lengths[i];
        }
        let (a, b) = (points[i], points[(i + 1) % m]);
        let t = if len > 0.0 {
            ((target - start) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
    }
    Some(out)
}

/// `points` without the vertices that repeat their successor (closed, 1e-6 pixels).
fn drop_duplicates(points: &mut Vec<Point2>) {
    let n = points.len();
    if n < 2 {
        return;
    }
    let distinct = |a: Point2, b: Point2| {
        let d = [a[0] - b[0], a[1] - b[1]];
        d[0] * d[0] + d[1] * d[1] > 1e-12
    };
    // in place: vertex i is compared with vertex i + 1 before either moves (the
    // write position never passes the read one), the last with the first as it was
    let first = points[0];
    let mut kept = 0;
    for i in 0..n {
        let next = if i + 1 < n { points[i + 1] } else { first };
        let p = points[i];
        if distinct(p, next) {
            points[kept] = p;
            kept += 1;
        }
    }
    points.truncate(kept);
}

/// The geometric normal of the closed pixel chain `pixels` at `i`, from
/// `p[i+2] − p[i−2]` (computed where the gradient is too weak to give one).
fn geometric_normal(pixels: &[[i32; 2]], i: usize) -> Point2 {
    let n = pixels.len();
    let at = |k: usize| {
        let q = pixels[k % n];
        [f64::from(q[0]), f64::from(q[1])]
    };
    let (a, b) = (at(i + 2 * n - 2), at(i + 2));
    let t = [b[0] - a[0], b[1] - a[1]];
    let len = (t[0] * t[0] + t[1] * t[1]).sqrt().max(1e-12);
    [t[1] / len, -t[0] / len]
}

impl ContourExtractor {
    /// A new extractor (buffers grow on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// The outer contour of the target in `image` at sub-pixel precision (pixels).
    ///
    /// Errors: [`ImageError::Invalid`] (image smaller than 3×3, non-finite samples, a
    /// bad option), [`ImageError::NoContour`], [`ImageError::Ambiguous`],
    /// [`ImageError::BorderContact`].
    pub fn extract<T: Sample>(
        &mut self,
        image: ImageView<'_, T>,
        options: &ExtractOptions,
    ) -> Result<Outline, ImageError> {
        check_options(options)?;
        let (w, h) = (image.width(), image.height());
        if w < 3 || h < 3 {
            return Err(ImageError::invalid(
                "image",
                format!("expected an image of at least 3x3 pixels, got {w}x{h}"),
            ));
        }
        if !image.all_finite() {
            return Err(ImageError::invalid(
                "image",
                "expected a uint8 image (or finite numbers)",
            ));
        }
        // the smoothed image, the region labels and the traced boundaries (measured
        // at 0.3–17 bytes per pixel by `tests/memory_budget.rs`, the most for a
        // one-pixel checkerboard)
        crate::memory::reserve("image", (w * h).saturating_mul(EXTRACT_BYTES_PER_PIXEL))?;
        let mut smoothed = std::mem::take(&mut self.smoothed);
        let result = if options.smooth_sigma > 0.0 {
            let kernel = gaussian_kernel(options.smooth_sigma, "smooth_sigma")?;
            // every sample is written by the blur: no need to clear
            smoothed.resize(w * h, 0.0);
            match blur_region(
                image,
                &kernel,
                [0, 0, w, h],
                &mut self.scratch,
                &mut smoothed,
            ) {
                Err(e) => Err(e.into()),
                Ok(()) => match ImageView::contiguous(&smoothed, w, h) {
                    Ok(view) => self.extract_dispatch(Field { view, w, h }, options),
                    Err(e) => Err(e),
                },
            }
        } else {
            self.extract_dispatch(Field { view: image, w, h }, options)
        };
        self.smoothed = smoothed;
        result
    }

    /// [`Self::extract_work`]; on x86-64 with AVX2 the same code compiled for it
    /// (shorter vector code; no fused multiply-adds, so the same results bit for bit).
    fn extract_dispatch<T: Sample>(
        &mut self,
        field: Field<'_, T>,
        o: &ExtractOptions,
    ) -> Result<Outline, ImageError> {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above).
                return unsafe { self.extract_avx2(field, o) };
            }
        }
        self.extract_work(field, o)
    }

    /// [`Self::extract_work`] compiled with AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn extract_avx2<T: Sample>(
        &mut self,
        field: Field<'_, T>,
        o: &ExtractOptions,
    ) -> Result<Outline, ImageError> {
        self.extract_work(field, o)
    }

    #[inline(always)]
    fn extract_work<T: Sample>(
        &mut self,
        field: Field<'_, T>,
        o: &ExtractOptions,
    ) -> Result<Outline, ImageError> {
        let (w, h) = (field.w, field.h);
        let Levels {
            threshold,
            dark,
            bright,
        } = match o.levels {
            Some((a, b)) => {
                let (dark, bright) = if a <= b { (a, b) } else { (b, a) };
                Levels {
                    threshold: o.level.unwrap_or(0.5 * (dark + bright)),
                    dark,
                    bright,
                }
            }
            None => self.levels.estimate(field.view, o.level)?,
        };
        if bright - dark < o.min_contrast {
            return Err(ImageError::NoContour(format!(
                "no contrast: the two grey-level classes differ by {:.1} < {} grey levels",
                bright - dark,
                o.min_contrast
            )));
        }
        let dark_target = match o.polarity {
            Polarity::Dark => true,
            Polarity::Bright => false,
            Polarity::Auto => {
                let t = threshold as f32;
                let mut above = 0usize;
                let mut total = 0usize;
                let mut count = |x: usize, y: usize| {
                    total += 1;
                    if field.at(x, y) > t {
                        above += 1;
                    }
                };
                for x in 0..w {
                    count(x, 0);
                    count(x, h - 1);
                }
                for y in 1..h - 1 {
                    count(0, y);
                    count(w - 1, y);
                }
                2 * above >= total
            }
        };
        let t32 = threshold as f32;
        let borders = if dark_target {
            self.regions.outer_borders_of(field.view, |v| v < t32)
        } else {
            self.regions.outer_borders_of(field.view, |v| v > t32)
        };
        let what = if dark_target { "dark" } else { "bright" };
        let mut candidates: Vec<(f64, usize)> = borders
            .iter()
            .enumerate()
            .filter(|(_, b)| b.area >= o.min_area && b.pixels.len() >= 4)
            .map(|(i, b)| (b.area, i))
            .collect();
        if candidates.is_empty() {
            return Err(ImageError::NoContour(format!(
                "no {what} region of at least {} pixels at the mid-level {threshold:.1} \
                 (levels {dark:.1} / {bright:.1})",
                o.min_area
            )));
        }
        // largest first; equal areas keep raster order (a stable sort)
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
        let (best_area, best) = candidates[0];
        if candidates.len() > 1 && candidates[1].0 >= o.ambiguity * best_area {
            let similar = candidates
                .iter()
                .filter(|(a, _)| *a >= o.ambiguity * best_area)
                .count();
            return Err(ImageError::Ambiguous(format!(
                "{similar} {what} regions of nearly the same area ({best_area:.0} and {:.0} \
                 pixels): cannot tell which one is the target",
                candidates[1].0
            )));
        }
        let mut boundary = borders
            .into_iter()
            .nth(best)
            .map(|b| b.pixels)
            .unwrap_or_default();
        let touching = boundary
            .iter()
            .filter(|p| p[0] <= 0 || p[1] <= 0 || p[0] as usize >= w - 1 || p[1] as usize >= h - 1)
            .count();
        if touching > 0 {
            return Err(ImageError::BorderContact(format!(
                "the target contour touches the image border at {touching} pixel(s): \
                 it is cut by the image edge"
            )));
        }
        let mut points: Vec<Point2> = boundary
            .iter()
            .map(|p| [f64::from(p[0]), f64::from(p[1])])
            .collect();
        let mut refined = 0.0;
        if o.refinement != Refinement::None {
            let floor = 0.02 * (bright - dark);
            let mut ok = vec![false; points.len()];
            // re-sampled before the integral steps: the crossings only place the
            // vertices within the steps' reach, and one search does
            let once = o.refinement == Refinement::Integral && o.spacing.is_some();
            for (i, (p, q)) in points.iter_mut().zip(&boundary).enumerate() {
                // at a pixel centre the bilinear gradient is that pixel's (the border
                // pixels are inside the image: checked above)
                let (x, y) = (q[0] as usize, q[1] as usize);
                let g = field.scharr(x, y);
                let n1 = unit_or(g, floor, || geometric_normal(&boundary, i));
                // the profile at the pixel centre is the pixel (the bilinear value there)
                let centre = f64::from(field.at(x, y));
                let Some(t1) = field.crossing(*p, n1, threshold, 20, Some(centre)) else {
                    continue;
                };
                let first = [p[0] + t1 * n1[0], p[1] + t1 * n1[1]];
                if once {
                    *p = first;
                    ok[i] = true;
                    continue;
                }
                let g2 = field.gradient_at(first);
                let n2 = unit(g2, floor, n1);
                match field.crossing(first, n2, threshold, 8, None) {
                    Some(t2) => {
                        *p = [first[0] + t2 * n2[0], first[1] + t2 * n2[1]];
                        ok[i] = true;
                    }
                    None => *p = first,
                }
            }
            let good = ok.iter().filter(|&&v| v).count();
            refined = good as f64 / ok.len().max(1) as f64;
            if o.refinement == Refinement::Integral {
                let mut usable = ok;
                if let Some(spacing) = o.spacing {
                    let mut kept: Vec<Point2> = if good >= 8 {
                        points
                            .iter()
                            .zip(&usable)
                            .filter(|(_, &u)| u)
                            .map(|(p, _)| *p)
                            .collect()
                    } else {
                        points.clone()
                    };
                    drop_duplicates(&mut kept);
                    let length = |a: Point2, b: Point2| {
                        ((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1])).sqrt()
                    };
                    // the closing segment first, then the others in order
                    let closing = match (kept.first(), kept.last()) {
                        (Some(&a), Some(&b)) => length(a, b),
                        _ => 0.0,
                    };
                    let perimeter: f64 = std::iter::once(closing)
                        .chain(kept.windows(2).map(|w| length(w[1], w[0])))
                        .sum();
                    let count = ((perimeter / spacing).round() as usize).max(8);
                    points = resample_closed(&kept, count).ok_or_else(|| {
                        ImageError::NoContour("the target contour is degenerate".to_string())
                    })?;
                    usable = vec![true; points.len()];
                }
                integral_pass(&field, &mut points, &usable, floor, dark, bright);
                if let Some(spacing) = o.spacing {
                    if o.contour_sigma > 0.0 {
                        self.smooth_closed(&mut points, o.contour_sigma / spacing);
                    }
                }
            }
        }
        drop_duplicates(&mut points);
        if points.len() < contour::MIN_POINTS {
            return Err(ImageError::NoContour(format!(
                "the target contour has only {} distinct points",
                points.len()
            )));
        }
        let area = contour::validate(&points, "contour")
            .map_err(|e| ImageError::NoContour(format!("the target contour is degenerate: {e}")))?;
        if area < 0.0 {
            contour::reverse_keep_first(&mut points);
            let first = boundary.first().copied();
            boundary[1..].reverse();
            debug_assert_eq!(boundary.first().copied(), first);
        }
        Ok(Outline {
            points,
            boundary,
            threshold,
            dark,
            bright,
            area: best_area,
            dark_target,
            refined,
        })
    }

    /// Circular Gaussian smoothing of a closed polyline along its vertex index
    /// (`sigma` vertices). Up to [`DIRECT_SIGMA`] vertices (the default options: 1
    /// vertex), the circular convolution with the sampled Gaussian
    /// `g_j ∝ exp(−j²/(2σ²))`, `|j| ≤ ⌈6σ⌉`, normalized to a sum of 1 (n·(2⌈6σ⌉ + 1)
    /// multiply-adds per coordinate); wider, or on a contour of fewer than 4⌈6σ⌉
    /// vertices, in the Fourier domain: `Z_k ← Z_k·exp(−½(2πkσ/n)²)`. The two differ
    /// by the aliasing of the sampled kernel near the vertex rate (the gain at
    /// `k = n/2`: 0.014 instead of 0.007 for σ = 1), well below 10⁻³ pixels here.
    #[inline(always)]
    fn smooth_closed(&mut self, points: &mut [Point2], sigma: f64) {
        let n = points.len();
        if n == 0 {
            return;
        }
        let radius = (6.0 * sigma).ceil() as usize;
        if sigma <= DIRECT_SIGMA && 4 * radius <= n {
            self.kernel.clear();
            let scale = -0.5 / (sigma * sigma);
            self.kernel.extend((0..=2 * radius).map(|i| {
                let j = i as f64 - radius as f64;
                (scale * j * j).exp()
            }));
            let sum: f64 = self.kernel.iter().sum();
            self.kernel.iter_mut().for_each(|g| *g /= sum);
            // the contour with `radius` vertices of wrap-around either side
            self.ring.clear();
            self.ring.extend_from_slice(&points[n - radius..]);
            self.ring.extend_from_slice(points);
            self.ring.extend_from_slice(&points[..radius]);
            for (i, p) in points.iter_mut().enumerate() {
                let window = &self.ring[i..i + 2 * radius + 1];
                let (mut x, mut y) = (0.0, 0.0);
                for (q, g) in window.iter().zip(&self.kernel) {
                    x += g * q[0];
                    y += g * q[1];
                }
                *p = [x, y];
            }
            return;
        }
        self.spectrum.clear();
        self.spectrum
            .extend(points.iter().map(|p| Complex64::new(p[0], p[1])));
        self.fft.plan_fft_forward(n).process(&mut self.spectrum);
        for (k, z) in self.spectrum.iter_mut().enumerate() {
            let f = if 2 * k < n {
                k as f64
            } else {
                k as f64 - n as f64
            };
            let a = 2.0 * std::f64::consts::PI * f * sigma / n as f64;
            *z *= (-0.5 * a * a).exp() / n as f64;
        }
        self.fft.plan_fft_inverse(n).process(&mut self.spectrum);
        for (p, z) in points.iter_mut().zip(&self.spectrum) {
            *p = [z.re, z.im];
        }
    }
}

/// Widest contour smoothing done by a direct convolution, vertices (beyond: FFT).
const DIRECT_SIGMA: f64 = 4.0;

/// The peak working set of [`ContourExtractor::extract`] per pixel (bytes).
const EXTRACT_BYTES_PER_PIXEL: usize = 24;

/// [`ContourExtractor::extract`] with a fresh extractor.
pub fn extract_outline<T: Sample>(
    image: ImageView<'_, T>,
    options: &ExtractOptions,
) -> Result<Outline, ImageError> {
    ContourExtractor::new().extract(image, options)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;
    use crate::image::render::{render_polygons, RenderOptions};

    fn blob(cx: f64, cy: f64, r: f64, n: usize) -> Vec<Point2> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let rr = r * (1.0 + 0.15 * (2.0 * t + 0.3).cos() + 0.08 * (3.0 * t).sin());
                [cx + rr * t.cos(), cy + rr * t.sin()]
            })
            .collect()
    }

    fn distance_to(poly: &[Point2], q: Point2) -> f64 {
        (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let ab = [b[0] - a[0], b[1] - a[1]];
                let t = (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1])
                    / (ab[0] * ab[0] + ab[1] * ab[1]))
                    .clamp(0.0, 1.0);
                (a[0] + t * ab[0] - q[0]).hypot(a[1] + t * ab[1] - q[1])
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn sharp_renders_are_extracted_within_three_hundredths_of_a_pixel() {
        let (w, h) = (320, 240);
        for (k, &(cx, cy)) in [(160.3, 120.7), (151.9, 117.2), (170.05, 125.5)]
            .iter()
            .enumerate()
        {
            let poly = blob(cx, cy, 70.0 + 5.0 * k as f64, 500);
            let image = render_polygons(&[&poly], w, h, &RenderOptions::default(), None).unwrap();
            let view = ImageView::contiguous(&image, w, h).unwrap();
            let out = extract_outline(view, &ExtractOptions::default()).unwrap();
            assert!(out.dark_target && (out.dark, out.bright) == (50.0, 200.0));
            let rms = (out
                .points
                .iter()
                .map(|&q| distance_to(&poly, q).powi(2))
                .sum::<f64>()
                / out.points.len() as f64)
                .sqrt();
            assert!(rms <= 0.03, "view {k}: {rms} px RMS");
            assert!(contour::validate(&out.points, "p").unwrap() > 0.0);
            // uint16 with the same levels scaled gives the same vertices
            let wide: Vec<u16> = image.iter().map(|&v| u16::from(v) * 257).collect();
            let view16 = ImageView::contiguous(&wide, w, h).unwrap();
            let out16 = extract_outline(view16, &ExtractOptions::default()).unwrap();
            assert_eq!(out16.points.len(), out.points.len());
            for (a, b) in out16.points.iter().zip(&out.points) {
                assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
            }
        }
    }

    /// The benches' 640×480 frame (a smooth blob of about 150 px radius, sharp).
    fn bench_like_frame() -> (Vec<u8>, Vec<Point2>) {
        let poly: Vec<Point2> = (0..720)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 720.0;
                let r = 150.0
                    * (1.0
                        + 0.2 * (2.0 * t).cos()
                        + 0.1 * (3.0 * t).sin()
                        + 0.05 * (5.0 * t).cos());
                let a = t + 0.35;
                [331.7 + r * a.cos(), 226.3 + 0.93 * r * a.sin()]
            })
            .collect();
        let image = render_polygons(&[&poly], 640, 480, &RenderOptions::default(), None).unwrap();
        (image, poly)
    }

    /// A fixed number of extractions of the benches' frame, for `valgrind
    /// --tool=callgrind` (instruction counts do not depend on the machine's load):
    /// `cargo test --release -p fsvs-core --lib -- --ignored extraction_loop`.
    #[test]
    #[ignore]
    fn extraction_loop() {
        let (image, poly) = bench_like_frame();
        let view = ImageView::contiguous(&image, 640, 480).unwrap();
        let mut extractor = ContourExtractor::new();
        let mut count = 0;
        for _ in 0..20 {
            count += extractor
                .extract(view, &ExtractOptions::default())
                .unwrap()
                .points
                .len();
        }
        let out = extractor.extract(view, &ExtractOptions::default()).unwrap();
        let rms = (out
            .points
            .iter()
            .map(|&q| distance_to(&poly, q).powi(2))
            .sum::<f64>()
            / out.points.len() as f64)
            .sqrt();
        let bits = out.points.iter().fold(0u64, |h, q| {
            (h ^ q[0].to_bits() ^ q[1].to_bits().rotate_left(17)).rotate_left(5)
        });
        println!(
            "{} vertices, {} border pixels, {rms:.5} px RMS, bits {bits:016x}",
            count / 20,
            out.boundary.len()
        );
    }

    /// The RMS distance to the polygon of 8 blobs of about 150 px radius at
    /// 640×480, sharp and blurred by 1 and 2 px (a quick accuracy check next to
    /// `extraction_loop`): `cargo test --release -p fsvs-core --lib -- --ignored
    /// extraction_accuracy --nocapture`.
    #[test]
    #[ignore]
    fn extraction_accuracy() {
        for blur in [0.0, 1.0, 2.0] {
            let (mut sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
            for k in 0..8 {
                let f = k as f64;
                let poly = blob(
                    320.0 + 7.3 * f.sin(),
                    240.0 + 5.1 * (1.7 * f).cos(),
                    140.0 + 3.0 * f,
                    500 + 37 * k,
                );
                let ro = RenderOptions {
                    blur_sigma: blur,
                    ..Default::default()
                };
                let image = render_polygons(&[&poly], 640, 480, &ro, None).unwrap();
                let view = ImageView::contiguous(&image, 640, 480).unwrap();
                let out = extract_outline(view, &ExtractOptions::default()).unwrap();
                for &q in &out.points {
                    let d = distance_to(&poly, q);
                    sum += d * d;
                    worst = worst.max(d);
                }
                n += out.points.len();
            }
            println!(
                "blur {blur}: {:.5} px RMS, max {worst:.4}",
                (sum / n as f64).sqrt()
            );
        }
    }

    #[test]
    fn the_avx2_build_gives_the_baseline_outline_bit_for_bit() {
        // `extract` takes the AVX2 build where the CPU has it; `extract_work` called
        // here is inlined into this test, compiled for the baseline target
        for blur in [0.0, 1.0] {
            let (_, poly) = bench_like_frame();
            let ro = RenderOptions {
                blur_sigma: blur,
                ..Default::default()
            };
            let image = render_polygons(&[&poly], 640, 480, &ro, None).unwrap();
            let view = ImageView::contiguous(&image, 640, 480).unwrap();
            let o = ExtractOptions::default();
            let mut extractor = ContourExtractor::new();
            let fast = extractor.extract(view, &o).unwrap();
            let field = Field {
                view,
                w: 640,
                h: 480,
            };
            let plain = extractor.extract_work(field, &o).unwrap();
            assert_eq!(fast, plain);
        }
    }

    #[test]
    fn the_patch_gradient_and_integral_are_the_pixelwise_ones() {
        // a pseudo-random 16×16 image, random points (every position in a pixel,
        // integers and half-integers included) and directions (axis-aligned included)
        let (w, h) = (16usize, 16usize);
        let data: Vec<u8> = (0..w * h).map(|i| ((i * 7919 + 13) % 251) as u8).collect();
        let view = ImageView::contiguous(&data, w, h).unwrap();
        let field = Field { view, w, h };
        let mut rng = crate::test_rng::Lcg::new(7);
        let mut next = || rng.unit();
        for trial in 0..2000 {
            let mut p = [3.0 + 7.0 * next(), 3.0 + 7.0 * next()];
            if trial % 7 == 0 {
                p[trial % 2] = p[trial % 2].round();
            } else if trial % 11 == 0 {
                p = [p[0].floor() + 0.5, p[1].floor() + 0.5];
            }
            let angle = if trial % 5 == 0 {
                std::f64::consts::FRAC_PI_2 * (trial % 4) as f64
            } else {
                std::f64::consts::TAU * next()
            };
            let n = [angle.cos(), angle.sin()];
            let mut patch = Patch::new();
            assert!(patch.load(&field, p));
            let (g, want) = (patch.gradient(p), field.gradient(p));
            assert!((g[0] - want[0]).abs() < 1e-9 && (g[1] - want[1]).abs() < 1e-9);
            let fast = patch.integral_offset(p, n, 10.0, 240.0);
            let exact = field.integral_offset(p, n, 10.0, 240.0);
            assert!(
                (fast - exact).abs() < 1e-12,
                "{p:?} {n:?}: {fast} vs {exact}"
            );
        }
    }

    #[test]
    fn the_profile_integral_of_a_straight_edge_is_its_offset() {
        // a = 1 left of the edge x = e, 0 right of it, box-filtered by the pixels: the
        // linear interpolation of the pixel values integrates to the step's integral
        // wherever the window [p − 1.5, p + 1.5] holds the whole transition (edges
        // e in [p − 0.8, p + 0.1] for p = 10.4: pixels 9..11)
        for &e in &[9.6, 10.0, 10.25, 10.5] {
            let cell = |i: i64, _j: i64| {
                // box-filtered edge: the pixel value is the covered fraction
                let v = |x: i64| {
                    let lo = x as f64 - 0.5;
                    (e - lo).clamp(0.0, 1.0)
                };
                [v(i), v(i + 1), v(i), v(i + 1)]
            };
            let p = [10.4, 5.3];
            let t = profile_offset(p, [1.0, 0.0], 1.0, 0.0, cell);
            // the bilinear interpolation of a box-filtered step integrates to the step
            assert!((p[0] + t - e).abs() < 1e-12, "edge {e}: {}", p[0] + t);
        }
    }

    #[test]
    fn the_profile_integral_matches_a_fine_trapezoid_of_the_bilinear_image() {
        // a fixed pseudo-random 12x12 image, random points and directions
        let value = |x: i64, y: i64| (((x * 7919 + y * 104729) % 97) as f64) * 2.0;
        let cell = |i: i64, j: i64| {
            [
                value(i, j),
                value(i + 1, j),
                value(i, j + 1),
                value(i + 1, j + 1),
            ]
        };
        let bilinear = |x: f64, y: f64| {
            let (i, j) = (x.floor(), y.floor());
            let (fx, fy) = (x - i, y - j);
            let [a, b, c, d] = cell(i as i64, j as i64);
            (a * (1.0 - fx) + b * fx) * (1.0 - fy) + (c * (1.0 - fx) + d * fx) * fy
        };
        let mut rng = crate::test_rng::Lcg::new(99);
        let mut next = || rng.unit();
        for _ in 0..200 {
            let p = [4.0 + 4.0 * next(), 4.0 + 4.0 * next()];
            let angle = std::f64::consts::TAU * next();
            let n = [angle.cos(), angle.sin()];
            let (dark, bright) = (10.0, 190.0);
            let exact = profile_offset(p, n, dark, bright, cell);
            let steps = 20000;
            let h = 2.0 * PROFILE_HALF / steps as f64;
            let a = |k: usize| {
                let t = -PROFILE_HALF + k as f64 * h;
                (bilinear(p[0] + t * n[0], p[1] + t * n[1]) - bright) / (dark - bright)
            };
            let trapezoid: f64 =
                (0..steps).map(|k| 0.5 * (a(k) + a(k + 1)) * h).sum::<f64>() - PROFILE_HALF;
            assert!(
                (exact - trapezoid).abs() < 1e-6,
                "{p:?} {n:?}: {exact} vs {trapezoid}"
            );
        }
    }

    #[test]
    fn bad_images_are_the_documented_errors() {
        let (w, h) = (80, 60);
        let o = ExtractOptions::default();
        let flat = vec![128u8; w * h];
        let view = ImageView::contiguous(&flat, w, h).unwrap();
        assert!(matches!(
            extract_outline(view, &o),
            Err(ImageError::NoContour(_))
        ));
        let a = blob(20.0, 30.0, 12.0, 200);
        let b: Vec<Point2> = a.iter().map(|p| [p[0] + 40.0, p[1]]).collect();
        let two = render_polygons(&[&a, &b], w, h, &RenderOptions::default(), None).unwrap();
        let view = ImageView::contiguous(&two, w, h).unwrap();
        assert!(matches!(
            extract_outline(view, &o),
            Err(ImageError::Ambiguous(_))
        ));
        let cut = render_polygons(
            &[&blob(5.0, 30.0, 12.0, 200)],
            w,
            h,
            &RenderOptions::default(),
            None,
        )
        .unwrap();
        let view = ImageView::contiguous(&cut, w, h).unwrap();
        assert!(matches!(
            extract_outline(view, &o),
            Err(ImageError::BorderContact(_))
        ));
        let nan = vec![f32::NAN; w * h];
        let view = ImageView::contiguous(&nan, w, h).unwrap();
        assert!(matches!(
            extract_outline(view, &o),
            Err(ImageError::Invalid { .. })
        ));
        let tiny = vec![0u8; 4];
        let view = ImageView::contiguous(&tiny, 2, 2).unwrap();
        assert!(matches!(
            extract_outline(view, &o),
            Err(ImageError::Invalid { .. })
        ));
        let bad = ExtractOptions {
            spacing: Some(0.0),
            ..Default::default()
        };
        let view = ImageView::contiguous(&two, w, h).unwrap();
        assert!(matches!(
            extract_outline(view, &bad),
            Err(ImageError::Invalid {
                name: "spacing",
                ..
            })
        ));
    }
}
