//! Cost of the steppers on the closed-form test models (criterion). The headline case is
//! dopri5 on the pendulum (omega0 = 2 rad/s, theta0 = 1.2 rad, p0 = 0.5 rad/s) over ten
//! periods at rtol 1e-6 / atol 1e-9, with no output samples.

use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::integrate::test_models::{Pendulum, TestModel};
use rod_core::integrate::{advance_split, Dopri5, NoObserver, OdeStepper, Rk4, PEFRL};
use std::hint::black_box;

fn pendulum() -> Pendulum {
    Pendulum::new(2.0, 1.2, 0.5).expect("valid pendulum")
}

fn bench_pendulum(c: &mut Criterion) {
    let mut m = pendulum();
    let t_end = 10.0 * m.period();
    let y0 = m.initial_state();
    let mut g = c.benchmark_group("pendulum-10-periods");
    let d = Dopri5::new(1e-6, 1e-9).expect("valid tolerances");
    g.bench_function("dopri5-rtol1e-6", |b| {
        b.iter(|| {
            d.integrate(
                &mut m,
                0.0,
                black_box(&y0),
                t_end,
                f64::INFINITY,
                &mut NoObserver,
            )
        })
    });
    let d = Dopri5::new(1e-9, 1e-12).expect("valid tolerances");
    g.bench_function("dopri5-rtol1e-9", |b| {
        b.iter(|| {
            d.integrate(
                &mut m,
                0.0,
                black_box(&y0),
                t_end,
                f64::INFINITY,
                &mut NoObserver,
            )
        })
    });
    let r = Rk4::new(m.period() / 100.0).expect("valid dt");
    g.bench_function("rk4-T/100", |b| {
        b.iter(|| {
            r.integrate(
                &mut m,
                0.0,
                black_box(&y0),
                t_end,
                f64::INFINITY,
                &mut NoObserver,
            )
        })
    });
    let dt = m.period() / 100.0;
    g.bench_function("pefrl-T/100", |b| {
        b.iter(|| {
            m.reset();
            advance_split(&PEFRL, &mut m, 0.0, black_box(t_end), dt).expect("valid span")
        })
    });
    g.finish();
}

criterion_group!(benches, bench_pendulum);
criterion_main!(benches);
