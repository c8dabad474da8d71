//! Run configuration of the reduced-order model: plain serde data in SI units, validated once.
//!
//! [`RomConfig::paper_bend_propagation`] and [`RomConfig::paper_unfolding`] are the paper's two
//! scenarios (Section IV, Table I with the damping read literally). The configuration does not
//! name the curvature ansatz: the ansatz is the first argument of [`crate::simulate`] (any
//! `CurvatureAnsatz<N>`); [`AnsatzChoice`] names the built-in families for callers that pick
//! one from a file.

use crate::error::RomError;
use drag_muscle::{ActivationLaw, DampingLaw, StiffeningWave};
use rod_core::ansatz::{
    AffineCurvature, ConstantCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain,
};
use rod_core::error::{finite, non_negative, positive};
use rod_core::integrate::{Dop853, Dopri5, Dopri5Options, Rk4};
use rod_core::params::{DampingParams, DragParams, MuscleParams, RodParams};
use rod_core::RodError;
use serde::{Deserialize, Serialize};

/// The built-in curvature families, for callers that choose one by name (a scenario file, the
/// CLI). Any other `CurvatureAnsatz<N>` runs through [`crate::simulate`] directly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AnsatzChoice {
    /// The paper's phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2), q = (mu [m], eps [1/m]).
    Lorentzian {
        /// Gain k [-] (paper: 1.2; 1.65 for the experiment).
        k: f64,
    },
    /// The Lorentzian with its gain as a third coordinate, q = (mu [m], eps [1/m], k [-]).
    LorentzianGain,
    /// kappa(s) = q0 + q1 s, q = (kappa0 [1/m], kappa1 [1/m^2]).
    Affine,
    /// kappa(s) = q0, q = (kappa0 [1/m]).
    Constant,
}

impl AnsatzChoice {
    /// Number of generalised coordinates N.
    pub fn dim(&self) -> usize {
        self.names().len()
    }

    /// Coordinate names, e.g. `["mu", "eps"]`.
    pub fn names(&self) -> Vec<&'static str> {
        match self {
            AnsatzChoice::Lorentzian { k } => Lorentzian { k: *k }.names().to_vec(),
            AnsatzChoice::LorentzianGain => LorentzianGain.names().to_vec(),
            AnsatzChoice::Affine => AffineCurvature.names().to_vec(),
            AnsatzChoice::Constant => ConstantCurvature.names().to_vec(),
        }
    }

    /// Checks the family's own parameters (the Lorentzian's gain k > 0, finite).
    pub fn validate(&self) -> Result<(), RomError> {
        if let AnsatzChoice::Lorentzian { k } = self {
            Lorentzian::new(*k)?;
        }
        Ok(())
    }
}

/// Composite Gauss-Legendre rule on [0, L0]: `panels` equal panels of `order` nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadratureConfig {
    /// Number of equal panels (>= 1).
    pub panels: usize,
    /// Gauss-Legendre nodes per panel (>= 1).
    pub order: usize,
}

impl Default for QuadratureConfig {
    /// 16 panels x 8 nodes (128 nodes): the quadrature study (docs/rom.md) finds that it
    /// reproduces a 128 x 10 rule to 6e-11 relative in (mu, eps) at t = 1 s of the paper's
    /// bend-propagation run (16 x 10: 3e-11; 16 x 6: 1e-8; 8 x 10: 1e-8; 4 x 10: 4e-6), and
    /// the c4 = 0 stop time to 1.4e-8 s. A panel count that is a multiple of 8 fills the fused
    /// kernel's blocks exactly ([`crate::kernel`]).
    fn default() -> Self {
        Self {
            panels: 16,
            order: 8,
        }
    }
}

