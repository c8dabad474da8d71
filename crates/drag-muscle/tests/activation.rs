//! Activation: the stiffening wave (eq. stiffening_wave) is finite and in [0, 1] everywhere,
//! matches the paper's form, and its time derivative matches finite differences; schedules
//! interpolate, extrapolate and validate as documented.

// Exact comparisons are intended where a value is an input or exactly representable.
#![allow(clippy::float_cmp)]

use drag_muscle::{Activation, LawError, NoActivation, Schedule, StiffeningWave};
use proptest::prelude::*;

fn table(t: &[f64], v: &[f64]) -> Schedule {
    Schedule::Table {
        t: t.to_vec(),
        value: v.to_vec(),
    }
}

fn affine(a: f64, b: f64) -> Schedule {
    Schedule::Affine {
        intercept: a,
        slope: b,
    }
}

/// u, du/dt finite and u in [0, 1] for fronts a million metres away and any steepness.
#[test]
fn stiffening_wave_never_overflows() {
    for steep in [0.0, 1.0, 200.0, 1e6, 1e300, f64::MAX] {
        for (beta, v) in [(0.0, 0.5), (0.5, 5.0), (1.0, -5.0), (7.0, 0.5), (-3.0, 0.5)] {
            let w = StiffeningWave::new(affine(0.0, v), affine(beta, 0.1), steep).unwrap();
            for ds in [-1e6, -1.0, -1e-9, 0.0, 1e-9, 1.0, 1e6] {
                for t in [0.0, 0.3, 2.0] {
                    let s = w.alpha.eval(t) + ds;
                    let (u, du) = (w.u(s, t), w.du_dt(s, t));
                    assert!(
                        u.is_finite() && (0.0..=1.0).contains(&u),
                        "u {u} at ds {ds}, a {steep}"
                    );
                    // Never NaN; finite except exactly at the front of a wave steeper than
                    // f64 can hold (there du/dt = beta alpha' a / 4 overflows to +-inf).
                    assert!(!du.is_nan(), "du/dt NaN at ds {ds}, a {steep}");
                    if steep <= 1e6 || ds != 0.0 {
                        assert!(du.is_finite(), "du/dt {du} at ds {ds}, a {steep}");
                    }
                    if ds.abs() >= 1.0 && steep >= 200.0 {
                        // Far from a steep front only the magnitude's rate remains behind it
                        // (u = beta there) and nothing ahead of it (u = 0).
                        let raw = beta + 0.1 * t;
                        let db = if (0.0..=1.0).contains(&raw) { 0.1 } else { 0.0 };
                        let expect = if ds < 0.0 { db } else { 0.0 };
                        assert!(
                            (du - expect).abs() <= 1e-80,
                            "du/dt {du} at ds {ds}, a {steep}"
                        );
                    }
                }
            }
        }
    }
    let w = StiffeningWave::paper_bend_propagation(0.2);
    assert_eq!(w.u(-1e6, 0.0), 0.5);
    assert_eq!(w.u(1e6, 0.0), 0.0);
    assert_eq!(StiffeningWave::switch(f64::INFINITY), 0.0);
    assert_eq!(StiffeningWave::switch(f64::NEG_INFINITY), 1.0);
    assert_eq!(StiffeningWave::switch_slope(f64::INFINITY), 0.0);
    assert_eq!(StiffeningWave::switch_slope(0.0), 0.25);
}

