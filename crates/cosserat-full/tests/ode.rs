//! The full rod as a first-order system: energy balance under Dopri5 (the ledger as extra
//! state components), agreement with the splitting, and the banded Jacobian.

// Exact comparisons are intended here (times the integrator lands on, exact zeros off the band).
#![allow(clippy::float_cmp)]

use cosserat_full::ode::{BandedJacobian, FullRodOde};
use cosserat_full::{simulate, FullModelConfig, Gravity, StepperId};
use rod_core::integrate::{Dopri5, Observer, OdeStepper, OdeSystem, Rk4};
use rod_core::params::DampingParams;
use rod_core::run::{CancelToken, Never};
use std::ops::ControlFlow;

fn octopus() -> FullModelConfig {
    FullModelConfig::bend_propagation().with_damping(DampingParams::elastica_octopus())
}

#[test]
fn dopri5_closes_the_energy_balance_at_every_sample() {
    let cfg = octopus().with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap());
    let mut ode = FullRodOde::new(&cfg).unwrap();
    let y0 = ode.initial_state().to_vec();
    let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut obs = |t: f64, y: &[f64]| {
        samples.push((t, y.to_vec()));
        ControlFlow::Continue(())
    };
    let rep = Dopri5::new(1e-9, 1e-12)
        .unwrap()
        .integrate(&mut ode, 0.0, &y0, 0.05, 1e-3, &mut obs);
    assert_eq!(rep.t_reached, 0.05, "{:?}", rep.stop);
    assert_eq!(samples.len(), 51);
    let e0 = ode.energy_scale();
    let last = ode.ledger(&samples[50].1);
    // The ledger moves by a good fraction of E(0): the balance is not trivially zero.
    assert!(
        last.dissipated_drag + last.dissipated_damping > 0.05 * e0,
        "{last:?}"
    );
    assert!(last.muscle_work > 0.05 * e0 && last.external_work.abs() > 1e-4 * e0);
    let mut worst = 0.0f64;
    for (t, y) in &samples {
        worst = worst.max(ode.balance_residual(0.0, &y0, *t, y).abs());
    }
    println!(
        "dopri5: {} steps, {} rhs; max balance residual {worst:.3e} J = {:.3e} E0",
        rep.steps,
        rep.rhs_evals,
        worst / e0
    );
    assert!(worst < 1e-8 * e0, "residual {worst} J of E0 {e0} J");
}

#[test]
fn the_first_order_form_follows_the_splitting() {
    // Bend propagation with the octopus damping for 20 ms: Dopri5 at rtol 1e-10 against
    // position Verlet at dt = 2.5e-6 (O(dt^2) ~ 1e-8 m apart), and RK4 at a fixed step.
    let cfg = octopus().with_t_end(0.02);
    let split = simulate(
        &cfg.clone().with_stepper(StepperId::PositionVerlet, 2.5e-6),
        &mut Never,
        &CancelToken::new(),
    )
    .unwrap();
    let last = split.samples.last().unwrap();
    let mut ode = FullRodOde::new(&cfg).unwrap();
    let y0 = ode.initial_state().to_vec();
    let dist = |ode: &mut FullRodOde, y: &[f64]| {
        let st = ode.rod_state(y);
        (0..st.x.len())
            .map(|i| ((st.x[i] - last.x[i]).powi(2) + (st.y[i] - last.y[i]).powi(2)).sqrt())
            .fold(0.0f64, f64::max)
    };
    struct Last;
    impl Observer for Last {
        fn observe(&mut self, _t: f64, _y: &[f64]) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
    }
    let rep = Dopri5::new(1e-10, 1e-13).unwrap().integrate(
        &mut ode,
        0.0,
        &y0,
        0.02,
        f64::INFINITY,
        &mut Last,
    );
    let d = dist(&mut ode, &rep.y);
    let rep4 =
        Rk4::new(2e-5)
            .unwrap()
            .integrate(&mut ode, 0.0, &y0, 0.02, f64::INFINITY, &mut Last);
    let d4 = dist(&mut ode, &rep4.y);
    println!("max node distance to Verlet: dopri5 {d:.3e} m, rk4 {d4:.3e} m");
    assert!(d < 1e-7, "dopri5 {d} m");
    assert!(d4 < 1e-6, "rk4 {d4} m");
    // The ledger agrees with the splitting's to the same order.
    let l = ode.ledger(&rep.y);
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(rel(l.dissipated_drag, last.dissipated_drag) < 1e-5);
    assert!(rel(l.dissipated_damping, last.dissipated_damping) < 1e-5);
    assert!(rel(l.muscle_work, last.muscle_work) < 1e-5);
}

#[test]
fn the_jacobian_is_banded_and_the_grouped_differences_fill_it() {
    let cfg = FullModelConfig::bend_propagation()
        .with_elements(20)
        .with_forcing(Gravity::new([0.0, -9.81], 1022.0).unwrap());
    let mut ode = FullRodOde::new(&cfg).unwrap();
    // A state in motion (after 2 ms), so that the drag and damping columns are not zero.
    let y0 = ode.initial_state().to_vec();
    let rep = Dopri5::new(1e-8, 1e-11).unwrap().integrate(
        &mut ode,
        0.0,
        &y0,
        2e-3,
        f64::INFINITY,
        &mut |_: f64, _: &[f64]| ControlFlow::Continue(()),
    );
    let (t, y) = (2e-3, rep.y);
    let m = ode.mechanical_dim();
    let (lo, up) = ode.bandwidth();
    let mut f0 = vec![0.0; ode.dim()];
    let mut f1 = vec![0.0; ode.dim()];
    ode.rhs(t, &y, &mut f0);
    let mut jac = BandedJacobian::new(0, 0, 0);
    ode.banded_jacobian(t, &y, &mut jac);
    assert_eq!(jac.order(), m);
    let mut widest = (0usize, 0usize);
    for j in 0..m {
        let mut yp = y.clone();
        let h = f64::EPSILON.sqrt() * y[j].abs().max(ode.abs_tol_scale(j));
        yp[j] += h;
        let h = yp[j] - y[j];
        ode.rhs(t, &yp, &mut f1);
        for i in 0..m {
            let d = (f1[i] - f0[i]) / h;
            if jac.in_band(i, j) {
                // The grouped columns do not touch each other's rows: the same bits.
                assert_eq!(d.to_bits(), jac.get(i, j).to_bits(), "({i}, {j})");
                if d != 0.0 {
                    widest.0 = widest.0.max(i.saturating_sub(j));
                    widest.1 = widest.1.max(j.saturating_sub(i));
                }
            } else {
                assert_eq!(d, 0.0, "({i}, {j}) outside the band");
            }
        }
    }
    // The band is tight.
    assert_eq!(widest, (lo, up));
}
