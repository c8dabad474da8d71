//! The reduced-order model over a curvature ansatz (paper Section III and Appendix A).
//!
//! With q in R^N the ansatz coordinates, the rod is inextensible and unshearable and
//!
//! - theta(s) = theta0 + Theta(s; q), Theta = int_0^s phi (eq. pos-orien),
//! - P(s; q) = int_0^s (cos theta, sin theta), P_qi = int_0^s (-sin theta, cos theta) Theta_qi
//!   (Appendix "Rod model"),
//! - P_t = P_q qdot, Theta_t = Theta_q qdot.
//!
//! Every integral over [0, L0] is a composite Gauss-Legendre sum over the nodes s_j with weights
//! w_j; the cumulative integrals (P_q and the velocity-dependent ones) use the in-panel
//! integration matrix of [`rod_core::quadrature::CompositeGauss`], so the discrete P_q is the
//! exact q-derivative of the discrete P and every energy identity holds to round-off.
//!
//! One right-hand side is two sweeps over the nodes:
//! [`RomModel::configuration_pass`] (ansatz jets, one sin/cos per node, activation, P_q by one
//! fused cumulative sum, M, V^e, V^r, dV/dq, dV^r/dt) and a velocity sweep without
//! transcendental calls (the Coriolis / centrifugal terms, drag, damping), see
//! [`RomModel::velocity_pass`].

use crate::config::RomConfig;
use crate::error::RomError;
use drag_muscle::{LinearDamping, QuadraticDrag, StiffeningWave};
use nalgebra::SMatrix;
use rod_core::ansatz::{CurvatureAnsatz, Jet};
use rod_core::params::RodParams;
use rod_core::quadrature::CompositeGauss;

/// Per-node cache of the configuration sweep (P_q is cached separately, see `RomModel::pq`).
#[derive(Debug, Clone, Copy)]
struct Node<const N: usize> {
    /// Theta_q.
    th_q: [f64; N],
    /// Theta_qq.
    th_qq: [[f64; N]; N],
    /// cos theta, sin theta.
    c: f64,
    s: f64,
}

impl<const N: usize> Node<N> {
    const ZERO: Self = Self {
        th_q: [0.0; N],
        th_qq: [[0.0; N]; N],
        c: 1.0,
        s: 0.0,
    };
}

/// Per-node contributions of the Euler-Lagrange velocity sweep (computed for all nodes by one
/// branch-free elementwise loop, then summed).
#[derive(Debug, Clone, Copy)]
struct LagTerms<const N: usize> {
    /// w (rho A |P_t|^2 + rho I Theta_t^2).
    kin2: f64,
    /// w (c1 |v1|^3 + c2 |v2|^3).
    drag3: f64,
    /// w (c3 |P_t|^2 + c4 Theta_t^2).
    damp2: f64,
    coriolis: [f64; N],
    drag: [f64; N],
    damp: [f64; N],
}

impl<const N: usize> LagTerms<N> {
    const ZERO: Self = Self {
        kin2: 0.0,
        drag3: 0.0,
        damp2: 0.0,
        coriolis: [0.0; N],
        drag: [0.0; N],
        damp: [0.0; N],
    };
}

/// Result of the configuration sweep at (t, q).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Configuration<const N: usize> {
    /// Mass matrix M(q) = int rho A P_qi . P_qj + rho I Theta_qi Theta_qj ds (eq. mass-2).
    pub mass: SMatrix<f64, N, N>,
    /// Elastic energy V^e = 1/2 int EI phi^2 ds [J].
    pub elastic: f64,
    /// Rigidity energy V^r = 1/2 int zeta2 EI phi^2 u ds [J] (eq.
    /// muscle_rigidity_energy_reduced).
    pub muscle: f64,
    /// dV^e/dq = int EI phi phi_q ds.
    pub grad_elastic: [f64; N],
    /// dV^r/dq = int zeta2 EI u phi phi_q ds (so F(u) = -dV^r/dq).
    pub grad_muscle: [f64; N],
    /// Muscle power dV^r/dt at fixed q = 1/2 int zeta2 EI phi^2 du/dt ds [W].
    pub muscle_power: f64,
    /// Tip position P(L0) = int_0^L0 (cos theta, sin theta) ds [m] (base at the origin).
    pub tip: [f64; 2],
}

/// Velocity-dependent terms at (q, qdot), after a configuration sweep at q.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Velocity<const N: usize> {
    /// Kinetic energy T = 1/2 int rho A |P_t|^2 + rho I Theta_t^2 ds = 1/2 qdot^T M qdot [J].
    pub kinetic: f64,
    /// Coriolis / centrifugal vector h = (dM/dt) qdot - dT/dq
    /// = int rho A P_qi . (P_qq[qdot, qdot]) + rho I Theta_qi Theta_qq[qdot, qdot] ds.
    pub coriolis: [f64; N],
    /// dT/dq at fixed qdot = int rho A P_t . d(P_t)/dq + rho I Theta_t d(Theta_t)/dq ds
    /// (only filled by the Hamiltonian sweep; equals +1/2 qdot^T (dM/dq) qdot).
    pub dt_dq: [f64; N],
    /// Drag force dD_d/dqdot = int P_q^T Q (c1 |v1| v1, c2 |v2| v2) ds (Appendix).
    pub drag_force: [f64; N],
    /// Damping force dD_l/dqdot = int c3 P_q^T P_t + c4 Theta_q Theta_t ds (Appendix).
    pub damping_force: [f64; N],
    /// Drag Rayleigh function D_d = int 1/3 (c1 |v1|^3 + c2 |v2|^3) ds [W].
    pub drag_rayleigh: f64,
    /// Damping Rayleigh function D_l = int 1/2 c3 |P_t|^2 + 1/2 c4 Theta_t^2 ds [W].
    pub damping_rayleigh: f64,
    /// Dissipated power (dD_d/dqdot + dD_l/dqdot) . qdot = 3 D_d + 2 D_l [W].
    pub dissipated_power: f64,
}

