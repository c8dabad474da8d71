//! Unit checks of the points route's private pieces, each against a closed form, the plain
//! reference path or finite differences (written with cargo-mutants: every piece here had a
//! mutant that no test observed).

use super::*;

const L: f64 = 0.2;

/// The Lorentzian used below: k = 1.3, (mu, eps) = (0.12 m, 30 1/m), theta0 = 0.3 rad.
fn bend() -> (Lorentzian, [f64; 2], f64) {
    (Lorentzian { k: 1.3 }, [0.12, 30.0], 0.3)
}

/// The model curve of [`bend`] on `panels` panels.
fn curve(panels: usize) -> ModelCurve<3> {
    let (a, q, th0) = bend();
    let mut c = ModelCurve::<3>::new(L, panels);
    let mut jets = c.jets::<2>();
    c.build(&a, &[q[0], q[1], th0], &mut jets);
    c
}

/// A reference centreline of [`bend`] from the origin at the sorted arc lengths `at`: the
/// plain path on a 3200-interval grid merged with `at`.
fn reference(at: &[f64]) -> Vec<[f64; 2]> {
    let (a, q, th0) = bend();
    let mut grid: Vec<f64> = (0..=3200).map(|i| L * i as f64 / 3200.0).collect();
    grid.extend_from_slice(at);
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let (x, y, _) = integrate_centreline(&|v| th0 + a.angle(v, &q), &grid, [0.0, 0.0]);
    at.iter()
        .map(|s| {
            let i = grid.iter().position(|g| g == s).unwrap();
            [x[i], y[i]]
        })
        .collect()
}

/// The plain centreline of a constant-curvature angle theta0 + c s is the circle arc
/// x = x0 + (sin(theta0 + c s) - sin theta0) / c, y = y0 - (cos(theta0 + c s) - cos theta0) / c,
/// on an uneven grid; theta is the angle at each s.
#[test]
fn plain_centreline_of_a_circle_is_its_closed_form() {
    let (th0, c) = (0.4, 12.0);
    let s = [0.0, 0.013, 0.05, 0.051, 0.11, 0.2];
    let base = [0.02, -0.01];
    let (x, y, th) = integrate_centreline(&|v| th0 + c * v, &s, base);
    assert_eq!(x.len(), s.len());
    for i in 0..s.len() {
        let xe = base[0] + ((th0 + c * s[i]).sin() - th0.sin()) / c;
        let ye = base[1] - ((th0 + c * s[i]).cos() - th0.cos()) / c;
        assert!((x[i] - xe).abs() < 1e-15, "x at {}: {} vs {xe}", s[i], x[i]);
        assert!((y[i] - ye).abs() < 1e-15, "y at {}: {} vs {ye}", s[i], y[i]);
        assert_eq!(th[i], th0 + c * s[i]);
    }
}

/// The batched centreline (eval_nodes_soa, the vectorised sin/cos) against the plain one on
/// the same nodes, over an uneven grid with a base off the origin.
#[test]
fn batched_centreline_matches_the_plain_one() {
    let (a, q, th0) = bend();
    let s: Vec<f64> = (0..=40).map(|i| L * (i as f64 / 40.0).powf(1.3)).collect();
    let base = [0.01, 0.02];
    let (xp, yp, tp) = integrate_centreline(&|v| th0 + a.angle(v, &q), &s, base);
    let (xb, yb, tb) = integrate_centreline_batched(&a, &q, th0, &s, base);
    assert_eq!((xb.len(), yb.len(), tb.len()), (s.len(), s.len(), s.len()));
    assert_eq!((xb[0], yb[0]), (base[0], base[1]));
    for i in 0..s.len() {
        assert!(
            (xb[i] - xp[i]).abs() < 1e-14,
            "x at {}: {} vs {}",
            s[i],
            xb[i],
            xp[i]
        );
        assert!(
            (yb[i] - yp[i]).abs() < 1e-14,
            "y at {}: {} vs {}",
            s[i],
            yb[i],
            yp[i]
        );
        assert!((tb[i] - tp[i]).abs() < 1e-14, "theta at {}", s[i]);
    }
}

