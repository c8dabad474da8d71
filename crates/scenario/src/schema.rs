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
    /// Adaptive Dormand-Prince 8(5,3) with dense output, at `rtol`/`atol` like dopri5.
    Dop853,
    /// Fixed-step classical Runge-Kutta at `dt_rom` (Table I).
    Rk4,
}

impl RomIntegrator {
    /// The stepper id (interface.md).
    pub fn id(self) -> &'static str {
        match self {
            RomIntegrator::Dopri5 => "dopri5",
            RomIntegrator::Dop853 => "dop853",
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
/// output interval and stays below a safety factor times the rod's stable-step estimate
/// [`cosserat_full::FullRod::stable_dt`]: [`cosserat_full::stability::AUTO_SAFETY`] (0.9), or
/// [`cosserat_full::stability::AUTO_SAFETY_UNDAMPED_ROTATION`] (0.4) for a rod whose rotations
/// are (nearly) undamped ([`cosserat_full::RodCoefficients::auto_safety`]):
///
/// dt = output_interval / ceil(output_interval / (safety stable_dt)),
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

/// The valid ranges of the numeric parameters (docs/reliability.md has the table and the
/// derivations). Limits on counts are derived from memory and wall time: a run that
/// validation accepts fits in a few GiB and ends in hours at most, and every loop of it reads
/// the cancellation token often (Ctrl-C and SIGTERM take effect within milliseconds).
pub mod limits {
    /// Most output samples per run, t_end / output_interval + 1: a ROM sample is about 150 B in
    /// memory and 200 B of states.csv, so 1e7 samples are 1.5 GB in memory and 2 GB on disk.
    pub const MAX_SAMPLES: f64 = 1e7;
    /// Most integrator steps per run (t_end / dt_full; t_end / dt_rom for rk4): at 1 to 6 us a
    /// step (ROM rk4, 100 rod elements) 1e9 steps are 15 minutes to 1.7 hours.
    pub const MAX_STEPS: f64 = 1e9;
    /// Most element-steps of a full-rod run, n_elements x t_end / dt_full: at about 60 ns each
    /// (bend-propagation: 125000 steps of 100 elements in 0.73 s) 1e12 of them are about 16
    /// hours on one core.
    pub const MAX_ELEMENT_STEPS: f64 = 1e12;
    /// Most bytes of a full run's in-memory samples (each holds kappa, x and y at every node:
    /// 24 n_elements + 200 B): 4 GiB.
    pub const MAX_FULL_SAMPLE_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;
    /// Most snapshot times (each is one block of curvature.csv and shape.csv).
    pub const MAX_SNAPSHOTS: usize = 100_000;
    /// Elements of the full rod: [2, 20000]. The stable step falls like 1/N^2 (bending), so at
    /// N = 20000 one second of simulated time is about 4e8 steps, 8e12 element-steps: above
    /// [`MAX_ELEMENT_STEPS`] whatever the horizon.
    pub const MAX_ELEMENTS: usize = 20_000;
    /// Gauss-Legendre nodes per panel of the ROM's rule: [1, 64]. The set-up grows like
    /// order^3 to order^4 (38 s at 400); 64 nodes integrate polynomials of degree 127 exactly.
    pub const MAX_ROM_ORDER: usize = 64;
    /// Panels of the ROM's rule: [1, 1024].
    pub const MAX_ROM_PANELS: usize = 1024;
    /// Most nodes of the ROM's rule, panels x order: an evaluation of the equations of motion
    /// costs about 0.5 us per node (measured on bend-propagation: 8192 nodes, 24 s), so a
    /// dopri5 step (7 evaluations) at 2048 nodes is about 7 ms, within the 10 ms in which a
    /// run must see Ctrl-C (64 x 16 = 1024 and the default 16 x 8 well inside).
    pub const MAX_ROM_NODES: usize = 2048;
    /// Smallest relative tolerance of dopri5 (rod-core's floor: below it round-off in the
    /// error estimate dominates and the step control cannot meet it).
    pub const MIN_RTOL: f64 = 1e-15;
    /// Largest relative tolerance of dopri5 (beyond 10 % the error estimate is not
    /// asymptotic).
    pub const MAX_RTOL: f64 = 0.1;
    /// Largest absolute tolerance of dopri5 (a fraction of each component's size).
    pub const MAX_ATOL: f64 = 1.0;
    /// Magnitude window of the physical parameters [SI]: the models form products of up to six
    /// powers of them (E r^4, rho r^2 L0^3, ...), which stay far inside the f64 range when
    /// every factor lies within [1e-12, 1e12].
    pub const MIN_MAGNITUDE: f64 = 1e-12;
    /// See [`MIN_MAGNITUDE`].
    pub const MAX_MAGNITUDE: f64 = 1e12;
    /// Gain k of the ansatz: [1e-3, 1e3]. The total bend angle is about k pi: below 1e-3 the
    /// bend is under 0.2 degrees and its (mu, eps) are not identifiable; above 1e3 it is
    /// hundreds of turns, which no discretisation of the rod resolves.
    pub const K_RANGE: (f64, f64) = (1e-3, 1e3);
    /// eps0 L0 (arm length over bend width): [1e-6, 1e6].
    pub const EPS_L_RANGE: (f64, f64) = (1e-6, 1e6);
    /// |mu0| / L0 at most 10 (a bend centre ten arm lengths from the base is not on the arm).
    pub const MAX_MU_OVER_L: f64 = 10.0;
    /// |theta0| at most 1e6 rad: the f64 spacing there is 1.2e-10 rad. The angle is reduced
    /// modulo 2 pi before use ([`super::Scenario::theta0_reduced`]).
    pub const MAX_THETA0: f64 = 1e6;
    /// Most cells of a sweep grid (v0 points x beta0 points): a cell is one ROM run of 10 ms
    /// to 1 s, so 1e6 cells are 3 hours to 12 days of CPU (shard larger maps into separate
    /// sweeps).
    pub const MAX_SWEEP_CELLS: usize = 1_000_000;
    /// Fewest common samples from which `compare` states an agreement (RMS, max).
    pub const MIN_COMPARE_SAMPLES: usize = 10;
}

/// A number in messages: shortest round-trip form, scientific notation for huge and tiny
/// magnitudes (`1e300`, not 300 digits).
pub fn show(x: f64) -> String {
    if x.is_finite() && x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x:?}")
    }
}

