//! Accuracy and cost of larger steps on the paper's bend-propagation run (literal damping):
//! `cargo run --release -p cosserat-full --example large_dt`. For each dt, the largest
//! |d mu| and |d eps| / eps against dt = 2.5e-6 over samples every 10 ms (fit crate, k = 1.2),
//! and the wall time of the run.

use cosserat_full::{simulate, FullModelConfig, FullRun, StepperId};
use fit::{project_lorentz_series, Gain, ProjectOptions, Samples};
use rod_core::run::{CancelToken, Never};

fn mu_eps(r: &FullRun) -> Vec<(f64, f64)> {
    let frames: Vec<Samples> = r
        .samples
        .iter()
        .step_by(10)
        .map(|s| Samples::with_weights(r.s_internal.clone(), s.kappa.clone(), r.weights.clone()))
        .collect::<Result<_, _>>()
        .expect("finite");
    project_lorentz_series(&frames, Gain::Fixed(1.2), &ProjectOptions::default())
        .into_iter()
        .map(|f| f.map_or((f64::NAN, f64::NAN), |f| (f.mu, f.eps)))
        .collect()
}

fn main() {
    let run = |dt: f64| {
        let cfg = FullModelConfig::bend_propagation().with_stepper(StepperId::PositionVerlet, dt);
        simulate(&cfg, &mut Never, &CancelToken::new()).expect("valid")
    };
    let reference = mu_eps(&run(2.5e-6));
    for dt in [1e-5, 2e-5, 5e-5, 1e-4, 2e-4] {
        let r = run(dt);
        let me = mu_eps(&r);
        let (mut dm, mut de) = (0.0f64, 0.0f64);
        for (a, b) in me.iter().zip(&reference) {
            dm = dm.max((a.0 - b.0).abs());
            de = de.max(((a.1 - b.1) / b.1).abs());
        }
        println!(
            "dt = {dt:.1e}: {} steps, wall {:.1} ms, stop {}, max |d mu| = {dm:.2e} m, max |d eps|/eps = {de:.2e}",
            r.stats.steps,
            r.stats.wall_seconds * 1e3,
            r.stop.id()
        );
    }
}
