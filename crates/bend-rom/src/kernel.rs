//! The Euler-Lagrange right-hand side in one fused, vectorised sweep over the quadrature nodes.
//!
//! [`crate::model::RomModel::configuration_pass`] and
//! [`crate::model::RomModel::velocity_pass`] are the readable reference: one node record at a
//! time, every integral of the Appendix as its own sum. This module computes exactly the
//! quantities the Euler-Lagrange equations need,
//!
//! M(q) qddot = Q(t, q, qdot),
//! Q = -(h + dV^e/dq + dV^r/dq + dD_d/dqdot + dD_l/dqdot),
//!
//! plus the dissipated power (dD_d/dqdot + dD_l/dqdot) . qdot and the muscle power dV^r/dt, from
//! the same discrete integrals (same nodes, weights and in-panel integration matrix), laid out
//! for the vector units:
//!
//! - structure of arrays: one `Vec<f64>` per per-node quantity, so every node loop is
//!   elementwise and branch-free (the Lorentzian's atan is [`rod_core::fastmath::atan`], sin/cos
//!   is [`crate::fastmath`]'s kernel) and the compiler vectorises it;
//! - blocks of 8 nodes read into local arrays, computed and stored back (locals cannot alias
//!   the buffers, so each block is straight-line vector code);
//! - nodes ordered panel-minor, node (panel p, in-panel index j) at slot j * pp + p with the
//!   panel count padded to pp, a multiple of 8 (padding nodes sit at s = 0 with zero weights),
//!   so that the cumulative integrals int_0^{s_j} f = (panels before) + sum_k C[j][k] f_k are
//!   vector operations across the panels: rod-core's [`PanelCumulator`] applied to blocks of 8
//!   panels (the same kernel as the reference path; even orders by the reflection-symmetric
//!   split of C);
//! - the activation from drag-muscle's `NodeActivation` on the kernel's own (permuted) nodes:
//!   for the stiffening wave the cached exp(a (s_j - c)) times one exp per time, then
//!   `WaveSnapshot::u_du_from_exp` inline in the node loop (the fast path); any other law is
//!   sampled into per-node u, du/dt buffers first (the slow path);
//! - Theta and its q-derivatives from the ansatz's `eval_nodes_soa` when it has a closed form,
//!   else by the same cumulative kernel applied to its curvature jets (see `crate::model`);
//! - per-node integrands combined before summing: with P_t = P_q qdot,
//!   (v1, v2) = Q^T P_t, f = (w c1 |v1| v1, w c2 |v2| v2), the lab vector
//!   G = w rho A A + Q f + w c3 P_t (A = P_qq[qdot, qdot], the velocity-dependent channel) and
//!   the scalar g = w rho I Theta_qq[qdot, qdot] + w c4 Theta_t, the force is
//!   Q_i = -sum_j [P_qi . G + Theta_qi g + w EI phi (1 + zeta2 u) phi_qi];
//! - sums over the nodes in eight fixed lanes (node j into lane j mod 8, then a fixed pairwise
//!   combination), an order that does not depend on the instruction set.
//!
//! The kernel is compiled for the portable baseline, x86-64-v3 (AVX2) and x86-64-v4 (AVX-512),
//! and the best one the CPU has is picked at run time ([`pulp::Arch`]). No fused multiply-add
//! is used, so every variant gives the same bits. It agrees with the reference path to
//! round-off (tested in `tests/fused.rs`).

pub(crate) mod tangent;

use crate::fastmath::{sin_cos_reduced, FAST_LIMIT};
use drag_muscle::{ActivationLaw, NodeActivation, WaveSnapshot};
use nalgebra::SMatrix;
use rod_core::ansatz::{CurvatureAnsatz, NodeJets};
use rod_core::quadrature::PanelCumulator;

/// What one Euler-Lagrange right-hand side needs, from
/// [`crate::model::RomModel::lagrange_rhs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagrangeRhs<const N: usize> {
    /// Mass matrix M(q) (eq. mass-2).
    pub mass: SMatrix<f64, N, N>,
    /// Generalised force Q = -(h + dV^e/dq + dV^r/dq + dD_d/dqdot + dD_l/dqdot), so that
    /// M qddot = Q (units of q's conjugate force: N for a length coordinate).
    pub force: [f64; N],
    /// Dissipated power (dD_d/dqdot + dD_l/dqdot) . qdot = 3 D_d + 2 D_l [W].
    pub dissipated_power: f64,
    /// Muscle power dV^r/dt at fixed q = 1/2 int zeta2 EI phi^2 du/dt ds [W].
    pub muscle_power: f64,
}

/// Configuration-only integrals for an output sample, from
/// [`crate::model::RomModel::lagrange_sample`] (the same sums as
/// [`crate::model::Configuration`]'s fields of the same names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleTerms {
    /// Elastic energy V^e = 1/2 int EI phi^2 ds [J].
    pub elastic: f64,
    /// Rigidity energy V^r = 1/2 int zeta2 EI phi^2 u ds [J].
    pub muscle: f64,
    /// Tip position P(L0) = int_0^L0 (cos theta, sin theta) ds [m].
    pub tip: [f64; 2],
}

/// Lanes of the blocked node loops: every per-node buffer is read and written in blocks of L
/// nodes (local arrays that cannot alias the buffers, so each block is straight-line vector
/// code), and every sum over the nodes runs in L lanes.
const L: usize = 8;

/// A block of L nodes.
type B = [f64; L];

/// The buffer `v` (length a multiple of L) as blocks (empty if it is not).
#[inline(always)]
fn blocks(v: &[f64]) -> &[B] {
    pulp::bytemuck::try_cast_slice(v).unwrap_or_default()
}

