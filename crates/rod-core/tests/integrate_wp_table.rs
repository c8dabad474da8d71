//! Prints the work-precision table of docs/numerics.md (error against the closed form and
//! rhs evaluations of every first-order method on the `oscillator` and `pendulum` suites of
//! `bendprop work-precision`, ten periods, samples at each period):
//!
//! `cargo test -p rod-core --test integrate_wp_table -- --nocapture`
//!
//! Errors and evaluation counts are deterministic (wall times are not printed); the test
//! asserts only that the suites ran and that, at equal tolerance, dop853 needs fewer rhs
//! evaluations than dopri5 at the tight end.

// The settings are the suite's own constants: exact comparisons pick them.
#![allow(clippy::float_cmp)]

use rod_core::integrate::test_models::{HarmonicOscillator, Pendulum};
use rod_core::integrate::work_precision::{test_model_suite, Options, Suite};

fn suites() -> [Suite; 2] {
    let o = Options {
        repeats: 1,
        ..Options::default()
    };
    [
        test_model_suite(
            HarmonicOscillator::new(std::f64::consts::TAU, 1.0, 0.0).unwrap(),
            10,
            &o,
        )
        .unwrap(),
        test_model_suite(Pendulum::new(2.0, 1.2, 0.5).unwrap(), 10, &o).unwrap(),
    ]
}

#[test]
fn print_the_work_precision_table() {
    let [osc, pend] = suites();
    println!("| stepper | setting | oscillator error | rhs evals | pendulum error | rhs evals |");
    println!("|---|---|---|---|---|---|");
    for (a, b) in osc.rows.iter().zip(&pend.rows) {
        if a.stepper == "position-verlet" || a.stepper == "pefrl" {
            continue;
        }
        let shown = match a.stepper.as_str() {
            "rk4" => true,
            "bs3" => [1e-4, 1e-6, 1e-8].contains(&a.setting),
            _ => [1e-4, 1e-7, 1e-10].contains(&a.setting),
        };
        if !shown {
            continue;
        }
        let setting = if a.stepper == "rk4" {
            // Ten periods of n steps each.
            format!("dt = T/{}", a.steps / 10)
        } else {
            format!("rtol {:.0e}", a.setting)
        };
        println!(
            "| {} | {} | {:.1e} | {} | {:.1e} | {} |",
            a.stepper, setting, a.error, a.rhs_evals, b.error, b.rhs_evals
        );
    }
    println!(
        "reference: {:?}",
        osc.reference.passed && pend.reference.passed
    );
    let evals = |s: &Suite, id: &str| {
        s.rows
            .iter()
            .filter(|r| r.stepper == id && r.setting == 1e-10)
            .map(|r| r.rhs_evals)
            .next()
            .unwrap()
    };
    for s in [&osc, &pend] {
        assert!(evals(s, "dop853") < evals(s, "dopri5"));
    }
}
