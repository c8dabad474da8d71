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
//! w_j; the cumulative integrals (P_q and the velocity-dependent ones) go through rod-core's
//! [`PanelCumulator`] (panel sums plus the in-panel integration matrix), so the discrete P_q is
//! the exact q-derivative of the discrete P and every energy identity holds to round-off.
//!
//! **Where Theta comes from.** An ansatz with a closed-form angle
//! ([`CurvatureAnsatz::has_closed_form_angle`], all built-ins) supplies Theta and its
//! q-derivatives ([`CurvatureAnsatz::eval_nodes`]). Otherwise the model integrates the
//! curvature jets itself, Theta_jet(s_j) = int_0^{s_j} (phi, phi_q, phi_qq) by the same
//! cumulative kernel (one [`Jet`] per node), so a user ansatz that implements only
//! `names` and `curvature_jet` never calls the adaptive default `angle_jet`; its discrete
//! Theta is exactly the discrete integral of its discrete phi.
//!
//! **Activation and damping.** The activation is any `drag_muscle::ActivationLaw`, sampled at
//! the nodes by a `drag_muscle::NodeActivation` (the wave's formula written once, in
//! drag-muscle); the damping any `drag_muscle::DampingLaw`, whose coefficients are sampled
//! once per model into the weighted per-node constants.
//!
//! One right-hand side is two sweeps over the nodes:
//! [`RomModel::configuration_pass`] (ansatz jets, one sin/cos per node, activation, P_q by one
//! fused cumulative sum, M, V^e, V^r, dV/dq, dV^r/dt) and a velocity sweep without
//! transcendental calls (the Coriolis / centrifugal terms, drag, damping), see
//! [`RomModel::velocity_pass`].

use crate::config::RomConfig;
use crate::error::RomError;
use drag_muscle::{ActivationLaw, DampingLaw, NodeActivation, QuadraticDrag};
use nalgebra::SMatrix;
use rod_core::ansatz::{CurvatureAnsatz, Jet};
use rod_core::params::RodParams;
use rod_core::quadrature::{CompositeGauss, PanelCumulator};

/// The scalar the readable reference passes run on: `f64` (the reference path itself) or a
/// forward-mode dual number of `num-dual` (the exact Jacobian, [`crate::jacobian`]). Every
/// operation of the passes is written once, generically; instantiated at `f64` it performs the
/// same floating-point operations in the same order as the plain f64 code it replaced (the
/// fused kernel is checked against it in `tests/fused.rs`, the runs bit for bit downstream).
pub(crate) trait RomScalar: num_dual::DualNum<Primitive = f64> + Copy {
    /// sin theta_j, cos theta_j at every node.
    fn sin_cos_batch(theta: &[Self], sin: &mut [Self], cos: &mut [Self]);
    /// The rule's cumulative integrals of M planar channels per node. The cumulative integral
    /// is linear, so a dual number's is the f64 kernel applied to its value and to each of its
    /// derivative components (`scratch`: two f64 buffers, resized as needed).
    fn cumulate<const M: usize>(
        cum: &PanelCumulator,
        values: &[[[Self; 2]; M]],
        out: &mut [[[Self; 2]; M]],
        scratch: &mut [Vec<[[f64; 2]; M]>; 2],
    );
}

impl RomScalar for f64 {
    #[inline(always)]
    fn sin_cos_batch(theta: &[f64], sin: &mut [f64], cos: &mut [f64]) {
        crate::fastmath::sin_cos_batch(theta, sin, cos);
    }
    #[inline(always)]
    fn cumulate<const M: usize>(
        cum: &PanelCumulator,
        values: &[[[f64; 2]; M]],
        out: &mut [[[f64; 2]; M]],
        _scratch: &mut [Vec<[[f64; 2]; M]>; 2],
    ) {
        cum.cumulate(values, out);
    }
}

/// Per-node cache of the configuration sweep (P_q is cached separately, see `Sweeps::pq`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node<T, const N: usize> {
    /// Theta_q.
    pub(crate) th_q: [T; N],
    /// Theta_qq.
    pub(crate) th_qq: [[T; N]; N],
    /// cos theta, sin theta.
    pub(crate) c: T,
    pub(crate) s: T,
}

impl<T: RomScalar, const N: usize> Node<T, N> {
    fn zero() -> Self {
        Self {
            th_q: [T::zero(); N],
            th_qq: [[T::zero(); N]; N],
            c: T::one(),
            s: T::zero(),
        }
    }
}

