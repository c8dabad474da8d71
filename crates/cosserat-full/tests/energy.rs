//! Energy: the conservative rod's energy error is bounded and shrinks at the stepper's order;
//! with everything on, E(t) - E(0) = W_muscle - D_damping - D_drag at every sample of both
//! paper scenarios.

use cosserat_full::{simulate, FullModelConfig, FullRun, StepperId};
use rod_core::params::{DampingParams, DragParams};
use rod_core::run::{CancelToken, Never};

fn run(cfg: &FullModelConfig) -> FullRun {
    let r = simulate(cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed", "{}", r.stop.detail());
    r
}

/// The paper's bent initial state on an untapered arm (r_tip = r_base), no damping, no drag, no
/// activation. (The tapered arm without damping and drag whips: its tip reaches 50 % stretch
/// at t = 0.06 s, the same for dt = 4e-5, 1e-5 and 2.5e-6, and flails chaotically after, which
/// is physics, not a test of the integrator's order.)
fn conservative(n: usize, stepper: StepperId, dt: f64, t_end: f64) -> FullModelConfig {
    let mut cfg = FullModelConfig::unfolding()
        .with_elements(n)
        .with_stepper(stepper, dt)
        .with_t_end(t_end)
        .with_damping(DampingParams::none());
    cfg.drag = DragParams::none();
    cfg.rod.tip_radius = cfg.rod.base_radius;
    cfg
}

fn max_energy_error(r: &FullRun) -> f64 {
    let e0 = r.samples[0].energy();
    r.samples
        .iter()
        .map(|s| (s.energy() - e0).abs())
        .fold(0.0, f64::max)
}

fn max_residual(r: &FullRun) -> f64 {
    let first = &r.samples[0];
    r.samples
        .iter()
        .map(|s| s.balance_residual(first).abs())
        .fold(0.0, f64::max)
}

#[test]
fn conservative_energy_error_is_bounded_and_of_the_stepper_order() {
    for (stepper, dt, order) in [
        (StepperId::PositionVerlet, 1e-4, 2.0),
        (StepperId::Pefrl, 1e-4, 4.0),
    ] {
        let coarse = run(&conservative(50, stepper, dt, 0.5));
        let fine = run(&conservative(50, stepper, dt / 2.0, 0.5));
        let e0 = coarse.samples[0].energy();
        let (ec, ef) = (max_energy_error(&coarse), max_energy_error(&fine));
        let measured = (ec / ef).log2();
        println!(
            "{}: dt {dt:e}: {ec:.3e} J, dt/2: {ef:.3e} J, E0 {e0:.3e} J, order {measured:.2}",
            stepper.id()
        );
        // Bounded: a symplectic splitting keeps the error small over the whole 0.5 s.
        assert!(ec < 1e-3 * e0, "{}: energy error {ec} J", stepper.id());
        assert!(
            (measured - order).abs() < 0.3,
            "{}: measured order {measured}",
            stepper.id()
        );
    }
}

#[test]
fn balance_residual_with_everything_on_is_second_order_in_dt() {
    // Bend propagation (drag, literal damping, muscle wave) over 0.1 s: the residual of
    // E(t) - E(0) = W - D is the splitting error, so it shrinks 4x when dt halves.
    let cfg = |dt| {
        FullModelConfig::bend_propagation()
            .with_stepper(StepperId::PositionVerlet, dt)
            .with_t_end(0.1)
    };
    let r1 = max_residual(&run(&cfg(2e-5)));
    let r2 = max_residual(&run(&cfg(1e-5)));
    let order = (r1 / r2).log2();
    println!("residual {r1:.3e} J at dt 2e-5, {r2:.3e} J at 1e-5: order {order:.2}");
    assert!((order - 2.0).abs() < 0.3, "order {order}");
}

#[test]
fn pefrl_bookkeeping_holds_with_the_octopus_damping() {
    // PEFRL has negative kick coefficients; with the octopus profiles lambda |b| dt ~ 3e-3, so
    // the exact damping factors stay near 1 and the balance holds to the splitting's error.
    let cfg = FullModelConfig::bend_propagation()
        .with_damping(DampingParams::elastica_octopus())
        .with_stepper(StepperId::Pefrl, 2e-5)
        .with_t_end(0.05);
    let r = run(&cfg);
    let e0 = r.samples[0].energy();
    let res = max_residual(&r);
    println!("pefrl octopus: residual {res:.3e} J, E0 {e0:.3e} J");
    assert!(res < 1e-6 * e0);
    assert!(r.samples.last().unwrap().dissipated > 0.1 * e0);
}
