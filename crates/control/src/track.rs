//! Track: fit the controls to a target trajectory (t, mu, eps) — the paper's "match the
//! experimental data".
//!
//! Residuals (dimensionless without weight columns, [`Target::factors`]):
//!
//! ```text
//! r_mu,k  = c_mu,k  (mu(t_k; p)  - mu_k),     c_mu  = sqrt(w_mu)  or 1 / L0
//! r_eps,k = c_eps,k (eps(t_k; p) - eps_k),    c_eps = sqrt(w_eps) or 1 / mean(eps_k)
//! r_s     = sqrt(lambda_s) (A_{k+1} - 2 A_k + A_{k-1}) / L0,  sqrt(lambda_s) (B_{k+1} - 2 B_k + B_{k-1})
//! ```
//!
//! (the smoothness rows only for `pwl`, lambda_s >= 0, default 0), minimised over the family's
//! feasible set by [`crate::optim::projected_lm`] with the residual Jacobian from the forward
//! sensitivities (one sensitivity run per iteration; trial points are plain runs). A run that
//! stops at det M before a target time holds its stop state there (see
//! [`crate::sensitivity`]); a run that diverges is a failed trial point.

use crate::error::{ControlError, Result};
use crate::family::{Controls, Family, Limits};
use crate::optim::{projected_lm, IterationRecord, LeastSquares, LmOptions, LmResult};
use crate::sensitivity::{Evaluation, Integration, RomProblem};
use crate::target::Target;
use bend_rom::ThirdOrderAnsatz;
use nalgebra::DMatrix;
use std::time::Instant;

/// Options of [`track`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrackOptions {
    /// Smoothness weight lambda_s >= 0 on the pwl knots' second differences.
    pub smoothness: f64,
    /// Integrator of the runs.
    pub integration: Integration,
    /// The optimiser's options.
    pub lm: LmOptions,
    /// Bounds.
    pub limits: Limits,
    /// Variables held fixed (index in z, value).
    pub fixed: Vec<(usize, f64)>,
}

/// The result of [`track`].
#[derive(Debug, Clone)]
pub struct TrackResult {
    /// The best controls found.
    pub controls: Controls,
    /// The optimiser's record.
    pub lm: LmResult,
    /// The ROM at the target times with those controls.
    pub eval: Evaluation,
    /// Wall time of the optimisation [s].
    pub wall_seconds: f64,
}

/// RMS of (model - target) of mu [m] and eps [1/m] over the target rows.
pub fn tracking_rms(target: &Target, mu: &[f64], eps: &[f64]) -> (f64, f64) {
    let n = target.t.len() as f64;
    let rm = target
        .mu
        .iter()
        .zip(mu)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n;
    let re = target
        .eps
        .iter()
        .zip(eps)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n;
    (rm.sqrt(), re.sqrt())
}

struct TrackProblem<'a, A: ThirdOrderAnsatz<N> + Clone, const N: usize> {
    prob: &'a RomProblem<A, N>,
    target: &'a Target,
    base: Controls,
    t_end: f64,
    c_mu: Vec<f64>,
    c_eps: Vec<f64>,
    smooth: f64,
    length: f64,
    integ: Integration,
}

impl<A: ThirdOrderAnsatz<N> + Clone, const N: usize> TrackProblem<'_, A, N> {
    fn residuals_of(&self, c: &Controls, ev: &Evaluation) -> Vec<f64> {
        let n = self.target.t.len();
        let mut r = Vec::with_capacity(2 * n);
        for k in 0..n {
            r.push(self.c_mu[k] * (ev.y_at(k, 0) - self.target.mu[k]));
            r.push(self.c_eps[k] * (ev.y_at(k, 1) - self.target.eps[k]));
        }
        if let (Family::Pwl { knots }, true) = (&c.family, self.smooth > 0.0) {
            let k = knots.len();
            let w = self.smooth.sqrt();
            for (off, sc) in [(0, 1.0 / self.length), (k, 1.0)] {
                for i in 1..k - 1 {
                    r.push(w * sc * (c.p[off + i + 1] - 2.0 * c.p[off + i] + c.p[off + i - 1]));
                }
            }
        }
        r
    }
}

