//! Bindings: the straight-line (decoupled) servo.

use fsvs_core::laws::{self as core, RotationSource};
use fsvs_core::shift::ShiftMethod;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, matrix_to_py, points, vec_to_py};
use crate::errors::{LawError, MapPyErr};

/// Straight Cartesian paths by decoupling rotation and translation (paper §3.2).
///
/// Each call estimates ``R = dRc`` from the contours, commands ``w = -rotation_gain *
/// theta_u(R)`` and the translation from IBVS on the de-rotated contour (``"fourier"``,
/// the paper's Fourier-Taylor estimate on the active rotation axes) or from the plane
/// homography decomposed with the desired plane (``"homography"``), both expressed in
/// the camera frame so that the camera centre moves on the straight line.
/// ``estimator="auto"``: homography when rx, ry and rz are all actuated, else fourier
/// (the paper's 5-DOF case ``dof=["tx","ty","tz","rx","rz"]``). ``shift_method``: estimate
/// the correspondence first (None: ``current`` is given in the order of ``desired``).
#[pyclass(module = "fsvs", name = "StraightLineServo")]
pub struct StraightLineServo {
    inner: core::StraightLineServo,
}

#[pymethods]
impl StraightLineServo {
    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, rotation_gain = None, dof = None, estimator = "auto", shift_method = None, frequencies = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        gain: f64,
        rotation_gain: Option<f64>,
        dof: Option<&Bound<'_, PyAny>>,
        estimator: &str,
        shift_method: Option<&str>,
        frequencies: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let source = RotationSource::parse(estimator, &mask).py_err()?;
        let frequencies = crate::convert::opt_count(frequencies, "frequencies", LawError::new_err)?;
        let sm = shift_method
            .map(|s| s.parse::<ShiftMethod>())
            .transpose()
            .py_err()?;
        Ok(Self {
            inner: core::StraightLineServo::new(
                &d,
                z,
                gain,
                rotation_gain,
                mask,
                source,
                sm,
                frequencies,
            )
            .py_err()?,
        })
    }

    /// Velocity screw ``(6,)`` for the current points ``(N, 2)``.
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let inner = &mut self.inner;
        let v = py.detach(|| inner.velocity(&c)).py_err()?;
        Ok(vec_to_py(py, &v))
    }

    /// The last rotation estimate ``dRc`` (3, 3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, self.inner.rotation())
    }
    /// theta-u of the last rotation estimate, degrees (3,).
    #[getter]
    fn angles_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let w = fsvs_core::geometry::so3_log(self.inner.rotation()) * 180.0 / std::f64::consts::PI;
        vec_to_py(py, w.as_slice())
    }
    /// The last estimated shift (0 when correspondences are given).
    #[getter]
    fn shift(&self) -> usize {
        self.inner.shift()
    }
    /// The rotation estimator in use: ``"fourier"`` or ``"homography"``.
    #[getter]
    fn estimator(&self) -> &'static str {
        match self.inner.source() {
            RotationSource::Fourier => "fourier",
            RotationSource::Homography => "homography",
        }
    }
    /// Translation gain (1/s).
    #[getter]
    fn get_gain(&self) -> f64 {
        self.inner.gain()
    }
    #[setter]
    fn set_gain(&mut self, g: f64) -> PyResult<()> {
        self.inner.set_gain(g).py_err()
    }
    /// Rotation gain (1/s).
    #[getter]
    fn get_rotation_gain(&self) -> f64 {
        self.inner.rotation_gain()
    }
    #[setter]
    fn set_rotation_gain(&mut self, g: f64) -> PyResult<()> {
        self.inner.set_rotation_gain(g).py_err()
    }
    /// Number of points N.
    #[getter]
    fn n_points(&self) -> usize {
        self.inner.len()
    }
    /// RMS point error of the last call.
    #[getter]
    fn error_rms(&self) -> f64 {
        self.inner.error_rms()
    }
}
