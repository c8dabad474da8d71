//! Exact gradients of ROM runs by forward sensitivities.
//!
//! The ROM in Euler-Lagrange form, y = (q, qdot, W_d/E_ref, W_m/E_ref), y' = f(t, y; w(t; p))
//! with the wave's inputs w = (alpha, alpha', beta, beta') depending on the control parameters
//! p, is augmented by the sensitivities S_j = dy/dp_j:
//!
//! ```text
//! S_j' = (df/dy) S_j + (df/dw) dw/dp_j,    S_j(0) = 0     (y0 does not depend on p)
//! ```
//!
//! df/dy and df/dw are bend-rom's exact Jacobians, evaluated together with f by its fast path
//! [`bend_rom::RomJacobian::rhs_state_and_inputs`] (a hand-written tangent of the fused
//! kernel's sweep, tested against the dual-number [`bend_rom::RomJacobian::state`] and
//! [`bend_rom::RomJacobian::wave_inputs`]), dw/dp the family's
//! [`Controls::input_derivative`]. The augmented system (dimension (2N + 2)(1 + P)) is
//! integrated by an adaptive explicit pair (`dopri5` or `dop853`), one solver per interval
//! between the pwl knots (where alpha', beta' jump), each stage seeing its own interval's
//! rates, and the samples come from the method's dense output.
//!
//! **Which steps** ([`Integration::sensitivity_error_control`]). By default the steps are
//! the state's (CVODES's default `errconS = false`): the augmented run takes exactly the
//! plain run's steps, and the sensitivities, integrated by the same Runge-Kutta stages, are
//! the exact derivatives of that discrete map with its step sequence held fixed (an explicit
//! Runge-Kutta method commutes with differentiation) — consistent with the plain trial runs
//! an optimiser compares. With the sensitivities in the step control every component is held
//! to the tolerance (their absolute tolerance scaled by each parameter's size), which makes
//! the gradient a closer approximation of the exact flow's derivative at about twice the
//! steps. Either way the tests compare the gradient with central differences of whole runs
//! at rtol 1e-12.
//!
//! **The det M stop.** Where det M(q(t*)) = threshold the run ends; t* depends on p:
//!
//! ```text
//! dt*/dp = -(dg/dy S(t*)) / (dg/dy f(t*, y*)),   g = det M(q) - threshold,
//! dg/dq_k = det M tr(M^{-1} dM/dq_k)            (Jacobi's formula)
//! ```
//!
//! and a quantity read at the stop, y(t*(p); p), has the total derivative
//! S(t*) + f(t*, y*) dt*/dp. Samples requested after the stop hold the stop state (with that
//! total derivative), so a tracking residual stays a continuous function of p.
//!
//! The energy reference E_ref that scales the two accumulators is fixed once per problem (the
//! initial T + V^e + V^r of the scenario's own activation), so it does not depend on p.

use crate::error::{ControlError, Result};
use crate::family::{Controls, InputDerivative};
use bend_rom::{RomConfig, RomJacobian, RomModel, RomSystem, ThirdOrderAnsatz};
use drag_muscle::ActivationLaw;
use rod_core::integrate::{
    AdaptiveOptions, Dop853, Dopri5, JacobianMatrix, OdeStop, OdeSystem, SolverMethod, StepOutcome,
};
use rod_core::run::{CancelToken, Divergence, StopReason};

/// The integrator of the augmented system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Dormand-Prince 5(4).
    Dopri5,
    /// Dormand-Prince 8(5,3).
    Dop853,
}

