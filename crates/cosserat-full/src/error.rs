//! The error type of cosserat-full.

use drag_muscle::LawError;
use rod_core::RodError;
use thiserror::Error;

/// Errors of cosserat-full: invalid configurations, each naming the field and the value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FullError {
    /// A rod-core parameter struct failed its validation (also: a custom damping profile
    /// that returned a negative or non-finite coefficient, naming `damping.c_t(s)` or
    /// `damping.c_r(s)` and the arc length).
    #[error(transparent)]
    Param(#[from] RodError),
    /// A drag-muscle law (activation schedule) failed its validation.
    #[error(transparent)]
    Law(#[from] LawError),
    /// A scalar setting of the run is out of its range.
    #[error("setting `{field}` = {value} is invalid: {reason}")]
    BadSetting {
        /// Name of the setting.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The number of elements is too small.
    #[error("n_elements = {value} is invalid: at least 2 elements are needed")]
    TooFewElements {
        /// The value given.
        value: usize,
    },
    /// A forcing plug-in refused its parameters ([`crate::forcing::Forcing::validate`]).
    #[error("forcing `{forcing}`: {reason}")]
    Forcing {
        /// The forcing's name ([`crate::forcing::Forcing::name`]).
        forcing: String,
        /// Why it is refused, naming the field and the value.
        reason: String,
    },
    /// The initial curvature is malformed or not finite somewhere on the arm.
    #[error("initial curvature: {reason}")]
    BadCurvature {
        /// Why it is refused.
        reason: String,
    },
}
