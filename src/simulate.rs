//! `bendprop simulate` and `bendprop compare`: one model or both on one scenario, written as
//! interface.md's run folders.

use crate::error::{CliError, CliResult, EXIT_INTERRUPTED, EXIT_OK, EXIT_RUN};
use crate::{signals, FigArgs, ScenarioArgs};
use scenario::write::{write_run_dir, Staging, WriteOptions};
use scenario::{Comparison, Model, ModelRun, RunOptions, Scenario};
use std::path::{Path, PathBuf};

/// The scenario of `--scenario NAME` / `--config FILE.toml` (exactly one), with `--t-end`.
pub fn load_scenario(src: &ScenarioArgs, t_end: Option<f64>) -> CliResult<Scenario> {
    let mut sc = match (&src.scenario, &src.config) {
        (Some(n), None) => Scenario::builtin(n).map_err(|e| {
            CliError::usage(
                "--scenario",
                e.to_string().replace("field `scenario`: ", ""),
            )
        })?,
        (None, Some(p)) => Scenario::load(p)?,
        (Some(_), Some(_)) => {
            return Err(CliError::usage(
                "--scenario/--config",
                "give exactly one of --scenario NAME and --config FILE.toml, not both",
            ))
        }
        (None, None) => {
            return Err(CliError::usage(
                "--scenario/--config",
                "give one of --scenario NAME or --config FILE.toml",
            ))
        }
    };
    if let Some(t) = t_end {
        sc.set_t_end(t).map_err(|_| {
            CliError::usage(
                "--t-end",
                format!("horizon must be finite and > 0 s, got {t}"),
            )
        })?;
    }
    Ok(sc)
}

/// Write options of `--png`.
pub fn write_options(fig: &FigArgs) -> CliResult<WriteOptions> {
    scenario::figures::check_png(fig.png)?;
    Ok(WriteOptions {
        figures: true,
        png: fig.png,
    })
}

/// The exit code of a run that stopped this way.
pub fn exit_code(run: &ModelRun) -> i32 {
    match run.stop.id() {
        "completed" | "mass_matrix_singular" => EXIT_OK,
        "interrupted" => signals::interrupt_exit_code(),
        _ => EXIT_RUN,
    }
}

/// The worst exit code of several runs (interrupted over diverged over success).
pub fn combined_exit(runs: &[&ModelRun]) -> i32 {
    let codes: Vec<i32> = runs.iter().map(|r| exit_code(r)).collect();
    if let Some(&c) = codes
        .iter()
        .find(|&&c| c == EXIT_INTERRUPTED || c == crate::error::EXIT_TERMINATED)
    {
        c
    } else if codes.contains(&EXIT_RUN) {
        EXIT_RUN
    } else {
        EXIT_OK
    }
}

/// Prints a one-line report of a run on stderr.
pub fn report(run: &ModelRun, dir: &Path) {
    eprintln!(
        "bendprop: {} on {}: {} at t = {:.4} s ({} steps, {:.3} s integration{}) -> {}",
        run.model.id(),
        run.scenario,
        run.stop.id(),
        run.t_reached,
        run.stats.steps,
        run.stats.wall_seconds,
        if run.projection_seconds > 0.0 {
            format!(", {:.3} s projection", run.projection_seconds)
        } else {
            String::new()
        },
        dir.display()
    );
    if run.stop.id() != "completed" {
        eprintln!("bendprop: stop detail: {}", run.stop.detail());
    }
    let extra = |k: &str| run.extra.iter().find(|(n, _)| n == k).map(|(_, v)| v);
    if let Some(n) = extra("projection_failures").and_then(|v| v.as_u64()) {
        if n > 0 {
            let first = extra("projection_first_failure_t")
                .and_then(|v| v.as_f64())
                .map_or(String::from("?"), scenario::write::num);
            eprintln!(
                "bendprop: warning: the (mu, eps) projection failed at {n} of {} samples (first at t = {first} s); their mu, eps fields in states.csv are empty",
                run.samples.len()
            );
        }
    }
}

