//! The public observer pieces (`integrate::output`): a tiny user-written stepper (Heun's
//! method with a cubic Hermite interpolant, fixed step) gets the whole `OdeStepper` contract —
//! output grid from the interpolant, first sample at t0 and last at the stop, terminal and
//! non-terminal events, observer stops — from `StepOutput::after_step`, and drops into the
//! work-precision harness like a built-in stepper.

#![allow(clippy::float_cmp)]

use rod_core::integrate::output::{Outcome, StepOutput};
use rod_core::integrate::test_models::{FallingBody, HarmonicOscillator, TestModel, VanDerPol};
use rod_core::integrate::work_precision::{
    fitted_order, run_suite, Method, Ode, Options, Reference, TestProblem,
};
use rod_core::integrate::{NoObserver, Observer, OdeReport, OdeStepper, OdeStop, OdeSystem};
use std::ops::ControlFlow;

/// Heun's method (explicit trapezoid, order 2) at fixed step `dt`, written by a user: only the
/// step and its interpolant; samples and events come from `StepOutput`.
#[derive(Debug, Clone, Copy)]
struct Heun {
    dt: f64,
}

impl OdeStepper for Heun {
    fn id(&self) -> &'static str {
        "heun"
    }

    fn integrate<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        dt_out: f64,
        obs: &mut O,
    ) -> OdeReport {
        let n = sys.dim();
        let report = |stop, t, y: &[f64], steps, rhs_evals| OdeReport {
            stop,
            t_reached: t,
            y: y.to_vec(),
            steps,
            rejected: 0,
            rhs_evals,
        };
        let Ok(mut out) = StepOutput::new(&*sys, t0, t_end, dt_out) else {
            return report(OdeStop::InvalidInput, t0, y0, 0, 0);
        };
        if let Outcome::Stop { stop, t } = out.start(sys, obs, y0) {
            return report(stop, t, out.y_stop(), 0, 0);
        }
        let (mut y, mut f) = (y0.to_vec(), vec![0.0; n]);
        let (mut y1, mut f1, mut pred) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        sys.rhs(t0, &y, &mut f);
        let (mut t, mut steps, mut evals) = (t0, 0usize, 1usize);
        loop {
            let t_new = if t + self.dt >= t_end - 1e-10 * self.dt {
                t_end
            } else {
                t0 + (steps + 1) as f64 * self.dt
            };
            let h = t_new - t;
            for i in 0..n {
                pred[i] = y[i] + h * f[i];
            }
            sys.rhs(t_new, &pred, &mut f1);
            for i in 0..n {
                y1[i] = y[i] + 0.5 * h * (f[i] + f1[i]);
            }
            sys.rhs(t_new, &y1, &mut f1);
            evals += 2;
            steps += 1;
            let (ya, fa, yb, fb, ta) = (&y, &f, &y1, &f1, t);
            let interp = |s: f64, o: &mut [f64]| {
                let th = (s - ta) / h;
                let om = 1.0 - th;
                for i in 0..o.len() {
                    o[i] = (1.0 + 2.0 * th) * om * om * ya[i]
                        + th * om * om * h * fa[i]
                        + th * th * (3.0 - 2.0 * th) * yb[i]
                        - th * th * om * h * fb[i];
                }
            };
            if let Outcome::Stop { stop, t } = out.after_step(sys, obs, ta, t_new, yb, interp) {
                return report(stop, t, out.y_stop(), steps, evals);
            }
            std::mem::swap(&mut y, &mut y1);
            std::mem::swap(&mut f, &mut f1);
            t = t_new;
        }
    }
}

#[derive(Default)]
struct Rec {
    samples: Vec<(f64, Vec<f64>)>,
    events: Vec<(usize, f64, Vec<f64>)>,
}

impl Observer for Rec {
    fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.samples.push((t, y.to_vec()));
        ControlFlow::Continue(())
    }
    fn event(&mut self, index: usize, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.events.push((index, t, y.to_vec()));
        ControlFlow::Continue(())
    }
}

