//! Muscle stiffening (paper Section II-C and Proposition 1).
//!
//! (EA)^eff = EA (1 + zeta1 u), (EI)^eff = EI (1 + zeta2 u); rigidity energy density
//! W^r = 1/2 (zeta1 EA (nu1 - 1)^2 + zeta2 EI kappa^2) u, so that the muscle forces and couples
//! are -dV^r/dq.

use rod_core::params::MuscleParams;
use rod_core::RodError;

/// The rigidity model with factors zeta1, zeta2 >= 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidityModel {
    /// zeta1 [-].
    pub zeta1: f64,
    /// zeta2 [-].
    pub zeta2: f64,
}

impl RigidityModel {
    /// From validated muscle parameters.
    pub fn new(p: &MuscleParams) -> Result<Self, RodError> {
        p.validate()?;
        Ok(Self {
            zeta1: p.zeta1,
            zeta2: p.zeta2,
        })
    }

    /// (EA)^eff = EA (1 + zeta1 u) [N].
    #[inline]
    pub fn ea_eff(&self, ea: f64, u: f64) -> f64 {
        ea * (1.0 + self.zeta1 * u)
    }

    /// (EI)^eff = EI (1 + zeta2 u) [N m^2].
    #[inline]
    pub fn ei_eff(&self, ei: f64, u: f64) -> f64 {
        ei * (1.0 + self.zeta2 * u)
    }

    /// W^r = 1/2 (zeta1 EA (nu1 - 1)^2 + zeta2 EI kappa^2) u [J/m] (eq.
    /// muscle_rigidity_energy).
    #[inline]
    pub fn energy_density(&self, ea: f64, ei: f64, nu1: f64, kappa: f64, u: f64) -> f64 {
        let e = nu1 - 1.0;
        0.5 * (self.zeta1 * ea * e * e + self.zeta2 * ei * kappa * kappa) * u
    }

    /// (dW^r/dnu1, dW^r/dkappa) = (zeta1 EA (nu1 - 1) u, zeta2 EI kappa u).
    #[inline]
    pub fn energy_gradient(&self, ea: f64, ei: f64, nu1: f64, kappa: f64, u: f64) -> [f64; 2] {
        [
            self.zeta1 * ea * (nu1 - 1.0) * u,
            self.zeta2 * ei * kappa * u,
        ]
    }
}
