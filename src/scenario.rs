//! Scenario schema: every parameter of a run (paper Table I, Sections IV-V) as one TOML file,
//! the built-in scenarios, the TOML printer of `scenario show` and the validating parser of
//! `--config`.
//!
//! The printed TOML parses back to exactly the same [`Scenario`] (floats are printed with Rust's
//! shortest round-trip representation), so `--config` of what `scenario show NAME` prints
//! reproduces `--scenario NAME` bit for bit.

use crate::error::{CliError, CliResult};
use drag_muscle::{Schedule, StiffeningWave};
use rod_core::params::{DampingParams, DragParams, MuscleParams, RodParams};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// Names of the built-in scenarios (interface.md).
pub const BUILTIN_NAMES: [&str; 4] = [
    "unfolding",
    "bend-propagation",
    "experiment-case-1",
    "experiment-case-2",
];

/// A complete run description.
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

fn default_output_interval() -> f64 {
    1e-3
}

/// Damping presets (issue 3).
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
    /// The Table I literal preset.
    pub fn table_i_literal() -> Self {
        Self {
            preset: DampingPreset::TableILiteral,
            nu: None,
            translational: None,
            translational_exponent: None,
            rotational: None,
            rotational_exponent: None,
        }
    }

    /// Resolves the preset into coefficients; the error names the offending key.
    pub fn resolve(&self, rod: &RodParams) -> Result<DampingParams, (&'static str, String)> {
        let explicit = [
            ("translational", self.translational),
            ("translational_exponent", self.translational_exponent),
            ("rotational", self.rotational),
            ("rotational_exponent", self.rotational_exponent),
        ];
        let forbid_explicit = |why: &str| -> Result<(), (&'static str, String)> {
            for (k, v) in explicit {
                if v.is_some() {
                    return Err((
                        k,
                        format!("explicit coefficients need preset = \"custom\" ({why})"),
                    ));
                }
            }
            Ok(())
        };
        let p = match self.preset {
            DampingPreset::TableILiteral | DampingPreset::ElasticaOctopus => {
                forbid_explicit(self.preset.id())?;
                if self.nu.is_some() {
                    return Err((
                        "nu",
                        "`nu` belongs to preset = \"mass-proportional\"".into(),
                    ));
                }
                if self.preset == DampingPreset::TableILiteral {
                    DampingParams::table_i_literal()
                } else {
                    DampingParams::elastica_octopus()
                }
            }
            DampingPreset::MassProportional => {
                forbid_explicit("mass-proportional")?;
                let nu = self.nu.ok_or((
                    "nu",
                    "preset = \"mass-proportional\" needs `nu` [1/s]".into(),
                ))?;
                if !(nu.is_finite() && nu >= 0.0) {
                    return Err(("nu", format!("must be finite and >= 0, got {nu}")));
                }
                DampingParams::mass_proportional(nu, rod)
            }
            DampingPreset::Custom => {
                if self.nu.is_some() {
                    return Err((
                        "nu",
                        "`nu` belongs to preset = \"mass-proportional\"".into(),
                    ));
                }
                let mut v = [0.0; 4];
                for (i, (k, x)) in explicit.iter().enumerate() {
                    v[i] = x.ok_or((*k, format!("preset = \"custom\" needs `{k}`")))?;
                }
                DampingParams {
                    translational: v[0],
                    translational_exponent: v[1],
                    rotational: v[2],
                    rotational_exponent: v[3],
                }
            }
        };
        p.validate()
            .map_err(|e| (rod_field(&e).unwrap_or("preset"), e.to_string()))?;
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

/// The full model's splitting scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FullStepper {
    /// Position Verlet (second order).
    PositionVerlet,
    /// PEFRL (fourth order).
    Pefrl,
}

