//! Gauss-Legendre rules: exactness, weights, composite convergence order, cumulative integrals,
//! and convergence on the paper's sharpest bend.

// Exact comparisons are intended where a value is an input (Table I) or exactly representable.
#![allow(clippy::float_cmp)]

use proptest::prelude::*;
use rod_core::quadrature::{
    cumulative_trapezoid, trapezoid_weights, CompositeGauss, GaussLegendre,
};

/// int_{-1}^{1} x^d.
fn monomial_integral(d: u32) -> f64 {
    if d % 2 == 1 {
        0.0
    } else {
        2.0 / (d as f64 + 1.0)
    }
}

#[test]
fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
    for n in 1..=24usize {
        let gl = GaussLegendre::new(n);
        assert_eq!(gl.len(), n);
        for d in 0..(2 * n as u32) {
            let q: f64 = gl
                .nodes()
                .iter()
                .zip(gl.weights())
                .map(|(x, w)| w * x.powi(d as i32))
                .sum();
            assert!(
                (q - monomial_integral(d)).abs() <= 1e-14,
                "n = {n}, degree {d}: {q} vs {}",
                monomial_integral(d)
            );
        }
        // ... and not beyond: x^(2n) is integrated with the known Gauss error
        // 2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3) (2n)!  (f^(2n) = (2n)!).
        if n <= 8 {
            let d = 2 * n as i32;
            let q: f64 = gl
                .nodes()
                .iter()
                .zip(gl.weights())
                .map(|(x, w)| w * x.powi(d))
                .sum();
            let fact = |m: usize| (1..=m).map(|i| i as f64).product::<f64>();
            let err = 2f64.powi(2 * n as i32 + 1) * fact(n).powi(4)
                / ((2 * n + 1) as f64 * fact(2 * n).powi(2));
            assert!(
                ((monomial_integral(d as u32) - q) - err).abs() <= 1e-12 * (1.0 + err),
                "n = {n}: Gauss error {} vs theory {err}",
                monomial_integral(d as u32) - q
            );
        }
    }
}

#[test]
fn gauss_legendre_nodes_and_weights_are_well_formed() {
    for n in 1..=40usize {
        let gl = GaussLegendre::new(n);
        let sum: f64 = gl.weights().iter().sum();
        assert!((sum - 2.0).abs() <= 1e-14 * n as f64, "n = {n}: sum {sum}");
        assert!(gl.weights().iter().all(|&w| w > 0.0));
        for w in gl.nodes().windows(2) {
            assert!(w[0] < w[1], "n = {n}: nodes not ascending");
        }
        for i in 0..n {
            assert!(gl.nodes()[i].abs() < 1.0);
            assert!((gl.nodes()[i] + gl.nodes()[n - 1 - i]).abs() <= 1e-15);
            assert!((gl.weights()[i] - gl.weights()[n - 1 - i]).abs() <= 1e-15);
        }
    }
    // The 2-point rule is +-1/sqrt(3) with unit weights.
    let gl = GaussLegendre::new(2);
    assert!((gl.nodes()[1] - 1.0 / 3f64.sqrt()).abs() <= 2.0 * f64::EPSILON);
    assert!((gl.weights()[0] - 1.0).abs() < 1e-15);
    assert!(!gl.is_empty());
    // n = 0 is treated as 1 (the midpoint rule).
    let g0 = GaussLegendre::new(0);
    assert_eq!(g0.nodes(), &[0.0]);
    assert!((g0.weights()[0] - 2.0).abs() < 1e-15);
}

proptest! {
    /// A composite rule of `order` nodes integrates a random polynomial of degree 2 order - 1
    /// on a random interval exactly.
    #[test]
    fn composite_rule_is_exact_for_polynomials(
        a in -1.0..1.0f64, len in 0.01..2.0f64, panels in 1usize..8, order in 1usize..8,
        coeffs in proptest::collection::vec(-1.0..1.0f64, 16),
    ) {
        let b = a + len;
        let rule = CompositeGauss::new(a, b, panels, order).unwrap();
        let deg = 2 * order - 1;
        let p = |x: f64| (0..=deg).map(|d| coeffs[d] * x.powi(d as i32)).sum::<f64>();
        let exact: f64 = (0..=deg)
            .map(|d| coeffs[d] * (b.powi(d as i32 + 1) - a.powi(d as i32 + 1)) / (d as f64 + 1.0))
            .sum();
        // The closed form's terms cancel (b up to 3, degree up to 13: terms of 1e5 for an
        // integral of 1), so it is exact only to rounding of its terms: the bound is
        // relative to them (a seeded run drew len = 1.6, degree 13: 3.3e-13 of the integral,
        // 2.1e-16 of the terms, 2.1e3).
        let terms: f64 = (0..=deg)
            .map(|d| coeffs[d].abs() * (b.abs().powi(d as i32 + 1) + a.abs().powi(d as i32 + 1)) / (d as f64 + 1.0))
            .sum();
        let q = rule.integrate(p);
        let vals: Vec<f64> = rule.nodes().iter().map(|&x| p(x)).collect();
        prop_assert!((q - exact).abs() <= 1e-13 * (1.0 + exact.abs().max(terms)), "{q} vs {exact}");
        prop_assert!((rule.integrate_values(&vals) - q).abs() <= 1e-15 * (1.0 + q.abs()));
        let wsum: f64 = rule.weights().iter().sum();
        prop_assert!((wsum - len).abs() <= 1e-14 * (1.0 + len));
        prop_assert_eq!(rule.len(), panels * order);
        prop_assert!(rule.nodes().windows(2).all(|w| w[0] < w[1]));
        prop_assert!(rule.nodes()[0] > a && *rule.nodes().last().unwrap() < b);
    }
}

