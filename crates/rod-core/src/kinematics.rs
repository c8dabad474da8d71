//! Planar rod kinematics (paper eq. pos-orien and the strain map q_s = diag(Q, 1) (nu1, nu2,
//! kappa)).
//!
//! - curvature -> angle -> centreline: theta(s) = theta0 + int_0^s kappa,
//!   r(s) = int_0^s (cos theta, sin theta) (an inextensible, unshearable rod);
//! - material-frame velocity components (v1, v2) = Q(theta)^T v ([`material_velocity`]);
//! - discrete centreline and element angles -> strains (nu1, nu2) per element and kappa per
//!   internal node.

use crate::error::RodError;
use crate::frame::Frame;

/// A sampled centreline: arc length s [m], position (x, y) [m] and angle theta [rad].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Centreline {
    /// Arc length at each sample [m].
    pub s: Vec<f64>,
    /// x [m].
    pub x: Vec<f64>,
    /// y [m].
    pub y: Vec<f64>,
    /// theta [rad].
    pub theta: Vec<f64>,
}

/// Default tolerance of [`centreline_from_curvature`]: the adaptive rule aims at an error below
/// `tol * L` in positions and `tol` in angle over an arm of length L.
pub const CENTRELINE_TOL: f64 = 1e-12;

/// Nodes per Gauss-Legendre panel of the centreline rule.
const CENTRELINE_ORDER: usize = 10;

/// Deepest bisection of the adaptive centreline rule: a panel is never narrower than
/// (output interval or initial panel) / 2^40.
const CENTRELINE_MAX_DEPTH: u32 = 40;

/// Budget of panel evaluations of one [`centreline_from_curvature`] call (an integrand that never
/// converges, e.g. a discontinuous curvature at a huge tolerance, stops refining here: ~2e7
/// curvature evaluations).
const CENTRELINE_MAX_PANELS: usize = 2_000_000;

/// The centreline of an inextensible, unshearable rod (paper eq. pos-orien) with curvature
/// `kappa(s)` [1/m] and base angle `theta0` [rad], base at the origin, sampled at the sorted arc
/// lengths `s` [m] (strictly increasing, s[0] >= 0):
///
/// theta(s) = theta0 + int_0^s kappa,  r(s) = int_0^s (cos theta, sin theta).
///
/// When `angle` is given it must be the closed form Theta(s) = int_0^s kappa (e.g.
/// [`crate::ansatz::CurvatureAnsatz::angle`]); theta = theta0 + Theta is then used everywhere and
/// `kappa` is not called. Otherwise theta is carried along by the in-panel Gauss integration
/// matrix of kappa ([`crate::quadrature::CompositeGauss::cumulative_matrix`]).
///
/// Both integrals use 10-point Gauss-Legendre panels, bisected adaptively until the coarse and
/// bisected panel agree to [`CENTRELINE_TOL`] (per unit length): the paper's sharpest bends
/// (eps ~ 500 1/m, a bend 2 mm wide) are resolved to ~1e-13 m without tuning. Each output
/// interval starts as panels of at most 1/32 of the sampled length, so a sharp bend cannot hide
/// between the nodes of a coarse first panel.
pub fn centreline_from_curvature(
    kappa: impl Fn(f64) -> f64,
    angle: Option<&dyn Fn(f64) -> f64>,
    theta0: f64,
    s: &[f64],
) -> Result<Centreline, RodError> {
    centreline_from_curvature_tol(kappa, angle, theta0, s, CENTRELINE_TOL)
}

/// [`centreline_from_curvature`] with a chosen tolerance `tol` (> 0, relative: positions to
/// `tol * L`, angles to `tol` rad, L the largest sampled arc length). A looser tolerance
/// (e.g. 1e-8) is cheaper when the centreline is evaluated many times (fits).
pub fn centreline_from_curvature_tol(
    kappa: impl Fn(f64) -> f64,
    angle: Option<&dyn Fn(f64) -> f64>,
    theta0: f64,
    s: &[f64],
    tol: f64,
) -> Result<Centreline, RodError> {
    crate::error::finite("theta0", theta0)?;
    crate::error::positive("tol", tol)?;
    check_arc_lengths(s)?;
    let span = match s.last() {
        Some(&l) if l > 0.0 => l,
        _ => 1.0,
    };
    let rule = PanelRule::new(CENTRELINE_ORDER)?;
    let walker = Walker {
        kappa: &kappa,
        angle,
        theta0,
        rule: &rule,
        tol_r: tol,
        tol_theta: tol / span,
        evals: std::cell::Cell::new(0),
    };
    let h0 = span / 32.0;
    let mut out = Centreline {
        s: Vec::with_capacity(s.len()),
        x: Vec::with_capacity(s.len()),
        y: Vec::with_capacity(s.len()),
        theta: Vec::with_capacity(s.len()),
    };
    let mut st = PanelEnd {
        theta: theta0,
        x: 0.0,
        y: 0.0,
    };
    let mut lo = 0.0;
    for &si in s {
        let len = si - lo;
        if len > 0.0 {
            let n = (len / h0).ceil().max(1.0) as usize;
            let h = len / n as f64;
            for p in 0..n {
                let a = lo + h * p as f64;
                let b = if p + 1 == n { si } else { a + h };
                st = walker.adaptive(a, b, st, CENTRELINE_MAX_DEPTH);
            }
        }
        if let Some(f) = angle {
            // Closed form: no accumulation of round-off in theta.
            st.theta = theta0 + f(si);
        }
        lo = si;
        out.s.push(si);
        out.x.push(st.x);
        out.y.push(st.y);
        out.theta.push(st.theta);
    }
    Ok(out)
}

