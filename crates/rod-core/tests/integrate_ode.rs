//! The first-order steppers' contract: output samples from the interpolant (accuracy at
//! off-step times, grid and end samples, samples never force steps), events located on the
//! interpolant, the stops (step-size floor, non-finite, max steps, observer), input checks
//! and the accounting of rhs evaluations.

use rod_core::integrate::test_models::{BlowUp, FallingBody, HarmonicOscillator, TestModel};
use rod_core::integrate::{
    Dopri5, Dopri5Options, NoObserver, OdeReport, OdeStepper, OdeStop, OdeSystem, Rk4,
};
use rod_core::RodError;
use std::ops::ControlFlow;

/// Records every sample.
#[derive(Default)]
struct Record(Vec<(f64, Vec<f64>)>);

impl rod_core::integrate::Observer for Record {
    fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.0.push((t, y.to_vec()));
        ControlFlow::Continue(())
    }
}

fn dopri5_fixed(dt: f64) -> Dopri5 {
    Dopri5::with_options(Dopri5Options {
        rtol: 1e3,
        atol: 1e3,
        h_init: Some(dt),
        h_max: dt,
        ..Dopri5Options::default()
    })
    .unwrap()
}

fn osc() -> HarmonicOscillator {
    HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap()
}

/// Max error of the samples against the exact solution.
fn sample_error(rec: &Record, m: &HarmonicOscillator) -> f64 {
    rec.0
        .iter()
        .map(|(t, y)| {
            let e = m.exact(*t).unwrap();
            (y[0] - e[0]).abs().max((y[1] - e[1]).abs())
        })
        .fold(0.0, f64::max)
}

/// Dense output of dopri5 (fixed steps, samples at off-step times t = k * 0.0173): the sample
/// error converges at order >= 4 when the step is halved (a wrong dense coefficient leaves an
/// O(h) interpolation error), and RK4's Hermite samples converge at order 4.
#[test]
fn dense_output_converges_at_off_step_samples() {
    let mut m = osc();
    let t_end = 2.0 * m.period();
    let y0 = m.initial_state();
    let dt_out = 0.0173;
    for (name, order, dt) in [
        ("dopri5", 4.0, m.period() / 40.0),
        ("rk4", 4.0, m.period() / 100.0),
    ] {
        let mut errs = [0.0; 2];
        for (i, h) in [dt, dt / 2.0].into_iter().enumerate() {
            let mut rec = Record::default();
            let rep = match name {
                "dopri5" => dopri5_fixed(h).integrate(&mut m, 0.0, &y0, t_end, dt_out, &mut rec),
                _ => Rk4::new(h)
                    .unwrap()
                    .integrate(&mut m, 0.0, &y0, t_end, dt_out, &mut rec),
            };
            assert_eq!(rep.stop, OdeStop::Completed);
            assert!(rec.0.len() > 550);
            errs[i] = sample_error(&rec, &m);
        }
        let p = (errs[0] / errs[1]).log2();
        eprintln!("{name}: dense-output order {p:.3}, errors {errs:?}");
        assert!(
            p > order - 0.2,
            "{name}: dense-output order {p:.3}, errors {errs:?}"
        );
    }
}

/// Adaptive dopri5 at rtol 1e-9: the interpolated samples between steps are as accurate as
/// the tolerance promises (within 100 rtol over two periods).
#[test]
fn dopri5_dense_samples_match_the_closed_form() {
    let mut m = osc();
    let y0 = m.initial_state();
    let mut rec = Record::default();
    let s = Dopri5::new(1e-9, 1e-12).unwrap();
    let t_end = 2.0 * m.period();
    let rep = s.integrate(&mut m, 0.0, &y0, t_end, 0.00173, &mut rec);
    assert_eq!(rep.stop, OdeStop::Completed);
    // Far fewer steps than samples: the samples are interpolated.
    assert!(
        rep.steps * 5 < rec.0.len(),
        "{} steps, {} samples",
        rep.steps,
        rec.0.len()
    );
    let e = sample_error(&rec, &m);
    assert!(e < 100.0 * 1e-9, "sample error {e:e}");
}

