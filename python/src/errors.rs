//! Exceptions of the module and the mapping of the library's errors onto them.
//!
//! - `bendprop.InputError` (a `ValueError`): bad input; its message names the field (a TOML
//!   key such as `numerics.rtol`, an argument such as `kappa`), and the attributes `field`,
//!   `line`, `file` carry what is known.
//! - `bendprop.SimulationError` (a `RuntimeError`): a run that diverged or could not be done.

use bendprop::scenario::ScenarioError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    bendprop,
    InputError,
    PyValueError,
    "Bad input (a ValueError): the message names the field; attributes `field` (e.g. \
     'numerics.rtol' or 'kappa'), `line` (1-based line of a TOML document, or None) and `file`."
);

pyo3::create_exception!(
    bendprop,
    SimulationError,
    PyRuntimeError,
    "A run that diverged or could not be done (a RuntimeError). Where a run was computed, its \
     result (up to the last finite sample) is the attribute `run` (or `comparison`)."
);

/// An [`InputError`] about `field` with the given message (`field \`x\`: msg`).
pub fn input_error(py: Python<'_>, field: &str, msg: impl AsRef<str>) -> PyErr {
    input_error_full(py, None, None, Some(field), msg.as_ref(), None)
}

/// An [`InputError`] with every attribute; `text` is the message (default: the library's
/// form `file, line L, field `f`: msg`).
pub fn input_error_full(
    py: Python<'_>,
    file: Option<&str>,
    line: Option<usize>,
    field: Option<&str>,
    msg: &str,
    text: Option<String>,
) -> PyErr {
    let text = text.unwrap_or_else(|| {
        ScenarioError::input(file.map(std::path::Path::new), line, field, msg).to_string()
    });
    let err = InputError::new_err(text);
    let v = err.value(py);
    let _ = v.setattr("field", field);
    let _ = v.setattr("line", line);
    let _ = v.setattr("file", file);
    err
}

/// The Python exception of a library error. `strip_line` drops the line number (for a TOML
/// document the user did not write, e.g. the one `Scenario.replace` builds); `rename` maps a
/// field name (the CLI's flags `--v0` to the keyword `v0`).
pub fn scenario_err(py: Python<'_>, e: ScenarioError, strip_line: bool) -> PyErr {
    match e {
        ScenarioError::Input {
            file,
            line,
            field,
            msg,
        } => {
            let line = if strip_line { None } else { line };
            let field = field.map(|f| keyword_name(&f));
            let file = file.map(|p| p.display().to_string());
            input_error_full(py, file.as_deref(), line, field.as_deref(), &msg, None)
        }
        ScenarioError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => SimulationError::new_err(other.to_string()),
    }
}

/// `--v0` -> `v0`, `--t-end` -> `t_end`, `--v0/--beta0` -> `v0/beta0`; TOML keys unchanged.
pub fn keyword_name(field: &str) -> String {
    field
        .split('/')
        .map(|p| match p.strip_prefix("--") {
            Some(flag) => flag.replace('-', "_"),
            None => p.to_string(),
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// A panic in a worker thread as an exception (a bug, but never an abort of the interpreter).
pub fn panic_error(payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    PyRuntimeError::new_err(format!("bendprop internal error (please report): {what}"))
}