/// Integrator settings of a sensitivity run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integration {
    /// The method.
    pub method: Method,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance as a fraction of each component's size (as in bend-rom).
    pub atol: f64,
    /// Step budget (accepted + rejected).
    pub max_steps: usize,
    /// `Some(h)`: the step sequence frozen at h [s] — the method as a fixed-step scheme (error
    /// control off, every step h except where one is shortened to land on a breakpoint or
    /// the horizon); `None`: adaptive steps at `rtol`, `atol`. Explicit Runge-Kutta methods
    /// commute with differentiation, so the sensitivities of a frozen-step run are the exact
    /// derivatives of that run's discrete map: the setting for checking gradients against
    /// finite differences, which an adaptive step sequence makes noisy (its outputs jump by
    /// about the local error where the accepted steps change with p, so differences of step
    /// h_p carry errors of about rtol / h_p; see docs/control.md).
    pub fixed_step: Option<f64>,
    /// Whether the sensitivities enter the step-size control (default `false`): `false` lets
    /// the steps be chosen by the state alone (`OdeSystem::error_components`, CVODES's
    /// default `errconS = false`) and the sensitivities follow that step sequence: the
    /// augmented run takes the plain run's steps and its state equals the plain run's bit for
    /// bit, so the gradient is the exact derivative of the discrete map that the optimiser's
    /// plain trial runs evaluate (on the gradient bench 525 steps with dopri5, against 829
    /// with `true`). `true` holds every component of the augmented system to `rtol`, `atol`
    /// (the sensitivities' absolute tolerance scaled by each parameter's size): a gradient
    /// closer to the continuous derivative (worst 3e-6 against 1e-5 relative at rtol 1e-8 on
    /// the bench case) from a step sequence that differs from the plain runs' (measured in
    /// docs/control.md, section 2).
    pub sensitivity_error_control: bool,
}

impl Default for Integration {
    /// dopri5 at rtol = atol = 1e-8 with the state's steps (the sensitivities out of the
    /// step control): the gradient benchmark's setting and the one `track`, `deliver` and
    /// `mpc` use. Chosen by measurement (docs/control.md, section 2): on the bench gradient
    /// (pwl 2 x 10, 1.25 s) 37.5 ms against 69.9 ms (dopri5) and 124 ms (dop853) with the
    /// sensitivities in the step control, the same optima of track and deliver to 6 digits,
    /// and the elastica-octopus delivery converges (its line search failed with dop853 and
    /// the sensitivities controlled, whose gradient is not the plain runs' derivative).
    fn default() -> Self {
        Self {
            method: Method::Dopri5,
            rtol: 1e-8,
            atol: 1e-8,
            max_steps: 1_000_000,
            fixed_step: None,
            sensitivity_error_control: false,
        }
    }
}

impl Integration {
    /// The default settings ([`Integration::default`]) at tolerance `tol` (rtol = atol).
    pub fn at(tol: f64) -> Self {
        Self {
            rtol: tol,
            atol: tol,
            ..Self::default()
        }
    }

    /// `method` at tolerance `tol` (rtol = atol) with every component of the augmented
    /// system in the step control ([`Integration::sensitivity_error_control`] = true).
    pub fn controlled(method: Method, tol: f64) -> Self {
        Self {
            method,
            sensitivity_error_control: true,
            ..Self::at(tol)
        }
    }

    /// `method` with its step sequence frozen at `h` [s] (see [`Integration::fixed_step`]).
    pub fn frozen(method: Method, h: f64) -> Self {
        Self {
            method,
            fixed_step: Some(h),
            ..Self::default()
        }
    }

    /// The solver options of these settings over a horizon `t_end` [s].
    fn options(&self, t_end: f64) -> Result<AdaptiveOptions> {
        match self.fixed_step {
            None => Ok(AdaptiveOptions {
                rtol: self.rtol,
                atol: self.atol,
                h_init: None,
                h_min: 1e-12,
                h_max: t_end,
                max_steps: self.max_steps,
            }),
            Some(h) => {
                if !(h.is_finite() && h > 0.0) {
                    return Err(ControlError::bad(
                        "fixed_step",
                        format!("need a finite step > 0 s, got {h}"),
                    ));
                }
                // Tolerances so loose that every trial step is accepted (error norm ~0) and
                // the proposal, grown by the controller, is capped back to h by h_max.
                Ok(AdaptiveOptions {
                    rtol: FROZEN_TOL,
                    atol: FROZEN_TOL,
                    h_init: Some(h.min(t_end)),
                    h_min: 0.0,
                    h_max: h,
                    max_steps: self.max_steps,
                })
            }
        }
    }
}

