//! Radau IIA of order 5: the implicit three-stage collocation method for stiff systems, with
//! simplified Newton iterations, the embedded error estimate and step control of Hairer and
//! Wanner's RADAU5, and dense output from the collocation polynomial. Id `radau5`.
//!
//! Sources: E. Hairer and G. Wanner, *Solving Ordinary Differential Equations II. Stiff and
//! Differential-Algebraic Problems*, 2nd ed., Springer 1996: Section IV.5 (Radau IIA,
//! Table 5.6), Section IV.8 ("Implementation of implicit Runge-Kutta methods": the simplified
//! Newton iteration in transformed variables, eqs. 8.15-8.18, its stopping criterion 8.10-8.12,
//! the error estimate 8.19-8.20, the step-size strategy 8.21-8.25 with Gustafsson's
//! predictive controller) and the authors' Fortran code RADAU5 (version of 1996), whose
//! constants and control flow this follows.
//!
//! **The method.** One step of size h from (t, y) solves for the stage increments
//! Z = (z1, z2, z3), z_i = Y_i - y,
//!
//! ```text
//! z_i = h sum_j a_ij f(t + c_j h, y + z_j),   c = ((4 - sqrt 6)/10, (4 + sqrt 6)/10, 1)
//! y_new = y + z3                               (stiffly accurate: b = last row of A)
//! ```
//!
//! (order 5, L-stable). **Simplified Newton.** With J = df/dy at the step start and the
//! transformation T that block-diagonalises A^{-1}, T^{-1} A^{-1} T = diag(gamma,
//! [[alpha, -beta], [beta, alpha]]) (gamma = 3.6378, alpha +- i beta = 2.6811 +- 3.0504 i),
//! each iteration in W = T^{-1} Z solves one real and one complex linear system,
//!
//! ```text
//! (gamma/h I - J) dW1 = (T^{-1} F)_1 - gamma/h W1
//! ((alpha + i beta)/h I - J) (dW2 + i dW3) = (T^{-1} F)_2 + i (T^{-1} F)_3
//!                                            - (alpha + i beta)/h (W2 + i W3)
//! ```
//!
//! (F the three stage derivatives), so a step costs one real and one complex LU of dimension
//! n (reused while h is unchanged) and three right-hand sides per iteration. The iteration
//! starts from the collocation polynomial of the last step, at most 7 iterations; it stops
//! when eta ||dW|| <= kappa (eta = theta / (1 - theta), theta the observed contraction) with
//! kappa = max(10 u / rtol', min(0.03, rtol'^(1/2))); a contraction theta >= 0.99, or one too
//! slow to converge in the iterations left, rejects the step with a smaller h. The Jacobian
//! is reused over steps while theta <= 0.001 ([`NewtonOptions::jacobian_reuse`]); h is kept
//! (and so the LU) when the controller would change it by a factor in [1, 1.2].
//!
//! **Error estimate** (RADAU5's `ESTRAD`): err = ||(gamma/h I - J)^{-1} (f(t, y) +
//! (d1 z1 + d2 z2 + d3 z3)/h)||, d = (-(13 + 7 sqrt 6)/3, (-13 + 7 sqrt 6)/3, -1/3), a third-order
//! estimate filtered by the real LU (bounded as h |J| grows); on the first step and after a
//! rejection, an estimate above 1 is recomputed once with f at y + err. The norm is
//! sqrt((1/n) sum (e_i / sc_i)^2), sc_i = atol'_i + rtol' |y_i| at the step start. Because the
//! estimate is of order 3 while the solution is of order 5, the user tolerances are mapped as
//! RADAU5 does: rtol' = 0.1 rtol^(2/3), atol'_i = rtol' atol s_i / rtol (s_i =
//! [`OdeSystem::abs_tol_scale`]), so that the global error follows rtol.
//!
//! **Step size**: h_new = h / q, q = clamp(err^(1/4) / fac, 1/8, 5), fac = min(0.9, 0.9 (1 + 2
//! nit) / (newt + 2 nit)) (newt the iterations used, nit = 7); with Gustafsson's predictive
//! correction q = max(q, (h_acc / h) (err^2 / err_acc)^(1/4) / 0.9) after the first accepted
//! step. A rejected first step is retried with h / 10.
//!
//! **Dense output** from the collocation polynomial through (t, y), (t + c_i h, y + z_i):
//!
//! ```text
//! y(t_new + s h) = y_new + s (k1 + (s - c2 + 1) (k2 + (s - c1 + 1) k3)),  s in [-1, 0]
//! k1 = (z2 - z3)/(c2 - 1),  k2 = ((z1 - z2)/(c1 - c2) - k1)/(c1 - 1),
//! k3 = k2 - ((z1 - z2)/(c1 - c2) - z1/c1)/c2
//! ```
//!
//! (order 3 inside the step, exact at its ends; Section IV.8, eq. 8.27). The same polynomial
//! extrapolated gives the next step's Newton starting values.
//!
//! **Jacobian** from [`OdeSystem::jacobian`] in the storage of
//! [`OdeSystem::jacobian_structure`] (dense or banded), or by forward differences of the
//! right-hand side when the system supplies none (n evaluations dense, lower + upper + 1
//! banded; counted in `rhs_evals`). Only y' = f(t, y) (identity mass matrix) is handled.

