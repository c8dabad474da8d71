//! Running a scenario with either model, into one model-agnostic result ([`ModelRun`]) that
//! the writers, the comparison and the figures consume.
//!
//! ```no_run
//! use scenario::{run, Model, RunOptions, Scenario};
//! let sc = Scenario::builtin("bend-propagation").unwrap();
//! let rom = run(&sc, Model::Rom, &RunOptions::default()).unwrap();
//! let full = run(&sc, Model::Full, &RunOptions::default()).unwrap();
//! println!("{} / {}", rom.stop.id(), full.stop.id());
//! ```

use crate::error::{Result, ScenarioError};
use crate::schema::{limits, FullStepper, RomIntegrator, Scenario, TimeStep};
use crate::snapshot::{ansatz_snapshot, SNAPSHOT_POINTS};
use bend_rom::{EquationForm, IntegratorConfig, QuadratureConfig, RomConfig};
use cosserat_full::{DivergenceBounds, FullModelConfig, FullRod, InitialCurvature, StepperId};
use drag_muscle::ActivationLaw;
use rod_core::run::{CancelToken, RunStats, StopReason};

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Model {
    /// The discretised Cosserat rod (projected onto (mu, eps) at every sample).
    Full,
    /// The reduced-order model in (mu, eps).
    Rom,
}

impl Model {
    /// `full` or `rom`.
    pub fn id(self) -> &'static str {
        match self {
            Model::Full => "full",
            Model::Rom => "rom",
        }
    }

    /// `full Cosserat rod` or `reduced-order model`.
    pub fn long_name(self) -> &'static str {
        match self {
            Model::Full => "full Cosserat rod",
            Model::Rom => "reduced-order model",
        }
    }
}

/// One output sample: one row of states.csv (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Bend centre mu [m] (ROM coordinate, or the projection of the full model; NaN where
    /// the projection failed).
    pub mu: f64,
    /// Bend sharpness eps [1/m].
    pub eps: f64,
    /// Largest curvature along the arm [1/m].
    pub peak_kappa: f64,
    /// Its arc length [m].
    pub s_peak: f64,
    /// Tip x [m] (base at the origin).
    pub tip_x: f64,
    /// Tip y [m].
    pub tip_y: f64,
    /// Kinetic energy [J].
    pub kinetic: f64,
    /// Elastic potential V^e [J].
    pub elastic: f64,
    /// Rigidity potential V^r [J].
    pub muscle: f64,
    /// Energy dissipated since t = 0 [J].
    pub dissipated: f64,
    /// Work of the activation since t = 0 [J].
    pub muscle_work: f64,
}

/// A curvature and shape snapshot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Snapshot {
    /// Time [s].
    pub t: f64,
    /// Arc lengths of the curvature samples [m].
    pub s_kappa: Vec<f64>,
    /// Curvature [1/m].
    pub kappa: Vec<f64>,
    /// Arc lengths of the shape samples [m].
    pub s_shape: Vec<f64>,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
}

/// A finished (or stopped) run of one model on one scenario.
#[derive(Debug, Clone)]
pub struct ModelRun {
    /// Which model.
    pub model: Model,
    /// Scenario name.
    pub scenario: String,
    /// Requested horizon [s].
    pub t_end: f64,
    /// Time reached [s].
    pub t_reached: f64,
    /// Output samples (states.csv rows).
    pub samples: Vec<Sample>,
    /// Snapshots at the scenario's snapshot times (those reached).
    pub snapshots: Vec<Snapshot>,
    /// Why it stopped.
    pub stop: StopReason,
    /// Steps, evaluations, wall time of the integration loop.
    pub stats: RunStats,
    /// (mu, eps) projection time of the full model [s] (0 for the ROM).
    pub projection_seconds: f64,
    /// Model-specific summary entries (stepper, dt, rhs_evals, projection_failures, ...).
    pub extra: Vec<(String, serde_json::Value)>,
}

impl ModelRun {
    /// Largest finite peak curvature over the samples [1/m] (NaN without samples).
    pub fn max_peak_kappa(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.peak_kappa)
            .filter(|x| x.is_finite())
            .fold(f64::NAN, f64::max)
    }

    /// The sample nearest to time `t` (None without samples).
    pub fn sample_near(&self, t: f64) -> Option<&Sample> {
        self.samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
    }
}

