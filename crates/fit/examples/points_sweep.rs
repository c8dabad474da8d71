//! Accuracy of the two reconstruction methods on synthetic arms (the table in the fit notes):
//! worst relative error of mu and eps over 20 seeds per cell, k = 1.65 fixed, theta0 = 0.3,
//! L = 0.2 m.
//!
//! Run: `cargo run --release -p fit --example points_sweep`

use fit::synthetic::labeled_points;
use fit::{fit_points, FitError, Gain, Method, PointsOptions};

fn main() -> Result<(), FitError> {
    println!("n,sigma_m,eps,mu,model_mu_err,model_eps_err,spline_mu_err,spline_eps_err");
    let mut seed = 0;
    for &(n, sigma) in &[(24, 5e-4), (12, 5e-4), (40, 5e-4), (24, 2e-4), (24, 1e-3)] {
        for &eps in &[20.0, 44.3, 100.0] {
            for &mu in &[0.06, 0.124] {
                let mut w = [0.0f64; 4];
                for _ in 0..20 {
                    seed += 1;
                    let pts = labeled_points(mu, eps, 1.65, 0.3, 0.2, n, sigma, seed)?;
                    let o = PointsOptions {
                        gain: Gain::Fixed(1.65),
                        ..Default::default()
                    };
                    let m = fit_points(&pts, &o)?;
                    let s = fit_points(
                        &pts,
                        &PointsOptions {
                            method: Method::Spline,
                            ..o
                        },
                    )?;
                    let e = [
                        (m.mu - mu).abs() / mu,
                        (m.eps - eps).abs() / eps,
                        (s.mu - mu).abs() / mu,
                        (s.eps - eps).abs() / eps,
                    ];
                    for i in 0..4 {
                        w[i] = w[i].max(e[i]);
                    }
                }
                println!(
                    "{n},{sigma:e},{eps},{mu},{:.4},{:.4},{:.4},{:.4}",
                    w[0], w[1], w[2], w[3]
                );
            }
        }
    }
    Ok(())
}
