//! The scenario schema: every parameter of a run (paper Table I, Sections IV-V) as one plain
//! serde struct, with its validation.
//!
//! A [`Scenario`] is what `bendprop scenario show NAME` prints and `--config FILE.toml` reads
//! (see [`crate::toml_io`]); the model configurations are derived from it by
//! [`Scenario::rom_config`] and [`Scenario::full_config`].

use crate::error::{Result, ScenarioError};
use drag_muscle::StiffeningWave;
use rod_core::params::{DampingParams, DragParams, MuscleParams, RodParams};
use serde::{Deserialize, Serialize};

/// A complete run description (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Scenario name (used in default output folders and summary.json).
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Simulated horizon [s].
    pub t_end: f64,
    /// Interval between output samples of states.csv [s] (default 1 ms).
    #[serde(default = "default_output_interval")]
    pub output_interval: f64,
    /// Times of the curvature/shape snapshots [s], increasing, within [0, t_end].
    pub snapshot_times: Vec<f64>,
    /// Rod geometry and material (Table I "Rod model").
    pub rod: RodParams,
    /// Fluid drag (Table I "Drag model").
    pub drag: DragParams,
    /// Linear damping (Table I c(s)), by preset or explicit coefficients.
    pub damping: DampingSpec,
    /// Muscle rigidity factors (Table I "Muscle model").
    pub muscle: MuscleParams,
    /// Numerics of both models.
    pub numerics: Numerics,
    /// Initial curvature phi(s; mu0, eps0) with gain k and base angle theta0.
    pub initial: Initial,
    /// The stiffening wave; absent for a passive run (u = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation: Option<StiffeningWave>,
}

pub(crate) fn default_output_interval() -> f64 {
    1e-3
}

/// Damping presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DampingPreset {
    /// Table I read literally: 0.01 on forces and couples, uniform along the arm.
    TableILiteral,
    /// 0.01 (r/r_base)^2 on forces, 0.01 (r/r_base)^4 on couples.
    ElasticaOctopus,
    /// PyElastica's nu rho A per length on both (needs `nu` [1/s]).
    MassProportional,
    /// Explicit coefficients (needs all four).
    Custom,
}

impl DampingPreset {
    /// The TOML id, e.g. `table-i-literal`.
    pub fn id(self) -> &'static str {
        match self {
            DampingPreset::TableILiteral => "table-i-literal",
            DampingPreset::ElasticaOctopus => "elastica-octopus",
            DampingPreset::MassProportional => "mass-proportional",
            DampingPreset::Custom => "custom",
        }
    }
}

/// The `[damping]` table: a preset, or `preset = "custom"` with explicit coefficients.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// Which law.
    pub preset: DampingPreset,
    /// nu [1/s] of the mass-proportional preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nu: Option<f64>,
    /// c_t0 [kg/(m s)] (custom only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translational: Option<f64>,
    /// p_t [-] (custom only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translational_exponent: Option<f64>,
    /// c_r0 [kg m/s] (custom only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational: Option<f64>,
    /// p_r [-] (custom only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_exponent: Option<f64>,
}

impl DampingSpec {
    /// A preset without parameters (`table-i-literal`, `elastica-octopus`).
    pub fn preset(preset: DampingPreset) -> Self {
        Self {
            preset,
            nu: None,
            translational: None,
            translational_exponent: None,
            rotational: None,
            rotational_exponent: None,
        }
    }

    /// The Table I literal preset.
    pub fn table_i_literal() -> Self {
        Self::preset(DampingPreset::TableILiteral)
    }

