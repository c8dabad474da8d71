//! Algebraic checks of the Dormand-Prince 5(4) coefficients (a flipped sign or a wrong digit
//! in any of A, B, C, E, D breaks one of these identities): the row-sum condition, the 17
//! order conditions of order 5 for b, the 8 of order 4 for the embedded b_hat = b - e (and
//! that b_hat is not fifth order), FSAL, and the order-4 conditions of the continuous
//! extension b_i(theta) at several theta.

use rod_core::integrate::dopri5::{A, B, C, D, E};

const TOL: f64 = 1e-14;

fn dot(b: &[f64; 7], v: &[f64; 7]) -> f64 {
    (0..7).map(|i| b[i] * v[i]).sum()
}

/// (A v)_i = sum_j a_ij v_j.
fn av(v: &[f64; 7]) -> [f64; 7] {
    std::array::from_fn(|i| (0..6).map(|j| A[i][j] * v[j]).sum())
}

fn mul(u: &[f64; 7], v: &[f64; 7]) -> [f64; 7] {
    std::array::from_fn(|i| u[i] * v[i])
}

fn pw(k: i32) -> [f64; 7] {
    std::array::from_fn(|i| C[i].powi(k))
}

/// The order conditions up to order `p` (<= 5) as (sum, 1/gamma) pairs for weights `b`,
/// scaled by theta^order for the continuous extension (theta = 1: the classical ones).
fn conditions(b: &[f64; 7], p: usize, theta: f64) -> Vec<(f64, f64, &'static str)> {
    let one = [1.0; 7];
    let c = pw(1);
    let ac = av(&c);
    let ac2 = av(&pw(2));
    let aac = av(&ac);
    let mut v = vec![
        (dot(b, &one), theta, "b.1 = 1"),
        (dot(b, &c), theta.powi(2) / 2.0, "b.c = 1/2"),
    ];
    if p >= 3 {
        v.push((dot(b, &pw(2)), theta.powi(3) / 3.0, "b.c^2 = 1/3"));
        v.push((dot(b, &ac), theta.powi(3) / 6.0, "b.Ac = 1/6"));
    }
    if p >= 4 {
        let t4 = theta.powi(4);
        v.push((dot(b, &pw(3)), t4 / 4.0, "b.c^3 = 1/4"));
        v.push((dot(b, &mul(&c, &ac)), t4 / 8.0, "b.(c Ac) = 1/8"));
        v.push((dot(b, &ac2), t4 / 12.0, "b.Ac^2 = 1/12"));
        v.push((dot(b, &aac), t4 / 24.0, "b.AAc = 1/24"));
    }
    if p >= 5 {
        let t5 = theta.powi(5);
        v.push((dot(b, &pw(4)), t5 / 5.0, "b.c^4 = 1/5"));
        v.push((dot(b, &mul(&pw(2), &ac)), t5 / 10.0, "b.(c^2 Ac) = 1/10"));
        v.push((dot(b, &mul(&c, &ac2)), t5 / 15.0, "b.(c Ac^2) = 1/15"));
        v.push((dot(b, &mul(&c, &aac)), t5 / 30.0, "b.(c AAc) = 1/30"));
        v.push((dot(b, &mul(&ac, &ac)), t5 / 20.0, "b.(Ac)^2 = 1/20"));
        v.push((dot(b, &av(&pw(3))), t5 / 20.0, "b.Ac^3 = 1/20"));
        v.push((dot(b, &av(&mul(&c, &ac))), t5 / 40.0, "b.A(c Ac) = 1/40"));
        v.push((dot(b, &av(&ac2)), t5 / 60.0, "b.AAc^2 = 1/60"));
        v.push((dot(b, &av(&aac)), t5 / 120.0, "b.AAAc = 1/120"));
    }
    v
}

#[test]
fn rows_sum_to_the_nodes_and_fsal_holds() {
    for i in 0..7 {
        let s: f64 = A[i].iter().sum();
        assert!((s - C[i]).abs() < TOL, "row {i}: {s} vs c = {}", C[i]);
    }
    for j in 0..6 {
        assert!((A[6][j] - B[j]).abs() < TOL, "FSAL: a_7{j} != b_{j}");
    }
    assert!(B[6].abs() < TOL);
}

#[test]
fn fifth_order_weights_satisfy_all_17_conditions() {
    let conds = conditions(&B, 5, 1.0);
    assert_eq!(conds.len(), 17);
    for (lhs, rhs, name) in conds {
        assert!((lhs - rhs).abs() < TOL, "{name}: {lhs} vs {rhs}");
    }
}

#[test]
fn embedded_weights_are_fourth_but_not_fifth_order() {
    let bhat: [f64; 7] = std::array::from_fn(|i| B[i] - E[i]);
    for (lhs, rhs, name) in conditions(&bhat, 4, 1.0) {
        assert!((lhs - rhs).abs() < TOL, "b_hat {name}: {lhs} vs {rhs}");
    }
    let worst = conditions(&bhat, 5, 1.0)
        .into_iter()
        .map(|(l, r, _)| (l - r).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-5, "b_hat should not be fifth order: {worst}");
    // The error weights sum to zero (both solutions are consistent).
    assert!(E.iter().sum::<f64>().abs() < TOL);
}

/// Weights b_i(theta) of the continuous extension, read off the implemented dense formula
/// y(theta) = y + theta r2 + theta (1-theta) r3 + theta^2 (1-theta) r4 + theta^2 (1-theta)^2 r5,
/// r2 = h b.k, r3 = h k1 - r2, r4 = 2 r2 - h k1 - h k7, r5 = h d.k.
fn dense_weights(theta: f64) -> [f64; 7] {
    let (t, s) = (theta, 1.0 - theta);
    std::array::from_fn(|i| {
        let d1 = if i == 0 { 1.0 } else { 0.0 };
        let d7 = if i == 6 { 1.0 } else { 0.0 };
        t * B[i] + t * s * (d1 - B[i]) + t * t * s * (2.0 * B[i] - d1 - d7) + t * t * s * s * D[i]
    })
}

#[test]
fn continuous_extension_is_fourth_order_for_every_theta() {
    for theta in [0.1, 0.3, 0.5, 0.77, 0.95] {
        for (lhs, rhs, name) in conditions(&dense_weights(theta), 4, theta) {
            assert!(
                (lhs - rhs).abs() < TOL,
                "theta {theta} {name}: {lhs} vs {rhs}"
            );
        }
    }
    // And it interpolates the step ends.
    let w1 = dense_weights(1.0);
    for i in 0..7 {
        assert!((w1[i] - B[i]).abs() < TOL);
    }
}
