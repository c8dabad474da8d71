//! Parameter validation: every field of every struct is refused when NaN, infinite, negative or
//! zero as its documentation says, with an error naming the field; Table I presets.

// Exact comparisons are intended where a value is an input (Table I) or exactly representable.
#![allow(clippy::float_cmp)]

use proptest::prelude::*;
use rod_core::params::{
    DampingParams, DragParams, MuscleParams, NumericsParams, PaperParams, RodParams,
};
use rod_core::RodError;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Rule {
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite, any sign.
    Finite,
}

/// Runs the rule checks on one field: `set(base, value)` returns the struct with that field set
/// and `validate` its validation result.
fn check_field<T: Copy>(
    name: &str,
    rule: Rule,
    base: T,
    set: impl Fn(T, f64) -> T,
    validate: impl Fn(&T) -> Result<(), RodError>,
) {
    let refused = |v: f64| {
        let err = validate(&set(base, v)).expect_err(&format!("{name} = {v} must be refused"));
        let msg = err.to_string();
        assert!(
            msg.contains(name),
            "error for {name} = {v} does not name it: {msg}"
        );
        assert!(
            msg.contains(&format!("{v}")),
            "error for {name} = {v} lacks the value: {msg}"
        );
    };
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        refused(v);
    }
    match rule {
        Rule::Positive => {
            refused(0.0);
            refused(-1.0);
            refused(-1e-300);
        }
        Rule::NonNegative => {
            refused(-1.0);
            refused(-1e-300);
            assert!(
                validate(&set(base, 0.0)).is_ok(),
                "{name} = 0 must be accepted"
            );
        }
        Rule::Finite => {
            assert!(
                validate(&set(base, -3.0)).is_ok(),
                "{name} = -3 must be accepted"
            );
            assert!(
                validate(&set(base, 0.0)).is_ok(),
                "{name} = 0 must be accepted"
            );
        }
    }
    assert!(
        validate(&set(base, 0.3)).is_ok(),
        "{name} = 0.3 must be accepted"
    );
}

#[test]
fn rod_params_fields_are_validated() {
    let b = RodParams::paper();
    let v = |p: &RodParams| p.validate();
    check_field(
        "length",
        Rule::Positive,
        b,
        |mut p, x| {
            p.length = x;
            p
        },
        v,
    );
    check_field(
        "base_radius",
        Rule::Positive,
        b,
        |mut p, x| {
            p.base_radius = x;
            p
        },
        v,
    );
    check_field(
        "tip_radius",
        Rule::Positive,
        b,
        |mut p, x| {
            p.tip_radius = x;
            p
        },
        v,
    );
    check_field(
        "density",
        Rule::Positive,
        b,
        |mut p, x| {
            p.density = x;
            p
        },
        v,
    );
    check_field(
        "youngs_modulus",
        Rule::Positive,
        b,
        |mut p, x| {
            p.youngs_modulus = x;
            p
        },
        v,
    );
    // The constructor refuses what validate refuses.
    let e = RodParams::new(0.2, 0.01, -0.001, 1042.0, 1e4, 0.5).unwrap_err();
    assert!(e.to_string().contains("tip_radius"));
    assert!(RodParams::new(0.2, 0.01, 0.001, 1042.0, 1e4, 0.5).is_ok());
}

#[test]
fn poisson_ratio_must_lie_in_open_closed_interval() {
    let base = RodParams::paper();
    let with = |nu: f64| {
        RodParams {
            poisson_ratio: nu,
            ..base
        }
        .validate()
    };
    for nu in [0.5, 0.0, -0.999_999, 0.3, -0.5] {
        assert!(with(nu).is_ok(), "Poisson {nu} is valid");
    }
    for nu in [
        -1.0,
        -1.5,
        0.500_000_1,
        1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        let e = with(nu).expect_err("outside (-1, 0.5]");
        assert!(e.to_string().contains("poisson_ratio"), "{e}");
    }
    assert!(matches!(
        with(-1.0),
        Err(RodError::OutOfRange {
            field: "poisson_ratio",
            ..
        })
    ));
}

proptest! {
    #[test]
    fn poisson_ratio_accepted_exactly_inside(nu in -3.0..3.0f64) {
        let ok = RodParams { poisson_ratio: nu, ..RodParams::paper() }.validate().is_ok();
        prop_assert_eq!(ok, nu > -1.0 && nu <= 0.5);
    }
}

#[test]
fn drag_params_fields_are_validated() {
    let b = DragParams::paper();
    let v = |p: &DragParams| p.validate();
    check_field(
        "water_density",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.water_density = x;
            p
        },
        v,
    );
    check_field(
        "c_tan",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.c_tan = x;
            p
        },
        v,
    );
    check_field(
        "c_per",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.c_per = x;
            p
        },
        v,
    );
    assert!(DragParams::new(1022.0, -0.1, 5.0)
        .unwrap_err()
        .to_string()
        .contains("c_tan"));
    assert!(DragParams::none().validate().is_ok());
}

