//! Whole runs: energy conservation and balance, agreement of the two equation forms and of the
//! two integrators, the second and third ansatz through the same model, typed stops, and the
//! paper's scenarios.

use bend_rom::{
    simulate_rom, AnsatzChoice, Divergence, EquationForm, IntegratorConfig, RomConfig, RomRun,
    StopReason,
};
use rod_core::params::{DampingParams, DragParams, MuscleParams};
use std::sync::atomic::AtomicBool;

fn run(c: &RomConfig) -> RomRun {
    simulate_rom(c, &AtomicBool::new(false)).unwrap()
}

fn tight() -> IntegratorConfig {
    IntegratorConfig::dopri5(1e-12, 1e-14)
}

/// No damping, drag or muscle.
fn conservative(mut c: RomConfig) -> RomConfig {
    c.drag = DragParams::none();
    c.damping = DampingParams::none();
    c.muscle = MuscleParams::new(0.0, 0.0).unwrap();
    c.activation = None;
    c.integrator = tight();
    c.t_end = 1.0;
    c
}

fn max_drift(r: &RomRun) -> f64 {
    let e0 = r.samples[0].balance();
    r.samples
        .iter()
        .map(|s| (s.balance() - e0).abs() / e0.abs())
        .fold(0.0, f64::max)
}

/// The det M threshold is in the units of the coordinates (the paper's 1e-16 is for
/// (mu [m], eps [1/m])); the curvature families use 0 (stop only on a singular M).
fn affine(mut c: RomConfig) -> RomConfig {
    c.ansatz = AnsatzChoice::Affine;
    c.det_threshold = 0.0;
    c.q0 = vec![8.0, -20.0];
    c.qdot0 = vec![0.0, 0.0];
    c
}

fn constant(mut c: RomConfig) -> RomConfig {
    c.ansatz = AnsatzChoice::Constant;
    c.det_threshold = 0.0;
    c.q0 = vec![6.0];
    c.qdot0 = vec![0.0];
    c
}

/// Conservative runs over 1 s at rtol 1e-12. The Lorentzian chart is singular at the straight
/// rod (Theta_mu -> 0 as eps -> 0), and an undamped bend unfolds through it: that run ends at
/// the det M stop (near 0.5 s) and the drift is measured up to there.
#[test]
fn conservative_energy_drift_below_1e7() {
    let mut lz = conservative(RomConfig::paper_unfolding());
    lz.q0 = vec![0.1, 20.0];
    for (name, c, stop) in [
        ("lorentzian", lz, StopReason::MassMatrixSingular),
        (
            "affine",
            conservative(affine(RomConfig::paper_unfolding())),
            StopReason::Completed,
        ),
        (
            "constant",
            conservative(constant(RomConfig::paper_unfolding())),
            StopReason::Completed,
        ),
    ] {
        let r = run(&c);
        assert_eq!(r.stop, stop, "{name}");
        assert!(r.t_reached > 0.4, "{name}: {}", r.t_reached);
        // The conservative rod must actually move (energy exchanged between T and V^e).
        let tmax = r.samples.iter().map(|s| s.kinetic).fold(0.0, f64::max);
        assert!(tmax > 0.1 * r.samples[0].elastic, "{name}: T max {tmax}");
        let d = max_drift(&r);
        assert!(d < 1e-7, "{name}: relative energy drift {d:e}");
    }
}

#[test]
fn energy_balance_everything_on() {
    let mut bp = RomConfig::paper_bend_propagation();
    bp.integrator = tight();
    let mut af = affine(RomConfig::paper_bend_propagation());
    af.integrator = tight();
    af.t_end = 1.0;
    for (name, c) in [("lorentzian", bp), ("affine", af)] {
        let r = run(&c);
        let last = r.samples.last().unwrap();
        assert!(last.dissipated > 0.1 * r.samples[0].balance(), "{name}");
        assert!(last.muscle_work > 0.0, "{name}");
        let d = max_drift(&r);
        assert!(d < 1e-7, "{name}: E(t) + W_d - W_m drift {d:e}");
    }
}

