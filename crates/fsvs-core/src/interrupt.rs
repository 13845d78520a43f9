//! Cooperative interruption of long core calls (Ctrl-C in Python).
//!
//! The calls whose duration the caller's options can make long (the rotation
//! estimate's iterations, the registration's refinements, the image blurs of
//! rendering and extraction) call [`poll`] in their loops. Without a check
//! installed (plain Rust use) `poll` is one thread-local read. A caller that
//! wants to stop such a call installs a check for its duration with
//! [`with_check`] (the Python bindings: one that runs Python's signal handlers);
//! `poll` runs it at most every [`PERIOD`] and, when it says stop, the call
//! returns [`Interrupted`] with nothing of the call's result kept.

use std::cell::Cell;
use std::time::{Duration, Instant};

use thiserror::Error;

/// The least time between two runs of the installed check.
pub const PERIOD: Duration = Duration::from_millis(20);

/// The call was stopped by the check installed with [`with_check`].
#[derive(Debug, Error, Clone, Copy, PartialEq, Eq)]
#[error("interrupted")]
pub struct Interrupted;

impl Interrupted {
    /// Names no argument.
    pub fn parameter(&self) -> Option<&'static str> {
        None
    }
}

thread_local! {
    static CHECK: Cell<Option<fn() -> bool>> = const { Cell::new(None) };
    static LAST: Cell<Option<Instant>> = const { Cell::new(None) };
}

/// Runs `f` with `check` installed on this thread: [`poll`] calls it (at most every
/// [`PERIOD`]) and fails when it returns true. The previous check is put back after.
pub fn with_check<R>(check: fn() -> bool, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<fn() -> bool>, Option<Instant>);
    impl Drop for Restore {
        fn drop(&mut self) {
            CHECK.with(|c| c.set(self.0));
            LAST.with(|l| l.set(self.1));
        }
    }
    let _restore = Restore(
        CHECK.with(|c| c.replace(Some(check))),
        LAST.with(|l| l.get()),
    );
    LAST.with(|l| l.set(Some(Instant::now())));
    f()
}

/// `Err(Interrupted)` when the installed check (if any) says stop; called by the
/// long loops of the core.
pub fn poll() -> Result<(), Interrupted> {
    let Some(check) = CHECK.with(|c| c.get()) else {
        return Ok(());
    };
    let now = Instant::now();
    if LAST
        .with(|l| l.get())
        .is_some_and(|t| now.duration_since(t) < PERIOD)
    {
        return Ok(());
    }
    LAST.with(|l| l.set(Some(now)));
    if check() {
        Err(Interrupted)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_stops_the_polls_and_is_removed_after() {
        assert_eq!(poll(), Ok(()));
        let stopped = with_check(
            || true,
            || {
                std::thread::sleep(PERIOD);
                poll()
            },
        );
        assert_eq!(stopped, Err(Interrupted));
        assert_eq!(
            with_check(
                || false,
                || {
                    std::thread::sleep(PERIOD);
                    poll()
                }
            ),
            Ok(())
        );
        assert_eq!(poll(), Ok(()));
    }
}