/// The buffer `v` (length a multiple of L) as mutable blocks (empty if it is not).
#[inline(always)]
fn blocks_mut(v: &mut [f64]) -> &mut [B] {
    pulp::bytemuck::try_cast_slice_mut(v).unwrap_or_default()
}

/// The fixed pairwise combination of the L lane sums (node slot j goes to lane j mod L, then
/// this tree): the order of every sum is the same whatever the SIMD width.
#[inline(always)]
fn combine(acc: &B) -> f64 {
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// One block's frames: (sin theta, cos theta) of theta = theta0 + Theta at each lane and the
/// 2N integrand channels of P_q, (-sin theta Theta_qi, cos theta Theta_qi). The flag is false
/// if some lane is outside the fast sin/cos range or NaN (then [`Work::fix_large_angles`]).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn frame_block<const N: usize>(theta0: f64, th: &B, thq: &[B; N]) -> (bool, B, B, [B; N], [B; N]) {
    let mut fast = true;
    let (mut s_b, mut c_b) = ([0.0; L], [0.0; L]);
    for l in 0..L {
        let x = theta0 + th[l];
        // False for |x| > FAST_LIMIT and for NaN.
        fast &= x.abs() < FAST_LIMIT;
        (s_b[l], c_b[l]) = sin_cos_reduced(x);
    }
    let (mut tq, mut nq) = ([[0.0; L]; N], [[0.0; L]; N]);
    for i in 0..N {
        for l in 0..L {
            tq[i][l] = -s_b[l] * thq[i][l];
            nq[i][l] = c_b[l] * thq[i][l];
        }
    }
    (fast, s_b, c_b, tq, nq)
}

/// One block's weighted elastic energy density 1/2 w EI phi^2 [J] (`wei` = w EI).
#[inline(always)]
fn half_block(wei: &B, phi: &B) -> B {
    std::array::from_fn(|l| 0.5 * wei[l] * phi[l] * phi[l])
}

/// Stores block `bi` of the 2N P_q channels (channel-major, `nb` blocks per channel).
#[inline(always)]
fn store_frame<const N: usize>(chan: &mut [B], nb: usize, bi: usize, tq: &[B; N], nq: &[B; N]) {
    for i in 0..N {
        chan[2 * i * nb + bi] = tq[i];
        chan[(2 * i + 1) * nb + bi] = nq[i];
    }
}

/// Adds one block's mass-matrix terms w rho A P_qa . P_qb + w rho I Theta_qa Theta_qb
/// (a <= b; `wa` = w rho A, `wi` = w rho I, P_q = (px, py)) to the lane sums `acc`. The lane
/// loop is innermost, so that each (a, b) is one vector expression; every lane sum gets the
/// same operations in the same order whatever the loop order.
#[inline(always)]
fn add_mass_block<const N: usize>(
    acc: &mut [[B; N]; N],
    wa: &B,
    wi: &B,
    px: &[B; N],
    py: &[B; N],
    thq: &[B; N],
) {
    for a in 0..N {
        for b in a..N {
            for l in 0..L {
                acc[a][b][l] += wa[l] * (px[a][l] * px[b][l] + py[a][l] * py[b][l])
                    + wi[l] * thq[a][l] * thq[b][l];
            }
        }
    }
}

/// Per-node constants in the kernel's layout: s [m], w, w rho A, w rho I, w EI, w c1..w c4.
#[derive(Debug, Clone)]
struct Consts {
    s: Vec<f64>,
    w: Vec<f64>,
    wa: Vec<f64>,
    wi: Vec<f64>,
    wei: Vec<f64>,
    wc1: Vec<f64>,
    wc2: Vec<f64>,
    wc3: Vec<f64>,
    wc4: Vec<f64>,
}

/// Scratch buffers of one evaluation (all `slots` long per channel, in the kernel's layout).
#[derive(Debug, Clone)]
struct Work<const N: usize> {
    jets: NodeJets<N>,
    /// sin theta, cos theta.
    sn: Vec<f64>,
    cs: Vec<f64>,
    /// Theta_t = Theta_q . qdot.
    theta_t: Vec<f64>,
    /// Theta_qq[qdot, qdot].
    theta_qq_qd: Vec<f64>,
    /// w EI phi (1 + zeta2 u).
    stiff: Vec<f64>,
    /// zeta2 du/dt 1/2 w EI phi^2 (muscle power per node).
    power: Vec<f64>,
    /// 1/2 w EI phi^2 and zeta2 u times it (filled for output samples only).
    ve: Vec<f64>,
    vr: Vec<f64>,
    /// 2N + 2 integrand channels (P_qi x, y for each i; A x, y) and their cumulative
    /// integrals; per channel the panel totals and the integral up to each panel (pp each).
    chan: Vec<f64>,
    cum: Vec<f64>,
    tot: Vec<f64>,
    base: Vec<f64>,
    /// The quadrature-Theta path: 1 + N + N (N + 1)/2 channels (phi, phi_q, the upper half of
    /// phi_qq) and the same cumulative buffers (empty for a closed-form ansatz).
    achan: Vec<f64>,
    acum: Vec<f64>,
    atot: Vec<f64>,
    abase: Vec<f64>,
}

/// Buffers and permuted per-node constants of the fused kernel.
///
/// Layout: the panels are padded to `pp` (a multiple of L) with empty panels whose nodes sit
/// at s = 0 with zero weights (their terms are exactly zero, and being last they feed no
/// cumulative sum), and node (panel p, in-panel index j) sits at slot j * pp + p.
#[derive(Debug, Clone)]
pub(crate) struct Fused<const N: usize> {
    arch: pulp::Arch,
    order: usize,
    /// Padded panel count (multiple of L).
    pp: usize,
    /// The rule's in-panel cumulative kernel (shared with the reference path).
    cum: PanelCumulator,
    consts: Consts,
    /// The activation at the kernel's nodes, and scratch for a wave cache with several
    /// reference points (exp(a (s_j - alpha)) gathered per node).
    act: NodeActivation,
    e_buf: Vec<f64>,
    /// Theta from `eval_nodes_soa` (true) or by quadrature of the curvature jets (false).
    closed_form: bool,
    work: Work<N>,
    /// Scratch of the Jacobian's tangent ([`tangent`]).
    tan: tangent::TanWork,
}

