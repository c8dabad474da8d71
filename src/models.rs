//! Adapters from the scenario schema to the model crates, and from their outputs to
//! [`RunResult`].

use crate::error::{CliError, CliResult};
use crate::run::Snapshot;
use crate::run::{ansatz_snapshot, interrupt_flag, snapshot_indices, RunResult, Sample, Stop};
use crate::scenario::FullStepper;
use crate::scenario::{RomIntegrator, Scenario};
use bend_rom::{AnsatzChoice, EquationForm, IntegratorConfig, QuadratureConfig, RomConfig};
use cosserat_full::{DivergenceBounds, FullModelConfig, InitialCurvature, StepperId};
use fit::{ProjectOptions, Samples};
use rod_core::ansatz::Lorentzian;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::Instant;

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

/// The full-model configuration of a scenario.
pub fn full_config(sc: &Scenario) -> FullModelConfig {
    let n = &sc.numerics;
    FullModelConfig {
        rod: sc.rod,
        drag: sc.drag,
        damping: sc.damping_params(),
        muscle: sc.muscle,
        n_elements: n.n_elements,
        theta0: sc.initial.theta0,
        initial: InitialCurvature::Lorentzian {
            k: sc.initial.k,
            mu: sc.initial.mu0,
            eps: sc.initial.eps0,
        },
        activation: sc.activation.clone(),
        stepper: match n.full_stepper {
            FullStepper::PositionVerlet => StepperId::PositionVerlet,
            FullStepper::Pefrl => StepperId::Pefrl,
        },
        dt: n.dt_full,
        t_end: sc.t_end,
        output_interval: sc.output_interval,
        snapshot_times: sc.snapshot_times.clone(),
        bounds: DivergenceBounds::default(),
        tip_force: [0.0, 0.0],
    }
}

fn full_stop(s: &cosserat_full::StopReason) -> Stop {
    match s {
        cosserat_full::StopReason::Completed => Stop::Completed,
        cosserat_full::StopReason::Interrupted => Stop::Interrupted,
        _ => Stop::Diverged,
    }
}

/// One full-model run, projected onto (mu, eps) at every sample (warm-started least squares
/// with the scenario's gain k and the rod's Voronoi weights; `projection_seconds` apart).
pub fn run_full(sc: &Scenario) -> CliResult<RunResult> {
    let cfg = full_config(sc);
    cfg.validate()
        .map_err(|e| CliError::Run(format!("full-model configuration: {e}")))?;
    let r = cosserat_full::simulate(&cfg, &mut |_| ControlFlow::Continue(()), interrupt_flag())
        .map_err(|e| CliError::Run(format!("full-model run failed: {e}")))?;
    let t0 = Instant::now();
    let ans = Lorentzian::new(sc.initial.k)
        .map_err(|e| CliError::Run(format!("projection gain: {e}")))?;
    let mut frames = Vec::with_capacity(r.samples.len());
    let mut bad_frames = 0usize;
    for s in &r.samples {
        match Samples::with_weights(r.s_internal.clone(), s.kappa.clone(), r.weights.clone()) {
            Ok(f) => frames.push(Some(f)),
            Err(_) => {
                bad_frames += 1;
                frames.push(None);
            }
        }
    }
    let good: Vec<Samples> = frames.iter().flatten().cloned().collect();
    let fits = fit::project_series(&ans, &good, &ProjectOptions::default());
    let mut fit_iter = fits.into_iter();
    let mut failures = bad_frames;
    let mut mu_eps = Vec::with_capacity(frames.len());
    for f in &frames {
        let q = match f {
            None => [f64::NAN; 2],
            Some(_) => match fit_iter.next() {
                Some(Ok(fr)) if fr.converged => fr.params,
                _ => {
                    failures += 1;
                    [f64::NAN; 2]
                }
            },
        };
        mu_eps.push(q);
    }
    let projection_seconds = t0.elapsed().as_secs_f64();
    let samples: Vec<Sample> = r
        .samples
        .iter()
        .zip(&mu_eps)
        .map(|(s, q)| Sample {
            t: s.t,
            mu: q[0],
            eps: q[1],
            peak_kappa: s.peak_kappa,
            s_peak: s.s_peak,
            tip_x: s.tip[0],
            tip_y: s.tip[1],
            kinetic: s.kinetic,
            elastic: s.elastic,
            muscle: s.rigidity,
            dissipated: s.dissipated(),
            muscle_work: s.muscle_work,
        })
        .collect();
    let snapshots = r
        .snapshot_indices(&sc.snapshot_times)
        .into_iter()
        .map(|i| {
            let s = &r.samples[i];
            Snapshot {
                t: s.t,
                s_kappa: r.s_internal.clone(),
                kappa: s.kappa.clone(),
                s_shape: r.s_nodes.clone(),
                x: s.x.clone(),
                y: s.y.clone(),
            }
        })
        .collect();
    Ok(RunResult {
        model: "full",
        scenario: sc.name.clone(),
        t_end: sc.t_end,
        t_reached: r.t_reached,
        samples,
        snapshots,
        stop: full_stop(&r.stop),
        stop_detail: if r.stop == cosserat_full::StopReason::Completed {
            String::new()
        } else {
            r.stop.detail()
        },
        steps: r.steps as u64,
        wall_seconds: r.wall_seconds,
        projection_seconds,
        extra: vec![
            ("stepper".into(), cfg.stepper.id().into()),
            ("dt".into(), crate::output::json_num(cfg.dt)),
            ("n_elements".into(), cfg.n_elements.into()),
            ("kicks".into(), r.kicks.into()),
            ("projection_failures".into(), failures.into()),
        ],
    })
}

