//! Long core calls that Ctrl-C stops within a slice of time.
//!
//! Python runs signal handlers on the main thread only, and only when that
//! thread runs Python code, so a core call that keeps the main thread for
//! minutes would see Ctrl-C only once it returned. Instead the call runs on
//! a scoped worker thread while the calling thread, without the GIL, waits
//! for it in slices of [`SLICE`] and between slices briefly takes the GIL to
//! let Python run its handlers (`PyErr_CheckSignals`). When a handler
//! raises (Ctrl-C: `KeyboardInterrupt`), the core's [`Stop`] flag is
//! raised, the worker is joined (the core polls the flag between blocks of
//! work and returns `Cancelled`), and the call raises that exception.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::time::Duration;

use pyo3::prelude::*;
use rpms_core::Stop;

use crate::errors::{panic_error, to_py};

/// How long the caller waits between two looks at Python's signals: well
/// under the second a user waits for Ctrl-C, and long enough that taking
/// the GIL 50 times a second costs nothing measurable.
const SLICE: Duration = Duration::from_millis(20);

/// Runs `f` (a long core call, given the stop it must poll) without the
/// GIL on a worker thread, stopping it when a Python signal handler raises
/// (see the module's documentation). A core error becomes a Python one
/// ([`to_py`]), a panic a `RuntimeError`.
pub(crate) fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce(Stop<'_>) -> rpms_core::Result<T> + Send) -> PyResult<T> {
    let flag = AtomicBool::new(false);
    let (outcome, raised) = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, outcome) = sync_channel(1);
            let stop = Stop::on(&flag);
            scope.spawn(move || {
                // The receiver waits for this until it has it: a send never fails.
                let _ = done.send(catch_unwind(AssertUnwindSafe(|| f(stop))));
            });
            let mut raised: Option<PyErr> = None;
            loop {
                match outcome.recv_timeout(SLICE) {
                    Ok(out) => return (Some(out), raised),
                    // The worker died without sending (it cannot: a panic is caught).
                    Err(RecvTimeoutError::Disconnected) => return (None, raised),
                    Err(RecvTimeoutError::Timeout) if raised.is_none() => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            flag.store(true, Ordering::Relaxed);
                            raised = Some(e);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            }
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match outcome {
        Some(Ok(result)) => result.map_err(to_py),
        Some(Err(payload)) => Err(panic_error(payload)),
        None => Err(panic_error(Box::new("the core's worker thread ended without a result"))),
    }
}
