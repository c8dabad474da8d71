//! Error reporting of the command line: every error knows its exit code (interface.md: 1 for a
//! simulation that could not run, 2 for bad usage or bad input) and names the file, line and
//! field (or the flag) it is about.

use std::fmt;
use std::path::{Path, PathBuf};

/// Exit code of a successful run.
pub const EXIT_OK: i32 = 0;
/// Exit code of a simulation that could not run or diverged.
pub const EXIT_RUN: i32 = 1;
/// Exit code of bad usage or bad input.
pub const EXIT_USAGE: i32 = 2;
/// Exit code of a run stopped by Ctrl-C.
pub const EXIT_INTERRUPTED: i32 = 130;

/// An error of the command line.
#[derive(Debug)]
pub enum CliError {
    /// Bad flag or flag combination (exit 2).
    Usage {
        /// The flag concerned, e.g. `--v0`.
        flag: String,
        /// What is wrong.
        msg: String,
    },
    /// Bad input file content (exit 2).
    Input {
        /// The file.
        file: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// Field (column or TOML key), when known.
        field: Option<String>,
        /// What is wrong.
        msg: String,
    },
    /// A run that could not be done (exit 1).
    Run(String),
    /// An I/O failure (exit 1).
    Io {
        /// The path concerned.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
}

impl CliError {
    /// A usage error about `flag`.
    pub fn usage(flag: impl Into<String>, msg: impl Into<String>) -> Self {
        CliError::Usage {
            flag: flag.into(),
            msg: msg.into(),
        }
    }

    /// An input error in `file` at `line` (1-based), `field`.
    pub fn input(
        file: &Path,
        line: Option<usize>,
        field: Option<&str>,
        msg: impl Into<String>,
    ) -> Self {
        CliError::Input {
            file: file.to_path_buf(),
            line,
            field: field.map(str::to_string),
            msg: msg.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        CliError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The process exit code of this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage { .. } | CliError::Input { .. } => EXIT_USAGE,
            CliError::Run(_) | CliError::Io { .. } => EXIT_RUN,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Usage { flag, msg } => write!(f, "{flag}: {msg}"),
            CliError::Input {
                file,
                line,
                field,
                msg,
            } => {
                write!(f, "{}", file.display())?;
                if let Some(l) = line {
                    write!(f, ", line {l}")?;
                }
                if let Some(fd) = field {
                    write!(f, ", field `{fd}`")?;
                }
                write!(f, ": {msg}")
            }
            CliError::Run(msg) => write!(f, "{msg}"),
            CliError::Io { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for CliError {}

/// Result of the command line.
pub type CliResult<T> = Result<T, CliError>;