/// The time integrator of a ROM run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorConfig {
    /// Adaptive Dormand-Prince 5(4) with dense output; the det M event is located on the
    /// interpolant.
    Dopri5 {
        /// Relative tolerance (default 1e-6).
        rtol: f64,
        /// Absolute tolerance as a fraction of each state component's characteristic size
        /// (default 1e-6): component i gets atol |q0_i| for a coordinate, atol |q0_i| / (1 s)
        /// for its rate, atol for the energy accumulators (already divided by E_ref); see
        /// [`crate::dynamics::RomSystem::set_tolerance_scales`].
        atol: f64,
        /// Step-size floor [s] (default 1e-12): a smaller step stops the run as diverged.
        h_min: f64,
        /// Maximum number of accepted + rejected steps (default 10^7).
        max_steps: usize,
    },
    /// Adaptive Dormand-Prince 8(5,3) with its seventh-order dense output (same settings and
    /// meaning as `Dopri5`). On the paper's bend-propagation run it does not pay: with output
    /// every 1 ms every step needs the three extra dense-output stages, so at rtol = atol =
    /// 1e-9 it takes 338 steps and 5333 right-hand sides against Dopri5's 800 and 4814, for an
    /// error about 17x larger (docs/benchmarks.md 5.3); it is cheapest at loose tolerances.
    Dop853 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance as a fraction of each state component's characteristic size
        /// (as for `Dopri5`).
        atol: f64,
        /// Step-size floor [s]: a smaller step stops the run as diverged.
        h_min: f64,
        /// Maximum number of accepted + rejected steps.
        max_steps: usize,
    },
    /// Classical fixed-step RK4 (Table I: dt = 1e-3 s).
    Rk4 {
        /// Step [s].
        dt: f64,
    },
}

impl Default for IntegratorConfig {
    /// Dopri5 at rtol = atol = 1e-6 (atol relative to each component's size): on the paper's
    /// bend-propagation run 233 steps (1412 right-hand sides), eps within 8e-8 relative, mu
    /// within 1.3e-9 m and the energy balance within 2.1e-7 of E0 against an rtol-1e-13 run
    /// (docs/rom.md §4).
    fn default() -> Self {
        Self::dopri5(1e-6, 1e-6)
    }
}

impl IntegratorConfig {
    /// Dopri5 with the given tolerances and the default floor and step budget.
    pub fn dopri5(rtol: f64, atol: f64) -> Self {
        IntegratorConfig::Dopri5 {
            rtol,
            atol,
            h_min: 1e-12,
            max_steps: 10_000_000,
        }
    }

    /// Dop853 with the given tolerances and the default floor and step budget of
    /// [`IntegratorConfig::dopri5`].
    pub fn dop853(rtol: f64, atol: f64) -> Self {
        IntegratorConfig::Dop853 {
            rtol,
            atol,
            h_min: 1e-12,
            max_steps: 10_000_000,
        }
    }

    /// RK4 at Table I's dt = 1e-3 s.
    pub fn rk4_paper() -> Self {
        IntegratorConfig::Rk4 { dt: 1e-3 }
    }

    /// Stepper id (`dopri5`, `dop853` or `rk4`, interface.md).
    pub fn id(&self) -> &'static str {
        match self {
            IntegratorConfig::Dopri5 { .. } => "dopri5",
            IntegratorConfig::Dop853 { .. } => "dop853",
            IntegratorConfig::Rk4 { .. } => "rk4",
        }
    }

    /// Positive finite tolerances, floor and step.
    pub fn validate(&self) -> Result<(), RodError> {
        match self {
            IntegratorConfig::Dopri5 {
                rtol,
                atol,
                h_min,
                max_steps,
            }
            | IntegratorConfig::Dop853 {
                rtol,
                atol,
                h_min,
                max_steps,
            } => {
                positive("rtol", *rtol)?;
                positive("atol", *atol)?;
                positive("h_min", *h_min)?;
                if *max_steps == 0 {
                    return Err(RodError::BadCount {
                        field: "max_steps",
                        value: 0,
                        reason: "at least one step",
                    });
                }
            }
            IntegratorConfig::Rk4 { dt } => {
                positive("dt", *dt)?;
            }
        }
        Ok(())
    }

    /// The rod-core Dopri5 stepper for a run of length `span` [s] (h_max = span).
    pub fn dopri5_stepper(rtol: f64, atol: f64, h_min: f64, max_steps: usize, span: f64) -> Dopri5 {
        Dopri5 {
            opts: Dopri5Options {
                rtol,
                atol,
                h_init: None,
                h_min,
                h_max: span.max(h_min),
                max_steps,
            },
        }
    }

    /// The rod-core Dop853 stepper for a run of length `span` [s] (h_max = span).
    pub fn dop853_stepper(rtol: f64, atol: f64, h_min: f64, max_steps: usize, span: f64) -> Dop853 {
        Dop853 {
            opts: Dopri5Options {
                rtol,
                atol,
                h_init: None,
                h_min,
                h_max: span.max(h_min),
                max_steps,
            },
        }
    }

    /// The rod-core RK4 stepper.
    pub fn rk4_stepper(dt: f64) -> Rk4 {
        Rk4 { dt }
    }
}

