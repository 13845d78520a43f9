//! What every law binding shares, written once: the `#[pymethods]` of a law
//! with the gain accessors (`gain`, `adaptive_gain`, `applied_gain`) and,
//! on request, the `velocity(current, depth=None)` wrapper, `n_points`,
//! `error_rms` and the shift-search results (`shift`, `offset`, `score`,
//! `aligned`). The core law must implement `fsvs_core::laws::ServoLaw`.

use fsvs_core::interaction::Depths;
use fsvs_core::Twist;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{depths, vec_to_py};
use crate::errors::{MapPyErr, ToPyErr};

/// Optional current depths (`depth=` of `velocity`).
pub(crate) fn opt_depth(d: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Depths>> {
    d.map(|d| depths(d, "depth")).transpose()
}

/// Runs a velocity call of the core with the GIL released and returns the screw `(6,)`.
pub(crate) fn twist<'py, E: ToPyErr + Send>(
    py: Python<'py>,
    call: impl FnOnce() -> Result<Twist, E> + Send,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let v = py.detach(call).py_err()?;
    Ok(vec_to_py(py, &v))
}

/// `#[pymethods] impl $ty { ... }` with the accessors every law shares.
///
/// Optional parts, in this order: `velocity_depth = "doc"` (the
/// `velocity(current, depth=None)` wrapper), `n_points = "doc"`,
/// `error_rms = "doc"`, `shift_search = "doc"` (the last shift estimate and
/// the aligned contour of a shift-search law), `alignment = "doc"` (the
/// shift and correspondence of a law with a `correspondence` argument).
macro_rules! law_pymethods {
    (
        $ty:ident
        $(, velocity_depth = $vdoc:literal)?
        $(, n_points = $ndoc:literal)?
        $(, error_rms = $edoc:literal)?
        $(, shift_search = $sdoc:literal)?
        $(, alignment = $adoc:literal)?
        ;
        $($body:tt)*
    ) => {
        #[pymethods]
        impl $ty {
            $($body)*

            $(
            #[doc = $vdoc]
            #[pyo3(signature = (current, depth = None))]
            fn velocity<'py>(
                &mut self,
                py: Python<'py>,
                current: &Bound<'py, PyAny>,
                depth: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
                let c = crate::convert::points(current, "current")?;
                let z = crate::servo::opt_depth(depth)?;
                let inner = &mut self.inner;
                crate::servo::twist(py, || inner.velocity(&c, z.as_ref()))
            }
            )?

            /// Gain lambda (1/s; the constant gain, replaced by ``adaptive_gain`` when set).
            #[getter]
            fn get_gain(&self) -> f64 {
                fsvs_core::laws::ServoLaw::gain(&self.inner)
            }
            #[setter]
            fn set_gain(&mut self, g: f64) -> PyResult<()> {
                crate::errors::MapPyErr::py_err(fsvs_core::laws::ServoLaw::set_gain(
                    &mut self.inner,
                    g,
                ))
            }
            /// The adaptive gain schedule (``None``: the constant ``gain``).
            #[getter]
            fn get_adaptive_gain(&self) -> Option<crate::gain::AdaptiveGain> {
                crate::gain::to_py(fsvs_core::laws::ServoLaw::adaptive_gain(&self.inner))
            }
            #[setter]
            fn set_adaptive_gain(&mut self, g: Option<PyRef<'_, crate::gain::AdaptiveGain>>) {
                fsvs_core::laws::ServoLaw::set_adaptive_gain(
                    &mut self.inner,
                    crate::gain::schedule(g),
                );
            }
            /// The gain lambda used by the last ``velocity`` call (1/s; the constant
            /// gain before the first call).
            #[getter]
            fn applied_gain(&self) -> f64 {
                fsvs_core::laws::ServoLaw::applied_gain(&self.inner)
            }

            $(
            #[doc = $ndoc]
            #[getter]
            fn n_points(&self) -> usize {
                self.inner.len()
            }
            )?

            $(
            #[doc = $edoc]
            #[getter]
            fn error_rms(&self) -> f64 {
                self.inner.error_rms()
            }
            )?

            $(
            #[doc = $sdoc]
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
            fn aligned<'py>(
                &self,
                py: Python<'py>,
            ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
                crate::convert::points_to_py(py, self.inner.aligned())
            }
            )?

            $(
            #[doc = $adoc]
            #[getter]
            fn shift(&self) -> usize {
                self.inner.shift()
            }
            /// The correspondence in use: ``"registration"``, ``"shift"`` or ``"given"``.
            #[getter]
            fn correspondence(&self) -> &'static str {
                self.inner.correspondence().name()
            }
            )?
        }
    };
}

pub(crate) use law_pymethods;