use super::jacobian::{finite_difference, FdWork, JacobianMatrix, JacobianStructure};
use super::linear::{Lu, C64};
use super::output::all_finite;
use super::solver::integrate;
use super::{
    AdaptiveOptions, Observer, OdeReport, OdeStepper, OdeStop, OdeSystem, SolverMethod, SolverStats,
};
use crate::error::RodError;

/// sqrt(6).
const SQ6: f64 = 2.449_489_742_783_178;
/// Collocation nodes c1, c2 (c3 = 1).
pub const C1: f64 = (4.0 - SQ6) / 10.0;
/// Second collocation node.
pub const C2: f64 = (4.0 + SQ6) / 10.0;
const C1M1: f64 = C1 - 1.0;
const C2M1: f64 = C2 - 1.0;
const C1MC2: f64 = C1 - C2;
/// Error-estimate weights d1, d2, d3 (RADAU5's DD1..DD3).
pub const DD: [f64; 3] = [
    -(13.0 + 7.0 * SQ6) / 3.0,
    (-13.0 + 7.0 * SQ6) / 3.0,
    -1.0 / 3.0,
];
/// The transformation T (T^{-1} A^{-1} T block diagonal), row-major, RADAU5's T11..T33.
pub const T: [[f64; 3]; 3] = [
    [
        9.123_239_487_089_294_279_2e-2,
        -0.141_255_295_020_954_208_43,
        -3.002_919_410_514_742_449_2e-2,
    ],
    [
        0.241_717_932_707_107_018_96,
        0.204_129_352_293_799_931_99,
        0.382_942_112_757_261_937_79,
    ],
    [0.966_048_182_615_092_936_19, 1.0, 0.0],
];
/// T^{-1}, RADAU5's TI11..TI33.
pub const TI: [[f64; 3]; 3] = [
    [
        4.325_579_890_063_155_351_0,
        0.339_199_251_815_809_869_54,
        0.541_770_539_935_874_871_19,
    ],
    [
        -4.178_718_591_551_904_727_3,
        -0.327_682_820_761_062_387_08,
        0.476_623_554_500_550_451_96,
    ],
    [
        -0.502_872_634_945_786_875_95,
        2.571_926_949_855_605_429_2,
        -0.596_039_204_828_224_924_97,
    ],
];

/// (gamma, alpha, beta): the eigenvalues gamma and alpha +- i beta of A^{-1} (RADAU5's U1,
/// ALPH, BETA after inversion).
pub fn eigenvalues() -> (f64, f64, f64) {
    let c81 = 81f64.cbrt();
    let c9 = 9f64.cbrt();
    let u1 = (6.0 + c81 - c9) / 30.0;
    let alph = (12.0 - c81 + c9) / 60.0;
    let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
    let cno = alph * alph + beta * beta;
    (1.0 / u1, alph / cno, beta / cno)
}

/// The Radau IIA coefficient matrix A (Hairer-Wanner II, Table IV.5.6), row-major.
pub fn butcher_a() -> [[f64; 3]; 3] {
    [
        [
            (88.0 - 7.0 * SQ6) / 360.0,
            (296.0 - 169.0 * SQ6) / 1800.0,
            (-2.0 + 3.0 * SQ6) / 225.0,
        ],
        [
            (296.0 + 169.0 * SQ6) / 1800.0,
            (88.0 + 7.0 * SQ6) / 360.0,
            (-2.0 - 3.0 * SQ6) / 225.0,
        ],
        [(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0],
    ]
}

/// Settings of the simplified Newton iteration of [`Radau5`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Largest number of iterations per step (RADAU5's NIT; default 7, >= 1).
    pub max_iter: usize,
    /// The Jacobian is reused for the next step while the observed contraction theta is at
    /// most this (RADAU5's THET; default 0.001, in [0, 1); 0 recomputes it at every step).
    pub jacobian_reuse: f64,
    /// Stopping tolerance kappa of the iteration in the error norm (RADAU5's FNEWT; None:
    /// max(10 u / rtol', min(0.03, rtol'^(1/2))), see the module docs; else in (0, 1)).
    pub tol: Option<f64>,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iter: 7,
            jacobian_reuse: 0.001,
            tol: None,
        }
    }
}

impl NewtonOptions {
    /// Checks the settings (the error names the field and carries the value).
    pub fn validate(&self) -> Result<(), RodError> {
        if self.max_iter == 0 {
            return Err(RodError::BadCount {
                field: "newton.max_iter",
                value: 0,
                reason: "at least one Newton iteration",
            });
        }
        let r = self.jacobian_reuse;
        if !(r.is_finite() && (0.0..1.0).contains(&r)) {
            return Err(RodError::OutOfRange {
                field: "newton.jacobian_reuse",
                value: r,
                range: "[0, 1)",
            });
        }
        if let Some(k) = self.tol {
            if !(k.is_finite() && k > 0.0 && k < 1.0) {
                return Err(RodError::OutOfRange {
                    field: "newton.tol",
                    value: k,
                    range: "(0, 1)",
                });
            }
        }
        Ok(())
    }
}

