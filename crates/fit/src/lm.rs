//! A small bounded Levenberg-Marquardt solver for N <= 4 parameters.
//!
//! Minimises F(q) = 1/2 sum_i w_i r_i(q)^2 over a box lower <= q <= upper. Parameters flagged
//! `log` are optimised in u = ln q (so that they stay > 0 and their steps are relative); the
//! others in u = q. Each iteration solves the damped normal equations
//!
//! (J^T W J + lambda D) h = -J^T W r,   D = diag(J^T W J) (Marquardt's scaling),
//!
//! by a fixed-size Cholesky factorisation (nalgebra `SMatrix<f64, N, N>`: the systems are 2x2 to
//! 4x4, where a stack-allocated, fully unrolled factorisation beats any dynamic-size library;
//! faer's strength is large dense and sparse problems), projects u + h onto the box, and accepts
//! the step by the gain ratio rho = actual / predicted reduction, with Nielsen's damping update
//! (lambda *= max(1/3, 1 - (2 rho - 1)^3) on success, lambda *= nu, nu *= 2 on failure).

use crate::error::FitError;
use nalgebra::{SMatrix, SVector};

/// Box bounds on the N parameters of a fit, and which ones are optimised on a log scale.
///
/// A `log` parameter must have a lower bound > 0; it then stays strictly positive during the
/// whole solve (the solver works with ln q).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds<const N: usize> {
    /// Lower bounds (may be `f64::NEG_INFINITY` for a linear parameter).
    pub lower: [f64; N],
    /// Upper bounds (may be `f64::INFINITY`).
    pub upper: [f64; N],
    /// Optimise q_i through ln q_i (requires lower_i > 0).
    pub log: [bool; N],
}

impl<const N: usize> Bounds<N> {
    /// No bounds, all parameters linear.
    pub fn unbounded() -> Self {
        Self {
            lower: [f64::NEG_INFINITY; N],
            upper: [f64::INFINITY; N],
            log: [false; N],
        }
    }

    /// Checks that lower < upper (or equal: a fixed parameter), no NaN, and lower > 0 for log
    /// parameters.
    pub fn validate(&self, names: &[&'static str; N]) -> Result<(), FitError> {
        for i in 0..N {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(FitError::BadParameter {
                    name: names[i],
                    value: lo,
                    reason: "lower bound must be <= upper bound (and not NaN)",
                });
            }
            if self.log[i] && !(lo > 0.0 && lo.is_finite()) {
                return Err(FitError::BadParameter {
                    name: names[i],
                    value: lo,
                    reason: "a log-scale parameter needs a finite lower bound > 0",
                });
            }
        }
        Ok(())
    }

    /// q clamped into the box.
    pub fn clamp(&self, q: &[f64; N]) -> [f64; N] {
        let mut out = *q;
        for i in 0..N {
            out[i] = q[i].clamp(self.lower[i], self.upper[i]);
        }
        out
    }

    /// Whether q_i lies on (within 1e-9 relative of) its lower or upper bound, per parameter.
    pub fn active(&self, q: &[f64; N]) -> [bool; N] {
        let mut out = [false; N];
        for i in 0..N {
            let tol = 1e-9 * q[i].abs().max(1e-300);
            out[i] = (q[i] - self.lower[i]).abs() <= tol || (self.upper[i] - q[i]).abs() <= tol;
        }
        out
    }
}

/// Tolerances of the Levenberg-Marquardt solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Maximum number of iterations (default 100).
    pub max_iter: usize,
    /// Stop when the step |h|_inf <= xtol (|u|_inf + xtol) in solver coordinates (default
    /// 1e-10: mu relative to its size, ln eps absolute, i.e. eps relative).
    pub xtol: f64,
    /// Stop when the actual and predicted relative reductions of F are <= ftol (default 1e-15).
    pub ftol: f64,
    /// Stop when max_j |g_j| / sqrt(2 F (J^T W J)_jj) <= gtol: the largest cosine between the
    /// residual and a Jacobian column (MINPACK's gtol, default 1e-12).
    pub gtol: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iter: 100,
            xtol: 1e-10,
            ftol: 1e-15,
            gtol: 1e-12,
        }
    }
}

