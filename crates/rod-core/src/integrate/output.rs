//! The observer contract as public pieces: output-grid sampling and event location on a step's
//! interpolant, for every stepper that can give, after each accepted step, the quadruple
//! (t_old, t_new, y_new, interpolant on [t_old, t_new]).
//!
//! - [`OutputGrid`] delivers the samples t0, t0 + dt_out, t0 + 2 dt_out, ... from the
//!   interpolant (they never force or shorten a step), the first at t0 and the last at the
//!   stop (t_end, an event or a failure), each exactly once;
//! - [`EventDetector`] evaluates the event functions g_k at each step end, finds the sign
//!   changes in each function's [`EventDirection`] and locates their roots by Brent's method
//!   on the interpolant, ordered in time and cut after the first terminal one;
//! - [`StepOutput`] joins the two behind one call per step, [`StepOutput::after_step`]: a
//!   stepper of one's own gets the whole contract of [`super::OdeStepper`] from it (example
//!   below). The built-in methods use the same two pieces through [`super::Solver`] and
//!   [`super::solver::integrate`].
//!
//! Buffers are allocated once per integration (in the constructors); nothing here allocates
//! per step.
//!
//! # Example: a user's own stepper (Heun's method) with samples and events for free
//!
//! ```
//! use rod_core::integrate::output::{Outcome, StepOutput};
//! use rod_core::integrate::test_models::FallingBody;
//! use rod_core::integrate::{OdeStop, OdeSystem};
//! use std::ops::ControlFlow;
//!
//! let mut body = FallingBody::new(9.81)?; // event g = height, falling, terminal
//! let (t0, t_end, dt, dt_out): (f64, f64, f64, f64) = (0.0, 10.0, 0.01, 0.1);
//! let mut y = vec![2.0, 3.0];
//! let mut samples = Vec::new();
//! let mut obs = |t: f64, y: &[f64]| {
//!     samples.push((t, y[0]));
//!     ControlFlow::Continue(())
//! };
//! let mut out = StepOutput::new(&body, t0, t_end, dt_out)?;
//! assert_eq!(out.start(&mut body, &mut obs, &y), Outcome::Continue);
//! let (mut f0, mut f1, mut y1) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
//! let mut t = t0;
//! let stop = loop {
//!     let h = dt.min(t_end - t);
//!     body.rhs(t, &y, &mut f0);
//!     let pred: Vec<f64> = (0..2).map(|i| y[i] + h * f0[i]).collect();
//!     body.rhs(t + h, &pred, &mut f1);
//!     for i in 0..2 {
//!         y1[i] = y[i] + 0.5 * h * (f0[i] + f1[i]);
//!     }
//!     // The step's interpolant: linear is enough for this sketch.
//!     let (ya, yb, ta) = (y.clone(), y1.clone(), t);
//!     let interp = |s: f64, o: &mut [f64]| {
//!         let th = (s - ta) / h;
//!         for i in 0..2 {
//!             o[i] = ya[i] + th * (yb[i] - ya[i]);
//!         }
//!     };
//!     let t_new = if t_end - t <= dt { t_end } else { t + h };
//!     if let Outcome::Stop { stop, .. } = out.after_step(&mut body, &mut obs, t, t_new, &y1, interp) {
//!         break stop;
//!     }
//!     y.copy_from_slice(&y1);
//!     t = t_new;
//! };
//! let OdeStop::Event { index: 0, t: t_hit } = stop else { panic!("{stop:?}") };
//! assert!((t_hit - body.impact_time(2.0, 3.0)).abs() < 1e-3);
//! // First sample at t0, the grid in between, the last one at the event.
//! assert_eq!(samples[0].0, 0.0);
//! assert_eq!(samples.last().unwrap().0, t_hit);
//! assert_eq!(samples.len(), (t_hit / dt_out).floor() as usize + 2);
//! # Ok::<(), rod_core::RodError>(())
//! ```

use super::{EventAction, EventDirection, Observer, OdeReport, OdeStop, OdeSystem};
use crate::error::RodError;
use std::ops::ControlFlow;

/// Checks the arguments common to every [`super::OdeStepper::integrate`] call.
pub(crate) fn check_call(dim: usize, t0: f64, y0: &[f64], t_end: f64, dt_out: f64) -> bool {
    t0.is_finite()
        && t_end.is_finite()
        && t_end >= t0
        && dt_out > 0.0
        && y0.len() == dim
        && y0.iter().all(|v| v.is_finite())
}