/// Form of the equations of motion integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EquationForm {
    /// y = (q, qdot): M(q) qddot = -h(q, qdot) - dV/dq - dD/dqdot (default, cheapest).
    #[default]
    EulerLagrange,
    /// y = (q, p), p = M(q) qdot: the paper's eq. (rom).
    Hamiltonian,
}

/// Everything a ROM run needs besides the ansatz (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RomConfig {
    /// Rod geometry and material (Table I).
    pub rod: RodParams,
    /// Fluid drag (Table I).
    pub drag: DragParams,
    /// Linear damping: the power law c0 (r/r_base)^p of [`DampingParams`] (Table I read
    /// literally by default; serde form: its table) or any `drag_muscle::DampingProfile`
    /// (`DampingLaw::Custom`, not serialisable), c_t(s) [kg/(m s)] on forces and c_r(s)
    /// [kg m/s] on couples.
    #[serde(with = "drag_muscle::damping::serde_law")]
    pub damping: DampingLaw,
    /// Muscle rigidity factors (only zeta2 acts on the inextensible ROM).
    pub muscle: MuscleParams,
    /// Base orientation theta0 [rad].
    pub theta0: f64,
    /// Muscle activation u(s, t) in [0, 1]: none, the stiffening wave (the fast path; serde
    /// form: an optional `StiffeningWave` table, absent for none) or any
    /// `drag_muscle::Activation` (`ActivationLaw::Custom`, not serialisable).
    #[serde(
        default,
        with = "drag_muscle::activation::serde_law",
        skip_serializing_if = "ActivationLaw::is_none"
    )]
    pub activation: ActivationLaw,
    /// Initial coordinates q(0): N entries, one per coordinate of the ansatz, in its units
    /// (checked against the ansatz when a model or run is built).
    pub q0: Vec<f64>,
    /// Initial rates qdot(0) (N entries, or empty for zeros) [units of q per s].
    #[serde(default)]
    pub qdot0: Vec<f64>,
    /// Quadrature on [0, L0].
    #[serde(default)]
    pub quadrature: QuadratureConfig,
    /// Stop threshold on det M(q) (paper: 1e-16 for (mu [m], eps [1/m]); in the units of the
    /// ansatz's coordinates).
    #[serde(default = "default_det_threshold")]
    pub det_threshold: f64,
    /// Time integrator.
    #[serde(default)]
    pub integrator: IntegratorConfig,
    /// Equation form integrated.
    #[serde(default)]
    pub form: EquationForm,
    /// End time [s].
    pub t_end: f64,
    /// Output sampling interval [s] (default 1e-3).
    #[serde(default = "default_output_interval")]
    pub output_interval: f64,
}

fn default_det_threshold() -> f64 {
    1e-16
}

fn default_output_interval() -> f64 {
    1e-3
}