proptest! {
    /// The paper's form beta (1 - 1/(1 + exp(-a (s - alpha)))) where it is safe to evaluate.
    #[test]
    fn stiffening_wave_is_the_papers(
        s in 0.0..0.2f64, t in 0.0..1.25f64, beta in 0.0..=1.0f64, v0 in 0.0..0.5f64,
        steep in 1.0..400.0f64,
    ) {
        let w = StiffeningWave::new(affine(0.04, v0), Schedule::Constant { value: beta }, steep).unwrap();
        let alpha = 0.04 + v0 * t;
        let paper = beta * (1.0 - 1.0 / (1.0 + (-steep * (s - alpha)).exp()));
        prop_assert!((w.u(s, t) - paper).abs() <= 1e-15);
        // At the front u = beta / 2; behind it (s << alpha) u -> beta, ahead u -> 0.
        prop_assert!((w.u(alpha, t) - 0.5 * beta).abs() <= 1e-15);
        // The slope helper is f (1 - f).
        let x = steep * (s - alpha);
        let f = StiffeningWave::switch(x);
        prop_assert!((StiffeningWave::switch_slope(x) - f * (1.0 - f)).abs() <= 4.0 * f64::EPSILON);
    }

    /// du/dt against a central difference in t (step 1e-7 s; u varies on the time scale
    /// 1/(a |alpha'|) >= 1/(400 * 0.5) = 5 ms, so the truncation error is ~(1e-7/5e-3)^2 ~ 4e-10
    /// relative, the round-off ~ EPS / 1e-7 ~ 2e-9): tolerance 1e-6 (|du/dt| + 1).
    #[test]
    fn du_dt_matches_fd_affine_alpha_table_beta(
        s in 0.0..0.2f64, t in 0.0..1.0f64, v0 in -0.5..0.5f64, a0 in -0.1..0.3f64,
        b in proptest::collection::vec(0.0..=1.0f64, 4), steep in 1.0..400.0f64,
    ) {
        let w = StiffeningWave::new(
            affine(a0, v0),
            table(&[0.0, 0.3, 0.6, 1.0], &b),
            steep,
        ).unwrap();
        // Stay clear of the table's kinks (FD across a kink measures the average slope).
        prop_assume!([0.0, 0.3, 0.6, 1.0].iter().all(|&k: &f64| (t - k).abs() > 1e-5));
        let h = 1e-7;
        let fd = (w.u(s, t + h) - w.u(s, t - h)) / (2.0 * h);
        let du = w.du_dt(s, t);
        prop_assert!((fd - du).abs() <= 1e-6 * (du.abs() + 1.0), "fd {fd} vs du/dt {du}");
    }

    /// Same with a table front alpha(t) and an affine magnitude that leaves [0, 1] (clamped:
    /// there beta' drops out of du/dt).
    #[test]
    fn du_dt_matches_fd_table_alpha_clamped_beta(
        s in 0.0..0.2f64, t in 0.0..2.0f64, al in proptest::collection::vec(-0.05..0.25f64, 3),
        b0 in -0.5..1.5f64, b1 in -1.0..1.0f64,
    ) {
        let w = StiffeningWave::new(table(&[0.0, 0.7, 1.5], &al), affine(b0, b1), 200.0).unwrap();
        prop_assume!([0.0, 0.7, 1.5].iter().all(|&k: &f64| (t - k).abs() > 1e-5));
        let braw = b0 + b1 * t;
        prop_assume!(braw.abs() > 1e-5 && (braw - 1.0).abs() > 1e-5);
        let h = 1e-7;
        let fd = (w.u(s, t + h) - w.u(s, t - h)) / (2.0 * h);
        let du = w.du_dt(s, t);
        prop_assert!((fd - du).abs() <= 1e-6 * (du.abs() + 1.0), "fd {fd} vs du/dt {du}");
    }
}

#[test]
fn schedule_table_interpolates_and_holds() {
    let sch = table(&[0.0, 1.0, 3.0], &[2.0, 4.0, 0.0]);
    assert!(sch.validate("beta").is_ok());
    assert_eq!(sch.eval(0.0), 2.0);
    assert_eq!(sch.eval(1.0), 4.0);
    assert_eq!(sch.eval(3.0), 0.0);
    assert!((sch.eval(0.25) - 2.5).abs() < 1e-15);
    assert!((sch.eval(2.0) - 2.0).abs() < 1e-15);
    assert_eq!(sch.eval(-5.0), 2.0);
    assert_eq!(sch.eval(10.0), 0.0);
    assert!((sch.rate(0.5) - 2.0).abs() < 1e-15);
    assert!((sch.rate(2.5) + 2.0).abs() < 1e-15);
    assert_eq!(sch.rate(-1.0), 0.0);
    assert_eq!(sch.rate(4.0), 0.0);
    // One point: a constant.
    let one = table(&[0.5], &[0.3]);
    assert!(one.validate("beta").is_ok());
    assert_eq!(
        (one.eval(0.0), one.eval(9.0), one.rate(0.5)),
        (0.3, 0.3, 0.0)
    );
    assert_eq!(affine(1.0, 2.0).eval(3.0), 7.0);
    assert_eq!(affine(1.0, 2.0).rate(3.0), 2.0);
    assert_eq!(Schedule::Constant { value: 0.4 }.rate(1.0), 0.0);
    // An unvalidated malformed table does not panic.
    let bad = table(&[0.0, 1.0, 2.0], &[1.0]);
    assert_eq!(bad.eval(1.5), 1.0);
    assert_eq!(bad.rate(1.5), 0.0);
}

