//! What a control run reports, written once for the CLI, the Python bindings and library users:
//! the `[activation]` block of a scenario's TOML, a run's (mu, eps) at target times, the files
//! of a control folder (interface.md: `controls.csv`, `iterations.csv`, `scenario.toml`, `rom/`,
//! `full/`, `summary.json`) and the outcome objects of `summary.json`.

use crate::deliver::{DeliverResult, Delivery};
use crate::error::Result;
use crate::family::{Controls, Family};
use crate::mpc::MpcResult;
use crate::optim::IterationRecord;
use crate::target::Target;
use crate::track::{tracking_rms, TrackResult};
use scenario::write::{json_bytes, json_num, num, write_atomic, write_run_dir, WriteOptions};
use scenario::{ModelRun, RunOptions, Scenario};
use std::path::Path;

/// The activation block of a scenario TOML (`[activation]` to the next section), as
/// `scenario show` prints it.
pub fn activation_block(sc: &Scenario) -> String {
    let text = sc.to_toml();
    let mut out = String::new();
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with('[') {
            inside = line == "[activation]";
        }
        if inside {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// mu, eps of a run linearly interpolated at the target times (the last sample held after
/// the run's end; NaN for a run without samples).
pub fn at_times(run: &ModelRun, t: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = &run.samples;
    if s.is_empty() {
        return (vec![f64::NAN; t.len()], vec![f64::NAN; t.len()]);
    }
    let mut mu = Vec::with_capacity(t.len());
    let mut eps = Vec::with_capacity(t.len());
    for &x in t {
        let i = s.partition_point(|p| p.t < x);
        let (m, e) = if i == 0 {
            (s[0].mu, s[0].eps)
        } else if i >= s.len() {
            (s[s.len() - 1].mu, s[s.len() - 1].eps)
        } else {
            let (a, b) = (&s[i - 1], &s[i]);
            let w = (x - a.t) / (b.t - a.t);
            (a.mu + w * (b.mu - a.mu), a.eps + w * (b.eps - a.eps))
        };
        mu.push(m);
        eps.push(e);
    }
    (mu, eps)
}

/// The rows (t [s], alpha [m], beta [-]) of `controls.csv`: every output interval over
/// [0, t_end] of `sc`, beta as the wave applies it (clamped into [0, 1]).
pub fn controls_rows(sc: &Scenario, c: &Controls) -> Result<Vec<[f64; 3]>> {
    let w = c.wave()?;
    let n = (sc.t_end / sc.output_interval).round() as usize;
    Ok((0..=n)
        .map(|k| {
            let t = (k as f64 * sc.output_interval).min(sc.t_end);
            [t, w.alpha.eval(t), w.beta.eval(t).clamp(0.0, 1.0)]
        })
        .collect())
}

/// `controls.csv`: `t,alpha,beta` ([`controls_rows`]: t [s], alpha [m], beta [-]).
pub fn controls_csv(sc: &Scenario, c: &Controls) -> Result<String> {
    let mut s = String::from("t,alpha,beta\n");
    for [t, a, b] in controls_rows(sc, c)? {
        s.push_str(&format!("{},{},{}\n", num(t), num(a), num(b)));
    }
    Ok(s)
}

/// `iterations.csv`: `iteration,objective,gradient_norm,constraint_violation,step`, one row
/// per record.
pub fn iterations_csv(hist: &[IterationRecord]) -> String {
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

/// The outcome object of a run in `summary.json`: `stop_reason`, `t_reached` [s], `mu_final`
/// [m] (the last sample's; for the full rod its projection), `eps_min` [1/m] (over the
/// samples, NaN samples skipped), and with a target `tracking_rms_mu` [m], `tracking_rms_eps`
/// [1/m] ([`tracking_rms`] at the target times).
pub fn outcome(run: &ModelRun, target: Option<&Target>) -> serde_json::Value {
    let last = run.samples.last();
    let mut j = serde_json::json!({
        "stop_reason": run.stop.id(),
        "t_reached": json_num(run.t_reached),
        "mu_final": json_num(last.map_or(f64::NAN, |s| s.mu)),
        "eps_min": json_num(eps_min(run)),
        "units": {"mu": "m", "eps": "1/m"},
    });
    if let Some(target) = target {
        let (mu, eps) = at_times(run, &target.t);
        let (rm, re) = tracking_rms(target, &mu, &eps);
        j["tracking_rms_mu"] = json_num(rm);
        j["tracking_rms_eps"] = json_num(re);
    }
    j
}

/// The smallest eps [1/m] over a run's samples (NaN samples skipped; +inf without samples).
pub fn eps_min(run: &ModelRun) -> f64 {
    run.samples
        .iter()
        .map(|s| s.eps)
        .fold(f64::INFINITY, f64::min)
}

/// The number of knots of a control for `summary.json` (0 for the families without knots).
pub fn knots(c: &Controls) -> usize {
    match &c.family {
        Family::Pwl { knots } => knots.len(),
        _ => 0,
    }
}

/// The parameters of a control by name for `summary.json`.
pub fn parameters(c: &Controls) -> serde_json::Value {
    let m: serde_json::Map<String, serde_json::Value> = c
        .family
        .param_names()
        .into_iter()
        .zip(&c.p)
        .map(|(n, v)| (n, json_num(*v)))
        .collect();
    serde_json::Value::Object(m)
}

/// The optimised controls run in both models: the scenario with their wave as its activation,
/// the ROM run and the full rod's.
#[derive(Debug, Clone)]
pub struct ControlRuns {
    /// The input scenario with the optimised activation (what `scenario.toml` holds).
    pub scenario: Scenario,
    /// The ROM run.
    pub rom: ModelRun,
    /// The full rod's run (its mu, eps the projection).
    pub full: ModelRun,
}

impl ControlRuns {
    /// (scenario, ROM run, full rod's run) by reference.
    pub fn parts(&self) -> (&Scenario, &ModelRun, &ModelRun) {
        (&self.scenario, &self.rom, &self.full)
    }
}

/// Runs control `c` over `sc`'s horizon in the ROM and the full rod.
pub fn run_both(sc: &Scenario, c: &Controls, opts: &RunOptions) -> Result<ControlRuns> {
    let mut sc_opt = sc.clone();
    sc_opt.activation = Some(c.wave()?);
    let rom = scenario::run_rom(&sc_opt, opts)?;
    let full = scenario::run_full(&sc_opt, opts)?;
    Ok(ControlRuns {
        scenario: sc_opt,
        rom,
        full,
    })
}

/// Writes a control folder into `dir` (a staging folder): `rom/` and `full/` as `simulate`
/// writes them, `scenario.toml`, `controls.csv`, `iterations.csv` and `summary.json` (last).
pub fn write_folder(
    dir: &Path,
    runs: &ControlRuns,
    c: &Controls,
    history: &[IterationRecord],
    summary: &serde_json::Value,
    wo: WriteOptions,
) -> Result<()> {
    write_folder_parts(dir, runs.parts(), c, history, summary, wo)
}

/// [`write_folder`] with the scenario, the ROM run and the full rod's run given apart (a
/// caller that holds them in other structures need not assemble a [`ControlRuns`]).
pub fn write_folder_parts(
    dir: &Path,
    (sc, rom, full): (&Scenario, &ModelRun, &ModelRun),
    c: &Controls,
    history: &[IterationRecord],
    summary: &serde_json::Value,
    wo: WriteOptions,
) -> Result<()> {
    write_run_dir(&dir.join("rom"), sc, rom, wo)?;
    write_run_dir(&dir.join("full"), sc, full, wo)?;
    write_atomic(&dir.join("scenario.toml"), sc.to_toml().as_bytes())?;
    write_atomic(&dir.join("controls.csv"), controls_csv(sc, c)?.as_bytes())?;
    write_atomic(
        &dir.join("iterations.csv"),
        iterations_csv(history).as_bytes(),
    )?;
    write_atomic(&dir.join("summary.json"), &json_bytes(summary))?;
    Ok(())
}

/// `summary.json` of `control track` (interface.md's fields, plus `parameters`, `scenario`,
/// `target_rows`, `weights`).
pub fn track_summary(
    sc: &Scenario,
    res: &TrackResult,
    target: &Target,
    runs: &ControlRuns,
) -> serde_json::Value {
    serde_json::json!({
        "problem": "track",
        "scenario": sc.name,
        "family": res.controls.family.id(),
        "knots": knots(&res.controls),
        "parameters": parameters(&res.controls),
        "objective": json_num(res.lm.objective),
        "iterations": res.lm.iterations,
        "converged": res.lm.converged,
        "reason": res.lm.reason,
        "wall_seconds": json_num(res.wall_seconds),
        "target_rows": target.t.len(),
        "weights": if target.w_mu.is_some() { "columns" } else { "dimensionless (mu / L0, eps / mean target eps)" },
        "rom_outcome": outcome(&runs.rom, Some(target)),
        "full_outcome": outcome(&runs.full, Some(target)),
    })
}

/// A run's outcome judged against a delivery: [`outcome`] plus `delivered` (mu_final >=
/// s_target and eps_min >= eps_min, exactly).
pub fn delivery_outcome(run: &ModelRun, d: &Delivery) -> serde_json::Value {
    let mut o = outcome(run, None);
    let (mu, em) = (o["mu_final"].as_f64(), o["eps_min"].as_f64());
    let met = matches!((mu, em), (Some(m), Some(e)) if m >= d.s_target && e >= d.eps_min);
    o["delivered"] = met.into();
    o
}

/// `summary.json` of `control deliver`: interface.md's fields (`objective` is the effort
/// int int u^2 ds dt [m s]), the delivery, the optimiser's counts (`gradients`: sensitivity
/// runs, `plain_runs`: line-search trials) and its final KKT quantities.
pub fn deliver_summary(
    sc: &Scenario,
    d: &Delivery,
    res: &DeliverResult,
    runs: &ControlRuns,
) -> serde_json::Value {
    serde_json::json!({
        "problem": "deliver",
        "scenario": sc.name,
        "family": res.controls.family.id(),
        "knots": knots(&res.controls),
        "parameters": parameters(&res.controls),
        "delivery": {"s_target": json_num(d.s_target), "t_final": json_num(d.t_final), "eps_min": json_num(d.eps_min)},
        "objective": json_num(res.effort),
        "objective_definition": "effort int_0^t_final int_0^L0 u^2 ds dt [m s]",
        "method": res.method.id(),
        "iterations": res.iterations,
        "outer_iterations": res.outer_iterations,
        "gradients": res.gradients,
        "plain_runs": res.runs,
        "final_rtol": json_num(res.final_rtol),
        "converged": res.converged,
        "reason": res.reason,
        "kkt": json_num(res.kkt),
        "violation": json_num(res.violation),
        "complementarity": json_num(res.complementarity),
        "terminal_multiplier": json_num(res.terminal_multiplier),
        "active_path_samples": res.active_path_samples,
        "path_samples": res.path_samples,
        "wall_seconds": json_num(res.wall_seconds),
        "rom_outcome": delivery_outcome(&runs.rom, d),
        "full_outcome": delivery_outcome(&runs.full, d),
    })
}

/// The columns of `mpc.csv`, one row per interval: t, t_next [s]; the state estimate mu_est
/// [m], eps_est [1/m], mu_rate [m/s], eps_rate [1/(m s)]; target_rows in the window, the
/// window's objective, lm_iterations, reopt_seconds, full_seconds [s]; the applied alpha [m],
/// beta [-] at t_next; the ROM's one-step prediction mu_predicted, eps_predicted and the full
/// rod's outcome mu_full, eps_full at t_next.
pub const MPC_COLUMNS: [&str; 17] = [
    "t",
    "t_next",
    "mu_est",
    "eps_est",
    "mu_rate",
    "eps_rate",
    "target_rows",
    "objective",
    "lm_iterations",
    "reopt_seconds",
    "full_seconds",
    "alpha",
    "beta",
    "mu_predicted",
    "eps_predicted",
    "mu_full",
    "eps_full",
];

/// The rows of `mpc.csv` ([`MPC_COLUMNS`]; the counts as f64).
pub fn mpc_rows(res: &MpcResult) -> Vec<[f64; 17]> {
    res.steps
        .iter()
        .map(|st| {
            [
                st.t,
                st.t_next,
                st.estimate.q[0],
                st.estimate.q[1],
                st.estimate.qd[0],
                st.estimate.qd[1],
                st.target_rows as f64,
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
            ]
        })
        .collect()
}

/// `mpc.csv` ([`MPC_COLUMNS`], [`mpc_rows`]; target_rows as an integer).
pub fn mpc_csv(res: &MpcResult) -> String {
    let mut s = MPC_COLUMNS.join(",");
    s.push('\n');
    for row in mpc_rows(res) {
        let cells: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(k, v)| {
                if k == 6 {
                    (*v as usize).to_string()
                } else {
                    num(*v)
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// `summary.json` of `control mpc`: interface.md's fields (`objective` the last window's,
/// `iterations` the intervals, `converged` the loop completed, `knots` per window,
/// `parameters` the applied history's knots), the request, the timing
/// (`reopt_seconds_mean`, `reopt_seconds_max` against `interval`, `full_rod_seconds`), and the
/// outcomes against the target: `full_outcome` the closed loop, `rom_outcome` the ROM run
/// from t = 0 with the applied history.
pub fn mpc_summary(
    sc: &Scenario,
    req: &crate::study::MpcRequest,
    res: &MpcResult,
    target: &Target,
    rom: &ModelRun,
) -> serde_json::Value {
    let n = res.steps.len().max(1) as f64;
    let worst = res
        .steps
        .iter()
        .map(|s| s.reopt_seconds)
        .fold(0.0, f64::max);
    serde_json::json!({
        "problem": "mpc",
        "scenario": sc.name,
        "family": "pwl",
        "knots": req.knots,
        "parameters": parameters(&res.applied),
        "interval": json_num(req.interval),
        "horizon": json_num(req.horizon),
        "iterations_per_interval": req.iterations,
        "objective": json_num(res.steps.last().map_or(f64::NAN, |s| s.objective)),
        "iterations": res.steps.len(),
        "converged": res.completed,
        "reason": res.reason,
        "wall_seconds": json_num(res.wall_seconds),
        "reopt_seconds_mean": json_num(res.reopt_seconds / n),
        "reopt_seconds_max": json_num(worst),
        "full_rod_seconds": json_num(res.full_seconds),
        "target_rows": target.t.len(),
        "rom_outcome": outcome(rom, Some(target)),
        "full_outcome": outcome(&res.full, Some(target)),
    })
}
