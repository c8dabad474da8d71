//! `control_track`, `control_deliver` and `control_mpc`: the control problems of `bendprop
//! control track`, `control deliver` and `control mpc` (`bendprop::control::study`, the code
//! the CLI runs), with the result's arrays as numpy arrays and both runs as `NativeRun`s.

use crate::errors::{input_error, scenario_err};
use crate::interrupt::run_interruptible;
use crate::run::NativeRun;
use crate::scenario::scenario_arg;
use bendprop::control::optim::IterationRecord;
use bendprop::control::report::{controls_rows, mpc_rows, MPC_COLUMNS};
use bendprop::control::study::{
    deliver_scenario, mpc_scenario, track_scenario, DeliverRequest, DeliverStudy, MpcRequest,
    MpcStudy, TrackRequest, TrackStudy,
};
use bendprop::control::{ControlError, Controls, Target};
use bendprop::rod_core::run::CancelToken;
use bendprop::scenario::write::{Staging, WriteOptions};
use bendprop::scenario::{ModelRun, Scenario, ScenarioError};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// A control error as the Python exception (bad input: `InputError` naming the field).
fn control_err(py: Python<'_>, e: ControlError) -> PyErr {
    scenario_err(py, ScenarioError::from(e), false)
}

/// The target: a path to a target CSV (read against the horizon `t_end` [s], errors naming
/// the file, line and column), or a tuple (t [s], mu [m], eps [1/m], w_mu or None, w_eps or
/// None) of float arrays, validated against `t_end`.
fn target_arg(py: Python<'_>, target: &Bound<'_, PyAny>, t_end: f64) -> PyResult<Target> {
    type Col<'py> = PyReadonlyArray1<'py, f64>;
    type Columns<'py> = (
        Col<'py>,
        Col<'py>,
        Col<'py>,
        Option<Col<'py>>,
        Option<Col<'py>>,
    );
    if let Ok((t, mu, eps, w_mu, w_eps)) = target.extract::<Columns<'_>>() {
        let v = |a: &Col<'_>| a.as_array().to_vec();
        let tg = Target {
            t: v(&t),
            mu: v(&mu),
            eps: v(&eps),
            w_mu: w_mu.as_ref().map(v),
            w_eps: w_eps.as_ref().map(v),
        };
        tg.validate(t_end).map_err(|e| control_err(py, e))?;
        return Ok(tg);
    }
    if let Ok(path) = target.extract::<PathBuf>() {
        return Target::read(&path, t_end).map_err(|e| scenario_err(py, e, false));
    }
    Err(input_error(
        py,
        "target",
        "must be a path to a target CSV or columns (t, mu, eps, w_mu, w_eps)",
    ))
}

/// Writes the control folder into `dir` as the CLI does (staged: complete or absent).
fn write_dir(
    py: Python<'_>,
    dir: &Path,
    figures: bool,
    write: impl FnOnce(&Path, WriteOptions) -> bendprop::control::Result<()> + Send,
) -> PyResult<()> {
    py.detach(|| -> bendprop::scenario::error::Result<()> {
        let staging = Staging::begin(dir)?;
        write(
            staging.path(),
            WriteOptions {
                figures,
                png: false,
            },
        )?;
        staging.commit()
    })
    .map_err(|e| scenario_err(py, e, false))
}

/// The parts of a result dict common to both problems: `controls` (controls.csv's columns
/// t [s], alpha [m], beta [-]), `parameters` (name -> value), `history` (iterations.csv's
/// columns), `summary_json`, `rom`, `full` (the runs of the optimised controls).
fn common<'py>(
    py: Python<'py>,
    controls: &Controls,
    history: &[IterationRecord],
    (scenario, rom, full): (&Scenario, &ModelRun, &ModelRun),
    summary: &serde_json::Value,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rows = controls_rows(scenario, controls).map_err(|e| control_err(py, e))?;
    let c = PyDict::new(py);
    for (j, name) in ["t", "alpha", "beta"].into_iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| r[j]).collect();
        c.set_item(name, PyArray1::from_vec(py, v))?;
    }
    d.set_item("controls", c)?;
    let p = PyDict::new(py);
    for (name, v) in controls.family.param_names().into_iter().zip(&controls.p) {
        p.set_item(name, *v)?;
    }
    d.set_item("parameters", p)?;
    let h = PyDict::new(py);
    let iters: Vec<i64> = history.iter().map(|r| r.iteration as i64).collect();
    h.set_item("iteration", PyArray1::from_vec(py, iters))?;
    let col =
        |f: fn(&IterationRecord) -> f64| PyArray1::from_vec(py, history.iter().map(f).collect());
    h.set_item("objective", col(|r| r.objective))?;
    h.set_item("gradient_norm", col(|r| r.gradient_norm))?;
    h.set_item("constraint_violation", col(|r| r.constraint_violation))?;
    h.set_item("step", col(|r| r.step))?;
    d.set_item("history", h)?;
    d.set_item("summary_json", summary.to_string())?;
    for (key, run) in [("rom", rom), ("full", full)] {
        let native = NativeRun {
            run: run.clone(),
            scenario: scenario.clone(),
            custom: false,
            activation_calls: 0,
        };
        d.set_item(key, Bound::new(py, native)?)?;
    }
    Ok(d)
}

