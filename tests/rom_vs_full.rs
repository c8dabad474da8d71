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

use scenario::{compare, RunOptions, Scenario};

#[test]
fn rom_mu_tracks_projected_full_model() {
    let sc = Scenario::builtin("bend-propagation").unwrap();
    let c = compare(&sc, &RunOptions::default()).unwrap();
    assert_eq!(c.rom.stop.id(), "completed");
    assert_eq!(
        c.full.stop.id(),
        "completed",
        "full run stopped at {}",
        c.full.t_reached
    );
    for t in [0.25, 0.5, 0.75, 1.0] {
        let f = c.full.sample_near(t).unwrap();
        let r = c.rom.sample_near(t).unwrap();
        assert!((f.t - t).abs() < 1e-9 && (r.t - t).abs() < 1e-9);
        eprintln!(
            "t = {t}: mu full {:.4} rom {:.4} (d {:.2} mm), eps full {:.2} rom {:.2}",
            f.mu,
            r.mu,
            (r.mu - f.mu) * 1e3,
            f.eps,
            r.eps
        );
        assert!(
            (r.mu - f.mu).abs() <= 5e-3,
            "t = {t}: mu ROM {} vs projected full {}",
            r.mu,
            f.mu
        );
        assert!(f.eps.is_finite() && r.eps > 0.0);
    }
    // Every sample of the full run was projected.
    assert_eq!(
        c.full.samples.iter().filter(|s| !s.mu.is_finite()).count(),
        0
    );
}
