//! The ROM-vs-full comparison: both models on one scenario, and the differences of mu(t) and
//! eps(t) between the ROM and the projected full rod (the paper's Fig. compare-states).

use crate::error::Result;
use crate::run::{run_full, run_rom, ModelRun, RunOptions, Sample};
use crate::schema::Scenario;
use crate::write::{json_bytes, write_atomic, write_run_dir, WriteOptions};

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

impl Comparison {
    /// The `comparison.json` of interface.md: the common range, the samples compared and the
    /// minimum for a claim of agreement, the RMS and largest differences of mu [m] and eps
    /// [1/m], and each model's stop reason, reach and wall time.
    pub fn summary_json(&self, sc: &Scenario) -> serde_json::Value {
        use crate::write::json_num;
        let d = &self.diff;
        let stop = |r: &ModelRun| {
            serde_json::json!({"stop_reason": r.stop.id(), "t_reached": json_num(r.t_reached),
                "wall_seconds": json_num(r.stats.wall_seconds)})
        };
        let mut full = stop(&self.full);
        full["projection_seconds"] = json_num(self.full.projection_seconds);
        serde_json::json!({
            "scenario": sc.name,
            "t_common_end": json_num(d.t_common),
            "samples_compared": d.n,
            "samples_minimum": crate::schema::limits::MIN_COMPARE_SAMPLES,
            "agreement": d.enough(),
            "mu_rms": json_num(d.mu_rms),
            "mu_max_abs": json_num(d.mu_max),
            "eps_rms": json_num(d.eps_rms),
            "eps_max_abs": json_num(d.eps_max),
            "units": {"mu": "m", "eps": "1/m"},
            "rom": stop(&self.rom),
            "full": full,
        })
    }

    /// Writes the comparison folder of interface.md into `dir`: `rom/` and `full/` (run
    /// folders), the comparison figures when `opts.figures`, and `comparison.json` last. Not
    /// staged: wrap it in [`crate::write::Staging`] for a folder that appears complete or not
    /// at all.
    pub fn write(&self, dir: &std::path::Path, sc: &Scenario, opts: WriteOptions) -> Result<()> {
        for (run, sub) in [(&self.rom, "rom"), (&self.full, "full")] {
            write_run_dir(&dir.join(sub), sc, run, opts)?;
        }
        if opts.figures {
            write_figures(dir, sc, self, opts.png)?;
        }
        write_atomic(
            &dir.join("comparison.json"),
            &json_bytes(&self.summary_json(sc)),
        )
    }
}

#[cfg(feature = "figures")]
fn write_figures(dir: &std::path::Path, sc: &Scenario, c: &Comparison, png: bool) -> Result<()> {
    crate::figures::write_compare_figures(dir, sc, c, png)
}

#[cfg(not(feature = "figures"))]
fn write_figures(
    _dir: &std::path::Path,
    _sc: &Scenario,
    _c: &Comparison,
    _png: bool,
) -> Result<()> {
    Err(crate::error::ScenarioError::Failed(
        "figures need the `figures` feature of the scenario crate".into(),
    ))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `Comparison::write` lays out the comparison folder: both run folders with their
    /// summaries, and `comparison.json` equal to `summary_json` (the numbers of `diff`).
    #[test]
    fn write_lays_out_the_comparison_folder() {
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        sc.set_t_end(0.02).unwrap();
        let c = compare(&sc, &RunOptions::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("bendprop-compare-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let opts = WriteOptions {
            figures: false,
            ..WriteOptions::default()
        };
        c.write(&dir, &sc, opts).unwrap();
        for sub in ["rom", "full"] {
            assert!(dir.join(sub).join("summary.json").is_file(), "{sub}");
        }
        let text = std::fs::read_to_string(dir.join("comparison.json")).unwrap();
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(j, c.summary_json(&sc));
        assert_eq!(j["samples_compared"].as_u64(), Some(c.diff.n as u64));
        assert_eq!(j["mu_rms"].as_f64(), Some(c.diff.mu_rms));
        assert_eq!(j["agreement"].as_bool(), Some(c.diff.enough()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
