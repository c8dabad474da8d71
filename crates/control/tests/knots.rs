//! pwl controls at their knots, where alpha' and beta' (and so the muscle-work rate) jump: the
//! stages of the step that lands on a knot must see the rates of the interval they belong to.
//!
//! Until 2026-12-18 the sensitivity runs drove one solver with the knots as tstops: the steps
//! landed on the knots, but the stages at c = 1 of the step ending on a knot (and on t_end,
//! when it is a knot) saw the next segment's rates, an O(h) error in W_m and in its
//! sensitivities that the differences of the plain runs did not share (a seeded proptest
//! run drew the flat control of gradient.rs's `flat_pwl_across_knots_default_settings`: 5.1e-4 of
//! the gradient's norm).

// Exact comparisons are intended: a derivative that must vanish, a grid time hit exactly.
#![allow(clippy::float_cmp)]

use bend_rom::{IntegratorConfig, RomSample};
use control::family::{Controls, Family};
use control::sensitivity::{Integration, Method, RomProblem};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Divergence, Never, StopReason};

fn problem(t_end: f64) -> (RomProblem<Lorentzian, 2>, bend_rom::RomConfig) {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.drag.c_tan = 0.0;
    sc.drag.c_per = 0.0;
    sc.set_t_end(t_end).unwrap();
    let cfg = sc.rom_config().unwrap();
    (RomProblem::new(sc.ansatz().unwrap(), &cfg).unwrap(), cfg)
}

/// A pwl control on `k` knots uniform over [0, horizon]: front values, then beta values.
fn pwl(k: usize, horizon: f64, p: Vec<f64>) -> Controls {
    Controls::new(Family::pwl_uniform(k, horizon).unwrap(), p).unwrap()
}

/// The muscle work of a pwl run (knots at 0, 0.1, 0.2 s = t_end, a slope change at each)
/// against bend-rom's `simulate` of the same wave, whose driver integrates each interval
/// between knots on its own: at rtol 1e-10 both are within 1e-10 of each other, with either
/// method (measured 2.2e-12 with dopri5, 4.5e-13 with dop853; 2.3e-9 and 4.0e-10 when the
/// knots' stages saw the next segment, and 1.1e-9, 9.0e-11 when bend-rom's stages at t_end
/// saw the segment after it), and the states agree to the same level. The one-sided
/// stages also spare the steps that the jump cost the error control: 193 against 235 with
/// dopri5, 34 against 73 with dop853.
#[test]
fn muscle_work_across_knots_matches_bend_rom() {
    let t_end = 0.2;
    let (prob, cfg) = problem(t_end);
    let c = pwl(3, t_end, vec![0.02, 0.05, 0.12, 0.3, 0.8, 0.5]);
    let mut rc = cfg.clone();
    rc.activation = c.wave().unwrap().into();
    rc.t_end = t_end;
    for (method, integrator) in [
        (Method::Dopri5, IntegratorConfig::dopri5(1e-10, 1e-10)),
        (Method::Dop853, IntegratorConfig::dop853(1e-10, 1e-10)),
    ] {
        let integ = Integration {
            method,
            ..Integration::at(1e-10)
        };
        let ev = prob.run(&c, &[t_end], t_end, false, &integ).unwrap();
        assert!(ev.ok(), "{:?}", ev.stop);
        rc.integrator = integrator;
        let run = bend_rom::simulate(
            Lorentzian::new(1.2).unwrap(),
            &rc,
            &mut Never,
            &CancelToken::new(),
        )
        .unwrap();
        let last: &RomSample = run.samples.last().unwrap();
        assert_eq!(last.t, t_end);
        let (w, _) = ev.muscle_work_final();
        assert!(w.abs() > 1e-4, "the wave does work: {w}");
        assert!(
            (w - last.muscle_work).abs() <= 1e-10 * w.abs(),
            "{method:?}: W_m {w:e} J against bend-rom's {:e} J",
            last.muscle_work
        );
        for i in 0..2 {
            let (a, b) = (ev.y_at(0, i), last.q[i]);
            assert!((a - b).abs() <= 1e-10 * b.abs(), "q{i}: {a} vs {b}");
        }
    }
}

/// Knots at 0, 0.1, 0.2 s and the run ending on the middle one, t_end = 0.1 s: the last
/// knot's values (front and magnitude at 0.2 s) act only after t_end, so every derivative
/// with respect to them is exactly zero. The stages at t_end used to see the segment after
/// it: d W_m / d alpha(0.2 s) came out 8.8e-7 and d W_m / d beta(0.2 s) 1.4e-7 (in the
/// parameters' scales) on this flat control.
#[test]
fn a_knot_after_t_end_has_no_effect() {
    let t_end = 0.1;
    let (prob, _) = problem(t_end);
    let c = pwl(3, 0.2, vec![0.0, 0.0, 0.0, 0.2, 0.2, 0.2]);
    for integ in [
        Integration::at(1e-12),
        Integration::controlled(Method::Dop853, 1e-10),
    ] {
        let ev = prob.run(&c, &[0.05, t_end], t_end, true, &integ).unwrap();
        assert!(ev.ok(), "{:?}", ev.stop);
        let (w, dw) = ev.muscle_work_final();
        assert_eq!(w, 0.0, "a flat front does no work");
        assert!(dw[0] != 0.0 && dw[1] != 0.0, "{dw:?}");
        assert_eq!((dw[2], dw[5]), (0.0, 0.0), "{integ:?}: {dw:?}");
        for k in 0..2 {
            for i in 0..4 {
                let s = ev.s_at(k, i);
                assert_eq!((s[2], s[5]), (0.0, 0.0), "sample {k}, component {i}: {s:?}");
            }
        }
    }
}

/// The step budget (`Integration::max_steps`, accepted + rejected) is one budget for the whole
/// run, not one per interval between knots: a 3-knot run at rtol 1e-12 that needs about 200
/// steps stops at MaxSteps within a budget of 40, having taken at most 40, with its samples up
/// to the stop; with the budget it needs it completes, the same run with or without the
/// sensitivities.
#[test]
fn the_step_budget_is_shared_across_intervals() {
    let t_end = 0.2;
    let (prob, _) = problem(t_end);
    let c = pwl(
        5,
        t_end,
        vec![0.02, 0.03, 0.05, 0.08, 0.12, 0.3, 0.8, 0.5, 0.6, 0.4],
    );
    let full = prob
        .run(&c, &[0.1, t_end], t_end, true, &Integration::at(1e-12))
        .unwrap();
    assert!(full.ok(), "{:?}", full.stop);
    assert!(full.steps > 100, "{}", full.steps);
    let plain = prob
        .run(&c, &[0.1, t_end], t_end, false, &Integration::at(1e-12))
        .unwrap();
    assert_eq!(plain.steps, full.steps);
    let tight = Integration {
        max_steps: 40,
        ..Integration::at(1e-12)
    };
    let ev = prob.run(&c, &[0.1, t_end], t_end, true, &tight).unwrap();
    assert!(
        matches!(ev.stop, StopReason::Diverged(Divergence::MaxSteps { .. })),
        "{:?}",
        ev.stop
    );
    assert!(ev.steps <= 40, "{} steps", ev.steps);
    assert!(
        ev.t_reached > 0.0 && ev.t_reached < t_end,
        "{}",
        ev.t_reached
    );
}
