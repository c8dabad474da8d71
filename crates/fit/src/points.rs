//! Arm reconstruction from labeled centreline points (the paper's Fig. reconstruct).
//!
//! Input: one frame of 8-40 noisy, unevenly spaced points (x_i, y_i) \[m\], ordered from base to
//! tip, base first. Output: (mu, eps[, k]) of phi(s; mu, eps) = k eps / (1 + (eps (s - mu))^2),
//! a smooth arc-length-parametrised centreline, theta(s) and kappa(s).
//!
//! Two methods:
//!
//! - [`Method::Model`] (default): the ansatz's own centreline is fitted to the points. With the
//!   base at the first point r_0 and a free base angle theta0,
//!   r(s; p) = r_0 + int_0^s (cos theta, sin theta) ds', theta(s) = theta0 + Theta(s; mu, eps[, k])
//!   (Theta in closed form from the ansatz, paper eq. pos-orien), on s in [0, L]. The residual of
//!   point i >= 1 is its signed normal distance to the curve at the closest point s_i*,
//!   d_i = (p_i - r(s_i*)) . n(s_i*) (the full distance |p_i - r| when s_i* is an end), and
//!   (mu, eps[, k], theta0) minimise sum d_i^2 by the bounded Levenberg-Marquardt solver. The
//!   Jacobian is analytic: by the envelope theorem, dd_i/dp = -n . dr/dp(s_i*), with
//!   dr/dp(s) = int_0^s dtheta/dp (-sin theta, cos theta) ds', integrated with r by composite
//!   8-point Gauss-Legendre on `panels` panels and interpolated between panel ends by cubic
//!   Hermite polynomials (exact derivatives at the ends). The start comes from a fit of the
//!   chord angles (tangent directions) to theta0 + Theta over a small grid of (mu, eps).
//!   Use it whenever the arm holds one bend of the ansatz's shape: it needs no derivative of
//!   noisy data, and recovers (mu, eps) to about 1 % from two dozen points with 0.5 mm noise.
//! - [`Method::Spline`]: cubic smoothing splines x(t), y(t) of the points in chord length t
//!   (rescaled to L), smoothing chosen by GCV, curvature kappa = (x' y'' - y' x'') / |r'|^3 on a
//!   fine grid in arc length, then [`project`](fn@crate::project). Use it for shapes the ansatz
//!   cannot describe (two bends, a curl at the tip), to look at kappa(s) without assuming a
//!   shape; its curvature is biased (two derivatives of smoothed noisy data flatten and widen
//!   the peak, eps errors of 20-170 % at 0.5 mm noise), so do not read eps from it when the
//!   model method applies.

use crate::error::FitError;
use crate::lm::{self, Bounds, LmOptions, Problem};
use crate::project::{project, significant_peaks, ProjectOptions};
use crate::samples::Samples;
use crate::spline::SmoothingSpline;
use nalgebra::{SMatrix, SVector};
use rod_core::ansatz::{CurvatureAnsatz, Lorentzian, LorentzianGain, NodeJets};
use rod_core::quadrature::GaussLegendre;

/// The gain k of the ansatz: fixed, or fitted as a parameter (`--fit-k`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Gain {
    /// Fixed gain k [-] (> 0).
    Fixed(f64),
    /// k is fitted.
    Fit,
}

/// Reconstruction method (see the module docs for which to use when).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// Fit the ansatz's centreline to the points (default).
    Model,
    /// Smoothing spline -> curvature -> projection.
    Spline,
}

/// Options of [`fit_points`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointsOptions {
    /// Arc length L of the arm \[m\] (default 0.2). The model centreline spans [0, L]; the spline
    /// route rescales the chord length of the points to L.
    pub length: f64,
    /// Gain (default `Fixed(1.2)`, as the CLI when neither `--k` nor `--fit-k` is given).
    pub gain: Gain,
    /// Method (default `Model`).
    pub method: Method,
    /// Samples of the output centreline (default 201, uniform in s).
    pub output_samples: usize,
    /// Gauss panels of the model centreline (default 128; 8 nodes each). Bends sharper than
    /// eps = 2 panels / L (1280 1/m by default) are outside the bounds.
    pub panels: usize,
    /// Solver tolerances of the model fit.
    pub lm: LmOptions,
    /// Options of the projection in the spline route. Default: [`ProjectOptions::default`]
    /// with `check_shape = false`, because the twice-differentiated spline of noisy points
    /// routinely shows several noise peaks; the route reports them in [`PointsFit::peaks`] and
    /// the explained fraction in [`PointsFit::explained`] instead of refusing the frame. Set
    /// `check_shape = true` to get [`NotABend`](crate::NotABend) errors instead.
    pub project: ProjectOptions,
}

impl Default for PointsOptions {
    fn default() -> Self {
        Self {
            length: 0.2,
            gain: Gain::Fixed(1.2),
            method: Method::Model,
            output_samples: 201,
            panels: 128,
            lm: LmOptions::default(),
            project: ProjectOptions {
                check_shape: false,
                ..ProjectOptions::default()
            },
        }
    }
}

