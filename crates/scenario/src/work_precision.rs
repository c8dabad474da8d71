//! Work-precision suites of the workspace's models: integrator error against cost for every
//! stepper that suits a model, on rod-core's generic harness
//! ([`rod_core::integrate::work_precision`]). `bendprop work-precision` prints and writes them.
//!
//! Models, error measures and settings (docs/benchmarks.md has the tables and the why):
//!
//! - `oscillator`: q'' = -omega^2 q, omega = 2 pi rad/s (T = 1 s), (q0, p0) = (1 m, 0),
//!   samples at t = 1..10 s; error = max over samples of the state error max(|dq|, |dp|)
//!   against the closed form. All four steppers.
//! - `pendulum`: theta'' = -omega0^2 sin theta, omega0 = 2 rad/s, (theta0, p0) = (1.2 rad,
//!   0.5 rad/s), samples at the exact multiples k T of its period (T = 4 K(k)/omega0), k = 1..10,
//!   where the exact state is the initial one; same error. All four steppers.
//! - `rom`: the paper's bend-propagation case (RomConfig::paper_bend_propagation, 1.25 s), samples
//!   every 0.05 s; error = max over samples of |d mu| / max|mu_ref| and |d eps| / max|eps_ref|
//!   (each coordinate relative to its own magnitude over the run). rk4, dopri5 and radau5
//!   (Radau IIA order 5 with the ROM's exact Jacobian, `bend_rom::RomWithJacobian`; its
//!   rhs_evals column does not count the Jacobian evaluations, each about as costly as a
//!   few right-hand sides: compare wall times).
//! - `full`: the full rod on the same case over 0.05 s (FullModelConfig::bend_propagation),
//!   samples every 5 ms; error = max over samples of the tip-position error / max|tip_ref| and
//!   of the curvature error at the internal nodes / max|kappa_ref|. position-verlet and pefrl.
//!
//! Reference: dopri5 at rtol 1e-13 and 1e-14 for the first-order models (errors of the test
//! models are measured against the closed form, the dopri5 reference is checked against it);
//! PEFRL at dt = 1.25e-7 s and 6.25e-8 s for the full rod.

use crate::error::{Result, ScenarioError};
use crate::write::write_atomic;
use bend_rom::simulate::build_system;
use bend_rom::{RomConfig, RomWithJacobian};
use cosserat_full::{FullModelConfig, FullRod};
use rod_core::ansatz::Lorentzian;
use rod_core::integrate::test_models::{HarmonicOscillator, Pendulum};
use rod_core::integrate::work_precision::{
    dopri5_reference, dopri5_sweep, normalised_max_error, radau5_sweep, run_suite,
    test_model_suite, Method, Ode, OdeProblem, Options, Problem, Reference, Split, SplitProblem,
    Suite, WorkPrecisionError,
};
use rod_core::integrate::{PEFRL, POSITION_VERLET};
use std::path::Path;

fn wp_err(e: WorkPrecisionError) -> ScenarioError {
    ScenarioError::run("work-precision", e)
}

type Methods<'a, P> = Vec<Box<dyn Method<P> + 'a>>;

fn options(repeats: usize) -> Options {
    Options {
        repeats,
        ..Options::default()
    }
}

/// The oscillator suite (see the module docs).
pub fn oscillator_suite(repeats: usize) -> Result<Suite> {
    let osc = HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0)
        .map_err(|e| ScenarioError::Failed(e.to_string()))?;
    test_model_suite(osc, 10, &options(repeats)).map_err(wp_err)
}

/// The pendulum suite (see the module docs).
pub fn pendulum_suite(repeats: usize) -> Result<Suite> {
    let p = Pendulum::new(2.0, 1.2, 0.5).map_err(|e| ScenarioError::Failed(e.to_string()))?;
    test_model_suite(p, 10, &options(repeats)).map_err(wp_err)
}

