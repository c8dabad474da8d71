//! `project` (curvature profiles -> (mu, eps[, k])) and `fit_points` (labelled centreline
//! points -> (mu, eps[, k]) and a reconstructed arm), on numpy arrays.

use crate::errors::input_error;
use crate::interrupt::run_interruptible;
use bendprop::fit::{self, FitError, FitResult, ProjectOptions, Samples};
use bendprop::rod_core::ansatz::{Lorentzian, LorentzianGain};
use bendprop::rod_core::run::CancelToken;
use bendprop::scenario::fit_io::{self, Frame, Profile, MIN_POINTS};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// (mu [m], eps [1/m], k [-], residual_rms) or why the profile could not be fitted.
type Row = Result<Params, String>;

/// (mu [m], eps [1/m], k [-], residual_rms).
type Params = (f64, f64, f64, f64);

fn row<const N: usize>(r: Result<FitResult<N>, FitError>, k: f64) -> Row {
    match r {
        Ok(f) if f.converged => Ok((
            f.params[0],
            f.params[1],
            if N == 3 { f.params[2] } else { k },
            f.residual_rms,
        )),
        Ok(f) => Err(format!("did not converge ({:?})", f.stop)),
        Err(e) => Err(e.to_string()),
    }
}

fn gain(py: Python<'_>, k: f64, fit_k: bool) -> PyResult<Option<f64>> {
    if fit_k {
        return Ok(None);
    }
    if !(k.is_finite() && k > 0.0) {
        return Err(input_error(
            py,
            "k",
            format!("gain must be finite and > 0, got {k}"),
        ));
    }
    Ok(Some(k))
}

