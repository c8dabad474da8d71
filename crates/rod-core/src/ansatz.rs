//! Curvature ansatz: an N-parameter family of curvature profiles phi(s; q), its integral
//! Theta(s; q) = int_0^s phi(sigma; q) d sigma, and their q-derivatives.
//!
//! The paper's family (eq. fn-phi) is [`Lorentzian`]: phi(s; mu, eps) = k eps / (1 + (eps (s -
//! mu))^2) with a fixed gain k, every derivative of the Appendix ("Rod model") in closed form.
//! [`LorentzianGain`] is the same profile with the gain k as a third parameter (used by the fit
//! with `--fit-k`, and by the ROM as a 3-coordinate model).
//!
//! What an implementation must provide and what it may override is the contract written on
//! [`CurvatureAnsatz`]; [`check_ansatz`] finite-differences everything a user supplies and
//! reports the worst errors ([`AnsatzReport`]).

use crate::error::RodError;
use crate::quadrature::GaussLegendre;

/// Value, gradient and Hessian in q of a scalar function of (s; q).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet<const N: usize> {
    /// f(s; q).
    pub value: f64,
    /// df/dq_i.
    pub grad: [f64; N],
    /// d^2 f / dq_i dq_j (symmetric).
    pub hess: [[f64; N]; N],
}

impl<const N: usize> Jet<N> {
    /// The zero jet.
    pub const ZERO: Self = Self {
        value: 0.0,
        grad: [0.0; N],
        hess: [[0.0; N]; N],
    };

    /// self - other, component-wise.
    #[inline]
    pub fn sub(&self, other: &Self) -> Self {
        let mut out = *self;
        out.value -= other.value;
        for i in 0..N {
            out.grad[i] -= other.grad[i];
            for j in 0..N {
                out.hess[i][j] -= other.hess[i][j];
            }
        }
        out
    }

    /// self + w * other, component-wise.
    #[inline]
    pub fn add_scaled(&mut self, w: f64, other: &Self) {
        self.value += w * other.value;
        for i in 0..N {
            self.grad[i] += w * other.grad[i];
            for j in 0..N {
                self.hess[i][j] += w * other.hess[i][j];
            }
        }
    }
}

impl<const N: usize> crate::quadrature::Channels for Jet<N> {
    const ZERO: Self = Jet::ZERO;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.value += o.value;
        for i in 0..N {
            self.grad[i] += o.grad[i];
            for j in 0..N {
                self.hess[i][j] += o.hess[i][j];
            }
        }
        self
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Jet::sub(&self, &o)
    }
    #[inline(always)]
    fn scale(mut self, c: f64) -> Self {
        self.value *= c;
        for i in 0..N {
            self.grad[i] *= c;
            for j in 0..N {
                self.hess[i][j] *= c;
            }
        }
        self
    }
    #[inline(always)]
    fn add_scaled(mut self, c: f64, x: Self) -> Self {
        Jet::add_scaled(&mut self, c, &x);
        self
    }
}

/// Structure-of-arrays output of [`CurvatureAnsatz::eval_nodes_soa`] at n nodes: entry j of
/// each array belongs to node j. Theta [rad] and its q-derivatives, phi [1/m] and dphi/dq.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeJets<const N: usize> {
    /// Theta(s_j; q) [rad].
    pub theta: Vec<f64>,
    /// dTheta/dq_i at s_j: `theta_q[i][j]`.
    pub theta_q: [Vec<f64>; N],
    /// d^2 Theta / dq_a dq_b at s_j: `theta_qq[a][b][j]` (symmetric; both halves written).
    pub theta_qq: [[Vec<f64>; N]; N],
    /// phi(s_j; q) [1/m].
    pub phi: Vec<f64>,
    /// dphi/dq_i at s_j: `phi_q[i][j]`.
    pub phi_q: [Vec<f64>; N],
}

