//! `bendprop fit curvature` and `bendprop fit points`: the fit on user files
//! (`scenario::fit_io` does the work).

use crate::error::{CliError, CliResult};
use clap::{Args, ValueEnum};
use scenario::fit_io::{self, DEFAULT_K};
use scenario::write::Staging;
use std::path::PathBuf;

/// Gain options shared by both fits.
#[derive(Args, Debug, Clone)]
pub struct GainArgs {
    /// Fixed gain k of phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2) [-] (default 1.2).
    #[arg(
        long,
        value_name = "GAIN",
        conflicts_with = "fit_k",
        allow_hyphen_values = true
    )]
    pub k: Option<f64>,
    /// Fit the gain k as a third parameter.
    #[arg(long)]
    pub fit_k: bool,
}

impl GainArgs {
    /// The fixed gain (validated), or None with `--fit-k`.
    pub fn fixed(&self) -> CliResult<Option<f64>> {
        if self.fit_k {
            return Ok(None);
        }
        let k = self.k.unwrap_or(DEFAULT_K);
        if !(k.is_finite() && k > 0.0) {
            return Err(CliError::usage(
                "--k",
                format!("gain must be finite and > 0, got {k}"),
            ));
        }
        Ok(Some(k))
    }
}

/// `fit curvature` arguments.
#[derive(Args, Debug, Clone)]
pub struct CurvatureArgs {
    /// CSV with header `s,kappa` (one profile) or `t,s,kappa` (one profile per t).
    pub file: PathBuf,
    #[command(flatten)]
    pub gain: GainArgs,
    /// Output CSV (default: stdout); header t,mu,eps,k,residual_rms.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
}

/// Reconstruction method of `fit points`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodArg {
    /// Fit the ansatz's centreline to the points (default; recovers eps to ~1 %).
    Model,
    /// Smoothing spline -> curvature -> projection (for profiles the ansatz cannot describe).
    Spline,
}

/// `fit points` arguments.
#[derive(Args, Debug, Clone)]
pub struct PointsArgs {
    /// CSV with header `t,x,y`: labeled centreline points of each frame, base first.
    pub file: PathBuf,
    #[command(flatten)]
    pub gain: GainArgs,
    /// Arc length L of the arm [m].
    #[arg(
        long,
        default_value_t = 0.2,
        value_name = "L",
        allow_hyphen_values = true
    )]
    pub length: f64,
    /// Reconstruction method.
    #[arg(long, value_enum, default_value_t = MethodArg::Model)]
    pub method: MethodArg,
    /// Output folder: fit.csv, curvature.csv, shape.csv, reconstruction.svg.
    #[arg(long, default_value = "out/fit-points", value_name = "DIR")]
    pub out: PathBuf,
    /// Also write reconstruction.png (needs the cargo feature `png`).
    #[arg(long)]
    pub png: bool,
}

/// `bendprop fit curvature`.
pub fn curvature(a: &CurvatureArgs) -> CliResult<i32> {
    let k = a.gain.fixed()?;
    let profiles = fit_io::read_profiles(&a.file)?;
    let rows = fit_io::fit_profiles(&profiles, k).map_err(|e| e.in_file(&a.file))?;
    let mut failed = 0;
    for (p, r) in profiles.iter().zip(&rows) {
        if let Err(e) = r {
            failed += 1;
            eprintln!(
                "bendprop: warning: {}{}: {e}",
                a.file.display(),
                p.t.map(|t| format!(", profile t = {t}"))
                    .unwrap_or_default()
            );
        }
    }
    if failed == profiles.len() {
        return Err(scenario::ScenarioError::Failed(format!(
            "{}: no profile could be fitted",
            a.file.display()
        ))
        .into());
    }
    let times: Vec<Option<f64>> = profiles.iter().map(|p| p.t).collect();
    let text = fit_io::fit_csv(&times, &rows);
    match &a.out {
        Some(path) => scenario::write::write_atomic(path, text.as_bytes())?,
        None => crate::print_stdout(&text)?,
    }
    Ok(0)
}

/// `bendprop fit points`.
pub fn points(a: &PointsArgs) -> CliResult<i32> {
    let k = a.gain.fixed()?;
    if !(a.length.is_finite() && a.length > 0.0) {
        return Err(CliError::usage(
            "--length",
            format!("arm length must be finite and > 0 m, got {}", a.length),
        ));
    }
    scenario::figures::check_png(a.png)?;
    let frames = fit_io::read_frames(&a.file)?;
    for f in &frames {
        let pts: Vec<(f64, f64)> = f.x.iter().copied().zip(f.y.iter().copied()).collect();
        fit::points::check_length(&pts, a.length).map_err(|e| {
            let why = match e {
                fit::FitError::BadOption { reason, .. } => reason.to_string(),
                other => other.to_string(),
            };
            CliError::usage(
                "--length",
                format!(
                    "L = {:?} m: {why} (frame t = {} s, line {} of {})",
                    a.length,
                    f.t,
                    f.line,
                    a.file.display()
                ),
            )
        })?;
    }
    let staging = Staging::begin(&a.out)?;
    let method = match a.method {
        MethodArg::Model => fit::Method::Model,
        MethodArg::Spline => fit::Method::Spline,
    };
    let opts = fit::PointsOptions {
        length: a.length,
        gain: match k {
            Some(k) => fit::Gain::Fixed(k),
            None => fit::Gain::Fit,
        },
        method,
        ..fit::PointsOptions::default()
    };
    let results = fit_io::fit_frames(&frames, &opts);
    let sum = fit_io::write_points_dir(staging.path(), &frames, &results, &a.file)?;
    for w in &sum.warnings {
        eprintln!("bendprop: warning: {w}");
    }
    eprintln!(
        "bendprop: fit points: {} of {} frames reconstructed -> {}",
        sum.reconstructed,
        frames.len(),
        a.out.display()
    );
    let fig = scenario::figures::reconstruction_figure(&frames, method, staging.path())?;
    scenario::figures::write_figure(&staging.path().join("reconstruction.svg"), &fig, a.png)?;
    staging.commit()?;
    Ok(0)
}