/// The output grid: first sample at t0, then t0 + k dt_out strictly before t_end, then the
/// final state at t_end exactly, once; the final sample is the reported state.
#[test]
fn output_grid_and_end_samples() {
    for stepper in 0..2 {
        for (t_end, dt_out, n_expected) in [(1.0, 0.1, 11), (1.05, 0.1, 12), (1.0, 0.3, 5)] {
            let mut m = osc();
            let y0 = m.initial_state();
            let mut rec = Record::default();
            let rep = if stepper == 0 {
                Rk4::new(0.07)
                    .unwrap()
                    .integrate(&mut m, 0.5, &y0, 0.5 + t_end, dt_out, &mut rec)
            } else {
                Dopri5::default().integrate(&mut m, 0.5, &y0, 0.5 + t_end, dt_out, &mut rec)
            };
            assert_eq!(rep.stop, OdeStop::Completed);
            let ts: Vec<f64> = rec.0.iter().map(|s| s.0).collect();
            assert_eq!(ts.len(), n_expected, "{ts:?}");
            assert_eq!(ts[0].to_bits(), 0.5f64.to_bits());
            for (k, t) in ts[..ts.len() - 1].iter().enumerate() {
                assert!((t - (0.5 + k as f64 * dt_out)).abs() < 1e-14, "{ts:?}");
            }
            let last = rec.0.last().unwrap();
            assert_eq!(last.0.to_bits(), (0.5 + t_end).to_bits());
            assert_eq!(rep.t_reached.to_bits(), last.0.to_bits());
            assert_eq!(last.1, rep.y);
        }
    }
}

/// Samples never force steps: the same run with a dense and with no output grid takes the
/// same steps, the same rhs evaluations and ends in the same state, bit for bit.
#[test]
fn samples_never_force_steps() {
    let mut m = osc();
    let y0 = m.initial_state();
    let s = Dopri5::new(1e-7, 1e-10).unwrap();
    let a = s.integrate(&mut m, 0.0, &y0, 20.0, f64::INFINITY, &mut NoObserver);
    let mut rec = Record::default();
    let b = s.integrate(&mut m, 0.0, &y0, 20.0, 1e-3, &mut rec);
    assert_eq!(rec.0.len(), 20_001);
    assert_eq!(
        (a.steps, a.rejected, a.rhs_evals),
        (b.steps, b.rejected, b.rhs_evals)
    );
    assert_eq!(a.y, b.y);
    let r = Rk4::new(0.05).unwrap();
    let a = r.integrate(&mut m, 0.0, &y0, 20.0, f64::INFINITY, &mut NoObserver);
    let b = r.integrate(&mut m, 0.0, &y0, 20.0, 0.0123, &mut NoObserver);
    assert_eq!((a.steps, a.rhs_evals, &a.y), (b.steps, b.rhs_evals, &b.y));
}

/// A boxed run of a stepper on the falling body.
type Runner<'a> = Box<dyn Fn(&mut FallingBody, &mut Record) -> OdeReport + 'a>;

/// A falling body thrown upwards hits the ground at t* = (v0 + sqrt(v0^2 + 2 g h0))/g: both
/// steppers locate the event within 1e-10 s (the trajectory is quadratic, so both
/// interpolants are exact and the error is the root finder's), the report holds the event
/// state (height ~ 0) and the observer's last sample is the event.
#[test]
fn event_location_falling_body() {
    let mut body = FallingBody::new(9.81).unwrap();
    let (h0, v0) = (2.0, 3.0);
    let t_star = body.impact_time(h0, v0);
    let steppers: [(&str, Runner<'_>); 3] = [
        (
            "rk4",
            Box::new(|b, r| {
                Rk4::new(0.1)
                    .unwrap()
                    .integrate(b, 0.0, &[h0, v0], 10.0, 0.05, r)
            }),
        ),
        (
            "dopri5",
            Box::new(|b, r| Dopri5::default().integrate(b, 0.0, &[h0, v0], 10.0, 0.05, r)),
        ),
        (
            "dopri5-fixed",
            Box::new(|b, r| dopri5_fixed(0.3).integrate(b, 0.0, &[h0, v0], 10.0, 0.05, r)),
        ),
    ];
    for (name, f) in steppers {
        let mut rec = Record::default();
        let rep = f(&mut body, &mut rec);
        match rep.stop {
            OdeStop::Event { index, t } => {
                assert_eq!(index, 0);
                eprintln!("{name}: event error {:e}", t - t_star);
                assert!((t - t_star).abs() < 1e-10, "{name}: {t} vs {t_star}");
                assert_eq!(t.to_bits(), rep.t_reached.to_bits());
            }
            other => panic!("{name}: expected an event, got {other:?}"),
        }
        assert!(rep.y[0].abs() < 1e-9, "{name}: height {}", rep.y[0]);
        let vstar = v0 - 9.81 * t_star;
        assert!(
            (rep.y[1] - vstar).abs() < 1e-9,
            "{name}: velocity {}",
            rep.y[1]
        );
        let (t_last, y_last) = rec.0.last().unwrap();
        assert_eq!(t_last.to_bits(), rep.t_reached.to_bits());
        assert_eq!(y_last, &rep.y);
        assert!(
            rec.0[..rec.0.len() - 1].iter().all(|(t, _)| *t < t_star),
            "{name}"
        );
        // Every grid sample before the event was delivered.
        assert_eq!(rec.0.len(), (t_star / 0.05).floor() as usize + 2, "{name}");
    }
}

/// Oscillator with event g = q (q0 = 1, p0 = 0): the first zero is at pi/(2 omega); an
/// event whose function starts non-positive does not fire at t0.
struct OscEvent {
    osc: HarmonicOscillator,
}

impl OdeSystem for OscEvent {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.osc.rhs(t, y, dy);
    }
    fn n_events(&self) -> usize {
        2
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = -1.0; // never positive: never fires
        g[1] = y[0];
    }
}