/// The ROM on a configuration, observables (mu, eps) every `interval` [s].
pub struct RomProblem {
    /// The run configuration (its integrator and output settings are ignored).
    pub config: RomConfig,
    /// Lorentzian gain k.
    pub k: f64,
    /// Sample interval [s].
    pub interval: f64,
    /// Number of samples.
    pub samples: usize,
}

impl RomProblem {
    /// The paper's bend-propagation case over 1.25 s, samples every 0.05 s.
    pub fn paper() -> Result<Self> {
        let config = RomConfig::paper_bend_propagation();
        let k = crate::builtin::PAPER_GAIN;
        let samples = 25;
        Ok(Self {
            interval: config.t_end / samples as f64,
            config,
            k,
            samples,
        })
    }
}

impl Problem for RomProblem {
    fn name(&self) -> String {
        "rom".into()
    }
    fn sample_interval(&self) -> f64 {
        self.interval
    }
    fn n_samples(&self) -> usize {
        self.samples
    }
    fn width(&self) -> usize {
        2
    }
    fn error(&self, approx: &[f64], reference: &[f64]) -> f64 {
        normalised_max_error(approx, reference, 2, &[0..1, 1..2])
    }
}

impl OdeProblem for RomProblem {
    /// The ROM with its exact Jacobian (used by radau5; the explicit methods see the same
    /// right-hand side).
    type System = RomWithJacobian<Lorentzian, 2>;
    fn build_ode(&self) -> Result<(Self::System, Vec<f64>), WorkPrecisionError> {
        let fail = |reason: String| WorkPrecisionError::Build {
            problem: "rom".into(),
            reason,
        };
        let ansatz = Lorentzian::new(self.k).map_err(|e| fail(e.to_string()))?;
        let (sys, y0) = build_system(ansatz, &self.config).map_err(|e| fail(e.to_string()))?;
        let sys = RomWithJacobian::new(sys).map_err(|e| fail(e.to_string()))?;
        Ok((sys, y0))
    }
    fn observe_ode(&self, _t: f64, y: &[f64], out: &mut Vec<f64>) {
        out.extend_from_slice(&y[..2]);
    }
}

/// RK4 steps of the ROM suite [s] (Table I: 1e-3 s).
pub const ROM_RK4_DTS: [f64; 5] = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4];

/// The ROM suite (see the module docs).
pub fn rom_suite(repeats: usize) -> Result<Suite> {
    let problem = RomProblem::paper()?;
    let mut m: Methods<'_, RomProblem> = Vec::new();
    for dt in ROM_RK4_DTS {
        m.push(Box::new(Ode::rk4(dt).map_err(wp_err)?));
    }
    m.extend(dopri5_sweep().map_err(wp_err)?);
    m.extend(radau5_sweep().map_err(wp_err)?);
    let reference = dopri5_reference().map_err(wp_err)?;
    run_suite(&problem, &m, &reference, &options(repeats)).map_err(wp_err)
}

/// The full rod on a configuration: observables tip (x, y) and the curvature at the internal
/// nodes, every `interval` [s].
pub struct FullProblem {
    /// The run configuration (stepper, dt, t_end and output settings are ignored).
    pub config: FullModelConfig,
    /// Sample interval [s].
    pub interval: f64,
    /// Number of samples.
    pub samples: usize,
}

impl FullProblem {
    /// The paper's bend-propagation case over the first 0.05 s, samples every 5 ms.
    pub fn paper_short() -> Self {
        Self {
            config: FullModelConfig::bend_propagation().with_t_end(0.05),
            interval: 0.005,
            samples: 10,
        }
    }
}

impl Problem for FullProblem {
    fn name(&self) -> String {
        "full".into()
    }
    fn sample_interval(&self) -> f64 {
        self.interval
    }
    fn n_samples(&self) -> usize {
        self.samples
    }
    fn width(&self) -> usize {
        2 + self.config.n_elements - 1
    }
    fn error(&self, approx: &[f64], reference: &[f64]) -> f64 {
        let w = self.width();
        normalised_max_error(approx, reference, w, &[0..2, 2..w])
    }
}

