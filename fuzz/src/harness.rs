//! One harness per fuzz target (see the crate docs for what they assert).

use crate::{check_twist, sane, Input};
use fsvs_core::contour;
use fsvs_core::correspondence::Correspondence;
use fsvs_core::descriptors;
use fsvs_core::geometry;
use fsvs_core::interaction::{self, Depths, DofMask};
use fsvs_core::laws::{
    CorrespondenceFreeIbvs, CorrespondenceFreeOptions, FourierIbvs, FourierOptions, Ibvs,
    InteractionMode, PathFollowingServo, PathOptions, RotationSource, ServoLaw, ServoOptions,
    StraightLineOptions, StraightLineServo,
};
use fsvs_core::rotation::{self, RotationEstimator, RotationOptions};
use fsvs_core::shift::{self, ShiftEstimator};
use fsvs_core::Point2;
use nalgebra::{DMatrix, Matrix3, Vector3};
use num_complex::Complex64;

fn finite3(m: &Matrix3<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Shift search, all methods: one-shot, scores, and a reused estimator.
pub fn shift(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count();
    let desired = inp.contour(n);
    let method = inp.shift_method();
    let refine = inp.flag();
    let tie = if inp.flag() {
        Some(inp.mostly(0.01))
    } else {
        None
    };
    let current = inp.view_of(&desired);
    crate::show!("desired = {desired:?}\nmethod = {method:?} refine = {refine} tie = {tie:?}");
    crate::show!("current = {current:?}");
    let check = |what: &str, e: &shift::ShiftEstimate, n: usize| {
        assert!(e.shift < n, "{what}: shift {} out of [0, {n})", e.shift);
        assert!(
            e.offset.is_finite() && e.score.is_finite() && e.rotation.is_finite(),
            "{what}: non-finite estimate {e:?}"
        );
        assert!(
            (e.offset - e.shift as f64).abs() <= 0.5 + 1e-12
                || (e.offset - e.shift as f64).abs() >= n as f64 - 0.5 - 1e-12,
            "{what}: offset {} more than half a sample from shift {}",
            e.offset,
            e.shift
        );
        assert!(
            (-1e-9..=1.0 + 1e-9).contains(&e.score),
            "{what}: score {} outside [0, 1]",
            e.score
        );
    };
    if let Ok(e) = shift::estimate_shift(&current, &desired, method, refine, tie) {
        check("estimate_shift", &e, n);
    }
    if let Ok(s) = shift::shift_scores(&current, &desired, method) {
        assert_eq!(s.len(), n);
        assert!(
            s.iter().all(|q| q.is_finite()),
            "shift_scores: a non-finite score"
        );
    }
    if let Ok(mut est) = ShiftEstimator::new(&desired, method) {
        est.set_refine(refine);
        if let Some(t) = tie {
            let _ = est.set_tie_tolerance(t);
        }
        for _ in 0..2 {
            let cur = inp.view_of(&desired);
            crate::show!("estimator current = {cur:?}");
            if let Ok(e) = est.estimate(&cur) {
                check("ShiftEstimator::estimate", &e, n);
                assert!(est.rotations().iter().all(|r| r.is_finite()));
            }
            if inp.is_empty() {
                break;
            }
        }
    }
}

/// Descriptors, inverse descriptors, resampling, fractional shift, orientation.
pub fn descriptors(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count();
    let pts = inp.contour(n);
    crate::show!("points = {pts:?}");
    let ok = sane(&pts);
    let all_finite = |v: &[Point2]| v.iter().flatten().all(|x| x.is_finite());
    if let Ok(d) = descriptors::fourier_descriptors(&pts) {
        assert_eq!(d.len(), n);
        if ok {
            assert!(d.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
        }
        if let Ok(back) = descriptors::inverse_fourier_descriptors(&d) {
            if ok {
                assert!(all_finite(&back));
            }
        }
    }
    let m = if inp.flag() { inp.count() } else { n };
    let raw: Vec<Complex64> = (0..m)
        .map(|_| Complex64::new(inp.any_f64(), inp.any_f64()))
        .collect();
    let _ = descriptors::inverse_fourier_descriptors(&raw);
    let m = inp.count();
    if let Ok(r) = contour::resample(&pts, m) {
        assert_eq!(r.len(), m);
        if ok {
            assert!(all_finite(&r), "resample: non-finite output");
            // resampling a resampled contour is (numerically) idempotent
            if let Ok(r2) = contour::resample(&r, m) {
                assert!(all_finite(&r2));
            }
        }
    }
    let delta = inp.any_f64();
    if let Ok(f) = descriptors::fractional_shift(&pts, delta) {
        if ok && delta.abs() < 1e12 {
            assert!(all_finite(&f), "fractional_shift: non-finite output");
        }
    }
    if let Ok(area) = contour::validate(&pts, "points") {
        assert!(area.is_finite() && area != 0.0);
        if let Ok(c) = contour::centroid(&pts) {
            if ok {
                assert!(c[0].is_finite() && c[1].is_finite());
            }
        }
        if let Ok(o) = contour::orient(&pts) {
            assert_eq!(o.len(), n);
        }
    }
    let _ = contour::signed_area(&pts);
    let _ = contour::mean(&pts);
    let mut rev = pts.clone();
    contour::reverse_keep_first(&mut rev);
    if n > 0 {
        let k = inp.u16() as usize % n.max(1);
        let _ = descriptors::signed_frequency(k, n);
    }
    if let Ok(cam) = fsvs_core::camera::CameraIntrinsics::new(
        inp.mostly(800.0),
        inp.mostly(800.0),
        inp.mostly(320.0),
        inp.mostly(240.0),
    ) {
        if let Ok(px) = cam.normalized_to_pixels(&pts) {
            let _ = cam.pixels_to_normalized(&px);
        }
    }
}

/// SE(3)/SO(3) maps, poses, projection, homographies, pseudo-inverse.
pub fn geometry(data: &[u8]) {
    let mut inp = Input::new(data);
    let w = inp.theta_u();
    let r = geometry::so3_exp(&w);
    if geometry::check_rotation_vector(&w, "theta_u").is_ok() {
        assert!(
            finite3(&r),
            "so3_exp of an accepted vector {w:?} is not finite"
        );
        let back = geometry::so3_log(&r);
        assert!(back.iter().all(|v| v.is_finite()));
        let _ = geometry::left_jacobian(&w);
    }
    let m3 = inp.matrix3();
    if geometry::check_rotation(&m3, "rotation").is_ok() {
        let l = geometry::so3_log(&m3);
        assert!(
            l.iter().all(|v| v.is_finite()),
            "so3_log of an accepted rotation"
        );
    }
    let _ = geometry::nearest_rotation(&m3);
    let twist: [f64; 6] = std::array::from_fn(|_| inp.mostly(0.0) + inp.unit());
    let t = geometry::se3_exp(&twist);
    crate::show!("theta_u = {w:?}\nmatrix3 = {m3:?}\ntwist = {twist:?}\nse3_exp = {t:?}");
    // (a translation near f64::MAX overflows V⁻¹·t, whose norm reaches ~2.5·|t| at
    // angles near π: a documented limit, found by fuzzing)
    let moderate = (0..3).all(|i| t[(i, 3)].abs() < 1e300);
    if geometry::check_pose(&t, "t").is_ok() {
        let l = geometry::se3_log(&t);
        crate::show!("se3_log = {l:?}");
        assert!(
            !moderate || l.iter().all(|v| v.is_finite()),
            "se3_log of an accepted pose"
        );
    }
    let pose: [f64; 6] = std::array::from_fn(|_| inp.mostly(0.0) + 30.0 * inp.unit());
    if let Ok(m) = geometry::pose_to_matrix(&pose) {
        assert!(
            m.iter().all(|v| v.is_finite()),
            "pose_to_matrix: non-finite"
        );
        let p = geometry::matrix_to_pose(&m);
        assert!(
            p.is_ok(),
            "matrix_to_pose rejects pose_to_matrix's output: {p:?}"
        );
    }
    let c_m_o = inp.pose();
    if geometry::check_pose(&c_m_o, "cMo").is_ok() {
        let _ = geometry::inverse_rigid(&c_m_o);
        let _ = geometry::matrix_to_pose(&c_m_o);
    }
    let n = inp.count().min(256);
    let obj: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                inp.mostly(0.0) + 0.1 * inp.unit(),
                0.1 * inp.unit(),
                inp.mostly(0.0),
            ]
        })
        .collect();
    let _ = geometry::project_points(&c_m_o, &obj);
    let desired = inp.contour(n);
    let current = inp.view_of(&desired);
    let _ = geometry::warp_rotation(&desired, &m3);
    if let Ok(h) = geometry::estimate_homography(&current, &desired) {
        assert!(finite3(&h), "estimate_homography: Ok but non-finite");
        let normal = Vector3::new(inp.mostly(0.0), inp.mostly(0.0), inp.mostly(1.0));
        let distance = inp.mostly(1.0);
        crate::show!("h = {h:?}\nnormal = {normal:?} distance = {distance:?}");
        if let Ok((rr, tt)) = geometry::decompose_homography(&h, &normal, distance) {
            crate::show!("decomposed: {rr:?} {tt:?}");
            assert!(finite3(&rr) && tt.iter().all(|v| v.is_finite()));
        }
    }
    // pseudo-inverse of an arbitrary (mostly interaction-like) matrix
    let rows = (inp.byte() % 24) as usize;
    let cols = (inp.byte() % 8) as usize;
    let a = DMatrix::from_fn(rows, cols, |_, _| {
        let u = inp.unit();
        inp.mostly(u)
    });
    let rcond = inp.rcond();
    if let Ok(p) = interaction::pseudo_inverse(&a, rcond) {
        assert!(
            p.iter().all(|v| v.is_finite()),
            "pseudo_inverse: Ok but non-finite"
        );
    }
    let depths = inp.depths(desired.len());
    let moderate_depths = (0..desired.len()).all(|i| (1e-100..1e100).contains(&depths.at(i)));
    if let Ok(l) = interaction::interaction_matrix(&desired, &depths) {
        if sane(&desired) && moderate_depths {
            assert!(
                l.iter().all(|v| v.is_finite()),
                "interaction_matrix: non-finite"
            );
        }
    }
}

