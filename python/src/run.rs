//! `simulate` and `compare`: either model or both on a scenario, into numpy arrays.

use crate::activation::{CallbackState, PyActivation};
use crate::errors::{input_error, scenario_err};
use crate::interrupt::run_interruptible;
use crate::scenario::scenario_arg;
use bendprop::drag_muscle::ActivationLaw;
use bendprop::rod_core::run::CancelToken;
use bendprop::scenario::compare::Diff;
use bendprop::scenario::write::{summary_json, write_run_dir, Staging, WriteOptions};
use bendprop::scenario::{Model, ModelRun, RunOptions, Scenario};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::Arc;

/// One run of one model (the native half of `bendprop.Run`).
#[pyclass(name = "NativeRun", module = "bendprop._native", frozen)]
pub struct NativeRun {
    pub run: ModelRun,
    pub scenario: Scenario,
    /// The run used a Python activation (its scenario.toml could not reproduce it).
    pub custom: bool,
    /// Calls of the Python activation.
    pub activation_calls: u64,
}

fn columns<'py>(
    py: Python<'py>,
    names: &[&str],
    rows: usize,
    get: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (c, name) in names.iter().enumerate() {
        let v: Vec<f64> = (0..rows).map(|r| get(r, c)).collect();
        d.set_item(*name, PyArray1::from_vec(py, v))?;
    }
    Ok(d)
}

/// The columns of states.csv.
pub const STATES_COLUMNS: [&str; 12] = [
    "t",
    "mu",
    "eps",
    "peak_kappa",
    "s_peak",
    "tip_x",
    "tip_y",
    "kinetic",
    "elastic",
    "muscle",
    "dissipated",
    "muscle_work",
];

#[pymethods]
impl NativeRun {
    /// `rom` or `full`.
    #[getter]
    fn model(&self) -> &'static str {
        self.run.model.id()
    }

    /// Scenario name.
    #[getter]
    fn scenario_name(&self) -> String {
        self.run.scenario.clone()
    }

    /// The scenario that was run (with a Python activation: the scenario's own activation
    /// was replaced by it).
    #[getter]
    fn scenario(&self) -> crate::scenario::PyScenario {
        crate::scenario::PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Requested horizon [s].
    #[getter]
    fn t_end(&self) -> f64 {
        self.run.t_end
    }

    /// Time reached [s].
    #[getter]
    fn t_reached(&self) -> f64 {
        self.run.t_reached
    }

    /// Stop reason id: completed, mass_matrix_singular, diverged, interrupted.
    #[getter]
    fn stop_reason(&self) -> &'static str {
        self.run.stop.id()
    }

    /// What stopped the run, in words.
    #[getter]
    fn stop_detail(&self) -> String {
        self.run.stop.detail()
    }

    /// Calls of the Python activation (0 without one).
    #[getter]
    fn activation_calls(&self) -> u64 {
        self.activation_calls
    }

    /// The columns of states.csv as float64 arrays (SI units).
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.run.samples;
        columns(py, &STATES_COLUMNS, s.len(), |r, c| {
            let x = &s[r];
            [
                x.t,
                x.mu,
                x.eps,
                x.peak_kappa,
                x.s_peak,
                x.tip_x,
                x.tip_y,
                x.kinetic,
                x.elastic,
                x.muscle,
                x.dissipated,
                x.muscle_work,
            ][c]
        })
    }

    /// curvature.csv in long form: t [s], s [m], kappa [1/m].
    fn curvature<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut rows = Vec::new();
        for sn in &self.run.snapshots {
            for (s, k) in sn.s_kappa.iter().zip(&sn.kappa) {
                rows.push([sn.t, *s, *k]);
            }
        }
        columns(py, &["t", "s", "kappa"], rows.len(), |r, c| rows[r][c])
    }

    /// shape.csv in long form: t [s], s [m], x [m], y [m].
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut rows = Vec::new();
        for sn in &self.run.snapshots {
            for ((s, x), y) in sn.s_shape.iter().zip(&sn.x).zip(&sn.y) {
                rows.push([sn.t, *s, *x, *y]);
            }
        }
        columns(py, &["t", "s", "x", "y"], rows.len(), |r, c| rows[r][c])
    }

    /// summary.json of the run as JSON text (output_seconds 0: nothing written).
    fn summary_json(&self) -> String {
        summary_json(&self.run, 0.0).to_string()
    }

    /// Writes the run folder `bendprop simulate` writes (states.csv, curvature.csv,
    /// shape.csv, scenario.toml, summary.json, with `figures` the SVG figures) into `dir`,
    /// staged: the folder appears complete or not at all.
    #[pyo3(signature = (dir, figures = false))]
    fn write(&self, py: Python<'_>, dir: PathBuf, figures: bool) -> PyResult<()> {
        if self.custom {
            return Err(input_error(
                py,
                "out",
                "a run with a Python activation cannot be written as a run folder (its \
                 scenario.toml could not reproduce it); save the arrays instead",
            ));
        }
        write_folder(py, &dir, &self.scenario, &self.run, figures)
    }
}

