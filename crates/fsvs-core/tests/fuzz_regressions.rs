//! Regression tests for the inputs that fuzzing (`fuzz/`, cargo-fuzz) and the
//! bad-input probes (`tests/test_errors.py`) found to crash the core or to give
//! a wrong kind of answer. Each test replays one input through the public API
//! and checks the documented behaviour: an error, never a panic, an abort or a
//! non-finite `Ok`. See docs/reliability.md for the list.

// Test code: a failed expectation is a test failure.
#![allow(clippy::expect_used, clippy::panic, clippy::unwrap_used)]

use fsvs_core::camera::{CameraError, CameraIntrinsics};
use fsvs_core::contour::{self, ContourError};
use fsvs_core::correspondence::Correspondence;
use fsvs_core::geometry::{self, GeometryError};
use nalgebra::Vector3;

fn blob(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let r = 0.1 * (1.0 + 0.1 * (2.0 * t).cos() - 0.08 * (3.0 * t).sin());
            [r * t.cos(), r * t.sin()]
        })
        .collect()
}

/// `resample(points, 10^12)` allocated 16 TB before validating `n` and aborted
/// the process ("memory allocation of 16000000000000 bytes failed"), which in
/// Python killed the interpreter: `fsvs.resample_contour(d, 10**12)`.
#[test]
fn resample_with_a_huge_count_is_an_error_not_an_abort() {
    let d = blob(32);
    for n in [contour::MAX_POINTS + 1, 1_000_000_000_000, usize::MAX] {
        match contour::resample(&d, n) {
            Err(ContourError::CountTooLarge { max, got }) => {
                assert_eq!((max, got), (contour::MAX_POINTS, n));
            }
            other => panic!("n = {n}: expected CountTooLarge, got {other:?}"),
        }
    }
    // the points are validated first, before any allocation
    let mut bad = d.clone();
    bad[3][0] = f64::NAN;
    assert!(matches!(
        contour::resample(&bad, usize::MAX),
        Err(ContourError::NonFinite { .. })
    ));
    // the largest count in range still works (a smaller one, to keep the test fast)
    assert_eq!(contour::resample(&d, 1 << 16).map(|r| r.len()), Ok(1 << 16));
}

/// A subnormal focal length was accepted and `pixels_to_normalized` returned
/// `inf` (`(u − cx)/fx` with `fx = 1e-320`); a huge focal length times a finite
/// point overflowed the same way in `normalized_to_pixels`.
#[test]
fn camera_rejects_subnormal_focal_lengths_and_reports_overflow() {
    assert!(matches!(
        CameraIntrinsics::new(1e-320, 800.0, 320.0, 240.0),
        Err(CameraError::BadFocal { name: "fx", .. })
    ));
    assert!(matches!(
        CameraIntrinsics::new(800.0, 5e-324, 320.0, 240.0),
        Err(CameraError::BadFocal { name: "fy", .. })
    ));
    let cam = CameraIntrinsics::new(1e300, 800.0, 320.0, 240.0).expect("valid intrinsics");
    assert!(matches!(
        cam.normalized_to_pixels(&[[0.0, 0.0], [1e10, 0.1]]),
        Err(CameraError::Overflow {
            name: "points",
            index: 1
        })
    ));
    let cam = CameraIntrinsics::new(1e-300, 800.0, 320.0, 240.0).expect("valid intrinsics");
    assert!(matches!(
        cam.pixels_to_normalized(&[[1e10, 0.0]]),
        Err(CameraError::Overflow {
            name: "pixels",
            index: 0
        })
    ));
    let cam = CameraIntrinsics::new(800.0, 800.0, 320.0, 240.0).expect("valid intrinsics");
    let px = cam.normalized_to_pixels(&[[0.1, -0.2]]).expect("finite");
    assert_eq!(px, vec![[400.0, 80.0]]);
}