    /// Resolves the preset into coefficients; the error names the offending key of `[damping]`.
    pub fn resolve(&self, rod: &RodParams) -> Result<DampingParams> {
        let err = |k: &str, m: String| ScenarioError::field(format!("damping.{k}"), m);
        let explicit = [
            ("translational", self.translational),
            ("translational_exponent", self.translational_exponent),
            ("rotational", self.rotational),
            ("rotational_exponent", self.rotational_exponent),
        ];
        let forbid_explicit = |why: &str| -> Result<()> {
            for (k, v) in explicit {
                if v.is_some() {
                    return Err(err(
                        k,
                        format!("explicit coefficients need preset = \"custom\" ({why})"),
                    ));
                }
            }
            Ok(())
        };
        let forbid_nu = || -> Result<()> {
            if self.nu.is_some() {
                return Err(err(
                    "nu",
                    "`nu` belongs to preset = \"mass-proportional\"".into(),
                ));
            }
            Ok(())
        };
        let p = match self.preset {
            DampingPreset::TableILiteral => {
                forbid_explicit(self.preset.id())?;
                forbid_nu()?;
                DampingParams::table_i_literal()
            }
            DampingPreset::ElasticaOctopus => {
                forbid_explicit(self.preset.id())?;
                forbid_nu()?;
                DampingParams::elastica_octopus()
            }
            DampingPreset::MassProportional => {
                forbid_explicit("mass-proportional")?;
                let nu = self.nu.ok_or_else(|| {
                    err(
                        "nu",
                        "preset = \"mass-proportional\" needs `nu` [1/s]".into(),
                    )
                })?;
                if !(nu.is_finite() && nu >= 0.0) {
                    return Err(err("nu", format!("must be finite and >= 0, got {nu}")));
                }
                DampingParams::mass_proportional(nu, rod)
            }
            DampingPreset::Custom => {
                forbid_nu()?;
                let mut v = [0.0; 4];
                for (i, (k, x)) in explicit.iter().enumerate() {
                    v[i] = x.ok_or_else(|| err(k, format!("preset = \"custom\" needs `{k}`")))?;
                }
                DampingParams {
                    translational: v[0],
                    translational_exponent: v[1],
                    rotational: v[2],
                    rotational_exponent: v[3],
                }
            }
        };
        p.validate().map_err(|e| {
            err(
                crate::schema::rod_field(&e).unwrap_or("preset"),
                e.to_string(),
            )
        })?;
        Ok(p)
    }
}

/// The reduced-order model's integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RomIntegrator {
    /// Adaptive Dormand-Prince 5(4) with dense output (default).
    Dopri5,
    /// Fixed-step classical Runge-Kutta at `dt_rom` (Table I).
    Rk4,
}

impl RomIntegrator {
    /// The stepper id (interface.md).
    pub fn id(self) -> &'static str {
        match self {
            RomIntegrator::Dopri5 => "dopri5",
            RomIntegrator::Rk4 => "rk4",
        }
    }
}

/// The full model's splitting scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FullStepper {
    /// Position Verlet (second order).
    PositionVerlet,
    /// PEFRL (fourth order).
    Pefrl,
}

impl FullStepper {
    /// The stepper id (interface.md).
    pub fn id(self) -> &'static str {
        match self {
            FullStepper::PositionVerlet => "position-verlet",
            FullStepper::Pefrl => "pefrl",
        }
    }
}

/// `[numerics]`: discretisation and integrators of both models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Number of elements N of the full rod (Table I: 100).
    pub n_elements: usize,
    /// Time step of the full model: a number [s] (Table I: 1e-5) or `"auto"` (see
    /// [`TimeStep::Auto`]; position Verlet only).
    pub dt_full: TimeStep,
    /// Splitting scheme of the full model.
    pub full_stepper: FullStepper,
    /// Integrator of the ROM.
    pub rom_integrator: RomIntegrator,
    /// Fixed step of the ROM's RK4 [s] (Table I: 1e-3).
    pub dt_rom: f64,
    /// Relative tolerance of dopri5 [-].
    pub rtol: f64,
    /// Absolute tolerance of dopri5, as a fraction of each state component's size.
    pub atol: f64,
    /// ROM stop threshold on det M(q) (paper: 1e-16).
    pub det_threshold: f64,
    /// Panels of the ROM's composite Gauss-Legendre rule on [0, L0].
    pub rom_panels: usize,
    /// Gauss-Legendre nodes per panel of the ROM's rule.
    pub rom_order: usize,
}

/// The full model's time step `numerics.dt_full`: a number [s] or the string `"auto"`.
///
/// In TOML: `dt_full = 1e-5` or `dt_full = "auto"`. Auto is the largest step that divides the
/// output interval and stays below [`cosserat_full::stability::AUTO_SAFETY`] (0.9) times the
/// rod's stable-step estimate [`cosserat_full::FullRod::stable_dt`]:
///
/// dt = output_interval / ceil(output_interval / (0.9 stable_dt)),
///
/// so every output sample lands on a step ([`cosserat_full::stability::grid_dt`]). On the paper's
/// arm with 1 ms samples: 1e-3/8 s with an activation, 1e-3/4 s for the passive unfolding. The
/// resolved step is the `dt` of a full run's summary.json.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// A fixed step [s], finite and > 0.
    Value(f64),
    /// The stable step on the output grid (position Verlet only).
    Auto,
}

impl TimeStep {
    /// The fixed value [s], or None for `auto`.
    pub fn value(self) -> Option<f64> {
        match self {
            TimeStep::Value(v) => Some(v),
            TimeStep::Auto => None,
        }
    }
}