/// Radau IIA of order 5 (see the module docs), id `radau5`: a [`SolverMethod`] (stepping
/// API, events, breakpoints, dense output) and an [`OdeStepper`].
///
/// `opts` are the adaptive options of every method ([`AdaptiveOptions`]; `rtol`, `atol` are
/// the user tolerances, mapped internally as in RADAU5); `newton` the iteration's settings.
/// Stops as [`super::Dopri5`]; a Newton matrix that cannot be factorised halves the step.
///
/// ```
/// use rod_core::integrate::stiff_models::StiffLinear;
/// use rod_core::integrate::{NoObserver, OdeStepper, OdeStop, Radau5};
/// // y1' = -y1, y2' = -1e6 (y2 - cos t) - sin t: eigenvalues -1 and -1e6.
/// let mut sys = StiffLinear::new(1e6)?;
/// let y0 = sys.initial_state();
/// let r = Radau5::new(1e-6, 1e-9)?.integrate(&mut sys, 0.0, &y0, 10.0, 10.0, &mut NoObserver);
/// assert_eq!(r.stop, OdeStop::Completed);
/// let exact = sys.exact(10.0);
/// assert!((r.y[0] - exact[0]).abs() < 1e-7 && (r.y[1] - exact[1]).abs() < 1e-7);
/// assert!(r.steps < 200, "{} steps", r.steps);
/// # Ok::<(), rod_core::RodError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Radau5 {
    /// Tolerances and step controls.
    pub opts: AdaptiveOptions,
    /// The Newton iteration.
    pub newton: NewtonOptions,
}

impl Radau5 {
    /// Radau5 at (rtol, atol), the other settings default.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, RodError> {
        Self::with_options(
            AdaptiveOptions::with_tolerances(rtol, atol)?,
            NewtonOptions::default(),
        )
    }

    /// Radau5 with validated options.
    pub fn with_options(opts: AdaptiveOptions, newton: NewtonOptions) -> Result<Self, RodError> {
        let m = Self { opts, newton };
        m.validate()?;
        Ok(m)
    }

    /// The internal relative tolerance rtol' = 0.1 rtol^(2/3) (see the module docs).
    pub fn internal_rtol(&self) -> f64 {
        0.1 * self.opts.rtol.powf(2.0 / 3.0)
    }
}

/// Per-run state of [`Radau5`]: the Jacobian, the two LU factorisations, the stage buffers,
/// the collocation polynomial of the last step and the controller's memory, with work
/// counters.
#[derive(Debug, Clone)]
pub struct Radau5State {
    n: usize,
    jac: JacobianMatrix,
    e1: Lu<f64>,
    e2: Lu<C64>,
    fd: FdWork,
    /// Per-component absolute tolerance atol'_i.
    atol: Vec<f64>,
    rtol: f64,
    fnewt: f64,
    /// f(t, y) at the start of the next step.
    f0: Vec<f64>,
    /// Stage increments Z (z1, z2, z3), transformed W, scratch F.
    z: [Vec<f64>; 3],
    w: [Vec<f64>; 3],
    f: [Vec<f64>; 3],
    scal: Vec<f64>,
    tmp: Vec<f64>,
    err_v: Vec<f64>,
    cbuf: Vec<C64>,
    /// Collocation polynomial of the last accepted step (k1, k2, k3 of the module docs).
    cont: [Vec<f64>; 3],
    /// Controller.
    h: f64,
    h_old: f64,
    h_acc: f64,
    err_acc: f64,
    theta: f64,
    faccon: f64,
    first: bool,
    reject: bool,
    /// The Jacobian must be recomputed at the next step start.
    jac_stale: bool,
    /// The current Jacobian was computed at the current step start.
    caljac: bool,
    /// Step size of the current factorisations (NaN: none).
    lu_h: f64,
    /// Start the Newton iteration from zero (first step, after a restart).
    guess_zero: bool,
    accepted: usize,
    /// End and size of the last accepted step (the dense output's variable).
    t_new: f64,
    h_step: f64,
    /// Counters.
    jac_evals: usize,
    factorisations: usize,
    newton_iters: usize,
}

impl Radau5State {
    /// Jacobian evaluations so far (exact or by differences).
    pub fn jacobian_evals(&self) -> usize {
        self.jac_evals
    }
    /// Pairs of LU factorisations (one real, one complex) so far.
    pub fn factorisations(&self) -> usize {
        self.factorisations
    }
    /// Newton iterations so far.
    pub fn newton_iterations(&self) -> usize {
        self.newton_iters
    }
}