/// Options of a scenario run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Cancellation (Ctrl-C, SIGTERM, a Python signal check): polled at every step.
    pub cancel: CancelToken,
    /// Replaces the scenario's activation (e.g. a user [`drag_muscle::Activation`] through
    /// [`ActivationLaw::custom`]); `None` keeps the scenario's.
    pub activation: Option<ActivationLaw>,
}

impl RunOptions {
    /// Options with this cancellation token.
    pub fn with_cancel(cancel: CancelToken) -> Self {
        Self {
            cancel,
            ..Self::default()
        }
    }
}

impl Scenario {
    /// The ROM configuration of this scenario (the Lorentzian with gain `initial.k`, Euler-
    /// Lagrange form, the scenario's quadrature, integrator and horizon).
    pub fn rom_config(&self) -> Result<RomConfig> {
        self.validate()?;
        let n = &self.numerics;
        Ok(RomConfig {
            rod: self.rod,
            drag: self.drag,
            damping: self.damping_params()?.into(),
            muscle: self.muscle,
            theta0: self.theta0_reduced(),
            activation: self.activation.clone().into(),
            q0: vec![self.initial.mu0, self.initial.eps0],
            qdot0: vec![0.0, 0.0],
            quadrature: QuadratureConfig {
                panels: n.rom_panels,
                order: n.rom_order,
            },
            det_threshold: n.det_threshold,
            integrator: match n.rom_integrator {
                RomIntegrator::Dopri5 => IntegratorConfig::dopri5(n.rtol, n.atol),
                RomIntegrator::Dop853 => IntegratorConfig::dop853(n.rtol, n.atol),
                RomIntegrator::Rk4 => IntegratorConfig::Rk4 { dt: n.dt_rom },
            },
            form: EquationForm::EulerLagrange,
            t_end: self.t_end,
            output_interval: self.output_interval,
        })
    }

    /// The full-rod configuration of this scenario (pure bending phi(s; mu0, eps0) at rest,
    /// the scenario's stepper, dt, elements and horizon, default divergence bounds). A
    /// `dt_full = "auto"` is resolved here ([`resolve_auto_dt`]).
    pub fn full_config(&self) -> Result<FullModelConfig> {
        self.validate_full()?;
        let n = &self.numerics;
        let mut cfg = FullModelConfig {
            rod: self.rod,
            drag: self.drag,
            damping: self.damping_params()?.into(),
            muscle: self.muscle,
            n_elements: n.n_elements,
            theta0: self.theta0_reduced(),
            initial: InitialCurvature::Lorentzian {
                k: self.initial.k,
                mu: self.initial.mu0,
                eps: self.initial.eps0,
            },
            activation: self.activation.clone().into(),
            stepper: match n.full_stepper {
                FullStepper::PositionVerlet => StepperId::PositionVerlet,
                FullStepper::Pefrl => StepperId::Pefrl,
            },
            dt: n.dt_full.value().unwrap_or(self.output_interval),
            t_end: self.t_end,
            output_interval: self.output_interval,
            snapshot_times: self.snapshot_times.clone(),
            bounds: DivergenceBounds::default(),
            tip_force: [0.0, 0.0],
            forcings: Vec::new(),
        };
        if n.dt_full == TimeStep::Auto {
            cfg.dt = resolve_auto_dt(&cfg)?;
        }
        Ok(cfg)
    }
}

/// The `auto` time step of a full-rod configuration [s]: [`cosserat_full::FullRod::auto_dt`]
/// of the rod `cfg` builds (its activation, rigidities, masses, damping; see
/// [`crate::schema::TimeStep::Auto`]).
pub fn resolve_auto_dt(cfg: &FullModelConfig) -> Result<f64> {
    let rod = FullRod::new(cfg).map_err(|e| ScenarioError::run("full-model time step", e))?;
    Ok(rod.auto_dt(cfg.output_interval))
}

/// Runs `model` on `sc`.
pub fn run(sc: &Scenario, model: Model, opts: &RunOptions) -> Result<ModelRun> {
    match model {
        Model::Rom => run_rom(sc, opts),
        Model::Full => run_full(sc, opts),
    }
}