/// Runs a study with the GIL released and Ctrl-C as `KeyboardInterrupt`.
fn solve<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(CancelToken) -> bendprop::control::Result<T> + Send,
) -> PyResult<T> {
    let cancel = CancelToken::new();
    let c2 = cancel.clone();
    run_interruptible(py, &cancel, move || f(c2))?.map_err(|e| control_err(py, e))
}

/// `control track`; see `bendprop.control.track`.
#[pyfunction]
#[pyo3(signature = (scenario, target, family = "pwl", knots = 8, smoothness = 0.0, rtol = 1e-8, max_iter = 30, out = None, figures = false))]
pub fn control_track<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    family: &str,
    knots: usize,
    smoothness: f64,
    rtol: f64,
    max_iter: usize,
    out: Option<PathBuf>,
    figures: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_arg(py, scenario)?;
    let req = TrackRequest {
        family: family.into(),
        knots,
        smoothness,
        rtol,
        max_iter,
    };
    req.validate().map_err(|e| control_err(py, e))?;
    let target = target_arg(py, target, sc.t_end)?;
    let st: TrackStudy = solve(py, |cancel| {
        track_scenario(&sc, &target, &req, Some(cancel), &mut |_| {})
    })?;
    if let Some(dir) = out {
        write_dir(py, &dir, figures, |p, wo| st.write(p, wo))?;
    }
    let res = &st.result;
    let d = common(
        py,
        &res.controls,
        &res.lm.history,
        st.runs.parts(),
        &st.summary,
    )?;
    d.set_item("converged", res.lm.converged)?;
    d.set_item("reason", res.lm.reason.clone())?;
    d.set_item("iterations", res.lm.iterations)?;
    d.set_item("objective", res.lm.objective)?;
    d.set_item("wall_seconds", res.wall_seconds)?;
    Ok(d)
}

/// `control deliver`; see `bendprop.control.deliver`.
#[pyfunction]
#[pyo3(signature = (scenario, s_target, t_final, eps_min, family = "pwl", knots = 8, rtol = 1e-8, max_iter = 200, out = None, figures = false, method = "sqp"))]
pub fn control_deliver<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    s_target: f64,
    t_final: f64,
    eps_min: f64,
    family: &str,
    knots: usize,
    rtol: f64,
    max_iter: usize,
    out: Option<PathBuf>,
    figures: bool,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_arg(py, scenario)?;
    let req = DeliverRequest {
        family: family.into(),
        knots,
        rtol,
        max_iter,
        method: method.into(),
        ..DeliverRequest::new(s_target, t_final, eps_min)
    };
    // The checks before the computation (as the CLI, which makes no folder on bad input).
    req.validate()
        .and_then(|_| req.delivery(&sc))
        .and_then(|_| req.horizon(&sc))
        .map_err(|e| control_err(py, e))?;
    let st: DeliverStudy = solve(py, |cancel| {
        deliver_scenario(&sc, &req, Some(cancel), &mut |_| {})
    })?;
    if let Some(dir) = out {
        write_dir(py, &dir, figures, |p, wo| st.write(p, wo))?;
    }
    let res = &st.result;
    let d = common(
        py,
        &res.controls,
        &res.history,
        st.runs.parts(),
        &st.summary,
    )?;
    d.set_item("converged", res.converged)?;
    d.set_item("reason", res.reason.clone())?;
    d.set_item("iterations", res.iterations)?;
    d.set_item("objective", res.effort)?;
    d.set_item("effort", res.effort)?;
    d.set_item("mu_final", res.mu_final)?;
    d.set_item("eps_min", res.eps_min)?;
    d.set_item("wall_seconds", res.wall_seconds)?;
    Ok(d)
}

/// `control mpc`; see `bendprop.control.mpc`.
#[pyfunction]
#[pyo3(signature = (scenario, target, interval = 0.05, horizon = 0.2, knots = 4, iterations = 1, rtol = 1e-6, out = None, figures = false))]
pub fn control_mpc<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    interval: f64,
    horizon: f64,
    knots: usize,
    iterations: usize,
    rtol: f64,
    out: Option<PathBuf>,
    figures: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_arg(py, scenario)?;
    let req = MpcRequest {
        knots,
        iterations,
        rtol,
        ..MpcRequest::new(interval, horizon)
    };
    // The checks before the computation (as the CLI, which makes no folder on bad input).
    req.options(&sc).map_err(|e| control_err(py, e))?;
    let target = target_arg(py, target, sc.t_end)?;
    let st: MpcStudy = solve(py, |cancel| {
        mpc_scenario(&sc, &target, &req, Some(cancel), &mut |_| {})
    })?;
    if let Some(dir) = out {
        write_dir(py, &dir, figures, |p, wo| st.write(p, wo))?;
    }
    let res = &st.result;
    let hist: Vec<IterationRecord> = res.steps.iter().map(|s| s.record()).collect();
    let runs = (&st.scenario, &st.rom, &res.full);
    let d = common(py, &res.applied, &hist, runs, &st.summary)?;
    d.set_item("converged", res.completed)?;
    d.set_item("reason", res.reason.clone())?;
    d.set_item("iterations", res.steps.len())?;
    d.set_item(
        "objective",
        res.steps.last().map_or(f64::NAN, |s| s.objective),
    )?;
    d.set_item("wall_seconds", res.wall_seconds)?;
    let rows = mpc_rows(res);
    let steps = PyDict::new(py);
    for (k, name) in MPC_COLUMNS.into_iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| r[k]).collect();
        steps.set_item(name, PyArray1::from_vec(py, v))?;
    }
    d.set_item("steps", steps)?;
    Ok(d)
}
