//! Fuzz harnesses for fsvs-core: arbitrary bytes → arbitrary inputs of the
//! core entry points.
//!
//! Every harness is a plain function of `&[u8]` so that the libFuzzer targets
//! in `fuzz_targets/` and the replay test in `tests/replay.rs` (stable
//! `cargo test`, every file under `regressions/<target>/`) run the same code.
//!
//! What every harness asserts: the core never panics, and every `Ok` velocity
//! screw (and every `Ok` rotation, pose, shift offset and score) is finite.
//! Outputs whose finiteness cannot be promised for finite but huge inputs
//! (descriptors, resampled points: sums of values near `f64::MAX` overflow)
//! are only checked when every input coordinate is below [`SANE`].
//!
//! The decoder biases the values towards what breaks numerical code: NaN,
//! ±inf, ±0, subnormals, `f64::MIN_POSITIVE`, `±f64::MAX`, 1e±155 (whose
//! square over/underflows), 1e±300, raw bit patterns, duplicated points and
//! degenerate (constant, collinear, two-point) contours, next to smooth
//! contours and their perspective / affine / rolled / reversed images so that
//! the fuzzer also gets past the input validation.

// `byte % k == 0` reads as "one time in k" in the decoder.
#![allow(clippy::manual_is_multiple_of)]

use fsvs_core::interaction::{Depths, DofMask};
use fsvs_core::laws::InteractionMode;
use fsvs_core::rotation::{Axes, RotationModel};
use fsvs_core::shift::ShiftMethod;
use fsvs_core::{Point2, Twist};
use nalgebra::{Matrix3, Matrix4, Vector3};

/// True when `FSVS_FUZZ_SHOW` is set: the harnesses then print what they decoded
/// (`FSVS_FUZZ_SHOW=1 cargo run --example show -- TARGET FILE`, for reproducers).
pub fn showing() -> bool {
    static FLAG: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FLAG.get_or_init(|| std::env::var_os("FSVS_FUZZ_SHOW").is_some())
}

/// `eprintln!` when [`showing`].
#[macro_export]
macro_rules! show {
    ($($arg:tt)*) => {
        if $crate::showing() {
            eprintln!($($arg)*);
        }
    };
}

pub mod harness;

/// Inputs with every coordinate below this in magnitude must give finite outputs.
pub const SANE: f64 = 1e100;

