//! The ROM-vs-full comparison: both models on one scenario, and the differences of mu(t) and
//! eps(t) between the ROM and the projected full rod (the paper's Fig. compare-states).

use crate::error::Result;
use crate::run::{run_full, run_rom, ModelRun, RunOptions, Sample};
use crate::schema::Scenario;

/// Differences of mu(t), eps(t) between the ROM and the projected full model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diff {
    /// End of the common time range [s].
    pub t_common: f64,
    /// Samples compared (ROM samples in the common range where both values are finite).
    pub n: usize,
    /// RMS of mu_rom - mu_full [m] (NaN when nothing was compared).
    pub mu_rms: f64,
    /// max |mu_rom - mu_full| [m].
    pub mu_max: f64,
    /// RMS of eps_rom - eps_full [1/m].
    pub eps_rms: f64,
    /// max |eps_rom - eps_full| [1/m].
    pub eps_max: f64,
}

/// Both runs of a scenario and their differences.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The ROM run.
    pub rom: ModelRun,
    /// The full-rod run (projected).
    pub full: ModelRun,
    /// ROM minus projected full rod.
    pub diff: Diff,
}

/// Linear interpolation of (mu, eps) of `s` at time t (s sorted by t).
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

impl Diff {
    /// True when the comparison rests on at least [`crate::schema::limits::MIN_COMPARE_SAMPLES`]
    /// (10) common samples: only then are its RMS and max stated as an agreement (the CLI
    /// says "no agreement claimed" otherwise, and comparison.json has `"agreement": false`).
    pub fn enough(&self) -> bool {
        self.n >= crate::schema::limits::MIN_COMPARE_SAMPLES
    }
}

/// Differences over the common time range, at the ROM's sample times (the full model
/// interpolated linearly between its samples); non-finite values are skipped.
pub fn diff(rom: &ModelRun, full: &ModelRun) -> Diff {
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
    let some = |v: f64| if n > 0 { v } else { f64::NAN };
    Diff {
        t_common,
        n,
        mu_rms: some((smu / nn).sqrt()),
        mu_max: some(mmu),
        eps_rms: some((seps / nn).sqrt()),
        eps_max: some(meps),
    }
}

/// Runs both models on `sc` (ROM first) and compares them.
///
/// ```no_run
/// let sc = scenario::Scenario::builtin("unfolding").unwrap();
/// let c = scenario::compare(&sc, &scenario::RunOptions::default()).unwrap();
/// println!("mu RMS {} m over {} samples", c.diff.mu_rms, c.diff.n);
/// ```
pub fn compare(sc: &Scenario, opts: &RunOptions) -> Result<Comparison> {
    // Both configurations first: bad input is refused before either model runs.
    sc.rom_config()?;
    sc.full_config()?;
    let rom = run_rom(sc, opts)?;
    let full = run_full(sc, opts)?;
    let diff = diff(&rom, &full);
    Ok(Comparison { rom, full, diff })
}
