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

use crate::error::{ControlError, Result};
use crate::family::{Controls, Family, Limits};
use crate::optim::{IterationRecord, LmOptions};
use crate::sensitivity::{Integration, RomProblem};
use crate::target::Target;
use crate::track::{track, TrackOptions, TrackResult};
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
            constraint_violation: 0.0,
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
    initial.validate()?;
    let start = Instant::now();
    let (length, t_end, dt) = (sc.rod.length, sc.t_end, opts.interval);
    let (c_mu, c_eps) = target.factors(length);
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
        let wt = window_target(target, &c_mu, &c_eps, t_i, h_i);
        let (wc, objective, gnorm, step, lm_iters, why) = match &wt {
            Some(wt) => {
                let topts = TrackOptions {
                    smoothness: opts.smoothness,
                    integration: opts.integration,
                    lm: LmOptions {
                        max_iter: opts.iterations,
                        ..LmOptions::default()
                    },
                    limits,
                    fixed,
                };
                let res = track(&prob, wt, &guess, h_i, &topts, &mut |_| {})?;
                let last = res.lm.history.last().copied();
                if res.lm.reason.starts_with("model failed") {
                    (completed, reason) = (
                        false,
                        format!("interval {i} (t = {t_i} s): {}", res.lm.reason),
                    );
                }
                (
                    res.controls,
                    res.lm.objective,
                    last.map_or(f64::NAN, |r| r.gradient_norm),
                    last.map_or(0.0, |r| r.step),
                    res.lm.iterations,
                    res.lm.reason,
                )
            }
            None => (
                guess,
                0.0,
                0.0,
                0.0,
                0,
                "no target rows in the window".into(),
            ),
        };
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
            target_rows: wt.as_ref().map_or(0, |w| w.t.len()),
            objective,
            gradient_norm: gnorm,
            step,
            lm_iterations: lm_iters,
            reason: why,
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
