//! Equations of motion as a first-order [`OdeSystem`], in Euler-Lagrange or Hamiltonian form.
//!
//! State layout (dimension 2N + 2):
//!
//! - Euler-Lagrange: y = (q, qdot, W_d / E_ref, W_m / E_ref),
//!   M(q) qddot = -h(q, qdot) - dV^e/dq - dV^r/dq - dD_l/dqdot - dD_d/dqdot, with
//!   h = (dM/dt) qdot - dT/dq (see [`crate::model::Velocity::coriolis`]); this is the paper's
//!   d/dt dL/dqdot - dL/dq = -dD_l/dqdot - dD_d/dqdot with L = T - V^e - V^r.
//! - Hamiltonian (eq. rom): y = (q, p, W_d / E_ref, W_m / E_ref), p = M(q) qdot,
//!   qdot = M^{-1} p, pdot = -dT~/dq - dV^e/dq - dD_l/dqdot - dD_d/dqdot + F(u),
//!   F(u) = -dV^r/dq, and -dT~/dq |_p = +dT/dq |_qdot.
//!
//! Both append two energy accumulators, W_d' = (dD/dqdot) . qdot (dissipated power) and
//! W_m' = dV^r/dt |_q (muscle power), scaled by 1/E_ref so that the integrator's error control
//! sees them at O(1); then T + V^e + V^r + W_d - W_m is conserved to integrator tolerance.
//!
//! Event 0 is g = det M(q) - threshold (the paper's stop). A state outside the ansatz's domain
//! ([`CurvatureAnsatz::check`], e.g. eps <= 0) or a non-finite state makes the right-hand side
//! NaN and records a [`Fault`], which the run maps to a typed stop. A [`CancelToken`] given by
//! [`RomSystem::set_cancel`] is reported through [`OdeSystem::interrupted`], which the steppers
//! poll at every step.

use crate::config::EquationForm;
use crate::linalg::{determinant, solve};
use crate::model::{Configuration, RomModel, Sweep, Velocity};
use rod_core::ansatz::CurvatureAnsatz;
use rod_core::integrate::OdeSystem;
use rod_core::run::{CancelToken, Divergence};

/// Why a right-hand side could not be evaluated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Fault {
    /// The coordinates left the ansatz's domain (e.g. eps <= 0); the message of
    /// [`CurvatureAnsatz::check`].
    Domain {
        /// Time [s].
        t: f64,
        /// The check's message.
        reason: String,
    },
    /// The state was NaN or infinite.
    NonFinite {
        /// Time [s].
        t: f64,
    },
    /// M(q) could not be factorised (numerically singular).
    SingularSolve {
        /// Time [s].
        t: f64,
    },
}

impl Fault {
    /// The run vocabulary's [`Divergence`] for this fault.
    pub fn divergence(&self) -> Divergence {
        match self {
            Fault::Domain { t, reason } => Divergence::Domain {
                reason: reason.clone(),
                t: *t,
            },
            Fault::NonFinite { t } => Divergence::NonFinite { t: *t },
            Fault::SingularSolve { t } => Divergence::SingularSolve { t: *t },
        }
    }
}

/// The ROM as an [`OdeSystem`] (see the module docs for the state layout).
#[derive(Debug, Clone)]
pub struct RomSystem<A: CurvatureAnsatz<N>, const N: usize> {
    model: RomModel<A, N>,
    form: EquationForm,
    energy_scale: f64,
    fault: Option<Fault>,
    det_cache: Option<([f64; N], f64)>,
    rhs_evals: usize,
    /// Characteristic size of each state component (see [`RomSystem::set_tolerance_scales`]).
    tol_scale: Vec<f64>,
    /// Polled by the steppers at every step ([`OdeSystem::interrupted`]).
    cancel: Option<CancelToken>,
    /// Times outside which the activation is not evaluated (see
    /// [`RomSystem::set_activation_window`]).
    window: (f64, f64),
}

impl<A: CurvatureAnsatz<N>, const N: usize> RomSystem<A, N> {
    /// Dimension of the state, 2N + 2.
    pub const DIM: usize = 2 * N + 2;

