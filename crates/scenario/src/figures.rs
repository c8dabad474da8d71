//! Figures (plotters, SVG; PNG beside them with the cargo feature `png`).
//!
//! Text layout uses the ab_glyph backend with the DejaVu Sans font embedded in the binary
//! (assets/DejaVuSans.ttf, licence in assets/LICENSE-DejaVu.txt), so no system font library is
//! needed on the build machine.

use crate::error::{Result, ScenarioError};
use crate::write::{temp_path, write_atomic};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static FONTS: std::sync::Once = std::sync::Once::new();

/// Registers the embedded font as `sans-serif` (all styles). Idempotent; every figure writer
/// calls it.
pub fn register_fonts() {
    FONTS.call_once(register_all);
}

fn register_all() {
    for st in [
        FontStyle::Normal,
        FontStyle::Bold,
        FontStyle::Italic,
        FontStyle::Oblique,
    ] {
        let _ = plotters::style::register_font("sans-serif", st, FONT);
    }
}

/// Refuses PNG output in a build without the `png` feature.
pub fn check_png(png: bool) -> Result<()> {
    if png && !cfg!(feature = "png") {
        return Err(ScenarioError::field(
            "--png",
            "this bendprop was built without PNG support; rebuild with \
             `cargo build --release --features png` (SVG figures are always written)",
        ));
    }
    Ok(())
}

/// Something that draws itself on a drawing area of any backend.
pub trait Figure {
    /// Pixel size (width, height).
    fn size(&self) -> (u32, u32) {
        (900, 650)
    }
    /// Draws on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `fig` to `svg_path` (atomically) and, with `png`, to the same name with `.png`.
pub fn write_figure<F: Figure>(svg_path: &Path, fig: &F, png: bool) -> Result<()> {
    register_fonts();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fig_err(svg_path, e))?;
        fig.draw(&root)
            .map_err(|e| ScenarioError::Failed(format!("{}: {e}", svg_path.display())))?;
        root.present().map_err(|e| fig_err(svg_path, e))?;
    }
    write_atomic(svg_path, buf.as_bytes())?;
    if png {
        write_png(svg_path, fig)?;
    }
    Ok(())
}

fn fig_err(p: &Path, e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Failed(format!("{}: figure: {e}", p.display()))
}

#[cfg(feature = "png")]
fn write_png<F: Figure>(svg_path: &Path, fig: &F) -> Result<()> {
    let png_path = svg_path.with_extension("png");
    let tmp = temp_path(&png_path, ".png");
    {
        let root = BitMapBackend::new(&tmp, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fig_err(&png_path, e))?;
        fig.draw(&root)
            .map_err(|e| ScenarioError::Failed(format!("{}: {e}", png_path.display())))?;
        root.present().map_err(|e| fig_err(&png_path, e))?;
    }
    std::fs::rename(&tmp, &png_path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        ScenarioError::io(&png_path, e)
    })
}

#[cfg(not(feature = "png"))]
fn write_png<F: Figure>(svg_path: &Path, _fig: &F) -> Result<()> {
    let _ = temp_path(svg_path, "");
    check_png(true)
}

/// A line series of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (empty: no legend entry).
    pub label: String,
    /// Points (x, y).
    pub pts: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Dashed line.
    pub dashed: bool,
    /// Line width [px].
    pub width: u32,
}

impl Series {
    /// A solid series.
    pub fn solid(label: impl Into<String>, pts: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            pts,
            color,
            dashed: false,
            width: 2,
        }
    }

    /// A dashed series.
    pub fn dashed(label: impl Into<String>, pts: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            dashed: true,
            ..Self::solid(label, pts, color)
        }
    }
}

/// Colours of the two models and of the activation front.
pub const ROM_COLOR: RGBColor = RGBColor(214, 39, 40);
/// Full model colour.
pub const FULL_COLOR: RGBColor = RGBColor(31, 119, 180);
/// alpha(t) colour.
pub const ALPHA_COLOR: RGBColor = RGBColor(90, 90, 90);

/// Viridis colour map, x in [0, 1].
pub fn viridis(x: f64) -> RGBColor {
    const T: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = x * (T.len() - 1) as f64;
    let i = (p.floor() as usize).min(T.len() - 2);
    let w = p - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + w * (b as f64 - a as f64)).round() as u8;
    RGBColor(
        lerp(T[i].0, T[i + 1].0),
        lerp(T[i].1, T[i + 1].1),
        lerp(T[i].2, T[i + 1].2),
    )
}

