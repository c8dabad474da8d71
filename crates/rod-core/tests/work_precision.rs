//! Work-precision harness: the measured order of every fixed-step scheme from the suite's own
//! data (slope of log error vs log dt) is within 0.2 of its theoretical order on the test
//! models; every adaptive method's error decreases as the tolerance decreases; the reference
//! check passes; exact cost accounting; failures become rows with error +inf; bad input is
//! refused.

// Exact comparisons are intended: CSV round trips bit for bit, medians are picked values.
#![allow(clippy::float_cmp, clippy::single_range_in_vec_init)]

use proptest::prelude::*;
use rod_core::integrate::test_models::{BlowUp, HarmonicOscillator, Pendulum};
use rod_core::integrate::work_precision::{
    fitted_order, max_abs_error, normalised_max_error, run_suite, test_model_suite, Method, Ode,
    OdeProblem, Options, Problem, Reference, Split, Suite, TestProblem, WorkPrecisionError,
    BS3_RTOLS, CSV_HEADER, DOP853_RTOLS, DOPRI5_RTOLS, PEFRL_STEPS_PER_PERIOD, RADAU5_RTOLS,
    RK4_STEPS_PER_PERIOD, TSIT5_RTOLS, VERLET_STEPS_PER_PERIOD,
};
use rod_core::integrate::{OdeSystem, PEFRL, POSITION_VERLET};

fn opts() -> Options {
    Options {
        repeats: 1,
        ..Options::default()
    }
}

fn oscillator() -> Suite {
    let osc = HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0).unwrap();
    test_model_suite(osc, 10, &opts()).unwrap()
}

fn pendulum() -> Suite {
    let p = Pendulum::new(2.0, 1.2, 0.5).unwrap();
    test_model_suite(p, 10, &opts()).unwrap()
}

fn check_orders(suite: &Suite) {
    for (id, p) in [("position-verlet", 2.0), ("pefrl", 4.0), ("rk4", 4.0)] {
        let pts = suite.points(id);
        assert!(
            pts.len() >= 4,
            "{}: {id} has {} points",
            suite.model,
            pts.len()
        );
        let order = fitted_order(&pts).unwrap();
        println!("{} {id}: fitted order {order:.3}", suite.model);
        assert!(
            (order - p).abs() < 0.2,
            "{} {id}: order {order} vs {p}",
            suite.model
        );
    }
}

fn check_adaptive(suite: &Suite) {
    for (id, n) in [
        ("dopri5", DOPRI5_RTOLS.len()),
        ("dop853", DOP853_RTOLS.len()),
        ("tsit5", TSIT5_RTOLS.len()),
        ("bs3", BS3_RTOLS.len()),
        ("radau5", RADAU5_RTOLS.len()),
    ] {
        check_adaptive_one(suite, id, n);
    }
}

fn check_adaptive_one(suite: &Suite, id: &str, n: usize) {
    let pts = suite.points(id);
    assert_eq!(pts.len(), n);
    for w in pts.windows(2) {
        assert!(w[1].0 < w[0].0, "tolerances listed from loose to tight");
        assert!(
            w[1].1 < w[0].1,
            "{}: {id} error {:e} at rtol {:e} not below {:e} at rtol {:e}",
            suite.model,
            w[1].1,
            w[1].0,
            w[0].1,
            w[0].0
        );
    }
    // Tolerance proportionality, loosely: many orders of tolerance give many orders of error.
    assert!(pts[0].1 / pts[pts.len() - 1].1 > 1e4, "{id}: {pts:?}");
}

fn check_reference(suite: &Suite) {
    let r = &suite.reference;
    println!("{} reference: {r:?}", suite.model);
    assert!(r.exact, "test models are measured against the closed form");
    assert!(r.passed, "{r:?}");
    assert!(r.ratio <= r.threshold);
    assert!(r.fine_vs_finer <= 0.1 * r.smallest_error);
    assert!(r.finer_vs_exact.unwrap() <= 0.1 * r.smallest_error);
    let smallest = suite
        .rows
        .iter()
        .map(|m| m.error)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(r.smallest_error, smallest);
}

