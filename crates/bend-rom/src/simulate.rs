//! A whole ROM run: ansatz + configuration -> model -> integrator -> output samples delivered
//! to an observer as they are computed, and a typed stop in rod-core's run vocabulary.
//!
//! ```no_run
//! use bend_rom::{simulate, RomConfig, RomSample};
//! use rod_core::ansatz::LorentzianGain;
//! use rod_core::run::CancelToken;
//! use std::ops::ControlFlow;
//!
//! // The Lorentzian with its gain as a third coordinate, q = (mu, eps, k).
//! let mut cfg = RomConfig::paper_bend_propagation();
//! cfg.q0 = vec![0.04, 100.0, 1.2];
//! cfg.qdot0 = vec![];
//! // Stop as soon as the bend has flattened below eps = 40 1/m.
//! let mut flat = |s: &RomSample| {
//!     if s.q[1] < 40.0 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
//! };
//! let run = simulate(LorentzianGain, &cfg, &mut flat, &CancelToken::new())?;
//! println!("{} at t = {} s after {} steps", run.stop, run.t_reached, run.stats.steps);
//! # Ok::<(), bend_rom::RomError>(())
//! ```

use crate::config::{AnsatzChoice, IntegratorConfig, RomConfig};
use crate::dynamics::RomSystem;
use crate::error::RomError;
use crate::model::RomModel;
use drag_muscle::Activation;
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};
use rod_core::integrate::output::{OutputGrid, Until};
use rod_core::integrate::{
    Observer, OdeReport, OdeStop, Solver, SolverMethod, SolverStats, StepOutcome,
};
use rod_core::run::{CancelToken, Divergence, Observe, RunStats, StopReason};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::time::Instant;

/// One output sample of a ROM run (SI units; q in the ansatz's units). The field names are
/// shared with the full rod's sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RomSample {
    /// Time [s].
    pub t: f64,
    /// Coordinates q (for the Lorentzian (mu [m], eps [1/m])).
    pub q: Vec<f64>,
    /// Rates qdot [units of q per s].
    pub qdot: Vec<f64>,
    /// det M(q) [units of M^N].
    pub det_mass: f64,
    /// Kinetic energy T [J].
    pub kinetic: f64,
    /// Elastic energy V^e [J].
    pub elastic: f64,
    /// Rigidity (muscle) energy V^r [J].
    pub muscle: f64,
    /// Energy dissipated by drag and damping since t = 0 [J].
    pub dissipated: f64,
    /// Work of the activation since t = 0, int dV^r/dt |_q dt [J].
    pub muscle_work: f64,
    /// Curvature of largest magnitude along the arm [1/m].
    pub peak_kappa: f64,
    /// Where it is [m].
    pub s_peak: f64,
    /// Tip position (base at the origin) [m].
    pub tip: [f64; 2],
}

impl RomSample {
    /// T + V^e + V^r + dissipated - muscle_work [J], constant in time for an exact solution.
    pub fn balance(&self) -> f64 {
        self.kinetic + self.elastic + self.muscle + self.dissipated - self.muscle_work
    }
}

/// Result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RomRun {
    /// Coordinate names of the ansatz.
    pub names: Vec<String>,
    /// Output samples: t = 0, the grid every `output_interval`, and the final state (the
    /// samples the observer saw, in order).
    pub samples: Vec<RomSample>,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Last time reached [s].
    pub t_reached: f64,
    /// Steps, rejected steps, right-hand sides and the wall time of the integration loop
    /// (with the output samples computed in memory) [s].
    pub stats: RunStats,
    /// Stepper id (`dopri5`, `rk4`).
    pub integrator: String,
}

impl RomRun {
    /// Largest |peak curvature| over the samples [1/m].
    pub fn max_peak_kappa(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.peak_kappa.abs())
            .fold(0.0, f64::max)
    }

    /// The sample nearest to time t (None if there are no samples).
    pub fn sample_near(&self, t: f64) -> Option<&RomSample> {
        self.samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
    }
}

