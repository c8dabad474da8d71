//! Everything that pushes on the rod besides its own elasticity, and how the kick books it.
//!
//! - [`Forcing`]: the plug-in trait for any external load (PyElastica's forcing modules):
//!   forces on nodes and couples on elements at the stage time t of each kick, computed from
//!   a read-only [`RodView`] and added into [`Loads`]. Their work is booked in the energy
//!   ledger as `external_work`. Built-ins: [`Gravity`] (with buoyancy) and [`TipLoad`].
//! - the adapters from drag-muscle's pointwise laws to the discrete rod, each written once:
//!   [`ActivationSampler`] (u and du/dt at element centres and nodes), [`drag_half_coefficients`],
//!   [`damping_lumps`] (any [`drag_muscle::DampingLaw`] lumped like the masses) and the exact
//!   per-sub-step damping factors [`KickFactors`].
//!
//! # How a forcing's work is booked
//!
//! Inside a kick of length h every free degree of freedom with mass m and damping rate
//! lambda = c/m follows v' = -lambda v + F/m with the total force F frozen, so
//! int_0^h v dt = Q v(0) + R F exactly ([`KickFactors`]). The kick books, per degree of
//! freedom, F_ext . int v for the forcings' part F_ext of F (and tau_ext int omega for their
//! couples), exactly as it books the drag dissipation -F_drag . int v. Summed over the kicks
//! this is W_ext, and E(t) - E(0) = W_muscle + W_ext - D_damping - D_drag holds to the order of
//! the splitting (O(dt^2) for position Verlet), as for the rod's own forces.

mod activation;
mod damping;
mod drag;
mod external;

pub use activation::ActivationSampler;
pub use damping::{damping_lumps, phi2, KickFactors};
pub use drag::drag_half_coefficients;
pub use external::{Gravity, TipLoad};

use crate::error::FullError;
use crate::state::RodState;
use rod_core::params::RodParams;

/// The read-only view of the rod that a [`Forcing`] sees at a kick: the state after the
/// preceding drifts and the rod's geometry. Node 0 and element 0 are clamped: their masses
/// are reported as 0 and loads on them have no effect (and do no work).
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct RodView<'a> {
    /// Positions [m], velocities [m/s], angles [rad], frames (cos, sin theta) and angular
    /// velocities [rad/s] at the start of the kick.
    pub state: &'a RodState,
    /// Geometry and material of the arm (L0, radii, density rho, E, Poisson ratio).
    pub params: &'a RodParams,
    /// Reference element length dl0 = L0 / N [m].
    pub dl0: f64,
    /// Lumped node masses m_i [kg] (N + 1; node 0 reported as 0).
    pub node_mass: &'a [f64],
    /// Element rotational inertias J_e = rho I(s_e) dl0 [kg m^2] (N; element 0 as 0).
    pub element_inertia: &'a [f64],
    /// Reference arc lengths of the nodes s_i = i dl0 [m] (N + 1).
    pub s_nodes: &'a [f64],
    /// Reference arc lengths of the element centres s_e = (e + 1/2) dl0 [m] (N).
    pub s_elements: &'a [f64],
    pub(crate) dvx: &'a [f64],
    pub(crate) dvy: &'a [f64],
    pub(crate) pred: f64,
}

impl RodView<'_> {
    /// Number of elements N.
    pub fn n_elements(&self) -> usize {
        self.element_inertia.len()
    }

    /// Tip position r_N [m].
    pub fn tip(&self) -> [f64; 2] {
        let n = self.n_elements();
        [self.state.x[n], self.state.y[n]]
    }

    /// The predicted mid-kick velocity of node i [m/s]: v_i + (h / (2 h_last)) dv_i, dv_i the
    /// velocity change of the previous kick (sub-step h_last), the O(h^2) prediction the drag
    /// uses. A velocity-dependent forcing evaluated at it is second order in dt; at the plain
    /// `state.vx[i]`, `state.vy[i]` (the kick's start) it is first order.
    #[inline]
    pub fn mid_kick_velocity(&self, i: usize) -> [f64; 2] {
        [
            self.state.vx[i] + self.pred * self.dvx[i],
            self.state.vy[i] + self.pred * self.dvy[i],
        ]
    }
}

/// The force and couple accumulators a [`Forcing`] adds into, zeroed before the first forcing
/// of each kick: lab-frame node forces (fx, fy) [N] (N + 1) and element couples tau [N m] (N).
#[derive(Debug)]
#[non_exhaustive]
pub struct Loads<'a> {
    /// x components of the node forces [N] (N + 1).
    pub fx: &'a mut [f64],
    /// y components of the node forces [N] (N + 1).
    pub fy: &'a mut [f64],
    /// Element couples [N m] (N).
    pub tau: &'a mut [f64],
}

impl Loads<'_> {
    /// Adds the lab-frame force `f` [N] to node `i` (0..=N).
    #[inline]
    pub fn add_force(&mut self, i: usize, f: [f64; 2]) {
        self.fx[i] += f[0];
        self.fy[i] += f[1];
    }

    /// Adds the couple `c` [N m] to element `e` (0..N).
    #[inline]
    pub fn add_couple(&mut self, e: usize, c: f64) {
        self.tau[e] += c;
    }
}

/// An external load on the rod: forces on nodes and couples on elements at the stage time t of
/// each kick, from the current state and geometry (a forcing module in PyElastica's terms).
///
/// The kick adds the loads to the rod's own forces (elastic, muscle, drag) and integrates them
/// with the exactly integrated damping; their work F_ext . int v over each kick sub-step is
/// booked as `external_work` in the energy ledger (see the [module docs](self)), so the
/// balance E(t) - E(0) = W_muscle + W_ext - D closes to the splitting's order. The loads are
/// held fixed during the kick: a position-dependent load (a spring) is then a symplectic
/// kick, a velocity-dependent one should read [`RodView::mid_kick_velocity`].
///
/// Required: [`Forcing::apply`]. Optional: [`Forcing::validate`] (called by
/// [`crate::FullModelConfig::validate`] and so at the construction of every rod; refuse bad
/// parameters there, never panic in `apply`) and [`Forcing::name`].
///
/// ```
/// use cosserat_full::forcing::{Forcing, Loads, RodView};
/// /// A linear spring of stiffness k [N/m] pulling the tip towards `anchor` [m].
/// struct TipSpring { k: f64, anchor: [f64; 2] }
/// impl Forcing for TipSpring {
///     fn apply(&self, _t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>) {
///         let [x, y] = rod.tip();
///         let n = rod.n_elements();
///         loads.add_force(n, [-self.k * (x - self.anchor[0]), -self.k * (y - self.anchor[1])]);
///     }
/// }
/// ```
pub trait Forcing: Send + Sync {
    /// Adds this forcing's node forces and element couples at stage time `t` [s] into `loads`.
    fn apply(&self, t: f64, rod: &RodView<'_>, loads: &mut Loads<'_>);

    /// Checks the parameters (errors name the field and the value). Default: accepted.
    fn validate(&self) -> Result<(), FullError> {
        Ok(())
    }

    /// A short name for messages and `Debug` output. Default: the type's name.
    fn name(&self) -> String {
        std::any::type_name::<Self>().to_string()
    }
}

impl std::fmt::Debug for dyn Forcing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Forcing({})", self.name())
    }
}

impl PartialEq for dyn Forcing {
    /// Identity: two forcings are equal only when they are the same object (as for custom
    /// activation and damping laws).
    fn eq(&self, other: &Self) -> bool {
        std::ptr::addr_eq(self as *const dyn Forcing, other as *const dyn Forcing)
    }
}