#[test]
fn event_location_on_a_transcendental_trajectory() {
    let omega = 1.3;
    let mut sys = OscEvent {
        osc: HarmonicOscillator::new(omega, 1.0, 0.0).unwrap(),
    };
    let t_star = std::f64::consts::FRAC_PI_2 / omega;
    let s = Dopri5::new(1e-11, 1e-14).unwrap();
    let rep = s.integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, 0.1, &mut NoObserver);
    match rep.stop {
        OdeStop::Event { index: 1, t } => {
            eprintln!("dopri5 oscillator event error {:e}", t - t_star);
            assert!((t - t_star).abs() < 1e-10, "{t} {t_star}")
        }
        other => panic!("{other:?}"),
    }
    // RK4 with dt = 0.01: located on the cubic Hermite interpolant, error O(dt^4).
    let rep =
        Rk4::new(0.01)
            .unwrap()
            .integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, 0.1, &mut NoObserver);
    match rep.stop {
        OdeStop::Event { index: 1, t } => {
            eprintln!("rk4 oscillator event error {:e}", t - t_star);
            assert!((t - t_star).abs() < 1e-8, "{t} {t_star}")
        }
        other => panic!("{other:?}"),
    }
}

/// y' = y^2 from y(0) = 1 blows up at t = 1. Dopri5 shrinks its step towards the singularity
/// until the floor: StepSizeFloor, with a large finite state within 1e-6 of the blow-up time
/// (the numerical blow-up time differs from 1 by the accumulated error); the samples before
/// match the exact solution.
#[test]
fn step_size_floor_is_reported() {
    let s = Dopri5::new(1e-8, 1e-10).unwrap();
    let mut rec = Record::default();
    let rep = s.integrate(&mut BlowUp, 0.0, &[1.0], 2.0, 0.25, &mut rec);
    match rep.stop {
        OdeStop::StepSizeFloor { h } => assert!(h < 1e-12, "{h}"),
        other => panic!("{other:?}"),
    }
    assert!((rep.t_reached - 1.0).abs() < 1e-6, "{}", rep.t_reached);
    assert!(rep.y[0].is_finite() && rep.y[0] > 1e6, "{}", rep.y[0]);
    for (t, y) in &rec.0[..4] {
        let exact = BlowUp::exact(1.0, *t);
        assert!(
            (y[0] / exact - 1.0).abs() < 1e-6,
            "t = {t}: {} vs {exact}",
            y[0]
        );
    }
    // The last finite state is delivered to the observer as the final sample.
    assert_eq!(rec.0.last().unwrap().0.to_bits(), rep.t_reached.to_bits());
    // The grid samples up to t_reached (0, 0.25, ...) and the final one.
    assert_eq!(rec.0.len(), (rep.t_reached / 0.25).floor() as usize + 2);
}