/// A reconstructed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PointsFit {
    /// The method used.
    pub method: Method,
    /// Bend centre mu \[m\].
    pub mu: f64,
    /// Bend sharpness eps [1/m].
    pub eps: f64,
    /// Gain k [-] (the fixed one, or fitted).
    pub k: f64,
    /// Base angle theta0 \[rad\].
    pub theta0: f64,
    /// The base r_0 = first labeled point \[m\].
    pub base: [f64; 2],
    /// RMS distance of the labeled points i >= 1 to the reconstructed centreline \[m\] (model:
    /// the fitted model curve; spline: the smoothing spline).
    pub residual_rms: f64,
    /// Spline route: RMS of the curvature projection [1/m]; None for the model route.
    pub curvature_rms: Option<f64>,
    /// Solver iterations (model: both stages; spline: the projection).
    pub iterations: usize,
    /// Whether the final solver met a tolerance.
    pub converged: bool,
    /// Arc length of the output centreline \[m\], uniform.
    pub s: Vec<f64>,
    /// x(s) \[m\].
    pub x: Vec<f64>,
    /// y(s) \[m\].
    pub y: Vec<f64>,
    /// theta(s) \[rad\].
    pub theta: Vec<f64>,
    /// Reconstructed curvature kappa(s) [1/m] (model: phi(s); spline: the spline's curvature).
    pub kappa: Vec<f64>,
    /// phi(s; mu, eps, k) at the fitted parameters on `s` [1/m].
    pub kappa_model: Vec<f64>,
    /// Model route: mu, eps or k ended on a bound of the box (mu in [-L, 2L], eps in
    /// [0.01/L, 2 panels/L], k in [1e-6, 1e6]): the points do not hold a bend of the ansatz's
    /// shape inside the arm (e.g. a straight arm pushes the bend off it: mu = 2 L, eps at its
    /// upper bound). Always false
    /// for the spline route (see `explained`, `peaks`).
    pub at_bound: bool,
    /// Spline route: fraction of the reconstructed curvature's square norm that the projected
    /// bend explains; None for the model route.
    pub explained: Option<f64>,
    /// Spline route: significant local maxima (s, kappa) of the reconstructed curvature (more
    /// than one: not a single bend, or noise amplified by the differentiation); empty for the
    /// model route.
    pub peaks: Vec<(f64, f64)>,
}

impl PointsOptions {
    /// Refuses a non-positive length, a non-positive fixed gain and too few samples/panels.
    pub fn validate(&self) -> Result<(), FitError> {
        if !(self.length.is_finite() && self.length > 0.0) {
            return Err(FitError::ZeroLength {
                what: "length",
                value: self.length,
            });
        }
        if let Gain::Fixed(k) = self.gain {
            if !(k.is_finite() && k > 0.0) {
                return Err(FitError::BadOption {
                    field: "k",
                    value: k,
                    reason: "the gain must be finite and > 0",
                });
            }
        }
        if self.output_samples < 2 {
            return Err(FitError::BadOption {
                field: "output_samples",
                value: self.output_samples as f64,
                reason: "at least 2",
            });
        }
        if self.panels < 4 {
            return Err(FitError::BadOption {
                field: "panels",
                value: self.panels as f64,
                reason: "at least 4",
            });
        }
        self.lm.validate()?;
        self.project.validate()
    }
}

/// Smallest arm length over the largest distance of a point from the base: an arm of length
/// L reaches at most L from its base, so points farther than 2 L (noise included) cannot lie
/// on it.
pub const MIN_LENGTH_OVER_REACH: f64 = 0.5;
/// Largest arm length over the length of the labeled polyline: beyond 1000 the points cover
/// under 0.1 % of the arm, and the bend of the rest is not determined by them.
pub const MAX_LENGTH_OVER_SPAN: f64 = 1e3;

/// Checks that an arm of length `length` [m] can carry the frame's points (base first):
/// `length` >= [`MIN_LENGTH_OVER_REACH`] x the largest distance of a point from the base, and
/// <= [`MAX_LENGTH_OVER_SPAN`] x the length of the polyline through the points. Frames of
/// fewer than two points pass (others refuse them).
pub fn check_length(points: &[(f64, f64)], length: f64) -> Result<(), FitError> {
    if !(length.is_finite() && length > 0.0) {
        return Err(FitError::ZeroLength {
            what: "length",
            value: length,
        });
    }
    let Some(&(x0, y0)) = points.first() else {
        return Ok(());
    };
    let reach = points
        .iter()
        .map(|&(x, y)| (x - x0).hypot(y - y0))
        .fold(0.0, f64::max);
    let span: f64 = points
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    if !(reach.is_finite() && span.is_finite()) || span == 0.0 {
        return Ok(());
    }
    if length < MIN_LENGTH_OVER_REACH * reach {
        return Err(FitError::BadOption {
            field: "length",
            value: length,
            reason: "the points reach farther than twice this length from the base: an arm this short cannot carry them",
        });
    }
    if length > MAX_LENGTH_OVER_SPAN * span {
        return Err(FitError::BadOption {
            field: "length",
            value: length,
            reason: "more than 1000 times the length of the labeled polyline: the points would cover under 0.1 % of the arm",
        });
    }
    Ok(())
}

fn check_points(points: &[(f64, f64)], need: usize) -> Result<(), FitError> {
    if points.len() < need {
        return Err(FitError::TooFewPoints {
            what: "labeled points",
            got: points.len(),
            need,
        });
    }
    for (i, &(x, y)) in points.iter().enumerate() {
        if !x.is_finite() {
            return Err(FitError::NotFinite {
                field: "x",
                index: i,
                value: x,
            });
        }
        if !y.is_finite() {
            return Err(FitError::NotFinite {
                field: "y",
                index: i,
                value: y,
            });
        }
    }
    for i in 0..points.len() - 1 {
        let (a, b) = (points[i], points[i + 1]);
        if a.0 - b.0 == 0.0 && a.1 - b.1 == 0.0 {
            return Err(FitError::RepeatedPoint {
                index: i,
                x: a.0,
                y: a.1,
            });
        }
    }
    Ok(())
}

/// Reconstructs one frame from labeled points ordered from base to tip (base first): fitted
/// (mu, eps, k, theta0), the residual, and the centreline (s, x, y, theta, kappa). See the
/// module docs for the two methods.
///
/// Errors: fewer points than parameters + 1 (the first point is the base), NaN coordinates,
/// two consecutive equal points, a non-positive length; for the spline route also the
/// projection's [`NotABend`](crate::NotABend).
pub fn fit_points(points: &[(f64, f64)], opts: &PointsOptions) -> Result<PointsFit, FitError> {
    opts.validate()?;
    check_length(points, opts.length)?;
    match (opts.method, opts.gain) {
        (Method::Model, Gain::Fixed(k)) => {
            check_points(points, 4)?;
            let a = Lorentzian { k };
            let p = fit_model::<_, 2, 3>(&a, &|mu, eps, _| [mu, eps], false, points, opts)?;
            Ok(p)
        }
        (Method::Model, Gain::Fit) => {
            check_points(points, 5)?;
            let p = fit_model::<_, 3, 4>(
                &LorentzianGain,
                &|mu, eps, k| [mu, eps, k],
                true,
                points,
                opts,
            )?;
            Ok(p)
        }
        (Method::Spline, gain) => {
            check_points(points, 4)?;
            fit_spline(points, gain, opts)
        }
    }
}

