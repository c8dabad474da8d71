//! Animations of run folders (`bendprop animate`): the arm moving through the shape
//! snapshots of a run, coloured by the activation u(s, t), as an animated GIF and, on request,
//! an animated SVG that a browser plays (SMIL).
//!
//! One frame per shape snapshot (`shape.csv`; denser `snapshot_times` give smoother motion),
//! the activation from the folder's `scenario.toml`, the time and (mu, eps) of each run from
//! `states.csv` (the sample nearest to the snapshot), fixed axes with equal scaling over every
//! frame of every run. Given the two folders of a `compare` pair, the full rod (coloured by u)
//! and the ROM (a red centreline) are overlaid; a run that stopped before the other keeps its
//! last shape, marked as stopped.
//!
//! Frames are drawn by plotters into an RGB buffer (the embedded DejaVu Sans font, no system
//! library) and encoded by the pure-Rust `gif` crate with one fixed global palette (the
//! colour map in 64 levels, 48 greys, the model colours and a 5 x 5 x 5 colour cube); a pixel
//! that did not change since the previous frame is written transparent, so the file holds
//! mostly what moves. The static parts (axes, colour bar, title, the initial shape in light
//! grey) are drawn once.
//!
//! ```no_run
//! use scenario::animate::Animation;
//! let a = Animation::from_dirs(&["out/demo/rom".into(), "out/demo/full".into()])?;
//! a.write_gif(std::path::Path::new("out/demo/arm.gif"), 20.0, &mut |_, _| {})?;
//! # Ok::<(), scenario::ScenarioError>(())
//! ```

use crate::csv::Table;
use crate::error::{Result, ScenarioError};
use crate::figures::{register_fonts, viridis, FULL_COLOR, ROM_COLOR};
use crate::run::Model;
use crate::schema::Scenario;
use crate::write::write_atomic;
use drag_muscle::{Activation, ActivationLaw};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Default playback rate [frames/s].
pub const DEFAULT_FPS: f64 = 20.0;
/// Largest playback rate [frames/s]: GIF delays are whole centiseconds, and browsers slow
/// down delays below 2 cs.
pub const MAX_FPS: f64 = 50.0;
/// Frame size [px].
pub const SIZE: (u32, u32) = (720, 540);
/// Levels of the activation colour map (u is drawn quantised to these).
pub const U_LEVELS: usize = 64;

/// One shape snapshot of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeFrame {
    /// Time [s].
    pub t: f64,
    /// Arc length of each point [m].
    pub s: Vec<f64>,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
}

/// What an animation needs from one run folder.
#[derive(Debug, Clone)]
pub struct ArmRun {
    /// The folder.
    pub dir: PathBuf,
    /// The model (from `summary.json`; `None` if it does not say).
    pub model: Option<Model>,
    /// The resolved scenario of the run (`scenario.toml`).
    pub scenario: Scenario,
    /// Shape snapshots in time order (`shape.csv`).
    pub frames: Vec<ShapeFrame>,
    /// (t [s], mu [m], eps [1/m]) of every output sample (`states.csv`).
    pub states: Vec<(f64, f64, f64)>,
}

fn not_a_run(dir: &Path, what: &str) -> ScenarioError {
    ScenarioError::input(
        Some(dir),
        None,
        None,
        format!(
            "{what}: not a run folder written by simulate, compare or demo (each holds \
             shape.csv, states.csv and scenario.toml)"
        ),
    )
}

// Exact float equality is intended: snapshot times are keys compared with the values read.
#[allow(clippy::float_cmp)]
fn read_shapes(path: &Path) -> Result<Vec<ShapeFrame>> {
    let tab = Table::read(path)?;
    let c: Vec<usize> = ["t", "s", "x", "y"]
        .iter()
        .map(|n| tab.require(n))
        .collect::<Result<_>>()?;
    let mut out: Vec<ShapeFrame> = Vec::new();
    for r in 0..tab.rows.len() {
        let t = tab.num(r, c[0])?;
        if out.last().is_none_or(|f| f.t != t) {
            if let Some(f) = out.last() {
                if t < f.t {
                    return Err(tab.err(
                        r,
                        Some(c[0]),
                        format!("snapshot times must increase: t = {t} after t = {}", f.t),
                    ));
                }
            }
            out.push(ShapeFrame {
                t,
                s: Vec::new(),
                x: Vec::new(),
                y: Vec::new(),
            });
        }
        let f = out.last_mut().expect("just pushed");
        f.s.push(tab.num(r, c[1])?);
        f.x.push(tab.num(r, c[2])?);
        f.y.push(tab.num(r, c[3])?);
    }
    if out.is_empty() {
        return Err(ScenarioError::input(
            Some(path),
            Some(1),
            None,
            "no shape snapshot (the file has only its header)",
        ));
    }
    if let Some(f) = out.iter().find(|f| f.s.len() < 2) {
        return Err(ScenarioError::input(
            Some(path),
            None,
            Some("s"),
            format!("the snapshot at t = {} has fewer than 2 points", f.t),
        ));
    }
    Ok(out)
}

