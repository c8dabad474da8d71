//! Integrators, and the traits that separate them from models.
//!
//! Models never know integrators and integrators never know models:
//!
//! - a [`SplitSystem`] (the full rod, separable test models) implements its own
//!   [`SplitSystem::drift`] (positions and angles from velocities) and [`SplitSystem::kick`]
//!   (velocities from forces, at the stage time `t`); a splitting stepper ([`Splitting`]:
//!   position Verlet, PEFRL) is only a coefficient table that calls them. A model can therefore
//!   integrate what is stiff and linear exactly inside its kick, v <- exp(-lambda h) v +
//!   phi1(lambda h) h a_other (see [`phi1`]), and book the dissipated energy of that sub-step;
//! - an [`OdeSystem`] (the ROM, test models) implements `rhs(t, y, dy)` and optional event
//!   functions; its integrators come in two shapes over one implementation:
//!   - the **stepping solver** [`Solver`] (module [`solver`]): `step()` takes one accepted step
//!     and says what happened ([`StepOutcome`]: stepped, breakpoint, stop time, event,
//!     failure), `interpolate(t, y)` evaluates the dense output inside the last step,
//!     `set_stop_time(t)` and `add_tstops(&[t])` make steps land exactly on given times, and
//!     events with a direction and an action ([`EventDirection`], [`EventAction`]) are located
//!     by Brent's method on the interpolant;
//!   - the **one-call** [`OdeStepper::integrate`], a thin driver over the solver that samples
//!     an [`Observer`] on a fixed output grid (module [`output`], also usable by a stepper of
//!     one's own).
//!
//! Methods ([`SolverMethod`]s): [`Rk4`] (fixed step), the adaptive embedded pairs
//! [`Dopri5`], [`Dop853`], [`Tsit5`], [`Bs3`] with their dense outputs, all with PI step
//! control ([`AdaptiveOptions`]), and the implicit [`Radau5`] (Radau IIA of order 5, for stiff
//! systems) with its collocation dense output.
//!
//! **Jacobians.** The implicit method needs df/dy. A system says how the Jacobian is stored
//! ([`OdeSystem::jacobian_structure`]: dense, or banded with lower/upper bandwidths for large
//! systems whose unknowns couple only to their neighbours) and may supply it exactly
//! ([`OdeSystem::jacobian`], into a [`JacobianMatrix`]); a system that does not gets a
//! finite-difference Jacobian (column by column, or by groups of `lower + upper + 1` columns
//! for a banded one). Both are provided methods, so every `OdeSystem` runs on every method.
//!
//! Stepper ids (interface.md): `position-verlet`, `pefrl`, `rk4`, `dopri5`, `dop853`, `tsit5`,
//! `bs3`, `radau5`.

pub mod adaptive;
pub mod bs3;
pub mod dop853;
pub mod dopri5;
pub mod jacobian;
pub mod linear;
pub mod output;
pub mod radau5;
pub mod rk4;
pub mod solver;
pub mod split;
pub mod stiff_models;
pub mod tableau;
pub mod test_models;
pub mod tsit5;
pub mod work_precision;

pub use adaptive::{AdaptiveOptions, AdaptiveState, Controller};
pub use bs3::Bs3;
pub use dop853::Dop853;
pub use dopri5::{Dopri5, Dopri5Options};
pub use jacobian::{JacobianMatrix, JacobianStructure};
pub use radau5::{NewtonOptions, Radau5, Radau5State};
pub use rk4::Rk4;
pub use solver::{Event, Solver, SolverMethod, SolverStats, StepOutcome};
pub use split::{integrate_split, SplitOptions, SplitPoint, SplitReport, SplitStop};
pub use tableau::Tableau;
pub use tsit5::Tsit5;

use crate::error::RodError;

use std::ops::ControlFlow;

/// A system split into a kinetic part (drift) and a force part (kick), as a splitting
/// integrator needs: H = T(p) + V(q) with the non-conservative forces in the kick.
pub trait SplitSystem {
    /// Advances positions and angles by `h` [s] with the current velocities (the flow of T).
    fn drift(&mut self, h: f64);
    /// Advances velocities by `h` [s] with the forces at stage time `t` [s] and the current
    /// positions (the flow of V plus forcing; stiff linear damping may be integrated exactly).
    fn kick(&mut self, t: f64, h: f64);
}

