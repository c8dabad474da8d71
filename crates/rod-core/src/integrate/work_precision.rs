//! Work-precision benchmarking: the error each (stepper, setting) pair reaches on a model
//! against the cost it pays, the way the SciML / DifferentialEquations.jl benchmark pages
//! compare solvers.
//!
//! The harness knows neither models nor steppers:
//!
//! - a **problem** ([`Problem`]) fixes the sample times t_k = t0 + k dt_sample (k = 1..n), the
//!   quantities compared at each sample (`width` numbers, flattened sample by sample) and the
//!   **error measure** ([`Problem::error`], the same for every stepper of the problem); it may
//!   give the exact observables ([`Problem::exact`]) where a closed form exists;
//! - a split problem ([`SplitProblem`]) builds a fresh [`SplitSystem`] and reads the
//!   observables off it; a first-order problem ([`OdeProblem`]) builds an [`OdeSystem`] with
//!   its y0 and reads the observables off (t, y). A model may be both (the test models);
//! - a **method** ([`Method`]) is one (stepper, setting) pair able to run a problem. The
//!   adapters [`Split`] (any [`SplitStepper`] with a fixed dt) and [`Ode`] (any
//!   [`OdeStepper`], labelled with its setting: [`Ode::rk4`], [`Ode::dopri5`],
//!   [`Ode::dop853`], [`Ode::tsit5`], [`Ode::bs3`], [`Ode::radau5`]) make every stepper of the traits a method,
//!   so a user's own stepper drops in without touching anything else (example below).
//!
//! [`run_suite`] runs every method `repeats` times, keeps the observables of the first run
//! (the steppers are deterministic), and measures
//! - **error**: [`Problem::error`] of the observables against the reference: the exact
//!   observables when the problem has them, else the finer of two reference runs;
//! - **cost**: wall seconds (median over the repeats, the integration and the observable
//!   reads only: building the system is not timed), right-hand-side evaluations (kicks for
//!   split schemes: [`SplitRun::kicks`]; [`OdeReport::rhs_evals`] for ODE steppers) and
//!   accepted steps.
//!
//! **Reference check.** The harness runs the reference method at two settings, `fine` and
//! `finer` (e.g. dopri5 at rtol 1e-13 and 1e-14). Their difference d (the problem's error
//! measure of `fine` against `finer`) bounds the reference's own error when the method
//! converges (d ~ err(fine) >= err(finer)). The check passes when d <= `reference_ratio` x
//! (smallest error reported by the suite) (default ratio 0.1: the reference is at least ten
//! times more accurate than the most accurate row), and, for a problem with exact observables,
//! when also the finer reference's error against them satisfies the same bound (a test of the
//! reference procedure itself). [`ReferenceCheck`] reports all of these numbers.
//!
//! A run that fails (an [`OdeStop`] other than `Completed`, or non-finite observables, e.g. a
//! split scheme beyond its stability limit) is kept with error = +inf and its reason in
//! [`Measurement::failure`]; it does not enter the smallest error of the reference check.
//!
//! # Example: a user's own stepper in the suite
//!
//! ```
//! use rod_core::integrate::test_models::HarmonicOscillator;
//! use rod_core::integrate::work_precision::{
//!     fitted_order, run_suite, Method, Options, Reference, Split, TestProblem,
//! };
//! use rod_core::integrate::{SplitStepper, SplitSystem, POSITION_VERLET, PEFRL};
//!
//! /// Velocity Verlet (kick-drift-kick), order 2: the user's own scheme (two kicks per step,
//! /// written naively without reusing the last kick).
//! struct VelocityVerlet;
//! impl SplitStepper for VelocityVerlet {
//!     fn id(&self) -> &'static str { "velocity-verlet" }
//!     fn order(&self) -> u32 { 2 }
//!     fn kicks_per_step(&self) -> usize { 2 }
//!     fn step<S: SplitSystem + ?Sized>(&self, sys: &mut S, t: f64, dt: f64) {
//!         sys.kick(t, 0.5 * dt);
//!         sys.drift(dt);
//!         sys.kick(t + dt, 0.5 * dt);
//!     }
//! }
//!
//! let osc = HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0)?; // period 1 s
//! let problem = TestProblem::new(osc, 1.0, 2)?; // samples at t = 1 s and 2 s
//! let mut methods: Vec<Box<dyn Method<TestProblem<HarmonicOscillator>>>> = Vec::new();
//! for n in [200.0, 400.0, 800.0] {
//!     methods.push(Box::new(Split::new(VelocityVerlet, 1.0 / n)?));
//!     methods.push(Box::new(Split::new(POSITION_VERLET, 1.0 / n)?));
//! }
//! let reference = Reference::new(Split::new(PEFRL, 1e-3)?, Split::new(PEFRL, 5e-4)?);
//! let suite = run_suite(&problem, &methods, &reference, &Options { repeats: 1, ..Options::default() })?;
//! assert!(suite.reference.passed);
//! let order = fitted_order(&suite.points("velocity-verlet")).unwrap();
//! assert!((order - 2.0).abs() < 0.2, "order {order}");
//! let order = fitted_order(&suite.points("position-verlet")).unwrap();
//! assert!((order - 2.0).abs() < 0.2, "order {order}");
//! assert!(suite.to_csv().starts_with("model,stepper,setting,error,rhs_evals,steps,wall_seconds\n"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use super::test_models::TestModel;
use super::{
    advance_split, AdaptiveOptions, Bs3, Dop853, Dopri5, NewtonOptions, Observer, OdeReport,
    OdeStepper, OdeStop, OdeSystem, Radau5, Rk4, SplitRun, SplitStepper, SplitSystem, Tsit5,
};
use std::ops::ControlFlow;
use std::time::Instant;