impl<const N: usize> NodeJets<N> {
    /// Zeroed buffers for `n` nodes.
    pub fn new(n: usize) -> Self {
        Self {
            theta: vec![0.0; n],
            theta_q: std::array::from_fn(|_| vec![0.0; n]),
            theta_qq: std::array::from_fn(|_| std::array::from_fn(|_| vec![0.0; n])),
            phi: vec![0.0; n],
            phi_q: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// Number of nodes (the length of every array).
    pub fn len(&self) -> usize {
        self.theta.len()
    }

    /// True for zero nodes.
    pub fn is_empty(&self) -> bool {
        self.theta.is_empty()
    }
}

/// An N-parameter curvature family phi(s; q) [1/m], s in [0, L0] [m], q in the units of its
/// coordinates ([`CurvatureAnsatz::names`]).
///
/// Models (the ROM) and the fit see only this trait. Its contract:
///
/// **Required.**
/// - [`names`](CurvatureAnsatz::names): one name per coordinate (used in messages, outputs and
///   dimension errors).
/// - [`curvature_jet`](CurvatureAnsatz::curvature_jet): phi, dphi/dq and d^2 phi/dq^2 at one
///   arc length. Everything else can be derived from it.
///
/// **Closed-form overrides** (exact; the defaults are correct but slower).
/// - [`angle_jet`](CurvatureAnsatz::angle_jet): Theta(s; q) = int_0^s phi and its first and
///   second q-derivatives. Default: adaptive Gauss-Legendre quadrature of the curvature jet
///   (relative tolerance [`ANGLE_JET_TOL`], hundreds of curvature evaluations per call).
/// - [`has_closed_form_angle`](CurvatureAnsatz::has_closed_form_angle): return `true` when
///   `angle_jet` (and the batched methods below) is exact and cheap. Default `false`: then a
///   model that sweeps its own quadrature rule (the ROM) does not call `angle_jet` at all but
///   integrates `curvature_jet` over its nodes by one cumulative sum
///   ([`crate::quadrature::PanelCumulator`]) — fast, and its discrete Theta is exactly the
///   discrete integral of its discrete phi, so the model's energy identities hold to round-off.
/// - [`value`](CurvatureAnsatz::value), [`value_grad`](CurvatureAnsatz::value_grad),
///   [`angle`](CurvatureAnsatz::angle): cheaper single-point parts of the jets (the fit calls
///   `value_grad` in its inner loop). Each must equal the corresponding part of its jet.
/// - [`check`](CurvatureAnsatz::check): the family's domain (default: every coordinate finite).
///   A model refuses an initial state outside it and stops a run that leaves it.
///
/// **Fast-path overrides** (batched evaluation at many nodes; used by the ROM only when
/// `has_closed_form_angle` is `true`).
/// - [`eval_nodes`](CurvatureAnsatz::eval_nodes): angle jets and (phi, dphi/dq), array of
///   structures.
/// - [`eval_nodes_soa`](CurvatureAnsatz::eval_nodes_soa): the same into [`NodeJets`] (structure
///   of arrays), the call of the ROM's fused kernel.
///
/// **Node order and layout of the batched calls.** Entry j of every output belongs to `s[j]`,
/// and an implementation must assume nothing else about `s`: not sorted, not distinct, not
/// uniformly spaced, not starting at 0. The ROM's fused kernel passes its quadrature nodes
/// permuted panel-minor (node j of panel p at slot j * P + p, P the panel count rounded up to a
/// multiple of 8) and padded with `s = 0` slots; an override that sorted the nodes, or shared
/// work between "neighbouring" entries, would silently compute a different rod (one such
/// override once moved mu by 3e-2 m without any error). Only the first
/// `min(s.len(), output length)` entries are written; results must agree with the single-point
/// methods to round-off.
///
/// [`check_ansatz`] tests all of this for an implementation: every derivative against finite
/// differences, the angle against the integral of the curvature, and the batched methods
/// against the single-point ones on a shuffled, padded node set.
///
/// A minimal implementation (the ROM runs it through its quadrature-Theta path):
///
/// ```
/// use rod_core::ansatz::{check_ansatz, AnsatzRanges, CurvatureAnsatz, Jet};
/// /// kappa = q0 exp(-q1 s).
/// #[derive(Clone)]
/// struct Decaying;
/// impl CurvatureAnsatz<2> for Decaying {
///     fn names(&self) -> [&'static str; 2] { ["kappa0", "decay"] }
///     fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
///         let e = (-q[1] * s).exp();
///         Jet {
///             value: q[0] * e,
///             grad: [e, -s * q[0] * e],
///             hess: [[0.0, -s * e], [-s * e, s * s * q[0] * e]],
///         }
///     }
/// }
/// let ranges = AnsatzRanges::new([1.0, 0.0], [50.0, 20.0], 0.2).unwrap();
/// let report = check_ansatz(&Decaying, &ranges);
/// assert!(report.passed(), "{report}");
/// ```
pub trait CurvatureAnsatz<const N: usize>: Send + Sync {
    /// Names of the parameters, e.g. `["mu", "eps"]`.
    fn names(&self) -> [&'static str; N];

    /// phi(s; q) [1/m].
    fn value(&self, s: f64, q: &[f64; N]) -> f64 {
        self.curvature_jet(s, q).value
    }

    /// phi(s; q) and its gradient dphi/dq.
    fn value_grad(&self, s: f64, q: &[f64; N]) -> (f64, [f64; N]) {
        let j = self.curvature_jet(s, q);
        (j.value, j.grad)
    }

    /// phi, dphi/dq and d^2 phi/dq^2 at s.
    fn curvature_jet(&self, s: f64, q: &[f64; N]) -> Jet<N>;

    /// Theta(s; q) = int_0^s phi(sigma; q) d sigma [rad] and its first and second q-derivatives.
    ///
    /// Default: adaptive Gauss-Legendre quadrature of the curvature jet on [0, s]
    /// ([`integrate_jet_adaptive`] with relative tolerance [`ANGLE_JET_TOL`]), so that a sharp
    /// profile is resolved without tuning.
    fn angle_jet(&self, s: f64, q: &[f64; N]) -> Jet<N> {
        integrate_jet_adaptive(|x| self.curvature_jet(x, q), 0.0, s, ANGLE_JET_TOL)
    }

    /// True when [`CurvatureAnsatz::angle_jet`], [`CurvatureAnsatz::eval_nodes`] and
    /// [`CurvatureAnsatz::eval_nodes_soa`] are exact closed forms (all built-in families).
    /// Default `false`: a model with its own quadrature rule then integrates
    /// [`CurvatureAnsatz::curvature_jet`] itself instead of calling the (slow, adaptive)
    /// default `angle_jet` at every node (see the trait's contract).
    fn has_closed_form_angle(&self) -> bool {
        false
    }

    /// Theta(s; q) [rad].
    fn angle(&self, s: f64, q: &[f64; N]) -> f64 {
        self.angle_jet(s, q).value
    }

    /// The curvature of largest magnitude on the arm [0, `length`] and where, when the family
    /// knows it in closed form: `Some((phi(s*; q) [1/m] (signed), s* [m]))` with s* in
    /// [0, length] and |phi(s*; q)| = max over [0, length] of |phi(s; q)|. Default `None`: a
    /// model then searches numerically (the ROM scans its nodes and refines by golden section).
    /// The Lorentzian families return s* = min(max(mu, 0), length), where |phi| = |k| eps /
    /// (1 + (eps (s - mu))^2) is largest. [`check_ansatz`] compares it with a scan of |phi|.
    fn closed_form_peak(&self, q: &[f64; N], length: f64) -> Option<(f64, f64)> {
        let _ = (q, length);
        None
    }

    /// Batched evaluation at the nodes `s` [m] (for models that sweep a quadrature rule once
    /// per right-hand side): `angle[j]` = [`CurvatureAnsatz::angle_jet`] at `s[j]` (Theta
    /// [rad] and its q-derivatives) and `curv[j]` = [`CurvatureAnsatz::value_grad`] at `s[j]`
    /// (phi [1/m] and dphi/dq). Only the first `min(s.len(), angle.len(), curv.len())` entries
    /// are written. `s` is in no particular order (see the trait's node-order contract).
    ///
    /// Default: the two single-point methods per node. Override where work can be shared
    /// between nodes (the [`Lorentzian`] evaluates its s = 0 antiderivative once per call and
    /// derives phi, dphi/dq from the same intermediate values); results must agree with the
    /// single-point methods to round-off.
    fn eval_nodes(
        &self,
        s: &[f64],
        q: &[f64; N],
        angle: &mut [Jet<N>],
        curv: &mut [(f64, [f64; N])],
    ) {
        for ((&x, a), c) in s.iter().zip(angle.iter_mut()).zip(curv.iter_mut()) {
            *a = self.angle_jet(x, q);
            *c = self.value_grad(x, q);
        }
    }

    /// [`CurvatureAnsatz::eval_nodes`] into structure-of-arrays buffers (the layout a
    /// vectorised node loop reads): for j < min(s.len(), out.len()), `out.theta[j]`,
    /// `out.theta_q[i][j]`, `out.theta_qq[a][b][j]` are Theta and its q-derivatives at `s[j]`,
    /// `out.phi[j]`, `out.phi_q[i][j]` the curvature and its gradient. `s` is in no particular
    /// order and may hold padding entries (see the trait's node-order contract: the ROM's
    /// fused kernel passes its nodes permuted panel-minor and padded with s = 0).
    ///
    /// Default: the single-point methods per node. The [`Lorentzian`] overrides it with one
    /// branch-free loop ([`crate::fastmath::atan`]) that the compiler vectorises; results must
    /// agree with the single-point methods to round-off.
    fn eval_nodes_soa(&self, s: &[f64], q: &[f64; N], out: &mut NodeJets<N>) {
        let n = s.len().min(out.len());
        for (j, &x) in s[..n].iter().enumerate() {
            let a = self.angle_jet(x, q);
            let (phi, g) = self.value_grad(x, q);
            out.theta[j] = a.value;
            out.phi[j] = phi;
            for i in 0..N {
                out.theta_q[i][j] = a.grad[i];
                out.phi_q[i][j] = g[i];
                for b in 0..N {
                    out.theta_qq[i][b][j] = a.hess[i][b];
                }
            }
        }
    }

    /// Checks that q lies in the family's domain (default: every component finite).
    fn check(&self, q: &[f64; N]) -> Result<(), RodError> {
        for (name, v) in self.names().iter().zip(q.iter()) {
            crate::error::finite(name, *v)?;
        }
        Ok(())
    }
}

/// int_a^b of a jet-valued function by composite 8-point Gauss-Legendre on `panels` panels.
pub fn integrate_jet<const N: usize>(
    f: impl Fn(f64) -> Jet<N>,
    a: f64,
    b: f64,
    panels: usize,
) -> Jet<N> {
    let gl = GaussLegendre::new(8);
    let mut acc = Jet::<N>::ZERO;
    let panels = panels.max(1);
    let h = (b - a) / panels as f64;
    for p in 0..panels {
        let lo = a + h * p as f64;
        for (x, w) in gl.nodes().iter().zip(gl.weights()) {
            let s = lo + 0.5 * h * (x + 1.0);
            acc.add_scaled(0.5 * h * w, &f(s));
        }
    }
    acc
}

/// Relative tolerance of the default [`CurvatureAnsatz::angle_jet`].
pub const ANGLE_JET_TOL: f64 = 1e-12;

/// Component-wise |j|.
fn abs_jet<const N: usize>(j: &Jet<N>) -> Jet<N> {
    let mut out = *j;
    out.value = out.value.abs();
    for i in 0..N {
        out.grad[i] = out.grad[i].abs();
        for k in 0..N {
            out.hess[i][k] = out.hess[i][k].abs();
        }
    }
    out
}

/// One 8-point Gauss-Legendre panel on [a, b]: (int f, int |f|) component-wise.
fn gauss_panel<const N: usize>(
    f: &impl Fn(f64) -> Jet<N>,
    gl: &GaussLegendre,
    a: f64,
    b: f64,
) -> (Jet<N>, Jet<N>) {
    let h2 = 0.5 * (b - a);
    let mut acc = Jet::<N>::ZERO;
    let mut abs = Jet::<N>::ZERO;
    for (x, w) in gl.nodes().iter().zip(gl.weights()) {
        let j = f(a + h2 * (x + 1.0));
        acc.add_scaled(h2 * w, &j);
        abs.add_scaled(h2 * w, &abs_jet(&j));
    }
    (acc, abs)
}

/// True when every component of `fine - coarse` is within `budget` times the matching
/// component of `scale` (plus a round-off floor).
fn jet_converged<const N: usize>(
    fine: &Jet<N>,
    coarse: &Jet<N>,
    scale: &Jet<N>,
    budget: f64,
) -> bool {
    let floor = 16.0 * f64::EPSILON;
    let ok = |d: f64, s: f64| d.abs() <= (budget + floor) * s;
    let d = fine.sub(coarse);
    if !ok(d.value, scale.value) {
        return false;
    }
    for i in 0..N {
        if !ok(d.grad[i], scale.grad[i]) {
            return false;
        }
        for k in 0..N {
            if !ok(d.hess[i][k], scale.hess[i][k]) {
                return false;
            }
        }
    }
    true
}

/// int_a^b of a jet-valued function, adaptively: 16 initial 8-point Gauss-Legendre panels, each
/// bisected until a panel and its two halves agree, component by component, to `tol` times the
/// component's int |f| (a share proportional to the panel's length; at most 30 bisections).
/// `b < a` gives minus the integral over [b, a]; non-finite bounds or `a == b` give the zero jet.
pub fn integrate_jet_adaptive<const N: usize>(
    f: impl Fn(f64) -> Jet<N>,
    a: f64,
    b: f64,
    tol: f64,
) -> Jet<N> {
    if !(a.is_finite() && b.is_finite()) || b - a == 0.0 {
        return Jet::ZERO;
    }
    if b < a {
        return Jet::ZERO.sub(&integrate_jet_adaptive(f, b, a, tol));
    }
    let tol = if tol.is_finite() && tol > 0.0 {
        tol
    } else {
        ANGLE_JET_TOL
    };
    let gl = GaussLegendre::new(8);
    const PANELS: usize = 16;
    let h = (b - a) / PANELS as f64;
    let mut coarse = Vec::with_capacity(PANELS);
    let mut scale = Jet::<N>::ZERO;
    for p in 0..PANELS {
        let lo = a + h * p as f64;
        let hi = if p + 1 == PANELS { b } else { lo + h };
        let (c, abs) = gauss_panel(&f, &gl, lo, hi);
        scale.add_scaled(1.0, &abs);
        coarse.push((lo, hi, c));
    }
    let total = b - a;
    let mut acc = Jet::<N>::ZERO;
    for (lo, hi, c) in coarse {
        acc.add_scaled(
            1.0,
            &refine_jet(&f, &gl, lo, hi, c, &scale, tol / total, 30),
        );
    }
    acc
}

fn refine_jet<const N: usize>(
    f: &impl Fn(f64) -> Jet<N>,
    gl: &GaussLegendre,
    a: f64,
    b: f64,
    coarse: Jet<N>,
    scale: &Jet<N>,
    tol_per_length: f64,
    depth: u32,
) -> Jet<N> {
    let m = 0.5 * (a + b);
    let (left, _) = gauss_panel(f, gl, a, m);
    let (right, _) = gauss_panel(f, gl, m, b);
    let mut fine = left;
    fine.add_scaled(1.0, &right);
    if depth == 0
        || m <= a
        || m >= b
        || jet_converged(&fine, &coarse, scale, tol_per_length * (b - a))
    {
        return fine;
    }
    let mut out = refine_jet(f, gl, a, m, left, scale, tol_per_length, depth - 1);
    out.add_scaled(
        1.0,
        &refine_jet(f, gl, m, b, right, scale, tol_per_length, depth - 1),
    );
    out
}

/// The paper's curvature ansatz (eq. fn-phi): phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2),
/// q = (mu [m], eps [1/m]), with fixed gain k [-].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lorentzian {
    /// The gain k [-] (paper: 1.2 in simulations, 1.65 for the experiment).
    pub k: f64,
}

impl Lorentzian {
    /// A Lorentzian with gain `k` (> 0, finite).
    pub fn new(k: f64) -> Result<Self, RodError> {
        crate::error::positive("k", k)?;
        Ok(Self { k })
    }
}

/// Closed-form curvature jet of k eps / (1 + eps^2 x^2), x = s - mu, in (mu, eps), with the
/// gain as a parameter: returns (phi, [phi_mu, phi_eps], [[..]]) (Appendix "Rod model").
#[inline]
fn lorentz_curv(k: f64, s: f64, mu: f64, eps: f64) -> Jet<2> {
    let x = s - mu;
    let ex2 = eps * eps * x * x;
    let d = 1.0 + ex2;
    let d2 = d * d;
    let d3 = d2 * d;
    let phi = k * eps / d;
    // phi_mu = phi^2 2 eps x / k ; phi_eps = phi/eps - phi^2 2 x^2 / k
    let phi_mu = 2.0 * k * eps * eps * eps * x / d2;
    let phi_eps = k * (1.0 - ex2) / d2;
    let phi_mumu = 2.0 * k * eps * eps * eps * (3.0 * ex2 - 1.0) / d3;
    let phi_mueps = 2.0 * k * eps * eps * x * (3.0 - ex2) / d3;
    let phi_epseps = -2.0 * k * eps * x * x * (3.0 - ex2) / d3;
    Jet {
        value: phi,
        grad: [phi_mu, phi_eps],
        hess: [[phi_mumu, phi_mueps], [phi_mueps, phi_epseps]],
    }
}

/// Antiderivative F(s) = k atan(eps (s - mu)) and its (mu, eps)-derivatives:
/// F_mu = -phi, F_eps = phi (s - mu)/eps, F_mumu = -phi_mu, F_mueps = -phi_eps,
/// F_epseps = phi_eps (s-mu)/eps - phi (s-mu)/eps^2 = -2 k eps x^3 / D^2.
#[inline]
fn lorentz_antideriv(k: f64, s: f64, mu: f64, eps: f64) -> Jet<2> {
    let x = s - mu;
    let ex = eps * x;
    let d = 1.0 + ex * ex;
    let phi = k * eps / d;
    let phi_eps = k * (1.0 - ex * ex) / (d * d);
    let phi_mu = 2.0 * k * eps * eps * ex / (d * d);
    let f = k * ex.atan();
    let f_mu = -phi;
    let f_eps = k * x / d;
    let f_mumu = -phi_mu;
    let f_mueps = -phi_eps;
    let f_epseps = -2.0 * k * eps * x * x * x / (d * d);
    Jet {
        value: f,
        grad: [f_mu, f_eps],
        hess: [[f_mumu, f_mueps], [f_mueps, f_epseps]],
    }
}

/// One node of the Lorentzian's batched evaluation (shared by [`Lorentzian::eval_nodes`] and
/// [`Lorentzian::eval_nodes_soa`], which differ only in the atan they pass): with x = s - mu,
/// D = 1 + (eps x)^2 and `base` the antiderivative jet at s = 0, returns
/// (Theta jet, phi, [phi_mu, phi_eps]).
#[inline(always)]
fn lorentz_node(
    k: f64,
    mu: f64,
    eps: f64,
    base: &Jet<2>,
    sj: f64,
    atan: impl Fn(f64) -> f64,
) -> (Jet<2>, f64, [f64; 2]) {
    let ke = k * eps;
    let x = sj - mu;
    let ex = eps * x;
    let ex2 = ex * ex;
    let inv = 1.0 / (1.0 + ex2);
    let inv2 = inv * inv;
    let phi = ke * inv;
    let phi_eps = k * (1.0 - ex2) * inv2;
    let phi_mu = 2.0 * k * eps * eps * ex * inv2;
    let f = k * atan(ex);
    let f_eps = k * x * inv;
    let f_epseps = -2.0 * ke * x * x * x * inv2;
    let mueps = -phi_eps - base.hess[0][1];
    let jet = Jet {
        value: f - base.value,
        grad: [-phi - base.grad[0], f_eps - base.grad[1]],
        hess: [
            [-phi_mu - base.hess[0][0], mueps],
            [mueps, f_epseps - base.hess[1][1]],
        ],
    };
    (jet, phi, [phi_mu, phi_eps])
}

fn check_mu_eps(mu: f64, eps: f64) -> Result<(), RodError> {
    crate::error::finite("mu", mu)?;
    crate::error::positive("eps", eps)?;
    Ok(())
}

impl CurvatureAnsatz<2> for Lorentzian {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }

    #[inline]
    fn value(&self, s: f64, q: &[f64; 2]) -> f64 {
        let x = q[1] * (s - q[0]);
        self.k * q[1] / (1.0 + x * x)
    }

    #[inline]
    fn value_grad(&self, s: f64, q: &[f64; 2]) -> (f64, [f64; 2]) {
        let (mu, eps) = (q[0], q[1]);
        let x = s - mu;
        let ex2 = eps * eps * x * x;
        let d = 1.0 + ex2;
        let d2 = d * d;
        (
            self.k * eps / d,
            [
                2.0 * self.k * eps * eps * eps * x / d2,
                self.k * (1.0 - ex2) / d2,
            ],
        )
    }

    #[inline]
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        lorentz_curv(self.k, s, q[0], q[1])
    }

