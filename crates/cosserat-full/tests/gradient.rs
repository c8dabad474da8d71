//! The internal forces and couples are the exact gradient of the discrete potential:
//! -dV/dq against central finite differences on random bent, stretched and sheared
//! configurations with a non-uniform activation (so V^r is tested too), and the muscle power
//! dV^r/dt at fixed q against a finite difference in time.

// Exact comparisons are intended here (clamped values, exact zeros).
#![allow(clippy::float_cmp)]

use cosserat_full::{FullModelConfig, FullRod, InitialCurvature};
use drag_muscle::Activation;
use proptest::prelude::*;
use rod_core::params::DragParams;

/// u(s, t) = 0.3 + 0.2 sin(40 s + 3 t), smooth and non-uniform.
struct Smooth;
impl Activation for Smooth {
    fn u(&self, s: f64, t: f64) -> f64 {
        0.3 + 0.2 * (40.0 * s + 3.0 * t).sin()
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        0.6 * (40.0 * s + 3.0 * t).cos()
    }
}

fn rod(n: usize) -> FullRod {
    let mut cfg = FullModelConfig::unfolding().with_elements(n);
    cfg.initial = InitialCurvature::Straight;
    cfg.drag = DragParams::none();
    let mut rod = FullRod::new(&cfg).unwrap();
    rod.set_activation(drag_muscle::ActivationLaw::custom(Smooth));
    rod
}

