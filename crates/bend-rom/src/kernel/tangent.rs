//! The Jacobian's fast path ([`crate::RomJacobian::state_and_inputs`]) inside the fused
//! kernel: a hand-written tangent of the kernel's own sweep, in the kernel's layout.
//!
//! After one fused evaluation at (t, q, qdot) the kernel's buffers hold, per node slot, the
//! frames (sin, cos), Theta_q, Theta_qq, phi, phi_q, Theta_t, Theta_qq[qdot, qdot] and the
//! cumulative integrals P_q and A. The tangent reads them in place (structure of arrays,
//! blocks of L = 8 slots, no gather) and
//!
//! 1. fills, per slot, phi_qq and Theta_qqq from the ansatz (closed form, or int_0^s
//!    phi_qqq by the same cumulative map on the quadrature-Theta path) and the activation's
//!    u, du/dt and exp(a (s - alpha(t)));
//! 2. computes the differentiated integrands of the two cumulative integrals (P_q's and A's,
//!    in the 2N directions x in {q_c, qdot_c}) and cumulates them with the kernel's own
//!    panel map;
//! 3. sums the differentiated integrals in L lanes: d(-Q_i)/dx, d P_diss/dx, dM/dq_c,
//!    d P_musc/dq_c, the wave inputs' dQ/dw and d P_musc/dw (factored through the kernel's
//!    per-node G and g, [`pass2`]).
//!
//! The formulas are the ones documented on `state_and_inputs`; `tests/jacobian.rs` checks the
//! result against the dual-number reference passes to rounding. Steps 2 and 3 are compiled
//! for the portable baseline, x86-64-v3 and x86-64-v4 and dispatched at run time like the
//! kernel; no fused multiply-add is used, so every variant gives the same bits.

use super::{blocks, blocks_mut, combine, cumulate_channels, node_activation, Consts, Fused};
use super::{LagrangeRhs, NodeU, Work, B, L};
use crate::jacobian::ThirdOrderAnsatz;
use drag_muscle::StiffeningWave;

/// The sums of the tangent: d(-Q_i)/dx for the directions x = q_c (kind 0) and qdot_c
/// (kind 1), at [kind][c][i]; the dissipated power's d P_diss/dx at [kind][c]; dM_ab/dq_c at
/// [c][a][b]; d P_musc/dq_c; the wave inputs' d(dV^r/dq_i)/dw at [i][col] and d P_musc/dw at
/// [col].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sums<const N: usize> {
    pub(crate) dfm: [[[f64; N]; N]; 2],
    pub(crate) dpd: [[f64; N]; 2],
    pub(crate) dmass: [[[f64; N]; N]; N],
    pub(crate) dmp: [f64; N],
    pub(crate) dgm_w: [[f64; 4]; N],
    pub(crate) dmp_w: [f64; 4],
}

/// The same sums in L lanes (dM for a <= b only, dV^r/dq's wave inputs for alpha and beta
/// only: du/dalpha' = du/dbeta' = 0).
#[derive(Clone, Copy)]
struct Lanes<const N: usize> {
    dfm: [[[B; N]; N]; 2],
    dpd: [[B; N]; 2],
    dmass: [[[B; N]; N]; N],
    dmp: [B; N],
    dgm_w: [[B; 2]; N],
    dmp_w: [B; 4],
}

/// The stiffening wave's time inputs at one t, as the node derivatives need them: steepness a
/// [1/m], alpha'(t) [m/s], beta(t) clamped into [0, 1], beta'(t) (0 where the clamp is active)
/// and the clamp's indicator (1 inside [0, 1], 0 outside).
#[derive(Debug, Clone, Copy)]
pub(crate) struct WaveInputs {
    a: f64,
    alpha_rate: f64,
    beta: f64,
    beta_rate: f64,
    inside: f64,
}

impl WaveInputs {
    pub(crate) fn at(wave: &StiffeningWave, t: f64) -> Self {
        let braw = wave.beta.eval(t);
        let inside = (0.0..=1.0).contains(&braw);
        Self {
            a: wave.steepness,
            alpha_rate: wave.alpha.rate(t),
            beta: braw.clamp(0.0, 1.0),
            beta_rate: if inside { wave.beta.rate(t) } else { 0.0 },
            inside: if inside { 1.0 } else { 0.0 },
        }
    }