/// Which velocity sweep to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sweep {
    /// Euler-Lagrange: h (2 cumulative channels).
    Lagrange,
    /// Hamiltonian: dT/dq (2N cumulative channels).
    Hamilton,
}

/// Physical parameters a [`RomModel`] is built from (the physics part of a [`RomConfig`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RomPhysics {
    /// Rod geometry and material.
    pub rod: RodParams,
    /// Drag law.
    pub drag: QuadraticDrag,
    /// Damping law.
    pub damping: LinearDamping,
    /// zeta2 [-].
    pub zeta2: f64,
    /// Base angle theta0 [rad].
    pub theta0: f64,
    /// Activation (None: u = 0).
    pub activation: Option<StiffeningWave>,
    /// det M threshold.
    pub det_threshold: f64,
}

impl RomPhysics {
    /// From a validated configuration.
    pub fn from_config(c: &RomConfig) -> Result<Self, RomError> {
        c.validate()?;
        Ok(Self {
            rod: c.rod,
            drag: QuadraticDrag::new(&c.drag)?,
            damping: LinearDamping::new(&c.damping)?,
            zeta2: c.muscle.zeta2,
            theta0: c.theta0,
            activation: c.activation.clone(),
            det_threshold: c.det_threshold,
        })
    }
}

/// The reduced-order model over the curvature ansatz `A` with N coordinates.
///
/// Holds the quadrature, the per-node coefficient profiles already multiplied by the quadrature
/// weights (w rho A, w rho I, w EI, w c1..w c4, fixed per model) and the scratch buffers of one
/// evaluation, so no evaluation allocates.
#[derive(Debug, Clone)]
pub struct RomModel<A: CurvatureAnsatz<N>, const N: usize> {
    ansatz: A,
    phys: RomPhysics,
    quad: CompositeGauss,
    /// Nodes s_j [m] and weights w_j.
    s: Vec<f64>,
    w: Vec<f64>,
    /// w_j rho A(s_j), w_j rho I(s_j), w_j EI(s_j).
    wa: Vec<f64>,
    wi: Vec<f64>,
    wei: Vec<f64>,
    /// w_j c1(s_j) .. w_j c4(s_j) (drag and damping coefficients).
    wc1: Vec<f64>,
    wc2: Vec<f64>,
    wc3: Vec<f64>,
    wc4: Vec<f64>,
    /// exp(a s_j), a the activation steepness.
    exp_as: Vec<f64>,
    /// Batched ansatz output: angle jets and (phi, phi_q) at the nodes.
    jets: Vec<Jet<N>>,
    curv: Vec<(f64, [f64; N])>,
    /// theta = theta0 + Theta, sin theta, cos theta at the nodes (batched frame evaluation).
    theta: Vec<f64>,
    sin_th: Vec<f64>,
    cos_th: Vec<f64>,
    nodes: Vec<Node<N>>,
    /// P_q at the nodes (lab components), from the last configuration sweep.
    pq: Vec<[[f64; 2]; N]>,
    /// Velocity sweep caches: Theta_t, Theta_qq[qdot, qdot] (Lagrange), Theta_qq qdot
    /// (Hamilton).
    th_t: Vec<f64>,
    qq: Vec<f64>,
    g: Vec<[f64; N]>,
    /// Per-node terms of the Euler-Lagrange sweep's second pass.
    lag: Vec<LagTerms<N>>,
    /// In-panel integration matrix scaled by the half panel width (row-major, order x order).
    cmat: Vec<f64>,
    /// Its reflection-symmetric split (see [`split_cmat`]), when the rule has one.
    csym: Option<(Vec<f64>, Vec<f64>)>,
    /// Integrand / cumulative buffers: N planar channels (P_q, d(P_t)/dq) and one (A).
    chan_n: Vec<[[f64; 2]; N]>,
    cum_n: Vec<[[f64; 2]; N]>,
    chan_1: Vec<[[f64; 2]; 1]>,
    cum_1: Vec<[[f64; 2]; 1]>,
    /// The fused, vectorised Euler-Lagrange kernel ([`crate::kernel`]).
    fused: crate::kernel::Fused<N>,
}

impl<A: CurvatureAnsatz<N>, const N: usize> RomModel<A, N> {
    /// A model of `ansatz` with the physics and quadrature of `config` (its `ansatz`, `q0`,
    /// integrator and times are not used here). Errors: invalid configuration.
    pub fn new(ansatz: A, config: &RomConfig) -> Result<Self, RomError> {
        let phys = RomPhysics::from_config(config)?;
        Self::with_physics(
            ansatz,
            phys,
            config.quadrature.panels,
            config.quadrature.order,
        )
    }

