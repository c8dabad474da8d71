//! Radau IIA (`radau5`): order, stiff problems against dopri5, banded Jacobians, the exact
//! Jacobian against finite differences, and the stepping API (events, breakpoints, stop time,
//! dense output) unchanged.

// Stop times and breakpoints are landed on exactly: exact comparisons are the point.
#![allow(clippy::float_cmp)]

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
) -> (Vec<f64>, SolverStats, usize, usize, usize) {
    let mut st = m.new_state(&*sys, 0.0);
    let mut stats = SolverStats::default();
    m.start(&mut st, sys, 0.0, y0, &mut stats).unwrap();
    let (mut t, mut y, mut y_new) = (0.0, y0.to_vec(), vec![0.0; y0.len()]);
    while t < t_end {
        t = m
            .step(&mut st, sys, t, &y, &mut y_new, t_end, &mut stats)
            .unwrap();
        stats.steps += 1;
        std::mem::swap(&mut y, &mut y_new);
    }
    (
        y,
        stats,
        st.jacobian_evals(),
        st.factorisations(),
        st.newton_iterations(),
    )
}

#[test]
fn global_error_falls_at_fifth_order_in_the_step_count() {
    // The oscillator over 10 periods: error against the closed form, fitted against the mean
    // step h = T / steps.
    let mut pts = Vec::new();
    for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9] {
        let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let t_end = 20.0 * std::f64::consts::PI;
        let r = radau(rtol, 1e-3 * rtol).integrate(
            &mut osc,
            0.0,
            &[1.0, 0.0],
            t_end,
            t_end,
            &mut NoObserver,
        );
        assert_eq!(r.stop, OdeStop::Completed);
        let ex = [t_end.cos(), -t_end.sin()];
        let err = (r.y[0] - ex[0]).abs().max((r.y[1] - ex[1]).abs());
        println!(
            "rtol {rtol:e}: steps {} rhs {} err {err:e}",
            r.steps, r.rhs_evals
        );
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

#[test]
fn robertson_conserves_mass_and_matches_the_literature() {
    // Hairer-Wanner II, Section IV.10 reference values at t = 40 (y1, y2, y3).
    let reference = [0.715_827_068_7, 9.185_534_765e-6, 0.284_163_746_8];
    let mut sys = Robertson::default();
    let y0 = sys.initial_state();
    let r = radau(1e-8, 1e-14).integrate(&mut sys, 0.0, &y0, 40.0, 40.0, &mut NoObserver);
    assert_eq!(r.stop, OdeStop::Completed);
    println!(
        "robertson: {} steps, {} rhs, {} jac: {:?}",
        r.steps, r.rhs_evals, sys.jacobian_calls, r.y
    );
    for i in 0..3 {
        assert!(
            (r.y[i] - reference[i]).abs() <= 1e-7 * reference[i],
            "{i}: {} vs {}",
            r.y[i],
            reference[i]
        );
    }
    assert!((r.y.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(r.steps < 200, "{}", r.steps);
}

#[test]
fn van_der_pol_mu_1000_with_a_finite_difference_jacobian() {
    // VanDerPol supplies no Jacobian: radau5 differences the right-hand side (2 columns).
    let t_end = 3000.0;
    let y0 = [2.0, 0.0];
    let mut vdp = VanDerPol::new(1000.0).unwrap();
    let m = radau(1e-6, 1e-9);
    let (y, stats, jacs, lus, newton) = run_counting(&m, &mut vdp, &y0, t_end);
    let mut fine = VanDerPol::new(1000.0).unwrap();
    let reference =
        radau(1e-11, 1e-14).integrate(&mut fine, 0.0, &y0, t_end, t_end, &mut NoObserver);
    println!(
        "vdp: {} steps {} rejected {} rhs {jacs} jac {lus} LU {newton} Newton, y {y:?} vs {:?} ({} steps)",
        stats.steps, stats.rejected, stats.rhs_evals, reference.y, reference.steps
    );
    assert!(
        (y[0] - reference.y[0]).abs() < 1e-4,
        "{} vs {}",
        y[0],
        reference.y[0]
    );
    assert!(stats.steps < 3000, "{}", stats.steps);
    assert!(jacs < stats.steps, "the Jacobian is reused");
}

#[test]
fn banded_chain_600_unknowns_exact_and_differenced_jacobians_agree() {
    // 300 masses: 600 unknowns, damping rates up to 1e7 1/s.
    let t_end = 1.0;
    let mut exact = DampedChain::stiff(300).unwrap();
    let y0 = exact.initial_state();
    let m = radau(1e-6, 1e-9);
    let (ya, sa, ja, la, _) = run_counting(&m, &mut exact, &y0, t_end);
    let mut fd = DampedChain::stiff(300).unwrap();
    fd.exact_jacobian = false;
    let (yb, sb, jb, lb, _) = run_counting(&m, &mut fd, &y0, t_end);
    println!(
        "chain 600: exact {} steps {} rhs {ja} jac {la} LU; differenced {} steps {} rhs {jb} jac {lb} LU",
        sa.steps, sa.rhs_evals, sb.steps, sb.rhs_evals
    );
    let scale = ya.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = ya
        .iter()
        .zip(&yb)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff <= 1e-6 * scale, "{diff} vs {scale}");
    // The grouped differences cost lower + upper + 1 = 6 right-hand sides per Jacobian.
    assert_eq!(sa.steps, sb.steps);
    assert_eq!(
        sb.rhs_evals,
        sa.rhs_evals + 6 * jb,
        "6 right-hand sides per differenced Jacobian"
    );
    assert!(sa.steps < 500, "{}", sa.steps);
}

#[test]
fn banded_and_dense_storage_give_the_same_run() {
    let t_end = 0.5;
    let mut band = DampedChain::stiff(20).unwrap();
    let y0 = band.initial_state();
    let m = radau(1e-7, 1e-10);
    let ra = m.integrate(&mut band, 0.0, &y0, t_end, t_end, &mut NoObserver);
    let mut dense = DampedChain::stiff(20).unwrap();
    dense.banded = false;
    assert_eq!(dense.jacobian_structure(), JacobianStructure::Dense);
    let rb = m.integrate(&mut dense, 0.0, &y0, t_end, t_end, &mut NoObserver);
    assert_eq!(ra.steps, rb.steps);
    let scale = ra.y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in ra.y.iter().zip(&rb.y) {
        assert!((a - b).abs() <= 1e-10 * scale, "{a} vs {b}");
    }
    // Against a tight reference.
    let mut fine = DampedChain::stiff(20).unwrap();
    let rf = radau(1e-11, 1e-14).integrate(&mut fine, 0.0, &y0, t_end, t_end, &mut NoObserver);
    let err =
        ra.y.iter()
            .zip(&rf.y)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    println!(
        "chain 40: {} steps, err {err:e} (scale {scale:e})",
        ra.steps
    );
    assert!(err <= 1e-5 * scale, "{err}");
}

#[test]
fn events_breakpoints_stop_time_and_dense_output_work_unchanged() {
    let mut body = FallingBody::new(9.81).unwrap();
    let t_star = body.impact_time(10.0, 2.0);
    let r = radau(1e-8, 1e-10).integrate(&mut body, 0.0, &[10.0, 2.0], 10.0, 0.1, &mut NoObserver);
    match r.stop {
        OdeStop::Event { index: 0, t } => assert!((t - t_star).abs() < 1e-9, "{t} vs {t_star}"),
        other => panic!("{other:?}"),
    }
    // Stepping API: breakpoints and the stop time are landed on exactly; dense output inside
    // each step matches the closed form of the oscillator.
    let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    let mut solver = radau(1e-9, 1e-12)
        .solver(&mut osc, 0.0, &[1.0, 0.0])
        .unwrap();
    solver.set_stop_time(3.0).unwrap();
    solver.add_tstops(&[0.7, 1.9]).unwrap();
    let mut hits = Vec::new();
    let mut y = [0.0; 2];
    let mut worst = 0.0f64;
    loop {
        match solver.step() {
            StepOutcome::Stepped { t } | StepOutcome::Breakpoint { t } => {
                let (t0, t1) = solver.last_step();
                for k in 1..4 {
                    let s = t0 + (t1 - t0) * k as f64 / 4.0;
                    solver.interpolate(s, &mut y).unwrap();
                    worst = worst
                        .max((y[0] - s.cos()).abs())
                        .max((y[1] + s.sin()).abs());
                }
                if [0.7, 1.9].contains(&t) {
                    hits.push(t);
                }
            }
            StepOutcome::StopTime { t } => {
                assert_eq!(t, 3.0);
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(hits, vec![0.7, 1.9]);
    assert!(worst < 1e-6, "dense output error {worst}");
    assert!((solver.state()[0] - 3f64.cos()).abs() < 1e-8);
}

#[test]
fn invalid_settings_are_refused_with_the_field_named() {
    assert!(matches!(
        Radau5::new(0.0, 1e-9),
        Err(RodError::NotPositive { field: "rtol", .. })
    ));
    let bad = NewtonOptions {
        max_iter: 0,
        ..NewtonOptions::default()
    };
    match Radau5::with_options(AdaptiveOptions::default(), bad) {
        Err(RodError::BadCount { field, .. }) => assert_eq!(field, "newton.max_iter"),
        other => panic!("{other:?}"),
    }
    let bad = NewtonOptions {
        jacobian_reuse: 1.5,
        ..NewtonOptions::default()
    };
    match Radau5::with_options(AdaptiveOptions::default(), bad) {
        Err(RodError::OutOfRange { field, value, .. }) => {
            assert_eq!(field, "newton.jacobian_reuse");
            assert_eq!(value, 1.5);
        }
        other => panic!("{other:?}"),
    }
    let m = Radau5 {
        newton: bad,
        ..Radau5::default()
    };
    let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    let r = m.integrate(&mut osc, 0.0, &[1.0, 0.0], 1.0, 0.1, &mut NoObserver);
    assert_eq!(r.stop, OdeStop::InvalidInput);
}
