//! Every control law's `velocity()` allocates nothing once the law is built.
//!
//! A counting global allocator (per thread, so parallel tests do not disturb
//! each other) counts the allocations made during repeated `velocity()` calls.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fsvs_core::contour::resample;
use fsvs_core::correspondence::Correspondence;
use fsvs_core::geometry::{pose_to_matrix, project_points};
use fsvs_core::interaction::{Depths, DofMask};
use fsvs_core::laws::{
    AdaptiveGain, CorrespondenceFreeIbvs, CorrespondenceFreeOptions, FourierIbvs, FourierOptions,
    Ibvs, InteractionMode, MomentsOptions, MomentsServo, PathFollowingServo, PathOptions, Pbvs,
    PbvsOptions, RotationSource, ServoLaw, ServoOptions, StraightLineOptions, StraightLineServo,
};
use fsvs_core::moments::Plane;
use fsvs_core::registration::{contour_pose, ContourRegistration, RegistrationOptions};
use fsvs_core::shift::{ShiftEstimator, ShiftMethod};
use fsvs_core::Point2;
use nalgebra::Vector3;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<F: FnMut()>(mut f: F) -> usize {
    f(); // warm-up (lazy statics, first-touch)
    let before = COUNT.with(|c| c.get());
    for _ in 0..10 {
        f();
    }
    COUNT.with(|c| c.get()) - before
}

type Views = (Vec<Point2>, Vec<f64>, Vec<Point2>, Vec<f64>);

fn views(n: usize) -> Result<Views, Box<dyn std::error::Error>> {
    let obj: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 0.08 * (1.0 + 0.2 * (2.0 * t).cos() + 0.1 * (3.0 * t).sin());
            [r * t.cos(), r * t.sin(), 0.0]
        })
        .collect();
    let (d, zd) = project_points(&pose_to_matrix(&[0.0, 0.0, 1.0, 0.0, 0.0, 0.0])?, &obj)?;
    let (c, zc) = project_points(&pose_to_matrix(&[0.02, -0.01, 1.1, 6.0, -4.0, 15.0])?, &obj)?;
    Ok((d, zd, c, zc))
}

