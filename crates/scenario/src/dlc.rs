//! DeepLabCut tracking files: labelled arm points of every video frame, in pixels, read into
//! frames of points in metres for [`fit::fit_points`] (`bendprop fit points --format dlc`).
//!
//! # The file
//!
//! The CSV that DeepLabCut writes (pandas with a column MultiIndex): header rows
//!
//! ```text
//! scorer,DLC_resnet50_armJan1shuffle1_100000,DLC_resnet50_...,...
//! bodyparts,base,base,base,p1,p1,p1,...
//! coords,x,y,likelihood,x,y,likelihood,...
//! 0,412.3,288.1,0.998,405.0,270.4,0.991,...
//! ```
//!
//! then one row per video frame. The multi-animal form has an `individuals` row between
//! `scorer` and `bodyparts`. Analysed videos carry one index column (the frame number);
//! labelled-data files (`CollectedData_*.csv`) carry three (`labeled-data`, the video, the
//! image name), their header rows padded with empty cells: every count of index columns is
//! accepted (the first non-empty cell of the `scorer` row starts the data). The index cells
//! are not read: frames are numbered from 0 in file order and t = frame / fps. Cells may be
//! quoted (`"a,b"`), lines may end in CRLF, a UTF-8 byte-order mark is skipped.
//!
//! # Points kept
//!
//! The body parts (of the first individual, or `individual`) in file order, or the ones named
//! in `bodyparts` in that order, run from base to tip. A point is dropped when its likelihood
//! is below the threshold (default 0.6) or its x or y cell is empty (pandas writes NaN as an
//! empty cell) or `NaN`. A frame whose base point is dropped, or that keeps fewer than
//! `min_points` points (default 4), is skipped and counted. Pixels become metres by a scale
//! (metres per pixel, or two calibration points and their distance); the image's y axis
//! points down, so y is flipped to the lab's y up unless `y_down` is false.
//!
//! Labelled-data files hold manual labels without `likelihood` columns: every labelled point
//! is kept (a manual label counts as likelihood 1) and only empty cells are dropped; the
//! threshold has nothing to act on ([`DlcFrames::has_likelihood`] says so).
//!
//! pandas writes the index's names, when the index has them, as one more header row below
//! `coords` (its data cells all empty, e.g. `frame,,,`): that row is skipped, not a frame.
//!
//! Bad files are refused with the file, the 1-based line and the column: wrong or missing
//! header rows, unknown coordinates, a body part named twice, likelihood columns for some
//! body parts only, a row of the wrong width, non-numeric or infinite cells, likelihoods
//! outside [0, 1], and a file with no frame left after the threshold.

use crate::error::{Result, ScenarioError};
use crate::fit_io::Frame;
use crate::write::num;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Default likelihood threshold [-]: points below it are dropped.
pub const DEFAULT_LIKELIHOOD: f64 = 0.6;
/// Default least number of points of a frame (the base included).
pub const DEFAULT_MIN_POINTS: usize = 4;
/// Default video frame rate [1/s].
pub const DEFAULT_FPS: f64 = 30.0;
/// The least `min_points` accepted: the model fit with a fixed gain needs 4 points.
pub const LEAST_MIN_POINTS: usize = 4;

/// How pixels become metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PixelScale {
    /// A known scale [m/px] (> 0).
    MetresPerPixel(f64),
    /// Two points of the image [px] a known distance apart [m] (e.g. the ends of a ruler):
    /// scale = distance / |b - a|.
    Calibration {
        /// First point (x, y) [px].
        a: [f64; 2],
        /// Second point (x, y) [px].
        b: [f64; 2],
        /// Their distance [m] (> 0).
        distance: f64,
    },
}

impl PixelScale {
    /// The scale [m/px], validated (finite and > 0; two distinct calibration points).
    pub fn metres_per_pixel(&self) -> Result<f64> {
        match *self {
            PixelScale::MetresPerPixel(s) => {
                if s.is_finite() && s > 0.0 {
                    Ok(s)
                } else {
                    Err(ScenarioError::field(
                        "scale",
                        format!("metres per pixel must be finite and > 0, got {s}"),
                    ))
                }
            }
            PixelScale::Calibration { a, b, distance } => {
                if !a.iter().chain(&b).all(|v| v.is_finite()) {
                    return Err(ScenarioError::field(
                        "calibrate",
                        "calibration points must be finite",
                    ));
                }
                if !(distance.is_finite() && distance > 0.0) {
                    return Err(ScenarioError::field(
                        "calibrate",
                        format!("the distance must be finite and > 0 m, got {distance}"),
                    ));
                }
                let px = (b[0] - a[0]).hypot(b[1] - a[1]);
                if px <= 0.0 {
                    return Err(ScenarioError::field(
                        "calibrate",
                        format!(
                            "the two calibration points coincide at ({}, {}) px",
                            a[0], a[1]
                        ),
                    ));
                }
                Ok(distance / px)
            }
        }
    }
}

/// Options of [`read_dlc`] (the flags of `fit points --format dlc`).
#[derive(Debug, Clone, PartialEq)]
pub struct DlcOptions {
    /// Body parts from base to tip; `None`: all of the individual's, in file order.
    pub bodyparts: Option<Vec<String>>,
    /// Individual of a multi-animal file; `None`: the first. Must be `None` for a
    /// single-animal file.
    pub individual: Option<String>,
    /// Likelihood threshold in [0, 1]: points below it are dropped (default 0.6).
    pub likelihood: f64,
    /// Frames keeping fewer points are skipped (default 4, at least 4).
    pub min_points: usize,
    /// Pixel scale.
    pub scale: PixelScale,
    /// Frame rate [1/s] (> 0; default 30): t = frame / fps.
    pub fps: f64,
    /// The file's y axis points down (image coordinates; default): y is flipped to the lab's
    /// y up. `false` for files already in y-up coordinates.
    pub y_down: bool,
}

impl DlcOptions {
    /// The defaults with this pixel scale.
    pub fn new(scale: PixelScale) -> Self {
        Self {
            bodyparts: None,
            individual: None,
            likelihood: DEFAULT_LIKELIHOOD,
            min_points: DEFAULT_MIN_POINTS,
            scale,
            fps: DEFAULT_FPS,
            y_down: true,
        }
    }