    /// A model from physics and a quadrature of `panels` x `order` Gauss nodes on [0, L0].
    pub fn with_physics(
        ansatz: A,
        phys: RomPhysics,
        panels: usize,
        order: usize,
    ) -> Result<Self, RomError> {
        let rod = phys.rod;
        let quad = CompositeGauss::new(0.0, rod.length, panels, order)?;
        let n = quad.len();
        let s = quad.nodes().to_vec();
        let w = quad.weights().to_vec();
        let steep = phys.activation.as_ref().map_or(0.0, |a| a.steepness);
        // Per-node constants, each already multiplied by its quadrature weight.
        let weighted = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
            s.iter().zip(&w).map(|(&x, &wj)| wj * f(x)).collect()
        };
        let wa = weighted(&|x| rod.rho_a(x));
        let wi = weighted(&|x| rod.rho_i(x));
        let wei = weighted(&|x| rod.ei(x));
        let wc1 = weighted(&|x| phys.drag.coefficients(rod.radius(x))[0]);
        let wc2 = weighted(&|x| phys.drag.coefficients(rod.radius(x))[1]);
        let wc3 = weighted(&|x| phys.damping.coefficients(&rod, x)[0]);
        let wc4 = weighted(&|x| phys.damping.coefficients(&rod, x)[1]);
        let exp_as: Vec<f64> = s.iter().map(|&x| (steep * x).exp()).collect();
        let h2 = 0.5 * rod.length / panels as f64;
        let cmat: Vec<f64> = quad.cumulative_matrix().iter().map(|c| h2 * c).collect();
        let csym = split_cmat(order, &cmat, &w);
        let fused = crate::kernel::Fused::new(
            order,
            panels,
            &crate::kernel::NodeConstants {
                s: &s,
                w: &w,
                wa: &wa,
                wi: &wi,
                wei: &wei,
                wc: [&wc1, &wc2, &wc3, &wc4],
                exp_as: &exp_as,
            },
            &cmat,
            csym.as_ref(),
        );
        Ok(Self {
            ansatz,
            quad,
            wa,
            wi,
            wei,
            wc1,
            wc2,
            wc3,
            wc4,
            exp_as,
            jets: vec![Jet::ZERO; n],
            curv: vec![(0.0, [0.0; N]); n],
            theta: vec![0.0; n],
            sin_th: vec![0.0; n],
            cos_th: vec![1.0; n],
            nodes: vec![Node::ZERO; n],
            pq: vec![[[0.0; 2]; N]; n],
            th_t: vec![0.0; n],
            qq: vec![0.0; n],
            g: vec![[0.0; N]; n],
            lag: vec![LagTerms::ZERO; n],
            cmat,
            csym,
            chan_n: vec![[[0.0; 2]; N]; n],
            cum_n: vec![[[0.0; 2]; N]; n],
            chan_1: vec![[[0.0; 2]; 1]; n],
            cum_1: vec![[[0.0; 2]; 1]; n],
            fused,
            phys,
            s,
            w,
        })
    }

    /// The ansatz.
    pub fn ansatz(&self) -> &A {
        &self.ansatz
    }

    /// The physical parameters.
    pub fn physics(&self) -> &RomPhysics {
        &self.phys
    }

    /// The quadrature rule on [0, L0].
    pub fn quadrature(&self) -> &CompositeGauss {
        &self.quad
    }

    /// Number of quadrature nodes.
    pub fn n_nodes(&self) -> usize {
        self.w.len()
    }

    /// The det M stop threshold.
    pub fn det_threshold(&self) -> f64 {
        self.phys.det_threshold
    }

    /// Activation u(s_j, t) and du/dt at every node is computed from
    /// u = beta / (1 + exp(a s) exp(-a alpha)) with exp(a s_j) cached: returns
    /// (beta, dbeta/dt, exp(-a alpha), a dalpha/dt).
    #[inline]
    fn wave_state(&self, t: f64) -> Option<(f64, f64, f64, f64)> {
        let w = self.phys.activation.as_ref()?;
        let alpha = w.alpha.eval(t);
        let braw = w.beta.eval(t);
        let beta = braw.clamp(0.0, 1.0);
        let dbeta = if (0.0..=1.0).contains(&braw) {
            w.beta.rate(t)
        } else {
            0.0
        };
        Some((
            beta,
            dbeta,
            (-w.steepness * alpha).exp(),
            w.steepness * w.alpha.rate(t),
        ))
    }

    /// Activation u(s, t) [-] as the model evaluates it at node `j`.
    #[inline]
    fn activation_at(ws: Option<(f64, f64, f64, f64)>, exp_as: f64) -> (f64, f64) {
        match ws {
            None => (0.0, 0.0),
            Some((beta, dbeta, ema, adot)) => {
                let e = exp_as * ema;
                // f = 1/(1 + e); e = inf gives f = 0, e = 0 gives f = 1 (no NaN).
                let f = if e.is_finite() { 1.0 / (1.0 + e) } else { 0.0 };
                (beta * f, dbeta * f + beta * adot * f * (1.0 - f))
            }
        }
    }

    /// Activation u and du/dt at every quadrature node at time t (for tests and outputs).
    pub fn activation_profile(&self, t: f64) -> Vec<(f64, f64, f64)> {
        let ws = self.wave_state(t);
        self.quad
            .nodes()
            .iter()
            .zip(&self.exp_as)
            .map(|(&s, &e)| {
                let (u, ut) = Self::activation_at(ws, e);
                (s, u, ut)
            })
            .collect()
    }

    /// Configuration sweep at (t, q): ansatz jets, frames, activation, P_q (cached per node) and
    /// the configuration-only integrals. Must precede [`RomModel::velocity_pass`].
    pub fn configuration_pass(&mut self, t: f64, q: &[f64; N]) -> Configuration<N> {
        let ws = self.wave_state(t);
        let theta0 = self.phys.theta0;
        let zeta2 = self.phys.zeta2;
        // Ansatz at all nodes in one call (the Lorentzian shares its s = 0 terms).
        self.ansatz
            .eval_nodes(&self.s, q, &mut self.jets, &mut self.curv);
        // Frames: sin, cos of theta at all nodes in one batched kernel (crate::fastmath).
        for (x, th) in self.theta.iter_mut().zip(&self.jets) {
            *x = theta0 + th.value;
        }
        crate::fastmath::sin_cos_batch(&self.theta, &mut self.sin_th, &mut self.cos_th);
        let mut tip = [0.0; 2];
        for ((((node, th), ch), &w), (&sn, &cs)) in self
            .nodes
            .iter_mut()
            .zip(&self.jets)
            .zip(self.chan_n.iter_mut())
            .zip(&self.w)
            .zip(self.sin_th.iter().zip(&self.cos_th))
        {
            node.th_q = th.grad;
            node.th_qq = th.hess;
            node.c = cs;
            node.s = sn;
            for i in 0..N {
                ch[i] = [-sn * th.grad[i], cs * th.grad[i]];
            }
            tip[0] += w * cs;
            tip[1] += w * sn;
        }
        // Potentials and their gradients.
        let mut elastic = 0.0;
        let mut muscle = 0.0;
        let mut muscle_power = 0.0;
        let mut grad_elastic = [0.0; N];
        let mut grad_muscle = [0.0; N];
        for ((&(phi, phi_q), &wei), &ea) in self.curv.iter().zip(&self.wei).zip(&self.exp_as) {
            let e2 = 0.5 * wei * phi * phi;
            elastic += e2;
            let mut gv = [0.0; N];
            for i in 0..N {
                gv[i] = wei * phi * phi_q[i];
                grad_elastic[i] += gv[i];
            }
            if ws.is_some() {
                let (u, ut) = Self::activation_at(ws, ea);
                muscle += zeta2 * u * e2;
                muscle_power += zeta2 * ut * e2;
                for i in 0..N {
                    grad_muscle[i] += zeta2 * u * gv[i];
                }
            }
        }
        cumulate_pairs(
            self.quad.order(),
            &self.cmat,
            self.csym.as_ref(),
            &self.w,
            &self.chan_n,
            &mut self.pq,
        );
        // Accumulate in a local array (register-resident), symmetric upper triangle.
        let mut m = [[0.0f64; N]; N];
        for ((node, p_q), (&wa, &wi)) in self
            .nodes
            .iter()
            .zip(&self.pq)
            .zip(self.wa.iter().zip(&self.wi))
        {
            for a in 0..N {
                for b in a..N {
                    m[a][b] += wa * (p_q[a][0] * p_q[b][0] + p_q[a][1] * p_q[b][1])
                        + wi * node.th_q[a] * node.th_q[b];
                }
            }
        }
        let mass = SMatrix::<f64, N, N>::from_fn(|a, b| if a <= b { m[a][b] } else { m[b][a] });
        Configuration {
            mass,
            elastic,
            muscle,
            grad_elastic,
            grad_muscle,
            muscle_power,
            tip,
        }
    }

    /// Velocity sweep at qdot, using the node cache of the last
    /// [`RomModel::configuration_pass`]. The Lagrange sweep fills `coriolis`
    /// (h = int rho A P_q^T A + rho I Theta_q Theta_qq[qdot, qdot], with
    /// A(s) = P_qq[qdot, qdot] = int_0^s Q (-Theta_t^2, Theta_qq[qdot, qdot]) by one 2-channel
    /// cumulative sum); the Hamilton sweep fills `dt_dq` (2N channels
    /// d(P_t)/dq_k = int_0^s Q (-Theta_qk Theta_t, (Theta_qq qdot)_k)).
    pub(crate) fn velocity_sweep(&mut self, qd: &[f64; N], sweep: Sweep) -> Velocity<N> {
        // Pass 1: per-node Theta_t and the second-order terms, the integrands of the
        // cumulative channel(s).
        match sweep {
            Sweep::Lagrange => {
                for (((node, th_t), qq), ch) in self
                    .nodes
                    .iter()
                    .zip(self.th_t.iter_mut())
                    .zip(self.qq.iter_mut())
                    .zip(self.chan_1.iter_mut())
                {
                    let mut tt = 0.0;
                    let mut q2 = 0.0;
                    for a in 0..N {
                        tt += node.th_q[a] * qd[a];
                        let mut r = 0.0;
                        for b in 0..N {
                            r += node.th_qq[a][b] * qd[b];
                        }
                        q2 += r * qd[a];
                    }
                    *th_t = tt;
                    *qq = q2;
                    ch[0] = [
                        -node.c * tt * tt - node.s * q2,
                        -node.s * tt * tt + node.c * q2,
                    ];
                }
                cumulate_pairs(
                    self.quad.order(),
                    &self.cmat,
                    self.csym.as_ref(),
                    &self.w,
                    &self.chan_1,
                    &mut self.cum_1,
                );
            }
            Sweep::Hamilton => {
                for (((node, th_t), gk), ch) in self
                    .nodes
                    .iter()
                    .zip(self.th_t.iter_mut())
                    .zip(self.g.iter_mut())
                    .zip(self.chan_n.iter_mut())
                {
                    let mut tt = 0.0;
                    for a in 0..N {
                        tt += node.th_q[a] * qd[a];
                    }
                    *th_t = tt;
                    for k in 0..N {
                        let mut g = 0.0;
                        for b in 0..N {
                            g += node.th_qq[k][b] * qd[b];
                        }
                        gk[k] = g;
                        let x = node.th_q[k] * tt;
                        ch[k] = [-node.c * x - node.s * g, -node.s * x + node.c * g];
                    }
                }
                cumulate_pairs(
                    self.quad.order(),
                    &self.cmat,
                    self.csym.as_ref(),
                    &self.w,
                    &self.chan_n,
                    &mut self.cum_n,
                );
            }
        }
        // Pass 2: the integrals (one specialised loop per sweep, no bounds checks).
        let mut acc = Pass2::<N>::ZERO;
        let common = self
            .nodes
            .iter()
            .zip(&self.pq)
            .zip(&self.th_t)
            .zip(self.wa.iter().zip(&self.wi))
            .zip(
                self.wc1
                    .iter()
                    .zip(&self.wc2)
                    .zip(self.wc3.iter().zip(&self.wc4)),
            );
        match sweep {
            Sweep::Lagrange => {
                // Elementwise over the nodes (no loop-carried dependence, so it vectorises),
                // then the sums in node order.
                for (((((node, p_q), &th_t), (&wa, &wi)), cf), ((&qq, c), out)) in
                    common.zip(self.qq.iter().zip(&self.cum_1).zip(self.lag.iter_mut()))
                {
                    let ((&wc1, &wc2), (&c3, &c4)) = cf;
                    let c = c[0];
                    let mut pt = [0.0; 2];
                    for i in 0..N {
                        pt[0] += p_q[i][0] * qd[i];
                        pt[1] += p_q[i][1] * qd[i];
                    }
                    let pt2 = pt[0] * pt[0] + pt[1] * pt[1];
                    out.kin2 = wa * pt2 + wi * th_t * th_t;
                    let v1 = node.c * pt[0] + node.s * pt[1];
                    let v2 = -node.s * pt[0] + node.c * pt[1];
                    let f1 = wc1 * v1.abs() * v1;
                    let f2 = wc2 * v2.abs() * v2;
                    // Lab-frame drag force Q f: (Q^T P_qi) . f = P_qi . (Q f).
                    let fx = node.c * f1 - node.s * f2;
                    let fy = node.s * f1 + node.c * f2;
                    for i in 0..N {
                        out.coriolis[i] =
                            wa * (p_q[i][0] * c[0] + p_q[i][1] * c[1]) + wi * node.th_q[i] * qq;
                        out.drag[i] = p_q[i][0] * fx + p_q[i][1] * fy;
                        out.damp[i] =
                            c3 * (p_q[i][0] * pt[0] + p_q[i][1] * pt[1]) + c4 * node.th_q[i] * th_t;
                    }
                    out.drag3 = f1 * v1 + f2 * v2;
                    out.damp2 = c3 * pt2 + c4 * th_t * th_t;
                }
                for t in &self.lag {
                    acc.kin2 += t.kin2;
                    acc.drag3 += t.drag3;
                    acc.damp2 += t.damp2;
                    for i in 0..N {
                        acc.coriolis[i] += t.coriolis[i];
                        acc.drag_force[i] += t.drag[i];
                        acc.damping_force[i] += t.damp[i];
                    }
                }
            }
            Sweep::Hamilton => {
                for (((((node, p_q), &th_t), (&wa, &wi)), cf), (gk, ck)) in
                    common.zip(self.g.iter().zip(&self.cum_n))
                {
                    let mut pt = [0.0; 2];
                    for i in 0..N {
                        pt[0] += p_q[i][0] * qd[i];
                        pt[1] += p_q[i][1] * qd[i];
                    }
                    for k in 0..N {
                        let c = ck[k];
                        acc.dt_dq[k] += wa * (pt[0] * c[0] + pt[1] * c[1]) + wi * th_t * gk[k];
                    }
                    acc.node(node, p_q, th_t, wa, wi, cf, qd);
                }
            }
        }
        let Pass2 {
            kin2,
            coriolis,
            dt_dq,
            drag_force,
            damping_force,
            drag3,
            damp2,
        } = acc;
        let mut p = 0.0;
        for i in 0..N {
            p += (drag_force[i] + damping_force[i]) * qd[i];
        }
        Velocity {
            kinetic: 0.5 * kin2,
            coriolis,
            dt_dq,
            drag_force,
            damping_force,
            drag_rayleigh: drag3 / 3.0,
            damping_rayleigh: 0.5 * damp2,
            dissipated_power: p,
        }
    }

    /// Everything one Euler-Lagrange right-hand side needs at (t, q, qdot) in one fused sweep
    /// ([`crate::kernel`]): M(q), the generalised force Q with M qddot = Q, the dissipated and
    /// the muscle power. The same discrete integrals as [`RomModel::configuration_pass`]
    /// followed by [`RomModel::velocity_pass`] (equal to round-off), laid out so that the node
    /// loops vectorise. Does not update the node cache of the two-pass path.
    pub fn lagrange_rhs(
        &mut self,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
    ) -> crate::kernel::LagrangeRhs<N> {
        let ws = self.wave_state(t).unwrap_or((0.0, 0.0, 0.0, 0.0));
        self.fused
            .eval::<A, false>(&self.ansatz, ws, self.phys.theta0, self.phys.zeta2, q, qd)
            .0
    }

    /// [`RomModel::lagrange_rhs`] plus the configuration-only integrals an output sample
    /// reports (V^e, V^r, the tip), from the same fused sweep.
    pub fn lagrange_sample(
        &mut self,
        t: f64,
        q: &[f64; N],
        qd: &[f64; N],
    ) -> (crate::kernel::LagrangeRhs<N>, crate::kernel::SampleTerms) {
        let ws = self.wave_state(t).unwrap_or((0.0, 0.0, 0.0, 0.0));
        let (r, e) =
            self.fused
                .eval::<A, true>(&self.ansatz, ws, self.phys.theta0, self.phys.zeta2, q, qd);
        let e = e.unwrap_or(crate::kernel::SampleTerms {
            elastic: f64::NAN,
            muscle: f64::NAN,
            tip: [f64::NAN; 2],
        });
        (r, e)
    }

    /// Instruction set of [`RomModel::lagrange_rhs`]: the best the CPU offers (`true`, the
    /// default; x86-64-v3 / AVX2 where available) or the portable baseline (`false`). Both give
    /// the same bits (no fused multiply-add is used); the switch is for tests and for
    /// measuring the gain.
    pub fn set_simd(&mut self, on: bool) {
        self.fused.set_simd(on);
    }

    /// The fused kernel (for the crate's instruction-set tests).
    #[cfg(test)]
    pub(crate) fn fused_mut(&mut self) -> &mut crate::kernel::Fused<N> {
        &mut self.fused
    }

    /// Velocity terms of the Euler-Lagrange form (see [`Velocity::coriolis`]) at qdot, after a
    /// configuration pass.
    pub fn velocity_pass(&mut self, qd: &[f64; N]) -> Velocity<N> {
        self.velocity_sweep(qd, Sweep::Lagrange)
    }

    /// Velocity terms of the Hamiltonian form (see [`Velocity::dt_dq`]) at qdot, after a
    /// configuration pass.
    pub fn velocity_pass_hamiltonian(&mut self, qd: &[f64; N]) -> Velocity<N> {
        self.velocity_sweep(qd, Sweep::Hamilton)
    }

    /// Mass matrix M(q) (eq. mass-2) [units of q: kg for m-coordinates].
    pub fn mass_matrix(&mut self, q: &[f64; N]) -> SMatrix<f64, N, N> {
        self.configuration_pass(0.0, q).mass
    }

    /// det M(q).
    pub fn det_mass(&mut self, q: &[f64; N]) -> f64 {
        crate::linalg::determinant(&self.mass_matrix(q))
    }

    /// The mass-matrix derivatives dM/dq_k, k = 0..N (Appendix "Kinetic energy"):
    /// (dM/dq_k)_ij = int rho A (P_qi,qk . P_qj + P_qi . P_qj,qk) plus
    /// rho I (Theta_qi,qk Theta_qj + Theta_qi Theta_qj,qk) ds, with
    /// P_qi,qj = int_0^s Q (-Theta_qi Theta_qj, Theta_qi,qj) (Appendix "Rod model").
    ///
    /// Not on the hot path (it allocates): the equations of motion use the contracted forms of
    /// [`Velocity`].
    pub fn mass_matrix_derivative(&mut self, q: &[f64; N]) -> [SMatrix<f64, N, N>; N] {
        let _ = self.configuration_pass(0.0, q);
        let n = self.w.len();
        let nch = 2 * N * N;
        let mut chan = vec![0.0; n * nch];
        for j in 0..n {
            let node = &self.nodes[j];
            for a in 0..N {
                for b in 0..N {
                    let x = node.th_q[a] * node.th_q[b];
                    let y = node.th_qq[a][b];
                    let k = 2 * (a * N + b);
                    chan[j * nch + k] = -node.c * x - node.s * y;
                    chan[j * nch + k + 1] = -node.s * x + node.c * y;
                }
            }
        }
        let mut cum = vec![0.0; n * nch];
        cumulate_generic(&self.quad, &self.w, &chan, &mut cum, nch);
        let mut out = [SMatrix::<f64, N, N>::zeros(); N];
        for j in 0..n {
            let node = &self.nodes[j];
            let wa = self.wa[j];
            let wi = self.wi[j];
            let pqq = |a: usize, b: usize| {
                let k = j * nch + 2 * (a * N + b);
                [cum[k], cum[k + 1]]
            };
            for k in 0..N {
                for a in 0..N {
                    for b in 0..N {
                        let pak = pqq(a, k);
                        let pbk = pqq(b, k);
                        let pa = self.pq[j][a];
                        let pb = self.pq[j][b];
                        out[k][(a, b)] += wa
                            * (pak[0] * pb[0] + pak[1] * pb[1] + pa[0] * pbk[0] + pa[1] * pbk[1])
                            + wi * (node.th_qq[a][k] * node.th_q[b]
                                + node.th_q[a] * node.th_qq[b][k]);
                    }
                }
            }
        }
        out
    }

    /// Curvature phi(s; q) at every quadrature node, for outputs: (s_j, phi_j).
    pub fn curvature_at_nodes(&self, q: &[f64; N]) -> Vec<(f64, f64)> {
        self.quad
            .nodes()
            .iter()
            .map(|&s| (s, self.ansatz.value(s, q)))
            .collect()
    }

    /// Largest |phi(s; q)| over [0, L0] and where: the nodes and both ends are scanned, then the
    /// best bracket is refined by golden-section search (to ~1e-10 L0). Returns (phi at the
    /// peak [1/m] (signed), s_peak [m]).
    pub fn peak_curvature(&self, q: &[f64; N]) -> (f64, f64) {
        let l = self.phys.rod.length;
        let nodes = self.quad.nodes();
        let mut grid = Vec::with_capacity(nodes.len() + 2);
        grid.push(0.0);
        grid.extend_from_slice(nodes);
        grid.push(l);
        let f = |s: f64| self.ansatz.value(s, q).abs();
        let mut best = 0;
        let mut best_v = f64::NEG_INFINITY;
        for (i, &s) in grid.iter().enumerate() {
            let v = f(s);
            if v > best_v {
                best_v = v;
                best = i;
            }
        }
        let lo0 = grid[best.saturating_sub(1)];
        let hi0 = grid[(best + 1).min(grid.len() - 1)];
        let (mut lo, mut hi) = (lo0, hi0);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let mut f1 = f(x1);
        let mut f2 = f(x2);
        for _ in 0..60 {
            if hi - lo < 1e-12 * l {
                break;
            }
            if f1 < f2 {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            } else {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            }
        }
        let sm = 0.5 * (lo + hi);
        let s_best = if f(sm) > best_v { sm } else { grid[best] };
        (self.ansatz.value(s_best, q), s_best)
    }
}

