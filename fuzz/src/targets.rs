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

/// `s` with every number replaced by `#`, at most 60 characters (a stop reason's values
/// would make every diverged run a new signature).
fn numbers_out(s: &str) -> String {
    let mut out = String::new();
    let mut in_num = false;
    for c in s.chars() {
        let num = c.is_ascii_digit() || (in_num && matches!(c, '.' | 'e' | '-' | '+'));
        if num {
            if !in_num {
                out.push('#');
            }
        } else {
            out.push(c);
        }
        in_num = num;
    }
    cut(&out, 60)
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
            // DeepLabCut columns are named `column N (LETTERS: part/coord)`: only `column`.
            let f = field
                .as_deref()
                .map(|f| {
                    if f.starts_with("column ") {
                        "column"
                    } else {
                        f
                    }
                })
                .filter(|f| *f == "column" || known_fields().contains(*f))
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
            "likelihood",
            "min_points",
            "fps",
            "scale",
            "calibrate",
            "individual",
            "bodyparts",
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

/// Limits of the `run` target: the horizon every scenario is cut to, and a work budget that
/// keeps one input well under a second (valid scenarios beyond it are skipped and counted: they
/// are valid, only too slow for a fuzzing loop), and the watchdog time after which a run is
/// cancelled.
#[derive(Debug, Clone, Copy)]
pub struct RunLimits {
    /// Horizon [s] (scenarios with a longer `t_end` are cut to it, or to their longest fixed
    /// step or output interval when that is longer: one step).
    pub t_end: f64,
    /// Largest number of fixed steps (t_end / dt) of either model.
    pub max_steps: f64,
    /// Largest output samples (t_end / output_interval).
    pub max_samples: f64,
    /// Largest element count of the full rod times its fixed steps.
    pub max_element_steps: f64,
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
            cancel_after: Duration::from_secs(5),
        }
    }
}

/// Scenario -> model construction and a tiny run of both models (`scenario::run`, as
/// `bendprop simulate`). The scenario is read and validated as in [`toml`]: the classes the
/// first fuzzing round had to skip (a fixed step beyond the horizon, which looped forever,
/// issue 13 item 1; a huge `theta0`, item 6; quadrature, step, sample and element counts
/// beyond memory and time, items 1 and 3) are now refused there with the field named, and
/// the target asserts that nothing of those classes gets past validation. `t_end` is then cut
/// to [`RunLimits::t_end`] (or to the longest fixed step or output interval, so that the cut
/// scenario stays valid; snapshot times beyond it dropped) and validated again
/// (`validate_full` before the full rod, as the CLI). Valid scenarios beyond the work budget
/// (steps, samples, element-steps) are skipped and counted. Oracle: a finished run has
/// samples in [0, t_end] in increasing order, `t_reached` in [0, t_end].
pub fn run(data: &[u8], lim: &RunLimits) -> Outcome {
    use scenario::schema::limits;
    let Some(text) = utf8(data) else {
        return Outcome::Skipped("not UTF-8");
    };
    let mut sc = match Scenario::from_toml(text) {
        Ok(sc) => sc,
        Err(e) => return err_sig("run", &e),
    };
    let n = &sc.numerics;
    let rom_fixed = matches!(n.rom_integrator, RomIntegrator::Rk4);
    let fixed_full = match n.dt_full {
        TimeStep::Value(dt) => Some(dt),
        TimeStep::Auto => None,
    };
    // What validation must have refused (the classes skipped before it did).
    assert!(
        sc.initial.theta0.abs() <= limits::MAX_THETA0,
        "theta0 = {} accepted",
        sc.initial.theta0
    );
    assert!(
        fixed_full.is_none_or(|dt| dt <= sc.t_end) && (!rom_fixed || n.dt_rom <= sc.t_end),
        "a fixed step beyond the horizon accepted"
    );
    assert!(
        n.rom_order <= limits::MAX_ROM_ORDER
            && n.rom_panels <= limits::MAX_ROM_PANELS
            && n.rom_order * n.rom_panels <= limits::MAX_ROM_NODES
            && n.n_elements <= limits::MAX_ELEMENTS,
        "ROM rule {} x {} or {} elements accepted",
        n.rom_order,
        n.rom_panels,
        n.n_elements
    );
    assert!(sc.t_end / sc.output_interval + 1.0 <= limits::MAX_SAMPLES * (1.0 + 1e-12));
    // The cut horizon: at least one fixed step and one output interval.
    let mut horizon = lim.t_end.max(sc.output_interval);
    if let Some(dt) = fixed_full {
        horizon = horizon.max(dt);
    }
    if rom_fixed {
        horizon = horizon.max(n.dt_rom);
    }
    if sc.t_end > horizon {
        sc.t_end = horizon;
        sc.snapshot_times.retain(|&t| t <= horizon);
    }
    if let Err(e) = sc.validate() {
        // Not expected (cutting keeps every check); a refusal is still a clean outcome.
        return err_sig("run:cut", &e);
    }
    let n = &sc.numerics;
    if sc.t_end / sc.output_interval > lim.max_samples {
        return Outcome::Skipped("over budget: output samples");
    }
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
    let full_refused = sc.validate_full().err();
    let run_full = match full_dt {
        Some(dt) => {
            let steps = (sc.t_end / dt).ceil();
            steps <= lim.max_steps && steps * n.n_elements as f64 <= lim.max_element_steps
        }
        None => false,
    };
    let mut sig = String::from("run:ok");
    for (model, go) in [(Model::Rom, true), (Model::Full, run_full)] {
        if model == Model::Full {
            if let Some(e) = &full_refused {
                sig.push_str(":full-refused:");
                sig.push_str(&cut(&shape_of(&e.to_string()), 40));
                continue;
            }
        }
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
                sig.push_str(&format!(":{}", numbers_out(&format!("{:?}", mr.stop))));
            }
            Err(e) => {
                sig.push(':');
                sig.push_str(&cut(&shape_of(&e.to_string()), 60));
            }
        }
    }
    Outcome::Seen(sig)
}

