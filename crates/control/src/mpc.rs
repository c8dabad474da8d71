//! Model-predictive control of the full rod with the ROM (issue 14, problem 4).
//!
//! The closed loop runs over the scenario's horizon [0, T] in control intervals of length DT
//! (t_i = i DT). At every t_i:
//!
//! 1. **State estimate.** The ROM state (mu, eps, mu', eps') is estimated from the full rod:
//!    (mu, eps) is the projection of the full rod's curvature at t_i (eq. fit-kappa, the
//!    scenario's [`scenario::project`]), the rates the derivative at t_i of the quadratic
//!    through the projections at the last three output samples t_i - 2h, t_i - h, t_i (the
//!    causal 3-point backward difference, uniform spacing h = output interval):
//!
//!    ```text
//!    q'(t_i) ~ (3 q(t_i) - 4 q(t_i - h) + q(t_i - 2 h)) / (2 h),   error  (h^2 / 3) q'''(xi)
//!    ```
//!
//!    (second order; a projection error delta is amplified to at most 4 delta / h). At t = 0
//!    the rod is at rest (q' = 0 exactly); at t_i = h the quadratic through q(0), q(h) with
//!    q'(0) = 0 gives q'(h) = 2 (q(h) - q(0)) / h (also second order).
//! 2. **Re-optimisation.** The controls over the receding window [t_i, t_i + H_i],
//!    H_i = min(H, T - t_i), pwl on K knots uniform over the window (local time
//!    tau = t - t_i), are fitted with [`crate::track::track`] to the target rows inside the
//!    window, on the ROM started from the estimated state ([`RomProblem::set_initial`]). The
//!    residuals keep the whole target's scaling (weights or 1/L0, 1/mean eps of the whole
//!    target), so every window minimises the same objective. A_0 and B_0 are fixed to the
//!    alpha, beta already applied at t_i (the applied history stays continuous; free at
//!    t = 0). Warm start: the previous window's solution shifted by one interval (read at
//!    tau + DT, held past its end), projected onto the window's feasible set. **Real-time
//!    iteration**: `iterations` projected Levenberg-Marquardt iterations per interval (default
//!    1: one Gauss-Newton step on the exact sensitivity Jacobian; the optimiser also evaluates
//!    the Jacobian at the accepted point to report its gradient), not iterated to
//!    convergence.
//! 3. **Application.** The window's controls on [t_i, t_i + DT] (its knots inside the interval
//!    and its value at DT) are appended to the applied history, a pwl `Schedule::Table` in
//!    alpha and beta, and the full rod is run with that history to t_{i+1}. The full-rod API
//!    has no continuation from a state, so each interval re-runs the full rod from t = 0: the
//!    runs are deterministic and the history before t_{i+1} does not change afterwards, so the
//!    re-run reproduces the earlier trajectory exactly (bit for bit; the tests check it) at a
//!    cost of O(n^2 / 2) full-rod intervals for n intervals ([`MpcResult::full_seconds`]).
//!
//! The one-step prediction of the ROM (from the estimate at t_i with the applied interval) is
//! recorded against the full rod's projection at t_{i+1} ([`MpcStep::predicted`],
//! [`MpcStep::actual`]).
//!
//! **Delivery** ([`mpc_deliver`]): the same loop with [`crate::deliver`]'s problem as the
//! window problem, over the shrinking window [t_i, t_f] (the deadline is fixed), with margins
//! on eps_min and s_target, by real-time SQP iterations.

use crate::deliver::{deliver_fixed, sample_times, DeliverOptions, Delivery};
use crate::error::{ControlError, Result};
use crate::family::{Controls, Family, Limits};
use crate::optim::{IterationRecord, LmOptions};
use crate::sensitivity::{Integration, RomProblem};
use crate::target::Target;
use crate::track::{track, TrackOptions, TrackResult};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, StopReason};
use scenario::{ModelRun, RunOptions, Sample, Scenario};
use std::time::Instant;

