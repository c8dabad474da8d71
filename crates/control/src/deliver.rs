//! Deliver: carry the bend to a target position by a final time, keeping it sharp, at the
//! least muscle effort.
//!
//! **The problem.** Over the run [0, t_f] (the control horizon is t_f: pwl knots uniform over
//! it), with the ROM's bend position mu(t) [m] and sharpness eps(t) [1/m]:
//!
//! ```text
//! min_p  E(p) = int_0^{t_f} int_0^{L0} u(s, t; p)^2 ds dt          [m s]
//! s.t.   mu(t_f; p) >= s_target                                     (terminal)
//!        eps(t_k; p) >= eps_min,  t_k = k dt_out, k = 0..n, t_n = t_f (path, every output sample)
//!        p in the family's feasible set                             (bounds, by projection)
//! ```
//!
//! u = beta / (1 + exp(a (s - alpha))) is the paper's activation (dimensionless), so E is the
//! integral of u^2 over the arm and the run. The terminal constraint is an inequality ("by
//! t_f": the bend may be beyond s_target); carrying the bend further costs effort (a faster
//! or stronger wave), so at the optimum it is active and its multiplier is reported. A run
//! that ends at det M before t_f holds its stop state at the later samples (see
//! [`crate::sensitivity`]), so the constraints stay continuous in p.
//!
//! **Effort, exactly.** The inner integral has the closed form
//!
//! ```text
//! G(alpha) = int_0^{L0} ds / (1 + e^{a (s - alpha)})^2 = (1/a) [F(a (L0 - alpha)) - F(-a alpha)],
//! F(x) = x - ln(1 + e^x) + 1 / (1 + e^x),      F'(x) = 1 / (1 + e^x)^2,
//! G'(alpha) = F'(-a alpha) - F'(a (L0 - alpha)),
//! ```
//!
//! so E = int_0^{t_f} beta(t)^2 G(alpha(t)) dt needs no ODE; the time integral is a composite
//! Gauss-Legendre rule (order 8, at least [`EFFORT_PANELS`] panels over [0, t_f], panel edges
//! on the pwl knots, where the integrand has kinks), and the gradient is that rule applied to
//! dE/dp_j = int [2 beta G dbeta/dp_j + beta^2 G' dalpha/dp_j] dt with the family's
//! [`Controls::input_derivative`] — the exact derivative of the computed E.
//!
//! **Scaled problem** (both methods): f = E / E_ref, c <= 0 as below, in the optimiser's
//! variables z (for pwl: alpha's first knot and its increments, then beta's knots) scaled by
//! their sizes s_j. The feasible set is a box and, for pwl, one half-space (the front's end
//! A_{K-1} <= alpha_max; [`FeasibleSet`]).
//!
//! **Method 1 (the default): SQP** ([`DeliverMethod::Sqp`]). At the current point z (one
//! sensitivity run: f, c, grad f, the Jacobian J of all n + 1 constraints), the quadratic
//! program over the scaled step d of the free variables
//!
//! ```text
//! min_d 1/2 d^T B d + g^T d   s.t.   c + J d <= 0,   z + S d in the feasible set
//! ```
//!
//! is solved by an interior-point method ([`crate::qp`]); its multipliers lambda (those below
//! 1e-7 (1 + max lambda) set to zero) are the iteration's Lagrange multipliers. When the
//! linearised constraints have no common point the QP is solved in elastic mode (c_i + J_i d
//! <= t_i, t_i >= 0 priced at gamma = 1e4 each: the least weighted violation, an exact penalty
//! for multipliers below gamma). The step is accepted by an Armijo search on the
//! l1 merit function phi = f + nu sum_i max(0, c_i), nu = max(nu, 1.5 max lambda + 1e-3)
//! (never decreasing), along z + tau S d with tau halved from 1 (at most 30 times); when the
//! full step is rejected, one second-order correction (the QP again with c(z + S d) - J d in
//! place of c, against the Maratos effect) is tried first. B starts as the effort's Hessian
//! (differences of the exact effort gradient, no ROM run) with its eigenvalues floored at
//! 1e-4 of the largest, and is updated by damped BFGS (Powell: y replaced by theta y +
//! (1 - theta) B s when s.y < 0.2 s.B s) with the Lagrangian gradients grad f + J^T lambda at
//! the two points. Trial points are plain runs, an accepted point gets one sensitivity run;
//! a failed search refines the runs' tolerance as below. The KKT test is made at every point
//! with the QP's multipliers, so `converged` means the same as for method 2.
//!
//! **Method 2: augmented Lagrangian** ([`DeliverMethod::AugmentedLagrangian`];
//! Powell-Hestenes-Rockafellar for inequalities), on the scaled quantities f = E / E_ref (E_ref the start's effort, or L0 t_f if that is zero), c_0 = (s_target - mu(t_f)) / L0,
//! c_k = (eps_min - eps(t_k)) / eps_ref (eps_ref = eps_min, or eps(0) when eps_min = 0),
//! c <= 0:
//!
//! ```text
//! L_A(z; lambda, rho) = f(z) + 1/(2 rho) sum_i [max(0, lambda_i + rho c_i(z))^2 - lambda_i^2]
//! grad L_A = grad f + sum_i max(0, lambda_i + rho c_i) grad c_i
//! ```
//!
//! Each outer iteration minimises L_A over the feasible set by a projected BFGS method (the
//! inner solver, below) to a tolerance omega_j = max(kkt_tol, 10^-(j+1)), then updates
//! lambda_i <- max(0, lambda_i + rho c_i), and multiplies rho by 10 (up to 1e8) when the
//! progress measure V = max_i |max(c_i, -lambda_i / rho)| (feasibility and complementarity
//! together) did not fall below a tenth of its previous value. The gradients of f are the
//! closed form above, those of c the forward sensitivities (one augmented run gives all
//! n + 1 constraint gradients), mapped to the optimiser's variables z by
//! [`Controls::grad_p_to_z`].
//!
//! **Inner solver** (projected quasi-Newton): in the variables scaled by their sizes s_j,
//! the free variables (not at a bound the gradient pushes against) take the step
//! B_ff d_f = -g_f of a BFGS Hessian B (started from the structured model
//! S hess f S + rho S J_A^T J_A S — hess f by differences of the exact effort gradient, J_A
//! the constraints with lambda + rho c > 0 — with its eigenvalues floored at 1e-8 of the
//! largest; carried over the outer iterations, a larger rho adding its share of the
//! Gauss-Newton term; the update is skipped unless s.y > 1e-10 |s| |y|; steepest descent of
//! scaled length 0.1 when B_ff is not positive definite or d not a descent direction),
//! the trial points P(z + tau d) are projected onto the feasible set ([`FeasibleSet::project`]:
//! every trial point is feasible) and tau is halved from 1 until the Armijo condition
//! L_A(trial) <= L_A(z) + 1e-4 grad L_A . (trial - z) holds (at most 30 halvings; a failed
//! BFGS search is retried once along steepest descent). Trial points are plain runs; an
//! accepted point gets one sensitivity run. When both searches fail, the runs' tolerance is
//! tightened by 100 (rtol and atol, down to 1e-12; [`DeliverResult::final_rtol`]) and the
//! iteration is retried from the same point: an objective from adaptive runs is noisy at
//! about rtol, which a line search at a large rho cannot see through near the optimum.
//!
//! **Convergence test** (what `converged = true` means), with lambda^+ = max(0, lambda +
//! rho c) the updated multipliers (SQP: the QP's multipliers at the point): the scaled projected gradient of the Lagrangian
//! max_j |z_j - P(z - s^2 (grad f + sum_i lambda^+_i grad c_i))_j| / s_j <= `kkt_tol`
//! (default 1e-4), the largest violation max_i max(0, c_i) <= `feas_tol` (default 1e-4: 0.02 mm
//! of mu on a 0.2 m arm, 0.006 1/m of eps at eps_min = 57 1/m), and the complementarity
//! max_i lambda^+_i |c_i| <= `feas_tol`. Otherwise the run ends at `max_outer` outer or
//! `max_iter` inner iterations in all (or a failed line search) with `converged = false` and
//! the best iterate: the least effort among the points within `feas_tol`, else the least
//! violation.

use crate::error::{ControlError, Result};
use crate::family::{Controls, Family, FeasibleSet, Limits};
use crate::optim::{projected_gradient, IterationRecord};
use crate::qp::{self, QpFailure};
use crate::sensitivity::{Integration, RomProblem};
use bend_rom::ThirdOrderAnsatz;
use nalgebra::{DMatrix, DVector};
use rod_core::quadrature::GaussLegendre;
use std::time::Instant;

/// Fewest panels of the effort's time rule over [0, t_f] (order 8 each).
pub const EFFORT_PANELS: usize = 64;

/// Gauss-Legendre nodes per panel of the effort's time rule.
pub const EFFORT_ORDER: usize = 8;

/// A delivery: the bend at s_target [m] by t_final [s], eps >= eps_min [1/m] at every output
/// sample of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivery {
    /// Target bend position s_target [m], 0 < s_target <= L0.
    pub s_target: f64,
    /// Final time t_f [s] > 0 (the run's horizon).
    pub t_final: f64,
    /// Smallest admissible sharpness eps_min [1/m] >= 0 (the paper's eps_bend = 57 1/m).
    pub eps_min: f64,
}

