//! # bendprop._native
//!
//! The native half of the Python package `bendprop` (PyO3, abi3): thin wrappers over the
//! library API of the scenario layer (`Scenario`, `run`, `compare`, `sweep`), the fit
//! (`project`, `fit_points`) and the control problems (`control::study`: `control_track`,
//! `control_deliver`, `control_mpc`), returning numpy arrays. The pure-Python package around it
//! (`python/bendprop/__init__.py`) adds the result classes, `to_pandas` and the docstrings
//! users read; this crate's rules:
//!
//! - every computation runs with the GIL released, on a worker thread, while the calling
//!   thread runs Python's signal handlers every 20 ms (module `interrupt`): Ctrl-C sets the run's
//!   cancellation token and raises `KeyboardInterrupt` once the worker has stopped;
//! - bad input raises `bendprop.InputError` (a `ValueError`) naming the field; a run that
//!   could not be done raises `bendprop.SimulationError`; nothing panics into Python;
//! - a Python activation `u(s, t)` runs in both models through
//!   `drag_muscle::Activation::eval_nodes` (module `activation`).

mod activation;
mod control;
mod convert;
mod errors;
mod fit;
mod interrupt;
mod run;
mod scenario;
mod sweep;

use pyo3::prelude::*;

/// The native module `bendprop._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::NativeRun>()?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run::compare, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(fit::project, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit_points, m)?)?;
    m.add_function(wrap_pyfunction!(control::control_track, m)?)?;
    m.add_function(wrap_pyfunction!(control::control_deliver, m)?)?;
    m.add_function(wrap_pyfunction!(control::control_mpc, m)?)?;
    // mpc.csv's columns, written once (bendprop.control.MPC_COLUMNS reads them).
    m.add(
        "MPC_COLUMNS",
        bendprop::control::report::MPC_COLUMNS.to_vec(),
    )?;
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("STATES_COLUMNS", run::STATES_COLUMNS.to_vec())?;
    m.add(
        "BUILTIN_SCENARIOS",
        bendprop::scenario::BUILTIN_NAMES.to_vec(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