/// Per-node inputs of [`Fused::new`], in the rule's own (panel-major) order.
pub(crate) struct NodeConstants<'a> {
    pub s: &'a [f64],
    pub w: &'a [f64],
    pub wa: &'a [f64],
    pub wi: &'a [f64],
    pub wei: &'a [f64],
    pub wc: [&'a [f64]; 4],
}

/// The activation at the kernel's nodes at one time.
#[derive(Clone, Copy)]
enum NodeU<'a> {
    /// u = du/dt = 0.
    Zero,
    /// The stiffening wave: exp(a (s_j - alpha(t))) = e[j] * g, then (u, du/dt) by
    /// drag-muscle's `WaveSnapshot::u_du_from_exp`.
    Wave {
        snap: WaveSnapshot,
        e: &'a [f64],
        g: f64,
    },
    /// Any other law, sampled per node.
    Sampled { u: &'a [f64], du: &'a [f64] },
}

/// [`NodeU`] read as blocks of L nodes.
#[derive(Clone, Copy)]
enum NodeUBlocks<'a> {
    Zero,
    Wave {
        snap: WaveSnapshot,
        e: &'a [B],
        g: f64,
    },
    Sampled {
        u: &'a [B],
        du: &'a [B],
    },
}

impl<'a> NodeU<'a> {
    #[inline(always)]
    fn blocks(self) -> NodeUBlocks<'a> {
        match self {
            NodeU::Zero => NodeUBlocks::Zero,
            NodeU::Wave { snap, e, g } => NodeUBlocks::Wave {
                snap,
                e: blocks(e),
                g,
            },
            NodeU::Sampled { u, du } => NodeUBlocks::Sampled {
                u: blocks(u),
                du: blocks(du),
            },
        }
    }
}

impl NodeUBlocks<'_> {
    /// True if every block of `nb` is present.
    #[inline(always)]
    fn has(&self, nb: usize) -> bool {
        match self {
            NodeUBlocks::Zero => true,
            NodeUBlocks::Wave { e, .. } => e.len() == nb,
            NodeUBlocks::Sampled { u, du } => u.len() == nb && du.len() == nb,
        }
    }

    /// (u, du/dt) of block `bi` (present by [`NodeUBlocks::has`]).
    #[inline(always)]
    fn block(&self, bi: usize) -> (B, B) {
        match *self {
            NodeUBlocks::Zero => ([0.0; L], [0.0; L]),
            NodeUBlocks::Wave { snap, e, g } => {
                let e = e[bi];
                let (mut u, mut du) = ([0.0; L], [0.0; L]);
                for l in 0..L {
                    (u[l], du[l]) = snap.u_du_from_exp(e[l] * g);
                }
                (u, du)
            }
            NodeUBlocks::Sampled { u, du } => (u[bi], du[bi]),
        }
    }
}

/// The activation of `act` at time t [s] in the kernel's layout: the wave's cached factors
/// (with one reference point, the cache itself; with several, gathered into `e_buf`), or the
/// law sampled per node.
fn node_activation<'a>(act: &'a mut NodeActivation, e_buf: &'a mut [f64], t: f64) -> NodeU<'a> {
    if act.is_none() {
        return NodeU::Zero;
    }
    if act.law().as_wave().is_some() {
        let single = act.reference_points() == 1;
        return match act.wave_nodes(t) {
            Some(w) if single => NodeU::Wave {
                snap: w.snap,
                e: w.e_node,
                g: w.g.first().copied().unwrap_or(0.0),
            },
            Some(w) => {
                for (j, e) in e_buf.iter_mut().enumerate() {
                    *e = w.exp_at(j);
                }
                NodeU::Wave {
                    snap: w.snap,
                    e: e_buf,
                    g: 1.0,
                }
            }
            None => NodeU::Zero,
        };
    }
    let (u, du) = act.sample(t);
    NodeU::Sampled { u, du }
}

impl<const N: usize> Fused<N> {
    /// Number of cumulative channels of the motion: P_q (N planar) and A (one planar).
    const K: usize = 2 * N + 2;
    /// Number of cumulative channels of the quadrature-Theta path.
    const KA: usize = 1 + N + N * (N + 1) / 2;