impl RomConfig {
    /// The paper's passive unfolding (Section IV-A), for the Lorentzian with k = 1.2:
    /// mu(0) = 0.2 L0, eps(0) = 20/L0, theta0 = pi/6, no activation, Table I drag and damping
    /// (literal), t_end = 5 s.
    pub fn paper_unfolding() -> Self {
        let rod = RodParams::paper();
        Self {
            rod,
            drag: DragParams::paper(),
            damping: DampingParams::table_i_literal().into(),
            muscle: MuscleParams::paper(),
            theta0: std::f64::consts::FRAC_PI_6,
            activation: ActivationLaw::None,
            q0: vec![0.2 * rod.length, 20.0 / rod.length],
            qdot0: vec![0.0, 0.0],
            quadrature: QuadratureConfig::default(),
            det_threshold: default_det_threshold(),
            integrator: IntegratorConfig::default(),
            form: EquationForm::EulerLagrange,
            t_end: 5.0,
            output_interval: default_output_interval(),
        }
    }

    /// The paper's bend propagation (Section IV-A): as [`RomConfig::paper_unfolding`] with the
    /// stiffening wave alpha = (0.2 + 0.8 t) L0, beta = 0.5, a = 200 1/m, t_end = 1.25 s.
    pub fn paper_bend_propagation() -> Self {
        let mut c = Self::paper_unfolding();
        c.activation = StiffeningWave::paper_bend_propagation(c.rod.length).into();
        c.t_end = 1.25;
        c
    }

    /// The power-law damping parameters, if the damping is one (the built-in presets).
    pub fn damping_params(&self) -> Option<&DampingParams> {
        self.damping.as_power_law()
    }

    /// Validates every field that does not depend on the ansatz: parameters, the activation
    /// (a wave's schedules and steepness) and the damping (a power law's parameters; a custom
    /// profile is sampled and checked where a model is built), finite q0 and qdot0 entries,
    /// quadrature counts, threshold >= 0, integrator settings, t_end >= 0, output interval > 0.
    /// The lengths of q0 and qdot0 and the domain of q0 are checked against the ansatz by
    /// [`RomConfig::validate_for`].
    pub fn validate(&self) -> Result<(), RomError> {
        self.rod.validate()?;
        self.drag.validate()?;
        self.damping.validate()?;
        self.muscle.validate()?;
        finite("theta0", self.theta0)?;
        self.activation.validate()?;
        for v in &self.q0 {
            finite("q0", *v)?;
        }
        for v in &self.qdot0 {
            finite("qdot0", *v)?;
        }
        if self.quadrature.panels == 0 {
            return Err(RodError::BadCount {
                field: "quadrature.panels",
                value: 0,
                reason: "at least one panel",
            }
            .into());
        }
        if self.quadrature.order == 0 {
            return Err(RodError::BadCount {
                field: "quadrature.order",
                value: 0,
                reason: "at least one node per panel",
            }
            .into());
        }
        non_negative("det_threshold", self.det_threshold)?;
        self.integrator.validate()?;
        non_negative("t_end", self.t_end)?;
        positive("output_interval", self.output_interval)?;
        Ok(())
    }

    /// [`RomConfig::validate`], then q0 (N entries) and qdot0 (N entries or empty) against
    /// the ansatz's N coordinates — the error names the field, N and the coordinate names —
    /// and q0 inside the ansatz's domain ([`CurvatureAnsatz::check`]). Returns (q0, qdot0).
    pub fn validate_for<A: CurvatureAnsatz<N> + ?Sized, const N: usize>(
        &self,
        ansatz: &A,
    ) -> Result<([f64; N], [f64; N]), RomError> {
        self.validate()?;
        let names = ansatz.names().join(", ");
        let dim = |field: &'static str, got: usize| RomError::Dimension {
            field,
            expected: N,
            got,
            names: names.clone(),
        };
        let q0: [f64; N] = self
            .q0
            .as_slice()
            .try_into()
            .map_err(|_| dim("q0", self.q0.len()))?;
        let qd0: [f64; N] = if self.qdot0.is_empty() {
            [0.0; N]
        } else {
            self.qdot0
                .as_slice()
                .try_into()
                .map_err(|_| dim("qdot0", self.qdot0.len()))?
        };
        ansatz.check(&q0)?;
        Ok((q0, qd0))
    }
}
