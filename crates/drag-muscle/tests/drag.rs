//! Quadratic drag (paper Section II-D) and linear damping (Sections II-A, III-E): power
//! identities of their Rayleigh functions, force directions, the forces as velocity gradients of
//! the Rayleigh densities, and the coefficient profiles.

// Exact comparisons are intended where a value is an input or exactly representable.
#![allow(clippy::float_cmp)]

use drag_muscle::{LinearDamping, QuadraticDrag};
use proptest::prelude::*;
use rod_core::frame::Frame;
use rod_core::params::{DampingParams, DragParams, RodParams};
use std::f64::consts::PI;

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn drag_params() -> impl Strategy<Value = QuadraticDrag> {
    (500.0..1500.0f64, 0.0..1.0f64, 0.0..30.0f64)
        .prop_map(|(rw, ct, cp)| QuadraticDrag::new(&DragParams::new(rw, ct, cp).unwrap()).unwrap())
}

proptest! {
    /// f . v = -3 D (Rayleigh function homogeneous of degree 3) for any velocity and angle.
    #[test]
    fn drag_power_is_minus_three_rayleigh(
        d in drag_params(), theta in -10.0..10.0f64, vx in -5.0..5.0f64, vy in -5.0..5.0f64,
        r in 1e-4..0.02f64,
    ) {
        let q = Frame::from_angle(theta);
        let v = [vx, vy];
        let f = d.force_density(&q, v, r);
        let c = d.coefficients(r);
        let m = q.to_material(v);
        let ray = QuadraticDrag::rayleigh(c, m);
        prop_assert!(ray >= 0.0);
        let scale = (c[0] + c[1]) * (vx.abs() + vy.abs()).powi(3) + 1e-300;
        prop_assert!((dot(f, v) + 3.0 * ray).abs() <= 1e-13 * scale, "f.v {} vs -3D {}", dot(f, v), -3.0 * ray);
        // Drag never pushes: it opposes the velocity.
        prop_assert!(dot(f, v) <= 0.0);
    }

    /// The material force is minus the velocity gradient of D: f_i = -dD/dv_i (FD, step 1e-6
    /// |v|; D is C^2, so the central difference is accurate to ~1e-12 relative).
    #[test]
    fn drag_force_is_minus_rayleigh_gradient(
        d in drag_params(), v1 in -5.0..5.0f64, v2 in -5.0..5.0f64, r in 1e-4..0.02f64,
    ) {
        let c = d.coefficients(r);
        let fm = QuadraticDrag::material_force(c, [v1, v2]);
        let h = 1e-6 * (v1.abs() + v2.abs() + 1e-3);
        let g1 = (QuadraticDrag::rayleigh(c, [v1 + h, v2]) - QuadraticDrag::rayleigh(c, [v1 - h, v2])) / (2.0 * h);
        let g2 = (QuadraticDrag::rayleigh(c, [v1, v2 + h]) - QuadraticDrag::rayleigh(c, [v1, v2 - h])) / (2.0 * h);
        let tol = 1e-7 * (c[0] + c[1]) * (v1 * v1 + v2 * v2 + 1e-6);
        prop_assert!((fm[0] + g1).abs() <= tol, "{} vs {}", fm[0], -g1);
        prop_assert!((fm[1] + g2).abs() <= tol, "{} vs {}", fm[1], -g2);
    }

    /// A velocity along a director gives a force exactly opposite to it, of size c |v|^2.
    #[test]
    fn drag_opposes_director_velocities(
        d in drag_params(), theta in -PI..PI, speed in -3.0..3.0f64, r in 1e-4..0.02f64,
    ) {
        let q = Frame::from_angle(theta);
        let c = d.coefficients(r);
        for (i, dir) in [q.a(), q.b()].into_iter().enumerate() {
            let v = [speed * dir[0], speed * dir[1]];
            let f = d.force_density(&q, v, r);
            let expect = [-c[i] * speed.abs() * v[0], -c[i] * speed.abs() * v[1]];
            let tol = 1e-13 * (c[0] + c[1]) * (speed * speed + 1e-300);
            prop_assert!((f[0] - expect[0]).abs() <= tol && (f[1] - expect[1]).abs() <= tol);
        }
    }

    /// f . v + couple . omega = -2 D (degree-2 Rayleigh function), and the force and couple are
    /// minus the gradients of D.
    #[test]
    fn damping_power_is_minus_two_rayleigh(
        ct in 0.0..1.0f64, cr in 0.0..1.0f64, vx in -5.0..5.0f64, vy in -5.0..5.0f64,
        w in -50.0..50.0f64,
    ) {
        let f = LinearDamping::force(ct, [vx, vy]);
        let m = LinearDamping::couple(cr, w);
        let ray = LinearDamping::rayleigh(ct, cr, [vx, vy], w);
        prop_assert!(ray >= 0.0);
        let p = dot(f, [vx, vy]) + m * w;
        prop_assert!((p + 2.0 * ray).abs() <= 1e-13 * (ray + 1e-300));
        // Gradients (D quadratic: central differences exact up to round-off).
        let h = 1e-3;
        let gx = (LinearDamping::rayleigh(ct, cr, [vx + h, vy], w) - LinearDamping::rayleigh(ct, cr, [vx - h, vy], w)) / (2.0 * h);
        let gw = (LinearDamping::rayleigh(ct, cr, [vx, vy], w + h) - LinearDamping::rayleigh(ct, cr, [vx, vy], w - h)) / (2.0 * h);
        prop_assert!((f[0] + gx).abs() <= 1e-9 * (1.0 + ray));
        prop_assert!((m + gw).abs() <= 1e-9 * (1.0 + ray));
    }

    /// Profiles c(s) = c0 (r(s)/r_base)^p for p = 0, 2, 4 and any c0 >= 0 (c0 = 0 is valid).
    #[test]
    fn damping_profiles(c0 in 0.0..1.0f64, x in 0.0..=1.0f64) {
        let rod = RodParams::paper();
        let s = x * rod.length;
        let ratio = rod.radius(s) / rod.base_radius;
        for (pt, pr) in [(0.0, 0.0), (2.0, 4.0), (4.0, 2.0), (2.0, 2.0)] {
            let law = LinearDamping::new(&DampingParams::new(c0, pt, 0.5 * c0, pr).unwrap()).unwrap();
            let [ct, cr] = law.coefficients(&rod, s);
            prop_assert!((ct - c0 * ratio.powf(pt)).abs() <= 1e-15 * (1.0 + c0));
            prop_assert!((cr - 0.5 * c0 * ratio.powf(pr)).abs() <= 1e-15 * (1.0 + c0));
        }
    }
}