/// Index of the sample nearest to each snapshot time, for times not beyond the last sample
/// (by more than half an output interval).
pub fn snapshot_indices(times: &[f64], sample_t: &[f64], interval: f64) -> Vec<(f64, usize)> {
    let mut out = Vec::new();
    let Some(&last) = sample_t.last() else {
        return out;
    };
    for &ts in times {
        if ts > last + 0.5 * interval {
            break;
        }
        let i = sample_t.partition_point(|&x| x < ts);
        let j = if i == 0 {
            0
        } else if i >= sample_t.len() {
            sample_t.len() - 1
        } else if (sample_t[i] - ts).abs() < (ts - sample_t[i - 1]).abs() {
            i
        } else {
            i - 1
        };
        out.push((ts, j));
    }
    out
}

/// One ROM run of the scenario (the paper's Lorentzian with the scenario's gain).
pub fn run_rom(sc: &Scenario, opts: &RunOptions) -> Result<ModelRun> {
    let mut cfg = sc.rom_config()?;
    if let Some(law) = &opts.activation {
        cfg.activation = law.clone();
    }
    let ansatz = sc.ansatz()?;
    let r = bend_rom::simulate(ansatz, &cfg, &mut rod_core::run::Never, &opts.cancel)
        .map_err(|e| rom_start_error(sc, e))?;
    // The last finite sample is the last one written (interface.md): a diverged run's final
    // non-finite state is dropped.
    let finite = r
        .samples
        .iter()
        .rposition(|s| s.q.iter().all(|x| x.is_finite()))
        .map_or(0, |i| i + 1);
    let samples: Vec<Sample> = r.samples[..finite]
        .iter()
        .map(|s| Sample {
            t: s.t,
            mu: s.q[0],
            eps: s.q[1],
            peak_kappa: s.peak_kappa,
            s_peak: s.s_peak,
            tip_x: s.tip[0],
            tip_y: s.tip[1],
            kinetic: s.kinetic,
            elastic: s.elastic,
            muscle: s.muscle,
            dissipated: s.dissipated,
            muscle_work: s.muscle_work,
        })
        .collect();
    let t_last = samples.last().map_or(0.0, |s| s.t);
    let snapshots = rom_snapshot_states(sc, &cfg, &samples, t_last, &opts.cancel)?
        .into_iter()
        .map(|(t, q)| {
            ansatz_snapshot(
                &ansatz,
                &q,
                sc.rod.length,
                sc.theta0_reduced(),
                t,
                SNAPSHOT_POINTS,
            )
        })
        .collect();
    Ok(ModelRun {
        model: Model::Rom,
        scenario: sc.name.clone(),
        t_end: sc.t_end,
        t_reached: r.t_reached,
        samples,
        snapshots,
        stop: r.stop.clone(),
        stats: r.stats,
        projection_seconds: 0.0,
        extra: vec![
            ("integrator".into(), r.integrator.clone().into()),
            ("rejected_steps".into(), r.stats.rejected.into()),
            ("rhs_evals".into(), r.stats.rhs_evals.into()),
        ],
    })
}

/// A ROM that cannot start (det M(q0) at or below the threshold, or not finite) is bad input:
/// the error names the `[initial]` field that most likely put it there, with every value.
fn rom_start_error(sc: &Scenario, e: bend_rom::RomError) -> ScenarioError {
    if let bend_rom::RomError::SingularStart { det, threshold } = e {
        let i = &sc.initial;
        let l0 = sc.rod.length;
        let field = if !(0.0..=l0).contains(&i.mu0) {
            "initial.mu0"
        } else if i.k < 1.0 {
            "initial.k"
        } else {
            "initial.eps0"
        };
        return ScenarioError::field(
            field,
            format!(
                "the ROM cannot start: det M(mu0, eps0) = {} is not above \
                 numerics.det_threshold = {} (mu0 = {} m on an arm of {} m, eps0 = {} 1/m, \
                 k = {}); put the bend on the arm, raise k, or lower numerics.det_threshold",
                crate::schema::show(det),
                crate::schema::show(threshold),
                crate::schema::show(i.mu0),
                crate::schema::show(l0),
                crate::schema::show(i.eps0),
                crate::schema::show(i.k)
            ),
        );
    }
    ScenarioError::run("ROM run", e)
}

/// A time `t` lies on the output grid i x `interval` (to 1e-9 of the interval).
fn on_grid(t: f64, interval: f64) -> bool {
    let k = (t / interval).round();
    (t - k * interval).abs() <= 1e-9 * interval
}