/// `[numerics]`: discretisation and integrators of both models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Number of elements N of the full rod (Table I: 100).
    pub n_elements: usize,
    /// Time step of the full model [s] (Table I: 1e-5).
    pub dt_full: f64,
    /// Splitting scheme of the full model.
    pub full_stepper: FullStepper,
    /// Integrator of the ROM.
    pub rom_integrator: RomIntegrator,
    /// Fixed step of the ROM's RK4 [s] (Table I: 1e-3); also the initial step of dopri5.
    pub dt_rom: f64,
    /// Relative tolerance of dopri5 [-].
    pub rtol: f64,
    /// Absolute tolerance of dopri5 (state units).
    pub atol: f64,
    /// ROM stop threshold on det M(q) (paper: 1e-16).
    pub det_threshold: f64,
    /// Panels of the ROM's composite Gauss-Legendre rule on [0, L0].
    pub rom_panels: usize,
    /// Gauss-Legendre nodes per panel of the ROM's rule.
    pub rom_order: usize,
}

impl Numerics {
    /// Table I values with the ROM's default adaptive integrator.
    pub fn paper() -> Self {
        Self {
            n_elements: 100,
            dt_full: 1e-5,
            full_stepper: FullStepper::PositionVerlet,
            rom_integrator: RomIntegrator::Dopri5,
            dt_rom: 1e-3,
            rtol: 1e-8,
            atol: 1e-10,
            det_threshold: 1e-16,
            rom_panels: 16,
            rom_order: 8,
        }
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

fn snapshots(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| i as f64 * t_end / n as f64).collect()
}

/// The built-in scenario `name`, or `None`.
pub fn builtin(name: &str) -> Option<Scenario> {
    let rod = RodParams::paper();
    let base = Scenario {
        name: name.to_string(),
        description: String::new(),
        t_end: 0.0,
        output_interval: 1e-3,
        snapshot_times: Vec::new(),
        rod,
        drag: DragParams::paper(),
        damping: DampingSpec::table_i_literal(),
        muscle: MuscleParams::paper(),
        numerics: Numerics::paper(),
        initial: Initial {
            k: 1.2,
            mu0: 0.04,
            eps0: 100.0,
            theta0: std::f64::consts::FRAC_PI_6,
        },
        activation: None,
    };
    let experiment_drag = DragParams {
        water_density: 1022.0,
        c_tan: 0.62,
        c_per: 20.26,
    };
    let experiment_initial = Initial {
        k: 1.65,
        mu0: EXPERIMENT_MU0,
        eps0: 44.3,
        theta0: 0.0,
    };
    let wave = |a0: f64, v: f64, b: f64| StiffeningWave {
        alpha: Schedule::Affine {
            intercept: a0,
            slope: v,
        },
        beta: Schedule::Constant { value: b },
        steepness: drag_muscle::activation::PAPER_STEEPNESS,
    };
    Some(match name {
        "unfolding" => Scenario {
            description: "Passive unfolding (paper Sec. IV-A-1): bent arm, no muscle activation"
                .into(),
            t_end: 5.0,
            snapshot_times: snapshots(5.0, 20),
            ..base
        },
        "bend-propagation" => Scenario {
            description:
                "Bend propagation (paper Sec. IV-A-2): stiffening wave alpha = (0.2 + 0.8 t) L0, beta = 0.5"
                    .into(),
            t_end: 1.25,
            snapshot_times: snapshots(1.25, 25),
            activation: Some(wave(0.04, 0.16, 0.5)),
            ..base
        },
        "experiment-case-1" => Scenario {
            description:
                "Experiment, case 1 (paper Sec. V): alpha = 0.04 t, beta = 0.2, drag x4, k = 1.65"
                    .into(),
            t_end: 5.0,
            snapshot_times: snapshots(5.0, 20),
            drag: experiment_drag,
            initial: experiment_initial,
            activation: Some(wave(0.0, 0.04, 0.2)),
            ..base
        },
        "experiment-case-2" => Scenario {
            description:
                "Experiment, case 2 (paper Sec. V): alpha = 0.16 t, beta = 1.0, drag x4, k = 1.65"
                    .into(),
            t_end: 1.25,
            snapshot_times: snapshots(1.25, 25),
            drag: experiment_drag,
            initial: experiment_initial,
            activation: Some(wave(0.0, 0.16, 1.0)),
            ..base
        },
        _ => return None,
    })
}

/// mu(0) of the experiment cases [m]: the paper's 0.124 read in metres (see docs/scenarios.md
/// for the decision between metres and units of L0).
pub const EXPERIMENT_MU0: f64 = 0.124;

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

fn law_field(e: &drag_muscle::LawError) -> Option<&'static str> {
    match e {
        drag_muscle::LawError::Param(r) => rod_field(r),
        drag_muscle::LawError::BadTable { field, .. } => Some(field),
        _ => None,
    }
}

