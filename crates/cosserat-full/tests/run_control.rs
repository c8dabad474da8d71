//! Run control: validation refuses bad configurations with typed errors, the configuration
//! round-trips through serde, a diverging run stops with a typed reason keeping only good
//! samples, and the interrupt flag and the observer stop a run.

use cosserat_full::{
    simulate, Divergence, FullError, FullModelConfig, InitialCurvature, StopReason,
};
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

fn go(cfg: &FullModelConfig) -> Result<cosserat_full::FullRun, FullError> {
    simulate(
        cfg,
        &mut |_| ControlFlow::Continue(()),
        &AtomicBool::new(false),
    )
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
    match r.stop {
        StopReason::Diverged { kind, t } => {
            assert!(t < cfg.t_end);
            assert!(matches!(
                kind,
                Divergence::NonFinite | Divergence::StrainBound { .. }
            ));
        }
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert_eq!(r.stop.as_str(), "diverged");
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
fn interrupt_flag_and_observer_stop_the_run() {
    let cfg = FullModelConfig::bend_propagation();
    let r = simulate(
        &cfg,
        &mut |_| ControlFlow::Continue(()),
        &AtomicBool::new(true),
    )
    .unwrap();
    assert_eq!(r.stop, StopReason::Interrupted);
    assert!(r.t_reached < 0.01 && r.samples.len() >= 2);
    let mut seen = 0;
    let r = simulate(
        &cfg,
        &mut |s| {
            seen += 1;
            if s.t >= 0.005 - 1e-12 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(r.stop.as_str(), "interrupted");
    assert_eq!(r.samples.len(), 6);
    assert_eq!(seen, 6);
    assert!((r.t_reached - 0.005).abs() < 1e-12);
}
