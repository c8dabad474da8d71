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
            // The pointwise law stays finite beyond what validation accepts (MAX_STEEPNESS).
            let w = StiffeningWave {
                alpha: affine(0.0, v),
                beta: affine(beta, 0.1),
                steepness: steep,
            };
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

/// Validation refuses a steepness the models cannot represent and names it.
#[test]
fn steepness_beyond_the_limit_is_refused() {
    use drag_muscle::activation::MAX_STEEPNESS;
    let ok = StiffeningWave::new(affine(0.0, 0.1), affine(0.5, 0.0), MAX_STEEPNESS);
    assert!(ok.is_ok());
    for bad in [2e6, 1e300, f64::INFINITY, f64::NAN, -1.0] {
        let e = StiffeningWave::new(affine(0.0, 0.1), affine(0.5, 0.0), bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("steepness"), "{bad}: {e}");
    }
}

/// The scale of du/dt at the front: |beta'| + beta a |alpha'| / 4.
fn du_scale(w: &StiffeningWave, t: f64) -> f64 {
    w.beta.rate(t).abs() + w.magnitude(t) * w.steepness * w.alpha.rate(t).abs() / 4.0 + 1e-300
}

/// The issue-11 case: steepness 4000 1/m on L0 = 0.2 m, where the old caches gave u = 0 or
/// 0.5 against the law's 0.5 or 0, sampled on the ROM's and the full rod's kinds of node sets.
#[test]
fn node_sampler_is_the_law_for_the_steep_case_of_the_issue() {
    use drag_muscle::{ActivationLaw, NodeActivation};
    let w =
        StiffeningWave::new(affine(0.0, 0.16), Schedule::Constant { value: 0.5 }, 4000.0).unwrap();
    let s: Vec<f64> = (0..=200).map(|i| 0.2 * i as f64 / 200.0).collect();
    let mut na = NodeActivation::new(ActivationLaw::from(w.clone()), &s);
    assert!(na.reference_points() >= 1);
    for t in [0.0, 0.1, 0.5, 1.0, 1.25, 3.0] {
        let (u, du) = na.sample(t);
        for j in 0..s.len() {
            let (lu, ld) = (w.u(s[j], t), w.du_dt(s[j], t));
            assert!(
                (u[j] - lu).abs() <= 1e-14,
                "u at s {} t {t}: {} vs {lu}",
                s[j],
                u[j]
            );
            assert!(
                (du[j] - ld).abs() <= 1e-12 * du_scale(&w, t),
                "du at s {} t {t}: {} vs {ld}",
                s[j],
                du[j]
            );
        }
    }
    // Far behind the front the law gives beta, far ahead 0: the sampler too.
    let (u, _) = na.sample(1.0); // alpha = 0.16
    assert_eq!(u[0], 0.5);
    assert!(u[200] < 1e-60, "{}", u[200]);
}

