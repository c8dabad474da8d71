//! The stepping solver: a [`Solver`] over an [`OdeSystem`] and a [`SolverMethod`], stepped by
//! the caller one accepted step at a time (diffsol's `OdeSolverMethod`: `step()`,
//! `interpolate(t)`, `set_stop_time(t)`), and [`integrate`], the one-call driver over it that
//! every built-in [`super::OdeStepper`] is.
//!
//! ```
//! use rod_core::integrate::test_models::HarmonicOscillator;
//! use rod_core::integrate::{Dopri5, SolverMethod, StepOutcome};
//!
//! let mut osc = HarmonicOscillator::new(1.0, 1.0, 0.0)?; // q = cos t
//! let mut solver = Dopri5::new(1e-10, 1e-12)?.solver(&mut osc, 0.0, &[1.0, 0.0])?;
//! solver.set_stop_time(2.0)?;
//! solver.add_tstops(&[0.5, 1.25])?; // steps land on these exactly
//! let mut y = [0.0; 2];
//! loop {
//!     match solver.step() {
//!         StepOutcome::Stepped { t } | StepOutcome::Breakpoint { t } => {
//!             // Dense output anywhere inside the step just taken.
//!             let (t_old, _) = solver.last_step();
//!             solver.interpolate(0.5 * (t_old + t), &mut y)?;
//!             assert!((y[0] - (0.5 * (t_old + t)).cos()).abs() < 1e-8);
//!         }
//!         StepOutcome::StopTime { t } => {
//!             assert_eq!(t, 2.0);
//!             break;
//!         }
//!         other => panic!("{other:?}"),
//!     }
//! }
//! assert!((solver.state()[0] - 2f64.cos()).abs() < 1e-8);
//! # Ok::<(), rod_core::RodError>(())
//! ```
//!
//! **Steps.** [`Solver::step`] takes one accepted step (the method's rejections inside) and
//! returns a [`StepOutcome`]. A step never passes the next *landing time*, the nearer of the
//! stop time ([`Solver::set_stop_time`]) and the next breakpoint ([`Solver::add_tstops`]): a
//! step that would reach within 1 % of it (adaptive) or within 1e-10 dt of it (fixed step) is
//! stretched or shortened to end on it exactly, so a kink of the right-hand side at a known
//! time is always a step boundary.
//!
//! **Events.** After each accepted step the event functions are checked for a sign change in
//! their [`super::EventDirection`]; the roots are located by Brent's method on the step's
//! interpolant and reported one per call, in time order, as [`StepOutcome::Event`]. A
//! non-terminal event leaves the step as it was (the next call reports the next event or the
//! step itself). A terminal event rewinds the solver to the root: [`Solver::t`] and
//! [`Solver::state`] are the event's, and the next [`Solver::step`] restarts from there (one
//! fresh right-hand side) without firing the same root again.
//!
//! **Dense output.** [`Solver::interpolate`] evaluates the method's continuous extension
//! anywhere in the last accepted step [t_old, t] (after a terminal event: [t_old, t_event]);
//! it returns the state itself at the step end, and an error outside.

use super::output::{check_call, invalid, EventDetector, EventHit, OutputGrid, Until};
use super::{EventDirection, Observer, OdeReport, OdeStepper, OdeStop, OdeSystem};
use crate::error::RodError;
use std::ops::ControlFlow;

/// Work counters of a solver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts (adaptive methods).
    pub rejected: usize,
    /// Calls of [`OdeSystem::rhs`] (event functions are not counted).
    pub rhs_evals: usize,
}