fn finite_range(vals: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo.is_finite() {
        Some((lo, hi))
    } else {
        None
    }
}

fn padded(r: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
    let (lo, hi) = r.unwrap_or((0.0, 1.0));
    let span = hi - lo;
    if span <= 1e-300 {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - d, hi + d)
    } else {
        (lo - frac * span, hi + frac * span)
    }
}

/// Panel options.
pub struct Panel<'a> {
    /// Caption.
    pub title: &'a str,
    /// x label with unit.
    pub xlabel: &'a str,
    /// y label with unit.
    pub ylabel: &'a str,
    /// Equal scaling of x and y (rod shapes).
    pub equal_aspect: bool,
    /// Legend position.
    pub legend: Option<SeriesLabelPosition>,
    /// Fixed x range.
    pub xrange: Option<(f64, f64)>,
    /// Fixed y range.
    pub yrange: Option<(f64, f64)>,
}

impl<'a> Panel<'a> {
    /// A panel with title and axis labels, legend upper right.
    pub fn new(title: &'a str, xlabel: &'a str, ylabel: &'a str) -> Self {
        Self {
            title,
            xlabel,
            ylabel,
            equal_aspect: false,
            legend: Some(SeriesLabelPosition::UpperRight),
            xrange: None,
            yrange: None,
        }
    }
}

/// Draws a line panel.
pub fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    series: &[Series],
) -> Result<(), String> {
    let (mut x0, mut x1) = p.xrange.unwrap_or_else(|| {
        padded(
            finite_range(series.iter().flat_map(|s| s.pts.iter().map(|q| q.0))),
            0.02,
        )
    });
    let (mut y0, mut y1) = p.yrange.unwrap_or_else(|| {
        padded(
            finite_range(series.iter().flat_map(|s| s.pts.iter().map(|q| q.1))),
            0.06,
        )
    });
    let (w, h) = area.dim_in_pixel();
    let (xla, yla, cap) = (50u32, 75u32, 34u32);
    if p.equal_aspect {
        let pw = (w.saturating_sub(yla + 30)).max(10) as f64;
        let ph = (h.saturating_sub(xla + cap + 20)).max(10) as f64;
        let sx = (x1 - x0) / pw;
        let sy = (y1 - y0) / ph;
        let s = sx.max(sy);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        x0 = cx - 0.5 * s * pw;
        x1 = cx + 0.5 * s * pw;
        y0 = cy - 0.5 * s * ph;
        y1 = cy + 0.5 * s * ph;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(xla)
        .y_label_area_size(yla)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(p.xlabel)
        .y_desc(p.ylabel)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(2)
        .draw()
        .map_err(|e| e.to_string())?;
    let mut any_label = false;
    for s in series {
        let pts: Vec<(f64, f64)> = s
            .pts
            .iter()
            .copied()
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect();
        let style = ShapeStyle {
            color: s.color.to_rgba(),
            filled: false,
            stroke_width: s.width,
        };
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(|e| e.to_string())?
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(|e| e.to_string())?
        };
        if !s.label.is_empty() {
            any_label = true;
            let c = s.color;
            let dashed = s.dashed;
            anno.label(s.label.clone()).legend(move |(x, y)| {
                let st = ShapeStyle {
                    color: c.to_rgba(),
                    filled: false,
                    stroke_width: 2,
                };
                if dashed {
                    PathElement::new(vec![(x, y), (x + 8, y)], st)
                } else {
                    PathElement::new(vec![(x, y), (x + 22, y)], st)
                }
            });
        }
    }
    if let (true, Some(pos)) = (any_label, p.legend.clone()) {
        chart
            .configure_series_labels()
            .position(pos)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Rod shapes at snapshot times.
pub struct ShapeFig<'a> {
    /// Title.
    pub title: String,
    /// Snapshots (t, x, y).
    pub snaps: Vec<(f64, &'a [f64], &'a [f64])>,
}

fn time_series_labels(n: usize) -> impl Fn(usize) -> bool {
    let every = n.div_ceil(6).max(1);
    move |i| i % every == 0 || i + 1 == n
}

/// One solid line per snapshot (t, abscissa, ordinate), coloured by time (viridis), with a legend
/// entry on about six of them.
fn snapshot_series(snaps: &[(f64, &[f64], &[f64])]) -> Vec<Series> {
    let lab = time_series_labels(snaps.len());
    let t_max = snaps.last().map(|s| s.0).unwrap_or(1.0).max(1e-300);
    snaps
        .iter()
        .enumerate()
        .map(|(i, (t, a, b))| {
            let label = if lab(i) {
                format!("t = {t:.2} s")
            } else {
                String::new()
            };
            Series::solid(
                label,
                a.iter().zip(b.iter()).map(|(u, v)| (*u, *v)).collect(),
                viridis(t / t_max * 0.92),
            )
        })
        .collect()
}

impl Figure for ShapeFig<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 750)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let series = snapshot_series(&self.snaps);
        let mut p = Panel::new(&self.title, "x [m]", "y [m]");
        p.equal_aspect = true;
        p.legend = Some(SeriesLabelPosition::LowerRight);
        draw_lines(root, &p, &series)
    }
}