/// Raw outcome of an integration (no per-sample post-processing).
#[derive(Debug, Clone, PartialEq)]
pub struct RawRun {
    /// Stop reason.
    pub stop: StopReason,
    /// Last time reached [s].
    pub t_reached: f64,
    /// Final state.
    pub y: Vec<f64>,
    /// Steps, rejected steps, right-hand sides, wall time of the integration [s].
    pub stats: RunStats,
}

/// Integrates `sys` from y0 over [0, t_end] with the configured stepper, calling `on_state`
/// with every output state (t, y) inside the ansatz's domain; `on_state` returning `Break`
/// stops the run ([`StopReason::ObserverStop`]), a sample outside the domain stops it as
/// diverged ([`Divergence::Domain`]), and `cancel` is polled before every step
/// ([`StopReason::Interrupted`]). Maps the integrator's stop to a [`StopReason`].
///
/// **Breakpoints.** The activation's [`Activation::breakpoints`] inside (0, t_end) (the knots
/// of a table schedule, where the muscle rate jumps) end the intervals that the driver
/// integrates one by one, so that every step ends exactly on them, no step straddles a kink
/// of the right-hand side and no stage sees the rate of the wrong side; a knot on t_end
/// itself keeps the last step's stages on the rate before it (a smooth activation has none,
/// and the run is then step for step the one-call [`OdeStepper::integrate`] path).
pub fn integrate_system<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    sys: &mut RomSystem<A, N>,
    y0: &[f64],
    integrator: &IntegratorConfig,
    t_end: f64,
    dt_out: f64,
    cancel: &CancelToken,
    on_state: &mut dyn FnMut(f64, &[f64]) -> ControlFlow<()>,
) -> Result<RawRun, RomError> {
    let mut domain: Option<(String, f64)> = None;
    sys.clear_fault();
    sys.set_cancel(Some(cancel.clone()));
    let kinks = sys.model().physics().activation.breakpoints();
    let tstops: Vec<f64> = kinks
        .iter()
        .copied()
        .filter(|&t| t > 0.0 && t < t_end)
        .collect();
    // A knot at t_end itself: the last step's stages at t_end see the rate before it.
    let last_hi = if kinks.contains(&t_end) {
        t_end.next_down()
    } else {
        f64::INFINITY
    };
    let start = Instant::now();
    let rep: Option<OdeReport> = {
        let ansatz = sys.model().ansatz().clone();
        let mut obs = |t: f64, y: &[f64]| -> ControlFlow<()> {
            let mut q = [0.0; N];
            q.copy_from_slice(&y[..N]);
            if let Err(e) = ansatz.check(&q) {
                domain = Some((e.to_string(), t));
                return ControlFlow::Break(());
            }
            on_state(t, y)
        };
        match *integrator {
            IntegratorConfig::Dopri5 {
                rtol,
                atol,
                h_min,
                max_steps,
            } => drive(
                &|h: Option<f64>| {
                    let mut m =
                        IntegratorConfig::dopri5_stepper(rtol, atol, h_min, max_steps, t_end);
                    m.opts.h_init = h.map(|h| h.clamp(h_min, m.opts.h_max));
                    m
                },
                sys,
                y0,
                t_end,
                dt_out,
                &tstops,
                last_hi,
                &mut obs,
            ),
            IntegratorConfig::Dop853 {
                rtol,
                atol,
                h_min,
                max_steps,
            } => drive(
                &|h: Option<f64>| {
                    let mut m =
                        IntegratorConfig::dop853_stepper(rtol, atol, h_min, max_steps, t_end);
                    m.opts.h_init = h.map(|h| h.clamp(h_min, m.opts.h_max));
                    m
                },
                sys,
                y0,
                t_end,
                dt_out,
                &tstops,
                last_hi,
                &mut obs,
            ),
            IntegratorConfig::Rk4 { dt } => drive(
                &|_| IntegratorConfig::rk4_stepper(dt),
                sys,
                y0,
                t_end,
                dt_out,
                &tstops,
                last_hi,
                &mut obs,
            ),
        }
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    sys.set_cancel(None);
    sys.set_activation_window(f64::NEG_INFINITY, f64::INFINITY);
    let Some(rep) = rep else {
        return Err(RomError::Unsupported(format!(
            "the {} integrator refused the run settings (t_end = {t_end}, dt_out = {dt_out})",
            integrator.id()
        )));
    };
    let t = rep.t_reached;
    let fault = sys.fault().map(|f| f.divergence());
    let or_fault = |default: Divergence| StopReason::Diverged(fault.clone().unwrap_or(default));
    let stop = match rep.stop {
        OdeStop::Completed => StopReason::Completed,
        OdeStop::Event { .. } => StopReason::MassMatrixSingular,
        OdeStop::StepSizeFloor { h } => or_fault(Divergence::StepSizeFloor { h, t }),
        OdeStop::NonFinite => or_fault(Divergence::NonFinite { t }),
        OdeStop::MaxSteps => StopReason::Diverged(Divergence::MaxSteps { t }),
        OdeStop::Interrupted => StopReason::Interrupted,
        OdeStop::Observer => match domain {
            Some((reason, t)) => StopReason::Diverged(Divergence::Domain { reason, t }),
            None => StopReason::ObserverStop,
        },
        OdeStop::InvalidInput => {
            return Err(RomError::Unsupported(format!(
                "the {} integrator refused the run settings (t_end = {t_end}, dt_out = {dt_out})",
                integrator.id()
            )))
        }
        _ => or_fault(Divergence::NonFinite { t }),
    };
    Ok(RawRun {
        stop,
        t_reached: rep.t_reached,
        y: rep.y,
        stats: RunStats {
            steps: rep.steps as u64,
            rejected: rep.rejected as u64,
            rhs_evals: rep.rhs_evals as u64,
            kicks: 0,
            wall_seconds,
        },
    })
}

/// The ROM's driver: rod-core's one-call path ([`rod_core::integrate::solver::integrate`])
/// with breakpoints. Without `tstops` it is that path (`make(None).integrate(..)`). With
/// them, each interval [b_k, b_{k+1}] of 0 < b_1 < ... < t_end is integrated by a
/// [`Solver`] of its own that lands on b_{k+1}, with the activation evaluated at most at
/// prev_float(b_{k+1}) ([`RomSystem::set_activation_window`]) and the next interval started
/// afresh at b_{k+1} (its first stage at the right-hand limit, its first step the last
/// step size, `make(Some(h))`): so no stage of a step sees the rate of the wrong side of a
/// kink. `last_hi` is the window's end on the last interval: prev_float(t_end) when a knot
/// falls on t_end itself, else infinite. `obs` gets t = 0, the grid samples k dt_out from the dense output of each step (they
/// never force a step; a grid time on a breakpoint is the step-end state there) and the
/// final state; the terminal det M event ends the run at its root. None: the method or the
/// span refused the settings.
#[allow(clippy::too_many_arguments)]
fn drive<M, A, O, const N: usize>(
    make: &dyn Fn(Option<f64>) -> M,
    sys: &mut RomSystem<A, N>,
    y0: &[f64],
    t_end: f64,
    dt_out: f64,
    tstops: &[f64],
    last_hi: f64,
    obs: &mut O,
) -> Option<OdeReport>
where
    M: SolverMethod,
    A: CurvatureAnsatz<N>,
    O: Observer,
{
    if tstops.is_empty() {
        // Exactly the one-call path.
        sys.set_activation_window(f64::NEG_INFINITY, last_hi);
        return Some(make(None).integrate(sys, 0.0, y0, t_end, dt_out, obs))
            .filter(|r| r.stop != OdeStop::InvalidInput);
    }
    make(None).validate().ok()?;
    let mut grid = OutputGrid::new(y0.len(), 0.0, t_end, dt_out).ok()?;
    let mut total = SolverStats::default();
    let add = |total: &mut SolverStats, s: SolverStats| {
        total.steps += s.steps;
        total.rejected += s.rejected;
        total.rhs_evals += s.rhs_evals;
    };
    let report = |stop: OdeStop, t: f64, y: &[f64], s: SolverStats| OdeReport {
        stop,
        t_reached: t,
        y: y.to_vec(),
        steps: s.steps,
        rejected: s.rejected,
        rhs_evals: s.rhs_evals,
    };
    if grid.start(obs, y0).is_break() {
        return Some(report(OdeStop::Observer, 0.0, y0, total));
    }
    if t_end <= 0.0 {
        return Some(report(OdeStop::Completed, 0.0, y0, total));
    }
    let mut ends: Vec<f64> = tstops.to_vec();
    ends.push(t_end);
    let mut y = y0.to_vec();
    let mut t0 = 0.0;
    let mut h_next = None;
    for (k, &b) in ends.iter().enumerate() {
        let last = k + 1 == ends.len();
        let hi = if last { last_hi } else { b.next_down() };
        sys.set_activation_window(f64::NEG_INFINITY, hi);
        let mut solver = Solver::new(make(h_next), &mut *sys, t0, &y).ok()?;
        solver.set_stop_time(b).ok()?;
        loop {
            let outcome = solver.step();
            let until = match outcome {
                StepOutcome::Stepped { t } | StepOutcome::Breakpoint { t } => Until::Through(t),
                StepOutcome::StopTime { t } if !last => Until::Through(t),
                StepOutcome::StopTime { t } => Until::Before(t),
                StepOutcome::Event(e) => Until::Before(e.t),
                StepOutcome::Failed(stop) => {
                    grid.finish(obs, solver.t(), solver.state());
                    add(&mut total, solver.stats());
                    return Some(report(stop, solver.t(), solver.state(), total));
                }
                // A future kind of step end: an ordinary step.
                _ => Until::Through(solver.t()),
            };
            if let ControlFlow::Break(tk) = grid.samples(obs, until, |s, out| {
                // s lies in the last step by construction of the grid's bounds.
                let _ = solver.interpolate(s, out);
            }) {
                add(&mut total, solver.stats());
                return Some(report(OdeStop::Observer, tk, grid.last_sample(), total));
            }
            match outcome {
                StepOutcome::StopTime { t } if last => {
                    grid.deliver_final(obs, t, solver.state());
                    add(&mut total, solver.stats());
                    return Some(report(OdeStop::Completed, t, solver.state(), total));
                }
                StepOutcome::StopTime { .. } => break,
                StepOutcome::Event(e) if e.terminal => {
                    let y = solver.state().to_vec();
                    let _ = obs.event(e.index, e.t, &y);
                    grid.deliver_final(obs, e.t, &y);
                    add(&mut total, solver.stats());
                    let stop = OdeStop::Event {
                        index: e.index,
                        t: e.t,
                    };
                    return Some(report(stop, e.t, &y, total));
                }
                StepOutcome::Event(e) => {
                    let y = solver.event_state().to_vec();
                    if obs.event(e.index, e.t, &y).is_break() {
                        add(&mut total, solver.stats());
                        return Some(report(OdeStop::Observer, e.t, &y, total));
                    }
                }
                _ => {}
            }
        }
        add(&mut total, solver.stats());
        h_next = Some(solver.step_size());
        y.copy_from_slice(solver.state());
        t0 = b;
    }
    // Not reached: the last interval returns at its stop time.
    Some(report(OdeStop::Completed, t0, &y, total))
}

/// Builds the system of `config` over `ansatz` and its initial state (energy reference: the
/// initial T + V^e + V^r, or 1e-12 J if that vanishes). Errors: see [`RomModel::new`], and
/// [`RomError::SingularStart`] when det M(q0) is not above the threshold.
pub fn build_system<A: CurvatureAnsatz<N>, const N: usize>(
    ansatz: A,
    config: &RomConfig,
) -> Result<(RomSystem<A, N>, Vec<f64>), RomError> {
    let (q0, qd0) = config.validate_for(&ansatz)?;
    let mut model = RomModel::new(ansatz, config)?;
    let cfg = model.configuration_pass(0.0, &q0);
    let det = crate::linalg::determinant(&cfg.mass);
    if det.is_nan() || det <= config.det_threshold {
        return Err(RomError::SingularStart {
            det,
            threshold: config.det_threshold,
        });
    }
    let vel = model.velocity_pass(&qd0);
    let e0 = vel.kinetic + cfg.elastic + cfg.muscle;
    let scale = if e0 > 1e-12 { e0 } else { 1e-12 };
    let mut sys = RomSystem::new(model, config.form, scale);
    sys.set_tolerance_scales(&q0);
    let y0 = sys.initial_state(&q0, &qd0);
    Ok((sys, y0))
}

/// T = 1/2 qdot^T M qdot [J].
fn kinetic_energy<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>, qd: &[f64; N]) -> f64 {
    let mut kinetic = 0.0;
    for a in 0..N {
        let mut r = 0.0;
        for b in 0..N {
            r += m[(a, b)] * qd[b];
        }
        kinetic += 0.5 * qd[a] * r;
    }
    kinetic
}