/// Header of `work_precision.csv` (interface.md, exact).
pub const CSV_HEADER: &str = "model,stepper,setting,error,rhs_evals,steps,wall_seconds";

/// Errors of the work-precision harness.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorkPrecisionError {
    /// A setting is not finite and > 0 (dt [s], tolerance, sample interval [s]).
    #[error("work-precision setting `{field}` must be finite and > 0, got {value}")]
    BadSetting {
        /// Which setting.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A count is invalid (no samples, no repeats, no methods, zero width).
    #[error("work-precision count `{field}` = {value} is invalid: {reason}")]
    BadCount {
        /// Which count.
        field: &'static str,
        /// The value given.
        value: usize,
        /// Why.
        reason: &'static str,
    },
    /// The problem could not build its system (its own message).
    #[error("work-precision problem `{problem}` could not build its system: {reason}")]
    Build {
        /// Problem name.
        problem: String,
        /// Why.
        reason: String,
    },
    /// A reference run failed, so there is nothing to measure errors against.
    #[error("work-precision reference run {stepper} at {setting:e} failed: {reason}")]
    Reference {
        /// Stepper id of the reference.
        stepper: String,
        /// Its setting.
        setting: f64,
        /// Why it failed.
        reason: String,
    },
}

fn positive(field: &'static str, value: f64) -> Result<f64, WorkPrecisionError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(WorkPrecisionError::BadSetting { field, value })
    }
}

/// What a benchmark compares: sample times, observables and the error measure.
pub trait Problem {
    /// Model name, e.g. `oscillator` (first column of the CSV).
    fn name(&self) -> String;
    /// Start time t0 [s] (default 0).
    fn t0(&self) -> f64 {
        0.0
    }
    /// Interval between samples dt_sample [s]; samples at t_k = t0 + k dt_sample, k = 1..n.
    fn sample_interval(&self) -> f64;
    /// Number of samples n (>= 1); the horizon is t0 + n dt_sample.
    fn n_samples(&self) -> usize;
    /// Number of observables per sample (>= 1).
    fn width(&self) -> usize;
    /// Error of the observables `approx` against `reference` (both n x width, sample by
    /// sample). Default: [`max_abs_error`].
    fn error(&self, approx: &[f64], reference: &[f64]) -> f64 {
        max_abs_error(approx, reference)
    }
    /// The exact observables at the sample times, where known in closed form (default None).
    fn exact(&self) -> Option<Vec<f64>> {
        None
    }
    /// Sample time t_k = t0 + k dt_sample [s], k = 1..n.
    fn sample_time(&self, k: usize) -> f64 {
        self.t0() + k as f64 * self.sample_interval()
    }
}

/// A problem whose model is a [`SplitSystem`] (integrated by splitting schemes).
pub trait SplitProblem: Problem {
    /// The system integrated.
    type System: SplitSystem;
    /// A fresh system in its state at t0.
    fn build_split(&self) -> Result<Self::System, WorkPrecisionError>;
    /// Appends the `width` observables of `sys` at time `t` [s] to `out` (mutable access, for
    /// systems that finish lazy work before a read).
    fn observe_split(&self, sys: &mut Self::System, t: f64, out: &mut Vec<f64>);
}

/// A problem whose model is a first-order [`OdeSystem`].
pub trait OdeProblem: Problem {
    /// The system integrated.
    type System: OdeSystem;
    /// A fresh system and its initial state y0 at t0.
    fn build_ode(&self) -> Result<(Self::System, Vec<f64>), WorkPrecisionError>;
    /// Appends the `width` observables of the state `y` at time `t` [s] to `out`.
    fn observe_ode(&self, t: f64, y: &[f64], out: &mut Vec<f64>);
}

