//! Run control: validation refuses bad configurations with typed errors, the configuration
//! round-trips through serde, a diverging run stops with a typed reason keeping only good
//! samples, and the cancellation token (read at every step) and the observer stop a run.

use cosserat_full::{simulate, FullError, FullModelConfig, FullSample, InitialCurvature};
use rod_core::run::{CancelToken, Divergence, Never, Observe, StopReason};
use std::ops::ControlFlow;

fn go(cfg: &FullModelConfig) -> Result<cosserat_full::FullRun, FullError> {
    simulate(cfg, &mut Never, &CancelToken::new())
}

#[test]
fn bad_configurations_are_refused_with_the_offending_value() {
    let base = FullModelConfig::bend_propagation();
    let mut c = base.clone();
    c.n_elements = 1;
    assert_eq!(go(&c).unwrap_err(), FullError::TooFewElements { value: 1 });
    let c = base.clone().with_stepper(Default::default(), 0.0);
    assert!(matches!(
        go(&c),
        Err(FullError::BadSetting { field: "dt", .. })
    ));
    let mut c = base.clone();
    c.theta0 = f64::NAN;
    assert!(matches!(
        go(&c),
        Err(FullError::BadSetting {
            field: "theta0",
            ..
        })
    ));
    let mut c = base.clone();
    c.initial = InitialCurvature::Lorentzian {
        k: 1.2,
        mu: 0.04,
        eps: -1.0,
    };
    assert!(matches!(go(&c), Err(FullError::BadCurvature { .. })));
    let mut c = base.clone();
    c.rod.youngs_modulus = -1.0;
    assert!(matches!(go(&c), Err(FullError::Param(_))));
    let mut c = base;
    c.output_interval = 0.0;
    assert!(matches!(
        go(&c),
        Err(FullError::BadSetting {
            field: "output_interval",
            ..
        })
    ));
}

#[test]
fn configuration_round_trips_through_serde() {
    // TOML (the CLI's format) round-trips every float exactly.
    for cfg in [
        FullModelConfig::unfolding(),
        FullModelConfig::bend_propagation(),
    ] {
        let text = toml::to_string(&cfg).unwrap();
        let back: FullModelConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, cfg);
    }
    // Defaults fill the optional fields; unknown keys are refused.
    let mut v: serde_json::Value = serde_json::to_value(FullModelConfig::unfolding()).unwrap();
    let m = v.as_object_mut().unwrap();
    for k in [
        "n_elements",
        "dt",
        "output_interval",
        "stepper",
        "bounds",
        "tip_force",
    ] {
        m.remove(k);
    }
    let back: FullModelConfig = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(back, FullModelConfig::unfolding());
    v.as_object_mut()
        .unwrap()
        .insert("n_elemnts".into(), 3.into());
    assert!(serde_json::from_value::<FullModelConfig>(v).is_err());
}

#[test]
fn an_unstable_step_stops_with_a_divergence_and_keeps_only_good_samples() {
    // 5e-4 s is above position Verlet's stability limit (2.2e-4 s) for this run.
    let cfg = FullModelConfig::bend_propagation().with_stepper(Default::default(), 5e-4);
    let r = go(&cfg).unwrap();
    match &r.stop {
        StopReason::Diverged(Divergence::NonFinite { t })
        | StopReason::Diverged(Divergence::StrainBound { t, .. }) => {
            assert!(*t < cfg.t_end);
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert_eq!(r.stop.id(), "diverged");
    assert!(!r.samples.is_empty());
    for s in &r.samples {
        assert!(s
            .x
            .iter()
            .chain(&s.y)
            .chain(&s.kappa)
            .all(|v| v.is_finite()));
        assert!(s.energy().is_finite());
    }
    assert!(r.t_reached < cfg.t_end);
}

#[test]
fn a_cancelled_token_stops_the_run_at_the_next_step() {
    let cfg = FullModelConfig::bend_propagation();
    // Cancelled before the start: one step, then a last sample of the state reached.
    let token = CancelToken::new();
    token.cancel();
    let r = simulate(&cfg, &mut Never, &token).unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert_eq!(r.stop.detail(), "interrupted");
    assert_eq!(r.stats.steps, 1);
    assert_eq!(r.samples.len(), 2);
    assert!((r.t_reached - cfg.dt).abs() < 1e-15);
    // Cancelled by a clone from inside the observer at t = 3 ms: the token is read at every
    // step (not only at the divergence checks every 100 steps), so the run stops one step
    // later, at 3.01 ms.
    let token = CancelToken::new();
    let handle = token.clone();
    let r = simulate(
        &cfg,
        &mut |s: &FullSample| {
            if s.t >= 0.003 - 1e-12 {
                handle.cancel();
            }
            ControlFlow::Continue(())
        },
        &token,
    )
    .unwrap();
    assert_eq!(r.stop.id(), "interrupted");
    assert_eq!(r.stats.steps, 301);
    assert_eq!(r.stats.kicks, 301);
    assert!((r.t_reached - 0.00301).abs() < 1e-12, "{}", r.t_reached);
    assert_eq!(r.samples.len(), 5);
}

#[test]
fn the_observer_stops_the_run_and_a_full_run_completes() {
    let cfg = FullModelConfig::bend_propagation();
    let mut seen = 0;
    let r = simulate(
        &cfg,
        &mut |s: &FullSample| {
            seen += 1;
            if s.t >= 0.005 - 1e-12 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
        &CancelToken::new(),
    )
    .unwrap();
    assert_eq!(r.stop, StopReason::ObserverStop);
    assert_eq!(r.stop.id(), "observer_stop");
    assert_eq!(r.samples.len(), 6);
    assert_eq!(seen, 6);
    assert!((r.t_reached - 0.005).abs() < 1e-12);
    // A stop at the very first sample takes no step.
    let r = simulate(
        &cfg,
        &mut |_: &FullSample| ControlFlow::Break(()),
        &CancelToken::new(),
    )
    .unwrap();
    assert_eq!(
        (r.stop.id(), r.stats.steps, r.samples.len()),
        ("observer_stop", 0, 1)
    );
    // A dyn observer works as well; a completed run reports rod-core's detail and its cost.
    let mut count = 0usize;
    let mut counter = |_: &FullSample| {
        count += 1;
        ControlFlow::Continue(())
    };
    let obs: &mut dyn Observe<FullSample> = &mut counter;
    let r = simulate(&cfg.clone().with_t_end(0.01), obs, &CancelToken::new()).unwrap();
    assert_eq!(r.stop, StopReason::Completed);
    assert_eq!(r.stop.detail(), "reached t_end");
    assert_eq!(count, 11);
    assert_eq!(
        (r.stats.steps, r.stats.kicks, r.stats.rejected),
        (1000, 1000, 0)
    );
    assert!(r.stats.wall_seconds > 0.0);
}