    /// (du/dw, d(du/dt)/dw) at a node with e = exp(a (s - alpha(t))), w = (alpha, alpha',
    /// beta, beta'): with f = 1 / (1 + e), u = beta f, du/dt = beta' f + beta a alpha' f (1 - f),
    /// df/dalpha = a f (1 - f) and d(f (1 - f))/dalpha = a (1 - 2 f) f (1 - f).
    #[inline(always)]
    pub(crate) fn node(&self, e: f64) -> ([f64; 4], [f64; 4]) {
        let Self {
            a,
            alpha_rate,
            beta,
            beta_rate,
            inside,
        } = *self;
        let f = 1.0 / (1.0 + e);
        let slope = f * (1.0 - f);
        let du_dalpha = beta * a * slope;
        let ddu_dalpha =
            beta_rate * a * slope + beta * a * alpha_rate * a * (1.0 - 2.0 * f) * slope;
        (
            [du_dalpha, 0.0, inside * f, 0.0],
            [
                ddu_dalpha,
                beta * a * slope,
                inside * a * alpha_rate * slope,
                inside * f,
            ],
        )
    }
}

/// Scratch of the tangent, `slots` long per channel in the kernel's layout.
#[derive(Debug, Clone)]
pub(crate) struct TanWork {
    /// phi_qq at [(a N + b) slots + j].
    phqq: Vec<f64>,
    /// Theta_qqq at [((a N + b) N + c) slots + j].
    th3: Vec<f64>,
    /// The quadrature-Theta path: phi_qqq (same layout) and the cumulative buffers (empty for
    /// a closed-form angle).
    p3: Vec<f64>,
    p3tot: Vec<f64>,
    p3base: Vec<f64>,
    /// d Theta_t/dq_c and d Theta_qq[qdot, qdot]/dq_c at [c slots + j].
    dtt: Vec<f64>,
    dq2: Vec<f64>,
    /// The differentiated integrands: d(P_qi integrand)/dq_c at channel (c N + i) 2 + x, then
    /// d(A integrand)/dx at 2 N^2 + (kind N + c) 2 + x; their cumulative integrals and the
    /// cumulative buffers.
    chan: Vec<f64>,
    cum: Vec<f64>,
    tot: Vec<f64>,
    base: Vec<f64>,
    /// u, du/dt and exp(a (s - alpha(t))) at the slots.
    u: Vec<f64>,
    du: Vec<f64>,
    e: Vec<f64>,
}

impl TanWork {
    /// Buffers for an N-coordinate ansatz on `slots` slots of `pp` padded panels.
    pub(crate) fn new<const N: usize>(slots: usize, pp: usize, closed_form: bool) -> Self {
        let kt = kt::<N>();
        let n3 = if closed_form { 0 } else { N * N * N };
        Self {
            phqq: vec![0.0; N * N * slots],
            th3: vec![0.0; N * N * N * slots],
            p3: vec![0.0; n3 * slots],
            p3tot: vec![0.0; n3 * pp],
            p3base: vec![0.0; n3 * pp],
            dtt: vec![0.0; N * slots],
            dq2: vec![0.0; N * slots],
            chan: vec![0.0; kt * slots],
            cum: vec![0.0; kt * slots],
            tot: vec![0.0; kt * pp],
            base: vec![0.0; kt * pp],
            u: vec![0.0; slots],
            du: vec![0.0; slots],
            e: vec![0.0; slots],
        }
    }
}

/// Number of differentiated integrand channels: P_q's N x N planar, A's 2 x N planar.
const fn kt<const N: usize>() -> usize {
    2 * N * N + 4 * N
}