/// Outcome of one run of a method: observables and counts.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// Observables at the sample times (n x width), possibly shorter after a failure.
    pub observables: Vec<f64>,
    /// Right-hand-side evaluations (kicks for split schemes).
    pub rhs_evals: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Why the run failed, if it did (None: completed).
    pub failure: Option<String>,
}

/// One (stepper, setting) pair that can run problem `P`.
pub trait Method<P: ?Sized> {
    /// Stepper id (second column of the CSV).
    fn stepper(&self) -> String;
    /// Setting: dt [s] for fixed-step schemes, the relative tolerance for adaptive ones.
    fn setting(&self) -> f64;
    /// Runs `problem` from a freshly built system; returns the outcome and the wall time [s]
    /// of the integration proper (building the system is not timed).
    fn run(&self, problem: &P) -> Result<(RunOutput, f64), WorkPrecisionError>;
}

/// A splitting stepper at fixed step `dt` [s] as a [`Method`] of any [`SplitProblem`]: it
/// advances the system from sample to sample with [`advance_split`] (so a sample interval that
/// is a multiple of dt is hit exactly; otherwise the last step of each interval is shortened).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Split<St> {
    /// The stepper.
    pub stepper: St,
    /// Time step [s].
    pub dt: f64,
}

impl<St: SplitStepper> Split<St> {
    /// `stepper` at step `dt` [s] (finite, > 0).
    pub fn new(stepper: St, dt: f64) -> Result<Self, WorkPrecisionError> {
        Ok(Self {
            stepper,
            dt: positive("dt", dt)?,
        })
    }
}

impl<P: SplitProblem + ?Sized, St: SplitStepper> Method<P> for Split<St> {
    fn stepper(&self) -> String {
        self.stepper.id().to_string()
    }

    fn setting(&self) -> f64 {
        self.dt
    }

    fn run(&self, problem: &P) -> Result<(RunOutput, f64), WorkPrecisionError> {
        let mut sys = problem.build_split()?;
        let n = problem.n_samples();
        let mut out = RunOutput {
            observables: Vec::with_capacity(n * problem.width()),
            rhs_evals: 0,
            steps: 0,
            failure: None,
        };
        let start = Instant::now();
        let mut t = problem.t0();
        for k in 1..=n {
            let tk = problem.sample_time(k);
            match advance_split(&self.stepper, &mut sys, t, tk, self.dt) {
                Ok(SplitRun { steps, kicks }) => {
                    out.steps += steps;
                    out.rhs_evals += kicks;
                }
                Err(e) => {
                    out.failure = Some(e.to_string());
                    break;
                }
            }
            t = tk;
            let before = out.observables.len();
            problem.observe_split(&mut sys, tk, &mut out.observables);
            if !out.observables[before..].iter().all(|v| v.is_finite()) {
                out.failure = Some(format!("non-finite observables at t = {tk} s"));
                break;
            }
        }
        let wall = start.elapsed().as_secs_f64();
        Ok((out, wall))
    }
}

/// An [`OdeStepper`] as a [`Method`] of any [`OdeProblem`], labelled with its `setting` (dt
/// [s] for a fixed-step stepper, the relative tolerance for an adaptive one; see [`Ode::rk4`],
/// [`Ode::dopri5`]). One integration over the whole horizon with output every dt_sample (the
/// samples come from the stepper's interpolant and never force a step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ode<St> {
    /// The stepper, with its settings.
    pub stepper: St,
    /// The label of its setting (CSV `setting` column).
    pub setting: f64,
}

impl<St: OdeStepper> Ode<St> {
    /// `stepper` labelled with `setting` (finite, > 0).
    pub fn new(stepper: St, setting: f64) -> Result<Self, WorkPrecisionError> {
        Ok(Self {
            stepper,
            setting: positive("setting", setting)?,
        })
    }
}

impl Ode<Rk4> {
    /// Classical RK4 at step `dt` [s] (setting = dt).
    pub fn rk4(dt: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Rk4 {
                dt: positive("dt", dt)?,
            },
            dt,
        )
    }
}

/// Validated adaptive options at (rtol, atol), the other options default.
fn tolerances(rtol: f64, atol: f64) -> Result<AdaptiveOptions, WorkPrecisionError> {
    AdaptiveOptions::with_tolerances(rtol, atol).map_err(|_| WorkPrecisionError::BadSetting {
        field: "rtol/atol",
        value: if rtol.is_finite() && rtol >= 1e-15 {
            atol
        } else {
            rtol
        },
    })
}

