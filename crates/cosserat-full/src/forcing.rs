//! Adapters from the pointwise laws of drag-muscle to the discrete rod: activation at the
//! element centres and internal nodes, drag coefficients per element, damping lumped like the
//! masses, and the exact per-sub-step damping factors.

use drag_muscle::{Activation, LinearDamping, QuadraticDrag, StiffeningWave};
use rod_core::integrate::phi1;
use rod_core::params::{DampingParams, DragParams, RodParams};

const FACT: [f64; 12] = [
    1.0, 1.0, 2.0, 6.0, 24.0, 120.0, 720.0, 5040.0, 40320.0, 362880.0, 3628800.0, 39916800.0,
];

/// phi2(z) = (1 - phi1(z)) / z = (exp(-z) - 1 + z) / z^2, phi2(0) = 1/2 (series for |z| < 0.1).
///
/// For v' = -lambda v + a, the velocity integral over a step h is
/// int_0^h v = h (phi1(lambda h) v(0) + phi2(lambda h) h a).
#[inline]
pub fn phi2(z: f64) -> f64 {
    if z.abs() < 0.1 {
        // sum_{k=0}^{9} (-z)^k / (k + 2)! by Horner; the first omitted term is below 3e-20.
        let mut acc = 0.0;
        for k in (0..10).rev() {
            acc = 1.0 / FACT[k + 2] - z * acc;
        }
        acc
    } else {
        (1.0 - phi1(z)) / z
    }
}

enum Kind {
    None,
    Wave {
        wave: StiffeningWave,
        exp_elem: Vec<f64>,
        exp_node: Vec<f64>,
    },
    Custom(Box<dyn Activation>),
}

/// The activation u and its rate du/dt sampled at the element centres s_e = (e + 1/2) dl0 (for
/// the stretch rigidity) and at the internal nodes s_i = i dl0 (for the bending rigidity).
///
/// For the stiffening wave u = beta f, f = 1 / (1 + exp(a s) exp(-a alpha(t))): exp(a s) is
/// precomputed once per run, so one exp per stage time; both factors are clamped to 1e300, so
/// the product overflows at worst to +inf (u = 0), never to NaN.
pub struct ActivationField {
    kind: Kind,
    s_elem: Vec<f64>,
    s_node: Vec<f64>,
    /// u at element centres (N).
    pub u_elem: Vec<f64>,
    /// du/dt at element centres [1/s] (N).
    pub du_elem: Vec<f64>,
    /// u at nodes (N + 1; only 1..N-1 are used, the others stay 0).
    pub u_node: Vec<f64>,
    /// du/dt at nodes [1/s] (N + 1; only 1..N-1 are used).
    pub du_node: Vec<f64>,
    last_t: f64,
}

impl std::fmt::Debug for ActivationField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            Kind::None => "none",
            Kind::Wave { .. } => "stiffening-wave",
            Kind::Custom(_) => "custom",
        };
        f.debug_struct("ActivationField")
            .field("kind", &kind)
            .field("n_elements", &self.s_elem.len())
            .finish()
    }
}

impl ActivationField {
    fn grids(n: usize, dl0: f64) -> (Vec<f64>, Vec<f64>) {
        let s_elem = (0..n).map(|e| (e as f64 + 0.5) * dl0).collect();
        let s_node = (0..=n).map(|i| i as f64 * dl0).collect();
        (s_elem, s_node)
    }

    fn with_kind(kind: Kind, n: usize, dl0: f64) -> Self {
        let (s_elem, s_node) = Self::grids(n, dl0);
        Self {
            kind,
            s_elem,
            s_node,
            u_elem: vec![0.0; n],
            du_elem: vec![0.0; n],
            u_node: vec![0.0; n + 1],
            du_node: vec![0.0; n + 1],
            last_t: f64::NAN,
        }
    }

    /// No activation (u = 0).
    pub fn none(n: usize, dl0: f64) -> Self {
        Self::with_kind(Kind::None, n, dl0)
    }

    /// The stiffening wave (validated by the caller) on N elements of length dl0.
    pub fn wave(wave: StiffeningWave, n: usize, dl0: f64) -> Self {
        let a = wave.steepness;
        let ex = |s: f64| (a * s).exp().min(1e300);
        let exp_elem = (0..n).map(|e| ex((e as f64 + 0.5) * dl0)).collect();
        let exp_node = (0..=n).map(|i| ex(i as f64 * dl0)).collect();
        Self::with_kind(
            Kind::Wave {
                wave,
                exp_elem,
                exp_node,
            },
            n,
            dl0,
        )
    }

    /// Any activation law (evaluated pointwise, u and du/dt per point and stage: slower).
    pub fn custom(act: Box<dyn Activation>, n: usize, dl0: f64) -> Self {
        Self::with_kind(Kind::Custom(act), n, dl0)
    }