fn read_states(path: &Path) -> Result<Vec<(f64, f64, f64)>> {
    let tab = Table::read(path)?;
    let (ct, cm, ce) = (tab.require("t")?, tab.require("mu")?, tab.require("eps")?);
    // mu and eps may be NaN where a projection failed: read them leniently.
    let lenient = |r: usize, c: usize| tab.rows[r][c].parse::<f64>().unwrap_or(f64::NAN);
    (0..tab.rows.len())
        .map(|r| Ok((tab.num(r, ct)?, lenient(r, cm), lenient(r, ce))))
        .collect()
}

impl ArmRun {
    /// Reads `dir`: `shape.csv`, `states.csv`, `scenario.toml` and the model from
    /// `summary.json`. Errors (bad input) name the folder or the file, line and column.
    pub fn read(dir: &Path) -> Result<Self> {
        if !dir.is_dir() {
            return Err(not_a_run(dir, "no such folder"));
        }
        for f in ["shape.csv", "states.csv", "scenario.toml"] {
            if !dir.join(f).is_file() {
                return Err(not_a_run(dir, &format!("no {f}")));
            }
        }
        let frames = read_shapes(&dir.join("shape.csv"))?;
        let states = read_states(&dir.join("states.csv"))?;
        let scenario = Scenario::load(&dir.join("scenario.toml"))?;
        let model = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| match v.get("model")?.as_str()? {
                "full" => Some(Model::Full),
                "rom" => Some(Model::Rom),
                _ => None,
            });
        Ok(Self {
            dir: dir.to_path_buf(),
            model,
            scenario,
            frames,
            states,
        })
    }

    /// `full Cosserat rod`, `reduced-order model`, or the folder name.
    pub fn label(&self) -> String {
        match self.model {
            Some(m) => m.long_name().to_string(),
            None => self
                .dir
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_else(|| self.dir.display().to_string()),
        }
    }

    /// (mu [m], eps [1/m]) of the sample nearest to `t` [s], if one lies within half an output
    /// interval (plus round-off).
    pub fn state_at(&self, t: f64) -> Option<(f64, f64)> {
        let i = self.states.partition_point(|s| s.0 < t);
        let near = [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|j| self.states.get(j))
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))?;
        let tol = 0.5 * self.scenario.output_interval + 1e-9 * t.abs().max(1.0);
        ((near.0 - t).abs() <= tol).then_some((near.1, near.2))
    }
}

/// The default output of `bendprop animate`: `DIR/arm.gif` for one folder; for two folders
/// with one parent (a `compare` pair `DIR/rom DIR/full`) `DIR/arm.gif`; an error otherwise
/// (then `--out` is needed).
pub fn default_output(dirs: &[PathBuf]) -> Result<PathBuf> {
    match dirs {
        [d] => Ok(d.join("arm.gif")),
        [a, b] => {
            let parent = |d: &Path| -> Option<PathBuf> {
                let c = std::fs::canonicalize(d).ok()?;
                c.parent().map(Path::to_path_buf)
            };
            match (parent(a), parent(b)) {
                (Some(pa), Some(pb)) if pa == pb => {
                    let p = a.parent().filter(|p| !p.as_os_str().is_empty());
                    Ok(p.map_or_else(|| PathBuf::from("."), Path::to_path_buf)
                        .join("arm.gif"))
                }
                _ => Err(ScenarioError::field(
                    "--out",
                    format!(
                        "`{}` and `{}` are not two folders of one parent (a compare pair \
                         DIR/rom DIR/full): give --out FILE.gif",
                        a.display(),
                        b.display()
                    ),
                )),
            }
        }
        _ => Err(ScenarioError::field(
            "RUN_DIR",
            format!(
                "give one run folder, or the two of a compare pair, not {}",
                dirs.len()
            ),
        )),
    }
}