impl Scenario {
    /// Checks every value; the error is (TOML table, key, message).
    pub fn validate(&self) -> Result<(), (&'static str, &'static str, String)> {
        let pos = |table: &'static str, key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((table, key, format!("must be finite and > 0, got {v}")))
            }
        };
        pos("", "t_end", self.t_end)?;
        pos("", "output_interval", self.output_interval)?;
        for (i, w) in self.snapshot_times.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0 && *w <= self.t_end * (1.0 + 1e-12)) {
                return Err((
                    "",
                    "snapshot_times",
                    format!("entry {i} = {w} is not within [0, t_end = {}]", self.t_end),
                ));
            }
        }
        for (i, w) in self.snapshot_times.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err((
                    "",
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
        self.rod
            .validate()
            .map_err(|e| ("rod", rod_field(&e).unwrap_or("rod"), e.to_string()))?;
        self.drag
            .validate()
            .map_err(|e| ("drag", rod_field(&e).unwrap_or("drag"), e.to_string()))?;
        self.damping
            .resolve(&self.rod)
            .map_err(|(k, m)| ("damping", k, m))?;
        self.muscle
            .validate()
            .map_err(|e| ("muscle", rod_field(&e).unwrap_or("muscle"), e.to_string()))?;
        let n = &self.numerics;
        if n.n_elements < 2 {
            return Err((
                "numerics",
                "n_elements",
                format!("need at least 2 elements, got {}", n.n_elements),
            ));
        }
        pos("numerics", "dt_full", n.dt_full)?;
        pos("numerics", "dt_rom", n.dt_rom)?;
        pos("numerics", "rtol", n.rtol)?;
        pos("numerics", "atol", n.atol)?;
        pos("numerics", "det_threshold", n.det_threshold)?;
        if n.rom_panels == 0 || n.rom_order == 0 {
            return Err((
                "numerics",
                if n.rom_panels == 0 {
                    "rom_panels"
                } else {
                    "rom_order"
                },
                "must be at least 1".to_string(),
            ));
        }
        let i = &self.initial;
        pos("initial", "k", i.k)?;
        if !i.mu0.is_finite() {
            return Err(("initial", "mu0", format!("must be finite, got {}", i.mu0)));
        }
        if !(i.eps0.is_finite() && i.eps0 > 0.0) {
            return Err((
                "initial",
                "eps0",
                format!("eps must be finite and > 0, got {}", i.eps0),
            ));
        }
        if !i.theta0.is_finite() {
            return Err((
                "initial",
                "theta0",
                format!("must be finite, got {}", i.theta0),
            ));
        }
        if let Some(w) = &self.activation {
            w.validate().map_err(|e| {
                (
                    "activation",
                    law_field(&e).unwrap_or("activation"),
                    e.to_string(),
                )
            })?;
        }
        Ok(())
    }

    /// The damping coefficients (validated scenarios only).
    pub fn damping_params(&self) -> DampingParams {
        self.damping
            .resolve(&self.rod)
            .unwrap_or_else(|_| DampingParams::table_i_literal())
    }

    /// alpha(t) [m] of the activation, if any.
    pub fn alpha(&self, t: f64) -> Option<f64> {
        self.activation.as_ref().map(|w| w.alpha.eval(t))
    }
}

/// Parses and validates a scenario TOML; errors name the file, line and key.
pub fn parse(text: &str, file: &Path) -> CliResult<Scenario> {
    let sc: Scenario = toml::from_str(text).map_err(|e| {
        let (line, field) = match e.span() {
            Some(span) => {
                let line = line_of(text, span.start);
                match key_at_line(text, line) {
                    Some(k) => (Some(line), Some(k)),
                    // A document-level problem (e.g. a missing top-level key) points at the
                    // start of the file: no useful line to report.
                    None => (None, None),
                }
            }
            None => (None, None),
        };
        CliError::input(file, line, field.as_deref(), e.message().trim().to_string())
    })?;
    if let Err((table, key, msg)) = sc.validate() {
        let line = find_key_line(text, table, key);
        let field = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        return Err(CliError::input(file, line, Some(&field), msg));
    }
    Ok(sc)
}