/// `so3_exp([1e200, 0, 0])` was rejected with "the rotation angle inf rad is too
/// large": ‖θu‖² overflowed. The message now shows the angle given.
#[test]
fn huge_rotation_vectors_report_their_angle() {
    for (w, angle) in [
        (Vector3::new(1e200, 0.0, 0.0), 1e200),
        (Vector3::new(0.0, -3e300, 4e300), 5e300),
        (Vector3::new(f64::MAX, f64::MAX, 0.0), f64::INFINITY),
    ] {
        match geometry::check_rotation_vector(&w, "theta_u") {
            Err(GeometryError::AngleTooLarge { value, .. }) => {
                assert!(
                    value == angle || (value - angle).abs() <= 1e-12 * angle,
                    "{value} vs {angle}"
                );
            }
            other => panic!("{w:?}: expected AngleTooLarge, got {other:?}"),
        }
    }
    assert!(geometry::check_rotation_vector(&Vector3::new(0.0, 0.0, 1e6), "w").is_ok());
    assert!(geometry::check_rotation_vector(&Vector3::zeros(), "w").is_ok());
    assert!(geometry::check_rotation_vector(&Vector3::new(5e-324, 0.0, 0.0), "w").is_ok());
}

/// `so3_log` of an exact half-turn (the matrix-exponential series of `π·e_x`)
/// returned `θ = π − 2.1e-8`: `acos` of `(tr R − 1)/2` loses half the digits
/// near π. Found by the Python property test `test_log_near_pi_is_stable`.
#[test]
fn so3_log_is_accurate_at_a_half_turn() {
    let pi = std::f64::consts::PI;
    // the series' rounding: R - Rᵀ of ±2.2e-16 around the half-turn about x
    let e = f64::EPSILON;
    let r = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, -e, 0.0, e, -1.0);
    let w = geometry::so3_log(&r);
    assert!((w.norm() - pi).abs() < 1e-14, "{w:?}");
    let back = geometry::so3_exp(&w);
    assert!((back - r).amax() < 1e-14, "{back} vs {r}");
    for eps in [0.0, 1e-12, 1e-9, 1e-7, 1e-4] {
        for axis in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.6, -0.8),
            Vector3::new(1.0, 1.0, 1.0).normalize(),
        ] {
            let r = geometry::so3_exp(&(axis * (pi - eps)));
            let w = geometry::so3_log(&r);
            assert!(
                (geometry::so3_exp(&w) - r).amax() < 1e-14,
                "eps {eps}, axis {axis:?}"
            );
        }
    }
}

/// Fuzzing (target `shift`, input `fuzz/regressions/shift/collinear-far-desired-nan-scores`):
/// a desired contour of 101 points on the horizontal line `y = 1e155` passed
/// validation, because the mean of the y's rounds (`1e155 − mean ≈ 1e139 ≠ 0`)
/// and the area about the mean looked like `1e138 > 1e-10·extent²`. The affine
/// shift search then inverted a singular `G` and returned NaN scores.
#[test]
fn a_collinear_contour_far_from_the_origin_is_degenerate() {
    use fsvs_core::shift::{ShiftEstimator, ShiftMethod};
    let line: Vec<[f64; 2]> = (0..101)
        .map(|i| [0.021181 - 0.00125643564 * i as f64, 1e155])
        .collect();
    assert!(matches!(
        contour::validate(&line, "desired"),
        Err(ContourError::Degenerate { .. })
    ));
    for method in [
        ShiftMethod::Affine,
        ShiftMethod::Similarity,
        ShiftMethod::Phase,
    ] {
        assert!(ShiftEstimator::new(&line, method).is_err(), "{method:?}");
    }
    // a genuine contour far from the origin is still valid, with the right sign
    let far: Vec<[f64; 2]> = blob(101).iter().map(|p| [p[0] + 1e6, p[1] - 3e5]).collect();
    let area = contour::validate(&far, "points").expect("a valid contour");
    let near = contour::validate(&blob(101), "points").expect("a valid contour");
    assert!((area - near).abs() <= 1e-6 * near.abs(), "{area} vs {near}");
    let mut rev = far.clone();
    rev.reverse();
    assert!(contour::validate(&rev, "points").expect("valid") < 0.0);
}