/// An animation of one run, or of two overlaid (see the module docs).
#[derive(Debug, Clone)]
pub struct Animation {
    runs: Vec<ArmRun>,
    times: Vec<f64>,
    /// Plot ranges (x0, x1, y0, y1) [m].
    range: (f64, f64, f64, f64),
    laws: Vec<ActivationLaw>,
}

/// Where a run stands at a frame: its snapshot, and whether it had stopped before.
struct Pose<'a> {
    shape: &'a ShapeFrame,
    stopped: bool,
}

/// The layout of a frame: the pixel area of the plot and the data ranges, identical for the
/// static background and every frame.
const PLOT_MARGIN: (i32, i32, i32, i32) = (46, 14, 20, 12); // top, right, bottom, left
const X_LABELS: u32 = 44;
const Y_LABELS: u32 = 64;
const BAR_WIDTH: u32 = 96;

/// Equal-aspect ranges around (x0..x1, y0..y1) for a plot of `pw` x `ph` pixels.
fn equal_aspect(r: (f64, f64, f64, f64), pw: f64, ph: f64) -> (f64, f64, f64, f64) {
    let (x0, x1, y0, y1) = r;
    let s = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (
        cx - 0.5 * s * pw,
        cx + 0.5 * s * pw,
        cy - 0.5 * s * ph,
        cy + 0.5 * s * ph,
    )
}

/// Axis tick label: up to 3 decimals without trailing zeros, and `0` rather than `-0`.
fn tick(v: &f64) -> String {
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" || t.is_empty() {
        "0".to_string()
    } else {
        t.to_string()
    }
}

/// A drawing on the SVG backend (background or one frame).
type SvgDraw<'a> = dyn Fn(&DrawingArea<SVGBackend, Shift>) -> Result<(), String> + 'a;

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn e2s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Colour of activation level `u` in [0, 1], quantised to [`U_LEVELS`].
fn u_color(u: f64) -> RGBColor {
    viridis(u_level(u) as f64 / (U_LEVELS - 1) as f64)
}

fn u_level(u: f64) -> usize {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    (u * (U_LEVELS - 1) as f64).round() as usize
}

impl Animation {
    /// Reads the folders ([`ArmRun::read`]) and builds the animation: one folder, or two
    /// (e.g. `DIR/rom DIR/full`).
    pub fn from_dirs(dirs: &[PathBuf]) -> Result<Self> {
        let runs = dirs
            .iter()
            .map(|d| ArmRun::read(d))
            .collect::<Result<Vec<_>>>()?;
        Self::new(runs)
    }

