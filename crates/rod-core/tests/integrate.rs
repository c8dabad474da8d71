//! Integrators on the closed-form test models: one generic harness runs every stepper on every
//! model it suits; empirical orders of convergence; bounded energy error of the symplectic
//! schemes; the damped oscillator's exact kick and its dissipated-energy booking.

use rod_core::integrate::test_models::{DampedOscillator, HarmonicOscillator, Pendulum, TestModel};
use rod_core::integrate::{
    advance_split, phi1, Dopri5, Dopri5Options, NoObserver, OdeStepper, OdeStop, Rk4, SplitStepper,
    SplitSystem, Splitting, PEFRL, POSITION_VERLET,
};
use rod_core::quadrature::CompositeGauss;
use std::ops::ControlFlow;

/// A stepper of either family, as the work-precision harness of issue 7 enumerates them.
#[derive(Debug, Clone, Copy)]
enum Stepper {
    /// A splitting scheme with its step dt [s].
    Split(Splitting, f64),
    Rk4(Rk4),
    Dopri5(Dopri5),
}

impl Stepper {
    fn id(&self) -> &'static str {
        match self {
            Stepper::Split(s, _) => s.id(),
            Stepper::Rk4(s) => s.id(),
            Stepper::Dopri5(s) => s.id(),
        }
    }
}

/// Result of one harness run.
#[derive(Debug, Clone, Copy)]
struct Run {
    y: [f64; 2],
    rhs_evals: usize,
    steps: usize,
}

/// Dopri5 run as a fixed-step method (tolerances so loose that every step is accepted, and
/// h_init = h_max = dt), to measure the order of its fifth-order solution.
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

/// The generic harness: integrates `model` from its initial state over [0, t_end] with
/// `stepper` and returns the final state and the cost.
fn run(stepper: Stepper, model: &mut dyn TestModel, t_end: f64) -> Run {
    model.reset();
    match stepper {
        Stepper::Split(s, dt) => {
            let r = advance_split(&s, model, 0.0, t_end, dt).unwrap();
            Run {
                y: model.state(),
                rhs_evals: r.kicks,
                steps: r.steps,
            }
        }
        Stepper::Rk4(s) => ode_run(&s, model, t_end),
        Stepper::Dopri5(s) => ode_run(&s, model, t_end),
    }
}

fn ode_run<St: OdeStepper>(s: &St, model: &mut dyn TestModel, t_end: f64) -> Run {
    let y0 = model.initial_state();
    let rep = s.integrate(model, 0.0, &y0, t_end, f64::INFINITY, &mut NoObserver);
    assert_eq!(rep.stop, OdeStop::Completed, "{}", s.id());
    Run {
        y: [rep.y[0], rep.y[1]],
        rhs_evals: rep.rhs_evals,
        steps: rep.steps,
    }
}

/// Runs a split stepper with step dt through the harness.
fn run_split(s: Splitting, dt: f64, model: &mut dyn TestModel, t_end: f64) -> Run {
    run(Stepper::Split(s, dt), model, t_end)
}

fn err(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
}

fn models() -> Vec<Box<dyn TestModel>> {
    vec![
        Box::new(HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap()),
        Box::new(DampedOscillator::new(1.3, 0.3, 1.0, 0.4).unwrap()),
        Box::new(Pendulum::new(2.0, 1.2, 0.5).unwrap()),
    ]
}

/// A stepper with setting "step dt" (dopri5: fixed-step mode).
fn with_dt(id: &str, dt: f64) -> Stepper {
    match id {
        "position-verlet" => Stepper::Split(POSITION_VERLET, dt),
        "pefrl" => Stepper::Split(PEFRL, dt),
        "rk4" => Stepper::Rk4(Rk4::new(dt).unwrap()),
        "dopri5" => Stepper::Dopri5(dopri5_fixed(dt)),
        _ => unreachable!(),
    }
}

