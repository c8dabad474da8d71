//! Independent reference implementations for the tests: every quantity is assembled from
//! scalar values only (the ansatz's phi and Theta values, never its jets; rod-core's
//! `CompositeGauss::cumulative`; drag-muscle's pointwise laws), and derivatives are taken by
//! finite differences.

#![allow(dead_code)]

use bend_rom::RomConfig;
use drag_muscle::{Activation, LinearDamping, QuadraticDrag};
use proptest::prelude::*;
use rod_core::ansatz::CurvatureAnsatz;
use rod_core::ansatz::Jet;
use rod_core::quadrature::CompositeGauss;

/// Sixth-order central first derivative of f at x with step h.
pub fn d1(mut f: impl FnMut(f64) -> f64, x: f64, h: f64) -> f64 {
    (-f(x - 3.0 * h) + 9.0 * f(x - 2.0 * h) - 45.0 * f(x - h) + 45.0 * f(x + h)
        - 9.0 * f(x + 2.0 * h)
        + f(x + 3.0 * h))
        / (60.0 * h)
}

/// Sixth-order central derivative of a vector-valued f.
pub fn d1v<const M: usize>(mut f: impl FnMut(f64) -> [f64; M], x: f64, h: f64) -> [f64; M] {
    let c = [
        (-3.0, -1.0),
        (-2.0, 9.0),
        (-1.0, -45.0),
        (1.0, 45.0),
        (2.0, -9.0),
        (3.0, 1.0),
    ];
    let mut out = [0.0; M];
    for (k, w) in c {
        let v = f(x + k * h);
        for i in 0..M {
            out[i] += w * v[i];
        }
    }
    for o in &mut out {
        *o /= 60.0 * h;
    }
    out
}

/// q with component i replaced by x.
pub fn with<const N: usize>(q: &[f64; N], i: usize, x: f64) -> [f64; N] {
    let mut r = *q;
    r[i] = x;
    r
}

/// The independent reference model.
pub struct Reference<'a, A: CurvatureAnsatz<N>, const N: usize> {
    pub ansatz: &'a A,
    pub config: &'a RomConfig,
    pub quad: CompositeGauss,
    /// Per-coordinate FD step scale (h_i = steps[i]).
    pub steps: [f64; N],
}

impl<'a, A: CurvatureAnsatz<N>, const N: usize> Reference<'a, A, N> {
    pub fn new(ansatz: &'a A, config: &'a RomConfig, steps: [f64; N]) -> Self {
        let quad = CompositeGauss::new(
            0.0,
            config.rod.length,
            config.quadrature.panels,
            config.quadrature.order,
        )
        .unwrap();
        Self {
            ansatz,
            config,
            quad,
            steps,
        }
    }

    /// Centreline P(s_j; q) at the nodes, by rod-core's cumulative integral of (cos, sin) of
    /// theta0 + Theta (Theta from the ansatz's closed-form value).
    pub fn centreline(&self, q: &[f64; N]) -> (Vec<f64>, Vec<f64>) {
        let th: Vec<f64> = self
            .quad
            .nodes()
            .iter()
            .map(|&s| self.config.theta0 + self.ansatz.angle(s, q))
            .collect();
        let cx: Vec<f64> = th.iter().map(|t| t.cos()).collect();
        let cy: Vec<f64> = th.iter().map(|t| t.sin()).collect();
        let mut x = vec![0.0; cx.len()];
        let mut y = vec![0.0; cy.len()];
        self.quad.cumulative(&cx, &mut x);
        self.quad.cumulative(&cy, &mut y);
        (x, y)
    }

    /// dP/dq_i and dTheta/dq_i at the nodes by sixth-order FD of the centreline and angle.
    pub fn jac(&self, q: &[f64; N]) -> (Vec<[[f64; 2]; N]>, Vec<[f64; N]>) {
        let n = self.quad.len();
        let mut g = vec![[[0.0; 2]; N]; n];
        let mut th = vec![[0.0; N]; n];
        for i in 0..N {
            let h = self.steps[i];
            let coeffs = [
                (-3.0, -1.0),
                (-2.0, 9.0),
                (-1.0, -45.0),
                (1.0, 45.0),
                (2.0, -9.0),
                (3.0, 1.0),
            ];
            for (k, w) in coeffs {
                let qq = with(q, i, q[i] + k * h);
                let (x, y) = self.centreline(&qq);
                for j in 0..n {
                    g[j][i][0] += w * x[j] / (60.0 * h);
                    g[j][i][1] += w * y[j] / (60.0 * h);
                    th[j][i] += w * self.ansatz.angle(self.quad.nodes()[j], &qq) / (60.0 * h);
                }
            }
        }
        (g, th)
    }

    /// Mass matrix from the FD Jacobians.
    pub fn mass(&self, q: &[f64; N]) -> [[f64; N]; N] {
        let (g, th) = self.jac(q);
        let rod = &self.config.rod;
        let mut m = [[0.0; N]; N];
        for (j, (&s, &w)) in self
            .quad
            .nodes()
            .iter()
            .zip(self.quad.weights())
            .enumerate()
        {
            for a in 0..N {
                for b in 0..N {
                    m[a][b] += w
                        * (rod.rho_a(s) * (g[j][a][0] * g[j][b][0] + g[j][a][1] * g[j][b][1])
                            + rod.rho_i(s) * th[j][a] * th[j][b]);
                }
            }
        }
        m
    }