/// The tolerance of a frozen-step run: any error norm is below 1.
const FROZEN_TOL: f64 = 1e300;

/// A ROM control problem: the model of a configuration (everything but the activation) and
/// its initial state, over the horizon [0, T].
#[derive(Debug, Clone)]
pub struct RomProblem<A: ThirdOrderAnsatz<N> + Clone, const N: usize> {
    ansatz: A,
    config: RomConfig,
    q0: [f64; N],
    qd0: [f64; N],
    energy_scale: f64,
    cancel: Option<CancelToken>,
}

/// The outcome of one (augmented) ROM run at requested sample times.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// State dimension D = 2N + 2.
    pub dim: usize,
    /// Number of parameters P (0 without sensitivities).
    pub n_params: usize,
    /// The requested sample times [s].
    pub times: Vec<f64>,
    /// y at each sample, row-major (times.len() x D); after the stop, the stop state; after a
    /// divergence, NaN.
    pub y: Vec<f64>,
    /// dy/dp at each sample: entry (k, i, j) at `(k * D + i) * P + j`.
    pub s: Vec<f64>,
    /// Why the run ended.
    pub stop: StopReason,
    /// Where it ended [s].
    pub t_reached: f64,
    /// The state there.
    pub y_final: Vec<f64>,
    /// Its total derivative (i * P + j), including the stop-time term.
    pub s_final: Vec<f64>,
    /// dt*/dp at a det M stop (None otherwise).
    pub dt_stop_dp: Option<Vec<f64>>,
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand sides of the augmented system.
    pub rhs_evals: usize,
    /// The energy reference E_ref [J] of the accumulators.
    pub energy_scale: f64,
}

impl Evaluation {
    /// y_i at sample k.
    pub fn y_at(&self, k: usize, i: usize) -> f64 {
        self.y[k * self.dim + i]
    }

    /// dy_i/dp at sample k (P entries).
    pub fn s_at(&self, k: usize, i: usize) -> &[f64] {
        let p = self.n_params;
        &self.s[(k * self.dim + i) * p..(k * self.dim + i + 1) * p]
    }

    /// Whether the run ended normally (completed or at det M).
    pub fn ok(&self) -> bool {
        matches!(
            self.stop,
            StopReason::Completed | StopReason::MassMatrixSingular
        )
    }

    /// Muscle work at the end [J] (W_m E_ref) and its derivative.
    pub fn muscle_work_final(&self) -> (f64, Vec<f64>) {
        self.accumulator_final(self.dim - 1)
    }

    /// Dissipated energy at the end [J] and its derivative.
    pub fn dissipated_final(&self) -> (f64, Vec<f64>) {
        self.accumulator_final(self.dim - 2)
    }

    fn accumulator_final(&self, i: usize) -> (f64, Vec<f64>) {
        let p = self.n_params;
        let e = self.energy_scale;
        (
            self.y_final[i] * e,
            self.s_final[i * p..(i + 1) * p]
                .iter()
                .map(|v| v * e)
                .collect(),
        )
    }
}

impl<A: ThirdOrderAnsatz<N> + Clone, const N: usize> RomProblem<A, N> {
    /// The problem of `config` over `ansatz` (the configuration's activation fixes E_ref only;
    /// each run replaces it by the control's wave).
    pub fn new(ansatz: A, config: &RomConfig) -> Result<Self> {
        let (sys, _) = bend_rom::simulate::build_system(ansatz.clone(), config)?;
        let (q0, qd0) = config.validate_for(&ansatz)?;
        if config.form != bend_rom::EquationForm::EulerLagrange {
            return Err(ControlError::bad(
                "form",
                "the sensitivities need the Euler-Lagrange form",
            ));
        }
        Ok(Self {
            ansatz,
            config: config.clone(),
            q0,
            qd0,
            energy_scale: sys.energy_scale(),
            cancel: None,
        })
    }

    /// Polls `cancel` at every step (a cancelled run stops as interrupted).
    pub fn set_cancel(&mut self, cancel: Option<CancelToken>) {
        self.cancel = cancel;
    }