/// Every stepper on every model (all are separable and first-order): after two periods, the
/// state matches the closed form to the accuracy the stepper's order promises at dt = T/200,
/// and the cost is what the stepper says (kicks or rhs evaluations per step).
#[test]
fn every_stepper_on_every_model() {
    for mut m in models() {
        let t = 2.0 * m.period();
        let exact = m.exact(t).unwrap();
        let dt = m.period() / 200.0;
        for (id, order, per_step) in [
            ("position-verlet", 2, 1),
            ("pefrl", 4, 4),
            ("rk4", 4, 4),
            ("dopri5", 5, 6),
        ] {
            let s = with_dt(id, dt);
            let r = run(s, m.as_mut(), t);
            let e = err(r.y, exact);
            // Smoke bound: global error ~ C (omega dt)^p with omega dt = 2 pi / 200 and C <= 100
            // (the order tests below are the sharp check).
            let bound = 100.0 * (2.0 * std::f64::consts::PI / 200.0_f64).powi(order);
            assert!(
                e < bound,
                "{} on {}: error {e:e} >= {bound:e}",
                s.id(),
                m.name()
            );
            assert_eq!(r.steps, 400, "{} on {}", s.id(), m.name());
            let expected_evals = match id {
                "rk4" => 4 * 400 + 1,
                "dopri5" => 6 * 400 + 1,
                _ => per_step * 400,
            };
            assert_eq!(r.rhs_evals, expected_evals, "{} on {}", s.id(), m.name());
        }
    }
}

/// Halving dt: log2 of the error ratio lies within 0.2 of the classical order, on every model,
/// for position Verlet (2), PEFRL (4), RK4 (4) and the fifth-order solution of dopri5 (5).
#[test]
fn empirical_orders_of_convergence() {
    for mut m in models() {
        let t = 2.0 * m.period();
        let exact = m.exact(t).unwrap();
        for (id, order, n) in [
            ("position-verlet", 2.0, 200.0),
            ("pefrl", 4.0, 40.0),
            ("rk4", 4.0, 100.0),
            ("dopri5", 5.0, 80.0),
        ] {
            let dt = m.period() / n;
            let e1 = err(run(with_dt(id, dt), m.as_mut(), t).y, exact);
            let e2 = err(run(with_dt(id, dt / 2.0), m.as_mut(), t).y, exact);
            let p = (e1 / e2).log2();
            eprintln!("{id} on {}: order {p:.3} ({e1:e} -> {e2:e})", m.name());
            assert!(
                (p - order).abs() < 0.2,
                "{id} on {}: observed order {p:.3} (errors {e1:e}, {e2:e}), expected {order}",
                m.name()
            );
        }
    }
}

/// Adaptive dopri5: the global error decreases as the tolerance is tightened, by at least a
/// factor 10 per factor 100 in rtol, and stays within 1000 rtol over ten periods.
#[test]
fn dopri5_error_decreases_with_tolerance() {
    for mut m in models() {
        let t = 10.0 * m.period();
        let exact = m.exact(t).unwrap();
        let mut prev = f64::INFINITY;
        for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let s = Dopri5::new(rtol, rtol * 1e-3).unwrap();
            let r = run(Stepper::Dopri5(s), m.as_mut(), t);
            let e = err(r.y, exact);
            assert!(e < 1e3 * rtol, "{}: rtol {rtol:e} error {e:e}", m.name());
            assert!(
                e < prev / 10.0,
                "{}: rtol {rtol:e} error {e:e} prev {prev:e}",
                m.name()
            );
            prev = e;
        }
    }
}

/// Max |E - E0| over each of the windows [0, 10 T] and [0, 1000 T] sampled every step.
fn energy_error_windows(s: Splitting, m: &mut dyn TestModel, n_per_period: usize) -> (f64, f64) {
    m.reset();
    let e0 = m.energy(m.initial_state());
    let dt = m.period() / n_per_period as f64;
    let (mut first, mut all, mut t) = (0.0f64, 0.0f64, 0.0);
    for k in 0..1000 * n_per_period {
        s.step(m, t, dt);
        t = (k + 1) as f64 * dt;
        let de = (m.energy(m.state()) - e0).abs();
        if k < 10 * n_per_period {
            first = first.max(de);
        }
        all = all.max(de);
    }
    (first, all)
}

