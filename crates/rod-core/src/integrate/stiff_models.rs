//! Stiff test systems with exact Jacobians, for the implicit methods' tests and the
//! work-precision suite:
//!
//! - [`StiffLinear`]: two decoupled modes with rates 1 and lambda (e.g. 1e6) and a closed-form
//!   solution; the smallest case where an explicit method's step is set by stability
//!   (h <= 3.3 / lambda for dopri5) while the solution varies on the scale of 1 s;
//! - [`Robertson`]: the classic chemical kinetics problem (rate constants 0.04, 1e4, 3e7),
//!   whose total mass y1 + y2 + y3 = 1 is conserved;
//! - [`DampedChain`]: n masses on springs with viscous dampers between neighbours, driven at
//!   the free end, as a first-order system with an interleaved state (x_1, v_1, x_2, v_2, ...)
//!   so that its Jacobian is banded (lower bandwidth 3, upper 2) — the shape of a discretised
//!   rod, with damping rates up to ~1e7 1/s.

use super::{JacobianMatrix, JacobianStructure, OdeSystem};
use crate::error::{positive, RodError};

/// y1' = -y1, y2' = -lambda (y2 - cos t) - sin t: eigenvalues -1 and -lambda, exact solution
/// y1 = y1(0) e^{-t}, y2 = cos t + (y2(0) - 1) e^{-lambda t}. Initial state (1, 2): a fast
/// transient onto the slow manifold y2 = cos t. Exact Jacobian diag(-1, -lambda).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffLinear {
    /// The fast rate lambda [1/s] (> 0).
    pub lambda: f64,
    /// Jacobian evaluations so far.
    pub jacobian_calls: usize,
}

impl StiffLinear {
    /// The system with fast rate `lambda` [1/s] (finite, > 0).
    pub fn new(lambda: f64) -> Result<Self, RodError> {
        Ok(Self {
            lambda: positive("lambda", lambda)?,
            jacobian_calls: 0,
        })
    }

    /// y(0) = (1, 2).
    pub fn initial_state(&self) -> [f64; 2] {
        [1.0, 2.0]
    }

    /// The exact state at t [s] from [`StiffLinear::initial_state`].
    pub fn exact(&self, t: f64) -> [f64; 2] {
        [(-t).exp(), t.cos() + (-self.lambda * t).exp()]
    }
}

impl OdeSystem for StiffLinear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -y[0];
        dy[1] = -self.lambda * (y[1] - t.cos()) - t.sin();
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut JacobianMatrix) -> bool {
        self.jacobian_calls += 1;
        jac.set(0, 0, -1.0);
        jac.set(1, 1, -self.lambda);
        true
    }
}

/// Robertson's reaction kinetics (Hairer-Wanner II, Section IV.1, eq. 1.4):
/// y1' = -0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 - 1e4 y2 y3 - 3e7 y2^2, y3' = 3e7 y2^2, from
/// (1, 0, 0). y1 + y2 + y3 = 1 for all t. Exact Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Robertson {
    /// Jacobian evaluations so far.
    pub jacobian_calls: usize,
}

impl Robertson {
    /// y(0) = (1, 0, 0).
    pub fn initial_state(&self) -> [f64; 3] {
        [1.0, 0.0, 0.0]
    }
}

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let r1 = 0.04 * y[0];
        let r2 = 1e4 * y[1] * y[2];
        let r3 = 3e7 * y[1] * y[1];
        dy[0] = -r1 + r2;
        dy[1] = r1 - r2 - r3;
        dy[2] = r3;
    }
    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut JacobianMatrix) -> bool {
        self.jacobian_calls += 1;
        jac.set(0, 0, -0.04);
        jac.set(0, 1, 1e4 * y[2]);
        jac.set(0, 2, 1e4 * y[1]);
        jac.set(1, 0, 0.04);
        jac.set(1, 1, -1e4 * y[2] - 6e7 * y[1]);
        jac.set(1, 2, -1e4 * y[1]);
        jac.set(2, 1, 6e7 * y[1]);
        true
    }
}

