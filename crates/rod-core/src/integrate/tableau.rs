//! Explicit Runge-Kutta pairs as data, and the one stage engine that runs every FSAL pair of
//! the module (`dopri5`, `tsit5`, `bs3`), after diffsol's `Tableau` (the method is its
//! coefficients; the loop is written once).
//!
//! A pair with s stages, nodes c, coefficients a (strictly lower triangular), weights b and
//! error weights e = b - b_hat (b_hat the embedded solution's weights) takes one step from
//! (t, y) with step h:
//!
//! ```text
//! k_1 = f(t, y)                     (FSAL: the previous step's k_s)
//! k_i = f(t + c_i h, y + h sum_{j<i} a_ij k_j),  i = 2..s
//! y_new = y + h sum_i b_i k_i       (FSAL: b_j = a_sj and c_s = 1, so y_new is the argument of
//!                                    the last stage and k_s = f(t + h, y_new))
//! est = h sum_i e_i k_i             (the local error estimate of the embedded pair)
//! ```
//!
//! A stage with c_i = 1 is evaluated at the step's end time itself (not t + 1.0 h), so a step
//! that lands on a breakpoint evaluates f exactly there.

use super::output::all_finite;
use super::OdeSystem;

/// An embedded explicit Runge-Kutta pair with `S` stages, as data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tableau<const S: usize> {
    /// Nodes c_i (c_1 = 0).
    pub c: [f64; S],
    /// Coefficients a_ij, row i = stage, strictly lower triangular (a_ij = 0 for j >= i).
    pub a: [[f64; S]; S],
    /// Weights b_i of the propagated solution.
    pub b: [f64; S],
    /// Error weights e_i = b_i - b_hat_i.
    pub e: [f64; S],
    /// Order of the propagated solution (b).
    pub order: u32,
    /// Order of the embedded solution (b_hat).
    pub embedded_order: u32,
    /// First same as last: b = a_s (last row), c_s = 1.
    pub fsal: bool,
}

/// Stage buffers of an FSAL pair with `S` stages and `R` dense-output coefficient vectors
/// (opaque; the state of [`super::Dopri5`], [`super::Tsit5`], [`super::Bs3`]).
#[derive(Debug, Clone)]
pub struct FsalWork<const S: usize, const R: usize> {
    pub(crate) k: [Vec<f64>; S],
    pub(crate) tmp: Vec<f64>,
    pub(crate) r: [Vec<f64>; R],
    /// k_s holds f at the start of the next step (the FSAL swap is pending).
    pub(crate) pending: bool,
}

impl<const S: usize, const R: usize> FsalWork<S, R> {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            r: std::array::from_fn(|_| vec![0.0; n]),
            pending: false,
        }
    }

    /// The FSAL swap: k_s of the last accepted step becomes k_1.
    #[inline]
    pub(crate) fn begin(&mut self) {
        if self.pending {
            self.k.swap(0, S - 1);
            self.pending = false;
        }
    }
}

