//! Muscle rigidity (Section II-C, Proposition 1): effective rigidities and the rigidity energy
//! density W^r = 1/2 (zeta1 EA (nu1 - 1)^2 + zeta2 EI kappa^2) u with its strain gradient.

// Exact comparisons are intended where a value is an input or exactly representable.
#![allow(clippy::float_cmp)]

use drag_muscle::RigidityModel;
use proptest::prelude::*;
use rod_core::params::MuscleParams;

proptest! {
    /// The strain gradient against central differences (W^r is quadratic in the strains, so the
    /// difference is exact up to round-off).
    #[test]
    fn energy_gradient_matches_fd(
        z1 in 0.0..30.0f64, z2 in 0.0..30.0f64, ea in 0.1..10.0f64, ei in 1e-6..1e-3f64,
        nu1 in 0.5..1.5f64, kappa in -300.0..300.0f64, u in 0.0..=1.0f64,
    ) {
        let m = RigidityModel::new(&MuscleParams::new(z1, z2).unwrap()).unwrap();
        let g = m.energy_gradient(ea, ei, nu1, kappa, u);
        let w = m.energy_density(ea, ei, nu1, kappa, u);
        prop_assert!(w >= 0.0);
        let (h1, h2) = (1e-6, 1e-6 * (1.0 + kappa.abs()));
        let d1 = (m.energy_density(ea, ei, nu1 + h1, kappa, u) - m.energy_density(ea, ei, nu1 - h1, kappa, u)) / (2.0 * h1);
        let d2 = (m.energy_density(ea, ei, nu1, kappa + h2, u) - m.energy_density(ea, ei, nu1, kappa - h2, u)) / (2.0 * h2);
        // No truncation error (quadratic); round-off EPS |W| / h, allowed 100 times over.
        let tol = |g: f64, h: f64| 1e-10 * g.abs() + 100.0 * f64::EPSILON * w / h + 1e-300;
        prop_assert!((g[0] - d1).abs() <= tol(g[0], h1), "{} vs {}", g[0], d1);
        prop_assert!((g[1] - d2).abs() <= tol(g[1], h2), "{} vs {}", g[1], d2);
        // Explicit formula.
        let expect = 0.5 * (z1 * ea * (nu1 - 1.0).powi(2) + z2 * ei * kappa * kappa) * u;
        prop_assert!((w - expect).abs() <= 1e-14 * (expect + 1e-300));
    }

    #[test]
    fn effective_rigidities(z1 in 0.0..30.0f64, z2 in 0.0..30.0f64, u in 0.0..=1.0f64) {
        let m = RigidityModel::new(&MuscleParams::new(z1, z2).unwrap()).unwrap();
        prop_assert!((m.ea_eff(2.0, u) - 2.0 * (1.0 + z1 * u)).abs() < 1e-13);
        prop_assert!((m.ei_eff(3.0, u) - 3.0 * (1.0 + z2 * u)).abs() < 1e-13);
        prop_assert!(m.ea_eff(2.0, 0.0) == 2.0 && m.ei_eff(3.0, 0.0) == 3.0);
    }
}

#[test]
fn rigidity_energy_vanishes_in_reference_state_and_without_activation() {
    let m = RigidityModel::new(&MuscleParams::paper()).unwrap();
    assert_eq!((m.zeta1, m.zeta2), (15.0, 15.0));
    assert_eq!(m.energy_density(1.0, 1e-6, 1.0, 0.0, 1.0), 0.0);
    assert_eq!(m.energy_density(1.0, 1e-6, 1.3, 50.0, 0.0), 0.0);
    assert_eq!(m.energy_gradient(1.0, 1e-6, 1.0, 0.0, 1.0), [0.0, 0.0]);
    assert!(RigidityModel::new(&MuscleParams {
        zeta1: -1.0,
        zeta2: 0.0
    })
    .is_err());
    let e = RigidityModel::new(&MuscleParams {
        zeta1: 0.0,
        zeta2: f64::NAN,
    })
    .unwrap_err();
    assert!(e.to_string().contains("zeta2"), "{e}");
}
