//! Criterion benches of the control-loop pieces: descriptors, shift search,
//! interaction matrix + law, a full step of every law, rotation estimation,
//! for N ∈ {64, 128, 256, 1024, 4096, 16384} (throughput in points).
//!
//! Run: `cargo bench -p fsvs-core --bench servo -- --warm-up-time 1 --measurement-time 2`
//! (about 6 minutes; HTML in target/criterion). A filter selects benches, e.g.
//! `-- 'step/correspondence_free'`. Results are in BENCHMARKS.md at the repo root.
//! Setup failures are reported on stderr (the bench is skipped), never silent.

use std::hint::black_box;

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fsvs_core::correspondence::Correspondence;
use fsvs_core::descriptors::fourier_descriptors;
use fsvs_core::geometry::{pose_to_matrix, project_points};
use fsvs_core::interaction::{interaction_matrix, Depths};
use fsvs_core::laws::{
    CorrespondenceFreeIbvs, CorrespondenceFreeOptions, FourierIbvs, FourierOptions, Ibvs,
    InteractionMode, MomentsOptions, MomentsServo, PathFollowingServo, PathOptions, Pbvs,
    PbvsOptions, RotationSource, ServoOptions, StraightLineOptions, StraightLineServo,
};
use fsvs_core::moments::Plane;
use fsvs_core::registration::{contour_pose, ContourRegistration, RegistrationOptions};
use fsvs_core::rotation::{Axes, RotationEstimator, RotationModel, RotationOptions};
use fsvs_core::shift::{ShiftEstimator, ShiftMethod};
use fsvs_core::Point2;

const SIZES: [usize; 6] = [64, 128, 256, 1024, 4096, 16384];

/// The value, or `None` after reporting why the bench `what/n` is skipped.
fn ok<T, E: std::fmt::Display>(r: Result<T, E>, what: &str, n: usize) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            eprintln!("skipping {what}/{n}: setup failed: {e}");
            None
        }
    }
}

/// Desired and current views (current rolled by 17 samples), with desired depths.
fn views(n: usize) -> (Vec<Point2>, Vec<f64>, Vec<Point2>) {
    let obj = common::target(n, 0.0);
    let desired_pose = pose_to_matrix(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).unwrap_or_default();
    let current_pose = pose_to_matrix(&[0.03, -0.02, 1.15, 8.0, -6.0, 20.0]).unwrap_or_default();
    let (d, z) = project_points(&desired_pose, &obj).unwrap_or_default();
    let (c, _) = project_points(&current_pose, &obj).unwrap_or_default();
    let s = 17 % n;
    let c: Vec<Point2> = (0..n).map(|m| c[(m + s) % n]).collect();
    (d, z, c)
}

fn bench_pieces(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("pieces");
    for &n in &SIZES {
        let (d, z, c) = views(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("descriptors", n), &c, |b, c| {
            b.iter(|| fourier_descriptors(black_box(c)))
        });
        for m in [
            ShiftMethod::Affine,
            ShiftMethod::Similarity,
            ShiftMethod::Phase,
        ] {
            let name = format!("shift_{}", m.name());
            let Some(mut est) = ok(ShiftEstimator::new(&d, m), &name, n) else {
                continue;
            };
            g.bench_with_input(BenchmarkId::new(name, n), &c, |b, c| {
                b.iter(|| est.estimate(black_box(c)))
            });
        }
        let depth = Depths::PerPoint(z.clone());
        g.bench_with_input(BenchmarkId::new("interaction_matrix", n), &c, |b, c| {
            b.iter(|| interaction_matrix(black_box(c), &depth))
        });
    }
    g.finish();
}

