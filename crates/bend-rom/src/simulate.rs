//! A whole ROM run: configuration -> model -> integrator -> per-sample outputs and a typed stop.

use crate::config::{AnsatzChoice, IntegratorConfig, RomConfig};
use crate::dynamics::{Fault, RomSystem};
use crate::error::RomError;
use crate::model::RomModel;
use rod_core::ansatz::{AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian};
use rod_core::integrate::{OdeReport, OdeStepper, OdeStop};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Which kind of divergence stopped a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Divergence {
    /// The coordinates left the ansatz's domain (the Lorentzian: eps <= 0).
    Domain {
        /// The domain check's message, e.g. "parameter `eps` must be > 0, got -0.1".
        reason: String,
    },
    /// The state became NaN or infinite.
    NonFinite,
    /// M(q) could not be factorised.
    SingularSolve,
    /// The adaptive step fell below its floor.
    StepSizeFloor {
        /// The refused step [s].
        h: f64,
    },
    /// The step budget was exhausted.
    MaxSteps,
}

/// Why a run stopped (interface.md `stop_reason`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
#[non_exhaustive]
pub enum StopReason {
    /// t_end reached.
    Completed,
    /// det M(q) fell to the threshold (the paper's natural end); located on the interpolant.
    MassMatrixSingular,
    /// The run diverged.
    Diverged(Divergence),
    /// The interrupt flag was raised.
    Interrupted,
}

impl StopReason {
    /// The interface.md id: `completed`, `mass_matrix_singular`, `diverged`, `interrupted`.
    pub fn id(&self) -> &'static str {
        match self {
            StopReason::Completed => "completed",
            StopReason::MassMatrixSingular => "mass_matrix_singular",
            StopReason::Diverged(_) => "diverged",
            StopReason::Interrupted => "interrupted",
        }
    }

    /// Human-readable detail (empty for `completed`).
    pub fn detail(&self) -> String {
        match self {
            StopReason::Completed => String::new(),
            StopReason::MassMatrixSingular => "det M(q) <= threshold".into(),
            StopReason::Interrupted => "interrupted by the user".into(),
            StopReason::Diverged(d) => match d {
                Divergence::Domain { reason } => format!("state left the ansatz domain: {reason}"),
                Divergence::NonFinite => "non-finite state".into(),
                Divergence::SingularSolve => "mass matrix not factorisable".into(),
                Divergence::StepSizeFloor { h } => {
                    format!("step size below its floor (h = {h:e} s)")
                }
                Divergence::MaxSteps => "step budget exhausted".into(),
            },
        }
    }
}

/// One output sample of a ROM run (SI units; q in the ansatz's units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RomSample {
    /// Time [s].
    pub t: f64,
    /// Coordinates q (for the Lorentzian (mu [m], eps [1/m])).
    pub q: Vec<f64>,
    /// Rates qdot.
    pub qdot: Vec<f64>,
    /// det M(q).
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

/// Result of [`simulate_rom`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RomRun {
    /// Parameter names of the ansatz.
    pub names: Vec<String>,
    /// Output samples: t = 0, the grid every `output_interval`, and the final state.
    pub samples: Vec<RomSample>,
    /// Why the run stopped.
    pub stop: StopReason,
    /// Last time reached [s].
    pub t_reached: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (dopri5).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Wall time of the integration loop with in-memory sampling [s].
    pub wall_seconds: f64,
    /// Stepper id.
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
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Wall time of the integration [s].
    pub wall_seconds: f64,
}

