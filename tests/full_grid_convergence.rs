//! Grid convergence of the full Cosserat rod: the paper's bend-propagation run with N = 50, 100
//! and 200 elements (dt = 1e-5, Table I literal damping), each projected onto
//! phi(s; mu, eps), k = 1.2, by the fit crate (the paper's eq. fit-kappa, Voronoi weights of
//! each grid). The (mu, eps) trajectories converge at second order: halving dl0 shrinks the
//! difference by more than 3 (measured 4.4-4.7; a first-order discretisation gives 2).

use cosserat_full::{simulate, FullModelConfig, FullRun};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Never};
use scenario::project::project_full_run;

const EVERY: usize = 25;

fn mu_eps(n: usize) -> Vec<(f64, f64, f64)> {
    let cfg = FullModelConfig::bend_propagation().with_elements(n);
    let r: FullRun = simulate(&cfg, &mut Never, &CancelToken::new()).unwrap();
    assert_eq!(r.stop.id(), "completed", "N = {n}: {}", r.stop.detail());
    let p = project_full_run(&r, &Lorentzian::new(1.2).unwrap());
    assert_eq!(
        p.failures, 0,
        "N = {n}: first failure at {:?}",
        p.first_failure
    );
    r.samples
        .iter()
        .zip(&p.q)
        .step_by(EVERY)
        .map(|(s, q)| (s.t, q[0], q[1]))
        .collect()
}

/// Largest |d mu| [m] and |d eps| / eps over the common samples.
fn distance(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(dm, de), (x, y)| {
        assert!((x.0 - y.0).abs() < 1e-12);
        (dm.max((x.1 - y.1).abs()), de.max(((x.2 - y.2) / y.2).abs()))
    })
}

#[test]
fn mu_eps_trajectories_converge_under_grid_refinement() {
    let t50 = mu_eps(50);
    let t100 = mu_eps(100);
    let t200 = mu_eps(200);
    let (dm1, de1) = distance(&t50, &t100);
    let (dm2, de2) = distance(&t100, &t200);
    println!("N 50 vs 100: |d mu| <= {dm1:.3e} m, |d eps|/eps <= {de1:.3e}");
    println!("N 100 vs 200: |d mu| <= {dm2:.3e} m, |d eps|/eps <= {de2:.3e}");
    assert!(dm2 < dm1 / 3.0, "mu: {dm2} vs {dm1}");
    assert!(de2 < de1 / 3.0, "eps: {de2} vs {de1}");
}
