//! Curvature ansatz: an N-parameter family of curvature profiles phi(s; q), its integral
//! Theta(s; q) = int_0^s phi(sigma; q) d sigma, and their q-derivatives.
//!
//! The paper's family (eq. fn-phi) is [`Lorentzian`]: phi(s; mu, eps) = k eps / (1 + (eps (s -
//! mu))^2) with a fixed gain k, every derivative of the Appendix ("Rod model") in closed form.
//! [`LorentzianGain`] is the same profile with the gain k as a third parameter (used by the fit
//! with `--fit-k`).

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

/// An N-parameter curvature family phi(s; q) [1/m], s in [0, L0] [m].
///
/// Implementors give the curvature and its q-derivatives ([`CurvatureAnsatz::curvature_jet`]);
/// the integral Theta(s; q) = int_0^s phi and its q-derivatives ([`CurvatureAnsatz::angle_jet`])
/// default to Gauss-Legendre quadrature of the curvature jet and should be overridden where a
/// closed form exists. Models (the ROM) and the fit see only this trait.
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

    /// Theta(s; q) [rad].
    fn angle(&self, s: f64, q: &[f64; N]) -> f64 {
        self.angle_jet(s, q).value
    }

    /// Batched evaluation at the nodes `s` [m] (for models that sweep a quadrature rule once
    /// per right-hand side): `angle[j]` = [`CurvatureAnsatz::angle_jet`] at `s[j]` (Theta
    /// [rad] and its q-derivatives) and `curv[j]` = [`CurvatureAnsatz::value_grad`] at `s[j]`
    /// (phi [1/m] and dphi/dq). Only the first `min(s.len(), angle.len(), curv.len())` entries
    /// are written.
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
    /// `out.phi[j]`, `out.phi_q[i][j]` the curvature and its gradient.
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

impl CurvatureAnsatz<3> for LorentzianGain {
    fn names(&self) -> [&'static str; 3] {
        ["mu", "eps", "k"]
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
    fn default_batched_is_the_single_point_methods() {
        check_batched(&AffineCurvature, &[8.0, -20.0], 0.0);
        check_batched(&ConstantCurvature, &[3.0], 0.0);
        check_batched(&LorentzianGain, &[0.1, 40.0, 1.3], 0.0);
    }
}
