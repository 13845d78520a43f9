//! The grey levels of a two-level image: Otsu's split, then the medians of the two
//! classes (the dark and the bright level) and their mean (the mid-level).
//!
//! Otsu's threshold `t` maximizes the between-class variance
//! `σ_B²(t) = q₁(t)·q₂(t)·(μ₁(t) − μ₂(t))²` over a 256-bin histogram (the first
//! maximum, as OpenCV's `THRESH_OTSU`). When every sample lies in `0..=255` the bins
//! are the rounded grey levels (the exact OpenCV split of a `uint8` image); otherwise
//! (a `uint16` image, floats beyond 255) the 256 bins span `[min, max]`. The class
//! medians are exact for integer images (a histogram of every value) and, for float
//! images (pre-smoothed), read from a 4096-bin histogram of `[min, max]` with linear
//! interpolation inside the bin (within `(max − min)/8192` grey levels).

use super::{ImageError, ImageView, Sample};

/// The levels of an image, grey levels of the input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levels {
    /// The mid-level `(dark + bright)/2` (or the level given).
    pub threshold: f64,
    /// Median of the dark class.
    pub dark: f64,
    /// Median of the bright class.
    pub bright: f64,
}

/// Number of bins of the float histogram from which the medians are read.
const FINE_BINS: usize = 4096;

/// The index of Otsu's split of a 256-bin histogram (OpenCV's loop: the first maximum
/// of `q₁q₂(μ₁ − μ₂)²`, bins with a class weight below `f32::EPSILON` skipped).
pub fn otsu_bin(histogram: &[u64; 256]) -> usize {
    let total: u64 = histogram.iter().sum();
    if total == 0 {
        return 0;
    }
    let scale = 1.0 / total as f64;
    let mu: f64 = histogram
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum::<f64>()
        * scale;
    let (mut q1, mut mu1) = (0.0f64, 0.0f64);
    let (mut best, mut best_sigma) = (0usize, 0.0f64);
    let eps = f64::from(f32::EPSILON);
    for (i, &c) in histogram.iter().enumerate() {
        let p = c as f64 * scale;
        mu1 *= q1;
        q1 += p;
        let q2 = 1.0 - q1;
        if q1.min(q2) < eps || q1.max(q2) > 1.0 - eps {
            continue;
        }
        mu1 = (mu1 + i as f64 * p) / q1;
        let mu2 = (mu - q1 * mu1) / q2;
        let sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
        if sigma > best_sigma {
            best_sigma = sigma;
            best = i;
        }
    }
    best
}

/// Median of the values counted in `counts[lo..hi]`, where bin `b` holds the value
/// `value(b)` (exact; the mean of the two middle values for an even count).
fn median_exact(counts: &[u32], lo: usize, hi: usize, value: impl Fn(usize) -> f64) -> Option<f64> {
    let n: u64 = counts[lo..hi].iter().map(|&c| u64::from(c)).sum();
    if n == 0 {
        return None;
    }
    let order = |k: u64| {
        let mut seen = 0u64;
        for (b, &c) in counts.iter().enumerate().take(hi).skip(lo) {
            seen += u64::from(c);
            if seen > k {
                return value(b);
            }
        }
        value(hi - 1)
    };
    Some(0.5 * (order((n - 1) / 2) + order(n / 2)))
}

/// Median of the values of fine bins `lo..hi` (bin `b` spans `[m + b·w, m + (b+1)·w)`),
/// linear inside the bin.
fn median_fine(counts: &[u32], lo: usize, hi: usize, min: f64, width: f64) -> Option<f64> {
    let n: f64 = counts[lo..hi].iter().map(|&c| f64::from(c)).sum();
    if n == 0.0 {
        return None;
    }
    let half = 0.5 * n;
    let mut seen = 0.0;
    for (b, &c) in counts.iter().enumerate().take(hi).skip(lo) {
        let c = f64::from(c);
        if seen + c >= half && c > 0.0 {
            return Some(min + width * (b as f64 + (half - seen) / c));
        }
        seen += c;
    }
    Some(min + width * hi as f64)
}

