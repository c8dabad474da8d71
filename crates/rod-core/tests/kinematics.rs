//! Kinematics: curvature -> angle -> centreline (eq. pos-orien), material-frame velocity, the
//! planar frame, and discrete strains (nu1, nu2, kappa).

// Exact comparisons are intended where a value is an input (Table I) or exactly representable.
#![allow(clippy::float_cmp)]

use proptest::prelude::*;
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};
use rod_core::frame::Frame;
use rod_core::kinematics::{
    centreline_from_curvature, centreline_from_curvature_tol, lab_velocity, material_velocity,
    strains_from_discrete, wrap_angle, CENTRELINE_TOL,
};
use rod_core::quadrature::CompositeGauss;
use std::f64::consts::PI;

const L0: f64 = 0.2;

fn grid(n: usize) -> Vec<f64> {
    (0..=n).map(|i| L0 * i as f64 / n as f64).collect()
}

/// Constant curvature c gives the circular arc x = (sin(t0 + c s) - sin t0)/c,
/// y = (cos t0 - cos(t0 + c s))/c (evaluated as products, chord 2 sin(c s / 2)/c along the
/// mid angle), with and without the closed-form angle.
#[test]
fn constant_curvature_gives_circular_arc() {
    for &(c, t0) in &[(5.0, 0.3), (-31.4, PI / 6.0), (100.0, -1.0), (1e-3, 2.0)] {
        let s = grid(40);
        let angle = move |x: f64| c * x;
        for closed in [true, false] {
            let a: Option<&dyn Fn(f64) -> f64> = if closed { Some(&angle) } else { None };
            let cl = centreline_from_curvature(|_| c, a, t0, &s).unwrap();
            for i in 0..s.len() {
                let si = s[i];
                // sin b - sin a and cos a - cos b as products (no cancellation for small c).
                let (mid, half) = (t0 + 0.5 * c * si, 0.5 * c * si);
                let chord = if half == 0.0 {
                    0.0
                } else {
                    2.0 * half.sin() / c
                };
                let x = mid.cos() * chord;
                let y = mid.sin() * chord;
                assert!(
                    (cl.x[i] - x).abs() < 1e-13,
                    "c {c} closed {closed}: x {} vs {x}",
                    cl.x[i]
                );
                assert!(
                    (cl.y[i] - y).abs() < 1e-13,
                    "c {c} closed {closed}: y {} vs {y}",
                    cl.y[i]
                );
                assert!((cl.theta[i] - (t0 + c * si)).abs() < 1e-13);
                assert_eq!(cl.s[i], si);
            }
            // The arc lies on its circle of radius 1/|c| around the centre.
            let (cx, cy) = (-t0.sin() / c, t0.cos() / c);
            for i in 0..s.len() {
                let r = (cl.x[i] - cx).hypot(cl.y[i] - cy);
                assert!((r - 1.0 / c.abs()).abs() < 1e-12 * (1.0 + 1.0 / c.abs()));
            }
        }
    }
}

#[test]
fn zero_curvature_is_a_straight_line() {
    let s = grid(7);
    let cl = centreline_from_curvature(|_| 0.0, None, 0.7, &s).unwrap();
    for i in 0..s.len() {
        assert!((cl.x[i] - s[i] * 0.7f64.cos()).abs() < 1e-16);
        assert!((cl.y[i] - s[i] * 0.7f64.sin()).abs() < 1e-16);
        assert_eq!(cl.theta[i], 0.7);
    }
}

/// Reference centreline: int_0^s (cos, sin)(theta0 + Theta) by 4000 panels x 10 Gauss nodes per
/// unit of L0 (panel width 0.05 mm, 40 times narrower than the sharpest bend).
fn reference(l: &Lorentzian, q: &[f64; 2], t0: f64, s: f64) -> (f64, f64) {
    if s == 0.0 {
        return (0.0, 0.0);
    }
    let panels = ((4000.0 * s / L0).ceil() as usize).max(1);
    let rule = CompositeGauss::new(0.0, s, panels, 10).unwrap();
    let x = rule.integrate(|x| (t0 + l.angle(x, q)).cos());
    let y = rule.integrate(|x| (t0 + l.angle(x, q)).sin());
    (x, y)
}