/// Fuzzing (target `path_following`, input
/// `fuzz/regressions/path_following/huge-cdMc-translation-non-finite-desired-twist`):
/// a finite `cdMc` with translation `f64::MAX` passed `check_pose`, the desired
/// twist `λ·Rᵀ(t_W − t_C)` overflowed to `−inf`, and `velocity` still returned
/// `Ok` (with the non-finite twist and a NaN cosine in the diagnostics). It is an
/// error now.
#[test]
fn path_following_rejects_a_pose_whose_desired_twist_overflows() {
    use fsvs_core::geometry::compose;
    use fsvs_core::interaction::Depths;
    use fsvs_core::laws::{PathError, PathFollowingServo, PathOptions};
    let d = blob(32);
    let current: Vec<[f64; 2]> = d
        .iter()
        .map(|p| [p[0] * 1.02 + 0.001, p[1] * 1.02])
        .collect();
    let mut law = PathFollowingServo::new(&d, Depths::Uniform(1.0), &[], PathOptions::default())
        .expect("a valid law");
    let r = geometry::so3_exp(&Vector3::new(0.3, -0.2, 1.0));
    let far = compose(&r, &Vector3::new(f64::MAX, f64::MAX, f64::MAX));
    match law.velocity(&current, Some(&far)) {
        Err(PathError::NonFiniteTwist { waypoint: 0, .. }) => {}
        other => panic!("expected NonFiniteTwist, got {other:?}"),
    }
    // a far but representable pose still gives a finite velocity
    let ok = compose(&r, &Vector3::new(1e100, 0.0, 0.0));
    let v = law.velocity(&current, Some(&ok)).expect("finite");
    assert!(v.iter().all(|x| x.is_finite()));
    assert!(law.desired_velocity().iter().all(|x| x.is_finite()));
}

/// The bad-input table (`docs/scripts/bad_inputs.py`): a rejected subnormal depth
/// or focal length was printed with `{}` as `0.000…` (330 digits). The messages
/// show the value as Rust's shortest round-trip form now (`1e-320`).
#[test]
fn messages_show_subnormal_values_readably() {
    use fsvs_core::interaction::Depths;
    let depth = Depths::Uniform(1e-320).check(8).map_err(|e| e.to_string());
    let msg = depth.expect_err("a subnormal depth is rejected");
    assert!(msg.contains("got 1e-320") && msg.len() < 100, "{msg}");
    let cam = CameraIntrinsics::new(5e-324, 1.0, 0.0, 0.0).map_err(|e| e.to_string());
    let msg = cam.expect_err("a subnormal focal length is rejected");
    assert!(msg.contains("got 5e-324") && msg.len() < 100, "{msg}");
}

/// Fuzzing (target `descriptors`, input `fuzz/regressions/descriptors/area-overflow-accepted`):
/// 287 points at the origin and two at `(−1e155, 0)`, `(0, −1e155)` passed
/// `validate` with an area of `inf` (`1e-10·d·d` is still finite, and
/// `inf > 2e300`): a contour whose area overflows is rejected now.
#[test]
fn a_contour_whose_area_overflows_is_rejected() {
    let mut p = vec![[-0.0, 0.0]; 289];
    p[69] = [-1e155, 0.0];
    p[70] = [-0.0, -1e155];
    assert!(contour::signed_area(&p).is_infinite());
    match contour::validate(&p, "points") {
        Err(ContourError::TooLarge { name: "points", .. }) => {}
        other => panic!("expected TooLarge, got {other:?}"),
    }
    assert!(contour::centroid(&p).is_err() && contour::orient(&p).is_err());
    // the same shape at 1e150 is fine
    let q: Vec<[f64; 2]> = p.iter().map(|v| [v[0] * 1e-5, v[1] * 1e-5]).collect();
    assert!(contour::validate(&q, "points").is_ok_and(|a| a.is_finite() && a > 0.0));
}

