//! The ROM's control-parameter map of a scenario (paper Fig. control-param), its files and the
//! merge of shard folders.
//!
//! The per-cell computation is `bend_rom::sweep`; this module adds the scenario (the base
//! configuration of every cell), the `A:B:N` grids, `phase.csv`, `summary.json`, the heat-map
//! figure and the shard merge with its checks.

use crate::csv::Table;
use crate::error::{Result, ScenarioError};
use crate::schema::Scenario;
use crate::write::{json_bytes, json_num, num, write_atomic, PHASE_HEADER};
use rod_core::run::CancelToken;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

/// A grid `A:B:N`: N values from A to B inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// First value.
    pub a: f64,
    /// Last value.
    pub b: f64,
    /// Number of values (>= 1).
    pub n: usize,
}

impl Grid {
    /// The values a + (b - a) i / (n - 1), the last one exactly b.
    pub fn values(&self) -> Vec<f64> {
        bend_rom::sweep::linspace(self.a, self.b, self.n).unwrap_or_else(|_| vec![self.a])
    }

    /// `A:B:N` text (shortest round-trip floats).
    pub fn text(&self) -> String {
        format!("{}:{}:{}", num(self.a), num(self.b), self.n)
    }

    /// The JSON form written in summary.json: `{"a": A, "b": B, "n": N}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({"a": json_num(self.a), "b": json_num(self.b), "n": self.n})
    }

    /// Reads the JSON form back (None if malformed).
    pub fn from_json(v: &serde_json::Value) -> Option<Grid> {
        let g = Grid {
            a: v.get("a")?.as_f64()?,
            b: v.get("b")?.as_f64()?,
            n: usize::try_from(v.get("n")?.as_u64()?).ok()?,
        };
        (g.a.is_finite() && g.b.is_finite() && g.n > 0 && (g.n == 1 || g.b >= g.a)).then_some(g)
    }
}

impl FromStr for Grid {
    type Err = String;