/// Model centreline on Gauss panels: positions, angles and their parameter derivatives at the
/// panel ends (base at the origin).
struct ModelCurve<const P: usize> {
    l: f64,
    h: f64,
    r: Vec<[f64; 2]>,
    th: Vec<f64>,
    /// Unit tangent (cos theta, sin theta) at the panel ends.
    tan: Vec<[f64; 2]>,
    dth: Vec<[f64; P]>,
    dr: Vec<[[f64; 2]; P]>,
    nodes: Vec<f64>,
    weights: Vec<f64>,
    /// Every arc length where `build` evaluates the ansatz, in order: s = 0, then per panel
    /// its Gauss nodes and its end.
    s_all: Vec<f64>,
    /// theta, cos theta, sin theta at `s_all` (buffers of `build`).
    th_all: Vec<f64>,
    cos_all: Vec<f64>,
    sin_all: Vec<f64>,
}

/// sin x and cos x by a branch-free kernel, so that a loop over many angles vectorises (a
/// libm call per element does not): x = n pi/2 + r with |r| <= pi/4 (Cody-Waite reduction,
/// pi/2 split into a 33-bit head, exact times small n, and a tail), Taylor polynomials of
/// degree 17 (sin) and 18 (cos) in r (truncation < 1e-19 relative), the quadrant restored by
/// selects. Within 2e-16 absolute of `f64::sin_cos` for |x| <= 1e5 (tested); callers route
/// larger or non-finite arguments to libm.
#[inline(always)]
fn sin_cos_kernel(x: f64) -> (f64, f64) {
    const PIO2_1: f64 = 1.570_796_326_734_125_6; // first 33 bits of pi/2
    const PIO2_1T: f64 = 6.077_100_506_506_192e-11; // pi/2 - PIO2_1
                                                    // Round to nearest by the 1.5 * 2^52 shift (no libm `round`): the low mantissa bits of
                                                    // `t` hold n in two's complement.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let t = x * std::f64::consts::FRAC_2_PI + SHIFT;
    let n = t - SHIFT;
    let quadrant = t.to_bits() & 3;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let z = r * r;
    // 1/k! for k = 3, 5, ..., 17 (signs alternate) and k = 4, 6, ..., 18.
    let sp = -1.666_666_666_666_666_6e-1
        + z * (8.333_333_333_333_333e-3
            + z * (-1.984_126_984_126_984e-4
                + z * (2.755_731_922_398_589_3e-6
                    + z * (-2.505_210_838_544_172e-8
                        + z * (1.605_904_383_682_161_3e-10
                            + z * (-7.647_163_731_819_816e-13
                                + z * 2.811_457_254_345_520_6e-15))))));
    let cp = 4.166_666_666_666_666_4e-2
        + z * (-1.388_888_888_888_889e-3
            + z * (2.480_158_730_158_73e-5
                + z * (-2.755_731_922_398_589e-7
                    + z * (2.087_675_698_786_81e-9
                        + z * (-1.147_074_559_772_972_5e-11
                            + z * (4.779_477_332_387_385e-14
                                - z * 1.561_920_696_858_622_5e-16))))));
    let sr = r + r * z * sp;
    let cr = 1.0 - 0.5 * z + z * z * cp;
    // Quadrant n mod 4: 1 and 3 swap sin and cos, 2 and 3 negate sin, 1 and 2 negate cos.
    let swap = quadrant & 1 == 1;
    let (s0, c0) = if swap { (cr, sr) } else { (sr, cr) };
    let s = if quadrant & 2 != 0 { -s0 } else { s0 };
    let c = if (quadrant + 1) & 2 != 0 { -c0 } else { c0 };
    (s, c)
}

/// cos and sin of every `theta` into `c`, `s` (equal lengths): the vectorisable kernel when
/// every |theta| <= 1e5, else libm.
fn sin_cos_all(theta: &[f64], c: &mut [f64], s: &mut [f64]) {
    if theta.iter().all(|t| t.abs() <= 1e5) {
        for ((t, c), s) in theta.iter().zip(c.iter_mut()).zip(s.iter_mut()) {
            (*s, *c) = sin_cos_kernel(*t);
        }
    } else {
        for ((t, c), s) in theta.iter().zip(c.iter_mut()).zip(s.iter_mut()) {
            (*s, *c) = t.sin_cos();
        }
    }
}

fn split<const N: usize, const P: usize>(p: &[f64; P]) -> ([f64; N], f64) {
    let mut q = [0.0; N];
    q.copy_from_slice(&p[..N]);
    (q, p[N])
}

#[inline]
fn hermite(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        t3 - 2.0 * t2 + t,
        -2.0 * t3 + 3.0 * t2,
        t3 - t2,
    ]
}

/// Where the closest point lies, and the residual and Jacobian row there.
struct Foot<const P: usize> {
    res: f64,
    row: [f64; P],
}

impl<const P: usize> ModelCurve<P> {
    fn new(l: f64, panels: usize) -> Self {
        let gl = GaussLegendre::new(8);
        let h = l / panels as f64;
        let mut s_all = Vec::with_capacity(1 + panels * (gl.nodes().len() + 1));
        s_all.push(0.0);
        for j in 0..panels {
            let lo = h * j as f64;
            s_all.extend(gl.nodes().iter().map(|x| lo + 0.5 * h * (x + 1.0)));
            s_all.push(lo + h);
        }
        Self {
            l,
            h,
            r: vec![[0.0; 2]; panels + 1],
            th: vec![0.0; panels + 1],
            tan: vec![[1.0, 0.0]; panels + 1],
            dth: vec![[0.0; P]; panels + 1],
            dr: vec![[[0.0; 2]; P]; panels + 1],
            nodes: gl.nodes().to_vec(),
            weights: gl.weights().to_vec(),
            th_all: vec![0.0; s_all.len()],
            cos_all: vec![0.0; s_all.len()],
            sin_all: vec![0.0; s_all.len()],
            s_all,
        }
    }