/// Fuzzing (target `ibvs`, input `fuzz/regressions/ibvs/huge-desired-error-rms-harness`,
/// desired points with `y = f64::MAX`): `interaction_matrix` returned `Ok` with an
/// `inf` entry (`1 + y²` overflows for `|y| > 1.3e154`). It is an error now.
#[test]
fn interaction_matrix_of_finite_but_huge_points_is_an_error() {
    use fsvs_core::interaction::{interaction_matrix, Depths, InteractionError};
    let mut p = blob(16);
    p[0][1] = 1e200;
    assert!(matches!(
        interaction_matrix(&p, &Depths::Uniform(1.0)),
        Err(InteractionError::NotFinite)
    ));
    p[0][1] = 1e150;
    let l = interaction_matrix(&p, &Depths::Uniform(1.0)).expect("representable");
    assert!(l.iter().all(|v| v.is_finite()));
    // x/Z overflows for a tiny (but not subnormal) depth and a huge x
    let mut q = blob(16);
    q[3][0] = 1e300;
    assert!(interaction_matrix(&q, &Depths::Uniform(1e-10)).is_err());
}

/// Runs `f` on another thread and fails if it takes more than 20 s (a hang).
fn within_20_s<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(20))
        .expect("the call hung (no result within 20 s)")
}

/// Fuzzing (target `straight_line`, input
/// `fuzz/regressions/straight_line/homography-svd-never-converges`): a current
/// contour with `y ≈ 8e307` made the Hartley normalization overflow, and
/// nalgebra's `SVD::new` (no iteration cap) never returned on the NaN normal
/// matrix: `StraightLineServo::velocity` (homography estimator) hung for good.
/// The DLT system is checked and every SVD in the core has an iteration cap now.
#[test]
fn homography_of_huge_points_is_an_error_not_a_hang() {
    use fsvs_core::interaction::Depths;
    use fsvs_core::laws::{RotationSource, StraightLineOptions, StraightLineServo};
    let d = blob(64);
    let current: Vec<[f64; 2]> = d
        .iter()
        .map(|p| [p[0] * 0.5 + 0.1, (p[1] + 0.3) * 8e307])
        .collect();
    let (c1, d1) = (current.clone(), d.clone());
    let h = within_20_s(move || geometry::estimate_homography(&c1, &d1));
    assert!(matches!(h, Err(GeometryError::Homography(_))), "{h:?}");
    let v = within_20_s(move || {
        let mut law = StraightLineServo::new(
            &d,
            Depths::Uniform(1.0),
            StraightLineOptions {
                source: RotationSource::Homography,
                correspondence: Correspondence::Given,
                ..StraightLineOptions::default()
            },
        )
        .expect("a valid law");
        law.velocity(&current)
    });
    assert!(v.is_err(), "{v:?}");
    // non-finite input to the polar factor is an error too (it was an endless SVD)
    let m = nalgebra::Matrix3::from_element(f64::NAN);
    assert!(within_20_s(move || geometry::nearest_rotation(&m)).is_err());
}

/// Fuzzing (target `geometry`, input
/// `fuzz/regressions/geometry/decompose-homography-translation-overflow`): a
/// homography whose first two rows are ~1e-153 (λ tiny) decomposed with a plane
/// distance of 1e300 returned `Ok` with `t = [inf, −inf, inf]`.
#[test]
fn decompose_homography_reports_an_overflowing_translation() {
    // (the values as nalgebra's Debug prints them: column by column)
    let h = nalgebra::Matrix3::from_column_slice(&[
        -1.7775471360996112e-153,
        9.298942363451143e-154,
        1.7310800010516033e-153,
        3.407686359932243e-154,
        -1.5471163763437505e-153,
        2.4473952610883117e-153,
        0.019923856196657937,
        -0.9997969926960462,
        0.003002224208343038,
    ]);
    let n = Vector3::new(2.2250738585072014e-308, 0.0, 1.0);
    assert!(matches!(
        geometry::decompose_homography(&h, &n, 1e300),
        Err(GeometryError::Homography(_))
    ));
    // a plain homography still decomposes: H = R + t nᵀ/d
    let r = geometry::so3_exp(&Vector3::new(0.1, -0.2, 0.05));
    let t = Vector3::new(0.02, -0.01, 0.05);
    let ez = Vector3::z();
    let h = r + t * ez.transpose();
    let (rr, tt) = geometry::decompose_homography(&h, &ez, 1.0).expect("decomposes");
    assert!(
        (rr - r).amax() < 1e-12 && (tt - t).amax() < 1e-12,
        "{rr} {tt}"
    );
}
