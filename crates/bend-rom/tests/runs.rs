//! Whole runs: energy conservation and balance, agreement of the two equation forms and of the
//! two integrators, other ansatz families (affine, constant, the 3-coordinate Lorentzian, a
//! user ansatz on the quadrature-Theta path), any activation and damping law, typed stops,
//! observer and cancellation, and the paper's scenarios.

mod common;

use bend_rom::{
    simulate, AnsatzChoice, Divergence, EquationForm, IntegratorConfig, RomConfig, RomRun,
    RomSample, StopReason,
};
use common::{TwoFronts, UserLorentzian, UserWave};
use drag_muscle::{ActivationLaw, DampingLaw, FnDamping, LinearDamping, Schedule, StiffeningWave};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian, LorentzianGain};
use rod_core::params::{DampingParams, DragParams, MuscleParams};
use rod_core::run::{CancelToken, Never};
use std::ops::ControlFlow;

fn lz() -> Lorentzian {
    Lorentzian::new(1.2).unwrap()
}

fn run(c: &RomConfig) -> RomRun {
    simulate(lz(), c, &mut Never, &CancelToken::new()).unwrap()
}

fn run_with<A: CurvatureAnsatz<N> + Clone, const N: usize>(a: A, c: &RomConfig) -> RomRun {
    simulate(a, c, &mut Never, &CancelToken::new()).unwrap()
}

fn tight() -> IntegratorConfig {
    IntegratorConfig::dopri5(1e-12, 1e-14)
}

/// No damping, drag or muscle.
fn conservative(mut c: RomConfig) -> RomConfig {
    c.drag = DragParams::none();
    c.damping = DampingParams::none().into();
    c.muscle = MuscleParams::new(0.0, 0.0).unwrap();
    c.activation = ActivationLaw::None;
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
    c.det_threshold = 0.0;
    c.q0 = vec![8.0, -20.0];
    c.qdot0 = vec![0.0, 0.0];
    c
}

