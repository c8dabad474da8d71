//! The ROM's exact Jacobian: df/dy of the Euler-Lagrange first-order system
//! y = (q, qdot, W_d / E_ref, W_m / E_ref) ([`RomSystem`]), and df/dw with respect to the
//! stiffening wave's time inputs w = (alpha(t), alpha'(t), beta(t), beta'(t)), by forward-mode
//! dual numbers (`num-dual`) through the same readable reference passes that define the model
//! ([`crate::model`]: one generic code path, instantiated at f64 for the reference and at dual
//! numbers here).
//!
//! **What is differentiated.** With M(q) qddot = Q(t, q, qdot) (Q = -(h + dV^e/dq + dV^r/dq +
//! dD_d/dqdot + dD_l/dqdot)),
//!
//! ```text
//! f(t, y) = ( qdot,  M(q)^{-1} Q(t, q, qdot),  P_diss(q, qdot) / E_ref,  P_musc(t, q) / E_ref )
//! df/dy = [ 0            I            0 0 ]
//!         [ d qddot/dq   d qddot/dqdot 0 0 ]      d qddot/dx = M^{-1} (dQ/dx - (dM/dx) qddot)
//!         [ dP_diss/dq   dP_diss/dqdot 0 0 ] / E_ref
//!         [ dP_musc/dq   0             0 0 ] / E_ref
//! ```
//!
//! of the discrete model (the quadrature sums of the reference passes; the fused kernel that
//! integrates runs agrees with them to ~1e-12). Three dual evaluations give it: the
//! configuration and velocity sweeps with q dual (N directions), the velocity sweep with qdot
//! dual (N directions), and — for df/dw — the configuration sweep with the activation dual
//! (4 directions); M x = Q is solved in dual arithmetic. Through q, the sweeps need the
//! derivative of the ansatz's Theta_qq, i.e. its third q-derivatives: [`ThirdOrderAnsatz`]
//! (closed forms for the built-in families, central differences as the documented fallback for
//! a user ansatz).
//!
//! **The activation inputs.** For the stiffening wave u(s, t) = beta(t) / (1 + exp(a (s -
//! alpha(t)))) the right-hand side depends on t only through u and du/dt at the nodes, so
//! through w = (alpha, alpha', beta, beta') at that t: with f = 1 / (1 + exp(a (s - alpha))),
//! u = beta f, du/dt = beta' f + beta a alpha' f (1 - f). beta is clamped into [0, 1] by the
//! law: outside, its derivatives (and those of beta') are 0 — the one-sided choice of the
//! clamp. [`RomJacobian::wave_inputs`] gives df/dw.
//!
//! **Control parameters.** For a schedule family with parameters p (knots of a piecewise-linear
//! alpha, a constant beta0, the speed v0 of alpha = v0 t, ...), the chain rule gives
//!
//! ```text
//! df/dp (t, y) = df/dalpha  dalpha(t)/dp + df/dalpha' dalpha'(t)/dp
//!              + df/dbeta   dbeta(t)/dp  + df/dbeta'  dbeta'(t)/dp
//! ```
//!
//! e.g. alpha = a0 + a1 t: d/da0 = df/dalpha, d/da1 = t df/dalpha + df/dalpha'; and the
//! sensitivity S = dy/dp of a run solves S' = (df/dy) S + df/dp, S(0) = dy0/dp.
//!
//! **The drag's kink.** |v| v is differentiable with derivative 2 |v|, 0 at v = 0 (its second
//! derivative jumps there). A dual |v| takes the sign of v's value (num-dual: -1 at v = 0), and
//! that factor multiplies v = 0, so the Jacobian is the derivative 2 |v| on both sides of every
//! kink — no one-sided error, only a kink in the Jacobian itself (which a Newton iteration
//! tolerates).
//!
//! **The fast path.** [`RomJacobian::state_and_inputs`] gives df/dy and df/dw together from
//! one fused-kernel evaluation and a hand-written tangent of it, in the kernel's own
//! structure-of-arrays buffers (the product rule through the node quantities, the kernel's
//! cumulative map for the differentiated integrands, sums factored through the kernel's
//! per-node force vectors; vectorised with runtime instruction-set dispatch,
//! `kernel::tangent`): about 17 us, the right-hand side included
//! ([`RomJacobian::rhs_state_and_inputs`]), against 58 + 30 us for the two dual evaluations
//! on the bend-propagation scenario's 16 x 8 rule (one core; the first, f64-reference
//! tangent took about 25 us without the right-hand side). It is what the forward
//! sensitivities of `control` and the implicit methods ([`RomWithJacobian`]) call; the dual
//! passes stay the reference, and
//! `tests/jacobian.rs` checks the two agree to rounding on every built-in family and a user
//! ansatz (worst seen 4e-14 of the column-scaled row).
//!
//! Only the Euler-Lagrange form is covered ([`JacobianError::Form`] for the Hamiltonian one).

use crate::config::EquationForm;
use crate::dynamics::{Fault, RomSystem};
use crate::kernel::tangent::WaveInputs;
use crate::model::{
    configuration_sweep, velocity_sweep, ConfigTerms, RomModel, RomScalar, Sweep, Sweeps,
    VelocityTerms,
};
use drag_muscle::{ActivationLaw, StiffeningWave};
use nalgebra::SVector;
use num_dual::{Derivative, DualNum, DualSVec64};
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};
use rod_core::integrate::{JacobianMatrix, OdeSystem};
use rod_core::quadrature::PanelCumulator;

/// A tensor of third derivatives d^3 f / dq_a dq_b dq_c, indexed [a][b][c] (symmetric).
pub type Third<const N: usize> = [[[f64; N]; N]; N];