/// Curvature snapshots.
pub struct CurvatureFig<'a> {
    /// Title.
    pub title: String,
    /// Snapshots (t, s, kappa).
    pub snaps: Vec<(f64, &'a [f64], &'a [f64])>,
}

impl Figure for CurvatureFig<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let series = snapshot_series(&self.snaps);
        let p = Panel::new(&self.title, "arc length s [m]", "curvature kappa [1/m]");
        draw_lines(root, &p, &series)
    }
}

/// One trajectory of [`StatesFig`]: (label, colour, dashed, points (t, mu, eps)).
pub type StatesRun = (String, RGBColor, bool, Vec<(f64, f64, f64)>);

/// (mu, eps) over time, one or two models, with alpha(t).
pub struct StatesFig {
    /// Title.
    pub title: String,
    /// (label, colour, dashed, points (t, mu, eps)).
    pub runs: Vec<StatesRun>,
    /// alpha(t) [m] samples, if activated.
    pub alpha: Option<Vec<(f64, f64)>>,
}

impl Figure for StatesFig {
    fn size(&self) -> (u32, u32) {
        (900, 800)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (top, rest) = root.split_vertically(36);
        top.draw(&Text::new(
            self.title.clone(),
            (20, 8),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(|e| e.to_string())?;
        let areas = rest.split_evenly((2, 1));
        let mut mu_series: Vec<Series> = Vec::new();
        let mut eps_series: Vec<Series> = Vec::new();
        for (label, c, dashed, pts) in &self.runs {
            let mk = |pts: Vec<(f64, f64)>| Series {
                label: label.clone(),
                pts,
                color: *c,
                dashed: *dashed,
                width: 2,
            };
            mu_series.push(mk(pts.iter().map(|p| (p.0, p.1)).collect()));
            eps_series.push(mk(pts.iter().map(|p| (p.0, p.2)).collect()));
        }
        if let Some(a) = &self.alpha {
            mu_series.push(Series::dashed(
                "alpha(t), activation front",
                a.clone(),
                ALPHA_COLOR,
            ));
        }
        let mut p = Panel::new("bend centre mu(t)", "t [s]", "mu [m]");
        p.legend = Some(SeriesLabelPosition::UpperLeft);
        draw_lines(&areas[0], &p, &mu_series)?;
        let mut p = Panel::new("bend sharpness eps(t)", "t [s]", "eps [1/m]");
        p.legend = Some(SeriesLabelPosition::UpperRight);
        draw_lines(&areas[1], &p, &eps_series)
    }
}

/// Heat map of min eps over (v0/L0, beta0) with the eps_bend contour.
pub struct PhaseFig {
    /// Title.
    pub title: String,
    /// v0/L0 grid values [1/s] (columns).
    pub v0: Vec<f64>,
    /// beta0 grid values [-] (rows).
    pub beta0: Vec<f64>,
    /// min eps [1/m], index [iv * beta0.len() + ib]; NaN where missing.
    pub min_eps: Vec<f64>,
    /// Contour level [1/m].
    pub eps_bend: f64,
}

fn edges(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    if n == 1 {
        let d = if v[0].abs() > 0.0 {
            0.1 * v[0].abs()
        } else {
            0.5
        };
        return vec![v[0] - d, v[0] + d];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for i in 0..n - 1 {
        e.push(0.5 * (v[i] + v[i + 1]));
    }
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

/// Marching-squares segments of the level `c` of `f[i][j]` on the grid (x_i, y_j).
// A corner exactly on the level counts as a crossing once (exact comparison intended).
#[allow(clippy::float_cmp)]
pub fn contour_segments(
    x: &[f64],
    y: &[f64],
    f: impl Fn(usize, usize) -> f64,
    c: f64,
) -> Vec<[(f64, f64); 2]> {
    let mut segs = Vec::new();
    if x.len() < 2 || y.len() < 2 {
        return segs;
    }
    for i in 0..x.len() - 1 {
        for j in 0..y.len() - 1 {
            let corners = [
                (x[i], y[j], f(i, j)),
                (x[i + 1], y[j], f(i + 1, j)),
                (x[i + 1], y[j + 1], f(i + 1, j + 1)),
                (x[i], y[j + 1], f(i, j + 1)),
            ];
            if corners.iter().any(|q| !q.2.is_finite()) {
                continue;
            }
            let mut pts = Vec::new();
            for k in 0..4 {
                let a = corners[k];
                let b = corners[(k + 1) % 4];
                if (a.2 - c) * (b.2 - c) < 0.0 || (a.2 == c && b.2 != c) {
                    let w = (c - a.2) / (b.2 - a.2);
                    pts.push((a.0 + w * (b.0 - a.0), a.1 + w * (b.1 - a.1)));
                }
            }
            if pts.len() == 2 {
                segs.push([pts[0], pts[1]]);
            } else if pts.len() == 4 {
                segs.push([pts[0], pts[1]]);
                segs.push([pts[2], pts[3]]);
            }
        }
    }
    segs
}

impl Figure for PhaseFig {
    fn size(&self) -> (u32, u32) {
        (950, 700)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (main, bar) = root.split_horizontally(800);
        let xe = edges(&self.v0);
        let ye = edges(&self.beta0);
        let nb = self.beta0.len();
        let (lo, hi) = padded(finite_range(self.min_eps.iter().copied()), 0.0);
        let norm = |v: f64| (v - lo) / (hi - lo);
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("activation speed v0/L0 [1/s]")
            .y_desc("activation magnitude beta0 [-]")
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut rects = Vec::new();
        for iv in 0..self.v0.len() {
            for ib in 0..nb {
                let v = self.min_eps[iv * nb + ib];
                let color = if v.is_finite() {
                    viridis(norm(v)).filled()
                } else {
                    RGBColor(200, 200, 200).filled()
                };
                rects.push(Rectangle::new(
                    [(xe[iv], ye[ib]), (xe[iv + 1], ye[ib + 1])],
                    color,
                ));
            }
        }
        chart.draw_series(rects).map_err(|e| e.to_string())?;
        let segs = contour_segments(
            &self.v0,
            &self.beta0,
            |i, j| self.min_eps[i * nb + j],
            self.eps_bend,
        );
        let style = ShapeStyle {
            color: RGBColor(0, 0, 0).to_rgba(),
            filled: false,
            stroke_width: 3,
        };
        let mut first = true;
        for s in segs {
            let a = chart
                .draw_series(std::iter::once(PathElement::new(vec![s[0], s[1]], style)))
                .map_err(|e| e.to_string())?;
            if first {
                first = false;
                let lbl = format!("eps_bend = {} 1/m", self.eps_bend);
                a.label(lbl).legend(move |(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 22, y)],
                        ShapeStyle {
                            color: RGBColor(0, 0, 0).to_rgba(),
                            filled: false,
                            stroke_width: 3,
                        },
                    )
                });
            }
        }
        if !first {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(46)
            .margin_bottom(62)
            .margin_right(10)
            .y_label_area_size(55)
            .caption("min eps [1/m]", ("sans-serif", 14))
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| e.to_string())?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        let n = 100;
        cb.draw_series((0..n).map(|k| {
            let a = lo + (hi - lo) * k as f64 / n as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
            Rectangle::new([(0.0, a), (1.0, b)], viridis(norm(0.5 * (a + b))).filled())
        }))
        .map_err(|e| e.to_string())?;
        if self.eps_bend > lo && self.eps_bend < hi {
            cb.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, self.eps_bend), (1.0, self.eps_bend)],
                style,
            )))
            .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Shapes and curvature of two models at a few common snapshot times (the paper's Fig.
/// compare-rod): full model solid, ROM dashed, one colour per time.
pub struct CompareSnapsFig<'a> {
    /// Title.
    pub title: String,
    /// (t, full snapshot, ROM snapshot).
    pub snaps: Vec<(f64, &'a crate::run::Snapshot, &'a crate::run::Snapshot)>,
}

