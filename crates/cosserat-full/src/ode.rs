//! The full rod as a first-order [`OdeSystem`], so that explicit Runge-Kutta methods (and an
//! implicit one) run on the same model as the splittings.
//!
//! # State
//!
//! y holds the free degrees of freedom, interleaved per node so that the Jacobian is banded,
//! then the energy ledger. With N elements, for node j = 1..=N (node 0 is clamped) at offset
//! b_j = 6 (j - 1):
//!
//! y[b_j..b_j + 4] = (x_j, y_j, vx_j, vy_j)        [m, m, m/s, m/s]
//! y[b_j + 4], y[b_j + 5] = (theta_j, omega_j)     [rad, rad/s], element j = 1..N-1
//!
//! (element 0 is clamped; the tip node N has no element after it), so the mechanical part has
//! m = 6 N - 2 components, followed by the four ledger accumulators divided by
//! E_ref = max(E(0), 1e-12 J) (so that the error control sees them at O(1), as the ROM does):
//! y[m..m + 4] = (D_damping, D_drag, W_muscle, W_ext) / E_ref.
//!
//! # Right-hand side
//!
//! r' = v, theta' = omega,
//! m_i v_i' = F_i - c_i v_i,   J_e omega_e' = tau_e - c_e omega_e,
//! D_damping' = sum c v^2, D_drag' = -sum F_drag . v, W_muscle' = dV^r/dt |_q,
//! W_ext' = sum F_ext . v + tau_ext omega,
//!
//! with F, tau the exact forces -dV/dq of the discrete potential, the quadratic drag at the
//! current velocities and the forcing plug-ins, computed by the same code as the kick
//! ([`crate::FullRod::generalized_forces`]), and the linear damping inside the right-hand side
//! as -c v / m. Then E(t) - E(0) = W_muscle + W_ext - D_damping - D_drag holds to the
//! integrator's tolerance ([`FullRodOde::balance_residual`]).
//!
//! The literal Table I damping has rates c/J up to 1e7 1/s at the thin tip: an explicit method
//! needs steps of ~3e-7 s there, which is why the splittings integrate the damping exactly
//! and why an implicit method wants the Jacobian below. With the scaled (octopus or
//! mass-proportional) damping the explicit step is set by the elastic frequencies
//! ([`crate::stability`]).
//!
//! # Jacobian
//!
//! The mechanical block of df/dy is banded with lower bandwidth 9 and upper bandwidth 7
//! ([`FullRodOde::bandwidth`]): the force on node j depends on nodes j - 1, j, j + 1 (positions
//! through the strains, velocities through the drag of the two adjacent elements) and on the
//! angles of elements j - 1 and j; the couple on element e on nodes e, e + 1 (shear and
//! stretch), on theta_{e-1}, theta_e, theta_{e+1} (bending) and on omega_e (damping). In the
//! interleaved layout the farthest couplings are vy_j on x_{j-1} (9 below the diagonal) and
//! vx_j on vy_{j+1} (7 above). The ledger rows are dense (sums over the rod) but no component
//! depends on the ledger: they are quadratures, which an implicit method integrates with the
//! stage values of the mechanical block (block-triangular Newton matrix, banded block first).
//! [`FullRodOde::banded_jacobian`] fills the mechanical block by finite differences with
//! bandwidth + 1 = 17 grouped right-hand sides (Curtis-Powell-Reid column groups: columns
//! j = g mod 17 share no row). The band assumes the built-in forces; a forcing plug-in that
//! couples distant nodes (a load on node i from the state of node k, |i - k| > 1) breaks it.

use crate::config::FullModelConfig;
use crate::error::FullError;
use crate::rod::{Energies, EnergyLedger, FullRod};
use crate::state::RodState;
use rod_core::integrate::OdeSystem;

/// Lower bandwidth of the mechanical Jacobian block (see the [module docs](self)).
pub const LOWER_BANDWIDTH: usize = 9;
/// Upper bandwidth of the mechanical Jacobian block.
pub const UPPER_BANDWIDTH: usize = 7;