/// Options of [`mpc`].
#[derive(Debug, Clone, PartialEq)]
pub struct MpcOptions {
    /// Control interval DT [s] (> 0, <= horizon, a multiple of the output interval).
    pub interval: f64,
    /// Receding horizon H [s] (<= the scenario's t_end).
    pub horizon: f64,
    /// Knots K of each window's pwl controls (2 to 40), uniform over the window.
    pub knots: usize,
    /// Levenberg-Marquardt iterations per re-optimisation (1 to 50; 1 = real-time iteration).
    pub iterations: usize,
    /// Smoothness weight lambda_s >= 0 on each window's knots (see [`crate::track`]).
    pub smoothness: f64,
    /// Integrator of the ROM runs.
    pub integration: Integration,
    /// Front speed bound v_max [m/s] and front position bound alpha_max [m] (the horizon field
    /// is replaced by each window's length).
    pub limits: Limits,
}

impl MpcOptions {
    /// Defaults for `sc`: K = 4 knots per window, 1 iteration per interval, no smoothness,
    /// [`Integration::at`]`(1e-6)` (dopri5 with the state's steps, the sensitivities out of
    /// the step control: a real-time Gauss-Newton step needs a Jacobian, not one held to the
    /// state's tolerance; on the docs/control.md study this halves the re-optimisation time
    /// and leaves the tracking errors unchanged to the printed digits), interface.md's
    /// bounds.
    pub fn new(sc: &Scenario, interval: f64, horizon: f64) -> Self {
        Self {
            interval,
            horizon,
            knots: 4,
            iterations: 1,
            smoothness: 0.0,
            integration: Integration::at(1e-6),
            limits: Limits::defaults(sc.rod.length, horizon),
        }
    }

    /// Checks the options against `sc` (bad input names the option: `interval`, `horizon`,
    /// `knots`, `iterations`, `smoothness`).
    pub fn validate(&self, sc: &Scenario) -> Result<()> {
        let (dt, h, t_end) = (self.interval, self.horizon, sc.t_end);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::bad(
                "interval",
                format!("need a finite interval > 0 s, got {dt}"),
            ));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(ControlError::bad(
                "horizon",
                format!("need a finite horizon > 0 s, got {h}"),
            ));
        }
        if dt > h {
            return Err(ControlError::bad(
                "interval",
                format!("the interval {dt} s is longer than the horizon {h} s"),
            ));
        }
        if h > t_end * (1.0 + 1e-12) {
            return Err(ControlError::bad(
                "horizon",
                format!("the horizon {h} s is past the scenario's t_end = {t_end} s"),
            ));
        }
        let h_out = sc.output_interval;
        let m = (dt / h_out).round();
        if m < 1.0 || (dt - m * h_out).abs() > 1e-9 * h_out {
            return Err(ControlError::bad(
                "interval",
                format!("the interval {dt} s must be a multiple of the output interval {h_out} s"),
            ));
        }
        if !(2..=40).contains(&self.knots) {
            return Err(ControlError::bad(
                "knots",
                format!("need 2 to 40 knots, got {}", self.knots),
            ));
        }
        if !(1..=50).contains(&self.iterations) {
            return Err(ControlError::bad(
                "iterations",
                format!("need 1 to 50 iterations, got {}", self.iterations),
            ));
        }
        if !(self.smoothness.is_finite() && self.smoothness >= 0.0) {
            return Err(ControlError::bad(
                "smoothness",
                format!("must be finite and >= 0, got {}", self.smoothness),
            ));
        }
        self.limits.validate()
    }
}

/// The estimated ROM state at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateEstimate {
    /// Time [s].
    pub t: f64,
    /// (mu [m], eps [1/m]): the full rod's projection.
    pub q: [f64; 2],
    /// (mu' [m/s], eps' [1/(m s)]): the causal difference of the module docs.
    pub qd: [f64; 2],
}

