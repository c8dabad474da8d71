//! Deliver: the augmented Lagrangian's gradient against central differences of whole runs,
//! and a small delivery solved to its KKT test by both methods (SQP, augmented Lagrangian),
//! checked against the constant-speed map and against each other.

use control::deliver::{
    best_cell, constant_speed_map, deliver, effort, lagrangian_at, sample_times, DeliverMethod,
    DeliverOptions, Delivery,
};
use control::family::{Controls, Family, Limits};
use control::sensitivity::{Integration, Method, RomProblem};
use rod_core::ansatz::Lorentzian;

const T_F: f64 = 0.08;
const DT: f64 = 0.005;

fn problem() -> (RomProblem<Lorentzian, 2>, f64) {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.set_t_end(T_F).unwrap();
    (
        RomProblem::new(sc.ansatz().unwrap(), &sc.rom_config().unwrap()).unwrap(),
        sc.rod.length,
    )
}

/// d L_A / dz (forward sensitivities + the closed-form effort gradient) against fourth-order
/// central differences of L_A from plain runs at rtol 1e-12, relative to the gradient's norm
/// in the variables' scales; pwl with 3 knots (6 variables) and the bell family, every
/// constraint active (lambda = 1, rho = 1) and a mix with inactive ones (lambda = 0, rho = 50).
#[test]
fn lagrangian_gradient_matches_central_differences() {
    let (prob, l0) = problem();
    let d = Delivery::new(0.05, T_F, 57.0, l0, 100.0).unwrap();
    let n = sample_times(T_F, DT).len() + 1;
    let fine = Integration::controlled(Method::Dop853, 1e-12);
    let cases = [
        Controls::new(
            Family::pwl_uniform(3, T_F).unwrap(),
            vec![0.035, 0.045, 0.06, 0.4, 0.7, 0.5],
        )
        .unwrap(),
        Controls::new(Family::Bell, vec![0.03, 0.3, 0.04, 0.03, 0.6]).unwrap(),
    ];
    for c in cases {
        for (lam, rho) in [(vec![1.0; n], 1.0), (vec![0.0; n], 50.0)] {
            let (_, g) =
                lagrangian_at(&prob, &d, &c, &lam, rho, 1e-5, 57.0, DT, &fine, true).unwrap();
            let z = c.to_z();
            let scales = match &c.family {
                Family::Pwl { .. } => vec![l0, 0.01, 0.01, 1.0, 1.0, 1.0],
                _ => c.param_scales(l0, T_F),
            };
            let la = |z: &[f64]| {
                lagrangian_at(
                    &prob,
                    &d,
                    &c.with_z(z),
                    &lam,
                    rho,
                    1e-5,
                    57.0,
                    DT,
                    &fine,
                    false,
                )
                .unwrap()
                .0
            };
            let mut err = 0.0_f64;
            let mut norm = 0.0_f64;
            for j in 0..z.len() {
                let h = 1e-4 * scales[j];
                let at = |k: f64| {
                    let mut zz = z.clone();
                    zz[j] += k * h;
                    la(&zz)
                };
                let fd = (8.0 * (at(1.0) - at(-1.0)) - (at(2.0) - at(-2.0))) / (12.0 * h);
                err = err.max(((fd - g[j]) * scales[j]).abs());
                norm = norm.max((g[j] * scales[j]).abs());
            }
            eprintln!(
                "{} rho {rho}: error {err:e} of norm {norm:e}",
                c.family.id()
            );
            assert!(
                norm > 0.0 && err <= 1e-6 * norm,
                "{} rho {rho}: error {err:e} of norm {norm:e}",
                c.family.id()
            );
        }
    }
}