impl Figure for CompareSnapsFig<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 650)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (top, rest) = root.split_vertically(36);
        top.draw(&Text::new(
            self.title.clone(),
            (20, 8),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(|e| e.to_string())?;
        let (left, right) = rest.split_horizontally(650);
        let t_max = self.snaps.last().map(|s| s.0).unwrap_or(1.0).max(1e-300);
        let mut shapes = Vec::new();
        let mut curv = Vec::new();
        for (i, (t, full, rom)) in self.snaps.iter().enumerate() {
            let c = viridis(t / t_max * 0.92);
            let pts = |s: &crate::run::Snapshot| -> Vec<(f64, f64)> {
                s.x.iter().zip(&s.y).map(|(a, b)| (*a, *b)).collect()
            };
            let kap = |s: &crate::run::Snapshot| -> Vec<(f64, f64)> {
                s.s_kappa
                    .iter()
                    .zip(&s.kappa)
                    .map(|(a, b)| (*a, *b))
                    .collect()
            };
            let (lf, lr) = if i == 0 {
                ("full model".to_string(), "ROM (dashed)".to_string())
            } else {
                (String::new(), String::new())
            };
            shapes.push(Series::solid(format!("t = {t:.2} s"), pts(full), c));
            shapes.push(Series::dashed(String::new(), pts(rom), c));
            curv.push(Series::solid(lf, kap(full), c));
            curv.push(Series::dashed(lr, kap(rom), c));
        }
        let mut p = Panel::new("arm shapes", "x [m]", "y [m]");
        p.equal_aspect = true;
        p.legend = Some(SeriesLabelPosition::LowerRight);
        draw_lines(&left, &p, &shapes)?;
        let p = Panel::new("curvature", "arc length s [m]", "curvature kappa [1/m]");
        draw_lines(&right, &p, &curv)
    }
}

