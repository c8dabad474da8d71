//! The run: fixed-step splitting through rod-core's split driver
//! ([`rod_core::integrate::split::integrate_split`]), with in-memory samples on the output grid,
//! divergence detection, cancellation and run statistics as its observer — in rod-core's run
//! vocabulary ([`StopReason`], [`Divergence`], [`RunStats`], [`CancelToken`], [`Observe`]),
//! shared with the ROM.

use crate::config::FullModelConfig;
use crate::error::FullError;
use crate::rod::{FullRod, Survey};
use rod_core::integrate::split::{integrate_split, SplitOptions, SplitPoint};
use rod_core::integrate::SplitStepper;
use rod_core::run::{CancelToken, Divergence, Observe, RunStats, StopReason};
use std::ops::ControlFlow;
use std::time::Instant;

/// One output sample of a full-rod run (SI units; the field names of the ROM's samples).
#[derive(Debug, Clone, PartialEq)]
pub struct FullSample {
    /// Time t [s].
    pub t: f64,
    /// Kinetic energy T [J].
    pub kinetic: f64,
    /// Elastic potential V^e [J].
    pub elastic: f64,
    /// Muscle (rigidity) potential V^r(q; u(t)) [J] (Proposition 1).
    pub muscle: f64,
    /// Energy dissipated since t = 0 by damping and drag, `dissipated_damping +
    /// dissipated_drag` [J] (>= 0).
    pub dissipated: f64,
    /// Energy dissipated by linear damping since t = 0 [J].
    pub dissipated_damping: f64,
    /// Energy dissipated by drag since t = 0 [J].
    pub dissipated_drag: f64,
    /// Work of the activation since t = 0, int dV^r/dt dt at fixed q [J].
    pub muscle_work: f64,
    /// Work of the forcing plug-ins since t = 0 (gravity, point loads, user forcings), booked
    /// per kick sub-step as F_ext . int v [J].
    pub external_work: f64,
    /// kappa at the internal node of largest |kappa| [1/m].
    pub peak_kappa: f64,
    /// Arc length of that node [m].
    pub s_peak: f64,
    /// Tip position (x_N, y_N) [m].
    pub tip: [f64; 2],
    /// Curvature kappa_i at the internal nodes i = 1..N-1 [1/m] (arc lengths in
    /// [`FullRun::s_internal`]).
    pub kappa: Vec<f64>,
    /// Node x positions [m] (N + 1, base first).
    pub x: Vec<f64>,
    /// Node y positions [m] (N + 1).
    pub y: Vec<f64>,
}

impl FullSample {
    /// E = T + V^e + V^r [J].
    pub fn energy(&self) -> f64 {
        self.kinetic + self.elastic + self.muscle
    }

