//! PyO3 bindings of `fsvs-core`: the module `fsvs._fsvs`.
//!
//! One file per concept; each binding checks shapes, converts, runs the core
//! with the GIL released and Ctrl-C enabled (`interrupt::detach`) and maps the
//! core's errors onto specific `ValueError` subclasses (a refused allocation onto
//! `MemoryError`, an interrupted call onto the signal handler's exception). An
//! argument of the wrong Python type is a `TypeError` naming it (`convert::arg`).
//! No math lives here.
//!
//! A law (and a `ContourRegistration`) keeps its core object behind a mutex
//! ([`servo::Shared`]): one object shared by Python threads runs its calls one
//! at a time, waiting for the lock with the GIL released. Laws deep-copy with
//! their state and pickle by their constructor arguments (`law_pymethods!`).

use pyo3::prelude::*;

mod camera;
mod contour;
mod convert;
mod errors;
mod extract;
mod gain;
mod geometry;
mod interaction;
mod interrupt;
mod laws;
mod moments;
mod normal;
mod path_following;
mod pbvs;
mod registration;
mod render;
mod rotation;
mod servo;
mod shift;
mod straight_line;

/// The compiled core of fsvs.
#[pymodule]
fn _fsvs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add("MAX_RENDER_PIXELS", fsvs_core::image::render::MAX_PIXELS)?;
    m.add("MIN_CONTOUR_POINTS", fsvs_core::contour::MIN_POINTS)?;
    m.add("MIN_FEATURE_POINTS", fsvs_core::contour::MIN_FEATURE_POINTS)?;
    m.add_class::<camera::CameraIntrinsics>()?;
    m.add_class::<shift::ShiftEstimate>()?;
    m.add_class::<rotation::RotationEstimate>()?;
    m.add_class::<gain::AdaptiveGain>()?;
    m.add_class::<laws::Ibvs>()?;
    m.add_class::<laws::FourierIbvs>()?;
    m.add_class::<laws::CorrespondenceFreeIbvs>()?;
    m.add_class::<normal::NormalContourIbvs>()?;
    m.add_class::<straight_line::StraightLineServo>()?;
    m.add_class::<path_following::PathFollowingServo>()?;
    m.add_class::<moments::MomentsServo>()?;
    m.add_class::<pbvs::Pbvs>()?;
    m.add_class::<registration::Registration>()?;
    m.add_class::<registration::ContourRegistration>()?;
    m.add_function(wrap_pyfunction!(registration::register_contours, m)?)?;
    m.add_function(wrap_pyfunction!(registration::contour_pose, m)?)?;
    m.add_function(wrap_pyfunction!(registration::decompose_homography, m)?)?;
    m.add_function(wrap_pyfunction!(registration::target_plane, m)?)?;
    m.add_function(wrap_pyfunction!(extract::contour_outline, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_polygons, m)?)?;
    m.add_function(wrap_pyfunction!(render::distorted_pixels, m)?)?;
    m.add_function(wrap_pyfunction!(moments::polygon_moments, m)?)?;
    m.add_function(wrap_pyfunction!(moments::moment_features, m)?)?;
    m.add_function(wrap_pyfunction!(contour::fourier_descriptors, m)?)?;
    m.add_function(wrap_pyfunction!(contour::inverse_fourier_descriptors, m)?)?;
    m.add_function(wrap_pyfunction!(contour::resample_contour, m)?)?;
    m.add_function(wrap_pyfunction!(contour::contour_area, m)?)?;
    m.add_function(wrap_pyfunction!(contour::contour_centroid, m)?)?;
    m.add_function(wrap_pyfunction!(contour::orient_contour, m)?)?;
    m.add_function(wrap_pyfunction!(contour::fractional_shift, m)?)?;
    m.add_function(wrap_pyfunction!(normal::contour_normals, m)?)?;
    m.add_function(wrap_pyfunction!(shift::estimate_shift, m)?)?;
    m.add_function(wrap_pyfunction!(shift::shift_scores, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::se3_exp, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::se3_log, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::so3_exp, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::so3_log, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::pose_to_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::matrix_to_pose, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::project_points, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::warp_rotation, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::estimate_homography, m)?)?;
    m.add_function(wrap_pyfunction!(interaction::interaction_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(interaction::pseudo_inverse, m)?)?;
    m.add_function(wrap_pyfunction!(rotation::estimate_rotation, m)?)?;
    m.add_function(wrap_pyfunction!(rotation::taylor_warp, m)?)?;
    Ok(())
}