/// RK4 on the blow-up overflows: NonFinite, with the last finite state in the report.
#[test]
fn non_finite_is_reported_by_rk4() {
    let rep =
        Rk4::new(0.01)
            .unwrap()
            .integrate(&mut BlowUp, 0.0, &[1.0], 2.0, 0.1, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::NonFinite);
    assert!(rep.y[0].is_finite());
    assert!(
        rep.t_reached > 0.9 && rep.t_reached < 2.0,
        "{}",
        rep.t_reached
    );
}

/// A right-hand side that turns NaN after t = 0.5: dopri5 rejects the non-finite trial
/// steps, shrinks to the floor and reports NonFinite at a finite state before 0.5.
struct NanAfter;

impl OdeSystem for NanAfter {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = if t > 0.5 { f64::NAN } else { 1.0 };
    }
}

#[test]
fn non_finite_is_reported_by_dopri5() {
    let rep = Dopri5::default().integrate(&mut NanAfter, 0.0, &[0.0], 1.0, 0.1, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::NonFinite);
    assert!(
        rep.t_reached <= 0.5 && rep.t_reached > 0.5 - 1e-9,
        "{}",
        rep.t_reached
    );
    assert!((rep.y[0] - rep.t_reached).abs() < 1e-12);
    assert!(rep.rejected > 0);
    // A non-finite derivative at t0 stops at once.
    let rep = Dopri5::default().integrate(&mut NanAfter, 0.6, &[0.0], 1.0, 0.1, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::NonFinite);
    assert_eq!(rep.steps, 0);
}

#[test]
fn max_steps_is_reported() {
    let s = Dopri5::with_options(Dopri5Options {
        max_steps: 10,
        ..Dopri5Options::default()
    })
    .unwrap();
    let mut m = osc();
    let rep = s.integrate(&mut m, 0.0, &[1.0, 0.0], 1000.0, 1.0, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::MaxSteps);
    assert_eq!(rep.steps + rep.rejected, 10);
    assert!(rep.t_reached > 0.0 && rep.t_reached < 1000.0);
}

/// An observer that breaks at its 5th sample stops both steppers there: stop Observer, the
/// report holds that sample, and no further sample is delivered.
#[test]
fn observer_break_stops() {
    for stepper in 0..2 {
        let mut m = osc();
        let y0 = m.initial_state();
        let mut seen = Vec::new();
        let mut obs = |t: f64, y: &[f64]| {
            seen.push((t, y.to_vec()));
            if seen.len() == 5 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let rep = if stepper == 0 {
            Rk4::new(0.01)
                .unwrap()
                .integrate(&mut m, 0.0, &y0, 10.0, 0.1, &mut obs)
        } else {
            Dopri5::default().integrate(&mut m, 0.0, &y0, 10.0, 0.1, &mut obs)
        };
        assert_eq!(rep.stop, OdeStop::Observer);
        assert_eq!(seen.len(), 5);
        assert!((rep.t_reached - 0.4).abs() < 1e-14);
        assert_eq!(rep.y, seen[4].1);
        assert!(rep.steps < 100);
    }
    // Break at t0.
    let mut m = osc();
    let mut obs = |_t: f64, _y: &[f64]| ControlFlow::Break(());
    let rep = Dopri5::default().integrate(&mut m, 0.0, &[1.0, 0.0], 10.0, 0.1, &mut obs);
    assert_eq!(
        (rep.stop, rep.steps, rep.rhs_evals),
        (OdeStop::Observer, 0, 0)
    );
}

/// A system that raises a cancellation token from inside its right-hand side after
/// `after` calls, and reports it through `OdeSystem::interrupted`.
struct CancelAfter {
    osc: HarmonicOscillator,
    calls: usize,
    after: usize,
    token: rod_core::run::CancelToken,
    polls: std::cell::Cell<usize>,
}

impl OdeSystem for CancelAfter {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        if self.calls == self.after {
            self.token.cancel();
        }
        self.osc.rhs(t, y, dy);
    }
    fn interrupted(&self) -> bool {
        self.polls.set(self.polls.get() + 1);
        self.token.is_cancelled()
    }
}

