//! Model-predictive control of the full rod: a target the full rod can reach (the projected
//! trajectory of a hidden full-rod run), tracked in closed loop and in open loop; and a
//! delivery (the bend at s_target by t_f, eps >= eps_min) re-solved every interval.
//!
//! The cheap test runs a short horizon; the study (`cargo test --release -p control --test
//! mpc -- --ignored --nocapture`) prints the numbers of docs/control.md.

// Exact comparisons are intended: the re-runs reproduce the trajectory bit for bit.
#![allow(clippy::float_cmp)]

use control::deliver::{deliver, DeliverOptions, Delivery};
use control::family::{Controls, Family, Limits};
use control::mpc::{
    estimate_state, mpc, mpc_deliver, open_loop, DeliverMpcOptions, MpcOptions, MpcResult,
};
use control::optim::LmOptions;
use control::sensitivity::{Integration, Method, RomProblem};
use control::target::Target;
use control::track::{tracking_rms, TrackOptions};
use drag_muscle::{Schedule, StiffeningWave};
use rod_core::run::CancelToken;
use scenario::{RunOptions, Sample, Scenario};

/// The hidden wave: alpha = (0.2 + v t) L0, beta = beta0 (the scenario's own wave has
/// v = 0.8 1/s, beta0 = 0.5).
fn hidden_wave(length: f64, v: f64, beta0: f64) -> StiffeningWave {
    StiffeningWave::new(
        Schedule::Affine {
            intercept: 0.2 * length,
            slope: v * length,
        },
        Schedule::Constant { value: beta0 },
        200.0,
    )
    .unwrap()
}

/// The bend-propagation scenario over `t_end` and the hidden full-rod run's projection every
/// `every` output samples (t > 0) as the target.
fn setup(t_end: f64, every: usize, v: f64, beta0: f64) -> (Scenario, Target) {
    let mut sc = Scenario::builtin("bend-propagation").unwrap();
    sc.set_t_end(t_end).unwrap();
    let mut hidden = sc.clone();
    hidden.activation = Some(hidden_wave(sc.rod.length, v, beta0));
    let run = scenario::run_full(&hidden, &RunOptions::default()).unwrap();
    let rows: Vec<&Sample> = run.samples.iter().skip(every).step_by(every).collect();
    let target = Target::new(
        rows.iter().map(|s| s.t).collect(),
        rows.iter().map(|s| s.mu).collect(),
        rows.iter().map(|s| s.eps).collect(),
    )
    .unwrap();
    (sc, target)
}

/// The scenario's own wave on the pwl family over its horizon (the common starting point).
fn start_controls(sc: &Scenario, knots: usize) -> Controls {
    let lim = Limits::defaults(sc.rod.length, sc.t_end);
    Controls::from_wave(
        Family::pwl_uniform(knots, sc.t_end).unwrap(),
        sc.activation.as_ref(),
        sc.rod.length,
        &lim,
    )
    .unwrap()
}

fn rms_of(run: &scenario::ModelRun, target: &Target) -> (f64, f64) {
    let (mu, eps) = control::report::at_times(run, &target.t);
    tracking_rms(target, &mu, &eps)
}

fn open_options(sc: &Scenario, max_iter: usize) -> TrackOptions {
    TrackOptions {
        smoothness: 0.0,
        integration: Integration {
            method: Method::Dopri5,
            ..Integration::at(1e-6)
        },
        lm: LmOptions {
            max_iter,
            ..LmOptions::default()
        },
        limits: Limits::defaults(sc.rod.length, sc.t_end),
        fixed: Vec::new(),
    }
}

