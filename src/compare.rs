//! `bendprop compare`: both models on one scenario, full/ + rom/ + comparison.json + figure
//! (the paper's Fig. compare-states).

use crate::error::CliResult;
use crate::figures::{self, StatesFig};
use crate::models::{self, Model};
use crate::output::{json_bytes, json_num, write_atomic};
use crate::run::{install_interrupt_handler, RunResult, Sample, Stop};
use crate::scenario::Scenario;
use crate::simulate::{alpha_series, load_scenario, report, write_run};
use crate::ScenarioArgs;
use std::path::{Path, PathBuf};

/// Differences of mu(t), eps(t) between the ROM and the projected full model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diff {
    /// End of the common time range [s].
    pub t_common: f64,
    /// Samples compared.
    pub n: usize,
    /// RMS of mu_rom - mu_full [m].
    pub mu_rms: f64,
    /// max |mu_rom - mu_full| [m].
    pub mu_max: f64,
    /// RMS of eps_rom - eps_full [1/m].
    pub eps_rms: f64,
    /// max |eps_rom - eps_full| [1/m].
    pub eps_max: f64,
}

/// Linear interpolation of (t, mu, eps) of `s` at time t (s sorted by t, t within range).
fn interp(s: &[Sample], t: f64) -> (f64, f64) {
    let i = s.partition_point(|x| x.t < t);
    if i == 0 {
        return (s[0].mu, s[0].eps);
    }
    if i >= s.len() {
        let l = &s[s.len() - 1];
        return (l.mu, l.eps);
    }
    let (a, b) = (&s[i - 1], &s[i]);
    let w = if b.t > a.t {
        (t - a.t) / (b.t - a.t)
    } else {
        0.0
    };
    (a.mu + w * (b.mu - a.mu), a.eps + w * (b.eps - a.eps))
}

/// Differences over the common time range, at the ROM's sample times (the full model
/// interpolated linearly between its samples); non-finite projections are skipped.
pub fn diff(rom: &RunResult, full: &RunResult) -> Diff {
    let t_common = rom
        .samples
        .last()
        .map(|s| s.t)
        .unwrap_or(0.0)
        .min(full.samples.last().map(|s| s.t).unwrap_or(0.0));
    let (mut n, mut smu, mut seps, mut mmu, mut meps) = (0usize, 0.0, 0.0, 0.0f64, 0.0f64);
    if !full.samples.is_empty() {
        for s in rom.samples.iter().filter(|s| s.t <= t_common) {
            let (mu, eps) = interp(&full.samples, s.t);
            let (dm, de) = (s.mu - mu, s.eps - eps);
            if !(dm.is_finite() && de.is_finite()) {
                continue;
            }
            n += 1;
            smu += dm * dm;
            seps += de * de;
            mmu = mmu.max(dm.abs());
            meps = meps.max(de.abs());
        }
    }
    let nn = n.max(1) as f64;
    Diff {
        t_common,
        n,
        mu_rms: if n > 0 { (smu / nn).sqrt() } else { f64::NAN },
        mu_max: if n > 0 { mmu } else { f64::NAN },
        eps_rms: if n > 0 { (seps / nn).sqrt() } else { f64::NAN },
        eps_max: if n > 0 { meps } else { f64::NAN },
    }
}

/// Worst exit code of several runs.
pub fn combined_exit(runs: &[&RunResult]) -> i32 {
    runs.iter()
        .map(|r| r.stop)
        .max_by_key(|s| s.rank())
        .unwrap_or(Stop::Completed)
        .exit_code()
}

/// Runs both models and writes everything into `dir`; returns (rom, full, diff).
pub fn compare_into(
    sc: &Scenario,
    dir: &Path,
    png: bool,
) -> CliResult<(RunResult, RunResult, Diff)> {
    install_interrupt_handler();
    let rom = models::run(Model::Rom, sc)?;
    write_run(&dir.join("rom"), sc, &rom, png)?;
    report(&rom, &dir.join("rom"));
    let full = models::run(Model::Full, sc)?;
    write_run(&dir.join("full"), sc, &full, png)?;
    report(&full, &dir.join("full"));
    let d = diff(&rom, &full);
    let j = serde_json::json!({
        "scenario": sc.name,
        "t_common_end": json_num(d.t_common),
        "samples_compared": d.n,
        "mu_rms": json_num(d.mu_rms),
        "mu_max_abs": json_num(d.mu_max),
        "eps_rms": json_num(d.eps_rms),
        "eps_max_abs": json_num(d.eps_max),
        "units": {"mu": "m", "eps": "1/m"},
        "rom": {"stop_reason": rom.stop.id(), "t_reached": json_num(rom.t_reached),
                "wall_seconds": json_num(rom.wall_seconds)},
        "full": {"stop_reason": full.stop.id(), "t_reached": json_num(full.t_reached),
                 "wall_seconds": json_num(full.wall_seconds),
                 "projection_seconds": json_num(full.projection_seconds)},
    });
    let fig = StatesFig {
        title: format!(
            "{}: ROM vs full model (projected); RMS diff mu {:.2} mm, eps {:.2} 1/m",
            sc.name,
            1e3 * d.mu_rms,
            d.eps_rms
        ),
        runs: vec![
            (
                "full model (projected)".into(),
                figures::FULL_COLOR,
                false,
                full.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
            ),
            (
                "ROM".into(),
                figures::ROM_COLOR,
                true,
                rom.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
            ),
        ],
        alpha: alpha_series(sc, &rom),
    };
    figures::write_figure(&dir.join("compare_states.svg"), &fig, png)?;
    let n = rom.snapshots.len().min(full.snapshots.len());
    let step = n.div_ceil(6).max(1);
    let snaps = (0..n)
        .filter(|i| i % step == 0 || i + 1 == n)
        .map(|i| (full.snapshots[i].t, &full.snapshots[i], &rom.snapshots[i]))
        .collect();
    let fig = figures::CompareSnapsFig {
        title: format!("{}: full model (solid) vs ROM (dashed)", sc.name),
        snaps,
    };
    figures::write_figure(&dir.join("compare_shapes.svg"), &fig, png)?;
    write_atomic(&dir.join("comparison.json"), &json_bytes(&j))?;
    Ok((rom, full, d))
}

/// `bendprop compare`.
pub fn run(
    src: &ScenarioArgs,
    t_end: Option<f64>,
    out: Option<PathBuf>,
    png: bool,
) -> CliResult<i32> {
    figures::check_png(png)?;
    let sc = load_scenario(src, t_end)?;
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("out/compare-{}", sc.name)));
    let (rom, full, d) = compare_into(&sc, &dir, png)?;
    eprintln!(
        "bendprop: ROM vs full over [0, {:.3}] s: mu RMS {:.3} mm (max {:.3} mm), eps RMS {:.3} 1/m (max {:.3} 1/m)",
        d.t_common,
        1e3 * d.mu_rms,
        1e3 * d.mu_max,
        d.eps_rms,
        d.eps_max
    );
    Ok(combined_exit(&[&rom, &full]))
}
