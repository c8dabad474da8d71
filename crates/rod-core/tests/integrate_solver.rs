//! The stepping solver (issue 12) and the methods behind it: the Van der Pol period from
//! non-terminal rising events; dense output against the closed form at the dense output's
//! order; the fitted order of the global error against rhs evaluations for every method; stop
//! time and breakpoints landed on exactly; terminal events rewound and restarted without
//! re-firing; directions; the one-call path and the stepping API are one implementation (same
//! steps, same bits); cancellation; validation of every option without panics.

#![allow(clippy::float_cmp)]

use rod_core::integrate::test_models::{
    BlowUp, FallingBody, HarmonicOscillator, Pendulum, TestModel, VanDerPol,
    VAN_DER_POL_PERIOD_MU_1,
};
use rod_core::integrate::work_precision::fitted_order;
use rod_core::integrate::{
    AdaptiveOptions, Bs3, Dop853, Dopri5, EventAction, EventDirection, NoObserver, Observer,
    OdeStepper, OdeStop, OdeSystem, Rk4, SolverMethod, StepOutcome, Tsit5,
};
use rod_core::RodError;
use std::cell::Cell;
use std::ops::ControlFlow;

/// Adaptive options that accept every step at h = dt (to measure a method's order).
fn fixed(dt: f64) -> AdaptiveOptions {
    AdaptiveOptions {
        rtol: 1e3,
        atol: 1e3,
        h_init: Some(dt),
        h_max: dt,
        ..AdaptiveOptions::default()
    }
}

fn err2(a: &[f64], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
}

