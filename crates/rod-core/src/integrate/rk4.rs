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

use super::output::{all_finite, check_call, invalid, Outcome, Output};
use super::{Observer, OdeReport, OdeStepper, OdeStop, OdeSystem};
use crate::error::{positive, RodError};

/// Fixed-step RK4 with step `dt` [s].
///
/// Steps k start at t0 + k dt (no accumulated round-off); the last step is shortened to land
/// on t_end exactly (a remainder below 1e-10 dt is merged into the previous step). A `dt` that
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
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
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
        let n = sys.dim();
        let dt = self.dt;
        if !(dt.is_finite() && dt > 0.0 && check_call(n, t0, y0, t_end, dt_out)) {
            return invalid(t0, y0);
        }
        // All buffers of the run, allocated once.
        let mut y = y0.to_vec();
        let mut f = vec![0.0; n];
        let mut y_new = vec![0.0; n];
        let mut f_new = vec![0.0; n];
        let mut k2 = vec![0.0; n];
        let mut k3 = vec![0.0; n];
        let mut k4 = vec![0.0; n];
        let mut tmp = vec![0.0; n];
        let mut out = Output::new(n, sys.n_events(), t0, t_end, dt_out);

        let mut steps = 0usize;
        let mut rhs_evals = 0usize;
        let mut t = t0;
        let report = |stop: OdeStop, t: f64, y: &[f64], steps: usize, rhs_evals: usize| OdeReport {
            stop,
            t_reached: t,
            y: y.to_vec(),
            steps,
            rejected: 0,
            rhs_evals,
        };

        if let Outcome::Stop { stop, t } = out.start(sys, obs, &y) {
            return report(stop, t, &out.y_stop, 0, 0);
        }
        if t_end <= t0 {
            out.finish(obs, t0, &y);
            return report(OdeStop::Completed, t0, &y, 0, 0);
        }
        sys.rhs(t, &y, &mut f);
        rhs_evals += 1;
        if !all_finite(&f) {
            return report(OdeStop::NonFinite, t, &y, steps, rhs_evals);
        }
        loop {
            if sys.interrupted() {
                out.finish(obs, t, &y);
                return report(OdeStop::Interrupted, t, &y, steps, rhs_evals);
            }
            let mut t_next = t0 + (steps + 1) as f64 * dt;
            if t_next >= t_end - 1e-10 * dt {
                t_next = t_end;
            }
            let h = t_next - t;
            let h2 = 0.5 * h;
            for i in 0..n {
                tmp[i] = y[i] + h2 * f[i];
            }
            sys.rhs(t + h2, &tmp, &mut k2);
            for i in 0..n {
                tmp[i] = y[i] + h2 * k2[i];
            }
            sys.rhs(t + h2, &tmp, &mut k3);
            for i in 0..n {
                tmp[i] = y[i] + h * k3[i];
            }
            sys.rhs(t_next, &tmp, &mut k4);
            let h6 = h / 6.0;
            for i in 0..n {
                y_new[i] = y[i] + h6 * (f[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            rhs_evals += 3;
            if !all_finite(&y_new) {
                out.finish(obs, t, &y);
                return report(OdeStop::NonFinite, t, &y, steps, rhs_evals);
            }
            sys.rhs(t_next, &y_new, &mut f_new);
            rhs_evals += 1;
            if !all_finite(&f_new) {
                out.finish(obs, t, &y);
                return report(OdeStop::NonFinite, t, &y, steps, rhs_evals);
            }
            steps += 1;
            let (yr, fr, ynr, fnr) = (&y, &f, &y_new, &f_new);
            let interp = |s: f64, o: &mut [f64]| hermite(t, h, yr, fr, ynr, fnr, s, o);
            if let Outcome::Stop { stop, t } = out.after_step(sys, obs, t, t_next, &y_new, interp) {
                return report(stop, t, &out.y_stop, steps, rhs_evals);
            }
            std::mem::swap(&mut y, &mut y_new);
            std::mem::swap(&mut f, &mut f_new);
            t = t_next;
        }
    }
}