/// Accumulators of the velocity sweep's second pass.
#[derive(Debug, Clone, Copy)]
struct Pass2<const N: usize> {
    /// 2 T.
    kin2: f64,
    coriolis: [f64; N],
    dt_dq: [f64; N],
    drag_force: [f64; N],
    damping_force: [f64; N],
    /// 3 D_d.
    drag3: f64,
    /// 2 D_l.
    damp2: f64,
}

impl<const N: usize> Pass2<N> {
    const ZERO: Self = Self {
        kin2: 0.0,
        coriolis: [0.0; N],
        dt_dq: [0.0; N],
        drag_force: [0.0; N],
        damping_force: [0.0; N],
        drag3: 0.0,
        damp2: 0.0,
    };

    /// Kinetic energy, drag and damping contributions of one node; `cf` = ((w c1, w c2),
    /// (w c3, w c4)).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn node(
        &mut self,
        node: &Node<N>,
        p_q: &[[f64; 2]; N],
        th_t: f64,
        wa: f64,
        wi: f64,
        cf: ((&f64, &f64), (&f64, &f64)),
        qd: &[f64; N],
    ) {
        let ((&wc1, &wc2), (&c3, &c4)) = cf;
        let mut pt = [0.0; 2];
        for i in 0..N {
            pt[0] += p_q[i][0] * qd[i];
            pt[1] += p_q[i][1] * qd[i];
        }
        let pt2 = pt[0] * pt[0] + pt[1] * pt[1];
        self.kin2 += wa * pt2 + wi * th_t * th_t;
        // Material-frame velocity (v1, v2) = Q^T P_t; weighted drag densities
        // w c1 |v1| v1, w c2 |v2| v2.
        let v1 = node.c * pt[0] + node.s * pt[1];
        let v2 = -node.s * pt[0] + node.c * pt[1];
        let f1 = wc1 * v1.abs() * v1;
        let f2 = wc2 * v2.abs() * v2;
        for i in 0..N {
            let m1 = node.c * p_q[i][0] + node.s * p_q[i][1];
            let m2 = -node.s * p_q[i][0] + node.c * p_q[i][1];
            self.drag_force[i] += m1 * f1 + m2 * f2;
            self.damping_force[i] +=
                c3 * (p_q[i][0] * pt[0] + p_q[i][1] * pt[1]) + c4 * node.th_q[i] * th_t;
        }
        // D_d density 1/3 (c1 |v1|^3 + c2 |v2|^3) = 1/3 (f1 v1 + f2 v2).
        self.drag3 += f1 * v1 + f2 * v2;
        self.damp2 += c3 * pt2 + c4 * th_t * th_t;
    }
}