/// What the exact ROM Jacobian needs from an ansatz beyond its jets: third q-derivatives of
/// the angle Theta (closed-form families) and of the curvature phi (the quadrature-Theta path,
/// where Theta_qqq = int_0^s phi_qqq).
///
/// Both methods have a **finite-difference default**: central differences of the analytic
/// Hessians ([`CurvatureAnsatz::angle_jet`], [`CurvatureAnsatz::curvature_jet`]), fourth order
/// with steps h and 2h, h = 1e-5 max(|q_c|, 1e-3) in coordinate c: accurate to ~1e-9
/// relative for smooth families whose features are wider than ~1000 h (enough for Newton
/// iterations and for the tests' 1e-6), not exact. (The step was 1e-4 until the Jacobian
/// test found a sharp bend — the Lorentzian at eps = 235 1/m, eps' = -364 1/(m s), where the
/// Coriolis term's Theta_qqq[qdot, qdot] dominates — at which the stencil's truncation
/// reached 1e-6 of the Jacobian's norm; at 1e-5 the rounding, ~1e-16 / h relative, is still
/// far below it.) A user ansatz opts in with an empty
/// `impl ThirdOrderAnsatz<N> for MyAnsatz {}` and gets the differences; the built-in families
/// override them with closed forms (exact).
pub trait ThirdOrderAnsatz<const N: usize>: CurvatureAnsatz<N> {
    /// d^3 Theta / dq_a dq_b dq_c at s [m] (default: central differences of the angle jet's
    /// Hessian; used only when [`CurvatureAnsatz::has_closed_form_angle`] is true).
    fn angle_third(&self, s: f64, q: &[f64; N]) -> Third<N> {
        third_by_differences(q, |qq| self.angle_jet(s, qq).hess)
    }
    /// d^3 phi / dq_a dq_b dq_c at s [m] (default: central differences of the curvature jet's
    /// Hessian; used only on the quadrature-Theta path).
    fn curvature_third(&self, s: f64, q: &[f64; N]) -> Third<N> {
        third_by_differences(q, |qq| self.curvature_jet(s, qq).hess)
    }
    /// phi_qq and, with `closed`, Theta_qqq (else phi_qqq) at all the nodes `s` [m] at once,
    /// in structure-of-arrays layout (n = s.len()): `phqq[(a N + b) n + j]` and
    /// `third[((a N + b) N + c) n + j]` — the batch the Jacobian's fast path reads. Default:
    /// [`CurvatureAnsatz::curvature_jet`]'s Hessian and [`ThirdOrderAnsatz::angle_third`] /
    /// [`ThirdOrderAnsatz::curvature_third`] node by node; the Lorentzian overrides it with a
    /// branch-free loop (the same closed forms). Buffers shorter than N^2 n / N^3 n are left
    /// as they are.
    fn node_hessians_and_thirds(
        &self,
        s: &[f64],
        q: &[f64; N],
        closed: bool,
        phqq: &mut [f64],
        third: &mut [f64],
    ) {
        hessians_and_thirds_by_node(self, s, q, closed, phqq, third);
    }
}

/// [`ThirdOrderAnsatz::node_hessians_and_thirds`] node by node through the scalar methods.
fn hessians_and_thirds_by_node<A: ThirdOrderAnsatz<N> + ?Sized, const N: usize>(
    ansatz: &A,
    s: &[f64],
    q: &[f64; N],
    closed: bool,
    phqq: &mut [f64],
    third: &mut [f64],
) {
    let n = s.len();
    if phqq.len() < N * N * n || third.len() < N * N * N * n {
        return;
    }
    for (j, &x) in s.iter().enumerate() {
        let h = ansatz.curvature_jet(x, q).hess;
        let t3 = if closed {
            ansatz.angle_third(x, q)
        } else {
            ansatz.curvature_third(x, q)
        };
        for a in 0..N {
            for b in 0..N {
                phqq[(a * N + b) * n + j] = h[a][b];
                for c in 0..N {
                    third[((a * N + b) * N + c) * n + j] = t3[a][b][c];
                }
            }
        }
    }
}

/// Fourth-order central differences (steps h and 2h) in each coordinate c of a
/// Hessian-valued function, symmetrised.
fn third_by_differences<const N: usize>(
    q: &[f64; N],
    hess: impl Fn(&[f64; N]) -> [[f64; N]; N],
) -> Third<N> {
    let mut t = [[[0.0; N]; N]; N];
    for c in 0..N {
        let h = 1e-5 * q[c].abs().max(1e-3);
        let at = |x: f64| {
            let mut qq = *q;
            qq[c] += x;
            hess(&qq)
        };
        let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
        for a in 0..N {
            for b in 0..N {
                t[a][b][c] = (8.0 * (p1[a][b] - m1[a][b]) - (p2[a][b] - m2[a][b])) / (12.0 * h);
            }
        }
    }
    // Symmetrise over the permutations (the exact tensor is symmetric).
    let mut s = [[[0.0; N]; N]; N];
    for a in 0..N {
        for b in 0..N {
            for c in 0..N {
                s[a][b][c] =
                    (t[a][b][c] + t[a][c][b] + t[b][a][c] + t[b][c][a] + t[c][a][b] + t[c][b][a])
                        / 6.0;
            }
        }
    }
    s
}

/// The Lorentzian's -2 k x^3 (1 - 3 (eps x)^2) / (1 + (eps x)^2)^3 = d^3/deps^3 of
/// k atan(eps x), x = s - mu.
fn lorentz_eps3(k: f64, x: f64, eps: f64) -> f64 {
    let u2 = eps * eps * x * x;
    let d = 1.0 + u2;
    -2.0 * k * x * x * x * (1.0 - 3.0 * u2) / (d * d * d)
}