/// One frame of [`ReconstructionFig`]: what `fit points` measured and reconstructed.
#[derive(Debug, Clone)]
pub struct ReconFrame {
    /// Frame time [s].
    pub t: f64,
    /// Labeled points (x, y) [m], base first.
    pub points: Vec<(f64, f64)>,
    /// Reconstructed centreline (x(s), y(s)) [m] on the uniform arc-length grid.
    pub centreline: Vec<(f64, f64)>,
    /// Reconstructed curvature (s [m], kappa [1/m]).
    pub kappa: Vec<(f64, f64)>,
    /// Fitted ansatz (s [m], phi(s; mu, eps) [1/m]), phi = k eps / (1 + (eps (s - mu))^2).
    pub phi: Vec<(f64, f64)>,
    /// Fitted bend centre mu [m].
    pub mu: f64,
    /// Fitted bend sharpness eps [1/m].
    pub eps: f64,
    /// Gain k [-] (fixed or fitted).
    pub k: f64,
    /// RMS distance of the points to the reconstructed centreline [m].
    pub residual_rms: f64,
}

/// Colours of the frames of [`ReconstructionFig`] (cycled).
pub const FRAME_COLORS: [RGBColor; 4] = [
    FULL_COLOR,
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    ROM_COLOR,
];

/// Arm reconstruction from labeled points (the paper's Fig. reconstruct): left, the labeled
/// points (circles) and the reconstructed arc-length-parametrised centreline of each frame;
/// right, the reconstructed curvature kappa(s) (solid) and the fitted phi(s; mu, eps) with
/// gain k (dashed), one colour per frame, legend with mu, eps, k and the residual.
#[derive(Debug, Clone)]
pub struct ReconstructionFig {
    /// Title.
    pub title: String,
    /// Frames to draw (at most 4 read well).
    pub frames: Vec<ReconFrame>,
}

