//! Small pieces of `integrate` that no other test pinned (written with cargo-mutants over
//! `integrate/*`): phi1 across its series switch, and the output grid's record of the last
//! sample time.

// The output grid's times are the grid's own: exact comparisons are the point.
#![allow(clippy::float_cmp)]

use rod_core::integrate::output::{OutputGrid, Until};
use rod_core::integrate::phi1;
use std::ops::ControlFlow;

/// phi1(z) = (1 - exp(-z)) / z: the series below |z| = 1e-4 and the exp_m1 form above agree
/// with the exp_m1 form (accurate at every z > 0) to a few ulps, on both sides of the switch,
/// and phi1(0) = 1.
#[test]
fn phi1_is_accurate_across_its_series_switch() {
    assert_eq!(phi1(0.0), 1.0);
    for z in [
        1e-12_f64, 1e-8, 3e-5, 9.99e-5, 1e-4, 1.0001e-4, 1e-3, 0.5, 3.0, 40.0,
    ] {
        let want = -(-z).exp_m1() / z;
        let got = phi1(z);
        assert!(
            (got - want).abs() <= 4.0 * f64::EPSILON * want,
            "z {z}: {got} vs {want}"
        );
    }
    // The exact solution of v' = -lambda v + a it is built for, at lambda h = 2.
    let (lambda, h, a, v0) = (4.0_f64, 0.5, 3.0, 1.0);
    let v = (-lambda * h).exp() * v0 + phi1(lambda * h) * h * a;
    let exact = a / lambda + (v0 - a / lambda) * (-lambda * h).exp();
    assert!((v - exact).abs() < 1e-15, "{v} vs {exact}");
}

/// `last_t` is -inf before the first sample, then the time of every sample delivered: the
/// start, each grid sample of `samples`, the final sample; `finish` delivers only past it.
#[test]
fn output_grid_records_the_last_sample_time() {
    let mut grid = OutputGrid::new(1, 0.0, 1.0, 0.25).unwrap();
    assert_eq!(grid.last_t(), f64::NEG_INFINITY);
    assert_eq!(grid.t_end(), 1.0);
    let mut seen: Vec<f64> = Vec::new();
    let mut obs = |t: f64, _y: &[f64]| {
        seen.push(t);
        ControlFlow::Continue(())
    };
    let _ = grid.start(&mut obs, &[0.0]);
    assert_eq!(grid.last_t(), 0.0);
    let _ = grid.samples(&mut obs, Until::Through(0.6), |t, y| y[0] = 2.0 * t);
    assert_eq!(grid.last_t(), 0.5);
    assert_eq!(grid.last_sample(), &[1.0]);
    // A failure at t = 0.5 delivers nothing new (that sample was delivered); at 0.7 it does.
    grid.finish(&mut obs, 0.5, &[9.0]);
    assert_eq!(grid.last_t(), 0.5);
    grid.finish(&mut obs, 0.7, &[9.0]);
    assert_eq!(grid.last_t(), 0.7);
    assert_eq!(seen, vec![0.0, 0.25, 0.5, 0.7]);
}

/// `h_max` may equal `h_min` (the documented range is [h_min, inf]); below it is refused
/// naming `h_max`.
#[test]
fn h_max_may_equal_h_min() {
    use rod_core::integrate::AdaptiveOptions;
    let o = AdaptiveOptions {
        h_min: 1e-3,
        h_max: 1e-3,
        ..AdaptiveOptions::default()
    };
    assert!(o.validate().is_ok());
    let o = AdaptiveOptions {
        h_max: 1e-3_f64.next_down(),
        ..o
    };
    let e = o.validate().unwrap_err().to_string();
    assert!(e.contains("h_max"), "{e}");
}

/// rk4 keeps its grid t0 + k dt through a breakpoint just before a grid time: it lands on
/// the breakpoint, then takes the short step to the grid time (the grid time is merged into
/// a landing only within 1e-10 dt), so every later step ends on the grid.
#[test]
fn rk4_keeps_its_grid_through_a_breakpoint_just_before_a_grid_time() {
    use rod_core::integrate::test_models::HarmonicOscillator;
    use rod_core::integrate::{Rk4, Solver, StepOutcome};
    let dt = 1e-3;
    let mut osc = HarmonicOscillator::new(2.0, 1.0, 0.0).unwrap();
    let mut s = Solver::new(Rk4::new(dt).unwrap(), &mut osc, 0.0, &[1.0, 0.0]).unwrap();
    let tb = 11.0 * dt - 1e-8;
    s.add_tstops(&[tb]).unwrap();
    let mut ends = Vec::new();
    while s.t() < 0.02 - 1e-12 {
        match s.step() {
            StepOutcome::Stepped { t } | StepOutcome::Breakpoint { t } => ends.push(t),
            other => panic!("{other:?}"),
        }
    }
    assert!(ends.contains(&tb), "{ends:?}");
    let after: Vec<f64> = ends.iter().copied().filter(|&t| t > tb).collect();
    assert_eq!(after[0], 11.0 * dt, "{ends:?}");
    for (i, t) in after.iter().enumerate() {
        assert_eq!(*t, (11 + i) as f64 * dt, "{ends:?}");
    }
}

/// A Jacobian reports the storage it was made with, bandwidths clamped to n - 1.
#[test]
fn jacobian_reports_its_storage() {
    use rod_core::integrate::{JacobianMatrix, JacobianStructure};
    assert_eq!(
        JacobianMatrix::dense(4).structure(),
        JacobianStructure::Dense
    );
    assert_eq!(
        JacobianMatrix::banded(5, 20, 1).structure(),
        JacobianStructure::Banded { lower: 4, upper: 1 }
    );
    assert_eq!(
        JacobianMatrix::new(6, JacobianStructure::Banded { lower: 2, upper: 3 }).structure(),
        JacobianStructure::Banded { lower: 2, upper: 3 }
    );
}

/// The splitting schemes report their orders: position Verlet 2, PEFRL 4.
#[test]
fn splittings_report_their_order() {
    use rod_core::integrate::{SplitStepper, PEFRL, POSITION_VERLET};
    assert_eq!(POSITION_VERLET.order(), 2);
    assert_eq!(PEFRL.order(), 4);
    assert_eq!(
        (POSITION_VERLET.id(), PEFRL.id()),
        ("position-verlet", "pefrl")
    );
}

/// The explicit pairs' initial step from rest (f0 = 0, so d1 = d2 = 0) is Hairer's fallback
/// h = min(100 * 1e-6, max(1e-3 * 1e-6, 1e-6)) = 1e-6: the first step (error zero at rest,
/// so accepted) ends there.
#[test]
fn explicit_pairs_start_from_rest_with_the_fallback_step() {
    use rod_core::integrate::test_models::HarmonicOscillator;
    use rod_core::integrate::{Dop853, Solver, StepOutcome, Tsit5};
    fn first_end<M: rod_core::integrate::SolverMethod>(m: M) -> f64 {
        let mut osc = HarmonicOscillator::new(1.0, 0.0, 0.0).unwrap();
        let mut s = Solver::new(m, &mut osc, 0.0, &[0.0, 0.0]).unwrap();
        match s.step() {
            StepOutcome::Stepped { t } => t,
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(
        first_end(rod_core::integrate::Dopri5::new(1e-6, 1e-9).unwrap()),
        1e-6
    );
    assert_eq!(first_end(Tsit5::new(1e-6, 1e-9).unwrap()), 1e-6);
    assert_eq!(first_end(Dop853::new(1e-6, 1e-9).unwrap()), 1e-6);
}
