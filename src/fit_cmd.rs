//! `bendprop fit curvature` and `bendprop fit points`: the fit on user files
//! (`scenario::fit_io` does the work).

use crate::error::{CliError, CliResult};
use clap::{Args, ValueEnum};
use scenario::dlc::{read_dlc, DlcOptions, PixelScale};
use scenario::fit_io::{self, DEFAULT_K};
use scenario::write::Staging;
use scenario::ScenarioError;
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

/// Input format of `fit points`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormatArg {
    /// CSV with header `t,x,y` [s, m, m], the points of a frame base first.
    Long,
    /// DeepLabCut tracking CSV (scorer / [individuals /] bodyparts / coords header rows, x, y,
    /// likelihood per body part in pixels, one row per video frame).
    Dlc,
}

/// The flags of `--format dlc`.
#[derive(Args, Debug, Clone, Default)]
pub struct DlcArgs {
    /// dlc: body parts from base to tip, comma-separated (default: all, in file order).
    #[arg(long, value_delimiter = ',', value_name = "a,b,...")]
    pub bodyparts: Option<Vec<String>>,
    /// dlc: individual of a multi-animal file (default: the first).
    #[arg(long, value_name = "NAME")]
    pub individual: Option<String>,
    /// dlc: likelihood threshold in [0, 1]; points below it are dropped (default 0.6).
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    pub likelihood: Option<f64>,
    /// dlc: frames keeping fewer points, or without their base point, are skipped (default 4).
    #[arg(long, value_name = "N")]
    pub min_points: Option<usize>,
    /// dlc: pixel scale [m/px].
    #[arg(
        long,
        value_name = "M_PER_PX",
        allow_hyphen_values = true,
        conflicts_with = "calibrate"
    )]
    pub scale: Option<f64>,
    /// dlc: pixel scale from two image points [px] DIST_M metres apart.
    #[arg(long, value_name = "X1,Y1,X2,Y2,DIST_M", allow_hyphen_values = true)]
    pub calibrate: Option<String>,
    /// dlc: video frame rate [1/s]; frames are numbered from 0, t = frame / fps (default 30).
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub fps: Option<f64>,
    /// dlc: the file's y axis points down (image coordinates; default): y is flipped to y up.
    #[arg(long, conflicts_with = "y_up")]
    pub y_down: bool,
    /// dlc: the file's y axis already points up.
    #[arg(long)]
    pub y_up: bool,
}

impl DlcArgs {
    /// The first DeepLabCut flag given, if any.
    fn first_given(&self) -> Option<&'static str> {
        [
            (self.bodyparts.is_some(), "--bodyparts"),
            (self.individual.is_some(), "--individual"),
            (self.likelihood.is_some(), "--likelihood"),
            (self.min_points.is_some(), "--min-points"),
            (self.scale.is_some(), "--scale"),
            (self.calibrate.is_some(), "--calibrate"),
            (self.fps.is_some(), "--fps"),
            (self.y_down, "--y-down"),
            (self.y_up, "--y-up"),
        ]
        .into_iter()
        .find_map(|(given, flag)| given.then_some(flag))
    }

    /// The reader's options (a bad value names its flag).
    fn options(&self) -> CliResult<DlcOptions> {
        let scale = match (self.scale, &self.calibrate) {
            (Some(m), None) => PixelScale::MetresPerPixel(m),
            (None, Some(c)) => {
                let v: Vec<f64> = c
                    .split(',')
                    .map(|x| x.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .ok()
                    .filter(|v: &Vec<f64>| v.len() == 5)
                    .ok_or_else(|| {
                        CliError::usage(
                            "--calibrate",
                            format!("expected five numbers X1,Y1,X2,Y2,DIST_M (pixels, pixels, metres), got `{c}`"),
                        )
                    })?;
                PixelScale::Calibration {
                    a: [v[0], v[1]],
                    b: [v[2], v[3]],
                    distance: v[4],
                }
            }
            _ => {
                return Err(CliError::usage(
                    "--scale/--calibrate",
                    "--format dlc reads pixels: give the scale, --scale M_PER_PX or --calibrate X1,Y1,X2,Y2,DIST_M",
                ))
            }
        };
        let mut o = DlcOptions::new(scale);
        o.bodyparts = self.bodyparts.clone();
        o.individual = self.individual.clone();
        o.likelihood = self.likelihood.unwrap_or(o.likelihood);
        o.min_points = self.min_points.unwrap_or(o.min_points);
        o.fps = self.fps.unwrap_or(o.fps);
        o.y_down = !self.y_up;
        o.validate().map_err(flag_error)?;
        Ok(o)
    }
}

/// A library error about an option (`min_points`) as a usage error of its flag
/// (`--min-points`); other errors unchanged.
fn flag_error(e: ScenarioError) -> CliError {
    match e {
        ScenarioError::Input {
            file: None,
            line: None,
            field: Some(f),
            msg,
        } => CliError::usage(format!("--{}", f.replace('_', "-")), msg),
        e => e.into(),
    }
}

/// `fit points` arguments.
#[derive(Args, Debug, Clone)]
pub struct PointsArgs {
    /// Labelled points: CSV with header `t,x,y` (base first), or a DeepLabCut CSV with
    /// `--format dlc`.
    pub file: PathBuf,
    /// Input format.
    #[arg(long, value_enum, default_value_t = FormatArg::Long)]
    pub format: FormatArg,
    #[command(flatten)]
    pub dlc: DlcArgs,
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
    let (frames, dlc) = match a.format {
        FormatArg::Long => {
            if let Some(flag) = a.dlc.first_given() {
                return Err(CliError::usage(
                    flag,
                    "applies to DeepLabCut files only: add --format dlc",
                ));
            }
            (fit_io::read_frames(&a.file)?, None)
        }
        FormatArg::Dlc => {
            let d = read_dlc(&a.file, &a.dlc.options()?).map_err(flag_error)?;
            (d.to_fit_frames(), Some(d))
        }
    };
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
    let individual = dlc.as_ref().and_then(|d| d.individual.as_deref());
    let sum = fit_io::write_points_dir_of(staging.path(), &frames, &results, &a.file, individual)?;
    if let Some(d) = &dlc {
        eprintln!("bendprop: {}: {}", a.file.display(), d.report());
    }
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
