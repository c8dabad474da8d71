//! Run configuration of the full rod (serde, validated) and the paper's scenario presets.

use crate::error::FullError;
use crate::forcing::Forcing;
use drag_muscle::{ActivationLaw, DampingLaw, StiffeningWave};
use rod_core::params::{DampingParams, DragParams, MuscleParams, RodParams};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Splitting scheme of a run (interface.md stepper ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepperId {
    /// Position Verlet (drift-kick-drift, order 2, one force evaluation per step).
    #[default]
    PositionVerlet,
    /// PEFRL (Omelyan-Mryglod-Folk, order 4, four force evaluations per step). Two of its kick
    /// coefficients are negative, so the exact damping factor exp(-lambda b h) of those
    /// sub-steps is a *growth* factor: only usable where lambda |b| dt << 1 (see the docs).
    Pefrl,
}

impl StepperId {
    /// The splitting table of rod-core.
    pub fn splitting(self) -> rod_core::integrate::Splitting {
        match self {
            StepperId::PositionVerlet => rod_core::integrate::POSITION_VERLET,
            StepperId::Pefrl => rod_core::integrate::PEFRL,
        }
    }

    /// The id string, `position-verlet` or `pefrl`.
    pub fn id(self) -> &'static str {
        self.splitting().id
    }

    /// Parses `position-verlet` or `pefrl`.
    pub fn from_id(id: &str) -> Option<Self> {
        match id {
            "position-verlet" => Some(StepperId::PositionVerlet),
            "pefrl" => Some(StepperId::Pefrl),
            _ => None,
        }
    }
}

/// Initial curvature profile kappa(s) [1/m] of the arm (pure bending: nu1 = 1, nu2 = 0).
///
/// Any other function can be given in code through
/// [`crate::rod::FullRod::with_curvature`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialCurvature {
    /// Straight arm, kappa = 0.
    Straight,
    /// kappa = constant [1/m].
    Constant {
        /// The curvature [1/m].
        kappa: f64,
    },
    /// The paper's Lorentzian phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2) (eq. fn-phi).
    Lorentzian {
        /// Gain k [-].
        k: f64,
        /// Centre of the bend mu [m].
        mu: f64,
        /// Sharpness eps [1/m], > 0.
        eps: f64,
    },
    /// Piecewise-linear interpolation of (s_i, kappa_i), s strictly increasing, held constant
    /// outside the table.
    Table {
        /// Arc lengths [m].
        s: Vec<f64>,
        /// Curvatures [1/m].
        kappa: Vec<f64>,
    },
}

impl InitialCurvature {
    /// Checks finiteness, eps > 0 and the table's shape.
    pub fn validate(&self) -> Result<(), FullError> {
        let bad = |reason: String| Err(FullError::BadCurvature { reason });
        match self {
            InitialCurvature::Straight => Ok(()),
            InitialCurvature::Constant { kappa } => {
                if kappa.is_finite() {
                    Ok(())
                } else {
                    bad(format!("constant kappa must be finite, got {kappa}"))
                }
            }
            InitialCurvature::Lorentzian { k, mu, eps } => {
                if !(k.is_finite() && mu.is_finite() && eps.is_finite()) {
                    return bad(format!(
                        "Lorentzian k, mu, eps must be finite, got {k}, {mu}, {eps}"
                    ));
                }
                if *eps <= 0.0 {
                    return bad(format!("Lorentzian eps must be > 0, got {eps}"));
                }
                Ok(())
            }
            InitialCurvature::Table { s, kappa } => {
                if s.is_empty() || s.len() != kappa.len() {
                    return bad(format!(
                        "table needs equally long non-empty s and kappa, got {} and {}",
                        s.len(),
                        kappa.len()
                    ));
                }
                if s.iter().chain(kappa).any(|v| !v.is_finite()) {
                    return bad("table entries must be finite".into());
                }
                if s.windows(2).any(|w| w[1] <= w[0]) {
                    return bad("table arc lengths must increase strictly".into());
                }
                Ok(())
            }
        }
    }

    /// kappa(s) [1/m].
    pub fn eval(&self, s: f64) -> f64 {
        match self {
            InitialCurvature::Straight => 0.0,
            InitialCurvature::Constant { kappa } => *kappa,
            InitialCurvature::Lorentzian { k, mu, eps } => {
                let z = eps * (s - mu);
                k * eps / (1.0 + z * z)
            }
            InitialCurvature::Table { s: ts, kappa } => {
                let n = ts.len();
                if s <= ts[0] {
                    return kappa[0];
                }
                if s >= ts[n - 1] {
                    return kappa[n - 1];
                }
                let i = ts.partition_point(|&x| x <= s).clamp(1, n - 1);
                let w = (s - ts[i - 1]) / (ts[i] - ts[i - 1]);
                kappa[i - 1] + w * (kappa[i] - kappa[i - 1])
            }
        }
    }
}