/// A one-step integrator of [`SplitSystem`]s.
pub trait SplitStepper {
    /// Stepper id, e.g. `position-verlet`.
    fn id(&self) -> &'static str;
    /// Classical order of accuracy.
    fn order(&self) -> u32;
    /// Number of kicks (force evaluations) per step.
    fn kicks_per_step(&self) -> usize;
    /// Advances `sys` from `t` to `t + dt`.
    fn step<S: SplitSystem + ?Sized>(&self, sys: &mut S, t: f64, dt: f64);
}

/// A symmetric drift-kick splitting given by its coefficient table:
/// drift(a_0 dt), kick(b_0 dt), drift(a_1 dt), ..., kick(b_{m-1} dt), drift(a_m dt),
/// each kick at the stage time t + (a_0 + ... + a_i) dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Splitting {
    /// Stepper id.
    pub id: &'static str,
    /// Order of accuracy.
    pub order: u32,
    /// Drift coefficients a_0..a_m (sum 1).
    pub drift: &'static [f64],
    /// Kick coefficients b_0..b_{m-1} (sum 1).
    pub kick: &'static [f64],
}

const PEFRL_XI: f64 = 0.178_617_895_844_809_1;
const PEFRL_LAMBDA: f64 = -0.212_341_831_062_605_4;
const PEFRL_CHI: f64 = -0.066_264_582_669_818_49;

/// Position Verlet (drift-kick-drift, second order, one kick per step).
pub const POSITION_VERLET: Splitting = Splitting {
    id: "position-verlet",
    order: 2,
    drift: &[0.5, 0.5],
    kick: &[1.0],
};

/// PEFRL: the position-extended Forest-Ruth-like fourth-order scheme of Omelyan, Mryglod and
/// Folk (2002), four kicks per step.
pub const PEFRL: Splitting = Splitting {
    id: "pefrl",
    order: 4,
    drift: &[
        PEFRL_XI,
        PEFRL_CHI,
        1.0 - 2.0 * (PEFRL_CHI + PEFRL_XI),
        PEFRL_CHI,
        PEFRL_XI,
    ],
    kick: &[
        0.5 - PEFRL_LAMBDA,
        PEFRL_LAMBDA,
        PEFRL_LAMBDA,
        0.5 - PEFRL_LAMBDA,
    ],
};

impl Splitting {
    /// The splitting scheme with the given id (`position-verlet` or `pefrl`).
    pub fn from_id(id: &str) -> Option<Self> {
        match id {
            "position-verlet" => Some(POSITION_VERLET),
            "pefrl" => Some(PEFRL),
            _ => None,
        }
    }
}

impl SplitStepper for Splitting {
    fn id(&self) -> &'static str {
        self.id
    }

    fn order(&self) -> u32 {
        self.order
    }

    fn kicks_per_step(&self) -> usize {
        self.kick.len()
    }

    #[inline]
    fn step<S: SplitSystem + ?Sized>(&self, sys: &mut S, t: f64, dt: f64) {
        let mut c = 0.0;
        for i in 0..self.kick.len() {
            sys.drift(self.drift[i] * dt);
            c += self.drift[i];
            sys.kick(t + c * dt, self.kick[i] * dt);
        }
        sys.drift(self.drift[self.kick.len()] * dt);
    }
}

/// Outcome of [`advance_split`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitRun {
    /// Steps taken.
    pub steps: usize,
    /// Kicks (force evaluations) done: steps times [`SplitStepper::kicks_per_step`].
    pub kicks: usize,
}

/// Advances a split system from `t0` to `t_end` with fixed steps `dt` [s] (the last step
/// shortened to land on `t_end` exactly; a remainder below 1e-10 dt is merged into the last
/// step). Step k starts at t0 + k dt (no accumulated round-off in t).
///
/// Errors: `dt` not finite and > 0, `t0`/`t_end` not finite, or `t_end < t0`.
pub fn advance_split<St: SplitStepper + ?Sized, S: SplitSystem + ?Sized>(
    stepper: &St,
    sys: &mut S,
    t0: f64,
    t_end: f64,
    dt: f64,
) -> Result<SplitRun, RodError> {
    crate::error::positive("dt", dt)?;
    crate::error::finite("t0", t0)?;
    crate::error::finite("t_end", t_end)?;
    if t_end < t0 {
        return Err(RodError::OutOfRange {
            field: "t_end",
            value: t_end,
            range: "[t0, inf)",
        });
    }
    let mut steps = 0usize;
    let mut t = t0;
    while t < t_end {
        let mut t_next = t0 + (steps + 1) as f64 * dt;
        if t_next >= t_end - 1e-10 * dt {
            t_next = t_end;
        }
        stepper.step(sys, t, t_next - t);
        steps += 1;
        t = t_next;
    }
    Ok(SplitRun {
        steps,
        kicks: steps * stepper.kicks_per_step(),
    })
}