fn check_costs(suite: &Suite) {
    assert_eq!(
        suite.rows.len(),
        VERLET_STEPS_PER_PERIOD.len()
            + PEFRL_STEPS_PER_PERIOD.len()
            + RK4_STEPS_PER_PERIOD.len()
            + DOPRI5_RTOLS.len()
            + DOP853_RTOLS.len()
            + TSIT5_RTOLS.len()
            + BS3_RTOLS.len()
            + RADAU5_RTOLS.len()
    );
    for m in &suite.rows {
        assert!(m.failure.is_none(), "{m:?}");
        assert!(m.error.is_finite() && m.error > 0.0, "{m:?}");
        assert!(m.wall_seconds >= 0.0 && m.wall_samples.len() == 1);
        match m.stepper.as_str() {
            // Ten periods of n steps each.
            "position-verlet" => {
                let n = VERLET_STEPS_PER_PERIOD
                    .iter()
                    .find(|n| (suite_period(suite) / **n - m.setting).abs() < 1e-12)
                    .unwrap();
                assert_eq!(m.steps, 10 * *n as usize);
                assert_eq!(m.rhs_evals, m.steps);
            }
            "pefrl" => assert_eq!(m.rhs_evals, 4 * m.steps),
            // One integration: 4 rhs per step plus the final derivative.
            "rk4" => {
                let n = (10.0 * suite_period(suite) / m.setting).round() as usize;
                assert_eq!(m.steps, n);
                assert_eq!(m.rhs_evals, 4 * m.steps + 1);
            }
            // At least 6 per accepted step, plus the first and the initial-step guess.
            "dopri5" | "tsit5" => assert!(m.rhs_evals >= 6 * m.steps + 2),
            // 12 per accepted step, 3 more for each step with a sample in it.
            "dop853" => assert!(m.rhs_evals >= 12 * m.steps + 2),
            "bs3" => assert!(m.rhs_evals >= 3 * m.steps + 2),
            // At least one Newton iteration (3 stages) and the step-end derivative per step,
            // plus the first derivative, the initial-step guess and a differenced Jacobian.
            "radau5" => assert!(m.rhs_evals >= 4 * m.steps + 4),
            other => panic!("unexpected stepper {other}"),
        }
    }
}

/// The period, recovered from the coarsest position-Verlet row (dt = T / 50).
fn suite_period(suite: &Suite) -> f64 {
    suite.points("position-verlet")[0].0 * VERLET_STEPS_PER_PERIOD[0]
}

#[test]
fn oscillator_orders_adaptive_reference_costs() {
    let s = oscillator();
    assert_eq!(s.model, "oscillator");
    check_orders(&s);
    check_adaptive(&s);
    check_reference(&s);
    check_costs(&s);
}

#[test]
fn pendulum_orders_adaptive_reference_costs() {
    let s = pendulum();
    assert_eq!(s.model, "pendulum");
    check_orders(&s);
    check_adaptive(&s);
    check_reference(&s);
    check_costs(&s);
}

#[test]
fn csv_has_the_exact_header_and_one_parsable_line_per_row() {
    let s = oscillator();
    let csv = s.to_csv();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CSV_HEADER);
    assert_eq!(
        CSV_HEADER,
        "model,stepper,setting,error,rhs_evals,steps,wall_seconds"
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), s.rows.len());
    for (line, m) in rows.iter().zip(&s.rows) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 7, "{line}");
        assert_eq!(f[0], "oscillator");
        assert_eq!(f[1], m.stepper);
        // Round trip of the numbers, bit for bit.
        assert_eq!(f[2].parse::<f64>().unwrap(), m.setting);
        assert_eq!(f[3].parse::<f64>().unwrap(), m.error);
        assert_eq!(f[4].parse::<usize>().unwrap(), m.rhs_evals);
        assert_eq!(f[5].parse::<usize>().unwrap(), m.steps);
        assert_eq!(f[6].parse::<f64>().unwrap(), m.wall_seconds);
    }
}

