//! Control-parameter maps of the ROM (paper Section IV-C, Fig. control-param; interface.md
//! "Output of sweep").
//!
//! Each cell (v0/L0, beta0) runs the base configuration (the `bend-propagation` scenario by
//! default) with the constant-speed wave alpha(t) = v0 t, beta(t) = beta0 (steepness of the
//! base's wave, else 200 1/m), from t = 0 until the front reaches the tip, t = L0/v0, or the
//! ROM stops, whichever comes first (a fixed horizon replaces L0/v0 when given). The cell's
//! result is min eps over the output samples of that horizon, t = 0 and the final state
//! included.
//!
//! Cells are numbered v0-major: index = i_v0 * n_beta0 + i_beta0. A shard (K, N) runs the
//! cells with index % N == K. Every cell is a deterministic function of its parameters, so
//! results do not depend on the thread count or the sharding; a cell whose run fails keeps its
//! row with its stop reason.
//!
//! The map runs over any ansatz with a coordinate named `eps` (the paper's Lorentzian, or the
//! 3-coordinate [`rod_core::ansatz::LorentzianGain`]); the base's activation is replaced by
//! the cell's wave (whatever law the base had).

use crate::config::{AnsatzChoice, RomConfig};
use crate::error::RomError;
use crate::simulate::{build_system, integrate_system};
use drag_muscle::activation::PAPER_STEEPNESS;
use drag_muscle::{Schedule, StiffeningWave};
use rayon::prelude::*;
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian, LorentzianGain};
use rod_core::run::{CancelToken, StopReason};
use rod_core::RodError;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The grid of a map: v0/L0 values [1/s] and beta0 values [-].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepGrid {
    /// Wave speeds v0/L0 [1/s].
    pub v0_over_l0: Vec<f64>,
    /// Magnitudes beta0 [-].
    pub beta0: Vec<f64>,
}

/// `n` equally spaced values from `a` to `b` inclusive (`A:B:N` of interface.md); n = 1 gives
/// [a]. Errors: non-finite bounds, n = 0.
pub fn linspace(a: f64, b: f64, n: usize) -> Result<Vec<f64>, RomError> {
    rod_core::error::finite("grid start", a)?;
    rod_core::error::finite("grid end", b)?;
    if n == 0 {
        return Err(RodError::BadCount {
            field: "grid points",
            value: 0,
            reason: "at least one point",
        }
        .into());
    }
    if n == 1 {
        return Ok(vec![a]);
    }
    Ok((0..n)
        .map(|i| {
            if i == n - 1 {
                b
            } else {
                a + (b - a) * i as f64 / (n - 1) as f64
            }
        })
        .collect())
}

impl SweepGrid {
    /// A validated grid: non-empty, finite values, v0/L0 >= 0, beta0 >= 0.
    pub fn new(v0_over_l0: Vec<f64>, beta0: Vec<f64>) -> Result<Self, RomError> {
        if v0_over_l0.is_empty() || beta0.is_empty() {
            return Err(RodError::BadCount {
                field: "grid",
                value: 0,
                reason: "both axes need at least one value",
            }
            .into());
        }
        for v in &v0_over_l0 {
            rod_core::error::non_negative("v0_over_L0", *v)?;
        }
        for b in &beta0 {
            rod_core::error::non_negative("beta0", *b)?;
        }
        Ok(Self { v0_over_l0, beta0 })
    }

