//! Runs a paper scenario and prints a summary: `cargo run --release -p cosserat-full --example
//! run_paper -- [bend-propagation|unfolding] [literal|octopus|mass:NU|none] [dt]
//! [position-verlet|pefrl]`. Environment: `N` (elements), `T_END` [s], `EVERY` (print every
//! n-th sample), `NODRAG` (drag off), `LOOSE` (no strain bounds), `UNIFORM` (r_tip = r_base).

use cosserat_full::{simulate, FullModelConfig, StepperId};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scenario = args.get(1).map_or("bend-propagation", |s| s.as_str());
    let damping = args.get(2).map_or("literal", |s| s.as_str());
    let dt: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-5);
    let stepper = args
        .get(4)
        .and_then(|s| StepperId::from_id(s))
        .unwrap_or(StepperId::PositionVerlet);
    let mut cfg = match scenario {
        "unfolding" => FullModelConfig::unfolding(),
        _ => FullModelConfig::bend_propagation(),
    };
    cfg.damping = match damping {
        "octopus" => DampingParams::elastica_octopus(),
        d if d.starts_with("mass:") => {
            DampingParams::mass_proportional(d[5..].parse().unwrap_or(1.0), &cfg.rod)
        }
        "none" => DampingParams::none(),
        _ => DampingParams::table_i_literal(),
    }
    .into();
    if std::env::var("NODRAG").is_ok() {
        cfg.drag = rod_core::params::DragParams::none();
    }
    if let Ok(n) = std::env::var("N") {
        cfg.n_elements = n.parse().expect("N");
    }
    if std::env::var("LOOSE").is_ok() {
        cfg.bounds.max_stretch = 1e9;
        cfg.bounds.max_shear = 1e9;
        cfg.bounds.max_bend_angle = 1e9;
    }
    if std::env::var("UNIFORM").is_ok() {
        cfg.rod.tip_radius = cfg.rod.base_radius;
    }
    if let Ok(t) = std::env::var("T_END") {
        cfg.t_end = t.parse().expect("T_END");
    }
    cfg = cfg.with_stepper(stepper, dt);
    let run = simulate(&cfg, &mut Never, &CancelToken::new()).expect("valid configuration");
    let first = &run.samples[0];
    let e0 = first.energy();
    let mut worst: f64 = 0.0;
    for s in &run.samples {
        worst = worst.max(s.balance_residual(first).abs());
    }
    println!(
        "{scenario} damping={damping} dt={dt} stepper={} stop={} ({}) steps={} wall={:.3}s us/step={:.3}",
        stepper.id(),
        run.stop.id(),
        run.stop.detail(),
        run.stats.steps,
        run.stats.wall_seconds,
        run.stats.wall_seconds / run.stats.steps.max(1) as f64 * 1e6
    );
    println!(
        "E0={e0:.6e} J, max |balance residual| = {worst:.3e} J ({:.3e} of E0)",
        worst / e0
    );
    for s in run.samples.iter().step_by(
        std::env::var("EVERY")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(50),
    ) {
        println!(
            "t={:.3} peak={:8.3} s_peak={:.4} tip=({:.4},{:.4}) T={:.3e} Ve={:.3e} Vr={:.3e} Dd={:.3e} Dg={:.3e} W={:.3e} res={:.2e}",
            s.t, s.peak_kappa, s.s_peak, s.tip[0], s.tip[1], s.kinetic, s.elastic, s.muscle,
            s.dissipated_damping, s.dissipated_drag, s.muscle_work, s.balance_residual(first)
        );
    }
}