    /// Checks every option; errors name it (`likelihood`, `min_points`, `fps`, `scale`,
    /// `calibrate`, `bodyparts`).
    pub fn validate(&self) -> Result<()> {
        if !(self.likelihood.is_finite() && (0.0..=1.0).contains(&self.likelihood)) {
            return Err(ScenarioError::field(
                "likelihood",
                format!("the threshold must be in [0, 1], got {}", self.likelihood),
            ));
        }
        if self.min_points < LEAST_MIN_POINTS {
            return Err(ScenarioError::field(
                "min_points",
                format!(
                    "at least {LEAST_MIN_POINTS} points per frame (the base and three more), got {}",
                    self.min_points
                ),
            ));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(ScenarioError::field(
                "fps",
                format!("the frame rate must be finite and > 0, got {}", self.fps),
            ));
        }
        self.scale.metres_per_pixel()?;
        if let Some(b) = &self.bodyparts {
            if b.is_empty() {
                return Err(ScenarioError::field("bodyparts", "no body part named"));
            }
            for (i, n) in b.iter().enumerate() {
                if n.trim().is_empty() {
                    return Err(ScenarioError::field(
                        "bodyparts",
                        format!("body part {} of the list is empty", i + 1),
                    ));
                }
                if b[..i].contains(n) {
                    return Err(ScenarioError::field(
                        "bodyparts",
                        format!("`{n}` is named twice"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The columns of one body part of one individual (0-based column indices of the file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BodyPartColumns {
    /// Individual (multi-animal files), `None` for single-animal files.
    pub individual: Option<String>,
    /// Body part name.
    pub bodypart: String,
    /// Column of x [px].
    pub x: usize,
    /// Column of y [px].
    pub y: usize,
    /// Column of the likelihood [-], if the file has them.
    pub likelihood: Option<usize>,
}

/// A DeepLabCut CSV, parsed and checked: its header structure and its data cells.
#[derive(Debug, Clone)]
pub struct DlcTable {
    /// The file read.
    pub path: PathBuf,
    /// The scorer (network or annotator) of the first data column.
    pub scorer: String,
    /// Number of index columns before the data (1 for analysed videos, 3 for labelled data).
    pub index_columns: usize,
    /// Individuals in file order (empty for a single-animal file).
    pub individuals: Vec<String>,
    /// Body parts with their columns, in file order.
    pub parts: Vec<BodyPartColumns>,
    /// Whether the file has likelihood columns.
    pub has_likelihood: bool,
    /// Number of header rows (3, or 4 with `individuals`).
    pub header_rows: usize,
    cells: Vec<Vec<String>>,
    lines: Vec<usize>,
    names: Vec<String>,
}

/// Splits one CSV line into trimmed cells; double quotes group a cell (`""` is a quote).
fn split_line(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut cells = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', false) if cur.trim().is_empty() => {
                cur.clear();
                quoted = true;
            }
            ('"', true) => {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    cur.push('"');
                } else {
                    quoted = false;
                }
            }
            (',', false) => cells.push(std::mem::take(&mut cur).trim().to_string()),
            (c, _) => cur.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted cell".into());
    }
    cells.push(cur.trim().to_string());
    Ok(cells)
}

/// Whether `r` (the row right below `coords`) is the row of index names that pandas writes
/// for a named index: every data cell empty and index cells that name rather than number a
/// frame (not a number, not an image path such as `labeled-data/...` or `img001.png`).
fn is_index_names_row(r: &[String], index_columns: usize) -> bool {
    let data_empty = r.iter().skip(index_columns).all(|c| c.is_empty());
    let looks_like_frame = |c: &String| {
        let lower = c.to_ascii_lowercase();
        c.parse::<f64>().is_ok()
            || lower.starts_with("labeled-data")
            || c.contains(['/', '\\'])
            || [".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"]
                .iter()
                .any(|e| lower.ends_with(e))
    };
    data_empty && !r.iter().take(index_columns).any(looks_like_frame)
}

/// 1-based spreadsheet-style column name (1 -> A, 27 -> AA).
fn column_letters(col: usize) -> String {
    let mut n = col + 1;
    let mut s = Vec::new();
    while n > 0 {
        let r = (n - 1) % 26;
        s.push(b'A' + r as u8);
        n = (n - 1) / 26;
    }
    s.reverse();
    String::from_utf8(s).unwrap_or_default()
}

impl DlcTable {
    /// Reads and checks `path` (see the module docs).
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| {
            ScenarioError::input(Some(path), None, None, format!("cannot read: {e}"))
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let upto = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = upto.iter().filter(|&&b| b == b'\n').count() + 1;
            ScenarioError::input(Some(path), Some(line), None, "the file is not UTF-8 text")
        })?;
        Self::parse(&text, path)
    }

    /// The column's name in messages: its number and letter, and what the header says.
    fn col_name(&self, c: usize) -> String {
        self.names
            .get(c)
            .cloned()
            .unwrap_or_else(|| format!("column {} ({})", c + 1, column_letters(c)))
    }

    /// Parses CSV text read from `path` (the path names the file in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let err = |line: usize, field: Option<&str>, msg: String| {
            ScenarioError::input(Some(path), Some(line), field, msg)
        };
        let mut rows: Vec<(usize, Vec<String>)> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            if raw.trim().is_empty() {
                continue;
            }
            let cells = split_line(raw).map_err(|m| err(i + 1, None, m))?;
            rows.push((i + 1, cells));
        }
        let expect = "a DeepLabCut CSV starts with the header rows `scorer`, [`individuals`,] \
                      `bodyparts`, `coords` (for a `t,x,y` file use --format long)";
        let Some((l0, first)) = rows.first() else {
            return Err(err(1, None, format!("empty file: {expect}")));
        };
        if first[0] != "scorer" {
            return Err(err(
                *l0,
                Some("column 1 (A)"),
                format!("found `{}`: {expect}", first[0]),
            ));
        }
        let multi = rows.get(1).is_some_and(|(_, r)| r[0] == "individuals");
        let want: &[&str] = if multi {
            &["scorer", "individuals", "bodyparts", "coords"]
        } else {
            &["scorer", "bodyparts", "coords"]
        };
        for (k, w) in want.iter().enumerate() {
            match rows.get(k) {
                Some((_, r)) if r[0] == *w => {}
                Some((l, r)) => {
                    return Err(err(
                        *l,
                        Some("column 1 (A)"),
                        format!(
                            "header row {} must be `{w}`, found `{}`: {expect}",
                            k + 1,
                            r[0]
                        ),
                    ))
                }
                None => {
                    return Err(err(
                        rows.last().map_or(1, |r| r.0 + 1),
                        None,
                        format!("missing header row `{w}`: {expect}"),
                    ))
                }
            }
        }
        let nh = want.len();
        let width = first.len();
        for (l, r) in &rows[..nh] {
            if r.len() != width {
                return Err(err(
                    *l,
                    None,
                    format!(
                        "header row `{}` has {} cells, the `scorer` row {width}",
                        r[0],
                        r.len()
                    ),
                ));
            }
        }
        // Index columns: the scorer row is empty above them.
        let index_columns = first
            .iter()
            .skip(1)
            .position(|c| !c.is_empty())
            .map(|p| p + 1)
            .ok_or_else(|| err(*l0, None, "the `scorer` row names no data column".into()))?;
        for (l, r) in &rows[..nh] {
            if let Some(c) = (1..index_columns).find(|&c| !r[c].is_empty()) {
                return Err(err(
                    *l,
                    Some(&format!("column {} ({})", c + 1, column_letters(c))),
                    format!(
                        "`{}` in an index column (the `scorer` row is empty there)",
                        r[c]
                    ),
                ));
            }
            if let Some(c) = (index_columns..width).find(|&c| r[c].is_empty()) {
                return Err(err(
                    *l,
                    Some(&format!("column {} ({})", c + 1, column_letters(c))),
                    format!("empty `{}` cell of a data column", r[0]),
                ));
            }
        }
        let (ind_row, bp_row, co_row) = if multi {
            (Some(&rows[1]), &rows[2], &rows[3])
        } else {
            (None, &rows[1], &rows[2])
        };
        let mut names = vec![String::new(); width];
        let mut parts: Vec<BodyPartColumns> = Vec::new();
        let mut individuals: Vec<String> = Vec::new();
        type Coords = (Option<usize>, Option<usize>, Option<usize>);
        let mut coords: Vec<Coords> = Vec::new();
        for c in index_columns..width {
            let ind = ind_row.map(|r| r.1[c].clone());
            let bp = bp_row.1[c].clone();
            let co = co_row.1[c].as_str();
            let label = match &ind {
                Some(i) => format!("column {} ({}: {i}/{bp}/{co})", c + 1, column_letters(c)),
                None => format!("column {} ({}: {bp}/{co})", c + 1, column_letters(c)),
            };
            names[c] = label.clone();
            if let Some(i) = &ind {
                if !individuals.contains(i) {
                    individuals.push(i.clone());
                }
            }
            let k = match parts
                .iter()
                .position(|p| p.individual == ind && p.bodypart == bp)
            {
                Some(k) => k,
                None => {
                    parts.push(BodyPartColumns {
                        individual: ind.clone(),
                        bodypart: bp.clone(),
                        x: usize::MAX,
                        y: usize::MAX,
                        likelihood: None,
                    });
                    coords.push((None, None, None));
                    parts.len() - 1
                }
            };
            let slot = match co {
                "x" => &mut coords[k].0,
                "y" => &mut coords[k].1,
                "likelihood" => &mut coords[k].2,
                other => {
                    return Err(err(
                        co_row.0,
                        Some(&label),
                        format!("unknown coordinate `{other}` (expected x, y or likelihood)"),
                    ))
                }
            };
            if let Some(prev) = *slot {
                let who = match &ind {
                    Some(i) => format!("body part `{bp}` of individual `{i}`"),
                    None => format!("body part `{bp}`"),
                };
                return Err(err(
                    bp_row.0,
                    Some(&label),
                    format!(
                        "{who} is named twice: its `{co}` is in column {} ({}) and column {} ({})",
                        prev + 1,
                        column_letters(prev),
                        c + 1,
                        column_letters(c)
                    ),
                ));
            }
            *slot = Some(c);
        }
        let with_l = coords.iter().filter(|c| c.2.is_some()).count();
        for (p, c) in parts.iter_mut().zip(&coords) {
            let who = match &p.individual {
                Some(i) => format!("body part `{}` of individual `{i}`", p.bodypart),
                None => format!("body part `{}`", p.bodypart),
            };
            let first_col = [c.0, c.1, c.2].into_iter().flatten().min().unwrap_or(0);
            let field = format!("column {} ({})", first_col + 1, column_letters(first_col));
            for (v, name) in [(c.0, "x"), (c.1, "y")] {
                if v.is_none() {
                    return Err(err(
                        co_row.0,
                        Some(&field),
                        format!("{who} has no `{name}` column"),
                    ));
                }
            }
            if c.2.is_none() && with_l > 0 {
                return Err(err(
                    co_row.0,
                    Some(&field),
                    format!(
                        "{who} has no `likelihood` column (the other body parts have one: \
                         every body part needs x, y, likelihood)"
                    ),
                ));
            }
            p.x = c.0.unwrap_or_default();
            p.y = c.1.unwrap_or_default();
            p.likelihood = c.2;
        }
        let scorer = first[index_columns].clone();
        let mut cells = Vec::with_capacity(rows.len() - nh);
        let mut lines = Vec::with_capacity(rows.len() - nh);
        for (k, (l, r)) in rows.into_iter().skip(nh).enumerate() {
            if k == 0 && is_index_names_row(&r, index_columns) {
                continue;
            }
            if r.len() != width {
                return Err(err(
                    l,
                    None,
                    format!(
                        "expected {width} cells ({index_columns} index + {} data columns, as the header), found {}",
                        width - index_columns,
                        r.len()
                    ),
                ));
            }
            cells.push(r);
            lines.push(l);
        }
        Ok(Self {
            path: path.to_path_buf(),
            scorer,
            index_columns,
            individuals,
            has_likelihood: with_l > 0,
            parts,
            header_rows: nh,
            cells,
            lines,
            names,
        })
    }

    /// Number of data rows (video frames).
    pub fn frames(&self) -> usize {
        self.cells.len()
    }

    /// Body parts of `individual` (`None`: the first individual, or the single animal) in file
    /// order.
    pub fn bodyparts(&self, individual: Option<&str>) -> Vec<&str> {
        let ind = individual.or(self.individuals.first().map(String::as_str));
        self.parts
            .iter()
            .filter(|p| p.individual.as_deref() == ind)
            .map(|p| p.bodypart.as_str())
            .collect()
    }

    /// A number cell: `Ok(None)` for an empty or `NaN` cell, an error naming the line and the
    /// column for anything else that is not a finite number.
    fn cell(&self, r: usize, c: usize) -> Result<Option<f64>> {
        let s = self.cells[r][c].as_str();
        if s.is_empty() || s.eq_ignore_ascii_case("nan") {
            return Ok(None);
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => Err(ScenarioError::input(
                Some(&self.path),
                Some(self.lines[r]),
                Some(&self.col_name(c)),
                format!("`{s}` is not a finite number"),
            )),
            Err(_) => Err(ScenarioError::input(
                Some(&self.path),
                Some(self.lines[r]),
                Some(&self.col_name(c)),
                format!("`{s}` is not a number"),
            )),
        }
    }

    /// Every frame's kept points in metres (see the module docs for what is kept).
    pub fn select(&self, opts: &DlcOptions) -> Result<DlcFrames> {
        opts.validate()?;
        let scale = opts.scale.metres_per_pixel()?;
        let individual = match (&opts.individual, self.individuals.is_empty()) {
            (Some(i), true) => {
                return Err(ScenarioError::field(
                    "individual",
                    format!(
                        "`{i}` asked for, but {} is a single-animal file (no `individuals` row)",
                        self.path.display()
                    ),
                ))
            }
            (Some(i), false) => {
                if !self.individuals.contains(i) {
                    return Err(ScenarioError::field(
                        "individual",
                        format!(
                            "no individual `{i}` in {}; it has {}",
                            self.path.display(),
                            self.individuals.join(", ")
                        ),
                    ));
                }
                Some(i.clone())
            }
            (None, false) => Some(self.individuals[0].clone()),
            (None, true) => None,
        };
        let mine: Vec<&BodyPartColumns> = self
            .parts
            .iter()
            .filter(|p| p.individual == individual)
            .collect();
        let chosen: Vec<&BodyPartColumns> = match &opts.bodyparts {
            None => mine.clone(),
            Some(names) => {
                let mut v = Vec::with_capacity(names.len());
                for n in names {
                    let n = n.trim();
                    match mine.iter().find(|p| p.bodypart == n) {
                        Some(p) => v.push(*p),
                        None => {
                            return Err(ScenarioError::field(
                                "bodyparts",
                                format!(
                                    "no body part `{n}`{} in {}; it has {}",
                                    individual
                                        .as_ref()
                                        .map(|i| format!(" of individual `{i}`"))
                                        .unwrap_or_default(),
                                    self.path.display(),
                                    mine.iter()
                                        .map(|p| p.bodypart.as_str())
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                ),
                            ))
                        }
                    }
                }
                v
            }
        };
        if chosen.len() < opts.min_points {
            return Err(ScenarioError::field(
                "min_points",
                format!(
                    "{} body parts selected ({}), fewer than the {} points a frame needs",
                    chosen.len(),
                    chosen
                        .iter()
                        .map(|p| p.bodypart.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    opts.min_points
                ),
            ));
        }
        let sy = if opts.y_down { -scale } else { scale };
        let mut out = DlcFrames {
            source: self.path.clone(),
            individual: individual.clone(),
            bodyparts: chosen.iter().map(|p| p.bodypart.clone()).collect(),
            metres_per_pixel: scale,
            fps: opts.fps,
            likelihood: opts.likelihood,
            has_likelihood: self.has_likelihood,
            min_points: opts.min_points,
            total_frames: self.cells.len(),
            dropped_points: 0,
            frames: Vec::new(),
            skipped: Vec::new(),
        };
        for r in 0..self.cells.len() {
            let t = r as f64 / opts.fps;
            let mut f = DlcFrame {
                frame: r,
                t,
                line: self.lines[r],
                x: Vec::with_capacity(chosen.len()),
                y: Vec::with_capacity(chosen.len()),
                bodyparts: Vec::with_capacity(chosen.len()),
                dropped: 0,
            };
            for (k, p) in chosen.iter().enumerate() {
                let x = self.cell(r, p.x)?;
                let y = self.cell(r, p.y)?;
                let l = match p.likelihood {
                    Some(c) => {
                        let l = self.cell(r, c)?;
                        if let Some(v) = l {
                            if !(0.0..=1.0).contains(&v) {
                                return Err(ScenarioError::input(
                                    Some(&self.path),
                                    Some(self.lines[r]),
                                    Some(&self.col_name(c)),
                                    format!("likelihood {v} is outside [0, 1]"),
                                ));
                            }
                        }
                        l
                    }
                    None => Some(1.0),
                };
                match (x, y, l) {
                    (Some(x), Some(y), Some(l)) if l >= opts.likelihood => {
                        f.x.push(x * scale);
                        f.y.push(y * sy);
                        f.bodyparts.push(k);
                    }
                    _ => f.dropped += 1,
                }
            }
            out.dropped_points += f.dropped;
            let reason = if f.bodyparts.first() != Some(&0) {
                Some(SkipReason::BaseDropped)
            } else if f.x.len() < opts.min_points {
                Some(SkipReason::TooFewPoints { kept: f.x.len() })
            } else {
                None
            };
            match reason {
                Some(reason) => out.skipped.push(SkippedFrame {
                    frame: r,
                    t,
                    line: self.lines[r],
                    dropped: f.dropped,
                    reason,
                }),
                None => out.frames.push(f),
            }
        }
        if out.frames.is_empty() {
            let base = out.skipped_base();
            return Err(ScenarioError::input(
                Some(&self.path),
                None,
                Some("likelihood"),
                if out.total_frames == 0 {
                    "no data rows below the header".to_string()
                } else {
                    format!(
                        "no frame left: of {} frames, {base} have the base point `{}` dropped and \
                         {} keep fewer than {} points at likelihood >= {} (lower --likelihood or \
                         --min-points, or choose --bodyparts)",
                        out.total_frames,
                        out.bodyparts[0],
                        out.skipped.len() - base,
                        opts.min_points,
                        opts.likelihood
                    )
                },
            ));
        }
        Ok(out)
    }
}

/// Why a frame was skipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The base point (the first body part) was dropped.
    BaseDropped,
    /// Fewer than `min_points` points kept.
    TooFewPoints {
        /// Points kept.
        kept: usize,
    },
}

/// A frame that was not kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkippedFrame {
    /// Frame number (0-based, file order).
    pub frame: usize,
    /// Its time [s].
    pub t: f64,
    /// 1-based line in the file.
    pub line: usize,
    /// Points dropped (below the threshold or empty).
    pub dropped: usize,
    /// Why.
    pub reason: SkipReason,
}