impl Ode<Dopri5> {
    /// DOPRI5 at relative tolerance `rtol` (>= 1e-15) and absolute tolerance `atol` (> 0),
    /// other options default (setting = rtol).
    pub fn dopri5(rtol: f64, atol: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Dopri5 {
                opts: tolerances(rtol, atol)?,
            },
            rtol,
        )
    }
}

impl Ode<Dop853> {
    /// DOP853 at (rtol, atol), other options default (setting = rtol).
    pub fn dop853(rtol: f64, atol: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Dop853 {
                opts: tolerances(rtol, atol)?,
            },
            rtol,
        )
    }
}

impl Ode<Tsit5> {
    /// Tsit5 at (rtol, atol), other options default (setting = rtol).
    pub fn tsit5(rtol: f64, atol: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Tsit5 {
                opts: tolerances(rtol, atol)?,
            },
            rtol,
        )
    }
}

impl Ode<Bs3> {
    /// Bogacki-Shampine 3(2) at (rtol, atol), other options default (setting = rtol).
    pub fn bs3(rtol: f64, atol: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Bs3 {
                opts: tolerances(rtol, atol)?,
            },
            rtol,
        )
    }
}

impl Ode<Radau5> {
    /// Radau IIA order 5 at (rtol, atol), default Newton settings (setting = rtol). Its
    /// `rhs_evals` count the finite-difference Jacobians of a system without its own, not the
    /// evaluations of an exact one ([`super::OdeSystem::jacobian`]).
    pub fn radau5(rtol: f64, atol: f64) -> Result<Self, WorkPrecisionError> {
        Self::new(
            Radau5 {
                opts: tolerances(rtol, atol)?,
                newton: NewtonOptions::default(),
            },
            rtol,
        )
    }
}

struct Collect<'a, P: ?Sized> {
    problem: &'a P,
    t0: f64,
    tol: f64,
    times: Vec<f64>,
    out: Vec<f64>,
}

impl<P: OdeProblem + ?Sized> Observer for Collect<'_, P> {
    fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        if t > self.t0 + self.tol {
            self.times.push(t);
            self.problem.observe_ode(t, y, &mut self.out);
        }
        ControlFlow::Continue(())
    }
}

impl<P: OdeProblem + ?Sized, St: OdeStepper> Method<P> for Ode<St> {
    fn stepper(&self) -> String {
        self.stepper.id().to_string()
    }

    fn setting(&self) -> f64 {
        self.setting
    }

    fn run(&self, problem: &P) -> Result<(RunOutput, f64), WorkPrecisionError> {
        let (mut sys, y0) = problem.build_ode()?;
        let n = problem.n_samples();
        let dts = problem.sample_interval();
        let t0 = problem.t0();
        let t_end = problem.sample_time(n);
        let mut obs = Collect {
            problem,
            t0,
            tol: 1e-6 * dts,
            times: Vec::with_capacity(n + 1),
            out: Vec::with_capacity(n * problem.width()),
        };
        let start = Instant::now();
        let rep: OdeReport = self
            .stepper
            .integrate(&mut sys, t0, &y0, t_end, dts, &mut obs);
        let wall = start.elapsed().as_secs_f64();
        let mut failure = match rep.stop {
            OdeStop::Completed => None,
            other => Some(format!("stopped at t = {} s: {other:?}", rep.t_reached)),
        };
        // Every sample time must have been delivered, in order.
        if failure.is_none() {
            let ok = obs.times.len() == n
                && obs
                    .times
                    .iter()
                    .enumerate()
                    .all(|(i, t)| (t - problem.sample_time(i + 1)).abs() <= 1e-6 * dts);
            if !ok {
                failure = Some(format!(
                    "{} samples delivered, {n} expected on the grid",
                    obs.times.len()
                ));
            }
        }
        if failure.is_none() && !obs.out.iter().all(|v| v.is_finite()) {
            failure = Some("non-finite observables".into());
        }
        Ok((
            RunOutput {
                observables: obs.out,
                rhs_evals: rep.rhs_evals,
                steps: rep.steps,
                failure,
            },
            wall,
        ))
    }
}

/// Max over all entries of |approx - reference| (+inf on a length mismatch or a NaN).
pub fn max_abs_error(approx: &[f64], reference: &[f64]) -> f64 {
    if approx.len() != reference.len() {
        return f64::INFINITY;
    }
    let mut e = 0.0f64;
    for (a, r) in approx.iter().zip(reference) {
        let d = (a - r).abs();
        if d.is_nan() {
            return f64::INFINITY;
        }
        e = e.max(d);
    }
    e
}

