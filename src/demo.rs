//! `bendprop demo`: the paper's bend-propagation case with both models and embedded defaults.

use crate::error::CliResult;
use crate::simulate::{combined_exit, compare_into, write_options};
use crate::FigArgs;
use scenario::{ModelRun, Scenario};
use std::fmt::Write as _;
use std::path::Path;

fn at(run: &ModelRun, t: f64) -> Option<(f64, f64, f64)> {
    let s = run.sample_near(t)?;
    ((s.t - t).abs() <= 0.01).then_some((s.mu, s.eps, s.peak_kappa))
}

/// Largest peak curvature after `t_min` (the initial bend is sharper than what follows) and
/// its time.
fn max_peak(run: &ModelRun, t_min: f64) -> (f64, f64) {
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
pub fn run(out: &Path, fig: &FigArgs) -> CliResult<i32> {
    let wo = write_options(fig)?;
    let sc = Scenario::builtin("bend-propagation")?;
    let c = compare_into(&sc, out, wo)?;
    // The arm moving, both models overlaid (DIR/arm.gif, as `animate DIR/rom DIR/full` writes).
    let gif = out.join("arm.gif");
    let frames = crate::animate::animate_into(
        &[out.join("rom"), out.join("full")],
        &gif,
        scenario::animate::DEFAULT_FPS,
        false,
    )?;
    let runs = [("ROM", &c.rom), ("full (projected)", &c.full)];
    let mut t = String::new();
    let _ = writeln!(t, "bendprop demo: {} ({})", sc.name, sc.description);
    let _ = writeln!(t, "{:<36}{:>20}{:>20}", "", runs[0].0, runs[1].0);
    let mut row = |label: &str, f: &dyn Fn(&ModelRun) -> String| {
        let _ = writeln!(t, "{label:<36}{:>20}{:>20}", f(runs[0].1), f(runs[1].1));
    };
    row("stop reason", &|r| r.stop.id().to_string());
    row("stop time [s]", &|r| format!("{:.4}", r.t_reached));
    row("max peak curvature, t > 0.1 s [1/m]", &|r| {
        format!("{:.2}", max_peak(r, 0.1).0)
    });
    row("  at t [s]", &|r| format!("{:.3}", max_peak(r, 0.1).1));
    for tt in [0.25, 0.5, 0.75, 1.0] {
        row(&format!("mu({tt}) [mm]"), &|r| {
            at(r, tt).map_or("-".into(), |v| format!("{:.2}", 1e3 * v.0))
        });
        row(&format!("eps({tt}) [1/m]"), &|r| {
            at(r, tt).map_or("-".into(), |v| format!("{:.2}", v.1))
        });
        row(&format!("peak kappa({tt}) [1/m]"), &|r| {
            at(r, tt).map_or("-".into(), |v| format!("{:.2}", v.2))
        });
    }
    row("integration wall time [s]", &|r| {
        format!("{:.4}", r.stats.wall_seconds)
    });
    row("projection wall time [s]", &|r| {
        format!("{:.4}", r.projection_seconds)
    });
    row("steps", &|r| r.stats.steps.to_string());
    let d = &c.diff;
    let _ = writeln!(
        t,
        "ROM vs full over [0, {:.3}] s ({} samples): mu RMS {:.2} mm, max {:.2} mm; eps RMS {:.2} 1/m, max {:.2} 1/m",
        d.t_common, d.n, 1e3 * d.mu_rms, 1e3 * d.mu_max, d.eps_rms, d.eps_max
    );
    let _ = writeln!(t, "animation: {} ({frames} frames)", gif.display());
    let _ = writeln!(t, "outputs in {}", out.display());
    crate::print_stdout(&t)?;
    Ok(combined_exit(&[&c.rom, &c.full]))
}
