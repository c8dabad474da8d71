//! The stepping API against the one-call path (issue 12): the same method on the same
//! problem, either `OdeStepper::integrate` or a caller's loop of `Solver::step` to the stop
//! time (and, with output, `Solver::interpolate` at the grid times inside each step). The
//! problem is the pendulum (omega0 = 2 rad/s, theta0 = 1.2 rad, p0 = 0.5 rad/s) over ten
//! periods; the adaptive methods at rtol 1e-6 / atol 1e-9, rk4 at T/100.
//!
//! `cargo bench -p rod-core --bench solver` (numbers in docs/numerics.md).

use criterion::{criterion_group, criterion_main, Criterion};
use rod_core::integrate::test_models::{Pendulum, TestModel};
use rod_core::integrate::{Bs3, Dop853, Dopri5, NoObserver, Rk4, SolverMethod, StepOutcome, Tsit5};
use std::hint::black_box;
use std::time::Duration;

fn pendulum() -> Pendulum {
    Pendulum::new(2.0, 1.2, 0.5).expect("valid pendulum")
}

/// Steps to the stop time; with `dt_out`, interpolates the grid times of each step.
fn stepping<M: SolverMethod>(m: M, model: &mut Pendulum, t_end: f64, dt_out: f64) -> f64 {
    let y0 = model.initial_state();
    let mut s = m.solver(model, 0.0, &y0).expect("valid solver");
    s.set_stop_time(t_end).expect("valid stop time");
    let mut y = [0.0; 2];
    let mut acc = 0.0;
    let mut k = 1u64;
    loop {
        let outcome = s.step();
        if dt_out.is_finite() {
            let t = s.t();
            while (k as f64) * dt_out < t {
                s.interpolate(k as f64 * dt_out, &mut y)
                    .expect("inside the step");
                acc += y[0];
                k += 1;
            }
        }
        match outcome {
            StepOutcome::Stepped { .. } => {}
            StepOutcome::StopTime { .. } => return acc + s.state()[0],
            other => panic!("{other:?}"),
        }
    }
}

fn bench_method<M: SolverMethod + Copy>(c: &mut Criterion, label: &str, m: M) {
    let mut model = pendulum();
    let t_end = 10.0 * model.period();
    let dt_out = model.period() / 50.0;
    let y0 = model.initial_state();
    let mut g = c.benchmark_group(format!("pendulum-10-periods-{label}"));
    g.sample_size(40)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    g.bench_function("one-call", |b| {
        b.iter(|| {
            m.integrate(
                &mut model,
                0.0,
                black_box(&y0),
                t_end,
                f64::INFINITY,
                &mut NoObserver,
            )
        })
    });
    g.bench_function("step", |b| {
        b.iter(|| stepping(m, &mut model, black_box(t_end), f64::INFINITY))
    });
    g.bench_function("one-call-samples-T/50", |b| {
        b.iter(|| {
            m.integrate(
                &mut model,
                0.0,
                black_box(&y0),
                t_end,
                dt_out,
                &mut NoObserver,
            )
        })
    });
    g.bench_function("step-interpolate-T/50", |b| {
        b.iter(|| stepping(m, &mut model, black_box(t_end), dt_out))
    });
    g.finish();
}

fn bench_all(c: &mut Criterion) {
    let period = pendulum().period();
    bench_method(c, "dopri5", Dopri5::new(1e-6, 1e-9).expect("tolerances"));
    bench_method(c, "dop853", Dop853::new(1e-6, 1e-9).expect("tolerances"));
    bench_method(c, "tsit5", Tsit5::new(1e-6, 1e-9).expect("tolerances"));
    bench_method(c, "bs3", Bs3::new(1e-6, 1e-9).expect("tolerances"));
    bench_method(c, "rk4", Rk4::new(period / 100.0).expect("dt"));
}

criterion_group!(benches, bench_all);
criterion_main!(benches);
