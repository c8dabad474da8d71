//! Tapered-arm geometry and section rigidities as functions of the arc length s [m].
//!
//! r(s) = r_tip s/L0 + r_base (1 - s/L0), A = pi r^2, I = A^2 / (4 pi) (paper Section IV), and
//! the linear-elastic energy density W^e = 1/2 (EA (nu1 - 1)^2 + GA nu2^2 + EI kappa^2)
//! (Section II-B).

use crate::params::RodParams;
use std::f64::consts::PI;

impl RodParams {
    /// Radius r(s) = r_tip s/L0 + r_base (1 - s/L0) [m].
    #[inline]
    pub fn radius(&self, s: f64) -> f64 {
        let x = s / self.length;
        self.tip_radius * x + self.base_radius * (1.0 - x)
    }

    /// Cross-section area A(s) = pi r^2 [m^2].
    #[inline]
    pub fn area(&self, s: f64) -> f64 {
        let r = self.radius(s);
        PI * r * r
    }

    /// Second moment of area I(s) = A^2 / (4 pi) [m^4].
    #[inline]
    pub fn second_moment(&self, s: f64) -> f64 {
        let a = self.area(s);
        a * a / (4.0 * PI)
    }

    /// Mass per unit length rho A(s) [kg/m].
    #[inline]
    pub fn rho_a(&self, s: f64) -> f64 {
        self.density * self.area(s)
    }

    /// Rotational inertia per unit length rho I(s) [kg m].
    #[inline]
    pub fn rho_i(&self, s: f64) -> f64 {
        self.density * self.second_moment(s)
    }

    /// Shear modulus as the paper writes it (after Gazzola et al. 2018),
    /// G = (4/3) E / (2 (1 + Poisson)) [Pa]; the 4/3 is the shear correction factor of a circular
    /// section folded into G.
    #[inline]
    pub fn shear_modulus(&self) -> f64 {
        (4.0 / 3.0) * self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Axial rigidity EA(s) [N].
    #[inline]
    pub fn ea(&self, s: f64) -> f64 {
        self.youngs_modulus * self.area(s)
    }

    /// Shear rigidity GA(s) [N].
    #[inline]
    pub fn ga(&self, s: f64) -> f64 {
        self.shear_modulus() * self.area(s)
    }

    /// Bending rigidity EI(s) [N m^2].
    #[inline]
    pub fn ei(&self, s: f64) -> f64 {
        self.youngs_modulus * self.second_moment(s)
    }

    /// Elastic stored-energy density of the linear-elastic rod (paper Section II-B),
    /// W^e(s; nu1, nu2, kappa) = 1/2 (EA (nu1 - 1)^2 + GA nu2^2 + EI kappa^2) [J/m], at arc length
    /// s [m] with stretch nu1 [-], shear nu2 [-] and curvature kappa [1/m].
    #[inline]
    pub fn elastic_energy_density(&self, s: f64, nu1: f64, nu2: f64, kappa: f64) -> f64 {
        let e = nu1 - 1.0;
        0.5 * (self.ea(s) * e * e + self.ga(s) * nu2 * nu2 + self.ei(s) * kappa * kappa)
    }

    /// The strain gradient of [`RodParams::elastic_energy_density`]: internal force and couple
    /// in the material frame, (n1, n2, m) = (EA (nu1 - 1), GA nu2, EI kappa) [N, N, N m].
    #[inline]
    pub fn elastic_stress(&self, s: f64, nu1: f64, nu2: f64, kappa: f64) -> [f64; 3] {
        [
            self.ea(s) * (nu1 - 1.0),
            self.ga(s) * nu2,
            self.ei(s) * kappa,
        ]
    }

    /// Radius ratio r(s)/r_base [-], the base of the damping profiles.
    #[inline]
    pub fn radius_ratio(&self, s: f64) -> f64 {
        self.radius(s) / self.base_radius
    }
}