/// Normalised max error: observables are n samples x `width` columns, and `groups` lists
/// column ranges measured on one scale each. For group g with scale s_g = max over samples and
/// its columns of |reference|, the error is max_g max_{k, j in g} |approx_kj - reference_kj|
/// / s_g (a relative error in the quantity's own magnitude; s_g = 0 falls back to 1). +inf on a
/// length mismatch or a NaN.
pub fn normalised_max_error(
    approx: &[f64],
    reference: &[f64],
    width: usize,
    groups: &[std::ops::Range<usize>],
) -> f64 {
    if approx.len() != reference.len() || width == 0 || !reference.len().is_multiple_of(width) {
        return f64::INFINITY;
    }
    let mut worst = 0.0f64;
    for g in groups {
        if g.end > width {
            return f64::INFINITY;
        }
        let mut scale = 0.0f64;
        let mut diff = 0.0f64;
        for (a_row, r_row) in approx.chunks(width).zip(reference.chunks(width)) {
            for j in g.clone() {
                let d = (a_row[j] - r_row[j]).abs();
                if d.is_nan() {
                    return f64::INFINITY;
                }
                diff = diff.max(d);
                scale = scale.max(r_row[j].abs());
            }
        }
        let s = if scale > 0.0 && scale.is_finite() {
            scale
        } else {
            1.0
        };
        worst = worst.max(diff / s);
    }
    worst
}

/// Least-squares slope of log(error) against log(setting) over the points (setting, error)
/// with finite positive values: the measured order of a fixed-step scheme when the settings
/// are step sizes. None with fewer than two usable points or equal settings.
pub fn fitted_order(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(h, e)| h.is_finite() && *h > 0.0 && e.is_finite() && *e > 0.0)
        .map(|(h, e)| (h.ln(), e.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some(sxy / sxx)
}

/// One row of the suite: a (stepper, setting) pair's error and cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Stepper id.
    pub stepper: String,
    /// dt [s] (fixed step) or relative tolerance (adaptive).
    pub setting: f64,
    /// [`Problem::error`] against the reference (+inf for a failed run).
    pub error: f64,
    /// Right-hand-side evaluations (kicks for split schemes).
    pub rhs_evals: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Median wall time over the repeats [s].
    pub wall_seconds: f64,
    /// Every repeat's wall time [s].
    pub wall_samples: Vec<f64>,
    /// Why the run failed (None: completed).
    pub failure: Option<String>,
}

/// The reference and its convergence check (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceCheck {
    /// Stepper id of the reference runs.
    pub stepper: String,
    /// Setting of the fine run.
    pub fine_setting: f64,
    /// Setting of the finer run (the reference, unless exact observables exist).
    pub finer_setting: f64,
    /// Error measure of the fine run against the finer one.
    pub fine_vs_finer: f64,
    /// Error measure of the finer run against the exact observables (None: no closed form).
    pub finer_vs_exact: Option<f64>,
    /// Errors are measured against the exact observables (else against the finer run).
    pub exact: bool,
    /// Smallest finite error over the suite's rows.
    pub smallest_error: f64,
    /// max(fine_vs_finer, finer_vs_exact) / smallest_error.
    pub ratio: f64,
    /// The bound the ratio must not exceed.
    pub threshold: f64,
    /// ratio <= threshold.
    pub passed: bool,
}

/// The two reference runs of a suite (the same method at two fine settings).
pub struct Reference<'a, P: ?Sized> {
    /// Fine run.
    pub fine: Box<dyn Method<P> + 'a>,
    /// Finer run.
    pub finer: Box<dyn Method<P> + 'a>,
}

impl<'a, P: ?Sized> Reference<'a, P> {
    /// The reference of two methods (`finer` should be the more accurate one).
    pub fn new(fine: impl Method<P> + 'a, finer: impl Method<P> + 'a) -> Self {
        Self {
            fine: Box::new(fine),
            finer: Box::new(finer),
        }
    }
}

/// Options of [`run_suite`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Timed repeats of each method (>= 1); the median is reported.
    pub repeats: usize,
    /// Bound on (reference difference) / (smallest error) for the check to pass.
    pub reference_ratio: f64,
}

impl Default for Options {
    /// 5 repeats, ratio 0.1.
    fn default() -> Self {
        Self {
            repeats: 5,
            reference_ratio: 0.1,
        }
    }
}

/// Result of [`run_suite`].
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// Model name.
    pub model: String,
    /// One row per method, in the order given.
    pub rows: Vec<Measurement>,
    /// The reference check.
    pub reference: ReferenceCheck,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

