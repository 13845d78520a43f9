//! Bindings: SE(3)/SO(3), pose vectors, projection, warps and homographies.

use fsvs_core::geometry as core;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{
    matrix3, matrix4, matrix_to_py, points, points3, points_to_py, vec_to_py, vector,
};
use crate::errors::{GeometryError, MapPyErr};

/// SE(3) exponential of a twist ``(vx, vy, vz, wx, wy, wz)`` (metres, radians):
/// the 4x4 transform ``[[R, V v], [0, 1]]`` with ``R = exp([w]x)``.
/// The simulator moves the camera by ``cMo <- inv(se3_exp(v*dt)) @ cMo``.
#[pyfunction]
pub fn se3_exp<'py>(
    py: Python<'py>,
    twist: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let t = vector::<6>(twist, "twist")?;
    if t.iter().any(|v| !v.is_finite()) {
        return Err(GeometryError::new_err("twist contains a non-finite value"));
    }
    core::check_rotation_vector(&Vector3::new(t[3], t[4], t[5]), "twist").py_err()?;
    matrix_to_py(py, &core::se3_exp(&t))
}

/// SE(3) logarithm of a rigid 4x4 transform: the twist ``(v, w)`` ``(6,)``.
#[pyfunction]
pub fn se3_log<'py>(
    py: Python<'py>,
    matrix: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = matrix4(matrix, "matrix")?;
    core::check_pose(&m, "matrix").py_err()?;
    Ok(vec_to_py(py, &core::se3_log(&m)))
}

/// Rotation matrix ``(3, 3)`` of a theta-u vector ``(3,)`` in radians (Rodrigues).
#[pyfunction]
pub fn so3_exp<'py>(
    py: Python<'py>,
    theta_u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let w = vector::<3>(theta_u, "theta_u")?;
    core::check_rotation_vector(&Vector3::from(w), "theta_u").py_err()?;
    matrix_to_py(py, &core::so3_exp(&Vector3::from(w)))
}

/// Theta-u vector ``(3,)`` in radians (angle in [0, pi]) of a rotation matrix ``(3, 3)``.
#[pyfunction]
pub fn so3_log<'py>(
    py: Python<'py>,
    rotation: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let r = matrix3(rotation, "rotation")?;
    core::check_rotation(&r, "rotation").py_err()?;
    Ok(vec_to_py(py, core::so3_log(&r).as_slice()))
}

/// Pose vector ``[tx, ty, tz, tux, tuy, tuz]`` (metres, **degrees**) -> 4x4 ``[[R(tu), t], [0, 1]]``
/// (ViSP's vpPoseVector convention).
#[pyfunction]
pub fn pose_to_matrix<'py>(
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = vector::<6>(pose, "pose")?;
    matrix_to_py(py, &core::pose_to_matrix(&p).py_err()?)
}

/// 4x4 rigid transform -> pose vector ``[t (m), theta-u (degrees)]``.
#[pyfunction]
pub fn matrix_to_pose<'py>(
    py: Python<'py>,
    matrix: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = matrix4(matrix, "matrix")?;
    Ok(vec_to_py(py, &core::matrix_to_pose(&m).py_err()?))
}

/// Normalized points and depths.
type Projection<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// Projects object points ``(N, 3)`` (or ``(N, 2)`` on the plane z = 0, metres) seen
/// from ``cMo`` (object pose in the camera frame). Returns normalized points ``(N, 2)``
/// and depths ``Z`` ``(N,)`` in metres. Points behind the camera get ``Z < 0``: check
/// the depths.
#[pyfunction]
#[allow(non_snake_case)]
pub fn project_points<'py>(
    py: Python<'py>,
    cMo: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Projection<'py>> {
    let m = matrix4(cMo, "cMo")?;
    let p = points3(points, "points")?;
    let (xy, z) = crate::interrupt::detach(py, || core::project_points(&m, &p))?;
    Ok((
        points_to_py(py, &xy)?,
        crate::convert::owned_vec_to_py(py, z),
    ))
}

/// Warps normalized points ``(N, 2)`` by a camera rotation (infinite homography):
/// ``x' = pi(R [x, y, 1]^T)``.
#[pyfunction]
pub fn warp_rotation<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    rotation: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let r = matrix3(rotation, "rotation")?;
    core::check_rotation(&r, "rotation").py_err()?;
    let out = core::warp_rotation(&p, &r).py_err()?;
    points_to_py(py, &out)
}

/// Homography ``H`` (3x3, unit Frobenius norm) with ``[x_c, y_c, 1] ~ H [x_d, y_d, 1]``
/// from corresponding normalized points ``(N, 2)`` (normalized DLT, N >= 4).
#[pyfunction]
pub fn estimate_homography<'py>(
    py: Python<'py>,
    current: &Bound<'py, PyAny>,
    desired: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let h = crate::interrupt::detach(py, || core::estimate_homography(&c, &d))?;
    matrix_to_py(py, &h)
}