/// First line of a `dlc` input that sets the reader's options (the flags of
/// `fit points --format dlc`) instead of the defaults: `#dlc key=value key=value ...` with keys
/// `likelihood`, `min_points`, `fps`, `scale` (m/px), `calibrate` (`x1,y1,x2,y2,dist`),
/// `individual`, `bodyparts` (comma-separated) and `y_up` (`1` or `0`). The line is not part
/// of the file the reader sees. Without it: scale 1e-3 m/px and the reader's defaults.
pub const DLC_OPTIONS_MARK: &str = "#dlc ";

/// The options line of a `dlc` input (see [`DLC_OPTIONS_MARK`]), as the CLI's flags would
/// give them; `Err` for a value that does not parse (the CLI refuses it as a usage error).
fn dlc_options(line: Option<&str>) -> Result<scenario::dlc::DlcOptions, &'static str> {
    use scenario::dlc::{DlcOptions, PixelScale};
    let mut o = DlcOptions::new(PixelScale::MetresPerPixel(1e-3));
    let Some(line) = line else {
        return Ok(o);
    };
    let num = |v: &str| v.trim().parse::<f64>().map_err(|_| "not a number");
    for kv in line.split_whitespace() {
        let Some((k, v)) = kv.split_once('=') else {
            continue;
        };
        match k {
            "likelihood" => o.likelihood = num(v)?,
            "min_points" => o.min_points = v.parse().map_err(|_| "not a count")?,
            "fps" => o.fps = num(v)?,
            "scale" => o.scale = PixelScale::MetresPerPixel(num(v)?),
            "calibrate" => {
                let c: Vec<f64> = v.split(',').map(num).collect::<Result<_, _>>()?;
                let [x1, y1, x2, y2, d] = c[..] else {
                    return Err("calibrate needs five numbers");
                };
                o.scale = PixelScale::Calibration {
                    a: [x1, y1],
                    b: [x2, y2],
                    distance: d,
                };
            }
            "individual" => o.individual = Some(v.to_string()),
            "bodyparts" => o.bodyparts = Some(v.split(',').map(str::to_string).collect()),
            "y_up" => o.y_down = v != "1",
            _ => {}
        }
    }
    Ok(o)
}