/// What every closed loop must satisfy: the intervals cover the horizon, the applied history
/// is feasible and continuous, and the estimates are those of the final closed-loop run (the
/// re-runs from t = 0 reproduce the trajectory bit for bit).
fn check_closed_loop(sc: &Scenario, res: &MpcResult, opts: &MpcOptions) {
    assert!(res.completed, "{}", res.reason);
    let n = (sc.t_end / opts.interval).round() as usize;
    assert_eq!(res.steps.len(), n);
    assert_eq!(res.full.stop.id(), "completed");
    assert!((res.full.t_reached - sc.t_end).abs() < 1e-9);
    let (t, p) = match &res.applied.family {
        Family::Pwl { knots } => (knots.clone(), res.applied.p.clone()),
        _ => panic!("the applied history is pwl"),
    };
    let k = t.len();
    for j in 1..k {
        let v = (p[j] - p[j - 1]) / (t[j] - t[j - 1]);
        assert!(
            v >= 0.0 && v <= opts.limits.v_max * (1.0 + 1e-9),
            "front speed {v}"
        );
    }
    assert!(p[..k]
        .iter()
        .all(|&a| (0.0..=opts.limits.alpha_max).contains(&a)));
    assert!(p[k..].iter().all(|&b| (0.0..=1.0).contains(&b)));
    for st in &res.steps {
        assert!(st.objective.is_finite() && st.reopt_seconds >= 0.0);
        assert!(st.predicted.iter().chain(&st.actual).all(|v| v.is_finite()));
        // The estimate from the intermediate run is the final run's, exactly.
        if st.index > 0 {
            let e = estimate_state(&res.full.samples, st.t, sc.output_interval).unwrap();
            assert_eq!(e, st.estimate, "interval {}", st.index);
        }
        let s = res.full.sample_near(st.t_next).unwrap();
        assert_eq!([s.mu, s.eps], st.actual, "interval {}", st.index);
    }
}

#[test]
fn the_rate_estimate_is_exact_on_quadratics() {
    let q = |t: f64| {
        (
            0.04 + 0.1 * t + 0.7 * t * t,
            100.0 - 50.0 * t + 300.0 * t * t,
        )
    };
    let samples: Vec<Sample> = (0..6)
        .map(|i| {
            let t = 1e-3 * i as f64;
            let (mu, eps) = q(t);
            Sample {
                t,
                mu,
                eps,
                ..Sample::default()
            }
        })
        .collect();
    let e = estimate_state(&samples, 4e-3, 1e-3).unwrap();
    let t = 4e-3;
    assert!((e.qd[0] - (0.1 + 1.4 * t)).abs() < 1e-9, "{:?}", e.qd);
    assert!((e.qd[1] - (-50.0 + 600.0 * t)).abs() < 1e-7, "{:?}", e.qd);
    assert_eq!(e.q, [samples[4].mu, samples[4].eps]);
    // At rest and at the first sample (q'(0) = 0: exact for q0 + c t^2).
    assert_eq!(estimate_state(&samples, 0.0, 1e-3).unwrap().qd, [0.0, 0.0]);
    let rest: Vec<Sample> = (0..3)
        .map(|i| {
            let t = 1e-3 * i as f64;
            Sample {
                t,
                mu: 0.04 + 2.0 * t * t,
                eps: 100.0 + 5e3 * t * t,
                ..Sample::default()
            }
        })
        .collect();
    let e = estimate_state(&rest, 1e-3, 1e-3).unwrap();
    assert!((e.qd[0] - 4e-3).abs() < 1e-12 && (e.qd[1] - 10.0).abs() < 1e-9);
    // No sample at the requested time.
    assert!(estimate_state(&samples, 2.5e-3, 1e-3).is_err());
    assert!(estimate_state(&samples, 1.0, 1e-3).is_err());
}