impl<const N: usize> Fused<N> {
    /// One fused evaluation at (t, q, qdot) and its tangent: the Euler-Lagrange terms and the
    /// sums of [`Sums`] (with `wave`, the stiffening wave's inputs at t, the wave-input sums
    /// too). None if `wave` is given and the activation is not a stiffening wave at t.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn tangent<A: ThirdOrderAnsatz<N>>(
        &mut self,
        ansatz: &A,
        t: f64,
        theta0: f64,
        zeta2: f64,
        q: &[f64; N],
        qd: &[f64; N],
        wave: Option<WaveInputs>,
    ) -> Option<(LagrangeRhs<N>, Sums<N>)> {
        let (rhs, _) = self.eval::<A, false>(ansatz, t, theta0, zeta2, q, qd);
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
            tan,
        } = self;
        let slots = consts.s.len();
        let active = !act.is_none();
        match node_activation(act, e_buf, t) {
            NodeU::Zero => {
                if wave.is_some() {
                    return None;
                }
                tan.u.fill(0.0);
                tan.du.fill(0.0);
            }
            NodeU::Wave { snap, e, g } => {
                for j in 0..slots {
                    let ej = e[j] * g;
                    tan.e[j] = ej;
                    (tan.u[j], tan.du[j]) = snap.u_du_from_exp(ej);
                }
            }
            NodeU::Sampled { u, du } => {
                if wave.is_some() {
                    return None;
                }
                tan.u.copy_from_slice(u);
                tan.du.copy_from_slice(du);
            }
        }
        // phi_qq and Theta_qqq (phi_qqq on the quadrature-Theta path) per slot.
        let third = if *closed_form {
            &mut tan.th3
        } else {
            &mut tan.p3
        };
        ansatz.node_hessians_and_thirds(&consts.s, q, *closed_form, &mut tan.phqq, third);
        if !*closed_form {
            cumulate_channels(
                cum,
                *order,
                *pp,
                N * N * N,
                &tan.p3,
                &mut tan.th3,
                &mut tan.p3tot,
                &mut tan.p3base,
            );
        }
        let sums = arch.dispatch(TanOp {
            work,
            consts,
            tan,
            cum,
            order: *order,
            pp: *pp,
            wave,
            active,
            zeta2,
            qd,
        });
        Some((rhs, sums))
    }
}

/// The dispatched part of [`Fused::tangent`] (steps 2 and 3 of the module's doc).
struct TanOp<'a, const N: usize> {
    work: &'a Work<N>,
    consts: &'a Consts,
    tan: &'a mut TanWork,
    cum: &'a rod_core::quadrature::PanelCumulator,
    order: usize,
    pp: usize,
    wave: Option<WaveInputs>,
    active: bool,
    zeta2: f64,
    qd: &'a [f64; N],
}

impl<const N: usize> pulp::WithSimd for TanOp<'_, N> {
    type Output = Sums<N>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        let TanOp {
            work,
            consts,
            tan,
            cum,
            order,
            pp,
            wave,
            active,
            zeta2,
            qd,
        } = self;
        pass1(work, tan, qd);
        let kt = kt::<N>();
        let TanWork {
            chan,
            cum: tcum,
            tot,
            base,
            ..
        } = tan;
        cumulate_channels(cum, order, pp, kt, chan, tcum, tot, base);
        pass2(work, consts, tan, wave, active, zeta2, qd)
    }
}

