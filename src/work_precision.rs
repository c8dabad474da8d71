//! `bendprop work-precision`: the integrator benchmark of a model (`scenario::work_precision`
//! builds and runs the suites; docs/benchmarks.md has the tables and the why).

use crate::error::{CliResult, EXIT_OK, EXIT_RUN};
use rod_core::integrate::work_precision::Suite;
use std::path::{Path, PathBuf};

fn print_table(suite: &Suite) {
    println!(
        "{:<16} {:>11} {:>11} {:>10} {:>9} {:>11}",
        "stepper", "setting", "error", "rhs_evals", "steps", "wall [s]"
    );
    for r in &suite.rows {
        println!(
            "{:<16} {:>11.3e} {:>11.3e} {:>10} {:>9} {:>11.3e}{}",
            r.stepper,
            r.setting,
            r.error,
            r.rhs_evals,
            r.steps,
            r.wall_seconds,
            r.failure
                .as_deref()
                .map(|f| format!("  FAILED: {f}"))
                .unwrap_or_default()
        );
    }
    let c = &suite.reference;
    println!(
        "reference: {} at {:e} vs {:e}: difference {:.3e}{}; smallest error {:.3e}; ratio {:.3e} \
         (must be <= {}): {}",
        c.stepper,
        c.fine_setting,
        c.finer_setting,
        c.fine_vs_finer,
        c.finer_vs_exact
            .map(|e| format!(", finer vs exact {e:.3e}"))
            .unwrap_or_default(),
        c.smallest_error,
        c.ratio,
        c.threshold,
        if c.passed { "passed" } else { "FAILED" }
    );
}

/// Runs the work-precision benchmark of `model` into `out` (default
/// `out/work-precision-<model>`): writes `work_precision.csv` and `work_precision.svg`, prints
/// the table and the reference check. Exit 0; a reference check that fails is reported and
/// gives exit 1 (the files are still written).
pub fn run(model: &str, out: Option<&Path>) -> CliResult<i32> {
    use scenario::work_precision::{full_damping_rates, suite, write_outputs};
    let dir = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("out/work-precision-{model}")));
    let staging = scenario::write::Staging::begin(&dir)?;
    let suite = suite(model)?;
    write_outputs(staging.path(), &suite, true)?;
    staging.commit()?;
    print_table(&suite);
    if model == "full" {
        let [tr, rot] = full_damping_rates()?;
        println!(
            "full rod: largest damping rates {tr:.3e} 1/s (translational), {rot:.3e} 1/s \
             (rotational): lambda dt >= 12 at every dt above"
        );
    }
    eprintln!(
        "bendprop: work-precision {model}: {} rows -> {}",
        suite.rows.len(),
        dir.display()
    );
    if suite.reference.passed {
        Ok(EXIT_OK)
    } else {
        eprintln!("bendprop: work-precision {model}: the reference is not converged enough");
        Ok(EXIT_RUN)
    }
}
