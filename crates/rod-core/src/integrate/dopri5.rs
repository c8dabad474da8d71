//! Adaptive Dormand-Prince 5(4) with FSAL, PI step control, dense output and events.
//!
//! Sources: J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta formulae",
//! *J. Comput. Appl. Math.* 6 (1980) 19-26 (the tableau, [`A`], [`B`], [`C`], [`E`]); E. Hairer,
//! S. P. Norsett and G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer
//! 1993: Table II.5.2 (tableau), Section II.4 (error norm, eq. 4.11; initial step, algorithm
//! after eq. 4.14), Section IV.2 / code DOPRI5 (PI "Lund" stabilisation, beta = 0.04), Section
//! II.6 (the continuous extension, coefficients [`D`] of the code's `CONTD5`).
//!
//! One step from (t, y) with step h and k1 = f(t, y) (FSAL: k1 is the previous step's k7):
//!
//! ```text
//! k_i = f(t + c_i h, y + h sum_j a_ij k_j),  i = 2..7
//! y_new = y + h sum_i b_i k_i            (5th order; b = a_7j, so k7 = f(t + h, y_new))
//! err_i = h sum_i e_i k_i                (e = b - b_hat, b_hat the embedded 4th order)
//! err = sqrt( (1/n) sum_i (err_i / (atol_i + rtol max(|y_i|, |y_new_i|)))^2 )
//! ```
//!
//! with atol_i = atol s_i, s_i = [`OdeSystem::abs_tol_scale`] (1 unless the system says
//! otherwise).
//!
//! The step is accepted when err <= 1. Next step: h_new = h / fac with
//! fac = clamp(err^(0.2 - 0.75 beta) / err_old^beta / 0.9, 1/10, 5), beta = 0.04, and after a
//! rejection h_new = h / min(5, err^0.17 / 0.9) and no growth on the next accepted step.
//!
//! Dense output on theta = (s - t)/h in [0, 1] (4th order, Hairer's `CONTD5`):
//!
//! ```text
//! y(s) = r1 + theta (r2 + (1 - theta) (r3 + theta (r4 + (1 - theta) r5)))
//! r1 = y, r2 = y_new - y, r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h sum_i d_i k_i
//! ```

use super::output::{all_finite, check_call, invalid, Outcome, Output};
use super::{Observer, OdeReport, OdeStepper, OdeStop, OdeSystem};
use crate::error::{non_negative, positive, RodError};

/// Nodes c_i of the Dormand-Prince 5(4) tableau (c_1 = 0).
pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Coefficients a_ij (row i = stage, lower triangular) of the Dormand-Prince 5(4) tableau.
pub const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// Fifth-order weights b_i (equal to the last row of [`A`]: first same as last).
pub const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];