/// The state estimate at time `t` [s] from the output samples of a full-rod run on the uniform
/// output grid of spacing `h` [s] (see the module docs): the sample at `t` (within 1e-9 h)
/// and the two before it. The grid spacing is used, not the samples' time labels (a run's
/// last sample is labelled with its t_end, which may differ from the grid time by an ulp).
pub fn estimate_state(samples: &[Sample], t: f64, h: f64) -> Result<StateEstimate> {
    if !(h.is_finite() && h > 0.0) {
        return Err(ControlError::bad(
            "output_interval",
            format!("need a spacing > 0 s, got {h}"),
        ));
    }
    let i = samples.partition_point(|s| s.t < t - 1e-9 * h);
    let Some(s2) = samples.get(i).filter(|s| (s.t - t).abs() <= 1e-9 * h) else {
        return Err(ControlError::Failed(format!(
            "no full-rod sample at t = {t} s"
        )));
    };
    let q2 = [s2.mu, s2.eps];
    let qd = match i {
        0 => [0.0, 0.0],
        1 => {
            let s1 = &samples[0];
            [2.0 * (s2.mu - s1.mu) / h, 2.0 * (s2.eps - s1.eps) / h]
        }
        _ => {
            let (s0, s1) = (&samples[i - 2], &samples[i - 1]);
            [
                (3.0 * s2.mu - 4.0 * s1.mu + s0.mu) / (2.0 * h),
                (3.0 * s2.eps - 4.0 * s1.eps + s0.eps) / (2.0 * h),
            ]
        }
    };
    if q2.iter().chain(&qd).any(|v| !v.is_finite()) {
        return Err(ControlError::Failed(format!(
            "the full rod's projection at t = {t} s is not finite (mu {}, eps {})",
            q2[0], q2[1]
        )));
    }
    Ok(StateEstimate { t, q: q2, qd })
}

/// One control interval of the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcStep {
    /// Interval index i.
    pub index: usize,
    /// Its start t_i [s].
    pub t: f64,
    /// Its end t_{i+1} [s].
    pub t_next: f64,
    /// The window length H_i [s].
    pub window: f64,
    /// The state estimate at t_i.
    pub estimate: StateEstimate,
    /// Target rows inside the window (0: nothing to track, the warm start is applied).
    pub target_rows: usize,
    /// The window's objective 1/2 |r|^2 after the re-optimisation (dimensionless).
    pub objective: f64,
    /// Its scaled projected gradient there.
    pub gradient_norm: f64,
    /// The window's largest scaled constraint violation (delivery; 0 when tracking).
    pub constraint_violation: f64,
    /// Scaled length of the last accepted step (0: none).
    pub step: f64,
    /// Levenberg-Marquardt iterations done.
    pub lm_iterations: usize,
    /// The optimiser's reason for stopping (`max iterations` is the real-time iteration's
    /// normal end).
    pub reason: String,
    /// Wall time of the re-optimisation [s].
    pub reopt_seconds: f64,
    /// Wall time of the full-rod run to t_{i+1} (from t = 0) [s].
    pub full_seconds: f64,
    /// alpha [m] and beta [-] applied at t_{i+1}.
    pub applied_end: [f64; 2],
    /// The ROM's (mu [m], eps [1/m]) at t_{i+1} from the estimate with the applied interval.
    pub predicted: [f64; 2],
    /// The full rod's projected (mu [m], eps [1/m]) at t_{i+1}.
    pub actual: [f64; 2],
}

impl MpcStep {
    /// The row of `iterations.csv` for this interval (iteration = interval index).
    pub fn record(&self) -> IterationRecord {
        IterationRecord {
            iteration: self.index,
            objective: self.objective,
            gradient_norm: self.gradient_norm,
            constraint_violation: self.constraint_violation,
            step: self.step,
        }
    }
}

/// The result of [`mpc`].
#[derive(Debug, Clone)]
pub struct MpcResult {
    /// The applied history: pwl alpha [m], beta [-] through the applied points.
    pub applied: Controls,
    /// Every interval done.
    pub steps: Vec<MpcStep>,
    /// The closed loop: the full rod run with the applied history (to the last t_{i+1}).
    pub full: ModelRun,
    /// Whether every interval was done with a completed full-rod run and a re-optimisation
    /// whose model could be run.
    pub completed: bool,
    /// `completed`, or why not.
    pub reason: String,
    /// Wall time of the whole closed loop [s].
    pub wall_seconds: f64,
    /// Sum of the re-optimisations' wall times [s].
    pub reopt_seconds: f64,
    /// Sum of the full-rod runs' wall times [s].
    pub full_seconds: f64,
}