impl Delivery {
    /// A validated delivery on an arm of length `length` [m] whose initial sharpness is
    /// `eps0` [1/m]: 0 < s_target <= length, t_final finite > 0, 0 <= eps_min <= eps0 (eps(0)
    /// = eps0 is fixed, so a larger eps_min fails the path constraint at t = 0 whatever the
    /// control). Errors name the field and the value.
    pub fn new(s_target: f64, t_final: f64, eps_min: f64, length: f64, eps0: f64) -> Result<Self> {
        if !(s_target.is_finite() && s_target > 0.0 && s_target <= length) {
            return Err(ControlError::bad(
                "s_target",
                format!("must lie in (0, L0 = {length}] m, got {s_target}"),
            ));
        }
        if !(t_final.is_finite() && t_final > 0.0) {
            return Err(ControlError::bad(
                "t_final",
                format!("must be finite and > 0 s, got {t_final}"),
            ));
        }
        if !(eps_min.is_finite() && eps_min >= 0.0) {
            return Err(ControlError::bad(
                "eps_min",
                format!("must be finite and >= 0 1/m, got {eps_min}"),
            ));
        }
        if eps_min > eps0 {
            return Err(ControlError::bad(
                "eps_min",
                format!(
                    "{eps_min} 1/m is above the initial sharpness eps(0) = {eps0} 1/m: the path \
                     constraint fails at t = 0 whatever the control"
                ),
            ));
        }
        Ok(Self {
            s_target,
            t_final,
            eps_min,
        })
    }

    /// Whether a run with final position `mu_final` [m] and smallest sharpness `eps_min` [1/m]
    /// over its samples meets the delivery, to `tol` (scaled as the constraints: by L0 =
    /// `length` and by eps_min).
    pub fn met(&self, mu_final: f64, eps_min: f64, length: f64, tol: f64) -> bool {
        let e_ref = if self.eps_min > 0.0 {
            self.eps_min
        } else {
            1.0
        };
        (self.s_target - mu_final) / length <= tol && (self.eps_min - eps_min) / e_ref <= tol
    }
}

/// The sample times of the path constraint: k dt for k dt < t_final, then t_final.
pub fn sample_times(t_final: f64, dt: f64) -> Vec<f64> {
    let n = (t_final / dt * (1.0 - 1e-12)).floor() as usize;
    let mut t: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    t.retain(|&x| x < t_final * (1.0 - 1e-12));
    t.push(t_final);
    t
}

/// F(x) = x - ln(1 + e^x) + 1 / (1 + e^x), without overflow.
fn f_int(x: f64) -> f64 {
    // x - ln(1 + e^x) = -ln(1 + e^-x).
    let sp = if x > 0.0 {
        (-x).exp().ln_1p()
    } else {
        -x + x.exp().ln_1p()
    };
    -sp + logistic_neg(x)
}

/// 1 / (1 + e^x), without overflow.
fn logistic_neg(x: f64) -> f64 {
    if x > 0.0 {
        let e = (-x).exp();
        e / (1.0 + e)
    } else {
        1.0 / (1.0 + x.exp())
    }
}

/// G(alpha) = int_0^L ds / (1 + e^{a (s - alpha)})^2 [m] and G'(alpha) [-] (module docs; a = 0
/// gives L / 4 and 0).
pub fn arm_integral(alpha: f64, length: f64, steepness: f64) -> (f64, f64) {
    let a = steepness;
    if a * length < 1e-8 {
        return (0.25 * length, 0.0);
    }
    let g = (f_int(a * (length - alpha)) - f_int(-a * alpha)) / a;
    let dg = logistic_neg(-a * alpha).powi(2) - logistic_neg(a * (length - alpha)).powi(2);
    (g, dg)
}

/// The panel edges of the effort's rule over [0, t_final]: the pwl knots inside, each segment
/// cut into panels of at most t_final / [`EFFORT_PANELS`].
fn effort_edges(c: &Controls, t_final: f64) -> Vec<f64> {
    let mut cuts = vec![0.0];
    for b in c.breakpoints() {
        if b > 0.0 && b < t_final {
            cuts.push(b);
        }
    }
    cuts.push(t_final);
    let hmax = t_final / EFFORT_PANELS as f64;
    let mut edges = vec![0.0];
    for w in cuts.windows(2) {
        let m = ((w[1] - w[0]) / hmax).ceil().max(1.0) as usize;
        for i in 1..=m {
            edges.push(w[0] + (w[1] - w[0]) * i as f64 / m as f64);
        }
    }
    edges
}

/// The effort E = int_0^{t_f} int_0^{L0} u^2 ds dt [m s] of control `c` and its gradient
/// dE/dp [m s per unit of each parameter] (module docs: closed form in s, Gauss-Legendre in t).
pub fn effort(c: &Controls, t_final: f64, length: f64) -> Result<(f64, Vec<f64>)> {
    c.validate()?;
    if !(t_final.is_finite() && t_final > 0.0) {
        return Err(ControlError::bad(
            "t_final",
            format!("must be finite and > 0 s, got {t_final}"),
        ));
    }
    let gl = GaussLegendre::new(EFFORT_ORDER);
    let np = c.family.n_params();
    let mut d = vec![[0.0; 4]; np];
    let mut e = 0.0;
    let mut grad = vec![0.0; np];
    let wave = c.wave()?;
    for w in effort_edges(c, t_final).windows(2) {
        let (a, b) = (w[0], w[1]);
        let half = 0.5 * (b - a);
        for (x, wt) in gl.nodes().iter().zip(gl.weights()) {
            let t = a + half * (1.0 + x);
            let alpha = wave.alpha.eval(t);
            let beta = wave.beta.eval(t);
            let (g, dg) = arm_integral(alpha, length, c.steepness);
            let q = half * wt;
            e += q * beta * beta * g;
            c.input_derivative(t, &mut d);
            for (gj, dj) in grad.iter_mut().zip(&d) {
                *gj += q * (2.0 * beta * g * dj[2] + beta * beta * dg * dj[0]);
            }
        }
    }
    Ok((e, grad))
}

/// The optimisation method of [`deliver`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeliverMethod {
    /// Sequential quadratic programming: one QP over every constraint's linearisation per
    /// iteration ([`crate::qp`]), damped BFGS of the Lagrangian, l1 merit line search.
    #[default]
    Sqp,
    /// Augmented Lagrangian with a projected-BFGS inner solver.
    AugmentedLagrangian,
}

impl DeliverMethod {
    /// The ids of the methods, as the CLI's `--method` and `summary.json` spell them.
    pub const IDS: [&'static str; 2] = ["sqp", "al"];

    /// The method's id: `sqp` or `al`.
    pub fn id(self) -> &'static str {
        match self {
            Self::Sqp => "sqp",
            Self::AugmentedLagrangian => "al",
        }
    }

    /// The method of an id of [`DeliverMethod::IDS`]; an unknown id is
    /// [`ControlError::BadInput`] naming `method`.
    pub fn from_id(id: &str) -> Result<Self> {
        match id {
            "sqp" => Ok(Self::Sqp),
            "al" => Ok(Self::AugmentedLagrangian),
            _ => Err(ControlError::bad(
                "method",
                format!("unknown method `{id}` (sqp, al)"),
            )),
        }
    }
}

/// Options of [`deliver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeliverOptions {
    /// The optimisation method.
    pub method: DeliverMethod,
    /// Integrator of the ROM runs.
    pub integration: Integration,
    /// Bounds of the controls (`horizon` = t_final).
    pub limits: Limits,
    /// Output interval dt_out [s] of the path constraint's samples.
    pub sample_interval: f64,
    /// Largest number of outer (multiplier) iterations.
    pub max_outer: usize,
    /// Largest number of inner iterations in all (each one sensitivity run).
    pub max_iter: usize,
    /// Tolerance of the scaled projected gradient of the Lagrangian.
    pub kkt_tol: f64,
    /// Tolerance of the scaled constraint violation and complementarity.
    pub feas_tol: f64,
    /// Initial penalty rho_0 (dimensionless).
    pub rho0: f64,
    /// Whether the path constraint includes the sample at t = 0 (true). False for a window
    /// that starts from a given state ([`crate::mpc::mpc_deliver`]): eps(0) is the state's,
    /// not a function of the controls, so it is neither constrained nor checked.
    pub path_at_start: bool,
}

impl DeliverOptions {
    /// Defaults for an arm of length `length` [m] delivering by `t_final` [s] with samples every
    /// `sample_interval` [s]: the SQP method, [`Integration::at`]`(1e-8)` (dopri5, the state's steps),
    /// interface.md's bounds, 12 outer and 200 inner iterations, kkt_tol = feas_tol = 1e-4,
    /// rho_0 = 100.
    pub fn defaults(length: f64, t_final: f64, sample_interval: f64) -> Self {
        Self {
            method: DeliverMethod::Sqp,
            integration: Integration::at(1e-8),
            limits: Limits::defaults(length, t_final),
            sample_interval,
            max_outer: 12,
            max_iter: 200,
            kkt_tol: 1e-4,
            feas_tol: 1e-4,
            rho0: 100.0,
            path_at_start: true,
        }
    }

