//! One `control track`, `control deliver` or `control mpc` request from a scenario to the
//! contents of its folder, written once for the CLI (`bendprop control track`, `control
//! deliver`, `control mpc`) and the Python bindings (`bendprop.control.track`, `deliver`,
//! `mpc`): the request's checks, the family,
//! bounds and starting point, the ROM problem, the optimisation, the optimised controls run in
//! both models and `summary.json`. The callers only read their arguments, report progress and
//! write the folder ([`TrackStudy::write`], [`DeliverStudy::write`] into a staging folder).
//!
//! ```no_run
//! use control::study::{deliver_scenario, DeliverRequest};
//! let sc = scenario::Scenario::builtin("bend-propagation")?;
//! let req = DeliverRequest { family: "constant".into(), ..DeliverRequest::new(0.045, 0.08, 57.0) };
//! let st = deliver_scenario(&sc, &req, None, &mut |_| {})?;
//! println!("effort {} m s, converged {}", st.result.effort, st.result.converged);
//! # Ok::<(), control::ControlError>(())
//! ```

use crate::deliver::{deliver, DeliverMethod, DeliverOptions, DeliverResult, Delivery};
use crate::error::{ControlError, Result};
use crate::family::{Controls, Family, Limits};
use crate::mpc::{mpc, MpcOptions, MpcResult, MpcStep};
use crate::optim::{IterationRecord, LmOptions};
use crate::report::{
    deliver_summary, mpc_csv, mpc_summary, run_both, track_summary, write_folder,
    write_folder_parts, ControlRuns,
};
use crate::sensitivity::{Integration, RomProblem};
use crate::target::Target;
use crate::track::{track, TrackOptions, TrackResult};
use rod_core::run::CancelToken;
use scenario::write::WriteOptions;
use scenario::{ModelRun, RunOptions, Scenario};
use std::path::Path;

/// Smallest number of pwl knots of a request.
pub const MIN_KNOTS: usize = 2;
/// Largest number of pwl knots of a request.
pub const MAX_KNOTS: usize = 40;
/// Smallest relative tolerance of the ROM runs of a request.
pub const MIN_RTOL: f64 = 1e-14;
/// Largest relative tolerance of the ROM runs of a request.
pub const MAX_RTOL: f64 = 1e-2;
/// The family ids a request takes.
pub const FAMILIES: [&str; 3] = ["pwl", "constant", "bell"];

/// The knots and tolerance checks of both requests (fields `knots`, `rtol`).
fn check_knots_rtol(knots: usize, rtol: f64) -> Result<()> {
    if !(MIN_KNOTS..=MAX_KNOTS).contains(&knots) {
        return Err(ControlError::bad(
            "knots",
            format!("need {MIN_KNOTS} to {MAX_KNOTS} knots, got {knots}"),
        ));
    }
    if !(MIN_RTOL..=MAX_RTOL).contains(&rtol) {
        return Err(ControlError::bad(
            "rtol",
            format!("must lie in [1e-14, 1e-2], got {rtol}"),
        ));
    }
    Ok(())
}

/// The family id check of both requests (field `family`).
fn check_family(family: &str) -> Result<()> {
    if FAMILIES.contains(&family) {
        Ok(())
    } else {
        Err(ControlError::bad(
            "family",
            format!("unknown family `{family}` (pwl, constant, bell)"),
        ))
    }
}

/// The ROM problem of a scenario, cancelled by `cancel` (polled at every step).
fn rom_problem(
    sc: &Scenario,
    cancel: &Option<CancelToken>,
) -> Result<RomProblem<rod_core::ansatz::Lorentzian, 2>> {
    let mut prob = RomProblem::new(sc.ansatz()?, &sc.rom_config()?)?;
    prob.set_cancel(cancel.clone());
    Ok(prob)
}

/// Run options with `cancel` (the default token without one).
fn run_options(cancel: Option<CancelToken>) -> RunOptions {
    cancel.map_or_else(RunOptions::default, RunOptions::with_cancel)
}

/// A `control track` request: everything but the scenario and the target (the CLI's flags,
/// the Python keywords of `bendprop.control.track`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackRequest {
    /// Control family id: `pwl`, `constant` or `bell`.
    pub family: String,
    /// Knots of the pwl family ([`MIN_KNOTS`] to [`MAX_KNOTS`]), uniform over [0, t_end];
    /// checked whatever the family.
    pub knots: usize,
    /// Smoothness weight lambda_s [-] (finite, >= 0) on the pwl knots' second differences.
    pub smoothness: f64,
    /// Relative (and absolute) tolerance [-] of the ROM runs inside the optimisation, from
    /// [`MIN_RTOL`] to [`MAX_RTOL`] (1e-14 to 1e-2).
    pub rtol: f64,
    /// Largest number of optimiser iterations (Jacobian evaluations).
    pub max_iter: usize,
}