/// The Lorentzian centreline against the fine reference, from a gentle bend to the sharpest of
/// the physical range (eps = 500 1/m), with the closed-form angle and with the angle carried by
/// quadrature of the curvature. Asserted: the target CENTRELINE_TOL * L0 = 2e-13 m (measured: ~2e-15 m).
#[test]
fn lorentzian_centreline_matches_fine_reference() {
    let l = Lorentzian::new(1.2).unwrap();
    let s = grid(25);
    for &(mu, eps, t0) in &[
        (0.04, 100.0, PI / 6.0),
        (0.1, 500.0, 0.0),
        (0.124, 44.3, 0.0),
        (0.19, 300.0, 1.0),
    ] {
        let q = [mu, eps];
        let angle = |x: f64| l.angle(x, &q);
        let kappa = |x: f64| l.value(x, &q);
        let closed = centreline_from_curvature(kappa, Some(&angle), t0, &s).unwrap();
        let quad = centreline_from_curvature(kappa, None, t0, &s).unwrap();
        let mut worst = [0.0f64; 2];
        for i in 0..s.len() {
            let (xr, yr) = reference(&l, &q, t0, s[i]);
            for (name, cl) in [("closed", &closed), ("quadrature", &quad)] {
                let err = (cl.x[i] - xr).hypot(cl.y[i] - yr);
                worst[usize::from(name == "quadrature")] =
                    worst[usize::from(name == "quadrature")].max(err);
                assert!(
                    err < CENTRELINE_TOL * L0,
                    "{name}, eps {eps}, s {}: error {err:e} m",
                    s[i]
                );
                let th = t0 + l.angle(s[i], &q);
                assert!(
                    (cl.theta[i] - th).abs() < 1e-11,
                    "{name}: theta {} vs {th}",
                    cl.theta[i]
                );
            }
        }
        println!(
            "eps {eps}: worst position error closed {:.2e} m, quadrature {:.2e} m",
            worst[0], worst[1]
        );
    }
}

/// The samples need not start at the base nor be uniform; a looser tolerance stays within it.
#[test]
fn centreline_on_sparse_samples_and_loose_tolerance() {
    let l = Lorentzian::new(1.65).unwrap();
    let q = [0.124, 44.3];
    let angle = |x: f64| l.angle(x, &q);
    let s = [0.05, 0.123, 0.2];
    let cl = centreline_from_curvature(|x| l.value(x, &q), Some(&angle), 0.0, &s).unwrap();
    let loose = centreline_from_curvature_tol(|x| l.value(x, &q), None, 0.0, &s, 1e-7).unwrap();
    for i in 0..s.len() {
        let (xr, yr) = reference(&l, &q, 0.0, s[i]);
        assert!((cl.x[i] - xr).hypot(cl.y[i] - yr) < 1e-13);
        assert!((loose.x[i] - xr).hypot(loose.y[i] - yr) < 1e-7 * L0);
    }
}

#[test]
fn centreline_refuses_bad_samples() {
    let k = |_: f64| 1.0;
    assert!(centreline_from_curvature(k, None, 0.0, &[0.1, 0.1]).is_err());
    assert!(centreline_from_curvature(k, None, 0.0, &[0.2, 0.1]).is_err());
    assert!(centreline_from_curvature(k, None, 0.0, &[-0.1, 0.1]).is_err());
    assert!(centreline_from_curvature(k, None, 0.0, &[0.0, f64::NAN]).is_err());
    assert!(centreline_from_curvature(k, None, f64::NAN, &[0.1]).is_err());
    assert!(centreline_from_curvature_tol(k, None, 0.0, &[0.1], 0.0).is_err());
    let e = centreline_from_curvature(k, None, 0.0, &[0.2, 0.1])
        .unwrap_err()
        .to_string();
    assert!(e.contains('s'), "{e}");
    let empty = centreline_from_curvature(k, None, 0.0, &[]).unwrap();
    assert!(empty.s.is_empty());
    // A curvature that is NaN gives NaN positions, never a hang or a panic.
    let cl = centreline_from_curvature(|_| f64::NAN, None, 0.0, &[0.1]).unwrap();
    assert!(cl.x[0].is_nan());
}