/// Composite n-point Gauss converges as h^(2n): halving the panel width divides the error by
/// ~2^(2n). Measured on int_0^2 cos(3x) = sin(6)/3 with panel counts where the error is far
/// above round-off.
#[test]
fn composite_rule_converges_with_order_2n() {
    let exact = 6f64.sin() / 3.0;
    for &(order, p0) in &[(1usize, 16usize), (2, 8), (3, 4), (4, 4)] {
        let err = |panels: usize| {
            let rule = CompositeGauss::new(0.0, 2.0, panels, order).unwrap();
            (rule.integrate(|x| (3.0 * x).cos()) - exact).abs()
        };
        let (e1, e2) = (err(p0), err(2 * p0));
        assert!(
            e2 > 1e-13,
            "order {order}: error {e2} at round-off, pick fewer panels"
        );
        let rate = (e1 / e2).log2();
        let expected = 2.0 * order as f64;
        println!(
            "order {order}: panels {p0} -> {}: errors {e1:.3e} -> {e2:.3e}, rate {rate:.3}",
            2 * p0
        );
        assert!(
            (rate - expected).abs() < 0.3,
            "order {order}: observed rate {rate}, expected {expected} (errors {e1}, {e2})"
        );
    }
}

/// Cumulative integrals at the nodes match the antiderivative; the in-panel interpolation error
/// falls at least as h^(order) when the panels are halved.
#[test]
fn cumulative_matches_antiderivative() {
    let f = |x: f64| (2.0 * x).exp() * x.cos();
    // F' = f with F = e^{2x} (2 cos x + sin x) / 5.
    let big_f = |x: f64| (2.0 * x).exp() * (2.0 * x.cos() + x.sin()) / 5.0;
    let (a, b) = (-0.5, 1.5);
    let err = |panels: usize, order: usize| {
        let rule = CompositeGauss::new(a, b, panels, order).unwrap();
        let vals: Vec<f64> = rule.nodes().iter().map(|&x| f(x)).collect();
        let mut out = vec![0.0; rule.len()];
        rule.cumulative(&vals, &mut out);
        rule.nodes()
            .iter()
            .zip(&out)
            .map(|(&x, &c)| (c - (big_f(x) - big_f(a))).abs())
            .fold(0.0, f64::max)
    };
    assert!(err(8, 10) < 1e-13, "spectral accuracy: {}", err(8, 10));
    for order in [2usize, 3, 4] {
        let (e1, e2) = (err(4, order), err(8, order));
        let rate = (e1 / e2).log2();
        assert!(
            rate > order as f64 - 0.3,
            "order {order}: cumulative rate {rate}"
        );
    }
    // The last cumulative node plus the rest of its panel is the full integral.
    let rule = CompositeGauss::new(a, b, 3, 6).unwrap();
    let vals: Vec<f64> = rule.nodes().iter().map(|&x| f(x)).collect();
    let total = rule.integrate_values(&vals);
    assert!((total - (big_f(b) - big_f(a))).abs() < 1e-6);
    // Short buffers are processed panel-wise without panicking.
    let mut short = vec![0.0; 7];
    rule.cumulative(&vals, &mut short);
    assert_eq!(short[6], 0.0);
    assert!(short[5] > 0.0);
    assert_eq!(rule.cumulative_matrix().len(), 36);
    assert_eq!(rule.panels(), 3);
    assert_eq!(rule.order(), 6);
    assert_eq!(rule.interval(), (a, b));
}

/// On the paper's sharpest bend (eps = 500 1/m, width 2 mm, on an arm of 0.2 m) the composite
/// rule converges to the closed form k [atan(eps (L - mu)) + atan(eps mu)], and the error
/// decreases steadily once the panels resolve the bend.
#[test]
fn composite_rule_converges_on_sharp_lorentzian() {
    let (k, mu, eps, l) = (1.2, 0.1, 500.0, 0.2);
    let phi = |s: f64| k * eps / (1.0 + (eps * (s - mu)).powi(2));
    let exact = k * ((eps * (l - mu)).atan() + (eps * mu).atan());
    let errs: Vec<f64> = [8usize, 32, 128, 512]
        .iter()
        .map(|&p| (CompositeGauss::new(0.0, l, p, 8).unwrap().integrate(phi) - exact).abs())
        .collect();
    for w in errs.windows(2) {
        assert!(
            w[1] < 0.1 * w[0] || w[1] < 1e-13,
            "no convergence: {errs:?}"
        );
    }
    assert!(
        errs[0] > 1e-3,
        "8 panels should not resolve a 2 mm bend: {errs:?}"
    );
    assert!(errs[3] < 1e-13, "{errs:?}");
}

