//! The adaptive driver shared by the embedded Runge-Kutta pairs (`dopri5`, `dop853`, `tsit5`,
//! `bs3`): options, error-norm tolerances, Hairer's initial step, the PI step controller and
//! the accept/reject loop of one step. Each pair supplies only its stages, its error estimate
//! and its dense output.
//!
//! Sources: E. Hairer, S. P. Norsett and G. Wanner, *Solving Ordinary Differential Equations
//! I*, 2nd ed., Springer 1993: Section II.4 (error norm, eq. 4.11; the initial step, algorithm
//! after eq. 4.14) and Section IV.2 / the codes DOPRI5 and DOP853 (the PI "Lund" stabilised
//! controller).
//!
//! One attempt from (t, y) with step h gives y_new and an error norm
//!
//! ```text
//! err = sqrt( (1/n) sum_i (est_i / (atol_i + rtol max(|y_i|, |y_new_i|)))^2 )
//! ```
//!
//! (est the pair's local error estimate, atol_i = atol s_i with s_i =
//! [`OdeSystem::abs_tol_scale`]). The step is accepted when err <= 1. Next step
//! (the [`Controller`]):
//!
//! ```text
//! h_new = h / fac,  fac = clamp(err^(1/k - 0.75 beta) / err_old^beta / safety, 1/fac_max, 1/fac_min)
//! ```
//!
//! with k the exponent of the pair's error estimate (5 for `dopri5`/`tsit5`, 8 for `dop853`, 3
//! for `bs3`), err_old = max(err of the last accepted step, 1e-4), no growth on the step after
//! a rejection; after a rejection h_new = h / min(1/fac_min, err^(1/k - 0.75 beta) / safety).
//! A non-finite trial is rejected with h/4. A step that would cross the next landing time
//! (stop time or breakpoint) within 1 % is stretched or shortened to land on it exactly.

use super::output::all_finite;
use super::{OdeStop, OdeSystem, SolverStats};
use crate::error::{non_negative, positive, RodError};

/// Tolerances and step controls of the adaptive methods ([`super::Dopri5`],
/// [`super::Dop853`], [`super::Tsit5`], [`super::Bs3`]).
///
/// Defaults ([`AdaptiveOptions::default`]): rtol = 1e-6, atol = 1e-9, h_init = None
/// (automatic, Hairer's algorithm), h_min = 1e-12 s, h_max = infinity, max_steps = 1,000,000.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (scaled per component by [`OdeSystem::abs_tol_scale`]).
    pub atol: f64,
    /// Initial step [s] (None: automatic).
    pub h_init: Option<f64>,
    /// Step-size floor [s]: a smaller step stops with `StepSizeFloor`.
    pub h_min: f64,
    /// Largest step [s].
    pub h_max: f64,
    /// Maximum number of accepted + rejected steps.
    pub max_steps: usize,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

impl AdaptiveOptions {
    /// Checks the options: rtol finite and > 0 (and at least 1e-15, below which round-off
    /// dominates), atol finite and non-negative, h_init (if given) finite and > 0, h_min
    /// finite and non-negative, h_max > 0 (may be infinite) and at least h_min, max_steps at
    /// least 1. The error names the field and carries the value.
    pub fn validate(&self) -> Result<(), RodError> {
        positive("rtol", self.rtol)?;
        if self.rtol < 1e-15 {
            return Err(RodError::OutOfRange {
                field: "rtol",
                value: self.rtol,
                range: "[1e-15, inf)",
            });
        }
        non_negative("atol", self.atol)?;
        if let Some(h) = self.h_init {
            positive("h_init", h)?;
        }
        non_negative("h_min", self.h_min)?;
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(RodError::NotPositive {
                field: "h_max",
                value: self.h_max,
            });
        }
        if self.h_max < self.h_min {
            return Err(RodError::OutOfRange {
                field: "h_max",
                value: self.h_max,
                range: "[h_min, inf]",
            });
        }
        if self.max_steps == 0 {
            return Err(RodError::BadCount {
                field: "max_steps",
                value: 0,
                reason: "at least one step is needed",
            });
        }
        Ok(())
    }

    /// These options with the tolerances `rtol`, `atol`, validated.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Result<Self, RodError> {
        let o = Self {
            rtol,
            atol,
            ..Self::default()
        };
        o.validate()?;
        Ok(o)
    }
}

