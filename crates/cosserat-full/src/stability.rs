//! The stable time step of position Verlet on the discrete rod, and the `auto` step that lands
//! every output sample on its grid.
//!
//! Position Verlet on a linear undamped system q'' = -M^-1 K q is stable when h omega_max < 2,
//! omega_max^2 the largest eigenvalue of M^-1 K. The rod's damping does not enter: the kick
//! integrates it exactly (v <- exp(-lambda h) v + ..., see [`crate::forcing::KickFactors`]),
//! which only shrinks the amplification of every mode. So the estimate is
//!
//! h_stable = 2 / omega_bound,   omega_bound^2 >= omega_max^2,
//!
//! with omega_bound^2 the Gershgorin bound of the symmetric form M^-1/2 K M^-1/2 (the largest
//! row sum of absolute values; unit-consistent, unlike the rows of M^-1 K), K the Hessian of the
//! discrete potential about the unstrained straight rod, with the muscles fully stiffened
//! (EA_e (1 + zeta1 u), EI_i (1 + zeta2 u) at u = 1 wherever an activation law is set; u = 0
//! for a passive rod, whose rigidities never stiffen). There the axial motion decouples from
//! the transverse-rotation (Timoshenko) motion, and with k_e = EA_e'/dl0, g_e = GA_e/dl0,
//! b_i = EI_i'/dl0, node masses m_i and element inertias J_e, the rows are
//!
//! - axial, node i:       (k_{i-1} + k_i)/m_i + k_{i-1}/sqrt(m_i m_{i-1}) + k_i/sqrt(m_i m_{i+1});
//! - transverse, node i:  (g_{i-1} + g_i)/m_i + g_{i-1}/sqrt(m_i m_{i-1}) + g_i/sqrt(m_i m_{i+1})
//!   + GA_{i-1}/sqrt(m_i J_{i-1}) + GA_i/sqrt(m_i J_i);
//! - rotation, element e: (GA_e dl0 + b_e + b_{e+1})/J_e + GA_e/sqrt(J_e m_e)
//!   + GA_e/sqrt(J_e m_{e+1}) + b_e/sqrt(J_e J_{e-1}) + b_{e+1}/sqrt(J_e J_{e+1}),
//!
//! over the free degrees of freedom (node 0 and element 0 are clamped: their terms drop; the free
//! tip has no element N). The GA terms are the shear-rotation coupling: at the thin tip
//! (r_tip = 1 mm) the rotation row's shear part 4 G / (rho r^2) = 1.6e7 1/s^2 is larger than
//! the passive bending part 4 E / (rho dl0^2) = 9.6e6 1/s^2, so it sets the passive rod's bound,
//! while the stiffened stretch and bending rows, 4 E (1 + zeta) / (rho dl0^2), set the active one.
//! On the paper's arm (N = 100) this gives 2 / omega_bound = 3.62e-4 s passive and 1.51e-4 s
//! stiffened; a uniform chain's largest frequency is exactly 2 sqrt(k/m), so the axial part of
//! the bound is nearly tight. Measured limits (bisection, whole horizons, no divergence):
//! unfolding 6.45e-4 s, bend propagation 2.21e-4 s, experiment case 1 3.23e-4 s, case 2
//! (beta = 1) 1.61e-4 s; without damping 4.01e-4 s and 1.64e-4 s (`--example stable_dt`).
//!
//! Not in the estimate: the quadratic drag (explicit in the kick, a rate
//! 2 c2 dl0 |v| / m_i ~ 3000 |v| 1/s per m/s of tip speed at the tip, which does not limit the
//! paper's runs at these steps) and the geometric stiffness of strained, bent states (O(strain)
//! shifts of the frequencies), which [`AUTO_SAFETY`] covers when the rotations are damped.
//! Without rotational damping they are not covered: a strongly activated arm then diverges
//! well below the estimate, so `auto` uses [`AUTO_SAFETY_UNDAMPED_ROTATION`] for a rod whose
//! smallest rotational damping rate is below [`DAMPED_ROTATION_RATE`]
//! ([`RodCoefficients::auto_safety`]). PEFRL has a different stability
//! interval and, with a strong damping, backward kicks that grow: the estimate is for position
//! Verlet only.

use crate::rod::RodCoefficients;

/// Safety factor of the `auto` time step: dt <= AUTO_SAFETY x the stable-step estimate. 0.9:
/// the estimate bounds the frequencies of the rod linearised about its unstrained state, and
/// the strained states of a run lower the limit (without damping the bend-propagation arm
/// diverges above 1.64e-4 s, 1.08 x the estimate, where the linear bound for its u <= 0.5 is
/// 2.2e-4 s); the margin keeps every built-in scenario at least 20 % below its measured limit
/// (docs/full-model.md section 4).
pub const AUTO_SAFETY: f64 = 0.9;