impl SplitProblem for FullProblem {
    type System = FullRod;
    fn build_split(&self) -> Result<FullRod, WorkPrecisionError> {
        FullRod::new(&self.config).map_err(|e| WorkPrecisionError::Build {
            problem: "full".into(),
            reason: e.to_string(),
        })
    }
    fn observe_split(&self, sys: &mut FullRod, _t: f64, out: &mut Vec<f64>) {
        let n = sys.n_elements();
        let dl0 = sys.dl0();
        let st = sys.state();
        out.push(st.x[n]);
        out.push(st.y[n]);
        out.extend((1..n).map(|i| st.curvature(i, dl0)));
    }
}

/// Position-Verlet steps of the full-rod suite [s].
pub const FULL_VERLET_DTS: [f64; 9] = [
    2.5e-4, 2e-4, 1e-4, 5e-5, 2.5e-5, 1e-5, 5e-6, 2.5e-6, 1.25e-6,
];
/// PEFRL steps of the full-rod suite [s].
pub const FULL_PEFRL_DTS: [f64; 6] = [1e-5, 5e-6, 4e-6, 2.5e-6, 2e-6, 1.25e-6];

/// PEFRL steps (fine, finer) of the full-rod reference [s], 10x and 20x below the smallest
/// step of the suite, so that the check passes whether the rod's kick converges at order 1
/// (drag at the kick's start velocity) or at PEFRL's order (docs/benchmarks.md); round-off
/// (~1e-11 relative) is reached near 2e-7 s in the latter case.
pub const FULL_REFERENCE_DTS: [f64; 2] = [1.25e-7, 6.25e-8];

/// Largest linear damping rates (nodes c/m, elements c/J) of the full-rod case [1/s].
pub fn full_damping_rates() -> Result<[f64; 2]> {
    let rod = FullRod::new(&FullProblem::paper_short().config)
        .map_err(|e| ScenarioError::Failed(e.to_string()))?;
    Ok(rod.max_damping_rates())
}

/// The full-rod suite (see the module docs).
pub fn full_suite(repeats: usize) -> Result<Suite> {
    let problem = FullProblem::paper_short();
    let mut m: Methods<'_, FullProblem> = Vec::new();
    for dt in FULL_VERLET_DTS {
        m.push(Box::new(Split::new(POSITION_VERLET, dt).map_err(wp_err)?));
    }
    for dt in FULL_PEFRL_DTS {
        m.push(Box::new(Split::new(PEFRL, dt).map_err(wp_err)?));
    }
    let reference = Reference::new(
        Split::new(PEFRL, FULL_REFERENCE_DTS[0]).map_err(wp_err)?,
        Split::new(PEFRL, FULL_REFERENCE_DTS[1]).map_err(wp_err)?,
    );
    run_suite(&problem, &m, &reference, &options(repeats)).map_err(wp_err)
}

/// The suite of `model` (`oscillator`, `pendulum`, `rom`, `full`).
pub fn suite(model: &str) -> Result<Suite> {
    match model {
        "oscillator" => oscillator_suite(5),
        "pendulum" => pendulum_suite(5),
        "rom" => rom_suite(3),
        "full" => full_suite(3),
        other => Err(ScenarioError::field(
            "--model",
            format!("unknown model `{other}` (oscillator, pendulum, rom, full)"),
        )),
    }
}

/// Writes `work_precision.csv` and `work_precision.svg` of `suite` into `dir`.
pub fn write_outputs(dir: &Path, suite: &Suite, figure: bool) -> Result<()> {
    write_atomic(&dir.join("work_precision.csv"), suite.to_csv().as_bytes())?;
    if !figure {
        return Ok(());
    }
    write_figure(dir, suite)
}

#[cfg(not(feature = "figures"))]
fn write_figure(_dir: &Path, _suite: &Suite) -> Result<()> {
    Err(ScenarioError::Failed(
        "figures need the `figures` feature of the scenario crate".into(),
    ))
}