fn constant(mut c: RomConfig) -> RomConfig {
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
    let mut lc = conservative(RomConfig::paper_unfolding());
    lc.q0 = vec![0.1, 20.0];
    // The gain family: det M is in other units (k is dimensionless), so no threshold. Free of
    // damping, its bend runs off the tip with a growing gain (mu > L0 near 0.16 s, det M -> 0:
    // the chart's edge), so the run stops at 0.12 s, before it.
    let mut gain = lc.clone();
    gain.q0 = vec![0.1, 20.0, 1.2];
    gain.qdot0 = vec![];
    gain.det_threshold = 0.0;
    gain.t_end = 0.12;
    for (name, c, stop, choice) in [
        (
            "lorentzian",
            lc,
            StopReason::MassMatrixSingular,
            AnsatzChoice::Lorentzian { k: 1.2 },
        ),
        (
            "lorentzian-gain",
            gain,
            StopReason::Completed,
            AnsatzChoice::LorentzianGain,
        ),
        (
            "affine",
            conservative(affine(RomConfig::paper_unfolding())),
            StopReason::Completed,
            AnsatzChoice::Affine,
        ),
        (
            "constant",
            conservative(constant(RomConfig::paper_unfolding())),
            StopReason::Completed,
            AnsatzChoice::Constant,
        ),
    ] {
        let r = choice
            .simulate(&c, &mut Never, &CancelToken::new())
            .unwrap();
        assert_eq!(r.stop, stop, "{name}");
        assert!(
            r.t_reached > 0.4 || r.t_reached.to_bits() == c.t_end.to_bits(),
            "{name}: {}",
            r.t_reached
        );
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
    let mut gain = bp.clone();
    gain.q0 = vec![0.04, 100.0, 1.2];
    gain.qdot0 = vec![];
    for (name, c, choice) in [
        ("lorentzian", bp, AnsatzChoice::Lorentzian { k: 1.2 }),
        ("lorentzian-gain", gain, AnsatzChoice::LorentzianGain),
        ("affine", af, AnsatzChoice::Affine),
    ] {
        let r = choice
            .simulate(&c, &mut Never, &CancelToken::new())
            .unwrap();
        let last = r.samples.last().unwrap();
        assert!(last.dissipated > 0.1 * r.samples[0].balance(), "{name}");
        assert!(last.muscle_work > 0.0, "{name}");
        let d = max_drift(&r);
        assert!(d < 1e-7, "{name}: E(t) + W_d - W_m drift {d:e}");
    }
}

#[test]
fn lagrange_and_hamilton_forms_agree() {
    for (base, choice) in [
        (
            RomConfig::paper_bend_propagation(),
            AnsatzChoice::Lorentzian { k: 1.2 },
        ),
        (
            affine(RomConfig::paper_bend_propagation()),
            AnsatzChoice::Affine,
        ),
    ] {
        let run = |c: &RomConfig| choice.simulate(c, &mut Never, &CancelToken::new()).unwrap();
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
    c.damping = DampingParams {
        rotational: 0.0,
        ..DampingParams::table_i_literal()
    }
    .into();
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
    use rod_core::integrate::OdeSystem;
    let c = RomConfig::paper_unfolding();
    let (mut sys, mut y0) = build_system(lz(), &c).unwrap();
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
        &CancelToken::new(),
        &mut |_, _| ControlFlow::Continue(()),
    )
    .unwrap();
    match &r.stop {
        StopReason::Diverged(Divergence::Domain { reason, t }) => {
            assert!(reason.contains("eps"), "{reason}");
            assert!(*t <= 0.1);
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
        StopReason::Diverged(Divergence::StepSizeFloor { h, t }) => {
            assert!(h < 1e-11);
            assert_eq!(t.to_bits(), r.t_reached.to_bits());
        }
        ref other => panic!("expected a step-floor divergence, got {other:?}"),
    }
    assert!(r.t_reached > t_det);
    assert!(r.samples.iter().all(|s| s.q.iter().all(|x| x.is_finite())));
}

/// A token cancelled before the run: the t = 0 sample, then `interrupted`, no step.
#[test]
fn interrupt_stops_at_first_sample() {
    let c = RomConfig::paper_bend_propagation();
    let token = CancelToken::new();
    token.cancel();
    let r = simulate(lz(), &c, &mut Never, &token).unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert_eq!(r.stop.id(), "interrupted");
    assert_eq!((r.t_reached, r.stats.steps), (0.0, 0));
    assert_eq!(r.samples.len(), 1);
}

/// The token is polled at every integrator step, not only at output samples: with output
/// samples only at the start and the end (output interval > t_end), a token cancelled by
/// another thread while the run is under way stops it before t_end, at an accepted step, and
/// the state there is the last sample.
#[test]
fn cancel_is_seen_between_output_samples() {
    let mut c = RomConfig::paper_bend_propagation();
    c.t_end = 1e4;
    c.output_interval = 2e4;
    c.integrator = IntegratorConfig::dopri5(1e-10, 1e-10);
    let token = CancelToken::new();
    let remote = token.clone();
    let canceller = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        remote.cancel();
    });
    let r = simulate(lz(), &c, &mut Never, &token).unwrap();
    canceller.join().unwrap();
    assert_eq!(r.stop, StopReason::Interrupted, "{}", r.stop);
    assert!(
        r.t_reached > 0.0 && r.t_reached < c.t_end,
        "{}",
        r.t_reached
    );
    assert_eq!(r.samples.len(), 2);
    assert_eq!(r.samples[1].t.to_bits(), r.t_reached.to_bits());
    assert!(r.stats.steps > 0);
}