    /// Buffers for [`ModelCurve::build`] of an N-parameter ansatz.
    fn jets<const N: usize>(&self) -> NodeJets<N> {
        NodeJets::new(self.s_all.len())
    }

    fn panels(&self) -> usize {
        self.r.len() - 1
    }

    /// theta and dtheta/dp at s (theta0 is the last parameter).
    #[inline]
    fn angle<A: CurvatureAnsatz<N>, const N: usize>(
        a: &A,
        q: &[f64; N],
        th0: f64,
        s: f64,
    ) -> (f64, [f64; P]) {
        let j = a.angle_jet(s, q);
        let mut d = [0.0; P];
        d[..N].copy_from_slice(&j.grad);
        d[N] = 1.0;
        (th0 + j.value, d)
    }

    /// theta and dtheta/dp at entry `idx` of the batched evaluation `jets`.
    #[inline]
    fn node<const N: usize>(jets: &NodeJets<N>, th0: f64, idx: usize) -> (f64, [f64; P]) {
        let mut d = [0.0; P];
        for i in 0..N {
            d[i] = jets.theta_q[i][idx];
        }
        d[N] = 1.0;
        (th0 + jets.theta[idx], d)
    }

    /// Integrates r and dr/dp panel by panel; the ansatz is evaluated once at every node of
    /// `s_all` by its batched [`CurvatureAnsatz::eval_nodes_soa`] (for the built-in families
    /// one branch-free loop with a fast atan) into `jets`.
    fn build<A: CurvatureAnsatz<N>, const N: usize>(
        &mut self,
        a: &A,
        p: &[f64; P],
        jets: &mut NodeJets<N>,
    ) {
        let (q, th0) = split::<N, P>(p);
        a.eval_nodes_soa(&self.s_all, &q, jets);
        for (t, j) in self.th_all.iter_mut().zip(&jets.theta) {
            *t = th0 + j;
        }
        sin_cos_all(&self.th_all, &mut self.cos_all, &mut self.sin_all);
        let m = self.panels();
        let g = self.nodes.len();
        let (mut r, mut dr) = ([0.0; 2], [[0.0; 2]; P]);
        let (t, d) = Self::node(jets, th0, 0);
        self.r[0] = r;
        self.dr[0] = dr;
        self.th[0] = t;
        self.tan[0] = [self.cos_all[0], self.sin_all[0]];
        self.dth[0] = d;
        for j in 0..m {
            let first = 1 + j * (g + 1);
            for (k, w) in self.weights.iter().enumerate() {
                let (_, dth) = Self::node(jets, th0, first + k);
                let (sn, c) = (self.sin_all[first + k], self.cos_all[first + k]);
                let wh = 0.5 * self.h * w;
                r[0] += wh * c;
                r[1] += wh * sn;
                for i in 0..P {
                    dr[i][0] -= wh * dth[i] * sn;
                    dr[i][1] += wh * dth[i] * c;
                }
            }
            let (t, d) = Self::node(jets, th0, first + g);
            self.r[j + 1] = r;
            self.dr[j + 1] = dr;
            self.th[j + 1] = t;
            self.tan[j + 1] = [self.cos_all[first + g], self.sin_all[first + g]];
            self.dth[j + 1] = d;
        }
    }

    /// Position, and dr/dp, at s by cubic Hermite interpolation on its panel.
    fn eval(&self, s: f64) -> ([f64; 2], [[f64; 2]; P]) {
        let m = self.panels();
        let j = ((s / self.h).floor() as usize).min(m - 1);
        let t = (s - self.h * j as f64) / self.h;
        let b = hermite(t);
        let [ca, sa] = self.tan[j];
        let [cb, sb] = self.tan[j + 1];
        let h = self.h;
        let mut r = [0.0; 2];
        let va = [ca, sa];
        let vb = [cb, sb];
        for c in 0..2 {
            r[c] =
                b[0] * self.r[j][c] + b[1] * h * va[c] + b[2] * self.r[j + 1][c] + b[3] * h * vb[c];
        }
        let na = [-sa, ca];
        let nb = [-sb, cb];
        let mut dr = [[0.0; 2]; P];
        for i in 0..P {
            for c in 0..2 {
                dr[i][c] = b[0] * self.dr[j][i][c]
                    + b[1] * h * self.dth[j][i] * na[c]
                    + b[2] * self.dr[j + 1][i][c]
                    + b[3] * h * self.dth[j + 1][i] * nb[c];
            }
        }
        (r, dr)
    }

    /// Position, and dr/dp, at s by Gauss-Legendre quadrature from the start of its panel (to
    /// the accuracy of the panel ends, unlike the Hermite interpolant).
    fn exact<A: CurvatureAnsatz<N>, const N: usize>(
        &self,
        a: &A,
        q: &[f64; N],
        th0: f64,
        s: f64,
    ) -> ([f64; 2], [[f64; 2]; P]) {
        let m = self.panels();
        let j = ((s / self.h).floor() as usize).min(m - 1);
        let lo = self.h * j as f64;
        let hs = s - lo;
        let mut r = self.r[j];
        let mut dr = self.dr[j];
        if hs > 0.0 {
            for (x, w) in self.nodes.iter().zip(&self.weights) {
                let si = lo + 0.5 * hs * (x + 1.0);
                let (th, dth) = Self::angle(a, q, th0, si);
                let (sn, c) = th.sin_cos();
                let wh = 0.5 * hs * w;
                r[0] += wh * c;
                r[1] += wh * sn;
                for i in 0..P {
                    dr[i][0] -= wh * dth[i] * sn;
                    dr[i][1] += wh * dth[i] * c;
                }
            }
        }
        (r, dr)
    }

