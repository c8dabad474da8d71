//! The fuzz targets. Each takes raw bytes, drives one input path of bendprop exactly as the
//! CLI does, checks the invariants of what was accepted (a violation panics: a finding), and
//! returns the input's [`Outcome`] signature.

use crate::{shape_of, Outcome};
use rod_core::run::CancelToken;
use scenario::fit_io;
use scenario::schema::{RomIntegrator, TimeStep};
use scenario::{Model, RunOptions, Scenario};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn utf8(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// The first `n` characters of `s`.
fn cut(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

fn err_sig(prefix: &str, e: &scenario::ScenarioError) -> Outcome {
    let m = e.to_string();
    assert!(!m.trim().is_empty(), "{prefix}: an error without a message");
    let what = match e {
        // The field only when it is a plain key or column name (a key the mutator garbled
        // would make every input new), and the message's words.
        scenario::ScenarioError::Input { field, msg, .. } => {
            let f = field
                .as_deref()
                .filter(|f| known_fields().contains(*f))
                .unwrap_or("?");
            format!("input:{f}:{}", cut(&shape_of(msg), 40))
        }
        other => format!("other:{}", cut(&shape_of(&other.to_string()), 40)),
    };
    Outcome::Seen(format!("{prefix}:err:{what}"))
}

/// Field names an error may name: the keys of the built-in scenarios (`key` and
/// `table.key`), the CSV columns and the shard summary keys.
fn known_fields() -> &'static std::collections::HashSet<String> {
    static KNOWN: std::sync::OnceLock<std::collections::HashSet<String>> =
        std::sync::OnceLock::new();
    KNOWN.get_or_init(|| {
        let mut set: std::collections::HashSet<String> = [
            "t",
            "s",
            "kappa",
            "x",
            "y",
            "k",
            "kind",
            "scenario",
            "damping",
            "t_end",
            "v0_over_L0",
            "beta0",
            "min_eps",
            "t_reached",
            "stop_reason",
            "sweep-merge",
            "scenario_hash",
            "activation",
            "alpha",
            "beta",
            "steepness",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for name in scenario::BUILTIN_NAMES {
            let Ok(sc) = Scenario::builtin(name) else {
                continue;
            };
            let mut table = String::new();
            for line in sc.to_toml().lines() {
                let l = line.trim();
                if let Some(t) = l.strip_prefix('[') {
                    table = t.trim_matches(|c| c == '[' || c == ']').to_string();
                } else if let Some((k, _)) = l.split_once('=') {
                    let k = k.trim().to_string();
                    if !table.is_empty() {
                        set.insert(format!("{table}.{k}"));
                    }
                    set.insert(k);
                }
            }
        }
        set
    })
}

/// The scenario TOML reader and validation (`Scenario::from_toml`, which validates). Oracle:
/// an accepted scenario validates, and its `to_toml` form reads back to the same scenario.
pub fn toml(data: &[u8]) -> Outcome {
    let Some(text) = utf8(data) else {
        return Outcome::Skipped("not UTF-8");
    };
    match Scenario::from_toml(text) {
        Ok(sc) => {
            if let Err(e) = sc.validate() {
                panic!("from_toml accepted a scenario that does not validate: {e}");
            }
            let back = sc.to_toml();
            let sc2 = Scenario::from_toml(&back).unwrap_or_else(|e| {
                panic!("to_toml of an accepted scenario does not read back: {e}\n{back}")
            });
            assert_eq!(sc, sc2, "to_toml -> from_toml changed the scenario");
            Outcome::Seen(format!(
                "toml:ok:{:?}:{:?}:{:?}:{}:{}",
                sc.numerics.full_stepper,
                sc.numerics.rom_integrator,
                sc.damping.preset,
                sc.activation.is_some(),
                sc.snapshot_times.len().min(3)
            ))
        }
        Err(e) => err_sig("toml", &e),
    }
}

fn write_input(scratch: &Path, name: &str, data: &[u8]) -> PathBuf {
    std::fs::create_dir_all(scratch).expect("scratch folder");
    let p = scratch.join(name);
    std::fs::write(&p, data).expect("write scratch input");
    p
}

/// Largest input the fit targets also fit (reading is checked for every input).
const FIT_MAX_SAMPLES: usize = 400;

/// `fit curvature` input: `fit_io::read_profiles` on the bytes as a file, then (small inputs)
/// `fit_io::fit_profiles` with the gain fitted and fixed. Oracle: accepted profiles have at
/// least `MIN_POINTS` finite samples, `s` >= 0 and strictly increasing, times non-decreasing;
/// the fit returns one row per profile with finite numbers in its successful rows.
pub fn fit_curvature(data: &[u8], scratch: &Path) -> Outcome {
    let p = write_input(scratch, "curvature.csv", data);
    match fit_io::read_profiles(&p) {
        Ok(ps) => {
            assert!(!ps.is_empty());
            let mut total = 0;
            let mut last_t = f64::NEG_INFINITY;
            for pr in &ps {
                assert_eq!(pr.s.len(), pr.kappa.len());
                assert!(pr.s.len() >= fit_io::MIN_POINTS);
                assert!(pr.s.iter().chain(&pr.kappa).all(|v| v.is_finite()));
                assert!(pr.s[0] >= 0.0);
                assert!(pr.s.windows(2).all(|w| w[1] > w[0]), "s not increasing");
                if let Some(t) = pr.t {
                    assert!(t.is_finite() && t >= last_t, "times decrease");
                    last_t = t;
                }
                total += pr.s.len();
            }
            // The set (not the sequence) of per-profile outcomes: a sequence would make every
            // new profile count a new signature.
            let mut kinds = std::collections::BTreeSet::new();
            if total <= FIT_MAX_SAMPLES {
                for k in [None, Some(fit_io::DEFAULT_K)] {
                    match fit_io::fit_profiles(&ps, k) {
                        Ok(rows) => {
                            assert_eq!(rows.len(), ps.len());
                            for r in &rows {
                                match r {
                                    Ok((mu, eps, kk, rms)) => {
                                        assert!(
                                            [mu, eps, kk, rms].iter().all(|v| v.is_finite()),
                                            "non-finite fit row {r:?}"
                                        );
                                        assert!(*eps > 0.0 && *kk > 0.0 && *rms >= 0.0);
                                        kinds.insert(format!("{}fit", k.is_some()));
                                    }
                                    Err(m) => {
                                        kinds.insert(cut(&shape_of(m), 40));
                                    }
                                }
                            }
                        }
                        Err(e) => {
                            kinds.insert(cut(&shape_of(&e.to_string()), 40));
                        }
                    }
                }
            }
            let sig = format!(
                "curv:ok:{}:{}:{}",
                ps.len().min(3),
                ps[0].t.is_some(),
                kinds.into_iter().collect::<Vec<_>>().join("|")
            );
            Outcome::Seen(sig)
        }
        Err(e) => err_sig("curv", &e),
    }
}

/// `fit points` input: `fit_io::read_frames` on the bytes as a file, then (small inputs)
/// `fit_io::fit_frames` with the CLI's default options. Oracle: accepted frames have at least
/// `MIN_POINTS` finite points, no point repeating the previous one, non-decreasing times;
/// one result per frame, finite where successful.
pub fn fit_points(data: &[u8], scratch: &Path) -> Outcome {
    let p = write_input(scratch, "points.csv", data);
    match fit_io::read_frames(&p) {
        Ok(fs) => {
            assert!(!fs.is_empty());
            let mut total = 0;
            for w in fs.windows(2) {
                assert!(w[1].t >= w[0].t, "frame times decrease");
            }
            for f in &fs {
                assert_eq!(f.x.len(), f.y.len());
                assert!(f.x.len() >= fit_io::MIN_POINTS);
                assert!(f.x.iter().chain(&f.y).all(|v| v.is_finite()));
                for i in 1..f.x.len() {
                    assert!(
                        (f.x[i], f.y[i]) != (f.x[i - 1], f.y[i - 1]),
                        "a repeated point was accepted"
                    );
                }
                total += f.x.len();
            }
            let mut kinds = std::collections::BTreeSet::new();
            if total <= 120 {
                let res = fit_io::fit_frames(&fs, &fit::PointsOptions::default());
                assert_eq!(res.len(), fs.len());
                for r in &res {
                    match r {
                        Ok(pf) => {
                            assert!(pf.mu.is_finite() && pf.eps.is_finite(), "{pf:?}");
                            kinds.insert("fit".to_string());
                        }
                        Err(e) => {
                            kinds.insert(cut(&shape_of(&e.to_string()), 40));
                        }
                    }
                }
            }
            let sig = format!(
                "pts:ok:{}:{}",
                fs.len().min(3),
                kinds.into_iter().collect::<Vec<_>>().join("|")
            );
            Outcome::Seen(sig)
        }
        Err(e) => err_sig("pts", &e),
    }
}

/// Separator of the files of a shard input: a line `=== DIR/FILE` starts file FILE of shard
/// folder DIR (DIR one of `a`, `b`, `c`; FILE one of `summary.json`, `phase.csv`,
/// `scenario.toml`).
pub const SHARD_MARK: &str = "=== ";

const SHARD_DIRS: [&str; 3] = ["a", "b", "c"];
const SHARD_FILES: [&str; 3] = ["summary.json", "phase.csv", "scenario.toml"];

/// Splits a shard input into (dir, file, contents).
pub fn split_shards(text: &str) -> Vec<(usize, usize, String)> {
    let mut out: Vec<(usize, usize, String)> = Vec::new();
    for line in text.split_inclusive('\n') {
        if let Some(rest) = line.strip_prefix(SHARD_MARK) {
            let rest = rest.trim_end();
            if let Some((d, f)) = rest.split_once('/') {
                let di = SHARD_DIRS.iter().position(|&x| x == d);
                let fi = SHARD_FILES.iter().position(|&x| x == f);
                if let (Some(di), Some(fi)) = (di, fi) {
                    out.push((di, fi, String::new()));
                    continue;
                }
            }
        }
        if let Some(last) = out.last_mut() {
            last.2.push_str(line);
        }
    }
    out
}

/// `sweep-merge` input: up to three shard folders (summary.json, phase.csv and optionally
/// scenario.toml each, see [`SHARD_MARK`]) written to disk and merged with
/// `scenario::sweep::merge` (its shard reader `read_shard` included). Oracle: a merged map
/// has exactly one cell per grid point, in index order, on the grid.
// Exact float equality is intended: grid values are keys.
#[allow(clippy::float_cmp)]
pub fn shard(data: &[u8], scratch: &Path) -> Outcome {
    let Some(text) = utf8(data) else {
        return Outcome::Skipped("not UTF-8");
    };
    let files = split_shards(text);
    if files.is_empty() {
        return Outcome::Skipped("no shard file");
    }
    let root = scratch.join("shards");
    let _ = std::fs::remove_dir_all(&root);
    let mut dirs: Vec<PathBuf> = Vec::new();
    for (d, f, body) in &files {
        let dir = root.join(SHARD_DIRS[*d]);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        std::fs::write(dir.join(SHARD_FILES[*f]), body).expect("write scratch shard");
        if !dirs.contains(&dir) {
            dirs.push(dir);
        }
    }
    match scenario::sweep::merge(&dirs, 57.0) {
        Ok(m) => {
            let (v, b) = (m.v0.values(), m.beta0.values());
            assert_eq!(
                m.cells.len(),
                v.len() * b.len(),
                "merged map has missing cells"
            );
            for (i, c) in m.cells.iter().enumerate() {
                // Index order: v0 outer or inner, the cell must be on the grid.
                assert!(v.contains(&c.v0_over_l0), "cell {i} off the v0 grid");
                assert!(b.contains(&c.beta0), "cell {i} off the beta0 grid");
            }
            Outcome::Seen(format!("shard:ok:{}:{}", dirs.len(), m.scenario.is_some()))
        }
        Err(e) => err_sig("shard", &e),
    }
}

/// Limits of the `run` target: the horizon every scenario is cut to, a work budget that keeps
/// one input well under a second, and the watchdog time after which a run is cancelled.
#[derive(Debug, Clone, Copy)]
pub struct RunLimits {
    /// Horizon [s] (scenarios with a longer `t_end` are cut to it).
    pub t_end: f64,
    /// Largest number of fixed steps (t_end / dt) of either model.
    pub max_steps: f64,
    /// Largest output samples (t_end / output_interval).
    pub max_samples: f64,
    /// Largest element count of the full rod times its fixed steps.
    pub max_element_steps: f64,
    /// Largest quadrature order and panel count of the ROM (issue 13: 64 x 16 must be
    /// accepted; the fuzzer stays within it).
    pub max_rom_order: usize,
    /// See `max_rom_order`.
    pub max_rom_panels: usize,
    /// Largest |theta0| [rad] run: at theta0 = 1e9 the ROM's snapshot centreline
    /// (`Walker::refine`, sin and cos of 1e9 rad) takes 12 s and does not poll the
    /// cancellation token; theta0 has no range yet (open issue 13, items 2 and 6).
    pub max_theta0: f64,
    /// The run is cancelled after this wall time; the driver's watchdog reports a hang when
    /// it does not stop soon after.
    pub cancel_after: Duration,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            t_end: 2e-3,
            max_steps: 2e4,
            max_samples: 1e4,
            max_element_steps: 2e6,
            max_rom_order: 16,
            max_rom_panels: 64,
            max_theta0: 1e6,
            cancel_after: Duration::from_secs(5),
        }
    }
}

