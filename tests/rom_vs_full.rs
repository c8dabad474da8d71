//! Full Cosserat rod vs reduced-order model on the paper's bend propagation (Table I, damping
//! read literally): the full model's curvature, projected onto phi(s; mu, eps) with k = 1.2
//! (the paper's eq. fit-kappa, fit crate), against the ROM's own mu(t).
//!
//! Tolerance: |mu_ROM - mu_full| <= 5 mm at t = 0.25, 0.5, 0.75, 1.0 s. The issue quotes
//! independent references of the two models agreeing within 1-4 mm over this window; 5 mm
//! (2.5 % of L0) leaves a 1 mm margin above that and is still far below the bend travel
//! (mu goes from 40 mm to ~140 mm). eps is printed, not asserted: no independent reference
//! for its agreement is available (the two differ by ~10-20 %: the full rod is extensible and
//! shearable, and its curvature is not exactly a Lorentzian).

use bend_rom::{simulate_rom, RomConfig};
use cosserat_full::config::FullModelConfig;
use cosserat_full::simulate::simulate;
use fit::{project_lorentz, Gain, ProjectOptions, Samples};
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

#[test]
fn rom_mu_tracks_projected_full_model() {
    let stop = AtomicBool::new(false);
    let full = simulate(
        &FullModelConfig::bend_propagation(),
        &mut |_| ControlFlow::Continue(()),
        &stop,
    )
    .unwrap();
    let rom = simulate_rom(&RomConfig::paper_bend_propagation(), &stop).unwrap();
    assert_eq!(rom.stop.id(), "completed");
    let times = [0.25, 0.5, 0.75, 1.0];
    let idx = full.snapshot_indices(&times);
    assert_eq!(
        idx.len(),
        times.len(),
        "full run stopped at {}",
        full.t_reached
    );
    for (&t, &i) in times.iter().zip(&idx) {
        let s = &full.samples[i];
        let samples = Samples::with_weights(
            full.s_internal.clone(),
            s.kappa.clone(),
            full.weights.clone(),
        )
        .unwrap();
        let fitted =
            project_lorentz(&samples, Gain::Fixed(1.2), &ProjectOptions::default(), None).unwrap();
        let r = rom.sample_near(t).unwrap();
        let (mu_r, eps_r) = (r.q[0], r.q[1]);
        eprintln!(
            "t = {t}: mu full {:.4} rom {:.4} (d {:.2} mm), eps full {:.2} rom {:.2}",
            fitted.mu,
            mu_r,
            (mu_r - fitted.mu) * 1e3,
            fitted.eps,
            eps_r
        );
        assert!(
            (mu_r - fitted.mu).abs() <= 5e-3,
            "t = {t}: mu ROM {mu_r} vs projected full {}",
            fitted.mu
        );
        assert!(fitted.converged && eps_r > 0.0);
    }
}