/// One kept frame: its points in metres, base first.
#[derive(Debug, Clone, PartialEq)]
pub struct DlcFrame {
    /// Frame number (0-based, file order).
    pub frame: usize,
    /// Time t = frame / fps [s].
    pub t: f64,
    /// 1-based line in the file.
    pub line: usize,
    /// x [m] of the kept points.
    pub x: Vec<f64>,
    /// y [m] of the kept points (y up unless the options say otherwise).
    pub y: Vec<f64>,
    /// Index into [`DlcFrames::bodyparts`] of each kept point (increasing; 0 = the base).
    pub bodyparts: Vec<usize>,
    /// Points of this frame dropped (below the likelihood threshold or empty).
    pub dropped: usize,
}

/// What [`read_dlc`] returns: the kept frames and what was left out.
#[derive(Debug, Clone, PartialEq)]
pub struct DlcFrames {
    /// The file read.
    pub source: PathBuf,
    /// The individual read (multi-animal files), `None` for a single-animal file.
    pub individual: Option<String>,
    /// Body parts from base to tip.
    pub bodyparts: Vec<String>,
    /// Scale used [m/px].
    pub metres_per_pixel: f64,
    /// Frame rate used [1/s].
    pub fps: f64,
    /// Likelihood threshold used [-].
    pub likelihood: f64,
    /// Whether the file has likelihood columns (labelled-data files have none: every
    /// labelled point is kept).
    pub has_likelihood: bool,
    /// Least points of a kept frame.
    pub min_points: usize,
    /// Data rows of the file (video frames).
    pub total_frames: usize,
    /// Points dropped over all frames, kept or skipped.
    pub dropped_points: usize,
    /// Kept frames, in file order.
    pub frames: Vec<DlcFrame>,
    /// Skipped frames, in file order.
    pub skipped: Vec<SkippedFrame>,
}