    /// Closed form: Theta = k [atan(eps (s - mu)) + atan(eps mu)], Theta_q = F_q(s) - F_q(0).
    #[inline]
    fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        lorentz_antideriv(self.k, s, q[0], q[1]).sub(&lorentz_antideriv(self.k, 0.0, q[0], q[1]))
    }

    #[inline]
    fn angle(&self, s: f64, q: &[f64; 2]) -> f64 {
        self.k * ((q[1] * (s - q[0])).atan() + (q[1] * q[0]).atan())
    }

    /// Theta_q = F_q(s) - F_q(0) with the s = 0 antiderivative jet F(0) computed once per call
    /// (one atan and one division per node), and phi = -F_mu(s), dphi/dq from the same
    /// intermediate values: with x = s - mu, D = 1 + (eps x)^2,
    /// phi = k eps / D, phi_mu = 2 k eps^2 (eps x) / D^2, phi_eps = k (1 - (eps x)^2) / D^2.
    fn eval_nodes(
        &self,
        s: &[f64],
        q: &[f64; 2],
        angle: &mut [Jet<2>],
        curv: &mut [(f64, [f64; 2])],
    ) {
        let (k, mu, eps) = (self.k, q[0], q[1]);
        let base = lorentz_antideriv(k, 0.0, mu, eps);
        for ((&sj, a), c) in s.iter().zip(angle.iter_mut()).zip(curv.iter_mut()) {
            let (jet, phi, g) = lorentz_node(k, mu, eps, &base, sj, f64::atan);
            *a = jet;
            *c = (phi, g);
        }
    }

    /// The same values as [`Lorentzian::eval_nodes`] (to round-off: the atan is
    /// [`crate::fastmath::atan`], within 2 ulp of libm's) in one branch-free loop over the nodes.
    #[inline(always)]
    fn eval_nodes_soa(&self, s: &[f64], q: &[f64; 2], out: &mut NodeJets<2>) {
        let (k, mu, eps) = (self.k, q[0], q[1]);
        let base = lorentz_antideriv(k, 0.0, mu, eps);
        let n = s.len().min(out.len());
        let s = &s[..n];
        let th = &mut out.theta[..n];
        let [tq0, tq1] = &mut out.theta_q;
        let (tq0, tq1) = (&mut tq0[..n], &mut tq1[..n]);
        let [[h00, h01], [h10, h11]] = &mut out.theta_qq;
        let (h00, h01, h10, h11) = (&mut h00[..n], &mut h01[..n], &mut h10[..n], &mut h11[..n]);
        let ph = &mut out.phi[..n];
        let [pq0, pq1] = &mut out.phi_q;
        let (pq0, pq1) = (&mut pq0[..n], &mut pq1[..n]);
        for j in 0..n {
            let (jet, phi, g) = lorentz_node(k, mu, eps, &base, s[j], crate::fastmath::atan);
            th[j] = jet.value;
            tq0[j] = jet.grad[0];
            tq1[j] = jet.grad[1];
            h00[j] = jet.hess[0][0];
            h01[j] = jet.hess[0][1];
            h10[j] = jet.hess[1][0];
            h11[j] = jet.hess[1][1];
            ph[j] = phi;
            pq0[j] = g[0];
            pq1[j] = g[1];
        }
    }

    fn check(&self, q: &[f64; 2]) -> Result<(), RodError> {
        check_mu_eps(q[0], q[1])
    }

    fn has_closed_form_angle(&self) -> bool {
        true
    }

    fn closed_form_peak(&self, q: &[f64; 2], length: f64) -> Option<(f64, f64)> {
        let s = q[0].max(0.0).min(length);
        Some((self.value(s, q), s))
    }
}