/// Safety factor of the `auto` time step for a rod whose rotations are undamped or nearly so
/// (smallest rotational damping rate below [`DAMPED_ROTATION_RATE`]). The linear estimate does
/// not bound such a rod: with c_t = c_r = 0 the bend-propagation arm at beta = 0.8-1 diverges
/// at 1.25e-4 s (0.83 x the estimate) in 8 of 16 activation variants whose 1e-5 s run
/// completes, at 1e-3/12 s (0.55 x) in 2, and at 1e-3/14 s (0.47 x) in none (strain growth
/// of the thin tip's undamped shear-rotation modes once the front reaches it; see
/// docs/full-model.md section 4). 0.4 gives 1e-3/17 s there, 18 % below the smallest step that
/// failed nowhere.
pub const AUTO_SAFETY_UNDAMPED_ROTATION: f64 = 0.4;

/// Smallest rotational damping rate c_r,e / J_e [1/s] over the free elements for which `auto`
/// uses [`AUTO_SAFETY`]; below it, [`AUTO_SAFETY_UNDAMPED_ROTATION`]. Every damping preset of
/// the paper's arm has 1.22e3 1/s (Table I literal and mass-proportional at the base,
/// elastica-octopus everywhere); a custom c_r(s) = c0 (r/r_base)^4 with rate 122 1/s kept
/// `auto` stable on 18 of 18 variants and one with 12 1/s failed 1 (docs/full-model.md).
pub const DAMPED_ROTATION_RATE: f64 = 500.0;

impl RodCoefficients {
    /// Upper bound omega_bound [rad/s] on the angular frequencies of the undamped rod linearised
    /// about its unstrained straight state, with the activation `u_max` in [0, 1] everywhere
    /// (rigidities EA (1 + zeta1 u_max), EI (1 + zeta2 u_max)): the Gershgorin bound of
    /// M^-1/2 K M^-1/2 (see the [module docs](self)).
    pub fn frequency_bound(&self, u_max: f64) -> f64 {
        let n = self.n;
        let dl0 = self.dl0;
        let u = u_max.clamp(0.0, 1.0);
        let m = &self.node_mass;
        let j = &self.elem_inertia;
        let k = |e: usize| (self.ea[e] + self.zeta1_ea[e] * u) / dl0;
        let g = |e: usize| self.ga[e] / dl0;
        // Bending stiffness at node i (EI_0 = EI_N = 0).
        let b = |i: usize| (self.ei[i] + self.zeta2_ei[i] * u) / dl0;
        let c = |a: f64, b: f64| 1.0 / (a * b).sqrt();
        let mut lam = 0.0f64;
        for i in 1..=n {
            // Element i - 1 is always there; element i only below the tip.
            let (left, right) = (i - 1, i < n);
            let mut axial = k(left) / m[i];
            let mut trans = g(left) / m[i];
            if left >= 1 {
                axial += k(left) * c(m[i], m[i - 1]);
                trans += g(left) * c(m[i], m[i - 1]) + self.ga[left] * c(m[i], j[left]);
            }
            if right {
                axial += k(i) / m[i] + k(i) * c(m[i], m[i + 1]);
                trans += g(i) / m[i] + g(i) * c(m[i], m[i + 1]) + self.ga[i] * c(m[i], j[i]);
            }
            lam = lam.max(axial).max(trans);
        }
        for e in 1..n {
            let mut rot = (self.ga[e] * dl0 + b(e) + b(e + 1)) / j[e]
                + self.ga[e] * (c(j[e], m[e]) + c(j[e], m[e + 1]));
            if e >= 2 {
                rot += b(e) * c(j[e], j[e - 1]);
            }
            if e + 1 < n {
                rot += b(e + 1) * c(j[e], j[e + 1]);
            }
            lam = lam.max(rot);
        }
        lam.sqrt()
    }

    /// 2 / [`RodCoefficients::frequency_bound`] [s]: the largest step of position Verlet that is
    /// stable for every linearised mode with the activation `u_max`.
    pub fn stable_dt(&self, u_max: f64) -> f64 {
        2.0 / self.frequency_bound(u_max)
    }

    /// The safety factor of the `auto` step for this rod: [`AUTO_SAFETY`] when every free
    /// element's rotational damping rate reaches [`DAMPED_ROTATION_RATE`], else
    /// [`AUTO_SAFETY_UNDAMPED_ROTATION`].
    pub fn auto_safety(&self) -> f64 {
        if self.min_rotational_damping_rate() >= DAMPED_ROTATION_RATE {
            AUTO_SAFETY
        } else {
            AUTO_SAFETY_UNDAMPED_ROTATION
        }
    }
}

/// The `auto` time step [s]: output_interval / ceil(output_interval / (safety x stable_dt)),
/// the largest step <= safety x stable_dt that divides the output interval, so that every
/// output sample lands on a step (to round-off). `stable_dt`, `output_interval` and `safety`
/// are positive and finite (validated by the callers).
///
/// ```
/// // 1 ms samples, stable step 1.61e-4 s, safety 0.9: 7 steps per sample.
/// let dt = cosserat_full::stability::grid_dt(1.61e-4, 1e-3, 0.9);
/// assert_eq!(dt, 1e-3 / 7.0);
/// ```
pub fn grid_dt(stable_dt: f64, output_interval: f64, safety: f64) -> f64 {
    let per_sample = (output_interval / (safety * stable_dt)).ceil().max(1.0);
    output_interval / per_sample
}
