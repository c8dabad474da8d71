//! `bendprop fit curvature` and `bendprop fit points`: the fit crate on user files.

use crate::csv_in::Table;
use crate::error::{CliError, CliResult};
use crate::output::{num, write_atomic, FIT_HEADER};
use clap::{Args, ValueEnum};
use fit::{FitResult, ProjectOptions, Samples};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian, LorentzianGain};
use std::path::{Path, PathBuf};

/// Gain used when neither `--k` nor `--fit-k` is given (the paper's simulations).
pub const DEFAULT_K: f64 = 1.2;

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

/// One profile read from a file: time (None for a single profile), rows, first line.
struct Profile {
    t: Option<f64>,
    s: Vec<f64>,
    kappa: Vec<f64>,
    first_row: usize,
    line: usize,
}

// Exact float equality is intended: grid values and frame times are keys, compared with
// the values they were written from.
#[allow(clippy::float_cmp)]
fn read_profiles(path: &Path) -> CliResult<(Table, Vec<Profile>)> {
    let tab = Table::read(path)?;
    let has_t = tab.index("t").is_some();
    let cs = tab.require("s")?;
    let ck = tab.require("kappa")?;
    let ct = tab.index("t");
    if tab.rows.is_empty() {
        return Err(CliError::input(path, Some(1), None, "no data rows"));
    }
    let mut profiles: Vec<Profile> = Vec::new();
    for r in 0..tab.rows.len() {
        let t = match ct {
            Some(c) => Some(tab.num(r, c)?),
            None => None,
        };
        let s = tab.num(r, cs)?;
        let k = tab.num(r, ck)?;
        let new = match profiles.last() {
            None => true,
            Some(p) => has_t && p.t != t,
        };
        if new {
            if let (Some(p), Some(tn)) = (profiles.last(), t) {
                if p.t.is_some_and(|tp| tn < tp) {
                    return Err(tab.err(
                        r,
                        ct,
                        format!(
                            "times must not decrease: t = {tn} after t = {}",
                            p.t.unwrap_or(0.0)
                        ),
                    ));
                }
            }
            profiles.push(Profile {
                t,
                s: Vec::new(),
                kappa: Vec::new(),
                first_row: r,
                line: tab.lines[r],
            });
        }
        let p = profiles.last_mut().expect("just pushed");
        if let Some(&prev) = p.s.last() {
            if s <= prev {
                return Err(tab.err(
                    r,
                    Some(cs),
                    format!("s must increase strictly within a profile: {s} after {prev}"),
                ));
            }
        }
        if s < 0.0 {
            return Err(tab.err(r, Some(cs), format!("arc length must be >= 0, got {s}")));
        }
        p.s.push(s);
        p.kappa.push(k);
    }
    for p in &profiles {
        if p.s.len() < 4 {
            return Err(tab.err(
                p.first_row,
                Some(cs),
                format!(
                    "too few points: the profile{} has {} samples, need at least 4",
                    p.t.map(|t| format!(" at t = {t}")).unwrap_or_default(),
                    p.s.len()
                ),
            ));
        }
    }
    Ok((tab, profiles))
}

fn fit_row(t: Option<f64>, r: &Result<(f64, f64, f64, f64), String>) -> String {
    let ts = t.map(num).unwrap_or_default();
    match r {
        Ok((mu, eps, k, res)) => format!(
            "{ts},{},{},{},{}\n",
            num(*mu),
            num(*eps),
            num(*k),
            num(*res)
        ),
        Err(_) => format!("{ts},NaN,NaN,NaN,NaN\n"),
    }
}

