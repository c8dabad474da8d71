//! Forward-sensitivity gradients against central differences of whole runs.
//!
//! Both the gradient run and the differenced runs are integrated at rtol = atol = 1e-12 with
//! dop853; the difference step is 1e-4 of each parameter's scale (truncation ~1e-8, round-off
//! ~1e-12 / 1e-4; fourth-order stencil), and each output's gradient must agree to 1e-6 of its
//! norm.
//!
//! The adaptive identity is checked on the ROM without the quadratic drag (a smooth model:
//! agreement ~1e-11, see docs/control.md). With Table I's drag on, |v| v is only C^1, the
//! accepted step sequence changes with p once node velocities change sign, and differences of
//! adaptive runs become noisy: their error grows like rtol / h_p (measured at t = 0.06-0.11 s:
//! 1e-4 of the norm at rtol 1e-10 and h_p = 1e-4, 1e-5 at h_p = 1e-5 and rtol 1e-12, 1e-6 at
//! rtol 1e-12 and h_p = 1e-4) — the gradient is not what is wrong. With drag, the identity is
//! therefore checked with the step sequence frozen (`Integration::frozen`), where the
//! sensitivities are the exact derivatives of the discrete map: `with_drag_frozen_steps`.

use control::family::{Controls, Family};
use control::sensitivity::{Evaluation, Integration, Method, RomProblem};
use proptest::prelude::*;
use rod_core::ansatz::Lorentzian;
use rod_core::run::StopReason;
use scenario::schema::{DampingPreset, DampingSpec};

fn problem(t_end: f64, elastica: bool, drag: bool) -> (RomProblem<Lorentzian, 2>, f64) {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    if !drag {
        sc.drag.c_tan = 0.0;
        sc.drag.c_per = 0.0;
    }
    if elastica {
        sc.damping = DampingSpec::preset(DampingPreset::ElasticaOctopus);
    }
    sc.set_t_end(t_end).unwrap();
    let cfg = sc.rom_config().unwrap();
    (
        RomProblem::new(sc.ansatz().unwrap(), &cfg).unwrap(),
        sc.rod.length,
    )
}

/// The outputs compared: mu, eps, mu', eps' at each sample, muscle work and dissipated
/// energy at the end, and the stop time where the run stops at det M.
fn outputs(ev: &Evaluation) -> Vec<f64> {
    let mut o = Vec::new();
    for k in 0..ev.times.len() {
        for i in 0..4 {
            o.push(ev.y_at(k, i));
        }
    }
    o.push(ev.muscle_work_final().0);
    o.push(ev.dissipated_final().0);
    o.push(ev.t_reached);
    o
}

fn gradients(ev: &Evaluation) -> Vec<Vec<f64>> {
    let mut g = Vec::new();
    for k in 0..ev.times.len() {
        for i in 0..4 {
            g.push(ev.s_at(k, i).to_vec());
        }
    }
    g.push(ev.muscle_work_final().1);
    g.push(ev.dissipated_final().1);
    g.push(
        ev.dt_stop_dp
            .clone()
            .unwrap_or_else(|| vec![0.0; ev.n_params]),
    );
    g
}

/// Largest |exact - FD| / |exact| over outputs (norms over parameters), and the stop reason.
fn check(c: &Controls, times: &[f64], t_end: f64) -> (f64, StopReason) {
    check_with(c, times, t_end, false, false)
}

fn check_with(
    c: &Controls,
    times: &[f64],
    t_end: f64,
    elastica: bool,
    drag: bool,
) -> (f64, StopReason) {
    check_step(c, times, t_end, elastica, drag, 1e-4)
}

/// `rel_step`: the difference step as a fraction of each parameter's scale.
fn check_step(
    c: &Controls,
    times: &[f64],
    t_end: f64,
    elastica: bool,
    drag: bool,
    rel_step: f64,
) -> (f64, StopReason) {
    let integ = Integration::controlled(Method::Dop853, 1e-12);
    check_integ(c, times, t_end, elastica, drag, rel_step, &integ)
}