    /// The kernel for a composite rule of `panels` x `order` nodes (constants given
    /// panel-major, node p * order + j), its activation law and cumulative kernel.
    pub(crate) fn new(
        order: usize,
        panels: usize,
        c: &NodeConstants<'_>,
        law: &ActivationLaw,
        cum: &PanelCumulator,
        closed_form: bool,
    ) -> Self {
        let pp = panels.div_ceil(L) * L;
        let slots = order * pp;
        let perm = |v: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; slots];
            for p in 0..panels {
                for j in 0..order {
                    out[j * pp + p] = v.get(p * order + j).copied().unwrap_or(0.0);
                }
            }
            out
        };
        let consts = Consts {
            s: perm(c.s),
            w: perm(c.w),
            wa: perm(c.wa),
            wi: perm(c.wi),
            wei: perm(c.wei),
            wc1: perm(c.wc[0]),
            wc2: perm(c.wc[1]),
            wc3: perm(c.wc[2]),
            wc4: perm(c.wc[3]),
        };
        let ka = if closed_form { 0 } else { Self::KA };
        let work = Work {
            jets: NodeJets::new(slots),
            sn: vec![0.0; slots],
            cs: vec![1.0; slots],
            theta_t: vec![0.0; slots],
            theta_qq_qd: vec![0.0; slots],
            stiff: vec![0.0; slots],
            power: vec![0.0; slots],
            ve: vec![0.0; slots],
            vr: vec![0.0; slots],
            chan: vec![0.0; Self::K * slots],
            cum: vec![0.0; Self::K * slots],
            tot: vec![0.0; Self::K * pp],
            base: vec![0.0; Self::K * pp],
            achan: vec![0.0; ka * slots],
            acum: vec![0.0; ka * slots],
            atot: vec![0.0; ka * pp],
            abase: vec![0.0; ka * pp],
        };
        Self {
            arch: pulp::Arch::new(),
            order,
            pp,
            cum: cum.clone(),
            act: NodeActivation::new(law.clone(), &consts.s),
            e_buf: vec![0.0; slots],
            consts,
            closed_form,
            work,
            tan: tangent::TanWork::new::<N>(slots, pp, closed_form),
        }
    }

    /// Uses `arch` (tests: every variant the CPU supports must give the same bits).
    #[cfg(test)]
    pub(crate) fn set_arch(&mut self, arch: pulp::Arch) {
        self.arch = arch;
    }

    /// Uses the best instruction set the CPU has (true, the default) or the portable
    /// baseline (false).
    pub(crate) fn set_simd(&mut self, on: bool) {
        self.arch = if on {
            pulp::Arch::new()
        } else {
            pulp::Arch::Scalar
        };
    }

    /// The Euler-Lagrange terms at (t, q, qdot) (see [`LagrangeRhs`]), and with `E` the
    /// output-sample integrals too.
    pub(crate) fn eval<A: CurvatureAnsatz<N>, const E: bool>(
        &mut self,
        ansatz: &A,
        t: f64,
        theta0: f64,
        zeta2: f64,
        q: &[f64; N],
        qd: &[f64; N],
    ) -> (LagrangeRhs<N>, Option<SampleTerms>) {
        let (arch, work, inputs) = self.inputs(ansatz, t, theta0, zeta2, q);
        arch.dispatch(Op::<A, N, E> { work, inputs, qd })
    }

    /// The configuration-only integrals of an output sample at (t, q): M(q) and the
    /// [`SampleTerms`] (V^e, V^r, the tip), without the velocity channels, the drag, the
    /// damping and the force sums of [`Fused::eval`]. Same nodes, formulas and summation
    /// order as `eval::<_, true>`, so the same bits (tested in `tests/fused.rs`).
    pub(crate) fn eval_sample<A: CurvatureAnsatz<N>>(
        &mut self,
        ansatz: &A,
        t: f64,
        theta0: f64,
        zeta2: f64,
        q: &[f64; N],
    ) -> (SMatrix<f64, N, N>, SampleTerms) {
        let (arch, work, inputs) = self.inputs(ansatz, t, theta0, zeta2, q);
        arch.dispatch(SampleOp { work, inputs })
    }

    /// The instruction set, the scratch and the [`Inputs`] of one sweep at (t, q): the
    /// activation's per-time factors (schedules, one exp) are computed here, outside the
    /// dispatched body.
    fn inputs<'a, A>(
        &'a mut self,
        ansatz: &'a A,
        t: f64,
        theta0: f64,
        zeta2: f64,
        q: &'a [f64; N],
    ) -> (pulp::Arch, &'a mut Work<N>, Inputs<'a, A, N>) {
        let Self {
            arch,
            order,
            pp,
            cum,
            consts,
            act,
            e_buf,
            closed_form,
            work,
            ..
        } = self;
        let u = node_activation(act, e_buf, t);
        let inputs = Inputs {
            consts,
            cum,
            order: *order,
            pp: *pp,
            closed_form: *closed_form,
            u,
            ansatz,
            theta0,
            zeta2,
            q,
        };
        (*arch, work, inputs)
    }
}

/// What a sweep at (t, q) reads besides its scratch: the permuted constants, the rule's
/// cumulative kernel and shape, the activation at t, the ansatz, theta0 [rad], zeta2 and q.
struct Inputs<'a, A, const N: usize> {
    consts: &'a Consts,
    cum: &'a PanelCumulator,
    order: usize,
    pp: usize,
    closed_form: bool,
    u: NodeU<'a>,
    ansatz: &'a A,
    theta0: f64,
    zeta2: f64,
    q: &'a [f64; N],
}

impl<A: CurvatureAnsatz<N>, const N: usize> Inputs<'_, A, N> {
    /// Theta and its q-derivatives at every slot into `work.jets`: the ansatz's closed form,
    /// or the cumulative quadrature of its curvature jets.
    #[inline(always)]
    fn angle_jets(&self, work: &mut Work<N>) {
        if self.closed_form {
            self.ansatz
                .eval_nodes_soa(&self.consts.s, self.q, &mut work.jets);
        } else {
            work.angle_by_quadrature(
                self.ansatz,
                self.cum,
                self.order,
                self.pp,
                &self.consts.s,
                self.q,
            );
        }
    }
}

impl<const N: usize> Work<N> {
    /// The kernel body (inlined into each instruction-set variant of [`Op`]).
    #[inline(always)]
    fn body<A: CurvatureAnsatz<N>, const E: bool>(
        &mut self,
        inp: &Inputs<'_, A, N>,
        qd: &[f64; N],
    ) -> (LagrangeRhs<N>, Option<SampleTerms>) {
        inp.angle_jets(self);
        let bad = self.frames_and_channels::<E>(inp.consts, inp.u, inp.theta0, inp.zeta2, qd);
        if bad {
            self.fix_large_angles(inp.theta0);
        }
        cumulate_channels(
            inp.cum,
            inp.order,
            inp.pp,
            Fused::<N>::K,
            &self.chan,
            &mut self.cum,
            &mut self.tot,
            &mut self.base,
        );
        let (force, dissipated_power, m, muscle_power) = self.node_terms(inp.consts, qd);
        let rhs = LagrangeRhs {
            mass: SMatrix::<f64, N, N>::from_fn(|a, b| m[a][b]),
            force,
            dissipated_power,
            muscle_power,
        };
        (rhs, E.then(|| self.sample_terms(inp.consts)))
    }

