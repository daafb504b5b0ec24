//! One error type for the core; the bindings map each variant to a Python exception.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A vehicle or scenario file could not be read: `file`, and the key/line in `message`.
    Parse { file: String, message: String },
    /// A value is outside what the model accepts (NaN, non-positive mass, ...).
    Invalid { field: String, message: String },
    /// Newton found no trim.
    Trim { message: String, residual: f64 },
    /// The state left the model's domain during a simulation.
    Domain { message: String, time: f64 },
    /// A matrix needed by the controller is singular.
    Singular { message: String },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parse { file, message } => write!(f, "{file}: {message}"),
            Error::Invalid { field, message } => write!(f, "{field}: {message}"),
            Error::Trim { message, residual } => write!(f, "{message} (residual {residual:.3e})"),
            Error::Domain { message, time } => write!(f, "{message} at t = {time} s"),
            Error::Singular { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn invalid(field: &str, message: impl Into<String>) -> Error {
    Error::Invalid { field: field.to_string(), message: message.into() }
}

/// Reject NaN and infinities, naming the field.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(invalid(field, format!("element {i} is not finite ({})", values[i]))),
    }
}
