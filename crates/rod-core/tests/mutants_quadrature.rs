//! Survivors of cargo-mutants on `src/quadrature.rs` (docs/reliability-testing.md): the
//! emptiness of the rules and the refusals of the composite rule's constructor.

use rod_core::quadrature::{CompositeGauss, GaussLegendre};

/// Every rule has nodes: a composite rule of at least one panel of at least one node is not
/// empty (its constructor refuses zero panels and zero nodes), and neither is a
/// Gauss-Legendre rule (n = 0 is the midpoint rule).
#[test]
fn rules_are_never_empty_and_zero_sizes_are_refused() {
    for (panels, order) in [(1, 1), (3, 2), (16, 8)] {
        let r = CompositeGauss::new(0.0, 0.2, panels, order).unwrap();
        assert!(!r.is_empty());
        assert_eq!(r.len(), panels * order);
        assert_eq!((r.panels(), r.order()), (panels, order));
        assert_eq!(r.interval(), (0.0, 0.2));
    }
    assert!(CompositeGauss::new(0.0, 0.2, 0, 4).is_err());
    assert!(CompositeGauss::new(0.0, 0.2, 4, 0).is_err());
    assert!(CompositeGauss::new(0.2, 0.2, 4, 4).is_err());
    assert!(CompositeGauss::new(0.0, f64::NAN, 4, 4).is_err());
    for n in 0..4 {
        assert!(!GaussLegendre::new(n).is_empty());
    }
}

/// Trapezoid weights of the smallest grids: none for no point, a zero weight for one point,
/// half the spacing each for two points (the `n < 2` guard: `<=` would zero the two-point
/// weights, `==` would underflow `n - 1` on an empty grid).
#[test]
fn trapezoid_weights_of_the_smallest_grids() {
    assert!(rod_core::quadrature::trapezoid_weights(&[]).is_empty());
    assert_eq!(rod_core::quadrature::trapezoid_weights(&[0.3]), [0.0]);
    assert_eq!(
        rod_core::quadrature::trapezoid_weights(&[0.5, 1.5]),
        [0.5, 0.5]
    );
}
