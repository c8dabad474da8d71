//! A projected Levenberg-Marquardt method for bounded nonlinear least squares,
//! min F(z) = 1/2 |r(z)|^2 over a [`FeasibleSet`] (a box and one half-space).
//!
//! Each iteration, at a feasible z with residuals r and Jacobian J (from the sensitivities):
//!
//! 1. g = J^T r; the variables at a bound whose gradient points out of the set are held
//!    (the active set), the others are free;
//! 2. the damped Gauss-Newton step on the free variables, (J_f^T J_f + lambda D_f) h = -g_f,
//!    D = diag(J^T J) (Marquardt's scaling, floored at 1e-12 of its largest entry);
//! 3. z_new = P(z + h), the Euclidean projection onto the set (bounds are never violated, so
//!    no clipping of a model input happens after the fact: every trial point is feasible);
//! 4. the gain ratio rho = (F(z) - F(z_new)) / (predicted decrease of the linear model along
//!    d = z_new - z); accepted if rho > 1e-4, with Nielsen's damping update (lambda *=
//!    max(1/3, 1 - (2 rho - 1)^3), else lambda *= nu, nu *= 2). A trial point where the model
//!    cannot be run counts as a failed step.
//!
//! **Convergence test** (what `converged = true` means): the scaled projected gradient
//! max_j |z_j - P(z - s^2 g)_j| / s_j <= `gtol` (first-order optimality on the set, s the
//! variables' scales), or an accepted step whose relative decrease of F is below `ftol` and
//! whose scaled length is below `xtol`, or a Gauss-Newton step whose predicted decrease is
//! below 1e-15 F (round-off: no step can decrease F further). Otherwise the run stops at `max_iter` (or when no
//! damping gives a decrease) with `converged = false` and the best iterate.

use crate::family::FeasibleSet;
use nalgebra::{DMatrix, DVector};

/// The problem of [`projected_lm`]: residuals and their Jacobian at feasible points.
pub trait LeastSquares {
    /// r(z), or None where the model cannot be run.
    fn residuals(&mut self, z: &[f64]) -> Option<Vec<f64>>;
    /// r(z) and dr/dz (rows: residuals, columns: variables), or None.
    fn jacobian(&mut self, z: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)>;
}

/// Options of [`projected_lm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Largest number of iterations (Jacobian evaluations).
    pub max_iter: usize,
    /// Tolerance on the scaled projected gradient.
    pub gtol: f64,
    /// Relative decrease of F below which an accepted step counts as stalled.
    pub ftol: f64,
    /// Scaled step length below which a stalled step ends the run.
    pub xtol: f64,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iter: 50,
            gtol: 1e-9,
            ftol: 1e-12,
            xtol: 1e-9,
        }
    }
}

/// One row of `iterations.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Iteration (0: the start).
    pub iteration: usize,
    /// F(z) = 1/2 |r|^2.
    pub objective: f64,
    /// The scaled projected gradient's max norm.
    pub gradient_norm: f64,
    /// Constraint violation (0 for a projected method: every iterate is feasible; the path
    /// constraint's violation for `deliver`).
    pub constraint_violation: f64,
    /// Scaled length of the accepted step (0 at the start).
    pub step: f64,
}

/// The result of [`projected_lm`].
#[derive(Debug, Clone, PartialEq)]
pub struct LmResult {
    /// The best iterate.
    pub z: Vec<f64>,
    /// F there.
    pub objective: f64,
    /// Iterations done.
    pub iterations: usize,
    /// Whether the convergence test was met.
    pub converged: bool,
    /// Which test, or why not: `projected gradient`, `stalled step`, `max iterations`,
    /// `no decrease`, `model failed at the start`.
    pub reason: String,
    /// Every iteration.
    pub history: Vec<IterationRecord>,
}

