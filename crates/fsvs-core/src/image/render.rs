//! Anti-aliased rendering of filled polygons by exact area coverage.
//!
//! A pixel's grey level is `background + (foreground − background)·c`, where `c`
//! is the fraction of the pixel's unit square (`[i − ½, i + ½] × [j − ½, j + ½]`
//! for the pixel centred at `(i, j)`, docs/conventions.md) that the polygon covers,
//! computed exactly: each edge adds its signed trapezoid areas to an accumulation
//! row (the scheme of font rasterizers), a running sum along the row turns them
//! into the signed covered area, and `c = min(|area|, 1)`. Several polygons are
//! united by the per-pixel maximum of their coverages (exact for disjoint
//! polygons). The coverage is then optionally blurred (a Gaussian of `blur_sigma`
//! pixels, replicated borders, [`super::filter`]), noise `σ·n` is added from a
//! caller's buffer of standard normal draws (so that the random stream is the
//! caller's), and the result is rounded half to even and clipped to `0..=255`.
//!
//! The cost is that of the polygons' bounding boxes (plus the blur's margin) and
//! one pass over the image, independent of any supersampling factor.

use super::filter::{blur_region, gaussian_kernel, MAX_SIGMA};
use super::{ImageError, ImageView};
use crate::Point2;

/// Largest image rendered, pixels (`width·height`).
pub const MAX_PIXELS: usize = 1 << 28;

/// Largest vertex coordinate accepted, pixels.
pub const MAX_COORDINATE: f64 = 1e6;

/// The peak working set of [`Renderer::render_image`] per pixel (bytes).
const RENDER_BYTES_PER_PIXEL: usize = 16;

/// Options of [`Renderer::render`]; `RenderOptions { blur_sigma: 1.0, ..Default::default() }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Grey level inside the polygons.
    pub foreground: f64,
    /// Grey level outside.
    pub background: f64,
    /// Gaussian blur after the coverage, pixels (0: none).
    pub blur_sigma: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            foreground: 50.0,
            background: 200.0,
            blur_sigma: 0.0,
        }
    }
}

/// Additive noise: `sigma` grey levels times one standard normal draw per pixel
/// (`draws`, row-major, `width·height` values).
#[derive(Debug, Clone, Copy)]
pub struct Noise<'a> {
    /// The standard normal draws.
    pub draws: &'a [f32],
    /// The standard deviation, grey levels.
    pub sigma: f64,
}

/// Reusable buffers of the renderer.
#[derive(Debug, Default)]
pub struct Renderer {
    coverage: Vec<f32>,
    accumulation: Vec<f64>,
    blurred: Vec<f32>,
    scratch: Vec<f32>,
}

/// A pixel rectangle `x0..x1 × y0..y1`.
type Rect = [usize; 4];

fn check_size(width: usize, height: usize) -> Result<(), ImageError> {
    if width == 0 || height == 0 {
        return Err(ImageError::Render {
            name: "size",
            reason: format!("expected a positive image size, got {width}x{height}"),
        });
    }
    if width.checked_mul(height).is_none_or(|n| n > MAX_PIXELS) {
        return Err(ImageError::Render {
            name: "size",
            reason: format!("expected at most {MAX_PIXELS} pixels, got {width}x{height}"),
        });
    }
    Ok(())
}

fn check_polygons(polygons: &[&[Point2]]) -> Result<(), ImageError> {
    for (k, poly) in polygons.iter().enumerate() {
        if poly.len() < 3 {
            return Err(ImageError::Render {
                name: "polygons",
                reason: format!(
                    "polygon {k}: expected at least 3 vertices, got {}",
                    poly.len()
                ),
            });
        }
        if let Some(i) = poly
            .iter()
            .position(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(ImageError::Render {
                name: "polygons",
                reason: format!("polygon {k}: vertex {i} is not finite"),
            });
        }
        if let Some(i) = poly
            .iter()
            .position(|p| p[0].abs() > MAX_COORDINATE || p[1].abs() > MAX_COORDINATE)
        {
            return Err(ImageError::Render {
                name: "polygons",
                reason: format!(
                    "polygon {k}: vertex {i} is more than {MAX_COORDINATE:e} pixels away"
                ),
            });
        }
    }
    Ok(())
}