impl Default for TrackRequest {
    /// The CLI's defaults: pwl, 8 knots, smoothness 0, rtol 1e-8, 30 iterations.
    fn default() -> Self {
        Self {
            family: "pwl".into(),
            knots: 8,
            smoothness: 0.0,
            rtol: 1e-8,
            max_iter: 30,
        }
    }
}

impl TrackRequest {
    /// Checks the request alone, before anything is read or run: knots, rtol, smoothness,
    /// family, in that order; errors are [`ControlError::BadInput`] naming the field
    /// (`knots`, `rtol`, `smoothness`, `family`).
    pub fn validate(&self) -> Result<()> {
        check_knots_rtol(self.knots, self.rtol)?;
        if !(self.smoothness.is_finite() && self.smoothness >= 0.0) {
            return Err(ControlError::bad(
                "smoothness",
                format!("must be finite and >= 0, got {}", self.smoothness),
            ));
        }
        check_family(&self.family)
    }
}

/// A solved `control track` request: what its folder holds.
#[derive(Debug, Clone)]
pub struct TrackStudy {
    /// The optimisation's result (best controls, the optimiser's record and history).
    pub result: TrackResult,
    /// The optimised controls run in the ROM and the full rod over the scenario's horizon.
    pub runs: ControlRuns,
    /// `summary.json` ([`track_summary`]).
    pub summary: serde_json::Value,
}

impl TrackStudy {
    /// Writes the control folder into `dir`, a staging folder (see
    /// [`crate::report::write_folder`]).
    pub fn write(&self, dir: &Path, wo: WriteOptions) -> Result<()> {
        let res = &self.result;
        write_folder(
            dir,
            &self.runs,
            &res.controls,
            &res.lm.history,
            &self.summary,
            wo,
        )
    }
}

/// Solves a `control track` request on `sc` over [0, sc.t_end]: checks `req`, starts from
/// the scenario's wave sampled onto the family (interface.md's bounds: front speed in
/// [0, 1] m/s, alpha in [0, L0 + 0.05 m], beta in [0, 1]), fits it to `target` with the ROM
/// ([`track`]), runs the result in both models ([`run_both`]) and builds `summary.json`.
/// `progress` sees every iteration; `cancel` stops the ROM runs and both models at their next
/// step. A fit that did not converge is a result (`result.lm.converged` false), not an error.
pub fn track_scenario(
    sc: &Scenario,
    target: &Target,
    req: &TrackRequest,
    cancel: Option<CancelToken>,
    progress: &mut dyn FnMut(&IterationRecord),
) -> Result<TrackStudy> {
    req.validate()?;
    let (length, t_end) = (sc.rod.length, sc.t_end);
    let family = Family::from_id(&req.family, req.knots, t_end)?;
    let limits = Limits::defaults(length, t_end);
    let initial = Controls::from_wave(family, sc.activation.as_ref(), length, &limits)?;
    let prob = rom_problem(sc, &cancel)?;
    let opts = TrackOptions {
        smoothness: req.smoothness,
        integration: Integration::at(req.rtol),
        lm: LmOptions {
            max_iter: req.max_iter,
            ..LmOptions::default()
        },
        limits,
        fixed: Vec::new(),
    };
    let result = track(&prob, target, &initial, t_end, &opts, progress)?;
    let runs = run_both(sc, &result.controls, &run_options(cancel))?;
    let summary = track_summary(sc, &result, target, &runs);
    Ok(TrackStudy {
        result,
        runs,
        summary,
    })
}

/// A `control deliver` request: everything but the scenario (the CLI's flags, the Python
/// keywords of `bendprop.control.deliver`).
#[derive(Debug, Clone, PartialEq)]
pub struct DeliverRequest {
    /// Target bend position s_target [m], 0 < s_target <= L0.
    pub s_target: f64,
    /// Final time t_f [s], finite > 0: mu(t_f) >= s_target; the runs' horizon.
    pub t_final: f64,
    /// Smallest sharpness eps_min [1/m], 0 <= eps_min <= eps(0), at every output sample.
    pub eps_min: f64,
    /// Control family id: `pwl`, `constant` or `bell`.
    pub family: String,
    /// Knots of the pwl family ([`MIN_KNOTS`] to [`MAX_KNOTS`]), uniform over [0, t_f];
    /// checked whatever the family.
    pub knots: usize,
    /// Relative (and absolute) tolerance [-] of the ROM runs inside the optimisation, from
    /// [`MIN_RTOL`] to [`MAX_RTOL`] (1e-14 to 1e-2).
    pub rtol: f64,
    /// Largest number of inner iterations in all (each one gradient).
    pub max_iter: usize,
    /// Optimisation method id (`sqp` or `al`, [`DeliverMethod::IDS`]).
    pub method: String,
}