/// The dict of fit.csv's columns (NaN for a failed row) and an `error` list ("" where fitted).
fn fit_dict<'py>(py: Python<'py>, t: &[f64], rows: &[Row]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&Params) -> f64| -> Vec<f64> {
        rows.iter()
            .map(|r| r.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    d.set_item("t", PyArray1::from_slice(py, t))?;
    d.set_item("mu", PyArray1::from_vec(py, col(&|r| r.0)))?;
    d.set_item("eps", PyArray1::from_vec(py, col(&|r| r.1)))?;
    d.set_item("k", PyArray1::from_vec(py, col(&|r| r.2)))?;
    d.set_item("residual_rms", PyArray1::from_vec(py, col(&|r| r.3)))?;
    let errors: Vec<String> = rows
        .iter()
        .map(|r| r.as_ref().err().cloned().unwrap_or_default())
        .collect();
    d.set_item("error", errors)?;
    Ok(d)
}

/// Projection of many profiles on one s grid; see `bendprop.project`.
#[pyfunction]
#[pyo3(signature = (s, kappa, t, k = 1.2, fit_k = false, warm_start = false))]
pub fn project<'py>(
    py: Python<'py>,
    s: PyReadonlyArray1<'py, f64>,
    kappa: PyReadonlyArray2<'py, f64>,
    t: PyReadonlyArray1<'py, f64>,
    k: f64,
    fit_k: bool,
    warm_start: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let k = gain(py, k, fit_k)?;
    let s = s
        .as_slice()
        .map_err(|_| input_error(py, "s", "must be contiguous"))?;
    let n = s.len();
    let [m, nk] = [kappa.shape()[0], kappa.shape()[1]];
    if nk != n {
        return Err(input_error(
            py,
            "kappa",
            format!("has {nk} samples per profile but s has {n} (kappa is frames x len(s))"),
        ));
    }
    let t = t
        .as_slice()
        .map_err(|_| input_error(py, "t", "must be contiguous"))?;
    if t.len() != m {
        return Err(input_error(
            py,
            "t",
            format!("has {} times for {m} profiles", t.len()),
        ));
    }
    if n < MIN_POINTS {
        return Err(input_error(
            py,
            "s",
            format!("too few points: {n} samples, need at least {MIN_POINTS}"),
        ));
    }
    for (i, &x) in s.iter().enumerate() {
        if !x.is_finite() {
            return Err(input_error(py, "s", format!("entry {i} is {x}")));
        }
        if i == 0 && x < 0.0 {
            return Err(input_error(
                py,
                "s",
                format!("arc length must be >= 0, got {x}"),
            ));
        }
        if i > 0 && x <= s[i - 1] {
            return Err(input_error(
                py,
                "s",
                format!(
                    "s must increase strictly: entry {i} = {x} after {}",
                    s[i - 1]
                ),
            ));
        }
    }
    let kap = kappa
        .as_slice()
        .map_err(|_| input_error(py, "kappa", "must be C-contiguous"))?;
    if let Some(j) = kap.iter().position(|x| !x.is_finite()) {
        return Err(input_error(
            py,
            "kappa",
            format!(
                "profile {}, sample {} is {} (must be finite)",
                j / n,
                j % n,
                kap[j]
            ),
        ));
    }
    if warm_start && t.windows(2).any(|w| w[1] < w[0]) {
        return Err(input_error(
            py,
            "t",
            "times must not decrease for warm_start=True (a time series)",
        ));
    }
    let cancel = CancelToken::new();
    let c2 = cancel.clone();
    let rows: Vec<Row> = run_interruptible(py, &cancel, move || {
        let frame = |i: usize| Samples::new(s.to_vec(), kap[i * n..(i + 1) * n].to_vec());
        if warm_start {
            // The CLI's `fit curvature` on a t,s,kappa file: each profile warm-started from
            // the previous one, in order.
            let profiles: Vec<Profile> = (0..m)
                .map(|i| Profile {
                    t: Some(t[i]),
                    s: s.to_vec(),
                    kappa: kap[i * n..(i + 1) * n].to_vec(),
                    line: i + 1,
                })
                .collect();
            return fit_io::fit_profiles(&profiles, k)
                .map(|rows| rows.into_iter().collect::<Vec<Row>>())
                .unwrap_or_else(|e| vec![Err(e.to_string()); m]);
        }
        let opts = ProjectOptions::default();
        let stopped = || Err("interrupted".to_string());
        match k {
            Some(k) => {
                let ans = Lorentzian { k };
                (0..m)
                    .into_par_iter()
                    .map(|i| {
                        if c2.is_cancelled() {
                            return stopped();
                        }
                        match frame(i) {
                            Ok(f) => row(fit::project(&ans, &f, &opts, None), k),
                            Err(e) => Err(e.to_string()),
                        }
                    })
                    .collect()
            }
            None => (0..m)
                .into_par_iter()
                .map(|i| {
                    if c2.is_cancelled() {
                        return stopped();
                    }
                    match frame(i) {
                        Ok(f) => row(fit::project(&LorentzianGain, &f, &opts, None), f64::NAN),
                        Err(e) => Err(e.to_string()),
                    }
                })
                .collect(),
        }
    })?;
    fit_dict(py, t, &rows)
}