    /// The animation of one or two runs: frames at the union of their snapshot times, axes
    /// fixed over every shape.
    pub fn new(mut runs: Vec<ArmRun>) -> Result<Self> {
        if runs.is_empty() || runs.len() > 2 {
            return Err(ScenarioError::field(
                "RUN_DIR",
                format!(
                    "give one run folder, or the two of a compare pair, not {}",
                    runs.len()
                ),
            ));
        }
        // The full rod is drawn first (thick, coloured), the ROM over it.
        runs.sort_by_key(|r| match r.model {
            Some(Model::Full) => 0,
            _ => 1,
        });
        let mut times: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.frames.iter().map(|f| f.t))
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1.0));
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for f in runs.iter().flat_map(|r| &r.frames) {
            for (x, y) in f.x.iter().zip(&f.y) {
                if x.is_finite() && y.is_finite() {
                    lo = [lo[0].min(*x), lo[1].min(*y)];
                    hi = [hi[0].max(*x), hi[1].max(*y)];
                }
            }
        }
        if !lo[0].is_finite() {
            return Err(ScenarioError::input(
                Some(&runs[0].dir.join("shape.csv")),
                None,
                None,
                "no finite point in any snapshot",
            ));
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-6);
        let pad = 0.06 * span;
        let laws = runs
            .iter()
            .map(|r| r.scenario.activation.clone().into())
            .collect();
        Ok(Self {
            runs,
            times,
            range: (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad),
            laws,
        })
    }

    /// Number of frames (snapshot times).
    pub fn frames(&self) -> usize {
        self.times.len()
    }

    /// The frame times [s].
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The runs, the full rod first.
    pub fn runs(&self) -> &[ArmRun] {
        &self.runs
    }

    fn pose(&self, run: usize, t: f64) -> Pose<'_> {
        let fr = &self.runs[run].frames;
        let i = fr.partition_point(|f| f.t < t - 1e-9 * t.abs().max(1.0));
        match fr.get(i) {
            Some(f) if (f.t - t).abs() <= 1e-9 * t.abs().max(1.0) => Pose {
                shape: f,
                stopped: false,
            },
            _ if i == 0 => Pose {
                shape: &fr[0],
                stopped: false,
            },
            _ => Pose {
                shape: &fr[i - 1],
                stopped: true,
            },
        }
    }

    fn title(&self) -> String {
        let sc = &self.runs[0].scenario.name;
        let short = |r: &ArmRun| match r.model {
            Some(Model::Full) => "full rod".to_string(),
            Some(Model::Rom) => "ROM".to_string(),
            None => r.label(),
        };
        match self.runs.as_slice() {
            [r] => format!("{sc}: {}, coloured by the activation u(s, t)", short(r)),
            [a, b] => format!(
                "{sc}: {} coloured by u(s, t), {} in red",
                short(a),
                short(b)
            ),
            _ => sc.clone(),
        }
    }

    /// Builds the plot's coordinate system on `root` (the same pixels every time).
    fn chart<'a, DB: DrawingBackend>(
        &self,
        root: &'a DrawingArea<DB, Shift>,
    ) -> Result<Chart<'a, DB>, String> {
        let (w, h) = root.dim_in_pixel();
        let (top, right, bottom, left) = PLOT_MARGIN;
        let pw = w as i32 - BAR_WIDTH as i32 - right - left - Y_LABELS as i32;
        let ph = h as i32 - top - bottom - X_LABELS as i32;
        let (x0, x1, y0, y1) = equal_aspect(self.range, pw.max(10) as f64, ph.max(10) as f64);
        let (plot, _) = root.split_horizontally(w - BAR_WIDTH);
        ChartBuilder::on(&plot)
            .margin_top(top)
            .margin_right(right)
            .margin_bottom(bottom)
            .margin_left(left)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e2s)
    }

    /// The static parts: title, axes, colour bar, the initial shape in light grey.
    fn draw_background<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(e2s)?;
        root.draw(&Text::new(
            self.title(),
            (14, 12),
            ("sans-serif", 17).into_font().color(&BLACK),
        ))
        .map_err(e2s)?;
        let mut chart = self.chart(root)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(236, 236, 236))
            .bold_line_style(RGBColor(214, 214, 214))
            .max_light_lines(1)
            .draw()
            .map_err(e2s)?;
        let first = &self.runs[0].frames[0];
        let ghost: Vec<(f64, f64)> = first
            .x
            .iter()
            .zip(&first.y)
            .map(|(x, y)| (*x, *y))
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                ghost,
                RGBColor(200, 200, 200).stroke_width(2),
            )))
            .map_err(e2s)?;
        // Colour bar of u.
        let (w, h) = root.dim_in_pixel();
        let (bx, by0, by1) = (w as i32 - BAR_WIDTH as i32 + 18, 80, h as i32 - 90);
        root.draw(&Text::new(
            "u(s, t)",
            (bx - 8, by0 - 26),
            ("sans-serif", 15).into_font().color(&BLACK),
        ))
        .map_err(e2s)?;
        for lv in 0..U_LEVELS {
            let f0 = lv as f64 / U_LEVELS as f64;
            let f1 = (lv + 1) as f64 / U_LEVELS as f64;
            let ya = by1 - ((by1 - by0) as f64 * f1).round() as i32;
            let yb = by1 - ((by1 - by0) as f64 * f0).round() as i32;
            let c = viridis(lv as f64 / (U_LEVELS - 1) as f64);
            root.draw(&Rectangle::new([(bx, ya), (bx + 22, yb)], c.filled()))
                .map_err(e2s)?;
        }
        for (v, lab) in [(0.0, "0"), (0.5, "0.5"), (1.0, "1")] {
            let y = by1 - ((by1 - by0) as f64 * v).round() as i32;
            root.draw(&Text::new(
                lab,
                (bx + 28, y - 7),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))
            .map_err(e2s)?;
        }
        root.draw(&Text::new(
            "grey: t = 0",
            (bx - 12, by1 + 22),
            ("sans-serif", 12)
                .into_font()
                .color(&RGBColor(120, 120, 120)),
        ))
        .map_err(e2s)?;
        Ok(())
    }

    /// The moving parts of frame `i`: the arms and the text.
    fn draw_frame<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        i: usize,
    ) -> Result<(), String> {
        let t = self.times[i];
        let mut chart = self.chart(root)?;
        let overlay = self.runs.len() > 1;
        let mut lines = vec![(format!("t = {t:.3} s"), BLACK)];
        for (k, run) in self.runs.iter().enumerate() {
            let pose = self.pose(k, t);
            let f = pose.shape;
            let pts: Vec<(f64, f64)> = f.x.iter().zip(&f.y).map(|(x, y)| (*x, *y)).collect();
            let thin = overlay && k > 0;
            if thin {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts.clone(),
                        ROM_COLOR.stroke_width(3),
                    )))
                    .map_err(e2s)?;
            } else {
                // Runs of equal colour level as one thick polyline, round joints.
                let law = &self.laws[k];
                let levels: Vec<usize> = (0..pts.len().saturating_sub(1))
                    .map(|j| u_level(law.u(0.5 * (f.s[j] + f.s[j + 1]), f.t)))
                    .collect();
                let width = 7;
                let mut j = 0;
                while j < levels.len() {
                    let mut e = j;
                    while e + 1 < levels.len() && levels[e + 1] == levels[j] {
                        e += 1;
                    }
                    let c = u_color(levels[j] as f64 / (U_LEVELS - 1) as f64);
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            pts[j..=e + 1].to_vec(),
                            c.stroke_width(width),
                        )))
                        .map_err(e2s)?;
                    j = e + 1;
                }
                chart
                    .draw_series(
                        pts.iter()
                            .map(|p| Circle::new(*p, 3, BLACK.filled()))
                            .take(1),
                    )
                    .map_err(e2s)?;
            }
            let color = match run.model {
                Some(Model::Rom) => ROM_COLOR,
                Some(Model::Full) => FULL_COLOR,
                None if thin => ROM_COLOR,
                None => FULL_COLOR,
            };
            let state = match run.state_at(f.t) {
                Some((mu, eps)) if mu.is_finite() && eps.is_finite() => {
                    format!("mu = {:.1} mm, eps = {eps:.1} 1/m", 1e3 * mu)
                }
                _ => "mu, eps: -".to_string(),
            };
            let stop = if pose.stopped {
                format!(" (stopped at t = {:.3} s)", f.t)
            } else {
                String::new()
            };
            lines.push((format!("{}: {state}{stop}", run.label()), color));
        }
        let (x0, y0) = chart.plotting_area().get_base_pixel();
        for (n, (text, c)) in lines.into_iter().enumerate() {
            root.draw(&Text::new(
                text,
                (x0 + 10, y0 + 8 + 20 * n as i32),
                ("sans-serif", 15).into_font().color(&c),
            ))
            .map_err(e2s)?;
        }
        Ok(())
    }

    /// The animated GIF: one frame per snapshot time at `fps` frames per second (in (0, 50];
    /// the delay is rounded to whole centiseconds), looping. `progress(done, total)` is called
    /// after every frame.
    pub fn gif(&self, fps: f64, progress: &mut dyn FnMut(usize, usize)) -> Result<Vec<u8>> {
        check_fps(fps)?;
        register_fonts();
        let (w, h) = SIZE;
        let n_px = (w * h) as usize;
        let mut bg = vec![255u8; 3 * n_px];
        {
            let root = BitMapBackend::with_buffer(&mut bg, (w, h)).into_drawing_area();
            self.draw_background(&root).map_err(ScenarioError::Failed)?;
            root.present()
                .map_err(|e| ScenarioError::Failed(e.to_string()))?;
        }
        let mut pal = Palette::new();
        let mut out = Vec::new();
        {
            let mut enc =
                gif::Encoder::new(&mut out, w as u16, h as u16, &pal.rgb).map_err(gif_err)?;
            enc.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
            let delay = (100.0 / fps).round().max(1.0) as u16;
            let mut rgb = vec![0u8; 3 * n_px];
            let mut idx = vec![0u8; n_px];
            let mut coded = vec![0u8; n_px];
            let mut prev: Option<Vec<u8>> = None;
            let total = self.frames();
            for i in 0..total {
                rgb.copy_from_slice(&bg);
                {
                    let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                    self.draw_frame(&root, i).map_err(ScenarioError::Failed)?;
                    root.present()
                        .map_err(|e| ScenarioError::Failed(e.to_string()))?;
                }
                pal.index(&rgb, &mut idx);
                // Pixels unchanged since the previous frame are left to it (transparent).
                let (buffer, transparent) = match &prev {
                    None => (&idx, None),
                    Some(p) => {
                        for ((c, n), o) in coded.iter_mut().zip(&idx).zip(p) {
                            *c = if n == o { TRANSPARENT } else { *n };
                        }
                        (&coded, Some(TRANSPARENT))
                    }
                };
                let frame = gif::Frame {
                    width: w as u16,
                    height: h as u16,
                    delay,
                    dispose: gif::DisposalMethod::Keep,
                    transparent,
                    buffer: Cow::Borrowed(buffer.as_slice()),
                    ..gif::Frame::default()
                };
                enc.write_frame(&frame).map_err(gif_err)?;
                match &mut prev {
                    Some(p) => p.copy_from_slice(&idx),
                    None => prev = Some(idx.clone()),
                }
                progress(i + 1, total);
            }
        }
        Ok(out)
    }

    /// Writes [`Animation::gif`] to `path` atomically.
    pub fn write_gif(
        &self,
        path: &Path,
        fps: f64,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<()> {
        let bytes = self.gif(fps, progress)?;
        write_atomic(path, &bytes)
    }

    /// The animated SVG: the static parts once, then one `<g class="frame">` per snapshot
    /// whose visibility a SMIL `<animate>` switches on for 1/fps s of a loop of frames/fps s
    /// (browsers play it; a viewer without SMIL shows the first frame).
    pub fn svg(&self, fps: f64) -> Result<String> {
        check_fps(fps)?;
        register_fonts();
        let (w, h) = SIZE;
        let inner = |draw: &SvgDraw| {
            let mut buf = String::new();
            {
                let root = SVGBackend::with_string(&mut buf, (w, h)).into_drawing_area();
                draw(&root).map_err(ScenarioError::Failed)?;
                root.present()
                    .map_err(|e| ScenarioError::Failed(e.to_string()))?;
            }
            Ok::<String, ScenarioError>(svg_body(&buf).to_string())
        };
        let n = self.frames();
        let dur = n as f64 / fps;
        let mut o = format!(
            "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
             xmlns=\"http://www.w3.org/2000/svg\">\n<title>{}</title>\n",
            xml_escape(&self.title())
        );
        o.push_str(&inner(&|r| self.draw_background(r))?);
        for i in 0..n {
            let body = inner(&|r| self.draw_frame(r, i))?;
            let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let anim = if n == 1 {
                String::new()
            } else if i == 0 {
                format!("<animate attributeName=\"visibility\" values=\"visible;hidden\" keyTimes=\"0;{b}\" dur=\"{dur}s\" calcMode=\"discrete\" repeatCount=\"indefinite\"/>")
            } else if i + 1 == n {
                format!("<animate attributeName=\"visibility\" values=\"hidden;visible\" keyTimes=\"0;{a}\" dur=\"{dur}s\" calcMode=\"discrete\" repeatCount=\"indefinite\"/>")
            } else {
                format!("<animate attributeName=\"visibility\" values=\"hidden;visible;hidden\" keyTimes=\"0;{a};{b}\" dur=\"{dur}s\" calcMode=\"discrete\" repeatCount=\"indefinite\"/>")
            };
            o.push_str(&format!(
                "<g class=\"frame\" id=\"frame-{i}\" data-t=\"{}\" visibility=\"{}\">{anim}\n{body}</g>\n",
                self.times[i],
                if i == 0 { "visible" } else { "hidden" }
            ));
        }
        o.push_str("</svg>\n");
        Ok(o)
    }

    /// Writes [`Animation::svg`] to `path` atomically.
    pub fn write_svg(&self, path: &Path, fps: f64) -> Result<()> {
        write_atomic(path, self.svg(fps)?.as_bytes())
    }
}

