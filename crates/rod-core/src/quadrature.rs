//! Gauss-Legendre quadrature: the n-point rule on [-1, 1], composite rules on [a, b], and
//! cumulative integrals F(x_j) = int_a^{x_j} f at the nodes of a composite rule.
//!
//! Every cumulative integral of the workspace goes through one kernel, [`PanelCumulator`]:
//! F(x_j) = (sum of the whole panels before x_j's panel) + sum_k C[j][k] f_k over x_j's panel,
//! with C the in-panel integration matrix of the Gauss nodes. It works on any [`Channels`]
//! type (one `f64`, a block of lanes `[f64; 8]`, K planar channels `[[f64; 2]; K]`, a curvature
//! jet), in a dense form and in a reflection-symmetric split form with half the products, and
//! the caller decides the memory layout (panel-major, or panel-minor for vector units).

use crate::error::RodError;

/// The n-point Gauss-Legendre rule on [-1, 1] (exact for polynomials of degree 2n - 1).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The rule with `n` >= 1 nodes, ascending (nodes by Newton iteration on P_n, to round-off).
    /// `n = 0` is treated as 1.
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            // Initial guess (Tricomi), then Newton on P_n.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre(n, x);
            dp = if d != 0.0 { d } else { dp };
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        if n % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        Self { nodes, weights }
    }

    /// Nodes on [-1, 1], ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Weights (sum 2).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false (a rule has at least one node).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// (P_n(x), P_n'(x)) by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = x;
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// A composite Gauss-Legendre rule: `panels` equal panels on [a, b], `order` nodes each, with the
/// integration matrix needed for cumulative integrals at the nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct CompositeGauss {
    a: f64,
    b: f64,
    panels: usize,
    order: usize,
    nodes: Vec<f64>,
    weights: Vec<f64>,
    /// Row-major order x order: cum[j][i] = int_{-1}^{xi_j} l_i(xi) d xi, l_i the Lagrange basis
    /// on the reference nodes.
    cum: Vec<f64>,
    /// The in-panel kernel of this rule.
    cumulator: PanelCumulator,
}

impl CompositeGauss {
    /// `panels` >= 1 panels of `order` >= 1 nodes on [a, b] (a < b, both finite).
    pub fn new(a: f64, b: f64, panels: usize, order: usize) -> Result<Self, RodError> {
        crate::error::finite("a", a)?;
        crate::error::finite("b", b)?;
        if b <= a {
            return Err(RodError::BadInput {
                field: "interval",
                reason: format!("need a < b, got [{a}, {b}]"),
            });
        }
        if panels == 0 {
            return Err(RodError::BadCount {
                field: "panels",
                value: panels,
                reason: "at least one panel",
            });
        }
        if order == 0 {
            return Err(RodError::BadCount {
                field: "order",
                value: order,
                reason: "at least one node per panel",
            });
        }
        let gl = GaussLegendre::new(order);
        let h = (b - a) / panels as f64;
        let mut nodes = Vec::with_capacity(panels * order);
        let mut weights = Vec::with_capacity(panels * order);
        for p in 0..panels {
            let lo = a + h * p as f64;
            for (x, w) in gl.nodes().iter().zip(gl.weights()) {
                nodes.push(lo + 0.5 * h * (x + 1.0));
                weights.push(0.5 * h * w);
            }
        }
        // Integration matrix: int_{-1}^{xi_j} l_i, by the same Gauss rule mapped to [-1, xi_j]
        // (exact: l_i has degree order - 1).
        let xi = gl.nodes();
        let mut cum = vec![0.0; order * order];
        for j in 0..order {
            let half = 0.5 * (xi[j] + 1.0);
            for (t, w) in gl.nodes().iter().zip(gl.weights()) {
                let x = -1.0 + half * (t + 1.0);
                for i in 0..order {
                    let mut l = 1.0;
                    for m in 0..order {
                        if m != i {
                            l *= (x - xi[m]) / (xi[i] - xi[m]);
                        }
                    }
                    cum[j * order + i] += half * w * l;
                }
            }
        }
        let cumulator = PanelCumulator::new(a, b, panels, order, &cum, &weights[..order]);
        Ok(Self {
            a,
            b,
            panels,
            order,
            nodes,
            weights,
            cum,
            cumulator,
        })
    }

    /// All nodes, ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// All weights (sum b - a).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Number of nodes, panels x order.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// False for a valid rule.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Number of panels.
    pub fn panels(&self) -> usize {
        self.panels
    }