/// Hairer's initial step guess for a method of order 5 (Solving ODEs I, Section II.4), one
/// rhs evaluation.
fn initial_step<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    st: &mut Radau5State,
    opts: &AdaptiveOptions,
) -> f64 {
    let n = y0.len();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        let sk = st.atol[i] + st.rtol * y0[i].abs();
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
        st.tmp[i] = y0[i] + h * f0[i];
    }
    let f1 = &mut st.f[0];
    sys.rhs(t0 + h, &st.tmp, f1);
    let mut der2 = 0.0;
    for i in 0..n {
        let sk = st.atol[i] + st.rtol * y0[i].abs();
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

/// The collocation polynomial of an accepted step in Newton form (RADAU5's CONT(2..4)): from
/// the stage increments z_k = u(c_k) - y_n (c = C1, C2, 1), the divided differences
/// [k1, k2, k3] with, for theta in units of the step counted from its end,
/// u(1 + theta) - y_n = z3 + theta (k1 + (theta - C2M1) (k2 + (theta - C1M1) k3)).
/// Used by the dense output and the next step's Newton start.
#[inline]
fn collocation_coefficients(z1: f64, z2: f64, z3: f64) -> [f64; 3] {
    let k1 = (z2 - z3) / C2M1;
    let ak = (z1 - z2) / C1MC2;
    let acont3 = (ak - z1 / C1) / C2;
    let k2 = (ak - k1) / C1M1;
    [k1, k2, k2 - acont3]
}

/// Why a Newton iteration gave up: the step to retry with.
enum NewtonFail {
    /// Retry with this step size.
    Retry(f64),
}

impl Radau5 {
    /// Factorises E1 = gamma/h I - J and E2 = (alpha + i beta)/h I - J.
    fn factor(&self, st: &mut Radau5State, h: f64) -> bool {
        let (g, a, b) = eigenvalues();
        st.factorisations += 1;
        let ok = st.e1.factor(g / h, &st.jac).is_ok()
            && st.e2.factor(C64::new(a / h, b / h), &st.jac).is_ok();
        st.lu_h = if ok { h } else { f64::NAN };
        ok
    }

    fn jacobian<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) {
        st.jac.fill_zero();
        if !sys.jacobian(t, y, &mut st.jac) {
            stats.rhs_evals += finite_difference(sys, t, y, &st.f0, &mut st.jac, &mut st.fd);
        }
        st.jac_evals += 1;
        st.jac_stale = false;
        st.caljac = true;
        st.lu_h = f64::NAN;
    }

    /// Newton starting values Z, W for a step of size h (zero, or the last collocation
    /// polynomial extrapolated).
    fn guess(&self, st: &mut Radau5State, h: f64) {
        let n = st.n;
        if st.guess_zero {
            for k in 0..3 {
                st.z[k].iter_mut().for_each(|v| *v = 0.0);
                st.w[k].iter_mut().for_each(|v| *v = 0.0);
            }
            return;
        }
        let c3q = h / st.h_old;
        let c1q = C1 * c3q;
        let c2q = C2 * c3q;
        for i in 0..n {
            let (ak1, ak2, ak3) = (st.cont[0][i], st.cont[1][i], st.cont[2][i]);
            let z1 = c1q * (ak1 + (c1q - C2M1) * (ak2 + (c1q - C1M1) * ak3));
            let z2 = c2q * (ak1 + (c2q - C2M1) * (ak2 + (c2q - C1M1) * ak3));
            let z3 = c3q * (ak1 + (c3q - C2M1) * (ak2 + (c3q - C1M1) * ak3));
            st.z[0][i] = z1;
            st.z[1][i] = z2;
            st.z[2][i] = z3;
            for k in 0..3 {
                st.w[k][i] = TI[k][0] * z1 + TI[k][1] * z2 + TI[k][2] * z3;
            }
        }
    }

    /// The simplified Newton iteration (RADAU5's loop 40): Ok(iterations) on convergence.
    fn newton<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        stats: &mut SolverStats,
    ) -> Result<usize, NewtonFail> {
        let n = st.n;
        let nit = self.newton.max_iter;
        let (g, a, b) = eigenvalues();
        let (fac1, alphn, betan) = (g / h, a / h, b / h);
        let c = [C1, C2, 1.0];
        st.faccon = st.faccon.max(f64::EPSILON).powf(0.8);
        st.theta = self.newton.jacobian_reuse;
        let mut newt = 0usize;
        let mut dynold = 0.0;
        let mut thqold = 0.0;
        loop {
            if newt >= nit {
                return Err(NewtonFail::Retry(0.5 * h));
            }
            for k in 0..3 {
                for i in 0..n {
                    st.tmp[i] = y[i] + st.z[k][i];
                }
                sys.rhs(t + c[k] * h, &st.tmp, &mut st.f[k]);
            }
            stats.rhs_evals += 3;
            if !(all_finite(&st.f[0]) && all_finite(&st.f[1]) && all_finite(&st.f[2])) {
                return Err(NewtonFail::Retry(0.5 * h));
            }
            // Right-hand sides in W: T^{-1} F - Lambda W / h.
            for i in 0..n {
                let (a1, a2, a3) = (st.f[0][i], st.f[1][i], st.f[2][i]);
                let r1 = TI[0][0] * a1 + TI[0][1] * a2 + TI[0][2] * a3;
                let r2 = TI[1][0] * a1 + TI[1][1] * a2 + TI[1][2] * a3;
                let r3 = TI[2][0] * a1 + TI[2][1] * a2 + TI[2][2] * a3;
                let (w1, w2, w3) = (st.w[0][i], st.w[1][i], st.w[2][i]);
                st.tmp[i] = r1 - w1 * fac1;
                st.cbuf[i] = C64::new(r2 - w2 * alphn + w3 * betan, r3 - w3 * alphn - w2 * betan);
            }
            st.e1.solve(&mut st.tmp);
            st.e2.solve(&mut st.cbuf);
            newt += 1;
            st.newton_iters += 1;
            let mut dyno = 0.0;
            for i in 0..n {
                let s = st.scal[i];
                let (d1, d2, d3) = (st.tmp[i], st.cbuf[i].re, st.cbuf[i].im);
                dyno += (d1 / s).powi(2) + (d2 / s).powi(2) + (d3 / s).powi(2);
            }
            let dyno = (dyno / (3 * n.max(1)) as f64).sqrt();
            if !dyno.is_finite() {
                return Err(NewtonFail::Retry(0.5 * h));
            }
            if newt > 1 && newt < nit {
                let thq = dyno / dynold;
                st.theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                if st.theta < 0.99 {
                    st.faccon = st.theta / (1.0 - st.theta);
                    let left = (nit - 1 - newt) as i32;
                    let dyth = st.faccon * dyno * st.theta.powi(left) / st.fnewt;
                    if dyth >= 1.0 {
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        let hhfac = 0.8 * qnewt.powf(-1.0 / (4.0 + left as f64));
                        return Err(NewtonFail::Retry(hhfac * h));
                    }
                } else {
                    return Err(NewtonFail::Retry(0.5 * h));
                }
            }
            dynold = dyno.max(f64::EPSILON);
            for i in 0..n {
                let w1 = st.w[0][i] + st.tmp[i];
                let w2 = st.w[1][i] + st.cbuf[i].re;
                let w3 = st.w[2][i] + st.cbuf[i].im;
                st.w[0][i] = w1;
                st.w[1][i] = w2;
                st.w[2][i] = w3;
                st.z[0][i] = T[0][0] * w1 + T[0][1] * w2 + T[0][2] * w3;
                st.z[1][i] = T[1][0] * w1 + T[1][1] * w2 + T[1][2] * w3;
                st.z[2][i] = T[2][0] * w1 + w2;
            }
            if st.faccon * dyno <= st.fnewt {
                return Ok(newt);
            }
        }
    }

    /// RADAU5's `ESTRAD`: the error norm of the converged step.
    fn error<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        stats: &mut SolverStats,
    ) -> f64 {
        let n = st.n;
        let hee = [DD[0] / h, DD[1] / h, DD[2] / h];
        // f[1] keeps (d . z)/h for the refinement.
        for i in 0..n {
            let e = hee[0] * st.z[0][i] + hee[1] * st.z[1][i] + hee[2] * st.z[2][i];
            st.f[1][i] = e;
            st.err_v[i] = e + st.f0[i];
        }
        st.e1.solve(&mut st.err_v);
        let norm = |v: &[f64], scal: &[f64]| -> f64 {
            let s: f64 = v.iter().zip(scal).map(|(e, s)| (e / s).powi(2)).sum();
            (s / n.max(1) as f64).sqrt().max(1e-10)
        };
        let mut err = norm(&st.err_v, &st.scal);
        if err >= 1.0 && (st.first || st.reject) {
            for i in 0..n {
                st.tmp[i] = y[i] + st.err_v[i];
            }
            sys.rhs(t, &st.tmp, &mut st.f[0]);
            stats.rhs_evals += 1;
            for i in 0..n {
                st.err_v[i] = st.f[0][i] + st.f[1][i];
            }
            st.e1.solve(&mut st.err_v);
            err = norm(&st.err_v, &st.scal);
        }
        if err.is_nan() {
            f64::INFINITY
        } else {
            err
        }
    }
}