impl LmOptions {
    /// Refuses non-positive or non-finite tolerances and zero iterations.
    pub fn validate(&self) -> Result<(), FitError> {
        if self.max_iter == 0 {
            return Err(FitError::BadOption {
                field: "max_iter",
                value: 0.0,
                reason: "at least one iteration",
            });
        }
        for (field, v) in [
            ("xtol", self.xtol),
            ("ftol", self.ftol),
            ("gtol", self.gtol),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(FitError::BadOption {
                    field,
                    value: v,
                    reason: "must be finite and >= 0",
                });
            }
        }
        Ok(())
    }
}

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum StopReason {
    /// The step fell below `xtol`.
    SmallStep,
    /// The relative reduction of F fell below `ftol`.
    SmallReduction,
    /// The gradient is orthogonal to the residual within `gtol` (or F = 0 exactly).
    SmallGradient,
    /// `max_iter` iterations without meeting a tolerance (not converged).
    MaxIterations,
    /// The damping grew beyond 1e30 without an acceptable step (not converged).
    Stalled,
}

impl StopReason {
    /// True for the tolerance-based stops.
    pub fn converged(self) -> bool {
        matches!(
            self,
            StopReason::SmallStep | StopReason::SmallReduction | StopReason::SmallGradient
        )
    }
}

/// A least-squares problem: F(q) = 1/2 sum w r^2 with its normal equations.
pub(crate) trait Problem<const N: usize> {
    /// Returns F(q) and fills J^T W J and g = J^T W r (derivatives in q); None if not finite.
    fn eval(
        &mut self,
        q: &[f64; N],
        jtj: &mut SMatrix<f64, N, N>,
        g: &mut SVector<f64, N>,
    ) -> Option<f64>;
}

/// The solver's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LmOutcome<const N: usize> {
    pub q: [f64; N],
    pub cost: f64,
    pub iterations: usize,
    pub stop: StopReason,
    /// J^T W J at q (in q coordinates).
    pub jtj: SMatrix<f64, N, N>,
}

fn to_u<const N: usize>(q: &[f64; N], b: &Bounds<N>) -> [f64; N] {
    let mut u = *q;
    for i in 0..N {
        if b.log[i] {
            u[i] = q[i].ln();
        }
    }
    u
}

fn to_q<const N: usize>(u: &[f64; N], b: &Bounds<N>) -> [f64; N] {
    let mut q = *u;
    for i in 0..N {
        if b.log[i] {
            q[i] = u[i].exp();
        }
        q[i] = q[i].clamp(b.lower[i], b.upper[i]);
    }
    q
}

/// Bounds in u coordinates.
fn u_bounds<const N: usize>(b: &Bounds<N>) -> ([f64; N], [f64; N]) {
    let mut lo = b.lower;
    let mut hi = b.upper;
    for i in 0..N {
        if b.log[i] {
            lo[i] = b.lower[i].ln();
            hi[i] = b.upper[i].ln();
        }
    }
    (lo, hi)
}

/// Evaluates and converts the normal equations to u coordinates (dq/du = q for log params).
fn eval_u<const N: usize, P: Problem<N>>(
    p: &mut P,
    q: &[f64; N],
    b: &Bounds<N>,
    a_q: &mut SMatrix<f64, N, N>,
    a_u: &mut SMatrix<f64, N, N>,
    g_u: &mut SVector<f64, N>,
) -> Option<f64> {
    let mut g = SVector::<f64, N>::zeros();
    let f = p.eval(q, a_q, &mut g)?;
    let mut d = [1.0; N];
    for i in 0..N {
        if b.log[i] {
            d[i] = q[i];
        }
    }
    for i in 0..N {
        g_u[i] = g[i] * d[i];
        for j in 0..N {
            a_u[(i, j)] = a_q[(i, j)] * d[i] * d[j];
        }
    }
    if f.is_finite() && g_u.iter().all(|v| v.is_finite()) && a_u.iter().all(|v| v.is_finite()) {
        Some(f)
    } else {
        None
    }
}

