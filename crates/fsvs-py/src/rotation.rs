//! Bindings: the Fourier–Taylor rotation estimate.

use fsvs_core::rotation::{self as core, Axes, RotationModel, RotationOptions};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{matrix3, matrix_to_py, points, points_to_py, vec_to_py, vector};
use crate::errors::{MapPyErr, RotationError};

/// Result of :func:`estimate_rotation`.
///
/// ``matrix`` (3x3): ``R = dRc`` with ``x_d ~ pi(R [x_c, 1])`` after the rest of the motion;
/// ``angles_deg`` (3,): its theta-u in degrees; ``iterations``; ``converged``; ``scale``
/// of the rest of the motion; ``history_deg`` (iterations, 3): theta-u after each step.
#[pyclass(module = "fsvs", name = "RotationEstimate", frozen, eq)]
#[derive(PartialEq)]
pub struct RotationEstimate {
    inner: core::RotationEstimate,
}

#[pymethods]
impl RotationEstimate {
    /// All the fields as a dict ``{name: value}`` (arrays as numpy arrays).
    fn get_all<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        crate::convert::fields_dict(
            slf.as_any(),
            &[
                "matrix",
                "angles_deg",
                "iterations",
                "converged",
                "scale",
                "history_deg",
            ],
        )
    }

    /// ``dRc`` (3, 3).
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, &self.inner.matrix)
    }
    /// theta-u of ``matrix``, degrees (3,).
    #[getter]
    fn angles_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = self.inner.theta_u * 180.0 / std::f64::consts::PI;
        vec_to_py(py, v.as_slice())
    }
    /// Iterations run.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// Whether the last update was below the tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.converged
    }
    /// Scale of the rest of the motion.
    #[getter]
    fn scale(&self) -> f64 {
        self.inner.scale
    }
    /// theta-u (degrees) after each iteration, ``(iterations, 3)``.
    #[getter]
    fn history_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts: Vec<Vec<f64>> = self
            .inner
            .history
            .iter()
            .map(|h| h.iter().map(|v| v.to_degrees()).collect())
            .collect();
        if pts.is_empty() {
            return Ok(PyArray2::zeros(py, [0, 3], false));
        }
        PyArray2::from_vec2(py, &pts).map_err(|e| RotationError::new_err(e.to_string()))
    }
    /// Rebuilds an estimate from its fields (for pickling): ``matrix`` and
    /// ``theta_u`` (radians) row-major, ``history`` in radians.
    #[staticmethod]
    fn _rebuild(
        matrix: [f64; 9],
        theta_u: [f64; 3],
        iterations: usize,
        converged: bool,
        scale: f64,
        history: Vec<[f64; 3]>,
    ) -> Self {
        Self {
            inner: core::RotationEstimate {
                matrix: nalgebra::Matrix3::from_row_slice(&matrix),
                theta_u: Vector3::from(theta_u),
                iterations,
                converged,
                scale,
                history: history.into_iter().map(Vector3::from).collect(),
            },
        }
    }

    /// Pickles by the fields (exact round trip).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let e = &slf.get().inner;
        let py = slf.py();
        let m = e.matrix;
        let matrix: [f64; 9] = std::array::from_fn(|k| m[(k / 3, k % 3)]);
        let history: Vec<[f64; 3]> = e.history.iter().map(|h| [h.x, h.y, h.z]).collect();
        let fields = (
            matrix,
            [e.theta_u.x, e.theta_u.y, e.theta_u.z],
            e.iterations,
            e.converged,
            e.scale,
            history,
        );
        Ok((slf.get_type().getattr("_rebuild")?, fields)
            .into_pyobject(py)?
            .into_any())
    }

    fn __repr__(&self) -> String {
        let a = self.inner.theta_u * 180.0 / std::f64::consts::PI;
        format!(
            "RotationEstimate(angles_deg=[{:.6}, {:.6}, {:.6}], iterations={}, converged={})",
            a.x, a.y, a.z, self.inner.iterations, self.inner.converged
        )
    }
}