/// The Lorentzian with its gain as a third parameter: q = (mu [m], eps [1/m], k [-]),
/// phi = k eps / (1 + (eps (s - mu))^2).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LorentzianGain;

/// Lifts a 2-parameter Lorentzian jet at unit gain to the 3-parameter (mu, eps, k) jet at gain k
/// (phi is linear in k).
#[inline]
fn lift_gain(unit: Jet<2>, k: f64) -> Jet<3> {
    let mut j = Jet::<3>::ZERO;
    j.value = k * unit.value;
    for a in 0..2 {
        j.grad[a] = k * unit.grad[a];
        for b in 0..2 {
            j.hess[a][b] = k * unit.hess[a][b];
        }
        j.hess[a][2] = unit.grad[a];
        j.hess[2][a] = unit.grad[a];
    }
    j.grad[2] = unit.value;
    j
}

/// The 3-coordinate node values from the unit-gain node values of [`lorentz_node`]: Theta
/// jet lifted by [`lift_gain`], phi = k phi_1, dphi/dq = (k phi_1,mu, k phi_1,eps, phi_1).
#[inline(always)]
fn lift_node(unit: (Jet<2>, f64, [f64; 2]), k: f64) -> (Jet<3>, f64, [f64; 3]) {
    let (jet, phi, g) = unit;
    (lift_gain(jet, k), k * phi, [k * g[0], k * g[1], phi])
}

impl CurvatureAnsatz<3> for LorentzianGain {
    fn names(&self) -> [&'static str; 3] {
        ["mu", "eps", "k"]
    }

    #[inline]
    fn value(&self, s: f64, q: &[f64; 3]) -> f64 {
        let x = q[1] * (s - q[0]);
        q[2] * q[1] / (1.0 + x * x)
    }

    #[inline]
    fn value_grad(&self, s: f64, q: &[f64; 3]) -> (f64, [f64; 3]) {
        let (v, g) = Lorentzian { k: 1.0 }.value_grad(s, &[q[0], q[1]]);
        (q[2] * v, [q[2] * g[0], q[2] * g[1], v])
    }

    #[inline]
    fn curvature_jet(&self, s: f64, q: &[f64; 3]) -> Jet<3> {
        lift_gain(lorentz_curv(1.0, s, q[0], q[1]), q[2])
    }

    #[inline]
    fn angle_jet(&self, s: f64, q: &[f64; 3]) -> Jet<3> {
        let unit =
            lorentz_antideriv(1.0, s, q[0], q[1]).sub(&lorentz_antideriv(1.0, 0.0, q[0], q[1]));
        lift_gain(unit, q[2])
    }

    #[inline]
    fn angle(&self, s: f64, q: &[f64; 3]) -> f64 {
        q[2] * ((q[1] * (s - q[0])).atan() + (q[1] * q[0]).atan())
    }

    fn has_closed_form_angle(&self) -> bool {
        true
    }

    fn closed_form_peak(&self, q: &[f64; 3], length: f64) -> Option<(f64, f64)> {
        let s = q[0].max(0.0).min(length);
        Some((self.value(s, q), s))
    }