/// Integrates `sys` from y0 over [0, t_end] with the configured stepper, calling `on_sample`
/// on every output sample; samples outside the ansatz's domain or a raised `interrupt` stop
/// the run. Maps the integrator's stop to a [`StopReason`].
pub fn integrate_system<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    sys: &mut RomSystem<A, N>,
    y0: &[f64],
    integrator: &IntegratorConfig,
    t_end: f64,
    dt_out: f64,
    interrupt: &AtomicBool,
    on_sample: &mut dyn FnMut(f64, &[f64]),
) -> Result<RawRun, RomError> {
    let ansatz = sys.model().ansatz().clone();
    let mut domain: Option<String> = None;
    let mut interrupted = false;
    sys.clear_fault();
    let mut obs = |t: f64, y: &[f64]| -> ControlFlow<()> {
        let mut q = [0.0; N];
        q.copy_from_slice(&y[..N]);
        if let Err(e) = ansatz.check(&q) {
            domain = Some(e.to_string());
            return ControlFlow::Break(());
        }
        on_sample(t, y);
        if interrupt.load(Ordering::Relaxed) {
            interrupted = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    };
    let start = Instant::now();
    let rep: OdeReport = match *integrator {
        IntegratorConfig::Dopri5 {
            rtol,
            atol,
            h_min,
            max_steps,
        } => IntegratorConfig::dopri5_stepper(rtol, atol, h_min, max_steps, t_end)
            .integrate(sys, 0.0, y0, t_end, dt_out, &mut obs),
        IntegratorConfig::Rk4 { dt } => {
            IntegratorConfig::rk4_stepper(dt).integrate(sys, 0.0, y0, t_end, dt_out, &mut obs)
        }
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    let fault = sys.fault().cloned();
    let from_fault = |f: Option<Fault>, default: Divergence| match f {
        Some(Fault::Domain { reason, .. }) => Divergence::Domain { reason },
        Some(Fault::NonFinite { .. }) => Divergence::NonFinite,
        Some(Fault::SingularSolve { .. }) => Divergence::SingularSolve,
        None => default,
    };
    let stop = match rep.stop {
        OdeStop::Completed => StopReason::Completed,
        OdeStop::Event { .. } => StopReason::MassMatrixSingular,
        OdeStop::StepSizeFloor { h } => {
            StopReason::Diverged(from_fault(fault, Divergence::StepSizeFloor { h }))
        }
        OdeStop::NonFinite => StopReason::Diverged(from_fault(fault, Divergence::NonFinite)),
        OdeStop::MaxSteps => StopReason::Diverged(Divergence::MaxSteps),
        OdeStop::Observer => {
            if interrupted {
                StopReason::Interrupted
            } else if let Some(reason) = domain {
                StopReason::Diverged(Divergence::Domain { reason })
            } else {
                StopReason::Interrupted
            }
        }
        OdeStop::InvalidInput => {
            return Err(RomError::Unsupported(format!(
                "the {} integrator refused the run settings (t_end = {t_end}, dt_out = {dt_out})",
                integrator.id()
            )))
        }
        _ => StopReason::Diverged(from_fault(fault, Divergence::NonFinite)),
    };
    Ok(RawRun {
        stop,
        t_reached: rep.t_reached,
        y: rep.y,
        steps: rep.steps,
        rejected: rep.rejected,
        rhs_evals: rep.rhs_evals,
        wall_seconds,
    })
}

/// Builds the system of `config` over `ansatz` and its initial state (energy reference: the
/// initial T + V^e + V^r, or 1e-12 J if that vanishes).
pub fn build_system<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    ansatz: A,
    config: &RomConfig,
) -> Result<(RomSystem<A, N>, Vec<f64>), RomError> {
    config.validate()?;
    // `config.validate` checks q0 against `config.ansatz`; the ansatz given here may differ.
    let qd0v = config.qdot0_full();
    for (field, v) in [("q0", &config.q0), ("qdot0", &qd0v)] {
        if v.len() != N {
            return Err(RomError::Dimension {
                field,
                expected: N,
                got: v.len(),
            });
        }
    }
    let mut q0 = [0.0; N];
    q0.copy_from_slice(&config.q0);
    let mut qd0 = [0.0; N];
    qd0.copy_from_slice(&qd0v);
    ansatz.check(&q0)?;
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

/// One output sample at state y.
pub fn sample_state<A: CurvatureAnsatz<N>, const N: usize>(
    sys: &mut RomSystem<A, N>,
    t: f64,
    y: &[f64],
) -> RomSample {
    let (dissipated, muscle_work) = sys.accumulators(y);
    // Euler-Lagrange form: the fused kernel gives M, V^e, V^r and the tip in one sweep.
    if sys.form() == crate::config::EquationForm::EulerLagrange && y.len() >= 2 * N {
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        q.copy_from_slice(&y[..N]);
        qd.copy_from_slice(&y[N..2 * N]);
        let (r, e) = sys.model_mut().lagrange_sample(t, &q, &qd);
        let (peak_kappa, s_peak) = sys.model().peak_curvature(&q);
        return RomSample {
            t,
            q: q.to_vec(),
            qdot: qd.to_vec(),
            det_mass: crate::linalg::determinant(&r.mass),
            kinetic: kinetic_energy(&r.mass, &qd),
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

/// Runs `config` over a given ansatz (generic entry point; [`simulate_rom`] picks the ansatz
/// from the configuration).
pub fn simulate_with<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    ansatz: A,
    config: &RomConfig,
    interrupt: &AtomicBool,
) -> Result<RomRun, RomError> {
    let (mut sys, y0) = build_system(ansatz, config)?;
    let names = sys
        .model()
        .ansatz()
        .names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut raw: Vec<(f64, Vec<f64>)> =
        Vec::with_capacity((config.t_end / config.output_interval) as usize + 4);
    let run = integrate_system(
        &mut sys,
        &y0,
        &config.integrator,
        config.t_end,
        config.output_interval,
        interrupt,
        &mut |t, y| raw.push((t, y.to_vec())),
    )?;
    // The final state is the last observer sample, unless the observer stopped the run on a
    // sample outside the domain: then keep the last valid sample only.
    let samples = raw
        .iter()
        .map(|(t, y)| sample_state(&mut sys, *t, y))
        .collect();
    Ok(RomRun {
        names,
        samples,
        stop: run.stop,
        t_reached: run.t_reached,
        steps: run.steps,
        rejected: run.rejected,
        rhs_evals: run.rhs_evals,
        wall_seconds: run.wall_seconds,
        integrator: config.integrator.id().to_string(),
    })
}

/// Runs a ROM configuration (the ansatz chosen by `config.ansatz`). `interrupt` is polled at
/// every output sample; raising it stops the run with [`StopReason::Interrupted`] and keeps
/// what was computed.
pub fn simulate_rom(config: &RomConfig, interrupt: &AtomicBool) -> Result<RomRun, RomError> {
    match config.ansatz {
        AnsatzChoice::Lorentzian { k } => simulate_with(Lorentzian::new(k)?, config, interrupt),
        AnsatzChoice::Affine => simulate_with(AffineCurvature, config, interrupt),
        AnsatzChoice::Constant => simulate_with(ConstantCurvature, config, interrupt),
    }
}
