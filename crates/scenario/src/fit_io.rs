//! The fit on files: reading curvature profiles (`s,kappa` or `t,s,kappa`) and labelled
//! centreline points (`t,x,y`), projecting or reconstructing them with the `fit` crate, and the
//! `t,mu,eps,k,residual_rms` output (interface.md "Input files of fit").

use crate::csv::Table;
use crate::error::{Result, ScenarioError};
use crate::write::{ensure_dir, num, write_atomic, CURVATURE_HEADER, FIT_HEADER, SHAPE_HEADER};
use fit::{FitResult, ProjectOptions, Samples};
use rayon::prelude::*;
use rod_core::ansatz::{Lorentzian, LorentzianGain};
use std::path::Path;

/// Gain used when neither a fixed gain nor `fit k` is asked for (the paper's simulations).
pub const DEFAULT_K: f64 = 1.2;

/// One curvature profile read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Time [s] (None for a single profile without a `t` column).
    pub t: Option<f64>,
    /// Arc lengths [m], strictly increasing.
    pub s: Vec<f64>,
    /// Curvature [1/m].
    pub kappa: Vec<f64>,
    /// 1-based line of the first row.
    pub line: usize,
}

/// Minimum samples of a profile and points of a frame.
pub const MIN_POINTS: usize = 4;

/// Reads `s,kappa` (one profile) or `t,s,kappa` (consecutive rows with equal t form a
/// profile; t non-decreasing). Errors name the file, line and column.
// Exact float equality is intended: frame times are keys compared with the values read.
#[allow(clippy::float_cmp)]
pub fn read_profiles(path: &Path) -> Result<Vec<Profile>> {
    let tab = Table::read(path)?;
    let cs = tab.require("s")?;
    let ck = tab.require("kappa")?;
    let ct = tab.index("t");
    if tab.rows.is_empty() {
        return Err(ScenarioError::input(
            Some(path),
            Some(1),
            None,
            "no data rows",
        ));
    }
    let mut profiles: Vec<(Profile, usize)> = Vec::new();
    for r in 0..tab.rows.len() {
        let t = match ct {
            Some(c) => Some(tab.num(r, c)?),
            None => None,
        };
        let s = tab.num(r, cs)?;
        let k = tab.num(r, ck)?;
        let new = match profiles.last() {
            None => true,
            Some((p, _)) => ct.is_some() && p.t != t,
        };
        if new {
            if let (Some((p, _)), Some(tn)) = (profiles.last(), t) {
                if let Some(tp) = p.t {
                    if tn < tp {
                        return Err(tab.err(
                            r,
                            ct,
                            format!("times must not decrease: t = {tn} after t = {tp}"),
                        ));
                    }
                }
            }
            profiles.push((
                Profile {
                    t,
                    s: Vec::new(),
                    kappa: Vec::new(),
                    line: tab.lines[r],
                },
                r,
            ));
        }
        let (p, _) = profiles.last_mut().expect("just pushed");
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
    for (p, first_row) in &profiles {
        if p.s.len() < MIN_POINTS {
            return Err(tab.err(
                *first_row,
                Some(cs),
                format!(
                    "too few points: the profile{} has {} samples, need at least {MIN_POINTS}",
                    p.t.map(|t| format!(" at t = {t}")).unwrap_or_default(),
                    p.s.len()
                ),
            ));
        }
    }
    Ok(profiles.into_iter().map(|(p, _)| p).collect())
}

/// One row of the fit output: (mu [m], eps [1/m], k [-], residual_rms) or why it failed.
pub type FitRow = std::result::Result<(f64, f64, f64, f64), String>;

fn to_row2(r: std::result::Result<FitResult<2>, fit::FitError>, k: f64) -> FitRow {
    match r {
        Ok(f) if f.converged => Ok((f.params[0], f.params[1], k, f.residual_rms)),
        Ok(f) => Err(format!("did not converge ({:?})", f.stop)),
        Err(e) => Err(e.to_string()),
    }
}

fn to_row3(r: std::result::Result<FitResult<3>, fit::FitError>) -> FitRow {
    match r {
        Ok(f) if f.converged => Ok((f.params[0], f.params[1], f.params[2], f.residual_rms)),
        Ok(f) => Err(format!("did not converge ({:?})", f.stop)),
        Err(e) => Err(e.to_string()),
    }
}

/// Projects each profile onto phi(s; mu, eps) with the fixed gain `k` (> 0), or onto
/// (mu, eps, k) when `k` is None; trapezoid weights from the s samples, profiles warm-started
/// in order.
pub fn fit_profiles(profiles: &[Profile], k: Option<f64>) -> Result<Vec<FitRow>> {
    let mut frames = Vec::with_capacity(profiles.len());
    for p in profiles {
        frames.push(
            Samples::new(p.s.clone(), p.kappa.clone())
                .map_err(|e| ScenarioError::input(None, Some(p.line), None, e.to_string()))?,
        );
    }
    let opts = ProjectOptions::default();
    Ok(match k {
        Some(k) => {
            let ans = Lorentzian::new(k).map_err(|e| ScenarioError::field("k", e.to_string()))?;
            fit::project_series(&ans, &frames, &opts)
                .into_iter()
                .map(|r| to_row2(r, k))
                .collect()
        }
        None => fit::project_series(&LorentzianGain, &frames, &opts)
            .into_iter()
            .map(to_row3)
            .collect(),
    })
}

/// The fit output text (header `t,mu,eps,k,residual_rms`; t empty for a single profile, NaN
/// fields for a failed row).
pub fn fit_csv(times: &[Option<f64>], rows: &[FitRow]) -> String {
    let mut text = String::from(FIT_HEADER);
    text.push('\n');
    for (t, r) in times.iter().zip(rows) {
        let ts = t.map(num).unwrap_or_default();
        match r {
            Ok((mu, eps, k, res)) => text.push_str(&format!(
                "{ts},{},{},{},{}\n",
                num(*mu),
                num(*eps),
                num(*k),
                num(*res)
            )),
            Err(_) => text.push_str(&format!("{ts},NaN,NaN,NaN,NaN\n")),
        }
    }
    text
}

/// Labelled points of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame time [s].
    pub t: f64,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
    /// 1-based line of the first point.
    pub line: usize,
}