/// ``max_iterations`` of :func:`estimate_rotation`: a count (not a bool), bounded in the core.
fn max_iterations(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    crate::convert::count(obj, "max_iterations", RotationError::new_err)
}

/// Estimates the rotation ``dRc`` between corresponding contours ``current`` and
/// ``desired`` (normalized, ``(N, 2)``, same order) by the Taylor-linearized least
/// squares of paper eqs. 11-17 in the Fourier domain, iterated as Algorithm 2.
///
/// ``axes``: ``"x"``, ``"y"``, ``"xy"``, ``"xyz"`` (any combination). ``model``:
/// ``"general"`` (default: affine rest for axes without z, scale rest with z),
/// ``"rotation"`` (rotation + image translation, k = 0 dropped: the paper's eq. 15),
/// ``"pure"`` (pure rotation, k = 0 kept), ``"scale"``, ``"affine"`` (eqs. 16-17).
/// ``frequencies``: keep the K lowest nonzero |k|. ``tolerance_deg``: stop when the
/// update is below it; ``max_iterations``: at most 10000. ``initial``: a starting rotation (3x3).
#[pyfunction]
#[pyo3(signature = (current, desired, axes = String::from("xy"), model = String::from("general"), frequencies = None, max_iterations = 50, tolerance_deg = 1e-7, initial = None), text_signature = "(current, desired, axes='xy', model='general', frequencies=None, max_iterations=50, tolerance_deg=1e-7, initial=None)")]
#[allow(clippy::too_many_arguments)]
pub fn estimate_rotation(
    py: Python<'_>,
    current: &Bound<'_, PyAny>,
    desired: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = crate::convert::arg::text::axes)] axes: String,
    #[pyo3(from_py_with = crate::convert::arg::text::model)] model: String,
    frequencies: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = max_iterations)] max_iterations: usize,
    #[pyo3(from_py_with = crate::convert::arg::tolerance_deg)] tolerance_deg: f64,
    initial: Option<&Bound<'_, PyAny>>,
) -> PyResult<RotationEstimate> {
    let ax: Axes = axes.parse().py_err()?;
    let frequencies =
        crate::convert::opt_count(frequencies, "frequencies", RotationError::new_err)?;
    let model = RotationModel::parse(&model, ax).py_err()?;
    let c = points(current, "current")?;
    let d = points(desired, "desired")?;
    let initial = initial.map(|m| matrix3(m, "initial")).transpose()?;
    // positive in radians too (5e-324 degrees is 0 radians)
    if !(tolerance_deg.is_finite() && tolerance_deg.to_radians() > 0.0) {
        return Err(crate::errors::raise::<RotationError>(
            format!(
                "tolerance_deg must be a positive finite angle in degrees (at least about \
                 1e-321, positive in radians), got {}",
                fsvs_core::Shown(tolerance_deg)
            ),
            Some("tolerance_deg"),
        ));
    }
    let opts = RotationOptions {
        axes: ax,
        model,
        frequencies,
        max_iterations,
        tolerance: tolerance_deg.to_radians(),
        initial,
        record_history: true,
    };
    let inner = crate::interrupt::detach(py, || core::estimate_rotation(&c, &d, &opts))?;
    Ok(RotationEstimate { inner })
}

/// First- or second-order Taylor approximation in theta-u (radians, ``(3,)``) of the
/// rotation warp ``x' = pi(exp([theta_u]x) [x, y, 1])`` of normalized points ``(N, 2)``.
#[pyfunction]
#[pyo3(signature = (points, theta_u, order = 1))]
pub fn taylor_warp<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    theta_u: &Bound<'py, PyAny>,
    order: i128,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let w = Vector3::from(vector::<3>(theta_u, "theta_u")?);
    let order = usize::try_from(order).map_err(|_| {
        crate::errors::raise::<RotationError>(
            format!("order must be 1 or 2, got {order}"),
            Some("order"),
        )
    })?;
    let out = core::taylor_warp(&p, &w, order).py_err()?;
    points_to_py(py, &out)
}
