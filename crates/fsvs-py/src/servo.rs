//! What every law binding shares, written once: the `#[pymethods]` of a law
//! with the gain accessors (`gain`, `adaptive_gain`, `applied_gain`) and,
//! on request, the `velocity(current, depth=None)` wrapper, `n_points`,
//! `error_rms` and the shift-search results (`shift`, `offset`, `score`,
//! `aligned`). The core law must implement `fsvs_core::laws::ServoLaw`.

use fsvs_core::interaction::Depths;
use fsvs_core::Twist;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::{Mutex, MutexGuard, TryLockError};

use crate::convert::{depths, vec_to_py};
use crate::errors::ToPyErr;

/// Optional current depths (`depth=` of `velocity`).
pub(crate) fn opt_depth(d: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Depths>> {
    d.map(|d| depths(d, "depth")).transpose()
}

/// Runs a velocity call of the core with the GIL released and returns the screw `(6,)`.
pub(crate) fn twist<'py, E: ToPyErr + Send>(
    py: Python<'py>,
    call: impl FnOnce() -> Result<Twist, E> + Send,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let v = crate::interrupt::detach(py, call)?;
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
                &self,
                py: Python<'py>,
                current: &Bound<'py, PyAny>,
                depth: Option<&Bound<'py, PyAny>>,
            ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
                let c = crate::convert::points(current, "current")?;
                let z = crate::servo::opt_depth(depth)?;
                let inner = &self.inner;
                crate::servo::twist(py, || inner.lock().velocity(&c, z.as_ref()))
            }
            )?

            /// Gain lambda (1/s; the constant gain, replaced by ``adaptive_gain`` when set).
            #[getter]
            fn get_gain(&self) -> f64 {
                fsvs_core::laws::ServoLaw::gain(&*self.inner.lock())
            }
            #[setter]
            fn set_gain(&self, g: &Bound<'_, PyAny>) -> PyResult<()> {
                let g = crate::convert::named_number(g, "gain")?;
                crate::errors::MapPyErr::py_err(fsvs_core::laws::ServoLaw::set_gain(
                    &mut *self.inner.lock(),
                    g,
                ))
            }
            /// The adaptive gain schedule (``None``: the constant ``gain``).
            #[getter]
            fn get_adaptive_gain(&self) -> Option<crate::gain::AdaptiveGain> {
                crate::gain::to_py(fsvs_core::laws::ServoLaw::adaptive_gain(&*self.inner.lock()))
            }
            #[setter]
            fn set_adaptive_gain(&self, g: Option<Bound<'_, crate::gain::AdaptiveGain>>) {
                fsvs_core::laws::ServoLaw::set_adaptive_gain(
                    &mut *self.inner.lock(),
                    crate::gain::schedule(g),
                );
            }
            /// The gain lambda used by the last ``velocity`` call (1/s; the constant
            /// gain before the first call).
            #[getter]
            fn applied_gain(&self) -> f64 {
                fsvs_core::laws::ServoLaw::applied_gain(&*self.inner.lock())
            }

            /// A copy of the law with its whole state (workspace, last error, shift,
            /// prior, waypoint progress): ``copy.copy`` and ``copy.deepcopy``.
            fn __copy__(&self, py: Python<'_>) -> Self {
                Self {
                    inner: crate::servo::Shared::new(self.inner.lock().clone()),
                    ctor: self.ctor.clone_ref(py),
                }
            }
            fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> Self {
                self.__copy__(py)
            }
            /// Pickling rebuilds the law from its constructor arguments with the
            /// current ``gain`` and ``adaptive_gain`` (not the state of past calls).
            fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
                let law = slf.get();
                let (gain, adaptive) = {
                    let inner = law.inner.lock();
                    (
                        fsvs_core::laws::ServoLaw::gain(&*inner),
                        fsvs_core::laws::ServoLaw::adaptive_gain(&*inner),
                    )
                };
                law.ctor.reduce(slf.as_any(), gain, crate::gain::to_py(adaptive))
            }

            $(
            #[doc = $ndoc]
            #[getter]
            fn n_points(&self) -> usize {
                self.inner.lock().len()
            }
            )?

            $(
            #[doc = $edoc]
            #[getter]
            fn error_rms(&self) -> f64 {
                self.inner.lock().error_rms()
            }
            )?

            $(
            #[doc = $sdoc]
            #[getter]
            fn shift(&self) -> i64 {
                self.inner.lock().last_shift().map_or(-1, |e| e.shift as i64)
            }
            /// Sub-sample shift of the last call (NaN before the first call).
            #[getter]
            fn offset(&self) -> f64 {
                self.inner.lock().last_shift().map_or(f64::NAN, |e| e.offset)
            }
            /// Score in [0, 1] of the last shift (NaN before the first call).
            #[getter]
            fn score(&self) -> f64 {
                self.inner.lock().last_shift().map_or(f64::NAN, |e| e.score)
            }
            /// The aligned current contour of the last call ``(N, 2)``.
            #[getter]
            fn aligned<'py>(
                &self,
                py: Python<'py>,
            ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
                crate::convert::points_to_py(py, self.inner.lock().aligned())
            }
            )?

            $(
            #[doc = $adoc]
            #[getter]
            fn shift(&self) -> usize {
                self.inner.lock().shift()
            }
            /// The correspondence in use: ``"registration"``, ``"shift"`` or ``"given"``.
            #[getter]
            fn correspondence(&self) -> &'static str {
                self.inner.lock().correspondence().name()
            }
            )?
        }
    };
}

