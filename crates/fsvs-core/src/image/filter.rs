//! The separable Gaussian blur shared by rendering and extraction.
//!
//! The kernel is OpenCV's for float images (`cv::getGaussianKernel` with
//! `ksize = round(8σ + 1) | 1`): `g_i ∝ exp(−i²/(2σ²))`, `|i| ≤ ksize/2`, normalized
//! to a sum of 1. Borders replicate the edge samples (`BORDER_REPLICATE`).

use super::{ImageError, ImageView, Sample};
use crate::interrupt::Interrupted;

/// Largest accepted blur, pixels: beyond it a kernel of 8000 taps is mostly border.
pub const MAX_SIGMA: f64 = 1000.0;

/// The normalized kernel `g` (length `2r + 1`, `r = round(8σ + 1) | 1) / 2`) of a
/// Gaussian of `sigma` pixels; `sigma` in `(0, MAX_SIGMA]`.
pub fn gaussian_kernel(sigma: f64, name: &'static str) -> Result<Vec<f32>, ImageError> {
    if !(sigma > 0.0 && sigma <= MAX_SIGMA) {
        return Err(ImageError::invalid(
            name,
            format!("expected a blur in (0, {MAX_SIGMA}] pixels, got {sigma}"),
        ));
    }
    let size = ((8.0 * sigma + 1.0).round() as usize) | 1;
    let r = size / 2;
    let scale = -0.5 / (sigma * sigma);
    let mut g: Vec<f64> = (0..size)
        .map(|i| {
            let x = i as f64 - r as f64;
            (scale * x * x).exp()
        })
        .collect();
    let sum: f64 = g.iter().sum();
    g.iter_mut().for_each(|v| *v /= sum);
    Ok(g.into_iter().map(|v| v as f32).collect())
}

/// Blurs the rectangle `x0..x1 × y0..y1` of `src` into the same rectangle of `dst`
/// (contiguous, `src.width() × src.height()`), reading `src` with replicated borders.
///
/// `scratch` holds the horizontal pass (resized as needed, reused between calls).
#[allow(clippy::too_many_arguments)]
pub fn blur_region<T: Sample>(
    src: ImageView<'_, T>,
    kernel: &[f32],
    rect: [usize; 4],
    scratch: &mut Vec<f32>,
    dst: &mut [f32],
) -> Result<(), Interrupted> {
    let [x0, y0, x1, y1] = rect;
    let (w, h) = (src.width(), src.height());
    if x1 <= x0 || y1 <= y0 || dst.len() < w * h {
        return Ok(());
    }
    let r = kernel.len() / 2;
    // Horizontal pass over the rows that the vertical pass reads: each row copied
    // with `r` replicated samples on either side, then one multiply-add pass per tap
    // (the taps in the same order as a direct sum: the same result, vectorized).
    let ry0 = y0.saturating_sub(r);
    let ry1 = (y1 + r).min(h);
    let cw = x1 - x0;
    scratch.clear();
    scratch.resize(cw * (ry1 - ry0) + cw + 2 * r, 0.0);
    let (rows, pad) = scratch.split_at_mut(cw * (ry1 - ry0));
    for (k, y) in (ry0..ry1).enumerate() {
        // a row costs `cw × taps`: up to seconds in all for a wide blur of a large image
        crate::interrupt::poll()?;
        let row = src.row(y);
        for (i, p) in pad.iter_mut().enumerate() {
            // sample x0 − r + i, replicated at the image border
            let x = (x0 + i).saturating_sub(r).min(w - 1);
            *p = row[x].to_f32();
        }
        let out = &mut rows[k * cw..(k + 1) * cw];
        out.iter_mut().for_each(|v| *v = 0.0);
        for (i, g) in kernel.iter().enumerate() {
            for (o, v) in out.iter_mut().zip(&pad[i..i + cw]) {
                *o += g * v;
            }
        }
    }
    let scratch: &[f32] = rows;
    // Vertical pass, rows clamped into ry0..ry1 (= replicated borders).
    for y in y0..y1 {
        crate::interrupt::poll()?;
        let out = &mut dst[y * w + x0..y * w + x1];
        out.iter_mut().for_each(|v| *v = 0.0);
        for (i, g) in kernel.iter().enumerate() {
            let yi = (y + i).saturating_sub(r).min(h - 1).clamp(ry0, ry1 - 1) - ry0;
            let line = &scratch[yi * cw..(yi + 1) * cw];
            for (o, v) in out.iter_mut().zip(line) {
                *o += g * v;
            }
        }
    }
    Ok(())
}

/// The whole image blurred by a Gaussian of `sigma` pixels (replicated borders),
/// as a contiguous `height × width` buffer.
pub fn gaussian_blur<T: Sample>(
    src: ImageView<'_, T>,
    sigma: f64,
    name: &'static str,
) -> Result<Vec<f32>, ImageError> {
    let kernel = gaussian_kernel(sigma, name)?;
    let (w, h) = (src.width(), src.height());
    let mut dst = vec![0.0f32; w * h];
    let mut scratch = Vec::new();
    blur_region(src, &kernel, [0, 0, w, h], &mut scratch, &mut dst)?;
    Ok(dst)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;

    #[test]
    fn kernel_matches_opencv_sizes_and_sums_to_one() {
        for (sigma, size) in [(0.5, 5), (1.0, 9), (2.0, 17), (1.3, 11)] {
            let k = gaussian_kernel(sigma, "s").unwrap();
            assert_eq!(k.len(), size, "sigma {sigma}");
            let s: f32 = k.iter().sum();
            assert!((s - 1.0).abs() < 1e-6);
        }
        assert!(gaussian_kernel(0.0, "s").is_err());
        assert!(gaussian_kernel(f64::NAN, "s").is_err());
        assert!(gaussian_kernel(1e6, "s").is_err());
    }

    #[test]
    fn blur_matches_a_direct_convolution_with_replicated_borders() {
        let (w, h) = (13usize, 9usize);
        let data: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 23) as f32).collect();
        let img = ImageView::contiguous(&data, w, h).unwrap();
        let sigma = 1.2;
        let out = gaussian_blur(img, sigma, "s").unwrap();
        let k = gaussian_kernel(sigma, "s").unwrap();
        let r = k.len() as i64 / 2;
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let mut acc = 0.0f64;
                for (j, gy) in k.iter().enumerate() {
                    for (i, gx) in k.iter().enumerate() {
                        let yy = (y + j as i64 - r).clamp(0, h as i64 - 1) as usize;
                        let xx = (x + i as i64 - r).clamp(0, w as i64 - 1) as usize;
                        acc += f64::from(*gy) * f64::from(*gx) * f64::from(data[yy * w + xx]);
                    }
                }
                let got = f64::from(out[y as usize * w + x as usize]);
                assert!((got - acc).abs() < 1e-4, "({x}, {y}): {got} vs {acc}");
            }
        }
    }
}