/// The model curve's panel ends and `exact` against the reference centreline; the angle and
/// tangent at the panel ends.
#[test]
fn model_curve_ends_and_exact_positions_match_the_reference() {
    let (a, q, th0) = bend();
    let c = curve(16);
    let ends: Vec<f64> = (0..=16).map(|j| L * j as f64 / 16.0).collect();
    let r_ref = reference(&ends);
    for j in 0..=16 {
        assert!((c.r[j][0] - r_ref[j][0]).abs() < 1e-13, "end {j}");
        assert!((c.r[j][1] - r_ref[j][1]).abs() < 1e-13, "end {j}");
        let th = th0 + a.angle(ends[j], &q);
        assert!((c.th[j] - th).abs() < 1e-14);
        assert!((c.tan[j][0] - th.cos()).abs() < 1e-15);
        assert!((c.tan[j][1] - th.sin()).abs() < 1e-15);
    }
    let at = [0.0031, 0.07, 0.1234, 0.1999];
    let r_ref = reference(&at);
    for (s, rr) in at.iter().zip(&r_ref) {
        let (r, _) = c.exact(&a, &q, th0, *s);
        assert!((r[0] - rr[0]).abs() < 1e-13, "exact x at {s}");
        assert!((r[1] - rr[1]).abs() < 1e-13, "exact y at {s}");
    }
    assert_eq!(c.exact(&a, &q, th0, 0.0).0, [0.0, 0.0]);
}

/// `eval` (cubic Hermite on a panel) hits the panel ends and is fourth order: doubling the
/// panels divides its largest error against `exact` by about 16.
#[test]
fn model_curve_hermite_interpolant_is_fourth_order() {
    let (a, q, th0) = bend();
    let err = |panels: usize| {
        let c = curve(panels);
        for j in 0..=panels {
            let (r, _) = c.eval(L * j as f64 / panels as f64);
            assert!((r[0] - c.r[j][0]).abs() < 1e-15 && (r[1] - c.r[j][1]).abs() < 1e-15);
        }
        (0..400)
            .map(|i| {
                let s = L * (i as f64 + 0.37) / 400.0;
                let (r, _) = c.eval(s);
                let (e, _) = c.exact(&a, &q, th0, s);
                (r[0] - e[0]).hypot(r[1] - e[1])
            })
            .fold(0.0, f64::max)
    };
    let (e32, e64) = (err(32), err(64));
    assert!(e64 > 0.0 && e64 < 1e-6, "e64 {e64:e}");
    let ratio = e32 / e64;
    assert!(
        (11.0..23.0).contains(&ratio),
        "e32 {e32:e} e64 {e64:e} ratio {ratio}"
    );
}

/// dr/dp of `exact` and of `eval` against central differences of `exact`'s r over rebuilt
/// curves, for p = (mu, eps, theta0).
#[test]
fn model_curve_parameter_derivatives_match_finite_differences() {
    let (a, q, th0) = bend();
    let p = [q[0], q[1], th0];
    let pos = |p: [f64; 3], s: f64| {
        let mut c = ModelCurve::<3>::new(L, 64);
        let mut jets = c.jets::<2>();
        c.build(&a, &p, &mut jets);
        c.exact(&a, &[p[0], p[1]], p[2], s).0
    };
    let c = curve(64);
    let steps = [1e-6, 1e-4, 1e-6];
    for s in [0.05, 0.131, 0.2] {
        let (_, dr_exact) = c.exact(&a, &q, th0, s);
        let (_, dr_eval) = c.eval(s);
        for i in 0..3 {
            let (mut pp, mut pm) = (p, p);
            pp[i] += steps[i];
            pm[i] -= steps[i];
            let (rp, rm) = (pos(pp, s), pos(pm, s));
            for k in 0..2 {
                let fd = (rp[k] - rm[k]) / (2.0 * steps[i]);
                let scale = fd.abs().max(1e-3);
                assert!(
                    (dr_exact[i][k] - fd).abs() < 1e-7 * scale,
                    "exact dr/dp{i}[{k}] at {s}: {} vs {fd}",
                    dr_exact[i][k]
                );
                assert!(
                    (dr_eval[i][k] - fd).abs() < 1e-4 * scale,
                    "eval dr/dp{i}[{k}] at {s}: {} vs {fd}",
                    dr_eval[i][k]
                );
            }
        }
    }
}