    /// Energy-balance residual (E(t) - E(0)) - (W_muscle + W_ext - D) against the first sample
    /// `first` [J]; zero for exact bookkeeping, O(dt^p) for a splitting of order p.
    pub fn balance_residual(&self, first: &FullSample) -> f64 {
        (self.energy() - first.energy())
            - (self.muscle_work - first.muscle_work + self.external_work - first.external_work)
            + (self.dissipated - first.dissipated)
    }
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct FullRun {
    /// Arc lengths of the internal nodes s_i = i dl0 [m] (N - 1), where kappa lives.
    pub s_internal: Vec<f64>,
    /// Voronoi lengths of the internal nodes [m] (N - 1): quadrature weights for the
    /// (mu, eps) projection of the curvature.
    pub weights: Vec<f64>,
    /// Arc lengths of the nodes s_i = i dl0 [m] (N + 1).
    pub s_nodes: Vec<f64>,
    /// Samples on the output grid, t = 0 first; the last one is the last good state. A
    /// sample's `t` is its grid time i x output_interval (the step that reaches it ends within
    /// 1e-9 dt of it, or is cut there), t_end for the last one, the time reached for an
    /// interrupted run's last one.
    pub samples: Vec<FullSample>,
    /// Samples at the configuration's snapshot times reached, each taken exactly there (the
    /// driver lands a step on every snapshot time; `t` is the snapshot time, or the grid time
    /// when it lies on the output grid).
    pub snapshots: Vec<FullSample>,
    /// Why the run stopped (`completed` with detail "reached t_end", `diverged`,
    /// `interrupted` by the [`CancelToken`], or `observer_stop`).
    pub stop: StopReason,
    /// Time of the last sample [s].
    pub t_reached: f64,
    /// Steps taken (including a diverging one), kicks (force evaluations) and the wall time of
    /// the step loop including in-memory sampling [s]; `rejected` and `rhs_evals` are 0.
    pub stats: RunStats,
}

impl FullRun {
    /// For each time in `times`, the index of the sample nearest to it (times outside
    /// [0, t_reached] by more than half a step of the sample grid are skipped).
    pub fn snapshot_indices(&self, times: &[f64]) -> Vec<usize> {
        let mut out = Vec::new();
        if self.samples.is_empty() {
            return out;
        }
        let tol = if self.samples.len() > 1 {
            0.5 * (self.samples[1].t - self.samples[0].t)
        } else {
            0.0
        };
        for &t in times {
            if t < -tol || t > self.t_reached + tol {
                continue;
            }
            let j = self.samples.partition_point(|s| s.t < t);
            let best = [j.saturating_sub(1), j.min(self.samples.len() - 1)]
                .into_iter()
                .min_by(|&a, &b| {
                    (self.samples[a].t - t)
                        .abs()
                        .total_cmp(&(self.samples[b].t - t).abs())
                })
                .unwrap_or(0);
            out.push(best);
        }
        out
    }