/// Places the rod: element angles theta0 + cumulative bends, nodes from per-element
/// (1 + stretch, shear) in the element frame.
fn place(rod: &mut FullRod, bends: &[f64], stretch: &[f64], shear: &[f64]) {
    let dl0 = rod.dl0();
    let n = rod.n_elements();
    let st = rod.state_mut();
    for e in 1..n {
        st.theta[e] = st.theta[e - 1] + bends[e];
    }
    st.sync_frames();
    for e in 0..n {
        let (c, s) = (st.c[e], st.s[e]);
        let (a, b) = (dl0 * (1.0 + stretch[e]), dl0 * shear[e]);
        st.x[e + 1] = st.x[e] + c * a - s * b;
        st.y[e + 1] = st.y[e] + s * a + c * b;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn forces_are_minus_the_gradient_of_v(
        bends in prop::collection::vec(-0.3f64..0.3, 8),
        stretch in prop::collection::vec(-0.2f64..0.2, 8),
        shear in prop::collection::vec(-0.2f64..0.2, 8),
        t in 0.0f64..1.0,
    ) {
        let n = 8;
        let mut r = rod(n);
        place(&mut r, &bends, &stretch, &shear);
        let (fx, fy, tau, power) = {
            let (fx, fy, tau, p) = r.generalized_forces(t);
            (fx.to_vec(), fy.to_vec(), tau.to_vec(), p)
        };
        let scale = fx.iter().chain(&fy).map(|v| v.abs()).fold(0.0, f64::max);
        let tscale = tau.iter().map(|v| v.abs()).fold(0.0, f64::max);
        prop_assert!(scale > 0.0 && tscale > 0.0);
        let h = 1e-7 * r.dl0();
        // Nodes 1..=N, both components.
        for i in 1..=n {
            for comp in 0..2 {
                let mut v = [0.0; 2];
                for (k, sign) in [1.0, -1.0].iter().enumerate() {
                    let st = r.state_mut();
                    let q = if comp == 0 { &mut st.x[i] } else { &mut st.y[i] };
                    let q0 = *q;
                    *q = q0 + sign * h;
                    v[k] = r.potential(t);
                    let st = r.state_mut();
                    let q = if comp == 0 { &mut st.x[i] } else { &mut st.y[i] };
                    *q = q0;
                }
                let fd = -(v[0] - v[1]) / (2.0 * h);
                let f = if comp == 0 { fx[i] } else { fy[i] };
                prop_assert!((f - fd).abs() <= 1e-6 * scale, "node {i} comp {comp}: {f} vs {fd}");
            }
        }
        // Elements 1..N-1 (angle perturbation moves the frame and the curvatures).
        let ht = 1e-7;
        for e in 1..n {
            let mut v = [0.0; 2];
            for (k, sign) in [1.0, -1.0].iter().enumerate() {
                let th0 = r.state().theta[e];
                r.state_mut().theta[e] = th0 + sign * ht;
                r.state_mut().sync_frames();
                v[k] = r.potential(t);
                r.state_mut().theta[e] = th0;
                r.state_mut().sync_frames();
            }
            let fd = -(v[0] - v[1]) / (2.0 * ht);
            prop_assert!((tau[e] - fd).abs() <= 1e-6 * tscale, "element {e}: {} vs {fd}", tau[e]);
        }
        // dV^r/dt at fixed q. The central difference of V carries V's own round-off, a few
        // eps |V| per evaluation, i.e. up to ~eps |V| / dt ~ 1.5e-13 W here (measured: 0.8-3.4
        // eps |V| / dt): that is the floor, for states whose power nearly cancels (a proptest
        // case with power -1.0e-9 W differed from its difference by 6.4e-14 W).
        let dt = 1e-5;
        let vp = r.potential(t + dt);
        let vm = r.potential(t - dt);
        let fd = (vp - vm) / (2.0 * dt);
        let floor = 16.0 * f64::EPSILON * r.potential(t).abs() / dt;
        prop_assert!((power - fd).abs() <= 1e-6 * (power.abs() + fd.abs()) + floor,
            "muscle power {power} vs {fd} (round-off floor {floor:e})");
    }
}

#[test]
fn pure_bending_initial_state_has_unit_stretch_zero_shear_and_the_curvature_asked_for() {
    let cfg = FullModelConfig::bend_propagation();
    let mut r = FullRod::new(&cfg).unwrap();
    let dl0 = r.dl0();
    let s_internal = r.internal_arc_lengths();
    let st = r.state().clone();
    for e in 0..r.n_elements() {
        let [nu1, nu2] = st.element_strain(e, dl0);
        assert!(
            (nu1 - 1.0).abs() < 1e-12 && nu2.abs() < 1e-12,
            "element {e}"
        );
    }
    for (j, s) in s_internal.iter().enumerate() {
        let want = cfg.initial.eval(*s);
        let got = st.curvature(j + 1, dl0);
        assert!(
            (got - want).abs() < 1e-9 * want.abs().max(1.0),
            "s = {s}: {got} vs {want}"
        );
    }
    assert_eq!((st.x[0], st.y[0]), (0.0, 0.0));
    assert_eq!(st.theta[0], cfg.theta0);
}

#[test]
fn an_undamped_kick_from_rest_applies_exactly_the_generalized_forces() {
    // Ties the kick's own force assembly to the one tested against -dV/dq above: from rest,
    // without damping, v = h F / m and omega = h tau / J for every free degree of freedom.
    use rod_core::integrate::SplitSystem;
    let n = 8;
    let mut cfg = FullModelConfig::bend_propagation().with_elements(n);
    cfg.damping = rod_core::params::DampingParams::none().into();
    cfg.tip_force = [1e-3, -2e-3];
    let mut r = FullRod::new(&cfg).unwrap();
    let stretch = [0.01, -0.02, 0.03, 0.0, 0.01, -0.01, 0.02, 0.01];
    let shear = [0.0, 0.01, -0.01, 0.02, 0.0, 0.01, 0.0, -0.02];
    let bends: Vec<f64> = (0..n).map(|e| 0.1 * (e as f64).sin()).collect();
    place(&mut r, &bends, &stretch, &shear);
    let t = 0.3;
    let (fx, fy, tau, _) = {
        let (a, b, c, p) = r.generalized_forces(t);
        (a.to_vec(), b.to_vec(), c.to_vec(), p)
    };
    let m = r.node_masses().to_vec();
    let j = r.element_inertias().to_vec();
    let h = 1e-6;
    r.kick(t, h);
    let st = r.state();
    for i in 1..=n {
        assert!((st.vx[i] * m[i] / h - fx[i]).abs() <= 1e-12 * fx[i].abs().max(1e-9));
        assert!((st.vy[i] * m[i] / h - fy[i]).abs() <= 1e-12 * fy[i].abs().max(1e-9));
    }
    for e in 1..n {
        assert!((st.omega[e] * j[e] / h - tau[e]).abs() <= 1e-12 * tau[e].abs().max(1e-12));
    }
}

#[test]
fn an_ansatz_initial_state_equals_the_built_in_lorentzian() {
    use rod_core::ansatz::Lorentzian;
    let cfg = FullModelConfig::bend_propagation();
    let l0 = cfg.rod.length;
    let mut a = FullRod::new(&cfg).unwrap();
    let lz = Lorentzian::new(1.2).unwrap();
    let mut b = FullRod::with_ansatz(&cfg, &lz, &[0.2 * l0, 20.0 / l0]).unwrap();
    let (sa, sb) = (a.state().clone(), b.state().clone());
    for (p, q) in sa.theta.iter().zip(&sb.theta).chain(sa.x.iter().zip(&sb.x)) {
        assert!((p - q).abs() < 1e-14, "{p} vs {q}");
    }
    assert!(FullRod::with_ansatz(&cfg, &lz, &[f64::NAN, 1.0]).is_err());
}
