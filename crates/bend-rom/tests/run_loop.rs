//! The ROM run loop: breakpoints of table schedules as tstops (energy balance), the absolute
//! tolerance's problem sizes (a coordinate starting at or near 0), cancellation between output
//! samples, the dop853 option, and the sample construction against its reference path.
//!
//! `cargo test --release -p bend-rom --test run_loop -- --nocapture` prints the numbers.
#![allow(clippy::float_cmp)] // exact equalities: a scale copied from q0, sample and stop times.

use bend_rom::simulate::build_system;
use bend_rom::{simulate, IntegratorConfig, RomConfig, RomRun, RomSample, StopReason};
use drag_muscle::{Activation, ActivationLaw, Schedule, StiffeningWave};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Never, Observe};
use std::ops::ControlFlow;

fn lz() -> Lorentzian {
    Lorentzian::new(1.2).unwrap()
}

fn run(c: &RomConfig) -> RomRun {
    simulate(lz(), c, &mut Never, &CancelToken::new()).unwrap()
}

/// max_t |B(t) - B(0)| / E0, B = T + V^e + V^r + W_d - W_m.
fn balance_drift(r: &RomRun) -> f64 {
    let s0 = &r.samples[0];
    let e0 = s0.kinetic + s0.elastic + s0.muscle;
    let b0 = s0.balance();
    r.samples
        .iter()
        .map(|s| (s.balance() - b0).abs() / e0)
        .fold(0.0, f64::max)
}

/// The paper's wave with tables for alpha and beta: the front runs at 0.8 L0/s, then at
/// 0.2 L0/s after t = 0.4 s and at 1.2 L0/s after t = 0.8 s; beta ramps from 0 to 0.5 over
/// the first 0.1 s and to 0.7 between 0.6 and 0.7 s (kinks at 0.1, 0.4, 0.6, 0.7, 0.8 s).
fn table_wave(l: f64) -> StiffeningWave {
    let alpha = Schedule::Table {
        t: vec![0.0, 0.4, 0.8, 1.25],
        value: vec![0.2 * l, 0.52 * l, 0.6 * l, 1.14 * l],
    };
    let beta = Schedule::Table {
        t: vec![0.0, 0.1, 0.6, 0.7],
        value: vec![0.0, 0.5, 0.5, 0.7],
    };
    StiffeningWave::new(alpha, beta, 200.0).unwrap()
}

/// The same activation without its breakpoints (the solver then steps over the kinks).
struct Hidden(StiffeningWave);

impl Activation for Hidden {
    fn u(&self, s: f64, t: f64) -> f64 {
        self.0.u(s, t)
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        self.0.du_dt(s, t)
    }
}

#[test]
fn table_kinks_are_tstops_and_the_energy_balance_is_back_at_the_smooth_level() {
    let smooth = RomConfig::paper_bend_propagation();
    let l = smooth.rod.length;
    let mut table = smooth.clone();
    table.activation = ActivationLaw::Wave(table_wave(l));
    let mut hidden = smooth.clone();
    hidden.activation = ActivationLaw::custom(Hidden(table_wave(l)));
    let (d_smooth, d_table, d_hidden) = (
        balance_drift(&run(&smooth)),
        balance_drift(&run(&table)),
        balance_drift(&run(&hidden)),
    );
    println!(
        "energy balance / E0 at the default tolerance: smooth {d_smooth:.2e}, table with \
         tstops {d_table:.2e}, table stepped over {d_hidden:.2e}"
    );
    // The kinks cost the balance orders of magnitude when stepped over, and nothing beyond
    // the smooth schedule's level when every step ends on them.
    assert!(d_hidden > 30.0 * d_table, "{d_hidden:e} vs {d_table:e}");
    assert!(d_table < 3.0 * d_smooth, "{d_table:e} vs {d_smooth:e}");
    // The output grid is unchanged by the breakpoints.
    let r = run(&table);
    assert_eq!(r.stop, StopReason::Completed);
    assert_eq!(r.samples.len(), 1251);
    for (k, s) in r.samples.iter().enumerate() {
        assert!((s.t - k as f64 * 1e-3).abs() < 1e-12, "{k}: {}", s.t);
    }
}

