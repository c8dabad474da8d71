//! Tests written against cargo-mutants survivors in `lm.rs` (issue 13, "Test strength"):
//! bound and option validation, the stop reasons that are not convergence (iteration limit,
//! stall), the on-bound flags, and the damping update (which decides how fast a hard
//! nonlinear problem converges).
//!
//! The nonlinear problem is Rosenbrock's valley written as a curvature "ansatz" on two
//! samples: phi(s; q) = (1 - s) q0 + 10 s (q1 - q0^2) against kappa = (1, 0) at s = (0, 1),
//! so F(q) = 1/4 [(q0 - 1)^2 + 100 (q1 - q0^2)^2] (trapezoid weights 1/2, 1/2), minimum F = 0
//! at q = (1, 1), classic start (-1.2, 1).

// Exact comparisons are intended where a value is an input or exactly representable.
#![allow(clippy::float_cmp)]

use fit::{project_with_bounds, Bounds, FitAnsatz, FitError, LmOptions, ProjectOptions, Samples};
use fit::{FitResult, StopReason};
use rod_core::ansatz::{CurvatureAnsatz, Jet};

#[derive(Debug, Clone, Copy)]
struct Rosenbrock;

impl CurvatureAnsatz<2> for Rosenbrock {
    fn names(&self) -> [&'static str; 2] {
        ["q0", "q1"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Jet {
            value: (1.0 - s) * q[0] + 10.0 * s * (q[1] - q[0] * q[0]),
            grad: [(1.0 - s) - 20.0 * s * q[0], 10.0 * s],
            hess: [[-20.0 * s, 0.0], [0.0, 0.0]],
        }
    }
}

impl FitAnsatz<2> for Rosenbrock {}

/// A model that is finite only at one parameter point: every trial step fails, so the
/// damping must grow until the solver gives up (`Stalled`; with `xtol = 0` and the point at
/// q = 0, where the shrinking steps stay representable, no step is ever "small").
#[derive(Debug, Clone, Copy)]
struct FiniteOnlyAt([f64; 2]);

impl CurvatureAnsatz<2> for FiniteOnlyAt {
    fn names(&self) -> [&'static str; 2] {
        ["a", "b"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        let ok = *q == self.0;
        let v = if ok { s * q[0] + q[1] } else { f64::NAN };
        Jet {
            value: v,
            grad: [s, 1.0],
            hess: [[0.0; 2]; 2],
        }
    }
}

impl FitAnsatz<2> for FiniteOnlyAt {}

fn samples() -> Samples {
    Samples::new(vec![0.0, 1.0], vec![1.0, 0.0]).unwrap()
}

fn opts(lm: LmOptions) -> ProjectOptions {
    ProjectOptions {
        lm,
        ..ProjectOptions::default()
    }
}

fn rosenbrock(lm: LmOptions, start: [f64; 2], b: &Bounds<2>) -> FitResult<2> {
    project_with_bounds(&Rosenbrock, &samples(), &opts(lm), Some(start), b).unwrap()
}

const START: [f64; 2] = [-1.2, 1.0];

/// From (-1.2, 1) the solver reaches the minimum (1, 1) with F ~ 0 and reports convergence.
#[test]
fn rosenbrock_converges() {
    let r = rosenbrock(LmOptions::default(), START, &Bounds::unbounded());
    assert!(r.converged, "{r:?}");
    assert!(r.stop.converged());
    assert!((r.params[0] - 1.0).abs() < 1e-6, "{r:?}");
    assert!((r.params[1] - 1.0).abs() < 1e-6, "{r:?}");
    assert!(r.cost < 1e-20, "{r:?}");
    assert_eq!(r.at_bound, [false, false]);
}

/// Nielsen's damping update (lambda *= max(1/3, 1 - (2 rho - 1)^3) on success, lambda *= nu,
/// nu *= 2 on failure) solves this valley in 34 iterations (rejected steps included, measured
/// at the time of writing). The bound of 40 is a performance guarantee with a little slack,
/// not a fitted number; docs/reliability-testing.md lists which mutants of the update it
/// catches.
#[test]
fn rosenbrock_iteration_count() {
    let r = rosenbrock(LmOptions::default(), START, &Bounds::unbounded());
    eprintln!("iterations = {}, stop = {:?}", r.iterations, r.stop);
    assert!(r.converged && r.iterations <= 40, "{r:?}");
}

/// Too few iterations: the best point so far, flagged as not converged.
#[test]
fn iteration_limit_is_not_convergence() {
    let lm = LmOptions {
        max_iter: 3,
        ..LmOptions::default()
    };
    let r = rosenbrock(lm, START, &Bounds::unbounded());
    assert_eq!(r.stop, StopReason::MaxIterations);
    assert!(!r.converged);
    assert_eq!(r.iterations, 3);
    // Still an improvement on the start (F(-1.2, 1) = 1/4 (4.84 + 100 * 0.1936) = 6.05).
    assert!(r.cost < 6.05, "{r:?}");
}

/// Every trial step is non-finite: the damping grows by nu = 2, 4, 8, ... until it exceeds
/// 1e30 (after 15 rejected steps, far below the iteration limit) and the solver stalls.
#[test]
fn stall_is_not_convergence() {
    let a = FiniteOnlyAt([0.0, 0.0]);
    let s = Samples::new(vec![0.0, 0.5, 1.0], vec![0.0, 1.0, 0.0]).unwrap();
    let lm = LmOptions {
        xtol: 0.0,
        ..LmOptions::default()
    };
    let r = project_with_bounds(&a, &s, &opts(lm), Some([0.0, 0.0]), &Bounds::unbounded()).unwrap();
    assert_eq!(r.stop, StopReason::Stalled, "{r:?}");
    assert!(!r.converged);
    assert_eq!(r.params, [0.0, 0.0]);
    // lambda = 1e-3 2^(1 + 2 + ... + k) > 1e30 first at k = 15.
    assert_eq!(r.iterations, 15, "{r:?}");
}

#[test]
fn stop_reasons_classify() {
    assert!(StopReason::SmallStep.converged());
    assert!(StopReason::SmallReduction.converged());
    assert!(StopReason::SmallGradient.converged());
    assert!(!StopReason::MaxIterations.converged());
    assert!(!StopReason::Stalled.converged());
}

/// phi(s; q) = q0 + q1 s: linear, and on s = (-1, 0, 1) with trapezoid weights (1/2, 1, 1/2)
/// the two parameters decouple (sum w s = 0).
#[derive(Debug, Clone, Copy)]
struct Line;

impl CurvatureAnsatz<2> for Line {
    fn names(&self) -> [&'static str; 2] {
        ["q0", "q1"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Jet {
            value: q[0] + q[1] * s,
            grad: [1.0, s],
            hess: [[0.0; 2]; 2],
        }
    }
}

impl FitAnsatz<2> for Line {}

/// kappa = 2 + 3 s with q0 <= 1: the minimum is on the bound q0 = 1 with q1 = 3 (decoupled),
/// and only q0 is flagged.
#[test]
fn bounded_minimum_is_flagged() {
    let s = Samples::new(vec![-1.0, 0.0, 1.0], vec![-1.0, 2.0, 5.0]).unwrap();
    let b = Bounds {
        lower: [-10.0, -10.0],
        upper: [1.0, 10.0],
        log: [false, false],
    };
    let r =
        project_with_bounds(&Line, &s, &ProjectOptions::default(), Some([0.0, 0.0]), &b).unwrap();
    assert!(r.converged, "{r:?}");
    assert_eq!(r.params[0], 1.0, "{r:?}");
    assert!((r.params[1] - 3.0).abs() < 1e-9, "{r:?}");
    assert_eq!(r.at_bound, [true, false]);
    // Without the bound: the unconstrained line, nothing flagged.
    let r = project_with_bounds(
        &Line,
        &s,
        &ProjectOptions::default(),
        Some([0.0, 0.0]),
        &Bounds::unbounded(),
    )
    .unwrap();
    assert!((r.params[0] - 2.0).abs() < 1e-9 && (r.params[1] - 3.0).abs() < 1e-9);
    assert_eq!(r.at_bound, [false, false]);
}

#[test]
fn active_flags_each_side_relative_to_size() {
    let b = Bounds {
        lower: [1.0, -5.0, 0.0],
        upper: [1e3, 5.0, 1.0],
        log: [false; 3],
    };
    // On the lower bound, on the upper bound, inside.
    assert_eq!(b.active(&[1.0, 5.0, 0.5]), [true, true, false]);
    assert_eq!(b.active(&[2.0, 0.0, 1.0]), [false, false, true]);
    // Within 1e-9 relative: 1e3 (1 - 1e-10) is on the bound, 1e3 (1 - 1e-8) is not.
    assert_eq!(
        b.active(&[1e3 * (1.0 - 1e-10), 0.0, 0.5]),
        [true, false, false]
    );
    assert_eq!(
        b.active(&[1e3 * (1.0 - 1e-8), 0.0, 0.5]),
        [false, false, false]
    );
    // Zero on a zero bound is on it; 1e-12 above it is not (tolerance relative to |q|).
    assert_eq!(b.active(&[2.0, 0.0, 0.0]), [false, false, true]);
    assert_eq!(b.active(&[2.0, 0.0, 1e-12]), [false, false, false]);
    // Unbounded: never active.
    assert_eq!(
        Bounds::<2>::unbounded().active(&[0.0, 1e300]),
        [false, false]
    );
}

fn bad_parameter(r: Result<(), FitError>) -> (&'static str, f64) {
    match r {
        Err(FitError::BadParameter { name, value, .. }) => (name, value),
        other => panic!("expected BadParameter, got {other:?}"),
    }
}

#[test]
fn bounds_validate_refuses_bad_boxes() {
    let names = ["mu", "eps"];
    let ok = Bounds {
        lower: [0.0, 1.0],
        upper: [1.0, 10.0],
        log: [false, true],
    };
    assert!(ok.validate(&names).is_ok());
    // A fixed parameter (lower == upper) is allowed.
    let fixed = Bounds {
        lower: [0.5, 1.0],
        upper: [0.5, 10.0],
        ..ok
    };
    assert!(fixed.validate(&names).is_ok());
    let crossed = Bounds {
        lower: [0.0, 11.0],
        ..ok
    };
    assert_eq!(bad_parameter(crossed.validate(&names)), ("eps", 11.0));
    let nan_hi = Bounds {
        upper: [f64::NAN, 10.0],
        ..ok
    };
    assert_eq!(bad_parameter(nan_hi.validate(&names)).0, "mu");
    let nan_lo = Bounds {
        lower: [f64::NAN, 1.0],
        ..ok
    };
    assert_eq!(bad_parameter(nan_lo.validate(&names)).0, "mu");
    let log_zero = Bounds {
        lower: [0.0, 0.0],
        ..ok
    };
    assert_eq!(bad_parameter(log_zero.validate(&names)), ("eps", 0.0));
    let log_inf = Bounds {
        lower: [0.0, f64::INFINITY],
        upper: [1.0, f64::INFINITY],
        ..ok
    };
    assert_eq!(bad_parameter(log_inf.validate(&names)).0, "eps");
    // The projection refuses a bad box before solving.
    let r = project_with_bounds(
        &Rosenbrock,
        &samples(),
        &ProjectOptions::default(),
        None,
        &Bounds {
            lower: [1.0, 0.0],
            upper: [0.0, 1.0],
            log: [false; 2],
        },
    );
    assert!(
        matches!(r, Err(FitError::BadParameter { name: "q0", .. })),
        "{r:?}"
    );
}

fn bad_option(o: LmOptions) -> (&'static str, f64) {
    match o.validate() {
        Err(FitError::BadOption { field, value, .. }) => (field, value),
        other => panic!("expected BadOption, got {other:?}"),
    }
}

#[test]
fn lm_options_validate_refuses_bad_tolerances() {
    let d = LmOptions::default();
    assert!(d.validate().is_ok());
    // Zero tolerances are allowed (run to the iteration limit or an exact stop).
    assert!(LmOptions {
        xtol: 0.0,
        ftol: 0.0,
        gtol: 0.0,
        ..d
    }
    .validate()
    .is_ok());
    assert_eq!(
        bad_option(LmOptions { max_iter: 0, ..d }),
        ("max_iter", 0.0)
    );
    assert_eq!(bad_option(LmOptions { xtol: -1e-9, ..d }), ("xtol", -1e-9));
    assert_eq!(
        bad_option(LmOptions {
            ftol: f64::NAN,
            ..d
        })
        .0,
        "ftol"
    );
    assert_eq!(
        bad_option(LmOptions {
            gtol: f64::INFINITY,
            ..d
        }),
        ("gtol", f64::INFINITY)
    );
    // The projection refuses them before solving.
    let r = project_with_bounds(
        &Rosenbrock,
        &samples(),
        &opts(LmOptions { max_iter: 0, ..d }),
        None,
        &Bounds::unbounded(),
    );
    assert!(
        matches!(
            r,
            Err(FitError::BadOption {
                field: "max_iter",
                ..
            })
        ),
        "{r:?}"
    );
}
