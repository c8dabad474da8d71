//! `bendprop simulate`: one run of one model, and the writer of a model folder (states.csv,
//! curvature.csv, shape.csv, summary.json, figures) shared with `compare` and `demo`.

use crate::error::{CliError, CliResult};
use crate::figures::{self, CurvatureFig, ShapeFig, StatesFig};
use crate::models::{self, Model};
use crate::output::{self, json_bytes, write_atomic};
use crate::run::{install_interrupt_handler, RunResult};
use crate::scenario::{self, Scenario};
use crate::ScenarioArgs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Loads the scenario of `--scenario`/`--config` and applies `--t-end`.
pub fn load_scenario(src: &ScenarioArgs, t_end: Option<f64>) -> CliResult<Scenario> {
    let mut sc = scenario::from_flags(src.scenario.as_deref(), src.config.as_deref())?;
    if let Some(t) = t_end {
        apply_t_end(&mut sc, t)?;
    }
    Ok(sc)
}

/// Replaces the horizon (snapshots beyond it are dropped).
pub fn apply_t_end(sc: &mut Scenario, t: f64) -> CliResult<()> {
    if !(t.is_finite() && t > 0.0) {
        return Err(CliError::usage(
            "--t-end",
            format!("horizon must be finite and > 0 s, got {t}"),
        ));
    }
    sc.t_end = t;
    sc.snapshot_times.retain(|&x| x <= t * (1.0 + 1e-12));
    if sc.snapshot_times.last().is_some_and(|&x| x < t) {
        // Always include the end of the horizon as the last snapshot.
        sc.snapshot_times.push(t);
    }
    Ok(())
}

/// alpha(t) [m] sampled at the run's sample times, if the scenario is activated.
pub fn alpha_series(sc: &Scenario, run: &RunResult) -> Option<Vec<(f64, f64)>> {
    sc.activation.as_ref()?;
    Some(
        run.samples
            .iter()
            .filter_map(|s| sc.alpha(s.t).map(|a| (s.t, a)))
            .collect(),
    )
}

/// Writes a model folder; returns the output wall time [s] (also stored in summary.json).
pub fn write_run(dir: &Path, sc: &Scenario, run: &RunResult, png: bool) -> CliResult<f64> {
    let t0 = Instant::now();
    output::ensure_dir(dir)?;
    write_atomic(
        &dir.join("states.csv"),
        output::states_csv(&run.samples).as_bytes(),
    )?;
    write_atomic(
        &dir.join("curvature.csv"),
        output::curvature_csv(run).as_bytes(),
    )?;
    write_atomic(&dir.join("shape.csv"), output::shape_csv(run).as_bytes())?;
    let model_name = if run.model == "full" {
        "full Cosserat rod"
    } else {
        "reduced-order model"
    };
    let shape = ShapeFig {
        title: format!("{}: arm shapes, {model_name}", sc.name),
        snaps: run
            .snapshots
            .iter()
            .map(|s| (s.t, s.x.as_slice(), s.y.as_slice()))
            .collect(),
    };
    figures::write_figure(&dir.join("shape.svg"), &shape, png)?;
    let curv = CurvatureFig {
        title: format!("{}: curvature snapshots, {model_name}", sc.name),
        snaps: run
            .snapshots
            .iter()
            .map(|s| (s.t, s.s_kappa.as_slice(), s.kappa.as_slice()))
            .collect(),
    };
    figures::write_figure(&dir.join("curvature.svg"), &curv, png)?;
    let label = if run.model == "full" {
        "full model, projected"
    } else {
        "ROM"
    };
    let color = if run.model == "full" {
        figures::FULL_COLOR
    } else {
        figures::ROM_COLOR
    };
    let states = StatesFig {
        title: format!("{}: (mu, eps) over time, {model_name}", sc.name),
        runs: vec![(
            label.to_string(),
            color,
            false,
            run.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
        )],
        alpha: alpha_series(sc, run),
    };
    figures::write_figure(&dir.join("states.svg"), &states, png)?;
    let secs = t0.elapsed().as_secs_f64();
    write_atomic(
        &dir.join("summary.json"),
        &json_bytes(&output::summary_json(run, secs)),
    )?;
    Ok(secs)
}

/// Prints a one-line report of a run on stderr.
pub fn report(run: &RunResult, dir: &Path) {
    eprintln!(
        "bendprop: {} on {}: {} at t = {:.4} s ({} steps, {:.3} s integration{}) -> {}",
        run.model,
        run.scenario,
        run.stop.id(),
        run.t_reached,
        run.steps,
        run.wall_seconds,
        if run.projection_seconds > 0.0 {
            format!(", {:.3} s projection", run.projection_seconds)
        } else {
            String::new()
        },
        dir.display()
    );
    if !run.stop_detail.is_empty() && run.stop != crate::run::Stop::Completed {
        eprintln!("bendprop: stop detail: {}", run.stop_detail);
    }
}

/// `bendprop simulate`.
pub fn run(
    model: Model,
    src: &ScenarioArgs,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    png: bool,
) -> CliResult<i32> {
    figures::check_png(png)?;
    let sc = load_scenario(src, t_end)?;
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("out/{}-{}", model.id(), sc.name)));
    install_interrupt_handler();
    let run = models::run(model, &sc)?;
    write_run(&dir, &sc, &run, png)?;
    report(&run, &dir);
    Ok(run.stop.exit_code())
}