    fn validate(&self, t_final: f64) -> Result<()> {
        self.limits.validate()?;
        if (self.limits.horizon - t_final).abs() > 1e-12 * t_final {
            return Err(ControlError::bad(
                "horizon",
                format!(
                    "the control horizon {} s must be t_final = {t_final} s",
                    self.limits.horizon
                ),
            ));
        }
        for (f, v) in [
            ("sample_interval", self.sample_interval),
            ("kkt_tol", self.kkt_tol),
            ("feas_tol", self.feas_tol),
            ("rho0", self.rho0),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ControlError::bad(
                    f,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if t_final / self.sample_interval > 1e6 {
            return Err(ControlError::bad(
                "sample_interval",
                format!(
                    "{} s gives more than 1e6 path samples over {t_final} s",
                    self.sample_interval
                ),
            ));
        }
        Ok(())
    }
}

/// The result of [`deliver`].
#[derive(Debug, Clone)]
pub struct DeliverResult {
    /// The method that produced it.
    pub method: DeliverMethod,
    /// The best controls found (the optimum when converged).
    pub controls: Controls,
    /// Their effort E [m s].
    pub effort: f64,
    /// The ROM's mu(t_f) [m] with them.
    pub mu_final: f64,
    /// The ROM's smallest eps over the samples [1/m].
    pub eps_min: f64,
    /// Largest scaled violation max_i max(0, c_i).
    pub violation: f64,
    /// Scaled projected gradient of the Lagrangian at the end.
    pub kkt: f64,
    /// max_i lambda_i |c_i|.
    pub complementarity: f64,
    /// Multiplier of the terminal constraint (scaled: d f / d (mu / L0)).
    pub terminal_multiplier: f64,
    /// Number of path samples whose multiplier is > 0 (the active part of the path).
    pub active_path_samples: usize,
    /// Number of path samples constrained (the output samples of [0, t_f], without t = 0
    /// when [`DeliverOptions::path_at_start`] is false).
    pub path_samples: usize,
    /// Whether the convergence test was met.
    pub converged: bool,
    /// `kkt` (converged), or `max outer iterations` (augmented Lagrangian), `max iterations`,
    /// `line search failed`, `QP failed` (SQP: a subproblem clarabel could not solve),
    /// `model failed at the start`.
    pub reason: String,
    /// Outer iterations done (augmented Lagrangian; 0 for SQP, which has none).
    pub outer_iterations: usize,
    /// Inner iterations done (rows of the history after the start).
    pub iterations: usize,
    /// Sensitivity runs (gradients).
    pub gradients: usize,
    /// Plain ROM runs (line-search trials).
    pub runs: usize,
    /// Every inner iteration: objective = effort [m s], gradient norm = the scaled projected
    /// gradient of the augmented Lagrangian, constraint violation = max_i max(0, c_i), step =
    /// scaled step length.
    pub history: Vec<IterationRecord>,
    /// Wall time [s].
    pub wall_seconds: f64,
    /// The relative tolerance of the runs at the end [-]: the options' rtol, or tighter
    /// where failed line searches refined it (by 100 each time, down to 1e-12).
    pub final_rtol: f64,
}

/// One evaluated point: f, c and, from a sensitivity run, their gradients in z.
#[derive(Clone)]
struct Point {
    z: Vec<f64>,
    f: f64,
    c: Vec<f64>,
    gf: Vec<f64>,
    /// Rows: constraints; columns: z.
    gc: Option<DMatrix<f64>>,
    mu_final: f64,
    eps_min: f64,
}

impl Point {
    fn violation(&self) -> f64 {
        self.c.iter().fold(0.0, |m, &v| m.max(v))
    }

    /// max_i lambda_i |c_i|.
    fn complementarity(&self, lam: &[f64]) -> f64 {
        self.c
            .iter()
            .zip(lam)
            .map(|(c, l)| l * c.abs())
            .fold(0.0, f64::max)
    }
}

/// The scaled problem around one delivery.
struct Problem<'a, A: ThirdOrderAnsatz<N> + Clone, const N: usize> {
    prob: &'a RomProblem<A, N>,
    d: Delivery,
    base: Controls,
    times: Vec<f64>,
    integ: Integration,
    length: f64,
    eps_ref: f64,
    e_ref: f64,
    gradients: usize,
    runs: usize,
}

/// Floor of the SQP's first Hessian model's eigenvalues, relative to the largest.
const SQP_HESSIAN_FLOOR: f64 = 1e-4;

/// Price gamma of a unit of scaled violation in the SQP's elastic QP (an exact penalty for
/// multipliers below it).
const SQP_ELASTIC_WEIGHT: f64 = 1e4;

/// Multipliers of the SQP's QP below this fraction of (1 + the largest) count as zero.
const SQP_MULTIPLIER_FLOOR: f64 = 1e-7;

/// The tightest tolerance a failed line search refines the runs to.
const MIN_REFINED_RTOL: f64 = 1e-12;

/// `integ` with rtol and atol 100 times tighter, not below [`MIN_REFINED_RTOL`] (a tolerance
/// already tighter is kept); None if rtol is already at or below the floor.
fn refined(integ: &Integration) -> Option<Integration> {
    let tighter = |tol: f64| {
        if tol > MIN_REFINED_RTOL {
            (tol * 1e-2).max(MIN_REFINED_RTOL)
        } else {
            tol
        }
    };
    (integ.rtol > MIN_REFINED_RTOL).then(|| Integration {
        rtol: tighter(integ.rtol),
        atol: tighter(integ.atol),
        ..*integ
    })
}

impl<A: ThirdOrderAnsatz<N> + Clone, const N: usize> Problem<'_, A, N> {
    /// Tightens the runs' tolerances ([`refined`]); false if rtol is already at the floor.
    fn refine(&mut self) -> bool {
        refined(&self.integ).map(|i| self.integ = i).is_some()
    }

    /// After a failed line search (both methods): the runs refined ([`Problem::refine`]) and
    /// `z` evaluated again, with gradients and plain; None if the tolerance is already at its
    /// floor or a run fails.
    fn refined_at(&mut self, z: &[f64]) -> Option<(Point, Point)> {
        if !self.refine() {
            return None;
        }
        Some((self.eval(z, true)?, self.eval(z, false)?))
    }

    fn eval(&mut self, z: &[f64], grad: bool) -> Option<Point> {
        let c = self.base.with_z(z);
        let ev = self
            .prob
            .run(&c, &self.times, self.d.t_final, grad, &self.integ)
            .ok()?;
        if grad {
            self.gradients += 1;
        } else {
            self.runs += 1;
        }
        if !ev.ok() {
            return None;
        }
        let (e, ge) = effort(&c, self.d.t_final, self.length).ok()?;
        let n = self.times.len();
        let mut cv = Vec::with_capacity(n + 1);
        let mu_final = ev.y_at(n - 1, 0);
        cv.push((self.d.s_target - mu_final) / self.length);
        let mut eps_min = f64::INFINITY;
        for k in 0..n {
            let e = ev.y_at(k, 1);
            eps_min = eps_min.min(e);
            cv.push((self.d.eps_min - e) / self.eps_ref);
        }
        if !(e.is_finite() && cv.iter().all(|v| v.is_finite())) {
            return None;
        }
        let gf = c.grad_p_to_z(&ge.iter().map(|v| v / self.e_ref).collect::<Vec<_>>());
        let gc = grad.then(|| {
            let nz = z.len();
            let mut m = DMatrix::<f64>::zeros(n + 1, nz);
            let row = |m: &mut DMatrix<f64>, r: usize, sp: &[f64], scale: f64| {
                let g = c.grad_p_to_z(&sp.iter().map(|v| v * scale).collect::<Vec<_>>());
                for (j, v) in g.iter().enumerate() {
                    m[(r, j)] = *v;
                }
            };
            row(&mut m, 0, ev.s_at(n - 1, 0), -1.0 / self.length);
            for k in 0..n {
                row(&mut m, k + 1, ev.s_at(k, 1), -1.0 / self.eps_ref);
            }
            m
        });
        if gc
            .as_ref()
            .is_some_and(|m| m.iter().any(|v| !v.is_finite()))
        {
            return None;
        }
        Some(Point {
            z: z.to_vec(),
            f: e / self.e_ref,
            c: cv,
            gf,
            gc,
            mu_final,
            eps_min,
        })
    }
}

impl<A: ThirdOrderAnsatz<N> + Clone, const N: usize> Problem<'_, A, N> {
    /// The structured model of L_A's Hessian in the scaled variables (the BFGS start),
    /// S hess f S + rho S J_A^T J_A S, with hess f by central differences of the exact effort
    /// gradient (no ROM run) and J_A the rows of the constraints with lambda + rho c > 0, its
    /// eigenvalues floored at 1e-8 of the largest.
    fn model_hessian(&self, p: &Point, lam: &[f64], rho: f64, scales: &[f64]) -> DMatrix<f64> {
        let n = p.z.len();
        let grad_f = |z: &[f64]| -> Option<Vec<f64>> {
            let c = self.base.with_z(z);
            let (_, g) = effort(&c, self.d.t_final, self.length).ok()?;
            Some(c.grad_p_to_z(&g))
        };
        let mut m = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            let h = 1e-5 * scales[j];
            let (mut zp, mut zm) = (p.z.clone(), p.z.clone());
            zp[j] += h;
            zm[j] -= h;
            if let (Some(a), Some(b)) = (grad_f(&zp), grad_f(&zm)) {
                for i in 0..n {
                    m[(i, j)] = (a[i] - b[i]) / (2.0 * h) / self.e_ref * scales[i] * scales[j];
                }
            }
        }
        let m = (&m + m.transpose()) * 0.5 + penalty_term(p, lam, rho, scales);
        floor_eigenvalues(m, 1e-8, 1e-300)
    }
}

/// The symmetric matrix `m` with its eigenvalues raised to at least max(`rel` x the largest
/// absolute eigenvalue, `abs`): positive definite, the same eigenvectors.
fn floor_eigenvalues(m: DMatrix<f64>, rel: f64, abs: f64) -> DMatrix<f64> {
    let eig = m.symmetric_eigen();
    let top = eig.eigenvalues.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let floor = (rel * top).max(abs);
    let ev = eig.eigenvalues.map(|v| v.max(floor));
    &eig.eigenvectors * DMatrix::from_diagonal(&ev) * eig.eigenvectors.transpose()
}

/// rho S J_A^T J_A S: the Gauss-Newton part of L_A's Hessian over the constraints with
/// lambda + rho c > 0, in the scaled variables.
fn penalty_term(p: &Point, lam: &[f64], rho: f64, scales: &[f64]) -> DMatrix<f64> {
    let n = p.z.len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    if let Some(gc) = &p.gc {
        for (i, (c, l)) in p.c.iter().zip(lam).enumerate() {
            if l + rho * c > 0.0 {
                let r: Vec<f64> = (0..n).map(|a| gc[(i, a)] * scales[a]).collect();
                for a in 0..n {
                    for b in 0..n {
                        m[(a, b)] += rho * r[a] * r[b];
                    }
                }
            }
        }
    }
    m
}

