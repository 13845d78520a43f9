//! Ctrl-C during a core call: the call runs with the GIL released and
//! [`fsvs_core::interrupt`]'s check installed; the check re-acquires the GIL
//! briefly (at most every `fsvs_core::interrupt::PERIOD`) to run Python's signal
//! handlers (`Python::check_signals`, effective on the main thread). When a
//! handler raises (`KeyboardInterrupt`), the core call stops and returns
//! `Interrupted`, and the binding raises the handler's exception.

use std::cell::RefCell;

use pyo3::prelude::*;

use crate::errors::ToPyErr;

thread_local! {
    /// The exception a signal handler raised during the current core call.
    static PENDING: RefCell<Option<PyErr>> = const { RefCell::new(None) };
}

/// The check installed for a core call: runs the signal handlers, true when one raised.
fn signals() -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(err) => {
            PENDING.with(|p| *p.borrow_mut() = Some(err));
            true
        }
    })
}

/// The exception a signal handler raised during the last core call, if any (taken).
pub fn take() -> Option<PyErr> {
    PENDING.with(|p| p.borrow_mut().take())
}

/// Runs `call` with the GIL released and Ctrl-C enabled, mapping its error. An
/// exception raised by a signal handler during the call is raised whatever the call
/// returned (a core step that turns a failure into a fallback cannot swallow it).
pub fn detach<T, E>(py: Python<'_>, call: impl FnOnce() -> Result<T, E> + Send) -> PyResult<T>
where
    T: Send,
    E: ToPyErr + Send,
{
    let _ = take();
    let out = py.detach(|| fsvs_core::interrupt::with_check(signals, call));
    if let Some(err) = take() {
        return Err(err);
    }
    out.map_err(|e| e.to_py())
}