    /// The unit-gain Lorentzian's batched node values ([`Lorentzian::eval_nodes`]) lifted to
    /// (mu, eps, k): the s = 0 antiderivative once per call, one atan and one division per
    /// node.
    fn eval_nodes(
        &self,
        s: &[f64],
        q: &[f64; 3],
        angle: &mut [Jet<3>],
        curv: &mut [(f64, [f64; 3])],
    ) {
        let (mu, eps, k) = (q[0], q[1], q[2]);
        let base = lorentz_antideriv(1.0, 0.0, mu, eps);
        for ((&sj, a), c) in s.iter().zip(angle.iter_mut()).zip(curv.iter_mut()) {
            let (jet, phi, g) = lift_node(lorentz_node(1.0, mu, eps, &base, sj, f64::atan), k);
            *a = jet;
            *c = (phi, g);
        }
    }

    /// [`LorentzianGain::eval_nodes`] into structure-of-arrays buffers in one branch-free loop
    /// ([`crate::fastmath::atan`]), as [`Lorentzian::eval_nodes_soa`].
    #[inline(always)]
    fn eval_nodes_soa(&self, s: &[f64], q: &[f64; 3], out: &mut NodeJets<3>) {
        let (mu, eps, k) = (q[0], q[1], q[2]);
        let base = lorentz_antideriv(1.0, 0.0, mu, eps);
        let n = s.len().min(out.len());
        let s = &s[..n];
        let th = &mut out.theta[..n];
        let [tq0, tq1, tq2] = &mut out.theta_q;
        let (tq0, tq1, tq2) = (&mut tq0[..n], &mut tq1[..n], &mut tq2[..n]);
        let [[h00, h01, h02], [h10, h11, h12], [h20, h21, h22]] = &mut out.theta_qq;
        let (h00, h01, h02) = (&mut h00[..n], &mut h01[..n], &mut h02[..n]);
        let (h10, h11, h12) = (&mut h10[..n], &mut h11[..n], &mut h12[..n]);
        let (h20, h21, h22) = (&mut h20[..n], &mut h21[..n], &mut h22[..n]);
        let ph = &mut out.phi[..n];
        let [pq0, pq1, pq2] = &mut out.phi_q;
        let (pq0, pq1, pq2) = (&mut pq0[..n], &mut pq1[..n], &mut pq2[..n]);
        for j in 0..n {
            let unit = lorentz_node(1.0, mu, eps, &base, s[j], crate::fastmath::atan);
            let (jet, phi, g) = lift_node(unit, k);
            th[j] = jet.value;
            tq0[j] = jet.grad[0];
            tq1[j] = jet.grad[1];
            tq2[j] = jet.grad[2];
            h00[j] = jet.hess[0][0];
            h01[j] = jet.hess[0][1];
            h02[j] = jet.hess[0][2];
            h10[j] = jet.hess[1][0];
            h11[j] = jet.hess[1][1];
            h12[j] = jet.hess[1][2];
            h20[j] = jet.hess[2][0];
            h21[j] = jet.hess[2][1];
            h22[j] = jet.hess[2][2];
            ph[j] = phi;
            pq0[j] = g[0];
            pq1[j] = g[1];
            pq2[j] = g[2];
        }
    }

    fn check(&self, q: &[f64; 3]) -> Result<(), RodError> {
        check_mu_eps(q[0], q[1])?;
        crate::error::positive("k", q[2])?;
        Ok(())
    }
}

/// Affine curvature kappa(s) = q0 + q1 s (a second family, to show that models are generic;
/// Theta = q0 s + q1 s^2 / 2 in closed form).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AffineCurvature;

impl CurvatureAnsatz<2> for AffineCurvature {
    fn names(&self) -> [&'static str; 2] {
        ["kappa0", "kappa1"]
    }

    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Jet {
            value: q[0] + q[1] * s,
            grad: [1.0, s],
            hess: [[0.0; 2]; 2],
        }
    }

    fn angle_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        Jet {
            value: q[0] * s + 0.5 * q[1] * s * s,
            grad: [s, 0.5 * s * s],
            hess: [[0.0; 2]; 2],
        }
    }

    fn has_closed_form_angle(&self) -> bool {
        true
    }
}

/// Constant curvature kappa(s) = q0 (one parameter).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstantCurvature;

impl CurvatureAnsatz<1> for ConstantCurvature {
    fn names(&self) -> [&'static str; 1] {
        ["kappa0"]
    }

    fn curvature_jet(&self, _s: f64, q: &[f64; 1]) -> Jet<1> {
        Jet {
            value: q[0],
            grad: [1.0],
            hess: [[0.0]],
        }
    }

    fn angle_jet(&self, s: f64, q: &[f64; 1]) -> Jet<1> {
        Jet {
            value: q[0] * s,
            grad: [s],
            hess: [[0.0]],
        }
    }

    fn has_closed_form_angle(&self) -> bool {
        true
    }
}

/// Where [`check_ansatz`] samples an ansatz: a box of coordinates, the arc lengths [0, L], and
/// the pass thresholds.
#[derive(Debug, Clone, PartialEq)]
pub struct AnsatzRanges<const N: usize> {
    /// Lower corner of the box of coordinates (units of q).
    pub q_min: [f64; N],
    /// Upper corner (>= `q_min` componentwise; equal bounds fix a coordinate).
    pub q_max: [f64; N],
    /// Arc lengths are sampled in [0, `length`] [m].
    pub length: f64,
    /// Coordinate points in the box (quasi-random Halton points; default 12). Points that
    /// [`CurvatureAnsatz::check`] refuses are skipped and counted.
    pub q_points: usize,
    /// Arc lengths, evenly spaced from 0 to `length` (default 13).
    pub s_points: usize,
    /// Pass threshold of the finite-difference checks, relative (default 1e-6).
    pub fd_tol: f64,
    /// Pass threshold of the consistency checks, relative (default 1e-9): the single-point
    /// methods against the jets, the angle against the integral of the curvature, the batched
    /// methods against the single-point ones.
    pub exact_tol: f64,
}

impl<const N: usize> AnsatzRanges<N> {
    /// The box [q_min, q_max] and s in [0, length] with the default counts and thresholds.
    /// Errors: a non-finite bound, q_min > q_max in some coordinate, length not > 0.
    pub fn new(q_min: [f64; N], q_max: [f64; N], length: f64) -> Result<Self, RodError> {
        let r = Self {
            q_min,
            q_max,
            length,
            q_points: 12,
            s_points: 13,
            fd_tol: 1e-6,
            exact_tol: 1e-9,
        };
        r.validate()?;
        Ok(r)
    }

    /// See [`AnsatzRanges::new`]; also counts >= 1 and thresholds > 0.
    pub fn validate(&self) -> Result<(), RodError> {
        for i in 0..N {
            crate::error::finite("q_min", self.q_min[i])?;
            crate::error::finite("q_max", self.q_max[i])?;
            if self.q_min[i] > self.q_max[i] {
                return Err(RodError::BadInput {
                    field: "q_min/q_max",
                    reason: format!(
                        "coordinate {i}: q_min = {} > q_max = {}",
                        self.q_min[i], self.q_max[i]
                    ),
                });
            }
        }
        crate::error::positive("length", self.length)?;
        for (field, v) in [("q_points", self.q_points), ("s_points", self.s_points)] {
            if v == 0 {
                return Err(RodError::BadCount {
                    field,
                    value: v,
                    reason: "at least one point",
                });
            }
        }
        crate::error::positive("fd_tol", self.fd_tol)?;
        crate::error::positive("exact_tol", self.exact_tol)?;
        Ok(())
    }
}

/// One line of an [`AnsatzReport`]: one comparison over every sampled (q, s).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckLine {
    /// What was compared.
    pub name: &'static str,
    /// Worst relative error found (infinite for a NaN or an unwritten entry).
    pub worst: f64,
    /// The pass threshold.
    pub tol: f64,
    /// `worst <= tol`.
    pub passed: bool,
    /// Where the worst error was: q, s [m] and the component (e.g. `grad[eps]`).
    pub at: Option<(Vec<f64>, f64, String)>,
    /// Number of values compared.
    pub compared: usize,
}