/// The PI step-size controller of a pair (see the module docs):
/// fac = clamp(err^(1/k - 0.75 beta) / err_old^beta / safety, 1/fac_max, 1/fac_min).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    /// 1/k, k the exponent of the error estimate (0.2 for a 5(4) pair).
    pub inv_k: f64,
    /// PI weight beta (Hairer: 0.04 for DOPRI5); 0 gives the pure I controller.
    pub beta: f64,
    /// Safety factor (0.9).
    pub safety: f64,
    /// Smallest step ratio h_new/h (0.2 for DOPRI5, 0.333 for DOP853).
    pub fac_min: f64,
    /// Largest step ratio h_new/h (10 for DOPRI5, 6 for DOP853).
    pub fac_max: f64,
}

impl Controller {
    /// The controller of Hairer's DOPRI5: k = 5, beta = 0.04, safety 0.9, step ratio in
    /// [0.2, 10].
    pub const DOPRI5: Self = Self {
        inv_k: 0.2,
        beta: 0.04,
        safety: 0.9,
        fac_min: 0.2,
        fac_max: 10.0,
    };
}

/// What the adaptive driver needs from an embedded pair: its stages and error estimate of one
/// attempt, the step-end derivative, and its dense output.
pub(crate) trait EmbeddedPair {
    /// Stage buffers.
    type Work;
    /// Order used by the initial-step guess (the propagated solution's order).
    const ORDER: u32;
    /// The step controller.
    const CONTROL: Controller;
    /// Buffers for dimension `n`.
    fn new_work(n: usize) -> Self::Work;
    /// The slot of f(t, y) at the start of the next attempt (after [`EmbeddedPair::begin`]).
    fn f0(w: &mut Self::Work) -> &mut [f64];
    /// Makes the derivative at the end of the last accepted step the first stage of the next
    /// attempt (FSAL swap), if that is still pending.
    fn begin(w: &mut Self::Work);
    /// One attempt from (t, y) with step h to t_new: the stages, y_new and the error norm
    /// with the tolerances `atol` (per component) and `rtol`. Returns (err, rhs calls).
    fn attempt<S: OdeSystem + ?Sized>(
        w: &mut Self::Work,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        t_new: f64,
        y_new: &mut [f64],
        atol: &[f64],
        rtol: f64,
    ) -> (f64, usize);
    /// The derivative stages that the next step reuses are finite (FSAL: the last stage).
    fn trial_finite(w: &Self::Work) -> bool;
    /// After acceptance: makes f(t_new, y_new) available (FSAL: nothing to do; otherwise one
    /// evaluation) and, when it is finite, marks the swap pending. Returns (finite, rhs calls).
    fn accept<S: OdeSystem + ?Sized>(
        w: &mut Self::Work,
        sys: &mut S,
        t_new: f64,
        y_new: &[f64],
    ) -> (bool, usize);
    /// Prepares the dense output of the last accepted step [t, t + h] (rhs calls made).
    fn prepare_dense<S: OdeSystem + ?Sized>(
        w: &mut Self::Work,
        sys: &mut S,
        t: f64,
        h: f64,
        y_old: &[f64],
        y_new: &[f64],
    ) -> usize;
    /// Dense output at s in the last accepted step [t, t + h] (after prepare_dense).
    fn dense(w: &Self::Work, t: f64, h: f64, y_old: &[f64], y_new: &[f64], s: f64, out: &mut [f64]);
}

/// Per-run state of an adaptive method (opaque): the pair's stage buffers `W`, the
/// per-component absolute tolerances and the controller's memory.
#[derive(Debug, Clone)]
pub struct AdaptiveState<W> {
    pub(crate) work: W,
    atol: Vec<f64>,
    /// The step the controller proposes for the next attempt [s].
    pub(crate) h: f64,
    err_old: f64,
    last_rejected: bool,
    last_nonfinite: bool,
    /// Start and size of the last accepted step (the dense output's variable).
    pub(crate) t_old: f64,
    pub(crate) h_step: f64,
}

impl<W> AdaptiveState<W> {
    pub(crate) fn new<P: EmbeddedPair<Work = W>, S: OdeSystem + ?Sized>(
        sys: &S,
        opts: &AdaptiveOptions,
    ) -> Self {
        let n = sys.dim();
        let atol = (0..n)
            .map(|i| {
                let s = sys.abs_tol_scale(i);
                opts.atol * if s.is_finite() && s > 0.0 { s } else { 1.0 }
            })
            .collect();
        Self {
            work: P::new_work(n),
            atol,
            h: 0.0,
            err_old: 1e-4,
            last_rejected: false,
            last_nonfinite: false,
            t_old: 0.0,
            h_step: 0.0,
        }
    }
}