proptest! {
    /// The node sampler against the pointwise law for steepness up to 1e5 1/m (and the limit
    /// 1e6), fronts anywhere from before the base to beyond the tip, rising and falling
    /// magnitudes, on permuted node sets with repeated nodes (as the ROM's padded layout has).
    #[test]
    fn node_sampler_matches_the_pointwise_law(
        log_a in 0.0..6.0f64, a0 in -0.3..0.5f64, v in -0.3..0.3f64,
        b0 in 0.0..=1.0f64, b1 in -0.5..0.5f64, t in 0.0..2.0f64, len in 0.05..2.0f64,
        seed in 0u64..1000,
    ) {
        use drag_muscle::{ActivationLaw, NodeActivation};
        let steep = 10f64.powf(log_a);
        let w = StiffeningWave::new(affine(a0, v), affine(b0, b1), steep).unwrap();
        let mut s: Vec<f64> = (0..97).map(|i| len * ((i * 37 + seed as usize) % 97) as f64 / 96.0).collect();
        s.extend([0.0, 0.0, len]);
        let mut na = NodeActivation::new(ActivationLaw::from(w.clone()), &s);
        let (u, du) = na.sample(t);
        for j in 0..s.len() {
            let (lu, ld) = (w.u(s[j], t), w.du_dt(s[j], t));
            prop_assert!((u[j] - lu).abs() <= 1e-13, "u {} vs {} at s {}", u[j], lu, s[j]);
            prop_assert!((du[j] - ld).abs() <= 1e-11 * du_scale(&w, t), "du {} vs {} at s {}", du[j], ld, s[j]);
            prop_assert!(u[j].is_finite() && du[j].is_finite());
        }
    }

    /// The bell schedule: f(0) = start, its rate is the derivative of its value (central
    /// difference), and f(inf) - f(0) is the bell's area peak_rate width sqrt(2 pi) times the
    /// part of the Gaussian after t = 0.
    #[test]
    fn bell_schedule_value_and_rate_agree(
        start in -0.1..0.1f64, peak in 0.0..1.0f64, tp in 0.0..1.0f64, width in 0.02..0.5f64,
        t in 0.0..2.0f64,
    ) {
        let b = Schedule::Bell { start, peak_rate: peak, peak_time: tp, width };
        b.validate("alpha").unwrap();
        prop_assert!((b.eval(0.0) - start).abs() <= 1e-15);
        let h = 1e-6;
        let fd = (b.eval(t + h) - b.eval(t - h)) / (2.0 * h);
        prop_assert!((fd - b.rate(t)).abs() <= 1e-7 * (peak + 1.0), "{fd} vs {}", b.rate(t));
        // f(t) - f(0) is the integral of the rate (composite Gauss-Legendre, 64 x 10 nodes).
        let quad = rod_core::quadrature::CompositeGauss::new(0.0, t.max(1e-9), 64, 10).unwrap();
        let area = quad.integrate(|x| b.rate(x));
        prop_assert!((b.eval(t) - start - area).abs() <= 1e-12 * (peak + 1.0), "{} vs {area}", b.eval(t) - start);
    }
}

/// A table schedule's knots are the wave's breakpoints; a bell width must be > 0.
#[test]
fn breakpoints_and_bell_validation() {
    let w = StiffeningWave::new(
        table(&[0.0, 0.5, 1.0], &[0.0, 0.1, 0.15]),
        table(&[0.25, 0.5], &[0.2, 0.8]),
        200.0,
    )
    .unwrap();
    assert_eq!(w.breakpoints(), vec![0.0, 0.25, 0.5, 1.0]);
    assert!(StiffeningWave::paper_bend_propagation(0.2)
        .breakpoints()
        .is_empty());
    let bad = Schedule::Bell {
        start: 0.0,
        peak_rate: 0.2,
        peak_time: 0.5,
        width: 0.0,
    };
    assert!(bad.validate("alpha").is_err());
    let e = Schedule::Bell {
        start: f64::NAN,
        peak_rate: 0.2,
        peak_time: 0.5,
        width: 0.1,
    }
    .validate("alpha")
    .unwrap_err()
    .to_string();
    assert!(e.contains("alpha"), "{e}");
}

/// A custom law through ActivationLaw and NodeActivation is evaluated pointwise.
#[test]
fn custom_law_through_the_node_sampler() {
    use drag_muscle::{ActivationLaw, NodeActivation};
    struct TwoFronts;
    impl Activation for TwoFronts {
        fn u(&self, s: f64, t: f64) -> f64 {
            0.5 * (StiffeningWave::switch(200.0 * (s - 0.1 * t))
                + StiffeningWave::switch(200.0 * (s - 0.05 - 0.1 * t)))
        }
        fn du_dt(&self, s: f64, _t: f64) -> f64 {
            let _ = s;
            0.0
        }
        fn breakpoints(&self) -> Vec<f64> {
            vec![0.5]
        }
    }
    let law = ActivationLaw::custom(TwoFronts);
    assert_eq!(law.breakpoints(), vec![0.5]);
    let s = [0.0, 0.03, 0.1, 0.2];
    let mut na = NodeActivation::new(law.clone(), &s);
    assert_eq!(na.reference_points(), 0);
    let (u, _) = na.sample(0.7);
    for j in 0..s.len() {
        assert_eq!(u[j], TwoFronts.u(s[j], 0.7));
    }
    let none = NodeActivation::new(ActivationLaw::None, &s)
        .sample(1.0)
        .0
        .to_vec();
    assert_eq!(none, vec![0.0; 4]);
}