    /// The paper's map (interface.md default): v0/L0 = 0.1:2.0:20, beta0 = 0:1:21.
    pub fn paper() -> Self {
        Self {
            v0_over_l0: (1..=20).map(|i| 0.1 * i as f64).collect(),
            beta0: (0..=20).map(|i| 0.05 * i as f64).collect(),
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.v0_over_l0.len() * self.beta0.len()
    }

    /// True if the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// (v0/L0, beta0) of cell `index` (v0-major), None out of range.
    pub fn cell(&self, index: usize) -> Option<(f64, f64)> {
        if index >= self.len() {
            return None;
        }
        let nb = self.beta0.len();
        Some((self.v0_over_l0[index / nb], self.beta0[index % nb]))
    }
}

/// Indices of the cells of shard `k` of `n` (index % n == k) among `n_cells`. Errors: n = 0
/// or k >= n.
pub fn shard_indices(n_cells: usize, k: usize, n: usize) -> Result<Vec<usize>, RomError> {
    if n == 0 || k >= n {
        return Err(RodError::BadCount {
            field: "shard",
            value: k,
            reason: "need 0 <= K < N",
        }
        .into());
    }
    Ok((k..n_cells).step_by(n).collect())
}

/// Options of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SweepOptions {
    /// Fixed horizon [s] replacing L0/v0 (interface.md `--t-end`).
    pub t_end: Option<f64>,
    /// Worker threads (None: rayon's default, the number of cores).
    pub threads: Option<usize>,
    /// Shard (K, N): only cells with index % N == K.
    pub shard: Option<(usize, usize)>,
}

/// One row of `phase.csv` (plus the cell index and the stop detail).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepCell {
    /// Cell index in the full grid (v0-major).
    pub index: usize,
    /// v0/L0 [1/s].
    pub v0_over_l0: f64,
    /// beta0 [-].
    pub beta0: f64,
    /// min eps over the horizon's output samples [1/m] (NaN if the run produced none).
    pub min_eps: f64,
    /// Time reached [s].
    pub t_reached: f64,
    /// Stop reason id (interface.md), or `error` if the cell could not be set up.
    pub stop_reason: String,
    /// Detail of the stop (empty for `completed`).
    pub stop_detail: String,
}

/// The configuration of one cell: the base with alpha = v0 t, beta = beta0 and the horizon
/// t_end = fixed horizon if given, else L0/v0 (the base's t_end when v0 = 0).
pub fn cell_config(base: &RomConfig, v0_over_l0: f64, beta0: f64, t_end: Option<f64>) -> RomConfig {
    let mut cfg = base.clone();
    let l0 = cfg.rod.length;
    let v0 = v0_over_l0 * l0;
    let steepness = base
        .activation
        .as_wave()
        .map_or(PAPER_STEEPNESS, |w| w.steepness);
    cfg.activation = StiffeningWave {
        alpha: Schedule::Affine {
            intercept: 0.0,
            slope: v0,
        },
        beta: Schedule::Constant { value: beta0 },
        steepness,
    }
    .into();
    cfg.t_end = match t_end {
        Some(t) => t,
        None if v0 > 0.0 => l0 / v0,
        None => base.t_end,
    };
    cfg
}

/// Index of the coordinate named `eps` of `ansatz` (the map's quantity). Errors: the ansatz
/// has no such coordinate ([`RomError::Unsupported`], naming its coordinates).
pub fn eps_index<A: CurvatureAnsatz<N> + ?Sized, const N: usize>(
    ansatz: &A,
) -> Result<usize, RomError> {
    let names = ansatz.names();
    names.iter().position(|n| *n == "eps").ok_or_else(|| {
        RomError::Unsupported(format!(
            "the control map records min eps, but the ansatz's coordinates are ({})",
            names.join(", ")
        ))
    })
}

/// Runs one cell over `ansatz` (min of its coordinate `eps`); failures are reported in the
/// row, never as a panic. Only min eps is kept per sample (no sample storage).
pub fn run_cell<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    ansatz: &A,
    base: &RomConfig,
    index: usize,
    v0_over_l0: f64,
    beta0: f64,
    t_end: Option<f64>,
    cancel: &CancelToken,
) -> SweepCell {
    let cfg = cell_config(base, v0_over_l0, beta0, t_end);
    let mut row = SweepCell {
        index,
        v0_over_l0,
        beta0,
        min_eps: f64::NAN,
        t_reached: 0.0,
        stop_reason: "error".into(),
        stop_detail: String::new(),
    };
    let setup = eps_index(ansatz).and_then(|ie| Ok((ie, build_system(ansatz.clone(), &cfg)?)));
    let (ie, (mut sys, y0)) = match setup {
        Ok(x) => x,
        Err(e) => {
            row.stop_detail = e.to_string();
            return row;
        }
    };
    let mut min_eps = f64::INFINITY;
    let out = integrate_system(
        &mut sys,
        &y0,
        &cfg.integrator,
        cfg.t_end,
        cfg.output_interval,
        cancel,
        &mut |_, y| {
            if y[ie] < min_eps {
                min_eps = y[ie];
            }
            ControlFlow::Continue(())
        },
    );
    match out {
        Ok(r) => {
            row.min_eps = if min_eps.is_finite() {
                min_eps
            } else {
                f64::NAN
            };
            row.t_reached = r.t_reached;
            row.stop_reason = r.stop.id().into();
            row.stop_detail = if r.stop == StopReason::Completed {
                String::new()
            } else {
                r.stop.detail()
            };
        }
        Err(e) => row.stop_detail = e.to_string(),
    }
    row
}