    /// Closest point of the curve to `pt` (relative to the base), with the residual and the
    /// Jacobian row of the signed distance.
    fn foot<A: CurvatureAnsatz<N>, const N: usize>(
        &self,
        a: &A,
        q: &[f64; N],
        th0: f64,
        pt: [f64; 2],
    ) -> Foot<P> {
        // Nearest point on the polyline of panel ends.
        let m = self.panels();
        let mut best = (f64::INFINITY, 0.0);
        for j in 0..m {
            let (pa, pb) = (self.r[j], self.r[j + 1]);
            let e = [pb[0] - pa[0], pb[1] - pa[1]];
            let e2 = e[0] * e[0] + e[1] * e[1];
            let tau = if e2 > 0.0 {
                (((pt[0] - pa[0]) * e[0] + (pt[1] - pa[1]) * e[1]) / e2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dx = pt[0] - pa[0] - tau * e[0];
            let dy = pt[1] - pa[1] - tau * e[1];
            let d2 = dx * dx + dy * dy;
            if d2 < best.0 {
                best = (d2, self.h * (j as f64 + tau));
            }
        }
        // Newton on (r(s) - p) . t(s) = 0.
        let mut s = best.1;
        for _ in 0..12 {
            let (r, _) = self.eval(s);
            let th = th0 + a.angle(s, q);
            let (sn, c) = th.sin_cos();
            let d = [r[0] - pt[0], r[1] - pt[1]];
            let f = d[0] * c + d[1] * sn;
            let kap = a.value(s, q);
            let mut fp = 1.0 + kap * (-d[0] * sn + d[1] * c);
            if fp < 0.2 {
                fp = 1.0;
            }
            let s_new = (s - f / fp).clamp(0.0, self.l);
            let done = (s_new - s).abs() <= 1e-14 * self.l;
            s = s_new;
            if done {
                break;
            }
        }
        let (r, dr) = self.exact(a, q, th0, s);
        let th = th0 + a.angle(s, q);
        let (sn, c) = th.sin_cos();
        let d = [pt[0] - r[0], pt[1] - r[1]];
        let along = d[0] * c + d[1] * sn;
        let at_end = (s <= 0.0 && along < 0.0) || (s >= self.l && along > 0.0);
        let e = if at_end {
            let nd = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if nd > 0.0 {
                [d[0] / nd, d[1] / nd]
            } else {
                [-sn, c]
            }
        } else {
            [-sn, c]
        };
        let res = d[0] * e[0] + d[1] * e[1];
        let mut row = [0.0; P];
        for i in 0..P {
            row[i] = -(dr[i][0] * e[0] + dr[i][1] * e[1]);
        }
        Foot { res, row }
    }
}

struct PointsProblem<'a, A, const N: usize, const P: usize> {
    ansatz: &'a A,
    pts: &'a [[f64; 2]],
    curve: ModelCurve<P>,
    jets: NodeJets<N>,
}

impl<'a, A: CurvatureAnsatz<N>, const N: usize, const P: usize> PointsProblem<'a, A, N, P> {
    fn new(ansatz: &'a A, pts: &'a [[f64; 2]], l: f64, panels: usize) -> Self {
        let curve = ModelCurve::new(l, panels);
        let jets = curve.jets();
        Self {
            ansatz,
            pts,
            curve,
            jets,
        }
    }
}

impl<A: CurvatureAnsatz<N>, const N: usize, const P: usize> Problem<P>
    for PointsProblem<'_, A, N, P>
{
    fn eval(
        &mut self,
        p: &[f64; P],
        jtj: &mut SMatrix<f64, P, P>,
        g: &mut SVector<f64, P>,
    ) -> Option<f64> {
        self.curve.build(self.ansatz, p, &mut self.jets);
        let (q, th0) = split::<N, P>(p);
        jtj.fill(0.0);
        g.fill(0.0);
        let mut f = 0.0;
        for &pt in self.pts {
            let ft = self.curve.foot(self.ansatz, &q, th0, pt);
            f += ft.res * ft.res;
            for i in 0..P {
                g[i] += ft.row[i] * ft.res;
                for j in 0..P {
                    jtj[(i, j)] += ft.row[i] * ft.row[j];
                }
            }
        }
        let f = 0.5 * f;
        f.is_finite().then_some(f)
    }
}

/// Stage 1: chord angles phi_j at scaled mid-chord arc lengths fitted by theta0 + Theta(s).
struct AngleProblem<'a, A, const N: usize, const P: usize> {
    ansatz: &'a A,
    s: &'a [f64],
    phi: &'a [f64],
}

impl<A: CurvatureAnsatz<N>, const N: usize, const P: usize> Problem<P>
    for AngleProblem<'_, A, N, P>
{
    fn eval(
        &mut self,
        p: &[f64; P],
        jtj: &mut SMatrix<f64, P, P>,
        g: &mut SVector<f64, P>,
    ) -> Option<f64> {
        let (q, th0) = split::<N, P>(p);
        jtj.fill(0.0);
        g.fill(0.0);
        let mut f = 0.0;
        for (&s, &phi) in self.s.iter().zip(self.phi) {
            let (th, d) = ModelCurve::<P>::angle(self.ansatz, &q, th0, s);
            let r = th - phi;
            f += r * r;
            for i in 0..P {
                g[i] += d[i] * r;
                for j in 0..P {
                    jtj[(i, j)] += d[i] * d[j];
                }
            }
        }
        let f = 0.5 * f;
        f.is_finite().then_some(f)
    }
}