/// A banded matrix of order `n` with `lower` sub- and `upper` super-diagonals, stored by rows:
/// entry (i, j), |j - i| within the band, at `data[i * (lower + upper + 1) + j + lower - i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BandedJacobian {
    n: usize,
    lower: usize,
    upper: usize,
    data: Vec<f64>,
}

impl BandedJacobian {
    /// A zero banded matrix of order `n`.
    pub fn new(n: usize, lower: usize, upper: usize) -> Self {
        Self {
            n,
            lower,
            upper,
            data: vec![0.0; n * (lower + upper + 1)],
        }
    }

    /// Order n.
    pub fn order(&self) -> usize {
        self.n
    }

    /// (lower, upper) bandwidths.
    pub fn bandwidth(&self) -> (usize, usize) {
        (self.lower, self.upper)
    }

    /// True when (i, j) lies in the band (and in the matrix).
    pub fn in_band(&self, i: usize, j: usize) -> bool {
        i < self.n && j < self.n && j + self.lower >= i && j <= i + self.upper
    }

    /// Entry (i, j): its stored value in the band, 0 outside.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if self.in_band(i, j) {
            self.data[i * (self.lower + self.upper + 1) + j + self.lower - i]
        } else {
            0.0
        }
    }

    /// Sets entry (i, j) of the band (ignored outside it).
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        if self.in_band(i, j) {
            self.data[i * (self.lower + self.upper + 1) + j + self.lower - i] = v;
        }
    }

    /// The band storage, row by row (lower + upper + 1 entries per row, see the type docs).
    pub fn data(&self) -> &[f64] {
        &self.data
    }
}

/// The full rod as a first-order system (see the [module docs](self) for the layout, the
/// right-hand side and the Jacobian).
///
/// ```
/// use cosserat_full::ode::FullRodOde;
/// use cosserat_full::FullModelConfig;
/// use rod_core::integrate::{Dopri5, NoObserver, OdeStepper};
/// use rod_core::params::DampingParams;
///
/// let cfg = FullModelConfig::bend_propagation().with_damping(DampingParams::elastica_octopus());
/// let mut ode = FullRodOde::new(&cfg).unwrap();
/// let y0 = ode.initial_state().to_vec();
/// let rep = Dopri5::new(1e-6, 1e-9).unwrap().integrate(&mut ode, 0.0, &y0, 2e-3, 1e-3, &mut NoObserver);
/// assert_eq!(rep.t_reached, 2e-3);
/// let res = ode.balance_residual(0.0, &y0, 2e-3, &rep.y);
/// assert!(res.abs() < 1e-6 * ode.energy_scale());
/// ```
#[derive(Debug)]
pub struct FullRodOde {
    rod: FullRod,
    n: usize,
    e_ref: f64,
    y0: Vec<f64>,
    scale: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    alpha: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    yp: Vec<f64>,
}

impl FullRodOde {
    /// The rod of `config` in its initial state (see [`FullRod::new`]); errors: those of
    /// [`FullRod::new`].
    pub fn new(config: &FullModelConfig) -> Result<Self, FullError> {
        Ok(Self::from_rod(FullRod::new(config)?))
    }

