//! Data for the reconstruction figure: a synthetic 20 cm arm holding the paper's first-frame
//! bend (k = 1.65, mu = 0.124 m, eps = 44.3 1/m, theta0 = 0), 24 labeled points with 0.5 mm
//! noise (seed 1), reconstructed by both methods.
//!
//! Run: `cargo run --release -p fit --example synthetic_arm -- OUT_DIR` (default
//! `out/fit-synthetic`). Writes `points.csv` (x,y), `truth.csv`, `model.csv` and `spline.csv`
//! (s,x,y,theta,kappa,kappa_model) and `fit.csv` (method,mu,eps,k,theta0,residual_rms).

use fit::synthetic::labeled_points;
use fit::{fit_points, Gain, Method, PointsFit, PointsOptions};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};
use std::fmt::Write as _;
use std::path::PathBuf;

fn curve_csv(f: &PointsFit) -> String {
    let mut out = String::from("s,x,y,theta,kappa,kappa_model\n");
    for i in 0..f.s.len() {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{}",
            f.s[i], f.x[i], f.y[i], f.theta[i], f.kappa[i], f.kappa_model[i]
        );
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/fit-synthetic".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let (mu, eps, k, th0, l) = (0.124, 44.3, 1.65, 0.0, 0.2);
    let pts = labeled_points(mu, eps, k, th0, l, 24, 5e-4, 1)?;
    let mut p = String::from("x,y\n");
    for (x, y) in &pts {
        let _ = writeln!(p, "{x},{y}");
    }
    std::fs::write(dir.join("points.csv"), p)?;
    // Truth: the noise-free centreline.
    let a = Lorentzian::new(k)?;
    let s: Vec<f64> = (0..201).map(|i| l * i as f64 / 200.0).collect();
    let angle = |x: f64| a.angle(x, &[mu, eps]);
    let c = rod_core::kinematics::centreline_from_curvature(
        |x| a.value(x, &[mu, eps]),
        Some(&angle),
        th0,
        &s,
    )?;
    let mut t = String::from("s,x,y,theta,kappa,kappa_model\n");
    for i in 0..s.len() {
        let kap = a.value(s[i], &[mu, eps]);
        let _ = writeln!(
            t,
            "{},{},{},{},{kap},{kap}",
            s[i], c.x[i], c.y[i], c.theta[i]
        );
    }
    std::fs::write(dir.join("truth.csv"), t)?;
    let o = PointsOptions {
        gain: Gain::Fixed(k),
        length: l,
        ..Default::default()
    };
    let m = fit_points(&pts, &o)?;
    let sp = fit_points(
        &pts,
        &PointsOptions {
            method: Method::Spline,
            ..o
        },
    )?;
    std::fs::write(dir.join("model.csv"), curve_csv(&m))?;
    std::fs::write(dir.join("spline.csv"), curve_csv(&sp))?;
    let mut f = String::from("method,mu,eps,k,theta0,residual_rms\n");
    let _ = writeln!(f, "truth,{mu},{eps},{k},{th0},");
    for (name, r) in [("model", &m), ("spline", &sp)] {
        let _ = writeln!(
            f,
            "{name},{},{},{},{},{}",
            r.mu, r.eps, r.k, r.theta0, r.residual_rms
        );
    }
    print!("{f}");
    std::fs::write(dir.join("fit.csv"), f)?;
    Ok(())
}
