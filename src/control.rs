//! `bendprop control track`: fit the stiffening wave to a target trajectory with the ROM
//! (`control::track` does the work), then run the optimised controls in both models.

use crate::error::{CliError, CliResult, EXIT_OK, EXIT_RUN};
use crate::simulate::{load_scenario, report, write_options};
use crate::{signals, FigArgs, ScenarioArgs};
use ::control::family::{Controls, Family, Limits};
use ::control::optim::{IterationRecord, LmOptions};
use ::control::report::{activation_block, at_times};
use ::control::sensitivity::{Integration, RomProblem};
use ::control::target::Target;
use ::control::track::{track, tracking_rms, TrackOptions};
use clap::{Args, Subcommand, ValueEnum};
use scenario::write::{json_bytes, json_num, num, write_atomic, write_run_dir, Staging};
use scenario::{ModelRun, RunOptions, Scenario};
use std::path::PathBuf;

/// `bendprop control ...`.
#[derive(Subcommand, Debug)]
pub enum ControlCmd {
    /// Fit the activation alpha(t), beta(t) to a target trajectory (t, mu, eps) with the ROM
    /// (projected Levenberg-Marquardt on exact forward-sensitivity Jacobians), then run the
    /// optimised controls in the ROM and the full rod.
    Track(TrackArgs),
    /// Model-predictive control of the full rod: every --interval, estimate the ROM state from
    /// the full rod, re-optimise the controls over --horizon with the ROM, apply the first
    /// interval to the full rod.
    Mpc(crate::control_mpc::MpcArgs),
}

/// Control families.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FamilyArg {
    /// alpha and beta piecewise linear on --knots knots uniform over [0, t_end].
    Pwl,
    /// alpha = alpha0 + v0 t, beta = beta0.
    Constant,
    /// A bell-shaped front speed (peak speed, peak time, width) and constant beta.
    Bell,
}

/// `bendprop control track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// Target CSV, header `t,mu,eps` (optional `w_mu,w_eps`), t within [0, t_end].
    #[arg(long, value_name = "FILE.csv")]
    pub target: PathBuf,
    #[command(flatten)]
    pub src: ScenarioArgs,
    /// Control family.
    #[arg(long, value_enum, default_value = "pwl")]
    pub family: FamilyArg,
    /// Knots of the pwl family (2 to 40).
    #[arg(long, default_value_t = 8)]
    pub knots: usize,
    /// Smoothness weight on the pwl knots' second differences (dimensionless, >= 0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub smoothness: f64,
    /// Relative tolerance of the ROM runs inside the optimisation.
    #[arg(long, default_value_t = 1e-8, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Largest number of optimiser iterations.
    #[arg(long, default_value_t = 30)]
    pub max_iter: usize,
    /// Output folder (default out/control-track).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fig: FigArgs,
}

/// Dispatch of `bendprop control`.
pub fn run(cmd: &ControlCmd) -> CliResult<i32> {
    match cmd {
        ControlCmd::Track(a) => track_cmd(a),
        ControlCmd::Mpc(a) => crate::control_mpc::mpc_cmd(a),
    }
}

fn lib_err(e: ::control::ControlError) -> CliError {
    CliError::Lib(e.into())
}

pub(crate) fn outcome(run: &ModelRun, target: &Target) -> serde_json::Value {
    let (mu, eps) = at_times(run, &target.t);
    let (rm, re) = tracking_rms(target, &mu, &eps);
    let last = run.samples.last();
    serde_json::json!({
        "stop_reason": run.stop.id(),
        "t_reached": json_num(run.t_reached),
        "mu_final": json_num(last.map_or(f64::NAN, |s| s.mu)),
        "eps_min": json_num(run.samples.iter().map(|s| s.eps).fold(f64::INFINITY, f64::min)),
        "tracking_rms_mu": json_num(rm),
        "tracking_rms_eps": json_num(re),
        "units": {"mu": "m", "eps": "1/m"},
    })
}

/// controls.csv: `t,alpha,beta` every output interval over [0, t_end] (beta as the wave
/// applies it, clamped into [0, 1]).
pub(crate) fn controls_csv(sc: &Scenario, c: &Controls) -> CliResult<String> {
    let w = c.wave().map_err(lib_err)?;
    let n = (sc.t_end / sc.output_interval).round() as usize;
    let mut s = String::from("t,alpha,beta\n");
    for k in 0..=n {
        let t = (k as f64 * sc.output_interval).min(sc.t_end);
        s.push_str(&format!(
            "{},{},{}\n",
            num(t),
            num(w.alpha.eval(t)),
            num(w.beta.eval(t).clamp(0.0, 1.0))
        ));
    }
    Ok(s)
}

pub(crate) fn iterations_csv(hist: &[IterationRecord]) -> String {
    let mut s = String::from("iteration,objective,gradient_norm,constraint_violation,step\n");
    for h in hist {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            h.iteration,
            num(h.objective),
            num(h.gradient_norm),
            num(h.constraint_violation),
            num(h.step)
        ));
    }
    s
}

