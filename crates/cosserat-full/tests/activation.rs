//! Any activation runs on the full rod: the rod samples the stiffening wave exactly as the
//! pointwise law (for steepness up to 1e5 1/m: the old 1e300 clamps gave u = beta ahead of a
//! steep front), a user law with the wave's formula reproduces the built-in run, and other
//! user laws (two fronts, a bell-shaped front speed) close their energy ledger at the
//! splitting's order.

// Exact comparisons are intended here (u = beta exactly behind a steep front).
#![allow(clippy::float_cmp)]

use cosserat_full::{simulate, FullModelConfig, FullRod, FullRun, FullSample, StepperId};
use drag_muscle::{Activation, ActivationLaw, Schedule, StiffeningWave};
use proptest::prelude::*;
use rod_core::run::{CancelToken, Never};

fn run(cfg: &FullModelConfig) -> FullRun {
    let r = simulate(cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed", "{}", r.stop.detail());
    r
}

fn max_residual(r: &FullRun) -> f64 {
    let first = &r.samples[0];
    r.samples
        .iter()
        .map(|s| s.balance_residual(first).abs())
        .fold(0.0, f64::max)
}

/// Largest |a - b| over two vectors, relative to the largest |a|.
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    if scale > 0.0 {
        d / scale
    } else {
        d
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_rod_samples_the_wave_as_the_pointwise_law(
        log_a in 0.0f64..5.0,
        alpha0 in -0.1f64..0.3,
        speed in -0.5f64..0.5,
        beta0 in -0.2f64..1.2,
        beta_rate in -1.0f64..1.0,
        t in 0.0f64..2.0,
    ) {
        let steepness = 10f64.powf(log_a);
        let wave = StiffeningWave::new(
            Schedule::Affine { intercept: alpha0, slope: speed },
            Schedule::Affine { intercept: beta0, slope: beta_rate },
            steepness,
        )
        .unwrap();
        let cfg = FullModelConfig::bend_propagation()
            .with_elements(50)
            .with_activation(wave.clone());
        let mut rod = FullRod::new(&cfg).unwrap();
        let s_elem = rod.element_arc_lengths().to_vec();
        let s_node = rod.node_arc_lengths();
        let n = rod.n_elements();
        let act = rod.activation_at(t);
        // Round-off of a (s - alpha) is ~ a 1e-17 m, so u agrees to ~1e-12 and du/dt to that
        // relative to its scale |dbeta/dt| + beta a |dalpha/dt|.
        let du_scale = beta_rate.abs() + steepness * speed.abs() + 1.0;
        let check = |s: f64, u: f64, du: f64| -> Result<(), TestCaseError> {
            let (u0, du0) = (wave.u(s, t), wave.du_dt(s, t));
            prop_assert!((u - u0).abs() <= 1e-11, "a = {steepness}, s = {s}: u {u} vs {u0}");
            prop_assert!(
                (du - du0).abs() <= 1e-11 * du_scale,
                "a = {steepness}, s = {s}: du/dt {du} vs {du0}"
            );
            Ok(())
        };
        for e in 0..n {
            check(s_elem[e], act.u_elements()[e], act.du_elements()[e])?;
        }
        for i in 1..n {
            check(s_node[i], act.u_nodes()[i], act.du_nodes()[i])?;
        }
    }
}

#[test]
fn a_steep_front_leaves_the_arm_ahead_of_it_unactivated() {
    // Steepness 4000 1/m on L0 = 0.2 m, front at 0.19 m: exp(a s) overflows near the tip and
    // exp(-a alpha) underflows, which the old clamps turned into u = beta (= 0.5) at s = 0.199 m
    // where the law gives beta / (1 + e^36) ~ 1e-16.
    let wave = StiffeningWave::new(
        Schedule::Constant { value: 0.19 },
        Schedule::Constant { value: 0.5 },
        4000.0,
    )
    .unwrap();
    let cfg = FullModelConfig::bend_propagation().with_activation(wave.clone());
    let mut rod = FullRod::new(&cfg).unwrap();
    let s_elem = rod.element_arc_lengths().to_vec();
    let act = rod.activation_at(0.3);
    for (e, &s) in s_elem.iter().enumerate() {
        let u = act.u_elements()[e];
        if s > 0.198 {
            assert!(u < 1e-15, "s = {s}: u = {u}");
        }
        if s < 0.18 {
            assert_eq!(u, 0.5, "s = {s}");
        }
        assert!((u - wave.u(s, 0.3)).abs() < 1e-13);
    }
}

/// The paper's wave written by a user, pointwise: u = beta / (1 + exp(a (s - alpha(t)))),
/// alpha = alpha0 + v t, du/dt = beta a v f (1 - f).
struct UserWave {
    alpha0: f64,
    speed: f64,
    beta: f64,
    steepness: f64,
}

impl UserWave {
    fn f(&self, s: f64, t: f64) -> f64 {
        1.0 / (1.0 + (self.steepness * (s - self.alpha0 - self.speed * t)).exp())
    }
}

impl Activation for UserWave {
    fn u(&self, s: f64, t: f64) -> f64 {
        self.beta * self.f(s, t)
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        let f = self.f(s, t);
        self.beta * self.steepness * self.speed * f * (1.0 - f)
    }
}

#[test]
fn a_user_law_with_the_wave_formula_reproduces_the_built_in_run() {
    let built_in = FullModelConfig::bend_propagation().with_t_end(0.05);
    let l0 = built_in.rod.length;
    let user = built_in
        .clone()
        .with_activation(ActivationLaw::custom(UserWave {
            alpha0: 0.2 * l0,
            speed: 0.8 * l0,
            beta: 0.5,
            steepness: 200.0,
        }));
    let (a, b) = (run(&built_in), run(&user));
    assert_eq!(a.samples.len(), b.samples.len());
    let mut worst = 0.0f64;
    for (p, q) in a.samples.iter().zip(&b.samples) {
        let scalars = |s: &FullSample| {
            vec![
                s.kinetic,
                s.elastic,
                s.muscle,
                s.dissipated,
                s.muscle_work,
                s.tip[0],
                s.tip[1],
            ]
        };
        for (x, y) in scalars(p).iter().zip(&scalars(q)) {
            let d = (x - y).abs() / x.abs().max(1e-300);
            worst = worst.max(if *x == 0.0 { (x - y).abs() } else { d });
        }
        worst = worst.max(rel_diff(&p.x, &q.x)).max(rel_diff(&p.y, &q.y));
        worst = worst.max(rel_diff(&p.kappa, &q.kappa));
    }
    println!("user wave vs built-in wave over 0.05 s: largest relative difference {worst:.2e}");
    assert!(worst < 1e-10, "{worst}");
}

/// A band of stiffening between two fronts travelling at different speeds:
/// u = beta (f(a (s - front(t))) - f(a (s - back(t)))), f(x) = 1 / (1 + e^x), with
/// front = 0.06 + 0.3 t ahead of back = 0.02 + 0.15 t (so u is in [0, beta]).
struct Band;

impl Band {
    const A: f64 = 150.0;
    const BETA: f64 = 0.8;
    fn fronts(t: f64) -> [(f64, f64); 2] {
        [(0.06 + 0.3 * t, 0.3), (0.02 + 0.15 * t, 0.15)]
    }
}

impl Activation for Band {
    fn u(&self, s: f64, t: f64) -> f64 {
        let [(a1, _), (a2, _)] = Band::fronts(t);
        Band::BETA
            * (StiffeningWave::switch(Band::A * (s - a1))
                - StiffeningWave::switch(Band::A * (s - a2)))
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        // d/dt f(a (s - alpha)) = a alpha' f (1 - f).
        let [(a1, v1), (a2, v2)] = Band::fronts(t);
        let slope = |x: f64| StiffeningWave::switch_slope(x);
        Band::BETA * Band::A * (v1 * slope(Band::A * (s - a1)) - v2 * slope(Band::A * (s - a2)))
    }
}

#[test]
fn a_two_front_band_closes_its_energy_ledger_at_second_order() {
    let cfg = |dt| {
        FullModelConfig::bend_propagation()
            .with_activation(ActivationLaw::custom(Band))
            .with_stepper(StepperId::PositionVerlet, dt)
            .with_t_end(0.1)
    };
    let (r1, r2) = (run(&cfg(2e-5)), run(&cfg(1e-5)));
    let e0 = r2.samples[0].energy();
    let w = r2.samples.last().unwrap().muscle_work;
    let (res1, res2) = (max_residual(&r1), max_residual(&r2));
    let order = (res1 / res2).log2();
    println!(
        "band: muscle work {w:.3e} J, E0 {e0:.3e} J, residual {res1:.3e} / {res2:.3e} J: order {order:.2}"
    );
    assert!(w.abs() > 1e-3 * e0, "the band does work: {w}");
    assert!(res2 < 1e-5 * e0);
    assert!((order - 2.0).abs() < 0.3, "order {order}");
}

#[test]
fn a_front_with_a_bell_shaped_speed_closes_its_energy_ledger() {
    // alpha(t) = 0.04 m + a front that accelerates to 0.4 m/s at t = 0.1 s and slows again.
    let wave = StiffeningWave::new(
        Schedule::Bell {
            start: 0.04,
            peak_rate: 0.4,
            peak_time: 0.1,
            width: 0.04,
        },
        Schedule::Constant { value: 0.5 },
        200.0,
    )
    .unwrap();
    let cfg = |dt| {
        FullModelConfig::bend_propagation()
            .with_activation(wave.clone())
            .with_stepper(StepperId::PositionVerlet, dt)
            .with_t_end(0.2)
    };
    let (r1, r2) = (run(&cfg(2e-5)), run(&cfg(1e-5)));
    let e0 = r2.samples[0].energy();
    let w = r2.samples.last().unwrap().muscle_work;
    let (res1, res2) = (max_residual(&r1), max_residual(&r2));
    let order = (res1 / res2).log2();
    println!(
        "bell front: muscle work {w:.3e} J, residual {res1:.3e} / {res2:.3e} J: order {order:.2}"
    );
    assert!(w > 1e-2 * e0);
    assert!(res2 < 1e-5 * e0);
    assert!((order - 2.0).abs() < 0.3, "order {order}");
}