/// Cumulative integrals of K planar channels at the nodes of a composite rule:
/// out[j] = int_0^{s_j} f = (sum of the full panels before) + sum_i cmat[j][i] f_i over the
/// panel's nodes, with `cmat` the in-panel integration matrix already scaled by the half panel
/// width (so the discrete P_q is the exact q-derivative of the discrete P).
///
/// With the reflection-symmetric split `csym` of an even-order rule (see [`split_cmat`]) the
/// orders 10, 8 and 6 use a fixed-size kernel with half the multiplications ([`cumulate_sym`]);
/// every other case uses the dense map ([`cumulate_any`]). Both are the same linear map up to
/// round-off (tested).
#[inline]
fn cumulate_pairs<const K: usize>(
    order: usize,
    cmat: &[f64],
    csym: Option<&(Vec<f64>, Vec<f64>)>,
    w: &[f64],
    chan: &[[[f64; 2]; K]],
    out: &mut [[[f64; 2]; K]],
) {
    if let Some((a, b)) = csym {
        match order {
            10 => return cumulate_sym::<10, 5, K>(a, b, w, chan, out),
            8 => return cumulate_sym::<8, 4, K>(a, b, w, chan, out),
            6 => return cumulate_sym::<6, 3, K>(a, b, w, chan, out),
            _ => {}
        }
    }
    cumulate_any(order, cmat, w, chan, out);
}