/// Reads and parses a scenario file.
pub fn load(path: &Path) -> CliResult<Scenario> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::input(path, None, None, format!("cannot read scenario file: {e}"))
    })?;
    parse(&text, path)
}

/// Built-in `name` or a usage error naming the flag.
pub fn builtin_or_err(name: &str) -> CliResult<Scenario> {
    builtin(name).ok_or_else(|| {
        CliError::usage(
            "--scenario",
            format!(
                "unknown scenario `{name}`; built-in scenarios: {}",
                BUILTIN_NAMES.join(", ")
            ),
        )
    })
}

/// Exactly one of `--scenario NAME` / `--config FILE`.
pub fn from_flags(scenario: Option<&str>, config: Option<&Path>) -> CliResult<Scenario> {
    match (scenario, config) {
        (Some(n), None) => builtin_or_err(n),
        (None, Some(p)) => load(p),
        (Some(_), Some(_)) => Err(CliError::usage(
            "--scenario/--config",
            "give exactly one of --scenario NAME and --config FILE.toml, not both",
        )),
        (None, None) => Err(CliError::usage(
            "--scenario/--config",
            "give one of --scenario NAME or --config FILE.toml",
        )),
    }
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte.min(text.len())].matches('\n').count() + 1
}

/// The dotted key defined on 1-based `line` (with its enclosing table), if the line is `k = v`.
fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if i + 1 == line {
                return Some(table);
            }
        }
        if i + 1 == line {
            if t.is_empty() || t.starts_with('#') || !t.contains('=') {
                return None;
            }
            let key = t.split('=').next()?.trim();
            if key.is_empty() {
                return None;
            }
            return Some(if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            });
        }
    }
    None
}

/// 1-based line where `key` is set inside `[table]` ("" = top level).
fn find_key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut cur = String::new();
    let mut table_line = None;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            cur = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if cur == table {
                table_line = Some(i + 1);
            }
            continue;
        }
        if cur == table {
            if let Some(k) = t.split('=').next() {
                if k.trim() == key {
                    return Some(i + 1);
                }
            }
        }
    }
    table_line
}

fn f(x: f64) -> String {
    format!("{x:?}")
}

fn schedule_toml(s: &Schedule) -> String {
    match s {
        Schedule::Constant { value } => format!("{{ kind = \"constant\", value = {} }}", f(*value)),
        Schedule::Affine { intercept, slope } => format!(
            "{{ kind = \"affine\", intercept = {}, slope = {} }}",
            f(*intercept),
            f(*slope)
        ),
        Schedule::Table { t, value } => format!(
            "{{ kind = \"table\", t = [{}], value = [{}] }}",
            t.iter().map(|x| f(*x)).collect::<Vec<_>>().join(", "),
            value.iter().map(|x| f(*x)).collect::<Vec<_>>().join(", ")
        ),
    }
}

fn toml_str(s: &str) -> String {
    // serde_json's string escaping is valid TOML basic-string escaping for what we print.
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}