/// The ROM's state (mu, eps) at each snapshot time not beyond `t_last` [s], sampled exactly:
/// a time on the output grid takes that sample; the others come from a second run of the same
/// configuration whose output grid holds them (one run with the spacing of the off-grid times
/// when they all lie on a common grid, e.g. every 1/30 s; otherwise one short run per time,
/// ending at it). dopri5's steps do not depend on the output grid (dense output), so these
/// states are those of the main run; rk4 lands its steps on the output times.
fn rom_snapshot_states(
    sc: &Scenario,
    cfg: &RomConfig,
    samples: &[Sample],
    t_last: f64,
    cancel: &CancelToken,
) -> Result<Vec<(f64, [f64; 2])>> {
    let h = sc.output_interval;
    let mut out: Vec<(f64, Option<[f64; 2]>)> = Vec::new();
    let mut off = Vec::new();
    for &ts in &sc.snapshot_times {
        if ts > t_last + 1e-9 * h {
            break;
        }
        if on_grid(ts, h) || samples.is_empty() {
            let i = snapshot_indices(&[ts], &samples.iter().map(|s| s.t).collect::<Vec<_>>(), h)
                .first()
                .map_or(0, |&(_, i)| i);
            if let Some(s) = samples.get(i) {
                out.push((s.t, Some([s.mu, s.eps])));
            }
        } else {
            off.push(out.len());
            out.push((ts, None));
        }
    }
    if off.is_empty() {
        return Ok(out
            .into_iter()
            .filter_map(|(t, q)| q.map(|q| (t, q)))
            .collect());
    }
    let times: Vec<f64> = off.iter().map(|&j| out[j].0).collect();
    let ansatz = sc.ansatz()?;
    let run_to = |t_end: f64, interval: f64| -> Result<bend_rom::RomRun> {
        let mut c = cfg.clone();
        c.t_end = t_end;
        c.output_interval = interval;
        bend_rom::simulate(ansatz, &c, &mut rod_core::run::Never, cancel)
            .map_err(|e| rom_start_error(sc, e))
    };
    let q_of = |s: &bend_rom::RomSample| [s.q[0], s.q[1]];
    // A common grid: the smallest off-grid time as spacing.
    let d = times[0];
    let last = *times.last().unwrap_or(&d);
    let common = times.iter().all(|&t| on_grid(t, d)) && last / d <= limits::MAX_SAMPLES;
    if common {
        let r = run_to(last, d)?;
        for (&j, &t) in off.iter().zip(&times) {
            let k = (t / d).round() as usize;
            if let Some(s) = r.samples.get(k) {
                if (s.t - t).abs() <= 1e-9 * d && s.q.iter().all(|x| x.is_finite()) {
                    out[j].1 = Some(q_of(s));
                }
            }
        }
    } else {
        for (&j, &t) in off.iter().zip(&times) {
            if cancel.is_cancelled() {
                break;
            }
            let r = run_to(t, t)?;
            if let Some(s) = r.samples.last() {
                if (s.t - t).abs() <= 1e-9 * t && s.q.iter().all(|x| x.is_finite()) {
                    out[j].1 = Some(q_of(s));
                }
            }
        }
    }
    Ok(out
        .into_iter()
        .filter_map(|(t, q)| q.map(|q| (t, q)))
        .collect())
}