fn check_options(o: &RenderOptions) -> Result<(), ImageError> {
    for (name, v) in [("foreground", o.foreground), ("background", o.background)] {
        if !(v.is_finite() && v.abs() <= 1e9) {
            return Err(ImageError::Render {
                name,
                reason: format!("expected a finite grey level, got {v}"),
            });
        }
    }
    if !(o.blur_sigma.is_finite() && (0.0..=MAX_SIGMA).contains(&o.blur_sigma)) {
        return Err(ImageError::Render {
            name: "blur_sigma",
            reason: format!(
                "expected blur_sigma in [0, {MAX_SIGMA}] (pixels), got {}",
                o.blur_sigma
            ),
        });
    }
    Ok(())
}

impl Renderer {
    /// A renderer (buffers grow on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// The coverage `c ∈ [0, 1]` of the union of `polygons` (pixel vertices
    /// `[u, v]`, any orientation, non-zero winding) over a `width × height` image,
    /// row-major.
    pub fn coverage(
        &mut self,
        polygons: &[&[Point2]],
        width: usize,
        height: usize,
    ) -> Result<&[f32], ImageError> {
        check_size(width, height)?;
        check_polygons(polygons)?;
        self.fill_coverage(polygons, width, height);
        Ok(&self.coverage)
    }

    /// Renders `polygons` into `out` (`width·height` grey levels, row-major).
    ///
    /// Errors ([`ImageError::Render`], naming the argument): an empty or too large
    /// image, a polygon with fewer than 3 vertices, a non-finite vertex or one more
    /// than [`MAX_COORDINATE`] pixels away, non-finite grey levels, a blur outside
    /// `[0, MAX_SIGMA]`, a noise buffer of the wrong length or a negative noise.
    pub fn render(
        &mut self,
        polygons: &[&[Point2]],
        width: usize,
        height: usize,
        options: &RenderOptions,
        noise: Option<Noise<'_>>,
        out: &mut [u8],
    ) -> Result<(), ImageError> {
        check_size(width, height)?;
        check_polygons(polygons)?;
        check_options(options)?;
        let n = width * height;
        if out.len() != n {
            return Err(ImageError::Render {
                name: "out",
                reason: format!("expected {n} pixels, got {}", out.len()),
            });
        }
        if let Some(noise) = noise {
            if noise.draws.len() != n {
                return Err(ImageError::Render {
                    name: "noise",
                    reason: format!(
                        "expected {height}x{width} draws, got {} values",
                        noise.draws.len()
                    ),
                });
            }
            if !(noise.sigma.is_finite() && noise.sigma >= 0.0) {
                return Err(ImageError::Render {
                    name: "noise_sigma",
                    reason: format!("expected noise >= 0 (grey levels), got {}", noise.sigma),
                });
            }
        }
        let touched = self.fill_coverage(polygons, width, height);
        let bg = options.background as f32;
        let scale = (options.foreground - options.background) as f32;
        let grey = |c: f32| bg + scale * c;
        let mut field = std::mem::take(&mut self.coverage);
        // `active`: the pixels that can differ from the background.
        let mut active = touched;
        let mut blurred = false;
        if let (Some([x0, y0, x1, y1]), true) = (touched, options.blur_sigma > 0.0) {
            // The blur reads grey levels around the box: the whole grey image.
            for v in field.iter_mut() {
                *v = grey(*v);
            }
            let kernel = gaussian_kernel(options.blur_sigma, "blur_sigma")?;
            let r = kernel.len() / 2;
            // Outside the polygons' box grown by the kernel radius the blurred image
            // is the background: blur only the grown box.
            let rect = [
                x0.saturating_sub(r),
                y0.saturating_sub(r),
                (x1 + r).min(width),
                (y1 + r).min(height),
            ];
            self.blurred.clear();
            self.blurred.resize(n, bg);
            let view = ImageView::contiguous(&field, width, height)?;
            blur_region(view, &kernel, rect, &mut self.scratch, &mut self.blurred)?;
            std::mem::swap(&mut field, &mut self.blurred);
            active = Some(rect);
            blurred = true;
        }
        // `field`: grey levels when blurred, else coverages (0 outside `touched`),
        // turned into grey levels only where they are written.
        let level = |v: f32| if blurred { v } else { grey(v) };
        match (noise, active) {
            (Some(noise), _) if noise.sigma > 0.0 => {
                let s = noise.sigma as f32;
                for ((o, v), d) in out.iter_mut().zip(&field).zip(noise.draws) {
                    *o = to_u8(level(*v) + s * d);
                }
            }
            (_, Some([x0, y0, x1, y1])) => {
                out.fill(to_u8(bg));
                for y in y0..y1 {
                    let row = y * width;
                    for (o, v) in out[row + x0..row + x1]
                        .iter_mut()
                        .zip(&field[row + x0..row + x1])
                    {
                        *o = to_u8(level(*v));
                    }
                }
            }
            (_, None) => out.fill(to_u8(bg)),
        }
        self.coverage = field;
        Ok(())
    }