/// The report of a refused call.
pub(crate) fn invalid(t0: f64, y0: &[f64]) -> OdeReport {
    OdeReport {
        stop: OdeStop::InvalidInput,
        t_reached: t0,
        y: y0.to_vec(),
        steps: 0,
        rejected: 0,
        rhs_evals: 0,
    }
}

/// True when every entry is finite.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Checks a time span and an output interval: t0 and t_end finite, t_end >= t0, dt_out > 0.
fn check_span(t0: f64, t_end: f64, dt_out: f64) -> Result<(), RodError> {
    crate::error::finite("t0", t0)?;
    crate::error::finite("t_end", t_end)?;
    if t_end < t0 {
        return Err(RodError::OutOfRange {
            field: "t_end",
            value: t_end,
            range: "[t0, inf)",
        });
    }
    if dt_out.is_nan() || dt_out <= 0.0 {
        return Err(RodError::NotPositive {
            field: "dt_out",
            value: dt_out,
        });
    }
    Ok(())
}

/// Which grid samples of a step [`OutputGrid::samples`] delivers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// Every grid time t_k <= t (an ordinary step ending at t).
    Through(f64),
    /// Every grid time t_k < t - tol (the step ends the run at t, or an event lies at t: the
    /// sample at t itself is the final sample or the event). tol = 1e-9 min(dt_out, span).
    Before(f64),
}

/// The output grid t0 + k dt_out (k = 0, 1, ...) of one integration from t0 to t_end, and the
/// bookkeeping that delivers each sample once: grid times within tol = 1e-9 min(dt_out, t_end -
/// t0) of t_end are left to the final sample.
#[derive(Debug, Clone)]
pub struct OutputGrid {
    t0: f64,
    t_end: f64,
    dt_out: f64,
    /// Index of the next grid sample t0 + k dt_out not yet delivered.
    next_k: u64,
    tol: f64,
    /// Time of the last delivered sample.
    last_t: f64,
    /// The last interpolated sample (the state of a sample the observer broke at).
    y: Vec<f64>,
}

impl OutputGrid {
    /// The grid of a run of a system of dimension `n` from `t0` to `t_end` (finite,
    /// `t_end >= t0`) with output interval `dt_out` > 0 (`f64::INFINITY`: only the first and
    /// the final sample).
    pub fn new(n: usize, t0: f64, t_end: f64, dt_out: f64) -> Result<Self, RodError> {
        check_span(t0, t_end, dt_out)?;
        Ok(Self::new_unchecked(n, t0, t_end, dt_out))
    }

    pub(crate) fn new_unchecked(n: usize, t0: f64, t_end: f64, dt_out: f64) -> Self {
        let span = t_end - t0;
        Self {
            t0,
            t_end,
            dt_out,
            next_k: 1,
            tol: 1e-9 * dt_out.min(span.max(f64::MIN_POSITIVE)),
            last_t: f64::NEG_INFINITY,
            y: vec![0.0; n],
        }
    }

    /// The end of the span, t_end [s].
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// Time of the last sample delivered (-inf before the first).
    pub fn last_t(&self) -> f64 {
        self.last_t
    }

    /// The state of the last grid sample interpolated by [`OutputGrid::samples`] (after a
    /// `Break`: the sample the observer stopped at).
    pub fn last_sample(&self) -> &[f64] {
        &self.y
    }

    /// Delivers the first sample (t0, y0).
    pub fn start<O: Observer + ?Sized>(&mut self, obs: &mut O, y0: &[f64]) -> ControlFlow<()> {
        self.last_t = self.t0;
        obs.observe(self.t0, y0)
    }

    #[inline]
    fn grid(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.dt_out
    }

    /// Delivers the grid samples of one accepted step that lie in `until` (and before t_end -
    /// tol), each evaluated by `interp(t_k, out)`, the step's interpolant (which must return
    /// the step-end state itself at the step end). Stops at the first sample the observer
    /// breaks at: `Break(t_k)`, its state in [`OutputGrid::last_sample`].
    pub fn samples<O, F>(&mut self, obs: &mut O, until: Until, mut interp: F) -> ControlFlow<f64>
    where
        O: Observer + ?Sized,
        F: FnMut(f64, &mut [f64]),
    {
        loop {
            let tk = self.grid(self.next_k);
            let inside = match until {
                Until::Before(t_limit) => tk < t_limit - self.tol && tk < self.t_end - self.tol,
                Until::Through(t_new) => tk <= t_new && tk < self.t_end - self.tol,
            };
            if !inside {
                return ControlFlow::Continue(());
            }
            self.next_k += 1;
            interp(tk, &mut self.y);
            self.last_t = tk;
            if obs.observe(tk, &self.y).is_break() {
                return ControlFlow::Break(tk);
            }
        }
    }

