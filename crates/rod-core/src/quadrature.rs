//! Gauss-Legendre quadrature: the n-point rule on [-1, 1], composite rules on [a, b], and
//! cumulative integrals F(x_j) = int_a^{x_j} f at the nodes of a composite rule.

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
        Ok(Self {
            a,
            b,
            panels,
            order,
            nodes,
            weights,
            cum,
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
    /// exact panel sums plus the in-panel integration matrix (spectrally accurate for smooth f).
    /// `values` and `out` should have [`CompositeGauss::len`] entries; only the whole panels
    /// present in both are processed (extra entries are ignored, nothing panics).
    pub fn cumulative(&self, values: &[f64], out: &mut [f64]) {
        let n = self.order;
        let h2 = 0.5 * (self.b - self.a) / self.panels as f64;
        let mut base = 0.0;
        for ((v, o), w) in values
            .chunks_exact(n)
            .zip(out.chunks_exact_mut(n))
            .zip(self.weights.chunks_exact(n))
        {
            for (oj, row) in o.iter_mut().zip(self.cum.chunks_exact(n)) {
                let acc: f64 = row.iter().zip(v).map(|(c, vi)| c * vi).sum();
                *oj = base + h2 * acc;
            }
            base += v.iter().zip(w).map(|(a, b)| a * b).sum::<f64>();
        }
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