/// Reusable histograms (no allocation once warm).
#[derive(Debug, Default, Clone)]
pub struct LevelEstimator {
    counts: Vec<u32>,
}

impl LevelEstimator {
    /// An estimator with empty histograms.
    pub fn new() -> Self {
        Self::default()
    }

    /// Otsu's split and the class medians of `image` (`level`: the threshold to use
    /// instead of the mid-level, also used as the split); exact medians for integer
    /// sample types, the fine histogram for floats. Errors:
    /// [`ImageError::NoContour`] for an image with a single class (uniform).
    pub fn estimate<T: Sample>(
        &mut self,
        image: ImageView<'_, T>,
        level: Option<f64>,
    ) -> Result<Levels, ImageError> {
        if T::LEVELS > 0 {
            return self.estimate_integer(image, level);
        }
        // The samples are finite (checked by the caller): plain comparisons.
        let (mut min, mut max) = (f32::INFINITY, f32::NEG_INFINITY);
        for y in 0..image.height() {
            for v in image.row(y) {
                let v = v.to_f32();
                min = if v < min { v } else { min };
                max = if v > max { v } else { max };
            }
        }
        if !(max > min) {
            return Err(uniform());
        }
        let (min, max) = (f64::from(min), f64::from(max));
        // One pass for both histograms: Otsu's (rounded grey levels when they fit in
        // 0..=255, else 256 bins over [min, max]) and the fine one of the medians.
        let grey = min >= -0.5 && max < 255.5;
        let mut otsu = [0u64; 256];
        let bin_scale = 256.0 / (max - min);
        self.counts.clear();
        self.counts.resize(FINE_BINS, 0);
        let width = (max - min) / FINE_BINS as f64;
        let per_level = FINE_BINS as f64 / (max - min);
        for y in 0..image.height() {
            for v in image.row(y) {
                let v = f64::from(v.to_f32());
                let b = if grey {
                    // round half to even by the 2⁵² trick (no library call): v in [−0.5, 255.5)
                    const MAGIC: f64 = 4_503_599_627_370_496.0;
                    (((v.max(0.0) + MAGIC) - MAGIC) as usize).min(255)
                } else {
                    (((v - min) * bin_scale) as usize).min(255)
                };
                otsu[b] += 1;
                let f = (((v - min) * per_level) as usize).min(FINE_BINS - 1);
                self.counts[f] += 1;
            }
        }
        let split = split_level(&otsu, level, grey, min, bin_scale);
        // Medians of the two classes `v <= split` and `v > split`.
        let cut = if split < min {
            0
        } else {
            ((((split - min) * per_level).floor() as usize) + 1).min(FINE_BINS)
        };
        let dark = median_fine(&self.counts, 0, cut, min, width);
        let bright = median_fine(&self.counts, cut, FINE_BINS, min, width);
        finish(dark, bright, level)
    }