/// Scenario -> model construction and a tiny run of both models (`scenario::run`, as
/// `bendprop simulate`). The scenario is read as in [`toml`]; `t_end` is cut to
/// [`RunLimits::t_end`] (snapshot times beyond it dropped), and scenarios beyond the work
/// budget are skipped (counted; the open issue-13 limits on steps, samples, elements and
/// quadrature size are exactly such inputs), as are two open defects the fuzzer found again:
/// a fixed step longer than the horizon (`run_full` loops forever, issue 13 item 1) and a huge
/// `theta0` (see [`RunLimits::max_theta0`]). Oracle: a finished run has samples in
/// [0, t_end] in increasing order, `t_reached` in [0, t_end].
pub fn run(data: &[u8], lim: &RunLimits) -> Outcome {
    let Some(text) = utf8(data) else {
        return Outcome::Skipped("not UTF-8");
    };
    let mut sc = match Scenario::from_toml(text) {
        Ok(sc) => sc,
        Err(e) => return err_sig("run", &e),
    };
    if sc.t_end > lim.t_end {
        sc.t_end = lim.t_end;
        sc.snapshot_times.retain(|&t| t <= lim.t_end);
    }
    if sc.validate().is_err() {
        return Outcome::Skipped("invalid after cutting t_end");
    }
    let n = &sc.numerics;
    if sc.t_end / sc.output_interval > lim.max_samples {
        return Outcome::Skipped("over budget: output samples");
    }
    if sc.initial.theta0.abs() > lim.max_theta0 {
        return Outcome::Skipped("open issue 13 item 6: huge theta0");
    }
    if n.rom_order > lim.max_rom_order || n.rom_panels > lim.max_rom_panels {
        return Outcome::Skipped("over budget: ROM quadrature");
    }
    let rom_fixed = matches!(n.rom_integrator, RomIntegrator::Rk4);
    if rom_fixed && sc.t_end / n.dt_rom > lim.max_steps {
        return Outcome::Skipped("over budget: ROM steps");
    }
    let full_dt = match n.dt_full {
        TimeStep::Value(dt) => Some(dt),
        TimeStep::Auto => sc
            .full_config()
            .ok()
            .and_then(|c| scenario::run::resolve_auto_dt(&c).ok()),
    };
    if full_dt.is_some_and(|dt| dt > sc.t_end) || (rom_fixed && n.dt_rom > sc.t_end) {
        return Outcome::Skipped("open issue 13 item 1: fixed step beyond the horizon");
    }
    let run_full = match full_dt {
        Some(dt) => {
            let steps = sc.t_end / dt;
            steps <= lim.max_steps && steps * n.n_elements as f64 <= lim.max_element_steps
        }
        None => false,
    };
    let mut sig = String::from("run:ok");
    for (model, go) in [(Model::Rom, true), (Model::Full, run_full)] {
        if !go {
            sig.push_str(":skip");
            continue;
        }
        let cancel = CancelToken::new();
        let opts = RunOptions::with_cancel(cancel.clone());
        let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let watch = {
            let done = done.clone();
            let after = lim.cancel_after;
            std::thread::spawn(move || {
                let t0 = std::time::Instant::now();
                while !done.load(std::sync::atomic::Ordering::Relaxed) {
                    if t0.elapsed() > after {
                        cancel.cancel();
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
            })
        };
        let r = scenario::run(&sc, model, &opts);
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        let _ = watch.join();
        match r {
            Ok(mr) => {
                assert!(
                    mr.t_reached >= 0.0 && mr.t_reached <= sc.t_end * (1.0 + 1e-9),
                    "{model:?}: t_reached {} outside [0, {}]",
                    mr.t_reached,
                    sc.t_end
                );
                for w in mr.samples.windows(2) {
                    assert!(w[1].t > w[0].t, "{model:?}: sample times not increasing");
                }
                for s in &mr.samples {
                    assert!(
                        s.t >= 0.0 && s.t <= sc.t_end * (1.0 + 1e-9),
                        "{model:?}: sample at t = {} outside [0, {}]",
                        s.t,
                        sc.t_end
                    );
                }
                sig.push_str(&format!(":{:?}", mr.stop));
            }
            Err(e) => {
                sig.push(':');
                sig.push_str(&cut(&shape_of(&e.to_string()), 60));
            }
        }
    }
    Outcome::Seen(sig)
}
