//! The state of the discrete rod, as structure of arrays.
//!
//! N elements e = 0..N-1 between the N + 1 nodes i = 0..=N. Node i sits at the reference arc
//! length s_i = i dl0, element e at s_e = (e + 1/2) dl0, dl0 = L0/N. The N - 1 internal
//! (Voronoi) nodes i = 1..N-1 carry the curvature.
//!
//! Each element stores its angle theta_e and, redundantly, its frame as the unit complex number
//! (cos theta_e, sin theta_e), so that the step loop needs no sin/cos (performance-notes.md).

use rod_core::frame::Frame;

/// Positions, velocities, angles, frames and angular velocities of a rod with N elements.
///
/// Invariant: (`c[e]`, `s[e]`) = (cos `theta[e]`, sin `theta[e]`) to round-off; after editing
/// `theta` by hand, call [`RodState::sync_frames`].
#[derive(Debug, Clone, PartialEq)]
pub struct RodState {
    /// Node x positions [m] (N + 1).
    pub x: Vec<f64>,
    /// Node y positions [m] (N + 1).
    pub y: Vec<f64>,
    /// Node x velocities [m/s] (N + 1).
    pub vx: Vec<f64>,
    /// Node y velocities [m/s] (N + 1).
    pub vy: Vec<f64>,
    /// Element angles theta_e [rad] (N); unwrapped (not reduced to (-pi, pi]).
    pub theta: Vec<f64>,
    /// cos theta_e (N).
    pub c: Vec<f64>,
    /// sin theta_e (N).
    pub s: Vec<f64>,
    /// Element angular velocities omega_e [rad/s] (N).
    pub omega: Vec<f64>,
}

impl RodState {
    /// A straight rod along the angle `theta0` [rad], base at the origin, at rest.
    pub fn straight(n: usize, dl0: f64, theta0: f64) -> Self {
        let f = Frame::from_angle(theta0);
        Self {
            x: (0..=n).map(|i| i as f64 * dl0 * f.c).collect(),
            y: (0..=n).map(|i| i as f64 * dl0 * f.s).collect(),
            vx: vec![0.0; n + 1],
            vy: vec![0.0; n + 1],
            theta: vec![theta0; n],
            c: vec![f.c; n],
            s: vec![f.s; n],
            omega: vec![0.0; n],
        }
    }

    /// Number of elements N.
    pub fn n_elements(&self) -> usize {
        self.theta.len()
    }

    /// Recomputes every frame from its angle: (c, s) = (cos theta, sin theta).
    pub fn sync_frames(&mut self) {
        for ((c, s), th) in self.c.iter_mut().zip(self.s.iter_mut()).zip(&self.theta) {
            let (sn, cs) = th.sin_cos();
            *c = cs;
            *s = sn;
        }
    }

    /// Strains of element `e` with reference length `dl0` [m]:
    /// (nu1, nu2) = Q(theta_e)^T (r_{e+1} - r_e) / dl0 (stretch, shear).
    #[inline]
    pub fn element_strain(&self, e: usize, dl0: f64) -> [f64; 2] {
        let dx = self.x[e + 1] - self.x[e];
        let dy = self.y[e + 1] - self.y[e];
        let (c, s) = (self.c[e], self.s[e]);
        [(c * dx + s * dy) / dl0, (c * dy - s * dx) / dl0]
    }

    /// Curvature at internal node i (1 <= i <= N - 1): kappa_i = (theta_i - theta_{i-1}) / dl0
    /// [1/m] (the Voronoi length of a uniform grid is dl0).
    #[inline]
    pub fn curvature(&self, i: usize, dl0: f64) -> f64 {
        (self.theta[i] - self.theta[i - 1]) / dl0
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
        all(&self.x)
            && all(&self.y)
            && all(&self.vx)
            && all(&self.vy)
            && all(&self.theta)
            && all(&self.c)
            && all(&self.s)
            && all(&self.omega)
    }
}