impl ThirdOrderAnsatz<2> for Lorentzian {
    /// Theta = F(s) - F(0), F = k atan(eps (s - mu)), F_mu = -phi: so Theta_mu,ab =
    /// -(phi_ab(s) - phi_ab(0)) for every (a, b), and Theta_eps,eps,eps from
    /// d^3F/deps^3 = -2 k x^3 (1 - 3 (eps x)^2) / (1 + (eps x)^2)^3.
    fn angle_third(&self, s: f64, q: &[f64; 2]) -> Third<2> {
        let hs = self.curvature_jet(s, q).hess;
        let h0 = self.curvature_jet(0.0, q).hess;
        let (mu, eps) = (q[0], q[1]);
        let e3 = lorentz_eps3(self.k, s - mu, eps) - lorentz_eps3(self.k, -mu, eps);
        let m = |a: usize, b: usize| -(hs[a][b] - h0[a][b]);
        let mut t = [[[0.0; 2]; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    let idx = [a, b, c];
                    // An index that is mu: the Hessian of -phi in the other two.
                    t[a][b][c] = match idx.iter().position(|&i| i == 0) {
                        None => e3,
                        Some(p) => {
                            let (x, y) = match p {
                                0 => (b, c),
                                1 => (a, c),
                                _ => (a, b),
                            };
                            m(x, y)
                        }
                    };
                }
            }
        }
        t
    }

    /// The closed forms of [`Lorentzian::angle_third`] and the curvature Hessian node by
    /// node in one branch-free loop (phi_qq at s = 0 and d^3F/deps^3 at s = 0 once); the
    /// quadrature-Theta path (`closed` false) is the default's.
    fn node_hessians_and_thirds(
        &self,
        s: &[f64],
        q: &[f64; 2],
        closed: bool,
        phqq: &mut [f64],
        third: &mut [f64],
    ) {
        let n = s.len();
        if !closed || phqq.len() < 4 * n || third.len() < 8 * n {
            hessians_and_thirds_by_node(self, s, q, closed, phqq, third);
            return;
        }
        let (k, mu, eps) = (self.k, q[0], q[1]);
        let h0 = self.curvature_jet(0.0, q).hess;
        let e0 = lorentz_eps3(k, -mu, eps);
        let (p00, rest) = phqq[..4 * n].split_at_mut(n);
        let (p01, rest) = rest.split_at_mut(n);
        let (p10, p11) = rest.split_at_mut(n);
        let t = &mut third[..8 * n];
        for j in 0..n {
            let h = self.curvature_jet(s[j], q).hess;
            p00[j] = h[0][0];
            p01[j] = h[0][1];
            p10[j] = h[1][0];
            p11[j] = h[1][1];
            let m00 = -(h[0][0] - h0[0][0]);
            let m01 = -(h[0][1] - h0[0][1]);
            let m11 = -(h[1][1] - h0[1][1]);
            let e3 = lorentz_eps3(k, s[j] - mu, eps) - e0;
            // [a][b][c] at ((a 2 + b) 2 + c) n: an index that is mu gives the Hessian of
            // -phi in the other two (angle_third's rule), all eps d^3F/deps^3.
            t[j] = m00;
            t[n + j] = m01;
            t[2 * n + j] = m01;
            t[3 * n + j] = m11;
            t[4 * n + j] = m01;
            t[5 * n + j] = m11;
            t[6 * n + j] = m11;
            t[7 * n + j] = e3;
        }
    }
}

impl ThirdOrderAnsatz<3> for LorentzianGain {
    /// Theta = k Theta_1(mu, eps): k times the unit-gain tensor in (mu, eps), the unit-gain
    /// Hessian where one index is k, 0 where two or more are.
    fn angle_third(&self, s: f64, q: &[f64; 3]) -> Third<3> {
        let unit = Lorentzian { k: 1.0 };
        let q2 = [q[0], q[1]];
        let t1 = unit.angle_third(s, &q2);
        let h1 = unit.angle_jet(s, &q2).hess;
        let mut t = [[[0.0; 3]; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                for c in 0..3 {
                    let idx = [a, b, c];
                    let nk = idx.iter().filter(|&&i| i == 2).count();
                    t[a][b][c] = match nk {
                        0 => q[2] * t1[a][b][c],
                        1 => {
                            let o: Vec<usize> = idx.into_iter().filter(|&i| i != 2).collect();
                            h1[o[0]][o[1]]
                        }
                        _ => 0.0,
                    };
                }
            }
        }
        t
    }
}

impl ThirdOrderAnsatz<2> for AffineCurvature {
    /// Linear in q: zero.
    fn angle_third(&self, _s: f64, _q: &[f64; 2]) -> Third<2> {
        [[[0.0; 2]; 2]; 2]
    }
    /// Linear in q: zero.
    fn curvature_third(&self, _s: f64, _q: &[f64; 2]) -> Third<2> {
        [[[0.0; 2]; 2]; 2]
    }
}

impl ThirdOrderAnsatz<1> for ConstantCurvature {
    /// Linear in q: zero.
    fn angle_third(&self, _s: f64, _q: &[f64; 1]) -> Third<1> {
        [[[0.0]]]
    }
    /// Linear in q: zero.
    fn curvature_third(&self, _s: f64, _q: &[f64; 1]) -> Third<1> {
        [[[0.0]]]
    }
}

/// A dual number with value `re` and derivative components `eps`.
#[inline]
fn dual<const K: usize>(re: f64, eps: [f64; K]) -> DualSVec64<K> {
    DualSVec64::new(re, Derivative::some(SVector::from(eps)))
}

/// Derivative component i of x (0 when x carries none).
#[inline]
fn eps_of<const K: usize>(x: &DualSVec64<K>, i: usize) -> f64 {
    x.eps.0.as_ref().map_or(0.0, |v| v[i])
}