/// max(0, lambda + rho c), the updated multipliers.
fn shifted(p: &Point, lam: &[f64], rho: f64) -> Vec<f64> {
    p.c.iter()
        .zip(lam)
        .map(|(c, l)| (l + rho * c).max(0.0))
        .collect()
}

/// L_A(z; lambda, rho) (module docs).
pub fn augmented_lagrangian(f: f64, c: &[f64], lam: &[f64], rho: f64) -> f64 {
    f + c
        .iter()
        .zip(lam)
        .map(|(c, l)| ((l + rho * c).max(0.0).powi(2) - l * l) / (2.0 * rho))
        .sum::<f64>()
}

fn la_value(p: &Point, lam: &[f64], rho: f64) -> f64 {
    augmented_lagrangian(p.f, &p.c, lam, rho)
}

/// grad f + sum_i mult_i grad c_i (needs the gradients).
fn lagrangian_gradient(p: &Point, mult: &[f64]) -> Vec<f64> {
    let gc = p.gc.as_ref().expect("a point with gradients");
    let m = DVector::from_column_slice(mult);
    let g = gc.transpose() * m;
    p.gf.iter().zip(g.iter()).map(|(a, b)| a + b).collect()
}

/// Which point to keep: the least effort within `tol` of feasibility, else the least
/// violation.
fn better(a: &Point, b: &Point, tol: f64) -> bool {
    let (va, vb) = (a.violation(), b.violation());
    match (va <= tol, vb <= tol) {
        (true, true) => a.f < b.f,
        (true, false) => true,
        (false, true) => false,
        (false, false) => va < vb,
    }
}

/// The scales of the optimiser's variables: the parameters' sizes, and for pwl increments the
/// largest increment allowed (at least 1e-3 L0), as in [`crate::track`].
pub(crate) fn z_scales(c: &Controls, set: &FeasibleSet, length: f64, horizon: f64) -> Vec<f64> {
    let ps = c.param_scales(length, horizon);
    match &c.family {
        Family::Pwl { knots } => (0..ps.len())
            .map(|j| {
                if j > 0 && j < knots.len() {
                    set.upper[j].max(1e-3 * length)
                } else {
                    ps[j]
                }
            })
            .collect(),
        _ => ps,
    }
}

/// The bend delivery (module docs) from `initial` (projected onto the feasible set first);
/// `on_iter` sees every inner iteration (the CLI's progress line). Errors: bad options or
/// controls; a start point where the model cannot be run is a result with
/// `reason = "model failed at the start"`, not an error.
pub fn deliver<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    prob: &RomProblem<A, N>,
    delivery: &Delivery,
    initial: &Controls,
    opts: &DeliverOptions,
    on_iter: &mut dyn FnMut(&IterationRecord),
) -> Result<DeliverResult> {
    deliver_fixed(prob, delivery, initial, opts, &[], on_iter)
}

/// [`deliver`] with the parameters `fixed` = (index into the optimiser's variables z, value)
/// held at their values (as [`crate::track::TrackOptions::fixed`]; [`crate::mpc`] fixes a
/// window's first alpha and beta to the ones already applied).
pub fn deliver_fixed<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    prob: &RomProblem<A, N>,
    delivery: &Delivery,
    initial: &Controls,
    opts: &DeliverOptions,
    fixed: &[(usize, f64)],
    on_iter: &mut dyn FnMut(&IterationRecord),
) -> Result<DeliverResult> {
    let start = Instant::now();
    let length = prob.config().rod.length;
    // eps(0): the ansatz's second coordinate (the state's y_1, as the samples read it).
    let eps0 = prob.initial().0.get(1).copied().unwrap_or(f64::NAN);
    let d = Delivery::new(
        delivery.s_target,
        delivery.t_final,
        delivery.eps_min,
        length,
        if opts.path_at_start {
            eps0
        } else {
            f64::INFINITY
        },
    )?;
    opts.validate(d.t_final)?;
    initial.validate()?;
    let mut set = initial.feasible_set(&opts.limits);
    for &(j, v) in fixed {
        if j >= set.lower.len() || !v.is_finite() {
            return Err(ControlError::bad(
                "fixed",
                format!(
                    "variable {j} = {v}: not a finite value of one of the {} variables",
                    set.lower.len()
                ),
            ));
        }
        set.fix(j, v);
    }
    let scales = z_scales(initial, &set, length, d.t_final);
    let z0 = set.project(&initial.to_z());
    let mut pb = Problem {
        prob,
        d,
        base: initial.clone(),
        times: {
            let mut t = sample_times(d.t_final, opts.sample_interval);
            if !opts.path_at_start && t.len() > 1 {
                t.remove(0);
            }
            t
        },
        integ: opts.integration,
        length,
        eps_ref: 1.0,
        e_ref: 1.0,
        gradients: 0,
        runs: 0,
    };
    let nc = pb.times.len() + 1;
    // E_ref: the start's effort (so f(z0) = 1), or L0 t_f (u = 1 everywhere) if it is zero.
    let e0 = effort(&initial.with_z(&z0), d.t_final, length)?.0;
    pb.e_ref = if e0 > 1e-12 * length * d.t_final {
        e0
    } else {
        length * d.t_final
    };
    pb.eps_ref = if d.eps_min > 0.0 {
        d.eps_min
    } else {
        eps0.abs().max(1e-300)
    };
    let mut history = Vec::new();
    let finish = |pb: &Problem<A, N>,
                  best: Option<&Point>,
                  lam: &[f64],
                  kkt: f64,
                  converged: bool,
                  reason: &str,
                  outer: usize,
                  history: Vec<IterationRecord>| {
        let controls = initial.with_z(best.map_or(&z0, |p| &p.z));
        let (effort_v, _) = effort(&controls, d.t_final, length).unwrap_or((f64::NAN, vec![]));
        let (viol, compl) = best.map_or((f64::NAN, f64::NAN), |p| {
            (p.violation(), p.complementarity(lam))
        });
        DeliverResult {
            method: opts.method,
            controls,
            effort: effort_v,
            mu_final: best.map_or(f64::NAN, |p| p.mu_final),
            eps_min: best.map_or(f64::NAN, |p| p.eps_min),
            violation: viol,
            kkt,
            complementarity: compl,
            terminal_multiplier: lam.first().copied().unwrap_or(0.0),
            active_path_samples: lam.iter().skip(1).filter(|&&l| l > 0.0).count(),
            path_samples: pb.times.len(),
            converged,
            reason: reason.to_string(),
            outer_iterations: outer,
            iterations: history.len().saturating_sub(1),
            gradients: pb.gradients,
            runs: pb.runs,
            history,
            wall_seconds: start.elapsed().as_secs_f64(),
            final_rtol: pb.integ.rtol,
        }
    };
    let (Some(pt), Some(plain)) = (pb.eval(&z0, true), pb.eval(&z0, false)) else {
        let lam = vec![0.0; nc];
        return Ok(finish(
            &pb,
            None,
            &lam,
            f64::NAN,
            false,
            "model failed at the start",
            0,
            history,
        ));
    };
    let out = match opts.method {
        DeliverMethod::Sqp => sqp(
            &mut pb,
            &set,
            &scales,
            opts,
            pt,
            plain,
            on_iter,
            &mut history,
        ),
        DeliverMethod::AugmentedLagrangian => augmented(
            &mut pb,
            &set,
            &scales,
            opts,
            pt,
            plain,
            on_iter,
            &mut history,
        ),
    };
    Ok(finish(
        &pb,
        Some(&out.best),
        &out.lam,
        out.kkt,
        out.converged,
        &out.reason,
        out.outer,
        history,
    ))
}

/// Where an optimisation method ended.
struct Outcome {
    best: Point,
    lam: Vec<f64>,
    kkt: f64,
    converged: bool,
    reason: String,
    outer: usize,
}

