//! Criterion benches of the image stages of a camera loop, per image size
//! (320×240, 640×480, 1280×960, 1920×1080; the target's radius scales with the
//! image: about 150 px at 640×480) and contour size N (64, 256, 1024):
//!
//! * `render/WxH`: the default rendering (exact coverage, sharp), and
//!   `render_blur1/WxH` with a 1-pixel blur;
//! * `extract/WxH`: the sub-pixel outer contour of a sharp render (default options);
//! * `frame_to_velocity/WxH/N`: extraction, pixels → normalized, arc-length
//!   resampling to N points, then the correspondence-free law's velocity;
//! * `frame_to_registration/WxH/N`: extraction, normalization and resampling,
//!   then the correspondence-free registration with the desired contour
//!   (homography, shift, point-to-curve RMS).
//!
//! Run: `cargo bench -p fsvs-core --bench imaging -- --warm-up-time 1 --measurement-time 2`
//! (a filter selects benches, e.g. `-- 'extract/640'`). Results: BENCHMARKS.md.

use std::hint::black_box;

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use fsvs_core::camera::CameraIntrinsics;
use fsvs_core::contour;
use fsvs_core::geometry::{pose_to_matrix, project_points};
use fsvs_core::image::extract::{ContourExtractor, ExtractOptions};
use fsvs_core::image::render::{RenderOptions, Renderer};
use fsvs_core::image::ImageView;
use fsvs_core::interaction::Depths;
use fsvs_core::laws::{CorrespondenceFreeIbvs, CorrespondenceFreeOptions};
use fsvs_core::registration::{ContourRegistration, RegistrationOptions};
use fsvs_core::shift::ShiftMethod;
use fsvs_core::Point2;

const IMAGES: [(usize, usize); 4] = [(320, 240), (640, 480), (1280, 960), (1920, 1080)];
const SIZES: [usize; 3] = [64, 256, 1024];

/// The value, or `None` after reporting why the bench `what` is skipped.
fn ok<T, E: std::fmt::Display>(r: Result<T, E>, what: &str) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            eprintln!("skipping {what}: setup failed: {e}");
            None
        }
    }
}

/// A camera of the image size with the field of view of the paper's 640×480,
/// f = 800 camera: the target (radius about 8 cm) at 0.45 m is about 150 px at 640×480.
fn camera(w: usize, h: usize) -> Option<CameraIntrinsics> {
    let f = 800.0 * w as f64 / 640.0;
    ok(
        CameraIntrinsics::new(f, f, w as f64 / 2.0, h as f64 / 2.0),
        "camera",
    )
}

/// The target's pixels (current view) and normalized points (desired view).
fn views(cam: &CameraIntrinsics) -> Option<(Vec<Point2>, Vec<Point2>, Vec<f64>)> {
    let obj = common::target(720, 0.0);
    let desired = ok(pose_to_matrix(&[0.0, 0.0, 0.43, 0.0, 0.0, 0.0]), "pose")?;
    let current = ok(
        pose_to_matrix(&[0.02, -0.01, 0.45, 8.0, -6.0, 20.0]),
        "pose",
    )?;
    let (d, z) = ok(project_points(&desired, &obj), "projection")?;
    let (c, _) = ok(project_points(&current, &obj), "projection")?;
    let pixels = ok(cam.normalized_to_pixels(&c), "pixels")?;
    Some((pixels, d, z))
}

fn bench_render(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("render");
    for &(w, h) in &IMAGES {
        let Some(cam) = camera(w, h) else { continue };
        let Some((pixels, _, _)) = views(&cam) else {
            continue;
        };
        let id = format!("{w}x{h}");
        let mut renderer = Renderer::new();
        let mut out = vec![0u8; w * h];
        let sharp = RenderOptions::default();
        g.bench_function(BenchmarkId::new("sharp", &id), |b| {
            b.iter(|| renderer.render(&[black_box(&pixels)], w, h, &sharp, None, &mut out))
        });
        let blur = RenderOptions {
            blur_sigma: 1.0,
            ..Default::default()
        };
        g.bench_function(BenchmarkId::new("blur1", &id), |b| {
            b.iter(|| renderer.render(&[black_box(&pixels)], w, h, &blur, None, &mut out))
        });
    }
    g.finish();
}

fn bench_extract(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("extract");
    for &(w, h) in &IMAGES {
        let Some(cam) = camera(w, h) else { continue };
        let Some((pixels, desired, _)) = views(&cam) else {
            continue;
        };
        let id = format!("{w}x{h}");
        let Some(image) = ok(
            fsvs_core::image::render::render_polygons(
                &[&pixels],
                w,
                h,
                &RenderOptions::default(),
                None,
            ),
            "render",
        ) else {
            continue;
        };
        let Some(view) = ok(ImageView::contiguous(&image, w, h), "view") else {
            continue;
        };
        let options = ExtractOptions::default();
        let mut extractor = ContourExtractor::new();
        g.bench_function(BenchmarkId::new("outline", &id), |b| {
            b.iter(|| extractor.extract(black_box(view), &options))
        });
        for &n in &SIZES {
            let Some(d) = ok(contour::resample(&desired, n), "desired") else {
                continue;
            };
            let Some(mut law) = ok(
                CorrespondenceFreeIbvs::new(
                    &d,
                    Depths::Uniform(0.43),
                    CorrespondenceFreeOptions {
                        shift_method: ShiftMethod::Affine,
                        ..CorrespondenceFreeOptions::default()
                    },
                ),
                "law",
            ) else {
                continue;
            };
            let Some(mut reg) = ok(
                ContourRegistration::new(&d, RegistrationOptions::default()),
                "registration",
            ) else {
                continue;
            };
            let mut current = vec![[0.0; 2]; n];
            let bench_id = BenchmarkId::new(format!("frame_to_velocity/{id}"), n);
            g.bench_function(bench_id, |b| {
                b.iter(|| -> Option<()> {
                    let outline = extractor.extract(black_box(view), &options).ok()?;
                    let normalized = cam.pixels_to_normalized(&outline.points).ok()?;
                    contour::resample_into(&normalized, &mut current).ok()?;
                    law.velocity(&current, None).ok().map(|v| {
                        black_box(v);
                    })
                })
            });
            let bench_id = BenchmarkId::new(format!("frame_to_registration/{id}"), n);
            g.bench_function(bench_id, |b| {
                b.iter(|| -> Option<f64> {
                    let outline = extractor.extract(black_box(view), &options).ok()?;
                    let normalized = cam.pixels_to_normalized(&outline.points).ok()?;
                    contour::resample_into(&normalized, &mut current).ok()?;
                    reg.register(&current).ok().map(|r| r.rms)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_render, bench_extract);
criterion_main!(benches);
