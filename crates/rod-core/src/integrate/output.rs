//! Shared machinery of the ODE steppers: input checks, the output grid, event detection and
//! location by Brent's method on a step's interpolant. Buffers are allocated once per
//! integration (in [`Output::new`]); nothing here allocates per step.

use super::{Observer, OdeReport, OdeStop, OdeSystem};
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

/// What happened in [`Output::after_step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Outcome {
    /// Keep stepping.
    Continue,
    /// The run ended at `t` with the state in [`Output::y_stop`]: `stop` says why.
    Stop { stop: OdeStop, t: f64 },
}

/// Output grid, event state and scratch buffers of one integration.
pub(crate) struct Output {
    t0: f64,
    t_end: f64,
    dt_out: f64,
    /// Index of the next grid sample t0 + k dt_out not yet delivered.
    next_k: u64,
    /// Grid samples within `tol` of t_end are left to the final sample.
    tol: f64,
    /// Time of the last delivered sample.
    last_t: f64,
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    g_tmp: Vec<f64>,
    /// Interpolated state (samples, root finding).
    y_tmp: Vec<f64>,
    /// State at the stop time, when [`Outcome::Stop`] is returned.
    pub(crate) y_stop: Vec<f64>,
}

impl Output {
    /// Buffers for a system of dimension `n` with `n_ev` event functions.
    pub(crate) fn new(n: usize, n_ev: usize, t0: f64, t_end: f64, dt_out: f64) -> Self {
        let span = t_end - t0;
        Self {
            t0,
            t_end,
            dt_out,
            next_k: 1,
            tol: 1e-9 * dt_out.min(span.max(f64::MIN_POSITIVE)),
            last_t: f64::NEG_INFINITY,
            g_old: vec![0.0; n_ev],
            g_new: vec![0.0; n_ev],
            g_tmp: vec![0.0; n_ev],
            y_tmp: vec![0.0; n],
            y_stop: vec![0.0; n],
        }
    }

    /// Delivers the sample at t0 and evaluates the event functions there.
    pub(crate) fn start<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        sys: &mut S,
        obs: &mut O,
        y0: &[f64],
    ) -> Outcome {
        if !self.g_old.is_empty() {
            sys.events(self.t0, y0, &mut self.g_old);
        }
        self.deliver(obs, self.t0, y0)
    }

    /// Delivers the final state (t, y) of a run that stopped for a reason other than an event,
    /// the end time or the observer, unless a sample at `t` was already delivered.
    pub(crate) fn finish<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64, y: &[f64]) {
        if t > self.last_t {
            // The run stops anyway; a Break here changes nothing.
            let _ = obs.observe(t, y);
            self.last_t = t;
        }
    }

    fn deliver<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64, y: &[f64]) -> Outcome {
        self.last_t = t;
        match obs.observe(t, y) {
            ControlFlow::Continue(()) => Outcome::Continue,
            ControlFlow::Break(()) => {
                self.y_stop.copy_from_slice(y);
                Outcome::Stop {
                    stop: OdeStop::Observer,
                    t,
                }
            }
        }
    }

    #[inline]
    fn grid(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.dt_out
    }

    /// After an accepted step from `t_old` to `t_new` (state `y_new`), with `interp(t, out)`
    /// the step's interpolant on [t_old, t_new]: detects and locates events, delivers the grid
    /// samples of the step and, at t_end or an event, the final sample.
    pub(crate) fn after_step<S, O, F>(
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
        // Events: earliest located root among the functions that crossed from > 0 to <= 0.
        let mut event: Option<(usize, f64)> = None;
        if !self.g_new.is_empty() {
            sys.events(t_new, y_new, &mut self.g_new);
            for k in 0..self.g_new.len() {
                if self.g_old[k] > 0.0 && self.g_new[k] <= 0.0 {
                    let (g_tmp, y_tmp) = (&mut self.g_tmp, &mut self.y_tmp);
                    let mut g_of = |t: f64| {
                        interp(t, y_tmp);
                        sys.events(t, y_tmp, g_tmp);
                        g_tmp[k]
                    };
                    let xtol = 1e-15 * (t_new - t_old);
                    let te = brent(&mut g_of, t_old, t_new, self.g_old[k], self.g_new[k], xtol);
                    if event.map_or(true, |(_, t)| te < t) {
                        event = Some((k, te));
                    }
                }
            }
            std::mem::swap(&mut self.g_old, &mut self.g_new);
        }
        let (t_limit, is_end) = match event {
            Some((_, te)) => (te, false),
            None => (t_new, t_new >= self.t_end),
        };
        // Grid samples strictly before the stop (an event or t_end), or up to t_new.
        loop {
            let tk = self.grid(self.next_k);
            let inside = if event.is_some() || is_end {
                tk < t_limit - self.tol && tk < self.t_end - self.tol
            } else {
                tk <= t_new && tk < self.t_end - self.tol
            };
            if !inside {
                break;
            }
            self.next_k += 1;
            let mut y = std::mem::take(&mut self.y_tmp);
            if tk >= t_new {
                y.copy_from_slice(y_new);
            } else {
                interp(tk, &mut y);
            }
            let out = self.deliver(obs, tk, &y);
            self.y_tmp = y;
            if out != Outcome::Continue {
                return out;
            }
        }
        if let Some((index, te)) = event {
            if te >= t_new {
                self.y_stop.copy_from_slice(y_new);
            } else {
                interp(te, &mut self.y_stop);
            }
            self.deliver_final(obs, te);
            return Outcome::Stop {
                stop: OdeStop::Event { index, t: te },
                t: te,
            };
        }
        if is_end {
            self.y_stop.copy_from_slice(y_new);
            self.deliver_final(obs, t_new);
            return Outcome::Stop {
                stop: OdeStop::Completed,
                t: t_new,
            };
        }
        Outcome::Continue
    }

    /// Delivers the final sample (t, `y_stop`); a Break there changes nothing, the run ends
    /// anyway for its own reason.
    fn deliver_final<O: Observer + ?Sized>(&mut self, obs: &mut O, t: f64) {
        self.last_t = t;
        let _ = obs.observe(t, &self.y_stop);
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