/// Divergence detection: a run stops with [`rod_core::run::StopReason::Diverged`] when the
/// state is not finite or a strain leaves these bounds. Checked every `check_every` steps and
/// at every output sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DivergenceBounds {
    /// Largest |nu1 - 1| (stretch strain) of any element [-] (default 0.9: an element shorter
    /// than a tenth or longer than twice its rest length).
    pub max_stretch: f64,
    /// Largest |nu2| (shear strain) of any element [-] (default 2; the paper's bend-propagation
    /// run with the Elastica octopus damping reaches 0.53 at the activation front, t = 4 ms).
    pub max_shear: f64,
    /// Largest |theta_i - theta_{i-1}| = |kappa_i| dl0 at any internal node [rad] (default 2).
    pub max_bend_angle: f64,
    /// Steps between two checks (default 100; every output sample is checked as well).
    pub check_every: usize,
}

impl Default for DivergenceBounds {
    fn default() -> Self {
        Self {
            max_stretch: 0.9,
            max_shear: 2.0,
            max_bend_angle: 2.0,
            check_every: 100,
        }
    }
}

impl DivergenceBounds {
    /// Bounds > 0, `check_every` >= 1.
    pub fn validate(&self) -> Result<(), FullError> {
        positive("bounds.max_stretch", self.max_stretch)?;
        positive("bounds.max_shear", self.max_shear)?;
        positive("bounds.max_bend_angle", self.max_bend_angle)?;
        if self.check_every == 0 {
            return Err(FullError::BadSetting {
                field: "bounds.check_every",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), FullError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FullError::BadSetting {
            field,
            value: v,
            reason: "must be finite and > 0",
        })
    }
}

fn default_n_elements() -> usize {
    100
}
fn default_dt() -> f64 {
    1e-5
}
fn default_output_interval() -> f64 {
    1e-3
}

/// Everything a full-rod run needs (SI units). Deserialize and call [`FullModelConfig::validate`],
/// or start from a preset ([`FullModelConfig::unfolding`], [`FullModelConfig::bend_propagation`]).
///
/// The serde form (TOML, JSON) holds the plain-data parts: a custom activation or damping
/// profile cannot be written (serialisation fails with a message) and the forcing plug-ins are
/// code, not data (skipped; add them with [`FullModelConfig::with_forcing`]). Two
/// configurations are equal when their data are equal and their custom laws and forcings are
/// the same objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FullModelConfig {
    /// Geometry and material (Table I).
    pub rod: RodParams,
    /// Quadratic drag (Table I; zeros switch it off).
    pub drag: DragParams,
    /// Linear damping profiles c_t(s) [kg/(m s)], c_r(s) [kg m/s]: the power law of
    /// [`DampingParams`] (the presets, written as its table) or any
    /// [`drag_muscle::DampingProfile`] ([`DampingLaw::custom`], e.g. a
    /// [`drag_muscle::FnDamping`] closure; code only).
    #[serde(with = "drag_muscle::damping::serde_law")]
    pub damping: DampingLaw,
    /// Muscle rigidity factors zeta1, zeta2.
    pub muscle: MuscleParams,
    /// Number of elements N (default 100, Table I).
    #[serde(default = "default_n_elements")]
    pub n_elements: usize,
    /// Angle of the clamped base element theta0 [rad].
    pub theta0: f64,
    /// Initial curvature (pure bending, zero velocity).
    pub initial: InitialCurvature,
    /// Muscle activation u(s, t) in [0, 1]: none (u = 0, the default), the stiffening wave
    /// (written as its table) or any [`drag_muscle::Activation`] ([`ActivationLaw::custom`];
    /// code only).
    #[serde(
        default,
        with = "drag_muscle::activation::serde_law",
        skip_serializing_if = "ActivationLaw::is_none"
    )]
    pub activation: ActivationLaw,
    /// Splitting scheme (default `position-verlet`).
    #[serde(default)]
    pub stepper: StepperId,
    /// Time step dt [s] (default 1e-5, Table I).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// End time [s].
    pub t_end: f64,
    /// Output interval [s] (default 1e-3): a sample at every step that reaches the next
    /// multiple of it (exactly on the grid when it is a multiple of dt).
    #[serde(default = "default_output_interval")]
    pub output_interval: f64,
    /// Snapshot times [s] (shape and curvature outputs of the CLI); see
    /// [`crate::simulate::FullRun::snapshot_indices`].
    #[serde(default)]
    pub snapshot_times: Vec<f64>,
    /// Divergence bounds.
    #[serde(default)]
    pub bounds: DivergenceBounds,
    /// Constant (dead) load on the tip node in the lab frame [N] (default 0): a shorthand for
    /// a [`crate::forcing::TipLoad`] forcing, which the rod adds after `forcings` when the
    /// load is not zero.
    #[serde(default)]
    pub tip_force: [f64; 2],
    /// External forcing plug-ins ([`Forcing`]: gravity, point loads, user modules), applied in
    /// this order at every kick; their work is the ledger's `external_work`. Not serialised.
    #[serde(skip)]
    pub forcings: Vec<Arc<dyn Forcing>>,
}