    /// The configuration (its horizon t_end, output interval, ...).
    pub fn config(&self) -> &RomConfig {
        &self.config
    }

    /// The ansatz.
    pub fn ansatz(&self) -> &A {
        &self.ansatz
    }

    /// The initial coordinates and rates.
    pub fn initial(&self) -> ([f64; N], [f64; N]) {
        (self.q0, self.qd0)
    }

    /// Replaces the initial state (e.g. an estimate of the full rod's reduced state for MPC).
    pub fn set_initial(&mut self, q0: [f64; N], qd0: [f64; N]) -> Result<()> {
        self.ansatz
            .check(&q0)
            .map_err(|e| ControlError::bad("q0", e.to_string()))?;
        if q0.iter().chain(&qd0).any(|v| !v.is_finite()) {
            return Err(ControlError::bad("q0", "non-finite initial state"));
        }
        self.q0 = q0;
        self.qd0 = qd0;
        Ok(())
    }

    /// The system of this problem with the control's wave.
    fn system(&self, c: &Controls) -> Result<RomSystem<A, N>> {
        let mut cfg = self.config.clone();
        cfg.activation = ActivationLaw::Wave(c.wave()?);
        let model = RomModel::new(self.ansatz.clone(), &cfg)?;
        let mut sys = RomSystem::new(model, cfg.form, self.energy_scale);
        sys.set_tolerance_scales(&self.q0);
        Ok(sys)
    }