/// One output sample at state y (evaluated on `sys`'s model: use a clone of the integrated
/// system, whose buffers the stepper does not touch).
pub fn sample_state<A: CurvatureAnsatz<N>, const N: usize>(
    sys: &mut RomSystem<A, N>,
    t: f64,
    y: &[f64],
) -> RomSample {
    let (dissipated, muscle_work) = sys.accumulators(y);
    // Euler-Lagrange form: the fused kernel's configuration-only sweep gives M, V^e, V^r and
    // the tip (the same bits as the full sweep's, without its velocity terms).
    if sys.form() == crate::config::EquationForm::EulerLagrange && y.len() >= 2 * N {
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        q.copy_from_slice(&y[..N]);
        qd.copy_from_slice(&y[N..2 * N]);
        let (mass, e) = sys.model_mut().sample_configuration(t, &q);
        let (peak_kappa, s_peak) = sys.model().peak_curvature(&q);
        return RomSample {
            t,
            q: q.to_vec(),
            qdot: qd.to_vec(),
            det_mass: crate::linalg::determinant(&mass),
            kinetic: kinetic_energy(&mass, &qd),
            elastic: e.elastic,
            muscle: e.muscle,
            dissipated,
            muscle_work,
            peak_kappa,
            s_peak,
            tip: e.tip,
        };
    }
    // Only the configuration sweep is needed: T = 1/2 qdot^T M qdot equals the velocity
    // sweep's int 1/2 (rho A |P_t|^2 + rho I Theta_t^2) on the same nodes (to round-off).
    match sys.decode(t, y) {
        Some((q, qd, cfg)) => {
            let (peak_kappa, s_peak) = sys.model().peak_curvature(&q);
            let kinetic = kinetic_energy(&cfg.mass, &qd);
            RomSample {
                t,
                q: q.to_vec(),
                qdot: qd.to_vec(),
                det_mass: crate::linalg::determinant(&cfg.mass),
                kinetic,
                elastic: cfg.elastic,
                muscle: cfg.muscle,
                dissipated,
                muscle_work,
                peak_kappa,
                s_peak,
                tip: cfg.tip,
            }
        }
        None => RomSample {
            t,
            q: y.iter().take(N).copied().collect(),
            qdot: vec![f64::NAN; N],
            det_mass: 0.0,
            kinetic: f64::NAN,
            elastic: f64::NAN,
            muscle: f64::NAN,
            dissipated,
            muscle_work,
            peak_kappa: f64::NAN,
            s_peak: f64::NAN,
            tip: [f64::NAN; 2],
        },
    }
}