    /// [`Self::render`] into a new `width·height` buffer (allocated once the size is
    /// known to be valid).
    pub fn render_image(
        &mut self,
        polygons: &[&[Point2]],
        width: usize,
        height: usize,
        options: &RenderOptions,
        noise: Option<Noise<'_>>,
    ) -> Result<Vec<u8>, ImageError> {
        check_size(width, height)?;
        // the output, the coverage and, with a blur, its two buffers (measured at
        // 12 bytes per pixel with a blur by `tests/memory_budget.rs`)
        crate::memory::reserve(
            "size",
            (width * height).saturating_mul(RENDER_BYTES_PER_PIXEL),
        )?;
        let mut out = crate::memory::try_vec(width * height, 0u8, "size")?;
        self.render(polygons, width, height, options, noise, &mut out)?;
        Ok(out)
    }

    /// Fills `self.coverage` (`width·height`) with the union's coverage; returns the
    /// pixel box of the polygons inside the image (`None`: all outside).
    fn fill_coverage(
        &mut self,
        polygons: &[&[Point2]],
        width: usize,
        height: usize,
    ) -> Option<Rect> {
        self.coverage.clear();
        self.coverage.resize(width * height, 0.0);
        let mut touched: Option<Rect> = None;
        for poly in polygons {
            let Some(rect) = window(poly, width, height) else {
                continue;
            };
            self.accumulate(poly, rect);
            let [x0, y0, x1, y1] = rect;
            let cw = x1 - x0 + 2;
            for y in y0..y1 {
                let acc = &self.accumulation[(y - y0) * cw..(y - y0 + 1) * cw];
                let row = &mut self.coverage[y * width + x0..y * width + x1];
                let mut sum = 0.0f64;
                for (c, a) in row.iter_mut().zip(acc) {
                    sum += a;
                    let v = sum.abs().min(1.0) as f32;
                    if v > *c {
                        *c = v;
                    }
                }
            }
            touched = Some(match touched {
                None => rect,
                Some([a, b, c, d]) => [a.min(x0), b.min(y0), c.max(x1), d.max(y1)],
            });
        }
        touched
    }

    /// The signed-area accumulation of `poly` over the window `rect`: row `y` of the
    /// window holds `x1 − x0 + 2` cells whose running sum is the signed area of the
    /// polygon inside each pixel of that row.
    fn accumulate(&mut self, poly: &[Point2], rect: Rect) {
        let [x0, y0, x1, y1] = rect;
        let cw = x1 - x0 + 2;
        let rows = y1 - y0;
        self.accumulation.clear();
        self.accumulation.resize(cw * rows, 0.0);
        // Window coordinates: pixel (x0 + i, y0 + j) is the square [i, i+1] × [j, j+1].
        // The path is clamped pointwise to x in [0, x1 − x0] (each edge split where it
        // leaves the window): the winding number at every point of the window is
        // unchanged (a crossing left of the window stays left of it).
        let wmax = (x1 - x0) as f64;
        let to_window =
            |p: &Point2| -> (f64, f64) { (p[0] + 0.5 - x0 as f64, p[1] + 0.5 - y0 as f64) };
        let n = poly.len();
        for i in 0..n {
            let a = to_window(&poly[i]);
            let b = to_window(&poly[(i + 1) % n]);
            // the parameters where the edge crosses x = 0 and x = wmax, in order
            let mut cuts = [0.0, 1.0, 1.0, 1.0];
            let mut count = 1;
            if a.0 != b.0 {
                for bound in [0.0, wmax] {
                    let t = (bound - a.0) / (b.0 - a.0);
                    if t > 0.0 && t < 1.0 {
                        cuts[count] = t;
                        count += 1;
                    }
                }
            }
            cuts[count] = 1.0;
            cuts[1..count].sort_by(f64::total_cmp);
            let at = |t: f64| -> (f64, f64) {
                if t >= 1.0 {
                    b
                } else {
                    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                }
            };
            for k in 0..count {
                let (p, q) = (at(cuts[k]), at(cuts[k + 1]));
                let clamp = |v: (f64, f64)| (v.0.clamp(0.0, wmax), v.1);
                line(&mut self.accumulation, cw, rows, clamp(p), clamp(q));
            }
        }
    }
}