#[test]
fn median_of_repeats_is_reported() {
    let osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    let problem = TestProblem::new(osc, 1.0, 2).unwrap();
    let methods: Vec<Box<dyn Method<TestProblem<HarmonicOscillator>>>> =
        vec![Box::new(Split::new(POSITION_VERLET, 0.01).unwrap())];
    let reference = Reference::new(
        Split::new(PEFRL, 1e-3).unwrap(),
        Split::new(PEFRL, 5e-4).unwrap(),
    );
    let s = run_suite(
        &problem,
        &methods,
        &reference,
        &Options {
            repeats: 5,
            ..Options::default()
        },
    )
    .unwrap();
    let m = &s.rows[0];
    assert_eq!(m.wall_samples.len(), 5);
    let mut w = m.wall_samples.clone();
    w.sort_by(f64::total_cmp);
    assert_eq!(m.wall_seconds, w[2]);
}

/// y' = y^2 from y0 = 1 blows up at t = 1: a problem whose runs past t = 1 fail.
struct Blow {
    interval: f64,
    samples: usize,
}

impl Problem for Blow {
    fn name(&self) -> String {
        "blow-up".into()
    }
    fn sample_interval(&self) -> f64 {
        self.interval
    }
    fn n_samples(&self) -> usize {
        self.samples
    }
    fn width(&self) -> usize {
        1
    }
    fn exact(&self) -> Option<Vec<f64>> {
        Some(
            (1..=self.samples)
                .map(|k| BlowUp::exact(1.0, self.sample_time(k)))
                .collect(),
        )
    }
}

impl OdeProblem for Blow {
    type System = BlowUp;
    fn build_ode(&self) -> Result<(BlowUp, Vec<f64>), WorkPrecisionError> {
        Ok((BlowUp, vec![1.0]))
    }
    fn observe_ode(&self, _t: f64, y: &[f64], out: &mut Vec<f64>) {
        out.push(y[0]);
    }
}

#[test]
fn a_failed_run_is_a_row_with_infinite_error_and_a_reason() {
    let p = Blow {
        interval: 0.1,
        samples: 5,
    };
    assert_eq!(BlowUp.dim(), 1);
    // Before the blow-up (t <= 0.5): rk4 converges against the closed form.
    let methods: Vec<Box<dyn Method<Blow>>> = vec![
        Box::new(Ode::rk4(0.05).unwrap()),
        Box::new(Ode::rk4(0.025).unwrap()),
    ];
    let reference = Reference::new(
        Ode::dopri5(1e-12, 1e-15).unwrap(),
        Ode::dopri5(1e-13, 1e-16).unwrap(),
    );
    let ok = run_suite(&p, &methods, &reference, &opts()).unwrap();
    assert!(ok.rows.iter().all(|m| m.failure.is_none()));
    assert!(ok.reference.passed, "{:?}", ok.reference);
    assert!(ok.rows[1].error < ok.rows[0].error);

    // Past the blow-up every run fails; the reference too, which is an error.
    let past = Blow {
        interval: 0.5,
        samples: 3,
    };
    let methods: Vec<Box<dyn Method<Blow>>> = vec![Box::new(Ode::rk4(0.01).unwrap())];
    let reference = Reference::new(
        Ode::dopri5(1e-6, 1e-9).unwrap(),
        Ode::dopri5(1e-7, 1e-10).unwrap(),
    );
    match run_suite(&past, &methods, &reference, &opts()) {
        Err(WorkPrecisionError::Reference { stepper, .. }) => assert_eq!(stepper, "dopri5"),
        other => panic!("expected a reference failure, got {other:?}"),
    }
    // A benchmark run that stops early (here dopri5 with a budget of two steps) is a row
    // with error +inf and its reason, not an error of the suite.
    let before = Blow {
        interval: 0.3,
        samples: 3,
    };
    let methods: Vec<Box<dyn Method<Blow>>> = vec![
        Box::new(Ode::rk4(0.001).unwrap()),
        Box::new(
            Ode::new(
                rod_core::integrate::Dopri5::with_options(rod_core::integrate::Dopri5Options {
                    max_steps: 2,
                    ..Default::default()
                })
                .unwrap(),
                1e-6,
            )
            .unwrap(),
        ),
    ];
    let reference = Reference::new(
        Ode::dopri5(1e-12, 1e-15).unwrap(),
        Ode::dopri5(1e-13, 1e-16).unwrap(),
    );
    let s = run_suite(&before, &methods, &reference, &opts()).unwrap();
    assert!(s.rows[0].failure.is_none());
    let bad = &s.rows[1];
    assert_eq!(bad.error, f64::INFINITY);
    assert!(
        bad.failure.as_deref().unwrap().contains("MaxSteps"),
        "{bad:?}"
    );
    // The failed row does not enter the smallest error.
    assert_eq!(s.reference.smallest_error, s.rows[0].error);
    assert!(s.to_csv().lines().nth(2).unwrap().contains(",inf,"));
}

