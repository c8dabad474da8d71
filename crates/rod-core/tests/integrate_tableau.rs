//! Algebraic checks of the Dormand-Prince 5(4) coefficients (a flipped sign or a wrong digit
//! in any of A, B, C, E, D breaks one of these identities): the row-sum condition, the 17
//! order conditions of order 5 for b, the 8 of order 4 for the embedded b_hat = b - e (and
//! that b_hat is not fifth order), FSAL, and the order-4 conditions of the continuous
//! extension b_i(theta) at several theta.

// Exact comparisons of coefficients copied from one table to another are intended.
#![allow(clippy::float_cmp)]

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

/// Every method of the module against the order conditions of all rooted trees (Butcher):
/// for a tree t with children t_1..t_m, the stage vector is g(t) = prod_k (A g(t_k))
/// (componentwise; g = 1 for the single node), the density gamma(t) = |t| prod_k gamma(t_k),
/// and weights w are of order p when w . g(t) = 1/gamma(t) for every tree with |t| <= p. A
/// continuous extension w(theta) of order q satisfies w(theta) . g(t) = theta^|t| / gamma(t)
/// for |t| <= q. Trees up to order 8: 1, 1, 2, 4, 9, 20, 48, 115 (200 conditions).
mod trees {
    /// A rooted tree: its order and its children (indices into the tree list, non-increasing).
    pub struct Tree {
        pub order: usize,
        pub children: Vec<usize>,
    }

    /// All rooted trees up to order `max`, by increasing order.
    pub fn up_to(max: usize) -> Vec<Tree> {
        let mut list = vec![Tree {
            order: 1,
            children: vec![],
        }];
        for n in 2..=max {
            let known = list.len();
            let mut found = Vec::new();
            let mut cur = Vec::new();
            children(&list, n - 1, known - 1, &mut cur, &mut found);
            list.extend(found.into_iter().map(|c| Tree {
                order: n,
                children: c,
            }));
        }
        list
    }

    fn children(
        list: &[Tree],
        remaining: usize,
        max_index: usize,
        cur: &mut Vec<usize>,
        found: &mut Vec<Vec<usize>>,
    ) {
        if remaining == 0 {
            found.push(cur.clone());
            return;
        }
        for idx in 0..=max_index {
            if list[idx].order <= remaining {
                cur.push(idx);
                children(list, remaining - list[idx].order, idx, cur, found);
                cur.pop();
            }
        }
    }

    /// (g(t), gamma(t)) of every tree, for the coefficient matrix `a` (s x s).
    pub fn stage_vectors(list: &[Tree], a: &[Vec<f64>]) -> Vec<(Vec<f64>, f64, usize)> {
        let s = a.len();
        let mut out: Vec<(Vec<f64>, f64, usize)> = Vec::with_capacity(list.len());
        for t in list {
            let mut g = vec![1.0; s];
            let mut gamma = t.order as f64;
            for &c in &t.children {
                let (gc, gam_c, _) = &out[c];
                for i in 0..s {
                    g[i] *= (0..s).map(|j| a[i][j] * gc[j]).sum::<f64>();
                }
                gamma *= gam_c;
            }
            out.push((g, gamma, t.order));
        }
        out
    }

    /// The largest |w . g(t) - theta^|t|/gamma(t)| over the trees of order <= p.
    pub fn defect(sv: &[(Vec<f64>, f64, usize)], w: &[f64], p: usize, theta: f64) -> f64 {
        sv.iter()
            .filter(|(_, _, o)| *o <= p)
            .map(|(g, gamma, o)| {
                let lhs: f64 = w.iter().zip(g).map(|(w, g)| w * g).sum();
                (lhs - theta.powi(*o as i32) / gamma).abs()
            })
            .fold(0.0, f64::max)
    }

    /// The smallest defect among the trees of order exactly p (nonzero: not of order p).
    pub fn worst_at(sv: &[(Vec<f64>, f64, usize)], w: &[f64], p: usize) -> f64 {
        sv.iter()
            .filter(|(_, _, o)| *o == p)
            .map(|(g, gamma, _)| {
                let lhs: f64 = w.iter().zip(g).map(|(w, g)| w * g).sum();
                (lhs - 1.0 / gamma).abs()
            })
            .fold(0.0, f64::max)
    }
}