/// The scenario as commented TOML (what `scenario show` prints); parses back to `sc` exactly.
pub fn to_toml(sc: &Scenario) -> String {
    let mut o = String::new();
    let l0 = sc.rod.length;
    let _ = writeln!(o, "# bendprop scenario (SI units: s, m, 1/m, kg, N, J).");
    let _ = writeln!(
        o,
        "# Edit and run with: bendprop simulate --model full|rom --config FILE.toml"
    );
    let _ = writeln!(o, "name = {}", toml_str(&sc.name));
    let _ = writeln!(o, "description = {}", toml_str(&sc.description));
    let _ = writeln!(o, "# simulated horizon [s]");
    let _ = writeln!(o, "t_end = {}", f(sc.t_end));
    let _ = writeln!(o, "# interval between rows of states.csv [s]");
    let _ = writeln!(o, "output_interval = {}", f(sc.output_interval));
    let _ = writeln!(o, "# times of the curvature.csv / shape.csv snapshots [s]");
    let _ = writeln!(
        o,
        "snapshot_times = [{}]",
        sc.snapshot_times
            .iter()
            .map(|x| f(*x))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let r = &sc.rod;
    let _ = writeln!(
        o,
        "\n# Table I, rod model; radius r(s) = r_tip s/L0 + r_base (1 - s/L0)"
    );
    let _ = writeln!(o, "[rod]");
    let _ = writeln!(o, "length = {}  # L0 [m]", f(r.length));
    let _ = writeln!(o, "base_radius = {}  # r_base [m]", f(r.base_radius));
    let _ = writeln!(o, "tip_radius = {}  # r_tip [m]", f(r.tip_radius));
    let _ = writeln!(o, "density = {}  # rho [kg/m^3]", f(r.density));
    let _ = writeln!(o, "youngs_modulus = {}  # E [Pa]", f(r.youngs_modulus));
    let _ = writeln!(
        o,
        "poisson_ratio = {}  # [-], G = (4/3) E / (2 (1 + nu))",
        f(r.poisson_ratio)
    );
    let d = &sc.drag;
    let _ = writeln!(o, "\n# Table I, drag model (quadratic drag)");
    let _ = writeln!(o, "[drag]");
    let _ = writeln!(
        o,
        "water_density = {}  # rho_w [kg/m^3]",
        f(d.water_density)
    );
    let _ = writeln!(o, "c_tan = {}  # tangential coefficient [-]", f(d.c_tan));
    let _ = writeln!(o, "c_per = {}  # normal coefficient [-]", f(d.c_per));
    let _ = writeln!(o, "\n# Linear damping c_t(s) = c_t0 (r/r_base)^p_t on forces, c_r(s) = c_r0 (r/r_base)^p_r on couples.");
    let _ = writeln!(o, "# preset: \"table-i-literal\" (Table I: 0.01 for all s), \"elastica-octopus\" (0.01 (r/r_base)^2,");
    let _ = writeln!(
        o,
        "# 0.01 (r/r_base)^4), \"mass-proportional\" (nu rho A, needs nu [1/s]) or \"custom\" with"
    );
    let _ = writeln!(o, "# translational [kg/(m s)], translational_exponent, rotational [kg m/s], rotational_exponent.");
    let _ = writeln!(o, "[damping]");
    let _ = writeln!(o, "preset = \"{}\"", sc.damping.preset.id());
    let ds = &sc.damping;
    let opt = |o: &mut String, k: &str, v: Option<f64>| {
        if let Some(v) = v {
            let _ = writeln!(o, "{k} = {}", f(v));
        }
    };
    opt(&mut o, "nu", ds.nu);
    opt(&mut o, "translational", ds.translational);
    opt(&mut o, "translational_exponent", ds.translational_exponent);
    opt(&mut o, "rotational", ds.rotational);
    opt(&mut o, "rotational_exponent", ds.rotational_exponent);
    if let Ok(p) = ds.resolve(&sc.rod) {
        let _ = writeln!(
            o,
            "# resolved: translational = {}, translational_exponent = {}, rotational = {}, rotational_exponent = {}",
            f(p.translational),
            f(p.translational_exponent),
            f(p.rotational),
            f(p.rotational_exponent)
        );
    }
    let _ = writeln!(
        o,
        "\n# Table I, muscle model: EA_eff = EA (1 + zeta1 u), EI_eff = EI (1 + zeta2 u)"
    );
    let _ = writeln!(o, "[muscle]");
    let _ = writeln!(o, "zeta1 = {}", f(sc.muscle.zeta1));
    let _ = writeln!(o, "zeta2 = {}", f(sc.muscle.zeta2));
    let n = &sc.numerics;
    let _ = writeln!(
        o,
        "\n# Numerics (Table I: N = 100, dt = 1e-5 s full, 1e-3 s reduced)"
    );
    let _ = writeln!(o, "[numerics]");
    let _ = writeln!(
        o,
        "n_elements = {}  # N elements of the full rod",
        n.n_elements
    );
    let _ = writeln!(o, "dt_full = {}  # full-model time step [s]", f(n.dt_full));
    let _ = writeln!(
        o,
        "full_stepper = \"{}\"  # \"position-verlet\" | \"pefrl\"",
        match n.full_stepper {
            FullStepper::PositionVerlet => "position-verlet",
            FullStepper::Pefrl => "pefrl",
        }
    );
    let _ = writeln!(
        o,
        "rom_integrator = \"{}\"  # \"dopri5\" (adaptive, dense output) | \"rk4\" (fixed dt_rom)",
        match n.rom_integrator {
            RomIntegrator::Dopri5 => "dopri5",
            RomIntegrator::Rk4 => "rk4",
        }
    );
    let _ = writeln!(o, "dt_rom = {}  # ROM step of rk4 [s]", f(n.dt_rom));
    let _ = writeln!(o, "rtol = {}  # dopri5 relative tolerance", f(n.rtol));
    let _ = writeln!(o, "atol = {}  # dopri5 absolute tolerance", f(n.atol));
    let _ = writeln!(
        o,
        "det_threshold = {}  # ROM stops when det M(q) <= this",
        f(n.det_threshold)
    );
    let _ = writeln!(
        o,
        "rom_panels = {}  # ROM quadrature: panels of composite Gauss-Legendre on [0, L0]",
        n.rom_panels
    );
    let _ = writeln!(
        o,
        "rom_order = {}  # ROM quadrature: nodes per panel",
        n.rom_order
    );
    let i = &sc.initial;
    let _ = writeln!(
        o,
        "\n# Initial curvature phi(s; mu0, eps0) = k eps0 / (1 + (eps0 (s - mu0))^2), at rest"
    );
    let _ = writeln!(o, "[initial]");
    let _ = writeln!(o, "k = {}  # gain [-]", f(i.k));
    let _ = writeln!(
        o,
        "mu0 = {}  # bend centre [m] (= {} L0)",
        f(i.mu0),
        fmt_short(i.mu0 / l0)
    );
    let _ = writeln!(
        o,
        "eps0 = {}  # bend sharpness [1/m] (= {} / L0)",
        f(i.eps0),
        fmt_short(i.eps0 * l0)
    );
    let _ = writeln!(o, "theta0 = {}  # clamped base angle [rad]", f(i.theta0));
    match &sc.activation {
        Some(w) => {
            let _ = writeln!(
                o,
                "\n# Stiffening wave u(s, t) = beta(t) / (1 + exp(steepness (s - alpha(t))))"
            );
            let _ = writeln!(o, "# schedules: {{ kind = \"constant\", value }}, {{ kind = \"affine\", intercept, slope }},");
            let _ = writeln!(
                o,
                "# {{ kind = \"table\", t = [..], value = [..] }}; alpha in [m], beta in [0, 1]"
            );
            let _ = writeln!(o, "[activation]");
            let _ = writeln!(o, "alpha = {}", schedule_toml(&w.alpha));
            let _ = writeln!(o, "beta = {}", schedule_toml(&w.beta));
            let _ = writeln!(o, "steepness = {}  # [1/m]", f(w.steepness));
        }
        None => {
            let _ = writeln!(
                o,
                "\n# No [activation] table: the muscle is passive (u = 0)."
            );
            let _ = writeln!(o, "# To activate, add e.g.:");
            let _ = writeln!(o, "# [activation]");
            let _ = writeln!(
                o,
                "# alpha = {{ kind = \"affine\", intercept = 0.04, slope = 0.16 }}"
            );
            let _ = writeln!(o, "# beta = {{ kind = \"constant\", value = 0.5 }}");
            let _ = writeln!(o, "# steepness = 200.0");
        }
    }
    o
}

fn fmt_short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s.is_empty() {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_toml_parses_back_exactly() {
        for n in BUILTIN_NAMES {
            let sc = builtin(n).unwrap();
            sc.validate().unwrap();
            let text = to_toml(&sc);
            let back = parse(&text, Path::new("x.toml")).unwrap();
            assert_eq!(back, sc, "{n}:\n{text}");
        }
    }

    #[test]
    fn unknown_key_names_line_and_field() {
        let sc = builtin("bend-propagation").unwrap();
        let text = to_toml(&sc).replace("zeta2 = 15.0", "zeta3 = 15.0");
        let e = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
        assert!(e.contains("zeta3"), "{e}");
        assert!(e.contains("line"), "{e}");
    }
}