/// A point at signed distance d along the normal at s0 (inside the radius of curvature) has
/// residual d and Jacobian row -n . dr/dp(s0); beyond the tip or behind the base the residual
/// is the whole distance.
#[test]
fn foot_residual_is_the_signed_normal_distance() {
    let (a, q, th0) = bend();
    let c = curve(64);
    // (0.12, 1.5e-2): at the peak, 1.5 cm towards the centre of curvature (radius 2.6 cm),
    // where Newton's derivative 1 - kappa d is far from 1.
    for &(s0, d) in &[
        (0.07, 2e-3),
        (0.07, -1.5e-3),
        (0.15, 5e-4),
        (0.01, -3e-3),
        (0.12, 1.5e-2),
    ] {
        let (r, dr) = c.exact(&a, &q, th0, s0);
        let th = th0 + a.angle(s0, &q);
        let n = [-th.sin(), th.cos()];
        let f = c.foot(&a, &q, th0, [r[0] + d * n[0], r[1] + d * n[1]]);
        assert!((f.res - d).abs() < 1e-10, "s0 {s0} d {d}: res {}", f.res);
        for i in 0..3 {
            // The foot is located on the Hermite interpolant (about 1e-8 m from the exact
            // curve at 64 panels), so s* is that far from s0 and the row ~1e-7 from its value
            // at s0; the residual is evaluated on the exact curve.
            let want = -(dr[i][0] * n[0] + dr[i][1] * n[1]);
            assert!(
                (f.row[i] - want).abs() < 1e-6 * (1.0 + want.abs()),
                "row {i}: {} vs {want}",
                f.row[i]
            );
        }
    }
    // Beyond the tip: 1 cm along the tangent and 2 mm along the normal.
    let (r, dr) = c.exact(&a, &q, th0, L);
    let th = th0 + a.angle(L, &q);
    let (t, n) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
    let d = [1e-2 * t[0] + 2e-3 * n[0], 1e-2 * t[1] + 2e-3 * n[1]];
    let f = c.foot(&a, &q, th0, [r[0] + d[0], r[1] + d[1]]);
    let nd = d[0].hypot(d[1]);
    assert!((f.res - nd).abs() < 1e-12, "tip: res {} vs {nd}", f.res);
    for i in 0..3 {
        let want = -(dr[i][0] * d[0] + dr[i][1] * d[1]) / nd;
        assert!((f.row[i] - want).abs() < 1e-9 * (1.0 + want.abs()));
    }
    // Just beyond the tip (0.1 mm along the tangent) and 1 cm to the side: still the whole
    // distance, not its normal part (a near-normal offset where the end test decides).
    let d = [1e-4 * t[0] + 1e-2 * n[0], 1e-4 * t[1] + 1e-2 * n[1]];
    let f = c.foot(&a, &q, th0, [r[0] + d[0], r[1] + d[1]]);
    let nd = d[0].hypot(d[1]);
    assert!(
        (f.res - nd).abs() < 1e-12,
        "side of the tip: res {} vs {nd}",
        f.res
    );
    // Behind the base (which does not move with p: the row is zero).
    let (t0, n0) = ([th0.cos(), th0.sin()], [-th0.sin(), th0.cos()]);
    let d = [-1e-2 * t0[0] - 1e-3 * n0[0], -1e-2 * t0[1] - 1e-3 * n0[1]];
    let f = c.foot(&a, &q, th0, d);
    assert!(
        (f.res - d[0].hypot(d[1])).abs() < 1e-14,
        "base: res {}",
        f.res
    );
    assert_eq!(f.row, [0.0; 3]);
}

