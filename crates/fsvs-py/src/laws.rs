//! Bindings: the point and Fourier IBVS laws and correspondence-free IBVS.
//!
//! Every law keeps its core workspace between calls; ``velocity`` converts the
//! input, runs the core with the GIL released and returns the camera velocity
//! screw ``(vx, vy, vz, wx, wy, wz)`` (m/s, rad/s, camera frame). The accessors
//! every law shares come from [`law_pymethods`].

use fsvs_core::interaction::DofMask;
use fsvs_core::laws::{
    self as core, CorrespondenceFreeOptions, FourierOptions, InteractionMode, ServoOptions,
};
use fsvs_core::shift::ShiftMethod;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{depths, points};
use crate::errors::{tag, LawError, MapPyErr};
use crate::gain::{self, AdaptiveGain};
use crate::servo::law_pymethods;

/// The shared servo settings of a law's (converted) Python arguments.
pub(crate) fn servo_options(
    gain: f64,
    adaptive_gain: Option<Bound<'_, AdaptiveGain>>,
    interaction: InteractionMode,
    dof: DofMask,
    rcond: f64,
) -> ServoOptions {
    ServoOptions {
        gain,
        adaptive: gain::schedule(adaptive_gain),
        interaction,
        dof,
        rcond,
    }
}

/// A shift method by name (an error names ``shift_method``).
pub(crate) fn shift_method(name: &str) -> PyResult<ShiftMethod> {
    tag("shift_method", name.parse::<ShiftMethod>().py_err())
}

/// An interaction mode by name (an error names ``interaction``).
pub(crate) fn interaction(name: &str) -> PyResult<InteractionMode> {
    name.parse::<InteractionMode>().py_err()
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
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "IBVS", frozen)]
pub struct Ibvs {
    inner: crate::servo::Shared<core::Ibvs>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    Ibvs,
    velocity_depth = "Velocity screw ``(6,)`` for the current points ``(N, 2)`` (same order as desired);\n``depth``: current depths (metres) for ``current``/``mean`` interaction.",
    n_points = "Number of points N.",
    error_rms = "RMS point error of the last call (normalized units).";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, interaction = String::from("desired"), dof = None, rcond = 1e-6, adaptive_gain = None), text_signature = "(desired, depth, gain=0.5, interaction='desired', dof=None, rcond=1e-6, adaptive_gain=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::text::interaction)] interaction: String,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
        adaptive_gain: Option<Bound<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, interaction, dof, rcond, adaptive_gain);
        let mode = self::interaction(&interaction)?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let opts = servo_options(gain, adaptive_gain, mode, mask, rcond);
        Ok(Self {
            inner: crate::servo::Shared::new(crate::interrupt::detach(py, || core::Ibvs::new(&d, z, opts))?),
            ctor,
        })
    }

    /// Last error ``s - s*`` ``(2N,)``, interleaved x0, y0, x1, ...
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        crate::convert::slice_to_py(py, self.inner.lock().error().as_slice())
    }
}

/// Fourier-descriptor IBVS (paper eqs. 23-29): ``v = -gain * pinv(J_F) @ (W e_F)`` with
/// ``e_F = Z(s) - Z(s*)`` and ``J_F = F L_z`` in real form.
///
/// ``frequencies``: keep the K lowest |k| (order 0, 1, -1, 2, -2, ...; default all N);
/// ``weights``: K values (one per frequency) or 2K (one per real coefficient,
/// interleaved Re/Im). With all frequencies and unit weights it equals :class:`IBVS`.
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "FourierIBVS", frozen)]
pub struct FourierIbvs {
    inner: crate::servo::Shared<core::FourierIbvs>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    FourierIbvs,
    velocity_depth = "Velocity screw ``(6,)`` for the current points ``(N, 2)``.",
    n_points = "Number of points N.",
    error_rms = "RMS point error of the last call.";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, frequencies = None, weights = None, interaction = String::from("desired"), dof = None, rcond = 1e-6, adaptive_gain = None), text_signature = "(desired, depth, gain=0.5, frequencies=None, weights=None, interaction='desired', dof=None, rcond=1e-6, adaptive_gain=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        frequencies: Option<&Bound<'_, PyAny>>,
        weights: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::text::interaction)] interaction: String,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
        adaptive_gain: Option<Bound<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, frequencies, weights, interaction, dof, rcond, adaptive_gain);
        let mode = self::interaction(&interaction)?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let w = weights
            .map(|w| crate::convert::weights(w, "weights"))
            .transpose()?;
        let mask = crate::convert::dof_list(dof)?;
        let frequencies = crate::convert::opt_count(frequencies, "frequencies", LawError::new_err)?;
        let opts = FourierOptions {
            servo: servo_options(gain, adaptive_gain, mode, mask, rcond),
            frequencies,
            weights: w,
        };
        Ok(Self {
            inner: crate::servo::Shared::new(crate::interrupt::detach(py, || core::FourierIbvs::new(&d, z, opts))?),
            ctor,
        })
    }

    /// Replaces the weights (K or 2K finite values; None = all ones).
    #[pyo3(signature = (weights))]
    fn set_weights(&self, weights: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let w = weights
            .map(|w| crate::convert::weights(w, "weights"))
            .transpose()?;
        self.inner.lock().set_weights(w.as_deref()).py_err()
    }

    /// Signed frequencies of the selected components, in order.
    #[getter]
    fn selected_frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, self.inner.lock().selected_frequencies())
    }
}