fn check_fps(fps: f64) -> Result<()> {
    if fps.is_finite() && fps > 0.0 && fps <= MAX_FPS {
        Ok(())
    } else {
        Err(ScenarioError::field(
            "--fps",
            format!("the playback rate must be in (0, {MAX_FPS}] frames/s, got {fps}"),
        ))
    }
}

fn gif_err(e: gif::EncodingError) -> ScenarioError {
    ScenarioError::Failed(format!("GIF encoding: {e}"))
}

/// What lies inside the outer `<svg ...>` element of plotters' output.
fn svg_body(svg: &str) -> &str {
    let start = svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
        .unwrap_or(0);
    let end = svg.rfind("</svg>").unwrap_or(svg.len());
    if start <= end {
        &svg[start..end]
    } else {
        ""
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Palette index of the transparent pixel.
const TRANSPARENT: u8 = 255;

/// The fixed global palette and a lazily filled 24-bit table from RGB to its nearest entry
/// (exact for the palette's own colours; a colour is searched once, on first use).
struct Palette {
    rgb: Vec<u8>,
    /// Nearest entry of every RGB colour seen; [`TRANSPARENT`] marks "not yet searched"
    /// (no colour maps to it).
    table: Vec<u8>,
}

impl Palette {
    fn new() -> Self {
        let mut cols: Vec<[u8; 3]> = Vec::with_capacity(256);
        for lv in 0..U_LEVELS {
            let c = viridis(lv as f64 / (U_LEVELS - 1) as f64);
            cols.push([c.0, c.1, c.2]);
        }
        for g in 0..48u32 {
            let v = (g * 255 / 47) as u8;
            cols.push([v, v, v]);
        }
        for c in [ROM_COLOR, FULL_COLOR] {
            cols.push([c.0, c.1, c.2]);
        }
        for r in 0..5u32 {
            for g in 0..5u32 {
                for b in 0..5u32 {
                    cols.push([
                        (r * 255 / 4) as u8,
                        (g * 255 / 4) as u8,
                        (b * 255 / 4) as u8,
                    ]);
                }
            }
        }
        cols.truncate(TRANSPARENT as usize);
        while cols.len() < 256 {
            cols.push([255, 255, 255]);
        }
        let rgb = cols.iter().flatten().copied().collect();
        Self {
            rgb,
            table: vec![TRANSPARENT; 1 << 24],
        }
    }

    #[inline]
    fn key(r: u8, g: u8, b: u8) -> usize {
        ((r as usize) << 16) | ((g as usize) << 8) | b as usize
    }

    /// The entry nearest to (r, g, b) in squared RGB distance (the first of equals).
    fn nearest(&self, p: [u8; 3]) -> u8 {
        let mut best = (i32::MAX, 0u8);
        for (i, c) in self
            .rgb
            .chunks_exact(3)
            .take(TRANSPARENT as usize)
            .enumerate()
        {
            let d: i32 = (0..3).map(|k| (p[k] as i32 - c[k] as i32).pow(2)).sum();
            if d < best.0 {
                best = (d, i as u8);
            }
        }
        best.1
    }

    /// Palette index of one colour.
    #[inline]
    fn lookup(&mut self, r: u8, g: u8, b: u8) -> u8 {
        let k = Self::key(r, g, b);
        let v = self.table[k];
        if v != TRANSPARENT {
            return v;
        }
        let v = self.nearest([r, g, b]);
        self.table[k] = v;
        v
    }

    /// Palette indices of an RGB buffer.
    fn index(&mut self, rgb: &[u8], out: &mut [u8]) {
        for (p, o) in rgb.chunks_exact(3).zip(out.iter_mut()) {
            *o = self.lookup(p[0], p[1], p[2]);
        }
    }
}

/// What a GIF holds, decoded frame by frame (to check a written animation).
#[derive(Debug, Clone, PartialEq)]
pub struct GifInfo {
    /// Logical screen width [px].
    pub width: u16,
    /// Logical screen height [px].
    pub height: u16,
    /// Number of frames.
    pub frames: usize,
    /// Size (width, height) of each frame [px].
    pub frame_sizes: Vec<(u16, u16)>,
    /// Delay of each frame [1/100 s].
    pub delays: Vec<u16>,
}

/// Decodes every frame of the GIF `bytes` (LZW data included) and reports its structure.
pub fn gif_info(bytes: &[u8]) -> Result<GifInfo> {
    let bad = |e: gif::DecodingError| ScenarioError::Failed(format!("GIF decoding: {e}"));
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes).map_err(bad)?;
    let (width, height) = (dec.width(), dec.height());
    let mut info = GifInfo {
        width,
        height,
        frames: 0,
        frame_sizes: Vec::new(),
        delays: Vec::new(),
    };
    while let Some(f) = dec.read_next_frame().map_err(bad)? {
        if f.buffer.len() != f.width as usize * f.height as usize {
            return Err(ScenarioError::Failed(format!(
                "GIF decoding: frame {} holds {} pixels, not {} x {}",
                info.frames,
                f.buffer.len(),
                f.width,
                f.height
            )));
        }
        info.frames += 1;
        info.frame_sizes.push((f.width, f.height));
        info.delays.push(f.delay);
    }
    Ok(info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{run_rom, RunOptions};
    use crate::write::{write_run_dir, WriteOptions};

    fn rom_dir(name: &str, snapshots: usize) -> (PathBuf, Scenario) {
        let dir = std::env::temp_dir().join(format!("bendprop-anim-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut sc = Scenario::builtin("bend-propagation").unwrap();
        sc.set_t_end(0.2).unwrap();
        sc.snapshot_times = (0..snapshots)
            .map(|i| 0.2 * i as f64 / (snapshots - 1) as f64)
            .collect();
        let run = run_rom(&sc, &RunOptions::default()).unwrap();
        write_run_dir(&dir, &sc, &run, WriteOptions::default()).unwrap();
        (dir, sc)
    }

    #[test]
    fn gif_and_svg_have_one_frame_per_snapshot() {
        let (dir, _) = rom_dir("one", 7);
        let a = Animation::from_dirs(std::slice::from_ref(&dir)).unwrap();
        assert_eq!(a.frames(), 7);
        let mut calls = 0;
        let g = a
            .gif(20.0, &mut |d, n| {
                calls += 1;
                assert!(d <= n && n == 7);
            })
            .unwrap();
        assert_eq!(calls, 7);
        let info = gif_info(&g).unwrap();
        assert_eq!((info.width, info.height), (SIZE.0 as u16, SIZE.1 as u16));
        assert_eq!(info.frames, 7);
        assert!(info
            .frame_sizes
            .iter()
            .all(|&s| s == (SIZE.0 as u16, SIZE.1 as u16)));
        assert!(info.delays.iter().all(|&d| d == 5));
        let svg = a.svg(20.0).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("valid XML");
        let frames = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("frame"))
            .count();
        assert_eq!(frames, 7);
        assert!(svg.contains("dur=\"0.35s\""), "7 frames at 20 fps");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn state_lookup_and_bad_inputs() {
        let (dir, sc) = rom_dir("state", 3);
        let r = ArmRun::read(&dir).unwrap();
        assert_eq!(r.model, Some(Model::Rom));
        let (mu, _) = r.state_at(0.0).unwrap();
        assert!((mu - sc.initial.mu0).abs() < 1e-12);
        assert!(r.state_at(5.0).is_none());
        std::fs::remove_file(dir.join("shape.csv")).unwrap();
        let e = ArmRun::read(&dir).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("no shape.csv"),
            "{e}"
        );
        let e = ArmRun::read(&dir.join("nope")).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("no such folder"),
            "{e}"
        );
        assert!(check_fps(0.0).is_err() && check_fps(60.0).is_err() && check_fps(50.0).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn palette_maps_its_own_colours_to_themselves() {
        let mut p = Palette::new();
        let rgb = p.rgb.clone();
        for i in 0..(TRANSPARENT as usize) {
            let c = &rgb[3 * i..3 * i + 3];
            let j = p.lookup(c[0], c[1], c[2]) as usize;
            assert_eq!(&rgb[3 * j..3 * j + 3], c, "entry {i}");
        }
        // Any other colour goes to an entry no farther than every other entry.
        for c in [[1u8, 2, 3], [250, 10, 128], [77, 200, 33]] {
            let j = p.lookup(c[0], c[1], c[2]) as usize;
            let d = |k: usize| -> i32 {
                (0..3)
                    .map(|m| (c[m] as i32 - rgb[3 * k + m] as i32).pow(2))
                    .sum()
            };
            assert!((0..TRANSPARENT as usize).all(|k| d(j) <= d(k)));
        }
    }

    #[test]
    fn default_outputs() {
        let base = std::env::temp_dir().join(format!("bendprop-anim-out-{}", std::process::id()));
        for d in ["rom", "full", "other/x"] {
            std::fs::create_dir_all(base.join(d)).unwrap();
        }
        assert_eq!(
            default_output(&[base.join("rom")]).unwrap(),
            base.join("rom").join("arm.gif")
        );
        assert_eq!(
            default_output(&[base.join("rom"), base.join("full")]).unwrap(),
            base.join("arm.gif")
        );
        assert!(default_output(&[base.join("rom"), base.join("other/x")]).is_err());
        assert!(default_output(&[]).is_err());
        let _ = std::fs::remove_dir_all(&base);
    }
}