    /// Runs the ROM with control `c` over [0, t_end] and returns the state at `times`
    /// (increasing, within [0, t_end]) and, with `sensitivities`, dy/dp (see the module docs).
    pub fn run(
        &self,
        c: &Controls,
        times: &[f64],
        t_end: f64,
        sensitivities: bool,
        integ: &Integration,
    ) -> Result<Evaluation> {
        c.validate()?;
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(ControlError::bad("t_end", format!("need > 0, got {t_end}")));
        }
        if times.windows(2).any(|w| !(w[1] >= w[0]))
            || times.iter().any(|&t| !(0.0..=t_end).contains(&t))
        {
            return Err(ControlError::bad(
                "times",
                format!("sample times must be sorted within [0, {t_end}]"),
            ));
        }
        let sys = self.system(c)?;
        let np = if sensitivities {
            c.family.n_params()
        } else {
            0
        };
        let d = RomSystem::<A, N>::DIM;
        let pscale = c.param_scales(self.config.rod.length, t_end);
        let mut aug = Augmented {
            jac: RomJacobian::new(sys.model()),
            sys,
            jm: JacobianMatrix::dense(d),
            w: vec![[0.0; 4]; d],
            dwdp: vec![[0.0; 4]; np],
            jd: vec![0.0; d * d],
            controls: c.clone(),
            np,
            pscale,
            all_controlled: integ.sensitivity_error_control,
            input_hi: f64::INFINITY,
        };
        aug.sys.set_cancel(self.cancel.clone());
        let mut y0 = vec![0.0; d * (1 + np)];
        let st = aug.sys.initial_state(&self.q0, &self.qd0);
        y0[..d].copy_from_slice(&st);
        let opts = integ.options(t_end)?;
        let knots = c.breakpoints();
        let stops: Vec<f64> = knots
            .iter()
            .copied()
            .filter(|&b| b > 0.0 && b < t_end)
            .collect();
        // A knot at t_end itself: the last step's stages at t_end see the rate before it.
        let last_hi = if knots.contains(&t_end) {
            t_end.next_down()
        } else {
            f64::INFINITY
        };
        // Each interval between knots is a solver of its own: adaptive runs start the next
        // interval with the last step size proposed, frozen runs with their step.
        let frozen = integ.fixed_step.is_some();
        let with = |h: Option<f64>, budget: usize| {
            let mut o = opts;
            if let (Some(h), false) = (h, frozen) {
                o.h_init = Some(h.clamp(o.h_min, o.h_max));
            }
            o.max_steps = budget;
            o
        };
        let out = match integ.method {
            Method::Dopri5 => drive(
                &|h, budget| Ok(Dopri5::with_options(with(h, budget))?),
                opts.max_steps,
                &mut aug,
                &y0,
                &stops,
                last_hi,
                times,
                t_end,
            ),
            Method::Dop853 => drive(
                &|h, budget| Ok(Dop853::with_options(with(h, budget))?),
                opts.max_steps,
                &mut aug,
                &y0,
                &stops,
                last_hi,
                times,
                t_end,
            ),
        };
        aug.set_window(f64::INFINITY);
        let out = out?;
        let fault = aug.sys.fault().map(|f| f.divergence());
        let stop = match out.stop {
            End::Completed => StopReason::Completed,
            End::Event => StopReason::MassMatrixSingular,
            End::Failed(OdeStop::Interrupted) => StopReason::Interrupted,
            End::Failed(OdeStop::MaxSteps) => {
                StopReason::Diverged(Divergence::MaxSteps { t: out.t_reached })
            }
            End::Failed(_) => {
                StopReason::Diverged(fault.unwrap_or(Divergence::NonFinite { t: out.t_reached }))
            }
        };
        let mut ev = Evaluation {
            dim: d,
            n_params: np,
            times: times.to_vec(),
            y: Vec::with_capacity(times.len() * d),
            s: Vec::with_capacity(times.len() * d * np),
            stop,
            t_reached: out.t_reached,
            y_final: out.y_final[..d].to_vec(),
            s_final: vec![0.0; d * np],
            dt_stop_dp: None,
            steps: out.steps,
            rhs_evals: out.rhs_evals,
            energy_scale: self.energy_scale,
        };
        // S(t*) re-laid out as (i, j); the stop-time term at a det M stop.
        for j in 0..np {
            for i in 0..d {
                ev.s_final[i * np + j] = out.y_final[d + j * d + i];
            }
        }
        if matches!(ev.stop, StopReason::MassMatrixSingular) && np > 0 {
            let t_star = out.t_reached;
            let ys = out.y_final[..d].to_vec();
            let mut f = vec![0.0; d];
            aug.sys.rhs(t_star, &ys, &mut f);
            let q: [f64; N] = std::array::from_fn(|i| ys[i]);
            let model = aug.sys.model_mut();
            let m = model.mass_matrix(&q);
            let dm = model.mass_matrix_derivative(&q);
            let md = nalgebra::DMatrix::from_fn(N, N, |a, b| m[(a, b)]);
            let det = md.determinant();
            let minv = md.try_inverse().ok_or_else(|| {
                ControlError::Failed(format!("M(q) not invertible at the stop t = {t_star}"))
            })?;
            let grad: Vec<f64> = (0..N)
                .map(|k| {
                    let dk = nalgebra::DMatrix::from_fn(N, N, |a, b| dm[k][(a, b)]);
                    det * (&minv * dk).trace()
                })
                .collect();
            let gf: f64 = (0..N).map(|k| grad[k] * f[k]).sum();
            let mut dts = vec![0.0; np];
            for j in 0..np {
                let gs: f64 = (0..N).map(|k| grad[k] * ev.s_final[k * np + j]).sum();
                dts[j] = -gs / gf;
            }
            for i in 0..d {
                for j in 0..np {
                    ev.s_final[i * np + j] += f[i] * dts[j];
                }
            }
            ev.dt_stop_dp = Some(dts);
        }
        for (k, &t) in times.iter().enumerate() {
            match out.samples.get(k) {
                Some(Some(ya)) => {
                    ev.y.extend_from_slice(&ya[..d]);
                    for i in 0..d {
                        for j in 0..np {
                            ev.s.push(ya[d + j * d + i]);
                        }
                    }
                }
                _ if ev.ok() && t >= out.t_reached => {
                    let yf = ev.y_final.clone();
                    ev.y.extend_from_slice(&yf);
                    let sf = ev.s_final.clone();
                    ev.s.extend_from_slice(&sf);
                }
                _ => {
                    ev.y.extend(std::iter::repeat_n(f64::NAN, d));
                    ev.s.extend(std::iter::repeat_n(f64::NAN, d * np));
                }
            }
        }
        Ok(ev)
    }
}