/// The full rod of `sc` run to `t_end` [s] with the control `c`.
pub fn run_full_with(
    sc: &Scenario,
    c: &Controls,
    t_end: f64,
    opts: &RunOptions,
) -> Result<ModelRun> {
    let mut s = sc.clone();
    if t_end < s.t_end {
        s.set_t_end(t_end)?;
    }
    s.activation = Some(c.wave()?);
    Ok(scenario::run_full(&s, opts)?)
}

/// The rows of `target` in (t0, t0 + h] in local time t - t0, weighted by the whole target's
/// factors `c_mu`, `c_eps` (weights c^2).
fn window_target(target: &Target, c_mu: &[f64], c_eps: &[f64], t0: f64, h: f64) -> Option<Target> {
    let eps_t = 1e-9 * h;
    let idx: Vec<usize> = (0..target.t.len())
        .filter(|&k| target.t[k] > t0 + eps_t && target.t[k] <= t0 + h + eps_t)
        .collect();
    if idx.is_empty() {
        return None;
    }
    Some(Target {
        t: idx.iter().map(|&k| (target.t[k] - t0).min(h)).collect(),
        mu: idx.iter().map(|&k| target.mu[k]).collect(),
        eps: idx.iter().map(|&k| target.eps[k]).collect(),
        w_mu: Some(idx.iter().map(|&k| c_mu[k] * c_mu[k]).collect()),
        w_eps: Some(idx.iter().map(|&k| c_eps[k] * c_eps[k]).collect()),
    })
}

/// Runs the closed loop of the module docs on `sc` over [0, t_end] towards `target`, starting
/// the first window from `initial` (a control over [0, t_end] in global time, e.g. the
/// scenario's wave or the open loop's controls); `on_step` sees every interval (progress
/// lines). A cancelled token ends the loop after the current interval (`completed = false`).
pub fn mpc(
    sc: &Scenario,
    target: &Target,
    initial: &Controls,
    opts: &MpcOptions,
    cancel: &CancelToken,
    on_step: &mut dyn FnMut(&MpcStep),
) -> Result<MpcResult> {
    opts.validate(sc)?;
    target.validate(sc.t_end)?;
    let (c_mu, c_eps) = target.factors(sc.rod.length);
    let mut reopt = |w: Window<'_>| -> Result<WindowFit> {
        let Some(wt) = window_target(target, &c_mu, &c_eps, w.t, w.length) else {
            return Ok(WindowFit::unchanged(
                w.guess,
                "no target rows in the window",
            ));
        };
        let topts = TrackOptions {
            smoothness: opts.smoothness,
            integration: opts.integration,
            lm: LmOptions {
                max_iter: opts.iterations,
                ..LmOptions::default()
            },
            limits: w.limits,
            fixed: w.fixed,
        };
        let res = track(w.prob, &wt, &w.guess, w.length, &topts, &mut |_| {})?;
        let last = res.lm.history.last().copied();
        Ok(WindowFit {
            failed: res.lm.reason.starts_with("model failed"),
            controls: res.controls,
            objective: res.lm.objective,
            gradient_norm: last.map_or(f64::NAN, |r| r.gradient_norm),
            violation: 0.0,
            step: last.map_or(0.0, |r| r.step),
            iterations: res.lm.iterations,
            reason: res.lm.reason,
            rows: wt.t.len(),
        })
    };
    closed_loop(sc, initial, opts, cancel, on_step, &mut reopt)
}

/// One window's re-optimisation problem, as [`closed_loop`] hands it to the optimiser.
struct Window<'a> {
    /// The ROM, started from the state estimate.
    prob: &'a RomProblem<Lorentzian, 2>,
    /// Window start t_i [s] (global time).
    t: f64,
    /// Window length H_i [s].
    length: f64,
    /// The warm start (pwl over the window in local time, feasible).
    guess: Controls,
    /// The window's bounds.
    limits: Limits,
    /// The fixed variables (A_0, B_0 after the first interval).
    fixed: Vec<(usize, f64)>,
}

/// What a window's re-optimisation returns.
struct WindowFit {
    controls: Controls,
    objective: f64,
    gradient_norm: f64,
    violation: f64,
    step: f64,
    iterations: usize,
    reason: String,
    /// Target rows or path samples of the window.
    rows: usize,
    /// The model could not be run at the start point.
    failed: bool,
}

