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
//! with atol_i = atol s_i, s_i = [`super::OdeSystem::abs_tol_scale`] (1 unless the system
//! says otherwise).
//!
//! The step is accepted when err <= 1. Next step: h_new = h / fac with
//! fac = clamp(err^(0.2 - 0.75 beta) / err_old^beta / 0.9, 1/10, 5), beta = 0.04, and after a
//! rejection h_new = h / min(5, err^0.17 / 0.9) and no growth on the next accepted step (the
//! shared driver of [`super::adaptive`] with [`Controller::DOPRI5`]). The stages run on the
//! generic engine of [`super::tableau`] over [`TABLEAU`], with exactly the operation order of
//! the former hand-written loop (the results are pinned bit for bit by
//! `tests/integrate_bitpin.rs`).
//!
//! Dense output on theta = (s - t)/h in [0, 1] (4th order, Hairer's `CONTD5`):
//!
//! ```text
//! y(s) = r1 + theta (r2 + (1 - theta) (r3 + theta (r4 + (1 - theta) r5)))
//! r1 = y, r2 = y_new - y, r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h sum_i d_i k_i
//! ```

use super::adaptive::{adaptive_method, AdaptiveOptions, Controller};
use super::tableau::{fsal_pair, FsalWork, Tableau};
use crate::error::RodError;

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

/// The Dormand-Prince 5(4) pair as a [`Tableau`] (the public [`A`] padded to 7 columns).
pub const TABLEAU: Tableau<7> = Tableau {
    c: C,
    a: {
        let mut a = [[0.0; 7]; 7];
        let mut i = 0;
        while i < 7 {
            let mut j = 0;
            while j < 6 {
                a[i][j] = A[i][j];
                j += 1;
            }
            i += 1;
        }
        a
    },
    b: B,
    e: E,
    order: 5,
    embedded_order: 4,
    fsal: true,
};

/// Tolerances and step controls of [`Dopri5`] (the options of every adaptive method,
/// [`AdaptiveOptions`]).
pub type Dopri5Options = AdaptiveOptions;

/// Adaptive Dormand-Prince 5(4) (`Default`: [`Dopri5Options::default`]), id `dopri5`: a
/// [`super::SolverMethod`] (stepping API: `Dopri5::default().solver(&mut sys, t0, &y0)`) and an
/// [`super::OdeStepper`] (one call).
///
/// Stops: [`super::OdeStop::Completed`] at t_end, [`super::OdeStop::Event`] at a located
/// terminal event, [`super::OdeStop::StepSizeFloor`] when the controller asks for h < h_min
/// (or t + h == t) before the landing time, [`super::OdeStop::NonFinite`] when the initial
/// derivative is not finite or when repeated non-finite trial steps (each rejected, h divided
/// by 4) drive h below the floor, [`super::OdeStop::MaxSteps`] after `max_steps` accepted +
/// rejected steps, [`super::OdeStop::Observer`] when the observer breaks,
/// [`super::OdeStop::Interrupted`] when the system asks. Invalid options give
/// [`super::OdeStop::InvalidInput`] (use [`Dopri5::new`] or [`Dopri5::with_options`] to get
/// the error up front).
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

/// Dense coefficients r1..r5 of the last accepted step (Hairer's `CONTD5`, see the module
/// docs): r1 = y, r2 = y_new - y, r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h sum_i d_i k_i.
fn prepare_dense(w: &mut FsalWork<7, 5>, h_step: f64, y: &[f64], y_new: &[f64]) {
    let n = y.len();
    let (y, y_new) = (&y[..n], &y_new[..n]);
    let k: [&[f64]; 7] = std::array::from_fn(|j| &w.k[j][..n]);
    let [r0, r1, r2, r3, r4] = &mut w.r;
    let (r0, r1, r2, r3, r4) = (
        &mut r0[..n],
        &mut r1[..n],
        &mut r2[..n],
        &mut r3[..n],
        &mut r4[..n],
    );
    for i in 0..n {
        let ydiff = y_new[i] - y[i];
        let bspl = h_step * k[0][i] - ydiff;
        r0[i] = y[i];
        r1[i] = ydiff;
        r2[i] = bspl;
        r3[i] = ydiff - h_step * k[6][i] - bspl;
        let mut d = 0.0;
        for j in 0..7 {
            d += D[j] * k[j][i];
        }
        r4[i] = h_step * d;
    }
}

/// y(s) = r1 + theta (r2 + (1 - theta) (r3 + theta (r4 + (1 - theta) r5))), theta = (s - t)/h.
#[inline]
fn dense(
    w: &FsalWork<7, 5>,
    t: f64,
    h_step: f64,
    _y: &[f64],
    _y_new: &[f64],
    s: f64,
    o: &mut [f64],
) {
    let n = o.len();
    let [r0, r1, r2, r3, r4] = &w.r;
    let (r0, r1, r2, r3, r4) = (&r0[..n], &r1[..n], &r2[..n], &r3[..n], &r4[..n]);
    let th = (s - t) / h_step;
    let th1 = 1.0 - th;
    for i in 0..n {
        o[i] = r0[i] + th * (r1[i] + th1 * (r2[i] + th * (r3[i] + th1 * r4[i])));
    }
}

fsal_pair!(
    Dopri5,
    7,
    5,
    TABLEAU,
    5,
    Controller::DOPRI5,
    prepare_dense,
    dense
);
adaptive_method!(Dopri5, FsalWork<7, 5>, "dopri5", 5);