impl SolverMethod for Radau5 {
    type State = Radau5State;

    fn order(&self) -> u32 {
        5
    }

    fn validate(&self) -> Result<(), RodError> {
        self.opts.validate()?;
        self.newton.validate()
    }

    fn new_state<S: OdeSystem + ?Sized>(&self, sys: &S, _t0: f64) -> Radau5State {
        let n = sys.dim();
        let structure: JacobianStructure = sys.jacobian_structure();
        let rtol = self.internal_rtol();
        let quot = self.opts.atol / self.opts.rtol;
        let atol = (0..n)
            .map(|i| {
                let s = sys.abs_tol_scale(i);
                rtol * quot * if s.is_finite() && s > 0.0 { s } else { 1.0 }
            })
            .collect();
        let fnewt = self
            .newton
            .tol
            .unwrap_or_else(|| (10.0 * f64::EPSILON / rtol).max(0.03f64.min(rtol.sqrt())));
        let v = || vec![0.0; n];
        Radau5State {
            n,
            jac: JacobianMatrix::new(n, structure),
            e1: Lu::new(n, structure),
            e2: Lu::new(n, structure),
            fd: FdWork::new(n),
            atol,
            rtol,
            fnewt,
            f0: v(),
            z: [v(), v(), v()],
            w: [v(), v(), v()],
            f: [v(), v(), v()],
            scal: v(),
            tmp: v(),
            err_v: v(),
            cbuf: vec![C64::default(); n],
            cont: [v(), v(), v()],
            h: 0.0,
            h_old: 0.0,
            h_acc: 0.0,
            err_acc: 1e-2,
            theta: 0.0,
            faccon: 1.0,
            first: true,
            reject: false,
            jac_stale: true,
            caljac: false,
            lu_h: f64::NAN,
            guess_zero: true,
            accepted: 0,
            t_new: 0.0,
            h_step: 0.0,
            jac_evals: 0,
            factorisations: 0,
            newton_iters: 0,
        }
    }

    fn start<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop> {
        sys.rhs(t, y, &mut st.f0);
        stats.rhs_evals += 1;
        if !all_finite(&st.f0) {
            return Err(OdeStop::NonFinite);
        }
        st.t_new = t;
        st.h_step = 0.0;
        st.h = match self.opts.h_init {
            Some(h) => h.min(self.opts.h_max),
            None => {
                stats.rhs_evals += 1;
                let f0 = std::mem::take(&mut st.f0);
                let h = initial_step(sys, t, y, &f0, st, &self.opts);
                st.f0 = f0;
                h
            }
        };
        Ok(())
    }