#[test]
fn lagrange_and_hamilton_forms_agree() {
    for base in [
        RomConfig::paper_bend_propagation(),
        affine(RomConfig::paper_bend_propagation()),
    ] {
        let mut a = base.clone();
        a.integrator = tight();
        a.t_end = 1.0;
        let mut b = a.clone();
        b.form = EquationForm::Hamiltonian;
        let ra = run(&a);
        let rb = run(&b);
        assert_eq!(ra.samples.len(), rb.samples.len());
        for (sa, sb) in ra.samples.iter().zip(&rb.samples) {
            assert_eq!(sa.t.to_bits(), sb.t.to_bits());
            for i in 0..sa.q.len() {
                let scale = ra.samples.iter().map(|s| s.q[i].abs()).fold(0.0, f64::max);
                assert!(
                    (sa.q[i] - sb.q[i]).abs() < 1e-8 * scale,
                    "q{i} at t={}: {} vs {}",
                    sa.t,
                    sa.q[i],
                    sb.q[i]
                );
            }
        }
    }
}

#[test]
fn rk4_at_table_i_step_agrees_with_dopri5() {
    let mut a = RomConfig::paper_bend_propagation();
    a.t_end = 1.0;
    a.integrator = tight();
    let mut b = a.clone();
    b.integrator = IntegratorConfig::rk4_paper();
    let ra = run(&a);
    let rb = run(&b);
    assert_eq!(rb.stop, StopReason::Completed);
    let (x, y) = (ra.samples.last().unwrap(), rb.samples.last().unwrap());
    assert!(
        (x.q[0] - y.q[0]).abs() < 1e-6,
        "mu {} vs {}",
        x.q[0],
        y.q[0]
    );
    assert!(
        (x.q[1] - y.q[1]).abs() < 1e-4 * x.q[1],
        "eps {} vs {}",
        x.q[1],
        y.q[1]
    );
    // RK4's energy balance is as good as its step: the accumulators ride along.
    assert!(
        max_drift(&rb) < 1e-5,
        "rk4 balance drift {:e}",
        max_drift(&rb)
    );
}

/// With the rotational damping switched off (c4 = 0) the bend sharpens until det M reaches
/// the threshold; the stop is located on the interpolant, so det M at the final sample equals
/// the threshold to the root finder's accuracy.
#[test]
fn det_m_stop_is_located() {
    let mut c = RomConfig::paper_bend_propagation();
    c.damping.rotational = 0.0;
    let r = run(&c);
    assert_eq!(
        r.stop,
        StopReason::MassMatrixSingular,
        "{}",
        r.stop.detail()
    );
    assert!(r.t_reached < c.t_end);
    let last = r.samples.last().unwrap();
    assert_eq!(last.t.to_bits(), r.t_reached.to_bits());
    assert!(
        (last.det_mass - c.det_threshold).abs() < 1e-6 * c.det_threshold,
        "det M at stop {:e}",
        last.det_mass
    );
    assert!(r.samples[r.samples.len() - 2].det_mass > c.det_threshold);
}

