//! Benchmarking integrators on your own system with rod-core's `integrate` (docs/library.md,
//! "Benchmarking integrators"):
//!
//! 1. an event study on a system written here: the Van der Pol oscillator
//!    x'' = mu (1 - x^2) x' - x (mu = 1) with a non-terminal event on each upward crossing of
//!    x = 0, stepped through the `Solver` API by every adaptive method at three tolerances;
//!    the limit-cycle period from successive crossings, against the literature value;
//! 2. the same system in the work-precision harness (`run_suite` over an `OdeProblem`), with
//!    a two-setting reference and its check;
//! 3. the ROM's bend-propagation run as an `OdeSystem`, wrapped with an event of one's own:
//!    the smallest eps of the run located as the zero of eps_dot on dop853's interpolant,
//!    beside the smallest of `simulate`'s 1 ms samples.
//!
//! `cargo run --release --example integrator_bench`

use bendprop::bend_rom::simulate::build_system;
use bendprop::bend_rom::{simulate, IntegratorConfig, RomConfig};
use bendprop::rod_core::ansatz::Lorentzian;
// The literature's limit-cycle period at mu = 1 (6.66328685932313... s), and rod-core's own
// Van der Pol, which the system written below must reproduce bit for bit.
use bendprop::rod_core::integrate::test_models::{self, VAN_DER_POL_PERIOD_MU_1};
use bendprop::rod_core::integrate::work_precision::{
    run_suite, Method, Ode, OdeProblem, Options, Problem, Reference, WorkPrecisionError,
};
use bendprop::rod_core::integrate::{
    Bs3, Dop853, Dopri5, EventAction, EventDirection, OdeSystem, Radau5, SolverMethod, StepOutcome,
    Tsit5,
};
use bendprop::rod_core::run::{CancelToken, Never};
use std::error::Error;

/// The user's system: y = [x, x'], y' = [x', mu (1 - x^2) x' - x], one event g = x, reported
/// on each upward crossing without stopping the run.
struct VanDerPol {
    mu: f64,
}

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn n_events(&self) -> usize {
        1
    }
    fn events(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
    fn event_direction(&self, _k: usize) -> EventDirection {
        EventDirection::Rising
    }
    fn event_action(&self, _k: usize) -> EventAction {
        EventAction::NonTerminal
    }
}

/// Upward crossings of x = 0 of `sys` over [0, t_end] from (2, 0), stepped one accepted step
/// at a time, and the right-hand sides spent.
fn crossings_of<M: SolverMethod, S: OdeSystem>(
    method: M,
    mut sys: S,
    t_end: f64,
) -> Result<(Vec<f64>, usize), Box<dyn Error>> {
    let id = method.id();
    let mut solver = method.solver(&mut sys, 0.0, &[2.0, 0.0])?;
    solver.set_stop_time(t_end)?;
    let mut times = Vec::new();
    loop {
        match solver.step() {
            StepOutcome::Event(e) => times.push(e.t),
            StepOutcome::StopTime { .. } => break,
            StepOutcome::Failed(stop) => return Err(format!("{id} stopped: {stop:?}").into()),
            // Stepped, Breakpoint (none set here) and any later outcome: step on.
            _ => {}
        }
    }
    Ok((times, solver.stats().rhs_evals))
}

/// The largest |T_k - T| over the periods after the first three (the orbit has reached the
/// limit cycle by then), from the crossings of `method`.
fn period_error<M: SolverMethod>(method: M) -> Result<(f64, usize), Box<dyn Error>> {
    let (times, rhs) = crossings_of(method.clone(), VanDerPol { mu: 1.0 }, 80.0)?;
    // The same crossings, to the bit, from rod-core's built-in model.
    let (builtin, _) = crossings_of(method, test_models::VanDerPol::new(1.0)?, 80.0)?;
    let bits = |v: &[f64]| v.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&times),
        bits(&builtin),
        "the system written here is rod-core's"
    );
    let periods: Vec<f64> = times.windows(2).skip(3).map(|w| w[1] - w[0]).collect();
    if periods.len() < 6 {
        return Err(format!("only {} periods", periods.len()).into());
    }
    let worst = periods
        .iter()
        .map(|p| (p - VAN_DER_POL_PERIOD_MU_1).abs())
        .fold(0.0, f64::max);
    Ok((worst, rhs))
}

