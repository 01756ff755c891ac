//! `rpms._core._testing`: functions that exist only for the tests.

use pyo3::prelude::*;

use crate::errors::detached;


/// Raises a Rust panic inside the core call path (tests the guard).
#[pyfunction]
pub(crate) fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    detached(py, || -> rpms_core::Result<()> { panic!("deliberate test panic") })
}