    /// Kinetic energy 1/2 qd^T M qd.
    pub fn kinetic(&self, q: &[f64; N], qd: &[f64; N]) -> f64 {
        let m = self.mass(q);
        let mut t = 0.0;
        for a in 0..N {
            for b in 0..N {
                t += 0.5 * qd[a] * m[a][b] * qd[b];
            }
        }
        t
    }

    /// V^e + V^r at time t, with u from drag-muscle's StiffeningWave::u.
    pub fn potential(&self, t: f64, q: &[f64; N]) -> f64 {
        let rod = &self.config.rod;
        let z2 = self.config.muscle.zeta2;
        let mut v = 0.0;
        for (&s, &w) in self.quad.nodes().iter().zip(self.quad.weights()) {
            let phi = self.ansatz.value(s, q);
            let u = self.config.activation.u(s, t);
            v += w * 0.5 * rod.ei(s) * (1.0 + z2 * u) * phi * phi;
        }
        v
    }

    /// V^r alone at time t.
    pub fn muscle_potential(&self, t: f64, q: &[f64; N]) -> f64 {
        let rod = &self.config.rod;
        let z2 = self.config.muscle.zeta2;
        let mut v = 0.0;
        for (&s, &w) in self.quad.nodes().iter().zip(self.quad.weights()) {
            let phi = self.ansatz.value(s, q);
            let u = self.config.activation.u(s, t);
            v += w * 0.5 * rod.ei(s) * z2 * u * phi * phi;
        }
        v
    }

    /// FD steps in qdot: each component's step is 1e-5 of its size (small, because |v|^3 has a
    /// third-derivative jump where a velocity component changes sign, which limits any
    /// stencil to O(h^2) there), but at least 1e-5 of the velocity scale v_i = R steps_i,
    /// R = max_k |qd_k| / steps_k (the coordinates' natural units), so a vanishing component
    /// does not get a round-off-dominated step. (The floor was 1e-7 until a CI run drew
    /// qd_mu = 0 at eps = 5.2 1/m: the stencil's round-off, ~1e-16 D / h, made an EL residual
    /// of 1.03e-8 of its scale; at 1e-5 it is 4.7e-11. The regressions file keeps the case.)
    pub fn velocity_steps(&self, qd: &[f64; N]) -> [f64; N] {
        let r = (0..N)
            .map(|k| qd[k].abs() / self.steps[k])
            .fold(0.0f64, f64::max)
            .max(1e-300);
        let mut h = [0.0; N];
        for i in 0..N {
            h[i] = 1e-5 * qd[i].abs().max(r * self.steps[i]);
        }
        h
    }

    /// (D_drag, D_damping) from the laws' Rayleigh densities, with P_t from the FD Jacobian.
    pub fn rayleigh(&self, q: &[f64; N], qd: &[f64; N]) -> (f64, f64) {
        let (g, th) = self.jac(q);
        self.rayleigh_with(q, qd, &g, &th)
    }

    /// sum_j w_j |(Q^T P_qi)_1 c1 |v1| v1| + |(Q^T P_qi)_2 c2 |v2| v2|: the size of the
    /// drag-force quadrature sum without cancellation (the scale of its FD error).
    pub fn drag_force_abs(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        g: &[[[f64; 2]; N]],
        _th: &[[f64; N]],
    ) -> [f64; N] {
        let rod = &self.config.rod;
        let drag = QuadraticDrag::new(&self.config.drag).unwrap();
        let mut out = [0.0; N];
        for (j, (&s, &w)) in self
            .quad
            .nodes()
            .iter()
            .zip(self.quad.weights())
            .enumerate()
        {
            let mut pt = [0.0; 2];
            for i in 0..N {
                pt[0] += g[j][i][0] * qd[i];
                pt[1] += g[j][i][1] * qd[i];
            }
            let theta = self.config.theta0 + self.ansatz.angle(s, q);
            let m = rod_core::kinematics::material_velocity(theta, pt);
            let c = drag.coefficients(rod.radius(s));
            for i in 0..N {
                let mi = rod_core::kinematics::material_velocity(theta, g[j][i]);
                out[i] += w
                    * ((mi[0] * c[0] * m[0].abs() * m[0]).abs()
                        + (mi[1] * c[1] * m[1].abs() * m[1]).abs());
            }
        }
        out
    }

