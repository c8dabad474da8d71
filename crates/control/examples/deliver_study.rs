//! The paper's question with numbers (docs/control.md, "Deliver"): against the best
//! constant-speed cell of the control map (alpha = v0 t, beta = beta0 on the sweep's grid
//! v0/L0 = 0.1:2.0:20, beta0 = 0:1:21, same damping, horizon t_f), how much effort does the
//! optimised schedule save for the same delivery, what does its front speed look like, and
//! what does the full rod do with both controls.
//!
//! ```sh
//! cargo run --release -p control --example deliver_study -- DAMPING S_TARGET T_FINAL EPS_MIN KNOTS [DT] [map]
//! # e.g. table-i-literal 0.1 0.5 57 4 0.01
//! ```
//!
//! DAMPING: `table-i-literal` or `elastica-octopus`; DT the output interval [s] (the path
//! constraint's samples; default the scenario's 1 ms); `map` only prints the map's best cell.

use control::deliver::{best_cell, constant_speed_map, deliver, DeliverOptions, Delivery};
use control::family::{Controls, Family};
use control::report::{eps_min, run_both};
use control::sensitivity::{Integration, RomProblem};
use scenario::schema::{DampingPreset, DampingSpec};
use scenario::RunOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 5 {
        return Err("usage: DAMPING S_TARGET T_FINAL EPS_MIN KNOTS [DT] [map]".into());
    }
    let mut sc = scenario::Scenario::builtin("bend-propagation")?;
    sc.damping = DampingSpec::preset(match a[0].as_str() {
        "table-i-literal" => DampingPreset::TableILiteral,
        "elastica-octopus" => DampingPreset::ElasticaOctopus,
        o => return Err(format!("unknown damping {o}").into()),
    });
    let (s_target, t_final, eps_bend): (f64, f64, f64) =
        (a[1].parse()?, a[2].parse()?, a[3].parse()?);
    let knots: usize = a[4].parse()?;
    if let Some(dt) = a.get(5).and_then(|s| s.parse::<f64>().ok()) {
        sc.output_interval = dt;
    }
    sc.set_t_end(t_final)?;
    let l0 = sc.rod.length;
    let prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?)?;
    let d = Delivery::new(s_target, t_final, eps_bend, l0, sc.initial.eps0)?;
    let dt = sc.output_interval;
    let integ = Integration::at(1e-8);
    let v: Vec<f64> = (0..20).map(|i| 0.1 + 1.9 * i as f64 / 19.0).collect();
    let b: Vec<f64> = (0..21).map(|i| i as f64 / 20.0).collect();
    let t0 = std::time::Instant::now();
    let cells = constant_speed_map(&prob, &d, &v, &b, dt, &integ)?;
    let n_ok = cells.iter().filter(|c| c.delivered).count();
    println!(
        "damping {}: delivery s_target {s_target} m by t_f {t_final} s, eps >= {eps_bend} 1/m",
        a[0]
    );
    println!(
        "map: {} cells, {n_ok} deliver ({:.1} s)",
        cells.len(),
        t0.elapsed().as_secs_f64()
    );
    let Some(best) = best_cell(&cells).cloned() else {
        let far = cells
            .iter()
            .filter(|c| c.eps_min >= eps_bend)
            .map(|c| c.mu_final)
            .fold(f64::NAN, f64::max);
        println!("no cell delivers; farthest mu(t_f) with eps >= eps_min: {far} m");
        return Ok(());
    };
    println!(
        "best cell: v0/L0 {:.4} 1/s, beta0 {:.2}: effort {:.6e} m s, ROM mu(t_f) {:.5} m, eps_min {:.3} 1/m",
        best.v0_over_l0, best.beta0, best.effort, best.mu_final, best.eps_min
    );
    if a.iter().any(|s| s == "map") {
        return Ok(());
    }
    let cell = Controls::new(
        Family::Constant,
        vec![0.0, best.v0_over_l0 * l0, best.beta0],
    )?;
    let ropts = RunOptions::default();
    let rc = run_both(&sc, &cell, &ropts)?;
    let last = |r: &scenario::ModelRun| r.samples.last().map_or(f64::NAN, |s| s.mu);
    println!(
        "best cell in both models: ROM mu_final {:.5} m eps_min {:.3} 1/m | full rod (projected) mu_final {:.5} m eps_min {:.3} 1/m",
        last(&rc.rom), eps_min(&rc.rom), last(&rc.full), eps_min(&rc.full)
    );
    let mut opts = DeliverOptions::defaults(l0, t_final, dt);
    opts.integration = integ;
    let fam = Family::pwl_uniform(knots, t_final)?;
    let start = Controls::from_wave(fam, Some(&cell.wave()?), l0, &opts.limits)?;
    let res = deliver(&prob, &d, &start, &opts, &mut |r| {
        eprintln!(
            "  it {:>3} effort {:.6e} pg {:.2e} viol {:.2e}",
            r.iteration, r.objective, r.gradient_norm, r.constraint_violation
        )
    })?;
    println!(
        "deliver pwl {knots}: {} ({}), {} iterations, {} outer, {} gradients, {} plain runs, {:.1} s wall; kkt {:.2e} violation {:.2e}, final rtol {:.0e}",
        if res.converged { "converged" } else { "NOT converged" },
        res.reason, res.iterations, res.outer_iterations, res.gradients, res.runs, res.wall_seconds, res.kkt, res.violation, res.final_rtol
    );
    println!(
        "optimum: effort {:.6e} m s, saving {:.1} % against the best cell; ROM mu(t_f) {:.5} m, eps_min {:.3} 1/m; terminal multiplier {:.3e}, active path samples {}",
        res.effort,
        100.0 * (1.0 - res.effort / best.effort),
        res.mu_final,
        res.eps_min,
        res.terminal_multiplier,
        res.active_path_samples
    );
    let w = res.controls.wave()?;
    println!("profile: t [s], alpha [m], alpha' [m/s], beta [-]");
    for k in 0..=20 {
        let t = t_final * k as f64 / 20.0;
        println!(
            "  {t:.4} {:.5} {:.5} {:.4}",
            w.alpha.eval(t),
            w.alpha.rate(t),
            w.beta.eval(t)
        );
    }
    let ro = run_both(&sc, &res.controls, &ropts)?;
    println!(
        "optimum in both models: ROM mu_final {:.5} m eps_min {:.3} 1/m | full rod (projected) mu_final {:.5} m eps_min {:.3} 1/m",
        last(&ro.rom), eps_min(&ro.rom), last(&ro.full), eps_min(&ro.full)
    );
    Ok(())
}