impl<A: ThirdOrderAnsatz<N> + Clone, const N: usize> LeastSquares for TrackProblem<'_, A, N> {
    fn residuals(&mut self, z: &[f64]) -> Option<Vec<f64>> {
        let c = self.base.with_z(z);
        let ev = self
            .prob
            .run(&c, &self.target.t, self.t_end, false, &self.integ)
            .ok()?;
        if !ev.ok() {
            return None;
        }
        let r = self.residuals_of(&c, &ev);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&mut self, z: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
        let c = self.base.with_z(z);
        let ev = self
            .prob
            .run(&c, &self.target.t, self.t_end, true, &self.integ)
            .ok()?;
        if !ev.ok() {
            return None;
        }
        let r = self.residuals_of(&c, &ev);
        let np = c.p.len();
        let mut jac = DMatrix::<f64>::zeros(r.len(), np);
        let n = self.target.t.len();
        for k in 0..n {
            let gm = c.grad_p_to_z(
                &ev.s_at(k, 0)
                    .iter()
                    .map(|v| v * self.c_mu[k])
                    .collect::<Vec<_>>(),
            );
            let ge = c.grad_p_to_z(
                &ev.s_at(k, 1)
                    .iter()
                    .map(|v| v * self.c_eps[k])
                    .collect::<Vec<_>>(),
            );
            for j in 0..np {
                jac[(2 * k, j)] = gm[j];
                jac[(2 * k + 1, j)] = ge[j];
            }
        }
        if let (Family::Pwl { knots }, true) = (&c.family, self.smooth > 0.0) {
            let kk = knots.len();
            let w = self.smooth.sqrt();
            let mut row = 2 * n;
            for (off, sc) in [(0, 1.0 / self.length), (kk, 1.0)] {
                for i in 1..kk - 1 {
                    let mut gp = vec![0.0; np];
                    gp[off + i + 1] = w * sc;
                    gp[off + i] = -2.0 * w * sc;
                    gp[off + i - 1] = w * sc;
                    let gz = c.grad_p_to_z(&gp);
                    for j in 0..np {
                        jac[(row, j)] = gz[j];
                    }
                    row += 1;
                }
            }
        }
        (r.iter().all(|v| v.is_finite()) && jac.iter().all(|v| v.is_finite())).then_some((r, jac))
    }
}

/// Fits the controls of `initial`'s family to `target` over [0, t_end] (see the module
/// docs); `on_iter` sees each iteration (progress lines).
pub fn track<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    prob: &RomProblem<A, N>,
    target: &Target,
    initial: &Controls,
    t_end: f64,
    opts: &TrackOptions,
    on_iter: &mut dyn FnMut(&IterationRecord),
) -> Result<TrackResult> {
    target.validate(t_end)?;
    opts.limits.validate()?;
    if !(opts.smoothness.is_finite() && opts.smoothness >= 0.0) {
        return Err(ControlError::bad(
            "smoothness",
            format!("must be finite and >= 0, got {}", opts.smoothness),
        ));
    }
    initial.validate()?;
    let start = Instant::now();
    let length = prob.config().rod.length;
    let (c_mu, c_eps) = target.factors(length);
    let mut set = initial.feasible_set(&opts.limits);
    for &(j, v) in &opts.fixed {
        set.fix(j, v);
    }
    let z0 = initial.to_z();
    let scales = crate::deliver::z_scales(initial, &set, length, t_end);
    let mut tp = TrackProblem {
        prob,
        target,
        base: initial.clone(),
        t_end,
        c_mu,
        c_eps,
        smooth: opts.smoothness,
        length,
        integ: opts.integration,
    };
    let lm = projected_lm(&mut tp, &set, &z0, &scales, &opts.lm, on_iter);
    let controls = initial.with_z(&lm.z);
    let eval = prob.run(&controls, &target.t, t_end, false, &opts.integration)?;
    Ok(TrackResult {
        controls,
        lm,
        eval,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}
