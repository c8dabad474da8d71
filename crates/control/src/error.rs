//! The error type of the control crate: bad input names the value or field; a run that could
//! not be done keeps its cause.

use scenario::ScenarioError;

/// Errors of the control crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A bad argument or input value (the CLI exits 2): `field` names it.
    #[error("field `{field}`: {msg}")]
    BadInput {
        /// The field, flag or parameter concerned.
        field: String,
        /// What is wrong, with the offending value.
        msg: String,
    },
    /// An error of the scenario layer (bad input or a failed run).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The ROM could not be built.
    #[error("ROM: {0}")]
    Rom(#[from] bend_rom::RomError),
    /// An invalid schedule (drag-muscle's validation).
    #[error("schedule: {0}")]
    Law(#[from] drag_muscle::LawError),
    /// The integrator refused its settings.
    #[error("integrator: {0}")]
    Integrator(#[from] rod_core::RodError),
    /// A run or an optimisation that could not be completed (the CLI exits 1).
    #[error("{0}")]
    Failed(String),
}

impl ControlError {
    /// A bad-input error about `field`.
    pub fn bad(field: impl Into<String>, msg: impl Into<String>) -> Self {
        ControlError::BadInput {
            field: field.into(),
            msg: msg.into(),
        }
    }

    /// Whether the error is bad input (exit 2) rather than a failed computation (exit 1).
    pub fn is_input(&self) -> bool {
        match self {
            ControlError::BadInput { .. } | ControlError::Law(_) => true,
            ControlError::Scenario(e) => e.is_input(),
            _ => false,
        }
    }
}

impl From<ControlError> for ScenarioError {
    fn from(e: ControlError) -> Self {
        match e {
            ControlError::BadInput { field, msg } => ScenarioError::field(field, msg),
            ControlError::Law(l) => ScenarioError::field("activation", l.to_string()),
            ControlError::Scenario(s) => s,
            other => ScenarioError::Failed(other.to_string()),
        }
    }
}

/// Result of the control crate.
pub type Result<T> = std::result::Result<T, ControlError>;