/// Reconstruction from labelled points; see `bendprop.fit_points`.
#[pyfunction]
#[pyo3(signature = (t, x, y, k = 1.2, fit_k = false, length = 0.2, method = "model"))]
pub fn fit_points<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    k: f64,
    fit_k: bool,
    length: f64,
    method: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let k = gain(py, k, fit_k)?;
    if !(length.is_finite() && length > 0.0) {
        return Err(input_error(
            py,
            "length",
            format!("arm length must be finite and > 0 m, got {length}"),
        ));
    }
    let method = match method {
        "model" => fit::Method::Model,
        "spline" => fit::Method::Spline,
        other => {
            return Err(input_error(
                py,
                "method",
                format!("unknown method `{other}`: use \"model\" or \"spline\""),
            ))
        }
    };
    let (t, x, y) = (t.as_slice()?, x.as_slice()?, y.as_slice()?);
    if x.len() != t.len() || y.len() != t.len() {
        return Err(input_error(
            py,
            "x/y",
            format!(
                "t, x and y need one entry per point: {} / {} / {}",
                t.len(),
                x.len(),
                y.len()
            ),
        ));
    }
    let frames = group_frames(py, t, x, y)?;
    let opts = fit::PointsOptions {
        length,
        gain: match k {
            Some(k) => fit::Gain::Fixed(k),
            None => fit::Gain::Fit,
        },
        method,
        ..fit::PointsOptions::default()
    };
    let cancel = CancelToken::new();
    let results = run_interruptible(py, &cancel, || fit_io::fit_frames(&frames, &opts))?;
    let mut ft = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    let (mut ct, mut cs, mut ck) = (Vec::new(), Vec::new(), Vec::new());
    let (mut st, mut ss, mut sx, mut sy) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut warnings = Vec::new();
    for (f, r) in frames.iter().zip(&results) {
        ft.push(f.t);
        match r {
            Ok(p) => {
                if p.at_bound {
                    warnings.push(format!(
                        "frame t = {}: a parameter ended on its bound (the points do not hold \
                         one bend inside the arm)",
                        f.t
                    ));
                }
                if !p.converged {
                    warnings.push(format!("frame t = {}: the solver did not converge", f.t));
                }
                rows.push(Ok((p.mu, p.eps, p.k, p.residual_rms)));
                for i in 0..p.s.len() {
                    ct.push(f.t);
                    cs.push(p.s[i]);
                    ck.push(p.kappa[i]);
                    st.push(f.t);
                    ss.push(p.s[i]);
                    sx.push(p.x[i]);
                    sy.push(p.y[i]);
                }
            }
            Err(e) => {
                warnings.push(format!("frame t = {} (point {}): {e}", f.t, f.line));
                rows.push(Err(e.to_string()));
            }
        }
    }
    let out = PyDict::new(py);
    out.set_item("fit", fit_dict(py, &ft, &rows)?)?;
    let c = PyDict::new(py);
    c.set_item("t", PyArray1::from_vec(py, ct))?;
    c.set_item("s", PyArray1::from_vec(py, cs))?;
    c.set_item("kappa", PyArray1::from_vec(py, ck))?;
    out.set_item("curvature", c)?;
    let sh = PyDict::new(py);
    sh.set_item("t", PyArray1::from_vec(py, st))?;
    sh.set_item("s", PyArray1::from_vec(py, ss))?;
    sh.set_item("x", PyArray1::from_vec(py, sx))?;
    sh.set_item("y", PyArray1::from_vec(py, sy))?;
    out.set_item("shape", sh)?;
    out.set_item("warnings", warnings)?;
    Ok(out)
}

/// Frames of consecutive equal t, as `fit points` reads a t,x,y file (t non-decreasing, no
/// point repeating the previous one, at least MIN_POINTS per frame); `line` is the 0-based
/// index of the frame's first point.
// Exact float equality is intended: frame times are keys.
#[allow(clippy::float_cmp)]
fn group_frames(py: Python<'_>, t: &[f64], x: &[f64], y: &[f64]) -> PyResult<Vec<Frame>> {
    if t.is_empty() {
        return Err(input_error(py, "t", "no points"));
    }
    let mut frames: Vec<Frame> = Vec::new();
    for i in 0..t.len() {
        for (name, v) in [("t", t[i]), ("x", x[i]), ("y", y[i])] {
            if !v.is_finite() {
                return Err(input_error(py, name, format!("point {i} is {v}")));
            }
        }
        if frames.last().is_none_or(|f| f.t != t[i]) {
            if let Some(f) = frames.last() {
                if t[i] < f.t {
                    return Err(input_error(
                        py,
                        "t",
                        format!(
                            "times must not decrease: t = {} after t = {} (point {i})",
                            t[i], f.t
                        ),
                    ));
                }
            }
            frames.push(Frame {
                t: t[i],
                x: Vec::new(),
                y: Vec::new(),
                line: i,
            });
        }
        let f = frames.last_mut().expect("just pushed");
        if f.x.last() == Some(&x[i]) && f.y.last() == Some(&y[i]) {
            return Err(input_error(
                py,
                "x",
                format!(
                    "point {i} ({}, {}) repeats the previous point of the frame",
                    x[i], y[i]
                ),
            ));
        }
        f.x.push(x[i]);
        f.y.push(y[i]);
    }
    if let Some(f) = frames.iter().find(|f| f.x.len() < MIN_POINTS) {
        return Err(input_error(
            py,
            "t",
            format!(
                "too few points: frame t = {} has {} points, need at least {MIN_POINTS}",
                f.t,
                f.x.len()
            ),
        ));
    }
    Ok(frames)
}