#[test]
fn schedule_validation_names_the_problem() {
    let msg = |s: Schedule| match s.validate("alpha") {
        Err(e @ LawError::BadTable { .. }) => e.to_string(),
        Err(e) => panic!("unexpected error kind {e}"),
        Ok(()) => panic!("{s:?} must be refused"),
    };
    assert!(msg(table(&[], &[])).contains("alpha"));
    assert!(msg(table(&[0.0, 1.0], &[1.0])).contains("2 and 1"));
    let m = msg(table(&[0.0, 1.0, 1.0], &[1.0, 2.0, 3.0]));
    assert!(m.contains("increase") && m.contains("t[1]"), "{m}");
    assert!(msg(table(&[0.0, 2.0, 1.0], &[1.0, 2.0, 3.0])).contains("t[2]"));
    assert!(msg(table(&[0.0, f64::NAN], &[1.0, 2.0])).contains("row 1"));
    assert!(msg(table(&[0.0, 1.0], &[1.0, f64::INFINITY])).contains("row 1"));
    let e = Schedule::Constant { value: f64::NAN }
        .validate("beta")
        .unwrap_err();
    assert!(e.to_string().contains("beta"), "{e}");
    assert!(affine(0.0, f64::NAN).validate("alpha").is_err());
    let e =
        StiffeningWave::new(affine(0.0, 1.0), Schedule::Constant { value: 0.5 }, -1.0).unwrap_err();
    assert!(e.to_string().contains("steepness"), "{e}");
    assert!(StiffeningWave::new(
        affine(0.0, 1.0),
        Schedule::Constant { value: 0.5 },
        f64::NAN
    )
    .is_err());
    let e = StiffeningWave::new(
        table(&[1.0, 0.0], &[0.0, 1.0]),
        Schedule::Constant { value: 0.5 },
        200.0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("alpha"), "{e}");
}

#[test]
fn presets_and_serde() {
    let w = StiffeningWave::paper_bend_propagation(0.2);
    // alpha = (0.2 + 0.8 t) L0.
    assert!((w.alpha.eval(0.0) - 0.04).abs() < 1e-16 && (w.alpha.rate(0.0) - 0.16).abs() < 1e-16);
    assert!(matches!(w.alpha, Schedule::Affine { .. }));
    assert_eq!(w.beta, Schedule::Constant { value: 0.5 });
    assert_eq!(w.steepness, 200.0);
    let c = StiffeningWave::constant_speed(0.1, 0.7);
    assert_eq!((c.alpha.eval(2.0), c.beta.eval(2.0)), (0.2, 0.7));
    assert!(w.validate().is_ok() && c.validate().is_ok());
    assert_eq!(
        (NoActivation.u(0.1, 1.0), NoActivation.du_dt(0.1, 1.0)),
        (0.0, 0.0)
    );
    // The tagged serde form used by scenario files round-trips.
    let json = serde_json::to_string(&w).unwrap();
    assert!(json.contains("\"kind\":\"affine\""), "{json}");
    let back: StiffeningWave = serde_json::from_str(&json).unwrap();
    assert_eq!(back, w);
    let t: Schedule =
        serde_json::from_str(r#"{"kind":"table","t":[0,1],"value":[0,0.5]}"#).unwrap();
    assert_eq!(t.eval(0.5), 0.25);
    assert!(serde_json::from_str::<Schedule>(r#"{"kind":"constant","value":1,"oops":2}"#).is_err());
}
