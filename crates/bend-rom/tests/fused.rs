//! The fused, vectorised Euler-Lagrange kernel (`RomModel::lagrange_rhs`) against the readable
//! two-pass reference (`configuration_pass` + `velocity_pass`): the same discrete integrals, so
//! they must agree to round-off, for every ansatz family, on rules whose panel count is and is
//! not a multiple of the kernel's block width, for odd and even orders; and the vector and the
//! portable instruction-set variants must give the same bits.

mod common;

use bend_rom::{QuadratureConfig, RomConfig, RomModel};
use common::{affine_state, gain_state, lorentz_state, TwoFronts, UserLorentzian};
use drag_muscle::{ActivationLaw, Schedule, StiffeningWave};
use proptest::prelude::*;
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};

fn config(panels: usize, order: usize) -> RomConfig {
    let mut c = RomConfig::paper_bend_propagation();
    c.quadrature = QuadratureConfig { panels, order };
    c
}

/// The activations of the slow and fast paths: the paper's wave (one cache reference point),
/// a wave of steepness 1e5 1/m (several reference points, gathered per node), a user law.
fn activations(l0: f64) -> [ActivationLaw; 3] {
    [
        StiffeningWave::paper_bend_propagation(l0).into(),
        StiffeningWave::new(
            Schedule::Affine {
                intercept: 0.2 * l0,
                slope: 0.8 * l0,
            },
            Schedule::Constant { value: 0.7 },
            1e5,
        )
        .unwrap()
        .into(),
        ActivationLaw::custom(TwoFronts { l0 }),
    ]
}

/// Largest relative deviation of the fused kernel from the two-pass path at (t, q, qd), with
/// each quantity measured against the size of the terms it is made of (so a force that is a
/// small difference of large terms is judged at the terms' scale).
fn deviation<A: CurvatureAnsatz<N> + Clone, const N: usize>(
    a: A,
    c: &RomConfig,
    t: f64,
    q: [f64; N],
    qd: [f64; N],
) -> f64 {
    // The model checks q0 against the ansatz: start it at the state itself.
    let mut c = c.clone();
    c.q0 = q.to_vec();
    c.qdot0 = vec![];
    let c = &c;
    let mut m = RomModel::new(a.clone(), c).unwrap();
    let cfg = m.configuration_pass(t, &q);
    let vel = m.velocity_pass(&qd);
    let f = m.lagrange_rhs(t, &q, &qd);
    let mut worst: f64 = 0.0;
    let mscale = cfg.mass.iter().fold(0.0f64, |x, v| x.max(v.abs()));
    for (x, y) in f.mass.iter().zip(cfg.mass.iter()) {
        worst = worst.max((x - y).abs() / mscale);
    }
    let parts = [
        vel.coriolis,
        cfg.grad_elastic,
        cfg.grad_muscle,
        vel.drag_force,
        vel.damping_force,
    ];
    let fscale = parts
        .iter()
        .flatten()
        .fold(f64::MIN_POSITIVE, |x, v| x.max(v.abs()));
    for i in 0..N {
        let reference: f64 = -parts.iter().map(|p| p[i]).sum::<f64>();
        worst = worst.max((f.force[i] - reference).abs() / fscale);
    }
    let pscale = (vel.dissipated_power.abs()
        + 3.0 * vel.drag_rayleigh.abs()
        + 2.0 * vel.damping_rayleigh.abs())
    .max(f64::MIN_POSITIVE);
    worst = worst.max((f.dissipated_power - vel.dissipated_power).abs() / pscale);
    // Muscle power: relative, with an absolute floor of 1e-14 V^e per second. With a front
    // steeper than the node spacing (1e5 1/m), nodes at |a (s - alpha)| of a few hundred have
    // f(1 - f) ~ 1e-165, which drag-muscle's cache gives as 0 or as its value depending on the
    // node layout's reference points: both paths are right to far below any physical power.
    let mp = cfg.muscle_power.abs().max(1e-14 * cfg.elastic.abs());
    worst = worst.max((f.muscle_power - cfg.muscle_power).abs() / mp.max(1e-300));
    // The output-sample integrals of the same sweep.
    let (fs, e) = m.lagrange_sample(t, &q, &qd);
    assert_eq!(
        format!("{:?}", fs),
        format!("{:?}", f),
        "sample sweep differs"
    );
    // The configuration-only sweep of the output samples: the same bits, on this model, on a
    // fresh one, and on one whose last sweep was at another state (so that no buffer left by
    // an earlier sweep at this state can stand in for one the sample sweep must fill).
    let want = format!("{:?} {:?}", fs.mass, e);
    let (mass, e2) = m.sample_configuration(t, &q);
    assert_eq!(format!("{:?} {:?}", mass, e2), want, "sample sweep differs");
    let mut fresh = RomModel::new(a.clone(), c).unwrap();
    let (mass, e2) = fresh.sample_configuration(t, &q);
    assert_eq!(
        format!("{:?} {:?}", mass, e2),
        want,
        "fresh sample sweep differs"
    );
    let elsewhere = q.map(|v| 1.001 * v);
    let _ = fresh.lagrange_sample(t, &elsewhere, &qd);
    let (mass, e2) = fresh.sample_configuration(t, &q);
    assert_eq!(
        format!("{:?} {:?}", mass, e2),
        want,
        "sample sweep after another state differs"
    );
    let escale = cfg.elastic.abs().max(f64::MIN_POSITIVE);
    worst = worst.max((e.elastic - cfg.elastic).abs() / escale);
    worst = worst.max((e.muscle - cfg.muscle).abs() / escale);
    let l0 = c.rod.length;
    worst = worst.max((e.tip[0] - cfg.tip[0]).abs() / l0);
    worst = worst.max((e.tip[1] - cfg.tip[1]).abs() / l0);
    // The vector and portable variants give the same bits.
    m.set_simd(false);
    let g = m.lagrange_rhs(t, &q, &qd);
    assert_eq!(
        format!("{:?}", f),
        format!("{:?}", g),
        "instruction sets differ"
    );
    worst
}