    /// Theta and its q-derivatives by cumulative quadrature of the curvature jets (an ansatz
    /// without a closed-form angle): channels phi, phi_q, phi_qq (upper half) at every slot,
    /// the same cumulative map as the motion channels, then the jets (both Hessian halves).
    #[inline(always)]
    fn angle_by_quadrature<A: CurvatureAnsatz<N>>(
        &mut self,
        ansatz: &A,
        cum: &PanelCumulator,
        order: usize,
        pp: usize,
        s: &[f64],
        q: &[f64; N],
    ) {
        let slots = s.len();
        let ka = Fused::<N>::KA;
        let Self {
            jets,
            achan,
            acum,
            atot,
            abase,
            ..
        } = self;
        if achan.len() != ka * slots || jets.len() != slots {
            debug_assert!(false, "quadrature-Theta buffers out of shape");
            return;
        }
        for (j, &x) in s.iter().enumerate() {
            let cj = ansatz.curvature_jet(x, q);
            jets.phi[j] = cj.value;
            achan[j] = cj.value;
            let mut c = 1;
            for i in 0..N {
                jets.phi_q[i][j] = cj.grad[i];
                achan[(1 + i) * slots + j] = cj.grad[i];
                c += 1;
            }
            for a in 0..N {
                for b in a..N {
                    achan[c * slots + j] = cj.hess[a][b];
                    c += 1;
                }
            }
        }
        cumulate_channels(cum, order, pp, ka, achan, acum, atot, abase);
        jets.theta.copy_from_slice(&acum[..slots]);
        for i in 0..N {
            jets.theta_q[i].copy_from_slice(&acum[(1 + i) * slots..(2 + i) * slots]);
        }
        let mut c = 1 + N;
        for a in 0..N {
            for b in a..N {
                let v = &acum[c * slots..(c + 1) * slots];
                jets.theta_qq[a][b].copy_from_slice(v);
                if b != a {
                    jets.theta_qq[b][a].copy_from_slice(v);
                }
                c += 1;
            }
        }
    }

    /// The body of [`Fused::eval_sample`] (inlined into each instruction-set variant of
    /// [`SampleOp`]): the angle jets, the frames and the 2N channels of P_q, their cumulative
    /// integrals (the first 2N channels of the motion's cumulative buffers), then M and the
    /// sample integrals.
    #[inline(always)]
    fn sample_body<A: CurvatureAnsatz<N>>(
        &mut self,
        inp: &Inputs<'_, A, N>,
    ) -> (SMatrix<f64, N, N>, SampleTerms) {
        inp.angle_jets(self);
        if self.frames_for_sample(inp.consts, inp.u, inp.theta0, inp.zeta2) {
            // Also rewrites the two velocity channels from stale buffers; this path does not
            // read them.
            self.fix_large_angles(inp.theta0);
        }
        let slots = self.sn.len();
        let k = 2 * N;
        if self.chan.len() >= k * slots && self.tot.len() >= k * inp.pp {
            cumulate_channels(
                inp.cum,
                inp.order,
                inp.pp,
                k,
                &self.chan[..k * slots],
                &mut self.cum[..k * slots],
                &mut self.tot[..k * inp.pp],
                &mut self.base[..k * inp.pp],
            );
        }
        let m = self.mass_sums(inp.consts);
        (
            SMatrix::<f64, N, N>::from_fn(|a, b| m[a][b]),
            self.sample_terms(inp.consts),
        )
    }

    /// The configuration part of [`Work::frames_and_channels`]: frames, the 2N channels of
    /// P_q, V^e and V^r per node (the same expressions, so the same bits). Returns true if
    /// some angle needs libm.
    #[inline(always)]
    fn frames_for_sample(
        &mut self,
        consts: &Consts,
        u: NodeU<'_>,
        theta0: f64,
        zeta2: f64,
    ) -> bool {
        let Self {
            jets,
            sn,
            cs,
            ve,
            vr,
            chan,
            ..
        } = self;
        let nb = blocks(&jets.theta).len();
        let th = &blocks(&jets.theta)[..nb];
        let phi = blocks(&jets.phi);
        let thq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
        let wei = blocks(&consts.wei);
        let ub = u.blocks();
        let (sn, cs) = (blocks_mut(sn), blocks_mut(cs));
        let (ve, vr) = (blocks_mut(ve), blocks_mut(vr));
        let chan = blocks_mut(chan);
        let ok = phi.len() == nb
            && wei.len() == nb
            && ub.has(nb)
            && [sn.len(), cs.len(), ve.len(), vr.len()]
                .iter()
                .all(|&l| l == nb)
            && chan.len() >= 2 * N * nb
            && thq.iter().all(|v| v.len() == nb);
        debug_assert!(ok, "fused kernel buffers out of shape");
        if !ok {
            return false;
        }
        let mut fast = true;
        for bi in 0..nb {
            let (u_b, _) = ub.block(bi);
            let thq_b: [B; N] = std::array::from_fn(|a| thq[a][bi]);
            let (f, s_b, c_b, tq, nq) = frame_block(theta0, &th[bi], &thq_b);
            fast &= f;
            let half = half_block(&wei[bi], &phi[bi]);
            let mut r_b = [0.0; L];
            for l in 0..L {
                r_b[l] = zeta2 * u_b[l] * half[l];
            }
            ve[bi] = half;
            vr[bi] = r_b;
            sn[bi] = s_b;
            cs[bi] = c_b;
            store_frame(chan, nb, bi, &tq, &nq);
        }
        !fast
    }

