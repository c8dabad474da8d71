//! Tests written against cargo-mutants survivors in `src/project.rs`
//! (docs/reliability-testing.md): the defaults of `FitAnsatz`, the Lorentzian's bounds, and
//! the initial guess (equal maxima, no positive maximum, the half-maximum window).
// The defaults are exact values (0.0 and the bounds' infinities): compared exactly.
#![allow(clippy::float_cmp)]

mod common;

use common::{grid, Rng};
use fit::project::lorentz_mu_eps_bounds;
use fit::{lorentz_guess, Bounds, FitAnsatz, Samples};
use nalgebra::{DMatrix, DVector};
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

#[test]
fn a_profile_without_a_positive_maximum_gets_the_centred_default_guess() {
    // kappa <= 0 everywhere: mu at the middle of the samples, eps = 1 / span, k = 1.
    let s = [0.04, 0.08, 0.12, 0.16, 0.24];
    for kap in [
        [-1.0, -2.0, -0.5, -3.0, -1.0],
        [0.0; 5],
        [-1.0, 0.0, -1.0, -2.0, -1.0],
    ] {
        let g = lorentz_guess(&samples(&s, &kap));
        assert!((g.mu - 0.14).abs() < 1e-15, "{kap:?}: {g:?}");
        assert!((g.eps - 5.0).abs() < 1e-12, "{kap:?}: {g:?}");
        assert!((g.k - 1.0).abs() < 1e-15, "{kap:?}: {g:?}");
    }
}

/// The guess as `lorentz_guess` documents it, written out independently: the first maximum,
/// the contiguous run of samples above half of it (widened to 3 samples by the larger
/// neighbour, the left one on a tie), the least-squares parabola A + B s + C s^2 through
/// 1/kappa with weights kappa^4 (in s itself, not centred), then mu = -B / 2C, a = A - B^2 / 4C,
/// eps = sqrt(C / a), k = 1 / sqrt(a C).
fn reference_guess(s: &[f64], kap: &[f64]) -> (f64, f64, f64) {
    let mut imax = 0;
    for i in 1..kap.len() {
        if kap[i] > kap[imax] {
            imax = i;
        }
    }
    let half = kap[imax] / 2.0;
    let (mut l, mut r) = (imax, imax);
    while l >= 1 && kap[l - 1] > half {
        l -= 1;
    }
    while r + 1 < kap.len() && kap[r + 1] > half {
        r += 1;
    }
    while r + 1 - l < 3 {
        let left = if l >= 1 {
            kap[l - 1]
        } else {
            f64::NEG_INFINITY
        };
        let right = kap.get(r + 1).copied().unwrap_or(f64::NEG_INFINITY);
        if left >= right {
            l -= 1;
        } else {
            r += 1;
        }
    }
    let m = r + 1 - l;
    let a = DMatrix::from_fn(m, 3, |i, j| kap[l + i].powi(2) * s[l + i].powi(j as i32));
    let b = DVector::from_fn(m, |i, _| kap[l + i]);
    let p = a.svd(true, true).solve(&b, 1e-300).unwrap();
    let (aa, bb, cc) = (p[0], p[1], p[2]);
    let av = aa - bb * bb / (4.0 * cc);
    (-bb / (2.0 * cc), (cc / av).sqrt(), 1.0 / (av * cc).sqrt())
}

#[test]
fn the_guess_is_the_documented_parabola_over_the_half_maximum_window() {
    let mut rng = Rng::new(0x5eed_cafe);
    // (mu, eps, k, samples, relative noise): a wide window with noise, a window that must be
    // widened to 3 samples (a peak narrower than the spacing), a peak near the base.
    for (mu, eps, k, n, noise) in [
        (0.11, 35.0, 1.2, 60, 0.01),
        (0.1013, 700.0, 1.0, 41, 0.0),
        (0.1013, 700.0, 1.0, 41, 0.002),
        (0.0123, 60.0, 0.8, 50, 0.005),
        (0.17, 120.0, 1.5, 80, 0.01),
    ] {
        let s = grid(n, 0.2);
        let a = Lorentzian { k };
        let kap: Vec<f64> = s
            .iter()
            .map(|&x| a.value(x, &[mu, eps]) * (1.0 + noise * rng.normal()))
            .collect();
        check_against_reference(&s, &kap, &format!("case {mu} {eps}"));
        // The window is "above half": samples at exactly half the maximum, just outside it
        // on either side, stay out (set to a value off the Lorentzian, so that including
        // them would move the guess).
        let kmax = kap.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let imax = kap.iter().position(|&v| v == kmax).unwrap();
        let mut tied = kap.clone();
        if let Some(i) = (0..imax).rev().find(|&i| kap[i] <= kmax / 2.0) {
            tied[i] = kmax / 2.0;
        }
        if let Some(i) = (imax + 1..n).find(|&i| kap[i] <= kmax / 2.0) {
            tied[i] = kmax / 2.0;
        }
        check_against_reference(&s, &tied, &format!("case {mu} {eps}, ties at half"));
    }
}

fn check_against_reference(s: &[f64], kap: &[f64], what: &str) {
    let g = lorentz_guess(&samples(s, kap));
    let (rm, re, rk) = reference_guess(s, kap);
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert!(
        (g.mu - rm).abs() < 1e-9 * 0.2 && rel(g.eps, re) < 1e-8 && rel(g.k, rk) < 1e-8,
        "{what}: guess {g:?}, reference ({rm}, {re}, {rk})"
    );
}
