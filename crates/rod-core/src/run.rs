//! The run vocabulary shared by every model of the workspace: why a run stopped
//! ([`StopReason`], with the interface ids `completed`, `mass_matrix_singular`, `diverged`,
//! `interrupted` and, for library callers, `observer_stop`), what it cost ([`RunStats`]), and
//! the cancellation token that every run loop polls ([`CancelToken`]).
//!
//! Both models (the full rod in `cosserat-full`, the ROM in `bend-rom`) report their stops in
//! these types, deliver their output samples to an observer of the same shape
//! (`FnMut(&Sample) -> ControlFlow<()>`, see [`Observe`]) and take a [`CancelToken`], so a
//! caller handles the two models with one piece of code.
//!
//! ```
//! use rod_core::run::{CancelToken, StopReason, Divergence};
//! let token = CancelToken::new();
//! let other = token.clone(); // e.g. moved into a Ctrl-C handler
//! other.cancel();
//! assert!(token.is_cancelled());
//! assert_eq!(StopReason::Interrupted.id(), "interrupted");
//! let d = StopReason::Diverged(Divergence::NonFinite { t: 0.25 });
//! assert_eq!(d.id(), "diverged");
//! assert_eq!(d.detail(), "non-finite state at t = 0.25 s");
//! ```

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Which kind of divergence stopped a run (the `stop_detail` of interface.md says which).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Divergence {
    /// A position, velocity, angle or coordinate became NaN or infinite at time `t` [s].
    NonFinite {
        /// Time of detection [s].
        t: f64,
    },
    /// A strain of the full rod left its bound at time `t` [s].
    StrainBound {
        /// `stretch` (|nu1 - 1|), `shear` (|nu2|) or `bend` (|kappa| dl0).
        quantity: String,
        /// The value found.
        value: f64,
        /// The bound.
        bound: f64,
        /// Time of detection [s].
        t: f64,
    },
    /// The ROM's coordinates left the ansatz's domain (the Lorentzian: eps <= 0).
    Domain {
        /// The domain check's message, e.g. "parameter `eps` must be > 0, got -0.1".
        reason: String,
        /// Time of detection [s].
        t: f64,
    },
    /// The ROM's mass matrix M(q) could not be factorised at time `t` [s].
    SingularSolve {
        /// Time [s].
        t: f64,
    },
    /// The adaptive step fell below its floor.
    StepSizeFloor {
        /// The refused step [s].
        h: f64,
        /// Time reached [s].
        t: f64,
    },
    /// The step budget was exhausted at time `t` [s].
    MaxSteps {
        /// Time reached [s].
        t: f64,
    },
}

impl Divergence {
    /// Human-readable detail, e.g. `non-finite state at t = 0.25 s`.
    pub fn detail(&self) -> String {
        match self {
            Divergence::NonFinite { t } => format!("non-finite state at t = {t} s"),
            Divergence::StrainBound {
                quantity,
                value,
                bound,
                t,
            } => format!("strain bound: {quantity} strain {value} > {bound} at t = {t} s"),
            Divergence::Domain { reason, t } => {
                format!("state left the ansatz domain at t = {t} s: {reason}")
            }
            Divergence::SingularSolve { t } => {
                format!("mass matrix not factorisable at t = {t} s")
            }
            Divergence::StepSizeFloor { h, t } => {
                format!("step size below its floor (h = {h:e} s) at t = {t} s")
            }
            Divergence::MaxSteps { t } => format!("step budget exhausted at t = {t} s"),
        }
    }
}

/// Why a run stopped: one family for both models.
///
/// | variant | `id()` | meaning |
/// |---|---|---|
/// | [`StopReason::Completed`] | `completed` | t_end reached |
/// | [`StopReason::MassMatrixSingular`] | `mass_matrix_singular` | ROM: det M(q) fell to its threshold (the paper's natural end) |
/// | [`StopReason::Diverged`] | `diverged` | see [`Divergence`] |
/// | [`StopReason::Interrupted`] | `interrupted` | the [`CancelToken`] was cancelled (Ctrl-C, SIGTERM, a Python KeyboardInterrupt) |
/// | [`StopReason::ObserverStop`] | `observer_stop` | the caller's observer returned `ControlFlow::Break` (never reported by the CLI) |
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
#[non_exhaustive]
pub enum StopReason {
    /// Reached t_end.
    Completed,
    /// det M(q) <= threshold (the ROM's natural end), located on the integrator's interpolant.
    MassMatrixSingular,
    /// The run diverged.
    Diverged(Divergence),
    /// The cancellation token was set.
    Interrupted,
    /// The observer asked to stop.
    ObserverStop,
}

impl StopReason {
    /// The id of interface.md: `completed`, `mass_matrix_singular`, `diverged`,
    /// `interrupted`, or `observer_stop` (library callers only).
    pub fn id(&self) -> &'static str {
        match self {
            StopReason::Completed => "completed",
            StopReason::MassMatrixSingular => "mass_matrix_singular",
            StopReason::Diverged(_) => "diverged",
            StopReason::Interrupted => "interrupted",
            StopReason::ObserverStop => "observer_stop",
        }
    }

    /// Human-readable detail (`stop_detail` of summary.json): `reached t_end`,
    /// `det M(q) <= threshold`, the divergence's detail, `interrupted`, `stopped by the
    /// observer`.
    pub fn detail(&self) -> String {
        match self {
            StopReason::Completed => "reached t_end".into(),
            StopReason::MassMatrixSingular => "det M(q) <= threshold".into(),
            StopReason::Diverged(d) => d.detail(),
            StopReason::Interrupted => "interrupted".into(),
            StopReason::ObserverStop => "stopped by the observer".into(),
        }
    }

    /// True for the two normal ends of a run: `completed` and `mass_matrix_singular`.
    pub fn is_normal_end(&self) -> bool {
        matches!(self, StopReason::Completed | StopReason::MassMatrixSingular)
    }

    /// True for a divergence.
    pub fn is_diverged(&self) -> bool {
        matches!(self, StopReason::Diverged(_))
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.id(), self.detail())
    }
}