impl DlcFrames {
    /// Skipped frames whose base point was dropped.
    pub fn skipped_base(&self) -> usize {
        self.skipped
            .iter()
            .filter(|s| s.reason == SkipReason::BaseDropped)
            .count()
    }

    /// The kept frames as `fit points` frames (t, x, y, line) for
    /// [`crate::fit_io::fit_frames`] and the writers.
    pub fn to_fit_frames(&self) -> Vec<Frame> {
        self.frames
            .iter()
            .map(|f| Frame {
                t: f.t,
                x: f.x.clone(),
                y: f.y.clone(),
                line: f.line,
            })
            .collect()
    }

    /// A one-line account: frames kept and skipped (the first skipped frame numbers), points
    /// dropped.
    pub fn report(&self) -> String {
        let base = self.skipped_base();
        let who = match &self.individual {
            Some(i) => format!("individual `{i}`: "),
            None => String::new(),
        };
        let dropped = if self.has_likelihood {
            format!("below likelihood {} or empty", self.likelihood)
        } else {
            "empty (no likelihood columns: every labelled point kept)".to_string()
        };
        let mut text = format!(
            "{who}{} of {} frames kept ({} skipped: {base} with the base point dropped, {} with \
             fewer than {} points), {} of {} points dropped {dropped}",
            self.frames.len(),
            self.total_frames,
            self.skipped.len(),
            self.skipped.len() - base,
            self.min_points,
            self.dropped_points,
            self.total_frames * self.bodyparts.len(),
        );
        if !self.skipped.is_empty() {
            const SHOWN: usize = 10;
            let list: Vec<String> = self
                .skipped
                .iter()
                .take(SHOWN)
                .map(|f| f.frame.to_string())
                .collect();
            let more = if self.skipped.len() > SHOWN {
                ", ..."
            } else {
                ""
            };
            let _ = write!(text, "; skipped frames {}{more}", list.join(", "));
        }
        text
    }
}