/// Reflection-symmetric split of the in-panel integration matrix C of an even-order rule with
/// nodes symmetric about the panel centre: with j' = n-1-j, i' = n-1-i, the rule satisfies
/// C[j'][i'] = w_i - C[j][i] (int over the whole panel minus the reflected part). Writing
/// e_i = f_i + f_i', o_i = f_i - f_i' (i < n/2), S_j = sum_i A[j][i] e_i and
/// D_j = sum_i B[j][i] o_i with A = C[j][i] + C[j][i'], B = C[j][i] - C[j][i'] (j, i < n/2):
/// int_{panel start}^{s_j} f = (S_j + D_j)/2 and int^{s_j'} f = W - (S_j - D_j)/2,
/// W = sum_{i < n/2} w_i e_i, i.e. n^2/2 instead of n^2 products per panel and channel.
/// Returns (A, B) row-major (n/2 x n/2), or None for an odd order or a rule whose matrix does
/// not have the symmetry to 1e-13 (relative to the panel weight).
fn split_cmat(order: usize, cmat: &[f64], w: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    if order % 2 != 0 || order == 0 || cmat.len() != order * order || w.len() < order {
        return None;
    }
    let wmax = w[..order].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for j in 0..order {
        for i in 0..order {
            let refl = cmat[(order - 1 - j) * order + (order - 1 - i)];
            let ok_w = (w[i] - w[order - 1 - i]).abs() <= 1e-13 * wmax;
            if !ok_w || (refl + cmat[j * order + i] - w[i]).abs() > 1e-13 * wmax {
                return None;
            }
        }
    }
    let h = order / 2;
    let mut a = vec![0.0; h * h];
    let mut b = vec![0.0; h * h];
    for j in 0..h {
        for i in 0..h {
            let c = cmat[j * order + i];
            let cr = cmat[j * order + (order - 1 - i)];
            a[j * h + i] = c + cr;
            b[j * h + i] = c - cr;
        }
    }
    Some((a, b))
}