fn rows<const S: usize>(a: &[[f64; S]; S]) -> Vec<Vec<f64>> {
    a.iter().map(|r| r.to_vec()).collect()
}

fn check_rows_sum_to_nodes(a: &[Vec<f64>], c: &[f64], tol: f64, name: &str) {
    for (i, r) in a.iter().enumerate() {
        let s: f64 = r.iter().sum();
        assert!(
            (s - c[i]).abs() < tol,
            "{name} row {i}: {s} vs c = {}",
            c[i]
        );
        assert!(
            r[i..].iter().all(|v| *v == 0.0),
            "{name} row {i} not explicit"
        );
    }
}

#[test]
fn tree_counts_are_butchers() {
    let t = trees::up_to(8);
    let counts: Vec<usize> = (1..=8)
        .map(|n| t.iter().filter(|x| x.order == n).count())
        .collect();
    assert_eq!(counts, [1, 1, 2, 4, 9, 20, 48, 115]);
}

#[test]
fn dopri5_tableau_is_the_published_one_and_fifth_order_by_trees() {
    use rod_core::integrate::dopri5::TABLEAU;
    for i in 0..7 {
        for j in 0..6 {
            assert_eq!(TABLEAU.a[i][j].to_bits(), A[i][j].to_bits());
        }
        assert_eq!(TABLEAU.a[i][6], 0.0);
    }
    assert_eq!((TABLEAU.b, TABLEAU.c, TABLEAU.e), (B, C, E));
    let sv = trees::stage_vectors(&trees::up_to(6), &rows(&TABLEAU.a));
    assert!(trees::defect(&sv, &B, 5, 1.0) < TOL);
    assert!(trees::worst_at(&sv, &B, 6) > 1e-6);
}

#[test]
fn tsit5_orders_by_trees() {
    use rod_core::integrate::tsit5::{dense_weights, TABLEAU};
    let a = rows(&TABLEAU.a);
    check_rows_sum_to_nodes(&a, &TABLEAU.c, 1e-14, "tsit5");
    const { assert!(TABLEAU.fsal) };
    for j in 0..6 {
        assert_eq!(TABLEAU.a[6][j], TABLEAU.b[j], "FSAL");
    }
    let sv = trees::stage_vectors(&trees::up_to(6), &a);
    let d = trees::defect(&sv, &TABLEAU.b, 5, 1.0);
    assert!(d < 5e-14, "tsit5 b: order-5 defect {d:e}");
    assert!(trees::worst_at(&sv, &TABLEAU.b, 6) > 1e-6);
    let bhat: Vec<f64> = (0..7).map(|i| TABLEAU.b[i] - TABLEAU.e[i]).collect();
    let d = trees::defect(&sv, &bhat, 4, 1.0);
    assert!(d < 5e-14, "tsit5 b_hat: order-4 defect {d:e}");
    assert!(
        trees::worst_at(&sv, &bhat, 5) > 1e-6,
        "b_hat is not fifth order"
    );
    // The continuous extension: order 4 at every theta, b(0) = 0, b(1) = b.
    for theta in [0.1, 0.3, 0.5, 0.77, 0.95] {
        let d = trees::defect(&sv, &dense_weights(theta), 4, theta);
        assert!(d < 1e-13, "tsit5 dense theta {theta}: defect {d:e}");
    }
    let (w0, w1) = (dense_weights(0.0), dense_weights(1.0));
    for i in 0..7 {
        assert_eq!(w0[i], 0.0);
        assert!((w1[i] - TABLEAU.b[i]).abs() < 1e-14, "b_{i}(1) = {}", w1[i]);
    }
}