impl DeliverRequest {
    /// The delivery (s_target [m], t_final [s], eps_min [1/m]) with the CLI's defaults: pwl,
    /// 8 knots, rtol 1e-8, 200 iterations, the SQP method.
    pub fn new(s_target: f64, t_final: f64, eps_min: f64) -> Self {
        Self {
            s_target,
            t_final,
            eps_min,
            family: "pwl".into(),
            knots: 8,
            rtol: 1e-8,
            max_iter: 200,
            method: "sqp".into(),
        }
    }

    /// Checks the settings alone, before anything is read or run: knots, rtol, family,
    /// method ([`ControlError::BadInput`] naming `knots`, `rtol`, `family`, `method`).
    pub fn validate(&self) -> Result<()> {
        check_knots_rtol(self.knots, self.rtol)?;
        check_family(&self.family)?;
        DeliverMethod::from_id(&self.method).map(|_| ())
    }

    /// The validated delivery on `sc`'s arm ([`Delivery::new`] with its length L0 and
    /// initial sharpness eps0; errors name `s_target`, `t_final`, `eps_min`).
    pub fn delivery(&self, sc: &Scenario) -> Result<Delivery> {
        let (length, eps0) = (sc.rod.length, sc.initial.eps0);
        Delivery::new(self.s_target, self.t_final, self.eps_min, length, eps0)
    }

    /// `sc` with its horizon t_end = t_final [s], checked against the scenario layer's
    /// limits on samples, steps and memory of the full rod (a horizon past them is
    /// [`ControlError::BadInput`] naming `t_final`).
    pub fn horizon(&self, sc: &Scenario) -> Result<Scenario> {
        let mut sc = sc.clone();
        sc.set_t_end(self.t_final)?;
        sc.validate_full().map_err(|e| {
            ControlError::bad(
                "t_final",
                format!("{} s is past the horizon limits: {e}", self.t_final),
            )
        })?;
        Ok(sc)
    }
}

/// A solved `control deliver` request: what its folder holds.
#[derive(Debug, Clone)]
pub struct DeliverStudy {
    /// The validated delivery.
    pub delivery: Delivery,
    /// The optimisation's result (best controls, effort [m s], mu(t_f) [m], eps_min [1/m],
    /// the KKT quantities and history).
    pub result: DeliverResult,
    /// The optimised controls run in the ROM and the full rod over [0, t_f] (the scenario
    /// there has t_end = t_f).
    pub runs: ControlRuns,
    /// `summary.json` ([`deliver_summary`]).
    pub summary: serde_json::Value,
}

impl DeliverStudy {
    /// Writes the control folder into `dir`, a staging folder (see
    /// [`crate::report::write_folder`]).
    pub fn write(&self, dir: &Path, wo: WriteOptions) -> Result<()> {
        let res = &self.result;
        write_folder(
            dir,
            &self.runs,
            &res.controls,
            &res.history,
            &self.summary,
            wo,
        )
    }
}

/// Solves a `control deliver` request on `sc`: checks `req` ([`DeliverRequest::validate`],
/// [`DeliverRequest::delivery`], [`DeliverRequest::horizon`]: the runs' horizon becomes
/// t_f), starts from the scenario's wave sampled onto the family (knots uniform over
/// [0, t_f], interface.md's bounds), minimises the effort with the ROM ([`deliver`], path
/// samples every output interval), runs the result in both models and builds
/// `summary.json`. `progress` sees every inner iteration; `cancel` stops the ROM runs and
/// both models at their next step. A delivery that did not converge is a result
/// (`result.converged` false), not an error.
pub fn deliver_scenario(
    sc: &Scenario,
    req: &DeliverRequest,
    cancel: Option<CancelToken>,
    progress: &mut dyn FnMut(&IterationRecord),
) -> Result<DeliverStudy> {
    req.validate()?;
    let d = req.delivery(sc)?;
    let sc = req.horizon(sc)?;
    let length = sc.rod.length;
    let family = Family::from_id(&req.family, req.knots, d.t_final)?;
    let mut opts = DeliverOptions::defaults(length, d.t_final, sc.output_interval);
    opts.integration = Integration::at(req.rtol);
    opts.max_iter = req.max_iter;
    opts.method = DeliverMethod::from_id(&req.method)?;
    let initial = Controls::from_wave(family, sc.activation.as_ref(), length, &opts.limits)?;
    let prob = rom_problem(&sc, &cancel)?;
    let result = deliver(&prob, &d, &initial, &opts, progress)?;
    let runs = run_both(&sc, &result.controls, &run_options(cancel))?;
    let summary = deliver_summary(&sc, &d, &result, &runs);
    Ok(DeliverStudy {
        delivery: d,
        result,
        runs,
        summary,
    })
}