/// Steps `solver` until the stop time; returns the events seen on the way.
fn run_to_stop<S: OdeSystem + ?Sized, M: SolverMethod>(
    s: &mut rod_core::integrate::Solver<'_, S, M>,
) -> Vec<rod_core::integrate::Event> {
    let mut events = Vec::new();
    loop {
        match s.step() {
            StepOutcome::Stepped { .. } | StepOutcome::Breakpoint { .. } => {}
            StepOutcome::StopTime { .. } => return events,
            StepOutcome::Event(e) => events.push(e),
            other => panic!("{other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Van der Pol period (non-terminal rising events)
// ---------------------------------------------------------------------------------------

/// Rising zero crossings of x on the mu = 1 limit cycle, located by Brent's method on the
/// dense output at rtol 1e-12: successive differences give the period to 1e-8.
fn van_der_pol_period<M: SolverMethod>(m: M) -> (Vec<f64>, usize) {
    let mut vdp = VanDerPol::new(1.0).unwrap();
    let mut s = m.solver(&mut vdp, 0.0, &[2.0, 0.0]).unwrap();
    s.set_stop_time(80.0).unwrap();
    let mut times = Vec::new();
    loop {
        match s.step() {
            StepOutcome::Event(e) => {
                assert_eq!(
                    (e.index, e.crossing, e.terminal),
                    (0, EventDirection::Rising, false)
                );
                assert!(
                    s.event_state()[0].abs() < 1e-12,
                    "x = {}",
                    s.event_state()[0]
                );
                assert!(s.event_state()[1] > 0.0);
                // The solver did not rewind: it stands at the end of the step.
                assert!(s.t() >= e.t);
                times.push(e.t);
            }
            StepOutcome::StopTime { .. } => break,
            StepOutcome::Stepped { .. } => {}
            other => panic!("{other:?}"),
        }
    }
    (times, s.stats().steps)
}

#[test]
fn van_der_pol_period_to_1e_8_from_non_terminal_events() {
    for (id, (times, steps)) in [
        (
            "dopri5",
            van_der_pol_period(Dopri5::new(1e-12, 1e-12).unwrap()),
        ),
        (
            "dop853",
            van_der_pol_period(Dop853::new(1e-12, 1e-12).unwrap()),
        ),
        (
            "tsit5",
            van_der_pol_period(Tsit5::new(1e-12, 1e-12).unwrap()),
        ),
    ] {
        assert!(times.len() >= 11, "{id}: {} crossings", times.len());
        // After three cycles the orbit is on the limit cycle to far below 1e-8.
        let periods: Vec<f64> = times.windows(2).skip(3).map(|w| w[1] - w[0]).collect();
        let worst = periods
            .iter()
            .map(|p| (p - VAN_DER_POL_PERIOD_MU_1).abs())
            .fold(0.0, f64::max);
        let last = periods.last().unwrap();
        println!(
            "{id}: Van der Pol period {last:.15} (reference {VAN_DER_POL_PERIOD_MU_1:.15}), \
             worst |dT| {worst:.2e} over {} periods, {steps} steps",
            periods.len()
        );
        assert!(worst < 1e-8, "{id}: period error {worst:e}");
    }
}

/// The one-call path reports the same non-terminal events (bit for bit) to
/// `Observer::event`, and its grid samples are those of the same system without events: the
/// events never touch the steps.
#[test]
fn one_call_non_terminal_events_reach_the_observer_and_leave_samples_untouched() {
    struct NoEvents(VanDerPol);
    impl OdeSystem for NoEvents {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.0.rhs(t, y, dy);
        }
    }
    #[derive(Default)]
    struct Rec {
        samples: Vec<(u64, [u64; 2])>,
        events: Vec<(usize, u64)>,
    }
    impl Observer for Rec {
        fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
            self.samples
                .push((t.to_bits(), [y[0].to_bits(), y[1].to_bits()]));
            ControlFlow::Continue(())
        }
        fn event(&mut self, index: usize, t: f64, y: &[f64]) -> ControlFlow<()> {
            assert!(y[0].abs() < 1e-9);
            self.events.push((index, t.to_bits()));
            ControlFlow::Continue(())
        }
    }
    let m = Dopri5::new(1e-10, 1e-12).unwrap();
    let mut with = Rec::default();
    let mut vdp = VanDerPol::new(1.0).unwrap();
    let a = m.integrate(&mut vdp, 0.0, &[2.0, 0.0], 40.0, 0.01, &mut with);
    let mut without = Rec::default();
    let b = m.integrate(
        &mut NoEvents(vdp),
        0.0,
        &[2.0, 0.0],
        40.0,
        0.01,
        &mut without,
    );
    assert_eq!(a.stop, OdeStop::Completed);
    assert_eq!(
        (a.steps, a.rejected, a.rhs_evals),
        (b.steps, b.rejected, b.rhs_evals)
    );
    assert_eq!(with.samples, without.samples);
    assert_eq!(with.samples.len(), 4001);
    // The stepping API finds the same roots.
    let mut s = m.solver(&mut vdp, 0.0, &[2.0, 0.0]).unwrap();
    s.set_stop_time(40.0).unwrap();
    let ev: Vec<(usize, u64)> = run_to_stop(&mut s)
        .iter()
        .map(|e| (e.index, e.t.to_bits()))
        .collect();
    assert!(ev.len() >= 5);
    assert_eq!(ev, with.events);
    // A Break from Observer::event stops the run at the event.
    let mut n = 0;
    struct StopAtSecond<'a>(&'a mut usize);
    impl Observer for StopAtSecond<'_> {
        fn observe(&mut self, _t: f64, _y: &[f64]) -> ControlFlow<()> {
            ControlFlow::Continue(())
        }
        fn event(&mut self, _i: usize, _t: f64, _y: &[f64]) -> ControlFlow<()> {
            *self.0 += 1;
            if *self.0 == 2 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
    }
    let r = m.integrate(
        &mut vdp,
        0.0,
        &[2.0, 0.0],
        40.0,
        0.01,
        &mut StopAtSecond(&mut n),
    );
    assert_eq!(r.stop, OdeStop::Observer);
    assert_eq!(r.t_reached.to_bits(), ev[1].1);
    assert!(r.y[0].abs() < 1e-9);
}

// ---------------------------------------------------------------------------------------
// Dense output and orders
// ---------------------------------------------------------------------------------------

/// The state at t from the model's initial state: the closed form for the oscillator, a
/// dop853 run at rtol 1e-14 landing exactly on t (set_stop_time) for the pendulum.
fn reference(model: &mut dyn TestModel, t: f64) -> [f64; 2] {
    if model.name() == "oscillator" {
        return model.exact(t).unwrap();
    }
    let y0 = model.initial_state();
    let mut s = Dop853::new(1e-14, 1e-16)
        .unwrap()
        .solver(model, 0.0, &y0)
        .unwrap();
    s.set_stop_time(t).unwrap();
    run_to_stop(&mut s);
    [s.state()[0], s.state()[1]]
}

/// One step of size h from the initial state; the largest error of `interpolate` at four
/// arbitrary interior times against the reference.
fn local_dense_error<M: SolverMethod>(m: M, model: &mut dyn TestModel, h: f64) -> f64 {
    let y0 = model.initial_state();
    let thetas = [0.13, 0.37, 0.61, 0.89];
    let refs: Vec<[f64; 2]> = thetas.iter().map(|th| reference(model, th * h)).collect();
    let mut s = m.solver(model, 0.0, &y0).unwrap();
    assert!(matches!(s.step(), StepOutcome::Stepped { .. }));
    let (a, b) = s.last_step();
    assert!((b - a - h).abs() <= 1e-15 * h.max(1.0));
    let mut y = [0.0; 2];
    let mut e = 0.0f64;
    for (th, r) in thetas.iter().zip(&refs) {
        s.interpolate(th * h, &mut y).unwrap();
        e = e.max(err2(&y, *r));
    }
    // At the step ends, the states themselves.
    s.interpolate(b, &mut y).unwrap();
    assert_eq!(y, [s.state()[0], s.state()[1]]);
    s.interpolate(a, &mut y).unwrap();
    assert!(err2(&y, [y0[0], y0[1]]) <= 1e-15);
    e
}

/// [`local_dense_error`] of method `id` at the fixed step h.
fn local_at(id: &str, h: f64, m: &mut dyn TestModel) -> f64 {
    match id {
        "dopri5" => local_dense_error(Dopri5::with_options(fixed(h)).unwrap(), m, h),
        "dop853" => local_dense_error(Dop853::with_options(fixed(h)).unwrap(), m, h),
        "tsit5" => local_dense_error(Tsit5::with_options(fixed(h)).unwrap(), m, h),
        "bs3" => local_dense_error(Bs3::with_options(fixed(h)).unwrap(), m, h),
        _ => local_dense_error(Rk4::new(h).unwrap(), m, h),
    }
}

fn models() -> Vec<Box<dyn TestModel>> {
    vec![
        Box::new(HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap()),
        Box::new(Pendulum::new(2.0, 1.2, 0.5).unwrap()),
    ]
}

/// `interpolate` at arbitrary times inside a step against the closed form (oscillator) and a
/// tight reference (pendulum): the local error of a continuous extension of order q is
/// O(h^(q+1)); the fitted slope over a step-halving sequence is within 0.3 of q + 1 for
/// dopri5 (q = 4), tsit5 (4), dop853 (7), bs3 (3, Hermite) and rk4 (3, Hermite).
#[test]
fn interpolate_has_the_dense_outputs_order() {
    for mut m in models() {
        let period = m.period();
        for (id, q, steps_per_period) in [
            ("dopri5", 4.0, [16.0, 32.0, 64.0, 128.0]),
            ("tsit5", 4.0, [32.0, 64.0, 128.0, 256.0]),
            ("dop853", 7.0, [8.0, 12.0, 16.0, 24.0]),
            ("bs3", 3.0, [16.0, 32.0, 64.0, 128.0]),
            ("rk4", 3.0, [64.0, 128.0, 256.0, 512.0]),
        ] {
            let pts: Vec<(f64, f64)> = steps_per_period
                .iter()
                .map(|n| {
                    let h = period / n;
                    (h, local_at(id, h, m.as_mut()))
                })
                .collect();
            let p = fitted_order(&pts).unwrap();
            println!(
                "{} {id}: dense-output local order {p:.3} (expected {}), errors {:?}",
                m.name(),
                q + 1.0,
                pts.iter().map(|x| x.1).collect::<Vec<_>>()
            );
            assert!((p - (q + 1.0)).abs() < 0.3, "{} {id}: {p}", m.name());
        }
    }
}

/// Max state error at the period multiples kT, k = 1..periods (each a breakpoint, so the
/// fixed steps land on it), and the rhs evaluations, of method `id` at step T/n.
fn global_error(id: &str, model: &mut dyn TestModel, n: f64, periods: usize) -> (f64, usize) {
    fn go<M: SolverMethod>(m: M, model: &mut dyn TestModel, periods: usize) -> (f64, usize) {
        let y0 = model.initial_state();
        let exact: Vec<[f64; 2]> = (1..=periods)
            .map(|k| model.exact(k as f64 * model.period()).unwrap())
            .collect();
        let t: Vec<f64> = (1..=periods).map(|k| k as f64 * model.period()).collect();
        let mut s = m.solver(model, 0.0, &y0).unwrap();
        s.add_tstops(&t).unwrap();
        s.set_stop_time(t[periods - 1]).unwrap();
        let (mut k, mut e) = (0, 0.0f64);
        loop {
            match s.step() {
                StepOutcome::Breakpoint { t: tb } | StepOutcome::StopTime { t: tb } => {
                    assert_eq!(tb, t[k]);
                    e = e.max(err2(s.state(), exact[k]));
                    k += 1;
                    if k == periods {
                        return (e, s.stats().rhs_evals);
                    }
                }
                StepOutcome::Stepped { .. } => {}
                other => panic!("{other:?}"),
            }
        }
    }
    let dt = model.period() / n;
    match id {
        "dopri5" => go(Dopri5::with_options(fixed(dt)).unwrap(), model, periods),
        "dop853" => go(Dop853::with_options(fixed(dt)).unwrap(), model, periods),
        "tsit5" => go(Tsit5::with_options(fixed(dt)).unwrap(), model, periods),
        "bs3" => go(Bs3::with_options(fixed(dt)).unwrap(), model, periods),
        _ => go(Rk4::new(dt).unwrap(), model, periods),
    }
}

/// The fitted order of the global error against the rhs evaluations (slope of log error vs
/// log evaluations, fixed steps T/n) is within 0.3 of the nominal order of every method on
/// both closed-form models. Windows: where the error is asymptotic and above round-off
/// (dop853 on the pendulum is pre-asymptotic to T/20 and reaches round-off at T/50).
#[test]
fn global_error_order_against_rhs_evaluations() {
    for mut m in models() {
        let pend = m.name() == "pendulum";
        let cases: [(&str, f64, usize, Vec<f64>); 5] = [
            ("dopri5", 5.0, 10, vec![40.0, 56.0, 80.0, 113.0, 160.0]),
            ("tsit5", 5.0, 10, vec![80.0, 113.0, 160.0, 226.0, 320.0]),
            (
                "dop853",
                8.0,
                2,
                if pend {
                    vec![24.0, 28.0, 32.0, 40.0, 48.0]
                } else {
                    vec![16.0, 20.0, 24.0, 28.0, 32.0]
                },
            ),
            ("bs3", 3.0, 10, vec![100.0, 140.0, 200.0, 280.0, 400.0]),
            ("rk4", 4.0, 10, vec![160.0, 226.0, 320.0, 452.0, 640.0]),
        ];
        for (id, order, periods, ns) in cases {
            let pts: Vec<(f64, f64)> = ns
                .iter()
                .map(|&n| {
                    let (e, evals) = global_error(id, m.as_mut(), n, periods);
                    (evals as f64, e)
                })
                .collect();
            let p = -fitted_order(&pts).unwrap();
            println!(
                "{} {id}: order of the global error vs rhs evaluations {p:.3} (nominal \
                 {order}), {periods} periods, points {pts:?}",
                m.name()
            );
            assert!((p - order).abs() < 0.3, "{} {id}: {p}", m.name());
        }
    }
}

// ---------------------------------------------------------------------------------------
// Stop time, breakpoints, interpolation range
// ---------------------------------------------------------------------------------------

#[test]
fn stop_time_is_landed_on_exactly_and_stepping_goes_on() {
    fn check<M: SolverMethod>(m: M) {
        let mut osc = HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap();
        let mut s = m.solver(&mut osc, 0.25, &[1.0, 0.4]).unwrap();
        let stop = 1.234_567_890_123;
        s.set_stop_time(stop).unwrap();
        run_to_stop(&mut s);
        assert_eq!(s.t().to_bits(), stop.to_bits(), "{}", s.method().id());
        assert_eq!(s.stop_time(), None);
        // Past the stop time the solver keeps stepping.
        match s.step() {
            StepOutcome::Stepped { t } => assert!(t > stop),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            s.set_stop_time(stop),
            Err(RodError::OutOfRange {
                field: "stop_time",
                ..
            })
        ));
        assert!(matches!(
            s.set_stop_time(f64::NAN),
            Err(RodError::NotFinite { .. })
        ));
        // A stop time equal to the current time is reported at once, without a step.
        let (t, steps) = (s.t(), s.stats().steps);
        s.set_stop_time(t).unwrap();
        assert_eq!(s.step(), StepOutcome::StopTime { t });
        assert_eq!(s.stats().steps, steps);
    }
    check(Dopri5::default());
    check(Dop853::default());
    check(Tsit5::default());
    check(Bs3::default());
    check(Rk4::new(0.07).unwrap());
}

