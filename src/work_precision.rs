//! `bendprop work-precision`: integrator error against cost (issue 7; filled in by its owner).

use crate::error::{CliError, CliResult};
use std::path::Path;

/// Runs the work-precision benchmark of `model` into `out` (not yet available: exit 1).
pub fn run(model: &str, out: Option<&Path>) -> CliResult<i32> {
    let _ = out;
    Err(CliError::Run(format!(
        "work-precision --model {model}: not yet available in this build"
    )))
}