/// The cubic Hermite basis reproduces any cubic from its values and slopes at 0 and 1.
#[test]
fn hermite_basis_reproduces_cubics() {
    let p = |t: f64| 1.0 + 2.0 * t - 3.0 * t * t + 0.5 * t * t * t;
    let dp = |t: f64| 2.0 - 6.0 * t + 1.5 * t * t;
    for t in [0.0, 0.3, 0.77, 1.0] {
        let b = hermite(t);
        let v = b[0] * p(0.0) + b[1] * dp(0.0) + b[2] * p(1.0) + b[3] * dp(1.0);
        assert!((v - p(t)).abs() < 1e-15, "t {t}: {v} vs {}", p(t));
    }
    assert_eq!(hermite(0.0), [1.0, 0.0, 0.0, 0.0]);
    assert_eq!(hermite(1.0), [0.0, 0.0, 1.0, 0.0]);
}

/// Angles generated at a point of the start grid rank that point first, with its theta0 (and
/// k when fitted) recovered by the linear least squares.
#[test]
fn grid_start_ranks_the_generating_point_first() {
    let s: Vec<f64> = (0..15).map(|i| L * (i as f64 + 0.5) / 15.0).collect();
    let (mu, eps, th0) = (0.7 * L, 20.0 / L, 0.25);
    let a = Lorentzian { k: 1.2 };
    let phi: Vec<f64> = s.iter().map(|&v| th0 + a.angle(v, &[mu, eps])).collect();
    let out = grid_start(&a, &|m, e, _| [m, e], false, 1.2, &s, &phi, L);
    assert_eq!(out.len(), 30);
    assert!(out.windows(2).all(|w| w[0].0 <= w[1].0));
    assert!(out[0].0 < 1e-24, "best cost {}", out[0].0);
    assert!(out[1].0 > 1e-6, "second cost {}", out[1].0);
    let [m0, e0, k0, t0] = out[0].1;
    assert_eq!((m0, e0, k0), (mu, eps, 1.2));
    assert!((t0 - th0).abs() < 1e-14);
    // k fitted: phi = theta0 + k Theta(s; mu, eps, 1), k = 1.7.
    let g = LorentzianGain;
    let (mu, eps) = (0.3 * L, 50.0 / L);
    let phi: Vec<f64> = s
        .iter()
        .map(|&v| th0 + g.angle(v, &[mu, eps, 1.7]))
        .collect();
    let out = grid_start(&g, &|m, e, k| [m, e, k], true, 1.0, &s, &phi, L);
    assert!(out[0].0 < 1e-24, "best cost {}", out[0].0);
    let [m0, e0, k0, t0] = out[0].1;
    assert_eq!((m0, e0), (mu, eps));
    assert!(
        (k0 - 1.7).abs() < 1e-12 && (t0 - th0).abs() < 1e-12,
        "k {k0} theta0 {t0}"
    );
    // A non-positive fitted gain is skipped: angles that fall where Theta rises.
    let phi: Vec<f64> = s
        .iter()
        .map(|&v| th0 - g.angle(v, &[mu, eps, 1.7]))
        .collect();
    let out = grid_start(&g, &|m, e, k| [m, e, k], true, 1.0, &s, &phi, L);
    assert!(out.iter().all(|(_, v)| v[2] > 0.0));
    assert!(out.len() < 30);
}

/// pack and unpack are inverse, with the fixed gain restored.
#[test]
fn pack_and_unpack_round_trip() {
    let v = [0.1, 30.0, 1.7, 0.2];
    let p4 = pack::<4>(true, v);
    assert_eq!(p4, v);
    assert_eq!(unpack::<4>(true, 9.0, &p4), v);
    let p3 = pack::<3>(false, v);
    assert_eq!(p3, [0.1, 30.0, 0.2]);
    assert_eq!(unpack::<3>(false, 1.7, &p3), v);
    assert_eq!(split::<2, 3>(&p3), ([0.1, 30.0], 0.2));
}