#[test]
fn damping_params_fields_are_validated() {
    let b = DampingParams::table_i_literal();
    let v = |p: &DampingParams| p.validate();
    check_field(
        "translational",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.translational = x;
            p
        },
        v,
    );
    check_field(
        "rotational",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.rotational = x;
            p
        },
        v,
    );
    check_field(
        "translational_exponent",
        Rule::Finite,
        b,
        |mut p, x| {
            p.translational_exponent = x;
            p
        },
        v,
    );
    check_field(
        "rotational_exponent",
        Rule::Finite,
        b,
        |mut p, x| {
            p.rotational_exponent = x;
            p
        },
        v,
    );
    assert!(DampingParams::new(0.01, 0.0, -0.01, 0.0)
        .unwrap_err()
        .to_string()
        .contains("rotational"));
    for p in [
        DampingParams::none(),
        DampingParams::elastica_octopus(),
        DampingParams::mass_proportional(0.5, &RodParams::paper()),
    ] {
        assert!(p.validate().is_ok());
    }
}

#[test]
fn muscle_params_fields_are_validated() {
    let b = MuscleParams::paper();
    let v = |p: &MuscleParams| p.validate();
    check_field(
        "zeta1",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.zeta1 = x;
            p
        },
        v,
    );
    check_field(
        "zeta2",
        Rule::NonNegative,
        b,
        |mut p, x| {
            p.zeta2 = x;
            p
        },
        v,
    );
    assert!(MuscleParams::new(1.0, -1.0)
        .unwrap_err()
        .to_string()
        .contains("zeta2"));
}

#[test]
fn numerics_params_fields_are_validated() {
    let b = NumericsParams::paper();
    let v = |p: &NumericsParams| p.validate();
    check_field(
        "dt_full",
        Rule::Positive,
        b,
        |mut p, x| {
            p.dt_full = x;
            p
        },
        v,
    );
    check_field(
        "dt_rom",
        Rule::Positive,
        b,
        |mut p, x| {
            p.dt_rom = x;
            p
        },
        v,
    );
    for n in [0usize, 1] {
        let e = NumericsParams { n_elements: n, ..b }
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("n_elements"), "{e}");
        assert!(e.to_string().contains(&n.to_string()), "{e}");
    }
    assert!(NumericsParams::new(1e-5, 1e-3, 2).is_ok());
}

#[test]
fn paper_params_validate_every_part() {
    let p = PaperParams::paper();
    assert!(p.validate().is_ok());
    let mut bad = p;
    bad.muscle.zeta1 = -1.0;
    assert!(bad.validate().unwrap_err().to_string().contains("zeta1"));
    let mut bad = p;
    bad.numerics.n_elements = 1;
    assert!(bad.validate().is_err());
    let mut bad = p;
    bad.damping.rotational = f64::NAN;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("rotational"));
}

/// Table I (inputs of the paper, asserted as such) and the damping presets.
#[test]
fn presets_equal_table_i() {
    let p = PaperParams::paper();
    assert_eq!(p.rod.length, 0.2); // 20 cm
    assert_eq!(p.rod.base_radius, 0.01); // 1 cm
    assert_eq!(p.rod.tip_radius, 0.001); // 0.1 cm
    assert_eq!(p.rod.density, 1042.0);
    assert_eq!(p.rod.youngs_modulus, 1.0e4); // 10 kPa
    assert_eq!(p.rod.poisson_ratio, 0.5); // Section IV: incompressible
    assert_eq!(p.drag.water_density, 1022.0);
    assert_eq!(p.drag.c_tan, 0.155);
    assert_eq!(p.drag.c_per, 5.065);
    assert_eq!(p.damping.translational, 0.01);
    assert_eq!(p.damping.rotational, 0.01);
    assert_eq!(p.damping.translational_exponent, 0.0);
    assert_eq!(p.damping.rotational_exponent, 0.0);
    assert_eq!(p.muscle.zeta1, 15.0);
    assert_eq!(p.muscle.zeta2, 15.0);
    assert_eq!(p.numerics.dt_full, 1e-5);
    assert_eq!(p.numerics.dt_rom, 1e-3);
    assert_eq!(p.numerics.n_elements, 100);
    assert_eq!(p.rod, RodParams::paper());
    assert_eq!(p.drag, DragParams::paper());
    assert_eq!(p.muscle, MuscleParams::paper());
    assert_eq!(p.numerics, NumericsParams::paper());
    assert_eq!(p.damping, DampingParams::table_i_literal());

    let e = DampingParams::elastica_octopus();
    assert_eq!(
        (
            e.translational,
            e.translational_exponent,
            e.rotational,
            e.rotational_exponent
        ),
        (0.01, 2.0, 0.01, 4.0)
    );
    let rod = RodParams::paper();
    let m = DampingParams::mass_proportional(2.0, &rod);
    let c0 = 2.0 * rod.density * std::f64::consts::PI * rod.base_radius.powi(2);
    assert!((m.translational - c0).abs() <= 1e-15 * c0);
    assert!((m.rotational - c0).abs() <= 1e-15 * c0);
    assert_eq!(
        (m.translational_exponent, m.rotational_exponent),
        (2.0, 2.0)
    );
    let n = DampingParams::none();
    assert_eq!((n.translational, n.rotational), (0.0, 0.0));
}
