//! The error type of the scenario layer. Every variant says what it is about: bad input names
//! the file (when there is one), the 1-based line and the field; a run that could not be done
//! keeps its cause as the error source.

use std::fmt;
use std::path::{Path, PathBuf};

/// Errors of the scenario layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Bad input: a scenario value, a TOML document, a CSV file, a grid (the CLI exits 2).
    #[error("{}", InputDisplay { file: file.as_deref(), line: *line, field: field.as_deref(), msg })]
    Input {
        /// The file, when the input came from one.
        file: Option<PathBuf>,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The field: a TOML key (`numerics.rtol`), a CSV column, a flag.
        field: Option<String>,
        /// What is wrong.
        msg: String,
    },
    /// A run or computation that could not be done (the CLI exits 1); `source` is the cause.
    #[error("{context}: {source}")]
    Run {
        /// What was being done, e.g. `ROM run`.
        context: String,
        /// The cause.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A run that could not be done, with a message only.
    #[error("{0}")]
    Failed(String),
    /// An I/O failure on `path` (the CLI exits 1).
    #[error("{}: {source}", path.display())]
    Io {
        /// The path concerned.
        path: PathBuf,
        /// The failure.
        #[source]
        source: std::io::Error,
    },
}

struct InputDisplay<'a> {
    file: Option<&'a Path>,
    line: Option<usize>,
    field: Option<&'a str>,
    msg: &'a str,
}

impl fmt::Display for InputDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut sep = "";
        if let Some(p) = self.file {
            write!(f, "{}", p.display())?;
            sep = ", ";
        }
        if let Some(l) = self.line {
            write!(f, "{sep}line {l}")?;
            sep = ", ";
        }
        if let Some(fd) = self.field {
            write!(f, "{sep}field `{fd}`")?;
            sep = ", ";
        }
        if sep.is_empty() {
            write!(f, "{}", self.msg)
        } else {
            write!(f, ": {}", self.msg)
        }
    }
}

impl ScenarioError {
    /// Bad input in `file` (if any) at `line` (1-based), `field`.
    pub fn input(
        file: Option<&Path>,
        line: Option<usize>,
        field: Option<&str>,
        msg: impl Into<String>,
    ) -> Self {
        ScenarioError::Input {
            file: file.map(Path::to_path_buf),
            line,
            field: field.map(str::to_string),
            msg: msg.into(),
        }
    }

    /// Bad value of `field` (no file).
    pub fn field(field: impl Into<String>, msg: impl Into<String>) -> Self {
        ScenarioError::Input {
            file: None,
            line: None,
            field: Some(field.into()),
            msg: msg.into(),
        }
    }

    /// A computation `context` that failed because of `source`.
    pub fn run(
        context: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        ScenarioError::Run {
            context: context.into(),
            source: Box::new(source),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// True for bad input (the CLI's exit code 2), false for a failed run or I/O (exit 1).
    pub fn is_input(&self) -> bool {
        matches!(self, ScenarioError::Input { .. })
    }

    /// The same input error located in `file` (a scenario read from a file).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            ScenarioError::Input {
                file: None,
                line,
                field,
                msg,
            } => ScenarioError::Input {
                file: Some(path.to_path_buf()),
                line,
                field,
                msg,
            },
            other => other,
        }
    }
}

/// Result of the scenario layer.
pub type Result<T, E = ScenarioError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_errors_name_file_line_and_field() {
        let e = ScenarioError::input(
            Some(Path::new("a.toml")),
            Some(3),
            Some("rod.length"),
            "bad",
        );
        assert_eq!(e.to_string(), "a.toml, line 3, field `rod.length`: bad");
        assert!(e.is_input());
        let e = ScenarioError::field("--v0", "need three fields");
        assert_eq!(e.to_string(), "field `--v0`: need three fields");
        let e = ScenarioError::input(None, None, None, "plain");
        assert_eq!(e.to_string(), "plain");
        let io = ScenarioError::io(
            Path::new("x"),
            std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        );
        assert!(!io.is_input());
        assert!(std::error::Error::source(&io).is_some());
    }
}
