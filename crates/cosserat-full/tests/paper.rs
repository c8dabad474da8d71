//! The paper's scenarios: both run to the end without divergence, and the bend-propagation
//! run is converged in dt (dt = 1e-5 against 2.5e-6: within 0.1 mm in mu and 0.5 % in eps,
//! through the fit crate's projection onto phi(s; mu, eps), k = 1.2).

use cosserat_full::{simulate, FullModelConfig, FullRun};
use fit::{project_series, ProjectOptions, Samples};
use rod_core::ansatz::Lorentzian;
use rod_core::run::{CancelToken, Never};

fn run(cfg: &FullModelConfig) -> FullRun {
    simulate(cfg, &mut Never, &CancelToken::new()).unwrap()
}

/// (t, mu, eps) of every `every`-th sample.
fn mu_eps(run: &FullRun, every: usize) -> Vec<(f64, f64, f64)> {
    let frames: Vec<Samples> = run
        .samples
        .iter()
        .step_by(every)
        .map(|s| {
            Samples::with_weights(run.s_internal.clone(), s.kappa.clone(), run.weights.clone())
        })
        .collect::<Result<_, _>>()
        .unwrap();
    let ansatz = Lorentzian::new(1.2).unwrap();
    let fits = project_series(&ansatz, &frames, &ProjectOptions::default());
    run.samples
        .iter()
        .step_by(every)
        .zip(fits)
        .map(|(s, f)| {
            let f = f.expect("a single bend");
            assert!(f.converged);
            (s.t, f.params[0], f.params[1])
        })
        .collect()
}

#[test]
fn both_paper_scenarios_run_to_the_end_with_their_energy_balance() {
    for cfg in [
        FullModelConfig::unfolding(),
        FullModelConfig::bend_propagation(),
    ] {
        let r = run(&cfg);
        assert_eq!(r.stop.id(), "completed", "{}", r.stop.detail());
        assert!((r.t_reached - cfg.t_end).abs() < 1e-12);
        assert_eq!(
            r.samples.len(),
            (cfg.t_end / cfg.output_interval).round() as usize + 1
        );
        // Energy balance at every sample. The residual is the splitting's own energy error,
        // O(dt^2); the bound is 1e-4 of E(0), while the booked dissipation is more than half of
        // E(0) (checked), so a bookkeeping error of 0.02 % of it would fail the test.
        let first = &r.samples[0];
        let e0 = first.energy();
        let last = r.samples.last().unwrap();
        assert!(
            last.dissipated > 0.5 * e0,
            "dissipated {} of E0 {e0}",
            last.dissipated
        );
        for s in &r.samples {
            let res = s.balance_residual(first);
            assert!(
                res.abs() < 1e-4 * e0,
                "t = {}: residual {res} J, E0 = {e0} J",
                s.t
            );
            assert!(s.dissipated_damping >= 0.0 && s.dissipated_drag >= -1e-15);
        }
        if !cfg.activation.is_none() {
            assert!(last.muscle_work > 0.1 * e0);
        } else {
            assert!(last.muscle_work.abs() < 1e-300, "no activation, no work");
        }
    }
}

#[test]
fn bend_propagation_is_converged_in_dt() {
    let coarse = run(&FullModelConfig::bend_propagation());
    let fine = run(&FullModelConfig::bend_propagation().with_stepper(Default::default(), 2.5e-6));
    assert_eq!(coarse.samples.len(), fine.samples.len());
    let a = mu_eps(&coarse, 10);
    let b = mu_eps(&fine, 10);
    let (mut dmu, mut deps) = (0.0f64, 0.0f64);
    for ((t, m1, e1), (t2, m2, e2)) in a.iter().zip(&b) {
        assert!((t - t2).abs() < 1e-12);
        dmu = dmu.max((m1 - m2).abs());
        deps = deps.max(((e1 - e2) / e2).abs());
    }
    println!("max |d mu| = {dmu:.3e} m, max |d eps|/eps = {deps:.3e}");
    assert!(dmu < 1e-4, "mu differs by {dmu} m");
    assert!(deps < 5e-3, "eps differs by {deps}");
}

#[test]
fn trajectory_is_second_order_in_dt_with_everything_on() {
    // Bend propagation over 0.2 s (drag, literal damping, muscle wave): the largest node
    // distance between runs at dt, dt/2, dt/4 shrinks by ~4 per halving (the damping is exact in
    // the kick, the drag uses the predicted mid-kick velocity, the activation the stage time).
    let runs: Vec<FullRun> = [4e-5, 2e-5, 1e-5]
        .iter()
        .map(|&dt| {
            run(&FullModelConfig::bend_propagation()
                .with_stepper(Default::default(), dt)
                .with_t_end(0.2))
        })
        .collect();
    let dist = |a: &FullRun, b: &FullRun| {
        let mut d = 0.0f64;
        for (sa, sb) in a.samples.iter().zip(&b.samples) {
            for i in 0..sa.x.len() {
                d = d.max(((sa.x[i] - sb.x[i]).powi(2) + (sa.y[i] - sb.y[i]).powi(2)).sqrt());
            }
        }
        d
    };
    let d1 = dist(&runs[0], &runs[1]);
    let d2 = dist(&runs[1], &runs[2]);
    let order = (d1 / d2).log2();
    println!(
        "node distance {d1:.3e} m (4e-5 vs 2e-5), {d2:.3e} m (2e-5 vs 1e-5): order {order:.2}"
    );
    assert!(order > 1.7, "order {order}");
}