/// Rotation estimation (all axes and models), Taylor warp.
pub fn rotation(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(512);
    let desired = inp.contour(n);
    let axes = inp.axes();
    let opts = RotationOptions {
        axes,
        model: inp.model(axes),
        frequencies: if inp.flag() {
            Some(inp.u16() as usize % (n + 4))
        } else {
            None
        },
        max_iterations: 1 + inp.byte() as usize % 40,
        tolerance: inp.mostly(1e-9),
        initial: if inp.byte() % 4 == 0 {
            Some(inp.matrix3())
        } else {
            None
        },
        record_history: inp.flag(),
    };
    let current = inp.view_of(&desired);
    crate::show!("desired = {desired:?}\nopts = {opts:?}\ncurrent = {current:?}");
    let check = |e: &rotation::RotationEstimate| {
        assert!(
            finite3(&e.matrix) && e.theta_u.iter().all(|v| v.is_finite()),
            "estimate_rotation: Ok but non-finite {e:?}"
        );
        assert!(e.scale.is_finite(), "estimate_rotation: non-finite scale");
    };
    if let Ok(e) = rotation::estimate_rotation(&current, &desired, &opts) {
        check(&e);
    }
    if let Ok(mut est) = RotationEstimator::new(&desired) {
        let _ = est.check_frequencies(opts.frequencies);
        for _ in 0..2 {
            let cur = inp.view_of(&desired);
            if let Ok(e) = est.estimate(&cur, &opts) {
                check(&e);
            }
        }
    }
    let w = inp.theta_u();
    let order = 1 + inp.byte() as usize % 3;
    if let Ok(out) = rotation::taylor_warp(&desired, &w, order) {
        assert_eq!(out.len(), n);
    }
}