/// Part 1: the period at rtol = atol = 1e-8, 1e-10, 1e-12 for every adaptive method.
fn event_study() -> Result<(), Box<dyn Error>> {
    println!("## Van der Pol (mu = 1) period from non-terminal events, 80 s");
    println!("| method | rtol | worst abs(T_k - T) [s] | rhs |");
    println!("|---|---|---|---|");
    let mut best = f64::INFINITY;
    let rtols = [1e-8, 1e-10, 1e-12];
    for (i, rtol) in rtols.into_iter().enumerate() {
        let rows = [
            ("dopri5", period_error(Dopri5::new(rtol, rtol)?)?),
            ("dop853", period_error(Dop853::new(rtol, rtol)?)?),
            ("tsit5", period_error(Tsit5::new(rtol, rtol)?)?),
            ("bs3", period_error(Bs3::new(rtol, rtol)?)?),
            ("radau5", period_error(Radau5::new(rtol, rtol)?)?),
        ];
        for (id, (err, rhs)) in rows {
            println!("| {id} | {rtol:.0e} | {err:.2e} | {rhs} |");
            if i + 1 == rtols.len() {
                // Every method gets the period to 1e-8 at the tight setting.
                assert!(err < 1e-8, "{id}: period error {err:e} at rtol {rtol:e}");
            }
            best = best.min(err);
        }
    }
    assert!(best < 1e-10, "best period error {best:e}");
    Ok(())
}

/// Part 2: the user's system as a work-precision problem: x and x' at t = 1, 2, .., 20 s.
struct VdpProblem;

impl Problem for VdpProblem {
    fn name(&self) -> String {
        "van-der-pol".into()
    }
    fn sample_interval(&self) -> f64 {
        1.0
    }
    fn n_samples(&self) -> usize {
        20
    }
    fn width(&self) -> usize {
        2
    }
}

impl OdeProblem for VdpProblem {
    type System = VanDerPol;
    fn build_ode(&self) -> Result<(VanDerPol, Vec<f64>), WorkPrecisionError> {
        Ok((VanDerPol { mu: 1.0 }, vec![2.0, 0.0]))
    }
    fn observe_ode(&self, _t: f64, y: &[f64], out: &mut Vec<f64>) {
        out.extend_from_slice(&y[..2]);
    }
}

fn work_precision() -> Result<(), Box<dyn Error>> {
    let rtols = [1e-4, 1e-6, 1e-8];
    let mut methods: Vec<Box<dyn Method<VdpProblem>>> = Vec::new();
    for &r in &rtols {
        let a = 1e-3 * r;
        methods.push(Box::new(Ode::dopri5(r, a)?));
        methods.push(Box::new(Ode::dop853(r, a)?));
        methods.push(Box::new(Ode::tsit5(r, a)?));
        methods.push(Box::new(Ode::bs3(r, a)?));
        methods.push(Box::new(Ode::radau5(r, a)?));
    }
    let reference = Reference::new(Ode::dop853(1e-13, 1e-16)?, Ode::dop853(1e-14, 1e-17)?);
    let opts = Options {
        repeats: 3,
        ..Options::default()
    };
    let suite = run_suite(&VdpProblem, &methods, &reference, &opts)?;
    println!("\n## Work precision on the same system (max state error at t = 1..20 s)");
    print!("{}", suite.to_csv());
    println!(
        "reference check: passed {}, fine vs finer {:.2e}",
        suite.reference.passed, suite.reference.fine_vs_finer
    );
    assert!(suite.reference.passed);
    for id in suite.steppers() {
        // Tighter settings buy accuracy: the error at rtol 1e-8 is below the one at 1e-4.
        let pts = suite.points(&id);
        let errs: Vec<f64> = suite
            .rows
            .iter()
            .filter(|m| m.stepper == id)
            .map(|m| m.error)
            .collect();
        assert_eq!(pts.len(), rtols.len(), "{id}");
        assert!(errs[errs.len() - 1] < 1e-2 * errs[0], "{id}: {errs:?}");
    }
    Ok(())
}

/// Part 3: the ROM with an event of one's own. The wrapper passes everything through
/// (right-hand side, tolerance scales, the ROM's det M event) and adds g = eps_dot, rising:
/// a local minimum of eps.
struct MinEps<S> {
    rom: S,
}