/// `bendprop fit curvature`.
pub fn curvature(a: &CurvatureArgs) -> CliResult<i32> {
    let k = a.gain.fixed()?;
    let (_tab, profiles) = read_profiles(&a.file)?;
    let mut frames = Vec::with_capacity(profiles.len());
    for p in &profiles {
        frames.push(
            Samples::new(p.s.clone(), p.kappa.clone())
                .map_err(|e| CliError::input(&a.file, Some(p.line), None, e.to_string()))?,
        );
    }
    let opts = ProjectOptions::default();
    let results: Vec<Result<(f64, f64, f64, f64), String>> = match k {
        Some(k) => {
            let ans = Lorentzian::new(k).map_err(|e| CliError::usage("--k", e.to_string()))?;
            fit::project_series(&ans, &frames, &opts)
                .into_iter()
                .map(|r| to_row2(r, k))
                .collect()
        }
        None => fit::project_series(&LorentzianGain, &frames, &opts)
            .into_iter()
            .map(to_row3)
            .collect(),
    };
    let mut text = String::from(FIT_HEADER);
    text.push('\n');
    let mut failed = 0;
    for (p, r) in profiles.iter().zip(&results) {
        if let Err(e) = r {
            failed += 1;
            eprintln!(
                "bendprop: warning: {}{}: {e}",
                a.file.display(),
                p.t.map(|t| format!(", profile t = {t}"))
                    .unwrap_or_default()
            );
        }
        text.push_str(&fit_row(p.t, r));
    }
    if failed == profiles.len() {
        return Err(CliError::Run(format!(
            "{}: no profile could be fitted",
            a.file.display()
        )));
    }
    match &a.out {
        Some(path) => write_atomic(path, text.as_bytes())?,
        None => crate::output::print_stdout(&text)?,
    }
    Ok(0)
}

fn to_row2(r: Result<FitResult<2>, fit::FitError>, k: f64) -> Result<(f64, f64, f64, f64), String> {
    match r {
        Ok(f) if f.converged => Ok((f.params[0], f.params[1], k, f.residual_rms)),
        Ok(f) => Err(format!("did not converge ({:?})", f.stop)),
        Err(e) => Err(e.to_string()),
    }
}

fn to_row3(r: Result<FitResult<3>, fit::FitError>) -> Result<(f64, f64, f64, f64), String> {
    match r {
        Ok(f) if f.converged => Ok((f.params[0], f.params[1], f.params[2], f.residual_rms)),
        Ok(f) => Err(format!("did not converge ({:?})", f.stop)),
        Err(e) => Err(e.to_string()),
    }
}

/// Labeled points of one frame.
pub struct Frame {
    /// Frame time [s].
    pub t: f64,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
    /// Row index of the first point.
    pub first_row: usize,
    /// 1-based line of the first point.
    pub line: usize,
}

/// Reads `t,x,y` frames (consecutive rows with equal t), validating every cell.
// Exact float equality is intended: grid values and frame times are keys, compared with
// the values they were written from.
#[allow(clippy::float_cmp)]
pub fn read_frames(path: &Path) -> CliResult<(Table, Vec<Frame>)> {
    let tab = Table::read(path)?;
    let ct = tab.require("t")?;
    let cx = tab.require("x")?;
    let cy = tab.require("y")?;
    if tab.rows.is_empty() {
        return Err(CliError::input(path, Some(1), None, "no data rows"));
    }
    let mut frames: Vec<Frame> = Vec::new();
    for r in 0..tab.rows.len() {
        let t = tab.num(r, ct)?;
        let x = tab.num(r, cx)?;
        let y = tab.num(r, cy)?;
        if frames.last().map_or(true, |f| f.t != t) {
            if let Some(f) = frames.last() {
                if t < f.t {
                    return Err(tab.err(
                        r,
                        Some(ct),
                        format!("times must not decrease: t = {t} after t = {}", f.t),
                    ));
                }
            }
            frames.push(Frame {
                t,
                x: Vec::new(),
                y: Vec::new(),
                first_row: r,
                line: tab.lines[r],
            });
        }
        let f = frames.last_mut().expect("just pushed");
        if let (Some(&px), Some(&py)) = (f.x.last(), f.y.last()) {
            if px == x && py == y {
                return Err(tab.err(
                    r,
                    Some(cx),
                    format!("point ({x}, {y}) repeats the previous point of the frame"),
                ));
            }
        }
        f.x.push(x);
        f.y.push(y);
    }
    for f in &frames {
        if f.x.len() < 4 {
            return Err(tab.err(
                f.first_row,
                Some(ct),
                format!(
                    "too few points: frame t = {} has {} points, need at least 4",
                    f.t,
                    f.x.len()
                ),
            ));
        }
    }
    Ok((tab, frames))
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
    crate::figures::check_png(a.png)?;
    let (_tab, frames) = read_frames(&a.file)?;
    let code = crate::models::fit_points_frames(
        &frames,
        k,
        a.length,
        a.method == MethodArg::Spline,
        &a.out,
        &a.file,
    )?;
    let fig = reconstruction_figure(&frames, a.method, &a.out)?;
    crate::figures::write_figure(&a.out.join("reconstruction.svg"), &fig, a.png)?;
    Ok(code)
}

