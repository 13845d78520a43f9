//! Bindings: correspondence-free IBVS on the normal error of a contour.

use fsvs_core::laws::{self as core, NormalOptions};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, points_to_py};
use crate::errors::MapPyErr;
use crate::servo::law_pymethods;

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
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "NormalContourIBVS", frozen)]
pub struct NormalContourIbvs {
    inner: crate::servo::Shared<core::NormalContourIbvs>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    NormalContourIbvs,
    velocity_depth = "Velocity screw ``(6,)`` for the current contour ``(M, 2)``; ``depth``: current depths\n(metres, scalar or per point in the current listing) for ``current``/``mean``.",
    n_points = "Number of points N.",
    error_rms = "RMS of the normal error of the last call.",
    shift_search = "Integer shift of the last call, -1 before.";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, shift_method = String::from("affine"), interaction = String::from("desired"), dof = None, rcond = 1e-6), text_signature = "(desired, depth, gain=0.5, shift_method='affine', interaction='desired', dof=None, rcond=1e-6)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::text::shift_method)] shift_method: String,
        #[pyo3(from_py_with = crate::convert::arg::text::interaction)] interaction: String,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, shift_method, interaction, dof, rcond);
        let mode = crate::laws::interaction(&interaction)?;
        let m = crate::laws::shift_method(&shift_method)?;
        let d = crate::convert::points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let opts = NormalOptions {
            servo: crate::laws::servo_options(gain, None, mode, mask, rcond),
            shift_method: m,
        };
        Ok(Self {
            inner: crate::servo::Shared::new(crate::interrupt::detach(py, || core::NormalContourIbvs::new(&d, z, opts))?),
            ctor,
        })
    }

    /// Unit normals of the desired contour ``(N, 2)``.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points_to_py(py, self.inner.lock().normals())
    }
    /// The normal error of the last call ``(N,)``.
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::convert::slice_to_py(py, self.inner.lock().error().as_slice())
    }
}
