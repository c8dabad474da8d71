//! The exact ROM Jacobian against central finite differences of `RomSystem::rhs` (the fused
//! kernel a run integrates): df/dy on random states of every built-in family and of a user
//! ansatz on the quadrature-Theta path, df/d(alpha, alpha', beta, beta') by perturbing the wave's
//! schedules, the closed-form third derivatives against differences, and radau5 on the ROM.
//!
//! Errors are measured per row on the column-scaled Jacobian: entry (i, j) is compared as
//! |J_ij - FD_ij| s_j <= tol max_k |J_ik| s_k, with s_j the size of component j (mu ~ 0.05 m,
//! eps ~ 100 1/m and their rates differ by orders of magnitude), which is stricter than a
//! bound relative to the whole matrix's norm (also printed).

mod common;

use bend_rom::jacobian::{wave_input, Third};
use bend_rom::simulate::build_system;
use bend_rom::{RomConfig, RomJacobian, RomSystem, RomWithJacobian, ThirdOrderAnsatz};
use common::{gain_state, lorentz_state, UserLorentzian};
use drag_muscle::{Schedule, StiffeningWave};
use proptest::prelude::*;
use rod_core::ansatz::{AffineCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain};
use rod_core::integrate::{
    Dopri5, JacobianMatrix, NoObserver, OdeStepper, OdeStop, OdeSystem, Radau5,
};

impl ThirdOrderAnsatz<2> for UserLorentzian {}

/// The bend-propagation configuration started at (q, qd).
fn config(q: &[f64], qd: &[f64]) -> RomConfig {
    let mut c = RomConfig::paper_bend_propagation();
    c.q0 = q.to_vec();
    c.qdot0 = qd.to_vec();
    c
}

fn rhs_at<A: CurvatureAnsatz<N>, const N: usize>(
    sys: &mut RomSystem<A, N>,
    t: f64,
    y: &[f64],
) -> Vec<f64> {
    let mut dy = vec![0.0; y.len()];
    sys.rhs(t, y, &mut dy);
    dy
}

/// Worst row-relative error of the column-scaled Jacobian and the error relative to the
/// matrix's max norm.
fn compare(exact: &[Vec<f64>], fd: &[Vec<f64>], s: &[f64]) -> (f64, f64) {
    let mut worst_row = 0.0f64;
    let norm = exact.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst_norm = 0.0f64;
    for (er, fr) in exact.iter().zip(fd) {
        let row = er
            .iter()
            .zip(s)
            .fold(0.0f64, |m, (v, sj)| m.max((v * sj).abs()));
        for ((e, f), sj) in er.iter().zip(fr).zip(s) {
            let d = (e - f).abs();
            if row > 0.0 {
                worst_row = worst_row.max(d * sj / row);
            } else {
                worst_row = worst_row.max(d * sj);
            }
            worst_norm = worst_norm.max(d / norm);
        }
    }
    (worst_row, worst_norm)
}