/// The pixel box `x0..x1 × y0..y1` of `poly` inside the image, or `None`.
fn window(poly: &[Point2], width: usize, height: usize) -> Option<Rect> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in poly {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // Pixel i covers [i − ½, i + ½].
    let first = |v: f64| (v + 0.5).floor().max(0.0);
    let last = |v: f64, n: usize| ((v + 0.5).floor() + 1.0).min(n as f64);
    let (x0, y0) = (first(lo[0]), first(lo[1]));
    let (x1, y1) = (last(hi[0], width), last(hi[1], height));
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    Some([x0 as usize, y0 as usize, x1 as usize, y1 as usize])
}

/// Adds the signed area left of the edge `a → b` (window coordinates, `x` in
/// `[0, cw − 2]`) to the accumulation rows: in each row the edge crosses, the
/// area of the pixel strip to the right of the edge goes to the cells such that
/// the running sum along the row gives, in every pixel, `dir·(covered height)`
/// right of the edge and the exact trapezoid inside the pixels it passes.
fn line(acc: &mut [f64], cw: usize, rows: usize, a: (f64, f64), b: (f64, f64)) {
    if a.1 == b.1 {
        return;
    }
    let (dir, p0, p1) = if a.1 < b.1 { (1.0, a, b) } else { (-1.0, b, a) };
    let dxdy = (p1.0 - p0.0) / (p1.1 - p0.1);
    let ystart = p0.1.max(0.0);
    let yend = p1.1.min(rows as f64);
    if ystart >= yend {
        return;
    }
    let xmax = (cw - 2) as f64;
    let mut x = (p0.0 + (ystart - p0.1) * dxdy).clamp(0.0, xmax);
    let first = ystart.floor() as usize;
    let last = (yend.ceil() as usize).min(rows);
    for y in first..last {
        let top = (y as f64).max(ystart);
        let bottom = ((y + 1) as f64).min(yend);
        let dy = bottom - top;
        if dy <= 0.0 {
            continue;
        }
        let xnext = (x + dxdy * dy).clamp(0.0, xmax);
        let d = dy * dir;
        let row = &mut acc[y * cw..(y + 1) * cw];
        let (xa, xb) = if x < xnext { (x, xnext) } else { (xnext, x) };
        let xa_floor = xa.floor();
        let ia = xa_floor as usize;
        let ib = xb.ceil() as usize;
        if ib <= ia + 1 {
            // Within one pixel column: the trapezoid's width right of the edge.
            let xm = 0.5 * (x + xnext) - xa_floor;
            row[ia] += d * (1.0 - xm);
            row[ia + 1] += d * xm;
        } else {
            // Across several columns: the area right of the edge in each column, by
            // the triangle / parallelogram split of the edge's x-extent.
            let s = 1.0 / (xb - xa);
            let fa = xa - xa_floor;
            let a0 = 0.5 * s * (1.0 - fa) * (1.0 - fa);
            let fb = xb - (ib as f64) + 1.0;
            let am = 0.5 * s * fb * fb;
            row[ia] += d * a0;
            if ib == ia + 2 {
                row[ia + 1] += d * (1.0 - a0 - am);
            } else {
                let a1 = s * (1.5 - fa);
                row[ia + 1] += d * (a1 - a0);
                for cell in &mut row[ia + 2..ib - 1] {
                    *cell += d * s;
                }
                let a2 = a1 + (ib - ia - 3) as f64 * s;
                row[ib - 1] += d * (1.0 - a2 - am);
            }
            row[ib] += d * am;
        }
        x = xnext;
    }
}

