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
use cosserat_full::ode::FullRodOde;
use cosserat_full::{FullModelConfig, FullRod};
use rod_core::ansatz::Lorentzian;
use rod_core::integrate::test_models::TestModel;
use rod_core::integrate::test_models::{HarmonicOscillator, Pendulum};
#[cfg(not(feature = "peers"))]
use rod_core::integrate::work_precision::test_model_suite;
#[cfg(feature = "peers")]
use rod_core::integrate::work_precision::TestProblem;
use rod_core::integrate::work_precision::{
    dop853_sweep, dopri5_reference, dopri5_sweep, normalised_max_error, radau5_sweep, run_suite,
    tsit5_sweep, Method, Ode, OdeProblem, Options, Problem, Reference, Split, SplitProblem, Suite,
    WorkPrecisionError,
};
use rod_core::integrate::{JacobianStructure, OdeSystem, PEFRL, POSITION_VERLET};
use rod_core::params::DampingParams;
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
    test_suite(osc, repeats)
}

/// The pendulum suite (see the module docs).
pub fn pendulum_suite(repeats: usize) -> Result<Suite> {
    let p = Pendulum::new(2.0, 1.2, 0.5).map_err(|e| ScenarioError::Failed(e.to_string()))?;
    test_suite(p, repeats)
}

/// Relative tolerances of the peers (feature `peers`) in every first-order suite.
pub const PEER_RTOLS: [f64; 4] = [1e-4, 1e-6, 1e-8, 1e-10];

#[cfg(not(feature = "peers"))]
fn test_suite<M: TestModel + Clone + 'static>(model: M, repeats: usize) -> Result<Suite> {
    test_model_suite(model, 10, &options(repeats)).map_err(wp_err)
}

/// rod-core's [`test_model_suite`] rows, then the peers.
#[cfg(feature = "peers")]
fn test_suite<M: TestModel + Clone + 'static>(model: M, repeats: usize) -> Result<Suite> {
    use rod_core::integrate::work_precision::{
        bs3_sweep, PEFRL_STEPS_PER_PERIOD, RK4_STEPS_PER_PERIOD, VERLET_STEPS_PER_PERIOD,
    };
    let period = model.period();
    let problem = TestProblem::new(model, period, 10).map_err(wp_err)?;
    let mut m: Methods<'_, TestProblem<M>> = Vec::new();
    for n in VERLET_STEPS_PER_PERIOD {
        m.push(Box::new(
            Split::new(POSITION_VERLET, period / n).map_err(wp_err)?,
        ));
    }
    for n in PEFRL_STEPS_PER_PERIOD {
        m.push(Box::new(Split::new(PEFRL, period / n).map_err(wp_err)?));
    }
    for n in RK4_STEPS_PER_PERIOD {
        m.push(Box::new(Ode::rk4(period / n).map_err(wp_err)?));
    }
    m.extend(dopri5_sweep().map_err(wp_err)?);
    m.extend(dop853_sweep().map_err(wp_err)?);
    m.extend(tsit5_sweep().map_err(wp_err)?);
    m.extend(bs3_sweep().map_err(wp_err)?);
    m.extend(radau5_sweep().map_err(wp_err)?);
    m.extend(peers::sweep(&PEER_RTOLS));
    run_suite(
        &problem,
        &m,
        &dopri5_reference().map_err(wp_err)?,
        &options(repeats),
    )
    .map_err(wp_err)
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
    m.extend(dop853_sweep().map_err(wp_err)?);
    m.extend(tsit5_sweep().map_err(wp_err)?);
    m.extend(radau5_sweep().map_err(wp_err)?);
    #[cfg(feature = "peers")]
    m.extend(peers::sweep(&PEER_RTOLS));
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

/// The full rod's mechanical first-order system: [`FullRodOde`] without its four ledger
/// accumulators (dimension 6 N - 2), whose Jacobian is banded with bandwidths (9, 7), so that
/// radau5 factorises its Newton matrices in band storage (its differenced banded Jacobian
/// costs 17 right-hand sides; the ledger rows would make the matrix dense).
#[derive(Debug)]
pub struct FullMech {
    ode: FullRodOde,
    y: Vec<f64>,
    dy: Vec<f64>,
    m: usize,
}