/// The result of [`check_ansatz`]: one [`CheckLine`] per comparison, readable with `{}`.
///
/// Errors are relative: |supplied - reference| / max(|reference|, 1e-3 S), with S the largest
/// magnitude of that component over the sampled points (or of the differentiated quantity per
/// unit of the coordinate's range, for derivatives), so components that vanish somewhere are
/// judged at their own scale. Finite differences are sixth-order central differences at four
/// steps, 1e-2 to 1.6e-4 of each coordinate's range, and the best agreement counts (a wrong
/// derivative agrees at no step).
#[derive(Debug, Clone, PartialEq)]
pub struct AnsatzReport {
    /// The coordinate names.
    pub names: Vec<&'static str>,
    /// What the ansatz says of its angle ([`CurvatureAnsatz::has_closed_form_angle`]).
    pub closed_form_angle: bool,
    /// Coordinate points sampled, and how many of them [`CurvatureAnsatz::check`] refused.
    pub q_points: usize,
    /// Points refused by the domain check (skipped).
    pub q_outside: usize,
    /// Arc lengths sampled.
    pub s_points: usize,
    /// The rod length [m].
    pub length: f64,
    /// The comparisons.
    pub lines: Vec<CheckLine>,
}

impl AnsatzReport {
    /// True when every comparison passed and at least one point was inside the domain.
    pub fn passed(&self) -> bool {
        self.q_outside < self.q_points && self.lines.iter().all(|l| l.passed)
    }

    /// The line named `name`, if any.
    pub fn line(&self, name: &str) -> Option<&CheckLine> {
        self.lines.iter().find(|l| l.name == name)
    }

    /// The lines that failed.
    pub fn failures(&self) -> Vec<&CheckLine> {
        self.lines.iter().filter(|l| !l.passed).collect()
    }
}

impl std::fmt::Display for AnsatzReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "check_ansatz: {} coordinate(s) ({}), {} angle; {} q points ({} outside the domain), \
             {} arc lengths in [0, {}] m",
            self.names.len(),
            self.names.join(", "),
            if self.closed_form_angle {
                "closed-form"
            } else {
                "quadrature (default)"
            },
            self.q_points,
            self.q_outside,
            self.s_points,
            self.length
        )?;
        writeln!(
            f,
            "  {:<58} {:>10} {:>8}  {:<4}  worst at",
            "check", "worst err", "tol", "ok?"
        )?;
        for l in &self.lines {
            let at = match &l.at {
                Some((q, s, c)) => {
                    let qs: Vec<String> = q.iter().map(|v| format!("{v:.6e}")).collect();
                    format!("{c} at q = ({}), s = {s:.6e} m", qs.join(", "))
                }
                None => String::new(),
            };
            writeln!(
                f,
                "  {:<58} {:>10.2e} {:>8.0e}  {:<4}  {at}",
                l.name,
                l.worst,
                l.tol,
                if l.passed { "pass" } else { "FAIL" }
            )?;
        }
        if self.q_outside == self.q_points {
            writeln!(f, "  no point of the box lies in the ansatz's domain")?;
        }
        write!(
            f,
            "  overall: {}",
            if self.passed() { "PASS" } else { "FAIL" }
        )
    }
}

/// One compared value: the supplied one and its reference candidates (one per finite-difference
/// step; a single one for consistency checks), with the component key and where.
struct Entry {
    key: usize,
    got: f64,
    refs: [f64; 4],
    n_refs: usize,
    at: usize,
    s: f64,
}

/// Collects the entries of one comparison and turns them into a [`CheckLine`].
struct Comparison {
    name: &'static str,
    tol: f64,
    entries: Vec<Entry>,
    /// Per component key: a floor for its scale (the differentiated quantity per unit range).
    floor: Vec<f64>,
    labels: Vec<String>,
}

impl Comparison {
    fn new(name: &'static str, tol: f64, labels: Vec<String>) -> Self {
        let n = labels.len();
        Self {
            name,
            tol,
            entries: Vec::new(),
            floor: vec![0.0; n],
            labels,
        }
    }

    fn push(&mut self, key: usize, got: f64, refs: &[f64], at: usize, s: f64) {
        let mut r = [f64::NAN; 4];
        let n = refs.len().min(4);
        r[..n].copy_from_slice(&refs[..n]);
        self.entries.push(Entry {
            key,
            got,
            refs: r,
            n_refs: n,
            at,
            s,
        });
    }

    fn floor(&mut self, key: usize, v: f64) {
        if v.is_finite() {
            self.floor[key] = self.floor[key].max(v.abs());
        }
    }

    fn finish<const N: usize>(self, qs: &[[f64; N]]) -> CheckLine {
        let mut scale = self.floor.clone();
        for e in &self.entries {
            for &r in &e.refs[..e.n_refs] {
                if r.is_finite() {
                    scale[e.key] = scale[e.key].max(r.abs());
                }
            }
        }
        let mut worst = 0.0f64;
        let mut at = None;
        for e in &self.entries {
            let mut err = f64::INFINITY;
            for &r in &e.refs[..e.n_refs] {
                if !(r.is_finite() && e.got.is_finite()) {
                    continue;
                }
                let den = r.abs().max(1e-3 * scale[e.key]).max(f64::MIN_POSITIVE);
                err = err.min((e.got - r).abs() / den);
            }
            // Both exactly zero (a component that vanishes identically) is agreement.
            if e.got == 0.0 && e.refs[..e.n_refs].iter().all(|&r| r == 0.0) {
                err = 0.0;
            }
            if err > worst || at.is_none() {
                worst = worst.max(err);
                at = Some((qs[e.at].to_vec(), e.s, self.labels[e.key].clone()));
            }
        }
        CheckLine {
            name: self.name,
            worst,
            tol: self.tol,
            passed: worst <= self.tol,
            at: if self.entries.is_empty() { None } else { at },
            compared: self.entries.len(),
        }
    }
}

/// The i-th point (i >= 1) of the Halton sequence in [0, 1)^N.
fn halton<const N: usize>(i: usize) -> [f64; N] {
    const PRIMES: [usize; 24] = [
        2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89,
    ];
    std::array::from_fn(|d| {
        let b = PRIMES[d % PRIMES.len()];
        let mut idx = i + d / PRIMES.len();
        let (mut f, mut r) = (1.0, 0.0);
        while idx > 0 {
            f /= b as f64;
            r += f * (idx % b) as f64;
            idx /= b;
        }
        r
    })
}

/// Sixth-order central difference of `f` along coordinate i at q with step h; None if a
/// stencil point leaves the domain.
fn fd6<A: CurvatureAnsatz<N> + ?Sized, const N: usize, const M: usize>(
    a: &A,
    q: &[f64; N],
    i: usize,
    h: f64,
    f: &impl Fn(&[f64; N]) -> [f64; M],
) -> Option<[f64; M]> {
    const C: [(f64, f64); 6] = [
        (-3.0, -1.0),
        (-2.0, 9.0),
        (-1.0, -45.0),
        (1.0, 45.0),
        (2.0, -9.0),
        (3.0, 1.0),
    ];
    let mut out = [0.0; M];
    for (k, w) in C {
        let mut qq = *q;
        qq[i] += k * h;
        a.check(&qq).ok()?;
        let v = f(&qq);
        for m in 0..M {
            out[m] += w * v[m];
        }
    }
    Some(out.map(|x| x / (60.0 * h)))
}