/// phi1(z) = (1 - exp(-z)) / z, with phi1(0) = 1 (series for |z| < 1e-4), z >= 0.
///
/// The exact solution of v' = -lambda v + a over a step h is
/// v(h) = exp(-lambda h) v(0) + phi1(lambda h) h a.
#[inline]
pub fn phi1(z: f64) -> f64 {
    if z.abs() < 1e-4 {
        1.0 - 0.5 * z + z * z / 6.0 - z * z * z / 24.0
    } else {
        -(-z).exp_m1() / z
    }
}

/// Which sign change of an event function g_k fires its event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EventDirection {
    /// From g_k > 0 at the start of a step to g_k <= 0 at its end (the default, e.g. a
    /// height reaching the ground or det M falling to its threshold).
    #[default]
    Falling,
    /// From g_k < 0 to g_k >= 0.
    Rising,
    /// Either of the two.
    Either,
}

/// What an event does to the integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EventAction {
    /// The integration stops at the located root (the default): [`OdeStop::Event`] for the
    /// one-call path; the [`Solver`] rewinds to the root and may be stepped on from there.
    #[default]
    Terminal,
    /// The event is reported with its located time and state ([`Observer::event`],
    /// [`StepOutcome::Event`]) and the integration goes on past it; the same root never fires
    /// twice.
    NonTerminal,
}

/// A first-order system y' = f(t, y), with optional event functions g_k(t, y) whose sign
/// changes (direction [`OdeSystem::event_direction`], action [`OdeSystem::event_action`]) are
/// located on the integrator's interpolant.
pub trait OdeSystem {
    /// Dimension of y.
    fn dim(&self) -> usize;
    /// dy = f(t, y). Must not allocate (called in hot loops).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Number of event functions (default 0).
    fn n_events(&self) -> usize {
        0
    }
    /// Event functions g_k(t, y), k < [`OdeSystem::n_events`]. By default an event fires where
    /// g_k changes from > 0 to <= 0 and stops the integration.
    fn events(&mut self, _t: f64, _y: &[f64], _g: &mut [f64]) {}
    /// Which sign change of g_k fires (default [`EventDirection::Falling`]). Read once, when a
    /// solver is made.
    fn event_direction(&self, _k: usize) -> EventDirection {
        EventDirection::Falling
    }
    /// Whether event k stops the integration (default [`EventAction::Terminal`]). Read once,
    /// when a solver is made.
    fn event_action(&self, _k: usize) -> EventAction {
        EventAction::Terminal
    }
    /// Characteristic size s_i of component i (in its units; default 1): the adaptive
    /// integrators use atol * s_i as that component's absolute tolerance, so that a scalar
    /// atol means the same thing for components of very different magnitudes (a length in m
    /// and a curvature in 1/m, say) and for components that pass through zero. Values that are
    /// not finite and positive are read as 1.
    fn abs_tol_scale(&self, _i: usize) -> f64 {
        1.0
    }
    /// How many leading components enter the adaptive error norm (default: all,
    /// [`OdeSystem::dim`]; values above it are read as it). A system augmented with quantities
    /// that should follow the step sequence chosen for the others — forward sensitivities, as
    /// CVODES does with its `errconS = false`, or quadratures — puts them last and returns the
    /// count of the leading ones; the error norm is then the RMS over those m components:
    /// err = sqrt((1/m) sum_{i < m} (est_i / sk_i)^2). Honoured by the explicit embedded pairs
    /// (`bs3`, `dopri5`, `tsit5`, `dop853`) and their initial-step guess; `radau5` controls
    /// every component.
    fn error_components(&self) -> usize {
        self.dim()
    }
    /// Polled once per step by every stepper; `true` stops the run with
    /// [`OdeStop::Interrupted`] (at the last accepted state). Default `false`.
    fn interrupted(&self) -> bool {
        false
    }
    /// How df/dy is stored for the implicit methods (default [`JacobianStructure::Dense`]).
    /// A banded structure (`lower`, `upper` bandwidths: df_i/dy_j = 0 unless
    /// i - lower <= j <= i + upper) makes the Jacobian, its finite differences and the LU
    /// factorisations of the Newton matrices cost O(n (lower + upper)^2) instead of O(n^3).
    /// Read once, when a solver is made.
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }
    /// Writes the Jacobian df/dy at (t, y) into `jac` (created with
    /// [`OdeSystem::jacobian_structure`] and zeroed before the call; set only the nonzero
    /// entries) and returns `true`. The default writes nothing and returns `false`: the
    /// implicit methods then form the Jacobian by forward differences of
    /// [`OdeSystem::rhs`] (counted as right-hand-side evaluations). Must not allocate.
    fn jacobian(&mut self, _t: f64, _y: &[f64], _jac: &mut JacobianMatrix) -> bool {
        false
    }
}