    /// Delivers the final sample (t, y) of a run that ended at the end time or at an event; a
    /// `Break` there changes nothing (the run ends anyway).
    pub fn deliver_final<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64, y: &[f64]) {
        self.last_t = t;
        let _ = obs.observe(t, y);
    }

    /// Delivers the final state (t, y) of a run that stopped for another reason (a failure,
    /// an interruption), unless a sample at `t` was already delivered.
    pub fn finish<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64, y: &[f64]) {
        if t > self.last_t {
            // The run stops anyway; a Break here changes nothing.
            let _ = obs.observe(t, y);
            self.last_t = t;
        }
    }
}

/// One located event: function `index`, its root `t` [s], which way g crossed, and whether it
/// stops the integration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit {
    /// Index k of the event function.
    pub index: usize,
    /// Located time of the root [s].
    pub t: f64,
    /// The sign change found: [`EventDirection::Falling`] (g from > 0 to <= 0) or
    /// [`EventDirection::Rising`] (from < 0 to >= 0).
    pub crossing: EventDirection,
    /// [`EventAction::Terminal`] for this function.
    pub terminal: bool,
}

/// Event detection and location for one integration: g_k at every step end, the sign changes
/// in each function's direction, roots by Brent's method on the step's interpolant.
///
/// A function fires in a step [t_old, t_new] when it changes sign in its direction between
/// g_k(t_old) and g_k(t_new) (Falling: g_old > 0 and g_new <= 0; Rising: g_old < 0 and
/// g_new >= 0; Either: one of the two). A function that starts exactly at 0 does not fire until
/// it has left 0. The root is found on the interpolant to about 1e-13 relative in t (Brent,
/// bracket below 4 eps |t| + 1e-15 (t_new - t_old)).
#[derive(Debug, Clone)]
pub struct EventDetector {
    directions: Vec<EventDirection>,
    terminal: Vec<bool>,
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    g_tmp: Vec<f64>,
    y_tmp: Vec<f64>,
    /// Functions that crossed in the last checked step.
    crossed: Vec<(usize, EventDirection)>,
    hits: Vec<EventHit>,
}

impl EventDetector {
    /// The detector for `sys`'s event functions (their directions and actions are read here).
    pub fn new<S: OdeSystem + ?Sized>(sys: &S) -> Self {
        let m = sys.n_events();
        Self {
            directions: (0..m).map(|k| sys.event_direction(k)).collect(),
            terminal: (0..m)
                .map(|k| sys.event_action(k) == EventAction::Terminal)
                .collect(),
            g_old: vec![0.0; m],
            g_new: vec![0.0; m],
            g_tmp: vec![0.0; m],
            y_tmp: vec![0.0; sys.dim()],
            crossed: Vec::with_capacity(m),
            hits: Vec::with_capacity(m),
        }
    }

    /// No event functions.
    pub fn is_empty(&self) -> bool {
        self.g_old.is_empty()
    }

