//! The one error type of the core.

use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum Error {
    /// A parameter outside its valid range. `key` is the dotted path of the offending value.
    #[error("{key}: {reason} (got {value})")]
    InvalidParameter {
        key: String,
        value: String,
        reason: String,
    },
    /// A world description that cannot be parsed.
    #[error("invalid world description: {0}")]
    Parse(String),
    /// Arrays of the wrong shape.
    #[error("shape mismatch: {0}")]
    Shape(String),
}

impl Error {
    pub fn invalid(
        key: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// `value` if it is finite and > 0, else an error at `key` that names the unit (e.g. "m", "m/s").
pub(crate) fn positive(key: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            key,
            value,
            format!("must be a finite number > 0 {unit}")
                .trim_end()
                .to_string(),
        ))
    }
}

/// `value` if it is finite, else an error at `key` that names the unit (empty for none).
pub(crate) fn finite(key: &str, value: f64, unit: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else if unit.is_empty() {
        Err(Error::invalid(key, value, "must be finite"))
    } else {
        Err(Error::invalid(
            key,
            value,
            format!("must be finite ({unit})"),
        ))
    }
}