/// The observer sees every sample as it is computed and its `Break` stops the run as
/// `observer_stop`; the run keeps the samples up to and including that one.
#[test]
fn observer_sees_samples_and_can_stop() {
    let c = RomConfig::paper_bend_propagation();
    let mut seen: Vec<f64> = Vec::new();
    let mut obs = |s: &RomSample| {
        seen.push(s.t);
        if s.q[1] < 80.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let r = simulate(lz(), &c, &mut obs, &CancelToken::new()).unwrap();
    assert_eq!(r.stop, StopReason::ObserverStop);
    assert_eq!(r.stop.id(), "observer_stop");
    assert_eq!(seen.len(), r.samples.len());
    let last = r.samples.last().unwrap();
    assert!(last.q[1] < 80.0 && r.samples[r.samples.len() - 2].q[1] >= 80.0);
    assert_eq!(last.t.to_bits(), r.t_reached.to_bits());
    // The same samples as the complete run, bit for bit, up to the stop.
    let full = run(&c);
    for (a, b) in r.samples.iter().zip(&full.samples) {
        assert_eq!(a, b);
    }
}

#[test]
fn bad_configurations_are_refused() {
    let go = |c: &RomConfig| simulate(lz(), c, &mut Never, &CancelToken::new());
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04, -1.0];
    assert!(go(&c).unwrap_err().to_string().contains("eps"));
    let mut c = RomConfig::paper_bend_propagation();
    c.output_interval = 0.0;
    assert!(go(&c).is_err());
    let mut c = RomConfig::paper_bend_propagation();
    c.quadrature.panels = 0;
    assert!(go(&c).is_err());
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04, f64::NAN];
    assert!(go(&c).unwrap_err().to_string().contains("q0"));
    // A q0 of the wrong length: the error names the field, N and the coordinates.
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04];
    let e = go(&c).unwrap_err();
    assert!(matches!(
        e,
        bend_rom::RomError::Dimension {
            field: "q0",
            expected: 2,
            got: 1,
            ..
        }
    ));
    let c = RomConfig::paper_bend_propagation();
    let e = simulate(LorentzianGain, &c, &mut Never, &CancelToken::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`q0` has 2 entries") && e.contains("3 coordinates (mu, eps, k)"),
        "{e}"
    );
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = vec![0.04, 100.0, 1.2];
    c.qdot0 = vec![0.0, 0.0];
    let e = simulate(LorentzianGain, &c, &mut Never, &CancelToken::new())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`qdot0`") && e.contains("(mu, eps, k)"), "{e}");
    let c = RomConfig::paper_bend_propagation();
    let e = simulate(
        rod_core::ansatz::ConstantCurvature,
        &c,
        &mut Never,
        &CancelToken::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("1 coordinates (kappa0)"), "{e}");
    // A custom damping profile with a negative coefficient: refused, naming it.
    let mut c = RomConfig::paper_bend_propagation();
    c.damping = DampingLaw::custom(FnDamping(|s: f64| [0.01 - s, 0.01]));
    let e = go(&c).unwrap_err().to_string();
    assert!(e.contains("damping.c_t(s)"), "{e}");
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
    assert!(r.stats.steps > 0 && r.stats.rhs_evals > r.stats.steps);
    assert_eq!(r.names, vec!["mu", "eps"]);
    let eps_end = r.samples.last().unwrap().q[1];
    assert!((eps_end - 36.0).abs() < 2.0, "eps(1.25) = {eps_end}");
    // The bend travels with the wave: mu increases.
    let mu: Vec<f64> = r.samples.iter().map(|s| s.q[0]).collect();
    assert!(mu.last().unwrap() > &(2.0 * mu[0]));
}

/// The serde form is unchanged: the wave as an optional table (absent for none), the damping
/// as its power-law table; custom laws refuse to serialise with a message.
#[test]
fn config_round_trips_through_json() {
    for c in [
        RomConfig::paper_bend_propagation(),
        RomConfig::paper_unfolding(),
    ] {
        let s = serde_json::to_string(&c).unwrap();
        let d: RomConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(c, d);
        assert_eq!(s.contains("\"activation\""), !c.activation.is_none());
        assert!(s.contains("\"translational\""), "{s}");
    }
    let mut c = RomConfig::paper_bend_propagation();
    c.activation = ActivationLaw::custom(TwoFronts { l0: 0.2 });
    let e = serde_json::to_string(&c).unwrap_err().to_string();
    assert!(e.contains("custom activation"), "{e}");
    let mut c = RomConfig::paper_bend_propagation();
    c.damping = DampingLaw::custom(FnDamping(|_s: f64| [0.01, 0.01]));
    assert!(serde_json::to_string(&c).is_err());
}

/// A user `Activation` that writes the paper's wave pointwise (the slow path: sampled per
/// node at every stage) reproduces the built-in bend-propagation run (the fused fast path) to
/// 1e-10 relative in every sample's (mu, eps).
#[test]
fn user_wave_reproduces_the_built_in_run() {
    let built_in = RomConfig::paper_bend_propagation();
    let mut user = built_in.clone();
    user.activation = ActivationLaw::custom(UserWave {
        l0: user.rod.length,
    });
    let (a, b) = (run(&built_in), run(&user));
    assert_eq!(a.stop, b.stop);
    assert_eq!(a.samples.len(), b.samples.len());
    let mut worst = 0.0f64;
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert_eq!(x.t.to_bits(), y.t.to_bits());
        for i in 0..2 {
            worst = worst.max((x.q[i] - y.q[i]).abs() / x.q[i].abs());
        }
        worst = worst.max((x.muscle_work - y.muscle_work).abs() / a.samples[0].balance());
    }
    assert!(worst < 1e-10, "worst relative difference {worst:e}");
}