impl<const K: usize> RomScalar for DualSVec64<K> {
    fn sin_cos_batch(theta: &[Self], sin: &mut [Self], cos: &mut [Self]) {
        for ((x, s), c) in theta.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
            let (a, b) = x.sin_cos();
            *s = a;
            *c = b;
        }
    }

    fn cumulate<const M: usize>(
        cum: &PanelCumulator,
        values: &[[[Self; 2]; M]],
        out: &mut [[[Self; 2]; M]],
        scratch: &mut [Vec<[[f64; 2]; M]>; 2],
    ) {
        let n = values.len();
        let [inp, res] = scratch;
        inp.resize(n, [[0.0; 2]; M]);
        res.resize(n, [[0.0; 2]; M]);
        // Component 0 is the value, 1..=K the derivative components.
        for comp in 0..=K {
            for (dst, v) in inp.iter_mut().zip(values) {
                for m in 0..M {
                    for x in 0..2 {
                        dst[m][x] = if comp == 0 {
                            v[m][x].re
                        } else {
                            eps_of(&v[m][x], comp - 1)
                        };
                    }
                }
            }
            cum.cumulate(inp, res);
            for (o, r) in out.iter_mut().zip(res.iter()) {
                for m in 0..M {
                    for x in 0..2 {
                        if comp == 0 {
                            o[m][x] = dual(r[m][x], [0.0; K]);
                        } else if let Some(e) = o[m][x].eps.0.as_mut() {
                            e[comp - 1] = r[m][x];
                        }
                    }
                }
            }
        }
    }
}

/// Solves M x = b by Gaussian elimination with partial pivoting on the values (dual
/// arithmetic: the derivative of x is M^{-1} (db - dM x)). None if a pivot vanishes.
fn solve_dual<T: RomScalar, const N: usize>(mut m: [[T; N]; N], mut b: [T; N]) -> Option<[T; N]> {
    for k in 0..N {
        let mut p = k;
        for i in k + 1..N {
            if m[i][k].re().abs() > m[p][k].re().abs() {
                p = i;
            }
        }
        let pivot = m[p][k].re().abs();
        if pivot == 0.0 || pivot.is_nan() {
            return None;
        }
        m.swap(p, k);
        b.swap(p, k);
        for i in k + 1..N {
            let f = m[i][k] / m[k][k];
            for j in k..N {
                let d = f * m[k][j];
                m[i][j] -= d;
            }
            let d = f * b[k];
            b[i] -= d;
        }
    }
    for k in (0..N).rev() {
        let mut s = b[k];
        for j in k + 1..N {
            s -= m[k][j] * b[j];
        }
        b[k] = s / m[k][k];
    }
    Some(b)
}

/// Why a Jacobian could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum JacobianError {
    /// The exact Jacobian covers the Euler-Lagrange form only.
    #[error("the exact ROM Jacobian covers the Euler-Lagrange form only, not {form:?}")]
    Form {
        /// The system's form.
        form: EquationForm,
    },
    /// df/d(alpha, alpha', beta, beta') needs the stiffening-wave activation.
    #[error("df/d(alpha, alpha', beta, beta') needs the stiffening-wave activation, the run has {activation}")]
    NotAWave {
        /// The activation the run has (`none` or `custom`).
        activation: &'static str,
    },
    /// `y` or the output has the wrong length.
    #[error("`{field}` has length {got}, expected {expected}")]
    Length {
        /// Which argument.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The length needed.
        expected: usize,
    },
    /// The state cannot be evaluated (outside the ansatz's domain, non-finite, or M(q)
    /// singular).
    #[error("the right-hand side cannot be evaluated there: {0:?}")]
    Fault(Fault),
}

/// Index of each wave input in the columns of [`RomJacobian::wave_inputs`].
pub mod wave_input {
    /// alpha(t) [m].
    pub const ALPHA: usize = 0;
    /// alpha'(t) [m/s].
    pub const ALPHA_RATE: usize = 1;
    /// beta(t) [-].
    pub const BETA: usize = 2;
    /// beta'(t) [1/s].
    pub const BETA_RATE: usize = 3;
}

/// The exact Jacobians of a ROM (see the module docs): buffers of the dual passes, made once
/// per model ([`RomJacobian::new`]); the evaluations allocate nothing.
#[derive(Debug, Clone)]
pub struct RomJacobian<const N: usize> {
    /// Dual sweeps with N directions (q, then qdot).
    swq: Sweeps<DualSVec64<N>, N>,
    /// Dual sweeps with the 4 wave directions.
    sww: Sweeps<DualSVec64<4>, N>,
    /// Theta_qqq at the nodes (and phi_qqq on the quadrature-Theta path).
    third: Vec<Third<N>>,
    third_phi: Vec<Third<N>>,
    /// u, du/dt at the nodes as constants with N directions, and with the 4 wave directions.
    uq: Vec<DualSVec64<N>>,
    duq: Vec<DualSVec64<N>>,
    uw: Vec<DualSVec64<4>>,
    duw: Vec<DualSVec64<4>>,
    evals: usize,
}

/// The f64 terms of one reference evaluation at (t, q, qdot).
struct Reference<const N: usize> {
    q: [f64; N],
    qd: [f64; N],
    cfg: ConfigTerms<f64, N>,
    vel: VelocityTerms<f64, N>,
}

impl<const N: usize> RomJacobian<N> {
    /// Buffers for the model's quadrature.
    pub fn new<A: CurvatureAnsatz<N>>(model: &RomModel<A, N>) -> Self {
        let n = model.n_nodes();
        let z = DualSVec64::<N>::from_re(0.0);
        let zw = DualSVec64::<4>::from_re(0.0);
        Self {
            swq: Sweeps::new(n),
            sww: Sweeps::new(n),
            third: vec![[[[0.0; N]; N]; N]; n],
            third_phi: vec![[[[0.0; N]; N]; N]; n],
            uq: vec![z; n],
            duq: vec![z; n],
            uw: vec![zw; n],
            duw: vec![zw; n],
            evals: 0,
        }
    }

