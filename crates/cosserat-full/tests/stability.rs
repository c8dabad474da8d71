//! The stable-step estimate `FullRod::stable_dt`: a true bound on the linearised frequencies
//! (against the largest eigenvalue of the finite-difference Hessian), below the measured limit
//! of the paper's runs but not far below it, and the `auto` grid rule.

// Exact comparisons are intended here (the estimate's own formula, steps that divide 1 ms).
#![allow(clippy::float_cmp)]

use cosserat_full::stability::{
    grid_dt, AUTO_SAFETY, AUTO_SAFETY_UNDAMPED_ROTATION, DAMPED_ROTATION_RATE,
};
use cosserat_full::{simulate, FullModelConfig, FullRod, InitialCurvature, StepperId};
use drag_muscle::{Schedule, StiffeningWave};
use rod_core::params::{DampingParams, DragParams};
use rod_core::run::{CancelToken, Never};

/// Largest eigenvalue [1/s^2] of M^-1/2 K M^-1/2, K = -dF/dq by central differences about the
/// rod's current state (forces at zero velocity, no drag, no damping: -dV/dq), by the power
/// iteration's Rayleigh quotient (a lower bound of the largest eigenvalue for any iterate).
fn largest_eigenvalue(rod: &mut FullRod) -> f64 {
    let n = rod.n_elements();
    let m: Vec<f64> = rod.node_masses().to_vec();
    let j: Vec<f64> = rod.element_inertias().to_vec();
    // Free degrees of freedom: (x_i, y_i) of nodes 1..=N, theta_e of elements 1..N-1.
    let dofs: Vec<(u8, usize)> = (1..=n)
        .flat_map(|i| [(0u8, i), (1u8, i)])
        .chain((1..n).map(|e| (2u8, e)))
        .collect();
    let mass = |d: &(u8, usize)| if d.0 == 2 { j[d.1] } else { m[d.1] };
    let forces = |rod: &mut FullRod| -> Vec<f64> {
        let (fx, fy, tau, _) = rod.generalized_forces(0.0);
        dofs.iter()
            .map(|&(kind, i)| match kind {
                0 => fx[i],
                1 => fy[i],
                _ => tau[i],
            })
            .collect()
    };
    let nd = dofs.len();
    let mut s = vec![vec![0.0; nd]; nd];
    for (c, d) in dofs.iter().enumerate() {
        let h = if d.0 == 2 { 1e-6 } else { 1e-6 * rod.dl0() };
        let shift = |rod: &mut FullRod, by: f64| {
            let st = rod.state_mut();
            match d.0 {
                0 => st.x[d.1] += by,
                1 => st.y[d.1] += by,
                _ => {
                    st.theta[d.1] += by;
                    st.sync_frames();
                }
            }
        };
        shift(rod, h);
        let fp = forces(rod);
        shift(rod, -2.0 * h);
        let fm = forces(rod);
        shift(rod, h);
        for r in 0..nd {
            s[r][c] = -(fp[r] - fm[r]) / (2.0 * h) / (mass(&dofs[r]) * mass(d)).sqrt();
        }
    }
    let mut v: Vec<f64> = (0..nd).map(|i| 1.0 + (i as f64 * 0.37).sin()).collect();
    let mut rq = 0.0;
    for _ in 0..3000 {
        let w: Vec<f64> = (0..nd)
            .map(|r| (0..nd).map(|c| 0.5 * (s[r][c] + s[c][r]) * v[c]).sum())
            .collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        rq = v.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() / vv;
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.iter().map(|x| x / norm).collect();
    }
    rq
}

fn passive_straight(n: usize) -> FullModelConfig {
    let mut c = FullModelConfig::unfolding().with_elements(n);
    c.initial = InitialCurvature::Straight;
    c.drag = DragParams::none();
    c.damping = DampingParams::none().into();
    c
}