/// A one-step method the [`Solver`] can drive: one accepted step at a time, and the dense
/// output of the last one. Implemented by [`super::Rk4`], [`super::Dopri5`],
/// [`super::Dop853`], [`super::Tsit5`] and [`super::Bs3`]; a method of one's own implements
/// it to get events, breakpoints and the stop time for free. It is an [`OdeStepper`] (which
/// gives its id), whose `integrate` is [`integrate`] for every method of this module.
///
/// The solver calls [`SolverMethod::start`] once before the first step,
/// [`SolverMethod::step`] for each step, [`SolverMethod::restart`] after a terminal event
/// (the state was rewound to the root), and [`SolverMethod::prepare_dense`] once per step
/// before the first [`SolverMethod::dense`] of that step.
pub trait SolverMethod: OdeStepper + Clone {
    /// Per-run state: stage buffers, step size, controller memory.
    type State;
    /// Classical order of the propagated solution.
    fn order(&self) -> u32;
    /// Checks the method's settings (the error names the field and carries the value).
    fn validate(&self) -> Result<(), RodError>;
    /// Buffers for a run of `sys` starting at `t0` (allocated once per run).
    fn new_state<S: OdeSystem + ?Sized>(&self, sys: &S, t0: f64) -> Self::State;
    /// Begins at (t, y): the first derivative and the first step size.
    fn start<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Self::State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop>;
    /// Begins again at (t, y) after the solver was rewound there (a terminal event), keeping
    /// the step size.
    fn restart<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Self::State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop>;
    /// One accepted step from (t, y), not past `landing` (ending on it exactly when it gets
    /// close, see the module docs; `f64::INFINITY` for none): writes y_new and returns t_new.
    /// Counts rejections and rhs calls in `stats` (the solver counts the accepted step). An
    /// error leaves (t, y) as the last good state.
    fn step<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Self::State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        y_new: &mut [f64],
        landing: f64,
        stats: &mut SolverStats,
    ) -> Result<f64, OdeStop>;
    /// Prepares the dense output of the last accepted step from y_old to y_new (extra stages,
    /// if the method needs any, counted in `stats`).
    fn prepare_dense<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Self::State,
        sys: &mut S,
        y_old: &[f64],
        y_new: &[f64],
        stats: &mut SolverStats,
    );
    /// The dense output at time `s` of the last accepted step from y_old to y_new.
    fn dense(&self, st: &Self::State, y_old: &[f64], y_new: &[f64], s: f64, out: &mut [f64]);
    /// The step size the next attempt will use [s].
    fn step_size(&self, st: &Self::State) -> f64;

    /// A [`Solver`] of this method over `sys` from (t0, y0) (see [`Solver::new`]).
    fn solver<'a, S: OdeSystem + ?Sized>(
        self,
        sys: &'a mut S,
        t0: f64,
        y0: &[f64],
    ) -> Result<Solver<'a, S, Self>, RodError>
    where
        Self: Sized,
    {
        Solver::new(self, sys, t0, y0)
    }
}

/// An event reported by [`Solver::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Index k of the event function g_k.
    pub index: usize,
    /// Located time of the root [s] (its state: [`Solver::event_state`]).
    pub t: f64,
    /// The sign change found ([`EventDirection::Falling`] or [`EventDirection::Rising`]).
    pub crossing: EventDirection,
    /// A terminal event: the solver was rewound to `t`.
    pub terminal: bool,
}

impl From<EventHit> for Event {
    fn from(h: EventHit) -> Self {
        Self {
            index: h.index,
            t: h.t,
            crossing: h.crossing,
            terminal: h.terminal,
        }
    }
}

/// What one call of [`Solver::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum StepOutcome {
    /// An accepted step ended at `t` [s].
    Stepped {
        /// End of the step [s].
        t: f64,
    },
    /// An accepted step ended exactly on a breakpoint of [`Solver::add_tstops`].
    Breakpoint {
        /// The breakpoint [s].
        t: f64,
    },
    /// An accepted step ended exactly on the stop time of [`Solver::set_stop_time`], which is
    /// then cleared (stepping on continues without one).
    StopTime {
        /// The stop time [s].
        t: f64,
    },
    /// An event was located in the last accepted step (no new step was taken by this call).
    Event(Event),
    /// No step could be taken: [`OdeStop::StepSizeFloor`], [`OdeStop::NonFinite`],
    /// [`OdeStop::MaxSteps`] (then every further call returns the same) or
    /// [`OdeStop::Interrupted`] (polled anew on every call). The state is the last good one.
    Failed(OdeStop),
}

/// Which end outcome the current step reports once its queued events are out.
#[derive(Debug, Clone, Copy, PartialEq)]
enum StepEnd {
    Stepped,
    Breakpoint,
    StopTime,
}