/// Checks everything a [`CurvatureAnsatz`] implementation supplies, on the box and arc lengths
/// of `ranges`, and reports the worst relative errors ([`AnsatzReport`]; print it with `{}`):
///
/// - `value()` and `value_grad()` against `curvature_jet()`;
/// - the curvature gradient and Hessian against finite differences of phi and dphi/dq;
/// - the angle Theta(s) against an adaptive quadrature of phi over [0, s], and `angle()`
///   against `angle_jet()`;
/// - the angle gradient and Hessian against finite differences of Theta and dTheta/dq;
/// - `eval_nodes` and `eval_nodes_soa` against the single-point methods on a shuffled node set
///   padded with s = 0 entries (the layout the ROM's fused kernel uses; the output buffers
///   start as NaN, so an entry left unwritten fails);
/// - `closed_form_peak`, where the family supplies one: the returned value is phi at the
///   returned point, the point lies on [0, length], and no point of the arc grid has a larger
///   |phi| (this line is reported only for such a family).
///
/// Never panics: NaN or infinite values count as failures, points outside the domain are
/// skipped (and counted).
pub fn check_ansatz<A: CurvatureAnsatz<N> + ?Sized, const N: usize>(
    ansatz: &A,
    ranges: &AnsatzRanges<N>,
) -> AnsatzReport {
    let names = ansatz.names();
    let comp = |what: &str| -> Vec<String> {
        let mut v = vec![what.to_string()];
        v.extend(names.iter().map(|n| format!("{what}_{n}")));
        for a in names {
            for b in names {
                v.push(format!("{what}_{a}{b}"));
            }
        }
        v
    };
    // Component keys: 0 value, 1 + i gradient, 1 + N + a N + b Hessian.
    let kg = |i: usize| 1 + i;
    let kh = |a: usize, b: usize| 1 + N + a * N + b;
    let ok_ranges = ranges.validate().is_ok();
    let width: [f64; N] = std::array::from_fn(|i| {
        let w = ranges.q_max[i] - ranges.q_min[i];
        if w > 0.0 && w.is_finite() {
            w
        } else {
            ranges.q_min[i].abs().max(1.0)
        }
    });
    let n_q = if ok_ranges { ranges.q_points } else { 0 };
    let n_s = if ok_ranges { ranges.s_points } else { 0 };
    let all_q: Vec<[f64; N]> = (1..=n_q)
        .map(|i| {
            let u = halton::<N>(i);
            std::array::from_fn(|d| ranges.q_min[d] + u[d] * (ranges.q_max[d] - ranges.q_min[d]))
        })
        .collect();
    let qs: Vec<[f64; N]> = all_q
        .iter()
        .copied()
        .filter(|q| ansatz.check(q).is_ok())
        .collect();
    let ss: Vec<f64> = (0..n_s)
        .map(|j| {
            if n_s == 1 {
                ranges.length
            } else {
                ranges.length * (j as f64 / (n_s - 1) as f64)
            }
        })
        .collect();
    let steps = [1e-2, 2.5e-3, 6.25e-4, 1.5625e-4];
    let (ft, et) = (ranges.fd_tol, ranges.exact_tol);
    let mut c_value = Comparison::new(
        "curvature: value() = curvature_jet().value",
        et,
        comp("phi"),
    );
    let mut c_vgrad = Comparison::new(
        "curvature: value_grad() = curvature_jet() (value, gradient)",
        et,
        comp("phi"),
    );
    let mut c_grad = Comparison::new(
        "curvature: gradient vs finite differences of phi",
        ft,
        comp("phi"),
    );
    let mut c_hess = Comparison::new(
        "curvature: Hessian vs finite differences of the gradient",
        ft,
        comp("phi"),
    );
    let mut c_theta = Comparison::new(
        "angle: Theta(s) vs adaptive quadrature of phi on [0, s]",
        et,
        comp("Theta"),
    );
    let mut c_angle = Comparison::new("angle: angle() = angle_jet().value", et, comp("Theta"));
    let mut c_tgrad = Comparison::new(
        "angle: gradient vs finite differences of Theta",
        ft,
        comp("Theta"),
    );
    let mut c_thess = Comparison::new(
        "angle: Hessian vs finite differences of the gradient",
        ft,
        comp("Theta"),
    );
    let mut c_nodes = Comparison::new(
        "batched: eval_nodes vs single-point (shuffled, padded)",
        et,
        comp("node"),
    );
    let mut c_soa = Comparison::new(
        "batched: eval_nodes_soa vs single-point (shuffled, padded)",
        et,
        comp("node"),
    );
    // Labels of the batched comparisons: Theta jet then (phi, dphi/dq).
    let mut node_labels = comp("Theta");
    node_labels.push("phi".into());
    node_labels.extend(names.iter().map(|n| format!("phi_{n}")));
    c_nodes.labels = node_labels.clone();
    c_soa.labels = node_labels;
    c_nodes.floor = vec![0.0; c_nodes.labels.len()];
    c_soa.floor = vec![0.0; c_soa.labels.len()];
    let curv = |q: &[f64; N], s: f64| ansatz.curvature_jet(s, q);
    // The closed-form peak (if the family has one): the signed value is phi at s*, s* lies on
    // the arm, and no point of the arc grid has a larger |phi| (got = the larger of the two,
    // reference = |phi(s*)|, so a grid point that beats s* is an error).
    let mut c_peak = Comparison::new(
        "peak: closed_form_peak vs phi(s*) and the largest |phi| on the arc grid",
        et,
        vec!["phi(s*)".to_string(), "max |phi|".to_string()],
    );
    for (iq, q) in qs.iter().enumerate() {
        let Some((phi_p, s_p)) = ansatz.closed_form_peak(q, ranges.length) else {
            continue;
        };
        let on_arm = (0.0..=ranges.length).contains(&s_p);
        let at = if on_arm {
            ansatz.value(s_p, q)
        } else {
            f64::NAN
        };
        c_peak.push(0, phi_p, &[at], iq, s_p);
        let grid_max = ss
            .iter()
            .fold(0.0f64, |m, &s| m.max(ansatz.value(s, q).abs()));
        c_peak.push(1, grid_max.max(at.abs()), &[at.abs()], iq, s_p);
    }
    for (iq, q) in qs.iter().enumerate() {
        for &s in &ss {
            let j = curv(q, s);
            // Single-point parts of the curvature.
            c_value.push(0, ansatz.value(s, q), &[j.value], iq, s);
            let (v, g) = ansatz.value_grad(s, q);
            c_vgrad.push(0, v, &[j.value], iq, s);
            for i in 0..N {
                c_vgrad.push(kg(i), g[i], &[j.grad[i]], iq, s);
            }
            // Curvature derivatives by finite differences.
            for i in 0..N {
                let mut fd_v = [f64::NAN; 4];
                let mut fd_g = [[f64::NAN; N]; 4];
                for (m, &st) in steps.iter().enumerate() {
                    let h = st * width[i];
                    if let Some(d) = fd6(ansatz, q, i, h, &|qq| [curv(qq, s).value]) {
                        fd_v[m] = d[0];
                    }
                    if let Some(d) = fd6(ansatz, q, i, h, &|qq| curv(qq, s).grad) {
                        fd_g[m] = d;
                    }
                }
                c_grad.push(kg(i), j.grad[i], &fd_v, iq, s);
                c_grad.floor(kg(i), j.value / width[i]);
                for a in 0..N {
                    let refs: Vec<f64> = fd_g.iter().map(|d| d[a]).collect();
                    c_hess.push(kh(a, i), j.hess[a][i], &refs, iq, s);
                    c_hess.floor(kh(a, i), j.grad[a] / width[i]);
                }
            }
            // The angle.
            let th = ansatz.angle_jet(s, q);
            let quad = integrate_jet_adaptive(|x| curv(q, x), 0.0, s, ANGLE_JET_TOL);
            c_theta.push(0, th.value, &[quad.value], iq, s);
            c_theta.floor(0, j.value * ranges.length);
            c_angle.push(0, ansatz.angle(s, q), &[th.value], iq, s);
            for i in 0..N {
                let mut fd_v = [f64::NAN; 4];
                let mut fd_g = [[f64::NAN; N]; 4];
                for (m, &st) in steps.iter().enumerate() {
                    let h = st * width[i];
                    if let Some(d) = fd6(ansatz, q, i, h, &|qq| [ansatz.angle_jet(s, qq).value]) {
                        fd_v[m] = d[0];
                    }
                    if let Some(d) = fd6(ansatz, q, i, h, &|qq| ansatz.angle_jet(s, qq).grad) {
                        fd_g[m] = d;
                    }
                }
                c_tgrad.push(kg(i), th.grad[i], &fd_v, iq, s);
                c_tgrad.floor(kg(i), th.value / width[i]);
                for a in 0..N {
                    let refs: Vec<f64> = fd_g.iter().map(|d| d[a]).collect();
                    c_thess.push(kh(a, i), th.hess[a][i], &refs, iq, s);
                    c_thess.floor(kh(a, i), th.grad[a] / width[i]);
                }
            }
        }
        // Batched methods on a shuffled node set padded with s = 0 (the fused kernel's layout).
        let mut nodes: Vec<f64> = ss.clone();
        nodes.extend((0..n_s).map(|k| ranges.length * halton::<1>(k + 7 * iq + 1)[0]));
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ (iq as u64);
        for k in (1..nodes.len()).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            nodes.swap(k, (state % (k as u64 + 1)) as usize);
        }
        let padded = nodes.len().div_ceil(8) * 8 + 8;
        nodes.resize(padded, 0.0);
        let mut angle = vec![
            Jet::<N> {
                value: f64::NAN,
                grad: [f64::NAN; N],
                hess: [[f64::NAN; N]; N],
            };
            padded
        ];
        let mut cv = vec![(f64::NAN, [f64::NAN; N]); padded];
        ansatz.eval_nodes(&nodes, q, &mut angle, &mut cv);
        let mut soa = NodeJets::<N>::new(padded);
        for v in soa
            .theta
            .iter_mut()
            .chain(soa.phi.iter_mut())
            .chain(soa.theta_q.iter_mut().flatten())
            .chain(soa.phi_q.iter_mut().flatten())
            .chain(soa.theta_qq.iter_mut().flatten().flatten())
        {
            *v = f64::NAN;
        }
        ansatz.eval_nodes_soa(&nodes, q, &mut soa);
        let kphi = 1 + N + N * N;
        for (jn, &s) in nodes.iter().enumerate() {
            let th = ansatz.angle_jet(s, q);
            let (phi, g) = ansatz.value_grad(s, q);
            let soa_th = Jet::<N> {
                value: soa.theta[jn],
                grad: std::array::from_fn(|i| soa.theta_q[i][jn]),
                hess: std::array::from_fn(|a| std::array::from_fn(|b| soa.theta_qq[a][b][jn])),
            };
            let soa_cv = (
                soa.phi[jn],
                std::array::from_fn::<f64, N, _>(|i| soa.phi_q[i][jn]),
            );
            for (c, (aj, (cphi, cg))) in [
                (&mut c_nodes, (angle[jn], cv[jn])),
                (&mut c_soa, (soa_th, soa_cv)),
            ] {
                c.push(0, aj.value, &[th.value], iq, s);
                c.push(kphi, cphi, &[phi], iq, s);
                for i in 0..N {
                    c.push(kg(i), aj.grad[i], &[th.grad[i]], iq, s);
                    c.push(kphi + 1 + i, cg[i], &[g[i]], iq, s);
                    for b in 0..N {
                        c.push(kh(i, b), aj.hess[i][b], &[th.hess[i][b]], iq, s);
                    }
                }
            }
        }
    }
    let mut lines = vec![
        c_value.finish(&qs),
        c_vgrad.finish(&qs),
        c_grad.finish(&qs),
        c_hess.finish(&qs),
        c_theta.finish(&qs),
        c_angle.finish(&qs),
        c_tgrad.finish(&qs),
        c_thess.finish(&qs),
        c_nodes.finish(&qs),
        c_soa.finish(&qs),
    ];
    if !c_peak.entries.is_empty() {
        lines.push(c_peak.finish(&qs));
    }
    AnsatzReport {
        names: names.to_vec(),
        closed_form_angle: ansatz.has_closed_form_angle(),
        q_points: n_q,
        q_outside: n_q - qs.len(),
        s_points: n_s,
        length: ranges.length,
        lines,
    }
}

