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

/// A linear damping profile: any coefficients c_t(s) on forces [kg/(m s)] and c_r(s) on
/// couples [kg m/s] along the arm, both >= 0. Both models integrate it over their own
/// discretisation (the full rod lumps it like the masses, the ROM weights it by its
/// quadrature); the presets of [`DampingParams`] are instances through [`LinearDamping`],
/// [`FnDamping`] wraps a closure.
pub trait DampingProfile: Send + Sync {
    /// (c_t(s), c_r(s)) at arc length s [m] of the rod `rod`.
    fn coefficients(&self, rod: &RodParams, s: f64) -> [f64; 2];
}

impl DampingProfile for LinearDamping {
    fn coefficients(&self, rod: &RodParams, s: f64) -> [f64; 2] {
        LinearDamping::coefficients(self, rod, s)
    }
}

/// A damping profile given by a closure s [m] -> (c_t [kg/(m s)], c_r [kg m/s]).
///
/// ```
/// use drag_muscle::damping::{DampingLaw, FnDamping};
/// use rod_core::params::RodParams;
/// // Damping that doubles from base to tip.
/// let law = DampingLaw::custom(FnDamping(|s: f64| [0.01 * (1.0 + s / 0.2), 0.01]));
/// assert_eq!(law.coefficients(&RodParams::paper(), 0.2), [0.02, 0.01]);
/// ```
pub struct FnDamping<F>(pub F);

impl<F: Fn(f64) -> [f64; 2] + Send + Sync> DampingProfile for FnDamping<F> {
    fn coefficients(&self, _rod: &RodParams, s: f64) -> [f64; 2] {
        (self.0)(s)
    }
}

/// The damping a model runs with: the power law c0 (r/r_base)^p of [`DampingParams`] (the
/// three presets) or any [`DampingProfile`].
#[derive(Clone)]
pub enum DampingLaw {
    /// c_t = c_t0 (r/r_base)^p_t, c_r = c_r0 (r/r_base)^p_r.
    PowerLaw(DampingParams),
    /// Any profile.
    Custom(std::sync::Arc<dyn DampingProfile>),
}

impl std::fmt::Debug for DampingLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DampingLaw::PowerLaw(p) => f.debug_tuple("DampingLaw::PowerLaw").field(p).finish(),
            DampingLaw::Custom(_) => write!(f, "DampingLaw::Custom(..)"),
        }
    }
}

impl PartialEq for DampingLaw {
    /// Equal power laws; custom profiles only when they are the same object.
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (DampingLaw::PowerLaw(a), DampingLaw::PowerLaw(b)) => a == b,
            (DampingLaw::Custom(a), DampingLaw::Custom(b)) => std::sync::Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl From<DampingParams> for DampingLaw {
    fn from(p: DampingParams) -> Self {
        DampingLaw::PowerLaw(p)
    }
}

impl DampingLaw {
    /// Any user profile.
    pub fn custom(p: impl DampingProfile + 'static) -> Self {
        DampingLaw::Custom(std::sync::Arc::new(p))
    }

    /// The power-law parameters, if this is one.
    pub fn as_power_law(&self) -> Option<&DampingParams> {
        match self {
            DampingLaw::PowerLaw(p) => Some(p),
            DampingLaw::Custom(_) => None,
        }
    }

    /// Validates a power law ([`DampingParams::validate`]); a custom profile is checked where
    /// a model samples it (coefficients finite and >= 0, see [`DampingLaw::sample`]).
    pub fn validate(&self) -> Result<(), RodError> {
        match self {
            DampingLaw::PowerLaw(p) => p.validate(),
            DampingLaw::Custom(_) => Ok(()),
        }
    }

    /// (c_t(s), c_r(s)) at arc length s [m].
    pub fn coefficients(&self, rod: &RodParams, s: f64) -> [f64; 2] {
        match self {
            DampingLaw::PowerLaw(p) => LinearDamping { params: *p }.coefficients(rod, s),
            DampingLaw::Custom(c) => c.coefficients(rod, s),
        }
    }

    /// The coefficients at arc length s [m], checked: an error names `damping.c_t(s)` or
    /// `damping.c_r(s)` when a value is not finite or is negative.
    pub fn sample(&self, rod: &RodParams, s: f64) -> Result<[f64; 2], RodError> {
        let c = self.coefficients(rod, s);
        for (field, v) in [("damping.c_t(s)", c[0]), ("damping.c_r(s)", c[1])] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RodError::BadInput {
                    field,
                    reason: format!("must be finite and >= 0, got {v} at s = {s} m"),
                });
            }
        }
        Ok(c)
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)]
mod profile_tests {
    use super::*;

    #[test]
    fn power_law_and_closure_profiles() {
        let rod = RodParams::paper();
        let p = DampingParams::elastica_octopus();
        let law = DampingLaw::from(p);
        for s in [0.0, 0.05, 0.2] {
            assert_eq!(
                law.coefficients(&rod, s),
                LinearDamping { params: p }.coefficients(&rod, s)
            );
        }
        let bad = DampingLaw::custom(FnDamping(|s: f64| [-s, 0.0]));
        assert!(bad.sample(&rod, 0.0).is_ok());
        let e = bad.sample(&rod, 0.1).unwrap_err().to_string();
        assert!(e.contains("c_t") && e.contains("0.1"), "{e}");
        let nan = DampingLaw::custom(FnDamping(|_s: f64| [0.0, f64::NAN]));
        assert!(nan
            .sample(&rod, 0.1)
            .unwrap_err()
            .to_string()
            .contains("c_r"));
        assert_eq!(law, DampingLaw::from(p));
        assert_ne!(law, bad);
    }
}

/// Serde form of a [`DampingLaw`] field: the [`DampingParams`] table of the power law. A custom
/// profile cannot be written (serialisation fails with a message); use with
/// `#[serde(with = "drag_muscle::damping::serde_law")]`.
pub mod serde_law {
    use super::{DampingLaw, DampingParams};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes the power law's parameters; refuses a custom profile.
    pub fn serialize<S: Serializer>(law: &DampingLaw, ser: S) -> Result<S::Ok, S::Error> {
        match law {
            DampingLaw::PowerLaw(p) => p.serialize(ser),
            DampingLaw::Custom(_) => Err(serde::ser::Error::custom(
                "a custom damping profile cannot be serialised (only the power law can)",
            )),
        }
    }

    /// Reads the power law's parameters.
    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<DampingLaw, D::Error> {
        Ok(DampingLaw::PowerLaw(DampingParams::deserialize(de)?))
    }
}