#[test]
fn composite_rule_refuses_bad_input() {
    assert!(CompositeGauss::new(0.0, 0.0, 4, 4).is_err());
    assert!(CompositeGauss::new(1.0, 0.0, 4, 4).is_err());
    assert!(CompositeGauss::new(f64::NAN, 1.0, 4, 4).is_err());
    assert!(CompositeGauss::new(0.0, f64::INFINITY, 4, 4).is_err());
    let e = CompositeGauss::new(0.0, 1.0, 0, 4).unwrap_err().to_string();
    assert!(e.contains("panels"), "{e}");
    let e = CompositeGauss::new(0.0, 1.0, 4, 0).unwrap_err().to_string();
    assert!(e.contains("order"), "{e}");
}

#[test]
fn trapezoid_helpers() {
    let x = [0.0, 0.1, 0.25, 0.7, 1.0];
    let f: Vec<f64> = x.iter().map(|&t| 3.0 - 2.0 * t).collect();
    let mut out = [0.0; 5];
    cumulative_trapezoid(&x, &f, &mut out);
    for (xi, ci) in x.iter().zip(&out) {
        assert!(
            (ci - (3.0 * xi - xi * xi)).abs() < 1e-15,
            "linear f is integrated exactly"
        );
    }
    let w = trapezoid_weights(&x);
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    let q: f64 = w.iter().zip(&f).map(|(a, b)| a * b).sum();
    assert!((q - out[4]).abs() < 1e-15);
    assert_eq!(trapezoid_weights(&[0.3]), vec![0.0]);
    // Mismatched lengths: nothing panics, the common prefix is processed.
    let mut short = [9.0; 2];
    cumulative_trapezoid(&x, &f, &mut short);
    assert_eq!(short[0], 0.0);
    assert!((short[1] - out[1]).abs() < 1e-15);
    cumulative_trapezoid(&[], &[], &mut short);
}

/// The one cumulative-integral kernel: its split (even orders) and dense forms are the same
/// linear map to round-off, for scalar, planar-pair and 8-lane channel blocks, on smooth and
/// rough values; an odd order has no split; `CompositeGauss::cumulative` is the kernel's
/// panel-major cumulation.
#[test]
fn panel_cumulator_split_and_dense_forms_agree() {
    for (panels, order) in [(16, 10), (5, 8), (3, 6), (4, 7), (2, 4), (16, 8)] {
        let rule = CompositeGauss::new(0.0, 0.2, panels, order).unwrap();
        let cum = rule.cumulator();
        assert_eq!(cum.split().is_some(), order % 2 == 0, "order {order}");
        assert_eq!((cum.order(), cum.panels()), (order, panels));
        let vals: Vec<[[f64; 2]; 2]> = rule
            .nodes()
            .iter()
            .enumerate()
            .map(|(j, &s)| {
                let r = if j % 3 == 0 { 1.0 } else { -0.7 };
                [[(40.0 * s).sin(), r], [s * s - 0.01, (-(s * 30.0)).exp()]]
            })
            .collect();
        let n = rule.len();
        let mut dense = vec![[[0.0; 2]; 2]; n];
        let mut fast = vec![[[0.0; 2]; 2]; n];
        cum.cumulate_dense(&vals, &mut dense);
        cum.cumulate(&vals, &mut fast);
        let scale: f64 = vals
            .iter()
            .zip(rule.weights())
            .map(|(c, w)| w * c.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())))
            .sum();
        for (a, b) in dense
            .iter()
            .flatten()
            .flatten()
            .zip(fast.iter().flatten().flatten())
        {
            assert!((a - b).abs() <= 1e-14 * scale, "order {order}: {a} vs {b}");
        }
        // Scalar channel: CompositeGauss::cumulative is the same kernel, and it integrates a
        // smooth function to its antiderivative.
        let f: Vec<f64> = vals.iter().map(|v| v[0][0]).collect();
        let mut one = vec![0.0; n];
        rule.cumulative(&f, &mut one);
        for (x, v) in one.iter().zip(&fast) {
            assert_eq!(x.to_bits(), v[0][0].to_bits(), "order {order}");
        }
        // Eight lanes (eight panels side by side, as the ROM's fused kernel stores them): lane
        // l of the block result equals panel l's own in-panel integral, bit for bit.
        let lanes: Vec<[f64; 8]> = (0..order)
            .map(|k| std::array::from_fn(|l| f[(l % panels) * order + k]))
            .collect();
        let mut lane_out = vec![[0.0; 8]; order];
        let lane_tot = cum.panel(|k| lanes[k], |j, x| lane_out[j] = x);
        for l in 0..8 {
            let p = l % panels;
            let mut own = vec![0.0; order];
            let tot = cum.panel(|k| f[p * order + k], |j, x| own[j] = x);
            assert_eq!(tot.to_bits(), lane_tot[l].to_bits());
            for j in 0..order {
                assert_eq!(own[j].to_bits(), lane_out[j][l].to_bits());
            }
        }
    }
}