/// One full-rod run of the scenario, projected onto (mu, eps) at every sample
/// ([`crate::project::project_full_run`] with the scenario's gain k; `projection_seconds`
/// apart).
pub fn run_full(sc: &Scenario, opts: &RunOptions) -> Result<ModelRun> {
    let mut cfg = sc.full_config()?;
    if let Some(law) = &opts.activation {
        cfg.activation = law.clone();
        // The stable step depends on whether a muscle can stiffen the rod.
        if sc.numerics.dt_full == TimeStep::Auto {
            cfg.dt = resolve_auto_dt(&cfg)?;
        }
    }
    let r = cosserat_full::simulate(&cfg, &mut rod_core::run::Never, &opts.cancel)
        .map_err(|e| ScenarioError::run("full-model run", e))?;
    let ansatz = sc.ansatz()?;
    // A run stopped by a signal projects every sample it computed; a signal that arrives
    // during the projection of a finished run stops the projection there.
    let never = CancelToken::new();
    let proj = crate::project::project_full_run_cancel(
        &r,
        &ansatz,
        &fit::ProjectOptions::default(),
        if r.stop == StopReason::Interrupted {
            &never
        } else {
            &opts.cancel
        },
    );
    // Ctrl-C during the projection: the samples projected are what was computed.
    let mut r = r;
    if let Some(n) = proj.cancelled_at {
        let n = n.max(1).min(r.samples.len());
        r.samples.truncate(n);
        r.stop = StopReason::Interrupted;
        r.t_reached = r.samples.last().map_or(0.0, |s| s.t);
        let t = r.t_reached;
        r.snapshots.retain(|s| s.t <= t);
    }
    let samples: Vec<Sample> = r
        .samples
        .iter()
        .zip(&proj.q)
        .map(|(s, q)| Sample {
            t: s.t,
            mu: q[0],
            eps: q[1],
            peak_kappa: s.peak_kappa,
            s_peak: s.s_peak,
            tip_x: s.tip[0],
            tip_y: s.tip[1],
            kinetic: s.kinetic,
            elastic: s.elastic,
            muscle: s.muscle,
            dissipated: s.dissipated,
            muscle_work: s.muscle_work,
        })
        .collect();
    // Exact samples at the snapshot times (the run lands its steps on them).
    let snapshots = r
        .snapshots
        .iter()
        .map(|s| Snapshot {
            t: s.t,
            s_kappa: r.s_internal.clone(),
            kappa: s.kappa.clone(),
            s_shape: r.s_nodes.clone(),
            x: s.x.clone(),
            y: s.y.clone(),
        })
        .collect();
    Ok(ModelRun {
        model: Model::Full,
        scenario: sc.name.clone(),
        t_end: sc.t_end,
        t_reached: r.t_reached,
        samples,
        snapshots,
        stop: r.stop.clone(),
        stats: r.stats,
        projection_seconds: proj.seconds,
        extra: vec![
            ("stepper".into(), cfg.stepper.id().into()),
            ("dt".into(), crate::write::json_num(cfg.dt)),
            ("n_elements".into(), cfg.n_elements.into()),
            ("kicks".into(), r.stats.kicks.into()),
            ("projection_failures".into(), proj.failures.into()),
            (
                "projection_first_failure_t".into(),
                proj.first_failure
                    .map_or(serde_json::Value::Null, crate::write::json_num),
            ),
        ],
    })
}

#[cfg(test)]
// Exact comparisons are intended here (resolved steps are exact quotients).
#[allow(clippy::float_cmp)]
mod tests {
    use super::*;
    use crate::builtin::BUILTIN_NAMES;
    use drag_muscle::StiffeningWave;

    /// Largest |d mu| [m] and |d eps| / eps between the auto and the 1e-5 s runs of `name`
    /// over `t_end` [s] (every sample), and the auto run's summary dt.
    fn auto_vs_fixed(name: &str, t_end: Option<f64>) -> (f64, f64, f64) {
        let mut sc = Scenario::builtin(name).unwrap();
        if let Some(t) = t_end {
            sc.set_t_end(t).unwrap();
        }
        assert_eq!(sc.numerics.dt_full, TimeStep::Value(1e-5));
        let fixed = run_full(&sc, &RunOptions::default()).unwrap();
        sc.numerics.dt_full = TimeStep::Auto;
        let auto = run_full(&sc, &RunOptions::default()).unwrap();
        for r in [&fixed, &auto] {
            assert_eq!(r.stop.id(), "completed", "{name}: {}", r.stop.detail());
            assert_eq!(r.extra_value("projection_failures"), Some(0.0), "{name}");
        }
        assert_eq!(fixed.samples.len(), auto.samples.len(), "{name}");
        let (mut dmu, mut deps) = (0.0f64, 0.0f64);
        for (a, b) in auto.samples.iter().zip(&fixed.samples) {
            assert!((a.t - b.t).abs() < 1e-12, "{name}: t {} vs {}", a.t, b.t);
            dmu = dmu.max((a.mu - b.mu).abs());
            deps = deps.max(((a.eps - b.eps) / b.eps).abs());
        }
        let dt = auto.extra_value("dt").unwrap();
        println!(
            "{name}: auto dt = {dt:.6e} s ({} steps vs {}), max |d mu| = {dmu:.3e} m, max |d eps|/eps = {deps:.3e}",
            auto.stats.steps, fixed.stats.steps
        );
        (dmu, deps, dt)
    }