impl Suite {
    /// (setting, error) of every completed row of `stepper`, in row order.
    pub fn points(&self, stepper: &str) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter(|r| r.stepper == stepper && r.failure.is_none())
            .map(|r| (r.setting, r.error))
            .collect()
    }

    /// The stepper ids, in order of first appearance.
    pub fn steppers(&self) -> Vec<String> {
        let mut ids: Vec<String> = Vec::new();
        for r in &self.rows {
            if !ids.contains(&r.stepper) {
                ids.push(r.stepper.clone());
            }
        }
        ids
    }

    /// The CSV text: [`CSV_HEADER`], then one line per row (numbers in the shortest text that
    /// parses back to the same value; a failed run's error is `inf`).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(64 * (self.rows.len() + 1));
        s.push_str(CSV_HEADER);
        s.push('\n');
        for r in &self.rows {
            s.push_str(&format!(
                "{},{},{:?},{:?},{},{},{:?}\n",
                self.model, r.stepper, r.setting, r.error, r.rhs_evals, r.steps, r.wall_seconds
            ));
        }
        s
    }
}

fn measure<P: ?Sized>(
    problem: &P,
    method: &dyn Method<P>,
    repeats: usize,
) -> Result<(RunOutput, Vec<f64>), WorkPrecisionError> {
    let (first, w0) = method.run(problem)?;
    let mut walls = vec![w0];
    for _ in 1..repeats {
        let (_, w) = method.run(problem)?;
        walls.push(w);
    }
    Ok((first, walls))
}

fn reference_run<P: Problem + ?Sized>(
    problem: &P,
    method: &dyn Method<P>,
) -> Result<Vec<f64>, WorkPrecisionError> {
    let (out, _) = method.run(problem)?;
    match out.failure {
        None => Ok(out.observables),
        Some(reason) => Err(WorkPrecisionError::Reference {
            stepper: method.stepper(),
            setting: method.setting(),
            reason,
        }),
    }
}