/// The chord-angle problem: its cost is 1/2 sum (theta0 + Theta - phi)^2, its gradient the
/// central difference of the cost, its matrix J^T J with J by central differences of theta.
#[test]
fn angle_problem_cost_gradient_and_matrix() {
    let g = LorentzianGain;
    let s: Vec<f64> = (0..12).map(|i| L * (i as f64 + 0.5) / 12.0).collect();
    let phi: Vec<f64> = s
        .iter()
        .map(|&v| 0.2 + 0.03 * v.sin() + 40.0 * v * v)
        .collect();
    let mut prob = AngleProblem::<LorentzianGain, 3, 4> {
        ansatz: &g,
        s: &s,
        phi: &phi,
    };
    let p = [0.1, 40.0, 1.4, 0.25];
    let theta = |p: &[f64; 4], v: f64| p[3] + g.angle(v, &[p[0], p[1], p[2]]);
    let mut jtj = SMatrix::<f64, 4, 4>::zeros();
    let mut grad = SVector::<f64, 4>::zeros();
    let f = prob.eval(&p, &mut jtj, &mut grad).unwrap();
    let direct: f64 = 0.5
        * s.iter()
            .zip(&phi)
            .map(|(&v, &ph)| (theta(&p, v) - ph).powi(2))
            .sum::<f64>();
    assert!((f - direct).abs() < 1e-14 * direct.max(1.0));
    let steps = [1e-6, 1e-4, 1e-6, 1e-6];
    let mut jac = vec![[0.0; 4]; s.len()];
    for i in 0..4 {
        let (mut pp, mut pm) = (p, p);
        pp[i] += steps[i];
        pm[i] -= steps[i];
        let (mut j2, mut g2) = (SMatrix::<f64, 4, 4>::zeros(), SVector::<f64, 4>::zeros());
        let fp = prob.eval(&pp, &mut j2, &mut g2).unwrap();
        let fm = prob.eval(&pm, &mut j2, &mut g2).unwrap();
        let fd = (fp - fm) / (2.0 * steps[i]);
        assert!(
            (fd - grad[i]).abs() <= 1e-6 * grad[i].abs().max(1e-9),
            "grad {i}"
        );
        for (row, &v) in jac.iter_mut().zip(&s) {
            row[i] = (theta(&pp, v) - theta(&pm, v)) / (2.0 * steps[i]);
        }
    }
    for i in 0..4 {
        for j in 0..4 {
            let want: f64 = jac.iter().map(|r| r[i] * r[j]).sum();
            assert!(
                (jtj[(i, j)] - want).abs() <= 1e-6 * want.abs().max(1e-9),
                "jtj ({i}, {j}): {} vs {want}",
                jtj[(i, j)]
            );
        }
    }
}

/// The spline route's residual: RMS over the points after the base.
#[test]
fn residual_counts_the_points_after_the_base() {
    let xs = [0.0, 1.0, 2.0, 3.0];
    let ys = [0.0; 4];
    let fx = [5.0, 1.0, 2.0, 3.3];
    let fy = [5.0, 0.4, 0.0, 0.0];
    let r = rms_after_base(&xs, &ys, &fx, &fy);
    assert!((r - (0.25_f64 / 3.0).sqrt()).abs() < 1e-15, "{r}");
    assert_eq!(rms_after_base(&[1.0], &[1.0], &[2.0], &[2.0]), 0.0);
}

/// Exact points of the model: the fit's centreline, angle and curvature are those of its own
/// parameters on a uniform s grid, its residual that of `points_misfit`, and nothing of the
/// spline route is reported.
#[test]
fn model_fit_reports_its_own_centreline() {
    let (a, q, th0) = bend();
    let base = [0.03, -0.01];
    let s_pts: Vec<f64> = (0..12).map(|i| L * (i as f64 / 11.0).powf(1.2)).collect();
    let (x, y, _) = integrate_centreline(&|v| th0 + a.angle(v, &q), &s_pts, base);
    let pts: Vec<(f64, f64)> = x.iter().zip(&y).map(|(x, y)| (*x, *y)).collect();
    let opts = PointsOptions {
        gain: Gain::Fixed(1.3),
        output_samples: 51,
        ..Default::default()
    };
    let r = fit_points(&pts, &opts).unwrap();
    assert_eq!(r.method, Method::Model);
    assert!(r.converged && !r.at_bound && r.iterations > 0, "{r:?}");
    assert_eq!(r.base, base);
    assert!((r.mu - q[0]).abs() < 1e-7 && (r.eps - q[1]).abs() < 1e-5 && r.k == 1.3);
    assert_eq!(r.s.len(), 51);
    for (i, s) in r.s.iter().enumerate() {
        assert_eq!(*s, L * i as f64 / 50.0);
    }
    let qf = [r.mu, r.eps];
    let (xe, ye, te) = integrate_centreline(&|v| r.theta0 + a.angle(v, &qf), &r.s, base);
    for i in 0..51 {
        assert!((r.x[i] - xe[i]).abs() < 1e-14 && (r.y[i] - ye[i]).abs() < 1e-14);
        assert!((r.theta[i] - te[i]).abs() < 1e-14);
        assert_eq!(r.kappa[i], a.value(r.s[i], &qf));
        assert_eq!(r.kappa_model[i], r.kappa[i]);
    }
    assert!(r.residual_rms < 1e-8, "{}", r.residual_rms);
    let misfit = points_misfit(&pts, [r.mu, r.eps, r.k, r.theta0], &opts).unwrap();
    assert!((misfit - r.residual_rms).abs() < 1e-14);
    assert_eq!((r.curvature_rms, r.explained), (None, None));
    assert!(r.peaks.is_empty());
}

