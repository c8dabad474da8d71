//! The driver of split systems: fixed steps of any [`SplitStepper`] on any [`SplitSystem`] from
//! t0 to t_end, an observer called after every step (and at requested sample times, landed on
//! exactly), and a cancellation token read at every step.
//!
//! Step k runs from t_k = t0 + k dt to t_{k+1} = min(t0 + (k + 1) dt, t_end): the times are
//! computed from k, never accumulated, so they carry no round-off drift, and a last step shorter
//! than 1e-10 dt is merged into the one before (as [`super::advance_split`] does). A requested
//! sample time t_s strictly inside a step (more than 1e-9 dt from both ends) cuts that step in
//! two, [t_k, t_s] and [t_s, t_{k+1}], so the observer sees the state at t_s exactly and the
//! regular grid t0 + k dt is kept for every other step; a sample time within 1e-9 dt of a step
//! end is reached by that step (the observer then sees it at the step's end time).
//!
//! ```
//! use rod_core::integrate::split::{integrate_split, SplitOptions, SplitPoint, SplitStop};
//! use rod_core::integrate::test_models::HarmonicOscillator;
//! use rod_core::integrate::POSITION_VERLET;
//! use std::ops::ControlFlow;
//!
//! let mut osc = HarmonicOscillator::new(2.0, 1.0, 0.0).unwrap();
//! // Samples every 0.25 s, steps of 0.1 s: the driver lands on 0.25, 0.75, ... exactly.
//! let grid: Vec<f64> = (1..=8).map(|i| 0.25 * i as f64).collect();
//! let mut seen = Vec::new();
//! let report = integrate_split(
//!     &POSITION_VERLET,
//!     &mut osc,
//!     0.0,
//!     2.0,
//!     0.1,
//!     &SplitOptions { land_on: &grid, ..SplitOptions::default() },
//!     &mut |o: &mut HarmonicOscillator, p: &SplitPoint| {
//!         if let Some(j) = p.landed {
//!             seen.push((j, p.t, o.q));
//!         }
//!         ControlFlow::Continue(())
//!     },
//! )
//! .unwrap();
//! assert_eq!(report.stop, SplitStop::Completed);
//! assert_eq!(report.t_reached, 2.0);
//! assert_eq!(report.steps, 24); // 20 regular steps, 4 of them cut at 0.25, 0.75, 1.25, 1.75
//! assert_eq!(seen.len(), 8);
//! assert!(seen.iter().zip(&grid).all(|(s, t)| s.1 == *t));
//! ```

use super::{SplitStepper, SplitSystem};
use crate::error::{finite, positive, RodError};
use crate::run::CancelToken;
use std::ops::ControlFlow;

/// A last step shorter than this fraction of dt is merged into the step before.
const MERGE: f64 = 1e-10;
/// A sample time this close to a step end (in units of dt) is reached by that step.
const LAND: f64 = 1e-9;

/// Where the driver stands when it calls the observer: after every step, and at every
/// requested sample time (a step cut there ends at it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitPoint {
    /// Time reached [s].
    pub t: f64,
    /// Steps taken so far: calls of [`SplitStepper::step`], a step cut at a sample time
    /// counting as two.
    pub steps: usize,
    /// Regular steps completed so far: the point is t0 + k dt (or t_end) when `landed` is
    /// `None` or the sample time fell on a step end; inside step k + 1 otherwise.
    pub k: usize,
    /// Index into [`SplitOptions::land_on`] of the sample time reached here, if any (when
    /// several sample times lie within 1e-9 dt of each other, the last of them).
    pub landed: Option<usize>,
    /// True at t_end, the last point of a run that completes.
    pub last: bool,
    /// True when the cancellation token was found set after this step: the driver stops once
    /// the observer returns (so the observer can record the state it stops in).
    pub cancelled: bool,
}

/// What the driver calls at every [`SplitPoint`], with the system. Returning
/// `ControlFlow::Break(())` stops the run ([`SplitStop::ObserverStop`]). Implemented for every
/// `FnMut(&mut S, &SplitPoint) -> ControlFlow<()>` closure.
pub trait SplitObserver<S: ?Sized> {
    /// The system at `point`.
    fn observe(&mut self, sys: &mut S, point: &SplitPoint) -> ControlFlow<()>;
}

