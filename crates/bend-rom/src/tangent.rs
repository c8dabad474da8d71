//! The second pass of the Jacobian's fast path ([`crate::RomJacobian::state_and_inputs`]):
//! the differentiated integrals, in blocks of L = 8 nodes gathered from the reference path's
//! node cache into local arrays (straight-line lane loops the compiler vectorises), summed in
//! L lanes and combined in a fixed pairwise order, compiled for the portable baseline,
//! x86-64-v3 and x86-64-v4 and dispatched at run time ([`pulp::Arch`]) like the fused kernel.
//! No fused multiply-add is used, so every variant gives the same bits. The formulas are the
//! ones documented on `state_and_inputs`; `tests/jacobian.rs` checks the result against the
//! dual-number reference to rounding.

use crate::model::{Node, Weights};
use drag_muscle::StiffeningWave;

/// Lanes of a block.
const L: usize = 8;

/// A block of L lanes.
type B = [f64; L];

/// The fixed pairwise combination of the L lane sums.
#[inline(always)]
fn combine(acc: &B) -> f64 {
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

/// The sums of the second pass: d(-Q_i)/dx and d(drag + damping force)_i/dx for the
/// directions x = q_c (kind 0) and qdot_c (kind 1), at [kind][c][i]; dM_ab/dq_c at [c][a][b];
/// d P_musc/dq_c; and the wave inputs' d(dV^r/dq_i)/dw at [i][col], d P_musc/dw at [col].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sums<const N: usize> {
    pub(crate) dfm: [[[f64; N]; N]; 2],
    pub(crate) ddis: [[[f64; N]; N]; 2],
    pub(crate) dmass: [[[f64; N]; N]; N],
    pub(crate) dmp: [f64; N],
    pub(crate) dgm_w: [[f64; 4]; N],
    pub(crate) dmp_w: [f64; 4],
}

/// The same sums in L lanes.
#[derive(Clone, Copy)]
struct Lanes<const N: usize> {
    dfm: [[[B; N]; N]; 2],
    ddis: [[[B; N]; N]; 2],
    dmass: [[[B; N]; N]; N],
    dmp: [B; N],
    dgm_w: [[B; 4]; N],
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

/// The wave's inputs and exp(a (s_j - alpha(t))) per node.
#[derive(Clone, Copy)]
pub(crate) struct WaveLanes<'a> {
    pub(crate) inputs: WaveInputs,
    pub(crate) e: &'a [f64],
}

/// Everything the second pass reads (natural node order, n nodes).
pub(crate) struct Pass2<'a, const N: usize> {
    pub(crate) nodes: &'a [Node<f64, N>],
    pub(crate) pq: &'a [[[f64; 2]; N]],
    pub(crate) acc_a: &'a [[[f64; 2]; 1]],
    pub(crate) curv: &'a [(f64, [f64; N])],
    pub(crate) phi_qq: &'a [[[f64; N]; N]],
    pub(crate) dpq: &'a [[[[f64; 2]; N]; N]],
    pub(crate) da: &'a [[[[f64; 2]; N]; 2]],
    pub(crate) tq: &'a [[f64; 2]],
    pub(crate) dtq: &'a [[[f64; 2]; N]],
    pub(crate) u: &'a [f64],
    pub(crate) du: &'a [f64],
    pub(crate) k: &'a Weights,
    pub(crate) wave: Option<WaveLanes<'a>>,
    pub(crate) active: bool,
    pub(crate) zeta2: f64,
    pub(crate) qd: [f64; N],
}