    /// M(q) = sum_j w_j (rho A P_qa . P_qb + rho I Theta_qa Theta_qb) from the cumulative
    /// P_q (the mass sums of [`Work::node_terms`], the same expression and lane order).
    #[inline(always)]
    fn mass_sums(&self, consts: &Consts) -> [[f64; N]; N] {
        let jets = &self.jets;
        let cum = blocks(&self.cum);
        let nb = blocks(&self.sn).len();
        let thq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
        let (wa, wi) = (blocks(&consts.wa), blocks(&consts.wi));
        let mut acc_m = [[[0.0; L]; N]; N];
        let ok = cum.len() >= 2 * N * nb
            && wa.len() == nb
            && wi.len() == nb
            && thq.iter().all(|v| v.len() == nb);
        debug_assert!(ok, "fused kernel buffers out of shape");
        if ok {
            for bi in 0..nb {
                let (wa_b, wi_b) = (wa[bi], wi[bi]);
                let mut thq_b = [[0.0; L]; N];
                let mut px = [[0.0; L]; N];
                let mut py = [[0.0; L]; N];
                for i in 0..N {
                    thq_b[i] = thq[i][bi];
                    px[i] = cum[2 * i * nb + bi];
                    py[i] = cum[(2 * i + 1) * nb + bi];
                }
                add_mass_block(&mut acc_m, &wa_b, &wi_b, &px, &py, &thq_b);
            }
        }
        let mut mass = [[0.0; N]; N];
        for a in 0..N {
            for b in a..N {
                mass[a][b] = combine(&acc_m[a][b]);
                mass[b][a] = mass[a][b];
            }
        }
        mass
    }

    /// The output-sample integrals from the buffers of the last `body::<true>` or
    /// `sample_body`.
    #[inline(always)]
    fn sample_terms(&self, consts: &Consts) -> SampleTerms {
        let (ve, vr, w) = (blocks(&self.ve), blocks(&self.vr), blocks(&consts.w));
        let (sn, cs) = (blocks(&self.sn), blocks(&self.cs));
        let mut acc = [[0.0; L]; 4];
        for (((e, r), w), (s, c)) in ve.iter().zip(vr).zip(w).zip(sn.iter().zip(cs)) {
            for l in 0..L {
                acc[0][l] += e[l];
                acc[1][l] += r[l];
                acc[2][l] += w[l] * c[l];
                acc[3][l] += w[l] * s[l];
            }
        }
        SampleTerms {
            elastic: combine(&acc[0]),
            muscle: combine(&acc[1]),
            tip: [combine(&acc[2]), combine(&acc[3])],
        }
    }

    /// First node loop: frames, Theta_t, Theta_qq[qdot, qdot], the 2N + 2 integrand channels,
    /// the activation and the potential factors. Returns true if some angle needs libm
    /// ([`Work::fix_large_angles`]).
    #[inline(always)]
    fn frames_and_channels<const E: bool>(
        &mut self,
        consts: &Consts,
        u: NodeU<'_>,
        theta0: f64,
        zeta2: f64,
        qd: &[f64; N],
    ) -> bool {
        let Self {
            jets,
            sn,
            cs,
            theta_t,
            theta_qq_qd,
            stiff,
            power,
            ve,
            vr,
            chan,
            ..
        } = self;
        let nb = blocks(&jets.theta).len();
        let th = &blocks(&jets.theta)[..nb];
        let phi = blocks(&jets.phi);
        let thq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
        let thqq: [[&[B]; N]; N] =
            std::array::from_fn(|a| std::array::from_fn(|c| blocks(&jets.theta_qq[a][c])));
        let wei = blocks(&consts.wei);
        let ub = u.blocks();
        let (sn, cs, tt, q2) = (
            blocks_mut(sn),
            blocks_mut(cs),
            blocks_mut(theta_t),
            blocks_mut(theta_qq_qd),
        );
        let (gfac, mp) = (blocks_mut(stiff), blocks_mut(power));
        let (ve, vr) = (blocks_mut(ve), blocks_mut(vr));
        let chan = blocks_mut(chan);
        let ok = phi.len() == nb
            && wei.len() == nb
            && ub.has(nb)
            && [
                sn.len(),
                cs.len(),
                tt.len(),
                q2.len(),
                gfac.len(),
                mp.len(),
                ve.len(),
                vr.len(),
            ]
            .iter()
            .all(|&l| l == nb)
            && chan.len() == Fused::<N>::K * nb
            && thq.iter().all(|v| v.len() == nb)
            && thqq.iter().flatten().all(|v| v.len() == nb);
        // The buffers are sized together in `Fused::new`; a mismatch is a bug, not an input.
        debug_assert!(ok, "fused kernel buffers out of shape");
        if !ok {
            return false;
        }
        let mut fast = true;
        for bi in 0..nb {
            let (u_b, ut_b) = ub.block(bi);
            let thq_b: [B; N] = std::array::from_fn(|a| thq[a][bi]);
            let thqq_b: [[B; N]; N] =
                std::array::from_fn(|a| std::array::from_fn(|c| thqq[a][c][bi]));
            let (f, s_b, c_b, tq, nq) = frame_block(theta0, &th[bi], &thq_b);
            fast &= f;
            let half = half_block(&wei[bi], &phi[bi]);
            let (phi, wei) = (phi[bi], wei[bi]);
            let (mut t_b, mut v_b) = ([0.0; L], [0.0; L]);
            let (mut ax, mut ay, mut g_b, mut m_b) = ([0.0; L], [0.0; L], [0.0; L], [0.0; L]);
            let mut r_b = [0.0; L];
            for l in 0..L {
                let (s, c) = (s_b[l], c_b[l]);
                let mut t = 0.0;
                let mut v = 0.0;
                for a in 0..N {
                    t += thq_b[a][l] * qd[a];
                    let mut r = 0.0;
                    for c2 in 0..N {
                        r += thqq_b[a][c2][l] * qd[c2];
                    }
                    v += r * qd[a];
                }
                t_b[l] = t;
                v_b[l] = v;
                ax[l] = -c * t * t - s * v;
                ay[l] = -s * t * t + c * v;
                let (u, ut) = (u_b[l], ut_b[l]);
                g_b[l] = wei[l] * phi[l] * (1.0 + zeta2 * u);
                m_b[l] = zeta2 * ut * half[l];
                if E {
                    r_b[l] = zeta2 * u * half[l];
                }
            }
            if E {
                ve[bi] = half;
                vr[bi] = r_b;
            }
            sn[bi] = s_b;
            cs[bi] = c_b;
            tt[bi] = t_b;
            q2[bi] = v_b;
            gfac[bi] = g_b;
            mp[bi] = m_b;
            store_frame(chan, nb, bi, &tq, &nq);
            chan[2 * N * nb + bi] = ax;
            chan[(2 * N + 1) * nb + bi] = ay;
        }
        !fast
    }