fn bench_laws(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("step");
    for &n in &SIZES {
        let (d, z, c) = views(n);
        let aligned: Vec<Point2> = (0..n).map(|m| c[(m + n - 17 % n) % n]).collect();
        let depth = Depths::PerPoint(z.clone());
        g.throughput(Throughput::Elements(n as u64));
        let law = Ibvs::new(&d, depth.clone(), ServoOptions::default());
        if let Some(mut law) = ok(law, "ibvs_desired", n) {
            g.bench_with_input(BenchmarkId::new("ibvs_desired", n), &aligned, |b, c| {
                b.iter(|| law.velocity(black_box(c), None))
            });
        }
        let current = ServoOptions {
            interaction: InteractionMode::Current,
            ..ServoOptions::default()
        };
        let law = Ibvs::new(&d, depth.clone(), current);
        if let Some(mut law) = ok(law, "ibvs_current", n) {
            g.bench_with_input(BenchmarkId::new("ibvs_current", n), &aligned, |b, c| {
                b.iter(|| law.velocity(black_box(c), None))
            });
        }
        let law = FourierIbvs::new(&d, depth.clone(), FourierOptions::default());
        if let Some(mut law) = ok(law, "fourier_ibvs", n) {
            g.bench_with_input(BenchmarkId::new("fourier_ibvs", n), &aligned, |b, c| {
                b.iter(|| law.velocity(black_box(c), None))
            });
        }
        let law = CorrespondenceFreeIbvs::new(
            &d,
            depth.clone(),
            CorrespondenceFreeOptions {
                shift_method: ShiftMethod::Affine,
                ..CorrespondenceFreeOptions::default()
            },
        );
        if let Some(mut law) = ok(law, "correspondence_free", n) {
            g.bench_with_input(BenchmarkId::new("correspondence_free", n), &c, |b, c| {
                b.iter(|| law.velocity(black_box(c), None))
            });
        }
        // given: the aligned contour; registered: the contour registration on the
        // current contour as listed (the default of the laws)
        for (name, src, mode, input) in [
            (
                "straight_line_fourier",
                RotationSource::Fourier,
                Correspondence::Given,
                &aligned,
            ),
            (
                "straight_line_homography",
                RotationSource::Homography,
                Correspondence::Given,
                &aligned,
            ),
            (
                "straight_line_registered",
                RotationSource::Homography,
                Correspondence::default(),
                &c,
            ),
        ] {
            if n > 4096 {
                continue;
            }
            let opts = StraightLineOptions {
                source: src,
                correspondence: mode,
                ..StraightLineOptions::default()
            };
            let law = StraightLineServo::new(&d, depth.clone(), opts);
            if let Some(mut law) = ok(law, name, n) {
                g.bench_with_input(BenchmarkId::new(name, n), input, |b, c| {
                    b.iter(|| law.velocity(black_box(c)))
                });
            }
        }
        let given = PathOptions {
            correspondence: Correspondence::Given,
            ..PathOptions::default()
        };
        let law = PathFollowingServo::new(&d, depth.clone(), &[], given);
        if let Some(mut law) = ok(law, "path_following", n) {
            let pose = pose_to_matrix(&[0.03, -0.02, -0.15, 8.0, -6.0, 20.0]).unwrap_or_default();
            g.bench_with_input(BenchmarkId::new("path_following", n), &aligned, |b, c| {
                b.iter(|| law.velocity(black_box(c), Some(&pose)))
            });
        }
        for (name, mode) in [
            ("moments_desired", InteractionMode::Desired),
            ("moments_mean", InteractionMode::Mean),
        ] {
            let opts = MomentsOptions {
                servo: ServoOptions {
                    interaction: mode,
                    ..ServoOptions::default()
                },
                ..MomentsOptions::default()
            };
            let law = MomentsServo::new(&d, 1.0, opts);
            if let Some(mut law) = ok(law, name, n) {
                let plane = Plane {
                    a: 0.05,
                    b: -0.02,
                    c: 0.9,
                };
                g.bench_with_input(BenchmarkId::new(name, n), &c, |b, c| {
                    b.iter(|| law.velocity(black_box(c), Some(&plane)))
                });
            }
        }
        if n <= 4096 {
            let law = Pbvs::new(PbvsOptions {
                plane: Some((nalgebra::Vector3::z(), 1.0)),
                ..PbvsOptions::default()
            });
            if let Some(mut law) = ok(law, "pbvs_homography", n) {
                g.bench_with_input(BenchmarkId::new("pbvs_homography", n), &aligned, |b, c| {
                    b.iter(|| law.velocity_from_points(black_box(c), &d))
                });
            }
        }
        if n <= 4096 {
            if let Some(mut est) = ok(RotationEstimator::new(&d), "estimate_rotation_xyz", n) {
                let opts = RotationOptions {
                    axes: Axes([true, true, true]),
                    model: RotationModel::Scale,
                    ..RotationOptions::default()
                };
                g.bench_with_input(
                    BenchmarkId::new("estimate_rotation_xyz", n),
                    &aligned,
                    |b, c| b.iter(|| est.estimate(black_box(c), &opts)),
                );
            }
        }
    }
    g.finish();
}

/// Registration without correspondences: `projected` (the current view of the same
/// target points, rolled by 17) and `resampled` (the current view of another
/// sampling of the outline, starting 0.37 rad later: no point corresponds).
fn bench_registration(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("registration");
    for &n in &SIZES[..5] {
        let (d, _, c) = views(n);
        let current_pose =
            pose_to_matrix(&[0.03, -0.02, 1.15, 8.0, -6.0, 20.0]).unwrap_or_default();
        let (other, _) =
            project_points(&current_pose, &common::target(n, 0.37)).unwrap_or_default();
        g.throughput(Throughput::Elements(n as u64));
        let Some(mut reg) = ok(
            ContourRegistration::new(&d, RegistrationOptions::default()),
            "registration",
            n,
        ) else {
            continue;
        };
        for (name, cur) in [("projected", &c), ("resampled", &other)] {
            g.bench_with_input(BenchmarkId::new(name, n), cur, |b, c| {
                b.iter(|| reg.register(black_box(c)))
            });
        }
        // contour_pose: the registration, then the pose fitted with the plane known
        let (normal, distance) = (nalgebra::Vector3::z(), 1.0);
        g.bench_with_input(BenchmarkId::new("pose_resampled", n), &other, |b, c| {
            b.iter(|| contour_pose(&mut reg, black_box(c), &normal, distance))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_pieces, bench_laws, bench_registration);
criterion_main!(benches);