    /// True when u = 0 identically.
    pub fn is_none(&self) -> bool {
        matches!(self.kind, Kind::None)
    }

    /// Samples u and du/dt at time `t` [s] (no work when `t` is the last time sampled).
    pub fn update(&mut self, t: f64) {
        if t.to_bits() == self.last_t.to_bits() {
            return;
        }
        self.last_t = t;
        let n = self.s_elem.len();
        match &self.kind {
            Kind::None => {}
            Kind::Wave {
                wave,
                exp_elem,
                exp_node,
            } => {
                let a = wave.steepness;
                let alpha = wave.alpha.eval(t);
                let braw = wave.beta.eval(t);
                let beta = braw.clamp(0.0, 1.0);
                // du/dt = beta' f + beta a alpha' f (1 - f) (drag-muscle's StiffeningWave::du_dt).
                let db = if (0.0..=1.0).contains(&braw) {
                    wave.beta.rate(t)
                } else {
                    0.0
                };
                let ba = beta * a * wave.alpha.rate(t);
                let g = (-a * alpha).exp().min(1e300);
                wave_profile(
                    &mut self.u_elem,
                    &mut self.du_elem,
                    exp_elem,
                    g,
                    beta,
                    db,
                    ba,
                );
                // Internal nodes 1..N-1.
                wave_profile(
                    &mut self.u_node[1..n],
                    &mut self.du_node[1..n],
                    &exp_node[1..n],
                    g,
                    beta,
                    db,
                    ba,
                );
            }
            Kind::Custom(act) => {
                for e in 0..n {
                    self.u_elem[e] = act.u(self.s_elem[e], t);
                    self.du_elem[e] = act.du_dt(self.s_elem[e], t);
                }
                for i in 1..n {
                    self.u_node[i] = act.u(self.s_node[i], t);
                    self.du_node[i] = act.du_dt(self.s_node[i], t);
                }
            }
        }
    }
}

/// u = beta f, du/dt = db f + ba f (1 - f) with f = 1 / (1 + e g) on equal-length slices.
#[inline]
fn wave_profile(u: &mut [f64], du: &mut [f64], e: &[f64], g: f64, beta: f64, db: f64, ba: f64) {
    for ((u, du), e) in u.iter_mut().zip(du.iter_mut()).zip(e) {
        let f = 1.0 / (1.0 + e * g);
        *u = beta * f;
        *du = db * f + ba * f * (1.0 - f);
    }
}

/// Drag coefficients of each element with the node-average velocity map folded in.
///
/// The centreline velocity of element e is the node average v_e = (v_e + v_{e+1}) / 2, its
/// material components (v1, v2) = Q(theta_e)^T v_e; the element force
/// F_e = dl0 Q (-c1 |v1| v1, -c2 |v2| v2) (drag-muscle's law at r(s_e)) goes half to each of
/// its two nodes (the transpose of the averaging map, so that the drag power is
/// sum_e F_e . v_e = -3 sum_e D_e dl0 <= 0). With w = v_e + v_{e+1} = 2 v_e, the half force
/// is -(c dl0 / 8) |w_k| w_k per component: that factor is what is stored.
pub fn drag_half_coefficients(drag: &DragParams, rod: &RodParams, n: usize) -> [Vec<f64>; 2] {
    let law = QuadraticDrag {
        water_density: drag.water_density,
        c_tan: drag.c_tan,
        c_per: drag.c_per,
    };
    let dl0 = rod.length / n as f64;
    let mut c1 = Vec::with_capacity(n);
    let mut c2 = Vec::with_capacity(n);
    for e in 0..n {
        let c = law.coefficients(rod.radius((e as f64 + 0.5) * dl0));
        c1.push(c[0] * dl0 / 8.0);
        c2.push(c[1] * dl0 / 8.0);
    }
    [c1, c2]
}

/// Damping coefficients lumped like the masses: element e has translational coefficient
/// c_t(s_e) dl0 [kg/s] split half to each node, and rotational coefficient c_r(s_e) dl0
/// [kg m^2/s]. Returns (node coefficients (N + 1), element coefficients (N)).
///
/// With mass-proportional damping (c_t = nu rho A) the node rates c_i / m_i are then exactly nu.
pub fn damping_lumps(damping: &DampingParams, rod: &RodParams, n: usize) -> (Vec<f64>, Vec<f64>) {
    let law = LinearDamping { params: *damping };
    let dl0 = rod.length / n as f64;
    let mut node = vec![0.0; n + 1];
    let mut elem = vec![0.0; n];
    for e in 0..n {
        let [ct, cr] = law.coefficients(rod, (e as f64 + 0.5) * dl0);
        node[e] += 0.5 * ct * dl0;
        node[e + 1] += 0.5 * ct * dl0;
        elem[e] = cr * dl0;
    }
    (node, elem)
}