#[test]
fn bs3_orders_by_trees() {
    use rod_core::integrate::bs3::TABLEAU;
    let a = rows(&TABLEAU.a);
    check_rows_sum_to_nodes(&a, &TABLEAU.c, 1e-15, "bs3");
    for j in 0..3 {
        assert_eq!(TABLEAU.a[3][j], TABLEAU.b[j], "FSAL");
    }
    let sv = trees::stage_vectors(&trees::up_to(4), &a);
    assert!(trees::defect(&sv, &TABLEAU.b, 3, 1.0) < 1e-15);
    assert!(trees::worst_at(&sv, &TABLEAU.b, 4) > 1e-3);
    let bhat: Vec<f64> = (0..4).map(|i| TABLEAU.b[i] - TABLEAU.e[i]).collect();
    let expected = [7.0 / 24.0, 0.25, 1.0 / 3.0, 0.125];
    for i in 0..4 {
        assert!((bhat[i] - expected[i]).abs() < 1e-16);
    }
    assert!(trees::defect(&sv, &bhat, 2, 1.0) < 1e-15);
    assert!(trees::worst_at(&sv, &bhat, 3) > 1e-3);
    // The cubic Hermite dense output in stage form: b_i(theta) = h01 b_i + theta (1-theta)^2
    // [i = 1] - theta^2 (1-theta) [i = 4], h01 = theta^2 (3 - 2 theta): third order.
    for theta in [0.2, 0.5, 0.8] {
        let h01 = theta * theta * (3.0 - 2.0 * theta);
        let w: Vec<f64> = (0..4)
            .map(|i| {
                h01 * TABLEAU.b[i]
                    + if i == 0 {
                        theta * (1.0 - theta).powi(2)
                    } else {
                        0.0
                    }
                    - if i == 3 {
                        theta * theta * (1.0 - theta)
                    } else {
                        0.0
                    }
            })
            .collect();
        assert!(trees::defect(&sv, &w, 3, theta) < 1e-15, "theta {theta}");
    }
}

#[test]
fn dop853_orders_by_trees() {
    use rod_core::integrate::dop853::{A as A8, B as B8, BHH, C as C8, D as D8, ER, STAGES};
    let a = rows(&A8);
    check_rows_sum_to_nodes(&a, &C8, 1e-14, "dop853");
    // Row 13 is f(t + h, y_new): a_13 = b, c_13 = 1.
    assert_eq!(A8[12], B8);
    let sv = trees::stage_vectors(&trees::up_to(8), &a);
    let d = trees::defect(&sv, &B8, 8, 1.0);
    assert!(d < 1e-13, "dop853 b: order-8 defect {d:e} (200 conditions)");
    // The fifth-order estimate: er is orthogonal to every tree up to order 5 (so b - er is a
    // fifth-order solution) and not to all of order 6.
    let zero: Vec<(Vec<f64>, f64, usize)> = sv
        .iter()
        .map(|(g, _, o)| (g.clone(), f64::INFINITY, *o))
        .collect();
    let d = trees::defect(&zero, &ER, 5, 1.0);
    assert!(d < 1e-13, "dop853 er: order-5 defect {d:e}");
    assert!(trees::defect(&zero, &ER, 6, 1.0) > 1e-6);
    // The third-order embedded solution bhh.
    let d = trees::defect(&sv, &BHH, 3, 1.0);
    assert!(d < 1e-14, "dop853 bhh: order-3 defect {d:e}");
    assert!(trees::worst_at(&sv, &BHH, 4) > 1e-6);
    // The continuous extension CONTD8 in stage form (module docs of dop853):
    // b_i(theta) = theta b_i + theta s (d1_i - b_i) + theta^2 s (2 b_i - d1_i - d13_i)
    //            + theta^2 s^2 D0_i + theta^3 s^2 D1_i + theta^3 s^3 D2_i + theta^4 s^3 D3_i,
    // s = 1 - theta: seventh order at every theta.
    for theta in [0.1, 0.3, 0.5, 0.77, 0.95, 1.0] {
        let (t, s) = (theta, 1.0 - theta);
        let w: Vec<f64> = (0..STAGES)
            .map(|i| {
                let d1 = if i == 0 { 1.0 } else { 0.0 };
                let d13 = if i == 12 { 1.0 } else { 0.0 };
                t * B8[i]
                    + t * s * (d1 - B8[i])
                    + t * t * s * (2.0 * B8[i] - d1 - d13)
                    + t * t * s * s * D8[0][i]
                    + t.powi(3) * s * s * D8[1][i]
                    + t.powi(3) * s.powi(3) * D8[2][i]
                    + t.powi(4) * s.powi(3) * D8[3][i]
            })
            .collect();
        let d = trees::defect(&sv, &w, 7, theta);
        assert!(
            d < 1e-12,
            "dop853 dense theta {theta}: order-7 defect {d:e}"
        );
    }
}