#[test]
fn bad_input_is_refused() {
    assert!(matches!(
        Split::new(POSITION_VERLET, 0.0),
        Err(WorkPrecisionError::BadSetting { field: "dt", .. })
    ));
    assert!(Split::new(PEFRL, f64::NAN).is_err());
    assert!(Ode::rk4(-1.0).is_err());
    assert!(Ode::dopri5(0.0, 1e-9).is_err());
    assert!(Ode::dopri5(1e-6, -1.0).is_err());
    let osc = HarmonicOscillator::new(1.0, 1.0, 0.0).unwrap();
    assert!(TestProblem::new(osc, 0.0, 1).is_err());
    assert!(TestProblem::new(osc, 1.0, 0).is_err());
    let problem = TestProblem::new(osc, 1.0, 1).unwrap();
    let reference = Reference::new(
        Split::new(PEFRL, 1e-3).unwrap(),
        Split::new(PEFRL, 5e-4).unwrap(),
    );
    let none: Vec<Box<dyn Method<TestProblem<HarmonicOscillator>>>> = Vec::new();
    assert!(matches!(
        run_suite(&problem, &none, &reference, &opts()),
        Err(WorkPrecisionError::BadCount {
            field: "methods",
            ..
        })
    ));
    let one: Vec<Box<dyn Method<TestProblem<HarmonicOscillator>>>> =
        vec![Box::new(Split::new(POSITION_VERLET, 0.1).unwrap())];
    let zero = Options {
        repeats: 0,
        ..Options::default()
    };
    assert!(matches!(
        run_suite(&problem, &one, &reference, &zero),
        Err(WorkPrecisionError::BadCount {
            field: "repeats",
            ..
        })
    ));
}

#[test]
fn error_measures() {
    assert_eq!(max_abs_error(&[1.0, 2.0], &[1.5, 1.0]), 1.0);
    assert_eq!(max_abs_error(&[1.0], &[1.0, 2.0]), f64::INFINITY);
    assert_eq!(max_abs_error(&[f64::NAN], &[1.0]), f64::INFINITY);
    // Two samples x two columns: column 0 scale 4, column 1 scale 0.5.
    let reference = [4.0, 0.5, -2.0, 0.25];
    let approx = [4.4, 0.5, -2.0, 0.2];
    let e = normalised_max_error(&approx, &reference, 2, &[0..1, 1..2]);
    assert!((e - 0.1).abs() < 1e-12, "{e}"); // max(0.4/4, 0.05/0.5)
                                             // One group over both columns: scale 4.
    let e = normalised_max_error(&approx, &reference, 2, &[0..2]);
    assert!((e - 0.1).abs() < 1e-12, "{e}"); // max(0.4, 0.05)/4
    assert_eq!(
        normalised_max_error(&approx, &reference, 2, &[0..3]),
        f64::INFINITY
    );
    assert_eq!(
        normalised_max_error(&approx, &reference[..3], 2, &[0..1]),
        f64::INFINITY
    );
    assert_eq!(fitted_order(&[(1.0, 1.0)]), None);
    assert_eq!(fitted_order(&[(1.0, 1.0), (1.0, 2.0)]), None);
}

proptest! {
    /// A power law e = C h^p is fitted to its exponent, with any number of points >= 2.
    #[test]
    fn fitted_order_recovers_a_power_law(
        c in 1e-6f64..1e6,
        p in 0.5f64..8.0,
        h0 in 1e-6f64..1.0,
        n in 2usize..8,
    ) {
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let h = h0 * 0.5f64.powi(i as i32);
                (h, c * h.powf(p))
            })
            .collect();
        let fit = fitted_order(&pts).unwrap();
        prop_assert!((fit - p).abs() < 1e-9 * p.max(1.0), "fit {} vs {}", fit, p);
    }
}