    /// [`Self::estimate`] of an integer image from one histogram of every value
    /// (one pass over the image; the same bins, split and medians).
    fn estimate_integer<T: Sample>(
        &mut self,
        image: ImageView<'_, T>,
        level: Option<f64>,
    ) -> Result<Levels, ImageError> {
        self.counts.clear();
        self.counts.resize(T::LEVELS, 0);
        if T::LEVELS <= 256 {
            // four interleaved histograms: no store-to-load stall on runs of one value;
            // a run of 64 or 16 equal samples (most of a rendered image, compared 8
            // at a time) is counted at once
            let mut part = [[0u32; 256]; 4];
            for y in 0..image.height() {
                let row = image.row(y);
                // 64 equal samples at once, else four runs of 16
                let mut wide = row.chunks_exact(64);
                for c in &mut wide {
                    if T::same_value(c) {
                        part[0][c[0].index() & 255] += 64;
                    } else {
                        c.chunks_exact(16).for_each(|c| count16(&mut part, c));
                    }
                }
                let mut chunks = wide.remainder().chunks_exact(16);
                (&mut chunks).for_each(|c| count16(&mut part, c));
                for v in chunks.remainder() {
                    part[0][v.index() & 255] += 1;
                }
            }
            for (b, c) in self.counts.iter_mut().enumerate() {
                *c = part[0][b] + part[1][b] + part[2][b] + part[3][b];
            }
        } else {
            for y in 0..image.height() {
                for v in image.row(y) {
                    if let Some(c) = self.counts.get_mut(v.index()) {
                        *c += 1;
                    }
                }
            }
        }
        let first = self.counts.iter().position(|&c| c > 0);
        let last = self.counts.iter().rposition(|&c| c > 0);
        let (Some(lo), Some(hi)) = (first, last) else {
            return Err(uniform());
        };
        if hi <= lo {
            return Err(uniform());
        }
        let (min, max) = (lo as f64, hi as f64);
        let grey = max < 255.5;
        let mut otsu = [0u64; 256];
        let bin_scale = 256.0 / (max - min);
        for (value, &c) in self.counts.iter().enumerate().take(hi + 1).skip(lo) {
            let b = if grey {
                value
            } else {
                (((value as f64 - min) * bin_scale) as usize).min(255)
            };
            otsu[b] += u64::from(c);
        }
        let split = split_level(&otsu, level, grey, min, bin_scale);
        let size = hi + 1;
        let cut = if split < 0.0 {
            0
        } else {
            ((split.floor() as usize) + 1).min(size)
        };
        let value = |b: usize| b as f64;
        let dark = median_exact(&self.counts[..size], 0, cut, value);
        let bright = median_exact(&self.counts[..size], cut, size, value);
        finish(dark, bright, level)
    }
}

/// Counts 16 samples into the four interleaved histograms `part` (at once when
/// they are one value).
#[inline(always)]
fn count16<T: Sample>(part: &mut [[u32; 256]; 4], c: &[T]) {
    if T::same_value(c) {
        part[0][c[0].index() & 255] += 16;
        return;
    }
    for q in c.chunks_exact(4) {
        part[0][q[0].index() & 255] += 1;
        part[1][q[1].index() & 255] += 1;
        part[2][q[2].index() & 255] += 1;
        part[3][q[3].index() & 255] += 1;
    }
}

fn uniform() -> ImageError {
    ImageError::NoContour("the image is uniform: no contrast, no contour".into())
}

/// The split between the classes: `level`, or Otsu's bin as a grey level.
fn split_level(otsu: &[u64; 256], level: Option<f64>, grey: bool, min: f64, bin_scale: f64) -> f64 {
    let t = otsu_bin(otsu);
    match level {
        Some(l) => l,
        None if grey => t as f64,
        None => min + (t + 1) as f64 / bin_scale,
    }
}

