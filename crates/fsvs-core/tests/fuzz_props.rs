//! Property tests in the spirit of the fuzz targets (`fuzz/`), for stable CI:
//! every law's constructor and velocity, the shift search and the rotation
//! estimate, over smooth contours and their perspective/affine/rolled images
//! with some coordinates replaced by hostile values (NaN, ±inf, ±0, subnormals,
//! 1e±155, 1e±300, f64::MAX). Each case asserts: no panic, and an `Ok` velocity
//! (rotation, shift estimate) is finite.
//!
//! The coverage-guided fuzzing itself needs nightly (`cargo +nightly fuzz run`);
//! these run in `cargo test` with `PROPTEST_CASES` cases (default 64 here), e.g.
//! `PROPTEST_CASES=20000 cargo test --release -p fsvs-core --test fuzz_props`.

// Test code: a failed expectation is a test failure.
#![allow(clippy::expect_used, clippy::panic, clippy::unwrap_used)]

use fsvs_core::correspondence::Correspondence;
use fsvs_core::interaction::{Depths, DofMask};
use fsvs_core::laws::{
    CorrespondenceFreeIbvs, CorrespondenceFreeOptions, FourierIbvs, FourierOptions, Ibvs,
    InteractionMode, MomentsOptions, MomentsServo, PathFollowingServo, PathOptions, Pbvs,
    PbvsOptions, RotationSource, ServoOptions, StraightLineOptions, StraightLineServo,
};
use fsvs_core::moments::{moment_features, polygon_moments, Plane, INVARIANT_NAMES};
use fsvs_core::rotation::{estimate_rotation, Axes, RotationModel, RotationOptions};
use fsvs_core::shift::{estimate_shift, ShiftMethod};
use fsvs_core::{Point2, Twist};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::Config;

const HOSTILE: [f64; 14] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    5e-324,
    f64::MIN_POSITIVE,
    f64::MAX,
    -f64::MAX,
    1e300,
    1e-300,
    1e155,
    -1e155,
    1e-155,
];

fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

/// A smooth blob of `n` points: harmonics 2..6, scale and centre.
fn blob(n: usize, coef: &[f64], scale: f64, cx: f64, cy: f64) -> Vec<Point2> {
    (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let mut r = 1.0;
            for (h, c) in coef.chunks(2).enumerate() {
                let k = (h + 2) as f64;
                r += c[0] * (k * t).cos() + c[1] * (k * t).sin();
            }
            [cx + scale * r * t.cos(), cy + scale * r * t.sin()]
        })
        .collect()
}

/// A case: desired, current (a perspective image of it, rolled, maybe
/// reversed), with hostile values written into either.
#[derive(Debug, Clone)]
struct Case {
    desired: Vec<Point2>,
    current: Vec<Point2>,
    selector: u8,
}

fn cases() -> impl Strategy<Value = Case> {
    (
        8usize..96,
        proptest::collection::vec(-0.12f64..0.12, 10),
        prop_oneof![
            Just(1e-160),
            Just(1e-8),
            0.02f64..0.3,
            Just(1e8),
            Just(1e155)
        ],
        (-0.3f64..0.3, -0.3f64..0.3),
        (0.7f64..1.3, -0.3f64..0.3, -0.3f64..0.3, 0.7f64..1.3),
        (-1.0f64..1.0, -1.0f64..1.0, -0.1f64..0.1, -0.1f64..0.1),
        (0usize..1000, any::<bool>()),
        proptest::collection::vec((0usize..1000, 0usize..2, 0usize..HOSTILE.len()), 0..3),
        any::<u8>(),
    )
        .prop_map(
            |(
                n,
                coef,
                scale,
                (cx, cy),
                (a, b, c, d),
                (px, py, tx, ty),
                (roll, rev),
                hostile,
                sel,
            )| {
                let desired = blob(n, &coef, scale, cx, cy);
                let mut current: Vec<Point2> = (0..n)
                    .map(|m| {
                        let p = desired[(m + n - roll % n) % n];
                        let w = 1.0 + px * p[0] + py * p[1];
                        [
                            (a * p[0] + b * p[1] + tx) / w,
                            (c * p[0] + d * p[1] + ty) / w,
                        ]
                    })
                    .collect();
                if rev {
                    current.reverse();
                }
                let mut desired = desired;
                for (i, coord, h) in hostile {
                    let target = if i % 3 == 0 {
                        &mut desired
                    } else {
                        &mut current
                    };
                    let k = i % n;
                    target[k][coord] = HOSTILE[h];
                }
                Case {
                    desired,
                    current,
                    selector: sel,
                }
            },
        )
}

fn finite(v: &Twist) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn mode(sel: u8) -> InteractionMode {
    [
        InteractionMode::Desired,
        InteractionMode::Current,
        InteractionMode::Mean,
    ][sel as usize % 3]
}

fn method(sel: u8) -> ShiftMethod {
    [
        ShiftMethod::Affine,
        ShiftMethod::Similarity,
        ShiftMethod::Phase,
    ][(sel / 3) as usize % 3]
}