/// One attempt of the FSAL pair `tab`: stages 2..S from k_1 = f(t, y), y_new (the argument of
/// the last stage), and the error norm sqrt(mean_i (est_i / (atol_i + rtol max(|y_i|,
/// |y_new_i|)))^2) over the system's error components. Returns (err, rhs calls = S - 1).
#[inline]
pub(crate) fn fsal_attempt<const S: usize, const R: usize, Sys: OdeSystem + ?Sized>(
    tab: &Tableau<S>,
    w: &mut FsalWork<S, R>,
    sys: &mut Sys,
    t: f64,
    y: &[f64],
    h: f64,
    t_new: f64,
    y_new: &mut [f64],
    atol: &[f64],
    rtol: f64,
) -> (f64, usize) {
    // The system's own dimension (a constant for most systems: loops unroll).
    let n = sys.dim();
    let (y, y_new) = (&y[..n], &mut y_new[..n]);
    for s in 1..S {
        {
            // Slices of the known length n: no bounds checks in the stage sums.
            let k: [&[f64]; S] = std::array::from_fn(|j| &w.k[j][..n]);
            let tmp = &mut w.tmp[..n];
            for i in 0..n {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += tab.a[s][j] * k[j][i];
                }
                tmp[i] = y[i] + h * acc;
            }
        }
        #[allow(clippy::float_cmp)]
        let ts = if tab.c[s] == 1.0 {
            t_new
        } else {
            t + tab.c[s] * h
        };
        sys.rhs(ts, &w.tmp, &mut w.k[s]);
    }
    // The propagated solution is the argument of the last stage (b = a_s).
    y_new.copy_from_slice(&w.tmp[..n]);
    let k: [&[f64]; S] = std::array::from_fn(|j| &w.k[j][..n]);
    // The error norm over the leading m components (OdeSystem::error_components).
    let m = sys.error_components().min(n);
    let atol = &atol[..m];
    let mut err_sum = 0.0;
    for i in 0..m {
        let mut e = 0.0;
        for j in 0..S {
            e += tab.e[j] * k[j][i];
        }
        let sk = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
        err_sum += (h * e / sk).powi(2);
    }
    ((err_sum / m.max(1) as f64).sqrt(), S - 1)
}

/// The last stage (the derivative at the step end, reused as the next k_1) is finite.
#[inline]
pub(crate) fn fsal_trial_finite<const S: usize, const R: usize>(w: &FsalWork<S, R>) -> bool {
    all_finite(&w.k[S - 1])
}

/// Implements [`super::adaptive::EmbeddedPair`] for an FSAL pair type `$ty` with the tableau
/// `$tab`, `R` dense coefficient vectors, and the given dense prepare / evaluate functions.
macro_rules! fsal_pair {
    ($ty:ty, $s:literal, $r:literal, $tab:expr, $order:expr, $control:expr, $prep:path, $dense:path) => {
        impl $crate::integrate::adaptive::EmbeddedPair for $ty {
            type Work = $crate::integrate::tableau::FsalWork<$s, $r>;
            const ORDER: u32 = $order;
            const CONTROL: $crate::integrate::Controller = $control;

            fn new_work(n: usize) -> Self::Work {
                $crate::integrate::tableau::FsalWork::new(n)
            }

            #[inline]
            fn f0(w: &mut Self::Work) -> &mut [f64] {
                &mut w.k[0]
            }

            #[inline]
            fn begin(w: &mut Self::Work) {
                w.begin();
            }

            #[inline]
            fn attempt<S: $crate::integrate::OdeSystem + ?Sized>(
                w: &mut Self::Work,
                sys: &mut S,
                t: f64,
                y: &[f64],
                h: f64,
                t_new: f64,
                y_new: &mut [f64],
                atol: &[f64],
                rtol: f64,
            ) -> (f64, usize) {
                $crate::integrate::tableau::fsal_attempt(
                    &$tab, w, sys, t, y, h, t_new, y_new, atol, rtol,
                )
            }

            #[inline]
            fn trial_finite(w: &Self::Work) -> bool {
                $crate::integrate::tableau::fsal_trial_finite(w)
            }

            #[inline]
            fn accept<S: $crate::integrate::OdeSystem + ?Sized>(
                w: &mut Self::Work,
                _sys: &mut S,
                _t_new: f64,
                _y_new: &[f64],
            ) -> (bool, usize) {
                w.pending = true;
                (true, 0)
            }

            fn prepare_dense<S: $crate::integrate::OdeSystem + ?Sized>(
                w: &mut Self::Work,
                _sys: &mut S,
                _t: f64,
                h: f64,
                y_old: &[f64],
                y_new: &[f64],
            ) -> usize {
                $prep(w, h, y_old, y_new);
                0
            }

            #[inline]
            fn dense(
                w: &Self::Work,
                t: f64,
                h: f64,
                y_old: &[f64],
                y_new: &[f64],
                s: f64,
                out: &mut [f64],
            ) {
                $dense(w, t, h, y_old, y_new, s, out);
            }
        }
    };
}

pub(crate) use fsal_pair;