impl FullMech {
    /// The mechanical system of `config` and its initial state.
    pub fn new(config: &FullModelConfig) -> std::result::Result<(Self, Vec<f64>), String> {
        let ode = FullRodOde::new(config).map_err(|e| e.to_string())?;
        let m = ode.mechanical_dim();
        let y = ode.initial_state().to_vec();
        let y0 = y[..m].to_vec();
        let dy = vec![0.0; y.len()];
        Ok((Self { ode, y, dy, m }, y0))
    }
}

impl OdeSystem for FullMech {
    fn dim(&self) -> usize {
        self.m
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.y[..self.m].copy_from_slice(y);
        self.ode.rhs(t, &self.y, &mut self.dy);
        dy.copy_from_slice(&self.dy[..self.m]);
    }
    fn abs_tol_scale(&self, i: usize) -> f64 {
        self.ode.abs_tol_scale(i)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        let (lower, upper) = self.ode.bandwidth();
        JacobianStructure::Banded { lower, upper }
    }
}

impl OdeProblem for FullProblem {
    type System = FullMech;
    fn build_ode(&self) -> Result<(FullMech, Vec<f64>), WorkPrecisionError> {
        FullMech::new(&self.config).map_err(|reason| WorkPrecisionError::Build {
            problem: "full".into(),
            reason,
        })
    }
    /// The same observables as [`SplitProblem::observe_split`]: the tip (node N) and the
    /// curvature (theta_i - theta_{i-1}) / dl0 at the internal nodes, theta_0 the clamped
    /// base angle.
    fn observe_ode(&self, _t: f64, y: &[f64], out: &mut Vec<f64>) {
        let n = self.config.n_elements;
        let b = FullRodOde::node_offset(n);
        out.push(y[b]);
        out.push(y[b + 1]);
        let dl0 = self.config.rod.length / n as f64;
        let theta0 = self.config.theta0;
        let theta = |e: usize| {
            if e == 0 {
                theta0
            } else {
                y[FullRodOde::element_offset(e)]
            }
        };
        out.extend((1..n).map(|i| (theta(i) - theta(i - 1)) / dl0));
    }
}

/// Relative tolerances of the explicit pairs (dopri5, dop853, tsit5) on the full rod: with
/// Table I's literal damping their steps are held by stability (h of about 3e-7 s), so
/// every tolerance costs about the same.
pub const FULL_EXPLICIT_RTOLS: [f64; 3] = [1e-4, 1e-6, 1e-8];
/// Relative tolerances of radau5 (banded Newton) on the full rod.
pub const FULL_RADAU5_RTOLS: [f64; 4] = [1e-3, 1e-4, 1e-5, 1e-6];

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

/// The full-rod suite (see the module docs) on `problem`: the splittings, and the
/// first-order methods on [`FullMech`] (explicit pairs at [`FULL_EXPLICIT_RTOLS`], radau5
/// banded at [`FULL_RADAU5_RTOLS`]) unless `splittings_only`.
pub fn full_suite_of(
    problem: &FullProblem,
    splittings_only: bool,
    repeats: usize,
) -> Result<Suite> {
    let mut m: Methods<'_, FullProblem> = Vec::new();
    for dt in FULL_VERLET_DTS {
        m.push(Box::new(Split::new(POSITION_VERLET, dt).map_err(wp_err)?));
    }
    for dt in FULL_PEFRL_DTS {
        m.push(Box::new(Split::new(PEFRL, dt).map_err(wp_err)?));
    }
    if !splittings_only {
        for rtol in FULL_EXPLICIT_RTOLS {
            m.push(Box::new(Ode::dopri5(rtol, 1e-3 * rtol).map_err(wp_err)?));
            m.push(Box::new(Ode::dop853(rtol, 1e-3 * rtol).map_err(wp_err)?));
            m.push(Box::new(Ode::tsit5(rtol, 1e-3 * rtol).map_err(wp_err)?));
        }
        for rtol in FULL_RADAU5_RTOLS {
            m.push(Box::new(Ode::radau5(rtol, 1e-3 * rtol).map_err(wp_err)?));
        }
    }
    let reference = Reference::new(
        Split::new(PEFRL, FULL_REFERENCE_DTS[0]).map_err(wp_err)?,
        Split::new(PEFRL, FULL_REFERENCE_DTS[1]).map_err(wp_err)?,
    );
    run_suite(problem, &m, &reference, &options(repeats)).map_err(wp_err)
}