/// The scaled projected gradient max_j |z_j - P(z - s^2 g)_j| / s_j.
pub fn projected_gradient(set: &FeasibleSet, z: &[f64], g: &[f64], s: &[f64]) -> f64 {
    let trial: Vec<f64> = z
        .iter()
        .zip(g)
        .zip(s)
        .map(|((z, g), s)| z - s * s * g)
        .collect();
    let p = set.project(&trial);
    z.iter()
        .zip(&p)
        .zip(s)
        .map(|((a, b), s)| ((a - b) / s).abs())
        .fold(0.0, f64::max)
}

fn half_sq(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// Minimises 1/2 |r(z)|^2 over `set` from z0 (projected first); `scales` are the variables'
/// sizes; `on_iter` sees every iteration record as it is made (the CLI's progress line).
pub fn projected_lm(
    prob: &mut dyn LeastSquares,
    set: &FeasibleSet,
    z0: &[f64],
    scales: &[f64],
    opts: &LmOptions,
    on_iter: &mut dyn FnMut(&IterationRecord),
) -> LmResult {
    let n = z0.len();
    let mut z = set.project(z0);
    let mut history = Vec::new();
    let Some((mut r, mut jac)) = prob.jacobian(&z) else {
        return LmResult {
            z,
            objective: f64::INFINITY,
            iterations: 0,
            converged: false,
            reason: "model failed at the start".into(),
            history,
        };
    };
    let mut f = half_sq(&r);
    let mut lambda: Option<f64> = None;
    let mut nu = 2.0;
    let mut last_step = 0.0;
    let mut iter = 0;
    let (converged, reason) = loop {
        let rv = DVector::from_column_slice(&r);
        let g: Vec<f64> = (jac.transpose() * &rv).iter().copied().collect();
        let pg = projected_gradient(set, &z, &g, scales);
        let rec = IterationRecord {
            iteration: iter,
            objective: f,
            gradient_norm: pg,
            constraint_violation: 0.0,
            step: last_step,
        };
        on_iter(&rec);
        history.push(rec);
        if pg <= opts.gtol {
            break (true, "projected gradient".to_string());
        }
        if iter >= opts.max_iter {
            break (false, "max iterations".to_string());
        }
        iter += 1;
        // Active set: at a bound with the gradient pointing outward.
        let tol = |j: usize| 1e-12 * scales[j];
        let free: Vec<usize> = (0..n)
            .filter(|&j| {
                let at_lo = z[j] <= set.lower[j] + tol(j);
                let at_hi = z[j] >= set.upper[j] - tol(j);
                !((at_lo && g[j] > 0.0) || (at_hi && g[j] < 0.0) || (at_lo && at_hi))
            })
            .collect();
        let jtj = jac.transpose() * &jac;
        let dmax = (0..n).map(|j| jtj[(j, j)]).fold(0.0, f64::max);
        let lam = *lambda.get_or_insert(1e-3 * dmax.max(1e-300));
        let mut lam = lam;
        let mut accepted = None;
        let mut roundoff = false;
        for _ in 0..30 {
            let nf = free.len();
            let mut a = DMatrix::<f64>::zeros(nf, nf);
            let mut b = DVector::<f64>::zeros(nf);
            for (p, &i) in free.iter().enumerate() {
                b[p] = -g[i];
                for (q, &j) in free.iter().enumerate() {
                    a[(p, q)] = jtj[(i, j)];
                }
                a[(p, p)] += lam * jtj[(i, i)].max(1e-12 * dmax).max(1e-300);
            }
            let h = match a.cholesky() {
                Some(ch) => ch.solve(&b),
                None => {
                    lam *= nu;
                    nu *= 2.0;
                    continue;
                }
            };
            let mut trial = z.clone();
            for (p, &i) in free.iter().enumerate() {
                trial[i] += h[p];
            }
            let zn = set.project(&trial);
            let d = DVector::from_iterator(n, zn.iter().zip(&z).map(|(a, b)| a - b));
            let jd = &jac * &d;
            let gd: f64 = d.iter().zip(&g).map(|(a, b)| a * b).sum();
            let pred = -(gd + 0.5 * jd.dot(&jd));
            if free.is_empty() || (pred >= 0.0 && pred <= 1e-15 * f) {
                roundoff = true;
                break;
            }
            let fnew = prob.residuals(&zn).map(|rn| (half_sq(&rn), rn));
            match fnew {
                Some((fnv, _)) if pred > 0.0 && fnv.is_finite() && f - fnv > 1e-4 * pred => {
                    let rho = (f - fnv) / pred;
                    lam *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                    nu = 2.0;
                    accepted = Some((zn, fnv, d));
                    break;
                }
                _ => {
                    lam *= nu;
                    nu *= 2.0;
                }
            }
        }
        lambda = Some(lam);
        if roundoff {
            break (true, "predicted decrease below round-off".to_string());
        }
        let Some((zn, fnv, d)) = accepted else {
            break (false, "no decrease".to_string());
        };
        let step = d
            .iter()
            .zip(scales)
            .map(|(v, s)| (v / s).powi(2))
            .sum::<f64>()
            .sqrt();
        let decrease = (f - fnv) / f.max(1e-300);
        z = zn;
        last_step = step;
        match prob.jacobian(&z) {
            Some((rn, jn)) => {
                r = rn;
                jac = jn;
                f = half_sq(&r);
            }
            None => break (false, "model failed at an accepted point".to_string()),
        }
        let _ = fnv;
        if decrease <= opts.ftol && step <= opts.xtol {
            let rv = DVector::from_column_slice(&r);
            let g: Vec<f64> = (jac.transpose() * &rv).iter().copied().collect();
            let rec = IterationRecord {
                iteration: iter,
                objective: f,
                gradient_norm: projected_gradient(set, &z, &g, scales),
                constraint_violation: 0.0,
                step,
            };
            on_iter(&rec);
            history.push(rec);
            break (true, "stalled step".to_string());
        }
    };
    LmResult {
        z,
        objective: f,
        iterations: iter,
        converged,
        reason,
        history,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares, r = (10 (z1 - z0^2), 1 - z0), with a box that holds the
    /// minimum (1, 1) inside, and one that cuts it off (z0 <= 0.5: minimum on the bound).
    struct Rosen;
    impl LeastSquares for Rosen {
        fn residuals(&mut self, z: &[f64]) -> Option<Vec<f64>> {
            Some(vec![10.0 * (z[1] - z[0] * z[0]), 1.0 - z[0]])
        }
        fn jacobian(&mut self, z: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
            let r = self.residuals(z)?;
            Some((
                r,
                DMatrix::from_row_slice(2, 2, &[-20.0 * z[0], 10.0, -1.0, 0.0]),
            ))
        }
    }

    #[test]
    fn rosenbrock_inside_and_on_the_bound() {
        let set = FeasibleSet {
            lower: vec![-2.0, -2.0],
            upper: vec![2.0, 2.0],
            sum_cap: None,
        };
        let res = projected_lm(
            &mut Rosen,
            &set,
            &[-1.2, 1.0],
            &[1.0, 1.0],
            &LmOptions::default(),
            &mut |_| {},
        );
        assert!(res.converged, "{}", res.reason);
        assert!((res.z[0] - 1.0).abs() < 1e-8 && (res.z[1] - 1.0).abs() < 1e-8);
        let set = FeasibleSet {
            lower: vec![-2.0, -2.0],
            upper: vec![0.5, 2.0],
            sum_cap: None,
        };
        let res = projected_lm(
            &mut Rosen,
            &set,
            &[-1.2, 1.0],
            &[1.0, 1.0],
            &LmOptions::default(),
            &mut |_| {},
        );
        assert!(res.converged, "{}", res.reason);
        // On z0 = 0.5 the best z1 is 0.25 (r0 = 0).
        assert!((res.z[0] - 0.5).abs() < 1e-12, "{:?}", res.z);
        assert!((res.z[1] - 0.25).abs() < 1e-8, "{:?}", res.z);
        assert!(res.history.iter().all(|h| h.objective.is_finite()));
    }
}