    /// Jacobian evaluations so far ([`RomJacobian::state`] and [`RomJacobian::wave_inputs`]).
    pub fn evaluations(&self) -> usize {
        self.evals
    }

    /// Checks the form, the state's length, finiteness and the ansatz's domain at (t, y);
    /// returns (q, qdot).
    fn checked_state<A: ThirdOrderAnsatz<N>>(
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
    ) -> Result<([f64; N], [f64; N]), JacobianError> {
        if sys.form() != EquationForm::EulerLagrange {
            return Err(JacobianError::Form { form: sys.form() });
        }
        let dim = RomSystem::<A, N>::DIM;
        check_len("y", y.len(), dim)?;
        if !y.iter().all(|v| v.is_finite()) {
            return Err(JacobianError::Fault(Fault::NonFinite { t }));
        }
        let q: [f64; N] = std::array::from_fn(|i| y[i]);
        let qd: [f64; N] = std::array::from_fn(|i| y[N + i]);
        if let Err(e) = sys.model().ansatz().check(&q) {
            return Err(JacobianError::Fault(Fault::Domain {
                t,
                reason: e.to_string(),
            }));
        }
        Ok((q, qd))
    }

    /// Checks the state and runs the reference passes at (t, y).
    fn reference<A: ThirdOrderAnsatz<N>>(
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
    ) -> Result<Reference<N>, JacobianError> {
        let (q, qd) = Self::checked_state(sys, t, y)?;
        let model = sys.model_mut();
        let c = model.configuration_pass(t, &q);
        let v = model.velocity_pass(&qd);
        let cfg = ConfigTerms {
            mass: std::array::from_fn(|a| std::array::from_fn(|b| c.mass[(a, b)])),
            elastic: c.elastic,
            muscle: c.muscle,
            grad_elastic: c.grad_elastic,
            grad_muscle: c.grad_muscle,
            muscle_power: c.muscle_power,
            tip: c.tip,
        };
        let vel = VelocityTerms {
            kinetic: v.kinetic,
            coriolis: v.coriolis,
            dt_dq: v.dt_dq,
            drag_force: v.drag_force,
            damping_force: v.damping_force,
            drag_rayleigh: v.drag_rayleigh,
            damping_rayleigh: v.damping_rayleigh,
            dissipated_power: v.dissipated_power,
        };
        Ok(Reference { q, qd, cfg, vel })
    }

    /// df/dy at (t, y) [components of f per unit of y] into `jac` (dense or banded storage
    /// of dimension 2N + 2; every entry is written), for the Euler-Lagrange form (see the
    /// module docs).
    pub fn state<A: ThirdOrderAnsatz<N>>(
        &mut self,
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
        jac: &mut JacobianMatrix,
    ) -> Result<(), JacobianError> {
        let dim = RomSystem::<A, N>::DIM;
        check_len("jac", jac.dim(), dim)?;
        let r = Self::reference(sys, t, y)?;
        let inv_e = 1.0 / sys.energy_scale();
        let model = sys.model_mut();
        let closed = model.closed_form_angle();
        let (ansatz, phys, k, cum, act, jets, curv, sw) = model.parts();
        let n = k.s.len();
        // Third derivatives at the nodes: Theta_qqq (closed form) or int_0^s phi_qqq.
        node_thirds(
            ansatz,
            closed,
            &k.s,
            cum,
            &r.q,
            &mut self.third,
            &mut self.third_phi,
        );
        // Lift the f64 node data to duals in the q directions.
        let (u, du) = act.sample(t);
        for j in 0..n {
            let th = &jets[j];
            self.swq.theta[j] = dual(phys.theta0 + th.value, th.grad);
            let node = &mut self.swq.nodes[j];
            for a in 0..N {
                node.th_q[a] = dual(th.grad[a], th.hess[a]);
                for b in 0..N {
                    node.th_qq[a][b] = dual(th.hess[a][b], self.third[j][a][b]);
                }
            }
            let phi_qq = ansatz.curvature_jet(k.s[j], &r.q).hess;
            let (phi, phi_q) = curv[j];
            self.swq.curv[j] = (
                dual(phi, phi_q),
                std::array::from_fn(|a| dual(phi_q[a], phi_qq[a])),
            );
            self.uq[j] = DualSVec64::from_re(u[j]);
            self.duq[j] = DualSVec64::from_re(du[j]);
        }
        let active = !act.is_none();
        let cq = configuration_sweep(
            k,
            cum,
            &mut self.swq,
            &self.uq,
            &self.duq,
            active,
            phys.zeta2,
        );
        let qd_c: [DualSVec64<N>; N] = std::array::from_fn(|i| DualSVec64::from_re(r.qd[i]));
        let vq = velocity_sweep(k, cum, &mut self.swq, &qd_c, Sweep::Lagrange);
        let force: [DualSVec64<N>; N] = std::array::from_fn(|i| {
            -(vq.coriolis[i]
                + cq.grad_elastic[i]
                + cq.grad_muscle[i]
                + vq.drag_force[i]
                + vq.damping_force[i])
        });
        let qdd =
            solve_dual(cq.mass, force).ok_or(JacobianError::Fault(Fault::SingularSolve { t }))?;
        jac.fill_zero();
        for i in 0..N {
            jac.set(i, N + i, 1.0);
            for j in 0..N {
                jac.set(N + i, j, eps_of(&qdd[i], j));
            }
        }
        for j in 0..N {
            jac.set(2 * N, j, eps_of(&vq.dissipated_power, j) * inv_e);
            jac.set(2 * N + 1, j, eps_of(&cq.muscle_power, j) * inv_e);
        }
        // qdot directions: the configuration is the f64 one, as constants.
        for j in 0..n {
            let (src, dst) = (&sw.nodes[j], &mut self.swq.nodes[j]);
            dst.c = DualSVec64::from_re(src.c);
            dst.s = DualSVec64::from_re(src.s);
            for a in 0..N {
                dst.th_q[a] = DualSVec64::from_re(src.th_q[a]);
                for b in 0..N {
                    dst.th_qq[a][b] = DualSVec64::from_re(src.th_qq[a][b]);
                }
            }
            for a in 0..N {
                for x in 0..2 {
                    self.swq.pq[j][a][x] = DualSVec64::from_re(sw.pq[j][a][x]);
                }
            }
        }
        let mut qd_d: [DualSVec64<N>; N] = std::array::from_fn(|i| DualSVec64::from_re(r.qd[i]));
        for (i, v) in qd_d.iter_mut().enumerate() {
            *v = v.derivative(i);
        }
        let vd = velocity_sweep(k, cum, &mut self.swq, &qd_d, Sweep::Lagrange);
        let force: [DualSVec64<N>; N] = std::array::from_fn(|i| {
            -(vd.coriolis[i] + vd.drag_force[i] + vd.damping_force[i])
                - (r.cfg.grad_elastic[i] + r.cfg.grad_muscle[i])
        });
        let mass =
            std::array::from_fn(|a| std::array::from_fn(|b| DualSVec64::from_re(r.cfg.mass[a][b])));
        let qdd =
            solve_dual(mass, force).ok_or(JacobianError::Fault(Fault::SingularSolve { t }))?;
        for i in 0..N {
            for j in 0..N {
                jac.set(N + i, N + j, eps_of(&qdd[i], j));
            }
        }
        for j in 0..N {
            jac.set(2 * N, N + j, eps_of(&vd.dissipated_power, j) * inv_e);
        }
        let _ = r.vel;
        self.evals += 1;
        Ok(())
    }

