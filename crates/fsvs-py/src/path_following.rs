//! Bindings: path following with weighted Fourier errors.

use fsvs_core::laws::{self as core, PathOptions, ServoOptions};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, matrix4, matrix_to_py, points, poses, vec_to_py};
use crate::errors::{raise, MapPyErr, PathError};
use crate::servo::law_pymethods;

/// Path following (paper Algorithm 3): the weighted Fourier law with one weight per real
/// coefficient of the Fourier error (2N weights), chosen each step as
/// ``w = 1 + M^T (M M^T + rho I)^-1 (v_des - M 1)`` so that the velocity ``M w`` follows
/// the twist ``v_des`` towards the current waypoint.
///
/// ``waypoints``: camera poses in the desired camera frame ``(M, 4, 4)`` (``cdMc``), visited
/// in order, then the goal. ``reach_tolerance_m`` / ``reach_tolerance_deg``: when to
/// advance. ``regularization``: rho relative to ``trace(M M^T)/6``. ``weight_bounds``:
/// optional ``(lo, hi)`` with ``lo <= 1 <= hi``. ``correspondence``: how the current
/// contour is aligned with ``desired`` (``"registration"``, the default, needs none;
/// ``"shift"``; ``"given"``: the points are in the order of ``desired``), as for
/// :class:`StraightLineServo`. The camera pose is given to :meth:`velocity` or, when
/// omitted, estimated from the same registration and the target plane fitted to the
/// desired points at their depths. ``model``: a denser sampling of the desired outline to
/// register onto, as for :class:`StraightLineServo`.
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "PathFollowingServo", frozen)]
pub struct PathFollowingServo {
    inner: crate::servo::Shared<core::PathFollowingServo>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    PathFollowingServo,
    n_points = "Number of points N.",
    error_rms = "RMS point error of the last call.",
    alignment = "The last shift of the alignment (0 with ``correspondence=\"given\"``).";

    #[new]
    #[pyo3(signature = (desired, depth, waypoints, gain = 0.5, reach_tolerance_m = 0.005, reach_tolerance_deg = 1.0, regularization = 1e-8, weight_bounds = None, rcond = 1e-6, correspondence = None, model = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        waypoints: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::reach_tolerance_m)] reach_tolerance_m: f64,
        #[pyo3(from_py_with = crate::convert::arg::reach_tolerance_deg)] reach_tolerance_deg: f64,
        #[pyo3(from_py_with = crate::convert::arg::regularization)] regularization: f64,
        #[pyo3(from_py_with = crate::convert::arg::weight_bounds)] weight_bounds: Option<(f64, f64)>,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
        #[pyo3(from_py_with = crate::convert::arg::text::opt::correspondence)] correspondence: Option<String>,
        model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, waypoints, gain, reach_tolerance_m, reach_tolerance_deg, regularization, weight_bounds, rcond, correspondence, model);
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let w = poses(waypoints, "waypoints")?;
        if !reach_tolerance_deg.is_finite() || reach_tolerance_deg <= 0.0 {
            return Err(raise::<PathError>(
                format!(
                    "reach_tolerance_deg must be a positive finite number, got {reach_tolerance_deg}"
                ),
                Some("reach_tolerance_deg"),
            ));
        }
        let opts = PathOptions {
            servo: ServoOptions {
                gain,
                rcond,
                ..ServoOptions::default()
            },
            reach_tolerance_m,
            reach_tolerance_rad: reach_tolerance_deg.to_radians(),
            regularization,
            weight_bounds,
            correspondence: crate::convert::correspondence(correspondence.as_deref(), None)?,
        };
        let mut inner = crate::interrupt::detach(py, || core::PathFollowingServo::new(&d, z, &w, opts))?;
        if let Some(m) = model {
            inner
                .set_registration_model(&points(m, "model")?)
                .py_err()?;
        }
        Ok(Self {
            inner: crate::servo::Shared::new(inner),
            ctor,
        })
    }

    /// Velocity screw ``(6,)`` for the current contour ``(M, 2)`` at the camera pose
    /// ``cdMc`` (4x4, camera in the desired frame; ``None``: estimated from the contour,
    /// see :attr:`pose`).
    #[allow(non_snake_case)]
    #[pyo3(signature = (current, cdMc = None))]
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        cdMc: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let m = cdMc.map(|m| matrix4(m, "cdMc")).transpose()?;
        let inner = &self.inner;
        crate::servo::twist(py, || inner.lock().velocity(&c, m.as_ref()))
    }

    /// The camera pose ``cdMc`` ``(4, 4)`` used by the last :meth:`velocity` call (given or
    /// estimated from the contour).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, self.inner.lock().pose())
    }
    /// The target plane in the desired frame ``(nx, ny, nz, d)`` fitted to the desired
    /// points at their depths (unit normal, metres).
    #[getter]
    fn plane<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (n, d) = self.inner.lock().plane();
        vec_to_py(py, &[n.x, n.y, n.z, d])
    }

    /// The matrix ``M`` ``(6, 2N)`` of the weighted law at ``current``: ``v = M @ w``.
    fn weight_matrix<'py>(
        &self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = points(current, "current")?;
        let m = self.inner.lock().compute_weight_matrix(&c).py_err()?.clone();
        matrix_to_py(py, &m)
    }

    /// The weights of the last call ``(2N,)`` (Re, Im per frequency, in the order of ``FourierIBVS.selected_frequencies``: 0, 1, -1, 2, -2, ...).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::convert::slice_to_py(py, self.inner.lock().weights())
    }
    /// Index of the current target waypoint (``total`` = the goal).
    #[getter]
    fn waypoint_index(&self) -> usize {
        self.inner.lock().waypoint_index()
    }
    /// Waypoints reached so far.
    #[getter]
    fn reached(&self) -> usize {
        self.inner.lock().reached()
    }
    /// Number of waypoints (goal excluded).
    #[getter]
    fn total(&self) -> usize {
        self.inner.lock().total()
    }
    /// Cosine between the achieved and the desired velocity of the last call.
    #[getter]
    fn cosine(&self) -> f64 {
        self.inner.lock().cosine()
    }
    /// The desired twist of the last call ``(6,)``.
    #[getter]
    fn desired_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, &self.inner.lock().desired_velocity())
    }
    /// Whether a weight bound was active in the last call.
    #[getter]
    fn bound_active(&self) -> bool {
        self.inner.lock().bound_active()
    }
}
