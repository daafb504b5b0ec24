//! One error type for the core; the bindings map each variant to a Python exception and copy
//! its structured fields (`field`, `file`, `line`, `column`) onto it as attributes.

use std::fmt;

/// Where in a file an error is: 1-based line and column where known.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    pub file: String,
    pub line: Option<usize>,
    pub column: Option<usize>,
}

impl Location {
    /// The location of byte `offset` of `text`.
    pub fn at_offset(file: &str, text: &str, offset: usize) -> Location {
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Location { file: file.to_string(), line: Some(line), column: Some(column) }
    }

    pub fn file(file: &str) -> Location {
        Location { file: file.to_string(), line: None, column: None }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A vehicle or scenario file could not be read: syntax, an unknown key, a wrong type.
    Parse { at: Location, field: Option<String>, message: String },
    /// A value is outside what the model accepts (NaN, non-positive mass, ...); `field` is its
    /// dotted path in the scenario (`dt`, `controller_options.gains_h`), `at` where a file gave it.
    Invalid { field: String, message: String, at: Option<Location> },
    /// A name (controller, vehicle) that fahv does not know.
    UnknownName { field: String, name: String, expected: Vec<String> },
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
            Error::Parse { at, field: Some(field), message } => write!(f, "{at}: {field}: {message}"),
            Error::Parse { at, field: None, message } => write!(f, "{at}: {message}"),
            Error::Invalid { field, message, at: Some(at) } => write!(f, "{at}: {field}: {message}"),
            Error::Invalid { field, message, at: None } => write!(f, "{field}: {message}"),
            Error::UnknownName { field, name, expected } => {
                write!(f, "{field}: unknown name {name:?}; expected one of {expected:?}")
            }
            Error::Trim { message, residual } => write!(f, "{message} (residual {residual:.3e})"),
            Error::Domain { message, time } => write!(f, "{message} at t = {time} s"),
            Error::Singular { message } => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// The dotted path of the offending field, where the error has one.
    pub fn field(&self) -> Option<&str> {
        match self {
            Error::Parse { field, .. } => field.as_deref(),
            Error::Invalid { field, .. } | Error::UnknownName { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The same error reported for `field` (a caller that knows the field's full path).
    pub fn for_field(self, field: &str) -> Error {
        match self {
            Error::Invalid { message, at, .. } => Error::Invalid { field: field.to_string(), message, at },
            Error::UnknownName { name, expected, .. } => {
                Error::UnknownName { field: field.to_string(), name, expected }
            }
            e => e,
        }
    }

    /// The same error located in a file.
    pub fn located(self, loc: Location) -> Error {
        match self {
            Error::Invalid { field, message, .. } => Error::Invalid { field, message, at: Some(loc) },
            Error::Parse { field, message, .. } => Error::Parse { at: loc, field, message },
            e => e,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

pub fn invalid(field: &str, message: impl Into<String>) -> Error {
    Error::Invalid { field: field.to_string(), message: message.into(), at: None }
}

/// Reject NaN and infinities, naming the field.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(invalid(field, format!("element {i} is not finite ({})", values[i]))),
    }
}

/// Reject a number that is not finite and > 0.
pub fn check_positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite and > 0, got {value}")))
    }
}

/// Reject a number that is not finite.
pub fn check_number(field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite, got {value}")))
    }
}