    /// df/dw at (t, y) for the stiffening wave's inputs w = (alpha(t) [m], alpha'(t) [m/s],
    /// beta(t) [-], beta'(t) [1/s]) (columns in the order of [`wave_input`]), one row per
    /// component of f (2N + 2 rows): only the accelerations and the muscle-power row are
    /// nonzero. See the module docs for the chain rule to schedule parameters.
    pub fn wave_inputs<A: ThirdOrderAnsatz<N>>(
        &mut self,
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
        out: &mut [[f64; 4]],
    ) -> Result<(), JacobianError> {
        let dim = RomSystem::<A, N>::DIM;
        check_len("out", out.len(), dim)?;
        let wave: StiffeningWave = wave_of(&sys.model().physics().activation)?.clone();
        let r = Self::reference(sys, t, y)?;
        let inv_e = 1.0 / sys.energy_scale();
        let (_, phys, k, cum, act, _, curv, sw) = sys.model_mut().parts();
        let zeta2 = phys.zeta2;
        let n = k.s.len();
        // The wave's inputs at t and the clamp of beta.
        let wi = WaveInputs::at(&wave, t);
        let (u_ref, du_ref) = {
            let (u, du) = act.sample(t);
            (u.to_vec(), du.to_vec())
        };
        let nodes = act.wave_nodes(t).ok_or(JacobianError::NotAWave {
            activation: "custom",
        })?;
        for j in 0..n {
            let (d_u, d_du) = wi.node(nodes.exp_at(j));
            self.uw[j] = dual(u_ref[j], d_u);
            self.duw[j] = dual(du_ref[j], d_du);
        }
        // The configuration as constants.
        for j in 0..n {
            self.sww.theta[j] = DualSVec64::from_re(sw.theta[j]);
            let (src, dst) = (&sw.nodes[j], &mut self.sww.nodes[j]);
            for x in 0..N {
                dst.th_q[x] = DualSVec64::from_re(src.th_q[x]);
                for y2 in 0..N {
                    dst.th_qq[x][y2] = DualSVec64::from_re(src.th_qq[x][y2]);
                }
            }
        }
        for j in 0..n {
            let (phi, phi_q) = curv[j];
            self.sww.curv[j] = (
                DualSVec64::from_re(phi),
                std::array::from_fn(|x| DualSVec64::from_re(phi_q[x])),
            );
        }
        let cw = configuration_sweep(k, cum, &mut self.sww, &self.uw, &self.duw, true, zeta2);
        let force: [DualSVec64<4>; N] = std::array::from_fn(|i| {
            -cw.grad_muscle[i]
                - (r.vel.coriolis[i]
                    + r.cfg.grad_elastic[i]
                    + r.vel.drag_force[i]
                    + r.vel.damping_force[i])
        });
        let mass = std::array::from_fn(|x| {
            std::array::from_fn(|y2| DualSVec64::from_re(r.cfg.mass[x][y2]))
        });
        let qdd =
            solve_dual(mass, force).ok_or(JacobianError::Fault(Fault::SingularSolve { t }))?;
        for row in out.iter_mut() {
            *row = [0.0; 4];
        }
        for i in 0..N {
            out[N + i] = std::array::from_fn(|c| eps_of(&qdd[i], c));
        }
        out[2 * N + 1] = std::array::from_fn(|c| eps_of(&cw.muscle_power, c) * inv_e);
        self.evals += 1;
        Ok(())
    }
}

/// `Ok` if `got == expected`, else [`JacobianError::Length`] naming `field`.
fn check_len(field: &'static str, got: usize, expected: usize) -> Result<(), JacobianError> {
    if got == expected {
        Ok(())
    } else {
        Err(JacobianError::Length {
            field,
            got,
            expected,
        })
    }
}

