//! Linear damping on the discrete rod: any [`DampingLaw`] lumped like the masses, and the
//! exact update of each kick sub-step with the damping integrated in closed form.

use crate::error::FullError;
use drag_muscle::DampingLaw;
use rod_core::integrate::phi1;
use rod_core::params::RodParams;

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

/// Damping coefficients lumped like the masses: element e has translational coefficient
/// c_t(s_e) dl0 [kg/s] split half to each node, and rotational coefficient c_r(s_e) dl0
/// [kg m^2/s]. Returns (node coefficients (N + 1), element coefficients (N)).
///
/// With mass-proportional damping (c_t = nu rho A) the node rates c_i / m_i are then exactly nu.
/// The profile is sampled through [`DampingLaw::sample`], so a custom profile that returns a
/// negative or non-finite coefficient is refused with an error naming `damping.c_t(s)` or
/// `damping.c_r(s)`, the value and the arc length.
pub fn damping_lumps(
    damping: &DampingLaw,
    rod: &RodParams,
    n: usize,
) -> Result<(Vec<f64>, Vec<f64>), FullError> {
    let dl0 = rod.length / n as f64;
    let mut node = vec![0.0; n + 1];
    let mut elem = vec![0.0; n];
    for e in 0..n {
        let [ct, cr] = damping.sample(rod, (e as f64 + 0.5) * dl0)?;
        node[e] += 0.5 * ct * dl0;
        node[e + 1] += 0.5 * ct * dl0;
        elem[e] = cr * dl0;
    }
    Ok((node, elem))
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
    use rod_core::params::DampingParams;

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
        let (node, _) = damping_lumps(&d.into(), &rod, n).unwrap();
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