/// The full-rod suite with Table I's literal damping (see the module docs).
pub fn full_suite(repeats: usize) -> Result<Suite> {
    full_suite_of(&FullProblem::paper_short(), false, repeats)
}

/// The full-rod suite with the elastica-octopus damping (c_t = 0.01 (r/r_base)^2,
/// c_r = 0.01 (r/r_base)^4: largest rate about 1.2e3 1/s).
pub fn full_octopus_suite(repeats: usize) -> Result<Suite> {
    let mut p = FullProblem::paper_short();
    p.config = p.config.with_damping(DampingParams::elastica_octopus());
    let mut s = full_suite_of(&p, false, repeats)?;
    s.model = "full-octopus".into();
    Ok(s)
}

/// The suite of `model` (`oscillator`, `pendulum`, `rom`, `full`, `full-octopus`).
pub fn suite(model: &str) -> Result<Suite> {
    match model {
        "oscillator" => oscillator_suite(5),
        "pendulum" => pendulum_suite(5),
        "rom" => rom_suite(3),
        "full" => full_suite(1),
        "full-octopus" => full_octopus_suite(1),
        other => Err(ScenarioError::field(
            "--model",
            format!("unknown model `{other}` (oscillator, pendulum, rom, full, full-octopus)"),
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
    fn full_first_order_form_observes_like_the_split_rod_and_converges() {
        let mut p = FullProblem::paper_short();
        p.config = p.config.with_damping(DampingParams::elastica_octopus());
        p.interval = 5e-4;
        p.samples = 2;
        let (sys, y0) = p.build_ode().unwrap();
        assert_eq!(sys.dim(), 6 * p.config.n_elements - 2);
        assert_eq!(
            sys.jacobian_structure(),
            JacobianStructure::Banded { lower: 9, upper: 7 }
        );
        // The same observables from the same initial state, by either form.
        let (mut a, mut b) = (Vec::new(), Vec::new());
        p.observe_ode(0.0, &y0, &mut a);
        let mut rod = p.build_split().unwrap();
        p.observe_split(&mut rod, 0.0, &mut b);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()), "{x} vs {y}");
        }
        let m: Methods<'_, FullProblem> = vec![
            Box::new(Ode::dopri5(1e-5, 1e-8).unwrap()),
            Box::new(Ode::dopri5(1e-8, 1e-11).unwrap()),
            Box::new(Ode::radau5(1e-4, 1e-7).unwrap()),
            Box::new(Ode::radau5(1e-7, 1e-10).unwrap()),
        ];
        let reference = Reference::new(
            Split::new(PEFRL, 2.5e-6).unwrap(),
            Split::new(PEFRL, 1.25e-6).unwrap(),
        );
        let s = run_suite(&p, &m, &reference, &options(1)).unwrap();
        assert!(s.reference.passed, "{:?}", s.reference);
        assert!(s.rows.iter().all(|r| r.failure.is_none()), "{:?}", s.rows);
        assert!(s.rows[1].error < s.rows[0].error, "{:?}", s.rows);
        assert!(s.rows[3].error < s.rows[2].error, "{:?}", s.rows);
        assert!(
            s.rows[1].error < 1e-5 && s.rows[3].error < 1e-4,
            "{:?}",
            s.rows
        );
    }

    #[cfg(feature = "peers")]
    #[test]
    fn peers_converge_on_the_oscillator_and_the_rom() {
        use rod_core::integrate::work_precision::TestProblem;
        let osc = HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0).unwrap();
        let problem = TestProblem::new(osc, 1.0, 2).unwrap();
        for peer in peers::Peer::ALL {
            // TR-BDF2 (second order) exceeds diffsol's 5000-step budget below about 1e-7.
            let loose = peers::PeerMethod { peer, rtol: 1e-4 };
            let tight = peers::PeerMethod { peer, rtol: 1e-6 };
            let m: Methods<'_, TestProblem<HarmonicOscillator>> =
                vec![Box::new(loose), Box::new(tight)];
            let s = run_suite(&problem, &m, &dopri5_reference().unwrap(), &options(1)).unwrap();
            println!("{:?}", s.rows);
            assert!(s.rows.iter().all(|r| r.failure.is_none()), "{:?}", s.rows);
            assert!(s.rows[1].error < s.rows[0].error, "{:?}", s.rows);
            assert!(s.rows[1].error < 1e-3, "{:?}", s.rows);
            assert!(s.rows[0].rhs_evals > 0 && s.rows[0].steps > 0);
        }
        let mut p = RomProblem::paper().unwrap();
        p.interval = 0.01;
        p.samples = 2;
        let m: Methods<'_, RomProblem> = peers::sweep(&[1e-6]);
        let s = run_suite(&p, &m, &dopri5_reference().unwrap(), &options(1)).unwrap();
        for r in &s.rows {
            println!("{r:?}");
            assert!(r.failure.is_none() && r.error < 1e-3, "{r:?}");
        }
    }

    #[test]
    fn unknown_model_is_a_usage_error() {
        match suite("nope") {
            Err(e) => assert!(e.is_input(), "{e}"),
            Ok(_) => panic!("accepted an unknown model"),
        }
    }
}

