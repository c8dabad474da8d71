//! The built-in scenarios (interface.md): the paper's Table I with its Section IV and V cases.
//!
//! | scenario | k | mu(0), eps(0) | theta0 | alpha(t), beta(t) | drag | t_end | snapshots |
//! |---|---|---|---|---|---|---|---|
//! | `unfolding` | 1.2 | 0.2 L0, 20/L0 | pi/6 | none | Table I | 5 s | every 0.25 s |
//! | `bend-propagation` | 1.2 | 0.2 L0, 20/L0 | pi/6 | (0.2 + 0.8 t) L0, 0.5 | Table I | 1.25 s | every 0.05 s |
//! | `experiment-case-1` | 1.65 | 0.124 m, 44.3 1/m | 0 | 0.04 t, 0.2 | x4 (0.62, 20.26) | 5 s | every 0.25 s |
//! | `experiment-case-2` | 1.65 | as case 1 | 0 | 0.16 t, 1.0 | x4 | 1.25 s | every 0.05 s |
//!
//! This is the one place these cases are written; the model crates' `paper_*` constructors are
//! for their own tests and examples and are checked against these in this crate's tests.

use crate::error::{Result, ScenarioError};
use crate::schema::{DampingSpec, FullStepper, Initial, Numerics, RomIntegrator, Scenario};
use drag_muscle::{Schedule, StiffeningWave};
use rod_core::params::{DragParams, MuscleParams, RodParams};

/// Names of the built-in scenarios (interface.md).
pub const BUILTIN_NAMES: [&str; 4] = [
    "unfolding",
    "bend-propagation",
    "experiment-case-1",
    "experiment-case-2",
];

/// mu(0) of the experiment cases [m]: the paper's 0.124 read in metres (docs/scenarios.md says
/// why metres and not units of L0).
pub const EXPERIMENT_MU0: f64 = 0.124;

/// The gain k of the paper's simulations (Section IV-A).
pub const PAPER_GAIN: f64 = 1.2;

/// The gain k fitted to the experiment (Section V).
pub const EXPERIMENT_GAIN: f64 = 1.65;

/// The experiment's drag: Table I's coefficients times 4 (Section V).
pub fn experiment_drag() -> DragParams {
    DragParams {
        water_density: 1022.0,
        c_tan: 0.62,
        c_per: 20.26,
    }
}

/// Table I numerics, with the ROM's adaptive integrator at rtol 1e-8, atol 1e-10 (atol as a
/// fraction of each component's size) and the 16 x 8 Gauss rule.
pub fn paper_numerics() -> Numerics {
    Numerics {
        n_elements: 100,
        dt_full: 1e-5.into(),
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

fn snapshots(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| i as f64 * t_end / n as f64).collect()
}

fn wave(intercept: f64, slope: f64, beta: f64) -> StiffeningWave {
    StiffeningWave {
        alpha: Schedule::Affine { intercept, slope },
        beta: Schedule::Constant { value: beta },
        steepness: drag_muscle::activation::PAPER_STEEPNESS,
    }
}

impl Scenario {
    /// The built-in scenario `name` (see the module table); the error lists the names.
    ///
    /// ```
    /// let sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    /// assert_eq!(sc.t_end, 1.25);
    /// assert!(scenario::Scenario::builtin("nope").is_err());
    /// ```
    pub fn builtin(name: &str) -> Result<Scenario> {
        builtin(name).ok_or_else(|| {
            ScenarioError::field(
                "scenario",
                format!(
                    "unknown scenario `{name}`; built-in scenarios: {}",
                    BUILTIN_NAMES.join(", ")
                ),
            )
        })
    }
}

/// The built-in scenario `name`, or `None`.
pub fn builtin(name: &str) -> Option<Scenario> {
    let rod = RodParams::paper();
    let base = Scenario {
        name: name.to_string(),
        description: String::new(),
        t_end: 0.0,
        output_interval: crate::schema::default_output_interval(),
        snapshot_times: Vec::new(),
        rod,
        drag: DragParams::paper(),
        damping: DampingSpec::table_i_literal(),
        muscle: MuscleParams::paper(),
        numerics: paper_numerics(),
        initial: Initial {
            k: PAPER_GAIN,
            // 0.2 L0 and 20 / L0 written as the decimal values the TOML shows (0.2 * 0.2 is
            // 0.04000000000000001 in f64).
            mu0: 0.04,
            eps0: 100.0,
            theta0: std::f64::consts::FRAC_PI_6,
        },
        activation: None,
    };
    let experiment_initial = Initial {
        k: EXPERIMENT_GAIN,
        mu0: EXPERIMENT_MU0,
        eps0: 44.3,
        theta0: 0.0,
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
            drag: experiment_drag(),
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
            drag: experiment_drag(),
            initial: experiment_initial,
            activation: Some(wave(0.0, 0.16, 1.0)),
            ..base
        },
        _ => return None,
    })
}
