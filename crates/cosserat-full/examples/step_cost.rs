//! CPU time per step of the full rod (N = 100, bend propagation, all forcings on), measured by
//! the thread's on-CPU time (/proc/thread-self/schedstat, ns), so that other processes sharing
//! the cores do not inflate it: `cargo run --release -p cosserat-full --example step_cost`.

use cosserat_full::{FullModelConfig, FullRod, StepperId};
use rod_core::integrate::SplitStepper;
use rod_core::params::DampingParams;
use std::hint::black_box;

/// On-CPU time of this thread [s] (Linux), or wall time elsewhere.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map(|ns| ns * 1e-9)
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64())
        })
}

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(125_000);
    for (stepper, damping, name) in [
        (
            StepperId::PositionVerlet,
            DampingParams::table_i_literal(),
            "literal",
        ),
        (
            StepperId::Pefrl,
            DampingParams::elastica_octopus(),
            "octopus",
        ),
    ] {
        // ONLY=position-verlet (or pefrl) restricts the run to one stepper.
        if std::env::var("ONLY").is_ok_and(|o| o != stepper.id()) {
            continue;
        }
        let cfg = FullModelConfig::bend_propagation()
            .with_damping(damping)
            .with_stepper(stepper, 1e-5);
        let split = stepper.splitting();
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let mut rod = FullRod::new(&cfg).expect("valid");
            let c0 = cpu_seconds();
            for k in 0..steps {
                split.step(&mut rod, k as f64 * cfg.dt, cfg.dt);
            }
            let c1 = cpu_seconds();
            black_box(rod.state().x[100]);
            best = best.min((c1 - c0) / steps as f64);
        }
        println!(
            "{} ({name} damping, N = 100, all forcings): {:.3} us/step CPU (best of 3 x {steps} steps)",
            stepper.id(),
            best * 1e6
        );
    }
}
