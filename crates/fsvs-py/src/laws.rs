//! Bindings: the point and Fourier IBVS laws and correspondence-free IBVS.
//!
//! Every law keeps its core workspace between calls; ``velocity`` converts the
//! input, runs the core with the GIL released and returns the camera velocity
//! screw ``(vx, vy, vz, wx, wy, wz)`` (m/s, rad/s, camera frame).

use fsvs_core::interaction::Depths;
use fsvs_core::laws::{self as core, InteractionMode};
use fsvs_core::shift::ShiftMethod;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{depths, points, points_to_py, vec_to_py};
use crate::errors::{LawError, MapPyErr};
use crate::gain::{self, AdaptiveGain};

fn opt_depth(d: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Depths>> {
    d.map(|d| depths(d, "depth")).transpose()
}

/// Classic point IBVS: ``e = s - s*``, ``v = -gain * pinv(L) @ e``.
///
/// ``desired``: normalized points ``(N, 2)``, N >= 3 (the classic four-point target
/// works; a rank-deficient interaction matrix is pseudo-inverted with ``rcond``);
/// ``depth``: desired depths Z* (metres,
/// scalar or ``(N,)``); ``gain``: lambda (1/s); ``interaction``: ``"desired"``
/// ``L(s*, Z*)`` (default), ``"current"`` ``L(s, Z)`` or ``"mean"``; ``dof``: the
/// actuated axes among ``tx, ty, tz, rx, ry, rz`` (default all; others get 0);
/// ``rcond``: relative singular-value threshold of the pseudo-inverse.
#[pyclass(module = "fsvs", name = "IBVS")]
pub struct Ibvs {
    inner: core::Ibvs,
}

#[pymethods]
impl Ibvs {
    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, interaction = "desired", dof = None, rcond = 1e-6, adaptive_gain = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        gain: f64,
        interaction: &str,
        dof: Option<&Bound<'_, PyAny>>,
        rcond: f64,
        adaptive_gain: Option<PyRef<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let mode: InteractionMode = interaction.parse().py_err()?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let mut inner = core::Ibvs::new(&d, z, gain, mode, mask, rcond).py_err()?;
        inner.set_adaptive_gain(gain::schedule(adaptive_gain));
        Ok(Self { inner })
    }

    /// Velocity screw ``(6,)`` for the current points ``(N, 2)`` (same order as desired);
    /// ``depth``: current depths (metres) for ``current``/``mean`` interaction.
    #[pyo3(signature = (current, depth = None))]
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        depth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let z = opt_depth(depth)?;
        let inner = &mut self.inner;
        let v = py.detach(|| inner.velocity(&c, z.as_ref())).py_err()?;
        Ok(vec_to_py(py, &v))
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
    /// The adaptive gain schedule (``None``: the constant ``gain``).
    #[getter]
    fn get_adaptive_gain(&self) -> Option<AdaptiveGain> {
        gain::to_py(self.inner.adaptive_gain())
    }
    #[setter]
    fn set_adaptive_gain(&mut self, g: Option<PyRef<'_, AdaptiveGain>>) {
        self.inner.set_adaptive_gain(gain::schedule(g));
    }
    /// The gain lambda used by the last ``velocity`` call (1/s).
    #[getter]
    fn applied_gain(&self) -> f64 {
        self.inner.applied_gain()
    }
    /// Number of points N.
    #[getter]
    fn n_points(&self) -> usize {
        self.inner.len()
    }
    /// Last error ``s - s*`` ``(2N,)``, interleaved x0, y0, x1, ...
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.inner.error().as_slice())
    }
    /// RMS point error of the last call (normalized units).
    #[getter]
    fn error_rms(&self) -> f64 {
        self.inner.error_rms()
    }
}

/// Fourier-descriptor IBVS (paper eqs. 23-29): ``v = -gain * pinv(J_F) @ (W e_F)`` with
/// ``e_F = Z(s) - Z(s*)`` and ``J_F = F L_z`` in real form.
///
/// ``frequencies``: keep the K lowest |k| (order 0, 1, -1, 2, -2, ...; default all N);
/// ``weights``: K values (one per frequency) or 2K (one per real coefficient,
/// interleaved Re/Im). With all frequencies and unit weights it equals :class:`IBVS`.
#[pyclass(module = "fsvs", name = "FourierIBVS")]
pub struct FourierIbvs {
    inner: core::FourierIbvs,
}

