//! The error type of drag-muscle.

use rod_core::RodError;
use thiserror::Error;

/// Errors of drag-muscle: invalid law parameters, each naming the field and value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LawError {
    /// A parameter failed rod-core's validation.
    #[error(transparent)]
    Param(#[from] RodError),
    /// A piecewise-linear table is malformed.
    #[error("schedule table `{field}`: {reason}")]
    BadTable {
        /// Which table.
        field: &'static str,
        /// Why it is refused.
        reason: String,
    },
}
