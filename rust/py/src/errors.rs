//! Core errors and panics as Python exceptions.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;


/// The core's one error type becomes `ValueError`; its message names the
/// parameter. A cancelled call (which only [`crate::interrupt`] asks for,
/// on a signal) is `KeyboardInterrupt`.
pub(crate) fn to_py(err: rpms_core::Error) -> PyErr {
    match err {
        rpms_core::Error::Cancelled => PyKeyboardInterrupt::new_err(err.to_string()),
        _ => PyValueError::new_err(err.to_string()),
    }
}

/// A panic's payload as the `RuntimeError` the bindings raise for it.
pub(crate) fn panic_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    PyRuntimeError::new_err(format!("internal error in rpms core (please report): {msg}"))
}

/// Runs core work without the GIL; a panic becomes `RuntimeError` instead of
/// reaching the interpreter as a `PanicException`. For short calls: a long
/// one goes through [`crate::interrupt::interruptible`], which Ctrl-C stops.
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> rpms_core::Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(result) => result.map_err(to_py),
        Err(payload) => Err(panic_error(payload)),
    }
}