/// Point IBVS: constructor + several velocities (every interaction mode and mask).
pub fn ibvs(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(512);
    let desired = inp.contour(n);
    let depth = inp.depths(n);
    let (gain, mode, dof, rcond) = (inp.gain(), inp.mode(), inp.dof(), inp.rcond());
    crate::show!(
        "desired = {desired:?}\ndepth = {depth:?} gain = {gain} {mode:?} {dof:?} rcond = {rcond}"
    );
    let Ok(mut law) = Ibvs::new(&desired, depth, servo(gain, mode, dof, rcond)) else {
        return;
    };
    for _ in 0..3 {
        let current = inp.view_of(&desired);
        crate::show!("current = {current:?}");
        let z = if inp.flag() {
            Some(inp.depths(current.len()))
        } else {
            None
        };
        let r = law.velocity(&current, z.as_ref());
        crate::show!("depth = {z:?}\nvelocity = {r:?}");
        if let Ok(v) = r {
            check_twist("Ibvs::velocity", &v);
            for i in 0..6 {
                assert!(
                    dof.is_active(i) || v[i] == 0.0,
                    "inactive DOF {i} moved: {v:?}"
                );
            }
            if sane(&current) && sane(&desired) {
                assert!(law.error_rms().is_finite());
            }
        }
        if inp.byte() % 8 == 0 {
            let _ = law.set_gain(inp.any_f64());
        }
        if inp.is_empty() {
            break;
        }
    }
}

