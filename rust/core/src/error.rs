//! The one error type of the core. Every variant names what was wrong so the
//! Python layer can raise a `ValueError` that a user can act on.

use std::fmt;

/// Errors returned by the core. None of the public functions panic on bad
/// input; they return one of these instead.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A scalar parameter is outside its physical domain.
    InvalidParameter { name: String, reason: String },
    /// An array has the wrong length or shape.
    Shape { name: String, reason: String },
    /// A fixed RK4 step outside the integrator's stability region for the model.
    UnstableStep {
        /// Requested step, s.
        dt: f64,
        /// h * max|lambda| for the requested step.
        h_lambda_max: f64,
        /// Largest step for which every mode is stable, s.
        max_stable_dt: f64,
    },
    /// A model asked for something it cannot provide (e.g. the state-space
    /// matrices of a nonlinear model).
    Unsupported(String),
    /// A numerical failure such as a singular matrix.
    Numerical(String),
    /// The caller asked the call to stop ([`crate::stop::Stop`]) before it
    /// finished; nothing of its work is returned.
    Cancelled,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => write!(f, "{name}: {reason}"),
            Error::Shape { name, reason } => write!(f, "{name}: {reason}"),
            Error::UnstableStep { dt, h_lambda_max, max_stable_dt } => write!(
                f,
                "dt: a step of {dt:.4e} s makes RK4 unstable for this model \
                 (h*|lambda|max = {h_lambda_max:.3}); the largest stable step is \
                 {max_stable_dt:.4e} s. Use a smaller dt (or dx), or method=\"exact\""
            ),
            Error::Unsupported(msg) => write!(f, "{msg}"),
            Error::Numerical(msg) => write!(f, "numerical failure: {msg}"),
            Error::Cancelled => write!(f, "stopped on request before the work was finished"),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid(name: &str, reason: impl Into<String>) -> Error {
    Error::InvalidParameter { name: name.to_string(), reason: reason.into() }
}
