//! `bendprop scenario list|show`.

use crate::error::CliResult;
use crate::scenario;

/// Prints the built-in scenario names with their descriptions.
pub fn list() -> CliResult<i32> {
    let mut text = String::new();
    for n in scenario::BUILTIN_NAMES {
        if let Some(sc) = scenario::builtin(n) {
            text.push_str(&format!("{n:<20} {}\n", sc.description));
        }
    }
    crate::output::print_stdout(&text)?;
    Ok(0)
}

/// Prints the built-in scenario `name` as TOML.
pub fn show(name: &str) -> CliResult<i32> {
    let sc = scenario::builtin_or_err(name).map_err(|_| {
        crate::error::CliError::usage(
            "scenario show",
            format!(
                "unknown scenario `{name}`; built-in scenarios: {}",
                scenario::BUILTIN_NAMES.join(", ")
            ),
        )
    })?;
    crate::output::print_stdout(&scenario::to_toml(&sc))?;
    Ok(0)
}
