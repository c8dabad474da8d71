//! Planar rod kinematics (paper eq. pos-orien and the strain map q_s = diag(Q, 1) (nu1, nu2,
//! kappa)).
//!
//! - curvature -> angle -> centreline: theta(s) = theta0 + int_0^s kappa,
//!   r(s) = int_0^s (cos theta, sin theta) (an inextensible, unshearable rod);
//! - discrete centreline and element angles -> strains (nu1, nu2) per element and kappa per
//!   internal node.

use crate::error::RodError;
use crate::frame::Frame;
use crate::quadrature::GaussLegendre;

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

/// The centreline of an inextensible, unshearable rod with curvature `kappa(s)` and base angle
/// `theta0`, base at the origin, sampled at the sorted arc lengths `s` (s[0] >= 0).
///
/// theta(s) = theta0 + int_0^s kappa (or `angle(s)` when given in closed form),
/// r(s) = int_0^s (cos theta, sin theta): each interval is integrated by 8-point Gauss-Legendre
/// with theta from `angle` if given, else from a nested Gauss integral of kappa.
pub fn centreline_from_curvature(
    kappa: impl Fn(f64) -> f64,
    angle: Option<&dyn Fn(f64) -> f64>,
    theta0: f64,
    s: &[f64],
) -> Result<Centreline, RodError> {
    for w in s.windows(2) {
        if !(w[1] > w[0]) {
            return Err(RodError::BadInput {
                field: "s",
                reason: format!("arc lengths must increase strictly, got {} then {}", w[0], w[1]),
            });
        }
    }
    if let Some(&s0) = s.first() {
        if !(s0 >= 0.0) {
            return Err(RodError::BadInput {
                field: "s",
                reason: format!("first arc length must be >= 0, got {s0}"),
            });
        }
    }
    let gl = GaussLegendre::new(8);
    // Angle by nested quadrature when no closed form is given.
    let theta_of = |x: f64, lo: f64, theta_lo: f64| -> f64 {
        match angle {
            Some(f) => theta0 + f(x),
            None => {
                let h = x - lo;
                let mut acc = 0.0;
                for (t, w) in gl.nodes().iter().zip(gl.weights()) {
                    acc += 0.5 * h * w * kappa(lo + 0.5 * h * (t + 1.0));
                }
                theta_lo + acc
            }
        }
    };
    let mut out = Centreline::default();
    let (mut lo, mut th_lo, mut x, mut y) = (0.0, theta0, 0.0, 0.0);
    for &si in s {
        // Integrate from lo to si in sub-intervals small enough for the bend.
        let sub = 4;
        let hh = (si - lo) / sub as f64;
        for k in 0..sub {
            let a = lo + hh * k as f64;
            let th_a = theta_of(a, lo, th_lo);
            let th_a = if angle.is_some() { th_a } else { th_a };
            for (t, w) in gl.nodes().iter().zip(gl.weights()) {
                let xm = a + 0.5 * hh * (t + 1.0);
                let th = match angle {
                    Some(f) => theta0 + f(xm),
                    None => theta_of(xm, a, th_a),
                };
                x += 0.5 * hh * w * th.cos();
                y += 0.5 * hh * w * th.sin();
            }
        }
        th_lo = theta_of(si, lo, th_lo);
        lo = si;
        out.s.push(si);
        out.x.push(x);
        out.y.push(y);
        out.theta.push(th_lo);
    }
    Ok(out)
}

/// Strains of a discrete rod with nodes (x_i, y_i), i = 0..=N, and element angles theta_e,
/// e = 0..N, reference element length `dl0`:
///
/// - nu_e = Q(theta_e)^T (r_{e+1} - r_e) / dl0 = (nu1, nu2) (stretch, shear) per element;
/// - kappa_i = (theta_i - theta_{i-1}) / (Voronoi length) at the internal nodes i = 1..N-1, with
///   the Voronoi length dl0 (uniform reference grid).
///
/// Returns (nu1, nu2, kappa) with N, N and N - 1 entries.
pub fn strains_from_discrete(
    x: &[f64],
    y: &[f64],
    theta: &[f64],
    dl0: f64,
) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>), RodError> {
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
    let kappa = (1..n).map(|i| (theta[i] - theta[i - 1]) / dl0).collect();
    Ok((nu1, nu2, kappa))
}