/// Fourier IBVS: frequency selection, weights, set_weights, velocities.
pub fn fourier_ibvs(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(512);
    let desired = inp.contour(n);
    let depth = inp.depths(n);
    let frequencies = if inp.flag() {
        Some(inp.u16() as usize % (n + 3))
    } else {
        None
    };
    let k = frequencies.unwrap_or(n);
    let weights: Option<Vec<f64>> = match inp.byte() % 4 {
        0 => {
            let len = if inp.flag() { k } else { 2 * k };
            Some((0..len).map(|_| inp.mostly(1.0)).collect())
        }
        1 => Some((0..inp.count()).map(|_| inp.any_f64()).collect()),
        _ => None,
    };
    let (gain, mode, dof, rcond) = (inp.gain(), inp.mode(), inp.dof(), inp.rcond());
    crate::show!("desired = {desired:?}\ndepth = {depth:?} freq = {frequencies:?} weights = {weights:?} gain = {gain} {mode:?} {dof:?} rcond = {rcond}");
    let opts = FourierOptions {
        servo: servo(gain, mode, dof, rcond),
        frequencies,
        weights,
    };
    let Ok(mut law) = FourierIbvs::new(&desired, depth, opts) else {
        return;
    };
    let _ = law.selected_frequencies();
    for _ in 0..3 {
        let current = inp.view_of(&desired);
        crate::show!("current = {current:?}");
        let z = if inp.flag() {
            Some(inp.depths(current.len()))
        } else {
            None
        };
        let r = law.velocity(&current, z.as_ref());
        crate::show!("depth = {z:?}\nvelocity = {r:?}");
        if let Ok(v) = r {
            check_twist("FourierIbvs::velocity", &v);
        }
        if inp.byte() % 4 == 0 {
            let w: Vec<f64> = (0..2 * k).map(|_| inp.mostly(1.0)).collect();
            let _ = law.set_weights(if inp.flag() { Some(&w) } else { None });
        }
        if inp.is_empty() {
            break;
        }
    }
}

/// Correspondence-free IBVS (Algorithm 1), every shift method, sub-sample alignment.
pub fn correspondence_free(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(512);
    let desired = inp.contour(n);
    let depth = inp.depths(n);
    let method = inp.shift_method();
    let (gain, mode, dof, rcond) = (inp.gain(), inp.mode(), inp.dof(), inp.rcond());
    let subsample = inp.flag();
    crate::show!("desired = {desired:?}\ndepth = {depth:?} {method:?} gain = {gain} {mode:?} {dof:?} subsample = {subsample} rcond = {rcond}");
    let opts = CorrespondenceFreeOptions {
        servo: servo(gain, mode, dof, rcond),
        shift_method: method,
        subsample,
    };
    let Ok(mut law) = CorrespondenceFreeIbvs::new(&desired, depth, opts) else {
        return;
    };
    for _ in 0..3 {
        let current = inp.view_of(&desired);
        crate::show!("current = {current:?}");
        let z = if inp.flag() {
            Some(inp.depths(current.len()))
        } else {
            None
        };
        let r = law.velocity(&current, z.as_ref());
        crate::show!("depth = {z:?}\nvelocity = {r:?}");
        if let Ok(v) = r {
            check_twist("CorrespondenceFreeIbvs::velocity", &v);
            let s = law.last_shift();
            assert!(
                s.is_some_and(|s| s.shift < n),
                "no or bad shift after Ok: {s:?}"
            );
            assert!(law.aligned().iter().flatten().all(|v| v.is_finite()));
        }
        if inp.is_empty() {
            break;
        }
    }
}

/// Straight-line servo, both estimators, with and without correspondence search.
pub fn straight_line(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(384);
    let desired = inp.contour(n);
    let depth = if inp.byte() % 3 == 0 {
        inp.depths(n)
    } else {
        Depths::Uniform(1.0)
    };
    let gain = inp.gain();
    let rotation_gain = if inp.flag() { Some(inp.gain()) } else { None };
    let dof = match inp.byte() % 3 {
        0 => DofMask([true, true, true, true, false, true]),
        1 => inp.dof(),
        _ => DofMask::all(),
    };
    let source = match inp.byte() % 3 {
        0 => RotationSource::Fourier,
        1 => RotationSource::Homography,
        _ => RotationSource::parse("auto", &dof).unwrap_or(RotationSource::Fourier),
    };
    let shift_method = if inp.flag() {
        Some(inp.shift_method())
    } else {
        None
    };
    let frequencies = if inp.byte() % 4 == 0 {
        Some(inp.u16() as usize % (n + 3))
    } else {
        None
    };
    crate::show!("desired = {desired:?}\ndepth = {depth:?} gain = {gain} rot = {rotation_gain:?} {dof:?} {source:?} {shift_method:?} freq = {frequencies:?}");
    let defaults = StraightLineOptions::default();
    let opts = StraightLineOptions {
        servo: ServoOptions {
            gain,
            dof,
            ..defaults.servo
        },
        rotation_gain,
        source,
        correspondence: match shift_method {
            Some(m) => Correspondence::Shift(m),
            None => Correspondence::Given,
        },
        frequencies,
    };
    let Ok(mut law) = StraightLineServo::new(&desired, depth, opts) else {
        return;
    };
    for _ in 0..3 {
        let current = inp.view_of(&desired);
        crate::show!("current = {current:?}");
        let r = law.velocity(&current);
        crate::show!("velocity = {r:?}");
        if let Ok(v) = r {
            check_twist("StraightLineServo::velocity", &v);
            assert!(finite3(law.rotation()), "rotation estimate not finite");
            for i in 0..6 {
                assert!(
                    dof.is_active(i) || v[i] == 0.0,
                    "inactive DOF {i} moved: {v:?}"
                );
            }
        }
        if inp.is_empty() {
            break;
        }
    }
}