/// The interrupt hook is polled at every step, not only at output samples: with only the
/// first and last samples requested (dt_out = infinity), a token raised during the 40th
/// right-hand side stops both steppers at the next step with `Interrupted`, at the last
/// accepted state, which is delivered as the final sample; a token raised before the run
/// stops it after the t0 sample without a step.
#[test]
fn interrupt_is_polled_at_every_step() {
    for stepper in 0..2 {
        let mut sys = CancelAfter {
            osc: osc(),
            calls: 0,
            after: 40,
            token: rod_core::run::CancelToken::new(),
            polls: std::cell::Cell::new(0),
        };
        let mut rec = Record(Vec::new());
        let rep = if stepper == 0 {
            Rk4::new(1e-3).unwrap().integrate(
                &mut sys,
                0.0,
                &[1.0, 0.0],
                100.0,
                f64::INFINITY,
                &mut rec,
            )
        } else {
            Dopri5::new(1e-10, 1e-12).unwrap().integrate(
                &mut sys,
                0.0,
                &[1.0, 0.0],
                100.0,
                f64::INFINITY,
                &mut rec,
            )
        };
        assert_eq!(rep.stop, OdeStop::Interrupted, "stepper {stepper}");
        assert!(
            rep.t_reached > 0.0 && rep.t_reached < 1.0,
            "{}",
            rep.t_reached
        );
        // One poll per step attempt (accepted + rejected), plus the one that stopped the run.
        assert_eq!(sys.polls.get(), rep.steps + rep.rejected + 1);
        assert!(rep.steps >= 2 && rep.steps <= 40, "{}", rep.steps);
        assert_eq!(rec.0.len(), 2);
        assert_eq!(rec.0[1].0.to_bits(), rep.t_reached.to_bits());
        assert_eq!(rec.0[1].1, rep.y);
    }
    // Cancelled before the run: the t0 sample, then the stop, no step.
    let token = rod_core::run::CancelToken::new();
    token.cancel();
    let mut sys = CancelAfter {
        osc: osc(),
        calls: 0,
        after: usize::MAX,
        token,
        polls: std::cell::Cell::new(0),
    };
    let mut rec = Record(Vec::new());
    let rep = Dopri5::default().integrate(&mut sys, 0.0, &[1.0, 0.0], 10.0, 0.1, &mut rec);
    assert_eq!(
        (rep.stop, rep.steps, rep.t_reached),
        (OdeStop::Interrupted, 0, 0.0)
    );
    assert_eq!(rec.0.len(), 1);
}

/// Counts rhs calls.
struct Counted {
    osc: HarmonicOscillator,
    calls: usize,
}

impl OdeSystem for Counted {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        self.osc.rhs(t, y, dy);
    }
}

/// rhs_evals counts every rhs call (issue 7 plots error against it): dopri5 = 2 + 6 (accepted
/// + rejected) with the automatic initial step, 1 + 6 (...) with h_init; rk4 = 4 steps + 1.
#[test]
fn rhs_evals_are_counted_exactly() {
    let mut sys = Counted {
        osc: osc(),
        calls: 0,
    };
    let rep = Dopri5::new(1e-8, 1e-10).unwrap().integrate(
        &mut sys,
        0.0,
        &[1.0, 0.4],
        30.0,
        0.5,
        &mut NoObserver,
    );
    assert_eq!(rep.rhs_evals, sys.calls);
    assert_eq!(rep.rhs_evals, 2 + 6 * (rep.steps + rep.rejected));
    sys.calls = 0;
    let s = Dopri5::with_options(Dopri5Options {
        h_init: Some(1.0),
        ..Dopri5Options::default()
    })
    .unwrap();
    let rep = s.integrate(&mut sys, 0.0, &[1.0, 0.4], 30.0, 0.5, &mut NoObserver);
    assert!(
        rep.rejected > 0,
        "h_init = 1 s should be rejected at rtol 1e-6"
    );
    assert_eq!(rep.rhs_evals, sys.calls);
    assert_eq!(rep.rhs_evals, 1 + 6 * (rep.steps + rep.rejected));
    sys.calls = 0;
    let rep =
        Rk4::new(0.07)
            .unwrap()
            .integrate(&mut sys, 0.0, &[1.0, 0.4], 30.0, 0.5, &mut NoObserver);
    assert_eq!(rep.rhs_evals, sys.calls);
    assert_eq!(rep.steps, (30.0f64 / 0.07).ceil() as usize);
    assert_eq!(rep.rhs_evals, 4 * rep.steps + 1);
}

