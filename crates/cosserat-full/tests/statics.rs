//! Statics: a uniform cantilever under a small tip load settles to the Euler-Bernoulli
//! deflection F L^3 / (3 E I); a straight rod at rest stays at rest.

// Exact comparisons are intended here (clamped values, exact zeros).
#![allow(clippy::float_cmp)]

use cosserat_full::{simulate, FullModelConfig, InitialCurvature, StepperId};
use rod_core::params::{DampingParams, DragParams};
use rod_core::run::{CancelToken, Never};

/// Settled tip deflection of the uniform cantilever with N elements under the load that gives an
/// Euler-Bernoulli deflection `delta` = 0.5 % L; returns (deflection / delta, dl0 / L).
fn cantilever(n: usize) -> (f64, f64) {
    let mut cfg = FullModelConfig::unfolding().with_elements(n);
    cfg.rod.tip_radius = cfg.rod.base_radius;
    cfg.initial = InitialCurvature::Straight;
    cfg.theta0 = 0.0;
    cfg.drag = DragParams::none();
    let l = cfg.rod.length;
    let ei = cfg.rod.ei(0.0);
    // First bending mode omega_1 = 1.875^2 sqrt(EI / (rho A L^4)); translational damping
    // c_t = 2 omega_1 rho A (about critical for it) settles it in a few periods. (No rotational
    // damping: a couple coefficient nu rho A would slow the bending relaxation to
    // EI k^2 / c_r ~ 1e-2 1/s.)
    let omega1 = 1.875f64.powi(2) * (ei / (cfg.rod.rho_a(0.0) * l.powi(4))).sqrt();
    cfg.damping = DampingParams::new(2.0 * omega1 * cfg.rod.rho_a(0.0), 0.0, 0.0, 0.0)
        .unwrap()
        .into();
    // A load giving a tip deflection of 0.5 % of L (linear regime).
    let delta = 0.005 * l;
    let f = 3.0 * ei * delta / l.powi(3);
    cfg.tip_force = [0.0, -f];
    cfg = cfg
        .with_stepper(StepperId::PositionVerlet, 1e-4)
        .with_t_end(12.0);
    cfg.output_interval = 0.1;
    let r = simulate(&cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed");
    let last = r.samples.last().unwrap();
    let got = -last.tip[1];
    println!(
        "N = {n}: tip deflection {got:.6e} m, Euler-Bernoulli {delta:.6e} m, ratio {:.5}",
        got / delta
    );
    // At rest: the kinetic energy is negligible against the work of the load.
    assert!(last.kinetic < 1e-6 * last.external_work);
    // And the balance holds with the tip load's work booked.
    let res = last.balance_residual(&r.samples[0]);
    assert!(res.abs() < 1e-3 * last.external_work, "residual {res}");
    (got / delta, 1.0 / n as f64)
}

#[test]
fn uniform_cantilever_settles_to_the_euler_bernoulli_tip_deflection() {
    // The clamp fixes element 0, whose angle lives at s = dl0/2: the bending length is
    // L' = L - dl0/2, and shear adds F L' / (GA). Expected ratio to F L^3 / (3 EI):
    // (L'/L)^3 + 3 EI L' / (GA L^3) = 1 - 1.5 dl0/L + 27/16 (r/L)^2 + O(dl0^2).
    let rod = FullModelConfig::unfolding().rod;
    let shear = 3.0 * rod.ei(0.0) / (rod.ga(0.0) * rod.length.powi(2));
    for n in [50, 200] {
        let (ratio, h) = cantilever(n);
        let lp = 1.0 - 0.5 * h;
        let expected = lp.powi(3) + shear * lp;
        println!("N = {n}: expected ratio {expected:.5}");
        assert!(
            (ratio - expected).abs() < 5e-4,
            "N = {n}: {ratio} vs {expected}"
        );
        if n == 200 {
            assert!((ratio - 1.0).abs() < 0.01, "N = {n}: ratio {ratio}");
        }
    }
}

#[test]
fn straight_rod_at_rest_stays_at_rest() {
    let mut cfg = FullModelConfig::bend_propagation().with_t_end(0.05);
    cfg.initial = InitialCurvature::Straight;
    let r = simulate(&cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed");
    let first = &r.samples[0];
    // The straight state is an equilibrium up to the round-off of r_i = i dl0 (cos, sin)(pi/6):
    // strains of 1e-16 give energies of 1e-30 J and motions far below 1e-12 m.
    for s in &r.samples {
        assert!(s.kinetic < 1e-25, "t = {}: T = {}", s.t, s.kinetic);
        assert!(s.elastic < 1e-25 && s.muscle < 1e-25);
        for (a, b) in s.x.iter().zip(&first.x).chain(s.y.iter().zip(&first.y)) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(s.kappa.iter().all(|k| *k == 0.0));
    }
}