fn track_cmd(a: &TrackArgs) -> CliResult<i32> {
    let wo = write_options(&a.fig)?;
    let sc = load_scenario(&a.src, None)?;
    if !(2..=40).contains(&a.knots) {
        return Err(CliError::usage(
            "--knots",
            format!("need 2 to 40 knots, got {}", a.knots),
        ));
    }
    if !(a.smoothness.is_finite() && a.smoothness >= 0.0) {
        return Err(CliError::usage(
            "--smoothness",
            format!("must be finite and >= 0, got {}", a.smoothness),
        ));
    }
    if !(a.rtol.is_finite() && a.rtol >= 1e-14 && a.rtol <= 1e-2) {
        return Err(CliError::usage(
            "--rtol",
            format!("must lie in [1e-14, 1e-2], got {}", a.rtol),
        ));
    }
    let t_end = sc.t_end;
    let target = Target::read(&a.target, t_end)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/control-track"));
    let staging = Staging::begin(&dir)?;
    signals::install();
    let length = sc.rod.length;
    let fam_id = match a.family {
        FamilyArg::Pwl => "pwl",
        FamilyArg::Constant => "constant",
        FamilyArg::Bell => "bell",
    };
    let family = Family::from_id(fam_id, a.knots, t_end).map_err(lib_err)?;
    let limits = Limits::defaults(length, t_end);
    let initial =
        Controls::from_wave(family, sc.activation.as_ref(), length, &limits).map_err(lib_err)?;
    let mut prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?).map_err(lib_err)?;
    prob.set_cancel(Some(signals::token().clone()));
    let opts = TrackOptions {
        smoothness: a.smoothness,
        integration: Integration::at(a.rtol),
        lm: LmOptions {
            max_iter: a.max_iter,
            ..LmOptions::default()
        },
        limits,
        fixed: Vec::new(),
    };
    let res = track(&prob, &target, &initial, t_end, &opts, &mut |r| {
        eprintln!(
            "bendprop: control track: iteration {:>3}  objective {:.6e}  projected gradient {:.3e}  step {:.3e}",
            r.iteration, r.objective, r.gradient_norm, r.step
        );
    })
    .map_err(lib_err)?;
    // The optimised controls in both models.
    let mut sc_opt = sc.clone();
    sc_opt.activation = Some(res.controls.wave().map_err(lib_err)?);
    let ropts = RunOptions::with_cancel(signals::token().clone());
    let rom = scenario::run_rom(&sc_opt, &ropts)?;
    let full = scenario::run_full(&sc_opt, &ropts)?;
    let d = staging.path();
    write_run_dir(&d.join("rom"), &sc_opt, &rom, wo)?;
    write_run_dir(&d.join("full"), &sc_opt, &full, wo)?;
    write_atomic(&d.join("scenario.toml"), sc_opt.to_toml().as_bytes())?;
    write_atomic(
        &d.join("controls.csv"),
        controls_csv(&sc_opt, &res.controls)?.as_bytes(),
    )?;
    write_atomic(
        &d.join("iterations.csv"),
        iterations_csv(&res.lm.history).as_bytes(),
    )?;
    let params: serde_json::Map<String, serde_json::Value> = res
        .controls
        .family
        .param_names()
        .into_iter()
        .zip(&res.controls.p)
        .map(|(n, v)| (n, json_num(*v)))
        .collect();
    let j = serde_json::json!({
        "problem": "track",
        "scenario": sc.name,
        "family": fam_id,
        "knots": match &res.controls.family { Family::Pwl { knots } => knots.len(), _ => 0 },
        "parameters": params,
        "objective": json_num(res.lm.objective),
        "iterations": res.lm.iterations,
        "converged": res.lm.converged,
        "reason": res.lm.reason,
        "wall_seconds": json_num(res.wall_seconds),
        "target_rows": target.t.len(),
        "weights": if target.w_mu.is_some() { "columns" } else { "dimensionless (mu / L0, eps / mean target eps)" },
        "rom_outcome": outcome(&rom, &target),
        "full_outcome": outcome(&full, &target),
    });
    write_atomic(&d.join("summary.json"), &json_bytes(&j))?;
    staging.commit()?;
    report(&rom, &dir.join("rom"));
    report(&full, &dir.join("full"));
    crate::print_stdout(&activation_block(&sc_opt))?;
    eprintln!(
        "bendprop: control track: {} after {} iterations ({}), objective {:.6e}, {:.2} s -> {}",
        if res.lm.converged {
            "converged"
        } else {
            "NOT converged"
        },
        res.lm.iterations,
        res.lm.reason,
        res.lm.objective,
        res.wall_seconds,
        dir.display()
    );
    Ok(if res.lm.converged { EXIT_OK } else { EXIT_RUN })
}