/// Reads `t,x,y` frames (consecutive rows with equal t, base first; t non-decreasing; a point
/// may not repeat the previous one). Errors name the file, line and column.
// Exact float equality is intended: frame times are keys compared with the values read.
#[allow(clippy::float_cmp)]
pub fn read_frames(path: &Path) -> Result<Vec<Frame>> {
    let tab = Table::read(path)?;
    let ct = tab.require("t")?;
    let cx = tab.require("x")?;
    let cy = tab.require("y")?;
    if tab.rows.is_empty() {
        return Err(ScenarioError::input(
            Some(path),
            Some(1),
            None,
            "no data rows",
        ));
    }
    let mut frames: Vec<(Frame, usize)> = Vec::new();
    for r in 0..tab.rows.len() {
        let t = tab.num(r, ct)?;
        let x = tab.num(r, cx)?;
        let y = tab.num(r, cy)?;
        if frames.last().is_none_or(|(f, _)| f.t != t) {
            if let Some((f, _)) = frames.last() {
                if t < f.t {
                    return Err(tab.err(
                        r,
                        Some(ct),
                        format!("times must not decrease: t = {t} after t = {}", f.t),
                    ));
                }
            }
            frames.push((
                Frame {
                    t,
                    x: Vec::new(),
                    y: Vec::new(),
                    line: tab.lines[r],
                },
                r,
            ));
        }
        let (f, _) = frames.last_mut().expect("just pushed");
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
    for (f, first_row) in &frames {
        if f.x.len() < MIN_POINTS {
            return Err(tab.err(
                *first_row,
                Some(ct),
                format!(
                    "too few points: frame t = {} has {} points, need at least {MIN_POINTS}",
                    f.t,
                    f.x.len()
                ),
            ));
        }
    }
    Ok(frames.into_iter().map(|(f, _)| f).collect())
}

/// The reconstruction of every frame (in parallel; results in frame order).
pub fn fit_frames(
    frames: &[Frame],
    opts: &fit::PointsOptions,
) -> Vec<std::result::Result<fit::PointsFit, fit::FitError>> {
    frames
        .par_iter()
        .map(|f| {
            let pts: Vec<(f64, f64)> = f.x.iter().copied().zip(f.y.iter().copied()).collect();
            fit::fit_points(&pts, opts)
        })
        .collect()
}

/// What [`write_points_dir`] reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointsSummary {
    /// Frames reconstructed.
    pub reconstructed: usize,
    /// Warnings, one per frame that needs one (bound reached, not converged, failed).
    pub warnings: Vec<String>,
}