/// Symplectic schemes: over 1000 periods the energy error stays below 2x its maximum over the
/// first 10 periods (no secular drift), on the oscillator and the pendulum. RK4 at the same
/// cost per period drifts, so the criterion discriminates.
#[test]
fn symplectic_energy_error_is_bounded_over_1000_periods() {
    let fresh = || -> [Box<dyn TestModel>; 2] {
        [
            Box::new(HarmonicOscillator::new(1.3, 1.0, 0.4).unwrap()),
            Box::new(Pendulum::new(2.0, 1.2, 0.5).unwrap()),
        ]
    };
    for mut m in fresh() {
        for s in [POSITION_VERLET, PEFRL] {
            let (first, all) = energy_error_windows(s, m.as_mut(), 40);
            assert!(first > 0.0);
            assert!(
                all <= 2.0 * first,
                "{} on {}: {all:e} vs first {first:e}",
                s.id,
                m.name()
            );
        }
    }
    for mut m in fresh() {
        // RK4 with 10 steps per period (40 rhs per period, like PEFRL at 10 steps).
        let period = m.period();
        let rk = Rk4::new(period / 10.0).unwrap();
        let y0 = m.initial_state();
        let e0 = m.energy(y0);
        let mut samples = Vec::new();
        let mut obs = |t: f64, y: &[f64]| {
            samples.push((t, [y[0], y[1]]));
            ControlFlow::Continue(())
        };
        let rep = rk.integrate(
            m.as_mut(),
            0.0,
            &y0,
            1000.0 * period,
            period / 10.0,
            &mut obs,
        );
        assert_eq!(rep.stop, OdeStop::Completed);
        let (mut first, mut all) = (0.0f64, 0.0f64);
        for (t, y) in samples {
            let de = (m.energy(y) - e0).abs();
            if t <= 10.0 * period * (1.0 + 1e-12) {
                first = first.max(de);
            }
            all = all.max(de);
        }
        assert!(
            all > 2.0 * first,
            "RK4 on {}: {all:e} vs {first:e}",
            m.name()
        );
    }
}

/// One exact kick of the damped oscillator books D_h = int_0^h c v(tau)^2 dtau, with
/// v(tau) = exp(-c tau) v0 + (1 - exp(-c tau))/c a, checked by Gauss quadrature over the range
/// of c h from the series region to the stiff one; and the kick's velocity is that v(h).
#[test]
fn damped_kick_books_the_dissipated_energy_exactly() {
    for z in [0.0, 1e-7, 1e-3, 0.2, 0.999, 1.0, 2.5, 40.0] {
        let (omega, h) = (1.7, 0.3);
        let c = z / h;
        if c >= 2.0 * omega {
            // Outside the underdamped range of the model's constructor: emulate with a smaller
            // omega is not needed; the kick itself is checked below for the allowed range.
            continue;
        }
        let mut m = DampedOscillator::new(omega, c, 0.8, -0.6).unwrap();
        let a = -omega * omega * m.q;
        let v0 = m.p;
        m.kick(0.0, h);
        let v = |tau: f64| (-c * tau).exp() * v0 + tau * phi1(c * tau) * a;
        let quad = CompositeGauss::new(0.0, h, 8, 8).unwrap();
        let d_ref = quad.integrate(|tau| c * v(tau) * v(tau));
        assert!(
            (m.dissipated - d_ref).abs() <= 1e-14 * d_ref.abs().max(1e-300) + 1e-17,
            "z = {z}: booked {:e}, quadrature {d_ref:e}",
            m.dissipated
        );
        assert!((m.p - v(h)).abs() < 1e-15);
    }
    // Stiff kicks (c h up to 40) with a soft spring: omega small so that c < 2 omega holds.
    for z in [3.0, 10.0, 40.0] {
        let h = 0.5;
        let c = z / h;
        let omega = c; // c < 2 omega
        let mut m = DampedOscillator::new(omega, c, 0.1, 2.0).unwrap();
        let a = -omega * omega * m.q;
        let v0 = m.p;
        m.kick(0.0, h);
        let v = |tau: f64| (-c * tau).exp() * v0 + tau * phi1(c * tau) * a;
        let quad = CompositeGauss::new(0.0, h, 200, 8).unwrap();
        let d_ref = quad.integrate(|tau| c * v(tau) * v(tau));
        assert!(
            (m.dissipated - d_ref).abs() <= 1e-12 * d_ref,
            "z = {z}: booked {:e}, quadrature {d_ref:e}",
            m.dissipated
        );
    }
}

