//! The stable-step estimate against the measured limit:
//! `cargo run --release -p cosserat-full --example stable_dt [short|whole|tip]`.
//!
//! For the four built-in scenarios (written here as the scenario crate builds them) and for the
//! paper's two runs under the other damping laws, prints `FullRod::stable_dt()` and the largest
//! dt of position Verlet found stable by bisection (12 halvings of the log interval between
//! 2e-6 and 2e-3 s): `short` (default) = a 0.1 s run completes without a divergence stop
//! (non-finite state or strain bounds); `whole` = the same over the whole horizon; `tip` = the
//! whole run completes and its final tip lies within 1 mm of the dt = 1e-5 run (the criterion
//! of the first table of docs/full-model.md section 4). `T_END` replaces the horizon, `PEFRL`
//! bisects PEFRL instead, `ONLY=text` keeps the cases whose name contains it.

use cosserat_full::{simulate, FullModelConfig, FullRod, FullRun, InitialCurvature, StepperId};
use drag_muscle::{Schedule, StiffeningWave};
use rod_core::params::{DampingParams, DragParams};
use rod_core::run::{CancelToken, Never};

fn run(cfg: &FullModelConfig) -> FullRun {
    simulate(cfg, &mut Never, &CancelToken::new()).expect("valid")
}

fn wave(intercept: f64, slope: f64, beta: f64) -> StiffeningWave {
    StiffeningWave {
        alpha: Schedule::Affine { intercept, slope },
        beta: Schedule::Constant { value: beta },
        steepness: drag_muscle::activation::PAPER_STEEPNESS,
    }
}

/// The experiment cases of the scenario crate (paper Sec. V): drag x4, k = 1.65,
/// (mu, eps) = (0.124 m, 44.3 1/m), theta0 = 0.
fn experiment(slope: f64, beta: f64, t_end: f64) -> FullModelConfig {
    let mut c = FullModelConfig::bend_propagation();
    c.drag = DragParams {
        water_density: 1022.0,
        c_tan: 0.62,
        c_per: 20.26,
    };
    c.initial = InitialCurvature::Lorentzian {
        k: 1.65,
        mu: 0.124,
        eps: 44.3,
    };
    c.theta0 = 0.0;
    c.activation = wave(0.0, slope, beta).into();
    c.t_end = t_end;
    c
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "short".into());
    let t_env: Option<f64> = std::env::var("T_END").ok().and_then(|v| v.parse().ok());
    let stepper = if std::env::var("PEFRL").is_ok() {
        StepperId::Pefrl
    } else {
        StepperId::PositionVerlet
    };
    let rod = FullModelConfig::bend_propagation().rod;
    let nu = 0.01 / rod.rho_a(0.0);
    let mut cases: Vec<(String, FullModelConfig)> = vec![
        ("unfolding".into(), FullModelConfig::unfolding()),
        (
            "bend-propagation".into(),
            FullModelConfig::bend_propagation(),
        ),
        ("experiment-case-1".into(), experiment(0.04, 0.2, 5.0)),
        ("experiment-case-2".into(), experiment(0.16, 1.0, 1.25)),
    ];
    for (name, d) in [
        ("octopus", DampingParams::elastica_octopus()),
        ("mass(0.0306)", DampingParams::mass_proportional(nu, &rod)),
        ("none", DampingParams::none()),
    ] {
        cases.push((
            format!("unfolding {name}"),
            FullModelConfig::unfolding().with_damping(d),
        ));
        cases.push((
            format!("bend-propagation {name}"),
            FullModelConfig::bend_propagation().with_damping(d),
        ));
        cases.push((
            format!("experiment-case-2 {name}"),
            experiment(0.16, 1.0, 1.25).with_damping(d),
        ));
    }
    println!("criterion: {mode}, stepper {}", stepper.id());
    let only = std::env::var("ONLY").ok();
    for (name, mut base) in cases {
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        match (mode.as_str(), t_env) {
            (_, Some(t)) => base.t_end = t,
            ("short", None) => base.t_end = 0.1,
            _ => {}
        }
        let estimate = FullRod::new(&base).expect("valid").stable_dt();
        let tip_ref = if mode == "tip" {
            let r = run(&base.clone().with_stepper(StepperId::PositionVerlet, 1e-5));
            r.samples.last().map_or([f64::NAN; 2], |s| s.tip)
        } else {
            [f64::NAN; 2]
        };
        let stable = |dt: f64| {
            let mut cfg = base.clone().with_stepper(stepper, dt);
            // Sample on the step grid nearest to 1 ms.
            cfg.output_interval = (1e-3 / dt).round().max(1.0) * dt;
            let r = run(&cfg);
            if r.stop.id() != "completed" {
                return false;
            }
            if mode != "tip" {
                return true;
            }
            let tip = r.samples.last().map_or([f64::NAN; 2], |s| s.tip);
            ((tip[0] - tip_ref[0]).powi(2) + (tip[1] - tip_ref[1]).powi(2)).sqrt() < 1e-3
        };
        let (mut lo, mut hi) = (2e-6f64, 2e-3f64);
        if !stable(lo) {
            println!("{name:<30} estimate {estimate:.3e} s; unstable even at {lo:e} s");
            continue;
        }
        for _ in 0..12 {
            let mid = (lo * hi).sqrt();
            if stable(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        println!(
            "{name:<30} estimate {estimate:.3e} s, measured limit {lo:.3e} s (unstable at {hi:.3e} s): estimate / limit = {:.2}",
            estimate / lo
        );
    }
}