/// y' = [max(0, t - tb), 1]: a kink of the right-hand side at the known time tb. With tb as
/// a breakpoint, no step straddles it, one ends on it exactly, and since the solution is a
/// polynomial of degree 2 on each side, every method reproduces y(t) = (t - tb)^2 / 2 to
/// round-off; without it, a step across the kink errs.
struct Kink {
    tb: f64,
    steps: Vec<(f64, f64)>,
}

impl OdeSystem for Kink {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = (t - self.tb).max(0.0);
        dy[1] = 1.0;
    }
}

#[test]
fn breakpoints_are_step_boundaries() {
    fn check<M: SolverMethod>(m: M) -> (f64, f64) {
        let tb = 0.712_345;
        let mut errs = [0.0; 2];
        for (i, with) in [true, false].into_iter().enumerate() {
            let mut sys = Kink { tb, steps: vec![] };
            let mut s = m.clone().solver(&mut sys, 0.0, &[0.0, 0.0]).unwrap();
            if with {
                s.add_tstops(&[tb, -1.0, tb, 1.5]).unwrap(); // the past and duplicates drop
                assert_eq!(s.tstops(), &[tb, 1.5]);
            }
            s.set_stop_time(2.0).unwrap();
            let mut hit = false;
            let mut spans = Vec::new();
            loop {
                let o = s.step();
                spans.push(s.last_step());
                match o {
                    StepOutcome::Breakpoint { t } => {
                        assert!(with);
                        hit |= t.to_bits() == tb.to_bits();
                    }
                    StepOutcome::StopTime { .. } => break,
                    StepOutcome::Stepped { .. } => {}
                    other => panic!("{other:?}"),
                }
            }
            let y = s.state().to_vec();
            drop(s);
            sys.steps = spans;
            if with {
                assert!(hit, "{}: no step ended on the breakpoint", m.id());
                for &(a, b) in &sys.steps {
                    assert!(!(a < tb && tb < b), "{}: step [{a}, {b}] straddles", m.id());
                    assert!(!(a < 1.5 && 1.5 < b));
                }
            }
            errs[i] = (y[0] - 0.5 * (2.0 - tb) * (2.0 - tb)).abs();
            assert!((y[1] - 2.0).abs() < 1e-14);
        }
        (errs[0], errs[1])
    }
    for (id, (with, without)) in [
        ("dopri5", check(Dopri5::new(1e-6, 1e-9).unwrap())),
        ("dop853", check(Dop853::new(1e-6, 1e-9).unwrap())),
        ("tsit5", check(Tsit5::new(1e-6, 1e-9).unwrap())),
        ("bs3", check(Bs3::new(1e-6, 1e-9).unwrap())),
        ("rk4", check(Rk4::new(0.1).unwrap())),
    ] {
        println!("{id}: kink error with breakpoint {with:e}, without {without:e}");
        assert!(with < 1e-13, "{id}: {with:e}");
        assert!(without > 10.0 * with, "{id}: {without:e} vs {with:e}");
    }
    // rk4 keeps its grid t0 + k dt after a breakpoint between grid points.
    let mut sys = Kink {
        tb: 0.25,
        steps: vec![],
    };
    let mut s = Rk4::new(0.1)
        .unwrap()
        .solver(&mut sys, 0.0, &[0.0, 0.0])
        .unwrap();
    s.add_tstops(&[0.25]).unwrap();
    s.set_stop_time(0.6).unwrap();
    let mut ends = Vec::new();
    loop {
        let o = s.step();
        ends.push(s.t());
        if matches!(o, StepOutcome::StopTime { .. }) {
            break;
        }
    }
    // Grid times 0 + k 0.1, the breakpoint, and the stop time itself at the end.
    let grid = [0.1, 0.2, 0.25, 3.0 * 0.1, 4.0 * 0.1, 5.0 * 0.1, 0.6];
    assert_eq!(ends, grid);
}