/// df/dy exactly and by central differences (steps 2e-6 s_j in the coordinates, 2e-7 s_j in the
/// rates and accumulators) at (q, qd, t).
fn state_check<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    ansatz: A,
    q: [f64; N],
    qd: [f64; N],
    t: f64,
    size: [f64; N],
) -> Result<(f64, f64), TestCaseError> {
    let Ok((mut sys, _)) = build_system(ansatz, &config(&q, &qd)) else {
        return Ok((0.0, 0.0)); // det M below the threshold there: not a state of a run
    };
    let dim = 2 * N + 2;
    let mut y = vec![0.0; dim];
    y[..N].copy_from_slice(&q);
    y[N..2 * N].copy_from_slice(&qd);
    y[2 * N] = 0.3;
    y[2 * N + 1] = 0.1;
    let mut jac = JacobianMatrix::dense(dim);
    let mut rj = RomJacobian::new(sys.model());
    rj.state(&mut sys, t, &y, &mut jac)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut s = vec![1.0; dim];
    for i in 0..N {
        s[i] = q[i].abs().max(size[i]);
        // Rates: the coordinate's size per 0.1 s.
        s[N + i] = qd[i].abs().max(10.0 * size[i]);
    }
    let exact: Vec<Vec<f64>> = (0..dim)
        .map(|i| (0..dim).map(|j| jac.get(i, j)).collect())
        .collect();
    let mut fd = vec![vec![0.0; dim]; dim];
    for j in 0..dim {
        // The drag |v| v has a kink at v = 0, where central differences err by O(h): small
        // steps (rounding stays below 1e-9 relative).
        // Fourth order (steps h and 2h): at sharp bends (eps ~ 300 1/m) the second-order
        // stencil's truncation reached 2.5e-6 of the matrix's largest entry.
        // The steps sit between rounding and truncation: at 1e-6 / 1e-7 of s_j a seeded run drew
        // the gain family at eps = 31 1/m, eps' = 159 1/(m s) where the differences were 1.1e-6
        // of the largest entry off (2.8e-7 at twice the step, 7.5e-8 at four times: rounding);
        // at four times the step two of 150 seeded runs failed by truncation at eps = 259-288
        // 1/m; at twice the step none of 150 did.
        let h = if j < N { 2e-6 } else { 2e-7 } * s[j];
        let at = |sys: &mut RomSystem<A, N>, x: f64| {
            let mut yy = y.clone();
            yy[j] += x;
            rhs_at(sys, t, &yy)
        };
        let (fp, fm) = (at(&mut sys, h), at(&mut sys, -h));
        let (fp2, fm2) = (at(&mut sys, 2.0 * h), at(&mut sys, -2.0 * h));
        for i in 0..dim {
            fd[i][j] = (8.0 * (fp[i] - fm[i]) - (fp2[i] - fm2[i])) / (12.0 * h);
        }
    }
    // The accumulators do not feed back: their columns are exactly zero.
    for row in &exact {
        prop_assert!(row[2 * N] == 0.0 && row[2 * N + 1] == 0.0);
    }
    Ok(compare(&exact, &fd, &s))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn lorentzian_state_jacobian_matches_differences((q, qd, t) in lorentz_state()) {
        let (row, norm) = state_check(Lorentzian::new(1.2).unwrap(), q, qd, t, [0.05, 50.0])?;
        prop_assert!(row <= 1e-6 && norm <= 1e-6, "row {row:e}, norm {norm:e} at {q:?} {qd:?} {t}");
    }

    #[test]
    fn gain_state_jacobian_matches_differences((q, qd, t) in gain_state()) {
        let (row, norm) = state_check(LorentzianGain, q, qd, t, [0.05, 50.0, 1.0])?;
        prop_assert!(row <= 1e-6 && norm <= 1e-6, "row {row:e}, norm {norm:e} at {q:?} {qd:?} {t}");
    }

    #[test]
    fn affine_state_jacobian_matches_differences(
        a in -30.0f64..30.0, b in -150.0f64..150.0, ad in -50.0f64..50.0, bd in -300.0f64..300.0, t in 0.0f64..1.25
    ) {
        let (row, norm) = state_check(AffineCurvature, [a, b], [ad, bd], t, [5.0, 20.0])?;
        prop_assert!(row <= 1e-6 && norm <= 1e-6, "row {row:e}, norm {norm:e}");
    }

    /// A user ansatz without a closed-form angle: quadrature-Theta path, finite-difference
    /// third derivatives (the documented fallback).
    #[test]
    fn user_ansatz_state_jacobian_matches_differences((q, qd, t) in lorentz_state()) {
        let (row, norm) = state_check(UserLorentzian, q, qd, t, [0.05, 50.0])?;
        prop_assert!(row <= 1e-6 && norm <= 1e-6, "row {row:e}, norm {norm:e} at {q:?} {qd:?} {t}");
    }

    #[test]
    fn wave_input_jacobian_matches_schedule_differences(
        (q, qd, t) in lorentz_state(),
        a0 in 0.0f64..0.15, a1 in 0.0f64..0.3, b0 in 0.2f64..0.8, b1 in -0.1f64..0.1,
    ) {
        let wave = |a0: f64, a1: f64, b0: f64, b1: f64| StiffeningWave {
            alpha: Schedule::Affine { intercept: a0, slope: a1 },
            beta: Schedule::Affine { intercept: b0, slope: b1 },
            steepness: 200.0,
        };
        let build = |w: StiffeningWave| {
            let mut c = config(&q, &qd);
            c.activation = w.into();
            build_system(Lorentzian::new(1.2).unwrap(), &c)
        };
        let Ok((mut sys, _)) = build(wave(a0, a1, b0, b1)) else { return Ok(()) };
        let mut y = vec![0.0; 6];
        y[..2].copy_from_slice(&q);
        y[2..4].copy_from_slice(&qd);
        let mut out = [[0.0; 4]; 6];
        let mut rj = RomJacobian::new(sys.model());
        rj.wave_inputs(&mut sys, t, &y, &mut out).map_err(|e| TestCaseError::fail(e.to_string()))?;
        // d f / d p for p = a0, a1, b0, b1 by fourth-order central differences of the rebuilt
        // system: f is linear in beta(t) = b0 + b1 t, so large steps there keep the rounding of
        // the (large) accelerations out; alpha(t) = a0 + a1 t enters through the front of width
        // 1/a = 5 mm, so small ones there.
        let steps = [1e-5, 1e-5, 1e-3, 1e-3];
        let mut dp = [[0.0; 6]; 4];
        // Rounding of each difference: the stencil's weights sum to 18/12, so a row whose
        // values are about |f_i| is differenced to within about 1.5 eps |f_i| / h.
        let mut rounding = [[0.0; 4]; 6];
        let e = sys.energy_scale();
        for (k, row) in dp.iter_mut().enumerate() {
            let h = steps[k];
            let at = |x: f64| {
                let mut p = [a0, a1, b0, b1];
                p[k] += x;
                let (mut sp, _) = build(wave(p[0], p[1], p[2], p[3])).unwrap();
                // E_ref of a built system depends on the wave at t = 0: the power rows are
                // compared in watts, scaled by the base system's E_ref.
                let ep = sp.energy_scale();
                let mut f = rhs_at(&mut sp, t, &y);
                for v in &mut f[4..] {
                    *v *= ep / e;
                }
                f
            };
            let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
            for i in 0..6 {
                row[i] = (8.0 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12.0 * h);
                let fmax = [p1[i], m1[i], p2[i], m2[i]].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                rounding[i][k] = 1.5 * f64::EPSILON * fmax / h;
            }
        }
        // Chain rule: d/da0 = d/dalpha, d/da1 = t d/dalpha + d/dalpha' (same for beta).
        let fd: Vec<Vec<f64>> = (0..6)
            .map(|i| {
                vec![
                    dp[0][i],
                    dp[1][i] - t * dp[0][i],
                    dp[2][i],
                    dp[3][i] - t * dp[2][i],
                ]
            })
            .collect();
        let exact: Vec<Vec<f64>> = out.iter().map(|r| r.to_vec()).collect();
        // Column sizes: alpha 0.05 m, alpha' 0.2 m/s, beta 0.5, beta' 0.5 1/s.
        let sizes = [0.05, 0.2, 0.5, 0.5];
        // Each entry within 1e-6 of its row's size (in the columns' sizes), and within 1e-6
        // of the matrix's largest entry, plus the rounding the differences carry (the chain
        // rule's d/da1 = ... - t d/da0 adds the d/da0 column's rounding times t): a row that
        // is small beside its own large accelerations (a front far from the bend) is resolved
        // only to that rounding. (The second bound had no rounding term until a seeded run
        // drew qd_eps = -478 1/(m s) at eps = 9.4 1/m: an exact zero in the eps acceleration's
        // d/da1 came out 5.8e-5 by differences, 1.4e-6 of the largest entry, against a
        // rounding of 1.5e-4 in differences of accelerations of 2.4e6 1/(m s^2).)
        let norm = exact.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..6 {
            let rowsize = exact[i].iter().zip(&sizes).fold(0.0f64, |m, (v, sj)| m.max((v * sj).abs()));
            let r = rounding[i];
            let round = [r[0], r[1] + t * r[0], r[2], r[3] + t * r[2]];
            for k in 0..4 {
                let d = (exact[i][k] - fd[i][k]).abs();
                prop_assert!(
                    d <= 1e-6 * norm + 10.0 * round[k],
                    "row {i}, column {k}: exact {:e}, differences {:e} (largest entry {norm:e}, rounding {:e}) at {q:?} {qd:?} {t}, wave {:?}",
                    exact[i][k], fd[i][k], round[k], [a0, a1, b0, b1]
                );
                prop_assert!(
                    d <= 1e-6 * rowsize / sizes[k] + 10.0 * round[k],
                    "row {i}, column {k}: exact {:e}, differences {:e} (row size {rowsize:e}, rounding {:e}) at {q:?} {qd:?} {t}, wave {:?}",
                    exact[i][k], fd[i][k], round[k], [a0, a1, b0, b1]
                );
            }
        }
        prop_assert!(exact[0].iter().chain(&exact[1]).all(|v| *v == 0.0));
        let _ = wave_input::ALPHA;
    }
}