#[cfg(feature = "figures")]
fn write_figure(dir: &Path, suite: &Suite) -> Result<()> {
    use crate::figures::{error_label, WorkPrecisionFig};
    let r = &suite.reference;
    let title = format!(
        "work-precision: {} (reference {} {:e}/{:e}: {}, ratio {:.1e})",
        suite.model,
        r.stepper,
        r.fine_setting,
        r.finer_setting,
        if r.passed {
            "converged"
        } else {
            "NOT converged"
        },
        r.ratio
    );
    let fig = WorkPrecisionFig {
        suite,
        title,
        ylabel: error_label(&suite.model).to_string(),
    };
    crate::figures::write_figure(&dir.join("work_precision.svg"), &fig, false)
}

#[cfg(test)]
mod tests {
    //! The ROM and full-rod problems on tiny horizons (the CLI suites take seconds; these take
    //! well under one).
    use super::*;
    use rod_core::integrate::work_precision::{dopri5_reference, run_suite, Ode};

    #[test]
    fn rom_problem_converges_and_its_reference_passes() {
        let mut p = RomProblem::paper().unwrap();
        p.interval = 0.01;
        p.samples = 2;
        assert_eq!(p.width(), 2);
        let m: Methods<'_, RomProblem> = vec![
            Box::new(Ode::rk4(2e-3).unwrap()),
            Box::new(Ode::rk4(1e-3).unwrap()),
            Box::new(Ode::dopri5(1e-5, 1e-8).unwrap()),
            Box::new(Ode::dopri5(1e-8, 1e-11).unwrap()),
            Box::new(Ode::radau5(1e-5, 1e-8).unwrap()),
            Box::new(Ode::radau5(1e-8, 1e-11).unwrap()),
        ];
        let s = run_suite(&p, &m, &dopri5_reference().unwrap(), &options(1)).unwrap();
        assert!(s.reference.passed, "{:?}", s.reference);
        assert!(s.rows[5].error < s.rows[4].error, "{:?}", &s.rows[4..]);
        assert!(!s.reference.exact);
        let e: Vec<f64> = s.rows.iter().map(|r| r.error).collect();
        assert!(e.iter().all(|v| v.is_finite() && *v > 0.0), "{e:?}");
        assert!(e[1] < e[0] && e[3] < e[2], "{e:?}");
        assert_eq!(s.rows[1].rhs_evals, 4 * 20 + 1);
    }

    #[test]
    fn full_problem_observables_and_convergence() {
        let mut p = FullProblem::paper_short();
        p.interval = 5e-4;
        p.samples = 2;
        assert_eq!(p.width(), 2 + p.config.n_elements - 1);
        let mut rod = p.build_split().unwrap();
        let mut obs = Vec::new();
        p.observe_split(&mut rod, 0.0, &mut obs);
        assert_eq!(obs.len(), p.width());
        // The initial tip lies within one arm length of the base.
        let l0 = p.config.rod.length;
        assert!(obs[0].hypot(obs[1]) <= l0 * (1.0 + 1e-12));
        let m: Methods<'_, FullProblem> = vec![
            Box::new(Split::new(POSITION_VERLET, 1e-5).unwrap()),
            Box::new(Split::new(POSITION_VERLET, 5e-6).unwrap()),
        ];
        let reference = Reference::new(
            Split::new(POSITION_VERLET, 2.5e-7).unwrap(),
            Split::new(POSITION_VERLET, 1.25e-7).unwrap(),
        );
        let s = run_suite(&p, &m, &reference, &options(1)).unwrap();
        assert!(s.reference.passed, "{:?}", s.reference);
        assert!(s.rows[1].error < s.rows[0].error, "{:?}", s.rows);
        assert_eq!(s.rows[0].steps, 100);
        assert_eq!(s.rows[0].rhs_evals, 100);
    }

    #[test]
    fn unknown_model_is_a_usage_error() {
        match suite("nope") {
            Err(e) => assert!(e.is_input(), "{e}"),
            Ok(_) => panic!("accepted an unknown model"),
        }
    }
}
