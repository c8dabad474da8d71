//! Tests written against cargo-mutants survivors in `src/activation.rs` (a whole-file run,
//! docs/reliability-testing.md): the `ActivationLaw` wrapper (equality, conversions,
//! validation, evaluation and breakpoints by kind, its `Debug`), the `Activation` trait's
//! default breakpoints, and `NodeActivation`'s accessors. Elsewhere in the workspace these are
//! exercised through the models; here each is asserted directly.

// Exact comparisons are intended: every value below is an input or computed by the same
// expression.
#![allow(clippy::float_cmp)]

use drag_muscle::{Activation, ActivationLaw, NodeActivation, Schedule, StiffeningWave};
use std::sync::Arc;

/// u = s t, du/dt = s, with the trait's default breakpoints.
#[derive(Debug)]
struct Ramp;

impl Activation for Ramp {
    fn u(&self, s: f64, t: f64) -> f64 {
        s * t
    }
    fn du_dt(&self, s: f64, _t: f64) -> f64 {
        s
    }
}

/// A custom law with breakpoints of its own.
struct Kinked;

impl Activation for Kinked {
    fn u(&self, _s: f64, t: f64) -> f64 {
        t.min(0.5)
    }
    fn du_dt(&self, _s: f64, t: f64) -> f64 {
        if t < 0.5 {
            1.0
        } else {
            0.0
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![0.5]
    }
}

fn table_wave() -> StiffeningWave {
    StiffeningWave {
        alpha: Schedule::Table {
            t: vec![0.0, 0.3, 1.0],
            value: vec![0.01, 0.05, 0.15],
        },
        beta: Schedule::Constant { value: 0.7 },
        steepness: 150.0,
    }
}

#[test]
fn the_default_breakpoints_are_none_and_the_law_forwards_its_kinds() {
    assert!(Ramp.breakpoints().is_empty());
    assert!(ActivationLaw::None.breakpoints().is_empty());
    assert!(ActivationLaw::custom(Ramp).breakpoints().is_empty());
    assert_eq!(ActivationLaw::custom(Kinked).breakpoints(), vec![0.5]);
    let w = table_wave();
    assert_eq!(w.breakpoints(), vec![0.0, 0.3, 1.0]);
    assert_eq!(ActivationLaw::from(w).breakpoints(), vec![0.0, 0.3, 1.0]);
}

#[test]
fn the_law_evaluates_each_kind() {
    let w = table_wave();
    let (wave, ramp, none) = (
        ActivationLaw::from(w.clone()),
        ActivationLaw::custom(Ramp),
        ActivationLaw::None,
    );
    for (s, t) in [
        (0.0, 0.1),
        (0.02, 0.1),
        (0.05, 0.3),
        (0.1, 0.7),
        (0.19, 1.2),
    ] {
        assert_eq!(none.u(s, t), 0.0);
        assert_eq!(none.du_dt(s, t), 0.0);
        assert_eq!(wave.u(s, t), w.u(s, t));
        assert_eq!(wave.du_dt(s, t), w.du_dt(s, t));
        assert_eq!(ramp.u(s, t), s * t);
        assert_eq!(ramp.du_dt(s, t), s);
    }
    // The wave's values are not constants (so the checks above compare real evaluations).
    assert!(w.u(0.0, 0.1) > 0.5 && w.u(0.19, 0.1) < 1e-3);
    assert!(w.du_dt(0.05, 0.2).abs() > 1.0);
}

#[test]
fn equality_compares_kinds_waves_and_custom_identity() {
    let w = table_wave();
    assert_eq!(ActivationLaw::None, ActivationLaw::None);
    assert_eq!(
        ActivationLaw::from(w.clone()),
        ActivationLaw::from(w.clone())
    );
    let mut other = w.clone();
    other.steepness = 151.0;
    assert_ne!(ActivationLaw::from(w.clone()), ActivationLaw::from(other));
    assert_ne!(ActivationLaw::from(w.clone()), ActivationLaw::None);
    assert_ne!(ActivationLaw::None, ActivationLaw::from(w.clone()));
    let shared: Arc<dyn Activation> = Arc::new(Ramp);
    let a = ActivationLaw::from(shared.clone());
    let b = ActivationLaw::from(shared);
    assert_eq!(a, b, "the same object");
    assert_ne!(
        a,
        ActivationLaw::custom(Ramp),
        "another object of the same type"
    );
    assert_ne!(a, ActivationLaw::None);
    assert_ne!(ActivationLaw::from(w), a);
}

#[test]
fn conversions_and_kind_queries() {
    let w = table_wave();
    assert!(ActivationLaw::from(None::<StiffeningWave>).is_none());
    let some = ActivationLaw::from(Some(w.clone()));
    assert!(!some.is_none());
    assert_eq!(some.as_wave(), Some(&w));
    let custom = ActivationLaw::from(Arc::new(Ramp) as Arc<dyn Activation>);
    assert!(matches!(custom, ActivationLaw::Custom(_)) && !custom.is_none());
    assert_eq!(custom.u(0.1, 2.0), 0.2);
    assert!(ActivationLaw::None.is_none());
    assert!(ActivationLaw::default().is_none());
}

#[test]
fn validation_checks_the_wave_only() {
    assert!(ActivationLaw::None.validate().is_ok());
    assert!(ActivationLaw::custom(Ramp).validate().is_ok());
    assert!(ActivationLaw::from(table_wave()).validate().is_ok());
    let mut bad = table_wave();
    bad.steepness = -1.0;
    let err = ActivationLaw::from(bad).validate().unwrap_err();
    assert!(err.to_string().contains("steepness"), "{err}");
}

#[test]
fn debug_names_the_kind() {
    assert_eq!(format!("{:?}", ActivationLaw::None), "ActivationLaw::None");
    assert_eq!(
        format!("{:?}", ActivationLaw::custom(Ramp)),
        "ActivationLaw::Custom(..)"
    );
    let w = table_wave();
    assert_eq!(
        format!("{:?}", ActivationLaw::from(w.clone())),
        format!("ActivationLaw::Wave({w:?})")
    );
}

#[test]
fn node_activation_keeps_its_law_and_nodes() {
    let s = [0.0, 0.05, 0.125, 0.2];
    let w = ActivationLaw::from(table_wave());
    let na = NodeActivation::new(w.clone(), &s);
    assert_eq!(na.law(), &w);
    assert_eq!(na.nodes(), &s);
    assert!(!na.is_none());
    let none = NodeActivation::new(ActivationLaw::None, &s);
    assert!(none.is_none());
    assert_eq!(none.nodes(), &s);
    assert_eq!(none.law(), &ActivationLaw::None);
}

#[test]
fn serde_law_round_trips_waves_and_none_and_refuses_custom() {
    use drag_muscle::activation::serde_law;
    let w = ActivationLaw::from(table_wave());
    let v = serde_law::serialize(&w, serde_json::value::Serializer).unwrap();
    assert!(v.is_object(), "{v}");
    let back = serde_law::deserialize(v).unwrap();
    assert_eq!(back, w);
    let none = serde_law::serialize(&ActivationLaw::None, serde_json::value::Serializer).unwrap();
    assert!(none.is_null());
    assert!(serde_law::deserialize(none).unwrap().is_none());
    let err = serde_law::serialize(&ActivationLaw::custom(Ramp), serde_json::value::Serializer)
        .unwrap_err();
    assert!(err.to_string().contains("custom"), "{err}");
}