impl FullModelConfig {
    /// Validates every part: parameters, the damping power law, N >= 2, theta0 finite, the
    /// curvature, the wave, dt > 0, t_end >= 0, output interval > 0, snapshot times finite,
    /// bounds, tip force finite, and every forcing ([`Forcing::validate`]). (A custom damping
    /// profile is checked where the rod samples it, at construction.)
    pub fn validate(&self) -> Result<(), FullError> {
        self.rod.validate()?;
        self.drag.validate()?;
        self.damping.validate()?;
        self.muscle.validate()?;
        if self.n_elements < 2 {
            return Err(FullError::TooFewElements {
                value: self.n_elements,
            });
        }
        if !self.theta0.is_finite() {
            return Err(FullError::BadSetting {
                field: "theta0",
                value: self.theta0,
                reason: "must be finite",
            });
        }
        self.initial.validate()?;
        self.activation.validate()?;
        positive("dt", self.dt)?;
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return Err(FullError::BadSetting {
                field: "t_end",
                value: self.t_end,
                reason: "must be finite and >= 0",
            });
        }
        positive("output_interval", self.output_interval)?;
        for &t in &self.snapshot_times {
            if !t.is_finite() {
                return Err(FullError::BadSetting {
                    field: "snapshot_times",
                    value: t,
                    reason: "must be finite",
                });
            }
        }
        self.bounds.validate()?;
        for &f in &self.tip_force {
            if !f.is_finite() {
                return Err(FullError::BadSetting {
                    field: "tip_force",
                    value: f,
                    reason: "must be finite",
                });
            }
        }
        for f in &self.forcings {
            f.validate()?;
        }
        Ok(())
    }

    /// The paper's passive unfolding (Section IV-A-1): Table I (damping read literally),
    /// phi with k = 1.2, mu(0) = 0.2 L0, eps(0) = 20/L0, theta0 = pi/6, no activation, 5 s,
    /// snapshots every 0.25 s.
    pub fn unfolding() -> Self {
        let rod = RodParams::paper();
        let l0 = rod.length;
        Self {
            rod,
            drag: DragParams::paper(),
            damping: DampingParams::table_i_literal().into(),
            muscle: MuscleParams::paper(),
            n_elements: 100,
            theta0: std::f64::consts::FRAC_PI_6,
            initial: InitialCurvature::Lorentzian {
                k: 1.2,
                mu: 0.2 * l0,
                eps: 20.0 / l0,
            },
            activation: ActivationLaw::None,
            stepper: StepperId::PositionVerlet,
            dt: 1e-5,
            t_end: 5.0,
            output_interval: 1e-3,
            snapshot_times: (0..=20).map(|i| 0.25 * i as f64).collect(),
            bounds: DivergenceBounds::default(),
            tip_force: [0.0, 0.0],
            forcings: Vec::new(),
        }
    }

    /// The paper's bend propagation (Section IV-A-2): as [`FullModelConfig::unfolding`] plus the
    /// stiffening wave beta = 0.5, alpha = (0.2 + 0.8 t) L0, a = 200 1/m; 1.25 s, snapshots
    /// every 0.05 s.
    pub fn bend_propagation() -> Self {
        let mut c = Self::unfolding();
        c.activation = StiffeningWave::paper_bend_propagation(c.rod.length).into();
        c.t_end = 1.25;
        c.snapshot_times = (0..=25).map(|i| 0.05 * i as f64).collect();
        c
    }

    /// Builder: replaces the damping profiles (a [`DampingParams`] preset or any
    /// [`DampingLaw`]).
    pub fn with_damping(mut self, damping: impl Into<DampingLaw>) -> Self {
        self.damping = damping.into();
        self
    }

    /// Builder: replaces the activation (a [`StiffeningWave`] or any [`ActivationLaw`]).
    pub fn with_activation(mut self, activation: impl Into<ActivationLaw>) -> Self {
        self.activation = activation.into();
        self
    }

    /// Builder: appends a forcing plug-in ([`Forcing`]), e.g. [`crate::forcing::Gravity`].
    pub fn with_forcing(mut self, forcing: impl Forcing + 'static) -> Self {
        self.forcings.push(Arc::new(forcing));
        self
    }

    /// Builder: replaces the stepper and the time step [s].
    pub fn with_stepper(mut self, stepper: StepperId, dt: f64) -> Self {
        self.stepper = stepper;
        self.dt = dt;
        self
    }

    /// Builder: replaces the end time [s].
    pub fn with_t_end(mut self, t_end: f64) -> Self {
        self.t_end = t_end;
        self
    }

    /// Builder: replaces the number of elements.
    pub fn with_elements(mut self, n: usize) -> Self {
        self.n_elements = n;
        self
    }
}