    /// Angles the fast reduction does not cover (|theta| > FAST_LIMIT, NaN): libm's sin/cos,
    /// then those nodes' channels again. Never taken on a physical state.
    #[cold]
    #[inline(never)]
    fn fix_large_angles(&mut self, theta0: f64) {
        let n = self.sn.len();
        for j in 0..n {
            let x = theta0 + self.jets.theta[j];
            if x.abs() <= FAST_LIMIT {
                continue;
            }
            let (s, c) = x.sin_cos();
            self.sn[j] = s;
            self.cs[j] = c;
            for i in 0..N {
                let g = self.jets.theta_q[i][j];
                self.chan[2 * i * n + j] = -s * g;
                self.chan[(2 * i + 1) * n + j] = c * g;
            }
            let (t, v) = (self.theta_t[j], self.theta_qq_qd[j]);
            self.chan[2 * N * n + j] = -c * t * t - s * v;
            self.chan[(2 * N + 1) * n + j] = -s * t * t + c * v;
        }
    }

    /// Second node loop: P_t, the material-frame velocity, drag and damping, and the per-node
    /// terms of the force, the dissipated power and the mass matrix, summed in L lanes.
    /// Returns (force, dissipated power, M, muscle power).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn node_terms(&self, consts: &Consts, qd: &[f64; N]) -> ([f64; N], f64, [[f64; N]; N], f64) {
        let jets = &self.jets;
        let cum = blocks(&self.cum);
        let nb = blocks(&self.sn).len();
        let thq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
        let phq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.phi_q[i]));
        let (sn, cs) = (&blocks(&self.sn)[..nb], blocks(&self.cs));
        let (tt, q2, gfac, mp) = (
            blocks(&self.theta_t),
            blocks(&self.theta_qq_qd),
            blocks(&self.stiff),
            blocks(&self.power),
        );
        let (wa, wi) = (blocks(&consts.wa), blocks(&consts.wi));
        let (wc1, wc2, wc3, wc4) = (
            blocks(&consts.wc1),
            blocks(&consts.wc2),
            blocks(&consts.wc3),
            blocks(&consts.wc4),
        );
        let mut acc_f = [[0.0; L]; N];
        let mut acc_d = [0.0; L];
        let mut acc_m = [[[0.0; L]; N]; N];
        let mut acc_p = [0.0; L];
        let ok = cum.len() == Fused::<N>::K * nb
            && [cs, tt, q2, gfac, mp, wa, wi, wc1, wc2, wc3, wc4]
                .iter()
                .all(|v| v.len() == nb)
            && thq.iter().chain(&phq).all(|v| v.len() == nb);
        debug_assert!(ok, "fused kernel buffers out of shape");
        if ok {
            for bi in 0..nb {
                let (s_b, c_b, t_b, v_b) = (sn[bi], cs[bi], tt[bi], q2[bi]);
                let (g_b, wa_b, wi_b) = (gfac[bi], wa[bi], wi[bi]);
                let (c1, c2, c3, c4) = (wc1[bi], wc2[bi], wc3[bi], wc4[bi]);
                let mut thq_b = [[0.0; L]; N];
                let mut phq_b = [[0.0; L]; N];
                let mut px = [[0.0; L]; N];
                let mut py = [[0.0; L]; N];
                for i in 0..N {
                    thq_b[i] = thq[i][bi];
                    phq_b[i] = phq[i][bi];
                    px[i] = cum[2 * i * nb + bi];
                    py[i] = cum[(2 * i + 1) * nb + bi];
                }
                let (ax, ay) = (cum[2 * N * nb + bi], cum[(2 * N + 1) * nb + bi]);
                let m_b = mp[bi];
                for l in 0..L {
                    let (s, c) = (s_b[l], c_b[l]);
                    let mut ptx = 0.0;
                    let mut pty = 0.0;
                    for i in 0..N {
                        ptx += px[i][l] * qd[i];
                        pty += py[i][l] * qd[i];
                    }
                    let v1 = c * ptx + s * pty;
                    let v2 = -s * ptx + c * pty;
                    let f1 = c1[l] * v1.abs() * v1;
                    let f2 = c2[l] * v2.abs() * v2;
                    let fx = c * f1 - s * f2;
                    let fy = s * f1 + c * f2;
                    let gx = wa_b[l] * ax[l] + fx + c3[l] * ptx;
                    let gy = wa_b[l] * ay[l] + fy + c3[l] * pty;
                    let gs = wi_b[l] * v_b[l] + c4[l] * t_b[l];
                    for i in 0..N {
                        acc_f[i][l] -=
                            px[i][l] * gx + py[i][l] * gy + thq_b[i][l] * gs + g_b[l] * phq_b[i][l];
                    }
                    acc_d[l] += f1 * v1
                        + f2 * v2
                        + c3[l] * (ptx * ptx + pty * pty)
                        + c4[l] * t_b[l] * t_b[l];
                    acc_p[l] += m_b[l];
                }
                add_mass_block(&mut acc_m, &wa_b, &wi_b, &px, &py, &thq_b);
            }
        }
        let mut force = [0.0; N];
        for i in 0..N {
            force[i] = combine(&acc_f[i]);
        }
        let mut mass = [[0.0; N]; N];
        for a in 0..N {
            for b in a..N {
                mass[a][b] = combine(&acc_m[a][b]);
                mass[b][a] = mass[a][b];
            }
        }
        (force, combine(&acc_d), mass, combine(&acc_p))
    }
}