/// A cursor over the fuzzer's bytes; reads past the end give zeros.
pub struct Input<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Input<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    /// True once every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }

    /// The next byte (0 past the end).
    pub fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// A boolean from the low bit of the next byte.
    pub fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// The next two bytes, little endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.byte(), self.byte()])
    }

    /// A raw f64 bit pattern from the next 8 bytes.
    pub fn raw_f64(&mut self) -> f64 {
        let mut b = [0u8; 8];
        for v in &mut b {
            *v = self.byte();
        }
        f64::from_le_bytes(b)
    }

    /// A finite value of moderate size: `i16/1000 · 10^e`, `e ∈ [-3, 3]`.
    pub fn moderate(&mut self) -> f64 {
        let m = self.u16() as i16 as f64 / 1000.0;
        let e = (self.byte() % 7) as i32 - 3;
        m * 10f64.powi(e)
    }

    /// A small finite value in about [-1, 1] (1/32768 steps).
    pub fn unit(&mut self) -> f64 {
        self.u16() as i16 as f64 / 32768.0
    }

    /// Any f64, biased towards the special values.
    pub fn any_f64(&mut self) -> f64 {
        let s = self.byte();
        match s % 40 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => 5e-324,
            6 => f64::MIN_POSITIVE,
            7 => f64::MAX,
            8 => -f64::MAX,
            9 => 1e300,
            10 => 1e-300,
            11 => 1e155,
            12 => 1e-155,
            13 => f64::EPSILON,
            14 => -1e155,
            15 | 16 => self.raw_f64(),
            17 => 1.0,
            18 => -1.0,
            19 => 0.5,
            _ => self.moderate(),
        }
    }

    /// A value that is usually a sensible `normal` but sometimes anything.
    pub fn mostly(&mut self, normal: f64) -> f64 {
        match self.byte() % 8 {
            0 => self.any_f64(),
            1 => self.moderate(),
            _ => normal,
        }
    }

    /// A point count: usually 8..=135, sometimes tiny (0..16) or large (up to 1031).
    pub fn count(&mut self) -> usize {
        match self.byte() % 16 {
            0 => (self.byte() % 16) as usize,
            1 => 8 + self.u16() as usize % 1024,
            _ => 8 + (self.byte() % 128) as usize,
        }
    }

    /// An arbitrary contour of `n` points (see the module docs for the families).
    pub fn contour(&mut self, n: usize) -> Vec<Point2> {
        let mut pts = match self.byte() % 8 {
            // fully arbitrary values, with duplicated points
            0 => {
                let mut v: Vec<Point2> = Vec::with_capacity(n);
                for i in 0..n {
                    if i > 0 && self.byte() % 4 == 0 {
                        let j = self.byte() as usize % i;
                        v.push(v[j]);
                    } else {
                        v.push([self.any_f64(), self.any_f64()]);
                    }
                }
                v
            }
            // degenerate families
            1 => {
                let a = [self.any_f64(), self.any_f64()];
                let b = [self.moderate(), self.moderate()];
                match self.byte() % 4 {
                    0 => vec![a; n],
                    1 => (0..n)
                        .map(|i| {
                            let t = i as f64 / n.max(1) as f64;
                            [a[0] + t * b[0], a[1] + t * b[1]]
                        })
                        .collect(),
                    2 => (0..n).map(|i| if i % 2 == 0 { a } else { b }).collect(),
                    _ => (0..n)
                        .map(|i| if i < n / 2 { a } else { [a[0] + b[0], a[1]] })
                        .collect(),
                }
            }
            // small-integer polygon (many exact duplicates and collinear runs)
            2 => (0..n)
                .map(|_| [(self.byte() % 5) as f64, (self.byte() % 5) as f64])
                .collect(),
            // a smooth blob (the common case)
            _ => self.blob(n),
        };
        self.inject(&mut pts);
        pts
    }

    /// A smooth star-shaped contour with harmonics 2..6, arbitrary scale and centre.
    pub fn blob(&mut self, n: usize) -> Vec<Point2> {
        let size = match self.byte() % 12 {
            0 => 1e-160,
            1 => 1e-8,
            2 => 1e8,
            3 => 1e155,
            4 => self.any_f64(),
            _ => 0.02 + 0.2 * self.unit().abs(),
        };
        let cx = 0.3 * self.unit();
        let cy = 0.3 * self.unit();
        let mut coef = [[0.0; 2]; 5];
        for c in &mut coef {
            c[0] = 0.15 * self.unit();
            c[1] = 0.15 * self.unit();
        }
        let phase0 = std::f64::consts::PI * self.unit();
        (0..n)
            .map(|i| {
                let t = phase0 + 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                let mut r = 1.0;
                for (h, c) in coef.iter().enumerate() {
                    let k = (h + 2) as f64;
                    r += c[0] * (k * t).cos() + c[1] * (k * t).sin();
                }
                [cx + size * r * t.cos(), cy + size * r * t.sin()]
            })
            .collect()
    }

    /// Overwrites a few coordinates with arbitrary values (often none).
    pub fn inject(&mut self, pts: &mut [Point2]) {
        if pts.is_empty() {
            return;
        }
        let k = match self.byte() % 8 {
            0 => 1,
            1 => 2 + self.byte() % 3,
            _ => 0,
        };
        for _ in 0..k {
            let i = self.u16() as usize % pts.len();
            let c = (self.byte() & 1) as usize;
            pts[i][c] = self.any_f64();
        }
    }

    /// A current view of `desired`: an arbitrary contour, or a perspective /
    /// affine image of it, rolled, maybe reversed, maybe resampled to another
    /// length, with a few injected values.
    pub fn view_of(&mut self, desired: &[Point2]) -> Vec<Point2> {
        let n = desired.len();
        if n == 0 || self.byte() % 6 == 0 {
            let m = if self.flag() { n } else { self.count() };
            return self.contour(m);
        }
        let a = self.mostly(1.0) + 0.3 * self.unit();
        let b = 0.3 * self.unit();
        let c = 0.3 * self.unit();
        let d = self.mostly(1.0) + 0.3 * self.unit();
        let (tx, ty) = (self.mostly(0.0) + 0.1 * self.unit(), 0.1 * self.unit());
        let (px, py) = (self.mostly(0.0) + self.unit(), self.unit());
        let angle = std::f64::consts::PI * self.unit() * if self.flag() { 1.0 } else { 0.1 };
        let (sn, cs) = angle.sin_cos();
        let roll = self.u16() as usize % n;
        let mut out: Vec<Point2> = (0..n)
            .map(|m| {
                let p = desired[(m + n - roll) % n];
                let (x, y) = (cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]);
                let w = 1.0 + px * x + py * y;
                [(a * x + b * y + tx) / w, (c * x + d * y + ty) / w]
            })
            .collect();
        if self.byte() % 4 == 0 {
            out.reverse();
        }
        let noise = match self.byte() % 4 {
            0 => 1e-3,
            1 => self.any_f64(),
            _ => 0.0,
        };
        if noise != 0.0 {
            for p in &mut out {
                p[0] += noise * self.unit();
                p[1] += noise * self.unit();
            }
        }
        if self.byte() % 8 == 0 {
            let m = self.count();
            if let Ok(r) = fsvs_core::contour::resample(&out, m) {
                out = r;
            }
        }
        self.inject(&mut out);
        out
    }

    /// Depths: a scalar (usually 1) or per point (usually the right length).
    pub fn depths(&mut self, n: usize) -> Depths {
        match self.byte() % 6 {
            0 => Depths::Uniform(self.any_f64()),
            1 => {
                let m = if self.byte() % 4 == 0 {
                    self.count()
                } else {
                    n
                };
                let base = 0.5 + self.unit().abs();
                let mut v = vec![base; m];
                for z in v.iter_mut() {
                    *z += 0.1 * self.unit();
                }
                if !v.is_empty() && self.byte() % 4 == 0 {
                    let i = self.u16() as usize % v.len();
                    v[i] = self.any_f64();
                }
                Depths::PerPoint(v)
            }
            _ => Depths::Uniform(1.0),
        }
    }

    /// A DOF mask: usually all six, sometimes any subset (the empty one included).
    pub fn dof(&mut self) -> DofMask {
        if self.byte() % 3 != 0 {
            return DofMask::all();
        }
        let bits = self.byte();
        let mut m = [false; 6];
        for (i, v) in m.iter_mut().enumerate() {
            *v = bits & (1 << i) != 0;
        }
        DofMask(m)
    }

    /// One of the three interaction modes.
    pub fn mode(&mut self) -> InteractionMode {
        match self.byte() % 3 {
            0 => InteractionMode::Desired,
            1 => InteractionMode::Current,
            _ => InteractionMode::Mean,
        }
    }

    /// One of the three shift methods.
    pub fn shift_method(&mut self) -> ShiftMethod {
        match self.byte() % 3 {
            0 => ShiftMethod::Similarity,
            1 => ShiftMethod::Phase,
            _ => ShiftMethod::Affine,
        }
    }

    /// A gain: usually 0.5, sometimes anything.
    pub fn gain(&mut self) -> f64 {
        self.mostly(0.5)
    }

    /// A relative singular-value threshold: usually 1e-6.
    pub fn rcond(&mut self) -> f64 {
        self.mostly(1e-6)
    }

    /// Rotation axes (any non-empty subset; sometimes the empty one).
    pub fn axes(&mut self) -> Axes {
        let bits = self.byte();
        Axes([bits & 1 != 0, bits & 2 != 0, bits & 4 != 0])
    }

    /// One of the rotation models, `general` resolved against `axes`.
    pub fn model(&mut self, axes: Axes) -> RotationModel {
        let name = ["pure", "rotation", "scale", "affine", "general"][self.byte() as usize % 5];
        RotationModel::parse(name, axes).unwrap_or(RotationModel::Affine)
    }

    /// A rotation vector, usually moderate.
    pub fn theta_u(&mut self) -> Vector3<f64> {
        if self.byte() % 4 == 0 {
            Vector3::new(self.any_f64(), self.any_f64(), self.any_f64())
        } else {
            Vector3::new(self.unit(), self.unit(), self.unit()) * 3.2
        }
    }

    /// A 3×3 matrix: usually a rotation, sometimes anything.
    pub fn matrix3(&mut self) -> Matrix3<f64> {
        if self.byte() % 4 == 0 {
            Matrix3::from_fn(|_, _| self.any_f64())
        } else {
            fsvs_core::geometry::so3_exp(
                &(Vector3::new(self.unit(), self.unit(), self.unit()) * 3.2),
            )
        }
    }

    /// A 4×4 matrix: usually a rigid motion of moderate size, sometimes anything.
    pub fn pose(&mut self) -> Matrix4<f64> {
        match self.byte() % 6 {
            0 => Matrix4::from_fn(|_, _| self.any_f64()),
            1 => {
                let mut m = fsvs_core::geometry::compose(&self.matrix3(), &Vector3::zeros());
                for i in 0..3 {
                    m[(i, 3)] = self.any_f64();
                }
                m
            }
            _ => {
                let r = self.matrix3();
                let t = Vector3::new(self.unit(), self.unit(), self.unit()) * 0.5;
                fsvs_core::geometry::compose(&r, &t)
            }
        }
    }
}

/// True if every coordinate is finite and below [`SANE`] in magnitude.
pub fn sane(points: &[Point2]) -> bool {
    points.iter().flatten().all(|v| v.abs() < SANE)
}

/// Asserts that an `Ok` velocity screw is finite.
pub fn check_twist(what: &str, v: &Twist) {
    assert!(
        v.iter().all(|x| x.is_finite()),
        "{what}: an Ok velocity is not finite: {v:?}"
    );
}