/// At most `max` indices of `0..n`, evenly spread, first and last included.
fn evenly_chosen(n: usize, max: usize) -> Vec<usize> {
    if n <= max || max < 2 {
        return (0..n.min(max)).collect();
    }
    (0..max)
        .map(|i| ((i * (n - 1)) as f64 / (max - 1) as f64).round() as usize)
        .collect()
}

/// Frames shown in `reconstruction.svg`.
pub const FIGURE_FRAMES: usize = 4;

/// The reconstruction figure of `fit points`, drawn from the files just written to `out`
/// (fit.csv, curvature.csv, shape.csv: the figure shows exactly what the files hold) and the
/// labeled points; frames without a reconstruction (NaN row in fit.csv) are left out.
fn reconstruction_figure(
    frames: &[Frame],
    method: MethodArg,
    out: &Path,
) -> CliResult<crate::figures::ReconstructionFig> {
    let fit_tab = Table::read(&out.join("fit.csv"))?;
    let curv_tab = Table::read(&out.join("curvature.csv"))?;
    let shape_tab = Table::read(&out.join("shape.csv"))?;
    let col = |t: &Table, names: &[&str]| -> CliResult<Vec<usize>> {
        names.iter().map(|n| t.require(n)).collect()
    };
    let fc = col(&fit_tab, &["t", "mu", "eps", "k", "residual_rms"])?;
    let cc = col(&curv_tab, &["t", "s", "kappa"])?;
    let sc = col(&shape_tab, &["t", "s", "x", "y"])?;
    // Rows are keyed by the t cell's text: every file writes t with the same `num`.
    let rows_of = |t: &Table, c: usize, key: &str| -> Vec<usize> {
        (0..t.rows.len()).filter(|&r| t.rows[r][c] == key).collect()
    };
    let mut done = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let key = num(f.t);
        let Some(&r) = rows_of(&fit_tab, fc[0], &key).first() else {
            continue;
        };
        if fit_tab.rows[r][fc[1]] == "NaN" {
            continue;
        }
        done.push((i, r, key));
    }
    let shown = evenly_chosen(done.len(), FIGURE_FRAMES);
    let mut figs = Vec::with_capacity(shown.len());
    for &d in &shown {
        let (i, r, key) = &done[d];
        let f = &frames[*i];
        let (mu, eps, k, residual_rms) = (
            fit_tab.num(*r, fc[1])?,
            fit_tab.num(*r, fc[2])?,
            fit_tab.num(*r, fc[3])?,
            fit_tab.num(*r, fc[4])?,
        );
        let ans = Lorentzian::new(k).map_err(|e| CliError::Run(e.to_string()))?;
        let mut kappa = Vec::new();
        let mut phi = Vec::new();
        for rr in rows_of(&curv_tab, cc[0], key) {
            let s = curv_tab.num(rr, cc[1])?;
            kappa.push((s, curv_tab.num(rr, cc[2])?));
            phi.push((s, ans.value(s, &[mu, eps])));
        }
        let mut centreline = Vec::new();
        for rr in rows_of(&shape_tab, sc[0], key) {
            centreline.push((shape_tab.num(rr, sc[2])?, shape_tab.num(rr, sc[3])?));
        }
        figs.push(crate::figures::ReconFrame {
            t: f.t,
            points: f.x.iter().copied().zip(f.y.iter().copied()).collect(),
            centreline,
            kappa,
            phi,
            mu,
            eps,
            k,
            residual_rms,
        });
    }
    let how = match method {
        MethodArg::Model => "model method: kappa(s) is the fitted phi, solid and dashed coincide",
        MethodArg::Spline => "spline method: kappa(s) of the smoothing spline, projected onto phi",
    };
    let which = if done.len() > shown.len() {
        format!(
            "{} of {} reconstructed frames, evenly chosen",
            shown.len(),
            done.len()
        )
    } else if done.len() == 1 {
        "1 frame".to_string()
    } else {
        format!("{} frames", done.len())
    };
    let failed = frames.len() - done.len();
    let note = if failed > 0 {
        format!(", {failed} frame(s) not reconstructed")
    } else {
        String::new()
    };
    Ok(crate::figures::ReconstructionFig {
        title: format!("fit points ({how}): {which}{note}"),
        frames: figs,
    })
}