/// `field` = `value` is outside `range` (text), because `why`.
pub fn out_of_range(field: &str, value: f64, range: &str, why: &str) -> ScenarioError {
    ScenarioError::field(
        field,
        format!("{} is outside the valid range {range}: {why}", show(value)),
    )
}

/// Checks lo <= v <= hi (v finite); the error names `field`, the value and the range.
pub fn within(field: &str, v: f64, lo: f64, hi: f64, why: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(out_of_range(
            field,
            v,
            &format!("[{}, {}]", show(lo), show(hi)),
            why,
        ))
    }
}

/// Checks a physical parameter against the magnitude window (0 allowed when `zero_ok`).
fn magnitude(field: &str, v: f64, zero_ok: bool) -> Result<()> {
    use limits::{MAX_MAGNITUDE, MIN_MAGNITUDE};
    if (zero_ok && v == 0.0) || (v.abs() <= MAX_MAGNITUDE && v.abs() >= MIN_MAGNITUDE) {
        return Ok(());
    }
    Err(out_of_range(
        field,
        v,
        &format!(
            "|value| in [{}, {}] (SI){}",
            show(MIN_MAGNITUDE),
            show(MAX_MAGNITUDE),
            if zero_ok { " or 0" } else { "" }
        ),
        "products of such values overflow or underflow f64",
    ))
}