/// Rules: the default, a panel count that is not a multiple of 8 (padded panels), an odd
/// order (the generic in-panel loop), a coarse even order.
const RULES: [(usize, usize); 5] = [(16, 10), (12, 10), (5, 7), (3, 6), (9, 8)];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn lorentzian_fused_equals_two_pass((q, qd, t) in lorentz_state(), r in 0usize..5) {
        let (p, o) = RULES[r];
        let d = deviation(Lorentzian::new(1.2).unwrap(), &config(p, o), t, q, qd);
        prop_assert!(d < 1e-12, "rule {p} x {o}: deviation {d:e}");
    }

    #[test]
    fn affine_fused_equals_two_pass((q, qd, t) in affine_state(), r in 0usize..5) {
        let (p, o) = RULES[r];
        let d = deviation(AffineCurvature, &config(p, o), t, q, qd);
        prop_assert!(d < 1e-12, "rule {p} x {o}: deviation {d:e}");
    }

    #[test]
    fn constant_fused_equals_two_pass(k in -40.0f64..40.0, kd in -200.0f64..200.0, t in 0.0f64..1.25) {
        let d = deviation(ConstantCurvature, &config(16, 10), t, [k], [kd]);
        prop_assert!(d < 1e-12, "deviation {d:e}");
    }

    /// The 3-coordinate Lorentzian (gain as a coordinate), its closed-form batched path.
    #[test]
    fn lorentzian_gain_fused_equals_two_pass((q, qd, t) in gain_state(), r in 0usize..5) {
        let (p, o) = RULES[r];
        let d = deviation(LorentzianGain, &config(p, o), t, q, qd);
        prop_assert!(d < 1e-12, "rule {p} x {o}: deviation {d:e}");
    }

    /// A user ansatz without a closed-form angle: both paths integrate its curvature jets
    /// with the same cumulative kernel (the quadrature-Theta path).
    #[test]
    fn quadrature_theta_fused_equals_two_pass((q, qd, t) in lorentz_state(), r in 0usize..5) {
        let (p, o) = RULES[r];
        let d = deviation(UserLorentzian, &config(p, o), t, q, qd);
        prop_assert!(d < 1e-12, "rule {p} x {o}: deviation {d:e}");
    }

    /// Every activation path (the wave with one cache point, a steep wave with several, a user
    /// law sampled per node) gives the same terms on both paths.
    #[test]
    fn every_activation_fused_equals_two_pass((q, qd, t) in lorentz_state(), a in 0usize..3, r in 0usize..5) {
        let (p, o) = RULES[r];
        let mut c = config(p, o);
        c.activation = activations(c.rod.length)[a].clone();
        let d = deviation(Lorentzian::new(1.2).unwrap(), &c, t, q, qd);
        prop_assert!(d < 1e-12, "activation {a}, rule {p} x {o}: deviation {d:e}");
    }
}

