//! Bindings: pinhole camera intrinsics.

use fsvs_core::camera::CameraIntrinsics as Core;
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::convert::points_to_py;
use crate::errors::MapPyErr;

/// Pinhole intrinsics (pixels): ``u = fx*x + cx``, ``v = fy*y + cy``.
///
/// ``fx, fy`` focal lengths (> 0), ``cx, cy`` principal point, all in pixels;
/// ``(x, y)`` normalized coordinates in the camera frame (x right, y down).
#[pyclass(
    module = "fsvs",
    name = "CameraIntrinsics",
    frozen,
    eq,
    skip_from_py_object
)]
#[derive(Clone, PartialEq)]
pub struct CameraIntrinsics {
    pub(crate) inner: Core,
}

#[pymethods]
impl CameraIntrinsics {
    #[new]
    fn new(
        #[pyo3(from_py_with = crate::convert::arg::fx)] fx: f64,
        #[pyo3(from_py_with = crate::convert::arg::fy)] fy: f64,
        #[pyo3(from_py_with = crate::convert::arg::cx)] cx: f64,
        #[pyo3(from_py_with = crate::convert::arg::cy)] cy: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: Core::new(fx, fy, cx, cy).py_err()?,
        })
    }

    /// Pickles (and copies) by the four constructor arguments.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> (Bound<'py, pyo3::types::PyType>, (f64, f64, f64, f64)) {
        let c = slf.get().inner;
        (slf.get_type(), (c.fx, c.fy, c.cx, c.cy))
    }

    /// Horizontal focal length, pixels.
    #[getter]
    fn fx(&self) -> f64 {
        self.inner.fx
    }
    /// Vertical focal length, pixels.
    #[getter]
    fn fy(&self) -> f64 {
        self.inner.fy
    }
    /// Principal point u, pixels.
    #[getter]
    fn cx(&self) -> f64 {
        self.inner.cx
    }
    /// Principal point v, pixels.
    #[getter]
    fn cy(&self) -> f64 {
        self.inner.cy
    }

    /// Pixels ``(N, 2)`` -> normalized ``(N, 2)``: ``x = (u - cx)/fx``, ``y = (v - cy)/fy``.
    fn pixels_to_normalized<'py>(
        &self,
        py: Python<'py>,
        pixels: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = crate::convert::points(pixels, "pixels")?;
        let out = self.inner.pixels_to_normalized(&p).py_err()?;
        points_to_py(py, &out)
    }

    /// Normalized ``(N, 2)`` -> pixels ``(N, 2)``: ``u = fx*x + cx``, ``v = fy*y + cy``.
    fn normalized_to_pixels<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = crate::convert::points(points, "points")?;
        let out = self.inner.normalized_to_pixels(&p).py_err()?;
        points_to_py(py, &out)
    }

    fn __repr__(&self) -> String {
        format!(
            "CameraIntrinsics(fx={}, fy={}, cx={}, cy={})",
            self.inner.fx, self.inner.fy, self.inner.cx, self.inner.cy
        )
    }
}
