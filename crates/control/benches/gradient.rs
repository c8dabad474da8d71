//! One gradient of a ROM run: pwl alpha and beta on 10 knots each (20 parameters), the
//! bend-propagation scenario's 1.25 s horizon, rtol = atol = 1e-8, samples every 10 ms.
//! `default`: `Integration::default()` (dopri5, the state's steps); then dopri5 and dop853
//! with the sensitivities in the step control (`Integration::controlled`) and out of it
//! (`sensitivity_error_control = false`), and the plain run (no sensitivities) for
//! comparison.
//!
//! `cargo bench -p control --bench gradient`

use control::family::{Controls, Family};
use control::sensitivity::{Integration, Method, RomProblem};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    let prob = RomProblem::new(sc.ansatz().unwrap(), &sc.rom_config().unwrap()).unwrap();
    let t_end = sc.t_end;
    let fam = Family::pwl_uniform(10, t_end).unwrap();
    let l0 = sc.rod.length;
    // The scenario's own wave sampled on the knots: alpha = (0.2 + 0.8 t) L0, beta = 0.5.
    let knots: Vec<f64> = (0..10).map(|k| t_end * k as f64 / 9.0).collect();
    let mut p: Vec<f64> = knots.iter().map(|t| (0.2 + 0.8 * t) * l0).collect();
    p.extend(std::iter::repeat_n(0.5, 10));
    let ctl = Controls::new(fam, p).unwrap();
    let times: Vec<f64> = (0..=125).map(|k| 0.01 * k as f64).collect();
    let mut g = c.benchmark_group("gradient_pwl_2x10_rtol1e-8");
    g.sample_size(10);
    let default = Integration::default();
    let ev = prob.run(&ctl, &times, t_end, true, &default).unwrap();
    eprintln!(
        "default ({:?}, sensitivities in the step control: {}): {} steps, {} augmented rhs",
        default.method, default.sensitivity_error_control, ev.steps, ev.rhs_evals
    );
    g.bench_function("default", |b| {
        b.iter(|| prob.run(&ctl, &times, t_end, true, &default).unwrap())
    });
    for m in [Method::Dopri5, Method::Dop853] {
        let integ = Integration::controlled(m, 1e-8);
        let ev = prob.run(&ctl, &times, t_end, true, &integ).unwrap();
        eprintln!(
            "{m:?}: {} steps, {} augmented rhs, stop {}",
            ev.steps,
            ev.rhs_evals,
            ev.stop.id()
        );
        g.bench_function(format!("{m:?}/sensitivities"), |b| {
            b.iter(|| prob.run(&ctl, &times, t_end, true, &integ).unwrap())
        });
        g.bench_function(format!("{m:?}/plain"), |b| {
            b.iter(|| prob.run(&ctl, &times, t_end, false, &integ).unwrap())
        });
        // The sensitivities out of the step control (the state's steps).
        let mut free = integ;
        free.sensitivity_error_control = false;
        let ev = prob.run(&ctl, &times, t_end, true, &free).unwrap();
        eprintln!(
            "{m:?} without sensitivity error control: {} steps, {} augmented rhs",
            ev.steps, ev.rhs_evals
        );
        g.bench_function(format!("{m:?}/sensitivities_state_steps"), |b| {
            b.iter(|| prob.run(&ctl, &times, t_end, true, &free).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