/// The fast construction of output samples ([`simulate`] uses it): the same quantities as the
/// reference path [`sample_state`], evaluated on its own copy of the system.
#[derive(Debug, Clone)]
pub struct Sampler<A: CurvatureAnsatz<N>, const N: usize> {
    sys: RomSystem<A, N>,
}

impl<A: CurvatureAnsatz<N>, const N: usize> Sampler<A, N> {
    /// A sampler evaluating on `sys` (a clone of the integrated system).
    pub fn new(sys: RomSystem<A, N>) -> Self {
        Self { sys }
    }

    /// The sample at state y and time t [s].
    pub fn sample(&mut self, t: f64, y: &[f64]) -> RomSample {
        sample_state(&mut self.sys, t, y)
    }
}

/// Runs the reduced-order model of `config` over any curvature ansatz with N coordinates.
///
/// Every output sample (t = 0, the grid every `config.output_interval` from the integrator's
/// interpolant, the final state) is computed as the run goes, handed to `observer` and kept in
/// [`RomRun::samples`]. Stops ([`RomRun::stop`], rod-core's [`StopReason`]): `Completed` at
/// `t_end`; `MassMatrixSingular` where det M(q) falls to the threshold (located on the
/// interpolant); `Diverged` with a [`Divergence`] that says which (`Domain` for a state
/// outside the ansatz's domain, `NonFinite`, `SingularSolve`, `StepSizeFloor`, `MaxSteps`);
/// `Interrupted` when `cancel` is cancelled (polled at every integrator step); `ObserverStop`
/// when the observer returns `ControlFlow::Break(())`. The samples computed so far are kept
/// in every case.
///
/// Errors (before any step): an invalid configuration, `q0` / `qdot0` not of length N (the
/// error names the field, N and the coordinates), q0 outside the ansatz's domain, det M(q0)
/// not above the threshold.
pub fn simulate<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    ansatz: A,
    config: &RomConfig,
    observer: &mut impl Observe<RomSample>,
    cancel: &CancelToken,
) -> Result<RomRun, RomError> {
    let names = ansatz.names().iter().map(|s| s.to_string()).collect();
    let (mut sys, y0) = build_system(ansatz, config)?;
    // Samples are evaluated on a copy of the system, so the stepper's buffers stay its own.
    let mut sampler = Sampler::new(sys.clone());
    let mut samples: Vec<RomSample> =
        Vec::with_capacity(((config.t_end / config.output_interval) as usize).min(1 << 20) + 4);
    let run = integrate_system(
        &mut sys,
        &y0,
        &config.integrator,
        config.t_end,
        config.output_interval,
        cancel,
        &mut |t, y| {
            let sample = sampler.sample(t, y);
            let flow = observer.observe(&sample);
            samples.push(sample);
            flow
        },
    )?;
    Ok(RomRun {
        names,
        samples,
        stop: run.stop,
        t_reached: run.t_reached,
        stats: run.stats,
        integrator: config.integrator.id().to_string(),
    })
}

impl AnsatzChoice {
    /// [`simulate`] over the chosen built-in family.
    pub fn simulate(
        &self,
        config: &RomConfig,
        observer: &mut impl Observe<RomSample>,
        cancel: &CancelToken,
    ) -> Result<RomRun, RomError> {
        match *self {
            AnsatzChoice::Lorentzian { k } => {
                simulate(Lorentzian::new(k)?, config, observer, cancel)
            }
            AnsatzChoice::LorentzianGain => simulate(LorentzianGain, config, observer, cancel),
            AnsatzChoice::Affine => simulate(AffineCurvature, config, observer, cancel),
            AnsatzChoice::Constant => simulate(ConstantCurvature, config, observer, cancel),
        }
    }
}