    /// Nodes per panel.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The interval [a, b].
    pub fn interval(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// int_a^b f, from values of f at the nodes.
    pub fn integrate_values(&self, values: &[f64]) -> f64 {
        values.iter().zip(&self.weights).map(|(v, w)| v * w).sum()
    }

    /// int_a^b f for a function f.
    pub fn integrate(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.nodes
            .iter()
            .zip(&self.weights)
            .map(|(x, w)| w * f(*x))
            .sum()
    }

    /// Cumulative integral at the nodes, out[j] = int_a^{x_j} f, from values[j] = f(x_j):
    /// exact panel sums plus the in-panel integration matrix (spectrally accurate for smooth f),
    /// by [`PanelCumulator::cumulate`]. `values` and `out` should have [`CompositeGauss::len`]
    /// entries; only the whole panels present in both are processed (extra entries are
    /// ignored, nothing panics).
    pub fn cumulative(&self, values: &[f64], out: &mut [f64]) {
        self.cumulator.cumulate(values, out);
    }

    /// The rule's in-panel cumulative-integral kernel (see [`PanelCumulator`]).
    pub fn cumulator(&self) -> &PanelCumulator {
        &self.cumulator
    }

    /// The in-panel integration matrix on the reference panel [-1, 1] (row-major, order x order):
    /// entry (j, i) = int_{-1}^{xi_j} l_i. Exposed for models that fuse several cumulative sums.
    pub fn cumulative_matrix(&self) -> &[f64] {
        &self.cum
    }
}

/// Cumulative trapezoid integral of samples (x_i, f_i): out[0] = 0,
/// out[i] = out[i-1] + (x_i - x_{i-1}) (f_i + f_{i-1}) / 2, for i below the shortest of the
/// three slices (nothing panics on unequal lengths).
pub fn cumulative_trapezoid(x: &[f64], f: &[f64], out: &mut [f64]) {
    let n = x.len().min(f.len()).min(out.len());
    if n == 0 {
        return;
    }
    out[0] = 0.0;
    for i in 1..n {
        out[i] = out[i - 1] + 0.5 * (x[i] - x[i - 1]) * (f[i] + f[i - 1]);
    }
}

/// Trapezoid weights of a sorted grid x (the quadrature weights of uniform/Voronoi samples):
/// w_0 = (x_1 - x_0)/2, w_i = (x_{i+1} - x_{i-1})/2, w_{n-1} = (x_{n-1} - x_{n-2})/2.
pub fn trapezoid_weights(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut w = vec![0.0; n];
    if n < 2 {
        return w;
    }
    for i in 0..n - 1 {
        let h = 0.5 * (x[i + 1] - x[i]);
        w[i] += h;
        w[i + 1] += h;
    }
    w
}

/// Values that a cumulative integral carries: a vector space over f64 with the plain IEEE
/// operations. The kernels of [`PanelCumulator`] use only these, in a fixed order and without
/// fused multiply-add, so the same integral gives the same bits whatever block type carries
/// it (one channel at a time or eight panels in vector lanes).
///
/// Implemented for `f64` and for arrays `[T; M]` of any implementor (so `[f64; 8]` is a block
/// of eight lanes and `[[f64; 2]; K]` holds K planar channels); `rod_core::ansatz::Jet`
/// implements it too (the ROM integrates curvature jets into angle jets).
pub trait Channels: Copy {
    /// The zero value.
    const ZERO: Self;
    /// self + other, componentwise.
    fn add(self, other: Self) -> Self;
    /// self - other, componentwise.
    fn sub(self, other: Self) -> Self;
    /// c * self, componentwise.
    fn scale(self, c: f64) -> Self;
    /// self + c * x, componentwise (a multiply and an add, never fused).
    fn add_scaled(self, c: f64, x: Self) -> Self;
}

impl Channels for f64 {
    const ZERO: Self = 0.0;
    #[inline(always)]
    fn add(self, other: Self) -> Self {
        self + other
    }
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        self - other
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        c * self
    }
    #[inline(always)]
    fn add_scaled(self, c: f64, x: Self) -> Self {
        self + c * x
    }
}

impl<T: Channels, const M: usize> Channels for [T; M] {
    const ZERO: Self = [T::ZERO; M];
    #[inline(always)]
    fn add(mut self, other: Self) -> Self {
        for i in 0..M {
            self[i] = self[i].add(other[i]);
        }
        self
    }
    #[inline(always)]
    fn sub(mut self, other: Self) -> Self {
        for i in 0..M {
            self[i] = self[i].sub(other[i]);
        }
        self
    }
    #[inline(always)]
    fn scale(mut self, c: f64) -> Self {
        for i in 0..M {
            self[i] = self[i].scale(c);
        }
        self
    }
    #[inline(always)]
    fn add_scaled(mut self, c: f64, x: Self) -> Self {
        for i in 0..M {
            self[i] = self[i].add_scaled(c, x[i]);
        }
        self
    }
}

