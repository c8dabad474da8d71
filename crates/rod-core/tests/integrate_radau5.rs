//! Radau IIA (`radau5`): order, stiff problems against dopri5, banded Jacobians, the exact
//! Jacobian against finite differences, and the stepping API (events, breakpoints, stop time,
//! dense output) unchanged.

use rod_core::integrate::stiff_models::{DampedChain, Robertson, StiffLinear};
use rod_core::integrate::test_models::{FallingBody, HarmonicOscillator, VanDerPol};
use rod_core::integrate::work_precision::fitted_order;
use rod_core::integrate::{
    AdaptiveOptions, Dopri5, JacobianStructure, NewtonOptions, NoObserver, OdeStepper, OdeStop,
    OdeSystem, Radau5, SolverMethod, SolverStats, StepOutcome,
};
use rod_core::RodError;

fn radau(rtol: f64, atol: f64) -> Radau5 {
    Radau5::new(rtol, atol).unwrap()
}

/// Drives the method directly (not through a Solver) to read its work counters.
fn run_counting<S: OdeSystem>(
    m: &Radau5,
    sys: &mut S,
    y0: &[f64],
    t_end: f64,
) -> (Vec<f64>, SolverStats, usize, usize) {
    let mut st = m.new_state(&*sys, 0.0);
    let mut stats = SolverStats::default();
    m.start(&mut st, sys, 0.0, y0, &mut stats).unwrap();
    let (mut t, mut y, mut y_new) = (0.0, y0.to_vec(), vec![0.0; y0.len()]);
    while t < t_end {
        t = m.step(&mut st, sys, t, &y, &mut y_new, t_end, &mut stats).unwrap();
        stats.steps += 1;
        std::mem::swap(&mut y, &mut y_new);
    }
    (y, stats, st.jacobian_evals(), st.factorisations())
}

#[test]
fn global_error_falls_at_fifth_order_in_the_step_count() {
    // The oscillator over 10 periods: error against the closed form, fitted against the mean
    // step h = T / steps.
    let mut pts = Vec::new();
    for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9] {
        let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let t_end = 20.0 * std::f64::consts::PI;
        let r = radau(rtol, 1e-3 * rtol).integrate(&mut osc, 0.0, &[1.0, 0.0], t_end, t_end, &mut NoObserver);
        assert_eq!(r.stop, OdeStop::Completed);
        let ex = [t_end.cos(), -t_end.sin()];
        let err = (r.y[0] - ex[0]).abs().max((r.y[1] - ex[1]).abs());
        println!("rtol {rtol:e}: steps {} rhs {} err {err:e}", r.steps, r.rhs_evals);
        pts.push((t_end / r.steps as f64, err));
    }
    let order = fitted_order(&pts).unwrap();
    println!("fitted order {order}");
    assert!((order - 5.0).abs() < 0.6, "order {order}");
}

#[test]
fn stiff_linear_system_radau5_vs_dopri5() {
    let lambda = 1e6;
    let t_end = 10.0;
    let mut sys = StiffLinear::new(lambda).unwrap();
    let y0 = sys.initial_state();
    let r = radau(1e-6, 1e-9).integrate(&mut sys, 0.0, &y0, t_end, t_end, &mut NoObserver);
    let ex = sys.exact(t_end);
    assert_eq!(r.stop, OdeStop::Completed);
    let err = (r.y[0] - ex[0]).abs().max((r.y[1] - ex[1]).abs());
    let mut sys2 = StiffLinear::new(lambda).unwrap();
    let d = Dopri5 {
        opts: AdaptiveOptions {
            max_steps: 100_000_000,
            ..AdaptiveOptions::with_tolerances(1e-6, 1e-9).unwrap()
        },
    }
    .integrate(&mut sys2, 0.0, &y0, t_end, t_end, &mut NoObserver);
    let err2 = (d.y[0] - ex[0]).abs().max((d.y[1] - ex[1]).abs());
    println!(
        "radau5: {} steps {} rhs {} jac, err {err:e}; dopri5: {} steps {} rhs, err {err2:e}",
        r.steps, r.rhs_evals, sys.jacobian_calls, d.steps, d.rhs_evals
    );
    assert_eq!(d.stop, OdeStop::Completed);
    assert!(err < 1e-6 && err2 < 1e-6, "{err} {err2}");
    assert!(d.steps > 10_000 * r.steps, "{} vs {}", d.steps, r.steps);
}