/// The data of the SQP's QP at `pt` with constraint values `cv`, over the scaled steps of the
/// `free` variables: the gradient g_x = S g, rows G d <= h (the constraints' S J d <= -c, and
/// for a capped set with free capped variables the cap's sum_{j < m} s_j d_j <= cap -
/// sum_{j < m} z_j, clamped at 0), and the bounds (lower - z) / s <= d <= (upper - z) / s
/// (clamped to contain d = 0).
struct SqpRows {
    gx: DVector<f64>,
    g: DMatrix<f64>,
    h: DVector<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

fn sqp_rows(pt: &Point, cv: &[f64], set: &FeasibleSet, free: &[usize], scales: &[f64]) -> SqpRows {
    let (m, nf) = (cv.len(), free.len());
    let gc = pt.gc.as_ref().expect("a point with gradients");
    let gx = DVector::from_iterator(nf, free.iter().map(|&j| pt.gf[j] * scales[j]));
    let cap_row = set.sum_cap.filter(|&(mc, _)| free.iter().any(|&j| j < mc));
    let rows = m + usize::from(cap_row.is_some());
    let mut g = DMatrix::from_fn(rows, nf, |i, p| {
        if i < m {
            gc[(i, free[p])] * scales[free[p]]
        } else {
            0.0
        }
    });
    let mut h = DVector::from_iterator(rows, cv.iter().map(|c| -c).chain([0.0]).take(rows));
    if let Some((mc, cap)) = cap_row {
        for (p, &j) in free.iter().enumerate() {
            if j < mc {
                g[(m, p)] = scales[j];
            }
        }
        h[m] = (cap - pt.z[..mc].iter().sum::<f64>()).max(0.0);
    }
    let lo = free
        .iter()
        .map(|&j| ((set.lower[j] - pt.z[j]) / scales[j]).min(0.0))
        .collect();
    let hi = free
        .iter()
        .map(|&j| ((set.upper[j] - pt.z[j]) / scales[j]).max(0.0))
        .collect();
    SqpRows { gx, g, h, lo, hi }
}

/// The SQP's QP ([`sqp_rows`]) solved; when its constraints have no common point, in elastic
/// mode (l1): c_i + J_i d <= t_i, t_i >= 0 at the price gamma = [`SQP_ELASTIC_WEIGHT`] each,
/// an exact penalty for multipliers below gamma, so the step is the least weighted violation
/// when the linearisation cannot meet every constraint (e.g. an MPC window whose start state
/// already breaks the path constraint). Returns the step over the free variables and the
/// multipliers of the m constraints ([`multipliers`]); None if a QP fails otherwise.
fn solve_sqp_qp(b: &DMatrix<f64>, r: &SqpRows, m: usize) -> Option<(DVector<f64>, Vec<f64>)> {
    match qp::solve(b, &r.gx, &r.g, &r.h, &r.lo, &r.hi) {
        Ok(s) => Some((s.x, multipliers(&s.lambda, m))),
        Err(QpFailure::Infeasible) => {
            let (nf, rows) = (r.gx.len(), r.h.len());
            let ne = nf + m;
            let mut pe = DMatrix::zeros(ne, ne);
            pe.view_mut((0, 0), (nf, nf)).copy_from(b);
            let mut ge = DMatrix::zeros(rows, ne);
            ge.view_mut((0, 0), (rows, nf)).copy_from(&r.g);
            for i in 0..m {
                ge[(i, nf + i)] = -1.0;
            }
            let qe = DVector::from_iterator(
                ne,
                r.gx.iter()
                    .copied()
                    .chain(std::iter::repeat_n(SQP_ELASTIC_WEIGHT, m)),
            );
            let (mut loe, mut hie) = (r.lo.clone(), r.hi.clone());
            loe.extend(std::iter::repeat_n(0.0, m));
            hie.extend(std::iter::repeat_n(f64::INFINITY, m));
            let s = qp::solve(&pe, &qe, &ge, &r.h, &loe, &hie).ok()?;
            Some((s.x.rows(0, nf).into_owned(), multipliers(&s.lambda, m)))
        }
        Err(QpFailure::Other(_)) => None,
    }
}

/// (J S d)_i for every row i of the constraint Jacobian `gc` (columns: all variables), the
/// step d over the `free` variables in the scaled variables.
fn scaled_products(
    gc: &DMatrix<f64>,
    free: &[usize],
    scales: &[f64],
    dx: &DVector<f64>,
) -> Vec<f64> {
    (0..gc.nrows())
        .map(|i| {
            free.iter()
                .enumerate()
                .map(|(p, &j)| gc[(i, j)] * scales[j] * dx[p])
                .sum()
        })
        .collect()
}

/// The l1 merit's penalty: nu, raised to 1.5 max lambda + 1e-3 when that is larger (never
/// lowered).
fn merit_penalty(nu: f64, lam: &[f64]) -> f64 {
    let lmax = lam.iter().fold(0.0_f64, |a, &l| a.max(l));
    nu.max(1.5 * lmax + 1e-3)
}

/// The l1 merit's directional derivative along the QP step d: g.d - nu (sum max(0, c_i) -
/// sum max(0, c_i + (J d)_i)) (negative for a QP step that is not zero).
fn merit_slope(gd: f64, c: &[f64], jd: &[f64], nu: f64) -> f64 {
    let now: f64 = c.iter().map(|c| c.max(0.0)).sum();
    let lin: f64 = c.iter().zip(jd).map(|(c, j)| (c + j).max(0.0)).sum();
    gd - nu * (now - lin)
}

/// Armijo's sufficient decrease of the merit: phi(tau) <= phi(0) + 1e-4 tau slope.
fn armijo(phi: f64, phi0: f64, tau: f64, slope: f64) -> bool {
    phi <= phi0 + 1e-4 * tau * slope
}

/// One damped BFGS update (Powell) of the positive definite `b` with the step s and the
/// gradient change y: r = theta y + (1 - theta) B s, theta = 1 when s.y >= 0.2 s.B s, else
/// 0.8 s.B s / (s.B s - s.y) (so s.r = 0.2 s.B s > 0); B+ = B - B s s^T B / s.B s + r r^T / s.r,
/// symmetrised. B+ s = r (the secant condition) and B+ stays positive definite; `b` is
/// returned unchanged when s.B s <= 0 (s = 0).
fn damped_bfgs(b: &DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) -> DMatrix<f64> {
    let bs = b * s;
    let sbs = s.dot(&bs);
    if !(sbs > 0.0) {
        return b.clone();
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if !(sr > 0.0) {
        return b.clone();
    }
    let n = b - (&bs * bs.transpose()) / sbs + (&r * r.transpose()) / sr;
    (&n + n.transpose()) * 0.5
}

/// The QP's multipliers of the first m rows (the constraints), with those below
/// [`SQP_MULTIPLIER_FLOOR`] (1 + the largest) set to zero: an interior-point method leaves
/// every inactive constraint a multiplier of about its barrier parameter, not an exact zero.
fn multipliers(l: &DVector<f64>, m: usize) -> Vec<f64> {
    let top = l.rows(0, m).iter().fold(0.0_f64, |a, &v| a.max(v));
    let floor = SQP_MULTIPLIER_FLOOR * (1.0 + top);
    l.rows(0, m)
        .iter()
        .map(|&v| if v > floor { v } else { 0.0 })
        .collect()
}

/// l1 merit function f + nu sum_i max(0, c_i) of the SQP line search.
fn merit(p: &Point, nu: f64) -> f64 {
    p.f + nu * p.c.iter().map(|c| c.max(0.0)).sum::<f64>()
}

/// The SQP method (module docs): at each point the QP
/// min 1/2 d^T B d + g^T d s.t. c + J d <= 0 and the feasible set, over the scaled free
/// variables; its multipliers are the iteration's Lagrange multipliers.
fn sqp<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    pb: &mut Problem<'_, A, N>,
    set: &FeasibleSet,
    scales: &[f64],
    opts: &DeliverOptions,
    mut pt: Point,
    mut plain: Point,
    on_iter: &mut dyn FnMut(&IterationRecord),
    history: &mut Vec<IterationRecord>,
) -> Outcome {
    let n = pt.z.len();
    let m = pt.c.len();
    // The free variables (a fixed one has lower = upper) and the model Hessian over them in
    // the scaled variables x = z / s: hess f of the exact effort, eigenvalues floored.
    let free: Vec<usize> = (0..n).filter(|&j| set.upper[j] > set.lower[j]).collect();
    let nf = free.len();
    let full = pb.model_hessian(&pt, &vec![0.0; m], 0.0, scales);
    let mut b = floor_eigenvalues(
        DMatrix::from_fn(nf, nf, |p, q| full[(free[p], free[q])]),
        SQP_HESSIAN_FLOOR,
        1e-12,
    );
    let mut lam = vec![0.0; m];
    let mut nu = 1.0_f64;
    let mut best = pt.clone();
    let mut last_step = 0.0;
    let mut iters = 0usize;
    // The QP at a point, with the constraint values `cv` (c for the step, c(z + d) - J d for a
    // second-order correction): (dx over the free variables, multipliers of c).
    let qp_at = |pt: &Point, cv: &[f64], b: &DMatrix<f64>| {
        solve_sqp_qp(b, &sqp_rows(pt, cv, set, &free, scales), m)
    };
    let to_z = |pt: &Point, dx: &DVector<f64>, tau: f64| -> Vec<f64> {
        let mut z = pt.z.clone();
        for (p, &j) in free.iter().enumerate() {
            z[j] += tau * dx[p] * scales[j];
        }
        set.project(&z)
    };
    let (converged, reason, kkt) = loop {
        let Some((dx, lq)) = qp_at(&pt, &pt.c, &b) else {
            break (false, "QP failed", f64::NAN);
        };
        let gl = lagrangian_gradient(&pt, &lq);
        let kkt = projected_gradient(set, &pt.z, &gl, scales);
        let viol = pt.violation();
        let compl = pt.complementarity(&lq);
        let rec = IterationRecord {
            iteration: history.len(),
            objective: pt.f * pb.e_ref,
            gradient_norm: kkt,
            constraint_violation: viol,
            step: last_step,
        };
        on_iter(&rec);
        history.push(rec);
        if kkt <= opts.kkt_tol && viol <= opts.feas_tol && compl <= opts.feas_tol {
            lam = lq;
            best = pt.clone();
            break (true, "kkt", kkt);
        }
        if iters >= opts.max_iter {
            lam = lq;
            break (false, "max iterations", kkt);
        }
        iters += 1;
        // l1 merit: its penalty above every multiplier; D its directional derivative along d.
        nu = merit_penalty(nu, &lq);
        let gd: f64 = free
            .iter()
            .enumerate()
            .map(|(p, &j)| pt.gf[j] * scales[j] * dx[p])
            .sum();
        let gc = pt.gc.as_ref().expect("a point with gradients");
        let jd = scaled_products(gc, &free, scales, &dx);
        let dmerit = merit_slope(gd, &pt.c, &jd, nu);
        let phi0 = merit(&plain, nu);
        let mut accepted = None;
        let mut tau = 1.0;
        for k in 0..30 {
            let zt = to_z(&pt, &dx, tau);
            if let Some(tp) = pb.eval(&zt, false) {
                if armijo(merit(&tp, nu), phi0, tau, dmerit) {
                    accepted = Some((zt, tp));
                    break;
                }
                if k == 0 {
                    // Second-order correction (Maratos): the QP again with c(z + d) - J d.
                    let cs: Vec<f64> = tp.c.iter().zip(&jd).map(|(c, j)| c - j).collect();
                    if let Some((dc, _)) = qp_at(&pt, &cs, &b) {
                        let zc = to_z(&pt, &dc, 1.0);
                        if let Some(cp) = pb.eval(&zc, false) {
                            if armijo(merit(&cp, nu), phi0, 1.0, dmerit) {
                                accepted = Some((zc, cp));
                                break;
                            }
                        }
                    }
                }
            }
            tau *= 0.5;
        }
        let Some((zt, tp)) = accepted else {
            // As in the augmented-Lagrangian method: evaluate again at a tolerance 100 times
            // tighter and retry from the same point (the merit is noisy at about rtol).
            if let Some((np, npl)) = pb.refined_at(&pt.z) {
                pt = np;
                plain = npl;
                continue;
            }
            lam = lq;
            break (false, "line search failed", kkt);
        };
        let Some(np) = pb.eval(&zt, true) else {
            lam = lq;
            break (false, "line search failed", kkt);
        };
        // Damped BFGS (Powell) of the Lagrangian's Hessian with the QP's multipliers.
        let gn = lagrangian_gradient(&np, &lq);
        let sx = DVector::from_iterator(nf, free.iter().map(|&j| (np.z[j] - pt.z[j]) / scales[j]));
        let yx = DVector::from_iterator(nf, free.iter().map(|&j| (gn[j] - gl[j]) * scales[j]));
        b = damped_bfgs(&b, &sx, &yx);
        last_step = sx.norm();
        lam = lq;
        pt = np;
        plain = tp;
        if better(&pt, &best, opts.feas_tol) {
            best = pt.clone();
        }
    };
    Outcome {
        best,
        lam,
        kkt,
        converged,
        reason: reason.to_string(),
        outer: 0,
    }
}

/// The augmented-Lagrangian method of the module docs.
fn augmented<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    pb: &mut Problem<'_, A, N>,
    set: &FeasibleSet,
    scales: &[f64],
    opts: &DeliverOptions,
    mut pt: Point,
    mut plain: Point,
    on_iter: &mut dyn FnMut(&IterationRecord),
    history: &mut Vec<IterationRecord>,
) -> Outcome {
    let scales = scales.to_vec();
    let nc = pt.c.len();
    let mut lam = vec![0.0; nc];
    let mut rho = opts.rho0;
    let mut best = pt.clone();
    let mut prev_viol = f64::INFINITY;
    let mut last_step = 0.0;
    let mut iters = 0usize;
    let mut outer = 0usize;
    let mut kkt;
    let mut hess: Option<DMatrix<f64>> = None;
    let mut rho_of_hess = rho;
    let (converged, reason) = 'outer: loop {
        let omega = opts.kkt_tol.max(10f64.powi(-(outer as i32 + 1)));
        // Inner: projected BFGS on L_A(.; lam, rho), in scaled variables x = z / s.
        let n = pt.z.len();
        // The Hessian model: built at the start, then carried over the outer iterations
        // (BFGS keeps the learned curvature of the constraints; a larger rho adds its share of
        // the Gauss-Newton term).
        let bm = match hess.take() {
            None => pb.model_hessian(&pt, &lam, rho, &scales),
            Some(b) if rho > rho_of_hess => b + penalty_term(&pt, &lam, rho - rho_of_hess, &scales),
            Some(b) => b,
        };
        rho_of_hess = rho;
        let mut h = Some(bm);
        let mut g = lagrangian_gradient(&pt, &shifted(&pt, &lam, rho));
        let inner_end = loop {
            let pg = projected_gradient(set, &pt.z, &g, &scales);
            kkt = pg;
            let rec = IterationRecord {
                iteration: history.len(),
                objective: pt.f * pb.e_ref,
                gradient_norm: pg,
                constraint_violation: pt.violation(),
                step: last_step,
            };
            on_iter(&rec);
            history.push(rec);
            if pg <= omega {
                break None;
            }
            if iters >= opts.max_iter {
                break Some("max iterations");
            }
            iters += 1;
            let gx: Vec<f64> = g.iter().zip(&scales).map(|(g, s)| g * s).collect();
            let tol = |j: usize| 1e-12 * scales[j];
            let free: Vec<bool> = (0..n)
                .map(|j| {
                    let at_lo = pt.z[j] <= set.lower[j] + tol(j);
                    let at_hi = pt.z[j] >= set.upper[j] - tol(j);
                    !((at_lo && gx[j] > 0.0) || (at_hi && gx[j] < 0.0) || (at_lo && at_hi))
                })
                .collect();
            let gmax = gx.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
            let steepest: Vec<f64> = (0..n)
                .map(|j| if free[j] { -gx[j] * 0.1 / gmax } else { 0.0 })
                .collect();
            // Newton step of the model on the free variables: B_ff d_f = -g_f.
            let quasi = h.as_ref().and_then(|b| {
                let fi: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
                let bf = DMatrix::from_fn(fi.len(), fi.len(), |p, q| b[(fi[p], fi[q])]);
                let rhs = DVector::from_iterator(fi.len(), fi.iter().map(|&i| -gx[i]));
                let sol = bf.cholesky()?.solve(&rhs);
                let mut dx = vec![0.0; n];
                for (p, &i) in fi.iter().enumerate() {
                    dx[i] = sol[p];
                }
                Some(dx)
            });
            let la0 = la_value(&plain, &lam, rho);
            let mut accepted = None;
            let dirs: Vec<Vec<f64>> = match quasi {
                Some(q) if q.iter().zip(&gx).map(|(a, b)| a * b).sum::<f64>() < 0.0 => {
                    vec![q, steepest]
                }
                _ => vec![steepest],
            };
            'dirs: for dx in &dirs {
                let mut tau = 1.0;
                for _ in 0..30 {
                    let trial: Vec<f64> =
                        (0..n).map(|j| pt.z[j] + tau * dx[j] * scales[j]).collect();
                    let zt = set.project(&trial);
                    let gd: f64 = (0..n).map(|j| g[j] * (zt[j] - pt.z[j])).sum();
                    if gd < 0.0 {
                        if let Some(tp) = pb.eval(&zt, false) {
                            if la_value(&tp, &lam, rho) <= la0 + 1e-4 * gd {
                                accepted = Some((zt, tp));
                                break 'dirs;
                            }
                        }
                    }
                    tau *= 0.5;
                }
            }
            let Some((zt, tp)) = accepted else {
                // The objective of adaptive runs is noisy at about rtol (docs/control.md,
                // section 2), which a line search near the optimum, with a large rho, cannot
                // see through: evaluate again at a tolerance 100 times tighter (down to
                // MIN_REFINED_RTOL) and retry from the same point.
                if let Some((np, npl)) = pb.refined_at(&pt.z) {
                    g = lagrangian_gradient(&np, &shifted(&np, &lam, rho));
                    pt = np;
                    plain = npl;
                    continue;
                }
                break Some("line search failed");
            };
            let Some(np) = pb.eval(&zt, true) else {
                break Some("line search failed");
            };
            let gn = lagrangian_gradient(&np, &shifted(&np, &lam, rho));
            let sx: Vec<f64> = (0..n).map(|j| (np.z[j] - pt.z[j]) / scales[j]).collect();
            let yx: Vec<f64> = (0..n).map(|j| (gn[j] - g[j]) * scales[j]).collect();
            let sy: f64 = sx.iter().zip(&yx).map(|(a, b)| a * b).sum();
            let ns = sx.iter().map(|v| v * v).sum::<f64>().sqrt();
            let ny = yx.iter().map(|v| v * v).sum::<f64>().sqrt();
            if sy > 1e-10 * ns * ny {
                if let Some(b) = h.as_mut() {
                    // B+ = B - (B s)(B s)^T / (s^T B s) + y y^T / (y^T s).
                    let sv = DVector::from_column_slice(&sx);
                    let yv = DVector::from_column_slice(&yx);
                    let bs = &*b * &sv;
                    let sbs = sv.dot(&bs);
                    if sbs > 0.0 {
                        *b = &*b - (&bs * bs.transpose()) / sbs + (&yv * yv.transpose()) / sy;
                    }
                }
            }
            last_step = ns;
            pt = np;
            plain = tp;
            g = gn;
            if better(&pt, &best, opts.feas_tol) {
                best = pt.clone();
            }
        };
        hess = h;
        outer += 1;
        let mult = shifted(&pt, &lam, rho);
        let viol = pt.violation();
        let compl = pt.complementarity(&mult);
        if kkt <= opts.kkt_tol && viol <= opts.feas_tol && compl <= opts.feas_tol {
            best = pt.clone();
            lam = mult;
            break 'outer (true, "kkt".to_string());
        }
        if let Some(r) = inner_end {
            lam = mult;
            break (false, r.to_string());
        }
        if outer >= opts.max_outer {
            lam = mult;
            break (false, "max outer iterations".to_string());
        }
        // Progress of feasibility and complementarity, V = max_i |max(c_i, -lambda_i / rho)|
        // (lambda the multipliers before the update): rho grows by 10 when V did not halve.
        let v =
            pt.c.iter()
                .zip(&lam)
                .map(|(c, l)| c.max(-l / rho).abs())
                .fold(0.0, f64::max);
        if v > 0.1 * prev_viol {
            rho = (rho * 10.0).min(1e8);
        }
        prev_viol = v;
        lam = mult;
    };
    Outcome {
        best,
        lam,
        kkt,
        converged,
        reason,
        outer,
    }
}

