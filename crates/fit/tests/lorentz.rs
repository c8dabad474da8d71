//! The fixed/fitted-gain front end, synthetic arms, and the straight-arm outcome of the points
//! fit.

use fit::synthetic::labeled_points;
use fit::{
    fit_points, project_lorentz, project_lorentz_series, FitError, Gain, PointsOptions,
    ProjectOptions, Samples,
};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};

fn samples(mu: f64, eps: f64, k: f64) -> Samples {
    let s: Vec<f64> = (0..80).map(|i| 0.2 * i as f64 / 79.0).collect();
    let a = Lorentzian { k };
    let kap = s.iter().map(|&x| a.value(x, &[mu, eps])).collect();
    Samples::new(s, kap).unwrap()
}

#[test]
fn fixed_and_fitted_gain() {
    let smp = samples(0.07, 60.0, 1.65);
    let o = ProjectOptions::default();
    let f = project_lorentz(&smp, Gain::Fixed(1.65), &o, None).unwrap();
    assert!(
        (f.mu - 0.07).abs() < 1e-10 && (f.eps - 60.0).abs() < 1e-8 && (f.k - 1.65).abs() < 1e-15
    );
    let g = project_lorentz(&smp, Gain::Fit, &o, None).unwrap();
    assert!(
        (g.k - 1.65).abs() < 1e-8 && (g.eps - 60.0).abs() < 1e-7,
        "{g:?}"
    );
    // A wrong fixed gain: the fit compensates with eps and reports the misfit.
    let w = project_lorentz(&smp, Gain::Fixed(1.2), &o, None).unwrap();
    assert!(w.residual_rms > 1.0 && w.converged, "{w:?}");
    let e = project_lorentz(&smp, Gain::Fixed(-1.0), &o, None).unwrap_err();
    assert!(matches!(e, FitError::BadOption { field: "k", .. }), "{e}");
}

#[test]
fn series_front_end() {
    let frames: Vec<Samples> = (0..20)
        .map(|i| samples(0.05 + 0.005 * i as f64, 40.0 + i as f64, 1.2))
        .collect();
    for gain in [Gain::Fixed(1.2), Gain::Fit] {
        let rs = project_lorentz_series(&frames, gain, &ProjectOptions::default());
        for (i, r) in rs.iter().enumerate() {
            let r = r.as_ref().unwrap();
            assert!((r.mu - (0.05 + 0.005 * i as f64)).abs() < 1e-9, "{r:?}");
            assert!((r.eps - (40.0 + i as f64)).abs() < 1e-6, "{r:?}");
        }
    }
}

#[test]
fn synthetic_arm_is_seeded_and_fits() {
    let a = labeled_points(0.124, 44.3, 1.65, 0.0, 0.2, 24, 5e-4, 42).unwrap();
    let b = labeled_points(0.124, 44.3, 1.65, 0.0, 0.2, 24, 5e-4, 42).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.len(), 24);
    let r = fit_points(
        &a,
        &PointsOptions {
            gain: Gain::Fixed(1.65),
            ..Default::default()
        },
    )
    .unwrap();
    assert!((r.mu - 0.124).abs() < 0.05 * 0.124 && (r.eps - 44.3).abs() < 0.08 * 44.3);
    assert!(!r.at_bound);
    let e = labeled_points(0.1, -1.0, 1.2, 0.0, 0.2, 24, 0.0, 1).unwrap_err();
    assert!(matches!(e, FitError::Rod(_)), "{e}");
}

/// A straight arm holds no bend: the model fit flags it (a parameter on its bound).
#[test]
fn straight_arm_is_flagged() {
    let pts: Vec<(f64, f64)> = (0..20)
        .map(|i| {
            let s = 0.2 * i as f64 / 19.0;
            (s * 0.8, s * 0.6 + 1e-4 * (i as f64 * 2.3).sin())
        })
        .collect();
    let r = fit_points(&pts, &PointsOptions::default()).unwrap();
    assert!(r.at_bound, "{:?}", (r.mu, r.eps, r.theta0, r.residual_rms));
}

/// One result per frame, in order, each warm-started from the last converged frame: equal to
/// the chained single-frame calls (cargo-mutants: `-> vec![]` survived).
#[test]
fn the_series_is_the_chained_single_frame_projections() {
    let frames: Vec<Samples> = [(0.05, 80.0), (0.06, 75.0), (0.07, 70.0)]
        .iter()
        .map(|&(m, e)| samples(m, e, 1.2))
        .collect();
    let o = ProjectOptions::default();
    let series = project_lorentz_series(&frames, Gain::Fit, &o);
    assert_eq!(series.len(), frames.len());
    let mut prev = None;
    for (f, r) in frames.iter().zip(&series) {
        let want = project_lorentz(f, Gain::Fit, &o, prev).unwrap();
        let got = r.as_ref().unwrap();
        assert_eq!(got, &want);
        prev = Some([want.mu, want.eps, want.k]);
    }
    assert!(project_lorentz_series(&[], Gain::Fit, &o).is_empty());
}