/// Reads a DeepLabCut CSV and keeps the frames and points `opts` asks for (see the module
/// docs). Errors name the file, the line and the column (or the option).
pub fn read_dlc(path: &Path, opts: &DlcOptions) -> Result<DlcFrames> {
    opts.validate()?;
    DlcTable::read(path)?.select(opts)
}

/// Writing DeepLabCut CSVs (test data, synthetic videos): the header of `scorer`,
/// `individuals` (when given), the body parts and their `x,y,likelihood` columns, one index
/// column of frame numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct DlcWriter {
    /// Scorer name written over every data column.
    pub scorer: String,
    /// Individuals (empty: a single-animal file).
    pub individuals: Vec<String>,
    /// Body parts of each individual, base first.
    pub bodyparts: Vec<String>,
}

impl DlcWriter {
    /// The CSV text of `frames`: per frame, per individual then body part, (x [px], y [px],
    /// likelihood); a non-finite x or y is written as an empty cell, as pandas writes NaN.
    pub fn csv(&self, frames: &[Vec<[f64; 3]>]) -> String {
        let inds: Vec<Option<&str>> = if self.individuals.is_empty() {
            vec![None]
        } else {
            self.individuals.iter().map(|s| Some(s.as_str())).collect()
        };
        let mut o = String::from("scorer");
        let cols = inds.len() * self.bodyparts.len();
        for _ in 0..3 * cols {
            let _ = write!(o, ",{}", self.scorer);
        }
        o.push('\n');
        if !self.individuals.is_empty() {
            o.push_str("individuals");
            for i in &self.individuals {
                for _ in 0..3 * self.bodyparts.len() {
                    let _ = write!(o, ",{i}");
                }
            }
            o.push('\n');
        }
        o.push_str("bodyparts");
        for _ in &inds {
            for b in &self.bodyparts {
                let _ = write!(o, ",{b},{b},{b}");
            }
        }
        o.push_str("\ncoords");
        for _ in 0..cols {
            o.push_str(",x,y,likelihood");
        }
        o.push('\n');
        for (n, f) in frames.iter().enumerate() {
            let _ = write!(o, "{n}");
            for p in f.iter().take(cols) {
                for v in p {
                    if v.is_finite() {
                        let _ = write!(o, ",{}", num(*v));
                    } else {
                        o.push(',');
                    }
                }
            }
            o.push('\n');
        }
        o
    }
}

/// The figure of the field-data pipeline (docs/field-data.md): data, reconstruction and
/// model in one figure.
#[cfg(feature = "figures")]
pub mod figure {
    use crate::figures::{draw_lines, Figure, Panel, Series, FRAME_COLORS, FULL_COLOR, ROM_COLOR};
    use plotters::coord::Shift;
    use plotters::prelude::*;

    /// One video frame shown on the shape panel.
    #[derive(Debug, Clone)]
    pub struct FieldFrame {
        /// Time [s].
        pub t: f64,
        /// The labelled points read from the file (x, y) [m], base first.
        pub points: Vec<(f64, f64)>,
        /// The reconstructed centreline (x, y) [m].
        pub reconstruction: Vec<(f64, f64)>,
        /// The arm that was filmed (x, y) [m], in the same frame as the points.
        pub truth: Vec<(f64, f64)>,
    }

    /// Left: labelled points (circles), reconstructed centreline (solid) and the filmed arm
    /// (thin dashed) of a few frames; right: mu(t) and eps(t) reconstructed frame by frame
    /// (crosses), the filmed arm's own projection (thick solid), the model (thick dashed) and,
    /// when given, the model with the activation fitted to the reconstruction (thin solid,
    /// green, with a dot at each of its points).
    #[derive(Debug, Clone)]
    pub struct FieldFig {
        /// Title.
        pub title: String,
        /// Frames of the shape panel (4 read well).
        pub frames: Vec<FieldFrame>,
        /// (t [s], mu [m], eps [1/m]) reconstructed from the points, one per kept frame.
        pub reconstructed: Vec<(f64, f64, f64)>,
        /// (t, mu, eps) of the filmed arm's projection (the truth).
        pub truth: Vec<(f64, f64, f64)>,
        /// Label of the truth.
        pub truth_label: String,
        /// (t, mu, eps) of the model.
        pub model: Vec<(f64, f64, f64)>,
        /// Label of the model.
        pub model_label: String,
        /// (t, mu, eps) of the model with the fitted activation (e.g. `control::track` on
        /// the reconstruction), at the frame times; empty: not drawn.
        pub fitted: Vec<(f64, f64, f64)>,
        /// Label of the fitted model.
        pub fitted_label: String,
    }

    /// Colour of the fitted model's line.
    pub const FITTED_COLOR: RGBColor = RGBColor(44, 160, 44);

    /// Small diamonds of half-size (dx, dy) at `pts` (closed four-point series, unlabelled).
    fn dots(pts: &[(f64, f64)], d: (f64, f64), c: RGBColor) -> Vec<Series> {
        pts.iter()
            .map(|&(x, y)| {
                let ring = vec![
                    (x - d.0, y),
                    (x, y + d.1),
                    (x + d.0, y),
                    (x, y - d.1),
                    (x - d.0, y),
                ];
                Series::solid("", ring, c)
            })
            .collect()
    }

    /// Crosses of half-size (dx, dy) at `pts` as two-point series, the first one labelled.
    fn crosses(pts: &[(f64, f64)], d: (f64, f64), label: &str, c: RGBColor) -> Vec<Series> {
        let mut out = Vec::with_capacity(2 * pts.len());
        for (i, &(x, y)) in pts.iter().enumerate() {
            let l = if i == 0 { label } else { "" };
            out.push(Series::solid(l, vec![(x - d.0, y), (x + d.0, y)], c));
            out.push(Series::solid("", vec![(x, y - d.1), (x, y + d.1)], c));
        }
        out
    }

    fn span(v: impl Iterator<Item = f64>) -> f64 {
        let (lo, hi) = v
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        if hi > lo {
            hi - lo
        } else {
            1.0
        }
    }