/// A straight arm holds no bend: the fit pushes the bend off the arm onto a bound of the box
/// (mu = 2 L, eps at its largest, measured) and says so.
#[test]
fn a_straight_arm_is_flagged_at_the_bound() {
    let pts: Vec<(f64, f64)> = (0..10)
        .map(|i| {
            let s = L * i as f64 / 9.0;
            (0.01 + s * 0.6, 0.02 + s * 0.8)
        })
        .collect();
    let r = fit_points(&pts, &PointsOptions::default()).unwrap();
    assert!(r.at_bound, "{r:?}");
    assert!(r.residual_rms < 1e-4, "residual {}", r.residual_rms);
    assert!(
        (r.theta0 - 0.8_f64.atan2(0.6)).abs() < 1e-3,
        "theta0 {}",
        r.theta0
    );
}

/// The spline route on exact points of a circle arc (curvature 10 1/m over 2 rad): the
/// curvature and the angle are the circle's away from the ends, the arc length is L, and the
/// route's own fields are set.
#[test]
fn spline_route_reads_a_circle() {
    let (c, th0) = (10.0, 0.2);
    let pts: Vec<(f64, f64)> = (0..25)
        .map(|i| {
            let s = L * i as f64 / 24.0;
            (
                ((th0 + c * s).sin() - th0.sin()) / c,
                -((th0 + c * s).cos() - th0.cos()) / c,
            )
        })
        .collect();
    let opts = PointsOptions {
        method: Method::Spline,
        ..Default::default()
    };
    let r = fit_points(&pts, &opts).unwrap();
    assert_eq!(r.method, Method::Spline);
    assert_eq!(r.base, [pts[0].0, pts[0].1]);
    assert!(r.residual_rms < 1e-6, "residual {}", r.residual_rms);
    assert!(
        (r.s[r.s.len() - 1] - L).abs() < 1e-4 * L,
        "arc {}",
        r.s[r.s.len() - 1]
    );
    assert_eq!(r.theta0, r.theta[0]);
    let mut worst_k: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    for i in 0..r.s.len() {
        if r.s[i] > 0.2 * L && r.s[i] < 0.8 * L {
            worst_k = worst_k.max((r.kappa[i] - c).abs() / c);
            worst_t = worst_t.max((r.theta[i] - (th0 + c * r.s[i])).abs());
        }
    }
    eprintln!(
        "theta0 {} worst_k {worst_k:e} worst_t {worst_t:e}",
        r.theta0
    );
    assert!(worst_k < 5e-3, "curvature off by {worst_k}");
    assert!(worst_t < 2e-4, "angle off by {worst_t}");
    assert!(r.curvature_rms.is_some() && r.explained.is_some());
    let kp: Vec<f64> =
        r.s.iter()
            .map(|&v| Lorentzian { k: r.k }.value(v, &[r.mu, r.eps]))
            .collect();
    assert_eq!(r.kappa_model, kp);
}