impl Figure for ReconstructionFig {
    fn size(&self) -> (u32, u32) {
        (1500, 680)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (top, rest) = root.split_vertically(36);
        top.draw(&Text::new(
            self.title.clone(),
            (20, 8),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(|e| e.to_string())?;
        let (left, right) = rest.split_horizontally(640);
        // Markers: circles in data units; the shape panel has equal scaling, so they stay round.
        let span = |f: fn(&(f64, f64)) -> f64| {
            let all = self
                .frames
                .iter()
                .flat_map(|fr| fr.points.iter().chain(&fr.centreline))
                .map(f);
            finite_range(all).map_or(0.0, |(lo, hi)| hi - lo)
        };
        let radius = 0.011 * span(|p| p.0).max(span(|p| p.1)).max(1e-12);
        let mut shapes = Vec::new();
        let mut curv = Vec::new();
        for (i, fr) in self.frames.iter().enumerate() {
            let c = FRAME_COLORS[i % FRAME_COLORS.len()];
            shapes.push(Series {
                width: 3,
                ..Series::solid(format!("t = {} s", fr.t), fr.centreline.clone(), c)
            });
            for (j, &(px, py)) in fr.points.iter().enumerate() {
                let ring: Vec<(f64, f64)> = (0..=16)
                    .map(|q| {
                        let a = std::f64::consts::TAU * q as f64 / 16.0;
                        (px + radius * a.cos(), py + radius * a.sin())
                    })
                    .collect();
                // The legend entry of the points is the last one (below every frame's).
                let label = if i + 1 == self.frames.len() && j == 0 {
                    "circles: labeled points"
                } else {
                    ""
                };
                shapes.push(Series {
                    width: 1,
                    ..Series::solid(label, ring, c)
                });
            }
            let res_mm = fr.residual_rms * 1e3;
            let res = if res_mm >= 0.01 {
                format!("{res_mm:.2} mm")
            } else {
                format!("{res_mm:.1e} mm")
            };
            curv.push(Series::solid(
                format!(
                    "t = {} s: mu = {:.4} m, eps = {:.2} 1/m, k = {:.3}, residual = {res}",
                    fr.t, fr.mu, fr.eps, fr.k
                ),
                fr.kappa.clone(),
                c,
            ));
            let label = if i + 1 == self.frames.len() {
                "dashed: fitted phi(s; mu, eps) with gain k"
            } else {
                ""
            };
            curv.push(Series {
                width: 3,
                ..Series::dashed(label, fr.phi.clone(), c)
            });
        }
        let mut p = Panel::new("labeled points and reconstruction", "x [m]", "y [m]");
        p.equal_aspect = true;
        p.legend = Some(SeriesLabelPosition::UpperLeft);
        draw_lines(&left, &p, &shapes)?;
        // Head room above the curves for the legend (one line per frame plus the phi entry).
        let (lo, hi) = padded(
            finite_range(curv.iter().flat_map(|s| s.pts.iter().map(|q| q.1))),
            0.04,
        );
        let rows = self.frames.len() as f64 + 1.0;
        let mut p = Panel::new(
            "curvature: reconstructed kappa(s) and fitted phi(s)",
            "arc length s [m]",
            "curvature kappa [1/m]",
        );
        p.yrange = Some((lo.min(0.0), hi + (0.12 + 0.09 * rows) * (hi - lo)));
        p.legend = Some(SeriesLabelPosition::UpperLeft);
        draw_lines(&right, &p, &curv)
    }
}

/// Writes a model folder's figures: `shape.svg` (arm shapes at the snapshot times),
/// `curvature.svg` (the curvature snapshots) and `states.svg` (mu(t) with alpha(t), eps(t)).
pub fn write_run_figures(
    dir: &Path,
    sc: &crate::schema::Scenario,
    run: &crate::run::ModelRun,
    png: bool,
) -> Result<()> {
    use crate::run::Model;
    let model_name = run.model.long_name();
    let shape = ShapeFig {
        title: format!("{}: arm shapes, {model_name}", sc.name),
        snaps: run
            .snapshots
            .iter()
            .map(|s| (s.t, s.x.as_slice(), s.y.as_slice()))
            .collect(),
    };
    write_figure(&dir.join("shape.svg"), &shape, png)?;
    let curv = CurvatureFig {
        title: format!("{}: curvature snapshots, {model_name}", sc.name),
        snaps: run
            .snapshots
            .iter()
            .map(|s| (s.t, s.s_kappa.as_slice(), s.kappa.as_slice()))
            .collect(),
    };
    write_figure(&dir.join("curvature.svg"), &curv, png)?;
    let (label, color) = match run.model {
        Model::Full => ("full model, projected", FULL_COLOR),
        Model::Rom => ("ROM", ROM_COLOR),
    };
    let states = StatesFig {
        title: format!("{}: (mu, eps) over time, {model_name}", sc.name),
        runs: vec![(
            label.to_string(),
            color,
            false,
            run.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
        )],
        alpha: crate::write::alpha_series(sc, run),
    };
    write_figure(&dir.join("states.svg"), &states, png)
}

/// Writes the comparison figures into `dir`: `compare_states.svg` (mu(t), eps(t) of both
/// models with alpha(t), the paper's Fig. compare-states) and `compare_shapes.svg` (shapes and
/// curvature at six of the snapshot times, full solid and ROM dashed, Fig. compare-rod).
pub fn write_compare_figures(
    dir: &Path,
    sc: &crate::schema::Scenario,
    c: &crate::compare::Comparison,
    png: bool,
) -> Result<()> {
    let (rom, full, d) = (&c.rom, &c.full, &c.diff);
    let fig = StatesFig {
        title: format!(
            "{}: ROM vs full model (projected); RMS diff mu {:.2} mm, eps {:.2} 1/m",
            sc.name,
            1e3 * d.mu_rms,
            d.eps_rms
        ),
        runs: vec![
            (
                "full model (projected)".into(),
                FULL_COLOR,
                false,
                full.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
            ),
            (
                "ROM".into(),
                ROM_COLOR,
                true,
                rom.samples.iter().map(|s| (s.t, s.mu, s.eps)).collect(),
            ),
        ],
        alpha: crate::write::alpha_series(sc, rom),
    };
    write_figure(&dir.join("compare_states.svg"), &fig, png)?;
    let n = rom.snapshots.len().min(full.snapshots.len());
    let step = n.div_ceil(6).max(1);
    let snaps = (0..n)
        .filter(|i| i % step == 0 || i + 1 == n)
        .map(|i| (full.snapshots[i].t, &full.snapshots[i], &rom.snapshots[i]))
        .collect();
    let fig = CompareSnapsFig {
        title: format!("{}: full model (solid) vs ROM (dashed)", sc.name),
        snaps,
    };
    write_figure(&dir.join("compare_shapes.svg"), &fig, png)
}

/// Colour of a stepper's series.
fn stepper_color(id: &str) -> RGBColor {
    match id {
        "position-verlet" => RGBColor(31, 119, 180),
        "pefrl" => RGBColor(44, 160, 44),
        "rk4" => RGBColor(255, 127, 14),
        "dopri5" => RGBColor(214, 39, 40),
        "dop853" => RGBColor(148, 103, 189),
        "tsit5" => RGBColor(140, 86, 75),
        "bs3" => RGBColor(227, 119, 194),
        "radau5" | "tr-bdf2" => RGBColor(23, 190, 207),
        id if id.starts_with("diffsol-") => RGBColor(188, 189, 34),
        id if id.starts_with("ode_solvers-") => RGBColor(127, 127, 127),
        _ => RGBColor(0, 0, 0),
    }
}

/// Work-precision figure: error against wall time (left) and against right-hand-side
/// evaluations (right), log-log, one series per stepper.
pub struct WorkPrecisionFig<'a> {
    /// The suite.
    pub suite: &'a rod_core::integrate::work_precision::Suite,
    /// Title.
    pub title: String,
    /// y-axis label (the model's error measure).
    pub ylabel: String,
}

/// The error measure of `model`, as an axis label.
pub fn error_label(model: &str) -> &'static str {
    match model {
        "oscillator" | "pendulum" => "error: max over samples of max(|dq|, |dp|) vs exact",
        "rom" => "error: max relative error in (mu, eps) over samples",
        "full" | "full-octopus" => "error: max relative error in tip position and curvature",
        _ => "error",
    }
}