#[test]
fn bad_options_are_named() {
    let sc = Scenario::builtin("bend-propagation").unwrap();
    let field = |o: MpcOptions| match o.validate(&sc) {
        Err(control::ControlError::BadInput { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(MpcOptions::new(&sc, 0.0, 0.2)), "interval");
    assert_eq!(field(MpcOptions::new(&sc, 0.3, 0.2)), "interval");
    assert_eq!(field(MpcOptions::new(&sc, 0.0505, 0.2)), "interval");
    assert_eq!(field(MpcOptions::new(&sc, 0.05, 2.0)), "horizon");
    assert_eq!(field(MpcOptions::new(&sc, 0.05, f64::NAN)), "horizon");
    let mut o = MpcOptions::new(&sc, 0.05, 0.2);
    o.knots = 1;
    assert_eq!(field(o), "knots");
    assert!(MpcOptions::new(&sc, 0.05, 0.2).validate(&sc).is_ok());
}

/// A short closed loop: 4 intervals of 50 ms over 0.2 s, a 0.1 s window with 3 knots, one
/// LM iteration per interval, against the hidden run (v = 0.5 1/s, beta0 = 0.8).
#[test]
fn short_closed_loop_runs_and_reproduces_its_estimates() {
    let (sc, target) = setup(0.2, 10, 0.5, 0.8);
    let mut opts = MpcOptions::new(&sc, 0.05, 0.1);
    opts.knots = 3;
    let start = start_controls(&sc, 5);
    let mut lines = 0;
    let res = mpc(
        &sc,
        &target,
        &start,
        &opts,
        &CancelToken::new(),
        &mut |_| lines += 1,
    )
    .unwrap();
    assert_eq!(lines, res.steps.len());
    check_closed_loop(&sc, &res, &opts);
    // One LM iteration per interval (real-time iteration).
    assert!(res.steps.iter().all(|s| s.lm_iterations <= opts.iterations));
    let (rm, re) = rms_of(&res.full, &target);
    assert!(rm.is_finite() && re.is_finite());
    println!("closed loop: RMS mu {:.3} mm, eps {:.3} 1/m", 1e3 * rm, re);
}

/// The study of docs/control.md: open loop (track on the whole horizon, played on the full
/// rod) against the closed loop, on the hidden run.
#[test]
#[ignore = "the MPC study, minutes"]
fn mpc_study() {
    let t_end: f64 = std::env::var("MPC_T_END").map_or(0.5, |s| s.parse().unwrap());
    let dt: f64 = std::env::var("MPC_DT").map_or(0.05, |s| s.parse().unwrap());
    let h: f64 = std::env::var("MPC_H").map_or(0.2, |s| s.parse().unwrap());
    let iters: usize = std::env::var("MPC_ITERS").map_or(1, |s| s.parse().unwrap());
    let knots: usize = std::env::var("MPC_KNOTS").map_or(4, |s| s.parse().unwrap());
    let (sc, target) = setup(t_end, 10, 0.5, 0.8);
    println!("target: {} rows over {t_end} s", target.t.len());
    let start = start_controls(&sc, 8);
    // The scenario's own wave on the full rod, untouched (the baseline).
    let own = control::mpc::run_full_with(&sc, &start, t_end, &RunOptions::default()).unwrap();
    let (rm, re) = rms_of(&own, &target);
    println!(
        "scenario wave, full rod: RMS mu {:.3} mm, eps {:.3} 1/m",
        1e3 * rm,
        re
    );
    let t0 = std::time::Instant::now();
    let (ol, ol_full) = open_loop(
        &sc,
        &target,
        &start,
        &open_options(&sc, 30),
        &CancelToken::new(),
        &mut |r| {
            println!(
                "  open loop: it {} F {:.4e} pg {:.2e}",
                r.iteration, r.objective, r.gradient_norm
            )
        },
    )
    .unwrap();
    let (rm_rom, re_rom) = tracking_rms(
        &target,
        &(0..target.t.len())
            .map(|k| ol.eval.y_at(k, 0))
            .collect::<Vec<_>>(),
        &(0..target.t.len())
            .map(|k| ol.eval.y_at(k, 1))
            .collect::<Vec<_>>(),
    );
    let (rm, re) = rms_of(&ol_full, &target);
    println!(
        "open loop ({} iterations, {}, {:.1} s): ROM RMS mu {:.3} mm eps {:.3} 1/m; full rod RMS mu {:.3} mm eps {:.3} 1/m",
        ol.lm.iterations, ol.lm.reason, t0.elapsed().as_secs_f64(), 1e3 * rm_rom, re_rom, 1e3 * rm, re
    );
    let mut opts = MpcOptions::new(&sc, dt, h);
    opts.iterations = iters;
    opts.knots = knots;
    if let Ok(v) = std::env::var("MPC_SENS_ERRCON") {
        opts.integration.sensitivity_error_control = v.parse().unwrap();
    }
    for (name, init) in [
        ("scenario wave", &start),
        ("open-loop controls", &ol.controls),
    ] {
        let res = mpc(&sc, &target, init, &opts, &CancelToken::new(), &mut |s| {
            println!(
                "  t {:.3}: est mu {:.4} eps {:.2} mu' {:.4} eps' {:.2}; F {:.3e} ({} it, {}) reopt {:.3} s full {:.3} s; pred mu {:.5} eps {:.3} / full {:.5} {:.3}",
                s.t, s.estimate.q[0], s.estimate.q[1], s.estimate.qd[0], s.estimate.qd[1],
                s.objective, s.lm_iterations, s.reason, s.reopt_seconds, s.full_seconds,
                s.predicted[0], s.predicted[1], s.actual[0], s.actual[1]
            )
        })
        .unwrap();
        check_closed_loop(&sc, &res, &opts);
        let (rm, re) = rms_of(&res.full, &target);
        let n = res.steps.len() as f64;
        let pe_mu = (res
            .steps
            .iter()
            .map(|s| (s.predicted[0] - s.actual[0]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let pe_eps = (res
            .steps
            .iter()
            .map(|s| (s.predicted[1] - s.actual[1]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let worst = res
            .steps
            .iter()
            .map(|s| s.reopt_seconds)
            .fold(0.0, f64::max);
        println!(
            "closed loop from {name} (DT {dt}, H {h}, K {knots}, {iters} it): full rod RMS mu {:.3} mm eps {:.3} 1/m; one-step prediction RMS mu {:.3} mm eps {:.3} 1/m; reopt mean {:.3} s max {:.3} s (interval {dt} s); full-rod re-runs {:.1} s; whole loop {:.1} s",
            1e3 * rm, re, 1e3 * pe_mu, pe_eps, res.reopt_seconds / n, worst, res.full_seconds, res.wall_seconds
        );
    }
}

/// The bend-propagation scenario over `t_f` with a damping preset (None: the scenario's own).
fn delivery_scenario(t_f: f64, damping: Option<&str>) -> Scenario {
    let mut sc = Scenario::builtin("bend-propagation").unwrap();
    if let Some(d) = damping {
        sc.damping = scenario::schema::DampingSpec::preset(match d {
            "table-i-literal" => scenario::schema::DampingPreset::TableILiteral,
            "elastica-octopus" => scenario::schema::DampingPreset::ElasticaOctopus,
            o => panic!("unknown damping {o}"),
        });
    }
    sc.set_t_end(t_f).unwrap();
    sc
}

/// The delivery's plan: [`deliver`] on the ROM over [0, t_f] from the scenario's wave (pwl on
/// `knots` knots), path samples every output interval.
fn delivery_plan(sc: &Scenario, d: &Delivery, knots: usize) -> control::DeliverResult {
    let l0 = sc.rod.length;
    let prob = RomProblem::new(sc.ansatz().unwrap(), &sc.rom_config().unwrap()).unwrap();
    let opts = DeliverOptions::defaults(l0, d.t_final, sc.output_interval);
    let start = start_controls(sc, knots);
    let res = deliver(&prob, d, &start, &opts, &mut |_| {}).unwrap();
    assert!(res.converged, "plan: {}", res.reason);
    res
}

/// The delivery MPC on the small delivery (0.045 m by 0.08 s, eps >= 57 1/m): 4 intervals of
/// 20 ms, 3 knots per window, margins 2 1/m and 0.1 mm, each window solved to its KKT test
/// (at most 30 SQP iterations): the loop is the tracking MPC's (estimates reproduced exactly,
/// bounds kept), the windows shrink to the deadline (whatever the MPC horizon), the first
/// window is the margined plan's problem and gives its effort.
#[test]
fn delivery_loop_solves_every_window_to_the_deadline() {
    let sc = delivery_scenario(0.08, None);
    let d = Delivery::new(0.045, 0.08, 57.0, sc.rod.length, sc.initial.eps0).unwrap();
    let dm = DeliverMpcOptions {
        delivery: d,
        eps_margin: 2.0,
        mu_margin: 1e-4,
    };
    // The plan is the margined delivery's optimum.
    let dplan = Delivery::new(0.0451, 0.08, 59.0, sc.rod.length, sc.initial.eps0).unwrap();
    let plan = delivery_plan(&sc, &dplan, 3);
    // A horizon shorter than t_f: the delivery's window still runs to the deadline.
    let mut opts = MpcOptions::new(&sc, 0.02, 0.04);
    opts.knots = 3;
    opts.iterations = 30;
    opts.integration = Integration::at(1e-8);
    let mut lines = 0;
    let res = mpc_deliver(
        &sc,
        &plan.controls,
        &opts,
        &dm,
        &CancelToken::new(),
        &mut |_| lines += 1,
    )
    .unwrap();
    assert_eq!(lines, res.steps.len());
    check_closed_loop(&sc, &res, &opts);
    for st in &res.steps {
        assert!(
            (st.window - (0.08 - st.t)).abs() < 1e-12,
            "window {} at {}",
            st.window,
            st.t
        );
        assert_eq!(st.target_rows, (st.window / 1e-3).round() as usize);
        println!(
            "  interval {}: est eps {:.3} | window effort {:.6e} violation {:.2e} kkt {:.2e} ({} it, {})",
            st.index, st.estimate.q[1], st.objective, st.constraint_violation, st.gradient_norm,
            st.lm_iterations, st.reason
        );
    }
    // Window 0 starts from the plan's own state with the plan's family (3 knots uniform
    // over [0, t_f]) and the plan's margined delivery: it is the plan's problem (but for the
    // sample at t = 0, eps(0) = 100 1/m, inactive), so it converges to the plan's effort
    // within the KKT tolerance (f = E / E(start), E(start) = the plan's effort). (The
    // unmargined plan's effort is 8 % lower: the check sees the margins.)
    let w0 = &res.steps[0];
    assert_eq!(w0.reason, "kkt");
    assert!(w0.constraint_violation <= 1e-4, "{w0:?}");
    println!(
        "plan effort {:.6e} m s, window 0 {:.6e} m s",
        plan.effort, w0.objective
    );
    assert!((w0.objective - plan.effort).abs() <= 1e-3 * plan.effort);
    // The windows whose start state leaves room converge; the last two start at the full
    // rod's eps = 62.4 and 58.7 1/m, which the ROM sees decaying below eps_min + margin = 59
    // whatever the control (measured: scaled violations 1.1e-2, 4.8e-2), and end at their
    // least violation (elastic QPs) instead.
    for st in &res.steps {
        if st.index < 2 {
            assert_eq!(st.reason, "kkt", "interval {}", st.index);
        } else {
            assert!(st.constraint_violation > 1e-4, "{st:?}");
        }
    }
    let eps_min = res
        .full
        .samples
        .iter()
        .map(|s| s.eps)
        .fold(f64::INFINITY, f64::min);
    let mu_f = res.full.samples.last().unwrap().mu;
    println!(
        "delivery MPC: full rod mu(t_f) {mu_f:.5} m, eps_min {eps_min:.2} 1/m; plan (ROM) {:.5} m, {:.2} 1/m",
        plan.mu_final, plan.eps_min
    );
    assert!(mu_f.is_finite() && eps_min.is_finite());
}

#[test]
fn bad_delivery_margins_are_named() {
    let sc = delivery_scenario(0.08, None);
    let d = Delivery::new(0.045, 0.08, 57.0, sc.rod.length, sc.initial.eps0).unwrap();
    let opts = MpcOptions::new(&sc, 0.02, 0.08);
    let start = start_controls(&sc, 3);
    for (dm, name) in [
        (
            DeliverMpcOptions {
                delivery: d,
                eps_margin: -1.0,
                mu_margin: 0.0,
            },
            "eps_margin",
        ),
        (
            DeliverMpcOptions {
                delivery: d,
                eps_margin: 0.0,
                mu_margin: f64::NAN,
            },
            "mu_margin",
        ),
        (
            DeliverMpcOptions {
                delivery: Delivery { s_target: 0.5, ..d },
                eps_margin: 0.0,
                mu_margin: 0.0,
            },
            "s_target",
        ),
    ] {
        match mpc_deliver(&sc, &start, &opts, &dm, &CancelToken::new(), &mut |_| {}) {
            Err(control::ControlError::BadInput { field, .. }) => assert_eq!(field, name),
            other => panic!("{name}: {:?}", other.map(|r| r.reason)),
        }
    }
}

/// The delivery study of docs/control.md, section 7: the plan (the delivery optimum with the
/// margins, SQP, pwl `DL_KNOTS` knots (8), 1 ms path samples) played open loop on the full
/// rod against the delivery MPC started from it (the same margined delivery re-solved every
/// interval). `DL_DAMPING` (table-i-literal | elastica-octopus), `DL_MARGIN` (eps margin
/// [1/m], default 0), `DL_MU_MARGIN` [m] (0), `MPC_DT` (0.05), `MPC_KNOTS` (4), `MPC_ITERS`
/// (1). Judged against the unmargined delivery: mu(t_f) >= 0.1 m, eps >= 57 1/m at every
/// sample of the full rod's projection.
#[test]
#[ignore = "the delivery MPC study, seconds to a minute"]
fn mpc_deliver_study() {
    let env = |k: &str, d: f64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let damping = std::env::var("DL_DAMPING").unwrap_or_else(|_| "table-i-literal".into());
    let sc = delivery_scenario(0.5, Some(&damping));
    let l0 = sc.rod.length;
    let d = Delivery::new(0.1, 0.5, 57.0, l0, sc.initial.eps0).unwrap();
    let dm = DeliverMpcOptions {
        delivery: d,
        eps_margin: env("DL_MARGIN", 0.0),
        mu_margin: env("DL_MU_MARGIN", 0.0),
    };
    let dplan = Delivery::new(
        d.s_target + dm.mu_margin,
        d.t_final,
        d.eps_min + dm.eps_margin,
        l0,
        sc.initial.eps0,
    )
    .unwrap();
    let t0 = std::time::Instant::now();
    let plan = delivery_plan(&sc, &dplan, env("DL_KNOTS", 8.0) as usize);
    println!(
        "{damping}, margins {} 1/m, {} m: plan (SQP) effort {:.6e} m s, {} iterations, {:.2} s; ROM mu(t_f) {:.5} m, eps_min {:.3} 1/m",
        dm.eps_margin,
        dm.mu_margin,
        plan.effort,
        plan.iterations,
        t0.elapsed().as_secs_f64(),
        plan.mu_final,
        plan.eps_min
    );
    let outcome = |run: &scenario::ModelRun| {
        let eps = run
            .samples
            .iter()
            .map(|s| s.eps)
            .fold(f64::INFINITY, f64::min);
        let mu = run.samples.last().unwrap().mu;
        let met = d.met(mu, eps, l0, 1e-4);
        (mu, eps, met)
    };
    let open =
        control::mpc::run_full_with(&sc, &plan.controls, 0.5, &RunOptions::default()).unwrap();
    let (mo, eo, okay) = outcome(&open);
    println!("open loop (plan on the full rod): mu(t_f) {mo:.5} m, eps_min {eo:.3} 1/m, delivered {okay}");
    let mut opts = MpcOptions::new(&sc, env("MPC_DT", 0.05), 0.5);
    opts.knots = env("MPC_KNOTS", 4.0) as usize;
    opts.iterations = env("MPC_ITERS", 1.0) as usize;
    let res = mpc_deliver(&sc, &plan.controls, &opts, &dm, &CancelToken::new(), &mut |st| {
        println!(
            "  t {:.3}: est mu {:.5} eps {:.2} | window effort {:.4e} viol {:.1e} kkt {:.1e} ({} it, {}) {:.3} s | full at t_next mu {:.5} eps {:.2}",
            st.t, st.estimate.q[0], st.estimate.q[1], st.objective, st.constraint_violation,
            st.gradient_norm, st.lm_iterations, st.reason, st.reopt_seconds, st.actual[0], st.actual[1]
        )
    })
    .unwrap();
    let n = res.steps.len() as f64;
    let max_re = res
        .steps
        .iter()
        .map(|s| s.reopt_seconds)
        .fold(0.0, f64::max);
    if !res.completed {
        println!("closed loop not completed: {}", res.reason);
        return;
    }
    let (mc, ec, okc) = outcome(&res.full);
    let e_applied = control::deliver::effort(&res.applied, 0.5, l0).unwrap().0;
    println!(
        "closed loop (K {}, {} it, DT {} s): mu(t_f) {mc:.5} m, eps_min {ec:.3} 1/m, delivered {okc}; applied effort {e_applied:.6e} m s; re-optimisation {:.3} s mean, {max_re:.3} s max; {:.2} s wall",
        opts.knots,
        opts.iterations,
        opts.interval,
        res.reopt_seconds / n,
        res.wall_seconds
    );
}