/// Smallest and largest value of `s` over [0, t_end] (affine and bell schedules are monotone
/// and a table is linear between its knots, so the ends and the knots suffice).
fn schedule_range(s: &drag_muscle::Schedule, t_end: f64) -> (f64, f64) {
    let mut ts = vec![0.0, t_end];
    ts.extend(s.kinks().into_iter().filter(|&t| t > 0.0 && t < t_end));
    ts.iter()
        .map(|&t| s.eval(t))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

impl Scenario {
    /// Checks every value; the error names the TOML key (`table.key`) and says why.
    pub fn validate(&self) -> Result<()> {
        use limits::*;
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::field(
                    key,
                    format!("must be finite and > 0, got {}", show(v)),
                ))
            }
        };
        pos("t_end", self.t_end)?;
        pos("output_interval", self.output_interval)?;
        let samples = self.t_end / self.output_interval + 1.0;
        if samples > MAX_SAMPLES {
            return Err(out_of_range(
                "output_interval",
                self.output_interval,
                &format!(
                    "[t_end / {}, t_end] = [{}, {}] s",
                    show(MAX_SAMPLES - 1.0),
                    show(self.t_end / (MAX_SAMPLES - 1.0)),
                    show(self.t_end)
                ),
                &format!(
                    "it asks for {} samples, more than {} per run (memory: ~150 B each, \
                     states.csv ~200 B a row)",
                    show(samples.floor()),
                    show(MAX_SAMPLES)
                ),
            ));
        }
        if self.snapshot_times.len() > MAX_SNAPSHOTS {
            return Err(ScenarioError::field(
                "snapshot_times",
                format!(
                    "{} times, more than {MAX_SNAPSHOTS} (each is a block of curvature.csv and shape.csv)",
                    self.snapshot_times.len()
                ),
            ));
        }
        for (i, w) in self.snapshot_times.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0 && *w <= self.t_end * (1.0 + 1e-12)) {
                return Err(ScenarioError::field(
                    "snapshot_times",
                    format!(
                        "entry {i} = {} is not within [0, t_end = {}]",
                        show(*w),
                        show(self.t_end)
                    ),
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
                        show(w[0]),
                        i + 1,
                        show(w[1])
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
        let r = &self.rod;
        for (k, v) in [
            ("rod.length", r.length),
            ("rod.base_radius", r.base_radius),
            ("rod.tip_radius", r.tip_radius),
            ("rod.density", r.density),
            ("rod.youngs_modulus", r.youngs_modulus),
        ] {
            if v.is_finite() && v > 0.0 {
                magnitude(k, v, false)?;
            }
        }
        for (k, v) in [
            ("drag.water_density", self.drag.water_density),
            ("drag.c_tan", self.drag.c_tan),
            ("drag.c_per", self.drag.c_per),
            ("muscle.zeta1", self.muscle.zeta1),
            ("muscle.zeta2", self.muscle.zeta2),
        ] {
            if v.is_finite() && v > 0.0 {
                magnitude(k, v, true)?;
            }
        }
        self.rod.validate().map_err(|e| in_table("rod", &e))?;
        self.drag.validate().map_err(|e| in_table("drag", &e))?;
        let damping = self.damping.resolve(&self.rod)?;
        for (k, v) in [
            ("damping.translational", damping.translational),
            ("damping.rotational", damping.rotational),
        ] {
            if v > 0.0 {
                magnitude(k, v, true)?;
            }
        }
        for (k, v) in [
            (
                "damping.translational_exponent",
                damping.translational_exponent,
            ),
            ("damping.rotational_exponent", damping.rotational_exponent),
        ] {
            within(
                k,
                v,
                -20.0,
                20.0,
                "(r/r_base)^p must stay representable along the arm",
            )?;
        }
        self.muscle.validate().map_err(|e| in_table("muscle", &e))?;
        let n = &self.numerics;
        if n.n_elements < 2 || n.n_elements > MAX_ELEMENTS {
            return Err(ScenarioError::field(
                "numerics.n_elements",
                format!(
                    "{} is outside the valid range [2, {MAX_ELEMENTS}]: the stable step falls \
                     like 1/N^2, so a larger rod cannot run one second within \
                     {} element-steps",
                    n.n_elements,
                    show(MAX_ELEMENT_STEPS)
                ),
            ));
        }
        match n.dt_full {
            TimeStep::Value(dt) => {
                pos("numerics.dt_full", dt)?;
                self.check_steps("numerics.dt_full", dt)?;
            }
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
        if n.rom_integrator == RomIntegrator::Rk4 {
            self.check_steps("numerics.dt_rom", n.dt_rom)?;
        }
        within(
            "numerics.rtol",
            n.rtol,
            MIN_RTOL,
            MAX_RTOL,
            "dopri5's step control needs a tolerance above round-off and below 10 %",
        )?;
        pos("numerics.atol", n.atol)?;
        within(
            "numerics.atol",
            n.atol,
            f64::MIN_POSITIVE,
            MAX_ATOL,
            "a fraction of each state component's size",
        )?;
        pos("numerics.det_threshold", n.det_threshold)?;
        if n.rom_panels == 0 || n.rom_panels > MAX_ROM_PANELS {
            return Err(ScenarioError::field(
                "numerics.rom_panels",
                format!(
                    "{} is outside the valid range [1, {MAX_ROM_PANELS}]",
                    n.rom_panels
                ),
            ));
        }
        if n.rom_order == 0 || n.rom_order > MAX_ROM_ORDER {
            return Err(ScenarioError::field(
                "numerics.rom_order",
                format!(
                    "{} is outside the valid range [1, {MAX_ROM_ORDER}] (the set-up of the \
                     Gauss-Legendre rule grows like order^4)",
                    n.rom_order
                ),
            ));
        }
        if n.rom_panels * n.rom_order > MAX_ROM_NODES {
            return Err(ScenarioError::field(
                "numerics.rom_panels",
                format!(
                    "rom_panels x rom_order = {} x {} = {} nodes, more than {MAX_ROM_NODES} \
                     (about 0.5 us per node and evaluation: a step must stay under 10 ms)",
                    n.rom_panels,
                    n.rom_order,
                    n.rom_panels * n.rom_order
                ),
            ));
        }
        let i = &self.initial;
        pos("initial.k", i.k)?;
        within(
            "initial.k",
            i.k,
            K_RANGE.0,
            K_RANGE.1,
            "the total bend angle is about k pi: too small to identify (mu, eps), or hundreds of turns",
        )?;
        let l0 = self.rod.length;
        if !i.mu0.is_finite() {
            return Err(ScenarioError::field(
                "initial.mu0",
                format!("must be finite, got {}", show(i.mu0)),
            ));
        }
        within(
            "initial.mu0",
            i.mu0,
            -MAX_MU_OVER_L * l0,
            MAX_MU_OVER_L * l0,
            "the bend centre must lie within ten arm lengths of the base",
        )?;
        if !(i.eps0.is_finite() && i.eps0 > 0.0) {
            return Err(ScenarioError::field(
                "initial.eps0",
                format!("eps must be finite and > 0, got {}", show(i.eps0)),
            ));
        }
        within(
            "initial.eps0",
            i.eps0,
            EPS_L_RANGE.0 / l0,
            EPS_L_RANGE.1 / l0,
            "eps0 L0 (arm length over bend width) must lie in [1e-6, 1e6]",
        )?;
        if !i.theta0.is_finite() {
            return Err(ScenarioError::field(
                "initial.theta0",
                format!("must be finite, got {}", show(i.theta0)),
            ));
        }
        within(
            "initial.theta0",
            i.theta0,
            -MAX_THETA0,
            MAX_THETA0,
            "beyond it the f64 spacing exceeds 1e-10 rad (the angle is reduced modulo 2 pi)",
        )?;
        if let Some(w) = &self.activation {
            w.validate().map_err(|e| {
                ScenarioError::field(
                    format!("activation.{}", law_field(&e).unwrap_or("activation")),
                    e.to_string(),
                )
            })?;
            let (lo, hi) = schedule_range(&w.beta, self.t_end);
            if !(lo >= 0.0 && hi <= 1.0) {
                return Err(ScenarioError::field(
                    "activation.beta",
                    format!(
                        "beta(t) takes values in [{}, {}] over [0, t_end]; it must stay within \
                         [0, 1] (the activation magnitude; nothing is clamped)",
                        show(lo),
                        show(hi)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks the step count of a fixed step `dt` [s] of `field` against the horizon (and, for
    /// the full rod, the element-steps and the memory of its samples).
    fn check_steps(&self, field: &str, dt: f64) -> Result<()> {
        use limits::*;
        if dt > self.t_end {
            return Err(out_of_range(
                field,
                dt,
                &format!("(0, t_end = {}] s", show(self.t_end)),
                "a step longer than the horizon",
            ));
        }
        let steps = self.t_end / dt;
        if steps > MAX_STEPS {
            return Err(out_of_range(
                field,
                dt,
                &format!(
                    "[t_end / {}, t_end] = [{}, {}] s",
                    show(MAX_STEPS),
                    show(self.t_end / MAX_STEPS),
                    show(self.t_end)
                ),
                &format!(
                    "{} steps, more than {} per run",
                    show(steps.ceil()),
                    show(MAX_STEPS)
                ),
            ));
        }
        if field == "numerics.dt_full" {
            let ne = self.numerics.n_elements as f64;
            if ne * steps > MAX_ELEMENT_STEPS {
                return Err(out_of_range(
                    field,
                    dt,
                    &format!(
                        "[n_elements t_end / {}, t_end] = [{}, {}] s",
                        show(MAX_ELEMENT_STEPS),
                        show(ne * self.t_end / MAX_ELEMENT_STEPS),
                        show(self.t_end)
                    ),
                    &format!(
                        "{} elements x {} steps = {} element-steps, more than {} (~16 h)",
                        self.numerics.n_elements,
                        show(steps.ceil()),
                        show(ne * steps.ceil()),
                        show(MAX_ELEMENT_STEPS)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks the memory of a full-rod run's samples: (samples + snapshots) x (24 N + 200) B
    /// must stay within [`limits::MAX_FULL_SAMPLE_BYTES`] (the ROM keeps no per-node data).
    pub fn validate_full(&self) -> Result<()> {
        self.validate()?;
        let per = 24.0 * self.numerics.n_elements as f64 + 200.0;
        let count = self.t_end / self.output_interval + 2.0 + self.snapshot_times.len() as f64;
        let bytes = per * count;
        if bytes > limits::MAX_FULL_SAMPLE_BYTES {
            return Err(ScenarioError::field(
                "output_interval",
                format!(
                    "a full-rod run keeps kappa, x and y at every node for each of its {} \
                     samples: {} x {} B = {} GiB, more than {} GiB; raise output_interval \
                     or lower numerics.n_elements",
                    show(count.floor()),
                    show(count.floor()),
                    show(per),
                    show((bytes / 1073741824.0 * 10.0).round() / 10.0),
                    show(limits::MAX_FULL_SAMPLE_BYTES / 1073741824.0)
                ),
            ));
        }
        Ok(())
    }

    /// theta0 reduced modulo 2 pi into (-pi, pi] [rad] (exact: `rem_euclid` of floats is
    /// exact); an angle already in [-pi, pi] is returned unchanged. The models see this angle,
    /// so mu(t) and eps(t) do not depend on how many turns theta0 has.
    pub fn theta0_reduced(&self) -> f64 {
        let t = self.initial.theta0;
        if t.abs() <= std::f64::consts::PI {
            return t;
        }
        let r = t.rem_euclid(std::f64::consts::TAU);
        if r > std::f64::consts::PI {
            r - std::f64::consts::TAU
        } else {
            r
        }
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
    fn the_limits_accept_what_the_issue_names_and_refuse_beyond() {
        let base = Scenario::builtin("bend-propagation").unwrap();
        // 1e7 steps of the full rod (100 elements: 1e9 element-steps) and 1e6 samples.
        let mut sc = base.clone();
        sc.numerics.dt_full = TimeStep::Value(sc.t_end / 1e7);
        sc.output_interval = sc.t_end / 1e6;
        sc.validate_full().unwrap();
        // 1e7 rk4 steps of the ROM.
        let mut sc = base.clone();
        sc.numerics.rom_integrator = RomIntegrator::Rk4;
        sc.numerics.dt_rom = sc.t_end / 1e7;
        sc.validate().unwrap();
        // 64 x 16 nodes, 2000 elements.
        let mut sc = base.clone();
        sc.numerics.rom_order = 64;
        sc.numerics.rom_panels = 16;
        sc.numerics.n_elements = 2000;
        sc.validate_full().unwrap();
        // Beyond: each names its field.
        for (edit, field) in [
            (
                (|s: &mut Scenario| s.output_interval = s.t_end / 2e7) as fn(&mut Scenario),
                "output_interval",
            ),
            (|s| s.numerics.n_elements = 20_001, "numerics.n_elements"),
            (|s| s.numerics.rom_order = 65, "numerics.rom_order"),
            (|s| s.numerics.rom_panels = 1025, "numerics.rom_panels"),
            (
                |s| s.numerics.dt_full = TimeStep::Value(2.0),
                "numerics.dt_full",
            ),
            (|s| s.numerics.rtol = 1e-16, "numerics.rtol"),
            (|s| s.initial.theta0 = 1.1e6, "initial.theta0"),
        ] {
            let mut sc = base.clone();
            edit(&mut sc);
            let e = sc.validate_full().unwrap_err();
            let ScenarioError::Input { field: f, .. } = &e else {
                panic!("{e}")
            };
            assert_eq!(f.as_deref(), Some(field), "{e}");
        }
        // The memory of full samples: 1e6 samples of 2000 elements are 48 GB.
        let mut sc = base.clone();
        sc.numerics.n_elements = 2000;
        sc.output_interval = sc.t_end / 1e6;
        assert!(sc.validate().is_ok());
        let e = sc.validate_full().unwrap_err().to_string();
        assert!(e.contains("GiB") && e.contains("output_interval"), "{e}");
    }

    #[test]
    fn theta0_is_reduced_into_minus_pi_pi_and_kept_when_already_there() {
        use std::f64::consts::{PI, TAU};
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        let th = sc.initial.theta0;
        assert_eq!(sc.theta0_reduced(), th);
        for n in [1.0, -3.0, 1e5] {
            sc.initial.theta0 = th + TAU * n;
            let r = sc.theta0_reduced();
            assert!(r > -PI && r <= PI, "{r}");
            assert!((r - th).abs() < 1e-9, "{n}: {r} vs {th}");
        }
        sc.initial.theta0 = PI;
        assert_eq!(sc.theta0_reduced(), PI);
    }

    #[test]
    fn beta_must_stay_within_0_1_over_the_horizon() {
        use drag_muscle::Schedule;
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        let ok = [
            Schedule::Constant { value: 1.0 },
            Schedule::Constant { value: 0.0 },
            // Leaves [0, 1] only after t_end = 1.25.
            Schedule::Affine {
                intercept: 0.5,
                slope: 0.3,
            },
        ];
        for b in ok {
            sc.activation.as_mut().unwrap().beta = b.clone();
            assert!(sc.validate().is_ok(), "{b:?}");
        }
        let bad = [
            Schedule::Constant { value: 1.5 },
            Schedule::Constant { value: -0.5 },
            Schedule::Affine {
                intercept: 0.5,
                slope: 0.5,
            },
            Schedule::Table {
                t: vec![0.0, 0.5, 1.0],
                value: vec![0.2, -0.01, 0.3],
            },
        ];
        for b in bad {
            sc.activation.as_mut().unwrap().beta = b.clone();
            let e = sc.validate().unwrap_err().to_string();
            assert!(
                e.contains("activation.beta") && e.contains("[0, 1]"),
                "{b:?}: {e}"
            );
        }
    }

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