/// A `control mpc` request: everything but the scenario and the target (the CLI's flags, the
/// Python keywords of `bendprop.control.mpc`).
#[derive(Debug, Clone, PartialEq)]
pub struct MpcRequest {
    /// Control interval DT [s]: a multiple of the output interval, 0 < DT <= H.
    pub interval: f64,
    /// Receding horizon H [s], <= the scenario's t_end.
    pub horizon: f64,
    /// Knots of each window's pwl controls ([`MIN_KNOTS`] to [`MAX_KNOTS`]).
    pub knots: usize,
    /// Levenberg-Marquardt iterations per interval (1 = real-time iteration).
    pub iterations: usize,
    /// Relative (and absolute) tolerance [-] of the ROM runs (dopri5), [`MIN_RTOL`] to
    /// [`MAX_RTOL`].
    pub rtol: f64,
}

impl MpcRequest {
    /// The interval DT [s] and horizon H [s] with the CLI's defaults: 4 knots, 1 iteration,
    /// rtol 1e-6.
    pub fn new(interval: f64, horizon: f64) -> Self {
        Self {
            interval,
            horizon,
            knots: 4,
            iterations: 1,
            rtol: 1e-6,
        }
    }

    /// The closed loop's options on `sc` ([`MpcOptions::new`], then this request's knots,
    /// iterations and tolerance), checked before anything runs: rtol, then
    /// [`MpcOptions::validate`] (errors name `rtol`, `interval`, `horizon`, `knots`,
    /// `iterations`).
    pub fn options(&self, sc: &Scenario) -> Result<MpcOptions> {
        if !(MIN_RTOL..=MAX_RTOL).contains(&self.rtol) {
            return Err(ControlError::bad(
                "rtol",
                format!("must lie in [1e-14, 1e-2], got {}", self.rtol),
            ));
        }
        let mut opts = MpcOptions::new(sc, self.interval, self.horizon);
        opts.knots = self.knots;
        opts.iterations = self.iterations;
        opts.integration = Integration {
            rtol: self.rtol,
            atol: self.rtol,
            ..opts.integration
        };
        opts.validate(sc)?;
        Ok(opts)
    }
}

/// A solved `control mpc` request: what its folder holds.
#[derive(Debug, Clone)]
pub struct MpcStudy {
    /// The closed loop: the applied controls, one record per interval, the full rod's run.
    pub result: MpcResult,
    /// The input scenario with the applied history as its activation (`scenario.toml`).
    pub scenario: Scenario,
    /// The ROM run from t = 0 with the applied history (no feedback), `rom/`.
    pub rom: ModelRun,
    /// `summary.json` ([`mpc_summary`]).
    pub summary: serde_json::Value,
}

impl MpcStudy {
    /// Writes the control folder into `dir`, a staging folder: `rom/`, `full/` (the closed
    /// loop), `scenario.toml`, `controls.csv` (the applied history), `iterations.csv` (one
    /// row per interval), `mpc.csv` ([`mpc_csv`]) and `summary.json`.
    pub fn write(&self, dir: &Path, wo: WriteOptions) -> Result<()> {
        let hist: Vec<_> = self.result.steps.iter().map(|s| s.record()).collect();
        let runs = (&self.scenario, &self.rom, &self.result.full);
        write_folder_parts(dir, runs, &self.result.applied, &hist, &self.summary, wo)?;
        scenario::write::write_atomic(&dir.join("mpc.csv"), mpc_csv(&self.result).as_bytes())?;
        Ok(())
    }
}

