//! Long computations with the GIL released that Ctrl-C stops: the design
//! report, the layout search, the identifications and batch forward
//! kinematics.

use pyo3::prelude::*;
use std::cell::RefCell;
use stewart_core::cancel::Cancel;

/// Run `work` with the GIL released, handing it a [`Cancel`] whose hook
/// re-attaches and runs Python's signal handlers (at most every
/// [`stewart_core::cancel::POLL_EVERY`]): the exception a handler raises
/// (KeyboardInterrupt for Ctrl-C) stops the work and is returned instead of
/// its result.
pub fn detach_interruptible<T: Send>(py: Python<'_>, work: impl FnOnce(&Cancel) -> T + Send) -> PyResult<T> {
    let (out, signal) = py.detach(|| {
        let signal: RefCell<Option<PyErr>> = RefCell::new(None);
        let hook = || match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                *signal.borrow_mut() = Some(e);
                true
            }
        };
        let out = work(&Cancel::new(&hook));
        (out, signal.into_inner())
    });
    match signal {
        Some(e) => Err(e),
        None => Ok(out),
    }
}