/// The differentiated integrands (module doc, step 2) and d Theta_t/dq_c, d Theta_qq[qdot,
/// qdot]/dq_c.
#[inline(always)]
fn pass1<const N: usize>(work: &Work<N>, tan: &mut TanWork, qd: &[f64; N]) {
    let jets = &work.jets;
    let (sn, cs) = (blocks(&work.sn), blocks(&work.cs));
    let nb = sn.len();
    let (tt, q2) = (blocks(&work.theta_t), blocks(&work.theta_qq_qd));
    let thq: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
    let thqq: [[&[B]; N]; N] =
        std::array::from_fn(|a| std::array::from_fn(|c| blocks(&jets.theta_qq[a][c])));
    let th3 = blocks(&tan.th3);
    let (dttb, dq2b) = (blocks_mut(&mut tan.dtt), blocks_mut(&mut tan.dq2));
    let chan = blocks_mut(&mut tan.chan);
    let ok = cs.len() == nb
        && tt.len() == nb
        && q2.len() == nb
        && thq.iter().all(|v| v.len() == nb)
        && thqq.iter().flatten().all(|v| v.len() == nb)
        && th3.len() == N * N * N * nb
        && dttb.len() == N * nb
        && dq2b.len() == N * nb
        && chan.len() == kt::<N>() * nb;
    // The buffers are sized together in `Fused::new`; a mismatch is a bug, not an input.
    debug_assert!(ok, "tangent buffers out of shape");
    if !ok {
        return;
    }
    let a0 = 2 * N * N;
    for bi in 0..nb {
        let (s, c, t_b, v_b) = (sn[bi], cs[bi], tt[bi], q2[bi]);
        let thq_b: [B; N] = std::array::from_fn(|i| thq[i][bi]);
        let thqq_b: [[B; N]; N] = std::array::from_fn(|a| std::array::from_fn(|b| thqq[a][b][bi]));
        for cc in 0..N {
            let (mut dc, mut ds) = ([0.0; L], [0.0; L]);
            for l in 0..L {
                dc[l] = -s[l] * thq_b[cc][l];
                ds[l] = c[l] * thq_b[cc][l];
            }
            for i in 0..N {
                let (mut x, mut y) = ([0.0; L], [0.0; L]);
                for l in 0..L {
                    x[l] = -ds[l] * thq_b[i][l] - s[l] * thqq_b[i][cc][l];
                    y[l] = dc[l] * thq_b[i][l] + c[l] * thqq_b[i][cc][l];
                }
                chan[((cc * N + i) * 2) * nb + bi] = x;
                chan[((cc * N + i) * 2 + 1) * nb + bi] = y;
            }
            // q_c: Theta_t and Theta_qq[qdot, qdot] through Theta_qq and Theta_qqq.
            let (mut dtt, mut dq2) = ([0.0; L], [0.0; L]);
            for a in 0..N {
                for l in 0..L {
                    dtt[l] += thqq_b[a][cc][l] * qd[a];
                }
                for b in 0..N {
                    let t3 = th3[((a * N + b) * N + cc) * nb + bi];
                    for l in 0..L {
                        dq2[l] += t3[l] * qd[a] * qd[b];
                    }
                }
            }
            let (mut x, mut y) = ([0.0; L], [0.0; L]);
            for l in 0..L {
                let (tt, q2) = (t_b[l], v_b[l]);
                x[l] = -dc[l] * tt * tt - 2.0 * c[l] * tt * dtt[l] - ds[l] * q2 - s[l] * dq2[l];
                y[l] = -ds[l] * tt * tt - 2.0 * s[l] * tt * dtt[l] + dc[l] * q2 + c[l] * dq2[l];
            }
            chan[(a0 + cc * 2) * nb + bi] = x;
            chan[(a0 + cc * 2 + 1) * nb + bi] = y;
            dttb[cc * nb + bi] = dtt;
            dq2b[cc * nb + bi] = dq2;
            // qdot_c.
            let mut dq2 = [0.0; L];
            for b in 0..N {
                for l in 0..L {
                    dq2[l] += 2.0 * thqq_b[cc][b][l] * qd[b];
                }
            }
            for l in 0..L {
                let (tt, dtt) = (t_b[l], thq_b[cc][l]);
                x[l] = -2.0 * c[l] * tt * dtt - s[l] * dq2[l];
                y[l] = -2.0 * s[l] * tt * dtt + c[l] * dq2[l];
            }
            chan[(a0 + (N + cc) * 2) * nb + bi] = x;
            chan[(a0 + (N + cc) * 2 + 1) * nb + bi] = y;
        }
    }
}