/// Peer integrators from other crates as work-precision [`Method`]s (cargo feature `peers`):
/// the same problem, reference and error measure as the rows of our own methods.
///
/// - diffsol 0.20 (nalgebra dense matrices and LU): `diffsol-tsit45` (explicit Tsitouras
///   5(4)), `diffsol-esdirk34` and `diffsol-tr_bdf2` (singly diagonally implicit RK),
///   `diffsol-bdf` (variable-order BDF). Stepped with `step()`, samples from `interpolate`
///   (dense output, no forced steps). Jacobian-vector products: from the system's exact
///   Jacobian where it has one (the ROM's, `OdeSystem::jacobian`), else forward differences
///   of the right-hand side (counted as right-hand sides).
/// - ode_solvers 0.6: `ode_solvers-dopri5`, `ode_solvers-dop853`, output every sample
///   interval by their dense output. Their absolute tolerance is one number, so they
///   integrate the state divided by `OdeSystem::abs_tol_scale` (the per-component scale our
///   methods apply to atol; rtol is scale-free). They integrate one output interval past
///   the last sample: ode_solvers 0.6.2's state at its own end point is wrong when that
///   point is on its output grid (see `run_ode_solvers`).
///
/// Tolerances: rtol as the row's setting and atol = 1e-3 rtol, each scaled per component,
/// like our adaptive rows. rhs_evals counts every call of the system's right-hand side.
#[cfg(feature = "peers")]
pub mod peers {
    use rod_core::integrate::work_precision::{Method, OdeProblem, RunOutput, WorkPrecisionError};
    use rod_core::integrate::{JacobianMatrix, OdeSystem};
    use std::cell::{Cell, RefCell};
    use std::time::Instant;