    /// The first-order form of a built rod (its activation, damping and forcings), starting from
    /// its current state with the ledger at zero.
    pub fn from_rod(mut rod: FullRod) -> Self {
        let n = rod.n_elements();
        let l0 = rod.params().length;
        let e0 = {
            let e = rod.energies(0.0);
            e.kinetic + e.elastic + e.muscle
        };
        let mut ode = Self {
            n,
            e_ref: e0.max(1e-12),
            y0: Vec::new(),
            scale: Vec::new(),
            ax: vec![0.0; n + 1],
            ay: vec![0.0; n + 1],
            alpha: vec![0.0; n],
            f0: Vec::new(),
            f1: Vec::new(),
            yp: Vec::new(),
            rod,
        };
        let dim = ode.dim();
        let mut y0 = vec![0.0; dim];
        let st = ode.rod.state().clone();
        ode.pack(&st, &mut y0);
        let mut scale = vec![1.0; dim];
        for j in 1..=n {
            let b = Self::node_offset(j);
            scale[b] = l0;
            scale[b + 1] = l0;
            scale[b + 2] = l0;
            scale[b + 3] = l0;
        }
        ode.y0 = y0;
        ode.scale = scale;
        ode.f0 = vec![0.0; dim];
        ode.f1 = vec![0.0; dim];
        ode.yp = vec![0.0; dim];
        ode
    }

    /// The rod (coefficients, activation, forcings; its state is the last one the right-hand
    /// side was evaluated at).
    pub fn rod(&self) -> &FullRod {
        &self.rod
    }

    /// The initial state y(0) (ledger at zero).
    pub fn initial_state(&self) -> &[f64] {
        &self.y0
    }

    /// Number of elements N.
    pub fn n_elements(&self) -> usize {
        self.n
    }

    /// Offset of node j = 1..=N: (x_j, y_j, vx_j, vy_j) at 6 (j - 1) .. 6 (j - 1) + 4.
    pub fn node_offset(j: usize) -> usize {
        6 * (j - 1)
    }

    /// Offset of element e = 1..N-1: (theta_e, omega_e) at 6 (e - 1) + 4, + 5.
    pub fn element_offset(e: usize) -> usize {
        6 * (e - 1) + 4
    }

    /// Number of mechanical components m = 6 N - 2 (the ledger follows at m..m + 4).
    pub fn mechanical_dim(&self) -> usize {
        6 * self.n - 2
    }

    /// E_ref [J]: the ledger components of y are D / E_ref and W / E_ref.
    pub fn energy_scale(&self) -> f64 {
        self.e_ref
    }

    /// (lower, upper) bandwidths of the mechanical Jacobian block: (9, 7).
    pub fn bandwidth(&self) -> (usize, usize) {
        (LOWER_BANDWIDTH, UPPER_BANDWIDTH)
    }

    /// Writes `st` (free degrees of freedom) into the mechanical part of `y`.
    pub fn pack(&self, st: &RodState, y: &mut [f64]) {
        for j in 1..=self.n {
            let b = Self::node_offset(j);
            y[b] = st.x[j];
            y[b + 1] = st.y[j];
            y[b + 2] = st.vx[j];
            y[b + 3] = st.vy[j];
        }
        for e in 1..self.n {
            let b = Self::element_offset(e);
            y[b] = st.theta[e];
            y[b + 1] = st.omega[e];
        }
    }

    /// The rod state of `y` (clamped base from the rod, frames from the angles).
    pub fn rod_state(&mut self, y: &[f64]) -> RodState {
        self.load(y);
        self.rod.state().clone()
    }

    /// The ledger of `y` [J] (the accumulators times E_ref).
    pub fn ledger(&self, y: &[f64]) -> EnergyLedger {
        let m = self.mechanical_dim();
        EnergyLedger {
            dissipated_damping: y[m] * self.e_ref,
            dissipated_drag: y[m + 1] * self.e_ref,
            muscle_work: y[m + 2] * self.e_ref,
            external_work: y[m + 3] * self.e_ref,
        }
    }

    /// Energies of the state `y` at time `t` [J] (V^r with u(t)).
    pub fn energies(&mut self, t: f64, y: &[f64]) -> Energies {
        self.load(y);
        self.rod.energies(t)
    }