/// Per-node contributions of the Euler-Lagrange velocity sweep (computed for all nodes by one
/// branch-free elementwise loop, then summed).
#[derive(Debug, Clone, Copy)]
struct LagTerms<T, const N: usize> {
    /// w (rho A |P_t|^2 + rho I Theta_t^2).
    kin2: T,
    /// w (c1 |v1|^3 + c2 |v2|^3).
    drag3: T,
    /// w (c3 |P_t|^2 + c4 Theta_t^2).
    damp2: T,
    coriolis: [T; N],
    drag: [T; N],
    damp: [T; N],
}

impl<T: RomScalar, const N: usize> LagTerms<T, N> {
    fn zero() -> Self {
        Self {
            kin2: T::zero(),
            drag3: T::zero(),
            damp2: T::zero(),
            coriolis: [T::zero(); N],
            drag: [T::zero(); N],
            damp: [T::zero(); N],
        }
    }
}

/// Per-node constants of a model, each multiplied by its quadrature weight: nodes s_j [m],
/// weights w_j, w rho A, w rho I, w EI, w c1..w c4 (drag and damping coefficients).
#[derive(Debug, Clone)]
pub(crate) struct Weights {
    pub(crate) s: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) wa: Vec<f64>,
    pub(crate) wi: Vec<f64>,
    pub(crate) wei: Vec<f64>,
    pub(crate) wc1: Vec<f64>,
    pub(crate) wc2: Vec<f64>,
    pub(crate) wc3: Vec<f64>,
    pub(crate) wc4: Vec<f64>,
}

/// The buffers of one evaluation of the reference passes over the scalar T.
#[derive(Debug, Clone)]
pub(crate) struct Sweeps<T, const N: usize> {
    /// theta = theta0 + Theta, sin theta, cos theta at the nodes (batched frame evaluation).
    pub(crate) theta: Vec<T>,
    sin_th: Vec<T>,
    cos_th: Vec<T>,
    pub(crate) nodes: Vec<Node<T, N>>,
    /// (phi, phi_q) at the nodes.
    pub(crate) curv: Vec<(T, [T; N])>,
    /// P_q at the nodes (lab components), from the last configuration sweep.
    pub(crate) pq: Vec<[[T; 2]; N]>,
    /// Velocity sweep caches: Theta_t, Theta_qq[qdot, qdot] (Lagrange), Theta_qq qdot
    /// (Hamilton).
    pub(crate) th_t: Vec<T>,
    pub(crate) qq: Vec<T>,
    g: Vec<[T; N]>,
    /// Per-node terms of the Euler-Lagrange sweep's second pass.
    lag: Vec<LagTerms<T, N>>,
    /// Integrand / cumulative buffers: N planar channels (P_q, d(P_t)/dq) and one (A).
    chan_n: Vec<[[T; 2]; N]>,
    cum_n: Vec<[[T; 2]; N]>,
    chan_1: Vec<[[T; 2]; 1]>,
    pub(crate) cum_1: Vec<[[T; 2]; 1]>,
    /// f64 scratch of the dual cumulative integrals (N channels, one channel).
    scr_n: [Vec<[[f64; 2]; N]>; 2],
    scr_1: [Vec<[[f64; 2]; 1]>; 2],
}

impl<T: RomScalar, const N: usize> Sweeps<T, N> {
    /// Buffers for `n` nodes.
    pub(crate) fn new(n: usize) -> Self {
        let z = T::zero();
        Self {
            theta: vec![z; n],
            sin_th: vec![z; n],
            cos_th: vec![T::one(); n],
            nodes: vec![Node::zero(); n],
            curv: vec![(z, [z; N]); n],
            pq: vec![[[z; 2]; N]; n],
            th_t: vec![z; n],
            qq: vec![z; n],
            g: vec![[z; N]; n],
            lag: vec![LagTerms::zero(); n],
            chan_n: vec![[[z; 2]; N]; n],
            cum_n: vec![[[z; 2]; N]; n],
            chan_1: vec![[[z; 2]; 1]; n],
            cum_1: vec![[[z; 2]; 1]; n],
            scr_n: [Vec::new(), Vec::new()],
            scr_1: [Vec::new(), Vec::new()],
        }
    }
}

/// The configuration-sweep integrals over the scalar T (see [`Configuration`]; `mass` as
/// the full symmetric array).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ConfigTerms<T, const N: usize> {
    pub(crate) mass: [[T; N]; N],
    pub(crate) elastic: T,
    pub(crate) muscle: T,
    pub(crate) grad_elastic: [T; N],
    pub(crate) grad_muscle: [T; N],
    pub(crate) muscle_power: T,
    pub(crate) tip: [T; 2],
}

