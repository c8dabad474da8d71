//! Adapters from the scenario schema to the model crates, and from their outputs to
//! [`RunResult`].

use crate::error::{CliError, CliResult};
use crate::run::{ansatz_snapshot, interrupt_flag, snapshot_indices, RunResult, Sample, Stop};
use crate::scenario::{RomIntegrator, Scenario};
use bend_rom::{AnsatzChoice, EquationForm, IntegratorConfig, QuadratureConfig, RomConfig};
use std::path::Path;

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// The discretised Cosserat rod.
    Full,
    /// The reduced-order model.
    Rom,
}

impl Model {
    /// `full` or `rom`.
    pub fn id(self) -> &'static str {
        match self {
            Model::Full => "full",
            Model::Rom => "rom",
        }
    }
}

/// Runs `model` on `sc` (Ctrl-C polled through the global interrupt flag).
pub fn run(model: Model, sc: &Scenario) -> CliResult<RunResult> {
    match model {
        Model::Rom => run_rom(sc),
        Model::Full => run_full(sc),
    }
}

/// The ROM configuration of a scenario.
pub fn rom_config(sc: &Scenario) -> RomConfig {
    let n = &sc.numerics;
    RomConfig {
        ansatz: AnsatzChoice::Lorentzian { k: sc.initial.k },
        rod: sc.rod,
        drag: sc.drag,
        damping: sc.damping_params(),
        muscle: sc.muscle,
        theta0: sc.initial.theta0,
        activation: sc.activation.clone(),
        q0: vec![sc.initial.mu0, sc.initial.eps0],
        qdot0: vec![0.0, 0.0],
        quadrature: QuadratureConfig {
            panels: n.rom_panels,
            order: n.rom_order,
        },
        det_threshold: n.det_threshold,
        integrator: match n.rom_integrator {
            RomIntegrator::Dopri5 => IntegratorConfig::dopri5(n.rtol, n.atol),
            RomIntegrator::Rk4 => IntegratorConfig::Rk4 { dt: n.dt_rom },
        },
        form: EquationForm::EulerLagrange,
        t_end: sc.t_end,
        output_interval: sc.output_interval,
    }
}

fn rom_stop(s: &bend_rom::StopReason) -> Stop {
    match s {
        bend_rom::StopReason::Completed => Stop::Completed,
        bend_rom::StopReason::MassMatrixSingular => Stop::MassMatrixSingular,
        bend_rom::StopReason::Interrupted => Stop::Interrupted,
        _ => Stop::Diverged,
    }
}

/// Number of intervals of the ROM's snapshot grid on [0, L0].
const ROM_SNAPSHOT_POINTS: usize = 200;

/// One ROM run.
pub fn run_rom(sc: &Scenario) -> CliResult<RunResult> {
    let cfg = rom_config(sc);
    cfg.validate()
        .map_err(|e| CliError::Run(format!("ROM configuration: {e}")))?;
    let r = bend_rom::simulate_rom(&cfg, interrupt_flag())
        .map_err(|e| CliError::Run(format!("ROM run failed: {e}")))?;
    let samples: Vec<Sample> = r
        .samples
        .iter()
        .map(|s| Sample {
            t: s.t,
            mu: s.q[0],
            eps: s.q[1],
            peak_kappa: s.peak_kappa,
            s_peak: s.s_peak,
            tip_x: s.tip[0],
            tip_y: s.tip[1],
            kinetic: s.kinetic,
            elastic: s.elastic,
            muscle: s.muscle,
            dissipated: s.dissipated,
            muscle_work: s.muscle_work,
        })
        .collect();
    let ts: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let snapshots = snapshot_indices(&sc.snapshot_times, &ts, sc.output_interval)
        .into_iter()
        .map(|(_, i)| {
            let s = &samples[i];
            ansatz_snapshot(sc, s.t, s.mu, s.eps, ROM_SNAPSHOT_POINTS)
        })
        .collect();
    Ok(RunResult {
        model: "rom",
        scenario: sc.name.clone(),
        t_end: sc.t_end,
        t_reached: r.t_reached,
        samples,
        snapshots,
        stop: rom_stop(&r.stop),
        stop_detail: r.stop.detail(),
        steps: r.steps as u64,
        wall_seconds: r.wall_seconds,
        projection_seconds: 0.0,
        extra: vec![
            ("integrator".into(), r.integrator.clone().into()),
            ("rejected_steps".into(), r.rejected.into()),
            ("rhs_evals".into(), r.rhs_evals.into()),
        ],
    })
}

/// One full-model run, projected onto (mu, eps) at every sample.
pub fn run_full(sc: &Scenario) -> CliResult<RunResult> {
    let _ = sc;
    Err(CliError::Run(
        "the full model (cosserat-full) is not available in this build yet".into(),
    ))
}

/// `fit points` on validated frames: writes DIR/fit.csv, DIR/curvature.csv, DIR/shape.csv.
pub fn fit_points_frames(
    frames: &[crate::fit_cmd::Frame],
    k: Option<f64>,
    length: f64,
    spline: bool,
    out: &Path,
    file: &Path,
) -> CliResult<i32> {
    let _ = (frames, k, length, spline, out);
    Err(CliError::Run(format!(
        "{}: fit points is not available in this build yet",
        file.display()
    )))
}