fn check_arc_lengths(s: &[f64]) -> Result<(), RodError> {
    for &v in s {
        if !v.is_finite() {
            return Err(RodError::BadInput {
                field: "s",
                reason: format!("arc lengths must be finite, got {v}"),
            });
        }
    }
    if let Some(&s0) = s.first() {
        if s0 < 0.0 {
            return Err(RodError::BadInput {
                field: "s",
                reason: format!("first arc length must be >= 0, got {s0}"),
            });
        }
    }
    for w in s.windows(2) {
        if w[1] <= w[0] {
            return Err(RodError::BadInput {
                field: "s",
                reason: format!(
                    "arc lengths must increase strictly, got {} then {}",
                    w[0], w[1]
                ),
            });
        }
    }
    Ok(())
}

/// One Gauss-Legendre panel on [-1, 1] with its in-panel integration matrix.
struct PanelRule {
    xi: Vec<f64>,
    w: Vec<f64>,
    /// cum[j * n + i] = int_{-1}^{xi_j} l_i.
    cum: Vec<f64>,
}

impl PanelRule {
    fn new(order: usize) -> Result<Self, RodError> {
        let cg = crate::quadrature::CompositeGauss::new(-1.0, 1.0, 1, order)?;
        Ok(Self {
            xi: cg.nodes().to_vec(),
            w: cg.weights().to_vec(),
            cum: cg.cumulative_matrix().to_vec(),
        })
    }
}

/// State at the end of a panel: angle and position.
#[derive(Clone, Copy)]
struct PanelEnd {
    theta: f64,
    x: f64,
    y: f64,
}

struct Walker<'a, K: Fn(f64) -> f64> {
    kappa: &'a K,
    angle: Option<&'a dyn Fn(f64) -> f64>,
    theta0: f64,
    rule: &'a PanelRule,
    tol_r: f64,
    tol_theta: f64,
    /// Panels evaluated so far (bounded by [`CENTRELINE_MAX_PANELS`]).
    evals: std::cell::Cell<usize>,
}

impl<K: Fn(f64) -> f64> Walker<'_, K> {
    /// Increments (dtheta, dx, dy) over [a, b] from the angle `th_a` at a, by one panel.
    fn panel(&self, a: f64, b: f64, th_a: f64) -> (f64, f64, f64) {
        self.evals.set(self.evals.get() + 1);
        let n = self.rule.xi.len();
        let h2 = 0.5 * (b - a);
        let (mut dx, mut dy) = (0.0, 0.0);
        let dth;
        match self.angle {
            Some(f) => {
                for (xi, w) in self.rule.xi.iter().zip(&self.rule.w) {
                    let (sn, cs) = (self.theta0 + f(a + h2 * (xi + 1.0))).sin_cos();
                    dx += w * cs;
                    dy += w * sn;
                }
                dth = f(b) - f(a);
            }
            None => {
                let mut k = [0.0; CENTRELINE_ORDER];
                let mut total = 0.0;
                for i in 0..n {
                    k[i] = (self.kappa)(a + h2 * (self.rule.xi[i] + 1.0));
                    total += self.rule.w[i] * k[i];
                }
                for j in 0..n {
                    let row = &self.rule.cum[j * n..(j + 1) * n];
                    let acc: f64 = row.iter().zip(&k[..n]).map(|(c, v)| c * v).sum();
                    let (sn, cs) = (th_a + h2 * acc).sin_cos();
                    dx += self.rule.w[j] * cs;
                    dy += self.rule.w[j] * sn;
                }
                dth = h2 * total;
            }
        }
        (dth, h2 * dx, h2 * dy)
    }

    /// Integrates [a, b] from `start`, bisecting until a panel and its two halves agree.
    fn adaptive(&self, a: f64, b: f64, start: PanelEnd, depth: u32) -> PanelEnd {
        let coarse = self.panel(a, b, start.theta);
        self.refine(a, b, start, coarse, depth)
    }

    fn refine(
        &self,
        a: f64,
        b: f64,
        start: PanelEnd,
        coarse: (f64, f64, f64),
        depth: u32,
    ) -> PanelEnd {
        let m = 0.5 * (a + b);
        let left = self.panel(a, m, start.theta);
        let right = self.panel(m, b, start.theta + left.0);
        let fine = (left.0 + right.0, left.1 + right.1, left.2 + right.2);
        let len = b - a;
        let err_r = (fine.1 - coarse.1).hypot(fine.2 - coarse.2);
        let err_th = (fine.0 - coarse.0).abs();
        // Round-off floor: increments are only known to a few ulps of their size.
        let floor_th = 8.0 * f64::EPSILON * (fine.0.abs() + left.0.abs() + right.0.abs());
        let ok = err_r <= (self.tol_r * len).max(8.0 * f64::EPSILON * len)
            && err_th <= (self.tol_theta * len).max(floor_th);
        // Accept when converged, at the depth or budget limits, or when the integrand is not
        // finite (NaN would never converge; it propagates to the result instead).
        let finite = fine.0.is_finite() && fine.1.is_finite() && fine.2.is_finite();
        let spent = self.evals.get() >= CENTRELINE_MAX_PANELS;
        if ok || !finite || spent || depth == 0 || m <= a || m >= b {
            return PanelEnd {
                theta: start.theta + fine.0,
                x: start.x + fine.1,
                y: start.y + fine.2,
            };
        }
        let mid = self.refine(a, m, start, left, depth - 1);
        self.refine(m, b, mid, self.panel(m, b, mid.theta), depth - 1)
    }
}