/// Solves a `control mpc` request on `sc` over [0, sc.t_end]: checks `req`
/// ([`MpcRequest::options`]) and the target, starts from the scenario's wave sampled onto a
/// pwl family of `req.knots` knots (interface.md's bounds), runs the closed loop ([`mpc`]),
/// then the ROM from t = 0 with the applied history, and builds `summary.json`. `on_step`
/// sees every interval; `cancel` stops the loop and the runs at their next step.
pub fn mpc_scenario(
    sc: &Scenario,
    target: &Target,
    req: &MpcRequest,
    cancel: Option<CancelToken>,
    on_step: &mut dyn FnMut(&MpcStep),
) -> Result<MpcStudy> {
    let opts = req.options(sc)?;
    target.validate(sc.t_end)?;
    let length = sc.rod.length;
    let limits = Limits::defaults(length, sc.t_end);
    let family = Family::pwl_uniform(req.knots, sc.t_end)?;
    let initial = Controls::from_wave(family, sc.activation.as_ref(), length, &limits)?;
    let token = cancel.clone().unwrap_or_default();
    let result = mpc(sc, target, &initial, &opts, &token, on_step)?;
    let mut applied = sc.clone();
    applied.activation = Some(result.applied.wave()?);
    let rom = scenario::run_rom(&applied, &run_options(cancel))?;
    let summary = mpc_summary(sc, req, &result, target, &rom);
    Ok(MpcStudy {
        result,
        scenario: applied,
        rom,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(e: ControlError) -> String {
        match e {
            ControlError::BadInput { field, .. } => field,
            other => panic!("not bad input: {other}"),
        }
    }

    #[test]
    fn bad_requests_name_the_field_before_any_run() {
        let sc = Scenario::builtin("bend-propagation").unwrap();
        let tr = |f: fn(&mut TrackRequest)| {
            let mut r = TrackRequest::default();
            f(&mut r);
            field(r.validate().unwrap_err())
        };
        assert_eq!(tr(|r| r.knots = 1), "knots");
        assert_eq!(tr(|r| r.knots = 41), "knots");
        assert_eq!(tr(|r| r.rtol = 0.0), "rtol");
        assert_eq!(tr(|r| r.rtol = f64::NAN), "rtol");
        assert_eq!(tr(|r| r.smoothness = -1.0), "smoothness");
        assert_eq!(tr(|r| r.smoothness = f64::INFINITY), "smoothness");
        assert_eq!(tr(|r| r.family = "spline".into()), "family");
        // knots before rtol before smoothness (the CLI's order).
        assert_eq!(
            tr(|r| {
                r.knots = 0;
                r.rtol = 0.0;
                r.smoothness = -1.0
            }),
            "knots"
        );
        assert!(TrackRequest::default().validate().is_ok());
        let dr = |r: DeliverRequest| {
            r.validate()
                .and_then(|_| r.delivery(&sc))
                .and_then(|_| r.horizon(&sc))
                .map(|_| ())
        };
        let ok = DeliverRequest::new(0.045, 0.08, 57.0);
        assert!(dr(ok.clone()).is_ok());
        let d = DeliverRequest {
            knots: 1,
            ..ok.clone()
        };
        assert_eq!(field(dr(d).unwrap_err()), "knots");
        let d = DeliverRequest {
            rtol: 1.0,
            ..ok.clone()
        };
        assert_eq!(field(dr(d).unwrap_err()), "rtol");
        let d = DeliverRequest {
            method: "newton".into(),
            ..ok.clone()
        };
        assert_eq!(field(dr(d).unwrap_err()), "method");
        for m in DeliverMethod::IDS {
            assert_eq!(DeliverMethod::from_id(m).unwrap().id(), m);
        }
        for (bad, name) in [
            (DeliverRequest::new(0.3, 0.08, 57.0), "s_target"),
            (DeliverRequest::new(0.045, -1.0, 57.0), "t_final"),
            (DeliverRequest::new(0.045, 1e9, 57.0), "t_final"),
            (DeliverRequest::new(0.045, 0.08, 1e4), "eps_min"),
        ] {
            assert_eq!(field(dr(bad).unwrap_err()), name);
        }
        let h = ok.horizon(&sc).unwrap();
        assert!((h.t_end - 0.08).abs() < 1e-15, "{}", h.t_end);
        // A bad request fails at once, with no run.
        let bad = DeliverRequest { knots: 1, ..ok };
        assert_eq!(
            field(deliver_scenario(&sc, &bad, None, &mut |_| {}).unwrap_err()),
            "knots"
        );
        let tg = Target::new(vec![0.5], vec![0.05], vec![90.0]).unwrap();
        let bad = TrackRequest {
            rtol: 0.0,
            ..TrackRequest::default()
        };
        assert_eq!(
            field(track_scenario(&sc, &tg, &bad, None, &mut |_| {}).unwrap_err()),
            "rtol"
        );
    }
}