    fn restart<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        stats: &mut SolverStats,
    ) -> Result<(), OdeStop> {
        sys.rhs(t, y, &mut st.f0);
        stats.rhs_evals += 1;
        st.t_new = t;
        st.h_step = 0.0;
        st.guess_zero = true;
        st.jac_stale = true;
        if all_finite(&st.f0) {
            Ok(())
        } else {
            Err(OdeStop::NonFinite)
        }
    }

    fn step<S: OdeSystem + ?Sized>(
        &self,
        st: &mut Radau5State,
        sys: &mut S,
        t: f64,
        y: &[f64],
        y_new: &mut [f64],
        landing: f64,
        stats: &mut SolverStats,
    ) -> Result<f64, OdeStop> {
        let n = st.n;
        let opts = &self.opts;
        let nit = self.newton.max_iter as f64;
        const SAFE: f64 = 0.9;
        const FACL: f64 = 5.0;
        const FACR: f64 = 1.0 / 8.0;
        for i in 0..n {
            st.scal[i] = st.atol[i] + st.rtol * y[i].abs();
        }
        let mut nonfinite = false;
        loop {
            if stats.steps + stats.rejected >= opts.max_steps {
                return Err(OdeStop::MaxSteps);
            }
            let h = st.h;
            let is_last = t + 1.01 * h >= landing;
            if !is_last && (h < opts.h_min || t + h <= t) {
                return Err(if nonfinite {
                    OdeStop::NonFinite
                } else {
                    OdeStop::StepSizeFloor { h }
                });
            }
            let h_step = if is_last { landing - t } else { h };
            if st.jac_stale {
                self.jacobian(st, sys, t, y, stats);
            }
            if st.lu_h.to_bits() != h_step.to_bits() && !self.factor(st, h_step) {
                // A singular Newton matrix: halve the step.
                stats.rejected += 1;
                st.reject = true;
                st.h = 0.5 * h_step;
                continue;
            }
            self.guess(st, h_step);
            let newt = match self.newton(st, sys, t, y, h_step, stats) {
                Ok(k) => k,
                Err(NewtonFail::Retry(h_new)) => {
                    stats.rejected += 1;
                    st.reject = true;
                    nonfinite = !st.f.iter().all(|f| all_finite(f));
                    st.h = h_new;
                    if !st.caljac {
                        st.jac_stale = true;
                    }
                    continue;
                }
            };
            let err = self.error(st, sys, t, y, h_step, stats);
            let fac = SAFE.min(SAFE * (1.0 + 2.0 * nit) / (newt as f64 + 2.0 * nit));
            let mut quot = (err.powf(0.25) / fac).clamp(FACR, FACL);
            let mut h_new = h_step / quot;
            if err < 1.0 {
                // Gustafsson's predictive controller.
                if st.accepted > 0 {
                    let facgus = ((st.h_acc / h_step) * (err * err / st.err_acc).powf(0.25) / SAFE)
                        .clamp(FACR, FACL);
                    quot = quot.max(facgus);
                    h_new = h_step / quot;
                }
                let t_new = if is_last { landing } else { t + h_step };
                for i in 0..n {
                    y_new[i] = y[i] + st.z[2][i];
                }
                // f at the new point, into f[0] first (kept out of f0 until it is finite).
                sys.rhs(t_new, y_new, &mut st.f[0]);
                stats.rhs_evals += 1;
                if !all_finite(y_new) || !all_finite(&st.f[0]) {
                    stats.rejected += 1;
                    st.reject = true;
                    nonfinite = true;
                    st.h = 0.25 * h_step;
                    if !st.caljac {
                        st.jac_stale = true;
                    }
                    continue;
                }
                std::mem::swap(&mut st.f0, &mut st.f[0]);
                st.h_acc = h_step;
                st.err_acc = err.max(1e-2);
                for i in 0..n {
                    let [k1, k2, k3] = collocation_coefficients(st.z[0][i], st.z[1][i], st.z[2][i]);
                    st.cont[0][i] = k1;
                    st.cont[1][i] = k2;
                    st.cont[2][i] = k3;
                }
                st.h_old = h_step;
                st.t_new = t_new;
                st.h_step = h_step;
                st.first = false;
                st.guess_zero = false;
                st.accepted += 1;
                h_new = h_new.min(opts.h_max);
                if st.reject {
                    h_new = h_new.min(h_step);
                }
                st.reject = false;
                let reuse = st.theta <= self.newton.jacobian_reuse;
                let qt = h_new / h_step;
                st.h = if reuse && (1.0..=1.2).contains(&qt) {
                    h_step
                } else {
                    h_new
                };
                if is_last && h_step < h {
                    // Shortened to land on a stop time or breakpoint: the next step starts from
                    // the proposal it was cut from.
                    st.h = st.h.max(h);
                }
                st.jac_stale = !reuse;
                st.caljac = false;
                return Ok(t_new);
            }
            stats.rejected += 1;
            st.reject = true;
            st.h = if st.first { 0.1 * h_step } else { h_new };
            if !st.caljac {
                st.jac_stale = true;
            }
        }
    }

    fn prepare_dense<S: OdeSystem + ?Sized>(
        &self,
        _st: &mut Radau5State,
        _sys: &mut S,
        _y_old: &[f64],
        _y_new: &[f64],
        _stats: &mut SolverStats,
    ) {
    }

    #[inline]
    fn dense(&self, st: &Radau5State, _y_old: &[f64], y_new: &[f64], s: f64, out: &mut [f64]) {
        let th = (s - st.t_new) / st.h_step;
        let [k1, k2, k3] = &st.cont;
        for i in 0..st.n {
            out[i] = y_new[i] + th * (k1[i] + (th - C2M1) * (k2[i] + (th - C1M1) * k3[i]));
        }
    }

    fn step_size(&self, st: &Radau5State) -> f64 {
        st.h
    }
}