impl<S: OdeSystem> OdeSystem for MinEps<S> {
    fn dim(&self) -> usize {
        self.rom.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.rom.rhs(t, y, dy);
    }
    fn abs_tol_scale(&self, i: usize) -> f64 {
        self.rom.abs_tol_scale(i)
    }
    fn error_components(&self) -> usize {
        self.rom.error_components()
    }
    fn interrupted(&self) -> bool {
        self.rom.interrupted()
    }
    fn n_events(&self) -> usize {
        self.rom.n_events() + 1
    }
    fn events(&mut self, t: f64, y: &[f64], g: &mut [f64]) {
        let n = self.rom.n_events();
        self.rom.events(t, y, &mut g[..n]);
        // y = [mu, eps, mu_dot, eps_dot, ...] for the 2-coordinate Lorentzian.
        g[n] = y[3];
    }
    fn event_direction(&self, k: usize) -> EventDirection {
        if k < self.rom.n_events() {
            self.rom.event_direction(k)
        } else {
            EventDirection::Rising
        }
    }
    fn event_action(&self, k: usize) -> EventAction {
        if k < self.rom.n_events() {
            self.rom.event_action(k)
        } else {
            EventAction::NonTerminal
        }
    }
}

fn rom_min_eps() -> Result<(), Box<dyn Error>> {
    let ansatz = Lorentzian::new(1.2)?;
    let mut cfg = RomConfig::paper_bend_propagation();
    cfg.integrator = IntegratorConfig::dop853(1e-9, 1e-9);
    let (rom, y0) = build_system(ansatz, &cfg)?;
    let own = rom.n_events();
    let mut sys = MinEps { rom };
    let method = Dop853::new(1e-9, 1e-9)?;
    let mut solver = method.solver(&mut sys, 0.0, &y0)?;
    solver.set_stop_time(cfg.t_end)?;
    let mut minima: Vec<(f64, f64)> = Vec::new();
    loop {
        match solver.step() {
            StepOutcome::Event(e) if e.index == own => {
                minima.push((e.t, solver.event_state()[1]));
            }
            StepOutcome::Event(e) => return Err(format!("det M event at {} s", e.t).into()),
            StepOutcome::StopTime { .. } => break,
            StepOutcome::Failed(stop) => return Err(format!("stopped: {stop:?}").into()),
            _ => {}
        }
    }
    let steps = solver.stats().steps;
    let end_eps = solver.state()[1];
    let run = simulate(ansatz, &cfg, &mut Never, &CancelToken::new())?;
    let (t_s, eps_s) =
        run.samples
            .iter()
            .map(|s| (s.t, s.q[1]))
            .fold(
                (f64::NAN, f64::INFINITY),
                |a, b| if b.1 < a.1 { b } else { a },
            );
    println!("\n## ROM bend propagation (dop853, rtol 1e-9, {steps} steps): local minima of eps");
    for (t, eps) in &minima {
        println!("t = {t:.6} s: eps = {eps:.6} 1/m");
    }
    println!("eps at the end ({} s): {end_eps:.6} 1/m", cfg.t_end);
    println!("smallest of simulate's 1 ms samples: eps = {eps_s:.6} 1/m at t = {t_s:.3} s");
    // The located minimum is the true one between the samples: at or below every sample (to
    // the two runs' tolerance), and within one sample interval of the smallest sample.
    let (t_loc, eps_loc) = minima.iter().copied().chain([(cfg.t_end, end_eps)]).fold(
        (f64::NAN, f64::INFINITY),
        |a, b| if b.1 < a.1 { b } else { a },
    );
    println!("located minimum: eps = {eps_loc:.6} 1/m at t = {t_loc:.6} s");
    println!(
        "steps: the wrapped system {steps}, simulate {}",
        run.stats.steps
    );
    // Events are located on the interpolant and samples never force a step: the same steps.
    assert_eq!(steps as u64, run.stats.steps);
    assert!(eps_loc <= eps_s * (1.0 + 1e-9), "{eps_loc} vs {eps_s}");
    assert!(
        (t_loc - t_s).abs() <= cfg.output_interval,
        "{t_loc} vs {t_s}"
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    event_study()?;
    work_precision()?;
    rom_min_eps()?;
    Ok(())
}

#[test]
fn the_integrator_bench_holds() {
    main().unwrap();
}
