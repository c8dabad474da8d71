//! `bendprop control mpc`: model-predictive control of the full rod with the ROM
//! (`control::mpc` does the work; see docs/control.md, "MPC").

use crate::error::{CliError, CliResult, EXIT_OK, EXIT_RUN};
use crate::simulate::{load_scenario, report, write_options};
use crate::{signals, FigArgs, ScenarioArgs};
use ::control::report::activation_block;
use ::control::study::{mpc_scenario, MpcRequest};
use ::control::target::Target;
use clap::Args;
use scenario::write::Staging;
use std::path::PathBuf;

/// `bendprop control mpc`.
#[derive(Args, Debug)]
pub struct MpcArgs {
    /// Target CSV, header `t,mu,eps` (optional `w_mu,w_eps`), t within [0, t_end].
    #[arg(long, value_name = "FILE.csv")]
    pub target: PathBuf,
    #[command(flatten)]
    pub src: ScenarioArgs,
    /// Control interval DT [s]: a multiple of the output interval, 0 < DT <= H.
    #[arg(
        long,
        value_name = "DT",
        default_value_t = 0.05,
        allow_hyphen_values = true
    )]
    pub interval: f64,
    /// Receding horizon H [s] (<= the scenario's t_end).
    #[arg(
        long,
        value_name = "H",
        default_value_t = 0.2,
        allow_hyphen_values = true
    )]
    pub horizon: f64,
    /// Knots of each window's pwl controls (2 to 40), uniform over the window.
    #[arg(long, default_value_t = 4)]
    pub knots: usize,
    /// Levenberg-Marquardt iterations per interval (1 = real-time iteration).
    #[arg(long, default_value_t = 1)]
    pub iterations: usize,
    /// Relative tolerance of the ROM runs (dopri5).
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Output folder (default out/control-mpc).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fig: FigArgs,
}

fn lib_err(e: ::control::ControlError) -> CliError {
    CliError::Lib(e.into())
}

/// `bendprop control mpc`.
pub fn mpc_cmd(a: &MpcArgs) -> CliResult<i32> {
    let wo = write_options(&a.fig)?;
    let sc = load_scenario(&a.src, None)?;
    let req = MpcRequest {
        knots: a.knots,
        iterations: a.iterations,
        rtol: a.rtol,
        ..MpcRequest::new(a.interval, a.horizon)
    };
    // The request's checks before the target is read or a folder exists (usage errors).
    req.options(&sc).map_err(|e| match e {
        ::control::ControlError::BadInput { field, msg } => {
            CliError::usage(format!("--{field}"), msg)
        }
        other => lib_err(other),
    })?;
    let target = Target::read(&a.target, sc.t_end)?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/control-mpc"));
    let staging = Staging::begin(&dir)?;
    signals::install();
    let token = signals::token().clone();
    let st = mpc_scenario(&sc, &target, &req, Some(token), &mut |s| {
        eprintln!(
            "bendprop: control mpc: t {:.3} s  est mu {:.4} m eps {:.2} 1/m  objective {:.4e} ({} it)  reopt {:.3} s  full rod {:.3} s",
            s.t, s.estimate.q[0], s.estimate.q[1], s.objective, s.lm_iterations, s.reopt_seconds, s.full_seconds
        );
    })
    .map_err(lib_err)?;
    st.write(staging.path(), wo).map_err(lib_err)?;
    staging.commit()?;
    let res = &st.result;
    report(&st.rom, &dir.join("rom"));
    report(&res.full, &dir.join("full"));
    crate::print_stdout(&activation_block(&st.scenario))?;
    let n = res.steps.len().max(1) as f64;
    eprintln!(
        "bendprop: control mpc: {} ({} intervals, re-optimisation {:.3} s mean / {:.3} s max against the interval {} s), {:.2} s -> {}",
        res.reason, res.steps.len(), res.reopt_seconds / n,
        st.summary["reopt_seconds_max"].as_f64().unwrap_or(f64::NAN), a.interval, res.wall_seconds, dir.display()
    );
    if signals::token().is_cancelled() {
        return Ok(signals::interrupt_exit_code());
    }
    Ok(if res.completed { EXIT_OK } else { EXIT_RUN })
}