    /// Energy-balance residual between (t0, y0) and (t, y) [J]:
    /// (E(t) - E(t0)) - (W_muscle + W_ext - D_damping - D_drag) over the interval.
    pub fn balance_residual(&mut self, t0: f64, y0: &[f64], t: f64, y: &[f64]) -> f64 {
        let e0 = self.energies(t0, y0);
        let e1 = self.energies(t, y);
        let (l0, l1) = (self.ledger(y0), self.ledger(y));
        let de = (e1.kinetic + e1.elastic + e1.muscle) - (e0.kinetic + e0.elastic + e0.muscle);
        de - (l1.muscle_work - l0.muscle_work + l1.external_work - l0.external_work)
            + (l1.dissipated_damping - l0.dissipated_damping)
            + (l1.dissipated_drag - l0.dissipated_drag)
    }

    /// Loads the mechanical part of `y` into the rod's state (frames by sin_cos).
    fn load(&mut self, y: &[f64]) {
        let n = self.n;
        let st = self.rod.state_for_ode();
        for j in 1..=n {
            let b = Self::node_offset(j);
            st.x[j] = y[b];
            st.y[j] = y[b + 1];
            st.vx[j] = y[b + 2];
            st.vy[j] = y[b + 3];
        }
        for e in 1..n {
            let b = Self::element_offset(e);
            st.theta[e] = y[b];
            st.omega[e] = y[b + 1];
            let (s, c) = y[b].sin_cos();
            st.s[e] = s;
            st.c[e] = c;
        }
    }

    /// The mechanical block of df/dy at (t, y) by forward differences, columns grouped so that
    /// 17 right-hand sides fill the band (see the [module docs](self)); the step for column j
    /// is sqrt(eps) max(|y_j|, s_j), s_j the component's scale. Allocates nothing after the
    /// first call.
    pub fn banded_jacobian(&mut self, t: f64, y: &[f64], jac: &mut BandedJacobian) {
        let m = self.mechanical_dim();
        let (lo, up) = self.bandwidth();
        if jac.order() != m || jac.bandwidth() != (lo, up) {
            *jac = BandedJacobian::new(m, lo, up);
        }
        let width = lo + up + 1;
        let mut f0 = std::mem::take(&mut self.f0);
        let mut f1 = std::mem::take(&mut self.f1);
        let mut yp = std::mem::take(&mut self.yp);
        self.rhs(t, y, &mut f0);
        let step = |y: f64, s: f64| f64::EPSILON.sqrt() * y.abs().max(s);
        for g in 0..width {
            yp.copy_from_slice(y);
            for j in (g..m).step_by(width) {
                yp[j] += step(y[j], self.scale[j]);
            }
            self.rhs(t, &yp, &mut f1);
            for j in (g..m).step_by(width) {
                let h = yp[j] - y[j];
                for i in j.saturating_sub(up)..(j + lo + 1).min(m) {
                    jac.set(i, j, (f1[i] - f0[i]) / h);
                }
            }
        }
        self.f0 = f0;
        self.f1 = f1;
        self.yp = yp;
    }
}

impl OdeSystem for FullRodOde {
    /// 6 N + 2: the 6 N - 2 mechanical components and the 4 ledger accumulators.
    fn dim(&self) -> usize {
        6 * self.n + 2
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.load(y);
        let n = self.n;
        let rates = self
            .rod
            .ode_accelerations(t, &mut self.ax, &mut self.ay, &mut self.alpha);
        for j in 1..=n {
            let b = Self::node_offset(j);
            dy[b] = y[b + 2];
            dy[b + 1] = y[b + 3];
            dy[b + 2] = self.ax[j];
            dy[b + 3] = self.ay[j];
        }
        for e in 1..n {
            let b = Self::element_offset(e);
            dy[b] = y[b + 1];
            dy[b + 1] = self.alpha[e];
        }
        let m = self.mechanical_dim();
        let inv = 1.0 / self.e_ref;
        for k in 0..4 {
            dy[m + k] = rates[k] * inv;
        }
    }

    /// L0 for the node positions and velocities (m, m/s), 1 for angles, angular velocities
    /// and the scaled ledger.
    fn abs_tol_scale(&self, i: usize) -> f64 {
        self.scale.get(i).copied().unwrap_or(1.0)
    }
}