fn finish(
    dark: Option<f64>,
    bright: Option<f64>,
    level: Option<f64>,
) -> Result<Levels, ImageError> {
    let (Some(dark), Some(bright)) = (dark, bright) else {
        return Err(uniform());
    };
    let threshold = level.unwrap_or(0.5 * (dark + bright));
    Ok(Levels {
        threshold,
        dark,
        bright,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a failed expectation fails the test
mod tests {
    use super::*;

    /// Brute-force Otsu: the first maximum of the between-class variance.
    fn otsu_brute(values: &[u8]) -> usize {
        let n = values.len() as f64;
        let mut best = (0usize, 0.0f64);
        for t in 0..256usize {
            let (lo, hi): (Vec<f64>, Vec<f64>) = (
                values
                    .iter()
                    .filter(|&&v| (v as usize) <= t)
                    .map(|&v| f64::from(v))
                    .collect(),
                values
                    .iter()
                    .filter(|&&v| (v as usize) > t)
                    .map(|&v| f64::from(v))
                    .collect(),
            );
            if lo.is_empty() || hi.is_empty() {
                continue;
            }
            let (q1, q2) = (lo.len() as f64 / n, hi.len() as f64 / n);
            let m1 = lo.iter().sum::<f64>() / lo.len() as f64;
            let m2 = hi.iter().sum::<f64>() / hi.len() as f64;
            let s = q1 * q2 * (m1 - m2) * (m1 - m2);
            if s > best.1 * (1.0 + 1e-12) {
                best = (t, s);
            }
        }
        best.0
    }

    fn median(mut v: Vec<f64>) -> f64 {
        v.sort_by(|a, b| a.total_cmp(b));
        let n = v.len();
        0.5 * (v[(n - 1) / 2] + v[n / 2])
    }

    #[test]
    fn otsu_and_medians_match_a_brute_force_on_uint8() {
        let mut rng = crate::test_rng::Lcg::new(12345);
        for trial in 0..20 {
            let (w, h) = (31usize, 17usize);
            let data: Vec<u8> = (0..w * h)
                .map(|i| {
                    let noise = (rng.high() % 41) as i32 - 20;
                    let base = if (i + trial) % 3 == 0 { 60 } else { 190 };
                    (base + noise).clamp(0, 255) as u8
                })
                .collect();
            let img = ImageView::contiguous(&data, w, h).unwrap();
            let levels = LevelEstimator::new().estimate(img, None).unwrap();
            let t = otsu_brute(&data);
            let lo: Vec<f64> = data
                .iter()
                .filter(|&&v| (v as usize) <= t)
                .map(|&v| f64::from(v))
                .collect();
            let hi: Vec<f64> = data
                .iter()
                .filter(|&&v| (v as usize) > t)
                .map(|&v| f64::from(v))
                .collect();
            assert_eq!(levels.dark, median(lo), "trial {trial}");
            assert_eq!(levels.bright, median(hi), "trial {trial}");
            assert_eq!(levels.threshold, 0.5 * (levels.dark + levels.bright));
        }
    }

    #[test]
    fn float_medians_are_within_the_fine_bin_and_uint16_is_split() {
        let (w, h) = (40usize, 30usize);
        let data: Vec<f32> = (0..w * h)
            .map(|i| {
                if i % 4 == 0 {
                    50.3 + (i % 7) as f32 * 0.1
                } else {
                    199.7 - (i % 5) as f32 * 0.2
                }
            })
            .collect();
        let img = ImageView::contiguous(&data, w, h).unwrap();
        let l = LevelEstimator::new().estimate(img, None).unwrap();
        let lo: Vec<f64> = data
            .iter()
            .filter(|&&v| v < 120.0)
            .map(|&v| f64::from(v))
            .collect();
        let hi: Vec<f64> = data
            .iter()
            .filter(|&&v| v > 120.0)
            .map(|&v| f64::from(v))
            .collect();
        let tol = 150.0 / 4096.0;
        assert!((l.dark - median(lo)).abs() <= tol, "{l:?}");
        assert!((l.bright - median(hi)).abs() <= tol, "{l:?}");
        let wide: Vec<u16> = data.iter().map(|&v| (v * 200.0) as u16).collect();
        let img = ImageView::contiguous(&wide, w, h).unwrap();
        let l = LevelEstimator::new().estimate(img, None).unwrap();
        assert!(l.dark < 12000.0 && l.bright > 38000.0, "{l:?}");
    }

    #[test]
    fn a_uniform_image_has_no_contour() {
        let data = vec![7u8; 64];
        let img = ImageView::contiguous(&data, 8, 8).unwrap();
        let err = LevelEstimator::new().estimate(img, None).unwrap_err();
        assert!(matches!(err, ImageError::NoContour(_)));
    }
}