impl<const N: usize> Pass2<'_, N> {
    /// The sums, on the best instruction set the CPU has.
    pub(crate) fn run(&self) -> Sums<N> {
        pulp::Arch::new().dispatch(Op { p: self })
    }

    /// The blocked loop (inlined into each instruction-set variant of [`Op`]).
    #[inline(always)]
    fn body(&self) -> Sums<N> {
        let z = [0.0; L];
        let mut acc = Lanes::<N> {
            dfm: [[[z; N]; N]; 2],
            ddis: [[[z; N]; N]; 2],
            dmass: [[[z; N]; N]; N],
            dmp: [z; N],
            dgm_w: [[z; 4]; N],
            dmp_w: [z; 4],
        };
        let n = self.nodes.len();
        let qd = self.qd;
        let zeta2 = self.zeta2;
        let k = self.k;
        for j0 in (0..n).step_by(L) {
            // Gather the block (lanes past n stay zero, weights included: their terms vanish).
            let (mut c, mut s) = (z, z);
            let mut thq = [z; N];
            let mut thqq = [[z; N]; N];
            let mut pq = [[z; 2]; N];
            let mut aa = [z; 2];
            let (mut phi, mut phiq, mut phqq) = (z, [z; N], [[z; N]; N]);
            let mut dpq = [[[z; 2]; N]; N];
            let mut da = [[[z; 2]; N]; 2];
            let (mut tt, mut q2) = (z, z);
            let (mut dtt, mut dq2) = ([z; N], [z; N]);
            let (mut u, mut ut) = (z, z);
            let (mut wa, mut wi, mut wei) = (z, z, z);
            let (mut wc1, mut wc2, mut c3, mut c4) = (z, z, z, z);
            let mut e = z;
            for l in 0..L.min(n - j0) {
                let j = j0 + l;
                let nd = &self.nodes[j];
                c[l] = nd.c;
                s[l] = nd.s;
                for a in 0..N {
                    thq[a][l] = nd.th_q[a];
                    for b in 0..N {
                        thqq[a][b][l] = nd.th_qq[a][b];
                        phqq[a][b][l] = self.phi_qq[j][a][b];
                    }
                    for x in 0..2 {
                        pq[a][x][l] = self.pq[j][a][x];
                    }
                    for i in 0..N {
                        for x in 0..2 {
                            dpq[a][i][x][l] = self.dpq[j][a][i][x];
                        }
                    }
                    for kind in 0..2 {
                        for x in 0..2 {
                            da[kind][a][x][l] = self.da[j][kind][a][x];
                        }
                    }
                    dtt[a][l] = self.dtq[j][a][0];
                    dq2[a][l] = self.dtq[j][a][1];
                }
                aa[0][l] = self.acc_a[j][0][0];
                aa[1][l] = self.acc_a[j][0][1];
                phi[l] = self.curv[j].0;
                for a in 0..N {
                    phiq[a][l] = self.curv[j].1[a];
                }
                tt[l] = self.tq[j][0];
                q2[l] = self.tq[j][1];
                if self.active {
                    u[l] = self.u[j];
                    ut[l] = self.du[j];
                }
                wa[l] = k.wa[j];
                wi[l] = k.wi[j];
                wei[l] = k.wei[j];
                wc1[l] = k.wc1[j];
                wc2[l] = k.wc2[j];
                c3[l] = k.wc3[j];
                c4[l] = k.wc4[j];
                if let Some(w) = &self.wave {
                    e[l] = w.e[j];
                }
            }
            // Frames and drag at the node.
            let mut pt = [z; 2];
            for a in 0..N {
                for l in 0..L {
                    pt[0][l] += pq[a][0][l] * qd[a];
                    pt[1][l] += pq[a][1][l] * qd[a];
                }
            }
            let (mut v1, mut v2, mut f1, mut f2, mut ff) = (z, z, z, z, [z; 2]);
            for l in 0..L {
                v1[l] = c[l] * pt[0][l] + s[l] * pt[1][l];
                v2[l] = -s[l] * pt[0][l] + c[l] * pt[1][l];
                f1[l] = v1[l].abs() * wc1[l] * v1[l];
                f2[l] = v2[l].abs() * wc2[l] * v2[l];
                ff[0][l] = c[l] * f1[l] - s[l] * f2[l];
                ff[1][l] = s[l] * f1[l] + c[l] * f2[l];
            }
            // The configuration terms (q directions).
            for cc in 0..N {
                for i in 0..N {
                    for l in 0..L {
                        acc.dfm[0][cc][i][l] += (phiq[cc][l] * phiq[i][l]
                            + phi[l] * phqq[i][cc][l])
                            * wei[l]
                            * (1.0 + u[l] * zeta2);
                    }
                }
                for l in 0..L {
                    acc.dmp[cc][l] += ut[l] * zeta2 * wei[l] * phi[l] * phiq[cc][l];
                }
                for a in 0..N {
                    for b in 0..N {
                        for l in 0..L {
                            acc.dmass[cc][a][b][l] += ((dpq[cc][a][0][l] * pq[b][0][l]
                                + dpq[cc][a][1][l] * pq[b][1][l])
                                + (pq[a][0][l] * dpq[cc][b][0][l]
                                    + pq[a][1][l] * dpq[cc][b][1][l]))
                                * wa[l]
                                + (thqq[a][cc][l] * thq[b][l] + thq[a][l] * thqq[b][cc][l]) * wi[l];
                        }
                    }
                }
            }
            // The velocity terms, q directions.
            for cc in 0..N {
                let (mut dc, mut ds, mut dpt) = (z, z, [z; 2]);
                for l in 0..L {
                    dc[l] = -s[l] * thq[cc][l];
                    ds[l] = c[l] * thq[cc][l];
                }
                for i in 0..N {
                    for l in 0..L {
                        dpt[0][l] += dpq[cc][i][0][l] * qd[i];
                        dpt[1][l] += dpq[cc][i][1][l] * qd[i];
                    }
                }
                let mut dff = [z; 2];
                for l in 0..L {
                    let dv1 =
                        dc[l] * pt[0][l] + c[l] * dpt[0][l] + ds[l] * pt[1][l] + s[l] * dpt[1][l];
                    let dv2 =
                        -ds[l] * pt[0][l] - s[l] * dpt[0][l] + dc[l] * pt[1][l] + c[l] * dpt[1][l];
                    let df1 = 2.0 * v1[l].abs() * wc1[l] * dv1;
                    let df2 = 2.0 * v2[l].abs() * wc2[l] * dv2;
                    dff[0][l] = dc[l] * f1[l] + c[l] * df1 - ds[l] * f2[l] - s[l] * df2;
                    dff[1][l] = ds[l] * f1[l] + s[l] * df1 + dc[l] * f2[l] + c[l] * df2;
                }
                let d_a = &da[0][cc];
                for i in 0..N {
                    let dpqi = &dpq[cc][i];
                    for l in 0..L {
                        let dthq = thqq[i][cc][l];
                        let dcor = ((dpqi[0][l] * aa[0][l] + dpqi[1][l] * aa[1][l])
                            + (pq[i][0][l] * d_a[0][l] + pq[i][1][l] * d_a[1][l]))
                            * wa[l]
                            + (dthq * q2[l] + thq[i][l] * dq2[cc][l]) * wi[l];
                        let ddrag = (dpqi[0][l] * ff[0][l] + dpqi[1][l] * ff[1][l])
                            + (pq[i][0][l] * dff[0][l] + pq[i][1][l] * dff[1][l]);
                        let ddamp = ((dpqi[0][l] * pt[0][l] + dpqi[1][l] * pt[1][l])
                            + (pq[i][0][l] * dpt[0][l] + pq[i][1][l] * dpt[1][l]))
                            * c3[l]
                            + (dthq * tt[l] + thq[i][l] * dtt[cc][l]) * c4[l];
                        acc.dfm[0][cc][i][l] += dcor + ddrag + ddamp;
                        acc.ddis[0][cc][i][l] += ddrag + ddamp;
                    }
                }
            }
            // qdot directions.
            for cc in 0..N {
                let (mut dq2d, mut dff) = (z, [z; 2]);
                for b in 0..N {
                    for l in 0..L {
                        dq2d[l] += 2.0 * thqq[cc][b][l] * qd[b];
                    }
                }
                let dpt = pq[cc];
                for l in 0..L {
                    let dv1 = c[l] * dpt[0][l] + s[l] * dpt[1][l];
                    let dv2 = -s[l] * dpt[0][l] + c[l] * dpt[1][l];
                    let df1 = 2.0 * v1[l].abs() * wc1[l] * dv1;
                    let df2 = 2.0 * v2[l].abs() * wc2[l] * dv2;
                    dff[0][l] = c[l] * df1 - s[l] * df2;
                    dff[1][l] = s[l] * df1 + c[l] * df2;
                }
                let d_a = &da[1][cc];
                for i in 0..N {
                    for l in 0..L {
                        let dtt = thq[cc][l];
                        let dcor = (pq[i][0][l] * d_a[0][l] + pq[i][1][l] * d_a[1][l]) * wa[l]
                            + thq[i][l] * dq2d[l] * wi[l];
                        let ddrag = pq[i][0][l] * dff[0][l] + pq[i][1][l] * dff[1][l];
                        let ddamp = (pq[i][0][l] * dpt[0][l] + pq[i][1][l] * dpt[1][l]) * c3[l]
                            + thq[i][l] * dtt * c4[l];
                        acc.dfm[1][cc][i][l] += dcor + ddrag + ddamp;
                        acc.ddis[1][cc][i][l] += ddrag + ddamp;
                    }
                }
            }
            // The wave's inputs: du/dw and d(du/dt)/dw at the nodes (f = 1 / (1 + e)).
            if let Some(w) = &self.wave {
                let (mut d_u, mut d_du) = ([z; 4], [z; 4]);
                for l in 0..L {
                    let (a, b) = w.inputs.node(e[l]);
                    for col in 0..4 {
                        d_u[col][l] = a[col];
                        d_du[col][l] = b[col];
                    }
                }
                for col in 0..4 {
                    for i in 0..N {
                        for l in 0..L {
                            acc.dgm_w[i][col][l] +=
                                d_u[col][l] * zeta2 * (phi[l] * wei[l] * phiq[i][l]);
                        }
                    }
                    for l in 0..L {
                        acc.dmp_w[col][l] +=
                            d_du[col][l] * zeta2 * (phi[l] * (0.5 * wei[l]) * phi[l]);
                    }
                }
            }
        }
        Sums {
            dfm: std::array::from_fn(|a| {
                std::array::from_fn(|b| std::array::from_fn(|x| combine(&acc.dfm[a][b][x])))
            }),
            ddis: std::array::from_fn(|a| {
                std::array::from_fn(|b| std::array::from_fn(|x| combine(&acc.ddis[a][b][x])))
            }),
            dmass: std::array::from_fn(|a| {
                std::array::from_fn(|b| std::array::from_fn(|x| combine(&acc.dmass[a][b][x])))
            }),
            dmp: std::array::from_fn(|a| combine(&acc.dmp[a])),
            dgm_w: std::array::from_fn(|a| std::array::from_fn(|b| combine(&acc.dgm_w[a][b]))),
            dmp_w: std::array::from_fn(|a| combine(&acc.dmp_w[a])),
        }
    }
}

/// The instruction-set dispatch of [`Pass2::body`].
struct Op<'a, 'b, const N: usize> {
    p: &'a Pass2<'b, N>,
}

impl<const N: usize> pulp::WithSimd for Op<'_, '_, N> {
    type Output = Sums<N>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.p.body()
    }
}