/// Writes `DIR/fit.csv` (a NaN row for a frame that failed), `DIR/curvature.csv` and
/// `DIR/shape.csv` of the reconstructions; an error if no frame could be reconstructed.
pub fn write_points_dir(
    dir: &Path,
    frames: &[Frame],
    results: &[std::result::Result<fit::PointsFit, fit::FitError>],
    source: &Path,
) -> Result<PointsSummary> {
    write_points_dir_of(dir, frames, results, source, None)
}

/// [`write_points_dir`] for the frames of one `individual` of a multi-animal file: fit.csv
/// gains a last column `individual` holding its name (header
/// `t,mu,eps,k,residual_rms,individual`); `None` writes exactly what [`write_points_dir`]
/// writes.
pub fn write_points_dir_of(
    dir: &Path,
    frames: &[Frame],
    results: &[std::result::Result<fit::PointsFit, fit::FitError>],
    source: &Path,
    individual: Option<&str>,
) -> Result<PointsSummary> {
    // A name with a comma or a quote is quoted as CSV.
    let tail = match individual {
        None => String::new(),
        Some(n) if n.contains([',', '"']) => format!(",\"{}\"", n.replace('"', "\"\"")),
        Some(n) => format!(",{n}"),
    };
    let mut fit_csv = match individual {
        None => format!("{FIT_HEADER}\n"),
        Some(_) => format!("{FIT_HEADER},individual\n"),
    };
    let mut curv = format!("{CURVATURE_HEADER}\n");
    let mut shape = format!("{SHAPE_HEADER}\n");
    let mut sum = PointsSummary::default();
    for (f, r) in frames.iter().zip(results) {
        let t = num(f.t);
        match r {
            Ok(p) => {
                sum.reconstructed += 1;
                if p.at_bound {
                    sum.warnings.push(format!(
                        "{}, frame t = {}: a parameter ended on its bound (the points do not \
                         hold one bend inside the arm)",
                        source.display(),
                        f.t
                    ));
                }
                if !p.converged {
                    sum.warnings.push(format!(
                        "{}, frame t = {}: the solver did not converge",
                        source.display(),
                        f.t
                    ));
                }
                fit_csv.push_str(&format!(
                    "{t},{},{},{},{}{tail}\n",
                    num(p.mu),
                    num(p.eps),
                    num(p.k),
                    num(p.residual_rms)
                ));
                for i in 0..p.s.len() {
                    curv.push_str(&format!("{t},{},{}\n", num(p.s[i]), num(p.kappa[i])));
                    shape.push_str(&format!(
                        "{t},{},{},{}\n",
                        num(p.s[i]),
                        num(p.x[i]),
                        num(p.y[i])
                    ));
                }
            }
            Err(e) => {
                sum.warnings.push(format!(
                    "{}, frame t = {} (line {}): {e}",
                    source.display(),
                    f.t,
                    f.line
                ));
                fit_csv.push_str(&format!("{t},NaN,NaN,NaN,NaN{tail}\n"));
            }
        }
    }
    if sum.reconstructed == 0 {
        return Err(ScenarioError::Failed(format!(
            "{}: no frame could be reconstructed",
            source.display()
        )));
    }
    ensure_dir(dir)?;
    write_atomic(&dir.join("curvature.csv"), curv.as_bytes())?;
    write_atomic(&dir.join("shape.csv"), shape.as_bytes())?;
    write_atomic(&dir.join("fit.csv"), fit_csv.as_bytes())?;
    Ok(sum)
}