/// eps <= 0 is outside the Lorentzian's domain: the right-hand side records a typed fault
/// (and returns NaN so that no integrator accepts the step), and a run whose state leaves the
/// domain stops as `diverged` with the check's message.
#[test]
fn eps_nonpositive_is_a_typed_divergence() {
    use bend_rom::simulate::{build_system, integrate_system};
    use bend_rom::Fault;
    use rod_core::ansatz::Lorentzian;
    use rod_core::integrate::OdeSystem;
    let c = RomConfig::paper_unfolding();
    let (mut sys, mut y0) = build_system(Lorentzian::new(1.2).unwrap(), &c).unwrap();
    y0[1] = -3.0;
    let mut dy = vec![0.0; y0.len()];
    sys.rhs(0.0, &y0, &mut dy);
    assert!(dy.iter().all(|d| d.is_nan()));
    assert!(matches!(sys.fault(), Some(Fault::Domain { .. })));
    let r = integrate_system(
        &mut sys,
        &y0,
        &c.integrator,
        0.1,
        1e-3,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    match &r.stop {
        StopReason::Diverged(Divergence::Domain { reason }) => {
            assert!(reason.contains("eps"), "{reason}")
        }
        other => panic!("expected an eps <= 0 divergence, got {other:?}"),
    }
}

/// Undamped, a bend unfolds into the Lorentzian chart's singularity at the straight rod. With
/// the paper's threshold the run ends there as `mass_matrix_singular`; with threshold 0 it
/// runs into the singularity (eps -> infinity at mu -> 0) and stops as diverged at the step
/// floor, not with a panic or a silent garbage state.
#[test]
fn chart_singularity_stops_are_typed() {
    let mut c = conservative(RomConfig::paper_unfolding());
    c.integrator = IntegratorConfig::default();
    c.q0 = vec![0.1, 10.0];
    let r = run(&c);
    assert_eq!(r.stop, StopReason::MassMatrixSingular);
    let t_det = r.t_reached;
    c.det_threshold = 0.0;
    let r = run(&c);
    match r.stop {
        StopReason::Diverged(Divergence::StepSizeFloor { h }) => assert!(h < 1e-11),
        ref other => panic!("expected a step-floor divergence, got {other:?}"),
    }
    assert!(r.t_reached > t_det);
    assert!(r.samples.iter().all(|s| s.q.iter().all(|x| x.is_finite())));
}

#[test]
fn interrupt_stops_at_first_sample() {
    let c = RomConfig::paper_bend_propagation();
    let r = simulate_rom(&c, &AtomicBool::new(true)).unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert!(r.t_reached < 0.01);
    assert!(!r.samples.is_empty());
}

#[test]
fn bad_configurations_are_refused() {
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04, -1.0];
    assert!(simulate_rom(&c, &AtomicBool::new(false)).is_err());
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04];
    assert!(simulate_rom(&c, &AtomicBool::new(false)).is_err());
    let mut c = RomConfig::paper_bend_propagation();
    c.output_interval = 0.0;
    assert!(simulate_rom(&c, &AtomicBool::new(false)).is_err());
    let mut c = RomConfig::paper_bend_propagation();
    c.quadrature.panels = 0;
    assert!(simulate_rom(&c, &AtomicBool::new(false)).is_err());
    // An ansatz whose N differs from the configuration's q0 is refused, not a panic.
    let c = RomConfig::paper_bend_propagation();
    let r = bend_rom::simulate_with(
        rod_core::ansatz::ConstantCurvature,
        &c,
        &AtomicBool::new(false),
    );
    assert!(matches!(r, Err(bend_rom::RomError::Dimension { .. })));
}

/// The paper's two scenarios run to their end with the default integrator; the independent
/// reference runs quoted in the issue (Table I damping read literally) never reach the det M
/// stop, and eps falls to about 36 1/m in bend propagation.
#[test]
fn paper_scenarios_run() {
    for c in [
        RomConfig::paper_unfolding(),
        RomConfig::paper_bend_propagation(),
    ] {
        let r = run(&c);
        assert_eq!(r.stop, StopReason::Completed, "{}", r.stop.detail());
        assert_eq!(r.t_reached.to_bits(), c.t_end.to_bits());
        assert!(r.samples.len() as f64 >= c.t_end / c.output_interval);
        for s in &r.samples {
            assert!(s.q.iter().all(|x| x.is_finite()));
            assert!(s.det_mass > c.det_threshold);
        }
        assert!(max_drift(&r) < 1e-6, "balance drift {:e}", max_drift(&r));
    }
    let r = run(&RomConfig::paper_bend_propagation());
    let eps_end = r.samples.last().unwrap().q[1];
    assert!((eps_end - 36.0).abs() < 2.0, "eps(1.25) = {eps_end}");
    // The bend travels with the wave: mu increases.
    let mu: Vec<f64> = r.samples.iter().map(|s| s.q[0]).collect();
    assert!(mu.last().unwrap() > &(2.0 * mu[0]));
}

#[test]
fn config_round_trips_through_json() {
    let c = RomConfig::paper_bend_propagation();
    let s = serde_json::to_string(&c).unwrap();
    let d: RomConfig = serde_json::from_str(&s).unwrap();
    assert_eq!(c, d);
}