/// Runs bounded Levenberg-Marquardt from q0 (clamped into the box).
pub(crate) fn solve<const N: usize, P: Problem<N>>(
    p: &mut P,
    q0: &[f64; N],
    b: &Bounds<N>,
    opts: &LmOptions,
) -> Result<LmOutcome<N>, FitError> {
    let q0 = b.clamp(q0);
    let (ulo, uhi) = u_bounds(b);
    let mut u = to_u(&q0, b);
    let mut q = q0;
    let mut a_q = SMatrix::<f64, N, N>::zeros();
    let mut a = SMatrix::<f64, N, N>::zeros();
    let mut g = SVector::<f64, N>::zeros();
    let mut f =
        eval_u(p, &q, b, &mut a_q, &mut a, &mut g).ok_or_else(|| FitError::NonFiniteModel {
            params: q0.to_vec(),
        })?;
    // Damping relative to diag(J^T W J) (dimensionless).
    let mut lambda = 1e-3;
    let mut nu = 2.0;
    let mut a_q_t = SMatrix::<f64, N, N>::zeros();
    let mut a_t = SMatrix::<f64, N, N>::zeros();
    let mut g_t = SVector::<f64, N>::zeros();
    let mut stop = StopReason::MaxIterations;
    let mut iterations = 0;
    for it in 1..=opts.max_iter {
        iterations = it;
        // Gradient test (scale-free cosine).
        if f == 0.0 {
            stop = StopReason::SmallGradient;
            break;
        }
        let mut gmax: f64 = 0.0;
        for j in 0..N {
            let den = (2.0 * f * a[(j, j)]).sqrt();
            if den > 0.0 {
                gmax = gmax.max(g[j].abs() / den);
            }
        }
        if gmax <= opts.gtol {
            stop = StopReason::SmallGradient;
            break;
        }
        // Damped normal equations.
        let floor = 1e-15 * (0..N).map(|i| a[(i, i)]).fold(0.0, f64::max).max(1e-300);
        let mut m = a;
        for i in 0..N {
            m[(i, i)] += lambda * a[(i, i)].max(floor);
        }
        let h = match m.cholesky() {
            Some(c) => c.solve(&(-g)),
            None => {
                lambda *= nu;
                nu *= 2.0;
                if lambda > 1e30 {
                    stop = StopReason::Stalled;
                    break;
                }
                continue;
            }
        };
        // Projected step.
        let mut u_new = u;
        let mut hh = SVector::<f64, N>::zeros();
        let mut hmax: f64 = 0.0;
        let mut umax: f64 = 0.0;
        for i in 0..N {
            u_new[i] = (u[i] + h[i]).clamp(ulo[i], uhi[i]);
            hh[i] = u_new[i] - u[i];
            hmax = hmax.max(hh[i].abs());
            umax = umax.max(u[i].abs());
        }
        if hmax <= opts.xtol * (umax + opts.xtol) {
            stop = StopReason::SmallStep;
            break;
        }
        let pred = -(hh.dot(&g)) - 0.5 * (hh.transpose() * a * hh)[(0, 0)];
        let q_new = to_q(&u_new, b);
        let f_new = eval_u(p, &q_new, b, &mut a_q_t, &mut a_t, &mut g_t);
        let accepted = match f_new {
            Some(fn_) => {
                let actual = f - fn_;
                let rho = if pred > 0.0 {
                    actual / pred
                } else if actual > 0.0 {
                    1.0
                } else {
                    -1.0
                };
                if rho > 0.0 {
                    let small = actual <= opts.ftol * f && pred <= opts.ftol * f;
                    u = u_new;
                    q = q_new;
                    f = fn_;
                    a_q = a_q_t;
                    a = a_t;
                    g = g_t;
                    lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                    if small {
                        stop = StopReason::SmallReduction;
                        break;
                    }
                    true
                } else {
                    false
                }
            }
            None => false,
        };
        if !accepted {
            lambda *= nu;
            nu *= 2.0;
            if lambda > 1e30 {
                stop = StopReason::Stalled;
                break;
            }
        }
    }
    Ok(LmOutcome {
        q,
        cost: f,
        iterations,
        stop,
        jtj: a_q,
    })
}

#[cfg(test)]
// Exact comparisons are intended where a value is an input or exactly representable.
#[allow(clippy::float_cmp)]
mod tests {
    //! The damping rule, observed through the points the solver evaluates. A one-parameter
    //! problem whose model curvature `a` differs from the true one (F(q) = q^2 / 2, so
    //! g = q, while the problem reports J^T W J = a): each trial point is
    //! q - q / (a (1 + lambda)) in closed form, so the damping behind every evaluated point
    //! can be read off it ([`damping_of`]), and the gain ratio of each step is known in
    //! closed form ([`gain`]).