/// The augmented system y, S_0, ..., S_{P-1} (S_j contiguous, D entries each).
struct Augmented<A: ThirdOrderAnsatz<N>, const N: usize> {
    sys: RomSystem<A, N>,
    jac: RomJacobian<N>,
    jm: JacobianMatrix,
    w: Vec<[f64; 4]>,
    dwdp: Vec<InputDerivative>,
    jd: Vec<f64>,
    controls: Controls,
    np: usize,
    pscale: Vec<f64>,
    /// Whether every component enters the error norm (else the state's D only).
    all_controlled: bool,
    /// The latest time at which the inputs are evaluated (see [`Augmented::set_window`]).
    input_hi: f64,
}

impl<A: ThirdOrderAnsatz<N>, const N: usize> Augmented<A, N> {
    /// Evaluates the activation and the inputs' parameter derivatives at t clamped to at most
    /// `hi` (bend-rom's activation window): on an interval [b_k, b_{k+1}] between two pwl
    /// knots the driver sets hi = prev_float(b_{k+1}), so the stages at the step that lands
    /// on b_{k+1} see this interval's alpha', beta' and their derivatives, not the next one's.
    fn set_window(&mut self, hi: f64) {
        self.sys.set_activation_window(f64::NEG_INFINITY, hi);
        self.input_hi = hi;
    }
}

impl<A: ThirdOrderAnsatz<N>, const N: usize> OdeSystem for Augmented<A, N> {
    fn dim(&self) -> usize {
        RomSystem::<A, N>::DIM * (1 + self.np)
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let d = RomSystem::<A, N>::DIM;
        if self.np == 0 {
            self.sys.rhs(t, &y[..d], &mut dy[..d]);
            return;
        }
        // f and its Jacobian from one fused evaluation.
        let ok = self
            .jac
            .rhs_state_and_inputs(
                &mut self.sys,
                t,
                &y[..d],
                &mut dy[..d],
                &mut self.jm,
                Some(&mut self.w),
            )
            .is_ok()
            && dy[..d].iter().all(|v| v.is_finite());
        if !ok {
            dy.iter_mut().for_each(|v| *v = f64::NAN);
            return;
        }
        for i in 0..d {
            for k in 0..d {
                self.jd[i * d + k] = self.jm.get(i, k);
            }
        }
        self.controls
            .input_derivative(t.min(self.input_hi), &mut self.dwdp);
        for j in 0..self.np {
            let s = &y[d + j * d..d + (j + 1) * d];
            let wj = self.dwdp[j];
            let out = &mut dy[d + j * d..d + (j + 1) * d];
            for i in 0..d {
                let row = &self.jd[i * d..(i + 1) * d];
                let mut acc = 0.0;
                for k in 0..d {
                    acc += row[k] * s[k];
                }
                let wi = &self.w[i];
                acc += wi[0] * wj[0] + wi[1] * wj[1] + wi[2] * wj[2] + wi[3] * wj[3];
                out[i] = acc;
            }
        }
    }

    fn n_events(&self) -> usize {
        1
    }

    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        let d = RomSystem::<A, N>::DIM;
        self.sys.events(t, &y[..d], g);
    }

    fn abs_tol_scale(&self, i: usize) -> f64 {
        let d = RomSystem::<A, N>::DIM;
        if i < d {
            self.sys.abs_tol_scale(i)
        } else {
            let j = (i - d) / d;
            self.sys.abs_tol_scale((i - d) % d) / self.pscale[j]
        }
    }

    fn error_components(&self) -> usize {
        if self.all_controlled {
            self.dim()
        } else {
            RomSystem::<A, N>::DIM
        }
    }

    fn interrupted(&self) -> bool {
        self.sys.interrupted()
    }
}

enum End {
    Completed,
    Event,
    Failed(OdeStop),
}

struct Driven {
    stop: End,
    t_reached: f64,
    y_final: Vec<f64>,
    samples: Vec<Option<Vec<f64>>>,
    steps: usize,
    rhs_evals: usize,
}