impl OdeStepper for Radau5 {
    fn id(&self) -> &'static str {
        "radau5"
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
        integrate(self, sys, t0, y0, t_end, dt_out, obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    c[i][j] += a[i][k] * b[k][j];
                }
            }
        }
        c
    }

    fn inverse(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        let mut inv = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
                let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
                inv[i][j] = (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / det;
            }
        }
        inv
    }

    #[test]
    fn transformation_block_diagonalises_the_inverse_coefficient_matrix() {
        let (g, a, b) = eigenvalues();
        let ti_t = mat_mul(&TI, &T);
        let lam = mat_mul(&mat_mul(&TI, &inverse(&butcher_a())), &T);
        let want = [[g, 0.0, 0.0], [0.0, a, -b], [0.0, b, a]];
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (ti_t[i][j] - id).abs() < 1e-14,
                    "T^-1 T ({i},{j}) = {}",
                    ti_t[i][j]
                );
                assert!(
                    (lam[i][j] - want[i][j]).abs() < 1e-12,
                    "({i},{j}): {} vs {}",
                    lam[i][j],
                    want[i][j]
                );
            }
        }
        // Collocation: row sums of A are the nodes; b = last row (stiffly accurate).
        let am = butcher_a();
        for (i, c) in [C1, C2, 1.0].into_iter().enumerate() {
            assert!((am[i].iter().sum::<f64>() - c).abs() < 1e-15);
        }
    }

    /// y' = A y with A = [[-2, 1], [0, -50]]: a linear test system for the step-size pieces.
    struct Linear2;

    impl OdeSystem for Linear2 {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -2.0 * y[0] + y[1];
            dy[1] = -50.0 * y[1];
        }
    }

    /// `initial_step` is Hairer's formula (Solving ODEs I, II.4) with the state's weights
    /// sk = atol_i + rtol |y0_i|: h0 = 0.01 d0 / d1, one explicit Euler step for d2, then
    /// min(100 h0, (0.01 / max(d1, d2))^(1/5), h_max); written out here independently.
    #[test]
    #[allow(clippy::float_cmp)] // the fallback is an exact constant
    fn initial_step_is_hairers_formula() {
        let m = Radau5::new(1e-5, 1e-8).unwrap();
        let mut sys = Linear2;
        let y0 = [1.0, 0.01];
        let mut f0 = [0.0; 2];
        sys.rhs(0.0, &y0, &mut f0);
        let mut st = m.new_state(&sys, 0.0);
        let h = initial_step(&mut sys, 0.0, &y0, &f0, &mut st, &m.opts);
        let sk: Vec<f64> = (0..2).map(|i| st.atol[i] + st.rtol * y0[i].abs()).collect();
        let norm = |v: &[f64]| (0..2).map(|i| (v[i] / sk[i]).powi(2)).sum::<f64>().sqrt();
        let (d0, d1) = (norm(&y0), norm(&f0));
        let h0 = 0.01 * d0 / d1;
        let y1 = [y0[0] + h0 * f0[0], y0[1] + h0 * f0[1]];
        let mut f1 = [0.0; 2];
        sys.rhs(h0, &y1, &mut f1);
        let d2 = norm(&[f1[0] - f0[0], f1[1] - f0[1]]) / h0;
        let h1 = (0.01 / d1.max(d2)).powf(0.2);
        let want = (100.0 * h0).min(h1).min(m.opts.h_max);
        assert!((h - want).abs() <= 1e-14 * want, "{h} vs {want}");
        // A nonlinear right-hand side (for a linear one d2 is the same from y0 - h0 f0).
        struct Riccati;
        impl OdeSystem for Riccati {
            fn dim(&self) -> usize {
                2
            }
            fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
                dy[0] = -y[0] * y[0];
                dy[1] = y[0] - y[1];
            }
        }
        let mut ric = Riccati;
        let y0 = [1.0, 0.5];
        let mut f0 = [0.0; 2];
        ric.rhs(0.0, &y0, &mut f0);
        let h = initial_step(&mut ric, 0.0, &y0, &f0, &mut st, &m.opts);
        let sk: Vec<f64> = (0..2).map(|i| st.atol[i] + st.rtol * y0[i].abs()).collect();
        let norm = |v: &[f64]| (0..2).map(|i| (v[i] / sk[i]).powi(2)).sum::<f64>().sqrt();
        let (d0, d1) = (norm(&y0), norm(&f0));
        let h0 = 0.01 * d0 / d1;
        let mut f1 = [0.0; 2];
        ric.rhs(h0, &[y0[0] + h0 * f0[0], y0[1] + h0 * f0[1]], &mut f1);
        let d2 = norm(&[f1[0] - f0[0], f1[1] - f0[1]]) / h0;
        let want = (100.0 * h0).min((0.01 / d1.max(d2)).powf(0.2));
        assert!((h - want).abs() <= 1e-14 * want, "Riccati: {h} vs {want}");
        // A constant right-hand side at a tiny y0: d2 = 0 and h0 = 0.01 d0 / d1 is so small
        // that the 100 h0 cap binds.
        struct Drift;
        impl OdeSystem for Drift {
            fn dim(&self) -> usize {
                2
            }
            fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) {
                dy[0] = 1.0;
                dy[1] = -2.0;
            }
        }
        let mut drift = Drift;
        let y0 = [1e-12, 2e-12];
        let f0 = [1.0, -2.0];
        let h = initial_step(&mut drift, 0.0, &y0, &f0, &mut st, &m.opts);
        let sk: Vec<f64> = (0..2).map(|i| st.atol[i] + st.rtol * y0[i].abs()).collect();
        let norm = |v: &[f64]| (0..2).map(|i| (v[i] / sk[i]).powi(2)).sum::<f64>().sqrt();
        let h0 = 0.01 * norm(&y0) / norm(&f0);
        let h1 = (0.01 / norm(&f0)).powf(0.2);
        assert!(100.0 * h0 < h1, "the cap should bind: {h0} {h1}");
        assert!((h - 100.0 * h0).abs() <= 1e-14 * h, "{h} vs {}", 100.0 * h0);
        // A start at rest (f0 = 0, so d1 = d2 = 0): h0 = 1e-6 and h1 = max(1e-3 h0, 1e-6).
        let y0 = [0.0, 0.0];
        let f0 = [0.0; 2];
        let h = initial_step(&mut sys, 0.0, &y0, &f0, &mut st, &m.opts);
        assert_eq!(h, 1e-6);
    }

    /// The Newton stopping tolerance: max(10 u / rtol', min(0.03, rtol'^(1/2))) with the
    /// internal rtol' = 0.1 rtol^(2/3); the first term binds only for rtol near round-off.
    #[test]
    #[allow(clippy::float_cmp)] // the same expression, written out
    fn newton_tolerance_follows_radau5s_rule() {
        for rtol in [1e-3, 1e-6, 1e-10, 1e-14] {
            let m = Radau5::new(rtol, 1e-3 * rtol).unwrap();
            let st = m.new_state(&Linear2, 0.0);
            let r = 0.1 * rtol.powf(2.0 / 3.0);
            assert_eq!(st.rtol, r);
            let want = (10.0 * f64::EPSILON / r).max(0.03_f64.min(r.sqrt()));
            assert_eq!(st.fnewt, want, "rtol {rtol}");
        }
        let st = Radau5::new(1e-14, 1e-17).unwrap().new_state(&Linear2, 0.0);
        assert_eq!(st.fnewt, 10.0 * f64::EPSILON / st.rtol);
        let st = Radau5::new(1e-6, 1e-9).unwrap().new_state(&Linear2, 0.0);
        assert_eq!(st.fnewt, 0.03_f64.min(st.rtol.sqrt()));
    }

    /// The Newton start of the next step extrapolates the last collocation polynomial: with
    /// `cont` built from the stages of a cubic p (p(0) = 0, the last step of size h_old = 1),
    /// the guess for a step of size h is z_k = p(1 + c_k h) - p(1), and w = T^{-1} z.
    #[test]
    fn newton_start_extrapolates_the_collocation_polynomial() {
        let p = |x: f64| 0.3 * x - 1.2 * x * x + 0.7 * x * x * x;
        let [k1, k2, k3] = collocation_coefficients(p(C1), p(C2), p(1.0));
        let m = Radau5::new(1e-6, 1e-9).unwrap();
        let mut st = m.new_state(&Linear2, 0.0);
        for i in 0..2 {
            // Component i carries (i + 1) p.
            let f = (i + 1) as f64;
            st.cont[0][i] = f * k1;
            st.cont[1][i] = f * k2;
            st.cont[2][i] = f * k3;
        }
        st.h_old = 1.0;
        st.guess_zero = false;
        let h = 0.5;
        m.guess(&mut st, h);
        for i in 0..2 {
            let f = (i + 1) as f64;
            for (k, c) in [C1, C2, 1.0].into_iter().enumerate() {
                let want = f * (p(1.0 + c * h) - p(1.0));
                assert!(
                    (st.z[k][i] - want).abs() < 1e-14,
                    "z{k}[{i}] {} vs {want}",
                    st.z[k][i]
                );
            }
            for k in 0..3 {
                let want: f64 = (0..3).map(|j| TI[k][j] * st.z[j][i]).sum();
                assert!((st.w[k][i] - want).abs() < 1e-14);
            }
        }
        // After a restart the start is zero.
        st.guess_zero = true;
        m.guess(&mut st, h);
        assert!(st
            .z
            .iter()
            .chain(&st.w)
            .all(|v| v.iter().all(|x| *x == 0.0)));
    }

    #[test]
    fn dense_output_polynomial_interpolates_the_stages() {
        // For z_i = p(c_i) of a cubic p with p(0) = 0, the polynomial through (0, 0) and
        // (c_i, z_i) is p itself.
        let p = |x: f64| 0.3 * x - 1.2 * x * x + 0.7 * x * x * x;
        let z3 = p(1.0);
        let [k1, k2, k3] = collocation_coefficients(p(C1), p(C2), z3);
        for th in [-1.0, -0.7, -0.3, 0.0] {
            let v = z3 + th * (k1 + (th - C2M1) * (k2 + (th - C1M1) * k3));
            assert!((v - p(1.0 + th)).abs() < 1e-14, "{th}: {v}");
        }
    }
}
