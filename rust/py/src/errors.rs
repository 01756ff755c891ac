//! Core errors and panics as Python exceptions.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;


/// The core's one error type becomes `ValueError`; its message names the
/// parameter.
pub(crate) fn to_py(err: rpms_core::Error) -> PyErr {
    PyValueError::new_err(err.to_string())
}

/// Runs core work without the GIL; a panic becomes `RuntimeError` instead of
/// reaching the interpreter as a `PanicException`.
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> rpms_core::Result<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(result) => result.map_err(to_py),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in rpms core (please report): {msg}"
            )))
        }
    }
}
