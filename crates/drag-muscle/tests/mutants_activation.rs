//! Tests written against cargo-mutants survivors (issue 13, "Test strength"): a table schedule
//! whose first knot is not at t = 0 (interpolation weight and segment slope), the knots
//! themselves (which segment's slope a knot belongs to, the end knots), and the two branches of
//! the switching profile f(x) = 1 / (1 + exp(x)) in the far tails where only the
//! overflow-free branch is accurate.

// Exact comparisons are intended where a value is an input or exactly representable.
#![allow(clippy::float_cmp)]

use drag_muscle::{Activation, Schedule, StiffeningWave};

fn table(t: &[f64], v: &[f64]) -> Schedule {
    Schedule::Table {
        t: t.to_vec(),
        value: v.to_vec(),
    }
}

/// Knots at t = 1, 3, 4 (values 2, 6, 5): every value and slope below follows from the
/// piecewise-linear formula by hand, with exactly representable numbers.
fn shifted() -> Schedule {
    table(&[1.0, 3.0, 4.0], &[2.0, 6.0, 5.0])
}

/// f(t) = v_{i-1} + (t - t_{i-1}) / (t_i - t_{i-1}) (v_i - v_{i-1}) inside, constant outside.
#[test]
fn table_with_first_knot_after_zero_interpolates() {
    let s = shifted();
    // Before and at the first knot: the first value.
    assert_eq!(s.eval(0.0), 2.0);
    assert_eq!(s.eval(1.0), 2.0);
    // First segment [1, 3], slope 2: f(2) = 2 + (1 / 2) 4 = 4, f(1.5) = 3.
    assert_eq!(s.eval(2.0), 4.0);
    assert_eq!(s.eval(1.5), 3.0);
    // Second segment [3, 4], slope -1: f(3.5) = 5.5.
    assert_eq!(s.eval(3.5), 5.5);
    // Interior knot and last knot, then constant.
    assert_eq!(s.eval(3.0), 6.0);
    assert_eq!(s.eval(4.0), 5.0);
    assert_eq!(s.eval(10.0), 5.0);
}

/// The rate is the slope of the segment [t_{i-1}, t_i) containing t (right-continuous at the
/// knots), 0 before the first knot and from the last knot on.
#[test]
fn table_rate_with_first_knot_after_zero() {
    let s = shifted();
    assert_eq!(s.rate(0.5), 0.0);
    // At the first knot the rate is already the first segment's (t is in [t_0, t_1)).
    assert_eq!(s.rate(1.0), 2.0);
    assert_eq!(s.rate(2.0), 2.0);
    // At an interior knot: the segment to its right.
    assert_eq!(s.rate(3.0), -1.0);
    assert_eq!(s.rate(3.5), -1.0);
    // From the last knot on: constant extrapolation, rate 0.
    assert_eq!(s.rate(4.0), 0.0);
    assert_eq!(s.rate(7.0), 0.0);
}

/// A two-knot table is one segment: the rate is its slope inside, not 0.
#[test]
fn two_knot_table_has_a_rate() {
    let s = table(&[0.5, 2.5], &[1.0, 0.0]);
    assert_eq!(s.rate(1.0), -0.5);
    assert_eq!(s.eval(1.5), 0.5);
    // One knot: a constant, rate 0 everywhere.
    let c = table(&[2.0], &[0.25]);
    assert_eq!(c.eval(0.0), 0.25);
    assert_eq!(c.eval(5.0), 0.25);
    assert_eq!(c.rate(2.0), 0.0);
}

/// The value at the last knot is the stored value to the bit, also where the interpolation
/// formula at w = 1 would round (0.2 + 1 (0.9 - 0.2) != 0.9 in f64).
#[test]
fn table_hits_its_last_knot_exactly() {
    let s = table(&[0.0, 1.0], &[0.2, 0.9]);
    assert_ne!(0.2 + (0.9 - 0.2), 0.9, "the premise of this test");
    assert_eq!(s.eval(1.0), 0.9);
}

/// Interpolation is continuous across every knot: the value just left of a knot tends to the
/// knot value with the left segment's slope (checks the weight against a one-sided difference).
#[test]
fn table_value_matches_its_rate() {
    let s = table(&[0.25, 1.0, 2.0, 2.5], &[0.0, 0.6, 0.1, 0.4]);
    let h = 1e-7;
    for &t in &[0.3, 0.7, 1.2, 1.9, 2.1, 2.4] {
        let fd = (s.eval(t + h) - s.eval(t - h)) / (2.0 * h);
        assert!(
            (fd - s.rate(t)).abs() < 1e-6,
            "t = {t}: {fd} vs {}",
            s.rate(t)
        );
    }
}

/// The knots of a table are the breakpoints of a wave built from it; smooth kinds have none.
#[test]
fn table_knots_are_breakpoints() {
    assert_eq!(shifted().kinks(), vec![1.0, 3.0, 4.0]);
    assert!(Schedule::Constant { value: 1.0 }.kinks().is_empty());
    let w = StiffeningWave {
        alpha: table(&[0.5, 1.5], &[0.0, 0.2]),
        beta: table(&[0.0, 1.5, 3.0], &[0.0, 0.5, 0.5]),
        steepness: 200.0,
    };
    assert_eq!(w.breakpoints(), vec![0.0, 0.5, 1.5, 3.0]);
}

/// A wave with a shifted alpha table: u follows the interpolated front, and du/dt uses the
/// table's slope (a alpha' f (1 - f) at the front).
#[test]
fn wave_over_shifted_table() {
    // alpha: 0 m until t = 1 s, then 0.05 m/s up to 0.1 m at t = 3 s.
    let w = StiffeningWave {
        alpha: table(&[1.0, 3.0], &[0.0, 0.1]),
        beta: Schedule::Constant { value: 1.0 },
        steepness: 200.0,
    };
    // At t = 2 s the front is at 0.05 m: u = 1/2 there.
    assert_eq!(w.u(0.05, 2.0), 0.5);
    // du/dt at the front = beta a alpha' f (1 - f) = 200 * 0.05 / 4.
    assert!((w.du_dt(0.05, 2.0) - 2.5).abs() < 1e-12);
}

/// Far right tail: f(x) = e^{-x} / (1 + e^{-x}) equals e^{-x} to the last bit once e^{-x} <
/// 2^-53, down to the subnormal range (x = 740: 1/(1 + e^x) would give 0 there).
#[test]
fn switch_right_tail_is_exp_minus_x() {
    for x in [40.0, 100.0, 300.0, 700.0, 720.0, 740.0] {
        let f = StiffeningWave::switch(x);
        assert_eq!(f, (-x).exp(), "x = {x}");
        assert!(f > 0.0, "x = {x}");
    }
    assert_eq!(StiffeningWave::switch(746.0), 0.0);
}

/// Far left tail: f(x) = 1 / (1 + e^x) -> 1 without inf/inf (x = -800, -1e300).
#[test]
fn switch_left_tail_is_one() {
    for x in [-40.0, -710.0, -800.0, -1e300] {
        assert_eq!(StiffeningWave::switch(x), 1.0, "x = {x}");
    }
    assert_eq!(StiffeningWave::switch(0.0), 0.5);
    // Symmetry f(x) + f(-x) = 1 where both are representable.
    for x in [0.1, 1.0, 5.0, 20.0] {
        let sum = StiffeningWave::switch(x) + StiffeningWave::switch(-x);
        assert!((sum - 1.0).abs() <= 2.0 * f64::EPSILON, "x = {x}");
    }
}