/// A stepping ODE solver: a method over a borrowed system from (t0, y0) (see the module
/// docs). Nothing is allocated per step.
pub struct Solver<'a, S: OdeSystem + ?Sized, M: SolverMethod> {
    sys: &'a mut S,
    method: M,
    st: M::State,
    stats: SolverStats,
    started: bool,
    /// Start of the last accepted step and its state.
    t_old: f64,
    y_old: Vec<f64>,
    /// End of the last accepted step (the current time unless rewound) and its state.
    t: f64,
    y: Vec<f64>,
    /// Scratch for the next step's result.
    y_next: Vec<f64>,
    dense_ready: bool,
    stop_time: Option<f64>,
    /// The next landing time, min(stop time, next breakpoint) (infinite for none).
    landing: f64,
    /// Breakpoints, ascending; `next_tstop` indexes the first not yet reached.
    tstops: Vec<f64>,
    next_tstop: usize,
    events: EventDetector,
    has_events: bool,
    /// Events of the last step still to report (`pending[pending_pos..]`), then `end`.
    pending: Vec<EventHit>,
    pending_pos: usize,
    end: Option<StepEnd>,
    /// Set after a terminal event: the solver stands at (t_event, y_event).
    rewound: Option<EventHit>,
    /// State at the last reported event.
    y_event: Vec<f64>,
    failed: Option<OdeStop>,
    /// Something other than a plain step is due (pending events, a failure, the start, a
    /// restart): the fast path of [`Solver::step`] skips those checks otherwise.
    irregular: bool,
}