    use super::*;

    /// F(q) = q^2 / 2 with the model curvature `a` (`near` instead where |q| < 0.3);
    /// records every evaluated q.
    struct Skewed {
        a: f64,
        near: f64,
        seen: Vec<f64>,
    }

    impl Skewed {
        fn curvature(a: f64, near: f64, q: f64) -> f64 {
            if q.abs() < 0.3 {
                near
            } else {
                a
            }
        }
    }

    impl Problem<1> for Skewed {
        fn eval(
            &mut self,
            q: &[f64; 1],
            jtj: &mut SMatrix<f64, 1, 1>,
            g: &mut SVector<f64, 1>,
        ) -> Option<f64> {
            self.seen.push(q[0]);
            jtj[(0, 0)] = Self::curvature(self.a, self.near, q[0]);
            g[0] = q[0];
            Some(0.5 * q[0] * q[0])
        }
    }

    fn run(a: f64, max_iter: usize) -> Vec<f64> {
        run_switching(a, a, max_iter)
    }

    fn run_switching(a: f64, near: f64, max_iter: usize) -> Vec<f64> {
        let mut p = Skewed {
            a,
            near,
            seen: Vec::new(),
        };
        let opts = LmOptions {
            max_iter,
            ..LmOptions::default()
        };
        solve(&mut p, &[1.0], &Bounds::unbounded(), &opts).unwrap();
        p.seen
    }

    /// The damping lambda that produced the trial point q_new from q: q_new = q (1 - 1/(a (1 +
    /// lambda))).
    fn damping_of(a: f64, q: f64, q_new: f64) -> f64 {
        1.0 / (a * (1.0 - q_new / q)) - 1.0
    }

    /// The gain ratio of the step q -> q_new on F = q^2 / 2 with model curvature a.
    fn gain(a: f64, q: f64, q_new: f64) -> f64 {
        let h = q_new - q;
        let pred = -h * q - 0.5 * a * h * h;
        let actual = 0.5 * q * q - 0.5 * q_new * q_new;
        actual / pred
    }

    #[test]
    fn an_accepted_step_with_a_small_gain_ratio_grows_the_damping_by_nielsens_factor() {
        // a = 0.55: the model under-estimates the curvature, the step overshoots, rho ~ 0.18.
        let a = 0.55;
        let seen = run(a, 2);
        assert_eq!(seen.len(), 3, "start, first and second trial points");
        let l0 = damping_of(a, seen[0], seen[1]);
        assert!((l0 - 1e-3).abs() < 1e-12, "initial damping {l0}");
        let rho = gain(a, seen[0], seen[1]);
        assert!(rho > 0.1 && rho < 0.3, "rho = {rho}");
        let l1 = damping_of(a, seen[1], seen[2]);
        let nielsen = 1e-3 * (1.0 - (2.0 * rho - 1.0).powi(3));
        assert!(nielsen > 1.2e-3, "the factor is above 1 here: {nielsen}");
        assert!(
            (l1 - nielsen).abs() < 1e-9 * nielsen.max(1.0),
            "lambda after the step {l1}, Nielsen's {nielsen}"
        );
    }

    #[test]
    fn a_very_good_step_divides_the_damping_by_three() {
        // a = 4: the model over-estimates the curvature, rho = 1.75 > 1: factor 1/3.
        let a = 4.0;
        let seen = run(a, 2);
        let rho = gain(a, seen[0], seen[1]);
        assert!(rho > 1.5, "rho = {rho}");
        let l1 = damping_of(a, seen[1], seen[2]);
        assert!((l1 - 1e-3 / 3.0).abs() < 1e-12, "lambda {l1}");
    }