    impl Figure for FieldFig {
        fn size(&self) -> (u32, u32) {
            (1500, 760)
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
            let all = || {
                self.frames
                    .iter()
                    .flat_map(|f| f.points.iter().chain(&f.truth))
            };
            let r = 0.011 * span(all().map(|p| p.0)).max(span(all().map(|p| p.1)));
            let mut shapes = Vec::new();
            for (i, fr) in self.frames.iter().enumerate() {
                let c = FRAME_COLORS[i % FRAME_COLORS.len()];
                shapes.push(Series {
                    width: 3,
                    ..Series::solid(
                        format!("t = {:.3} s: reconstruction", fr.t),
                        fr.reconstruction.clone(),
                        c,
                    )
                });
                let last = i + 1 == self.frames.len();
                shapes.push(Series {
                    width: 1,
                    ..Series::dashed(
                        if last { "dashed: the filmed arm" } else { "" },
                        fr.truth.clone(),
                        RGBColor(60, 60, 60),
                    )
                });
                for (j, &(px, py)) in fr.points.iter().enumerate() {
                    let ring: Vec<(f64, f64)> = (0..=16)
                        .map(|q| {
                            let a = std::f64::consts::TAU * q as f64 / 16.0;
                            (px + r * a.cos(), py + r * a.sin())
                        })
                        .collect();
                    let label = if last && j == 0 {
                        "circles: labelled points kept"
                    } else {
                        ""
                    };
                    shapes.push(Series {
                        width: 1,
                        ..Series::solid(label, ring, c)
                    });
                }
            }
            let mut p = Panel::new(
                "data (camera frame, metres) and reconstruction",
                "x [m]",
                "y [m]",
            );
            p.equal_aspect = true;
            p.legend = Some(SeriesLabelPosition::UpperLeft);
            draw_lines(&left, &p, &shapes)?;
            let panels = right.split_evenly((2, 1));
            for (k, (name, unit)) in [
                ("bend centre mu(t)", "mu [m]"),
                ("bend sharpness eps(t)", "eps [1/m]"),
            ]
            .into_iter()
            .enumerate()
            {
                let pick = |v: &[(f64, f64, f64)]| -> Vec<(f64, f64)> {
                    v.iter()
                        .map(|q| (q.0, if k == 0 { q.1 } else { q.2 }))
                        .collect()
                };
                let rec = pick(&self.reconstructed);
                let truth = pick(&self.truth);
                let model = pick(&self.model);
                let fitted = pick(&self.fitted);
                let dx = 0.006 * span(truth.iter().chain(&rec).map(|q| q.0));
                let dy = 0.018
                    * span(
                        truth
                            .iter()
                            .chain(&rec)
                            .chain(&model)
                            .chain(&fitted)
                            .map(|q| q.1),
                    );
                let mut series = vec![
                    Series {
                        width: 3,
                        ..Series::solid(self.truth_label.clone(), truth, FULL_COLOR)
                    },
                    Series {
                        width: 3,
                        ..Series::dashed(self.model_label.clone(), model, ROM_COLOR)
                    },
                ];
                if !fitted.is_empty() {
                    series.extend(dots(&fitted, (0.6 * dx, 0.6 * dy), FITTED_COLOR));
                    series.push(Series::solid(
                        self.fitted_label.clone(),
                        fitted,
                        FITTED_COLOR,
                    ));
                }
                series.extend(crosses(
                    &rec,
                    (dx, dy),
                    "crosses: reconstructed from the labelled points",
                    BLACK,
                ));
                let mut p = Panel::new(name, "t [s]", unit);
                p.legend = Some(if k == 0 {
                    SeriesLabelPosition::UpperLeft
                } else {
                    SeriesLabelPosition::UpperRight
                });
                // Room above the data for the legend (eps peaks mid-run, mu ends high).
                let (lo, hi) = series
                    .iter()
                    .flat_map(|s| s.pts.iter().map(|q| q.1))
                    .filter(|y| y.is_finite())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                        (a.min(y), b.max(y))
                    });
                if hi > lo {
                    let d = hi - lo;
                    p.yrange = Some((lo - 0.06 * d, hi + 0.6 * d));
                }
                draw_lines(&panels[k], &p, &series)?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<DlcTable> {
        DlcTable::parse(text, Path::new("t.csv"))
    }

    fn opts() -> DlcOptions {
        DlcOptions::new(PixelScale::MetresPerPixel(1e-3))
    }

    const SINGLE: &str = "scorer,S,S,S,S,S,S,S,S,S,S,S,S\n\
        bodyparts,base,base,base,a,a,a,b,b,b,tip,tip,tip\n\
        coords,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood\n\
        0,100,200,0.99,150,190,0.9,200,170,0.95,240,130,0.97\n\
        1,100,200,0.99,150,190,0.1,200,170,0.95,240,130,0.97\n\
        2,100,200,0.5,150,190,0.9,200,170,0.95,240,130,0.97\n";