#[test]
fn kinks_outside_the_run_and_smooth_schedules_change_nothing() {
    // A table with knots only at t <= 0 and t >= t_end is a smooth schedule inside the run:
    // the run is the one-call path, bit for bit, as for the affine schedule it equals there.
    let base = RomConfig::paper_bend_propagation();
    let l = base.rod.length;
    let mut affine = base.clone();
    affine.t_end = 0.3;
    let mut table = affine.clone();
    let wave = StiffeningWave::new(
        Schedule::Table {
            t: vec![0.0, 2.0],
            value: vec![0.2 * l, (0.2 + 1.6) * l],
        },
        Schedule::Constant { value: 0.5 },
        200.0,
    )
    .unwrap();
    table.activation = ActivationLaw::Wave(wave);
    let (a, b) = (run(&affine), run(&table));
    assert_eq!(a.stats.steps, b.stats.steps);
    let (ya, yb) = (a.samples.last().unwrap(), b.samples.last().unwrap());
    assert!((ya.q[0] - yb.q[0]).abs() < 1e-12 && (ya.q[1] - yb.q[1]).abs() < 1e-9);
}

/// A knot on t_end itself: the last step's stages at t_end must see the rate before it, so
/// what the schedule does after t_end cannot matter. beta ramps 0 -> 0.5 over [0, 0.1 s] and
/// holds to t_end = 0.2 s; one table ends there (constant after), the other jumps to 1 by
/// 0.21 s (rate 50 1/s after t_end). Both runs are the same to the bit. Until 2026-12-18 the
/// last interval evaluated the activation at t_end itself, with the next segment's rate, and
/// W_m differed (1.1e-9 relative at rtol 1e-10 on a pwl wave: control's tests/knots.rs).
#[test]
fn a_knot_on_t_end_sees_the_rate_before_it() {
    let mut base = RomConfig::paper_bend_propagation();
    base.t_end = 0.2;
    base.integrator = IntegratorConfig::dopri5(1e-8, 1e-8);
    let l = base.rod.length;
    let wave = |t: Vec<f64>, value: Vec<f64>| {
        ActivationLaw::Wave(
            StiffeningWave::new(
                Schedule::Affine {
                    intercept: 0.2 * l,
                    slope: 0.8 * l,
                },
                Schedule::Table { t, value },
                200.0,
            )
            .unwrap(),
        )
    };
    let mut ends = base.clone();
    ends.activation = wave(vec![0.0, 0.1, 0.2], vec![0.0, 0.5, 0.5]);
    let mut goes_on = base.clone();
    goes_on.activation = wave(vec![0.0, 0.1, 0.2, 0.21], vec![0.0, 0.5, 0.5, 1.0]);
    let (a, b) = (run(&ends), run(&goes_on));
    assert_eq!(a.stop, StopReason::Completed);
    let (ya, yb) = (a.samples.last().unwrap(), b.samples.last().unwrap());
    assert_eq!(ya.t, 0.2);
    assert!(
        ya.muscle_work > 1e-4,
        "the ramp does work: {}",
        ya.muscle_work
    );
    assert_eq!(ya.muscle_work.to_bits(), yb.muscle_work.to_bits());
    assert_eq!(ya.q, yb.q);
    assert_eq!(a.stats.steps, b.stats.steps);
}

#[test]
fn tolerance_sizes_come_from_the_problem_and_keep_the_paper_scales() {
    let c = RomConfig::paper_bend_propagation();
    let (sys, _) = build_system(lz(), &c).unwrap();
    let d = sys.problem_sizes(&[c.q0[0], c.q0[1]]);
    println!(
        "problem sizes at the paper's q0: d_mu = {:.3e} m, d_eps = {:.3e} 1/m",
        d[0], d[1]
    );
    // Below |q0| on the paper's runs: their scales (and bits) are |q0| as before.
    assert!(d[0] < c.q0[0] && d[1] < c.q0[1], "{d:?}");
    let ex = RomConfig::paper_unfolding();
    let (sys, _) = build_system(lz(), &ex).unwrap();
    let d = sys.problem_sizes(&[ex.q0[0], ex.q0[1]]);
    assert!(d[0] < ex.q0[0] && d[1] < ex.q0[1], "{d:?}");
    use rod_core::integrate::OdeSystem;
    assert_eq!(sys.abs_tol_scale(0), RomConfig::paper_unfolding().q0[0]);
}