    #[test]
    fn rejected_steps_multiply_the_damping_by_a_doubling_nu_which_a_success_resets() {
        // a = 0.1: the step -q/(a (1 + lambda)) increases F until a (1 + lambda) > 1/2, i.e.
        // lambda > 4. lambda: 1e-3, 2e-3, 8e-3, 6.4e-2, 1.024 rejected (nu = 2, 4, 8, 16,
        // 32), accepted at 32.768.
        let a = 0.1;
        let seen = run(a, 8);
        let lambdas: Vec<f64> = (1..7).map(|i| damping_of(a, seen[0], seen[i])).collect();
        let expected = [1e-3, 2e-3, 8e-3, 6.4e-2, 1.024, 32.768];
        for (got, want) in lambdas.iter().zip(expected) {
            assert!(
                (got - want).abs() < 1e-9 * want,
                "lambda {got}, expected {want}"
            );
        }
        // The sixth trial point is accepted; after it nu = 2 again. Accepted steps from there
        // on: every later trial point starts from the last accepted one.
        let q1 = seen[6];
        assert!(q1.abs() < 1.0, "accepted: {q1}");
        let rho = gain(a, 1.0, q1);
        let l_next = 32.768 * (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
        let l7 = damping_of(a, q1, seen[7]);
        assert!(
            (l7 - l_next).abs() < 1e-9 * l_next,
            "lambda {l7}, expected {l_next}"
        );
    }

    #[test]
    fn every_transition_follows_the_documented_rule() {
        // The rule of the module's doc, checked on every pair of consecutive trial points:
        // success (F decreases): lambda *= max(1/3, 1 - (2 rho - 1)^3), nu = 2; failure:
        // lambda *= nu, nu *= 2. (a, near) = (4, 0.1): four-times over-estimated curvature
        // far from 0 (successes, lambda / 3 each), then a ten-times under-estimated one near
        // 0, where the small damping left by the successes gives rejections: their first
        // factor is 2 (nu reset by the successes), not the 2^k of an unreset nu.
        for (a, near) in [(4.0, 0.1), (0.1, 0.1), (0.3, 0.3), (0.55, 0.55), (4.0, 4.0)] {
            let seen = run_switching(a, near, 30);
            let mut q = seen[0];
            let mut lambda = 1e-3;
            let mut nu = 2.0;
            let mut rejections_after_success = 0;
            let mut last_accepted = false;
            for &trial in &seen[1..] {
                let m = Skewed::curvature(a, near, q);
                assert!(
                    (damping_of(m, q, trial) - lambda).abs() < 1e-8 * lambda.max(1e-3),
                    "(a, near) = ({a}, {near}): trial {trial} from {q} with lambda {}, \
                     expected {lambda}",
                    damping_of(m, q, trial)
                );
                if trial.abs() < q.abs() {
                    let rho = gain(m, q, trial);
                    lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                    q = trial;
                    last_accepted = true;
                } else {
                    if last_accepted {
                        rejections_after_success += 1;
                    }
                    lambda *= nu;
                    nu *= 2.0;
                    last_accepted = false;
                }
            }
            if (a - near).abs() > 0.0 {
                assert!(rejections_after_success > 0, "no rejection after a success");
            }
        }
    }

    /// A problem given by a closure q -> (F, J^T W J, g) (None: not finite); records the
    /// evaluated points.
    struct Fun<F, const N: usize> {
        f: F,
        seen: Vec<[f64; N]>,
    }

    type Eval<const N: usize> = Option<(f64, [[f64; N]; N], [f64; N])>;

    impl<F: FnMut(&[f64; N]) -> Eval<N>, const N: usize> Problem<N> for Fun<F, N> {
        fn eval(
            &mut self,
            q: &[f64; N],
            jtj: &mut SMatrix<f64, N, N>,
            g: &mut SVector<f64, N>,
        ) -> Option<f64> {
            self.seen.push(*q);
            let (f, a, gr) = (self.f)(q)?;
            for i in 0..N {
                g[i] = gr[i];
                for j in 0..N {
                    jtj[(i, j)] = a[i][j];
                }
            }
            Some(f)
        }
    }

    fn solve_fun<F: FnMut(&[f64; N]) -> Eval<N>, const N: usize>(
        f: F,
        q0: [f64; N],
        b: &Bounds<N>,
        opts: LmOptions,
    ) -> (Result<LmOutcome<N>, FitError>, Vec<[f64; N]>) {
        let mut p = Fun {
            f,
            seen: Vec::new(),
        };
        let r = solve(&mut p, &q0, b, &opts);
        (r, p.seen)
    }

    fn opts(max_iter: usize) -> LmOptions {
        LmOptions {
            max_iter,
            ..LmOptions::default()
        }
    }

    #[test]
    fn a_finite_cost_with_a_non_finite_gradient_or_matrix_is_not_finite() {
        let nan_g = |_: &[f64; 1]| Some((1.0, [[1.0]], [f64::NAN]));
        let (r, _) = solve_fun(nan_g, [1.0], &Bounds::unbounded(), opts(5));
        assert!(matches!(r, Err(FitError::NonFiniteModel { .. })), "{r:?}");
        let nan_a = |_: &[f64; 1]| Some((1.0, [[f64::INFINITY]], [1.0]));
        let (r, _) = solve_fun(nan_a, [1.0], &Bounds::unbounded(), opts(5));
        assert!(matches!(r, Err(FitError::NonFiniteModel { .. })), "{r:?}");
        // At a trial point: the step is refused (the cost stays the start's).
        let trial_nan = |q: &[f64; 1]| {
            let g = if q[0] == 1.0 { q[0] } else { f64::NAN };
            Some((0.5 * q[0] * q[0], [[1.0]], [g]))
        };
        let (r, seen) = solve_fun(trial_nan, [1.0], &Bounds::unbounded(), opts(1));
        let out = r.unwrap();
        assert_eq!(seen.len(), 2);
        assert_eq!(
            (out.q, out.cost, out.stop),
            ([1.0], 0.5, StopReason::MaxIterations)
        );
    }

    #[test]
    fn the_gradient_test_is_the_largest_cosine_against_gtol() {
        // F = 8, (J^T W J)_00 = 4, g = 8e-12: the cosine g / sqrt(2 F a) = 8e-12 / 8 = 1e-12.
        let p = |_: &[f64; 1]| Some((8.0, [[4.0]], [8e-12]));
        for (gtol, small) in [(1.1e-12, true), (0.9e-12, false)] {
            let o = LmOptions {
                max_iter: 1,
                gtol,
                ..LmOptions::default()
            };
            let (r, seen) = solve_fun(p, [1.0], &Bounds::unbounded(), o);
            let out = r.unwrap();
            assert_eq!(
                out.stop == StopReason::SmallGradient,
                small,
                "gtol {gtol}: {out:?}"
            );
            // Otherwise the next test stops it: the step 2e-12 is below xtol.
            if !small {
                assert_eq!(out.stop, StopReason::SmallStep);
            }
            assert_eq!(seen.len(), 1);
        }
    }

    #[test]
    fn a_weakly_determined_parameter_is_damped_by_the_floor_of_the_largest_diagonal() {
        // F = 2 q0^2 + 0.5e-18 (q1 - 1)^2 from (1, 0): (J^T W J)_11 = 1e-18 is below the floor
        // 1e-15 max_i (J^T W J)_ii = 4e-15, so q1's step is 1e-18 / (1e-18 + lambda 4e-15)
        // = 1/5 at lambda = 1e-3.
        let p = |q: &[f64; 2]| {
            Some((
                2.0 * q[0] * q[0] + 0.5e-18 * (q[1] - 1.0) * (q[1] - 1.0),
                [[4.0, 0.0], [0.0, 1e-18]],
                [4.0 * q[0], 1e-18 * (q[1] - 1.0)],
            ))
        };
        let (_, seen) = solve_fun(p, [1.0, 0.0], &Bounds::unbounded(), opts(1));
        assert!(
            (seen[1][1] - 0.2).abs() < 1e-12,
            "q1 after one step: {}",
            seen[1][1]
        );
        assert!(
            (seen[1][0] - (1.0 - 1.0 / 1.001)).abs() < 1e-12,
            "{:?}",
            seen[1]
        );
    }

    #[test]
    fn the_step_test_is_relative_to_the_parameters_plus_xtol() {
        // F = (q - 1)^2 / 2 from q = 3: the first step is -2 / 1.001, |u| = 3; xtol (3 + xtol)
        // is 2.16 for xtol = 0.6 (a small step) and 1.75 for 0.5 (not).
        let p = |q: &[f64; 1]| Some((0.5 * (q[0] - 1.0) * (q[0] - 1.0), [[1.0]], [q[0] - 1.0]));
        for (xtol, small) in [(0.6, true), (0.5, false)] {
            let o = LmOptions {
                max_iter: 1,
                xtol,
                ..LmOptions::default()
            };
            let (r, seen) = solve_fun(p, [3.0], &Bounds::unbounded(), o);
            let out = r.unwrap();
            assert_eq!(
                out.stop == StopReason::SmallStep,
                small,
                "xtol {xtol}: {out:?}"
            );
            assert_eq!(seen.len(), if small { 1 } else { 2 });
        }
    }

    #[test]
    fn the_reduction_test_needs_both_the_actual_and_the_predicted_reduction_small() {
        // Exact quadratic F = (q - 1)^2 / 2 from q = 3 (F = 2): actual and predicted
        // reductions are both ~2 = 1.0 F: small for ftol = 1, not for 0.9.
        let p = |q: &[f64; 1]| Some((0.5 * (q[0] - 1.0) * (q[0] - 1.0), [[1.0]], [q[0] - 1.0]));
        for (ftol, small) in [(1.0, true), (0.9, false)] {
            let o = LmOptions {
                max_iter: 1,
                ftol,
                ..LmOptions::default()
            };
            let (r, _) = solve_fun(p, [3.0], &Bounds::unbounded(), o);
            let out = r.unwrap();
            assert_eq!(
                out.stop == StopReason::SmallReduction,
                small,
                "ftol {ftol}: {out:?}"
            );
        }
        // F = q^2 / 2 with model curvature 0.55 from q = 1: actual = F / 3, predicted 1.8 F.
        // ftol = 0.5 passes the actual test only: not small.
        let p = |q: &[f64; 1]| Some((0.5 * q[0] * q[0], [[0.55]], [q[0]]));
        let o = LmOptions {
            max_iter: 1,
            ftol: 0.5,
            ..LmOptions::default()
        };
        let (r, _) = solve_fun(p, [1.0], &Bounds::unbounded(), o);
        assert_eq!(r.unwrap().stop, StopReason::MaxIterations);
        // Model curvature 4: predicted ~F / 4, actual ~0.44 F; ftol = 0.3 passes the
        // predicted test only: not small either.
        let p = |q: &[f64; 1]| Some((0.5 * q[0] * q[0], [[4.0]], [q[0]]));
        let o = LmOptions {
            max_iter: 1,
            ftol: 0.3,
            ..LmOptions::default()
        };
        let (r, _) = solve_fun(p, [1.0], &Bounds::unbounded(), o);
        assert_eq!(r.unwrap().stop, StopReason::MaxIterations);
    }

    /// F = 0.5 ((q0 + 1)^2 + c (q1 - b)^2) with a coupled model matrix [[1, 0.9], [0.9, 1]],
    /// from (0, 0) with q0 >= 0: the step's q0 part is clamped away, leaving (0, ~10) along
    /// which the model predicts an increase (pred = 10 - 50 < 0).
    fn projected(c: f64, b: f64) -> (LmOutcome<2>, Vec<[f64; 2]>) {
        let p = move |q: &[f64; 2]| {
            Some((
                0.5 * ((q[0] + 1.0).powi(2) + c * (q[1] - b).powi(2)),
                [[1.0, 0.9], [0.9, 1.0]],
                [q[0] + 1.0, c * (q[1] - b)],
            ))
        };
        let bounds = Bounds {
            lower: [0.0, -1e3],
            upper: [1e3, 1e3],
            log: [false; 2],
        };
        let (r, seen) = solve_fun(p, [0.0, 0.0], &bounds, opts(1));
        (r.unwrap(), seen)
    }

    #[test]
    fn a_projected_step_predicted_uphill_is_judged_by_the_actual_change() {
        // c = 0.1, b = 10: g1 = -1, the trial (0, ~10) lowers F from 5.5 to ~0.5: accepted.
        let (out, seen) = projected(0.1, 10.0);
        assert_eq!(seen[1][0], 0.0, "clamped: {:?}", seen[1]);
        assert!(seen[1][1] > 9.0, "{:?}", seen[1]);
        assert_eq!(out.q, seen[1], "accepted");
        assert!(out.cost < 1.0, "{out:?}");
        // c = 10, b = 0.1: g1 = -1 again, the trial raises F from 0.55 to ~490: refused.
        let (out, seen) = projected(10.0, 0.1);
        assert!(seen[1][1] > 9.0, "{:?}", seen[1]);
        assert_eq!(out.q, [0.0, 0.0], "refused");
        assert_eq!(out.cost, 0.55);
    }
}