impl From<f64> for TimeStep {
    fn from(v: f64) -> Self {
        TimeStep::Value(v)
    }
}

impl Serialize for TimeStep {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            TimeStep::Value(v) => ser.serialize_f64(*v),
            TimeStep::Auto => ser.serialize_str("auto"),
        }
    }
}

impl<'de> Deserialize<'de> for TimeStep {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TimeStep;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a time step in seconds or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<TimeStep, E> {
                Ok(TimeStep::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<TimeStep, E> {
                Ok(TimeStep::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<TimeStep, E> {
                Ok(TimeStep::Value(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<TimeStep, E> {
                if v == "auto" {
                    Ok(TimeStep::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        de.deserialize_any(V)
    }
}

/// `[initial]`: the initial curvature phi(s; mu0, eps0) = k eps0 / (1 + (eps0 (s - mu0))^2),
/// zero velocity, base angle theta0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Gain k of the ansatz [-].
    pub k: f64,
    /// Bend centre mu(0) [m].
    pub mu0: f64,
    /// Bend sharpness eps(0) [1/m].
    pub eps0: f64,
    /// Clamped base angle theta0 [rad].
    pub theta0: f64,
}

/// Field name carried by a rod-core validation error, if any.
pub fn rod_field(e: &rod_core::RodError) -> Option<&'static str> {
    use rod_core::RodError as E;
    match e {
        E::NotFinite { field, .. }
        | E::NotPositive { field, .. }
        | E::Negative { field, .. }
        | E::OutOfRange { field, .. }
        | E::BadCount { field, .. }
        | E::BadInput { field, .. } => Some(field),
        _ => None,
    }
}

/// Field name carried by a drag-muscle validation error, if any.
pub fn law_field(e: &drag_muscle::LawError) -> Option<&'static str> {
    match e {
        drag_muscle::LawError::Param(r) => rod_field(r),
        drag_muscle::LawError::BadTable { field, .. } => Some(field),
        _ => None,
    }
}

impl Scenario {
    /// Checks every value; the error names the TOML key (`table.key`) and says why.
    pub fn validate(&self) -> Result<()> {
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::field(
                    key,
                    format!("must be finite and > 0, got {v}"),
                ))
            }
        };
        pos("t_end", self.t_end)?;
        pos("output_interval", self.output_interval)?;
        for (i, w) in self.snapshot_times.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0 && *w <= self.t_end * (1.0 + 1e-12)) {
                return Err(ScenarioError::field(
                    "snapshot_times",
                    format!("entry {i} = {w} is not within [0, t_end = {}]", self.t_end),
                ));
            }
        }
        for (i, w) in self.snapshot_times.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(ScenarioError::field(
                    "snapshot_times",
                    format!(
                        "times must increase: entry {} = {} then entry {} = {}",
                        i,
                        w[0],
                        i + 1,
                        w[1]
                    ),
                ));
            }
        }
        let in_table = |table: &str, e: &rod_core::RodError| {
            ScenarioError::field(
                format!("{table}.{}", rod_field(e).unwrap_or(table)),
                e.to_string(),
            )
        };
        self.rod.validate().map_err(|e| in_table("rod", &e))?;
        self.drag.validate().map_err(|e| in_table("drag", &e))?;
        self.damping.resolve(&self.rod)?;
        self.muscle.validate().map_err(|e| in_table("muscle", &e))?;
        let n = &self.numerics;
        if n.n_elements < 2 {
            return Err(ScenarioError::field(
                "numerics.n_elements",
                format!("need at least 2 elements, got {}", n.n_elements),
            ));
        }
        match n.dt_full {
            TimeStep::Value(dt) => pos("numerics.dt_full", dt)?,
            TimeStep::Auto if n.full_stepper != FullStepper::PositionVerlet => {
                return Err(ScenarioError::field(
                    "numerics.dt_full",
                    format!(
                        "\"auto\" is the stable step of position Verlet; give a number for `{}`",
                        n.full_stepper.id()
                    ),
                ))
            }
            TimeStep::Auto => {}
        }
        pos("numerics.dt_rom", n.dt_rom)?;
        pos("numerics.rtol", n.rtol)?;
        pos("numerics.atol", n.atol)?;
        pos("numerics.det_threshold", n.det_threshold)?;
        if n.rom_panels == 0 {
            return Err(ScenarioError::field(
                "numerics.rom_panels",
                "must be at least 1",
            ));
        }
        if n.rom_order == 0 {
            return Err(ScenarioError::field(
                "numerics.rom_order",
                "must be at least 1",
            ));
        }
        let i = &self.initial;
        pos("initial.k", i.k)?;
        if !i.mu0.is_finite() {
            return Err(ScenarioError::field(
                "initial.mu0",
                format!("must be finite, got {}", i.mu0),
            ));
        }
        if !(i.eps0.is_finite() && i.eps0 > 0.0) {
            return Err(ScenarioError::field(
                "initial.eps0",
                format!("eps must be finite and > 0, got {}", i.eps0),
            ));
        }
        if !i.theta0.is_finite() {
            return Err(ScenarioError::field(
                "initial.theta0",
                format!("must be finite, got {}", i.theta0),
            ));
        }
        if let Some(w) = &self.activation {
            w.validate().map_err(|e| {
                ScenarioError::field(
                    format!("activation.{}", law_field(&e).unwrap_or("activation")),
                    e.to_string(),
                )
            })?;
        }
        Ok(())
    }

    /// The damping coefficients (the error names the `[damping]` key).
    pub fn damping_params(&self) -> Result<DampingParams> {
        self.damping.resolve(&self.rod)
    }

    /// alpha(t) [m] of the activation, if any.
    pub fn alpha(&self, t: f64) -> Option<f64> {
        self.activation.as_ref().map(|w| w.alpha.eval(t))
    }

    /// The paper's curvature ansatz with this scenario's gain k (validated).
    pub fn ansatz(&self) -> Result<rod_core::ansatz::Lorentzian> {
        rod_core::ansatz::Lorentzian::new(self.initial.k)
            .map_err(|e| ScenarioError::field("initial.k", e.to_string()))
    }

    /// Replaces the horizon by `t` [s] (finite, > 0): snapshot times beyond it are dropped and
    /// t is added as the last snapshot.
    pub fn set_t_end(&mut self, t: f64) -> Result<()> {
        if !(t.is_finite() && t > 0.0) {
            return Err(ScenarioError::field(
                "t_end",
                format!("horizon must be finite and > 0 s, got {t}"),
            ));
        }
        self.t_end = t;
        self.snapshot_times.retain(|&x| x <= t * (1.0 + 1e-12));
        if self.snapshot_times.last().is_some_and(|&x| x < t) {
            self.snapshot_times.push(t);
        }
        Ok(())
    }
}