#[test]
fn invalid_input_is_refused_without_panic() {
    let mut m = osc();
    let y0 = [1.0, 0.0];
    let refused = |r: OdeReport| r.stop == OdeStop::InvalidInput && r.steps == 0;
    assert!(refused(Rk4 { dt: -1.0 }.integrate(
        &mut m,
        0.0,
        &y0,
        1.0,
        0.1,
        &mut NoObserver
    )));
    assert!(refused(Rk4 { dt: f64::NAN }.integrate(
        &mut m,
        0.0,
        &y0,
        1.0,
        0.1,
        &mut NoObserver
    )));
    let bad = Dopri5 {
        opts: Dopri5Options {
            rtol: -1.0,
            ..Dopri5Options::default()
        },
    };
    assert!(refused(bad.integrate(
        &mut m,
        0.0,
        &y0,
        1.0,
        0.1,
        &mut NoObserver
    )));
    let d = Dopri5::default();
    assert!(refused(d.integrate(
        &mut m,
        0.0,
        &[1.0],
        1.0,
        0.1,
        &mut NoObserver
    )));
    assert!(refused(d.integrate(
        &mut m,
        1.0,
        &y0,
        0.0,
        0.1,
        &mut NoObserver
    )));
    assert!(refused(d.integrate(
        &mut m,
        0.0,
        &y0,
        1.0,
        0.0,
        &mut NoObserver
    )));
    assert!(refused(d.integrate(
        &mut m,
        0.0,
        &[f64::NAN, 0.0],
        1.0,
        0.1,
        &mut NoObserver
    )));
    assert!(matches!(
        Rk4::new(0.0),
        Err(RodError::NotPositive { field: "dt", .. })
    ));
    assert!(matches!(
        Dopri5::new(0.0, 1e-9),
        Err(RodError::NotPositive { field: "rtol", .. })
    ));
    assert!(matches!(
        Dopri5::new(1e-6, -1.0),
        Err(RodError::Negative { field: "atol", .. })
    ));
    assert!(matches!(
        Dopri5::new(1e-20, 0.0),
        Err(RodError::OutOfRange { field: "rtol", .. })
    ));
    let o = Dopri5Options {
        h_min: 1.0,
        h_max: 0.5,
        ..Dopri5Options::default()
    };
    assert!(matches!(
        o.validate(),
        Err(RodError::OutOfRange { field: "h_max", .. })
    ));
    let o = Dopri5Options {
        max_steps: 0,
        ..Dopri5Options::default()
    };
    assert!(matches!(o.validate(), Err(RodError::BadCount { .. })));
    assert!(Dopri5Options::default().validate().is_ok());
    // A zero-length span delivers the single sample (t0, y0) and completes.
    let mut rec = Record::default();
    let rep = d.integrate(&mut m, 2.0, &y0, 2.0, 0.1, &mut rec);
    assert_eq!(rep.stop, OdeStop::Completed);
    assert_eq!(rec.0.len(), 1);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// For any throw (height, upward speed, gravity) and any step, both steppers stop at
        /// the exact impact time within 1e-10 relative, and every grid sample before it lies
        /// on the exact parabola.
        #[test]
        fn impact_is_located_for_any_throw(
            h0 in 0.1f64..50.0,
            v0 in -10.0f64..10.0,
            g in 1.0f64..20.0,
            dt in 0.01f64..0.5,
            dt_out in 0.01f64..0.3,
        ) {
            let mut body = FallingBody::new(g).unwrap();
            let t_star = body.impact_time(h0, v0);
            for which in 0..2 {
                let mut rec = Record::default();
                let rep = if which == 0 {
                    Rk4::new(dt).unwrap().integrate(&mut body, 0.0, &[h0, v0], 1e3, dt_out, &mut rec)
                } else {
                    Dopri5::default().integrate(&mut body, 0.0, &[h0, v0], 1e3, dt_out, &mut rec)
                };
                let t = match rep.stop {
                    OdeStop::Event { index: 0, t } => t,
                    other => return Err(TestCaseError::fail(format!("{other:?}"))),
                };
                prop_assert!((t - t_star).abs() <= 1e-10 * t_star, "{} vs {}", t, t_star);
                for (ts, y) in &rec.0 {
                    let exact = h0 + v0 * ts - 0.5 * g * ts * ts;
                    prop_assert!((y[0] - exact).abs() < 1e-9 * (1.0 + h0), "{} {}", y[0], exact);
                }
            }
        }
    }
}