proptest! {
    /// v = v1 a + v2 b, and the map is a rotation (norm-preserving, inverse = transpose).
    #[test]
    fn material_velocity_components(theta in -10.0..10.0f64, vx in -5.0..5.0f64, vy in -5.0..5.0f64) {
        let m = material_velocity(theta, [vx, vy]);
        let f = Frame::from_angle(theta);
        let (a, b) = (f.a(), f.b());
        prop_assert!((m[0] * a[0] + m[1] * b[0] - vx).abs() < 1e-14);
        prop_assert!((m[0] * a[1] + m[1] * b[1] - vy).abs() < 1e-14);
        prop_assert!((m[0] - (vx * a[0] + vy * a[1])).abs() < 1e-14);
        prop_assert!((m[1] - (vx * b[0] + vy * b[1])).abs() < 1e-14);
        prop_assert!((m[0].hypot(m[1]) - vx.hypot(vy)).abs() < 1e-14);
        let back = lab_velocity(theta, m);
        prop_assert!((back[0] - vx).abs() < 1e-14 && (back[1] - vy).abs() < 1e-14);
        // The paper's matrix [cos sin; -sin cos] (Section III-D).
        let (s, c) = theta.sin_cos();
        prop_assert!((m[0] - (c * vx + s * vy)).abs() < 1e-14);
        prop_assert!((m[1] - (-s * vx + c * vy)).abs() < 1e-14);
    }

    #[test]
    fn frame_is_a_rotation(theta in -PI..PI, d in -1.0..1.0f64) {
        let f = Frame::from_angle(theta);
        prop_assert!((f.c * f.c + f.s * f.s - 1.0).abs() < 1e-15);
        prop_assert!((f.angle() - theta).abs() < 1e-14);
        let (a, b) = (f.a(), f.b());
        prop_assert!((a[0] * b[0] + a[1] * b[1]).abs() < 1e-15);
        // b is a turned by +90 degrees.
        prop_assert!((a[0] * b[1] - a[1] * b[0] - 1.0).abs() < 1e-15);
        let r = f.rotated(d);
        let e = Frame::from_angle(theta + d);
        prop_assert!((r.c - e.c).abs() < 1e-15 && (r.s - e.s).abs() < 1e-15);
    }

    /// A straight rod at any angle: nu1 = 1, nu2 = 0, kappa = 0; uniformly stretched by lambda
    /// and sheared by gamma: (nu1, nu2) = (lambda, gamma).
    #[test]
    fn strains_of_straight_stretched_sheared_rod(
        theta in -PI..PI, lambda in 0.5..2.0f64, gamma in -0.5..0.5f64, n in 2usize..40,
        x0 in -1.0..1.0f64, y0 in -1.0..1.0f64,
    ) {
        let dl0 = L0 / n as f64;
        let f = Frame::from_angle(theta);
        let step = f.to_lab([lambda * dl0, gamma * dl0]);
        let x: Vec<f64> = (0..=n).map(|i| x0 + step[0] * i as f64).collect();
        let y: Vec<f64> = (0..=n).map(|i| y0 + step[1] * i as f64).collect();
        let th = vec![theta; n];
        let (nu1, nu2, kappa) = strains_from_discrete(&x, &y, &th, dl0).unwrap();
        prop_assert_eq!((nu1.len(), nu2.len(), kappa.len()), (n, n, n - 1));
        for e in 0..n {
            prop_assert!((nu1[e] - lambda).abs() < 1e-12, "nu1 {}", nu1[e]);
            prop_assert!((nu2[e] - gamma).abs() < 1e-12, "nu2 {}", nu2[e]);
        }
        prop_assert!(kappa.iter().all(|k| k.abs() < 1e-12));
    }

    #[test]
    fn wrap_angle_is_the_shortest_rotation(d in -20.0..20.0f64) {
        let w = wrap_angle(d);
        prop_assert!(w.abs() <= PI + 1e-15);
        let k = (d - w) / (2.0 * PI);
        prop_assert!((k - k.round()).abs() < 1e-12);
    }
}

/// Unstretched straight rod (the reference state).
#[test]
fn strains_of_reference_state() {
    let n = 10;
    let dl0 = L0 / n as f64;
    let x: Vec<f64> = (0..=n).map(|i| i as f64 * dl0).collect();
    let y = vec![0.0; n + 1];
    let (nu1, nu2, kappa) = strains_from_discrete(&x, &y, &vec![0.0; n], dl0).unwrap();
    assert!(nu1.iter().all(|v| (v - 1.0).abs() < 1e-15));
    assert!(nu2.iter().all(|v| v.abs() < 1e-15));
    assert!(kappa.iter().all(|v| v.abs() < 1e-15));
}

