//! The stable-step estimate `FullRod::stable_dt`: a true bound on the linearised frequencies
//! (against the largest eigenvalue of the finite-difference Hessian), below the measured limit
//! of the paper's runs but not far below it, and the `auto` grid rule.

// Exact comparisons are intended here (the estimate's own formula, steps that divide 1 ms).
#![allow(clippy::float_cmp)]

use cosserat_full::stability::{grid_dt, AUTO_SAFETY};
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