impl<S: ?Sized, F: FnMut(&mut S, &SplitPoint) -> ControlFlow<()>> SplitObserver<S> for F {
    #[inline(always)]
    fn observe(&mut self, sys: &mut S, point: &SplitPoint) -> ControlFlow<()> {
        self(sys, point)
    }
}

/// Options of [`integrate_split`].
#[derive(Debug, Clone, Copy, Default)]
pub struct SplitOptions<'a> {
    /// Sample times [s] to land on exactly, strictly increasing and finite; times <= t0 or
    /// > t_end are ignored (a time equal to t_end is reported at the last point).
    pub land_on: &'a [f64],
    /// Cancellation token, read after every step (one relaxed atomic load); `None`: never
    /// cancelled.
    pub cancel: Option<&'a CancelToken>,
}

/// Why [`integrate_split`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SplitStop {
    /// t_end reached.
    Completed,
    /// The observer returned `ControlFlow::Break`.
    ObserverStop,
    /// The cancellation token was set (seen after the last step taken).
    Cancelled,
}

/// Outcome of [`integrate_split`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitReport {
    /// Steps taken (calls of [`SplitStepper::step`], cut steps counting twice).
    pub steps: usize,
    /// Kicks (force evaluations): steps times [`SplitStepper::kicks_per_step`].
    pub kicks: usize,
    /// Time of the last point reached [s] (t_end for a completed run; t0 if no step was taken).
    pub t_reached: f64,
    /// Why the run stopped.
    pub stop: SplitStop,
}

/// Integrates `sys` from `t0` to `t_end` [s] with fixed steps `dt` [s] of `stepper` (see the
/// [module docs](self) for the step grid and the landing on sample times), calling `observer`
/// after every step and at every sample time of `opts.land_on`, and reading `opts.cancel`
/// after every step. The observer is not called at t0 (the caller has the initial state).
///
/// Stops at t_end ([`SplitStop::Completed`]), when the observer breaks
/// ([`SplitStop::ObserverStop`]) or after the step at which the token is found set
/// ([`SplitStop::Cancelled`], the observer having seen that point with `cancelled = true`).
///
/// Errors (before any step): `dt` not finite and > 0, `t0` or `t_end` not finite,
/// `t_end < t0`, or sample times that are not finite or not strictly increasing.
pub fn integrate_split<St, S, O>(
    stepper: &St,
    sys: &mut S,
    t0: f64,
    t_end: f64,
    dt: f64,
    opts: &SplitOptions<'_>,
    observer: &mut O,
) -> Result<SplitReport, RodError>
where
    St: SplitStepper + ?Sized,
    S: SplitSystem + ?Sized,
    O: SplitObserver<S> + ?Sized,
{
    positive("dt", dt)?;
    finite("t0", t0)?;
    finite("t_end", t_end)?;
    if t_end < t0 {
        return Err(RodError::OutOfRange {
            field: "t_end",
            value: t_end,
            range: "[t0, inf)",
        });
    }
    let land = opts.land_on;
    for (i, &ts) in land.iter().enumerate() {
        if !ts.is_finite() || (i > 0 && ts <= land[i - 1]) {
            return Err(RodError::BadInput {
                field: "land_on",
                reason: format!(
                    "sample times must be finite and strictly increasing, entry {i} = {ts}"
                ),
            });
        }
    }
    let merge = MERGE * dt;
    let near = LAND * dt;
    // The next sample time after t0.
    let mut j = land.partition_point(|&ts| ts <= t0);
    let cancelled = || opts.cancel.is_some_and(|c| c.is_cancelled());
    let mut steps = 0usize;
    let mut k = 0usize;
    let mut t = t0;
    let mut stop = SplitStop::Completed;
    'run: while t < t_end {
        let mut t_next = t0 + (k + 1) as f64 * dt;
        if t_next >= t_end - merge {
            t_next = t_end;
        }
        // Sample times strictly inside this step: cut it there.
        while j < land.len() && land[j] < t_next - near {
            let ts = land[j];
            let mut landed = j;
            j += 1;
            while j < land.len() && land[j] <= ts + near {
                landed = j;
                j += 1;
            }
            if ts <= t + near {
                // Reached already (within 1e-9 dt of the point just observed).
                continue;
            }
            stepper.step(sys, t, ts - t);
            steps += 1;
            t = ts;
            let point = SplitPoint {
                t,
                steps,
                k,
                landed: Some(landed),
                last: false,
                cancelled: cancelled(),
            };
            let flow = observer.observe(sys, &point);
            if point.cancelled {
                stop = SplitStop::Cancelled;
                break 'run;
            }
            if flow.is_break() {
                stop = SplitStop::ObserverStop;
                break 'run;
            }
        }
        stepper.step(sys, t, t_next - t);
        steps += 1;
        k += 1;
        t = t_next;
        let mut landed = None;
        while j < land.len() && land[j] <= t + near {
            landed = Some(j);
            j += 1;
        }
        let point = SplitPoint {
            t,
            steps,
            k,
            landed,
            last: t >= t_end,
            cancelled: cancelled(),
        };
        let flow = observer.observe(sys, &point);
        if point.cancelled {
            stop = SplitStop::Cancelled;
            break;
        }
        if flow.is_break() {
            stop = SplitStop::ObserverStop;
            break;
        }
    }
    Ok(SplitReport {
        steps,
        kicks: steps * stepper.kicks_per_step(),
        t_reached: t,
        stop,
    })
}