/// `fit points --format dlc` input: the DeepLabCut reader `scenario::dlc::read_dlc` on the
/// bytes as a file (after an optional options line, [`DLC_OPTIONS_MARK`]), then, as the CLI
/// does, `fit::points::check_length` and (small inputs) `fit_io::fit_frames` on the kept
/// frames. Oracle: every data row is kept or skipped, once, in file order; a kept frame has
/// its base point, at least `min_points` finite points, body-part indices increasing, its
/// dropped count plus its points equal to the body parts, t = frame / fps; the dropped total
/// adds up; the account (`report`) is not empty; successful fits are finite.
// Exact float equality is intended: t is computed as frame / fps by the reader.
#[allow(clippy::float_cmp)]
pub fn dlc(data: &[u8], scratch: &Path) -> Outcome {
    // The options line is text; the file after it is passed on as bytes (non-UTF-8 files are
    // the reader's to refuse).
    let (opts_line, file) = match data.strip_prefix(DLC_OPTIONS_MARK.as_bytes()) {
        Some(rest) => {
            let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let Some(line) = utf8(&rest[..end]) else {
                return Outcome::Skipped("options line not UTF-8");
            };
            (Some(line), &rest[(end + 1).min(rest.len())..])
        }
        None => (None, data),
    };
    let opts = match dlc_options(opts_line) {
        Ok(o) => o,
        Err(why) => return Outcome::Seen(format!("dlc:badopt:{why}")),
    };
    let p = write_input(scratch, "dlc.csv", file);
    match scenario::dlc::read_dlc(&p, &opts) {
        Ok(d) => {
            assert!(!d.frames.is_empty(), "accepted without a frame");
            assert_eq!(
                d.frames.len() + d.skipped.len(),
                d.total_frames,
                "rows neither kept nor skipped"
            );
            assert!(d.bodyparts.len() >= opts.min_points);
            assert!(d.metres_per_pixel.is_finite() && d.metres_per_pixel > 0.0);
            // Kept and skipped frames together number 0..total_frames in order.
            let mut seen: Vec<(usize, usize)> =
                d.frames.iter().map(|f| (f.frame, f.line)).collect();
            seen.extend(d.skipped.iter().map(|f| (f.frame, f.line)));
            seen.sort_unstable();
            for (i, w) in seen.iter().enumerate() {
                assert_eq!(w.0, i, "frame numbers are not 0..{}", d.total_frames);
                if i > 0 {
                    assert!(w.1 > seen[i - 1].1, "frame lines not increasing");
                }
            }
            let mut dropped = 0;
            for f in &d.frames {
                let n = f.x.len();
                assert_eq!(n, f.y.len());
                assert_eq!(n, f.bodyparts.len());
                assert!(n >= opts.min_points, "a frame of {n} points kept");
                assert_eq!(f.bodyparts.first(), Some(&0), "a frame without its base");
                assert!(f.bodyparts.windows(2).all(|w| w[1] > w[0]));
                assert!(f.bodyparts.iter().all(|&k| k < d.bodyparts.len()));
                assert_eq!(f.dropped + n, d.bodyparts.len(), "dropped count");
                assert!(f.x.iter().chain(&f.y).all(|v| v.is_finite()), "{f:?}");
                assert_eq!(f.t, f.frame as f64 / opts.fps, "t is not frame / fps");
                dropped += f.dropped;
            }
            for s in &d.skipped {
                assert!(s.dropped <= d.bodyparts.len());
                dropped += s.dropped;
            }
            assert_eq!(dropped, d.dropped_points, "dropped total");
            assert!(!d.report().is_empty());
            let frames = d.to_fit_frames();
            assert_eq!(frames.len(), d.frames.len());
            let fit_opts = fit::PointsOptions::default();
            let total: usize = frames.iter().map(|f| f.x.len()).sum();
            let length_ok = frames.iter().all(|f| {
                let pts: Vec<(f64, f64)> = f.x.iter().copied().zip(f.y.iter().copied()).collect();
                fit::points::check_length(&pts, fit_opts.length).is_ok()
            });
            let mut kinds = std::collections::BTreeSet::new();
            if !length_ok {
                kinds.insert("length refused".to_string());
            } else if total <= 120 {
                let res = fit_io::fit_frames(&frames, &fit_opts);
                assert_eq!(res.len(), frames.len());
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
            Outcome::Seen(format!(
                "dlc:ok:{}:{}:{}:{}:{}",
                d.individual.is_some(),
                d.has_likelihood,
                d.frames.len().min(3),
                d.skipped.len().min(2),
                kinds.into_iter().collect::<Vec<_>>().join("|")
            ))
        }
        Err(e) => err_sig("dlc", &e),
    }
}