/// Runs every method on `problem` and measures its error and cost (see the module docs).
///
/// Errors: no methods, `repeats` = 0, a bad sample interval / count / width, a problem that
/// cannot build its system, or a failed reference run. A failed benchmark run is a row with
/// error +inf, not an error.
pub fn run_suite<P: Problem + ?Sized>(
    problem: &P,
    methods: &[Box<dyn Method<P> + '_>],
    reference: &Reference<'_, P>,
    options: &Options,
) -> Result<Suite, WorkPrecisionError> {
    if methods.is_empty() {
        return Err(WorkPrecisionError::BadCount {
            field: "methods",
            value: 0,
            reason: "at least one (stepper, setting) pair",
        });
    }
    if options.repeats == 0 {
        return Err(WorkPrecisionError::BadCount {
            field: "repeats",
            value: 0,
            reason: "at least one run",
        });
    }
    if problem.n_samples() == 0 {
        return Err(WorkPrecisionError::BadCount {
            field: "n_samples",
            value: 0,
            reason: "at least one sample",
        });
    }
    if problem.width() == 0 {
        return Err(WorkPrecisionError::BadCount {
            field: "width",
            value: 0,
            reason: "at least one observable per sample",
        });
    }
    positive("sample_interval", problem.sample_interval())?;
    positive("reference_ratio", options.reference_ratio)?;

    let fine = reference_run(problem, reference.fine.as_ref())?;
    let finer = reference_run(problem, reference.finer.as_ref())?;
    let exact = problem.exact();
    let fine_vs_finer = problem.error(&fine, &finer);
    let finer_vs_exact = exact.as_ref().map(|ex| problem.error(&finer, ex));
    let target: &[f64] = exact.as_deref().unwrap_or(&finer);

    let mut rows = Vec::with_capacity(methods.len());
    for m in methods {
        let (out, walls) = measure(problem, m.as_ref(), options.repeats)?;
        let error = if out.failure.is_some() {
            f64::INFINITY
        } else {
            let e = problem.error(&out.observables, target);
            if e.is_finite() {
                e
            } else {
                f64::INFINITY
            }
        };
        rows.push(Measurement {
            stepper: m.stepper(),
            setting: m.setting(),
            error,
            rhs_evals: out.rhs_evals,
            steps: out.steps,
            wall_seconds: median(&walls),
            wall_samples: walls,
            failure: out.failure,
        });
    }
    let smallest_error = rows
        .iter()
        .filter(|r| r.failure.is_none() && r.error.is_finite())
        .map(|r| r.error)
        .fold(f64::INFINITY, f64::min);
    let worst_ref = fine_vs_finer.max(finer_vs_exact.unwrap_or(0.0));
    let ratio = if smallest_error > 0.0 {
        worst_ref / smallest_error
    } else if worst_ref == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let threshold = options.reference_ratio;
    Ok(Suite {
        model: problem.name(),
        rows,
        reference: ReferenceCheck {
            stepper: reference.finer.stepper(),
            fine_setting: reference.fine.setting(),
            finer_setting: reference.finer.setting(),
            fine_vs_finer,
            finer_vs_exact,
            exact: exact.is_some(),
            smallest_error,
            ratio,
            threshold,
            passed: ratio.is_finite() && ratio <= threshold,
        },
    })
}

/// A closed-form test model ([`TestModel`]) as a problem of both kinds: observables are the
/// state (q, p) at t_k = k dt_sample, error [`max_abs_error`] (the max over samples of the
/// larger of |q - q_ref| [m or rad] and |p - p_ref| [m/s or rad/s]), exact observables from
/// [`TestModel::exact`] when it is known at every sample time (the pendulum: choose
/// dt_sample a multiple of its period).
#[derive(Debug, Clone, PartialEq)]
pub struct TestProblem<M> {
    /// The model in its initial state.
    pub model: M,
    /// Sample interval [s].
    pub interval: f64,
    /// Number of samples.
    pub samples: usize,
}

impl<M: TestModel + Clone> TestProblem<M> {
    /// `model` sampled every `interval` [s] (> 0), `samples` (>= 1) times; the model is reset
    /// to its initial state.
    pub fn new(mut model: M, interval: f64, samples: usize) -> Result<Self, WorkPrecisionError> {
        positive("interval", interval)?;
        if samples == 0 {
            return Err(WorkPrecisionError::BadCount {
                field: "samples",
                value: 0,
                reason: "at least one sample",
            });
        }
        model.reset();
        Ok(Self {
            model,
            interval,
            samples,
        })
    }
}

impl<M: TestModel + Clone> Problem for TestProblem<M> {
    fn name(&self) -> String {
        self.model.name().to_string()
    }
    fn sample_interval(&self) -> f64 {
        self.interval
    }
    fn n_samples(&self) -> usize {
        self.samples
    }
    fn width(&self) -> usize {
        2
    }
    fn exact(&self) -> Option<Vec<f64>> {
        let mut v = Vec::with_capacity(2 * self.samples);
        for k in 1..=self.samples {
            v.extend_from_slice(&self.model.exact(self.sample_time(k))?);
        }
        Some(v)
    }
}

impl<M: TestModel + Clone> SplitProblem for TestProblem<M> {
    type System = M;
    fn build_split(&self) -> Result<M, WorkPrecisionError> {
        let mut m = self.model.clone();
        m.reset();
        Ok(m)
    }
    fn observe_split(&self, sys: &mut M, _t: f64, out: &mut Vec<f64>) {
        out.extend_from_slice(&sys.state());
    }
}

impl<M: TestModel + Clone> OdeProblem for TestProblem<M> {
    type System = M;
    fn build_ode(&self) -> Result<(M, Vec<f64>), WorkPrecisionError> {
        let mut m = self.model.clone();
        m.reset();
        let y0 = m.initial_state().to_vec();
        Ok((m, y0))
    }
    fn observe_ode(&self, _t: f64, y: &[f64], out: &mut Vec<f64>) {
        out.extend_from_slice(&y[..2]);
    }
}

/// Steps per period of position Verlet in [`test_model_suite`].
pub const VERLET_STEPS_PER_PERIOD: [f64; 5] = [50.0, 100.0, 200.0, 400.0, 800.0];
/// Steps per period of PEFRL in [`test_model_suite`].
pub const PEFRL_STEPS_PER_PERIOD: [f64; 5] = [10.0, 20.0, 40.0, 80.0, 160.0];
/// Steps per period of RK4 in [`test_model_suite`] (on the pendulum, coarser steps are
/// pre-asymptotic: the local slope is 3.2 between T/80 and T/160).
pub const RK4_STEPS_PER_PERIOD: [f64; 4] = [160.0, 320.0, 640.0, 1280.0];
/// Relative tolerances of DOPRI5 (absolute tolerance 1e-3 rtol) in [`test_model_suite`] and
/// the bendprop ROM suite.
pub const DOPRI5_RTOLS: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// Relative tolerances of DOP853 (absolute tolerance 1e-3 rtol) in [`test_model_suite`].
pub const DOP853_RTOLS: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// Relative tolerances of Tsit5 (absolute tolerance 1e-3 rtol) in [`test_model_suite`].
pub const TSIT5_RTOLS: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// Relative tolerances of BS3 (absolute tolerance 1e-3 rtol) in [`test_model_suite`]: a
/// third-order method, used at loose tolerances.
pub const BS3_RTOLS: [f64; 6] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
/// Relative tolerances of Radau IIA order 5 (absolute tolerance 1e-3 rtol) in
/// [`test_model_suite`] and the bendprop ROM suite.
pub const RADAU5_RTOLS: [f64; 7] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
/// Relative tolerances (fine, finer) of the DOPRI5 reference of first-order problems
/// (absolute tolerance 1e-3 rtol).
pub const DOPRI5_REFERENCE_RTOLS: [f64; 2] = [1e-13, 1e-14];

/// The methods DOPRI5 at every tolerance of [`DOPRI5_RTOLS`] (atol = 1e-3 rtol).
pub fn dopri5_sweep<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Vec<Box<dyn Method<P> + 'a>>, WorkPrecisionError> {
    let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
    for rtol in DOPRI5_RTOLS {
        m.push(Box::new(Ode::dopri5(rtol, 1e-3 * rtol)?));
    }
    Ok(m)
}

