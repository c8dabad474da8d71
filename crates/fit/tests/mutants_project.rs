//! Tests written against cargo-mutants survivors in `src/project.rs`
//! (docs/reliability-testing.md): the defaults of `FitAnsatz`, the Lorentzian's bounds, and
//! the initial guess on a profile with two equal maxima.

use fit::project::lorentz_mu_eps_bounds;
use fit::{lorentz_guess, Bounds, FitAnsatz, Samples};
use rod_core::ansatz::{AffineCurvature, ConstantCurvature, CurvatureAnsatz, Jet, Lorentzian};

fn samples(s: &[f64], kappa: &[f64]) -> Samples {
    Samples::new(s.to_vec(), kappa.to_vec()).unwrap()
}

/// A user's ansatz that takes every default of `FitAnsatz`.
struct Quadratic;

impl CurvatureAnsatz<1> for Quadratic {
    fn names(&self) -> [&'static str; 1] {
        ["c"]
    }

    fn curvature_jet(&self, s: f64, q: &[f64; 1]) -> Jet<1> {
        Jet {
            value: q[0] * s * s,
            grad: [s * s],
            hess: [[0.0]],
        }
    }
}

impl FitAnsatz<1> for Quadratic {}

#[test]
fn the_defaults_are_zero_unbounded_and_not_a_bend() {
    let smp = samples(&[0.0, 0.1, 0.2], &[1.0, 3.0, 2.0]);
    assert_eq!(Quadratic.initial_guess(&smp), [0.0]);
    assert_eq!(Quadratic.bounds(&smp), Bounds::<1>::unbounded());
    assert!(!Quadratic.single_bend());
    assert_eq!(ConstantCurvature.initial_guess(&smp), [0.0]);
    assert_eq!(AffineCurvature.initial_guess(&smp), [0.0, 0.0]);
    assert!(!ConstantCurvature.single_bend() && !AffineCurvature.single_bend());
    assert!(Lorentzian { k: 1.0 }.single_bend());
}

#[test]
fn lorentzian_bounds_are_the_documented_box() {
    // Samples on [0.05, 0.25]: span l = 0.2, mu in [a - l, b + l], eps in [0.01 / l, 1e4 / l].
    let smp = samples(&[0.05, 0.1, 0.15, 0.25], &[1.0, 2.0, 1.5, 0.5]);
    let (lo, hi) = lorentz_mu_eps_bounds(&smp);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
    assert!(
        close(lo[0], -0.15) && close(hi[0], 0.45),
        "mu in [{}, {}]",
        lo[0],
        hi[0]
    );
    assert!(
        close(lo[1], 0.05) && close(hi[1], 5e4),
        "eps in [{}, {}]",
        lo[1],
        hi[1]
    );
    let b = Lorentzian { k: 1.0 }.bounds(&smp);
    assert_eq!((b.lower, b.upper, b.log), (lo, hi, [false, true]));
}

#[test]
fn equal_maxima_take_the_first_in_the_fallback() {
    // 1/kappa through the three samples above half the maximum is concave (1, 1.11, 1), so
    // the parabola is refused and the guess falls back to the peak sample: of two equal
    // maxima, the first.
    let s = [0.0, 0.05, 0.1, 0.15, 0.2];
    let g = lorentz_guess(&samples(&s, &[0.1, 1.0, 0.9, 1.0, 0.1]));
    assert!((g.mu - 0.05).abs() < 1e-15, "{g:?}");
    let g = lorentz_guess(&samples(&s, &[0.2, 1.0, 0.8, 1.0, 0.1]));
    assert!((g.mu - 0.05).abs() < 1e-15, "{g:?}");
}
