//! A deterministic cost probe of the stepping API against the one-call path, for machine
//! instruction counts (wall times on a shared machine drift; instruction counts do not).
//! Ignored by default; docs/numerics.md has the numbers of
//!
//! ```text
//! cargo test --release -p rod-core --test integrate_cost --no-run
//! WHICH=dopri5 MODE=one valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/deps/integrate_cost-<hash> --ignored
//! ```
//!
//! with WHICH in dopri5, dop853, tsit5, bs3, rk4 and MODE in one (one-call, no output), step
//! (a loop of `Solver::step` to the stop time), one-samples (one-call with output every T/50)
//! and step-interp (the loop plus `Solver::interpolate` at the same times): 200 runs of the
//! pendulum (omega0 = 2 rad/s, theta0 = 1.2 rad, p0 = 0.5 rad/s) over ten periods, adaptive
//! methods at rtol 1e-6 / atol 1e-9, rk4 at T/100.

use rod_core::integrate::test_models::{Pendulum, TestModel};
use rod_core::integrate::{Bs3, Dop853, Dopri5, NoObserver, Rk4, SolverMethod, StepOutcome, Tsit5};

fn stepping<M: SolverMethod>(m: M, model: &mut Pendulum, t_end: f64, dt_out: f64) -> f64 {
    let y0 = model.initial_state();
    let mut s = m.solver(model, 0.0, &y0).unwrap();
    s.set_stop_time(t_end).unwrap();
    let mut y = [0.0; 2];
    let mut acc = 0.0;
    let mut k = 1u64;
    loop {
        let outcome = s.step();
        if dt_out.is_finite() {
            let t = s.t();
            while (k as f64) * dt_out < t {
                s.interpolate(k as f64 * dt_out, &mut y).unwrap();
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

fn go<M: SolverMethod + Copy>(m: M, mode: &str, runs: usize) -> f64 {
    let mut p = Pendulum::new(2.0, 1.2, 0.5).unwrap();
    let t_end = 10.0 * p.period();
    let dt_out = p.period() / 50.0;
    let y0 = p.initial_state();
    let mut acc = 0.0;
    for _ in 0..runs {
        acc += match mode {
            "one" => {
                m.integrate(&mut p, 0.0, &y0, t_end, f64::INFINITY, &mut NoObserver)
                    .y[0]
            }
            "one-samples" => {
                m.integrate(&mut p, 0.0, &y0, t_end, dt_out, &mut NoObserver)
                    .y[0]
            }
            "step" => stepping(m, &mut p, t_end, f64::INFINITY),
            _ => stepping(m, &mut p, t_end, dt_out),
        };
    }
    acc
}

fn run(which: &str, mode: &str, runs: usize) -> f64 {
    let period = Pendulum::new(2.0, 1.2, 0.5).unwrap().period();
    match which {
        "dopri5" => go(Dopri5::new(1e-6, 1e-9).unwrap(), mode, runs),
        "dop853" => go(Dop853::new(1e-6, 1e-9).unwrap(), mode, runs),
        "tsit5" => go(Tsit5::new(1e-6, 1e-9).unwrap(), mode, runs),
        "bs3" => go(Bs3::new(1e-6, 1e-9).unwrap(), mode, runs),
        _ => go(Rk4::new(period / 100.0).unwrap(), mode, runs),
    }
}

#[test]
#[ignore]
fn cost_probe() {
    let which = std::env::var("WHICH").unwrap_or_else(|_| "dopri5".into());
    let mode = std::env::var("MODE").unwrap_or_else(|_| "one".into());
    println!("{which} {mode}: {}", run(&which, &mode, 200));
}

/// The four modes compute the same final states (the probe measures one computation).
#[test]
fn the_modes_agree() {
    for which in ["dopri5", "dop853", "tsit5", "bs3", "rk4"] {
        let a = run(which, "one", 1);
        let b = run(which, "step", 1);
        assert_eq!(a.to_bits(), b.to_bits(), "{which}");
    }
}
