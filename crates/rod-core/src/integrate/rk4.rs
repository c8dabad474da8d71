//! Classical fixed-step Runge-Kutta 4 with cubic Hermite output and events.
//!
//! One step from (t, y) with step h (Kutta 1901; Hairer, Norsett & Wanner, *Solving Ordinary
//! Differential Equations I*, 2nd ed., Springer 1993, Table II.1.2):
//!
//! ```text
//! k1 = f(t, y)            k2 = f(t + h/2, y + h/2 k1)
//! k3 = f(t + h/2, y + h/2 k2)   k4 = f(t + h, y + h k3)
//! y_new = y + h/6 (k1 + 2 k2 + 2 k3 + k4)
//! ```
//!
//! Output samples and events use the cubic Hermite interpolant of the step built from
//! (y, f(t, y)) and (y_new, f(t + h, y_new)); the end derivative is the next step's k1, so a
//! run of N steps costs 4 N + 1 right-hand-side evaluations. The interpolant is third order
//! (local error O(h^4)), consistent with the global O(h^4) of the method.

use super::output::all_finite;
use super::{Observer, OdeReport, OdeStepper, OdeStop, OdeSystem, SolverMethod, SolverStats};
use crate::error::{positive, RodError};

/// Fixed-step RK4 with step `dt` [s], id `rk4`: a [`SolverMethod`] and an [`OdeStepper`].
///
/// Steps k start at t0 + k dt (no accumulated round-off); a step is shortened to land on the
/// stop time or a breakpoint exactly (a remainder below 1e-10 dt is merged into the previous
/// step), and after a breakpoint between grid times the steps go on to the grid. A `dt` that
/// is not finite and > 0 makes [`OdeStepper::integrate`] return [`OdeStop::InvalidInput`];
/// [`Rk4::new`] checks it up front.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Step size [s].
    pub dt: f64,
}

impl Rk4 {
    /// RK4 with step `dt` [s] (finite, > 0).
    pub fn new(dt: f64) -> Result<Self, RodError> {
        Ok(Self {
            dt: positive("dt", dt)?,
        })
    }
}

/// Cubic Hermite interpolant on [t, t + h] through (y0, f0) and (y1, f1), written to `out`.
#[inline]
pub(crate) fn hermite(
    t: f64,
    h: f64,
    y0: &[f64],
    f0: &[f64],
    y1: &[f64],
    f1: &[f64],
    s: f64,
    out: &mut [f64],
) {
    let th = (s - t) / h;
    let om = 1.0 - th;
    let h00 = (1.0 + 2.0 * th) * om * om;
    let h10 = th * om * om * h;
    let h01 = th * th * (3.0 - 2.0 * th);
    let h11 = -th * th * om * h;
    let n = out.len();
    let (y0, f0, y1, f1) = (&y0[..n], &f0[..n], &y1[..n], &f1[..n]);
    for i in 0..n {
        out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
    }
}

/// Per-run state of [`Rk4`]: stage buffers, the grid origin and index, the last step.
#[derive(Debug, Clone)]
pub struct Rk4State {
    /// Grid origin t0 [s]: steps k start at t0 + k dt.
    t0: f64,
    /// Index of the last grid time reached.
    k: u64,
    /// Grid index before the last step (to rewind to after a terminal event).
    k_before: u64,
    /// f at the start of the last step, and at its end.
    f: Vec<f64>,
    f_new: Vec<f64>,
    /// f_new holds f at the start of the next step (the swap is pending).
    pending: bool,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    /// Start and size of the last step.
    t_old: f64,
    h: f64,
}

impl Rk4State {
    #[inline]
    fn begin(&mut self) {
        if self.pending {
            std::mem::swap(&mut self.f, &mut self.f_new);
            self.pending = false;
        }
    }
}

impl SolverMethod for Rk4 {
    type State = Rk4State;

    fn order(&self) -> u32 {
        4
    }

    fn validate(&self) -> Result<(), RodError> {
        positive("dt", self.dt).map(|_| ())
    }