/// Central differences of the angle jet's Hessian in each coordinate.
fn third_fd<A: CurvatureAnsatz<N>, const N: usize>(a: &A, s: f64, q: &[f64; N]) -> Third<N> {
    let mut t = [[[0.0; N]; N]; N];
    for c in 0..N {
        let h = 1e-5 * q[c].abs().max(1e-2);
        let (mut qp, mut qm) = (*q, *q);
        qp[c] += h;
        qm[c] -= h;
        let (hp, hm) = (a.angle_jet(s, &qp).hess, a.angle_jet(s, &qm).hess);
        for x in 0..N {
            for y in 0..N {
                t[x][y][c] = (hp[x][y] - hm[x][y]) / (2.0 * h);
            }
        }
    }
    t
}

#[test]
fn closed_form_third_derivatives_match_differences() {
    let lor = Lorentzian::new(1.2).unwrap();
    for (q, s) in [
        ([0.04, 100.0], 0.03),
        ([0.1, 20.0], 0.2),
        ([0.0, 250.0], 0.001),
    ] {
        let (e, f) = (lor.angle_third(s, &q), third_fd(&lor, s, &q));
        let scale = f
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    assert!(
                        (e[a][b][c] - f[a][b][c]).abs() <= 1e-6 * scale,
                        "{q:?} {s}: [{a}{b}{c}]"
                    );
                }
            }
        }
    }
    let q = [0.07, 60.0, 1.3];
    let (e, f) = (
        LorentzianGain.angle_third(0.12, &q),
        third_fd(&LorentzianGain, 0.12, &q),
    );
    let scale = f
        .iter()
        .flatten()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                assert!(
                    (e[a][b][c] - f[a][b][c]).abs() <= 1e-6 * scale,
                    "[{a}{b}{c}]"
                );
            }
        }
    }
}

