//! Linear viscous damping (paper eq. dynamics-full, term -c M^{-1} p; Section III-E):
//!
//! force density -c_t(s) v, couple density -c_r(s) omega, with the coefficient profiles
//! c_t(s) = c_t0 (r(s)/r_base)^p_t and c_r(s) = c_r0 (r(s)/r_base)^p_r; Rayleigh function
//! D = 1/2 c_t |v|^2 + 1/2 c_r omega^2, so f . v + couple . omega = -2 D (n = 2).

use rod_core::params::{DampingParams, RodParams};
use rod_core::RodError;

/// Linear damping law with its coefficient profiles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearDamping {
    /// The parameters (c_t0, p_t, c_r0, p_r).
    pub params: DampingParams,
}

impl LinearDamping {
    /// From validated damping parameters.
    pub fn new(p: &DampingParams) -> Result<Self, RodError> {
        p.validate()?;
        Ok(Self { params: *p })
    }

    /// (c_t(s), c_r(s)) = (c_t0 (r/r_base)^p_t, c_r0 (r/r_base)^p_r) at arc length s [m]:
    /// [kg/(m s)] and [kg m/s].
    #[inline]
    pub fn coefficients(&self, rod: &RodParams, s: f64) -> [f64; 2] {
        let ratio = rod.radius_ratio(s);
        [
            self.params.translational * ratio.powf(self.params.translational_exponent),
            self.params.rotational * ratio.powf(self.params.rotational_exponent),
        ]
    }

    /// Force density -c_t v [N/m].
    #[inline]
    pub fn force(c_t: f64, v: [f64; 2]) -> [f64; 2] {
        [-c_t * v[0], -c_t * v[1]]
    }

    /// Couple density -c_r omega [N m/m].
    #[inline]
    pub fn couple(c_r: f64, omega: f64) -> f64 {
        -c_r * omega
    }

    /// Rayleigh density D = 1/2 c_t |v|^2 + 1/2 c_r omega^2 [W/m].
    #[inline]
    pub fn rayleigh(c_t: f64, c_r: f64, v: [f64; 2], omega: f64) -> f64 {
        0.5 * c_t * (v[0] * v[0] + v[1] * v[1]) + 0.5 * c_r * omega * omega
    }
}