impl WindowFit {
    fn unchanged(guess: Controls, reason: &str) -> Self {
        Self {
            controls: guess,
            objective: 0.0,
            gradient_norm: 0.0,
            violation: 0.0,
            step: 0.0,
            iterations: 0,
            reason: reason.into(),
            rows: 0,
            failed: false,
        }
    }
}

/// The closed loop of the module docs, with `reopt` the window's re-optimisation.
fn closed_loop(
    sc: &Scenario,
    initial: &Controls,
    opts: &MpcOptions,
    cancel: &CancelToken,
    on_step: &mut dyn FnMut(&MpcStep),
    reopt: &mut dyn FnMut(Window<'_>) -> Result<WindowFit>,
) -> Result<MpcResult> {
    opts.validate(sc)?;
    initial.validate()?;
    let start = Instant::now();
    let (t_end, dt) = (sc.t_end, opts.interval);
    let mut prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?)?;
    prob.set_cancel(Some(cancel.clone()));
    let ropts = RunOptions::with_cancel(cancel.clone());
    let n_int = ((t_end / dt) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let h_out = sc.output_interval;
    let m = (dt / h_out).round() as usize;
    // The full rod's step: a run ending at N dt (computed as the driver computes its step
    // ends, 0 + N dt) takes exactly the steps the longer runs take up to there.
    let dt_full = {
        let mut s0 = sc.clone();
        s0.activation = Some(initial.wave()?);
        s0.full_config()?.dt
    };
    let on_steps = |t: f64| {
        let n = (t / dt_full).round();
        if (t - n * dt_full).abs() <= 1e-9 * dt_full {
            n * dt_full
        } else {
            t
        }
    };
    let k = opts.knots;
    // The applied history (t, alpha, beta) and the last window (controls, start).
    let (mut ht, mut ha, mut hb) = (Vec::new(), Vec::new(), Vec::new());
    let mut prev: Option<(Controls, f64)> = None;
    let mut full: Option<ModelRun> = None;
    let mut steps = Vec::new();
    let (mut completed, mut reason) = (true, "completed".to_string());
    let (mut reopt_total, mut full_total) = (0.0, 0.0);
    for i in 0..n_int {
        if cancel.is_cancelled() {
            (completed, reason) = (false, "interrupted".into());
            break;
        }
        // On the output grid exactly as the full-rod driver labels it (j x output interval),
        // so that a run ending at t_next ends with the step the longer runs take there.
        let t_i = (i * m) as f64 * h_out;
        let t_next = if i + 1 == n_int {
            t_end
        } else {
            ((i + 1) * m) as f64 * h_out
        };
        let dt_i = t_next - t_i;
        // (a) the state estimate.
        let est = match &full {
            None => {
                let (q, qd) = prob.initial();
                StateEstimate { t: 0.0, q, qd }
            }
            Some(run) => estimate_state(&run.samples, t_i, sc.output_interval)?,
        };
        prob.set_initial(est.q, est.qd)?;
        // (b) the window, its warm start and the re-optimisation.
        let h_i = opts.horizon.min(t_end - t_i);
        let family = Family::pwl_uniform(k, h_i)?;
        let limits = Limits {
            horizon: h_i,
            ..opts.limits
        };
        let knots = match &family {
            Family::Pwl { knots } => knots.clone(),
            _ => unreachable!("pwl_uniform gives the pwl family"),
        };
        let read = |tau: f64| -> [f64; 4] {
            match &prev {
                Some((c, t0)) => c.inputs(t_i - t0 + tau),
                None => initial.inputs(t_i + tau),
            }
        };
        let mut p: Vec<f64> = knots.iter().map(|&tau| read(tau)[0]).collect();
        p.extend(knots.iter().map(|&tau| read(tau)[2].clamp(0.0, 1.0)));
        let mut fixed = Vec::new();
        if i > 0 {
            p[0] = *ha.last().unwrap_or(&p[0]);
            p[k] = *hb.last().unwrap_or(&p[k]);
            fixed = vec![(0, p[0]), (k, p[k])];
        }
        let mut guess = Controls {
            family,
            p,
            steepness: initial.steepness,
        };
        let mut set = guess.feasible_set(&limits);
        for &(j, v) in &fixed {
            set.fix(j, v);
        }
        guess = guess.with_z(&set.project(&guess.to_z()));
        let t_opt = Instant::now();
        let fit = reopt(Window {
            prob: &prob,
            t: t_i,
            length: h_i,
            guess,
            limits,
            fixed,
        })?;
        if fit.failed {
            (completed, reason) = (false, format!("interval {i} (t = {t_i} s): {}", fit.reason));
        }
        let wc = fit.controls.clone();
        let reopt_seconds = t_opt.elapsed().as_secs_f64();
        reopt_total += reopt_seconds;
        // (c) the first interval into the applied history.
        let at = |tau: f64| {
            let w = wc.inputs(tau);
            (w[0], w[2].clamp(0.0, 1.0))
        };
        if i == 0 {
            let (a, b) = at(0.0);
            (ht, ha, hb) = (vec![0.0], vec![a], vec![b]);
        }
        for &tau in knots
            .iter()
            .filter(|&&tau| tau > 1e-9 * dt_i && tau < dt_i * (1.0 - 1e-9))
        {
            let (a, b) = at(tau);
            ht.push(t_i + tau);
            ha.push(a);
            hb.push(b);
        }
        let (a_end, b_end) = at(dt_i);
        ht.push(t_next);
        ha.push(a_end);
        hb.push(b_end);
        let pred = prob.run(&wc, &[dt_i], dt_i, false, &opts.integration)?;
        let predicted = [pred.y_at(0, 0), pred.y_at(0, 1)];
        let applied = applied_controls(&ht, &ha, &hb, initial.steepness)?;
        let t_full = Instant::now();
        let t_run = if i + 1 == n_int {
            t_end
        } else {
            on_steps(t_next)
        };
        let run = run_full_with(sc, &applied, t_run, &ropts)?;
        let full_seconds = t_full.elapsed().as_secs_f64();
        full_total += full_seconds;
        let actual = run.samples.last().map_or([f64::NAN; 2], |s| [s.mu, s.eps]);
        let st = MpcStep {
            index: i,
            t: t_i,
            t_next,
            window: h_i,
            estimate: est,
            target_rows: fit.rows,
            objective: fit.objective,
            gradient_norm: fit.gradient_norm,
            constraint_violation: fit.violation,
            step: fit.step,
            lm_iterations: fit.iterations,
            reason: fit.reason,
            reopt_seconds,
            full_seconds,
            applied_end: [a_end, b_end],
            predicted,
            actual,
        };
        on_step(&st);
        steps.push(st);
        let run_ok = run.stop == StopReason::Completed && actual.iter().all(|v| v.is_finite());
        if !run_ok && completed {
            (completed, reason) = (
                false,
                format!(
                    "interval {i}: the full rod run to {t_next} s ended: {} (projection {:?})",
                    run.stop.detail(),
                    actual
                ),
            );
        }
        full = Some(run);
        prev = Some((wc, t_i));
        if !completed {
            break;
        }
    }
    let applied = applied_controls(&ht, &ha, &hb, initial.steepness)?;
    let full = match full {
        Some(f) => f,
        None => run_full_with(sc, &applied, dt.min(t_end), &ropts)?,
    };
    Ok(MpcResult {
        applied,
        steps,
        full,
        completed,
        reason,
        wall_seconds: start.elapsed().as_secs_f64(),
        reopt_seconds: reopt_total,
        full_seconds: full_total,
    })
}

/// The applied history as a pwl control (one knot a point).
fn applied_controls(t: &[f64], a: &[f64], b: &[f64], steepness: f64) -> Result<Controls> {
    let mut p = a.to_vec();
    p.extend_from_slice(b);
    let mut c = Controls::new(Family::Pwl { knots: t.to_vec() }, p)?;
    c.steepness = steepness;
    Ok(c)
}

/// The open loop of the comparison: [`track`] over the whole horizon [0, t_end] of `sc` on the
/// ROM from `initial`, and those controls played on the full rod.
pub fn open_loop(
    sc: &Scenario,
    target: &Target,
    initial: &Controls,
    opts: &TrackOptions,
    cancel: &CancelToken,
    on_iter: &mut dyn FnMut(&IterationRecord),
) -> Result<(TrackResult, ModelRun)> {
    let mut prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?)?;
    prob.set_cancel(Some(cancel.clone()));
    let res = track(&prob, target, initial, sc.t_end, opts, on_iter)?;
    let full = run_full_with(
        sc,
        &res.controls,
        sc.t_end,
        &RunOptions::with_cancel(cancel.clone()),
    )?;
    Ok((res, full))
}