/// Correspondence-free IBVS (paper Algorithm 1): every call estimates the cyclic shift
/// between the current and desired contours in the Fourier domain, aligns, and runs
/// IBVS. ``current`` may have any length >= 8 (it is resampled by arc length) and any
/// starting point and orientation. ``shift_method``: ``"affine"`` (default),
/// ``"similarity"`` or ``"phase"``; ``subsample``: align by the sub-sample offset
/// (band-limited interpolation) instead of the integer shift.
///
/// Calls on one law from several threads run one at a time; ``copy.deepcopy``
/// copies its state, ``pickle`` rebuilds it from its constructor arguments and
/// current gain (see ``docs/reliability.md``).
#[pyclass(module = "fsvs", name = "CorrespondenceFreeIBVS", frozen)]
pub struct CorrespondenceFreeIbvs {
    inner: crate::servo::Shared<core::CorrespondenceFreeIbvs>,
    ctor: crate::servo::Ctor,
}

law_pymethods! {
    CorrespondenceFreeIbvs,
    velocity_depth = "Velocity screw ``(6,)`` for the current contour ``(M, 2)``.",
    n_points = "Number of points N of the desired contour.",
    error_rms = "RMS point error of the last call after alignment.",
    shift_search = "Integer shift of the last call (``desired[m] <-> current[(m + shift) % N]``), -1 before.";

    #[new]
    #[pyo3(signature = (desired, depth, gain = 0.5, shift_method = String::from("affine"), interaction = String::from("desired"), dof = None, subsample = false, rcond = 1e-6, adaptive_gain = None), text_signature = "(desired, depth, gain=0.5, shift_method='affine', interaction='desired', dof=None, subsample=False, rcond=1e-6, adaptive_gain=None)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        desired: &Bound<'_, PyAny>,
        depth: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::arg::gain)] gain: f64,
        #[pyo3(from_py_with = crate::convert::arg::text::shift_method)] shift_method: String,
        #[pyo3(from_py_with = crate::convert::arg::text::interaction)] interaction: String,
        dof: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::arg::flag::subsample)] subsample: bool,
        #[pyo3(from_py_with = crate::convert::arg::rcond)] rcond: f64,
        adaptive_gain: Option<Bound<'_, AdaptiveGain>>,
    ) -> PyResult<Self> {
        let ctor = crate::servo::ctor!(py; desired, depth, gain, shift_method, interaction, dof, subsample, rcond, adaptive_gain);
        let mode = self::interaction(&interaction)?;
        let m = self::shift_method(&shift_method)?;
        let d = points(desired, "desired")?;
        let z = depths(depth, "depth")?;
        let mask = crate::convert::dof_list(dof)?;
        let opts = CorrespondenceFreeOptions {
            servo: servo_options(gain, adaptive_gain, mode, mask, rcond),
            shift_method: m,
            subsample,
        };
        Ok(Self {
            inner: crate::servo::Shared::new(crate::interrupt::detach(py, || core::CorrespondenceFreeIbvs::new(&d, z, opts))?),
            ctor,
        })
    }
}