#[pymethods]
impl FourierIbvs {
    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, frequencies = None, weights = None, interaction = "desired", dof = None, rcond = 1e-6, adaptive_gain = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        gain: f64,
        frequencies: Option<&Bound<'_, PyAny>>,
        weights: Option<&Bound<'_, PyAny>>,
        interaction: &str,
        dof: Option<&Bound<'_, PyAny>>,
        rcond: f64,
        adaptive_gain: Option<PyRef<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let mode: InteractionMode = interaction.parse().py_err()?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let w = weights
            .map(|w| crate::convert::weights(w, "weights"))
            .transpose()?;
        let mask = crate::convert::dof_list(dof)?;
        let frequencies = crate::convert::opt_count(frequencies, "frequencies", LawError::new_err)?;
        let mut inner =
            core::FourierIbvs::new(&d, z, gain, frequencies, w.as_deref(), mode, mask, rcond)
                .py_err()?;
        inner.set_adaptive_gain(gain::schedule(adaptive_gain));
        Ok(Self { inner })
    }

    /// Velocity screw ``(6,)`` for the current points ``(N, 2)``.
    #[pyo3(signature = (current, depth = None))]
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        depth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let z = opt_depth(depth)?;
        let inner = &mut self.inner;
        let v = py.detach(|| inner.velocity(&c, z.as_ref())).py_err()?;
        Ok(vec_to_py(py, &v))
    }

    /// Replaces the weights (K or 2K finite values; None = all ones).
    #[pyo3(signature = (weights))]
    fn set_weights(&mut self, weights: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let w = weights
            .map(|w| crate::convert::weights(w, "weights"))
            .transpose()?;
        self.inner.set_weights(w.as_deref()).py_err()
    }

    /// Signed frequencies of the selected components, in order.
    #[getter]
    fn selected_frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, self.inner.selected_frequencies())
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
    /// The adaptive gain schedule (``None``: the constant ``gain``).
    #[getter]
    fn get_adaptive_gain(&self) -> Option<AdaptiveGain> {
        gain::to_py(self.inner.adaptive_gain())
    }
    #[setter]
    fn set_adaptive_gain(&mut self, g: Option<PyRef<'_, AdaptiveGain>>) {
        self.inner.set_adaptive_gain(gain::schedule(g));
    }
    /// The gain lambda used by the last ``velocity`` call (1/s).
    #[getter]
    fn applied_gain(&self) -> f64 {
        self.inner.applied_gain()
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

/// Correspondence-free IBVS (paper Algorithm 1): every call estimates the cyclic shift
/// between the current and desired contours in the Fourier domain, aligns, and runs
/// IBVS. ``current`` may have any length >= 8 (it is resampled by arc length) and any
/// starting point and orientation. ``shift_method``: ``"affine"`` (default),
/// ``"similarity"`` or ``"phase"``; ``subsample``: align by the sub-sample offset
/// (band-limited interpolation) instead of the integer shift.
#[pyclass(module = "fsvs", name = "CorrespondenceFreeIBVS")]
pub struct CorrespondenceFreeIbvs {
    inner: core::CorrespondenceFreeIbvs,
}

#[pymethods]
impl CorrespondenceFreeIbvs {
    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, shift_method = "affine", interaction = "desired", dof = None, subsample = false, rcond = 1e-6, adaptive_gain = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        gain: f64,
        shift_method: &str,
        interaction: &str,
        dof: Option<&Bound<'_, PyAny>>,
        subsample: bool,
        rcond: f64,
        adaptive_gain: Option<PyRef<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let mode: InteractionMode = interaction.parse().py_err()?;
        let m: ShiftMethod = shift_method.parse().py_err()?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let mut inner =
            core::CorrespondenceFreeIbvs::new(&d, z, gain, m, mode, mask, subsample, rcond)
                .py_err()?;
        inner
            .ibvs_mut()
            .set_adaptive_gain(gain::schedule(adaptive_gain));
        Ok(Self { inner })
    }

    /// Velocity screw ``(6,)`` for the current contour ``(M, 2)``.
    #[pyo3(signature = (current, depth = None))]
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
        current: &Bound<'py, PyAny>,
        depth: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = points(current, "current")?;
        let z = opt_depth(depth)?;
        let inner = &mut self.inner;
        let v = py.detach(|| inner.velocity(&c, z.as_ref())).py_err()?;
        Ok(vec_to_py(py, &v))
    }

    /// Integer shift of the last call (``desired[m] <-> current[(m + shift) % N]``), -1 before.
    #[getter]
    fn shift(&self) -> i64 {
        self.inner.last_shift().map_or(-1, |e| e.shift as i64)
    }
    /// Sub-sample shift of the last call (NaN before the first call).
    #[getter]
    fn offset(&self) -> f64 {
        self.inner.last_shift().map_or(f64::NAN, |e| e.offset)
    }
    /// Score in [0, 1] of the last shift (NaN before the first call).
    #[getter]
    fn score(&self) -> f64 {
        self.inner.last_shift().map_or(f64::NAN, |e| e.score)
    }
    /// The aligned current contour of the last call ``(N, 2)``.
    #[getter]
    fn aligned<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        points_to_py(py, self.inner.aligned())
    }
    /// Gain lambda (1/s).
    #[getter]
    fn get_gain(&self) -> f64 {
        self.inner.ibvs().gain()
    }
    #[setter]
    fn set_gain(&mut self, g: f64) -> PyResult<()> {
        self.inner.ibvs_mut().set_gain(g).py_err()
    }
    /// The adaptive gain schedule (``None``: the constant ``gain``).
    #[getter]
    fn get_adaptive_gain(&self) -> Option<AdaptiveGain> {
        gain::to_py(self.inner.ibvs().adaptive_gain())
    }
    #[setter]
    fn set_adaptive_gain(&mut self, g: Option<PyRef<'_, AdaptiveGain>>) {
        self.inner.ibvs_mut().set_adaptive_gain(gain::schedule(g));
    }
    /// The gain lambda used by the last ``velocity`` call (1/s).
    #[getter]
    fn applied_gain(&self) -> f64 {
        self.inner.ibvs().applied_gain()
    }
    /// Number of points N of the desired contour.
    #[getter]
    fn n_points(&self) -> usize {
        self.inner.ibvs().len()
    }
    /// RMS point error of the last call after alignment.
    #[getter]
    fn error_rms(&self) -> f64 {
        self.inner.ibvs().error_rms()
    }
}
