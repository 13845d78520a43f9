//! Bindings: correspondence-free IBVS on the normal error of a contour.

use fsvs_core::interaction::Depths;
use fsvs_core::laws::{self as core, InteractionMode};
use fsvs_core::shift::ShiftMethod;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, points_to_py, vec_to_py};
use crate::errors::MapPyErr;

/// Unit normals ``(N, 2)`` of a closed contour ``(N, 2)``: central differences
/// ``p[i+1] - p[i-1]`` rotated by -90 degrees (outwards for the canonical orientation).
#[pyfunction]
pub fn contour_normals<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = crate::convert::points(points, "points")?;
    let out = core::contour_normals(&p).py_err()?;
    points_to_py(py, &out)
}

/// Correspondence-free IBVS on the normal components of the contour error, for contours
/// sampled by arc length (extracted from images), whose samples slide along the contour.
///
/// Aligns by the Fourier-domain shift search with the sub-sample offset, then
/// ``e_n[i] = n_i . (aligned_i - desired_i)``, ``L_n[i] = n_i^T L_i`` and
/// ``v = -gain * pinv(L_n) @ e_n`` (``n_i`` the desired contour's unit normals for
/// ``interaction="desired"``). Velocity screw ``(vx, vy, vz, wx, wy, wz)``, camera frame.
#[pyclass(module = "fsvs", name = "NormalContourIBVS")]
pub struct NormalContourIbvs {
    inner: core::NormalContourIbvs,
}

#[pymethods]
impl NormalContourIbvs {
    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, shift_method = "affine", interaction = "desired", dof = None, rcond = 1e-6))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        gain: f64,
        shift_method: &str,
        interaction: &str,
        dof: Option<&Bound<'_, PyAny>>,
        rcond: f64,
    ) -> PyResult<Self> {
        let mode: InteractionMode = interaction.parse().py_err()?;
        let m: ShiftMethod = shift_method.parse().py_err()?;
        let d = crate::convert::points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        Ok(Self {
            inner: core::NormalContourIbvs::new(&d, z, gain, m, mode, mask, rcond).py_err()?,
        })
    }

    /// Velocity screw ``(6,)`` for the current contour ``(M, 2)``; ``depth``: current depths
    /// (metres, scalar or per point in the current listing) for ``current``/``mean``.
    #[pyo3(signature = (current, depth = None))]
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        depth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = crate::convert::points(current, "current")?;
        let z: Option<Depths> = depth.map(|d| depths(d, "depth")).transpose()?;
        let inner = &mut self.inner;
        let v = py.detach(|| inner.velocity(&c, z.as_ref())).py_err()?;
        Ok(vec_to_py(py, &v))
    }

    /// Integer shift of the last call, -1 before.
    #[getter]
    fn shift(&self) -> i64 {
        self.inner.last_shift().map_or(-1, |e| e.shift as i64)
    }
    /// Sub-sample shift of the last call (NaN before).
    #[getter]
    fn offset(&self) -> f64 {
        self.inner.last_shift().map_or(f64::NAN, |e| e.offset)
    }
    /// Score of the last shift (NaN before).
    #[getter]
    fn score(&self) -> f64 {
        self.inner.last_shift().map_or(f64::NAN, |e| e.score)
    }
    /// The aligned current contour of the last call ``(N, 2)``.
    #[getter]
    fn aligned<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points_to_py(py, self.inner.aligned())
    }
    /// Unit normals of the desired contour ``(N, 2)``.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points_to_py(py, self.inner.normals())
    }
    /// The normal error of the last call ``(N,)``.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.inner.error().as_slice())
    }
    /// RMS of the normal error of the last call.
    #[getter]
    fn error_rms(&self) -> f64 {
        self.inner.error_rms()
    }
    /// Gain lambda (1/s).
    #[getter]
    fn get_gain(&self) -> f64 {
        self.inner.gain()
    }
    #[setter]
    fn set_gain(&mut self, g: f64) -> PyResult<()> {
        self.inner.set_gain(g).py_err()
    }
    /// Number of points N.
    #[getter]
    fn n_points(&self) -> usize {
        self.inner.len()
    }
}