/// The augmented Lagrangian L_A(z; lambda, rho) of a delivery at control `c` and its
/// gradient d L_A / dz in the optimiser's variables (module docs: f = E / `e_ref`, the
/// constraints scaled by L0 and by `eps_ref`; `lambda` has one entry for the terminal
/// constraint, then one per sample of [`sample_times`]). What [`deliver`] minimises; public
/// for the finite-difference tests. With `gradient = false` the gradient is empty. Errors: bad
/// input, a run that cannot be done or does not end normally.
#[allow(clippy::too_many_arguments)]
pub fn lagrangian_at<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    prob: &RomProblem<A, N>,
    delivery: &Delivery,
    c: &Controls,
    lambda: &[f64],
    rho: f64,
    e_ref: f64,
    eps_ref: f64,
    sample_interval: f64,
    integ: &Integration,
    gradient: bool,
) -> Result<(f64, Vec<f64>)> {
    let mut pb = Problem {
        prob,
        d: *delivery,
        base: c.clone(),
        times: sample_times(delivery.t_final, sample_interval),
        integ: *integ,
        length: prob.config().rod.length,
        eps_ref,
        e_ref,
        gradients: 0,
        runs: 0,
    };
    if lambda.len() != pb.times.len() + 1 {
        return Err(ControlError::bad(
            "lambda",
            format!(
                "need {} multipliers (terminal + samples), got {}",
                pb.times.len() + 1,
                lambda.len()
            ),
        ));
    }
    let p = pb
        .eval(&c.to_z(), gradient)
        .ok_or_else(|| ControlError::Failed("the ROM run failed".into()))?;
    let g = if gradient {
        lagrangian_gradient(&p, &shifted(&p, lambda, rho))
    } else {
        Vec::new()
    };
    Ok((la_value(&p, lambda, rho), g))
}