#[test]
fn the_frequency_bound_bounds_the_linearised_rod_and_is_nearly_tight() {
    for (u, cfg) in [
        (0.0, passive_straight(24)),
        (
            1.0,
            // u = 1 everywhere: a wave whose front stands far beyond the tip.
            passive_straight(24).with_activation(StiffeningWave {
                alpha: Schedule::Constant { value: 10.0 },
                beta: Schedule::Constant { value: 1.0 },
                steepness: 200.0,
            }),
        ),
    ] {
        let mut rod = FullRod::new(&cfg).unwrap();
        let lam = largest_eigenvalue(&mut rod);
        let bound = rod.coefficients().frequency_bound(u);
        let omega = lam.sqrt();
        println!("u = {u}: omega_max = {omega:.1} rad/s, bound {bound:.1} rad/s");
        assert!(bound >= omega, "bound {bound} < {omega}");
        assert!(bound < 1.5 * omega, "bound {bound} far above {omega}");
        assert_eq!(rod.stable_dt(), 2.0 / bound);
    }
}

#[test]
fn the_estimate_is_stable_and_within_a_factor_two_of_the_measured_limit() {
    // Measured limits over the whole horizons (`--example stable_dt whole`): unfolding 6.45e-4,
    // bend propagation 2.21e-4 s. Here 0.2 s runs: stable at the estimate, diverged at twice it.
    for cfg in [
        FullModelConfig::unfolding(),
        FullModelConfig::bend_propagation(),
    ] {
        let est = FullRod::new(&cfg).unwrap().stable_dt();
        let go = |dt: f64| {
            let mut c = cfg
                .clone()
                .with_stepper(StepperId::PositionVerlet, dt)
                .with_t_end(0.2);
            c.output_interval = grid_dt(est, 1e-3, 1.0).max(dt);
            simulate(&c, &mut Never, &CancelToken::new()).unwrap().stop
        };
        assert_eq!(go(est).id(), "completed", "dt = {est}");
        assert_eq!(go(2.0 * est).id(), "diverged", "dt = {}", 2.0 * est);
    }
    let active = FullRod::new(&FullModelConfig::bend_propagation()).unwrap();
    let passive = FullRod::new(&FullModelConfig::unfolding()).unwrap();
    assert!(
        (active.stable_dt() - 1.511e-4).abs() < 1e-7,
        "{}",
        active.stable_dt()
    );
    assert!(
        (passive.stable_dt() - 3.618e-4).abs() < 1e-7,
        "{}",
        passive.stable_dt()
    );
}

#[test]
fn the_grid_step_divides_the_output_interval_below_the_safe_step() {
    for (stable, out) in [
        (1.511e-4, 1e-3),
        (3.618e-4, 1e-3),
        (1e-2, 1e-3),
        (1.5e-4, 3e-4),
    ] {
        let dt = grid_dt(stable, out, AUTO_SAFETY);
        assert!(dt <= AUTO_SAFETY * stable * (1.0 + 1e-15) || dt == out);
        let k = out / dt;
        assert!((k - k.round()).abs() < 1e-9, "{out} / {dt} = {k}");
        // The largest such step: one step fewer per sample would exceed the safe step.
        if k.round() > 1.0 {
            assert!(out / (k.round() - 1.0) > AUTO_SAFETY * stable);
        }
    }
    assert_eq!(grid_dt(1.511e-4, 1e-3, AUTO_SAFETY), 1e-3 / 8.0);
    assert_eq!(grid_dt(3.618e-4, 1e-3, AUTO_SAFETY), 1e-3 / 4.0);
}