    /// A peer method.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Peer {
        /// diffsol's explicit Tsitouras 5(4).
        DiffsolTsit45,
        /// diffsol's ESDIRK 3(4).
        DiffsolEsdirk34,
        /// diffsol's TR-BDF2.
        DiffsolTrBdf2,
        /// diffsol's variable-order BDF.
        DiffsolBdf,
        /// ode_solvers' Dormand-Prince 5(4).
        OdeSolversDopri5,
        /// ode_solvers' Dormand-Prince 8(5,3).
        OdeSolversDop853,
    }

    impl Peer {
        /// Every peer that the suites run.
        pub const ALL: [Peer; 6] = [
            Peer::DiffsolTsit45,
            Peer::DiffsolEsdirk34,
            Peer::DiffsolTrBdf2,
            Peer::DiffsolBdf,
            Peer::OdeSolversDopri5,
            Peer::OdeSolversDop853,
        ];

        /// The stepper id (interface.md: prefixed by the crate).
        pub fn id(self) -> &'static str {
            match self {
                Peer::DiffsolTsit45 => "diffsol-tsit45",
                Peer::DiffsolEsdirk34 => "diffsol-esdirk34",
                Peer::DiffsolTrBdf2 => "diffsol-tr_bdf2",
                Peer::DiffsolBdf => "diffsol-bdf",
                Peer::OdeSolversDopri5 => "ode_solvers-dopri5",
                Peer::OdeSolversDop853 => "ode_solvers-dop853",
            }
        }
    }

    /// A peer at relative tolerance `rtol` (atol = 1e-3 rtol, scaled per component).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct PeerMethod {
        /// The peer.
        pub peer: Peer,
        /// Relative tolerance.
        pub rtol: f64,
    }

    /// Every peer at each of `rtols`.
    pub fn sweep<'a, P: OdeProblem + 'a>(rtols: &[f64]) -> Vec<Box<dyn Method<P> + 'a>> {
        let mut m: Vec<Box<dyn Method<P> + 'a>> = Vec::new();
        for peer in Peer::ALL {
            for &rtol in rtols {
                m.push(Box::new(PeerMethod { peer, rtol }));
            }
        }
        m
    }

    fn fail(problem: &str, reason: String) -> WorkPrecisionError {
        WorkPrecisionError::Build {
            problem: problem.into(),
            reason,
        }
    }

    /// The system behind shared references (the peers' closures are `Fn`), with counters.
    struct Shared<S> {
        sys: RefCell<S>,
        buf: RefCell<(Vec<f64>, Vec<f64>, Vec<f64>)>,
        scale: Vec<f64>,
        evals: Cell<usize>,
        jac: RefCell<Option<(f64, Vec<f64>, Vec<f64>)>>,
        exact_jac: Cell<bool>,
    }

    impl<S: OdeSystem> Shared<S> {
        fn new(sys: S) -> Self {
            let n = sys.dim();
            let scale = (0..n).map(|i| sys.abs_tol_scale(i)).collect();
            Self {
                sys: RefCell::new(sys),
                buf: RefCell::new((vec![0.0; n], vec![0.0; n], vec![0.0; n])),
                scale,
                evals: Cell::new(0),
                jac: RefCell::new(None),
                exact_jac: Cell::new(true),
            }
        }

        /// dy = f(t, y) (unscaled variables).
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            self.evals.set(self.evals.get() + 1);
            self.sys.borrow_mut().rhs(t, y, dy);
        }

        /// out = J(t, y) v: the exact Jacobian (cached per (t, y)) or a forward difference.
        fn jac_vec(&self, t: f64, y: &[f64], v: &[f64], out: &mut [f64]) {
            let n = y.len();
            if self.exact_jac.get() {
                let mut cache = self.jac.borrow_mut();
                let hit = cache
                    .as_ref()
                    .is_some_and(|(tc, yc, _)| tc.to_bits() == t.to_bits() && yc == y);
                if !hit {
                    let mut jm = JacobianMatrix::dense(n);
                    if self.sys.borrow_mut().jacobian(t, y, &mut jm) {
                        let mut d = vec![0.0; n * n];
                        for i in 0..n {
                            for j in 0..n {
                                d[i * n + j] = jm.get(i, j);
                            }
                        }
                        *cache = Some((t, y.to_vec(), d));
                    } else {
                        self.exact_jac.set(false);
                    }
                }
                if let Some((_, _, d)) = cache.as_ref() {
                    for i in 0..n {
                        out[i] = (0..n).map(|j| d[i * n + j] * v[j]).sum();
                    }
                    return;
                }
            }
            let mut b = self.buf.borrow_mut();
            let (yp, f0, f1) = &mut *b;
            let vn = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if vn == 0.0 {
                out.iter_mut().for_each(|o| *o = 0.0);
                return;
            }
            let yn = y.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let h = f64::EPSILON.sqrt() * yn.max(1e-8) / vn;
            for i in 0..n {
                yp[i] = y[i] + h * v[i];
            }
            self.rhs(t, y, f0);
            self.rhs(t, yp, f1);
            for i in 0..n {
                out[i] = (f1[i] - f0[i]) / h;
            }
        }
    }

    impl<P: OdeProblem> Method<P> for PeerMethod {
        fn stepper(&self) -> String {
            self.peer.id().to_string()
        }

        fn setting(&self) -> f64 {
            self.rtol
        }

        fn run(&self, problem: &P) -> Result<(RunOutput, f64), WorkPrecisionError> {
            let (sys, y0) = problem.build_ode()?;
            let shared = Shared::new(sys);
            let name = problem.name();
            let start = Instant::now();
            let out = match self.peer {
                Peer::OdeSolversDopri5 | Peer::OdeSolversDop853 => {
                    run_ode_solvers(self, problem, &shared, &y0)
                }
                _ => run_diffsol(self, problem, &shared, &y0),
            }
            .map_err(|e| fail(&name, format!("{}: {e}", self.peer.id())))?;
            Ok((out, start.elapsed().as_secs_f64()))
        }
    }

    fn run_diffsol<P: OdeProblem>(
        m: &PeerMethod,
        problem: &P,
        sh: &Shared<P::System>,
        y0: &[f64],
    ) -> Result<RunOutput, String> {
        use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
        type M = NalgebraMat<f64>;
        type Ls = NalgebraLU<f64>;
        let n = y0.len();
        let t0 = problem.t0();
        let atol: Vec<f64> = sh.scale.iter().map(|s| 1e-3 * m.rtol * s).collect();
        let y_init = y0.to_vec();
        let built = OdeBuilder::<M>::new()
            .t0(t0)
            .rtol(m.rtol)
            .atol(atol)
            .rhs_implicit(
                |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| sh.rhs(t, x, y),
                |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| sh.jac_vec(t, x, v, y),
            )
            .init(
                move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y_init),
                n,
            )
            .build()
            .map_err(|e| e.to_string())?;
        let mut observables = Vec::with_capacity(problem.n_samples() * problem.width());
        let mut steps = 0usize;
        let mut yk = vec![0.0; n];
        let mut drive = |solver: &mut dyn FnMut() -> Result<(f64, bool), String>,
                         interp: &mut dyn FnMut(f64, &mut [f64]) -> Result<(), String>|
         -> Result<Option<String>, String> {
            let mut t = t0;
            for k in 1..=problem.n_samples() {
                let tk = problem.sample_time(k);
                while t < tk {
                    // A solver failure (e.g. diffsol's step budget) is the row's failure.
                    let (tn, _) = match solver() {
                        Ok(v) => v,
                        Err(e) => return Ok(Some(e)),
                    };
                    t = tn;
                    steps += 1;
                    if steps > 5_000_000 {
                        return Ok(Some("more than 5e6 steps".into()));
                    }
                }
                if let Err(e) = interp(tk, &mut yk) {
                    return Ok(Some(e));
                }
                if yk.iter().any(|v| !v.is_finite()) {
                    return Ok(Some(format!("non-finite state at t = {tk}")));
                }
                problem.observe_ode(tk, &yk, &mut observables);
            }
            Ok(None)
        };
        macro_rules! go {
            ($solver:expr) => {{
                let mut s = $solver.map_err(|e| e.to_string())?;
                let cell = RefCell::new(&mut s);
                let mut step = || -> Result<(f64, bool), String> {
                    let mut s = cell.borrow_mut();
                    let r = s.step().map_err(|e| e.to_string())?;
                    Ok((s.state().t, matches!(r, OdeSolverStopReason::TstopReached)))
                };
                let mut interp = |t: f64, y: &mut [f64]| -> Result<(), String> {
                    let v = cell.borrow().interpolate(t).map_err(|e| e.to_string())?;
                    for (i, yi) in y.iter_mut().enumerate() {
                        *yi = v[i];
                    }
                    Ok(())
                };
                drive(&mut step, &mut interp)?
            }};
        }
        let failure = match m.peer {
            Peer::DiffsolTsit45 => go!(built.tsit45()),
            Peer::DiffsolEsdirk34 => go!(built.esdirk34::<Ls>()),
            Peer::DiffsolTrBdf2 => go!(built.tr_bdf2::<Ls>()),
            _ => go!(built.bdf::<Ls>()),
        };
        Ok(RunOutput {
            observables,
            rhs_evals: sh.evals.get(),
            steps,
            failure,
        })
    }

    /// The system in scaled variables z = y / s for ode_solvers.
    struct Scaled<'a, S> {
        sh: &'a Shared<S>,
    }

    impl<S: OdeSystem> ode_solvers::System<f64, ode_solvers::DVector<f64>> for Scaled<'_, S> {
        fn system(
            &self,
            t: f64,
            z: &ode_solvers::DVector<f64>,
            dz: &mut ode_solvers::DVector<f64>,
        ) {
            let mut b = self.sh.buf.borrow_mut();
            let (y, dy, _) = &mut *b;
            for i in 0..y.len() {
                y[i] = z[i] * self.sh.scale[i];
            }
            self.sh.rhs(t, y, dy);
            for i in 0..y.len() {
                dz[i] = dy[i] / self.sh.scale[i];
            }
        }
    }

    fn run_ode_solvers<P: OdeProblem>(
        m: &PeerMethod,
        problem: &P,
        sh: &Shared<P::System>,
        y0: &[f64],
    ) -> Result<RunOutput, String> {
        use ode_solvers::{DVector, Dop853, Dopri5};
        let n = y0.len();
        let z0 = DVector::from_iterator(n, (0..n).map(|i| y0[i] / sh.scale[i]));
        let (t0, dt) = (problem.t0(), problem.sample_interval());
        // One output interval past the last sample: ode_solvers 0.6.2 returns a wrong state
        // at x_end when x_end lands exactly on its dense-output grid (measured on the
        // oscillator y'' = -(2 pi)^2 y, x_end = 2, dx = 1: error 45 at rtol 1e-8 for Dopri5
        // and 243 for Dop853, while the points before it are right to 1e-8), so no sample
        // is taken at the solver's end point. The extra interval's right-hand sides are
        // counted (1 / n_samples more work than needed).
        let t_end = problem.sample_time(problem.n_samples()) + dt;
        let atol = 1e-3 * m.rtol;
        let sys = Scaled { sh };
        let (xs, zs, steps, err) = match m.peer {
            Peer::OdeSolversDopri5 => {
                let mut s = Dopri5::new(sys, t0, t_end, dt, z0, m.rtol, atol);
                let r = s.integrate();
                let steps = r.as_ref().map(|st| st.accepted_steps as usize).unwrap_or(0);
                let err = r.err().map(|e| format!("{e:?}"));
                (s.x_out().clone(), s.y_out().clone(), steps, err)
            }
            _ => {
                let mut s = Dop853::new(sys, t0, t_end, dt, z0, m.rtol, atol);
                let r = s.integrate();
                let steps = r.as_ref().map(|st| st.accepted_steps as usize).unwrap_or(0);
                let err = r.err().map(|e| format!("{e:?}"));
                (s.x_out().clone(), s.y_out().clone(), steps, err)
            }
        };
        let mut observables = Vec::with_capacity(problem.n_samples() * problem.width());
        let mut failure = err;
        let mut y = vec![0.0; n];
        for k in 1..=problem.n_samples() {
            let tk = problem.sample_time(k);
            // The output grid t0 + j dt: the sample is its j-th point.
            let Some(j) = xs
                .iter()
                .position(|&x| (x - tk).abs() <= 1e-9 * dt.max(tk.abs()))
            else {
                failure.get_or_insert_with(|| format!("no output at t = {tk}"));
                break;
            };
            for i in 0..n {
                y[i] = zs[j][i] * sh.scale[i];
            }
            problem.observe_ode(tk, &y, &mut observables);
        }
        Ok(RunOutput {
            observables,
            rhs_evals: sh.evals.get(),
            steps,
            failure,
        })
    }
}