    /// Evaluates the event functions at the start (t0, y0).
    pub fn start<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t0: f64, y0: &[f64]) {
        if !self.is_empty() {
            sys.events(t0, y0, &mut self.g_old);
        }
    }

    /// Evaluates the event functions at the end (t_new, y_new) of an accepted step and finds
    /// the functions that changed sign in their direction. Returns true when some did: then
    /// call [`EventDetector::locate`] (with the step's interpolant); otherwise the end values
    /// become the start values of the next step.
    #[inline]
    pub fn check<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t_new: f64, y_new: &[f64]) -> bool {
        if self.is_empty() {
            return false;
        }
        self.crossed.clear();
        self.hits.clear();
        sys.events(t_new, y_new, &mut self.g_new);
        for k in 0..self.g_new.len() {
            let (a, b) = (self.g_old[k], self.g_new[k]);
            let falling = a > 0.0 && b <= 0.0;
            let rising = a < 0.0 && b >= 0.0;
            let fired = match self.directions[k] {
                EventDirection::Falling => falling.then_some(EventDirection::Falling),
                EventDirection::Rising => rising.then_some(EventDirection::Rising),
                EventDirection::Either => {
                    if falling {
                        Some(EventDirection::Falling)
                    } else if rising {
                        Some(EventDirection::Rising)
                    } else {
                        None
                    }
                }
            };
            if let Some(c) = fired {
                self.crossed.push((k, c));
            }
        }
        if self.crossed.is_empty() {
            std::mem::swap(&mut self.g_old, &mut self.g_new);
            false
        } else {
            true
        }
    }

    /// Locates the roots of the crossings found by the last [`EventDetector::check`] on the
    /// step's interpolant `interp` over [t_old, t_new], and returns them ordered by time (ties
    /// by index), cut after the first terminal one. The end values become the start values of
    /// the next step.
    pub fn locate<S, F>(&mut self, sys: &mut S, t_old: f64, t_new: f64, interp: F) -> &[EventHit]
    where
        S: OdeSystem + ?Sized,
        F: Fn(f64, &mut [f64]),
    {
        self.hits.clear();
        let xtol = 1e-15 * (t_new - t_old);
        for &(k, crossing) in &self.crossed {
            let (g_tmp, y_tmp) = (&mut self.g_tmp, &mut self.y_tmp);
            let te = match crossing {
                EventDirection::Rising => {
                    let mut g_of = |t: f64| {
                        interp(t, y_tmp);
                        sys.events(t, y_tmp, g_tmp);
                        -g_tmp[k]
                    };
                    brent(
                        &mut g_of,
                        t_old,
                        t_new,
                        -self.g_old[k],
                        -self.g_new[k],
                        xtol,
                    )
                }
                _ => {
                    let mut g_of = |t: f64| {
                        interp(t, y_tmp);
                        sys.events(t, y_tmp, g_tmp);
                        g_tmp[k]
                    };
                    brent(&mut g_of, t_old, t_new, self.g_old[k], self.g_new[k], xtol)
                }
            };
            let hit = EventHit {
                index: k,
                t: te,
                crossing,
                terminal: self.terminal[k],
            };
            // Insertion by time, stable for ties (the lower index first).
            let pos = self
                .hits
                .iter()
                .position(|h| te < h.t)
                .unwrap_or(self.hits.len());
            self.hits.insert(pos, hit);
        }
        if let Some(first_terminal) = self.hits.iter().position(|h| h.terminal) {
            self.hits.truncate(first_terminal + 1);
        }
        std::mem::swap(&mut self.g_old, &mut self.g_new);
        &self.hits
    }

    /// The events located by the last [`EventDetector::locate`].
    pub fn hits(&self) -> &[EventHit] {
        &self.hits
    }

    /// Restarts at the root of a terminal event `fired` with the state `y` there: the event
    /// functions are evaluated at (t, y), and the fired one, if it is still on the side it
    /// came from (the root finder's estimate may lie a rounding error before the root), is set
    /// to 0, so that the same root does not fire again.
    pub fn restart<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        fired: &EventHit,
    ) {
        if self.is_empty() {
            return;
        }
        sys.events(t, y, &mut self.g_old);
        let g = &mut self.g_old[fired.index];
        let before = match fired.crossing {
            EventDirection::Rising => *g < 0.0,
            _ => *g > 0.0,
        };
        if before {
            *g = 0.0;
        }
        self.crossed.clear();
        self.hits.clear();
    }
}

/// What happened in [`StepOutput::after_step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Keep stepping.
    Continue,
    /// The run ended at `t` with the state in [`StepOutput::y_stop`]: `stop` says why
    /// ([`OdeStop::Completed`], [`OdeStop::Event`] or [`OdeStop::Observer`]).
    Stop {
        /// Why the run ended.
        stop: OdeStop,
        /// When [s].
        t: f64,
    },
}

/// The whole observer contract of [`super::OdeStepper`] behind one call per accepted step (see
/// the module docs and example): grid samples from the interpolant, events located on it
/// (non-terminal ones to [`Observer::event`]), the first sample at t0 and the final one at
/// t_end or at the terminal event.
#[derive(Debug, Clone)]
pub struct StepOutput {
    grid: OutputGrid,
    events: EventDetector,
    y_stop: Vec<f64>,
}

impl StepOutput {
    /// The output of a run of `sys` from `t0` to `t_end` (finite, t_end >= t0) sampled every
    /// `dt_out` > 0 [s].
    pub fn new<S: OdeSystem + ?Sized>(
        sys: &S,
        t0: f64,
        t_end: f64,
        dt_out: f64,
    ) -> Result<Self, RodError> {
        Ok(Self {
            grid: OutputGrid::new(sys.dim(), t0, t_end, dt_out)?,
            events: EventDetector::new(sys),
            y_stop: vec![0.0; sys.dim()],
        })
    }