fn dof(sel: u8) -> DofMask {
    if sel % 4 == 0 {
        DofMask([true, true, true, true, false, true])
    } else {
        DofMask::all()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn shift_search_never_panics_and_ok_is_finite(case in cases()) {
        for sel in 0..3u8 {
            let m = method(sel * 3);
            if let Ok(e) = estimate_shift(&case.current, &case.desired, m, sel != 1, None) {
                prop_assert!(e.shift < case.desired.len());
                prop_assert!(e.offset.is_finite() && e.score.is_finite() && e.rotation.is_finite(), "{e:?}");
            }
        }
    }

    #[test]
    fn rotation_estimate_never_panics_and_ok_is_finite(case in cases()) {
        let axes = [Axes([true, true, false]), Axes([true, false, true]), Axes([true, true, true])]
            [case.selector as usize % 3];
        let model = RotationModel::parse(
            ["pure", "rotation", "scale", "affine", "general"][case.selector as usize % 5], axes,
        ).expect("a model name");
        let opts = RotationOptions { axes, model, max_iterations: 20, ..RotationOptions::default() };
        if let Ok(e) = estimate_rotation(&case.current, &case.desired, &opts) {
            prop_assert!(e.matrix.iter().all(|v| v.is_finite()), "{e:?}");
            prop_assert!(e.theta_u.iter().all(|v| v.is_finite()) && e.scale.is_finite(), "{e:?}");
        }
    }

    #[test]
    fn point_laws_never_panic_and_ok_velocities_are_finite(case in cases()) {
        let s = case.selector;
        let z = Depths::Uniform(1.0);
        if let Ok(mut law) = Ibvs::new(&case.desired, z.clone(), so(mode(s), dof(s))) {
            if let Ok(v) = law.velocity(&case.current, None) {
                prop_assert!(finite(&v), "IBVS {v:?}");
            }
        }
        let k = if s % 2 == 0 { None } else { Some(1 + s as usize % case.desired.len()) };
        if let Ok(mut law) =
            FourierIbvs::new(&case.desired, z.clone(), FourierOptions { servo: so(mode(s), dof(s)), frequencies: k, weights: None })
        {
            if let Ok(v) = law.velocity(&case.current, None) {
                prop_assert!(finite(&v), "FourierIBVS {v:?}");
            }
        }
        if let Ok(mut law) = PathFollowingServo::new(&case.desired, z, &[], PathOptions::default()) {
            let pose = nalgebra::Matrix4::identity();
            if let Ok(v) = law.velocity(&case.current, Some(&pose)) {
                prop_assert!(finite(&v), "PathFollowing {v:?}");
                prop_assert!(law.desired_velocity().iter().all(|x| x.is_finite()));
            }
        }
    }

    #[test]
    fn correspondence_free_laws_never_panic_and_ok_velocities_are_finite(case in cases()) {
        let s = case.selector;
        let z = Depths::Uniform(1.0);
        if let Ok(mut law) = CorrespondenceFreeIbvs::new(
            &case.desired, z.clone(), CorrespondenceFreeOptions { servo: so(mode(s), dof(s)), shift_method: method(s), subsample: s % 2 == 0 },
        ) {
            if let Ok(v) = law.velocity(&case.current, None) {
                prop_assert!(finite(&v), "CorrespondenceFree {v:?}");
            }
        }
        let d = dof(s);
        for source in [RotationSource::Fourier, RotationSource::Homography] {
            let shift = match s % 3 {
                0 => Correspondence::Shift(method(s)),
                1 => Correspondence::default(),
                _ => Correspondence::Given,
            };
            if let Ok(mut law) =
                StraightLineServo::new(&case.desired, z.clone(), StraightLineOptions { servo: ServoOptions { dof: d, ..StraightLineOptions::default().servo }, source, correspondence: shift, ..StraightLineOptions::default() })
            {
                if let Ok(v) = law.velocity(&case.current) {
                    prop_assert!(finite(&v), "StraightLine {source:?} {v:?}");
                }
            }
        }
    }

    #[test]
    fn moment_and_pbvs_laws_never_panic_and_ok_values_are_finite(case in cases()) {
        let s = case.selector;
        if let Ok(m) = polygon_moments(&case.current, (s % 9) as usize) {
            prop_assert!(m.iter().all(|v| v.is_finite()) && m[0] > 0.0);
        }
        let plane = Plane { a: 0.1 * (s % 3) as f64, b: -0.05, c: 1.0 };
        let pair = [(s as usize) % INVARIANT_NAMES.len(), (s as usize / 9) % INVARIANT_NAMES.len()];
        if pair[0] != pair[1] {
            if let Ok(f) = moment_features(&case.current, &plane, 0.01, 1.0, pair, 1 + (s as usize) % 6) {
                prop_assert!(f.values.iter().all(|v| v.is_finite()));
                prop_assert!(f.interaction.iter().all(|v| v.is_finite()));
            }
        }
        if let Ok(mut law) =
            MomentsServo::new(&case.desired, 1.0, MomentsOptions { servo: so(mode(s), dof(s)), ..MomentsOptions::default() })
        {
            if let Ok(v) = law.velocity(&case.current, Some(&plane)) {
                prop_assert!(finite(&v), "Moments {v:?}");
            }
        }
        if let Ok(mut law) = Pbvs::new(PbvsOptions { servo: so(InteractionMode::Desired, dof(s)), plane: Some((Vector3::z(), 1.0)) }) {
            if let Ok(v) = law.velocity_from_points(&case.current, &case.desired) {
                prop_assert!(finite(&v), "PBVS {v:?}");
            }
        }
    }
}

fn so(interaction: InteractionMode, dof: DofMask) -> ServoOptions {
    ServoOptions {
        interaction,
        dof,
        ..ServoOptions::default()
    }
}