/// A chain of `n` unit masses [kg] on a line, mass 1 tied to a wall, each joined to its
/// neighbours by a spring (force k d + k3 d^3 for an extension d [m]) and a damper (force
/// c d' [N]); the free end (mass n) is driven by F(t) = f0 sin(omega t) [N].
///
/// State y = (x_1, v_1, ..., x_n, v_n) (positions [m] and velocities [m/s], interleaved), so
/// the Jacobian is banded with lower bandwidth 3 and upper 2 ([`OdeSystem::jacobian_structure`]).
/// The damping rates reach 4 c (the highest mode of the damper chain), so c = 2.5e6 kg/s gives
/// rates of 1e7 1/s: an explicit method needs h <~ 3e-7 s while the driven motion varies on
/// the scale of 1/omega.
#[derive(Debug, Clone, PartialEq)]
pub struct DampedChain {
    /// Number of masses (>= 1).
    pub n: usize,
    /// Spring stiffness k [N/m].
    pub k: f64,
    /// Cubic spring coefficient k3 [N/m^3].
    pub k3: f64,
    /// Damper coefficient c [kg/s].
    pub c: f64,
    /// Drive amplitude f0 [N].
    pub f0: f64,
    /// Drive angular frequency omega [rad/s].
    pub omega: f64,
    /// Report a banded (true) or a dense (false) Jacobian structure.
    pub banded: bool,
    /// Supply the exact Jacobian (true) or let the solver difference the rhs (false).
    pub exact_jacobian: bool,
    /// Jacobian evaluations so far (exact ones only).
    pub jacobian_calls: usize,
}

impl DampedChain {
    /// A chain of `n` >= 1 masses with k [N/m], k3 [N/m^3] (>= 0), c [kg/s] (>= 0) and the
    /// drive f0 sin(omega t): banded, exact Jacobian.
    pub fn new(n: usize, k: f64, k3: f64, c: f64, f0: f64, omega: f64) -> Result<Self, RodError> {
        if n == 0 {
            return Err(RodError::BadCount {
                field: "n",
                value: 0,
                reason: "at least one mass",
            });
        }
        positive("k", k)?;
        crate::error::non_negative("k3", k3)?;
        crate::error::non_negative("c", c)?;
        crate::error::finite("f0", f0)?;
        crate::error::finite("omega", omega)?;
        Ok(Self {
            n,
            k,
            k3,
            c,
            f0,
            omega,
            banded: true,
            exact_jacobian: true,
            jacobian_calls: 0,
        })
    }

    /// The stiff chain of the tests and benchmarks: n masses, k = 1e4 N/m, k3 = 1e6 N/m^3,
    /// c = 2.5e6 kg/s (rates up to 1e7 1/s), driven by 1 N at 2 pi rad/s.
    pub fn stiff(n: usize) -> Result<Self, RodError> {
        Self::new(n, 1e4, 1e6, 2.5e6, 1.0, std::f64::consts::TAU)
    }

    /// At rest at the origin.
    pub fn initial_state(&self) -> Vec<f64> {
        vec![0.0; 2 * self.n]
    }

    /// Spring force k d + k3 d^3 and its derivative k + 3 k3 d^2.
    #[inline]
    fn spring(&self, d: f64) -> (f64, f64) {
        (
            self.k * d + self.k3 * d * d * d,
            self.k + 3.0 * self.k3 * d * d,
        )
    }
}