/// Steps `sys` from 0 to t_end with breakpoints `stops` (sorted, inside (0, t_end)),
/// sampling the dense output at `times`. Each interval [b_k, b_{k+1}] is integrated by a
/// solver of its own (`make(h_init, step budget left)`) that stops on b_{k+1}, with the inputs
/// evaluated at most at prev_float(b_{k+1}) ([`Augmented::set_window`]); the next interval
/// starts afresh at b_{k+1}, its first stage at the right-hand limit (`last_hi`: the window's
/// end on the last interval, prev_float(t_end) when a knot falls on t_end). One solver with
/// `add_tstops` would land on the knots too, but its stages at c = 1 of the step that ends on
/// a knot would see the next segment's alpha', beta' (the muscle-work rate jumps there): an
/// error of O(h) in W_m and in its sensitivities (measured: 5e-4 of the muscle-work gradient
/// on a pwl control, docs/control.md).
fn drive<M: SolverMethod, A: ThirdOrderAnsatz<N>, const N: usize>(
    make: &dyn Fn(Option<f64>, usize) -> Result<M>,
    max_steps: usize,
    sys: &mut Augmented<A, N>,
    y0: &[f64],
    stops: &[f64],
    last_hi: f64,
    times: &[f64],
    t_end: f64,
) -> Result<Driven> {
    let n = y0.len();
    let mut samples: Vec<Option<Vec<f64>>> = vec![None; times.len()];
    let mut next = 0;
    while next < times.len() && times[next] <= 0.0 {
        samples[next] = Some(y0.to_vec());
        next += 1;
    }
    let mut buf = vec![0.0; n];
    let mut ends: Vec<f64> = stops.to_vec();
    ends.push(t_end);
    let (mut t0, mut y) = (0.0, y0.to_vec());
    let (mut steps, mut rejected, mut rhs_evals) = (0usize, 0usize, 0usize);
    let mut h_next = None;
    for (k, &b) in ends.iter().enumerate() {
        let last = k + 1 == ends.len();
        sys.set_window(if last { last_hi } else { b.next_down() });
        let budget = max_steps.saturating_sub(steps + rejected);
        if budget == 0 {
            return Ok(Driven {
                stop: End::Failed(OdeStop::MaxSteps),
                t_reached: t0,
                y_final: y,
                samples,
                steps,
                rhs_evals,
            });
        }
        let mut solver = make(h_next, budget)?.solver(&mut *sys, t0, &y)?;
        solver.set_stop_time(b)?;
        let stop = loop {
            let outcome = solver.step();
            let (t_hi, end) = match outcome {
                StepOutcome::Stepped { t }
                | StepOutcome::Breakpoint { t }
                | StepOutcome::StopTime { t } => (t, None),
                StepOutcome::Event(ev) if ev.terminal => (ev.t, Some(End::Event)),
                StepOutcome::Failed(s) => break Some(End::Failed(s)),
                // Non-terminal events (the det M event is terminal) and future kinds.
                _ => continue,
            };
            while next < times.len() && times[next] <= t_hi {
                solver.interpolate(times[next], &mut buf)?;
                samples[next] = Some(buf.clone());
                next += 1;
            }
            if end.is_some() {
                break end;
            }
            if matches!(outcome, StepOutcome::StopTime { .. }) {
                break None;
            }
        };
        let stats = solver.stats();
        steps += stats.steps;
        rejected += stats.rejected;
        rhs_evals += stats.rhs_evals;
        h_next = Some(solver.step_size());
        t0 = solver.t();
        y.copy_from_slice(solver.state());
        if let Some(stop) = stop {
            return Ok(Driven {
                stop,
                t_reached: t0,
                y_final: y,
                samples,
                steps,
                rhs_evals,
            });
        }
    }
    // Every interval reached its end: t_end.
    Ok(Driven {
        stop: End::Completed,
        t_reached: t0,
        y_final: y,
        samples,
        steps,
        rhs_evals,
    })
}
