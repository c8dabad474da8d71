//! Boundary conditions: clamped base, free tip; and the initial condition that respects them.
//!
//! Clamped base: node 0 is fixed at the origin and element 0 at the angle theta0 (both with zero
//! velocity, never updated by drift or kick; the reaction force and couple are not computed).
//! Free tip: node N and element N - 1 carry no load beyond the rod's own (and an optional
//! dead load on node N).

use crate::error::FullError;
use crate::state::RodState;

/// First node updated by drift and kick (node 0 is clamped).
pub const FIRST_FREE_NODE: usize = 1;
/// First element updated by drift and kick (element 0 is clamped).
pub const FIRST_FREE_ELEMENT: usize = 1;

/// The clamped base: node 0 at the origin, element 0 at angle `theta0` [rad].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClampedBase {
    /// Base angle theta0 [rad].
    pub theta0: f64,
}

impl ClampedBase {
    /// Initial state in pure bending with curvature `kappa(s)` [1/m] and zero velocity:
    ///
    /// theta_0 = theta0, theta_e = theta_{e-1} + kappa(e dl0) dl0 (so the discrete curvature at
    /// internal node i = e equals kappa(s_i), s_i = i dl0), r_0 = 0, r_{e+1} = r_e + dl0 (cos theta_e,
    /// sin theta_e) (so nu1 = 1, nu2 = 0 exactly in every element).
    ///
    /// Errors: `kappa` not finite at some internal node.
    pub fn initial_state(
        &self,
        n: usize,
        dl0: f64,
        kappa: &dyn Fn(f64) -> f64,
    ) -> Result<RodState, FullError> {
        let mut st = RodState::straight(n, dl0, self.theta0);
        for e in 1..n {
            let s = e as f64 * dl0;
            let k = kappa(s);
            if !k.is_finite() {
                return Err(FullError::BadCurvature {
                    reason: format!("kappa({s}) = {k} is not finite"),
                });
            }
            st.theta[e] = st.theta[e - 1] + k * dl0;
        }
        st.sync_frames();
        st.x[0] = 0.0;
        st.y[0] = 0.0;
        for e in 0..n {
            st.x[e + 1] = st.x[e] + dl0 * st.c[e];
            st.y[e + 1] = st.y[e] + dl0 * st.s[e];
        }
        Ok(st)
    }

    /// Imposes the clamp on a state: node 0 at the origin at rest, element 0 at theta0 at rest.
    pub fn apply(&self, st: &mut RodState) {
        st.x[0] = 0.0;
        st.y[0] = 0.0;
        st.vx[0] = 0.0;
        st.vy[0] = 0.0;
        st.theta[0] = self.theta0;
        let (sn, cs) = self.theta0.sin_cos();
        st.c[0] = cs;
        st.s[0] = sn;
        st.omega[0] = 0.0;
    }
}