#[test]
fn drag_coefficients_are_the_papers() {
    let d = QuadraticDrag::new(&DragParams::paper()).unwrap();
    let r = 0.004;
    let c = d.coefficients(r);
    // c1 = 1/2 rho_w A_tan c_tan with A_tan = 2 pi r; c2 = 1/2 rho_w A_per c_per with A_per = 2 r.
    assert!((c[0] - 0.5 * 1022.0 * 2.0 * PI * r * 0.155).abs() < 1e-14);
    assert!((c[1] - 0.5 * 1022.0 * 2.0 * r * 5.065).abs() < 1e-14);
    assert_eq!(
        d.force_density(&Frame::from_angle(0.3), [0.0, 0.0], r),
        [0.0, 0.0]
    );
    let none = QuadraticDrag::new(&DragParams::none()).unwrap();
    assert_eq!(
        none.force_density(&Frame::from_angle(0.3), [1.0, 2.0], r),
        [0.0, 0.0]
    );
    assert!(QuadraticDrag::new(&DragParams {
        c_per: -1.0,
        ..DragParams::paper()
    })
    .is_err());
}

#[test]
fn damping_presets_and_zero() {
    let rod = RodParams::paper();
    let table = LinearDamping::new(&DampingParams::table_i_literal()).unwrap();
    let oct = LinearDamping::new(&DampingParams::elastica_octopus()).unwrap();
    let none = LinearDamping::new(&DampingParams::none()).unwrap();
    for i in 0..=10 {
        let s = rod.length * i as f64 / 10.0;
        let ratio = rod.radius_ratio(s);
        assert_eq!(table.coefficients(&rod, s), [0.01, 0.01]);
        let [ct, cr] = oct.coefficients(&rod, s);
        assert!((ct - 0.01 * ratio * ratio).abs() < 1e-17);
        assert!((cr - 0.01 * ratio.powi(4)).abs() < 1e-17);
        assert_eq!(none.coefficients(&rod, s), [0.0, 0.0]);
    }
    // At the tip r/r_base = 0.1: the octopus preset is 100 (forces) and 1e4 (couples) times weaker.
    let [ct, cr] = oct.coefficients(&rod, rod.length);
    assert!((ct - 1e-4).abs() < 1e-17 && (cr - 1e-6).abs() < 1e-18);
    assert_eq!(LinearDamping::force(0.0, [1.0, -2.0]), [0.0, 0.0]);
    assert!(LinearDamping::new(&DampingParams {
        translational: -0.1,
        ..DampingParams::none()
    })
    .is_err());
}