/// Damped oscillator with the exact kick: the splittings converge to the closed form (order
/// test above) and the booking closes the energy balance, E(t) - E(0) + dissipated -> 0 at the
/// scheme's order, while dissipated itself tends to the exact E(0) - E_exact(t).
#[test]
fn damped_oscillator_energy_balance_closes_at_the_schemes_order() {
    let mut m = DampedOscillator::new(1.3, 0.3, 1.0, 0.4).unwrap();
    let t = 3.0 * m.period();
    let e0 = m.energy(m.initial_state());
    let d_exact = e0 - m.energy(m.exact(t).unwrap());
    assert!(d_exact > 0.1, "{d_exact}");
    for (s, order, n) in [(POSITION_VERLET, 2.0, 100.0), (PEFRL, 4.0, 20.0)] {
        let mut gaps = [0.0; 2];
        for (i, dt) in [m.period() / n, m.period() / (2.0 * n)]
            .into_iter()
            .enumerate()
        {
            run_split(s, dt, &mut m, t);
            let gap = m.energy(m.state()) - e0 + m.dissipated;
            gaps[i] = gap.abs();
            assert!((m.dissipated - d_exact).abs() < 1e-2 * d_exact, "{}", s.id);
            assert!(gap.abs() < 1e-2 * d_exact, "{}: gap {gap:e}", s.id);
        }
        let p = (gaps[0] / gaps[1]).log2();
        assert!(
            (p - order).abs() < 0.3,
            "{}: balance order {p:.3} {gaps:?}",
            s.id
        );
    }
}

/// Cost of dopri5 on the pendulum over ten periods (the figure quoted in the docs; printed
/// with `--nocapture`): the error against the exact period stays within 1000 rtol, and the
/// accounting identity rhs_evals = 2 + 6 (steps + rejected) holds.
#[test]
fn dopri5_pendulum_ten_periods_cost() {
    let mut m = Pendulum::new(2.0, 1.2, 0.5).unwrap();
    let t = 10.0 * m.period();
    let exact = m.exact(t).unwrap();
    for (rtol, atol) in [(1e-6, 1e-9), (1e-9, 1e-12)] {
        let s = Dopri5::new(rtol, atol).unwrap();
        let y0 = m.initial_state();
        let start = std::time::Instant::now();
        let rep = s.integrate(&mut m, 0.0, &y0, t, f64::INFINITY, &mut NoObserver);
        let wall = start.elapsed().as_secs_f64();
        let e = err([rep.y[0], rep.y[1]], exact);
        eprintln!(
            "dopri5 pendulum 10 periods rtol {rtol:e} atol {atol:e}: steps {} rejected {} \
             rhs_evals {} error {e:e} wall {wall:e} s (test profile, one run)",
            rep.steps, rep.rejected, rep.rhs_evals
        );
        assert_eq!(rep.stop, OdeStop::Completed);
        assert_eq!(rep.rhs_evals, 2 + 6 * (rep.steps + rep.rejected));
        assert!(e < 1e3 * rtol, "{e:e}");
    }
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// For any kick (damping c h from 0 to 3, any state), the booked dissipation equals
        /// the Gauss quadrature of c v(tau)^2 over the exact sub-flow, and the kinetic-energy
        /// balance of the kick closes: (v1^2 - v0^2)/2 = a int v dtau - D_h.
        #[test]
        fn kick_booking_for_any_state(
            z in 0.0f64..3.0,
            q in -2.0f64..2.0,
            p in -2.0f64..2.0,
            h in 0.01f64..0.5,
        ) {
            let c = z / h;
            let omega = 0.6 * c + 0.5; // underdamped: c < 2 omega
            let mut m = DampedOscillator::new(omega, c, q, p).unwrap();
            let a = -omega * omega * q;
            m.kick(0.0, h);
            let v = |tau: f64| (-c * tau).exp() * p + tau * phi1(c * tau) * a;
            let quad = CompositeGauss::new(0.0, h, 4, 8).unwrap();
            let d_ref = quad.integrate(|tau| c * v(tau) * v(tau));
            let scale = (p * p + a * a * h * h).max(1e-300);
            prop_assert!((m.dissipated - d_ref).abs() <= 1e-13 * scale);
            let work = a * quad.integrate(v);
            let balance = 0.5 * (m.p * m.p - p * p) - (work - m.dissipated);
            prop_assert!(balance.abs() <= 1e-13 * scale, "{}", balance);
        }
    }
}