    /// Largest peak curvature over the samples [1/m].
    pub fn max_peak_kappa(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.peak_kappa)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Takes a sample of `rod` at time `t` [s] (energies with u(t), the ledger since its start).
pub fn sample(rod: &mut FullRod, t: f64) -> FullSample {
    let survey = rod.survey(t, true);
    sample_from(rod, t, &survey)
}

/// The sample of `rod` at time `t` from its survey at `t` (with energies, the last survey).
fn sample_from(rod: &mut FullRod, t: f64, survey: &Survey) -> FullSample {
    let e = survey.energies;
    let ledger = survey.ledger;
    let dl0 = rod.dl0();
    let kappa = rod.surveyed_curvature().to_vec();
    let (mut peak_kappa, mut s_peak) = (0.0, 0.0);
    let mut best = -1.0;
    for (j, k) in kappa.iter().enumerate() {
        if k.abs() > best {
            best = k.abs();
            peak_kappa = *k;
            s_peak = (j + 1) as f64 * dl0;
        }
    }
    let st = rod.state();
    let n = st.x.len() - 1;
    FullSample {
        t,
        kinetic: e.kinetic,
        elastic: e.elastic,
        muscle: e.muscle,
        dissipated: ledger.dissipated_damping + ledger.dissipated_drag,
        dissipated_damping: ledger.dissipated_damping,
        dissipated_drag: ledger.dissipated_drag,
        muscle_work: ledger.muscle_work,
        external_work: ledger.external_work,
        peak_kappa,
        s_peak,
        tip: [st.x[n], st.y[n]],
        kappa,
        x: st.x.clone(),
        y: st.y.clone(),
    }
}

/// The divergence checks of a survey at time `t` [s]: a non-finite state, then the strain
/// bounds.
fn check(survey: &Survey, config: &FullModelConfig, t: f64) -> Option<Divergence> {
    if !survey.finite {
        return Some(Divergence::NonFinite { t });
    }
    let [st, sh, bd] = survey.extremes;
    let b = &config.bounds;
    let hit = |quantity: &str, value: f64, bound: f64| {
        (value > bound).then(|| Divergence::StrainBound {
            quantity: quantity.to_string(),
            value,
            bound,
            t,
        })
    };
    hit("stretch", st, b.max_stretch)
        .or_else(|| hit("shear", sh, b.max_shear))
        .or_else(|| hit("bend", bd, b.max_bend_angle))
}

/// A landing time of the output grid.
const GRID: u8 = 1;
/// A landing time of a snapshot.
const SNAP: u8 = 2;

/// The times the driver lands on: the output grid i x output_interval (i >= 1, before t_end)
/// merged with the snapshot times in (0, t_end), each with its kinds ([`GRID`], [`SNAP`]); a
/// snapshot time within 1e-9 max(dt, output_interval) of a grid time is that grid time. t_end
/// itself is the driver's last point.
fn landing_times(config: &FullModelConfig) -> (Vec<f64>, Vec<u8>) {
    let (dt, dt_out, t_end) = (config.dt, config.output_interval, config.t_end);
    let tol = 1e-9 * dt.max(dt_out);
    let end = t_end - tol;
    let n = (end / dt_out).floor().max(0.0) as usize;
    let mut land = Vec::with_capacity(n + config.snapshot_times.len());
    let mut kind = Vec::with_capacity(land.capacity());
    let mut snaps = config
        .snapshot_times
        .iter()
        .copied()
        .filter(|&ts| ts > tol && ts < end)
        .peekable();
    let push = |t: f64, k: u8, land: &mut Vec<f64>, kind: &mut Vec<u8>| {
        if let (Some(&last), Some(lk)) = (land.last(), kind.last_mut()) {
            if t <= last + tol {
                *lk |= k;
                return;
            }
        }
        land.push(t);
        kind.push(k);
    };
    for i in 1..=n {
        let tg = i as f64 * dt_out;
        if tg >= end {
            break;
        }
        while let Some(&ts) = snaps.peek() {
            if ts < tg - tol {
                push(ts, SNAP, &mut land, &mut kind);
                snaps.next();
            } else if ts <= tg + tol {
                // On the grid: the grid time stands for it.
                push(tg, GRID | SNAP, &mut land, &mut kind);
                snaps.next();
            } else {
                break;
            }
        }
        push(tg, GRID, &mut land, &mut kind);
    }
    for ts in snaps {
        push(ts, SNAP, &mut land, &mut kind);
    }
    (land, kind)
}

/// Runs `config` from its initial state; see [`simulate_rod`].
///
/// ```
/// use cosserat_full::{simulate, FullModelConfig, FullSample};
/// use rod_core::run::CancelToken;
/// use std::ops::ControlFlow;
/// let cfg = FullModelConfig::bend_propagation().with_t_end(0.002);
/// let mut peak = 0.0f64;
/// let run = simulate(
///     &cfg,
///     &mut |s: &FullSample| {
///         peak = peak.max(s.peak_kappa);
///         ControlFlow::Continue(())
///     },
///     &CancelToken::new(),
/// )
/// .unwrap();
/// assert_eq!(run.stop.id(), "completed");
/// assert_eq!(run.stats.steps, 200);
/// assert!(peak > 100.0);
/// ```
pub fn simulate(
    config: &FullModelConfig,
    observer: &mut (impl Observe<FullSample> + ?Sized),
    cancel: &CancelToken,
) -> Result<FullRun, FullError> {
    let rod = FullRod::new(config)?;
    simulate_rod(rod, config, observer, cancel)
}

/// Runs `rod` (already built, e.g. with a custom curvature, activation or extra forcings) with
/// the stepper, dt, t_end, output interval and bounds of `config`, from t = 0 (the rod's own
/// activation, damping and forcings are used, not those of `config`).
///
/// The steps are those of rod-core's driver [`integrate_split`]: step k runs from k dt to
/// min((k + 1) dt, t_end) (a remainder below 1e-10 dt merged into the last step), and the
/// driver lands on every output time i x `output_interval` and every snapshot time: a step
/// ending within 1e-9 dt of one reaches it, any other step containing one is cut there. So a
/// sample is taken at t = 0, at every grid time (labelled i x output_interval, whatever dt;
/// e.g. dt = 3e-5 with 1 ms samples cuts the steps at the grid) and at t_end, and a snapshot
/// ([`FullRun::snapshots`]) exactly at every snapshot time reached. The state is checked for divergence every `bounds.check_every` steps and before every sample;
/// a divergence stops the run ([`StopReason::Diverged`]), keeping the samples taken so far
/// (the last good one last). The cancellation token is read after every step (one relaxed
/// atomic load); once it is set the run checks the state, takes a last sample and stops with
/// [`StopReason::Interrupted`]. The observer sees every sample, the first included, and may
/// stop the run with `ControlFlow::Break` ([`StopReason::ObserverStop`]).
pub fn simulate_rod(
    mut rod: FullRod,
    config: &FullModelConfig,
    observer: &mut (impl Observe<FullSample> + ?Sized),
    cancel: &CancelToken,
) -> Result<FullRun, FullError> {
    config.validate()?;
    let stepper = config.stepper.splitting();
    let dt = config.dt;
    let dt_out = config.output_interval;
    let check_every = config.bounds.check_every;
    let expected = (config.t_end / dt_out).ceil() as usize + 2;
    let mut samples = Vec::with_capacity(expected.min(1 << 20));
    let (land, kind) = landing_times(config);
    let snap_at = |t: f64| {
        config
            .snapshot_times
            .iter()
            .any(|&ts| (ts - t).abs() <= 1e-9 * dt.max(dt_out))
    };
    let mut snapshots = Vec::new();
    let start = Instant::now();
    let first = sample(&mut rod, 0.0);
    if snap_at(0.0) {
        snapshots.push(first.clone());
    }
    let mut stop = StopReason::Completed;
    let stopped_by_observer = observer.observe(&first).is_break();
    samples.push(first);
    let mut steps = 0usize;
    if stopped_by_observer {
        stop = StopReason::ObserverStop;
    } else {
        let mut next_check = check_every;
        let opts = SplitOptions {
            land_on: &land,
            cancel: Some(cancel),
        };
        let report = integrate_split(
            &stepper,
            &mut rod,
            0.0,
            config.t_end,
            dt,
            &opts,
            &mut |rod: &mut FullRod, p: &SplitPoint| {
                let t = p.t;
                let flags = p.landed.map_or(0, |j| kind[j])
                    | if p.last {
                        GRID | if snap_at(config.t_end) { SNAP } else { 0 }
                    } else {
                        0
                    };
                let due = flags & GRID != 0;
                let snap = flags & SNAP != 0;
                // The grid (or snapshot) time this point stands for.
                let label = if p.last {
                    config.t_end
                } else {
                    p.landed.map_or(t, |j| land[j])
                };
                // A countdown instead of steps % check_every (an integer division per step).
                let checked = p.steps == next_check;
                if checked {
                    next_check += check_every;
                }
                if !(due || snap || p.cancelled || checked) {
                    return ControlFlow::Continue(());
                }
                // One pass for the check and, when a sample is taken, its energies.
                let survey = rod.survey(t, due || snap || p.cancelled);
                if let Some(d) = check(&survey, config, t) {
                    stop = StopReason::Diverged(d);
                    return ControlFlow::Break(());
                }
                if p.cancelled {
                    stop = StopReason::Interrupted;
                    samples.push(sample_from(rod, t, &survey));
                    return ControlFlow::Break(());
                }
                if snap && !due {
                    snapshots.push(sample_from(rod, label, &survey));
                }
                if due {
                    let s = sample_from(rod, label, &survey);
                    if snap {
                        snapshots.push(s.clone());
                    }
                    let flow = observer.observe(&s);
                    samples.push(s);
                    if flow.is_break() {
                        stop = StopReason::ObserverStop;
                        return ControlFlow::Break(());
                    }
                }
                ControlFlow::Continue(())
            },
        )?;
        steps = report.steps;
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let t_reached = samples.last().map_or(0.0, |s| s.t);
    Ok(FullRun {
        s_internal: rod.internal_arc_lengths(),
        weights: rod.voronoi_weights(),
        s_nodes: rod.node_arc_lengths(),
        samples,
        snapshots,
        stop,
        t_reached,
        stats: RunStats {
            steps: steps as u64,
            kicks: (steps * stepper.kicks_per_step()) as u64,
            wall_seconds,
            ..RunStats::default()
        },
    })
}
