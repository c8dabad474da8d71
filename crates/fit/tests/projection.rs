//! Projection onto the Lorentzian: exact recovery, noise, warm starts, non-bends, bad input.

mod common;

use common::{grid, Rng};
use fit::{
    parameter_covariance, project, project_batch, project_series, project_warm, FitError, NotABend,
    ProjectOptions, Samples,
};
use proptest::prelude::*;
use rod_core::ansatz::{AffineCurvature, CurvatureAnsatz, Lorentzian, LorentzianGain};
use rod_core::quadrature::CompositeGauss;

const L0: f64 = 0.2;

fn lorentz_samples(n: usize, mu: f64, eps: f64, k: f64) -> Samples {
    let s = grid(n, L0);
    let a = Lorentzian { k };
    let kap = s.iter().map(|&x| a.value(x, &[mu, eps])).collect();
    Samples::new(s, kap).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Samples of phi(s; mu, eps) with fixed k are fitted back to 1e-8 relative from the
    /// automatic initial guess.
    #[test]
    fn exact_recovery_fixed_k(mu in 0.001..0.199f64, eps in 1.0..500.0f64, k in 0.5..2.0f64) {
        let smp = lorentz_samples(100, mu, eps, k);
        let r = project(&Lorentzian { k }, &smp, &ProjectOptions::default(), None).unwrap();
        prop_assert!(r.converged, "{r:?}");
        prop_assert!(rel(r.params[0], mu) < 1e-8, "mu {} vs {mu}", r.params[0]);
        prop_assert!(rel(r.params[1], eps) < 1e-8, "eps {} vs {eps}", r.params[1]);
    }

    /// The same with the gain k fitted as a third parameter.
    #[test]
    fn exact_recovery_fit_k(mu in 0.001..0.199f64, eps in 1.0..500.0f64, k in 0.5..2.0f64) {
        let smp = lorentz_samples(100, mu, eps, k);
        let r = project(&LorentzianGain, &smp, &ProjectOptions::default(), None).unwrap();
        prop_assert!(r.converged, "{r:?}");
        prop_assert!(rel(r.params[0], mu) < 1e-8, "mu {} vs {mu}", r.params[0]);
        prop_assert!(rel(r.params[1], eps) < 1e-8, "eps {} vs {eps}", r.params[1]);
        prop_assert!(rel(r.params[2], k) < 1e-8, "k {} vs {k}", r.params[2]);
    }

    /// A warm start within three bend widths in mu (|dmu| <= 3 / eps, at most 0.05 m) and a
    /// factor 2 in eps recovers the bend. (Farther away, plain Levenberg-Marquardt can stop in
    /// a local minimum: `a_far_warm_start_can_miss_and_project_warm_falls_back`.) xtol 1e-12
    /// so that the check is the basin, not the default termination precision (with the
    /// default 1e-10, 1 start in 231,000 of a grid over this box ends at 1.4e-8).
    #[test]
    fn exact_recovery_from_warm_start(
        mu in 0.02..0.18f64, eps in 5.0..200.0f64, widths in -3.0..3.0f64, feps in 0.5..2.0f64
    ) {
        let smp = lorentz_samples(100, mu, eps, 1.2);
        let dmu = (widths / eps).clamp(-0.05, 0.05);
        let r = project(&Lorentzian { k: 1.2 }, &smp, &tight(),
            Some([mu + dmu, eps * feps])).unwrap();
        prop_assert!(r.converged);
        prop_assert!(rel(r.params[0], mu) < 1e-8 && rel(r.params[1], eps) < 1e-8, "{r:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// `project_warm` (a warm start with the cold-start fallback, what `project_series` and
    /// the full-run projection use) recovers from anywhere within 0.05 m in mu and a factor 2
    /// in eps, up to ten widths of the sharpest bend here (the cases that used to converge to
    /// a spike: `warm_starts_that_converged_to_a_spike`).
    #[test]
    fn project_warm_recovers_from_anywhere_in_the_box(
        mu in 0.02..0.18f64, eps in 5.0..200.0f64, dmu in -0.05..0.05f64, feps in 0.5..2.0f64
    ) {
        let smp = lorentz_samples(100, mu, eps, 1.2);
        let r = project_warm(&Lorentzian { k: 1.2 }, &smp, &tight(),
            Some([mu + dmu, eps * feps])).unwrap();
        prop_assert!(r.converged);
        prop_assert!(rel(r.params[0], mu) < 1e-8 && rel(r.params[1], eps) < 1e-8, "{r:?}");
    }
}

/// Default options with LM's step tolerance at 1e-12 (default 1e-10).
fn tight() -> ProjectOptions {
    let mut o = ProjectOptions::default();
    o.lm.xtol = 1e-12;
    o
}

/// The case a CI run's proptest found (2026-12-18): a sharp bend (eps = 180.3 1/m, width
/// 5.5 mm) started 7.9 widths away, outside the arm (mu0 = -0.008 m, eps0 = 322 1/m). Plain
/// `project` stops in a local minimum that explains a third of the profile and says so
/// (`NotABend::Unexplained`) rather than returning a wrong bend; `project_warm` refits from
/// the automatic guess and recovers it.
#[test]
fn a_far_warm_start_can_miss_and_project_warm_falls_back() {
    let (mu, eps) = (0.035897288389906364, 180.2837597610706);
    let start = [mu - 0.04386001568676962, eps * 1.787960026342393];
    let smp = lorentz_samples(100, mu, eps, 1.2);
    let a = Lorentzian { k: 1.2 };
    // Never a silently wrong fit: either the bend itself or the refusal.
    match project(&a, &smp, &ProjectOptions::default(), Some(start)) {
        Err(FitError::NotABend(NotABend::Unexplained { explained })) => {
            assert!(explained < 0.5, "explained {explained}");
        }
        Ok(r) => assert!(
            rel(r.params[0], mu) < 1e-8 && rel(r.params[1], eps) < 1e-8,
            "{r:?}"
        ),
        Err(other) => panic!("{other:?}"),
    }
    let r = project_warm(&a, &smp, &ProjectOptions::default(), Some(start)).unwrap();
    assert!(r.converged);
    assert!(
        rel(r.params[0], mu) < 1e-8 && rel(r.params[1], eps) < 1e-8,
        "{r:?}"
    );
}

/// Gauss nodes with Gauss weights: the discrete objective is the integral, recovery is exact.
#[test]
fn gauss_weights_recover() {
    let cg = CompositeGauss::new(0.0, L0, 10, 8).unwrap();
    let a = Lorentzian { k: 1.65 };
    let q = [0.124, 44.3];
    let kap: Vec<f64> = cg.nodes().iter().map(|&s| a.value(s, &q)).collect();
    let smp = Samples::with_weights(cg.nodes().to_vec(), kap, cg.weights().to_vec()).unwrap();
    let r = project(&a, &smp, &ProjectOptions::default(), None).unwrap();
    assert!(
        rel(r.params[0], q[0]) < 1e-10 && rel(r.params[1], q[1]) < 1e-10,
        "{r:?}"
    );
}

/// The weighted objective approximates the paper's integral: a non-Lorentzian profile projected
/// from a fine trapezoid grid and from Gauss nodes gives the same (mu, eps) to the quadrature
/// error.
#[test]
fn objective_is_the_integral() {
    let f = |s: f64| 60.0 * (-((s - 0.08) / 0.02).powi(2)).exp() + 5.0 * s;
    let a = Lorentzian { k: 1.2 };
    let s = grid(2001, L0);
    let fine = Samples::new(s.clone(), s.iter().map(|&x| f(x)).collect()).unwrap();
    let cg = CompositeGauss::new(0.0, L0, 20, 8).unwrap();
    let gauss = Samples::with_weights(
        cg.nodes().to_vec(),
        cg.nodes().iter().map(|&x| f(x)).collect(),
        cg.weights().to_vec(),
    )
    .unwrap();
    let o = ProjectOptions::default();
    let r1 = project(&a, &fine, &o, None).unwrap();
    let r2 = project(&a, &gauss, &o, None).unwrap();
    assert!(r1.converged && r2.converged);
    // Trapezoid error O(h^2 f'') with h = 1e-4 m: relative ~1e-6.
    assert!(rel(r1.params[0], r2.params[0]) < 1e-5, "{r1:?} {r2:?}");
    assert!(rel(r1.params[1], r2.params[1]) < 1e-5, "{r1:?} {r2:?}");
}

/// Gaussian noise of known sigma: the scatter of (mu, eps) matches the linearised covariance
/// sigma^2 (J^T W J)^-1 (J^T W^2 J) (J^T W J)^-1, every error is within 5 predicted standard
/// deviations, and the residual RMS matches sigma (1 - N/n)^(1/2).
#[test]
fn noise_matches_linearised_covariance() {
    let (mu, eps, k) = (0.1, 40.0, 1.2);
    let n = 100;
    let sigma = 2.0; // 1/m, peak k eps = 48 1/m
    let a = Lorentzian { k };
    let clean = lorentz_samples(n, mu, eps, k);
    let cov = parameter_covariance(&a, &clean, &[mu, eps], sigma).unwrap();
    let (sd_mu, sd_eps) = (cov[0][0].sqrt(), cov[1][1].sqrt());
    let mut rng = Rng::new(7);
    let trials = 400;
    let (mut v_mu, mut v_eps, mut rms) = (0.0, 0.0, 0.0);
    let mut noisy = clean.clone();
    for _ in 0..trials {
        let kap: Vec<f64> = clean
            .kappa()
            .iter()
            .map(|v| v + sigma * rng.normal())
            .collect();
        noisy.set_kappa(&kap).unwrap();
        let r = project(&a, &noisy, &ProjectOptions::default(), None).unwrap();
        assert!(r.converged);
        let (dm, de) = (r.params[0] - mu, r.params[1] - eps);
        assert!(
            dm.abs() < 5.0 * sd_mu && de.abs() < 5.0 * sd_eps,
            "{dm} {de}"
        );
        v_mu += dm * dm;
        v_eps += de * de;
        rms += r.residual_rms;
    }
    let (v_mu, v_eps, rms) = (
        v_mu / trials as f64,
        v_eps / trials as f64,
        rms / trials as f64,
    );
    // 400 trials: the sample variance has relative standard deviation sqrt(2/400) = 0.07.
    let (r_mu, r_eps) = (v_mu / cov[0][0], v_eps / cov[1][1]);
    assert!((0.75..1.33).contains(&r_mu), "var mu ratio {r_mu}");
    assert!((0.75..1.33).contains(&r_eps), "var eps ratio {r_eps}");
    let expect = sigma * (1.0 - 2.0 / n as f64).sqrt();
    eprintln!(
        "noise: sd_mu {sd_mu:.3e} m, sd_eps {sd_eps:.3e} 1/m, var ratios {r_mu:.3} {r_eps:.3}, \
         rms {rms:.4} vs {expect:.4}"
    );
    assert!(rel(rms, expect) < 0.02, "rms {rms} vs {expect}");
    // The bound in numbers (stated in the notes): sd_mu ~ 0.4 mm, sd_eps ~ 1.5 1/m.
    assert!(sd_mu < 1e-3 && sd_eps < 3.0, "{sd_mu} {sd_eps}");
}

/// A time series of moving bends: warm-started projections recover every frame.
#[test]
fn series_warm_start() {
    let frames: Vec<Samples> = (0..50)
        .map(|i| {
            let t = i as f64 / 49.0;
            lorentz_samples(100, 0.04 + 0.12 * t, 30.0 + 40.0 * t, 1.2)
        })
        .collect();
    let a = Lorentzian { k: 1.2 };
    let rs = project_series(&a, &frames, &ProjectOptions::default());
    for (i, r) in rs.iter().enumerate() {
        let r = r.as_ref().unwrap();
        let t = i as f64 / 49.0;
        assert!(r.converged);
        assert!(rel(r.params[0], 0.04 + 0.12 * t) < 1e-8);
        assert!(rel(r.params[1], 30.0 + 40.0 * t) < 1e-8);
    }
    let rb = project_batch(&a, &frames, &ProjectOptions::default());
    for (x, y) in rs.iter().zip(&rb) {
        let (x, y) = (x.as_ref().unwrap(), y.as_ref().unwrap());
        assert!(rel(x.params[0], y.params[0]) < 1e-8 && rel(x.params[1], y.params[1]) < 1e-8);
    }
}

#[test]
fn flat_profile_is_not_a_bend() {
    let s = grid(50, L0);
    let smp = Samples::new(s, vec![0.0; 50]).unwrap();
    let e = project(
        &Lorentzian { k: 1.2 },
        &smp,
        &ProjectOptions::default(),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, FitError::NotABend(NotABend::Flat { .. })),
        "{e}"
    );
}

#[test]
fn negative_profile_is_not_a_bend() {
    let smp = lorentz_samples(60, 0.1, 30.0, 1.2);
    let neg: Vec<f64> = smp.kappa().iter().map(|v| -v).collect();
    let smp = Samples::new(smp.s().to_vec(), neg).unwrap();
    let e = project(&LorentzianGain, &smp, &ProjectOptions::default(), None).unwrap_err();
    assert!(
        matches!(e, FitError::NotABend(NotABend::NonPositive { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("-kappa"));
}

#[test]
fn two_bumps_are_not_a_bend() {
    let s = grid(100, L0);
    let a = Lorentzian { k: 1.2 };
    let kap: Vec<f64> = s
        .iter()
        .map(|&x| a.value(x, &[0.05, 60.0]) + 0.7 * a.value(x, &[0.15, 60.0]))
        .collect();
    let smp = Samples::new(s, kap).unwrap();
    let e = project(&a, &smp, &ProjectOptions::default(), None).unwrap_err();
    match e {
        FitError::NotABend(NotABend::MultiplePeaks { peaks }) => {
            assert_eq!(peaks.len(), 2);
            assert!((peaks[0].0 - 0.05).abs() < 3e-3 && (peaks[1].0 - 0.15).abs() < 3e-3);
        }
        other => panic!("{other}"),
    }
    // With the shape check off, the fit runs and reports how little it explains.
    let o = ProjectOptions {
        check_shape: false,
        ..Default::default()
    };
    let r = project(&a, &smp, &o, None).unwrap();
    assert!(r.explained < 0.9, "{r:?}");
}

#[test]
fn pure_noise_is_not_a_bend() {
    let mut rng = Rng::new(3);
    let s = grid(100, L0);
    let kap: Vec<f64> = s.iter().map(|_| rng.normal()).collect();
    let smp = Samples::new(s, kap).unwrap();
    let e = project(
        &Lorentzian { k: 1.2 },
        &smp,
        &ProjectOptions::default(),
        None,
    )
    .unwrap_err();
    assert!(matches!(e, FitError::NotABend(_)), "{e}");
}

/// A small noisy bend is still a bend.
#[test]
fn noisy_bend_is_a_bend() {
    let mut rng = Rng::new(5);
    let clean = lorentz_samples(100, 0.12, 50.0, 1.2);
    let kap: Vec<f64> = clean
        .kappa()
        .iter()
        .map(|v| v + 3.0 * rng.normal())
        .collect();
    let smp = Samples::new(clean.s().to_vec(), kap).unwrap();
    let r = project(
        &Lorentzian { k: 1.2 },
        &smp,
        &ProjectOptions::default(),
        None,
    )
    .unwrap();
    assert!(r.converged && (r.params[0] - 0.12).abs() < 2e-3, "{r:?}");
}

#[test]
fn bad_input_is_named() {
    let e = Samples::new(vec![0.0, 0.1, f64::NAN], vec![1.0, 2.0, 3.0]).unwrap_err();
    assert!(
        matches!(
            e,
            FitError::NotFinite {
                field: "s",
                index: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = Samples::new(vec![0.0, 0.1, 0.2], vec![1.0, f64::INFINITY, 3.0]).unwrap_err();
    assert!(
        matches!(
            e,
            FitError::NotFinite {
                field: "kappa",
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = Samples::new(vec![0.0, 0.2, 0.1], vec![1.0, 2.0, 3.0]).unwrap_err();
    assert!(matches!(e, FitError::NotIncreasing { index: 2, .. }), "{e}");
    assert!(e.to_string().contains("s[2] = 0.1"), "{e}");
    let e = Samples::new(vec![0.0, 0.1, 0.1], vec![1.0, 2.0, 3.0]).unwrap_err();
    assert!(matches!(e, FitError::NotIncreasing { index: 2, .. }), "{e}");
    let e = Samples::new(vec![0.0], vec![1.0]).unwrap_err();
    assert!(matches!(e, FitError::TooFewPoints { got: 1, .. }), "{e}");
    let e = Samples::new(vec![0.0, 0.1], vec![1.0]).unwrap_err();
    assert!(matches!(e, FitError::LengthMismatch { .. }), "{e}");
    let e = Samples::with_weights(vec![0.0, 0.1], vec![1.0, 2.0], vec![0.1, -1.0]).unwrap_err();
    assert!(matches!(e, FitError::BadWeight { index: 1, .. }), "{e}");
    // Fewer samples than parameters.
    let smp = Samples::new(vec![0.0, 0.1], vec![1.0, 2.0]).unwrap();
    let e = project(&LorentzianGain, &smp, &ProjectOptions::default(), None).unwrap_err();
    assert!(
        matches!(
            e,
            FitError::TooFewPoints {
                got: 2,
                need: 3,
                ..
            }
        ),
        "{e}"
    );
    // Non-finite initial guess.
    let smp = lorentz_samples(20, 0.1, 30.0, 1.2);
    let e = project(
        &Lorentzian { k: 1.2 },
        &smp,
        &ProjectOptions::default(),
        Some([f64::NAN, 1.0]),
    )
    .unwrap_err();
    assert!(
        matches!(e, FitError::BadParameter { name: "mu", .. }),
        "{e}"
    );
}

/// Any ansatz: the affine family is fitted exactly (one Gauss-Newton step), no shape check.
#[test]
fn generic_ansatz_affine() {
    let s = grid(30, L0);
    let kap: Vec<f64> = s.iter().map(|&x| -3.0 + 40.0 * x).collect();
    let smp = Samples::new(s, kap).unwrap();
    let r = project(&AffineCurvature, &smp, &ProjectOptions::default(), None).unwrap();
    assert!(r.converged);
    assert!(
        (r.params[0] + 3.0).abs() < 1e-10 && (r.params[1] - 40.0).abs() < 1e-9,
        "{r:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Bends centred just beyond the base or the tip (a monotone tail on the arm) are
    /// recovered too, from the automatic guess.
    #[test]
    fn recovery_of_centre_outside_the_arm(
        mu in prop_oneof![-0.04..-0.001f64, 0.201..0.24f64],
        eps in 10.0..200.0f64,
    ) {
        let smp = lorentz_samples(100, mu, eps, 1.2);
        let r = project(&Lorentzian { k: 1.2 }, &smp, &ProjectOptions::default(), None).unwrap();
        prop_assert!(r.converged, "{r:?}");
        prop_assert!((r.params[0] - mu).abs() < 1e-8 * L0, "mu {} vs {mu}", r.params[0]);
        prop_assert!(rel(r.params[1], eps) < 1e-7, "eps {} vs {eps}", r.params[1]);
    }
}

/// The warm starts random seeds of `project_warm_recovers_from_anywhere_in_the_box` found
/// (2026-12-18, 3 in about 1100 runs of 200 cases): plain LM from them converges to a spike
/// (eps ~ 5000 1/m) that explains 0.50-0.57 of the profile, just above `min_explained`, and
/// `project_warm` used to return it. It now refits from the automatic guess below
/// (1 + min_explained) / 2 explained, and recovers the bend.
#[test]
fn warm_starts_that_converged_to_a_spike() {
    let cases = [
        (
            0.026765363391589487,
            191.2067656680157,
            -0.032881968043353554,
            1.4330591459201363,
        ),
        (
            0.16352188062464795,
            167.7338072573178,
            0.04460003715802404,
            1.2689614627764063,
        ),
        (
            0.1782177745152102,
            188.53856072593044,
            -0.039190139778405506,
            1.3354511911428901,
        ),
    ];
    let mut misses = Vec::new();
    for (mu, eps, dmu, feps) in cases {
        let smp = lorentz_samples(100, mu, eps, 1.2);
        let r = project_warm(
            &Lorentzian { k: 1.2 },
            &smp,
            &tight(),
            Some([mu + dmu, eps * feps]),
        )
        .unwrap();
        if !(r.converged && rel(r.params[0], mu) < 1e-8 && rel(r.params[1], eps) < 1e-8) {
            misses.push((mu, eps, r.params));
        }
    }
    assert!(misses.is_empty(), "{misses:?}");
}