/// Hairer's initial step guess of a method of order `order` (one rhs evaluation, at
/// t0 + h0 with y0 + h0 f0).
fn initial_step<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    order: u32,
    opts: &AdaptiveOptions,
    atol: &[f64],
    y1: &mut [f64],
    f1: &mut [f64],
) -> f64 {
    let n = y0.len();
    // Norms over the error components (OdeSystem::error_components).
    let m = sys.error_components().min(n);
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..m {
        let sk = atol[i] + opts.rtol * y0[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y0[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(opts.h_max);
    for i in 0..n {
        y1[i] = y0[i] + h * f0[i];
    }
    sys.rhs(t0 + h, y1, f1);
    let mut der2 = 0.0;
    for i in 0..m {
        let sk = atol[i] + opts.rtol * y0[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    if !der2.is_finite() {
        return h;
    }
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        // 1.0 / 5.0 is exactly the 0.2 of Hairer's DOPRI5.
        (0.01 / der12).powf(1.0 / order as f64)
    };
    (100.0 * h).min(h1).min(opts.h_max)
}

/// Scratch buffers of the initial-step guess (allocated once, at the start).
pub(crate) fn start<P: EmbeddedPair, S: OdeSystem + ?Sized>(
    opts: &AdaptiveOptions,
    st: &mut AdaptiveState<P::Work>,
    sys: &mut S,
    t: f64,
    y: &[f64],
    stats: &mut SolverStats,
) -> Result<(), OdeStop> {
    let f0 = P::f0(&mut st.work);
    sys.rhs(t, y, f0);
    stats.rhs_evals += 1;
    if !all_finite(f0) {
        return Err(OdeStop::NonFinite);
    }
    st.t_old = t;
    st.h_step = 0.0;
    st.h = match opts.h_init {
        Some(h) => h.min(opts.h_max),
        None => {
            let n = y.len();
            let (mut y1, mut f1) = (vec![0.0; n], vec![0.0; n]);
            stats.rhs_evals += 1;
            let f0 = P::f0(&mut st.work);
            initial_step(sys, t, y, f0, P::ORDER, opts, &st.atol, &mut y1, &mut f1)
        }
    };
    Ok(())
}

/// Restarts at (t, y) (after a terminal event): a fresh first stage, the controller's step and
/// memory kept.
pub(crate) fn restart<P: EmbeddedPair, S: OdeSystem + ?Sized>(
    st: &mut AdaptiveState<P::Work>,
    sys: &mut S,
    t: f64,
    y: &[f64],
    stats: &mut SolverStats,
) -> Result<(), OdeStop> {
    P::begin(&mut st.work);
    let f0 = P::f0(&mut st.work);
    sys.rhs(t, y, f0);
    stats.rhs_evals += 1;
    st.t_old = t;
    st.h_step = 0.0;
    if all_finite(f0) {
        Ok(())
    } else {
        Err(OdeStop::NonFinite)
    }
}

/// One accepted step from (t, y) not past `landing` (on it exactly when it gets within 1 %):
/// attempts, rejections and the controller. Returns t_new, with y_new filled.
pub(crate) fn step<P: EmbeddedPair, S: OdeSystem + ?Sized>(
    opts: &AdaptiveOptions,
    st: &mut AdaptiveState<P::Work>,
    sys: &mut S,
    t: f64,
    y: &[f64],
    y_new: &mut [f64],
    landing: f64,
    stats: &mut SolverStats,
) -> Result<f64, OdeStop> {
    let ctl = P::CONTROL;
    P::begin(&mut st.work);
    loop {
        if stats.steps + stats.rejected >= opts.max_steps {
            return Err(OdeStop::MaxSteps);
        }
        let h = st.h;
        let remaining = landing - t;
        let is_last = t + 1.01 * h >= landing;
        if !is_last && (h < opts.h_min || t + h <= t) {
            return Err(if st.last_nonfinite {
                OdeStop::NonFinite
            } else {
                OdeStop::StepSizeFloor { h }
            });
        }
        let h_step = if is_last { remaining } else { h };
        let t_new = if is_last { landing } else { t + h_step };
        let (err, calls) = P::attempt(
            &mut st.work,
            sys,
            t,
            y,
            h_step,
            t_new,
            y_new,
            &st.atol,
            opts.rtol,
        );
        stats.rhs_evals += calls;
        if !err.is_finite() || !all_finite(y_new) || !P::trial_finite(&st.work) {
            stats.rejected += 1;
            st.last_rejected = true;
            st.last_nonfinite = true;
            st.h = 0.25 * h_step;
            continue;
        }
        st.last_nonfinite = false;
        let fac11 = err.powf(ctl.inv_k - 0.75 * ctl.beta);
        if err <= 1.0 {
            let (finite, calls) = P::accept(&mut st.work, sys, t_new, y_new);
            stats.rhs_evals += calls;
            if !finite {
                stats.rejected += 1;
                st.last_rejected = true;
                st.last_nonfinite = true;
                st.h = 0.25 * h_step;
                continue;
            }
            st.t_old = t;
            st.h_step = h_step;
            let fac = (fac11 / st.err_old.powf(ctl.beta) / ctl.safety)
                .clamp(1.0 / ctl.fac_max, 1.0 / ctl.fac_min);
            let mut h_new = h_step / fac;
            if st.last_rejected {
                h_new = h_new.min(h_step);
            }
            st.err_old = err.max(1e-4);
            st.last_rejected = false;
            if is_last && h_step < h {
                // Shortened to land on a stop time or breakpoint: do not let the short step
                // shrink the next one below the proposal it was cut from.
                h_new = h_new.max(h);
            }
            st.h = h_new.min(opts.h_max);
            return Ok(t_new);
        }
        stats.rejected += 1;
        st.last_rejected = true;
        st.h = h_step / (1.0 / ctl.fac_min).min(fac11 / ctl.safety);
    }
}

/// Implements [`super::SolverMethod`] and [`super::OdeStepper`] for an adaptive method type
/// `$ty` with a field `opts: AdaptiveOptions` and an [`EmbeddedPair`] impl.
macro_rules! adaptive_method {
    ($ty:ty, $work:ty, $id:literal, $order:expr) => {
        impl $crate::integrate::SolverMethod for $ty {
            type State = $crate::integrate::AdaptiveState<$work>;

            fn order(&self) -> u32 {
                $order
            }

            fn validate(&self) -> Result<(), $crate::RodError> {
                self.opts.validate()
            }

            fn new_state<S: $crate::integrate::OdeSystem + ?Sized>(
                &self,
                sys: &S,
                _t0: f64,
            ) -> Self::State {
                $crate::integrate::adaptive::AdaptiveState::new::<$ty, S>(sys, &self.opts)
            }

            fn start<S: $crate::integrate::OdeSystem + ?Sized>(
                &self,
                st: &mut Self::State,
                sys: &mut S,
                t: f64,
                y: &[f64],
                stats: &mut $crate::integrate::SolverStats,
            ) -> Result<(), $crate::integrate::OdeStop> {
                $crate::integrate::adaptive::start::<$ty, S>(&self.opts, st, sys, t, y, stats)
            }

            fn restart<S: $crate::integrate::OdeSystem + ?Sized>(
                &self,
                st: &mut Self::State,
                sys: &mut S,
                t: f64,
                y: &[f64],
                stats: &mut $crate::integrate::SolverStats,
            ) -> Result<(), $crate::integrate::OdeStop> {
                $crate::integrate::adaptive::restart::<$ty, S>(st, sys, t, y, stats)
            }

            #[inline]
            fn step<S: $crate::integrate::OdeSystem + ?Sized>(
                &self,
                st: &mut Self::State,
                sys: &mut S,
                t: f64,
                y: &[f64],
                y_new: &mut [f64],
                landing: f64,
                stats: &mut $crate::integrate::SolverStats,
            ) -> Result<f64, $crate::integrate::OdeStop> {
                $crate::integrate::adaptive::step::<$ty, S>(
                    &self.opts, st, sys, t, y, y_new, landing, stats,
                )
            }

            fn prepare_dense<S: $crate::integrate::OdeSystem + ?Sized>(
                &self,
                st: &mut Self::State,
                sys: &mut S,
                y_old: &[f64],
                y_new: &[f64],
                stats: &mut $crate::integrate::SolverStats,
            ) {
                stats.rhs_evals +=
                    <$ty as $crate::integrate::adaptive::EmbeddedPair>::prepare_dense(
                        &mut st.work,
                        sys,
                        st.t_old,
                        st.h_step,
                        y_old,
                        y_new,
                    );
            }

            #[inline]
            fn dense(
                &self,
                st: &Self::State,
                y_old: &[f64],
                y_new: &[f64],
                s: f64,
                out: &mut [f64],
            ) {
                <$ty as $crate::integrate::adaptive::EmbeddedPair>::dense(
                    &st.work, st.t_old, st.h_step, y_old, y_new, s, out,
                );
            }

            fn step_size(&self, st: &Self::State) -> f64 {
                st.h
            }
        }

        impl $crate::integrate::OdeStepper for $ty {
            fn id(&self) -> &'static str {
                $id
            }

            fn integrate<
                S: $crate::integrate::OdeSystem + ?Sized,
                O: $crate::integrate::Observer + ?Sized,
            >(
                &self,
                sys: &mut S,
                t0: f64,
                y0: &[f64],
                t_end: f64,
                dt_out: f64,
                obs: &mut O,
            ) -> $crate::integrate::OdeReport {
                $crate::integrate::solver::integrate(self, sys, t0, y0, t_end, dt_out, obs)
            }
        }
    };
}

pub(crate) use adaptive_method;