/// A damped oscillator whose position is stored in units of `c` (y0 = c x), with the
/// characteristic sizes s = (c, 1): rescaling a component together with its size must leave
/// the adaptive integrator's decisions unchanged (`OdeSystem::abs_tol_scale`).
struct Scaled {
    c: f64,
    use_scale: bool,
}

impl rod_core::integrate::OdeSystem for Scaled {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        // x'' = -x - 0.3 x' with x = y0 / c, v = y1.
        let x = y[0] / self.c;
        dy[0] = self.c * y[1];
        dy[1] = -x - 0.3 * y[1];
    }
    fn abs_tol_scale(&self, i: usize) -> f64 {
        if self.use_scale && i == 0 {
            self.c
        } else {
            1.0
        }
    }
}

#[test]
fn dopri5_absolute_tolerance_follows_the_component_scale() {
    let s = Dopri5::new(1e-6, 1e-6).unwrap();
    let go = |c: f64, use_scale: bool| {
        let mut sys = Scaled { c, use_scale };
        s.integrate(&mut sys, 0.0, &[0.0, 1.0], 20.0, 0.5, &mut NoObserver)
    };
    let base = go(1.0, true);
    assert_eq!(base.stop, OdeStop::Completed);
    for c in [1e-6, 1e-3, 1e3, 1e6] {
        let r = go(c, true);
        // Same accepted and rejected steps, and the same solution in the original units.
        assert_eq!(
            (r.steps, r.rejected),
            (base.steps, base.rejected),
            "c = {c}"
        );
        assert!((r.y[0] / c - base.y[0]).abs() <= 1e-12, "c = {c}");
        assert!((r.y[1] - base.y[1]).abs() <= 1e-12, "c = {c}");
    }
    // Without the scale, a small c makes the absolute floor dominate for the position and a
    // large one makes it negligible: the step counts differ.
    let small = go(1e-6, false);
    let large = go(1e6, false);
    assert_ne!(small.steps, large.steps);
}

/// The damped oscillator x'' = -x - 0.3 x' (state (x, v)) augmented, with `extra`, by a fast
/// passenger z' = -2 (z - sin 5t) that does not feed back (faster than the oscillator, not stiff); `error_components` counts the
/// components in the error norm.
struct WithPassenger {
    extra: bool,
    error_components: usize,
}

impl rod_core::integrate::OdeSystem for WithPassenger {
    fn dim(&self) -> usize {
        if self.extra {
            3
        } else {
            2
        }
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0] - 0.3 * y[1];
        if self.extra {
            dy[2] = -2.0 * (y[2] - (5.0 * t).sin());
        }
    }
    fn error_components(&self) -> usize {
        self.error_components
    }
}

