//! The activation u(s, t) of any [`ActivationLaw`] sampled where the discrete potential needs
//! it: at the element centres (stretch rigidity) and at the nodes (bending rigidity).

use drag_muscle::{ActivationLaw, NodeActivation, WaveNodes};

/// u and du/dt [1/s] at the element centres s_e = (e + 1/2) dl0 and at the nodes s_i = i dl0,
/// sampled at each stage time through one drag-muscle [`NodeActivation`] over both sets.
///
/// For the stiffening wave u = beta f, f = 1 / (1 + exp(a (s - alpha(t)))), the node factors
/// exp(a (s_j - c_k)) are cached once per run and each stage costs one exp per reference point
/// c_k (one for a L0 <= 700, e.g. the paper's a = 200 1/m on 0.2 m); u and du/dt then come from
/// the wave's formula u = beta f, du/dt = dbeta f + beta a alpha' f (1 - f) (drag-muscle's
/// [`WaveSnapshot::u_du_from_exp`], with its NaN guard dropped where it cannot fire). This is exact for any steepness up to
/// [`drag_muscle::activation::MAX_STEEPNESS`] (u = 0 ahead of a steep front, never a clamped
/// value). Other laws are evaluated through [`drag_muscle::Activation::eval_nodes`].
#[derive(Debug, Clone)]
pub struct ActivationSampler {
    n: usize,
    points: NodeActivation,
    /// u at the element centres (N) then at the nodes (N + 1).
    u: Vec<f64>,
    /// du/dt [1/s], same layout.
    du: Vec<f64>,
    last_t: f64,
}

impl ActivationSampler {
    /// `law` on N elements of length `dl0` [m] (a validated law).
    pub fn new(law: ActivationLaw, n: usize, dl0: f64) -> Self {
        let s: Vec<f64> = (0..n)
            .map(|e| (e as f64 + 0.5) * dl0)
            .chain((0..=n).map(|i| i as f64 * dl0))
            .collect();
        let len = s.len();
        Self {
            n,
            points: NodeActivation::new(law, &s),
            u: vec![0.0; len],
            du: vec![0.0; len],
            last_t: f64::NAN,
        }
    }

    /// The law.
    pub fn law(&self) -> &ActivationLaw {
        self.points.law()
    }

    /// True when u = 0 identically.
    #[inline]
    pub fn is_none(&self) -> bool {
        self.points.is_none()
    }

    /// Samples u and du/dt at time `t` [s] (no work when `t` is the last time sampled).
    /// Inlined, so that the kick's instruction-set variants vectorise the wave's loop.
    #[inline(always)]
    pub fn update(&mut self, t: f64) {
        if t.to_bits() == self.last_t.to_bits() {
            return;
        }
        self.last_t = t;
        if self.points.is_none() {
            return;
        }
        if let Some(w) = self.points.wave_nodes(t) {
            wave_profile(&mut self.u, &mut self.du, &w);
            return;
        }
        let (u, du) = self.points.sample(t);
        self.u.copy_from_slice(u);
        self.du.copy_from_slice(du);
    }

    /// u at the element centres (N), as of the last [`ActivationSampler::update`].
    #[inline]
    pub fn u_elements(&self) -> &[f64] {
        &self.u[..self.n]
    }

    /// du/dt at the element centres [1/s] (N).
    #[inline]
    pub fn du_elements(&self) -> &[f64] {
        &self.du[..self.n]
    }

    /// u at the nodes (N + 1; the rod uses the internal nodes 1..N-1).
    #[inline]
    pub fn u_nodes(&self) -> &[f64] {
        &self.u[self.n..]
    }

    /// du/dt at the nodes [1/s] (N + 1).
    #[inline]
    pub fn du_nodes(&self) -> &[f64] {
        &self.du[self.n..]
    }
}

/// The wave at every point: u = beta f, du/dt = dbeta f + beta a alpha' f (1 - f) with
/// f = 1 / (1 + exp(a (s_j - alpha))) (drag-muscle's `WaveSnapshot::u_du_from_exp`). With one reference point the
/// exponential is the cached factor times one scalar, a loop that vectorises.
#[inline(always)]
fn wave_profile(u: &mut [f64], du: &mut [f64], w: &WaveNodes<'_>) {
    let snap = w.snap;
    if let [g] = w.g {
        let g = *g;
        let m = u.len().min(du.len()).min(w.e_node.len());
        let (u, du, e) = (&mut u[..m], &mut du[..m], &w.e_node[..m]);
        for j in 0..m {
            let (a, b) = snap.u_du_from_exp(e[j] * g);
            u[j] = a;
            du[j] = b;
        }
    } else {
        for (j, (u, du)) in u.iter_mut().zip(du.iter_mut()).enumerate() {
            let (a, b) = snap.u_du_from_exp(w.exp_at(j));
            *u = a;
            *du = b;
        }
    }
}