/// Without a wave (u = 0): the muscle power is exactly zero on both paths.
#[test]
fn no_activation_gives_zero_muscle_power() {
    let mut c = config(16, 10);
    c.activation = ActivationLaw::None;
    let mut m = RomModel::new(Lorentzian::new(1.2).unwrap(), &c).unwrap();
    let f = m.lagrange_rhs(0.3, &[0.05, 60.0], &[0.1, -10.0]);
    assert!(f.muscle_power.abs() <= 0.0, "{}", f.muscle_power);
    let d = deviation(
        Lorentzian::new(1.2).unwrap(),
        &c,
        0.3,
        [0.05, 60.0],
        [0.1, -10.0],
    );
    assert!(d < 1e-12, "deviation {d:e}");
}

/// Angles beyond the fast sin/cos range (|theta| > 1e5 rad, an affine curvature of ~1e7 1/m)
/// take libm's sin/cos on the fused path too.
#[test]
fn huge_angles_fall_back_to_libm() {
    let q = [3.0e7, -1.0e6];
    let qd = [10.0, 5.0];
    // The fallback is really taken: the angle at the tip is far beyond the fast range.
    let tip = AffineCurvature.angle(0.2, &q).abs();
    assert!(
        tip > 10.0 * bend_rom::fastmath::FAST_LIMIT,
        "tip angle {tip}"
    );
    let d = deviation(AffineCurvature, &config(16, 10), 0.4, q, qd);
    assert!(d < 1e-12, "deviation {d:e}");
}

/// A base angle beyond the fast range puts every node there (no node in the fast range at
/// all): both the full sweep and the sample sweep must still take libm's sin/cos. The fast
/// reduction is inexact this far out (n pi/2 is exact only for |n| < 2^20), so a sweep that
/// kept it would be off by far more than round-off.
#[test]
fn a_huge_base_angle_at_every_node_falls_back_to_libm() {
    let mut c = config(16, 8);
    c.theta0 = 1.0e12;
    // Every node is beyond the range: |Theta| <= k pi (< 4) is nothing against theta0.
    assert!(c.theta0 - 4.0 > 10.0 * bend_rom::fastmath::FAST_LIMIT);
    let d = deviation(
        Lorentzian::new(1.2).unwrap(),
        &c,
        0.4,
        [0.1, 30.0],
        [0.1, -2.0],
    );
    assert!(d < 1e-12, "deviation {d:e}");
}

/// The model takes Theta from the ansatz exactly when the ansatz says it has a closed form.
#[test]
fn angle_source_follows_the_ansatz() {
    let c = config(16, 8);
    assert!(RomModel::new(Lorentzian::new(1.2).unwrap(), &c)
        .unwrap()
        .closed_form_angle());
    assert!(!RomModel::new(UserLorentzian, &c)
        .unwrap()
        .closed_form_angle());
}
