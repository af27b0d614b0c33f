//! Stopping a long computation from outside: the design report, the layout
//! search, the identifications and batch forward kinematics poll a
//! [`Cancel`] as they go and return [`Interrupted`] when its hook says so.
//!
//! The core does no I/O and knows no signals: the caller's hook does (the
//! CLI reads a flag its signal handler sets; the Python binding runs the
//! interpreter's signal handlers). The hook is called at most every
//! [`POLL_EVERY`] of wall time, so a hook that costs a few microseconds (or
//! takes a lock) is cheap; the computations poll far more often than that,
//! so a stop takes effect within about `POLL_EVERY` of the hook first
//! seeing the request.

use std::cell::Cell;
use std::time::{Duration, Instant};
use thiserror::Error;

/// Wall time between two calls of the hook.
pub const POLL_EVERY: Duration = Duration::from_millis(20);

/// The computation was stopped by its caller's [`Cancel`] hook.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("interrupted")]
pub struct Interrupted;

/// A cancellation hook polled on a wall-time budget (module docs).
pub struct Cancel<'a> {
    hook: Option<&'a dyn Fn() -> bool>,
    /// when the hook was last called (`None`: not yet, so the first check calls it)
    last: Cell<Option<Instant>>,
}

impl<'a> Cancel<'a> {
    /// Stop when `hook` returns true; it is called at the first check and
    /// then at most every [`POLL_EVERY`].
    pub fn new(hook: &'a dyn Fn() -> bool) -> Self {
        Self { hook: Some(hook), last: Cell::new(None) }
    }

    /// Never stop (and never read the clock).
    pub fn never() -> Cancel<'static> {
        Cancel { hook: None, last: Cell::new(None) }
    }

    /// `Err(Interrupted)` when the hook, called if [`POLL_EVERY`] has passed
    /// since its last call, asks to stop.
    pub fn check(&self) -> Result<(), Interrupted> {
        let Some(hook) = self.hook else { return Ok(()) };
        let now = Instant::now();
        if self.last.get().is_some_and(|t| now.duration_since(t) < POLL_EVERY) {
            return Ok(());
        }
        self.last.set(Some(now));
        if hook() { Err(Interrupted) } else { Ok(()) }
    }
}

impl std::fmt::Debug for Cancel<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cancel").field("hook", &self.hook.is_some()).field("last", &self.last.get()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hook_is_called_at_the_first_check_then_on_the_budget() {
        let calls = Cell::new(0);
        let hook = || {
            calls.set(calls.get() + 1);
            false
        };
        let c = Cancel::new(&hook);
        let start = Instant::now();
        c.check().unwrap();
        assert_eq!(calls.get(), 1);
        for _ in 0..100_000 {
            c.check().unwrap();
        }
        // one call per POLL_EVERY of the time the checks took, however slow the machine
        let budgets = (start.elapsed().as_nanos() / POLL_EVERY.as_nanos()) as usize;
        assert!(calls.get() <= 1 + budgets, "{} calls in {budgets} budgets", calls.get());
        let before = calls.get();
        std::thread::sleep(POLL_EVERY);
        c.check().unwrap();
        assert_eq!(calls.get(), before + 1);
        let stop = || true;
        assert_eq!(Cancel::new(&stop).check(), Err(Interrupted));
        assert_eq!(Cancel::never().check(), Ok(()));
    }
}