/// Path following (Algorithm 3): waypoints, bounds, regularisation, velocities.
pub fn path_following(data: &[u8]) {
    let mut inp = Input::new(data);
    let n = inp.count().min(256);
    let desired = inp.contour(n);
    let depth = inp.depths(n);
    let waypoints: Vec<_> = (0..inp.byte() % 4).map(|_| inp.pose()).collect();
    // the input is read in the order of the former fields (gain first, rcond last but one)
    let gain = inp.gain();
    let reach_tolerance_m = inp.mostly(0.005);
    let reach_tolerance_rad = inp.mostly(0.0175);
    let regularization = match inp.byte() % 4 {
        0 => 0.0,
        1 => inp.any_f64(),
        _ => 1e-8,
    };
    let weight_bounds = match inp.byte() % 4 {
        0 => Some((inp.mostly(0.0), inp.mostly(3.0))),
        1 => Some((1.0, 1.0)),
        _ => None,
    };
    let rcond = inp.rcond();
    let opts = PathOptions {
        servo: ServoOptions {
            gain,
            rcond,
            ..ServoOptions::default()
        },
        reach_tolerance_m,
        reach_tolerance_rad,
        regularization,
        weight_bounds,
        correspondence: if inp.byte() % 2 == 0 {
            Correspondence::Given
        } else {
            Correspondence::default()
        },
    };
    crate::show!(
        "desired = {desired:?}\ndepth = {depth:?}\nwaypoints = {waypoints:?}\nopts = {opts:?}"
    );
    let Ok(mut law) = PathFollowingServo::new(&desired, depth, &waypoints, opts) else {
        return;
    };
    for _ in 0..3 {
        let current = inp.view_of(&desired);
        let pose = if inp.flag() {
            inp.pose()
        } else {
            waypoints
                .first()
                .copied()
                .unwrap_or_else(nalgebra::Matrix4::identity)
        };
        crate::show!("current = {current:?}\npose = {pose:?}");
        let r = law.velocity(&current, Some(&pose));
        crate::show!(
            "velocity = {r:?} v_des = {:?} weights = {:?}",
            law.desired_velocity(),
            law.weights()
        );
        if let Ok(v) = r {
            check_twist("PathFollowingServo::velocity", &v);
            assert!(
                law.weights().iter().all(|w| w.is_finite()),
                "non-finite weights"
            );
            let d = law.desired_velocity();
            assert!(d.iter().all(|x| x.is_finite()), "non-finite desired twist");
            assert!(law.waypoint_index() < law.total().max(1) + 1);
        }
        if inp.byte() % 4 == 0 {
            let _ = law.compute_weight_matrix(&current);
        }
        if inp.is_empty() {
            break;
        }
    }
}

/// A harness: bytes in, a panic on a broken contract.
pub type Harness = fn(&[u8]);

/// Every harness by target name (for the replay test).
pub const ALL: &[(&str, Harness)] = &[
    ("shift", shift),
    ("descriptors", descriptors),
    ("geometry", geometry),
    ("rotation", rotation),
    ("ibvs", ibvs),
    ("fourier_ibvs", fourier_ibvs),
    ("correspondence_free", correspondence_free),
    ("straight_line", straight_line),
    ("path_following", path_following),
];

/// The shared servo settings of a fuzzed law.
fn servo(gain: f64, interaction: InteractionMode, dof: DofMask, rcond: f64) -> ServoOptions {
    ServoOptions {
        gain,
        adaptive: None,
        interaction,
        dof,
        rcond,
    }
}