/// theta0 + Theta(s; q) - phi_j cost for the best linear parameters (theta0, and k when
/// `fit_k`), for the grid search of the start.
fn grid_start<A: CurvatureAnsatz<N>, const N: usize>(
    a: &A,
    make_q: &dyn Fn(f64, f64, f64) -> [f64; N],
    fit_k: bool,
    k_fixed: f64,
    s: &[f64],
    phi: &[f64],
    l: f64,
) -> Vec<(f64, [f64; 4])> {
    let mut out = Vec::new();
    let n = s.len() as f64;
    for &fm in &[0.1, 0.3, 0.5, 0.7, 0.9] {
        for &el in &[2.0, 5.0, 10.0, 20.0, 50.0, 100.0] {
            let (mu, eps) = (fm * l, el / l);
            let k0 = if fit_k { 1.0 } else { k_fixed };
            let q = make_q(mu, eps, k0);
            let u: Vec<f64> = s.iter().map(|&x| a.angle(x, &q)).collect();
            let (th0, k) = if fit_k {
                // phi ~ theta0 + k u: 2x2 least squares.
                let (su, suu) = (u.iter().sum::<f64>(), u.iter().map(|v| v * v).sum::<f64>());
                let (sp, sup) = (
                    phi.iter().sum::<f64>(),
                    u.iter().zip(phi).map(|(a, b)| a * b).sum::<f64>(),
                );
                let det = n * suu - su * su;
                if det.abs() <= 1e-300 || det.is_nan() {
                    continue;
                }
                let k = (n * sup - su * sp) / det;
                if k.is_nan() || k <= 0.0 {
                    continue;
                }
                ((sp - k * su) / n, k)
            } else {
                let th0 = phi.iter().zip(&u).map(|(p, v)| p - v).sum::<f64>() / n;
                (th0, 1.0)
            };
            let cost: f64 = u
                .iter()
                .zip(phi)
                .map(|(v, p)| {
                    let r = th0 + k * v - p;
                    r * r
                })
                .sum();
            out.push((cost, [mu, eps, if fit_k { k } else { k_fixed }, th0]));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

fn pack<const P: usize>(fit_k: bool, v: [f64; 4]) -> [f64; P] {
    let mut p = [0.0; P];
    p[0] = v[0];
    p[1] = v[1];
    if fit_k {
        p[2] = v[2];
        p[3] = v[3];
    } else {
        p[2] = v[3];
    }
    p
}

fn unpack<const P: usize>(fit_k: bool, k_fixed: f64, p: &[f64; P]) -> [f64; 4] {
    if fit_k {
        [p[0], p[1], p[2], p[3]]
    } else {
        [p[0], p[1], k_fixed, p[2]]
    }
}

/// The model route for an ansatz with N parameters plus theta0 (P = N + 1).
fn fit_model<A: CurvatureAnsatz<N>, const N: usize, const P: usize>(
    a: &A,
    make_q: &dyn Fn(f64, f64, f64) -> [f64; N],
    fit_k: bool,
    points: &[(f64, f64)],
    opts: &PointsOptions,
) -> Result<PointsFit, FitError> {
    assert_eq!(P, N + 1, "internal: P = N + 1");
    let l = opts.length;
    let k_fixed = match opts.gain {
        Gain::Fixed(k) => k,
        Gain::Fit => 1.0,
    };
    let base = [points[0].0, points[0].1];
    let rel: Vec<[f64; 2]> = points[1..]
        .iter()
        .map(|&(x, y)| [x - base[0], y - base[1]])
        .collect();
    // Chord angles (unwrapped) at mid-chord arc lengths, chord length rescaled to L.
    let mut cum = 0.0;
    let mut s_mid = Vec::with_capacity(rel.len());
    let mut phi: Vec<f64> = Vec::with_capacity(rel.len());
    for i in 0..points.len() - 1 {
        let (dx, dy) = (points[i + 1].0 - points[i].0, points[i + 1].1 - points[i].1);
        let c = dx.hypot(dy);
        let mut ang = dy.atan2(dx);
        if let Some(&prev) = phi.last() {
            let tau = std::f64::consts::TAU;
            ang -= tau * ((ang - prev) / tau).round();
        }
        s_mid.push(cum + 0.5 * c);
        phi.push(ang);
        cum += c;
    }
    let scale = l / cum;
    for v in &mut s_mid {
        *v *= scale;
    }
    let eps_max = (1e4_f64).min(2.0 * opts.panels as f64) / l;
    let mut bounds = Bounds::<P>::unbounded();
    bounds.lower[0] = -l;
    bounds.upper[0] = 2.0 * l;
    bounds.lower[1] = 0.01 / l;
    bounds.upper[1] = eps_max;
    bounds.log[1] = true;
    if fit_k {
        bounds.lower[2] = 1e-6;
        bounds.upper[2] = 1e6;
        bounds.log[2] = true;
    }
    let starts = grid_start(a, make_q, fit_k, k_fixed, &s_mid, &phi, l);
    let mut iterations = 0;
    // Stage 1 from the three best grid points; keep the best angle fit.
    let mut stage1: Option<(f64, [f64; P])> = None;
    for (_, v) in starts.iter().take(3) {
        let p0 = pack::<P>(fit_k, *v);
        let mut prob = AngleProblem::<A, N, P> {
            ansatz: a,
            s: &s_mid,
            phi: &phi,
        };
        if let Ok(o) = lm::solve(&mut prob, &p0, &bounds, &opts.lm) {
            iterations += o.iterations;
            if stage1.is_none_or(|(c, _)| o.cost < c) {
                stage1 = Some((o.cost, o.q));
            }
        }
    }
    let p1 = match stage1 {
        Some((_, p)) => p,
        None => pack::<P>(fit_k, [0.5 * l, 10.0 / l, k_fixed, phi[0]]),
    };
    // Stage 2: distances of the points to the model curve.
    let mut prob = PointsProblem::<A, N, P>::new(a, &rel, l, opts.panels);
    let out = lm::solve(&mut prob, &p1, &bounds, &opts.lm)?;
    iterations += out.iterations;
    let [mu, eps, k, theta0] = unpack::<P>(fit_k, k_fixed, &out.q);
    let q = make_q(mu, eps, k);
    let s: Vec<f64> = (0..opts.output_samples)
        .map(|i| l * i as f64 / (opts.output_samples - 1) as f64)
        .collect();
    let (x, y, theta) = integrate_centreline_batched(a, &q, theta0, &s, base);
    let kappa: Vec<f64> = s.iter().map(|&x| a.value(x, &q)).collect();
    let residual_rms = (2.0 * out.cost / rel.len() as f64).sqrt();
    Ok(PointsFit {
        method: Method::Model,
        mu,
        eps,
        k,
        theta0,
        base,
        residual_rms,
        curvature_rms: None,
        iterations,
        converged: out.stop.converged(),
        s,
        x,
        y,
        theta,
        kappa: kappa.clone(),
        kappa_model: kappa,
        at_bound: bounds.active(&out.q)[..P - 1].iter().any(|&b| b),
        explained: None,
        peaks: Vec::new(),
    })
}

/// Centreline r(s) = base + int_0^s (cos theta, sin theta) at sorted s (s_0 = 0) from the
/// angle theta(s), by 8-point Gauss-Legendre on 2 sub-intervals of each interval.
pub fn integrate_centreline(
    theta: &dyn Fn(f64) -> f64,
    s: &[f64],
    base: [f64; 2],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let gl = GaussLegendre::new(8);
    let (mut x, mut y) = (base[0], base[1]);
    let mut xs = Vec::with_capacity(s.len());
    let mut ys = Vec::with_capacity(s.len());
    let mut th = Vec::with_capacity(s.len());
    let mut lo = 0.0;
    for &si in s {
        let sub = 2;
        let h = (si - lo) / sub as f64;
        for j in 0..sub {
            let a = lo + h * j as f64;
            for (t, w) in gl.nodes().iter().zip(gl.weights()) {
                let (sn, c) = theta(a + 0.5 * h * (t + 1.0)).sin_cos();
                x += 0.5 * h * w * c;
                y += 0.5 * h * w * sn;
            }
        }
        lo = si;
        xs.push(x);
        ys.push(y);
        th.push(theta(si));
    }
    (xs, ys, th)
}

/// [`integrate_centreline`] of theta0 + Theta(s; q) with the same nodes (2 sub-intervals x 8
/// Gauss-Legendre points per interval) in the same order, the ansatz evaluated at all of them
/// at once by [`CurvatureAnsatz::eval_nodes_soa`] and their cos, sin by the vectorised kernel.
fn integrate_centreline_batched<A: CurvatureAnsatz<N>, const N: usize>(
    a: &A,
    q: &[f64; N],
    theta0: f64,
    s: &[f64],
    base: [f64; 2],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    const SUB: usize = 2;
    let gl = GaussLegendre::new(8);
    let g = gl.nodes().len();
    let per = SUB * g + 1;
    let mut nodes = Vec::with_capacity(s.len() * per);
    let mut lo = 0.0;
    for &si in s {
        let h = (si - lo) / SUB as f64;
        for j in 0..SUB {
            let a0 = lo + h * j as f64;
            nodes.extend(gl.nodes().iter().map(|t| a0 + 0.5 * h * (t + 1.0)));
        }
        nodes.push(si);
        lo = si;
    }
    let mut jets = NodeJets::<N>::new(nodes.len());
    a.eval_nodes_soa(&nodes, q, &mut jets);
    let th: Vec<f64> = jets.theta.iter().map(|t| theta0 + t).collect();
    let mut c = vec![0.0; th.len()];
    let mut sn = vec![0.0; th.len()];
    sin_cos_all(&th, &mut c, &mut sn);
    let (mut x, mut y) = (base[0], base[1]);
    let mut xs = Vec::with_capacity(s.len());
    let mut ys = Vec::with_capacity(s.len());
    let mut ths = Vec::with_capacity(s.len());
    let mut lo = 0.0;
    for (i, &si) in s.iter().enumerate() {
        let h = (si - lo) / SUB as f64;
        for j in 0..SUB {
            for (k, w) in gl.weights().iter().enumerate() {
                let idx = i * per + j * g + k;
                x += 0.5 * h * w * c[idx];
                y += 0.5 * h * w * sn[idx];
            }
        }
        lo = si;
        xs.push(x);
        ys.push(y);
        ths.push(th[i * per + SUB * g]);
    }
    (xs, ys, ths)
}

/// RMS distance [m] of the points (x_i, y_i), i >= 1, to the curve's points (fx_i, fy_i): the
/// base (i = 0) anchors the curve and is not counted, so the mean is over n - 1 points
/// (0 for a single point).
fn rms_after_base(xs: &[f64], ys: &[f64], fx: &[f64], fy: &[f64]) -> f64 {
    let n = xs.len();
    if n < 2 {
        return 0.0;
    }
    let sum: f64 = (1..n)
        .map(|i| (xs[i] - fx[i]).powi(2) + (ys[i] - fy[i]).powi(2))
        .sum();
    (sum / (n - 1) as f64).sqrt()
}

/// The spline route: smoothing splines in chord length (rescaled to L), curvature, projection.
fn fit_spline(
    points: &[(f64, f64)],
    gain: Gain,
    opts: &PointsOptions,
) -> Result<PointsFit, FitError> {
    let l = opts.length;
    let n = points.len();
    let mut t = vec![0.0; n];
    for i in 1..n {
        let (dx, dy) = (points[i].0 - points[i - 1].0, points[i].1 - points[i - 1].1);
        t[i] = t[i - 1] + dx.hypot(dy);
    }
    let scale = l / t[n - 1];
    for v in &mut t {
        *v *= scale;
    }
    let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
    let sm = SmoothingSpline::new(&t)?;
    let lambda = sm.gcv_lambda(&[&xs, &ys]);
    let sx = sm.fit(&xs, lambda)?;
    let sy = sm.fit(&ys, lambda)?;
    let residual_rms = rms_after_base(&xs, &ys, sx.values(), sy.values());
    // Dense grid in t; arc length by 4-point Gauss per interval.
    let m = opts.output_samples.max(201);
    let tt: Vec<f64> = (0..m).map(|i| l * i as f64 / (m - 1) as f64).collect();
    let gl = GaussLegendre::new(4);
    let speed = |x: f64| {
        let (_, dx, _) = sx.eval(x);
        let (_, dy, _) = sy.eval(x);
        dx.hypot(dy)
    };
    let mut s = vec![0.0; m];
    for i in 1..m {
        let (a, b) = (tt[i - 1], tt[i]);
        let mut acc = 0.0;
        for (z, w) in gl.nodes().iter().zip(gl.weights()) {
            acc += 0.5 * (b - a) * w * speed(a + 0.5 * (b - a) * (z + 1.0));
        }
        s[i] = s[i - 1] + acc;
    }
    let mut x = Vec::with_capacity(m);
    let mut y = Vec::with_capacity(m);
    let mut theta: Vec<f64> = Vec::with_capacity(m);
    let mut kappa = Vec::with_capacity(m);
    for &ti in &tt {
        let (px, dx, ddx) = sx.eval(ti);
        let (py, dy, ddy) = sy.eval(ti);
        let v = dx.hypot(dy);
        x.push(px);
        y.push(py);
        let mut ang = dy.atan2(dx);
        if let Some(&prev) = theta.last() {
            let tau = std::f64::consts::TAU;
            ang -= tau * ((ang - prev) / tau).round();
        }
        theta.push(ang);
        kappa.push((dx * ddy - dy * ddx) / (v * v * v));
    }
    let samples = Samples::new(s.clone(), kappa.clone())?;
    let peaks = significant_peaks(&samples, opts.project.min_prominence);
    let (mu, eps, k, iterations, converged, crms, explained) = match gain {
        Gain::Fixed(k) => {
            let r = project(&Lorentzian { k }, &samples, &opts.project, None)?;
            let [mu, eps] = r.params;
            (
                mu,
                eps,
                k,
                r.iterations,
                r.converged,
                r.residual_rms,
                r.explained,
            )
        }
        Gain::Fit => {
            let r = project(&LorentzianGain, &samples, &opts.project, None)?;
            let [mu, eps, k] = r.params;
            (
                mu,
                eps,
                k,
                r.iterations,
                r.converged,
                r.residual_rms,
                r.explained,
            )
        }
    };
    let a = Lorentzian { k };
    let kappa_model = s.iter().map(|&v| a.value(v, &[mu, eps])).collect();
    Ok(PointsFit {
        method: Method::Spline,
        mu,
        eps,
        k,
        theta0: theta[0],
        base: [points[0].0, points[0].1],
        residual_rms,
        curvature_rms: Some(crms),
        iterations,
        converged,
        s,
        x,
        y,
        theta,
        kappa,
        kappa_model,
        at_bound: false,
        explained: Some(explained),
        peaks,
    })
}

/// RMS distance [m] of the labeled points i >= 1 to the centreline of phi(s; mu, eps) with gain
/// k and base angle theta0 [rad], base at the first point, arc length `opts.length` (the
/// objective of [`Method::Model`] at given parameters: e.g. to score a simulated arm, or a fit,
/// against labeled data).
pub fn points_misfit(
    points: &[(f64, f64)],
    params: [f64; 4],
    opts: &PointsOptions,
) -> Result<f64, FitError> {
    opts.validate()?;
    check_points(points, 2)?;
    let [mu, eps, k, theta0] = params;
    let a = Lorentzian::new(k)?;
    a.check(&[mu, eps])?;
    rod_core::error::finite("theta0", theta0)?;
    let base = [points[0].0, points[0].1];
    let rel: Vec<[f64; 2]> = points[1..]
        .iter()
        .map(|&(x, y)| [x - base[0], y - base[1]])
        .collect();
    let mut prob = PointsProblem::<Lorentzian, 2, 3>::new(&a, &rel, opts.length, opts.panels);
    let mut jtj = SMatrix::<f64, 3, 3>::zeros();
    let mut g = SVector::<f64, 3>::zeros();
    let f = prob
        .eval(&[mu, eps, theta0], &mut jtj, &mut g)
        .ok_or(FitError::NonFiniteModel {
            params: params.to_vec(),
        })?;
    Ok((2.0 * f / rel.len() as f64).sqrt())
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact equalities where the code copies or recomputes a value
mod checks;

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch-free sin/cos kernel against libm on [-60, 60] (quadrant boundaries included).
    #[test]
    fn sin_cos_kernel_matches_libm() {
        let mut worst: f64 = 0.0;
        let n = 200_000;
        let mut xs: Vec<f64> = (0..=n)
            .map(|i| -60.0 + 120.0 * i as f64 / n as f64)
            .collect();
        for k in -40..=40 {
            let c = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([c, c.next_up(), c.next_down(), c + 1e-9, c - 1e-9]);
        }
        xs.extend([0.0, -0.0, 1e-300, 1e5, -1e5]);
        for x in xs {
            let (s, c) = sin_cos_kernel(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(
            worst <= 2e-16 * 60.0_f64.max(1.0) / 60.0 + 3e-17,
            "worst {worst:e}"
        );
        let mut c = [0.0; 2];
        let mut s = [0.0; 2];
        sin_cos_all(&[2e5, 0.5], &mut c, &mut s);
        assert_eq!((s[0], c[0]), 2e5_f64.sin_cos());
    }

    /// The analytic gradient J^T r and Gauss-Newton matrix of the point-distance problem against
    /// central finite differences of F.
    #[test]
    fn points_jacobian_matches_finite_differences() {
        let a = LorentzianGain;
        // Points off a different curve, so that the residuals are not small.
        let truth = [0.11, 35.0, 1.5, 0.2];
        let mut curve = ModelCurve::<4>::new(0.2, 64);
        let mut jets = curve.jets::<3>();
        curve.build(&a, &truth, &mut jets);
        let pts: Vec<[f64; 2]> = (1..20)
            .map(|i| {
                let (r, _) = curve.eval(0.2 * i as f64 / 19.0);
                [
                    r[0] + 1e-3 * (i as f64).sin(),
                    r[1] + 1e-3 * (i as f64 * 1.7).cos(),
                ]
            })
            .collect();
        let mut prob = PointsProblem::<LorentzianGain, 3, 4>::new(&a, &pts, 0.2, 64);
        let p = [0.1, 40.0, 1.4, 0.25];
        let mut jtj = SMatrix::<f64, 4, 4>::zeros();
        let mut g = SVector::<f64, 4>::zeros();
        prob.eval(&p, &mut jtj, &mut g).unwrap();
        let steps = [1e-6, 1e-4, 1e-6, 1e-6];
        for i in 0..4 {
            let (mut pp, mut pm) = (p, p);
            pp[i] += steps[i];
            pm[i] -= steps[i];
            let mut j2 = SMatrix::<f64, 4, 4>::zeros();
            let mut g2 = SVector::<f64, 4>::zeros();
            let fp = prob.eval(&pp, &mut j2, &mut g2).unwrap();
            let fm = prob.eval(&pm, &mut j2, &mut g2).unwrap();
            let fd = (fp - fm) / (2.0 * steps[i]);
            assert!(
                (fd - g[i]).abs() <= 1e-6 * g[i].abs().max(1e-9),
                "param {i}: fd {fd} analytic {}",
                g[i]
            );
        }
        assert!(jtj.cholesky().is_some());
    }
}