    fn new_state<S: OdeSystem + ?Sized>(&self, sys: &S, t0: f64) -> Rk4State {
        let n = sys.dim();
        Rk4State {
            t0,
            k: 0,
            k_before: 0,
            f: vec![0.0; n],
            f_new: vec![0.0; n],
            pending: false,
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            tmp: vec![0.0; n],
            t_old: t0,
            h: 0.0,
        }
    }

    fn start<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Rk4State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop> {
        sys.rhs(t, y, &mut st.f);
        stats.rhs_evals += 1;
        st.pending = false;
        if all_finite(&st.f) {
            Ok(())
        } else {
            Err(OdeStop::NonFinite)
        }
    }

    fn restart<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Rk4State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop> {
        // Back to the grid index before the cut step, then past every grid time <= t.
        st.k = st.k_before;
        while st.t0 + (st.k + 1) as f64 * self.dt <= t + 1e-10 * self.dt {
            st.k += 1;
        }
        self.start(st, sys, t, y, stats)
    }

    fn step<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Rk4State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        y_new: &mut [f64],
        landing: f64,
        stats: &mut SolverStats,
    ) -> Result<f64, OdeStop> {
        // The system's own dimension (a constant for most systems: loops unroll).
        let n = sys.dim();
        let dt = self.dt;
        st.begin();
        let grid = st.t0 + (st.k + 1) as f64 * dt;
        let mut t_next = grid;
        if t_next >= landing - 1e-10 * dt {
            t_next = landing;
        }
        let h = t_next - t;
        let h2 = 0.5 * h;
        // Slices of the known length n: no bounds checks, pointers in registers.
        let (y, y_new) = (&y[..n], &mut y_new[..n]);
        let (f, k2, k3, k4, tmp) = (
            &st.f[..n],
            &mut st.k2[..n],
            &mut st.k3[..n],
            &mut st.k4[..n],
            &mut st.tmp[..n],
        );
        for i in 0..n {
            tmp[i] = y[i] + h2 * f[i];
        }
        sys.rhs(t + h2, tmp, k2);
        for i in 0..n {
            tmp[i] = y[i] + h2 * k2[i];
        }
        sys.rhs(t + h2, tmp, k3);
        for i in 0..n {
            tmp[i] = y[i] + h * k3[i];
        }
        sys.rhs(t_next, tmp, k4);
        let h6 = h / 6.0;
        for i in 0..n {
            y_new[i] = y[i] + h6 * (f[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        stats.rhs_evals += 3;
        if !all_finite(y_new) {
            return Err(OdeStop::NonFinite);
        }
        sys.rhs(t_next, y_new, &mut st.f_new);
        stats.rhs_evals += 1;
        if !all_finite(&st.f_new) {
            return Err(OdeStop::NonFinite);
        }
        st.pending = true;
        st.t_old = t;
        st.h = h;
        st.k_before = st.k;
        // The grid time is consumed when reached (or merged into the landing time).
        if grid <= t_next + 1e-10 * dt {
            st.k += 1;
        }
        Ok(t_next)
    }

    fn prepare_dense<S: OdeSystem + ?Sized>(
        &self,
        _st: &mut Rk4State,
        _sys: &mut S,
        _y_old: &[f64],
        _y_new: &[f64],
        _stats: &mut SolverStats,
    ) {
    }

    #[inline]
    fn dense(&self, st: &Rk4State, y_old: &[f64], y_new: &[f64], s: f64, out: &mut [f64]) {
        hermite(st.t_old, st.h, y_old, &st.f, y_new, &st.f_new, s, out);
    }

    fn step_size(&self, _st: &Rk4State) -> f64 {
        self.dt
    }
}

impl OdeStepper for Rk4 {
    fn id(&self) -> &'static str {
        "rk4"
    }

    fn integrate<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        dt_out: f64,
        obs: &mut O,
    ) -> OdeReport {
        super::solver::integrate(self, sys, t0, y0, t_end, dt_out, obs)
    }
}