/// Cumulative integrals of `k` channels stored channel-major in the kernel's layout (channel
/// c at slots c * slots .. (c + 1) * slots, slot j * pp + p for node j of panel p): slot (p, j)
/// gets sum_{p' < p} W(p') + sum_i C[j][i] f(p, i), the same linear map as the reference
/// path's [`PanelCumulator::cumulate`], as vector operations across blocks of L panels:
///
/// 1. per channel and panel block, the in-panel integrals and panel totals
///    ([`PanelCumulator::panel`] on `[f64; L]` blocks);
/// 2. per channel, the integral up to each panel's start: exclusive prefix sums of the totals
///    (the channels interleaved: independent chains);
/// 3. every slot gets its panel's base: out = in-panel part + base.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn cumulate_channels(
    cum: &PanelCumulator,
    order: usize,
    pp: usize,
    k: usize,
    chan: &[f64],
    out: &mut [f64],
    tot: &mut [f64],
    base: &mut [f64],
) {
    let pb = pp / L;
    let nb = order * pb;
    let (chan, out) = (blocks(chan), blocks_mut(out));
    let ok = chan.len() == k * nb
        && out.len() == chan.len()
        && tot.len() == k * pp
        && base.len() == tot.len()
        && cum.order() == order;
    debug_assert!(ok, "cumulative buffers out of shape");
    if !ok {
        return;
    }
    for c in 0..k {
        let f = &chan[c * nb..(c + 1) * nb];
        let o = &mut out[c * nb..(c + 1) * nb];
        let t = blocks_mut(&mut tot[c * pp..(c + 1) * pp]);
        for (b, tb) in t.iter_mut().enumerate() {
            *tb = cum.panel(|i| f[i * pb + b], |j, x| o[j * pb + b] = x);
        }
    }
    for c in 0..k {
        base[c * pp] = 0.0;
    }
    for p in 1..pp {
        for c in 0..k {
            base[c * pp + p] = base[c * pp + p - 1] + tot[c * pp + p - 1];
        }
    }
    for c in 0..k {
        let bs = blocks(&base[c * pp..(c + 1) * pp]);
        let o = &mut out[c * nb..(c + 1) * nb];
        if bs.len() != pb {
            return;
        }
        for j in 0..order {
            for b in 0..pb {
                let (x, y) = (bs[b], &mut o[j * pb + b]);
                for l in 0..L {
                    y[l] += x[l];
                }
            }
        }
    }
}

/// The kernel as a [`pulp::WithSimd`] operation, so that [`pulp::Arch::dispatch`] compiles
/// [`Work::body`] once per instruction set.
struct Op<'a, A, const N: usize, const E: bool> {
    work: &'a mut Work<N>,
    inputs: Inputs<'a, A, N>,
    qd: &'a [f64; N],
}

impl<A: CurvatureAnsatz<N>, const N: usize, const E: bool> pulp::WithSimd for Op<'_, A, N, E> {
    type Output = (LagrangeRhs<N>, Option<SampleTerms>);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.work.body::<A, E>(&self.inputs, self.qd)
    }
}

/// [`Work::sample_body`] as a [`pulp::WithSimd`] operation (see [`Op`]).
struct SampleOp<'a, A, const N: usize> {
    work: &'a mut Work<N>,
    inputs: Inputs<'a, A, N>,
}

impl<A: CurvatureAnsatz<N>, const N: usize> pulp::WithSimd for SampleOp<'_, A, N> {
    type Output = (SMatrix<f64, N, N>, SampleTerms);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.work.sample_body::<A>(&self.inputs)
    }
}

#[cfg(test)]
mod tests {
    use crate::{RomConfig, RomModel};
    use rod_core::ansatz::Lorentzian;

    /// Every instruction-set variant this CPU supports (portable, AVX2, AVX-512) gives the same
    /// bits. `tests/fused.rs` compares the best one with the portable one; this also covers
    /// AVX2 on a machine whose best variant is AVX-512.
    #[test]
    fn every_supported_instruction_set_gives_the_same_bits() {
        let cfg = RomConfig::paper_bend_propagation();
        let mut m = RomModel::new(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
        let mut archs = vec![pulp::Arch::Scalar, pulp::Arch::new()];
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            archs.push(pulp::Arch::V3(v3));
        }
        let states = [
            ([0.118, 56.6], [0.05, -20.0], 0.5),
            ([0.03, 140.0], [-0.2, 300.0], 0.1),
            ([0.19, 8.0], [0.0, 0.0], 1.2),
        ];
        for (q, qd, t) in states {
            let mut outs = Vec::new();
            for &a in &archs {
                m.fused_mut().set_arch(a);
                outs.push(format!(
                    "{:?} {:?}",
                    m.lagrange_sample(t, &q, &qd),
                    m.sample_configuration(t, &q)
                ));
            }
            for o in &outs[1..] {
                assert_eq!(o, &outs[0], "instruction sets differ at q = {q:?}");
            }
        }
    }
}
