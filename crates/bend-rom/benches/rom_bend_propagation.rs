//! The paper's 1.25 s bend-propagation run (Table I, literal damping) with the default
//! integrator (dopri5, rtol = atol = 1e-6), a looser (1e-5) and a tighter one (rtol 1e-8) and RK4 at
//! Table I's dt = 1e-3 s (each with its 1251 output samples);
//! and a 20 x 21 control map on 2 threads.
//!
//! Peer (issue 4): numpy/scipy DOP853, 1.45 s per run at rtol 1e-9 (15 s at 1e-12); its
//! 20 x 21 map took 998 s on 2 processes.

use bend_rom::sweep::{run_sweep, SweepGrid, SweepOptions};
use bend_rom::{simulate, IntegratorConfig, RomConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Never};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let stop = CancelToken::new();
    let lz = Lorentzian::new(1.2).unwrap();
    for (label, integ) in [
        ("dopri5_1e-5", IntegratorConfig::dopri5(1e-5, 1e-5)),
        ("dopri5_default_1e-6", IntegratorConfig::default()),
        ("dopri5_1e-8", IntegratorConfig::dopri5(1e-8, 1e-10)),
        ("rk4_1e-3", IntegratorConfig::rk4_paper()),
    ] {
        let mut cfg = RomConfig::paper_bend_propagation();
        cfg.integrator = integ;
        c.bench_function(&format!("rom_bend_propagation/{label}"), |b| {
            b.iter(|| black_box(simulate(lz, &cfg, &mut Never, &stop).unwrap().t_reached))
        });
    }
    let mut g = c.benchmark_group("rom_sweep");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    let base = RomConfig::paper_bend_propagation();
    let grid = SweepGrid::paper();
    let opts = SweepOptions {
        threads: Some(2),
        ..Default::default()
    };
    g.bench_function("map_20x21_2threads", |b| {
        b.iter(|| {
            black_box(
                run_sweep(&lz, &base, &grid, &opts, &stop, &|_, _| {})
                    .unwrap()
                    .len(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