/// [`cumulate_pairs`] by the reflection-symmetric split (order O = 2H, see [`split_cmat`]).
#[inline]
fn cumulate_sym<const O: usize, const H: usize, const K: usize>(
    a: &[f64],
    b: &[f64],
    w: &[f64],
    chan: &[[[f64; 2]; K]],
    out: &mut [[[f64; 2]; K]],
) {
    let mut am = [[0.0f64; H]; H];
    let mut bm = [[0.0f64; H]; H];
    for ((ra, rb), (sa, sb)) in am
        .iter_mut()
        .zip(bm.iter_mut())
        .zip(a.chunks_exact(H).zip(b.chunks_exact(H)))
    {
        ra.copy_from_slice(sa);
        rb.copy_from_slice(sb);
    }
    let mut base = [[0.0f64; 2]; K];
    for ((v, o), wp) in chan
        .chunks_exact(O)
        .zip(out.chunks_exact_mut(O))
        .zip(w.chunks_exact(O))
    {
        let (Ok(v), Ok(o), Ok(wp)) = (
            <&[[[f64; 2]; K]; O]>::try_from(v),
            <&mut [[[f64; 2]; K]; O]>::try_from(o),
            <&[f64; O]>::try_from(wp),
        ) else {
            continue;
        };
        let mut e = [[[0.0f64; 2]; K]; H];
        let mut od = [[[0.0f64; 2]; K]; H];
        let mut tot = [[0.0f64; 2]; K];
        for i in 0..H {
            for k in 0..K {
                for c in 0..2 {
                    e[i][k][c] = v[i][k][c] + v[O - 1 - i][k][c];
                    od[i][k][c] = v[i][k][c] - v[O - 1 - i][k][c];
                    tot[k][c] += wp[i] * e[i][k][c];
                }
            }
        }
        for j in 0..H {
            let mut s = [[0.0f64; 2]; K];
            let mut d = [[0.0f64; 2]; K];
            for i in 0..H {
                let (ra, rb) = (am[j][i], bm[j][i]);
                for k in 0..K {
                    for c in 0..2 {
                        s[k][c] += ra * e[i][k][c];
                        d[k][c] += rb * od[i][k][c];
                    }
                }
            }
            for k in 0..K {
                for c in 0..2 {
                    o[j][k][c] = base[k][c] + 0.5 * (s[k][c] + d[k][c]);
                    o[O - 1 - j][k][c] = base[k][c] + (tot[k][c] - 0.5 * (s[k][c] - d[k][c]));
                }
            }
        }
        for k in 0..K {
            for c in 0..2 {
                base[k][c] += tot[k][c];
            }
        }
    }
}

