//! Built-in forcings: gravity with buoyancy and a point load on the tip.

use super::{Forcing, Loads, RodView};
use crate::error::FullError;
use serde::{Deserialize, Serialize};

fn finite(field: &'static str, value: f64) -> Result<(), FullError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FullError::BadSetting {
            field,
            value,
            reason: "must be finite",
        })
    }
}

/// Gravity with buoyancy: on every free node the net weight
///
/// F_i = (m_i - rho_w V_i) g = m_i (1 - rho_w / rho) g [N],   V_i = m_i / rho,
///
/// with m_i the lumped node mass, rho the arm's density ([`rod_core::params::RodParams`]),
/// rho_w the density of the surrounding water and g the lab-frame gravitational acceleration.
/// A conservative load: its work is W_ext = -(V_g(t) - V_g(0)) with
/// V_g = -sum_i m_i (1 - rho_w / rho) g . r_i (to the splitting's order), so a neutrally
/// buoyant arm (rho_w = rho) feels nothing. No couple (the weight acts at the node).
///
/// ```
/// use cosserat_full::{forcing::Gravity, FullModelConfig};
/// // Earth's gravity along -y, in sea water (Table I's rho_w).
/// let g = Gravity::new([0.0, -9.81], 1022.0).unwrap();
/// let cfg = FullModelConfig::unfolding().with_t_end(0.01).with_forcing(g);
/// assert!(cfg.validate().is_ok());
/// assert!(Gravity::new([f64::NAN, -9.81], 1022.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gravity {
    /// Gravitational acceleration g in the lab frame [m/s^2], e.g. [0, -9.81].
    pub g: [f64; 2],
    /// Density of the surrounding fluid rho_w [kg/m^3] (0 in air or vacuum; 1022 for Table
    /// I's sea water).
    pub water_density: f64,
}

impl Gravity {
    /// Validated constructor: `g` finite, `water_density` finite and >= 0.
    pub fn new(g: [f64; 2], water_density: f64) -> Result<Self, FullError> {
        let f = Self { g, water_density };
        f.check()?;
        Ok(f)
    }

    fn check(&self) -> Result<(), FullError> {
        finite("gravity.g[0]", self.g[0])?;
        finite("gravity.g[1]", self.g[1])?;
        if !(self.water_density.is_finite() && self.water_density >= 0.0) {
            return Err(FullError::BadSetting {
                field: "gravity.water_density",
                value: self.water_density,
                reason: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

impl Forcing for Gravity {
    /// F_i = m_i (1 - rho_w / rho) g on nodes 1..=N.
    fn apply(&self, _t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>) {
        let w = 1.0 - self.water_density / rod.params.density;
        let (gx, gy) = (w * self.g[0], w * self.g[1]);
        let n = rod.n_elements();
        let m = &rod.node_mass[..=n];
        let (fx, fy) = (&mut loads.fx[..=n], &mut loads.fy[..=n]);
        for i in 1..=n {
            fx[i] += m[i] * gx;
            fy[i] += m[i] * gy;
        }
    }

    fn validate(&self) -> Result<(), FullError> {
        self.check()
    }

    fn name(&self) -> String {
        "gravity".into()
    }
}

/// A point load on the tip node: F_N += `force` [N] (lab frame, constant in time: a dead
/// load). Its work is W_ext = F . (r_N(t) - r_N(0)) to the splitting's order.
///
/// ```
/// use cosserat_full::{forcing::TipLoad, FullModelConfig};
/// let cfg = FullModelConfig::unfolding().with_forcing(TipLoad::new([0.0, -1e-4]).unwrap());
/// assert!(cfg.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TipLoad {
    /// The force on the tip node in the lab frame [N].
    pub force: [f64; 2],
}

impl TipLoad {
    /// Validated constructor: `force` finite.
    pub fn new(force: [f64; 2]) -> Result<Self, FullError> {
        let f = Self { force };
        f.check()?;
        Ok(f)
    }

    fn check(&self) -> Result<(), FullError> {
        finite("tip_load.force[0]", self.force[0])?;
        finite("tip_load.force[1]", self.force[1])
    }
}

impl Forcing for TipLoad {
    fn apply(&self, _t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>) {
        loads.add_force(rod.n_elements(), self.force);
    }

    fn validate(&self) -> Result<(), FullError> {
        self.check()
    }

    fn name(&self) -> String {
        "tip_load".into()
    }
}