    impl ModelRun {
        fn extra_value(&self, key: &str) -> Option<f64> {
            self.extra
                .iter()
                .find(|(k, _)| k == key)
                .and_then(|(_, v)| v.as_f64())
        }
    }

    #[test]
    fn auto_is_stable_and_agrees_with_the_paper_step_on_every_builtin() {
        // 0.15 s of each scenario (the whole horizons: `cargo test -p scenario --
        // --ignored whole_horizons`).
        for name in BUILTIN_NAMES {
            let (dmu, deps, dt) = auto_vs_fixed(name, Some(0.15));
            assert!(dmu < 1e-4, "{name}: mu differs by {dmu} m");
            assert!(deps < 5e-3, "{name}: eps differs by {deps}");
            let k = 1e-3 / dt;
            assert!(
                (k - k.round()).abs() < 1e-9,
                "{name}: dt {dt} off the 1 ms grid"
            );
        }
    }

    #[test]
    #[ignore = "whole horizons, about a minute"]
    fn auto_agrees_with_the_paper_step_on_every_builtin_whole_horizons() {
        for name in BUILTIN_NAMES {
            let (dmu, deps, _) = auto_vs_fixed(name, None);
            assert!(dmu < 1e-4, "{name}: mu differs by {dmu} m");
            assert!(deps < 5e-3, "{name}: eps differs by {deps}");
        }
    }

    /// The case of `AUTO_SAFETY_UNDAMPED_ROTATION` through the scenario layer: bend propagation
    /// at beta = 1 without linear damping (its 0.9-factor step, 1e-3/8 s, diverges near
    /// t = 1.03 s: cosserat-full's tests/stability.rs) resolves to 1e-3/17 s and completes
    /// the whole horizon, as the 1e-5 s run does. Its curvature is far from a Lorentzian (the
    /// projection fails on 1245 of the 1251 samples at either step), so (mu, eps) are not
    /// compared here.
    #[test]
    fn auto_is_stable_on_an_undamped_strongly_activated_arm() {
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        sc.damping = crate::schema::DampingSpec {
            preset: crate::schema::DampingPreset::Custom,
            nu: None,
            translational: Some(0.0),
            translational_exponent: Some(0.0),
            rotational: Some(0.0),
            rotational_exponent: Some(0.0),
        };
        let wave = sc.activation.clone().unwrap();
        sc.activation = Some(
            drag_muscle::StiffeningWave::new(
                wave.alpha,
                drag_muscle::Schedule::Constant { value: 1.0 },
                wave.steepness,
            )
            .unwrap(),
        );
        sc.numerics.dt_full = TimeStep::Auto;
        let r = run_full(&sc, &RunOptions::default()).unwrap();
        assert_eq!(r.extra_value("dt"), Some(1e-3 / 17.0));
        assert_eq!(r.stop.id(), "completed", "{}", r.stop.detail());
        assert_eq!(r.samples.len(), 1251);
    }

    #[test]
    fn the_summary_dt_is_the_resolved_step() {
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        sc.set_t_end(0.01).unwrap();
        let fixed = run_full(&sc, &RunOptions::default()).unwrap();
        assert_eq!(fixed.extra_value("dt"), Some(1e-5));
        sc.numerics.dt_full = TimeStep::Auto;
        let cfg = sc.full_config().unwrap();
        assert_eq!(cfg.dt, 1e-3 / 8.0);
        assert_eq!(cfg.dt, resolve_auto_dt(&cfg).unwrap());
        let auto = run_full(&sc, &RunOptions::default()).unwrap();
        assert_eq!(auto.extra_value("dt"), Some(1e-3 / 8.0));
        assert_eq!(auto.stats.steps, 80);
        // The passive unfolding resolves to a longer step; a user activation on it to the
        // stiffened one.
        let mut un = Scenario::builtin("unfolding").unwrap();
        un.numerics.dt_full = TimeStep::Auto;
        assert_eq!(un.full_config().unwrap().dt, 1e-3 / 4.0);
        un.set_t_end(0.002).unwrap();
        let opts = RunOptions {
            activation: Some(StiffeningWave::paper_bend_propagation(0.2).into()),
            ..RunOptions::default()
        };
        let r = run_full(&un, &opts).unwrap();
        assert_eq!(r.extra_value("dt"), Some(1e-3 / 8.0));
    }
}