#[cfg(test)]
// Exact comparisons are intended here (parsed values are exact).
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;

    #[test]
    fn dt_full_reads_a_number_or_auto_and_prints_back() {
        let sc = Scenario::builtin("bend-propagation").unwrap();
        let text = sc.to_toml();
        assert!(
            text.contains("\ndt_full = 1e-5  # full-model time step [s] or \"auto\"\n"),
            "{text}"
        );
        let auto = text.replace("dt_full = 1e-5", "dt_full = \"auto\"");
        let back = Scenario::from_toml(&auto).unwrap();
        assert_eq!(back.numerics.dt_full, TimeStep::Auto);
        assert!(back.to_toml().contains("\ndt_full = \"auto\"  #"));
        assert_eq!(Scenario::from_toml(&back.to_toml()).unwrap(), back);
        // An integer is a number of seconds.
        let one = text.replace("dt_full = 1e-5", "dt_full = 1");
        assert_eq!(
            Scenario::from_toml(&one).unwrap().numerics.dt_full,
            TimeStep::Value(1.0)
        );
    }

    #[test]
    fn bad_dt_full_values_name_the_line_and_the_field() {
        let text = Scenario::builtin("unfolding").unwrap().to_toml();
        let line = text.lines().position(|l| l.starts_with("dt_full")).unwrap() + 1;
        for (bad, want) in [
            ("dt_full = \"fast\"", "auto"),
            ("dt_full = -1e-5", "> 0"),
            ("dt_full = nan", "> 0"),
            ("dt_full = true", "auto"),
        ] {
            let e = Scenario::from_toml(&text.replace("dt_full = 1e-5", bad)).unwrap_err();
            let ScenarioError::Input {
                line: l,
                field,
                msg,
                ..
            } = &e
            else {
                panic!("{e}");
            };
            assert_eq!(field.as_deref(), Some("numerics.dt_full"), "{bad}: {e}");
            assert_eq!(*l, Some(line), "{bad}: {e}");
            assert!(msg.contains(want), "{bad}: {msg}");
        }
        // Auto is position Verlet's stable step.
        let pefrl = text
            .replace("dt_full = 1e-5", "dt_full = \"auto\"")
            .replace(
                "full_stepper = \"position-verlet\"",
                "full_stepper = \"pefrl\"",
            );
        let e = Scenario::from_toml(&pefrl).unwrap_err().to_string();
        assert!(e.contains("numerics.dt_full") && e.contains("pefrl"), "{e}");
    }
}
