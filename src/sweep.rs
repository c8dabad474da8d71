//! `bendprop sweep` and `bendprop sweep-merge`: the ROM's control-parameter map (paper Fig.
//! control-param), sharded for batch arrays (`scenario::sweep` does the work).

use crate::error::{CliError, CliResult};
use crate::signals;
use clap::Args;
use scenario::sweep::{Grid, SweepSpec};
use scenario::write::Staging;
use scenario::Scenario;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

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

fn grid(flag: &str, s: &str) -> CliResult<Grid> {
    s.parse().map_err(|e: String| CliError::usage(flag, e))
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

fn check_eps_bend(e: f64) -> CliResult<()> {
    if !(e.is_finite() && e > 0.0) {
        return Err(CliError::usage(
            "--eps-bend",
            format!("must be finite and > 0, got {e}"),
        ));
    }
    Ok(())
}

/// The library's grid check ([`SweepSpec::check_grids`]) as a usage error of its flag.
fn check_grid(spec: &SweepSpec) -> CliResult<()> {
    match spec.check_grids() {
        Err(scenario::ScenarioError::Input {
            field: Some(flag),
            msg,
            ..
        }) => Err(CliError::usage(flag, msg)),
        r => Ok(r?),
    }
}

/// `bendprop sweep`.
pub fn run(a: &SweepArgs) -> CliResult<i32> {
    scenario::figures::check_png(a.png)?;
    let spec = SweepSpec {
        v0: grid("--v0", &a.v0)?,
        beta0: grid("--beta0", &a.beta0)?,
        t_end: a.t_end,
        shard: match &a.shard {
            Some(s) => parse_shard(s)?,
            None => (0, 1),
        },
        jobs: a.jobs,
    };
    check_eps_bend(a.eps_bend)?;
    check_grid(&spec)?;
    let sc = match &a.config {
        Some(p) => Scenario::load(p)?,
        None => Scenario::builtin("bend-propagation")?,
    };
    let staging = Staging::begin(&a.out)?;
    signals::install();
    let show = std::io::stderr().is_terminal();
    let t0 = Instant::now();
    let progress = |d: usize, total: usize| {
        if show && (d.is_multiple_of(4) || d == total) {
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
    let map = scenario::sweep::sweep(&sc, &spec, signals::token(), &progress)?;
    if show {
        eprintln!();
    }
    let failed: Vec<_> = map
        .cells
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
    map.write(staging.path(), a.eps_bend, true, a.png)?;
    staging.commit()?;
    eprintln!(
        "bendprop: sweep {} cells in {:.2} s ({:.1} cells/s) -> {}",
        map.cells.len(),
        map.wall_seconds,
        map.cells.len() as f64 / map.wall_seconds.max(1e-12),
        a.out.display()
    );
    Ok(if map.interrupted {
        signals::interrupt_exit_code()
    } else {
        0
    })
}

/// `bendprop sweep-merge DIR... --out DIR`.
pub fn merge(dirs: &[PathBuf], out: &Path, eps_bend: f64, png: bool) -> CliResult<i32> {
    scenario::figures::check_png(png)?;
    check_eps_bend(eps_bend)?;
    // Before staging: the merged map is written into a staging folder, which is never a
    // shard, and then moved to `out`.
    match scenario::sweep::check_merge_target(dirs, out) {
        Err(scenario::ScenarioError::Input { msg, .. }) => {
            return Err(CliError::usage("--out", msg))
        }
        r => r?,
    }
    let staging = Staging::begin(out)?;
    let m = scenario::sweep::merge(dirs, eps_bend)?;
    m.write(staging.path(), eps_bend, true, png)?;
    staging.commit()?;
    eprintln!(
        "bendprop: merged {} shards, {} cells -> {}",
        dirs.len(),
        m.cells.len(),
        out.display()
    );
    Ok(0)
}