#[test]
fn a_coordinate_starting_near_zero_runs_like_one_starting_at_zero() {
    let mut c = RomConfig::paper_bend_propagation();
    c.t_end = 0.2;
    let mut tiny = c.clone();
    tiny.q0[0] = 1e-9;
    let mut zero = c.clone();
    zero.q0[0] = 0.0;
    let (a, b) = (run(&tiny), run(&zero));
    assert_eq!(a.stop, StopReason::Completed, "{:?}", a.stop);
    assert_eq!(b.stop, StopReason::Completed, "{:?}", b.stop);
    // The same tolerance scale, so nearly the same steps; the solutions differ by the 1e-9 m
    // of the initial condition (propagated) plus the tolerance.
    let ratio = a.stats.steps as f64 / b.stats.steps as f64;
    assert!(
        (0.8..1.25).contains(&ratio),
        "{} vs {}",
        a.stats.steps,
        b.stats.steps
    );
    let (ya, yb) = (a.samples.last().unwrap(), b.samples.last().unwrap());
    println!(
        "mu0 = 1e-9 vs 0: {} vs {} steps, final mu {:.9e} vs {:.9e}, eps {:.9e} vs {:.9e}",
        a.stats.steps, b.stats.steps, ya.q[0], yb.q[0], ya.q[1], yb.q[1]
    );
    assert!((ya.q[0] - yb.q[0]).abs() < 1e-6, "{} {}", ya.q[0], yb.q[0]);
    assert!((ya.q[1] - yb.q[1]).abs() < 1e-4 * yb.q[1].abs());
}

/// Cancels the token at the first grid sample and counts the samples after that.
struct CancelAtFirst {
    token: CancelToken,
    seen: usize,
}

impl Observe<RomSample> for CancelAtFirst {
    fn observe(&mut self, s: &RomSample) -> ControlFlow<()> {
        self.seen += 1;
        if s.t > 0.0 {
            self.token.cancel();
        }
        ControlFlow::Continue(())
    }
}

#[test]
fn cancellation_is_polled_at_every_step_not_only_at_samples() {
    // Output only at the end: the token, set at no sample, is still seen by the next step.
    let mut c = RomConfig::paper_bend_propagation();
    c.output_interval = 0.5;
    let token = CancelToken::new();
    let mut obs = CancelAtFirst {
        token: token.clone(),
        seen: 0,
    };
    let r = simulate(lz(), &c, &mut obs, &token).unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    // Cancelled at the sample t = 0.5 s: stopped within the step after it (steps here are a
    // few ms), long before the next sample at 1.0 s.
    assert!(r.t_reached > 0.5 && r.t_reached < 0.55, "{}", r.t_reached);
    assert_eq!(r.samples.last().unwrap().t, r.t_reached);
    // A token cancelled before the run stops it before its first step.
    let r = simulate(lz(), &c, &mut Never, &token).unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert_eq!(r.stats.steps, 0);
    assert_eq!(r.t_reached, 0.0);
}

#[test]
fn dop853_runs_the_paper_case_to_the_tight_reference() {
    let mut c = RomConfig::paper_bend_propagation();
    c.integrator = IntegratorConfig::dopri5(1e-12, 1e-12);
    let reference = run(&c);
    c.integrator = IntegratorConfig::dop853(1e-9, 1e-9);
    let a = run(&c);
    c.integrator = IntegratorConfig::dopri5(1e-9, 1e-9);
    let b = run(&c);
    assert_eq!(a.integrator, "dop853");
    let err = |r: &RomRun| {
        r.samples
            .iter()
            .zip(&reference.samples)
            .map(|(x, y)| ((x.q[0] - y.q[0]).abs() / 0.2).max((x.q[1] - y.q[1]).abs() / 100.0))
            .fold(0.0, f64::max)
    };
    println!(
        "rtol 1e-9: dop853 {} steps {} rhs error {:.2e}; dopri5 {} steps {} rhs error {:.2e}",
        a.stats.steps,
        a.stats.rhs_evals,
        err(&a),
        b.stats.steps,
        b.stats.rhs_evals,
        err(&b)
    );
    assert!(err(&a) < 1e-7 && err(&b) < 1e-7, "{} {}", err(&a), err(&b));
    // Eighth order: fewer, longer steps than dopri5 at the same tolerance.
    assert!(
        2 * a.stats.steps < b.stats.steps,
        "{} vs {}",
        a.stats.steps,
        b.stats.steps
    );
}