/// The constant family over 0.08 s: the optimiser meets its KKT test, the delivery holds in
/// the ROM (to the feasibility tolerance), the terminal constraint is active, and no cell of a
/// constant-speed grid (alpha0 = 0 there, a subset of the family) that meets the delivery has
/// less effort.
/// Both methods (SQP, the default, and the augmented Lagrangian) are run and checked alike.
#[test]
fn a_small_delivery_converges_and_beats_the_constant_speed_grid() {
    let (prob, l0) = problem();
    let d = Delivery::new(0.045, T_F, 57.0, l0, 100.0).unwrap();
    let v: Vec<f64> = (0..6).map(|k| 0.1 + 0.3 * k as f64).collect();
    let b: Vec<f64> = (0..6).map(|k| 0.2 * k as f64).collect();
    let cells = constant_speed_map(&prob, &d, &v, &b, DT, &Integration::at(1e-9)).unwrap();
    assert_eq!(cells.len(), 36);
    let best = best_cell(&cells).expect("some cell of the grid delivers");
    let mut efforts = vec![];
    for method in [DeliverMethod::Sqp, DeliverMethod::AugmentedLagrangian] {
        let res = small_delivery(&prob, &d, l0, method);
        // Equal effort allowed up to the optimum's feasibility slack.
        assert!(
            res.effort <= best.effort * (1.0 + 1e-3),
            "{method:?}: {} vs {best:?}",
            res.effort
        );
        eprintln!(
            "deliver {method:?}: effort {:.6e} m s ({} gradients, {} runs) vs best cell {:.6e} m s ({best:?})",
            res.effort, res.gradients, res.runs, best.effort
        );
        efforts.push(res.effort);
    }
    // The two methods meet the same KKT test (kkt_tol = feas_tol = 1e-4 on f = E / E(start)):
    // the same optimum to about that tolerance in f.
    let start = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let e_ref = effort(&start, T_F, l0).unwrap().0;
    let df = (efforts[0] - efforts[1]).abs() / e_ref;
    eprintln!("efforts {efforts:?}, E(start) {e_ref:.6e}: |df| = {df:.2e}");
    assert!(df <= 1e-4, "{efforts:?} E_ref {e_ref}");
}

fn small_delivery(
    prob: &RomProblem<Lorentzian, 2>,
    d: &Delivery,
    l0: f64,
    method: DeliverMethod,
) -> control::DeliverResult {
    let mut opts = DeliverOptions::defaults(l0, T_F, DT);
    opts.integration = Integration::at(1e-9);
    opts.method = method;
    let lim = Limits::defaults(l0, T_F);
    let start = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let mut lines = 0;
    let res = deliver(prob, d, &start, &opts, &mut |_| lines += 1).unwrap();
    assert!(res.converged, "{}", res.reason);
    assert_eq!(lines, res.history.len());
    assert!(res.kkt <= opts.kkt_tol && res.violation <= opts.feas_tol);
    assert!(
        res.complementarity <= opts.feas_tol,
        "{}",
        res.complementarity
    );
    assert!(d.met(res.mu_final, res.eps_min, l0, opts.feas_tol));
    // Active: mu(t_f) at s_target, with a positive multiplier.
    assert!(
        ((res.mu_final - d.s_target) / l0).abs() <= 1e-3,
        "{}",
        res.mu_final
    );
    assert!(res.terminal_multiplier > 0.0);
    assert!(res
        .controls
        .feasible_set(&lim)
        .contains(&res.controls.to_z(), 1e-12));
    let (e, _) = effort(&res.controls, T_F, l0).unwrap();
    assert!((e - res.effort).abs() <= 1e-15 * e);
    res
}