/// The in-panel kernel of cumulative integrals on a composite Gauss-Legendre rule with equal
/// panels (from [`CompositeGauss::cumulator`]).
///
/// With x_j the nodes of one panel, w_k its weights and C[j][k] = int_{panel start}^{x_j} l_k
/// (l_k the Lagrange basis of the panel's nodes; the reference matrix
/// [`CompositeGauss::cumulative_matrix`] scaled by the half panel width), the cumulative
/// integral at node j of panel p is
///
/// F(x_j) = sum_{p' < p} W_{p'} + sum_k C[j][k] f_k,   W_p = sum_k w_k f_k (panel total).
///
/// It is a fixed linear map of the values, so the cumulative integral of a q-derivative is the
/// exact q-derivative of the cumulative integral (what makes the ROM's energy identities hold
/// to round-off). Two forms of the in-panel map:
///
/// - dense ([`PanelCumulator::panel_dense`]): order^2 products per panel;
/// - reflection-symmetric split ([`PanelCumulator::split`]), for an even order whose nodes are
///   symmetric about the panel centre: with j' = n-1-j, the rule satisfies
///   C[j'][k'] = w_k - C[j][k] (the whole panel minus the reflected part), so with
///   e_i = f_i + f_i', d_i = f_i - f_i' (i < n/2), A[j][i] = C[j][i] + C[j][i'],
///   B[j][i] = C[j][i] - C[j][i'], S_j = sum_i A[j][i] e_i and D_j = sum_i B[j][i] d_i:
///   F_in(x_j) = (S_j + D_j)/2 and F_in(x_j') = W - (S_j - D_j)/2, W = sum_{i < n/2} w_i e_i:
///   n^2/2 products instead of n^2. [`PanelCumulator::panel`] uses it for the orders 6, 8 and
///   10 (fixed-size code) and the dense form otherwise.
///
/// Both forms are the same linear map up to round-off (tested). The per-panel entry point
/// [`PanelCumulator::panel`] reads the panel's values through a closure and writes through one,
/// so a caller may keep its nodes in any layout (the ROM's fused kernel keeps them
/// panel-minor, eight panels per vector); [`PanelCumulator::cumulate`] does a whole rule in
/// its own panel-major order.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelCumulator {
    order: usize,
    panels: usize,
    /// C (order x order, row-major), scaled by the half panel width.
    cmat: Vec<f64>,
    /// The weights of one panel.
    weights: Vec<f64>,
    /// (A, B) of the reflection-symmetric split, (order/2)^2 each, row-major.
    split: Option<(Vec<f64>, Vec<f64>)>,
}

impl PanelCumulator {
    /// From the reference matrix `cum_ref` (order x order on [-1, 1]) and one panel's weights of
    /// a rule of `panels` equal panels on [a, b].
    fn new(a: f64, b: f64, panels: usize, order: usize, cum_ref: &[f64], w: &[f64]) -> Self {
        let h2 = 0.5 * (b - a) / panels as f64;
        let cmat: Vec<f64> = cum_ref.iter().map(|c| h2 * c).collect();
        let split = split_matrix(order, &cmat, w);
        Self {
            order,
            panels,
            cmat,
            weights: w.to_vec(),
            split,
        }
    }

    /// Nodes per panel.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Number of panels of the rule.
    pub fn panels(&self) -> usize {
        self.panels
    }

    /// The in-panel matrix C (order x order, row-major), scaled to the panel width [m for a
    /// rule on an interval in m].
    pub fn matrix(&self) -> &[f64] {
        &self.cmat
    }

    /// The weights of one panel (all panels have the same).
    pub fn panel_weights(&self) -> &[f64] {
        &self.weights
    }

    /// The split (A, B) when the rule has the reflection symmetry (even order; always the case
    /// for Gauss-Legendre nodes up to round-off 1e-13), else None.
    pub fn split(&self) -> Option<(&[f64], &[f64])> {
        self.split
            .as_ref()
            .map(|(a, b)| (a.as_slice(), b.as_slice()))
    }