/// The grid: t0 first, then t0 + k dt_out from the interpolant (converging at the method's
/// order, samples at off-step times), t_end last and exactly once; samples never change the
/// steps.
#[test]
fn a_user_stepper_gets_the_output_grid() {
    let mut osc = HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap();
    let y0 = osc.initial_state();
    let (t0, t_end, dt_out) = (0.5, 3.05, 0.1);
    let mut errs = Vec::new();
    for dt in [0.01, 0.005] {
        let mut rec = Rec::default();
        let rep = Heun { dt }.integrate(&mut osc, t0, &y0, t_end, dt_out, &mut rec);
        assert_eq!(rep.stop, OdeStop::Completed);
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.0).collect();
        assert_eq!(ts.len(), 27, "{ts:?}");
        assert_eq!(ts[0], t0);
        for (k, t) in ts[..ts.len() - 1].iter().enumerate() {
            assert!((t - (t0 + k as f64 * dt_out)).abs() < 1e-14);
        }
        assert_eq!(*ts.last().unwrap(), t_end);
        assert_eq!(rec.samples.last().unwrap().1, rep.y);
        // Against the closed form (the model's time origin is t = 0, here at t0).
        let e = rec
            .samples
            .iter()
            .map(|(t, y)| {
                let x = osc.exact(t - t0).unwrap();
                (y[0] - x[0]).abs().max((y[1] - x[1]).abs())
            })
            .fold(0.0, f64::max);
        errs.push(e);
        let quiet = Heun { dt }.integrate(&mut osc, t0, &y0, t_end, f64::INFINITY, &mut NoObserver);
        assert_eq!(
            (quiet.steps, quiet.rhs_evals, &quiet.y),
            (rep.steps, rep.rhs_evals, &rep.y)
        );
    }
    let p = (errs[0] / errs[1]).log2();
    assert!((p - 2.0).abs() < 0.2, "sample order {p}, {errs:?}");
}

/// Events for free: the falling body's terminal impact (quadratic trajectory: Heun and the
/// Hermite interpolant are exact, so the root is the root finder's) ends the run with the
/// event as the last sample; Van der Pol's non-terminal rising crossings reach
/// `Observer::event` and the run completes.
#[test]
fn a_user_stepper_gets_events() {
    let mut body = FallingBody::new(9.81).unwrap();
    let mut rec = Rec::default();
    let rep = Heun { dt: 0.1 }.integrate(&mut body, 0.0, &[2.0, 3.0], 10.0, 0.05, &mut rec);
    let t_star = body.impact_time(2.0, 3.0);
    match rep.stop {
        OdeStop::Event { index: 0, t } => assert!((t - t_star).abs() < 1e-12, "{t} {t_star}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(rec.samples.last().unwrap().0, rep.t_reached);
    assert_eq!(rec.samples.len(), (t_star / 0.05).floor() as usize + 2);
    assert_eq!(
        rec.events.len(),
        1,
        "the terminal event also reaches Observer::event"
    );
    assert!(rep.y[0].abs() < 1e-12);

    let mut vdp = VanDerPol::new(1.0).unwrap();
    let mut rec = Rec::default();
    let rep = Heun { dt: 1e-3 }.integrate(&mut vdp, 0.0, &[2.0, 0.0], 30.0, 0.1, &mut rec);
    assert_eq!(rep.stop, OdeStop::Completed);
    assert!(rec.events.len() >= 4);
    for w in rec.events.windows(2).skip(1) {
        let period = w[1].1 - w[0].1;
        assert!((period - 6.663_286_859_323_13).abs() < 1e-3, "{period}");
    }
    for (index, _, y) in &rec.events {
        assert_eq!(*index, 0);
        assert!(y[0].abs() < 1e-12 && y[1] > 0.0);
    }
    assert_eq!(rec.samples.len(), 301);
}

/// An observer break stops the user stepper at that sample; bad input is refused.
#[test]
fn a_user_stepper_gets_observer_stops_and_input_checks() {
    let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    let mut seen = 0;
    let mut obs = |_t: f64, _y: &[f64]| {
        seen += 1;
        if seen == 5 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let rep = Heun { dt: 0.01 }.integrate(&mut osc, 0.0, &[1.0, 0.0], 10.0, 0.1, &mut obs);
    assert_eq!(rep.stop, OdeStop::Observer);
    assert!((rep.t_reached - 0.4).abs() < 1e-14);
    let rep = Heun { dt: 0.01 }.integrate(&mut osc, 1.0, &[1.0, 0.0], 0.0, 0.1, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::InvalidInput);
    assert!(StepOutput::new(&osc, 0.0, 1.0, 0.0).is_err());
    assert!(StepOutput::new(&osc, f64::NAN, 1.0, 0.1).is_err());
}

/// The user's stepper in the work-precision suite: measured order 2.
#[test]
fn a_user_stepper_in_the_work_precision_suite() {
    let osc = HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0).unwrap();
    let problem = TestProblem::new(osc, 1.0, 3).unwrap();
    let mut methods: Vec<Box<dyn Method<TestProblem<HarmonicOscillator>>>> = Vec::new();
    for n in [200.0, 400.0, 800.0] {
        methods.push(Box::new(Ode::new(Heun { dt: 1.0 / n }, 1.0 / n).unwrap()));
    }
    let reference = Reference::new(
        Ode::dopri5(1e-12, 1e-15).unwrap(),
        Ode::dopri5(1e-13, 1e-16).unwrap(),
    );
    let opts = Options {
        repeats: 1,
        ..Options::default()
    };
    let suite = run_suite(&problem, &methods, &reference, &opts).unwrap();
    assert!(suite.reference.passed);
    let order = fitted_order(&suite.points("heun")).unwrap();
    assert!((order - 2.0).abs() < 0.1, "{order}");
}