/// [`check_step`] with the integrator settings `integ` for both the gradient run and the
/// differenced runs.
fn check_integ(
    c: &Controls,
    times: &[f64],
    t_end: f64,
    elastica: bool,
    drag: bool,
    rel_step: f64,
    integ: &Integration,
) -> (f64, StopReason) {
    let (prob, length) = problem(t_end, elastica, drag);
    let ev = prob.run(c, times, t_end, true, integ).unwrap();
    assert!(ev.ok(), "run stopped: {:?}", ev.stop);
    eprintln!("{} stop at t = {} s", ev.stop.id(), ev.t_reached);
    let exact = gradients(&ev);
    let scales = c.param_scales(length, t_end);
    let np = c.p.len();
    let mut fd = vec![vec![0.0; np]; exact.len()];
    for j in 0..np {
        // Fourth-order central differences: the front is 1/a = 5 mm wide, so a second-order
        // stencil's truncation (a h)^2 / 6 would be ~1e-6 at h = 1e-4 L0.
        let h = rel_step * scales[j];
        let run_at = |m: f64| {
            let mut cc = c.clone();
            cc.p[j] += m * h;
            let e = prob.run(&cc, times, t_end, false, integ).unwrap();
            assert_eq!(e.stop.id(), ev.stop.id());
            outputs(&e)
        };
        let (o2, o1, m1, m2) = (run_at(2.0), run_at(1.0), run_at(-1.0), run_at(-2.0));
        for r in 0..exact.len() {
            fd[r][j] = (8.0 * (o1[r] - m1[r]) - (o2[r] - m2[r])) / (12.0 * h);
        }
    }
    let mut worst: f64 = 0.0;
    for (r, (e, f)) in exact.iter().zip(&fd).enumerate() {
        // Relative to the gradient's norm in the parameters' own scales.
        let norm = e
            .iter()
            .zip(&scales)
            .map(|(v, s)| (v * s).powi(2))
            .sum::<f64>()
            .sqrt();
        if norm == 0.0 {
            // The stop time of a completed run: both are exactly zero.
            assert!(f.iter().all(|v| v.abs() < 1e-9), "row {r}: FD {f:?}");
            continue;
        }
        let err = e
            .iter()
            .zip(f)
            .zip(&scales)
            .map(|((a, b), s)| ((a - b) * s).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(err / norm);
    }
    (worst, ev.stop)
}

#[test]
fn constant_family_completed_run() {
    let c = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let (err, stop) = check(&c, &[0.1, 0.25, 0.4], 0.4);
    assert_eq!(stop, StopReason::Completed);
    assert!(err < 1e-6, "worst relative error {err:e}");
}

#[test]
fn constant_family_run_ending_at_det_m() {
    // Without drag and with the elastica-octopus damping the bend-propagation wave reaches
    // det M early: the last sample holds the stop state, and the stop time's gradient is
    // checked too. Near det M = threshold the state's higher derivatives in p grow, so the
    // difference step is 3e-5 of the scales (at 1e-4 the stencil's truncation is ~1e-6).
    let c = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let (err, stop) = check_step(&c, &[0.02, 0.05, 0.1, 0.2, 1.2], 1.25, true, false, 3e-5);
    assert_eq!(stop, StopReason::MassMatrixSingular);
    assert!(err < 1e-6, "worst relative error {err:e}");
}

/// The difference step of the frozen-step drag checks, as a fraction of each parameter's
/// scale. The discrete map is only C^1 in p where the drag's |v| v kinks fall inside the
/// stencil, so its error falls steeply with the step: on the pwl case a seeded run drew
/// (`random_pwl_controls_with_drag_frozen`, kept in the regressions file) 1.7e-6, 1.1e-6,
/// 1.3e-6, 1.9e-7, 2.1e-8, 6.1e-9 at 4e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 1e-5 (the 1e-6
/// criterion failed at 1e-4, the step used until then); the differences' round-off at
/// 2.5e-5 is at most 1.7e-10 over ten random pwl cases whose kinks stay outside.
const FROZEN_DRAG_STEP: f64 = 2.5e-5;

/// Table I's drag on, dopri5 with its step sequence frozen at 2e-4 s (500 steps; within
/// 8e-9 of the adaptive rtol 1e-12 run). Measured worst 2.6e-8 of the norm at the
/// difference step 2.5e-5 (1.9e-7 at 1e-4; eps' after t = 0.07 s, where the drag's C^1 kinks
/// fall inside the stencil: it halves the error ~8x when the time step is halved), 1e-11
/// before the first velocity sign changes.
#[test]
fn with_drag_frozen_steps() {
    let c = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let integ = Integration::frozen(Method::Dopri5, 2e-4);
    let (err, stop) = check_integ(
        &c,
        &[0.05, 0.075, 0.1],
        0.1,
        false,
        true,
        FROZEN_DRAG_STEP,
        &integ,
    );
    assert_eq!(stop, StopReason::Completed);
    eprintln!("with drag, frozen steps: worst relative error {err:e}");
    assert!(err < 1e-6, "worst relative error {err:e}");
}

#[test]
fn bell_family() {
    let c = Controls::new(Family::Bell, vec![0.03, 0.3, 0.2, 0.08, 0.6]).unwrap();
    let (err, _) = check(&c, &[0.1, 0.2, 0.35], 0.35);
    assert!(err < 1e-6, "worst relative error {err:e}");
}

#[test]
fn pwl_family() {
    let fam = Family::pwl_uniform(4, 0.3).unwrap();
    let c = Controls::new(fam, vec![0.03, 0.06, 0.1, 0.13, 0.4, 0.7, 0.5, 0.8]).unwrap();
    let (err, _) = check(&c, &[0.05, 0.1, 0.22, 0.3], 0.3);
    assert!(err < 1e-6, "worst relative error {err:e}");
}

/// The two constructors name what they set: `at` the defaults, `controlled` the given method
/// with every component in the step control, both at the given tolerance.
#[test]
fn integration_constructors_set_method_mode_and_tolerance() {
    let d = Integration::at(1e-9);
    assert_eq!(d.method, Integration::default().method);
    assert_eq!(d.method, Method::Dopri5);
    assert!(!d.sensitivity_error_control);
    assert!(d.rtol.to_bits() == 1e-9f64.to_bits() && d.atol.to_bits() == 1e-9f64.to_bits());
    for m in [Method::Dopri5, Method::Dop853] {
        let c = Integration::controlled(m, 1e-7);
        assert_eq!(c.method, m);
        assert!(c.sensitivity_error_control);
        assert!(c.rtol.to_bits() == 1e-7f64.to_bits() && c.atol.to_bits() == 1e-7f64.to_bits());
        assert_eq!(c.fixed_step, None);
    }
}

/// A flat pwl control (every front knot at 0, beta = 0.2 throughout; knots at 0, 0.1 and
/// t_end = 0.2 s) with the default settings at rtol 1e-12. A seeded `random_pwl_controls` run
/// drew it: the muscle work's row was 5.1e-4 of its norm off, whatever the difference step,
/// while the stages of the steps landing on the knots saw the next segment's rates (now
/// 1.3e-10; crates/control/tests/knots.rs has the rest).
#[test]
fn flat_pwl_across_knots_default_settings() {
    let c = Controls::new(
        Family::pwl_uniform(3, 0.2).unwrap(),
        vec![0.0, 0.0, 0.0, 0.2, 0.2, 0.2],
    )
    .unwrap();
    let (err, stop) = check_integ(
        &c,
        &[0.07, 0.2],
        0.2,
        false,
        false,
        1e-4,
        &Integration::at(1e-12),
    );
    assert_eq!(stop, StopReason::Completed);
    assert!(err < 1e-6, "worst relative error {err:e}");
}

/// The default settings (dopri5, the sensitivities out of the step control,
/// `sensitivity_error_control = false`): the augmented run takes exactly the plain run's
/// steps (fewer than with them in the norm), and at rtol 1e-12 the gradient agrees with the
/// differences to 1e-6.
#[test]
fn pwl_family_without_sensitivity_error_control() {
    let fam = Family::pwl_uniform(4, 0.3).unwrap();
    let c = Controls::new(fam, vec![0.03, 0.06, 0.1, 0.13, 0.4, 0.7, 0.5, 0.8]).unwrap();
    let times = [0.05, 0.1, 0.22, 0.3];
    let integ = Integration::at(1e-12);
    assert!(!integ.sensitivity_error_control && integ.method == Method::Dopri5);
    let (prob, _) = problem(0.3, false, false);
    let plain = prob.run(&c, &times, 0.3, false, &integ).unwrap();
    let free = prob.run(&c, &times, 0.3, true, &integ).unwrap();
    let controlled = prob
        .run(
            &c,
            &times,
            0.3,
            true,
            &Integration::controlled(Method::Dopri5, 1e-12),
        )
        .unwrap();
    assert_eq!(free.steps, plain.steps);
    assert!(
        controlled.steps > free.steps,
        "{} vs {}",
        controlled.steps,
        free.steps
    );
    // The state is the plain run's to the bit: the sensitivities do not feed back.
    assert_eq!(free.y, plain.y);
    let (err, _) = check_integ(&c, &times, 0.3, false, false, 1e-4, &integ);
    eprintln!("without sensitivity error control: worst relative error {err:e}");
    assert!(err < 1e-6, "worst relative error {err:e}");
}

/// The gradient against the differences with the sensitivities in the step control (dop853,
/// [`check`]) and with the default settings (dopri5, the state's steps, gradient and
/// differenced runs both at `Integration::at(1e-12)`): each within 1e-6 of the norm.
fn check_both_settings(
    c: &Controls,
    times: &[f64],
    t_end: f64,
) -> Result<(), proptest::test_runner::TestCaseError> {
    let (err, _) = check(c, times, t_end);
    prop_assert!(err < 1e-6, "controlled: worst relative error {:e}", err);
    let default = Integration::at(1e-12);
    let (err, _) = check_integ(c, times, t_end, false, false, 1e-4, &default);
    prop_assert!(
        err < 1e-6,
        "default settings: worst relative error {:e}",
        err
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, .. ProptestConfig::default() })]

    // beta stays below 0.99 in every property here: the wave clamps beta to [0, 1], so the
    // run is not differentiable in a beta knot at 1, and a knot within the stencil's reach
    // of it (2 x 1e-4 of the scale) fails the check for the differences' sake (a seeded run
    // drew beta = 0.99999: 1.3e-2 of the norm).

    /// Random pwl controls (monotone front, beta in [0.2, 0.99]) on a short horizon, in both
    /// step-control settings.
    #[test]
    fn random_pwl_controls(
        a0 in 0.0..0.06f64,
        inc in proptest::collection::vec(0.0..0.06f64, 2),
        b in proptest::collection::vec(0.2..0.99f64, 3),
    ) {
        let fam = Family::pwl_uniform(3, 0.2).unwrap();
        let p = vec![a0, a0 + inc[0], a0 + inc[0] + inc[1], b[0], b[1], b[2]];
        let c = Controls::new(fam, p).unwrap();
        check_both_settings(&c, &[0.07, 0.2], 0.2)?;
    }

    /// Random bell controls, in both step-control settings.
    #[test]
    fn random_bell_controls(
        a0 in 0.0..0.05f64, vp in 0.05..0.5f64, tp in 0.0..0.2f64, w in 0.03..0.2f64,
        b0 in 0.2..0.99f64,
    ) {
        let c = Controls::new(Family::Bell, vec![a0, vp, tp, w, b0]).unwrap();
        check_both_settings(&c, &[0.1, 0.2], 0.2)?;
    }

    /// Random constant-speed controls.
    #[test]
    fn random_constant_controls(a0 in 0.0..0.05f64, v0 in 0.02..0.4f64, b0 in 0.1..0.99f64) {
        let c = Controls::new(Family::Constant, vec![a0, v0, b0]).unwrap();
        let (err, _) = check(&c, &[0.1, 0.2], 0.2);
        prop_assert!(err < 1e-6, "worst relative error {:e}", err);
    }
}