/// The differentiated integrals summed in L lanes (module doc, step 3), in factored form.
/// With the lab vector G = w rho A A + Q f + w c3 P_t and the scalar g = w rho I
/// Theta_qq[qdot, qdot] + w c4 Theta_t of the kernel (-Q_i = sum P_qi . G + Theta_qi g + w EI
/// phi (1 + zeta2 u) phi_qi), their dissipative parts G_d = Q f + w c3 P_t, g_d = w c4
/// Theta_t (F_dis,i = sum P_qi . G_d + Theta_qi g_d, P_diss = F_dis . qdot):
///
/// ```text
/// d(-Q_i)/dx = sum dP_qi/dx . G + P_qi . dG/dx + dTheta_qi/dx g + Theta_qi dg/dx + d(stiffness)/dx
/// dP_diss/dq_c    = sum dP_t/dq_c . G_d + P_t . dG_d/dq_c + dTheta_t/dq_c g_d + Theta_t dg_d/dq_c
/// dP_diss/dqdot_c = sum P_t . dG_d/dqdot_c + Theta_t dg_d/dqdot_c + P_qc . G_d + Theta_qc g_d
/// ```
///
/// (sum_i qdot_i P_qi = P_t, sum_i qdot_i Theta_qi = Theta_t and their q_c derivatives).
#[inline(always)]
#[allow(clippy::too_many_lines)]
fn pass2<const N: usize>(
    work: &Work<N>,
    consts: &Consts,
    tan: &TanWork,
    wave: Option<WaveInputs>,
    active: bool,
    zeta2: f64,
    qd: &[f64; N],
) -> Sums<N> {
    let z = [0.0; L];
    let mut acc = Lanes::<N> {
        dfm: [[[z; N]; N]; 2],
        dpd: [[z; N]; 2],
        dmass: [[[z; N]; N]; N],
        dmp: [z; N],
        dgm_w: [[z; 2]; N],
        dmp_w: [z; 4],
    };
    let jets = &work.jets;
    let (sn, cs) = (blocks(&work.sn), blocks(&work.cs));
    let nb = sn.len();
    let (ttb, q2b) = (blocks(&work.theta_t), blocks(&work.theta_qq_qd));
    let thqv: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.theta_q[i]));
    let thqqv: [[&[B]; N]; N] =
        std::array::from_fn(|a| std::array::from_fn(|c| blocks(&jets.theta_qq[a][c])));
    let phiv = blocks(&jets.phi);
    let phiqv: [&[B]; N] = std::array::from_fn(|i| blocks(&jets.phi_q[i]));
    let phqqv = blocks(&tan.phqq);
    let wcum = blocks(&work.cum);
    let tcum = blocks(&tan.cum);
    let (dttv, dq2v) = (blocks(&tan.dtt), blocks(&tan.dq2));
    let (uv, duv, ev) = (blocks(&tan.u), blocks(&tan.du), blocks(&tan.e));
    let (wav, wiv, weiv) = (blocks(&consts.wa), blocks(&consts.wi), blocks(&consts.wei));
    let (wc1v, wc2v, wc3v, wc4v) = (
        blocks(&consts.wc1),
        blocks(&consts.wc2),
        blocks(&consts.wc3),
        blocks(&consts.wc4),
    );
    let ok = [
        cs, ttb, q2b, phiv, uv, duv, ev, wav, wiv, weiv, wc1v, wc2v, wc3v, wc4v,
    ]
    .iter()
    .all(|v| v.len() == nb)
        && thqv.iter().chain(&phiqv).all(|v| v.len() == nb)
        && thqqv.iter().flatten().all(|v| v.len() == nb)
        && phqqv.len() == N * N * nb
        && wcum.len() == (2 * N + 2) * nb
        && tcum.len() == kt::<N>() * nb
        && dttv.len() == N * nb
        && dq2v.len() == N * nb;
    debug_assert!(ok, "tangent buffers out of shape");
    let a0 = 2 * N * N;
    for bi in 0..if ok { nb } else { 0 } {
        let (c, s) = (cs[bi], sn[bi]);
        let thq: [B; N] = std::array::from_fn(|i| thqv[i][bi]);
        let pq: [[B; 2]; N] =
            std::array::from_fn(|i| [wcum[2 * i * nb + bi], wcum[(2 * i + 1) * nb + bi]]);
        let aa = [wcum[2 * N * nb + bi], wcum[(2 * N + 1) * nb + bi]];
        let phi = phiv[bi];
        let phiq: [B; N] = std::array::from_fn(|i| phiqv[i][bi]);
        let (tt, q2) = (ttb[bi], q2b[bi]);
        let (u, ut) = if active { (uv[bi], duv[bi]) } else { (z, z) };
        let (wa, wi, wei) = (wav[bi], wiv[bi], weiv[bi]);
        let (wc1, wc2, c3, c4) = (wc1v[bi], wc2v[bi], wc3v[bi], wc4v[bi]);
        // P_t, the material-frame velocity, the drag, G, g, G_d, g_d; the stiffness factor.
        let mut pt = [z; 2];
        for a in 0..N {
            for l in 0..L {
                pt[0][l] += pq[a][0][l] * qd[a];
                pt[1][l] += pq[a][1][l] * qd[a];
            }
        }
        let (mut v1, mut v2, mut f1, mut f2) = (z, z, z, z);
        let (mut gd, mut gg, mut sgd, mut sg, mut stiff) = ([z; 2], [z; 2], z, z, z);
        for l in 0..L {
            v1[l] = c[l] * pt[0][l] + s[l] * pt[1][l];
            v2[l] = -s[l] * pt[0][l] + c[l] * pt[1][l];
            f1[l] = v1[l].abs() * wc1[l] * v1[l];
            f2[l] = v2[l].abs() * wc2[l] * v2[l];
            gd[0][l] = (c[l] * f1[l] - s[l] * f2[l]) + c3[l] * pt[0][l];
            gd[1][l] = (s[l] * f1[l] + c[l] * f2[l]) + c3[l] * pt[1][l];
            gg[0][l] = wa[l] * aa[0][l] + gd[0][l];
            gg[1][l] = wa[l] * aa[1][l] + gd[1][l];
            sgd[l] = c4[l] * tt[l];
            sg[l] = wi[l] * q2[l] + sgd[l];
            stiff[l] = wei[l] * (1.0 + u[l] * zeta2);
        }
        // dP_diss/dqdot_c's F_dis,c part.
        for cc in 0..N {
            for l in 0..L {
                acc.dpd[1][cc][l] +=
                    pq[cc][0][l] * gd[0][l] + pq[cc][1][l] * gd[1][l] + thq[cc][l] * sgd[l];
            }
        }
        // dM/dq_c (a <= b) and dP_musc/dq_c.
        for cc in 0..N {
            let dpq: [[B; 2]; N] = std::array::from_fn(|i| {
                [
                    tcum[((cc * N + i) * 2) * nb + bi],
                    tcum[((cc * N + i) * 2 + 1) * nb + bi],
                ]
            });
            let thqq_c: [B; N] = std::array::from_fn(|a| thqqv[a][cc][bi]);
            for a in 0..N {
                for b in a..N {
                    for l in 0..L {
                        acc.dmass[cc][a][b][l] += ((dpq[a][0][l] * pq[b][0][l]
                            + dpq[a][1][l] * pq[b][1][l])
                            + (pq[a][0][l] * dpq[b][0][l] + pq[a][1][l] * dpq[b][1][l]))
                            * wa[l]
                            + (thqq_c[a][l] * thq[b][l] + thq[a][l] * thqq_c[b][l]) * wi[l];
                    }
                }
            }
            for l in 0..L {
                acc.dmp[cc][l] += ut[l] * zeta2 * wei[l] * phi[l] * phiq[cc][l];
            }
            // The q_c direction of the force and of the dissipated power.
            let d_a = [
                tcum[(a0 + cc * 2) * nb + bi],
                tcum[(a0 + cc * 2 + 1) * nb + bi],
            ];
            let (dtt, dq2) = (dttv[cc * nb + bi], dq2v[cc * nb + bi]);
            let (mut dpt, mut dg, mut dgd) = ([z; 2], [z; 2], [z; 2]);
            for i in 0..N {
                for l in 0..L {
                    dpt[0][l] += dpq[i][0][l] * qd[i];
                    dpt[1][l] += dpq[i][1][l] * qd[i];
                }
            }
            let (mut dsg, mut dsgd) = (z, z);
            for l in 0..L {
                let dc = -s[l] * thq[cc][l];
                let ds = c[l] * thq[cc][l];
                let dv1 = dc * pt[0][l] + c[l] * dpt[0][l] + ds * pt[1][l] + s[l] * dpt[1][l];
                let dv2 = -ds * pt[0][l] - s[l] * dpt[0][l] + dc * pt[1][l] + c[l] * dpt[1][l];
                let df1 = 2.0 * v1[l].abs() * wc1[l] * dv1;
                let df2 = 2.0 * v2[l].abs() * wc2[l] * dv2;
                dgd[0][l] = (dc * f1[l] + c[l] * df1 - ds * f2[l] - s[l] * df2) + c3[l] * dpt[0][l];
                dgd[1][l] = (ds * f1[l] + s[l] * df1 + dc * f2[l] + c[l] * df2) + c3[l] * dpt[1][l];
                dg[0][l] = wa[l] * d_a[0][l] + dgd[0][l];
                dg[1][l] = wa[l] * d_a[1][l] + dgd[1][l];
                dsgd[l] = c4[l] * dtt[l];
                dsg[l] = wi[l] * dq2[l] + dsgd[l];
                acc.dpd[0][cc][l] += (dpt[0][l] * gd[0][l] + dpt[1][l] * gd[1][l])
                    + (pt[0][l] * dgd[0][l] + pt[1][l] * dgd[1][l])
                    + dtt[l] * sgd[l]
                    + tt[l] * dsgd[l];
            }
            for i in 0..N {
                let phqq_ic = phqqv[(i * N + cc) * nb + bi];
                for l in 0..L {
                    acc.dfm[0][cc][i][l] += (dpq[i][0][l] * gg[0][l] + dpq[i][1][l] * gg[1][l])
                        + (pq[i][0][l] * dg[0][l] + pq[i][1][l] * dg[1][l])
                        + thqq_c[i][l] * sg[l]
                        + thq[i][l] * dsg[l]
                        + (phiq[cc][l] * phiq[i][l] + phi[l] * phqq_ic[l]) * stiff[l];
                }
            }
        }
        // The qdot_c directions.
        for cc in 0..N {
            let d_a = [
                tcum[(a0 + (N + cc) * 2) * nb + bi],
                tcum[(a0 + (N + cc) * 2 + 1) * nb + bi],
            ];
            let mut dq2d = z;
            for b in 0..N {
                let thqq_cb = thqqv[cc][b][bi];
                for l in 0..L {
                    dq2d[l] += 2.0 * thqq_cb[l] * qd[b];
                }
            }
            let dpt = pq[cc];
            let (mut dg, mut dgd, mut dsg, mut dsgd) = ([z; 2], [z; 2], z, z);
            for l in 0..L {
                let dv1 = c[l] * dpt[0][l] + s[l] * dpt[1][l];
                let dv2 = -s[l] * dpt[0][l] + c[l] * dpt[1][l];
                let df1 = 2.0 * v1[l].abs() * wc1[l] * dv1;
                let df2 = 2.0 * v2[l].abs() * wc2[l] * dv2;
                dgd[0][l] = (c[l] * df1 - s[l] * df2) + c3[l] * dpt[0][l];
                dgd[1][l] = (s[l] * df1 + c[l] * df2) + c3[l] * dpt[1][l];
                dg[0][l] = wa[l] * d_a[0][l] + dgd[0][l];
                dg[1][l] = wa[l] * d_a[1][l] + dgd[1][l];
                dsgd[l] = c4[l] * thq[cc][l];
                dsg[l] = wi[l] * dq2d[l] + dsgd[l];
                acc.dpd[1][cc][l] +=
                    (pt[0][l] * dgd[0][l] + pt[1][l] * dgd[1][l]) + tt[l] * dsgd[l];
            }
            for i in 0..N {
                for l in 0..L {
                    acc.dfm[1][cc][i][l] +=
                        (pq[i][0][l] * dg[0][l] + pq[i][1][l] * dg[1][l]) + thq[i][l] * dsg[l];
                }
            }
        }
        // The wave's inputs: du/dw and d(du/dt)/dw at the nodes (f = 1 / (1 + e)).
        if let Some(w) = &wave {
            let e = ev[bi];
            let (mut d_u, mut d_du) = ([z; 2], [z; 4]);
            for l in 0..L {
                let (a, b) = w.node(e[l]);
                d_u[0][l] = a[0];
                d_u[1][l] = a[2];
                for col in 0..4 {
                    d_du[col][l] = b[col];
                }
            }
            for i in 0..N {
                for l in 0..L {
                    let r = zeta2 * (phi[l] * wei[l] * phiq[i][l]);
                    acc.dgm_w[i][0][l] += d_u[0][l] * r;
                    acc.dgm_w[i][1][l] += d_u[1][l] * r;
                }
            }
            for col in 0..4 {
                for l in 0..L {
                    acc.dmp_w[col][l] += d_du[col][l] * zeta2 * (phi[l] * (0.5 * wei[l]) * phi[l]);
                }
            }
        }
    }
    let mut dmass = [[[0.0; N]; N]; N];
    for (cc, m) in dmass.iter_mut().enumerate() {
        for a in 0..N {
            for b in a..N {
                m[a][b] = combine(&acc.dmass[cc][a][b]);
                m[b][a] = m[a][b];
            }
        }
    }
    Sums {
        dfm: std::array::from_fn(|a| {
            std::array::from_fn(|b| std::array::from_fn(|x| combine(&acc.dfm[a][b][x])))
        }),
        dpd: std::array::from_fn(|a| std::array::from_fn(|b| combine(&acc.dpd[a][b]))),
        dmass,
        dmp: std::array::from_fn(|a| combine(&acc.dmp[a])),
        dgm_w: std::array::from_fn(|i| {
            let g = &acc.dgm_w[i];
            [combine(&g[0]), 0.0, combine(&g[1]), 0.0]
        }),
        dmp_w: std::array::from_fn(|a| combine(&acc.dmp_w[a])),
    }
}