/// What a run cost: one type for both models (zero where a count does not apply).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RunStats {
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected steps (adaptive integrators; 0 otherwise).
    pub rejected: u64,
    /// Right-hand-side evaluations (first-order integrators; 0 for splittings).
    pub rhs_evals: u64,
    /// Kicks, i.e. force evaluations (splittings; 0 for first-order integrators).
    pub kicks: u64,
    /// Wall time of the integration loop with in-memory sampling [s].
    pub wall_seconds: f64,
}

/// A cancellation token: cheap to clone (all clones share one flag), checked by every run loop
/// at every step. Set it from a Ctrl-C or SIGTERM handler, another thread, or a Python signal
/// check; a run that sees it stops with [`StopReason::Interrupted`] and keeps what it computed.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A fresh token, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Requests cancellation (idempotent; async-signal-safe: one atomic store).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once [`CancelToken::cancel`] was called on this token or a clone of it.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// The shared flag itself, for code that sets it from a signal handler (e.g.
    /// `signal_hook::flag::register(SIGTERM, token.shared_flag())`): storing `true` in it is
    /// [`CancelToken::cancel`].
    pub fn shared_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.0)
    }

    /// Clears the flag (for reusing one token across runs).
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }
}

/// The observer of a run: called with every output sample, returns `ControlFlow::Break(())` to
/// stop the run early (reported as [`StopReason::ObserverStop`]). Implemented for every
/// `FnMut(&S) -> ControlFlow<()>` closure; [`Never`] observes nothing and [`Every`] thins any
/// observer to every n-th sample.
pub trait Observe<S: ?Sized> {
    /// One output sample.
    fn observe(&mut self, sample: &S) -> ControlFlow<()>;
}

impl<S: ?Sized, F: FnMut(&S) -> ControlFlow<()>> Observe<S> for F {
    fn observe(&mut self, sample: &S) -> ControlFlow<()> {
        self(sample)
    }
}

/// An observer that accepts every sample and never stops the run.
#[derive(Debug, Clone, Copy, Default)]
pub struct Never;

impl<S: ?Sized> Observe<S> for Never {
    fn observe(&mut self, _sample: &S) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Passes every `n`-th sample (the first one included) to the inner observer (argmin's
/// `ObserverMode::Every(n)`); `n = 0` is read as 1.
#[derive(Debug, Clone)]
pub struct Every<O> {
    n: usize,
    seen: usize,
    inner: O,
}

impl<O> Every<O> {
    /// Every `n`-th sample to `inner`.
    pub fn new(n: usize, inner: O) -> Self {
        Self {
            n: n.max(1),
            seen: 0,
            inner,
        }
    }

    /// The inner observer.
    pub fn into_inner(self) -> O {
        self.inner
    }
}

impl<S: ?Sized, O: Observe<S>> Observe<S> for Every<O> {
    fn observe(&mut self, sample: &S) -> ControlFlow<()> {
        let k = self.seen;
        self.seen += 1;
        if k.is_multiple_of(self.n) {
            self.inner.observe(sample)
        } else {
            ControlFlow::Continue(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_and_details_are_the_interface_ones() {
        assert_eq!(StopReason::Completed.id(), "completed");
        assert_eq!(StopReason::Completed.detail(), "reached t_end");
        assert_eq!(StopReason::MassMatrixSingular.id(), "mass_matrix_singular");
        assert_eq!(StopReason::Interrupted.detail(), "interrupted");
        assert_eq!(StopReason::ObserverStop.id(), "observer_stop");
        let s = StopReason::Diverged(Divergence::StepSizeFloor { h: 1e-13, t: 0.5 });
        assert_eq!(s.id(), "diverged");
        assert!(s.detail().contains("1e-13"), "{}", s.detail());
        assert!(s.is_diverged() && !s.is_normal_end());
        assert!(StopReason::MassMatrixSingular.is_normal_end());
        assert!(!StopReason::Interrupted.is_normal_end());
    }

    #[test]
    fn token_clones_share_the_flag() {
        let a = CancelToken::new();
        let b = a.clone();
        assert!(!a.is_cancelled());
        b.cancel();
        assert!(a.is_cancelled());
        a.reset();
        assert!(!b.is_cancelled());
    }

    #[test]
    fn every_thins_the_samples() {
        let mut got = Vec::new();
        {
            let mut obs = Every::new(3, |x: &i32| {
                got.push(*x);
                ControlFlow::Continue(())
            });
            for i in 0..10 {
                let _ = obs.observe(&i);
            }
        }
        assert_eq!(got, vec![0, 3, 6, 9]);
        let mut n = Never;
        assert_eq!(
            Observe::<i32>::observe(&mut n, &1),
            ControlFlow::Continue(())
        );
    }
}