impl<'a, S: OdeSystem + ?Sized, M: SolverMethod> Solver<'a, S, M> {
    /// A solver of `method` over `sys` from (t0, y0). Checks the method's settings, t0 finite,
    /// y0 of length `sys.dim()` and finite; evaluates the event functions at t0. The first
    /// right-hand side is evaluated by the first [`Solver::step`].
    pub fn new(method: M, sys: &'a mut S, t0: f64, y0: &[f64]) -> Result<Self, RodError> {
        method.validate()?;
        crate::error::finite("t0", t0)?;
        if y0.len() != sys.dim() {
            return Err(RodError::BadInput {
                field: "y0",
                reason: format!("length {} != system dimension {}", y0.len(), sys.dim()),
            });
        }
        if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
            return Err(RodError::BadInput {
                field: "y0",
                reason: format!("component {i} is {}", y0[i]),
            });
        }
        Ok(Self::new_unchecked(method, sys, t0, y0))
    }

    fn new_unchecked(method: M, sys: &'a mut S, t0: f64, y0: &[f64]) -> Self {
        let n = y0.len();
        let st = method.new_state(&*sys, t0);
        let mut events = EventDetector::new(&*sys);
        events.start(sys, t0, y0);
        let n_events = sys.n_events();
        Self {
            sys,
            method,
            st,
            stats: SolverStats::default(),
            started: false,
            t_old: t0,
            y_old: y0.to_vec(),
            t: t0,
            y: y0.to_vec(),
            y_next: vec![0.0; n],
            dense_ready: false,
            stop_time: None,
            landing: f64::INFINITY,
            tstops: Vec::new(),
            next_tstop: 0,
            has_events: !events.is_empty(),
            events,
            pending: Vec::with_capacity(n_events),
            pending_pos: 0,
            end: None,
            rewound: None,
            y_event: vec![0.0; n],
            failed: None,
            irregular: true,
        }
    }

    /// The current time [s]: the end of the last step, or the root of a terminal event.
    pub fn t(&self) -> f64 {
        match self.rewound {
            Some(hit) => hit.t,
            None => self.t,
        }
    }

    /// The current state (at [`Solver::t`]).
    pub fn state(&self) -> &[f64] {
        if self.rewound.is_some() {
            &self.y_event
        } else {
            &self.y
        }
    }

    /// The state at the last event reported by [`Solver::step`].
    pub fn event_state(&self) -> &[f64] {
        &self.y_event
    }

    /// The last accepted step [t_old, t] [s] (t = t0 = t_old before the first step; after a
    /// terminal event t is the event time).
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_old, self.t())
    }

    /// Work done so far.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// The step size the method will try next [s] (before the first step: 0 for an adaptive
    /// method whose initial step is still to be guessed).
    pub fn step_size(&self) -> f64 {
        self.method.step_size(&self.st)
    }

    /// The method.
    pub fn method(&self) -> &M {
        &self.method
    }

    /// The system.
    pub fn system(&self) -> &S {
        self.sys
    }

    /// The system, mutably (e.g. to change a parameter between steps). The change takes
    /// effect from the next stage evaluation: the FSAL methods reuse the derivative at the end
    /// of the last step as the first stage of the next one.
    pub fn system_mut(&mut self) -> &mut S {
        self.sys
    }

    /// The stop time [s], if any.
    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }

    /// Makes the solver land exactly on `t` [s] (finite, not before [`Solver::t`]) and report
    /// [`StepOutcome::StopTime`] there; replaces any previous stop time.
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), RodError> {
        crate::error::finite("stop_time", t)?;
        if t < self.t() {
            return Err(RodError::OutOfRange {
                field: "stop_time",
                value: t,
                range: "[current time, inf)",
            });
        }
        self.stop_time = Some(t);
        self.update_landing();
        Ok(())
    }

    /// Clears the stop time.
    pub fn clear_stop_time(&mut self) {
        self.stop_time = None;
        self.update_landing();
    }

    /// Adds breakpoints [s] (each finite): every step ends exactly on each breakpoint after
    /// the current time, never steps over it, and reports [`StepOutcome::Breakpoint`] there.
    /// Times at or before the current time are ignored. Allocates (call it before stepping).
    pub fn add_tstops(&mut self, times: &[f64]) -> Result<(), RodError> {
        for &t in times {
            crate::error::finite("tstop", t)?;
        }
        let now = self.t();
        self.tstops.drain(..self.next_tstop);
        self.next_tstop = 0;
        self.tstops
            .extend(times.iter().copied().filter(|&t| t > now));
        self.tstops.sort_by(f64::total_cmp);
        self.tstops.dedup_by(|a, b| a.to_bits() == b.to_bits());
        self.update_landing();
        Ok(())
    }

    /// The breakpoints not yet reached [s].
    pub fn tstops(&self) -> &[f64] {
        &self.tstops[self.next_tstop..]
    }

    /// Dense output at `t` [s] inside the last accepted step [t_old, t_end] (see
    /// [`Solver::last_step`]), into `y` (length dim): the method's continuous extension, the
    /// state itself at the step end. Errors: `t` outside the step (or not finite), or a wrong
    /// length of `y`.
    pub fn interpolate(&mut self, t: f64, y: &mut [f64]) -> Result<(), RodError> {
        if y.len() != self.y.len() {
            return Err(RodError::BadInput {
                field: "y",
                reason: format!("length {} != system dimension {}", y.len(), self.y.len()),
            });
        }
        let t_hi = self.t();
        if !(t >= self.t_old && t <= t_hi) {
            return Err(RodError::OutOfRange {
                field: "t",
                value: t,
                range: "the last accepted step [t_old, t]",
            });
        }
        self.value(t, y);
        Ok(())
    }

    /// The dense output at s in [t_old, t()], the state itself at t().
    fn value(&mut self, s: f64, out: &mut [f64]) {
        if s >= self.t() {
            out.copy_from_slice(self.state());
        } else {
            self.ensure_dense();
            self.method.dense(&self.st, &self.y_old, &self.y, s, out);
        }
    }

    fn ensure_dense(&mut self) {
        if !self.dense_ready {
            self.method.prepare_dense(
                &mut self.st,
                self.sys,
                &self.y_old,
                &self.y,
                &mut self.stats,
            );
            self.dense_ready = true;
        }
    }

    /// Recomputes the next landing time: the nearer of the stop time and the next breakpoint.
    fn update_landing(&mut self) {
        let tstop = self
            .tstops
            .get(self.next_tstop)
            .copied()
            .unwrap_or(f64::INFINITY);
        self.landing = self.stop_time.map_or(tstop, |s| s.min(tstop));
    }

    /// A step reached the landing time `t_new`: which one it was, and the next landing time.
    fn reach_landing(&mut self, t_new: f64) -> StepEnd {
        let end = if self.stop_time == Some(t_new) {
            self.stop_time = None;
            StepEnd::StopTime
        } else {
            StepEnd::Breakpoint
        };
        while self
            .tstops
            .get(self.next_tstop)
            .is_some_and(|&b| b <= t_new)
        {
            self.next_tstop += 1;
        }
        self.update_landing();
        end
    }

    /// Takes one accepted step, or reports the next pending event of the last one (see the
    /// module docs and [`StepOutcome`]).
    #[allow(clippy::float_cmp)]
    pub fn step(&mut self) -> StepOutcome {
        if self.irregular {
            // Events of the last step, then the step itself; a sticky failure.
            if self.pending_pos < self.pending.len() {
                let hit = self.pending[self.pending_pos];
                self.pending_pos += 1;
                let mut y_event = std::mem::take(&mut self.y_event);
                self.value(hit.t, &mut y_event);
                self.y_event = y_event;
                return self.report_event(hit);
            }
            if let Some(end) = self.end.take() {
                return self.end_outcome(end);
            }
            if let Some(stop) = self.failed {
                return StepOutcome::Failed(stop);
            }
        }
        if self.sys.interrupted() {
            return StepOutcome::Failed(OdeStop::Interrupted);
        }
        if self.irregular {
            if !self.started {
                self.started = true;
                if let Err(stop) =
                    self.method
                        .start(&mut self.st, self.sys, self.t, &self.y, &mut self.stats)
                {
                    return self.fail(stop);
                }
            }
            if let Some(hit) = self.rewound.take() {
                self.y.copy_from_slice(&self.y_event);
                self.t = hit.t;
                self.t_old = hit.t;
                self.y_old.copy_from_slice(&self.y);
                self.dense_ready = false;
                self.events.restart(self.sys, self.t, &self.y, &hit);
                while self
                    .tstops
                    .get(self.next_tstop)
                    .is_some_and(|&b| b <= hit.t)
                {
                    self.next_tstop += 1;
                }
                self.update_landing();
                if let Err(stop) =
                    self.method
                        .restart(&mut self.st, self.sys, self.t, &self.y, &mut self.stats)
                {
                    return self.fail(stop);
                }
            }
            self.irregular = false;
        }
        let landing = self.landing;
        if landing == self.t && self.stop_time == Some(landing) {
            // A stop time set at the current time.
            self.stop_time = None;
            self.update_landing();
            return StepOutcome::StopTime { t: landing };
        }
        let t_new = match self.method.step(
            &mut self.st,
            self.sys,
            self.t,
            &self.y,
            &mut self.y_next,
            landing,
            &mut self.stats,
        ) {
            Ok(t_new) => t_new,
            Err(stop) => return self.fail(stop),
        };
        self.stats.steps += 1;
        self.dense_ready = false;
        self.t_old = self.t;
        self.t = t_new;
        std::mem::swap(&mut self.y_old, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_next);

        let end = if t_new >= landing {
            self.reach_landing(t_new)
        } else {
            StepEnd::Stepped
        };

        if self.has_events && self.events.check(self.sys, t_new, &self.y) {
            self.ensure_dense();
            let (method, st, y_old, y) = (&self.method, &self.st, &self.y_old, &self.y);
            let interp = |s: f64, out: &mut [f64]| method.dense(st, y_old, y, s, out);
            let hits = self.events.locate(self.sys, self.t_old, t_new, interp);
            self.pending.clear();
            self.pending.extend_from_slice(hits);
            self.pending_pos = 0;
            self.irregular = true;
            let terminal = self.pending.last().is_some_and(|h| h.terminal);
            if terminal {
                // The step is cut at the terminal event: a stop time or breakpoint it reached
                // is reached again by the steps after the restart.
                if end == StepEnd::StopTime {
                    self.stop_time = Some(t_new);
                }
                self.restore_tstops(t_new);
                self.update_landing();
                self.end = None;
            } else {
                self.end = Some(end);
            }
            return self.step();
        }
        self.end_outcome(end)
    }

    fn end_outcome(&self, end: StepEnd) -> StepOutcome {
        match end {
            StepEnd::Stepped => StepOutcome::Stepped { t: self.t },
            StepEnd::Breakpoint => StepOutcome::Breakpoint { t: self.t },
            StepEnd::StopTime => StepOutcome::StopTime { t: self.t },
        }
    }

    /// Breakpoints passed by a step that a terminal event cut short are pending again.
    fn restore_tstops(&mut self, t_new: f64) {
        while self.next_tstop > 0 && self.tstops[self.next_tstop - 1] <= t_new {
            let b = self.tstops[self.next_tstop - 1];
            if b <= self.t_old {
                break;
            }
            self.next_tstop -= 1;
        }
    }

    fn report_event(&mut self, hit: EventHit) -> StepOutcome {
        if hit.terminal {
            self.rewound = Some(hit);
            self.pending.clear();
            self.pending_pos = 0;
        }
        StepOutcome::Event(hit.into())
    }

    fn fail(&mut self, stop: OdeStop) -> StepOutcome {
        if stop != OdeStop::Interrupted {
            self.failed = Some(stop);
            self.irregular = true;
        }
        StepOutcome::Failed(stop)
    }
}