/// The methods DOP853 at every tolerance of [`DOP853_RTOLS`] (atol = 1e-3 rtol).
pub fn dop853_sweep<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Vec<Box<dyn Method<P> + 'a>>, WorkPrecisionError> {
    let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
    for rtol in DOP853_RTOLS {
        m.push(Box::new(Ode::dop853(rtol, 1e-3 * rtol)?));
    }
    Ok(m)
}

/// The methods Tsit5 at every tolerance of [`TSIT5_RTOLS`] (atol = 1e-3 rtol).
pub fn tsit5_sweep<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Vec<Box<dyn Method<P> + 'a>>, WorkPrecisionError> {
    let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
    for rtol in TSIT5_RTOLS {
        m.push(Box::new(Ode::tsit5(rtol, 1e-3 * rtol)?));
    }
    Ok(m)
}

/// The methods BS3 at every tolerance of [`BS3_RTOLS`] (atol = 1e-3 rtol).
pub fn bs3_sweep<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Vec<Box<dyn Method<P> + 'a>>, WorkPrecisionError> {
    let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
    for rtol in BS3_RTOLS {
        m.push(Box::new(Ode::bs3(rtol, 1e-3 * rtol)?));
    }
    Ok(m)
}

/// The methods Radau5 at every tolerance of [`RADAU5_RTOLS`] (atol = 1e-3 rtol).
pub fn radau5_sweep<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Vec<Box<dyn Method<P> + 'a>>, WorkPrecisionError> {
    let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
    for rtol in RADAU5_RTOLS {
        m.push(Box::new(Ode::radau5(rtol, 1e-3 * rtol)?));
    }
    Ok(m)
}

/// The DOPRI5 reference at [`DOPRI5_REFERENCE_RTOLS`] (atol = 1e-3 rtol).
pub fn dopri5_reference<'a, P: OdeProblem + ?Sized + 'a>(
) -> Result<Reference<'a, P>, WorkPrecisionError> {
    let [fine, finer] = DOPRI5_REFERENCE_RTOLS;
    Ok(Reference::new(
        Ode::dopri5(fine, 1e-3 * fine)?,
        Ode::dopri5(finer, 1e-3 * finer)?,
    ))
}

/// Every stepper on a closed-form test model sampled at the first `periods` multiples of its
/// period T (the `oscillator` and `pendulum` suites of `bendprop work-precision`), in this
/// order: position Verlet at dt = T/n for n in [`VERLET_STEPS_PER_PERIOD`], PEFRL for
/// [`PEFRL_STEPS_PER_PERIOD`], RK4 for [`RK4_STEPS_PER_PERIOD`], DOPRI5 at [`DOPRI5_RTOLS`],
/// DOP853 at [`DOP853_RTOLS`], Tsit5 at [`TSIT5_RTOLS`], BS3 at [`BS3_RTOLS`], Radau5 at
/// [`RADAU5_RTOLS`] (finite-difference Jacobians: the test models supply none); errors
/// against the closed form, reference check with [`dopri5_reference`].
pub fn test_model_suite<M: TestModel + Clone + 'static>(
    model: M,
    periods: usize,
    options: &Options,
) -> Result<Suite, WorkPrecisionError> {
    let period = model.period();
    let problem = TestProblem::new(model, period, periods)?;
    let mut m: Vec<Box<dyn Method<TestProblem<M>>>> = Vec::new();
    for n in VERLET_STEPS_PER_PERIOD {
        m.push(Box::new(Split::new(super::POSITION_VERLET, period / n)?));
    }
    for n in PEFRL_STEPS_PER_PERIOD {
        m.push(Box::new(Split::new(super::PEFRL, period / n)?));
    }
    for n in RK4_STEPS_PER_PERIOD {
        m.push(Box::new(Ode::rk4(period / n)?));
    }
    m.extend(dopri5_sweep()?);
    m.extend(dop853_sweep()?);
    m.extend(tsit5_sweep()?);
    m.extend(bs3_sweep()?);
    m.extend(radau5_sweep()?);
    run_suite(&problem, &m, &dopri5_reference()?, options)
}