    #[test]
    fn single_animal_points_in_metres_y_up_and_drops_counted() {
        let t = parse(SINGLE).unwrap();
        assert_eq!(t.index_columns, 1);
        assert!(t.individuals.is_empty() && t.has_likelihood);
        assert_eq!(t.bodyparts(None), ["base", "a", "b", "tip"]);
        let f = t.select(&opts()).unwrap();
        // Frame 1 keeps 3 points (< 4), frame 2 loses its base.
        assert_eq!(f.frames.len(), 1);
        assert_eq!(f.skipped.len(), 2);
        assert_eq!(f.skipped[0].reason, SkipReason::TooFewPoints { kept: 3 });
        assert_eq!(f.skipped[1].reason, SkipReason::BaseDropped);
        assert_eq!(f.skipped_base(), 1);
        assert_eq!(f.dropped_points, 2);
        let fr = &f.frames[0];
        assert_eq!((fr.frame, fr.line, fr.dropped), (0, 4, 0));
        assert!((fr.x[1] - 0.150).abs() < 1e-15 && (fr.y[1] + 0.190).abs() < 1e-15);
        let mut o = opts();
        o.y_down = false;
        o.likelihood = 0.05;
        o.fps = 10.0;
        let f = t.select(&o).unwrap();
        assert_eq!(f.frames.len(), 3);
        assert!((f.frames[0].y[0] - 0.2).abs() < 1e-15);
        assert!((f.frames[2].t - 0.2).abs() < 1e-15);
        assert!(f.report().contains("3 of 3 frames kept"), "{}", f.report());
        // A chosen subset in a chosen order.
        let mut o = opts();
        o.bodyparts = Some(vec!["base".into(), "b".into(), "a".into(), "tip".into()]);
        let f = t.select(&o).unwrap();
        assert_eq!(f.bodyparts, ["base", "b", "a", "tip"]);
        assert!((f.frames[0].x[1] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn multi_animal_three_index_columns_quotes_crlf_and_bom() {
        let text = "\u{feff}scorer,,,\"S\",S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S,S\r\n\
            individuals,,,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm1,arm2,arm2,arm2,arm2,arm2,arm2,arm2,arm2,arm2,arm2,arm2,arm2\r\n\
            bodyparts,,,b0,b0,b0,b1,b1,b1,b2,b2,b2,b3,b3,b3,b0,b0,b0,b1,b1,b1,b2,b2,b2,b3,b3,b3\r\n\
            coords,,,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood,x,y,likelihood\r\n\
            labeled-data,\"vid, 1\",img000.png,1,2,1,3,4,1,5,6,1,7,8,1,11,12,1,13,14,1,15,16,1,17,18,1\r\n\
            \r\n";
        let t = parse(text).unwrap();
        assert_eq!(t.index_columns, 3);
        assert_eq!(t.individuals, ["arm1", "arm2"]);
        assert_eq!(t.scorer, "S");
        let f = t.select(&opts()).unwrap();
        assert_eq!(f.individual.as_deref(), Some("arm1"));
        assert!((f.frames[0].x[0] - 1e-3).abs() < 1e-15);
        let mut o = opts();
        o.individual = Some("arm2".into());
        let f = t.select(&o).unwrap();
        assert!((f.frames[0].x[3] - 17e-3).abs() < 1e-15);
        o.individual = Some("arm3".into());
        let e = t.select(&o).unwrap_err().to_string();
        assert!(e.contains("arm3") && e.contains("arm1, arm2"), "{e}");
    }

    #[test]
    fn labelled_data_without_likelihood_keeps_every_label() {
        let text = "scorer,,,A,A,A,A,A,A,A,A\nbodyparts,,,p,p,q,q,r,r,s,s\n\
            coords,,,x,y,x,y,x,y,x,y\n\
            labeled-data,v,img0.png,1,1,2,2,3,3,,\n\
            labeled-data,v,img1.png,1,1,2,2,3,4,5,5\n";
        let t = parse(text).unwrap();
        assert!(!t.has_likelihood);
        assert_eq!(t.index_columns, 3);
        for l in [0.0, 0.6, 1.0] {
            let mut o = opts();
            o.likelihood = l;
            let f = t.select(&o).unwrap();
            // The first image misses its tip label: 3 points, skipped.
            assert_eq!(
                (f.frames.len(), f.skipped.len(), f.dropped_points),
                (1, 1, 1)
            );
            assert_eq!(f.frames[0].frame, 1);
            assert!((f.frames[0].y[2] + 4e-3).abs() < 1e-15);
            assert!(!f.has_likelihood && f.report().contains("every labelled point kept"));
        }
    }

    #[test]
    fn index_names_row_is_skipped_but_an_unlabelled_image_is_a_frame() {
        let named = SINGLE.replace("likelihood\n0,", "likelihood\nframe,,,,,,,,,,,,\n0,");
        let t = parse(&named).unwrap();
        assert_eq!(t.frames(), 3);
        let f = t.select(&opts()).unwrap();
        assert_eq!((f.frames[0].frame, f.frames[0].line), (0, 5));
        // An image without labels (all cells empty) stays a frame, and is skipped.
        let text = "scorer,A,A,A,A,A,A,A,A\nbodyparts,p,p,q,q,r,r,s,s\ncoords,x,y,x,y,x,y,x,y\n\
            labeled-data/v/img0.png,,,,,,,,\n\
            labeled-data/v/img1.png,1,1,2,2,3,4,5,5\n";
        let t = parse(text).unwrap();
        assert_eq!(t.frames(), 2);
        let f = t.select(&opts()).unwrap();
        assert_eq!(f.frames[0].frame, 1);
        assert_eq!(f.skipped[0].reason, SkipReason::BaseDropped);
    }

    fn bad(text: &str) -> String {
        match parse(text).and_then(|t| t.select(&opts())) {
            Ok(_) => panic!("accepted:\n{text}"),
            Err(e) => {
                assert!(e.is_input());
                e.to_string()
            }
        }
    }

    #[test]
    fn bad_files_name_line_and_column() {
        let e = bad("t,x,y\n0,1,2\n");
        assert!(
            e.contains("line 1") && e.contains("scorer") && e.contains("--format long"),
            "{e}"
        );
        let e = bad("scorer,S,S,S\ncoords,x,y,likelihood\n");
        assert!(e.contains("line 2") && e.contains("bodyparts"), "{e}");
        let e = bad("scorer,S,S,S\nbodyparts,a,a,a\n");
        assert!(e.contains("missing header row `coords`"), "{e}");
        let e = bad(&SINGLE.replace("tip,tip,tip\n", "a,a,a\n"));
        assert!(e.contains("named twice") && e.contains("line 2"), "{e}");
        let e = bad(&SINGLE.replace(",likelihood\n0,", ",z\n0,"));
        assert!(e.contains("unknown coordinate `z`"), "{e}");
        let e = bad(
            "scorer,S,S,S,S,S,S,S,S,S,S,S\nbodyparts,a,a,a,b,b,c,c,c,d,d,d\n\
             coords,x,y,likelihood,x,y,x,y,likelihood,x,y,likelihood\n0,1,1,1,2,2,3,3,1,4,4,1\n",
        );
        assert!(
            e.contains("`b` has no `likelihood`") && e.contains("line 3") && e.contains("column 5"),
            "{e}"
        );
        let e = bad(&SINGLE.replace("0,100,200,0.99,150", "0,100,2x0,0.99,150"));
        assert!(
            e.contains("line 4") && e.contains("column 3 (C: base/y)") && e.contains("`2x0`"),
            "{e}"
        );
        let e = bad(&SINGLE.replace("0,100,200,0.99,150", "0,100,inf,0.99,150"));
        assert!(e.contains("not a finite number"), "{e}");
        let e = bad(&SINGLE.replace("0.97\n1,", "1.5\n1,"));
        assert!(e.contains("outside [0, 1]") && e.contains("line 4"), "{e}");
        let e = bad(&SINGLE.replace("0.97\n2,", "0.97,9\n2,"));
        assert!(e.contains("line 5") && e.contains("found 14"), "{e}");
        let e = bad(&SINGLE
            .replace("0,100,200,0.99", "0,100,200,0.1")
            .replace("1,100,200,0.99", "1,100,200,0.1"));
        assert!(e.contains("no frame left") && e.contains("`base`"), "{e}");
        let e = bad("scorer,S,S,S\nbodyparts,a,a,a\ncoords,x,y,likelihood\n");
        assert!(
            e.contains("min_points") || e.contains("no data rows"),
            "{e}"
        );
        let e = bad("scorer,\"S,S\n");
        assert!(e.contains("unterminated"), "{e}");
        let e = bad("");
        assert!(e.contains("empty file"), "{e}");
        let e = bad("scorer,,,\nbodyparts,,,\ncoords,,,\n");
        assert!(e.contains("names no data column"), "{e}");
    }

    #[test]
    fn options_are_validated() {
        let t = parse(SINGLE).unwrap();
        let check = |o: DlcOptions, what: &str| {
            let e = t.select(&o).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        };
        let mut o = opts();
        o.likelihood = 1.5;
        check(o, "likelihood");
        let mut o = opts();
        o.min_points = 3;
        check(o, "min_points");
        let mut o = opts();
        o.fps = 0.0;
        check(o, "fps");
        let mut o = opts();
        o.scale = PixelScale::MetresPerPixel(-1.0);
        check(o, "scale");
        let mut o = opts();
        o.scale = PixelScale::Calibration {
            a: [1.0, 1.0],
            b: [1.0, 1.0],
            distance: 0.1,
        };
        check(o, "coincide");
        let mut o = opts();
        o.bodyparts = Some(vec!["base".into(), "base".into()]);
        check(o, "named twice");
        let mut o = opts();
        o.bodyparts = Some(vec!["base".into(), "a".into(), "b".into(), "nope".into()]);
        check(o, "no body part `nope`");
        let mut o = opts();
        o.individual = Some("x".into());
        check(o, "single-animal");
        let mut o = opts();
        o.min_points = 5;
        check(o, "4 body parts");
        let s = PixelScale::Calibration {
            a: [0.0, 0.0],
            b: [300.0, 400.0],
            distance: 0.05,
        };
        assert!((s.metres_per_pixel().unwrap() - 1e-4).abs() < 1e-18);
    }

    #[test]
    fn writer_round_trips_and_synthetic_arm_is_recovered() {
        // A synthetic arm (known mu, eps) rendered to pixels with the y axis down.
        let (mu, eps, k) = (0.12, 40.0, 1.65);
        let pts = fit::synthetic::labeled_points(mu, eps, k, 0.2, 0.2, 10, 0.0, 3).unwrap();
        let scale = 2.5e-4; // m/px
        let px: Vec<[f64; 3]> = pts
            .iter()
            .map(|&(x, y)| [300.0 + x / scale, 500.0 - y / scale, 0.95])
            .collect();
        let names: Vec<String> = (0..10).map(|i| format!("p{i}")).collect();
        let w = DlcWriter {
            scorer: "synthetic".into(),
            individuals: vec![],
            bodyparts: names,
        };
        let text = w.csv(&[px.clone(), px]);
        let t = parse(&text).unwrap();
        let mut o = DlcOptions::new(PixelScale::MetresPerPixel(scale));
        o.fps = 30.0;
        let f = t.select(&o).unwrap();
        assert_eq!(f.frames.len(), 2);
        let fr = f.to_fit_frames();
        let pts: Vec<(f64, f64)> = fr[1]
            .x
            .iter()
            .copied()
            .zip(fr[1].y.iter().copied())
            .collect();
        let popts = fit::PointsOptions {
            gain: fit::Gain::Fixed(k),
            ..fit::PointsOptions::default()
        };
        let r = fit::fit_points(&pts, &popts).unwrap();
        assert!((r.mu - mu).abs() < 1e-6 * mu, "mu {}", r.mu);
        assert!((r.eps - eps).abs() < 1e-5 * eps, "eps {}", r.eps);
        assert!((fr[1].t - 1.0 / 30.0).abs() < 1e-15);
        // Multi-animal text parses back with both individuals.
        let w = DlcWriter {
            scorer: "s".into(),
            individuals: vec!["a".into(), "b".into()],
            bodyparts: vec!["p".into(), "q".into(), "r".into(), "s".into()],
        };
        let row: Vec<[f64; 3]> = (0..8).map(|i| [i as f64, 2.0 * i as f64, 1.0]).collect();
        let t = parse(&w.csv(&[row])).unwrap();
        assert_eq!(t.individuals, ["a", "b"]);
        assert_eq!(t.bodyparts(Some("b")), ["p", "q", "r", "s"]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]
        /// Render points -> DLC CSV -> read -> the same points: pixels written in shortest
        /// round-trip form come back bit for bit, so the metres read equal px * scale (and
        /// -px * scale for y down) exactly; dropped points are exactly those below the
        /// threshold; frames and individuals keep their order.
        #[test]
        fn dlc_csv_round_trip(
            n_parts in 4usize..9,
            two in proptest::bool::ANY,
            pick in 0usize..2,
            scale in 1e-5f64..1e-2,
            y_down in proptest::bool::ANY,
            frames in proptest::collection::vec(
                proptest::collection::vec(
                    (-2000.0f64..2000.0, -2000.0f64..2000.0, 0.0f64..=1.0), 16),
                1..6),
        ) {
            let individuals: Vec<String> =
                if two { vec!["left arm".into(), "right".into()] } else { vec![] };
            let n_ind = individuals.len().max(1);
            let rows: Vec<Vec<[f64; 3]>> = frames
                .iter()
                .enumerate()
                .map(|(fr, f)| {
                    let mut r: Vec<[f64; 3]> =
                        f.iter().take(n_parts * n_ind).map(|&(x, y, l)| [x, y, l]).collect();
                    // Every base is seen; the first frame keeps its first four points, so
                    // one frame at least is left.
                    for i in 0..n_ind {
                        let seen = if fr == 0 { 4 } else { 1 };
                        for p in &mut r[i * n_parts..i * n_parts + seen] {
                            p[2] = 1.0;
                        }
                    }
                    r
                })
                .collect();
            let w = DlcWriter {
                scorer: "prop".into(),
                individuals: individuals.clone(),
                bodyparts: (0..n_parts).map(|j| format!("bp{j}")).collect(),
            };
            let t = parse(&w.csv(&rows)).unwrap();
            let ind = if two { pick } else { 0 };
            let mut o = DlcOptions::new(PixelScale::MetresPerPixel(scale));
            o.individual = two.then(|| individuals[ind].clone());
            o.y_down = y_down;
            o.likelihood = 0.5;
            let got = t.select(&o).unwrap();
            let sy = if y_down { -scale } else { scale };
            let mut kept = 0;
            for (fr, row) in rows.iter().enumerate() {
                let mine = &row[ind * n_parts..(ind + 1) * n_parts];
                let want: Vec<(usize, f64, f64)> = mine
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| p[2] >= 0.5)
                    .map(|(j, p)| (j, p[0] * scale, p[1] * sy))
                    .collect();
                if want.len() < DEFAULT_MIN_POINTS {
                    proptest::prop_assert!(got.skipped.iter().any(|s| s.frame == fr));
                    continue;
                }
                let f = &got.frames[kept];
                kept += 1;
                proptest::prop_assert_eq!(f.frame, fr);
                proptest::prop_assert_eq!(f.t.to_bits(), (fr as f64 / DEFAULT_FPS).to_bits());
                let have: Vec<(usize, f64, f64)> = f
                    .bodyparts
                    .iter()
                    .zip(&f.x)
                    .zip(&f.y)
                    .map(|((&j, &x), &y)| (j, x, y))
                    .collect();
                proptest::prop_assert_eq!(have, want);
            }
        }
    }

    #[cfg(feature = "figures")]
    #[test]
    fn field_figure_draws_the_fitted_model_only_when_given() {
        use super::figure::{FieldFig, FieldFrame};
        let line = |a: f64| -> Vec<(f64, f64, f64)> {
            (0..10)
                .map(|k| {
                    let t = k as f64 / 30.0;
                    (t, 0.05 + a * t, 40.0 + 30.0 * t)
                })
                .collect()
        };
        let mut fig = FieldFig {
            title: "field".into(),
            frames: vec![FieldFrame {
                t: 0.0,
                points: vec![(0.0, 0.0), (0.05, 0.01), (0.1, 0.03)],
                reconstruction: vec![(0.0, 0.0), (0.05, 0.011), (0.1, 0.031)],
                truth: vec![(0.0, 0.0), (0.05, 0.01), (0.1, 0.03)],
            }],
            reconstructed: line(0.10),
            truth: line(0.11),
            truth_label: "TRUTH-LABEL".into(),
            model: line(0.09),
            model_label: "MODEL-LABEL".into(),
            fitted: vec![],
            fitted_label: "FITTED-LABEL".into(),
        };
        let dir = std::env::temp_dir().join(format!("bendprop-fieldfig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.svg");
        crate::figures::write_figure(&path, &fig, false).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("TRUTH-LABEL") && svg.contains("MODEL-LABEL"));
        assert!(!svg.contains("FITTED-LABEL"));
        fig.fitted = line(0.105);
        crate::figures::write_figure(&path, &fig, false).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        roxmltree::Document::parse(&svg).expect("valid XML");
        // One legend entry in each of the two time panels.
        assert_eq!(svg.matches("FITTED-LABEL").count(), 2, "{svg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn column_letters_are_spreadsheet_names() {
        assert_eq!(column_letters(0), "A");
        assert_eq!(column_letters(25), "Z");
        assert_eq!(column_letters(26), "AA");
        assert_eq!(column_letters(701), "ZZ");
        assert_eq!(column_letters(702), "AAA");
    }
}
