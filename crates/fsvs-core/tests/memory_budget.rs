//! The memory each public entry point reserves up front ([`fsvs_core::memory::reserve`],
//! the call's peak working set) covers what it then allocates: a counting global
//! allocator (per thread) measures the peak of live bytes during the call, which must
//! not exceed the largest reservation the call made. Sizes include a prime (rustfft's
//! Bluestein plans) and a power of two.
#![allow(clippy::expect_used)] // a failed expectation fails the test

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fsvs_core::contour::{orient, resample};
use fsvs_core::correspondence::Correspondence;
use fsvs_core::descriptors::{fourier_descriptors, fractional_shift, inverse_fourier_descriptors};
use fsvs_core::geometry::{estimate_homography, project_points, warp_rotation};
use fsvs_core::image::extract::{extract_outline, ExtractOptions};
use fsvs_core::image::render::{render_polygons, RenderOptions};
use fsvs_core::image::ImageView;
use fsvs_core::interaction::{interaction_matrix, pseudo_inverse, Depths};
use fsvs_core::laws::{
    contour_normals, CorrespondenceFreeIbvs, FourierIbvs, Ibvs, MomentsServo, NormalContourIbvs,
    PathFollowingServo, PathOptions, StraightLineOptions, StraightLineServo,
};
use fsvs_core::memory::{set_probe, take_largest_reserve};
use fsvs_core::moments::polygon_moments;
use fsvs_core::registration::{register_contours, ContourRegistration};
use fsvs_core::rotation::{estimate_rotation, taylor_warp, RotationOptions};
use fsvs_core::shift::{estimate_shift, shift_scores, ShiftMethod};
use fsvs_core::Point2;
use nalgebra::{Matrix3, Matrix4, Vector3};

struct Peak;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn add(d: isize) {
    // `try_with`: the thread-locals may be gone while a thread exits
    let _ = LIVE.try_with(|l| {
        let v = l.get() + d;
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            add(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

/// The peak of live bytes above the start during `f` (the probe of `reserve` off:
/// it would count itself), and the largest reservation.
fn measure<R>(f: impl FnOnce() -> R) -> (usize, usize, R) {
    set_probe(false);
    let _ = take_largest_reserve();
    let start = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(start));
    let r = f();
    let peak = PEAK.with(|p| p.get()) - start;
    (peak.max(0) as usize, take_largest_reserve(), r)
}

fn contour(n: usize, phase: f64, scale: f64) -> Vec<Point2> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64 + phase;
            let r = scale * 0.08 * (1.0 + 0.2 * (2.0 * t).cos() + 0.1 * (3.0 * t).sin());
            [r * t.cos() + 0.01, r * t.sin()]
        })
        .collect()
}