/// Receives output samples (t, y). Returning `ControlFlow::Break(())` stops the integration.
pub trait Observer {
    /// One output sample.
    fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()>;
    /// An event located at time `t` [s] with the interpolated state `y` (event function
    /// `index`). Called for non-terminal events (a `Break` stops the run with
    /// [`OdeStop::Observer`] at the event) and, just before the final sample, for the terminal
    /// one (its return value is then ignored). Default: ignore.
    fn event(&mut self, _index: usize, _t: f64, _y: &[f64]) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<F: FnMut(f64, &[f64]) -> ControlFlow<()>> Observer for F {
    fn observe(&mut self, t: f64, y: &[f64]) -> ControlFlow<()> {
        self(t, y)
    }
}

/// An observer that discards every sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _t: f64, _y: &[f64]) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Why an ODE integration stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum OdeStop {
    /// Reached t_end.
    Completed,
    /// Event function `index` changed sign; `t` is its located root [s].
    Event {
        /// Index of the event function.
        index: usize,
        /// Time of the event [s].
        t: f64,
    },
    /// The adaptive step fell below its floor `h_min` [s].
    StepSizeFloor {
        /// The step size that was refused [s].
        h: f64,
    },
    /// The state or its derivative became NaN or infinite.
    NonFinite,
    /// The maximum number of steps was taken.
    MaxSteps,
    /// The observer asked to stop.
    Observer,
    /// [`OdeSystem::interrupted`] returned true (polled once per step).
    Interrupted,
    /// The call was refused before any step: invalid stepper settings (e.g. `dt <= 0`,
    /// `rtol <= 0`), a non-finite or reversed time span (`t_end < t0`), `dt_out` not > 0, a
    /// non-finite `y0`, or `y0.len() != sys.dim()`. The report then holds (t0, y0) and no
    /// observer sample was delivered.
    InvalidInput,
}

/// Statistics and outcome of an ODE integration.
#[derive(Debug, Clone, PartialEq)]
pub struct OdeReport {
    /// Why it stopped.
    pub stop: OdeStop,
    /// Last time reached [s] (the event time for an event).
    pub t_reached: f64,
    /// State at `t_reached`.
    pub y: Vec<f64>,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (adaptive only).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
}

/// A first-order integrator that samples an observer on the output grid
/// t0, t0 + dt_out, t0 + 2 dt_out, ... (t_end and the stop time included).
///
/// Every [`SolverMethod`] of this module implements it by the one driver
/// [`solver::integrate`] over its [`Solver`], so the one-call path and the stepping API are
/// the same code. Contract:
/// - integration runs forward only (`t_end >= t0`); `dt_out > 0` (`f64::INFINITY` gives only
///   the first and last samples);
/// - the sample at t0 is always delivered first; grid samples strictly before the stop time
///   come from the stepper's interpolant (they never shorten or force a step); the final state
///   (t_end, the event time, or the last finite/accepted state for the other stops) is always
///   delivered last, once;
/// - an event fires where g_k changes sign in its [`OdeSystem::event_direction`] between the
///   start and the end of a step (by default from > 0 to <= 0); its time is the root of g_k on
///   the interpolant, found by Brent's method to about 1e-13 relative in t. A sign change that
///   reverts within one step is not seen. A terminal event ends the run
///   ([`OdeStop::Event`]); a non-terminal one goes to [`Observer::event`] and the run goes on;
/// - [`OdeSystem::interrupted`] is polled once per step ([`OdeStop::Interrupted`]);
/// - `OdeReport::rhs_evals` counts every call of [`OdeSystem::rhs`], including the initial
///   step-size guess of the adaptive methods, the final-point derivative of `rk4` and the
///   extra stages of `dop853`'s dense output; event-function calls are not counted.
pub trait OdeStepper {
    /// Stepper id, e.g. `dopri5`.
    fn id(&self) -> &'static str;
    /// Integrates `sys` from (t0, y0) to t_end.
    fn integrate<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        dt_out: f64,
        obs: &mut O,
    ) -> OdeReport;
}
