//! `bendprop sweep` and `bendprop sweep-merge`: the ROM's control-parameter map (paper Fig.
//! control-param), sharded for batch arrays, with its heat-map figure.
//!
//! Cells are numbered index = i_v0 * n_beta0 + i_beta0 (0-based); `--shard K/N` runs the cells
//! with index % N == K. Each cell's result depends only on its (v0, beta0), never on `--jobs`
//! or `--shard`.

use crate::csv_in::Table;
use crate::error::{CliError, CliResult};
use crate::figures::{self, PhaseFig};
use crate::output::{json_bytes, json_num, num, write_atomic, PHASE_HEADER};
use crate::run::{install_interrupt_handler, interrupt_flag, interrupted};
use crate::scenario::{self, Scenario};
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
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
    /// The values a + (b - a) i / (n - 1), the last one exactly b (bend_rom::sweep::linspace).
    pub fn values(&self) -> Vec<f64> {
        bend_rom::sweep::linspace(self.a, self.b, self.n).unwrap_or_else(|_| vec![self.a])
    }

    /// `A:B:N` text.
    pub fn text(&self) -> String {
        format!("{}:{}:{}", num(self.a), num(self.b), self.n)
    }
}

fn parse_grid(flag: &str, s: &str) -> CliResult<Grid> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = |why: String| {
        CliError::usage(
            flag,
            format!("`{s}`: {why} (expected A:B:N, e.g. 0.1:2.0:20)"),
        )
    };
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

/// `sweep` arguments.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Grid of v0/L0 [1/s], A to B inclusive with N points.
    #[arg(
        long,
        default_value = "0.1:2.0:20",
        value_name = "A:B:N",
        allow_hyphen_values = true
    )]
    pub v0: String,
    /// Grid of beta0 [-], A to B inclusive with N points.
    #[arg(
        long,
        default_value = "0:1:21",
        value_name = "A:B:N",
        allow_hyphen_values = true
    )]
    pub beta0: String,
    /// Fixed horizon T [s] instead of t = L0/v0 (front at the tip).
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Run only the cells with index % N == K (0-based), e.g. 3/8.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Threads on this machine (default: all cores).
    #[arg(long, value_name = "J")]
    pub jobs: Option<usize>,
    /// Output folder.
    #[arg(long, default_value = "out/sweep", value_name = "DIR")]
    pub out: PathBuf,
    /// Critical eps_bend [1/m] drawn as a contour (paper: 57).
    #[arg(
        long,
        default_value_t = 57.0,
        value_name = "EPS",
        allow_hyphen_values = true
    )]
    pub eps_bend: f64,
    /// Base scenario TOML (default: the built-in bend-propagation scenario); its activation is
    /// replaced by alpha = v0 t, beta = beta0.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Also write phase.png (needs the cargo feature `png`).
    #[arg(long)]
    pub png: bool,
}

fn parse_shard(s: &str) -> CliResult<(usize, usize)> {
    let bad = |why: &str| {
        CliError::usage(
            "--shard",
            format!("`{s}`: {why} (expected K/N with 0 <= K < N)"),
        )
    };
    let (k, n) = s.split_once('/').ok_or_else(|| bad("missing `/`"))?;
    let k: usize = k.trim().parse().map_err(|_| bad("K is not a count"))?;
    let n: usize = n.trim().parse().map_err(|_| bad("N is not a count"))?;
    if n == 0 || k >= n {
        return Err(bad("need 0 <= K < N"));
    }
    Ok((k, n))
}

/// One cell's outcome.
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
}

fn base_scenario(config: Option<&Path>) -> CliResult<Scenario> {
    match config {
        Some(p) => scenario::load(p),
        None => Ok(scenario::builtin("bend-propagation").expect("built-in")),
    }
}