fn write_folder(
    py: Python<'_>,
    dir: &std::path::Path,
    sc: &Scenario,
    run: &ModelRun,
    figures: bool,
) -> PyResult<()> {
    py.detach(|| -> bendprop::scenario::error::Result<()> {
        let staging = Staging::begin(dir)?;
        write_run_dir(
            staging.path(),
            sc,
            run,
            WriteOptions {
                figures,
                png: false,
            },
        )?;
        staging.commit()
    })
    .map_err(|e| scenario_err(py, e, false))
}

/// `rom` / `full`.
pub fn model_arg(py: Python<'_>, model: &str) -> PyResult<Model> {
    match model {
        "rom" => Ok(Model::Rom),
        "full" => Ok(Model::Full),
        other => Err(input_error(
            py,
            "model",
            format!("unknown model `{other}`: use \"rom\" or \"full\""),
        )),
    }
}

/// The scenario with the horizon, the options with the Python activation.
fn prepare(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    t_end: Option<f64>,
    activation: Option<Py<PyAny>>,
    fd_step: f64,
    breakpoints: Vec<f64>,
) -> PyResult<(Scenario, RunOptions, Option<Arc<CallbackState>>)> {
    let mut sc = scenario_arg(py, scenario)?;
    if let Some(t) = t_end {
        sc.set_t_end(t).map_err(|e| scenario_err(py, e, false))?;
    }
    let cancel = CancelToken::new();
    let mut opts = RunOptions::with_cancel(cancel.clone());
    let mut state = None;
    if let Some(f) = activation {
        let st = CallbackState::new(cancel);
        let act = PyActivation::new(py, f, fd_step, breakpoints, st.clone())?;
        opts.activation = Some(ActivationLaw::custom(act));
        state = Some(st);
    }
    Ok((sc, opts, state))
}

/// Runs `f` interruptibly; a stored activation error wins over the run's result.
fn finish<T: Send>(
    py: Python<'_>,
    opts: &RunOptions,
    state: &Option<Arc<CallbackState>>,
    f: impl FnOnce() -> bendprop::scenario::error::Result<T> + Send,
) -> PyResult<T> {
    let r = run_interruptible(py, &opts.cancel, f)?;
    if let Some(e) = state.as_ref().and_then(|s| s.take_error()) {
        return Err(e);
    }
    r.map_err(|e| scenario_err(py, e, false))
}

/// One model on a scenario; see `bendprop.simulate`.
#[pyfunction]
#[pyo3(signature = (scenario, model = "rom", t_end = None, activation = None, fd_step = 1e-6, breakpoints = Vec::new(), out = None, figures = false))]
pub fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    model: &str,
    t_end: Option<f64>,
    activation: Option<Py<PyAny>>,
    fd_step: f64,
    breakpoints: Vec<f64>,
    out: Option<PathBuf>,
    figures: bool,
) -> PyResult<NativeRun> {
    let model = model_arg(py, model)?;
    let custom = activation.is_some();
    if custom && out.is_some() {
        return Err(input_error(
            py,
            "out",
            "a run with a Python activation cannot be written as a run folder (its \
             scenario.toml could not reproduce it); save the arrays instead",
        ));
    }
    let (sc, opts, state) = prepare(py, scenario, t_end, activation, fd_step, breakpoints)?;
    let run = finish(py, &opts, &state, || {
        bendprop::scenario::run(&sc, model, &opts)
    })?;
    if let Some(dir) = out {
        write_folder(py, &dir, &sc, &run, figures)?;
    }
    Ok(NativeRun {
        run,
        scenario: sc,
        custom,
        activation_calls: state.map_or(0, |s| s.calls()),
    })
}

/// The differences of a comparison as a dict.
fn diff_dict<'py>(py: Python<'py>, d: &Diff) -> PyResult<Bound<'py, PyDict>> {
    let o = PyDict::new(py);
    o.set_item("t_common", d.t_common)?;
    o.set_item("samples_compared", d.n)?;
    o.set_item("mu_rms", d.mu_rms)?;
    o.set_item("mu_max_abs", d.mu_max)?;
    o.set_item("eps_rms", d.eps_rms)?;
    o.set_item("eps_max_abs", d.eps_max)?;
    Ok(o)
}

/// Both models and their differences; see `bendprop.compare`.
#[pyfunction]
#[pyo3(signature = (scenario, t_end = None, activation = None, fd_step = 1e-6, breakpoints = Vec::new()))]
pub fn compare<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    t_end: Option<f64>,
    activation: Option<Py<PyAny>>,
    fd_step: f64,
    breakpoints: Vec<f64>,
) -> PyResult<(NativeRun, NativeRun, Bound<'py, PyDict>)> {
    let custom = activation.is_some();
    let (sc, opts, state) = prepare(py, scenario, t_end, activation, fd_step, breakpoints)?;
    let c = finish(py, &opts, &state, || {
        bendprop::scenario::compare(&sc, &opts)
    })?;
    let calls = state.map_or(0, |s| s.calls());
    let d = diff_dict(py, &c.diff)?;
    Ok((
        NativeRun {
            run: c.rom,
            scenario: sc.clone(),
            custom,
            activation_calls: calls,
        },
        NativeRun {
            run: c.full,
            scenario: sc,
            custom,
            activation_calls: calls,
        },
        d,
    ))
}