/// Settings of the delivery MPC ([`mpc_deliver`]) beyond [`MpcOptions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeliverMpcOptions {
    /// The delivery: the bend at s_target by t_final with eps >= eps_min at every output
    /// sample. t_final is the closed loop's horizon.
    pub delivery: Delivery,
    /// Added to eps_min in every window [1/m] (>= 0): the ROM-vs-full-rod gap the feedback
    /// does not see within an interval.
    pub eps_margin: f64,
    /// Added to s_target in every window [m] (>= 0; the sum is capped at L0).
    pub mu_margin: f64,
}

/// Model-predictive control of a delivery (module docs, with the window problem of
/// [`crate::deliver`] in place of tracking): at every t_i the delivery is re-solved over the
/// **shrinking** window [t_i, t_final] (`opts.horizon` is not used: the deadline is fixed) on
/// the ROM started from the state estimate, with eps_min + `eps_margin` at every output sample
/// after t_i and mu(t_final) >= s_target + `mu_margin`, A_0 and B_0 fixed to the applied
/// alpha, beta (continuity), warm-started from the previous window shifted by one interval,
/// by at most `opts.iterations` iterations of the SQP method (real-time iteration with 1), at
/// `opts.integration`. `initial` (global time over [0, t_final]) starts the first window; a
/// delivery optimum from [`crate::deliver`] (the plan) is the natural one. The loop runs the
/// full rod of `sc` with its horizon set to t_final. Each step's `objective` is the window's
/// effort [m s], `gradient_norm` its KKT measure, `constraint_violation` its largest scaled
/// violation, `target_rows` its path samples. Errors: bad options (naming `eps_margin`,
/// `mu_margin`, or those of [`MpcOptions::validate`]), a horizon past the scenario layer's
/// limits.
pub fn mpc_deliver(
    sc: &Scenario,
    initial: &Controls,
    opts: &MpcOptions,
    dm: &DeliverMpcOptions,
    cancel: &CancelToken,
    on_step: &mut dyn FnMut(&MpcStep),
) -> Result<MpcResult> {
    let length = sc.rod.length;
    let d = Delivery::new(
        dm.delivery.s_target,
        dm.delivery.t_final,
        dm.delivery.eps_min,
        length,
        sc.initial.eps0,
    )?;
    for (name, v) in [("eps_margin", dm.eps_margin), ("mu_margin", dm.mu_margin)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ControlError::bad(
                name,
                format!("must be finite and >= 0, got {v}"),
            ));
        }
    }
    let mut sc = sc.clone();
    sc.set_t_end(d.t_final)?;
    let opts = MpcOptions {
        horizon: d.t_final,
        ..opts.clone()
    };
    let h_out = sc.output_interval;
    let mut reopt = |w: Window<'_>| -> Result<WindowFit> {
        let wd = Delivery {
            s_target: (d.s_target + dm.mu_margin).min(length),
            t_final: w.length,
            eps_min: d.eps_min + dm.eps_margin,
        };
        let mut dopts = DeliverOptions::defaults(length, w.length, h_out);
        dopts.integration = opts.integration;
        dopts.max_iter = opts.iterations;
        dopts.limits = w.limits;
        dopts.path_at_start = false;
        let res = deliver_fixed(w.prob, &wd, &w.guess, &dopts, &w.fixed, &mut |_| {})?;
        Ok(WindowFit {
            failed: res.reason.starts_with("model failed"),
            objective: res.effort,
            gradient_norm: res.kkt,
            violation: res.violation,
            step: res.history.last().map_or(0.0, |r| r.step),
            iterations: res.iterations,
            rows: sample_times(w.length, h_out).len().saturating_sub(1),
            reason: res.reason,
            controls: res.controls,
        })
    };
    closed_loop(&sc, initial, &opts, cancel, on_step, &mut reopt)
}