fn phase_csv(cells: &[Cell]) -> String {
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

// Exact float equality is intended: grid values and frame times are keys, compared with
// the values they were written from.
#[allow(clippy::float_cmp)]
fn write_map(
    dir: &Path,
    v0: &[f64],
    beta0: &[f64],
    cells: &[Cell],
    eps_bend: f64,
    title: String,
    png: bool,
) -> CliResult<()> {
    write_atomic(&dir.join("phase.csv"), phase_csv(cells).as_bytes())?;
    let nb = beta0.len();
    let mut grid = vec![f64::NAN; v0.len() * nb];
    for c in cells {
        let iv = v0.iter().position(|&x| x == c.v0_over_l0);
        let ib = beta0.iter().position(|&x| x == c.beta0);
        if let (Some(iv), Some(ib)) = (iv, ib) {
            grid[iv * nb + ib] = c.min_eps;
        }
    }
    let fig = PhaseFig {
        title,
        v0: v0.to_vec(),
        beta0: beta0.to_vec(),
        min_eps: grid,
        eps_bend,
    };
    figures::write_figure(&dir.join("phase.svg"), &fig, png)
}

fn check_eps_bend(e: f64) -> CliResult<()> {
    if !(e.is_finite() && e > 0.0) {
        return Err(CliError::usage(
            "--eps-bend",
            format!("must be finite and > 0, got {e}"),
        ));
    }
    Ok(())
}

/// `bendprop sweep`.
pub fn run(a: &SweepArgs) -> CliResult<i32> {
    figures::check_png(a.png)?;
    let gv = parse_grid("--v0", &a.v0)?;
    let gb = parse_grid("--beta0", &a.beta0)?;
    check_eps_bend(a.eps_bend)?;
    if let Some(t) = a.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(CliError::usage(
                "--t-end",
                format!("horizon must be finite and > 0 s, got {t}"),
            ));
        }
    }
    let (k, n) = match &a.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    if a.jobs == Some(0) {
        return Err(CliError::usage("--jobs", "need at least 1 thread"));
    }
    let sc = base_scenario(a.config.as_deref())?;
    let base = crate::models::rom_config(&sc);
    let v0 = gv.values();
    let beta0 = gb.values();
    if v0.iter().any(|&v| v <= 0.0) && a.t_end.is_none() {
        return Err(CliError::usage(
            "--v0",
            "v0/L0 <= 0 has no front-at-tip horizon; give positive values or --t-end",
        ));
    }
    let grid = bend_rom::sweep::SweepGrid::new(v0.clone(), beta0.clone())
        .map_err(|e| CliError::usage("--v0/--beta0", e.to_string()))?;
    install_interrupt_handler();
    let show = std::io::stderr().is_terminal();
    let t0 = Instant::now();
    let progress = |d: usize, total: usize| {
        if show && (d % 4 == 0 || d == total) {
            let width = 30;
            let filled = (d * width).checked_div(total).unwrap_or(width);
            eprint!(
                "\rsweep [{}{}] {d}/{total} cells, {:.1} s",
                "#".repeat(filled),
                ".".repeat(width - filled),
                t0.elapsed().as_secs_f64()
            );
        }
    };
    let opts = bend_rom::sweep::SweepOptions {
        t_end: a.t_end,
        threads: a.jobs,
        shard: Some((k, n)),
    };
    let rows = bend_rom::sweep::run_sweep(&base, &grid, &opts, interrupt_flag(), &progress)
        .map_err(|e| CliError::Run(format!("sweep: {e}")))?;
    if show {
        eprintln!();
    }
    let failed: Vec<&bend_rom::sweep::SweepCell> = rows
        .iter()
        .filter(|r| !matches!(r.stop_reason.as_str(), "completed" | "mass_matrix_singular"))
        .collect();
    if let Some(f) = failed.first() {
        eprintln!(
            "bendprop: warning: {} cells did not complete, e.g. (v0/L0 = {}, beta0 = {}): {} {}",
            failed.len(),
            f.v0_over_l0,
            f.beta0,
            f.stop_reason,
            f.stop_detail
        );
    }
    let cells: Vec<Cell> = rows
        .into_iter()
        .map(|r| Cell {
            v0_over_l0: r.v0_over_l0,
            beta0: r.beta0,
            min_eps: r.min_eps,
            t_reached: r.t_reached,
            stop_reason: r.stop_reason,
        })
        .collect();
    let wall = t0.elapsed().as_secs_f64();
    let was_interrupted = interrupted();
    crate::output::ensure_dir(&a.out)?;
    let title = format!(
        "min eps over the horizon (ROM, {}, damping {}){}",
        sc.name,
        sc.damping.preset.id(),
        if n > 1 {
            format!(", shard {k}/{n}")
        } else {
            String::new()
        }
    );
    write_map(&a.out, &v0, &beta0, &cells, a.eps_bend, title, a.png)?;
    let mut counts = serde_json::Map::new();
    for c in &cells {
        let e = counts
            .entry(c.stop_reason.clone())
            .or_insert(serde_json::Value::from(0u64));
        *e = serde_json::Value::from(e.as_u64().unwrap_or(0) + 1);
    }
    let summary = serde_json::json!({
        "kind": "sweep",
        "scenario": sc.name,
        "damping": sc.damping.preset.id(),
        "v0_over_L0": {"a": json_num(gv.a), "b": json_num(gv.b), "n": gv.n},
        "beta0": {"a": json_num(gb.a), "b": json_num(gb.b), "n": gb.n},
        "t_end": a.t_end.map(json_num).unwrap_or(serde_json::Value::Null),
        "horizon": if a.t_end.is_some() { "fixed t_end" } else { "L0/v0 (front at the tip) or ROM stop" },
        "shard": {"k": k, "n": n},
        "cells": cells.len(),
        "cells_total": v0.len() * beta0.len(),
        "eps_bend": json_num(a.eps_bend),
        "stop_reasons": counts,
        "interrupted": was_interrupted,
        "wall_seconds": json_num(wall),
        "cells_per_second": json_num(cells.len() as f64 / wall.max(1e-12)),
        "jobs": a.jobs.unwrap_or_else(rayon::current_num_threads),
    });
    write_atomic(&a.out.join("summary.json"), &json_bytes(&summary))?;
    eprintln!(
        "bendprop: sweep {} cells in {:.2} s ({:.1} cells/s) -> {}",
        cells.len(),
        wall,
        cells.len() as f64 / wall.max(1e-12),
        a.out.display()
    );
    if was_interrupted {
        return Ok(crate::error::EXIT_INTERRUPTED);
    }
    Ok(0)
}