#[cfg(test)]
// Exact comparisons are intended here (the driver lands on times exactly).
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;
    use crate::integrate::test_models::{DampedOscillator, HarmonicOscillator, TestModel};
    use crate::integrate::{advance_split, PEFRL, POSITION_VERLET};

    /// A split system that records the stage time of every kick and the length of every drift.
    #[derive(Default)]
    struct Recorder {
        kicks: Vec<(f64, f64)>,
        drift: f64,
    }

    impl SplitSystem for Recorder {
        fn drift(&mut self, h: f64) {
            self.drift += h;
        }
        fn kick(&mut self, t: f64, h: f64) {
            self.kicks.push((t, h));
        }
    }

    fn go<S: SplitSystem>(
        sys: &mut S,
        t0: f64,
        t_end: f64,
        dt: f64,
        opts: &SplitOptions<'_>,
        points: &mut Vec<SplitPoint>,
    ) -> SplitReport {
        integrate_split(
            &POSITION_VERLET,
            sys,
            t0,
            t_end,
            dt,
            opts,
            &mut |_: &mut S, p: &SplitPoint| {
                points.push(*p);
                ControlFlow::Continue(())
            },
        )
        .unwrap()
    }

    #[test]
    fn without_sample_times_it_is_advance_split_bit_for_bit() {
        for stepper in [POSITION_VERLET, PEFRL] {
            for (t0, t_end, dt) in [(0.0, 10.0, 0.01), (0.3, 7.123, 0.037), (-1.0, 1.0, 0.1)] {
                let mut a = DampedOscillator::new(3.0, 0.4, 1.0, -0.5).unwrap();
                let mut b = a;
                let ra = advance_split(&stepper, &mut a, t0, t_end, dt).unwrap();
                let rb = integrate_split(
                    &stepper,
                    &mut b,
                    t0,
                    t_end,
                    dt,
                    &SplitOptions::default(),
                    &mut |_: &mut DampedOscillator, _: &SplitPoint| ControlFlow::Continue(()),
                )
                .unwrap();
                assert_eq!(ra.steps, rb.steps);
                assert_eq!(ra.kicks, rb.kicks);
                assert_eq!(rb.t_reached, t_end);
                assert_eq!(rb.stop, SplitStop::Completed);
                assert_eq!(a.q.to_bits(), b.q.to_bits());
                assert_eq!(a.p.to_bits(), b.p.to_bits());
                assert_eq!(a.dissipated.to_bits(), b.dissipated.to_bits());
            }
        }
    }

    #[test]
    fn step_k_starts_at_t0_plus_k_dt_and_the_last_lands_on_t_end() {
        let (t0, dt, t_end) = (0.1, 0.1, 1000.05);
        let mut r = Recorder::default();
        let mut pts = Vec::new();
        let rep = go(&mut r, t0, t_end, dt, &SplitOptions::default(), &mut pts);
        assert_eq!(rep.steps, 10_000);
        for (k, p) in pts.iter().enumerate() {
            // Verlet's kick sits at the middle of its step.
            let (tk, h) = r.kicks[k];
            let start = t0 + k as f64 * dt;
            let end = if k + 1 < pts.len() {
                t0 + (k + 1) as f64 * dt
            } else {
                t_end
            };
            assert_eq!(tk, start + 0.5 * (end - start), "step {k}");
            assert_eq!(h, end - start);
            assert_eq!(p.t, end);
            assert_eq!(p.k, k + 1);
            assert_eq!(p.last, k + 1 == pts.len());
            assert!(p.landed.is_none() && !p.cancelled);
        }
        assert!((r.drift - (t_end - t0)).abs() < 1e-9);
        // A remainder below 1e-10 dt is merged into the last step.
        let mut r = Recorder::default();
        let rep = go(
            &mut r,
            0.0,
            1.0 + 1e-13,
            0.1,
            &SplitOptions::default(),
            &mut pts,
        );
        assert_eq!(rep.steps, 10);
        assert_eq!(rep.t_reached, 1.0 + 1e-13);
    }

    #[test]
    fn sample_times_are_landed_on_exactly_and_keep_the_regular_grid() {
        let dt = 0.1;
        let grid = [
            -1.0,
            0.0,
            0.05,
            0.25,
            0.3 + 1e-12,
            0.31,
            0.33,
            0.77,
            1.0,
            2.0,
        ];
        let mut r = Recorder::default();
        let mut pts = Vec::new();
        let rep = go(
            &mut r,
            0.0,
            1.0,
            dt,
            &SplitOptions {
                land_on: &grid,
                cancel: None,
            },
            &mut pts,
        );
        assert_eq!(rep.stop, SplitStop::Completed);
        let landed: Vec<(usize, f64)> = pts
            .iter()
            .filter_map(|p| p.landed.map(|j| (j, p.t)))
            .collect();
        // -1 and 0 are not after t0; 0.3 + 1e-12 is within 1e-9 dt of the step end 0.3 (seen
        // there); 2.0 is beyond t_end.
        let want: Vec<(usize, f64)> = vec![
            (2, 0.05),
            (3, 0.25),
            (4, 0.30000000000000004),
            (5, 0.31),
            (6, 0.33),
            (7, 0.77),
            (8, 1.0),
        ];
        assert_eq!(landed, want);
        // 10 regular steps plus 5 cuts (0.05, 0.25, 0.31, 0.33, 0.77).
        assert_eq!(rep.steps, 15);
        // Every regular step end is on the grid k dt, cut or not.
        let ends: Vec<f64> = pts
            .iter()
            .filter(|p| p.landed.is_none())
            .map(|p| p.t)
            .collect();
        for t in ends {
            let k = (t / dt).round();
            assert_eq!(t, k * dt, "{t}");
        }
        // The kicks tile [0, 1] without gaps.
        let total: f64 = r.kicks.iter().map(|k| k.1).sum();
        assert!((total - 1.0).abs() < 1e-14);
        assert!((r.drift - 1.0).abs() < 1e-14);
    }

    #[test]
    fn the_state_at_a_landed_time_is_the_exact_solution_to_second_order() {
        // Harmonic oscillator sampled at times off the step grid: the error at the sample
        // times shrinks fourfold per halving of dt (cut steps keep the second order).
        let grid: Vec<f64> = (1..=20).map(|i| 0.137 * i as f64).collect();
        let err = |dt: f64| {
            let mut o = HarmonicOscillator::new(2.0, 1.0, 0.3).unwrap();
            let exact = o;
            let mut e = 0.0f64;
            integrate_split(
                &POSITION_VERLET,
                &mut o,
                0.0,
                3.0,
                dt,
                &SplitOptions {
                    land_on: &grid,
                    cancel: None,
                },
                &mut |o: &mut HarmonicOscillator, p: &SplitPoint| {
                    if p.landed.is_some() {
                        let x = exact.exact(p.t).unwrap();
                        e = e.max((o.q - x[0]).abs());
                    }
                    ControlFlow::Continue(())
                },
            )
            .unwrap();
            e
        };
        let (e1, e2) = (err(0.01), err(0.005));
        let order = (e1 / e2).log2();
        assert!(order > 1.8 && order < 2.2, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn the_observer_stops_the_run() {
        let mut o = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let rep = integrate_split(
            &PEFRL,
            &mut o,
            0.0,
            10.0,
            0.01,
            &SplitOptions::default(),
            &mut |o: &mut HarmonicOscillator, _: &SplitPoint| {
                if o.q < 0.0 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert_eq!(rep.stop, SplitStop::ObserverStop);
        // q = cos t first turns negative just after pi/2.
        assert_eq!(rep.steps, 158);
        assert_eq!(rep.kicks, 4 * 158);
        assert_eq!(rep.t_reached, 158.0 * 0.01);
        assert!(o.q < 0.0);
    }

    #[test]
    fn a_cancelled_token_stops_after_the_step_that_sees_it() {
        let token = CancelToken::new();
        let mut o = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let mut last_seen = None;
        let rep = integrate_split(
            &POSITION_VERLET,
            &mut o,
            0.0,
            10.0,
            0.01,
            &SplitOptions {
                land_on: &[],
                cancel: Some(&token),
            },
            &mut |_: &mut HarmonicOscillator, p: &SplitPoint| {
                if p.steps == 42 {
                    token.cancel();
                }
                last_seen = Some(*p);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        assert_eq!(rep.stop, SplitStop::Cancelled);
        assert_eq!(rep.steps, 43);
        let p = last_seen.unwrap();
        assert!(p.cancelled && p.steps == 43 && !p.last);
        // A token set before the run stops it after the first step.
        let mut o = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
        let rep = integrate_split(
            &POSITION_VERLET,
            &mut o,
            0.0,
            10.0,
            0.01,
            &SplitOptions {
                land_on: &[0.005],
                cancel: Some(&token),
            },
            &mut |_: &mut HarmonicOscillator, _: &SplitPoint| ControlFlow::Continue(()),
        )
        .unwrap();
        assert_eq!(
            (rep.stop, rep.steps, rep.t_reached),
            (SplitStop::Cancelled, 1, 0.005)
        );
    }

    #[test]
    fn bad_input_is_refused_before_any_step() {
        let mut r = Recorder::default();
        let mut never = |_: &mut Recorder, _: &SplitPoint| ControlFlow::Continue(());
        let o = SplitOptions::default();
        let e = |r: Result<SplitReport, RodError>| r.unwrap_err();
        assert!(matches!(
            e(integrate_split(
                &POSITION_VERLET,
                &mut r,
                0.0,
                1.0,
                0.0,
                &o,
                &mut never
            )),
            RodError::NotPositive { field: "dt", .. }
        ));
        assert!(matches!(
            e(integrate_split(
                &POSITION_VERLET,
                &mut r,
                f64::NAN,
                1.0,
                0.1,
                &o,
                &mut never
            )),
            RodError::NotFinite { field: "t0", .. }
        ));
        assert!(matches!(
            e(integrate_split(
                &POSITION_VERLET,
                &mut r,
                1.0,
                0.5,
                0.1,
                &o,
                &mut never
            )),
            RodError::OutOfRange { field: "t_end", .. }
        ));
        let bad = SplitOptions {
            land_on: &[0.2, 0.1],
            cancel: None,
        };
        assert!(matches!(
            e(integrate_split(
                &POSITION_VERLET,
                &mut r,
                0.0,
                1.0,
                0.1,
                &bad,
                &mut never
            )),
            RodError::BadInput {
                field: "land_on",
                ..
            }
        ));
        assert!(r.kicks.is_empty());
        // An empty span takes no step.
        let rep = integrate_split(&POSITION_VERLET, &mut r, 2.0, 2.0, 0.1, &o, &mut never).unwrap();
        assert_eq!(
            (rep.steps, rep.t_reached, rep.stop),
            (0, 2.0, SplitStop::Completed)
        );
    }
}
