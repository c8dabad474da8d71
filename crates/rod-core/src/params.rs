//! Parameter structs in SI units, validated once at construction, and the paper's Table I.
//!
//! Every struct is plain serde data (`deny_unknown_fields`, so a misspelled TOML key is an
//! error). Construct through `new` (validating) or deserialize and call `validate`.

use crate::error::{finite, non_negative, positive, RodError};
use serde::{Deserialize, Serialize};

/// Geometry and material of the tapered arm (paper Table I, "Rod model").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodParams {
    /// Undeformed length L0 [m].
    pub length: f64,
    /// Radius at the base, r_base [m].
    pub base_radius: f64,
    /// Radius at the tip, r_tip [m].
    pub tip_radius: f64,
    /// Material density rho [kg/m^3].
    pub density: f64,
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio [-], in (-1, 0.5].
    pub poisson_ratio: f64,
}

impl RodParams {
    /// Validated constructor; see [`RodParams::validate`].
    pub fn new(
        length: f64,
        base_radius: f64,
        tip_radius: f64,
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
    ) -> Result<Self, RodError> {
        let p = Self {
            length,
            base_radius,
            tip_radius,
            density,
            youngs_modulus,
            poisson_ratio,
        };
        p.validate()?;
        Ok(p)
    }

    /// Refuses NaN/inf, non-positive length, radii, density or modulus, and a Poisson ratio
    /// outside (-1, 0.5].
    pub fn validate(&self) -> Result<(), RodError> {
        positive("length", self.length)?;
        positive("base_radius", self.base_radius)?;
        positive("tip_radius", self.tip_radius)?;
        positive("density", self.density)?;
        positive("youngs_modulus", self.youngs_modulus)?;
        finite("poisson_ratio", self.poisson_ratio)?;
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio <= 0.5) {
            return Err(RodError::OutOfRange {
                field: "poisson_ratio",
                value: self.poisson_ratio,
                range: "(-1, 0.5]",
            });
        }
        Ok(())
    }

    /// Table I: L0 = 0.2 m, r_base = 0.01 m, r_tip = 0.001 m, rho = 1042 kg/m^3, E = 10 kPa,
    /// Poisson ratio 0.5 (incompressible, Section IV).
    pub fn paper() -> Self {
        Self {
            length: 0.2,
            base_radius: 0.01,
            tip_radius: 0.001,
            density: 1042.0,
            youngs_modulus: 1.0e4,
            poisson_ratio: 0.5,
        }
    }
}

/// Quadratic fluid drag (paper Section II-D, Table I "Drag model").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragParams {
    /// Water density rho_w [kg/m^3].
    pub water_density: f64,
    /// Tangential drag coefficient c_tan [-].
    pub c_tan: f64,
    /// Normal (perpendicular) drag coefficient c_per [-].
    pub c_per: f64,
}

impl DragParams {
    /// Validated constructor: all values finite and >= 0 (zero switches drag off).
    pub fn new(water_density: f64, c_tan: f64, c_per: f64) -> Result<Self, RodError> {
        let p = Self {
            water_density,
            c_tan,
            c_per,
        };
        p.validate()?;
        Ok(p)
    }

    /// All values finite and >= 0.
    pub fn validate(&self) -> Result<(), RodError> {
        non_negative("water_density", self.water_density)?;
        non_negative("c_tan", self.c_tan)?;
        non_negative("c_per", self.c_per)?;
        Ok(())
    }

    /// Table I: rho_w = 1022 kg/m^3, c_tan = 0.155, c_per = 5.065.
    pub fn paper() -> Self {
        Self {
            water_density: 1022.0,
            c_tan: 0.155,
            c_per: 5.065,
        }
    }

    /// No drag.
    pub fn none() -> Self {
        Self {
            water_density: 0.0,
            c_tan: 0.0,
            c_per: 0.0,
        }
    }
}

/// Linear (viscous) damping coefficient profiles
/// c_t(s) = c_t0 (r(s)/r_base)^p_t on forces and c_r(s) = c_r0 (r(s)/r_base)^p_r on couples.
///
/// Force per unit length -c_t(s) v [N/m], couple per unit length -c_r(s) omega [N m / m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingParams {
    /// c_t0: translational coefficient at the base [kg/(m s)] (Table I: 0.01).
    pub translational: f64,
    /// p_t: exponent of r(s)/r_base in the translational profile [-].
    pub translational_exponent: f64,
    /// c_r0: rotational coefficient at the base [kg m/s] (Table I: 0.01).
    pub rotational: f64,
    /// p_r: exponent of r(s)/r_base in the rotational profile [-].
    pub rotational_exponent: f64,
}

impl DampingParams {
    /// Validated constructor: coefficients finite and >= 0 (0 is valid), exponents finite.
    pub fn new(
        translational: f64,
        translational_exponent: f64,
        rotational: f64,
        rotational_exponent: f64,
    ) -> Result<Self, RodError> {
        let p = Self {
            translational,
            translational_exponent,
            rotational,
            rotational_exponent,
        };
        p.validate()?;
        Ok(p)
    }