/// A shard read back: its summary, its cells with their line numbers, its phase.csv path.
type Shard = (serde_json::Value, Vec<(Cell, usize)>, PathBuf);

fn read_shard(dir: &Path) -> CliResult<Shard> {
    let sp = dir.join("summary.json");
    let text = std::fs::read_to_string(&sp)
        .map_err(|e| CliError::input(&sp, None, None, format!("cannot read shard summary: {e}")))?;
    let summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| CliError::input(&sp, Some(e.line()), None, format!("not valid JSON: {e}")))?;
    if summary.get("kind").and_then(|k| k.as_str()) != Some("sweep") {
        return Err(CliError::input(
            &sp,
            None,
            Some("kind"),
            "not the summary of a `bendprop sweep`",
        ));
    }
    let pp = dir.join("phase.csv");
    let tab = Table::read(&pp)?;
    if tab.header.join(",") != PHASE_HEADER {
        return Err(CliError::input(
            &pp,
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
            },
            tab.lines[r],
        ));
    }
    Ok((summary, cells, pp))
}

/// `bendprop sweep-merge DIR... --out DIR`.
// Exact float equality is intended: grid values and frame times are keys, compared with
// the values they were written from.
#[allow(clippy::float_cmp)]
pub fn merge(dirs: &[PathBuf], out: &Path, eps_bend: f64, png: bool) -> CliResult<i32> {
    figures::check_png(png)?;
    check_eps_bend(eps_bend)?;
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.clone(), read_shard(d)?));
    }
    let key = |s: &serde_json::Value| {
        serde_json::json!([
            s["scenario"],
            s["damping"],
            s["v0_over_L0"],
            s["beta0"],
            s["t_end"]
        ])
    };
    let (first_dir, (s0, _, _)) = &shards[0];
    let k0 = key(s0);
    for (d, (s, _, _)) in &shards[1..] {
        if key(s) != k0 {
            return Err(CliError::input(
                &d.join("summary.json"),
                None,
                None,
                format!(
                    "shard grid/horizon/scenario {} differs from {} in {}",
                    key(s),
                    k0,
                    first_dir.display()
                ),
            ));
        }
    }
    let grid = |v: &serde_json::Value, flag: &str| -> CliResult<Grid> {
        let g = Grid {
            a: v["a"].as_f64().unwrap_or(f64::NAN),
            b: v["b"].as_f64().unwrap_or(f64::NAN),
            n: v["n"].as_u64().unwrap_or(0) as usize,
        };
        if !(g.a.is_finite() && g.b.is_finite() && g.n > 0) {
            return Err(CliError::input(
                &first_dir.join("summary.json"),
                None,
                Some(flag),
                "malformed grid",
            ));
        }
        Ok(g)
    };
    let gv = grid(&s0["v0_over_L0"], "v0_over_L0")?;
    let gb = grid(&s0["beta0"], "beta0")?;
    let v0 = gv.values();
    let beta0 = gb.values();
    let nb = beta0.len();
    let mut slots: Vec<Option<(Cell, PathBuf, usize)>> = vec![None; v0.len() * nb];
    for (d, (_, cells, pp)) in &shards {
        for (c, line) in cells {
            let iv = v0.iter().position(|&x| x == c.v0_over_l0);
            let ib = beta0.iter().position(|&x| x == c.beta0);
            let (Some(iv), Some(ib)) = (iv, ib) else {
                return Err(CliError::input(
                    pp,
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
                return Err(CliError::input(
                    pp,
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
            *slot = Some((c.clone(), d.join("phase.csv"), *line));
        }
    }
    let missing: Vec<String> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("(v0/L0 = {}, beta0 = {})", v0[i / nb], beta0[i % nb]))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::usage(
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
    crate::output::ensure_dir(out)?;
    let scen = format!(
        "{}, damping {}",
        s0["scenario"].as_str().unwrap_or("?"),
        s0["damping"].as_str().unwrap_or("?")
    );
    write_map(
        out,
        &v0,
        &beta0,
        &cells,
        eps_bend,
        format!("min eps over the horizon (ROM, {scen})"),
        png,
    )?;
    let mut counts = serde_json::Map::new();
    for c in &cells {
        let e = counts
            .entry(c.stop_reason.clone())
            .or_insert(serde_json::Value::from(0u64));
        *e = serde_json::Value::from(e.as_u64().unwrap_or(0) + 1);
    }
    let mut summary = s0.clone();
    summary["stop_reasons"] = serde_json::Value::Object(counts);
    summary["shard"] = serde_json::json!({"k": 0, "n": 1});
    summary["cells"] = serde_json::json!(cells.len());
    summary["eps_bend"] = json_num(eps_bend);
    summary["merged_from"] = serde_json::json!(dirs
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>());
    let wall: f64 = shards
        .iter()
        .filter_map(|(_, (s, _, _))| s["wall_seconds"].as_f64())
        .sum();
    summary["wall_seconds"] = json_num(wall);
    write_atomic(&out.join("summary.json"), &json_bytes(&summary))?;
    eprintln!(
        "bendprop: merged {} shards, {} cells -> {}",
        dirs.len(),
        cells.len(),
        out.display()
    );
    Ok(0)
}