#[cfg(test)]
mod eval_nodes_tests {
    use super::*;

    /// Component-wise: |a - b| <= tol (|b| + 1e-2 scale) (scale: the component's largest
    /// magnitude over the rod, the size of the terms that cancel near s = 0).
    fn jet_close<const N: usize>(a: &Jet<N>, b: &Jet<N>, scale: &Jet<N>, tol: f64) -> bool {
        let ok = |x: f64, y: f64, s: f64| (x - y).abs() <= tol * (y.abs() + 1e-2 * s);
        let mut good = ok(a.value, b.value, scale.value);
        for i in 0..N {
            good &= ok(a.grad[i], b.grad[i], scale.grad[i]);
            for j in 0..N {
                good &= ok(a.hess[i][j], b.hess[i][j], scale.hess[i][j]);
            }
        }
        good
    }

    fn check_batched<A: CurvatureAnsatz<N>, const N: usize>(a: &A, q: &[f64; N], tol: f64) {
        let s: Vec<f64> = (0..=40).map(|i| 0.2 * i as f64 / 40.0).collect();
        let mut angle = vec![Jet::<N>::ZERO; s.len()];
        let mut curv = vec![(0.0, [0.0; N]); s.len()];
        a.eval_nodes(&s, q, &mut angle, &mut curv);
        // The structure-of-arrays form must hold the same values (read back into jets).
        let mut soa = NodeJets::<N>::new(s.len());
        a.eval_nodes_soa(&s, q, &mut soa);
        let soa_angle: Vec<Jet<N>> = (0..s.len())
            .map(|j| Jet {
                value: soa.theta[j],
                grad: std::array::from_fn(|i| soa.theta_q[i][j]),
                hess: std::array::from_fn(|i| std::array::from_fn(|b| soa.theta_qq[i][b][j])),
            })
            .collect();
        let soa_curv: Vec<(f64, [f64; N])> = (0..s.len())
            .map(|j| (soa.phi[j], std::array::from_fn(|i| soa.phi_q[i][j])))
            .collect();
        let refs: Vec<Jet<N>> = s.iter().map(|&x| a.angle_jet(x, q)).collect();
        let mut scale = Jet::<N>::ZERO;
        for r in &refs {
            scale.value = scale.value.max(r.value.abs());
            for i in 0..N {
                scale.grad[i] = scale.grad[i].max(r.grad[i].abs());
                for j in 0..N {
                    scale.hess[i][j] = scale.hess[i][j].max(r.hess[i][j].abs());
                }
            }
        }
        for (angle, curv) in [(&angle, &curv), (&soa_angle, &soa_curv)] {
            for (j, &x) in s.iter().enumerate() {
                assert!(
                    jet_close(&angle[j], &refs[j], &scale, tol),
                    "angle jet at s = {x}"
                );
                let (phi, g) = a.value_grad(x, q);
                assert!((curv[j].0 - phi).abs() <= tol * phi.abs(), "phi at s = {x}");
                for i in 0..N {
                    assert!(
                        (curv[j].1[i] - g[i]).abs() <= tol * (g[i].abs() + 1e-12 * phi.abs()),
                        "phi_q at s = {x}"
                    );
                }
            }
        }
    }

    #[test]
    fn lorentzian_batched_matches_single_point() {
        let a = Lorentzian::new(1.2).unwrap();
        for q in [[0.118, 56.6], [0.0, 120.0], [-0.03, 3.0], [0.25, 800.0]] {
            check_batched(&a, &q, 1e-12);
        }
    }

    #[test]
    fn lorentzian_gain_batched_matches_single_point() {
        for q in [[0.1, 41.3, 1.3], [0.0, 120.0, 0.7], [0.25, 800.0, 2.0]] {
            check_batched(&LorentzianGain, &q, 1e-12);
        }
    }

    #[test]
    fn default_batched_is_the_single_point_methods() {
        check_batched(&AffineCurvature, &[8.0, -20.0], 0.0);
        check_batched(&ConstantCurvature, &[3.0], 0.0);
    }
}