/// (entry point, measured peak, bytes it may allocate: its reservation, or for a call
/// that only fills a fallibly allocated output, that output's size)
type Check = (&'static str, usize, usize);

fn check_all(n: usize) -> Vec<Check> {
    let d = contour(n, 0.0, 1.0);
    let c = contour(n, 0.3, 1.05);
    let z = || Depths::Uniform(1.0);
    let mut out: Vec<Check> = Vec::new();
    macro_rules! m {
        ($name:expr, $e:expr) => {
            m!($name, $e, 0)
        };
        // `output`: the bytes per point of an output the call allocates with `try_vec`
        ($name:expr, $e:expr, $output:expr) => {{
            let (peak, reserved, r) = measure(|| $e);
            assert!(r.is_ok(), "{}: {:?}", $name, r.err());
            out.push(($name, peak, reserved.max($output * n)));
            r.ok()
        }};
    }
    if let Some(mut law) = m!("Ibvs::new", Ibvs::new(&d, z(), Default::default())) {
        m!("Ibvs::velocity", law.velocity(&c, None));
    }
    if let Some(mut law) = m!(
        "FourierIbvs::new",
        FourierIbvs::new(&d, z(), Default::default())
    ) {
        m!("FourierIbvs::velocity", law.velocity(&c, None));
    }
    if let Some(mut law) = m!(
        "CorrespondenceFreeIbvs::new",
        CorrespondenceFreeIbvs::new(&d, z(), Default::default())
    ) {
        m!("CorrespondenceFreeIbvs::velocity", law.velocity(&c, None));
        let longer = contour(n + n / 2 + 1, 0.1, 1.0);
        m!(
            "CorrespondenceFreeIbvs::velocity (longer)",
            law.velocity(&longer, None)
        );
    }
    if let Some(mut law) = m!(
        "NormalContourIbvs::new",
        NormalContourIbvs::new(&d, z(), Default::default())
    ) {
        m!("NormalContourIbvs::velocity", law.velocity(&c, None));
    }
    if let Some(mut law) = m!(
        "StraightLineServo::new",
        StraightLineServo::new(&d, z(), Default::default())
    ) {
        m!("StraightLineServo::velocity", law.velocity(&c));
    }
    for correspondence in [
        Correspondence::Given,
        Correspondence::Shift(ShiftMethod::Affine),
    ] {
        let opts = StraightLineOptions {
            correspondence,
            ..Default::default()
        };
        m!(
            "StraightLineServo::new (given/shift)",
            StraightLineServo::new(&d, z(), opts)
        );
        let opts = PathOptions {
            correspondence,
            ..Default::default()
        };
        m!(
            "PathFollowingServo::new (given/shift)",
            PathFollowingServo::new(&d, z(), &[Matrix4::identity()], opts)
        );
    }
    let waypoints = [Matrix4::identity()];
    if let Some(mut law) = m!(
        "PathFollowingServo::new",
        PathFollowingServo::new(&d, z(), &waypoints, Default::default())
    ) {
        m!("PathFollowingServo::velocity", law.velocity(&c, None));
    }
    if let Some(mut law) = m!(
        "MomentsServo::new",
        MomentsServo::new(&d, 1.0, Default::default())
    ) {
        m!("MomentsServo::velocity", law.velocity(&c, None));
    }
    if let Some(mut reg) = m!(
        "ContourRegistration::new",
        ContourRegistration::new(&d, Default::default())
    ) {
        m!("ContourRegistration::register", reg.register(&c));
    }
    m!(
        "register_contours",
        register_contours(&c, &d, Default::default())
    );
    m!(
        "estimate_rotation",
        estimate_rotation(&c, &d, &RotationOptions::default())
    );
    m!(
        "taylor_warp",
        taylor_warp(&d, &Vector3::new(0.01, 0.02, 0.03), 2),
        16
    );
    m!(
        "estimate_shift",
        estimate_shift(&c, &d, ShiftMethod::Affine, true, None)
    );
    m!("shift_scores", shift_scores(&c, &d, ShiftMethod::Affine));
    m!("fourier_descriptors", fourier_descriptors(&d));
    if let Ok(z) = fourier_descriptors(&d) {
        m!(
            "inverse_fourier_descriptors",
            inverse_fourier_descriptors(&z)
        );
    }
    m!("fractional_shift", fractional_shift(&d, 0.5));
    m!("resample", resample(&d, n), 16);
    m!("orient", orient(&d), 16);
    m!("contour_normals", contour_normals(&d), 16);
    m!("interaction_matrix", interaction_matrix(&d, &z()));
    if let Ok(l) = interaction_matrix(&d, &z()) {
        m!("pseudo_inverse", pseudo_inverse(&l, 1e-6));
        m!(
            "pseudo_inverse (wide)",
            pseudo_inverse(&l.transpose(), 1e-6)
        );
        let k = (n as f64).sqrt() as usize;
        let square = nalgebra::DMatrix::from_fn(k, k, |i, j| {
            ((i * 7 + j * 13) % 17) as f64 + if i == j { 20.0 } else { 0.0 }
        });
        m!("pseudo_inverse (square)", pseudo_inverse(&square, 1e-6));
    }
    let obj: Vec<[f64; 3]> = d.iter().map(|p| [p[0], p[1], 0.0]).collect();
    let mut t = Matrix4::identity();
    t[(2, 3)] = 1.0;
    m!("project_points", project_points(&t, &obj), 24);
    m!("estimate_homography", estimate_homography(&c, &d));
    m!("warp_rotation", warp_rotation(&d, &Matrix3::identity()), 16);
    m!("polygon_moments", polygon_moments(&d, 3));
    out
}

#[test]
fn every_entry_point_reserves_its_peak() {
    let mut failures = Vec::new();
    // a prime (rustfft's Bluestein plan) and a power of two; larger in a release build
    let sizes: &[usize] = if cfg!(debug_assertions) {
        &[1031, 4096]
    } else {
        &[4099, 65536, 100_003]
    };
    for &n in sizes {
        for (name, peak, reserved) in check_all(n) {
            println!(
                "{n:>7} {name:<45} peak {:>8.1} B/pt reserved {:>8.1} B/pt",
                peak as f64 / n as f64,
                reserved as f64 / n as f64
            );
            // O(1) allocations (plans' twiddle caches of small factors, errors) below 64 KiB
            if peak > reserved + (64 << 10) {
                failures.push(format!(
                    "{name} at N = {n}: peak {peak} B > reserved {reserved} B"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn images_reserve_their_peak() {
    let (w, h) = if cfg!(debug_assertions) {
        (301, 257)
    } else {
        (1201, 997)
    };
    let (fw, fh) = (w as f64, h as f64);
    let square: Vec<Point2> = vec![
        [0.25 * fw, 0.25 * fh],
        [0.75 * fw, 0.26 * fh],
        [0.73 * fw, 0.7 * fh],
        [0.27 * fw, 0.72 * fh],
    ];
    let opts = RenderOptions {
        blur_sigma: 1.5,
        ..Default::default()
    };
    let (peak, reserved, img) = measure(|| render_polygons(&[&square], w, h, &opts, None));
    println!(
        "render_polygons peak {:.2} B/px reserved {:.2} B/px",
        peak as f64 / (w * h) as f64,
        reserved as f64 / (w * h) as f64
    );
    assert!(
        peak <= reserved + (64 << 10),
        "render: peak {peak} > reserved {reserved}"
    );
    let img = img.expect("render");
    let view = ImageView::new(&img, w, h, w).expect("view");
    // a noisy image: many regions, long boundaries
    let mut state = 12345u64;
    let noisy: Vec<u8> = img
        .iter()
        .map(|&v| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            v.saturating_add(((state >> 33) % 60) as u8)
        })
        .collect();
    let checker: Vec<u8> = (0..w * h)
        .map(|i| {
            if (i % w / 2 + i / w / 2) % 2 == 0 {
                40
            } else {
                220
            }
        })
        .collect();
    let fine: Vec<u8> = (0..w * h)
        .map(|i| if (i % w + i / w) % 2 == 0 { 40 } else { 220 })
        .collect();
    let binary: Vec<u8> = noisy
        .iter()
        .map(|&v| if v % 2 == 0 { 30 } else { 230 })
        .collect();
    for (what, pixels) in [
        ("noisy", &noisy),
        ("checker", &checker),
        ("fine checker", &fine),
        ("binary noise", &binary),
    ] {
        let view = ImageView::new(pixels, w, h, w).expect("view");
        let (peak, reserved, _) = measure(|| extract_outline(view, &ExtractOptions::default()));
        println!(
            "extract_outline({what}) peak {:.2} B/px reserved {:.2} B/px",
            peak as f64 / (w * h) as f64,
            reserved as f64 / (w * h) as f64
        );
        assert!(
            peak <= reserved + (64 << 10),
            "extract {what}: peak {peak} > reserved {reserved}"
        );
    }
    for sigma in [0.0, 2.0, 10.0] {
        let opts = ExtractOptions {
            smooth_sigma: sigma,
            ..Default::default()
        };
        let (peak, reserved, r) = measure(|| extract_outline(view, &opts));
        println!(
            "extract_outline(sigma {sigma}) peak {:.2} B/px reserved {:.2} B/px",
            peak as f64 / (w * h) as f64,
            reserved as f64 / (w * h) as f64
        );
        assert!(r.is_ok(), "{:?}", r.err());
        assert!(
            peak <= reserved + (64 << 10),
            "extract: peak {peak} > reserved {reserved}"
        );
    }
}