/// One cell of the constant-speed map (alpha = v0 t, beta = beta0, the control map's wave)
/// judged against a delivery.
#[derive(Debug, Clone, PartialEq)]
pub struct MapCell {
    /// v0 / L0 [1/s].
    pub v0_over_l0: f64,
    /// beta0 [-].
    pub beta0: f64,
    /// Effort E [m s] over [0, t_f].
    pub effort: f64,
    /// mu(t_f) [m] (NaN if the run failed).
    pub mu_final: f64,
    /// Smallest eps over the samples [1/m].
    pub eps_min: f64,
    /// Stop reason id of the ROM run.
    pub stop: String,
    /// Whether it meets the delivery (exactly: no tolerance).
    pub delivered: bool,
}

/// The control map's constant-speed waves alpha = v0 t, beta = beta0 (v0 = v0/L0 x L0, every
/// pair of the grids) run over [0, t_f] with samples every `sample_interval` [s], each
/// judged against `delivery` and costed by [`effort`].
pub fn constant_speed_map<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    prob: &RomProblem<A, N>,
    delivery: &Delivery,
    v0_over_l0: &[f64],
    beta0: &[f64],
    sample_interval: f64,
    integ: &Integration,
) -> Result<Vec<MapCell>> {
    let length = prob.config().rod.length;
    let times = sample_times(delivery.t_final, sample_interval);
    let mut out = Vec::with_capacity(v0_over_l0.len() * beta0.len());
    for &v in v0_over_l0 {
        for &b in beta0 {
            let c = Controls::new(Family::Constant, vec![0.0, v * length, b])?;
            let (e, _) = effort(&c, delivery.t_final, length)?;
            let ev = prob.run(&c, &times, delivery.t_final, false, integ)?;
            let n = times.len();
            let (mu, em) = if ev.ok() {
                (
                    ev.y_at(n - 1, 0),
                    (0..n).map(|k| ev.y_at(k, 1)).fold(f64::INFINITY, f64::min),
                )
            } else {
                (f64::NAN, f64::NAN)
            };
            out.push(MapCell {
                v0_over_l0: v,
                beta0: b,
                effort: e,
                mu_final: mu,
                eps_min: em,
                stop: ev.stop.id().to_string(),
                delivered: mu >= delivery.s_target && em >= delivery.eps_min,
            });
        }
    }
    Ok(out)
}