#[test]
fn the_combined_path_on_a_bad_state_is_the_systems_own_failure() {
    let cfg = RomConfig::paper_bend_propagation();
    let (mut sys, y0) = build_system(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
    let mut rj = RomJacobian::new(sys.model());
    let dim = y0.len();
    let mut jac = JacobianMatrix::dense(dim);
    let mut w = vec![[0.0; 4]; dim];
    let mut dy = vec![0.0; dim];
    let mut y = y0.clone();
    y[1] = f64::NAN;
    let e = rj
        .rhs_state_and_inputs(&mut sys, 0.1, &y, &mut dy, &mut jac, Some(&mut w))
        .unwrap_err();
    assert!(e.to_string().contains("NonFinite"), "{e}");
    assert!(dy.iter().all(|v| v.is_nan()), "{dy:?}");
    assert!(sys.fault().is_some(), "the system's fault is recorded");
    // A wrong dy length is refused before anything runs.
    let mut short = vec![0.0; dim - 1];
    let e = rj
        .rhs_state_and_inputs(&mut sys, 0.1, &y0, &mut short, &mut jac, None)
        .unwrap_err();
    assert!(e.to_string().contains("dy"), "{e}");
}

#[test]
fn hamiltonian_form_and_missing_wave_are_refused() {
    let mut c = RomConfig::paper_bend_propagation();
    c.form = bend_rom::EquationForm::Hamiltonian;
    let (sys, _) = build_system(Lorentzian::new(1.2).unwrap(), &c).unwrap();
    assert!(RomWithJacobian::new(sys).is_err());
    let (mut sys, y0) =
        build_system(Lorentzian::new(1.2).unwrap(), &RomConfig::paper_unfolding()).unwrap();
    let mut rj = RomJacobian::new(sys.model());
    let mut out = [[0.0; 4]; 6];
    let e = rj.wave_inputs(&mut sys, 0.0, &y0, &mut out).unwrap_err();
    assert!(e.to_string().contains("stiffening-wave"), "{e}");
}

#[test]
fn radau5_with_the_exact_jacobian_runs_the_paper_case() {
    let cfg = RomConfig::paper_bend_propagation();
    let t_end = 0.5;
    let (sys, y0) = build_system(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
    let mut stiff = RomWithJacobian::new(sys).unwrap();
    let r = Radau5::new(1e-6, 1e-9).unwrap().integrate(
        &mut stiff,
        0.0,
        &y0,
        t_end,
        t_end,
        &mut NoObserver,
    );
    assert_eq!(r.stop, OdeStop::Completed);
    let (mut refsys, _) = build_system(Lorentzian::new(1.2).unwrap(), &cfg).unwrap();
    let d = Dopri5::new(1e-12, 1e-15).unwrap().integrate(
        &mut refsys,
        0.0,
        &y0,
        t_end,
        t_end,
        &mut NoObserver,
    );
    println!(
        "radau5: {} steps, {} rhs, {} exact Jacobians ({} failed); mu {} vs {}, eps {} vs {}",
        r.steps,
        r.rhs_evals,
        stiff.jacobian_evals(),
        stiff.jacobian_failures(),
        r.y[0],
        d.y[0],
        r.y[1],
        d.y[1]
    );
    assert!((r.y[0] - d.y[0]).abs() <= 1e-5 * d.y[0].abs());
    assert!((r.y[1] - d.y[1]).abs() <= 1e-5 * d.y[1].abs());
    assert_eq!(stiff.jacobian_failures(), 0);
    assert!(stiff.jacobian_evals() > 0);
}

#[test]
fn state_jacobian_at_the_paper_state() {
    let (row, norm) = state_check(
        Lorentzian::new(1.2).unwrap(),
        [0.04, 100.0],
        [0.05, -30.0],
        0.5,
        [0.05, 50.0],
    )
    .unwrap();
    println!("paper state: row-relative {row:e}, norm-relative {norm:e}");
    assert!(row > 0.0 && row <= 1e-6 && norm <= 1e-6, "{row} {norm}");
}

/// The fast path `state_and_inputs` (hand-written tangent) against the dual-number reference
/// (`state`, `wave_inputs`) at the same (t, y): worst row-relative error of the column-scaled
/// matrices. Both are exact derivatives of the same discrete model, so they agree to rounding
/// (1e-10 leaves ~1e5 ulps for the sums over the nodes; the worst seen is ~1e-13).
fn fast_path_check<A: ThirdOrderAnsatz<N> + Clone, const N: usize>(
    ansatz: A,
    cfg: &RomConfig,
    q: [f64; N],
    qd: [f64; N],
    t: f64,
    size: [f64; N],
) -> Result<f64, TestCaseError> {
    let Ok((mut sys, _)) = build_system(ansatz, cfg) else {
        return Ok(0.0); // det M below the threshold there: not a state of a run
    };
    let dim = 2 * N + 2;
    let mut y = vec![0.0; dim];
    y[..N].copy_from_slice(&q);
    y[N..2 * N].copy_from_slice(&qd);
    let mut rj = RomJacobian::new(sys.model());
    let (mut jd, mut jf) = (JacobianMatrix::dense(dim), JacobianMatrix::dense(dim));
    let fail = |e: bend_rom::JacobianError| TestCaseError::fail(e.to_string());
    rj.state(&mut sys, t, &y, &mut jd).map_err(fail)?;
    let wave = sys.model().physics().activation.as_wave().is_some();
    let (mut wd, mut wf) = (vec![[0.0; 4]; dim], vec![[0.0; 4]; dim]);
    if wave {
        rj.wave_inputs(&mut sys, t, &y, &mut wd).map_err(fail)?;
        rj.state_and_inputs(&mut sys, t, &y, &mut jf, Some(&mut wf))
            .map_err(fail)?;
    } else {
        rj.state_and_inputs(&mut sys, t, &y, &mut jf, None)
            .map_err(fail)?;
        let e = rj
            .state_and_inputs(&mut sys, t, &y, &mut jf, Some(&mut wf))
            .unwrap_err();
        prop_assert!(e.to_string().contains("stiffening-wave"), "{e}");
    }
    // The combined right-hand side and Jacobian: f is the system's own (same bits), the
    // Jacobian the same as the separate call's.
    let mut jc = JacobianMatrix::dense(dim);
    let mut wc = vec![[0.0; 4]; dim];
    let mut dy = vec![0.0; dim];
    let evals = sys.rhs_evals();
    rj.rhs_state_and_inputs(
        &mut sys,
        t,
        &y,
        &mut dy,
        &mut jc,
        wave.then_some(&mut wc[..]),
    )
    .map_err(fail)?;
    prop_assert_eq!(sys.rhs_evals(), evals + 1, "one right-hand side counted");
    let f = rhs_at(&mut sys, t, &y);
    for (a, b) in dy.iter().zip(&f) {
        prop_assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "combined f {:?} vs rhs {:?}",
            dy,
            f
        );
    }
    let mut s = vec![1.0; dim];
    for i in 0..N {
        s[i] = q[i].abs().max(size[i]);
        s[N + i] = qd[i].abs().max(10.0 * size[i]);
    }
    let rows = |j: &JacobianMatrix| -> Vec<Vec<f64>> {
        (0..dim)
            .map(|i| (0..dim).map(|k| j.get(i, k)).collect())
            .collect()
    };
    let (crow, _) = compare(&rows(&jf), &rows(&jc), &s);
    prop_assert!(crow <= 1e-13, "combined Jacobian differs: {crow:e}");
    if wave {
        let wrows = |w: &[[f64; 4]]| -> Vec<Vec<f64>> { w.iter().map(|r| r.to_vec()).collect() };
        let (cw, _) = compare(&wrows(&wf), &wrows(&wc), &[0.05, 0.2, 0.5, 0.5]);
        prop_assert!(cw <= 1e-13, "combined wave inputs differ: {cw:e}");
    }
    let (row, _) = compare(&rows(&jd), &rows(&jf), &s);
    let wrows = |w: &[[f64; 4]]| -> Vec<Vec<f64>> { w.iter().map(|r| r.to_vec()).collect() };
    let (wrow, _) = compare(&wrows(&wd), &wrows(&wf), &[0.05, 0.2, 0.5, 0.5]);
    Ok(row.max(wrow))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Every family (closed-form angle: Lorentzian, gain, affine; quadrature-Theta: the user
    /// ansatz), random states and waves, beta inside and outside the clamp.
    #[test]
    fn fast_path_jacobian_equals_the_dual_reference(
        (q, qd, t) in lorentz_state(),
        (kq, kd) in (0.5f64..2.0, -5.0f64..5.0),
        a0 in 0.0f64..0.15, a1 in -0.1f64..0.4, b0 in -0.3f64..1.3, b1 in -0.5f64..0.5,
        steep in 50.0f64..400.0,
    ) {
        let mut cfg = config(&q, &qd);
        cfg.activation = StiffeningWave {
            alpha: Schedule::Affine { intercept: a0, slope: a1 },
            beta: Schedule::Affine { intercept: b0, slope: b1 },
            steepness: steep,
        }
        .into();
        let l = fast_path_check(Lorentzian::new(1.2).unwrap(), &cfg, q, qd, t, [0.05, 50.0])?;
        let u = fast_path_check(UserLorentzian, &cfg, q, qd, t, [0.05, 50.0])?;
        let mut c3 = cfg.clone();
        c3.q0.push(kq);
        c3.qdot0.push(kd);
        let g = fast_path_check(LorentzianGain, &c3, [q[0], q[1], kq], [qd[0], qd[1], kd], t, [0.05, 50.0, 1.0])?;
        let (a, b) = (q[0] * 100.0 - 10.0, q[1] - 150.0);
        let mut ca = config(&[a, b], &[qd[0] * 50.0, qd[1] * 0.6]);
        ca.activation = cfg.activation.clone();
        let f = fast_path_check(AffineCurvature, &ca, [a, b], [qd[0] * 50.0, qd[1] * 0.6], t, [5.0, 20.0])?;
        for (name, e) in [("lorentzian", l), ("user", u), ("gain", g), ("affine", f)] {
            prop_assert!(e <= 1e-10, "{name}: {e:e} at {q:?} {qd:?} {t}");
        }
    }

    /// Without an activation (passive unfolding): the state Jacobian agrees and the wave
    /// inputs are refused.
    #[test]
    fn fast_path_without_activation((q, qd, t) in lorentz_state()) {
        let mut cfg = RomConfig::paper_unfolding();
        cfg.q0 = q.to_vec();
        cfg.qdot0 = qd.to_vec();
        let e = fast_path_check(Lorentzian::new(1.2).unwrap(), &cfg, q, qd, t, [0.05, 50.0])?;
        prop_assert!(e <= 1e-10, "{e:e}");
    }
}

/// The batched Hessians and third derivatives: equal to the scalar methods node by node, on
/// the default (a user ansatz, both paths) and the Lorentzian's own loop; buffers that are
/// too short are left as they are (no panic).
#[test]
#[allow(clippy::float_cmp)] // the same formulas, and untouched buffers: exact
fn batched_hessians_and_thirds_equal_the_scalar_methods() {
    let s = [0.0, 0.013, 0.05, 0.11, 0.2];
    let q = [0.07, 130.0];
    let n = s.len();
    let check = |name: &str, a: &dyn Fn(&mut [f64], &mut [f64]), closed: bool, lor: bool| {
        let (mut h, mut t) = (vec![f64::NAN; 4 * n], vec![f64::NAN; 8 * n]);
        a(&mut h, &mut t);
        for (j, &x) in s.iter().enumerate() {
            let (hs, ts) = if lor {
                let l = Lorentzian::new(1.2).unwrap();
                (
                    l.curvature_jet(x, &q).hess,
                    if closed {
                        l.angle_third(x, &q)
                    } else {
                        l.curvature_third(x, &q)
                    },
                )
            } else {
                let u = UserLorentzian;
                (
                    u.curvature_jet(x, &q).hess,
                    if closed {
                        u.angle_third(x, &q)
                    } else {
                        u.curvature_third(x, &q)
                    },
                )
            };
            for a in 0..2 {
                for b in 0..2 {
                    assert_eq!(
                        h[(a * 2 + b) * n + j],
                        hs[a][b],
                        "{name}: phi_qq[{a}][{b}] at {x}"
                    );
                    for c in 0..2 {
                        let (got, want) = (t[((a * 2 + b) * 2 + c) * n + j], ts[a][b][c]);
                        assert!(
                            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                            "{name}: third[{a}][{b}][{c}] at {x}: {got} vs {want}"
                        );
                    }
                }
            }
        }
    };
    let lor = Lorentzian::new(1.2).unwrap();
    for closed in [true, false] {
        check(
            "lorentzian",
            &|h, t| lor.node_hessians_and_thirds(&s, &q, closed, h, t),
            closed,
            true,
        );
        check(
            "user",
            &|h, t| UserLorentzian.node_hessians_and_thirds(&s, &q, closed, h, t),
            closed,
            false,
        );
    }
    // Too short: untouched.
    for (hl, tl) in [(4 * n - 1, 8 * n), (4 * n, 8 * n - 1), (0, 0)] {
        for closed in [true, false] {
            let (mut h, mut t) = (vec![7.0; hl], vec![7.0; tl]);
            lor.node_hessians_and_thirds(&s, &q, closed, &mut h, &mut t);
            assert!(
                h.iter().chain(&t).all(|&v| v == 7.0),
                "lorentzian {hl} {tl} {closed}"
            );
            let (mut h, mut t) = (vec![7.0; hl], vec![7.0; tl]);
            UserLorentzian.node_hessians_and_thirds(&s, &q, closed, &mut h, &mut t);
            assert!(
                h.iter().chain(&t).all(|&v| v == 7.0),
                "user {hl} {tl} {closed}"
            );
        }
    }
}

/// The case a seeded run of `fast_path_jacobian_equals_the_dual_reference` drew
/// (2026-12-18): the gain family with the bend at the base (mu = 5.2 mm, eps = 211 1/m), at
/// rest, beta = 0 (the clamp's edge), where the fast path and the dual reference differ by
/// 1.4e-10 row-relative against the property's 1e-10. Not yet explained (rounding in a row
/// that is small beside the matrix, or the clamp's one-sided derivative at beta = 0): open,
/// `cargo test --release -p bend-rom --test jacobian -- --ignored known_fast_path_case`.
#[test]
#[ignore = "open: 1.4e-10 against 1e-10, cause not isolated"]
fn known_fast_path_case() {
    let (q, qd, t) = (
        [0.005238387523294571, 210.74360431755795],
        [0.0, 0.0],
        0.9804845399837812,
    );
    let (kq, kd) = (1.9788597141443864, 0.0);
    let mut cfg = config(&q, &qd);
    cfg.activation = StiffeningWave {
        alpha: Schedule::Affine {
            intercept: 0.0,
            slope: 0.20737716236828424,
        },
        beta: Schedule::Affine {
            intercept: 0.0,
            slope: 0.0,
        },
        steepness: 50.0,
    }
    .into();
    let mut c3 = cfg.clone();
    c3.q0.push(kq);
    c3.qdot0.push(kd);
    let g = fast_path_check(
        LorentzianGain,
        &c3,
        [q[0], q[1], kq],
        [qd[0], qd[1], kd],
        t,
        [0.05, 50.0, 1.0],
    )
    .unwrap();
    assert!(g <= 1e-10, "gain: {g:e}");
}