#[test]
fn interpolate_outside_the_last_step_is_an_error() {
    let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    let mut s = Dopri5::default()
        .solver(&mut osc, 0.0, &[1.0, 0.0])
        .unwrap();
    let mut y = [0.0; 2];
    // Before the first step: only t0 itself.
    s.interpolate(0.0, &mut y).unwrap();
    assert_eq!(y, [1.0, 0.0]);
    assert!(s.interpolate(1e-9, &mut y).is_err());
    s.step();
    s.step();
    let (a, b) = s.last_step();
    assert!(a > 0.0 && b > a);
    s.interpolate(0.5 * (a + b), &mut y).unwrap();
    for t in [a - 1e-12, b + 1e-12, f64::NAN, 0.0] {
        assert!(
            matches!(
                s.interpolate(t, &mut y),
                Err(RodError::OutOfRange { field: "t", .. })
            ),
            "{t}"
        );
    }
    assert!(matches!(
        s.interpolate(a, &mut [0.0; 3]),
        Err(RodError::BadInput { field: "y", .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Events: terminal rewind and restart, directions
// ---------------------------------------------------------------------------------------

/// The oscillator q = cos(omega t) with one event g = q of a given direction and action.
struct OscEvent {
    osc: HarmonicOscillator,
    dir: EventDirection,
    action: EventAction,
}

impl OdeSystem for OscEvent {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.osc.rhs(t, y, dy);
    }
    fn n_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn event_direction(&self, _k: usize) -> EventDirection {
        self.dir
    }
    fn event_action(&self, _k: usize) -> EventAction {
        self.action
    }
}

/// A terminal falling event at q = 0 (roots pi/(2 omega) + 2 pi k/omega, four before t = 20):
/// the solver rewinds to the root (t, state, interpolation range), the next step restarts from
/// there with one fresh rhs and does not fire the same root again; the next event is one
/// period later.
#[test]
fn terminal_event_rewinds_and_restarts_without_refiring() {
    fn check<M: SolverMethod>(m: M, tol: f64) {
        let omega = 1.3;
        let mut sys = OscEvent {
            osc: HarmonicOscillator::new(omega, 1.0, 0.0).unwrap(),
            dir: EventDirection::Falling,
            action: EventAction::Terminal,
        };
        let id = m.id();
        let mut s = m.solver(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        s.set_stop_time(20.0).unwrap();
        let period = std::f64::consts::TAU / omega;
        let mut roots = Vec::new();
        loop {
            match s.step() {
                StepOutcome::Event(e) => {
                    assert!(e.terminal && e.crossing == EventDirection::Falling);
                    assert_eq!(s.t(), e.t);
                    assert!(s.state()[0].abs() < tol, "{id}: q = {}", s.state()[0]);
                    assert_eq!(s.state(), s.event_state());
                    let (a, b) = s.last_step();
                    assert_eq!(b, e.t);
                    let mut y = [0.0; 2];
                    assert!(s.interpolate(0.5 * (a + b), &mut y).is_ok());
                    assert!(s.interpolate(b + 1e-9, &mut y).is_err());
                    roots.push(e.t);
                    // The restart costs one rhs evaluation beyond the step itself.
                    let before = s.stats();
                    let o = s.step();
                    assert!(!matches!(o, StepOutcome::Event(_)), "{id}: re-fired: {o:?}");
                    let after = s.stats();
                    assert!(after.steps == before.steps + 1);
                    assert!(s.last_step().0 == e.t, "{id}: restarted from the root");
                }
                StepOutcome::StopTime { .. } => break,
                StepOutcome::Stepped { .. } => {}
                other => panic!("{other:?}"),
            }
        }
        let first = std::f64::consts::FRAC_PI_2 / omega;
        assert_eq!(roots.len(), 4, "{id}: {roots:?}");
        for (k, r) in roots.iter().enumerate() {
            let exact = first + k as f64 * period;
            assert!((r - exact).abs() < tol, "{id}: root {k} {r} vs {exact}");
        }
    }
    check(Dopri5::new(1e-10, 1e-12).unwrap(), 1e-8);
    check(Dop853::new(1e-10, 1e-12).unwrap(), 1e-8);
    check(Tsit5::new(1e-10, 1e-12).unwrap(), 1e-8);
    check(Bs3::new(1e-8, 1e-10).unwrap(), 1e-5);
    check(Rk4::new(0.01).unwrap(), 1e-7);
}

/// Directions: with `Either`, every zero of q = cos(omega t) fires (non-terminal), falling
/// and rising in turn; `Rising` and `Falling` take every other one.
#[test]
fn event_directions() {
    let omega = 2.0;
    for (dir, expect) in [
        (EventDirection::Either, 6usize),
        (EventDirection::Falling, 3),
        (EventDirection::Rising, 3),
    ] {
        let mut sys = OscEvent {
            osc: HarmonicOscillator::new(omega, 1.0, 0.0).unwrap(),
            dir,
            action: EventAction::NonTerminal,
        };
        let mut s = Dop853::new(1e-10, 1e-12)
            .unwrap()
            .solver(&mut sys, 0.0, &[1.0, 0.0])
            .unwrap();
        s.set_stop_time(3.0 * std::f64::consts::PI / omega * 2.0 - 0.1)
            .unwrap();
        let ev = run_to_stop(&mut s);
        assert_eq!(ev.len(), expect, "{dir:?}: {ev:?}");
        for e in &ev {
            // Zeros at (k + 1/2) pi / omega: even k falling, odd k rising.
            let k = (e.t * omega / std::f64::consts::PI - 0.5).round();
            assert!((e.t - (k + 0.5) * std::f64::consts::PI / omega).abs() < 1e-9);
            let falling = k as i64 % 2 == 0;
            assert_eq!(e.crossing == EventDirection::Falling, falling, "{e:?}");
            if dir != EventDirection::Either {
                assert_eq!(e.crossing, dir);
            }
        }
    }
}

/// Several non-terminal events in one step come out in time order, then the step; a
/// terminal one after them cuts the step.
#[test]
fn several_events_in_one_step_come_out_in_time_order() {
    struct Levels;
    impl OdeSystem for Levels {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
            dy[0] = 1.0;
        }
        fn n_events(&self) -> usize {
            3
        }
        fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
            // Rising through 0.3 and 0.1, then a terminal one at 0.5.
            g[0] = y[0] - 0.3;
            g[1] = y[0] - 0.1;
            g[2] = 0.5 - y[0];
        }
        fn event_direction(&self, k: usize) -> EventDirection {
            if k == 2 {
                EventDirection::Falling
            } else {
                EventDirection::Rising
            }
        }
        fn event_action(&self, k: usize) -> EventAction {
            if k == 2 {
                EventAction::Terminal
            } else {
                EventAction::NonTerminal
            }
        }
    }
    let mut sys = Levels;
    let mut s = Rk4::new(1.0)
        .unwrap()
        .solver(&mut sys, 0.0, &[0.0])
        .unwrap();
    s.set_stop_time(2.0).unwrap();
    let mut seen = Vec::new();
    for _ in 0..3 {
        match s.step() {
            StepOutcome::Event(e) => seen.push((e.index, e.t, e.terminal)),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(seen.iter().map(|x| x.0).collect::<Vec<_>>(), [1, 0, 2]);
    for ((_, t, _), want) in seen.iter().zip([0.1, 0.3, 0.5]) {
        assert!((t - want).abs() < 1e-14);
    }
    assert!(seen[2].2);
    assert!((s.t() - 0.5).abs() < 1e-14 && (s.state()[0] - 0.5).abs() < 1e-14);
    // After the restart: on to the stop time with no further event.
    let ev = run_to_stop(&mut s);
    assert!(ev.is_empty(), "{ev:?}");
    assert_eq!(s.t(), 2.0);
}

// ---------------------------------------------------------------------------------------
// One implementation: stepping API == one-call path
// ---------------------------------------------------------------------------------------

/// Stepping a solver to the stop time gives the same steps, counts and final bits as the
/// one-call `integrate` of the same method.
#[test]
fn stepping_and_one_call_are_the_same_computation() {
    fn check<M: SolverMethod>(m: M) {
        let mut p = Pendulum::new(2.0, 1.2, 0.5).unwrap();
        let y0 = p.initial_state();
        let t_end = 5.0 * p.period();
        let rep = m.integrate(&mut p, 0.0, &y0, t_end, f64::INFINITY, &mut NoObserver);
        assert_eq!(rep.stop, OdeStop::Completed);
        // Samples never change the steps (dop853 pays 3 more rhs per sampled step).
        let sampled = m.integrate(&mut p, 0.0, &y0, t_end, 0.05, &mut NoObserver);
        assert_eq!((sampled.steps, sampled.rejected), (rep.steps, rep.rejected));
        assert_eq!(sampled.y, rep.y);
        let mut s = m.clone().solver(&mut p, 0.0, &y0).unwrap();
        s.set_stop_time(t_end).unwrap();
        run_to_stop(&mut s);
        let st = s.stats();
        assert_eq!(
            (st.steps, st.rejected, st.rhs_evals),
            (rep.steps, rep.rejected, rep.rhs_evals),
            "{}",
            m.id()
        );
        assert_eq!(s.t().to_bits(), rep.t_reached.to_bits());
        assert_eq!(s.state(), &rep.y[..]);
    }
    check(Dopri5::new(1e-8, 1e-11).unwrap());
    check(Dop853::new(1e-8, 1e-11).unwrap());
    check(Tsit5::new(1e-8, 1e-11).unwrap());
    check(Bs3::new(1e-6, 1e-9).unwrap());
    check(Rk4::new(0.01).unwrap());
}

// ---------------------------------------------------------------------------------------
// Stops of the new methods, cancellation, validation
// ---------------------------------------------------------------------------------------

/// A right-hand side that turns NaN after t = 0.5.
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
fn stops_of_every_adaptive_method() {
    fn check<M: SolverMethod>(m: M, budget: M) {
        let id = m.id();
        let r = m.integrate(&mut BlowUp, 0.0, &[1.0], 2.0, 0.25, &mut NoObserver);
        assert!(
            matches!(r.stop, OdeStop::StepSizeFloor { .. }),
            "{id}: {r:?}"
        );
        assert!((r.t_reached - 1.0).abs() < 1e-5, "{id}: {}", r.t_reached);
        let r = m.integrate(&mut NanAfter, 0.0, &[0.0], 1.0, 0.1, &mut NoObserver);
        assert_eq!(r.stop, OdeStop::NonFinite, "{id}");
        assert!(r.t_reached <= 0.5 && r.t_reached > 0.5 - 1e-9, "{id}");
        let mut osc = HarmonicOscillator::new(1.3, 1.0, 0.0).unwrap();
        let r = budget.integrate(&mut osc, 0.0, &[1.0, 0.0], 1e3, 1.0, &mut NoObserver);
        assert_eq!(r.stop, OdeStop::MaxSteps, "{id}");
        assert_eq!(r.steps + r.rejected, 10);
        // Falling body: the terminal event, located to 1e-10 s.
        let mut body = FallingBody::new(9.81).unwrap();
        let r = m.integrate(&mut body, 0.0, &[2.0, 3.0], 10.0, 0.05, &mut NoObserver);
        match r.stop {
            OdeStop::Event { index: 0, t } => {
                assert!((t - body.impact_time(2.0, 3.0)).abs() < 1e-10, "{id}: {t}")
            }
            other => panic!("{id}: {other:?}"),
        }
        // A failure is sticky for the stepping API.
        let mut nan = NanAfter;
        let mut s = budget.solver(&mut nan, 0.45, &[0.0]).unwrap();
        let mut last = StepOutcome::Stepped { t: 0.0 };
        for _ in 0..40 {
            last = s.step();
            if matches!(last, StepOutcome::Failed(_)) {
                break;
            }
        }
        assert!(matches!(last, StepOutcome::Failed(_)), "{id}: {last:?}");
        assert_eq!(s.step(), last);
    }
    let opts = AdaptiveOptions {
        max_steps: 10,
        ..AdaptiveOptions::default()
    };
    check(
        Dopri5::new(1e-8, 1e-10).unwrap(),
        Dopri5::with_options(opts).unwrap(),
    );
    check(
        Dop853::new(1e-8, 1e-10).unwrap(),
        Dop853::with_options(opts).unwrap(),
    );
    check(
        Tsit5::new(1e-8, 1e-10).unwrap(),
        Tsit5::with_options(opts).unwrap(),
    );
    check(
        Bs3::new(1e-8, 1e-10).unwrap(),
        Bs3::with_options(opts).unwrap(),
    );
}

/// A system that asks to stop once it has seen `limit` rhs calls.
struct Cancelled {
    osc: HarmonicOscillator,
    calls: Cell<usize>,
    limit: usize,
}

impl OdeSystem for Cancelled {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls.set(self.calls.get() + 1);
        self.osc.rhs(t, y, dy);
    }
    fn interrupted(&self) -> bool {
        self.calls.get() >= self.limit
    }
}

/// `OdeSystem::interrupted` is polled once per step by every method: the one-call path stops
/// with `Interrupted` at the last accepted state (delivered as the final sample); the solver
/// reports `Failed(Interrupted)` and goes on once the flag is down.
#[test]
fn interrupted_stops_every_method() {
    fn check<M: SolverMethod>(m: M) {
        let id = m.id();
        let mut sys = Cancelled {
            osc: HarmonicOscillator::new(1.3, 1.0, 0.0).unwrap(),
            calls: Cell::new(0),
            limit: 200,
        };
        let mut last = (0.0, vec![]);
        let mut obs = |t: f64, y: &[f64]| {
            last = (t, y.to_vec());
            ControlFlow::Continue(())
        };
        let r = m.integrate(&mut sys, 0.0, &[1.0, 0.0], 1e3, 0.01, &mut obs);
        assert_eq!(r.stop, OdeStop::Interrupted, "{id}");
        assert!(r.t_reached > 0.0 && r.t_reached < 1e3);
        assert_eq!(last.0.to_bits(), r.t_reached.to_bits());
        assert_eq!(last.1, r.y);
        // The poll comes before the step: at most one step's worth of calls past the limit.
        assert!(sys.calls.get() <= 200 + 16, "{id}: {}", sys.calls.get());
        sys.calls.set(0);
        let mut s = m.solver(&mut sys, 0.0, &[1.0, 0.0]).unwrap();
        s.set_stop_time(100.0).unwrap();
        let mut interrupted = 0;
        loop {
            match s.step() {
                StepOutcome::Failed(OdeStop::Interrupted) => {
                    interrupted += 1;
                    s.system_mut().limit = usize::MAX;
                }
                StepOutcome::StopTime { .. } => break,
                StepOutcome::Stepped { .. } => {}
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(interrupted, 1, "{id}");
        assert_eq!(s.t(), 100.0);
    }
    check(Dopri5::default());
    check(Dop853::default());
    check(Tsit5::default());
    check(Bs3::default());
    check(Rk4::new(0.01).unwrap());
}

#[test]
fn every_option_is_validated_with_its_field_and_value() {
    for r in [
        Dopri5::new(0.0, 1e-9).map(|_| ()),
        Dop853::new(0.0, 1e-9).map(|_| ()),
        Tsit5::new(f64::NAN, 1e-9).map(|_| ()),
        Bs3::new(-1.0, 1e-9).map(|_| ()),
    ] {
        match r {
            Err(RodError::NotPositive { field: "rtol", .. })
            | Err(RodError::NotFinite { field: "rtol", .. }) => {}
            other => panic!("{other:?}"),
        }
    }
    assert!(matches!(
        Dop853::new(1e-6, -1.0),
        Err(RodError::Negative { field: "atol", value }) if value == -1.0
    ));
    assert!(matches!(
        Tsit5::new(1e-16, 0.0),
        Err(RodError::OutOfRange { field: "rtol", .. })
    ));
    let bad = [
        (
            AdaptiveOptions {
                h_init: Some(0.0),
                ..Default::default()
            },
            "h_init",
        ),
        (
            AdaptiveOptions {
                h_min: f64::NAN,
                ..Default::default()
            },
            "h_min",
        ),
        (
            AdaptiveOptions {
                h_min: 1.0,
                h_max: 0.5,
                ..Default::default()
            },
            "h_max",
        ),
        (
            AdaptiveOptions {
                h_max: f64::NAN,
                ..Default::default()
            },
            "h_max",
        ),
        (
            AdaptiveOptions {
                max_steps: 0,
                ..Default::default()
            },
            "max_steps",
        ),
    ];
    for (o, field) in bad {
        let e = Bs3::with_options(o).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(field), "{msg}");
        assert!(Dop853::with_options(o).is_err() && Tsit5::with_options(o).is_err());
        // Through the one-call path: refused, no panic, no sample.
        let mut n = 0;
        let mut obs = |_t: f64, _y: &[f64]| {
            n += 1;
            ControlFlow::Continue(())
        };
        let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let r = Tsit5 { opts: o }.integrate(&mut osc, 0.0, &[1.0, 0.0], 1.0, 0.1, &mut obs);
        assert_eq!(r.stop, OdeStop::InvalidInput);
        assert_eq!(n, 0);
        assert!(Dop853 { opts: o }
            .solver(&mut osc, 0.0, &[1.0, 0.0])
            .is_err());
    }
    assert!(matches!(
        Rk4::new(f64::INFINITY),
        Err(RodError::NotFinite { field: "dt", .. })
    ));
    let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    assert!(Rk4 { dt: -1.0 }.solver(&mut osc, 0.0, &[1.0, 0.0]).is_err());
    // The solver's own inputs.
    let e = Dopri5::default()
        .solver(&mut osc, 0.0, &[1.0])
        .err()
        .unwrap();
    assert!(matches!(e, RodError::BadInput { field: "y0", .. }), "{e}");
    let e = Dopri5::default()
        .solver(&mut osc, 0.0, &[1.0, f64::NAN])
        .err()
        .unwrap();
    assert!(matches!(e, RodError::BadInput { field: "y0", .. }), "{e}");
    let e = Dopri5::default()
        .solver(&mut osc, f64::INFINITY, &[1.0, 0.0])
        .err()
        .unwrap();
    assert!(matches!(e, RodError::NotFinite { field: "t0", .. }), "{e}");
    let mut s = Dopri5::default()
        .solver(&mut osc, 0.0, &[1.0, 0.0])
        .unwrap();
    assert!(matches!(
        s.add_tstops(&[1.0, f64::NAN]),
        Err(RodError::NotFinite { field: "tstop", .. })
    ));
    assert!(s.tstops().is_empty(), "a refused call adds nothing");
}

/// The user-facing rhs-evaluation accounting of the new methods: dop853 costs 12 per accepted
/// step and 11 per rejected one (+1 initial, +1 initial-step guess), plus 3 for each step whose
/// dense output was used; tsit5 6 per attempt, bs3 3 per attempt (FSAL).
#[test]
fn rhs_evaluations_are_counted_exactly() {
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
    let fresh = || Counted {
        osc: HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap(),
        calls: 0,
    };
    let mut sys = fresh();
    let r = Dop853::new(1e-8, 1e-10).unwrap().integrate(
        &mut sys,
        0.0,
        &[1.0, 0.4],
        30.0,
        f64::INFINITY,
        &mut NoObserver,
    );
    assert_eq!(r.rhs_evals, sys.calls);
    assert_eq!(r.rhs_evals, 2 + 12 * r.steps + 11 * r.rejected);
    // With samples in every step: 3 more per step.
    let mut sys = fresh();
    let dense = Dop853::new(1e-8, 1e-10).unwrap().integrate(
        &mut sys,
        0.0,
        &[1.0, 0.4],
        30.0,
        1e-3,
        &mut NoObserver,
    );
    assert_eq!(dense.rhs_evals, sys.calls);
    assert_eq!((dense.steps, dense.rejected), (r.steps, r.rejected));
    assert_eq!(dense.rhs_evals, r.rhs_evals + 3 * r.steps);
    assert_eq!(dense.y, r.y);
    for (id, per_attempt) in [("tsit5", 6), ("bs3", 3)] {
        let mut sys = fresh();
        let r = if id == "tsit5" {
            Tsit5::new(1e-8, 1e-10).unwrap().integrate(
                &mut sys,
                0.0,
                &[1.0, 0.4],
                30.0,
                0.01,
                &mut NoObserver,
            )
        } else {
            Bs3::new(1e-6, 1e-9).unwrap().integrate(
                &mut sys,
                0.0,
                &[1.0, 0.4],
                30.0,
                0.01,
                &mut NoObserver,
            )
        };
        assert_eq!(r.rhs_evals, sys.calls);
        assert_eq!(
            r.rhs_evals,
            2 + per_attempt * (r.steps + r.rejected),
            "{id}"
        );
    }
}
