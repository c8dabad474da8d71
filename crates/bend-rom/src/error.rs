//! The error type of bend-rom.

use drag_muscle::LawError;
use rod_core::RodError;
use thiserror::Error;

/// Errors of bend-rom: invalid configurations, each naming the offending field and value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RomError {
    /// A parameter failed rod-core's validation (also: an initial state outside the ansatz's
    /// domain, e.g. eps <= 0 for the Lorentzian, or a custom damping profile with a negative
    /// or non-finite coefficient).
    #[error(transparent)]
    Param(#[from] RodError),
    /// An activation law failed drag-muscle's validation.
    #[error(transparent)]
    Law(#[from] LawError),
    /// A vector has the wrong number of entries for the ansatz.
    #[error(
        "`{field}` has {got} entries, but the ansatz has {expected} coordinates ({names}): \
         give one value per coordinate"
    )]
    Dimension {
        /// Which vector (`q0`, `qdot0`).
        field: &'static str,
        /// Expected length: the ansatz's N.
        expected: usize,
        /// Length given.
        got: usize,
        /// The ansatz's coordinate names, comma separated (e.g. `mu, eps, k`).
        names: String,
    },
    /// The initial mass matrix is already at or below the singularity threshold.
    #[error("initial det M = {det:e} is not above the threshold {threshold:e}")]
    SingularStart {
        /// det M(q0) [kg^N m^(2N) in the units of q].
        det: f64,
        /// The configured threshold.
        threshold: f64,
    },
    /// A request that this crate does not support (e.g. a sweep over an ansatz without eps).
    #[error("unsupported: {0}")]
    Unsupported(String),
}
