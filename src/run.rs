//! Model-agnostic run results (what the writers and figures consume) and the adapters from the
//! scenario schema to each model crate.

use crate::scenario::Scenario;
use std::sync::atomic::{AtomicBool, Ordering};

/// One output sample (one row of states.csv).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Bend centre mu [m] (ROM coordinate, or projection of the full model).
    pub mu: f64,
    /// Bend sharpness eps [1/m].
    pub eps: f64,
    /// Largest curvature along the arm [1/m].
    pub peak_kappa: f64,
    /// Its arc length [m].
    pub s_peak: f64,
    /// Tip x [m].
    pub tip_x: f64,
    /// Tip y [m].
    pub tip_y: f64,
    /// Kinetic energy [J].
    pub kinetic: f64,
    /// Elastic potential V^e [J].
    pub elastic: f64,
    /// Rigidity potential V^r [J].
    pub muscle: f64,
    /// Cumulative dissipated energy [J].
    pub dissipated: f64,
    /// Cumulative muscle work [J].
    pub muscle_work: f64,
}

/// A curvature and shape snapshot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    /// Time [s].
    pub t: f64,
    /// Arc lengths of the curvature samples [m].
    pub s_kappa: Vec<f64>,
    /// Curvature [1/m].
    pub kappa: Vec<f64>,
    /// Arc lengths of the shape samples [m].
    pub s_shape: Vec<f64>,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
}

/// Why a run stopped (interface.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// Reached t_end.
    Completed,
    /// ROM: det M(q) fell below its threshold (the paper's natural end).
    MassMatrixSingular,
    /// Non-finite state, strain bound, eps <= 0 or step-size floor.
    Diverged,
    /// Ctrl-C.
    Interrupted,
}

impl Stop {
    /// The interface.md id.
    pub fn id(self) -> &'static str {
        match self {
            Stop::Completed => "completed",
            Stop::MassMatrixSingular => "mass_matrix_singular",
            Stop::Diverged => "diverged",
            Stop::Interrupted => "interrupted",
        }
    }

    /// Process exit code of a run that stopped this way.
    pub fn exit_code(self) -> i32 {
        match self {
            Stop::Completed | Stop::MassMatrixSingular => crate::error::EXIT_OK,
            Stop::Diverged => crate::error::EXIT_RUN,
            Stop::Interrupted => crate::error::EXIT_INTERRUPTED,
        }
    }

    /// Severity rank for combining several runs (larger is worse).
    pub fn rank(self) -> u8 {
        match self {
            Stop::Completed | Stop::MassMatrixSingular => 0,
            Stop::Diverged => 1,
            Stop::Interrupted => 2,
        }
    }
}

/// A finished (or stopped) run of one model.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// `full` or `rom`.
    pub model: &'static str,
    /// Scenario name.
    pub scenario: String,
    /// Requested horizon [s].
    pub t_end: f64,
    /// Time reached [s].
    pub t_reached: f64,
    /// Output samples.
    pub samples: Vec<Sample>,
    /// Snapshots at the scenario's snapshot times (those reached).
    pub snapshots: Vec<Snapshot>,
    /// Why it stopped.
    pub stop: Stop,
    /// Details of the stop.
    pub stop_detail: String,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Integration loop wall time [s].
    pub wall_seconds: f64,
    /// (mu, eps) projection time of the full model [s].
    pub projection_seconds: f64,
    /// Model-specific extra summary entries.
    pub extra: Vec<(String, serde_json::Value)>,
}

/// The Ctrl-C flag: set by the handler, polled by the model run loops.
pub fn interrupt_flag() -> &'static AtomicBool {
    static FLAG: AtomicBool = AtomicBool::new(false);
    &FLAG
}

/// Installs the Ctrl-C handler once (later calls are no-ops).
pub fn install_interrupt_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            interrupt_flag().store(true, Ordering::SeqCst);
        });
    });
}

/// Whether Ctrl-C was pressed.
pub fn interrupted() -> bool {
    interrupt_flag().load(Ordering::SeqCst)
}

/// Index of the sample nearest to each snapshot time, for times not beyond the last sample
/// (by more than half an output interval).
pub fn snapshot_indices(times: &[f64], sample_t: &[f64], interval: f64) -> Vec<(f64, usize)> {
    let mut out = Vec::new();
    if sample_t.is_empty() {
        return out;
    }
    let last = *sample_t.last().unwrap_or(&0.0);
    for &ts in times {
        if ts > last + 0.5 * interval {
            break;
        }
        let i = sample_t.partition_point(|&x| x < ts);
        let j = if i == 0 {
            0
        } else if i >= sample_t.len() {
            sample_t.len() - 1
        } else if (sample_t[i] - ts).abs() < (ts - sample_t[i - 1]).abs() {
            i
        } else {
            i - 1
        };
        out.push((ts, j));
    }
    out
}

/// The ROM's snapshot of (mu, eps): curvature phi(s; mu, eps) and the inextensible centreline,
/// on `n + 1` uniform points of [0, L0].
pub fn ansatz_snapshot(sc: &Scenario, t: f64, mu: f64, eps: f64, n: usize) -> Snapshot {
    let l0 = sc.rod.length;
    let k = sc.initial.k;
    let s: Vec<f64> = (0..=n).map(|i| l0 * i as f64 / n as f64).collect();
    let phi = |x: f64| k * eps / (1.0 + (eps * (x - mu)).powi(2));
    let kappa: Vec<f64> = s.iter().map(|&x| phi(x)).collect();
    let ang = move |x: f64| k * ((eps * (x - mu)).atan() - (eps * (0.0 - mu)).atan());
    let (x, y) = match rod_core::kinematics::centreline_from_curvature(
        phi,
        Some(&ang),
        sc.initial.theta0,
        &s,
    ) {
        Ok(c) => (c.x, c.y),
        Err(_) => (vec![f64::NAN; s.len()], vec![f64::NAN; s.len()]),
    };
    Snapshot {
        t,
        s_kappa: s.clone(),
        kappa,
        s_shape: s,
        x,
        y,
    }
}
