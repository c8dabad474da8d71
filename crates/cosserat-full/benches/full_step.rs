//! `full_step`: one step of the full rod, N = 100, all forcings on (drag, damping, muscle
//! wave), for position Verlet (Table I literal damping) and PEFRL (Elastica octopus damping:
//! PEFRL's negative kicks cannot carry the literal damping, see the docs); position Verlet with
//! two forcing plug-ins (gravity, a tip load: the kick's plug-in path); and the whole
//! bend-propagation run (1.25 s, dt = 1e-5, 125 000 steps, sampling every 1 ms).

use cosserat_full::{simulate, FullModelConfig, FullRod, Gravity, StepperId, TipLoad};
use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::integrate::SplitStepper;
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};
use std::hint::black_box;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("full_step");
    let forced = FullModelConfig::bend_propagation()
        .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap())
        .with_forcing(TipLoad::new([0.0, -1e-4]).unwrap());
    for (name, cfg) in [
        (
            "position-verlet_n100",
            FullModelConfig::bend_propagation()
                .with_damping(DampingParams::table_i_literal())
                .with_stepper(StepperId::PositionVerlet, 1e-5),
        ),
        (
            "pefrl_n100",
            FullModelConfig::bend_propagation()
                .with_damping(DampingParams::elastica_octopus())
                .with_stepper(StepperId::Pefrl, 1e-5),
        ),
        ("position-verlet_n100_forcings", forced),
    ] {
        let stepper = cfg.stepper;
        let split = stepper.splitting();
        let mut rod = FullRod::new(&cfg).unwrap();
        let dt = cfg.dt;
        let mut k = 0u64;
        g.bench_function(name, |b| {
            b.iter(|| {
                // Restart every simulated second so the state stays in the paper's regime.
                if k == 100_000 {
                    rod = FullRod::new(&cfg).unwrap();
                    k = 0;
                }
                split.step(&mut rod, k as f64 * dt, dt);
                k += 1;
            });
            black_box(rod.state().x[100]);
        });
    }
    g.finish();
}

fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("full_run");
    g.sample_size(10);
    let cfg = FullModelConfig::bend_propagation();
    g.bench_function("bend_propagation_1.25s_verlet_dt1e-5", |b| {
        b.iter(|| {
            let r = simulate(&cfg, &mut Never, &CancelToken::new()).unwrap();
            black_box(r.samples.len())
        })
    });
    g.finish();
}

criterion_group!(benches, step, whole_run);
criterion_main!(benches);
