//! The error type of rod-core.

use thiserror::Error;

/// Errors of rod-core: each variant names the offending field and value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RodError {
    /// A parameter is NaN or infinite.
    #[error("parameter `{field}` must be finite, got {value}")]
    NotFinite {
        /// Name of the parameter.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be strictly positive is not.
    #[error("parameter `{field}` must be > 0, got {value}")]
    NotPositive {
        /// Name of the parameter.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter that must be non-negative is negative.
    #[error("parameter `{field}` must be >= 0, got {value}")]
    Negative {
        /// Name of the parameter.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter lies outside its allowed range.
    #[error("parameter `{field}` = {value} is outside {range}")]
    OutOfRange {
        /// Name of the parameter.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, human readable (e.g. "(-1, 0.5]").
        range: &'static str,
    },
    /// An integer parameter (a count) is invalid.
    #[error("parameter `{field}` = {value} is invalid: {reason}")]
    BadCount {
        /// Name of the parameter.
        field: &'static str,
        /// The value given.
        value: usize,
        /// Why it is refused.
        reason: &'static str,
    },
    /// Input data (samples, grids) are malformed.
    #[error("invalid input `{field}`: {reason}")]
    BadInput {
        /// What input is wrong.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

/// Checks that `value` is finite.
pub fn finite(field: &'static str, value: f64) -> Result<f64, RodError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(RodError::NotFinite { field, value })
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &'static str, value: f64) -> Result<f64, RodError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(RodError::NotPositive { field, value })
    }
}

/// Checks that `value` is finite and non-negative.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64, RodError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(RodError::Negative { field, value })
    }
}