pub(crate) use law_pymethods;

/// A law's core object behind a mutex: one law shared by Python threads runs
/// its calls one at a time. A call locks inside ``py.detach``; getters lock with
/// the GIL held. The detached work takes the GIL briefly to run the signal
/// handlers (`crate::interrupt`), so no thread may wait for the lock holding the
/// GIL: a thread that finds the lock taken waits with the GIL released.
pub(crate) struct Shared<T>(Mutex<T>);

impl<T: Send> Shared<T> {
    pub(crate) fn new(inner: T) -> Self {
        Self(Mutex::new(inner))
    }

    /// The core object (a panic of an earlier call does not poison it for good).
    pub(crate) fn lock(&self) -> MutexGuard<'_, T> {
        loop {
            match self.0.try_lock() {
                Ok(guard) => return guard,
                Err(TryLockError::Poisoned(p)) => return p.into_inner(),
                Err(TryLockError::WouldBlock) => {
                    // wait a little without the GIL (taken first if this thread runs
                    // detached: a short wait for it, never while holding the lock)
                    Python::attach(|py| {
                        py.detach(|| std::thread::sleep(std::time::Duration::from_micros(200)))
                    });
                }
            }
        }
    }
}

/// The constructor arguments of a law (deep copies, by keyword), for pickling.
pub(crate) struct Ctor(Py<PyDict>);

impl Ctor {
    /// Deep copies of the keyword arguments `kwargs` (arrays the caller may change later).
    pub(crate) fn new(kwargs: &Bound<'_, PyDict>) -> PyResult<Self> {
        let py = kwargs.py();
        let copy = py.import("copy")?.call_method1("deepcopy", (kwargs,))?;
        Ok(Self(copy.cast_into::<PyDict>()?.unbind()))
    }

    pub(crate) fn clone_ref(&self, py: Python<'_>) -> Self {
        Self(self.0.clone_ref(py))
    }

    /// ``(copyreg.__newobj_ex__, (type(law), (), kwargs))`` with the current gain.
    pub(crate) fn reduce<'py>(
        &self,
        law: &Bound<'py, PyAny>,
        gain: f64,
        adaptive: Option<crate::gain::AdaptiveGain>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = law.py();
        let kwargs = self.0.bind(py).copy()?;
        if kwargs.contains("gain")? {
            kwargs.set_item("gain", gain)?;
        }
        if kwargs.contains("adaptive_gain")? {
            kwargs.set_item("adaptive_gain", adaptive)?;
        }
        let newobj = py.import("copyreg")?.getattr("__newobj_ex__")?;
        let args = (law.get_type(), PyTuple::empty(py), kwargs);
        Ok((newobj, args).into_pyobject(py)?.into_any())
    }
}

/// The [`Ctor`] of a law's constructor arguments, by their Python names
/// (the Rust parameter names): `ctor!(py; desired, depth, gain, ...)`.
macro_rules! ctor {
    ($py:expr; $($name:ident),* $(,)?) => {{
        let kwargs = pyo3::types::PyDict::new($py);
        $( kwargs.set_item(stringify!($name), $name.clone())?; )*
        crate::servo::Ctor::new(&kwargs)?
    }};
}

pub(crate) use ctor;