/// `OdeSystem::error_components`: with the passenger left out of the error norm, every
/// explicit pair takes exactly the steps of the 2-component system and gives its state to the
/// bit; with it in the norm (the default), the passenger changes the step sequence.
#[test]
fn error_components_leave_trailing_components_out_of_the_step_control() {
    use rod_core::integrate::{Bs3, Dop853, SolverMethod, StepOutcome, Tsit5};
    fn go<M: SolverMethod>(m: M, extra: bool, ec: usize) -> (usize, Vec<f64>) {
        let mut sys = WithPassenger {
            extra,
            error_components: ec,
        };
        let y0: Vec<f64> = if extra {
            vec![1.0, 0.0, 2.0]
        } else {
            vec![1.0, 0.0]
        };
        let mut s = m.solver(&mut sys, 0.0, &y0).unwrap();
        s.set_stop_time(10.0).unwrap();
        let mut steps = 0;
        loop {
            match s.step() {
                StepOutcome::StopTime { .. } => break,
                StepOutcome::Failed(e) => panic!("{e:?}"),
                _ => steps += 1,
            }
        }
        (steps, s.state().to_vec())
    }
    fn check<M: SolverMethod>(m: M) {
        let (n2, y2) = go(m.clone(), false, 2);
        let (n3, y3) = go(m.clone(), true, 2);
        assert_eq!(n2, n3);
        assert_eq!(y2[..2], y3[..2]);
        // The passenger followed the steps, integrated by the method: against its closed form
        // z = C e^{-2t} + A sin 5t + B cos 5t (A = 2/14.5, B = -2.5 A, C = 2 - B).
        let (a, b) = (2.0 / 14.5, -5.0 / 14.5);
        let exact = (2.0 - b) * (-20f64).exp() + a * 50f64.sin() + b * 50f64.cos();
        assert!((y3[2] - exact).abs() < 1e-3, "{} vs {exact}", y3[2]);
        // Default (all components; also any count above dim): the passenger's faster
        // oscillation forces smaller steps.
        let (all, _) = go(m.clone(), true, 3);
        let (above, y_above) = go(m, true, 99);
        assert!(all > n2, "{all} vs {n2}");
        assert_eq!(all, above);
        assert!(y_above.iter().all(|v| v.is_finite()));
    }
    check(Dopri5::new(1e-8, 1e-8).unwrap());
    check(Dop853::new(1e-8, 1e-8).unwrap());
    check(Tsit5::new(1e-8, 1e-8).unwrap());
    check(Bs3::new(1e-6, 1e-6).unwrap());
}

/// The oscillator of `WithPassenger` in `copies` identical copies (state (x, v) repeated).
struct Copies {
    copies: usize,
}

impl rod_core::integrate::OdeSystem for Copies {
    fn dim(&self) -> usize {
        2 * self.copies
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        for c in 0..self.copies {
            dy[2 * c] = y[2 * c + 1];
            dy[2 * c + 1] = -y[2 * c] - 0.3 * y[2 * c + 1];
        }
    }
}

/// The error norm is a root mean square over the controlled components: two or three
/// identical copies of a system take the steps of one copy, with every pair.
#[test]
fn the_error_norm_is_an_rms_over_the_components() {
    use rod_core::integrate::{Bs3, Dop853, SolverMethod, StepOutcome, Tsit5};
    fn steps<M: SolverMethod>(m: M, copies: usize) -> (usize, usize, f64) {
        let mut sys = Copies { copies };
        let y0: Vec<f64> = (0..copies).flat_map(|_| [1.0, 0.0]).collect();
        let mut s = m.solver(&mut sys, 0.0, &y0).unwrap();
        s.set_stop_time(10.0).unwrap();
        let mut n = 0;
        loop {
            match s.step() {
                StepOutcome::StopTime { .. } => break,
                StepOutcome::Failed(e) => panic!("{e:?}"),
                _ => n += 1,
            }
        }
        let x = s.state()[0];
        (n, s.stats().rhs_evals, x)
    }
    fn check<M: SolverMethod>(m: M, rtol: f64) {
        let one = steps(m.clone(), 1);
        for c in [2, 3] {
            // The same steps and evaluations; the state within the tolerance (the norm's sum
            // runs in a different order, so the step sizes differ in their last bits).
            let more = steps(m.clone(), c);
            assert_eq!((more.0, more.1), (one.0, one.1), "{c} copies");
            assert!(
                (more.2 - one.2).abs() <= 10.0 * rtol,
                "{c} copies: {} vs {}",
                more.2,
                one.2
            );
        }
    }
    check(Dopri5::new(1e-8, 1e-8).unwrap(), 1e-8);
    check(Dop853::new(1e-8, 1e-8).unwrap(), 1e-8);
    check(Tsit5::new(1e-8, 1e-8).unwrap(), 1e-8);
    check(Bs3::new(1e-6, 1e-6).unwrap(), 1e-6);
}
