//! `bendprop demo`: the paper's bend-propagation case with both models and embedded defaults.

use crate::compare::{combined_exit, compare_into};
use crate::error::CliResult;
use crate::figures;
use crate::run::RunResult;
use crate::scenario;
use std::path::Path;

fn at(run: &RunResult, t: f64) -> Option<(f64, f64, f64)> {
    let s = run
        .samples
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))?;
    if (s.t - t).abs() > 0.01 {
        return None;
    }
    Some((s.mu, s.eps, s.peak_kappa))
}

/// Largest peak curvature after `t_min` (the initial bend is sharper than what follows) and
/// its time.
fn max_peak(run: &RunResult, t_min: f64) -> (f64, f64) {
    run.samples
        .iter()
        .filter(|s| s.peak_kappa.is_finite() && s.t > t_min)
        .map(|s| (s.peak_kappa, s.t))
        .fold((f64::NAN, f64::NAN), |a, b| {
            if a.0.is_nan() || b.0 > a.0 {
                b
            } else {
                a
            }
        })
}

/// `bendprop demo [--out DIR]`.
pub fn run(out: &Path, png: bool) -> CliResult<i32> {
    figures::check_png(png)?;
    let sc = scenario::builtin("bend-propagation").expect("built-in scenario");
    let (rom, full, d) = compare_into(&sc, out, png)?;
    let runs = [("ROM", &rom), ("full (projected)", &full)];
    let table = std::cell::RefCell::new(String::new());
    let line = |l: String| {
        let mut t = table.borrow_mut();
        t.push_str(&l);
        t.push('\n');
    };
    line(format!("bendprop demo: {} ({})", sc.name, sc.description));
    line(format!("{:<36}{:>20}{:>20}", "", runs[0].0, runs[1].0));
    let row = |label: &str, f: &dyn Fn(&RunResult) -> String| {
        line(format!(
            "{label:<36}{:>20}{:>20}",
            f(runs[0].1),
            f(runs[1].1)
        ));
    };
    row("stop reason", &|r| r.stop.id().to_string());
    row("stop time [s]", &|r| format!("{:.4}", r.t_reached));
    row("max peak curvature, t > 0.1 s [1/m]", &|r| {
        format!("{:.2}", max_peak(r, 0.1).0)
    });
    row("  at t [s]", &|r| format!("{:.3}", max_peak(r, 0.1).1));
    for t in [0.25, 0.5, 0.75, 1.0] {
        row(&format!("mu({t}) [mm]"), &|r| {
            at(r, t).map_or("-".into(), |v| format!("{:.2}", 1e3 * v.0))
        });
        row(&format!("eps({t}) [1/m]"), &|r| {
            at(r, t).map_or("-".into(), |v| format!("{:.2}", v.1))
        });
        row(&format!("peak kappa({t}) [1/m]"), &|r| {
            at(r, t).map_or("-".into(), |v| format!("{:.2}", v.2))
        });
    }
    row("integration wall time [s]", &|r| {
        format!("{:.4}", r.wall_seconds)
    });
    row("projection wall time [s]", &|r| {
        format!("{:.4}", r.projection_seconds)
    });
    row("steps", &|r| r.steps.to_string());
    line(format!(
        "ROM vs full over [0, {:.3}] s ({} samples): mu RMS {:.2} mm, max {:.2} mm; eps RMS {:.2} 1/m, max {:.2} 1/m",
        d.t_common,
        d.n,
        1e3 * d.mu_rms,
        1e3 * d.mu_max,
        d.eps_rms,
        d.eps_max
    ));
    line(format!("outputs in {}", out.display()));
    crate::output::print_stdout(&table.borrow())?;
    Ok(combined_exit(&[&rom, &full]))
}