/// Error weights e_i = b_i - b_hat_i, with b_hat the embedded fourth-order weights.
pub const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Dense-output coefficients d_i of the fourth-order continuous extension (Hairer's `CONTD5`).
pub const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;

/// Tolerances and step controls of [`Dopri5`].
///
/// Defaults ([`Dopri5Options::default`]): rtol = 1e-6, atol = 1e-9, h_init = None (automatic,
/// Hairer's algorithm), h_min = 1e-12 s, h_max = infinity, max_steps = 1,000,000.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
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

impl Default for Dopri5Options {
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

impl Dopri5Options {
    /// Checks the options: rtol finite and > 0 (and >= 1e-15, below which round-off
    /// dominates), atol finite and >= 0, h_init (if given) finite and > 0, h_min finite and
    /// >= 0, h_max > 0 (may be infinite) and >= h_min, max_steps >= 1.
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
}

/// Adaptive Dormand-Prince 5(4) (`Default`: [`Dopri5Options::default`]).
///
/// Stops: [`OdeStop::Completed`] at t_end, [`OdeStop::Event`] at a located event,
/// [`OdeStop::StepSizeFloor`] when the controller asks for h < h_min (or t + h == t) before
/// t_end, [`OdeStop::NonFinite`] when the initial derivative is not finite or when repeated
/// non-finite trial steps (each rejected, h divided by 4) drive h below the floor,
/// [`OdeStop::MaxSteps`] after `max_steps` accepted + rejected steps, [`OdeStop::Observer`]
/// when the observer breaks, [`OdeStop::Interrupted`] when [`OdeSystem::interrupted`] returns
/// true before a step. Invalid options give [`OdeStop::InvalidInput`] (use
/// [`Dopri5::new`] or [`Dopri5::with_options`] to get the error up front).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dopri5 {
    /// Options.
    pub opts: Dopri5Options,
}

impl Dopri5 {
    /// Dopri5 with the given tolerances and the other options at their defaults.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, RodError> {
        Self::with_options(Dopri5Options {
            rtol,
            atol,
            ..Dopri5Options::default()
        })
    }

    /// Dopri5 with validated options (see [`Dopri5Options::validate`]).
    pub fn with_options(opts: Dopri5Options) -> Result<Self, RodError> {
        opts.validate()?;
        Ok(Self { opts })
    }
}

/// Stage buffers of one integration.
struct Work {
    k: [Vec<f64>; 7],
    y_new: Vec<f64>,
    tmp: Vec<f64>,
    r: [Vec<f64>; 5],
}

impl Work {
    fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            y_new: vec![0.0; n],
            tmp: vec![0.0; n],
            r: std::array::from_fn(|_| vec![0.0; n]),
        }
    }
}

/// Hairer's initial step guess (one rhs evaluation, at t0 + h0 y0 + h0 f0).
fn initial_step<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    opts: &Dopri5Options,
    atol: &[f64],
    y1: &mut [f64],
    f1: &mut [f64],
) -> f64 {
    let n = y0.len();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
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
    for i in 0..n {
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
        (0.01 / der12).powf(0.2)
    };
    (100.0 * h).min(h1).min(opts.h_max)
}

impl OdeStepper for Dopri5 {
    fn id(&self) -> &'static str {
        "dopri5"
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
        let opts = self.opts;
        if opts.validate().is_err() || !check_call(n, t0, y0, t_end, dt_out) {
            return invalid(t0, y0);
        }
        let mut w = Work::new(n);
        let atol: Vec<f64> = (0..n)
            .map(|i| {
                let s = sys.abs_tol_scale(i);
                opts.atol * if s.is_finite() && s > 0.0 { s } else { 1.0 }
            })
            .collect();
        let mut y = y0.to_vec();
        let mut out = Output::new(n, sys.n_events(), t0, t_end, dt_out);
        let (mut steps, mut rejected, mut rhs_evals) = (0usize, 0usize, 0usize);
        let report = |stop: OdeStop, t: f64, y: &[f64], s: usize, r: usize, e: usize| OdeReport {
            stop,
            t_reached: t,
            y: y.to_vec(),
            steps: s,
            rejected: r,
            rhs_evals: e,
        };

        if let Outcome::Stop { stop, t } = out.start(sys, obs, &y) {
            return report(stop, t, &out.y_stop, 0, 0, 0);
        }
        if t_end <= t0 {
            return report(OdeStop::Completed, t0, &y, 0, 0, 0);
        }
        let mut t = t0;
        sys.rhs(t, &y, &mut w.k[0]);
        rhs_evals += 1;
        if !all_finite(&w.k[0]) {
            return report(OdeStop::NonFinite, t, &y, 0, 0, rhs_evals);
        }
        let mut h = match opts.h_init {
            Some(h) => h.min(opts.h_max),
            None => {
                let [k0, k1, ..] = &mut w.k;
                rhs_evals += 1;
                initial_step(sys, t, &y, k0, &opts, &atol, &mut w.tmp, k1)
            }
        };
        let mut err_old: f64 = 1e-4;
        let mut last_rejected = false;
        let mut last_nonfinite = false;