/// The rotational damping rate c_r / (rho I) of every preset, from the preset's own profile
/// c_r(s) = c0 (r/r_base)^p and I = pi r^4 / 4, against `min_rotational_damping_rate`; each
/// preset keeps the 0.9 factor, an undamped rod and one just below the threshold get 0.4.
#[test]
fn auto_safety_follows_the_rotational_damping_rate() {
    let rod_params = FullModelConfig::bend_propagation().rod;
    let rate_at = |d: &DampingParams, s: f64| {
        let r = rod_params.base_radius
            + (rod_params.tip_radius - rod_params.base_radius) * s / rod_params.length;
        let c = d.rotational * (r / rod_params.base_radius).powf(d.rotational_exponent);
        c / (rod_params.density * std::f64::consts::PI * r.powi(4) / 4.0)
    };
    for d in [
        DampingParams::table_i_literal(),
        DampingParams::elastica_octopus(),
        DampingParams::mass_proportional(0.0306, &rod_params),
    ] {
        let cfg = FullModelConfig::bend_propagation().with_damping(d);
        let rod = FullRod::new(&cfg).unwrap();
        let coef = rod.coefficients();
        let expected = rod
            .element_arc_lengths()
            .iter()
            .skip(1)
            .map(|&s| rate_at(&d, s))
            .fold(f64::INFINITY, f64::min);
        let got = coef.min_rotational_damping_rate();
        assert!(
            (got - expected).abs() < 1e-9 * expected,
            "{d:?}: {got} vs {expected}"
        );
        // And the largest, from the same per-element rates.
        let largest = rod
            .element_arc_lengths()
            .iter()
            .skip(1)
            .map(|&s| rate_at(&d, s))
            .fold(0.0, f64::max);
        let max = coef.max_damping_rates()[1];
        assert!(
            (max - largest).abs() < 1e-9 * largest,
            "{d:?}: {max} vs {largest}"
        );
        // Every preset is far above the threshold (1.22e3-1.29e3 1/s).
        assert!(got > 2.0 * DAMPED_ROTATION_RATE, "{d:?}: {got}");
        assert_eq!(coef.auto_safety(), AUTO_SAFETY, "{d:?}");
    }
    let undamped = FullModelConfig::bend_propagation().with_damping(DampingParams::none());
    let coef = FullRod::new(&undamped).unwrap().coefficients().clone();
    assert_eq!(coef.min_rotational_damping_rate(), 0.0);
    assert_eq!(coef.auto_safety(), AUTO_SAFETY_UNDAMPED_ROTATION);
    // Uniform rates (p = 4 makes c_r / (rho I) the same on every element) on either side of
    // the threshold.
    let c0_for = |rate: f64| {
        rate * rod_params.density * std::f64::consts::PI * rod_params.base_radius.powi(4) / 4.0
    };
    for (rate, safety) in [
        (1.01 * DAMPED_ROTATION_RATE, AUTO_SAFETY),
        (0.99 * DAMPED_ROTATION_RATE, AUTO_SAFETY_UNDAMPED_ROTATION),
    ] {
        let d = DampingParams::new(0.0, 0.0, c0_for(rate), 4.0).unwrap();
        let cfg = FullModelConfig::bend_propagation().with_damping(d);
        let rod = FullRod::new(&cfg).unwrap();
        let got = rod.coefficients().min_rotational_damping_rate();
        assert!((got - rate).abs() < 1e-9 * rate, "{got} vs {rate}");
        assert_eq!(rod.coefficients().auto_safety(), safety, "rate {rate}");
    }
}

/// The case the undamped factor is for: bend propagation with beta = 1 and no linear damping
/// completes at dt = 1e-5 s, but diverges at the 0.9 factor's step (1e-3/8 s, strain blow-up
/// once the front reaches the tip, t ~ 1.03 s) and completes at `auto`'s 0.4 factor
/// (1e-3/17 s). The arm's stretch comes near the divergence bound in the first 15 ms at every
/// step (a 2.5e-6 s run meets it, at 0.92 > 0.9), so what this guards is the late blow-up
/// (stretch strain 218 at t = 1.03 s at 1e-3/8 s), not that first transient
/// (docs/full-model.md, "Undamped rotations").
#[test]
fn undamped_rotations_get_a_step_that_completes() {
    let paper = FullModelConfig::bend_propagation();
    let mut wave = StiffeningWave::paper_bend_propagation(paper.rod.length);
    wave.beta = Schedule::Constant { value: 1.0 };
    let cfg = paper
        .with_damping(DampingParams::none())
        .with_activation(wave);
    let rod = FullRod::new(&cfg).unwrap();
    let (est, safety) = (rod.stable_dt(), rod.coefficients().auto_safety());
    assert_eq!(safety, AUTO_SAFETY_UNDAMPED_ROTATION);
    let run = |dt: f64| {
        let c = cfg.clone().with_stepper(StepperId::PositionVerlet, dt);
        simulate(&c, &mut Never, &CancelToken::new()).unwrap().stop
    };
    let old = grid_dt(est, cfg.output_interval, AUTO_SAFETY);
    let auto = rod.auto_dt(cfg.output_interval);
    assert_eq!(auto, grid_dt(est, cfg.output_interval, safety));
    // 0.9 and 0.4 of the paper arm's 1.511e-4 s on the 1 ms grid.
    assert_eq!((old, auto), (1e-3 / 8.0, 1e-3 / 17.0));
    assert_eq!(run(old).id(), "diverged", "dt = {old}");
    assert_eq!(run(auto).id(), "completed", "dt = {auto}");
    assert_eq!(run(1e-5).id(), "completed");
}