/// A circle of radius R polygonised into N chords of length dl = 2 R sin(dphi/2), element
/// angles along the chords: nu = (1, 0) with dl0 = dl, and kappa = dphi / dl exactly, which
/// tends to 1/R as O(dl^2). Angles are given both continuous and wrapped by atan2.
#[test]
fn curvature_of_discretised_circle() {
    let r = 0.05;
    let mut prev_err = f64::INFINITY;
    for &n in &[16usize, 32, 64, 128] {
        let span = 1.5 * PI; // three quarters of the circle
        let dphi = span / n as f64;
        let dl = 2.0 * r * (0.5 * dphi).sin();
        let phi = |i: usize| -PI / 2.0 + dphi * i as f64;
        let x: Vec<f64> = (0..=n).map(|i| r * phi(i).cos()).collect();
        let y: Vec<f64> = (0..=n).map(|i| r + r * phi(i).sin()).collect();
        let th: Vec<f64> = (0..n)
            .map(|e| (y[e + 1] - y[e]).atan2(x[e + 1] - x[e]))
            .collect();
        let th_cont: Vec<f64> = (0..n).map(|e| dphi * (e as f64 + 0.5)).collect();
        for theta in [&th, &th_cont] {
            let (nu1, nu2, kappa) = strains_from_discrete(&x, &y, theta, dl).unwrap();
            for e in 0..n {
                assert!((nu1[e] - 1.0).abs() < 1e-12 && nu2[e].abs() < 1e-12);
            }
            for k in &kappa {
                assert!((k - dphi / dl).abs() < 1e-9, "kappa {k} vs {}", dphi / dl);
            }
        }
        let (_, _, kappa) = strains_from_discrete(&x, &y, &th, dl).unwrap();
        let err = (kappa[0] - 1.0 / r).abs();
        assert!(
            err < 0.25 * prev_err * 1.05 || prev_err.is_infinite(),
            "O(h^2): {err} after {prev_err}"
        );
        assert!(err < 1.0 / r * dphi * dphi);
        prev_err = err;
    }
}

#[test]
fn strains_refuse_bad_input() {
    let x = [0.0, 0.1, 0.2];
    let y = [0.0, 0.0, 0.0];
    assert!(strains_from_discrete(&x, &y, &[0.0, 0.0], 0.1).is_ok());
    assert!(strains_from_discrete(&x, &y, &[0.0], 0.1).is_err());
    assert!(strains_from_discrete(&x[..2], &y, &[0.0, 0.0], 0.1).is_err());
    let e = strains_from_discrete(&x, &y, &[0.0, 0.0], 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dl0"), "{e}");
    assert!(strains_from_discrete(&x, &y, &[0.0, 0.0], f64::NAN).is_err());
}

/// A curvature with a jump (an arc of curvature c up to s1, then straight): the adaptive rule
/// localises the kink of theta and still reaches the closed form; the call stays cheap (the
/// evaluation count is bounded and small).
#[test]
fn piecewise_constant_curvature() {
    let (c, s1, t0) = (40.0, 0.0731, 0.2);
    let count = std::cell::Cell::new(0usize);
    let kappa = |x: f64| {
        count.set(count.get() + 1);
        if x < s1 {
            c
        } else {
            0.0
        }
    };
    let s = grid(20);
    let cl = centreline_from_curvature(kappa, None, t0, &s).unwrap();
    for i in 0..s.len() {
        let sa = s[i].min(s1);
        let (mid, half) = (t0 + 0.5 * c * sa, 0.5 * c * sa);
        let chord = 2.0 * half.sin() / c;
        let (mut x, mut y) = (mid.cos() * chord, mid.sin() * chord);
        let th_end = t0 + c * sa;
        x += (s[i] - sa) * th_end.cos();
        y += (s[i] - sa) * th_end.sin();
        let err = (cl.x[i] - x).hypot(cl.y[i] - y);
        assert!(err < CENTRELINE_TOL * L0, "s {}: error {err:e}", s[i]);
        assert!((cl.theta[i] - th_end).abs() < 1e-11);
    }
    println!("step curvature: {} evaluations", count.get());
    assert!(
        count.get() < 200_000,
        "{} curvature evaluations",
        count.get()
    );
}