fn log_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let (l, h) = (lo.log10().floor(), hi.log10().ceil());
    let h = if h <= l { l + 1.0 } else { h };
    // Slightly wider than the decades so that their end ticks are labelled.
    (0.999 * 10f64.powi(l as i32), 1.001 * 10f64.powi(h as i32))
}

fn sci(v: f64) -> String {
    let e = v.log10().round() as i32;
    if (v / 10f64.powi(e) - 1.0).abs() < 1e-6 {
        format!("1e{e}")
    } else {
        format!("{v:.0e}")
    }
}

impl WorkPrecisionFig<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        xlabel: &str,
        cost: impl Fn(&rod_core::integrate::work_precision::Measurement) -> f64,
    ) -> Result<(), String> {
        let rows: Vec<_> = self
            .suite
            .rows
            .iter()
            .filter(|r| r.error.is_finite() && r.error > 0.0 && cost(r) > 0.0)
            .collect();
        let (x0, x1) = log_range(rows.iter().map(|r| cost(r)));
        let (y0, y1) = log_range(rows.iter().map(|r| r.error));
        let mut chart = ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(78)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(self.ylabel.as_str())
            .x_label_formatter(&|v| sci(*v))
            .y_label_formatter(&|v| sci(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        for id in self.suite.steppers() {
            let c = stepper_color(&id);
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.stepper == id)
                .map(|r| (cost(r), r.error))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let style = ShapeStyle {
                color: c.to_rgba(),
                filled: false,
                stroke_width: 2,
            };
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(|e| e.to_string())?
                .label(id.clone())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (22, 0)], style)
                        + Circle::new((11, 0), 4, c.filled())
                });
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| e.to_string())
    }
}

