//! The damping law as a model sees it (`DampingLaw`: power law or custom profile): how it is
//! compared, shown, validated, sampled and serialised. Written for the survivors of
//! cargo-mutants on `src/damping.rs` (docs/reliability-testing.md); each test names what it
//! pins.

// Exact comparisons are intended: the coefficients are inputs or exact products.
#![allow(clippy::float_cmp)]

use drag_muscle::damping::serde_law;
use drag_muscle::{DampingLaw, FnDamping, LinearDamping};
use rod_core::params::{DampingParams, RodParams};

fn octopus() -> DampingParams {
    DampingParams::elastica_octopus()
}

/// `as_power_law` gives the parameters back for a power law and nothing for a custom profile.
#[test]
fn as_power_law_only_for_power_laws() {
    let p = octopus();
    assert_eq!(DampingLaw::from(p).as_power_law(), Some(&p));
    let c = DampingLaw::custom(FnDamping(|_s: f64| [0.1, 0.2]));
    assert_eq!(c.as_power_law(), None);
}

/// `validate` refuses a power law with a negative or non-finite coefficient (built without
/// its validated constructor) and accepts custom profiles (checked where sampled).
#[test]
fn validate_refuses_bad_power_laws() {
    assert!(DampingLaw::from(octopus()).validate().is_ok());
    for bad in [
        DampingParams {
            translational: -0.01,
            ..octopus()
        },
        DampingParams {
            rotational: f64::NAN,
            ..octopus()
        },
        DampingParams {
            translational_exponent: f64::INFINITY,
            ..octopus()
        },
    ] {
        let e = DampingLaw::from(bad).validate().unwrap_err().to_string();
        assert!(!e.is_empty());
    }
    let c = DampingLaw::custom(FnDamping(|_s: f64| [-1.0, 0.0]));
    assert!(c.validate().is_ok());
    // LinearDamping::new checks the same way.
    assert!(LinearDamping::new(&DampingParams {
        rotational: -1.0,
        ..octopus()
    })
    .is_err());
    assert_eq!(LinearDamping::new(&octopus()).unwrap().params, octopus());
}

/// Equality: power laws by value, custom profiles by identity, never across kinds.
#[test]
fn equality_by_value_and_by_identity() {
    let a = DampingLaw::from(octopus());
    assert_eq!(a, DampingLaw::from(octopus()));
    assert_ne!(a, DampingLaw::from(DampingParams::table_i_literal()));
    let c = DampingLaw::custom(FnDamping(|_s: f64| [0.1, 0.2]));
    let same = c.clone();
    assert_eq!(c, same, "a clone shares the profile");
    let other = DampingLaw::custom(FnDamping(|_s: f64| [0.1, 0.2]));
    assert_ne!(c, other, "two profiles are two objects");
    assert_ne!(a, c);
    assert_ne!(c, a);
}

/// Debug output names the kind (and the parameters of a power law).
#[test]
fn debug_names_the_kind() {
    let a = format!("{:?}", DampingLaw::from(octopus()));
    assert!(
        a.starts_with("DampingLaw::PowerLaw(") && a.contains("translational"),
        "{a}"
    );
    let c = format!("{:?}", DampingLaw::custom(FnDamping(|_s: f64| [0.0, 0.0])));
    assert_eq!(c, "DampingLaw::Custom(..)");
}

/// Coefficients and checked samples of both kinds at several arc lengths.
#[test]
fn coefficients_and_samples_of_both_kinds() {
    let rod = RodParams::paper();
    let p = octopus();
    let law = DampingLaw::from(p);
    let custom = DampingLaw::custom(FnDamping(|s: f64| [0.5 + s, 2.0 * s]));
    for s in [0.0, 0.05, 0.2] {
        let want = LinearDamping { params: p }.coefficients(&rod, s);
        assert_eq!(law.coefficients(&rod, s), want);
        assert_eq!(law.sample(&rod, s).unwrap(), want);
        assert_eq!(custom.coefficients(&rod, s), [0.5 + s, 2.0 * s]);
        assert_eq!(custom.sample(&rod, s).unwrap(), [0.5 + s, 2.0 * s]);
    }
    // Zero is valid, a negative or infinite value is not, and the message names which one.
    let zero = DampingLaw::custom(FnDamping(|_s: f64| [0.0, 0.0]));
    assert_eq!(zero.sample(&rod, 0.1).unwrap(), [0.0, 0.0]);
    let neg_r = DampingLaw::custom(FnDamping(|_s: f64| [0.1, -1e-300]));
    let e = neg_r.sample(&rod, 0.1).unwrap_err().to_string();
    assert!(e.contains("c_r") && !e.contains("c_t"), "{e}");
    let inf_t = DampingLaw::custom(FnDamping(|_s: f64| [f64::INFINITY, 0.1]));
    let e = inf_t.sample(&rod, 0.1).unwrap_err().to_string();
    assert!(e.contains("c_t"), "{e}");
}

/// The power law's profile: c_t = c_t0 ratio^p_t and c_r = c_r0 ratio^p_r with distinct
/// coefficients and exponents (a swap of the two would pass with equal ones).
#[test]
fn power_law_profile_keeps_its_channels_apart() {
    let rod = RodParams::paper();
    let p = DampingParams::new(0.03, 1.0, 0.005, 3.0).unwrap();
    let law = LinearDamping::new(&p).unwrap();
    for s in [0.0, 0.1, 0.2] {
        let r = rod.radius_ratio(s);
        let [ct, cr] = law.coefficients(&rod, s);
        assert!((ct - 0.03 * r).abs() <= 1e-17, "{ct}");
        assert!((cr - 0.005 * r.powi(3)).abs() <= 1e-17, "{cr}");
    }
    // Force and couple: signs and sizes.
    assert_eq!(LinearDamping::force(2.0, [1.0, -3.0]), [-2.0, 6.0]);
    assert_eq!(LinearDamping::couple(0.5, 4.0), -2.0);
    assert_eq!(LinearDamping::rayleigh(2.0, 0.5, [1.0, -3.0], 4.0), 14.0);
}

/// serde form: a power law round-trips through its parameter table; a custom profile cannot
/// be written.
#[test]
fn serde_law_round_trips_power_laws_and_refuses_custom() {
    let law = DampingLaw::from(DampingParams::new(0.03, 1.0, 0.005, 3.0).unwrap());
    let v = serde_law::serialize(&law, serde_json::value::Serializer).unwrap();
    assert_eq!(v["translational"], 0.03);
    assert_eq!(v["rotational_exponent"], 3.0);
    let back = serde_law::deserialize(v).unwrap();
    assert_eq!(back, law);
    let c = DampingLaw::custom(FnDamping(|_s: f64| [0.0, 0.0]));
    let e = serde_law::serialize(&c, serde_json::value::Serializer).unwrap_err();
    assert!(e.to_string().contains("custom"), "{e}");
}

/// A `LinearDamping` used as a profile (`dyn DampingProfile`, as a custom law) gives its power
/// law's coefficients.
#[test]
fn linear_damping_as_a_profile() {
    let rod = RodParams::paper();
    let lin = LinearDamping::new(&DampingParams::new(0.03, 1.0, 0.005, 3.0).unwrap()).unwrap();
    let law = DampingLaw::custom(lin);
    for s in [0.0, 0.1, 0.2] {
        let want = lin.coefficients(&rod, s);
        assert!(want[0] > 0.0 && want[1] > 0.0 && want[0] != want[1]);
        assert_eq!(law.coefficients(&rod, s), want);
    }
}
