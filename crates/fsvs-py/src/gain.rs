//! Bindings: the adaptive gain schedule.

use fsvs_core::laws as core;
use pyo3::prelude::*;

use crate::errors::MapPyErr;

/// An adaptive gain ``lambda(x) = at_infinity + (at_zero - at_infinity) *
/// exp(-slope_at_zero * x / |at_zero - at_infinity|)`` of the error size ``x``
/// (ViSP's ``vpAdaptiveGain`` when ``at_zero > at_infinity``).
///
/// Gains in 1/s; ``x`` is the law's RMS point error (normalized image units), so
/// ``slope_at_zero`` (``|dlambda/dx|`` at 0) is in 1/s per normalized unit. With
/// ``at_zero < at_infinity`` the gain drops near the goal, which lowers the noise
/// floor. Pass it to a law as ``adaptive_gain=``.
#[pyclass(
    module = "fsvs",
    name = "AdaptiveGain",
    frozen,
    eq,
    skip_from_py_object
)]
#[derive(Clone, Copy, PartialEq)]
pub struct AdaptiveGain {
    pub(crate) inner: core::AdaptiveGain,
}

#[pymethods]
impl AdaptiveGain {
    #[new]
    fn new(
        #[pyo3(from_py_with = crate::convert::arg::at_zero)] at_zero: f64,
        #[pyo3(from_py_with = crate::convert::arg::at_infinity)] at_infinity: f64,
        #[pyo3(from_py_with = crate::convert::arg::slope_at_zero)] slope_at_zero: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: core::AdaptiveGain::new(at_zero, at_infinity, slope_at_zero).py_err()?,
        })
    }

    /// The gain (1/s) for an error size ``x`` (normalized units; a finite number >= 0).
    fn __call__(&self, #[pyo3(from_py_with = crate::convert::arg::x)] x: f64) -> PyResult<f64> {
        self.inner.checked_value(x).py_err()
    }

    /// Pickles (and copies) by the three constructor arguments.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> (Bound<'py, pyo3::types::PyType>, (f64, f64, f64)) {
        let g = slf.get().inner;
        (
            slf.get_type(),
            (g.at_zero(), g.at_infinity(), g.slope_at_zero()),
        )
    }

    /// Gain at zero error (1/s).
    #[getter]
    fn at_zero(&self) -> f64 {
        self.inner.at_zero()
    }
    /// Gain for a large error (1/s).
    #[getter]
    fn at_infinity(&self) -> f64 {
        self.inner.at_infinity()
    }
    /// ``|dlambda/dx|`` at zero error (1/s per normalized unit).
    #[getter]
    fn slope_at_zero(&self) -> f64 {
        self.inner.slope_at_zero()
    }

    fn __repr__(&self) -> String {
        format!(
            "AdaptiveGain(at_zero={}, at_infinity={}, slope_at_zero={})",
            self.inner.at_zero(),
            self.inner.at_infinity(),
            self.inner.slope_at_zero()
        )
    }
}

/// The core schedule of an optional Python ``AdaptiveGain``.
pub(crate) fn schedule(g: Option<Bound<'_, AdaptiveGain>>) -> Option<core::AdaptiveGain> {
    g.map(|g| g.get().inner)
}

/// The Python object of an optional core schedule.
pub(crate) fn to_py(g: Option<core::AdaptiveGain>) -> Option<AdaptiveGain> {
    g.map(|inner| AdaptiveGain { inner })
}