/// Other activation laws run with the energy balance closing: two fronts (a user law) and a
/// wave whose front speed is bell-shaped (`Schedule::Bell`).
#[test]
fn other_activation_laws_close_the_energy_balance() {
    let mut two = RomConfig::paper_bend_propagation();
    two.activation = ActivationLaw::custom(TwoFronts { l0: two.rod.length });
    let mut bell = RomConfig::paper_bend_propagation();
    bell.activation = StiffeningWave::new(
        Schedule::Bell {
            start: 0.2 * bell.rod.length,
            peak_rate: 0.3,
            peak_time: 0.5,
            width: 0.2,
        },
        Schedule::Constant { value: 0.8 },
        200.0,
    )
    .unwrap()
    .into();
    for (name, mut c) in [("two fronts", two), ("bell front", bell)] {
        c.integrator = tight();
        let r = run(&c);
        assert!(r.stop.is_normal_end(), "{name}: {}", r.stop);
        assert!(r.samples.last().unwrap().muscle_work.abs() > 1e-3 * r.samples[0].balance());
        let d = max_drift(&r);
        assert!(d < 1e-7, "{name}: E(t) + W_d - W_m drift {d:e}");
    }
}

/// Damping as any profile: a closure returning the power law's own coefficients gives the
/// built-in run bit for bit (the same per-node constants); a profile growing towards the tip
/// runs with the energy balance closing.
#[test]
fn custom_damping_profiles_run() {
    let base = RomConfig::paper_bend_propagation();
    let mut same = base.clone();
    let (rod, law) = (
        base.rod,
        LinearDamping::new(&DampingParams::table_i_literal()).unwrap(),
    );
    same.damping = DampingLaw::custom(FnDamping(move |s: f64| law.coefficients(&rod, s)));
    let (a, b) = (run(&base), run(&same));
    assert_eq!((&a.samples, &a.stop), (&b.samples, &b.stop));
    let mut grow = base.clone();
    grow.damping = DampingLaw::custom(FnDamping(|s: f64| [0.01 * (1.0 + s / 0.2), 0.002]));
    grow.integrator = tight();
    let r = run(&grow);
    assert!(r.stop.is_normal_end(), "{}", r.stop);
    assert!(max_drift(&r) < 1e-7, "drift {:e}", max_drift(&r));
}

/// A user ansatz with only `names` and `curvature_jet` (the quadrature-Theta path) runs the
/// paper's bend propagation: energy balance closing, and within 1e-5 of the closed-form run
/// in (mu, eps) (the quadrature error of Theta on the 16 x 8 rule; docs/rom.md reports it).
#[test]
fn user_ansatz_runs_through_the_quadrature_theta_path() {
    let mut c = RomConfig::paper_bend_propagation();
    c.integrator = tight();
    let (a, b) = (run(&c), run_with(UserLorentzian, &c));
    assert_eq!(b.stop, StopReason::Completed);
    assert!(max_drift(&b) < 1e-7, "drift {:e}", max_drift(&b));
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert!((x.q[0] - y.q[0]).abs() < 1e-5 * x.q[0], "mu at {}", x.t);
        assert!((x.q[1] - y.q[1]).abs() < 1e-5 * x.q[1], "eps at {}", x.t);
    }
}

/// The user family of docs/rom.md §5, kappa = q0 exp(-q1 s), with only the two required
/// methods: passes `check_ansatz` and runs the bend-propagation physics with the balance
/// closing.
#[test]
fn documented_user_ansatz_runs() {
    use rod_core::ansatz::{check_ansatz, AnsatzRanges, Jet};
    #[derive(Clone)]
    struct Decaying;
    impl CurvatureAnsatz<2> for Decaying {
        fn names(&self) -> [&'static str; 2] {
            ["kappa0", "decay"]
        }
        fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
            let e = (-q[1] * s).exp();
            Jet {
                value: q[0] * e,
                grad: [e, -s * q[0] * e],
                hess: [[0.0, -s * e], [-s * e, s * s * q[0] * e]],
            }
        }
    }
    let report = check_ansatz(
        &Decaying,
        &AnsatzRanges::new([1.0, 0.0], [50.0, 20.0], 0.2).unwrap(),
    );
    assert!(report.passed(), "{report}");
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.q0 = vec![20.0, 5.0];
    cfg.det_threshold = 0.0;
    cfg.integrator = tight();
    let r = run_with(Decaying, &cfg);
    assert!(r.stop.is_normal_end(), "{}", r.stop);
    assert_eq!(r.names, vec!["kappa0", "decay"]);
    assert!(max_drift(&r) < 1e-7, "drift {:e}", max_drift(&r));
}