impl OdeSystem for DampedChain {
    fn dim(&self) -> usize {
        2 * self.n
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            let (x, v) = (y[2 * i], y[2 * i + 1]);
            let (xl, vl) = if i > 0 {
                (y[2 * i - 2], y[2 * i - 1])
            } else {
                (0.0, 0.0)
            };
            // Link to the left (extension x - xl) pulls back; link to the right pushes on.
            let (fl, _) = self.spring(x - xl);
            let mut a = -fl - self.c * (v - vl);
            if i + 1 < n {
                let (xr, vr) = (y[2 * i + 2], y[2 * i + 3]);
                let (fr, _) = self.spring(xr - x);
                a += fr + self.c * (vr - v);
            } else {
                a += self.f0 * (self.omega * t).sin();
            }
            dy[2 * i] = v;
            dy[2 * i + 1] = a;
        }
    }

    fn jacobian_structure(&self) -> JacobianStructure {
        if self.banded {
            JacobianStructure::Banded { lower: 3, upper: 2 }
        } else {
            JacobianStructure::Dense
        }
    }

    fn jacobian(&mut self, _t: f64, y: &[f64], jac: &mut JacobianMatrix) -> bool {
        if !self.exact_jacobian {
            return false;
        }
        self.jacobian_calls += 1;
        let n = self.n;
        for i in 0..n {
            let (r, vr) = (2 * i, 2 * i + 1);
            jac.set(r, vr, 1.0);
            let xl = if i > 0 { y[2 * i - 2] } else { 0.0 };
            let (_, kl) = self.spring(y[2 * i] - xl);
            let mut dx = -kl;
            let mut dv = -self.c;
            if i > 0 {
                jac.set(vr, 2 * i - 2, kl);
                jac.set(vr, 2 * i - 1, self.c);
            }
            if i + 1 < n {
                let (_, kr) = self.spring(y[2 * i + 2] - y[2 * i]);
                dx -= kr;
                dv -= self.c;
                jac.set(vr, 2 * i + 2, kr);
                jac.set(vr, 2 * i + 3, self.c);
            }
            jac.set(vr, r, dx);
            jac.set(vr, vr, dv);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_jacobian<S: OdeSystem>(sys: &mut S, t: f64, y: &[f64]) {
        let n = sys.dim();
        let mut f0 = vec![0.0; n];
        sys.rhs(t, y, &mut f0);
        let mut exact = JacobianMatrix::new(n, sys.jacobian_structure());
        assert!(sys.jacobian(t, y, &mut exact));
        // Central differences, column by column.
        let scale = exact.norm_inf();
        let (mut yp, mut fp, mut fm) = (y.to_vec(), vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let h = 1e-6 * y[j].abs().max(1e-3);
            yp[j] = y[j] + h;
            sys.rhs(t, &yp, &mut fp);
            yp[j] = y[j] - h;
            sys.rhs(t, &yp, &mut fm);
            yp[j] = y[j];
            for i in 0..n {
                let d = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (exact.get(i, j) - d).abs() <= 1e-6 * scale,
                    "({i}, {j}): {} vs {d}",
                    exact.get(i, j)
                );
            }
        }
    }

    #[test]
    fn exact_jacobians_match_central_differences() {
        check_jacobian(&mut StiffLinear::new(1e6).unwrap(), 0.3, &[0.7, 1.4]);
        check_jacobian(&mut Robertson::default(), 1.0, &[0.9, 3e-5, 0.1]);
        let mut chain = DampedChain::stiff(6).unwrap();
        let y: Vec<f64> = (0..12)
            .map(|i| 0.01 * ((i * 37 % 11) as f64 - 5.0))
            .collect();
        check_jacobian(&mut chain, 0.1, &y);
        chain.banded = false;
        check_jacobian(&mut chain, 0.1, &y);
    }

    #[test]
    fn stiff_linear_exact_solution_solves_the_system() {
        let mut s = StiffLinear::new(1e3).unwrap();
        let t = 0.01;
        let y = s.exact(t);
        let h = 1e-7;
        let (yp, ym) = (s.exact(t + h), s.exact(t - h));
        let mut dy = [0.0; 2];
        s.rhs(t, &y, &mut dy);
        for i in 0..2 {
            let d = (yp[i] - ym[i]) / (2.0 * h);
            assert!(
                (d - dy[i]).abs() < 1e-5 * dy[i].abs().max(1.0),
                "{i}: {d} vs {}",
                dy[i]
            );
        }
    }
}
