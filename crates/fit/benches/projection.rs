//! Cost of the curvature projection (criterion).
//!
//! The headline profile (shared with `benches/peers/scipy_fit.py`): n = 100 uniform samples on
//! [0, 0.2] m of kappa_i = 1.2 * 40 / (1 + (40 (s_i - 0.1))^2) + 0.5 sin(37 i) [1/m], trapezoid
//! weights, fitted with fixed k = 1.2 from the warm start (mu, eps) = (0.101, 40.4) (a
//! neighbouring frame of a time series) and from the automatic guess. Also: k fitted, a batch
//! of 10,000 such profiles (shifted bends) in parallel, and one labeled-points frame.

use criterion::{criterion_group, criterion_main, Criterion};
use fit::{
    fit_points, project, project_batch, Gain, Method, PointsOptions, ProjectOptions, Samples,
};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian, LorentzianGain};
use std::hint::black_box;

fn profile(n: usize, mu: f64, eps: f64) -> Samples {
    let s: Vec<f64> = (0..n).map(|i| 0.2 * i as f64 / (n - 1) as f64).collect();
    let kap = s
        .iter()
        .enumerate()
        .map(|(i, &x)| 1.2 * eps / (1.0 + (eps * (x - mu)).powi(2)) + 0.5 * (37.0 * i as f64).sin())
        .collect();
    Samples::new(s, kap).expect("valid samples")
}

fn bench_single(c: &mut Criterion) {
    let smp = profile(100, 0.1, 40.0);
    let a = Lorentzian { k: 1.2 };
    let o = ProjectOptions::default();
    let mut g = c.benchmark_group("project-100");
    g.bench_function("warm", |b| {
        b.iter(|| project(&a, black_box(&smp), &o, Some([0.101, 40.4])).expect("fit"))
    });
    g.bench_function("cold", |b| {
        b.iter(|| project(&a, black_box(&smp), &o, None).expect("fit"))
    });
    g.bench_function("warm-fit-k", |b| {
        b.iter(|| {
            project(
                &LorentzianGain,
                black_box(&smp),
                &o,
                Some([0.101, 40.4, 1.21]),
            )
            .expect("fit")
        })
    });
    let r = project(&a, &smp, &o, Some([0.101, 40.4])).expect("fit");
    eprintln!(
        "warm fit: mu {:.6} eps {:.4} iterations {} residual {:.4}",
        r.params[0], r.params[1], r.iterations, r.residual_rms
    );
    g.finish();
}

fn bench_batch(c: &mut Criterion) {
    let frames: Vec<Samples> = (0..10_000)
        .map(|j| {
            let t = j as f64 / 9999.0;
            profile(100, 0.03 + 0.14 * t, 20.0 + 60.0 * t)
        })
        .collect();
    let a = Lorentzian { k: 1.2 };
    let o = ProjectOptions::default();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.bench_function("10000-profiles-parallel", |b| {
        b.iter(|| project_batch(&a, black_box(&frames), &o))
    });
    g.finish();
}

fn bench_points(c: &mut Criterion) {
    // 24 points from the paper's first frame (k = 1.65, mu = 0.124, eps = 44.3), no noise.
    let a = Lorentzian { k: 1.65 };
    let q = [0.124, 44.3];
    let s: Vec<f64> = (0..24).map(|i| 0.2 * i as f64 / 23.0).collect();
    let angle = |x: f64| a.angle(x, &q);
    let c0 =
        rod_core::kinematics::centreline_from_curvature(|x| a.value(x, &q), Some(&angle), 0.0, &s)
            .expect("centreline");
    let pts: Vec<(f64, f64)> =
        c0.x.iter()
            .zip(&c0.y)
            .enumerate()
            .map(|(i, (x, y))| {
                (
                    x + 3e-4 * (11.0 * i as f64).sin(),
                    y + 3e-4 * (7.0 * i as f64).cos(),
                )
            })
            .collect();
    let mut g = c.benchmark_group("points-24");
    let o = PointsOptions {
        gain: Gain::Fixed(1.65),
        ..Default::default()
    };
    g.bench_function("model", |b| {
        b.iter(|| fit_points(black_box(&pts), &o).expect("fit"))
    });
    let o2 = PointsOptions {
        method: Method::Spline,
        ..o
    };
    g.bench_function("spline", |b| {
        b.iter(|| fit_points(black_box(&pts), &o2).expect("fit"))
    });
    g.finish();
}

criterion_group!(benches, bench_single, bench_batch, bench_points);
criterion_main!(benches);