    pub fn rayleigh_with(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        g: &[[[f64; 2]; N]],
        th: &[[f64; N]],
    ) -> (f64, f64) {
        let rod = &self.config.rod;
        let drag = QuadraticDrag::new(&self.config.drag).unwrap();
        let (mut dd, mut dl) = (0.0, 0.0);
        for (j, (&s, &w)) in self
            .quad
            .nodes()
            .iter()
            .zip(self.quad.weights())
            .enumerate()
        {
            let mut pt = [0.0; 2];
            let mut omega = 0.0;
            for i in 0..N {
                pt[0] += g[j][i][0] * qd[i];
                pt[1] += g[j][i][1] * qd[i];
                omega += th[j][i] * qd[i];
            }
            let theta = self.config.theta0 + self.ansatz.angle(s, q);
            let m = rod_core::kinematics::material_velocity(theta, pt);
            dd += w * QuadraticDrag::rayleigh(drag.coefficients(rod.radius(s)), m);
            let [ct, cr] = self.config.damping.coefficients(rod, s);
            dl += w * LinearDamping::rayleigh(ct, cr, pt, omega);
        }
        (dd, dl)
    }
}

/// Proptest states (q, qdot, t) of the Lorentzian: mu in [0, 0.2) m, eps in [5, 300) 1/m.
pub fn lorentz_state() -> impl Strategy<Value = ([f64; 2], [f64; 2], f64)> {
    (
        0.0f64..0.2,
        5.0f64..300.0,
        -1.0f64..1.0,
        -500.0f64..500.0,
        0.0f64..1.25,
    )
        .prop_map(|(mu, eps, md, ed, t)| ([mu, eps], [md, ed], t))
}

/// Proptest states (q, qdot, t) of the affine family kappa = q0 + q1 s.
pub fn affine_state() -> impl Strategy<Value = ([f64; 2], [f64; 2], f64)> {
    (
        -30.0f64..30.0,
        -150.0f64..150.0,
        -50.0f64..50.0,
        -300.0f64..300.0,
        0.0f64..1.25,
    )
        .prop_map(|(a, b, ad, bd, t)| ([a, b], [ad, bd], t))
}

/// Proptest states (q, qdot, t) of the Lorentzian with its gain as a coordinate:
/// mu in [0, 0.2) m, eps in [5, 300) 1/m, k in [0.5, 2).
pub fn gain_state() -> impl Strategy<Value = ([f64; 3], [f64; 3], f64)> {
    (
        (0.0f64..0.2, 5.0f64..300.0, 0.5f64..2.0),
        (-1.0f64..1.0, -500.0f64..500.0, -5.0f64..5.0),
        0.0f64..1.25,
    )
        .prop_map(|((mu, eps, k), (md, ed, kd), t)| ([mu, eps, k], [md, ed, kd], t))
}

/// The paper's Lorentzian (k = 1.2) as a user would write it with only the two required
/// methods (`names`, `curvature_jet`) and its domain check: no closed-form angle, so the ROM
/// takes its quadrature-Theta path.
#[derive(Debug, Clone, Copy)]
pub struct UserLorentzian;

impl CurvatureAnsatz<2> for UserLorentzian {
    fn names(&self) -> [&'static str; 2] {
        ["mu", "eps"]
    }
    fn curvature_jet(&self, s: f64, q: &[f64; 2]) -> Jet<2> {
        rod_core::ansatz::Lorentzian { k: 1.2 }.curvature_jet(s, q)
    }
    fn check(&self, q: &[f64; 2]) -> Result<(), rod_core::RodError> {
        rod_core::ansatz::Lorentzian { k: 1.2 }.check(q)
    }
}

/// The stiffening wave of the paper's bend propagation written pointwise by a user:
/// u = beta / (1 + exp(a (s - alpha(t)))), alpha = (0.2 + 0.8 t) L0, beta = 0.5, a = 200 1/m.
pub struct UserWave {
    pub l0: f64,
}

impl Activation for UserWave {
    fn u(&self, s: f64, t: f64) -> f64 {
        let alpha = (0.2 + 0.8 * t) * self.l0;
        0.5 / (1.0 + (200.0 * (s - alpha)).exp())
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        let alpha = (0.2 + 0.8 * t) * self.l0;
        let e = (200.0 * (s - alpha)).exp();
        let f = 1.0 / (1.0 + e);
        // du/dt = beta a alpha' f (1 - f).
        0.5 * 200.0 * 0.8 * self.l0 * f * (1.0 - f)
    }
}

/// Two fronts: a first wave from the base and a second one starting 0.3 s later, each of
/// magnitude 0.4 and steepness 150 1/m, u = u1 + u2 in [0, 0.8].
pub struct TwoFronts {
    pub l0: f64,
}

impl TwoFronts {
    fn front(&self, s: f64, t: f64, t0: f64) -> (f64, f64) {
        let (a, v) = (150.0, 0.9 * self.l0);
        let alpha = v * (t - t0);
        let x = a * (s - alpha);
        let f = drag_muscle::StiffeningWave::switch(x);
        (
            0.4 * f,
            0.4 * a * v * drag_muscle::StiffeningWave::switch_slope(x),
        )
    }
}

impl Activation for TwoFronts {
    fn u(&self, s: f64, t: f64) -> f64 {
        self.front(s, t, 0.0).0 + self.front(s, t, 0.3).0
    }
    fn du_dt(&self, s: f64, t: f64) -> f64 {
        self.front(s, t, 0.0).1 + self.front(s, t, 0.3).1
    }
}