/// The velocity-sweep integrals over the scalar T (see [`Velocity`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct VelocityTerms<T, const N: usize> {
    pub(crate) kinetic: T,
    pub(crate) coriolis: [T; N],
    pub(crate) dt_dq: [T; N],
    pub(crate) drag_force: [T; N],
    pub(crate) damping_force: [T; N],
    pub(crate) drag_rayleigh: T,
    pub(crate) damping_rayleigh: T,
    pub(crate) dissipated_power: T,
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
    /// Damping law: coefficients c_t(s) [kg/(m s)], c_r(s) [kg m/s].
    pub damping: DampingLaw,
    /// zeta2 [-].
    pub zeta2: f64,
    /// Base angle theta0 [rad].
    pub theta0: f64,
    /// Activation u(s, t) in [0, 1] (none, the stiffening wave, or any user law).
    pub activation: ActivationLaw,
    /// det M threshold [units of q].
    pub det_threshold: f64,
}

impl RomPhysics {
    /// From a configuration (validated here, see [`RomConfig::validate`]).
    pub fn from_config(c: &RomConfig) -> Result<Self, RomError> {
        c.validate()?;
        Ok(Self {
            rod: c.rod,
            drag: QuadraticDrag::new(&c.drag)?,
            damping: c.damping.clone(),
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
    /// Nodes, weights and the weighted coefficient profiles.
    k: Weights,
    /// The activation sampled at the nodes.
    act: NodeActivation,
    /// Theta from the ansatz's closed form (true) or by cumulative quadrature of the curvature
    /// jets (false, see the module docs).
    closed_form: bool,
    /// Batched ansatz output: angle jets and (phi, phi_q) at the nodes.
    jets: Vec<Jet<N>>,
    curv: Vec<(f64, [f64; N])>,
    /// Curvature jets at the nodes (the quadrature-Theta path).
    cjets: Vec<Jet<N>>,
    /// The reference passes' buffers (f64).
    sw: Sweeps<f64, N>,
    /// The rule's cumulative-integral kernel.
    cum: PanelCumulator,
    /// The fused, vectorised Euler-Lagrange kernel ([`crate::kernel`]).
    fused: crate::kernel::Fused<N>,
}

impl<A: CurvatureAnsatz<N>, const N: usize> RomModel<A, N> {
    /// A model of `ansatz` with the physics and quadrature of `config` (its integrator and
    /// times are not used here). Errors: an invalid configuration, `q0`/`qdot0` whose length
    /// is not the ansatz's N (the error names the field, N and the coordinate names), q0
    /// outside the ansatz's domain, a custom damping profile with a negative or non-finite
    /// coefficient.
    pub fn new(ansatz: A, config: &RomConfig) -> Result<Self, RomError> {
        config.validate_for(&ansatz)?;
        let phys = RomPhysics::from_config(config)?;
        Self::with_physics(
            ansatz,
            phys,
            config.quadrature.panels,
            config.quadrature.order,
        )
    }

    /// A model from physics and a quadrature of `panels` x `order` Gauss nodes on [0, L0].
    /// Errors: invalid rod parameters, activation or damping law (a custom profile is
    /// sampled at every node and must give finite coefficients >= 0), a non-finite theta0,
    /// a negative zeta2 or threshold, zero panels or nodes.
    pub fn with_physics(
        ansatz: A,
        phys: RomPhysics,
        panels: usize,
        order: usize,
    ) -> Result<Self, RomError> {
        phys.rod.validate()?;
        phys.activation.validate()?;
        phys.damping.validate()?;
        rod_core::error::finite("theta0", phys.theta0)?;
        rod_core::error::non_negative("zeta2", phys.zeta2)?;
        rod_core::error::non_negative("det_threshold", phys.det_threshold)?;
        let rod = phys.rod;
        let quad = CompositeGauss::new(0.0, rod.length, panels, order)?;
        let n = quad.len();
        let s = quad.nodes().to_vec();
        let w = quad.weights().to_vec();
        // Per-node constants, each already multiplied by its quadrature weight.
        let weighted = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
            s.iter().zip(&w).map(|(&x, &wj)| wj * f(x)).collect()
        };
        let wa = weighted(&|x| rod.rho_a(x));
        let wi = weighted(&|x| rod.rho_i(x));
        let wei = weighted(&|x| rod.ei(x));
        let wc1 = weighted(&|x| phys.drag.coefficients(rod.radius(x))[0]);
        let wc2 = weighted(&|x| phys.drag.coefficients(rod.radius(x))[1]);
        // Damping: sampled (and checked) once per node.
        let mut wc3 = Vec::with_capacity(n);
        let mut wc4 = Vec::with_capacity(n);
        for (&x, &wj) in s.iter().zip(&w) {
            let [ct, cr] = phys.damping.sample(&rod, x)?;
            wc3.push(wj * ct);
            wc4.push(wj * cr);
        }
        let cum = quad.cumulator().clone();
        let closed_form = ansatz.has_closed_form_angle();
        let s_nodes = s.clone();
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
            },
            &phys.activation,
            &cum,
            closed_form,
        );
        Ok(Self {
            ansatz,
            quad,
            k: Weights {
                s,
                w,
                wa,
                wi,
                wei,
                wc1,
                wc2,
                wc3,
                wc4,
            },
            act: NodeActivation::new(phys.activation.clone(), &s_nodes),
            closed_form,
            jets: vec![Jet::ZERO; n],
            curv: vec![(0.0, [0.0; N]); n],
            cjets: vec![Jet::ZERO; n],
            sw: Sweeps::new(n),
            cum,
            fused,
            phys,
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
        self.k.w.len()
    }

    /// The det M stop threshold.
    pub fn det_threshold(&self) -> f64 {
        self.phys.det_threshold
    }

    /// True when Theta comes from the ansatz's closed form, false when the model integrates
    /// the curvature jets itself (see the module docs).
    pub fn closed_form_angle(&self) -> bool {
        self.closed_form
    }

    /// Activation u(s_j, t) [-] and du/dt [1/s] at every quadrature node at time t [s], as the
    /// model uses them: (s_j, u, du/dt). Equal to the law's pointwise values (for the wave,
    /// drag-muscle's `NodeActivation`, exact for any steepness up to 1e6 1/m).
    pub fn activation_profile(&mut self, t: f64) -> Vec<(f64, f64, f64)> {
        let (u, du) = self.act.sample(t);
        self.k
            .s
            .iter()
            .zip(u.iter().zip(du))
            .map(|(&s, (&u, &du))| (s, u, du))
            .collect()
    }

    /// Angle jets and (phi, phi_q) at the nodes into `jets`, `curv`: the ansatz's closed form,
    /// or the cumulative integral of its curvature jets over the rule.
    pub(crate) fn ansatz_at_nodes(&mut self, q: &[f64; N]) {
        if self.closed_form {
            self.ansatz
                .eval_nodes(&self.k.s, q, &mut self.jets, &mut self.curv);
            return;
        }
        for ((cj, c), &x) in self
            .cjets
            .iter_mut()
            .zip(self.curv.iter_mut())
            .zip(&self.k.s)
        {
            *cj = self.ansatz.curvature_jet(x, q);
            *c = (cj.value, cj.grad);
        }
        self.cum.cumulate(&self.cjets, &mut self.jets);
    }

    /// Configuration sweep at (t, q): ansatz jets, frames, activation, P_q (cached per node) and
    /// the configuration-only integrals. Must precede [`RomModel::velocity_pass`].
    pub fn configuration_pass(&mut self, t: f64, q: &[f64; N]) -> Configuration<N> {
        let theta0 = self.phys.theta0;
        // Ansatz at all nodes in one call (the Lorentzian shares its s = 0 terms).
        self.ansatz_at_nodes(q);
        for ((x, node), th) in self
            .sw
            .theta
            .iter_mut()
            .zip(self.sw.nodes.iter_mut())
            .zip(&self.jets)
        {
            *x = theta0 + th.value;
            node.th_q = th.grad;
            node.th_qq = th.hess;
        }
        self.sw.curv.copy_from_slice(&self.curv);
        let active = !self.act.is_none();
        let (u_n, du_n) = self.act.sample(t);
        let c = configuration_sweep(
            &self.k,
            &self.cum,
            &mut self.sw,
            u_n,
            du_n,
            active,
            self.phys.zeta2,
        );
        Configuration {
            mass: SMatrix::<f64, N, N>::from_fn(|a, b| c.mass[a][b]),
            elastic: c.elastic,
            muscle: c.muscle,
            grad_elastic: c.grad_elastic,
            grad_muscle: c.grad_muscle,
            muscle_power: c.muscle_power,
            tip: c.tip,
        }
    }

    /// Velocity sweep at qdot, using the node cache of the last
    /// [`RomModel::configuration_pass`] (see [`velocity_sweep`]).
    pub(crate) fn velocity_sweep(&mut self, qd: &[f64; N], sweep: Sweep) -> Velocity<N> {
        let v = velocity_sweep(&self.k, &self.cum, &mut self.sw, qd, sweep);
        Velocity {
            kinetic: v.kinetic,
            coriolis: v.coriolis,
            dt_dq: v.dt_dq,
            drag_force: v.drag_force,
            damping_force: v.damping_force,
            drag_rayleigh: v.drag_rayleigh,
            damping_rayleigh: v.damping_rayleigh,
            dissipated_power: v.dissipated_power,
        }
    }

    /// The pieces the dual passes of [`crate::jacobian`] share with the reference path.
    #[allow(clippy::type_complexity)]
    pub(crate) fn parts(
        &mut self,
    ) -> (
        &A,
        &RomPhysics,
        &Weights,
        &PanelCumulator,
        &mut NodeActivation,
        &[Jet<N>],
        &[(f64, [f64; N])],
        &Sweeps<f64, N>,
    ) {
        (
            &self.ansatz,
            &self.phys,
            &self.k,
            &self.cum,
            &mut self.act,
            &self.jets,
            &self.curv,
            &self.sw,
        )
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
        self.fused
            .eval::<A, false>(&self.ansatz, t, self.phys.theta0, self.phys.zeta2, q, qd)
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
        let (r, e) =
            self.fused
                .eval::<A, true>(&self.ansatz, t, self.phys.theta0, self.phys.zeta2, q, qd);
        let e = e.unwrap_or(crate::kernel::SampleTerms {
            elastic: f64::NAN,
            muscle: f64::NAN,
            tip: [f64::NAN; 2],
        });
        (r, e)
    }

    /// The configuration-only integrals of an output sample at (t, q): M(q) (eq. mass-2) and
    /// the [`crate::kernel::SampleTerms`] (V^e = 1/2 int EI phi^2 ds, V^r = 1/2 int zeta2 EI
    /// phi^2 u ds [J], the tip int_0^L0 (cos theta, sin theta) ds [m]), by the fused kernel
    /// without its velocity, drag, damping and force terms: the same bits as the `mass` and
    /// the sample terms of [`RomModel::lagrange_sample`] at any qdot, at about half its cost
    /// (`examples/sample_cost.rs`). The output samples of a run use it (with T = 1/2 qdot^T M
    /// qdot).
    pub fn sample_configuration(
        &mut self,
        t: f64,
        q: &[f64; N],
    ) -> (SMatrix<f64, N, N>, crate::kernel::SampleTerms) {
        self.fused
            .eval_sample(&self.ansatz, t, self.phys.theta0, self.phys.zeta2, q)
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

    /// The ansatz, the physics and the fused kernel (the Jacobian's fast path).
    pub(crate) fn fused_parts(&mut self) -> (&A, &RomPhysics, &mut crate::kernel::Fused<N>) {
        (&self.ansatz, &self.phys, &mut self.fused)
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
        let n = self.k.w.len();
        // pqq[a][j][b] = P_{q_a q_b}(s_j): for each a, N planar channels cumulated at once.
        let mut pqq = vec![vec![[[0.0; 2]; N]; n]; N];
        let mut chan = vec![[[0.0; 2]; N]; n];
        for (a, out) in pqq.iter_mut().enumerate() {
            for (ch, node) in chan.iter_mut().zip(&self.sw.nodes) {
                for b in 0..N {
                    let x = node.th_q[a] * node.th_q[b];
                    let y = node.th_qq[a][b];
                    ch[b] = [-node.c * x - node.s * y, -node.s * x + node.c * y];
                }
            }
            self.cum.cumulate(&chan, out);
        }
        let mut out = [SMatrix::<f64, N, N>::zeros(); N];
        for j in 0..n {
            let node = &self.sw.nodes[j];
            let wa = self.k.wa[j];
            let wi = self.k.wi[j];
            for k in 0..N {
                for a in 0..N {
                    for b in 0..N {
                        let pak = pqq[a][j][k];
                        let pbk = pqq[b][j][k];
                        let pa = self.sw.pq[j][a];
                        let pb = self.sw.pq[j][b];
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

    /// Largest |phi(s; q)| over [0, L0] and where: the ansatz's
    /// [`CurvatureAnsatz::closed_form_peak`] where it has one (the Lorentzian families: s_peak =
    /// mu clamped to the arm, exact), else [`RomModel::peak_curvature_search`]. Returns (phi at
    /// the peak [1/m] (signed), s_peak [m]).
    pub fn peak_curvature(&self, q: &[f64; N]) -> (f64, f64) {
        match self.ansatz.closed_form_peak(q, self.phys.rod.length) {
            Some(p) => p,
            None => self.peak_curvature_search(q),
        }
    }

    /// [`RomModel::peak_curvature`] by search, for any ansatz (the reference path of the closed
    /// forms): the nodes and both ends are scanned, then the best bracket is refined by
    /// golden-section search (to 1e-12 L0 in bracket width; s_peak is as exact as the rounding
    /// of phi allows near a maximum, about sqrt(machine epsilon) / eps for the Lorentzian).
    pub fn peak_curvature_search(&self, q: &[f64; N]) -> (f64, f64) {
        let l = self.phys.rod.length;
        let nodes = self.quad.nodes();
        // The scan grid 0, s_1, .., s_n, L0 (without building it: no allocation per sample).
        let len = nodes.len() + 2;
        let grid = |i: usize| {
            if i == 0 {
                0.0
            } else if i <= nodes.len() {
                nodes[i - 1]
            } else {
                l
            }
        };
        let f = |s: f64| self.ansatz.value(s, q).abs();
        let mut best = 0;
        let mut best_v = f64::NEG_INFINITY;
        for i in 0..len {
            let v = f(grid(i));
            if v > best_v {
                best_v = v;
                best = i;
            }
        }
        let lo0 = grid(best.saturating_sub(1));
        let hi0 = grid((best + 1).min(len - 1));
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
        let s_best = if f(sm) > best_v { sm } else { grid(best) };
        (self.ansatz.value(s_best, q), s_best)
    }
}

/// The configuration sweep over the scalar T (the reference path at T = f64; the dual
/// paths of [`crate::jacobian`]): frames, P_q by one cumulative sum, M, V^e, V^r, their
/// gradients and dV^r/dt. Expects `sw.theta` (theta0 + Theta), `sw.nodes[j].th_q`,
/// `.th_qq` and `sw.curv` (phi, phi_q) filled; `u`, `du` are the activation and its rate at
/// the nodes (read only when `active`).
pub(crate) fn configuration_sweep<T: RomScalar, const N: usize>(
    k: &Weights,
    cum: &PanelCumulator,
    sw: &mut Sweeps<T, N>,
    u: &[T],
    du: &[T],
    active: bool,
    zeta2: f64,
) -> ConfigTerms<T, N> {
    // Frames: sin, cos of theta at all nodes in one batched kernel (crate::fastmath for f64).
    T::sin_cos_batch(&sw.theta, &mut sw.sin_th, &mut sw.cos_th);
    let z = T::zero();
    let mut tip = [z; 2];
    for (((node, ch), &w), (&sn, &cs)) in sw
        .nodes
        .iter_mut()
        .zip(sw.chan_n.iter_mut())
        .zip(&k.w)
        .zip(sw.sin_th.iter().zip(&sw.cos_th))
    {
        node.c = cs;
        node.s = sn;
        for i in 0..N {
            ch[i] = [-sn * node.th_q[i], cs * node.th_q[i]];
        }
        tip[0] += cs * w;
        tip[1] += sn * w;
    }
    // Potentials and their gradients.
    let mut elastic = z;
    let mut muscle = z;
    let mut muscle_power = z;
    let mut grad_elastic = [z; N];
    let mut grad_muscle = [z; N];
    for ((&(phi, phi_q), &wei), (&u, &ut)) in sw.curv.iter().zip(&k.wei).zip(u.iter().zip(du)) {
        let e2 = phi * (0.5 * wei) * phi;
        elastic += e2;
        let mut gv = [z; N];
        for i in 0..N {
            gv[i] = phi * wei * phi_q[i];
            grad_elastic[i] += gv[i];
        }
        if active {
            muscle += u * zeta2 * e2;
            muscle_power += ut * zeta2 * e2;
            for i in 0..N {
                grad_muscle[i] += u * zeta2 * gv[i];
            }
        }
    }
    T::cumulate(cum, &sw.chan_n, &mut sw.pq, &mut sw.scr_n);
    // Accumulate in a local array (register-resident), symmetric upper triangle.
    let mut m = [[z; N]; N];
    for ((node, p_q), (&wa, &wi)) in sw.nodes.iter().zip(&sw.pq).zip(k.wa.iter().zip(&k.wi)) {
        for a in 0..N {
            for b in a..N {
                m[a][b] += (p_q[a][0] * p_q[b][0] + p_q[a][1] * p_q[b][1]) * wa
                    + node.th_q[a] * wi * node.th_q[b];
            }
        }
    }
    let mass =
        std::array::from_fn(|a| std::array::from_fn(|b| if a <= b { m[a][b] } else { m[b][a] }));
    ConfigTerms {
        mass,
        elastic,
        muscle,
        grad_elastic,
        grad_muscle,
        muscle_power,
        tip,
    }
}

/// The velocity sweep over the scalar T at qdot, using the node cache of the last
/// [`configuration_sweep`] on `sw`. The Lagrange sweep fills `coriolis`
/// (h = int rho A P_q^T A + rho I Theta_q Theta_qq[qdot, qdot], with
/// A(s) = P_qq[qdot, qdot] = int_0^s Q (-Theta_t^2, Theta_qq[qdot, qdot]) by one 2-channel
/// cumulative sum); the Hamilton sweep fills `dt_dq` (2N channels
/// d(P_t)/dq_k = int_0^s Q (-Theta_qk Theta_t, (Theta_qq qdot)_k)).
///
/// The drag |v| v is differentiable with derivative 2 |v| (0 at v = 0); a dual number's |v|
/// takes the sign of its value (-1 at v = 0), which multiplies v = 0 there, so the dual
/// result is that derivative exactly on both sides.
pub(crate) fn velocity_sweep<T: RomScalar, const N: usize>(
    k: &Weights,
    cum: &PanelCumulator,
    sw: &mut Sweeps<T, N>,
    qd: &[T; N],
    sweep: Sweep,
) -> VelocityTerms<T, N> {
    let z = T::zero();
    // Pass 1: per-node Theta_t and the second-order terms, the integrands of the
    // cumulative channel(s).
    match sweep {
        Sweep::Lagrange => {
            for (((node, th_t), qq), ch) in sw
                .nodes
                .iter()
                .zip(sw.th_t.iter_mut())
                .zip(sw.qq.iter_mut())
                .zip(sw.chan_1.iter_mut())
            {
                let mut tt = z;
                let mut q2 = z;
                for a in 0..N {
                    tt += node.th_q[a] * qd[a];
                    let mut r = z;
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
            T::cumulate(cum, &sw.chan_1, &mut sw.cum_1, &mut sw.scr_1);
        }
        Sweep::Hamilton => {
            for (((node, th_t), gk), ch) in sw
                .nodes
                .iter()
                .zip(sw.th_t.iter_mut())
                .zip(sw.g.iter_mut())
                .zip(sw.chan_n.iter_mut())
            {
                let mut tt = z;
                for a in 0..N {
                    tt += node.th_q[a] * qd[a];
                }
                *th_t = tt;
                for kk in 0..N {
                    let mut g = z;
                    for b in 0..N {
                        g += node.th_qq[kk][b] * qd[b];
                    }
                    gk[kk] = g;
                    let x = node.th_q[kk] * tt;
                    ch[kk] = [-node.c * x - node.s * g, -node.s * x + node.c * g];
                }
            }
            T::cumulate(cum, &sw.chan_n, &mut sw.cum_n, &mut sw.scr_n);
        }
    }
    // Pass 2: the integrals (one specialised loop per sweep, no bounds checks).
    let mut acc = Pass2::<T, N>::zero();
    let common = sw
        .nodes
        .iter()
        .zip(&sw.pq)
        .zip(&sw.th_t)
        .zip(k.wa.iter().zip(&k.wi))
        .zip(k.wc1.iter().zip(&k.wc2).zip(k.wc3.iter().zip(&k.wc4)));
    match sweep {
        Sweep::Lagrange => {
            // Elementwise over the nodes (no loop-carried dependence, so it vectorises),
            // then the sums in node order.
            for (((((node, p_q), &th_t), (&wa, &wi)), cf), ((&qq, c), out)) in
                common.zip(sw.qq.iter().zip(&sw.cum_1).zip(sw.lag.iter_mut()))
            {
                let ((&wc1, &wc2), (&c3, &c4)) = cf;
                let c = c[0];
                let mut pt = [z; 2];
                for i in 0..N {
                    pt[0] += p_q[i][0] * qd[i];
                    pt[1] += p_q[i][1] * qd[i];
                }
                let pt2 = pt[0] * pt[0] + pt[1] * pt[1];
                out.kin2 = pt2 * wa + th_t * wi * th_t;
                let v1 = node.c * pt[0] + node.s * pt[1];
                let v2 = -node.s * pt[0] + node.c * pt[1];
                let f1 = v1.abs() * wc1 * v1;
                let f2 = v2.abs() * wc2 * v2;
                // Lab-frame drag force Q f: (Q^T P_qi) . f = P_qi . (Q f).
                let fx = node.c * f1 - node.s * f2;
                let fy = node.s * f1 + node.c * f2;
                for i in 0..N {
                    out.coriolis[i] =
                        (p_q[i][0] * c[0] + p_q[i][1] * c[1]) * wa + node.th_q[i] * wi * qq;
                    out.drag[i] = p_q[i][0] * fx + p_q[i][1] * fy;
                    out.damp[i] =
                        (p_q[i][0] * pt[0] + p_q[i][1] * pt[1]) * c3 + node.th_q[i] * c4 * th_t;
                }
                out.drag3 = f1 * v1 + f2 * v2;
                out.damp2 = pt2 * c3 + th_t * c4 * th_t;
            }
            for t in &sw.lag {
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
                common.zip(sw.g.iter().zip(&sw.cum_n))
            {
                let mut pt = [z; 2];
                for i in 0..N {
                    pt[0] += p_q[i][0] * qd[i];
                    pt[1] += p_q[i][1] * qd[i];
                }
                for kk in 0..N {
                    let c = ck[kk];
                    acc.dt_dq[kk] += (pt[0] * c[0] + pt[1] * c[1]) * wa + th_t * wi * gk[kk];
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
    let mut p = z;
    for i in 0..N {
        p += (drag_force[i] + damping_force[i]) * qd[i];
    }
    VelocityTerms {
        kinetic: kin2 * 0.5,
        coriolis,
        dt_dq,
        drag_force,
        damping_force,
        drag_rayleigh: drag3 / 3.0,
        damping_rayleigh: damp2 * 0.5,
        dissipated_power: p,
    }
}

/// Accumulators of the velocity sweep's second pass.
#[derive(Debug, Clone, Copy)]
struct Pass2<T, const N: usize> {
    /// 2 T.
    kin2: T,
    coriolis: [T; N],
    dt_dq: [T; N],
    drag_force: [T; N],
    damping_force: [T; N],
    /// 3 D_d.
    drag3: T,
    /// 2 D_l.
    damp2: T,
}

impl<T: RomScalar, const N: usize> Pass2<T, N> {
    fn zero() -> Self {
        let z = T::zero();
        Self {
            kin2: z,
            coriolis: [z; N],
            dt_dq: [z; N],
            drag_force: [z; N],
            damping_force: [z; N],
            drag3: z,
            damp2: z,
        }
    }

    /// Kinetic energy, drag and damping contributions of one node; `cf` = ((w c1, w c2),
    /// (w c3, w c4)).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn node(
        &mut self,
        node: &Node<T, N>,
        p_q: &[[T; 2]; N],
        th_t: T,
        wa: f64,
        wi: f64,
        cf: ((&f64, &f64), (&f64, &f64)),
        qd: &[T; N],
    ) {
        let ((&wc1, &wc2), (&c3, &c4)) = cf;
        let z = T::zero();
        let mut pt = [z; 2];
        for i in 0..N {
            pt[0] += p_q[i][0] * qd[i];
            pt[1] += p_q[i][1] * qd[i];
        }
        let pt2 = pt[0] * pt[0] + pt[1] * pt[1];
        self.kin2 += pt2 * wa + th_t * wi * th_t;
        // Material-frame velocity (v1, v2) = Q^T P_t; weighted drag densities
        // w c1 |v1| v1, w c2 |v2| v2.
        let v1 = node.c * pt[0] + node.s * pt[1];
        let v2 = -node.s * pt[0] + node.c * pt[1];
        let f1 = v1.abs() * wc1 * v1;
        let f2 = v2.abs() * wc2 * v2;
        for i in 0..N {
            let m1 = node.c * p_q[i][0] + node.s * p_q[i][1];
            let m2 = -node.s * p_q[i][0] + node.c * p_q[i][1];
            self.drag_force[i] += m1 * f1 + m2 * f2;
            self.damping_force[i] +=
                (p_q[i][0] * pt[0] + p_q[i][1] * pt[1]) * c3 + node.th_q[i] * c4 * th_t;
        }
        // D_d density 1/3 (c1 |v1|^3 + c2 |v2|^3) = 1/3 (f1 v1 + f2 v2).
        self.drag3 += f1 * v1 + f2 * v2;
        self.damp2 += pt2 * c3 + th_t * c4 * th_t;
    }
}
