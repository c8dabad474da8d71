//! Errors of the command line and their exit codes (interface.md): 0 success, 1 a simulation
//! that could not run (or diverged), 2 bad usage or bad input, 130 Ctrl-C, 143 SIGTERM.

use scenario::ScenarioError;
use std::fmt;

/// Exit code of a successful run.
pub const EXIT_OK: i32 = 0;
/// Exit code of a simulation that could not run or diverged.
pub const EXIT_RUN: i32 = 1;
/// Exit code of bad usage or bad input.
pub const EXIT_USAGE: i32 = 2;
/// Exit code of a run stopped by Ctrl-C (SIGINT).
pub const EXIT_INTERRUPTED: i32 = 130;
/// Exit code of a run stopped by SIGTERM (a batch scheduler's time limit).
pub const EXIT_TERMINATED: i32 = 143;

/// An error of the command line: the library's error, or bad usage of a flag.
#[derive(Debug)]
pub enum CliError {
    /// Bad flag or flag combination (exit 2).
    Usage {
        /// The flag concerned, e.g. `--v0`.
        flag: String,
        /// What is wrong.
        msg: String,
    },
    /// An error of the library (exit 2 for bad input, 1 otherwise).
    Lib(ScenarioError),
}

impl CliError {
    /// A usage error about `flag`.
    pub fn usage(flag: impl Into<String>, msg: impl Into<String>) -> Self {
        CliError::Usage {
            flag: flag.into(),
            msg: msg.into(),
        }
    }

    /// The process exit code of this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage { .. } => EXIT_USAGE,
            CliError::Lib(e) if e.is_input() => EXIT_USAGE,
            CliError::Lib(_) => EXIT_RUN,
        }
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::Lib(e)
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage { flag, msg } => write!(f, "{flag}: {msg}"),
            CliError::Lib(e) => {
                write!(f, "{e}")?;
                // The chain of causes (a run's error keeps its source).
                let mut src = std::error::Error::source(e);
                while let Some(s) = src {
                    let text = s.to_string();
                    if !e.to_string().contains(&text) {
                        write!(f, ": {text}")?;
                    }
                    src = s.source();
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for CliError {}

/// Result of the command line.
pub type CliResult<T> = Result<T, CliError>;