    /// The system of `model` in `form`, with energy reference `energy_scale` [J] (> 0; the
    /// accumulators are integrated as W / energy_scale; non-positive values are replaced by 1).
    pub fn new(model: RomModel<A, N>, form: EquationForm, energy_scale: f64) -> Self {
        let energy_scale = if energy_scale.is_finite() && energy_scale > 0.0 {
            energy_scale
        } else {
            1.0
        };
        Self {
            model,
            form,
            energy_scale,
            fault: None,
            det_cache: None,
            rhs_evals: 0,
            tol_scale: vec![1.0; Self::DIM],
            cancel: None,
            window: (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    /// The token the integrators poll at every step (None: never interrupted).
    pub fn set_cancel(&mut self, cancel: Option<CancelToken>) {
        self.cancel = cancel;
    }

    /// Evaluates the activation (the only explicit time dependence of the right-hand side) at
    /// t clamped into [lo, hi] (default: the whole line, no clamping). The run loop integrates
    /// each interval between two breakpoints b_k < b_{k+1} of the activation (the knots of a
    /// table schedule, where du/dt jumps) as a run of its own with the window
    /// [b_k, prev_float(b_{k+1})], so that the stages at the interval's ends see the one-sided
    /// rates of that interval, not the rate of the next one (u itself moves by one rounding
    /// unit times du/dt).
    pub fn set_activation_window(&mut self, lo: f64, hi: f64) {
        self.window = (lo, hi);
    }

    /// t clamped into the activation window (where the right-hand side samples u).
    #[inline(always)]
    pub(crate) fn activation_time(&self, t: f64) -> f64 {
        if t < self.window.0 {
            self.window.0
        } else if t > self.window.1 {
            self.window.1
        } else {
            t
        }
    }

    /// Fixes the characteristic sizes that scale the integrator's absolute tolerance
    /// ([`OdeSystem::abs_tol_scale`]) from the problem: s(q_i) = max(|q0_i|, d_i), where
    /// d_i = (1/L0) / ||d phi / d q_i (., q0)||, ||g|| = (int_0^L0 g^2 ds / L0)^(1/2) on the
    /// model's quadrature, is the change of q_i that moves the curvature profile by the arm's
    /// own curvature scale 1/L0 in the root-mean-square sense (1 where that sensitivity is zero
    /// or not finite); s(qdot_i) = s(q_i) / (1 s) in Euler-Lagrange form,
    /// s(p_i) = |(M(q0) s(q))_i| / (1 s) in Hamiltonian form, and 1 for the two energy
    /// accumulators (already divided by E_ref). So `atol` is a fraction of each coordinate's
    /// size: with (mu, eps) = (0.04 m, 100 1/m), atol = 1e-6 allows 4e-8 m in mu and
    /// 1e-4 1/m in eps, where one absolute number for both would be 2500x too strict on one
    /// of them or too loose on the other. The floor d_i keeps the tolerance from collapsing
    /// when a coordinate starts at or near 0 (mu0 = 1e-9 m runs like mu0 = 0, at d_mu =
    /// 2.1e-3 m on the paper's arm; without it the allowed error in mu was 1e-15 m and the run
    /// stopped at its step-size floor at t = 0). On the paper's runs |q0_i| > d_i (d_mu =
    /// 2.1e-3 m, d_eps = 21 1/m against (0.04 m, 100 1/m); docs/numerics.md), so their scales
    /// are |q0_i| as before. Without this call every scale is 1.
    pub fn set_tolerance_scales(&mut self, q0: &[f64; N]) {
        let floor = self.problem_sizes(q0);
        let sq: [f64; N] = std::array::from_fn(|i| {
            let a = q0[i].abs();
            if a.is_finite() && a >= floor[i] {
                a
            } else {
                floor[i]
            }
        });
        let sv: [f64; N] = match self.form {
            EquationForm::EulerLagrange => sq,
            EquationForm::Hamiltonian => {
                let m = self.model.mass_matrix(q0);
                std::array::from_fn(|i| {
                    let p: f64 = (0..N).map(|j| m[(i, j)] * sq[j]).sum::<f64>().abs();
                    if p.is_finite() && p > 0.0 {
                        p
                    } else {
                        1.0
                    }
                })
            }
        };
        self.tol_scale = sq.iter().chain(&sv).copied().chain([1.0, 1.0]).collect();
    }

    /// The problem's size of each coordinate, d_i = (1/L0) / ||d phi / d q_i (., q0)|| (see
    /// [`RomSystem::set_tolerance_scales`]; 1 where the sensitivity is zero or not finite).
    pub fn problem_sizes(&self, q0: &[f64; N]) -> [f64; N] {
        let quad = self.model.quadrature();
        let l0 = self.model.physics().rod.length;
        let mut sum = [0.0; N];
        for (&s, &w) in quad.nodes().iter().zip(quad.weights()) {
            let (_, g) = self.model.ansatz().value_grad(s, q0);
            for i in 0..N {
                sum[i] += w * g[i] * g[i];
            }
        }
        std::array::from_fn(|i| {
            let rms = (sum[i] / l0).sqrt();
            let d = 1.0 / (l0 * rms);
            if d.is_finite() && d > 0.0 {
                d
            } else {
                1.0
            }
        })
    }

    /// The model.
    pub fn model(&self) -> &RomModel<A, N> {
        &self.model
    }

    /// The model, mutably (for evaluations outside an integration).
    pub fn model_mut(&mut self) -> &mut RomModel<A, N> {
        &mut self.model
    }

    /// The equation form.
    pub fn form(&self) -> EquationForm {
        self.form
    }

    /// The energy reference E_ref [J].
    pub fn energy_scale(&self) -> f64 {
        self.energy_scale
    }

    /// The first fault recorded since the last [`RomSystem::clear_fault`].
    pub fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }

    /// Forgets the recorded fault.
    pub fn clear_fault(&mut self) {
        self.fault = None;
    }

    /// Right-hand sides evaluated so far.
    pub fn rhs_evals(&self) -> usize {
        self.rhs_evals
    }

    /// The initial state y0 for (q0, qdot0), accumulators 0 (p0 = M(q0) qdot0 in Hamiltonian
    /// form).
    pub fn initial_state(&mut self, q0: &[f64; N], qd0: &[f64; N]) -> Vec<f64> {
        let mut y = vec![0.0; Self::DIM];
        y[..N].copy_from_slice(q0);
        match self.form {
            EquationForm::EulerLagrange => y[N..2 * N].copy_from_slice(qd0),
            EquationForm::Hamiltonian => {
                let m = self.model.mass_matrix(q0);
                for i in 0..N {
                    y[N + i] = (0..N).map(|j| m[(i, j)] * qd0[j]).sum();
                }
            }
        }
        y
    }

    /// Splits a state into (q, qdot), solving M qdot = p in Hamiltonian form (None if M is
    /// singular there or y has fewer than 2N entries), after a configuration pass at (t, q)
    /// whose result is returned too.
    pub fn decode(&mut self, t: f64, y: &[f64]) -> Option<([f64; N], [f64; N], Configuration<N>)> {
        if y.len() < 2 * N {
            return None;
        }
        let mut q = [0.0; N];
        q.copy_from_slice(&y[..N]);
        let mut v = [0.0; N];
        v.copy_from_slice(&y[N..2 * N]);
        let cfg = self.model.configuration_pass(t, &q);
        let qd = match self.form {
            EquationForm::EulerLagrange => v,
            EquationForm::Hamiltonian => solve(&cfg.mass, &v)?,
        };
        Some((q, qd, cfg))
    }

    /// Configuration and velocity terms at state y (for outputs and tests): (q, qdot, config,
    /// velocity). None if M is singular in Hamiltonian form.
    pub fn terms(
        &mut self,
        t: f64,
        y: &[f64],
    ) -> Option<([f64; N], [f64; N], Configuration<N>, Velocity<N>)> {
        let (q, qd, cfg) = self.decode(t, y)?;
        let vel = self.model.velocity_sweep(&qd, Sweep::Lagrange);
        Some((q, qd, cfg, vel))
    }

    /// Dissipated energy and muscle work [J] stored in state y (NaN if y is too short).
    pub fn accumulators(&self, y: &[f64]) -> (f64, f64) {
        match (y.get(2 * N), y.get(2 * N + 1)) {
            (Some(d), Some(m)) => (d * self.energy_scale, m * self.energy_scale),
            _ => (f64::NAN, f64::NAN),
        }
    }

    /// The Euler-Lagrange right-hand side dy from the fused kernel's terms `r` at (t, q, v):
    /// (v, M^{-1} Q, P_diss / E_ref, P_musc / E_ref), caching det M for the event; false (a
    /// singular-solve fault, dy NaN) if M cannot be solved.
    pub(crate) fn finish_lagrange(
        &mut self,
        t: f64,
        q: &[f64; N],
        v: &[f64; N],
        r: &crate::kernel::LagrangeRhs<N>,
        dy: &mut [f64],
    ) -> bool {
        self.det_cache = Some((*q, determinant(&r.mass)));
        let Some(qdd) = solve(&r.mass, &r.force) else {
            self.fail(Fault::SingularSolve { t }, dy);
            return false;
        };
        let inv = 1.0 / self.energy_scale;
        dy[..N].copy_from_slice(v);
        dy[N..2 * N].copy_from_slice(&qdd);
        dy[2 * N] = r.dissipated_power * inv;
        dy[2 * N + 1] = r.muscle_power * inv;
        true
    }

    /// Counts one right-hand side evaluation (the Jacobian's combined path).
    pub(crate) fn count_rhs(&mut self) {
        self.rhs_evals += 1;
    }

    fn fail(&mut self, f: Fault, dy: &mut [f64]) {
        if self.fault.is_none() {
            self.fault = Some(f);
        }
        dy.iter_mut().for_each(|d| *d = f64::NAN);
    }
}

impl<A: CurvatureAnsatz<N>, const N: usize> OdeSystem for RomSystem<A, N> {
    fn dim(&self) -> usize {
        Self::DIM
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.rhs_evals += 1;
        if !y.iter().all(|v| v.is_finite()) {
            self.fail(Fault::NonFinite { t }, dy);
            return;
        }
        let mut q = [0.0; N];
        q.copy_from_slice(&y[..N]);
        if let Err(e) = self.model.ansatz().check(&q) {
            self.fail(
                Fault::Domain {
                    t,
                    reason: e.to_string(),
                },
                dy,
            );
            return;
        }
        let mut v = [0.0; N];
        v.copy_from_slice(&y[N..2 * N]);
        let inv = 1.0 / self.energy_scale;
        if self.form == EquationForm::EulerLagrange {
            // The fused kernel (crate::kernel): the same integrals as the two passes below.
            let r = self.model.lagrange_rhs(self.activation_time(t), &q, &v);
            self.finish_lagrange(t, &q, &v, &r, dy);
            return;
        }
        let cfg = self.model.configuration_pass(self.activation_time(t), &q);
        self.det_cache = Some((q, determinant(&cfg.mass)));
        let mut rhs = [0.0; N];
        let (qd, acc, vel) = match self.form {
            EquationForm::EulerLagrange => {
                let vel = self.model.velocity_sweep(&v, Sweep::Lagrange);
                for i in 0..N {
                    rhs[i] = -(vel.coriolis[i]
                        + cfg.grad_elastic[i]
                        + cfg.grad_muscle[i]
                        + vel.drag_force[i]
                        + vel.damping_force[i]);
                }
                match solve(&cfg.mass, &rhs) {
                    Some(qdd) => (v, qdd, vel),
                    None => {
                        self.fail(Fault::SingularSolve { t }, dy);
                        return;
                    }
                }
            }
            EquationForm::Hamiltonian => {
                let qd = match solve(&cfg.mass, &v) {
                    Some(x) => x,
                    None => {
                        self.fail(Fault::SingularSolve { t }, dy);
                        return;
                    }
                };
                let vel = self.model.velocity_sweep(&qd, Sweep::Hamilton);
                for i in 0..N {
                    rhs[i] = vel.dt_dq[i]
                        - cfg.grad_elastic[i]
                        - cfg.grad_muscle[i]
                        - vel.drag_force[i]
                        - vel.damping_force[i];
                }
                (qd, rhs, vel)
            }
        };
        dy[..N].copy_from_slice(&qd);
        dy[N..2 * N].copy_from_slice(&acc);
        dy[2 * N] = vel.dissipated_power * inv;
        dy[2 * N + 1] = cfg.muscle_power * inv;
    }

    fn n_events(&self) -> usize {
        1
    }

    fn abs_tol_scale(&self, i: usize) -> f64 {
        self.tol_scale.get(i).copied().unwrap_or(1.0)
    }

    #[inline]
    fn interrupted(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelToken::is_cancelled)
    }

    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        let mut q = [0.0; N];
        q.copy_from_slice(&y[..N]);
        if !q.iter().all(|v| v.is_finite()) {
            // Not a mass-matrix event: the non-finite stop reports it.
            g[0] = 1.0;
            return;
        }
        let det = match &self.det_cache {
            Some((qc, d)) if qc.iter().zip(&q).all(|(a, b)| a.to_bits() == b.to_bits()) => *d,
            _ => self.model.det_mass(&q),
        };
        g[0] = if det.is_finite() {
            det - self.model.det_threshold()
        } else {
            1.0
        };
    }
}