/// `bendprop simulate`.
pub fn simulate(
    model: Model,
    src: &ScenarioArgs,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    fig: &FigArgs,
) -> CliResult<i32> {
    let wo = write_options(fig)?;
    let sc = load_scenario(src, t_end)?;
    let dir = out.unwrap_or_else(|| default_out(model.id(), &sc.name));
    // Bad input is refused before the output folder is touched.
    match model {
        Model::Rom => sc.rom_config().map(|_| ())?,
        Model::Full => sc.full_config().map(|_| ())?,
    }
    let staging = Staging::begin(&dir)?;
    signals::install();
    let run = scenario::run(
        &sc,
        model,
        &RunOptions::with_cancel(signals::token().clone()),
    )?;
    write_run_dir(staging.path(), &sc, &run, wo)?;
    staging.commit()?;
    report(&run, &dir);
    Ok(late_interrupt(exit_code(&run)))
}

/// A signal that arrives after the computation (while the files are written) does not cut
/// the write short, since the folder must be complete; the exit code still says the run was
/// stopped (130 / 143), and a line says the output is complete.
pub fn late_interrupt(code: i32) -> i32 {
    if code == EXIT_OK && signals::token().is_cancelled() {
        eprintln!(
            "bendprop: interrupted while writing; the output folder is complete (the run itself had finished)"
        );
        signals::interrupt_exit_code()
    } else {
        code
    }
}

/// `out/<prefix>-<name>` with the scenario name made one safe path component (letters,
/// digits, `-`, `_`, `.`; anything else, and leading dots, become `_`), so that a name like
/// `../../x` cannot put the default folder outside `out/`.
pub fn default_out(prefix: &str, name: &str) -> PathBuf {
    let mut safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    while safe.starts_with('.') {
        safe.replace_range(0..1, "_");
    }
    if safe.is_empty() {
        safe.push_str("unnamed");
    }
    PathBuf::from("out").join(format!("{prefix}-{safe}"))
}

/// Runs both models and writes `DIR/rom/`, `DIR/full/`, `comparison.json` and the figures
/// (staged: the folder appears complete or not at all).
pub fn compare_into(sc: &Scenario, dir: &Path, wo: WriteOptions) -> CliResult<Comparison> {
    let staging = Staging::begin(dir)?;
    let c = compare_staged(sc, staging.path(), wo)?;
    staging.commit()?;
    for (run, sub) in [(&c.rom, "rom"), (&c.full, "full")] {
        report(run, &dir.join(sub));
    }
    Ok(c)
}

fn compare_staged(sc: &Scenario, dir: &Path, wo: WriteOptions) -> CliResult<Comparison> {
    signals::install();
    let c = scenario::compare(sc, &RunOptions::with_cancel(signals::token().clone()))?;
    c.write(dir, sc, wo)?;
    Ok(c)
}

/// `bendprop compare`.
pub fn compare(
    src: &ScenarioArgs,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    fig: &FigArgs,
) -> CliResult<i32> {
    let wo = write_options(fig)?;
    let sc = load_scenario(src, t_end)?;
    let dir = out.unwrap_or_else(|| default_out("compare", &sc.name));
    let c = compare_into(&sc, &dir, wo)?;
    let d = &c.diff;
    if d.enough() {
        eprintln!(
            "bendprop: ROM vs full over [0, {:.3}] s ({} samples): mu RMS {:.3} mm (max {:.3} mm), eps RMS {:.3} 1/m (max {:.3} 1/m)",
            d.t_common,
            d.n,
            1e3 * d.mu_rms,
            1e3 * d.mu_max,
            d.eps_rms,
            d.eps_max
        );
    } else {
        eprintln!(
            "bendprop: ROM vs full: no agreement claimed: only {} common samples over [0, {}] s (at least {} needed)",
            d.n,
            scenario::write::num(d.t_common),
            scenario::schema::limits::MIN_COMPARE_SAMPLES
        );
    }
    Ok(late_interrupt(combined_exit(&[&c.rom, &c.full])))
}