    /// Parses `A:B:N` (finite A <= B, N >= 1).
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        let parts: Vec<&str> = s.split(':').collect();
        let bad = |why: String| format!("`{s}`: {why} (expected A:B:N, e.g. 0.1:2.0:20)");
        if parts.len() != 3 {
            return Err(bad("need three fields".into()));
        }
        let a: f64 = parts[0]
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{}` is not a number", parts[0])))?;
        let b: f64 = parts[1]
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{}` is not a number", parts[1])))?;
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{}` is not a positive count", parts[2])))?;
        if !(a.is_finite() && b.is_finite()) {
            return Err(bad("bounds must be finite".into()));
        }
        if n == 0 {
            return Err(bad("N must be at least 1".into()));
        }
        if n > 1 && b < a {
            return Err(bad("B must be >= A".into()));
        }
        Ok(Grid { a, b, n })
    }
}

/// One cell's outcome (one row of phase.csv).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// v0/L0 [1/s].
    pub v0_over_l0: f64,
    /// beta0 [-].
    pub beta0: f64,
    /// min eps over the horizon [1/m] (NaN if no sample).
    pub min_eps: f64,
    /// Time reached [s].
    pub t_reached: f64,
    /// Stop reason id.
    pub stop_reason: String,
    /// Stop detail (not written to phase.csv).
    pub stop_detail: String,
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// v0/L0 grid [1/s].
    pub v0: Grid,
    /// beta0 grid [-].
    pub beta0: Grid,
    /// Fixed horizon [s] instead of L0/v0 (front at the tip).
    pub t_end: Option<f64>,
    /// Shard (K, N): only the cells with index % N == K.
    pub shard: (usize, usize),
    /// Threads (None: all cores).
    pub jobs: Option<usize>,
}

impl SweepSpec {
    /// Refuses grids of more than [`crate::schema::limits::MAX_SWEEP_CELLS`] points per axis
    /// or cells in all, and beta0 values outside [0, 1], before anything is allocated; errors
    /// name the flag (`--v0`, `--beta0`, `--v0/--beta0`). [`sweep`] calls it first.
    pub fn check_grids(&self) -> Result<()> {
        use crate::schema::limits::MAX_SWEEP_CELLS;
        for (flag, g) in [("--v0", &self.v0), ("--beta0", &self.beta0)] {
            if g.n > MAX_SWEEP_CELLS {
                return Err(ScenarioError::field(
                    flag,
                    format!(
                        "N = {} is outside the valid range [1, {MAX_SWEEP_CELLS}] (a cell is one ROM run)",
                        g.n
                    ),
                ));
            }
        }
        let cells = self.v0.n.saturating_mul(self.beta0.n);
        if cells > MAX_SWEEP_CELLS {
            return Err(ScenarioError::field(
                "--v0/--beta0",
                format!(
                    "{} x {} = {cells} cells, more than {MAX_SWEEP_CELLS} (a cell is one ROM run of \
                     10 ms to 1 s: split the map into several sweeps)",
                    self.v0.n, self.beta0.n
                ),
            ));
        }
        let g = &self.beta0;
        if !(g.a >= 0.0 && g.b <= 1.0 && g.a <= 1.0 && g.b >= 0.0) {
            return Err(ScenarioError::field(
                "--beta0",
                format!(
                    "`{}`: beta0 must lie within [0, 1] (the activation magnitude; nothing is clamped)",
                    g.text()
                ),
            ));
        }
        Ok(())
    }
}

/// A computed map (or shard of one).
#[derive(Debug, Clone)]
pub struct SweepMap {
    /// The scenario every cell is based on.
    pub scenario: Scenario,
    /// What was swept.
    pub spec: SweepSpec,
    /// The cells of this shard, in index order.
    pub cells: Vec<Cell>,
    /// Wall time [s].
    pub wall_seconds: f64,
    /// Whether the cancellation token stopped the sweep early.
    pub interrupted: bool,
}

/// Runs the map of `sc` (its activation replaced by alpha = v0 t, beta = beta0 in every cell);
/// `progress(done, total)` is called as cells finish.
pub fn sweep(
    sc: &Scenario,
    spec: &SweepSpec,
    cancel: &CancelToken,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepMap> {
    spec.check_grids()?;
    let base = sc.rom_config()?;
    let v0 = spec.v0.values();
    let beta0 = spec.beta0.values();
    if let Some(t) = spec.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(ScenarioError::field(
                "--t-end",
                format!("horizon must be finite and > 0 s, got {t}"),
            ));
        }
    }
    if v0.iter().any(|&v| v <= 0.0) && spec.t_end.is_none() {
        return Err(ScenarioError::field(
            "--v0",
            "v0/L0 <= 0 has no front-at-tip horizon; give positive values or --t-end",
        ));
    }
    if spec.jobs == Some(0) {
        return Err(ScenarioError::field("--jobs", "need at least 1 thread"));
    }
    let (k, n) = spec.shard;
    if n == 0 || k >= n {
        return Err(ScenarioError::field(
            "--shard",
            format!("need 0 <= K < N, got {k}/{n}"),
        ));
    }
    let grid = bend_rom::sweep::SweepGrid::new(v0, beta0)
        .map_err(|e| ScenarioError::field("--v0/--beta0", e.to_string()))?;
    let opts = bend_rom::sweep::SweepOptions {
        t_end: spec.t_end,
        threads: spec.jobs,
        shard: Some((k, n)),
    };
    let t0 = Instant::now();
    let rows = bend_rom::sweep::run_sweep(&sc.ansatz()?, &base, &grid, &opts, cancel, progress)
        .map_err(|e| ScenarioError::run("sweep", e))?;
    let cells = rows
        .into_iter()
        .map(|r| Cell {
            v0_over_l0: r.v0_over_l0,
            beta0: r.beta0,
            min_eps: r.min_eps,
            t_reached: r.t_reached,
            stop_reason: r.stop_reason,
            stop_detail: r.stop_detail,
        })
        .collect();
    Ok(SweepMap {
        scenario: sc.clone(),
        spec: spec.clone(),
        cells,
        wall_seconds: t0.elapsed().as_secs_f64(),
        interrupted: cancel.is_cancelled(),
    })
}

/// FNV-1a (64 bit) of the scenario's TOML form, as 16 hex digits: equal for equal
/// scenarios (the form is exact), recorded in every shard's summary.json.
pub fn scenario_hash(sc: &Scenario) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in sc.to_toml().bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Stop reasons a phase.csv row may carry: the run vocabulary's ids and `error` (a cell whose
/// configuration could not be set up).
pub const CELL_STOP_REASONS: [&str; 5] = [
    "completed",
    "mass_matrix_singular",
    "diverged",
    "interrupted",
    "error",
];

/// The dotted keys whose values differ between two scenarios, with both values
/// (`numerics.rtol: 1e-8 vs 1e-6`).
pub fn scenario_differences(a: &Scenario, b: &Scenario) -> Vec<String> {
    fn flat(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flat(&key, x, out);
                }
            }
            other => out.push((prefix.to_string(), crate::toml_io::fmt_value(other))),
        }
    }
    let (mut fa, mut fb) = (Vec::new(), Vec::new());
    if let (Ok(va), Ok(vb)) = (toml::Value::try_from(a), toml::Value::try_from(b)) {
        flat("", &va, &mut fa);
        flat("", &vb, &mut fb);
    }
    let mut keys: Vec<&String> = fa.iter().chain(&fb).map(|(k, _)| k).collect();
    keys.sort();
    keys.dedup();
    let get = |f: &[(String, String)], k: &str| {
        f.iter()
            .find(|(x, _)| x == k)
            .map_or("(absent)".to_string(), |(_, v)| v.clone())
    };
    keys.into_iter()
        .filter_map(|k| {
            let (x, y) = (get(&fa, k), get(&fb, k));
            (x != y).then(|| format!("{k}: {x} vs {y}"))
        })
        .collect()
}

/// phase.csv text of `cells`.
pub fn phase_csv(cells: &[Cell]) -> String {
    let mut o = String::from(PHASE_HEADER);
    o.push('\n');
    for c in cells {
        o.push_str(&format!(
            "{},{},{},{},{}\n",
            num(c.v0_over_l0),
            num(c.beta0),
            num(c.min_eps),
            num(c.t_reached),
            c.stop_reason
        ));
    }
    o
}

/// Counts of stop reasons.
fn stop_counts(cells: &[Cell]) -> serde_json::Value {
    let mut counts = serde_json::Map::new();
    for c in cells {
        let e = counts
            .entry(c.stop_reason.clone())
            .or_insert(serde_json::Value::from(0u64));
        *e = serde_json::Value::from(e.as_u64().unwrap_or(0) + 1);
    }
    serde_json::Value::Object(counts)
}

impl SweepMap {
    /// The summary.json of the map.
    pub fn summary(&self, eps_bend: f64) -> serde_json::Value {
        let (k, n) = self.spec.shard;
        let total = self.spec.v0.n * self.spec.beta0.n;
        serde_json::json!({
            "kind": "sweep",
            "scenario": self.scenario.name,
            "scenario_hash": scenario_hash(&self.scenario),
            "damping": self.scenario.damping.preset.id(),
            "v0_over_L0": self.spec.v0.to_json(),
            "beta0": self.spec.beta0.to_json(),
            "t_end": self.spec.t_end.map(json_num).unwrap_or(serde_json::Value::Null),
            "horizon": if self.spec.t_end.is_some() { "fixed t_end" } else { "L0/v0 (front at the tip) or ROM stop" },
            "shard": {"k": k, "n": n},
            "cells": self.cells.len(),
            "cells_total": total,
            "eps_bend": json_num(eps_bend),
            "stop_reasons": stop_counts(&self.cells),
            "interrupted": self.interrupted,
            "wall_seconds": json_num(self.wall_seconds),
            "cells_per_second": json_num(self.cells.len() as f64 / self.wall_seconds.max(1e-12)),
            "jobs": self.spec.jobs.unwrap_or_else(rayon::current_num_threads),
        })
    }

    /// Writes `phase.csv`, the heat map `phase.svg` (with `figures`), the base
    /// `scenario.toml` and `summary.json` (last) into `dir`.
    pub fn write(&self, dir: &Path, eps_bend: f64, figures: bool, png: bool) -> Result<()> {
        crate::write::ensure_dir(dir)?;
        write_atomic(
            &dir.join("scenario.toml"),
            self.scenario.to_toml().as_bytes(),
        )?;
        let (k, n) = self.spec.shard;
        let title = format!(
            "min eps over the horizon (ROM, {}, damping {}){}",
            self.scenario.name,
            self.scenario.damping.preset.id(),
            if n > 1 {
                format!(", shard {k}/{n}")
            } else {
                String::new()
            }
        );
        write_map(
            dir,
            &self.spec.v0.values(),
            &self.spec.beta0.values(),
            &self.cells,
            eps_bend,
            title,
            figures,
            png,
        )?;
        write_atomic(
            &dir.join("summary.json"),
            &json_bytes(&self.summary(eps_bend)),
        )
    }
}

/// Writes phase.csv and (with `figures`) phase.svg of a map.
// Exact float equality is intended: grid values are keys, compared with the values they were
// written from.
#[allow(clippy::float_cmp, clippy::too_many_arguments)]
fn write_map(
    dir: &Path,
    v0: &[f64],
    beta0: &[f64],
    cells: &[Cell],
    eps_bend: f64,
    title: String,
    figures: bool,
    png: bool,
) -> Result<()> {
    write_atomic(&dir.join("phase.csv"), phase_csv(cells).as_bytes())?;
    if !figures {
        return Ok(());
    }
    #[cfg(feature = "figures")]
    {
        let nb = beta0.len();
        let mut grid = vec![f64::NAN; v0.len() * nb];
        for c in cells {
            let iv = v0.iter().position(|&x| x == c.v0_over_l0);
            let ib = beta0.iter().position(|&x| x == c.beta0);
            if let (Some(iv), Some(ib)) = (iv, ib) {
                grid[iv * nb + ib] = c.min_eps;
            }
        }
        let fig = crate::figures::PhaseFig {
            title,
            v0: v0.to_vec(),
            beta0: beta0.to_vec(),
            min_eps: grid,
            eps_bend,
        };
        crate::figures::write_figure(&dir.join("phase.svg"), &fig, png)
    }
    #[cfg(not(feature = "figures"))]
    {
        let _ = (v0, beta0, eps_bend, title, png);
        Err(ScenarioError::Failed(
            "figures need the `figures` feature of the scenario crate".into(),
        ))
    }
}

/// A shard folder read back: its summary, its cells with their line numbers, its phase.csv.
#[derive(Debug, Clone)]
pub struct Shard {
    /// The folder.
    pub dir: PathBuf,
    /// summary.json.
    pub summary: serde_json::Value,
    /// Cells with the 1-based line of phase.csv they were read from.
    pub cells: Vec<(Cell, usize)>,
}

/// Reads a `bendprop sweep` output folder (summary.json and phase.csv).
pub fn read_shard(dir: &Path) -> Result<Shard> {
    let sp = dir.join("summary.json");
    let text = std::fs::read_to_string(&sp).map_err(|e| {
        ScenarioError::input(
            Some(&sp),
            None,
            None,
            format!("cannot read shard summary: {e}"),
        )
    })?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let summary: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        ScenarioError::input(
            Some(&sp),
            Some(e.line()),
            None,
            format!("not valid JSON: {e}"),
        )
    })?;
    if summary.get("kind").and_then(|k| k.as_str()) != Some("sweep") {
        return Err(ScenarioError::input(
            Some(&sp),
            None,
            Some("kind"),
            "not the summary of a `bendprop sweep`",
        ));
    }
    let pp = dir.join("phase.csv");
    let tab = Table::read(&pp)?;
    if tab.header.join(",") != PHASE_HEADER {
        return Err(ScenarioError::input(
            Some(&pp),
            Some(1),
            None,
            format!(
                "header must be `{PHASE_HEADER}`, found `{}`",
                tab.header.join(",")
            ),
        ));
    }
    let mut cells = Vec::new();
    for r in 0..tab.rows.len() {
        let v = tab.num(r, 0)?;
        let b = tab.num(r, 1)?;
        let cell = &tab.rows[r][2];
        let me: f64 = cell
            .parse()
            .map_err(|_| tab.err(r, Some(2), format!("`{cell}` is not a number")))?;
        let tr = tab.num(r, 3)?;
        cells.push((
            Cell {
                v0_over_l0: v,
                beta0: b,
                min_eps: me,
                t_reached: tr,
                stop_reason: tab.rows[r][4].clone(),
                stop_detail: String::new(),
            },
            tab.lines[r],
        ));
    }
    Ok(Shard {
        dir: dir.to_path_buf(),
        summary,
        cells,
    })
}

/// A merged map.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The v0/L0 grid.
    pub v0: Grid,
    /// The beta0 grid.
    pub beta0: Grid,
    /// Every cell, in index order.
    pub cells: Vec<Cell>,
    /// The first shard's summary, updated for the merged map.
    pub summary: serde_json::Value,
    /// The base scenario of the shards (from their scenario.toml, when they have one).
    pub scenario: Option<Scenario>,
    /// The shard folders merged (canonical when they could be resolved): [`Merged::write`]
    /// refuses them as its folder.
    pub shards: Vec<PathBuf>,
}

/// Joins shard folders into one map; refuses shards of different grids, horizons or
/// scenarios, overlapping cells, cells off the grid and missing cells, with messages that name
/// the file and line.
// Exact float equality is intended: grid values are keys.
#[allow(clippy::float_cmp)]
pub fn merge(dirs: &[PathBuf], eps_bend: f64) -> Result<Merged> {
    let mut shards = Vec::new();
    for d in dirs {
        shards.push(read_shard(d)?);
    }
    let Some(first) = shards.first() else {
        return Err(ScenarioError::field("sweep-merge", "no shard folder given"));
    };
    let base_of = |s: &Shard| -> Result<Option<Scenario>> {
        let p = s.dir.join("scenario.toml");
        if !p.exists() {
            return Ok(None);
        }
        Scenario::load(&p).map(Some)
    };
    let sc0 = base_of(first)?;
    for s in &shards[1..] {
        let sp = s.dir.join("summary.json");
        let mut diffs = Vec::new();
        for field in ["v0_over_L0", "beta0", "t_end", "horizon"] {
            if s.summary[field] != first.summary[field] {
                diffs.push(format!(
                    "{field}: {} vs {}",
                    first.summary[field], s.summary[field]
                ));
            }
        }
        match (&sc0, base_of(s)?) {
            (Some(a), Some(b)) => diffs.extend(scenario_differences(a, &b)),
            _ => {
                // Shards without scenario.toml: compare what their summaries record.
                for field in ["scenario", "scenario_hash", "damping"] {
                    if s.summary[field] != first.summary[field] {
                        diffs.push(format!(
                            "{field}: {} vs {}",
                            first.summary[field], s.summary[field]
                        ));
                    }
                }
            }
        }
        if !diffs.is_empty() {
            return Err(ScenarioError::input(
                Some(&sp),
                None,
                None,
                format!(
                    "this shard is not of the same map as {}: {}",
                    first.dir.display(),
                    diffs.join("; ")
                ),
            ));
        }
    }
    let sp0 = first.dir.join("summary.json");
    let grid = |field: &str| -> Result<Grid> {
        Grid::from_json(&first.summary[field])
            .ok_or_else(|| ScenarioError::input(Some(&sp0), None, Some(field), "malformed grid"))
    };
    let gv = grid("v0_over_L0")?;
    let gb = grid("beta0")?;
    // The grids come from a file: bound them before allocating them (a summary.json with
    // n = 2^32 aborted the merge on a 34 GB allocation).
    use crate::schema::limits::MAX_SWEEP_CELLS;
    for (field, g) in [("v0_over_L0", &gv), ("beta0", &gb)] {
        if g.n > MAX_SWEEP_CELLS {
            return Err(ScenarioError::input(
                Some(&sp0),
                None,
                Some(field),
                format!(
                    "a grid of {} points is outside the valid range [1, {MAX_SWEEP_CELLS}] \
                     (a sweep writes no larger grid)",
                    g.n
                ),
            ));
        }
    }
    if gv.n * gb.n > MAX_SWEEP_CELLS {
        return Err(ScenarioError::input(
            Some(&sp0),
            None,
            Some("v0_over_L0"),
            format!(
                "{} x {} = {} cells, more than {MAX_SWEEP_CELLS} (a sweep writes no larger map)",
                gv.n,
                gb.n,
                gv.n * gb.n
            ),
        ));
    }
    let v0 = gv.values();
    let beta0 = gb.values();
    let nb = beta0.len();
    let mut slots: Vec<Option<(Cell, PathBuf, usize)>> = vec![None; v0.len() * nb];
    let fixed_t_end = first.summary["t_end"].as_f64();
    let base_t_end = sc0.as_ref().map(|sc| sc.t_end);
    for s in &shards {
        let pp = s.dir.join("phase.csv");
        for (c, line) in &s.cells {
            let bad = |field: &str, msg: String| {
                ScenarioError::input(Some(&pp), Some(*line), Some(field), msg)
            };
            if !CELL_STOP_REASONS.contains(&c.stop_reason.as_str()) {
                return Err(bad(
                    "stop_reason",
                    format!(
                        "unknown stop reason `{}` (one of {})",
                        c.stop_reason,
                        CELL_STOP_REASONS.join(", ")
                    ),
                ));
            }
            if !(c.min_eps.is_nan() || (c.min_eps.is_finite() && c.min_eps > 0.0)) {
                return Err(bad(
                    "min_eps",
                    format!(
                        "must be > 0 (eps is), or NaN for a cell without samples, got {}",
                        c.min_eps
                    ),
                ));
            }
            // The horizon: the fixed t_end, else the front at the tip, t = 1 / (v0/L0).
            let horizon = fixed_t_end.unwrap_or(if c.v0_over_l0 > 0.0 {
                1.0 / c.v0_over_l0
            } else {
                base_t_end.unwrap_or(f64::INFINITY)
            });
            if !(c.t_reached >= 0.0 && c.t_reached <= horizon * (1.0 + 1e-9)) {
                return Err(bad(
                    "t_reached",
                    format!(
                        "must lie in [0, horizon = {horizon}] s, got {}",
                        c.t_reached
                    ),
                ));
            }
            let iv = v0.iter().position(|&x| x == c.v0_over_l0);
            let ib = beta0.iter().position(|&x| x == c.beta0);
            let (Some(iv), Some(ib)) = (iv, ib) else {
                return Err(ScenarioError::input(
                    Some(&pp),
                    Some(*line),
                    Some("v0_over_L0"),
                    format!(
                        "cell (v0/L0 = {}, beta0 = {}) is not on the grid {} x {}",
                        c.v0_over_l0,
                        c.beta0,
                        gv.text(),
                        gb.text()
                    ),
                ));
            };
            let slot = &mut slots[iv * nb + ib];
            if let Some((_, pd, pl)) = slot {
                return Err(ScenarioError::input(
                    Some(&pp),
                    Some(*line),
                    None,
                    format!(
                        "overlapping shards: cell (v0/L0 = {}, beta0 = {}) also in {} line {}",
                        c.v0_over_l0,
                        c.beta0,
                        pd.display(),
                        pl
                    ),
                ));
            }
            *slot = Some((c.clone(), pp.clone(), *line));
        }
    }
    let missing: Vec<String> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("(v0/L0 = {}, beta0 = {})", v0[i / nb], beta0[i % nb]))
        .collect();
    if !missing.is_empty() {
        return Err(ScenarioError::field(
            "sweep-merge",
            format!(
                "{} of {} cells missing, e.g. {}; pass every shard folder",
                missing.len(),
                slots.len(),
                missing
                    .iter()
                    .take(5)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    let cells: Vec<Cell> = slots.into_iter().flatten().map(|s| s.0).collect();
    let mut summary = first.summary.clone();
    summary["stop_reasons"] = stop_counts(&cells);
    summary["shard"] = serde_json::json!({"k": 0, "n": 1});
    summary["cells"] = serde_json::json!(cells.len());
    summary["eps_bend"] = json_num(eps_bend);
    summary["merged_from"] = serde_json::json!(dirs
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>());
    let wall: f64 = shards
        .iter()
        .filter_map(|s| s.summary["wall_seconds"].as_f64())
        .sum();
    summary["wall_seconds"] = json_num(wall);
    Ok(Merged {
        v0: gv,
        beta0: gb,
        cells,
        summary,
        scenario: sc0,
        shards: dirs
            .iter()
            .map(|d| d.canonicalize().unwrap_or_else(|_| d.clone()))
            .collect(),
    })
}

/// True when `a` and `b` name the same folder: compared canonically when both exist (so
/// `shard0`, `./shard0` and a symlink to it are one folder), else as given.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Refuses `out` as the folder of a merged map when it is one of the `shards` it is merged
/// from: writing there would replace that shard's phase.csv and summary.json by the map read
/// from them. An input error on the field `out` that names the folder.
///
/// ```
/// use scenario::sweep::check_merge_target;
/// use std::path::{Path, PathBuf};
/// let shards = [PathBuf::from("shard0"), PathBuf::from("shard1")];
/// assert!(check_merge_target(&shards, Path::new("merged")).is_ok());
/// assert!(check_merge_target(&shards, Path::new("shard1")).is_err());
/// ```
pub fn check_merge_target(shards: &[PathBuf], out: &Path) -> Result<()> {
    match shards.iter().find(|d| same_folder(d, out)) {
        Some(_) => Err(ScenarioError::field(
            "out",
            format!(
                "`{}` is one of the shards to merge; write the merged map elsewhere",
                out.display()
            ),
        )),
        None => Ok(()),
    }
}

impl Merged {
    /// Writes the merged map into `dir` (phase.csv, phase.svg with `figures`, summary.json).
    /// Refuses a `dir` that is one of the shard folders the map was merged from
    /// ([`check_merge_target`] on [`Merged::shards`]), before writing anything.
    pub fn write(&self, dir: &Path, eps_bend: f64, figures: bool, png: bool) -> Result<()> {
        check_merge_target(&self.shards, dir)?;
        crate::write::ensure_dir(dir)?;
        if let Some(sc) = &self.scenario {
            write_atomic(&dir.join("scenario.toml"), sc.to_toml().as_bytes())?;
        }
        let scen = format!(
            "{}, damping {}",
            self.summary["scenario"].as_str().unwrap_or("?"),
            self.summary["damping"].as_str().unwrap_or("?")
        );
        write_map(
            dir,
            &self.v0.values(),
            &self.beta0.values(),
            &self.cells,
            eps_bend,
            format!("min eps over the horizon (ROM, {scen})"),
            figures,
            png,
        )?;
        write_atomic(&dir.join("summary.json"), &json_bytes(&self.summary))
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;

    #[test]
    fn grids_parse_and_refuse() {
        let g: Grid = "0.1:2.0:20".parse().unwrap();
        assert_eq!(g.values().len(), 20);
        assert_eq!(*g.values().last().unwrap(), 2.0);
        for bad in ["1:2", "a:2:3", "1:2:0", "2:1:3", "1:inf:3", "1:2:-1"] {
            assert!(bad.parse::<Grid>().is_err(), "{bad}");
        }
        assert_eq!(Grid::from_json(&g.to_json()), Some(g));
    }

    /// Fuzzing finding (`shard` target): a shard whose summary.json records a grid of 2^32
    /// points made `merge` allocate the grid (34 GB) and abort the process; a grid beyond
    /// [`crate::schema::limits::MAX_SWEEP_CELLS`] points or cells is refused, naming the field.
    #[test]
    fn sweep_refuses_grids_beyond_the_cell_limit_before_allocating() {
        let sc = Scenario::builtin(crate::BUILTIN_NAMES[0]).unwrap();
        let g = |a: f64, b: f64, n: usize| Grid { a, b, n };
        for (v0, beta0, flag) in [
            (g(0.1, 2.0, 100_000_000_000), g(0.0, 1.0, 2), "--v0"),
            (g(0.1, 2.0, 2), g(0.0, 1.0, 1_000_001), "--beta0"),
            (g(0.1, 2.0, 1001), g(0.0, 1.0, 1001), "--v0/--beta0"),
            (g(0.1, 2.0, 2), g(0.0, 1.5, 2), "--beta0"),
        ] {
            let spec = SweepSpec {
                v0,
                beta0,
                t_end: Some(0.002),
                shard: (0, 1),
                jobs: Some(1),
            };
            match sweep(&sc, &spec, &CancelToken::new(), &|_, _| {}) {
                Err(ScenarioError::Input { field: Some(f), .. }) => assert_eq!(f, flag),
                other => panic!("{flag}: {:?}", other.map(|m| m.cells.len())),
            }
        }
    }

    /// A two-cell map (v0/L0 = 0.5, 1.0; beta0 = 0.2) over 2 ms, shard `shard` = (k, n).
    fn tiny_spec(shard: (usize, usize)) -> SweepSpec {
        SweepSpec {
            v0: Grid {
                a: 0.5,
                b: 1.0,
                n: 2,
            },
            beta0: Grid {
                a: 0.2,
                b: 0.4,
                n: 1,
            },
            t_end: Some(0.002),
            shard,
            jobs: Some(1),
        }
    }

    #[test]
    fn merge_refuses_shard_grids_beyond_the_cell_limit() {
        let sc = Scenario::builtin(crate::BUILTIN_NAMES[0]).unwrap();
        let map = sweep(&sc, &tiny_spec((0, 1)), &CancelToken::new(), &|_, _| {}).unwrap();
        let dir = std::env::temp_dir().join(format!("bendprop-merge-grid-{}", std::process::id()));
        map.write(&dir, 57.0, false, false).unwrap();
        assert!(merge(std::slice::from_ref(&dir), 57.0).is_ok());
        let sp = dir.join("summary.json");
        let good = std::fs::read_to_string(&sp).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&good).unwrap();
        // 1e15 points would need 8e15 bytes: beyond any address space, so the unfixed merge
        // aborts at once instead of touching memory.
        for (field, n) in [
            ("v0_over_L0", 1e15),
            ("beta0", 4294967296.0),
            ("v0_over_L0", 1000001.0),
        ] {
            let mut bad = summary.clone();
            bad[field]["n"] = serde_json::json!(n as u64);
            std::fs::write(&sp, serde_json::to_string(&bad).unwrap()).unwrap();
            let e = merge(std::slice::from_ref(&dir), 57.0)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(field) && e.contains("1000000"),
                "{field} = {n}: {e}"
            );
        }
        // 1001 x 1001 points: each axis within the limit, the cells beyond it.
        let mut bad = summary.clone();
        bad["v0_over_L0"]["n"] = serde_json::json!(1001);
        bad["beta0"]["n"] = serde_json::json!(1001);
        std::fs::write(&sp, serde_json::to_string(&bad).unwrap()).unwrap();
        let e = merge(std::slice::from_ref(&dir), 57.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1002001") && e.contains("cells"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The library refuses what the CLI refused (`sweep-merge --out SHARD`): a merged map
    /// written into one of its own shard folders, under any spelling of that folder, is an
    /// input error on `out` before anything is written; any other folder, existing or not, takes
    /// the map.
    #[test]
    fn a_merged_map_is_never_written_into_one_of_its_shards() {
        let sc = Scenario::builtin(crate::BUILTIN_NAMES[0]).unwrap();
        let root =
            std::env::temp_dir().join(format!("bendprop-merge-target-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let dirs: Vec<PathBuf> = (0..2).map(|k| root.join(format!("shard{k}"))).collect();
        for (k, d) in dirs.iter().enumerate() {
            let map = sweep(&sc, &tiny_spec((k, 2)), &CancelToken::new(), &|_, _| {}).unwrap();
            map.write(d, 57.0, false, false).unwrap();
        }
        let files = |d: &Path| -> Vec<(String, Vec<u8>)> {
            let mut v: Vec<_> = std::fs::read_dir(d)
                .unwrap()
                .map(|e| {
                    let p = e.unwrap().path();
                    (p.display().to_string(), std::fs::read(&p).unwrap())
                })
                .collect();
            v.sort();
            v
        };
        let before = files(&dirs[1]);
        let m = merge(&dirs, 57.0).unwrap();
        assert_eq!(m.cells.len(), 2);
        for target in [
            dirs[1].clone(),
            root.join(".").join("shard1"),
            root.join("shard0").join("..").join("shard1"),
        ] {
            for e in [
                check_merge_target(&dirs, &target).unwrap_err(),
                m.write(&target, 57.0, false, false).unwrap_err(),
            ] {
                match &e {
                    ScenarioError::Input {
                        field: Some(f),
                        msg,
                        ..
                    } => {
                        assert_eq!(f, "out");
                        assert!(msg.contains("one of the shards"), "{msg}");
                    }
                    other => panic!("{}: {other:?}", target.display()),
                }
            }
            assert_eq!(files(&dirs[1]), before, "{}", target.display());
        }
        // Another folder, whether it exists yet or not (both paths of the comparison).
        let out = root.join("merged");
        check_merge_target(&dirs, &out).unwrap();
        std::fs::create_dir_all(&out).unwrap();
        check_merge_target(&dirs, &out).unwrap();
        m.write(&out, 57.0, false, false).unwrap();
        assert!(out.join("phase.csv").is_file());
        let _ = std::fs::remove_dir_all(&root);
    }
}
