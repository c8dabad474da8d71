//! Quadratic fluid drag (paper Section II-D, after Yekutieli et al. 2005):
//!
//! f = -1/2 rho_w Q [A_tan c_tan |v1| v1 ; A_per c_per |v2| v2], A_tan = 2 pi r, A_per = 2 r,
//!
//! with (v1, v2) the material-frame components of the centreline velocity, r_t = v1 a + v2 b.
//! Its Rayleigh function is D = 1/3 (c1 |v1|^3 + c2 |v2|^3) with c1 = 1/2 rho_w A_tan c_tan,
//! c2 = 1/2 rho_w A_per c_per, and f . r_t = -3 D (n = 3).

use rod_core::frame::Frame;
use rod_core::params::DragParams;
use rod_core::RodError;
use std::f64::consts::PI;

/// Quadratic drag law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticDrag {
    /// Water density rho_w [kg/m^3].
    pub water_density: f64,
    /// Tangential coefficient c_tan [-].
    pub c_tan: f64,
    /// Normal coefficient c_per [-].
    pub c_per: f64,
}

impl QuadraticDrag {
    /// From validated drag parameters.
    pub fn new(p: &DragParams) -> Result<Self, RodError> {
        p.validate()?;
        Ok(Self {
            water_density: p.water_density,
            c_tan: p.c_tan,
            c_per: p.c_per,
        })
    }

    /// (c1, c2) = (1/2 rho_w 2 pi r c_tan, 1/2 rho_w 2 r c_per) [kg/m^2] at radius r [m].
    #[inline]
    pub fn coefficients(&self, radius: f64) -> [f64; 2] {
        [
            0.5 * self.water_density * 2.0 * PI * radius * self.c_tan,
            0.5 * self.water_density * 2.0 * radius * self.c_per,
        ]
    }

    /// Material-frame force density (-c1 |v1| v1, -c2 |v2| v2) [N/m].
    #[inline]
    pub fn material_force(c: [f64; 2], v: [f64; 2]) -> [f64; 2] {
        [-c[0] * v[0].abs() * v[0], -c[1] * v[1].abs() * v[1]]
    }

    /// Lab-frame force density f = Q (-c1 |v1| v1, -c2 |v2| v2) [N/m] for lab velocity `v`
    /// [m/s] in the frame `q` at radius `radius` [m].
    #[inline]
    pub fn force_density(&self, q: &Frame, v: [f64; 2], radius: f64) -> [f64; 2] {
        let m = q.to_material(v);
        q.to_lab(Self::material_force(self.coefficients(radius), m))
    }

    /// Rayleigh density D = 1/3 (c1 |v1|^3 + c2 |v2|^3) [W/m] for material velocity `v`.
    #[inline]
    pub fn rayleigh(c: [f64; 2], v: [f64; 2]) -> f64 {
        (c[0] * v[0].abs().powi(3) + c[1] * v[1].abs().powi(3)) / 3.0
    }
}
