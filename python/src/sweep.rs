//! `sweep`: the ROM's control map min eps over (v0/L0, beta0) (paper Fig. 6).

use crate::errors::{input_error, scenario_err};
use crate::interrupt::run_interruptible;
use crate::scenario::scenario_arg;
use bendprop::rod_core::run::CancelToken;
use bendprop::scenario::sweep::{Cell, Grid, SweepMap, SweepSpec};
use bendprop::scenario::write::Staging;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

fn grid(py: Python<'_>, name: &str, g: (f64, f64, i64)) -> PyResult<Grid> {
    if g.2 < 1 {
        return Err(input_error(
            py,
            name,
            format!("N must be at least 1, got {}", g.2),
        ));
    }
    let text = format!("{:?}:{:?}:{}", g.0, g.1, g.2);
    text.parse::<Grid>().map_err(|e| input_error(py, name, e))
}

/// Cells per shard of [`sharded`].
const CELLS_PER_SHARD: usize = 256;

/// The map as consecutive shards (K/N, N = cells / [`CELLS_PER_SHARD`] rounded up), the
/// cancellation token checked between them, merged in index order. A cancelled sweep still
/// sets up every remaining cell of the running call before it returns (a fraction of a
/// millisecond each), so one call over a large map would keep Ctrl-C waiting for seconds; the
/// shards bound that wait. Every cell's result is the same whatever the shard
/// (interface.md), so the merged map equals the unsharded one, row for row.
fn sharded(
    sc: &bendprop::scenario::Scenario,
    spec: &SweepSpec,
    cancel: &CancelToken,
) -> bendprop::scenario::error::Result<SweepMap> {
    let total = spec.v0.n * spec.beta0.n;
    let n = total.div_ceil(CELLS_PER_SHARD).max(1);
    let t0 = std::time::Instant::now();
    let mut cells: Vec<(usize, Cell)> = Vec::with_capacity(total);
    for k in 0..n {
        if cancel.is_cancelled() {
            break;
        }
        let part = SweepSpec {
            shard: (k, n),
            ..spec.clone()
        };
        let m = bendprop::scenario::sweep::sweep(sc, &part, cancel, &|_, _| {})?;
        cells.extend(m.cells.into_iter().enumerate().map(|(j, c)| (k + j * n, c)));
    }
    cells.sort_by_key(|(i, _)| *i);
    Ok(SweepMap {
        scenario: sc.clone(),
        spec: spec.clone(),
        cells: cells.into_iter().map(|(_, c)| c).collect(),
        wall_seconds: t0.elapsed().as_secs_f64(),
        interrupted: cancel.is_cancelled(),
    })
}

/// The map; see `bendprop.sweep`.
#[pyfunction]
#[pyo3(signature = (scenario, v0 = (0.1, 2.0, 20), beta0 = (0.0, 1.0, 21), t_end = None, jobs = None, out = None, figures = false, eps_bend = 57.0))]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    v0: (f64, f64, i64),
    beta0: (f64, f64, i64),
    t_end: Option<f64>,
    jobs: Option<usize>,
    out: Option<PathBuf>,
    figures: bool,
    eps_bend: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = scenario_arg(py, scenario)?;
    let spec = SweepSpec {
        v0: grid(py, "v0", v0)?,
        beta0: grid(py, "beta0", beta0)?,
        t_end,
        shard: (0, 1),
        jobs,
    };
    if !(eps_bend.is_finite() && eps_bend > 0.0) {
        return Err(input_error(
            py,
            "eps_bend",
            format!("must be finite and > 0, got {eps_bend}"),
        ));
    }
    let cancel = CancelToken::new();
    let c2 = cancel.clone();
    let map = run_interruptible(py, &cancel, || sharded(&sc, &spec, &c2))?
        .map_err(|e| scenario_err(py, e, false))?;
    if let Some(dir) = out {
        py.detach(|| -> bendprop::scenario::error::Result<()> {
            let staging = Staging::begin(&dir)?;
            map.write(staging.path(), eps_bend, figures, false)?;
            staging.commit()
        })
        .map_err(|e| scenario_err(py, e, false))?;
    }
    let (nv, nb) = (spec.v0.n, spec.beta0.n);
    let d = PyDict::new(py);
    d.set_item("v0_over_L0", PyArray1::from_vec(py, spec.v0.values()))?;
    d.set_item("beta0", PyArray1::from_vec(py, spec.beta0.values()))?;
    let two_d = |v: Vec<f64>| PyArray1::from_vec(py, v).reshape([nv, nb]);
    d.set_item(
        "min_eps",
        two_d(map.cells.iter().map(|c| c.min_eps).collect())?,
    )?;
    d.set_item(
        "t_reached",
        two_d(map.cells.iter().map(|c| c.t_reached).collect())?,
    )?;
    let names = |f: &dyn Fn(&Cell) -> String| -> Vec<Vec<String>> {
        map.cells
            .chunks(nb)
            .map(|r| r.iter().map(f).collect())
            .collect()
    };
    d.set_item("stop_reason", names(&|c| c.stop_reason.clone()))?;
    d.set_item("stop_detail", names(&|c| c.stop_detail.clone()))?;
    d.set_item("wall_seconds", map.wall_seconds)?;
    Ok(d)
}