#[test]
fn control_laws_do_not_allocate() -> Result<(), Box<dyn std::error::Error>> {
    let n = 128;
    let (d, zd, c, zc) = views(n)?;
    let rolled: Vec<Point2> = (0..n).map(|m| c[(m + 9) % n]).collect();
    let zdesired = Depths::PerPoint(zd.clone());
    let zcurrent = Depths::PerPoint(zc.clone());
    let all = DofMask::all();
    let five = DofMask::from_names(&["tx", "ty", "tz", "rx", "rz"])?;
    let mut report = Vec::new();

    for mode in [
        InteractionMode::Desired,
        InteractionMode::Current,
        InteractionMode::Mean,
    ] {
        for dof in [all, five] {
            let mut law = Ibvs::new(&d, zdesired.clone(), so(mode, dof))?;
            report.push((
                format!("ibvs {mode:?}"),
                allocations(|| {
                    assert!(law.velocity(&c, Some(&zcurrent)).is_ok());
                }),
            ));
            let opts = FourierOptions {
                servo: so(mode, dof),
                frequencies: Some(40),
                weights: None,
            };
            let mut law = FourierIbvs::new(&d, zdesired.clone(), opts)?;
            report.push((
                format!("fourier {mode:?}"),
                allocations(|| {
                    assert!(law.velocity(&c, Some(&zcurrent)).is_ok());
                }),
            ));
        }
        for sub in [false, true] {
            for method in [
                ShiftMethod::Affine,
                ShiftMethod::Similarity,
                ShiftMethod::Phase,
            ] {
                let opts = CorrespondenceFreeOptions {
                    servo: so(mode, all),
                    shift_method: method,
                    subsample: sub,
                };
                let mut law = CorrespondenceFreeIbvs::new(&d, zdesired.clone(), opts)?;
                report.push((
                    format!("correspondence-free {mode:?} {method:?} {sub}"),
                    allocations(|| {
                        assert!(law.velocity(&rolled, None).is_ok());
                    }),
                ));
            }
        }
    }
    // a current contour of another length is resampled in place
    let longer: Vec<Point2> = (0..2 * n)
        .map(|i| {
            if i % 2 == 0 {
                c[i / 2]
            } else {
                let (a, b) = (c[i / 2], c[(i / 2 + 1) % n]);
                [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
            }
        })
        .collect();
    let mut law = CorrespondenceFreeIbvs::new(
        &d,
        Depths::Uniform(1.0),
        CorrespondenceFreeOptions::default(),
    )?;
    report.push((
        "correspondence-free resampled".into(),
        allocations(|| {
            assert!(law.velocity(&longer, None).is_ok());
        }),
    ));
    for (source, dof) in [
        (RotationSource::Fourier, five),
        (RotationSource::Fourier, all),
        (RotationSource::Homography, all),
    ] {
        for (mode, name, input) in [
            (Correspondence::Given, "", &c),
            (
                Correspondence::Shift(ShiftMethod::Affine),
                " + shift",
                &rolled,
            ),
            (Correspondence::default(), " + registration", &rolled),
        ] {
            let defaults = StraightLineOptions::default();
            let opts = StraightLineOptions {
                servo: ServoOptions {
                    dof,
                    ..defaults.servo
                },
                source,
                correspondence: mode,
                ..defaults
            };
            let mut law = StraightLineServo::new(&d, zdesired.clone(), opts)?;
            report.push((
                format!("straight-line {source:?}{name}"),
                allocations(|| {
                    assert!(law.velocity(input).is_ok());
                }),
            ));
        }
    }
    let wp = [pose_to_matrix(&[0.05, 0.0, -0.05, 0.0, 0.0, 5.0])?];
    let mut law = PathFollowingServo::new(&d, zdesired.clone(), &wp, PathOptions::default())?;
    let pose = pose_to_matrix(&[0.02, -0.01, -0.1, 6.0, -4.0, 15.0])?;
    report.push((
        "path-following".into(),
        allocations(|| {
            assert!(law.velocity(&c, Some(&pose)).is_ok());
        }),
    ));
    report.push((
        "path-following, pose from the contour".into(),
        allocations(|| {
            assert!(law.velocity(&c, None).is_ok());
        }),
    ));
    let bounded = PathOptions {
        weight_bounds: Some((0.0, 3.0)),
        ..PathOptions::default()
    };
    let mut law = PathFollowingServo::new(&d, zdesired.clone(), &wp, bounded)?;
    report.push((
        "path-following bounded".into(),
        allocations(|| {
            assert!(law.velocity(&c, Some(&pose)).is_ok());
        }),
    ));
    let mut law = Ibvs::new(&d, zdesired, ServoOptions::default())?;
    law.set_adaptive_gain(Some(AdaptiveGain::new(0.1, 0.5, 20.0)?));
    report.push((
        "ibvs adaptive gain".into(),
        allocations(|| {
            assert!(law.velocity(&c, None).is_ok());
        }),
    ));
    let plane = Plane {
        a: 0.05,
        b: -0.02,
        c: 0.9,
    };
    for mode in [
        InteractionMode::Desired,
        InteractionMode::Current,
        InteractionMode::Mean,
    ] {
        for dof in [all, five] {
            let opts = MomentsOptions {
                servo: so(mode, dof),
                ..MomentsOptions::default()
            };
            let mut law = MomentsServo::new(&d, 1.0, opts)?;
            report.push((
                format!("moments {mode:?}"),
                allocations(|| {
                    assert!(law.velocity(&rolled, Some(&plane)).is_ok());
                }),
            ));
        }
    }
    let mut law = Pbvs::new(PbvsOptions {
        plane: Some((Vector3::z(), 1.0)),
        ..PbvsOptions::default()
    })?;
    report.push((
        "pbvs pose".into(),
        allocations(|| {
            assert!(law.velocity(&pose).is_ok());
        }),
    ));
    report.push((
        "pbvs homography".into(),
        allocations(|| {
            assert!(law.velocity_from_points(&c, &d).is_ok());
        }),
    ));

    // registration and pose without correspondences: projected points (rolled), a
    // reversed listing, and another sampling of the outline with another length
    let mut reg = ContourRegistration::new(&d, RegistrationOptions::default())?;
    let mut reversed = rolled.clone();
    reversed.reverse();
    let resampled = resample(&c, c.len() + 37)?;
    for (name, cur) in [
        ("registration projected", &rolled),
        ("registration reversed", &reversed),
        ("registration resampled", &resampled),
    ] {
        report.push((
            name.into(),
            allocations(|| {
                assert!(reg.register(cur).is_ok());
            }),
        ));
    }
    report.push((
        "contour pose".into(),
        allocations(|| {
            assert!(contour_pose(&mut reg, &rolled, &Vector3::z(), 1.0).is_ok());
        }),
    ));
    let mut est = ShiftEstimator::new(&d, ShiftMethod::Affine)?;
    report.push((
        "shift search".into(),
        allocations(|| {
            assert!(est.estimate(&rolled).is_ok());
        }),
    ));

    let bad: Vec<_> = report.iter().filter(|(_, n)| *n > 0).collect();
    assert!(bad.is_empty(), "allocating laws: {bad:?}");
    assert!(report.len() >= 30);
    Ok(())
}

fn so(interaction: InteractionMode, dof: DofMask) -> ServoOptions {
    ServoOptions {
        interaction,
        dof,
        ..ServoOptions::default()
    }
}