/// The tolerance refinement end to end, on section 6's delivery of docs/control.md (0.1 m by
/// 0.5 s, eps >= 57 at every 1 ms sample, Table I literal damping, pwl 4 from the scenario's
/// wave): the augmented Lagrangian at rtol = atol = 1e-3 fails its line searches near the
/// optimum, refines the runs (to 1e-5, measured) and still meets the KKT test, at the optimum
/// SQP finds at rtol 1e-8 (to the KKT test's tolerances, below).
#[test]
fn a_failed_line_search_is_rescued_by_refining_the_runs() {
    let mut sc = scenario::Scenario::builtin("bend-propagation").unwrap();
    sc.damping =
        scenario::schema::DampingSpec::preset(scenario::schema::DampingPreset::TableILiteral);
    sc.set_t_end(0.5).unwrap();
    let l0 = sc.rod.length;
    let prob = RomProblem::new(sc.ansatz().unwrap(), &sc.rom_config().unwrap()).unwrap();
    let d = Delivery::new(0.1, 0.5, 57.0, l0, sc.initial.eps0).unwrap();
    let lim = Limits::defaults(l0, 0.5);
    let start = Controls::from_wave(
        Family::pwl_uniform(4, 0.5).unwrap(),
        sc.activation.as_ref(),
        l0,
        &lim,
    )
    .unwrap();
    let run = |method, rtol| {
        let mut opts = DeliverOptions::defaults(l0, 0.5, sc.output_interval);
        opts.integration = Integration::at(rtol);
        opts.method = method;
        deliver(&prob, &d, &start, &opts, &mut |_| {}).unwrap()
    };
    let loose = run(DeliverMethod::AugmentedLagrangian, 1e-3);
    eprintln!(
        "AL at rtol 1e-3: {} ({} iterations), final rtol {:e}, effort {:.6e}",
        loose.reason, loose.iterations, loose.final_rtol, loose.effort
    );
    assert!(loose.converged, "{}", loose.reason);
    assert!(
        loose.final_rtol < 1e-3,
        "no refinement: {}",
        loose.final_rtol
    );
    let tight = run(DeliverMethod::Sqp, 1e-8);
    assert!(tight.converged, "{}", tight.reason);
    // Terminal and path constraints active at this optimum (section 6): some path samples
    // have positive multipliers, most do not.
    for r in [&loose, &tight] {
        assert!(
            r.active_path_samples >= 1 && r.active_path_samples < r.path_samples / 2,
            "{} of {}",
            r.active_path_samples,
            r.path_samples
        );
    }
    // Both meet the KKT test (tolerances 1e-4 on the scaled f = E / E(start) and c): their f
    // differ by at most about the slack feas_tol times the multipliers, (1 + lambda_terminal)
    // 1e-4 (the terminal constraint is the active one here; measured 7.9e-5 of E(start)).
    let e_ref = effort(&start, 0.5, l0).unwrap().0;
    let df = (loose.effort - tight.effort).abs() / e_ref;
    let bound = (1.0 + tight.terminal_multiplier.max(loose.terminal_multiplier)) * 1e-4;
    eprintln!(
        "SQP at rtol 1e-8: effort {:.6e}; E(start) {e_ref:.6e}; |df| {df:.2e} <= {bound:.2e}",
        tight.effort
    );
    assert!(df <= bound, "{} vs {}", loose.effort, tight.effort);
}

/// `deliver_fixed`: a fixed variable outside the controls or with a non-finite value is
/// refused naming `fixed`; the fixed values are kept; without the sample at t = 0
/// (`path_at_start = false`) one path sample fewer is constrained.
#[test]
// Exact: a fixed variable is set to its value, not computed.
#[allow(clippy::float_cmp)]
fn fixed_variables_and_the_start_sample() {
    let (prob, l0) = problem();
    let d = Delivery::new(0.045, T_F, 57.0, l0, 100.0).unwrap();
    let start = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let mut opts = DeliverOptions::defaults(l0, T_F, DT);
    opts.max_iter = 2;
    for fixed in [[(3, 0.1)], [(0, f64::NAN)]] {
        match control::deliver::deliver_fixed(&prob, &d, &start, &opts, &fixed, &mut |_| {}) {
            Err(control::ControlError::BadInput { field, .. }) => assert_eq!(field, "fixed"),
            other => panic!("{fixed:?}: {:?}", other.map(|r| r.reason)),
        }
    }
    let r = control::deliver::deliver_fixed(&prob, &d, &start, &opts, &[(2, 0.45)], &mut |_| {})
        .unwrap();
    assert_eq!(r.controls.p[2], 0.45);
    let n = sample_times(T_F, DT).len();
    assert_eq!(r.path_samples, n);
    opts.path_at_start = false;
    let r = deliver(&prob, &d, &start, &opts, &mut |_| {}).unwrap();
    assert_eq!(r.path_samples, n - 1);
}

/// eps_min = 0 (no sharpness floor): the path constraint is scaled by eps(0) instead, and the
/// delivery is met at less effort than with the floor of 57 1/m.
#[test]
fn a_delivery_without_a_sharpness_floor() {
    let (prob, l0) = problem();
    let start = Controls::new(Family::Constant, vec![0.04, 0.16, 0.5]).unwrap();
    let d0 = Delivery::new(0.045, T_F, 0.0, l0, 100.0).unwrap();
    let free = small_delivery(&prob, &d0, l0, DeliverMethod::Sqp);
    assert!(free.converged, "{}", free.reason);
    let d57 = Delivery::new(0.045, T_F, 57.0, l0, 100.0).unwrap();
    let floor = small_delivery(&prob, &d57, l0, DeliverMethod::Sqp);
    let e_ref = effort(&start, T_F, l0).unwrap().0;
    assert!(
        free.effort <= floor.effort + 1e-4 * e_ref,
        "{} vs {}",
        free.effort,
        floor.effort
    );
}
