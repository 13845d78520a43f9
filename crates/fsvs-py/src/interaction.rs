//! Bindings: the point interaction matrix and the pseudo-inverse.

use fsvs_core::interaction as core;
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::convert::{depths, matrix_to_py};

/// The stacked point interaction matrix ``L`` ``(2N, 6)``, rows ``x0, y0, x1, y1, ...``:
///
/// ``[[-1/Z, 0, x/Z, x*y, -(1+x^2), y], [0, -1/Z, y/Z, 1+y^2, -x*y, -x]]``
///
/// ``points``: normalized ``(N, 2)``; ``depth``: metres, scalar or ``(N,)``, > 0.
/// Columns follow the camera velocity screw ``(vx, vy, vz, wx, wy, wz)`` in the camera frame.
#[pyfunction]
pub fn interaction_matrix<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    depth: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let z = depths(depth, "depth")?;
    let l = crate::interrupt::detach(py, || core::interaction_matrix(&p, &z))?;
    matrix_to_py(py, &l)
}

/// Moore-Penrose pseudo-inverse by SVD, singular values below ``rcond * s_max`` zeroed.
#[pyfunction]
#[pyo3(signature = (matrix, rcond = 1e-6))]
pub fn pseudo_inverse<'py>(
    py: Python<'py>,
    matrix: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = crate::convert::matrix(matrix, "matrix")?;
    let p = crate::interrupt::detach(py, || core::pseudo_inverse(&m, rcond))?;
    matrix_to_py(py, &p)
}