/// Runs the cells of `grid` (or of its shard) over `ansatz` in parallel with rayon, calling
/// `progress(done, total)` after each cell (from worker threads). Rows come back sorted by
/// cell index. `cancel` is polled at every integrator step of every cell: once it is set, the
/// running cells stop as `interrupted` and the remaining ones return at once with that stop
/// (every row is kept). Errors: invalid base configuration or initial state for the ansatz,
/// an ansatz without an `eps` coordinate, bad shard, thread-pool creation failure.
pub fn run_sweep<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    ansatz: &A,
    base: &RomConfig,
    grid: &SweepGrid,
    opts: &SweepOptions,
    cancel: &CancelToken,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepCell>, RomError> {
    base.validate_for(ansatz)?;
    eps_index(ansatz)?;
    if let Some(t) = opts.t_end {
        rod_core::error::non_negative("t_end", t)?;
    }
    let mut indices = match opts.shard {
        Some((k, n)) => shard_indices(grid.len(), k, n)?,
        None => (0..grid.len()).collect(),
    };
    // Longest horizons first (a cell's cost grows with its horizon L0/v0), one cell per task:
    // the long cells do not end up last on one thread. Each cell's result does not depend on
    // the order; the rows are sorted by index at the end.
    let mut keyed: Vec<(f64, usize)> = indices
        .iter()
        .map(|&i| {
            let h = grid
                .cell(i)
                .map_or(0.0, |(v, b)| cell_config(base, v, b, opts.t_end).t_end);
            (h, i)
        })
        .collect();
    keyed.sort_by(|a, b| b.0.total_cmp(&a.0));
    indices = keyed.into_iter().map(|(_, i)| i).collect();
    let total = indices.len();
    let done = AtomicUsize::new(0);
    let work = || -> Vec<SweepCell> {
        let mut rows: Vec<SweepCell> = indices
            .par_iter()
            .with_max_len(1)
            .map(|&i| {
                let (v, b) = grid.cell(i).unwrap_or((f64::NAN, f64::NAN));
                let row = run_cell(ansatz, base, i, v, b, opts.t_end, cancel);
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(d, total);
                row
            })
            .collect();
        rows.sort_by_key(|r| r.index);
        rows
    };
    match opts.threads {
        None => Ok(work()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map_err(|e| RomError::Unsupported(format!("thread pool: {e}")))?;
            Ok(pool.install(work))
        }
    }
}

impl AnsatzChoice {
    /// [`run_sweep`] over the chosen built-in family (the Lorentzian families; the others
    /// have no `eps` and are refused).
    pub fn run_sweep(
        &self,
        base: &RomConfig,
        grid: &SweepGrid,
        opts: &SweepOptions,
        cancel: &CancelToken,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<SweepCell>, RomError> {
        match *self {
            AnsatzChoice::Lorentzian { k } => {
                run_sweep(&Lorentzian::new(k)?, base, grid, opts, cancel, progress)
            }
            AnsatzChoice::LorentzianGain => {
                run_sweep(&LorentzianGain, base, grid, opts, cancel, progress)
            }
            _ => Err(RomError::Unsupported(format!(
                "the control map records min eps, but the ansatz's coordinates are ({})",
                self.names().join(", ")
            ))),
        }
    }
}