/// The stiffening wave of an activation law ([`JacobianError::NotAWave`] for the others).
fn wave_of(law: &ActivationLaw) -> Result<&StiffeningWave, JacobianError> {
    match law {
        ActivationLaw::Wave(w) => Ok(w),
        ActivationLaw::None => Err(JacobianError::NotAWave { activation: "none" }),
        _ => Err(JacobianError::NotAWave {
            activation: "custom",
        }),
    }
}

/// Theta_qqq at the nodes `s`: the closed form of the angle, or int_0^s phi_qqq by the panel
/// cumulator on the quadrature-Theta path.
fn node_thirds<A: ThirdOrderAnsatz<N>, const N: usize>(
    ansatz: &A,
    closed: bool,
    s: &[f64],
    cum: &PanelCumulator,
    q: &[f64; N],
    third: &mut [Third<N>],
    third_phi: &mut [Third<N>],
) {
    if closed {
        for (tj, &x) in third.iter_mut().zip(s) {
            *tj = ansatz.angle_third(x, q);
        }
    } else {
        for (tj, &x) in third_phi.iter_mut().zip(s) {
            *tj = ansatz.curvature_third(x, q);
        }
        cum.cumulate(third_phi, third);
    }
}

impl<const N: usize> RomJacobian<N> {
    /// df/dy at (t, y) into `jac` and, with `inputs`, df/dw for the stiffening wave's inputs
    /// w = (alpha, alpha', beta, beta') into it (the same quantities as
    /// [`RomJacobian::state`] and [`RomJacobian::wave_inputs`], to round-off), by a
    /// hand-written tangent of the fused kernel's sweep in f64 — the **fast path** that
    /// forward sensitivities and the implicit methods use; the dual-number passes through the
    /// reference path stay the reference it is tested against (`tests/jacobian.rs`).
    ///
    /// One fused-kernel evaluation at (t, q, qdot) leaves the node quantities in its buffers
    /// (frames, Theta_q, Theta_qq, phi, phi_q, Theta_t, Theta_qq[qdot, qdot], the cumulative
    /// P_q and A; structure of arrays); the tangent (`kernel::tangent`, vectorised and
    /// dispatched like the kernel) reads them in place and differentiates each in the 2N
    /// directions x in {q_c, qdot_c} by the product rule, with
    ///
    /// ```text
    /// d(cos, sin)/dq_c = (-sin, cos) Theta_qc,   P_qi,qc = int_0^s Q (-Theta_qi Theta_qc, Theta_qi,qc)
    /// d Theta_t/dq_c = Theta_qa,qc qdot_a,       d Theta_t/dqdot_c = Theta_qc
    /// d Theta_qq[qdot, qdot]/dq_c = Theta_abc qdot_a qdot_b,   .../dqdot_c = 2 Theta_cb qdot_b
    /// d(|v| v) = 2 |v| dv                         (the drag; 0 at v = 0)
    /// ```
    ///
    /// the cumulative integrals of the differentiated integrands (P_q's and A's) by the same
    /// panel cumulator, and d qddot/dx = M^{-1} (dQ/dx - (dM/dx) qddot) (dM/dqdot = 0). For
    /// the wave inputs only the rigidity force and the muscle power depend on u:
    /// dQ_i/dw = -int zeta2 EI (du/dw) phi phi_qi, d P_musc/dw = 1/2 int zeta2 EI
    /// (d(du/dt)/dw) phi^2.
    ///
    /// Errors as [`RomJacobian::state`] and, with `inputs`, as [`RomJacobian::wave_inputs`].
    pub fn state_and_inputs<A: ThirdOrderAnsatz<N>>(
        &mut self,
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
        jac: &mut JacobianMatrix,
        inputs: Option<&mut [[f64; 4]]>,
    ) -> Result<(), JacobianError> {
        self.tangent_at(sys, t, t, y, jac, inputs).map(|_| ())
    }

    /// The right-hand side f(t, y) into `dy` (`dy.len()` = [`RomSystem::DIM`]) together with
    /// [`RomJacobian::state_and_inputs`]'s df/dy and df/dw, from **one** fused evaluation:
    /// f is the system's own Euler-Lagrange right-hand side (the terms of
    /// [`OdeSystem::rhs`] on [`RomSystem`], counted as one evaluation there, det M cached for
    /// its event), and both f and the Jacobian are taken at the activation time the system's
    /// right-hand side uses (t clamped into its activation window). On an error `dy` is the
    /// system's own `rhs` (NaN where it fails, its fault recorded). This is what forward
    /// sensitivities call per stage: the separate `rhs` + `state_and_inputs` pair evaluates
    /// the kernel twice.
    #[allow(clippy::too_many_arguments)]
    pub fn rhs_state_and_inputs<A: ThirdOrderAnsatz<N>>(
        &mut self,
        sys: &mut RomSystem<A, N>,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut JacobianMatrix,
        inputs: Option<&mut [[f64; 4]]>,
    ) -> Result<(), JacobianError> {
        let dim = RomSystem::<A, N>::DIM;
        check_len("dy", dy.len(), dim)?;
        let ta = sys.activation_time(t);
        match self.tangent_at(sys, t, ta, y, jac, inputs) {
            Ok((q, qd, r)) => {
                sys.count_rhs();
                if sys.finish_lagrange(t, &q, &qd, &r, dy) {
                    Ok(())
                } else {
                    Err(JacobianError::Fault(Fault::SingularSolve { t }))
                }
            }
            Err(e) => {
                sys.rhs(t, y, dy);
                Err(e)
            }
        }
    }