/// Rounds half to even and clips to `0..=255` (NaN: 0).
///
/// `(c + 2²³) − 2²³` rounds `c ∈ [0, 2²³)` to the nearest integer, ties to even, in
/// the default rounding mode: the same as `round_ties_even` after the clip, without
/// the library call that `round_ties_even` is on x86-64 without SSE4.1.
/// The low byte of `c + 2²³`'s bits is then the integer (the spacing of floats in
/// `[2²³, 2²⁴)` is 1): no float-to-integer conversion, so the loop vectorizes.
#[inline(always)]
#[allow(clippy::manual_clamp)] // `clamp` keeps NaN; `max` maps it to 0
fn to_u8(v: f32) -> u8 {
    const MAGIC: f32 = 8_388_608.0; // 2²³
    let c = v.max(0.0).min(255.0); // NaN → 0 (`max` ignores NaN)
    ((c + MAGIC).to_bits() & 0xff) as u8
}

/// [`Renderer::render_image`] with a fresh renderer.
pub fn render_polygons(
    polygons: &[&[Point2]],
    width: usize,
    height: usize,
    options: &RenderOptions,
    noise: Option<Noise<'_>>,
) -> Result<Vec<u8>, ImageError> {
    Renderer::new().render_image(polygons, width, height, options, noise)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;

    /// Area of the intersection of a convex polygon (counter-clockwise or not) and
    /// an axis-aligned square, by Sutherland–Hodgman clipping.
    fn clipped_area(poly: &[Point2], x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        let mut pts: Vec<Point2> = poly.to_vec();
        let planes: [(usize, f64, bool); 4] =
            [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)];
        for (axis, bound, keep_above) in planes {
            let inside = |p: &Point2| {
                if keep_above {
                    p[axis] >= bound
                } else {
                    p[axis] <= bound
                }
            };
            let mut next = Vec::new();
            for i in 0..pts.len() {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                let (ia, ib) = (inside(&a), inside(&b));
                if ia {
                    next.push(a);
                }
                if ia != ib {
                    let t = (bound - a[axis]) / (b[axis] - a[axis]);
                    next.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                }
            }
            pts = next;
            if pts.is_empty() {
                return 0.0;
            }
        }
        let n = pts.len();
        0.5 * (0..n)
            .map(|i| pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1])
            .sum::<f64>()
            .abs()
    }

    #[test]
    fn coverage_of_convex_polygons_is_the_exact_clipped_area() {
        let (w, h) = (24usize, 19usize);
        let polys: Vec<Vec<Point2>> = vec![
            vec![[3.3, 2.7], [17.9, 4.1], [12.2, 15.6]],
            (0..7)
                .map(|k| {
                    let t = -(k as f64) * std::f64::consts::TAU / 7.0; // clockwise
                    [11.37 + 8.1 * t.cos(), 9.21 + 6.3 * t.sin()]
                })
                .collect(),
            // partly outside the image on every side
            vec![[-4.2, -3.1], [30.5, -2.2], [29.0, 25.0], [-3.0, 22.7]],
        ];
        let mut r = Renderer::new();
        for poly in &polys {
            let cov = r.coverage(&[poly.as_slice()], w, h).unwrap().to_vec();
            for y in 0..h {
                for x in 0..w {
                    let (cx, cy) = (x as f64, y as f64);
                    let want = clipped_area(poly, cx - 0.5, cy - 0.5, cx + 0.5, cy + 0.5);
                    let got = f64::from(cov[y * w + x]);
                    assert!((got - want).abs() < 1e-6, "({x}, {y}): {got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn total_coverage_is_the_polygon_area_and_union_is_the_maximum() {
        let a: Vec<Point2> = vec![[2.2, 2.4], [9.7, 3.1], [6.0, 9.9]];
        let b: Vec<Point2> = vec![[12.5, 1.5], [18.25, 2.0], [17.0, 8.0], [13.1, 7.3]];
        let (w, h) = (20, 12);
        let mut r = Renderer::new();
        let ca = r.coverage(&[&a], w, h).unwrap().to_vec();
        let cb = r.coverage(&[&b], w, h).unwrap().to_vec();
        let cu = r.coverage(&[&a, &b], w, h).unwrap().to_vec();
        let area = |p: &[Point2]| clipped_area(p, -1e3, -1e3, 1e3, 1e3);
        let sa: f64 = ca.iter().map(|&v| f64::from(v)).sum();
        let sb: f64 = cb.iter().map(|&v| f64::from(v)).sum();
        assert!((sa - area(&a)).abs() < 1e-4);
        assert!((sb - area(&b)).abs() < 1e-4);
        for i in 0..w * h {
            assert_eq!(cu[i], ca[i].max(cb[i]));
        }
    }

    #[test]
    fn render_matches_the_formula_with_blur_and_noise() {
        let poly: Vec<Point2> = vec![[4.3, 3.2], [20.8, 5.1], [15.5, 14.9], [6.1, 12.2]];
        let (w, h) = (26, 18);
        let mut r = Renderer::new();
        let cov = r.coverage(&[&poly], w, h).unwrap().to_vec();
        let draws: Vec<f32> = (0..w * h)
            .map(|i| ((i * 7919) % 13) as f32 / 6.0 - 1.0)
            .collect();
        let opts = RenderOptions::default();
        let mut out = vec![0u8; w * h];
        r.render(
            &[&poly],
            w,
            h,
            &opts,
            Some(Noise {
                draws: &draws,
                sigma: 3.0,
            }),
            &mut out,
        )
        .unwrap();
        for i in 0..w * h {
            let v = 200.0f32 + (50.0f32 - 200.0) * cov[i] + 3.0 * draws[i];
            assert_eq!(out[i], v.round_ties_even().clamp(0.0, 255.0) as u8);
        }
        // blur: the blurred grey image of the whole frame, rounded
        let opts = RenderOptions {
            blur_sigma: 1.5,
            ..Default::default()
        };
        r.render(&[&poly], w, h, &opts, None, &mut out).unwrap();
        let grey: Vec<f32> = cov.iter().map(|c| 200.0 + (50.0 - 200.0) * c).collect();
        let full = super::super::filter::gaussian_blur(
            ImageView::contiguous(&grey, w, h).unwrap(),
            1.5,
            "s",
        )
        .unwrap();
        for i in 0..w * h {
            let want = full[i].round_ties_even();
            assert!(
                (f32::from(out[i]) - want).abs() <= 1.0,
                "{i}: {} vs {want}",
                out[i]
            );
        }
    }

    #[test]
    fn bad_input_is_a_render_error_naming_the_argument() {
        let tri: Vec<Point2> = vec![[1.0, 1.0], [5.0, 1.0], [3.0, 4.0]];
        let o = RenderOptions::default();
        let name = |e: ImageError| match e {
            ImageError::Render { name, .. } => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            name(render_polygons(&[&tri], 0, 5, &o, None).unwrap_err()),
            "size"
        );
        assert_eq!(
            name(render_polygons(&[&tri], 1 << 15, 1 << 14, &o, None).unwrap_err()),
            "size"
        );
        assert_eq!(
            name(render_polygons(&[&tri[..2]], 8, 8, &o, None).unwrap_err()),
            "polygons"
        );
        let bad = vec![[1.0, f64::NAN], [5.0, 1.0], [3.0, 4.0]];
        assert_eq!(
            name(render_polygons(&[&bad], 8, 8, &o, None).unwrap_err()),
            "polygons"
        );
        let far = vec![[1.0, 2e6], [5.0, 1.0], [3.0, 4.0]];
        assert_eq!(
            name(render_polygons(&[&far], 8, 8, &o, None).unwrap_err()),
            "polygons"
        );
        let blur = RenderOptions {
            blur_sigma: -1.0,
            ..o
        };
        assert_eq!(
            name(render_polygons(&[&tri], 8, 8, &blur, None).unwrap_err()),
            "blur_sigma"
        );
        let draws = vec![0.0f32; 10];
        let noise = Some(Noise {
            draws: &draws,
            sigma: 1.0,
        });
        assert_eq!(
            name(render_polygons(&[&tri], 8, 8, &o, noise).unwrap_err()),
            "noise"
        );
        // a polygon entirely outside gives the background
        let out = render_polygons(
            &[&[[-9.0, -9.0], [-5.0, -9.0], [-7.0, -4.0]][..]],
            8,
            8,
            &o,
            None,
        )
        .unwrap();
        assert!(out.iter().all(|&v| v == 200));
    }
}