/// `check_length` at its edges: a non-positive or non-finite length is `ZeroLength`; the
/// reach and span limits hold with equality and refuse just beyond; frames without a reach
/// or span (empty, one point, non-finite coordinates) pass to the point checks.
#[test]
fn check_length_edges() {
    let pts = [(0.0, 0.0), (0.03, 0.04), (0.03, 0.1)];
    // reach: the farthest point from the base, 0.1044 m; span: 0.05 + 0.06 = 0.11 m.
    let reach = 0.03_f64.hypot(0.1);
    let span = 0.11;
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(check_length(&pts, bad), Err(FitError::ZeroLength { .. })),
            "{bad}"
        );
    }
    let lo = MIN_LENGTH_OVER_REACH * reach;
    assert!(check_length(&pts, lo).is_ok());
    assert!(matches!(
        check_length(&pts, lo.next_down()),
        Err(FitError::BadOption {
            field: "length",
            ..
        })
    ));
    let hi = MAX_LENGTH_OVER_SPAN * span;
    assert!(check_length(&pts, hi).is_ok());
    assert!(matches!(
        check_length(&pts, hi * (1.0 + 1e-12)),
        Err(FitError::BadOption {
            field: "length",
            ..
        })
    ));
    assert!(check_length(&[], 1e-300).is_ok());
    assert!(check_length(&[(1.0, 2.0)], 1e-300).is_ok());
    assert!(check_length(&[(0.0, 0.0), (f64::NAN, 0.0)], 1e-300).is_ok());
    assert!(check_length(&[(0.0, 0.0), (0.0, 0.0)], 1e300).is_ok());
}

/// `check_points`: too few points, non-finite x or y naming the index, two consecutive equal
/// points naming the first; equal points that are not consecutive are allowed.
#[test]
fn check_points_names_the_offence() {
    let ok = [(0.0, 0.0), (0.1, 0.0), (0.0, 0.0)];
    assert!(check_points(&ok, 3).is_ok());
    assert!(matches!(
        check_points(&ok, 4),
        Err(FitError::TooFewPoints {
            got: 3,
            need: 4,
            ..
        })
    ));
    assert!(matches!(
        check_points(&[(0.0, 0.0), (f64::INFINITY, 0.0)], 2),
        Err(FitError::NotFinite {
            field: "x",
            index: 1,
            ..
        })
    ));
    assert!(matches!(
        check_points(&[(0.0, f64::NAN), (1.0, 0.0)], 2),
        Err(FitError::NotFinite {
            field: "y",
            index: 0,
            ..
        })
    ));
    assert!(matches!(
        check_points(&[(0.0, 0.0), (1.0, 2.0), (1.0, 2.0)], 2),
        Err(FitError::RepeatedPoint { index: 1, .. })
    ));
    // Equal in one coordinate only is not a repeat.
    assert!(check_points(&[(0.0, 0.0), (0.0, 1.0), (1.0, 1.0)], 2).is_ok());
}

/// `PointsOptions::validate` refuses each bad field by name and accepts the smallest valid
/// sizes.
#[test]
fn points_options_refusals_name_the_field() {
    let base = PointsOptions::default();
    assert!(base.validate().is_ok());
    let field = |o: PointsOptions| match o.validate() {
        Err(FitError::BadOption { field, .. }) => field,
        Err(FitError::ZeroLength { what, .. }) => what,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        field(PointsOptions {
            length: 0.0,
            ..base
        }),
        "length"
    );
    assert_eq!(
        field(PointsOptions {
            length: f64::INFINITY,
            ..base
        }),
        "length"
    );
    assert_eq!(
        field(PointsOptions {
            gain: Gain::Fixed(0.0),
            ..base
        }),
        "k"
    );
    assert_eq!(
        field(PointsOptions {
            gain: Gain::Fixed(f64::NAN),
            ..base
        }),
        "k"
    );
    assert!(PointsOptions {
        gain: Gain::Fit,
        ..base
    }
    .validate()
    .is_ok());
    assert_eq!(
        field(PointsOptions {
            output_samples: 1,
            ..base
        }),
        "output_samples"
    );
    assert!(PointsOptions {
        output_samples: 2,
        ..base
    }
    .validate()
    .is_ok());
    assert_eq!(field(PointsOptions { panels: 3, ..base }), "panels");
    assert!(PointsOptions { panels: 4, ..base }.validate().is_ok());
}