    /// The state at the stop time after [`Outcome::Stop`].
    pub fn y_stop(&self) -> &[f64] {
        &self.y_stop
    }

    /// Evaluates the event functions at (t0, y0) and delivers the sample at t0.
    pub fn start<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        sys: &mut S,
        obs: &mut O,
        y0: &[f64],
    ) -> Outcome {
        let t0 = self.grid.t0;
        self.events.start(sys, t0, y0);
        if self.grid.start(obs, y0).is_break() {
            self.y_stop.copy_from_slice(y0);
            return Outcome::Stop {
                stop: OdeStop::Observer,
                t: t0,
            };
        }
        Outcome::Continue
    }

    /// After an accepted step from `t_old` to `t_new` (state `y_new`), with `interp(t, out)`
    /// the step's interpolant on [t_old, t_new]: detects and locates events, delivers the grid
    /// samples of the step, the non-terminal events in time order and, at t_end or a terminal
    /// event, the final sample.
    pub fn after_step<S, O, F>(
        &mut self,
        sys: &mut S,
        obs: &mut O,
        t_old: f64,
        t_new: f64,
        y_new: &[f64],
        interp: F,
    ) -> Outcome
    where
        S: OdeSystem + ?Sized,
        O: Observer + ?Sized,
        F: Fn(f64, &mut [f64]),
    {
        let value = |s: f64, o: &mut [f64]| {
            if s >= t_new {
                o.copy_from_slice(y_new);
            } else {
                interp(s, o);
            }
        };
        if self.events.check(sys, t_new, y_new) {
            let n_hits = self.events.locate(sys, t_old, t_new, &interp).len();
            for i in 0..n_hits {
                let hit = self.events.hits()[i];
                if let ControlFlow::Break(tk) = self.grid.samples(obs, Until::Before(hit.t), value)
                {
                    return self.observer_stop(tk);
                }
                value(hit.t, &mut self.y_stop);
                if hit.terminal {
                    let _ = obs.event(hit.index, hit.t, &self.y_stop);
                    self.grid.deliver_final(obs, hit.t, &self.y_stop);
                    return Outcome::Stop {
                        stop: OdeStop::Event {
                            index: hit.index,
                            t: hit.t,
                        },
                        t: hit.t,
                    };
                }
                if obs.event(hit.index, hit.t, &self.y_stop).is_break() {
                    return Outcome::Stop {
                        stop: OdeStop::Observer,
                        t: hit.t,
                    };
                }
            }
        }
        if t_new >= self.grid.t_end {
            if let ControlFlow::Break(tk) = self.grid.samples(obs, Until::Before(t_new), value) {
                return self.observer_stop(tk);
            }
            self.y_stop.copy_from_slice(y_new);
            self.grid.deliver_final(obs, t_new, y_new);
            return Outcome::Stop {
                stop: OdeStop::Completed,
                t: t_new,
            };
        }
        if let ControlFlow::Break(tk) = self.grid.samples(obs, Until::Through(t_new), value) {
            return self.observer_stop(tk);
        }
        Outcome::Continue
    }

    fn observer_stop(&mut self, tk: f64) -> Outcome {
        self.y_stop.copy_from_slice(self.grid.last_sample());
        Outcome::Stop {
            stop: OdeStop::Observer,
            t: tk,
        }
    }

    /// Delivers the final state (t, y) of a run that stopped for another reason (a failure or
    /// an interruption), unless a sample at `t` was already delivered.
    pub fn finish<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64, y: &[f64]) {
        self.grid.finish(obs, t, y);
    }
}

/// Brent's method for a root of `f` in [a, b], given f(a) = `fa` > 0 and f(b) = `fb` <= 0.
/// Stops when the bracket is below 4 eps |t| + `xtol` (or f = 0 exactly); returns the end of
/// the bracket with f <= 0 or the best estimate.
#[allow(clippy::float_cmp)]
pub(crate) fn brent(
    f: &mut impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
) -> f64 {
    if fb == 0.0 {
        return b;
    }
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0 && fc > 0.0) || (fb < 0.0 && fc < 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * xm * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if !fb.is_finite() {
            return b;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::brent;

    #[test]
    fn brent_finds_cubic_root() {
        let mut f = |t: f64| 2.0 - t * t * t;
        let r = brent(&mut f, 0.0, 3.0, 2.0, -25.0, 1e-15);
        assert!((r - 2f64.cbrt()).abs() < 1e-14, "{r}");
    }
}