impl Figure for WorkPrecisionFig<'_> {
    fn size(&self) -> (u32, u32) {
        (1300, 620)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (top, rest) = root.split_vertically(40);
        top.draw(&Text::new(
            self.title.clone(),
            (20, 10),
            ("sans-serif", 20).into_font(),
        ))
        .map_err(|e| e.to_string())?;
        let failed: Vec<String> = self
            .suite
            .rows
            .iter()
            .filter(|r| r.failure.is_some())
            .map(|r| format!("{} {:e}", r.stepper, r.setting))
            .collect();
        let rest = if failed.is_empty() {
            rest
        } else {
            let (main, foot) = rest.split_vertically(rest.dim_in_pixel().1 - 28);
            foot.draw(&Text::new(
                format!("not shown, run failed (unstable): {}", failed.join(", ")),
                (20, 4),
                ("sans-serif", 14).into_font(),
            ))
            .map_err(|e| e.to_string())?;
            main
        };
        let (left, right) = rest.split_horizontally(650);
        self.panel(&left, "wall time [s] (median of repeats)", |r| {
            r.wall_seconds
        })?;
        self.panel(&right, "right-hand-side evaluations (kicks)", |r| {
            r.rhs_evals as f64
        })
    }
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

/// The reconstruction figure of `fit points`, drawn from the files just written to `out` by
/// [`crate::fit_io::write_points_dir`]
/// (fit.csv, curvature.csv, shape.csv: the figure shows exactly what the files hold) and the
/// labeled points; frames without a reconstruction (NaN row in fit.csv) are left out.
pub fn reconstruction_figure(
    frames: &[crate::fit_io::Frame],
    method: fit::Method,
    out: &Path,
) -> Result<ReconstructionFig> {
    use crate::csv::Table;
    use crate::write::num;
    use rod_core::ansatz::{CurvatureAnsatz, Lorentzian};
    let fit_tab = Table::read(&out.join("fit.csv"))?;
    let curv_tab = Table::read(&out.join("curvature.csv"))?;
    let shape_tab = Table::read(&out.join("shape.csv"))?;
    let col = |t: &Table, names: &[&str]| -> Result<Vec<usize>> {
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
        let ans = Lorentzian::new(k).map_err(|e| ScenarioError::Failed(e.to_string()))?;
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
        figs.push(ReconFrame {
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
        fit::Method::Model => "model method: kappa(s) is the fitted phi, solid and dashed coincide",
        fit::Method::Spline => {
            "spline method: kappa(s) of the smoothing spline, projected onto phi"
        }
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
    Ok(ReconstructionFig {
        title: format!("fit points ({how}): {which}{note}"),
        frames: figs,
    })
}
