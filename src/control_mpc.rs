//! `bendprop control mpc`: model-predictive control of the full rod with the ROM
//! (`control::mpc` does the work; see docs/control.md, "MPC").

use crate::error::{CliError, CliResult, EXIT_OK, EXIT_RUN};
use crate::simulate::{load_scenario, report, write_options};
use crate::{signals, FigArgs, ScenarioArgs};
use ::control::family::{Controls, Family, Limits};
use ::control::mpc::{mpc, MpcOptions, MpcResult};
use ::control::report::{activation_block, controls_csv, iterations_csv, outcome};
use ::control::sensitivity::Integration;
use ::control::target::Target;
use clap::Args;
use scenario::write::{json_bytes, json_num, num, write_atomic, write_run_dir, Staging};
use scenario::RunOptions;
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

/// mpc.csv: one row per interval (estimate, re-optimisation, applied controls, prediction).
fn mpc_csv(res: &MpcResult) -> String {
    let mut s = String::from(
        "t,t_next,mu_est,eps_est,mu_rate,eps_rate,target_rows,objective,lm_iterations,reopt_seconds,full_seconds,alpha,beta,mu_predicted,eps_predicted,mu_full,eps_full\n",
    );
    for st in &res.steps {
        let f = [
            st.t,
            st.t_next,
            st.estimate.q[0],
            st.estimate.q[1],
            st.estimate.qd[0],
            st.estimate.qd[1],
        ];
        let g = [
            st.objective,
            st.lm_iterations as f64,
            st.reopt_seconds,
            st.full_seconds,
            st.applied_end[0],
            st.applied_end[1],
            st.predicted[0],
            st.predicted[1],
            st.actual[0],
            st.actual[1],
        ];
        let row: Vec<String> = f
            .iter()
            .map(|v| num(*v))
            .chain([st.target_rows.to_string()])
            .chain(g.iter().map(|v| num(*v)))
            .collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// `bendprop control mpc`.
pub fn mpc_cmd(a: &MpcArgs) -> CliResult<i32> {
    let wo = write_options(&a.fig)?;
    let sc = load_scenario(&a.src, None)?;
    if !(a.rtol.is_finite() && (1e-14..=1e-2).contains(&a.rtol)) {
        return Err(CliError::usage(
            "--rtol",
            format!("must lie in [1e-14, 1e-2], got {}", a.rtol),
        ));
    }
    let mut opts = MpcOptions::new(&sc, a.interval, a.horizon);
    opts.knots = a.knots;
    opts.iterations = a.iterations;
    opts.integration = Integration {
        rtol: a.rtol,
        atol: a.rtol,
        ..opts.integration
    };
    opts.validate(&sc).map_err(|e| match e {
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
    let length = sc.rod.length;
    let lim = Limits::defaults(length, sc.t_end);
    let family = Family::pwl_uniform(a.knots.max(2), sc.t_end).map_err(lib_err)?;
    let initial =
        Controls::from_wave(family, sc.activation.as_ref(), length, &lim).map_err(lib_err)?;
    let res = mpc(&sc, &target, &initial, &opts, signals::token(), &mut |s| {
        eprintln!(
            "bendprop: control mpc: t {:.3} s  est mu {:.4} m eps {:.2} 1/m  objective {:.4e} ({} it)  reopt {:.3} s  full rod {:.3} s",
            s.t, s.estimate.q[0], s.estimate.q[1], s.objective, s.lm_iterations, s.reopt_seconds, s.full_seconds
        );
    })
    .map_err(lib_err)?;
    let mut sc_app = sc.clone();
    sc_app.activation = Some(res.applied.wave().map_err(lib_err)?);
    let rom = scenario::run_rom(&sc_app, &RunOptions::with_cancel(signals::token().clone()))?;
    let d = staging.path();
    write_run_dir(&d.join("rom"), &sc_app, &rom, wo)?;
    write_run_dir(&d.join("full"), &sc_app, &res.full, wo)?;
    write_atomic(&d.join("scenario.toml"), sc_app.to_toml().as_bytes())?;
    write_atomic(
        &d.join("controls.csv"),
        controls_csv(&sc_app, &res.applied)
            .map_err(lib_err)?
            .as_bytes(),
    )?;
    let hist: Vec<_> = res.steps.iter().map(|s| s.record()).collect();
    write_atomic(&d.join("iterations.csv"), iterations_csv(&hist).as_bytes())?;
    write_atomic(&d.join("mpc.csv"), mpc_csv(&res).as_bytes())?;
    let n = res.steps.len().max(1) as f64;
    let worst = res
        .steps
        .iter()
        .map(|s| s.reopt_seconds)
        .fold(0.0, f64::max);
    let j = serde_json::json!({
        "problem": "mpc",
        "scenario": sc.name,
        "family": "pwl",
        "knots": a.knots,
        "interval": json_num(a.interval),
        "horizon": json_num(a.horizon),
        "iterations_per_interval": a.iterations,
        "objective": json_num(res.steps.last().map_or(f64::NAN, |s| s.objective)),
        "iterations": res.steps.len(),
        "converged": res.completed,
        "reason": res.reason,
        "wall_seconds": json_num(res.wall_seconds),
        "reopt_seconds_mean": json_num(res.reopt_seconds / n),
        "reopt_seconds_max": json_num(worst),
        "full_rod_seconds": json_num(res.full_seconds),
        "target_rows": target.t.len(),
        "rom_outcome": outcome(&rom, Some(&target)),
        "full_outcome": outcome(&res.full, Some(&target)),
    });
    write_atomic(&d.join("summary.json"), &json_bytes(&j))?;
    staging.commit()?;
    report(&rom, &dir.join("rom"));
    report(&res.full, &dir.join("full"));
    crate::print_stdout(&activation_block(&sc_app))?;
    eprintln!(
        "bendprop: control mpc: {} ({} intervals, re-optimisation {:.3} s mean / {:.3} s max against the interval {} s), {:.2} s -> {}",
        res.reason, res.steps.len(), res.reopt_seconds / n, worst, a.interval, res.wall_seconds, dir.display()
    );
    if signals::token().is_cancelled() {
        return Ok(signals::interrupt_exit_code());
    }
    Ok(if res.completed { EXIT_OK } else { EXIT_RUN })
}