    /// In-panel integrals of one panel: reads the values f_k = `f(k)` (k < order), calls
    /// `out(j, int_{panel start}^{x_j} f)` for every node j, and returns the panel total
    /// W = sum_k w_k f_k. The split form for the orders 6, 8, 10, else the dense one.
    #[inline(always)]
    pub fn panel<T: Channels>(&self, f: impl Fn(usize) -> T, out: impl FnMut(usize, T)) -> T {
        if let Some((a, b)) = &self.split {
            match self.order {
                10 => return split_panel::<T, 10, 5>(a, b, &self.weights, f, out),
                8 => return split_panel::<T, 8, 4>(a, b, &self.weights, f, out),
                6 => return split_panel::<T, 6, 3>(a, b, &self.weights, f, out),
                _ => {}
            }
        }
        self.panel_dense(f, out)
    }

    /// [`PanelCumulator::panel`] by the dense map: out_j = sum_k C[j][k] f_k and
    /// W = sum_k w_k f_k, each summed in k order from zero.
    #[inline(always)]
    pub fn panel_dense<T: Channels>(
        &self,
        f: impl Fn(usize) -> T,
        mut out: impl FnMut(usize, T),
    ) -> T {
        let n = self.order;
        let mut t = T::ZERO;
        for (k, &wk) in self.weights.iter().enumerate().take(n) {
            t = t.add_scaled(wk, f(k));
        }
        for (j, row) in self.cmat.chunks_exact(n.max(1)).enumerate().take(n) {
            let mut acc = T::ZERO;
            for (k, &c) in row.iter().enumerate() {
                acc = acc.add_scaled(c, f(k));
            }
            out(j, acc);
        }
        t
    }

    /// Cumulative integrals over the whole rule with the nodes in the rule's own order (panel
    /// p, node j at p * order + j): out[i] = int_a^{x_i} f from values[i] = f(x_i), by
    /// [`PanelCumulator::panel`] and a running panel base (out = in-panel part + base). Only the
    /// whole panels present in both slices are processed (nothing panics).
    #[inline]
    pub fn cumulate<T: Channels>(&self, values: &[T], out: &mut [T]) {
        self.cumulate_with(values, out, false);
    }

    /// [`PanelCumulator::cumulate`] with the dense in-panel map (for tests of the split).
    pub fn cumulate_dense<T: Channels>(&self, values: &[T], out: &mut [T]) {
        self.cumulate_with(values, out, true);
    }

    #[inline(always)]
    fn cumulate_with<T: Channels>(&self, values: &[T], out: &mut [T], dense: bool) {
        let n = self.order.max(1);
        let mut base = T::ZERO;
        for (v, o) in values.chunks_exact(n).zip(out.chunks_exact_mut(n)) {
            let write = |j: usize, x: T| o[j] = x.add(base);
            let tot = if dense {
                self.panel_dense(|k| v[k], write)
            } else {
                self.panel(|k| v[k], write)
            };
            base = base.add(tot);
        }
    }
}

/// (A, B) of the reflection-symmetric split of the scaled in-panel matrix `cmat` (see
/// [`PanelCumulator`]), or None for an odd order or a matrix without the symmetry to 1e-13
/// of the largest weight.
fn split_matrix(order: usize, cmat: &[f64], w: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    if !order.is_multiple_of(2) || order == 0 || cmat.len() != order * order || w.len() < order {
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

/// The split in-panel map for order O = 2H (see [`PanelCumulator`]): the same formulas in the
/// same order whatever `T` is.
#[inline(always)]
fn split_panel<T: Channels, const O: usize, const H: usize>(
    a: &[f64],
    b: &[f64],
    w: &[f64],
    f: impl Fn(usize) -> T,
    mut out: impl FnMut(usize, T),
) -> T {
    // The constructor sizes A, B (H x H) and the weights (O) together.
    let (Some(a), Some(b), Some(w)) = (a.get(..H * H), b.get(..H * H), w.get(..O)) else {
        return T::ZERO;
    };
    let mut e = [T::ZERO; H];
    let mut d = [T::ZERO; H];
    let mut t = T::ZERO;
    for i in 0..H {
        let (x, y) = (f(i), f(O - 1 - i));
        e[i] = x.add(y);
        d[i] = x.sub(y);
        t = t.add_scaled(w[i], e[i]);
    }
    for (j, (ra, rb)) in a.chunks_exact(H).zip(b.chunks_exact(H)).enumerate() {
        let mut sj = T::ZERO;
        let mut dj = T::ZERO;
        for i in 0..H {
            sj = sj.add_scaled(ra[i], e[i]);
            dj = dj.add_scaled(rb[i], d[i]);
        }
        out(j, sj.add(dj).scale(0.5));
        out(O - 1 - j, t.sub(sj.sub(dj).scale(0.5)));
    }
    t
}