/// `fit points` on validated frames: writes DIR/fit.csv, DIR/curvature.csv, DIR/shape.csv.
/// Frames are independent (fitted in parallel); a frame that cannot be fitted keeps its row
/// with NaN and a warning on stderr; if no frame can be fitted the exit code is 1.
pub fn fit_points_frames(
    frames: &[crate::fit_cmd::Frame],
    k: Option<f64>,
    length: f64,
    spline: bool,
    out: &Path,
    file: &Path,
) -> CliResult<i32> {
    use crate::output::{num, write_atomic, CURVATURE_HEADER, FIT_HEADER, SHAPE_HEADER};
    use rayon::prelude::*;
    let opts = fit::PointsOptions {
        length,
        gain: match k {
            Some(k) => fit::Gain::Fixed(k),
            None => fit::Gain::Fit,
        },
        method: if spline {
            fit::Method::Spline
        } else {
            fit::Method::Model
        },
        ..fit::PointsOptions::default()
    };
    let results: Vec<Result<fit::PointsFit, fit::FitError>> = frames
        .par_iter()
        .map(|f| {
            let pts: Vec<(f64, f64)> = f.x.iter().copied().zip(f.y.iter().copied()).collect();
            fit::fit_points(&pts, &opts)
        })
        .collect();
    let mut fit_csv = format!("{FIT_HEADER}\n");
    let mut curv = format!("{CURVATURE_HEADER}\n");
    let mut shape = format!("{SHAPE_HEADER}\n");
    let mut ok = 0usize;
    for (f, r) in frames.iter().zip(&results) {
        let t = num(f.t);
        match r {
            Ok(p) => {
                ok += 1;
                if p.at_bound {
                    eprintln!(
                        "bendprop: warning: {}, frame t = {}: a parameter ended on its bound \
                         (the points do not hold one bend inside the arm)",
                        file.display(),
                        f.t
                    );
                }
                if !p.converged {
                    eprintln!(
                        "bendprop: warning: {}, frame t = {}: the solver did not converge",
                        file.display(),
                        f.t
                    );
                }
                fit_csv.push_str(&format!(
                    "{t},{},{},{},{}\n",
                    num(p.mu),
                    num(p.eps),
                    num(p.k),
                    num(p.residual_rms)
                ));
                for i in 0..p.s.len() {
                    curv.push_str(&format!("{t},{},{}\n", num(p.s[i]), num(p.kappa[i])));
                    shape.push_str(&format!(
                        "{t},{},{},{}\n",
                        num(p.s[i]),
                        num(p.x[i]),
                        num(p.y[i])
                    ));
                }
            }
            Err(e) => {
                eprintln!(
                    "bendprop: warning: {}, frame t = {} (line {}): {e}",
                    file.display(),
                    f.t,
                    f.line
                );
                fit_csv.push_str(&format!("{t},NaN,NaN,NaN,NaN\n"));
            }
        }
    }
    if ok == 0 {
        return Err(CliError::Run(format!(
            "{}: no frame could be reconstructed",
            file.display()
        )));
    }
    crate::output::ensure_dir(out)?;
    write_atomic(&out.join("curvature.csv"), curv.as_bytes())?;
    write_atomic(&out.join("shape.csv"), shape.as_bytes())?;
    write_atomic(&out.join("fit.csv"), fit_csv.as_bytes())?;
    eprintln!(
        "bendprop: fit points: {ok} of {} frames reconstructed -> {}",
        frames.len(),
        out.display()
    );
    Ok(0)
}
