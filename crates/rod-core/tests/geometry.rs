//! Tapered-arm geometry and rigidities (paper Section IV): r(s) linear from r_base to r_tip,
//! A = pi r^2, I = A^2 / (4 pi), rho A, rho I, EA, GA, EI, and the paper's shear modulus.

// Exact comparisons are intended where a value is exactly representable.
#![allow(clippy::float_cmp)]

use proptest::prelude::*;
use rod_core::params::RodParams;
use std::f64::consts::PI;

fn rod() -> impl Strategy<Value = RodParams> {
    (
        0.01..2.0f64,
        1e-4..0.1f64,
        1e-4..0.1f64,
        100.0..5000.0f64,
        1e2..1e9f64,
        -0.99..0.5f64,
    )
        .prop_map(|(l, rb, rt, rho, e, nu)| RodParams::new(l, rb, rt, rho, e, nu).unwrap())
}

proptest! {
    #[test]
    fn radius_interpolates_base_to_tip(p in rod(), x in 0.0..=1.0f64) {
        let rel = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-300);
        prop_assert!(rel(p.radius(0.0), p.base_radius));
        prop_assert!(rel(p.radius(p.length), p.tip_radius));
        let s = x * p.length;
        let r = p.tip_radius * x + p.base_radius * (1.0 - x);
        // radius(s) recomputes x = s / L, off by a rounding unit of x, which moves r by
        // eps |r_tip - r_base|: against a thin tip that is more than eps r (a seeded run drew
        // r_base = 0.041 m, r_tip = 1e-4 m at x = 0.996: 1.8e-14 of r), so the interpolation
        // is held to the size of its end values.
        let ends = p.base_radius.max(p.tip_radius);
        prop_assert!((p.radius(s) - r).abs() <= 1e-14 * ends, "{} vs {r}", p.radius(s));
        prop_assert!(
            (p.radius_ratio(s) - r / p.base_radius).abs() <= 1e-14 * ends / p.base_radius
        );
        prop_assert!(rel(p.radius_ratio(0.0), 1.0));
    }

    #[test]
    fn section_quantities(p in rod(), x in 0.0..=1.0f64) {
        let rel = |a: f64, b: f64| (a - b).abs() <= 1e-13 * b.abs();
        let s = x * p.length;
        let r = p.radius(s);
        let a = p.area(s);
        prop_assert!(rel(a, PI * r * r));
        prop_assert!(rel(p.second_moment(s), a * a / (4.0 * PI)));
        // I = A^2/(4 pi) is the disc's pi r^4 / 4.
        prop_assert!(rel(p.second_moment(s), PI * r.powi(4) / 4.0));
        prop_assert!(rel(p.rho_a(s), p.density * a));
        prop_assert!(rel(p.rho_i(s), p.density * p.second_moment(s)));
        prop_assert!(rel(p.ea(s), p.youngs_modulus * a));
        prop_assert!(rel(p.ei(s), p.youngs_modulus * p.second_moment(s)));
        prop_assert!(rel(p.ga(s), p.shear_modulus() * a));
        prop_assert!(rel(p.shear_modulus(), (4.0 / 3.0) * p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio))));
    }
}

/// The paper's numbers: G = (4/3) 10 kPa / 3 = 4444.4 Pa; at the base A = pi 1e-4 m^2.
#[test]
fn paper_geometry() {
    let p = RodParams::paper();
    assert!((p.shear_modulus() - 40_000.0 / 9.0).abs() < 1e-9);
    assert!((p.area(0.0) - PI * 1e-4).abs() < 1e-18);
    assert!((p.second_moment(0.0) - PI * 1e-8 / 4.0).abs() < 1e-22);
    assert!((p.radius(0.1) - 0.0055).abs() < 1e-15);
    assert!((p.radius_ratio(0.2) - 0.1).abs() < 1e-15);
    assert!((p.rho_a(0.0) - 1042.0 * PI * 1e-4).abs() < 1e-15);
}

proptest! {
    /// W^e = 1/2 (EA (nu1 - 1)^2 + GA nu2^2 + EI kappa^2) and its strain gradient (the stresses)
    /// against central differences (quadratic: no truncation error; round-off EPS |W| / h).
    #[test]
    fn elastic_energy_and_stress(
        p in rod(), x in 0.0..=1.0f64, nu1 in 0.5..1.5f64, nu2 in -0.5..0.5f64,
        kappa in -300.0..300.0f64,
    ) {
        let s = x * p.length;
        let w = p.elastic_energy_density(s, nu1, nu2, kappa);
        let expect = 0.5 * (p.ea(s) * (nu1 - 1.0).powi(2) + p.ga(s) * nu2 * nu2 + p.ei(s) * kappa * kappa);
        prop_assert!((w - expect).abs() <= 1e-14 * expect.max(1e-300));
        prop_assert_eq!(p.elastic_energy_density(s, 1.0, 0.0, 0.0), 0.0);
        let g = p.elastic_stress(s, nu1, nu2, kappa);
        let hs = [1e-6, 1e-6, 1e-6 * (1.0 + kappa.abs())];
        for (i, h) in hs.into_iter().enumerate() {
            let mut a = [nu1, nu2, kappa];
            let mut b = a;
            a[i] += h;
            b[i] -= h;
            let fd = (p.elastic_energy_density(s, a[0], a[1], a[2])
                - p.elastic_energy_density(s, b[0], b[1], b[2]))
                / (2.0 * h);
            let tol = 1e-10 * g[i].abs() + 100.0 * f64::EPSILON * w / h + 1e-300;
            prop_assert!((fd - g[i]).abs() <= tol, "component {i}: {} vs fd {fd}", g[i]);
        }
    }
}