/// The exact update of one kick sub-step of length h for every degree of freedom with mass m,
/// damping coefficient c (rate lambda = c/m) and frozen other force F:
///
/// v(h) = E v(0) + P F, E = exp(-lambda h), P = phi1(lambda h) h / m;
/// int_0^h v = Q v(0) + R F, Q = h phi1(lambda h), R = h^2 phi2(lambda h) / m.
///
/// The damping dissipation of the sub-step is then exactly D = F . int v - (T(h) - T(0)).
#[derive(Debug, Clone, PartialEq)]
pub struct KickFactors {
    /// The sub-step h [s] these factors belong to.
    pub h: f64,
    /// E for nodes (N + 1).
    pub node_e: Vec<f64>,
    /// P for nodes [s/kg].
    pub node_p: Vec<f64>,
    /// Q for nodes [s].
    pub node_q: Vec<f64>,
    /// R for nodes [s^2/kg].
    pub node_r: Vec<f64>,
    /// E for elements (N).
    pub elem_e: Vec<f64>,
    /// P for elements [s/(kg m^2)].
    pub elem_p: Vec<f64>,
    /// Q for elements [s].
    pub elem_q: Vec<f64>,
    /// R for elements [s^2/(kg m^2)].
    pub elem_r: Vec<f64>,
}

fn factors(h: f64, mass: &[f64], damp: &[f64]) -> [Vec<f64>; 4] {
    let n = mass.len();
    let mut e = vec![1.0; n];
    let mut p = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut r = vec![0.0; n];
    for i in 0..n {
        if mass[i] > 0.0 {
            let z = damp[i] / mass[i] * h;
            let f1 = phi1(z);
            e[i] = (-z).exp();
            p[i] = f1 * h / mass[i];
            q[i] = h * f1;
            r[i] = h * h * phi2(z) / mass[i];
        }
    }
    [e, p, q, r]
}

impl KickFactors {
    /// Factors for sub-step `h` [s] from node masses/damping and element inertias/damping
    /// (a zero mass marks a clamped degree of freedom: E = 1, P = Q = R = 0).
    pub fn new(
        h: f64,
        node_mass: &[f64],
        node_damp: &[f64],
        elem_inertia: &[f64],
        elem_damp: &[f64],
    ) -> Self {
        let [node_e, node_p, node_q, node_r] = factors(h, node_mass, node_damp);
        let [elem_e, elem_p, elem_q, elem_r] = factors(h, elem_inertia, elem_damp);
        Self {
            h,
            node_e,
            node_p,
            node_q,
            node_r,
            elem_e,
            elem_p,
            elem_q,
            elem_r,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi2_matches_its_long_series_on_both_sides_of_the_switch() {
        // phi2(z) = sum_k (-z)^k / (k + 2)!, summed to 25 terms as the reference.
        let reference = |z: f64| {
            let (mut term, mut sum) = (0.5, 0.0);
            for k in 0..25 {
                sum += term;
                term *= -z / (k as f64 + 3.0);
            }
            sum
        };
        for z in [
            0.0, 1e-3, -1e-3, 0.0999, 0.1001, -0.0999, -0.1001, 0.5, -0.5, 2.0,
        ] {
            assert!((phi2(z) - reference(z)).abs() < 1e-13, "z = {z}");
        }
    }

    #[test]
    fn exact_factors_reproduce_the_linear_ode() {
        // v' = -lambda v + F/m: v(h) and int v against the closed form.
        let (m, c, f, v0, h) = (2.0, 6.0, 1.5, 0.7, 0.3);
        let k = KickFactors::new(h, &[m], &[c], &[m], &[c]);
        let lam = c / m;
        let vinf = f / c;
        let vh = vinf + (v0 - vinf) * (-lam * h).exp();
        let int = vinf * h + (v0 - vinf) * (1.0 - (-lam * h).exp()) / lam;
        assert!((k.node_e[0] * v0 + k.node_p[0] * f - vh).abs() < 1e-14);
        assert!((k.node_q[0] * v0 + k.node_r[0] * f - int).abs() < 1e-14);
    }

    #[test]
    fn mass_proportional_damping_gives_one_rate_on_every_node() {
        let rod = RodParams::paper();
        let nu = 3.0;
        let d = DampingParams::mass_proportional(nu, &rod);
        let n = 10;
        let (node, _) = damping_lumps(&d, &rod, n);
        let dl0 = rod.length / n as f64;
        for i in 1..=n {
            let mut m = 0.0;
            if i > 0 {
                m += 0.5 * rod.rho_a((i as f64 - 0.5) * dl0) * dl0;
            }
            if i < n {
                m += 0.5 * rod.rho_a((i as f64 + 0.5) * dl0) * dl0;
            }
            assert!((node[i] / m - nu).abs() < 1e-12 * nu);
        }
    }
}
