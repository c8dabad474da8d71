//! CPU time per step of the full rod (N = 100, bend propagation: drag, damping and the muscle
//! wave on), measured by the thread's on-CPU time (/proc/thread-self/schedstat, ns), so that
//! other processes sharing the cores do not inflate it:
//! `cargo run --release -p cosserat-full --example step_cost [STEPS]`.
//!
//! Lines: each stepper without forcing plug-ins (the fast path), position Verlet with two
//! plug-ins (gravity and a tip load), and the whole run through `simulate` (sampling every
//! 1 ms, divergence checks, the cancellation token read at every step) per step.
//! `ONLY=position-verlet` (or `pefrl`, `forcings`, `simulate`, `sampling`) restricts it to one
//! line. `sampling`: the bend-propagation run at the `auto` step 1e-3/8 s with 1 ms samples
//! against the same run with two samples, wall time (best of 5 each, interleaved), whose
//! difference per sample is the cost of a sample (survey, divergence check, profiles).

use cosserat_full::{simulate, FullModelConfig, FullRod, Gravity, StepperId, TipLoad};
use rod_core::integrate::SplitStepper;
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};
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
    let only = |id: &str| std::env::var("ONLY").map_or(true, |o| o == id);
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
        if !only(stepper.id()) {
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
    if only("forcings") {
        let cfg = FullModelConfig::bend_propagation()
            .with_forcing(Gravity::new([0.0, -9.81], 1022.0).expect("valid"))
            .with_forcing(TipLoad::new([0.0, -1e-4]).expect("valid"));
        let split = cfg.stepper.splitting();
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
            "position-verlet (literal damping, N = 100, + gravity + tip load plug-ins): {:.3} us/step CPU (best of 3 x {steps} steps)",
            best * 1e6
        );
    }
    if only("simulate") {
        let cfg = FullModelConfig::bend_propagation();
        let mut best = f64::INFINITY;
        let mut n = 0;
        for _ in 0..3 {
            let c0 = cpu_seconds();
            let r = simulate(&cfg, &mut Never, &CancelToken::new()).expect("valid");
            let c1 = cpu_seconds();
            n = r.stats.steps;
            best = best.min((c1 - c0) / n as f64);
        }
        println!(
            "simulate (bend propagation 1.25 s, sampling every 1 ms, token read every step): {:.3} us/step CPU (best of 3 x {n} steps)",
            best * 1e6
        );
    }
    if only("sampling") {
        let base =
            FullModelConfig::bend_propagation().with_stepper(StepperId::PositionVerlet, 1e-3 / 8.0);
        let mut sparse = base.clone();
        sparse.output_interval = base.t_end;
        let (mut dense_best, mut sparse_best) = (f64::INFINITY, f64::INFINITY);
        let (mut n_dense, mut steps) = (0, 0);
        for _ in 0..5 {
            let r = simulate(&base, &mut Never, &CancelToken::new()).expect("valid");
            dense_best = dense_best.min(r.stats.wall_seconds);
            n_dense = r.samples.len();
            steps = r.stats.steps;
            let r = simulate(&sparse, &mut Never, &CancelToken::new()).expect("valid");
            sparse_best = sparse_best.min(r.stats.wall_seconds);
        }
        println!(
            "simulate at dt = 1e-3/8 ({steps} steps): {:.2} ms with {n_dense} samples, {:.2} ms with 2: {:.3} us/step, {:.2} us/sample (wall, best of 5)",
            dense_best * 1e3,
            sparse_best * 1e3,
            sparse_best / steps as f64 * 1e6,
            (dense_best - sparse_best) / (n_dense - 2) as f64 * 1e6
        );
    }
}