    /// [`RomJacobian::state_and_inputs`] with the activation sampled at `ta` (errors name t);
    /// returns (q, qdot) and the fused kernel's terms.
    #[allow(clippy::type_complexity)]
    fn tangent_at<A: ThirdOrderAnsatz<N>>(
        &mut self,
        sys: &mut RomSystem<A, N>,
        t: f64,
        ta: f64,
        y: &[f64],
        jac: &mut JacobianMatrix,
        inputs: Option<&mut [[f64; 4]]>,
    ) -> Result<([f64; N], [f64; N], crate::kernel::LagrangeRhs<N>), JacobianError> {
        let dim = RomSystem::<A, N>::DIM;
        check_len("jac", jac.dim(), dim)?;
        let wave_in = match &inputs {
            Some(o) => {
                check_len("out", o.len(), dim)?;
                Some(WaveInputs::at(
                    wave_of(&sys.model().physics().activation)?,
                    ta,
                ))
            }
            None => None,
        };
        let (q, qd) = Self::checked_state(sys, t, y)?;
        let inv_e = 1.0 / sys.energy_scale();
        let (ansatz, phys, fused) = sys.model_mut().fused_parts();
        let (rhs, sums) = fused
            .tangent(ansatz, ta, phys.theta0, phys.zeta2, &q, &qd, wave_in)
            .ok_or(JacobianError::NotAWave {
                activation: "custom",
            })?;
        let crate::kernel::tangent::Sums {
            dfm,
            dpd,
            dmass,
            dmp,
            dgm_w,
            dmp_w,
        } = sums;
        // Solve M d qddot = dQ - (dM) qddot.
        let m = rhs.mass;
        let singular = JacobianError::Fault(Fault::SingularSolve { t });
        let qdd = crate::linalg::solve(&m, &rhs.force).ok_or(singular.clone())?;
        jac.fill_zero();
        for i in 0..N {
            jac.set(i, N + i, 1.0);
        }
        for kind in 0..2 {
            for cc in 0..N {
                let b: [f64; N] = std::array::from_fn(|i| {
                    let mut v = -dfm[kind][cc][i];
                    if kind == 0 {
                        for a in 0..N {
                            v -= dmass[cc][i][a] * qdd[a];
                        }
                    }
                    v
                });
                let x = crate::linalg::solve(&m, &b).ok_or(singular.clone())?;
                let col = kind * N + cc;
                for i in 0..N {
                    jac.set(N + i, col, x[i]);
                }
                jac.set(2 * N, col, dpd[kind][cc] * inv_e);
            }
        }
        for cc in 0..N {
            jac.set(2 * N + 1, cc, dmp[cc] * inv_e);
        }
        if let Some(out) = inputs {
            for row in out.iter_mut() {
                *row = [0.0; 4];
            }
            for col in 0..4 {
                let b: [f64; N] = std::array::from_fn(|i| -dgm_w[i][col]);
                let x = crate::linalg::solve(&m, &b).ok_or(singular.clone())?;
                for i in 0..N {
                    out[N + i][col] = x[i];
                }
                out[2 * N + 1][col] = dmp_w[col] * inv_e;
            }
        }
        self.evals += 1;
        Ok((q, qd, rhs))
    }
}

/// The ROM as an [`OdeSystem`] with its exact Jacobian ([`OdeSystem::jacobian`] by the fast
/// path [`RomJacobian::state_and_inputs`], dense
/// storage), for the implicit methods (`radau5`): a [`RomSystem`] and the [`RomJacobian`]
/// buffers. Everything else (right-hand side, events, tolerance scales, cancellation)
/// is the system's own. Euler-Lagrange form only ([`RomWithJacobian::new`] refuses the
/// Hamiltonian one).
#[derive(Debug, Clone)]
pub struct RomWithJacobian<A: CurvatureAnsatz<N>, const N: usize> {
    sys: RomSystem<A, N>,
    jac: RomJacobian<N>,
    failed: usize,
}

impl<A: ThirdOrderAnsatz<N>, const N: usize> RomWithJacobian<A, N> {
    /// The system with Jacobian buffers for its model.
    pub fn new(sys: RomSystem<A, N>) -> Result<Self, JacobianError> {
        if sys.form() != EquationForm::EulerLagrange {
            return Err(JacobianError::Form { form: sys.form() });
        }
        let jac = RomJacobian::new(sys.model());
        Ok(Self {
            sys,
            jac,
            failed: 0,
        })
    }

    /// The system.
    pub fn system(&self) -> &RomSystem<A, N> {
        &self.sys
    }

    /// The system, mutably.
    pub fn system_mut(&mut self) -> &mut RomSystem<A, N> {
        &mut self.sys
    }

    /// The system, giving up the Jacobian buffers.
    pub fn into_system(self) -> RomSystem<A, N> {
        self.sys
    }

    /// Exact Jacobians evaluated so far.
    pub fn jacobian_evals(&self) -> usize {
        self.jac.evaluations()
    }

    /// Jacobian requests that failed (a state outside the domain: the method then falls back to
    /// differences).
    pub fn jacobian_failures(&self) -> usize {
        self.failed
    }
}

impl<A: ThirdOrderAnsatz<N>, const N: usize> OdeSystem for RomWithJacobian<A, N> {
    fn dim(&self) -> usize {
        self.sys.dim()
    }
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.sys.rhs(t, y, dy);
    }
    fn n_events(&self) -> usize {
        self.sys.n_events()
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        self.sys.events(t, y, g);
    }
    fn event_direction(&self, k: usize) -> rod_core::integrate::EventDirection {
        self.sys.event_direction(k)
    }
    fn event_action(&self, k: usize) -> rod_core::integrate::EventAction {
        self.sys.event_action(k)
    }
    fn abs_tol_scale(&self, i: usize) -> f64 {
        self.sys.abs_tol_scale(i)
    }
    fn interrupted(&self) -> bool {
        self.sys.interrupted()
    }
    fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut JacobianMatrix) -> bool {
        match self.jac.state_and_inputs(&mut self.sys, t, y, jac, None) {
            Ok(()) => true,
            Err(_) => {
                self.failed += 1;
                false
            }
        }
    }
}