/// The cell of least effort among those that meet the delivery.
pub fn best_cell(cells: &[MapCell]) -> Option<&MapCell> {
    cells
        .iter()
        .filter(|c| c.delivered)
        .min_by(|a, b| a.effort.total_cmp(&b.effort))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_integral_matches_a_fine_rule_and_its_derivative() {
        let (l, a) = (0.2, 200.0);
        let gl = rod_core::quadrature::CompositeGauss::new(0.0, l, 400, 8).unwrap();
        for &alpha in &[-0.05, 0.0, 0.003, 0.05, 0.1, 0.199, 0.25, 2.0] {
            let fine: f64 = gl
                .nodes()
                .iter()
                .zip(gl.weights())
                .map(|(s, w)| w / (1.0 + (a * (s - alpha)).exp()).powi(2))
                .sum();
            let (g, dg) = arm_integral(alpha, l, a);
            assert!((g - fine).abs() < 1e-13, "alpha {alpha}: {g} vs {fine}");
            let h = 1e-6;
            let fd =
                (arm_integral(alpha + h, l, a).0 - arm_integral(alpha - h, l, a).0) / (2.0 * h);
            assert!((fd - dg).abs() < 1e-8, "alpha {alpha}: {dg} vs {fd}");
        }
        // No steepness: u = beta / 2 everywhere.
        assert_eq!(arm_integral(0.1, l, 0.0), (0.25 * l, 0.0));
    }

    #[test]
    fn effort_gradient_matches_differences_for_every_family() {
        let l = 0.2;
        let cases = [
            Controls::new(
                Family::pwl_uniform(4, 0.9).unwrap(),
                vec![0.01, 0.05, 0.12, 0.2, 0.3, 0.8, 0.6, 0.9],
            )
            .unwrap(),
            Controls::new(Family::Constant, vec![0.02, 0.15, 0.7]).unwrap(),
            Controls::new(Family::Bell, vec![0.01, 0.3, 0.4, 0.15, 0.6]).unwrap(),
        ];
        for c in cases {
            let (e, g) = effort(&c, 0.9, l).unwrap();
            assert!(e > 0.0 && e < l * 0.9);
            for j in 0..g.len() {
                let h = 1e-6;
                let mut cp = c.clone();
                cp.p[j] += h;
                let mut cm = c.clone();
                cm.p[j] -= h;
                let fd =
                    (effort(&cp, 0.9, l).unwrap().0 - effort(&cm, 0.9, l).unwrap().0) / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() < 1e-7 * (1.0 + g[j].abs()),
                    "{} p{j}: {} vs {fd}",
                    c.family.id(),
                    g[j]
                );
            }
        }
    }

    #[test]
    fn effort_of_a_constant_wave_is_the_double_integral() {
        // alpha = v t, beta = b: E = b^2 int_0^T G(v t) dt; brute force on a 2-D rule.
        let (l, a, v, b, tf) = (0.2, 200.0, 0.16, 0.5, 1.25);
        let c = Controls::new(Family::Constant, vec![0.0, v, b]).unwrap();
        let (e, _) = effort(&c, tf, l).unwrap();
        let gs = rod_core::quadrature::CompositeGauss::new(0.0, l, 200, 8).unwrap();
        let gt = rod_core::quadrature::CompositeGauss::new(0.0, tf, 200, 8).unwrap();
        let mut brute = 0.0;
        for (t, wt) in gt.nodes().iter().zip(gt.weights()) {
            for (s, ws) in gs.nodes().iter().zip(gs.weights()) {
                let u = b / (1.0 + (a * (s - v * t)).exp());
                brute += wt * ws * u * u;
            }
        }
        assert!((e - brute).abs() < 1e-10 * brute, "{e} vs {brute}");
    }

    #[test]
    fn augmented_lagrangian_is_the_phr_function() {
        // Inactive (lambda + rho c <= 0): f - lambda^2 / (2 rho); active: f + lambda c + rho c^2 / 2.
        let (f, rho) = (0.3, 10.0);
        let v = augmented_lagrangian(f, &[-1.0, 0.02], &[0.5, 0.1], rho);
        let want = f - 0.25 / 20.0 + (0.1 * 0.02 + 0.5 * rho * 0.02 * 0.02);
        assert!((v - want).abs() < 1e-15, "{v} vs {want}");
    }

    #[test]
    fn deliveries_out_of_range_are_refused_naming_the_field() {
        let cases = [
            (0.0, 1.0, 57.0, "s_target"),
            (0.3, 1.0, 57.0, "s_target"),
            (f64::NAN, 1.0, 57.0, "s_target"),
            (0.1, 0.0, 57.0, "t_final"),
            (0.1, f64::INFINITY, 57.0, "t_final"),
            (0.1, 1.0, -1.0, "eps_min"),
            (0.1, 1.0, 101.0, "eps_min"),
        ];
        for (s, t, e, field) in cases {
            let err = Delivery::new(s, t, e, 0.2, 100.0).unwrap_err();
            assert!(err.is_input() && err.to_string().contains(field), "{err}");
        }
        assert!(Delivery::new(0.2, 1.0, 0.0, 0.2, 100.0).is_ok());
    }

    #[test]
    fn sample_times_end_on_t_final() {
        assert_eq!(sample_times(0.003, 1e-3).len(), 4);
        let t = sample_times(0.0035, 1e-3);
        assert_eq!(t.len(), 5);
        assert!((t.last().unwrap() - 0.0035).abs() < 1e-18);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    // The values are exact in binary (sums of powers of two).
    #[allow(clippy::float_cmp)]
    fn sqp_multipliers_below_the_floor_are_zero_and_the_merit_is_l1() {
        // Largest 2: the floor is 1e-7 (1 + 2) = 3e-7; only the rows beyond m are ignored.
        let l = DVector::from_column_slice(&[2.0, 3.1e-7, 2.9e-7, 0.0, -1e-9, 5.0]);
        assert_eq!(multipliers(&l, 5), vec![2.0, 3.1e-7, 0.0, 0.0, 0.0]);
        // At the floor exactly: zero (the test is strict).
        let at = SQP_MULTIPLIER_FLOOR * (1.0 + 2.0);
        let l = DVector::from_column_slice(&[2.0, at]);
        assert_eq!(multipliers(&l, 2), vec![2.0, 0.0]);
        let p = Point {
            z: vec![0.0],
            f: 0.5,
            c: vec![0.25, -1.0, 0.125],
            gf: vec![0.0],
            gc: None,
            mu_final: 0.0,
            eps_min: 0.0,
        };
        assert_eq!(merit(&p, 2.0), 0.5 + 2.0 * (0.25 + 0.125));
        assert_eq!(merit(&p, 0.0), 0.5);
    }

    #[test]
    // Exact: dyadic values, and the expected ones computed by the same operations.
    #[allow(clippy::float_cmp)]
    fn sqp_line_search_pieces() {
        // J S d: rows of gc over the free variables 0 and 2, scales 2 and 0.5, d = (1, 4).
        let gc = DMatrix::from_row_slice(2, 3, &[1.0, 9.0, 3.0, -2.0, 9.0, 0.25]);
        let dx = DVector::from_column_slice(&[1.0, 4.0]);
        let jd = scaled_products(&gc, &[0, 2], &[2.0, 7.0, 0.5], &dx);
        assert_eq!(jd, vec![2.0 + 6.0, -4.0 + 0.5]);
        // The merit's slope: g.d - nu (sum max(0, c) - sum max(0, c + J d)).
        let c = [0.5, -1.0, 0.25];
        let jdv = [-0.25, 0.5, -0.5];
        assert_eq!(merit_slope(-2.0, &c, &jdv, 4.0), -2.0 - 4.0 * (0.75 - 0.25));
        // The penalty: raised to 1.5 max lambda + 1e-3, never lowered.
        assert_eq!(merit_penalty(1.0, &[0.5, 2.0]), 1.5 * 2.0 + 1e-3);
        assert_eq!(merit_penalty(10.0, &[0.5, 2.0]), 10.0);
        assert_eq!(merit_penalty(0.0, &[]), 1e-3);
        // Armijo: phi <= phi0 + 1e-4 tau slope, at the boundary and either side.
        let (phi0, tau, slope) = (1.0, 0.5, -2.0);
        let edge = phi0 + 1e-4 * tau * slope;
        assert!(armijo(edge, phi0, tau, slope));
        assert!(!armijo(edge + 1e-12, phi0, tau, slope));
        assert!(armijo(edge - 1e-12, phi0, tau, slope));
        assert!(!armijo(0.99995, 1.0, 1.0, -2.0));
    }

    #[test]
    fn damped_bfgs_meets_the_secant_condition_and_stays_positive_definite() {
        let b = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let s = DVector::from_column_slice(&[1.0, -0.5]);
        let sbs = s.dot(&(&b * &s));
        // Enough curvature (s.y >= 0.2 s.B s): the plain BFGS update, B+ s = y.
        let y = DVector::from_column_slice(&[1.5, 0.25]);
        assert!(s.dot(&y) >= 0.2 * sbs);
        let n = damped_bfgs(&b, &s, &y);
        assert!((&n * &s - &y).norm() < 1e-14, "{}", &n * &s);
        assert!((&n - n.transpose()).norm() == 0.0);
        // Negative curvature: y damped towards B s so that s.r = 0.2 s.B s; still PD.
        let y = DVector::from_column_slice(&[-1.0, 0.5]);
        let sy = s.dot(&y);
        assert!(sy < 0.0);
        let n = damped_bfgs(&b, &s, &y);
        let theta = 0.8 * sbs / (sbs - sy);
        let r = &y * theta + &b * &s * (1.0 - theta);
        assert!((s.dot(&r) - 0.2 * sbs).abs() < 1e-14);
        assert!((&n * &s - &r).norm() < 1e-13, "{}", &n * &s);
        assert!(n.clone().cholesky().is_some(), "{n}");
        // A zero step leaves B as it is.
        assert_eq!(damped_bfgs(&b, &DVector::zeros(2), &y), b);
    }

    #[test]
    fn sqp_qp_is_elastic_when_the_linearisation_is_infeasible() {
        // One variable d in [-1, 1], B = 1, g = 0. Feasible: c = 0.5, J d <= -c -> d = -0.5,
        // lambda = 0.5 (from d + lambda = 0).
        let rows = |c: f64| SqpRows {
            gx: DVector::from_column_slice(&[0.0]),
            g: DMatrix::from_row_slice(1, 1, &[1.0]),
            h: DVector::from_column_slice(&[-c]),
            lo: vec![-1.0],
            hi: vec![1.0],
        };
        let b = DMatrix::identity(1, 1);
        let (d, l) = solve_sqp_qp(&b, &rows(0.5), 1).unwrap();
        assert!(
            (d[0] + 0.5).abs() < 1e-7 && (l[0] - 0.5).abs() < 1e-6,
            "{d} {l:?}"
        );
        // Infeasible: c = 2 needs d <= -2 < -1. Elastic: min 1/2 d^2 + gamma t s.t.
        // 2 + d - t <= 0, t >= 0 -> d = -1 (its bound), t = 1, lambda = gamma.
        let (d, l) = solve_sqp_qp(&b, &rows(2.0), 1).unwrap();
        assert!((d[0] + 1.0).abs() < 1e-6, "{d}");
        assert!((l[0] / SQP_ELASTIC_WEIGHT - 1.0).abs() < 1e-6, "{l:?}");
    }

    #[test]
    fn sqp_rows_scale_the_linearisation_and_carry_the_cap() {
        // z = (0.1, 0.2, 0.3, 0.5), variable 1 fixed, cap z0 + z1 + z2 <= 1 (sum 0.6), two
        // constraints.
        let set = FeasibleSet {
            lower: vec![0.0, 0.2, 0.0, 0.0],
            upper: vec![1.0, 0.2, 1.0, 1.0],
            sum_cap: Some((3, 1.0)),
        };
        let gc = DMatrix::from_row_slice(2, 4, &[1.0, 2.0, 3.0, 4.0, -1.0, 0.5, 0.25, 2.0]);
        let p = Point {
            z: vec![0.1, 0.2, 0.3, 0.5],
            f: 1.0,
            c: vec![0.1, -0.2],
            gf: vec![1.0, 1.0, 2.0, 3.0],
            gc: Some(gc),
            mu_final: 0.0,
            eps_min: 0.0,
        };
        let scales = [0.5, 1.0, 2.0, 4.0];
        let free = [0, 2, 3];
        let r = sqp_rows(&p, &p.c, &set, &free, &scales);
        assert_eq!(r.gx.as_slice(), &[0.5, 4.0, 12.0]);
        let want = DMatrix::from_row_slice(3, 3, &[0.5, 6.0, 16.0, -0.5, 0.5, 8.0, 0.5, 2.0, 0.0]);
        assert_eq!(r.g, want);
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-15)
        };
        assert!(close(r.h.as_slice(), &[-0.1, 0.2, 0.4]), "{}", r.h);
        assert!(close(&r.lo, &[-0.2, -0.15, -0.125]), "{:?}", r.lo);
        assert!(close(&r.hi, &[1.8, 0.35, 0.125]), "{:?}", r.hi);
        // No cap row when no capped variable is free; the cap's slack clamped at 0.
        let r = sqp_rows(&p, &p.c, &set, &[3], &scales);
        assert_eq!(r.h.len(), 2);
        let over = FeasibleSet {
            sum_cap: Some((3, 0.5)),
            ..set.clone()
        };
        let r = sqp_rows(&p, &[0.0, 0.0], &over, &free, &scales);
        assert_eq!(r.h.as_slice(), &[0.0, 0.0, 0.0]);
    }

    #[test]
    fn eigenvalue_floor_is_relative_to_the_largest_and_keeps_the_vectors() {
        // Eigenvalues 4, 1e-6, -2 along a rotated basis: floored at 1e-4 x 4 = 4e-4.
        let (c, s) = (0.6_f64, 0.8_f64);
        let q = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        let m = &q
            * DMatrix::from_diagonal(&DVector::from_column_slice(&[4.0, 1e-6, -2.0]))
            * q.transpose();
        let f = floor_eigenvalues(m, 1e-4, 1e-12);
        let want = &q
            * DMatrix::from_diagonal(&DVector::from_column_slice(&[4.0, 4e-4, 4e-4]))
            * q.transpose();
        assert!((&f - &want).norm() < 1e-12, "{f}");
        // The absolute floor where the relative one is smaller (a zero matrix).
        let z = floor_eigenvalues(DMatrix::zeros(2, 2), 1e-4, 1e-3);
        assert!((z - DMatrix::identity(2, 2) * 1e-3).norm() < 1e-15);
    }

    #[test]
    fn method_ids_round_trip_and_unknown_ids_name_the_field() {
        for m in [DeliverMethod::Sqp, DeliverMethod::AugmentedLagrangian] {
            assert_eq!(DeliverMethod::from_id(m.id()).unwrap(), m);
        }
        assert_eq!(DeliverMethod::default(), DeliverMethod::Sqp);
        assert_eq!(
            DeliverOptions::defaults(0.2, 0.5, 1e-3).method,
            DeliverMethod::Sqp
        );
        match DeliverMethod::from_id("bfgs") {
            Err(ControlError::BadInput { field, .. }) => assert_eq!(field, "method"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn refinement_tightens_by_100_down_to_the_floor() {
        let mut integ = crate::sensitivity::Integration::at(1e-8);
        integ.atol = 1e-9;
        integ.max_steps = 1234;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b;
        let r1 = refined(&integ).unwrap();
        assert!(close(r1.rtol, 1e-10) && close(r1.atol, 1e-11), "{r1:?}");
        assert_eq!(r1.max_steps, 1234);
        assert_eq!(r1.method, integ.method);
        assert_eq!(
            r1.sensitivity_error_control,
            integ.sensitivity_error_control
        );
        let r2 = refined(&r1).unwrap();
        assert!(
            (r2.rtol, r2.atol) == (MIN_REFINED_RTOL, MIN_REFINED_RTOL),
            "{r2:?}"
        );
        assert!(refined(&r2).is_none());
        // Tolerances already tighter than the floor: rtol refuses, atol is never loosened.
        assert!(refined(&crate::sensitivity::Integration::at(1e-13)).is_none());
        let mut tight_atol = crate::sensitivity::Integration::at(1e-9);
        tight_atol.atol = 1e-14;
        let r = refined(&tight_atol).unwrap();
        assert!(
            close(r.rtol, 1e-11) && r.atol.to_bits() == 1e-14f64.to_bits(),
            "{r:?}"
        );
    }
}
