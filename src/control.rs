//! `bendprop control track` and `deliver`: fit the stiffening wave to a target trajectory, or
//! carry the bend to a target at the least effort, with the ROM, then run the optimised
//! controls in both models (`control::study` does the work, as for Python; `control::report`
//! writes the folder). Here: the flags, the progress lines, the staging folder, exit codes.

use crate::error::{CliError, CliResult, EXIT_OK, EXIT_RUN};
use crate::simulate::{load_scenario, report, write_options};
use crate::{signals, FigArgs, ScenarioArgs};
use ::control::report::activation_block;
use ::control::study::{deliver_scenario, track_scenario, DeliverRequest, TrackRequest};
use ::control::target::Target;
use clap::{Args, Subcommand, ValueEnum};
use scenario::write::Staging;
use std::path::PathBuf;

/// `bendprop control ...`.
#[derive(Subcommand, Debug)]
pub enum ControlCmd {
    /// Fit the activation alpha(t), beta(t) to a target trajectory (t, mu, eps) with the ROM
    /// (projected Levenberg-Marquardt on exact forward-sensitivity Jacobians), then run the
    /// optimised controls in the ROM and the full rod.
    Track(TrackArgs),
    /// Carry the bend to --s-target by --t-final with eps >= --eps-min at every output sample,
    /// at the least effort int int u^2 ds dt (augmented Lagrangian, projected BFGS on exact
    /// gradients), then run the optimised controls in the ROM and the full rod.
    Deliver(DeliverArgs),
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

/// `bendprop control deliver`.
#[derive(Args, Debug)]
pub struct DeliverArgs {
    #[command(flatten)]
    pub src: ScenarioArgs,
    /// Target bend position s_target [m], 0 < S <= L0.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub s_target: f64,
    /// Final time t_f [s] > 0: mu(t_f) >= S; the run's horizon.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub t_final: f64,
    /// Smallest sharpness eps_min [1/m] >= 0 at every output sample (paper: eps_bend = 57).
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    pub eps_min: f64,
    /// Control family.
    #[arg(long, value_enum, default_value = "pwl")]
    pub family: FamilyArg,
    /// Knots of the pwl family (2 to 40), uniform over [0, t_f].
    #[arg(long, default_value_t = 8)]
    pub knots: usize,
    /// Relative tolerance of the ROM runs inside the optimisation.
    #[arg(long, default_value_t = 1e-8, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Largest number of inner iterations in all (each one gradient).
    #[arg(long, default_value_t = 200)]
    pub max_iter: usize,
    /// Optimisation method: sqp (sequential quadratic programming) or al (augmented
    /// Lagrangian with projected BFGS).
    #[arg(long, value_parser = ["sqp", "al"], default_value = "sqp")]
    pub method: String,
    /// Output folder (default out/control-deliver).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fig: FigArgs,
}

/// Dispatch of `bendprop control`.
pub fn run(cmd: &ControlCmd) -> CliResult<i32> {
    match cmd {
        ControlCmd::Track(a) => track_cmd(a),
        ControlCmd::Deliver(a) => deliver_cmd(a),
        ControlCmd::Mpc(a) => crate::control_mpc::mpc_cmd(a),
    }
}

fn lib_err(e: ::control::ControlError) -> CliError {
    CliError::Lib(e.into())
}

/// A request's own checks as the flag's usage error (`knots` -> `--knots`, exit 2).
fn flag_err(e: ::control::ControlError) -> CliError {
    match e {
        ::control::ControlError::BadInput { field, msg } => {
            CliError::usage(format!("--{}", field.replace('_', "-")), msg)
        }
        other => lib_err(other),
    }
}

fn fam_id(f: FamilyArg) -> String {
    match f {
        FamilyArg::Pwl => "pwl",
        FamilyArg::Constant => "constant",
        FamilyArg::Bell => "bell",
    }
    .into()
}

fn track_cmd(a: &TrackArgs) -> CliResult<i32> {
    let wo = write_options(&a.fig)?;
    let sc = load_scenario(&a.src, None)?;
    let req = TrackRequest {
        family: fam_id(a.family),
        knots: a.knots,
        smoothness: a.smoothness,
        rtol: a.rtol,
        max_iter: a.max_iter,
    };
    req.validate().map_err(flag_err)?;
    let target = Target::read(&a.target, sc.t_end)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/control-track"));
    let staging = Staging::begin(&dir)?;
    signals::install();
    let st = track_scenario(&sc, &target, &req, Some(signals::token().clone()), &mut |r| {
        eprintln!(
            "bendprop: control track: iteration {:>3}  objective {:.6e}  projected gradient {:.3e}  step {:.3e}",
            r.iteration, r.objective, r.gradient_norm, r.step
        );
    })
    .map_err(lib_err)?;
    st.write(staging.path(), wo).map_err(lib_err)?;
    finish(staging, &dir, &st.runs)?;
    let res = &st.result;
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

/// Commits the folder, reports both runs, prints the activation block.
fn finish(
    staging: Staging,
    dir: &std::path::Path,
    runs: &::control::report::ControlRuns,
) -> CliResult<()> {
    staging.commit()?;
    report(&runs.rom, &dir.join("rom"));
    report(&runs.full, &dir.join("full"));
    crate::print_stdout(&activation_block(&runs.scenario))?;
    Ok(())
}

fn deliver_cmd(a: &DeliverArgs) -> CliResult<i32> {
    let wo = write_options(&a.fig)?;
    let sc = load_scenario(&a.src, None)?;
    let req = DeliverRequest {
        family: fam_id(a.family),
        knots: a.knots,
        rtol: a.rtol,
        max_iter: a.max_iter,
        method: a.method.clone(),
        ..DeliverRequest::new(a.s_target, a.t_final, a.eps_min)
    };
    req.validate().map_err(flag_err)?;
    // The delivery's values, then the run's horizon t_f within the scenario layer's limits.
    req.delivery(&sc).map_err(lib_err)?;
    req.horizon(&sc).map_err(flag_err)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/control-deliver"));
    let staging = Staging::begin(&dir)?;
    signals::install();
    let st = deliver_scenario(&sc, &req, Some(signals::token().clone()), &mut |r| {
        eprintln!(
            "bendprop: control deliver: iteration {:>3}  effort {:.6e} m s  projected gradient {:.3e}  violation {:.3e}  step {:.3e}",
            r.iteration, r.objective, r.gradient_norm, r.constraint_violation, r.step
        );
    })
    .map_err(lib_err)?;
    st.write(staging.path(), wo).map_err(lib_err)?;
    finish(staging, &dir, &st.runs)?;
    let res = &st.result;
    eprintln!(
        "bendprop: control deliver: {} after {} iterations, {} gradients ({}), effort {:.6e} m s, mu(t_f) {:.4} m, eps min {:.2} 1/m (ROM), {:.2} s -> {}",
        if res.converged { "converged" } else { "NOT converged" },
        res.iterations, res.gradients, res.reason, res.effort, res.mu_final, res.eps_min, res.wall_seconds, dir.display()
    );
    Ok(if res.converged { EXIT_OK } else { EXIT_RUN })
}