/// [`cumulate_pairs`] for any order.
fn cumulate_any<const K: usize>(
    order: usize,
    cmat: &[f64],
    w: &[f64],
    chan: &[[[f64; 2]; K]],
    out: &mut [[[f64; 2]; K]],
) {
    let mut base = [[0.0f64; 2]; K];
    for ((v, o), wp) in chan
        .chunks_exact(order)
        .zip(out.chunks_exact_mut(order))
        .zip(w.chunks_exact(order))
    {
        for (oj, row) in o.iter_mut().zip(cmat.chunks_exact(order)) {
            let mut acc = base;
            for (r, vi) in row.iter().zip(v) {
                for k in 0..K {
                    acc[k][0] += r * vi[k][0];
                    acc[k][1] += r * vi[k][1];
                }
            }
            *oj = acc;
        }
        for (wi, vi) in wp.iter().zip(v) {
            for k in 0..K {
                base[k][0] += wi * vi[k][0];
                base[k][1] += wi * vi[k][1];
            }
        }
    }
}

/// Cumulative integral of `nch` interleaved channels on `quad` (allocation-free helper for the
/// non-hot paths).
fn cumulate_generic(quad: &CompositeGauss, w: &[f64], chan: &[f64], cum: &mut [f64], nch: usize) {
    let order = quad.order();
    let panels = quad.panels();
    let cmat = quad.cumulative_matrix();
    let (a, b) = quad.interval();
    let h2 = 0.5 * (b - a) / panels as f64;
    let mut base = vec![0.0; nch];
    for p in 0..panels {
        let off = p * order;
        for j in 0..order {
            let row = &cmat[j * order..(j + 1) * order];
            let o = &mut cum[(off + j) * nch..(off + j + 1) * nch];
            o.copy_from_slice(&base);
            for (i, r) in row.iter().enumerate() {
                let v = &chan[(off + i) * nch..(off + i + 1) * nch];
                for c in 0..nch {
                    o[c] += h2 * r * v[c];
                }
            }
        }
        for i in 0..order {
            let v = &chan[(off + i) * nch..(off + i + 1) * nch];
            for c in 0..nch {
                base[c] += w[off + i] * v[c];
            }
        }
    }
}

#[cfg(test)]
mod cumulate_tests {
    use super::*;

    /// The symmetric-split kernels give the dense in-panel map to round-off, for every order
    /// they serve (and the odd order falls back to the dense map), on a smooth and a rough
    /// channel set.
    #[test]
    fn split_kernels_match_the_dense_map() {
        for (panels, order) in [(16, 10), (5, 8), (3, 6), (4, 7)] {
            let quad = CompositeGauss::new(0.0, 0.2, panels, order).unwrap();
            let h2 = 0.5 * 0.2 / panels as f64;
            let cmat: Vec<f64> = quad.cumulative_matrix().iter().map(|c| h2 * c).collect();
            let w = quad.weights();
            let split = split_cmat(order, &cmat, w);
            assert_eq!(split.is_some(), order % 2 == 0, "order {order}");
            let n = quad.len();
            let chan: Vec<[[f64; 2]; 2]> = quad
                .nodes()
                .iter()
                .enumerate()
                .map(|(j, &s)| {
                    let r = if j % 3 == 0 { 1.0 } else { -0.7 };
                    [[(40.0 * s).sin(), r], [s * s - 0.01, (-(s * 30.0)).exp()]]
                })
                .collect();
            let mut dense = vec![[[0.0; 2]; 2]; n];
            cumulate_any(order, &cmat, w, &chan, &mut dense);
            let mut fast = vec![[[0.0; 2]; 2]; n];
            cumulate_pairs(order, &cmat, split.as_ref(), w, &chan, &mut fast);
            // Scale: the integral of |f| over the whole rod.
            let scale: f64 = chan
                .iter()
                .zip(w)
                .map(|(c, wj)| wj * c.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())))
                .sum();
            for (a, b) in dense
                .iter()
                .flatten()
                .flatten()
                .zip(fast.iter().flatten().flatten())
            {
                assert!((a - b).abs() <= 1e-14 * scale, "order {order}: {a} vs {b}");
            }
        }
    }
}