/// The one-call path: integrates `sys` from (t0, y0) to `t_end` with `method` through a
/// [`Solver`], sampling `obs` on the grid t0 + k dt_out (the contract of
/// [`super::OdeStepper`]). Every built-in stepper's `integrate` is this function.
pub fn integrate<M, S, O>(
    method: &M,
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
    dt_out: f64,
    obs: &mut O,
) -> OdeReport
where
    M: SolverMethod,
    S: OdeSystem + ?Sized,
    O: Observer + ?Sized,
{
    if method.validate().is_err() || !check_call(sys.dim(), t0, y0, t_end, dt_out) {
        return invalid(t0, y0);
    }
    let mut grid = OutputGrid::new_unchecked(y0.len(), t0, t_end, dt_out);
    let mut solver = Solver::new_unchecked(method.clone(), sys, t0, y0);
    let report = |stop: OdeStop, t: f64, y: &[f64], s: SolverStats| OdeReport {
        stop,
        t_reached: t,
        y: y.to_vec(),
        steps: s.steps,
        rejected: s.rejected,
        rhs_evals: s.rhs_evals,
    };
    if grid.start(obs, y0).is_break() {
        return report(OdeStop::Observer, t0, y0, solver.stats);
    }
    if t_end <= t0 {
        return report(OdeStop::Completed, t0, y0, solver.stats);
    }
    solver.stop_time = Some(t_end);
    solver.update_landing();
    loop {
        let outcome = solver.step();
        let until = match outcome {
            StepOutcome::Stepped { t } | StepOutcome::Breakpoint { t } => Until::Through(t),
            StepOutcome::StopTime { t } => Until::Before(t),
            StepOutcome::Event(e) => Until::Before(e.t),
            StepOutcome::Failed(stop) => {
                grid.finish(obs, solver.t(), solver.state());
                return report(stop, solver.t(), solver.state(), solver.stats);
            }
        };
        // Grid samples of the step (strictly before a stop or an event), from the dense
        // output; the step-end state itself at the step end.
        if let ControlFlow::Break(tk) =
            grid.samples(obs, until, |s, out| solver.dense_sample(s, out))
        {
            return report(OdeStop::Observer, tk, grid.last_sample(), solver.stats);
        }
        match outcome {
            StepOutcome::StopTime { t } => {
                grid.deliver_final(obs, t, solver.state());
                return report(OdeStop::Completed, t, solver.state(), solver.stats);
            }
            StepOutcome::Event(e) if e.terminal => {
                let y = solver.state();
                let _ = obs.event(e.index, e.t, y);
                grid.deliver_final(obs, e.t, y);
                let stop = OdeStop::Event {
                    index: e.index,
                    t: e.t,
                };
                return report(stop, e.t, y, solver.stats);
            }
            StepOutcome::Event(e) if obs.event(e.index, e.t, &solver.y_event).is_break() => {
                return report(OdeStop::Observer, e.t, &solver.y_event, solver.stats);
            }
            _ => {}
        }
    }
}

impl<S: OdeSystem + ?Sized, M: SolverMethod> Solver<'_, S, M> {
    /// A grid sample in the last step: the dense output, the step-end state at the step end
    /// (the samples of [`integrate`] lie in the step by construction).
    #[inline]
    fn dense_sample(&mut self, s: f64, out: &mut [f64]) {
        self.value(s, out);
    }
}
