//! The work-precision pairs of `bendprop work-precision --model oscillator|pendulum` as
//! criterion benchmarks (one mid-range setting per stepper, through the harness's own
//! [`Method::run`], i.e. exactly what the suite times), so that a regression of any stepper or
//! of the harness shows up as a change in these numbers. The ROM and full-rod costs are
//! benchmarked in their own crates (bend-rom, cosserat-full benches).

use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::integrate::test_models::{HarmonicOscillator, Pendulum, TestModel};
use rod_core::integrate::work_precision::{Method, Ode, Split, TestProblem};
use rod_core::integrate::{PEFRL, POSITION_VERLET};
use std::hint::black_box;

/// A labelled method of a test problem.
type Labelled<M> = (&'static str, Box<dyn Method<TestProblem<M>>>);

fn bench_model<M: TestModel + Clone + 'static>(c: &mut Criterion, model: M) {
    let period = model.period();
    let name = model.name();
    let problem = TestProblem::new(model, period, 10).expect("valid problem");
    let methods: Vec<Labelled<M>> = vec![
        (
            "position-verlet-dt-T-200",
            Box::new(Split::new(POSITION_VERLET, period / 200.0).expect("dt")),
        ),
        (
            "pefrl-dt-T-40",
            Box::new(Split::new(PEFRL, period / 40.0).expect("dt")),
        ),
        (
            "rk4-dt-T-320",
            Box::new(Ode::rk4(period / 320.0).expect("dt")),
        ),
        (
            "dopri5-rtol1e-6",
            Box::new(Ode::dopri5(1e-6, 1e-9).expect("tolerances")),
        ),
        (
            "dopri5-rtol1e-9",
            Box::new(Ode::dopri5(1e-9, 1e-12).expect("tolerances")),
        ),
    ];
    let mut g = c.benchmark_group(format!("work-precision-{name}-10-periods"));
    for (label, m) in &methods {
        g.bench_function(*label, |b| {
            b.iter(|| black_box(m.run(black_box(&problem)).expect("run")))
        });
    }
    g.finish();
}

fn bench_all(c: &mut Criterion) {
    bench_model(
        c,
        HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0).expect("valid oscillator"),
    );
    bench_model(c, Pendulum::new(2.0, 1.2, 0.5).expect("valid pendulum"));
}

criterion_group!(benches, bench_all);
criterion_main!(benches);
