//! Largest stable time step of the paper's runs, by bisection: `cargo run --release -p
//! cosserat-full --example stable_dt`. A dt is stable when the whole run (bend propagation
//! 1.25 s and unfolding, shortened by T_END if set) completes without a divergence stop
//! (non-finite state or strain bounds) and its final tip lies within 1 mm of the dt = 1e-5 run.

use cosserat_full::{simulate, FullModelConfig, FullRun, StepperId};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};

fn run(cfg: &FullModelConfig) -> FullRun {
    simulate(cfg, &mut Never, &CancelToken::new()).expect("valid")
}

fn stable(base: &FullModelConfig, stepper: StepperId, dt: f64, tip_ref: [f64; 2]) -> bool {
    let mut cfg = base.clone().with_stepper(stepper, dt);
    // Sample on the step grid nearest to 1 ms.
    cfg.output_interval = (1e-3 / dt).round().max(1.0) * dt;
    let r = run(&cfg);
    if r.stop.id() != "completed" {
        return false;
    }
    let tip = r.samples.last().map_or([f64::NAN; 2], |s| s.tip);
    ((tip[0] - tip_ref[0]).powi(2) + (tip[1] - tip_ref[1]).powi(2)).sqrt() < 1e-3
}

fn main() {
    let t_end: Option<f64> = std::env::var("T_END").ok().and_then(|v| v.parse().ok());
    let rod = FullModelConfig::bend_propagation().rod;
    let nu = 0.01 / rod.rho_a(0.0);
    let laws = [
        ("table-i-literal", DampingParams::table_i_literal()),
        ("elastica-octopus", DampingParams::elastica_octopus()),
        (
            "mass-proportional(nu = 0.0306 1/s)",
            DampingParams::mass_proportional(nu, &rod),
        ),
        ("none", DampingParams::none()),
    ];
    for (scenario, base) in [
        ("bend-propagation", FullModelConfig::bend_propagation()),
        ("unfolding", FullModelConfig::unfolding()),
    ] {
        for (name, d) in &laws {
            let mut base = base.clone().with_damping(*d);
            if let Some(t) = t_end {
                base.t_end = t;
            }
            let reference = run(&base.clone().with_stepper(StepperId::PositionVerlet, 1e-5));
            let tip_ref = reference.samples.last().map_or([f64::NAN; 2], |s| s.tip);
            for stepper in [StepperId::PositionVerlet, StepperId::Pefrl] {
                let (mut lo, mut hi) = (2e-6f64, 2e-3f64);
                if !stable(&base, stepper, lo, tip_ref) {
                    println!(
                        "{scenario} {name} {}: unstable even at dt = {lo:e}",
                        stepper.id()
                    );
                    continue;
                }
                for _ in 0..12 {
                    let mid = (lo * hi).sqrt();
                    if stable(&base, stepper, mid, tip_ref) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                println!(
                    "{scenario} {name} {}: largest stable dt = {lo:.3e} s (unstable at {hi:.3e} s)",
                    stepper.id()
                );
            }
        }
    }
}