/// Material-frame components (v1, v2) of a lab vector v [m/s] at the angle `theta` [rad]:
/// (v1, v2) = Q(theta)^T v, so that v = v1 a + v2 b (paper Section II-D; the ROM's
/// (v1, v2) = Q(theta0 + Theta)^T P_t of Section III-E).
#[inline]
pub fn material_velocity(theta: f64, v: [f64; 2]) -> [f64; 2] {
    Frame::from_angle(theta).to_material(v)
}

/// Lab vector v = Q(theta) (v1, v2) = v1 a + v2 b from material components at `theta` [rad]
/// (inverse of [`material_velocity`]).
#[inline]
pub fn lab_velocity(theta: f64, m: [f64; 2]) -> [f64; 2] {
    Frame::from_angle(theta).to_lab(m)
}

/// (nu1, nu2, kappa) of [`strains_from_discrete`]: N stretches and N shears per element [-],
/// N - 1 curvatures at the internal nodes [1/m].
pub type Strains = (Vec<f64>, Vec<f64>, Vec<f64>);

/// Strains of a discrete rod with nodes (x_i, y_i), i = 0..=N, and element angles theta_e,
/// e = 0..N, reference element length `dl0`:
///
/// - nu_e = Q(theta_e)^T (r_{e+1} - r_e) / dl0 = (nu1, nu2) (stretch, shear) per element;
/// - kappa_i = (theta_i - theta_{i-1}) / (Voronoi length) at the internal nodes i = 1..N-1, with
///   the Voronoi length dl0 (uniform reference grid); the angle difference is taken in
///   [-pi, pi] (see [`wrap_angle`]), so angles from `atan2` work as well as continuous ones.
///
/// Returns (nu1, nu2, kappa) with N, N and N - 1 entries.
pub fn strains_from_discrete(
    x: &[f64],
    y: &[f64],
    theta: &[f64],
    dl0: f64,
) -> Result<Strains, RodError> {
    let n = theta.len();
    if x.len() != n + 1 || y.len() != n + 1 {
        return Err(RodError::BadInput {
            field: "nodes",
            reason: format!(
                "need N + 1 = {} nodes for N = {} elements, got {} x and {} y",
                n + 1,
                n,
                x.len(),
                y.len()
            ),
        });
    }
    crate::error::positive("dl0", dl0)?;
    let mut nu1 = Vec::with_capacity(n);
    let mut nu2 = Vec::with_capacity(n);
    for e in 0..n {
        let f = Frame::from_angle(theta[e]);
        let m = f.to_material([(x[e + 1] - x[e]) / dl0, (y[e + 1] - y[e]) / dl0]);
        nu1.push(m[0]);
        nu2.push(m[1]);
    }
    let kappa = (1..n)
        .map(|i| wrap_angle(theta[i] - theta[i - 1]) / dl0)
        .collect();
    Ok((nu1, nu2, kappa))
}

/// The angle `d` [rad] shifted by a multiple of 2 pi into [-pi, pi] (the rotation between two
/// neighbouring frames).
#[inline]
pub fn wrap_angle(d: f64) -> f64 {
    use std::f64::consts::TAU;
    d - TAU * (d / TAU).round()
}