        loop {
            if sys.interrupted() {
                out.finish(obs, t, &y);
                return report(OdeStop::Interrupted, t, &y, steps, rejected, rhs_evals);
            }
            if steps + rejected >= opts.max_steps {
                out.finish(obs, t, &y);
                return report(OdeStop::MaxSteps, t, &y, steps, rejected, rhs_evals);
            }
            let remaining = t_end - t;
            let is_last = t + 1.01 * h >= t_end;
            if !is_last && (h < opts.h_min || t + h <= t) {
                let stop = if last_nonfinite {
                    OdeStop::NonFinite
                } else {
                    OdeStop::StepSizeFloor { h }
                };
                out.finish(obs, t, &y);
                return report(stop, t, &y, steps, rejected, rhs_evals);
            }
            let h_step = if is_last { remaining } else { h };
            let t_new = if is_last { t_end } else { t + h_step };

            // Stages 2..7.
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = 0.0;
                    for j in 0..s {
                        acc += A[s][j] * w.k[j][i];
                    }
                    w.tmp[i] = y[i] + h_step * acc;
                }
                let ts = if s >= 5 { t_new } else { t + C[s] * h_step };
                sys.rhs(ts, &w.tmp, &mut w.k[s]);
            }
            rhs_evals += 6;
            // The 5th-order solution is the argument of the last stage (b = a_7j).
            w.y_new.copy_from_slice(&w.tmp);

            let mut err_sum = 0.0;
            for i in 0..n {
                let mut e = 0.0;
                for j in 0..7 {
                    e += E[j] * w.k[j][i];
                }
                let sk = atol[i] + opts.rtol * y[i].abs().max(w.y_new[i].abs());
                err_sum += (h_step * e / sk).powi(2);
            }
            let err = (err_sum / n.max(1) as f64).sqrt();

            if !err.is_finite() || !all_finite(&w.y_new) || !all_finite(&w.k[6]) {
                rejected += 1;
                last_rejected = true;
                last_nonfinite = true;
                h = 0.25 * h_step;
                continue;
            }
            last_nonfinite = false;
            let fac11 = err.powf(0.2 - 0.75 * BETA);
            if err <= 1.0 {
                // Accepted: dense output, events and samples, then FSAL.
                steps += 1;
                for i in 0..n {
                    let ydiff = w.y_new[i] - y[i];
                    let bspl = h_step * w.k[0][i] - ydiff;
                    w.r[0][i] = y[i];
                    w.r[1][i] = ydiff;
                    w.r[2][i] = bspl;
                    w.r[3][i] = ydiff - h_step * w.k[6][i] - bspl;
                    let mut d = 0.0;
                    for j in 0..7 {
                        d += D[j] * w.k[j][i];
                    }
                    w.r[4][i] = h_step * d;
                }
                let r = &w.r;
                let interp = |s: f64, o: &mut [f64]| {
                    let th = (s - t) / h_step;
                    let th1 = 1.0 - th;
                    for i in 0..o.len() {
                        o[i] = r[0][i]
                            + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
                    }
                };
                if let Outcome::Stop { stop, t } =
                    out.after_step(sys, obs, t, t_new, &w.y_new, interp)
                {
                    return report(stop, t, &out.y_stop, steps, rejected, rhs_evals);
                }
                std::mem::swap(&mut y, &mut w.y_new);
                w.k.swap(0, 6);
                t = t_new;
                let fac = (fac11 / err_old.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h_step / fac;
                if last_rejected {
                    h_new = h_new.min(h_step);
                }
                err_old = err.max(1e-4);
                last_rejected = false;
                h = h_new.min(opts.h_max);
            } else {
                rejected += 1;
                last_rejected = true;
                h = h_step / (1.0 / FAC_MIN).min(fac11 / SAFETY);
            }
        }
    }
}