    /// Coefficients finite and >= 0, exponents finite.
    pub fn validate(&self) -> Result<(), RodError> {
        non_negative("translational", self.translational)?;
        finite("translational_exponent", self.translational_exponent)?;
        non_negative("rotational", self.rotational)?;
        finite("rotational_exponent", self.rotational_exponent)?;
        Ok(())
    }

    /// Table I read literally: c(s) = 0.01 I for all s, i.e. c_t = c_r = 0.01, p = 0.
    pub fn table_i_literal() -> Self {
        Self {
            translational: 0.01,
            translational_exponent: 0.0,
            rotational: 0.01,
            rotational_exponent: 0.0,
        }
    }

    /// The Elastica octopus-arm convention of the authors' group: 0.01 (r/r_base)^2 on forces,
    /// 0.01 (r/r_base)^4 on couples.
    pub fn elastica_octopus() -> Self {
        Self {
            translational: 0.01,
            translational_exponent: 2.0,
            rotational: 0.01,
            rotational_exponent: 4.0,
        }
    }

    /// PyElastica's mass-proportional `damping_constant` protocol: nu rho A(s) per unit length
    /// on both forces and couples, i.e. c0 = nu rho pi r_base^2 and p = 2.
    pub fn mass_proportional(nu: f64, rod: &RodParams) -> Self {
        let c0 = nu * rod.density * std::f64::consts::PI * rod.base_radius * rod.base_radius;
        Self {
            translational: c0,
            translational_exponent: 2.0,
            rotational: c0,
            rotational_exponent: 2.0,
        }
    }

    /// No damping.
    pub fn none() -> Self {
        Self {
            translational: 0.0,
            translational_exponent: 0.0,
            rotational: 0.0,
            rotational_exponent: 0.0,
        }
    }
}

/// Muscle rigidity factors (paper Section II-C): (EA)^eff = EA (1 + zeta1 u),
/// (EI)^eff = EI (1 + zeta2 u).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleParams {
    /// zeta1: stretch-rigidity factor [-], >= 0.
    pub zeta1: f64,
    /// zeta2: bend-rigidity factor [-], >= 0.
    pub zeta2: f64,
}

impl MuscleParams {
    /// Validated constructor: both finite and >= 0.
    pub fn new(zeta1: f64, zeta2: f64) -> Result<Self, RodError> {
        let p = Self { zeta1, zeta2 };
        p.validate()?;
        Ok(p)
    }

    /// Both finite and >= 0.
    pub fn validate(&self) -> Result<(), RodError> {
        non_negative("zeta1", self.zeta1)?;
        non_negative("zeta2", self.zeta2)?;
        Ok(())
    }

    /// Table I: zeta1 = zeta2 = 15.
    pub fn paper() -> Self {
        Self {
            zeta1: 15.0,
            zeta2: 15.0,
        }
    }
}

/// Numerical settings of Table I.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsParams {
    /// Time step of the full-order model [s] (Table I: 1e-5).
    pub dt_full: f64,
    /// Time step of the reduced-order model [s] (Table I: 1e-3).
    pub dt_rom: f64,
    /// Number of discrete segments N of the full model [-] (Table I: 100).
    pub n_elements: usize,
}

impl NumericsParams {
    /// Validated constructor: positive steps, at least 2 elements.
    pub fn new(dt_full: f64, dt_rom: f64, n_elements: usize) -> Result<Self, RodError> {
        let p = Self {
            dt_full,
            dt_rom,
            n_elements,
        };
        p.validate()?;
        Ok(p)
    }

    /// Positive steps, at least 2 elements.
    pub fn validate(&self) -> Result<(), RodError> {
        positive("dt_full", self.dt_full)?;
        positive("dt_rom", self.dt_rom)?;
        if self.n_elements < 2 {
            return Err(RodError::BadCount {
                field: "n_elements",
                value: self.n_elements,
                reason: "at least 2 elements are needed",
            });
        }
        Ok(())
    }

    /// Table I: dt = 1e-5 s (full), 1e-3 s (reduced), N = 100.
    pub fn paper() -> Self {
        Self {
            dt_full: 1e-5,
            dt_rom: 1e-3,
            n_elements: 100,
        }
    }
}

/// All of Table I together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperParams {
    /// Rod geometry and material.
    pub rod: RodParams,
    /// Fluid drag.
    pub drag: DragParams,
    /// Linear damping.
    pub damping: DampingParams,
    /// Muscle rigidity.
    pub muscle: MuscleParams,
    /// Numerics.
    pub numerics: NumericsParams,
}

impl PaperParams {
    /// The paper's Table I, damping read literally (c = 0.01 for translation and rotation).
    pub fn paper() -> Self {
        Self {
            rod: RodParams::paper(),
            drag: DragParams::paper(),
            damping: DampingParams::table_i_literal(),
            muscle: MuscleParams::paper(),
            numerics: NumericsParams::paper(),
        }
    }

    /// Validates every part.
    pub fn validate(&self) -> Result<(), RodError> {
        self.rod.validate()?;
        self.drag.validate()?;
        self.damping.validate()?;
        self.muscle.validate()?;
        self.numerics.validate()
    }
}
