//! Model-predictive control of the full rod: a target the full rod can reach (the projected
//! trajectory of a hidden full-rod run), tracked in closed loop and in open loop.
//!
//! The cheap test runs a short horizon; the study (`cargo test --release -p control --test
//! mpc -- --ignored --nocapture`) prints the numbers of docs/control.md.

// Exact comparisons are intended: the re-runs reproduce the trajectory bit for bit.
#![allow(clippy::float_cmp)]

use control::family::{Controls, Family, Limits};
use control::mpc::{estimate_state, mpc, open_loop, MpcOptions, MpcResult};
use control::optim::LmOptions;
use control::sensitivity::{Integration, Method};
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