/// A frozen-step run takes exactly ceil(T / h) steps (none rejected) and refuses a step
/// that is not a finite positive number.
#[test]
fn frozen_steps_are_fixed_and_validated() {
    let (prob, _) = problem(0.01, false, true);
    let c = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let ev = prob
        .run(
            &c,
            &[0.01],
            0.01,
            false,
            &Integration::frozen(Method::Dopri5, 3e-4),
        )
        .unwrap();
    assert_eq!(
        ev.steps, 34,
        "0.01 s in steps of 3e-4 s: 33 full steps and one short one"
    );
    for h in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        let r = prob.run(
            &c,
            &[0.01],
            0.01,
            false,
            &Integration::frozen(Method::Dop853, h),
        );
        assert!(r.is_err(), "accepted a frozen step of {h}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1, .. ProptestConfig::default() })]

    /// Random pwl controls with Table I's drag, the step sequence frozen (one case per run:
    /// the gradient run is 500 steps with a dual-number Jacobian per stage, plus 24 runs).
    #[test]
    fn random_pwl_controls_with_drag_frozen(
        a0 in 0.0..0.06f64,
        inc in proptest::collection::vec(0.0..0.06f64, 2),
        b in proptest::collection::vec(0.2..0.99f64, 3),
    ) {
        let fam = Family::pwl_uniform(3, 0.1).unwrap();
        let p = vec![a0, a0 + inc[0], a0 + inc[0] + inc[1], b[0], b[1], b[2]];
        let c = Controls::new(fam, p).unwrap();
        let integ = Integration::frozen(Method::Dopri5, 2e-4);
        let (err, _) = check_integ(&c, &[0.05, 0.1], 0.1, false, true, FROZEN_DRAG_STEP, &integ);
        prop_assert!(err < 1e-6, "worst relative error {:e}", err);
    }
}
